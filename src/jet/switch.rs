//! The hysteresis switch (Fig. 1–2 of the paper): the free wall flips, and the jet changes side,
//! only once the bend passes ±Ψ.

/// Which way the jet pushes the actuator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JetSide {
    /// Thrust toward +θ (s = +1).
    Positive,
    /// Thrust toward −θ (s = −1).
    Negative,
}

impl JetSide {
    /// s = ±1.
    pub fn sign(self) -> f64 {
        match self {
            Self::Positive => 1.0,
            Self::Negative => -1.0,
        }
    }
}

/// s → −1 when θ ≥ +Ψ, s → +1 when θ ≤ −Ψ, otherwise unchanged.
///
/// When Ψ = 0 the two conditions overlap at θ = 0; there the switch keeps its side (it flips
/// only on θ > 0 or θ < 0), so it cannot chatter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JetSwitch {
    psi: f64,
    side: JetSide,
}

impl JetSwitch {
    /// A switch with threshold `psi` (rad, ≥ 0) whose initial side opposes the initial bend
    /// `theta0` (rad): Negative for θ₀ > 0, Positive for θ₀ ≤ 0.
    pub fn new(psi: f64, theta0: f64) -> Self {
        let side = if theta0 > 0.0 {
            JetSide::Negative
        } else {
            JetSide::Positive
        };
        Self {
            psi: psi.max(0.0),
            side,
        }
    }

    /// The threshold Ψ (rad).
    pub fn psi(&self) -> f64 {
        self.psi
    }

    /// Sets the threshold Ψ (rad, clamped at 0), keeping the side.
    pub fn set_psi(&mut self, psi: f64) {
        self.psi = psi.max(0.0);
    }

    /// The current side.
    pub fn side(&self) -> JetSide {
        self.side
    }

    /// Feeds the current chord angle θ (rad) and returns the side after it.
    pub fn update(&mut self, theta: f64) -> JetSide {
        match self.side {
            JetSide::Positive if theta >= self.psi && theta > 0.0 => self.side = JetSide::Negative,
            JetSide::Negative if theta <= -self.psi && theta < 0.0 => self.side = JetSide::Positive,
            _ => {}
        }
        self.side
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initial_side_opposes_the_bend() {
        assert_eq!(JetSwitch::new(0.2, 1.0).side(), JetSide::Negative);
        assert_eq!(JetSwitch::new(0.2, -1.0).side(), JetSide::Positive);
        assert_eq!(JetSwitch::new(0.2, 0.0).side(), JetSide::Positive);
    }

    #[test]
    fn flips_at_plus_psi_going_up() {
        let mut s = JetSwitch::new(0.2, 0.0);
        for theta in [0.0, 0.1, 0.19, 0.199_999] {
            assert_eq!(s.update(theta), JetSide::Positive, "θ = {theta}");
        }
        assert_eq!(s.update(0.2), JetSide::Negative, "θ = +Ψ flips");
    }

    #[test]
    fn flips_at_minus_psi_going_down() {
        let mut s = JetSwitch::new(0.2, 0.5);
        for theta in [0.5, 0.0, -0.1, -0.199_999] {
            assert_eq!(s.update(theta), JetSide::Negative, "θ = {theta}");
        }
        assert_eq!(s.update(-0.2), JetSide::Positive, "θ = −Ψ flips");
        assert_eq!(s.update(-0.3), JetSide::Positive);
    }

    #[test]
    fn keeps_its_side_inside_the_band() {
        // The hysteresis: inside (−Ψ, Ψ) the side depends on history, not on θ.
        let mut up = JetSwitch::new(0.2, -1.0);
        let mut down = JetSwitch::new(0.2, 1.0);
        for theta in [0.15, -0.15, 0.0, 0.05] {
            assert_eq!(up.update(theta), JetSide::Positive);
            assert_eq!(down.update(theta), JetSide::Negative);
        }
    }

    #[test]
    fn no_chatter_when_sitting_exactly_at_the_threshold() {
        let mut s = JetSwitch::new(0.2, 0.0);
        assert_eq!(s.update(0.2), JetSide::Negative);
        for _ in 0..100 {
            assert_eq!(s.update(0.2), JetSide::Negative);
        }
        let mut s = JetSwitch::new(0.2, 1.0);
        assert_eq!(s.update(-0.2), JetSide::Positive);
        for _ in 0..100 {
            assert_eq!(s.update(-0.2), JetSide::Positive);
        }
    }

    #[test]
    fn zero_psi_does_not_chatter_at_zero() {
        let mut s = JetSwitch::new(0.0, 0.0);
        for _ in 0..10 {
            assert_eq!(s.update(0.0), JetSide::Positive);
        }
        assert_eq!(s.update(1e-9), JetSide::Negative);
        for _ in 0..10 {
            assert_eq!(s.update(0.0), JetSide::Negative);
        }
        assert_eq!(s.update(-1e-9), JetSide::Positive);
    }

    #[test]
    fn negative_psi_is_clamped() {
        assert_eq!(JetSwitch::new(-0.5, 0.0).psi(), 0.0);
    }

    #[test]
    fn a_new_psi_moves_the_threshold_and_keeps_the_side() {
        let mut s = JetSwitch::new(0.2, 0.0);
        s.set_psi(0.4);
        assert_eq!(s.psi(), 0.4);
        assert_eq!(s.update(0.3), JetSide::Positive, "0.3 < the new Ψ");
        assert_eq!(s.update(0.4), JetSide::Negative, "θ = the new Ψ flips");
        s.set_psi(-0.1);
        assert_eq!(s.psi(), 0.0, "Ψ is clamped at 0");
        assert_eq!(s.side(), JetSide::Negative, "the side is kept");
    }
}
