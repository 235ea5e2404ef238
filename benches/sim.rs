//! Cost of one simulation step: Model D with N = 1, 8, 16 segments (jet on), stepped by the
//! planar chain solver (the default for a chain that can touch nothing) and by Rapier's
//! multibody (`sim.chain_solver = "rapier"`): the ratio of the two is the planar solver's gain.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::scene::{ChainSolver, Overrides, Scene};

fn step(c: &mut Criterion) {
    for solver in [ChainSolver::Planar, ChainSolver::Rapier] {
        let mut g = c.benchmark_group(format!("sim_step_model_d_{}", solver.name()));
        for n in [1usize, 8, 16] {
            let ov = Overrides {
                segments: Some(n),
                ..Default::default()
            };
            let mut scene =
                Scene::load(Path::new("scenes/model_d.toml"), &ov).expect("bundled scene");
            scene.sim.chain_solver = solver;
            let mut sim = Sim::new(&scene);
            // Past the start transient, into the steady oscillation.
            for _ in 0..2000 {
                sim.step().expect("model D is stable");
            }
            g.bench_function(format!("N={n}"), |b| b.iter(|| sim.step().expect("stable")));
        }
        g.finish();
    }
}

criterion_group!(benches, step);
criterion_main!(benches);
