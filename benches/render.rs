//! Cost of one rendered frame (draw + 4× MSAA resolve + readback into an image) at 640×480 on
//! whatever adapter the machine has (lavapipe without a GPU), and of encoding PNG and GIF.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::render::{RenderSettings, Renderer};
use jetflex::scene::{Overrides, Scene};

fn render(c: &mut Criterion) {
    let scene = Scene::load(Path::new("scenes/model_d.toml"), &Overrides::default())
        .expect("bundled scene");
    let mut sim = Sim::new(&scene);
    for _ in 0..300 {
        sim.step().expect("stable");
    }
    let frame = sim.frame();
    let mut r = Renderer::new(RenderSettings {
        width: 640,
        height: 480,
        ..Default::default()
    })
    .expect("a graphics adapter (scripts/setup)");
    eprintln!("adapter: {}", r.adapter_info());
    let mut g = c.benchmark_group("render_640x480");
    g.sample_size(30);
    g.bench_function("model_d_frame", |b| {
        b.iter(|| r.render(&frame, &scene.render.camera).expect("renders"))
    });
    let img = r.render(&frame, &scene.render.camera).expect("renders");
    let tmp = std::env::temp_dir().join("jetflex-bench");
    std::fs::create_dir_all(&tmp).expect("temp dir");
    g.bench_function("png_encode", |b| {
        b.iter(|| jetflex::output::png_bytes(&img, Path::new("x.png")).expect("encodes"))
    });
    let frames: Vec<_> = (0..25).map(|_| img.clone()).collect();
    g.sample_size(10);
    g.bench_function("gif_25_frames", |b| {
        b.iter(|| jetflex::output::write_gif(&tmp.join("b.gif"), &frames, 25.0).expect("encodes"))
    });
    g.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
