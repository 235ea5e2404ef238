//! Figure-rendering cost on whatever adapter the machine has (lavapipe without a GPU): a
//! 12-actuator × 8-segment scene at 640×480 with shadows and 4× MSAA (render + readback), and
//! GIF encoding of 100 such frames (global palette, frame differencing).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::render::{RenderSettings, Renderer};
use jetflex::scene::{Overrides, Scene};

/// Twelve Model D actuators in a row, 30 mm apart, each bending in its own vertical plane (so
/// neighbours never touch; gravity off, as the paper's model has none), started at different
/// bends.
fn array12() -> Scene {
    let mut src = String::from("[sim]\nduration = 4.0\ngravity = [0.0, 0.0, 0.0]\n");
    for i in 0..12 {
        src += &format!(
            "[[actuator]]\nname = \"a{i}\"\npreset = \"D\"\nflow_lpm = 60\nsegments = 8\ninitial_angle_deg = {}\n\
             base_mm = [0.0, 150.0, {}]\naxis = [1.0, 0.0, 0.0]\nbend_normal = [0.0, 0.0, 1.0]\n",
            10.0 + 5.0 * i as f64,
            30.0 * i as f64
        );
    }
    src += "[render]\nwidth = 640\nheight = 480\nplane_y_mm = 0.0\ncamera = { preset = \"three_quarter\" }\n";
    Scene::parse(Path::new("array12.toml"), &src, &Overrides::default()).expect("valid scene")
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
