//! Contract: `model = "beam"` is a discretised Euler–Bernoulli beam that converges to the
//! continuum. Its references are analytic and typed in here: the clamped-free modes
//! βₙl = 1.8751, 4.6941, 7.8548 (ωₙ = (βₙl)²·√(EI/(μl⁴))), and the elastica of a cantilever under
//! a dead tip load, from its first integral ½EI·θ′² = P·(sin θ_l − sin θ) by quadrature. They are
//! checked on the linearised chain (its exact eigenvalues: the order of convergence) and on the
//! Rapier chain itself (a free vibration's spectrum; a dead load's static tip), at N = 16, 32, 64.

use std::path::Path;

use jetflex::actuator::{BeamProps, ChainCalibration, Preset};
use jetflex::physics::Sim;
use jetflex::scene::{Overrides, Scene};

/// βₙl of a clamped-free beam (the roots of cos βl·cosh βl = −1), typed in.
const BETA_L: [f64; 3] = [1.875_104_07, 4.694_091_13, 7.854_757_44];

/// Model D as a beam from Table II: EI = k·l/4, μ = 3I/l³ (Table II typed in).
fn model_d() -> (f64, f64, f64) {
    let (l, i, k) = (0.140, 7.90e-5, 0.0163);
    (l, k * l / 4.0, 3.0 * i / l.powi(3))
}

/// Euler–Bernoulli frequency of mode `n` (Hz).
fn eb(n: usize) -> f64 {
    let (l, ei, mu) = model_d();
    BETA_L[n].powi(2) * (ei / (mu * l.powi(4))).sqrt() / std::f64::consts::TAU
}

/// A Model D beam of `n` segments on a fixed base, with `extra` lines in its actuator table.
fn beam_scene(n: usize, sim: &str, extra: &str) -> Scene {
    Scene::parse(
        Path::new("beam.toml"),
        &format!(
            "[sim]\n{sim}\n[[actuator]]\npreset = \"D\"\nmodel = \"beam\"\nsegments = {n}\nflow_lpm = 0\n{extra}"
        ),
        &Overrides::default(),
    )
    .unwrap()
}

#[test]
fn the_table_beam_is_model_ds_k_and_i_read_as_a_beam() {
    let (_, ei, mu) = model_d();
    let b = BeamProps::from_table(&Preset::D.params());
    assert!((b.ei / ei - 1.0).abs() < 1e-12 && (b.mu / mu - 1.0).abs() < 1e-12);
    let s = beam_scene(32, "", "");
    assert_eq!(s.actuators[0].model, jetflex::actuator::Model::Beam(b));
}

#[test]
fn the_linearised_beam_converges_to_euler_bernoulli_at_second_order() {
    let (l, ei, mu) = model_d();
    let props = BeamProps {
        ei,
        mu,
        source: jetflex::actuator::BeamSource::Table,
    };
    let errors: Vec<[f64; 3]> = [16, 32, 64]
        .iter()
        .map(|&n| {
            let f = ChainCalibration::beam(l, &props, 0.1, n).natural_frequencies();
            [0, 1, 2].map(|m| f[m] / eb(m) - 1.0)
        })
        .collect();
    for m in 0..3 {
        for (k, n) in [16, 32, 64].iter().enumerate() {
            if *n >= 32 {
                assert!(
                    errors[k][m].abs() < 0.01,
                    "mode {m}, N = {n}: {:e}",
                    errors[k][m]
                );
            }
        }
        // The observed order, log₂ of the error's ratio as N doubles.
        for k in 0..2 {
            let order = (errors[k][m] / errors[k + 1][m]).abs().log2();
            assert!(
                (1.9..2.1).contains(&order),
                "mode {m}: order {order} ({errors:?})"
            );
        }
    }
    // The same chain with the clamp's joint at EI/h, like the others, is first order.
    let f = |n: usize| {
        let mut c = ChainCalibration::beam(l, &props, 0.1, n);
        c.clamp_factor = 1.0;
        c.natural_frequencies()[0] / eb(0) - 1.0
    };
    let order = (f(16) / f(32)).log2();
    assert!((0.8..1.2).contains(&order), "{order}");
}

/// The slope of clamped-free mode `m` at `x` of a beam of length `l`, unit-free:
/// φ(x) = cosh βx − cos βx − σ(sinh βx − sin βx), σ = (cosh βl + cos βl)/(sinh βl + sin βl).
fn mode_slope(m: usize, x: f64, l: f64) -> f64 {
    let b = BETA_L[m] / l;
    let sigma = ((b * l).cosh() + (b * l).cos()) / ((b * l).sinh() + (b * l).sin());
    b * ((b * x).sinh() + (b * x).sin() - sigma * ((b * x).cosh() - (b * x).cos()))
}

/// Frequency (Hz) from the zero crossings of `y` (sampled every `dt` s), linearly placed.
fn crossing_frequency(y: &[f64], dt: f64) -> f64 {
    let t: Vec<f64> = y
        .windows(2)
        .enumerate()
        .filter(|(_, w)| (w[0] < 0.0) != (w[1] < 0.0))
        .map(|(i, w)| (i as f64 + w[0] / (w[0] - w[1])) * dt)
        .collect();
    assert!(t.len() >= 8, "{} crossings", t.len());
    (t.len() - 1) as f64 / (2.0 * (t[t.len() - 1] - t[0]))
}

#[test]
fn the_rapier_beam_rings_at_the_euler_bernoulli_frequencies() {
    // Each mode on its own: the chain set at rest in the mode's shape (Euler–Bernoulli's,
    // sampled at the segments' centres), no jet, little damping, and the tip's motion's zero
    // crossings over 12 of its periods.
    let (l, _, _) = model_d();
    let mut errors = Vec::new();
    for n in [16, 32, 64] {
        let mut e = [0.0; 3];
        for m in 0..3 {
            // A step resolving the mode (ω·dt ≤ 0.026) and the least damping the step allows
            // (c/k = 2·dt; ζ ≤ 2.5% on the mode measured).
            let dt = [5e-4, 2.5e-4, 1e-4][m];
            let s = beam_scene(
                n,
                &format!("dt = {dt}\nduration = 10.0"),
                &format!("damping = {}\ninitial_angle_deg = 0", 2.0 * dt * 0.0163),
            );
            let a = &s.actuators[0];
            let h = l / n as f64;
            // Absolute segment angles of at most 0.005 rad, small enough that the chain is
            // linear (at 0.2 rad the third mode's frequency falls by 1%); joint angles are
            // their steps.
            let raw: Vec<f64> = (0..n)
                .map(|i| mode_slope(m, (i as f64 + 0.5) * h, l))
                .collect();
            let top = raw.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let phi: Vec<f64> = raw.iter().map(|v| 5e-3 * v / top).collect();
            let q: Vec<f64> = (0..n)
                .map(|i| if i == 0 { phi[0] } else { phi[i] - phi[i - 1] })
                .collect();
            let mut sim = Sim::new(&s);
            sim.set_joint_angles(0, &q).unwrap();
            let span = 12.0 / eb(m);
            let mut y = Vec::new();
            while sim.time() < span {
                sim.step().unwrap();
                y.push((sim.states()[0].tip - a.base).dot(a.lateral()));
            }
            // The damped reference: stiffness-proportional damping gives mode m the first
            // mode's ratio times ω_m/ω_1, and it rings at ω_m·√(1 − ζ_m²).
            let zeta1 = 2.0 * dt * 0.0163 / (2.0 * (0.0163f64 * 7.90e-5).sqrt());
            let zeta = zeta1 * eb(m) / eb(0);
            e[m] = crossing_frequency(&y, sim.dt()) / (eb(m) * (1.0 - zeta * zeta).sqrt()) - 1.0;
            if n >= 32 {
                assert!(e[m].abs() < 0.01, "N = {n}, mode {m}: {:e}", e[m]);
            }
        }
        errors.push(e);
    }
    eprintln!("Rapier beam against Euler–Bernoulli, N = 16, 32, 64: {errors:?}");
    // Second order from 16 to 32 segments, where the discretisation dominates the time step.
    for m in 0..3 {
        let order = (errors[0][m] / errors[1][m]).abs().log2();
        assert!(order > 1.7, "mode {m}: order {order} ({errors:?})");
    }
}

/// The elastica of a cantilever of length `l` and stiffness `ei` whose tip slope is `tip`
/// (rad, < 90°) under a dead load perpendicular to its straight axis: (P (N), tip along the
/// axis (m), tip across it (m)). With w = sin θ and w_l − w = z², the first integral gives
/// l·√(2P/EI) = ∫₀^√w_l 2 dz/√(1 − (w_l − z²)²), x = 2√w_l·l/that, y = l/that·∫ 2(w_l − z²)dz/√…
fn elastica(l: f64, ei: f64, tip: f64) -> (f64, f64, f64) {
    let wl = tip.sin();
    let simpson = |f: &dyn Fn(f64) -> f64| {
        let (n, b) = (20_000, wl.sqrt());
        let h = b / n as f64;
        let mut s = f(0.0) + f(b);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    };
    let den = |z: f64| (1.0 - (wl - z * z).powi(2)).sqrt();
    let a = simpson(&|z| 2.0 / den(z));
    let yint = simpson(&|z| 2.0 * (wl - z * z) / den(z));
    (
        ei * a * a / (2.0 * l * l),
        2.0 * wl.sqrt() * l / a,
        yint * l / a,
    )
}

#[test]
fn the_reference_elastica_is_the_small_deflection_cantilever_in_its_limit() {
    let (p, x, y) = elastica(1.0, 1.0, 1e-4);
    assert!((y / (p / 3.0) - 1.0).abs() < 1e-3, "{y} vs {}", p / 3.0);
    assert!((x - 1.0).abs() < 1e-6);
    // Against a shooting integration of EI·θ'' = −P·cos θ (RK4, θ(0) = 0, θ'(0) bisected for
    // θ'(l) = 0) at each large-deflection point the tests use: its tip slope and tip.
    for deg in [20.0, 40.0, 60.0] {
        let (p, x, y) = elastica(1.0, 1.0, f64::to_radians(deg));
        let run = |k0: f64| {
            let (n, h) = (20_000, 1.0 / 20_000.0);
            let f = |u: [f64; 4]| [u[1], -p * u[0].cos(), u[0].cos(), u[0].sin()];
            let mut u = [0.0, k0, 0.0, 0.0];
            for _ in 0..n {
                let add = |a: [f64; 4], b: [f64; 4], s: f64| [0, 1, 2, 3].map(|i| a[i] + s * b[i]);
                let k1 = f(u);
                let k2 = f(add(u, k1, 0.5 * h));
                let k3 = f(add(u, k2, 0.5 * h));
                let k4 = f(add(u, k3, h));
                u = [0, 1, 2, 3]
                    .map(|i| u[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
            }
            u
        };
        let (mut lo, mut hi) = (0.0, 1.5 * p);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if run(mid)[1] > 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        let u = run(0.5 * (lo + hi));
        assert!(
            (u[0].to_degrees() - deg).abs() < 1e-6,
            "{deg}: {}",
            u[0].to_degrees()
        );
        assert!(
            (u[2] - x).abs() < 1e-8 && (u[3] - y).abs() < 1e-8,
            "{deg}: {u:?} vs {x} {y}"
        );
    }
}

#[test]
fn the_rapier_beam_under_a_dead_tip_load_follows_the_elastica_to_60_degrees() {
    let (l, ei, _) = model_d();
    for n in [16, 32, 64] {
        for tip_deg in [20.0, 40.0, 60.0] {
            let (p, x, y) = elastica(l, ei, f64::to_radians(tip_deg));
            let s = beam_scene(n, "dt = 0.001\nduration = 4.0", "initial_angle_deg = 0");
            let a = &s.actuators[0];
            let (axis, lateral) = (a.axis, a.lateral());
            let mut sim = Sim::new(&s);
            sim.set_tip_load(0, lateral * p);
            // Model D's damping (ζ = 0.11) settles it to 0.2% of its bend in 4 s.
            while sim.time() < 4.0 - 0.5 * sim.dt() {
                sim.step().unwrap();
            }
            let tip = sim.states()[0].tip - a.base;
            let (tx, ty) = (tip.dot(axis), tip.dot(lateral));
            eprintln!(
                "elastica N = {n}, {tip_deg}°: tip across {:+.3e}, along {:+.3e} (relative)",
                ty / y - 1.0,
                tx / x - 1.0
            );
            if n >= 32 {
                assert!(
                    (ty / y - 1.0).abs() < 0.01 && (tx - x).abs() < 0.01 * l,
                    "N = {n}, {tip_deg}°: tip ({tx:.5}, {ty:.5}) m, elastica ({x:.5}, {y:.5})"
                );
            } else {
                assert!(
                    (ty / y - 1.0).abs() < 0.03,
                    "N = {n}, {tip_deg}°: {ty} vs {y}"
                );
            }
        }
    }
}

#[test]
fn a_flow_sweep_and_run_reach_the_beam_through_set_and_the_rod_engine_refuses_it() {
    use crate::cli::{error_line, jetflex, stderr};
    let tmp = tempfile::tempdir().unwrap();
    let freq = |args: &[&str]| {
        let out = tmp.path().join(format!("o{}", args.len()));
        let mut all = vec![
            "sweep",
            "--flow",
            "60",
            "--engine",
            "rapier",
            "--segments",
            "16",
        ];
        all.extend_from_slice(args);
        let scene = crate::common::scene_arg("model_d.toml");
        all.push(&scene);
        let o_arg = out.to_str().unwrap().to_string();
        all.extend_from_slice(&["--out", &o_arg]);
        let o = jetflex(tmp.path(), &all);
        assert!(o.status.success(), "{}", stderr(&o));
        let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        csv.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(5)
            .unwrap()
            .parse::<f64>()
            .unwrap()
    };
    let chain = freq(&[]);
    let beam = freq(&["--set", "actuator[*].model=\"beam\""]);
    // The beam bends a third more under the jet than the rod-calibrated chain: it runs faster.
    assert!(beam > chain * 1.02, "beam {beam} Hz, chain {chain} Hz");
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &crate::common::scene_arg("model_d.toml"),
            "--engine",
            "rod",
            "--set",
            "actuator[*].model=\"beam\"",
            "--no-render",
            "--out",
            tmp.path().join("rod").to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(error_line(&o).contains("is a beam"), "{}", error_line(&o));
    assert!(!tmp.path().join("rod").exists());
}

#[test]
fn beam_fields_are_checked_where_they_are_written() {
    let parse = |extra: &str| {
        Scene::parse(
            Path::new("t.toml"),
            &format!("[[actuator]]\npreset = \"D\"\nflow_lpm = 60\n{extra}"),
            &Overrides::default(),
        )
    };
    for (extra, needle) in [
        ("model = \"rod\"\n", "actuator[0].model"),
        ("[actuator.beam]\nsource = \"table\"\n", "actuator[0].beam"),
        (
            "model = \"beam\"\n[actuator.beam]\nsource = \"cad\"\n",
            "actuator[0].beam.source",
        ),
        (
            "model = \"beam\"\n[actuator.beam]\ndensity_kg_m3 = 1100\n",
            "actuator[0].beam.density_kg_m3",
        ),
        (
            "model = \"beam\"\nthickness_mm = 8\n[actuator.beam]\nsource = \"material\"\n",
            "central wall",
        ),
    ] {
        let e = parse(extra).unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{extra}: {e}");
    }
    let m = parse("model = \"beam\"\n[actuator.beam]\nsource = \"material\"\n").unwrap();
    match &m.actuators[0].model {
        jetflex::actuator::Model::Beam(b) => {
            // E·(box − channels) and ρ·area for the 12 × 10 mm section, 1 mm shell.
            assert!((b.ei / (1e6 * 791.333e-12) - 1.0).abs() < 1e-5, "{}", b.ei);
            assert!((b.mu - 1150.0 * 64e-6).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn walker60_on_beam_legs_steps_at_its_manual_row() {
    // The manual, "Beam legs in the rigs" (docs/src/beam.md), and the scene's header:
    // `jetflex run scenes/walker60_beam.toml` steps at 10.2 mm/s, heading +0.0°, duty factors
    // 0.29 / 0.29. A change to the physics moves these, and then this test fails until the
    // manual's row is rerun.
    let path = crate::common::root().join("scenes/walker60_beam.toml");
    let s = Scene::load(&path, &Overrides::default()).unwrap();
    for a in &s.actuators {
        assert!(matches!(a.model, jetflex::actuator::Model::Beam(_)) && a.segments == 8);
    }
    let rig = jetflex::run::simulate(&s, false, &mut |_, _| {})
        .unwrap()
        .rig
        .unwrap();
    let b = &rig.solids[0];
    let (v, drift) = (b.mean_speed_mm_s.unwrap(), b.heading_drift_deg.unwrap());
    let duty: Vec<f64> = rig
        .actuators
        .iter()
        .map(|a| a.leg.gait.duty_factor)
        .collect();
    eprintln!(
        "walker60 on beam legs: {} {v:.2} mm/s, heading {drift:+.2}°, duty {duty:?}",
        rig.regime.name()
    );
    assert_eq!(rig.regime.name(), "stepping");
    assert!(
        (v / 10.2 - 1.0).abs() < 0.1,
        "{v} mm/s vs the manual's 10.2"
    );
    assert!(drift.abs() < 2.0, "{drift}°");
    for d in duty {
        assert!((0.2..0.4).contains(&d), "duty factor {d}");
    }
}
