//! One actuator as a branch of a Rapier multibody: N dynamic segments on revolute joints with
//! implicit springs, rooted on a fixed base of its own (so chains on fixed bases never merge into
//! one dense multibody) or on the free body it is mounted on.
//!
//! A free body is the free-floating root (6 coordinates) of one multibody that holds all its
//! actuators: reduced coordinates keep every leg exactly attached, where a body joined to its
//! legs by impulse joints proved unstable for light bodies. The cost of a body's multibody grows
//! with the cube of its coordinate count (6 + Σ N), so large arrays belong on fixed bases.
//! Contacts inside one multibody are off: a leg does not collide with its own body, nor with the
//! other legs of that body.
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

/// Friction coefficient of an actuator's surface (silicone rubber on a table: about 1). Every
/// collider combines friction by the smaller coefficient of the two surfaces.
pub const SEGMENT_FRICTION: f32 = 1.0;

/// Where an actuator is fixed: the world, or a free body.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Mount {
    /// A fixed base of its own.
    World,
    /// The free body `handle`.
    Body(RigidBodyHandle),
}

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
    /// The tip segment's collider.
    pub(crate) tip_collider: ColliderHandle,
    /// The body the chain hangs from: its fixed base, or the free body it is mounted on.
    pub(crate) root: RigidBodyHandle,
    /// The mount (pivot; x = axis, y = lateral, z = normal) in the root's frame.
    pub(crate) mount_local: Pose,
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
        mount: Mount,
    ) -> Self {
        let cal = ChainCalibration::for_params(&spec.params, spec.segments);
        let frame = crate::view::actuator_frame(spec);
        let pivot = spec.base.as_vec3();
        let h = cal.segment_length as f32;
        let (t, w) = (spec.thickness as f32, spec.width as f32);

        let mount_pose0 = Pose::from_parts(pivot, frame);
        let (base, mount_local) = match mount {
            Mount::World => {
                // The base block (the same box the renderer draws), fixed at the pivot.
                let block = crate::view::base_cuboid(spec);
                let base = world.insert_body(RigidBodyBuilder::fixed().pose(mount_pose0));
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
                (base, Pose::IDENTITY)
            }
            Mount::Body(body) => (body, world.bodies[body].position().inv_mul(&mount_pose0)),
        };

        // Segment mass properties: COM at the middle, thin-bar inertia J = m·h²/12 about the
        // bending axis (local z) as calibrated; the other two axes from the outer box.
        let m = cal.segment_mass as f32;
        let j = cal.segment_inertia as f32;
        let principal = Vec3::new(m * (t * t + w * w) / 12.0, m * (h * h + w * w) / 12.0, j);
        let mprops = MassProperties::new(Vec3::ZERO, m, principal);

        let mut segments = Vec::with_capacity(spec.segments);
        let mut tip_collider = ColliderHandle::invalid();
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
            tip_collider = world.insert_collider(
                ColliderBuilder::cuboid(0.5 * h, 0.5 * t, 0.5 * w)
                    .density(0.0)
                    .friction(SEGMENT_FRICTION)
                    .friction_combine_rule(CoefficientCombineRule::Min)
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
            let mut joint: GenericJoint = RevoluteJointBuilder::new(Vec3::Z)
                .local_anchor1(anchor1)
                .local_anchor2(Vec3::new(-0.5 * h, 0.0, 0.0))
                .contacts_enabled(false)
                .into();
            if i == 0 {
                // On the root: the pivot and the segment's straight orientation in its frame, so
                // coordinate 0 is the straight pose.
                joint.local_frame1 = Pose::from_parts(
                    mount_local.translation,
                    mount_local.rotation * joint.local_frame2.rotation,
                );
            }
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
                link.joint.set_spring(3, cal.joint_stiffness as f32, 0.0);
                disp[link.assembly_id()] = q0[k] as f32;
                dofs.push(link.assembly_id());
            }
            assert_eq!(dofs.len(), spec.segments, "one revolute DoF per segment");
            let root_dofs = mb.ndofs() - mb.links().skip(1).map(|l| l.joint.ndofs()).sum::<usize>();
            for (k, d) in mb.damping_mut().iter_mut().enumerate() {
                if dofs.contains(&k) {
                    *d = d_entry;
                } else if k < root_dofs {
                    // A free body's own coordinates: no joint damping.
                    *d = 0.0;
                }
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
            tip_collider,
            root: base,
            mount_local,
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

    /// The mount's current world pose (pivot; x = axis, y = lateral, z = normal).
    pub(crate) fn mount_pose(&self, bodies: &RigidBodySet) -> Pose {
        *bodies[self.root].position() * self.mount_local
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
