//! What terrain costs: one step of the bundled quadruped on the flat plane and on each bundled
//! ground (a tilted plane, rough ground, PNG dunes, a step, an obstacle yard), each past its
//! first 0.5 s. Read as ratios against the flat plane, measured in one sitting.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::scene::{Overrides, Scene};

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("quadruped_step_on");
    for name in ["", "_slope", "_rough", "_dunes", "_step", "_obstacles"] {
        let path = format!("scenes/quadruped{name}.toml");
        let scene = Scene::load(Path::new(&path), &Overrides::default()).expect("bundled scene");
        let mut sim = Sim::new(&scene);
        for _ in 0..1000 {
            sim.step().expect("the quadruped is stable");
        }
        let label = if name.is_empty() { "flat" } else { &name[1..] };
        g.bench_function(label, |b| b.iter(|| sim.step().expect("stable")));
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
