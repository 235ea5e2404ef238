//! The jet-force system: the thrust F = ρ·q²/A and the hysteresis switch that decides which side
//! the jet blows to. Pure state machines and numbers; no Rapier types.

mod switch;

pub use switch::{JetSide, JetSwitch};

use crate::actuator::ActuatorParams;

/// Default air density ρ (kg/m³): dry air at about 20 °C and 1 atm (defined with the actuator's
/// parameters, which Table II's release law is fitted with).
pub use crate::actuator::AIR_DENSITY;

/// One actuator's jet: constant thrust magnitude at the current flow, and its switch.
#[derive(Clone, Debug, PartialEq)]
pub struct Jet {
    /// Thrust magnitude F = ρ·q²/A (N).
    pub thrust: f64,
    /// Flow through the actuator q (m³/s).
    pub flow: f64,
    /// The side switch (holds Ψ(q)).
    pub switch: JetSwitch,
    /// The flow is inside the actuator's stall band: no thrust, switch frozen.
    pub stalled: bool,
    /// The open and the closed channel's shares of the flow (-): (1, 0) for a rigid sealed
    /// wall, the free wall's split with one, (½, ½) in a scene's stall band (both vent).
    pub shares: (f64, f64),
    /// Chord angle at the last update (rad).
    last_theta: f64,
    /// Thrust planned for the coming step, in units of F: s, or the blend of the two sides when
    /// the switch is expected inside the step (see [`Self::update`]).
    planned: f64,
    /// What the last step's plan fell short of the thrust the switch actually called for, in
    /// units of F; added to the coming step.
    owed: f64,
}

impl Jet {
    /// The jet of an actuator with parameters `p` at flow `q` (m³/s) and air density `rho`
    /// (kg/m³), starting from chord angle `theta0` (rad). Inside `stall_band` (m³/s, inclusive)
    /// the free wall is held at the centre (Fig. 12 of the paper): both channels vent, the
    /// lateral thrusts cancel and the switch is frozen.
    pub fn new(
        p: &ActuatorParams,
        rho: f64,
        q: f64,
        stall_band: Option<(f64, f64)>,
        theta0: f64,
    ) -> Self {
        let stalled = stall_band.is_some_and(|(lo, hi)| (lo..=hi).contains(&q));
        let (thrust, shares) = thrust_and_shares(p, rho, q, stalled);
        Self {
            thrust,
            flow: q,
            switch: JetSwitch::new(p.hysteresis.psi(q), theta0),
            stalled,
            shares,
            last_theta: theta0,
            planned: 0.0,
            owed: 0.0,
        }
        .planning()
    }

    /// Changes the flow (m³/s), e.g. when a supply follows a schedule: the thrust, Ψ(q) and the
    /// stall state follow; the side the jet blows to is kept.
    pub fn set_flow(
        &mut self,
        p: &ActuatorParams,
        rho: f64,
        q: f64,
        stall_band: Option<(f64, f64)>,
    ) {
        self.stalled = stall_band.is_some_and(|(lo, hi)| (lo..=hi).contains(&q));
        (self.thrust, self.shares) = thrust_and_shares(p, rho, q, self.stalled);
        self.flow = q;
        self.switch.set_psi(p.hysteresis.psi(q));
    }

    /// Updates the switch with the chord angle θ (rad) at the end of a time step and returns
    /// [`Self::step_thrust`] for the next one. A stalled jet neither switches nor pushes.
    ///
    /// A stepped simulation sees θ only at the ends of its steps. Switching only there would
    /// make the jet up to a step late and lock the period to whole numbers of steps, a
    /// frequency error of order dt/T (0.1–0.7% at dt = 1–4 ms for Model A). Instead the jet
    /// switches inside the step, by its impulse:
    /// - the plan: when θ, extrapolated linearly from the last two angles, will cross the
    ///   threshold within the coming step at a fraction φ of it, the step's thrust is the blend
    ///   φ·s + (1 − φ)·(−s) of the two sides (never more than F);
    /// - the account: once the step is done, the switch decides on the real θ, and the crossing
    ///   is placed by linear interpolation between the step's two angles; what the plan
    ///   delivered differently from that (a second-order residue when the plan was right, a
    ///   whole side's worth when θ turned back short of Ψ) is added to the next step.
    pub fn update(&mut self, theta: f64) -> f64 {
        if self.stalled {
            self.owed = 0.0;
        } else {
            let before = self.switch.side();
            let after = self.switch.update(theta);
            let ideal = if after != before {
                let phi = self.crossing(after_threshold(after, self.switch.psi()), theta);
                before.sign() * phi + after.sign() * (1.0 - phi)
            } else {
                after.sign()
            };
            self.owed = ideal - self.planned;
        }
        let previous = std::mem::replace(&mut self.last_theta, theta);
        *self = self.clone().planning_from(previous);
        self.step_thrust()
    }

    /// Signed thrust to apply over the coming step (N): F times the plan and what the last step
    /// owed, positive toward +θ; 0 when stalled.
    pub fn step_thrust(&self) -> f64 {
        self.thrust * (self.planned + self.owed)
    }

    /// Fraction of the step from `last_theta` to `theta` at which θ passed `threshold`.
    fn crossing(&self, threshold: f64, theta: f64) -> f64 {
        let span = theta - self.last_theta;
        if span == 0.0 {
            return 0.0;
        }
        ((threshold - self.last_theta) / span).clamp(0.0, 1.0)
    }

    /// The plan for a step after a standstill (no extrapolation).
    fn planning(self) -> Self {
        let theta = self.last_theta;
        self.planning_from(theta)
    }

    /// The plan for the coming step, θ extrapolated from `previous` through `last_theta`.
    fn planning_from(mut self, previous: f64) -> Self {
        if self.stalled {
            self.planned = 0.0;
            return self;
        }
        let side = self.switch.side();
        let predicted = 2.0 * self.last_theta - previous;
        let mut probe = self.switch;
        self.planned = if probe.update(predicted) != side {
            let phi = {
                let span = predicted - self.last_theta;
                let threshold = after_threshold(probe.side(), self.switch.psi());
                if span == 0.0 {
                    0.0
                } else {
                    ((threshold - self.last_theta) / span).clamp(0.0, 1.0)
                }
            };
            side.sign() * phi - side.sign() * (1.0 - phi)
        } else {
            side.sign()
        };
        self
    }
}

/// The thrust (N) at flow `q` and the channels' shares (open, closed) of it: none and half each
/// when `stalled` by a scene's band (the wall held at the centre), otherwise the actuator's,
/// its free wall's equilibrium solved once (a scheduled supply sets the flow every step).
fn thrust_and_shares(p: &ActuatorParams, rho: f64, q: f64, stalled: bool) -> (f64, (f64, f64)) {
    if stalled {
        (0.0, (0.5, 0.5))
    } else {
        let (thrust, split) = p.thrust_and_split(rho, q);
        (thrust, split.shares())
    }
}

/// The threshold whose crossing switches the jet to `after`: +Ψ for Negative, −Ψ for Positive.
fn after_threshold(after: JetSide, psi: f64) -> f64 {
    -after.sign() * psi
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::{Preset, lpm_to_m3s};

    #[test]
    fn thrust_is_rho_q_squared_over_a() {
        let p = Preset::D.params();
        let j = Jet::new(&p, 1.2, lpm_to_m3s(60.0), None, 1.0);
        // 1.2 · (1e-3)² / 2.8e-5
        assert!((j.thrust - 1.2e-6 / 2.8e-5).abs() < 1e-15);
        assert!((j.switch.psi() - 35f64.to_radians()).abs() < 1e-12);
        assert_eq!(
            j.switch.side(),
            JetSide::Negative,
            "opposes the initial bend"
        );
    }

    /// A jet at Ψ = 35° fed θ rising 0.16 rad per step from −0.2 rad; returns it and the last
    /// angle fed, the first whose linear extrapolation passes Ψ.
    fn rising() -> (Jet, f64) {
        let p = Preset::D.params();
        let mut j = Jet::new(&p, 1.2, lpm_to_m3s(60.0), None, -0.2);
        let (f, psi) = (j.thrust, j.switch.psi());
        let mut theta = -0.2;
        while theta + 0.16 < psi {
            theta += 0.16;
            // Ψ out of reach of the coming step: plain thrust.
            let s = j.update(theta);
            if theta + 0.16 < psi {
                assert_eq!(s, f);
            }
        }
        (j, theta)
    }

    #[test]
    fn a_switch_inside_a_step_blends_the_two_sides() {
        let (mut j, theta) = rising();
        let (f, psi) = (j.thrust, j.switch.psi());
        // Ψ will be crossed a fraction φ into the coming step: φ at +F, 1 − φ at −F.
        let phi = (psi - theta) / 0.16;
        assert!((j.step_thrust() - f * (2.0 * phi - 1.0)).abs() < 1e-12 * f);
        // It crossed exactly as planned: nothing owed, plain −F after.
        let s = j.update(theta + 0.16);
        assert_eq!(j.switch.side(), JetSide::Negative);
        assert!((s + f).abs() < 1e-12 * f, "{s}");
    }

    #[test]
    fn a_plan_that_did_not_happen_is_made_up() {
        let (mut j, theta) = rising();
        let f = j.thrust;
        let planned = j.step_thrust();
        // θ turned back short of Ψ: the step should have been +F all through.
        let s = j.update(theta - 0.01);
        assert_eq!(j.switch.side(), JetSide::Positive);
        // The impulse over the two steps is that of two steps at +F.
        assert!(
            ((planned + s) - 2.0 * f).abs() < 1e-12 * f,
            "{planned} + {s}"
        );
    }

    #[test]
    fn a_stalled_jet_never_pushes() {
        let p = Preset::D.params();
        let q = lpm_to_m3s(45.0);
        let mut j = Jet::new(&p, 1.2, q, Some((lpm_to_m3s(40.0), lpm_to_m3s(50.0))), 1.0);
        assert_eq!(j.update(-1.0), 0.0);
        assert_eq!(j.step_thrust(), 0.0);
    }

    #[test]
    fn a_new_flow_sets_the_thrust_psi_and_stall_and_keeps_the_side() {
        // Model D: Ψ = 21° at 30 L/min, 35° at 60 L/min (Table II), A = 2.80e-5 m².
        let p = Preset::D.params();
        let band = Some((lpm_to_m3s(40.0), lpm_to_m3s(50.0)));
        let mut j = Jet::new(&p, 1.2, lpm_to_m3s(60.0), band, 1.0);
        assert_eq!(j.switch.side(), JetSide::Negative);
        j.set_flow(&p, 1.2, lpm_to_m3s(30.0), band);
        // 1.2 · (0.5e-3)² / 2.8e-5
        assert!(
            (j.thrust - 1.2 * 0.25e-6 / 2.8e-5).abs() < 1e-15,
            "{}",
            j.thrust
        );
        assert!((j.switch.psi() - 21f64.to_radians()).abs() < 1e-12);
        assert_eq!(j.flow, lpm_to_m3s(30.0));
        assert!(!j.stalled);
        assert_eq!(j.switch.side(), JetSide::Negative, "the side is kept");
        j.set_flow(&p, 1.2, lpm_to_m3s(45.0), band);
        assert!(j.stalled && j.thrust == 0.0, "inside the stall band");
        j.set_flow(&p, 1.2, lpm_to_m3s(55.0), band);
        assert!(!j.stalled && j.thrust > 0.0, "out of it again");
    }
}
