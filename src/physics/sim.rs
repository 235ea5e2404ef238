//! [`Sim`]: all simulation state in one struct: the scene's Rapier worlds (one, or one per group
//! of parts that can touch each other, the lone chains that can touch nothing packed into one
//! world per thread, see [`super::partition`]), stepped side by side on rayon's thread pool. Each
//! world steps and records on its own, and a chain's steps do not depend on the chains sharing
//! its world, so the result is the same whatever the number of threads.

use rapier3d::prelude::*;
use rayon::prelude::*;

use super::chain::ActuatorBody;
use super::history::History;
use super::partition::{pack, partition};
use super::world::{ActuatorState, SolidBody, SolidState, World};
use crate::error::Result;
use crate::scene::Scene;

/// The simulation: the Rapier worlds and the actuators in them.
pub struct Sim {
    pub(crate) worlds: Vec<World>,
    /// Where each of the scene's actuators lives: (world, index in it).
    actuator_at: Vec<(usize, usize)>,
    dt: f64,
    plane_y: Option<f64>,
    /// The scene's ground and terrain, drawn into frames (built on the first frame).
    terrain_src: (
        Option<crate::scene::GroundSpec>,
        Vec<crate::terrain::TerrainPiece>,
    ),
    terrain: std::sync::OnceLock<Option<std::sync::Arc<crate::frame::TerrainView>>>,
    /// The scene's supplies' names, in order (to lift a schedule a live flow replaces).
    supplies: Vec<String>,
    /// Each actuator's supply and share, in scene order.
    feeds: Vec<Option<crate::scene::Feed>>,
    /// Length of an overlay's force arrow per newton (m/N).
    overlay_scale: f64,
}

impl Sim {
    /// Builds the worlds for a validated scene, actuators bent to their initial angles: the
    /// groups that can touch, the lone chains packed into as many worlds as rayon has threads.
    pub fn new(scene: &Scene) -> Self {
        let parts = pack(partition(scene), scene, rayon::current_num_threads());
        let mut actuator_at = vec![(0, 0); scene.actuators.len()];
        for (w, p) in parts.iter().enumerate() {
            for (k, &i) in p.actuators.iter().enumerate() {
                actuator_at[i] = (w, k);
            }
        }
        let worlds = parts.iter().map(|p| World::new(scene, p)).collect();
        Self {
            worlds,
            actuator_at,
            dt: scene.sim.dt,
            plane_y: scene.render.plane_y,
            terrain_src: (scene.ground, scene.terrain.clone()),
            terrain: std::sync::OnceLock::new(),
            supplies: scene.supplies.iter().map(|s| s.name.clone()).collect(),
            feeds: scene.actuators.iter().map(|a| a.feed).collect(),
            overlay_scale: scene.render.overlay_m_per_newton,
        }
    }

    /// A simulation in the state of `snap` (a snapshot of this one), to look at: what it
    /// draws and where its bodies are; it records nothing.
    pub fn peek(&self, snap: &super::Snapshot) -> Sim {
        Sim {
            worlds: snap.worlds().iter().map(World::snapshot).collect(),
            actuator_at: self.actuator_at.clone(),
            dt: self.dt,
            plane_y: self.plane_y,
            terrain_src: self.terrain_src.clone(),
            terrain: self.terrain.clone(),
            supplies: self.supplies.clone(),
            feeds: self.feeds.clone(),
            overlay_scale: self.overlay_scale,
        }
    }

    /// Length of the overlays' force arrows per newton (m/N): the scene's
    /// `render.overlay_mm_per_newton` / 1000 (see [`Self::marks`]).
    pub fn overlay_scale(&self) -> f64 {
        self.overlay_scale
    }

    /// Sets the length of the overlays' force arrows per newton (m/N, > 0).
    pub fn set_overlay_scale(&mut self, m_per_newton: f64) {
        self.overlay_scale = m_per_newton;
    }

    /// Number of separate Rapier worlds the scene was split into (the lone chains that can touch
    /// nothing packed into one per thread).
    pub fn world_count(&self) -> usize {
        self.worlds.len()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.worlds[0].time
    }

    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The actuators, in scene order.
    pub fn actuators(&self) -> impl ExactSizeIterator<Item = &ActuatorBody> + '_ {
        self.actuator_at
            .iter()
            .map(|&(w, k)| &self.worlds[w].actuators[k])
    }

    /// The actuators in scene order, each with the bodies of its world.
    pub(crate) fn actuators_in_worlds(
        &self,
    ) -> impl Iterator<Item = (&ActuatorBody, &RigidBodySet)> + '_ {
        self.actuator_at.iter().map(|&(w, k)| {
            let world = &self.worlds[w];
            (&world.actuators[k], world.bodies())
        })
    }

    /// The free bodies and objects (bodies first, in scene order), with the bodies of their world
    /// (a scene with solids is a single world).
    pub(crate) fn solids_in_world(&self) -> impl Iterator<Item = (&SolidBody, &RigidBodySet)> + '_ {
        self.worlds
            .iter()
            .flat_map(|w| w.solids.iter().map(move |s| (s, w.bodies())))
    }

    /// Flow through actuator `i` now (m³/s).
    pub fn flow(&self, i: usize) -> f64 {
        let (w, k) = self.actuator_at[i];
        self.worlds[w].actuators[k].jet.flow
    }

    /// Ψ of actuator `i`'s switch now (rad): Ψ(q) at its current flow.
    pub fn psi(&self, i: usize) -> f64 {
        let (w, k) = self.actuator_at[i];
        self.worlds[w].actuators[k].jet.switch.psi()
    }

    /// Sets the total flow of supply `s` (an index into the scene's supplies) to `q` (m³/s)
    /// from the next step on: each member gets its share through the path a scheduled supply
    /// takes (thrust, Ψ(q), the stall band), and a schedule the supply had stops. The live
    /// control of `jetflex view`.
    pub fn set_supply_flow(&mut self, s: usize, q: f64) {
        let Some(name) = self.supplies.get(s).cloned() else {
            return;
        };
        for i in 0..self.actuator_at.len() {
            if let Some(feed) = self.feeds[i].filter(|f| f.supply == s) {
                let (w, k) = self.actuator_at[i];
                self.worlds[w].set_flow(k, q * feed.share, Some(&name));
            }
        }
    }

    /// Sets the flow through actuator `i`, one without a supply, to `q` (m³/s) from the next
    /// step on (see [`Self::set_supply_flow`]).
    pub fn set_actuator_flow(&mut self, i: usize, q: f64) {
        let (w, k) = self.actuator_at[i];
        self.worlds[w].set_flow(k, q, None);
    }

    /// Puts a constant force `force` (N, world frame) on actuator `i`'s tip from the next step
    /// on, besides its jet: a dead load, as a test of the chain against the elastica applies.
    /// Zero removes it.
    pub fn set_tip_load(&mut self, i: usize, force: glam::DVec3) {
        let (w, k) = self.actuator_at[i];
        self.worlds[w].actuators[k].tip_load = force.as_vec3();
    }

    /// Puts actuator `i`'s chain at rest in the pose of relative joint angles `q` (rad, base to
    /// tip; 0 is straight), e.g. a mode shape. `Err` for the wrong number of angles, or for a
    /// rig's leg, whose tip segment is not a coordinate of the chain's multibody.
    pub fn set_joint_angles(&mut self, i: usize, q: &[f64]) -> std::result::Result<(), String> {
        let (w, k) = self.actuator_at[i];
        self.worlds[w].set_joint_angles(k, q)
    }

    /// Height of the scene's reference plane (m), if any.
    pub fn plane_y(&self) -> Option<f64> {
        self.plane_y
    }

    /// The scene's terrain as drawn (shared by every frame).
    pub fn terrain_view(&self) -> Option<std::sync::Arc<crate::frame::TerrainView>> {
        self.terrain
            .get_or_init(|| {
                crate::frame::terrain::view_of(self.terrain_src.0.as_ref(), &self.terrain_src.1)
            })
            .clone()
    }

    /// The state of every actuator now.
    pub fn states(&self) -> Vec<ActuatorState> {
        self.actuator_at
            .iter()
            .map(|&(w, k)| self.worlds[w].state(k))
            .collect()
    }

    /// The free bodies and objects, bodies first, in scene order.
    pub fn solids(&self) -> impl Iterator<Item = &SolidBody> + '_ {
        self.solids_in_world().map(|(s, _)| s)
    }

    /// The state of every solid now.
    pub fn solid_states(&self) -> Vec<SolidState> {
        self.worlds
            .iter()
            .flat_map(|w| (0..w.solids.len()).map(move |s| w.solid_state(s)))
            .collect()
    }

    /// For each solid: whether it, or a segment of an actuator mounted on it, pressed on the
    /// ground in the last step (a contact pair with the ground carried a normal impulse). All
    /// false without a ground.
    pub fn grounded(&self) -> Vec<bool> {
        self.worlds.iter().flat_map(|w| w.grounded()).collect()
    }

    /// For each actuator: whether its tip segment pressed on anything (the ground, a body, an
    /// object, another actuator) in the last step, i.e. a contact pair of the tip carried a
    /// normal impulse.
    pub fn tip_contacts(&self) -> Vec<bool> {
        self.actuator_at
            .iter()
            .map(|&(w, k)| self.worlds[w].tip_contact(k))
            .collect()
    }

    /// Segment poses of actuator `i`: (centre, rotation) in the world.
    pub(crate) fn segment_poses(
        &self,
        i: usize,
    ) -> impl Iterator<Item = (glam::Vec3, glam::Quat)> + '_ {
        let (w, k) = self.actuator_at[i];
        let world = &self.worlds[w];
        world.actuators[k].segments.iter().map(move |h| {
            let p = world.bodies()[*h].position();
            (p.translation, p.rotation)
        })
    }

    /// Starts recording every step into a [`History`] (taken with [`Self::take_history`]), the
    /// current state as its first sample, with room for `capacity` samples.
    pub fn record(&mut self, capacity: usize) {
        for w in &mut self.worlds {
            w.record(capacity);
        }
    }

    /// The first solid's (bodies first) recorded centre at every step so far, while recording;
    /// empty without solids (a scene with solids is a single world).
    pub fn first_solid_path(&self) -> &[glam::DVec3] {
        self.worlds[0]
            .history
            .as_ref()
            .and_then(|(_, solids)| solids.first())
            .map_or(&[], |h| h.position.as_slice())
    }

    /// What was recorded since [`Self::record`], in scene order; recording stops.
    pub fn take_history(&mut self) -> History {
        let per_world: Vec<_> = self
            .worlds
            .iter_mut()
            .map(|w| w.history.take().unwrap_or_default())
            .collect();
        self.in_scene_order(per_world, 0)
    }

    /// A copy of the samples recorded from sample `from` on (sample k is at k·dt), in scene
    /// order; recording goes on. For a live view's recent history.
    pub fn recorded_since(&self, from: usize) -> History {
        let per_world = self
            .worlds
            .iter()
            .map(|w| match &w.history {
                Some((a, s)) => (
                    a.iter().map(|h| h.since(from)).collect(),
                    s.iter().map(|h| h.since(from)).collect(),
                ),
                None => Default::default(),
            })
            .collect();
        self.in_scene_order(per_world, from)
    }

    /// Each world's recorded parts, whose first sample is sample `first`, as one history in
    /// scene order.
    fn in_scene_order(
        &self,
        mut per_world: Vec<(
            Vec<super::history::ActuatorHistory>,
            Vec<super::history::SolidHistory>,
        )>,
        first: usize,
    ) -> History {
        let n = self.actuator_at.len();
        let samples = per_world
            .first()
            .and_then(|(a, _)| a.first())
            .map_or(0, |h| h.chord_angle.len());
        let mut actuators = vec![Default::default(); n];
        for (i, &(w, k)) in self.actuator_at.iter().enumerate() {
            actuators[i] = std::mem::take(&mut per_world[w].0[k]);
        }
        let solids = per_world.into_iter().flat_map(|(_, s)| s).collect();
        History {
            t: (first..first + samples)
                .map(|k| self.dt * k as f64)
                .collect(),
            actuators,
            solids,
        }
    }

    /// Advances one time step (see [`Self::advance`]).
    pub fn step(&mut self) -> Result<()> {
        self.advance(1)
    }

    /// Advances `steps` time steps: in every world, each jet's thrust is applied at its tip
    /// (perpendicular to the tip segment, in the bending plane, signed by the switch), the world
    /// steps, then each switch is fed the new chord angle. The worlds advance in parallel. Fails
    /// if the state stops being finite or runs away, with the earliest such failure of all
    /// worlds; the simulation must not be stepped after a failure.
    pub fn advance(&mut self, steps: usize) -> Result<()> {
        if let [w] = self.worlds.as_mut_slice() {
            return w.advance(steps);
        }
        let results: Vec<Result<()>> = self
            .worlds
            .par_iter_mut()
            .map(|w| w.advance(steps))
            .collect();
        // The earliest failure, then the lowest actuator's (in scene order): the same whatever
        // shared a world and whatever ran where.
        let scene_index = |w: usize, k: usize| {
            self.actuator_at
                .iter()
                .position(|&at| at == (w, k))
                .unwrap_or(0)
        };
        let keys: Vec<(f64, usize)> = self
            .worlds
            .iter()
            .enumerate()
            .map(|(i, w)| (w.time, w.failed.map_or(usize::MAX, |k| scene_index(i, k))))
            .collect();
        results
            .into_iter()
            .zip(keys)
            .filter_map(|(r, k)| r.err().map(|e| (k, e)))
            .min_by(|a, b| a.0.0.total_cmp(&b.0.0).then(a.0.1.cmp(&b.0.1)))
            .map_or(Ok(()), |(_, e)| Err(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;
    use rapier3d::prelude::Pose;

    /// The regularised clamp joint holds each leg where it was mounted. Over 5 s of walker4
    /// (legs released from 40° bends, then shaking a 60 g body at 8.3 Hz) the clamp stays within
    /// 10 µm of its mount throughout (3.0 µm measured); it turns by up to 0.5° in the violent
    /// first 0.5 s (0.14° measured) and stays bounded after. Since issue 26 (stiff contact,
    /// 0.05 skids) walker4's four legs run in phase and the turn after 0.5 s reads 0, below
    /// f32's `angle_between` resolution (about 0.04°); the 1.2° bound is from the gait before,
    /// whose rear left leg ran out of phase and turned its clamp 0.94°, reached by 2 s and not
    /// exceeded in the 3 s after. At 3 kHz (on that gait) the turn grew without bound.
    #[test]
    fn clamps_stay_on_their_mounts() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/walker4.toml");
        let scene = Scene::load(&path, &Overrides::default()).unwrap();
        let mut sim = Sim::new(&scene);
        assert_eq!(sim.worlds.len(), 1, "a rig with a body is one world");
        let body = sim.worlds[0].solids[0].handle.unwrap();
        let local: Vec<Pose> = sim.worlds[0]
            .actuators
            .iter()
            .map(|a| {
                let bodies = sim.worlds[0].bodies();
                bodies[body].position().inv_mul(&a.mount_pose(bodies))
            })
            .collect();
        let (mut worst_m, mut start_rad, mut late_rad) = (0.0f32, 0.0f32, 0.0f32);
        for _ in 0..10000 {
            sim.step().unwrap();
            let w = &sim.worlds[0];
            for (a, l) in w.actuators.iter().zip(&local) {
                let want = *w.bodies()[body].position() * *l;
                let got = a.mount_pose(w.bodies());
                worst_m = worst_m.max((want.translation - got.translation).length());
                let turn = want.rotation.angle_between(got.rotation);
                if sim.time() < 0.5 {
                    start_rad = start_rad.max(turn);
                } else {
                    late_rad = late_rad.max(turn);
                }
            }
        }
        assert!(worst_m < 1e-5, "clamp off its mount by {worst_m} m");
        assert!(
            start_rad < 0.5f32.to_radians(),
            "clamp turned {start_rad} rad"
        );
        assert!(
            late_rad < 1.2f32.to_radians(),
            "clamp turned {late_rad} rad"
        );
    }
}
