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

impl ActuatorHistory {
    /// A copy of samples `from..` (none past the end).
    pub(crate) fn since(&self, from: usize) -> Self {
        let tail = |len: usize| from.min(len)..;
        Self {
            chord_angle: self.chord_angle[tail(self.chord_angle.len())].to_vec(),
            side: self.side[tail(self.side.len())].to_vec(),
            tip: self.tip[tail(self.tip.len())].to_vec(),
            contact: self.contact[tail(self.contact.len())].to_vec(),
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
        let tail = |len: usize| from.min(len)..;
        Self {
            position: self.position[tail(self.position.len())].to_vec(),
            rotation: self.rotation[tail(self.rotation.len())].to_vec(),
            grounded: self.grounded[tail(self.grounded.len())].to_vec(),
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
