//! `jetflex view SCENE`: a live window on the same loop as `run`. The simulation runs on its
//! own thread (`stepper`) on a fixed time step toward a real-time target (slowing down, never
//! skipping physics, when the machine cannot keep up), and publishes the frame `run` would
//! capture at its current step; the window (`app`) draws that `Frame` with the project's
//! [`crate::render::Renderer`], shows it beside an egui panel (`panel`: flow sliders, the
//! scene, strip charts, a rig's footfalls), and passes the user's controls back. The window
//! reads the simulation's output and writes nothing into physics but the controls (flows,
//! pause, reset) the stepper applies. The scene file is watched (`reload`): saving it reloads
//! the scene, a bad edit shows its error and keeps the last good scene running.
//!
//! Built with the `view` feature (on by default).

mod app;
mod drawer;
mod input;
pub mod live;
mod panel;
mod reload;
mod rewind;
pub mod sandbox;
mod script;
mod shell;
mod stepper;
mod timing;

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::scene::SetField;

pub use input::Orbit;
pub use live::{FlowControl, FlowTarget, Live};
pub use timing::Breakdown;

/// What `jetflex view` was asked to do.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// The scene file.
    pub scene: PathBuf,
    /// `--set` overrides (applied again on every reload).
    pub sets: Vec<SetField>,
    /// Scripted mode: run to this simulated time without pausing, then save the view and exit.
    pub until: Option<f64>,
    /// Scripted mode: where the view is saved at `until` (PNG).
    pub screenshot: Option<PathBuf>,
    /// Scripted mode: where the whole window, panel included, is saved at `until` (PNG).
    pub window_screenshot: Option<PathBuf>,
    /// Size of the 3D view (px); default the scene's `render.width` × `render.height`.
    pub size: Option<(u32, u32)>,
    /// Seconds of simulated time a recording (G) takes.
    pub record_s: f64,
    /// Scripted mode: record the run from its start to `until` into this file, a GIF or an
    /// MP4 as its name ends.
    pub record: Option<PathBuf>,
    /// Also write each recording as a binary glTF beside its video (`--export gltf`): the same
    /// name ending in `.glb`.
    pub export_gltf: bool,
    /// Scripted mode: input events played into the window at simulated times
    /// (the format is in the manual's Live window page, "Scripted").
    pub script: Option<PathBuf>,
    /// Scripted mode: where the session's trace (`run`'s `trace.csv` columns) goes at `until`.
    pub trace: Option<PathBuf>,
}

/// What a view session did, printed when it ends.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ViewStats {
    /// Simulated time reached (s).
    pub sim_time: f64,
    /// Wall time the window was open (s).
    pub wall_s: f64,
    /// Simulated seconds per wall second while running (not paused).
    pub real_time_factor: f64,
    /// Frames the window drew (3D views rendered).
    pub frames: usize,
    /// Frames per second drawn.
    pub fps: f64,
    /// Where a frame's time went, averaged over the session.
    pub breakdown: Breakdown,
    /// Window passes run, and those in which egui painted the window (the panel is painted on
    /// input and otherwise at most ten times a second; the 3D view is copied in whenever the
    /// drawer has a new one).
    pub passes: usize,
    /// Of [`Self::passes`], those in which egui painted the window.
    pub painted: usize,
    /// Of [`Self::passes`], those that only brought a new 3D view into the window (no UI laid
    /// out, nothing painted).
    pub view_only: usize,
}

/// Opens the window and runs until it is closed (or, scripted, until `until`).
pub fn view(opts: ViewOptions) -> Result<ViewStats> {
    let has = |k: &str| std::env::var_os(k).is_some_and(|v| !v.is_empty());
    if !has("DISPLAY") && !has("WAYLAND_DISPLAY") {
        return Err(Error::Window {
            message: "no display (DISPLAY and WAYLAND_DISPLAY are unset)".into(),
        });
    }
    if let Some(t) = opts.until {
        if !(t.is_finite() && (0.0..=crate::snapshot::MAX_AT).contains(&t)) {
            return Err(Error::BadArgument {
                arg: "--until",
                message: format!(
                    "must be a time between 0 and {} s (got {t})",
                    crate::snapshot::MAX_AT
                ),
            });
        }
    }
    if opts.window_screenshot.is_some() && opts.until.is_none() {
        return Err(Error::BadArgument {
            arg: "--window-screenshot",
            message: "goes with --until T: the window is saved once the run reaches T".into(),
        });
    }
    if let Some(p) = &opts.window_screenshot {
        crate::output::may_replace_file(p, "PNG", crate::output::png_is_ours)?;
    }
    if opts.screenshot.is_some() && opts.until.is_none() {
        return Err(Error::BadArgument {
            arg: "--screenshot",
            message: "goes with --until T: the view is saved once the run reaches T".into(),
        });
    }
    if let Some(p) = &opts.screenshot {
        crate::output::may_replace_file(p, "PNG", crate::output::png_is_ours)?;
    }
    if !(opts.record_s.is_finite() && opts.record_s > 0.0 && opts.record_s <= 600.0) {
        return Err(Error::BadArgument {
            arg: "--record-s",
            message: format!("must be between 0 and 600 s (got {})", opts.record_s),
        });
    }
    if let Some(p) = &opts.record {
        if !opts.until.is_some_and(|t| t > 0.0) {
            return Err(Error::BadArgument {
                arg: "--record",
                message: "goes with --until T (T > 0): the run is recorded from its start to T"
                    .into(),
            });
        }
        crate::output::check_video_path(p, "--record")?;
        if opts.export_gltf {
            crate::snapshot::check_gltf_path(&p.with_extension("glb"))?;
        }
    }
    if let Some(p) = &opts.trace {
        if opts.until.is_none() {
            return Err(Error::BadArgument {
                arg: "--trace",
                message: "goes with --until T: the trace is written once the run reaches T".into(),
            });
        }
        sandbox::check_trace_path(p)?;
    }
    // A bad script is an error before any window opens; its events go to the window.
    let events = match &opts.script {
        Some(p) => script::load(p)?,
        None => Vec::new(),
    };
    // The scene first: a bad one is an error before any window opens.
    let live = Live::load(&opts.scene, &opts.sets)?;
    app::run(opts, live, events)
}
