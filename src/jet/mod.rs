//! The jet-force system: the thrust F = ρ·q²/A and the hysteresis switch that decides which side
//! the jet blows to. Pure state machines and numbers; no Rapier types.

mod switch;

pub use switch::{JetSide, JetSwitch};

use crate::actuator::ActuatorParams;

/// Default air density ρ (kg/m³): dry air at about 20 °C and 1 atm.
pub const AIR_DENSITY: f64 = 1.2;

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
        Self {
            thrust: if stalled { 0.0 } else { p.thrust(rho, q) },
            flow: q,
            switch: JetSwitch::new(p.hysteresis.psi(q), theta0),
            stalled,
        }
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
        self.thrust = if self.stalled { 0.0 } else { p.thrust(rho, q) };
        self.flow = q;
        self.switch.set_psi(p.hysteresis.psi(q));
    }

    /// Updates the switch with the current chord angle θ (rad) and returns the signed thrust
    /// s·F (N): positive pushes toward +θ. A stalled jet neither switches nor pushes.
    pub fn update(&mut self, theta: f64) -> f64 {
        if self.stalled {
            return 0.0;
        }
        self.switch.update(theta).sign() * self.thrust
    }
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
}
