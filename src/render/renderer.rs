//! The off-screen [`Renderer`]: it owns the device and everything on it, and renders a frame
//! by building its meshes, filling the globals, recording the shadow pass, the scene pass and
//! the copy, reading the image back and drawing the overlay on it.

use glam::Vec3;

use super::error::{RenderError, Scopes};
use super::gpu::{DynamicBuffer, Gpu, INITIAL_INDICES, INITIAL_VERTICES, Targets, create_targets};
use super::look::{
    GRID_MAJOR, GRID_MINOR, GROOVE, GROUND_FADE_END, GROUND_FADE_START, LIGHT_TOWARDS, linear3,
};
use super::marks;
use super::mesh::{BodyScratch, MeshData, Vertex};
use super::overlay;
use super::pipelines::{Globals, Pipelines};
use super::readback;
use super::scene_mesh::{MeshRanges, build_mesh};
use super::settings::{MAX_SIDE, RenderSettings, check_size};
use super::shadow::{self, TerrainShadow, fit_shadow};
use super::split::{Region, RegionTargets, overlay_region, record_split_passes, region_view_proj};
use super::terrain::{TerrainColors, TerrainGpu, Visible};
use crate::frame::{Camera, Frame, Projection};

/// An off-screen renderer for [`Frame`]s.
///
/// Owns the wgpu instance, adapter, device and queue, the pipelines (shadow; solids, terrain,
/// ground, trail, jets), the shadow map, a multisampled colour target with a matching depth
/// target, the single-sample resolve target, the readback buffer, the dynamic vertex and index
/// buffers that hold each frame's meshes (built on the CPU) and the last terrain's buffers
/// (built once for all the frames that share its [`Arc`](std::sync::Arc)). It knows nothing
/// about physics: give it plain [`Frame`] data.
///
/// Rendering is deterministic: the same frame, camera and settings give the same bytes on
/// the same machine and driver.
pub struct Renderer {
    // Field order is drop order: resources first, the device after (in `gpu`, which drops the
    // instance last).
    /// A split frame's targets for its multisampled region (see [`super::split`]), kept from
    /// frame to frame while they fit.
    region_targets: Option<RegionTargets>,
    /// The last split frame's region (`None`: not split, or nothing overlaid), for tests.
    pub(super) last_region: Option<Region>,
    /// Whether a multisampled frame with a ground is split (see [`super::split`]); tests turn
    /// it off to compare with one multisampled pass.
    pub(super) split_frames: bool,
    /// The terrain last drawn, on the GPU, kept while frames bring the same `Arc`.
    pub(super) terrain: Option<TerrainGpu>,
    /// The terrain's tiles the camera sees, this frame.
    seen: Visible,
    /// The terrain's tiles in the shadow map's view, this frame.
    lit: Visible,
    targets: Targets,
    pipelines: Pipelines,
    shadow_size: u32,
    vertices: DynamicBuffer,
    indices: DynamicBuffer,
    mesh: MeshData,
    body_scratch: BodyScratch,
    font: ab_glyph::FontRef<'static>,
    settings: RenderSettings,
    sample_count: u32,
    /// Where the last frame's time went.
    timing: RenderTiming,
    gpu: Gpu,
}

/// Where one frame's time went in [`Renderer::render`] (wall time on the calling thread).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderTiming {
    /// Building the meshes on the CPU, uploading them and recording the passes (s).
    pub build_s: f64,
    /// From the submission until the GPU finished the frame (s).
    pub gpu_s: f64,
    /// Reading the image back: mapping, copying out of the padded rows, the alpha and the
    /// overlay text (s); zero for a frame left on the GPU.
    pub readback_s: f64,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("adapter", &self.gpu.info)
            .field("settings", &self.settings)
            .field("sample_count", &self.sample_count)
            .finish_non_exhaustive()
    }
}

impl Renderer {
    /// Opens a graphics adapter (Vulkan or GL; `WGPU_BACKEND` overrides, e.g.
    /// `WGPU_BACKEND=gl`) and builds everything needed to render `settings.width` x
    /// `settings.height` images.
    ///
    /// # Errors
    ///
    /// [`RenderError::BadSize`] for a zero side or one above 8192 (checked before the GPU is
    /// touched) or above the device's texture limit; [`RenderError::BadSettings`] for an
    /// `msaa` other than 1 or 4 (also checked first); [`RenderError::NoAdapter`] when no
    /// adapter exists; [`RenderError::RequestDevice`] or [`RenderError::Gpu`] when the
    /// device fails.
    pub fn new(settings: RenderSettings) -> Result<Renderer, RenderError> {
        let (width, height) = (settings.width, settings.height);
        check_size(width, height, MAX_SIDE)?;
        if !matches!(settings.msaa, 1 | 4) {
            return Err(RenderError::BadSettings {
                reason: format!(
                    "msaa is {}: use 1 (no anti-aliasing) or 4 (4x multisampling)",
                    settings.msaa
                ),
            });
        }
        let font = overlay::font().map_err(|e| RenderError::BadSettings {
            reason: format!("the embedded DejaVu Sans font could not be read: {e}"),
        })?;

        let gpu = Gpu::open(width, height)?;
        let sample_count = gpu.sample_count(settings.msaa);
        let shadow_size = shadow::shadow_size(&settings, gpu.max_texture);
        let device = &gpu.device;

        let scopes = Scopes::push(device);
        let pipelines = Pipelines::new(device, sample_count, shadow_size);

        let vertex_size = std::mem::size_of::<Vertex>() as u64;
        let vertices = DynamicBuffer::new(
            device,
            "vertices",
            wgpu::BufferUsages::VERTEX,
            INITIAL_VERTICES * vertex_size,
        );
        let indices = DynamicBuffer::new(
            device,
            "indices",
            wgpu::BufferUsages::INDEX,
            INITIAL_INDICES * 4,
        );
        let targets = create_targets(device, width, height, sample_count);
        scopes.pop("creating the renderer's pipelines and targets", &gpu.errors)?;

        Ok(Renderer {
            region_targets: None,
            last_region: None,
            split_frames: true,
            terrain: None,
            seen: Visible::default(),
            lit: Visible::default(),
            targets,
            pipelines,
            shadow_size,
            vertices,
            indices,
            mesh: MeshData::default(),
            body_scratch: BodyScratch::default(),
            font,
            settings,
            sample_count,
            timing: RenderTiming::default(),
            gpu,
        })
    }

    /// The adapter in use, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)".
    pub fn adapter_info(&self) -> String {
        self.gpu.info.clone()
    }

    /// Image width (pixels).
    pub fn width(&self) -> u32 {
        self.settings.width
    }

    /// Image height (pixels).
    pub fn height(&self) -> u32 {
        self.settings.height
    }

    /// Where the last [`Self::render`]'s time went.
    pub fn timing(&self) -> RenderTiming {
        self.timing
    }

    /// The settings this renderer was made with (`msaa` as asked; it may render with 1 where
    /// the adapter cannot multisample).
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Draws `frame` seen from `camera` and reads the image back, then draws [`Frame::marks`]
    /// (over everything, see the `marks` module) and [`Frame::overlay`] on it.
    ///
    /// With an opaque background every pixel has alpha 255; with
    /// [`RenderSettings::transparent`] the background has alpha 0, solids 255 and the jet its
    /// own opacity (colours straight, not premultiplied, as PNG expects).
    ///
    /// # Errors
    ///
    /// [`RenderError::BadCamera`] for an unusable camera, [`RenderError::BadFrame`] for
    /// non-finite frame data or a terrain triangle indexing past its piece's vertices,
    /// [`RenderError::Gpu`] or [`RenderError::Readback`] when the GPU fails.
    pub fn render(
        &mut self,
        frame: &Frame,
        camera: &Camera,
    ) -> Result<image::RgbaImage, RenderError> {
        let started = std::time::Instant::now();
        let (width, height) = (self.settings.width, self.settings.height);
        let aspect = width as f32 / height as f32;
        let distance = camera.checked_distance()?;
        let look = self.settings.theme.look();
        // Size of the view, for the ground and its fog.
        let (ortho, view_scale) = match camera.projection {
            Projection::Perspective => (false, distance),
            Projection::Orthographic { height } => (true, distance.max(height)),
        };
        let ranges = build_mesh(
            &mut self.mesh,
            &mut self.body_scratch,
            frame,
            camera,
            view_scale,
            &look,
            self.settings.channel_tint,
        )?;
        let max_bytes = self.gpu.device.limits().max_buffer_size;
        let terrain = match &frame.terrain {
            Some(view) => {
                if !self.terrain.as_ref().is_some_and(|t| t.is(view)) {
                    // Static: built and uploaded once for every frame sharing this `Arc`.
                    self.terrain = None;
                    let colors = TerrainColors {
                        ground: linear3(look.ground),
                        obstacle: linear3(look.obstacle),
                    };
                    let scopes = Scopes::push(&self.gpu.device);
                    let built = TerrainGpu::new(
                        &self.gpu.device,
                        &self.gpu.queue,
                        view,
                        &colors,
                        max_bytes,
                    );
                    scopes.pop("uploading the terrain", &self.gpu.errors)?;
                    self.terrain = Some(built?);
                }
                // A terrain with no triangles draws as none.
                self.terrain.as_ref().filter(|t| t.index_count > 0)
            }
            None => None,
        };
        let terrain_corners = terrain.map_or(&[][..], |t| &t.corners[..]);

        // Clip planes: near at 1/100 of the viewing distance, far beyond everything drawn.
        let near = distance * 0.01;
        let forward = (camera.target - camera.position) / distance;
        let mut far = distance * 100.0;
        for v in &self.mesh.vertices {
            let reach = (Vec3::from(v.position) - camera.position).length();
            if reach.is_finite() {
                far = far.max(reach * 1.01);
            }
        }
        for &p in terrain_corners {
            far = far.max((p - camera.position).length() * 1.01);
        }
        if !far.is_finite() {
            return Err(RenderError::BadFrame {
                reason: "the scene is too large to draw".to_string(),
            });
        }
        let view_proj = camera.view_proj_with_depth(aspect, near, far)?;
        if let Some(t) = terrain {
            self.seen.fill(&t.tiles, view_proj);
        }
        let light = Vec3::from(LIGHT_TOWARDS).normalize();
        let terrain_shadow = terrain.map(|_| TerrainShadow {
            corners: terrain_corners,
            target: camera.target,
            view_scale,
        });
        let shadow_fit = if self.settings.shadows && (ranges.casters > 0 || terrain.is_some()) {
            fit_shadow(
                &self.mesh.vertices[..ranges.caster_vertices],
                light,
                frame.ground_y,
                self.shadow_size,
                terrain_shadow.as_ref(),
            )
        } else {
            None
        };
        let bg = linear3(look.background);
        let grid = linear3(look.grid);
        let transparent = self.settings.transparent;
        let (light_view_proj, shadow) = shadow::uniforms(shadow_fit.as_ref());
        if let Some(t) = terrain.filter(|_| shadow_fit.is_some()) {
            self.lit.fill(&t.tiles, light_view_proj);
        }
        // Multisampled with a ground: the ground single-sampled, the rest
        // multisampled on its own and laid over them (see `record_split_passes`).
        let split = self
            .pipelines
            .split
            .as_ref()
            .filter(|_| self.split_frames && ranges.ground > ranges.casters);
        // The region of the frame the multisampled pass covers. Terrain goes in that pass (it
        // must be depth-tested against the solids, and `below_ground` only knows the plane),
        // so the region holds it too: steps or obstacles beside the robot leave the split
        // worth its while, but terrain across most of the frame (a heightfield, a long
        // stair) would make it the whole frame, where the single-sampled ground under it and
        // the composite are pure cost: such frames are drawn in one multisampled pass.
        let region = split.and_then(|_| {
            overlay_region(
                &self.mesh,
                &ranges,
                terrain.map_or(&[][..], |_| &self.seen.corners[..]),
                view_proj,
                width,
                height,
            )
        });
        let split = split.filter(|_| {
            terrain.is_none()
                || region.is_none_or(|r| 2 * u64::from(r.w * r.h) <= u64::from(width * height))
        });
        let region = region.filter(|_| split.is_some());
        let clip = match (split, frame.ground_y) {
            (Some(_), Some(gy)) => {
                let from_above = match camera.projection {
                    Projection::Perspective => camera.position.y > gy,
                    Projection::Orthographic { .. } => forward.y < 0.0,
                };
                [if from_above { 1.0 } else { 0.0 }, gy, 0.0, 0.0]
            }
            _ => [0.0; 4],
        };
        let edge_fade = shadow_fit.as_ref().map_or(0.0, |f| f.edge_fade);
        let clip = [clip[0], clip[1], edge_fade, clip[3]];
        let globals = Globals {
            view_proj: view_proj.to_cols_array_2d(),
            light_view_proj: light_view_proj.to_cols_array_2d(),
            camera_pos: camera
                .position
                .extend(if ortho { 1.0 } else { 0.0 })
                .to_array(),
            camera_fwd: forward.extend(distance).to_array(),
            light_dir: light.extend(look.ambient).to_array(),
            background: [bg[0], bg[1], bg[2], if transparent { 0.0 } else { 1.0 }],
            ground: [
                GRID_MINOR,
                GRID_MAJOR,
                view_scale * GROUND_FADE_START,
                view_scale * GROUND_FADE_END,
            ],
            grid_color: [grid[0], grid[1], grid[2], GROOVE],
            shadow,
            clip,
        };

        let vertex_bytes: &[u8] = bytemuck::cast_slice(&self.mesh.vertices);
        let index_bytes: &[u8] = bytemuck::cast_slice(&self.mesh.indices);
        if vertex_bytes.len() as u64 > max_bytes || index_bytes.len() as u64 > max_bytes {
            return Err(RenderError::BadFrame {
                reason: format!(
                    "the frame's meshes ({} vertices, {} indices) are more than this device can draw at once",
                    self.mesh.vertices.len(),
                    self.mesh.indices.len()
                ),
            });
        }

        let scopes = Scopes::push(&self.gpu.device);
        // A split frame's region: its targets, its sub-frustum's globals, its corner.
        let region = split.zip(region).map(|(split, region)| {
            self.region_targets = Some(RegionTargets::fit(
                self.region_targets.take(),
                &self.gpu.device,
                split,
                self.sample_count,
                region,
            ));
            let region_globals = Globals {
                view_proj: region_view_proj(view_proj, region, width, height).to_cols_array_2d(),
                ..globals
            };
            let queue = &self.gpu.queue;
            queue.write_buffer(
                &split.region_globals,
                0,
                bytemuck::bytes_of(&region_globals),
            );
            let origin = [region.x as i32, region.y as i32, 0, 0];
            queue.write_buffer(&split.origin, 0, bytemuck::cast_slice(&origin));
            region
        });
        self.last_region = region;
        self.vertices
            .write(&self.gpu.device, &self.gpu.queue, vertex_bytes, max_bytes);
        self.indices
            .write(&self.gpu.device, &self.gpu.queue, index_bytes, max_bytes);
        self.gpu
            .queue
            .write_buffer(&self.pipelines.globals, 0, bytemuck::bytes_of(&globals));

        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        if shadow_fit.is_some() {
            shadow::record_pass(
                &mut encoder,
                &self.pipelines,
                &self.vertices.buffer,
                &self.indices.buffer,
                ranges.casters,
                terrain.map(|t| (&t.vertices, &t.indices, &self.lit.ranges[..])),
            );
        }
        let clear = if transparent {
            wgpu::Color::TRANSPARENT
        } else {
            wgpu::Color {
                r: f64::from(bg[0]),
                g: f64::from(bg[1]),
                b: f64::from(bg[2]),
                a: 1.0,
            }
        };
        let meshes = Meshes {
            vertices: &self.vertices.buffer,
            indices: &self.indices.buffer,
            ranges: &ranges,
            terrain: terrain.map(|t| (t, &self.seen.ranges[..])),
        };
        match split {
            Some(split) => record_split_passes(
                &mut encoder,
                &self.targets,
                &self.pipelines,
                split,
                self.region_targets.as_ref(),
                region,
                &meshes,
                clear,
            ),
            None => record_scene_pass(&mut encoder, &self.targets, &self.pipelines, &meshes, clear),
        }
        readback::record_copy(&mut encoder, &self.targets, width, height);
        self.gpu.queue.submit(Some(encoder.finish()));
        let submitted = std::time::Instant::now();
        if let Err(e) = scopes.pop("rendering a frame", &self.gpu.errors) {
            // A buffer regrowth may be what failed (out of memory): make the next frame
            // allocate fresh ones.
            self.vertices.capacity = 0;
            self.indices.capacity = 0;
            return Err(e);
        }
        let (mut img, finished) = readback::read_back(
            &self.gpu.device,
            &self.targets,
            width,
            height,
            self.settings.transparent,
        )?;
        if !frame.marks.is_empty() {
            // Over the scene, under the text; clipped at the near plane (orthographic: w = 1).
            let near_w = if ortho { 0.0 } else { near };
            let halo = look.background.map(|c| (c * 255.0).round() as u8);
            marks::draw(&mut img, &frame.marks, view_proj, near_w, halo);
        }
        if !frame.overlay.is_empty() {
            overlay::draw(&mut img, &self.font, &frame.overlay, look.overlay);
        }
        self.timing = RenderTiming {
            build_s: (submitted - started).as_secs_f64(),
            gpu_s: (finished - submitted).as_secs_f64(),
            readback_s: finished.elapsed().as_secs_f64(),
        };
        Ok(img)
    }
}

/// A frame's uploaded meshes and what their index ranges hold, and its terrain (with
/// triangles) in its own buffers.
pub(super) struct Meshes<'a> {
    pub(super) vertices: &'a wgpu::Buffer,
    pub(super) indices: &'a wgpu::Buffer,
    pub(super) ranges: &'a MeshRanges,
    /// The terrain and the index ranges of its tiles in view.
    pub(super) terrain: Option<(&'a TerrainGpu, &'a [std::ops::Range<u32>])>,
}

/// Begins a render pass on `view` (resolving into `resolve` where given), loading or
/// clearing it, with the scene's depth target cleared where `depth`.
pub(super) fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    view: &wgpu::TextureView,
    resolve: Option<&wgpu::TextureView>,
    load: wgpu::LoadOp<wgpu::Color>,
    depth: Option<&wgpu::TextureView>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: resolve,
            ops: wgpu::Operations {
                load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: depth.map(|view| wgpu::RenderPassDepthStencilAttachment {
            view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Draws `ranges` of the frame's meshes in `pass`, each with its pipeline.
pub(super) fn draw<'p>(
    pass: &mut wgpu::RenderPass<'_>,
    bind_group: &wgpu::BindGroup,
    meshes: &Meshes<'_>,
    draws: impl Iterator<Item = (&'p wgpu::RenderPipeline, std::ops::Range<u32>)>,
) {
    pass.set_bind_group(0, bind_group, &[]);
    pass.set_vertex_buffer(0, meshes.vertices.slice(..));
    pass.set_index_buffer(meshes.indices.slice(..), wgpu::IndexFormat::Uint32);
    for (pipeline, range) in draws {
        pass.set_pipeline(pipeline);
        pass.draw_indexed(range, 0, 0..1);
    }
}

/// Draws the terrain of `meshes` in view, if any, from its own buffers with `pipeline` (the
/// dynamic buffers must be bound again after it).
pub(super) fn draw_terrain(
    pass: &mut wgpu::RenderPass<'_>,
    pipeline: &wgpu::RenderPipeline,
    bind_group: &wgpu::BindGroup,
    meshes: &Meshes<'_>,
) {
    let Some((t, ranges)) = meshes.terrain.filter(|(_, r)| !r.is_empty()) else {
        return;
    };
    pass.set_bind_group(0, bind_group, &[]);
    pass.set_vertex_buffer(0, t.vertices.slice(..));
    pass.set_index_buffer(t.indices.slice(..), wgpu::IndexFormat::Uint32);
    pass.set_pipeline(pipeline);
    for range in ranges {
        pass.draw_indexed(range.clone(), 0, 0..1);
    }
}

/// Records the scene pass into `encoder`: clears the targets to `clear` and draws each of
/// `meshes`' passes with its pipeline (the solids, the terrain, the ground, the trail, the
/// plumes), resolving into the single-sample target where multisampled.
fn record_scene_pass(
    encoder: &mut wgpu::CommandEncoder,
    t: &Targets,
    pipelines: &Pipelines,
    meshes: &Meshes<'_>,
    clear: wgpu::Color,
) {
    let (view, resolve_target) = match &t.msaa_view {
        Some(msaa) => (msaa, Some(&t.resolve_view)),
        None => (&t.resolve_view, None),
    };
    let mut pass = begin_pass(
        encoder,
        "scene",
        view,
        resolve_target,
        wgpu::LoadOp::Clear(clear),
        Some(&t.depth_view),
    );
    let (r, p) = (meshes.ranges, &pipelines.scene);
    let nonempty = |(_, range): &(_, std::ops::Range<u32>)| !range.is_empty();
    if r.casters > 0 {
        let solids = std::iter::once((&p.solid, 0..r.casters));
        draw(&mut pass, &pipelines.bind_group, meshes, solids);
    }
    // After the solids, before the ground (which it mostly hides from the depth test).
    draw_terrain(&mut pass, &p.terrain, &pipelines.bind_group, meshes);
    if r.total > r.casters {
        let rest = [
            (&p.ground, r.casters..r.ground),
            (&p.trail, r.ground..r.trail),
            (&p.jet, r.trail..r.total),
        ];
        draw(
            &mut pass,
            &pipelines.bind_group,
            meshes,
            rest.into_iter().filter(nonempty),
        );
    }
}
