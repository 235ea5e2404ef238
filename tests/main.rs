//! jetflex's integration tests, one binary (one link on 2 cores): physics against independent
//! references, the CLI on the real binary, rendering on the machine's adapter.

mod beam;
mod beam_contact;
mod calibration;
mod chain;
mod ci_builds;
mod cli;
mod common;
mod design;
mod envelope;
mod free_wall;
mod fuzz;
mod gait;
mod gltf_export;
mod golden;
mod golden_meta;
mod golden_terrain;
mod parallel;
mod render;
mod report;
mod rig_convergence;
mod rigs;
mod rod_engine;
mod rod_reference;
mod rod_regimes;
mod safety;
mod scenes;
mod shard;
mod sweep;
mod terrain;
mod video;
#[cfg(feature = "view")]
mod view;
mod walker60;

/// The Slurm variables a test must not inherit from a CI that itself runs under Slurm.
fn sweep_vars() -> [&'static str; 4] {
    jetflex::sweep::shard::SLURM_VARS
}
