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
