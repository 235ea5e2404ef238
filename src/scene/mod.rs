//! Scene files: the TOML format as written ([`SceneFile`]), and the validated scene in SI units
//! ([`Scene`]). Parse, then validate, then build: unit conversion happens once, here.
//!
//! Owns the file format and its checks; knows nothing of Rapier or wgpu.

mod actuator;
pub mod envelope;
mod file;
mod locate;
mod overlap;
mod render;
mod set;
mod solid;
mod supply;
mod terrain;
mod validate;

pub use envelope::{ActuatorEnvelope, EnvelopeMode};
pub use file::{
    ActuatorFile, CameraFile, GroundFile, HeightfieldFile, ObstacleFile, RenderFile, RoughFile,
    SceneFile, SimFile, SolidFile, StairsFile, SupplyFile,
};
pub(crate) use overlap::recheck as recheck_start;
pub use render::{DEFAULT_OVERLAY_MM_PER_NEWTON, Overlay, RenderSpec, VideoFormat};
pub use set::{SetField, apply as apply_sets};
pub use solid::{Role, Shape, SolidSpec};
pub use supply::{Feed, SupplySpec};
pub(crate) use terrain::rotate_contents;
pub use terrain::{
    GroundSpec, MAX_OBSTACLES, MAX_SLOPE_DEG, MAX_STEPS, describe as describe_terrain,
};
pub use validate::{
    ActuatorSpec, ChainSolver, Engine, MAX_COORDINATE_MM, MAX_SEGMENTS, Overrides, Scene,
    SimParams, limits,
};
