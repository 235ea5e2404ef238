//! `jetflex design gait`: a search over a rig's fields for a robot that walks.
//!
//! The fields to vary and their bounds (`--vary FIELD=LO:HI[:STEP]`, the paths of `--set` and
//! `sweep --vary`) span a box; CMA-ES (the `cmaes` crate) searches it in coordinates scaled to
//! [0, 1] per field, starting at the box's centre with a step of 0.3. Each generation's
//! candidates run in parallel on every core (rayon). A candidate is the scene with the fields
//! set ([`crate::scene::SetField`]), so it is validated exactly as a file would be; it is
//! infeasible when that fails, when an actuator is outside its measured envelope (under the
//! default `--envelope strict`), above `--max-flow-lpm`, or when it blows up. A feasible
//! candidate runs as the first `--spread K` members of [`crate::spread`] (nominal, dt/2,
//! 2 × substeps, turned 90°, …) and is scored on all of them ([`score`]). A point outside the
//! box runs at the nearest point inside it, and is penalised by its squared distance.
//!
//! The search is deterministic: the seed fixes CMA-ES's samples and a candidate's score
//! depends only on its scene. The budget is a number of evaluations, rounded down to whole
//! generations (at least one); when CMA-ES stops early (its own tolerances), it restarts from
//! the best point so far with the next seed, until the budget is spent. Every evaluation goes
//! into the journal ([`journal`]) as it finishes; `--resume` replays the seeded search,
//! reading journaled scores instead of running them, and so reaches the uninterrupted result.
//! Ctrl-C stops at once and leaves that journal.
//!
//! `--shard K/N` makes this process restart K of N independent searches (seed `S + K − 1`),
//! written to `OUT/shards/K-of-N/`; `jetflex merge OUT` keeps the best of them. Outputs
//! ([`outputs`]): the best scene as runnable TOML with its score and intervals in a header
//! comment (`best.toml`), `convergence.csv` and `.png`, `report.md` and `design.json`.

pub mod journal;
pub mod launcher;
pub mod outputs;
pub mod score;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use cmaes::{CMAESOptions, DVector, Mode};

use crate::actuator::EnvelopeStatus;
use crate::error::{Error, Result};
use crate::scene::{EnvelopeMode, Overrides, Scene, SetField};
use crate::sweep::shard::Shard;
use crate::sweep::vary::toml_number;

pub use journal::{Entry, Journal};
pub use score::{INFEASIBLE, Measured, Objective, Penalties, WEIGHT};

/// The initial step of CMA-ES in the scaled coordinates (a field's range is 1).
pub const INITIAL_STEP: f64 = 0.3;
/// Largest `--budget`.
pub const MAX_BUDGET: usize = 100_000;

/// One `--vary FIELD=LO:HI[:STEP]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The field path (as for `--set`).
    pub path: String,
    /// Lowest value.
    pub lo: f64,
    /// Highest value.
    pub hi: f64,
    /// Values are multiples of this above `lo` (an integer field takes 1).
    pub step: Option<f64>,
}

impl Bound {
    /// Parses `FIELD=LO:HI` or `FIELD=LO:HI:STEP`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let (path, parts) = crate::sweep::vary::field_and_numbers(
            s,
            "FIELD=LO:HI[:STEP]",
            "body[0].mass_g=100:300",
        )?;
        let (lo, hi, step) = match *parts.as_slice() {
            [lo, hi] => (lo, hi, None),
            [lo, hi, step] => (lo, hi, Some(step)),
            _ => return Err(format!("`{s}` is not FIELD=LO:HI[:STEP]")),
        };
        if hi <= lo {
            return Err(format!("HI must be above LO in `{s}`"));
        }
        if step.is_some_and(|st| st <= 0.0 || st > hi - lo) {
            return Err(format!(
                "the step in `{s}` must be positive and at most HI − LO"
            ));
        }
        Ok(Self { path, lo, hi, step })
    }

    /// The field's value at scaled coordinate `u` (clamped to [0, 1]), on the step's grid, or
    /// without a step rounded to the decimal place of 10⁻⁴ of the range (so that files and
    /// reports read 61.37, not 61.370023049335). The rounded value is the one that runs.
    pub fn value(&self, u: f64) -> f64 {
        let v = self.lo + u.clamp(0.0, 1.0) * (self.hi - self.lo);
        match self.step {
            None => {
                let places = (-((self.hi - self.lo) * 1e-4).log10().floor()).clamp(0.0, 15.0);
                let rounded: f64 = format!("{v:.*}", places as usize)
                    .parse()
                    .expect("a formatted number parses");
                rounded.clamp(self.lo, self.hi)
            }
            Some(st) => {
                let k = ((v - self.lo) / st).round();
                // Rounded to 10⁻⁹, so that 0.1 steps read 0.3, not 0.30000000000000004.
                let q: f64 = format!("{:.9}", self.lo + k * st)
                    .parse()
                    .expect("a formatted number parses");
                q.min(self.hi)
            }
        }
    }

    /// `FIELD=LO:HI[:STEP]` as given.
    pub fn arg(&self) -> String {
        match self.step {
            None => format!("{}={}:{}", self.path, self.lo, self.hi),
            Some(st) => format!("{}={}:{}:{st}", self.path, self.lo, self.hi),
        }
    }
}

/// What to search, and where the results go.
#[derive(Clone, Debug)]
pub struct DesignSpec {
    /// The rig scene.
    pub scene: PathBuf,
    /// `--set` overrides applied to every candidate.
    pub sets: Vec<SetField>,
    /// The fields and their bounds.
    pub bounds: Vec<Bound>,
    /// What to maximise.
    pub objective: Objective,
    /// With `speed-at-flow`: the largest flow any actuator may get (L/min).
    pub max_flow_lpm: Option<f64>,
    /// Evaluations in all.
    pub budget: usize,
    /// The seed.
    pub seed: u64,
    /// Members of [`crate::spread`] each candidate runs as (1..=12).
    pub spread: usize,
    /// Also run each feasible candidate at flow ±10% and ground friction ±20%
    /// ([`crate::spread::MARGINS`]), penalising a margin run that does not step.
    pub margins: bool,
    /// Also run each feasible candidate with Table II's uncertainty (k ±5%, c ±10%, Ψ ± its
    /// reading: [`crate::spread::UNCERTAINTY`]), penalising a member that does not step.
    pub uncertainty_margins: bool,
    /// Terrains each candidate is also scored on (`--terrain`): each a list of `--set`
    /// overrides applied on top of the candidate's (e.g. `ground.slope_deg=3`). The candidate's
    /// score is the worst of its score on the scene as given and on each terrain.
    pub terrains: Vec<Vec<SetField>>,
    /// Simulated time of each candidate's runs (s), instead of the scene's.
    pub duration: Option<f64>,
    /// Candidates per generation (default CMA-ES's 4 + ⌊3 ln n⌋).
    pub population: Option<usize>,
    /// Strict: a candidate outside the measured envelope is infeasible; warn: it runs.
    pub envelope: EnvelopeMode,
    /// Worker threads.
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// Continue from the journal in the output directory.
    pub resume: bool,
    /// This process's restart of an independent set.
    pub shard: Option<Shard>,
    /// Where candidates are evaluated: this process's threads, or `srun` job steps.
    pub launcher: launcher::Launcher,
}

/// One evaluated candidate, as the outputs read it.
pub type Candidate = Entry;

/// What a search found.
#[derive(Clone, Debug)]
pub struct DesignOutcome {
    /// The directory written (`OUT`, or `OUT/shards/K-of-N`).
    pub dir: PathBuf,
    /// Every evaluation, in (generation, key) order.
    pub candidates: Vec<Candidate>,
    /// The best candidate (highest score; the earliest of equal ones).
    pub best: Candidate,
    /// Generations run, restarts included.
    pub generations: usize,
    /// CMA-ES restarts after an early stop.
    pub restarts: usize,
    /// Candidates taken from the journal instead of run (`--resume`).
    pub resumed: usize,
    /// Candidates per generation.
    pub population: usize,
}

/// Progress of a search.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Evaluations done (journaled ones included).
    pub done: usize,
    /// Evaluations in all.
    pub total: usize,
    /// The best score so far.
    pub best: f64,
}

fn bad(arg: &'static str, message: impl Into<String>) -> Error {
    Error::BadArgument {
        arg,
        message: message.into(),
    }
}

/// CMA-ES's default population for `dim` fields.
pub fn default_population(dim: usize) -> usize {
    4 + (3.0 * (dim as f64).ln()).floor() as usize
}

/// The settings that change what a search evaluates, hashed: a journal of another search is
/// refused. The budget, jobs and output are not in it (a resumed search may be given more).
fn fingerprint(spec: &DesignSpec, src: &str, seed: u64, population: usize) -> String {
    let mut parts: Vec<String> = vec![src.to_string()];
    parts.extend(spec.sets.iter().map(SetField::arg));
    parts.extend(spec.bounds.iter().map(Bound::arg));
    // Absent terrains leave the fingerprint (and older journals) as they were.
    parts.extend(spec.terrains.iter().map(|t| terrain_arg(t)));
    parts.push(format!(
        "objective={} max_flow={:?} seed={seed} spread={} margins={} duration={:?} population={population} envelope={}",
        spec.objective.name(),
        spec.max_flow_lpm,
        spec.spread,
        spec.margins,
        spec.duration,
        spec.envelope.name()
    ));
    // Absent, the uncertainty margins leave the fingerprint (and older journals) as they were.
    if spec.uncertainty_margins {
        parts.push("uncertainty_margins".into());
    }
    // FNV-1a, 64 bits, over the parts with separators.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in &parts {
        for b in p.bytes().chain(std::iter::once(0xff)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// Checks the spec before anything runs: arguments, the scene with its sets, and that the scene
/// is a rig with a solid to score. Returns the scene's text and the validated base scene.
pub fn check(spec: &DesignSpec) -> Result<(String, Scene)> {
    if spec.bounds.is_empty() {
        return Err(bad(
            "--vary",
            "give at least one field to search, e.g. --vary body[0].mass_g=100:300",
        ));
    }
    if !(1..=MAX_BUDGET).contains(&spec.budget) {
        return Err(bad(
            "--budget",
            format!(
                "must be between 1 and {MAX_BUDGET} evaluations (got {})",
                spec.budget
            ),
        ));
    }
    if !(1..=crate::spread::MAX_MEMBERS).contains(&spec.spread) {
        return Err(bad(
            "--spread",
            format!(
                "must be between 1 and {} (got {}): each candidate runs as that many members of `run --spread`",
                crate::spread::MAX_MEMBERS,
                spec.spread
            ),
        ));
    }
    if let Some(p) = spec.population
        && !(2..=1000).contains(&p)
    {
        return Err(bad(
            "--population",
            format!("must be between 2 and 1000 (got {p})"),
        ));
    }
    match (spec.objective, spec.max_flow_lpm) {
        (Objective::SpeedAtFlow, None) => {
            return Err(bad(
                "--max-flow-lpm",
                "the objective speed-at-flow needs the largest flow per actuator, e.g. --max-flow-lpm 60",
            ));
        }
        (_, Some(q)) if !(q.is_finite() && q > 0.0) => {
            return Err(bad(
                "--max-flow-lpm",
                format!("must be a positive flow in L/min (got {q})"),
            ));
        }
        _ => {}
    }
    let src = std::fs::read_to_string(&spec.scene).map_err(|source| Error::Io {
        path: spec.scene.clone(),
        action: crate::error::READ_SCENE,
        source,
    })?;
    let ov = Overrides {
        duration: spec.duration,
        envelope: Some(EnvelopeMode::Warn),
        ..Overrides::default()
    };
    let scene = Scene::parse_with_sets(&spec.scene, &src, &ov, &spec.sets)?;
    if !scene.is_rig() || scene.solids.is_empty() {
        return Err(bad(
            "scene",
            format!(
                "{} is not a rig with a body or object to move: `design gait` scores a solid's speed",
                spec.scene.display()
            ),
        ));
    }
    // Every field must exist and take a number: try each at its bounds' centre.
    for b in &spec.bounds {
        let mut sets = spec.sets.clone();
        sets.push(SetField {
            path: b.path.clone(),
            value: toml_number(b.value(0.5)),
        });
        Scene::parse_with_sets(&spec.scene, &src, &ov, &sets)?;
    }
    Ok((src, scene))
}

/// The candidate at scaled point `x`: its fields' values and the sets that make its scene.
fn sets_at(spec: &DesignSpec, x: &[f64]) -> (Vec<f64>, Vec<SetField>) {
    let values: Vec<f64> = spec
        .bounds
        .iter()
        .zip(x)
        .map(|(b, &u)| b.value(u))
        .collect();
    let mut sets = spec.sets.clone();
    sets.extend(spec.bounds.iter().zip(&values).map(|(b, &v)| SetField {
        path: b.path.clone(),
        value: toml_number(v),
    }));
    (values, sets)
}

/// A terrain as `--terrain` takes it: `FIELD=VALUE;FIELD=VALUE`.
pub fn terrain_arg(sets: &[SetField]) -> String {
    sets.iter()
        .map(|s| format!("{}={}", s.path, s.value))
        .collect::<Vec<_>>()
        .join(";")
}

/// Parses `--terrain FIELD=VALUE[;FIELD=VALUE…]`.
pub fn parse_terrain(s: &str) -> std::result::Result<Vec<SetField>, String> {
    let sets: Vec<SetField> = s
        .split(';')
        .filter(|p| !p.trim().is_empty())
        .map(SetField::parse)
        .collect::<std::result::Result<_, _>>()?;
    if sets.is_empty() {
        return Err(format!(
            "`{s}` names no field: give FIELD=VALUE[;FIELD=VALUE…], e.g. ground.slope_deg=3"
        ));
    }
    Ok(sets)
}

/// Evaluates one candidate of `spec`'s search, its point `x` sampled in `generation`, exactly as
/// the search does on a thread: what a `--launcher srun` job step runs ([`launcher`]). It writes
/// nothing.
pub fn evaluate_point(spec: &DesignSpec, generation: usize, x: &[f64]) -> Result<Entry> {
    let (src, _) = check(spec)?;
    evaluate(spec, &src, x, generation)
}

/// Evaluates the candidate at `x` (generation `generation`): `Err` only for an interruption.
fn evaluate(spec: &DesignSpec, src: &str, x: &[f64], generation: usize) -> Result<Entry> {
    let (values, sets) = sets_at(spec, x);
    let bounds: f64 = x.iter().map(|&u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
    let entry = |score: f64, infeasible: Option<String>, measured: Option<Measured>| Entry {
        generation,
        x: journal::key(x),
        values: values.clone(),
        score,
        infeasible,
        measured,
    };
    let infeasible = |why: String| entry(INFEASIBLE - WEIGHT * bounds, Some(why), None);
    let ov = Overrides {
        duration: spec.duration,
        envelope: Some(EnvelopeMode::Warn),
        ..Overrides::default()
    };
    let scene = match Scene::parse_with_sets(&spec.scene, src, &ov, &sets) {
        Ok(s) => s,
        Err(e) => return Ok(infeasible(format!("fails the scene's checks: {e}"))),
    };
    let env = crate::scene::envelope::envelope(&scene);
    if spec.envelope == EnvelopeMode::Strict
        && let Some(e) = env.iter().find(|e| e.status != EnvelopeStatus::Inside)
    {
        return Ok(infeasible(format!(
            "outside the envelope: actuator `{}` at {:.1} L/min, {}",
            e.name,
            e.worst_flow_lpm,
            if e.status == EnvelopeStatus::Stall {
                e.note()
            } else {
                format!("outside {}", e.range_text)
            }
        )));
    }
    if let Some(q) = spec.max_flow_lpm
        && let Some(e) = env.iter().find(|e| e.flow_lpm[1] > q + 1e-9)
    {
        return Ok(infeasible(format!(
            "actuator `{}` gets {:.1} L/min, above --max-flow-lpm {q}",
            e.name, e.flow_lpm[1]
        )));
    }
    let reports = match crate::spread::run_members(&scene, spec.spread) {
        Ok((_, r)) => r,
        Err(e @ Error::Interrupted { .. }) => return Err(e),
        Err(e) => return Ok(infeasible(format!("does not run: {e}"))),
    };
    let (mut s, measured) = score::score(&reports, spec.objective, bounds);
    let Some(mut m) = measured else {
        return Ok(infeasible("its runs have no solid speed to score".into()));
    };
    if spec.margins || spec.uncertainty_margins {
        let mut margins: Vec<crate::spread::Variant> = Vec::new();
        if spec.margins {
            margins.extend(crate::spread::MARGINS);
        }
        if spec.uncertainty_margins {
            margins.extend(&crate::spread::UNCERTAINTY[1..]);
        }
        let reports = match crate::spread::run_variants(&scene, &margins) {
            Ok(r) => r,
            Err(e @ Error::Interrupted { .. }) => return Err(e),
            Err(e) => return Ok(infeasible(format!("a margin run does not run: {e}"))),
        };
        let labels: Vec<String> = margins.iter().map(|v| v.label()).collect();
        let (violation, rows) = score::margins(&labels, &reports);
        s -= WEIGHT * violation;
        m.penalties.margins = violation;
        m.margins = rows;
    }
    // Each terrain: the same members on the candidate with the terrain's sets; the worst of
    // the scores counts.
    for t in &spec.terrains {
        let label = terrain_arg(t);
        let mut sets = sets.clone();
        sets.extend(t.iter().cloned());
        let on = match Scene::parse_with_sets(&spec.scene, src, &ov, &sets) {
            Ok(s) => s,
            Err(e) => {
                return Ok(infeasible(format!(
                    "fails the scene's checks on terrain {label}: {e}"
                )));
            }
        };
        let reports = match crate::spread::run_members(&on, spec.spread) {
            Ok((_, r)) => r,
            Err(e @ Error::Interrupted { .. }) => return Err(e),
            Err(e) => return Ok(infeasible(format!("does not run on terrain {label}: {e}"))),
        };
        let (st, mt) = score::score(&reports, spec.objective, bounds);
        let Some(mt) = mt else {
            return Ok(infeasible(format!(
                "its runs on terrain {label} have no solid speed to score"
            )));
        };
        s = s.min(st - WEIGHT * m.penalties.margins);
        m.terrains.push(score::TerrainScore {
            terrain: label,
            score: st,
            objective: mt.objective,
            speed_mm_s: mt.speed_mm_s,
            regimes: mt.regimes,
        });
    }
    Ok(entry(s, None, Some(m)))
}

/// The seed of restart `r` of shard `k` (1-based) for seed `seed`.
fn restart_seed(seed: u64, k: usize, r: usize) -> u64 {
    seed.wrapping_add((k as u64).wrapping_sub(1))
        .wrapping_add((r as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// The directory this process writes: `OUT`, or `OUT/shards/K-of-N` for a shard (`OUT` then
/// holds only the shards until `merge`).
fn open_out(spec: &DesignSpec) -> Result<PathBuf> {
    let command = format!("jetflex design gait {}", spec.scene.display());
    let Some(shard) = spec.shard else {
        if spec.resume {
            crate::output::reopen_dir(&spec.out)?;
        } else {
            crate::output::fresh_dir(&spec.out, &command)?;
        }
        return Ok(spec.out.clone());
    };
    // The parent: absent, empty or jetflex's (other shards may be writing into it).
    crate::output::marked_dir(&spec.out, "jetflex design gait --shard")?;
    let shards = spec.out.join("shards");
    std::fs::create_dir_all(&shards).map_err(|source| Error::Io {
        path: shards.clone(),
        action: "cannot create shard directory",
        source,
    })?;
    crate::output::record_dir_in(&spec.out, "shards")?;
    let name = shard.file_name().trim_end_matches(".csv").to_string();
    let dir = shards.join(&name);
    if spec.resume {
        crate::output::reopen_dir(&dir)?;
    } else {
        crate::output::fresh_dir(&dir, &command)?;
    }
    crate::output::record_dir_in(&spec.out, &format!("shards/{name}"))?;
    Ok(dir)
}

/// Runs the search of `spec`, writing its journal and outputs; `progress` after every
/// evaluation.
pub fn run(spec: &DesignSpec, progress: &(dyn Fn(Progress) + Sync)) -> Result<DesignOutcome> {
    let (src, _scene) = check(spec)?;
    let dim = spec.bounds.len();
    let population = spec.population.unwrap_or_else(|| default_population(dim));
    let k = spec.shard.map_or(1, |s| s.k);
    let fp = fingerprint(spec, &src, restart_seed(spec.seed, k, 0), population);
    let dir = open_out(spec)?;
    let journal = if spec.resume {
        Journal::open(&dir, &fp)?
    } else {
        Journal::create(&dir, &fp)?
    };
    let plan = Plan {
        dim,
        population,
        generations: (spec.budget / population).max(1),
        seed: |r| restart_seed(spec.seed, k, r),
        jobs: spec.jobs,
    };
    let ran = search(
        &plan,
        &journal,
        &|x, g| match &spec.launcher {
            launcher::Launcher::Local => evaluate(spec, &src, x, g),
            launcher::Launcher::Srun { worker } => launcher::srun(worker, x, g),
        },
        progress,
    )
    .map_err(|e| match e {
        // What was finished is in the journal: say so, and how to go on.
        Error::Interrupted { signal } => Error::SearchInterrupted {
            signal,
            journal: dir.join(journal::JOURNAL),
            done: journal.len(),
        },
        other => other,
    })?;
    let candidates = journal.entries();
    let best = best_entry(&candidates)
        .cloned()
        .expect("a search evaluates at least one generation");
    let outcome = DesignOutcome {
        dir: dir.clone(),
        candidates,
        best,
        generations: plan.generations,
        restarts: ran.restarts,
        resumed: ran.resumed,
        population,
    };
    outputs::write(spec, &src, &outcome)?;
    Ok(outcome)
}

/// The shape of a search: `generations` of `population` candidates in `dim` coordinates, the
/// seed of each restart, on `jobs` threads.
pub struct Plan<S: Fn(usize) -> u64> {
    /// Coordinates.
    pub dim: usize,
    /// Candidates per generation.
    pub population: usize,
    /// Generations in all.
    pub generations: usize,
    /// The seed of restart r.
    pub seed: S,
    /// Worker threads.
    pub jobs: usize,
}

/// What [`search`] did besides journaling its candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ran {
    /// CMA-ES restarts after an early stop.
    pub restarts: usize,
    /// Candidates read from the journal instead of evaluated.
    pub resumed: usize,
}

/// The seeded CMA-ES search of `plan` (maximising), each candidate scored by `evaluate(x,
/// generation)` unless `journal` has it, every new one journaled as it finishes. Starts at the
/// centre of the unit box with step [`INITIAL_STEP`]; when CMA-ES stops on its own tolerances
/// it restarts from the best point of the generations so far with the next seed. An error of
/// `evaluate` (an interruption) or of the journal stops the search and is returned.
pub fn search<S: Fn(usize) -> u64>(
    plan: &Plan<S>,
    journal: &Journal,
    evaluate: &(dyn Fn(&[f64], usize) -> Result<Entry> + Sync),
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Ran> {
    let total = plan.generations * plan.population;
    let done = AtomicUsize::new(0);
    let resumed = AtomicUsize::new(0);
    let best = Mutex::new(f64::NEG_INFINITY);
    let failure: Mutex<Option<Error>> = Mutex::new(None);
    let generation = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(plan.jobs.max(1))
        .build()
        .map_err(|e| bad("--jobs", e.to_string()))?;
    let report = |score: f64| {
        let mut b = best.lock().expect("no evaluation panicked");
        *b = b.max(score);
        progress(Progress {
            done: done.fetch_add(1, Ordering::Relaxed) + 1,
            total,
            best: *b,
        });
    };
    let objective = |x: &DVector<f64>| -> f64 {
        let x: Vec<f64> = x.iter().copied().collect();
        if let Some(e) = journal.get(&journal::key(&x)) {
            resumed.fetch_add(1, Ordering::Relaxed);
            report(e.score);
            return e.score;
        }
        if failure.lock().expect("no evaluation panicked").is_some() {
            return f64::NAN;
        }
        let g = generation.load(Ordering::Relaxed);
        match evaluate(&x, g).and_then(|e| {
            let s = e.score;
            journal.add(e)?;
            Ok(s)
        }) {
            Ok(s) => {
                report(s);
                s
            }
            Err(e) => {
                failure
                    .lock()
                    .expect("no evaluation panicked")
                    .get_or_insert(e);
                f64::NAN
            }
        }
    };
    let mut restarts = 0;
    let mut mean = vec![0.5; plan.dim];
    let mut g = 0;
    'search: while g < plan.generations {
        let mut es = CMAESOptions::new(mean.clone(), INITIAL_STEP)
            .mode(Mode::Maximize)
            .population_size(plan.population)
            .seed((plan.seed)(restarts))
            .build(&objective)
            .map_err(|e| {
                bad(
                    "--population",
                    format!("CMA-ES refuses its settings: {e:?}"),
                )
            })?;
        while g < plan.generations {
            generation.store(g, Ordering::Relaxed);
            crate::interrupt::check()?;
            let stop = pool.install(|| es.next_parallel());
            g += 1;
            if let Some(e) = failure.lock().expect("no evaluation panicked").take() {
                return Err(e);
            }
            if stop.is_some() {
                // CMA-ES's own tolerances stopped it: restart from the best point so far. Only
                // the generations run so far count, so that a resumed search (whose journal
                // already holds later ones) restarts where the uninterrupted one did.
                restarts += 1;
                let so_far: Vec<Entry> = journal
                    .entries()
                    .into_iter()
                    .filter(|e| e.generation < g)
                    .collect();
                if let Some(b) = best_entry(&so_far) {
                    mean = journal::point(&b.x);
                }
                continue 'search;
            }
        }
    }
    Ok(Ran {
        restarts,
        resumed: resumed.load(Ordering::Relaxed),
    })
}

/// The best of `entries`: highest score, the earliest (generation, key) of equal ones.
pub fn best_entry(entries: &[Entry]) -> Option<&Entry> {
    entries
        .iter()
        .fold(None, |best: Option<&Entry>, e| match best {
            Some(b) if b.score >= e.score => Some(b),
            _ => Some(e),
        })
}

/// `jetflex merge DIR` of a sharded search: whether `dir` holds design shards.
pub fn is_design_dir(dir: &Path) -> bool {
    outputs::shard_dirs(dir).is_ok_and(|d| !d.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_parse_and_map_the_unit_box() {
        let b = Bound::parse("body[0].mass_g=40:120").unwrap();
        assert_eq!((b.lo, b.hi, b.step), (40.0, 120.0, None));
        assert_eq!(b.value(0.0), 40.0);
        assert_eq!(b.value(1.0), 120.0);
        // Outside the box: the nearest point inside.
        assert_eq!(b.value(-0.3), 40.0);
        assert_eq!(b.value(1.7), 120.0);
        // Rounded to the decimal place of 10⁻⁴ of the range (0.008 g here: 3 decimals).
        assert_eq!(b.value(0.123456789), 49.877);
        let s = Bound::parse("actuator[*].segments=2:6:1").unwrap();
        assert_eq!(s.value(0.49), 4.0);
        assert_eq!(s.value(0.6), 4.0);
        assert_eq!(s.value(0.65), 5.0);
        let f = Bound::parse("ground.friction=0.3:0.7:0.1").unwrap();
        assert_eq!(f.value(0.0), 0.3);
        assert_eq!(f.value(0.74), 0.6);
        assert_eq!(f.arg(), "ground.friction=0.3:0.7:0.1");
        for bad in [
            "x", "a=1", "a=2:1", "a=1:1", "a=1:2:0", "a=1:2:5", "=1:2", "a=q:2",
        ] {
            assert!(Bound::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(default_population(1), 4);
        assert_eq!(default_population(3), 7);
    }

    /// An analytic objective: −|x − x*|² on the box, with a known optimum x* inside it.
    const OPTIMUM: [f64; 3] = [0.8, 0.25, 0.6];

    fn sphere(x: &[f64], generation: usize) -> Result<Entry> {
        let v: Vec<f64> = x.iter().map(|u| u.clamp(0.0, 1.0)).collect();
        let d2: f64 = v.iter().zip(OPTIMUM).map(|(a, b)| (a - b).powi(2)).sum();
        let out: f64 = x.iter().map(|&u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
        Ok(Entry {
            generation,
            x: journal::key(x),
            values: v,
            score: -d2 - out,
            infeasible: None,
            measured: None,
        })
    }

    fn plan(generations: usize) -> Plan<impl Fn(usize) -> u64> {
        Plan {
            dim: 3,
            population: 7,
            generations,
            seed: |r| restart_seed(42, 1, r),
            jobs: 2,
        }
    }

    #[test]
    fn the_search_finds_a_known_optimum_and_a_seed_repeats_it() {
        let dir = tempfile::tempdir().unwrap();
        let j = Journal::create(dir.path(), "fp").unwrap();
        search(&plan(40), &j, &sphere, &|_| {}).unwrap();
        let all = j.entries();
        assert_eq!(all.len(), 280);
        let best = best_entry(&all).unwrap();
        for (v, want) in best.values.iter().zip(OPTIMUM) {
            assert!(
                (v - want).abs() < 0.01,
                "{:?} against {OPTIMUM:?}",
                best.values
            );
        }
        // The best so far rises: the last generation's best beats the first's by far.
        let rows = outputs::convergence(&all);
        assert!(
            rows.windows(2)
                .all(|w| w[1].best_so_far >= w[0].best_so_far)
        );
        assert!(
            rows[rows.len() - 1].best_so_far > rows[0].best_so_far + 0.01,
            "{rows:?}"
        );
        // The same seed: the same candidates, bit for bit.
        let dir2 = tempfile::tempdir().unwrap();
        let j2 = Journal::create(dir2.path(), "fp").unwrap();
        search(&plan(40), &j2, &sphere, &|_| {}).unwrap();
        assert_eq!(j2.entries(), all);
    }

    #[test]
    fn a_resumed_search_reaches_the_uninterrupted_result() {
        let whole = tempfile::tempdir().unwrap();
        let j = Journal::create(whole.path(), "fp").unwrap();
        search(&plan(12), &j, &sphere, &|_| {}).unwrap();
        // Killed after 30 evaluations (mid-generation): an evaluation past that fails.
        let part = tempfile::tempdir().unwrap();
        let jp = Journal::create(part.path(), "fp").unwrap();
        let count = AtomicUsize::new(0);
        let dying = |x: &[f64], g: usize| -> Result<Entry> {
            if count.fetch_add(1, Ordering::SeqCst) >= 30 {
                return Err(Error::Interrupted { signal: 2 });
            }
            sphere(x, g)
        };
        let e = search(&plan(12), &jp, &dying, &|_| {}).unwrap_err();
        assert!(matches!(e, Error::Interrupted { .. }));
        let kept = Journal::open(part.path(), "fp").unwrap().len();
        assert!((28..=30).contains(&kept), "{kept} journaled");
        // Resumed from the file: the journaled ones are read, the rest run, the end is the same.
        let jr = Journal::open(part.path(), "fp").unwrap();
        let ran = search(&plan(12), &jr, &sphere, &|_| {}).unwrap();
        assert_eq!(ran.resumed, kept);
        let (a, b) = (jr.entries(), j.entries());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x, y, "the first candidate that differs");
        }
        // Another search's journal is refused.
        let e = Journal::open(part.path(), "other")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("another search"), "{e}");
    }
}
