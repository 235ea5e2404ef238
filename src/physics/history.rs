//! What a simulation recorded at every step, as plain data: the chord angle, jet side and tip of
//! each actuator, the pose of each solid. Each Rapier world records its own parts while it steps,
//! so recording costs no synchronisation between worlds.

use glam::{DQuat, DVec3};

/// Every recorded step of one actuator.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ActuatorHistory {
    /// Chord angle θ (rad).
    pub chord_angle: Vec<f64>,
    /// Jet side sign s = ±1 for the coming step.
    pub side: Vec<i8>,
    /// Tip position (m).
    pub tip: Vec<DVec3>,
    /// Whether the tip segment pressed on anything that step; empty unless the scene is a rig.
    pub contact: Vec<bool>,
}

/// Every recorded step of one free body or object.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SolidHistory {
    /// Centre of mass (m).
    pub position: Vec<DVec3>,
    /// Orientation.
    pub rotation: Vec<DQuat>,
    /// Whether it, or a leg mounted on it, pressed on the ground (all false without a ground).
    pub grounded: Vec<bool>,
}

/// Every recorded step of a whole simulation, in scene order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Per actuator.
    pub actuators: Vec<ActuatorHistory>,
    /// Per free body or object (bodies first).
    pub solids: Vec<SolidHistory>,
}

/// A copy of `v[from..]`, empty when `from` is past the end.
fn tail<T: Clone>(v: &[T], from: usize) -> Vec<T> {
    v[from.min(v.len())..].to_vec()
}

impl ActuatorHistory {
    /// A copy of samples `from..` (none past the end).
    pub(crate) fn since(&self, from: usize) -> Self {
        Self {
            chord_angle: tail(&self.chord_angle, from),
            side: tail(&self.side, from),
            tip: tail(&self.tip, from),
            contact: tail(&self.contact, from),
        }
    }

    pub(crate) fn with_capacity(n: usize, contacts: bool) -> Self {
        Self {
            chord_angle: Vec::with_capacity(n),
            side: Vec::with_capacity(n),
            tip: Vec::with_capacity(n),
            contact: Vec::with_capacity(if contacts { n } else { 0 }),
        }
    }
}

impl SolidHistory {
    /// A copy of samples `from..` (none past the end).
    pub(crate) fn since(&self, from: usize) -> Self {
        Self {
            position: tail(&self.position, from),
            rotation: tail(&self.rotation, from),
            grounded: tail(&self.grounded, from),
        }
    }

    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            position: Vec::with_capacity(n),
            rotation: Vec::with_capacity(n),
            grounded: Vec::with_capacity(n),
        }
    }
}
