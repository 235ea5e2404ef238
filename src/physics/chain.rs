//! One actuator as a Rapier multibody: a fixed base (its own root, so chains never merge into one
//! dense multibody) and N dynamic segments on revolute joints with implicit springs.
//!
//! Joint damping goes into the multibody's damping vector (overwriting Rapier's default 0.1 per
//! DoF). Rapier integrates a joint spring κ by backward Euler in each substep of length
//! dtₛ = dt / solver_iterations, which is the same as a symplectic (semi-implicit) Euler step
//! with an extra viscous damping κ·dtₛ. The calibrated damping d is therefore entered as
//! d − κ·dtₛ, so the discrete chain carries exactly the damping the calibration asks for
//! (validation guarantees c/k > dt, so the entry stays positive).

use glam::{DVec3, Vec3};
use rapier3d::prelude::*;

use crate::actuator::ChainCalibration;
use crate::jet::Jet;
use crate::scene::ActuatorSpec;

/// Collision group of actuator segments.
pub(crate) const SEGMENT_GROUP: Group = Group::GROUP_1;
/// Collision group of bases and static geometry.
pub(crate) const BASE_GROUP: Group = Group::GROUP_2;

/// An actuator's bodies in the world, with its calibration and jet.
#[derive(Debug)]
pub struct ActuatorBody {
    /// The scene's description.
    pub spec: ActuatorSpec,
    /// Segment masses, joint springs and dampers.
    pub calibration: ChainCalibration,
    /// The jet (thrust and hysteresis switch).
    pub jet: Jet,
    pub(crate) segments: Vec<RigidBodyHandle>,
}

impl ActuatorBody {
    /// Inserts the actuator into `world`, bent to its initial chord angle through the joint
    /// coordinates and forward kinematics.
    pub(crate) fn insert(
        world: &mut PhysicsWorld,
        spec: &ActuatorSpec,
        rho: f64,
        dt: f64,
        substeps: usize,
    ) -> Self {
        let cal = ChainCalibration::for_params(&spec.params, spec.segments);
        let frame = crate::view::actuator_frame(spec);
        let pivot = spec.base.as_vec3();
        let h = cal.segment_length as f32;
        let (t, w) = (spec.thickness as f32, spec.width as f32);

        // The base block (the same box the renderer draws), fixed at the pivot.
        let block = crate::view::base_cuboid(spec);
        let base =
            world.insert_body(RigidBodyBuilder::fixed().pose(Pose::from_parts(pivot, frame)));
        world.insert_collider(
            ColliderBuilder::cuboid(
                block.half_extents.x,
                block.half_extents.y,
                block.half_extents.z,
            )
            .translation(frame.inverse() * (block.center - pivot))
            .collision_groups(InteractionGroups::new(
                BASE_GROUP,
                Group::ALL,
                InteractionTestMode::And,
            ))
            .density(0.0),
            Some(base),
        );

        // Segment mass properties: COM at the middle, thin-bar inertia J = m·h²/12 about the
        // bending axis (local z) as calibrated; the other two axes from the outer box.
        let m = cal.segment_mass as f32;
        let j = cal.segment_inertia as f32;
        let principal = Vec3::new(m * (t * t + w * w) / 12.0, m * (h * h + w * w) / 12.0, j);
        let mprops = MassProperties::new(Vec3::ZERO, m, principal);

        let mut segments = Vec::with_capacity(spec.segments);
        let mut parent = base;
        let mut joints = Vec::with_capacity(spec.segments);
        for i in 0..spec.segments {
            let center = pivot + frame * Vec3::new((i as f32 + 0.5) * h, 0.0, 0.0);
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::from_parts(center, frame))
                    .additional_mass_properties(mprops)
                    .can_sleep(false),
            );
            world.insert_collider(
                ColliderBuilder::cuboid(0.5 * h, 0.5 * t, 0.5 * w)
                    .density(0.0)
                    .collision_groups(InteractionGroups::new(
                        SEGMENT_GROUP,
                        Group::ALL,
                        InteractionTestMode::And,
                    )),
                Some(body),
            );
            let anchor1 = if i == 0 {
                Vec3::ZERO
            } else {
                Vec3::new(0.5 * h, 0.0, 0.0)
            };
            let joint = RevoluteJointBuilder::new(Vec3::Z)
                .local_anchor1(anchor1)
                .local_anchor2(Vec3::new(-0.5 * h, 0.0, 0.0))
                .contacts_enabled(false);
            let handle = world
                .multibody_joints
                .insert(parent, body, joint, true)
                .expect("a new body joined to a chain cannot close a loop");
            joints.push(handle);
            segments.push(body);
            parent = body;
        }

        // Springs, dampers and initial angles, in generalised coordinates.
        let q0 = cal.initial_joint_angles(spec.initial_angle);
        let d_entry = (cal.joint_damping - cal.joint_stiffness * dt / substeps as f64) as f32;
        {
            let last = *joints.last().expect("at least one segment");
            let (mb, _) = world
                .multibody_joints
                .get_mut(last)
                .expect("the chain was just inserted");
            // Collapse the fixed root's free DoFs now (Rapier would at the first step).
            mb.forward_kinematics(&world.bodies, true);
            mb.set_self_contacts_enabled(false);
            assert_eq!(mb.ndofs(), spec.segments, "one revolute DoF per segment");
            let mut disp = vec![0.0f32; spec.segments];
            for (li, link) in mb.links_mut().enumerate().skip(1) {
                // The straight pose (coordinate 0) is the spring's rest.
                link.joint.set_spring(3, cal.joint_stiffness as f32, 0.0);
                disp[li - 1] = q0[li - 1] as f32;
            }
            for d in mb.damping_mut().iter_mut() {
                *d = d_entry;
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&world.bodies, true);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }

        let jet = Jet::new(
            &spec.params,
            rho,
            spec.flow,
            spec.stall_band,
            spec.initial_angle,
        );
        Self {
            spec: spec.clone(),
            calibration: cal,
            jet,
            segments,
        }
    }

    /// The tip (end of the last segment's centre line) and the tip segment's unit axis and
    /// lateral direction, in the world (m).
    pub(crate) fn tip(&self, bodies: &RigidBodySet) -> (Vec3, Vec3, Vec3) {
        let last = &bodies[*self.segments.last().expect("at least one segment")];
        let pose = last.position();
        let h = self.calibration.segment_length as f32;
        let dir = pose.rotation * Vec3::X;
        (
            pose.translation + dir * (0.5 * h),
            dir,
            pose.rotation * Vec3::Y,
        )
    }

    /// Chord angle θ (rad): the angle of the pivot→tip line from the axis, positive toward the
    /// lateral direction, measured in the bending plane.
    pub(crate) fn chord_angle(&self, tip: Vec3) -> f64 {
        let d = (tip - self.spec.base.as_vec3()).as_dvec3();
        let lateral: DVec3 = self.spec.lateral();
        d.dot(lateral).atan2(d.dot(self.spec.axis))
    }
}
