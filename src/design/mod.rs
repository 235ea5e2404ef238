//! Design: from a goal to a scene.
//!
//! - [`length`]: the actuator length whose rod-model frequency at a flow is a target (the
//!   paper's conclusion; `jetflex design --target-hz`).
//! - [`gait`]: a search over a rig's fields for a robot that walks (`jetflex design gait`):
//!   CMA-ES over the fields' bounds, each candidate scored on a small spread of runs. A search
//!   orchestrates runs, so it sits above [`crate::run`] and [`crate::spread`], as
//!   [`crate::sweep`] does; `run/` imports none of it.

pub mod gait;
pub mod length;

pub use length::{
    DESIGN_HEADER, Design, LENGTH_RANGE_MM, LengthLaws, MEASURED_RANGE_MM, PARAMETERS, PowerLaw,
    STALL_BAND_LPM, design, is_designed_scene,
};
