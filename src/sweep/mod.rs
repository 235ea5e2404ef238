//! Sweeps: every (scene, engine, segments, flow) case run without rendering, in parallel, then
//! `sweep.csv` and the frequency-against-flow figure (Fig. 11 style), with a user's measured
//! points overlaid.

mod measured;
pub mod shard;
pub mod vary;

pub use measured::{Measured, read_measured};
pub use vary::Vary;

use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::actuator::m3s_to_lpm;
use crate::analysis::Oscillation;
use crate::error::{Error, Result};
use crate::output::{StagedDir, write_atomic};
use crate::plot::{FrequencyVsFlow, Series};
use crate::scene::{Engine, Overrides, Scene};

/// `lo:hi:step` (L/min), inclusive of `hi` when the steps land on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowRange {
    /// First flow (L/min).
    pub lo: f64,
    /// Last flow (L/min).
    pub hi: f64,
    /// Step (L/min).
    pub step: f64,
}

impl FlowRange {
    /// Parses `lo:hi:step` or a single flow `q`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let num = |p: &str, what: &str| -> std::result::Result<f64, String> {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "`{p}` is not a number ({what}); use lo:hi:step in L/min, e.g. 10:80:2.5"
                    )
                })
        };
        let r = match parts.as_slice() {
            [q] => {
                let q = num(q, "flow")?;
                Self {
                    lo: q,
                    hi: q,
                    step: 1.0,
                }
            }
            [lo, hi, step] => Self {
                lo: num(lo, "lo")?,
                hi: num(hi, "hi")?,
                step: num(step, "step")?,
            },
            _ => {
                return Err(format!(
                    "`{s}` is not lo:hi:step; use e.g. 10:80:2.5 (L/min)"
                ));
            }
        };
        if r.lo < 0.0 {
            return Err(format!("flows must be ≥ 0 L/min (lo = {})", r.lo));
        }
        if r.hi < r.lo {
            return Err(format!(
                "hi ({}) is below lo ({}); use lo:hi:step with lo ≤ hi",
                r.hi, r.lo
            ));
        }
        if r.step <= 0.0 {
            return Err(format!("step must be positive (got {})", r.step));
        }
        if r.hi > 1000.0 {
            return Err(format!("hi ({}) is above 1000 L/min", r.hi));
        }
        if (r.hi - r.lo) / r.step > 10_000.0 {
            return Err("more than 10000 flows: use a larger step".into());
        }
        Ok(r)
    }

    /// The flows (L/min): lo, lo + step, … ≤ hi (with a tolerance of 1e-9 step).
    pub fn flows(&self) -> Vec<f64> {
        let n = ((self.hi - self.lo) / self.step + 1e-9).floor() as usize;
        (0..=n).map(|i| grid_value(self.lo, self.step, i)).collect()
    }
}

/// The `i`-th value of a grid from `lo` in steps of `step`, rounded to 12 significant digits so
/// that 0.3 + 3 × 0.1 is 0.6, not 0.6000000000000001 (in `sweep.csv` and in the scene).
pub(crate) fn grid_value(lo: f64, step: f64, i: usize) -> f64 {
    let v = lo + i as f64 * step;
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// One case of a sweep.
#[derive(Clone, Debug)]
pub struct Case {
    /// Scene index in the sweep's scene list.
    pub scene: usize,
    /// Engine.
    pub engine: Engine,
    /// Segments (1 for the rod).
    pub segments: usize,
    /// Flow (L/min).
    pub flow_lpm: f64,
}

/// One row of `sweep.csv`: a case and one actuator's result.
#[derive(Clone, Debug)]
pub struct Row {
    /// Scene stem.
    pub scene: String,
    /// Actuator name.
    pub actuator: String,
    /// The case.
    pub case: Case,
    /// The result.
    pub oscillation: Oscillation,
    /// Where the case's flow lies against the actuator's measured envelope.
    pub envelope: crate::actuator::EnvelopeStatus,
}

/// What to sweep.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// The scenes, validated.
    pub scenes: Vec<Scene>,
    /// Engines to run.
    pub engines: Vec<Engine>,
    /// Segment counts for the Rapier engine.
    pub segments: Vec<usize>,
    /// Flows (L/min).
    pub flows: Vec<f64>,
    /// The `--set` overrides the scenes were loaded with, as written (`--set FIELD=VALUE`):
    /// part of a shard's fingerprint, so a resumed shard runs the same cases.
    pub sets: Vec<String>,
}

impl SweepSpec {
    /// Every case, in a fixed order (scene, engine, segments, flow).
    pub fn cases(&self) -> Vec<Case> {
        let mut out = Vec::new();
        for scene in 0..self.scenes.len() {
            for &engine in &self.engines {
                let segs: Vec<usize> = match engine {
                    Engine::Rod => vec![1],
                    Engine::Rapier => self.segments.clone(),
                };
                for segments in segs {
                    for &flow_lpm in &self.flows {
                        out.push(Case {
                            scene,
                            engine,
                            segments,
                            flow_lpm,
                        });
                    }
                }
            }
        }
        out
    }
}

/// `--jobs`: worker threads, at least 1; by default one per core. `arg` names it in the error.
pub fn worker_count(jobs: Option<usize>, arg: &'static str) -> Result<usize> {
    match jobs {
        Some(0) => Err(Error::BadArgument {
            arg,
            message: "must be at least 1".into(),
        }),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// `--segments`: each count between 1 and [`crate::scene::MAX_SEGMENTS`].
pub fn check_segments(segments: &[usize], arg: &'static str) -> Result<()> {
    match segments
        .iter()
        .find(|&&n| n == 0 || n > crate::scene::MAX_SEGMENTS)
    {
        Some(&n) => Err(Error::BadArgument {
            arg,
            message: format!(
                "each must be between 1 and {} (got {n})",
                crate::scene::MAX_SEGMENTS
            ),
        }),
        None => Ok(()),
    }
}

/// The segment counts a sweep runs: `given`, or when none, the scenes' own (sorted, distinct).
pub fn segments_or_own(scenes: &[Scene], given: Vec<usize>) -> Vec<usize> {
    if !given.is_empty() {
        return given;
    }
    let mut own: Vec<usize> = scenes
        .iter()
        .flat_map(|s| s.actuators.iter().map(|a| a.segments))
        .collect();
    own.sort_unstable();
    own.dedup();
    own
}

/// Runs one case: the scene with the case's engine, segments and flow, no rendering.
pub fn run_case(scene: &Scene, case: &Case) -> Result<Vec<Oscillation>> {
    let ov = Overrides {
        segments: Some(case.segments),
        flow_lpm: Some(case.flow_lpm),
        duration: None,
        engine: Some(case.engine),
        envelope: None,
        video: None,
    };
    let s = scene.with_overrides(&ov)?;
    match case.engine {
        // The rod needs no trace: analyse its exact events directly.
        Engine::Rod => {
            let transient = crate::run::TRANSIENT_FRACTION * s.sim.duration;
            Ok(s.actuators
                .iter()
                .map(|a| {
                    crate::analysis::analyse_events(
                        &crate::run::solve_actuator(&s, a).events,
                        transient,
                    )
                })
                .collect())
        }
        Engine::Rapier => Ok(crate::run::simulate(&s, false, &mut |_, _| {})?.oscillations),
    }
}

/// The worker pool of a sweep: `jobs` threads (at least one).
fn pool(jobs: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::BadArgument {
            arg: "--jobs",
            message: e.to_string(),
        })
}

/// Runs every case on `jobs` threads; `progress(done, total)` after each case.
pub fn run(
    spec: &SweepSpec,
    jobs: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Row>> {
    let cases = spec.cases();
    let total = cases.len();
    let done = AtomicUsize::new(0);
    let pool = pool(jobs)?;
    let results: Vec<Result<Vec<Oscillation>>> = pool.install(|| {
        cases
            .par_iter()
            .map(|c| {
                crate::interrupt::check()?;
                let r = run_case(&spec.scenes[c.scene], c);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                r
            })
            .collect()
    });
    let mut rows = Vec::new();
    for (case, result) in cases.into_iter().zip(results) {
        let scene = &spec.scenes[case.scene];
        rows.extend(rows_of(scene, &case, result?));
    }
    Ok(rows)
}

/// The rows of one case: each actuator's oscillation, and where the case's flow lies against
/// its envelope.
fn rows_of(scene: &Scene, case: &Case, oscillations: Vec<Oscillation>) -> Vec<Row> {
    scene
        .actuators
        .iter()
        .zip(oscillations)
        .map(|(a, o)| {
            let h = &a.params.hysteresis;
            // In the free wall's band (the model's own output) the reason it stops is the
            // stall, wherever Ψ comes from.
            let wall_stall = a.params.free_wall.is_some()
                && a.stall_band.is_none()
                && crate::rod::start::in_free_wall_band(
                    &a.params,
                    scene.sim.air_density,
                    case.flow_lpm,
                    a.initial_angle,
                );
            let status = if wall_stall {
                crate::actuator::EnvelopeStatus::Stall
            } else if a.params.free_wall.is_some() && a.stall_band.is_none() {
                crate::actuator::Envelope::with_free_wall(h, a.preset, None)
                    .classify(h, case.flow_lpm)
                    .status
            } else {
                crate::actuator::Envelope::new(h, a.preset, a.stall_band)
                    .classify(h, case.flow_lpm)
                    .status
            };
            // A flow the run itself shows dying out is not inside, whatever Ψ's table says.
            let envelope = if o.sustained == crate::analysis::Sustained::No
                && status != crate::actuator::EnvelopeStatus::Stall
            {
                status.max(crate::actuator::EnvelopeStatus::NoSustain)
            } else {
                status
            };
            Row {
                scene: scene.name.clone(),
                actuator: a.name.clone(),
                case: case.clone(),
                oscillation: o,
                envelope,
            }
        })
        .collect()
}

/// The header of `sweep.csv`.
pub const CSV_HEADER: &str =
    "scene,actuator,engine,segments,flow_lpm,frequency_hz,amplitude_deg,sustained,envelope";

/// `sweep.csv`: [`CSV_HEADER`], then one line per row ([`row_line`]).
pub fn to_csv(rows: &[Row]) -> String {
    let mut out = format!("{CSV_HEADER}\n");
    for r in rows {
        out.push_str(&row_line(r));
    }
    out
}

/// One line of `sweep.csv` (`frequency_hz` empty when no frequency was found), with its newline.
pub fn row_line(r: &Row) -> String {
    let f = r
        .oscillation
        .frequency_hz
        .map_or(String::new(), |f| format!("{f:.6}"));
    format!(
        "{},{},{},{},{},{},{:.4},{},{}\n",
        r.scene,
        r.actuator,
        r.case.engine.name(),
        r.case.segments,
        r.case.flow_lpm,
        f,
        r.oscillation.amplitude_deg,
        r.oscillation.sustained,
        r.envelope.name()
    )
}

/// Rows read back from `sweep.csv` text (as [`to_csv`] writes it), for figures of merged shards.
pub fn rows_from_csv(text: &str) -> std::result::Result<Vec<Row>, String> {
    let mut scenes: Vec<String> = Vec::new();
    text.lines()
        .skip(1)
        .enumerate()
        .map(|(n, line)| {
            let bad = || format!("line {} is not a sweep.csv row: `{line}`", n + 2);
            let c: Vec<&str> = line.split(',').collect();
            let [scene, actuator, engine, segments, flow, f, amp, sus, env] = c[..] else {
                return Err(bad());
            };
            let idx = scenes.iter().position(|s| s == scene).unwrap_or_else(|| {
                scenes.push(scene.to_string());
                scenes.len() - 1
            });
            Ok(Row {
                scene: scene.to_string(),
                actuator: actuator.to_string(),
                case: Case {
                    scene: idx,
                    engine: Engine::from_name(engine).ok_or_else(bad)?,
                    segments: segments.parse().map_err(|_| bad())?,
                    flow_lpm: flow.parse().map_err(|_| bad())?,
                },
                oscillation: Oscillation {
                    frequency_hz: if f.is_empty() {
                        None
                    } else {
                        Some(f.parse().map_err(|_| bad())?)
                    },
                    amplitude_deg: amp.parse().map_err(|_| bad())?,
                    sustained: match sus {
                        "true" => crate::analysis::Sustained::Yes,
                        "false" => crate::analysis::Sustained::No,
                        "unknown" => crate::analysis::Sustained::Unknown,
                        _ => return Err(bad()),
                    },
                    cycles: 0,
                },
                envelope: crate::actuator::EnvelopeStatus::from_name(env).ok_or_else(bad)?,
            })
        })
        .collect()
}

/// Runs shard `shard` of the sweep into `dir/shards/` (see [`shard`]).
pub fn run_shard(
    spec: &SweepSpec,
    shard: shard::Shard,
    resume: bool,
    jobs: usize,
    dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<shard::ShardOutcome> {
    let cases = spec.cases();
    let run = |i: usize| -> Result<String> {
        let c = &cases[i];
        let scene = &spec.scenes[c.scene];
        Ok(rows_of(scene, c, run_case(scene, c)?)
            .iter()
            .map(row_line)
            .collect())
    };
    let plan = shard::Plan {
        kind: "flow",
        header: CSV_HEADER.to_string(),
        cases: cases
            .iter()
            .map(|c| {
                format!(
                    "{} {} N={} {} L/min",
                    spec.scenes[c.scene].name,
                    c.engine.name(),
                    c.segments,
                    c.flow_lpm
                )
            })
            .collect(),
        inputs: spec
            .scenes
            .iter()
            .map(|s| std::fs::read_to_string(&s.path).unwrap_or_default())
            .chain(spec.sets.iter().cloned())
            .collect(),
        run: &run,
    };
    shard::run_shard(&plan, shard, resume, jobs, dir, progress)
}

/// The Fig. 11 figure: one series per (scene, actuator, engine, segments), broken where the
/// actuator does not sustain; measured points per scene.
pub fn figure(rows: &[Row], measured: &[Measured]) -> FrequencyVsFlow {
    let mut model: Vec<(String, Series)> = Vec::new();
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    let scene_index = |name: &str| {
        scenes
            .iter()
            .position(|s| *s == name)
            .unwrap_or(scenes.len())
    };
    let mut pairs: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        if !pairs.contains(&(r.scene.as_str(), r.actuator.as_str())) {
            pairs.push((&r.scene, &r.actuator));
        }
    }
    let pair_index = |scene: &str, actuator: &str| {
        pairs
            .iter()
            .position(|p| *p == (scene, actuator))
            .unwrap_or(pairs.len())
    };
    let mut segment_counts: Vec<usize> = rows
        .iter()
        .filter(|r| r.case.engine == Engine::Rapier)
        .map(|r| r.case.segments)
        .collect();
    segment_counts.sort_unstable();
    segment_counts.dedup();
    // Name the actuator in labels only when some scene has more than one.
    let multi_actuator = rows.iter().any(|r| {
        rows.iter()
            .any(|q| q.scene == r.scene && q.actuator != r.actuator)
    });
    for r in rows {
        // The scene's name only where there are several.
        let mut label = if scenes.len() > 1 || !multi_actuator {
            format!("{} {}", r.scene, r.case.engine.name())
        } else {
            r.case.engine.name().to_string()
        };
        if r.case.engine == Engine::Rapier {
            let _ = write!(label, " N={}", r.case.segments);
        }
        if multi_actuator {
            let _ = write!(label, " {}", r.actuator);
        }
        let idx = match model.iter().position(|(l, _)| *l == label) {
            Some(i) => i,
            None => {
                // Colour per scene (per actuator where a scene has several), solid rod and
                // dashed Rapier, a marker per segment count.
                let color = if multi_actuator {
                    pair_index(&r.scene, &r.actuator)
                } else {
                    scene_index(&r.scene)
                };
                let marker = match r.case.engine {
                    Engine::Rod => 0,
                    Engine::Rapier => {
                        1 + segment_counts
                            .iter()
                            .position(|&n| n == r.case.segments)
                            .unwrap_or(0)
                    }
                };
                let series = Series {
                    label: label.clone(),
                    pieces: vec![Vec::new()],
                    color,
                    dashed: r.case.engine == Engine::Rapier,
                    marker,
                    stopped: Vec::new(),
                };
                model.push((label, series));
                model.len() - 1
            }
        };
        let series = &mut model[idx].1;
        match (r.oscillation.sustained.is_yes(), r.oscillation.frequency_hz) {
            (true, Some(f)) => series
                .pieces
                .last_mut()
                .expect("a series starts with one piece")
                .push((r.case.flow_lpm, f)),
            _ => {
                if r.oscillation.sustained == crate::analysis::Sustained::No {
                    series.stopped.push(r.case.flow_lpm);
                }
                if !series.pieces.last().expect("one piece").is_empty() {
                    series.pieces.push(Vec::new());
                }
            }
        }
    }
    let mut measured_series: Vec<Series> = Vec::new();
    for m in measured {
        let label = format!("{} measured", m.scene);
        match measured_series.iter_mut().find(|s| s.label == label) {
            Some(s) => s.pieces[0].push((m.flow_lpm, m.frequency_hz)),
            None => measured_series.push(Series {
                label,
                pieces: vec![vec![(m.flow_lpm, m.frequency_hz)]],
                stopped: Vec::new(),
                color: scene_index(&m.scene),
                ..Default::default()
            }),
        }
    }
    FrequencyVsFlow {
        model: model
            .into_iter()
            .map(|(_, mut s)| {
                s.pieces.retain(|p| !p.is_empty());
                s
            })
            .collect(),
        measured: measured_series,
    }
}

/// Runs the sweep and writes `sweep.csv`, `frequency_vs_flow.png` and `.svg` into `out`,
/// all or nothing.
pub fn run_to_dir(
    spec: &SweepSpec,
    jobs: usize,
    measured: &[Measured],
    out: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Row>> {
    // Refuses an output path jetflex did not write before any work is done.
    let stage = StagedDir::new(out, "jetflex sweep")?;
    let rows = run(spec, jobs, progress)?;
    write_atomic(&stage.path().join("sweep.csv"), to_csv(&rows).as_bytes())?;
    crate::plot::save(&figure(&rows, measured), stage.path(), "frequency_vs_flow")?;
    stage.commit()?;
    Ok(rows)
}

/// `jetflex merge DIR`: the shards in `DIR/shards/` merged into `DIR/sweep.csv` (byte-identical
/// to an unsharded sweep's) and the same figures, with `measured` points overlaid on a flow
/// sweep's figure. Returns the files written. Replaces only files jetflex wrote, and records
/// everything in the directory's marker, so that a later sweep may replace the directory.
pub fn merge_to_dir(dir: &Path, measured: &[Measured]) -> Result<Vec<std::path::PathBuf>> {
    let (kind, csv) = shard::merge(dir)?;
    let vary_figure = match kind.as_str() {
        "flow" => None,
        _ => vary::figure_from_csv(&csv),
    };
    let figure_stem = match kind.as_str() {
        "flow" => Some("frequency_vs_flow"),
        _ => vary_figure.as_ref().map(|_| vary::VaryFigure::STEM),
    };
    let mut names = vec!["sweep.csv".to_string()];
    if let Some(stem) = figure_stem {
        names.extend(["png", "svg"].map(|e| format!("{stem}.{e}")));
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    crate::output::may_replace_in(dir, &refs)?;
    write_atomic(&dir.join("sweep.csv"), csv.as_bytes())?;
    match kind.as_str() {
        "flow" => {
            let rows = rows_from_csv(&csv).map_err(|message| Error::Shards {
                path: dir.join("sweep.csv"),
                message,
            })?;
            crate::plot::save(&figure(&rows, measured), dir, "frequency_vs_flow")?;
        }
        _ => {
            if let Some(figure) = &vary_figure {
                figure.save(dir)?;
            }
        }
    }
    // Everything in the directory is now jetflex's: the shards, the case list and the results.
    let mut recorded = names.clone();
    if let Ok(entries) = std::fs::read_dir(dir.join("shards")) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if n.ends_with(".csv") && !n.starts_with('.') {
                recorded.push(format!("shards/{n}"));
            }
        }
    }
    let refs: Vec<&str> = recorded.iter().map(String::as_str).collect();
    crate::output::record_in(dir, &refs)?;
    Ok(names.iter().map(|n| dir.join(n)).collect())
}

/// Flow of the first actuator of a scene (L/min), for reports.
pub fn scene_flow_lpm(scene: &Scene) -> f64 {
    m3s_to_lpm(scene.actuators[0].flow)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flow_ranges() {
        assert_eq!(FlowRange::parse("10:80:2.5").unwrap().flows().len(), 29);
        let f = FlowRange::parse("10:11:0.3").unwrap().flows();
        assert_eq!(f.len(), 4);
        assert!((f[3] - 10.9).abs() < 1e-12);
        assert_eq!(FlowRange::parse("60").unwrap().flows(), vec![60.0]);
        for bad in [
            "10:5:1", "a:b:c", "10:20:0", "10:20:-1", "10:20", "", "-5:10:1",
        ] {
            assert!(FlowRange::parse(bad).is_err(), "{bad}");
        }
    }
}
