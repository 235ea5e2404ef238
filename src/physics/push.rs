//! A push on one body (`jetflex view`'s ctrl-drag): a spring-damper pull of a point on it
//! toward a target, or a twist toward an orientation, added to the body's forces inside the
//! step like the jets' thrust ([`super::world`] applies it; [`super::sandbox`] sets it).

use glam::{Quat, Vec3};
use rapier3d::prelude::*;

/// A push on one body, applied every step until released.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Push {
    /// A spring-damper between a point fixed on the body and a target point.
    Pull {
        /// The body.
        body: RigidBodyHandle,
        /// The grabbed point in the body's frame (m).
        local: Vec3,
        /// Where the spring pulls it (m).
        target: Vec3,
        /// Spring (N/m) and damper (N·s/m).
        stiffness: f32,
        /// Damper (N·s/m).
        damping: f32,
    },
    /// A torsional spring-damper toward an orientation.
    Twist {
        /// The body.
        body: RigidBodyHandle,
        /// The orientation it is turned toward.
        target: Quat,
        /// Spring (N·m/rad).
        stiffness: f32,
        /// Damper (N·m·s/rad).
        damping: f32,
    },
}

/// What a push applied in one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pushed {
    /// Force (N), zero for a twist.
    pub force: Vec3,
    /// Torque about the body's centre of mass (N·m), zero for a pull.
    pub torque: Vec3,
    /// Where the force acts (the grabbed point; the centre of mass for a twist) (m).
    pub at: Vec3,
    /// The pull's target (m); `at` for a twist.
    pub target: Vec3,
}

impl Push {
    /// The body pushed.
    pub(crate) fn body(&self) -> RigidBodyHandle {
        match *self {
            Push::Pull { body, .. } | Push::Twist { body, .. } => body,
        }
    }

    /// Adds this step's force or torque to the body; what it applied.
    pub(crate) fn apply(&self, bodies: &mut RigidBodySet) -> Option<Pushed> {
        let rb = bodies.get_mut(self.body())?;
        match *self {
            Push::Pull {
                local,
                target,
                stiffness,
                damping,
                ..
            } => {
                let at = rb.position().transform_point(local);
                let force = stiffness * (target - at) - damping * rb.velocity_at_point(at);
                rb.add_force_at_point(force, at, true);
                Some(Pushed {
                    force,
                    torque: Vec3::ZERO,
                    at,
                    target,
                })
            }
            Push::Twist {
                target,
                stiffness,
                damping,
                ..
            } => {
                let mut err = target * rb.rotation().inverse();
                if err.w < 0.0 {
                    err = -err;
                }
                let torque = stiffness * err.to_scaled_axis() - damping * rb.angvel();
                rb.add_torque(torque, true);
                let at = rb.center_of_mass();
                Some(Pushed {
                    force: Vec3::ZERO,
                    torque,
                    at,
                    target: at,
                })
            }
        }
    }
}
