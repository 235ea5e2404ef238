//! The plain data the renderer reads: poses, sizes and jet states at one instant.
//!
//! A [`Frame`] carries no Rapier types and no references into the simulation, so golden tests
//! can build one by hand and render it without any physics.

use glam::{Quat, Vec3};

/// An oriented box: a segment, a base, a body. Metres, world frame (Y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    /// Centre of the box (m).
    pub center: Vec3,
    /// Orientation of the box's local axes in the world.
    pub rotation: Quat,
    /// Half side lengths along the box's local x, y, z (m).
    pub half_extents: Vec3,
}

/// The visible jet at an actuator's tip: where the air leaves and which way it blows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JetView {
    /// Where the jet leaves the actuator: the tip, offset to the active channel's side (m).
    pub origin: Vec3,
    /// Unit vector along which the air blows (opposite to the thrust on the actuator).
    pub direction: Vec3,
    /// Drawn length of the jet cone (m).
    pub length: f32,
    /// Drawn radius of the cone's open end (m).
    pub radius: f32,
}

/// One actuator at one instant: its segments, base to tip, and its jet.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorView {
    /// The rigid segments, from the base to the tip.
    pub segments: Vec<Cuboid>,
    /// The jet, or `None` when no air flows.
    pub jet: Option<JetView>,
}

/// Everything drawn in one image.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Frame {
    /// Simulated time of this frame (s).
    pub time: f32,
    /// Fixed bases and other static boxes.
    pub bases: Vec<Cuboid>,
    /// The actuators.
    pub actuators: Vec<ActuatorView>,
    /// Height of the ground (reference) plane, y (m); `None` draws no plane.
    pub ground_y: Option<f32>,
    /// Lines of text drawn in the image's top-left corner, top to bottom (e.g. `"t = 1.250 s"`);
    /// empty draws none.
    pub overlay: Vec<String>,
}

/// How a [`Camera`] projects the scene onto the image.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Projection {
    /// Perspective with the camera's vertical field of view `fov_deg`.
    #[default]
    Perspective,
    /// Parallel projection (no foreshortening; `fov_deg` is ignored), as in technical figures.
    Orthographic {
        /// Height of the visible region (m), > 0; the width follows from the image's aspect.
        height: f32,
    },
}

/// A camera: where it stands, what it looks at, and how it projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (m).
    pub position: Vec3,
    /// Point looked at (m).
    pub target: Vec3,
    /// Up direction (need not be unit; must not be parallel to `target - position`).
    pub up: Vec3,
    /// Vertical field of view (degrees), strictly between 0 and 180; used by
    /// [`Projection::Perspective`] only.
    pub fov_deg: f32,
    /// Perspective or orthographic.
    pub projection: Projection,
}
