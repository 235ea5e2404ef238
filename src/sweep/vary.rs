//! `jetflex sweep SCENE --vary FIELD=LO:HI:STEP [--vary …]`: any scene field over a grid, every
//! case run without rendering, in parallel, read into the rig's numbers and its regime; then
//! `sweep.csv` and, with two fields, the gait map (forward speed over the two fields, the regime
//! in each cell), with one field the gait curve (forward speed against the field, the regime at
//! each case, the `--spread` as error bars). Both figures are drawn from `sweep.csv`'s text, so
//! that `jetflex merge` redraws them byte for byte.
//!
//! Each case is the scene's text with `--set` overrides written in ([`crate::scene::SetField`]),
//! so a case is validated exactly as a file would be. Every case is validated before any runs:
//! a bad path, type or value is one error, not a sweep of failures. A case whose simulation
//! blows up is a row with regime `diverged` and no numbers, not the end of the sweep.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::output::{StagedDir, write_atomic};
use crate::plot::{CurvePoint, GaitCurve, GaitMap};
use crate::scene::{Overrides, Scene, SetField};

/// One `--vary FIELD=LO:HI:STEP`.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The field path (as for `--set`).
    pub path: String,
    /// The values, in order.
    pub values: Vec<f64>,
}

/// `FIELD=RANGE` split into the field path and the range's `:`-separated numbers, each checked
/// finite; `usage` ("FIELD=LO:HI:STEP", with `example`) goes into the messages. Shared by
/// `sweep --vary` and `design gait --vary`.
pub(crate) fn field_and_numbers(
    s: &str,
    usage: &str,
    example: &str,
) -> std::result::Result<(String, Vec<f64>), String> {
    let (path, range) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not {usage}, e.g. {example}"))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(format!("`{s}` names no field"));
    }
    let numbers = range
        .split(':')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("`{p}` in `{s}` is not a number; use {usage}"))
        })
        .collect::<std::result::Result<Vec<f64>, String>>()?;
    Ok((path.to_string(), numbers))
}

impl Vary {
    /// Parses `FIELD=LO:HI:STEP` (inclusive of HI when the steps land on it) or `FIELD=V`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let (path, parts) =
            field_and_numbers(s, "FIELD=LO:HI:STEP", "ground.friction=0.3:0.7:0.1")?;
        let values = match *parts.as_slice() {
            [v] => vec![v],
            [lo, hi, step] => {
                if step <= 0.0 {
                    return Err(format!("the step in `{s}` must be positive"));
                }
                if hi < lo {
                    return Err(format!("HI is below LO in `{s}`"));
                }
                let n = ((hi - lo) / step + 1e-9).floor();
                if n > 1000.0 {
                    return Err(format!(
                        "`{s}` has more than 1000 values: use a larger step"
                    ));
                }
                (0..=n as usize)
                    .map(|i| super::grid_value(lo, step, i))
                    .collect()
            }
            _ => return Err(format!("`{s}` is not FIELD=LO:HI:STEP")),
        };
        Ok(Self { path, values })
    }
}

/// A number as a TOML value: integers without a decimal point (so integer fields take them).
pub(crate) fn toml_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// What one case measured.
#[derive(Clone, Debug, PartialEq)]
pub struct VaryResult {
    /// The rig's numbers (`None` for a scene that is not a rig).
    pub rig: Option<crate::rig::RigReport>,
    /// Per actuator: the oscillation.
    pub oscillations: Vec<crate::analysis::Oscillation>,
}

/// One row: the values of the varied fields and what the case did.
#[derive(Clone, Debug)]
pub struct VaryRow {
    /// One value per varied field.
    pub values: Vec<f64>,
    /// The result, or the simulation's error.
    pub result: std::result::Result<VaryResult, String>,
    /// The worst of its actuators' envelopes ([`crate::scene::envelope`]).
    pub envelope: crate::actuator::EnvelopeStatus,
    /// Its largest Ψ extrapolation (degrees; 0 when none is extrapolated).
    pub psi_beyond_deg: f64,
}

impl VaryRow {
    /// The row of a case: its values, the scene it ran and what it did.
    pub fn new(
        values: Vec<f64>,
        scene: &Scene,
        result: std::result::Result<VaryResult, String>,
    ) -> Self {
        let env = crate::scene::envelope::envelope(scene);
        Self {
            values,
            result,
            envelope: crate::scene::envelope::worst(&env),
            psi_beyond_deg: crate::scene::envelope::worst_psi_beyond_deg(&env),
        }
    }
}

impl VaryRow {
    /// The regime word: the rig's, `parked`/`vibrating` for actuators on fixed bases, or
    /// `diverged`.
    pub fn regime(&self) -> &'static str {
        match &self.result {
            Ok(r) => match &r.rig {
                Some(rig) => rig.regime.name(),
                None if r
                    .oscillations
                    .iter()
                    .filter(|o| o.sustained.is_yes())
                    .count()
                    * 2
                    >= r.oscillations.len() =>
                {
                    "vibrating"
                }
                None => "parked",
            },
            Err(_) => "diverged",
        }
    }

    /// Whether the members of its `--spread` found different regimes for the first body.
    pub fn regimes_differ(&self) -> bool {
        let sp = self
            .result
            .as_ref()
            .ok()
            .and_then(|r| r.rig.as_ref()?.spread.as_ref());
        sp.and_then(|s| s.solids.first())
            .is_some_and(|b| !b.regime_agrees)
    }

    /// Forward speed of the first body (mm/s), if any.
    pub fn speed_mm_s(&self) -> Option<f64> {
        let r = self.result.as_ref().ok()?.rig.as_ref()?;
        r.solids.first()?.mean_speed_mm_s
    }
}

/// The scene of every case: `base` sets, then one set per varied field. Fails on the first case
/// that does not validate.
pub fn cases(
    path: &Path,
    src: &str,
    base: &[SetField],
    vary: &[Vary],
) -> Result<Vec<(Vec<f64>, Scene)>> {
    let mut grid: Vec<Vec<f64>> = vec![Vec::new()];
    for v in vary {
        grid = grid
            .into_iter()
            .flat_map(|g| {
                v.values.iter().map(move |&x| {
                    let mut g = g.clone();
                    g.push(x);
                    g
                })
            })
            .collect();
    }
    grid.into_iter()
        .map(|values| {
            let mut sets = base.to_vec();
            sets.extend(vary.iter().zip(&values).map(|(v, &x)| SetField {
                path: v.path.clone(),
                value: toml_number(x),
            }));
            let scene = Scene::parse_with_sets(path, src, &Overrides::default(), &sets)?;
            Ok((values, scene))
        })
        .collect()
}

/// The scene file's text.
fn read_scene(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        action: crate::error::READ_SCENE,
        source,
    })
}

/// Runs one case; with `spread` K, also its K − 1 other members ([`crate::spread`]), whose
/// intervals go into the rig report.
pub fn run_case(
    scene: &Scene,
    spread: Option<crate::spread::Bounds>,
) -> std::result::Result<VaryResult, String> {
    let run = crate::run::simulate(scene, false, &mut |_, _| {}).map_err(|e| e.to_string())?;
    let mut rig = run.rig;
    if let (Some(b), Some(r)) = (spread, rig.as_mut()) {
        let members = b.others(scene).map_err(|e| e.to_string())?;
        r.spread = Some(members.with_nominal(r));
    }
    Ok(VaryResult {
        rig,
        oscillations: run.oscillations,
    })
}

/// The grid of `vary` over the scene `src` (from `path`) with `base` sets, each cell run (and
/// with `spread` K, K ways) on `jobs` threads: its first cell's scene (which names the CSV's
/// columns) and the rows, in grid order. Checks the spread before any case runs.
pub fn run_grid(
    path: &Path,
    src: &str,
    base: &[SetField],
    vary: &[Vary],
    jobs: usize,
    spread: Option<crate::spread::Bounds>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Scene, Vec<VaryRow>)> {
    let cases = cases(path, src, base, vary)?;
    let scene = cases
        .first()
        .map(|c| c.1.clone())
        .expect("a grid has at least one case");
    if let Some(b) = spread {
        b.check(&scene)?;
    }
    let rows = run(cases, jobs, spread, progress)?;
    Ok((scene, rows))
}

/// Runs every case on `jobs` threads; `progress(done, total)` after each.
pub fn run(
    cases: Vec<(Vec<f64>, Scene)>,
    jobs: usize,
    spread: Option<crate::spread::Bounds>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<VaryRow>> {
    let total = cases.len();
    let done = AtomicUsize::new(0);
    let pool = super::pool(jobs)?;
    Ok(pool.install(|| {
        cases
            .into_par_iter()
            .map(|(values, scene)| {
                let result = run_case(&scene, spread);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                VaryRow::new(values, &scene, result)
            })
            .collect()
    }))
}

fn opt(v: Option<f64>) -> String {
    // `+ 0.0` turns −0 into 0, so that no cell reads "-0.0000".
    v.map_or(String::new(), |v| format!("{:.4}", v + 0.0))
}

/// `sweep.csv`: one column per varied field, then `regime`, the first body's
/// `mean_speed_mm_s,net_displacement_mm,heading_drift_deg,path_angle_deg,cost_of_transport,airborne_fraction,uphill_speed_mm_s,climb_mm`
/// (the speed up a tilted ground's slope, empty on level ground, and the rise of its centre
/// against gravity), the case's `envelope` (the worst of its actuators': inside, stall,
/// extrapolated) and `envelope_psi_beyond_deg` (its largest Ψ extrapolation), then per actuator
/// `<name>_frequency_hz,<name>_sustained,<name>_duty_factor,<name>_stride_hz` (empty where not
/// defined: no rig, no frequency, a diverged case). With `spread`, then `regime_agrees` and the
/// `_lo`/`_hi` bounds over the members of the first body's speed, heading drift, cost of
/// transport and uphill speed, and of each actuator's duty factor and stride frequency.
///
/// Readers ([`gait_map_from_csv`], [`gait_curve_from_csv`]) find the columns by name.
pub fn to_csv(scene: &Scene, vary: &[Vary], rows: &[VaryRow], spread: bool) -> String {
    let mut out = csv_header(scene, vary, spread);
    out.push('\n');
    for r in rows {
        out.push_str(&row_line(scene, r, spread));
    }
    out
}

/// The header of a `--vary` sweep's `sweep.csv` (no newline).
pub fn csv_header(scene: &Scene, vary: &[Vary], spread: bool) -> String {
    let mut out = String::new();
    for v in vary {
        let _ = write!(out, "{},", v.path);
    }
    out.push_str("regime,mean_speed_mm_s,net_displacement_mm,heading_drift_deg,path_angle_deg,cost_of_transport,airborne_fraction,uphill_speed_mm_s,climb_mm,envelope,envelope_psi_beyond_deg");
    for a in &scene.actuators {
        let n = &a.name;
        let _ = write!(
            out,
            ",{n}_frequency_hz,{n}_sustained,{n}_duty_factor,{n}_stride_hz"
        );
    }
    if spread {
        out.push_str(",regime_agrees");
        for c in [
            "mean_speed_mm_s",
            "heading_drift_deg",
            "cost_of_transport",
            "uphill_speed_mm_s",
        ] {
            let _ = write!(out, ",{c}_lo,{c}_hi");
        }
        for a in &scene.actuators {
            let n = &a.name;
            let _ = write!(
                out,
                ",{n}_duty_factor_lo,{n}_duty_factor_hi,{n}_stride_hz_lo,{n}_stride_hz_hi"
            );
        }
    }
    out
}

/// One row of a `--vary` sweep's `sweep.csv`, with its newline.
pub fn row_line(scene: &Scene, r: &VaryRow, spread: bool) -> String {
    let mut out = String::new();
    {
        for v in &r.values {
            let _ = write!(out, "{v},");
        }
        out.push_str(r.regime());
        let res = r.result.as_ref().ok();
        let body = res
            .and_then(|x| x.rig.as_ref())
            .and_then(|g| g.solids.first());
        for v in [
            body.and_then(|b| b.mean_speed_mm_s),
            body.and_then(|b| b.net_displacement_mm),
            body.and_then(|b| b.heading_drift_deg),
            body.and_then(|b| b.path_angle_deg),
            body.and_then(|b| b.cost_of_transport),
            body.and_then(|b| b.airborne_fraction),
            body.and_then(|b| b.uphill_speed_mm_s),
            body.and_then(|b| b.climb_mm),
        ] {
            let _ = write!(out, ",{}", opt(v));
        }
        let _ = write!(
            out,
            ",{},{}",
            r.envelope.name(),
            opt(Some(r.psi_beyond_deg))
        );
        for i in 0..scene.actuators.len() {
            let osc = res.and_then(|x| x.oscillations.get(i));
            let leg = res
                .and_then(|x| x.rig.as_ref())
                .and_then(|g| g.actuators.get(i));
            let _ = write!(
                out,
                ",{},{},{},{}",
                opt(osc.and_then(|o| o.frequency_hz)),
                osc.map_or(String::new(), |o| o.sustained.word().to_string()),
                opt(leg.map(|l| l.leg.gait.duty_factor)),
                opt(leg.and_then(|l| l.leg.gait.stride_frequency_hz)),
            );
        }
        if spread {
            let sp = res
                .and_then(|x| x.rig.as_ref())
                .and_then(|g| g.spread.as_ref());
            let solid = sp.and_then(|s| s.solids.first());
            let _ = write!(
                out,
                ",{}",
                solid.map_or(String::new(), |b| b.regime_agrees.to_string())
            );
            let bounds =
                |v: Option<[f64; 3]>| format!(",{},{}", opt(v.map(|v| v[1])), opt(v.map(|v| v[2])));
            out.push_str(&bounds(solid.and_then(|b| b.mean_speed_mm_s)));
            out.push_str(&bounds(solid.and_then(|b| b.heading_drift_deg)));
            out.push_str(&bounds(solid.and_then(|b| b.cost_of_transport)));
            out.push_str(&bounds(solid.and_then(|b| b.uphill_speed_mm_s)));
            for i in 0..scene.actuators.len() {
                let leg = sp.and_then(|s| s.actuators.get(i));
                out.push_str(&bounds(leg.and_then(|l| l.duty_factor)));
                out.push_str(&bounds(leg.and_then(|l| l.stride_frequency_hz)));
            }
        }
        out.push('\n');
    }
    out
}

/// The gait map of a two-field sweep from its rows (the sweep itself draws the map from its
/// CSV's text, as `merge` does: [`figure_from_csv`]).
pub fn gait_map(vary: &[Vary], rows: &[VaryRow]) -> GaitMap {
    // A scene without a body: the first actuator's frequency where it sustains.
    let no_body = rows
        .iter()
        .all(|r| r.result.as_ref().map_or(true, |x| x.rig.is_none()));
    let value = |r: &VaryRow| {
        if no_body {
            let o = r.result.as_ref().ok()?.oscillations.first()?;
            o.sustained.is_yes().then_some(o.frequency_hz).flatten()
        } else {
            r.speed_mm_s()
        }
    };
    GaitMap {
        x_label: vary[0].path.clone(),
        y_label: vary[1].path.clone(),
        xs: vary[0].values.clone(),
        ys: vary[1].values.clone(),
        cells: rows
            .iter()
            .map(|r| (r.values[0], r.values[1], value(r), r.regime()))
            .collect(),
        value: if no_body {
            crate::plot::MapValue::Frequency
        } else {
            crate::plot::MapValue::Speed
        },
        mixed: rows.iter().map(VaryRow::regimes_differ).collect(),
        outside: rows
            .iter()
            .map(|r| r.envelope > crate::actuator::EnvelopeStatus::NoStart)
            .collect(),
    }
}

/// A `--vary` sweep's `sweep.csv` read back for its figure: the varied fields (the columns
/// before `regime`) and per row what the figures draw, every other column found by its name.
struct CsvCases {
    fields: Vec<String>,
    cases: Vec<CsvCase>,
}

/// One row of [`CsvCases`].
struct CsvCase {
    values: Vec<f64>,
    speed: Option<f64>,
    /// The first actuator's frequency where it sustains (Hz).
    frequency: Option<f64>,
    bounds: Option<(f64, f64)>,
    regime: &'static str,
    mixed: bool,
    outside: bool,
}

/// The regime words `sweep.csv` holds, as `'static` strings (`?`: a word jetflex does not
/// write).
fn regime_word(w: &str) -> &'static str {
    crate::gait::Regime::ALL
        .iter()
        .map(|r| r.name())
        .chain(["diverged"])
        .find(|n| *n == w)
        .unwrap_or("?")
}

impl CsvCases {
    /// `None` for a text without a `regime` column, a varied field, or a row whose varied values
    /// are not numbers.
    fn parse(text: &str) -> Option<Self> {
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next()?.split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name);
        let n = col("regime")?;
        if n == 0 {
            return None;
        }
        let (speed, lo, hi) = (
            col("mean_speed_mm_s"),
            col("mean_speed_mm_s_lo"),
            col("mean_speed_mm_s_hi"),
        );
        let (agrees, envelope) = (col("regime_agrees"), col("envelope"));
        // The first actuator's frequency and whether it sustained.
        let freq = header.iter().position(|h| h.ends_with("_frequency_hz"));
        let sustained = freq.and_then(|i| {
            let name = header[i].strip_suffix("_frequency_hz")?;
            col(&format!("{name}_sustained"))
        });
        let mut cases = Vec::new();
        for line in lines.filter(|l| !l.is_empty()) {
            let c: Vec<&str> = line.split(',').collect();
            let cell = |i: Option<usize>| i.and_then(|i| c.get(i)).copied();
            let number = |i: Option<usize>| {
                cell(i)
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
            };
            let values = c
                .get(..n)?
                .iter()
                .map(|v| v.parse::<f64>().ok())
                .collect::<Option<Vec<f64>>>()?;
            cases.push(CsvCase {
                values,
                speed: number(speed),
                frequency: number(freq).filter(|_| cell(sustained) == Some("yes")),
                bounds: number(lo).zip(number(hi)),
                regime: regime_word(cell(Some(n))?),
                mixed: cell(agrees) == Some("false"),
                // A flow it only would not start from rest at is within the envelope.
                outside: cell(envelope).is_some_and(|v| v != "inside" && v != "no-start"),
            });
        }
        Some(Self {
            fields: header[..n].iter().map(|h| h.to_string()).collect(),
            cases,
        })
    }
}

/// The gait map of a two-field sweep read back from its `sweep.csv` text (columns by name):
/// `None` unless exactly two fields were varied.
pub fn gait_map_from_csv(text: &str) -> Option<GaitMap> {
    let t = CsvCases::parse(text)?;
    let [x_label, y_label] = <[String; 2]>::try_from(t.fields).ok()?;
    let (mut xs, mut ys): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    for c in &t.cases {
        if !xs.contains(&c.values[0]) {
            xs.push(c.values[0]);
        }
        if !ys.contains(&c.values[1]) {
            ys.push(c.values[1]);
        }
    }
    xs.sort_by(f64::total_cmp);
    ys.sort_by(f64::total_cmp);
    // No body (no speed in any row, and the regimes an actuator on a fixed base has): the map
    // colours the first actuator's frequency.
    let no_body = t
        .cases
        .iter()
        .all(|c| c.speed.is_none() && matches!(c.regime, "vibrating" | "parked" | "diverged"));
    Some(GaitMap {
        x_label,
        y_label,
        xs,
        ys,
        cells: t
            .cases
            .iter()
            .map(|c| {
                let v = if no_body { c.frequency } else { c.speed };
                (c.values[0], c.values[1], v, c.regime)
            })
            .collect(),
        value: if no_body {
            crate::plot::MapValue::Frequency
        } else {
            crate::plot::MapValue::Speed
        },
        mixed: t.cases.iter().map(|c| c.mixed).collect(),
        outside: t.cases.iter().map(|c| c.outside).collect(),
    })
}

/// The gait curve of a one-field sweep read back from its `sweep.csv` text (columns by name;
/// the error bars from `mean_speed_mm_s_lo`/`_hi` where the sweep had a `--spread`): `None`
/// unless exactly one field was varied.
pub fn gait_curve_from_csv(text: &str) -> Option<GaitCurve> {
    let t = CsvCases::parse(text)?;
    let [x_label] = <[String; 1]>::try_from(t.fields).ok()?;
    Some(GaitCurve {
        x_label,
        points: t
            .cases
            .iter()
            .map(|c| CurvePoint {
                x: c.values[0],
                speed_mm_s: c.speed,
                bounds_mm_s: c.bounds,
                regime: c.regime,
                mixed: c.mixed,
                outside: c.outside,
            })
            .collect(),
    })
}

/// The figure of a `--vary` sweep, `gait_map.png/.svg`: the map of two fields or the curve of
/// one.
#[derive(Clone, Debug)]
pub enum VaryFigure {
    /// Two fields.
    Map(GaitMap),
    /// One field.
    Curve(GaitCurve),
}

impl VaryFigure {
    /// The figure's file stem.
    pub const STEM: &'static str = "gait_map";

    /// Writes `dir/gait_map.png` and `.svg`.
    pub fn save(&self, dir: &Path) -> Result<()> {
        match self {
            Self::Map(m) => crate::plot::save(m, dir, Self::STEM),
            Self::Curve(c) => crate::plot::save(c, dir, Self::STEM),
        }
    }
}

/// The figure of a `--vary` sweep from its `sweep.csv` text: `None` for three fields or more.
/// The sweep and `jetflex merge` both draw from the text, so their figures are the same bytes.
pub fn figure_from_csv(text: &str) -> Option<VaryFigure> {
    gait_curve_from_csv(text)
        .map(VaryFigure::Curve)
        .or_else(|| gait_map_from_csv(text).map(VaryFigure::Map))
}

/// Validates every case and runs shard `shard` of them into `dir/shards/` (see
/// [`super::shard`]).
#[expect(
    clippy::too_many_arguments,
    reason = "the sweep's inputs, as the CLI gives them"
)]
pub fn run_shard(
    path: &Path,
    base: &[SetField],
    vary: &[Vary],
    shard: super::shard::Shard,
    resume: bool,
    jobs: usize,
    spread: Option<crate::spread::Bounds>,
    dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<super::shard::ShardOutcome> {
    let src = read_scene(path)?;
    let cases = cases(path, &src, base, vary)?;
    let scene = &cases.first().expect("a grid has at least one case").1;
    if let Some(b) = spread {
        b.check(scene)?;
    }
    let run = |i: usize| -> Result<String> {
        let (values, s) = &cases[i];
        let row = VaryRow::new(values.clone(), s, run_case(s, spread));
        Ok(row_line(scene, &row, spread.is_some()))
    };
    let plan = super::shard::Plan {
        kind: "vary",
        header: csv_header(scene, vary, spread.is_some()),
        cases: cases
            .iter()
            .map(|(values, _)| {
                vary.iter()
                    .zip(values)
                    .map(|(v, x)| format!("{}={x}", v.path))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect(),
        inputs: std::iter::once(src.clone())
            .chain(base.iter().map(|b| format!("{}={}", b.path, b.value)))
            .chain(spread.map(crate::spread::Bounds::flag))
            .collect(),
        run: &run,
    };
    super::shard::run_shard(&plan, shard, resume, jobs, dir, progress)
}

/// Validates every case, runs them, and writes `sweep.csv` (and with one or two fields
/// `gait_map.png/.svg`, drawn from the CSV's text: [`figure_from_csv`]) into `out`, all or
/// nothing.
pub fn run_to_dir(
    path: &Path,
    base: &[SetField],
    vary: &[Vary],
    jobs: usize,
    spread: Option<crate::spread::Bounds>,
    out: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<VaryRow>> {
    let src = read_scene(path)?;
    let (scene, rows) = run_grid(path, &src, base, vary, jobs, spread, progress)?;
    let stage = StagedDir::new(out, "jetflex sweep --vary")?;
    let csv = to_csv(&scene, vary, &rows, spread.is_some());
    write_atomic(&stage.path().join("sweep.csv"), csv.as_bytes())?;
    if let Some(figure) = figure_from_csv(&csv) {
        figure.save(stage.path())?;
    }
    stage.commit()?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_merged_gait_map_stars_the_cells_whose_spread_disagrees() {
        let csv =
            "a,b,regime,mean_speed_mm_s,regime_agrees\n1,1,stepping,10,true\n2,1,hopping,5,false\n";
        let map = gait_map_from_csv(csv).unwrap();
        assert_eq!(map.mixed, vec![false, true]);
        let plain = gait_map_from_csv("a,b,regime,mean_speed_mm_s\n1,1,stepping,10\n").unwrap();
        assert_eq!(plain.mixed, vec![false]);
        // The starred map draws (JETFLEX_KEEP_MAP=DIR keeps it there to look at).
        let dir = tempfile::tempdir().unwrap();
        let keep = std::env::var_os("JETFLEX_KEEP_MAP").map(std::path::PathBuf::from);
        let at = keep.as_deref().unwrap_or(dir.path());
        crate::plot::save(&map, at, "gait_map").unwrap();
        assert!(at.join("gait_map.png").exists());
    }

    #[test]
    fn a_one_field_csv_reads_back_into_its_curve_by_column_name() {
        // Columns in another order than the sweep writes them, and ones the curve ignores: each
        // is found by its name.
        let csv = "ground.slope_deg,regime,envelope,mean_speed_mm_s_hi,mean_speed_mm_s,regime_agrees,mean_speed_mm_s_lo,climb_mm\n\
                   0,stepping,inside,12.5,10,true,9.5,0.1\n\
                   2.5,hopping,extrapolated,6,5,false,-1,3\n\
                   5,diverged,inside,,,,,\n\
                   7.5,parked,stall,0.2,0.0000,true,-0.1,\n";
        let curve = gait_curve_from_csv(csv).unwrap();
        assert_eq!(curve.x_label, "ground.slope_deg");
        let p = |x, speed, bounds, regime, mixed, outside| CurvePoint {
            x,
            speed_mm_s: speed,
            bounds_mm_s: bounds,
            regime,
            mixed,
            outside,
        };
        assert_eq!(
            curve.points,
            vec![
                p(0.0, Some(10.0), Some((9.5, 12.5)), "stepping", false, false),
                p(2.5, Some(5.0), Some((-1.0, 6.0)), "hopping", true, true),
                p(5.0, None, None, "diverged", false, false),
                p(7.5, Some(0.0), Some((-0.1, 0.2)), "parked", false, true),
            ]
        );
        assert!(gait_map_from_csv(csv).is_none(), "one field has no map");
        assert!(matches!(figure_from_csv(csv), Some(VaryFigure::Curve(_))));
        // Without a spread: no bars, no stars.
        let plain = gait_curve_from_csv("f,regime,mean_speed_mm_s\n1,stepping,3\n").unwrap();
        assert_eq!(plain.points[0].bounds_mm_s, None);
        assert!(!plain.points[0].mixed);
        // Three fields: neither figure.
        assert!(figure_from_csv("a,b,c,regime\n1,2,3,stepping\n").is_none());
        // The curve draws (JETFLEX_KEEP_MAP=DIR keeps it there to look at, as gait_curve.png).
        let dir = tempfile::tempdir().unwrap();
        let keep = std::env::var_os("JETFLEX_KEEP_MAP").map(std::path::PathBuf::from);
        let at = keep.as_deref().unwrap_or(dir.path());
        crate::plot::save(&curve, at, "gait_curve").unwrap();
        let png = image::open(at.join("gait_curve.png")).unwrap();
        assert_eq!((png.width(), png.height()), crate::plot::SIZE);
    }

    #[test]
    fn the_map_reads_its_columns_by_name_too() {
        // The varied fields are the columns before `regime`; the others in any order.
        let csv =
            "a,b,regime,envelope,mean_speed_mm_s\n1,1,stepping,stall,10\n1,2,diverged,inside,\n";
        let map = gait_map_from_csv(csv).unwrap();
        assert_eq!(
            map.cells,
            vec![
                (1.0, 1.0, Some(10.0), "stepping"),
                (1.0, 2.0, None, "diverged")
            ]
        );
        assert_eq!(map.outside, vec![true, false]);
        assert_eq!((map.xs, map.ys), (vec![1.0], vec![1.0, 2.0]));
    }

    #[test]
    fn a_row_has_the_headers_columns_with_and_without_spread() {
        // walker4 for 0.2 s on level ground and on a 5° slope, plain and 2 ways.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/walker4.toml");
        let src = std::fs::read_to_string(&path).unwrap();
        let base = [SetField::parse("sim.duration=0.2").unwrap()];
        let vary = [Vary::parse("ground.slope_deg=0:5:5").unwrap()];
        let cases = cases(&path, &src, &base, &vary).unwrap();
        let scene = &cases[0].1;
        let diverged = VaryRow::new(vec![5.0], scene, Err("blew up".into()));
        for spread in [false, true] {
            let header = csv_header(scene, &vary, spread);
            let names: Vec<&str> = header.split(',').collect();
            let at = |c: &str| {
                names
                    .iter()
                    .position(|h| *h == c)
                    .unwrap_or_else(|| panic!("no {c} in {header}"))
            };
            assert_eq!(at("uphill_speed_mm_s"), at("airborne_fraction") + 1);
            assert_eq!(at("climb_mm"), at("airborne_fraction") + 2);
            if spread {
                assert_eq!(at("uphill_speed_mm_s_lo"), at("cost_of_transport_hi") + 1);
                assert_eq!(at("uphill_speed_mm_s_hi"), at("cost_of_transport_hi") + 2);
            }
            let k = spread.then_some(crate::spread::Bounds::Spread(2));
            let rows: Vec<VaryRow> = cases
                .iter()
                .map(|(v, s)| VaryRow::new(v.clone(), s, run_case(s, k)))
                .chain([diverged.clone()])
                .collect();
            for r in &rows {
                let line = row_line(scene, r, spread);
                let cells: Vec<&str> = line.trim_end_matches('\n').split(',').collect();
                assert_eq!(cells.len(), names.len(), "{header}\n{line}");
            }
            // Level ground has no uphill speed; the slope has one (and its bounds with spread).
            let cell = |r: &VaryRow, c: &str| {
                row_line(scene, r, spread)
                    .trim_end_matches('\n')
                    .split(',')
                    .nth(at(c))
                    .unwrap()
                    .to_string()
            };
            assert_eq!(cell(&rows[0], "uphill_speed_mm_s"), "");
            assert!(cell(&rows[1], "uphill_speed_mm_s").parse::<f64>().is_ok());
            assert!(cell(&rows[1], "climb_mm").parse::<f64>().is_ok());
            assert_eq!(cell(&rows[2], "climb_mm"), "");
            if spread {
                assert_eq!(cell(&rows[0], "uphill_speed_mm_s_lo"), "");
                let lo: f64 = cell(&rows[1], "uphill_speed_mm_s_lo").parse().unwrap();
                let hi: f64 = cell(&rows[1], "uphill_speed_mm_s_hi").parse().unwrap();
                assert!(lo <= hi, "{lo} {hi}");
            }
            // The whole CSV reads back into the curve, bars with the spread.
            let curve = gait_curve_from_csv(&to_csv(scene, &vary, &rows[..2], spread)).unwrap();
            assert_eq!(curve.points.len(), 2);
            assert_eq!(curve.points[1].bounds_mm_s.is_some(), spread);
        }
    }

    #[test]
    fn ranges_and_numbers() {
        let v = Vary::parse("ground.friction=0.3:0.7:0.2").unwrap();
        assert_eq!(v.path, "ground.friction");
        assert_eq!(v.values.len(), 3);
        assert!((v.values[2] - 0.7).abs() < 1e-12);
        assert_eq!(Vary::parse("a=5").unwrap().values, vec![5.0]);
        for bad in ["x", "=1:2:1", "a=1:2", "a=2:1:1", "a=1:2:0", "a=q:2:1"] {
            assert!(Vary::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(
            Vary::parse("f=0.3:0.7:0.1").unwrap().values,
            [0.3, 0.4, 0.5, 0.6, 0.7],
            "no 0.6000000000000001"
        );
        assert_eq!(toml_number(4.0), "4");
        assert_eq!(toml_number(0.25), "0.25");
    }
}
