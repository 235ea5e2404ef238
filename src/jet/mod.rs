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
}

impl Jet {
    /// The jet of an actuator with parameters `p` at flow `q` (m³/s) and air density `rho`
    /// (kg/m³), starting from chord angle `theta0` (rad).
    pub fn new(p: &ActuatorParams, rho: f64, q: f64, theta0: f64) -> Self {
        Self {
            thrust: p.thrust(rho, q),
            flow: q,
            switch: JetSwitch::new(p.hysteresis.psi(q), theta0),
        }
    }

    /// Updates the switch with the current chord angle θ (rad) and returns the signed torque
    /// factor s·F (N): positive pushes toward +θ.
    pub fn update(&mut self, theta: f64) -> f64 {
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
        let j = Jet::new(&p, 1.2, lpm_to_m3s(60.0), 1.0);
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
