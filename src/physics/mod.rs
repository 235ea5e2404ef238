//! The Rapier worlds: one fixed base and one multibody chain per actuator, the jet thrust applied
//! every step, parts that cannot touch in worlds of their own stepped in parallel, and the
//! plain-data history and snapshots ([`ActuatorState`], [`Frame`](crate::frame::Frame))
//! that the rest of jetflex reads.
//!
//! Owns every Rapier type in jetflex; nothing outside this module touches them.

mod capture;
mod chain;
#[cfg(test)]
mod contact_tests;
mod feet;
mod history;
#[cfg(test)]
mod overlay_tests;
mod overlays;
mod partition;
mod planar;
mod push;
mod sandbox;
mod sim;
#[cfg(test)]
mod terrain_tests;
mod world;

pub use chain::{ActuatorBody, CLAMP_JOINT_HZ, CLAMP_MASS, SEGMENT_FRICTION};
pub use history::{ActuatorHistory, History, SolidHistory};
pub use overlays::{ContactForce, Overlay, colors, force_legend};
pub use push::{Push, Pushed};
pub use sandbox::{Grab, PULL_HZ, Snapshot};
pub use sim::Sim;
pub use world::{ActuatorState, SolidBody, SolidState, contact_softness};
