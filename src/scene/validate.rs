//! Validation: [`SceneFile`] (as written) → [`Scene`] (checked, SI units, defaults applied).

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};

use super::actuator::validate_actuator;
use super::envelope::EnvelopeMode;
use super::file::{SceneFile, SolidFile, SupplyFile};
use super::locate::{locate_field, location_of};
use super::render::{RenderSpec, validate_render};
use super::solid::{Role, Shape, SolidSpec, rotation_from_deg};
use super::supply::{Feed, SupplySpec};
use super::terrain::GroundSpec;
use crate::actuator::{ActuatorParams, Preset, lpm_to_m3s, m3s_to_lpm};
use crate::error::{Error, READ_SCENE, Result};
use crate::jet::AIR_DENSITY;

/// Default time step (s), chosen by measured accuracy (docs/src/time-step.md;
/// `JETFLEX_STUDY=all cargo bench --bench convergence`): with [`DEFAULT_SOLVER_ITERATIONS`] it is the cheapest
/// setting that keeps every Table II chain's frequency within 0.1% of a converged run (worst
/// 0.085%, Model C at 60 L/min). Rapier's joint springs are implicit, so stability is not the
/// limit, and the jet switches inside the step (`jet::Jet::update`), so the period does not lock
/// to whole steps. The damping compensation needs dt / substeps < c/k (5.7 ms for Model A).
pub const DEFAULT_DT: f64 = 0.001;
/// Default Rapier substeps per step, with [`DEFAULT_DT`]: one.
pub const DEFAULT_SOLVER_ITERATIONS: usize = 1;
/// Default time step of a rig (a scene with a ground, bodies or objects) (s), with
/// [`DEFAULT_RIG_SOLVER_ITERATIONS`]: contacts, and the clamps of legs mounted on bodies (a
/// joint regularised at 1 kHz), need substeps well above 1 kHz. At 1 ms × 1 a leg on a 10 kg
/// block runs 1.1% off its fixed-base frequency; at 0.5 ms × 4 (8 kHz), within 0.5%.
pub const DEFAULT_RIG_DT: f64 = 0.0005;
/// Default Rapier substeps per step of a rig, with [`DEFAULT_RIG_DT`].
pub const DEFAULT_RIG_SOLVER_ITERATIONS: usize = 4;
/// Default simulated time (s): 20+ periods of the slowest preset, the first half discarded as
/// transient by the analysis.
pub const DEFAULT_DURATION: f64 = 10.0;
/// Rapier's own contact regularisation against fixed bodies (Hz), what `sim.contact_damping_ratio`
/// alone keeps: `SpringCoefficients::contact_static_defaults()` of the version in Cargo.lock.
pub const RAPIER_CONTACT_HZ: f64 = 60.0;
/// Rapier's own contact damping ratio, what `sim.contact_frequency_hz` alone keeps.
pub const RAPIER_CONTACT_DAMPING_RATIO: f64 = 10.0;
/// Default number of segments: enough for a visibly smooth bend, cheap to step.
pub const DEFAULT_SEGMENTS: usize = 8;
/// Largest number of segments a scene may ask for (cost grows with N³ in Rapier's multibody).
pub const MAX_SEGMENTS: usize = 64;

/// Largest coordinate of any position in a scene (mm): 10 m. Rapier computes in f32, whose
/// resolution at 10 m is 0.95 µm, 0.1% of the 1 mm contact distance and 0.5% of a body's resting
/// contact depth (0.2 mm). Measured (docs/src/limits.md; `tests/safety.rs`): a resting box moves
/// 0.02 µm between the origin and 9.9 m, a fixed-base chain's frequency 7·10⁻⁸ at 10 m but
/// 3.5·10⁻⁵ at 1 km, and walker4 walked backwards 100 m out.
pub const MAX_COORDINATE_MM: f64 = 10_000.0;

/// Resource bounds: a scene within them runs (perhaps for long); one beyond them is refused
/// with the numbers, before any work. They keep a run inside this project's reference machine
/// (2 cores, 24 GiB) and keep a malformed scene from hanging or exhausting memory.
pub mod limits {
    /// Actuators in one scene (the bundled conveyor has 24).
    pub const MAX_ACTUATORS: usize = 256;
    /// Segments of all actuators together: about 2 µs per segment and step at the chains'
    /// 1 ms × 1 (7.5 µs at the rigs' 0.5 ms × 4), so 10 simulated seconds of 4096 segments take
    /// about 80 s as chains and 10 min as a rig.
    pub const MAX_TOTAL_SEGMENTS: usize = 4096;
    /// Free bodies and objects together.
    pub const MAX_SOLIDS: usize = 256;
    /// Trace values (samples × actuators): the trace holds about 40 bytes per value in memory
    /// and writes about 50 to trace.csv, so 5·10⁷ is ≈ 2 GB of memory and ≈ 2.5 GB of CSV
    /// (one actuator for an hour at dt = 0.5 ms is 7.2·10⁶).
    pub const MAX_TRACE_VALUES: f64 = 5.0e7;
    /// Rendered frames × pixels per frame: the GIF keeps every frame in memory (4 bytes a
    /// pixel), so 5·10⁸ is 2 GB (10 s at 20 fps and 1920×1080 is 4.1·10⁸).
    pub const MAX_FRAME_PIXELS: f64 = 5.0e8;
}

/// Which model integrates the actuators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Engine {
    /// Rapier: the calibrated N-segment chain.
    Rapier,
    /// The paper's rigid rod, solved in closed form (N is ignored).
    Rod,
}

impl Engine {
    /// "rapier" or "rod".
    pub fn name(self) -> &'static str {
        match self {
            Self::Rapier => "rapier",
            Self::Rod => "rod",
        }
    }

    /// Parses "rapier" or "rod".
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "rapier" => Some(Self::Rapier),
            "rod" => Some(Self::Rod),
            _ => None,
        }
    }
}

/// How a chain that can touch nothing (a fixed base, no collider: nothing within reach) is
/// stepped. Chains that can touch something are always Rapier's multibodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ChainSolver {
    /// jetflex's own reduced coordinates in the chain's bending plane (`physics/planar.rs`):
    /// the same discrete model, without Rapier's general multibody algebra.
    Planar,
    /// Rapier's multibody.
    Rapier,
}

impl ChainSolver {
    /// "planar" or "rapier".
    pub fn name(self) -> &'static str {
        match self {
            Self::Planar => "planar",
            Self::Rapier => "rapier",
        }
    }
}

/// Command-line overrides applied on top of the file, checked like the file's own fields.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// `--segments`: N for every actuator.
    pub segments: Option<usize>,
    /// `--flow`: flow (L/min) for every actuator.
    pub flow_lpm: Option<f64>,
    /// `--duration`: simulated time (s).
    pub duration: Option<f64>,
    /// `--engine`.
    pub engine: Option<Engine>,
    /// `--envelope`: replaces `sim.envelope`.
    pub envelope: Option<EnvelopeMode>,
    /// `--video`: replaces `render.video`.
    pub video: Option<super::VideoFormat>,
}

/// `[sim]`, validated (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct SimParams {
    /// Time step (s).
    pub dt: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Gravity (m/s²).
    pub gravity: DVec3,
    /// Rapier substeps per step (its `num_solver_iterations`).
    pub solver_iterations: usize,
    /// Velocity iterations of the constraint solver in each substep (Rapier's
    /// `num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// Every contact's regularisation, when the scene sets it; `None`: Rapier's defaults.
    pub contact: Option<ContactSoftness>,
    /// Air density ρ (kg/m³).
    pub air_density: f64,
    /// The engine.
    pub engine: Engine,
    /// How a chain that can touch nothing is stepped.
    pub chain_solver: ChainSolver,
    /// Whether an actuator outside its measured envelope is refused ([`super::envelope`]).
    pub envelope: EnvelopeMode,
}

/// How stiffly the solver holds a contact: Rapier's constraint regularisation as a spring of
/// natural frequency `frequency_hz` and damping ratio `damping_ratio` (MuJoCo's `solref` plays
/// the same part). One value for every contact of the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSoftness {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Damping ratio (1: critically damped).
    pub damping_ratio: f64,
}

impl SimParams {
    /// Number of steps in the run: duration / dt, rounded.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

/// One actuator, validated (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorSpec {
    /// Name used in outputs.
    pub name: String,
    /// The preset it started from, if any.
    pub preset: Option<Preset>,
    /// The rod parameters.
    pub params: ActuatorParams,
    /// Flow q (m³/s).
    pub flow: f64,
    /// Number of segments N ≥ 1.
    pub segments: usize,
    /// Initial chord angle (rad).
    pub initial_angle: f64,
    /// Pivot of the base joint (m).
    pub base: DVec3,
    /// Unit direction of the straight actuator.
    pub axis: DVec3,
    /// Unit normal of the bending plane, perpendicular to `axis`.
    pub normal: DVec3,
    /// The supply that feeds it, if any (`flow` is then its share at t = 0).
    pub feed: Option<Feed>,
    /// Flow band `(lo, hi)` (m³/s) in which the jet stalls, if any.
    pub stall_band: Option<(f64, f64)>,
    /// Outer size in the bending direction (m).
    pub thickness: f64,
    /// Outer size along the bending-plane normal (m).
    pub width: f64,
    /// The solid (index into [`Scene::solids`], a [`Role::Body`]) it is mounted on; `None` for a
    /// fixed base. `base`, `axis` and `normal` are always in the world frame at t = 0.
    pub mount: Option<usize>,
    /// Directional foot: the tip's friction while it moves forward relative to its body is
    /// this fraction (0…1] of its friction otherwise; 1 is an isotropic foot.
    pub foot_ratchet: f64,
    /// How its chain is built: calibrated to the rod (default) or a discretised beam.
    pub model: crate::actuator::Model,
}

impl ActuatorSpec {
    /// Unit lateral direction b = normal × axis: positive chord angles bend toward it.
    pub fn lateral(&self) -> DVec3 {
        self.normal.cross(self.axis)
    }
}

/// A validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file's stem, e.g. `model_d`.
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// Time stepping and world.
    pub sim: SimParams,
    /// The actuators (at least one).
    pub actuators: Vec<ActuatorSpec>,
    /// Rendering.
    pub render: RenderSpec,
    /// Air supplies and their manifolds.
    pub supplies: Vec<SupplySpec>,
    /// The ground plane, if any.
    pub ground: Option<GroundSpec>,
    /// Static terrain: the ground's heightfield or steps, then the obstacles.
    pub terrain: Vec<crate::terrain::TerrainPiece>,
    /// Free rigid bodies (`[[body]]`, in file order), then loose objects (`[[object]]`).
    pub solids: Vec<SolidSpec>,
}

impl Scene {
    /// The scene has free bodies, objects or a ground: a rig whose motion the gait and
    /// transport analysis describes.
    pub fn is_rig(&self) -> bool {
        !self.solids.is_empty() || self.ground.is_some() || !self.terrain.is_empty()
    }
}

/// Collects the context for field errors.
pub(crate) struct Checker<'a> {
    path: &'a Path,
    src: &'a str,
}

impl<'a> Checker<'a> {
    /// The checker of the scene file `path` whose text is `src` (empty: no locations).
    pub(crate) fn new(path: &'a Path, src: &'a str) -> Self {
        Self { path, src }
    }

    pub(crate) fn err(&self, field: &str, message: impl Into<String>) -> Error {
        Error::SceneField {
            path: self.path.to_path_buf(),
            field: field.to_string(),
            location: locate_field(self.src, field),
            message: message.into(),
        }
    }

    /// A finite number within `[lo, hi]` (`lo_open`: strictly above `lo`).
    pub(super) fn range(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        lo_open: bool,
        hi: f64,
        why: &str,
    ) -> Result<f64> {
        let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
        if ok {
            Ok(v)
        } else {
            let low = if lo_open {
                format!("> {lo}")
            } else {
                format!("≥ {lo}")
            };
            Err(self.err(field, format!("must be {low} and ≤ {hi} (got {v}): {why}")))
        }
    }

    /// Checks a position (mm) is finite and within [`MAX_COORDINATE_MM`] of the origin.
    pub(super) fn coordinates(&self, field: &str, v: [f64; 3]) -> Result<()> {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(self.err(field, "must be finite"));
        }
        match v.iter().map(|x| x.abs()).fold(0.0, f64::max) {
            far if far > MAX_COORDINATE_MM => Err(self.err(
                field,
                format!(
                    "a coordinate of {far:.0} mm is beyond ±{MAX_COORDINATE_MM:.0} mm, the range the physics keeps accurate (Rapier computes in f32, whose resolution there is 1 µm): move the scene towards the origin"
                ),
            )),
            _ => Ok(()),
        }
    }

    /// A Coulomb coefficient in [0, 10], `default` when absent.
    pub(super) fn friction(&self, field: &str, v: Option<f64>, default: f64) -> Result<f64> {
        self.range(
            field,
            v.unwrap_or(default),
            0.0,
            false,
            10.0,
            &format!("a Coulomb coefficient, e.g. {default}"),
        )
    }

    /// A restitution in [0, 1], 0.1 when absent.
    pub(super) fn restitution(&self, field: &str, v: Option<f64>) -> Result<f64> {
        self.range(
            field,
            v.unwrap_or(0.1),
            0.0,
            false,
            1.0,
            "0 = no bounce, 1 = elastic",
        )
    }

    /// A required centre `[x, y, z]` (mm) in range, in metres; `missing` says what to give.
    pub(super) fn position_mm(
        &self,
        field: &str,
        v: Option<[f64; 3]>,
        missing: &str,
    ) -> Result<DVec3> {
        let v = v.ok_or_else(|| self.err(field, missing.to_string()))?;
        self.coordinates(field, v)?;
        Ok(DVec3::from_array(v) * 1e-3)
    }

    /// `rotation_deg = [x, y, z]` (about world x, then y, then z), identity when absent.
    pub(super) fn rotation_deg(&self, field: &str, v: Option<[f64; 3]>) -> Result<DQuat> {
        let deg = v.unwrap_or([0.0; 3]);
        if !deg.iter().all(|v| v.is_finite()) {
            return Err(self.err(field, "must be finite"));
        }
        Ok(rotation_from_deg(deg))
    }

    pub(super) fn positive(&self, field: &str, v: f64, why: &str) -> Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be a positive number (got {v}): {why}")))
        }
    }

    pub(super) fn direction(&self, field: &str, v: [f64; 3]) -> Result<DVec3> {
        let d = DVec3::from_array(v);
        if !d.is_finite() || d.length() < 1e-9 {
            return Err(self.err(field, format!("must be a non-zero direction (got {v:?})")));
        }
        Ok(d.normalize())
    }
}

impl Scene {
    /// Reads, parses and validates a scene file.
    pub fn load(path: &Path, overrides: &Overrides) -> Result<Self> {
        let src = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            action: READ_SCENE,
            source,
        })?;
        Self::parse(path, &src, overrides)
    }

    /// The scene with command-line overrides applied, each checked like the file's own field.
    pub fn with_overrides(&self, ov: &Overrides) -> Result<Self> {
        self.with_overrides_in(ov, None)
    }

    /// [`Self::with_overrides`], with the scene's text `src` (when at hand) to name the line of
    /// a strict envelope's refusal.
    fn with_overrides_in(&self, ov: &Overrides, src: Option<&str>) -> Result<Self> {
        let mut s = self.clone();
        if let Some(n) = ov.segments {
            if !(1..=MAX_SEGMENTS).contains(&n) {
                return Err(Error::BadArgument {
                    arg: "--segments",
                    message: format!(
                        "must be between 1 and {MAX_SEGMENTS} (got {n}): an actuator needs at least one segment"
                    ),
                });
            }
            s.actuators.iter_mut().for_each(|a| a.segments = n);
        }
        if let Some(q) = ov.flow_lpm {
            if !(q.is_finite() && (0.0..=1000.0).contains(&q)) {
                return Err(Error::BadArgument {
                    arg: "--flow",
                    message: format!("must be between 0 and 1000 L/min (got {q})"),
                });
            }
            // A per-actuator flow replaces the supplies (sweeps vary each actuator's own flow).
            s.actuators.iter_mut().for_each(|a| {
                a.flow = lpm_to_m3s(q);
                a.feed = None;
            });
            s.supplies.clear();
        }
        if let Some(d) = ov.duration {
            check_arg(
                "--duration",
                d,
                0.0,
                3600.0,
                "give the simulated time in seconds",
            )?;
            if d < s.sim.dt {
                return Err(Error::BadArgument {
                    arg: "--duration",
                    message: format!("must be at least one time step (dt = {} s)", s.sim.dt),
                });
            }
            s.sim.duration = d;
        }
        if let Some(e) = ov.engine {
            s.sim.engine = e;
        }
        if let Some(e) = ov.envelope {
            s.sim.envelope = e;
        }
        if let Some(v) = ov.video {
            s.render.video = v;
        }
        s.check_limits()?;
        // A `--flow` replaces the file's flows: its fields' lines are not where the flow came from.
        super::envelope::enforce(&s, src.filter(|_| ov.flow_lpm.is_none()))?;
        Ok(s)
    }

    /// Fails when the run would exceed [`limits`]: segments in all (after `--segments`), or
    /// trace values (samples × actuators).
    fn check_limits(&self) -> Result<()> {
        let refuse = |field: &str, message: String| Error::SceneField {
            path: self.path.clone(),
            field: field.into(),
            location: None,
            message,
        };
        let segments: usize = self.actuators.iter().map(|a| a.segments).sum();
        if segments > limits::MAX_TOTAL_SEGMENTS {
            return Err(refuse(
                "actuator",
                format!(
                    "{segments} segments in all is more than the {} one scene may hold: use fewer segments per actuator or fewer actuators",
                    limits::MAX_TOTAL_SEGMENTS
                ),
            ));
        }
        let values = (self.sim.steps() + 1) as f64 * self.actuators.len() as f64;
        if values > limits::MAX_TRACE_VALUES {
            return Err(refuse(
                "sim.duration",
                format!(
                    "the trace would hold {values:.2e} values (samples × actuators), more than the {:.0e} allowed (≈ 2 GB): shorten sim.duration, raise sim.dt or split the actuators over several scenes",
                    limits::MAX_TRACE_VALUES
                ),
            ));
        }
        Ok(())
    }

    /// Fails when rendering this run would exceed [`limits::MAX_FRAME_PIXELS`].
    pub fn check_render_limits(&self, frames: usize) -> Result<()> {
        let px = frames as f64 * f64::from(self.render.width) * f64::from(self.render.height);
        if px > limits::MAX_FRAME_PIXELS {
            return Err(Error::SceneField {
                path: self.path.clone(),
                field: "render.fps".into(),
                location: None,
                message: format!(
                    "{frames} frames of {}×{} is {px:.2e} pixels, more than the {:.0e} allowed (the GIF holds every frame in memory): lower render.fps or the size, shorten the run, or use --no-render",
                    self.render.width,
                    self.render.height,
                    limits::MAX_FRAME_PIXELS
                ),
            });
        }
        Ok(())
    }

    /// Parses and validates scene text; `path` names it in errors and gives the scene's name.
    pub fn parse(path: &Path, src: &str, overrides: &Overrides) -> Result<Self> {
        let file: SceneFile = toml::from_str(src).map_err(|e| syntax_error(path, src, &e))?;
        Self::validate(path, src, file)?.with_overrides_in(overrides, Some(src))
    }

    fn validate(path: &Path, src: &str, file: SceneFile) -> Result<Self> {
        let c = Checker { path, src };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());

        // [sim]
        let s = &file.sim;
        let rig = file.ground.is_some()
            || !file.bodies.is_empty()
            || !file.objects.is_empty()
            || !file.obstacles.is_empty();
        let (default_dt, default_substeps) = if rig {
            (DEFAULT_RIG_DT, DEFAULT_RIG_SOLVER_ITERATIONS)
        } else {
            (DEFAULT_DT, DEFAULT_SOLVER_ITERATIONS)
        };
        let dt = c.range(
            "sim.dt",
            s.dt.unwrap_or(default_dt),
            0.0,
            true,
            0.01,
            "use a step of at most 10 ms (1 ms is the default)",
        )?;
        let duration = c.range(
            "sim.duration",
            s.duration.unwrap_or(DEFAULT_DURATION),
            0.0,
            true,
            3600.0,
            "give the simulated time in seconds",
        )?;
        if duration < dt {
            return Err(c.err(
                "sim.duration",
                format!("must be at least one time step (dt = {dt} s)"),
            ));
        }
        let gravity = DVec3::from_array(s.gravity.unwrap_or([0.0, -9.81, 0.0]));
        if !gravity.is_finite() || gravity.length() > 1000.0 {
            return Err(c.err(
                "sim.gravity",
                "must be a finite vector of at most 1000 m/s²",
            ));
        }
        let solver_iterations = s.solver_iterations.unwrap_or(default_substeps);
        if !(1..=100).contains(&solver_iterations) {
            return Err(c.err(
                "sim.solver_iterations",
                format!("must be between 1 and 100 (got {solver_iterations})"),
            ));
        }
        let pgs_iterations = s.pgs_iterations.unwrap_or(1);
        if !(1..=100).contains(&pgs_iterations) {
            return Err(c.err(
                "sim.pgs_iterations",
                format!("must be between 1 and 100 (got {pgs_iterations})"),
            ));
        }
        let contact = match (s.contact_frequency_hz, s.contact_damping_ratio) {
            (None, None) => None,
            (hz, zeta) => Some(ContactSoftness {
                frequency_hz: c.range(
                    "sim.contact_frequency_hz",
                    hz.unwrap_or(RAPIER_CONTACT_HZ),
                    0.0,
                    true,
                    1.0e5,
                    "give the contact's natural frequency in Hz (Rapier's default is 60)",
                )?,
                damping_ratio: c.range(
                    "sim.contact_damping_ratio",
                    zeta.unwrap_or(RAPIER_CONTACT_DAMPING_RATIO),
                    0.0,
                    false,
                    1000.0,
                    "give a damping ratio of 0 or more (1 is critical damping; Rapier's default is 10)",
                )?,
            }),
        };
        let air_density = c.positive(
            "sim.air_density",
            s.air_density.unwrap_or(AIR_DENSITY),
            "air is about 1.2 kg/m³",
        )?;
        let engine = match &s.engine {
            None => Engine::Rapier,
            Some(name) => Engine::from_name(name).ok_or_else(|| {
                c.err(
                    "sim.engine",
                    format!("unknown engine `{name}`: use \"rapier\" or \"rod\""),
                )
            })?,
        };
        let chain_solver = match s.chain_solver.as_deref() {
            None | Some("planar") => ChainSolver::Planar,
            Some("rapier") => ChainSolver::Rapier,
            Some(name) => {
                return Err(c.err(
                    "sim.chain_solver",
                    format!(
                        "unknown chain solver `{name}`: use \"planar\" (jetflex's own, the default) or \"rapier\" (Rapier's multibody)"
                    ),
                ));
            }
        };
        let envelope = match &s.envelope {
            None => EnvelopeMode::Warn,
            Some(name) => EnvelopeMode::from_name(name).ok_or_else(|| {
                c.err(
                    "sim.envelope",
                    format!(
                        "unknown envelope mode `{name}`: use \"warn\" (run outside the measured flows and say so) or \"strict\" (refuse them)"
                    ),
                )
            })?,
        };
        let sim = SimParams {
            dt,
            duration,
            gravity,
            solver_iterations,
            pgs_iterations,
            contact,
            air_density,
            engine,
            chain_solver,
            envelope,
        };

        // [[actuator]]
        let count = file.actuators.len();
        if count > limits::MAX_ACTUATORS {
            return Err(c.err(
                "actuator",
                format!(
                    "{count} actuators is more than the {} one scene may hold: split them over several scenes",
                    limits::MAX_ACTUATORS
                ),
            ));
        }
        let segments: i64 = file
            .actuators
            .iter()
            .map(|a| {
                a.segments
                    .unwrap_or(DEFAULT_SEGMENTS as i64)
                    .clamp(0, MAX_SEGMENTS as i64)
            })
            .sum();
        if segments > limits::MAX_TOTAL_SEGMENTS as i64 {
            return Err(c.err(
                "actuator",
                format!(
                    "{segments} segments in all is more than the {} one scene may hold: use fewer segments per actuator or fewer actuators",
                    limits::MAX_TOTAL_SEGMENTS
                ),
            ));
        }
        let solid_count = file.bodies.len() + file.objects.len();
        if solid_count > limits::MAX_SOLIDS {
            return Err(c.err(
                "body",
                format!(
                    "{solid_count} bodies and objects is more than the {} one scene may hold",
                    limits::MAX_SOLIDS
                ),
            ));
        }
        if file.actuators.is_empty() {
            return Err(c.err("actuator", "the scene has no [[actuator]] table: add one, e.g. `[[actuator]]` with `preset = \"D\"` and `flow_lpm = 60`"));
        }
        let names: Vec<String> = file
            .actuators
            .iter()
            .enumerate()
            .map(|(i, a)| a.name.clone().unwrap_or_else(|| format!("actuator{i}")))
            .collect();
        let supplies = validate_supplies(&c, &file.supplies, &names)?;
        let solids = validate_solids(&c, &file.bodies, &file.objects, &names)?;
        let mut actuators = Vec::with_capacity(file.actuators.len());
        for (i, a) in file.actuators.iter().enumerate() {
            let feed = supplies.iter().enumerate().find_map(|(si, s)| {
                s.members.iter().find(|m| m.0 == i).map(|&(_, share)| {
                    (
                        m3s_to_lpm(s.flow_at(0.0) * share),
                        Feed { supply: si, share },
                    )
                })
            });
            let mount = match &a.body {
                None => None,
                Some(b) => Some(mount_of(&c, i, b, &solids)?),
            };
            let spec = validate_actuator(&c, i, a, &sim, feed, mount)?;
            if actuators.iter().any(|b: &ActuatorSpec| b.name == spec.name) {
                return Err(c.err(
                    &format!("actuator[{i}].name"),
                    format!(
                        "`{}` is used by another actuator: names must be unique",
                        spec.name
                    ),
                ));
            }
            actuators.push(spec);
        }

        let (ground, terrain) = super::terrain::validate(
            &c,
            path.parent().unwrap_or(Path::new(".")),
            file.ground.as_ref(),
            &file.obstacles,
            &names
                .iter()
                .cloned()
                .chain(solids.iter().map(|s| s.name.clone()))
                .collect::<Vec<_>>(),
        )?;
        let (mut actuators, mut solids, mut terrain) = (actuators, solids, terrain);
        if let Some(g) = ground.filter(|g| g.slope != 0.0 && g.scene_on_slope) {
            // The scene as written, stood on the slope.
            super::terrain::rotate_contents(
                &mut actuators,
                &mut solids,
                &mut terrain,
                g.plane().rotation(),
                DVec3::new(0.0, g.y, 0.0),
            );
        }
        super::overlap::check_start(&c, &actuators, &solids, ground.as_ref(), &terrain)?;
        let render = validate_render(&c, &file.render, &actuators, &solids, ground.as_ref())?;
        Ok(Scene {
            name,
            path: path.to_path_buf(),
            sim,
            actuators,
            render,
            supplies,
            ground,
            terrain,
            solids,
        })
    }
}

fn validate_supplies(
    c: &Checker,
    files: &[SupplyFile],
    names: &[String],
) -> Result<Vec<SupplySpec>> {
    let mut out: Vec<SupplySpec> = Vec::with_capacity(files.len());
    for (i, sf) in files.iter().enumerate() {
        let f = |k: &str| format!("supply[{i}].{k}");
        let name = sf.name.clone().unwrap_or_else(|| format!("supply{i}"));
        let schedule: Vec<(f64, f64)> =
            match (&sf.flow_lpm, &sf.schedule) {
                (Some(_), Some(_)) => {
                    return Err(c.err(
                        &f("schedule"),
                        "and flow_lpm are both set: give a constant flow_lpm or a schedule",
                    ));
                }
                (None, None) => return Err(c.err(
                    &f("flow_lpm"),
                    "is missing: give the total flow in L/min, or a schedule [[t_s, flow_lpm], …]",
                )),
                (Some(q), None) => vec![(0.0, *q)],
                (None, Some(pts)) => pts.iter().map(|&[t, q]| (t, q)).collect(),
            };
        if schedule.is_empty() {
            return Err(c.err(
                &f("schedule"),
                "is empty: give at least one [t_s, flow_lpm] point",
            ));
        }
        for (k, &(t, q)) in schedule.iter().enumerate() {
            if !(t.is_finite() && t >= 0.0) {
                return Err(c.err(
                    &f("schedule"),
                    format!("point {k}: time {t} s must be finite and ≥ 0"),
                ));
            }
            if k > 0 && t <= schedule[k - 1].0 {
                return Err(c.err(
                    &f("schedule"),
                    format!(
                        "times must be strictly increasing (point {k} at {t} s is not after {} s)",
                        schedule[k - 1].0
                    ),
                ));
            }
            if !(q.is_finite() && (0.0..=20_000.0).contains(&q)) {
                let field = if sf.schedule.is_some() {
                    f("schedule")
                } else {
                    f("flow_lpm")
                };
                return Err(c.err(
                    &field,
                    format!("flow {q} L/min must be between 0 and 20000"),
                ));
            }
        }
        if sf.actuators.is_empty() {
            return Err(c.err(
                &f("actuators"),
                "is empty: name the actuators this supply feeds",
            ));
        }
        let weights = match &sf.weights {
            None => vec![1.0; sf.actuators.len()],
            Some(w) if w.len() != sf.actuators.len() => {
                return Err(c.err(
                    &f("weights"),
                    format!(
                        "has {} weights for {} actuators: give one per actuator",
                        w.len(),
                        sf.actuators.len()
                    ),
                ));
            }
            Some(w) => w.clone(),
        };
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
            return Err(c.err(&f("weights"), format!("must all be ≥ 0 (got {w})")));
        }
        let total: f64 = weights.iter().sum();
        if total <= 0.0 {
            return Err(c.err(
                &f("weights"),
                "are all zero: at least one actuator must get air",
            ));
        }
        let mut members = Vec::with_capacity(weights.len());
        for (a, w) in sf.actuators.iter().zip(&weights) {
            let Some(idx) = names.iter().position(|n| n == a) else {
                return Err(c.err(
                    &f("actuators"),
                    format!(
                        "names `{a}`, which is not an actuator of this scene (actuators: {})",
                        names.join(", ")
                    ),
                ));
            };
            if members.iter().any(|m: &(usize, f64)| m.0 == idx)
                || out.iter().any(|s| s.members.iter().any(|m| m.0 == idx))
            {
                return Err(c.err(
                    &f("actuators"),
                    format!("`{a}` is fed twice: an actuator takes air from one supply, once"),
                ));
            }
            members.push((idx, w / total));
        }
        out.push(SupplySpec {
            name,
            schedule: schedule
                .into_iter()
                .map(|(t, q)| (t, lpm_to_m3s(q)))
                .collect(),
            members,
        });
    }
    Ok(out)
}

/// `[[body]]` then `[[object]]` tables → solids (bodies first).
fn validate_solids(
    c: &Checker,
    bodies: &[SolidFile],
    objects: &[SolidFile],
    actuator_names: &[String],
) -> Result<Vec<SolidSpec>> {
    let mut out: Vec<SolidSpec> = Vec::with_capacity(bodies.len() + objects.len());
    let tables = bodies
        .iter()
        .enumerate()
        .map(|(i, f)| (Role::Body, i, f))
        .chain(
            objects
                .iter()
                .enumerate()
                .map(|(i, f)| (Role::Object, i, f)),
        );
    for (role, i, sf) in tables {
        let t = role.table();
        let f = |k: &str| format!("{t}[{i}].{k}");
        let name = sf.name.clone().unwrap_or_else(|| format!("{t}{i}"));
        check_name(c, &f("name"), &name)?;
        if actuator_names.contains(&name) || out.iter().any(|s| s.name == name) {
            return Err(c.err(
                &f("name"),
                format!(
                    "`{name}` is already used: actuators, bodies and objects need unique names"
                ),
            ));
        }
        let shape_name = sf.shape.as_deref().unwrap_or("box");
        let unused = |key: &str, set: bool| -> Result<()> {
            if set {
                Err(c.err(&f(key), format!("is not used by a {shape_name}: remove it")))
            } else {
                Ok(())
            }
        };
        let mm = |key: &str, v: Option<f64>| -> Result<f64> {
            let v = v.ok_or_else(|| {
                c.err(&f(key), format!("is missing: a {shape_name} needs `{key}`"))
            })?;
            Ok(c.range(&f(key), v, 0.0, true, 5000.0, "a size in millimetres")? * 1e-3)
        };
        let shape = match (role, shape_name) {
            (_, "box") => {
                unused("radius_mm", sf.radius_mm.is_some())?;
                unused("length_mm", sf.length_mm.is_some())?;
                let size = sf.size_mm.ok_or_else(|| {
                    c.err(
                        &f("size_mm"),
                        "is missing: a box needs `size_mm = [x, y, z]` (full side lengths, mm)",
                    )
                })?;
                if !size
                    .iter()
                    .all(|v| v.is_finite() && *v > 0.0 && *v <= 5000.0)
                {
                    return Err(c.err(
                        &f("size_mm"),
                        format!("must be three side lengths > 0 and ≤ 5000 mm (got {size:?})"),
                    ));
                }
                Shape::Box {
                    half_extents: DVec3::from_array(size) * 0.5e-3,
                }
            }
            (Role::Body, "capsule") => {
                unused("size_mm", sf.size_mm.is_some())?;
                Shape::Capsule {
                    radius: mm("radius_mm", sf.radius_mm)?,
                    half_length: 0.5 * mm("length_mm", sf.length_mm)?,
                }
            }
            (Role::Object, "sphere") => {
                unused("size_mm", sf.size_mm.is_some())?;
                unused("length_mm", sf.length_mm.is_some())?;
                Shape::Sphere {
                    radius: mm("radius_mm", sf.radius_mm)?,
                }
            }
            (Role::Body, other) => {
                return Err(c.err(
                    &f("shape"),
                    format!("unknown body shape `{other}`: use \"box\" or \"capsule\""),
                ));
            }
            (Role::Object, other) => {
                return Err(c.err(
                    &f("shape"),
                    format!("unknown object shape `{other}`: use \"box\" or \"sphere\""),
                ));
            }
        };
        let mass_g = sf.mass_g.ok_or_else(|| {
            c.err(
                &f("mass_g"),
                "is missing: give the mass in grams (density is uniform)",
            )
        })?;
        let mass = c.range(&f("mass_g"), mass_g, 0.0, true, 1.0e6, "the mass in grams")? * 1e-3;
        out.push(SolidSpec {
            name,
            role,
            index: i,
            shape,
            mass,
            position: c.position_mm(
                &f("position_mm"),
                sf.position_mm,
                "is missing: give the initial centre [x, y, z] in mm (Y up)",
            )?,
            rotation: c.rotation_deg(&f("rotation_deg"), sf.rotation_deg)?,
            friction: c.friction(&f("friction"), sf.friction, 0.6)?,
            restitution: c.restitution(&f("restitution"), sf.restitution)?,
            forward: c.direction(&f("forward"), sf.forward.unwrap_or([1.0, 0.0, 0.0]))?,
            spawn_at: match (role, sf.spawn_at_s) {
                (_, None) => None,
                (Role::Body, Some(_)) => {
                    return Err(c.err(
                        &f("spawn_at_s"),
                        "is for [[object]] tables: a body carries actuators from t = 0; remove it",
                    ));
                }
                (Role::Object, Some(t)) => Some(c.range(
                    &f("spawn_at_s"),
                    t,
                    0.0,
                    false,
                    1.0e6,
                    "the time the object appears (s)",
                )?),
            },
        });
    }
    Ok(out)
}

/// `actuator[i].body = "name"` → the index of that `[[body]]` among the solids.
fn mount_of(c: &Checker, i: usize, name: &str, solids: &[SolidSpec]) -> Result<(usize, SolidSpec)> {
    let field = format!("actuator[{i}].body");
    match solids.iter().position(|s| s.name == name) {
        Some(k) if solids[k].role == Role::Body => Ok((k, solids[k].clone())),
        Some(_) => Err(c.err(
            &field,
            format!("names `{name}`, an [[object]]: actuators are mounted on [[body]] tables"),
        )),
        None => {
            let bodies: Vec<&str> = solids
                .iter()
                .filter(|s| s.role == Role::Body)
                .map(|s| s.name.as_str())
                .collect();
            Err(c.err(
                &field,
                if bodies.is_empty() {
                    format!("names `{name}`, but the scene has no [[body]]: add one, or remove `body` for a fixed base")
                } else {
                    format!(
                        "names `{name}`, which is not a [[body]] of this scene (bodies: {})",
                        bodies.join(", ")
                    )
                },
            ))
        }
    }
}

/// Names become CSV columns and file names: ASCII letters, digits, `_` and `-`.
pub(super) fn check_name(c: &Checker, field: &str, name: &str) -> Result<()> {
    if name.is_empty()
        || !name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
    {
        return Err(c.err(field, format!("`{name}` must be non-empty ASCII letters, digits, `_` or `-` (it names CSV columns)")));
    }
    Ok(())
}

/// A parse error of scene text: with the field's name where the error points at a value or key
/// (a wrong type, an unknown field), else the parser's message at its line and column.
pub(crate) fn syntax_error(path: &Path, src: &str, e: &toml::de::Error) -> Error {
    let location = e.span().map(|s| location_of(src, s.start));
    let message = one_line(e.message());
    match e.span().and_then(|s| super::locate::field_at(src, s.start)) {
        Some(field) => Error::SceneField {
            path: path.to_path_buf(),
            field,
            location,
            message,
        },
        None => Error::SceneSyntax {
            path: path.to_path_buf(),
            location,
            message,
        },
    }
}

fn check_arg(arg: &'static str, v: f64, lo: f64, hi: f64, why: &str) -> Result<f64> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err(Error::BadArgument {
            arg,
            message: format!("must be > {lo} and ≤ {hi} (got {v}): {why}"),
        })
    }
}

/// The first line of a parser message (toml's messages may carry a snippet).
fn one_line(msg: &str) -> String {
    msg.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(src: &str) -> Result<Scene> {
        Scene::parse(Path::new("t.toml"), src, &Overrides::default())
    }

    #[test]
    fn preset_with_override() {
        let s = parse("[[actuator]]\npreset = \"B\"\nflow_lpm = 40\nstiffness = 0.03\n").unwrap();
        let a = &s.actuators[0];
        assert_eq!(a.params.stiffness, 0.03);
        assert_eq!(a.params.inertia, 4.03e-5);
        assert!((a.flow - 40.0e-3 / 60.0).abs() < 1e-15);
        assert_eq!(a.segments, DEFAULT_SEGMENTS);
        assert!((a.initial_angle - 1.0).abs() < 1e-12);
    }

    #[test]
    fn unknown_field_names_line() {
        let e =
            parse("[[actuator]]\npreset = \"B\"\nflow_lpm = 40\nstifness = 0.03\n").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("t.toml:4:"), "{msg}");
        assert!(msg.contains("stifness"), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");
    }

    #[test]
    fn negative_stiffness_names_field_and_line() {
        let e =
            parse("[[actuator]]\npreset = \"B\"\nflow_lpm = 40\nstiffness = -0.03\n").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("t.toml:4:1: field `actuator[0].stiffness`"),
            "{msg}"
        );
    }

    #[test]
    fn the_contact_fields_set_both_or_keep_rapiers_other_default() {
        let a = "[[actuator]]\npreset = \"A\"\nflow_lpm = 30\n";
        assert_eq!(parse(a).unwrap().sim.contact, None);
        let s = parse(&format!("[sim]\ncontact_frequency_hz = 500\n{a}")).unwrap();
        assert_eq!(
            s.sim.contact,
            Some(ContactSoftness {
                frequency_hz: 500.0,
                damping_ratio: RAPIER_CONTACT_DAMPING_RATIO
            })
        );
        let s = parse(&format!("[sim]\ncontact_damping_ratio = 1\n{a}")).unwrap();
        assert_eq!(s.sim.contact.unwrap().frequency_hz, RAPIER_CONTACT_HZ);
        // What a field left out keeps is Rapier's own default for contacts with fixed bodies.
        let rapier = rapier3d::prelude::SpringCoefficients::<f32>::contact_static_defaults();
        assert_eq!(rapier.natural_frequency as f64, RAPIER_CONTACT_HZ);
        assert_eq!(rapier.damping_ratio as f64, RAPIER_CONTACT_DAMPING_RATIO);
        for (field, value) in [
            ("contact_frequency_hz", "0"),
            ("contact_frequency_hz", "-5"),
            ("contact_frequency_hz", "1e9"),
            ("contact_damping_ratio", "-1"),
            ("contact_damping_ratio", "nan"),
        ] {
            let e = parse(&format!("[sim]\n{field} = {value}\n{a}")).unwrap_err();
            let msg = e.to_string();
            assert!(
                msg.starts_with(&format!("t.toml:2:1: field `sim.{field}`")),
                "{msg}"
            );
            assert!(!msg.contains('\n'), "{msg}");
        }
    }

    #[test]
    fn explicit_without_preset_needs_every_field() {
        let e = parse("[[actuator]]\nflow_lpm = 40\nlength_mm = 100\n").unwrap_err();
        assert!(e.to_string().contains("actuator[0].inertia"), "{e}");
    }

    #[test]
    fn bad_overrides_are_argument_errors() {
        let ov = Overrides {
            segments: Some(0),
            ..Default::default()
        };
        let e = Scene::parse(
            Path::new("t.toml"),
            "[[actuator]]\npreset=\"A\"\nflow_lpm=30\n",
            &ov,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                Error::BadArgument {
                    arg: "--segments",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn unknown_engine_and_bad_stall_band_name_their_fields() {
        let e = parse("[sim]\nengine = \"mujoco\"\n[[actuator]]\npreset=\"A\"\nflow_lpm=30\n")
            .unwrap_err();
        assert!(
            e.to_string().starts_with("t.toml:2:1: field `sim.engine`"),
            "{e}"
        );
        let e = parse("[[actuator]]\npreset=\"A\"\nflow_lpm=30\nstall_band_lpm = [50, 40]\n")
            .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("t.toml:4:1: field `actuator[0].stall_band_lpm`"),
            "{e}"
        );
        let s = parse("[sim]\nengine = \"rod\"\n[[actuator]]\npreset=\"A\"\nflow_lpm=30\nstall_band_lpm = [40, 50]\n").unwrap();
        assert_eq!(s.sim.engine, Engine::Rod);
        assert!(s.actuators[0].stall_band.is_some());
    }

    #[test]
    fn bend_normal_parallel_to_axis_is_rejected() {
        let e = parse("[[actuator]]\npreset=\"A\"\nflow_lpm=30\naxis=[0,1,0]\n").unwrap_err();
        assert!(e.to_string().contains("bend_normal"), "{e}");
    }
}
