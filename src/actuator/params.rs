//! The paper's rod parameters in SI units, and the hysteresis angle Ψ as a function of flow.

/// Converts a flow in litres per minute to m³/s.
pub fn lpm_to_m3s(lpm: f64) -> f64 {
    lpm * 1.0e-3 / 60.0
}

/// Converts a flow in m³/s to litres per minute.
pub fn m3s_to_lpm(q: f64) -> f64 {
    q * 60.0 / 1.0e-3
}

/// Ψ(Q): the chord angle at which the jet switches sides, as a piecewise-linear function of the
/// flow through the actuator.
///
/// Between table points it interpolates linearly; outside the table it extrapolates the nearest
/// end segment linearly (one point: constant); it never returns less than 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Hysteresis {
    /// `(flow (m³/s), Ψ (rad))`, flows strictly increasing.
    points: Vec<(f64, f64)>,
}

impl Hysteresis {
    /// Builds the table from `(flow (m³/s), Ψ (rad))` points. The caller (scene validation)
    /// guarantees at least one point, strictly increasing finite flows and finite Ψ ≥ 0; this is
    /// checked with an `Err` carrying the reason, for library users.
    pub fn new(points: Vec<(f64, f64)>) -> Result<Self, String> {
        if points.is_empty() {
            return Err("needs at least one [flow_lpm, psi_deg] point".into());
        }
        for (i, &(q, psi)) in points.iter().enumerate() {
            if !q.is_finite() || !psi.is_finite() {
                return Err(format!("point {i} is not finite"));
            }
            if psi < 0.0 {
                return Err(format!("point {i} has a negative angle; Ψ must be ≥ 0"));
            }
            if q < 0.0 {
                return Err(format!("point {i} has a negative flow"));
            }
            if i > 0 && q <= points[i - 1].0 {
                return Err(format!(
                    "flows must be strictly increasing (point {i} is not above point {})",
                    i - 1
                ));
            }
        }
        Ok(Self { points })
    }

    /// The table's points, `(flow (m³/s), Ψ (rad))`.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// Whether flow `q` (m³/s) lies outside the table's flows, where [`Self::psi`] extrapolates.
    pub fn extrapolates(&self, q: f64) -> bool {
        let p = &self.points;
        q < p[0].0 || q > p[p.len() - 1].0
    }

    /// Ψ (rad) at flow `q` (m³/s).
    pub fn psi(&self, q: f64) -> f64 {
        let p = &self.points;
        if p.len() == 1 {
            return p[0].1.max(0.0);
        }
        // Segment to use: the one containing q, or the end segment nearest to it.
        let i = match p.iter().position(|&(qi, _)| qi > q) {
            Some(0) => 0,
            Some(i) => i - 1,
            None => p.len() - 2,
        };
        let (q0, y0) = p[i];
        let (q1, y1) = p[i + 1];
        let y = y0 + (y1 - y0) * (q - q0) / (q1 - q0);
        y.max(0.0)
    }
}

/// The paper's rigid-rod model of one actuator (Fig. 2, Table II), SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorParams {
    /// Body length l (m).
    pub length: f64,
    /// Moment of inertia about the base I (kg·m²).
    pub inertia: f64,
    /// Torsional stiffness k (N·m/rad).
    pub stiffness: f64,
    /// Torsional damping c (N·m·s/rad).
    pub damping: f64,
    /// Cross-sectional area of the flow path A (m²).
    pub channel_area: f64,
    /// Switching angle Ψ as a function of flow.
    pub hysteresis: Hysteresis,
}

impl ActuatorParams {
    /// Undamped natural frequency of the rod, sqrt(k/I)/2π (Hz).
    pub fn natural_frequency(&self) -> f64 {
        (self.stiffness / self.inertia).sqrt() / std::f64::consts::TAU
    }

    /// Damped natural frequency of the rod, sqrt(k/I − (c/2I)²)/2π (Hz); 0 when overdamped.
    pub fn damped_frequency(&self) -> f64 {
        let w2 = self.stiffness / self.inertia - (self.damping / (2.0 * self.inertia)).powi(2);
        w2.max(0.0).sqrt() / std::f64::consts::TAU
    }

    /// Damping ratio of the rod, ζ = c / (2·sqrt(k·I)).
    pub fn damping_ratio(&self) -> f64 {
        self.damping / (2.0 * (self.stiffness * self.inertia).sqrt())
    }

    /// Jet thrust F = ρ·q²/A (N) for air density `rho` (kg/m³) and flow `q` (m³/s), Eq. (3).
    pub fn thrust(&self, rho: f64, q: f64) -> f64 {
        rho * q * q / self.channel_area
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Hysteresis {
        Hysteresis::new(vec![(1.0, 0.2), (2.0, 0.4), (4.0, 0.5)]).unwrap()
    }

    #[test]
    fn rod_frequencies_and_damping_ratio() {
        // Model D (Table II): sqrt(k/I)/2π with k = 0.0163 N·m/rad, I = 7.90e-5 kg·m².
        let p = super::super::Preset::D.params();
        let wn = (0.0163f64 / 7.90e-5).sqrt();
        assert!((p.natural_frequency() - wn / std::f64::consts::TAU).abs() < 1e-12);
        let zeta = 2.57e-4 / (2.0 * (0.0163f64 * 7.90e-5).sqrt());
        assert!((p.damping_ratio() - zeta).abs() < 1e-12);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        assert!((p.damped_frequency() - wd / std::f64::consts::TAU).abs() < 1e-12);
    }

    #[test]
    fn psi_interpolates_between_points() {
        let h = table();
        assert_eq!(h.points(), &[(1.0, 0.2), (2.0, 0.4), (4.0, 0.5)]);
        assert!(!h.extrapolates(1.0) && !h.extrapolates(3.0) && !h.extrapolates(4.0));
        assert!(h.extrapolates(0.5) && h.extrapolates(4.5));
        assert!((h.psi(1.0) - 0.2).abs() < 1e-15);
        assert!((h.psi(1.5) - 0.3).abs() < 1e-15);
        assert!((h.psi(3.0) - 0.45).abs() < 1e-15);
        assert!((h.psi(4.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn psi_extrapolates_linearly_and_never_below_zero() {
        let h = table();
        assert!((h.psi(0.5) - 0.1).abs() < 1e-15, "{}", h.psi(0.5));
        assert!((h.psi(6.0) - 0.6).abs() < 1e-15, "{}", h.psi(6.0));
        assert!(h.psi(0.0).abs() < 1e-15);
        assert_eq!(h.psi(-5.0), 0.0, "clamped at 0");
        let one = Hysteresis::new(vec![(1.0, 0.3)]).unwrap();
        assert_eq!(one.psi(7.0), 0.3);
    }

    #[test]
    fn bad_tables_are_rejected() {
        assert!(Hysteresis::new(vec![]).is_err());
        assert!(Hysteresis::new(vec![(2.0, 0.1), (1.0, 0.2)]).is_err());
        assert!(Hysteresis::new(vec![(1.0, 0.1), (1.0, 0.2)]).is_err());
        assert!(Hysteresis::new(vec![(1.0, -0.1)]).is_err());
        assert!(Hysteresis::new(vec![(f64::NAN, 0.1)]).is_err());
    }

    #[test]
    fn flow_units() {
        assert!((lpm_to_m3s(60.0) - 1.0e-3).abs() < 1e-18);
        assert!((m3s_to_lpm(1.0e-3) - 60.0).abs() < 1e-12);
    }
}
