//! The scene's static terrain as triangles for the renderer: each piece's own parry3d shape
//! triangulated (heightfields vertex for vertex with the collision surface), and a tilted
//! ground plane as a large quad. Built once per scene; frames share it.

use std::sync::Arc;

use glam::{DQuat, DVec3, Vec3};

use super::{TerrainKind, TerrainPiece, TerrainView};
use crate::scene::{GroundSpec, Scene};
use crate::terrain::{self, HeightGrid, Surface, TerrainShape};

/// Half the side of the quad drawn for a tilted ground (m): it fades into the background well
/// before its edge.
pub const TILTED_QUAD_HALF_SIDE: f64 = 10.0;
/// Facets around a cylinder obstacle.
const CYLINDER_FACETS: u32 = 48;

/// The terrain of `scene` to draw, or `None` when it has none (a flat ground is the renderer's
/// own plane).
pub fn terrain_view(scene: &Scene) -> Option<Arc<TerrainView>> {
    view_of(scene.ground.as_ref(), &scene.terrain)
}

/// The terrain to draw for a ground and its pieces.
pub fn view_of(
    ground: Option<&GroundSpec>,
    terrain: &[terrain::TerrainPiece],
) -> Option<Arc<TerrainView>> {
    let mut pieces = Vec::new();
    if let Some(g) = ground.filter(|g| g.slope != 0.0) {
        let plane = g.plane();
        let r = plane.rotation();
        let o = DVec3::new(0.0, g.y, 0.0);
        let s = TILTED_QUAD_HALF_SIDE;
        let corners = [(-s, -s), (-s, s), (s, s), (s, -s)]
            .map(|(x, z)| (o + r * DVec3::new(x, 0.0, z)).as_vec3());
        pieces.push(TerrainPiece {
            positions: corners.to_vec(),
            // Counter-clockwise seen from above the plane.
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            smooth: false,
            kind: TerrainKind::Ground,
        });
    }
    for p in terrain {
        let kind = match p.surface {
            Surface::Ground => TerrainKind::Ground,
            Surface::Obstacle { .. } => TerrainKind::Obstacle,
        };
        let (local, triangles, smooth) = match &p.shape {
            TerrainShape::Heightfield(grid) => {
                let (v, t) = heightfield_mesh(grid);
                (v, t, true)
            }
            TerrainShape::Box { half_extents } => {
                let (v, t) = parry3d::shape::Cuboid::new(half_extents.as_vec3()).to_trimesh();
                (v, t, false)
            }
            TerrainShape::Cylinder {
                radius,
                half_height,
            } => {
                let (v, t) = parry3d::shape::Cylinder::new(*half_height as f32, *radius as f32)
                    .to_trimesh(CYLINDER_FACETS);
                (v, t, false)
            }
            TerrainShape::Ramp { .. } => {
                let shape = p.parry_shape();
                let hull = shape
                    .as_convex_polyhedron()
                    .expect("a ramp is a convex hull");
                let (v, t) = hull.to_trimesh();
                (v, t, false)
            }
        };
        pieces.push(TerrainPiece {
            positions: place(&local, p.position, p.rotation),
            triangles,
            smooth,
            kind,
        });
    }
    (!pieces.is_empty()).then(|| Arc::new(TerrainView { pieces }))
}

fn place(local: &[Vec3], position: DVec3, rotation: DQuat) -> Vec<Vec3> {
    local
        .iter()
        .map(|v| (position + rotation * v.as_dvec3()).as_vec3())
        .collect()
}

/// The heightfield's grid as shared vertices and parry3d's own two triangles per cell (its
/// default split, (00, 10, 01) and (10, 11, 01)), so the drawn surface is the collision surface.
pub fn heightfield_mesh(g: &HeightGrid) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let hf = g.parry();
    let mut v = Vec::with_capacity(g.nrows * g.ncols);
    for i in 0..g.nrows {
        for j in 0..g.ncols {
            v.push(Vec3::new(hf.x_at(j), g.at(i, j) as f32, hf.z_at(i)));
        }
    }
    let id = |i: usize, j: usize| (i * g.ncols + j) as u32;
    let mut t = Vec::with_capacity(2 * (g.nrows - 1) * (g.ncols - 1));
    for i in 0..g.nrows - 1 {
        for j in 0..g.ncols - 1 {
            t.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
            t.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (v, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drawn_heightfield_is_parrys_surface() {
        let g = HeightGrid {
            nrows: 4,
            ncols: 3,
            heights: (0..12).map(|k| ((k * 7) % 5) as f64 * 1e-3).collect(),
            size_x: 0.2,
            size_z: 0.3,
        };
        let (v, t) = heightfield_mesh(&g);
        let hf = g.parry();
        let parry: Vec<[Vec3; 3]> = hf.triangles().map(|tr| [tr.a, tr.b, tr.c]).collect();
        assert_eq!(parry.len(), t.len());
        for tri in &t {
            let ours = [v[tri[0] as usize], v[tri[1] as usize], v[tri[2] as usize]];
            assert!(
                parry
                    .iter()
                    .any(|p| p.iter().zip(&ours).all(|(a, b)| (*a - *b).length() < 1e-7)),
                "{ours:?} is not one of parry's triangles"
            );
            // Facing up.
            let n = (ours[1] - ours[0]).cross(ours[2] - ours[0]);
            assert!(n.y > 0.0);
        }
    }
}
