//! How the step cost grows with the number of actuators (8 segments each, on fixed bases, each its
//! own multibody root): 1, 4, 12, 24 actuators. Linear growth means the per-actuator cost stays flat.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::scene::{Overrides, Scene};

/// `n` Model D actuators stacked 20 mm apart, each bending in its own horizontal plane.
fn stack(n: usize) -> Scene {
    let mut src = String::from("[sim]\nduration = 4.0\n");
    for i in 0..n {
        src += &format!(
            "[[actuator]]\nname = \"a{i}\"\npreset = \"D\"\nflow_lpm = 60\nsegments = 8\ninitial_angle_deg = {}\nbase_mm = [0.0, {}, 0.0]\n",
            if i % 2 == 0 { 57.3 } else { -57.3 },
            20.0 + 20.0 * i as f64
        );
    }
    Scene::parse(Path::new("stack.toml"), &src, &Overrides::default()).expect("valid scene")
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("step_fixed_bases_8_segments");
    for n in [1usize, 4, 12, 24] {
        let mut sim = Sim::new(&stack(n));
        for _ in 0..500 {
            sim.step().expect("stable");
        }
        g.bench_function(format!("actuators={n}"), |b| {
            b.iter(|| sim.step().expect("stable"))
        });
    }
    g.finish();
}

criterion_group!(benches, scaling);
criterion_main!(benches);
