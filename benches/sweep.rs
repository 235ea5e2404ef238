//! Cost of sweeps: the rod engine over scenes/model_{a,b,c,d}.toml at 10–80 L/min in 2.5 L/min
//! steps (116 cases, 2 threads), and one Rapier case (Model D, N = 8, 60 L/min, 10 s) for scale.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::scene::{Engine, Overrides, Scene};
use jetflex::sweep::{Case, FlowRange, SweepSpec, run, run_case};

fn scenes() -> Vec<Scene> {
    ["a", "b", "c", "d"]
        .iter()
        .map(|m| {
            Scene::load(
                Path::new(&format!("scenes/model_{m}.toml")),
                &Overrides::default(),
            )
            .expect("bundled scene")
        })
        .collect()
}

fn sweep(c: &mut Criterion) {
    let spec = SweepSpec {
        scenes: scenes(),
        engines: vec![Engine::Rod],
        segments: vec![1],
        flows: FlowRange::parse("10:80:2.5").expect("valid").flows(),
        sets: Vec::new(),
    };
    let mut g = c.benchmark_group("sweep");
    g.bench_function("rod_4_models_29_flows_2_threads", |b| {
        b.iter(|| run(&spec, 2, &|_, _| {}).expect("runs"))
    });
    g.bench_function("rod_4_models_29_flows_1_thread", |b| {
        b.iter(|| run(&spec, 1, &|_, _| {}).expect("runs"))
    });
    g.sample_size(10);
    let d = &spec.scenes[3];
    let case = Case {
        scene: 3,
        engine: Engine::Rapier,
        segments: 8,
        flow_lpm: 60.0,
    };
    g.bench_function("rapier_one_case_model_d_n8_10s", |b| {
        b.iter(|| run_case(d, &case).expect("runs"))
    });
    g.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
