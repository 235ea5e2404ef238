//! `[ground]` and `[[obstacle]]`, validated: the ground plane (height, tilt, uphill), and the
//! static terrain on it (a heightfield from a PNG or generated rough ground, stairs,
//! obstacles) as [`TerrainPiece`]s in SI units.

use std::path::Path;
use std::sync::Arc;

use glam::{DQuat, DVec3};

use super::file::{GroundFile, ObstacleFile};
use super::validate::{Checker, check_name};
use crate::error::Result;
use crate::terrain::{
    GroundPlane, SLAB_HALF_SIDE, Surface, TerrainPiece, TerrainShape, heightmap, rough,
};

/// Most obstacles in one scene.
pub const MAX_OBSTACLES: usize = 256;
/// Most steps of a stair.
pub const MAX_STEPS: i64 = 100;
/// Steepest ground (degrees, exclusive).
pub const MAX_SLOPE_DEG: f64 = 60.0;
/// How far a heightfield's skirt reaches under its border (m): see
/// [`crate::terrain::HeightGrid::with_skirt`].
pub const SKIRT_DEPTH: f64 = 2.0e-3;
/// Cells the skirt descends over.
pub const SKIRT_RINGS: usize = 16;
/// Largest terrain extent along a side (mm): the ground slab's side.
const MAX_EXTENT_MM: f64 = 2.0 * SLAB_HALF_SIDE * 1e3;

/// Turns everything a scene places (actuators, solids, terrain pieces) by `r` about `pivot`:
/// a scene tilted onto its slope, or turned to another heading. Directions in the solids' own
/// frames (`forward`) turn with them.
pub(crate) fn rotate_contents(
    actuators: &mut [super::ActuatorSpec],
    solids: &mut [super::SolidSpec],
    terrain: &mut [TerrainPiece],
    r: DQuat,
    pivot: DVec3,
) {
    for a in actuators {
        a.base = pivot + r * (a.base - pivot);
        a.axis = r * a.axis;
        a.normal = r * a.normal;
    }
    for b in solids {
        b.position = pivot + r * (b.position - pivot);
        b.rotation = r * b.rotation;
    }
    for p in terrain {
        p.position = pivot + r * (p.position - pivot);
        p.rotation = r * p.rotation;
    }
}

/// The ground, validated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundSpec {
    /// Height of the plane over the origin (m).
    pub y: f64,
    /// Friction coefficient (of the plane and of the ground's heightfield or steps).
    pub friction: f64,
    /// Restitution.
    pub restitution: f64,
    /// Tilt (rad), 0 for a horizontal plane.
    pub slope: f64,
    /// Horizontal unit vector the plane rises along (and stairs climb).
    pub uphill: DVec3,
    /// The scene as written stands on the slope (`ground.scene_on_slope`).
    pub scene_on_slope: bool,
}

impl GroundSpec {
    /// The plane.
    pub fn plane(&self) -> GroundPlane {
        GroundPlane {
            y: self.y,
            slope: self.slope,
            uphill: self.uphill,
        }
    }
}

/// The ground and the terrain pieces of a scene file (`dir`: the scene file's folder, for a
/// heightfield's PNG).
pub(super) fn validate(
    c: &Checker,
    dir: &Path,
    ground: Option<&GroundFile>,
    obstacles: &[ObstacleFile],
    names: &[String],
) -> Result<(Option<GroundSpec>, Vec<TerrainPiece>)> {
    let mut pieces = Vec::new();
    let ground = match ground {
        None => None,
        Some(g) => Some(validate_ground(c, dir, g, &mut pieces)?),
    };
    if obstacles.len() > MAX_OBSTACLES {
        return Err(c.err(
            "obstacle",
            format!(
                "{} obstacles: at most {MAX_OBSTACLES} (merge small ones into a heightfield)",
                obstacles.len()
            ),
        ));
    }
    let mut seen: Vec<String> = Vec::new();
    for (i, o) in obstacles.iter().enumerate() {
        let piece = validate_obstacle(c, i, o, ground.as_ref())?;
        let name = o.name.clone().unwrap_or_else(|| format!("obstacle{i}"));
        if names.contains(&name) || seen.contains(&name) {
            return Err(c.err(
                &format!("obstacle[{i}].name"),
                format!(
                    "`{name}` is already used: actuators, bodies, objects and obstacles need unique names"
                ),
            ));
        }
        seen.push(name);
        pieces.push(piece);
    }
    Ok((ground, pieces))
}

fn mm_pair(c: &Checker, field: &str, v: [f64; 2], lo_open: bool, hi: f64) -> Result<[f64; 2]> {
    for x in v {
        c.range(
            field,
            x,
            if lo_open { 0.0 } else { -hi },
            lo_open,
            hi,
            "millimetres",
        )
        .map_err(|_| {
            c.err(
                field,
                format!(
                    "must be two {} ≤ {hi} mm (got {v:?})",
                    if lo_open {
                        "sizes > 0 and"
                    } else {
                        "coordinates within ±"
                    }
                ),
            )
        })?;
    }
    Ok([v[0] * 1e-3, v[1] * 1e-3])
}

fn validate_ground(
    c: &Checker,
    dir: &Path,
    g: &GroundFile,
    pieces: &mut Vec<TerrainPiece>,
) -> Result<GroundSpec> {
    let y_mm = g.y_mm.unwrap_or(0.0);
    c.coordinates("ground.y_mm", [0.0, y_mm, 0.0])?;
    let y = y_mm * 1e-3;
    let friction = c.friction("ground.friction", g.friction, 0.8)?;
    let restitution = c.restitution("ground.restitution", g.restitution)?;
    let slope_deg = g.slope_deg.unwrap_or(0.0);
    if !(slope_deg.is_finite() && (0.0..MAX_SLOPE_DEG).contains(&slope_deg)) {
        return Err(c.err(
            "ground.slope_deg",
            format!(
                "must be ≥ 0 and < {MAX_SLOPE_DEG}° (got {slope_deg}): the tilt of the ground, rising along `uphill`"
            ),
        ));
    }
    let uphill = match g.uphill {
        None => DVec3::X,
        Some(u) => {
            let d = DVec3::from_array(u);
            if !d.is_finite() || d.y != 0.0 || d.length() < 1e-9 {
                return Err(c.err(
                    "ground.uphill",
                    format!(
                        "must be a horizontal direction [x, 0, z], not zero (got {u:?}): the way the ground rises"
                    ),
                ));
            }
            d.normalize()
        }
    };
    let shapes = [
        ("heightfield", g.heightfield.is_some()),
        ("rough", g.rough.is_some()),
        ("stairs", g.stairs.is_some()),
    ];
    let on: Vec<&str> = shapes.iter().filter(|s| s.1).map(|s| s.0).collect();
    if on.len() > 1 {
        return Err(c.err(
            &format!("ground.{}", on[1]),
            format!(
                "and ground.{} are both set: give the ground one of heightfield, rough or stairs",
                on[0]
            ),
        ));
    }
    if let (Some(kind), true) = (on.first(), slope_deg > 0.0) {
        return Err(c.err(
            &format!("ground.{kind}"),
            "stands on a horizontal ground: set ground.slope_deg = 0, or drop the tilt into the heightfield itself",
        ));
    }
    let centre = |field: &str, v: Option<[f64; 2]>| -> Result<[f64; 2]> {
        mm_pair(
            c,
            field,
            v.unwrap_or([0.0, 0.0]),
            false,
            MAX_EXTENT_MM / 2.0,
        )
    };
    if let Some(h) = &g.heightfield {
        let png = h.png.as_deref().ok_or_else(|| {
            c.err(
                "ground.heightfield.png",
                "is missing: give a grayscale PNG, relative to the scene file",
            )
        })?;
        let size = h.size_mm.ok_or_else(|| {
            c.err(
                "ground.heightfield.size_mm",
                "is missing: give its extent [x, z] in mm",
            )
        })?;
        let [sx, sz] = mm_pair(c, "ground.heightfield.size_mm", size, true, MAX_EXTENT_MM)?;
        let height = h.height_mm.ok_or_else(|| {
            c.err(
                "ground.heightfield.height_mm",
                "is missing: give the height of a white pixel in mm",
            )
        })?;
        let height = c.range(
            "ground.heightfield.height_mm",
            height,
            0.0,
            true,
            1000.0,
            "the height of a white pixel above the ground, in mm",
        )? * 1e-3;
        let [cx, cz] = centre("ground.heightfield.center_mm", h.center_mm)?;
        let grid = heightmap::from_png(&dir.join(png), sx, sz, height)
            .map_err(|e| c.err("ground.heightfield.png", e))?
            .with_skirt(SKIRT_DEPTH, SKIRT_RINGS);
        pieces.push(TerrainPiece {
            what: "the ground's heightfield".into(),
            field: "ground.heightfield".into(),
            shape: TerrainShape::Heightfield(Arc::new(grid)),
            position: DVec3::new(cx, y, cz),
            rotation: DQuat::IDENTITY,
            surface: Surface::Ground,
        });
    }
    if let Some(r) = &g.rough {
        let rms = r.rms_mm.ok_or_else(|| {
            c.err(
                "ground.rough.rms_mm",
                "is missing: give the RMS height in mm",
            )
        })?;
        let rms = c.range(
            "ground.rough.rms_mm",
            rms,
            0.0,
            true,
            100.0,
            "the RMS height in mm",
        )? * 1e-3;
        let corr = r.correlation_mm.ok_or_else(|| {
            c.err(
                "ground.rough.correlation_mm",
                "is missing: give the correlation length in mm",
            )
        })?;
        let corr = c.range(
            "ground.rough.correlation_mm",
            corr,
            0.0,
            true,
            10_000.0,
            "the distance over which heights correlate, in mm",
        )? * 1e-3;
        let seed = r.seed.unwrap_or(1);
        if seed < 0 {
            return Err(c.err(
                "ground.rough.seed",
                format!("must be an integer ≥ 0 (got {seed})"),
            ));
        }
        let [sx, sz] = mm_pair(
            c,
            "ground.rough.size_mm",
            r.size_mm.unwrap_or([1000.0, 1000.0]),
            true,
            MAX_EXTENT_MM,
        )?;
        let (nx, nz) = (rough::points_along(sx, corr), rough::points_along(sz, corr));
        if nx.max(nz) > rough::MAX_POINTS {
            return Err(c.err(
                "ground.rough.size_mm",
                format!(
                    "spans {:.0} correlation lengths: at most {:.0} (a grid of {} points a side); make it smaller or correlation_mm longer",
                    sx.max(sz) / corr,
                    (rough::MAX_POINTS - 1) as f64 / rough::CELLS_PER_CORRELATION,
                    rough::MAX_POINTS
                ),
            ));
        }
        let [cx, cz] = centre("ground.rough.center_mm", r.center_mm)?;
        let grid =
            rough::ground(rms, corr, seed as u64, sx, sz).with_skirt(SKIRT_DEPTH, SKIRT_RINGS);
        pieces.push(TerrainPiece {
            what: "the rough ground".into(),
            field: "ground.rough".into(),
            shape: TerrainShape::Heightfield(Arc::new(grid)),
            position: DVec3::new(cx, y, cz),
            rotation: DQuat::IDENTITY,
            surface: Surface::Ground,
        });
    }
    if let Some(s) = &g.stairs {
        let rise = s.rise_mm.ok_or_else(|| {
            c.err(
                "ground.stairs.rise_mm",
                "is missing: give the height of a step in mm",
            )
        })?;
        let rise = c.range(
            "ground.stairs.rise_mm",
            rise,
            0.0,
            true,
            500.0,
            "the height of a step in mm",
        )? * 1e-3;
        let tread = c.range(
            "ground.stairs.tread_mm",
            s.tread_mm.unwrap_or(50.0),
            0.0,
            true,
            5000.0,
            "the depth of a step in mm",
        )? * 1e-3;
        let count = s.count.unwrap_or(1);
        if !(1..=MAX_STEPS).contains(&count) {
            return Err(c.err(
                "ground.stairs.count",
                format!("must be 1 to {MAX_STEPS} steps (got {count})"),
            ));
        }
        let start = s.start_mm.unwrap_or(100.0);
        c.coordinates("ground.stairs.start_mm", [start, 0.0, 0.0])?;
        let start = start * 1e-3;
        let width = c.range(
            "ground.stairs.width_mm",
            s.width_mm.unwrap_or(2000.0),
            0.0,
            true,
            MAX_EXTENT_MM,
            "the width across the stairs in mm",
        )? * 1e-3;
        let top = start + count as f64 * tread;
        if top >= SLAB_HALF_SIDE {
            return Err(c.err(
                "ground.stairs.start_mm",
                format!(
                    "puts the top step {top:.1} m out: the ground ends at {SLAB_HALF_SIDE} m; start nearer or use fewer steps"
                ),
            ));
        }
        let turn = DQuat::from_rotation_arc(DVec3::X, uphill);
        for k in 1..=count {
            // Step k: from its riser to the ground's edge, k rises high.
            let near = start + (k - 1) as f64 * tread;
            let far = SLAB_HALF_SIDE;
            let height = k as f64 * rise;
            let along = 0.5 * (near + far);
            pieces.push(TerrainPiece {
                what: format!("step {k} of the stairs"),
                field: "ground.stairs".into(),
                shape: TerrainShape::Box {
                    half_extents: DVec3::new(0.5 * (far - near), 0.5 * height, 0.5 * width),
                },
                position: DVec3::new(0.0, y + 0.5 * height, 0.0) + uphill * along,
                rotation: turn,
                surface: Surface::Ground,
            });
        }
    }
    Ok(GroundSpec {
        y,
        friction,
        restitution,
        slope: slope_deg.to_radians(),
        uphill,
        scene_on_slope: g.scene_on_slope.unwrap_or(true),
    })
}

fn validate_obstacle(
    c: &Checker,
    i: usize,
    o: &ObstacleFile,
    ground: Option<&GroundSpec>,
) -> Result<TerrainPiece> {
    let f = |k: &str| format!("obstacle[{i}].{k}");
    let name = o.name.clone().unwrap_or_else(|| format!("obstacle{i}"));
    check_name(c, &f("name"), &name)?;
    let shape_name = o.shape.as_deref().unwrap_or("box");
    let unused = |key: &str, set: bool| -> Result<()> {
        if set {
            Err(c.err(&f(key), format!("is not used by a {shape_name}: remove it")))
        } else {
            Ok(())
        }
    };
    let mm = |key: &str, v: Option<f64>| -> Result<f64> {
        let v =
            v.ok_or_else(|| c.err(&f(key), format!("is missing: a {shape_name} needs `{key}`")))?;
        Ok(c.range(&f(key), v, 0.0, true, 5000.0, "a size in millimetres")? * 1e-3)
    };
    let size = |what: &str| -> Result<DVec3> {
        let s = o.size_mm.ok_or_else(|| {
            c.err(
                &f("size_mm"),
                format!("is missing: a {shape_name} needs `size_mm = [{what}]` (mm)"),
            )
        })?;
        if !s.iter().all(|v| v.is_finite() && *v > 0.0 && *v <= 5000.0) {
            return Err(c.err(
                &f("size_mm"),
                format!("must be three lengths > 0 and ≤ 5000 mm (got {s:?})"),
            ));
        }
        Ok(DVec3::from_array(s) * 0.5e-3)
    };
    let shape = match shape_name {
        "box" => {
            unused("radius_mm", o.radius_mm.is_some())?;
            unused("height_mm", o.height_mm.is_some())?;
            TerrainShape::Box {
                half_extents: size("x, y, z")?,
            }
        }
        "ramp" => {
            unused("radius_mm", o.radius_mm.is_some())?;
            unused("height_mm", o.height_mm.is_some())?;
            TerrainShape::Ramp {
                half_extents: size("length, height, width")?,
            }
        }
        "cylinder" => {
            unused("size_mm", o.size_mm.is_some())?;
            TerrainShape::Cylinder {
                radius: mm("radius_mm", o.radius_mm)?,
                half_height: 0.5 * mm("height_mm", o.height_mm)?,
            }
        }
        other => {
            return Err(c.err(
                &f("shape"),
                format!("unknown obstacle shape `{other}`: use \"box\", \"cylinder\" or \"ramp\""),
            ));
        }
    };
    Ok(TerrainPiece {
        what: format!("obstacle `{name}`"),
        field: f("position_mm"),
        shape,
        position: c.position_mm(
            &f("position_mm"),
            o.position_mm,
            "is missing: give the centre [x, y, z] in mm (Y up)",
        )?,
        rotation: c.rotation_deg(&f("rotation_deg"), o.rotation_deg)?,
        surface: Surface::Obstacle {
            friction: c.friction(
                &f("friction"),
                o.friction,
                ground.map_or(0.8, |g| g.friction),
            )?,
            restitution: c.restitution(&f("restitution"), o.restitution)?,
        },
    })
}

/// What `jetflex check` says of a scene's ground and terrain, one line each (none without).
pub fn describe(ground: Option<&GroundSpec>, terrain: &[TerrainPiece]) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(g) = ground {
        let tilt = if g.slope == 0.0 {
            "level".to_string()
        } else {
            format!(
                "tilted {:.1}° rising toward [{:.2}, 0, {:.2}]{}",
                g.slope.to_degrees(),
                g.uphill.x,
                g.uphill.z,
                if g.scene_on_slope {
                    ", the scene standing on it"
                } else {
                    ", the scene in world coordinates"
                }
            )
        };
        out.push(format!(
            "ground       y = {:.1} mm, {tilt}, friction {}, restitution {}",
            g.y * 1e3,
            g.friction,
            g.restitution
        ));
    }
    for p in terrain {
        let (lo, hi) = p.y_range();
        let size = match &p.shape {
            TerrainShape::Box { half_extents: h } | TerrainShape::Ramp { half_extents: h } => {
                format!(
                    "{} × {} × {} mm",
                    mm(2.0 * h.x),
                    mm(2.0 * h.y),
                    mm(2.0 * h.z)
                )
            }
            TerrainShape::Cylinder {
                radius,
                half_height,
            } => format!(
                "radius {} mm, {} mm high",
                mm(*radius),
                mm(2.0 * half_height)
            ),
            TerrainShape::Heightfield(g) => format!(
                "{} × {} points over {:.0} × {:.0} mm",
                g.ncols,
                g.nrows,
                g.size_x * 1e3,
                g.size_z * 1e3
            ),
        };
        let friction = match p.surface {
            Surface::Ground => String::new(),
            Surface::Obstacle { friction, .. } => format!(", friction {friction}"),
        };
        out.push(format!(
            "terrain      {}: {size}, y {} to {} mm{friction}",
            p.what,
            mm(lo),
            mm(hi)
        ));
    }
    out
}

/// A length (m) in millimetres with the decimals it needs: `49700`, `12.5`, `0.25`.
fn mm(v: f64) -> String {
    let x = v * 1e3;
    let d = if x.abs() >= 100.0 {
        0
    } else if x.abs() >= 1.0 {
        1
    } else {
        2
    };
    format!("{:.*}", d, x + 0.0)
}
