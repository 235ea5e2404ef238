//! The Rapier world: one fixed base and one multibody chain per actuator, the jet thrust applied
//! every step, and the plain-data snapshots ([`ActuatorState`], [`Frame`](crate::render::Frame))
//! that the rest of jetflex reads.
//!
//! Owns every Rapier type in jetflex; nothing outside this module touches them.

mod capture;
mod chain;
mod feet;
mod sim;

pub use chain::{ActuatorBody, CLAMP_JOINT_HZ, CLAMP_MASS, SEGMENT_FRICTION};
pub use sim::{ActuatorState, Sim, SolidBody, SolidState};
