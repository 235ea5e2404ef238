//! The paper's rod parameters in SI units, and the hysteresis angle Ψ as a function of flow.

/// Default air density ρ (kg/m³): dry air at about 20 °C and 1 atm. Table II's release law
/// ([`super::PsiLaw`]) is fitted at it; [`crate::jet`] re-exports it.
pub const AIR_DENSITY: f64 = 1.2;

/// Converts a flow in litres per minute to m³/s.
pub fn lpm_to_m3s(lpm: f64) -> f64 {
    lpm * 1.0e-3 / 60.0
}

/// Converts a flow in m³/s to litres per minute.
pub fn m3s_to_lpm(q: f64) -> f64 {
    q * 60.0 / 1.0e-3
}

/// How Ψ(Q) continues outside the table's flows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PsiExtrapolation {
    /// The nearest end segment's straight line (one point: constant). The scene's
    /// `hysteresis_extrapolation = "linear"`, jetflex's rule before the law.
    Linear,
    /// The release law ([`super::PsiLaw`]) anchored at the nearest end point:
    /// Ψ = Ψ_end + φ·(θ_s(Q) − θ_s(Q_end)), θ_s = `theta_s_per_q2`·Q².
    Law {
        /// φ of the law.
        phi: f64,
        /// ρ·l/(A·k) of this actuator (rad per (m³/s)²): θ_s = this × Q².
        theta_s_per_q2: f64,
        /// The law's anchored held-out error per radian of θ_s travelled (dimensionless):
        /// σ_Ψ = this × |θ_s(Q) − θ_s(Q_end)|.
        sigma_per_theta_s: f64,
    },
}

impl PsiExtrapolation {
    /// "linear" or "law", as in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Law { .. } => "law",
        }
    }
}

/// Ψ(Q): the chord angle at which the jet switches sides, as a function of the flow through the
/// actuator.
///
/// Between table points it interpolates linearly, exactly; outside the table it follows
/// [`PsiExtrapolation`] (a bare [`Hysteresis::new`]: linear); it never returns less than 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Hysteresis {
    /// `(flow (m³/s), Ψ (rad))`, flows strictly increasing.
    points: Vec<(f64, f64)>,
    extrapolation: PsiExtrapolation,
    /// Ψ moved by this many [`Self::reading_sigma`] (0 as measured).
    shift: f64,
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
        Ok(Self {
            points,
            extrapolation: PsiExtrapolation::Linear,
            shift: 0.0,
        })
    }

    /// The same table extrapolated by `extrapolation`.
    pub fn with_extrapolation(mut self, extrapolation: PsiExtrapolation) -> Self {
        self.extrapolation = extrapolation;
        self
    }

    /// The same table extrapolated by Table II's fitted law ([`super::PsiLaw::table_ii`]) for an
    /// actuator of length `length` (m), channel area `channel_area` (m²) and stiffness
    /// `stiffness` (N·m/rad) in air of density `rho` (kg/m³).
    pub fn with_law(self, rho: f64, length: f64, channel_area: f64, stiffness: f64) -> Self {
        let law = super::PsiLaw::table_ii();
        let report = super::PsiLaw::table_ii_report();
        self.with_extrapolation(PsiExtrapolation::Law {
            phi: law.phi,
            theta_s_per_q2: rho * length / (channel_area * stiffness),
            sigma_per_theta_s: report.anchored_per_theta_s,
        })
    }

    /// How it extrapolates.
    pub fn extrapolation(&self) -> PsiExtrapolation {
        self.extrapolation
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

    /// The end point Ψ extrapolates from at flow `q` (m³/s): the first below the table, the
    /// last above it.
    fn anchor(&self, q: f64) -> (f64, f64) {
        let p = &self.points;
        if q < p[0].0 { p[0] } else { p[p.len() - 1] }
    }

    /// Ψ (rad) at flow `q` (m³/s).
    pub fn psi(&self, q: f64) -> f64 {
        let base = self.table_psi(q);
        if self.shift == 0.0 {
            return base;
        }
        (base + self.shift * self.reading_sigma(q)).max(0.0)
    }

    /// Ψ (rad) at flow `q` (m³/s) from the table and its extrapolation, unshifted.
    fn table_psi(&self, q: f64) -> f64 {
        let p = &self.points;
        if let PsiExtrapolation::Law {
            phi,
            theta_s_per_q2,
            ..
        } = self.extrapolation
            && self.extrapolates(q)
        {
            let (qe, ye) = self.anchor(q);
            return (ye + phi * theta_s_per_q2 * (q * q - qe * qe)).max(0.0);
        }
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

/// How well a Table II Ψ is known (degrees): the paper reads it by deforming the actuator by hand
/// until the jet switches and gives whole degrees; Models B and C read the same 10° at 20 L/min
/// where the release law puts them 3.5–4° apart. ±2° is taken as the reading.
pub const PSI_READING_DEG: f64 = 2.0;

impl Hysteresis {
    /// The same table with Ψ moved by `sigmas` times [`Self::reading_sigma`] at every flow (the
    /// uncertainty members of `run --uncertainty`).
    pub fn shifted(mut self, sigmas: f64) -> Self {
        self.shift = sigmas;
        self
    }

    /// The same table for an actuator whose stiffness was scaled by `factor`: the law's
    /// θ_s = ρQ²l/(A·k) follows k (the measured points stay).
    pub fn with_stiffness_scaled(mut self, factor: f64) -> Self {
        if let PsiExtrapolation::Law { theta_s_per_q2, .. } = &mut self.extrapolation {
            *theta_s_per_q2 /= factor;
        }
        self
    }

    /// One σ of Ψ (rad) at flow `q` (m³/s) as far as it can be known: the reading
    /// [`PSI_READING_DEG`] of the measured points, and where extrapolated by the law its error
    /// ([`Self::psi_sigma`]) added in quadrature.
    pub fn reading_sigma(&self, q: f64) -> f64 {
        let r = PSI_READING_DEG.to_radians();
        let s = self.psi_sigma(q).unwrap_or(0.0);
        (r * r + s * s).sqrt()
    }

    /// The uncertainty of Ψ (rad, one σ) at flow `q` (m³/s) that the extrapolation carries: 0
    /// inside the table's flows; under the law, its held-out error per radian of θ_s times the
    /// θ_s travelled from the anchor; `None` under linear extrapolation (no estimate).
    pub fn psi_sigma(&self, q: f64) -> Option<f64> {
        if !self.extrapolates(q) {
            return Some(0.0);
        }
        match self.extrapolation {
            PsiExtrapolation::Linear => None,
            PsiExtrapolation::Law {
                theta_s_per_q2,
                sigma_per_theta_s,
                ..
            } => {
                let (qe, _) = self.anchor(q);
                Some(sigma_per_theta_s * theta_s_per_q2 * (q * q - qe * qe).abs())
            }
        }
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
    /// The free wall as a mechanism ([`super::FreeWall`]): it splits Q between the channels and
    /// scales the thrust. `None` (the default): a rigid, sealed wall, all of Q through the open
    /// channel, as in the paper's model.
    pub free_wall: Option<super::FreeWall>,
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

    /// Jet thrust F = ρ·q²/A (N) for air density `rho` (kg/m³) and flow `q` (m³/s), Eq. (3);
    /// with a free wall, times its thrust factor at q ([`Self::split`]).
    pub fn thrust(&self, rho: f64, q: f64) -> f64 {
        self.thrust_and_split(rho, q).0
    }

    /// [`Self::thrust`] and [`Self::split`] at once: the free wall's equilibrium is solved
    /// once for both.
    pub fn thrust_and_split(&self, rho: f64, q: f64) -> (f64, super::Split) {
        let split = self.split(rho, q);
        (split.thrust_factor * rho * q * q / self.channel_area, split)
    }

    /// How flow `q` (m³/s) splits between the open and the closed channel in air of density
    /// `rho` (kg/m³): the free wall's quasi-static split, or all of it through the open channel
    /// without one.
    pub fn split(&self, rho: f64, q: f64) -> super::Split {
        match &self.free_wall {
            Some(w) => w.split(q, rho, self.channel_area),
            None => super::Split::sealed(q),
        }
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

    #[test]
    fn the_law_keeps_the_measured_points_and_joins_them_continuously() {
        let lin = crate::actuator::Preset::B.measured_params().hysteresis;
        let law = crate::actuator::Preset::B.params().hysteresis;
        assert_eq!(law.extrapolation().name(), "law");
        for lpm in [20.0, 30.0, 45.0, 60.0] {
            let q = lpm_to_m3s(lpm);
            assert_eq!(law.psi(q), lin.psi(q), "exact inside at {lpm} L/min");
            assert_eq!(law.psi_sigma(q), Some(0.0));
        }
        let end = lpm_to_m3s(60.0);
        let eps = end * 1e-9;
        assert!(
            (law.psi(end + eps) - law.psi(end)).abs() < 1e-9,
            "continuous at 60 L/min"
        );
        let lo = lpm_to_m3s(20.0);
        assert!(
            (law.psi(lo - lo * 1e-9) - law.psi(lo)).abs() < 1e-9,
            "continuous at 20 L/min"
        );
        // It grows with Q² beyond the table, as θ_s does: its slope there is φ·dθ_s/dQ.
        let PsiExtrapolation::Law {
            phi,
            theta_s_per_q2,
            ..
        } = law.extrapolation()
        else {
            unreachable!()
        };
        let q = lpm_to_m3s(120.0);
        let slope = (law.psi(q * 1.001) - law.psi(q * 0.999)) / (0.002 * q);
        assert!((slope - 2.0 * phi * theta_s_per_q2 * q).abs() < 1e-6 * slope);
        assert!(law.psi(q) > lin.psi(q));
        // Its σ grows with the θ_s travelled from the anchor.
        assert!(law.psi_sigma(q).unwrap() > law.psi_sigma(lpm_to_m3s(80.0)).unwrap());
        assert_eq!(lin.psi_sigma(q), None);
    }

    #[test]
    fn a_shifted_table_moves_psi_by_its_reading() {
        let h = crate::actuator::Preset::A.params().hysteresis;
        let r = PSI_READING_DEG.to_radians();
        let q = lpm_to_m3s(45.0);
        assert!((h.clone().shifted(1.0).psi(q) - h.psi(q) - r).abs() < 1e-12);
        assert!((h.clone().shifted(-1.0).psi(q) - h.psi(q) + r).abs() < 1e-12);
        let q = lpm_to_m3s(180.0);
        let s = h.psi_sigma(q).unwrap();
        let moved = h.clone().shifted(1.0).psi(q) - h.psi(q);
        assert!((moved - (r * r + s * s).sqrt()).abs() < 1e-12);
        // A stiffer actuator: the jet deflects it less, so Ψ beyond the table grows less.
        let stiff = h.clone().with_stiffness_scaled(1.05);
        assert!(stiff.psi(q) < h.psi(q));
        assert_eq!(stiff.psi(lpm_to_m3s(45.0)), h.psi(lpm_to_m3s(45.0)));
    }
}
