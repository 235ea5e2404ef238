//! Terrain: the static shapes a scene's robots stand on and bump into, besides the ground plane:
//! heightfields (read from a PNG, or rough ground generated from a seed), the boxes of stairs,
//! and obstacles (boxes, vertical cylinders, ramps).
//!
//! Plain data in SI units, validated by [`crate::scene`]; every piece becomes one parry3d shape
//! ([`TerrainPiece::parry_shape`]) that the physics fixes in the world, the start-overlap check
//! tests, and the renderer draws from the same shape's triangles. No collision code of our own.
//!
//! [`GroundPlane`] describes the plane itself (its height, tilt and uphill direction): the frame
//! the gait analysis measures speed and climbing in.

pub mod heightmap;
pub mod rough;

use std::sync::Arc;

use glam::{DQuat, DVec3, Vec3};
use parry3d::shape::{Cuboid, Cylinder, HeightField, SharedShape};

/// Half the side of the ground slab (m): the plane is a 100 m × 100 m box's top face.
pub const SLAB_HALF_SIDE: f64 = 50.0;
/// Half the slab's thickness (m).
pub const SLAB_HALF_THICKNESS: f64 = 0.5;

/// The ground plane: through (0, `y`, 0), tilted by `slope` (rad) so that it rises along the
/// horizontal unit vector `uphill`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundPlane {
    /// Height where it passes over the origin (m).
    pub y: f64,
    /// Tilt from the horizontal (rad), 0 ≤ slope < 60°.
    pub slope: f64,
    /// Horizontal unit vector it rises along.
    pub uphill: DVec3,
}

impl GroundPlane {
    /// The rotation taking the horizontal plane (normal +Y) to this one: about `uphill × Y`
    /// by the slope, so `uphill` tilts up and +Y tilts towards downhill.
    pub fn rotation(&self) -> DQuat {
        if self.slope == 0.0 {
            return DQuat::IDENTITY;
        }
        DQuat::from_axis_angle(self.uphill.cross(DVec3::Y).normalize(), self.slope)
    }

    /// Unit normal, pointing up out of the ground.
    pub fn normal(&self) -> DVec3 {
        self.rotation() * DVec3::Y
    }

    /// Unit vector in the plane pointing straight uphill (the steepest ascent; `uphill` tilted
    /// by the slope).
    pub fn uphill_in_plane(&self) -> DVec3 {
        self.rotation() * self.uphill
    }

    /// Height of the plane over the point (x, z) (m).
    pub fn height_at(&self, x: f64, z: f64) -> f64 {
        self.y + self.slope.tan() * (x * self.uphill.x + z * self.uphill.z)
    }

    /// Signed distance of `p` above the plane along its normal (m).
    pub fn distance(&self, p: DVec3) -> f64 {
        (p - DVec3::new(0.0, self.y, 0.0)).dot(self.normal())
    }

    /// Centre and orientation of the ground slab, whose top face is this plane.
    pub fn slab_pose(&self) -> (DVec3, DQuat) {
        let r = self.rotation();
        (
            DVec3::new(0.0, self.y, 0.0) - r * DVec3::Y * SLAB_HALF_THICKNESS,
            r,
        )
    }

    /// The slab as a parry3d shape.
    pub fn slab_shape() -> Cuboid {
        Cuboid::new(Vec3::new(
            SLAB_HALF_SIDE as f32,
            SLAB_HALF_THICKNESS as f32,
            SLAB_HALF_SIDE as f32,
        ))
    }
}

/// Heights on a regular grid: `heights[i * ncols + j]` at row `i` (along +Z) and column `j`
/// (along +X), over `size_x` × `size_z` centred on the piece's position (m).
#[derive(Clone, Debug, PartialEq)]
pub struct HeightGrid {
    /// Rows (along Z), ≥ 2.
    pub nrows: usize,
    /// Columns (along X), ≥ 2.
    pub ncols: usize,
    /// Heights above the piece's position (m), row-major.
    pub heights: Vec<f64>,
    /// Extent along X (m).
    pub size_x: f64,
    /// Extent along Z (m).
    pub size_z: f64,
}

impl HeightGrid {
    /// Height at row `i`, column `j` (m).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.heights[i * self.ncols + j]
    }

    /// The grid with a skirt: `rings` more rows and columns of cells on every side, descending
    /// from the border to `depth` (m) below the border's lowest point, so that the heightfield's
    /// outer edge lies under the plane it stands on, deeper than the contact prediction reaches. Where a heightfield's border met the plane at one
    /// height, a box sliding from the plane onto it caught on the seam between the two
    /// colliders and stopped dead (`physics::terrain_tests`); over the skirt it meets the
    /// heightfield's surface instead.
    pub fn with_skirt(&self, depth: f64, rings: usize) -> Self {
        if rings == 0 {
            return self.clone();
        }
        let (nr, nc) = (self.nrows, self.ncols);
        let border = (0..nr)
            .flat_map(|i| [self.at(i, 0), self.at(i, nc - 1)])
            .chain((0..nc).flat_map(|j| [self.at(0, j), self.at(nr - 1, j)]))
            .fold(f64::INFINITY, f64::min);
        let k = rings;
        let mut heights = Vec::with_capacity((nr + 2 * k) * (nc + 2 * k));
        for i in 0..nr + 2 * k {
            for j in 0..nc + 2 * k {
                // Cells outside the grid, along each axis (0 inside).
                let oi = k.saturating_sub(i).max((i + 1).saturating_sub(nr + k));
                let oj = k.saturating_sub(j).max((j + 1).saturating_sub(nc + k));
                let out = oi.max(oj);
                heights.push(if out == 0 {
                    self.at(i - k, j - k)
                } else {
                    // The nearest border point's height, descending linearly to `depth` below
                    // the border's lowest over the rings.
                    let (ii, jj) = (i.clamp(k, nr + k - 1) - k, j.clamp(k, nc + k - 1) - k);
                    let from = self.at(ii, jj);
                    let t = out as f64 / k as f64;
                    from + (border - depth - from) * t
                });
            }
        }
        let (dx, dz) = (self.size_x / (nc - 1) as f64, self.size_z / (nr - 1) as f64);
        Self {
            nrows: nr + 2 * k,
            ncols: nc + 2 * k,
            heights,
            size_x: self.size_x + 2.0 * k as f64 * dx,
            size_z: self.size_z + 2.0 * k as f64 * dz,
        }
    }

    /// Lowest and highest height (m).
    pub fn range(&self) -> (f64, f64) {
        self.heights
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| {
                (lo.min(h), hi.max(h))
            })
    }

    /// The parry3d heightfield (its columns are parry's, its rows parry's rows: i along Z, j
    /// along X; parry stores them column-major), with parry's internal-edge fix on: without it
    /// a box sliding over the grid catches on the edges between its triangles (a quadruped's
    /// belly stopped dead on 0.05 mm RMS rough ground).
    pub fn parry(&self) -> HeightField {
        let mut data = Vec::with_capacity(self.heights.len());
        for j in 0..self.ncols {
            for i in 0..self.nrows {
                data.push(self.at(i, j) as f32);
            }
        }
        HeightField::with_flags(
            parry3d::utils::Array2::new(self.nrows, self.ncols, data),
            Vec3::new(self.size_x as f32, 1.0, self.size_z as f32),
            parry3d::shape::HeightFieldFlags::FIX_INTERNAL_EDGES,
        )
    }
}

/// The shape of a piece of terrain, in its own frame (m).
#[derive(Clone, Debug, PartialEq)]
pub enum TerrainShape {
    /// A box with these half side lengths.
    Box {
        /// Half side lengths along local x, y, z (m).
        half_extents: DVec3,
    },
    /// A cylinder along local y.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half its height (m).
        half_height: f64,
    },
    /// A wedge filling the box of these half extents below the plane from its bottom edge at
    /// local −x to its top edge at +x: a ramp rising along +x.
    Ramp {
        /// Half its length (x), height (y) and width (z) (m).
        half_extents: DVec3,
    },
    /// A heightfield (shared: every clone of a scene points at the same heights).
    Heightfield(Arc<HeightGrid>),
}

/// Whether a piece belongs to the ground (its friction and restitution are the ground's, and
/// it is drawn as ground) or is an obstacle with its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    /// Part of the ground: a heightfield, a step.
    Ground,
    /// An obstacle.
    Obstacle {
        /// Coulomb friction coefficient.
        friction: f64,
        /// Restitution.
        restitution: f64,
    },
}

/// One static piece of terrain.
#[derive(Clone, Debug, PartialEq)]
pub struct TerrainPiece {
    /// For messages, e.g. "step 2 of the stairs", "obstacle `rock`".
    pub what: String,
    /// The scene field that places it, for errors (`ground.stairs`, `obstacle[0].position_mm`).
    pub field: String,
    /// Its shape.
    pub shape: TerrainShape,
    /// Position of the shape's origin (m), world frame.
    pub position: DVec3,
    /// Orientation.
    pub rotation: DQuat,
    /// Ground or obstacle.
    pub surface: Surface,
}

impl TerrainPiece {
    /// The piece as a parry3d shape, in its own frame.
    pub fn parry_shape(&self) -> SharedShape {
        match &self.shape {
            TerrainShape::Box { half_extents } => {
                SharedShape::new(Cuboid::new(half_extents.as_vec3()))
            }
            TerrainShape::Cylinder {
                radius,
                half_height,
            } => SharedShape::new(Cylinder::new(*half_height as f32, *radius as f32)),
            TerrainShape::Ramp { half_extents } => {
                let h = half_extents.as_vec3();
                let points: Vec<Vec3> = ramp_corners(h).to_vec();
                SharedShape::convex_hull(&points).expect("a ramp's six corners span a volume")
            }
            TerrainShape::Heightfield(grid) => SharedShape::new(grid.parry()),
        }
    }

    /// The lowest and highest world y the piece reaches (m), from its shape's bounding box.
    pub fn y_range(&self) -> (f64, f64) {
        let pose =
            parry3d::math::Pose::from_parts(self.position.as_vec3(), self.rotation.as_quat());
        let aabb = self.parry_shape().compute_aabb(&pose);
        (aabb.mins.y as f64, aabb.maxs.y as f64)
    }
}

/// The six corners of a ramp with half extents `h`: the bottom face, and the top edge at +x.
pub fn ramp_corners(h: Vec3) -> [Vec3; 6] {
    [
        Vec3::new(-h.x, -h.y, -h.z),
        Vec3::new(-h.x, -h.y, h.z),
        Vec3::new(h.x, -h.y, -h.z),
        Vec3::new(h.x, -h.y, h.z),
        Vec3::new(h.x, h.y, -h.z),
        Vec3::new(h.x, h.y, h.z),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilted_plane_rises_along_uphill_at_its_slope() {
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let uphill = DVec3::new(a.cos(), 0.0, a.sin());
            let p = GroundPlane {
                y: 0.01,
                slope: 10f64.to_radians(),
                uphill,
            };
            let n = p.normal();
            // The normal leans downhill, the in-plane uphill rises at the slope.
            assert!((n.dot(uphill) + 10f64.to_radians().sin()).abs() < 1e-12);
            let u = p.uphill_in_plane();
            assert!((u.y - 10f64.to_radians().sin()).abs() < 1e-12);
            assert!(u.dot(n).abs() < 1e-12);
            // A point on the plane by height_at is at distance 0.
            let (x, z) = (0.3, -0.2);
            assert!(p.distance(DVec3::new(x, p.height_at(x, z), z)).abs() < 1e-12);
            // The slab's top face is the plane.
            let (c, r) = p.slab_pose();
            assert!(p.distance(c + r * DVec3::Y * SLAB_HALF_THICKNESS).abs() < 1e-12);
        }
    }

    #[test]
    fn heights_keep_their_rows_and_columns_in_parry() {
        let g = HeightGrid {
            nrows: 3,
            ncols: 4,
            heights: (0..12).map(|k| k as f64 * 1e-3).collect(),
            size_x: 0.3,
            size_z: 0.2,
        };
        let hf = g.parry();
        // Row i along z, column j along x: parry's own coordinates of the grid's vertices.
        for i in 0..3 {
            for j in 0..4 {
                assert!((hf.heights()[(i, j)] as f64 - g.at(i, j)).abs() < 1e-9);
            }
        }
        assert!((hf.x_at(3) - 0.15).abs() < 1e-6 && (hf.z_at(2) - 0.1).abs() < 1e-6);
    }
}
