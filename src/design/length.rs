//! Inverse design (the paper's conclusion: "an actuator with an operating frequency suited to the
//! purpose can be designed using a theoretical model"): how I, k, c, A and Ψ vary with length
//! across Table II, and the length whose rod-model frequency at a flow equals a target.
//!
//! # Parameter laws
//! Inside the measured 80–140 mm every parameter is interpolated piecewise-linearly through the
//! four models, so each model's own parameters (and frequency) design back to its own length.
//! Outside, each follows a power law p ∝ l^b whose exponent b is the least-squares fit of
//! log p against log l over the four models, anchored at the nearest measured model so the law is
//! continuous there. Ψ is first taken at the design flow from each model's own Table II points
//! (linear in Q between them, the release law beyond them), interpolated between the models, and
//! outside 80–140 mm continued by the release law ([`crate::actuator::PsiLaw`]) anchored at the
//! nearest model.

use crate::actuator::{ActuatorParams, Hysteresis, Preset, lpm_to_m3s};
use crate::analysis::analyse_events;
use crate::error::{Error, Result};
use crate::jet::{AIR_DENSITY, Jet};
use crate::rod;

/// Shortest and longest length a design may have (mm).
pub const LENGTH_RANGE_MM: (f64, f64) = (60.0, 180.0);
/// Measured range of Table II (mm).
pub const MEASURED_RANGE_MM: (f64, f64) = (80.0, 140.0);
/// The paper's observed stop band (L/min), applied to designs as to the bundled scenes.
pub const STALL_BAND_LPM: (f64, f64) = crate::actuator::PAPER_STALL_BAND_LPM;
/// Simulated time for each frequency evaluation (s); the first half is discarded.
const DURATION: f64 = 10.0;

/// One parameter's power law p = a·l^b (l in mm) fitted over Table II.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerLaw {
    /// Prefactor a (the parameter's unit per mm^b).
    pub a: f64,
    /// Exponent b.
    pub b: f64,
    /// RMS residual of log p (natural log): 0.05 ≈ 5% scatter.
    pub rms_log_residual: f64,
}

fn fit(ls: &[f64; 4], ps: &[f64; 4]) -> Option<PowerLaw> {
    if ps.iter().any(|&p| p <= 0.0) {
        return None;
    }
    let x: Vec<f64> = ls.iter().map(|l| l.ln()).collect();
    let y: Vec<f64> = ps.iter().map(|p| p.ln()).collect();
    let (mx, my) = (x.iter().sum::<f64>() / 4.0, y.iter().sum::<f64>() / 4.0);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let b = sxy / sxx;
    let ln_a = my - b * mx;
    let rms = (x
        .iter()
        .zip(&y)
        .map(|(xi, yi)| (yi - ln_a - b * xi).powi(2))
        .sum::<f64>()
        / 4.0)
        .sqrt();
    Some(PowerLaw {
        a: ln_a.exp(),
        b,
        rms_log_residual: rms,
    })
}

/// The parameter laws at one design flow.
#[derive(Clone, Debug)]
pub struct LengthLaws {
    /// Design flow (L/min).
    pub flow_lpm: f64,
    /// Table II lengths (mm).
    pub lengths_mm: [f64; 4],
    /// Per parameter (I, k, c, A, Ψ): the four measured values (SI, Ψ in rad at the flow).
    pub values: [[f64; 4]; 5],
    /// Fitted power laws, or `None` when a value is ≤ 0 (Ψ clamped at 0), where the law falls
    /// back to linear extrapolation.
    pub laws: [Option<PowerLaw>; 5],
}

/// Parameter names in [`LengthLaws`] order.
pub const PARAMETERS: [&str; 5] = ["I", "k", "c", "A", "Ψ"];

impl LengthLaws {
    /// Laws at `flow_lpm` from Table II.
    pub fn table_ii(flow_lpm: f64) -> Self {
        let q = lpm_to_m3s(flow_lpm);
        let models = Preset::ALL.map(Preset::params);
        let lengths_mm = models.each_ref().map(|p| p.length * 1e3);
        let values = [
            models.each_ref().map(|p| p.inertia),
            models.each_ref().map(|p| p.stiffness),
            models.each_ref().map(|p| p.damping),
            models.each_ref().map(|p| p.channel_area),
            models.each_ref().map(|p| p.hysteresis.psi(q)),
        ];
        let laws = values.each_ref().map(|v| fit(&lengths_mm, v));
        Self {
            flow_lpm,
            lengths_mm,
            values,
            laws,
        }
    }

    fn value(&self, idx: usize, l_mm: f64) -> f64 {
        let (ls, vs) = (&self.lengths_mm, &self.values[idx]);
        let (lo, hi) = (ls[0], ls[3]);
        if (lo..=hi).contains(&l_mm) {
            let i = (0..3).find(|&i| l_mm <= ls[i + 1]).unwrap_or(2);
            return vs[i] + (vs[i + 1] - vs[i]) * (l_mm - ls[i]) / (ls[i + 1] - ls[i]);
        }
        let (anchor_l, anchor_v, next) = if l_mm < lo {
            (lo, vs[0], 1)
        } else {
            (hi, vs[3], 2)
        };
        match &self.laws[idx] {
            Some(law) => anchor_v * (l_mm / anchor_l).powf(law.b),
            None => {
                let (l2, v2) = (ls[next], vs[next]);
                (anchor_v + (v2 - anchor_v) * (l_mm - anchor_l) / (l2 - anchor_l)).max(0.0)
            }
        }
    }

    /// Ψ (rad) at the design flow of a `l_mm` long actuator: interpolated between the models
    /// inside 80–140 mm; outside, the release law ([`crate::actuator::PsiLaw`]) anchored at the
    /// nearest model, Ψ = Ψ_m + φ·(θ_s(l) − θ_s(l_m)) + ψ₀·((l/100 mm)² − (l_m/100 mm)²), with k
    /// and A from their power laws.
    pub fn psi_at(&self, l_mm: f64) -> f64 {
        let (lo, hi) = (self.lengths_mm[0], self.lengths_mm[3]);
        if (lo..=hi).contains(&l_mm) {
            return self.value(4, l_mm);
        }
        let m = if l_mm < lo { 0 } else { 3 };
        let law = crate::actuator::PsiLaw::table_ii();
        let q = lpm_to_m3s(self.flow_lpm);
        let psi = |l: f64| law.predict(q, l * 1e-3, self.value(3, l), self.value(1, l));
        (self.values[4][m] + psi(l_mm) - psi(self.lengths_mm[m])).max(0.0)
    }

    /// The rod parameters of a `l_mm` long actuator (Ψ constant at the design flow).
    pub fn params_at(&self, l_mm: f64) -> ActuatorParams {
        let psi = self.psi_at(l_mm);
        ActuatorParams {
            length: l_mm * 1e-3,
            inertia: self.value(0, l_mm),
            stiffness: self.value(1, l_mm),
            damping: self.value(2, l_mm),
            channel_area: self.value(3, l_mm),
            hysteresis: Hysteresis::new(vec![(lpm_to_m3s(self.flow_lpm), psi)])
                .expect("Ψ is finite and ≥ 0"),
            free_wall: None,
        }
    }

    /// Rod-model operating frequency (Hz) of a `l_mm` actuator at the design flow, from the
    /// paper's 1 rad, or `None` when it does not sustain.
    pub fn frequency(&self, l_mm: f64) -> Option<f64> {
        let p = self.params_at(l_mm);
        let q = lpm_to_m3s(self.flow_lpm);
        let band = Some((lpm_to_m3s(STALL_BAND_LPM.0), lpm_to_m3s(STALL_BAND_LPM.1)));
        let jet = Jet::new(&p, AIR_DENSITY, q, band, 1.0);
        let sol = rod::solve(&p, jet.thrust, jet.switch.psi(), jet.stalled, 1.0, DURATION);
        let o = analyse_events(&sol.events, 0.5 * DURATION);
        if o.sustained.is_yes() {
            o.frequency_hz
        } else {
            None
        }
    }
}

/// A design: the length and the parameters that meet the target.
#[derive(Clone, Debug)]
pub struct Design {
    /// Target frequency (Hz).
    pub target_hz: f64,
    /// The achieved rod-model frequency (Hz).
    pub frequency_hz: f64,
    /// Length (mm).
    pub length_mm: f64,
    /// The parameters.
    pub params: ActuatorParams,
    /// The laws used.
    pub laws: LengthLaws,
    /// The length is outside 80–140 mm: parameters were extrapolated.
    pub extrapolated: bool,
}

/// Finds the length in 60–180 mm whose rod frequency at `flow_lpm` is `target_hz`.
pub fn design(target_hz: f64, flow_lpm: f64) -> Result<Design> {
    let arg = |arg: &'static str, message: String| Error::BadArgument { arg, message };
    if !(target_hz.is_finite() && target_hz > 0.0) {
        return Err(arg(
            "--target-hz",
            format!("must be a positive frequency in Hz (got {target_hz})"),
        ));
    }
    if !(flow_lpm.is_finite() && flow_lpm > 0.0 && flow_lpm <= 1000.0) {
        return Err(arg(
            "--flow",
            format!("must be between 0 and 1000 L/min (got {flow_lpm})"),
        ));
    }
    if (STALL_BAND_LPM.0..=STALL_BAND_LPM.1).contains(&flow_lpm) {
        return Err(arg(
            "--flow",
            format!(
                "{flow_lpm} L/min is inside the {}–{} L/min stop band where the actuators stall (Fig. 11): choose a flow outside it",
                STALL_BAND_LPM.0, STALL_BAND_LPM.1
            ),
        ));
    }
    let laws = LengthLaws::table_ii(flow_lpm);
    // Scan 1 mm steps, then bisect the first bracket.
    let (lmin, lmax) = LENGTH_RANGE_MM;
    let grid: Vec<(f64, Option<f64>)> = (0..=((lmax - lmin) as usize))
        .map(|i| lmin + i as f64)
        .map(|l| (l, laws.frequency(l)))
        .collect();
    let reach: Vec<f64> = grid.iter().filter_map(|g| g.1).collect();
    if reach.is_empty() {
        return Err(arg(
            "--flow",
            format!(
                "no length in {lmin}–{lmax} mm sustains oscillation at {flow_lpm} L/min: try a larger flow"
            ),
        ));
    }
    let (fmin, fmax) = reach
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &f| (a.min(f), b.max(f)));
    let bracket = grid.windows(2).find_map(|w| match (w[0].1, w[1].1) {
        (Some(f0), Some(f1)) if (f0 - target_hz) * (f1 - target_hz) <= 0.0 => {
            Some((w[0].0, w[1].0))
        }
        _ => None,
    });
    let Some((mut a, mut b)) = bracket else {
        return Err(arg(
            "--target-hz",
            format!(
                "{target_hz} Hz is outside what lengths {lmin}–{lmax} mm reach at {flow_lpm} L/min ({fmin:.3}–{fmax:.3} Hz where they sustain)"
            ),
        ));
    };
    let fa = laws.frequency(a).expect("bracket ends sustain");
    for _ in 0..40 {
        let m = 0.5 * (a + b);
        match laws.frequency(m) {
            Some(fm) if (fm - target_hz) * (fa - target_hz) > 0.0 => a = m,
            Some(_) => b = m,
            None => break,
        }
    }
    let length_mm = 0.5 * (a + b);
    let Some(frequency_hz) = laws.frequency(length_mm) else {
        return Err(arg(
            "--target-hz",
            format!("the design ({length_mm:.1} mm) does not sustain at {flow_lpm} L/min"),
        ));
    };
    let extrapolated = !(MEASURED_RANGE_MM.0..=MEASURED_RANGE_MM.1).contains(&length_mm);
    Ok(Design {
        target_hz,
        frequency_hz,
        length_mm,
        params: laws.params_at(length_mm),
        laws,
        extrapolated,
    })
}

impl Design {
    /// A runnable scene with the design's explicit parameters (rod and Rapier engines alike).
    pub fn to_scene_toml(&self) -> String {
        let p = &self.params;
        let psi_deg = p
            .hysteresis
            .psi(lpm_to_m3s(self.laws.flow_lpm))
            .to_degrees();
        let l = self.length_mm;
        format!(
            "{DESIGN_HEADER} --target-hz {t} --flow {q}`: a {l:.1} mm actuator whose rod-model\n\
             # frequency at {q} L/min is {f:.4} Hz. Parameters from Table II of the paper, interpolated in\n\
             # length between Models A–D (80–140 mm) and extrapolated outside with fitted power laws{ex}.\n\
             # Ψ is the design-flow value, held constant (a one-point table).\n\n\
             [sim]\ndt = 0.0005\nduration = 10.0\n\n\
             [[actuator]]\nname = \"designed\"\nlength_mm = {l:.3}\ninertia = {i:.6e}\nstiffness = {k:.6e}\ndamping = {c:.6e}\n\
             channel_area = {a:.6e}\nhysteresis = [[{q}, {psi_deg:.4}]]\nflow_lpm = {q}\nsegments = 8\ninitial_angle_deg = 57.2958\n\
             stall_band_lpm = [{b0:.1}, {b1:.1}]\nbase_mm = [0.0, 20.0, 0.0]\naxis = [1.0, 0.0, 0.0]\nbend_normal = [0.0, 1.0, 0.0]\n\n\
             [render]\nwidth = 360\nheight = 270\nfps = 20\nplane_y_mm = 0.0\n\
             camera = {{ position_mm = [{cx:.0}.0, {cy:.0}.0, 0.0], target_mm = [{tx:.0}.0, 20.0, 0.0], up = [1.0, 0.0, 0.0], fov_deg = 40.0 }}\n",
            t = self.target_hz,
            q = self.laws.flow_lpm,
            f = self.frequency_hz,
            ex = if self.extrapolated {
                " (this design is extrapolated)"
            } else {
                ""
            },
            i = p.inertia,
            k = p.stiffness,
            c = p.damping,
            a = p.channel_area,
            b0 = STALL_BAND_LPM.0,
            b1 = STALL_BAND_LPM.1,
            cx = (0.45 - 0.87) * l,
            cy = 20.0 + 2.2 * l,
            tx = 0.45 * l,
        )
    }
}

/// How every scene `jetflex design` writes begins: how it recognises its own files before
/// replacing one.
pub const DESIGN_HEADER: &str = "# Designed by `jetflex design";

/// Whether the file at `path` is a scene `jetflex design` wrote.
pub fn is_designed_scene(path: &std::path::Path) -> bool {
    use std::io::Read as _;
    let mut head = vec![0; DESIGN_HEADER.len()];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|()| head == DESIGN_HEADER.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_pass_through_the_measured_models() {
        let laws = LengthLaws::table_ii(60.0);
        for preset in Preset::ALL {
            let m = preset.params();
            let p = laws.params_at(m.length * 1e3);
            assert!((p.inertia - m.inertia).abs() < 1e-15);
            assert!((p.stiffness - m.stiffness).abs() < 1e-15);
            assert!((p.damping - m.damping).abs() < 1e-15);
            assert!((p.hysteresis.psi(1e-3) - m.hysteresis.psi(1e-3)).abs() < 1e-12);
        }
    }

    #[test]
    fn extrapolation_is_continuous_and_follows_the_fitted_exponent() {
        let laws = LengthLaws::table_ii(60.0);
        let at = |l: f64| laws.params_at(l).inertia;
        assert!((at(140.0 + 1e-9) - at(140.0)).abs() < 1e-12);
        let b = laws.laws[0].unwrap().b;
        assert!(((at(180.0) / at(140.0)).ln() / (180.0f64 / 140.0).ln() - b).abs() < 1e-9);
        // I grows roughly like l² for these prototypes.
        assert!((1.5..2.5).contains(&b), "{b}");
    }
}
