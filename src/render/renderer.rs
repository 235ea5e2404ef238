//! The off-screen renderer: wgpu device, pipelines, shadow map, targets and readback.

use std::sync::{Arc, Mutex, mpsc};

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Quat, Vec3};

use super::mesh::{self, BodyLook, BodyScratch, MeshData, Vertex};
use super::overlay::{self, OverlayLook};
use crate::frame::{Camera, Cuboid, Frame, Projection, SolidRole, SolidShape, SolidView};

/// Largest image side accepted, whatever the device allows.
pub const MAX_SIDE: u32 = 8192;

/// Colour format of the render targets: the shader works in linear, the target encodes sRGB.
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format (scene and shadow map).
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Largest side of the shadow map (texels), or less where the device allows less.
const SHADOW_SIZE: u32 = 2048;
/// Smallest side of the shadow map (texels).
const SHADOW_MIN_SIZE: u32 = 512;
/// Vertices and indices the dynamic buffers hold before they first grow.
const INITIAL_VERTICES: u64 = 16 * 1024;
const INITIAL_INDICES: u64 = 64 * 1024;

// Scene look (colours are sRGB 0..1, converted to linear before use).
const BASE_SRGB: [f32; 3] = [0.50, 0.52, 0.55];
const BODY_SRGB: [[f32; 3]; 2] = [[0.96, 0.58, 0.30], [0.30, 0.70, 0.68]];
const JET_SRGB: [f32; 3] = [0.26, 0.58, 1.0];
const JET_OPACITY: f32 = 0.72;
const TINT_SRGB: [f32; 3] = [0.30, 0.52, 0.98];
/// Free rigid bodies (robot bodies): a warm grey, apart from the bases' cool grey.
const SOLID_BODY_SRGB: [f32; 3] = [0.66, 0.62, 0.57];
/// Loose objects: amber, apart from the actuators' orange and teal.
const SOLID_OBJECT_SRGB: [f32; 3] = [0.95, 0.74, 0.22];
/// Opacity of the trail at its newest end (its oldest end is clear).
const TRAIL_OPACITY: f32 = 0.8;
/// Width of the trail (m), at least; it widens with the view beyond this.
const TRAIL_WIDTH: f32 = 0.0015;
/// Width of the trail as a share of the view's size, where that is more than [`TRAIL_WIDTH`].
const TRAIL_WIDTH_SHARE: f32 = 0.008;
/// Height of the trail above the ground, as a share of its width (0.3 mm at 1.5 mm).
const TRAIL_LIFT: f32 = 0.2;
/// Unit vector towards the light is this, normalised: above, to the right and in front.
const LIGHT_TOWARDS: [f32; 3] = [0.45, 1.0, 0.6];
/// Grid spacings on the ground (m).
const GRID_MINOR: f32 = 0.01;
const GRID_MAJOR: f32 = 0.05;
/// Share of the direct light that still reaches a point in full shadow.
const SHADOW_DIRECT: f32 = 0.25;
/// Radius of the shadow filter, as a share of the shadow casters' extent.
const SHADOW_SOFTNESS: f32 = 0.008;
/// Darkening at the grooves between segments (0 none, 1 black).
const GROOVE: f32 = 0.12;

/// Ground fog starts and ends at these multiples of the camera's viewing distance; the ground
/// quad reaches a little beyond the end, so its edge is never seen.
const GROUND_FADE_START: f32 = 2.5;
const GROUND_FADE_END: f32 = 12.0;
const GROUND_HALF_SIZE: f32 = 14.0;

/// Colour scheme of the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Theme {
    /// White background (#FFFFFF) and a light-grey ground, for papers.
    #[default]
    Light,
    /// Dark background (#16181C), a dark ground with lighter grid lines, for slides.
    Dark,
}

/// What a theme looks like (sRGB 0..1 unless said otherwise).
struct ThemeLook {
    background: [f32; 3],
    ground: [f32; 3],
    grid: [f32; 3],
    /// The trail on the ground.
    trail: [f32; 3],
    ambient: f32,
    overlay: OverlayLook,
}

impl Theme {
    fn look(self) -> ThemeLook {
        match self {
            Theme::Light => ThemeLook {
                background: [1.0, 1.0, 1.0],
                ground: [0.90, 0.90, 0.89],
                grid: [0.72, 0.72, 0.72],
                trail: [0.78, 0.10, 0.36],
                ambient: 0.32,
                overlay: OverlayLook {
                    text: [0x1c, 0x1e, 0x22],
                    panel: [0xff, 0xff, 0xff],
                    panel_alpha: 0.78,
                },
            },
            Theme::Dark => ThemeLook {
                background: [22.0 / 255.0, 24.0 / 255.0, 28.0 / 255.0],
                ground: [0.15, 0.16, 0.18],
                grid: [0.34, 0.36, 0.40],
                trail: [0.98, 0.42, 0.64],
                ambient: 0.36,
                overlay: OverlayLook {
                    text: [0xec, 0xee, 0xf2],
                    panel: [0x16, 0x18, 0x1c],
                    panel_alpha: 0.72,
                },
            },
        }
    }
}

/// Error from the renderer. Every message is one line.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter was found on any backend wgpu tried.
    #[error(
        "no graphics adapter found (wgpu tried: {backends}): install a Vulkan driver with scripts/setup (mesa-vulkan-drivers provides lavapipe for machines with no GPU)"
    )]
    NoAdapter {
        /// The backends wgpu tried, e.g. "vulkan, gl".
        backends: String,
    },
    /// The adapter was found but refused to open a device.
    #[error("the graphics device on {adapter} could not be opened: {message}")]
    RequestDevice {
        /// The adapter, as [`Renderer::adapter_info`] names it.
        adapter: String,
        /// What wgpu said.
        message: String,
    },
    /// The GPU reported an error while creating resources or drawing (out of memory, a
    /// limit exceeded, a validation failure).
    #[error("graphics error while {action}: {message}")]
    Gpu {
        /// What the renderer was doing, e.g. "rendering a frame".
        action: String,
        /// What wgpu said.
        message: String,
    },
    /// Reading the rendered image back from the GPU failed.
    #[error("reading the rendered image back from the GPU failed: {message}")]
    Readback {
        /// What went wrong.
        message: String,
    },
    /// Width or height is 0 or above `max` (8192, or less where the device allows less).
    #[error("image size {width}x{height} is not allowed: width and height must each be 1..={max}")]
    BadSize {
        /// Requested width (pixels).
        width: u32,
        /// Requested height (pixels).
        height: u32,
        /// Largest side allowed (pixels).
        max: u32,
    },
    /// A settings value other than the size is unusable.
    #[error("bad render settings: {reason}")]
    BadSettings {
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The camera cannot produce a view.
    #[error("bad camera: {reason}")]
    BadCamera {
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The frame holds values that cannot be drawn (NaN or infinite numbers, a zero jet
    /// direction), usually a sign that the simulation diverged.
    #[error("bad frame: {reason}")]
    BadFrame {
        /// Which value is wrong.
        reason: String,
    },
}

/// How the renderer draws: image size, theme, background, shadows, anti-aliasing.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width (pixels), 1..=8192.
    pub width: u32,
    /// Image height (pixels), 1..=8192.
    pub height: u32,
    /// Colour scheme; it decides the background colour.
    pub theme: Theme,
    /// Clear to a transparent background (alpha 0); drawn pixels keep alpha 255, the jet its
    /// own opacity. The ground is still drawn when the frame has one (set
    /// [`Frame::ground_y`] to `None` to leave it out).
    pub transparent: bool,
    /// Soft directional shadows (a shadow map) on the ground, the bases, the free bodies and
    /// objects and the actuators;
    /// `false` skips the shadow pass entirely.
    pub shadows: bool,
    /// Multisampling: 1 (none) or 4; 4 falls back to 1 where the adapter cannot do it.
    pub msaa: u32,
    /// Tint each actuator's tip region blue on the side its jet blows to.
    pub channel_tint: bool,
}

impl Default for RenderSettings {
    /// 640x480, light theme, opaque background, shadows on, 4x MSAA, no channel tint.
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            theme: Theme::Light,
            transparent: false,
            shadows: true,
            msaa: 4,
            channel_tint: false,
        }
    }
}

/// Per-frame constants, laid out as `Globals` in `shaders/scene.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    camera_pos: [f32; 4],
    camera_fwd: [f32; 4],
    light_dir: [f32; 4],
    background: [f32; 4],
    ground: [f32; 4],
    grid_color: [f32; 4],
    shadow: [f32; 4],
}

/// sRGB transfer function, decode (0..1 in, linear out).
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear3(c: [f32; 3]) -> [f32; 3] {
    c.map(srgb_to_linear)
}

/// Names of the backends in `b`, e.g. "vulkan, gl".
fn backend_names(b: wgpu::Backends) -> String {
    let mut names = Vec::new();
    for (flag, name) in [
        (wgpu::Backends::VULKAN, "vulkan"),
        (wgpu::Backends::GL, "gl"),
        (wgpu::Backends::METAL, "metal"),
        (wgpu::Backends::DX12, "dx12"),
        (wgpu::Backends::BROWSER_WEBGPU, "webgpu"),
        (wgpu::Backends::NOOP, "noop"),
    ] {
        if b.contains(flag) {
            names.push(name);
        }
    }
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// Squeezes a (possibly multi-line) wgpu message onto one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Errors captured by wgpu's uncaptured-error handler (kept so wgpu never panics on them).
type ErrorSink = Arc<Mutex<Vec<String>>>;

/// Catches out-of-memory and validation errors around a block of GPU calls.
struct Scopes {
    oom: wgpu::ErrorScopeGuard,
    validation: wgpu::ErrorScopeGuard,
}

impl Scopes {
    fn push(device: &wgpu::Device) -> Scopes {
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        Scopes { oom, validation }
    }

    /// Pops both scopes (innermost first) and turns a caught error into [`RenderError::Gpu`].
    fn pop(self, action: &str, sink: &ErrorSink) -> Result<(), RenderError> {
        let validation = pollster::block_on(self.validation.pop());
        let oom = pollster::block_on(self.oom.pop());
        let uncaptured = sink
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default();
        let message = match (oom, validation) {
            (Some(e), _) => Some(format!("out of GPU memory ({})", one_line(&e.to_string()))),
            (None, Some(e)) => Some(one_line(&e.to_string())),
            (None, None) => uncaptured.first().map(|m| one_line(m)),
        };
        match message {
            Some(message) => Err(RenderError::Gpu {
                action: action.to_string(),
                message,
            }),
            None => Ok(()),
        }
    }
}

/// Size-dependent targets: colour (multisampled), depth, resolve and readback.
struct Targets {
    /// Multisampled colour target; `None` when rendering single-sampled into `resolve`.
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_bytes_per_row: u32,
}

/// A vertex or index buffer rebuilt larger when a frame needs more room.
struct DynamicBuffer {
    buffer: wgpu::Buffer,
    /// Capacity in bytes.
    capacity: u64,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl DynamicBuffer {
    fn new(
        device: &wgpu::Device,
        label: &'static str,
        usage: wgpu::BufferUsages,
        bytes: u64,
    ) -> Self {
        let capacity = bytes.max(16).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        DynamicBuffer {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: capacity,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            capacity,
            usage,
            label,
        }
    }

    /// Makes room for `bytes` (at most `max`) and uploads `data`.
    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8], max: u64) {
        let bytes = data.len() as u64;
        if bytes > self.capacity {
            let grown = bytes.next_power_of_two().min(max).max(bytes);
            *self = DynamicBuffer::new(device, self.label, self.usage, grown);
        }
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, 0, data);
        }
    }
}

/// An off-screen renderer for [`Frame`]s.
///
/// Owns the wgpu instance, adapter, device and queue, the pipelines (shadow; solids, ground, trail, jets),
/// the shadow map, a multisampled colour target with a matching depth target, the
/// single-sample resolve target, the readback buffer and the dynamic vertex and index
/// buffers that hold each frame's meshes (built on the CPU). It knows nothing about physics:
/// give it plain [`Frame`] data.
///
/// Rendering is deterministic: the same frame, camera and settings give the same bytes on
/// the same machine and driver.
pub struct Renderer {
    // Field order is drop order: resources first, the device after, the instance last.
    targets: Targets,
    shadow_view: wgpu::TextureView,
    shadow_size: u32,
    pipelines: ScenePipelines,
    shadow_pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    shadow_bind_group: wgpu::BindGroup,
    vertices: DynamicBuffer,
    indices: DynamicBuffer,
    mesh: MeshData,
    body_scratch: BodyScratch,
    font: ab_glyph::FontRef<'static>,
    queue: wgpu::Queue,
    device: wgpu::Device,
    errors: ErrorSink,
    info: String,
    settings: RenderSettings,
    sample_count: u32,
    _adapter: wgpu::Adapter,
    _instance: wgpu::Instance,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("adapter", &self.info)
            .field("settings", &self.settings)
            .field("sample_count", &self.sample_count)
            .finish_non_exhaustive()
    }
}

fn check_size(width: u32, height: u32, max: u32) -> Result<(), RenderError> {
    if width == 0 || height == 0 || width > max || height > max {
        Err(RenderError::BadSize { width, height, max })
    } else {
        Ok(())
    }
}

/// The scene pass's pipelines, one per kind of geometry, in draw order.
struct ScenePipelines {
    /// Bases, free bodies and objects, actuator bodies (opaque).
    solid: wgpu::RenderPipeline,
    /// The ground plane (opaque).
    ground: wgpu::RenderPipeline,
    /// The trail on the ground (translucent).
    trail: wgpu::RenderPipeline,
    /// The jet plumes (translucent).
    jet: wgpu::RenderPipeline,
}

/// What one frame's mesh holds, as index ranges in draw order.
struct MeshRanges {
    /// Shadow casters (bases, free bodies and objects, actuator bodies): indices
    /// `0..casters`.
    casters: u32,
    /// The ground: `casters..ground`.
    ground: u32,
    /// The trail (translucent): `ground..trail`.
    trail: u32,
    /// The jet plumes (translucent): `trail..total`.
    total: u32,
}

impl MeshRanges {
    /// Each pass's pipeline with its index range, in draw order, empty ones left out.
    fn passes<'a>(
        &self,
        p: &'a ScenePipelines,
    ) -> impl Iterator<Item = (&'a wgpu::RenderPipeline, std::ops::Range<u32>)> {
        [
            (&p.solid, 0..self.casters),
            (&p.ground, self.casters..self.ground),
            (&p.trail, self.ground..self.trail),
            (&p.jet, self.trail..self.total),
        ]
        .into_iter()
        .filter(|(_, r)| !r.is_empty())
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

        super::runtime_dir::ensure();
        // Vulkan first, GL only where Vulkan has no adapter (initialising EGL is slow and noisy
        // on headless machines). `WGPU_BACKEND` (e.g. "gl") replaces both.
        let (attempts, backends_text) = match wgpu::Backends::from_env() {
            Some(b) => (vec![b], format!("{} (from WGPU_BACKEND)", backend_names(b))),
            None => (
                vec![wgpu::Backends::VULKAN, wgpu::Backends::GL],
                backend_names(wgpu::Backends::VULKAN | wgpu::Backends::GL),
            ),
        };
        let (instance, adapter) =
            attempts
                .into_iter()
                .find_map(open_adapter)
                .ok_or(RenderError::NoAdapter {
                    backends: backends_text,
                })?;
        let adapter_info = adapter.get_info();
        let info = format!(
            "{} ({})",
            adapter_info.name,
            backend_label(adapter_info.backend)
        );

        let limits = adapter.limits();
        let max_texture = limits.max_texture_dimension_2d;
        let max = MAX_SIDE.min(max_texture);
        check_size(width, height, max)?;

        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("jetflex renderer"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| RenderError::RequestDevice {
            adapter: info.clone(),
            message: one_line(&e.to_string()),
        })?;
        let errors: ErrorSink = Arc::new(Mutex::new(Vec::new()));
        {
            let sink = errors.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                if let Ok(mut v) = sink.lock() {
                    v.push(e.to_string());
                }
            }));
        }

        let samples_ok = |format: wgpu::TextureFormat| {
            adapter
                .get_texture_format_features(format)
                .flags
                .sample_count_supported(settings.msaa)
        };
        let sample_count =
            if settings.msaa > 1 && samples_ok(COLOR_FORMAT) && samples_ok(DEPTH_FORMAT) {
                settings.msaa
            } else {
                1
            };
        // The map is fitted to the shadow casters, which cover at most the frame: about one
        // texel per output pixel along the longer side is as sharp as the frame can show (the
        // soft PCF edge is sized in world units, not texels). On lavapipe the 2048² map of a
        // 360×270 frame was a quarter of the frame's cost.
        let shadow_size = if settings.shadows {
            (2 * settings.width.max(settings.height))
                .next_power_of_two()
                .clamp(SHADOW_MIN_SIZE, SHADOW_SIZE)
                .min(max_texture)
        } else {
            1
        };

        let scopes = Scopes::push(&device);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/scene.wgsl").into()),
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_entry = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Globals>() as u64),
            },
            count: None,
        };
        let main_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene"),
            entries: &[
                globals_entry,
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        // The shadow pass writes the shadow map, so it must not have it bound.
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow"),
            entries: &[globals_entry],
        });
        let shadow_texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d {
                width: shadow_size,
                height: shadow_size,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let shadow_view = shadow_texture.create_view(&Default::default());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout: &main_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: globals.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                },
            ],
        });
        let shadow_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow"),
            layout: &shadow_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let main_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&main_layout)],
            immediate_size: 0,
        });
        let shadow_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow"),
                bind_group_layouts: &[Some(&shadow_layout)],
                immediate_size: 0,
            });

        let vertex_attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x4
        ];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &vertex_attributes,
        })];
        // One pipeline per pass, each with its own fragment entry point (see the shader).
        let make_pipeline = |label: &str, fragment: &str, translucent: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&main_pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    // The plume is an open cone, seen from inside and out.
                    cull_mode: if translucent {
                        None
                    } else {
                        Some(wgpu::Face::Back)
                    },
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(!translucent),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: sample_count,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fragment),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: Some(if translucent {
                            wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING
                        } else {
                            wgpu::BlendState::REPLACE
                        }),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let pipelines = ScenePipelines {
            solid: make_pipeline("solid", "fs_solid", false),
            ground: make_pipeline("ground", "fs_ground", false),
            trail: make_pipeline("trail", "fs_trail", true),
            jet: make_pipeline("jet", "fs_jet", true),
        };
        let shadow_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&shadow_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_shadow"),
                compilation_options: Default::default(),
                buffers: &buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 2,
                    slope_scale: 1.5,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });

        let vertex_size = std::mem::size_of::<Vertex>() as u64;
        let vertices = DynamicBuffer::new(
            &device,
            "vertices",
            wgpu::BufferUsages::VERTEX,
            INITIAL_VERTICES * vertex_size,
        );
        let indices = DynamicBuffer::new(
            &device,
            "indices",
            wgpu::BufferUsages::INDEX,
            INITIAL_INDICES * 4,
        );
        let targets = create_targets(&device, width, height, sample_count);
        scopes.pop("creating the renderer's pipelines and targets", &errors)?;

        Ok(Renderer {
            targets,
            shadow_view,
            shadow_size,
            pipelines,
            shadow_pipeline,
            globals,
            bind_group,
            shadow_bind_group,
            vertices,
            indices,
            mesh: MeshData::default(),
            body_scratch: BodyScratch::default(),
            font,
            queue,
            device,
            errors,
            info,
            settings,
            sample_count,
            _adapter: adapter,
            _instance: instance,
        })
    }

    /// The adapter in use, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)".
    pub fn adapter_info(&self) -> String {
        self.info.clone()
    }

    /// Image width (pixels).
    pub fn width(&self) -> u32 {
        self.settings.width
    }

    /// Image height (pixels).
    pub fn height(&self) -> u32 {
        self.settings.height
    }

    /// The settings this renderer was made with (`msaa` as asked; it may render with 1 where
    /// the adapter cannot multisample).
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Draws `frame` seen from `camera` and reads the image back, then draws
    /// [`Frame::overlay`] on it.
    ///
    /// With an opaque background every pixel has alpha 255; with
    /// [`RenderSettings::transparent`] the background has alpha 0, solids 255 and the jet its
    /// own opacity (colours straight, not premultiplied, as PNG expects).
    ///
    /// # Errors
    ///
    /// [`RenderError::BadCamera`] for an unusable camera, [`RenderError::BadFrame`] for
    /// non-finite frame data, [`RenderError::Gpu`] or [`RenderError::Readback`] when the GPU
    /// fails.
    pub fn render(
        &mut self,
        frame: &Frame,
        camera: &Camera,
    ) -> Result<image::RgbaImage, RenderError> {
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
        if !far.is_finite() {
            return Err(RenderError::BadFrame {
                reason: "the scene is too large to draw".to_string(),
            });
        }
        let view_proj = camera.view_proj_with_depth(aspect, near, far)?;
        let light = Vec3::from(LIGHT_TOWARDS).normalize();
        let shadow_fit = if self.settings.shadows && ranges.casters > 0 {
            fit_shadow(
                &self.mesh.vertices[..first_non_caster(&self.mesh, ranges.casters)],
                light,
                frame.ground_y,
                self.shadow_size,
            )
        } else {
            None
        };
        let bg = linear3(look.background);
        let grid = linear3(look.grid);
        let transparent = self.settings.transparent;
        let (light_view_proj, shadow) = match &shadow_fit {
            Some(fit) => (
                fit.view_proj,
                [1.0, SHADOW_DIRECT, fit.filter_radius_uv, fit.normal_offset],
            ),
            None => (Mat4::IDENTITY, [0.0, SHADOW_DIRECT, 0.0, 0.0]),
        };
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
        };

        let limits = self.device.limits();
        let vertex_bytes: &[u8] = bytemuck::cast_slice(&self.mesh.vertices);
        let index_bytes: &[u8] = bytemuck::cast_slice(&self.mesh.indices);
        let max_bytes = limits.max_buffer_size;
        if vertex_bytes.len() as u64 > max_bytes || index_bytes.len() as u64 > max_bytes {
            return Err(RenderError::BadFrame {
                reason: format!(
                    "the frame's meshes ({} vertices, {} indices) are more than this device can draw at once",
                    self.mesh.vertices.len(),
                    self.mesh.indices.len()
                ),
            });
        }

        let scopes = Scopes::push(&self.device);
        self.vertices
            .write(&self.device, &self.queue, vertex_bytes, max_bytes);
        self.indices
            .write(&self.device, &self.queue, index_bytes, max_bytes);
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));

        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        if shadow_fit.is_some() {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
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
            pass.set_pipeline(&self.shadow_pipeline);
            pass.set_bind_group(0, &self.shadow_bind_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.buffer.slice(..));
            pass.set_index_buffer(self.indices.buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..ranges.casters, 0, 0..1);
        }
        {
            let t = &self.targets;
            let (view, resolve_target) = match &t.msaa_view {
                Some(msaa) => (msaa, Some(&t.resolve_view)),
                None => (&t.resolve_view, None),
            };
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
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &t.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if ranges.total > 0 {
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_vertex_buffer(0, self.vertices.buffer.slice(..));
                pass.set_index_buffer(self.indices.buffer.slice(..), wgpu::IndexFormat::Uint32);
                for (pipeline, range) in ranges.passes(&self.pipelines) {
                    pass.set_pipeline(pipeline);
                    pass.draw_indexed(range, 0, 0..1);
                }
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.targets.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.targets.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.targets.padded_bytes_per_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit(Some(encoder.finish()));
        if let Err(e) = scopes.pop("rendering a frame", &self.errors) {
            // A buffer regrowth may be what failed (out of memory): make the next frame
            // allocate fresh ones.
            self.vertices.capacity = 0;
            self.indices.capacity = 0;
            return Err(e);
        }
        let mut img = self.read_back()?;
        if !frame.overlay.is_empty() {
            overlay::draw(&mut img, &self.font, &frame.overlay, look.overlay);
        }
        Ok(img)
    }

    /// Maps the readback buffer, strips the row padding, fixes the alpha and returns the
    /// image.
    fn read_back(&self) -> Result<image::RgbaImage, RenderError> {
        let (width, height) = (self.settings.width, self.settings.height);
        let buffer = &self.targets.readback;
        let (tx, rx) = mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |result| {
            // The receiver lives until after the poll below; a failed send changes nothing.
            let _ = tx.send(result);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback {
                message: one_line(&e.to_string()),
            })?;
        match rx.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                return Err(RenderError::Readback {
                    message: one_line(&e.to_string()),
                });
            }
            Err(_) => {
                return Err(RenderError::Readback {
                    message: "the GPU finished without mapping the readback buffer".to_string(),
                });
            }
        }
        let row = width as usize * 4;
        let padded = self.targets.padded_bytes_per_row as usize;
        let mut pixels = Vec::with_capacity(row * height as usize);
        let copied = match buffer.get_mapped_range(..) {
            Ok(view) => {
                for y in 0..height as usize {
                    let start = y * padded;
                    pixels.extend_from_slice(&view[start..start + row]);
                }
                Ok(())
            }
            Err(e) => Err(RenderError::Readback {
                message: one_line(&e.to_string()),
            }),
        };
        buffer.unmap();
        copied?;
        if self.settings.transparent {
            unpremultiply(&mut pixels);
        } else {
            for px in pixels.chunks_exact_mut(4) {
                px[3] = 255;
            }
        }
        image::RgbaImage::from_raw(width, height, pixels).ok_or_else(|| RenderError::Readback {
            message: "the read-back pixel data has the wrong length".to_string(),
        })
    }
}

/// sRGB transfer function, encode (linear 0..1 in, 0..1 out).
fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Turns sRGB-encoded premultiplied pixels (what blending in linear over a transparent clear
/// leaves) into straight alpha: decode, divide by alpha, encode.
fn unpremultiply(pixels: &mut [u8]) {
    let decode: Vec<f32> = (0..=255u8)
        .map(|b| srgb_to_linear(f32::from(b) / 255.0))
        .collect();
    for px in pixels.chunks_exact_mut(4) {
        let a = px[3];
        if a == 0 {
            px[0] = 0;
            px[1] = 0;
            px[2] = 0;
        } else if a < 255 {
            let af = f32::from(a) / 255.0;
            for c in &mut px[..3] {
                let lin = (decode[usize::from(*c)] / af).min(1.0);
                *c = (linear_to_srgb(lin) * 255.0).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}

/// The light's view-projection fitted around the shadow casters (and the ground below them),
/// and the filter settings that go with it.
struct ShadowFit {
    view_proj: Mat4,
    filter_radius_uv: f32,
    normal_offset: f32,
}

/// Number of leading vertices that belong to the shadow casters (the first `caster_indices`
/// indices only reference them, since casters are appended first).
fn first_non_caster(mesh: &MeshData, caster_indices: u32) -> usize {
    mesh.indices[..caster_indices as usize]
        .iter()
        .map(|&i| i as usize + 1)
        .max()
        .unwrap_or(0)
        .min(mesh.vertices.len())
}

fn fit_shadow(
    casters: &[Vertex],
    light: Vec3,
    ground_y: Option<f32>,
    size: u32,
) -> Option<ShadowFit> {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for v in casters {
        let p = Vec3::from(v.position);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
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
    for v in casters {
        let p = Vec3::from(v.position);
        let q = view.transform_point3(p);
        vlo = vlo.min(q);
        vhi = vhi.max(q);
        // The ground below, along the light: same light-space x and y, further away.
        if let Some(gy) = ground_y.filter(|&gy| p.y > gy && light.y > 1e-3) {
            let g = view.transform_point3(p - light * ((p.y - gy) / light.y));
            vlo.z = vlo.z.min(g.z);
        }
    }
    let extent = (vhi.x - vlo.x).max(vhi.y - vlo.y).max(1e-4);
    let filter_world = SHADOW_SOFTNESS * extent.max(radius);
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
    })
}

/// An instance on `backends` and the adapter it offers, if any.
fn open_adapter(backends: wgpu::Backends) -> Option<(wgpu::Instance, wgpu::Adapter)> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends,
        flags: wgpu::InstanceFlags::default().with_env(),
        backend_options: wgpu::BackendOptions::from_env_or_default(),
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::default(),
        force_fallback_adapter: false,
        compatible_surface: None,
        ..Default::default()
    }))
    .ok()?;
    Some((instance, adapter))
}

/// wgpu's own spelling of a backend for display, e.g. "Vulkan".
fn backend_label(b: wgpu::Backend) -> &'static str {
    match b {
        wgpu::Backend::Vulkan => "Vulkan",
        wgpu::Backend::Gl => "GL",
        wgpu::Backend::Metal => "Metal",
        wgpu::Backend::Dx12 => "DX12",
        wgpu::Backend::BrowserWebGpu => "WebGPU",
        wgpu::Backend::Noop => "noop",
    }
}

fn create_targets(device: &wgpu::Device, width: u32, height: u32, sample_count: u32) -> Targets {
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let texture = |label: &str, format, samples, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size,
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let msaa_view = (sample_count > 1).then(|| {
        texture(
            "colour (multisampled)",
            COLOR_FORMAT,
            sample_count,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default())
    });
    let depth_view = texture(
        "depth",
        DEPTH_FORMAT,
        sample_count,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    )
    .create_view(&Default::default());
    let resolve = texture(
        "colour (resolved)",
        COLOR_FORMAT,
        1,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let resolve_view = resolve.create_view(&Default::default());
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded_bytes_per_row = (width * 4).div_ceil(align) * align;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded_bytes_per_row) * u64::from(height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    Targets {
        msaa_view,
        depth_view,
        resolve,
        resolve_view,
        readback,
        padded_bytes_per_row,
    }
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
fn build_mesh(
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
        jets.push(check_jet(a, act.jet.as_ref())?);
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
    for (a, (act, jet)) in frame.actuators.iter().zip(&jets).enumerate() {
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
    for &(origin, dir, length, radius) in jets.iter().flatten() {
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
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{ActuatorView, CameraPreset, JetView};

    const W: u32 = 160;
    const H: u32 = 120;
    /// Actuator: 8 segments of 12.5 mm, 5 mm thick (bending direction), 10 mm wide, 20 mm
    /// above the ground, along +X, bending in the horizontal plane.
    const SEGMENTS: usize = 8;
    const SEG_LEN: f32 = 0.0125;
    const HALF_THICK: f32 = 0.0025;
    const HALF_WIDTH: f32 = 0.005;
    const HEIGHT: f32 = 0.02;

    fn settings(width: u32, height: u32) -> RenderSettings {
        RenderSettings {
            width,
            height,
            ..Default::default()
        }
    }

    fn renderer_with(s: RenderSettings) -> Renderer {
        match Renderer::new(s) {
            Ok(r) => r,
            // No skipping: this machine is expected to have lavapipe.
            Err(e) => panic!("Renderer::new failed: {e}"),
        }
    }

    fn renderer(width: u32, height: u32) -> Renderer {
        renderer_with(settings(width, height))
    }

    /// Straight pose: local x = axis (+X), y = lateral (−Z), z = bending normal (+Y).
    fn straight() -> Quat {
        Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2)
    }

    /// `n` segments starting at `base`, bent by `bend_deg` in total, and the tip.
    fn chain(base: Vec3, n: usize, bend_deg: f32) -> (Vec<Cuboid>, Vec3) {
        let step = bend_deg.to_radians() / n as f32;
        let len = SEG_LEN * SEGMENTS as f32 / n as f32;
        let mut p = base;
        let mut segs = Vec::new();
        for i in 0..n {
            let rotation = Quat::from_rotation_y(step * (i as f32 + 0.5)) * straight();
            let dir = rotation * Vec3::X;
            segs.push(Cuboid {
                center: p + dir * (len / 2.0),
                rotation,
                half_extents: Vec3::new(len / 2.0, HALF_THICK, HALF_WIDTH),
            });
            p += dir * len;
        }
        (segs, p)
    }

    /// The jet blowing to side `s` (±1 along the tip's lateral axis).
    fn jet(segs: &[Cuboid], tip: Vec3, s: f32) -> JetView {
        let last = segs.last().expect("segments");
        let dir = last.rotation * Vec3::X;
        let lateral = last.rotation * Vec3::Y;
        JetView {
            origin: tip + lateral * (s * 0.6 * HALF_THICK),
            direction: (0.5 * dir + s * lateral).normalize(),
            length: 0.03,
            radius: 0.01,
        }
    }

    fn frame_with(bend_deg: f32, jet_side: Option<f32>) -> Frame {
        let (segs, tip) = chain(Vec3::new(0.0, HEIGHT, 0.0), SEGMENTS, bend_deg);
        let jet = jet_side.map(|s| jet(&segs, tip, s));
        Frame {
            time: 0.0,
            bases: vec![Cuboid {
                center: Vec3::new(-0.006, HEIGHT, 0.0),
                rotation: straight(),
                half_extents: Vec3::new(0.006, 0.004, 0.008),
            }],
            actuators: vec![ActuatorView {
                segments: segs,
                jet,
            }],
            solids: Vec::new(),
            trail: Vec::new(),
            ground_y: Some(0.0),
            overlay: Vec::new(),
        }
    }

    fn frame(jet_side: Option<f32>) -> Frame {
        frame_with(30.0, jet_side)
    }

    fn camera() -> Camera {
        Camera::preset(
            CameraPreset::ThreeQuarter,
            Vec3::new(0.045, HEIGHT, -0.01),
            0.07,
            Vec3::Y,
        )
    }

    /// Pixel coordinates of world point `p` in a `w`x`h` image seen by `cam`.
    fn project_with(cam: &Camera, w: u32, h: u32, p: Vec3) -> (u32, u32) {
        let m = cam.view_proj(w as f32 / h as f32).expect("valid camera");
        let ndc = m.project_point3(p);
        let x = ((ndc.x * 0.5 + 0.5) * w as f32).floor();
        let y = ((0.5 - ndc.y * 0.5) * h as f32).floor();
        assert!(
            (0.0..w as f32).contains(&x) && (0.0..h as f32).contains(&y),
            "{p} is off screen"
        );
        (x as u32, y as u32)
    }

    fn project(p: Vec3) -> (u32, u32) {
        project_with(&camera(), W, H, p)
    }

    fn diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> i32 {
        (0..3)
            .map(|i| (i32::from(a[i]) - i32::from(b[i])).abs())
            .sum()
    }

    const WHITE: image::Rgba<u8> = image::Rgba([255, 255, 255, 255]);

    /// The top of segment `s` (its upper face, seen from above).
    fn segment_top(f: &Frame, s: usize) -> Vec3 {
        let seg = &f.actuators[0].segments[s];
        seg.center + seg.rotation * Vec3::new(0.0, 0.0, HALF_WIDTH * 0.9)
    }

    #[test]
    fn renders_actuator_scene() {
        let mut r = renderer(W, H);
        let f = frame(Some(1.0));
        let img = r.render(&f, &camera()).expect("render");
        let _ = img.save(std::env::temp_dir().join("render_test.png"));
        assert_eq!(img.dimensions(), (W, H));

        let differing = img.pixels().filter(|p| diff(p, &WHITE) > 6).count();
        assert!(
            differing > (W * H / 4) as usize,
            "only {differing} of {} pixels differ from the background",
            W * H
        );
        let ground_only = r
            .render(
                &Frame {
                    ground_y: Some(0.0),
                    ..Frame::default()
                },
                &camera(),
            )
            .expect("render ground");
        for s in [1, 3, 5] {
            let (cx, cy) = project(segment_top(&f, s));
            for (x, y) in [(cx, cy), (cx + 1, cy), (cx, cy + 1), (cx - 1, cy)] {
                let p = img.get_pixel(x, y);
                let g = ground_only.get_pixel(x, y);
                assert!(
                    diff(p, &WHITE) > 40,
                    "body pixel ({x},{y}) {p:?} looks like the background"
                );
                assert!(
                    diff(p, g) > 40,
                    "body pixel ({x},{y}) {p:?} looks like the ground {g:?}"
                );
                // Soft orange: red clearly above blue.
                assert!(p[0] > p[2] + 30, "body pixel ({x},{y}) {p:?} is not orange");
            }
        }
    }

    #[test]
    fn smooth_body_has_no_gap() {
        // 90° in total, seen straight down onto the bending plane (orthographic, no ground):
        // every image row that crosses the body meets one unbroken run of body pixels.
        let (w, h) = (256, 192);
        let mut r = renderer(w, h);
        let mut f = frame_with(90.0, None);
        f.bases.clear();
        f.ground_y = None;
        let cam = Camera {
            position: Vec3::new(0.04, 0.3, -0.04),
            target: Vec3::new(0.04, HEIGHT, -0.04),
            up: Vec3::X,
            fov_deg: 45.0,
            projection: Projection::Orthographic { height: 0.12 },
        };
        let img = r.render(&f, &cam).expect("render");
        let _ = img.save(std::env::temp_dir().join("render_test_gap.png"));
        let mut rows = 0;
        for y in 0..h {
            let body: Vec<u32> = (0..w)
                .filter(|&x| diff(img.get_pixel(x, y), &WHITE) > 90)
                .collect();
            let (Some(&first), Some(&last)) = (body.first(), body.last()) else {
                continue;
            };
            rows += 1;
            for x in first..=last {
                let p = img.get_pixel(x, y);
                assert!(
                    diff(p, &WHITE) > 12,
                    "row {y}: background pixel at x = {x} between the body's edges {first} and {last}"
                );
            }
        }
        assert!(rows > 40, "the body covers only {rows} rows");
        // The outer edge of each joint (where boxes would open a wedge) is body.
        let segs = &f.actuators[0].segments;
        for pair in segs.windows(2) {
            let joint = pair[1].center - pair[1].rotation * Vec3::X * pair[1].half_extents.x;
            let lateral = pair[1].rotation * Vec3::Y;
            for side in [-0.8f32, 0.8] {
                let (x, y) = project_with(&cam, w, h, joint + lateral * (side * HALF_THICK));
                let p = img.get_pixel(x, y);
                assert!(diff(p, &WHITE) > 60, "joint edge ({x},{y}) is {p:?}");
            }
        }
    }

    #[test]
    fn one_segment_rod_is_a_straight_beam() {
        let mut r = renderer(W, H);
        let (segs, _) = chain(Vec3::new(0.0, HEIGHT, 0.0), 1, 0.0);
        let f = Frame {
            actuators: vec![ActuatorView {
                segments: segs.clone(),
                jet: None,
            }],
            ground_y: Some(0.0),
            ..Frame::default()
        };
        let img = r.render(&f, &camera()).expect("render rod");
        for along in [0.1f32, 0.5, 0.9] {
            let p = segs[0].center
                + segs[0].rotation
                    * Vec3::new(
                        (along - 0.5) * 2.0 * segs[0].half_extents.x,
                        0.0,
                        HALF_WIDTH * 0.9,
                    );
            let (x, y) = project(p);
            let px = img.get_pixel(x, y);
            assert!(px[0] > px[2] + 30, "rod pixel at {along} is {px:?}");
        }
    }

    #[test]
    fn jet_on_each_side_differs() {
        let mut r = renderer(W, H);
        let plus = r.render(&frame(Some(1.0)), &camera()).expect("render +");
        let minus = r.render(&frame(Some(-1.0)), &camera()).expect("render -");
        let none = r.render(&frame(None), &camera()).expect("render no jet");
        assert!(plus.as_raw() != minus.as_raw());
        let f = frame(None);
        let segs = &f.actuators[0].segments;
        let tip = segs[SEGMENTS - 1].center
            + segs[SEGMENTS - 1].rotation * Vec3::X * segs[SEGMENTS - 1].half_extents.x;
        // A third of the way along each plume, where it is dense and wide.
        let j_plus = jet(segs, tip, 1.0);
        let j_minus = jet(segs, tip, -1.0);
        let (px, py) = project(j_plus.origin + j_plus.direction * 0.012);
        let (mx, my) = project(j_minus.origin + j_minus.direction * 0.012);
        let bluer = |a: &image::Rgba<u8>, b: &image::Rgba<u8>| {
            i32::from(a[2]) - i32::from(a[0]) > i32::from(b[2]) - i32::from(b[0]) + 20
        };
        assert!(
            bluer(plus.get_pixel(px, py), none.get_pixel(px, py)),
            "{:?}",
            plus.get_pixel(px, py)
        );
        assert!(
            bluer(minus.get_pixel(mx, my), none.get_pixel(mx, my)),
            "{:?}",
            minus.get_pixel(mx, my)
        );
        assert!(!bluer(minus.get_pixel(px, py), none.get_pixel(px, py)));
        assert!(!bluer(plus.get_pixel(mx, my), none.get_pixel(mx, my)));
    }

    #[test]
    fn channel_tint_colours_the_active_side() {
        let mut plain = renderer(W, H);
        let mut tinted = renderer_with(RenderSettings {
            channel_tint: true,
            ..settings(W, H)
        });
        let f = frame(Some(1.0));
        let a = plain.render(&f, &camera()).expect("plain");
        let b = tinted.render(&f, &camera()).expect("tinted");
        assert!(a.as_raw() != b.as_raw());
        // No jet, no tint.
        let g = frame(None);
        assert!(
            plain.render(&g, &camera()).unwrap().as_raw()
                == tinted.render(&g, &camera()).unwrap().as_raw()
        );
        // The base end is untouched.
        let (x, y) = project(segment_top(&f, 0));
        assert_eq!(a.get_pixel(x, y), b.get_pixel(x, y));
    }

    #[test]
    fn themes_set_the_background() {
        let mut f = frame(None);
        f.ground_y = None;
        let mut light = renderer(W, H);
        let mut dark = renderer_with(RenderSettings {
            theme: Theme::Dark,
            ..settings(W, H)
        });
        let l = light.render(&f, &camera()).expect("light");
        let d = dark.render(&f, &camera()).expect("dark");
        assert_eq!(*l.get_pixel(0, 0), WHITE);
        let c = d.get_pixel(0, 0);
        assert!(
            diff(c, &image::Rgba([0x16, 0x18, 0x1c, 255])) <= 3 && c[3] == 255,
            "dark background {c:?}"
        );
        // Same body either way.
        let (x, y) = project(segment_top(&f, 3));
        assert!(l.get_pixel(x, y)[0] > 120 && d.get_pixel(x, y)[0] > 120);
    }

    #[test]
    fn transparent_background_keeps_alpha() {
        let mut r = renderer_with(RenderSettings {
            transparent: true,
            ..settings(W, H)
        });
        let mut f = frame(Some(1.0));
        f.ground_y = None;
        let img = r.render(&f, &camera()).expect("render");
        let _ = img.save(std::env::temp_dir().join("render_test_transparent.png"));
        assert_eq!(img.get_pixel(0, 0)[3], 0);
        assert_eq!(img.get_pixel(W - 1, H - 1)[3], 0);
        let (x, y) = project(segment_top(&f, 3));
        let body = img.get_pixel(x, y);
        assert_eq!(body[3], 255, "{body:?}");
        assert!(body[0] > body[2] + 30, "{body:?}");
        // The plume is see-through: some pixels partly transparent.
        assert!(img.pixels().any(|p| p[3] > 20 && p[3] < 230));
        // With the ground, the ground is drawn (opaque near the actuator).
        f.ground_y = Some(0.0);
        let img = r.render(&f, &camera()).expect("render with ground");
        let (gx, gy) = project(Vec3::new(0.03, 0.0, 0.03));
        assert_eq!(img.get_pixel(gx, gy)[3], 255);
    }

    #[test]
    fn orthographic_camera_renders() {
        let mut r = renderer(W, H);
        let f = frame(Some(1.0));
        let cam = Camera {
            projection: Projection::Orthographic { height: 0.1 },
            ..camera()
        };
        let img = r.render(&f, &cam).expect("ortho render");
        let (x, y) = project_with(&cam, W, H, segment_top(&f, 3));
        let p = img.get_pixel(x, y);
        assert!(p[0] > p[2] + 30, "{p:?}");
        let persp = r.render(&f, &camera()).expect("perspective");
        assert!(img.as_raw() != persp.as_raw());
    }

    #[test]
    fn shadows_darken_the_ground_under_the_actuator() {
        let mut on = renderer(W, H);
        let mut off = renderer_with(RenderSettings {
            shadows: false,
            ..settings(W, H)
        });
        let f = frame(None);
        let a = on.render(&f, &camera()).expect("shadows on");
        let b = off.render(&f, &camera()).expect("shadows off");
        let _ = a.save(std::env::temp_dir().join("render_test_shadow.png"));
        let light = Vec3::from(LIGHT_TOWARDS).normalize();
        let mut darker = 0;
        for s in 2..6 {
            let seg = &f.actuators[0].segments[s];
            // Where the light ray through the segment's centre meets the ground.
            let g = seg.center - light * (seg.center.y / light.y);
            let (x, y) = project(g);
            let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
            if i32::from(pb[0]) - i32::from(pa[0]) > 25 {
                darker += 1;
            }
        }
        assert!(
            darker >= 3,
            "only {darker} of 4 shadow points are darker with shadows on"
        );
        // Far from the actuator the ground is the same.
        let (x, y) = project(Vec3::new(0.09, 0.0, 0.04));
        assert!(diff(a.get_pixel(x, y), b.get_pixel(x, y)) <= 3);
    }

    #[test]
    fn overlay_text_draws_top_left_only() {
        let mut r = renderer(320, 240);
        let f = frame(Some(1.0));
        let plain = r.render(&f, &camera()).expect("plain");
        let with_text = Frame {
            overlay: vec!["t = 1.250 s".into(), "Q = 60.0 L/min".into()],
            ..f.clone()
        };
        let text = r.render(&with_text, &camera()).expect("text");
        let _ = text.save(std::env::temp_dir().join("render_test_overlay.png"));
        let mut changed = 0;
        for (x, y, p) in text.enumerate_pixels() {
            if p != plain.get_pixel(x, y) {
                changed += 1;
                assert!(x < 160 && y < 80, "overlay changed ({x},{y})");
            }
        }
        assert!(changed > 500, "overlay changed only {changed} pixels");
        let again = r.render(&with_text, &camera()).expect("text again");
        assert!(again.as_raw() == text.as_raw());
    }

    #[test]
    fn bad_msaa_is_rejected() {
        for msaa in [0, 2, 3, 8] {
            match Renderer::new(RenderSettings {
                msaa,
                ..settings(32, 24)
            }) {
                Err(RenderError::BadSettings { reason }) => {
                    assert!(
                        reason.contains("msaa") && !reason.contains('\n'),
                        "{reason}"
                    )
                }
                other => panic!("msaa {msaa}: {other:?}"),
            }
        }
        let mut one = renderer_with(RenderSettings {
            msaa: 1,
            ..settings(W, H)
        });
        assert_eq!(one.settings().msaa, 1);
        one.render(&frame(Some(1.0)), &camera())
            .expect("msaa 1 renders");
    }

    #[test]
    fn bad_sizes_are_rejected_before_the_gpu() {
        for (width, height) in [(0, 10), (100_000, 10), (10, 0), (10, 8193)] {
            match Renderer::new(settings(width, height)) {
                Err(RenderError::BadSize {
                    width: w,
                    height: h,
                    max,
                }) => {
                    assert_eq!((w, h, max), (width, height, MAX_SIDE));
                    let msg = RenderError::BadSize {
                        width: w,
                        height: h,
                        max,
                    }
                    .to_string();
                    assert!(
                        msg.contains(&width.to_string()) && msg.contains("8192"),
                        "{msg}"
                    );
                }
                other => panic!("{width}x{height}: {other:?}"),
            }
        }
    }

    #[test]
    fn bad_camera_is_an_error() {
        let mut r = renderer(32, 24);
        let c = camera();
        let bad = Camera {
            up: c.target - c.position,
            ..c
        };
        match r.render(&frame(None), &bad) {
            Err(e @ RenderError::BadCamera { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("parallel") && !msg.contains('\n'), "{msg}");
            }
            other => panic!("{other:?}"),
        }
        let flat = Camera {
            projection: Projection::Orthographic { height: 0.0 },
            ..c
        };
        match r.render(&frame(None), &flat) {
            Err(e @ RenderError::BadCamera { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("orthographic height") && !msg.contains('\n'),
                    "{msg}"
                );
            }
            other => panic!("{other:?}"),
        }
        // The renderer still works afterwards.
        r.render(&frame(None), &c).expect("render after error");
    }

    #[test]
    fn bad_frames_are_errors_not_panics() {
        let mut r = renderer(32, 24);
        let mut f = frame(Some(1.0));
        f.actuators[0].segments[2].center.x = f32::NAN;
        assert!(matches!(
            r.render(&f, &camera()),
            Err(RenderError::BadFrame { .. })
        ));
        let mut f = frame(Some(1.0));
        if let Some(j) = &mut f.actuators[0].jet {
            j.direction = Vec3::ZERO;
        }
        assert!(matches!(
            r.render(&f, &camera()),
            Err(RenderError::BadFrame { .. })
        ));
        let mut g = frame(None);
        g.ground_y = Some(f32::INFINITY);
        assert!(matches!(
            r.render(&g, &camera()),
            Err(RenderError::BadFrame { .. })
        ));
        // Degenerate but finite input draws without complaint.
        f.actuators[0].jet = Some(JetView {
            origin: Vec3::ZERO,
            direction: Vec3::X,
            length: 0.0,
            radius: -1.0,
        });
        f.bases[0].half_extents = Vec3::ZERO;
        f.bases[0].rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        f.actuators[0].segments[1].half_extents = Vec3::ZERO;
        f.actuators[0].segments[2].rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        f.ground_y = None;
        f.overlay = vec![String::new(), "\u{7}\n\tx\u{1F600}".into()];
        r.render(&f, &camera()).expect("degenerate frame");
        r.render(&Frame::default(), &camera()).expect("empty frame");
        f.actuators.push(ActuatorView {
            segments: Vec::new(),
            jet: None,
        });
        r.render(&f, &camera()).expect("empty actuator");
    }

    #[test]
    fn many_segments_grow_the_buffers() {
        let mut r = renderer(32, 24);
        let mut f = frame(None);
        let seg = f.actuators[0].segments[0];
        f.actuators[0].segments = vec![seg; 1000];
        r.render(&f, &camera()).expect("render many");
        r.render(&frame(None), &camera())
            .expect("render after growing");
    }

    #[test]
    fn rendering_is_deterministic() {
        for s in [
            settings(W, H),
            RenderSettings {
                transparent: true,
                theme: Theme::Dark,
                channel_tint: true,
                ..settings(W, H)
            },
        ] {
            let mut r = renderer_with(s);
            let mut f = frame(Some(1.0));
            f.overlay = vec!["t = 0.500 s".into()];
            let a = r.render(&f, &camera()).expect("first render");
            let b = r.render(&f, &camera()).expect("second render");
            assert!(a.as_raw() == b.as_raw(), "two renders of one frame differ");
        }
    }

    fn ground_frame() -> Frame {
        Frame {
            ground_y: Some(0.0),
            ..Frame::default()
        }
    }

    fn solid(center: Vec3, shape: SolidShape, role: SolidRole) -> SolidView {
        SolidView {
            center,
            rotation: Quat::from_rotation_y(0.4),
            shape,
            role,
        }
    }

    /// Where the solids of the tests stand: near the point the camera looks at.
    const SOLID_AT: Vec3 = Vec3::new(0.045, 0.012, -0.01);

    fn shapes() -> [(&'static str, SolidShape); 3] {
        [
            (
                "box",
                SolidShape::Box {
                    half_extents: Vec3::new(0.012, 0.008, 0.009),
                },
            ),
            (
                "capsule",
                SolidShape::Capsule {
                    radius: 0.007,
                    half_length: 0.01,
                },
            ),
            ("sphere", SolidShape::Sphere { radius: 0.01 }),
        ]
    }

    /// Pixels far from the solids (image corners and a ground point beyond them).
    fn far_pixels() -> Vec<(u32, u32)> {
        let mut v = vec![(0, 0), (W - 1, 0), (0, H - 1), (W - 1, H - 1)];
        v.push(project(Vec3::new(0.09, 0.0, 0.04)));
        v
    }

    #[test]
    fn solids_draw_where_they_project() {
        for theme in [Theme::Light, Theme::Dark] {
            let mut r = renderer_with(RenderSettings {
                theme,
                ..settings(W, H)
            });
            let ground = r.render(&ground_frame(), &camera()).expect("ground");
            for (name, shape) in shapes() {
                for role in [SolidRole::Body, SolidRole::Object] {
                    let f = Frame {
                        solids: vec![solid(SOLID_AT, shape, role)],
                        ..ground_frame()
                    };
                    let img = r.render(&f, &camera()).expect("render solid");
                    let _ = img.save(std::env::temp_dir().join(format!("render_test_{name}.png")));
                    // Its centre and a point just inside its top, seen from above.
                    for p in [SOLID_AT, SOLID_AT + Vec3::Y * 0.006] {
                        let (x, y) = project(p);
                        let (a, b) = (img.get_pixel(x, y), ground.get_pixel(x, y));
                        assert!(
                            diff(a, b) > 40,
                            "{theme:?} {name} {role:?} at ({x},{y}): {a:?} looks like the ground {b:?}"
                        );
                    }
                    for (x, y) in far_pixels() {
                        let (a, b) = (img.get_pixel(x, y), ground.get_pixel(x, y));
                        assert!(
                            diff(a, b) <= 3,
                            "{name}: far pixel ({x},{y}) {a:?} vs {b:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn bodies_and_objects_differ_in_colour() {
        let mut r = renderer(W, H);
        let (x, y) = project(SOLID_AT + Vec3::Y * 0.006);
        let mut colours = Vec::new();
        for role in [SolidRole::Body, SolidRole::Object] {
            let f = Frame {
                solids: vec![solid(SOLID_AT, SolidShape::Sphere { radius: 0.01 }, role)],
                ..ground_frame()
            };
            colours.push(*r.render(&f, &camera()).expect("render").get_pixel(x, y));
        }
        let (body, object) = (colours[0], colours[1]);
        assert!(
            diff(&body, &object) > 60,
            "body {body:?}, object {object:?}"
        );
        // The body is a grey (channels close), the object amber (red well above blue).
        let spread = |p: &image::Rgba<u8>| i32::from(p[0]) - i32::from(p[2]);
        assert!(spread(&body).abs() < 40, "body {body:?} is not greyish");
        assert!(spread(&object) > 80, "object {object:?} is not amber");
        // Neither looks like the bases or the actuators.
        let base = frame(None);
        let img = r.render(&base, &camera()).expect("actuator frame");
        let (bx, by) = project(segment_top(&base, 3));
        let actuator = img.get_pixel(bx, by);
        assert!(
            diff(actuator, &object) > 40,
            "{actuator:?} vs object {object:?}"
        );
    }

    #[test]
    fn solids_cast_shadows_on_the_ground() {
        let mut on = renderer(W, H);
        let mut off = renderer_with(RenderSettings {
            shadows: false,
            ..settings(W, H)
        });
        let light = Vec3::from(LIGHT_TOWARDS).normalize();
        // High enough, and seen from above, that the shadow lies clear of the solid.
        let center = Vec3::new(0.05, 0.035, 0.0);
        let cam = Camera::preset(
            CameraPreset::Top,
            Vec3::new(0.04, 0.0, -0.015),
            0.05,
            Vec3::Y,
        );
        let project = |p: Vec3| project_with(&cam, W, H, p);
        for (name, shape) in shapes() {
            let f = Frame {
                solids: vec![solid(center, shape, SolidRole::Object)],
                ..ground_frame()
            };
            let a = on.render(&f, &cam).expect("shadows on");
            let b = off.render(&f, &cam).expect("shadows off");
            let _ = a.save(std::env::temp_dir().join(format!("render_test_shadow_{name}.png")));
            // Where the light ray through the centre meets the ground.
            let g = center - light * (center.y / light.y);
            let (x, y) = project(g);
            let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
            assert!(
                i32::from(pb[0]) - i32::from(pa[0]) > 25,
                "{name}: ground in the shadow {pa:?}, unshadowed {pb:?}"
            );
            // Darker than the ground beside the shadow, too, which shadows leave alone.
            let (fx, fy) = project(g - Vec3::new(0.025, 0.0, 0.0));
            let beside = a.get_pixel(fx, fy);
            assert!(
                i32::from(beside[0]) - i32::from(pa[0]) > 25,
                "{name}: {pa:?} vs {beside:?}"
            );
            assert!(diff(beside, b.get_pixel(fx, fy)) <= 3);
        }
    }

    /// An arc of `n` points on the ground (at a height the trail ignores), oldest first.
    fn arc(n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let a = 2.6 * i as f32 / (n - 1) as f32;
                Vec3::new(0.045 + 0.03 * a.cos(), 0.01, -0.01 + 0.03 * a.sin())
            })
            .collect()
    }

    fn trail_camera() -> Camera {
        Camera::preset(
            CameraPreset::ThreeQuarter,
            Vec3::new(0.045, 0.0, -0.01),
            0.04,
            Vec3::Y,
        )
    }

    #[test]
    fn trail_fades_in_along_its_path() {
        let mut r = renderer(W, H);
        let cam = trail_camera();
        let ground = r.render(&ground_frame(), &cam).expect("ground");
        let points = arc(60);
        let f = Frame {
            trail: points.clone(),
            ..ground_frame()
        };
        let img = r.render(&f, &cam).expect("trail");
        let _ = img.save(std::env::temp_dir().join("render_test_trail.png"));
        let change = |i: usize| {
            let p = Vec3::new(points[i].x, 0.0, points[i].z);
            let (x, y) = project_with(&cam, W, H, p);
            diff(img.get_pixel(x, y), ground.get_pixel(x, y))
        };
        let (oldest, newest) = (change(2), change(57));
        assert!(
            newest > 60,
            "the newest end changes the ground by only {newest}"
        );
        assert!(newest > oldest + 40, "newest {newest}, oldest {oldest}");
        let changed = (10..60).filter(|&i| change(i) > 12).count();
        assert!(
            changed >= 45,
            "only {changed} of 50 points along the trail show it"
        );
        // Away from the path the ground is untouched.
        let (x, y) = project_with(&cam, W, H, Vec3::new(0.045, 0.0, -0.01));
        assert_eq!(img.get_pixel(x, y), ground.get_pixel(x, y));
        // Repeated points change nothing; none without a ground.
        let mut doubled = Vec::new();
        for p in &points {
            doubled.extend([*p, *p, *p]);
        }
        let g = Frame {
            trail: doubled,
            ..ground_frame()
        };
        assert!(r.render(&g, &cam).expect("doubled").as_raw() == img.as_raw());
        let no_ground = Frame {
            trail: points,
            ..Frame::default()
        };
        let empty = r.render(&Frame::default(), &cam).expect("empty");
        assert!(r.render(&no_ground, &cam).expect("no ground").as_raw() == empty.as_raw());
    }

    #[test]
    fn short_trails_draw_nothing() {
        let mut r = renderer(W, H);
        let cam = trail_camera();
        let ground = r.render(&ground_frame(), &cam).expect("ground");
        let p = Vec3::new(0.05, 0.0, 0.0);
        for trail in [vec![], vec![p], vec![p; 7], vec![p, p + Vec3::Y * 0.01]] {
            let f = Frame {
                trail,
                ..ground_frame()
            };
            let img = r.render(&f, &cam).expect("short trail");
            assert!(img.as_raw() == ground.as_raw());
        }
    }

    #[test]
    fn bad_solids_and_trails_are_errors() {
        let mut r = renderer(32, 24);
        let good = solid(
            SOLID_AT,
            SolidShape::Sphere { radius: 0.01 },
            SolidRole::Body,
        );
        let nan = f32::NAN;
        let bad = [
            SolidView {
                center: Vec3::new(nan, 0.0, 0.0),
                ..good
            },
            SolidView {
                rotation: Quat::from_xyzw(0.0, f32::INFINITY, 0.0, 1.0),
                ..good
            },
            SolidView {
                shape: SolidShape::Box {
                    half_extents: Vec3::new(0.01, 0.0, 0.01),
                },
                ..good
            },
            SolidView {
                shape: SolidShape::Box {
                    half_extents: Vec3::new(0.01, nan, 0.01),
                },
                ..good
            },
            SolidView {
                shape: SolidShape::Sphere { radius: -0.01 },
                ..good
            },
            SolidView {
                shape: SolidShape::Sphere {
                    radius: f32::INFINITY,
                },
                ..good
            },
            SolidView {
                shape: SolidShape::Capsule {
                    radius: 0.0,
                    half_length: 0.01,
                },
                ..good
            },
            SolidView {
                shape: SolidShape::Capsule {
                    radius: 0.01,
                    half_length: -0.01,
                },
                ..good
            },
        ];
        for b in bad {
            let f = Frame {
                solids: vec![good, b],
                ..frame(None)
            };
            match r.render(&f, &camera()) {
                Err(RenderError::BadFrame { reason }) => {
                    assert!(
                        reason.contains("solid 1 (body)") && !reason.contains('\n'),
                        "{reason}"
                    );
                }
                other => panic!("{b:?}: {other:?}"),
            }
        }
        let mut trail = arc(5);
        trail[2].z = f32::NEG_INFINITY;
        // Checked even when there is no ground to draw it on.
        for ground_y in [Some(0.0), None] {
            let f = Frame {
                trail: trail.clone(),
                ground_y,
                ..Frame::default()
            };
            match r.render(&f, &camera()) {
                Err(RenderError::BadFrame { reason }) => {
                    assert!(reason.contains("trail point 2"), "{reason}")
                }
                other => panic!("{other:?}"),
            }
        }
        // Degenerate but usable: a zero quaternion (drawn unrotated), a capsule with no
        // cylinder.
        let f = Frame {
            solids: vec![
                SolidView {
                    rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                    ..good
                },
                SolidView {
                    shape: SolidShape::Capsule {
                        radius: 0.005,
                        half_length: 0.0,
                    },
                    ..good
                },
            ],
            trail: arc(5),
            ..frame(Some(1.0))
        };
        r.render(&f, &camera()).expect("usable solids");
    }

    #[test]
    fn renderer_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<Renderer>();
    }

    /// `n` actuators of 8 segments in a row along Z, 30 mm apart, each bent differently.
    fn row_of_actuators(n: usize) -> Frame {
        let mut f = Frame {
            ground_y: Some(0.0),
            ..Frame::default()
        };
        for i in 0..n {
            let z = -0.03 * i as f32;
            let bend = -60.0 + 120.0 * i as f32 / (n.max(2) - 1) as f32;
            let (segs, tip) = chain(Vec3::new(0.0, HEIGHT, z), SEGMENTS, bend);
            let s = if i % 2 == 0 { 1.0 } else { -1.0 };
            let j = jet(&segs, tip, s);
            f.bases.push(Cuboid {
                center: Vec3::new(-0.006, HEIGHT, z),
                rotation: straight(),
                half_extents: Vec3::new(0.006, 0.004, 0.008),
            });
            f.actuators.push(ActuatorView {
                segments: segs,
                jet: Some(j),
            });
        }
        f
    }

    fn time(r: &mut Renderer, f: &Frame, cam: &Camera, label: &str) {
        r.render(f, cam).expect("warm-up render");
        let n = 20;
        let start = std::time::Instant::now();
        for _ in 0..n {
            r.render(f, cam).expect("render");
        }
        let ms = start.elapsed().as_secs_f64() * 1000.0 / f64::from(n);
        eprintln!(
            "{}: 640x480, {label}: {ms:.1} ms per frame",
            r.adapter_info()
        );
    }

    /// Times 640x480 renders (4x MSAA, shadows); run with `--ignored --nocapture`.
    #[test]
    #[ignore]
    fn time_640x480() {
        let mut r = renderer(640, 480);
        let mut one = frame(Some(1.0));
        one.overlay = vec!["t = 1.250 s".into(), "Q = 60.0 L/min".into()];
        time(&mut r, &one, &camera(), "1 actuator x 8 segments");
        let row = row_of_actuators(12);
        let cam = Camera::preset(
            CameraPreset::ThreeQuarter,
            Vec3::new(0.05, HEIGHT, -0.165),
            0.2,
            Vec3::Y,
        );
        let _ = r
            .render(&row, &cam)
            .map(|img| img.save(std::env::temp_dir().join("render_test_row.png")));
        time(&mut r, &row, &cam, "12 actuators x 8 segments");
        let look = Camera::preset(
            CameraPreset::ThreeQuarter,
            Vec3::new(0.02, 0.01, 0.005),
            0.09,
            Vec3::Y,
        );
        time(
            &mut r,
            &solids_scene(),
            &look,
            "3 solids, 4 legs, 1 actuator, trail",
        );
        let mut plain = renderer_with(RenderSettings {
            shadows: false,
            msaa: 1,
            ..settings(640, 480)
        });
        time(&mut plain, &row, &cam, "12 x 8, no shadows, no MSAA");
        let mut no_shadow = renderer_with(RenderSettings {
            shadows: false,
            ..settings(640, 480)
        });
        time(
            &mut no_shadow,
            &one,
            &camera(),
            "1 actuator, no shadows, MSAA 4",
        );
    }

    /// A box body on four short legs with an actuator on top, a sphere and a capsule object
    /// and the body's curved trail.
    fn solids_scene() -> Frame {
        let body_at = Vec3::new(0.045, 0.02, -0.01);
        let turn = Quat::from_rotation_y(0.35);
        let half = Vec3::new(0.03, 0.006, 0.02);
        let mut f = ground_frame();
        f.solids.push(SolidView {
            center: body_at,
            rotation: turn,
            shape: SolidShape::Box { half_extents: half },
            role: SolidRole::Body,
        });
        for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let corner = turn * Vec3::new(sx * (half.x - 0.005), 0.0, sz * (half.z - 0.005));
            f.bases.push(Cuboid {
                center: Vec3::new(body_at.x, 0.007, body_at.z) + corner,
                rotation: turn,
                half_extents: Vec3::new(0.003, 0.007, 0.003),
            });
        }
        let (segs, tip) = chain(Vec3::ZERO, SEGMENTS, 50.0);
        let mount = body_at + turn * Vec3::new(half.x, half.y + HALF_WIDTH, 0.0);
        let segments: Vec<Cuboid> = segs
            .iter()
            .map(|s| Cuboid {
                center: mount + turn * s.center * 0.6,
                rotation: turn * s.rotation,
                half_extents: s.half_extents * 0.6,
            })
            .collect();
        let j = jet(&segments, mount + turn * tip * 0.6, 1.0);
        f.actuators.push(ActuatorView {
            segments,
            jet: Some(JetView {
                length: 0.02,
                radius: 0.007,
                ..j
            }),
        });
        f.solids.push(SolidView {
            center: Vec3::new(0.115, 0.012, 0.03),
            rotation: Quat::IDENTITY,
            shape: SolidShape::Sphere { radius: 0.012 },
            role: SolidRole::Object,
        });
        f.solids.push(SolidView {
            center: Vec3::new(-0.005, 0.006, 0.045),
            rotation: Quat::from_rotation_y(-0.8),
            shape: SolidShape::Capsule {
                radius: 0.006,
                half_length: 0.012,
            },
            role: SolidRole::Object,
        });
        // The body's path so far: a bend towards where it stands now.
        f.trail = (0..=80)
            .map(|i| {
                let t = i as f32 / 80.0;
                Vec3::new(
                    -0.09 + 0.135 * t,
                    0.0,
                    0.06 * (1.0 - t) * (1.0 - t) - 0.01 + 0.03 * (std::f32::consts::PI * t).sin(),
                )
            })
            .collect();
        f.overlay = vec!["t = 2.000 s".into()];
        f
    }

    /// Writes /tmp/solids_look.png, /tmp/solids_look_dark.png and /tmp/solids_look_back.png
    /// (640x480); run with `--ignored`.
    #[test]
    #[ignore]
    fn save_solids_look() {
        let f = solids_scene();
        let cam = Camera::preset(
            CameraPreset::ThreeQuarter,
            Vec3::new(0.02, 0.01, 0.005),
            0.09,
            Vec3::Y,
        );
        // From the other side too, where the shadows are not hidden behind what casts them.
        let back = Camera {
            position: cam.target + Vec3::new(-0.2, 0.18, 0.16),
            ..cam
        };
        for (theme, cam, name) in [
            (Theme::Light, cam, ""),
            (Theme::Dark, cam, "_dark"),
            (Theme::Light, back, "_back"),
        ] {
            let mut r = renderer_with(RenderSettings {
                theme,
                ..settings(640, 480)
            });
            r.render(&f, &cam)
                .expect("render")
                .save(format!("/tmp/solids_look{name}.png"))
                .expect("save");
        }
    }

    /// Writes figure renders (light and dark) to /tmp/render_light.png and
    /// /tmp/render_dark.png; run with `--ignored`.
    #[test]
    #[ignore]
    fn save_figures() {
        let mut f = frame_with(60.0, Some(1.0));
        f.overlay = vec!["t = 1.250 s".into(), "Q = 60.0 L/min".into()];
        for (theme, name) in [(Theme::Light, "light"), (Theme::Dark, "dark")] {
            let mut r = renderer_with(RenderSettings {
                theme,
                channel_tint: true,
                ..settings(480, 360)
            });
            let img = r.render(&f, &camera()).expect("render");
            img.save(format!("/tmp/render_{name}.png")).expect("save");
        }
        let mut r = renderer(480, 360);
        let row = row_of_actuators(12);
        let cam = Camera::preset(
            CameraPreset::ThreeQuarter,
            Vec3::new(0.05, HEIGHT, -0.165),
            0.2,
            Vec3::Y,
        );
        r.render(&row, &cam)
            .expect("row")
            .save("/tmp/render_row.png")
            .expect("save");
        let top = Camera::preset(
            CameraPreset::Top,
            Vec3::new(0.045, HEIGHT, -0.01),
            0.07,
            Vec3::Y,
        );
        r.render(&f, &top)
            .expect("top")
            .save("/tmp/render_top.png")
            .expect("save");
        let side = Camera::preset(
            CameraPreset::Side,
            Vec3::new(0.045, HEIGHT, -0.01),
            0.07,
            Vec3::Y,
        );
        r.render(&f, &side)
            .expect("side")
            .save("/tmp/render_side.png")
            .expect("save");
    }
}
