//! The window (winit + egui + egui-wgpu, in the [`shell`](super::shell)): the 3D view is the
//! project's [`Renderer`] drawing the published `Frame` off-screen, shown 1:1 beside the panel
//! (the shell copies its pixels into the window); keys and the mouse become [`Controls`] for
//! the simulation thread and camera moves.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use eframe::egui;
use egui::{Key, PointerButton, Sense};

use crate::error::{Error, Result};
use crate::frame::{Camera, Frame};
use crate::render::Renderer;

use super::input::{Orbit, pixel_ray, project};
use super::live::Live;
use super::sandbox::DropKind;
use super::script::{self, Action, Place};
use super::stepper::{self, GrabInput, SCALES, Seek, Shared};
use super::{ViewOptions, ViewStats, panel};

/// Radians a twist turns per pixel dragged.
const TWIST_PER_PX: f32 = 0.01;

/// Width of the side panel (points).
const PANEL_W: f32 = 340.0;

struct App {
    shared: Arc<Shared>,
    /// The 3D view's renderer and quality, on their own thread.
    drawer: super::drawer::Drawer,
    /// Wakes the drawer when the camera moves, and gives it the window's last second.
    waker: Arc<super::drawer::Waker>,
    size: (u32, u32),
    /// The view shown: its pixels at the view's size, and their version (counted up with each
    /// new view, for the shell to copy it in).
    image: Option<image::RgbaImage>,
    image_version: u64,
    seq: u64,
    orbit: Orbit,
    drawn_orbit: Orbit,
    follow: bool,
    help: bool,
    status: String,
    scene_name: String,
    out_dir: PathBuf,
    screenshot: Option<PathBuf>,
    window_shot: Option<PathBuf>,
    /// The whole window's pixels, once asked for (scripted --window-screenshot).
    window_pixels: Option<Arc<std::sync::Mutex<Option<Arc<egui::ColorImage>>>>>,
    recorded: Vec<image::RgbaImage>,
    /// With `--export gltf`: the recording's frames as drawn, each with its camera, for the
    /// `.glb` beside the video.
    recorded_frames: Option<Vec<(Frame, crate::frame::Camera)>>,
    /// The scene's theme, for the `.glb`'s colours.
    theme: crate::render::Theme,
    /// Scripted `--record`: the file the recording from the start to `until` goes to, until
    /// it is written.
    record_to: Option<PathBuf>,
    /// What a recording (G) is written as: an MP4 when the scene's `render.video` includes
    /// it, else a GIF.
    record_kind: crate::output::VideoKind,
    /// The scene's video settings (bitrate, playback, name); the fps is the capture interval's
    /// at the time of saving.
    record_settings: crate::output::Mp4Settings,
    frames: usize,
    passes: usize,
    opened: Instant,
    error: Option<Error>,
    saved: bool,
    /// Where the 3D view was laid out last pass (points).
    view_rect: Option<egui::Rect>,
    /// The pointer's last place over the 3D view (pixels of the view): drops go above it.
    hover_px: Option<(f32, f32)>,
    /// The drop mass slider (g).
    drop_mass_g: f64,
    /// A ctrl-drag in progress: a twist (right button) or a pull; the twist's drag so far (px).
    grabbing: Option<(bool, egui::Vec2)>,
    /// Scripted `--script`: the events still to deliver, the pointer's place (points), the
    /// button held with its modifiers, and whether this pass delivered one.
    script: std::collections::VecDeque<script::Event>,
    script_cursor: egui::Pos2,
    script_button: Option<(PointerButton, egui::Modifiers)>,
    fired: bool,
    /// The last simulation notice shown in the status line.
    notice_seen: u64,
    /// Run by `--script`: the display's own input is ignored.
    scripted: bool,
    timing: super::timing::FrameTiming,
    /// The quality's note for the panel, as the drawer last gave it.
    quality_note: Option<String>,
}

/// Opens the window on `live` and runs it (see [`super::view`]).
/// `events`: the `--script`'s, in order.
pub fn run(opts: ViewOptions, live: Live, events: Vec<script::Event>) -> Result<ViewStats> {
    let size = opts
        .size
        .unwrap_or((live.scene.render.width, live.scene.render.height));
    let mut settings = live.scene.render.settings();
    settings.width = size.0;
    settings.height = size.1;
    // The off-screen renderer first: no adapter is the renderer's own clear error.
    let renderer = Renderer::new(settings)?;
    let shared = Shared::new(live.scene.render.playback);
    let scene_name = live.scene.name.clone();
    let follow = live.scene.render.follow;
    let scene_path = opts.scene.clone();
    let result: Arc<std::sync::Mutex<Option<(ViewStats, Option<Error>)>>> = Default::default();
    let out = result.clone();
    let title = format!("jetflex view — {}", scene_path.display());
    let inner_size = [
        size.0 as f32 + PANEL_W + 16.0,
        (size.1 as f32 + 16.0).max(720.0),
    ];
    let sim_shared = shared.clone();
    let until = opts.until;
    // Scripted `--record`: the recording starts with the run and lasts until `until`.
    let record_s = match (&opts.record, opts.until) {
        (Some(_), Some(t)) => t,
        _ => opts.record_s,
    };
    if opts.record.is_some() {
        shared.controls.lock().expect("controls").record = true;
    }
    // Scripted: the simulation holds at the first event's step until it is delivered.
    if let Some(e) = events.first() {
        shared.controls.lock().expect("controls").hold_at =
            Some((e.t / live.dt()).round() as usize);
    }
    let trace = opts.trace.clone();
    let scripted = opts.script.is_some();
    let record_to = opts.record.clone();
    let record_kind = if live.scene.render.video.mp4() {
        crate::output::VideoKind::Mp4
    } else {
        crate::output::VideoKind::Gif
    };
    let record_settings = crate::run::mp4_settings(&live.scene);
    let export_gltf = opts.export_gltf;
    let live_theme = live.scene.render.theme;
    let screenshot = opts.screenshot.clone();
    let window_shot = opts.window_screenshot.clone();
    let ran = super::shell::run(&title, inner_size, move |ctx: &egui::Context, shown| {
        let ctx = ctx.clone();
        ctx.set_visuals(egui::Visuals::light());
        let watch_shared = sim_shared.clone();
        let watch = super::reload::watch(&scene_path, move || {
            watch_shared.controls.lock().expect("controls").reload = true;
            watch_shared.wake.notify_all();
        });
        // A published frame wakes the drawing thread, which repaints the window once
        // the view is drawn.
        let waker: Arc<super::drawer::Waker> = Default::default();
        let wake_drawer = waker.clone();
        let thread_shared = sim_shared.clone();
        let sim = std::thread::Builder::new()
            .name("jetflex-sim".into())
            .spawn(move || {
                stepper::run(live, thread_shared, until, record_s, trace, &move || {
                    wake_drawer.set(|w| w.published += 1)
                })
            })
            .map_err(|e| format!("cannot start the simulation thread: {e}"))?;
        Ok(Running {
            app: App {
                shared: sim_shared.clone(),
                drawer: super::drawer::Drawer::new(
                    renderer,
                    shown,
                    sim_shared.clone(),
                    waker.clone(),
                )
                .map_err(|e| e.to_string())?,
                waker,
                size,
                image: None,
                image_version: 0,
                seq: 0,
                orbit: Orbit::default(),
                drawn_orbit: Orbit::default(),
                follow,
                help: false,
                status: match &watch {
                    Ok(_) => String::new(),
                    Err(e) => format!("hot reload off: {e}"),
                },
                scene_name,
                out_dir: PathBuf::from("."),
                screenshot,
                window_shot,
                window_pixels: None,
                recorded: Vec::new(),
                recorded_frames: export_gltf.then(Vec::new),
                theme: live_theme,
                record_to,
                record_kind,
                record_settings,
                frames: 0,
                passes: 0,
                opened: Instant::now(),
                error: None,
                saved: false,
                view_rect: None,
                hover_px: None,
                drop_mass_g: 20.0,
                grabbing: None,
                script: events.into(),
                script_cursor: egui::Pos2::ZERO,
                script_button: None,
                fired: false,
                notice_seen: 0,
                scripted,
                timing: Default::default(),
                quality_note: None,
            },
            sim: Some(sim),
            _watch: watch.ok(),
            out,
            last_cpu: None,
        })
    });
    let shell = ran.map_err(|e| Error::Window {
        message: one_line(&e),
    })?;
    if std::env::var_os("JETFLEX_VIEW_DEBUG").is_some() {
        eprintln!(
            "{} shell passes ({} the view alone), egui painted in {}, {} presented (by {})",
            shell.passes, shell.view_only, shell.painted, shell.presented, shell.present_by
        );
    }
    let (mut stats, error) = result
        .lock()
        .expect("result")
        .take()
        .unwrap_or((ViewStats::default(), None));
    stats.passes = shell.passes;
    stats.painted = shell.painted;
    stats.view_only = shell.view_only;
    match error {
        Some(e) => Err(e),
        None => Ok(stats),
    }
}

/// `frame` without its fill: the window is cleared to the panels' colour, and on a software
/// renderer (lavapipe) filling both panels cost more than drawing the 3D view at 640×480.
fn unfilled(frame: egui::Frame) -> egui::Frame {
    frame.fill(egui::Color32::TRANSPARENT)
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The app with what must be stopped when the window closes.
struct Running {
    app: App,
    sim: Option<std::thread::JoinHandle<()>>,
    _watch: Option<super::reload::SceneWatch>,
    out: Arc<std::sync::Mutex<Option<(ViewStats, Option<Error>)>>>,
    /// The shell's CPU time for the last pass (s).
    last_cpu: Option<f32>,
}

impl Running {
    fn stop(&mut self) {
        self.app.shared.controls.lock().expect("controls").quit = true;
        self.app.shared.wake.notify_all();
        if let Some(h) = self.sim.take() {
            let _ = h.join();
        }
        let p = self.app.shared.published.lock().expect("published");
        let wall = self.app.opened.elapsed().as_secs_f64();
        let stats = ViewStats {
            sim_time: p.time,
            wall_s: wall,
            real_time_factor: if p.ran.1 > 0.0 {
                p.ran.0 / p.ran.1
            } else {
                0.0
            },
            frames: self.app.frames,
            fps: self.app.frames as f64 / wall.max(1e-9),
            breakdown: self.app.timing.session(),
            ..ViewStats::default()
        };
        if std::env::var_os("JETFLEX_VIEW_DEBUG").is_some() {
            eprintln!(
                "{} window passes, {} 3D frames",
                self.app.passes, self.app.frames
            );
        }
        *self.out.lock().expect("result") = Some((stats, self.app.error.take()));
    }
}

impl super::shell::Client for Running {
    fn pass(&mut self, ui: &mut egui::Ui) -> bool {
        self.app.timing.begin(self.last_cpu.take());
        let close = self.app.ui(ui);
        self.app.timing.end();
        close
    }

    fn view_only(&mut self) -> bool {
        self.app.timing.begin(self.last_cpu.take());
        let only = self.app.view_only();
        self.app.timing.end();
        only
    }

    fn pass_cpu(&mut self, seconds: f32) {
        self.last_cpu = Some(seconds);
    }

    fn view(&self) -> Option<(egui::Rect, u64, &image::RgbaImage)> {
        Some((
            self.app.view_rect?,
            self.app.image_version,
            self.app.image.as_ref()?,
        ))
    }

    fn exit(&mut self) {
        self.stop();
    }

    fn eager(&self) -> bool {
        // A script's events are delivered one a pass: its passes are not held to the panel's
        // rate.
        !self.app.script.is_empty()
    }

    fn input_hook(&mut self, ctx: &egui::Context, raw: &mut egui::RawInput) {
        if self.app.scripted {
            // A scripted session hears only its script: the display's own pointer (where
            // the X server happens to have it) and keys must not move what the script does.
            raw.events.retain(|e| {
                !matches!(
                    e,
                    egui::Event::PointerMoved(_)
                        | egui::Event::MouseMoved(_)
                        | egui::Event::PointerButton { .. }
                        | egui::Event::PointerGone
                        | egui::Event::MouseWheel { .. }
                        | egui::Event::Key { .. }
                        | egui::Event::Text(_)
                        | egui::Event::ModifiersChanged(_)
                )
            });
        }
        self.app.script_input(ctx, raw);
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        // The panels' colour, so that they need not fill themselves (see `unfilled`).
        visuals.panel_fill.to_normalized_gamma_f32()
    }
}

impl App {
    /// A pass without the UI (see [`super::shell::Client::view_only`]): the drawer's new view
    /// taken, if any; false where a whole pass is needed: a failure, the run's end, a
    /// recording's frames, a script, a view of another size or of another camera.
    fn view_only(&mut self) -> bool {
        if self.error.is_some() || !self.script.is_empty() {
            return false;
        }
        {
            let p = self.shared.published.lock().expect("published");
            if p.done || p.recording.is_some() || p.error.is_some() {
                return false;
            }
        }
        let size = self.image.as_ref().map(image::RgbaImage::dimensions);
        match self.drawer.take() {
            Some(Ok(d)) => {
                let same = size == Some(d.image.dimensions());
                self.took(d);
                same && self.orbit == self.drawn_orbit
            }
            Some(Err(e)) => {
                self.error = Some(e);
                false
            }
            None => true,
        }
    }

    /// The drawer's new view, now the one the window shows.
    fn took(&mut self, d: super::drawer::Drawn) {
        let handing = Instant::now();
        self.image = Some(d.image);
        self.image_version += 1;
        self.quality_note = d.note;
        self.timing
            .drew(d.render, handing.elapsed().as_secs_f64(), d.lowered);
        self.frames += 1;
        (self.seq, self.drawn_orbit) = d.tag;
    }

    /// One pass of the window; true to close it.
    fn ui(&mut self, ui: &mut egui::Ui) -> bool {
        let ctx = ui.ctx().clone();
        if self.error.is_some() {
            // Whatever failed (a script's place, a draw): close, and `view` reports it.
            return true;
        }
        self.passes += 1;
        self.keys(&ctx);
        // The newest frame, drawn when it or the camera changed.
        let (seq, done, recording) = {
            let mut p = self.shared.published.lock().expect("published");
            let rec = p
                .recording
                .as_mut()
                .map(|r| (std::mem::take(&mut r.frames), r.done));
            if rec.as_ref().is_some_and(|r| r.1) {
                p.recording = None;
            }
            (p.seq, p.done, rec)
        };
        if let Some((frames, finished)) = recording {
            for (f, c) in frames {
                match self.draw(&f, &c) {
                    Ok(img) => self.recorded.push(img),
                    Err(e) => self.status = e.to_string(),
                }
                if let Some(r) = self.recorded_frames.as_mut() {
                    r.push((f, c));
                }
            }
            if finished {
                self.save_recording();
            }
        }
        // The newest view the drawer finished (live frames at the quality that keeps the
        // frame rate, the scripted run's last frame, its screenshot, at full quality), for the
        // shell to copy into the window.
        match self.drawer.take() {
            Some(Ok(d)) => self.took(d),
            Some(Err(e)) => {
                self.error = Some(e);
                return true;
            }
            None => {}
        }
        // The camera moved: the drawer draws the frame again.
        if self.orbit != self.drawn_orbit {
            let orbit = self.orbit;
            self.waker.set(|w| w.orbit = orbit);
        }
        // Scripted: the frame at `until` is drawn; save it (if asked) and close. The whole
        // window is asked of egui once this pass has shown the final frame, and saved when it
        // arrives.
        if done {
            if let Some(e) = self
                .shared
                .published
                .lock()
                .expect("published")
                .error
                .take()
            {
                self.error = Some(e);
                return true;
            }
        }
        if done
            && self.seq == seq
            && self.image.is_some()
            && !self.saved
            && self.record_to.is_none()
        {
            if let Some(path) = self.window_shot.clone() {
                match &self.window_pixels {
                    None => {
                        let slot: Arc<std::sync::Mutex<Option<Arc<egui::ColorImage>>>> =
                            Default::default();
                        let put = slot.clone();
                        let wake = ctx.clone();
                        ctx.request_screenshot(move |img| {
                            *put.lock().expect("screenshot") = Some(img);
                            wake.request_repaint();
                        });
                        self.window_pixels = Some(slot);
                        ctx.request_repaint();
                    }
                    Some(slot) => {
                        let got = slot.lock().expect("screenshot").clone();
                        if let Some(img) = got {
                            let [w, h] = img.resolution();
                            let rgba: Vec<u8> =
                                img.pixels().iter().flat_map(|c| c.to_array()).collect();
                            let out = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
                                .expect("w × h pixels");
                            if let Err(e) = crate::output::write_png(&out, &path) {
                                self.error = Some(e);
                            }
                            self.window_shot = None;
                        }
                    }
                }
            }
            if self.window_shot.is_none() {
                if let (Some(path), Some(img)) = (self.screenshot.clone(), self.image.as_ref()) {
                    if let Err(e) = crate::output::write_png(img, &path) {
                        self.error = Some(e);
                    }
                }
                self.saved = true;
                return true;
            }
        }
        // SIGINT or SIGTERM (the binary's handler): close, as the window's close button does.
        if let Err(e) = crate::interrupt::check() {
            self.error = Some(e);
            return true;
        }
        ctx.request_repaint_after(std::time::Duration::from_millis(
            if self.script.is_empty() { 100 } else { 10 },
        ));
        if std::mem::take(&mut self.fired) {
            // The event this pass delivered has been acted on: hold at the next one's step.
            let next = self.script.front().map(|e| e.t);
            let mut c = self.shared.controls.lock().expect("controls");
            let dt = self.shared.published.lock().expect("published").dt;
            c.hold_at = next.map(|t| (t / dt).round() as usize);
            drop(c);
            self.shared.wake.notify_all();
        }
        let (scale, paused) = {
            let c = self.shared.controls.lock().expect("controls");
            (c.scale, c.paused)
        };
        // The drawer adapts the quality to the window's last second between views.
        let recent = (self.timing.recent(), !paused && !done);
        self.waker.set(|w| w.recent = recent);
        self.timing.publish(&ctx, self.quality_note.clone());
        let act = {
            let p = self.shared.published.lock().expect("published");
            if p.notice.0 > 0 && p.notice.0 != self.notice_seen {
                self.notice_seen = p.notice.0;
                self.status = p.notice.1.clone();
            }
            let mut act = panel::Actions::default();
            let mass = &mut self.drop_mass_g;
            let status = &self.status;
            egui::Panel::right("panel")
                .frame(unfilled(egui::Frame::side_top_panel(ui.style())))
                .resizable(false)
                .exact_size(PANEL_W)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        act = panel::show(ui, &p, scale, paused, status, mass);
                    });
                });
            act
        };
        if let Some(kind) = act.drop {
            self.drop(kind);
        }
        {
            let mut c = self.shared.controls.lock().expect("controls");
            c.flows.extend(act.flows);
            if act.delete.is_some() {
                c.delete = act.delete;
            }
            c.save_as |= act.save_as;
            c.overlays.extend(act.overlays);
            if let Some(t) = act.seek {
                c.seek = Some(Seek::To(t));
            }
        }
        self.shared.wake.notify_all();
        let central = unfilled(egui::Frame::central_panel(ui.style()));
        egui::CentralPanel::default().frame(central).show(ui, |ui| {
            if self.image.is_some() {
                // The view's place: the shell copies its pixels there (egui paints nothing).
                let size = egui::Vec2::new(self.size.0 as f32, self.size.1 as f32)
                    / ctx.pixels_per_point();
                let (_, r) = ui.allocate_exact_size(size, Sense::click_and_drag());
                self.view_rect = Some(r.rect);
                self.mouse(&ctx, &r);
            } else {
                ui.label("starting…");
            }
        });
        panel::help(&ctx, &mut self.help);
        false
    }

    /// The frame drawn with the user's camera (the scene's when untouched).
    fn draw(&mut self, f: &Frame, camera: &Camera) -> Result<image::RgbaImage> {
        let c = self.orbit.apply(camera);
        Ok(self.drawer.with(|d| d.renderer.render(f, &c))?)
    }

    fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let pressed = |k: Key| ctx.input(|i| i.key_pressed(k));
        let mut c = self.shared.controls.lock().expect("controls");
        if pressed(Key::Space) {
            c.paused = !c.paused;
        }
        if pressed(Key::ArrowRight) {
            c.paused = true;
            c.step_frames += 1;
        }
        if pressed(Key::R) {
            c.reset = true;
        }
        let at = SCALES
            .iter()
            .position(|&s| s >= c.scale)
            .unwrap_or(SCALES.len() - 1);
        if pressed(Key::OpenBracket) {
            c.scale = SCALES[at.saturating_sub(1)];
        }
        if pressed(Key::CloseBracket) {
            c.scale = SCALES[(at + 1).min(SCALES.len() - 1)];
        }
        if pressed(Key::G) {
            c.record = true;
            self.recorded.clear();
            self.status = "recording…".into();
        }
        let ctrl = ctx.input(|i| i.modifiers.command || i.modifiers.ctrl);
        if pressed(Key::ArrowLeft) {
            c.seek = Some(Seek::Frames(-1));
        }
        if pressed(Key::Backspace) {
            c.seek = Some(Seek::Back(1.0));
        }
        if pressed(Key::Delete) {
            let last = self
                .shared
                .published
                .lock()
                .expect("published")
                .dropped
                .last()
                .cloned();
            match last {
                Some(n) => c.delete = Some(n),
                None => self.status = "nothing dropped to delete".into(),
            }
        }
        if ctrl && pressed(Key::S) {
            c.save_as = true;
        }
        drop(c);
        let keys = [Key::Num1, Key::Num2, Key::Num3, Key::Num4, Key::Num5];
        for (k, o) in keys.into_iter().zip(crate::scene::Overlay::ALL) {
            if pressed(k) {
                self.shared
                    .controls
                    .lock()
                    .expect("controls")
                    .overlays
                    .push(o);
            }
        }
        for (k, kind) in [
            (Key::B, DropKind::Box),
            (Key::O, DropKind::Ball),
            (Key::L, DropKind::Load),
        ] {
            if pressed(k) && !ctrl {
                self.drop(kind);
            }
        }
        self.shared.wake.notify_all();
        if pressed(Key::Questionmark)
            || ctx.input(|i| i.modifiers.shift && i.key_pressed(Key::Slash))
        {
            self.help = !self.help;
        }
        if pressed(Key::F) {
            self.follow = !self.follow;
            self.status = format!("follow {}", if self.follow { "on" } else { "off" });
            self.shared.controls.lock().expect("controls").follow = Some(self.follow);
        }
        if pressed(Key::C) {
            self.orbit = Orbit::default();
        }
        if pressed(Key::S) && !ctrl {
            self.save_screenshot();
        }
    }

    /// The camera the view is drawn with now (the user's on the scene's), if a frame is in.
    fn camera(&self) -> Option<Camera> {
        let p = self.shared.published.lock().expect("published");
        p.frame.as_ref().map(|f| self.orbit.apply(&f.1))
    }

    /// The ray through a point of the screen (points), if over the view.
    fn ray_at(&self, ctx: &egui::Context, pos: egui::Pos2) -> Option<(glam::Vec3, glam::Vec3)> {
        let rect = self.view_rect?;
        let px = (pos - rect.min) * ctx.pixels_per_point();
        pixel_ray(&self.camera()?, self.size, px.x, px.y)
    }

    /// Drops `kind` above the cursor's last place over the view (its centre if it was never
    /// there).
    fn drop(&mut self, kind: DropKind) {
        let (x, y) = self
            .hover_px
            .unwrap_or((0.5 * self.size.0 as f32, 0.5 * self.size.1 as f32));
        let Some((origin, dir)) = self.camera().and_then(|c| pixel_ray(&c, self.size, x, y)) else {
            return;
        };
        self.shared.controls.lock().expect("controls").drop =
            Some((kind, self.drop_mass_g, origin, dir));
        self.shared.wake.notify_all();
    }

    /// Scripted: delivers the next event into this pass's input once the run has reached its
    /// time (the simulation holds there until then), one event a pass.
    fn script_input(&mut self, ctx: &egui::Context, raw: &mut egui::RawInput) {
        let Some(ev) = self.script.front().cloned() else {
            return;
        };
        let (reached, dt, anchors) = {
            let p = self.shared.published.lock().expect("published");
            (p.reached, p.dt, p.anchors.clone())
        };
        let (Some(rect), Some(camera)) = (self.view_rect, self.camera()) else {
            return;
        };
        if dt <= 0.0 || reached < (ev.t / dt).round() as usize {
            return;
        }
        let ppp = ctx.pixels_per_point();
        let place = |at: &Place, cursor: egui::Pos2| -> std::result::Result<egui::Pos2, String> {
            match at {
                Place::Pixel(x, y) => Ok(rect.min + egui::vec2(*x, *y) / ppp),
                Place::By(dx, dy) => Ok(cursor + egui::vec2(*dx, *dy) / ppp),
                Place::Named(n) => {
                    let p = anchors
                        .iter()
                        .find(|a| a.0 == *n)
                        .ok_or_else(|| format!("no body, object or actuator named `{n}`"))?
                        .1;
                    let (x, y) = project(&camera, self.size, p)
                        .ok_or_else(|| format!("`{n}` is behind the camera"))?;
                    Ok(rect.min + egui::vec2(x, y) / ppp)
                }
            }
        };
        self.script.pop_front();
        self.fired = true;
        // A scripted button held keeps the modifiers it was pressed with until released.
        let held = self.script_button.map(|b| b.1).unwrap_or_default();
        let mods = egui::Modifiers {
            ctrl: ev.ctrl || held.ctrl,
            command: ev.ctrl || held.command,
            shift: ev.shift || held.shift,
            ..Default::default()
        };
        raw.events.push(egui::Event::ModifiersChanged(mods));
        let mut go = |at: &Place| match place(at, self.script_cursor) {
            Ok(p) => {
                self.script_cursor = p;
                raw.events.push(egui::Event::PointerMoved(p));
                true
            }
            Err(m) => {
                self.error = Some(Error::BadArgument {
                    arg: "--script",
                    message: format!("at t = {} s: {m}", ev.t),
                });
                false
            }
        };
        match &ev.action {
            Action::Press { at, right } => {
                if go(at) {
                    let button = if *right {
                        PointerButton::Secondary
                    } else {
                        PointerButton::Primary
                    };
                    raw.events.push(egui::Event::PointerButton {
                        pos: self.script_cursor,
                        button,
                        pressed: true,
                        modifiers: mods,
                    });
                    self.script_button = Some((button, mods));
                }
            }
            Action::Move(at) => {
                go(at);
            }
            Action::Release => {
                if let Some((button, m)) = self.script_button.take() {
                    raw.events.push(egui::Event::PointerButton {
                        pos: self.script_cursor,
                        button,
                        pressed: false,
                        modifiers: m,
                    });
                    let after = egui::Modifiers {
                        ctrl: ev.ctrl,
                        command: ev.ctrl,
                        shift: ev.shift,
                        ..Default::default()
                    };
                    raw.events.push(egui::Event::ModifiersChanged(after));
                }
            }
            Action::Key(key) => {
                for pressed in [true, false] {
                    raw.events.push(egui::Event::Key {
                        key: *key,
                        physical_key: None,
                        pressed,
                        repeat: false,
                        modifiers: mods,
                    });
                }
                // Its modifiers stay until the next event: keys read the pass's modifiers.
            }
        }
    }

    fn mouse(&mut self, ctx: &egui::Context, r: &egui::Response) {
        if let Some(pos) = r.hover_pos() {
            let px = (pos - r.rect.min) * ctx.pixels_per_point();
            self.hover_px = Some((px.x, px.y));
        }
        let d = r.drag_delta();
        // Ctrl-drag: the sandbox's pull (left) or twist (right) on the body under the press.
        let ctrl = ctx.input(|i| i.modifiers.command || i.modifiers.ctrl);
        if self.grabbing.is_none() && ctrl && r.drag_started() {
            let twist = ctx.input(|i| i.pointer.button_down(PointerButton::Secondary));
            let origin = ctx.input(|i| i.pointer.press_origin());
            if let (Some(pos), Some(c)) = (origin, self.camera())
                && let Some((origin, dir)) = self.ray_at(ctx, pos)
            {
                let forward = (c.target - c.position).normalize_or_zero();
                self.send_grab(GrabInput::Start {
                    origin,
                    dir,
                    forward,
                    twist,
                });
                self.grabbing = Some((twist, egui::Vec2::ZERO));
            }
        }
        if let Some((twist, total)) = self.grabbing {
            if r.drag_stopped() || !r.dragged() {
                self.grabbing = None;
                self.shared.controls.lock().expect("controls").release = true;
                self.shared.wake.notify_all();
            } else if twist {
                let total = total + d;
                self.grabbing = Some((true, total));
                if let Some(c) = self.camera() {
                    let forward = (c.target - c.position).normalize_or_zero();
                    let right = forward.cross(c.up).normalize_or_zero();
                    let up = right.cross(forward);
                    let turn = glam::Quat::from_axis_angle(up, total.x * TWIST_PER_PX)
                        * glam::Quat::from_axis_angle(right, total.y * TWIST_PER_PX);
                    self.send_grab(GrabInput::Twist(turn));
                }
            } else if d != egui::Vec2::ZERO
                && let Some(pos) = r.interact_pointer_pos()
                && let Some((origin, dir)) = self.ray_at(ctx, pos)
            {
                self.send_grab(GrabInput::Pull { origin, dir });
            }
            return;
        }
        if r.dragged_by(PointerButton::Secondary)
            || (r.dragged_by(PointerButton::Primary) && ctx.input(|i| i.modifiers.shift))
        {
            let camera = self
                .shared
                .published
                .lock()
                .expect("published")
                .frame
                .as_ref()
                .map(|f| f.1);
            if let Some(c) = camera {
                self.orbit.pan_by(&c, d.x, d.y, self.size.1 as f32);
            }
        } else if r.dragged_by(PointerButton::Primary) {
            self.orbit.drag(d.x, d.y);
        }
        if r.hovered() {
            let scroll = ctx.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.orbit.zoom_by(scroll / 50.0);
            }
        }
    }

    fn send_grab(&self, g: GrabInput) {
        self.shared.controls.lock().expect("controls").grab.push(g);
        self.shared.wake.notify_all();
    }

    fn save_screenshot(&mut self) {
        let full = self
            .drawer
            .with(|d| d.quality.full_quality(&mut d.renderer));
        let Some(img) = full.as_ref().or(self.image.as_ref()) else {
            return;
        };
        let path = fresh_name(&self.out_dir, &format!("{}_view", self.scene_name), "png");
        self.status = match crate::output::write_png(img, &path) {
            Ok(()) => format!("saved {}", path.display()),
            Err(e) => e.to_string(),
        };
    }

    fn save_recording(&mut self) {
        let frames = std::mem::take(&mut self.recorded);
        if frames.is_empty() {
            self.status = "nothing recorded".into();
            return;
        }
        let fps = {
            let p = self.shared.published.lock().expect("published");
            p.playback / p.capture_interval
        };
        let scripted = self.record_to.is_some();
        // `--record`'s name was checked (a .gif or .mp4 jetflex may write) before the window.
        let (path, kind) = match self.record_to.take() {
            Some(p) => {
                let kind = crate::output::VideoKind::of(&p).unwrap_or(self.record_kind);
                (p, kind)
            }
            None => {
                let ext = match self.record_kind {
                    crate::output::VideoKind::Mp4 => "mp4",
                    crate::output::VideoKind::Gif => "gif",
                };
                let stem = format!("{}_view", self.scene_name);
                (fresh_name(&self.out_dir, &stem, ext), self.record_kind)
            }
        };
        let settings = crate::output::Mp4Settings {
            fps,
            ..self.record_settings.clone()
        };
        let mut written = crate::output::write_video(kind, &path, &frames, &settings);
        let mut glb = None;
        if let Some(recorded) = self.recorded_frames.as_mut().map(std::mem::take) {
            let g = path.with_extension("glb");
            let look = crate::render::gltf::GltfLook {
                aspect: self.size.0 as f32 / self.size.1 as f32,
                theme: self.theme,
            };
            written = written
                .and_then(|()| crate::snapshot::check_gltf_path(&g))
                .and_then(|()| Ok(crate::render::gltf::glb(&recorded, look, &self.scene_name)?))
                .and_then(|bytes| crate::output::write_atomic(&g, &bytes));
            glb = Some(g);
        }
        match written {
            Ok(()) => {
                self.status = format!("saved {} ({} frames)", path.display(), frames.len());
                if let Some(g) = glb {
                    self.status += &format!(" and {}", g.display());
                }
            }
            // Scripted: a recording that cannot be written fails the run.
            Err(e) if scripted => self.error = Some(e),
            Err(e) => self.status = e.to_string(),
        }
    }
}

/// `dir/stem_001.ext`, the first number that names no file: a screenshot never replaces one.
fn fresh_name(dir: &Path, stem: &str, ext: &str) -> PathBuf {
    (1..)
        .map(|k| dir.join(format!("{stem}_{k:03}.{ext}")))
        .find(|p| !p.exists())
        .expect("some number names no file")
}
