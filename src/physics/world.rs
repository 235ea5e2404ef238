//! [`World`]: one Rapier world and the actuators and solids in it, stepped with the jet thrust
//! applied each tick. A scene is one world, or several when its parts cannot touch
//! ([`super::partition`]); [`super::Sim`] steps them side by side.

use std::path::PathBuf;

use glam::{DVec3, Vec3};
use rapier3d::prelude::*;

use super::chain::{ActuatorBody, Contacts, Mount, carrier_tag, leg_and_own_body};
use super::history::{ActuatorHistory, SolidHistory};
use super::partition::WorldSpec;
use crate::error::{Error, Result};
use crate::jet::JetSide;
use crate::scene::{Scene, SupplySpec};
use crate::terrain::Surface;

/// A bent actuator whose chord angle leaves ±(this) has blown up (rad): 170°.
const RUNAWAY_ANGLE: f64 = 170.0 * std::f64::consts::PI / 180.0;

/// Rapier's length scale (m). Its contact tolerances are tuned for metre-sized objects
/// (`length_unit` = 1); ours are centimetre-sized, so slop and corrective velocity scale down.
const LENGTH_UNIT: f32 = 0.01;
/// Gap within which Rapier makes speculative contacts (m). Its default (2 cm at metre scale) is
/// larger than the gaps between neighbouring actuators, and every pair inside it costs solver
/// constraints each step, so the step cost grew faster than the number of actuators. 1 mm is
/// still twice the distance a tip travels in one 0.5 ms step (the rigs' default) at 1 m/s, and
/// the distance at 1 ms (the chains' default, where actuators that can touch nothing have no
/// colliders at all).
pub(crate) const PREDICTION_DISTANCE: f32 = 0.001;
/// Largest speed Rapier lets a body reach (m/s): its default; the divergence check catches runaways.
const MAX_LINEAR_VELOCITY: f32 = 400.0;

/// A solid whose speed exceeds this has blown up (m/s).
const RUNAWAY_SPEED: f64 = 100.0;

/// The contacts' regularisation a scene's worlds step with: `[against fixed bodies and the
/// ground, between moving bodies]`. The scene's `contact_*` fields set both; without them,
/// Rapier's own defaults.
pub fn contact_softness(sim: &crate::scene::SimParams) -> [SpringCoefficients<f32>; 2] {
    match sim.contact {
        Some(c) => [SpringCoefficients::new(c.frequency_hz as f32, c.damping_ratio as f32); 2],
        None => {
            let d = IntegrationParameters::default();
            [d.static_contact_softness, d.contact_softness]
        }
    }
}

/// Drops the contacts between a mounted actuator's segments and its own body: a leg starts on
/// the body's surface and is held there by its clamp, not by contact. Everything else collides,
/// legs of one body with each other too. Only bodies and mounted segments ask for this hook.
pub(crate) struct RigFilter;

impl PhysicsHooks for RigFilter {
    fn filter_contact_pair(&self, ctx: &PairFilterContext) -> Option<SolverFlags> {
        let a = ctx.colliders[ctx.collider1].user_data;
        let b = ctx.colliders[ctx.collider2].user_data;
        (!leg_and_own_body(a, b)).then_some(SolverFlags::COMPUTE_RIGID_IMPULSES)
    }
}

/// A free rigid body or loose object in the world.
#[derive(Clone, Debug)]
pub struct SolidBody {
    /// The scene's description.
    pub spec: crate::scene::SolidSpec,
    /// Its body; `None` for an object that has not appeared yet (`spawn_at_s`).
    pub(crate) handle: Option<RigidBodyHandle>,
}

impl SolidBody {
    /// The step that inserts it, for an object that appears later.
    pub(crate) fn spawn_step(&self, dt: f64) -> Option<u64> {
        self.spec.spawn_at.map(|t| (t / dt).round() as u64)
    }
}

/// Where a solid is at one instant (plain data).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolidState {
    /// Centre of mass (m).
    pub position: DVec3,
    /// Orientation.
    pub rotation: glam::DQuat,
    /// Linear velocity (m/s).
    pub velocity: DVec3,
}

/// What one actuator is doing at one instant (plain data).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorState {
    /// Chord angle θ (rad).
    pub chord_angle: f64,
    /// The jet's side for the coming step.
    pub side: JetSide,
    /// Tip position (m).
    pub tip: DVec3,
}

/// A scheduled supply's members in one world: (local actuator index, share).
type Schedule = (SupplySpec, Vec<(usize, f64)>);

/// One Rapier world with its share of the scene.
pub(crate) struct World {
    world: PhysicsWorld,
    pub(crate) actuators: Vec<ActuatorBody>,
    pub(crate) solids: Vec<SolidBody>,
    schedules: Vec<Schedule>,
    scene_path: PathBuf,
    dt: f64,
    /// Steps done.
    steps: u64,
    /// Simulated time (s): steps · dt.
    pub(crate) time: f64,
    air_density: f64,
    /// Record tip contacts (the scene is a rig).
    contacts: bool,
    /// What this world recorded so far, when recording: per actuator, per solid.
    pub(crate) history: Option<(Vec<ActuatorHistory>, Vec<SolidHistory>)>,
    /// The contact hooks: legs against their own body, ratchet feet.
    hooks: super::feet::RigHooks,
    /// Local index of the actuator whose divergence stopped this world (0 for a solid's: a
    /// scene with solids is one world).
    pub(crate) failed: Option<usize>,
    /// The colliders of the ground and its terrain (the slab first), if this world has them.
    ground: Vec<ColliderHandle>,
    /// It holds the scene's solids (then it is the scene's only world, with colliders): objects
    /// can be dropped into it.
    pub(crate) has_solids: bool,
    /// The sandbox's push on one body (`jetflex view`'s ctrl-drag), applied every step.
    pub(crate) push: Option<super::push::Push>,
    /// The force and torque the push applied in the last step (N, N·m), and the world point
    /// the force acted at.
    pub(crate) pushed: Option<super::push::Pushed>,
    /// A world of lone chains (no colliders, fixed bases): each chain stepped in its own
    /// reduced coordinates ([`super::planar`]) instead of by Rapier; `None` otherwise.
    planar: Option<Vec<super::planar::PlanarChain>>,
}

impl World {
    /// Builds the world of `part` of a validated scene, actuators bent to their initial angles.
    pub(crate) fn new(scene: &Scene, part: &WorldSpec) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = scene.sim.gravity.as_vec3();
        world.integration_parameters.dt = scene.sim.dt as f32;
        world.integration_parameters.num_solver_iterations = scene.sim.solver_iterations;
        world.integration_parameters.num_internal_pgs_iterations = scene.sim.pgs_iterations;
        let ip = &mut world.integration_parameters;
        ip.length_unit = LENGTH_UNIT;
        ip.normalized_prediction_distance = PREDICTION_DISTANCE / LENGTH_UNIT;
        ip.normalized_max_linear_velocity = MAX_LINEAR_VELOCITY / LENGTH_UNIT;
        [ip.static_contact_softness, ip.contact_softness] = contact_softness(&scene.sim);
        if !part.colliders {
            // Nothing to collide with: no continuous collision detection (Rapier would still
            // check every body for fast motion each step).
            ip.max_ccd_substeps = 0;
        }
        let mut ground = Vec::new();
        if let (Some(g), true) = (scene.ground, part.ground) {
            // A 100 m slab whose top face is the ground plane.
            let slab = if g.slope == 0.0 {
                RigidBodyBuilder::fixed().translation(Vec3::new(0.0, g.y as f32 - 0.5, 0.0))
            } else {
                let (centre, rotation) = g.plane().slab_pose();
                RigidBodyBuilder::fixed()
                    .pose(Pose::from_parts(centre.as_vec3(), rotation.as_quat()))
            };
            let slab = world.insert_body(slab);
            let h = crate::terrain::GroundPlane::slab_shape().half_extents;
            ground.push(
                world.insert_collider(
                    ColliderBuilder::cuboid(h.x, h.y, h.z)
                        .friction(g.friction as f32)
                        .friction_combine_rule(CoefficientCombineRule::Min)
                        .restitution(g.restitution as f32),
                    Some(slab),
                ),
            );
        }
        if part.ground {
            // The terrain on it: fixed, with the ground's friction or an obstacle's own.
            for piece in &scene.terrain {
                let (friction, restitution) = match (piece.surface, scene.ground) {
                    (
                        Surface::Obstacle {
                            friction,
                            restitution,
                        },
                        _,
                    ) => (friction, restitution),
                    (Surface::Ground, Some(g)) => (g.friction, g.restitution),
                    (Surface::Ground, None) => continue,
                };
                let body = world.insert_body(RigidBodyBuilder::fixed().pose(Pose::from_parts(
                    piece.position.as_vec3(),
                    piece.rotation.as_quat(),
                )));
                ground.push(
                    world.insert_collider(
                        ColliderBuilder::new(piece.parry_shape())
                            .friction(friction as f32)
                            .friction_combine_rule(CoefficientCombineRule::Min)
                            .restitution(restitution as f32),
                        Some(body),
                    ),
                );
            }
        }
        let solids: Vec<SolidBody> = if part.solids {
            scene
                .solids
                .iter()
                .enumerate()
                .map(|(i, spec)| match spec.spawn_at {
                    None => SolidBody::insert(&mut world, i, spec),
                    // Inserted by the step at its time.
                    Some(_) => SolidBody {
                        spec: spec.clone(),
                        handle: None,
                    },
                })
                .collect()
        } else {
            Vec::new()
        };
        let actuators: Vec<ActuatorBody> = part
            .actuators
            .iter()
            .map(|&i| {
                let spec = &scene.actuators[i];
                let mount = match spec.mount {
                    None => Mount::World,
                    Some(s) => Mount::Body {
                        handle: solids[s].handle.expect("a body is there from the start"),
                        solid: s,
                    },
                };
                ActuatorBody::insert(
                    &mut world,
                    spec,
                    scene.sim.air_density,
                    scene.sim.dt,
                    scene.sim.solver_iterations,
                    mount,
                    match (part.colliders, scene.is_rig()) {
                        (false, _) => Contacts::None,
                        (true, false) => Contacts::Actuators,
                        (true, true) => Contacts::Rig,
                    },
                )
            })
            .collect();
        let schedules = scene
            .supplies
            .iter()
            .filter(|s| s.is_scheduled())
            .filter_map(|s| {
                let members: Vec<(usize, f64)> = s
                    .members
                    .iter()
                    .filter_map(|&(i, share)| {
                        part.actuators
                            .iter()
                            .position(|&j| j == i)
                            .map(|k| (k, share))
                    })
                    .collect();
                (!members.is_empty()).then(|| (s.clone(), members))
            })
            .collect();
        let hooks = super::feet::RigHooks::for_actuators(&mut world, &actuators, &solids);
        let lone = !part.colliders
            && !part.solids
            && actuators.iter().all(|a| world.bodies[a.root].is_fixed())
            && scene.sim.chain_solver == crate::scene::ChainSolver::Planar;
        let planar = lone.then(|| {
            actuators
                .iter()
                .map(|a| super::planar::PlanarChain::new(a, &world.bodies))
                .collect()
        });
        let mut w = Self {
            planar,
            hooks,
            failed: None,
            ground,
            world,
            actuators,
            solids,
            schedules,
            scene_path: scene.path.clone(),
            dt: scene.sim.dt,
            steps: 0,
            time: 0.0,
            air_density: scene.sim.air_density,
            contacts: scene.is_rig(),
            history: None,
            has_solids: part.solids,
            push: None,
            pushed: None,
        };
        // Make each switch consistent with the initial state.
        for a in &mut w.actuators {
            let (tip, _, _) = a.tip(&w.world.bodies);
            let theta = a.chord_angle(&w.world.bodies, tip);
            a.jet.update(theta);
        }
        w
    }

    /// The bodies, to set a state the scene format has no field for (tests: an initial
    /// velocity, a body turned kinematic).
    #[cfg(test)]
    pub(crate) fn bodies_mut(&mut self) -> &mut RigidBodySet {
        &mut self.world.bodies
    }

    pub(crate) fn bodies(&self) -> &RigidBodySet {
        &self.world.bodies
    }

    /// The Rapier world, to read (contacts, colliders) for the overlays.
    /// Actuator `k`'s chain put at rest at joint angles `q` ([`ActuatorBody::set_joint_angles`]).
    pub(super) fn set_joint_angles(
        &mut self,
        k: usize,
        q: &[f64],
    ) -> std::result::Result<(), String> {
        let (actuators, world) = (&self.actuators, &mut self.world);
        actuators[k].set_joint_angles(world, q)
    }

    pub(super) fn physics(&self) -> &PhysicsWorld {
        &self.world
    }

    /// The colliders of the ground and its terrain (the slab first); empty without a ground.
    pub(super) fn ground_colliders(&self) -> &[ColliderHandle] {
        &self.ground
    }

    /// Rapier's step settings as this world was built with them.
    #[cfg(test)]
    pub(crate) fn integration_parameters(&self) -> &IntegrationParameters {
        &self.world.integration_parameters
    }

    /// The state of local actuator `i` now.
    pub(crate) fn state(&self, i: usize) -> ActuatorState {
        let a = &self.actuators[i];
        let (tip, _, _) = a.tip(&self.world.bodies);
        ActuatorState {
            chord_angle: a.chord_angle(&self.world.bodies, tip),
            side: a.jet.switch.side(),
            tip: tip.as_dvec3(),
        }
    }

    /// Whether local actuator `i`'s tip segment pressed on anything in the last step: a contact
    /// pair of the tip carried a normal impulse. Always false without colliders.
    pub(crate) fn tip_contact(&self, i: usize) -> bool {
        self.actuators[i].tip_collider.is_some_and(|c| {
            self.world
                .narrow_phase
                .contact_pairs_with(c)
                .any(|p| p.total_impulse().length() > 0.0)
        })
    }

    /// For each solid of this world: whether it, or a segment of an actuator mounted on it,
    /// pressed on the ground in the last step (a contact pair with the ground carried a normal
    /// impulse). All false without a ground.
    pub(crate) fn grounded(&self) -> Vec<bool> {
        let mut out = vec![false; self.solids.len()];
        for &g in &self.ground {
            for p in self.world.narrow_phase.contact_pairs_with(g) {
                if p.total_impulse().length() <= 0.0 {
                    continue;
                }
                let other = if p.collider1 == g {
                    p.collider2
                } else {
                    p.collider1
                };
                if let Some(s) = super::chain::carrier_of(self.world.colliders[other].user_data)
                    && let Some(o) = out.get_mut(s)
                {
                    *o = true;
                }
            }
        }
        out
    }

    /// Whether solid `s` is in the world or appears at the coming step (an object dropped now
    /// is drawn where it appears); false for one that appears later.
    pub(crate) fn solid_shown(&self, s: usize) -> bool {
        let b = &self.solids[s];
        b.handle.is_some() || b.spawn_step(self.dt).is_some_and(|k| k <= self.steps)
    }

    pub(crate) fn solid_state(&self, s: usize) -> SolidState {
        self.solids[s].state(&self.world.bodies)
    }

    /// Starts recording, the current state as the first sample; room for `capacity` samples.
    pub(crate) fn record(&mut self, capacity: usize) {
        self.history = Some((
            (0..self.actuators.len())
                .map(|_| ActuatorHistory::with_capacity(capacity, self.contacts))
                .collect(),
            (0..self.solids.len())
                .map(|_| SolidHistory::with_capacity(capacity))
                .collect(),
        ));
        self.push_history();
    }

    fn push_history(&mut self) {
        let Some((mut acts, mut sols)) = self.history.take() else {
            return;
        };
        for (i, h) in acts.iter_mut().enumerate() {
            let s = self.state(i);
            h.chord_angle.push(s.chord_angle);
            h.side.push(s.side.sign() as i8);
            h.tip.push(s.tip);
            if self.contacts {
                h.contact.push(self.tip_contact(i));
            }
        }
        let grounded = if sols.is_empty() {
            Vec::new()
        } else {
            self.grounded()
        };
        for (s, h) in sols.iter_mut().enumerate() {
            let st = self.solid_state(s);
            h.position.push(st.position);
            h.rotation.push(st.rotation);
            h.grounded.push(grounded[s]);
        }
        self.history = Some((acts, sols));
    }

    /// A copy of this world's state, without its recorded history or a push: Rapier's sets
    /// (its pipelines are workspace only, made afresh) and jetflex's own.
    pub(crate) fn snapshot(&self) -> World {
        let w = &self.world;
        let world = PhysicsWorld {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
            ccd_solver: w.ccd_solver.clone(),
            ..PhysicsWorld::new()
        };
        World {
            world,
            actuators: self.actuators.clone(),
            solids: self.solids.clone(),
            schedules: self.schedules.clone(),
            scene_path: self.scene_path.clone(),
            dt: self.dt,
            steps: self.steps,
            time: self.time,
            air_density: self.air_density,
            contacts: self.contacts,
            history: None,
            hooks: self.hooks.clone(),
            failed: self.failed,
            ground: self.ground.clone(),
            has_solids: self.has_solids,
            push: None,
            pushed: None,
            planar: self.planar.clone(),
        }
    }

    /// Goes back to `snap` (a [`Self::snapshot`] of this world): its state, and the recorded
    /// history cut back to its step. A solid removed since comes back with its path before
    /// it; one dropped since goes.
    pub(crate) fn restore(&mut self, snap: &World) {
        let history = self.history.take();
        let back = self.steps.saturating_sub(snap.steps) as usize;
        let old_names: Vec<String> = self.solids.iter().map(|s| s.spec.name.clone()).collect();
        *self = snap.snapshot();
        self.history = history.map(|(mut acts, mut sols)| {
            let keep = acts
                .first()
                .map(|h| h.chord_angle.len())
                .or_else(|| sols.first().map(|h| h.position.len()))
                .unwrap_or(0)
                .saturating_sub(back);
            for h in &mut acts {
                h.chord_angle.truncate(keep);
                h.side.truncate(keep);
                h.tip.truncate(keep);
                h.contact.truncate(keep);
            }
            let mut out = Vec::with_capacity(self.solids.len());
            for s in &self.solids {
                let h = match old_names.iter().position(|n| *n == s.spec.name) {
                    Some(k) => std::mem::take(&mut sols[k]),
                    None => SolidHistory::default(),
                };
                out.push(h);
            }
            for h in &mut out {
                h.position.truncate(keep);
                h.rotation.truncate(keep);
                h.grounded.truncate(keep);
            }
            // A solid with no history here (removed after its path was cut): where it
            // appears, at every sample (its recorded path is gone with the removal).
            for (s, h) in self.solids.iter().zip(&mut out) {
                let spec = &s.spec;
                h.position.resize(keep, spec.position);
                h.rotation.resize(keep, spec.rotation);
                h.grounded.resize(keep, false);
            }
            (acts, out)
        });
    }

    /// Distance along `ray` to the nearest collider of this world (the ground and terrain
    /// included), within `max` (m).
    pub(crate) fn cast_ray(&self, ray: &Ray, max: f32) -> Option<f32> {
        self.world
            .cast_ray(ray, max, true, QueryFilter::default())
            .map(|(_, t)| t)
    }

    /// Removes a body and its colliders.
    pub(crate) fn remove_body(&mut self, h: RigidBodyHandle) {
        self.world.remove_body(h);
    }

    /// Tags the colliders of solid `k`'s body `h` with its index (after a removal).
    pub(crate) fn retag(&mut self, h: RigidBodyHandle, k: usize) {
        let colliders: Vec<ColliderHandle> = self.world.bodies[h].colliders().to_vec();
        for c in colliders {
            self.world.colliders[c].user_data = carrier_tag(k, false);
        }
    }

    /// Advances `steps` time steps (see [`Self::step`]), stopping at the first failure.
    pub(crate) fn advance(&mut self, steps: usize) -> Result<()> {
        for _ in 0..steps {
            self.step()?;
            self.push_history();
        }
        Ok(())
    }

    /// Sets the flow through local actuator `k` to `q` (m³/s) from the next step on, through
    /// the path a scheduled supply takes ([`crate::jet::Jet::set_flow`]: thrust, Ψ(q), the stall
    /// band; the jet's side is kept). `hold` names a supply whose schedule, if any, stops
    /// driving its members: the flow set here is what they keep.
    pub(crate) fn set_flow(&mut self, k: usize, q: f64, hold: Option<&str>) {
        if let Some(name) = hold {
            self.schedules.retain(|(s, _)| s.name != name);
        }
        let a = &mut self.actuators[k];
        a.jet
            .set_flow(&a.spec.params, self.air_density, q, a.spec.stall_band);
    }

    /// Advances one time step: applies each jet's thrust at its tip (perpendicular to the tip
    /// segment, in the bending plane, signed by the switch), steps the world, then feeds each
    /// switch the new chord angle. Fails if the state stops being finite or runs away.
    fn step(&mut self) -> Result<()> {
        // Objects whose time has come appear, before anything else of this step.
        for i in 0..self.solids.len() {
            let s = &self.solids[i];
            if s.handle.is_none() && s.spawn_step(self.dt).is_some_and(|k| k <= self.steps) {
                let spec = s.spec.clone();
                self.solids[i] = SolidBody::insert(&mut self.world, i, &spec);
            }
        }
        // Supplies that follow a schedule: this step's flow through each manifold branch.
        for (s, members) in &self.schedules {
            let q = s.flow_at(self.time);
            for &(i, share) in members {
                let a = &mut self.actuators[i];
                a.jet.set_flow(
                    &a.spec.params,
                    self.air_density,
                    q * share,
                    a.spec.stall_band,
                );
            }
        }
        for a in &self.actuators {
            let (tip, _, lateral) = a.tip(&self.world.bodies);
            let mut force = lateral * a.jet.step_thrust() as f32; // 0 when stalled
            if a.tip_load != glam::Vec3::ZERO {
                force += a.tip_load;
            }
            let rb = &mut self.world.bodies[*a.segments.last().expect("at least one segment")];
            // Rapier keeps user forces until reset: clear both, then apply this step's thrust.
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force_at_point(force, tip, true);
        }
        // The sandbox's push, after the thrust (which resets its segment's forces first).
        self.pushed = self.push.and_then(|p| p.apply(&mut self.world.bodies));
        match self.planar.as_mut() {
            Some(chains) => {
                // Rapier's substeps, as Rapier would take them (the queued forces held).
                let g = self.world.gravity.as_dvec3();
                let substeps = self
                    .world
                    .integration_parameters
                    .num_solver_iterations
                    .max(1);
                let h = self.dt / substeps as f64;
                for c in chains {
                    for _ in 0..substeps {
                        c.step(&mut self.world.bodies, h, g);
                    }
                }
            }
            None => self.world.step_with_events(&self.hooks, &()),
        }
        if let Some(p) = self.push {
            // A user force lasts one step: the next step applies the push anew.
            if let Some(rb) = self.world.bodies.get_mut(p.body()) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        self.steps += 1;
        self.time = self.steps as f64 * self.dt;
        for s in self.solids.iter().filter(|s| s.handle.is_some()) {
            let st = s.state(&self.world.bodies);
            if !(st.position.is_finite() && st.velocity.is_finite())
                || st.velocity.length() > RUNAWAY_SPEED
            {
                self.failed = Some(0);
                return Err(Error::Diverged {
                    scene: self.scene_path.clone(),
                    time: self.time,
                    what: format!(
                        "{} `{}`: speed {:.1} m/s",
                        s.spec.role.table(),
                        s.spec.name,
                        st.velocity.length()
                    ),
                });
            }
        }
        for (i, a) in self.actuators.iter_mut().enumerate() {
            let (tip, _, _) = a.tip(&self.world.bodies);
            let theta = a.chord_angle(&self.world.bodies, tip);
            if !tip.is_finite() || !theta.is_finite() || theta.abs() > RUNAWAY_ANGLE {
                self.failed = Some(i);
                return Err(Error::Diverged {
                    scene: self.scene_path.clone(),
                    time: self.time,
                    what: format!(
                        "actuator `{}`: chord angle {:.1}°",
                        a.spec.name,
                        theta.to_degrees()
                    ),
                });
            }
            a.jet.update(theta);
        }
        Ok(())
    }
}

impl SolidBody {
    pub(crate) fn insert(
        world: &mut PhysicsWorld,
        index: usize,
        spec: &crate::scene::SolidSpec,
    ) -> Self {
        use crate::scene::{Role, Shape};
        let handle = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(
                    spec.position.as_vec3(),
                    spec.rotation.as_quat(),
                ))
                .can_sleep(false),
        );
        let builder = match spec.shape {
            Shape::Box { half_extents: h } => {
                ColliderBuilder::cuboid(h.x as f32, h.y as f32, h.z as f32)
            }
            Shape::Capsule {
                radius,
                half_length,
            } => ColliderBuilder::capsule_x(half_length as f32, radius as f32),
            Shape::Sphere { radius } => ColliderBuilder::ball(radius as f32),
        };
        world.insert_collider(
            builder
                .mass(spec.mass as f32)
                .friction(spec.friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(spec.restitution as f32)
                .user_data(carrier_tag(index, false))
                .active_hooks(match spec.role {
                    Role::Body => ActiveHooks::FILTER_CONTACT_PAIRS,
                    Role::Object => ActiveHooks::empty(),
                }),
            Some(handle),
        );
        Self {
            spec: spec.clone(),
            handle: Some(handle),
        }
    }

    fn state(&self, bodies: &RigidBodySet) -> SolidState {
        let Some(h) = self.handle else {
            // Not there yet: where it will appear, at rest.
            return SolidState {
                position: self.spec.position,
                rotation: self.spec.rotation,
                velocity: DVec3::ZERO,
            };
        };
        let rb = &bodies[h];
        let p = rb.position();
        SolidState {
            position: rb.center_of_mass().as_dvec3(),
            rotation: p.rotation.as_dquat(),
            velocity: rb.linvel().as_dvec3(),
        }
    }
}
