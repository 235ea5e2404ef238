//! Each frame's meshes, built on the CPU: checking the frame's values, building the meshes in
//! draw order, and the index range each pass draws.

use glam::{Quat, Vec3};

use super::error::RenderError;
use super::look::{
    BASE_SRGB, BODY_SRGB, GROUND_HALF_SIZE, JET_OPACITY, JET_SRGB, SOLID_BODY_SRGB,
    SOLID_OBJECT_SRGB, TINT_SRGB, TRAIL_LIFT, TRAIL_OPACITY, TRAIL_WIDTH, TRAIL_WIDTH_SHARE,
    ThemeLook, linear3,
};
use super::mesh::{self, BodyLook, BodyScratch, MeshData};
use crate::frame::{Camera, Cuboid, Frame, SolidRole, SolidShape, SolidView};

/// What one frame's mesh holds, as index ranges in draw order.
pub(super) struct MeshRanges {
    /// Shadow casters (bases, free bodies and objects, actuator bodies): indices
    /// `0..casters`.
    pub(super) casters: u32,
    /// The ground: `casters..ground`.
    pub(super) ground: u32,
    /// The trail (translucent): `ground..trail`.
    pub(super) trail: u32,
    /// The jet plumes (translucent): `trail..total`.
    pub(super) total: u32,
    /// Vertices of the shadow casters: `0..caster_vertices` (they come first).
    pub(super) caster_vertices: usize,
    /// Vertices of the ground: `caster_vertices..ground_vertices`; the trail's and the plumes'
    /// follow.
    pub(super) ground_vertices: usize,
}

fn finite_cuboid(c: &Cuboid, what: &dyn Fn() -> String) -> Result<(), RenderError> {
    if c.center.is_finite() && c.rotation.is_finite() && c.half_extents.is_finite() {
        Ok(())
    } else {
        Err(RenderError::BadFrame {
            reason: format!(
                "{} has a non-finite centre, rotation or size (centre {}, half extents {}): the simulation probably diverged",
                what(),
                c.center,
                c.half_extents
            ),
        })
    }
}

/// Checks solid `i`: finite pose, finite positive sizes.
fn check_solid(i: usize, s: &SolidView) -> Result<(), RenderError> {
    let role = match s.role {
        SolidRole::Body => "body",
        SolidRole::Object => "object",
    };
    if !(s.center.is_finite() && s.rotation.is_finite()) {
        return Err(RenderError::BadFrame {
            reason: format!(
                "solid {i} ({role}) has a non-finite centre or rotation (centre {}, rotation {}): the simulation probably diverged",
                s.center, s.rotation
            ),
        });
    }
    let positive = |x: f32| x.is_finite() && x > 0.0;
    let ok = match s.shape {
        SolidShape::Box { half_extents: h } => positive(h.x) && positive(h.y) && positive(h.z),
        SolidShape::Capsule {
            radius,
            half_length,
        } => positive(radius) && half_length.is_finite() && half_length >= 0.0,
        SolidShape::Sphere { radius } => positive(radius),
    };
    if ok {
        Ok(())
    } else {
        Err(RenderError::BadFrame {
            reason: format!(
                "solid {i} ({role}) has an unusable size ({:?}): half extents and radii must be finite and > 0, a capsule's half length finite and >= 0",
                s.shape
            ),
        })
    }
}

/// A unit quaternion from any finite one; a zero quaternion becomes the identity.
fn unit_rotation(q: Quat) -> Quat {
    let len = q.length();
    if len > 1e-12 { q / len } else { Quat::IDENTITY }
}

/// A jet checked and ready to draw: origin, unit direction, length, radius.
type CheckedJet = Option<(Vec3, Vec3, f32, f32)>;

/// Checks actuator `a`'s jet; `None` when there is nothing to see.
fn check_jet(a: usize, jet: Option<&crate::frame::JetView>) -> Result<CheckedJet, RenderError> {
    let Some(jet) = jet else { return Ok(None) };
    let finite = jet.origin.is_finite()
        && jet.direction.is_finite()
        && jet.length.is_finite()
        && jet.radius.is_finite();
    if !finite {
        return Err(RenderError::BadFrame {
            reason: format!(
                "the jet of actuator {a} has a non-finite origin, direction, length or radius: the simulation probably diverged"
            ),
        });
    }
    let dir_len = jet.direction.length();
    if dir_len.is_nan() || dir_len <= 1e-12 {
        return Err(RenderError::BadFrame {
            reason: format!(
                "the jet of actuator {a} has a zero direction: give a unit vector, or None for no jet"
            ),
        });
    }
    if jet.length <= 0.0 || jet.radius <= 0.0 {
        return Ok(None);
    }
    Ok(Some((
        jet.origin,
        jet.direction / dir_len,
        jet.length,
        jet.radius,
    )))
}

/// Builds the frame's meshes in draw order: shadow casters (bases, free bodies and objects,
/// actuator bodies), the ground, then the translucent trail and jet plumes.
pub(super) fn build_mesh(
    mesh: &mut MeshData,
    scratch: &mut BodyScratch,
    frame: &Frame,
    camera: &Camera,
    view_scale: f32,
    look: &ThemeLook,
    channel_tint: bool,
) -> Result<MeshRanges, RenderError> {
    mesh.clear();
    if let Some(y) = frame.ground_y.filter(|y| !y.is_finite()) {
        return Err(RenderError::BadFrame {
            reason: format!("ground_y is {y}: give a finite height or None"),
        });
    }
    for (i, b) in frame.bases.iter().enumerate() {
        finite_cuboid(b, &|| format!("base {i}"))?;
    }
    let mut jets = Vec::with_capacity(frame.actuators.len());
    for (a, act) in frame.actuators.iter().enumerate() {
        for (s, seg) in act.segments.iter().enumerate() {
            finite_cuboid(seg, &|| format!("segment {s} of actuator {a}"))?;
        }
        jets.push((
            check_jet(a, act.jet.as_ref())?,
            check_jet(a, act.counter_jet.as_ref())?,
        ));
    }
    for (i, s) in frame.solids.iter().enumerate() {
        check_solid(i, s)?;
    }
    if let Some((i, p)) = frame.trail.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(RenderError::BadFrame {
            reason: format!(
                "trail point {i} is {p}: give finite coordinates (the simulation probably diverged)"
            ),
        });
    }

    let base = linear3(BASE_SRGB);
    for b in &frame.bases {
        let c = Cuboid {
            rotation: unit_rotation(b.rotation),
            ..*b
        };
        mesh::push_box(mesh, &c, [base[0], base[1], base[2], 1.0], mesh::KIND_SOLID);
    }
    for s in &frame.solids {
        let c = linear3(match s.role {
            SolidRole::Body => SOLID_BODY_SRGB,
            SolidRole::Object => SOLID_OBJECT_SRGB,
        });
        let color = [c[0], c[1], c[2], 1.0];
        let rotation = unit_rotation(s.rotation);
        match s.shape {
            SolidShape::Box { half_extents } => {
                let b = Cuboid {
                    center: s.center,
                    rotation,
                    half_extents,
                };
                mesh::push_box(mesh, &b, color, mesh::KIND_FREE);
            }
            SolidShape::Capsule {
                radius,
                half_length,
            } => mesh::push_capsule(mesh, s.center, rotation, radius, half_length, color),
            SolidShape::Sphere { radius } => {
                mesh::push_capsule(mesh, s.center, rotation, radius, 0.0, color);
            }
        }
    }
    let tint_color = linear3(TINT_SRGB);
    let mut segments = Vec::new();
    for (a, (act, (jet, _))) in frame.actuators.iter().zip(&jets).enumerate() {
        segments.clear();
        segments.extend(act.segments.iter().map(|s| Cuboid {
            rotation: unit_rotation(s.rotation),
            ..*s
        }));
        let tint_side = match (channel_tint, jet, segments.last()) {
            (true, Some((_, dir, _, _)), Some(tip)) => {
                let side = dir.dot(tip.rotation * Vec3::Y);
                (side.abs() > 1e-3).then_some(side.signum())
            }
            _ => None,
        };
        let body = BodyLook {
            color: linear3(BODY_SRGB[a % BODY_SRGB.len()]),
            tint_side,
            tint_color,
        };
        mesh::push_body(mesh, scratch, &segments, &body);
    }
    let casters = mesh.indices.len() as u32;
    let caster_vertices = mesh.vertices.len();
    if let Some(y) = frame.ground_y {
        // Centred under the eye so the fogged edge is equally far in every direction.
        let center = Vec3::new(camera.position.x, y, camera.position.z);
        let g = linear3(look.ground);
        mesh::push_ground(
            mesh,
            center,
            view_scale * GROUND_HALF_SIZE,
            [g[0], g[1], g[2], 1.0],
        );
    }
    let ground = mesh.indices.len() as u32;
    let ground_vertices = mesh.vertices.len();
    if let Some(y) = frame.ground_y.filter(|_| frame.trail.len() >= 2) {
        let width = TRAIL_WIDTH.max(TRAIL_WIDTH_SHARE * view_scale);
        mesh::push_trail(
            mesh,
            &mut scratch.trail,
            &frame.trail,
            y + TRAIL_LIFT * width,
            0.5 * width,
            linear3(look.trail),
            TRAIL_OPACITY,
        );
    }
    let trail = mesh.indices.len() as u32;
    let jet = linear3(JET_SRGB);
    for &(origin, dir, length, radius) in jets.iter().flat_map(|(o, c)| o.iter().chain(c)) {
        mesh::push_plume(
            mesh,
            origin,
            dir,
            length,
            radius,
            [jet[0], jet[1], jet[2], JET_OPACITY],
        );
    }
    Ok(MeshRanges {
        casters,
        ground,
        trail,
        total: mesh.indices.len() as u32,
        caster_vertices,
        ground_vertices,
    })
}
