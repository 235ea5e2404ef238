//! The split frame of a multisampled renderer with a ground: the ground drawn single-sampled
//! into the frame; the solids, the trail and the plumes multisampled on their own over a
//! transparent clear, in targets only as large as the rectangle of the frame they can cover
//! (the [`Region`]), resolved; then composited over the ground. Clearing and resolving a
//! multisampled target costs per sample whatever is drawn, so a row of actuators that covers a
//! third of the frame pays a third of it.
//!
//! The region's pass sees the scene through a sub-frustum ([`sub_frustum`]): the camera's
//! projection followed by the map that takes the region's rectangle of the frame to the whole
//! of its target, so every sample lands where it lands in the full frame.

use glam::{Mat4, Vec3};

use super::gpu::{COLOR_FORMAT, DEPTH_FORMAT, Targets, target_texture};
use super::mesh::MeshData;
use super::pipelines::{Pipelines, SplitPipelines};
use super::renderer::{Meshes, begin_pass, draw, draw_terrain};
use super::scene_mesh::MeshRanges;

/// A rectangle of the frame (pixels, y down): `x..x + w`, `y..y + h`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Region {
    pub(super) x: u32,
    pub(super) y: u32,
    pub(super) w: u32,
    pub(super) h: u32,
}

/// The region's sides are multiples of this (pixels), so that its targets can be reused while
/// the overlaid parts move a little from frame to frame.
const STEP: u32 = 32;

/// Pixels added around the projected vertices: a sample at a pixel's edge, and rounding.
const MARGIN: f32 = 2.0;

/// The rectangle of a `width` × `height` frame that the overlaid parts of `mesh` (every vertex
/// but the ground's) and the terrain (the corners of its tiles' boxes in view, `terrain`) can cover,
/// seen through `view_proj`: the bounding box of their projections, `MARGIN` pixels wider all
/// round, its sides rounded up to [`STEP`] and kept inside the frame. The whole frame where a
/// point is at or behind the eye's plane (its projection would not bound the triangles through
/// it) or is not finite; `None` where the box misses the frame.
pub(super) fn overlay_region(
    mesh: &MeshData,
    ranges: &MeshRanges,
    terrain: &[Vec3],
    view_proj: Mat4,
    width: u32,
    height: u32,
) -> Option<Region> {
    let whole = Region {
        x: 0,
        y: 0,
        w: width,
        h: height,
    };
    // Vertices are laid out casters, ground, trail, plumes: skip the ground's.
    let overlaid = mesh.vertices[..ranges.caster_vertices]
        .iter()
        .chain(&mesh.vertices[ranges.ground_vertices..])
        .map(|v| Vec3::from(v.position))
        .chain(terrain.iter().copied());
    let (mut lo_x, mut lo_y) = (f32::INFINITY, f32::INFINITY);
    let (mut hi_x, mut hi_y) = (f32::NEG_INFINITY, f32::NEG_INFINITY);
    for p in overlaid {
        let c = view_proj * p.extend(1.0);
        if !(c.w > 1e-6 && c.is_finite()) {
            return Some(whole);
        }
        // Normalised device coordinates to pixels (y down).
        let px = (c.x / c.w + 1.0) * 0.5 * width as f32;
        let py = (1.0 - c.y / c.w) * 0.5 * height as f32;
        lo_x = lo_x.min(px);
        hi_x = hi_x.max(px);
        lo_y = lo_y.min(py);
        hi_y = hi_y.max(py);
    }
    // Nothing overlaid leaves the box empty (lo = +∞, hi = −∞), and `span` finds no room.
    let span = |lo: f32, hi: f32, side: u32| -> Option<(u32, u32)> {
        let lo = (lo - MARGIN).floor().max(0.0);
        let hi = (hi + MARGIN).ceil().min(side as f32);
        if lo >= hi {
            return None;
        }
        let (lo, hi) = (lo as u32, hi as u32);
        let len = (hi - lo).next_multiple_of(STEP).min(side);
        // Start where the box starts, or earlier where the rounded length would leave the frame.
        Some((lo.min(side - len), len))
    };
    let (x, w) = span(lo_x, hi_x, width)?;
    let (y, h) = span(lo_y, hi_y, height)?;
    Some(Region { x, y, w, h })
}

/// The map from the clip space of a `width` × `height` frame to the clip space of `r`'s target:
/// a frame pixel `(r.x + i, r.y + j)` becomes the target's pixel `(i, j)`. The identity for the
/// whole frame.
pub(super) fn sub_frustum(r: Region, width: u32, height: u32) -> Mat4 {
    let (fw, fh) = (f64::from(width), f64::from(height));
    let (w, h) = (f64::from(r.w), f64::from(r.h));
    // x' = a·x + b, y' = c·y + d in normalised device coordinates (y up).
    let a = fw / w;
    let b = (fw - 2.0 * f64::from(r.x)) / w - 1.0;
    let c = fh / h;
    let d = 1.0 - (fh - 2.0 * f64::from(r.y)) / h;
    glam::DMat4::from_cols(
        glam::DVec4::new(a, 0.0, 0.0, 0.0),
        glam::DVec4::new(0.0, c, 0.0, 0.0),
        glam::DVec4::new(0.0, 0.0, 1.0, 0.0),
        glam::DVec4::new(b, d, 0.0, 1.0),
    )
    .as_mat4()
}

/// `view_proj` seen through [`sub_frustum`], multiplied in double precision.
pub(super) fn region_view_proj(view_proj: Mat4, r: Region, width: u32, height: u32) -> Mat4 {
    (sub_frustum(r, width, height).as_dmat4() * view_proj.as_dmat4()).as_mat4()
}

/// The region pass's targets, at least as large as the region: the multisampled colour and
/// depth, and the resolved colour the composite reads, with the composite's bind group.
pub(super) struct RegionTargets {
    width: u32,
    height: u32,
    msaa_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    resolved_view: wgpu::TextureView,
    /// The composite pass's bind group: `resolved_view` and the region's corner.
    composite: wgpu::BindGroup,
}

impl RegionTargets {
    /// Targets that can hold `r`: `current` if it is large enough and not more than twice the
    /// size needed, else new ones of `r`'s size.
    pub(super) fn fit(
        current: Option<RegionTargets>,
        device: &wgpu::Device,
        split: &SplitPipelines,
        sample_count: u32,
        r: Region,
    ) -> RegionTargets {
        if let Some(t) = current.filter(|t| {
            t.width >= r.w
                && t.height >= r.h
                && u64::from(t.width) * u64::from(t.height) <= 2 * u64::from(r.w) * u64::from(r.h)
        }) {
            return t;
        }
        let texture = |label: &str, format, samples, usage| {
            target_texture(device, label, (r.w, r.h), format, samples, usage)
                .create_view(&Default::default())
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let resolved = texture(
            "solids and plumes (resolved)",
            COLOR_FORMAT,
            1,
            attachment | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        RegionTargets {
            width: r.w,
            height: r.h,
            msaa_view: texture(
                "solids and plumes (multisampled)",
                COLOR_FORMAT,
                sample_count,
                attachment,
            ),
            depth_view: texture(
                "solids and plumes (depth)",
                DEPTH_FORMAT,
                sample_count,
                attachment,
            ),
            composite: split.composite_bind_group(device, &resolved),
            resolved_view: resolved,
        }
    }
}

/// Records a split frame into `encoder`: the ground single-sampled into the resolve target
/// (cleared to `clear`); the solids, the trail and the plumes multisampled over a transparent
/// clear into `rt` through the region's sub-frustum (its globals in `split.region_globals`),
/// resolved (below-ground parts dropped in the shader, as the ground's depth would have hidden
/// them); then that composited over the ground at `region` (its corner in `split.origin`). The
/// same pixels as one multisampled pass up to rounding at edges (a pixel's ground is shaded
/// once either way, so coverage-weighted averaging and premultiplied compositing agree), with
/// the ground, most of the frame, at a quarter of the samples. `region` `None`: nothing is
/// overlaid on the ground.
#[allow(clippy::too_many_arguments)]
pub(super) fn record_split_passes(
    encoder: &mut wgpu::CommandEncoder,
    t: &Targets,
    pipelines: &Pipelines,
    split: &SplitPipelines,
    rt: Option<&RegionTargets>,
    region: Option<Region>,
    meshes: &Meshes<'_>,
    clear: wgpu::Color,
) {
    let r = meshes.ranges;
    {
        let mut pass = begin_pass(
            encoder,
            "ground",
            &t.resolve_view,
            None,
            wgpu::LoadOp::Clear(clear),
            None,
        );
        let draws = std::iter::once((&split.ground, r.casters..r.ground));
        draw(&mut pass, &pipelines.bind_group, meshes, draws);
    }
    let scene = &pipelines.scene;
    let (Some(rt), Some(region)) = (rt, region) else {
        return;
    };
    if r.casters == 0 && r.ground == r.total && meshes.terrain.is_none_or(|(_, t)| t.is_empty()) {
        return;
    }
    {
        let mut pass = begin_pass(
            encoder,
            "solids and plumes",
            &rt.msaa_view,
            Some(&rt.resolved_view),
            wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
            Some(&rt.depth_view),
        );
        pass.set_viewport(0.0, 0.0, region.w as f32, region.h as f32, 0.0, 1.0);
        let bind_group = &split.region_bind_group;
        let solids = std::iter::once((&scene.solid, 0..r.casters));
        draw(
            &mut pass,
            bind_group,
            meshes,
            solids.filter(|(_, r)| !r.is_empty()),
        );
        // Terrain is depth-tested with the solids, so it is drawn here, not with the ground
        // (below the ground's plane it is dropped like them).
        draw_terrain(&mut pass, &scene.terrain, bind_group, meshes);
        let translucent = [
            (&scene.trail, r.ground..r.trail),
            (&scene.jet, r.trail..r.total),
        ];
        let draws = translucent
            .into_iter()
            .filter(|(_, range)| !range.is_empty());
        draw(&mut pass, bind_group, meshes, draws);
    }
    let mut pass = begin_pass(
        encoder,
        "composite",
        &t.resolve_view,
        None,
        wgpu::LoadOp::Load,
        None,
    );
    pass.set_viewport(
        region.x as f32,
        region.y as f32,
        region.w as f32,
        region.h as f32,
        0.0,
        1.0,
    );
    pass.set_pipeline(&split.composite);
    pass.set_bind_group(0, &rt.composite, &[]);
    pass.draw(0..3, 0..1);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::mesh::Vertex;
    use bytemuck::Zeroable;
    use glam::{Vec2, Vec3};

    /// A frame pixel's centre in normalised device coordinates of a `w` × `h` target.
    fn ndc(px: Vec2, w: u32, h: u32) -> Vec2 {
        Vec2::new(2.0 * px.x / w as f32 - 1.0, 1.0 - 2.0 * px.y / h as f32)
    }

    #[test]
    fn the_sub_frustum_puts_each_frame_pixel_on_its_region_pixel() {
        let whole = Region {
            x: 0,
            y: 0,
            w: 640,
            h: 480,
        };
        assert_eq!(sub_frustum(whole, 640, 480), Mat4::IDENTITY);
        let r = Region {
            x: 100,
            y: 50,
            w: 64,
            h: 96,
        };
        let s = sub_frustum(r, 640, 480);
        for (i, j) in [(0, 0), (63, 0), (0, 95), (63, 95), (17, 40)] {
            let frame_px = Vec2::new((r.x + i) as f32 + 0.5, (r.y + j) as f32 + 0.5);
            let want = ndc(Vec2::new(i as f32 + 0.5, j as f32 + 0.5), r.w, r.h);
            // A clip-space point with w = 2 (perspective): the map is linear in clip space.
            let clip = (ndc(frame_px, 640, 480) * 2.0).extend(0.3).extend(2.0);
            let got = s * clip;
            assert!((got.w - 2.0).abs() < 1e-6 && (got.z - 0.3).abs() < 1e-6);
            let got = Vec2::new(got.x, got.y) / got.w;
            assert!(
                (got - want).abs().max_element() < 1e-5,
                "{i},{j}: {got} vs {want}"
            );
        }
    }

    /// A mesh of one caster triangle with corners at frame pixels `px` (on the plane z = 0 of
    /// an identity view-projection, so a position is its device coordinates), a ground quad
    /// over the whole frame and, where `plume`, one more triangle after the ground.
    fn mesh(px: [Vec2; 3], plume: Option<[Vec2; 3]>) -> (MeshData, MeshRanges) {
        let vertex = |p: Vec2| Vertex {
            position: ndc(p, 640, 480).extend(0.0).to_array(),
            ..Vertex::zeroed()
        };
        let mut m = MeshData::default();
        m.vertices.extend(px.map(vertex));
        m.indices.extend([0, 1, 2]);
        let corners = [(0.0, 0.0), (640.0, 0.0), (640.0, 480.0), (0.0, 480.0)];
        m.vertices
            .extend(corners.map(|(x, y)| vertex(Vec2::new(x, y))));
        m.indices.extend([3, 4, 5, 3, 5, 6]);
        if let Some(p) = plume {
            m.vertices.extend(p.map(vertex));
            m.indices.extend([7, 8, 9]);
        }
        let total = m.indices.len() as u32;
        let ranges = MeshRanges {
            casters: 3,
            ground: 9,
            trail: 9,
            total,
            caster_vertices: 3,
            ground_vertices: 7,
        };
        (m, ranges)
    }

    fn v(x: f32, y: f32) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn the_region_bounds_the_overlaid_vertices_but_not_the_ground() {
        let region = |px, plume| {
            let (m, r) = mesh(px, plume);
            overlay_region(&m, &r, &[], Mat4::IDENTITY, 640, 480)
        };
        // 200.5..260.5 × 100.5..130.5, 2 px wider: 198..263 × 98..133, sides up to 32s.
        let tri = [v(200.5, 100.5), v(260.5, 100.5), v(230.0, 130.5)];
        assert_eq!(
            region(tri, None),
            Some(Region {
                x: 198,
                y: 98,
                w: 96,
                h: 64
            })
        );
        // A plume after the ground widens it; the ground (the whole frame) never does.
        let plume = [v(300.0, 100.5), v(310.0, 100.5), v(305.0, 140.0)];
        assert_eq!(
            region(tri, Some(plume)),
            Some(Region {
                x: 198,
                y: 98,
                w: 128,
                h: 64
            })
        );
        // At the frame's corner: kept inside, starting earlier so the rounded side fits.
        let corner = [v(630.0, 470.0), v(639.0, 470.0), v(639.0, 479.0)];
        assert_eq!(
            region(corner, None),
            Some(Region {
                x: 608,
                y: 448,
                w: 32,
                h: 32
            })
        );
        // Only the ground: nothing overlaid.
        let (mut ground, mut r) = mesh(tri, None);
        ground.vertices.drain(..3);
        ground.indices = vec![0, 1, 2, 0, 2, 3];
        (r.casters, r.ground, r.trail, r.total) = (0, 6, 6, 6);
        (r.caster_vertices, r.ground_vertices) = (0, 4);
        assert_eq!(
            overlay_region(&ground, &r, &[], Mat4::IDENTITY, 640, 480),
            None
        );
        // Wholly off the frame: nothing to draw.
        assert_eq!(
            region([v(700.0, 10.0), v(720.0, 10.0), v(710.0, 30.0)], None),
            None
        );
        // Wider than the frame: the frame.
        let wide = [v(-50.0, 10.0), v(700.0, 10.0), v(300.0, 470.0)];
        assert_eq!(
            region(wide, None),
            Some(Region {
                x: 0,
                y: 0,
                w: 640,
                h: 480
            })
        );
    }

    #[test]
    fn a_vertex_behind_the_eye_takes_the_whole_frame() {
        let (mut m, r) = mesh([v(200.0, 100.0), v(260.0, 100.0), v(230.0, 130.0)], None);
        let whole = Some(Region {
            x: 0,
            y: 0,
            w: 640,
            h: 480,
        });
        // A perspective projection: w = −z (eye looking down −z); this vertex is behind it.
        let proj = glam::camera::rh::proj::directx::perspective(1.0, 640.0 / 480.0, 0.01, 100.0);
        for p in &mut m.vertices {
            p.position[2] = -1.0;
        }
        assert_ne!(overlay_region(&m, &r, &[], proj, 640, 480), whole);
        m.vertices[1].position = Vec3::new(0.0, 0.0, 1.0).to_array();
        assert_eq!(overlay_region(&m, &r, &[], proj, 640, 480), whole);
        m.vertices[1].position = [f32::NAN; 3];
        assert_eq!(overlay_region(&m, &r, &[], proj, 640, 480), whole);
    }
}
