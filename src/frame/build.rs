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

/// The jet cones at a tip with unit direction `dir` and unit lateral `lateral`: the open
/// channel's, blowing to the side opposite the thrust sign `s` (±1), and the closed channel's,
/// blowing to the other side, each as long as its share of `flow` (m³/s) makes it (`shares`:
/// open, closed). A channel carrying under 1% of the flow shows none; no flow shows neither.
pub fn jet_views(
    spec: &ActuatorSpec,
    flow: f64,
    shares: (f64, f64),
    s: f32,
    tip: Vec3,
    dir: Vec3,
    lateral: Vec3,
) -> (Option<JetView>, Option<JetView>) {
    (
        jet_view(spec, flow, shares.0, s, tip, dir, lateral),
        jet_view(spec, flow, shares.1, -s, tip, dir, lateral),
    )
}

/// One channel's cone: `share` of `flow` leaving on the side opposite the thrust sign `s`.
fn jet_view(
    spec: &ActuatorSpec,
    flow: f64,
    share: f64,
    s: f32,
    tip: Vec3,
    dir: Vec3,
    lateral: Vec3,
) -> Option<JetView> {
    /// The share below which a channel shows no plume.
    const MIN_SHARE: f64 = 0.01;
    if flow <= 0.0 || share.is_nan() || share < MIN_SHARE {
        return None;
    }
    let blow = (0.5 * dir - s * lateral).normalize();
    let length = (spec.params.length as f32 * 0.3 * (share * flow / JET_REFERENCE_FLOW) as f32)
        .clamp(0.005, 0.2);
    Some(JetView {
        origin: tip - s * lateral * (0.25 * spec.thickness as f32),
        direction: blow,
        length,
        radius: 0.35 * length,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ActuatorSpec {
        crate::scene::Scene::parse(
            std::path::Path::new("t.toml"),
            "[[actuator]]\npreset = \"A\"\nflow_lpm = 60\n",
            &Default::default(),
        )
        .expect("a one-actuator scene")
        .actuators[0]
            .clone()
    }

    #[test]
    fn each_channel_blows_its_own_side_as_long_as_its_share() {
        let a = spec();
        let (tip, dir, lateral) = (Vec3::new(0.08, 0.0, 0.0), Vec3::X, Vec3::Y);
        let q = 1.0e-3;
        let (open, closed) = jet_views(&a, q, (0.75, 0.25), 1.0, tip, dir, lateral);
        let (open, closed) = (open.unwrap(), closed.unwrap());
        // The thrust is toward +lateral, so the open channel's air leaves toward −lateral and
        // the closed channel's toward +lateral.
        assert!(open.direction.dot(lateral) < 0.0 && closed.direction.dot(lateral) > 0.0);
        assert!((open.length / closed.length - 3.0).abs() < 1e-5);
        // A sealed wall: one plume, as long as before the free wall existed.
        let (sealed, none) = jet_views(&a, q, (1.0, 0.0), 1.0, tip, dir, lateral);
        assert!(none.is_none());
        assert!((sealed.unwrap().length - 0.08 * 0.3).abs() < 1e-6);
        // No flow: neither.
        assert_eq!(
            jet_views(&a, 0.0, (0.5, 0.5), 1.0, tip, dir, lateral),
            (None, None)
        );
    }
}
