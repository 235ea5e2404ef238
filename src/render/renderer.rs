//! The off-screen renderer: wgpu device, pipelines, targets and readback.

use std::sync::{Arc, Mutex, mpsc};

use bytemuck::{Pod, Zeroable};
use glam::{Quat, Vec3};
use wgpu::util::DeviceExt;

use super::frame::{Camera, Cuboid, Frame};
use super::mesh::{self, MeshRange, Vertex};

/// Largest image side accepted, whatever the device allows.
pub const MAX_SIDE: u32 = 8192;

/// Colour format of the render targets: the shader works in linear, the target encodes sRGB.
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format.
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Multisampling wanted; falls back to 1 where the adapter cannot do it.
const WANTED_SAMPLES: u32 = 4;
/// Instances the instance buffer holds before it first grows.
const INITIAL_INSTANCES: u64 = 256;

// Scene look (colours are sRGB 0..1, converted to linear before use).
const GROUND_SRGB: [f32; 3] = [0.86, 0.86, 0.84];
const BASE_SRGB: [f32; 3] = [0.50, 0.52, 0.55];
const SEGMENT_SRGB: [[f32; 3]; 2] = [[0.96, 0.62, 0.36], [0.33, 0.72, 0.70]];
/// sRGB factor applied to every other segment so neighbours read apart.
const ALTERNATE_SHADE: f32 = 0.88;
const JET_SRGB: [f32; 3] = [0.22, 0.58, 1.0];
const JET_OPACITY: f32 = 0.78;
/// Unit vector towards the light is this, normalised: above, to the right and in front.
const LIGHT_TOWARDS: [f32; 3] = [0.45, 1.0, 0.6];
const AMBIENT: f32 = 0.30;
/// Grid spacings on the ground (m).
const GRID_MINOR: f32 = 0.01;
const GRID_MAJOR: f32 = 0.05;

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

/// How the renderer draws: image size and background.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width (pixels), 1..=8192.
    pub width: u32,
    /// Image height (pixels), 1..=8192.
    pub height: u32,
    /// Background colour, **sRGB** components in 0..1 (as a colour picker shows them); the
    /// rendered image's background pixels are these values times 255.
    pub background: [f32; 3],
}

impl Default for RenderSettings {
    /// 640x480 on a pale blue-grey.
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            background: [0.93, 0.95, 0.97],
        }
    }
}

/// Per-frame constants, laid out as `Globals` in `shaders/scene.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    camera_pos: [f32; 4],
    light_dir: [f32; 4],
    background: [f32; 4],
    ground: [f32; 4],
    shadow: [f32; 4],
}

/// One drawn object: a unit mesh moved, turned and scaled, with a colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
struct Instance {
    /// xyz: centre (m); w: kind (0 solid, 1 ground, 2 jet).
    center_kind: [f32; 4],
    /// Unit quaternion (x, y, z, w).
    rotation: [f32; 4],
    /// xyz: scale of the unit mesh (m), never zero; w unused.
    scale: [f32; 4],
    /// rgb: linear colour; a: opacity.
    color: [f32; 4],
}

const KIND_SOLID: f32 = 0.0;
const KIND_GROUND: f32 = 1.0;
const KIND_JET: f32 = 2.0;
const KIND_SHADOW: f32 = 3.0;

/// Share of the direct light that still reaches the ground in a shadow.
const SHADOW_DIRECT: f32 = 0.3;
/// Shadows are pulled this fraction of the way towards the eye so they beat the ground in the
/// depth test without moving on screen.
const SHADOW_PULL: f32 = 5e-4;

/// Smallest scale along any axis, so normals (divided by the scale) stay finite.
const MIN_SCALE: f32 = 1e-7;

impl Instance {
    fn new(
        center: Vec3,
        rotation: Quat,
        scale: Vec3,
        kind: f32,
        color: [f32; 3],
        alpha: f32,
    ) -> Self {
        let scale = scale.abs().max(Vec3::splat(MIN_SCALE));
        Instance {
            center_kind: [center.x, center.y, center.z, kind],
            rotation: rotation.to_array(),
            scale: [scale.x, scale.y, scale.z, 0.0],
            color: [color[0], color[1], color[2], alpha],
        }
    }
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

fn scaled(c: [f32; 3], f: f32) -> [f32; 3] {
    c.map(|x| x * f)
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

/// An off-screen renderer for [`Frame`]s.
///
/// Owns the wgpu instance, adapter, device and queue, the pipelines, the unit meshes, a 4x
/// multisampled colour target with a matching depth target, the single-sample resolve target
/// and the readback buffer. It knows nothing about physics: give it plain [`Frame`] data.
///
/// Rendering is deterministic: the same frame and camera give the same bytes on the same
/// machine and driver.
pub struct Renderer {
    // Field order is drop order: resources first, the device after, the instance last.
    targets: Targets,
    solid_pipeline: wgpu::RenderPipeline,
    jet_pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    cube: MeshRange,
    cone: MeshRange,
    quad: MeshRange,
    instance_buffer: wgpu::Buffer,
    instance_capacity: u64,
    scratch: Vec<Instance>,
    queue: wgpu::Queue,
    device: wgpu::Device,
    errors: ErrorSink,
    info: String,
    width: u32,
    height: u32,
    background: [f32; 3],
    sample_count: u32,
    _adapter: wgpu::Adapter,
    _instance: wgpu::Instance,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("adapter", &self.info)
            .field("width", &self.width)
            .field("height", &self.height)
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

impl Renderer {
    /// Opens a graphics adapter (Vulkan or GL; `WGPU_BACKEND` overrides, e.g.
    /// `WGPU_BACKEND=gl`) and builds everything needed to render `settings.width` x
    /// `settings.height` images.
    ///
    /// # Errors
    ///
    /// [`RenderError::BadSize`] for a zero side or one above 8192 (checked before the GPU is
    /// touched) or above the device's texture limit; [`RenderError::BadSettings`] for a
    /// background that is not finite; [`RenderError::NoAdapter`] when no adapter exists;
    /// [`RenderError::RequestDevice`] or [`RenderError::Gpu`] when the device fails.
    pub fn new(settings: RenderSettings) -> Result<Renderer, RenderError> {
        let RenderSettings {
            width,
            height,
            background,
        } = settings;
        check_size(width, height, MAX_SIDE)?;
        if background.iter().any(|c| !c.is_finite()) {
            return Err(RenderError::BadSettings {
                reason: format!(
                    "background {background:?} must be three finite sRGB components in 0..1"
                ),
            });
        }
        let background = background.map(|c| c.clamp(0.0, 1.0));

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
        let max = MAX_SIDE.min(limits.max_texture_dimension_2d);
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
                .sample_count_supported(WANTED_SAMPLES)
        };
        let sample_count = if samples_ok(COLOR_FORMAT) && samples_ok(DEPTH_FORMAT) {
            WANTED_SAMPLES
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
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Globals>() as u64),
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &bind_group_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });

        let vertex_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let instance_attributes = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4
        ];
        let buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &vertex_attributes,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attributes,
            }),
        ];
        let make_pipeline = |label: &str, jet: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    // The jet is an open cone, seen from inside and out.
                    cull_mode: if jet { None } else { Some(wgpu::Face::Back) },
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(!jet),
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
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: Some(if jet {
                            wgpu::BlendState::ALPHA_BLENDING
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
        let solid_pipeline = make_pipeline("solid", false);
        let jet_pipeline = make_pipeline("jet", true);

        let mut all = mesh::MeshData::default();
        let cube = mesh::append(&mut all, &mesh::unit_cube());
        let cone = mesh::append(&mut all, &mesh::unit_cone(mesh::CONE_SLICES));
        let quad = mesh::append(&mut all, &mesh::unit_quad());
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("unit meshes: vertices"),
            contents: bytemuck::cast_slice(&all.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("unit meshes: indices"),
            contents: bytemuck::cast_slice(&all.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let instance_buffer = create_instance_buffer(&device, INITIAL_INSTANCES);
        let targets = create_targets(&device, width, height, sample_count);
        scopes.pop("creating the renderer's pipelines and targets", &errors)?;

        Ok(Renderer {
            targets,
            solid_pipeline,
            jet_pipeline,
            globals,
            bind_group,
            vertices,
            indices,
            cube,
            cone,
            quad,
            instance_buffer,
            instance_capacity: INITIAL_INSTANCES,
            scratch: Vec::new(),
            queue,
            device,
            errors,
            info,
            width,
            height,
            background,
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
        self.width
    }

    /// Image height (pixels).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Draws `frame` seen from `camera` and reads the image back (alpha 255 everywhere).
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
        let aspect = self.width as f32 / self.height as f32;
        let distance = camera.checked_distance()?;
        let ground = fill_instances(&mut self.scratch, frame, camera, distance)?;

        // Clip planes: near at 1/100 of the viewing distance, far beyond everything drawn.
        let near = distance * 0.01;
        let mut far = distance * 100.0;
        for inst in &self.scratch {
            let c = Vec3::new(
                inst.center_kind[0],
                inst.center_kind[1],
                inst.center_kind[2],
            );
            let s = Vec3::new(inst.scale[0], inst.scale[1], inst.scale[2]);
            // A unit mesh fits in a sphere of radius sqrt(2) (cone) or sqrt(3) (cube).
            let reach = (c - camera.position).length() + s.length() * 1.8;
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
        let bg_linear = linear3(self.background);
        let globals = Globals {
            view_proj: view_proj.to_cols_array_2d(),
            camera_pos: camera.position.extend(1.0).to_array(),
            light_dir: light.extend(AMBIENT).to_array(),
            background: [bg_linear[0], bg_linear[1], bg_linear[2], 1.0],
            ground: [
                GRID_MINOR,
                GRID_MAJOR,
                distance * GROUND_FADE_START,
                distance * GROUND_FADE_END,
            ],
            shadow: [
                frame.ground_y.unwrap_or(0.0),
                SHADOW_DIRECT,
                SHADOW_PULL,
                0.0,
            ],
        };

        let count = self.scratch.len() as u64;
        let instance_size = std::mem::size_of::<Instance>() as u64;
        let max_instances =
            (self.device.limits().max_buffer_size / instance_size).min(u64::from(u32::MAX));
        if count > max_instances {
            return Err(RenderError::BadFrame {
                reason: format!(
                    "{count} boxes and jets are more than this device can draw at once ({max_instances})"
                ),
            });
        }

        let scopes = Scopes::push(&self.device);
        if count > self.instance_capacity {
            let capacity = count.next_power_of_two().min(max_instances).max(count);
            self.instance_buffer = create_instance_buffer(&self.device, capacity);
            self.instance_capacity = capacity;
        }
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        if count > 0 {
            self.queue.write_buffer(
                &self.instance_buffer,
                0,
                bytemuck::cast_slice(&self.scratch),
            );
        }

        let n_ground = u32::from(ground);
        let n_jets = self
            .scratch
            .iter()
            .filter(|i| i.center_kind[3] == KIND_JET)
            .count() as u32;
        let n_total = self.scratch.len() as u32;
        let n_boxes = n_total - n_ground - n_jets;

        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let t = &self.targets;
            let (view, resolve_target) = match &t.msaa_view {
                Some(msaa) => (msaa, Some(&t.resolve_view)),
                None => (&t.resolve_view, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: f64::from(bg_linear[0]),
                            g: f64::from(bg_linear[1]),
                            b: f64::from(bg_linear[2]),
                            a: 1.0,
                        }),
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
            if n_total > 0 {
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_vertex_buffer(0, self.vertices.slice(..));
                pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.set_pipeline(&self.solid_pipeline);
                // Each draw binds its own slice of the instance buffer and starts at instance 0,
                // and indices already include their vertex offset: no base-vertex or
                // first-instance support needed (some GL drivers lack them).
                let instances = &self.instance_buffer;
                let draw =
                    |pass: &mut wgpu::RenderPass<'_>, mesh: MeshRange, first: u32, n: u32| {
                        if n > 0 {
                            let start = u64::from(first) * instance_size;
                            let end = start + u64::from(n) * instance_size;
                            pass.set_vertex_buffer(1, instances.slice(start..end));
                            pass.draw_indexed(
                                mesh.first_index..mesh.first_index + mesh.index_count,
                                0,
                                0..n,
                            );
                        }
                    };
                draw(&mut pass, self.quad, 0, n_ground);
                draw(&mut pass, self.cube, n_ground, n_boxes);
                if n_jets > 0 {
                    pass.set_pipeline(&self.jet_pipeline);
                    draw(&mut pass, self.cone, n_ground + n_boxes, n_jets);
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
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit(Some(encoder.finish()));
        if let Err(e) = scopes.pop("rendering a frame", &self.errors) {
            // The instance buffer may be the part that failed (a regrowth out of memory):
            // make the next frame allocate a fresh one.
            self.instance_capacity = 0;
            return Err(e);
        }
        self.read_back()
    }

    /// Maps the readback buffer, strips the row padding and returns the image.
    fn read_back(&self) -> Result<image::RgbaImage, RenderError> {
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
        let row = self.width as usize * 4;
        let padded = self.targets.padded_bytes_per_row as usize;
        let mut pixels = Vec::with_capacity(row * self.height as usize);
        let copied = match buffer.get_mapped_range(..) {
            Ok(view) => {
                for y in 0..self.height as usize {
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
        for px in pixels.chunks_exact_mut(4) {
            px[3] = 255;
        }
        image::RgbaImage::from_raw(self.width, self.height, pixels).ok_or_else(|| {
            RenderError::Readback {
                message: "the read-back pixel data has the wrong length".to_string(),
            }
        })
    }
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

/// Ground fog starts and ends at these multiples of the camera's viewing distance; the ground
/// quad reaches a little beyond the end, so its edge is never seen.
const GROUND_FADE_START: f32 = 2.5;
const GROUND_FADE_END: f32 = 12.0;
const GROUND_HALF_SIZE: f32 = 14.0;

fn create_instance_buffer(device: &wgpu::Device, capacity: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("instances"),
        size: capacity.max(1) * std::mem::size_of::<Instance>() as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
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

/// A unit quaternion from any finite one; a zero quaternion becomes the identity.
fn unit_rotation(q: Quat) -> Quat {
    let len = q.length();
    if len > 1e-12 { q / len } else { Quat::IDENTITY }
}

/// Builds the instance list: ground first, then boxes (bases, segments), their shadows on the
/// ground (same cube mesh), then jets.
/// Returns whether a ground instance was added.
fn fill_instances(
    out: &mut Vec<Instance>,
    frame: &Frame,
    camera: &Camera,
    distance: f32,
) -> Result<bool, RenderError> {
    out.clear();
    let ground = match frame.ground_y {
        Some(y) if !y.is_finite() => {
            return Err(RenderError::BadFrame {
                reason: format!("ground_y is {y}: give a finite height or None"),
            });
        }
        Some(y) => {
            let half = distance * GROUND_HALF_SIZE;
            // Centred under the eye so the fogged edge is equally far in every direction.
            let center = Vec3::new(camera.position.x, y, camera.position.z);
            out.push(Instance::new(
                center,
                Quat::IDENTITY,
                Vec3::new(half, 1.0, half),
                KIND_GROUND,
                linear3(GROUND_SRGB),
                1.0,
            ));
            true
        }
        None => false,
    };
    let base_color = linear3(BASE_SRGB);
    for (i, b) in frame.bases.iter().enumerate() {
        finite_cuboid(b, &|| format!("base {i}"))?;
        out.push(Instance::new(
            b.center,
            unit_rotation(b.rotation),
            b.half_extents,
            KIND_SOLID,
            base_color,
            1.0,
        ));
    }
    for (a, act) in frame.actuators.iter().enumerate() {
        let palette = SEGMENT_SRGB[a % SEGMENT_SRGB.len()];
        for (s, seg) in act.segments.iter().enumerate() {
            finite_cuboid(seg, &|| format!("segment {s} of actuator {a}"))?;
            let shade = if s % 2 == 0 { 1.0 } else { ALTERNATE_SHADE };
            out.push(Instance::new(
                seg.center,
                unit_rotation(seg.rotation),
                seg.half_extents,
                KIND_SOLID,
                linear3(scaled(palette, shade)),
                1.0,
            ));
        }
    }
    if ground {
        // Every box casts a shadow on the ground: the same box, flattened by the shader.
        let ground_color = linear3(GROUND_SRGB);
        let first_box = 1;
        let last_box = out.len();
        for i in first_box..last_box {
            let mut shadow = out[i];
            shadow.center_kind[3] = KIND_SHADOW;
            shadow.color = [ground_color[0], ground_color[1], ground_color[2], 1.0];
            out.push(shadow);
        }
    }
    let jet_color = linear3(JET_SRGB);
    for (a, act) in frame.actuators.iter().enumerate() {
        let Some(jet) = &act.jet else { continue };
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
        if jet.length <= 0.0 || jet.radius <= 0.0 {
            // Nothing to see.
            continue;
        }
        let dir_len = jet.direction.length();
        if dir_len.is_nan() || dir_len <= 1e-12 {
            return Err(RenderError::BadFrame {
                reason: format!(
                    "the jet of actuator {a} has a zero direction: give a unit vector, or None for no jet"
                ),
            });
        }
        let rotation = Quat::from_rotation_arc(Vec3::Y, jet.direction / dir_len);
        out.push(Instance::new(
            jet.origin,
            unit_rotation(rotation),
            Vec3::new(jet.radius, jet.length, jet.radius),
            KIND_JET,
            jet_color,
            JET_OPACITY,
        ));
    }
    Ok(ground)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{ActuatorView, JetView};

    const W: u32 = 160;
    const H: u32 = 120;
    const BG: [f32; 3] = [0.93, 0.95, 0.97];
    const SEG_LEN: f32 = 0.035;
    const SEG_HEIGHT: f32 = 0.02;

    fn renderer(width: u32, height: u32) -> Renderer {
        match Renderer::new(RenderSettings {
            width,
            height,
            background: BG,
        }) {
            Ok(r) => r,
            // No skipping: this machine is expected to have lavapipe.
            Err(e) => panic!("Renderer::new failed: {e}"),
        }
    }

    fn camera() -> Camera {
        Camera {
            position: Vec3::new(0.07, 0.16, 0.16),
            target: Vec3::new(0.07, 0.02, 0.0),
            up: Vec3::Y,
            fov_deg: 45.0,
        }
    }

    /// Four segments in a gentle arc in the XZ plane, their tip and tip heading.
    fn segments() -> (Vec<Cuboid>, Vec3) {
        let bend = 10f32.to_radians();
        let mut p = Vec3::new(0.0, SEG_HEIGHT, 0.0);
        let mut segs = Vec::new();
        for i in 0..4 {
            let rotation = Quat::from_rotation_y(bend * i as f32);
            let dir = rotation * Vec3::X;
            segs.push(Cuboid {
                center: p + dir * (SEG_LEN / 2.0),
                rotation,
                // Long along x; 12 mm wide (y); 6 mm thick along the bending direction (z).
                half_extents: Vec3::new(SEG_LEN / 2.0, 0.006, 0.003),
            });
            p += dir * SEG_LEN;
        }
        (segs, p)
    }

    fn frame(jet_direction: Option<Vec3>) -> Frame {
        let (segs, tip) = segments();
        Frame {
            time: 0.0,
            bases: vec![Cuboid {
                center: Vec3::new(-0.008, 0.015, 0.0),
                rotation: Quat::IDENTITY,
                half_extents: Vec3::new(0.008, 0.015, 0.012),
            }],
            actuators: vec![ActuatorView {
                segments: segs,
                jet: jet_direction.map(|direction| JetView {
                    origin: tip,
                    direction,
                    length: 0.03,
                    radius: 0.006,
                }),
            }],
            ground_y: Some(0.0),
        }
    }

    /// Pixel coordinates of world point `p` in a `W`x`H` image.
    fn project(p: Vec3) -> (u32, u32) {
        let m = camera()
            .view_proj(W as f32 / H as f32)
            .expect("valid camera");
        let ndc = m.project_point3(p);
        let x = ((ndc.x * 0.5 + 0.5) * W as f32).floor();
        let y = ((0.5 - ndc.y * 0.5) * H as f32).floor();
        assert!(
            (0.0..W as f32).contains(&x) && (0.0..H as f32).contains(&y),
            "{p} is off screen"
        );
        (x as u32, y as u32)
    }

    fn diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> i32 {
        (0..3)
            .map(|i| (i32::from(a[i]) - i32::from(b[i])).abs())
            .sum()
    }

    fn bg_pixel() -> image::Rgba<u8> {
        let c = BG.map(|c| (c * 255.0).round() as u8);
        image::Rgba([c[0], c[1], c[2], 255])
    }

    #[test]
    fn renders_actuator_scene() {
        let mut r = renderer(W, H);
        let img = r.render(&frame(Some(Vec3::Z)), &camera()).expect("render");
        let _ = img.save(std::env::temp_dir().join("render_test.png"));
        assert_eq!(img.dimensions(), (W, H));

        let bg = bg_pixel();
        let differing = img.pixels().filter(|p| diff(p, &bg) > 6).count();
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
        let (segs, _) = segments();
        for seg in &segs[1..3] {
            let (cx, cy) = project(seg.center + Vec3::Y * 0.006);
            for (x, y) in [
                (cx, cy),
                (cx + 1, cy),
                (cx, cy + 1),
                (cx.saturating_sub(1), cy),
            ] {
                let p = img.get_pixel(x, y);
                let g = ground_only.get_pixel(x, y);
                assert!(
                    diff(p, &bg) > 40,
                    "segment pixel ({x},{y}) {p:?} looks like the background"
                );
                assert!(
                    diff(p, g) > 40,
                    "segment pixel ({x},{y}) {p:?} looks like the ground {g:?}"
                );
                // Soft orange: red clearly above blue.
                assert!(p[0] > p[2], "segment pixel ({x},{y}) {p:?} is not orange");
            }
        }
    }

    #[test]
    fn bad_sizes_are_rejected_before_the_gpu() {
        for (width, height) in [(0, 10), (100_000, 10), (10, 0), (10, 8193)] {
            match Renderer::new(RenderSettings {
                width,
                height,
                background: BG,
            }) {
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
        // The renderer still works afterwards.
        r.render(&frame(None), &c).expect("render after error");
    }

    #[test]
    fn bad_frames_are_errors_not_panics() {
        let mut r = renderer(32, 24);
        let mut f = frame(Some(Vec3::Z));
        f.actuators[0].segments[2].center.x = f32::NAN;
        assert!(matches!(
            r.render(&f, &camera()),
            Err(RenderError::BadFrame { .. })
        ));
        let mut f = frame(Some(Vec3::ZERO));
        assert!(matches!(
            r.render(&f, &camera()),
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
        f.ground_y = None;
        r.render(&f, &camera()).expect("degenerate frame");
        r.render(&Frame::default(), &camera()).expect("empty frame");
    }

    #[test]
    fn many_instances_grow_the_buffer() {
        let mut r = renderer(32, 24);
        let mut f = frame(None);
        let seg = f.actuators[0].segments[0];
        f.actuators[0].segments = vec![seg; 1000];
        r.render(&f, &camera()).expect("render many");
    }

    #[test]
    fn rendering_is_deterministic() {
        let mut r = renderer(W, H);
        let f = frame(Some(Vec3::Z));
        let a = r.render(&f, &camera()).expect("first render");
        let b = r.render(&f, &camera()).expect("second render");
        assert!(a.as_raw() == b.as_raw(), "two renders of one frame differ");
    }

    #[test]
    fn jet_direction_flips_the_cone() {
        let mut r = renderer(W, H);
        let plus = r
            .render(&frame(Some(Vec3::Z)), &camera())
            .expect("render +z");
        let minus = r
            .render(&frame(Some(-Vec3::Z)), &camera())
            .expect("render -z");
        let none = r.render(&frame(None), &camera()).expect("render no jet");
        assert!(plus.as_raw() != minus.as_raw());
        let (_, tip) = segments();
        // Two-thirds along each cone, where it is wide enough to cover pixels.
        let (px, py) = project(tip + Vec3::Z * 0.02);
        let (mx, my) = project(tip - Vec3::Z * 0.02);
        let blue = |p: &image::Rgba<u8>| p[2] > p[0] + 30;
        // +z jet: drawn at the +z point, absent at the -z point; and the reverse.
        assert!(blue(plus.get_pixel(px, py)), "{:?}", plus.get_pixel(px, py));
        assert!(
            !blue(minus.get_pixel(px, py)),
            "{:?}",
            minus.get_pixel(px, py)
        );
        assert!(
            blue(minus.get_pixel(mx, my)),
            "{:?}",
            minus.get_pixel(mx, my)
        );
        assert!(
            !blue(plus.get_pixel(mx, my)),
            "{:?}",
            plus.get_pixel(mx, my)
        );
        assert_eq!(plus.get_pixel(mx, my), none.get_pixel(mx, my));
        assert_eq!(minus.get_pixel(px, py), none.get_pixel(px, py));
    }

    #[test]
    fn renderer_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<Renderer>();
    }

    /// Times 640x480 renders; run with `--ignored --nocapture` to see the figure.
    #[test]
    #[ignore]
    fn time_640x480() {
        let mut r = renderer(640, 480);
        let f = frame(Some(Vec3::Z));
        let img = r.render(&f, &camera()).expect("warm-up render");
        let _ = img.save(std::env::temp_dir().join("render_test_640.png"));
        let n = 20;
        let start = std::time::Instant::now();
        for _ in 0..n {
            r.render(&f, &camera()).expect("render");
        }
        let ms = start.elapsed().as_secs_f64() * 1000.0 / f64::from(n);
        eprintln!("{}: 640x480, {ms:.1} ms per frame", r.adapter_info());
    }
}
