//! Contract: the rod engine (closed form between switches, exact switching instants) agrees with
//! an independent RK4 integrator of the paper's rod written in the test to 0.1% for Models A–D
//! at their Table II flows, its frequency does not depend on the output sample rate, and the
//! Rapier engine with one segment agrees with it to 0.5%.

use crate::common::{Rod, SCENES, TABLE_II, assert_extrema_match, load, scene, table_flows};
use jetflex::run::simulate;
use jetflex::scene::Engine;

fn rod_scene(file: &str, flow: f64, duration: f64, dt: Option<f64>) -> jetflex::scene::Scene {
    let mut s = load(&scene(file), None, Some(flow), Some(duration));
    s.sim.engine = Engine::Rod;
    if let Some(dt) = dt {
        s.sim.dt = dt;
    }
    s
}

#[test]
fn rod_engine_matches_an_independent_rk4_integrator() {
    for (m, file) in SCENES.iter().enumerate() {
        for q in table_flows(m) {
            let reference = Rod::table(m, q).run(1.0, 10.0, 1e-5);
            let run = simulate(&rod_scene(file, q, 10.0, None), false, &mut |_, _| {}).unwrap();
            let o = &run.oscillations[0];
            assert_eq!(
                o.sustained.is_yes(),
                reference.sustained(),
                "model {} {q}",
                TABLE_II[m].0
            );
            if let (Some(f), Some(r)) = (o.frequency_hz, reference.frequency(5.0)) {
                let err = (f - r) / r;
                eprintln!(
                    "model {} {q} L/min: rod engine {f:.6} Hz, RK4 {r:.6} Hz, {err:+.1e}",
                    TABLE_II[m].0
                );
                // The manual (docs/src/cli.md, "Engines"): "agrees with an independent RK4 integrator to better than 10⁻¹⁰".
                assert!(err.abs() < 1e-10, "model {} {q}: {f} vs {r}", TABLE_II[m].0);
                // Amplitudes: the engine's are exact extrema; the reference's, its largest
                // samples 10 µs apart, low by at most (ω·10 µs)²/2 ≈ 10⁻⁷.
                let (a, ar) = (o.amplitude_deg, reference.amplitude_deg(5.0));
                let a_err = (a - ar) / ar;
                eprintln!("  amplitude {a:.6}°, RK4 {ar:.6}°, {a_err:+.1e}");
                assert!(
                    (-1e-10..1e-7).contains(&a_err),
                    "model {} {q}: amplitude {a} vs {ar}",
                    TABLE_II[m].0
                );
            } else {
                eprintln!("model {} {q} L/min: both stop", TABLE_II[m].0);
                assert!(!o.sustained.is_yes());
            }
        }
    }
}

#[test]
fn rod_frequency_does_not_depend_on_the_output_sample_rate() {
    let f = |dt: f64| {
        simulate(
            &rod_scene("model_c.toml", 60.0, 10.0, Some(dt)),
            false,
            &mut |_, _| {},
        )
        .unwrap()
        .oscillations[0]
            .frequency_hz
            .unwrap()
    };
    let (a, b) = (f(0.0005), f(0.01));
    assert_eq!(a, b, "0.5 ms vs 10 ms output sampling");
}

#[test]
fn rapier_one_segment_matches_the_rod_engine() {
    for (m, file) in SCENES.iter().enumerate() {
        let q = 60.0;
        let rod = simulate(&rod_scene(file, q, 10.0, None), false, &mut |_, _| {}).unwrap();
        let rapier = simulate(
            &load(&scene(file), Some(1), Some(q), Some(10.0)),
            false,
            &mut |_, _| {},
        )
        .unwrap();
        let (fr, fp) = (
            rod.oscillations[0].frequency_hz.unwrap(),
            rapier.oscillations[0].frequency_hz.unwrap(),
        );
        let err = (fp - fr) / fr;
        eprintln!(
            "model {}: rapier N=1 {fp:.5} Hz, rod {fr:.5} Hz, {:+.3}%",
            TABLE_II[m].0,
            100.0 * err
        );
        assert!(err.abs() < 0.005);
    }
}

#[test]
fn rod_engine_events_are_the_rk4_crossings_and_extrema() {
    // Every zero crossing, either way, and every extremum of the engine's exact solution, against
    // the RK4 reference's crossings (bisected) and its samples 10 µs apart.
    for (m, file) in SCENES.iter().enumerate() {
        for q in table_flows(m) {
            let reference = Rod::table(m, q).run(1.0, 10.0, 1e-5);
            let s = rod_scene(file, q, 10.0, None);
            let ev = jetflex::run::solve_actuator(&s, &s.actuators[0]).events;
            let mut zeros: Vec<f64> = reference
                .ups
                .iter()
                .chain(&reference.downs)
                .copied()
                .collect();
            zeros.sort_by(f64::total_cmp);
            let label = format!("model {} {q} L/min", TABLE_II[m].0);
            assert_eq!(ev.zeros.len(), zeros.len(), "{label}: zero crossings");
            assert_eq!(
                ev.up.len(),
                reference.ups.len(),
                "{label}: upward crossings"
            );
            let worst = ev
                .zeros
                .iter()
                .zip(&zeros)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            eprintln!("{label}: {} crossings, worst {worst:.1e} s", zeros.len());
            assert!(worst < 3e-8, "{label}: crossings {worst} s apart");
            assert_extrema_match(&label, &ev.extrema, &reference.samples);
        }
    }
}
