//! What a rig did: a run's trace read against its scene into gait, transport and regime numbers
//! (the `rig` section of `summary.json`, the columns of a `--vary` sweep), and the load capacity
//! the scene promises before anything runs ([`load`]).
//!
//! Reads the validated scene and the trace; the series analysis itself lives in
//! [`crate::gait`], which knows nothing of scenes.

pub mod intervals;
pub mod load;

pub use load::{ActuatorLoad, BodyLoad, LoadCapacity, load_capacity};

use crate::analysis::TRANSIENT_FRACTION;
use crate::gait::{self, GaitInput, GaitSummary, LegSeries, Regime};
use crate::physics::CLAMP_MASS;
use crate::scene::{ActuatorSpec, Role, Scene};
use crate::trace::Trace;
use glam::DVec3;

/// Jet kinetic power of actuator `a` at flow `q` (m³/s), in W: ½ρq³/A², the kinetic energy
/// flux of air leaving the channel at q/A; a lower bound on the pneumatic input power.
pub fn jet_power_at(rho: f64, a: &ActuatorSpec, q: f64) -> f64 {
    0.5 * rho * q.powi(3) / a.params.channel_area.powi(2)
}

/// Flow through actuator `i` at time `t` (m³/s): its supply's scheduled flow times its share,
/// or its own constant flow.
pub fn flow_at(scene: &Scene, i: usize, t: f64) -> f64 {
    let a = &scene.actuators[i];
    match a.feed {
        Some(f) => scene.supplies[f.supply].flow_at(t) * f.share,
        None => a.flow,
    }
}

/// Mean jet power of actuators `legs` over the samples `t` (W), trapezoidal in time, following
/// every scheduled supply. With a single sample, the power at that instant.
pub fn mean_jet_power(scene: &Scene, legs: &[usize], t: &[f64]) -> f64 {
    let rho = scene.sim.air_density;
    let p = |s: f64| -> f64 {
        legs.iter()
            .map(|&i| jet_power_at(rho, &scene.actuators[i], flow_at(scene, i, s)))
            .sum()
    };
    match t {
        [] => p(0.0),
        [only] => p(*only),
        _ => {
            let span = t[t.len() - 1] - t[0];
            let area: f64 = t
                .windows(2)
                .map(|w| 0.5 * (p(w[0]) + p(w[1])) * (w[1] - w[0]))
                .sum();
            area / span
        }
    }
}

/// One solid's motion over the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SolidReport {
    /// Name.
    pub name: String,
    /// "body" or "object".
    pub kind: &'static str,
    /// Its own mass (kg).
    pub mass_kg: f64,
    /// With its legs and their clamps (kg).
    pub moving_mass_kg: f64,
    /// The actuators mounted on it.
    pub actuators: Vec<String>,
    /// Along its initial forward axis (mm).
    pub net_displacement_mm: Option<f64>,
    /// Net displacement over the run's duration (mm/s).
    pub mean_speed_mm_s: Option<f64>,
    /// Its length along its forward axis (mm): the extent of its own shape, legs excluded.
    pub body_length_mm: f64,
    /// `mean_speed_mm_s` in body lengths per second.
    pub mean_speed_body_lengths_s: Option<f64>,
    /// Horizontal path length (mm).
    pub path_length_mm: Option<f64>,
    /// Yaw of its forward axis from start to end (degrees, counter-clockwise from above).
    pub heading_drift_deg: Option<f64>,
    /// Angle of the net displacement from the initial forward axis (degrees).
    pub path_angle_deg: Option<f64>,
    /// Mean jet power of its legs over the run, following scheduled supplies (W).
    pub jet_power_w: Option<f64>,
    /// Mean jet power / (moving mass · g · |mean speed|).
    pub cost_of_transport: Option<f64>,
    /// Rise of its centre against gravity over the run (mm).
    pub climb_mm: Option<f64>,
    /// The ground's slope against gravity (degrees); absent on level ground.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slope_deg: Option<f64>,
    /// Net displacement along the surface's uphill direction over the run (mm/s); absent on
    /// level ground.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uphill_speed_mm_s: Option<f64>,
    /// The share of the cost of transport that is work against gravity: climb rate / |mean
    /// speed| (the work m·g·ḣ over m·g·|v|); absent on level ground.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub climb_cost_of_transport: Option<f64>,
    /// Fraction of the analysis window it was off the ground (bodies carrying legs on a ground).
    pub airborne_fraction: Option<f64>,
    /// Its regime (bodies carrying legs).
    pub regime: Option<Regime>,
}

/// One actuator's gait over the analysis window.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ActuatorGait {
    /// Name.
    pub name: String,
    /// Stance numbers from merged bouts, and switching.
    #[serde(flatten)]
    pub leg: gait::LegSummary,
    /// Fraction of samples with a contact, before merging (the old `duty_factor`).
    pub contact_fraction: f64,
    /// Phase of the chord angle's upward zero crossings to actuator 0's (degrees).
    pub phase_deg: Option<f64>,
    /// Coherence of that phase, 0…1.
    pub phase_coherence: Option<f64>,
}

/// The `rig` section of `summary.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RigReport {
    /// The analysis window `[t0, t1]` (s): the second half of the run.
    pub window_s: [f64; 2],
    /// Contact gaps shorter than this are merged into one stance (s).
    pub stance_gap_s: f64,
    /// The run's regime: that of the first body carrying legs, else of all actuators.
    pub regime: Regime,
    /// Per solid, bodies first.
    pub solids: Vec<SolidReport>,
    /// Per actuator, in scene order.
    pub actuators: Vec<ActuatorGait>,
    /// What the jets can lift and push (from the scene alone).
    pub load: LoadCapacity,
    /// With `--spread K`: each number as median [min, max] over the K members.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spread: Option<intervals::Spread>,
}

/// The analysis window of a run ending at `end` (s): from the transient on.
pub fn window(scene: &Scene, end: f64) -> (f64, f64) {
    (TRANSIENT_FRACTION * scene.sim.duration, end)
}

/// The gait of the actuators `legs` (leg 0 of the summary is `legs[0]`), on a body whose
/// ground contacts are `grounded`.
fn gait_of(trace: &Trace, legs: &[usize], grounded: Option<&[bool]>, w: (f64, f64)) -> GaitSummary {
    gait::summarise(&GaitInput {
        t: &trace.t,
        legs: legs
            .iter()
            .map(|&i| LegSeries {
                side: &trace.side[i],
                contact: &trace.contact[i],
            })
            .collect(),
        grounded,
        window: w,
    })
}

/// The frame a rig's motion is read in: the ground plane's surface (horizontal without a
/// ground, or for a heightfield or stairs, whose mean surface is the plane), and up against the
/// scene's gravity.
pub fn surface(scene: &Scene) -> gait::SurfaceFrame {
    gait::SurfaceFrame {
        normal: scene.ground.map_or(DVec3::Y, |g| g.plane().normal()),
        up: (-scene.sim.gravity).try_normalize().unwrap_or(DVec3::Y),
    }
}

/// Reads a rig's run: motion, cost of transport, gait, regime.
pub fn report(scene: &Scene, trace: &Trace) -> RigReport {
    let end = trace.t.last().copied().unwrap_or(0.0);
    let w = window(scene, end);
    let g = scene.sim.gravity.length();
    let load = load_capacity(scene);
    let all: Vec<usize> = (0..scene.actuators.len()).collect();
    let mut run_regime = None;
    let frame = surface(scene);
    let sloped = frame.uphill().is_some();
    let solids: Vec<SolidReport> = scene
        .solids
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let m = gait::motion_on(
                &trace.t,
                &trace.solid_pos[k],
                &trace.solid_rot[k],
                s.forward,
                &frame,
            );
            let legs: Vec<usize> = all
                .iter()
                .copied()
                .filter(|&i| scene.actuators[i].mount == Some(k))
                .collect();
            let leg_mass: f64 = legs
                .iter()
                .map(|&i| load.actuators[i].leg_mass_kg + CLAMP_MASS)
                .sum();
            let mass = s.mass + leg_mass;
            let carries = s.role == Role::Body && !legs.is_empty();
            let power = carries.then(|| mean_jet_power(scene, &legs, &trace.t));
            let cot = match (&m, power) {
                (Some(m), Some(p)) => gait::cost_of_transport(p, mass, g, m.mean_speed_mm_s * 1e-3),
                _ => None,
            };
            let summary = carries.then(|| {
                let grounded = scene
                    .ground
                    .is_some()
                    .then_some(trace.grounded[k].as_slice());
                let mut g = gait_of(trace, &legs, grounded, w);
                g.regime =
                    gait::regime::with_motion(g.regime, m.as_ref().map(|m| m.mean_speed_mm_s));
                g
            });
            if run_regime.is_none() {
                run_regime = summary.as_ref().map(|s| s.regime);
            }
            SolidReport {
                name: s.name.clone(),
                kind: s.role.table(),
                mass_kg: s.mass,
                moving_mass_kg: mass,
                actuators: legs
                    .iter()
                    .map(|&i| scene.actuators[i].name.clone())
                    .collect(),
                net_displacement_mm: m.as_ref().map(|m| m.net_displacement_mm),
                mean_speed_mm_s: m.as_ref().map(|m| m.mean_speed_mm_s),
                body_length_mm: s.shape.extent_along(s.forward) * 1e3,
                mean_speed_body_lengths_s: m
                    .as_ref()
                    .map(|m| m.mean_speed_mm_s / (s.shape.extent_along(s.forward) * 1e3)),
                path_length_mm: m.as_ref().map(|m| m.path_length_mm),
                heading_drift_deg: m.as_ref().map(|m| m.heading_drift_deg),
                path_angle_deg: m.as_ref().map(|m| m.path_angle_deg),
                jet_power_w: power,
                cost_of_transport: cot,
                climb_mm: m.as_ref().map(|m| m.climb_mm),
                slope_deg: sloped.then_some(frame.slope().to_degrees()),
                uphill_speed_mm_s: m.as_ref().and_then(|m| m.uphill_speed_mm_s),
                climb_cost_of_transport: m.as_ref().filter(|_| sloped).and_then(|m| {
                    let duration = trace.t.last()? - trace.t.first()?;
                    (duration > 0.0 && m.mean_speed_mm_s != 0.0)
                        .then(|| m.climb_mm / duration / m.mean_speed_mm_s.abs())
                }),
                airborne_fraction: summary.as_ref().and_then(|s| s.airborne_fraction),
                regime: summary.map(|s| s.regime),
            }
        })
        .collect();
    // Every actuator's own gait, leg 0 of the scene as the footfall reference.
    let everyone = gait_of(trace, &all, None, w);
    let run_regime = run_regime.unwrap_or(everyone.regime);
    let reference = trace
        .theta
        .first()
        .map(|y| gait::upward_crossings(&trace.t, y, w.0))
        .unwrap_or_default();
    let from = trace.t.partition_point(|&t| t < w.0);
    let actuators = scene
        .actuators
        .iter()
        .zip(everyone.legs)
        .enumerate()
        .map(|(i, (a, leg))| {
            let p = gait::phase(
                &reference,
                &gait::upward_crossings(&trace.t, &trace.theta[i], w.0),
            );
            ActuatorGait {
                name: a.name.clone(),
                leg,
                contact_fraction: gait::duty_factor(&trace.contact[i], from),
                phase_deg: p.map(|p| p.phase_deg),
                phase_coherence: p.map(|p| p.coherence),
            }
        })
        .collect();
    RigReport {
        window_s: [w.0, w.1],
        stance_gap_s: gait::STANCE_GAP_S,
        regime: run_regime,
        solids,
        actuators,
        load,
        spread: None,
    }
}
