//! Contract (issue 26, item 3): `scenes/walker60.toml` walks inside the paper's measured
//! envelope. Every actuator is a Table II preset (its leg's mass from the model's own I) at
//! 60 L/min, inside Model C's measured 20–60 L/min and out of the 40–50 L/min stall band; the
//! robot steps with every leg (duty factor 0.2–0.8) at ≥ 10 mm/s with its heading within 15°;
//! its speed stays within 5% of the median at 8 headings and within 5% at half the time step;
//! and it keeps stepping at flow ±10% and ground friction ±20%.

use rayon::prelude::*;

use jetflex::actuator::{EnvelopeStatus, Preset};
use jetflex::scene::{Overrides, Scene, SetField};

use crate::common::root;

/// What one run did: regime, speed (mm/s), heading drift (degrees), each leg's duty factor.
fn walk(s: &Scene) -> (String, f64, f64, Vec<f64>) {
    let rig = jetflex::run::simulate(s, false, &mut |_, _| {})
        .unwrap()
        .rig
        .unwrap();
    let b = &rig.solids[0];
    (
        rig.regime.name().to_string(),
        b.mean_speed_mm_s.unwrap(),
        b.heading_drift_deg.unwrap(),
        rig.actuators
            .iter()
            .map(|a| a.leg.gait.duty_factor)
            .collect(),
    )
}

fn scene(sets: &[&str]) -> Scene {
    let sets: Vec<SetField> = sets.iter().map(|s| SetField::parse(s).unwrap()).collect();
    Scene::load_with_sets(
        &root().join("scenes/walker60.toml"),
        &Overrides::default(),
        &sets,
    )
    .unwrap()
}

fn steps(what: &str, (regime, speed, heading, duty): &(String, f64, f64, Vec<f64>)) {
    assert_eq!(regime, "stepping", "{what}");
    assert!(*speed >= 10.0, "{what}: {speed:.1} mm/s");
    assert!(heading.abs() <= 15.0, "{what}: heading {heading:.1}°");
    for (k, d) in duty.iter().enumerate() {
        assert!(
            (0.2..=0.8).contains(d),
            "{what}: leg {k}'s duty factor {d:.3}"
        );
    }
}

#[test]
fn every_actuator_is_a_preset_inside_its_measured_envelope() {
    let s = scene(&[]);
    assert_eq!(s.actuators.len(), 2);
    for (a, e) in s
        .actuators
        .iter()
        .zip(jetflex::scene::envelope::envelope(&s))
    {
        assert_eq!(a.preset, Some(Preset::C), "{}", a.name);
        // The leg's parameters are Table II's own, so its mass comes from Model C's I.
        assert_eq!(a.params, Preset::C.params(), "{}", a.name);
        assert_eq!(e.status, EnvelopeStatus::Inside, "{}: {}", a.name, e.note());
        assert!(
            e.flow_lpm[1] <= 60.0 + 1e-9 && e.flow_lpm[0] > 50.0,
            "{:?}",
            e.flow_lpm
        );
    }
    // And strict mode accepts it.
    Scene::load(
        &root().join("scenes/walker60.toml"),
        &Overrides {
            envelope: Some(jetflex::scene::EnvelopeMode::Strict),
            ..Overrides::default()
        },
    )
    .unwrap();
}

#[test]
fn it_steps_the_same_at_eight_headings_and_half_the_time_step() {
    let base = scene(&[]);
    let mut runs: Vec<(String, Scene)> = [0.0, 30.0, 45.0, 60.0, 90.0, 135.0, 180.0, 270.0]
        .iter()
        .map(|&deg| {
            let mut s = base.clone();
            jetflex::spread::turn(&mut s, deg);
            (format!("turned {deg}°"), s)
        })
        .collect();
    let mut fine = base.clone();
    fine.sim.dt /= 2.0;
    runs.push(("dt/2".into(), fine));
    let done: Vec<(String, (String, f64, f64, Vec<f64>))> = runs
        .into_par_iter()
        .map(|(what, s)| {
            let w = walk(&s);
            (what, w)
        })
        .collect();
    let mut speeds: Vec<f64> = done[..8].iter().map(|d| d.1.1).collect();
    speeds.sort_by(f64::total_cmp);
    let median = jetflex::gait::median(&speeds);
    for (what, w) in &done {
        eprintln!("{what}: {w:?}");
        steps(what, w);
    }
    for (what, w) in &done[..8] {
        assert!(
            (w.1 - median).abs() <= 0.05 * median,
            "{what}: {:.2} mm/s against the median {median:.2}",
            w.1
        );
    }
    let (nominal, half) = (done[0].1.1, done[8].1.1);
    assert!(
        (half - nominal).abs() <= 0.05 * nominal,
        "dt/2: {half:.2} against {nominal:.2} mm/s"
    );
}

#[test]
fn it_keeps_stepping_at_flow_and_friction_off_nominal() {
    // The supply feeds both legs: 120 L/min is 60 each; ±10% is 54 and 66 L/min each.
    let cases = [
        ("flow ×0.9", "supply[0].flow_lpm=108"),
        ("flow ×1.1", "supply[0].flow_lpm=132"),
        ("friction ×0.8", "ground.friction=0.4"),
        ("friction ×1.2", "ground.friction=0.6"),
    ];
    let done: Vec<_> = cases
        .par_iter()
        .map(|(what, set)| (what, walk(&scene(&[set]))))
        .collect();
    for (what, w) in &done {
        eprintln!("{what}: {w:?}");
        steps(what, w);
    }
}
