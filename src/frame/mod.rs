//! The plain data one instant of a scene is drawn from: poses, sizes, jet states and the camera.
//!
//! Both sides depend on this module and on nothing of each other: the physics (`physics`, the rod
//! engine in `run`) produces [`Frame`]s, the renderer (`render`) reads them. A [`Frame`] carries no
//! Rapier types and no references into the simulation, so golden tests can build one by hand and
//! render it without any physics. [`build`] makes the pieces both engines share from an
//! actuator's spec and state.

pub mod build;
pub mod terrain;

pub use build::{actuator_frame, base_cuboid, jet_views};
pub use terrain::terrain_view;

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
    /// The open channel's jet, or `None` when no air flows through it.
    pub jet: Option<JetView>,
    /// The nominally closed channel's jet, blowing to the other side: `None` for a sealed wall;
    /// with a free wall, or in a stall band, the air it lets through.
    pub counter_jet: Option<JetView>,
}

/// The shape of a free rigid body or loose object, in its local frame (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolidShape {
    /// A box with these half side lengths along local x, y, z (each > 0).
    Box {
        /// Half side lengths along local x, y, z (m).
        half_extents: Vec3,
    },
    /// A capsule along local x: cylinder of `half_length` each side of the centre,
    /// hemispherical caps of `radius`.
    Capsule {
        /// Radius of the cylinder and the caps (m), > 0.
        radius: f32,
        /// Half length of the cylinder between the caps' centres (m), ≥ 0 (0 is a sphere).
        half_length: f32,
    },
    /// A sphere.
    Sphere {
        /// Radius (m), > 0.
        radius: f32,
    },
}

/// What a solid is, for its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolidRole {
    /// A robot body actuators are mounted on.
    Body,
    /// A loose object (carried, pushed).
    Object,
}

/// A free rigid body or loose object at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolidView {
    /// Centre of the shape (m), world frame.
    pub center: Vec3,
    /// Orientation of the shape's local axes in the world.
    pub rotation: Quat,
    /// The shape, in its local frame.
    pub shape: SolidShape,
    /// Body or object: decides the colour.
    pub role: SolidRole,
}

/// What a piece of terrain is, for its colour and fading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TerrainKind {
    /// Part of the ground (a tilted plane, a heightfield, a stair): the ground's colour, grid
    /// and fading into the background with distance, like the ground plane.
    Ground,
    /// A static obstacle (box, cylinder, ramp): its own colour, grid lines on its faces.
    Obstacle,
}

/// One static piece of terrain as triangles in the world frame (m), wound counter-clockwise
/// seen from outside.
#[derive(Clone, Debug, PartialEq)]
pub struct TerrainPiece {
    /// Vertex positions (m), world frame.
    pub positions: Vec<Vec3>,
    /// Triangles, indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Shade with normals averaged over the triangles sharing a vertex (a heightfield);
    /// `false` shades each triangle flat (boxes, steps, ramps).
    pub smooth: bool,
    /// Ground or obstacle.
    pub kind: TerrainKind,
}

/// Every static piece of terrain of a scene.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct TerrainView {
    /// The pieces, in scene order.
    pub pieces: Vec<TerrainPiece>,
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
    /// Free rigid bodies (robot bodies) and loose objects, drawn opaque and shadowed.
    pub solids: Vec<SolidView>,
    /// Points of a path to draw as a fading line on the ground, oldest first (m); fewer than 2
    /// draws none. Only each point's x and z count (it is laid on the ground); nothing is
    /// drawn when [`Frame::ground_y`] is `None`.
    pub trail: Vec<Vec3>,
    /// Height of the ground (reference) plane, y (m); `None` draws no plane.
    pub ground_y: Option<f32>,
    /// Static terrain: tilted ground, heightfields, steps and obstacles, drawn with the
    /// ground's look. Shared by every frame of a run (it does not move).
    pub terrain: Option<std::sync::Arc<TerrainView>>,
    /// Lines of text drawn in the image's top-left corner, top to bottom (e.g. `"t = 1.250 s"`);
    /// empty draws none.
    pub overlay: Vec<String>,
    /// Physics marks drawn over the scene (contact forces, thrust, joint frames, the centre of
    /// mass, the support polygon, the sandbox's pull): see [`Mark`]. Empty draws none.
    pub marks: Vec<Mark>,
}

/// One mark of a physics overlay, in world coordinates (m), drawn over the shaded scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Mark {
    /// A straight segment from `from` to `to`; with `arrow`, a head at `to`.
    Line {
        /// Start (m).
        from: Vec3,
        /// End (m).
        to: Vec3,
        /// sRGB colour.
        color: [u8; 3],
        /// Draw an arrow head at `to`.
        arrow: bool,
    },
    /// A dot at a point (a fixed size on screen).
    Dot {
        /// Where (m).
        at: Vec3,
        /// sRGB colour.
        color: [u8; 3],
    },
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
