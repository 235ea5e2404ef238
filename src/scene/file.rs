//! The scene format exactly as written in a `.toml` file. Every table denies unknown fields, so
//! a typo is an error, not a silent default. Units are in the field names where they are not SI
//! (`_mm`, `_lpm`, `_deg`); defaults are applied and documented in validation.

use serde::Deserialize;

/// A whole scene file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `[sim]`: time stepping and world settings.
    #[serde(default)]
    pub sim: SimFile,
    /// `[[actuator]]`: one table per actuator.
    #[serde(default, rename = "actuator")]
    pub actuators: Vec<ActuatorFile>,
    /// `[render]`: image size, frame rate, camera.
    #[serde(default)]
    pub render: RenderFile,
    /// `[ground]`: a plane the actuators and bodies collide with: flat, tilted, a
    /// heightfield (from a PNG or rough ground from a seed) or stairs.
    pub ground: Option<GroundFile>,
    /// `[[obstacle]]`: static boxes, cylinders and ramps placed anywhere.
    #[serde(default, rename = "obstacle")]
    pub obstacles: Vec<ObstacleFile>,
    /// `[[supply]]`: one air input split among actuators by a manifold.
    #[serde(default, rename = "supply")]
    pub supplies: Vec<SupplyFile>,
    /// `[[body]]`: free rigid bodies actuators can be mounted on.
    #[serde(default, rename = "body")]
    pub bodies: Vec<SolidFile>,
    /// `[[object]]`: loose objects (carried, pushed).
    #[serde(default, rename = "object")]
    pub objects: Vec<SolidFile>,
}

/// `[[body]]` or `[[object]]`: a free rigid body. Bodies are boxes or capsules that actuators
/// may be mounted on (`actuator.body`); objects are boxes or spheres lying loose.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidFile {
    /// Name, used by `actuator.body` and in outputs. Default `body<i>` / `object<i>`.
    pub name: Option<String>,
    /// "box" (default), "capsule" (bodies) or "sphere" (objects).
    pub shape: Option<String>,
    /// Box: full side lengths along the local x, y, z (mm).
    pub size_mm: Option<[f64; 3]>,
    /// Capsule or sphere radius (mm).
    pub radius_mm: Option<f64>,
    /// Capsule: length of its cylinder along the local x, caps excluded (mm).
    pub length_mm: Option<f64>,
    /// Mass (g), uniform density.
    pub mass_g: Option<f64>,
    /// Initial centre (mm), world frame.
    pub position_mm: Option<[f64; 3]>,
    /// Initial orientation: rotations about the world x, then y, then z axes (degrees). Default 0.
    pub rotation_deg: Option<[f64; 3]>,
    /// Coulomb friction coefficient of its surface. Default 0.6.
    pub friction: Option<f64>,
    /// Restitution. Default 0.1.
    pub restitution: Option<f64>,
    /// The direction it is meant to travel, in its own frame: the axis `net_displacement_mm`
    /// is measured along and `heading_drift_deg` from. Default [1, 0, 0].
    pub forward: Option<[f64; 3]>,
    /// Objects only: the simulated time it appears at (s), at rest at `position_mm`, instead
    /// of at t = 0. Written by `jetflex view`'s "save scene as" for a dropped object.
    pub spawn_at_s: Option<f64>,
}

/// `[ground]`: an infinite plane, horizontal or tilted, with at most one of a heightfield
/// (`[ground.heightfield]` from a PNG, `[ground.rough]` generated) or stairs
/// (`[ground.stairs]`) on it.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundFile {
    /// Height of the plane where it passes over the origin (mm). Default 0.
    pub y_mm: Option<f64>,
    /// Coulomb friction coefficient. Default 0.8 (soft silicone on a table).
    pub friction: Option<f64>,
    /// Restitution (0 = no bounce). Default 0.1.
    pub restitution: Option<f64>,
    /// Tilt of the plane (degrees, 0 ≤ slope < 60), rising along `uphill`. Default 0.
    pub slope_deg: Option<f64>,
    /// The horizontal direction the ground rises in: a tilted plane's uphill, the way stairs
    /// climb. `[x, 0, z]`, not vertical. Default [1, 0, 0] (+X).
    pub uphill: Option<[f64; 3]>,
    /// On a tilted ground, the scene as written stands on the slope (default true): actuators,
    /// bodies, objects and obstacles are placed as on a level ground and tilted with it about
    /// (0, `y_mm`, 0), so one scene runs at any `slope_deg`. `false`: they are placed in world
    /// coordinates. Gravity stays vertical either way, the camera stays where it is written.
    pub scene_on_slope: Option<bool>,
    /// A heightfield read from a grayscale PNG.
    pub heightfield: Option<HeightfieldFile>,
    /// Rough ground: a Gaussian random heightfield generated from a seed.
    pub rough: Option<RoughFile>,
    /// Stairs or a single step, climbing along `uphill`.
    pub stairs: Option<StairsFile>,
}

/// `[ground.heightfield]`: a grayscale PNG as a heightfield: black at the ground's height,
/// white `height_mm` above it (8- or 16-bit; colour images are read as their luma). Pixel
/// columns run along +X, rows along +Z. The plane stays under it, at the ground's height; a
/// skirt of 16 cells outside `size_mm` takes its border down under the plane.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightfieldFile {
    /// The PNG, relative to the scene file. 2 to 1024 pixels a side.
    pub png: Option<String>,
    /// Extent along X and Z (mm).
    pub size_mm: Option<[f64; 2]>,
    /// Height of a white pixel above the ground (mm).
    pub height_mm: Option<f64>,
    /// Centre of the heightfield, X and Z (mm). Default [0, 0].
    pub center_mm: Option<[f64; 2]>,
}

/// `[ground.rough]`: rough ground, a Gaussian random heightfield with an RMS height and a
/// correlation length (heights correlate as exp(−r²/ℓ²)), reproducible from its seed. Its
/// lowest point is at the ground's height (the plane runs on around it), and it fades to one RMS
/// height below that over one correlation length at its edges (then, as every heightfield, a
/// skirt takes it under the plane).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughFile {
    /// RMS height about the mean (mm).
    pub rms_mm: Option<f64>,
    /// Correlation length ℓ (mm).
    pub correlation_mm: Option<f64>,
    /// Seed of the generator (an integer ≥ 0). Default 1.
    pub seed: Option<i64>,
    /// Extent along X and Z (mm). Default [1000, 1000].
    pub size_mm: Option<[f64; 2]>,
    /// Centre, X and Z (mm). Default [0, 0].
    pub center_mm: Option<[f64; 2]>,
}

/// `[ground.stairs]`: `count` steps of `rise_mm` each `tread_mm` deep, climbing along the
/// ground's `uphill`; the top landing runs on to the ground's edge. `count = 1` is one step.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StairsFile {
    /// Height of each step (mm).
    pub rise_mm: Option<f64>,
    /// Depth of each step along `uphill` (mm). Default 50.
    pub tread_mm: Option<f64>,
    /// Number of steps (1 to 100). Default 1.
    pub count: Option<i64>,
    /// Distance from the origin along `uphill` to the first riser (mm). Default 100.
    pub start_mm: Option<f64>,
    /// Width across `uphill` (mm). Default 2000.
    pub width_mm: Option<f64>,
}

/// `[[obstacle]]`: a static box, vertical cylinder or ramp (a wedge rising along its local +X).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleFile {
    /// Name, for messages. Default `obstacle<i>`.
    pub name: Option<String>,
    /// "box" (default), "cylinder" or "ramp".
    pub shape: Option<String>,
    /// Box: full side lengths along local x, y, z. Ramp: length along its rise (x), height
    /// (y), width (z) (mm).
    pub size_mm: Option<[f64; 3]>,
    /// Cylinder radius (mm).
    pub radius_mm: Option<f64>,
    /// Cylinder height, along its local y (mm).
    pub height_mm: Option<f64>,
    /// Centre of its bounding box (mm), world frame.
    pub position_mm: Option<[f64; 3]>,
    /// Rotations about the world x, then y, then z axes (degrees). Default 0.
    pub rotation_deg: Option<[f64; 3]>,
    /// Coulomb friction coefficient. Default: the ground's, or 0.8 without a ground.
    pub friction: Option<f64>,
    /// Restitution. Default 0.1.
    pub restitution: Option<f64>,
}

/// `[[supply]]`: one air input whose flow a manifold splits among actuators by weights.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupplyFile {
    /// Name, for messages. Default `supply<i>`.
    pub name: Option<String>,
    /// Constant total flow (L/min). Give this or `schedule`.
    pub flow_lpm: Option<f64>,
    /// Total flow against time: `[[t_s, flow_lpm], …]`, times strictly increasing,
    /// piecewise-linear in between, held constant before the first and after the last point.
    pub schedule: Option<Vec<[f64; 2]>>,
    /// Names of the actuators it feeds.
    pub actuators: Vec<String>,
    /// Manifold weights, one per actuator (≥ 0, not all 0). Default: equal.
    pub weights: Option<Vec<f64>>,
}

/// `[sim]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimFile {
    /// Time step (s). Default 0.001 (see `DEFAULT_DT`).
    pub dt: Option<f64>,
    /// Simulated time (s). Default 10.
    pub duration: Option<f64>,
    /// Gravity vector (m/s²). Default [0, −9.81, 0] (Y up).
    pub gravity: Option<[f64; 3]>,
    /// Rapier substeps (constraint-solver iterations) per step. Default 1.
    pub solver_iterations: Option<usize>,
    /// Velocity iterations of Rapier's constraint solver inside each substep. Default 1.
    pub pgs_iterations: Option<usize>,
    /// Natural frequency of every contact's regularisation (Hz). Default: Rapier's (60 Hz
    /// against fixed bodies and the ground, 30 Hz between moving bodies).
    pub contact_frequency_hz: Option<f64>,
    /// Damping ratio of every contact's regularisation. Default: Rapier's (10).
    pub contact_damping_ratio: Option<f64>,
    /// Air density ρ (kg/m³). Default 1.2.
    pub air_density: Option<f64>,
    /// "rapier" (the segment chain, default) or "rod" (the paper's 1-DOF model, closed form).
    pub engine: Option<String>,
    /// How a chain that can touch nothing is stepped: "planar" (jetflex's own reduced
    /// coordinates, default) or "rapier" (Rapier's multibody).
    pub chain_solver: Option<String>,
    /// "warn" (default: an actuator whose flow is outside its model's measured range, or in
    /// the stall band, runs and is reported as such) or "strict" (such a scene is refused).
    pub envelope: Option<String>,
}

/// `[[actuator]]`: a Table II preset, or explicit parameters, or a preset with overrides.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFile {
    /// Name used in outputs. Default `actuator<i>`.
    pub name: Option<String>,
    /// "A", "B", "C" or "D": Table II of the paper.
    pub preset: Option<String>,
    /// Body length l (mm).
    pub length_mm: Option<f64>,
    /// Moment of inertia about the base I (kg·m²).
    pub inertia: Option<f64>,
    /// Torsional stiffness k (N·m/rad).
    pub stiffness: Option<f64>,
    /// Torsional damping c (N·m·s/rad).
    pub damping: Option<f64>,
    /// Flow-path cross-section A (m²).
    pub channel_area: Option<f64>,
    /// Ψ table: `[[flow_lpm, psi_deg], …]`, flows in L/min, angles in degrees.
    pub hysteresis: Option<Vec<[f64; 2]>>,
    /// How Ψ continues outside the table's flows: "law" (the default: the release law fitted to
    /// Table II, Ψ = Ψ_end + φ·(θ_s(Q) − θ_s(Q_end))) or "linear" (the end segment's straight
    /// line, jetflex's rule before the law).
    pub hysteresis_extrapolation: Option<String>,
    /// Air flow into the actuator (L/min).
    pub flow_lpm: Option<f64>,
    /// Number of rigid segments N. Default 8.
    pub segments: Option<i64>,
    /// Initial chord angle (degrees). Default 57.2958 (1 rad, as in the paper).
    pub initial_angle_deg: Option<f64>,
    /// Pivot of the base joint (mm). Default [0, 0, 0].
    pub base_mm: Option<[f64; 3]>,
    /// Direction of the straight actuator, base to tip. Default [1, 0, 0].
    pub axis: Option<[f64; 3]>,
    /// Normal of the bending plane (the joints' axis). Default [0, 1, 0]: bending in the
    /// horizontal plane, so gravity does not bend the actuator.
    pub bend_normal: Option<[f64; 3]>,
    /// `[lo, hi]` (L/min): while the flow is inside, the free wall is held at the centre by the
    /// Bernoulli force, both channels vent, and there is no lateral thrust (phenomenological,
    /// from the paper's observed 40–50 L/min stop band). Default: none.
    pub stall_band_lpm: Option<[f64; 2]>,
    /// Outer size in the bending direction (mm). Default 12.
    pub thickness_mm: Option<f64>,
    /// Outer size along the bending-plane normal (mm). Default 10.
    pub width_mm: Option<f64>,
    /// The `[[body]]` it is mounted on. `base_mm`, `axis` and `bend_normal` are then in that
    /// body's frame, relative to its centre. Default: a fixed base in the world.
    pub body: Option<String>,
    /// A directional (ratchet, seta-like) foot: the tip segment's friction while the tip moves
    /// forward relative to its body (along the body's `forward`) is this fraction of its
    /// friction otherwise. Default 1 (an isotropic foot); mounted actuators only.
    pub foot_ratchet: Option<f64>,
    /// "chain" (default: segments calibrated to the rod's static bend, first mode and damping)
    /// or "beam" (a discretised Euler–Bernoulli beam, `crate::actuator::ChainCalibration::beam`).
    pub model: Option<String>,
    /// `[actuator.beam]`: where a beam's EI and μ come from (`model = "beam"` only).
    pub beam: Option<BeamFile>,
    /// `[actuator.free_wall]`: the free wall as a mechanism that splits the flow between the
    /// two channels (`crate::actuator::FreeWall`). Default: none, a rigid sealed wall.
    pub free_wall: Option<FreeWallFile>,
}

/// `[actuator.beam]`: a beam actuator's bending stiffness and mass per length.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamFile {
    /// "table" (default: EI = k·l/4 and μ = 3I/l³ from the rod's k and I) or "material" (from
    /// E, the density and the section).
    pub source: Option<String>,
    /// E of the print (MPa), for "material". Default 1 (Table I).
    pub youngs_modulus_mpa: Option<f64>,
    /// The print's density (kg/m³), for "material". Default 1150 (assumed: a photopolymer
    /// elastomer).
    pub density_kg_m3: Option<f64>,
    /// The shell around the two channels (mm), for "material". Default 1 (assumed).
    pub shell_mm: Option<f64>,
}

/// `[actuator.free_wall]`: the free tip of the inner wall (Fig. 7), in the paper's units. Every
/// field defaults to the one parameter set jetflex uses for Models A–D.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeWallFile {
    /// `false` turns it off (a rigid sealed wall) while keeping the table. Default true.
    pub enabled: Option<bool>,
    /// Young's modulus E of the print (MPa). Default 1 (Table I).
    pub youngs_modulus_mpa: Option<f64>,
    /// Flap thickness t (mm). Default 1.0 (assumed).
    pub thickness_mm: Option<f64>,
    /// Free length L (mm). Default 9 (Fig. 7).
    pub length_mm: Option<f64>,
    /// Flap and channel width w (mm). Default 10 (assumed).
    pub width_mm: Option<f64>,
    /// Tip slot, the open tip passage when latched (mm). Default A/w = 2.8 (assumed).
    pub slot_mm: Option<f64>,
    /// Residual gap between the latched tip and its seat (mm). Default 0.125 (assumed).
    pub seat_gap_mm: Option<f64>,
    /// Thrust-free leak area as a fraction of the channel area A. Default 0 (sealed bond).
    pub leak_ratio: Option<f64>,
    /// Discharge coefficient of the tip passages and the leak. Default 0.62 (sharp slot).
    pub discharge_coefficient: Option<f64>,
    /// Tip land that sees the tip-passage velocity (mm). Default 1 (assumed).
    pub land_mm: Option<f64>,
    /// Seat preload (mm): the one calibrated constant. Default 2.3514, the flap lifting off at
    /// 40 L/min.
    pub preload_mm: Option<f64>,
}

/// `[render]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderFile {
    /// Image width (px). Default 480.
    pub width: Option<i64>,
    /// Image height (px). Default 360.
    pub height: Option<i64>,
    /// Frames per second of the GIF and MP4 (and, at `playback` 1, per simulated second).
    /// Default 25.
    pub fps: Option<f64>,
    /// Playback speed of the frames and GIF against real time: frames are captured every
    /// `playback / fps` simulated seconds and shown at `fps`, so 0.1 plays ten times slower than
    /// real (slow motion: each step of a 9.5 Hz gait visible at 20 fps). Default 1.
    pub playback: Option<f64>,
    /// Write `frames/frame_00000.png …`. Default true.
    pub frames: Option<bool>,
    /// Write `<scene>.gif`. Default true. `render.video` says more and replaces it.
    pub gif: Option<bool>,
    /// Which videos a run writes: "gif" (`<scene>.gif`, the default), "mp4" (`<scene>.mp4`,
    /// H.264), "both" or "none".
    pub video: Option<String>,
    /// Target bitrate of the MP4 (kbit/s, 16–100000). Default: 0.75 bit per pixel and frame,
    /// at least 200 (3240 kbit/s at 480×360 and 25 fps).
    pub video_bitrate_kbps: Option<i64>,
    /// Height of the drawn reference plane (mm); omit for none. Default: 15 mm below the
    /// lowest base.
    pub plane_y_mm: Option<f64>,
    /// `[render.camera]`.
    pub camera: Option<CameraFile>,
    /// "light" (white background, for papers; default) or "dark".
    pub theme: Option<String>,
    /// Soft directional shadows (shadow map). Default true.
    pub shadows: Option<bool>,
    /// Multisample anti-aliasing: 1 or 4. Default 4.
    pub msaa: Option<i64>,
    /// Transparent background in PNG frames (the reference plane is not drawn). Default false.
    pub transparent: Option<bool>,
    /// Tint the active channel's side of the tip. Default false.
    pub channel_tint: Option<bool>,
    /// Simulated time and flow in the top-left corner. Default false.
    pub overlay: Option<bool>,
    /// Draw the fading path of the followed body (or first object) on the ground over the last
    /// this many seconds; 0 or omitted draws none.
    pub trail_s: Option<f64>,
    /// Physics overlays drawn over the scene: any of "contacts", "thrust", "joints", "com",
    /// "support" (Rapier engine). Default none.
    pub overlays: Option<Vec<String>>,
    /// Length of the force arrows (contact forces, jet thrust) per newton (mm/N, > 0).
    /// Default 40.
    pub overlay_mm_per_newton: Option<f64>,
}

/// `[render.camera]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Eye position (mm). Default: above and in front of the actuators.
    pub position_mm: Option<[f64; 3]>,
    /// Point looked at (mm). Default: the middle of the straight actuators.
    pub target_mm: Option<[f64; 3]>,
    /// Up direction. Default [0, 1, 0].
    pub up: Option<[f64; 3]>,
    /// Vertical field of view (degrees), perspective only. Default 40.
    pub fov_deg: Option<f64>,
    /// "side", "top" or "three_quarter": frame the actuators automatically (instead of
    /// `position_mm`/`target_mm`).
    pub preset: Option<String>,
    /// "perspective" (default) or "orthographic".
    pub projection: Option<String>,
    /// Visible height for the orthographic projection (mm). Default: fits the actuators.
    pub ortho_height_mm: Option<f64>,
    /// Follow the rig as it moves (target and eye keep their offset): the first `[[body]]`'s
    /// centre if there is one, else the first object's, else the actuators'. Default false.
    pub follow: Option<bool>,
}
