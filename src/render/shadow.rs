//! The shadow map: its size, fitting the light's view around the shadow casters, the uniform
//! values that go with it, and recording the shadow pass.

use glam::{Mat4, Vec3};

use super::mesh::Vertex;
use super::pipelines::Pipelines;
use super::settings::RenderSettings;

/// Largest side of the shadow map (texels), or less where the device allows less.
const SHADOW_SIZE: u32 = 2048;
/// Smallest side of the shadow map (texels).
const SHADOW_MIN_SIZE: u32 = 512;
/// Share of the direct light that still reaches a point in full shadow.
const SHADOW_DIRECT: f32 = 0.25;
/// Radius of the shadow filter, as a share of the shadow casters' extent.
const SHADOW_SOFTNESS: f32 = 0.008;

/// Side of the shadow map (texels) for `settings` on a device whose textures are at most
/// `max_texture` texels wide; 1 when shadows are off.
pub(super) fn shadow_size(settings: &RenderSettings, max_texture: u32) -> u32 {
    // The map is fitted to the shadow casters, which cover at most the frame: about one
    // texel per output pixel along the longer side is as sharp as the frame can show (the
    // soft PCF edge is sized in world units, not texels). On lavapipe the 2048² map of a
    // 360×270 frame was a quarter of the frame's cost, and at 640×480 a 2048² map (two texels
    // a pixel) cost 13 ms a frame more than 1024² (12 actuators; shadow edges moved by up to
    // a pixel).
    if settings.shadows {
        settings
            .width
            .max(settings.height)
            .next_power_of_two()
            .clamp(SHADOW_MIN_SIZE, SHADOW_SIZE)
            .min(max_texture)
    } else {
        1
    }
}

/// Share of the fitted window's side added on each side around the movable casters when the
/// frame has terrain: the terrain near them casts and receives shadows there (a step beside a
/// foot, an obstacle's shadow on the ground next to the robot). The map is not fitted to the
/// whole terrain, an 8 m slope would leave a robot of 10 cm a few texels.
const TERRAIN_MARGIN: f32 = 1.0;
/// Width of the band at the map's edge (uv) over which terrain frames' shadows fade out rather
/// than stop at a line (within the margin: the movable casters' own shadows are untouched).
const TERRAIN_EDGE_FADE: f32 = 0.1;

/// The light's view-projection fitted around the shadow casters (and the ground below them),
/// and the filter settings that go with it.
pub(super) struct ShadowFit {
    view_proj: Mat4,
    filter_radius_uv: f32,
    normal_offset: f32,
    /// Width of the band at the map's edge (uv) where shadows fade out; 0 without terrain.
    pub(super) edge_fade: f32,
}

/// What the light's view holds beside the movable casters when the frame has terrain.
pub(super) struct TerrainShadow<'a> {
    /// The corners of the terrain's tiles' boxes: all of it casts, so the depth range holds it.
    pub(super) corners: &'a [Vec3],
    /// The point looked at: the centre of the map where nothing movable casts.
    pub(super) target: Vec3,
    /// The size of the view (m): the map's side where nothing movable casts.
    pub(super) view_scale: f32,
}

/// The light's view fitted to the movable `casters` (their light-space box, its depth range
/// reaching the ground below them) for a frame without terrain; with `terrain`, that box
/// widened by [`TERRAIN_MARGIN`] all round (or, with no movable casters, a box of the view's
/// size around the point looked at) and its depth range holding all of the terrain, so every
/// piece in the window casts.
pub(super) fn fit_shadow(
    casters: &[Vertex],
    light: Vec3,
    ground_y: Option<f32>,
    size: u32,
    terrain: Option<&TerrainShadow<'_>>,
) -> Option<ShadowFit> {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for v in casters {
        let p = Vec3::from(v.position);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if lo.is_finite() && hi.is_finite() {
        let points = casters.iter().map(|v| Vec3::from(v.position));
        let margin = if terrain.is_some() {
            TERRAIN_MARGIN
        } else {
            0.0
        };
        return fit_around(lo, hi, points, light, ground_y, size, terrain, margin);
    }
    // Nothing movable: the box of the view's size around the target is the window.
    let t = terrain?;
    let half = Vec3::splat(0.5 * t.view_scale);
    let (lo, hi) = (t.target - half, t.target + half);
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let points = super::terrain::corners((lo, hi)).into_iter();
    fit_around(lo, hi, points, light, None, size, terrain, 0.0)
}

/// The light's view around `points` (their world box `lo`, `hi`): their light-space box
/// (widened by `margin` times its side all round), its depth range holding the ground below
/// the points and, with `terrain`, every corner of the terrain's tiles. The filter is as soft
/// as the unwidened box makes it.
#[allow(clippy::too_many_arguments)]
fn fit_around(
    lo: Vec3,
    hi: Vec3,
    points: impl Iterator<Item = Vec3>,
    light: Vec3,
    ground_y: Option<f32>,
    size: u32,
    terrain: Option<&TerrainShadow<'_>>,
    margin: f32,
) -> Option<ShadowFit> {
    let centre = 0.5 * (lo + hi);
    let radius = (0.5 * (hi - lo).length()).max(1e-4);
    let up = if light.y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let eye = centre + light * (radius * 4.0);
    let view = glam::camera::rh::view::look_at_mat4(eye, centre, up);
    let (mut vlo, mut vhi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in points {
        let q = view.transform_point3(p);
        vlo = vlo.min(q);
        vhi = vhi.max(q);
        // The ground below, along the light: same light-space x and y, further away.
        if let Some(gy) = ground_y.filter(|&gy| p.y > gy && light.y > 1e-3) {
            let g = view.transform_point3(p - light * ((p.y - gy) / light.y));
            vlo.z = vlo.z.min(g.z);
        }
    }
    for &p in terrain.map_or(&[][..], |t| t.corners) {
        let z = view.transform_point3(p).z;
        vlo.z = vlo.z.min(z);
        vhi.z = vhi.z.max(z);
    }
    let own = (vhi.x - vlo.x).max(vhi.y - vlo.y).max(1e-4);
    let filter_world = SHADOW_SOFTNESS * own.max(radius);
    let extent = own + 2.0 * margin * own;
    let half = 0.5 * extent + 2.0 * filter_world + 4.0 * extent / size as f32;
    let texel = 2.0 * half / size as f32;
    let filter_world = filter_world.max(1.5 * texel);
    let (cx, cy) = (0.5 * (vlo.x + vhi.x), 0.5 * (vlo.y + vhi.y));
    let depth_pad = 0.05 * extent + 1e-4;
    // View space looks down −z: near and far are distances in front of the eye.
    let near = -vhi.z - depth_pad;
    let far = -vlo.z + depth_pad;
    let proj = glam::camera::rh::proj::directx::orthographic(
        cx - half,
        cx + half,
        cy - half,
        cy + half,
        near,
        far,
    );
    let view_proj = proj * view;
    view_proj.is_finite().then_some(ShadowFit {
        view_proj,
        filter_radius_uv: filter_world / (2.0 * half),
        normal_offset: 1.5 * texel,
        edge_fade: if terrain.is_some() {
            TERRAIN_EDGE_FADE
        } else {
            0.0
        },
    })
}

/// The light's view-projection and the `shadow` vector of [`Globals`](super::pipelines::Globals)
/// (on or off, direct light left in full shadow, filter radius, normal offset) for `fit`, or
/// for no shadows.
pub(super) fn uniforms(fit: Option<&ShadowFit>) -> (Mat4, [f32; 4]) {
    match fit {
        Some(fit) => (
            fit.view_proj,
            [1.0, SHADOW_DIRECT, fit.filter_radius_uv, fit.normal_offset],
        ),
        None => (Mat4::IDENTITY, [0.0, SHADOW_DIRECT, 0.0, 0.0]),
    }
}

/// Records the shadow pass into `encoder`: the first `casters` indices drawn into the shadow
/// map from the light, then the terrain's `(vertices, indices, ranges)` where given (the
/// ranges of its tiles in the map's view).
pub(super) fn record_pass(
    encoder: &mut wgpu::CommandEncoder,
    p: &Pipelines,
    vertices: &wgpu::Buffer,
    indices: &wgpu::Buffer,
    casters: u32,
    terrain: Option<(&wgpu::Buffer, &wgpu::Buffer, &[std::ops::Range<u32>])>,
) {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("shadow"),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &p.shadow_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(&p.shadow);
    pass.set_bind_group(0, &p.shadow_bind_group, &[]);
    if casters > 0 {
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..casters, 0, 0..1);
    }
    if let Some((vertices, indices, ranges)) = terrain.filter(|(_, _, r)| !r.is_empty()) {
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        for range in ranges {
            pass.draw_indexed(range.clone(), 0, 0..1);
        }
    }
}
