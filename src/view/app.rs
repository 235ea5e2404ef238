//! The window (eframe: winit + egui + egui-wgpu): the 3D view is the project's
//! [`Renderer`] drawing the published `Frame` off-screen, shown 1:1 as a texture beside the
//! panel; keys and the mouse become [`Controls`] for the simulation thread and camera moves.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use eframe::egui;
use egui::{Key, PointerButton, Sense};

use crate::error::{Error, Result};
use crate::frame::{Camera, Frame};
use crate::render::Renderer;

use super::input::Orbit;
use super::live::Live;
use super::stepper::{self, SCALES, Shared};
use super::{ViewOptions, ViewStats, panel};

/// Width of the side panel (points).
const PANEL_W: f32 = 340.0;

struct App {
    shared: Arc<Shared>,
    renderer: Renderer,
    size: (u32, u32),
    texture: Option<egui::TextureHandle>,
    image: Option<image::RgbaImage>,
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
    timing: super::timing::FrameTiming,
    quality: super::timing::Quality,
}

/// Opens the window on `live` and runs it (see [`super::view`]).
pub fn run(opts: ViewOptions, live: Live) -> Result<ViewStats> {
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
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(format!("jetflex view — {}", scene_path.display()))
            .with_inner_size([
                size.0 as f32 + PANEL_W + 16.0,
                (size.1 as f32 + 16.0).max(720.0),
            ]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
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
    let record_to = opts.record.clone();
    let record_kind = if live.scene.render.video.mp4() {
        crate::output::VideoKind::Mp4
    } else {
        crate::output::VideoKind::Gif
    };
    let record_settings = crate::run::mp4_settings(&live.scene);
    let screenshot = opts.screenshot.clone();
    let window_shot = opts.window_screenshot.clone();
    let ran = eframe::run_native(
        "jetflex view",
        options,
        Box::new(move |cc| {
            let ctx = cc.egui_ctx.clone();
            ctx.set_visuals(egui::Visuals::light());
            let watch_shared = sim_shared.clone();
            let watch = super::reload::watch(&scene_path, move || {
                watch_shared.controls.lock().expect("controls").reload = true;
                watch_shared.wake.notify_all();
            });
            let repaint_ctx = ctx.clone();
            let thread_shared = sim_shared.clone();
            let sim = std::thread::Builder::new()
                .name("jetflex-sim".into())
                .spawn(move || {
                    stepper::run(live, thread_shared, until, record_s, &move || {
                        repaint_ctx.request_repaint()
                    })
                })
                .map_err(|e| format!("cannot start the simulation thread: {e}"))?;
            Ok(Box::new(Running {
                app: App {
                    shared: sim_shared,
                    renderer,
                    size,
                    texture: None,
                    image: None,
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
                    record_to,
                    record_kind,
                    record_settings,
                    frames: 0,
                    passes: 0,
                    opened: Instant::now(),
                    error: None,
                    saved: false,
                    timing: Default::default(),
                    quality: Default::default(),
                },
                sim: Some(sim),
                _watch: watch.ok(),
                out,
            }))
        }),
    );
    if let Err(e) = ran {
        return Err(Error::Window {
            message: one_line(&e.to_string()),
        });
    }
    let (stats, error) = result
        .lock()
        .expect("result")
        .take()
        .unwrap_or((ViewStats::default(), None));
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

impl eframe::App for Running {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.app.timing.begin(frame.info().cpu_usage);
        let close = self.app.ui(ui);
        self.app.timing.end();
        if close {
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn on_exit(&mut self) {
        self.stop();
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        // The panels' colour, so that they need not fill themselves (see `unfilled`).
        visuals.panel_fill.to_normalized_gamma_f32()
    }
}

impl App {
    /// One pass of the window; true to close it.
    fn ui(&mut self, ui: &mut egui::Ui) -> bool {
        let ctx = ui.ctx().clone();
        self.passes += 1;
        self.keys(&ctx);
        // The newest frame, drawn when it or the camera changed.
        let (frame, seq, done, recording) = {
            let mut p = self.shared.published.lock().expect("published");
            let rec = p
                .recording
                .as_mut()
                .map(|r| (std::mem::take(&mut r.frames), r.done));
            if rec.as_ref().is_some_and(|r| r.1) {
                p.recording = None;
            }
            (p.frame.clone(), p.seq, p.done, rec)
        };
        if let Some((frames, finished)) = recording {
            for (f, c) in frames {
                match self.draw(&f, &c) {
                    Ok(img) => self.recorded.push(img),
                    Err(e) => self.status = e.to_string(),
                }
            }
            if finished {
                self.save_recording();
            }
        }
        if let Some((f, camera)) = frame {
            if seq != self.seq || self.orbit != self.drawn_orbit || self.image.is_none() {
                // Live frames at the quality that keeps the frame rate; the scripted run's
                // last frame (its screenshot) at full quality.
                let drawn =
                    self.quality
                        .draw(&mut self.renderer, &f, &self.orbit.apply(&camera), done);
                match drawn {
                    Ok(img) => {
                        let handing = Instant::now();
                        let color = egui::ColorImage::from_rgba_unmultiplied(
                            [img.width() as usize, img.height() as usize],
                            img.as_raw(),
                        );
                        let options = self.quality.texture_options();
                        match &mut self.texture {
                            Some(t) => t.set(color, options),
                            None => self.texture = Some(ctx.load_texture("view", color, options)),
                        }
                        self.image = Some(img);
                        let hand_over = handing.elapsed().as_secs_f64();
                        let (render, lowered) = self.quality.timing(&self.renderer);
                        self.timing.drew(render, hand_over, lowered);
                        self.frames += 1;
                        self.seq = seq;
                        self.drawn_orbit = self.orbit;
                    }
                    Err(e) => {
                        self.error = Some(e);
                        return true;
                    }
                }
            }
        }
        // Scripted: the frame at `until` is drawn; save it (if asked) and close. The whole
        // window is asked of egui once this pass has shown the final frame, and saved when it
        // arrives.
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
        ctx.request_repaint_after(std::time::Duration::from_millis(100));
        let (scale, paused) = {
            let c = self.shared.controls.lock().expect("controls");
            (c.scale, c.paused)
        };
        self.quality
            .update(&self.timing, !paused && !done, &self.renderer);
        self.timing.publish(&ctx, self.quality.note());
        let moves = {
            let p = self.shared.published.lock().expect("published");
            let mut moves = Vec::new();
            egui::Panel::right("panel")
                .frame(unfilled(egui::Frame::side_top_panel(ui.style())))
                .resizable(false)
                .exact_size(PANEL_W)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        moves = panel::show(ui, &p, scale, paused, &self.status);
                    });
                });
            moves
        };
        if !moves.is_empty() {
            self.shared
                .controls
                .lock()
                .expect("controls")
                .flows
                .extend(moves);
            self.shared.wake.notify_all();
        }
        let central = unfilled(egui::Frame::central_panel(ui.style()));
        egui::CentralPanel::default().frame(central).show(ui, |ui| {
            if let Some(t) = &self.texture {
                let size = egui::Vec2::new(self.size.0 as f32, self.size.1 as f32)
                    / ctx.pixels_per_point();
                let r = ui.add(
                    egui::Image::new((t.id(), size))
                        .fit_to_exact_size(size)
                        .sense(Sense::click_and_drag()),
                );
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
        Ok(self.renderer.render(f, &c)?)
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
        drop(c);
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
        if pressed(Key::S) {
            self.save_screenshot();
        }
    }

    fn mouse(&mut self, ctx: &egui::Context, r: &egui::Response) {
        let d = r.drag_delta();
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

    fn save_screenshot(&mut self) {
        let full = self.quality.full_quality(&mut self.renderer);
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
        let written = crate::output::write_video(kind, &path, &frames, &settings);
        match written {
            Ok(()) => self.status = format!("saved {} ({} frames)", path.display(), frames.len()),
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
