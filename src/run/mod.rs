//! A whole run: scene → [`Sim`] → trace (every step) and frames (at the scene's fps) →
//! analysis → files. The only place that ties the stages together.

use std::path::{Path, PathBuf};

use glam::{DVec3, Quat, Vec3};
use rayon::prelude::*;

use crate::actuator::m3s_to_lpm;
use crate::analysis::{Oscillation, Signal, analyse, analyse_events};
use crate::error::{Error, Result};
use crate::frame::{self, ActuatorView, Cuboid, Frame};
use crate::jet::Jet;
use crate::output::{
    Mp4Settings, StagedDir, write_atomic, write_gif, write_gif_within, write_mp4, write_mp4_within,
    write_png,
};
use crate::physics::Sim;
use crate::render::{RenderError, Renderer};
use crate::rod::{self, RodSolution};
use crate::scene::Scene;
use crate::scene::{ActuatorSpec, Engine};

pub use crate::analysis::TRANSIENT_FRACTION;

mod memory;

pub use crate::trace::Trace;
pub use memory::{gif_bytes, mp4_bytes, render_images, save, simulate_images};

/// What a run produced, in memory.
#[derive(Debug)]
pub struct RunResult {
    /// The trace of every step.
    pub trace: Trace,
    /// Frames captured at the scene's fps (empty when not rendering).
    pub frames: Vec<Frame>,
    /// Per-actuator analysis, in scene order.
    pub oscillations: Vec<Oscillation>,
    /// For a rig, its gait and motion (`summary.json`'s `rig`).
    pub rig: Option<crate::rig::RigReport>,
}

/// Which frames a simulation captures.
#[derive(Clone, Debug, PartialEq)]
pub enum Capture {
    /// None.
    None,
    /// At the scene's fps, from t = 0.
    Fps,
    /// At these times (s, increasing): the nearest step for Rapier, exact for the rod.
    At(Vec<f64>),
}

/// Simulates `scene` for its duration with the scene's engine. `capture` takes frames at the
/// scene's fps; `progress(done, total)` is called every few hundred steps.
pub fn simulate(
    scene: &Scene,
    capture: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunResult> {
    simulate_with(
        scene,
        if capture {
            &Capture::Fps
        } else {
            &Capture::None
        },
        progress,
    )
}

/// [`simulate`] with a choice of captured frames.
pub fn simulate_with(
    scene: &Scene,
    capture: &Capture,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunResult> {
    let mut frames = Vec::new();
    let mut result = simulate_streaming(scene, capture, progress, &mut |f| {
        frames.push(f);
        Ok(())
    })?;
    result.frames = frames;
    Ok(result)
}

/// [`simulate_with`], each captured frame (with its trail) handed to `on_frame` as soon as it is
/// taken instead of kept in the result (whose `frames` is empty): the Rapier engine's frames
/// can be drawn while the simulation goes on. An error from `on_frame` stops the simulation and
/// is returned.
pub fn simulate_streaming(
    scene: &Scene,
    capture: &Capture,
    progress: &mut dyn FnMut(usize, usize),
    on_frame: &mut dyn FnMut(Frame) -> Result<()>,
) -> Result<RunResult> {
    let times: Vec<f64> = match capture {
        Capture::None => Vec::new(),
        Capture::Fps => frame_steps(scene)
            .map(|k| k as f64 * scene.sim.dt)
            .collect(),
        Capture::At(t) => t.clone(),
    };
    match scene.sim.engine {
        Engine::Rapier => simulate_rapier(scene, &times, progress, on_frame),
        Engine::Rod => {
            let refuse = |message: String| crate::Error::SceneField {
                path: scene.path.clone(),
                field: "sim.engine".into(),
                location: None,
                message,
            };
            if !scene.solids.is_empty() {
                return Err(refuse("the rod engine simulates actuators on fixed bases only, but the scene has [[body]] or [[object]] tables: use engine = \"rapier\"".into()));
            }
            if let Some(a) = scene
                .actuators
                .iter()
                .find(|a| a.model != crate::actuator::Model::Chain)
            {
                return Err(refuse(format!(
                    "the rod engine has only the paper's rigid rod, but actuator `{}` is a beam (model = \"beam\"): use engine = \"rapier\" (--engine rapier)",
                    a.name
                )));
            }
            if let Some(s) = scene.supplies.iter().find(|s| s.is_scheduled()) {
                return Err(refuse(format!(
                    "the rod engine needs constant flows, but supply `{}` follows a schedule: use engine = \"rapier\" or a constant flow_lpm",
                    s.name
                )));
            }
            // Closed form, all at once: its frames (no solids, so no trail) come after.
            let mut result = simulate_rod(scene, &times);
            for f in std::mem::take(&mut result.frames) {
                on_frame(f)?;
            }
            Ok(result)
        }
    }
}

/// Step index of frame `i` at the scene's fps.
fn frame_steps(scene: &Scene) -> impl Iterator<Item = usize> + '_ {
    let steps = scene.sim.steps();
    let steps_per_frame = scene.render.capture_interval() / scene.sim.dt;
    (0..)
        .map(move |i| (i as f64 * steps_per_frame).round() as usize)
        .take_while(move |&k| k <= steps)
}

fn empty_trace(scene: &Scene) -> Trace {
    let (n, steps) = (scene.actuators.len(), scene.sim.steps());
    let m = scene.solids.len();
    Trace {
        names: scene.actuators.iter().map(|a| a.name.clone()).collect(),
        theta: vec![Vec::with_capacity(steps + 1); n],
        side: vec![Vec::with_capacity(steps + 1); n],
        tip: vec![Vec::with_capacity(steps + 1); n],
        t: Vec::with_capacity(steps + 1),
        contact: vec![Vec::new(); n],
        solid_names: scene.solids.iter().map(|s| s.name.clone()).collect(),
        solid_pos: vec![Vec::with_capacity(steps + 1); m],
        solid_rot: vec![Vec::with_capacity(steps + 1); m],
        grounded: vec![Vec::with_capacity(steps + 1); m],
    }
}

fn simulate_rapier(
    scene: &Scene,
    times: &[f64],
    progress: &mut dyn FnMut(usize, usize),
    on_frame: &mut dyn FnMut(Frame) -> Result<()>,
) -> Result<RunResult> {
    /// Steps between progress reports.
    const PROGRESS_EVERY: usize = 500;
    let mut sim = Sim::new(scene);
    let steps = scene.sim.steps();
    sim.record(steps + 1);
    let frame_at: Vec<usize> = times
        .iter()
        .map(|t| (t / scene.sim.dt).round() as usize)
        .collect();
    let mut next_frame = 0;
    let mut k = 0;
    loop {
        while frame_at.get(next_frame) == Some(&k) {
            let mut f = sim.frame();
            f.trail = trail(scene, sim.first_solid_path(), f.time as f64);
            f.marks = sim.marks(&scene.render.overlays);
            on_frame(f)?;
            next_frame += 1;
        }
        if k == steps {
            break;
        }
        // The worlds step on their own until the next frame, progress report or the end.
        let mut stop = ((k / PROGRESS_EVERY + 1) * PROGRESS_EVERY).min(steps);
        if let Some(&f) = frame_at.get(next_frame).filter(|&&f| f > k) {
            stop = stop.min(f);
        }
        sim.advance(stop - k)?;
        k = stop;
        if k % PROGRESS_EVERY == 0 {
            crate::interrupt::check()?;
        }
        progress(k, steps);
    }
    let trace = Trace::from_history(scene, sim.take_history());
    let transient = TRANSIENT_FRACTION * scene.sim.duration;
    let oscillations = trace
        .theta
        .par_iter()
        .map(|y| analyse(Signal { t: &trace.t, y }, transient))
        .collect();
    let rig = scene.is_rig().then(|| crate::rig::report(scene, &trace));
    Ok(RunResult {
        trace,
        frames: Vec::new(),
        oscillations,
        rig,
    })
}

/// The rod engine: each actuator's closed-form solution, sampled every `dt` for the trace and
/// at the fps for frames; the analysis uses the exact crossing times.
fn simulate_rod(scene: &Scene, times: &[f64]) -> RunResult {
    let sols: Vec<RodSolution> = scene
        .actuators
        .iter()
        .map(|a| solve_actuator(scene, a))
        .collect();
    let mut trace = empty_trace(scene);
    let dt = scene.sim.dt;
    for k in 0..=scene.sim.steps() {
        let t = k as f64 * dt;
        trace.t.push(t);
        for (i, (a, sol)) in scene.actuators.iter().zip(&sols).enumerate() {
            let (theta, _, side) = sol.state_at(t);
            trace.theta[i].push(theta);
            trace.side[i].push(side.sign() as i8);
            trace.tip[i].push(rod_tip(a, theta));
        }
    }
    let terrain = frame::terrain_view(scene);
    let frames = times
        .iter()
        .map(|&t| rod_frame(scene, &sols, t, &terrain))
        .collect();
    let transient = TRANSIENT_FRACTION * scene.sim.duration;
    let oscillations = sols
        .iter()
        .map(|s| analyse_events(&s.events, transient))
        .collect();
    let rig = scene.is_rig().then(|| crate::rig::report(scene, &trace));
    RunResult {
        trace,
        frames,
        oscillations,
        rig,
    }
}

/// The jet of actuator `a` at its flow, starting from its initial bend.
fn jet_of(scene: &Scene, a: &ActuatorSpec) -> Jet {
    Jet::new(
        &a.params,
        scene.sim.air_density,
        a.flow,
        a.stall_band,
        a.initial_angle,
    )
}

/// One actuator of a scene through the rod engine, for the scene's duration.
pub fn solve_actuator(scene: &Scene, a: &ActuatorSpec) -> RodSolution {
    let jet = jet_of(scene, a);
    rod::solve(
        &a.params,
        jet.thrust,
        jet.switch.psi(),
        jet.stalled,
        a.initial_angle,
        scene.sim.duration,
    )
}

fn rod_tip(a: &ActuatorSpec, theta: f64) -> DVec3 {
    a.base + a.params.length * (theta.cos() * a.axis + theta.sin() * a.lateral())
}

fn rod_frame(
    scene: &Scene,
    sols: &[RodSolution],
    t: f64,
    terrain: &Option<std::sync::Arc<frame::TerrainView>>,
) -> Frame {
    let mut frame = Frame {
        time: t as f32,
        ground_y: scene.render.plane_y.map(|y| y as f32),
        terrain: terrain.clone(),
        ..Default::default()
    };
    for (a, sol) in scene.actuators.iter().zip(sols) {
        let (theta, _, side) = sol.state_at(t);
        let rotation =
            Quat::from_axis_angle(a.normal.as_vec3(), theta as f32) * frame::actuator_frame(a);
        let l = a.params.length as f32;
        let dir = rotation * Vec3::X;
        let lateral = rotation * Vec3::Y;
        let base = a.base.as_vec3();
        let rod = Cuboid {
            center: base + dir * (0.5 * l),
            rotation,
            half_extents: Vec3::new(0.5 * l, 0.5 * a.thickness as f32, 0.5 * a.width as f32),
        };
        let jet = jet_of(scene, a);
        let (jet, counter_jet) = frame::jet_views(
            a,
            a.flow,
            jet.shares,
            side.sign() as f32,
            base + dir * l,
            dir,
            lateral,
        );
        frame.bases.push(frame::base_cuboid(a));
        frame.actuators.push(ActuatorView {
            segments: vec![rod],
            jet,
            counter_jet,
        });
    }
    frame
}

/// Jet kinetic power of actuator `a` at its flow (W): ½ρq³/A², the kinetic energy flux of air
/// leaving the channel at q/A. This is the power the jets carry, a lower bound on the pneumatic
/// input power.
pub fn jet_power(scene: &Scene, a: &ActuatorSpec) -> f64 {
    0.5 * scene.sim.air_density * a.flow.powi(3) / a.params.channel_area.powi(2)
}

/// `summary.json`: the scene, the engine and each actuator's result, and for a rig its motion.
pub fn summary_json(scene: &Scene, result: &RunResult) -> String {
    let osc = &result.oscillations;
    let envelope = crate::scene::envelope::envelope(scene);
    let actuators: Vec<serde_json::Value> = scene
        .actuators
        .iter()
        .zip(osc)
        .zip(&envelope)
        .map(|((a, o), e)| {
            let jet = jet_of(scene, a);
            serde_json::json!({
                "name": a.name,
                "preset": a.preset.map(|p| p.name()),
                "segments": match scene.sim.engine { Engine::Rapier => a.segments, Engine::Rod => 1 },
                "flow_lpm": m3s_to_lpm(a.flow),
                "frequency_hz": o.frequency_hz,
                "amplitude_deg": o.amplitude_deg,
                "sustained": o.sustained,
                "cycles": o.cycles,
                "psi_deg": a.params.hysteresis.psi(a.flow).to_degrees(),
                "stalled": jet.stalled,
                "thrust_n": jet.thrust,
                "length_m": a.params.length,
                "inertia_kg_m2": a.params.inertia,
                "stiffness_nm_per_rad": a.params.stiffness,
                "damping_nms_per_rad": a.params.damping,
                "rod_natural_frequency_hz": a.params.natural_frequency(),
                "envelope": e,
            })
        })
        .collect();
    let v = serde_json::json!({
        "scene": scene.name,
        "engine": scene.sim.engine.name(),
        // How the chains that can touch nothing were stepped (the others: Rapier's multibody).
        "chain_solver": scene.sim.chain_solver.name(),
        "dt_s": scene.sim.dt,
        "duration_s": scene.sim.duration,
        "playback": scene.render.playback,
        "transient_s": TRANSIENT_FRACTION * scene.sim.duration,
        // The worst of the actuators' envelopes ("inside", "stall", "extrapolated"), the mode
        // the scene ran under, and the largest Ψ extrapolation (degrees).
        "envelope": crate::scene::envelope::worst(&envelope).name(),
        "envelope_mode": scene.sim.envelope.name(),
        "envelope_psi_beyond_deg": crate::scene::envelope::worst_psi_beyond_deg(&envelope),
        "actuators": actuators,
    });
    let mut v = v;
    if scene.sim.engine == Engine::Rapier {
        // What the step was solved with, so that a figure says how it was made.
        let [fixed, moving] = crate::physics::contact_softness(&scene.sim);
        let spring = |c: rapier3d::prelude::SpringCoefficients<f32>| {
            serde_json::json!({
                "frequency_hz": c.natural_frequency,
                "damping_ratio": c.damping_ratio,
            })
        };
        v["solver"] = serde_json::json!({
            "substeps": scene.sim.solver_iterations,
            "pgs_iterations": scene.sim.pgs_iterations,
            "contact": spring(fixed),
            "contact_between_moving_bodies": spring(moving),
        });
    }
    if let Some(rig) = &result.rig {
        v["rig"] = serde_json::to_value(rig).expect("a rig report serialises");
    }
    serde_json::to_string_pretty(&v).expect("a JSON value always serialises") + "\n"
}

/// Options of [`run_to_dir`].
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output directory (replaced if it exists).
    pub out: PathBuf,
    /// Render frames and videos as the scene asks (false: `--no-render`).
    pub render: bool,
    /// Largest video allowed (KiB), each file: a GIF's frame rate, then its size, are lowered
    /// to fit; an MP4's bitrate is.
    pub max_kib: Option<usize>,
    /// Also write `<scene>.glb` (`--export gltf`), sampled as this says.
    pub gltf: Option<GltfExport>,
}

/// `--export gltf`: the run as a binary glTF file, `<scene>.glb`, beside its other outputs
/// ([`crate::render::gltf`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfExport {
    /// Samples of the animation per simulated second, > 0 and at most the step rate (each
    /// sample is taken at the nearest step).
    pub rate: f64,
}

impl GltfExport {
    /// The export of a run of `scene` at `rate` samples per simulated second (`None`: the
    /// frames' capture rate, `render.fps / render.playback`), checked; `arg` names the rate in
    /// the error (`--export-rate`, or a Python argument).
    ///
    /// # Errors
    ///
    /// [`Error::BadArgument`] for a rate that is not above 0, above the step rate 1/`sim.dt`, or
    /// that would sample the run more than 10⁶ times.
    pub fn new(scene: &Scene, rate: Option<f64>, arg: &'static str) -> Result<GltfExport> {
        let rate = rate.unwrap_or(1.0 / scene.render.capture_interval());
        let step_rate = 1.0 / scene.sim.dt;
        if !(rate.is_finite() && rate > 0.0) || rate > step_rate * (1.0 + 1e-9) {
            return Err(Error::BadArgument {
                arg,
                message: format!(
                    "{rate} Hz: give a rate above 0 and at most the step rate, 1/sim.dt = {step_rate} Hz"
                ),
            });
        }
        let samples = scene.sim.duration * rate;
        if samples > 1.0e6 {
            return Err(Error::BadArgument {
                arg,
                message: format!(
                    "{rate} Hz over {} s is {samples:.0} samples, more than the 10⁶ a .glb is allowed: lower the rate",
                    scene.sim.duration
                ),
            });
        }
        Ok(GltfExport { rate })
    }

    /// The times (s) this export samples: every 1/rate from 0 to the scene's duration, each at
    /// its nearest step, no step twice.
    pub fn times(&self, scene: &Scene) -> Vec<f64> {
        let (dt, steps) = (scene.sim.dt, scene.sim.steps());
        let per_sample = 1.0 / (self.rate * dt);
        let mut ks: Vec<usize> = (0..)
            .map(|j| (j as f64 * per_sample).round() as usize)
            .take_while(|&k| k <= steps)
            .collect();
        ks.dedup();
        ks.into_iter().map(|k| k as f64 * dt).collect()
    }
}

/// The `.glb` of `frames` (as captured, in time order) as the scene draws them: each with its
/// camera (following the rig from the first frame, as `run`'s does), the scene's aspect and
/// theme.
pub fn glb_of_frames(scene: &Scene, frames: &[Frame]) -> Result<Vec<u8>> {
    let start = frames.first().map(rig_centre);
    let drawn: Vec<(Frame, crate::frame::Camera)> =
        frames.iter().map(|f| as_drawn(scene, start, f)).collect();
    let look = crate::render::gltf::GltfLook {
        aspect: scene.render.width as f32 / scene.render.height as f32,
        theme: scene.render.theme,
    };
    Ok(crate::render::gltf::glb(&drawn, look, &scene.name)?)
}

/// Simulates `scene` and returns the `.glb` that `run --export gltf` writes for `export`.
pub fn gltf_bytes(scene: &Scene, export: &GltfExport) -> Result<Vec<u8>> {
    let result = simulate_with(scene, &Capture::At(export.times(scene)), &mut |_, _| {})?;
    glb_of_frames(scene, &result.frames)
}

/// `frames` written as `<scene>.glb` into `dir` ([`glb_of_frames`]).
fn write_gltf(scene: &Scene, frames: &[Frame], dir: &Path) -> Result<()> {
    let bytes = glb_of_frames(scene, frames)?;
    write_atomic(&dir.join(format!("{}.glb", scene.name)), &bytes)
}

/// The other members of a rig's spread, run by whoever asks for them ([`crate::spread`] is the
/// orchestrator above this module): called once the output path is known to be replaceable and
/// before the nominal run, its reports' intervals go into the rig report.
pub type OtherMembers<'a> = &'a dyn Fn() -> Result<crate::rig::intervals::Members>;

/// Progress reports of [`run_to_dir`].
pub enum Progress {
    /// Simulated `done` of `total` steps.
    Simulating {
        /// Steps done.
        done: usize,
        /// All steps.
        total: usize,
    },
    /// Rendered `done` of `total` frames.
    Rendering {
        /// Frames done.
        done: usize,
        /// All frames.
        total: usize,
    },
    /// Encoding a video: "gif" or "mp4".
    Encoding(&'static str),
}

/// Runs a scene and writes `summary.json`, `trace.csv`, `frames/` and `<scene>.gif` (or
/// `.mp4`, as `render.video` says) into
/// `opts.out`, all or nothing. The renderer is created first, so a machine without a graphics
/// adapter fails before simulating.
pub fn run_to_dir(
    scene: &Scene,
    opts: &RunOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    run_to_dir_with(scene, opts, None, progress)
}

/// [`run_to_dir`], with the other members of a spread (`others`) folded into the rig report.
pub fn run_to_dir_with(
    scene: &Scene,
    opts: &RunOptions,
    others: Option<OtherMembers<'_>>,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunResult> {
    let want_frames = opts.render && scene.render.frames;
    let want_video = opts.render && scene.render.video.any();
    if want_frames || want_video {
        // Counted, not iterated: an absurd fps must not hang the check.
        scene.check_render_limits(scene.render.frame_count(scene.sim.duration))?;
    }
    let mut renderer = if want_frames || want_video {
        Some(Renderer::new(scene.render.settings())?)
    } else {
        None
    };
    // Refuses an output path jetflex did not write before any work is done.
    let stage = StagedDir::new(&opts.out, &format!("jetflex run {}", scene.path.display()))?;
    let dir = stage.path().to_path_buf();
    let spread = others.map(|run| run()).transpose()?;
    let spread = spread.as_ref();
    let result = match renderer.as_mut() {
        None => {
            let capture = match &opts.gltf {
                Some(g) => Capture::At(g.times(scene)),
                None => Capture::None,
            };
            let mut result = simulate_with(scene, &capture, &mut |done, total| {
                progress(Progress::Simulating { done, total })
            })?;
            let frames = std::mem::take(&mut result.frames);
            if opts.gltf.is_some() {
                write_gltf(scene, &frames, &dir)?;
            }
            write_run_files(scene, result, &dir, spread)?
        }
        Some(r) => {
            let frames_dir = dir.join("frames");
            if want_frames {
                std::fs::create_dir(&frames_dir).map_err(|source| Error::Io {
                    path: frames_dir.clone(),
                    action: "cannot create frames directory",
                    source,
                })?;
            }
            let frames_dir = want_frames.then_some(frames_dir.as_path());
            let export = opts.gltf.as_ref().map(|g| g.times(scene));
            let (result, images, exported) = simulate_and_render(
                scene,
                r,
                frames_dir,
                want_video,
                export.as_deref(),
                &dir,
                spread,
                progress,
            )?;
            if opts.gltf.is_some() {
                write_gltf(scene, &exported, &dir)?;
            }
            if want_video {
                write_videos(scene, &images, &dir, opts.max_kib, &mut |f| {
                    progress(Progress::Encoding(f))
                })?;
            }
            result
        }
    };
    stage.commit()?;
    Ok(result)
}

/// The MP4 settings of `scene`'s video: its fps, bitrate, playback and name.
pub fn mp4_settings(scene: &Scene) -> Mp4Settings {
    Mp4Settings {
        fps: scene.render.fps,
        bitrate_kbps: scene.render.video_bitrate_kbps,
        playback: scene.render.playback,
        name: scene.name.clone(),
    }
}

/// Writes the videos `scene.render.video` asks for, of `images`, into `dir`: `<scene>.gif`
/// and/or `<scene>.mp4`, each within `max_kib` when given (a GIF by lowering its frame rate,
/// then its size; an MP4 by lowering its bitrate). `encoding(format)` is called before each.
pub fn write_videos(
    scene: &Scene,
    images: &[image::RgbaImage],
    dir: &Path,
    max_kib: Option<usize>,
    encoding: &mut dyn FnMut(&'static str),
) -> Result<()> {
    let fps = scene.render.fps;
    if scene.render.video.gif() {
        encoding("gif");
        let gif = dir.join(format!("{}.gif", scene.name));
        match max_kib {
            Some(kib) => drop(write_gif_within(&gif, images, fps, kib * 1024)?),
            None => write_gif(&gif, images, fps)?,
        }
    }
    if scene.render.video.mp4() {
        encoding("mp4");
        let mp4 = dir.join(format!("{}.mp4", scene.name));
        let settings = mp4_settings(scene);
        match max_kib {
            Some(kib) => drop(write_mp4_within(&mp4, images, &settings, kib * 1024)?),
            None => drop(write_mp4(&mp4, images, &settings)?),
        }
    }
    Ok(())
}

/// `summary.json`, `trace.csv` and, for a rig, its plots, into `dir`; a spread's members
/// (other than this run) are folded into the rig report first.
fn write_run_files(
    scene: &Scene,
    mut result: RunResult,
    dir: &Path,
    spread: Option<&crate::rig::intervals::Members>,
) -> Result<RunResult> {
    if let (Some(m), Some(rig)) = (spread, result.rig.as_mut()) {
        rig.spread = Some(m.with_nominal(rig));
    }
    write_result_files(scene, &result, dir)?;
    Ok(result)
}

/// `summary.json`, `trace.csv` and, for a rig, its plots (with the spread the result carries),
/// into `dir`.
fn write_result_files(scene: &Scene, result: &RunResult, dir: &Path) -> Result<()> {
    write_atomic(
        &dir.join("summary.json"),
        summary_json(scene, result).as_bytes(),
    )?;
    write_atomic(&dir.join("trace.csv"), result.trace.to_csv().as_bytes())?;
    if scene.is_rig() {
        let spread = result.rig.as_ref().and_then(|r| r.spread.as_ref());
        write_rig_plots(scene, &result.trace, spread, dir)?;
    }
    Ok(())
}

/// Frames the simulation may run ahead of the renderer: enough to keep both busy, few enough
/// to keep memory flat.
const FRAME_QUEUE: usize = 8;

/// Frames the PNG writer may hold at once: enough to ride out a slow write, few enough to
/// keep memory flat (a 640x480 frame is 1.2 MB).
const PNG_QUEUE: usize = 4;

/// Simulates `scene`, rendering its frames on a second thread as they are captured (through a
/// bounded channel, so the simulation runs at most [`FRAME_QUEUE`] frames ahead), and writes
/// the run's files into `dir` while the last frames render; returns the result and, when
/// `keep`, the images in order (for the videos). PNGs go into `frames_dir` as in
/// [`render_frames`]. Each image depends only on its frame, so the bytes are the same whatever
/// the timing. A failure of the renderer stops the simulation and is the one returned.
fn simulate_and_render(
    scene: &Scene,
    renderer: &mut Renderer,
    frames_dir: Option<&Path>,
    keep: bool,
    export: Option<&[f64]>,
    dir: &Path,
    spread: Option<&crate::rig::intervals::Members>,
    progress: &mut dyn FnMut(Progress),
) -> Result<(RunResult, Vec<image::RgbaImage>, Vec<Frame>)> {
    let total = frame_steps(scene).count();
    // The frames to render and those to export (at their steps), taken in one pass: a frame
    // both need is captured once.
    let mut wanted: Vec<(usize, bool, bool)> =
        frame_steps(scene).map(|k| (k, true, false)).collect();
    for t in export.unwrap_or_default() {
        wanted.push(((t / scene.sim.dt).round() as usize, false, true));
    }
    wanted.sort_by_key(|w| w.0);
    let mut plan: Vec<(usize, bool, bool)> = Vec::with_capacity(wanted.len());
    for (k, render, exported) in wanted {
        match plan.last_mut() {
            Some(last) if last.0 == k => {
                last.1 |= render;
                last.2 |= exported;
            }
            _ => plan.push((k, render, exported)),
        }
    }
    let capture = Capture::At(plan.iter().map(|p| p.0 as f64 * scene.sim.dt).collect());
    let mut exported = Vec::new();
    let mut next = 0;
    let (result, images) = std::thread::scope(|s| {
        let (frame_tx, frame_rx) = std::sync::mpsc::sync_channel::<Frame>(FRAME_QUEUE);
        let (done_tx, done_rx) = std::sync::mpsc::channel::<usize>();
        let render = s.spawn(move || {
            render_frames(scene, frame_rx, renderer, frames_dir, keep, &mut |done| {
                let _ = done_tx.send(done);
            })
        });
        let simulated = simulate_streaming(
            scene,
            &capture,
            &mut |done, total| progress(Progress::Simulating { done, total }),
            // The renderer hung up: it failed, and its error (below) is the one reported.
            &mut |f| {
                let (_, render, export) = plan[next];
                next += 1;
                if export {
                    exported.push(f.clone());
                }
                if !render {
                    return Ok(());
                }
                frame_tx.send(f).map_err(|_| {
                    Error::Render(RenderError::Gpu {
                        action: "rendering the frames".into(),
                        message: "the renderer stopped".into(),
                    })
                })
            },
        )
        .and_then(|result| write_run_files(scene, result, dir, spread));
        drop(frame_tx);
        for done in done_rx {
            progress(Progress::Rendering { done, total });
        }
        let rendered = render
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        match (simulated, rendered) {
            (_, Err(e)) | (Err(e), Ok(_)) => Err(e),
            (Ok(result), Ok(images)) => Ok((result, images)),
        }
    })?;
    Ok((result, images, exported))
}

/// Renders `frames` in order and returns the images when `keep` (for the videos); `done(k)` after
/// the k-th. With `frames_dir`, each frame is also encoded and written there as a PNG on a
/// second thread while the next ones render, through a bounded channel; each PNG depends only
/// on its own image, so the bytes are the same whatever the timing.
fn render_frames(
    scene: &Scene,
    frames: impl IntoIterator<Item = Frame>,
    renderer: &mut Renderer,
    frames_dir: Option<&Path>,
    keep: bool,
    done: &mut dyn FnMut(usize),
) -> Result<Vec<image::RgbaImage>> {
    let mut images = Vec::new();
    let mut start = None;
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<(usize, image::RgbaImage)>(PNG_QUEUE);
        let writer = frames_dir.map(|dir| {
            s.spawn(move || -> Result<()> {
                for (k, img) in rx {
                    write_png(&img, &dir.join(frame_name(k)))?;
                }
                Ok(())
            })
        });
        let rendered = (|| -> Result<()> {
            for (k, f) in frames.into_iter().enumerate() {
                crate::interrupt::check()?;
                let start = *start.get_or_insert_with(|| rig_centre(&f));
                let (f, camera) = as_drawn(scene, Some(start), &f);
                let mut img = Some(renderer.render(&f, &camera)?);
                if writer.is_some() {
                    let png = if keep { img.clone() } else { img.take() };
                    let png = png.expect("the frame was just rendered");
                    if tx.send((k, png)).is_err() {
                        // The writer stopped on an error, returned below.
                        return Ok(());
                    }
                }
                if let Some(img) = img.filter(|_| keep) {
                    images.push(img);
                }
                done(k + 1);
            }
            Ok(())
        })();
        drop(tx);
        let written = writer.map_or(Ok(()), |w| {
            w.join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        });
        rendered.and(written)
    })?;
    Ok(images)
}

/// A captured frame (its trail and marks came with it) as the scene draws it: with its overlay
/// (and the force arrows' legend when a force overlay is on), and the
/// camera (moved with the rig since `start`, the first frame's [`rig_centre`], when the camera
/// follows).
pub(crate) fn as_drawn(
    scene: &Scene,
    start: Option<Vec3>,
    f: &Frame,
) -> (Frame, crate::frame::Camera) {
    let camera = match (scene.render.follow, start) {
        (true, Some(c0)) => follow(&scene.render.camera, rig_centre(f) - c0),
        _ => scene.render.camera,
    };
    let mut f = f.clone();
    if scene.render.overlay {
        f.overlay = overlay_lines(scene, f.time);
    }
    if scene.sim.engine == Engine::Rapier && scene.render.overlays.iter().any(|o| o.draws_forces())
    {
        f.overlay.push(crate::physics::force_legend(
            scene.render.overlay_m_per_newton,
        ));
    }
    (f, camera)
}

/// What the camera follows: the first solid's centre (bodies come first), else the mean centre
/// of all actuator segments (m).
pub(crate) fn rig_centre(f: &Frame) -> Vec3 {
    match f.solids.first() {
        Some(s) => s.center,
        None => actuators_centre(f),
    }
}

/// Path of the first solid's centre over the last `render.trail_s` seconds up to `t`, about 200
/// points, oldest first, from `path`, its centre recorded at every step (sample k at k·dt);
/// empty without a trail or a solid.
pub(crate) fn trail(scene: &Scene, path: &[DVec3], t: f64) -> Vec<Vec3> {
    if scene.render.trail_s <= 0.0 || path.is_empty() {
        return Vec::new();
    }
    let dt = scene.sim.dt;
    // How many samples, from the first, have a time k·dt (as the trace's) satisfying `pred`.
    let count = |pred: &dyn Fn(f64) -> bool| {
        let (mut lo, mut hi) = (0, path.len());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if pred(dt * mid as f64) {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let lo = count(&|s| s < t - scene.render.trail_s);
    let hi = count(&|s| s <= t + 0.5 * dt);
    if hi <= lo + 1 {
        return Vec::new();
    }
    let stride = ((hi - lo) / 200).max(1);
    let mut pts: Vec<Vec3> = (lo..hi)
        .step_by(stride)
        .map(|k| path[k].as_vec3())
        .collect();
    pts.push(path[hi - 1].as_vec3());
    pts
}

/// `gait.png/.svg` (contacts over the last second, or the last half of a shorter run) and
/// `trajectory.png/.svg` (top view of every solid's path).
fn write_rig_plots(
    scene: &Scene,
    trace: &Trace,
    spread: Option<&crate::rig::intervals::Spread>,
    dir: &Path,
) -> Result<()> {
    use crate::plot::{GaitDiagram, Trajectory, save};
    let end = trace.t.last().copied().unwrap_or(0.0);
    let window = ((end - 1.0).max(0.5 * end), end);
    let gait = GaitDiagram {
        rows: scene
            .actuators
            .iter()
            .enumerate()
            .map(|(i, a)| {
                (
                    a.name.clone(),
                    // Stance bouts with contact chatter merged, as the gait numbers count them.
                    crate::gait::stance::bouts(
                        &trace.t,
                        &trace.contact[i],
                        window,
                        crate::gait::STANCE_GAP_S,
                    ),
                )
            })
            .collect(),
        window,
        // With a spread, each leg's duty factor over the members.
        notes: spread.map_or_else(Vec::new, |sp| {
            sp.actuators
                .iter()
                .map(|a| {
                    a.duty_factor.map_or_else(String::new, |[m, lo, hi]| {
                        format!(
                            "duty {m:.2} [{lo:.2}, {hi:.2}] over {} runs",
                            sp.members.len()
                        )
                    })
                })
                .collect()
        }),
    };
    save(&gait, dir, "gait")?;
    let traj = Trajectory {
        paths: trace
            .solid_names
            .iter()
            .zip(&trace.solid_pos)
            .map(|(n, p)| {
                let stride = (p.len() / 2000).max(1);
                (
                    n.clone(),
                    p.iter()
                        .step_by(stride)
                        .map(|q| (q.x * 1e3, q.z * 1e3))
                        .collect(),
                )
            })
            .collect(),
    };
    save(&traj, dir, "trajectory")
}

/// Mean centre of all actuator segments in a frame (m).
fn actuators_centre(f: &Frame) -> Vec3 {
    let (sum, n) = f
        .actuators
        .iter()
        .flat_map(|a| &a.segments)
        .fold((Vec3::ZERO, 0), |(s, n), c| (s + c.center, n + 1));
    if n == 0 { Vec3::ZERO } else { sum / n as f32 }
}

/// The camera moved by `shift` (eye and target together).
pub(crate) fn follow(camera: &crate::frame::Camera, shift: Vec3) -> crate::frame::Camera {
    crate::frame::Camera {
        position: camera.position + shift,
        target: camera.target + shift,
        ..*camera
    }
}

/// The overlay text: simulated time and the flow (the first actuator's, or the total).
fn overlay_lines(scene: &Scene, t: f32) -> Vec<String> {
    let flows: Vec<f64> = scene.actuators.iter().map(|a| m3s_to_lpm(a.flow)).collect();
    overlay_text(&flows, t, scene.render.playback)
}

/// The overlay's lines for these flows (L/min) at time `t`: the time (with the playback factor,
/// `×0.1`, when it is not 1) and the flow (the one actuator's, or the total).
pub(crate) fn overlay_text(flows: &[f64], t: f32, playback: f64) -> Vec<String> {
    let q = if flows.len() == 1 {
        format!("Q = {:.1} L/min", flows[0])
    } else {
        format!("Q = {:.1} L/min total", flows.iter().sum::<f64>())
    };
    let time = if playback == 1.0 {
        format!("t = {t:.2} s")
    } else {
        format!("t = {t:.2} s  ×{playback}")
    };
    vec![time, q]
}

/// `frame_00042.png`.
pub fn frame_name(k: usize) -> String {
    format!("frame_{k:05}.png")
}

/// The default output directory for a scene: `out/<scene>`.
pub fn default_out_dir(scene: &Scene) -> PathBuf {
    Path::new("out").join(&scene.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trail_is_the_path_over_its_last_seconds() {
        // Against a scan of every sample: those at k·dt in [t − trail_s, t + dt/2], at most
        // about 200 of them, oldest first, the newest always last.
        let scene = &scene_for_trail();
        let dt = scene.sim.dt;
        let pts: Vec<DVec3> = (0..3000)
            .map(|k| DVec3::new(k as f64 * 1e-4, 0.0, (k as f64 * 0.01).sin()))
            .collect();
        for (n, t) in [(3000, 2999.0 * dt), (1200, 1199.0 * dt), (2, dt), (1, 0.0)] {
            let t = t as f32 as f64; // a frame's time
            let got = trail(scene, &pts[..n], t);
            let inside: Vec<usize> = (0..n)
                .filter(|&k| {
                    let s = dt * k as f64;
                    s >= t - scene.render.trail_s && s <= t + 0.5 * dt
                })
                .collect();
            if inside.len() < 2 {
                assert!(got.is_empty(), "n = {n}");
                continue;
            }
            let stride = (inside.len() / 200).max(1);
            let mut want: Vec<Vec3> = inside
                .iter()
                .step_by(stride)
                .map(|&k| pts[k].as_vec3())
                .collect();
            want.push(pts[*inside.last().unwrap()].as_vec3());
            assert_eq!(got, want, "n = {n}");
        }
        let mut off = scene.clone();
        off.render.trail_s = 0.0;
        assert!(trail(&off, &pts, 0.2).is_empty());
        assert!(trail(scene, &[], 0.2).is_empty());
    }

    #[test]
    fn playback_captures_a_frame_every_playback_over_fps_simulated_seconds() {
        // 0.5 s at fps 20: 11 frames 50 ms apart at playback 1, 101 frames 5 ms apart at 0.1
        // (the GIF still plays them at 20 fps: ten times slower).
        for (playback, n, every_ms) in [(1.0, 11, 50), (0.1, 101, 5)] {
            let src = format!(
                "[sim]\ndt = 0.0005\nduration = 0.5\n[render]\nfps = 20\nplayback = {playback:?}\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\n"
            );
            let scene = Scene::parse(
                Path::new("p.toml"),
                &src,
                &crate::scene::Overrides::default(),
            )
            .expect("valid scene");
            let steps: Vec<usize> = frame_steps(&scene).collect();
            assert_eq!(steps.len(), n, "playback {playback}");
            assert_eq!(scene.render.frame_count(0.5), n);
            for (i, k) in steps.iter().enumerate() {
                assert_eq!(*k, i * every_ms * 2, "playback {playback}, frame {i}");
            }
            let lines = overlay_lines(&scene, 0.25);
            assert_eq!(lines[0].contains("×0.1"), playback != 1.0, "{lines:?}");
        }
        let bad = "[render]\nplayback = 0\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\n";
        let e = Scene::parse(
            Path::new("p.toml"),
            bad,
            &crate::scene::Overrides::default(),
        )
        .expect_err("playback 0");
        assert!(e.to_string().contains("render.playback"), "{e}");
    }

    /// A scene with a 1 s trail at dt = 1 ms (only `render.trail_s` and `sim.dt` matter here).
    fn scene_for_trail() -> Scene {
        let src = "[sim]\ndt = 0.001\n[render]\ntrail_s = 1.0\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\n";
        Scene::parse(
            Path::new("t.toml"),
            src,
            &crate::scene::Overrides::default(),
        )
        .expect("valid scene")
    }
}
