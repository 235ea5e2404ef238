//! Directional feet (ratchet or seta-like, as on crawling soft robots) and the rig's contact
//! hooks: Rapier's `PhysicsHooks` that drop a leg's contacts with its own body and scale a
//! ratchet foot's friction by the direction it moves.
//!
//! A foot is the tip segment of a mounted actuator whose `foot_ratchet` r is below 1. While the
//! tip moves forward relative to its body (the leg's recovery swing, along the body's `forward`
//! projected on the ground), the contact's friction is r times its Coulomb coefficient; while it
//! moves backward (the power stroke, the foot pushing the ground back and the body forward), it
//! keeps the full coefficient. The direction is read from the tip's velocity relative to the
//! body at the contact point, not from its velocity over the ground: a foot held still on the
//! ground then still slips as soon as its leg swings forward, as angled setae do, instead of
//! being held by the full static friction. Rapier 0.36 keeps one friction coefficient per
//! contact manifold, so the whole manifold gets the scaled coefficient.

use glam::Vec3;
use rapier3d::prelude::*;

use super::world::RigFilter;

/// One ratchet foot.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Foot {
    /// The tip segment's collider.
    pub collider: ColliderHandle,
    /// The body the leg is mounted on.
    pub body: RigidBodyHandle,
    /// The body's forward direction in its own frame (unit).
    pub forward_local: Vec3,
    /// Friction ratio while the tip moves forward relative to the body, 0…1.
    pub ratio: f32,
}

/// The rig's contact hooks: the leg/own-body filter and the ratchet feet.
#[derive(Clone, Debug, Default)]
pub(crate) struct RigHooks {
    /// Every ratchet foot (a handful: a linear search is fastest).
    pub feet: Vec<Foot>,
}

impl RigHooks {
    /// The feet of every mounted actuator with a ratchet below 1, whose tip colliders are
    /// switched on for the contact-modification hook.
    pub(crate) fn for_actuators(
        world: &mut PhysicsWorld,
        actuators: &[super::ActuatorBody],
        solids: &[super::SolidBody],
    ) -> Self {
        let mut feet = Vec::new();
        for a in actuators {
            let (Some(s), r) = (a.spec.mount, a.spec.foot_ratchet) else {
                continue;
            };
            if r >= 1.0 {
                continue;
            }
            // A mounted actuator shares its body's world, which always has colliders.
            let tip = a.tip_collider.expect("an actuator on a body has colliders");
            let co = &mut world.colliders[tip];
            co.set_active_hooks(co.active_hooks() | ActiveHooks::MODIFY_SOLVER_CONTACTS);
            feet.push(Foot {
                collider: tip,
                body: solids[s].handle.expect("a body is there from the start"),
                forward_local: solids[s].spec.forward.as_vec3(),
                ratio: r as f32,
            });
        }
        Self { feet }
    }

    fn foot(&self, c: ColliderHandle) -> Option<&Foot> {
        self.feet.iter().find(|f| f.collider == c)
    }
}

/// The tip moves forward relative to its body: `v_rel`, the tip's velocity minus the body's at
/// the same point, has a positive component along the body's `forward` projected on the ground
/// plane (normal `up`).
pub(crate) fn moves_forward(v_rel: Vec3, forward: Vec3, up: Vec3) -> bool {
    let f = forward - up * forward.dot(up);
    v_rel.dot(f) > 0.0
}

impl PhysicsHooks for RigHooks {
    fn filter_contact_pair(&self, ctx: &PairFilterContext) -> Option<SolverFlags> {
        RigFilter.filter_contact_pair(ctx)
    }

    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        let Some(foot) = self
            .foot(ctx.collider1)
            .or_else(|| self.foot(ctx.collider2))
            .copied()
        else {
            return;
        };
        let Some(tip) = ctx.colliders[foot.collider].parent() else {
            return;
        };
        let (tip, body) = (&ctx.bodies[tip], &ctx.bodies[foot.body]);
        let forward = body.position().rotation * foot.forward_local;
        let Some(m) = ctx.rigid_mut() else {
            return;
        };
        if m.solver_contacts.is_empty() {
            return;
        }
        // The mean contact point, on the tip's side (world frame inside the hook).
        let n = m.solver_contacts.len() as f32;
        let point = m
            .solver_contacts
            .iter()
            .fold(Vec3::ZERO, |s, c| s + c.anchor1 + c.anchor2)
            / (2.0 * n);
        let v_rel = tip.velocity_at_point(point) - body.velocity_at_point(point);
        // The ground's normal is the manifold's; its sign does not matter for the projection.
        if moves_forward(v_rel, forward, *m.normal) {
            *m.friction *= foot.ratio;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_is_read_on_the_ground_plane() {
        let up = Vec3::Y;
        assert!(moves_forward(Vec3::new(0.1, 0.0, 0.0), Vec3::X, up));
        assert!(!moves_forward(Vec3::new(-0.1, 0.0, 0.0), Vec3::X, up));
        // A vertical motion is neither: the foot keeps its full friction.
        assert!(!moves_forward(Vec3::new(0.0, 1.0, 0.0), Vec3::X, up));
        // A forward axis tilted up still counts only its horizontal part.
        let tilted = Vec3::new(1.0, 1.0, 0.0).normalize();
        assert!(!moves_forward(Vec3::new(-0.01, 1.0, 0.0), tilted, up));
    }
}
