//! Builds the plain [`Frame`](super::Frame) pieces from plain actuator states, for both engines:
//! the actuator's orientation, the base block and the jet cone. No Rapier types, no GPU.

use glam::{Mat3, Quat, Vec3};

use super::{Cuboid, JetView};
use crate::scene::ActuatorSpec;

/// Flow at which the drawn jet has its reference length (m³/s): 60 L/min.
const JET_REFERENCE_FLOW: f64 = 1.0e-3;

/// Orientation of the straight actuator: local x = axis, y = lateral, z = bending normal.
pub fn actuator_frame(spec: &ActuatorSpec) -> Quat {
    Quat::from_mat3(&Mat3::from_cols(
        spec.axis.as_vec3(),
        spec.lateral().as_vec3(),
        spec.normal.as_vec3(),
    ))
    .normalize()
}

/// The base block behind the pivot, a bit larger than the actuator's section.
pub fn base_cuboid(spec: &ActuatorSpec) -> Cuboid {
    let (t, w) = (spec.thickness as f32, spec.width as f32);
    let half = Vec3::new(
        0.5 * (0.15 * spec.params.length as f32).max(t),
        0.8 * t,
        0.8 * w,
    );
    let rotation = actuator_frame(spec);
    Cuboid {
        center: spec.base.as_vec3() + rotation * Vec3::new(-half.x, 0.0, 0.0),
        rotation,
        half_extents: half,
    }
}

/// The jet cone at a tip with unit direction `dir` and unit lateral `lateral`, blowing to the
/// side opposite the thrust sign `s` (±1). `None` without flow or inside the stall band.
pub fn jet_view(
    spec: &ActuatorSpec,
    flow: f64,
    stalled: bool,
    s: f32,
    tip: Vec3,
    dir: Vec3,
    lateral: Vec3,
) -> Option<JetView> {
    if flow <= 0.0 || stalled {
        return None;
    }
    let blow = (0.5 * dir - s * lateral).normalize();
    let length =
        (spec.params.length as f32 * 0.3 * (flow / JET_REFERENCE_FLOW) as f32).clamp(0.005, 0.2);
    Some(JetView {
        origin: tip - s * lateral * (0.25 * spec.thickness as f32),
        direction: blow,
        length,
        radius: 0.35 * length,
    })
}
