//! Off-screen rendering of [`Frame`]s into images.
//!
//! This module owns everything graphical: the wgpu instance, adapter, device and queue, the
//! render pipelines and `shaders/scene.wgsl`, the meshes built on the CPU every frame (each
//! actuator as one smooth swept body, boxes for the bases, boxes, capsules and spheres for free
//! bodies and loose objects, translucent jet plumes, the ground and a fading trail on it), the
//! static terrain (built and uploaded once per run, see `terrain`),
//! the shadow map, the [`Camera`] maths and presets, reading the finished image back from the
//! GPU and drawing the physics marks and the overlay text on it (on the CPU, see `marks`). It renders headlessly (no window, no surface) on
//! any Vulkan or GL adapter, including Mesa's lavapipe software driver on machines with no
//! GPU.
//!
//! It must not touch physics: it reads only the plain data of [`crate::frame`] ([`Frame`],
//! [`ActuatorView`], [`JetView`], [`Cuboid`], [`SolidView`], [`Camera`]; re-exported here), so
//! tests can build a [`Frame`] by hand and render it.

mod camera;
mod error;
pub mod gltf;
mod gpu;
mod look;
mod marks;
mod mesh;
mod overlay;
mod pipelines;
mod readback;
mod renderer;
mod runtime_dir;
mod scene_mesh;
mod settings;
mod shadow;
mod split;
mod terrain;
#[cfg(test)]
mod tests;

pub use crate::frame::{
    ActuatorView, Camera, Cuboid, Frame, JetView, Projection, SolidRole, SolidShape, SolidView,
    TerrainKind, TerrainPiece, TerrainView,
};
pub use camera::CameraPreset;
pub use error::RenderError;
pub use look::Theme;
pub(crate) use pipelines::{composite_bind_group_layout, composite_shader};
pub use renderer::{RenderTiming, Renderer};
pub use settings::{MAX_SIDE, RenderSettings};
