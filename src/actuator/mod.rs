//! Physical parameters of one actuator (the paper's rod: l, I, k, c, A, Ψ(Q)), the Table II
//! presets, and the calibration that turns the rod into an N-segment chain with the same static
//! deflection, first natural frequency and first-mode damping ratio.
//!
//! Owns numbers only: no Rapier types (the physics module builds bodies from a
//! [`ChainCalibration`]).

mod beam;
mod calibration;
mod envelope;
mod free_wall;
mod params;
mod presets;
mod psi_law;

pub use beam::{BeamProps, BeamSource, CLAMPED_FREE_BETA_L, Section};
pub use calibration::{ChainCalibration, ChainMatrices};
pub use envelope::{Envelope, EnvelopeStatus, FlowVerdict, PAPER_STALL_BAND_LPM, StallSource};
pub use free_wall::{FreeWall, Split};
pub use params::{
    AIR_DENSITY, ActuatorParams, Hysteresis, PSI_READING_DEG, PsiExtrapolation, lpm_to_m3s,
    m3s_to_lpm,
};
pub use presets::{PRESET_NAMES, Preset, TABLE_II_FLOWS_LPM};
pub use psi_law::{LooReport, PsiLaw, PsiPoint, static_deflection};

/// How the chain of an actuator is built (`model` in a scene).
#[derive(Clone, Debug, PartialEq)]
pub enum Model {
    /// Calibrated to the rod: its static chord angle, first mode and damping ratio.
    Chain,
    /// A discretised Euler–Bernoulli beam with these properties.
    Beam(BeamProps),
}

impl Model {
    /// "chain" or "beam", as in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Chain => "chain",
            Self::Beam(_) => "beam",
        }
    }
}
