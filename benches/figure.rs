//! Figure-rendering cost on whatever adapter the machine has (lavapipe without a GPU): a
//! 12-actuator × 8-segment scene at 640×480 with shadows and 4× MSAA (render + readback), and
//! GIF encoding of 100 such frames (global palette, frame differencing).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::render::{RenderSettings, Renderer};
use jetflex::scene::{Overrides, Scene};

/// Twelve Model D actuators × 8 segments in a row (`benches/scenes/array12_figure.toml`, the
/// scene of `examples/figure_job.rs` and `benches/mujoco_compare.py figure`).
fn array12() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenes/array12_figure.toml");
    Scene::load(&path, &Overrides::default()).expect("valid scene")
}

fn figure(c: &mut Criterion) {
    let scene = array12();
    let mut sim = Sim::new(&scene);
    let mut frames = Vec::new();
    for k in 0..2000 {
        sim.step().expect("stable");
        if k % 20 == 0 {
            frames.push(sim.frame());
        }
    }
    let settings = RenderSettings {
        width: 640,
        height: 480,
        ..Default::default()
    };
    let mut r = Renderer::new(settings).expect("a graphics adapter (scripts/setup)");
    eprintln!("adapter: {}", r.adapter_info());
    let last = frames.last().expect("frames").clone();
    let _ = r
        .render(&last, &scene.render.camera)
        .expect("renders")
        .save(std::env::temp_dir().join("jetflex_array12.png"));
    let mut g = c.benchmark_group("figure_640x480");
    g.sample_size(20);
    g.bench_function("array12x8_shadows_msaa4_frame", |b| {
        b.iter(|| r.render(&last, &scene.render.camera).expect("renders"))
    });
    let images: Vec<_> = frames
        .iter()
        .map(|f| r.render(f, &scene.render.camera).expect("renders"))
        .collect();
    assert_eq!(images.len(), 100);
    let out = std::env::temp_dir().join("jetflex_bench_100.gif");
    g.sample_size(10);
    g.bench_function("gif_encode_100_frames", |b| {
        b.iter(|| jetflex::output::write_gif(&out, &images, 25.0).expect("encodes"))
    });
    g.finish();
}

criterion_group!(benches, figure);
criterion_main!(benches);
