//! Cost of one simulation step: Model D with N = 1, 8, 16 segments (Rapier multibody, jet on).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::scene::{Overrides, Scene};

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_step_model_d");
    for n in [1usize, 8, 16] {
        let ov = Overrides {
            segments: Some(n),
            ..Default::default()
        };
        let scene = Scene::load(Path::new("scenes/model_d.toml"), &ov).expect("bundled scene");
        let mut sim = Sim::new(&scene);
        // Past the start transient, into the steady oscillation.
        for _ in 0..2000 {
            sim.step().expect("model D is stable");
        }
        g.bench_function(format!("N={n}"), |b| b.iter(|| sim.step().expect("stable")));
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
