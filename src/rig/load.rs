//! Load capacity, before anything runs: what each jet can push against, from the scene alone.
//!
//! Per actuator at its flow q: the thrust F = ρq²/A; F over the leg's own weight m·g (m the
//! mass the simulation gives the chain, N segments of α·3I/(l²N), see
//! [`crate::actuator::ChainCalibration`]); and the switch margin F·l/(k·Ψ(q)). A rod held at
//! the switch angle Ψ feels the spring's k·Ψ against the jet's F·l: with a margin above 1 the
//! jet alone pushes it past Ψ, so it switches even when friction or a load takes its
//! momentum; below 1 the oscillation relies on inertial overshoot and a tip held by the
//! ground parks. For a rig, the jets' total thrust against the robot's weight (body, legs and
//! their clamps): each jet blows perpendicular to its tip, so when the legs bend far enough the
//! jets can point up and lift a robot whose weight is below their sum.

use crate::actuator::{ChainCalibration, m3s_to_lpm};
use crate::physics::CLAMP_MASS;
use crate::scene::{ActuatorSpec, Role, Scene};

/// One actuator's load capacity.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ActuatorLoad {
    /// Actuator name.
    pub name: String,
    /// The flow it is rated at (L/min): its largest flow over the run (a scheduled supply's
    /// peak).
    pub flow_lpm: f64,
    /// Thrust F = ρq²/A (N).
    pub thrust_n: f64,
    /// Mass of the leg in the simulation (kg).
    pub leg_mass_kg: f64,
    /// F over the leg's own weight.
    pub thrust_to_leg_weight: f64,
    /// Ψ at that flow (degrees).
    pub psi_deg: f64,
    /// The flow lies outside the actuator's Ψ table, so Ψ is extrapolated linearly from its two
    /// nearest points (above 60 L/min for the Table II presets).
    pub psi_extrapolated: bool,
    /// F·l/(k·Ψ); `None` where Ψ = 0 (the jet switches at the straight pose).
    pub switch_margin: Option<f64>,
}

/// A body's thrust against its weight.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BodyLoad {
    /// Body name.
    pub name: String,
    /// Body, legs and clamps (kg).
    pub robot_mass_kg: f64,
    /// Its weight (N).
    pub weight_n: f64,
    /// Sum of its legs' thrusts (N).
    pub total_thrust_n: f64,
    /// Total thrust over weight: at 1 or more the jets could lift the robot.
    pub thrust_to_weight: f64,
    /// `thrust_to_weight ≥ 1`.
    pub could_lift_off: bool,
}

/// The load capacity of a whole scene.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LoadCapacity {
    /// Per actuator, in scene order.
    pub actuators: Vec<ActuatorLoad>,
    /// Per body that carries actuators.
    pub bodies: Vec<BodyLoad>,
}

/// Mass the simulation gives actuator `a`'s chain (kg).
pub fn leg_mass(a: &ActuatorSpec) -> f64 {
    let c = ChainCalibration::for_model(&a.params, &a.model, a.segments);
    c.segment_mass * a.segments as f64
}

/// The largest flow actuator `i` of `scene` gets (m³/s): a scheduled supply's peak share.
pub fn peak_flow(scene: &Scene, i: usize) -> f64 {
    let a = &scene.actuators[i];
    match a.feed {
        Some(f) => {
            let s = &scene.supplies[f.supply];
            s.schedule.iter().map(|p| p.1).fold(0.0, f64::max) * f.share
        }
        None => a.flow,
    }
}

/// The load capacity of `scene`.
pub fn load_capacity(scene: &Scene) -> LoadCapacity {
    let g = scene.sim.gravity.length();
    let rho = scene.sim.air_density;
    let actuators: Vec<ActuatorLoad> = scene
        .actuators
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let q = peak_flow(scene, i);
            let p = &a.params;
            let f = p.thrust(rho, q);
            let m = leg_mass(a);
            let psi = p.hysteresis.psi(q);
            ActuatorLoad {
                name: a.name.clone(),
                flow_lpm: m3s_to_lpm(q),
                thrust_n: f,
                leg_mass_kg: m,
                thrust_to_leg_weight: f / (m * g),
                psi_deg: psi.to_degrees(),
                psi_extrapolated: p.hysteresis.extrapolates(q),
                switch_margin: (psi > 0.0).then(|| f * p.length / (p.stiffness * psi)),
            }
        })
        .collect();
    let bodies = scene
        .solids
        .iter()
        .enumerate()
        .filter(|(_, s)| s.role == Role::Body)
        .filter_map(|(k, s)| {
            let legs: Vec<usize> = (0..scene.actuators.len())
                .filter(|&i| scene.actuators[i].mount == Some(k))
                .collect();
            if legs.is_empty() {
                return None;
            }
            let mass = s.mass
                + legs
                    .iter()
                    .map(|&i| actuators[i].leg_mass_kg + CLAMP_MASS)
                    .sum::<f64>();
            let thrust: f64 = legs.iter().map(|&i| actuators[i].thrust_n).sum();
            let ratio = thrust / (mass * g);
            Some(BodyLoad {
                name: s.name.clone(),
                robot_mass_kg: mass,
                weight_n: mass * g,
                total_thrust_n: thrust,
                thrust_to_weight: ratio,
                could_lift_off: ratio >= 1.0,
            })
        })
        .collect();
    LoadCapacity { actuators, bodies }
}
