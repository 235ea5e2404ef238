//! Free rigid bodies (`[[body]]`, which actuators can be mounted on) and loose objects
//! (`[[object]]`), validated, in SI units.

use glam::{DQuat, DVec3, EulerRot};

/// A solid's shape in its own frame (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box with these half side lengths along x, y, z.
    Box {
        /// Half side lengths (m).
        half_extents: DVec3,
    },
    /// A capsule along x: a cylinder of half length `half_length` with hemispherical caps.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half the cylinder's length, caps excluded (m).
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

impl Shape {
    /// Its length along unit direction `dir` of its own frame (m): the distance between the
    /// two planes perpendicular to `dir` that touch it. A walker's "body length".
    pub fn extent_along(&self, dir: DVec3) -> f64 {
        let d = dir.normalize_or_zero().abs();
        match *self {
            Self::Box { half_extents: h } => 2.0 * d.dot(h),
            Self::Capsule {
                radius,
                half_length,
            } => 2.0 * (d.x * half_length + radius),
            Self::Sphere { radius } => 2.0 * radius,
        }
    }

    /// Volume (m³).
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Self::Box { half_extents: h } => 8.0 * h.x * h.y * h.z,
            Self::Capsule {
                radius: r,
                half_length: h,
            } => PI * r * r * (2.0 * h) + 4.0 / 3.0 * PI * r.powi(3),
            Self::Sphere { radius: r } => 4.0 / 3.0 * PI * r.powi(3),
        }
    }

    /// Half extent of the shape's bounding box along its own axes (m).
    pub fn half_aabb(&self) -> DVec3 {
        match *self {
            Self::Box { half_extents } => half_extents,
            Self::Capsule {
                radius,
                half_length,
            } => DVec3::new(half_length + radius, radius, radius),
            Self::Sphere { radius } => DVec3::splat(radius),
        }
    }
}

/// Whether a solid carries actuators or lies loose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// `[[body]]`: a robot body; actuators may be mounted on it.
    Body,
    /// `[[object]]`: a loose object.
    Object,
}

impl Role {
    /// The scene-file table name: `body` or `object`.
    pub fn table(self) -> &'static str {
        match self {
            Self::Body => "body",
            Self::Object => "object",
        }
    }
}

/// A free rigid body or loose object, validated (SI, world frame at t = 0).
#[derive(Clone, Debug, PartialEq)]
pub struct SolidSpec {
    /// Name (unique among actuators, bodies and objects).
    pub name: String,
    /// Body or object.
    pub role: Role,
    /// Its index among the scene's solids of the same role (`body[i]`, `object[i]`).
    pub index: usize,
    /// Shape.
    pub shape: Shape,
    /// Mass (kg), uniform density.
    pub mass: f64,
    /// Initial centre (m).
    pub position: DVec3,
    /// Initial orientation.
    pub rotation: DQuat,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Restitution.
    pub restitution: f64,
    /// Unit direction of intended travel, in the solid's own frame.
    pub forward: DVec3,
    /// Objects only: the simulated time it appears at, at rest at `position` (s); `None`: it
    /// is there from the start. (The step nearest that time inserts it.)
    pub spawn_at: Option<f64>,
}

impl SolidSpec {
    /// The scene-file field path of one of its keys, e.g. `body[0].position_mm`.
    pub fn field(&self, key: &str) -> String {
        format!("{}[{}].{key}", self.role.table(), self.index)
    }
}

/// `rotation_deg = [x, y, z]`: about the world x, then y, then z axes.
pub(crate) fn rotation_from_deg(deg: [f64; 3]) -> DQuat {
    let [x, y, z] = deg.map(f64::to_radians);
    // Extrinsic x, y, z = intrinsic z, y, x: q = Rz · Ry · Rx.
    DQuat::from_euler(EulerRot::ZYX, z, y, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_apply_about_world_x_then_y_then_z() {
        let q = rotation_from_deg([90.0, 0.0, 90.0]);
        // x first: +Y → +Z; then z: +Z stays +Z.
        assert!((q * DVec3::Y - DVec3::Z).length() < 1e-12);
        // +X: x leaves it, z turns it to +Y.
        assert!((q * DVec3::X - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn volumes() {
        let c = Shape::Capsule {
            radius: 1.0,
            half_length: 0.0,
        };
        let s = Shape::Sphere { radius: 1.0 };
        assert!((c.volume() - s.volume()).abs() < 1e-12);
        let b = Shape::Box {
            half_extents: DVec3::new(1.0, 2.0, 3.0),
        };
        assert_eq!(b.volume(), 48.0);
    }
}
