//! Whether an actuator runs at a flow, on the paper's rod: does it keep oscillating from its
//! initial bend, does it start from rest (θ₀ = 0), the lowest flow from which it starts from rest,
//! and the smallest initial bend that keeps it going where it does not.
//!
//! A relay oscillator with hysteresis has a stable rest (the bend the jet holds, θ_s) beside its
//! limit cycle; which one a run ends on depends on where it starts. From rest the jet pushes the
//! rod toward +θ and it overshoots θ_s by the step response's peak, about 2·θ_s·(1 − πζ/2): it
//! starts only if that reaches Ψ. Past the start, it sustains only if the work the switch does
//! per cycle, 4·F·l·Ψ, beats what the damper takes, π·c·ω·a² at an amplitude a ≥ Ψ (the
//! describing function's a² = 4F·l·Ψ/(π·c·ω)). Here both are decided by the closed-form rod itself
//! ([`super::solve`]), not by those estimates: an oscillation is sustained when the jet still
//! switches in the last quarter of [`DURATION`].
//!
//! Numbers only: the caller gives the thrust and Ψ at each flow.

use crate::actuator::{ActuatorParams, lpm_to_m3s};

/// Simulated time of each verdict (s).
pub const DURATION: f64 = 20.0;
/// The largest initial bend looked at (degrees): the scene format's limit.
pub const MAX_BEND_DEG: f64 = 80.0;
/// The highest flow the start-up threshold is looked for up to (L/min).
pub const MAX_START_FLOW_LPM: f64 = 400.0;

/// What the rod does at one flow.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Startup {
    /// The flow (L/min).
    pub flow_lpm: f64,
    /// The initial bend it was judged from (degrees).
    pub initial_bend_deg: f64,
    /// It keeps oscillating from its initial bend.
    pub sustains: bool,
    /// It starts oscillating from rest (θ₀ = 0, straight).
    pub starts_from_rest: bool,
    /// The lowest flow (L/min, to 0.1) from which it starts from rest, searched up from
    /// 1 L/min to [`MAX_START_FLOW_LPM`]; `None` if none does.
    pub start_flow_lpm: Option<f64>,
    /// Where it does not start from rest: the smallest initial bend (degrees, to 0.1) from which
    /// it sustains at this flow; `None` if it starts from rest, or if no bend up to
    /// [`MAX_BEND_DEG`] does.
    pub min_bend_deg: Option<f64>,
}

/// Switches per undamped natural period beyond which the relay is chattering, not oscillating
/// (a limit cycle switches twice a period, at a frequency near the natural one).
pub const CHATTER_SWITCHES_PER_PERIOD: f64 = 20.0;

/// Whether the rod with parameters `p`, thrust `force` (N) and switching angle `psi` (rad) keeps
/// switching to the end of [`DURATION`] from `theta0` (rad) at rest. A relay that chatters
/// (more than [`CHATTER_SWITCHES_PER_PERIOD`] switches a period, as Ψ → 0 makes it) holds the rod
/// still at θ = 0: not sustained.
pub fn sustains(p: &ActuatorParams, force: f64, psi: f64, theta0: f64) -> bool {
    if force <= 0.0 {
        return false;
    }
    let periods = DURATION * p.natural_frequency();
    let cap = (CHATTER_SWITCHES_PER_PERIOD * periods).ceil() as usize + 16;
    match super::solve_limited(p, force, psi, false, theta0, DURATION, cap) {
        Some(sol) => sol.switches.last().is_some_and(|&t| t >= 0.75 * DURATION),
        None => false,
    }
}

/// The first x in (0, `max`] at which `holds` turns true, to 0.1 (rounded up): scanned up from 1
/// in steps of 1, then bisected between the last step that failed and the first that held;
/// `None` if none does.
fn first_from_zero(max: f64, holds: impl Fn(f64) -> bool) -> Option<f64> {
    let mut lo = 0.0;
    let mut x = 1.0;
    while x <= max {
        if holds(x) {
            let mut hi = x;
            while hi - lo > 0.05 {
                let mid = 0.5 * (lo + hi);
                if holds(mid) { hi = mid } else { lo = mid }
            }
            return Some((hi * 10.0).ceil() / 10.0);
        }
        lo = x;
        x += 1.0;
    }
    None
}

/// The rod of `p` at flow `flow_lpm` (L/min), air density `rho` (kg/m³), from initial bend
/// `theta0` (rad). `stalled(q)` says whether the jet is stalled at flow `q` (m³/s), where it has
/// no thrust.
pub fn startup(
    p: &ActuatorParams,
    rho: f64,
    flow_lpm: f64,
    theta0: f64,
    stalled: &dyn Fn(f64) -> bool,
) -> Startup {
    let at = |lpm: f64, theta0: f64| {
        let q = lpm_to_m3s(lpm);
        let force = if stalled(q) { 0.0 } else { p.thrust(rho, q) };
        sustains(p, force, p.hysteresis.psi(q), theta0)
    };
    let sustains_here = at(flow_lpm, theta0);
    let starts = at(flow_lpm, 0.0);
    let start_flow_lpm = first_from_zero(MAX_START_FLOW_LPM, |lpm| at(lpm, 0.0));
    let min_bend_deg = if starts {
        None
    } else {
        first_from_zero(MAX_BEND_DEG, |deg| at(flow_lpm, deg.to_radians()))
    };
    Startup {
        flow_lpm,
        initial_bend_deg: theta0.to_degrees(),
        sustains: sustains_here,
        starts_from_rest: starts,
        start_flow_lpm,
        min_bend_deg,
    }
}

/// The flows scanned for a free wall's stop band (L/min): [`FREE_WALL_SCAN_LPM`]`.0` to `.1`.
pub const FREE_WALL_SCAN_LPM: (f64, f64) = (5.0, 150.0);

/// Whether flow `flow_lpm` (L/min) is in the free wall's stop band of `p`: the flap is lifted
/// off its seat there, the rod with a rigid sealed wall sustains from `theta0` (rad) and the rod
/// with the free wall's split does not. False without a free wall. The low-flow edge where even
/// the rigid wall does not sustain (Model B at 20 L/min) is not the wall's doing and not in it.
pub fn in_free_wall_band(p: &ActuatorParams, rho: f64, flow_lpm: f64, theta0: f64) -> bool {
    let Some(_) = &p.free_wall else { return false };
    let q = lpm_to_m3s(flow_lpm);
    let psi = p.hysteresis.psi(q);
    let rigid = ActuatorParams {
        free_wall: None,
        ..p.clone()
    };
    p.split(rho, q).lift > 0.0
        && sustains(&rigid, rigid.thrust(rho, q), psi, theta0)
        && !sustains(p, p.thrust(rho, q), psi, theta0)
}

/// The free wall's stop bands of `p` from `theta0` (rad) within `lo_lpm ..= hi_lpm`: each
/// `(from, to)` in L/min (to 0.1, from a 1 L/min scan with its edges bisected) where
/// [`in_free_wall_band`] holds. A band reaching `hi_lpm` may run on past it. Empty without a
/// free wall or where it never stalls.
pub fn free_wall_bands(
    p: &ActuatorParams,
    rho: f64,
    theta0: f64,
    lo_lpm: f64,
    hi_lpm: f64,
) -> Vec<(f64, f64)> {
    if p.free_wall.is_none() || hi_lpm.is_nan() || lo_lpm.is_nan() || hi_lpm <= lo_lpm {
        return Vec::new();
    }
    let held = |q: f64| in_free_wall_band(p, rho, q, theta0);
    // The edge between a flow `out` outside the band and `inn` inside it, to 0.05 L/min.
    let edge = |mut out: f64, mut inn: f64| {
        while (inn - out).abs() > 0.05 {
            let m = 0.5 * (out + inn);
            if held(m) { inn = m } else { out = m }
        }
        (inn * 10.0).round() / 10.0
    };
    let n = (hi_lpm - lo_lpm).ceil() as usize;
    let qs: Vec<f64> = (0..=n).map(|i| (lo_lpm + i as f64).min(hi_lpm)).collect();
    let inside: Vec<bool> = qs.iter().map(|&q| held(q)).collect();
    let mut bands = Vec::new();
    let mut i = 0;
    while i <= n {
        if !inside[i] {
            i += 1;
            continue;
        }
        let start = if i == 0 {
            qs[0]
        } else {
            edge(qs[i - 1], qs[i])
        };
        let mut j = i;
        while j < n && inside[j + 1] {
            j += 1;
        }
        let end = if j == n {
            qs[n]
        } else {
            edge(qs[j + 1], qs[j])
        };
        bands.push((start, end));
        i = j + 1;
    }
    bands
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::Preset;

    /// An independent reference: the rod integrated by RK4 at 0.05 ms with the switch sampled
    /// every step (no closed form, no event location), over the same duration.
    fn rk4_sustains(p: &ActuatorParams, force: f64, psi: f64, theta0: f64) -> bool {
        let dt = 5e-5;
        let (mut th, mut om) = (theta0, 0.0);
        let mut s: f64 = if theta0 > 0.0 { -1.0 } else { 1.0 };
        let mut last_switch = 0.0;
        let acc = |th: f64, om: f64, s: f64| {
            (s * force * p.length - p.stiffness * th - p.damping * om) / p.inertia
        };
        let n = (DURATION / dt) as usize;
        for i in 0..n {
            let (k1t, k1o) = (om, acc(th, om, s));
            let (k2t, k2o) = (
                om + 0.5 * dt * k1o,
                acc(th + 0.5 * dt * k1t, om + 0.5 * dt * k1o, s),
            );
            let (k3t, k3o) = (
                om + 0.5 * dt * k2o,
                acc(th + 0.5 * dt * k2t, om + 0.5 * dt * k2o, s),
            );
            let (k4t, k4o) = (om + dt * k3o, acc(th + dt * k3t, om + dt * k3o, s));
            th += dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
            om += dt / 6.0 * (k1o + 2.0 * k2o + 2.0 * k3o + k4o);
            if (s > 0.0 && th >= psi) || (s < 0.0 && th <= -psi) {
                s = -s;
                last_switch = (i + 1) as f64 * dt;
            }
        }
        last_switch >= 0.75 * DURATION
    }

    #[test]
    fn model_b_at_20_lpm_does_not_sustain_from_the_papers_bend_and_an_rk4_agrees() {
        let p = Preset::B.params();
        let q = lpm_to_m3s(20.0);
        let (f, psi) = (p.thrust(1.2, q), p.hysteresis.psi(q));
        assert!((psi.to_degrees() - 10.0).abs() < 1e-9, "Table II's point");
        assert!(!sustains(&p, f, psi, 1.0));
        assert!(!rk4_sustains(&p, f, psi, 1.0));
        // The describing function's reason: 4F·l/(π·c·ω) < Ψ (the amplitude the switch can hold
        // is below the angle it needs to switch).
        let w = (p.stiffness / p.inertia).sqrt();
        let a = 4.0 * f * p.length / (std::f64::consts::PI * p.damping * w);
        assert!(a < psi, "{}° < {}°", a.to_degrees(), psi.to_degrees());
        // With 1.4× the thrust (past the 1.28× the estimate asks), it sustains, by both.
        assert!(sustains(&p, 1.4 * f, psi, 1.0));
        assert!(rk4_sustains(&p, 1.4 * f, psi, 1.0));
    }

    #[test]
    fn the_closed_form_and_rk4_agree_on_start_from_rest_across_flows() {
        for preset in Preset::ALL {
            let p = preset.params();
            for lpm in [20.0, 30.0, 55.0, 60.0, 70.0, 90.0] {
                let q = lpm_to_m3s(lpm);
                let (f, psi) = (p.thrust(1.2, q), p.hysteresis.psi(q));
                for theta0 in [0.0, 1.0] {
                    assert_eq!(
                        sustains(&p, f, psi, theta0),
                        rk4_sustains(&p, f, psi, theta0),
                        "Model {} at {lpm} L/min from {theta0} rad",
                        preset.name()
                    );
                }
            }
        }
    }

    #[test]
    fn from_rest_it_starts_only_when_the_step_overshoot_reaches_psi() {
        // The step response from rest peaks at θ_s·(1 + e^(−πζ/√(1−ζ²))): a start needs it ≥ Ψ.
        let p = Preset::A.params();
        let never = |_: f64| false;
        let s = startup(&p, 1.2, 30.0, 1.0, &never);
        assert!(!s.starts_from_rest);
        let x = s.start_flow_lpm.expect("Model A starts at some flow");
        let peak = |lpm: f64| {
            let q = lpm_to_m3s(lpm);
            let th = p.thrust(1.2, q) * p.length / p.stiffness;
            let z = p.damping_ratio();
            (
                th * (1.0 + (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp()),
                p.hysteresis.psi(q),
            )
        };
        let (pk, psi) = peak(x + 0.2);
        assert!(
            pk >= psi,
            "just above the threshold the overshoot reaches Ψ"
        );
        let (pk, psi) = peak(x - 0.2);
        assert!(pk < psi, "just below it does not");
        assert!(startup(&p, 1.2, x + 0.2, 0.0, &never).starts_from_rest);
        // Below it, a bend is needed: the one found sustains, a degree less does not.
        let b = s.min_bend_deg.expect("a bend sustains Model A at 30 L/min");
        let q = lpm_to_m3s(30.0);
        let (f, psi) = (p.thrust(1.2, q), p.hysteresis.psi(q));
        assert!(sustains(&p, f, psi, b.to_radians()));
        assert!(!sustains(&p, f, psi, (b - 1.0).to_radians()));
    }

    #[test]
    fn a_stalled_flow_has_no_thrust_and_does_not_run() {
        let p = Preset::D.params();
        let all = |_: f64| true;
        let s = startup(&p, 1.2, 60.0, 1.0, &all);
        assert!(!s.sustains && !s.starts_from_rest);
        assert_eq!((s.start_flow_lpm, s.min_bend_deg), (None, None));
    }

    #[test]
    fn a_chattering_relay_is_not_an_oscillation_and_ends() {
        // 900 L/min through a 0.1 mm² channel: below the table the law takes Ψ to 0, where the
        // relay switches at every crossing of θ = 0 faster and faster. It must end, and say no.
        let mut p = Preset::A.params();
        p.channel_area = 1e-7;
        p.hysteresis = p
            .hysteresis
            .with_law(1.2, p.length, p.channel_area, p.stiffness);
        let q = lpm_to_m3s(1.0);
        assert_eq!(p.hysteresis.psi(q), 0.0);
        assert!(!sustains(&p, p.thrust(1.2, q), 0.0, 0.0));
        let s = startup(&p, 1.2, 900.0, 1.0, &|_| false);
        assert!(s.start_flow_lpm.is_some_and(|x| x > 1.0), "{s:?}");
    }

    #[test]
    fn the_threshold_search_finds_the_first_x_to_a_tenth() {
        let x = first_from_zero(100.0, |x| x >= 12.34).unwrap();
        assert!((12.34..=12.44).contains(&x), "{x}");
        assert_eq!(first_from_zero(100.0, |x| x >= 0.5), Some(0.5));
        assert_eq!(first_from_zero(10.0, |x| x > 10.5), None);
    }
}
