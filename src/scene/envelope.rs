//! Each actuator's flows read against its measured envelope ([`crate::actuator::Envelope`]):
//! inside the flows its Ψ was measured at, in the stall band, or extrapolated, and by how far.
//! `[sim] envelope = "strict"` (or `--envelope strict`) refuses a scene with any actuator not
//! inside; the default, `"warn"`, runs it and says so in `check`, `run`, `summary.json`,
//! `sweep.csv`, the gait map and Python's `Result`.
//!
//! An actuator fed by a scheduled supply is read at the lowest and highest non-zero flow its
//! share of the schedule reaches (a schedule is piecewise linear, so those are at its points),
//! and in the stall band if the schedule passes through it. Zero flow (a supply turned off) has
//! no jet, so nothing to extrapolate.

use super::{ActuatorSpec, Scene};
use crate::actuator::{Envelope, EnvelopeStatus, FlowVerdict, m3s_to_lpm};
use crate::error::{Error, Result};
use crate::rod::start::Startup;

/// What `[sim] envelope` asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EnvelopeMode {
    /// Run outside the envelope, and say so (the default).
    #[default]
    Warn,
    /// Refuse an actuator outside the envelope (extrapolated or in the stall band).
    Strict,
}

impl EnvelopeMode {
    /// "warn" or "strict".
    pub fn name(self) -> &'static str {
        match self {
            Self::Warn => "warn",
            Self::Strict => "strict",
        }
    }

    /// Parses [`Self::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "warn" => Some(Self::Warn),
            "strict" => Some(Self::Strict),
            _ => None,
        }
    }
}

/// One actuator against its envelope (`summary.json`'s `envelope` of each actuator).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ActuatorEnvelope {
    /// Actuator name.
    pub name: String,
    /// "A".."D" when its Ψ table is that Table II row, else `None` (its own table).
    pub model: Option<&'static str>,
    /// Where its flows lie: the worst of them.
    pub status: EnvelopeStatus,
    /// The lowest and highest non-zero flow it gets over the run (L/min).
    pub flow_lpm: [f64; 2],
    /// The flows its Ψ was measured at, lowest and highest (L/min).
    pub measured_flow_lpm: [f64; 2],
    /// The band where it stalls (L/min), if any.
    pub stall_band_lpm: Option<[f64; 2]>,
    /// The flow the verdict is about (L/min): the worst of its flows.
    pub worst_flow_lpm: f64,
    /// Ψ at that flow (degrees).
    pub psi_deg: f64,
    /// The measured point nearest that flow, `[flow (L/min), Ψ (degrees)]`.
    pub nearest_measured: [f64; 2],
    /// How far that flow is outside the measured flows (L/min; 0 unless extrapolated).
    pub flow_beyond_lpm: f64,
    /// How far Ψ there is from the nearest measured Ψ (degrees; 0 unless extrapolated).
    pub psi_beyond_deg: f64,
    /// One σ of Ψ there (degrees): 0 inside the measured flows; extrapolated by the law, its
    /// held-out error ([`crate::actuator::PsiLaw`]); `None` extrapolated linearly (no estimate).
    pub psi_sigma_deg: Option<f64>,
    /// How Ψ is extrapolated outside the measured flows: "law" or "linear".
    pub psi_rule: &'static str,
    /// The rod model at its highest flow: whether it sustains from its initial bend, starts from
    /// rest, the flow it starts from rest from and the bend it needs below that
    /// ([`crate::rod::start`]); `None` without a jet (no flow, or stalled).
    pub startup: Option<Startup>,
    /// Where the flow is set in the scene (`actuator[i].flow_lpm` or `supply[j].flow_lpm`).
    #[serde(skip)]
    pub field: String,
    /// "Model A's measured 30–60 L/min".
    #[serde(skip)]
    pub range_text: String,
    /// "40–50 L/min", its stall band, if any.
    #[serde(skip)]
    pub stall_text: Option<String>,
}

impl ActuatorEnvelope {
    /// What `check` and `run` print about it: empty inside; "Ψ extrapolated to 26.0°, 16.0°
    /// from the nearest measured point (10.0° at 60 L/min)" or "in the stall band
    /// 40–50 L/min, where the paper's prototypes stopped".
    pub fn note(&self) -> String {
        let mut parts = Vec::new();
        if self.status == EnvelopeStatus::Stall {
            parts.push(format!(
                "in the stall band {}, where the paper's prototypes stopped",
                self.stall_text.as_deref().unwrap_or("")
            ));
        }
        if self.flow_beyond_lpm > 0.0 {
            parts.push(self.extrapolation_note());
        }
        if let Some(s) = &self.startup {
            parts.extend(startup_note(s));
        }
        parts.join("; ")
    }

    /// "Ψ extrapolated by Table II's release law to 46.1° ± 3.4°, …".
    fn extrapolation_note(&self) -> String {
        let (rule, sigma) = match self.psi_sigma_deg {
            Some(s) if self.psi_rule == "law" => (
                "by Table II's release law",
                format!(" ± {s:.1}° (1σ, held out)"),
            ),
            _ => ("linearly", String::new()),
        };
        format!(
            "Ψ extrapolated {rule} to {:.1}°{sigma}, {:.1}° from the nearest measured point ({:.1}° at {:.0} L/min)",
            self.psi_deg, self.psi_beyond_deg, self.nearest_measured[1], self.nearest_measured[0]
        )
    }

    /// "Model A's measured 30–60 L/min (stall band 40–50 L/min)".
    pub fn range(&self) -> String {
        match &self.stall_text {
            Some(b) => format!("{} (stall band {b})", self.range_text),
            None => self.range_text.clone(),
        }
    }

    /// The strict mode's one-line message.
    fn refusal(&self) -> String {
        let where_ = if self.flow_beyond_lpm > 0.0 {
            format!("outside {}: {}", self.range_text, self.note())
        } else {
            self.note()
        };
        let within = match &self.stall_text {
            Some(b) => format!("{} and out of {b}", self.range_text),
            None => self.range_text.clone(),
        };
        format!(
            "actuator `{}` runs at {:.1} L/min, {where_}; set its flow within {within}, or drop `envelope = \"strict\"` / `--envelope strict` to run it with a warning",
            self.name, self.worst_flow_lpm
        )
    }
}

/// What `check` and `run` say of a rod that does not start or does not sustain.
fn startup_note(s: &Startup) -> Option<String> {
    let starts = match s.start_flow_lpm {
        Some(x) => format!("from rest it starts from {x:.1} L/min"),
        None => format!(
            "from rest it starts at no flow up to {:.0} L/min",
            crate::rod::start::MAX_START_FLOW_LPM
        ),
    };
    if !s.sustains {
        return Some(match s.min_bend_deg {
            // A larger bend would start it: the scene's is too small.
            Some(b) if b > s.initial_bend_deg.abs() => format!(
                "does not start at {:.1} L/min from its {:.1}° bend: it needs a bend past {b:.1}°, or {starts}",
                s.flow_lpm,
                s.initial_bend_deg.abs()
            ),
            _ => format!(
                "does not sustain at {:.1} L/min from any bend (the rod model: the switch's work per cycle does not make up what the damper takes); {starts}",
                s.flow_lpm
            ),
        });
    }
    if s.starts_from_rest {
        return None;
    }
    let bend = match s.min_bend_deg {
        Some(b) => format!(
            "at {:.1} L/min it needs an initial bend past {b:.1}°",
            s.flow_lpm
        ),
        None => format!("at {:.1} L/min no initial bend starts it", s.flow_lpm),
    };
    Some(match s.start_flow_lpm {
        Some(x) => format!("does not start from rest below {x:.1} L/min: {bend}"),
        None => format!("does not start from rest: {bend}"),
    })
}

/// The lowest and highest non-zero flow actuator `i` gets (m³/s), and the field that sets it.
fn flows(scene: &Scene, i: usize) -> (f64, f64, String) {
    let a = &scene.actuators[i];
    match a.feed {
        Some(f) => {
            let s = &scene.supplies[f.supply];
            let qs: Vec<f64> = s
                .schedule
                .iter()
                .map(|p| p.1 * f.share)
                .filter(|&q| q > 0.0)
                .collect();
            let field = if s.is_scheduled() {
                format!("supply[{}].schedule", f.supply)
            } else {
                format!("supply[{}].flow_lpm", f.supply)
            };
            let lo = qs.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = qs.iter().copied().fold(0.0, f64::max);
            if qs.is_empty() {
                (0.0, 0.0, field)
            } else {
                (lo, hi, field)
            }
        }
        None => (a.flow, a.flow, format!("actuator[{i}].flow_lpm")),
    }
}

/// Actuator `i` of `scene` against its envelope.
pub fn actuator_envelope(scene: &Scene, i: usize) -> ActuatorEnvelope {
    actuator_envelope_cached(scene, i, &mut Vec::new())
}

/// Rod start-up verdicts already computed: (parameters, flow (L/min), initial bend, stall band).
type StartupCache = Vec<(
    (
        crate::actuator::ActuatorParams,
        f64,
        f64,
        Option<(f64, f64)>,
    ),
    Startup,
)>;

fn actuator_envelope_cached(scene: &Scene, i: usize, cache: &mut StartupCache) -> ActuatorEnvelope {
    let a: &ActuatorSpec = &scene.actuators[i];
    let h = &a.params.hysteresis;
    let env = Envelope::new(h, a.preset, a.stall_band);
    let (lo, hi, field) = flows(scene, i);
    let (lo, hi) = (m3s_to_lpm(lo), m3s_to_lpm(hi));
    let mut verdicts: Vec<FlowVerdict> = Vec::new();
    if hi > 0.0 {
        verdicts.push(env.classify(h, lo));
        verdicts.push(env.classify(h, hi));
        // A schedule between lo and hi passes every flow between them, the stall band's too.
        if let Some((a, b)) = env.stall_lpm {
            for q in [a, b] {
                if q > lo && q < hi {
                    verdicts.push(env.classify(h, q));
                }
            }
        }
    }
    let worst = verdicts
        .iter()
        .copied()
        .max_by(|x, y| {
            x.status
                .cmp(&y.status)
                .then(x.psi_beyond_deg.total_cmp(&y.psi_beyond_deg))
        })
        // No jet at all: nothing is extrapolated.
        .unwrap_or_else(|| FlowVerdict {
            status: EnvelopeStatus::Inside,
            ..env.classify(h, env.range_lpm().0)
        });
    let (mlo, mhi) = env.range_lpm();
    let stalled = |q: f64| a.stall_band.is_some_and(|(lo, hi)| (lo..=hi).contains(&q));
    let startup = (hi > 0.0 && !stalled(crate::actuator::lpm_to_m3s(hi))).then(|| {
        let key = (a.params.clone(), hi, a.initial_angle, a.stall_band);
        if let Some((_, s)) = cache.iter().find(|(k, _)| *k == key) {
            return *s;
        }
        let s = crate::rod::start::startup(
            &a.params,
            scene.sim.air_density,
            hi,
            a.initial_angle,
            &stalled,
        );
        cache.push((key, s));
        s
    });
    let status = match startup {
        Some(s) if !s.sustains => EnvelopeStatus::NoSustain,
        Some(s) if !s.starts_from_rest => worst.status.max(EnvelopeStatus::NoStart),
        _ => worst.status,
    };
    ActuatorEnvelope {
        name: a.name.clone(),
        model: env.model.map(|p| p.name()),
        status,
        flow_lpm: [lo, hi],
        measured_flow_lpm: [mlo, mhi],
        stall_band_lpm: env.stall_lpm.map(|(a, b)| [a, b]),
        worst_flow_lpm: worst.flow_lpm,
        psi_deg: worst.psi_deg,
        nearest_measured: [worst.nearest.0, worst.nearest.1],
        flow_beyond_lpm: worst.flow_beyond_lpm,
        psi_beyond_deg: worst.psi_beyond_deg,
        psi_sigma_deg: worst.psi_sigma_deg,
        psi_rule: h.extrapolation().name(),
        startup,
        field,
        range_text: env.describe_range(),
        stall_text: env.describe_stall(),
    }
}

/// Every actuator of `scene` against its envelope, in scene order.
pub fn envelope(scene: &Scene) -> Vec<ActuatorEnvelope> {
    let mut cache = Vec::new();
    (0..scene.actuators.len())
        .map(|i| actuator_envelope_cached(scene, i, &mut cache))
        .collect()
}

/// The worst status of `env` (inside when empty).
pub fn worst(env: &[ActuatorEnvelope]) -> EnvelopeStatus {
    env.iter()
        .map(|e| e.status)
        .max()
        .unwrap_or(EnvelopeStatus::Inside)
}

/// The largest Ψ extrapolation of `env` (degrees).
pub fn worst_psi_beyond_deg(env: &[ActuatorEnvelope]) -> f64 {
    env.iter().map(|e| e.psi_beyond_deg).fold(0.0, f64::max)
}

/// Under `envelope = "strict"`, the first actuator outside its envelope (stalled, extrapolated or
/// not sustained; one that would only not start from rest runs from its bend) as a field error
/// (located in `src`, the scene's text, when given); otherwise nothing.
pub fn enforce(scene: &Scene, src: Option<&str>) -> Result<()> {
    if scene.sim.envelope != EnvelopeMode::Strict {
        return Ok(());
    }
    // An actuator that only would not start from rest runs from its own bend: reported, not
    // refused.
    match envelope(scene)
        .into_iter()
        .find(|e| e.status > EnvelopeStatus::NoStart)
    {
        None => Ok(()),
        Some(e) => Err(Error::SceneField {
            path: scene.path.clone(),
            location: src.and_then(|s| super::locate::locate_field(s, &e.field)),
            message: e.refusal(),
            field: e.field,
        }),
    }
}
