//! `jetflex design gait`: the arguments, the progress bar, and the lines printed at the end.

use std::path::PathBuf;

use crate::design::gait::launcher::{self, Launcher};
use crate::design::gait::{Bound, DesignSpec, Objective};
use crate::scene::SetField;

/// `jetflex design gait` (see [`crate::design::gait`]).
#[derive(Debug, clap::Args)]
pub struct GaitArgs {
    /// The rig scene (TOML).
    pub scene: PathBuf,
    /// A field to search and its bounds: FIELD=LO:HI, or FIELD=LO:HI:STEP for values on a grid
    /// (an integer field takes STEP 1). The paths of --set and `sweep --vary`, with `[k]` for
    /// one component of a vector, e.g. body[0].position_mm[1]=8:14 (repeatable).
    #[arg(long = "vary", value_name = "FIELD=LO:HI[:STEP]", value_parser = Bound::parse, required = true)]
    pub vary: Vec<Bound>,
    /// What to maximise: the first body's forward speed, its cost of transport (minimised), or
    /// the speed with every actuator at most --max-flow-lpm.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::Speed)]
    pub objective: ObjectiveArg,
    /// The largest flow an actuator may get (L/min), for --objective speed-at-flow (and a
    /// limit for the others when given).
    #[arg(long, value_name = "L/MIN")]
    pub max_flow_lpm: Option<f64>,
    /// Evaluations in all, rounded down to whole generations (at least one).
    #[arg(long, value_name = "N")]
    pub budget: usize,
    /// Seed of the search: the same seed, scene and settings give the same result.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Each candidate runs as the first K members of `run --spread` (nominal, dt/2,
    /// 2× substeps, turned 90°, …) and is scored on all of them.
    #[arg(long, value_name = "K", default_value_t = 4)]
    pub spread: usize,
    /// Also run each candidate at flow ×0.9 and ×1.1 and ground friction ×0.8 and ×1.2, and
    /// penalise a margin run that does not step (its speed may change; its gait should not).
    #[arg(long)]
    pub margins: bool,
    /// Also run each candidate with Table II's uncertainty, one at a time (k ±5%, c ±10%, Ψ ±
    /// its reading, as `run --uncertainty`), and penalise a member that does not step.
    #[arg(long)]
    pub uncertainty_margins: bool,
    /// Also score each candidate on a terrain: FIELD=VALUE[;FIELD=VALUE…] set on top of the
    /// candidate, e.g. 'ground.slope_deg=3' (repeatable). Its score is the worst of the scene's
    /// and each terrain's.
    #[arg(long = "terrain", value_name = "FIELD=VALUE[;…]", value_parser = crate::design::gait::parse_terrain)]
    pub terrain: Vec<Vec<SetField>>,
    /// Simulated time of each candidate's runs (s) [default: the scene's].
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Candidates per generation [default: CMA-ES's 4 + ⌊3 ln(fields)⌋].
    #[arg(long, value_name = "P")]
    pub population: Option<usize>,
    /// `strict` (default): a candidate with an actuator outside its measured envelope is
    /// infeasible; `warn`: it runs (its numbers are then extrapolated).
    #[arg(long, value_enum, default_value_t = super::EnvelopeArg::Strict)]
    pub envelope: super::EnvelopeArg,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Continue the search whose journal is in --out (after a kill or Ctrl-C).
    #[arg(long)]
    pub resume: bool,
    /// Run restart K of N independent searches (seed S+K−1) into OUT/shards/K-of-N/; `auto`
    /// takes K and N from a Slurm job array. Keep the best with `jetflex merge OUT`.
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// Where candidates are evaluated: `local` (this process's threads) or `srun` (inside a
    /// Slurm allocation, `sbatch --ntasks=N`: each candidate a one-task job step, --jobs
    /// defaulting to the allocation's tasks; the journal and outputs stay with this process).
    #[arg(long, value_enum, default_value_t = LauncherArg::Local)]
    pub launcher: LauncherArg,
    /// (A `--launcher srun` job step's own: evaluate one candidate, GENERATION:KEY, and print
    /// its journal entry as JSON.)
    #[arg(long, hide = true, value_name = "GENERATION:KEY")]
    pub evaluate_one: Option<String>,
    /// Override a scene field in every candidate: FIELD=VALUE (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = super::parse_set)]
    pub set: Vec<SetField>,
    /// Output directory: journal.jsonl, best.toml, convergence.csv/.png, report.md,
    /// design.json. Replaced if it exists and jetflex wrote it (unless --resume).
    #[arg(long)]
    pub out: PathBuf,
}

/// `--launcher`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LauncherArg {
    /// On this process's threads.
    Local,
    /// Each candidate an `srun` job step of the Slurm allocation the search runs in.
    Srun,
}

/// `--objective`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ObjectiveArg {
    /// Forward speed (mm/s).
    Speed,
    /// Cost of transport, minimised.
    Cot,
    /// Forward speed with every actuator at most --max-flow-lpm.
    SpeedAtFlow,
}

impl From<ObjectiveArg> for Objective {
    fn from(o: ObjectiveArg) -> Self {
        match o {
            ObjectiveArg::Speed => Objective::Speed,
            ObjectiveArg::Cot => Objective::CostOfTransport,
            ObjectiveArg::SpeedAtFlow => Objective::SpeedAtFlow,
        }
    }
}

impl GaitArgs {
    /// The search these arguments ask for.
    pub fn spec(self) -> crate::Result<DesignSpec> {
        let shard = self
            .shard
            .as_deref()
            .map(|s| crate::sweep::shard::Shard::parse(s, |k| std::env::var(k).ok()))
            .transpose()?;
        let launcher = match self.launcher {
            LauncherArg::Local => Launcher::Local,
            LauncherArg::Srun if self.evaluate_one.is_none() => {
                if std::env::var_os("SLURM_JOB_ID").is_none() {
                    return Err(crate::Error::BadArgument {
                        arg: "--launcher",
                        message: "`srun` spreads candidates over a Slurm allocation, and this \
                                  is not inside one (SLURM_JOB_ID is not set): submit the \
                                  search with sbatch --ntasks=N, or drop --launcher"
                            .into(),
                    });
                }
                Launcher::Srun {
                    worker: launcher::worker_args(std::env::args().skip(1)),
                }
            }
            LauncherArg::Srun => Launcher::Local,
        };
        // With srun, as many candidates out at once as the allocation has tasks.
        let jobs = match (self.jobs, &launcher) {
            (None, Launcher::Srun { .. }) => std::env::var("SLURM_NTASKS")
                .ok()
                .and_then(|n| n.parse().ok())
                .unwrap_or(1),
            (jobs, _) => crate::sweep::worker_count(jobs, "--jobs")?,
        };
        Ok(DesignSpec {
            scene: self.scene,
            sets: self.set,
            bounds: self.vary,
            objective: self.objective.into(),
            max_flow_lpm: self.max_flow_lpm,
            budget: self.budget,
            seed: self.seed,
            spread: self.spread,
            margins: self.margins,
            uncertainty_margins: self.uncertainty_margins,
            terrains: self.terrain,
            duration: self.duration,
            population: self.population,
            envelope: self.envelope.into(),
            jobs,
            out: self.out,
            resume: self.resume,
            shard,
            launcher,
        })
    }
}

/// Runs the search with a progress bar and prints where the results are.
pub fn gait(args: GaitArgs) -> anyhow::Result<()> {
    if let Some(point) = args.evaluate_one.clone() {
        // A `--launcher srun` job step: one candidate, its entry on stdout, nothing written.
        let (generation, x) = launcher::parse_point(&point)?;
        let spec = args.spec()?;
        let entry = crate::design::gait::evaluate_point(&spec, generation, &x)?;
        println!("{}", serde_json::to_string(&entry)?);
        return Ok(());
    }
    let spec = args.spec()?;
    let bar = super::progress_bar("design");
    let started = std::time::Instant::now();
    let o = crate::design::gait::run(&spec, &|p| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        bar.set_message(format!("best {:.2}", p.best));
    })?;
    bar.finish_and_clear();
    println!(
        "{} candidates ({} generations of {}, {} restart(s){}) in {:.1} s on {} thread(s) → {}",
        o.candidates.len(),
        o.generations,
        o.population,
        o.restarts,
        if o.resumed > 0 {
            format!(", {} from the journal", o.resumed)
        } else {
            String::new()
        },
        started.elapsed().as_secs_f64(),
        spec.jobs,
        o.dir.display()
    );
    if let Launcher::Srun { .. } = spec.launcher {
        println!(
            "  each candidate a one-task srun job step, up to {} at once",
            spec.jobs
        );
    }
    println!("best score {:.3}", o.best.score);
    println!("  {}", crate::design::gait::outputs::gait_line(&o.best));
    println!(
        "  scene: {} (run it with `jetflex run {}`)",
        o.dir.join("best.toml").display(),
        o.dir.join("best.toml").display()
    );
    super::design_report(&o.dir)?;
    Ok(())
}
