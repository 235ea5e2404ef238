//! Off-screen rendering of [`Frame`]s into images.
//!
//! This module owns everything graphical: the wgpu instance, adapter, device and queue, the
//! render pipelines and `shaders/scene.wgsl`, the unit meshes (cube, cone, ground quad) drawn
//! with instancing, the [`Camera`] maths, and reading the finished image back from the GPU.
//! It renders headlessly (no window, no surface) on any Vulkan or GL adapter, including
//! Mesa's lavapipe software driver on machines with no GPU.
//!
//! It must not touch physics: it reads only the plain data of [`Frame`], [`ActuatorView`], [`JetView`] and [`Cuboid`] (no Rapier types), so
//! tests can build a [`Frame`] by hand and render it.

mod camera;
mod frame;
mod mesh;
mod renderer;

pub use frame::{ActuatorView, Camera, Cuboid, Frame, JetView};
pub use renderer::{MAX_SIDE, RenderError, RenderSettings, Renderer};
