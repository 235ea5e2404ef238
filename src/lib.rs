//! jetflex: pneumatic self-excited (jet-switching) soft actuators, simulated in Rapier and
//! rendered headlessly with wgpu.
//!
//! The physics is the paper's (Tani et al., "Pneumatic soft actuator using self-excitation based
//! on automatic-jet-switching-structure"): a rod with inertia I, torsional spring k and damper c,
//! driven by a jet torque ±F·l, F = ρQ²/A, whose sign flips with hysteresis at ±Ψ. jetflex
//! models the rod as a calibrated chain of N rigid segments (see [`actuator`]).
//!
//! Data flows one way, with plain data between stages:
//! ```text
//! scenes/x.toml ─► scene::SceneFile (serde, as written) ─► scene::Scene (validated, SI)
//!   ─► physics::Sim::new(&scene) ─► loop { apply jet thrust; step; jet switch update }
//!        ├─► run::Trace (every step) ─► analysis::analyse ─► summary.json, trace.csv
//!        │     └─► gait (stance bouts, regime) ─► rig::report ─► summary.json `rig`, sweep.csv
//!        └─► render::Frame (at fps) ─► render::Renderer::render ─► PNG frames, GIF
//! ```
//!
//! # Example
//!
//! Load a bundled scene, cut it to 0.5 s of simulated time, simulate it without rendering (no
//! graphics adapter needed) and read the trace and the analysis, as `jetflex run --no-render`
//! does before it writes `summary.json` and `trace.csv`:
//!
//! ```
//! use jetflex::scene::{Overrides, Scene};
//!
//! let shorter = Overrides { duration: Some(0.5), ..Overrides::default() };
//! let scene = Scene::load("scenes/model_d.toml".as_ref(), &shorter)?;
//! let run = jetflex::run::simulate(&scene, false, &mut |_done, _total| {})?;
//!
//! // One sample per 1 ms step and the start, and no frames (none were asked for).
//! assert_eq!(run.trace.t.len(), 501);
//! assert!(run.frames.is_empty());
//! // Model D at 60 L/min oscillates at about 2.7 Hz: within 0.5 s its jet has switched sides.
//! let side = &run.trace.side[0];
//! assert!(side.contains(&1) && side.contains(&-1));
//! // But 0.5 s is too short to measure its frequency: the analysis discards the first half as
//! // transient and needs two upward zero crossings after it (the scene's own 10 s measure it).
//! let model_d = &run.oscillations[0];
//! assert_eq!(model_d.frequency_hz, None);
//! println!("amplitude {:.1}° after the transient", model_d.amplitude_deg);
//! # Ok::<(), jetflex::Error>(())
//! ```
//!
//! [`scene::Scene::with_overrides`] applies the same overrides to a scene already loaded, and
//! [`scene::Scene::load_with_sets`] takes `--set FIELD=VALUE` overrides too. The [`render`]
//! module draws a [`frame::Frame`] taken from a simulation ([`run::simulate`] with `capture`
//! true takes them at the scene's fps); the README's "Using the library" shows it.
#![warn(missing_docs)]

pub mod actuator;
pub mod analysis;
pub mod cli;
pub mod compare;
pub mod design;
pub mod error;
pub mod frame;
pub mod gait;
pub mod interrupt;
pub mod jet;
pub mod output;
pub mod physics;
pub mod plot;
pub mod render;
pub mod rig;
pub mod rod;
pub mod run;
pub mod scene;
pub mod snapshot;
pub mod spread;
pub mod strobe;
pub mod sweep;
pub mod terrain;
pub mod trace;
#[cfg(feature = "view")]
pub mod view;

pub use error::{Error, Result};
