//! World-space meshes built on the CPU every frame: boxes, capsules and spheres, the ground
//! quad, the trail ribbon on it, the jet plumes and each actuator's smooth body (a rounded
//! rectangle swept along its segment chain).
//!
//! Triangles wind counter-clockwise seen from outside; normals point outwards.

use bytemuck::{Pod, Zeroable};
use glam::{Quat, Vec2, Vec3};

use crate::frame::Cuboid;

/// Lit solid (bases), flat shaded.
pub(crate) const KIND_SOLID: f32 = 0.0;
/// Ground plane (grid, fog).
pub(crate) const KIND_GROUND: f32 = 1.0;
/// Jet plume (translucent).
pub(crate) const KIND_JET: f32 = 2.0;
/// Actuator body (lit solid with faint grooves at the segment joints).
pub(crate) const KIND_BODY: f32 = 3.0;
/// Trail on the ground (translucent, fading towards its oldest end).
pub(crate) const KIND_TRAIL: f32 = 4.0;
/// Free body or loose object (box, capsule, sphere): lit like [`KIND_SOLID`], but its shadow
/// lookup stands off the surface by the filter radius, so the soft filter does not shadow the
/// surface itself (blotches on curved surfaces, mottling on faces the light grazes).
pub(crate) const KIND_FREE: f32 = 5.0;
/// Static terrain (see [`super::terrain`]): lit with its own normals, shadowed, with a grid
/// projected on each face; `extra.y` 1 for ground (fades with distance), 0 for an obstacle.
pub(crate) const KIND_TERRAIN: f32 = 6.0;

/// One mesh vertex, world space.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct Vertex {
    /// World position (m).
    pub position: [f32; 3],
    /// Unit outward normal.
    pub normal: [f32; 3],
    /// Linear colour and opacity.
    pub color: [f32; 4],
    /// x: kind; y: segment coordinate along a body (0 at the base, one per segment) or, for a
    /// jet, 0 at the nozzle and 1 at the open end, or, for a trail, 0 at its oldest end and 1
    /// at its newest; z: the body's segment count, or, for a trail, −1 on its right edge and
    /// +1 on its left (0 elsewhere); w: unused.
    pub extra: [f32; 4],
}

/// Vertices and triangle indices.
#[derive(Clone, Debug, Default)]
pub(crate) struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl MeshData {
    pub fn clear(&mut self) {
        self.vertices.clear();
        self.indices.clear();
    }

    fn next(&self) -> u32 {
        self.vertices.len() as u32
    }

    fn push(&mut self, position: Vec3, normal: Vec3, color: [f32; 4], extra: [f32; 4]) {
        self.vertices.push(Vertex {
            position: position.to_array(),
            normal: normal.to_array(),
            color,
            extra,
        });
    }
}

/// Slices around a jet plume.
pub(crate) const CONE_SLICES: u32 = 48;
/// Points on each rounded corner of the body's cross-section.
pub(crate) const CORNER_POINTS: u32 = 3;
/// Corner radius of the body's cross-section, as a share of its smaller half size.
const CORNER_SHARE: f32 = 0.35;
/// Rings per segment along the body.
pub(crate) const SUBDIVISIONS: u32 = 4;
/// Radius of the plume at the nozzle, as a share of its radius at the open end.
pub(crate) const PLUME_NOZZLE: f32 = 0.18;
/// Slices around the axis of a capsule or sphere.
pub(crate) const ROUND_SLICES: u32 = 24;
/// Stacks from pole to pole of a sphere (even: a capsule splits them at the equator).
pub(crate) const ROUND_STACKS: u32 = 16;
/// Longest a trail's corner may stretch its half width (miter limit).
const TRAIL_MITER_LIMIT: f32 = 2.0;

/// Appends an oriented box with flat faces, of vertex kind `kind` ([`KIND_SOLID`] or
/// [`KIND_FREE`]).
pub(crate) fn push_box(mesh: &mut MeshData, c: &Cuboid, color: [f32; 4], kind: f32) {
    // (normal, u, v) with u × v = normal, so (-u-v, +u-v, +u+v, -u+v) winds CCW from outside.
    let faces: [(Vec3, Vec3, Vec3); 6] = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
    ];
    let h = c.half_extents.abs();
    let extra = [kind, 0.0, 0.0, 0.0];
    for (n, u, v) in faces {
        let base = mesh.next();
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let local = (n + su * u + sv * v) * h;
            mesh.push(c.center + c.rotation * local, c.rotation * n, color, extra);
        }
        mesh.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
}

/// Appends a capsule (vertex kind [`KIND_FREE`]) along its local x (`rotation` unit): a cylinder of `half_length` each
/// side of `center` capped by hemispheres of `radius`, with smooth normals. `half_length` 0
/// gives a sphere.
pub(crate) fn push_capsule(
    mesh: &mut MeshData,
    center: Vec3,
    rotation: Quat,
    radius: f32,
    half_length: f32,
    color: [f32; 4],
) {
    let extra = [KIND_FREE, 0.0, 0.0, 0.0];
    let base = mesh.next();
    let half_stacks = ROUND_STACKS / 2;
    let mut rings = 0u32;
    // Rings from the −x pole to the +x pole; a capsule doubles the equator ring (one at each
    // end of the cylinder).
    for k in 0..=ROUND_STACKS {
        let phi = std::f32::consts::PI * (k as f32 / ROUND_STACKS as f32 - 0.5);
        let (sin, cos) = phi.sin_cos();
        let cos = if k == 0 || k == ROUND_STACKS {
            0.0
        } else {
            cos
        };
        let shifts: &[f32] = if k < half_stacks {
            &[-half_length]
        } else if k > half_stacks {
            &[half_length]
        } else if half_length > 0.0 {
            &[-half_length, half_length]
        } else {
            &[0.0]
        };
        for &shift in shifts {
            for j in 0..ROUND_SLICES {
                let theta = std::f32::consts::TAU * j as f32 / ROUND_SLICES as f32;
                let (st, ct) = theta.sin_cos();
                let normal = Vec3::new(sin, cos * ct, cos * st);
                let local = Vec3::new(shift, 0.0, 0.0) + normal * radius;
                mesh.push(center + rotation * local, rotation * normal, color, extra);
            }
            rings += 1;
        }
    }
    // With the rings running along +x and the slices turning from +y to +z, (a, b, c) winds
    // counter-clockwise seen from outside.
    for r in 0..rings - 1 {
        let (r0, r1) = (base + r * ROUND_SLICES, base + (r + 1) * ROUND_SLICES);
        for j in 0..ROUND_SLICES {
            let j1 = (j + 1) % ROUND_SLICES;
            let (a, b, c, d) = (r0 + j, r0 + j1, r1 + j1, r1 + j);
            mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
}

/// Appends a flat ribbon of half width `half_width` at height `y` along `points` (their x and
/// z; oldest first), facing +Y, with mitred corners. Consecutive points closer than a
/// thousandth of the width are merged; fewer than two distinct points draw nothing. Opacity
/// grows linearly with the distance along the path, from 0 at the oldest point to
/// `max_alpha` at the newest. `scratch` is reused between calls.
pub(crate) fn push_trail(
    mesh: &mut MeshData,
    scratch: &mut Vec<Vec2>,
    points: &[Vec3],
    y: f32,
    half_width: f32,
    color: [f32; 3],
    max_alpha: f32,
) {
    scratch.clear();
    let merge = 2e-3 * half_width;
    for p in points {
        let q = Vec2::new(p.x, p.z);
        if scratch.last().is_none_or(|&last| last.distance(q) > merge) {
            scratch.push(q);
        }
    }
    let pts = &scratch[..];
    let n = pts.len();
    if n < 2 {
        return;
    }
    let total: f32 = pts.windows(2).map(|w| w[0].distance(w[1])).sum();
    if !(total > 0.0 && total.is_finite()) {
        return;
    }
    // Side of segment i (along d = (dx, dz)): +Y × d = (dz, −dx) in (x, z).
    let side = |i: usize| {
        let d = (pts[i + 1] - pts[i]).normalize_or_zero();
        Vec2::new(d.y, -d.x)
    };
    let base = mesh.next();
    let mut along = 0.0f32;
    for i in 0..n {
        if i > 0 {
            along += pts[i - 1].distance(pts[i]);
        }
        let offset = if i == 0 {
            side(0) * half_width
        } else if i == n - 1 {
            side(n - 2) * half_width
        } else {
            let (a, b) = (side(i - 1), side(i));
            match (a + b).try_normalize() {
                Some(m) => m * (half_width / m.dot(b).max(1.0 / TRAIL_MITER_LIMIT)),
                // The path doubles back: square off on the newer segment's side.
                None => b * half_width,
            }
        };
        let t = (along / total).clamp(0.0, 1.0);
        let rgba = [color[0], color[1], color[2], max_alpha * t];
        let p = Vec3::new(pts[i].x, y, pts[i].y);
        let o = Vec3::new(offset.x, 0.0, offset.y);
        mesh.push(p + o, Vec3::Y, rgba, [KIND_TRAIL, t, 1.0, 0.0]);
        mesh.push(p - o, Vec3::Y, rgba, [KIND_TRAIL, t, -1.0, 0.0]);
    }
    for i in 0..n as u32 - 1 {
        let (a, b) = (base + 2 * i, base + 2 * i + 1);
        let (c, d) = (b + 2, a + 2);
        mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
    }
}

/// Appends the square of half side `half` centred at `center` in the horizontal plane,
/// facing +Y.
pub(crate) fn push_ground(mesh: &mut MeshData, center: Vec3, half: f32, color: [f32; 4]) {
    let base = mesh.next();
    let extra = [KIND_GROUND, 0.0, 0.0, 0.0];
    // Corners CCW seen from above (+Y): (z, x) order keeps z × x = +y.
    for (sz, sx) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let p = center + Vec3::new(sx * half, 0.0, sz * half);
        mesh.push(p, Vec3::Y, color, extra);
    }
    mesh.indices
        .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
}

/// Appends a jet plume: a truncated cone from `origin` along unit `dir`, `length` long, its
/// radius growing from a narrow nozzle to `radius` at the open end. Open at both ends.
pub(crate) fn push_plume(
    mesh: &mut MeshData,
    origin: Vec3,
    dir: Vec3,
    length: f32,
    radius: f32,
    color: [f32; 4],
) {
    let (e1, e2) = dir.any_orthonormal_pair();
    // (e1, e2, dir) right-handed: e1 × e2 = dir.
    let (e1, e2) = if e1.cross(e2).dot(dir) < 0.0 {
        (e2, e1)
    } else {
        (e1, e2)
    };
    let r0 = radius * PLUME_NOZZLE;
    let base = mesh.next();
    for ring in 0..2 {
        let along = ring as f32;
        let r = r0 + (radius - r0) * along;
        let center = origin + dir * (length * along);
        for i in 0..=CONE_SLICES {
            let theta = std::f32::consts::TAU * (i % CONE_SLICES) as f32 / CONE_SLICES as f32;
            let (s, c) = theta.sin_cos();
            let radial = e1 * c + e2 * s;
            let normal = (radial * length - dir * (radius - r0))
                .try_normalize()
                .unwrap_or(radial);
            mesh.push(
                center + radial * r,
                normal,
                color,
                [KIND_JET, along, 0.0, 0.0],
            );
        }
    }
    let row = CONE_SLICES + 1;
    for i in 0..CONE_SLICES {
        let (a, b) = (base + i, base + i + 1);
        let (c, d) = (a + row, b + row);
        mesh.indices.extend_from_slice(&[a, b, d, a, d, c]);
    }
}

/// Points of the rounded-rectangle cross-section of half sizes `half` (along the ring's y
/// and z), counter-clockwise seen from +x: `(position, outward normal)` in the (y, z) plane.
fn cross_section(half: Vec2, out: &mut Vec<(Vec2, Vec2)>) {
    out.clear();
    let half = half.abs();
    let r = CORNER_SHARE * half.x.min(half.y);
    let inner = half - Vec2::splat(r);
    let signs = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
    for (q, (sy, sz)) in signs.into_iter().enumerate() {
        let centre = Vec2::new(sy * inner.x, sz * inner.y);
        for j in 0..CORNER_POINTS {
            let theta =
                std::f32::consts::FRAC_PI_2 * (q as f32 + j as f32 / (CORNER_POINTS - 1) as f32);
            let n = Vec2::new(theta.cos(), theta.sin());
            out.push((centre + n * r, n));
        }
    }
}

/// Sign of `q` flipped if needed so it lies in the same hemisphere as `reference` (the short
/// way round for slerp).
fn same_hemisphere(q: Quat, reference: Quat) -> Quat {
    if q.dot(reference) < 0.0 { -q } else { q }
}

/// How to colour a body.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BodyLook {
    /// Linear base colour.
    pub color: [f32; 3],
    /// Tint the tip region on this side of the cross-section (+1: +y, −1: −y), or none.
    pub tint_side: Option<f32>,
    /// Linear colour of the tint.
    pub tint_color: [f32; 3],
}

/// Strength of the channel tint at its fullest.
const TINT_STRENGTH: f32 = 0.55;

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Scratch space reused between bodies (and frames).
#[derive(Debug, Default)]
pub(crate) struct BodyScratch {
    section: Vec<(Vec2, Vec2)>,
    joints: Vec<(Vec3, Vec3, Quat, Vec2)>,
    /// The trail's distinct points, for [`push_trail`].
    pub trail: Vec<Vec2>,
}

/// Appends one actuator's body: the rounded-rectangle section (segment half extents y × z)
/// swept along a smooth curve through the chain's base, joints and tip (cubic Hermite with
/// tangents from the segments' x axes, orientations slerped between neighbours), with flat
/// end caps. `segments` must be finite with unit rotations; an empty chain draws nothing.
pub(crate) fn push_body(
    mesh: &mut MeshData,
    scratch: &mut BodyScratch,
    segments: &[Cuboid],
    look: &BodyLook,
) {
    let n = segments.len();
    if n == 0 {
        return;
    }
    // Joints: (point, unit tangent, orientation, half section).
    let joints = &mut scratch.joints;
    joints.clear();
    let axis = |s: &Cuboid| s.rotation * Vec3::X;
    let start = |s: &Cuboid| s.center - axis(s) * s.half_extents.x;
    let end = |s: &Cuboid| s.center + axis(s) * s.half_extents.x;
    let section = |s: &Cuboid| Vec2::new(s.half_extents.y, s.half_extents.z).abs();
    let first = &segments[0];
    joints.push((start(first), axis(first), first.rotation, section(first)));
    for w in segments.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let p = 0.5 * (end(a) + start(b));
        let qb = same_hemisphere(b.rotation, a.rotation);
        let q = a.rotation.slerp(qb, 0.5).normalize();
        let t = (axis(a) + axis(b)).try_normalize().unwrap_or(q * Vec3::X);
        joints.push((p, t, q, 0.5 * (section(a) + section(b))));
    }
    let last = &segments[n - 1];
    joints.push((end(last), axis(last), last.rotation, section(last)));

    let ring_len = 4 * CORNER_POINTS;
    let tint = look.tint_side.map(|side| (side, look.tint_color));
    let n_f = n as f32;
    let color_at = |u: f32, y_share: f32| -> [f32; 4] {
        let mut c = look.color;
        if let Some((side, tc)) = tint {
            let w = TINT_STRENGTH
                * smoothstep(0.62 * n_f, 0.97 * n_f, u)
                * smoothstep(-0.15, 0.75, side * y_share);
            for k in 0..3 {
                c[k] += (tc[k] - c[k]) * w;
            }
        }
        [c[0], c[1], c[2], 1.0]
    };

    let body_base = mesh.next();
    let mut rings = 0u32;
    // Frame of the first and last rings, for the caps.
    let mut first_ring = (Vec3::ZERO, Vec3::X, Quat::IDENTITY, Vec2::ZERO);
    let mut last_ring = first_ring;
    for i in 0..n {
        let (p0, t0, q0, h0) = joints[i];
        let (p1, t1, q1, h1) = joints[i + 1];
        let q1 = same_hemisphere(q1, q0);
        let chord = (p1 - p0).length();
        let k0 = if i == 0 { 0 } else { 1 };
        for k in k0..=SUBDIVISIONS {
            let t = k as f32 / SUBDIVISIONS as f32;
            let (t2, t3) = (t * t, t * t * t);
            let pos = p0 * (2.0 * t3 - 3.0 * t2 + 1.0)
                + t0 * (chord * (t3 - 2.0 * t2 + t))
                + p1 * (-2.0 * t3 + 3.0 * t2)
                + t1 * (chord * (t3 - t2));
            let deriv = p0 * (6.0 * t2 - 6.0 * t)
                + t0 * (chord * (3.0 * t2 - 4.0 * t + 1.0))
                + p1 * (-6.0 * t2 + 6.0 * t)
                + t1 * (chord * (3.0 * t2 - 2.0 * t));
            let q = q0.slerp(q1, t).normalize();
            let qx = q * Vec3::X;
            let tangent = deriv.try_normalize().unwrap_or(qx);
            // Turn the slerped frame the least way so its x follows the curve.
            let frame = (Quat::from_rotation_arc(qx, tangent) * q).normalize();
            let half = h0.lerp(h1, t);
            let (ey, ez) = (frame * Vec3::Y, frame * Vec3::Z);
            let u = i as f32 + t;
            cross_section(half, &mut scratch.section);
            for &(p, nrm) in &scratch.section {
                let y_share = if half.x > 0.0 { p.x / half.x } else { 0.0 };
                mesh.push(
                    pos + ey * p.x + ez * p.y,
                    (ey * nrm.x + ez * nrm.y).normalize_or(ey),
                    color_at(u, y_share),
                    [KIND_BODY, u, n_f, 0.0],
                );
            }
            if rings == 0 {
                first_ring = (pos, tangent, frame, half);
            }
            last_ring = (pos, tangent, frame, half);
            rings += 1;
        }
    }
    for r in 0..rings - 1 {
        let a0 = body_base + r * ring_len;
        let b0 = a0 + ring_len;
        for j in 0..ring_len {
            let j1 = (j + 1) % ring_len;
            let (a, b, c, d) = (a0 + j, a0 + j1, b0 + j1, b0 + j);
            mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    // Caps: a fan around the ring's centre, facing back along the curve at the base and
    // forward at the tip.
    for (ring, outward, u) in [(first_ring, -1.0f32, 0.0), (last_ring, 1.0, n_f)] {
        let (pos, tangent, frame, half) = ring;
        let normal = tangent * outward;
        let (ey, ez) = (frame * Vec3::Y, frame * Vec3::Z);
        let centre = mesh.next();
        mesh.push(pos, normal, color_at(u, 0.0), [KIND_BODY, u, n_f, 0.0]);
        cross_section(half, &mut scratch.section);
        for &(p, _) in &scratch.section {
            let y_share = if half.x > 0.0 { p.x / half.x } else { 0.0 };
            mesh.push(
                pos + ey * p.x + ez * p.y,
                normal,
                color_at(u, y_share),
                [KIND_BODY, u, n_f, 0.0],
            );
        }
        for j in 0..ring_len {
            let (a, b) = (centre + 1 + j, centre + 1 + (j + 1) % ring_len);
            if outward > 0.0 {
                mesh.indices.extend_from_slice(&[centre, a, b]);
            } else {
                mesh.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every non-degenerate triangle's geometric normal agrees with its vertices' normals
    /// (outward, CCW).
    fn check_winding(mesh: &MeshData) {
        for tri in mesh.indices.chunks(3) {
            let p: Vec<Vec3> = tri
                .iter()
                .map(|&i| Vec3::from(mesh.vertices[i as usize].position))
                .collect();
            let geometric = (p[1] - p[0]).cross(p[2] - p[0]);
            if geometric.length() < 1e-12 {
                continue;
            }
            for &i in tri {
                let n = Vec3::from(mesh.vertices[i as usize].normal);
                assert!(
                    geometric.dot(n) > 0.0,
                    "triangle {tri:?} winds against its normals"
                );
            }
        }
    }

    fn bent_chain(n: usize, total_deg: f32) -> Vec<Cuboid> {
        let step = total_deg.to_radians() / n as f32;
        let mut p = Vec3::new(0.0, 0.02, 0.0);
        (0..n)
            .map(|i| {
                let rotation = Quat::from_rotation_y(step * (i as f32 + 0.5));
                let dir = rotation * Vec3::X;
                let c = Cuboid {
                    center: p + dir * 0.006,
                    rotation,
                    half_extents: Vec3::new(0.006, 0.002, 0.005),
                };
                p += dir * 0.012;
                c
            })
            .collect()
    }

    fn look() -> BodyLook {
        BodyLook {
            color: [0.8, 0.4, 0.2],
            tint_side: Some(1.0),
            tint_color: [0.1, 0.3, 1.0],
        }
    }

    #[test]
    fn meshes_wind_outward() {
        let mut m = MeshData::default();
        push_box(
            &mut m,
            &Cuboid {
                center: Vec3::new(1.0, 2.0, 3.0),
                rotation: Quat::from_rotation_z(0.3),
                half_extents: Vec3::new(0.1, 0.2, 0.3),
            },
            [1.0; 4],
            KIND_SOLID,
        );
        assert_eq!(m.indices.len(), 36);
        push_ground(&mut m, Vec3::ZERO, 1.0, [1.0; 4]);
        push_plume(
            &mut m,
            Vec3::ZERO,
            Vec3::new(0.0, 0.6, 0.8),
            0.03,
            0.01,
            [1.0; 4],
        );
        check_winding(&m);
        for deg in [0.0, 60.0, 90.0, 180.0] {
            let mut body = MeshData::default();
            let mut s = BodyScratch::default();
            push_body(&mut body, &mut s, &bent_chain(8, deg), &look());
            check_winding(&body);
            let rings = 8 * SUBDIVISIONS + 1;
            assert_eq!(
                body.vertices.len() as u32,
                rings * 4 * CORNER_POINTS + 2 * (1 + 4 * CORNER_POINTS)
            );
        }
    }

    #[test]
    fn capsules_and_spheres_wind_outward_on_their_surface() {
        let rotation = Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let center = Vec3::new(0.1, 0.2, -0.3);
        for (radius, half_length) in [(0.01f32, 0.0f32), (0.004, 0.012), (0.02, 0.001)] {
            let mut m = MeshData::default();
            push_capsule(&mut m, center, rotation, radius, half_length, [1.0; 4]);
            check_winding(&m);
            let rings = ROUND_STACKS + 1 + u32::from(half_length > 0.0);
            assert_eq!(m.vertices.len() as u32, rings * ROUND_SLICES);
            assert_eq!(m.indices.len() as u32, (rings - 1) * ROUND_SLICES * 6);
            let axis = rotation * Vec3::X;
            for v in &m.vertices {
                let p = Vec3::from(v.position);
                let n = Vec3::from(v.normal);
                // On the surface: `radius` from the nearest point of the axis segment, along
                // the (unit) normal.
                let along = (p - center).dot(axis).clamp(-half_length, half_length);
                let from_axis = p - (center + axis * along);
                assert!(
                    (from_axis.length() - radius).abs() < 1e-6,
                    "{p} off the surface"
                );
                assert!((n.length() - 1.0).abs() < 1e-5);
                assert!(
                    (from_axis / radius - n).length() < 1e-4,
                    "normal {n} at {p}"
                );
            }
        }
    }

    fn trail_mesh(points: &[Vec3]) -> MeshData {
        let mut m = MeshData::default();
        push_trail(&mut m, &mut Vec::new(), points, 0.5, 0.001, [1.0; 3], 0.8);
        m
    }

    #[test]
    fn trail_is_a_flat_ribbon_fading_in() {
        let points: Vec<Vec3> = (0..20)
            .map(|i| {
                let a = i as f32 * 0.25;
                Vec3::new(0.05 * a.cos(), 7.0, 0.05 * a.sin())
            })
            .collect();
        let m = trail_mesh(&points);
        assert_eq!(m.vertices.len(), 40);
        assert_eq!(m.indices.len(), 19 * 6);
        check_winding(&m);
        let mut last_alpha = -1.0;
        for (i, pair) in m.vertices.chunks(2).enumerate() {
            for v in pair {
                assert_eq!(v.position[1], 0.5, "lies at the given height");
                assert_eq!(v.normal, [0.0, 1.0, 0.0]);
                assert_eq!(v.extra[0], KIND_TRAIL);
            }
            // Each pair straddles its point, a half width (or a little more at a corner) away.
            let (l, r) = (Vec3::from(pair[0].position), Vec3::from(pair[1].position));
            let p = Vec3::new(points[i].x, 0.5, points[i].z);
            assert!(((l + r) * 0.5 - p).length() < 1e-6);
            let half = (l - r).length() * 0.5;
            assert!((0.001 - 1e-6..0.0021).contains(&half), "half width {half}");
            let alpha = pair[0].color[3];
            assert!(alpha > last_alpha, "opacity grows towards the newest point");
            last_alpha = alpha;
        }
        assert_eq!(m.vertices[0].color[3], 0.0);
        assert!((m.vertices[39].color[3] - 0.8).abs() < 1e-6);
    }

    #[test]
    fn degenerate_trails_draw_nothing_or_skip_repeats() {
        let p = Vec3::new(0.1, 0.0, 0.2);
        assert!(trail_mesh(&[]).vertices.is_empty());
        assert!(trail_mesh(&[p]).vertices.is_empty());
        assert!(trail_mesh(&[p; 5]).vertices.is_empty());
        // Points differing only in height are the same point on the ground.
        assert!(trail_mesh(&[p, p + Vec3::Y]).vertices.is_empty());
        let q = p + Vec3::new(0.01, 0.0, 0.0);
        let r = q + Vec3::new(0.0, 0.0, 0.01);
        let m = trail_mesh(&[p, p, q, q, q, r, r]);
        assert_eq!(m.vertices.len(), 6);
        check_winding(&m);
        // Doubling back on itself stays finite.
        let m = trail_mesh(&[p, q, p, q]);
        assert_eq!(m.vertices.len(), 8);
        assert!(
            m.vertices
                .iter()
                .all(|v| Vec3::from(v.position).is_finite())
        );
    }

    #[test]
    fn body_passes_through_the_joints() {
        let chain = bent_chain(8, 90.0);
        let mut body = MeshData::default();
        push_body(&mut body, &mut BodyScratch::default(), &chain, &look());
        let ring_len = (4 * CORNER_POINTS) as usize;
        // Ring centres at each joint (every SUBDIVISIONS rings) sit on the chain's joints.
        for (i, seg) in chain.iter().enumerate() {
            let ring = i * SUBDIVISIONS as usize;
            let centre: Vec3 = body.vertices[ring * ring_len..(ring + 1) * ring_len]
                .iter()
                .map(|v| Vec3::from(v.position))
                .sum::<Vec3>()
                / ring_len as f32;
            let start = seg.center - seg.rotation * Vec3::X * seg.half_extents.x;
            assert!(
                (centre - start).length() < 1e-5,
                "joint {i}: {centre} vs {start}"
            );
        }
        // Neighbouring rings are close: no gaps anywhere along the body.
        let rings = body.vertices.len() / ring_len - 2;
        for r in 0..rings - 1 {
            for j in 0..ring_len {
                let a = Vec3::from(body.vertices[r * ring_len + j].position);
                let b = Vec3::from(body.vertices[(r + 1) * ring_len + j].position);
                assert!((a - b).length() < 0.004, "ring {r} point {j}");
            }
        }
    }

    #[test]
    fn degenerate_chains_do_not_panic() {
        let mut body = MeshData::default();
        let mut s = BodyScratch::default();
        push_body(&mut body, &mut s, &[], &look());
        assert!(body.vertices.is_empty());
        let zero = Cuboid {
            center: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            half_extents: Vec3::ZERO,
        };
        push_body(&mut body, &mut s, &[zero; 3], &look());
        let flipped = Cuboid {
            rotation: Quat::from_rotation_z(std::f32::consts::PI),
            ..zero
        };
        push_body(&mut body, &mut s, &[zero, flipped], &look());
        assert!(
            body.vertices
                .iter()
                .all(|v| Vec3::from(v.position).is_finite() && Vec3::from(v.normal).is_finite())
        );
    }
}
