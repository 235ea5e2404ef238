//! The simulation thread of `jetflex view`: it owns the [`Live`] session, steps it toward a
//! real-time target on the scene's fixed time step, applies the window's controls between
//! steps, and publishes the frame and the panel's numbers. When stepping falls behind the
//! target by more than [`MAX_LAG_S`] of wall time, the target is pulled back: the run slows down
//! (the real-time factor shows it) rather than skip physics.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use crate::frame::{Camera, Frame};
use crate::rig::RigReport;

use super::live::{ActuatorLive, FlowControl, Live};

/// Wall time the simulation may fall behind real time (× scale) before it slows down (s).
pub const MAX_LAG_S: f64 = 0.1;
/// Wall time between published frames while running (s): the window draws at most this often
/// (30 fps), so that drawing leaves the cores to the physics.
const PUBLISH_EVERY_S: f64 = 1.0 / 30.0;
/// Longest stretch of stepping between looks at the controls (s of wall time).
const STEP_BUDGET_S: f64 = 1.0 / 60.0;
/// Wall time between recomputations of the panel's numbers (s).
const STATS_EVERY_S: f64 = 0.25;
/// Time scales offered by [ and ].
pub const SCALES: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// What the window asks of the simulation.
#[derive(Debug, Default)]
pub struct Controls {
    /// Paused.
    pub paused: bool,
    /// Simulated seconds per wall second.
    pub scale: f64,
    /// Frames to step forward while paused (→).
    pub step_frames: usize,
    /// Start again (R).
    pub reset: bool,
    /// Flow slider moves: (control, L/min).
    pub flows: Vec<(usize, f64)>,
    /// The scene file changed: reload it.
    pub reload: bool,
    /// Record the frames of the next `record_s` simulated seconds (G).
    pub record: bool,
    /// Follow the rig on or off (F).
    pub follow: Option<bool>,
    /// The window closed.
    pub quit: bool,
}

/// A recording in progress or done: the frames at the capture interval, with their times.
#[derive(Debug, Default)]
pub struct Recording {
    /// Frames captured so far (drawn by the window).
    pub frames: Vec<(Frame, Camera)>,
    /// All captured: the window may encode the GIF.
    pub done: bool,
}

/// What the simulation last published.
#[derive(Debug, Default)]
pub struct Published {
    /// Increases with every new frame.
    pub seq: u64,
    /// The frame at the current step and the camera `run` draws it with.
    pub frame: Option<(Frame, Camera)>,
    /// Simulated time (s).
    pub time: f64,
    /// Simulated seconds per wall second over the last second of running.
    pub real_time_factor: f64,
    /// Per actuator: its live numbers, and its chord angle (degrees) over the last 2 s.
    pub actuators: Vec<(ActuatorLive, Vec<(f64, f64)>)>,
    /// For a rig: its gait over the recent history, and each leg's stance bouts over the last
    /// 2 s.
    pub rig: Option<(RigReport, Vec<Vec<(f64, f64)>>)>,
    /// The flow controls.
    pub flows: Vec<FlowControl>,
    /// The scene file's text, its name, and a note about it.
    pub scene_text: String,
    /// The scene's name.
    pub scene_name: String,
    /// A note (the rod engine replaced by Rapier).
    pub note: Option<String>,
    /// The blow-up that stopped the run, if any.
    pub failed: Option<String>,
    /// The last reload's error (cleared by a good reload).
    pub reload_error: Option<String>,
    /// When the last good reload happened.
    pub reloaded: Option<Instant>,
    /// Scripted: the run reached `until` and this is its frame.
    pub done: bool,
    /// The recording, if one was asked for.
    pub recording: Option<Recording>,
    /// Simulated seconds between captured frames (`playback / fps`).
    pub capture_interval: f64,
    /// Playback speed of the scene's frames (`render.playback`).
    pub playback: f64,
    /// Simulated seconds stepped, and wall seconds spent running, in all.
    pub ran: (f64, f64),
}

/// Shared between the window and the simulation thread.
pub struct Shared {
    /// The window's side.
    pub controls: Mutex<Controls>,
    /// The simulation's side.
    pub published: Mutex<Published>,
    /// Wakes the simulation when a control changes while it waits.
    pub wake: Condvar,
}

impl Shared {
    /// Fresh shared state at time scale `scale`.
    pub fn new(scale: f64) -> Arc<Self> {
        Arc::new(Shared {
            controls: Mutex::new(Controls {
                scale,
                ..Default::default()
            }),
            published: Mutex::new(Published::default()),
            wake: Condvar::new(),
        })
    }
}

/// Runs the simulation until the window quits. `until`: scripted mode, stop at the step
/// nearest that time. `record_s`: length of a recording. `repaint` asks the window to redraw.
pub fn run(
    mut live: Live,
    shared: Arc<Shared>,
    until: Option<f64>,
    record_s: f64,
    repaint: &(dyn Fn() + Send + Sync),
) {
    let mut reload_error: Option<String> = None;
    let mut reloaded: Option<Instant> = None;
    let mut seq = 0u64;
    // The real-time target, and what was run, for the factor.
    let mut target = live.time();
    let mut last = Instant::now();
    let mut window: std::collections::VecDeque<(Instant, f64)> = Default::default();
    let mut stats_at: Option<Instant> = None;
    // The panel's numbers when recomputed, until published.
    let mut stats: Option<PanelNumbers> = None;
    let until_step = until.map(|t| (t / live.dt()).round() as usize);
    let mut recording: Option<(Recording, usize, usize)> = None; // (frames, next capture, last)
    let mut ran = (0.0, 0.0);
    let mut published_at: Option<Instant> = None;
    loop {
        // The window's requests.
        let (paused, scale, step_frames, reset, flows, reload, record, quit, follow) = {
            let mut c = shared.controls.lock().expect("controls");
            let out = (
                c.paused,
                c.scale,
                std::mem::take(&mut c.step_frames),
                std::mem::take(&mut c.reset),
                std::mem::take(&mut c.flows),
                std::mem::take(&mut c.reload),
                std::mem::take(&mut c.record),
                c.quit,
                c.follow.take(),
            );
            out
        };
        if quit {
            return;
        }
        let mut changed = false;
        if reset {
            live.reset();
            target = 0.0;
            changed = true;
        }
        if reload {
            // The terminal hears it too: the window's user may be looking at the editor.
            match live.reload() {
                Ok(()) => {
                    eprintln!("view: reloaded {}: restarted at t = 0", live.path.display());
                    reload_error = None;
                    reloaded = Some(Instant::now());
                    target = 0.0;
                }
                Err(e) => {
                    eprintln!("view: reload failed, still running the last good scene: {e}");
                    reload_error = Some(e.to_string());
                }
            }
            changed = true;
        }
        if let Some(f) = follow {
            live.follow = f;
            changed = true;
        }
        for (k, lpm) in flows {
            live.set_flow(k, lpm);
            changed = true;
        }
        let interval = live.scene.render.capture_interval();
        if record && recording.is_none() {
            let k = capture_step(&live, live.time(), interval);
            let end = ((live.time() + record_s) / live.dt()).round() as usize;
            recording = Some((Recording::default(), k, end));
        }
        let now = Instant::now();
        let wall = now.duration_since(last).as_secs_f64();
        last = now;
        let done = until_step.is_some_and(|k| live.steps() >= k);
        let running = !paused && !done && live.failed.is_none();

        if running {
            target += wall * scale;
            // Behind by more than MAX_LAG_S of wall time: slow down.
            target = target.min(live.time() + MAX_LAG_S * scale);
        } else if step_frames > 0 && live.failed.is_none() {
            target = live.time() + step_frames as f64 * interval;
        } else {
            target = live.time();
        }
        let mut goal = (target / live.dt()).round() as usize;
        if let Some(k) = until_step {
            goal = goal.min(k);
        }
        // Step toward the goal for at most one publication interval of wall time, capturing a
        // recording's frames at their steps.
        let t0 = Instant::now();
        let sim0 = live.time();
        let budget = Duration::from_secs_f64(STEP_BUDGET_S);
        while live.steps() < goal && t0.elapsed() < budget && live.failed.is_none() {
            live.step();
            if let Some((rec, next, end)) = recording.as_mut() {
                if live.steps() >= *next && live.steps() <= *end {
                    rec.frames.push(live.frame());
                    *next = capture_step(&live, live.time() + 0.5 * live.dt(), interval);
                }
                if live.steps() >= *end {
                    rec.done = true;
                }
            }
            changed = true;
        }
        super::timing::add_physics(t0.elapsed());
        if running {
            ran.0 += live.time() - sim0;
            ran.1 += t0.elapsed().as_secs_f64().max(wall.min(1.0));
            window.push_back((now, live.time()));
            while window
                .front()
                .is_some_and(|(t, _)| now.duration_since(*t).as_secs_f64() > 1.0)
            {
                window.pop_front();
            }
        } else {
            window.clear();
        }
        let rtf = match (window.front(), window.back()) {
            (Some(a), Some(b)) if b.0 > a.0 => (b.1 - a.1) / b.0.duration_since(a.0).as_secs_f64(),
            _ => 0.0,
        };
        if stats_at.is_none_or(|t| t.elapsed().as_secs_f64() > STATS_EVERY_S) || changed && paused {
            stats = Some(panel_numbers(&live));
            stats_at = Some(Instant::now());
        }
        let done = until_step.is_some_and(|k| live.steps() >= k);
        let due = published_at.is_none_or(|t| t.elapsed().as_secs_f64() >= PUBLISH_EVERY_S);
        let reached = live.steps() >= goal;
        let mut fresh = false;
        {
            let mut p = shared.published.lock().expect("published");
            let controlled = reset || reload || follow.is_some() || step_frames > 0;
            if (changed && (due || controlled || !running)) || p.frame.is_none() || done != p.done {
                published_at = Some(Instant::now());
                fresh = true;
                seq += 1;
                p.seq = seq;
                p.frame = Some(live.frame());
            }
            p.time = live.time();
            p.real_time_factor = rtf;
            if let Some((actuators, rig)) = stats.take() {
                p.actuators = actuators;
                p.rig = rig;
            }
            // What changes only with a control, a reload or a reset.
            if changed || p.scene_name.is_empty() {
                p.flows = live.flows.clone();
                p.scene_text = live.text.clone();
                p.scene_name = live.scene.name.clone();
                p.note = live.note.clone();
                p.capture_interval = interval;
                p.playback = live.scene.render.playback;
            }
            p.failed = live.failed.clone();
            p.reload_error = reload_error.clone();
            p.reloaded = reloaded;
            p.done = done;
            p.ran = ran;
            if let Some((rec, _, _)) = recording.as_mut() {
                let r = p.recording.get_or_insert_with(Recording::default);
                r.frames.append(&mut rec.frames);
                r.done = rec.done;
                if rec.done {
                    recording = None;
                }
            }
        }
        if fresh || !running {
            repaint();
        }
        if running && reached {
            // Ahead of real time: wait for it (briefly, to stay responsive to the controls).
            std::thread::sleep(Duration::from_millis(4));
        }
        if !running && step_frames == 0 && recording.is_none() {
            // Nothing to do until a control changes.
            let c = shared.controls.lock().expect("controls");
            let _ = shared
                .wake
                .wait_timeout(c, Duration::from_millis(50))
                .expect("controls");
        }
    }
}

/// The first capture step at or after time `t`: captures fall at multiples of `interval` from
/// t = 0, on the nearest step, as `run` captures them.
fn capture_step(live: &Live, t: f64, interval: f64) -> usize {
    let i = (t / interval - 1e-9).ceil().max(0.0);
    (i * interval / live.dt()).round() as usize
}

/// Per actuator its live numbers and its last 2 s of chord angle (t, degrees); for a rig, its
/// gait and each leg's last 2 s of stance bouts.
type PanelNumbers = (
    Vec<(ActuatorLive, Vec<(f64, f64)>)>,
    Option<(RigReport, Vec<Vec<(f64, f64)>>)>,
);

/// The panel's numbers now.
fn panel_numbers(live: &Live) -> PanelNumbers {
    let recent = live.recent();
    let now = live.time();
    let t = &recent.t;
    // At most ~400 points per chart.
    let first = t.partition_point(|&s| s < now - 2.0);
    let stride = ((t.len() - first) / 400).max(1);
    let actuators = live
        .actuators(&recent)
        .into_iter()
        .enumerate()
        .map(|(i, a)| {
            let pts = (first..t.len())
                .step_by(stride)
                .map(|k| (t[k], recent.theta[i][k].to_degrees()))
                .collect();
            (a, pts)
        })
        .collect();
    let rig = live.rig(&recent).map(|r| {
        let bouts = recent
            .contact
            .iter()
            .map(|c| crate::gait::stance::bouts(t, c, (now - 2.0, now), crate::gait::STANCE_GAP_S))
            .collect();
        (r, bouts)
    });
    (actuators, rig)
}
