//! [`Sim`]: all simulation state in one struct, stepped with the jet thrust applied each tick.

use glam::{DVec3, Vec3};
use rapier3d::prelude::*;

use super::chain::{ActuatorBody, Mount, carrier_tag, leg_and_own_body};
use crate::error::{Error, Result};
use crate::jet::JetSide;
use crate::scene::Scene;

/// A bent actuator whose chord angle leaves ±(this) has blown up (rad): 170°.
const RUNAWAY_ANGLE: f64 = 170.0 * std::f64::consts::PI / 180.0;

/// Rapier's length scale (m). Its contact tolerances are tuned for metre-sized objects
/// (`length_unit` = 1); ours are centimetre-sized, so slop and corrective velocity scale down.
const LENGTH_UNIT: f32 = 0.01;
/// Gap within which Rapier makes speculative contacts (m). Its default (2 cm at metre scale) is
/// larger than the gaps between neighbouring actuators, and every pair inside it costs solver
/// constraints each step, so the step cost grew faster than the number of actuators. 1 mm is
/// still twice the distance a tip travels in one 0.5 ms step at 1 m/s.
const PREDICTION_DISTANCE: f32 = 0.001;
/// Largest speed Rapier lets a body reach (m/s): its default; the divergence check catches runaways.
const MAX_LINEAR_VELOCITY: f32 = 400.0;

/// A solid whose speed exceeds this has blown up (m/s).
const RUNAWAY_SPEED: f64 = 100.0;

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
#[derive(Debug)]
pub struct SolidBody {
    /// The scene's description.
    pub spec: crate::scene::SolidSpec,
    pub(crate) handle: RigidBodyHandle,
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

/// The simulation: the Rapier world and the actuators in it.
pub struct Sim {
    world: PhysicsWorld,
    actuators: Vec<ActuatorBody>,
    solids: Vec<SolidBody>,
    scene_path: std::path::PathBuf,
    dt: f64,
    time: f64,
    plane_y: Option<f64>,
    air_density: f64,
    supplies: Vec<crate::scene::SupplySpec>,
    hooks: super::feet::RigHooks,
    ground: Option<ColliderHandle>,
}

impl Sim {
    /// Builds the world for a validated scene, actuators bent to their initial angles.
    pub fn new(scene: &Scene) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = scene.sim.gravity.as_vec3();
        world.integration_parameters.dt = scene.sim.dt as f32;
        world.integration_parameters.num_solver_iterations = scene.sim.solver_iterations;
        let ip = &mut world.integration_parameters;
        ip.length_unit = LENGTH_UNIT;
        ip.normalized_prediction_distance = PREDICTION_DISTANCE / LENGTH_UNIT;
        ip.normalized_max_linear_velocity = MAX_LINEAR_VELOCITY / LENGTH_UNIT;
        let mut ground_collider = None;
        if let Some(g) = scene.ground {
            // A 100 m slab whose top face is the ground plane.
            let ground = world.insert_body(RigidBodyBuilder::fixed().translation(Vec3::new(
                0.0,
                g.y as f32 - 0.5,
                0.0,
            )));
            ground_collider = Some(
                world.insert_collider(
                    ColliderBuilder::cuboid(50.0, 0.5, 50.0)
                        .friction(g.friction as f32)
                        .friction_combine_rule(CoefficientCombineRule::Min)
                        .restitution(g.restitution as f32),
                    Some(ground),
                ),
            );
        }
        let solids: Vec<SolidBody> = scene
            .solids
            .iter()
            .enumerate()
            .map(|(i, spec)| SolidBody::insert(&mut world, i, spec))
            .collect();
        let actuators: Vec<ActuatorBody> = scene
            .actuators
            .iter()
            .map(|spec| {
                let mount = match spec.mount {
                    None => Mount::World,
                    Some(s) => Mount::Body {
                        handle: solids[s].handle,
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
                )
            })
            .collect();
        let hooks = super::feet::RigHooks::for_actuators(&mut world, &actuators, &solids);
        let mut sim = Self {
            world,
            actuators,
            solids,
            scene_path: scene.path.clone(),
            dt: scene.sim.dt,
            time: 0.0,
            plane_y: scene.render.plane_y,
            air_density: scene.sim.air_density,
            supplies: scene.supplies.clone(),
            hooks,
            ground: ground_collider,
        };
        // Make each switch consistent with the initial state.
        for i in 0..sim.actuators.len() {
            let (tip, _, _) = sim.actuators[i].tip(&sim.world.bodies);
            let theta = sim.actuators[i].chord_angle(&sim.world.bodies, tip);
            sim.actuators[i].jet.update(theta);
        }
        sim
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The actuators, in scene order.
    pub fn actuators(&self) -> &[ActuatorBody] {
        &self.actuators
    }

    /// Flow through actuator `i` now (m³/s).
    pub fn flow(&self, i: usize) -> f64 {
        self.actuators[i].jet.flow
    }

    /// Height of the scene's reference plane (m), if any.
    pub fn plane_y(&self) -> Option<f64> {
        self.plane_y
    }

    pub(crate) fn bodies(&self) -> &RigidBodySet {
        &self.world.bodies
    }

    /// The state of every actuator now.
    pub fn states(&self) -> Vec<ActuatorState> {
        self.actuators
            .iter()
            .map(|a| {
                let (tip, _, _) = a.tip(&self.world.bodies);
                ActuatorState {
                    chord_angle: a.chord_angle(&self.world.bodies, tip),
                    side: a.jet.switch.side(),
                    tip: tip.as_dvec3(),
                }
            })
            .collect()
    }

    /// Advances one time step: applies each jet's thrust at its tip (perpendicular to the tip
    /// segment, in the bending plane, signed by the switch), steps the world, then feeds each
    /// switch the new chord angle. Fails if the state stops being finite or runs away.
    pub fn step(&mut self) -> Result<()> {
        // Supplies that follow a schedule: this step's flow through each manifold branch.
        for s in self.supplies.iter().filter(|s| s.is_scheduled()) {
            let q = s.flow_at(self.time);
            for &(i, share) in &s.members {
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
            let force = lateral * (a.jet.switch.side().sign() * a.jet.thrust) as f32; // 0 when stalled
            let rb = &mut self.world.bodies[*a.segments.last().expect("at least one segment")];
            // Rapier keeps user forces until reset: clear both, then apply this step's thrust.
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force_at_point(force, tip, true);
        }
        self.world.step_with_events(&self.hooks, &());
        self.time += self.dt;
        for s in &self.solids {
            let st = s.state(&self.world.bodies);
            if !(st.position.is_finite() && st.velocity.is_finite())
                || st.velocity.length() > RUNAWAY_SPEED
            {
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
        for a in &mut self.actuators {
            let (tip, _, _) = a.tip(&self.world.bodies);
            let theta = a.chord_angle(&self.world.bodies, tip);
            if !tip.is_finite() || !theta.is_finite() || theta.abs() > RUNAWAY_ANGLE {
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

    /// The free bodies and objects, bodies first, in scene order.
    pub fn solids(&self) -> &[SolidBody] {
        &self.solids
    }

    /// The state of every solid now.
    pub fn solid_states(&self) -> Vec<SolidState> {
        self.solids
            .iter()
            .map(|s| s.state(&self.world.bodies))
            .collect()
    }

    /// For each actuator: whether its tip segment pressed on anything (the ground, a body, an
    /// object, another actuator) in the last step, i.e. a contact pair of the tip carried a
    /// normal impulse.
    pub fn tip_contacts(&self) -> Vec<bool> {
        self.actuators
            .iter()
            .map(|a| {
                self.world
                    .narrow_phase
                    .contact_pairs_with(a.tip_collider)
                    .any(|p| p.total_impulse().length() > 0.0)
            })
            .collect()
    }

    /// For each solid: whether it, or a segment of an actuator mounted on it, pressed on the
    /// ground in the last step (a contact pair with the ground carried a normal impulse). All
    /// false without a ground.
    pub fn grounded(&self) -> Vec<bool> {
        let mut out = vec![false; self.solids.len()];
        let Some(g) = self.ground else {
            return out;
        };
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
        out
    }

    /// Segment poses of actuator `i`: (centre, rotation) in the world.
    pub(crate) fn segment_poses(&self, i: usize) -> Vec<(Vec3, glam::Quat)> {
        self.actuators[i]
            .segments
            .iter()
            .map(|h| {
                let p = self.world.bodies[*h].position();
                (p.translation, p.rotation)
            })
            .collect()
    }
}

impl SolidBody {
    fn insert(world: &mut PhysicsWorld, index: usize, spec: &crate::scene::SolidSpec) -> Self {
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
            handle,
        }
    }

    fn state(&self, bodies: &RigidBodySet) -> SolidState {
        let rb = &bodies[self.handle];
        let p = rb.position();
        SolidState {
            position: rb.center_of_mass().as_dvec3(),
            rotation: p.rotation.as_dquat(),
            velocity: rb.linvel().as_dvec3(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;

    /// The regularised clamp joint holds each leg where it was mounted. Over 2 s of walker4
    /// (legs released from 40° bends, then shaking a 60 g body at 8 Hz) the clamp stays within
    /// 10 µm of its mount throughout; it turns by up to 0.5° in the violent first 0.5 s and by
    /// less than 0.01° after. (At 3 kHz the turn grows without bound; at 300 Hz it is 0.6°.)
    #[test]
    fn clamps_stay_on_their_mounts() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/walker4.toml");
        let scene = Scene::load(&path, &Overrides::default()).unwrap();
        let mut sim = Sim::new(&scene);
        let body = sim.solids[0].handle;
        let local: Vec<Pose> = sim
            .actuators
            .iter()
            .map(|a| {
                sim.world.bodies[body]
                    .position()
                    .inv_mul(&a.mount_pose(&sim.world.bodies))
            })
            .collect();
        let (mut worst_m, mut start_rad, mut late_rad) = (0.0f32, 0.0f32, 0.0f32);
        for _ in 0..4000 {
            sim.step().unwrap();
            for (a, l) in sim.actuators.iter().zip(&local) {
                let want = *sim.world.bodies[body].position() * *l;
                let got = a.mount_pose(&sim.world.bodies);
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
            late_rad < 0.01f32.to_radians(),
            "clamp turned {late_rad} rad"
        );
    }
}
