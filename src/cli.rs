//! The command line: clap definitions and the subcommands, which call the library and print.
//! `main.rs` only maps the result to an exit code.

mod design_cmd;
mod gait_cmd;

/// The table `jetflex run` prints after a run: per actuator its segments, flow, frequency,
/// amplitude and whether it is sustained, then for a rig its gait lines (and spread).
pub fn run_report(s: &Scene, result: &crate::run::RunResult) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    // A beam's frequency has the rod's beside it: a wider column.
    let fw = if s
        .actuators
        .iter()
        .any(|a| a.model != crate::actuator::Model::Chain)
    {
        24
    } else {
        12
    };
    let _ = writeln!(
        out,
        "  {:<12} {:>4} {:>9} {:>fw$} {:>13} {:>9}  {}",
        "actuator", "N", "Q L/min", "f (Hz)", "amplitude °", "sustained", "envelope"
    );
    let envelope = crate::scene::envelope::envelope(s);
    // Beside a beam, the paper's rod at the same flow from the same bend.
    for ((a, o), e) in s.actuators.iter().zip(&result.oscillations).zip(&envelope) {
        let f = o
            .frequency_hz
            .map_or_else(|| "—".to_string(), |f| format!("{f:.3}"));
        let f = match &a.model {
            crate::actuator::Model::Beam(_) => {
                let rod = crate::analysis::analyse_events(
                    &crate::run::solve_actuator(s, a).events,
                    crate::run::TRANSIENT_FRACTION * s.sim.duration,
                );
                let rod_f = rod
                    .frequency_hz
                    .map_or_else(|| "—".to_string(), |f| format!("{f:.3}"));
                format!("{f} (rod {rod_f})")
            }
            crate::actuator::Model::Chain => f,
        };
        let _ = writeln!(
            out,
            "  {:<12} {:>4} {:>9.1} {:>fw$} {:>13.1} {:>9}  {}",
            a.name,
            match s.sim.engine {
                Engine::Rapier => a.segments,
                Engine::Rod => 1,
            },
            m3s_to_lpm(a.flow),
            f,
            o.amplitude_deg,
            o.sustained.word(),
            e.status.name()
        );
    }
    for line in envelope_notes(&envelope) {
        let _ = writeln!(out, "{line}");
    }
    if let Some(rig) = &result.rig {
        for line in gait_cmd::gait_report(rig) {
            let _ = writeln!(out, "{line}");
        }
    }
    out
}

/// The lines under an actuator table for the actuators outside their envelope: what is
/// extrapolated or stalled, and against which measured range. None when all are inside.
pub fn envelope_notes(envelope: &[crate::scene::ActuatorEnvelope]) -> Vec<String> {
    envelope
        .iter()
        .filter(|e| e.status != crate::actuator::EnvelopeStatus::Inside)
        .map(|e| format!("  {:<12} {}: {}", e.name, e.note(), e.range()))
        .collect()
}

/// The warning `check` and `run` print on stderr when actuators (`env`, a scene's envelope)
/// are outside their envelope.
fn envelope_warning(env: &[crate::scene::ActuatorEnvelope]) -> Option<String> {
    use crate::actuator::EnvelopeStatus;
    let outside: Vec<&crate::scene::ActuatorEnvelope> = env
        .iter()
        .filter(|e| e.status > EnvelopeStatus::NoStart)
        .collect();
    if let Some(first) = outside.first() {
        return Some(format!(
            "warning: {} of {} actuator(s) run outside their measured envelope ({}: {}); these numbers are a model's guess, not a measurement (--envelope strict refuses such a scene)",
            outside.len(),
            env.len(),
            first.name,
            first.note()
        ));
    }
    let no_start: Vec<&crate::scene::ActuatorEnvelope> = env
        .iter()
        .filter(|e| e.status == EnvelopeStatus::NoStart)
        .collect();
    let first = no_start.first()?;
    Some(format!(
        "note: {} of {} actuator(s) would not start from rest at their flow and run from their initial bend ({}: {})",
        no_start.len(),
        env.len(),
        first.name,
        first.note()
    ))
}

use std::path::PathBuf;

/// `--spread K` or `--uncertainty` as the members that bound a rig's gait (clap keeps them
/// apart).
fn bounds(spread: Option<usize>, uncertainty: bool) -> Option<crate::spread::Bounds> {
    if uncertainty {
        Some(crate::spread::Bounds::Uncertainty)
    } else {
        spread.map(crate::spread::Bounds::Spread)
    }
}

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::actuator::m3s_to_lpm;
use crate::run::{GltfExport, Progress, RunOptions, default_out_dir};
use crate::scene::{Engine, Overrides, Scene, SetField};
use crate::sweep::{FlowRange, SweepSpec, Vary, read_measured};

/// jetflex: simulate and render pneumatic jet-switching soft actuators.
#[derive(Debug, Parser)]
#[command(name = "jetflex", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a scene; write summary.json, trace.csv, PNG frames and a GIF or MP4.
    Run {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output directory [default: out/ and the scene file's name, e.g. out/model_d for
        /// scenes/model_d.toml]; replaced if it exists.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Segments per actuator (overrides the scene).
        #[arg(long)]
        segments: Option<usize>,
        /// Air flow per actuator in L/min (overrides the scene).
        #[arg(long)]
        flow: Option<f64>,
        /// Simulated time in seconds (overrides the scene).
        #[arg(long)]
        duration: Option<f64>,
        /// Engine (overrides the scene's `sim.engine`).
        #[arg(long, value_enum)]
        engine: Option<EngineArg>,
        /// Skip frames and videos (no graphics adapter needed).
        #[arg(long)]
        no_render: bool,
        /// Which videos to write: `<scene>.gif`, `<scene>.mp4` (H.264, at the full frame rate),
        /// both or none (overrides the scene's `render.video`; default gif).
        #[arg(long, value_enum)]
        video: Option<VideoArg>,
        /// Largest video allowed, in KiB: a GIF's frame rate, then its size, are lowered to
        /// fit; an MP4 keeps every frame and lowers its bitrate.
        #[arg(long)]
        max_kib: Option<usize>,
        /// Also write the run as a 3D file: `gltf` writes `<scene>.glb` (binary glTF 2.0: the
        /// meshes, the renderer's colours, the motion as an animation, the jets and the camera;
        /// metres, Y up), for Blender, three.js and other glTF readers (docs/src/rendering.md).
        #[arg(long, value_enum)]
        export: Option<ExportArg>,
        /// Samples per simulated second of the exported animation [default: the frames'
        /// capture rate, render.fps / render.playback].
        #[arg(long, value_name = "HZ", requires = "export")]
        export_rate: Option<f64>,
        /// For a rig: also run it K−1 other ways that should not matter (dt/2, 2× substeps,
        /// turned 90° and 45°, …; docs/src/spread.md) and report each gait number as
        /// median [min, max] (2..=12).
        #[arg(long, value_name = "K", conflicts_with = "uncertainty")]
        spread: Option<usize>,
        /// For a rig: also run it with what Table II cannot pin down, one at a time (k ±5%,
        /// c ±10%, Ψ ± its reading or the law's error where extrapolated; docs/src/spread.md)
        /// and report each gait number as median [min, max] over the 7 members.
        #[arg(long)]
        uncertainty: bool,
        /// Override a scene field: FIELD=VALUE, e.g. `ground.friction=0.4` or
        /// `actuator[*].flow_lpm=90` (repeatable).
        #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = parse_set)]
        set: Vec<SetField>,
        /// `strict`: refuse (exit 2) an actuator whose flow is outside its model's measured
        /// range or in the stall band, instead of running it with a warning (overrides
        /// `sim.envelope`).
        #[arg(long, value_enum)]
        envelope: Option<EnvelopeArg>,
    },
    /// Render a still: `--strobe K` composites K poses across one oscillation period.
    Render {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Number of poses across one period (2–64).
        #[arg(long)]
        strobe: usize,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Engine, flow and field overrides.
        #[command(flatten)]
        tweaks: StillTweaks,
    },
    /// Run many (scene, engine, segments, flow) cases without rendering; write sweep.csv and
    /// frequency_vs_flow.png/.svg.
    Sweep {
        /// Scene files (TOML).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Flows in L/min: lo:hi:step (inclusive), or one flow.
        #[arg(long, value_parser = parse_flow_range, allow_hyphen_values = true)]
        flow: Option<FlowRange>,
        /// Vary any scene field instead: FIELD=LO:HI:STEP (repeatable; one scene). Writes
        /// sweep.csv with the rig's numbers and regime, and gait_map.png/.svg: with one field the
        /// speed and regime against it, with two a map over both.
        #[arg(long, value_name = "FIELD=LO:HI:STEP", value_parser = parse_vary, allow_hyphen_values = true)]
        vary: Vec<Vary>,
        /// Override a scene field: FIELD=VALUE applied to every case, e.g.
        /// `ground.friction=0.4` or `actuator[*].flow_lpm=90` (repeatable).
        #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = parse_set)]
        set: Vec<SetField>,

        /// Engine(s) to run.
        #[arg(long, value_enum, default_value = "rod")]
        engine: SweepEngine,
        /// Segment counts for the Rapier engine, comma-separated [default: each scene's own].
        #[arg(long, value_delimiter = ',')]
        segments: Vec<usize>,
        /// Worker threads [default: all cores].
        #[arg(long)]
        jobs: Option<usize>,
        /// Measured points to overlay: CSV with columns scene,flow_lpm,frequency_hz.
        #[arg(long)]
        measured: Option<PathBuf>,
        /// Run only shard K of N of the case list (every N-th case, from case K−1), appending to
        /// OUT/shards/K-of-N.csv; `auto` takes K and N from a Slurm job array. Merge the shards
        /// with `jetflex merge OUT`.
        #[arg(long, value_name = "K/N|auto")]
        shard: Option<String>,
        /// With --shard: keep the cases already in the shard file and run only the others.
        #[arg(long)]
        resume: bool,
        /// With --vary on a rig: run each case K ways (as `run --spread K`) and add each gait
        /// number's bounds (`_lo`/`_hi` columns, `regime_agrees`); the gait map stars a cell
        /// whose regime differs between them (2..=12).
        #[arg(long, value_name = "K", conflicts_with = "uncertainty")]
        spread: Option<usize>,
        /// With --vary on a rig: run each case with Table II's uncertainty members (as `run
        /// --uncertainty`) and add each gait number's bounds as --spread does.
        #[arg(long)]
        uncertainty: bool,
        /// Output directory; replaced if it exists and jetflex wrote it.
        #[arg(long)]
        out: PathBuf,
    },
    /// Merge the shards of a sharded sweep (OUT/shards/*.csv) into OUT/sweep.csv and its figure,
    /// exactly as the unsharded sweep writes them.
    Merge {
        /// The --out directory of the shards.
        dir: PathBuf,
        /// Measured points to overlay (a flow sweep): CSV with columns scene,flow_lpm,frequency_hz.
        #[arg(long)]
        measured: Option<PathBuf>,
    },
    /// Write the paper's figures (waveform, hysteresis, zero crossings) for a run directory.
    Plot {
        /// A directory written by `jetflex run`.
        dir: PathBuf,
    },
    /// Design: `design --target-hz F --flow Q` finds the actuator length whose rod-model
    /// frequency at a flow is a target (and optionally writes it as a scene); `design gait`
    /// searches a rig's fields for a robot that walks.
    #[command(args_conflicts_with_subcommands = true)]
    Design {
        /// What to design (none: the actuator length for --target-hz).
        #[command(subcommand)]
        what: Option<DesignCommand>,
        /// Target operating frequency (Hz).
        #[arg(long, allow_negative_numbers = true)]
        target_hz: Option<f64>,
        /// Air flow (L/min).
        #[arg(long, allow_negative_numbers = true)]
        flow: Option<f64>,
        /// Write the design as a scene file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Render the frame at simulated time T as a PNG (for render tests: compare it with a
    /// reference with `jetflex compare`), and/or the clip from 0 to T as a GIF or MP4.
    Snapshot {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Simulated time of the frame (s).
        #[arg(long, allow_negative_numbers = true)]
        at: f64,
        /// Output PNG.
        #[arg(long, required_unless_present = "video")]
        out: Option<PathBuf>,
        /// Also (or instead) write the clip from t = 0 to --at, every frame `run` would capture,
        /// as one file: a GIF or an MP4 as its name ends (.gif, .mp4).
        #[arg(long, value_name = "FILE")]
        video: Option<PathBuf>,
        /// Also write the clip from t = 0 to --at as a 3D file: `gltf` writes a binary glTF
        /// beside --out (or --video), the same name ending in .glb, its animation sampled at
        /// the frames' capture rate and its last pose the frame at --at (docs/src/rendering.md).
        #[arg(long, value_enum)]
        export: Option<ExportArg>,
        /// Engine, flow and field overrides.
        #[command(flatten)]
        tweaks: StillTweaks,
    },
    /// Open a live window on the scene: the simulation in real time (pause, step, reset, time
    /// scale, orbit/pan/zoom, follow), live flow sliders, strip charts, a rig's footfalls, and
    /// hot reload of the scene file. Press ? in the window for the keys. Needs a display
    /// (DISPLAY or WAYLAND_DISPLAY); for headless work use `run` or `snapshot`.
    #[cfg(feature = "view")]
    View {
        /// The scene file (TOML), watched: saving it reloads the scene.
        scene: PathBuf,
        /// Override a scene field: FIELD=VALUE (repeatable), kept across reloads.
        #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = parse_set)]
        set: Vec<SetField>,
        /// Scripted: run to this simulated time (s) without pausing, then exit (with
        /// --screenshot, after saving the view).
        #[arg(long, value_name = "T")]
        until: Option<f64>,
        /// Scripted: save the 3D view (without the panel, at its size) at --until to this PNG.
        #[arg(long, value_name = "PNG")]
        screenshot: Option<PathBuf>,
        /// Scripted: save the whole window, panel included, at --until to this PNG.
        #[arg(long, value_name = "PNG")]
        window_screenshot: Option<PathBuf>,
        /// Size of the 3D view, WxH pixels [default: the scene's render.width × render.height].
        #[arg(long, value_name = "WxH", value_parser = parse_size)]
        size: Option<(u32, u32)>,
        /// Simulated seconds a recording (G) takes. G writes `<scene>_view_NNN.mp4` when the
        /// scene's `render.video` includes mp4, else `.gif`.
        #[arg(long, value_name = "S", default_value_t = 2.0)]
        record_s: f64,
        /// Scripted: record the run from its start to --until into FILE, a GIF or an MP4 as
        /// its name ends (.gif, .mp4).
        #[arg(long, value_name = "FILE")]
        record: Option<PathBuf>,
        /// Also write each recording (G, or --record) as a 3D file: `gltf` writes a binary
        /// glTF beside the video, the same name ending in .glb (docs/src/rendering.md).
        #[arg(long, value_enum)]
        export: Option<ExportArg>,
        /// Scripted: play input events into the window at simulated times, one a line:
        /// `T press X Y [ctrl] [right]`, `T move X Y`, `T move-by DX DY`, `T release`,
        /// `T key NAME [ctrl]` (X Y: pixels of the 3D view, or @NAME for where a body is
        /// drawn). The run holds at each event's time until it is delivered.
        #[arg(long, value_name = "FILE")]
        script: Option<PathBuf>,
        /// Scripted: write the session's trace (`run`'s trace.csv columns) at --until to FILE
        /// (a new file).
        #[arg(long, value_name = "CSV")]
        trace: Option<PathBuf>,
    },
    /// Compare a new image with a reference: count the pixels whose colour differs by more than
    /// a tolerance, print where they are and the FLIP perceptual error beside them; exit 0 when
    /// at most --max-pixels changed, 1 otherwise, 2 if unreadable or of different sizes. The
    /// defaults pass rendering noise between machines (measured: at most 2 levels) and catch a
    /// 6×6-pixel piece of an actuator missing.
    Compare {
        /// The reference image (PNG).
        reference: PathBuf,
        /// The new image (PNG).
        new: PathBuf,
        /// Levels (0-255) a channel may differ by before its pixel counts as changed.
        #[arg(long, value_name = "LEVELS", default_value_t = crate::compare::DEFAULT_TOLERANCE)]
        tolerance: u8,
        /// Pixels allowed beyond the tolerance (the pixel budget).
        #[arg(long, value_name = "PIXELS", default_value_t = crate::compare::DEFAULT_MAX_PIXELS)]
        max_pixels: u32,
        /// Also require a mean FLIP error at most this (0-1; not checked unless given).
        #[arg(long)]
        max_mean: Option<f32>,
        /// Also require a 99th-percentile FLIP error at most this (0-1; not checked unless given).
        #[arg(long)]
        max_p99: Option<f32>,
        /// Write a picture of the changed pixels here (PNG): the new image in grey, pixels
        /// beyond the tolerance magenta, those within it amber, their bounding box cyan.
        #[arg(long)]
        diff: Option<PathBuf>,
        /// Write FLIP's per-pixel error map here (PNG, magma colours).
        #[arg(long)]
        flip_map: Option<PathBuf>,
    },
    /// Validate a scene file and print what it describes, with each jet's load capacity and
    /// where its flow lies against the model's measured envelope.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// `strict`: refuse an actuator outside its measured envelope (overrides `sim.envelope`).
        #[arg(long, value_enum)]
        envelope: Option<EnvelopeArg>,
        /// Override a scene field: FIELD=VALUE, e.g. `ground.friction=0.4` or
        /// `actuator[*].flow_lpm=90` (repeatable).
        #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = parse_set)]
        set: Vec<SetField>,
    },
}

/// `jetflex design` subcommands.
#[derive(Debug, Subcommand)]
pub enum DesignCommand {
    /// Search a rig's fields for a robot that walks: CMA-ES over the bounds of --vary, each
    /// candidate scored on a small spread (speed, penalised for legs not stepping, another
    /// regime, heading drift and a wide spread; infeasible outside the measured envelope).
    /// Writes best.toml, convergence.csv/.png, report.md and a resumable journal.
    Gait(design_cmd::GaitArgs),
}

/// The overrides of the still-image commands (`render`, `snapshot`).
#[derive(Debug, clap::Args)]
pub struct StillTweaks {
    /// Engine (overrides the scene's `sim.engine`).
    #[arg(long, value_enum)]
    engine: Option<EngineArg>,
    /// Air flow per actuator in L/min (overrides the scene).
    #[arg(long)]
    flow: Option<f64>,
    /// Override a scene field: FIELD=VALUE, e.g. `ground.friction=0.4` or
    /// `actuator[*].flow_lpm=90` (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = parse_set)]
    set: Vec<SetField>,
}

impl StillTweaks {
    /// Loads `scene` with these overrides.
    fn load(&self, scene: &std::path::Path) -> crate::Result<Scene> {
        let ov = Overrides {
            flow_lpm: self.flow,
            engine: self.engine.map(Engine::from),
            ..Default::default()
        };
        Scene::load_with_sets(scene, &ov, &self.set)
    }
}

/// `--export`: the 3D file formats a run can be written as.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ExportArg {
    /// Binary glTF 2.0 (`<scene>.glb`).
    Gltf,
}

/// `--video`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum VideoArg {
    /// `<scene>.gif`.
    Gif,
    /// `<scene>.mp4` (H.264).
    Mp4,
    /// Both.
    Both,
    /// Neither.
    None,
}

impl From<VideoArg> for crate::scene::VideoFormat {
    fn from(v: VideoArg) -> Self {
        match v {
            VideoArg::Gif => Self::Gif,
            VideoArg::Mp4 => Self::Mp4,
            VideoArg::Both => Self::Both,
            VideoArg::None => Self::None,
        }
    }
}

/// `--envelope`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum EnvelopeArg {
    /// Run flows outside the measured range or in the stall band, with a warning.
    Warn,
    /// Refuse them (exit 2): the scene must stay where Ψ was measured.
    Strict,
}

impl From<EnvelopeArg> for crate::scene::EnvelopeMode {
    fn from(e: EnvelopeArg) -> Self {
        match e {
            EnvelopeArg::Warn => Self::Warn,
            EnvelopeArg::Strict => Self::Strict,
        }
    }
}

/// `--engine` for `run`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum EngineArg {
    /// The calibrated Rapier chain.
    Rapier,
    /// The paper's rod, closed form.
    Rod,
}

impl From<EngineArg> for Engine {
    fn from(e: EngineArg) -> Self {
        match e {
            EngineArg::Rapier => Engine::Rapier,
            EngineArg::Rod => Engine::Rod,
        }
    }
}

/// `--engine` for `sweep`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SweepEngine {
    /// The paper's rod, closed form.
    Rod,
    /// The calibrated Rapier chain.
    Rapier,
    /// Both.
    Both,
}

fn parse_flow_range(s: &str) -> Result<FlowRange, String> {
    FlowRange::parse(s)
}

fn parse_set(s: &str) -> Result<SetField, String> {
    SetField::parse(s)
}

/// `640x480`.
#[cfg(feature = "view")]
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("`{s}` is not WIDTHxHEIGHT in pixels, e.g. 640x480 (each 16 to 4096)");
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if (16..=4096).contains(&w) && (16..=4096).contains(&h) {
        Ok((w, h))
    } else {
        Err(bad())
    }
}

fn parse_vary(s: &str) -> Result<Vary, String> {
    Vary::parse(s)
}

pub(crate) fn progress_bar(prefix: &'static str) -> ProgressBar {
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} {msg}")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar.set_prefix(prefix);
    bar
}

/// The command line this process was started with, as a shell would take it back (an argument
/// with a space or a quote in single quotes).
pub fn command_line() -> String {
    std::env::args()
        .enumerate()
        .map(|(k, a)| {
            let a = if k == 0 {
                std::path::Path::new(&a)
                    .file_name()
                    .map_or(a.clone(), |n| n.to_string_lossy().into_owned())
            } else {
                a
            };
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
            if plain {
                a
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// `report.html` in a run's folder: the command, the report table (actuators, envelope, a rig's
/// gait with its intervals), the video, the figures and a link to the `.glb`.
fn run_report_page(
    dir: &std::path::Path,
    s: &Scene,
    result: &crate::run::RunResult,
) -> anyhow::Result<()> {
    use crate::output::report::{Block, Page};
    let page = Page::from_dir(
        dir,
        &format!("jetflex run: {}", s.name),
        &command_line(),
        vec![
            Block::Heading(
                if s.is_rig() {
                    "Actuators and gait"
                } else {
                    "Actuators"
                }
                .into(),
            ),
            Block::Pre(run_report(s, result)),
        ],
        Vec::new(),
    )?;
    page.write(dir)?;
    Ok(())
}

/// `report.html` in a sweep's folder: the command, the figures and `sweep.csv` as a table.
fn sweep_report_page(dir: &std::path::Path) -> anyhow::Result<()> {
    use crate::output::report::{Block, Page};
    let csv = dir.join("sweep.csv");
    let text =
        std::fs::read_to_string(&csv).with_context(|| format!("{}: cannot read", csv.display()))?;
    let page = Page::from_dir(
        dir,
        "jetflex sweep",
        &command_line(),
        Vec::new(),
        vec![
            Block::Heading("Cases".into()),
            Block::Csv {
                name: "sweep.csv".into(),
                text,
            },
        ],
    )?;
    page.write(dir)?;
    Ok(())
}

/// `report.html` in a design's folder: the command, its `report.md`, the convergence figure, the
/// best scene and `convergence.csv` as a table.
pub(crate) fn design_report(dir: &std::path::Path) -> anyhow::Result<()> {
    use crate::output::report::{Block, Page};
    if !dir.join("report.md").is_file() {
        // A shard of a design: `jetflex merge` writes the page with the merged outputs.
        return Ok(());
    }
    let read = |name: &str| {
        let p = dir.join(name);
        std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))
    };
    let page = Page::from_dir(
        dir,
        "jetflex design gait",
        &command_line(),
        vec![Block::Markdown(read("report.md")?)],
        vec![
            Block::Heading("The best design: best.toml".into()),
            Block::Pre(read("best.toml")?),
            Block::Heading("Every generation".into()),
            Block::Csv {
                name: "convergence.csv".into(),
                text: read("convergence.csv")?,
            },
        ],
    )?;
    page.write(dir)?;
    Ok(())
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sweep {
            scenes,
            flow,
            vary,
            set,
            engine,
            segments,
            jobs,
            measured,
            shard,
            resume,
            spread,
            uncertainty,
            out,
        } => {
            let shard = shard
                .as_deref()
                .map(|s| crate::sweep::shard::Shard::parse(s, |k| std::env::var(k).ok()))
                .transpose()?;
            if resume && shard.is_none() {
                return Err(crate::Error::BadArgument {
                    arg: "--resume",
                    message: "goes with --shard K/N (an unsharded sweep always runs every case)"
                        .into(),
                }
                .into());
            }
            if shard.is_some() && measured.is_some() {
                return Err(crate::Error::BadArgument {
                    arg: "--measured",
                    message: "goes with `jetflex merge`, which draws the figure of a sharded sweep"
                        .into(),
                }
                .into());
            }
            if !vary.is_empty() || flow.is_none() {
                return gait_cmd::vary(
                    &scenes,
                    flow,
                    &gait_cmd::VaryArgs {
                        vary: &vary,
                        set: &set,
                        bounds: bounds(spread, uncertainty),
                    },
                    jobs,
                    &out,
                    shard,
                    resume,
                );
            }
            if let Some(b) = bounds(spread, uncertainty) {
                return Err(crate::Error::BadArgument {
                    arg: match b {
                        crate::spread::Bounds::Spread(_) => "--spread",
                        crate::spread::Bounds::Uncertainty => "--uncertainty",
                    },
                    message: "bounds a rig's gait: use it with --vary (a --flow sweep has no gait)"
                        .into(),
                }
                .into());
            }
            let flow = flow.expect("checked above");
            let engines = match engine {
                SweepEngine::Rod => vec![Engine::Rod],
                SweepEngine::Rapier => vec![Engine::Rapier],
                SweepEngine::Both => vec![Engine::Rod, Engine::Rapier],
            };
            crate::sweep::check_segments(&segments, "--segments")?;
            let jobs = crate::sweep::worker_count(jobs, "--jobs")?;
            // `--set` applies to every case, as it does with --vary.
            let scenes = scenes
                .iter()
                .map(|p| Scene::load_with_sets(p, &Overrides::default(), &set))
                .collect::<Result<Vec<_>, _>>()?;
            let measured = match &measured {
                Some(p) => read_measured(p)?,
                None => Vec::new(),
            };
            let segments = crate::sweep::segments_or_own(&scenes, segments);
            let spec = SweepSpec {
                scenes,
                engines,
                segments,
                flows: flow.flows(),
                sets: set.iter().map(SetField::arg).collect(),
            };
            let bar = progress_bar("sweep");
            let started = std::time::Instant::now();
            if let Some(shard) = shard {
                let o =
                    crate::sweep::run_shard(&spec, shard, resume, jobs, &out, &|done, total| {
                        bar.set_length(total as u64);
                        bar.set_position(done as u64);
                    })?;
                bar.finish_and_clear();
                print_shard(shard, o, started, &out);
                return Ok(());
            }
            let rows = crate::sweep::run_to_dir(&spec, jobs, &measured, &out, &|done, total| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            })?;
            bar.finish_and_clear();
            let sustained = rows
                .iter()
                .filter(|r| r.oscillation.sustained.is_yes())
                .count();
            println!(
                "{} cases ({} rows, {} sustained) in {:.2} s on {jobs} thread(s) → {}",
                spec.cases().len(),
                rows.len(),
                sustained,
                started.elapsed().as_secs_f64(),
                out.display()
            );
            sweep_report_page(&out)?;
            Ok(())
        }
        Command::Design {
            what: Some(DesignCommand::Gait(args)),
            ..
        } => design_cmd::gait(args),
        Command::Design {
            what: None,
            target_hz,
            flow,
            out,
        } => {
            let (Some(target_hz), Some(flow)) = (target_hz, flow) else {
                return Err(crate::Error::BadArgument {
                    arg: "--target-hz",
                    message: "`jetflex design` needs --target-hz F and --flow Q (the actuator length for a frequency), or a subcommand: `jetflex design gait SCENE --vary … --budget N --out DIR`".into(),
                }
                .into());
            };
            let d = crate::design::design(target_hz, flow)?;
            let p = &d.params;
            println!("design for {target_hz} Hz at {flow} L/min (rod model, from 1 rad):");
            println!("  length l      {:>12.2} mm", d.length_mm);
            println!("  inertia I     {:>12.4e} kg·m²", p.inertia);
            println!("  stiffness k   {:>12.4e} N·m/rad", p.stiffness);
            println!("  damping c     {:>12.4e} N·m·s/rad", p.damping);
            println!("  channel A     {:>12.4e} m²", p.channel_area);
            println!(
                "  Ψ at {flow} L/min {:>8.2} °",
                p.hysteresis
                    .psi(crate::actuator::lpm_to_m3s(flow))
                    .to_degrees()
            );
            println!(
                "  frequency     {:>12.4} Hz (target {target_hz})",
                d.frequency_hz
            );
            println!("  laws outside 80–140 mm (p = a·l^b, l in mm; RMS of log residual):");
            for (name, law) in crate::design::PARAMETERS.iter().zip(&d.laws.laws) {
                if *name == "Ψ" {
                    let r = crate::actuator::PsiLaw::table_ii_report();
                    println!(
                        "    Ψ: the release law Ψ = φ·θ_s + ψ₀·(l/100 mm)², φ = {:.3}, ψ₀ = {:.2}°, anchored at the nearest model (leave-one-model-out {:.1}° RMS, {:.1}° worst)",
                        r.law.phi,
                        r.law.psi0.to_degrees(),
                        r.rms_deg,
                        r.max_deg
                    );
                    continue;
                }
                match law {
                    Some(l) => println!(
                        "    {name}: b = {:+.3}, a = {:.4e}, residual {:.3}",
                        l.b, l.a, l.rms_log_residual
                    ),
                    None => println!("    {name}: linear (a value is 0)"),
                }
            }
            if d.extrapolated {
                eprintln!(
                    "warning: {:.1} mm is outside the measured 80–140 mm: the parameters are extrapolated with the power laws above",
                    d.length_mm
                );
            }
            if let Some(out) = out {
                crate::output::may_replace_file(&out, "scene", crate::design::is_designed_scene)?;
                crate::output::write_atomic(&out, d.to_scene_toml().as_bytes())?;
                println!(
                    "wrote {} (run it with `jetflex run {}`)",
                    out.display(),
                    out.display()
                );
            }
            Ok(())
        }
        Command::Render {
            scene,
            strobe,
            out,
            tweaks,
        } => {
            let s = tweaks.load(&scene)?;
            let period = crate::strobe::render_strobe(&s, strobe, &out)?;
            println!(
                "{} → {} ({strobe} poses over one period, T = {period:.4} s)",
                scene.display(),
                out.display()
            );
            Ok(())
        }
        Command::Merge { dir, measured } => {
            let measured = match &measured {
                Some(p) => read_measured(p)?,
                None => Vec::new(),
            };
            if crate::design::gait::is_design_dir(&dir) {
                let files = crate::design::gait::outputs::merge(&dir)?;
                println!(
                    "{} → {} files (the best of the design shards)",
                    dir.display(),
                    files.len()
                );
                for f in files {
                    println!("  {}", dir.join(f).display());
                }
                design_report(&dir)?;
                return Ok(());
            }
            let files = crate::sweep::merge_to_dir(&dir, &measured)?;
            println!("{} → {} files", dir.display(), files.len());
            for f in files {
                println!("  {}", f.display());
            }
            sweep_report_page(&dir)?;
            Ok(())
        }
        Command::Snapshot {
            scene,
            at,
            out,
            video,
            export,
            tweaks,
        } => {
            let s = tweaks.load(&scene)?;
            if let Some(v) = &video {
                // Both paths checked before either is written.
                crate::output::check_video_path(v, "--video")?;
            }
            let glb = export.map(|ExportArg::Gltf| {
                out.as_ref()
                    .or(video.as_ref())
                    .expect("clap requires --out or --video")
                    .with_extension("glb")
            });
            if let Some(g) = &glb {
                crate::snapshot::check_gltf_path(g)?;
            }
            if let Some(out) = &out {
                crate::snapshot::snapshot(&s, at, out)?;
                println!("{} at t = {at} s → {}", scene.display(), out.display());
            }
            if let Some(v) = &video {
                let n = crate::snapshot::snapshot_video(&s, at, v)?;
                println!(
                    "{} from 0 to {at} s → {} ({n} frames)",
                    scene.display(),
                    v.display()
                );
            }
            if let Some(glb) = &glb {
                let n = crate::snapshot::snapshot_gltf(&s, at, glb)?;
                println!(
                    "{} from 0 to {at} s → {} ({n} samples)",
                    scene.display(),
                    glb.display()
                );
            }
            Ok(())
        }
        Command::Compare {
            reference,
            new,
            tolerance,
            max_pixels,
            max_mean,
            max_p99,
            diff,
            flip_map,
        } => compare_images(
            &reference,
            &new,
            crate::compare::Bounds {
                tolerance,
                max_pixels,
            },
            crate::compare::FlipBounds { max_mean, max_p99 },
            diff.as_deref(),
            flip_map.as_deref(),
        ),
        Command::Plot { dir } => {
            let files = crate::plot::plot_run_dir(&dir)?;
            println!("{} → {} figures", dir.display(), files.len());
            for f in files {
                println!("  {}", f.display());
            }
            Ok(())
        }
        #[cfg(feature = "view")]
        Command::View {
            scene,
            set,
            until,
            screenshot,
            window_screenshot,
            size,
            record_s,
            record,
            export,
            script,
            trace,
        } => {
            let shot = screenshot.clone().or_else(|| record.clone());
            let stats = crate::view::view(crate::view::ViewOptions {
                scene: scene.clone(),
                sets: set,
                until,
                screenshot,
                window_screenshot,
                size,
                record_s,
                record,
                export_gltf: matches!(export, Some(ExportArg::Gltf)),
                script,
                trace,
            })?;
            println!(
                "view {}: {:.2} s simulated in {:.1} s: ×{:.2} real time while running, {} frames drawn ({:.1} fps){}",
                scene.display(),
                stats.sim_time,
                stats.wall_s,
                stats.real_time_factor,
                stats.frames,
                stats.fps,
                shot.map_or(String::new(), |p| format!(" → {}", p.display()))
            );
            println!(
                "view frame time: {}; egui painted the window in {} of {} passes ({:.1} a second), {} passes brought the view alone",
                stats.breakdown,
                stats.painted,
                stats.passes,
                stats.painted as f64 / stats.wall_s.max(1e-9),
                stats.view_only
            );
            Ok(())
        }
        Command::Check {
            scene,
            set,
            envelope,
        } => {
            let ov = Overrides {
                envelope: envelope.map(Into::into),
                ..Overrides::default()
            };
            let s = Scene::load_with_sets(&scene, &ov, &set)?;
            let env = crate::scene::envelope::envelope(&s);
            println!(
                "{}: ok — {} actuator(s), {} s at dt = {} s",
                scene.display(),
                s.actuators.len(),
                s.sim.duration,
                s.sim.dt
            );
            for (a, e) in s.actuators.iter().zip(&env) {
                let psi_sigma = match a.params.hysteresis.psi_sigma(a.flow) {
                    Some(s) if s > 0.0 => format!(" ± {:.1}°", s.to_degrees()),
                    _ => String::new(),
                };
                println!(
                    "  {:<12} l = {:.0} mm, N = {}, Q = {:.1} L/min, Ψ = {:.1}°{psi_sigma}, rod f₀ = {:.3} Hz; envelope {}{}",
                    a.name,
                    a.params.length * 1e3,
                    a.segments,
                    m3s_to_lpm(a.flow),
                    a.params.hysteresis.psi(a.flow).to_degrees(),
                    a.params.natural_frequency(),
                    e.status.name(),
                    match e.status {
                        crate::actuator::EnvelopeStatus::Inside => format!(", {}", e.range()),
                        _ => format!(": {}; {}", e.note(), e.range()),
                    }
                );
                if let Some(w) = &e.free_wall {
                    println!("  {:<12} {}", "", w.describe());
                }
            }
            for line in crate::scene::describe_terrain(s.ground.as_ref(), &s.terrain) {
                println!("  {line}");
            }
            gait_cmd::print_load(&s);
            if let Some(w) = envelope_warning(&env) {
                eprintln!("{w}");
            }
            Ok(())
        }
        Command::Run {
            scene,
            out,
            segments,
            flow,
            duration,
            engine,
            no_render,
            export,
            export_rate,
            video,
            max_kib,
            spread,
            uncertainty,
            set,
            envelope,
        } => {
            if max_kib == Some(0) {
                return Err(crate::Error::BadArgument {
                    arg: "--max-kib",
                    message: "must be at least 1".into(),
                }
                .into());
            }
            let ov = Overrides {
                segments,
                flow_lpm: flow,
                duration,
                engine: engine.map(Engine::from),
                envelope: envelope.map(Into::into),
                video: video.map(Into::into),
            };
            let s = Scene::load_with_sets(&scene, &ov, &set)?;
            if let Some(w) = envelope_warning(&crate::scene::envelope::envelope(&s)) {
                eprintln!("{w}");
            }
            let out = out.unwrap_or_else(|| default_out_dir(&s));
            let bar = progress_bar("simulate");
            let result = crate::spread::run_to_dir(
                &s,
                &RunOptions {
                    out: out.clone(),
                    render: !no_render,
                    max_kib,
                    gltf: export
                        .map(|ExportArg::Gltf| GltfExport::new(&s, export_rate, "--export-rate"))
                        .transpose()?,
                },
                bounds(spread, uncertainty),
                &mut |p| match p {
                    Progress::Simulating { done, total } => {
                        bar.set_prefix("simulate");
                        bar.set_length(total as u64);
                        bar.set_position(done as u64);
                    }
                    Progress::Rendering { done, total } => {
                        bar.set_prefix("render");
                        bar.set_length(total as u64);
                        bar.set_position(done as u64);
                    }
                    Progress::Encoding(format) => {
                        bar.set_prefix(format);
                        bar.set_message("encoding");
                    }
                },
            )
            .with_context(|| format!("run of {} failed", scene.display()))?;
            bar.finish_and_clear();
            println!(
                "{} → {} ({} engine)",
                scene.display(),
                out.display(),
                s.sim.engine.name()
            );
            print!("{}", run_report(&s, &result));
            run_report_page(&out, &s, &result)?;
            for ext in ["gif", "mp4"] {
                let path = out.join(format!("{}.{ext}", s.name));
                if let Ok(m) = std::fs::metadata(&path) {
                    println!("  {}: {} KiB", path.display(), m.len().div_ceil(1024));
                }
            }
            Ok(())
        }
    }
}

/// `jetflex compare`: prints what changed and the FLIP figures; an error (exit 1) outside the
/// bounds.
fn compare_images(
    reference: &std::path::Path,
    new: &std::path::Path,
    bounds: crate::compare::Bounds,
    flip: crate::compare::FlipBounds,
    diff: Option<&std::path::Path>,
    flip_map: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    flip.check(["--max-mean", "--max-p99"])?;
    let read = crate::compare::read_image;
    let (a, b) = (read(reference)?, read(new)?);
    let c = crate::compare::compare_named(&a, &b, bounds, reference, new)?;
    if let Some(d) = diff {
        crate::output::may_replace_file(d, "PNG", crate::output::png_is_ours)?;
        crate::output::write_png(&crate::compare::diff_image(&b, &c.pixels), d)?;
    }
    if let Some(d) = flip_map {
        crate::output::may_replace_file(d, "PNG", crate::output::png_is_ours)?;
        let rgba = image::DynamicImage::ImageRgb8(c.flip_map.clone()).to_rgba8();
        crate::output::write_png(&rgba, d)?;
    }
    let (ok, summary) = (c.matches(flip), c.summary(flip));
    println!(
        "{} vs {}: {summary}: {}",
        new.display(),
        reference.display(),
        if ok { "ok" } else { "differs" }
    );
    if ok {
        Ok(())
    } else {
        Err(crate::Error::ImagesDiffer {
            reference: reference.to_path_buf(),
            test: new.to_path_buf(),
            summary,
            diff: diff.map(std::path::Path::to_path_buf),
        }
        .into())
    }
}

/// The line a shard prints when it is done.
pub(crate) fn print_shard(
    shard: crate::sweep::shard::Shard,
    o: crate::sweep::shard::ShardOutcome,
    started: std::time::Instant,
    out: &std::path::Path,
) {
    println!(
        "shard {}/{}: {} cases ({} already done, {} run) in {:.2} s → {}",
        shard.k,
        shard.n,
        o.owned,
        o.resumed,
        o.ran,
        started.elapsed().as_secs_f64(),
        out.join("shards").join(shard.file_name()).display()
    );
}
