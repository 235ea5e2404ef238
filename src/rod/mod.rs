//! The rod engine: the paper's 1-DOF model I θ'' + c θ' + k θ = s·F·l solved in closed form.
//!
//! Between switches s is constant and the equation is linear with constant coefficients: with
//! θₑ = F·l/k and x = θ − s·θₑ, x'' + 2σx' + ω₀²x = 0 (σ = c/2I, ω₀² = k/I), whose solution is
//! exact (underdamped, critically damped or overdamped). Each switching instant θ = ±Ψ and each
//! zero crossing is located by bisection on a bracket inside which θ is monotonic (between two
//! extrema of the closed form), to the last bit of the time. Frequencies come from those exact
//! crossing times, so they do not depend on how densely the output is sampled.
//!
//! Owns numbers only: no Rapier, no rendering.

pub mod start;

use crate::analysis::Events;
use crate::jet::{JetSide, JetSwitch};

/// The rod's constant coefficients for one actuator at one flow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RodModel {
    /// σ = c / 2I (1/s).
    pub sigma: f64,
    /// ω₀² = k / I (1/s²).
    pub omega0_sq: f64,
    /// θₑ = F·l/k (rad): the static bend the jet alone holds; 0 when stalled or without flow.
    pub theta_e: f64,
}

/// One stretch of constant s: x(τ) = θ(t₀+τ) − s·θₑ from (x₀, v₀).
#[derive(Clone, Copy, Debug)]
struct Piece {
    t0: f64,
    x0: f64,
    v0: f64,
    offset: f64,
    side: JetSide,
}

impl RodModel {
    /// The model for rod parameters, thrust `force` (N, already 0 when stalled).
    pub fn new(p: &crate::actuator::ActuatorParams, force: f64) -> Self {
        Self {
            sigma: p.damping / (2.0 * p.inertia),
            omega0_sq: p.stiffness / p.inertia,
            theta_e: force * p.length / p.stiffness,
        }
    }

    fn omega_d_sq(&self) -> f64 {
        self.omega0_sq - self.sigma * self.sigma
    }

    /// (x, v) at τ after (x₀, v₀).
    fn eval(&self, x0: f64, v0: f64, tau: f64) -> (f64, f64) {
        let s = self.sigma;
        let wd2 = self.omega_d_sq();
        let e = (-s * tau).exp();
        if wd2 > 0.0 {
            let wd = wd2.sqrt();
            let (sn, cs) = (wd * tau).sin_cos();
            let b = (v0 + s * x0) / wd;
            let x = e * (x0 * cs + b * sn);
            let w = -(s * v0 + self.omega0_sq * x0) / wd;
            (x, e * (v0 * cs + w * sn))
        } else if wd2 == 0.0 {
            let b = v0 + s * x0;
            (e * (x0 + b * tau), e * (b - s * (x0 + b * tau)))
        } else {
            let q = (-wd2).sqrt();
            let (r1, r2) = (-s + q, -s - q);
            let c1 = (v0 - r2 * x0) / (r1 - r2);
            let c2 = x0 - c1;
            let (e1, e2) = ((r1 * tau).exp(), (r2 * tau).exp());
            (c1 * e1 + c2 * e2, c1 * r1 * e1 + c2 * r2 * e2)
        }
    }

    /// Times τ > 0 (increasing) at which v = 0, up to `horizon`: the ends of the monotonic
    /// stretches of x. Overdamped and critical motion has at most one.
    fn extrema(&self, x0: f64, v0: f64, horizon: f64, out: &mut Vec<f64>) {
        out.clear();
        let s = self.sigma;
        let wd2 = self.omega_d_sq();
        if wd2 > 0.0 {
            let wd = wd2.sqrt();
            let w = -(s * v0 + self.omega0_sq * x0) / wd;
            // v ∝ v₀ cos φ + w sin φ = 0 at φ = atan2(−v₀, w) + kπ.
            let pi = std::f64::consts::PI;
            let mut phi = (-v0).atan2(w).rem_euclid(pi);
            if phi <= 1e-12 {
                phi += pi;
            }
            loop {
                let tau = phi / wd;
                if tau > horizon {
                    break;
                }
                out.push(tau);
                phi += pi;
            }
        } else {
            // Bisection for the single sign change of v, if any, on [0, horizon].
            let v_at = |t: f64| self.eval(x0, v0, t).1;
            let (mut lo, mut hi) = (0.0, horizon);
            // v(0) is v₀ exactly; the closed form evaluated at τ = 0 can round it to ±10⁻¹⁷ when
            // v₀ = 0, and a rod starting at rest would get a spurious extremum at τ ≈ 10⁻¹⁶.
            let (vl, vh) = (v0, v_at(hi));
            if vl == 0.0 || vl.signum() == vh.signum() {
                return;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if v_at(mid).signum() == vl.signum() {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            out.push(hi);
        }
    }
}

/// Finds the first τ in (a, b] at which `f(τ)` (monotonic on [a, b]) reaches `target` in the
/// direction `up`, to machine precision. `None` if it does not.
fn bracket_root(f: &impl Fn(f64) -> f64, a: f64, b: f64, target: f64, up: bool) -> Option<f64> {
    let reached = |v: f64| if up { v >= target } else { v <= target };
    if !reached(f(b)) {
        return None;
    }
    let (mut lo, mut hi) = (a, b);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return Some(hi);
        }
        if reached(f(mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
}

/// The exact solution of one actuator's rod over a run.
#[derive(Clone, Debug)]
pub struct RodSolution {
    /// Switch instants (s).
    pub switches: Vec<f64>,
    /// Crossings, extrema and end of the chord angle, exact.
    pub events: Events,
    model: RodModel,
    pieces: Vec<Piece>,
}

impl RodSolution {
    /// Chord angle θ (rad), angular velocity (rad/s) and jet side at time `t` (s).
    pub fn state_at(&self, t: f64) -> (f64, f64, JetSide) {
        let i = self.pieces.partition_point(|p| p.t0 <= t).saturating_sub(1);
        let p = self.pieces[i];
        let (x, v) = self.model.eval(p.x0, p.v0, t - p.t0);
        (x + p.offset, v, p.side)
    }
}

/// Solves the rod from `theta0` (rad) at rest for `duration` (s). `force` is the thrust
/// magnitude (N; 0 when stalled), `psi` the switching angle (rad, ≥ 0), `frozen` true when the
/// switch must not change (stall band).
pub fn solve(
    p: &crate::actuator::ActuatorParams,
    force: f64,
    psi: f64,
    frozen: bool,
    theta0: f64,
    duration: f64,
) -> RodSolution {
    solve_limited(p, force, psi, frozen, theta0, duration, usize::MAX)
        .expect("no limit on the switches")
}

/// [`solve`], given up (`None`) once the jet has switched more than `max_switches` times: a
/// switch angle near 0 makes the relay chatter (the switching times pile up at θ = 0, a sliding
/// mode, not an oscillation), and a caller probing many flows bounds its cost with this.
pub fn solve_limited(
    p: &crate::actuator::ActuatorParams,
    force: f64,
    psi: f64,
    frozen: bool,
    theta0: f64,
    duration: f64,
    max_switches: usize,
) -> Option<RodSolution> {
    let model = RodModel::new(p, force);
    // The initial side opposes the bend, so feeding θ₀ to the switch could never flip it.
    let mut switch = JetSwitch::new(psi, theta0);
    let mut sol = RodSolution {
        switches: Vec::new(),
        events: Events::starting(theta0),
        model,
        pieces: Vec::new(),
    };
    let (mut t, mut theta, mut omega) = (0.0, theta0, 0.0);
    let mut ext = Vec::new();
    loop {
        let side = switch.side();
        let s = side.sign();
        let offset = s * model.theta_e;
        let (x0, v0) = (theta - offset, omega);
        sol.pieces.push(Piece {
            t0: t,
            x0,
            v0,
            offset,
            side,
        });
        let horizon = duration - t;
        model.extrema(x0, v0, horizon, &mut ext);
        ext.push(horizon);
        let th = |tau: f64| model.eval(x0, v0, tau).0 + offset;
        // The switch that ends this piece: θ ≥ +Ψ going up (s = +1), θ ≤ −Ψ going down. With
        // Ψ = 0 the switch needs θ strictly past 0 (see `JetSwitch`).
        let up = s > 0.0;
        let target = psi.max(f64::MIN_POSITIVE) * s;
        let mut a = 0.0;
        let mut end = None;
        for &b in &ext {
            let (ya, yb) = (th(a), th(b));
            if !frozen {
                if let Some(r) = bracket_root(&th, a, b, target, up) {
                    end = Some(r);
                }
            }
            let stop = end.unwrap_or(b);
            let y_stop = if end.is_some() { target } else { yb };
            // Zero crossings inside [a, stop] (θ is monotonic there).
            if ya < 0.0 && y_stop >= 0.0 {
                if let Some(r) = bracket_root(&th, a, stop, 0.0, true) {
                    sol.events.up.push(t + r);
                    sol.events.zeros.push(t + r);
                }
            } else if ya >= 0.0 && y_stop < 0.0 {
                if let Some(r) = bracket_root(&th, a, stop, 0.0, false) {
                    sol.events.zeros.push(t + r);
                }
            }
            if end.is_some() {
                break;
            }
            if b < horizon {
                sol.events.extrema.push((t + b, yb));
            }
            a = b;
        }
        match end {
            Some(r) => {
                let (x, v) = model.eval(x0, v0, r);
                t += r;
                theta = x + offset;
                omega = v;
                // The bisection leaves θ at the threshold to the last bit; feed the switch the
                // threshold itself so it flips exactly once.
                switch.update(if up {
                    theta.max(target)
                } else {
                    theta.min(target)
                });
                sol.switches.push(t);
                if sol.switches.len() > max_switches {
                    return None;
                }
            }
            None => {
                sol.events.finish(duration, th(horizon));
                return Some(sol);
            }
        }
    }
}
