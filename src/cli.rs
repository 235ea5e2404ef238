//! The command line: clap definitions and the subcommands, which call the library and print.
//! `main.rs` only maps the result to an exit code.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use crate::actuator::m3s_to_lpm;
use crate::run::{Progress, RunOptions, default_out_dir, run_to_dir};
use crate::scene::{Engine, Overrides, Scene};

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
    /// Simulate a scene; write summary.json, trace.csv, PNG frames and a GIF.
    Run {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output directory [default: out/<scene>]; replaced if it exists.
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
        /// Skip frames and GIF (no graphics adapter needed).
        #[arg(long)]
        no_render: bool,
    },
    /// Validate a scene file and print what it describes.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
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

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Check { scene } => {
            let s = Scene::load(&scene, &Overrides::default())?;
            println!(
                "{}: ok — {} actuator(s), {} s at dt = {} s",
                scene.display(),
                s.actuators.len(),
                s.sim.duration,
                s.sim.dt
            );
            for a in &s.actuators {
                println!(
                    "  {:<12} l = {:.0} mm, N = {}, Q = {:.1} L/min, Ψ = {:.1}°, rod f₀ = {:.3} Hz",
                    a.name,
                    a.params.length * 1e3,
                    a.segments,
                    m3s_to_lpm(a.flow),
                    a.params.hysteresis.psi(a.flow).to_degrees(),
                    a.params.natural_frequency()
                );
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
        } => {
            let ov = Overrides {
                segments,
                flow_lpm: flow,
                duration,
                engine: engine.map(Engine::from),
            };
            let s = Scene::load(&scene, &ov)?;
            let out = out.unwrap_or_else(|| default_out_dir(&s));
            let bar = ProgressBar::new(1);
            bar.set_style(
                ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} {msg}")
                    .expect("the template is valid")
                    .progress_chars("=> "),
            );
            let result = run_to_dir(
                &s,
                &RunOptions {
                    out: out.clone(),
                    render: !no_render,
                },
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
                    Progress::Encoding => {
                        bar.set_prefix("gif");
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
            println!(
                "  {:<12} {:>4} {:>9} {:>12} {:>13} {:>9}",
                "actuator", "N", "Q L/min", "f (Hz)", "amplitude °", "sustained"
            );
            for (a, o) in s.actuators.iter().zip(&result.oscillations) {
                let f = o
                    .frequency_hz
                    .map_or_else(|| "—".to_string(), |f| format!("{f:.3}"));
                println!(
                    "  {:<12} {:>4} {:>9.1} {:>12} {:>13.1} {:>9}",
                    a.name,
                    match s.sim.engine {
                        Engine::Rapier => a.segments,
                        Engine::Rod => 1,
                    },
                    m3s_to_lpm(a.flow),
                    f,
                    o.amplitude_deg,
                    if o.sustained { "yes" } else { "no" }
                );
            }
            Ok(())
        }
    }
}
