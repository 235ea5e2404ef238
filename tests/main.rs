//! jetflex's integration tests, one binary (one link on 2 cores): physics against independent
//! references, the CLI on the real binary, rendering on the machine's adapter.

mod calibration;
mod chain;
mod cli;
mod common;
mod fuzz;
mod gait;
mod golden;
mod render;
mod rigs;
mod rod_engine;
mod rod_reference;
mod safety;
mod scenes;
mod sweep;
