//! [`Sim`]: all simulation state in one struct, stepped with the jet thrust applied each tick.

use glam::{DVec3, Vec3};
use rapier3d::prelude::*;

use super::chain::ActuatorBody;
use crate::error::{Error, Result};
use crate::jet::JetSide;
use crate::scene::Scene;

/// A bent actuator whose chord angle leaves ±(this) has blown up (rad): 170°.
const RUNAWAY_ANGLE: f64 = 170.0 * std::f64::consts::PI / 180.0;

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
    scene_path: std::path::PathBuf,
    dt: f64,
    time: f64,
    plane_y: Option<f64>,
    air_density: f64,
    supplies: Vec<crate::scene::SupplySpec>,
}

impl Sim {
    /// Builds the world for a validated scene, actuators bent to their initial angles.
    pub fn new(scene: &Scene) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = scene.sim.gravity.as_vec3();
        world.integration_parameters.dt = scene.sim.dt as f32;
        world.integration_parameters.num_solver_iterations = scene.sim.solver_iterations;
        if let Some(g) = scene.ground {
            // A 100 m slab whose top face is the ground plane.
            let ground = world.insert_body(RigidBodyBuilder::fixed().translation(Vec3::new(
                0.0,
                g.y as f32 - 0.5,
                0.0,
            )));
            world.insert_collider(
                ColliderBuilder::cuboid(50.0, 0.5, 50.0)
                    .friction(g.friction as f32)
                    .restitution(g.restitution as f32),
                Some(ground),
            );
        }
        let actuators = scene
            .actuators
            .iter()
            .map(|spec| {
                ActuatorBody::insert(
                    &mut world,
                    spec,
                    scene.sim.air_density,
                    scene.sim.dt,
                    scene.sim.solver_iterations,
                )
            })
            .collect();
        let mut sim = Self {
            world,
            actuators,
            scene_path: scene.path.clone(),
            dt: scene.sim.dt,
            time: 0.0,
            plane_y: scene.render.plane_y,
            air_density: scene.sim.air_density,
            supplies: scene.supplies.clone(),
        };
        // Make each switch consistent with the initial state.
        for i in 0..sim.actuators.len() {
            let (tip, _, _) = sim.actuators[i].tip(&sim.world.bodies);
            let theta = sim.actuators[i].chord_angle(tip);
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
                    chord_angle: a.chord_angle(tip),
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
        self.world.step();
        self.time += self.dt;
        for a in &mut self.actuators {
            let (tip, _, _) = a.tip(&self.world.bodies);
            let theta = a.chord_angle(tip);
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
