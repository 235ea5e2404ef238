//! One actuator as a Rapier multibody: a root of its own (so chains never merge into one dense
//! multibody) and N dynamic segments on revolute joints with implicit springs.
//!
//! The root is a fixed base, or, for an actuator mounted on a free body, a small dynamic clamp
//! (mass [`CLAMP_MASS`]) held to the body by a fixed impulse joint. The multibody is then
//! free-floating (6 + N coordinates) but still one per actuator, so a rig's cost grows linearly
//! with its actuators; rooting every leg on the body would make one dense multibody of
//! 6 + Σ N coordinates, whose solve grows with the cube of that (measured: 188 ms per step for 24
//! legs of 8 segments, against 2.4 ms with clamps). The clamp's joint is regularised at
//! [`CLAMP_JOINT_HZ`]: at Rapier's default (10⁶ Hz, i.e. fully corrected every substep) a leg on a
//! light body 26 mm off its surface blew up within 0.05 s, at 1 kHz it holds the clamp to
//! within micrometres and stays stable.
//!
//! Joint damping goes into the multibody's damping vector (overwriting Rapier's default 0.1 per
//! DoF). Rapier integrates a joint spring κ by backward Euler in each substep of length
//! dtₛ = dt / solver_iterations, which is the same as a symplectic (semi-implicit) Euler step
//! with an extra viscous damping κ·dtₛ. The calibrated damping d is therefore entered as
//! d − κ·dtₛ, so the discrete chain carries exactly the damping the calibration asks for
//! (validation guarantees c/k > dt, so the entry stays positive).
//!
//! # Friction
//!
//! In a rig (a scene with a ground, bodies or objects), an actuator that can touch something
//! has its tip segment not as a multibody link but as a rigid body on an impulse revolute joint, whose motor (force-based, an
//! implicit spring-damper like the multibody's) carries the same spring κ and damping entry.
//! The reason is Rapier 0.36's friction on multibody links: it updates the two tangential
//! impulses of a contact each with its own diagonal entry of the contact's effective-mass
//! matrix, in a tangent basis fixed in the world (from the normal alone), and caps their
//! magnitude at μN. For a leg's tip link that matrix is far from isotropic (the tip moves
//! easily across its bending plane, hardly along its axis), so a sliding contact converges to a
//! friction impulse along −diag(K)⁻¹·v rather than −v, and how far off depends on how the leg
//! lies in the world basis: the quadruped walked 37% faster turned 45° (where the two diagonal
//! entries are equal) than at 0°, and more iterations did not help, since that is the fixed
//! point. Rapier's rigid-body contacts solve the 2×2 tangential block whole, which turns with
//! the body, so the tip's friction is the same at every heading. The chain's other segments
//! stay multibody links (the tip is what touches the ground in every bundled rig); a contact
//! on them keeps Rapier's multibody friction. Outside rigs (actuators that can only brush each
//! other) every segment stays a multibody link, the chain the calibration tests hold exactly.

use glam::{DVec3, Quat, Vec3};
use rapier3d::prelude::*;

use crate::actuator::ChainCalibration;
use crate::jet::Jet;
use crate::scene::ActuatorSpec;

/// Collision group of actuator segments.
pub(crate) const SEGMENT_GROUP: Group = Group::GROUP_1;
/// Collision group of bases and static geometry.
pub(crate) const BASE_GROUP: Group = Group::GROUP_2;

/// Friction coefficient of an actuator's surface (silicone rubber on a table: about 1). Every
/// collider combines friction by the smaller coefficient of the two surfaces.
pub const SEGMENT_FRICTION: f32 = 1.0;

/// Mass of the clamp that holds a mounted actuator to its body (kg): 1 g, small beside the
/// actuator (12–30 g for Models A–D) and any plausible body.
pub const CLAMP_MASS: f64 = 1.0e-3;

/// Natural frequency of the fixed joint between a clamp and its body (Hz, critically damped):
/// far above every actuator mode (< 10 Hz) and far below the 8 kHz substep rate.
pub const CLAMP_JOINT_HZ: f32 = 1000.0;

/// Collider tag (user data) of solid `s` (`leg` false) and of the segments of an actuator
/// mounted on it (`leg` true); untagged colliders carry 0. See [`super::world::RigFilter`].
pub(crate) fn carrier_tag(solid: usize, leg: bool) -> u128 {
    ((solid as u128 + 1) << 1) | leg as u128
}

/// The solid a collider tag belongs to (the solid itself, or a leg mounted on it); `None` for
/// untagged colliders.
pub(crate) fn carrier_of(tag: u128) -> Option<usize> {
    (tag != 0).then(|| (tag >> 1) as usize - 1)
}

/// Whether a collider tag is a segment of an actuator mounted on a solid (a leg).
pub(crate) fn is_leg(tag: u128) -> bool {
    tag != 0 && tag & 1 == 1
}

/// Whether two collider tags are a leg and its own body (whose contacts are dropped).
pub(crate) fn leg_and_own_body(a: u128, b: u128) -> bool {
    a != 0 && b != 0 && (a >> 1) == (b >> 1) && (a & 1) != (b & 1)
}

/// What an actuator's segments can touch, which decides how it is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Contacts {
    /// Nothing: no colliders at all.
    None,
    /// Other actuators only: colliders on every segment, every segment a multibody link.
    Actuators,
    /// A rig's ground, bodies or objects: colliders, and the tip a rigid body (module docs,
    /// "Friction").
    Rig,
}

/// Where an actuator is fixed: the world, or a free body.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Mount {
    /// A fixed base of its own.
    World,
    /// A clamp on the free body `handle`, solid `solid` of the scene.
    Body {
        /// The body.
        handle: RigidBodyHandle,
        /// Its index among the scene's solids.
        solid: usize,
    },
}

/// An actuator's bodies in the world, with its calibration and jet.
#[derive(Clone, Debug)]
pub struct ActuatorBody {
    /// The scene's description.
    pub spec: ActuatorSpec,
    /// Segment masses, joint springs and dampers.
    pub calibration: ChainCalibration,
    /// The jet (thrust and hysteresis switch).
    pub jet: Jet,
    /// A constant force on the tip (N, world frame) besides the jet: a dead load
    /// ([`super::Sim::set_tip_load`]); zero unless set.
    pub tip_load: glam::Vec3,
    pub(crate) segments: Vec<RigidBodyHandle>,
    /// The tip segment's collider; none where the actuator can touch nothing.
    pub(crate) tip_collider: Option<ColliderHandle>,
    /// The multibody root: the fixed base or the clamp, whose frame is the mount's (pivot;
    /// x = axis, y = lateral, z = normal).
    pub(crate) root: RigidBodyHandle,
}

impl ActuatorBody {
    /// Puts the chain at rest in the pose of relative joint angles `q` (rad, base to tip, 0
    /// straight). `Err` says why it cannot: the wrong count, or a rig's tip segment on its
    /// impulse joint, which is not a coordinate of the multibody.
    pub(crate) fn set_joint_angles(
        &self,
        world: &mut PhysicsWorld,
        q: &[f64],
    ) -> std::result::Result<(), String> {
        if q.len() != self.segments.len() {
            return Err(format!(
                "{} joint angles for {} segments",
                q.len(),
                self.segments.len()
            ));
        }
        let link = *world
            .multibody_joints
            .rigid_body_link(self.segments[0])
            .ok_or("the chain is not a multibody")?;
        let mb = world
            .multibody_joints
            .get_multibody_mut(link.multibody)
            .ok_or("the chain's multibody is gone")?;
        let mut disp = vec![0.0f32; mb.ndofs()];
        let mut set = 0;
        for l in mb.links() {
            if let Some(k) = self
                .segments
                .iter()
                .position(|s| *s == l.rigid_body_handle())
            {
                // The revolute's one coordinate (AngX, as its spring in `insert`).
                disp[l.assembly_id()] = q[k] as f32 - l.joint.coords()[3];
                set += 1;
            }
        }
        if set != q.len() {
            return Err("the tip segment of a rig is not a multibody coordinate".into());
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(&world.bodies, true);
        mb.update_rigid_bodies(&mut world.bodies, true);
        Ok(())
    }

    /// Inserts the actuator into `world`, bent to its initial chord angle through the joint
    /// coordinates and forward kinematics. Without `colliders` (an actuator that can touch
    /// nothing) neither its base nor its segments get one: their masses are set explicitly, so
    /// only contacts would differ, and there are none.
    pub(crate) fn insert(
        world: &mut PhysicsWorld,
        spec: &ActuatorSpec,
        rho: f64,
        dt: f64,
        substeps: usize,
        mount: Mount,
        contacts: Contacts,
    ) -> Self {
        let colliders = contacts != Contacts::None;
        let cal = ChainCalibration::for_model(&spec.params, &spec.model, spec.segments);
        let frame = crate::frame::actuator_frame(spec);
        let pivot = spec.base.as_vec3();
        let h = cal.segment_length as f32;
        let (t, w) = (spec.thickness as f32, spec.width as f32);

        let mount_pose0 = Pose::from_parts(pivot, frame);
        let block = crate::frame::base_cuboid(spec);
        let base = match mount {
            Mount::World => {
                // The base block (the same box the renderer draws), fixed at the pivot.
                let base = world.insert_body(RigidBodyBuilder::fixed().pose(mount_pose0));
                if colliders {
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
                        .friction_combine_rule(CoefficientCombineRule::Min)
                        .density(0.0),
                        Some(base),
                    );
                }
                base
            }
            Mount::Body { handle, .. } => {
                // The clamp: the block's mass properties, no collider (it sits in its body, whose
                // collider stands for it).
                let m = CLAMP_MASS as f32;
                let e = block.half_extents * 2.0;
                let principal = Vec3::new(
                    e.y * e.y + e.z * e.z,
                    e.x * e.x + e.z * e.z,
                    e.x * e.x + e.y * e.y,
                ) * (m / 12.0);
                let clamp = world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .pose(mount_pose0)
                        .additional_mass_properties(MassProperties::new(Vec3::ZERO, m, principal))
                        .can_sleep(false),
                );
                let frame1 = world.bodies[handle].position().inv_mul(&mount_pose0);
                world.impulse_joints.insert(
                    handle,
                    clamp,
                    FixedJointBuilder::new()
                        .local_frame1(frame1)
                        .local_frame2(Pose::IDENTITY)
                        .softness(SpringCoefficients {
                            natural_frequency: CLAMP_JOINT_HZ,
                            damping_ratio: 1.0,
                        })
                        .contacts_enabled(false),
                    true,
                );
                clamp
            }
        };
        let (tag, hooks) = match mount {
            Mount::World => (0, ActiveHooks::empty()),
            Mount::Body { solid, .. } => {
                (carrier_tag(solid, true), ActiveHooks::FILTER_CONTACT_PAIRS)
            }
        };

        // Segment mass properties: COM at the middle, thin-bar inertia J = m·h²/12 about the
        // bending axis (local z) as calibrated; the other two axes from the outer box.
        let m = cal.segment_mass as f32;
        let j = cal.segment_inertia as f32;
        let principal = Vec3::new(m * (t * t + w * w) / 12.0, m * (h * h + w * w) / 12.0, j);
        let mprops = MassProperties::new(Vec3::ZERO, m, principal);

        let q0 = cal.initial_joint_angles(spec.initial_angle);
        // Joint j's damping less the κ·dt its implicit spring adds (module docs).
        let d_entry =
            |j: usize| (cal.damping_at(j) - cal.stiffness_at(j) * dt / substeps as f64) as f32;
        let mut segments = Vec::with_capacity(spec.segments);
        let mut tip_collider = None;
        let mut tip_anchor = None;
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
            tip_collider = colliders.then(|| {
                world.insert_collider(
                    ColliderBuilder::cuboid(0.5 * h, 0.5 * t, 0.5 * w)
                        .density(0.0)
                        .friction(SEGMENT_FRICTION)
                        .friction_combine_rule(CoefficientCombineRule::Min)
                        .user_data(tag)
                        .active_hooks(hooks)
                        .collision_groups(InteractionGroups::new(
                            SEGMENT_GROUP,
                            Group::ALL,
                            InteractionTestMode::And,
                        )),
                    Some(body),
                )
            });
            let anchor1 = if i == 0 {
                Vec3::ZERO
            } else {
                Vec3::new(0.5 * h, 0.0, 0.0)
            };
            let joint = RevoluteJointBuilder::new(Vec3::Z)
                .local_anchor1(anchor1)
                .local_anchor2(Vec3::new(-0.5 * h, 0.0, 0.0))
                .contacts_enabled(false);
            if contacts == Contacts::Rig && i + 1 == spec.segments {
                // The tip segment: a rigid body on an impulse joint whose motor is the joint's
                // spring-damper, so that its contacts take Rapier's rigid-body friction path
                // (module docs, "Friction").
                let joint = joint.motor_model(MotorModel::ForceBased).motor_position(
                    0.0,
                    cal.stiffness_at(i) as f32,
                    d_entry(i),
                );
                world.impulse_joints.insert(parent, body, joint, true);
                tip_anchor = Some((parent, anchor1));
            } else {
                let handle = world
                    .multibody_joints
                    .insert(parent, body, joint, true)
                    .expect("a new body joined to a chain cannot close a loop");
                joints.push(handle);
            }
            segments.push(body);
            parent = body;
        }

        // Springs, dampers and initial angles, in generalised coordinates.
        let chain_len = joints.len();
        if let Some(&last) = joints.last() {
            let (mb, _) = world
                .multibody_joints
                .get_mut(last)
                .expect("the chain was just inserted");
            // Collapse a fixed root's free DoFs now (Rapier would at the first step).
            mb.forward_kinematics(&world.bodies, true);
            mb.set_self_contacts_enabled(false);
            let mut disp = vec![0.0f32; mb.ndofs()];
            let mut dofs = Vec::with_capacity(spec.segments);
            for link in mb.links_mut() {
                let Some(k) = segments.iter().position(|s| *s == link.rigid_body_handle()) else {
                    continue; // the root, or another actuator on the same body
                };
                // The straight pose (coordinate 0) is the spring's rest.
                link.joint.set_spring(3, cal.stiffness_at(k) as f32, 0.0);
                disp[link.assembly_id()] = q0[k] as f32;
                dofs.push((link.assembly_id(), k));
            }
            assert_eq!(
                dofs.len(),
                chain_len,
                "one revolute DoF per multibody segment"
            );
            let root_dofs = mb.ndofs() - mb.links().skip(1).map(|l| l.joint.ndofs()).sum::<usize>();
            for (k, d) in mb.damping_mut().iter_mut().enumerate() {
                if let Some(&(_, j)) = dofs.iter().find(|(dof, _)| *dof == k) {
                    *d = d_entry(j);
                } else if k < root_dofs {
                    // A free body's own coordinates: no joint damping.
                    *d = 0.0;
                }
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&world.bodies, true);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }
        if let (Some((parent, anchor1)), Some(&tip)) = (tip_anchor, segments.last()) {
            // The rigid tip's initial pose: its joint turned by its initial angle.
            let q = q0[spec.segments - 1] as f32;
            let pose = *world.bodies[parent].position()
                * Pose::from_parts(anchor1, Quat::from_rotation_z(q))
                * Pose::from_translation(Vec3::new(0.5 * h, 0.0, 0.0));
            world.bodies[tip].set_position(pose, true);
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
            tip_load: glam::Vec3::ZERO,
            segments,
            tip_collider,
            root: base,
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

    /// The mount's current world pose (pivot; x = axis, y = lateral, z = normal): the root's.
    pub(crate) fn mount_pose(&self, bodies: &RigidBodySet) -> Pose {
        *bodies[self.root].position()
    }

    /// Chord angle θ (rad): the angle of the pivot→tip line from the axis, positive toward the
    /// lateral direction, measured in the bending plane of the mount (which moves with a free
    /// body).
    pub(crate) fn chord_angle(&self, bodies: &RigidBodySet, tip: Vec3) -> f64 {
        let d: DVec3 = self
            .mount_pose(bodies)
            .inverse_transform_point(tip)
            .as_dvec3();
        d.y.atan2(d.x)
    }
}
