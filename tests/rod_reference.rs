//! Contract: a one-segment Rapier actuator is the paper's rod — free vibration at the analytic
//! damped natural frequency sqrt(k/I − (c/2I)²)/2π, and self-excited oscillation at the frequency
//! of an independent RK4 integrator of I θ'' + c θ' + k θ = s·F·l (switching located by
//! bisection), not at a number the code printed before.

use crate::common::{NO_JET, Rod, SCENES, TABLE_II, hold_manual, load, scene};
use jetflex::analysis::{Signal, analyse};
use jetflex::run::simulate;

#[test]
fn one_segment_free_vibration_matches_the_damped_natural_frequency() {
    let mut failures = Vec::new();
    for (m, file) in SCENES.iter().enumerate() {
        let (name, _, i, k, c, _) = TABLE_II[m];
        let expected = (k / i - (c / (2.0 * i)).powi(2)).sqrt() / std::f64::consts::TAU;
        // No flow: no thrust, a free decay from the paper's 1 rad.
        let s = load(&scene(file), Some(1), Some(0.0), Some(3.0));
        let run = simulate(&s, false, &mut |_, _| {}).unwrap();
        let o = analyse(
            Signal {
                t: &run.trace.t,
                y: &run.trace.theta[0],
            },
            0.0,
        );
        let f = o
            .frequency_hz
            .expect("a decaying oscillation still crosses zero");
        let err = (f - expected) / expected;
        eprintln!(
            "model {name}: free vibration {f:.5} Hz, analytic {expected:.5} Hz, {:+.3}%",
            100.0 * err
        );
        assert!(err.abs() < 0.005, "model {name}: {f} Hz vs {expected} Hz");
        failures.extend(
            hold_manual(
                NO_JET,
                "one segment: free-vibration frequency",
                m + 1,
                100.0 * err,
            )
            .err(),
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn one_segment_free_decay_matches_the_damping_ratio() {
    let mut failures = Vec::new();
    // Peak-to-peak decay of a linear damped oscillator: successive maxima shrink by
    // exp(−2πζ/sqrt(1−ζ²)). Rapier's implicit spring would add κ·dt of damping; the chain
    // compensates it, and this checks that the discrete rod decays like the analytic one.
    for (m, file) in SCENES.iter().enumerate() {
        let (name, _, i, k, c, _) = TABLE_II[m];
        let zeta = c / (2.0 * (k * i).sqrt());
        let s = load(&scene(file), Some(1), Some(0.0), Some(2.0));
        let run = simulate(&s, false, &mut |_, _| {}).unwrap();
        let y = &run.trace.theta[0];
        let peaks: Vec<f64> = (1..y.len() - 1)
            .filter(|&j| y[j] > y[j - 1] && y[j] >= y[j + 1] && y[j] > 0.0)
            .map(|j| y[j])
            .collect();
        assert!(peaks.len() >= 3, "model {name}: {} peaks", peaks.len());
        // Log decrement over the first two full periods after the start peak.
        let delta = (y[0] / peaks[1]).ln() / 2.0;
        let zeta_measured = delta / (std::f64::consts::TAU.powi(2) + delta * delta).sqrt();
        let err = (zeta_measured - zeta) / zeta;
        eprintln!(
            "model {name}: ζ measured {zeta_measured:.5}, analytic {zeta:.5}, {:+.2}%",
            100.0 * err
        );
        assert!(
            err.abs() < 0.03,
            "model {name}: ζ {zeta_measured} vs {zeta}"
        );
        failures
            .extend(hold_manual(NO_JET, "one segment: damping ratio", m + 1, 100.0 * err).err());
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn one_segment_with_jet_matches_an_independent_rod_integrator() {
    // Model D at 60 L/min, from the paper's 1 rad, 10 s, frequency over the second half.
    let reference = Rod::table(3, 60.0).run(1.0, 10.0, 1e-5);
    let f_ref = reference
        .frequency(5.0)
        .expect("the rod sustains at 60 L/min");
    let s = load(&scene("model_d.toml"), Some(1), Some(60.0), Some(10.0));
    let run = simulate(&s, false, &mut |_, _| {}).unwrap();
    let o = &run.oscillations[0];
    let f = o.frequency_hz.unwrap();
    let err = (f - f_ref) / f_ref;
    eprintln!(
        "model D 60 L/min: rapier N=1 {f:.5} Hz, RK4 rod {f_ref:.5} Hz, {:+.3}%",
        100.0 * err
    );
    assert!(o.sustained.is_yes());
    assert!(err.abs() < 0.01, "{f} vs {f_ref}");
}
