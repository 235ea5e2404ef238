//! Static terrain ([`TerrainView`]: tilted ground, heightfields, steps, obstacles): checked,
//! turned into GPU vertices once (flat pieces get one normal per triangle, so their vertices
//! are duplicated per triangle; smooth pieces share vertices, normals averaged over the
//! triangles around each), uploaded into buffers of their own and kept for as long as frames
//! bring the same [`Arc`]: a run's 100k-triangle heightfield is built and uploaded once, not
//! per frame.

use std::sync::Arc;

use glam::{Mat4, Vec3};

use super::error::RenderError;
use super::mesh::{KIND_TERRAIN, MeshData, Vertex};
use crate::frame::{TerrainKind, TerrainView};

/// Checks every piece: finite positions, indices inside `positions`.
pub(super) fn check(view: &TerrainView) -> Result<(), RenderError> {
    for (i, piece) in view.pieces.iter().enumerate() {
        if let Some((v, p)) = piece
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.is_finite())
        {
            return Err(RenderError::BadFrame {
                reason: format!(
                    "terrain piece {i}: vertex {v} is {p}: give finite coordinates (m)"
                ),
            });
        }
        let n = piece.positions.len();
        if let Some((t, tri)) = piece
            .triangles
            .iter()
            .enumerate()
            .find(|(_, tri)| tri.iter().any(|&k| k as usize >= n))
        {
            return Err(RenderError::BadFrame {
                reason: format!(
                    "terrain piece {i}: triangle {t} is {tri:?} but the piece has {n} vertices: indices must be below {n}"
                ),
            });
        }
    }
    Ok(())
}

/// Most triangles in a [`Tile`]: a piece with more is cut into tiles on a grid over its
/// horizontal extent, so that a frame draws (and the shadow pass rasterises) only the tiles
/// its view can see, not the whole of a heightfield metres wide around a robot of 10 cm.
pub(super) const TILE_TRIANGLES: usize = 4096;

/// A run of a piece's triangles, near one another: their index range in the terrain's index
/// buffer and the world-space box that holds them.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Tile {
    pub(super) indices: std::ops::Range<u32>,
    pub(super) lo: Vec3,
    pub(super) hi: Vec3,
}

/// The terrain's GPU vertices and indices (all pieces, one after another), cut into tiles.
pub(super) struct TerrainMesh {
    pub(super) mesh: MeshData,
    pub(super) tiles: Vec<Tile>,
}

/// The colours pieces are drawn in (linear).
pub(super) struct TerrainColors {
    pub(super) ground: [f32; 3],
    pub(super) obstacle: [f32; 3],
}

/// The order to emit `triangles` (of `positions`) in and where each tile ends in it: all in
/// one tile up to [`TILE_TRIANGLES`], else sorted (stably) into the cells of a square grid
/// over the horizontal bounds of their centroids, each non-empty cell a tile.
fn tile_order(positions: &[Vec3], triangles: &[[u32; 3]]) -> (Vec<usize>, Vec<usize>) {
    let n = triangles.len();
    if n <= TILE_TRIANGLES {
        return ((0..n).collect(), vec![n]);
    }
    let centroid = |t: &[u32; 3]| t.iter().map(|&k| positions[k as usize]).sum::<Vec3>() / 3.0;
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for t in triangles {
        let c = centroid(t);
        lo = lo.min(c);
        hi = hi.max(c);
    }
    let side = (n.div_ceil(TILE_TRIANGLES) as f64).sqrt().ceil() as usize;
    let cell = |v: f32, lo: f32, hi: f32| -> usize {
        let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.0 };
        ((t * side as f32) as usize).min(side - 1)
    };
    let keys: Vec<usize> = triangles
        .iter()
        .map(|t| {
            let c = centroid(t);
            cell(c.x, lo.x, hi.x) * side + cell(c.z, lo.z, hi.z)
        })
        .collect();
    // Counting sort by cell, stable.
    let mut starts = vec![0usize; side * side + 1];
    for &k in &keys {
        starts[k + 1] += 1;
    }
    for c in 0..side * side {
        starts[c + 1] += starts[c];
    }
    let ends: Vec<usize> = starts[1..]
        .iter()
        .zip(&starts[..side * side])
        .filter(|(end, start)| end > start)
        .map(|(&end, _)| end)
        .collect();
    let mut next = starts;
    let mut order = vec![0; n];
    for (t, &k) in keys.iter().enumerate() {
        order[next[k]] = t;
        next[k] += 1;
    }
    (order, ends)
}

/// Builds the vertices of a checked `view` (see [`check`]): flat pieces one normal per
/// triangle, smooth ones per vertex, averaged over the triangles around it weighted by their
/// angles there; each piece's triangles in tiles (see [`TILE_TRIANGLES`]). Vertex `extra`: x
/// the kind ([`KIND_TERRAIN`]), y 1 for ground (fades with distance) and 0 for an obstacle.
pub(super) fn build(view: &TerrainView, colors: &TerrainColors) -> TerrainMesh {
    let mut mesh = MeshData::default();
    let mut tiles = Vec::new();
    let mut normals = Vec::new();
    for piece in &view.pieces {
        if piece.triangles.is_empty() {
            continue;
        }
        let (c, fog) = match piece.kind {
            TerrainKind::Ground => (colors.ground, 1.0),
            TerrainKind::Obstacle => (colors.obstacle, 0.0),
        };
        let color = [c[0], c[1], c[2], 1.0];
        let extra = [KIND_TERRAIN, fog, 0.0, 0.0];
        let p = &piece.positions;
        // Twice the triangle's area along its outward normal (counter-clockwise from outside).
        let face = |[a, b, c]: [u32; 3]| {
            let (a, b, c) = (p[a as usize], p[b as usize], p[c as usize]);
            (b - a).cross(c - a)
        };
        let base = mesh.vertices.len() as u32;
        if piece.smooth {
            // Angle-weighted: each triangle adds its unit normal times its angle at the
            // corner, so the result does not depend on how a surface is cut into triangles
            // (a heightfield's diagonals).
            normals.clear();
            normals.resize(p.len(), Vec3::ZERO);
            for &tri in &piece.triangles {
                let Some(n) = face(tri).try_normalize() else {
                    continue;
                };
                for c in 0..3 {
                    let at = p[tri[c] as usize];
                    let e1 = p[tri[(c + 1) % 3] as usize] - at;
                    let e2 = p[tri[(c + 2) % 3] as usize] - at;
                    let angle = e1.angle_between(e2);
                    if angle.is_finite() {
                        normals[tri[c] as usize] += n * angle;
                    }
                }
            }
            for (&q, &n) in p.iter().zip(&normals) {
                mesh.vertices.push(Vertex {
                    position: q.to_array(),
                    normal: n.normalize_or(Vec3::Y).to_array(),
                    color,
                    extra,
                });
            }
        }
        let (order, ends) = tile_order(p, &piece.triangles);
        let mut start = 0;
        for end in ends {
            let first = mesh.indices.len() as u32;
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for &t in &order[start..end] {
                let tri = piece.triangles[t];
                for k in tri {
                    lo = lo.min(p[k as usize]);
                    hi = hi.max(p[k as usize]);
                }
                if piece.smooth {
                    mesh.indices.extend(tri.map(|k| base + k));
                } else {
                    let n = face(tri).normalize_or(Vec3::Y).to_array();
                    let v = mesh.vertices.len() as u32;
                    for k in tri {
                        mesh.vertices.push(Vertex {
                            position: p[k as usize].to_array(),
                            normal: n,
                            color,
                            extra,
                        });
                    }
                    mesh.indices.extend([v, v + 1, v + 2]);
                }
            }
            tiles.push(Tile {
                indices: first..mesh.indices.len() as u32,
                lo,
                hi,
            });
            start = end;
        }
    }
    TerrainMesh { mesh, tiles }
}

/// The eight corners of a box given by its lower and upper corners.
pub(super) fn corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// What of a terrain a view can see: the index ranges of the tiles whose boxes are not
/// wholly beyond one plane of its clip volume (neighbours merged into one draw), and their
/// boxes' corners. Kept by the renderer and refilled every frame.
#[derive(Debug, Default)]
pub(super) struct Visible {
    pub(super) ranges: Vec<std::ops::Range<u32>>,
    pub(super) corners: Vec<Vec3>,
}

impl Visible {
    /// The tiles of `tiles` seen through `view_proj`.
    pub(super) fn fill(&mut self, tiles: &[Tile], view_proj: Mat4) {
        self.ranges.clear();
        self.corners.clear();
        for t in tiles {
            let box_corners = corners((t.lo, t.hi));
            // Per plane: whether every corner lies beyond it.
            let mut beyond = [true; 6];
            for &p in &box_corners {
                let c = view_proj * p.extend(1.0);
                let inside = [
                    c.x >= -c.w,
                    c.x <= c.w,
                    c.y >= -c.w,
                    c.y <= c.w,
                    c.z >= 0.0,
                    c.z <= c.w,
                ];
                for (b, i) in beyond.iter_mut().zip(inside) {
                    *b &= !i;
                }
            }
            if beyond.contains(&true) {
                continue;
            }
            match self.ranges.last_mut() {
                Some(r) if r.end == t.indices.start => r.end = t.indices.end,
                _ => self.ranges.push(t.indices.clone()),
            }
            self.corners.extend(box_corners);
        }
    }
}

/// A terrain on the GPU, with the [`Arc`] it was built from (held, so that the pointer it is
/// recognised by cannot be reused by another terrain while it is cached).
pub(super) struct TerrainGpu {
    source: Arc<TerrainView>,
    pub(super) vertices: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    /// Indices to draw (0: nothing; then the frame is drawn as if it had no terrain).
    pub(super) index_count: u32,
    /// The tiles, in index order.
    pub(super) tiles: Vec<Tile>,
    /// The corners of every tile's box, eight a tile: what the far plane and the shadow
    /// map's depth range must hold.
    pub(super) corners: Vec<Vec3>,
}

impl TerrainGpu {
    /// Whether this was built from `view` (the same allocation).
    pub(super) fn is(&self, view: &Arc<TerrainView>) -> bool {
        Arc::ptr_eq(&self.source, view)
    }

    /// Checks `view`, builds its vertices and uploads them into new buffers, unless they
    /// would be larger than `max_bytes` (a device's largest buffer).
    pub(super) fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: &Arc<TerrainView>,
        colors: &TerrainColors,
        max_bytes: u64,
    ) -> Result<TerrainGpu, RenderError> {
        check(view)?;
        let vertex_count: u64 = view
            .pieces
            .iter()
            .map(|p| {
                if p.smooth {
                    p.positions.len() as u64
                } else {
                    3 * p.triangles.len() as u64
                }
            })
            .sum();
        let index_count: u64 = view
            .pieces
            .iter()
            .map(|p| 3 * p.triangles.len() as u64)
            .sum();
        let vertex_bytes = vertex_count * std::mem::size_of::<Vertex>() as u64;
        if vertex_count > u64::from(u32::MAX)
            || vertex_bytes > max_bytes
            || 4 * index_count > max_bytes
        {
            return Err(RenderError::BadFrame {
                reason: format!(
                    "the terrain ({vertex_count} vertices, {index_count} indices) is more than this device can draw at once"
                ),
            });
        }
        let TerrainMesh { mesh, tiles } = build(view, colors);
        let buffer = |label, usage: wgpu::BufferUsages, data: &[u8]| {
            let size = (data.len() as u64)
                .max(16)
                .next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
            let b = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            if !data.is_empty() {
                queue.write_buffer(&b, 0, data);
            }
            b
        };
        Ok(TerrainGpu {
            source: view.clone(),
            vertices: buffer(
                "terrain vertices",
                wgpu::BufferUsages::VERTEX,
                bytemuck::cast_slice(&mesh.vertices),
            ),
            indices: buffer(
                "terrain indices",
                wgpu::BufferUsages::INDEX,
                bytemuck::cast_slice(&mesh.indices),
            ),
            index_count: mesh.indices.len() as u32,
            corners: tiles.iter().flat_map(|t| corners((t.lo, t.hi))).collect(),
            tiles,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::TerrainPiece;

    fn colors() -> TerrainColors {
        TerrainColors {
            ground: [0.5; 3],
            obstacle: [0.2; 3],
        }
    }

    /// A unit square in y = 0 split into two triangles, counter-clockwise from above.
    fn square(smooth: bool) -> TerrainPiece {
        TerrainPiece {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 0.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            smooth,
            kind: TerrainKind::Ground,
        }
    }

    #[test]
    fn flat_pieces_duplicate_vertices_smooth_ones_share_them() {
        let view = TerrainView {
            pieces: vec![square(false), square(true)],
        };
        let t = build(&view, &colors());
        assert_eq!(t.mesh.vertices.len(), 6 + 4);
        assert_eq!(t.mesh.indices.len(), 12);
        assert_eq!(&t.mesh.indices[6..], &[6, 7, 8, 6, 8, 9]);
        for v in &t.mesh.vertices {
            assert_eq!(v.normal, [0.0, 1.0, 0.0]);
            assert_eq!(v.extra[..2], [KIND_TERRAIN, 1.0]);
        }
        assert_eq!(t.tiles.len(), 2);
        assert_eq!(
            t.tiles[0],
            Tile {
                indices: 0..6,
                lo: Vec3::ZERO,
                hi: Vec3::new(1.0, 0.0, 1.0)
            }
        );
    }

    #[test]
    fn smooth_normals_average_the_faces_around_a_vertex() {
        // A roof: two faces meeting along x = 0, each tilted 45° and cut into triangles
        // differently at the two ends of the ridge; the ridge's normals are up (each face
        // meets it at 90° in all), the eaves' are their faces'.
        let piece = TerrainPiece {
            positions: vec![
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(0.0, 1.0, 1.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 0.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3], [3, 2, 4], [3, 4, 5]],
            smooth: true,
            kind: TerrainKind::Obstacle,
        };
        let t = build(
            &TerrainView {
                pieces: vec![piece],
            },
            &colors(),
        );
        let n = |i: usize| Vec3::from(t.mesh.vertices[i].normal);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!((n(2) - Vec3::Y).length() < 1e-6 && (n(3) - Vec3::Y).length() < 1e-6);
        assert!((n(0) - Vec3::new(-s, s, 0.0)).length() < 1e-6);
        assert!((n(5) - Vec3::new(s, s, 0.0)).length() < 1e-6);
        assert_eq!(t.mesh.vertices[0].extra[1], 0.0, "obstacles do not fade");
    }

    #[test]
    fn large_pieces_are_cut_into_tiles_and_only_visible_ones_drawn() {
        // 100 × 100 quads (20 000 triangles) over 10 m × 10 m: five tiles' worth, in a 3 × 3
        // grid of cells.
        let n = 101u32;
        let mut triangles = Vec::new();
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                let (a, b) = (i * n + j, i * n + j + 1);
                let (c, d) = (b + n, a + n);
                triangles.extend([[a, b, c], [a, c, d]]);
            }
        }
        for smooth in [true, false] {
            let piece = TerrainPiece {
                positions: positions_of(n),
                triangles: triangles.clone(),
                smooth,
                kind: TerrainKind::Ground,
            };
            let t = build(
                &TerrainView {
                    pieces: vec![piece],
                },
                &colors(),
            );
            assert_eq!(t.mesh.indices.len(), 3 * triangles.len());
            assert_eq!(t.tiles.len(), 9);
            let mut next = 0;
            for tile in &t.tiles {
                assert_eq!(tile.indices.start, next, "tiles follow one another");
                next = tile.indices.end;
                assert!(tile.indices.len() <= 3 * TILE_TRIANGLES);
                // Every triangle of the tile lies in its box, which spans about a third of
                // the piece.
                for &k in &t.mesh.indices[tile.indices.start as usize..tile.indices.end as usize] {
                    let p = Vec3::from(t.mesh.vertices[k as usize].position);
                    assert!(p.cmpge(tile.lo).all() && p.cmple(tile.hi).all());
                }
                assert!(tile.hi.x - tile.lo.x < 4.0 && tile.hi.z - tile.lo.z < 4.0);
            }
            assert_eq!(next as usize, t.mesh.indices.len());
            // Seen from above the piece's corner at (4.5, 4.5), a narrow view: only the tile
            // there.
            let view = glam::camera::rh::view::look_at_mat4(
                Vec3::new(4.5, 1.0, 4.5),
                Vec3::new(4.5, 0.0, 4.5),
                Vec3::X,
            );
            let proj = glam::camera::rh::proj::directx::perspective(0.3, 1.0, 0.01, 10.0);
            let mut v = Visible::default();
            v.fill(&t.tiles, proj * view);
            assert_eq!(v.ranges.len(), 1);
            assert_eq!(v.corners.len(), 8);
            let last = t.tiles.last().unwrap();
            assert_eq!(v.ranges[0], last.indices);
            // From high above, all of it, in one draw.
            let view = glam::camera::rh::view::look_at_mat4(
                Vec3::new(0.0, 30.0, 0.0),
                Vec3::ZERO,
                Vec3::X,
            );
            let proj = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
            v.fill(&t.tiles, proj * view);
            assert_eq!(v.ranges, vec![0..t.mesh.indices.len() as u32]);
        }
    }

    fn positions_of(n: u32) -> Vec<Vec3> {
        (0..n * n)
            .map(|k| Vec3::new((k / n) as f32 * 0.1 - 5.0, 0.0, (k % n) as f32 * 0.1 - 5.0))
            .collect()
    }

    #[test]
    fn bad_pieces_are_refused() {
        let mut p = square(true);
        p.triangles[1] = [0, 2, 4];
        let e = check(&TerrainView { pieces: vec![p] })
            .unwrap_err()
            .to_string();
        assert!(e.contains("triangle 1") && e.contains("4 vertices"), "{e}");
        let mut p = square(false);
        p.positions[3].y = f32::NAN;
        let e = check(&TerrainView {
            pieces: vec![square(true), p],
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("piece 1") && e.contains("vertex 3"), "{e}");
        // Degenerate triangles are drawn (as nothing) without complaint.
        let mut p = square(false);
        p.triangles.push([1, 1, 1]);
        check(&TerrainView {
            pieces: vec![p.clone()],
        })
        .unwrap();
        let t = build(&TerrainView { pieces: vec![p] }, &colors());
        assert!(t.mesh.vertices.iter().all(|v| v.normal[1].is_finite()));
    }
}
