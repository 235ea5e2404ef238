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
    /// Where the stall band comes from: "scene" (its `stall_band_lpm`), "paper" (the observed
    /// band, noted; the simulation vibrates there) or "free-wall" (the model's own); `None`
    /// without a band.
    pub stall_source: Option<&'static str>,
    /// With `[actuator.free_wall]`: the split at the verdict's flow and the bands it stops in.
    pub free_wall: Option<FreeWallVerdict>,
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

/// What an actuator's free wall does (`summary.json`'s `envelope.free_wall`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FreeWallVerdict {
    /// The flow the split is read at (L/min): the verdict's.
    pub flow_lpm: f64,
    /// The flap's lift there, 0 on its seat to 1 at the centre.
    pub lift: f64,
    /// The net thrust there in units of ρQ²/A.
    pub thrust_factor: f64,
    /// The open and the closed channel's shares of the flow there.
    pub shares: [f64; 2],
    /// The flow (L/min) at which the flap lifts off its seat, if within
    /// [`crate::rod::start::FREE_WALL_SCAN_LPM`].
    pub lift_off_lpm: Option<f64>,
    /// The stop bands the wall gives from the actuator's initial bend (L/min,
    /// [`crate::rod::start::free_wall_bands`] over [`crate::rod::start::FREE_WALL_SCAN_LPM`]).
    pub bands_lpm: Vec<[f64; 2]>,
}

impl FreeWallVerdict {
    /// "free wall: lifted 41% toward the centre at 60 L/min, channels 75% / 25%, thrust
    /// 0.50·ρQ²/A; lifts off at 40.0 L/min; stops from 94.5 L/min on (past the 150 L/min
    /// scanned)".
    pub fn describe(&self) -> String {
        let lift_off = match self.lift_off_lpm {
            Some(q) => format!("lifts off its seat at {q:.1} L/min"),
            None => format!(
                "stays on its seat up to {:.0} L/min",
                crate::rod::start::FREE_WALL_SCAN_LPM.1
            ),
        };
        format!(
            "free wall: lifted {:.0}% toward the centre at {:.1} L/min, channels {:.0}% / {:.0}%, thrust {:.2}·ρQ²/A; {lift_off}; {}",
            100.0 * self.lift,
            self.flow_lpm,
            100.0 * self.shares[0],
            100.0 * self.shares[1],
            self.thrust_factor,
            describe_bands(&self.bands_lpm)
        )
    }
}

/// "no stop band in 5–150 L/min", "stops in 61.0–70.5 L/min" or "stops from 94.5 L/min on
/// (past the 150 L/min scanned)".
fn describe_bands(bands: &[[f64; 2]]) -> String {
    let (lo, hi) = crate::rod::start::FREE_WALL_SCAN_LPM;
    if bands.is_empty() {
        return format!("no stop band in {lo:.0}–{hi:.0} L/min");
    }
    let parts: Vec<String> = bands
        .iter()
        .map(|&[a, b]| {
            if b >= hi {
                format!("from {a:.1} L/min on (past the {hi:.0} L/min scanned)")
            } else {
                format!("in {a:.1}–{b:.1} L/min")
            }
        })
        .collect();
    format!("stops {}", parts.join(" and "))
}

impl ActuatorEnvelope {
    /// What `check` and `run` print about it: empty inside; "Ψ extrapolated to 26.0°, 16.0°
    /// from the nearest measured point (10.0° at 60 L/min)" or "in the stall band
    /// 40–50 L/min, where the paper's prototypes stopped".
    pub fn note(&self) -> String {
        let mut parts = Vec::new();
        if self.status == EnvelopeStatus::Stall {
            let band = self.stall_text.as_deref().unwrap_or("");
            parts.push(match &self.free_wall {
                Some(w) if self.stall_source == Some("free-wall") => format!(
                    "in the free wall's stop band {band}: its flap is lifted {:.0}% of the way to the centre, both channels vent ({:.0}% / {:.0}%) and the net thrust of {:.2}·ρQ²/A does not keep the rod going",
                    100.0 * w.lift,
                    100.0 * w.shares[0],
                    100.0 * w.shares[1],
                    w.thrust_factor
                ),
                _ => format!("in the stall band {band}, where the paper's prototypes stopped"),
            });
        }
        if self.flow_beyond_lpm > 0.0 {
            parts.push(self.extrapolation_note());
        }
        // In the free wall's band the stall says why it does not run.
        let wall_stall =
            self.status == EnvelopeStatus::Stall && self.stall_source == Some("free-wall");
        if let Some(s) = self.startup.as_ref().filter(|_| !wall_stall) {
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
            Some(b) if self.stall_source == Some("free-wall") => {
                format!("{} (the free wall's stop band {b})", self.range_text)
            }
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
    actuator_envelope_cached(scene, i, &mut Cache::default())
}

/// Rod verdicts already computed: start-up (parameters, flow (L/min), initial bend, stall
/// band), and free-wall bands (parameters, initial bend).
#[derive(Default)]
struct Cache {
    startup: Vec<(
        (
            crate::actuator::ActuatorParams,
            f64,
            f64,
            Option<(f64, f64)>,
        ),
        Startup,
    )>,
    bands: Vec<((crate::actuator::ActuatorParams, f64), Vec<(f64, f64)>)>,
}

fn actuator_envelope_cached(scene: &Scene, i: usize, cache: &mut Cache) -> ActuatorEnvelope {
    let a: &ActuatorSpec = &scene.actuators[i];
    let h = &a.params.hysteresis;
    let rho = scene.sim.air_density;
    // A free wall without a band of the scene's own: the band is the model's.
    let wall_bands = (a.params.free_wall.is_some() && a.stall_band.is_none()).then(|| {
        let key = (a.params.clone(), a.initial_angle);
        if let Some((_, b)) = cache.bands.iter().find(|(k, _)| *k == key) {
            return b.clone();
        }
        let (lo, hi) = crate::rod::start::FREE_WALL_SCAN_LPM;
        let b = crate::rod::start::free_wall_bands(&a.params, rho, a.initial_angle, lo, hi);
        cache.bands.push((key, b.clone()));
        b
    });
    let env = match &wall_bands {
        Some(b) => Envelope::with_free_wall(h, a.preset, b.first().copied()),
        None => Envelope::new(h, a.preset, a.stall_band),
    };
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
        if let Some((_, s)) = cache.startup.iter().find(|(k, _)| *k == key) {
            return *s;
        }
        let s = crate::rod::start::startup(&a.params, rho, hi, a.initial_angle, &stalled);
        cache.startup.push((key, s));
        s
    });
    // In the free wall's band the rod stops by the wall's doing: a stall, not a failure to
    // sustain.
    // It says why the rod stops, which "extrapolated" and "no-sustain" would not.
    let wall_stall = hi > 0.0
        && wall_bands.as_ref().is_some_and(|b| {
            b.iter()
                .any(|&(x, y)| [lo, hi].iter().any(|q| (x..=y).contains(q)) || (lo < x && hi > y))
        });
    let status = match startup {
        _ if wall_stall => EnvelopeStatus::Stall,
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
        stall_source: env.stall_lpm.map(|_| env.stall_source.name()),
        free_wall: wall_bands.map(|bands| {
            let q = crate::actuator::lpm_to_m3s(worst.flow_lpm);
            let split = a.params.split(rho, q);
            let (open, closed) = split.shares();
            let (_, scan_hi) = crate::rod::start::FREE_WALL_SCAN_LPM;
            let w = a.params.free_wall.as_ref().expect("a free wall's bands");
            FreeWallVerdict {
                flow_lpm: worst.flow_lpm,
                lift: split.lift,
                thrust_factor: split.thrust_factor,
                shares: [open, closed],
                lift_off_lpm: w
                    .lift_off_flow(
                        rho,
                        a.params.channel_area,
                        crate::actuator::lpm_to_m3s(scan_hi),
                    )
                    .map(|q| (m3s_to_lpm(q) * 10.0).round() / 10.0),
                bands_lpm: bands.iter().map(|&(x, y)| [x, y]).collect(),
            }
        }),
        field,
        range_text: env.describe_range(),
        stall_text: env.describe_stall(),
    }
}

/// Every actuator of `scene` against its envelope, in scene order.
pub fn envelope(scene: &Scene) -> Vec<ActuatorEnvelope> {
    let mut cache = Cache::default();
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
