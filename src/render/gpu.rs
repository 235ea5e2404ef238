//! The graphics device and the buffers and targets on it: opening an adapter and its device,
//! the colour and depth formats, the dynamic vertex and index buffers, and the size-dependent
//! targets (colour, depth, resolve, readback).

use std::sync::{Arc, Mutex};

use super::error::{ErrorSink, RenderError, one_line};
use super::settings::{MAX_SIDE, check_size};

/// Colour format of the render targets: the shader works in linear, the target encodes sRGB.
pub(super) const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format (scene and shadow map).
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Vertices and indices the dynamic buffers hold before they first grow.
pub(super) const INITIAL_VERTICES: u64 = 16 * 1024;
pub(super) const INITIAL_INDICES: u64 = 64 * 1024;

/// An open graphics device: the instance, adapter, device and queue, the sink for the errors
/// wgpu reports outside an error scope, and what the renderer needs to know of the adapter.
pub(super) struct Gpu {
    // Field order is drop order: the queue and device first, the instance last.
    pub(super) queue: wgpu::Queue,
    pub(super) device: wgpu::Device,
    pub(super) errors: ErrorSink,
    /// The adapter, as [`Renderer::adapter_info`](super::Renderer::adapter_info) names it.
    pub(super) info: String,
    /// Largest texture side the adapter allows (texels).
    pub(super) max_texture: u32,
    adapter: wgpu::Adapter,
    _instance: wgpu::Instance,
}

impl Gpu {
    /// Opens an adapter (Vulkan, then GL; `WGPU_BACKEND` overrides) and its device, after
    /// checking that a `width` x `height` image fits the adapter's texture limit.
    pub(super) fn open(width: u32, height: u32) -> Result<Gpu, RenderError> {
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
        Ok(Gpu {
            queue,
            device,
            errors,
            info,
            max_texture,
            adapter,
            _instance: instance,
        })
    }

    /// Samples per pixel for `msaa` (1 or 4): `msaa` where the adapter can multisample both
    /// the colour and the depth format, else 1.
    pub(super) fn sample_count(&self, msaa: u32) -> u32 {
        let samples_ok = |format: wgpu::TextureFormat| {
            self.adapter
                .get_texture_format_features(format)
                .flags
                .sample_count_supported(msaa)
        };
        if msaa > 1 && samples_ok(COLOR_FORMAT) && samples_ok(DEPTH_FORMAT) {
            msaa
        } else {
            1
        }
    }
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

/// Size-dependent targets: colour (multisampled), depth, resolve and readback (a split frame's
/// multisampled region has its own, [`super::split::RegionTargets`]).
pub(super) struct Targets {
    /// Multisampled colour target; `None` when rendering single-sampled into `resolve`.
    pub(super) msaa_view: Option<wgpu::TextureView>,
    pub(super) depth_view: wgpu::TextureView,
    pub(super) resolve: wgpu::Texture,
    pub(super) resolve_view: wgpu::TextureView,
    pub(super) readback: wgpu::Buffer,
    pub(super) padded_bytes_per_row: u32,
}

/// A vertex or index buffer rebuilt larger when a frame needs more room.
pub(super) struct DynamicBuffer {
    pub(super) buffer: wgpu::Buffer,
    /// Capacity in bytes.
    pub(super) capacity: u64,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl DynamicBuffer {
    pub(super) fn new(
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
    pub(super) fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &[u8],
        max: u64,
    ) {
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

/// A `width` × `height` 2D render target of `format` with `samples` samples.
pub(super) fn target_texture(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

pub(super) fn create_targets(
    device: &wgpu::Device,
    width: u32,
    height: u32,
    sample_count: u32,
) -> Targets {
    let texture = |label: &str, format, samples, usage| {
        target_texture(device, label, (width, height), format, samples, usage)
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
