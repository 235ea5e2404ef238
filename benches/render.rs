//! Cost of one rendered frame (draw + 4× MSAA resolve + readback into an image) at 640×480 on
//! whatever adapter the machine has (lavapipe without a GPU), and of encoding PNG, and GIF
//! against MP4 for the same 40 frames of a moving actuator (`video_40_frames`; the two files'
//! sizes are printed beside).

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

    // 40 frames of Model D swinging, 2 ms of simulation apart, as `run` would capture them.
    let mut moving = Vec::new();
    for _ in 0..40 {
        for _ in 0..2 {
            sim.step().expect("stable");
        }
        moving.push(
            r.render(&sim.frame(), &scene.render.camera)
                .expect("renders"),
        );
    }
    let mp4 = jetflex::output::Mp4Settings {
        fps: 25.0,
        bitrate_kbps: None,
        playback: 1.0,
        name: "bench".into(),
    };
    let gif_bytes = jetflex::output::encode_gif(Path::new("b.gif"), &moving, 25.0).expect("gif");
    let (mp4_bytes, fit) =
        jetflex::output::encode_mp4(Path::new("b.mp4"), &moving, &mp4).expect("mp4");
    eprintln!(
        "video_40_frames 640×480: GIF {} KiB, MP4 {} KiB at {} kbit/s",
        gif_bytes.len().div_ceil(1024),
        mp4_bytes.len().div_ceil(1024),
        fit.bitrate_kbps
    );
    let mut g = c.benchmark_group("video_40_frames");
    g.sample_size(10);
    g.bench_function("gif", |b| {
        b.iter(|| jetflex::output::encode_gif(Path::new("b.gif"), &moving, 25.0).expect("gif"))
    });
    g.bench_function("mp4", |b| {
        b.iter(|| jetflex::output::encode_mp4(Path::new("b.mp4"), &moving, &mp4).expect("mp4"))
    });
    g.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
