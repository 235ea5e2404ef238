//! The window's shell: winit's event loop, egui's input (egui-winit) and egui's painter
//! (egui-wgpu's renderer), on a compositor of the window's own.
//!
//! Why not eframe's: eframe paints the whole window through egui every pass, the 3D view as a
//! textured quad. On a software renderer (lavapipe) that quad alone cost about as much as the
//! renderer drawing the 3D scene (about 27 ms of CPU a pass for a 640 × 480 view, measured with
//! the view's pixels unchanged), and the panel about as much again, so the window drew well below
//! the renderer's pace. Here the window is a composite texture: the 3D view's pixels are copied
//! into it (a copy, not a draw) whenever the drawer has a new view, and egui paints into it only
//! when the UI has something new to show: on input, when a window or tooltip is open over it,
//! and otherwise at most every [`PANEL_EVERY`] (the panel's live numbers). Each pass then copies
//! the composite to the window's surface and presents it.
//!
//! Passes are run for input at once, for a new view at once (the drawer wakes the loop through a
//! [`ViewWaker`]), and for egui's own repaint requests (its animations, a layout that settles, the
//! panel's request to show its numbers again) no sooner than the panel's next painting, unless the
//! client is [`eager`](Client::eager): each pass lays the whole UI out, and on two cores a pass per
//! request of egui's had cost a fifth of a core. A pass for a new view while egui has nothing
//! due (no input, nothing over the view, the panel painted under [`PANEL_EVERY`] ago) lays no UI
//! out: the client takes the view ([`Client::view_only`]) and the shell copies it into the place
//! the last whole pass gave it (on two cores the layout had been 2–3 ms of each frame).

use std::sync::Arc;
use std::time::{Duration, Instant};

use eframe::{egui, egui_wgpu, wgpu};
use egui_winit::winit;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

/// While only the 3D view changes, egui paints the panel at most this often.
pub const PANEL_EVERY: Duration = Duration::from_millis(100);

/// What the shell runs.
pub trait Client {
    /// One pass of the UI; true to close the window.
    fn pass(&mut self, ui: &mut egui::Ui) -> bool;
    /// A pass without the UI, run when nothing egui shows is due (no input, no window over
    /// the view, the panel painted less than [`PANEL_EVERY`] ago): takes the 3D view's new
    /// pixels, if any, for the shell to copy into the window at the place the last pass laid
    /// out. False when the client needs a whole pass instead (anything but a new view of the
    /// same size changed); the shell then runs one at once.
    fn view_only(&mut self) -> bool;
    /// Changes this pass's input before egui sees it.
    fn input_hook(&mut self, ctx: &egui::Context, raw: &mut egui::RawInput);
    /// The colour the window is cleared to.
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4];
    /// The 3D view as laid out in the last pass: its rectangle (points), the version of its
    /// pixels (a new version is copied into the window) and the pixels.
    fn view(&self) -> Option<(egui::Rect, u64, &image::RgbaImage)>;
    /// The previous pass's CPU time (its UI, and egui's painting when it painted) (s).
    fn pass_cpu(&mut self, seconds: f32);
    /// The window closes (after the last pass).
    fn exit(&mut self);
    /// Whether egui's repaint requests are served at once rather than at the panel's rate
    /// (a script delivering its events, one a pass).
    fn eager(&self) -> bool;
}

/// Asks the window for a pass at once: the 3D view has a new image.
#[derive(Clone)]
pub struct ViewWaker(EventLoopProxy<Wake>);

impl ViewWaker {
    /// A pass, as soon as the window is free (a closed window ignores it).
    pub fn wake(&self) {
        let _ = self.0.send_event(Wake::View);
    }
}

/// What the window did, for `view`'s figures.
#[derive(Clone, Copy, Debug, Default)]
pub struct ShellStats {
    /// Passes run.
    pub passes: usize,
    /// Passes in which egui painted (the panel and whatever is over the view).
    pub painted: usize,
    /// Passes that only brought a new 3D view (no UI laid out; [`Client::view_only`]).
    pub view_only: usize,
    /// Passes that presented a new image.
    pub presented: usize,
    /// How the composite reaches the surface: "copy", or "draw" where the surface cannot be
    /// copied into.
    pub present_by: &'static str,
}

/// Wakes the event loop.
#[derive(Clone, Copy, Debug)]
pub enum Wake {
    /// egui asked for a pass at this time.
    Egui(Instant),
    /// The drawer has a new view.
    View,
}

/// Opens the window and runs `make`'s client in it until it asks to close or the window is
/// closed. `make` runs once, with egui's context, when the window is up.
///
/// # Errors
///
/// A one-line message when the event loop, the window, its adapter or `make` fails.
pub fn run<C: Client>(
    title: &str,
    inner_size: [f32; 2],
    make: impl FnOnce(&egui::Context, ViewWaker) -> Result<C, String> + 'static,
) -> Result<ShellStats, String> {
    let event_loop = EventLoop::<Wake>::with_user_event()
        .build()
        .map_err(|e| format!("cannot open the event loop: {e}"))?;
    let proxy = event_loop.create_proxy();
    let ctx = egui::Context::default();
    {
        let proxy = proxy.clone();
        ctx.set_request_repaint_callback(move |info| {
            if let Some(at) = Instant::now().checked_add(info.delay) {
                let _ = proxy.send_event(Wake::Egui(at));
            }
        });
    }
    let mut shell = Shell {
        title: title.to_string(),
        inner_size,
        make: Some(Box::new(make)),
        client: None,
        ctx,
        window: None,
        state: None,
        gpu: None,
        proxy,
        next_pass: None,
        last_paint: None,
        paint_next: true,
        overlaid: false,
        pixels_per_point: 1.0,
        last_cpu: None,
        stats: ShellStats::default(),
        error: None,
    };
    event_loop
        .run_app(&mut shell)
        .map_err(|e| format!("the window's event loop failed: {e}"))?;
    if let Some(c) = shell.client.as_mut() {
        // Closed by the window manager or by a failure: the client still ends.
        c.exit();
    }
    match shell.error {
        Some(e) => Err(e),
        None => Ok(shell.stats),
    }
}

type Make<C> = Box<dyn FnOnce(&egui::Context, ViewWaker) -> Result<C, String>>;

struct Shell<C: Client> {
    title: String,
    inner_size: [f32; 2],
    make: Option<Make<C>>,
    client: Option<C>,
    ctx: egui::Context,
    window: Option<Arc<Window>>,
    state: Option<egui_winit::State>,
    gpu: Option<Gpu>,
    proxy: EventLoopProxy<Wake>,
    /// When the next pass is due, if one is asked for.
    next_pass: Option<Instant>,
    /// When egui last painted.
    last_paint: Option<Instant>,
    /// Something egui shows changed (input, a resize): it paints in the next pass.
    paint_next: bool,
    /// The last whole pass left a window, menu or tooltip over the view.
    overlaid: bool,
    /// egui's pixels per point in the last whole pass.
    pixels_per_point: f32,
    last_cpu: Option<f32>,
    stats: ShellStats,
    error: Option<String>,
}

impl<C: Client> Shell<C> {
    fn fail(&mut self, event_loop: &ActiveEventLoop, message: String) {
        self.error.get_or_insert(message);
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<(), String> {
        let attributes = Window::default_attributes()
            .with_title(self.title.clone())
            .with_inner_size(winit::dpi::LogicalSize::new(
                f64::from(self.inner_size[0]),
                f64::from(self.inner_size[1]),
            ));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| format!("cannot open the window: {e}"))?,
        );
        let gpu = Gpu::new(event_loop, window.clone())?;
        let state = egui_winit::State::new(
            self.ctx.clone(),
            egui::ViewportId::ROOT,
            event_loop,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.max_texture as usize),
        );
        let make = self.make.take().ok_or("the window opened twice")?;
        self.client = Some(make(&self.ctx, ViewWaker(self.proxy.clone()))?);
        self.stats.present_by = if gpu.present.is_none() {
            "copy"
        } else {
            "draw"
        };
        self.gpu = Some(gpu);
        self.state = Some(state);
        window.request_redraw();
        self.window = Some(window);
        Ok(())
    }

    /// One pass: the UI, egui's painting where due, the 3D view's new pixels, the present.
    fn pass(&mut self, event_loop: &ActiveEventLoop) {
        let (Some(window), Some(state), Some(gpu), Some(client)) = (
            self.window.as_ref(),
            self.state.as_mut(),
            self.gpu.as_mut(),
            self.client.as_mut(),
        ) else {
            return;
        };
        let started = Instant::now();
        if let Some(c) = self.last_cpu.take() {
            client.pass_cpu(c);
        }
        // Only the 3D view can have changed: no layout, no painting, its pixels copied in.
        let due = self.paint_next
            || self.overlaid
            || client.eager()
            || self.last_paint.is_none_or(|t| t.elapsed() >= PANEL_EVERY);
        if !due && client.view_only() {
            let shown = gpu.frame(Paint {
                primitives: None,
                textures: egui::TexturesDelta::default(),
                pixels_per_point: self.pixels_per_point,
                clear: [0.0; 4],
                view: client.view(),
                screenshots: Vec::new(),
                started,
            });
            self.stats.passes += 1;
            self.stats.view_only += 1;
            self.shown(event_loop, shown);
            return;
        }
        let mut raw = state.take_egui_input(window);
        client.input_hook(&self.ctx, &mut raw);
        let input = !raw.events.is_empty() || !raw.dropped_files.is_empty();
        let mut close = false;
        let mut out = self.ctx.run_ui(raw, |ui| close = client.pass(ui));
        state.handle_platform_output(window, std::mem::take(&mut out.platform_output));
        let mut screenshots = Vec::new();
        let mut delay = Duration::MAX;
        if let Some(vp) = out.viewport_output.remove(&egui::ViewportId::ROOT) {
            delay = vp.repaint_delay;
            for cmd in vp.commands {
                match cmd {
                    egui::ViewportCommand::Screenshot(cb) => screenshots.push(cb),
                    egui::ViewportCommand::Close => close = true,
                    _ => {}
                }
            }
        }
        // A window, menu or tooltip may lie over the view: egui paints over each new view.
        self.overlaid = self.ctx.memory(|m| {
            m.areas()
                .visible_layer_ids()
                .iter()
                .any(|l| l.order != egui::Order::Background)
        });
        let paint = self.paint_next
            || input
            || self.overlaid
            || !screenshots.is_empty()
            || self.last_paint.is_none_or(|t| t.elapsed() >= PANEL_EVERY);
        let ppp = out.pixels_per_point;
        self.pixels_per_point = ppp;
        let primitives = if paint {
            self.ctx.tessellate(std::mem::take(&mut out.shapes), ppp)
        } else {
            Vec::new()
        };
        let clear = client.clear_color(&self.ctx.global_style().visuals);
        let shown = gpu.frame(Paint {
            primitives: paint.then_some(&primitives[..]),
            textures: out.textures_delta,
            pixels_per_point: ppp,
            clear,
            view: client.view(),
            screenshots,
            started,
        });
        self.stats.passes += 1;
        if paint {
            self.stats.painted += 1;
            self.last_paint = Some(Instant::now());
            self.paint_next = false;
        }
        if !self.shown(event_loop, shown) {
            return;
        }
        if close {
            event_loop.exit();
            return;
        }
        if let Some(at) = Instant::now().checked_add(delay) {
            self.egui_wants(at);
        }
    }

    /// What a pass's [`Gpu::frame`] gave: counted where it presented, its CPU time kept for
    /// the next pass; false (the window closing) where it failed.
    fn shown(&mut self, event_loop: &ActiveEventLoop, shown: Result<(bool, f32), String>) -> bool {
        match shown {
            Ok((presented, cpu)) => {
                self.stats.presented += usize::from(presented);
                self.last_cpu = Some(cpu);
                true
            }
            Err(e) => {
                self.fail(event_loop, e);
                false
            }
        }
    }

    /// egui asks for a pass at `at`: then, or at the panel's next painting if that is later
    /// (unless the client is eager).
    fn egui_wants(&mut self, at: Instant) {
        let eager = self.client.as_ref().is_some_and(C::eager);
        let at = match self.last_paint {
            Some(t) if !eager && !self.paint_next => at.max(t + PANEL_EVERY),
            _ => at,
        };
        self.next_pass = Some(self.next_pass.map_or(at, |t| t.min(at)));
    }
}

impl<C: Client> ApplicationHandler<Wake> for Shell<C> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.open(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(window) = self.window.clone() else {
            return;
        };
        match &event {
            WindowEvent::RedrawRequested => {
                self.next_pass = None;
                self.pass(event_loop);
                return;
            }
            WindowEvent::CloseRequested | WindowEvent::Destroyed => {
                event_loop.exit();
                return;
            }
            WindowEvent::Resized(size) => {
                if let Some(gpu) = self.gpu.as_mut() {
                    gpu.resize(size.width, size.height);
                }
                self.paint_next = true;
                window.request_redraw();
            }
            WindowEvent::ScaleFactorChanged { .. } => {
                self.paint_next = true;
                window.request_redraw();
            }
            _ => {}
        }
        if let Some(state) = self.state.as_mut() {
            if state.on_window_event(&window, &event).repaint {
                self.paint_next = true;
                window.request_redraw();
            }
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, wake: Wake) {
        match wake {
            Wake::Egui(at) => self.egui_wants(at),
            Wake::View => {
                self.next_pass = Some(Instant::now());
            }
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        match self.next_pass {
            Some(at) if at <= Instant::now() => {
                self.next_pass = None;
                if let Some(w) = &self.window {
                    w.request_redraw();
                }
                event_loop.set_control_flow(ControlFlow::Wait);
            }
            Some(at) => event_loop.set_control_flow(ControlFlow::WaitUntil(at)),
            None => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }
}

/// What one pass puts on the screen.
struct Paint<'a> {
    /// egui's triangles, where egui paints this pass.
    primitives: Option<&'a [egui::ClippedPrimitive]>,
    textures: egui::TexturesDelta,
    pixels_per_point: f32,
    clear: [f32; 4],
    view: Option<(egui::Rect, u64, &'a image::RgbaImage)>,
    screenshots: Vec<egui::ScreenshotCallback>,
    /// When the pass began (for its CPU time).
    started: Instant,
}

/// The window's device, its surface and the composite.
struct Gpu {
    egui: egui_wgpu::Renderer,
    /// The whole window's pixels: the panel as egui last painted it and the 3D view.
    composite: wgpu::Texture,
    /// The 3D view's last pixels, in the surface's format, and their version.
    view: Option<(wgpu::Texture, u64)>,
    /// Where the surface cannot be copied into: the pipeline that draws the composite on it.
    present: Option<Present>,
    staging: Vec<u8>,
    config: wgpu::SurfaceConfiguration,
    surface: wgpu::Surface<'static>,
    queue: wgpu::Queue,
    device: wgpu::Device,
    max_texture: u32,
    _instance: wgpu::Instance,
}

/// Bytes a row of a texture-to-buffer copy is padded to.
fn padded(width: u32) -> u32 {
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (4 * width).div_ceil(align) * align
}

impl Gpu {
    fn new(event_loop: &ActiveEventLoop, window: Arc<Window>) -> Result<Gpu, String> {
        let backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN | wgpu::Backends::GL);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            flags: wgpu::InstanceFlags::default().with_env(),
            backend_options: wgpu::BackendOptions::from_env_or_default(),
            ..wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
                event_loop.owned_display_handle(),
            ))
        });
        let size = window.inner_size();
        let surface = instance
            .create_surface(window)
            .map_err(|e| format!("cannot make the window's surface: {e}"))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| format!("no graphics adapter can draw into the window: {e}"))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("jetflex window"),
            ..Default::default()
        }))
        .map_err(|e| format!("cannot open the window's device: {e}"))?;
        let caps = surface.get_capabilities(&adapter);
        let format = egui_wgpu::preferred_framebuffer_format(&caps.formats)
            .map_err(|e| format!("the window's surface offers no format: {e}"))?;
        let copy = caps.usages.contains(wgpu::TextureUsages::COPY_DST);
        let config = wgpu::SurfaceConfiguration {
            usage: if copy {
                wgpu::TextureUsages::COPY_DST
            } else {
                wgpu::TextureUsages::RENDER_ATTACHMENT
            },
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        surface.configure(&device, &config);
        let egui = egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
        let composite = composite_texture(&device, format, config.width, config.height);
        let present = (!copy).then(|| Present::new(&device, format, &composite));
        Ok(Gpu {
            egui,
            composite,
            view: None,
            present,
            staging: Vec::new(),
            max_texture: device.limits().max_texture_dimension_2d,
            config,
            surface,
            queue,
            device,
            _instance: instance,
        })
    }

    fn resize(&mut self, width: u32, height: u32) {
        let (w, h) = (
            width.clamp(1, self.max_texture),
            height.clamp(1, self.max_texture),
        );
        if (w, h) == (self.config.width, self.config.height) {
            return;
        }
        self.config.width = w;
        self.config.height = h;
        self.surface.configure(&self.device, &self.config);
        self.composite = composite_texture(&self.device, self.config.format, w, h);
        if let Some(p) = self.present.as_mut() {
            p.bind = p.bind_group(&self.device, &self.composite);
        }
    }

    /// Puts a pass on the screen: egui's painting (if any) into the composite with the view
    /// under it, the view's new pixels, then the composite on the surface. Returns whether it
    /// presented, and the pass's CPU time up to the submission (s).
    fn frame(&mut self, p: Paint<'_>) -> Result<(bool, f32), String> {
        for (id, deltas) in &p.textures.set {
            for delta in deltas {
                self.egui
                    .update_texture(&self.device, &self.queue, *id, delta);
            }
        }
        let (w, h) = (self.config.width, self.config.height);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w, h],
            pixels_per_point: p.pixels_per_point,
        };
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("window"),
            });
        // The view's pixels, when new, into the view texture.
        let mut new_view = false;
        let place = p.view.map(|(rect, version, img)| {
            if self.view.as_ref().is_none_or(|(t, v)| {
                *v != version || t.width() != img.width() || t.height() != img.height()
            }) {
                self.upload_view(img, version);
                new_view = true;
            }
            let x = (rect.min.x * p.pixels_per_point).round().max(0.0) as u32;
            let y = (rect.min.y * p.pixels_per_point).round().max(0.0) as u32;
            (x, y)
        });
        let mut user = Vec::new();
        match p.primitives {
            Some(primitives) => {
                user = self.egui.update_buffers(
                    &self.device,
                    &self.queue,
                    &mut encoder,
                    primitives,
                    &screen,
                );
                let target = self
                    .composite
                    .create_view(&wgpu::TextureViewDescriptor::default());
                let [r, g, b, a] = p.clear.map(f64::from);
                let clear = attachment(&target, wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }));
                encoder.begin_render_pass(&pass(&clear));
                self.copy_view(&mut encoder, place);
                let load = attachment(&target, wgpu::LoadOp::Load);
                let mut rp = encoder.begin_render_pass(&pass(&load)).forget_lifetime();
                self.egui.render(&mut rp, primitives, &screen);
            }
            None if new_view => self.copy_view(&mut encoder, place),
            None => {
                // Nothing new to show.
                if p.screenshots.is_empty() {
                    self.queue.submit([]);
                    self.free(&p.textures);
                    return Ok((false, p.started.elapsed().as_secs_f32()));
                }
            }
        }
        let cpu = p.started.elapsed().as_secs_f32();
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                None
            }
            // Timed out, hidden: this pass is not shown (the composite is, next time).
            _ => None,
        };
        if let Some(f) = &frame {
            self.present_into(&mut encoder, &f.texture);
        }
        let shot = (!p.screenshots.is_empty()).then(|| {
            let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("window screenshot"),
                size: u64::from(padded(w)) * u64::from(h),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            encoder.copy_texture_to_buffer(
                self.composite.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded(w)),
                        rows_per_image: Some(h),
                    },
                },
                self.composite.size(),
            );
            buffer
        });
        self.queue
            .submit(user.into_iter().chain([encoder.finish()]));
        let presented = frame.is_some();
        if let Some(f) = frame {
            self.queue.present(f);
        }
        self.free(&p.textures);
        if let Some(buffer) = shot {
            let image = Arc::new(self.read_composite(&buffer)?);
            for cb in p.screenshots {
                cb.complete(image.clone());
            }
        }
        Ok((presented, cpu))
    }

    fn free(&mut self, textures: &egui::TexturesDelta) {
        for id in &textures.free {
            self.egui.free_texture(id);
        }
    }

    /// The view's pixels (RGBA) into the view texture, in the surface's channel order.
    fn upload_view(&mut self, img: &image::RgbaImage, version: u64) {
        let (vw, vh) = img.dimensions();
        let texture = match self.view.take() {
            Some((t, _)) if t.width() == vw && t.height() == vh => t,
            _ => self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("window view"),
                size: wgpu::Extent3d {
                    width: vw.max(1),
                    height: vh.max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: self.config.format,
                usage: wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            }),
        };
        let bgra = matches!(
            self.config.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        self.staging.clear();
        self.staging.extend_from_slice(img.as_raw());
        if bgra {
            for px in self.staging.chunks_exact_mut(4) {
                px.swap(0, 2);
            }
        }
        self.queue.write_texture(
            texture.as_image_copy(),
            &self.staging,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * vw),
                rows_per_image: Some(vh),
            },
            texture.size(),
        );
        self.view = Some((texture, version));
    }

    /// The view texture into the composite at `place` (pixels), cut to the window.
    fn copy_view(&self, encoder: &mut wgpu::CommandEncoder, place: Option<(u32, u32)>) {
        let (Some((texture, _)), Some((x, y))) = (self.view.as_ref(), place) else {
            return;
        };
        let (w, h) = (self.config.width, self.config.height);
        if x >= w || y >= h {
            return;
        }
        let extent = wgpu::Extent3d {
            width: texture.width().min(w - x),
            height: texture.height().min(h - y),
            depth_or_array_layers: 1,
        };
        encoder.copy_texture_to_texture(
            texture.as_image_copy(),
            wgpu::TexelCopyTextureInfo {
                texture: &self.composite,
                mip_level: 0,
                origin: wgpu::Origin3d { x, y, z: 0 },
                aspect: wgpu::TextureAspect::All,
            },
            extent,
        );
    }

    /// The composite onto the surface's texture: a copy, or a draw where it cannot be copied.
    fn present_into(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::Texture) {
        let size = wgpu::Extent3d {
            width: target.width().min(self.composite.width()),
            height: target.height().min(self.composite.height()),
            depth_or_array_layers: 1,
        };
        match &self.present {
            None => encoder.copy_texture_to_texture(
                self.composite.as_image_copy(),
                target.as_image_copy(),
                size,
            ),
            Some(p) => {
                let view = target.create_view(&wgpu::TextureViewDescriptor::default());
                let load = attachment(&view, wgpu::LoadOp::Load);
                let mut rp = encoder.begin_render_pass(&pass(&load));
                rp.set_pipeline(&p.pipeline);
                rp.set_bind_group(0, &p.bind, &[]);
                rp.draw(0..3, 0..1);
            }
        }
    }

    /// The composite's pixels, read back, as egui's screenshot image (RGBA).
    fn read_composite(&self, buffer: &wgpu::Buffer) -> Result<egui::ColorImage, String> {
        let (w, h) = (self.composite.width(), self.composite.height());
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| format!("reading the window back failed: {e}"))?;
        rx.recv()
            .map_err(|e| format!("reading the window back failed: {e}"))?
            .map_err(|e| format!("reading the window back failed: {e}"))?;
        let data = buffer
            .get_mapped_range(..)
            .map_err(|e| format!("reading the window back failed: {e}"))?;
        let bgra = matches!(
            self.config.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        let row = padded(w) as usize;
        let mut rgba = Vec::with_capacity(4 * (w * h) as usize);
        for y in 0..h as usize {
            for px in data[y * row..y * row + 4 * w as usize].chunks_exact(4) {
                if bgra {
                    rgba.extend_from_slice(&[px[2], px[1], px[0], px[3]]);
                } else {
                    rgba.extend_from_slice(px);
                }
            }
        }
        drop(data);
        buffer.unmap();
        Ok(egui::ColorImage::from_rgba_premultiplied(
            [w as usize, h as usize],
            &rgba,
        ))
    }
}

/// The colour attachment of a render pass on `view`, loading or clearing it.
fn attachment(
    view: &wgpu::TextureView,
    load: wgpu::LoadOp<wgpu::Color>,
) -> [Option<wgpu::RenderPassColorAttachment<'_>>; 1] {
    [Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load,
            store: wgpu::StoreOp::Store,
        },
    })]
}

/// A render pass on `color` alone (no depth).
fn pass<'a>(
    color: &'a [Option<wgpu::RenderPassColorAttachment<'a>>],
) -> wgpu::RenderPassDescriptor<'a> {
    wgpu::RenderPassDescriptor {
        label: Some("window"),
        color_attachments: color,
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    }
}

fn composite_texture(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("window composite"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    })
}

/// Where the surface cannot be a copy's destination: the renderer's composite shader
/// (`shaders/composite.wgsl`, one texel per pixel, here with its origin at 0 and no blending)
/// draws the window's composite on it; its bind group follows the composite.
struct Present {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    /// The shader's origin: (0, 0), the composite covers the surface.
    origin: wgpu::Buffer,
    bind: wgpu::BindGroup,
}

impl Present {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat, composite: &wgpu::Texture) -> Self {
        let shader = crate::render::composite_shader(device, "composite.wgsl (present)");
        let layout = crate::render::composite_bind_group_layout(device, "present");
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("present"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_composite"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        // A new buffer is zeroed: the origin (0, 0, 0, 0).
        let origin = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("present origin"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM,
            mapped_at_creation: false,
        });
        let bind = present_bind_group(device, &layout, &origin, composite);
        Present {
            pipeline,
            layout,
            origin,
            bind,
        }
    }

    /// The bind group that reads `composite`.
    fn bind_group(&self, device: &wgpu::Device, composite: &wgpu::Texture) -> wgpu::BindGroup {
        present_bind_group(device, &self.layout, &self.origin, composite)
    }
}

/// The present shader's bindings: `composite` and the zero origin.
fn present_bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    origin: &wgpu::Buffer,
    composite: &wgpu::Texture,
) -> wgpu::BindGroup {
    let view = composite.create_view(&wgpu::TextureViewDescriptor::default());
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("present"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: origin.as_entire_binding(),
            },
        ],
    })
}
