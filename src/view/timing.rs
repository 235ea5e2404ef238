//! Where the window's frame time goes: the physics (on the simulation thread), the render (the
//! [`Renderer`](crate::render::Renderer) building and drawing the 3D view), the hand-over of
//! the drawn view to egui (the readback and the texture upload, or nothing where the view is
//! drawn straight into egui's texture), and the UI (the panel and egui painting the window).
//! Rolling averages over the last second for the panel's "Frame time" section, and averages
//! over the whole session for the line `view` prints at its end.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use eframe::egui;

use crate::error::Result;
use crate::frame::{Camera, Frame};
use crate::render::{RenderTiming, Renderer};

/// Nanoseconds the simulation thread has spent stepping, in all (read as deltas).
static PHYSICS_NS: AtomicU64 = AtomicU64::new(0);

/// The simulation thread spent `d` stepping.
pub fn add_physics(d: Duration) {
    PHYSICS_NS.fetch_add(
        u64::try_from(d.as_nanos()).unwrap_or(u64::MAX),
        Ordering::Relaxed,
    );
}

/// Milliseconds per drawn 3D frame, by part.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Breakdown {
    /// Stepping the physics (its own thread, beside the others).
    pub physics_ms: f64,
    /// The renderer: meshes, passes and the GPU until it finished (the drawing thread, beside
    /// the window's).
    pub render_ms: f64,
    /// The readback to the CPU (the drawing thread) and the view's pixels handed to the window.
    pub hand_over_ms: f64,
    /// The window's passes: the panel's layout and, where egui painted, its tessellation and
    /// recording (the submission and the presentation are in `other_ms`).
    pub ui_ms: f64,
    /// The rest of a frame's wall time on the window's thread: copying into the window,
    /// presenting, waiting for the next view.
    pub other_ms: f64,
    /// 3D frames drawn per second.
    pub fps: f64,
    /// Share of the 3D frames drawn at the lowered quality (the adaptive quality).
    pub lowered: f64,
}

impl std::fmt::Display for Breakdown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "physics {:.1} ms, render {:.1} ms, hand-over {:.1} ms, UI {:.1} ms, present and wait {:.1} ms per frame",
            self.physics_ms, self.render_ms, self.hand_over_ms, self.ui_ms, self.other_ms
        )?;
        if self.lowered > 0.0 {
            write!(
                f,
                "; {:.0} % of the frames at the lowered quality",
                100.0 * self.lowered
            )?;
        }
        Ok(())
    }
}

/// One window pass's times (s).
#[derive(Clone, Copy, Debug, Default)]
struct Pass {
    drew: bool,
    lowered: bool,
    physics: f64,
    render: f64,
    hand_over: f64,
    /// The part of `hand_over` spent on the window's thread (the rest, the readback, is the
    /// drawing thread's).
    in_pass: f64,
    ui: f64,
}

impl Pass {
    fn add(&mut self, o: &Pass) {
        self.physics += o.physics;
        self.render += o.render;
        self.hand_over += o.hand_over;
        self.in_pass += o.in_pass;
        self.ui += o.ui;
    }
}

/// The window's timing: fed by the window every pass.
#[derive(Debug)]
pub struct FrameTiming {
    opened: Instant,
    /// The passes of the last second, with when they began.
    recent: VecDeque<(Instant, Pass)>,
    /// All passes' sums, and the 3D frames drawn in all.
    total: Pass,
    frames: usize,
    lowered_frames: usize,
    physics_seen: u64,
    /// The pass in progress: when it began, and its times so far.
    current: Option<(Instant, Pass)>,
    /// Wall time of the last pass's `ui` (s), to take out of eframe's figure for the frame.
    last_ui: f64,
}

impl Default for FrameTiming {
    fn default() -> Self {
        FrameTiming {
            opened: Instant::now(),
            recent: VecDeque::new(),
            total: Pass::default(),
            frames: 0,
            lowered_frames: 0,
            physics_seen: PHYSICS_NS.load(Ordering::Relaxed),
            current: None,
            last_ui: 0.0,
        }
    }
}

impl FrameTiming {
    /// A pass begins. `cpu_usage`: eframe's seconds for the previous frame (its `ui` and its
    /// painting, without the submission and the presentation).
    pub fn begin(&mut self, cpu_usage: Option<f32>) {
        let now = Instant::now();
        let physics = PHYSICS_NS.load(Ordering::Relaxed);
        let stepped = physics.saturating_sub(self.physics_seen) as f64 * 1e-9;
        self.physics_seen = physics;
        // egui's painting of the previous frame: eframe's figure less that frame's `ui`.
        let paint = cpu_usage.map_or(0.0, |c| (f64::from(c) - self.last_ui).max(0.0));
        if let Some(last) = self.recent.back_mut() {
            last.1.ui += paint;
            self.total.ui += paint;
        }
        self.current = Some((
            now,
            Pass {
                physics: stepped,
                ..Pass::default()
            },
        ));
    }

    /// The pass drew a 3D frame (at the lowered quality: `lowered`): the renderer's times, then
    /// `hand_over` (s) to show it.
    pub fn drew(&mut self, render: RenderTiming, hand_over: f64, lowered: bool) {
        if let Some((_, p)) = self.current.as_mut() {
            p.drew = true;
            p.lowered = lowered;
            p.render += render.build_s + render.gpu_s;
            p.hand_over += render.readback_s + hand_over;
            p.in_pass += hand_over;
        }
    }

    /// The pass ends (its `ui` returns).
    pub fn end(&mut self) {
        let Some((began, mut p)) = self.current.take() else {
            return;
        };
        let now = Instant::now();
        self.last_ui = (now - began).as_secs_f64();
        // The render and the readback ran on the drawing thread, not in this pass.
        p.ui = (self.last_ui - p.in_pass).max(0.0);
        self.total.add(&p);
        if p.drew {
            self.frames += 1;
            self.lowered_frames += usize::from(p.lowered);
        }
        self.recent.push_back((began, p));
        while self
            .recent
            .front()
            .is_some_and(|(t, _)| now.duration_since(*t) > Duration::from_secs(1))
        {
            self.recent.pop_front();
        }
    }

    /// Averages over the last second.
    pub fn recent(&self) -> Breakdown {
        let (Some(first), Some(last)) = (self.recent.front(), self.recent.back()) else {
            return Breakdown::default();
        };
        let mut sum = Pass::default();
        let (mut frames, mut lowered) = (0, 0);
        for (_, p) in &self.recent {
            sum.add(p);
            frames += usize::from(p.drew);
            lowered += usize::from(p.drew && p.lowered);
        }
        let span = (last.0 - first.0).as_secs_f64();
        let fps = if span > 0.0 {
            frames.saturating_sub(1) as f64 / span
        } else {
            0.0
        };
        breakdown(&sum, frames, lowered, span.max(1e-9), fps)
    }

    /// Averages over the whole session.
    pub fn session(&self) -> Breakdown {
        let wall = self.opened.elapsed().as_secs_f64();
        let fps = self.frames as f64 / wall.max(1e-9);
        breakdown(&self.total, self.frames, self.lowered_frames, wall, fps)
    }

    /// Hands the last second's figures and the note on the quality to the panel
    /// ([`section`]).
    pub fn publish(&self, ctx: &egui::Context, quality: Option<String>) {
        let b = (self.recent(), quality);
        ctx.data_mut(|d| d.insert_temp(egui::Id::unique(KEY), b));
    }
}

const KEY: &str = "jetflex frame time";

/// Per drawn frame over `wall` seconds with `frames` frames drawn.
fn breakdown(sum: &Pass, frames: usize, lowered: usize, wall: f64, fps: f64) -> Breakdown {
    let per = |s: f64| {
        if frames > 0 {
            1e3 * s / frames as f64
        } else {
            0.0
        }
    };
    let frame_ms = if frames > 0 {
        1e3 * wall / frames as f64
    } else {
        0.0
    };
    let (render, hand_over, ui) = (per(sum.render), per(sum.hand_over), per(sum.ui));
    Breakdown {
        physics_ms: per(sum.physics),
        render_ms: render,
        hand_over_ms: hand_over,
        ui_ms: ui,
        // The window's thread: what of a frame's wall time its UI and hand-over leave.
        other_ms: (frame_ms - per(sum.in_pass) - ui).max(0.0),
        fps,
        lowered: if frames > 0 {
            lowered as f64 / frames as f64
        } else {
            0.0
        },
    }
}

/// The panel's "Frame time" section: the last second's breakdown, the frame rate and the
/// real-time factor `rtf`, and the quality the view is drawn at.
pub fn section(ui: &mut egui::Ui, rtf: f64) {
    let Some((b, quality)) = ui
        .ctx()
        .data(|d| d.get_temp::<(Breakdown, Option<String>)>(egui::Id::unique(KEY)))
    else {
        return;
    };
    ui.separator();
    ui.strong("Frame time");
    ui.label(format!("{:.1} fps, ×{rtf:.2} real time", b.fps));
    if let Some(q) = quality {
        ui.label(q);
    }
    egui::Grid::new("frame time").num_columns(2).show(ui, |ui| {
        for (what, ms) in [
            ("physics (own thread)", b.physics_ms),
            ("render", b.render_ms),
            ("hand-over", b.hand_over_ms),
            ("UI", b.ui_ms),
            ("present, wait", b.other_ms),
        ] {
            ui.label(what);
            ui.label(format!("{ms:.1} ms"));
            ui.end_row();
        }
    });
}

/// Frames a second the window keeps: below it, [`Quality`] lowers the quality of the live view.
pub const TARGET_FPS: f64 = 20.0;
/// Seconds a quality is held before it may change again.
const HOLD_S: f64 = 2.0;
/// Going back to full quality needs its predicted frame time under this share of
/// 1 / [`TARGET_FPS`].
const RAISE_MARGIN: f64 = 0.85;

/// The live view's quality levels below full: (multisampling, shadows, divisor of the size).
const LOWER: [(u32, bool, u32); 2] = [(1, false, 1), (1, false, 2)];

/// The live view's quality: full (the scene's look) or, while the window would draw under
/// [`TARGET_FPS`] at it, lowered one level at a time: first no multisampling and no shadows,
/// then also half the resolution (upscaled in the window). Each lower level is a second
/// [`Renderer`], made when first needed. Screenshots (S, `--screenshot`) and recordings are
/// always drawn at full quality.
#[derive(Default)]
pub struct Quality {
    /// The renderers of the lower levels, once made.
    fast: [Option<Renderer>; LOWER.len()],
    /// 0: full; k: `LOWER[k - 1]`.
    level: usize,
    /// When the level last changed (or the window's figures were first looked at).
    since: Option<Instant>,
    /// Render time per frame last measured at each level (ms).
    render_ms: [Option<f64>; LOWER.len() + 1],
    /// The last live frame, while it was drawn at a lower level (for S).
    last: Option<(Frame, Camera)>,
    /// The level the last frame was drawn at.
    drew: usize,
    /// Why the quality cannot be lowered further (a lower level's renderer failed to start).
    failed: Option<String>,
}

impl Quality {
    /// Draws a live frame: at the current level, or at full quality where `full` is asked
    /// (the scripted run's last frame).
    pub fn draw(
        &mut self,
        renderer: &mut Renderer,
        frame: &Frame,
        camera: &Camera,
        full: bool,
    ) -> Result<image::RgbaImage> {
        let level = if full { 0 } else { self.level };
        self.drew = level;
        match level.checked_sub(1).and_then(|k| self.fast[k].as_mut()) {
            Some(r) => {
                self.last = Some((frame.clone(), *camera));
                Ok(r.render(frame, camera)?)
            }
            None => {
                self.drew = 0;
                self.last = None;
                Ok(renderer.render(frame, camera)?)
            }
        }
    }

    /// The last frame's render times, and whether it was drawn at a lowered quality.
    pub fn timing(&self, renderer: &Renderer) -> (RenderTiming, bool) {
        match self.drew.checked_sub(1).and_then(|k| self.fast[k].as_ref()) {
            Some(r) => (r.timing(), true),
            None => (renderer.timing(), false),
        }
    }

    /// The last live frame drawn again at full quality, if it was drawn lowered (for a
    /// screenshot); `None` when it was at full quality already or cannot be drawn.
    pub fn full_quality(&mut self, renderer: &mut Renderer) -> Option<image::RgbaImage> {
        let (frame, camera) = self.last.as_ref().filter(|_| self.drew > 0)?;
        renderer.render(frame, camera).ok()
    }

    /// Lowers the quality a level when the window draws under [`TARGET_FPS`] while the
    /// simulation runs (`running`), and raises it again when the level above would keep the
    /// target (by its last measured render time); `b`: the window's last second.
    pub fn update(&mut self, b: Breakdown, running: bool, renderer: &Renderer) {
        let since = *self.since.get_or_insert_with(Instant::now);
        if !running || since.elapsed().as_secs_f64() < HOLD_S {
            return;
        }
        if b.fps <= 0.0 {
            return;
        }
        // The last second's frames all at this level.
        let settled = if self.level == 0 {
            b.lowered == 0.0
        } else {
            b.lowered == 1.0
        };
        if !settled {
            return;
        }
        self.render_ms[self.level] = Some(b.render_ms);
        let s = renderer.settings();
        // A level that lowers nothing against the scene's look (no MSAA, no shadows asked) is
        // skipped.
        let noop = |k: usize| {
            let (msaa, shadows, div) = LOWER[k - 1];
            msaa >= s.msaa && shadows >= s.shadows && div == 1
        };
        if b.fps < TARGET_FPS {
            let mut next = self.level + 1;
            if next <= LOWER.len() && noop(next) {
                next += 1;
            }
            if next > LOWER.len() || self.failed.is_some() {
                return;
            }
            let (msaa, shadows, div) = LOWER[next - 1];
            if self.fast[next - 1].is_none() {
                let mut fast = s.clone();
                fast.msaa = msaa;
                fast.shadows = shadows;
                fast.width = (s.width / div).max(1);
                fast.height = (s.height / div).max(1);
                match Renderer::new(fast) {
                    Ok(r) => self.fast[next - 1] = Some(r),
                    Err(e) => {
                        self.failed = Some(e.to_string());
                        return;
                    }
                }
            }
            self.level = next;
            self.since = Some(Instant::now());
        } else if self.level > 0 {
            let mut up = self.level - 1;
            if up > 0 && noop(up) {
                up -= 1;
            }
            let Some(above) = self.render_ms[up] else {
                return;
            };
            let predicted = 1e3 / b.fps - b.render_ms + above;
            if predicted < RAISE_MARGIN * 1e3 / TARGET_FPS {
                self.level = up;
                self.since = Some(Instant::now());
            }
        }
    }

    /// What the panel says of the quality, if anything.
    pub fn note(&self) -> Option<String> {
        let level = match self.level {
            0 => None,
            1 => Some("no MSAA, no shadows"),
            _ => Some("no MSAA, no shadows, half the resolution"),
        };
        match (level, &self.failed) {
            (None, None) => None,
            (None, Some(e)) => Some(format!("quality: full (cannot lower it: {e})")),
            (Some(l), _) => Some(format!(
                "quality lowered to keep {TARGET_FPS:.0} fps: {l} (screenshots and recordings at full quality)"
            )),
        }
    }
}
