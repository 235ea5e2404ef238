//! How the step cost grows with the number of actuators (8 segments each): 1, 4, 12, 24
//! actuators on fixed bases (each its own multibody root), and the same counts mounted on one
//! free body (each its own multibody on a clamp jointed to the body). Linear growth means the
//! per-actuator cost stays flat.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::scene::{Overrides, Scene};

/// `n` Model D actuators stacked 20 mm apart, each bending in its own horizontal plane (so none
/// can touch another: they are packed into one Rapier world per thread, stepped in parallel), at
/// the default step.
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

/// The same stack mounted on one free 1 kg column floating in zero gravity (no ground, no
/// contacts: the cost is the multibody's), at the rigs' step (0.5 ms × 4 substeps: the clamps
/// need substeps well above their 1 kHz joint).
fn on_free_body(n: usize) -> Scene {
    let h = 20.0 * n as f64 + 20.0;
    let mut src = format!(
        "[sim]\nduration = 4.0\ndt = 0.0005\nsolver_iterations = 4\ngravity = [0.0, 0.0, 0.0]\n[[body]]\nname = \"column\"\nsize_mm = [20.0, {h}, 20.0]\nmass_g = 1000.0\nposition_mm = [-10.0, {}, 0.0]\n",
        0.5 * h
    );
    for i in 0..n {
        src += &format!(
            "[[actuator]]\nname = \"a{i}\"\npreset = \"D\"\nflow_lpm = 60\nsegments = 8\ninitial_angle_deg = {}\nbody = \"column\"\nbase_mm = [10.0, {}, 0.0]\n",
            if i % 2 == 0 { 57.3 } else { -57.3 },
            20.0 + 20.0 * i as f64 - 0.5 * h
        );
    }
    Scene::parse(Path::new("column.toml"), &src, &Overrides::default()).expect("valid scene")
}

fn scaling(c: &mut Criterion) {
    for (group, build) in [
        ("step_fixed_bases_8_segments", stack as fn(usize) -> Scene),
        ("step_free_body_8_segments", on_free_body),
    ] {
        let mut g = c.benchmark_group(group);
        for n in [1usize, 4, 12, 24] {
            let mut sim = Sim::new(&build(n));
            for _ in 0..200 {
                sim.step().expect("stable");
            }
            g.bench_function(format!("actuators={n}"), |b| {
                b.iter(|| sim.step().expect("stable"))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, scaling);
criterion_main!(benches);
