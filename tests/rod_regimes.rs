//! Contract: the rod engine's three closed forms (under-, critically and over-damped) each agree
//! with the independent RK4 integrator in `common` (bisected switching) to 10⁻⁷ rad along the
//! whole 20 s trajectory and to 10⁻⁸ s in every upward zero crossing, including damping ratios a hair either
//! side of 1, where the closed forms meet. Table II's models are all near ζ = 0.1, so without
//! this the critical and overdamped branches would never run.

use jetflex::actuator::{ActuatorParams, Hysteresis};

use crate::common::{Rod, assert_extrema_match};

/// A rod with damping ratio `zeta`, and a thrust whose static bend F·l/k is three times
/// Ψ = 35°, so that even a heavily damped rod reaches the switch (a relay with hysteresis on a
/// second-order plant oscillates whenever F·l/k > Ψ). I = 2⁻¹³ kg·m² and k = 2⁻⁹ N·m/rad (close
/// to Model A's) are powers of two, so that at ζ = 1 the damping c = 2√(kI) = 2⁻¹⁰ is exact and
/// ω₀² − (c/2I)² is exactly 0: the critical closed form itself runs, not a neighbour.
fn rod(zeta: f64) -> (ActuatorParams, Rod) {
    let (i, k, l): (f64, f64, f64) = (2f64.powi(-13), 2f64.powi(-9), 0.140);
    let c = zeta * 2.0 * (k * i).sqrt();
    let psi = 35f64.to_radians();
    let f = 3.0 * psi * k / l;
    let params = ActuatorParams {
        length: l,
        inertia: i,
        stiffness: k,
        damping: c,
        channel_area: 2.80e-5,
        hysteresis: Hysteresis::new(vec![(1e-3, psi)]).unwrap(),
        free_wall: None,
    };
    (params, Rod { l, i, k, c, f, psi })
}

#[test]
fn every_damping_regime_matches_rk4() {
    for zeta in [0.1, 0.999_999_999, 1.0, 1.000_000_001, 2.0, 4.0] {
        let (p, reference) = rod(zeta);
        if zeta == 1.0 {
            let sigma = p.damping / (2.0 * p.inertia);
            assert_eq!(
                p.stiffness / p.inertia - sigma * sigma,
                0.0,
                "exactly critical"
            );
        }
        assert_eq!(
            p.damping_ratio() > 1.0,
            zeta > 1.0,
            "ζ = {zeta}: {}",
            p.damping_ratio()
        );
        let duration = 20.0;
        let sol = jetflex::rod::solve(&p, reference.f, reference.psi, false, 1.0, duration);
        let rk4 = reference.run(1.0, duration, 1e-5);
        let worst = rk4
            .samples
            .iter()
            .map(|&(t, th)| (sol.state_at(t).0 - th).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-7, "ζ = {zeta}: θ differs by up to {worst:e} rad");
        assert!(
            rk4.ups.len() >= 3,
            "ζ = {zeta}: the rod must oscillate ({} crossings)",
            rk4.ups.len()
        );
        assert_eq!(sol.events.up.len(), rk4.ups.len(), "ζ = {zeta}");
        assert_extrema_match(&format!("ζ = {zeta}"), &sol.events.extrema, &rk4.samples);
        for (a, b) in sol.events.up.iter().zip(&rk4.ups) {
            assert!(
                (a - b).abs() < 1e-8,
                "ζ = {zeta}: crossing at {a} s, RK4 {b} s"
            );
        }
        eprintln!(
            "ζ = {zeta}: {} crossings, worst |Δθ| {worst:.1e} rad, period {:.5} s",
            rk4.ups.len(),
            rk4.ups[2] - rk4.ups[1]
        );
    }
}
