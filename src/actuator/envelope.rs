//! The measured envelope of an actuator: the flows at which its switch angle Ψ was measured, and
//! the band where the paper's prototypes stopped. A flow is **inside** (between the lowest and
//! highest measured flow, out of the stall band), in the **stall** band, or **extrapolated**
//! (outside the measured flows, where Ψ(Q) is the end segment's straight line and nothing was
//! measured).
//!
//! The measured flows are the actuator's own Ψ table (for a Table II preset, the paper's two
//! points: 30 and 60 L/min for Models A and D, 20 and 60 L/min for B and C). The stall band is the
//! actuator's own `stall_band_lpm` where the scene gives one; for a preset without one, the band
//! the paper observed every model stop in, [`PAPER_STALL_BAND_LPM`] (40–50 L/min, Fig. 11): the
//! simulation then still vibrates there, but the prototype did not. Pure numbers: no scene, no
//! Rapier.

use super::{Hysteresis, Preset, m3s_to_lpm};

/// The band (L/min) in which the paper's actuators stopped operating (Fig. 11: "about
/// 40 ~ 50 L/min"), inclusive.
pub const PAPER_STALL_BAND_LPM: (f64, f64) = (40.0, 50.0);

/// Where a flow lies against an actuator's measurements, and whether the model runs there. In
/// order of severity: the worst of an actuator's flows is its status.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnvelopeStatus {
    /// Within the measured flows, out of the stall band, and the model starts from rest there.
    Inside,
    /// Within the measured flows and sustained from its initial bend, but the model does not
    /// start from rest there (it needs the bend).
    NoStart,
    /// In the stall band, where the prototypes stopped.
    Stall,
    /// Outside the measured flows: Ψ is extrapolated.
    Extrapolated,
    /// The model does not keep oscillating at this flow from its initial bend.
    NoSustain,
}

impl EnvelopeStatus {
    /// The word written in tables, CSV and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Inside => "inside",
            Self::NoStart => "no-start",
            Self::Stall => "stall",
            Self::Extrapolated => "extrapolated",
            Self::NoSustain => "no-sustain",
        }
    }

    /// Parses [`Self::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        [
            Self::Inside,
            Self::NoStart,
            Self::Stall,
            Self::Extrapolated,
            Self::NoSustain,
        ]
        .into_iter()
        .find(|e| e.name() == s)
    }
}

/// Where an envelope's stall band comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StallSource {
    /// The scene's `stall_band_lpm`: the jet stalls there in the simulation.
    Scene,
    /// The paper's observed band, noted for a preset without one: the simulation still
    /// vibrates there.
    Paper,
    /// The free wall's own output ([`crate::rod::start::free_wall_bands`]): the model stops
    /// there.
    FreeWall,
}

impl StallSource {
    /// "scene", "paper" or "free-wall", as in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scene => "scene",
            Self::Paper => "paper",
            Self::FreeWall => "free-wall",
        }
    }
}

/// An actuator's measured envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// The measured Ψ points `(flow (L/min), Ψ (degrees))`, flows increasing.
    pub measured: Vec<(f64, f64)>,
    /// The stall band (L/min, inclusive), if any.
    pub stall_lpm: Option<(f64, f64)>,
    /// Where the stall band comes from (meaningless without one).
    pub stall_source: StallSource,
    /// The preset whose Table II row the points are, if the table is a preset's own.
    pub model: Option<Preset>,
}

/// One flow read against an [`Envelope`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowVerdict {
    /// The flow (L/min).
    pub flow_lpm: f64,
    /// Where it lies.
    pub status: EnvelopeStatus,
    /// Ψ there (degrees), as the simulation uses it.
    pub psi_deg: f64,
    /// The measured point nearest in flow `(flow (L/min), Ψ (degrees))`.
    pub nearest: (f64, f64),
    /// How far outside the measured flows it is (L/min; 0 inside them).
    pub flow_beyond_lpm: f64,
    /// |Ψ − Ψ of the nearest measured point| (degrees) when extrapolated; 0 otherwise.
    pub psi_beyond_deg: f64,
    /// One σ of Ψ (degrees) from its extrapolation rule: 0 inside the measured flows; the law's
    /// held-out error when extrapolated by it; `None` when extrapolated linearly.
    pub psi_sigma_deg: Option<f64>,
}

impl Envelope {
    /// The envelope of an actuator with Ψ table `hysteresis`, started from `preset` (if any),
    /// with the scene's stall band `stall_band` (m³/s, if any).
    pub fn new(
        hysteresis: &Hysteresis,
        preset: Option<Preset>,
        stall_band: Option<(f64, f64)>,
    ) -> Self {
        let measured: Vec<(f64, f64)> = hysteresis
            .points()
            .iter()
            .map(|&(q, psi)| (round_lpm(m3s_to_lpm(q)), round_lpm(psi.to_degrees())))
            .collect();
        // The table is the preset's own (not overridden) when its flows are Table II's.
        let model =
            preset.filter(|p| p.measured_params().hysteresis.points() == hysteresis.points());
        let (stall_lpm, stall_source) = match stall_band {
            Some((lo, hi)) => (
                Some((round_lpm(m3s_to_lpm(lo)), round_lpm(m3s_to_lpm(hi)))),
                StallSource::Scene,
            ),
            None => (model.map(|_| PAPER_STALL_BAND_LPM), StallSource::Paper),
        };
        Self {
            measured,
            stall_lpm,
            stall_source,
            model,
        }
    }

    /// The envelope of an actuator with a free wall and no stall band of its own: its band is
    /// the one the wall gives, `band_lpm` (L/min, if any), not the paper's.
    pub fn with_free_wall(
        hysteresis: &Hysteresis,
        preset: Option<Preset>,
        band_lpm: Option<(f64, f64)>,
    ) -> Self {
        Self {
            stall_lpm: band_lpm,
            stall_source: StallSource::FreeWall,
            ..Self::new(hysteresis, preset, None)
        }
    }

    /// The lowest and highest measured flow (L/min).
    pub fn range_lpm(&self) -> (f64, f64) {
        let m = &self.measured;
        (m[0].0, m[m.len() - 1].0)
    }

    /// Flow `flow_lpm` read against this envelope, Ψ from `hysteresis` (the same table).
    pub fn classify(&self, hysteresis: &Hysteresis, flow_lpm: f64) -> FlowVerdict {
        let (lo, hi) = self.range_lpm();
        let psi_deg = hysteresis.psi(super::lpm_to_m3s(flow_lpm)).to_degrees();
        let psi_sigma_deg = hysteresis
            .psi_sigma(super::lpm_to_m3s(flow_lpm))
            .map(f64::to_degrees);
        let nearest = *self
            .measured
            .iter()
            .min_by(|a, b| (a.0 - flow_lpm).abs().total_cmp(&(b.0 - flow_lpm).abs()))
            .expect("a Ψ table has at least one point");
        // A hair of tolerance so that 60 L/min typed as a supply's quarter of 240 is 60.
        const EPS: f64 = 1e-9;
        let flow_beyond_lpm = (lo - flow_lpm).max(flow_lpm - hi).max(0.0);
        let status = if flow_beyond_lpm > EPS * hi.max(1.0) {
            EnvelopeStatus::Extrapolated
        } else if self
            .stall_lpm
            .is_some_and(|(a, b)| flow_lpm >= a - EPS && flow_lpm <= b + EPS)
        {
            EnvelopeStatus::Stall
        } else {
            EnvelopeStatus::Inside
        };
        FlowVerdict {
            flow_lpm,
            status,
            psi_deg,
            nearest,
            flow_beyond_lpm: if status == EnvelopeStatus::Extrapolated {
                flow_beyond_lpm
            } else {
                0.0
            },
            psi_beyond_deg: if status == EnvelopeStatus::Extrapolated {
                (psi_deg - nearest.1).abs()
            } else {
                0.0
            },
            psi_sigma_deg: if status == EnvelopeStatus::Extrapolated {
                psi_sigma_deg
            } else {
                Some(0.0)
            },
        }
    }

    /// "Model A's measured 30–60 L/min" or "its Ψ table's 20–80 L/min".
    pub fn describe_range(&self) -> String {
        let (lo, hi) = self.range_lpm();
        let whose = match self.model {
            Some(p) => format!("Model {}'s measured", p.name()),
            None => "its Ψ table's".to_string(),
        };
        format!("{whose} {}–{} L/min", num(lo), num(hi))
    }

    /// "40–50 L/min", the stall band, if any.
    pub fn describe_stall(&self) -> Option<String> {
        self.stall_lpm
            .map(|(a, b)| format!("{}–{} L/min", num(a), num(b)))
    }
}

/// A flow (L/min) or angle (degrees) rounded to 10⁻⁹, so that 30 L/min through m³/s (or 6°
/// through radians) reads back as 30 (6).
fn round_lpm(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// A number with no trailing zeros: 30, 37.5.
fn num(x: f64) -> String {
    let s = format!("{x:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::lpm_to_m3s;

    fn preset(p: Preset) -> (Envelope, Hysteresis) {
        let h = p.params().hysteresis;
        (Envelope::new(&h, Some(p), None), h)
    }

    #[test]
    fn table_ii_flows_are_inside_and_the_paper_band_stalls() {
        for p in Preset::ALL {
            let (e, h) = preset(p);
            let [lo, hi] = p.table_flows_lpm();
            assert_eq!(e.range_lpm(), (lo, hi));
            assert_eq!(e.stall_lpm, Some(PAPER_STALL_BAND_LPM));
            for q in [lo, 0.5 * (lo + 40.0), 39.9, 50.1, 55.0, hi] {
                let v = e.classify(&h, q);
                assert_eq!(
                    v.status,
                    EnvelopeStatus::Inside,
                    "Model {} at {q}",
                    p.name()
                );
                assert_eq!((v.flow_beyond_lpm, v.psi_beyond_deg), (0.0, 0.0));
            }
            for q in [40.0, 45.0, 50.0] {
                assert_eq!(e.classify(&h, q).status, EnvelopeStatus::Stall);
            }
        }
    }

    #[test]
    fn beyond_the_table_it_says_how_far_psi_is_from_a_measured_point() {
        // As measured, extrapolated linearly (the scene's "linear"): Model A's 6° at 30 and 10°
        // at 60 L/min, 4° per 30 L/min, give 26° at 180 L/min.
        let h = Preset::A.measured_params().hysteresis;
        let e = Envelope::new(&h, Some(Preset::A), None);
        let v = e.classify(&h, 180.0);
        assert_eq!(v.status, EnvelopeStatus::Extrapolated);
        assert!((v.psi_deg - 26.0).abs() < 1e-9, "{}", v.psi_deg);
        assert_eq!(v.nearest, (60.0, 10.0));
        assert!((v.flow_beyond_lpm - 120.0).abs() < 1e-9);
        assert!((v.psi_beyond_deg - 16.0).abs() < 1e-9);
        assert_eq!(v.psi_sigma_deg, None, "no estimate for a straight line");
        // Below the table: 15 L/min extrapolates down to 4°, 2° from the 30 L/min point.
        let v = e.classify(&h, 15.0);
        assert_eq!(v.status, EnvelopeStatus::Extrapolated);
        assert_eq!(v.nearest, (30.0, 6.0));
        assert!((v.psi_beyond_deg - 2.0).abs() < 1e-9);
        // The preset (the law): Ψ = 10° + φ·(θ_s(180) − θ_s(60)), θ_s = ρQ²l/(A·k) by hand.
        let (e, h) = preset(Preset::A);
        let phi = crate::actuator::PsiLaw::table_ii().phi;
        let th = |lpm: f64| {
            let q = lpm / 60_000.0;
            (1.2 * q * q * 0.080 / (2.8e-5 * 0.0391)).to_degrees()
        };
        let v = e.classify(&h, 180.0);
        assert_eq!(v.status, EnvelopeStatus::Extrapolated);
        assert!(
            (v.psi_deg - (10.0 + phi * (th(180.0) - th(60.0)))).abs() < 1e-9,
            "{}",
            v.psi_deg
        );
        assert!(
            v.psi_deg > 45.0 && v.psi_deg < 47.0,
            "near the jet's own 45.2°: {}",
            v.psi_deg
        );
        let rel = crate::actuator::PsiLaw::table_ii_report().anchored_per_theta_s;
        let sigma = v.psi_sigma_deg.expect("the law has an error estimate");
        assert!(
            (sigma - rel * (th(180.0) - th(60.0))).abs() < 1e-9,
            "{sigma}"
        );
        // A supply's share that lands on the end point in floating point is still inside.
        let q = crate::actuator::m3s_to_lpm(lpm_to_m3s(240.0) / 4.0);
        assert_eq!(e.classify(&h, q).status, EnvelopeStatus::Inside);
        assert_eq!(e.classify(&h, q).psi_sigma_deg, Some(0.0));
        assert_eq!(e.describe_range(), "Model A's measured 30–60 L/min");
        assert_eq!(e.describe_stall().as_deref(), Some("40–50 L/min"));
    }

    #[test]
    fn an_own_table_or_band_replaces_the_papers() {
        let h = Hysteresis::new(vec![(lpm_to_m3s(20.0), 0.1), (lpm_to_m3s(80.0), 0.2)]).unwrap();
        // A preset with its Ψ table overridden is not Model A's measurement any more.
        let e = Envelope::new(&h, Some(Preset::A), None);
        assert_eq!((e.model, e.stall_lpm), (None, None));
        assert_eq!(e.classify(&h, 45.0).status, EnvelopeStatus::Inside);
        assert!(e.describe_range().starts_with("its Ψ table's 20–80 L/min"));
        let e = Envelope::new(&h, None, Some((lpm_to_m3s(60.0), lpm_to_m3s(70.0))));
        assert_eq!(e.classify(&h, 65.0).status, EnvelopeStatus::Stall);
        assert_eq!(e.classify(&h, 45.0).status, EnvelopeStatus::Inside);
        assert_eq!(e.classify(&h, 90.0).status, EnvelopeStatus::Extrapolated);
        assert!(EnvelopeStatus::Inside < EnvelopeStatus::Stall);
        assert!(EnvelopeStatus::Stall < EnvelopeStatus::Extrapolated);
        assert_eq!(
            EnvelopeStatus::from_name("stall"),
            Some(EnvelopeStatus::Stall)
        );
    }
}
