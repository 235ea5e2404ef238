//! The start-overlap check: no two things (actuator segments, fixed base blocks, bodies,
//! objects) may interpenetrate at t = 0, and nothing movable may start below the ground. Rapier
//! would push overlapping bodies apart explosively and the run would blow up later with a less
//! useful message; here the error names the field to change.
//!
//! The actuators' initial shape is rebuilt from the calibration's initial joint angles (the
//! same angles the physics applies), with parry3d doing the shape tests.

use glam::{DQuat, DVec3};
use parry3d::math::Pose;
use parry3d::shape::{Ball, Capsule, Cuboid, Shape as ParryShape};

use super::solid::{Shape, SolidSpec};
use super::terrain::GroundSpec;
use super::validate::{ActuatorSpec, Checker};
use crate::actuator::ChainCalibration;
use crate::error::Result;
use crate::terrain::TerrainPiece;

/// Interpenetration allowed at the start (m): resting contact is fine, overlap is not.
const TOLERANCE: f64 = 1.0e-4;

/// One box of an actuator, or a solid, at t = 0.
struct Item {
    /// What it is, for the check's exclusions.
    owner: Owner,
    /// Orientation; the position is `centre`, kept in f64 (parry3d is f32 here, so each pair is
    /// tested in a frame centred on one of its items, whatever the distance from the origin).
    rotation: DQuat,
    shape: Box<dyn ParryShape>,
    /// Bounding-sphere centre and radius, for a cheap rejection (m).
    centre: DVec3,
    radius: f64,
    /// Lowest world y of the shape (m).
    lowest: f64,
}

#[derive(Clone, Copy, PartialEq)]
enum Owner {
    /// A segment of actuator `i`.
    Segment(usize),
    /// The fixed base block of actuator `i`.
    Base(usize),
    /// Solid `i`.
    Solid(usize),
}

/// Centre and orientation of each segment of `a` at t = 0, base to tip (m).
fn initial_segments(a: &ActuatorSpec) -> Vec<(DVec3, DQuat)> {
    let cal = ChainCalibration::for_model(&a.params, &a.model, a.segments);
    let h = cal.segment_length;
    // The straight actuator's frame: x = axis, y = lateral, z = bending normal.
    let q0 = crate::frame::actuator_frame(a).as_dquat();
    let mut start = a.base;
    let mut phi = 0.0;
    cal.initial_joint_angles(a.initial_angle)
        .into_iter()
        .map(|q| {
            phi += q;
            let rot = DQuat::from_axis_angle(a.normal, phi) * q0;
            let dir = rot * DVec3::X;
            let centre = start + 0.5 * h * dir;
            start += h * dir;
            (centre, rot)
        })
        .collect()
}

/// An f32 pose at `c − origin`: small wherever the pair is, so f32 keeps its precision.
fn pose(c: DVec3, r: DQuat, origin: DVec3) -> Pose {
    Pose::from_parts((c - origin).as_vec3(), r.as_quat())
}

fn box_item(owner: Owner, c: DVec3, r: DQuat, half: DVec3) -> Item {
    let lowest = (0..8)
        .map(|k| {
            let s = DVec3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            (c + r * (half * s)).y
        })
        .fold(f64::INFINITY, f64::min);
    Item {
        owner,
        rotation: r,
        shape: Box::new(Cuboid::new(half.as_vec3())),
        centre: c,
        radius: half.length(),
        lowest,
    }
}

fn solid_item(i: usize, s: &SolidSpec) -> Item {
    let (c, r) = (s.position, s.rotation);
    match s.shape {
        Shape::Box { half_extents } => box_item(Owner::Solid(i), c, r, half_extents),
        Shape::Capsule {
            radius,
            half_length,
        } => {
            let end = r * DVec3::X * half_length;
            Item {
                owner: Owner::Solid(i),
                rotation: r,
                shape: Box::new(Capsule::new_x(half_length as f32, radius as f32)),
                centre: c,
                radius: half_length + radius,
                lowest: c.y - end.y.abs() - radius,
            }
        }
        Shape::Sphere { radius } => Item {
            owner: Owner::Solid(i),
            rotation: r,
            shape: Box::new(Ball::new(radius as f32)),
            centre: c,
            radius,
            lowest: c.y - radius,
        },
    }
}

/// Whether the pair may touch at the start without being an error.
fn exempt(a: Owner, b: Owner, actuators: &[ActuatorSpec]) -> bool {
    use Owner::*;
    let mounted_on = |i: usize, s: usize| actuators[i].mount == Some(s);
    match (a, b) {
        (Segment(i), Segment(j)) | (Segment(i), Base(j)) | (Base(j), Segment(i)) => i == j,
        // Fixed blocks never move.
        (Base(_), Base(_)) => true,
        // A leg starts on its own body's surface; the physics ignores that pair.
        (Segment(i), Solid(s)) | (Solid(s), Segment(i)) => mounted_on(i, s),
        _ => false,
    }
}

/// The field a user moves to separate `o`.
fn field_of(o: Owner, actuators: &[ActuatorSpec], solids: &[SolidSpec]) -> (String, String) {
    match o {
        Owner::Segment(i) | Owner::Base(i) => {
            // Mounted or not, `base_mm` places it (in its body's frame when mounted).
            (
                format!("actuator[{i}].base_mm"),
                format!("actuator `{}`", actuators[i].name),
            )
        }
        Owner::Solid(s) => (
            solids[s].field("position_mm"),
            format!("{} `{}`", solids[s].role.table(), solids[s].name),
        ),
    }
}

/// Fails with a field error if anything overlaps at t = 0.
pub(crate) fn check_start(
    c: &Checker,
    actuators: &[ActuatorSpec],
    solids: &[SolidSpec],
    ground: Option<&GroundSpec>,
    terrain: &[TerrainPiece],
) -> Result<()> {
    let mut items = Vec::new();
    for (i, a) in actuators.iter().enumerate() {
        let half = DVec3::new(
            0.5 * a.params.length / a.segments as f64,
            0.5 * a.thickness,
            0.5 * a.width,
        );
        for (centre, rot) in initial_segments(a) {
            items.push(box_item(Owner::Segment(i), centre, rot, half));
        }
        if a.mount.is_none() {
            let b = crate::frame::base_cuboid(a);
            items.push(box_item(
                Owner::Base(i),
                b.center.as_dvec3(),
                b.rotation.as_dquat(),
                b.half_extents.as_dvec3(),
            ));
        }
    }
    // An object that appears later is checked against nothing: what it lands among moves.
    for (i, s) in solids.iter().enumerate() {
        if s.spawn_at.is_none_or(|t| t == 0.0) {
            items.push(solid_item(i, s));
        }
    }

    if let Some(g) = ground.filter(|g| g.slope == 0.0) {
        for it in &items {
            if matches!(it.owner, Owner::Base(_)) {
                continue;
            }
            let depth = g.y - it.lowest;
            if depth > TOLERANCE {
                let (field, what) = field_of(it.owner, actuators, solids);
                return Err(c.err(
                    &field,
                    format!(
                        "{what} starts {:.1} mm below the ground (y = {:.1} mm): raise it",
                        depth * 1e3,
                        g.y * 1e3
                    ),
                ));
            }
        }
    }
    // A tilted ground: the slab under it, as a shape like any other.
    let slab = ground.filter(|g| g.slope != 0.0).map(|g| {
        let (centre, rotation) = g.plane().slab_pose();
        (
            format!("the ground (tilted {:.1}°)", g.slope.to_degrees()),
            centre,
            rotation,
            parry3d::shape::SharedShape::new(crate::terrain::GroundPlane::slab_shape()),
        )
    });
    let pieces = slab.into_iter().chain(
        terrain
            .iter()
            .map(|p| (p.what.clone(), p.position, p.rotation, p.parry_shape())),
    );
    for (what_piece, centre, rotation, shape) in pieces {
        // A face lying flush on a heightfield's cells is a degenerate contact for parry3d (a
        // box resting exactly on a flat heightfield reads as the box's whole height inside it):
        // heightfields are tested with the item lifted by the tolerance instead.
        let lift = if shape.as_heightfield().is_some() {
            DVec3::Y * TOLERANCE
        } else {
            DVec3::ZERO
        };
        let allowed = if lift == DVec3::ZERO { TOLERANCE } else { 0.0 };
        for it in &items {
            if matches!(it.owner, Owner::Base(_)) {
                continue;
            }
            // In a frame centred on the item, as for pairs of items.
            let hit = parry3d::query::contact(
                &pose(it.centre + lift, it.rotation, it.centre),
                it.shape.as_ref(),
                &pose(centre, rotation, it.centre),
                shape.as_ref(),
                0.0,
            )
            .ok()
            .flatten();
            // As for pairs of items: a penetration must also be an intersection (not tested
            // for a heightfield, whose flush contacts are handled by the lift).
            let intersects = || {
                lift != DVec3::ZERO
                    || parry3d::query::intersection_test(
                        &pose(it.centre, it.rotation, it.centre),
                        it.shape.as_ref(),
                        &pose(centre, rotation, it.centre),
                        shape.as_ref(),
                    )
                    .map_or(true, |i| i.intersecting)
            };
            if let Some(hit) = hit.filter(|h| (h.dist as f64) < -allowed && intersects()) {
                let (field, what) = field_of(it.owner, actuators, solids);
                // A heightfield's depth, by bisection on how far up the item must go to be
                // clear (parry's depth there is unreliable, as above); others, parry's.
                let depth = if lift == DVec3::ZERO {
                    -hit.dist as f64
                } else {
                    let touches = |up: f64| {
                        parry3d::query::contact(
                            &pose(it.centre + DVec3::Y * up, it.rotation, it.centre),
                            it.shape.as_ref(),
                            &pose(centre, rotation, it.centre),
                            shape.as_ref(),
                            0.0,
                        )
                        .ok()
                        .flatten()
                        .is_some_and(|h| h.dist < 0.0)
                    };
                    let (mut lo, mut hi) = (TOLERANCE, TOLERANCE + 2.0 * it.radius + 1.0);
                    for _ in 0..40 {
                        let mid = 0.5 * (lo + hi);
                        if touches(mid) {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    hi
                };
                return Err(c.err(
                    &field,
                    format!(
                        "{what} starts {:.1} mm inside {what_piece}: move it clear (a body starting inside terrain would be thrown out explosively)",
                        depth * 1e3
                    ),
                ));
            }
        }
    }

    for (ia, a) in items.iter().enumerate() {
        for b in &items[ia + 1..] {
            if exempt(a.owner, b.owner, actuators)
                || (a.centre - b.centre).length() > a.radius + b.radius
            {
                continue;
            }
            let hit = parry3d::query::contact(
                &pose(a.centre, a.rotation, a.centre),
                a.shape.as_ref(),
                &pose(b.centre, b.rotation, a.centre),
                b.shape.as_ref(),
                0.0,
            )
            .ok()
            .flatten();
            // parry3d's cuboid–cuboid `contact` reports a penetration for some separated pairs
            // in one argument order (the conveyor turned 9°: −2.2 mm one way, no contact the
            // other, no intersection): an overlap must also be an intersection.
            let intersects = || {
                parry3d::query::intersection_test(
                    &pose(a.centre, a.rotation, a.centre),
                    a.shape.as_ref(),
                    &pose(b.centre, b.rotation, a.centre),
                    b.shape.as_ref(),
                )
                .map_or(true, |i| i.intersecting)
            };
            if let Some(hit) = hit.filter(|h| (h.dist as f64) < -TOLERANCE && intersects()) {
                // Name the later thing in the file (solids come after actuators).
                let (field, what) = field_of(b.owner, actuators, solids);
                let (_, other) = field_of(a.owner, actuators, solids);
                return Err(c.err(
                    &field,
                    format!(
                        "{what} overlaps {other} by {:.1} mm at the start: move them apart (overlapping bodies would be pushed apart explosively)",
                        -hit.dist * 1e3
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// [`check_start`] on a validated scene, e.g. one turned to another heading after validation
/// (a `--spread` member): its errors name the fields, without a line.
pub(crate) fn recheck(scene: &super::Scene) -> Result<()> {
    let c = Checker::new(&scene.path, "");
    check_start(
        &c,
        &scene.actuators,
        &scene.solids,
        scene.ground.as_ref(),
        &scene.terrain,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bundled(name: &str) -> super::super::Scene {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name);
        super::super::Scene::load(&path, &Default::default()).unwrap()
    }

    #[test]
    fn a_bundled_rig_turned_to_any_heading_still_starts_clear() {
        // Turning the whole scene about the vertical moves nothing relative to anything else.
        for name in ["conveyor.toml", "quadruped.toml"] {
            let s = bundled(name);
            for deg in 0..360 {
                let mut t = s.clone();
                crate::spread::turn(&mut t, deg as f64);
                if let Err(e) = recheck(&t) {
                    panic!("{name} turned {deg}°: {e}");
                }
            }
        }
    }
}
