//! The simulation thread of `jetflex view`: it owns the [`Live`] session, steps it toward a
//! real-time target on the scene's fixed time step, applies the window's controls between
//! steps, and publishes the frame and the panel's numbers. When stepping falls behind the
//! target by more than [`MAX_LAG_S`] of wall time, the target is pulled back: the run slows down
//! (the real-time factor shows it) rather than skip physics.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use glam::{Quat, Vec3};

use crate::frame::{Camera, Frame};
use crate::physics::{Grab, Pushed};
use crate::rig::RigReport;

use super::live::{ActuatorLive, FlowControl, Live};
use super::rewind::Rewind;
use super::sandbox::DropKind;

/// Wall time the simulation may fall behind real time (× scale) before it slows down (s).
pub const MAX_LAG_S: f64 = 0.1;
/// Wall time between published frames while running (s): 60 a second, a display's rate. The
/// window draws the newest whenever its drawing thread is free, so it is not held below what
/// the renderer can do.
const PUBLISH_EVERY_S: f64 = 1.0 / 60.0;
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
    /// Ctrl-drag: grab, pull or twist (the latest of each kind since the last look).
    pub grab: Vec<GrabInput>,
    /// The drag ended: let go.
    pub release: bool,
    /// Drop an object: what, its mass (g), and the ray under the cursor (origin, direction).
    pub drop: Option<(DropKind, f64, Vec3, Vec3)>,
    /// Delete a dropped object, by name.
    pub delete: Option<String>,
    /// Save the scene as it stands.
    pub save_as: bool,
    /// Go to a point of the rewind ring.
    pub seek: Option<Seek>,
    /// Scripted: step no further than this step until the script's event there is delivered.
    pub hold_at: Option<usize>,
    /// Physics overlays to turn on or off.
    pub overlays: Vec<crate::scene::Overlay>,
}

/// What a ctrl-drag asks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GrabInput {
    /// Grab the body under the ray (origin, direction); the camera looks along `forward`.
    Start {
        /// Ray origin (m).
        origin: Vec3,
        /// Ray direction.
        dir: Vec3,
        /// The camera's viewing direction: the pull's target moves in the plane through the
        /// grabbed point facing it.
        forward: Vec3,
        /// A twist (ctrl-right-drag) rather than a pull.
        twist: bool,
    },
    /// The cursor's ray now: the pull's target is where it meets the plane.
    Pull {
        /// Ray origin (m).
        origin: Vec3,
        /// Ray direction.
        dir: Vec3,
    },
    /// The turn from the grabbed orientation the twist aims at.
    Twist(Quat),
}

/// Where the timeline goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Seek {
    /// The held state nearest this time (s).
    To(f64),
    /// This many seconds back from what is shown.
    Back(f64),
    /// This many held states forward (negative: back).
    Frames(i32),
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
    /// The most steps the run has reached (the script's clock: a rewind does not turn it back).
    pub reached: usize,
    /// The time step (s).
    pub dt: f64,
    /// The body grabbed, and what the push applied in the last step.
    pub grabbed: Option<(String, Option<Pushed>)>,
    /// Objects dropped in this session.
    pub dropped: Vec<String>,
    /// The rewind ring: the oldest and newest times it holds (s), and its state count.
    pub timeline: Option<(f64, f64, usize)>,
    /// Scrubbing: the time of the state shown (the run is paused at [`Self::reached`]'s end).
    pub viewing: Option<f64>,
    /// Drawn centres of the bodies, objects and actuators (tip segment), by name (m).
    pub anchors: Vec<(String, Vec3)>,
    /// The last message for the window's status line, numbered.
    pub notice: (u64, String),
    /// Scripted: what ends the run with an error (the simulation blew up, `--trace` could
    /// not be written).
    pub error: Option<crate::error::Error>,
    /// The physics overlays on.
    pub overlays: Vec<crate::scene::Overlay>,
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
/// nearest that time. `record_s`: length of a recording. `trace`: scripted, where the session's
/// trace goes when it reaches `until`. `repaint` asks the window to redraw.
pub fn run(
    mut live: Live,
    shared: Arc<Shared>,
    until: Option<f64>,
    record_s: f64,
    trace: Option<std::path::PathBuf>,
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
    // When the next frame is due: on a fixed 60 Hz schedule (a publication waits for the loop
    // to come round, so timing each from the last one's instant drifted to 16.7 ms plus half
    // the wait below: 53 frames a second).
    let mut publish_at: Option<Instant> = None;
    // The rewind ring, the state shown while scrubbing, the body grabbed (with the plane
    // its pull's target moves in), the script's clock, the status line.
    let mut ring = Rewind::new(&live);
    ring.after_step(&live);
    let mut viewing: Option<usize> = None;
    let mut grabbed: Option<(Grab, Vec3)> = None;
    let mut reached = live.steps();
    let mut notice = (0u64, String::new());
    let mut traced = trace.is_none();
    let mut error = None;
    // Stepped or changed since the last published frame.
    let mut unpublished = false;
    let debug = std::env::var_os("JETFLEX_VIEW_DEBUG").is_some();
    let mut debug_at = Instant::now();
    let say = |notice: &mut (u64, String), m: String| {
        eprintln!("view: {m}");
        *notice = (notice.0 + 1, m);
    };
    loop {
        // The window's requests, taken under one lock.
        let (paused, scale, step_frames, reset, flows, reload, record, quit, follow);
        let (grabs, release, drop, delete, save_as, seek, hold_at, toggles);
        {
            let mut c = shared.controls.lock().expect("controls");
            seek = c.seek.take();
            if seek.is_some() {
                // Scrubbing pauses: space resumes from the state shown.
                c.paused = true;
            }
            (paused, scale, quit, hold_at) = (c.paused, c.scale, c.quit, c.hold_at);
            step_frames = std::mem::take(&mut c.step_frames);
            reset = std::mem::take(&mut c.reset);
            flows = std::mem::take(&mut c.flows);
            reload = std::mem::take(&mut c.reload);
            record = std::mem::take(&mut c.record);
            follow = c.follow.take();
            grabs = std::mem::take(&mut c.grab);
            release = std::mem::take(&mut c.release);
            drop = c.drop.take();
            delete = c.delete.take();
            save_as = std::mem::take(&mut c.save_as);
            toggles = std::mem::take(&mut c.overlays);
        }
        // Scripted: done at `until` once no script event holds the run there, or stopped by
        // a blow-up (which ends the run with its error rather than hold it for ever).
        let finished = |live: &Live| {
            let stopped = until.is_some() && live.failed.is_some();
            let at_end = until_step.is_some_and(|k| live.steps() >= k) && hold_at.is_none();
            (at_end || stopped, stopped)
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
        if reset || reload {
            ring = Rewind::new(&live);
            ring.after_step(&live);
            viewing = None;
            grabbed = None;
        }
        // The timeline: show a held state (or the run again).
        if let Some(seek) = seek {
            let shown = viewing
                .and_then(|i| ring.get(i))
                .map_or(live.time(), |s| s.time());
            let live_i = ring
                .nearest(live.time())
                .filter(|&i| ring.get(i).is_some_and(|s| s.time() == live.time()));
            let at = viewing.or(live_i);
            let i = match seek {
                Seek::To(t) => ring.nearest(t),
                Seek::Back(s) => ring.nearest(shown - s),
                Seek::Frames(n) => match at {
                    Some(i) => Some((i as i64 + n as i64).clamp(0, ring.len() as i64 - 1) as usize),
                    // Between held states: back goes to the newest one.
                    None if n < 0 => ring.len().checked_sub(1),
                    None => None,
                },
            };
            viewing = i.filter(|&i| Some(i) != live_i);
            changed = true;
        }
        // Anything but looking resumes from the state shown.
        let acts = !grabs.is_empty() || drop.is_some() || delete.is_some() || save_as;
        let resume = viewing.is_some() && (!paused || acts || !flows.is_empty());
        if let (true, Some(i)) = (resume, viewing) {
            if let Some(s) = ring.get(i) {
                live.restore(s);
                ring.cut_after(i);
                target = live.time();
                say(
                    &mut notice,
                    format!("resumed from t = {:.3} s", live.time()),
                );
            }
            viewing = None;
            grabbed = None;
            changed = true;
        }
        if let Some(f) = follow {
            live.follow = f;
            changed = true;
        }
        for o in toggles {
            live.toggle_overlay(o);
            changed = true;
        }
        for (k, lpm) in flows {
            live.set_flow(k, lpm);
            changed = true;
        }
        // The sandbox's hands.
        for g in grabs {
            match g {
                GrabInput::Start {
                    origin,
                    dir,
                    forward,
                    twist,
                } => match live.pick(origin, dir) {
                    Some(grab) => {
                        if twist {
                            live.twist(&grab, Quat::IDENTITY);
                        } else {
                            live.pull(&grab, grab.point);
                        }
                        say(
                            &mut notice,
                            format!(
                                "{} {} ({:.0} g with what it carries)",
                                if twist { "twisting" } else { "pulling" },
                                grab.label,
                                grab.mass * 1e3
                            ),
                        );
                        grabbed = Some((grab, forward.normalize_or_zero()));
                    }
                    None => say(&mut notice, "nothing to grab under the cursor".into()),
                },
                GrabInput::Pull { origin, dir } => {
                    if let Some((g, n)) = &grabbed {
                        let d = dir.dot(*n);
                        if d.abs() > 1e-6 {
                            let t = (g.point - origin).dot(*n) / d;
                            live.pull(g, origin + dir * t);
                        }
                    }
                }
                GrabInput::Twist(turn) => {
                    if let Some((g, _)) = &grabbed {
                        live.twist(g, turn);
                    }
                }
            }
            changed = true;
        }
        if release {
            if let Some((g, _)) = grabbed.take() {
                let m = match live.pushed() {
                    Some(p) if p.force != Vec3::ZERO => format!(
                        "let go of {}: its point at ({}) mm, the target at ({}) mm, {:.3} N",
                        g.label,
                        mm(p.at),
                        mm(p.target),
                        p.force.length()
                    ),
                    Some(p) => format!("let go of {}: {:.4} N·m", g.label, p.torque.length()),
                    None => format!("let go of {}", g.label),
                };
                say(&mut notice, m);
            }
            live.release();
            changed = true;
        }
        if let Some((kind, mass_g, origin, dir)) = drop {
            let m = match live.drop_at(kind, mass_g, origin, dir) {
                Ok(name) => format!("dropped {name} ({mass_g:.0} g) at t = {:.3} s", live.time()),
                Err(e) => format!("no drop: {e}"),
            };
            say(&mut notice, m);
            changed = true;
        }
        if let Some(name) = delete {
            let m = match live.delete(&name) {
                Ok(()) => format!("deleted {name}"),
                Err(e) => e,
            };
            say(&mut notice, m);
            changed = true;
        }
        if save_as {
            let m = match live.save_as() {
                Ok(p) => format!("saved the scene as {}", p.display()),
                Err(e) => format!("not saved: {e}"),
            };
            say(&mut notice, m);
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
        let (done, _) = finished(&live);
        let running = !paused && !done && live.failed.is_none();

        if running {
            target += wall * scale;
            // Behind by more than MAX_LAG_S of wall time: slow down.
            target = target.min(live.time() + MAX_LAG_S * scale);
        } else if step_frames > 0 && live.failed.is_none() && viewing.is_none() {
            target = live.time() + step_frames as f64 * interval;
        } else {
            target = live.time();
        }
        if step_frames > 0 && viewing.is_some() {
            // Paused on a held state: → shows the next one.
            let i = viewing.unwrap_or(0) + step_frames;
            viewing = (i < ring.len()).then_some(i);
            changed = true;
        }
        let mut goal = (target / live.dt()).round() as usize;
        if let Some(k) = until_step {
            goal = goal.min(k);
        }
        if let Some(k) = hold_at {
            goal = goal.min(k.max(live.steps()));
        }
        // Step toward the goal for at most one publication interval of wall time, capturing a
        // recording's frames at their steps.
        let t0 = Instant::now();
        let sim0 = live.time();
        let budget = Duration::from_secs_f64(STEP_BUDGET_S);
        while live.steps() < goal && t0.elapsed() < budget && live.failed.is_none() {
            live.step();
            ring.after_step(&live);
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
        reached = reached.max(live.steps());
        if debug && debug_at.elapsed().as_secs_f64() > 1.0 {
            debug_at = Instant::now();
            eprintln!(
                "stepper: step {} goal {goal} hold {hold_at:?} paused {paused} viewing {viewing:?} failed {:?}",
                live.steps(),
                live.failed
            );
        }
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
        let (done, stopped) = finished(&live);
        if stopped && error.is_none() {
            error = live.failure.take();
        }
        if done && !traced && !stopped {
            // Scripted --trace: the session's history, written before the window hears done.
            traced = true;
            if let Some(p) = &trace {
                if let Err(e) = crate::output::write_atomic(p, live.trace().to_csv().as_bytes()) {
                    error = Some(e);
                }
            }
        }
        let due = publish_at.is_none_or(|t| Instant::now() >= t);
        let reached_goal = live.steps() >= goal;
        let mut fresh = false;
        {
            let mut p = shared.published.lock().expect("published");
            let controlled = reset || reload || follow.is_some() || step_frames > 0;
            // Held for a script's event: the frame (and the anchors its places are found
            // from) must be the held step's.
            let held = hold_at.is_some_and(|k| live.steps() >= k);
            unpublished |= changed;
            if (unpublished && (due || controlled || !running || held))
                || p.frame.is_none()
                || done != p.done
            {
                unpublished = false;
                publish_at = Some(next_publication(publish_at, Instant::now()));
                fresh = true;
                seq += 1;
                p.seq = seq;
                p.frame = Some(match viewing.and_then(|i| ring.get(i)) {
                    Some(s) => live.frame_at(s),
                    None => live.frame(),
                });
                if hold_at.is_some() {
                    // Only a script finds places by name (`@NAME`).
                    p.anchors = live.anchors();
                }
            }
            let shown = viewing.and_then(|i| ring.get(i)).map(|s| s.time());
            p.time = shown.unwrap_or(live.time());
            p.viewing = shown;
            p.reached = reached;
            p.dt = live.dt();
            p.real_time_factor = rtf;
            p.grabbed = grabbed
                .as_ref()
                .map(|(g, _)| (g.label.clone(), live.pushed()));
            p.timeline = ring.span().map(|(a, b)| (a, b, ring.len()));
            p.notice = notice.clone();
            if error.is_some() {
                p.error = error.take();
            }
            if let Some((actuators, rig)) = stats.take() {
                p.actuators = actuators;
                p.rig = rig;
            }
            // What changes only with a control, a reload or a reset.
            if changed || p.scene_name.is_empty() {
                p.overlays = live.scene.render.overlays.clone();
                p.flows = live.flows.clone();
                p.scene_text = live.text.clone();
                p.scene_name = live.scene.name.clone();
                p.note = live.note.clone();
                p.capture_interval = interval;
                p.playback = live.scene.render.playback;
                p.dropped = live.dropped().to_vec();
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
        if running && reached_goal {
            // Ahead of real time: wait for it (briefly, to stay responsive to the controls),
            // and no later than the next publication.
            let next = publish_at.map_or(Duration::ZERO, |t| {
                t.saturating_duration_since(Instant::now())
            });
            std::thread::sleep(next.clamp(Duration::from_micros(500), Duration::from_millis(4)));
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

/// When the next publication is due after one made at `now`, the last due at `due`: one
/// interval after `due`; after `now` where this one came over an interval late (a pause, a slow
/// step), so that late frames are not made up in a burst; still `due` where this one came early
/// (a control's frame).
fn next_publication(due: Option<Instant>, now: Instant) -> Instant {
    let every = Duration::from_secs_f64(PUBLISH_EVERY_S);
    match due {
        Some(t) if now < t => t,
        Some(t) if now < t + every => t + every,
        _ => now + every,
    }
}

/// A point in millimetres, for messages.
fn mm(p: Vec3) -> String {
    format!("{:.2}, {:.2}, {:.2}", p.x * 1e3, p.y * 1e3, p.z * 1e3)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A loop that looks at the clock every 0.3–4.3 ms (stepping, then sleeping as the stepper
    /// does) publishes 60 frames a second on the schedule; timing each publication from the
    /// last one's instant gives about 1 / (16.7 ms + the mean wait) instead.
    #[test]
    fn publications_keep_60_a_second_whatever_the_loops_wait() {
        let t0 = Instant::now();
        let (mut scheduled, mut from_last) = (0usize, 0usize);
        let (mut due, mut last): (Option<Instant>, Option<Instant>) = (None, None);
        let every = Duration::from_secs_f64(PUBLISH_EVERY_S);
        // A fixed pseudo-random sequence of loop periods (no clock read, no sleep).
        let mut x: u32 = 12345;
        let mut now = t0;
        while now < t0 + Duration::from_secs(10) {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            now += Duration::from_micros(300 + u64::from(x >> 8) % 4000);
            if due.is_none_or(|t| now >= t) {
                scheduled += 1;
                due = Some(next_publication(due, now));
            }
            if last.is_none_or(|t| now - t >= every) {
                from_last += 1;
                last = Some(now);
            }
        }
        assert!((599..=601).contains(&scheduled), "{scheduled} in 10 s");
        assert!(from_last < 560, "the old way: {from_last} in 10 s");
        // Over an interval late (a pause): the next one interval after it, not a burst.
        let late = t0 + 5 * every;
        assert_eq!(next_publication(Some(t0), late), late + every);
        // Early (a control's frame): the scheduled one still comes.
        assert_eq!(next_publication(Some(t0 + every), t0), t0 + every);
    }
}
