//! Unit meshes drawn with instancing: a cube, a cone and a ground quad.
//!
//! Every mesh is scaled, rotated and moved per instance in the vertex shader, so these hold
//! only unit shapes. Triangles wind counter-clockwise seen from outside.

use bytemuck::{Pod, Zeroable};

/// One mesh vertex: position and (unit-mesh) normal.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(crate) struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// Vertices and triangle indices of one mesh.
#[derive(Clone, Debug, Default)]
pub(crate) struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

/// Where one mesh lives inside the shared index buffer (its indices already point at its
/// vertices in the shared vertex buffer, so it draws with base vertex 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct MeshRange {
    pub first_index: u32,
    pub index_count: u32,
}

/// Slices around the jet cone: enough for smooth silhouettes at the sizes drawn.
pub(crate) const CONE_SLICES: u32 = 48;

fn push_quad(mesh: &mut MeshData, center: [f32; 3], u: [f32; 3], v: [f32; 3], n: [f32; 3]) {
    let base = mesh.vertices.len() as u32;
    for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let position = [
            center[0] + su * u[0] + sv * v[0],
            center[1] + su * u[1] + sv * v[1],
            center[2] + su * u[2] + sv * v[2],
        ];
        mesh.vertices.push(Vertex {
            position,
            normal: n,
        });
    }
    mesh.indices
        .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
}

/// The cube [-1, 1]³ with flat face normals (24 vertices, 12 triangles), so a box instance
/// scales it by its half extents.
pub(crate) fn unit_cube() -> MeshData {
    let mut mesh = MeshData::default();
    // (normal, u, v) with u × v = normal, so (-u-v, +u-v, +u+v, -u+v) winds CCW from outside.
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    for (n, u, v) in faces {
        push_quad(&mut mesh, n, u, v, n);
    }
    mesh
}

/// The square [-1, 1]² in the XZ plane at y = 0, facing +Y.
pub(crate) fn unit_quad() -> MeshData {
    let mut mesh = MeshData::default();
    push_quad(
        &mut mesh,
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    );
    mesh
}

/// An open cone: apex at the origin, axis +Y, open end the unit circle at y = 1.
///
/// Smooth normals: each generatrix carries the surface normal (cos θ, -1, sin θ)/√2; each
/// slice has its own apex vertex with the normal at the slice's middle angle.
pub(crate) fn unit_cone(slices: u32) -> MeshData {
    let slices = slices.max(3);
    let mut mesh = MeshData::default();
    let inv_sqrt2 = std::f32::consts::FRAC_1_SQRT_2;
    let tau = std::f32::consts::TAU;
    // Rim vertices 0..=slices (the last repeats the first so the seam is shared).
    for i in 0..=slices {
        let theta = tau * (i % slices) as f32 / slices as f32;
        let (s, c) = theta.sin_cos();
        mesh.vertices.push(Vertex {
            position: [c, 1.0, s],
            normal: [c * inv_sqrt2, -inv_sqrt2, s * inv_sqrt2],
        });
    }
    let apex_base = mesh.vertices.len() as u32;
    for i in 0..slices {
        let theta = tau * (i as f32 + 0.5) / slices as f32;
        let (s, c) = theta.sin_cos();
        mesh.vertices.push(Vertex {
            position: [0.0, 0.0, 0.0],
            normal: [c * inv_sqrt2, -inv_sqrt2, s * inv_sqrt2],
        });
    }
    for i in 0..slices {
        // (apex, rim i, rim i+1) winds CCW seen from outside the cone.
        mesh.indices.extend_from_slice(&[apex_base + i, i, i + 1]);
    }
    mesh
}

/// Appends `mesh` to the shared buffers, offsetting its indices past the vertices already
/// there, and says where it went.
pub(crate) fn append(all: &mut MeshData, mesh: &MeshData) -> MeshRange {
    let range = MeshRange {
        first_index: all.indices.len() as u32,
        index_count: mesh.indices.len() as u32,
    };
    let base = all.vertices.len() as u32;
    all.vertices.extend_from_slice(&mesh.vertices);
    all.indices.extend(mesh.indices.iter().map(|i| i + base));
    range
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// Every triangle's geometric normal agrees with its vertices' normals (outward, CCW).
    fn check_winding(mesh: &MeshData) {
        for tri in mesh.indices.chunks(3) {
            let p: Vec<Vec3> = tri
                .iter()
                .map(|&i| Vec3::from(mesh.vertices[i as usize].position))
                .collect();
            let geometric = (p[1] - p[0]).cross(p[2] - p[0]);
            for &i in tri {
                let n = Vec3::from(mesh.vertices[i as usize].normal);
                assert!(
                    geometric.dot(n) > 0.0,
                    "triangle {tri:?} winds against its normals"
                );
            }
        }
    }

    #[test]
    fn meshes_wind_outward() {
        check_winding(&unit_cube());
        check_winding(&unit_quad());
        check_winding(&unit_cone(CONE_SLICES));
        assert_eq!(unit_cube().indices.len(), 36);
        assert_eq!(unit_cone(8).indices.len(), 24);
        let mut all = MeshData::default();
        append(&mut all, &unit_cube());
        let quad = append(&mut all, &unit_quad());
        let first = all.indices[quad.first_index as usize];
        assert_eq!(all.vertices[first as usize], unit_quad().vertices[0]);
    }
}
