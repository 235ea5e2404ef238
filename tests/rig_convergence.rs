//! Contract (issue 26, item 5): walker4, walker6 and the conveyor run on the quadruped's stiff
//! contact (500 Hz, damping ratio 1, 2 PGS iterations) and are measured as issue 19 measured the
//! quadruped. The walkers converge: turned to 8 headings (0, 30, 45, 60, 90, 135, 180, 270°)
//! every speed is within 5% of their median (held at 1.5%), and at the scene's own heading the
//! speed is within 5% of its runs at dt/2 and at 2 × substeps; in all ten runs every leg
//! switches, the regime is `vibrating` and the heading drift is within 1°. The conveyor stays
//! chaotic: its `--spread 12` interval (median [min, max] over the members of `src/spread`) is
//! the manual's (docs/src/bundled-rigs.md) within 10% (median, min and max), every member carries the box forward
//! without turning it round, and the interval is still wider than 20% of its median (measured:
//! 60%), where a converged rig's would be within ±5%.

use rayon::prelude::*;

use jetflex::rig::RigReport;
use jetflex::scene::{Overrides, Scene};
use jetflex::spread::Variant;

use crate::common::root;

fn bundled(name: &str) -> Scene {
    Scene::load(&root().join("scenes").join(name), &Overrides::default()).unwrap()
}

fn rig(s: &Scene) -> RigReport {
    jetflex::run::simulate(s, false, &mut |_, _| {})
        .unwrap()
        .rig
        .unwrap()
}

fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    jetflex::gait::median(&v)
}

/// Issue 19's measurement of a rig: the scene turned to the 8 headings, then at its own heading
/// with dt/2 and with 2 × substeps (the variants `--spread` runs, `src/spread`); asserts the
/// contract above.
fn converges(scene: &str) {
    let base = bundled(scene);
    let headings = [0.0, 30.0, 45.0, 60.0, 90.0, 135.0, 180.0, 270.0];
    let mut variants: Vec<Variant> = headings.iter().map(|&d| Variant::Turned(d)).collect();
    variants.extend([Variant::FinerDt(2.0), Variant::MoreSubsteps(2)]);
    let runs: Vec<(String, RigReport)> = variants
        .par_iter()
        .map(|v| (v.label(), rig(&v.apply(&base))))
        .collect();
    let speed = |r: &RigReport| r.solids[0].mean_speed_mm_s.unwrap();
    let speeds: Vec<f64> = runs[..8].iter().map(|(_, r)| speed(r)).collect();
    let m = median(&speeds);
    for (what, r) in &runs {
        let v = speed(r);
        let drift = r.solids[0].heading_drift_deg.unwrap();
        eprintln!(
            "{scene} {what}: {v:.2} mm/s, heading {drift:+.2}°, {}",
            r.regime.name()
        );
        assert_eq!(r.regime.name(), "vibrating", "{scene} {what}");
        for a in &r.actuators {
            assert!(
                a.leg.switching,
                "{scene} {what}: {} stopped switching",
                a.name
            );
        }
        assert!(
            drift.abs() <= 1.0,
            "{scene} {what}: heading drift {drift:.2}°"
        );
    }
    for ((what, _), v) in runs[..8].iter().zip(&speeds) {
        assert!(
            (v - m).abs() <= 0.015 * m,
            "{scene} {what}: {v:.2} mm/s against the median {m:.2}"
        );
    }
    let v0 = speeds[0];
    for (what, r) in &runs[8..] {
        let v = speed(r);
        assert!(
            (v - v0).abs() <= 0.05 * v0,
            "{scene} {what}: {v:.2} mm/s against {v0:.2} at the scene's own step"
        );
    }
}

#[test]
fn walker4_crawls_the_same_at_eight_headings_and_finer_steps() {
    // The manual, "The bundled rigs" (docs/src/bundled-rigs.md): 73.88–73.90 mm/s over the 8 headings (within 0.02% of their median
    // 73.90), 73.81 at dt/2 (−0.12%) and 73.83 at 2 × substeps (−0.10%); all four legs switching
    // in phase, heading drift 0.00°. Costs about 26 CPU s (10 runs of 5 s).
    converges("walker4.toml");
}

#[test]
fn walker6_crawls_the_same_at_eight_headings_and_finer_steps() {
    // The manual, "The bundled rigs" (docs/src/bundled-rigs.md): 24.94–24.96 mm/s over the 8 headings (within 0.04% of their median
    // 24.95), 24.92 at dt/2 (−0.11%) and at 2 × substeps (−0.10%); all six legs switching,
    // heading drift 0.00°. Costs about 33 CPU s (10 runs of 5 s).
    converges("walker6.toml");
}

#[test]
fn the_conveyor_stays_chaotic_inside_its_readme_spread() {
    // The manual, "The bundled rigs" (docs/src/bundled-rigs.md): `jetflex run scenes/conveyor.toml --spread 12` gives the box
    // 229.3 [141.4, 279.5] mm/s, heading +2.4 [−11.3, +11.1]°, each member's regime stepping
    // or vibrating (the tips' median duty factor sits at the 0.05 between them). Every number
    // of this rig is one sample of chaotic contact dynamics: a change to the physics or the
    // step moves the ends, and then this test fails until the manual's interval is rerun.
    // Costs about 34 CPU s (12 runs of 0.8 s, two of them at dt/2).
    let s = bundled("conveyor.toml");
    let (labels, reports) = jetflex::spread::run_members(&s, 12).unwrap();
    assert_eq!(labels.len(), 12);
    let sp = jetflex::rig::intervals::spread(labels.clone(), &reports);
    for (what, r) in labels.iter().zip(&reports) {
        let b = &r.solids[0];
        let (v, drift) = (b.mean_speed_mm_s.unwrap(), b.heading_drift_deg.unwrap());
        eprintln!(
            "conveyor {what}: box {v:.1} mm/s, heading {drift:+.1}°, {}",
            r.regime.name()
        );
        // Forward in every member, at well over an actuator pitch (25 mm) in the 0.8 s run, and
        // never turned round on the tips (at 1.2 s, the scene's length before issue 26, boxes
        // fell off the far end and tumbled: heading drifts up to 179°).
        assert!(v > 100.0, "{what}: box {v:.1} mm/s");
        assert!(drift.abs() <= 15.0, "{what}: box turned {drift:.1}°");
        assert!(
            ["stepping", "vibrating"].contains(&r.regime.name()),
            "{what}: {}",
            r.regime.name()
        );
    }
    let [m, lo, hi] = sp.solids[0].mean_speed_mm_s.unwrap();
    eprintln!("conveyor spread: {m:.1} [{lo:.1}, {hi:.1}] mm/s");
    for (x, want, what) in [(m, 229.3, "median"), (lo, 141.4, "min"), (hi, 279.5, "max")] {
        assert!(
            ((x - want) / want).abs() <= 0.1,
            "box speed {what} {x:.1} mm/s vs the manual's {want} (±10%)"
        );
    }
    // Still chaotic, as the manual says: measured 138.1 mm/s wide, 60% of the median.
    assert!(
        hi - lo > 0.2 * m,
        "{m:.1} [{lo:.1}, {hi:.1}]: converged? update the manual (docs/src/bundled-rigs.md)"
    );
}
