//! Ψ beyond Table II: the switching angle as the free wall's release, a fixed overshoot past the
//! jet's own static deflection.
//!
//! # The law
//! The free wall lets go of its channel when the bend overshoots the deflection the jet alone
//! would hold, θ_s = ρQ²l/(A·k) (the rod's equilibrium under F = ρQ²/A), by a margin that is set
//! by the wall's latch and grows with the actuator's length:
//!
//! Ψ(Q, l, k, A) = φ·θ_s(Q) + ψ₀·(l / 100 mm)²
//!
//! Two shared parameters, φ (dimensionless) and ψ₀ (degrees), fitted by linear least squares to
//! Table II's eight points (four models × two flows); nothing per model. The fit is *live*: it is
//! computed from the table each time ([`PsiLaw::fit`]), so a changed Table II point moves it.
//!
//! # Continuous with the measurements
//! Inside a model's measured flows Ψ stays the table's straight line between its points, exactly.
//! Outside, the law is anchored at the nearest measured point: Ψ(Q) = Ψ_end + φ·(θ_s(Q) −
//! θ_s(Q_end)), so it joins the table there and the length term (the same l) cancels. Only φ
//! carries the extrapolation; its uncertainty is what the law is tested on.
//!
//! # Its error, from the table itself
//! - **Leave one model out** (both of its points held out, predicted unanchored from the law fitted
//!   to the other three): [`LooReport::rms_deg`], [`LooReport::max_deg`].
//! - **Anchored, held out**: each model's second point predicted from its first, with the law
//!   fitted to the other three models. The error per degree of θ_s travelled,
//!   [`LooReport::anchored_per_theta_s`] (RMS over the four models), sizes the uncertainty of an
//!   extrapolation: σ_Ψ = that ratio × |θ_s(Q) − θ_s(Q_end)|.
//!
//! Pure numbers: no scene, no Rapier.

use std::sync::OnceLock;

/// One measured point of the fit: an actuator's rod parameters and its Ψ at a flow (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PsiPoint {
    /// Which model it belongs to (the leave-one-out groups).
    pub model: usize,
    /// Length l (m).
    pub length: f64,
    /// Stiffness k (N·m/rad).
    pub stiffness: f64,
    /// Channel area A (m²).
    pub channel_area: f64,
    /// Flow Q (m³/s).
    pub flow: f64,
    /// Measured Ψ (rad).
    pub psi: f64,
}

impl PsiPoint {
    /// θ_s = ρQ²l/(A·k) (rad) at this point's flow, for air density `rho` (kg/m³).
    pub fn theta_s(&self, rho: f64) -> f64 {
        static_deflection(
            rho,
            self.flow,
            self.length,
            self.channel_area,
            self.stiffness,
        )
    }
}

/// θ_s = ρQ²l/(A·k) (rad): the bend the jet's thrust alone holds against the spring.
pub fn static_deflection(rho: f64, q: f64, length: f64, channel_area: f64, stiffness: f64) -> f64 {
    rho * q * q * length / (channel_area * stiffness)
}

/// The fitted law Ψ = φ·θ_s + ψ₀·(l/100 mm)².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PsiLaw {
    /// φ: the release's share of the static deflection (dimensionless).
    pub phi: f64,
    /// ψ₀: the latch margin at l = 100 mm (rad).
    pub psi0: f64,
    /// Air density the fit's θ_s used (kg/m³).
    pub rho: f64,
}

/// The law's errors on the points it was fitted to, computed from them.
#[derive(Clone, Debug, PartialEq)]
pub struct LooReport {
    /// The law fitted to every point.
    pub law: PsiLaw,
    /// RMS residual of that fit (degrees).
    pub in_sample_rms_deg: f64,
    /// Per model (in the points' model order): predicted − measured (degrees) at each of its
    /// points, by the law fitted without it.
    pub held_out_errors_deg: Vec<Vec<f64>>,
    /// RMS of all held-out errors (degrees).
    pub rms_deg: f64,
    /// Largest |held-out error| (degrees).
    pub max_deg: f64,
    /// Per model: its last point predicted from its first, anchored, by the law fitted without
    /// it: predicted − measured (degrees).
    pub anchored_errors_deg: Vec<f64>,
    /// RMS over the models of (anchored error / θ_s travelled between the two points): the
    /// uncertainty of an anchored extrapolation per radian of θ_s (dimensionless).
    pub anchored_per_theta_s: f64,
}

/// (l / 100 mm)².
fn length_term(length: f64) -> f64 {
    (length / 0.1).powi(2)
}

impl PsiLaw {
    /// The least-squares fit (in radians) of φ and ψ₀ to `points`; `None` when they cannot fix
    /// both (fewer than two independent points).
    pub fn fit(points: &[PsiPoint], rho: f64) -> Option<Self> {
        // Normal equations of Ψ ≈ φ·x + ψ₀·y with x = θ_s, y = (l/100 mm)².
        let (mut sxx, mut sxy, mut syy, mut sxp, mut syp) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for p in points {
            let (x, y) = (p.theta_s(rho), length_term(p.length));
            sxx += x * x;
            sxy += x * y;
            syy += y * y;
            sxp += x * p.psi;
            syp += y * p.psi;
        }
        let det = sxx * syy - sxy * sxy;
        // Singular (or NaN): the points do not fix both parameters.
        let tol = 1e-12 * (sxx * syy).max(f64::MIN_POSITIVE);
        if det.is_nan() || det.abs() <= tol {
            return None;
        }
        Some(Self {
            phi: (sxp * syy - syp * sxy) / det,
            psi0: (syp * sxx - sxp * sxy) / det,
            rho,
        })
    }

    /// Table II's eight points ([`super::Preset::ALL`], both flows each).
    pub fn table_ii_points() -> Vec<PsiPoint> {
        super::Preset::ALL
            .iter()
            .enumerate()
            .flat_map(|(m, p)| {
                let a = p.measured_params();
                a.hysteresis
                    .points()
                    .iter()
                    .map(|&(flow, psi)| PsiPoint {
                        model: m,
                        length: a.length,
                        stiffness: a.stiffness,
                        channel_area: a.channel_area,
                        flow,
                        psi,
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// The law fitted to Table II at ρ = [`super::AIR_DENSITY`] (computed once).
    pub fn table_ii() -> Self {
        static LAW: OnceLock<PsiLaw> = OnceLock::new();
        *LAW.get_or_init(|| {
            Self::fit(&Self::table_ii_points(), super::AIR_DENSITY)
                .expect("Table II's eight points fix both parameters")
        })
    }

    /// Table II's leave-one-model-out report (computed once).
    pub fn table_ii_report() -> &'static LooReport {
        static REPORT: OnceLock<LooReport> = OnceLock::new();
        REPORT.get_or_init(|| {
            Self::report(&Self::table_ii_points(), super::AIR_DENSITY)
                .expect("Table II's points leave three models in every fold")
        })
    }

    /// Ψ (rad) of an actuator of length `length` (m), stiffness `stiffness`, channel area
    /// `channel_area` at flow `q` (m³/s), unanchored (an actuator with no measured point).
    pub fn predict(&self, q: f64, length: f64, channel_area: f64, stiffness: f64) -> f64 {
        self.phi * static_deflection(self.rho, q, length, channel_area, stiffness)
            + self.psi0 * length_term(length)
    }

    /// The fit and its held-out errors on `points`; `None` when a fold cannot be fitted.
    pub fn report(points: &[PsiPoint], rho: f64) -> Option<LooReport> {
        let law = Self::fit(points, rho)?;
        let in_sample = points
            .iter()
            .map(|p| {
                (law.predict(p.flow, p.length, p.channel_area, p.stiffness) - p.psi).to_degrees()
            })
            .collect::<Vec<_>>();
        let mut models: Vec<usize> = points.iter().map(|p| p.model).collect();
        models.dedup();
        let (mut held, mut anchored, mut per) = (Vec::new(), Vec::new(), Vec::new());
        for &m in &models {
            let rest: Vec<PsiPoint> = points.iter().copied().filter(|p| p.model != m).collect();
            let fold = Self::fit(&rest, rho)?;
            let own: Vec<&PsiPoint> = points.iter().filter(|p| p.model == m).collect();
            held.push(
                own.iter()
                    .map(|p| {
                        (fold.predict(p.flow, p.length, p.channel_area, p.stiffness) - p.psi)
                            .to_degrees()
                    })
                    .collect::<Vec<_>>(),
            );
            if let (Some(first), Some(last)) = (own.first(), own.last())
                && own.len() > 1
            {
                let travelled = last.theta_s(rho) - first.theta_s(rho);
                let predicted = first.psi + fold.phi * travelled;
                anchored.push((predicted - last.psi).to_degrees());
                per.push((predicted - last.psi) / travelled);
            }
        }
        let all: Vec<f64> = held.iter().flatten().copied().collect();
        Some(LooReport {
            law,
            in_sample_rms_deg: rms(&in_sample),
            rms_deg: rms(&all),
            max_deg: all.iter().fold(0.0, |m: f64, e| m.max(e.abs())),
            held_out_errors_deg: held,
            anchored_errors_deg: anchored,
            anchored_per_theta_s: rms(&per),
        })
    }
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::lpm_to_m3s;

    /// One model's row: (l mm, k, [(Q L/min, Ψ°); 2]).
    type Row = (f64, f64, [(f64, f64); 2]);

    /// Table II transcribed here, independently of presets.rs.
    const TABLE: [Row; 4] = [
        (80.0, 0.0391, [(30.0, 6.0), (60.0, 10.0)]),
        (100.0, 0.0206, [(20.0, 10.0), (60.0, 19.0)]),
        (120.0, 0.0173, [(20.0, 10.0), (60.0, 24.0)]),
        (140.0, 0.0163, [(30.0, 21.0), (60.0, 35.0)]),
    ];

    fn points(table: &[Row; 4]) -> Vec<PsiPoint> {
        table
            .iter()
            .enumerate()
            .flat_map(|(m, &(l, k, pts))| {
                pts.map(|(q, psi)| PsiPoint {
                    model: m,
                    length: l * 1e-3,
                    stiffness: k,
                    channel_area: 2.8e-5,
                    flow: lpm_to_m3s(q),
                    psi: psi.to_radians(),
                })
            })
            .collect()
    }

    /// Brute-force least squares over a fine (φ, ψ₀) grid, then refined: the reference the
    /// closed-form normal equations must agree with.
    fn grid_fit(pts: &[PsiPoint]) -> (f64, f64) {
        let cost = |phi: f64, psi0: f64| -> f64 {
            pts.iter()
                .map(|p| {
                    let th = 1.2 * p.flow * p.flow * p.length / (p.channel_area * p.stiffness);
                    let e = phi * th + psi0 * (p.length * 10.0).powi(2) - p.psi;
                    e * e
                })
                .sum()
        };
        let (mut best, mut c0) = ((1.0, 0.1), f64::INFINITY);
        let (mut span_phi, mut span_psi) = (1.0, 0.2);
        for _ in 0..40 {
            let (b0, b1) = best;
            for i in -10..=10 {
                for j in -10..=10 {
                    let (p, q) = (
                        b0 + span_phi * i as f64 / 10.0,
                        b1 + span_psi * j as f64 / 10.0,
                    );
                    let c = cost(p, q);
                    if c < c0 {
                        (c0, best) = (c, (p, q));
                    }
                }
            }
            span_phi *= 0.3;
            span_psi *= 0.3;
        }
        best
    }

    #[test]
    fn the_fit_is_the_least_squares_minimum_and_reproduces_the_research_finding() {
        let pts = points(&TABLE);
        let law = PsiLaw::fit(&pts, 1.2).unwrap();
        let (phi, psi0) = grid_fit(&pts);
        assert!((law.phi - phi).abs() < 1e-6, "{} vs {phi}", law.phi);
        assert!((law.psi0 - psi0).abs() < 1e-7, "{} vs {psi0}", law.psi0);
        // The research note's numbers (fit_psi.py, scipy): φ ≈ 0.898, ψ₀ ≈ 7.62°.
        assert!((law.phi - 0.898).abs() < 0.002, "{}", law.phi);
        assert!(
            (law.psi0.to_degrees() - 7.62).abs() < 0.01,
            "{}",
            law.psi0.to_degrees()
        );
        // The presets' table is the same table.
        assert_eq!(PsiLaw::table_ii_points(), pts);
        assert_eq!(PsiLaw::table_ii(), law);
    }

    #[test]
    fn leave_one_model_out_from_table_ii_itself() {
        let r = PsiLaw::report(&points(&TABLE), 1.2).unwrap();
        // Each fold refitted by brute force on the other three models, predicted by hand.
        let pts = points(&TABLE);
        let mut errs = Vec::new();
        for m in 0..4 {
            let rest: Vec<PsiPoint> = pts.iter().copied().filter(|p| p.model != m).collect();
            let (phi, psi0) = grid_fit(&rest);
            for p in pts.iter().filter(|p| p.model == m) {
                let th = 1.2 * p.flow * p.flow * p.length / (p.channel_area * p.stiffness);
                errs.push((phi * th + psi0 * (p.length * 10.0).powi(2) - p.psi).to_degrees());
            }
        }
        let all: Vec<f64> = r.held_out_errors_deg.iter().flatten().copied().collect();
        for (a, b) in all.iter().zip(&errs) {
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
        }
        // The finding to reproduce: 2.2° RMS, 3.8° at worst (Model C, over-predicted).
        assert!((r.rms_deg - 2.24).abs() < 0.01, "{}", r.rms_deg);
        assert!((r.max_deg - 3.76).abs() < 0.01, "{}", r.max_deg);
        let c = &r.held_out_errors_deg[2];
        assert!(c[0] > 3.7 && c[0] < 3.8, "{c:?}");
        // Anchored at a model's first point, the law misses its second by under 1°.
        assert_eq!(r.anchored_errors_deg.len(), 4);
        for e in &r.anchored_errors_deg {
            assert!(e.abs() < 1.0, "{:?}", r.anchored_errors_deg);
        }
        assert!(r.anchored_per_theta_s > 0.0 && r.anchored_per_theta_s < 0.2);
    }

    #[test]
    fn the_fit_is_live_a_two_degree_change_moves_that_models_prediction() {
        let base = PsiLaw::report(&points(&TABLE), 1.2).unwrap();
        let mut moved = TABLE;
        moved[3].2[1].1 += 2.0; // Model D at 60 L/min: 35° → 37°
        let r = PsiLaw::report(&points(&moved), 1.2).unwrap();
        assert!(
            r.law.phi > base.law.phi,
            "the slope follows D's 60 L/min point"
        );
        // Model D's own prediction at 180 L/min, anchored at its (moved) 60 L/min point.
        let (l, k) = (0.14, 0.0163);
        let at = |law: &PsiLaw, psi_end: f64| {
            psi_end.to_radians()
                + law.phi
                    * (static_deflection(1.2, lpm_to_m3s(180.0), l, 2.8e-5, k)
                        - static_deflection(1.2, lpm_to_m3s(60.0), l, 2.8e-5, k))
        };
        let shift = (at(&r.law, 37.0) - at(&base.law, 35.0)).to_degrees();
        assert!(shift > 2.0, "the anchor and the slope both move: {shift}°");
        // And an unmeasured model between them (l = 110 mm) moves too.
        let p = |law: &PsiLaw| {
            law.predict(lpm_to_m3s(60.0), 0.11, 2.8e-5, 0.019)
                .to_degrees()
        };
        assert!((p(&r.law) - p(&base.law)).abs() > 0.1);
    }

    #[test]
    fn too_few_points_do_not_fit() {
        let pts = points(&TABLE);
        assert!(PsiLaw::fit(&pts[..1], 1.2).is_none());
        assert!(PsiLaw::fit(&[], 1.2).is_none());
    }
}
