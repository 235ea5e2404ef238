//! The live session behind `jetflex view`: one scene's [`Sim`], stepped on a fixed time step
//! toward a target time, the frame `run` would capture at the current step, the live flow
//! controls, and the recent history the panel draws (chord angles, contacts, the solids' paths).
//! It knows nothing of windows: the window thread reads what it publishes.

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::actuator::{lpm_to_m3s, m3s_to_lpm};
use crate::analysis::{Oscillation, Signal, analyse};
use crate::error::{Error, READ_SCENE, Result};
use crate::frame::{Camera, Frame};
use crate::physics::Sim;
use crate::rig::RigReport;
use crate::run::Trace;
use crate::scene::{Engine, Overrides, Scene, SetField};

/// Seconds of recent history kept for the charts, the live frequencies and the gait.
pub const RECENT_S: f64 = 4.0;

/// What one flow slider drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlowTarget {
    /// A supply (index into the scene's supplies): its members get their shares.
    Supply(usize),
    /// An actuator without a supply.
    Actuator(usize),
}

/// One live flow control.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowControl {
    /// What the slider is labelled with (the supply's or actuator's name).
    pub label: String,
    /// What it drives.
    pub target: FlowTarget,
    /// The flow now (L/min).
    pub lpm: f64,
    /// The scene's flow at t = 0 (L/min).
    pub nominal_lpm: f64,
}

impl FlowControl {
    /// The slider's range (L/min): 0 to twice the scene's flow, at least 100.
    pub fn max_lpm(&self) -> f64 {
        (2.0 * self.nominal_lpm).max(100.0)
    }
}

/// One actuator's live numbers.
#[derive(Clone, Debug)]
pub struct ActuatorLive {
    /// Name.
    pub name: String,
    /// Ψ now (degrees).
    pub psi_deg: f64,
    /// Flow now (L/min).
    pub flow_lpm: f64,
    /// Frequency, amplitude and sustained over the recent history (its first second dropped).
    pub oscillation: Oscillation,
}

/// The live session.
pub struct Live {
    /// The scene file.
    pub path: PathBuf,
    /// The `--set` overrides, applied again on every reload.
    pub sets: Vec<SetField>,
    /// The scene, validated (always the Rapier engine: the rod has no live mode).
    pub scene: Scene,
    /// The scene file's text as last loaded (for the panel).
    pub text: String,
    /// A note for the panel (the rod engine replaced by Rapier).
    pub note: Option<String>,
    pub(super) sim: Sim,
    /// The scene as a file now: its text with the `--set` overrides written in and the
    /// objects dropped so far (see [`super::sandbox`]).
    pub(super) doc: String,
    /// Names of the objects dropped in this session.
    pub(super) dropped: Vec<String>,
    /// The overlays were toggled: a saved scene writes `render.overlays`.
    pub(super) overlays_changed: bool,
    /// The error that stopped the simulation (a blow-up), if any: the view shows it and holds.
    pub failed: Option<String>,
    /// The same error, for a scripted run to exit with.
    pub(super) failure: Option<Error>,
    start_centre: Option<Vec3>,
    /// The flow sliders: one per supply, then one per actuator without a supply.
    pub flows: Vec<FlowControl>,
    /// The camera follows the rig (starts as the scene's `render.camera.follow`; F toggles it).
    pub follow: bool,
}

impl Live {
    /// Loads the scene at `path` with `sets` and starts it at t = 0.
    pub fn load(path: &Path, sets: &[SetField]) -> Result<Self> {
        let (scene, text) = load_scene(path, sets)?;
        Self::start(path, sets, scene, text)
    }

    fn start(path: &Path, sets: &[SetField], scene: Scene, text: String) -> Result<Self> {
        let doc = if sets.is_empty() {
            text.clone()
        } else {
            crate::scene::apply_sets(path, &text, sets)?.0
        };
        let (scene, note) = match scene.sim.engine {
            Engine::Rapier => (scene, None),
            Engine::Rod => {
                let s = scene
                    .with_overrides(&Overrides {
                        engine: Some(Engine::Rapier),
                        ..Default::default()
                    })
                    .unwrap_or(scene);
                (
                    s,
                    Some("the rod engine has no live mode: this is the Rapier chain".to_string()),
                )
            }
        };
        let flows = flow_controls(&scene);
        let scene_follow = scene.render.follow;
        let mut sim = Sim::new(&scene);
        // The trail and the panel's recent history both read what the simulation records.
        sim.record(1024);
        let start_centre = Some(crate::run::rig_centre(&sim.frame()));
        Ok(Live {
            path: path.to_path_buf(),
            sets: sets.to_vec(),
            scene,
            text,
            note,
            sim,
            doc,
            dropped: Vec::new(),
            overlays_changed: false,
            failed: None,
            failure: None,
            start_centre,
            flows,
            follow: scene_follow,
        })
    }

    /// Simulated time now (s).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.scene.sim.dt
    }

    /// Steps done.
    pub fn steps(&self) -> usize {
        (self.sim.time() / self.scene.sim.dt).round() as usize
    }

    /// Advances one step. After a failure the simulation holds (and this does nothing).
    pub fn step(&mut self) {
        if self.failed.is_some() {
            return;
        }
        if let Err(e) = self.sim.step() {
            self.failed = Some(e.to_string());
            self.failure = Some(e);
        }
    }

    /// Steps until step `k` (the step nearest a time t is `(t / dt).round()`, as `run`
    /// captures frames), or until `keep_going` says stop; true once there.
    pub fn step_to(&mut self, k: usize, keep_going: &mut dyn FnMut() -> bool) -> bool {
        while self.steps() < k {
            if self.failed.is_some() || !keep_going() {
                return false;
            }
            self.step();
        }
        true
    }

    /// The frame `run` would capture at this step, as it draws it (overlay, follow, trail),
    /// and the camera it draws it with. The overlay gives the flows now.
    pub fn frame(&self) -> (Frame, Camera) {
        self.frame_of(&self.sim, self.sim.first_solid_path())
    }

    /// [`Self::frame`] of `sim` (this session's, or one peeking at a snapshot of it), the
    /// first solid's recorded path `path` giving the trail. A pull is drawn as a line from the
    /// grabbed point to its target, a twist as an arrow along its torque.
    pub(super) fn frame_of(&self, sim: &Sim, path: &[glam::DVec3]) -> (Frame, Camera) {
        let mut f = sim.frame();
        f.trail = crate::run::trail(&self.scene, path, f.time as f64);
        f.marks = sim.marks(&self.scene.render.overlays);
        if let Some(p) = sim.pushed() {
            use crate::frame::Mark;
            const PULL: [u8; 3] = [230, 150, 0];
            if p.force != Vec3::ZERO || p.at != p.target {
                f.marks.push(Mark::Line {
                    from: p.at,
                    to: p.target,
                    color: PULL,
                    arrow: false,
                });
                f.marks.push(Mark::Dot {
                    at: p.target,
                    color: PULL,
                });
            } else if p.torque != Vec3::ZERO {
                f.marks.push(Mark::Line {
                    from: p.at,
                    to: p.at + p.torque.normalize() * 0.03,
                    color: PULL,
                    arrow: true,
                });
            }
        }
        let (mut f, camera) = crate::run::as_drawn(&self.scene, self.start_centre, &f);
        // F turns following on or off against the scene's choice.
        let camera = match (self.follow, self.start_centre) {
            (follow, _) if follow == self.scene.render.follow => camera,
            (true, Some(c0)) => {
                crate::run::follow(&self.scene.render.camera, crate::run::rig_centre(&f) - c0)
            }
            _ => self.scene.render.camera,
        };
        if self.scene.render.overlay {
            let flows: Vec<f64> = (0..self.scene.actuators.len())
                .map(|i| m3s_to_lpm(sim.flow(i)))
                .collect();
            f.overlay = crate::run::overlay_text(&flows, f.time, self.scene.render.playback);
        }
        (f, camera)
    }

    /// Moves flow slider `control` to `lpm` (L/min): the jet reacts from the next step on,
    /// through the path a scheduled supply takes (thrust, Ψ, the stall band).
    pub fn set_flow(&mut self, control: usize, lpm: f64) {
        let Some(c) = self.flows.get_mut(control) else {
            return;
        };
        let lpm = lpm.clamp(0.0, c.max_lpm());
        c.lpm = lpm;
        match c.target {
            FlowTarget::Supply(s) => self.sim.set_supply_flow(s, lpm_to_m3s(lpm)),
            FlowTarget::Actuator(i) => self.sim.set_actuator_flow(i, lpm_to_m3s(lpm)),
        }
    }

    /// Starts the scene again at t = 0 (flows back to the scene's, the dropped objects gone).
    pub fn reset(&mut self) {
        let (mut scene, text) = (self.scene.clone(), self.text.clone());
        scene.solids.retain(|s| !self.dropped.contains(&s.name));
        let (note, follow) = (self.note.take(), self.follow);
        // The scene loaded before, so it starts again.
        if let Ok(l) = Self::start(&self.path.clone(), &self.sets.clone(), scene, text) {
            *self = l;
        }
        self.note = note;
        self.follow = follow;
    }

    /// The moving body under the ray from `origin` along `dir`, if any.
    pub fn pick(&self, origin: Vec3, dir: Vec3) -> Option<crate::physics::Grab> {
        self.sim.pick(origin, dir, 1000.0)
    }

    /// Pulls `grab`'s point toward `target` from the next step on ([`Sim::pull`]).
    pub fn pull(&mut self, grab: &crate::physics::Grab, target: Vec3) {
        self.sim.pull(grab, target);
    }

    /// Turns `grab`'s body by `turn` from where it was grabbed ([`Sim::twist`]).
    pub fn twist(&mut self, grab: &crate::physics::Grab, turn: glam::Quat) {
        self.sim.twist(grab, turn);
    }

    /// Turns physics overlay `o` on or off (the scene's `render.overlays` of this session; a
    /// saved scene keeps them).
    pub fn toggle_overlay(&mut self, o: crate::scene::Overlay) {
        let v = &mut self.scene.render.overlays;
        match v.iter().position(|x| *x == o) {
            Some(i) => {
                v.remove(i);
            }
            None => v.push(o),
        }
        self.overlays_changed = true;
    }

    /// Lets go of a pull or twist.
    pub fn release(&mut self) {
        self.sim.release();
    }

    /// What the pull or twist applied in the last step.
    pub fn pushed(&self) -> Option<crate::physics::Pushed> {
        self.sim.pushed()
    }

    /// Where the bodies, objects and actuators (their tip segment) are, by name (m).
    pub fn anchors(&self) -> Vec<(String, Vec3)> {
        let mut out: Vec<(String, Vec3)> = self
            .scene
            .solids
            .iter()
            .zip(self.sim.solid_states())
            .map(|(s, st)| (s.name.clone(), st.position.as_vec3()))
            .collect();
        for (i, a) in self.scene.actuators.iter().enumerate() {
            let segs: Vec<(Vec3, glam::Quat)> = self.sim.segment_poses(i).collect();
            if let Some(m) = segs.last() {
                out.push((a.name.clone(), m.0));
            }
        }
        out
    }

    /// The session's recorded history from t = 0, as `run`'s trace (`trace.csv`).
    pub fn trace(&self) -> Trace {
        Trace::from_history(&self.scene, self.sim.recorded_since(0))
    }

    /// Reads the scene file again: a valid scene restarts the run (t = 0); an invalid one is
    /// returned as the error and the current run goes on untouched.
    pub fn reload(&mut self) -> Result<()> {
        let (scene, text) = load_scene(&self.path, &self.sets)?;
        let follow = self.follow;
        *self = Self::start(&self.path.clone(), &self.sets.clone(), scene, text)?;
        self.follow = follow;
        Ok(())
    }

    /// Ψ of actuator `i` now (rad).
    pub fn psi(&self, i: usize) -> f64 {
        self.sim.psi(i)
    }

    /// Chord angle of actuator `i` now (rad).
    pub fn chord_angle(&self, i: usize) -> f64 {
        self.sim.states()[i].chord_angle
    }

    /// The last [`RECENT_S`] seconds as a trace (copied from what the simulation records).
    pub fn recent(&self) -> Trace {
        let from = self
            .steps()
            .saturating_sub((RECENT_S / self.scene.sim.dt).round() as usize);
        Trace::from_history(&self.scene, self.sim.recorded_since(from))
    }

    /// Each actuator's live numbers over `recent` ([`Self::recent`]), its first second dropped.
    pub fn actuators(&self, recent: &Trace) -> Vec<ActuatorLive> {
        let from = recent.t.first().map_or(0.0, |t0| t0 + 1.0);
        self.scene
            .actuators
            .iter()
            .enumerate()
            .map(|(i, a)| ActuatorLive {
                name: a.name.clone(),
                psi_deg: self.sim.psi(i).to_degrees(),
                flow_lpm: m3s_to_lpm(self.sim.flow(i)),
                oscillation: analyse(
                    Signal {
                        t: &recent.t,
                        y: &recent.theta[i],
                    },
                    from,
                ),
            })
            .collect()
    }

    /// For a rig, its gait over `recent` (`summary.json`'s `rig`, over its second half).
    pub fn rig(&self, recent: &Trace) -> Option<RigReport> {
        (self.scene.is_rig() && recent.t.len() > 2).then(|| crate::rig::report(&self.scene, recent))
    }
}

/// The scene at `path` with `sets`, and its text.
fn load_scene(path: &Path, sets: &[SetField]) -> Result<(Scene, String)> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        action: READ_SCENE,
        source,
    })?;
    let scene = Scene::parse_with_sets(path, &text, &Overrides::default(), sets)?;
    Ok((scene, text))
}

/// One slider per supply, then one per actuator that no supply feeds.
fn flow_controls(scene: &Scene) -> Vec<FlowControl> {
    let mut out: Vec<FlowControl> = scene
        .supplies
        .iter()
        .enumerate()
        .map(|(s, sup)| {
            let q = sup.flow_at(0.0);
            FlowControl {
                label: sup.name.clone(),
                target: FlowTarget::Supply(s),
                lpm: m3s_to_lpm(q),
                nominal_lpm: m3s_to_lpm(q),
            }
        })
        .collect();
    for (i, a) in scene.actuators.iter().enumerate() {
        if a.feed.is_none() {
            out.push(FlowControl {
                label: a.name.clone(),
                target: FlowTarget::Actuator(i),
                lpm: m3s_to_lpm(a.flow),
                nominal_lpm: m3s_to_lpm(a.flow),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model_d(dir: &Path, flow: f64) -> PathBuf {
        let src = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/model_d.toml"),
        )
        .expect("the bundled scene")
        .replace("flow_lpm = 60.0", &format!("flow_lpm = {flow:?}"));
        let p = dir.join("model_d.toml");
        std::fs::write(&p, src).expect("write the scene");
        p
    }

    #[test]
    fn a_slider_moves_the_frequency_and_psi_as_set_would() {
        // Model D at 60 L/min, the slider moved to 30 L/min at t = 2 s: over 6–10 s it runs as
        // the scene with `--set actuator[0].flow_lpm=30` does (docs/src/view.md's 60 → 30 L/min
        // frequency change), and Ψ is Ψ(30 L/min) exactly.
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = model_d(dir.path(), 60.0);
        let mut live = Live::load(&path, &[]).expect("the scene");
        assert_eq!(live.flows.len(), 1);
        assert_eq!(live.flows[0].nominal_lpm, 60.0);
        let at = |t: f64, live: &Live| (t / live.dt()).round() as usize;
        assert!(live.step_to(at(2.0, &live), &mut || true));
        live.set_flow(0, 30.0);
        let mut theta = Vec::new();
        let mut t = Vec::new();
        while live.time() < 10.0 - 1e-9 {
            live.step();
            t.push(live.time());
            theta.push(live.chord_angle(0));
        }
        let moved = analyse(Signal { t: &t, y: &theta }, 6.0);
        let set = Scene::load_with_sets(
            &path,
            &Overrides::default(),
            &[SetField::parse("actuator[0].flow_lpm=30").expect("a set")],
        )
        .expect("the scene with --set");
        let want = crate::run::simulate(&set, false, &mut |_, _| {}).expect("a run");
        let (f, f_set) = (
            moved.frequency_hz.expect("a frequency"),
            want.oscillations[0].frequency_hz.expect("a frequency"),
        );
        let at60 = crate::run::simulate(
            &Scene::load(&path, &Overrides::default()).expect("the scene"),
            false,
            &mut |_, _| {},
        )
        .expect("a run")
        .oscillations[0]
            .frequency_hz
            .expect("a frequency");
        assert!(
            (f - f_set).abs() < 0.005 * f_set,
            "slider {f} Hz, --set {f_set} Hz"
        );
        assert!(
            (f - at60).abs() > 0.05 * at60,
            "{f} Hz against 60 L/min's {at60} Hz: no change"
        );
        let psi_set = set.actuators[0]
            .params
            .hysteresis
            .psi(set.actuators[0].flow);
        assert_eq!(live.psi(0), psi_set);
        assert_eq!(live.actuators(&live.recent())[0].flow_lpm, 30.0);
    }

    #[test]
    fn the_saved_scene_holds_the_sliders_and_runs_as_the_session_did() {
        // Model D's slider moved to 40 L/min at t = 0: the saved scene's flow is 40, and a
        // fresh simulation of it steps to the session's chord angles exactly.
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = model_d(dir.path(), 60.0);
        let mut live = Live::load(&path, &[]).expect("the scene");
        live.set_flow(0, 40.0);
        assert!(live.step_to(600, &mut || true));
        let saved = live.save_as().expect("saved");
        assert_eq!(saved, dir.path().join("model_d_saved_001.toml"));
        let text = std::fs::read_to_string(&saved).expect("the saved scene");
        assert!(text.contains("flow_lpm = 40.0"), "{text}");
        let scene = Scene::load(&saved, &Overrides::default()).expect("it loads");
        let mut sim = Sim::new(&scene);
        sim.record(16);
        sim.advance(600).expect("it runs");
        let fresh = Trace::from_history(&scene, sim.take_history());
        assert_eq!(fresh.theta, live.trace().theta);
        assert_eq!(
            live.save_as().expect("saved again"),
            dir.path().join("model_d_saved_002.toml")
        );
    }

    #[test]
    fn a_bad_reload_keeps_the_run_and_a_good_one_restarts_it() {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = model_d(dir.path(), 60.0);
        let mut live = Live::load(&path, &[]).expect("the scene");
        live.step_to(200, &mut || true);
        let good = std::fs::read_to_string(&path).expect("the scene");
        std::fs::write(&path, good.replace("flow_lpm = 60.0", "flow_lpm = -1.0")).expect("write");
        let e = live.reload().expect_err("a bad scene");
        let line = e.to_string();
        let n = good
            .lines()
            .position(|l| l.starts_with("flow_lpm"))
            .expect("a flow")
            + 1;
        assert!(
            line.contains(&format!("model_d.toml:{n}:1")) && line.contains("flow_lpm"),
            "{line}"
        );
        assert_eq!(live.steps(), 200, "the run goes on where it was");
        live.step();
        assert_eq!(live.steps(), 201);
        std::fs::write(&path, good.replace("flow_lpm = 60.0", "flow_lpm = 30.0")).expect("write");
        live.reload().expect("a good scene");
        assert_eq!(live.steps(), 0, "a good reload restarts");
        assert_eq!(live.flows[0].nominal_lpm, 30.0);
    }
}
