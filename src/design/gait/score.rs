//! A candidate's score from its members' rig reports (the scene run a few ways that should not
//! matter, [`crate::spread`]): the objective's median over the members, minus [`WEIGHT`] times
//! the sum of its violations. Each violation is 0 for a robot that walks as asked and grows
//! continuously with how far it is from that, so the search is led back towards walking:
//!
//! | violation | what it measures |
//! | --- | --- |
//! | regime | fraction of the members whose regime is not `stepping` |
//! | legs | per member and leg of the first solid, the distance of its duty factor from [`DUTY_BAND`] over the band's lower edge (a leg that never touches: 1), plus 1 if its jet stopped switching; mean over members and legs |
//! | heading | median \|heading drift\| beyond [`HEADING_LIMIT_DEG`], over that limit |
//! | spread | the largest member's distance from the median speed, as a fraction of the median, beyond [`SPREAD_LIMIT`], over that limit (at most 5) |
//! | margins | with `--margins`, the regime, legs and heading violations of each margin run (flow ±10%, ground friction ±20%: runs whose speed may change, but not their gait), summed |
//!
//! With `--terrain`, the candidate is also run (the same members) on each terrain, and its
//! score is the worst of its score as given and its score on each terrain (margins included).
//!
//! With no violation the score is the objective itself: the median forward speed (mm/s) for
//! `speed` and `speed-at-flow`, minus the median cost of transport for `cot`. [`WEIGHT`] is
//! large enough that any walking design outscores any non-walking one. A candidate that fails
//! the scene's checks, is outside the envelope, exceeds `--max-flow-lpm` or blows up is
//! infeasible and scores [`INFEASIBLE`].

use crate::gait::Regime;
use crate::rig::RigReport;
use crate::rig::intervals::interval;

/// The band a stepping leg's duty factor must lie in.
pub const DUTY_BAND: (f64, f64) = (0.2, 0.8);
/// Heading drift allowed before it is penalised (degrees).
pub const HEADING_LIMIT_DEG: f64 = 15.0;
/// Relative spread of the members' speeds allowed before it is penalised.
pub const SPREAD_LIMIT: f64 = 0.05;
/// Score units per unit of violation.
pub const WEIGHT: f64 = 1000.0;
/// The score of an infeasible candidate.
pub const INFEASIBLE: f64 = -1.0e6;

/// What the search maximises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Forward speed of the first solid (mm/s).
    Speed,
    /// Cost of transport, minimised (the score is its negative).
    CostOfTransport,
    /// Forward speed, with every actuator at most `--max-flow-lpm`.
    SpeedAtFlow,
}

impl Objective {
    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Speed => "speed",
            Self::CostOfTransport => "cot",
            Self::SpeedAtFlow => "speed-at-flow",
        }
    }

    /// Parses [`Self::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        [Self::Speed, Self::CostOfTransport, Self::SpeedAtFlow]
            .into_iter()
            .find(|o| o.name() == s)
    }

    /// The score's unit, for figures.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Speed | Self::SpeedAtFlow => "score (mm/s)",
            Self::CostOfTransport => "score (−cost of transport)",
        }
    }

    /// The objective itself, without penalties, as the convergence figure's axis reads it.
    pub fn objective_label(self) -> &'static str {
        match self {
            Self::Speed | Self::SpeedAtFlow => "forward speed (mm/s)",
            Self::CostOfTransport => "cost of transport",
        }
    }
}

/// A candidate's violations (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Penalties {
    /// Members not stepping (fraction).
    pub regime: f64,
    /// Legs not stepping (mean over members and legs).
    pub legs: f64,
    /// Heading drift beyond the limit.
    pub heading: f64,
    /// Speed spread beyond the limit.
    pub spread: f64,
    /// The search point outside the fields' bounds (squared distance, in units of the bounds).
    pub bounds: f64,
    /// With `--margins`: the margin runs' regime, legs and heading violations, summed.
    #[serde(default)]
    pub margins: f64,
}

impl Penalties {
    /// The sum of the violations.
    pub fn total(&self) -> f64 {
        self.regime + self.legs + self.heading + self.spread + self.bounds + self.margins
    }
}

/// What a feasible candidate's members did.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measured {
    /// The objective's median over the members (mm/s, or the cost of transport).
    pub objective: f64,
    /// The first solid's speed, median [min, max] (mm/s).
    pub speed_mm_s: Option<[f64; 3]>,
    /// The same in body lengths per second.
    pub speed_body_lengths_s: Option<[f64; 3]>,
    /// Its heading drift, median [min, max] (degrees).
    pub heading_deg: Option<[f64; 3]>,
    /// Its cost of transport, median [min, max].
    pub cost_of_transport: Option<[f64; 3]>,
    /// Each leg's duty factor, median [min, max], with its name.
    pub duty: Vec<(String, Option<[f64; 3]>)>,
    /// Each member's regime.
    pub regimes: Vec<String>,
    /// The violations.
    pub penalties: Penalties,
    /// With `--margins`: each margin run's label, regime and speed (mm/s).
    #[serde(default)]
    pub margins: Vec<(String, String, Option<f64>)>,
    /// With `--terrain`: what the members did on each terrain.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub terrains: Vec<TerrainScore>,
}

/// A candidate's members on one `--terrain`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TerrainScore {
    /// The terrain's sets, `FIELD=VALUE;…`.
    pub terrain: String,
    /// The score there (before the margins).
    pub score: f64,
    /// The objective's median there.
    pub objective: f64,
    /// The first solid's speed there, median [min, max] (mm/s).
    pub speed_mm_s: Option<[f64; 3]>,
    /// Each member's regime there.
    pub regimes: Vec<String>,
}

fn median_of(xs: &[f64]) -> Option<f64> {
    interval(xs).map(|i| i[0])
}

/// The legs of the first solid in `reports[0]` (else, a conveyor, every actuator).
fn legs_of(reports: &[RigReport]) -> Vec<usize> {
    let Some(first) = reports.first().and_then(|r| r.solids.first()) else {
        return Vec::new();
    };
    let carried: Vec<usize> = reports[0]
        .actuators
        .iter()
        .enumerate()
        .filter(|(_, a)| first.actuators.contains(&a.name))
        .map(|(i, _)| i)
        .collect();
    if carried.is_empty() {
        (0..reports[0].actuators.len()).collect()
    } else {
        carried
    }
}

fn regime_of(r: &RigReport) -> Regime {
    r.solids[0].regime.unwrap_or(r.regime)
}

/// The regime, legs and heading violations of `reports` (module docs), legs `legs`.
fn walking(reports: &[RigReport], legs: &[usize]) -> (f64, f64, f64) {
    let n = reports.len().max(1) as f64;
    let regime = reports
        .iter()
        .filter(|r| regime_of(r) != Regime::Stepping)
        .count() as f64
        / n;
    let mut legs_p = 0.0;
    if !legs.is_empty() {
        let mut sum = 0.0;
        for r in reports {
            for &i in legs {
                let g = &r.actuators[i].leg;
                let d = g.gait.duty_factor;
                let out = (DUTY_BAND.0 - d).max(d - DUTY_BAND.1).max(0.0) / DUTY_BAND.0;
                sum += out + if g.switching { 0.0 } else { 1.0 };
            }
        }
        legs_p = sum / (n * legs.len() as f64);
    }
    let headings: Option<Vec<f64>> = reports
        .iter()
        .map(|r| r.solids[0].heading_drift_deg.map(f64::abs))
        .collect();
    let heading = headings.as_deref().and_then(median_of).map_or(1.0, |h| {
        (h - HEADING_LIMIT_DEG).max(0.0) / HEADING_LIMIT_DEG
    });
    (regime, legs_p, heading)
}

/// The margin runs' violations (`--margins`): each run's regime, legs and heading violations,
/// summed over the runs (one margin run that parks costs as much as every member parking),
/// and each run's label, regime and speed.
pub fn margins(
    labels: &[String],
    reports: &[RigReport],
) -> (f64, Vec<(String, String, Option<f64>)>) {
    let legs = legs_of(reports);
    let mut total = 0.0;
    let mut rows = Vec::new();
    for (l, r) in labels.iter().zip(reports) {
        if r.solids.is_empty() {
            continue;
        }
        let (a, b, c) = walking(std::slice::from_ref(r), &legs);
        total += a + b + c;
        rows.push((
            l.clone(),
            regime_of(r).name().to_string(),
            r.solids[0].mean_speed_mm_s,
        ));
    }
    (total, rows)
}

/// Scores the members' `reports` (member order, the nominal first) for `objective`, with
/// `bounds` the search point's violation of the fields' bounds. Returns the score and what was
/// measured; `None` for the measure when the reports have no solid to score.
pub fn score(reports: &[RigReport], objective: Objective, bounds: f64) -> (f64, Option<Measured>) {
    if reports.first().is_none_or(|r| r.solids.is_empty()) {
        return (INFEASIBLE, None);
    }
    let series = |f: &dyn Fn(&RigReport) -> Option<f64>| -> Option<Vec<f64>> {
        reports.iter().map(f).collect()
    };
    let speeds = series(&|r| r.solids[0].mean_speed_mm_s);
    let bls = series(&|r| r.solids[0].mean_speed_body_lengths_s);
    let headings = series(&|r| r.solids[0].heading_drift_deg);
    let cots = series(&|r| r.solids[0].cost_of_transport);
    // The legs: those the first solid carries, else (a conveyor) every actuator.
    let legs = legs_of(reports);
    let (regime, legs_p, heading) = walking(reports, &legs);
    let mut p = Penalties {
        regime,
        legs: legs_p,
        heading,
        bounds,
        ..Penalties::default()
    };
    let speed = speeds.as_deref().and_then(interval);
    if let (Some(s), Some(all)) = (speed, speeds.as_deref()) {
        let worst = all.iter().map(|v| (v - s[0]).abs()).fold(0.0, f64::max);
        let rel = worst / s[0].abs().max(1e-9);
        p.spread = ((rel - SPREAD_LIMIT).max(0.0) / SPREAD_LIMIT).min(5.0);
    } else {
        p.spread = 5.0;
    }
    let cot = cots.as_deref().and_then(interval);
    let value = match objective {
        Objective::Speed | Objective::SpeedAtFlow => speed.map(|s| s[0]),
        Objective::CostOfTransport => cot.map(|c| -c[0]),
    };
    let Some(value) = value else {
        return (INFEASIBLE, None);
    };
    let score = value - WEIGHT * p.total();
    let measured = Measured {
        objective: match objective {
            Objective::CostOfTransport => -value,
            _ => value,
        },
        speed_mm_s: speed,
        speed_body_lengths_s: bls.as_deref().and_then(interval),
        heading_deg: headings.as_deref().and_then(interval),
        cost_of_transport: cot,
        duty: legs
            .iter()
            .map(|&i| {
                let d: Vec<f64> = reports
                    .iter()
                    .map(|r| r.actuators[i].leg.gait.duty_factor)
                    .collect();
                (reports[0].actuators[i].name.clone(), interval(&d))
            })
            .collect(),
        regimes: reports
            .iter()
            .map(|r| regime_of(r).name().to_string())
            .collect(),
        penalties: p,
        margins: Vec::new(),
        terrains: Vec::new(),
    };
    (score, Some(measured))
}
