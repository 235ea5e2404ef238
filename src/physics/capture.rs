//! Snapshots of the simulation as a plain [`Frame`] for the renderer.

use glam::Vec3;

use super::sim::Sim;
use crate::render::{ActuatorView, Cuboid, Frame, JetView};

/// Flow at which the drawn jet has its reference length (m³/s): 60 L/min.
const JET_REFERENCE_FLOW: f64 = 1.0e-3;

impl Sim {
    /// The current poses, sizes and jet states as a plain [`Frame`].
    pub fn frame(&self) -> Frame {
        let mut frame = Frame {
            time: self.time() as f32,
            ground_y: self.plane_y().map(|y| y as f32),
            ..Default::default()
        };
        for (i, a) in self.actuators().iter().enumerate() {
            let base = &self.bodies()[a.base];
            let bp = base.position();
            frame.bases.push(Cuboid {
                center: bp.translation + bp.rotation * a.base_offset,
                rotation: bp.rotation,
                half_extents: a.base_half_extents,
            });
            let h = a.calibration.segment_length as f32;
            let half = Vec3::new(
                0.5 * h,
                0.5 * a.spec.thickness as f32,
                0.5 * a.spec.width as f32,
            );
            let segments = self
                .segment_poses(i)
                .into_iter()
                .map(|(center, rotation)| Cuboid {
                    center,
                    rotation,
                    half_extents: half,
                })
                .collect();
            let jet = (a.jet.flow > 0.0).then(|| {
                let (tip, dir, lateral) = a.tip(self.bodies());
                let s = a.jet.switch.side().sign() as f32;
                // The air leaves on the side opposite the thrust it produces.
                let blow = (0.5 * dir - s * lateral).normalize();
                let length =
                    (a.spec.params.length as f32 * 0.3 * (a.jet.flow / JET_REFERENCE_FLOW) as f32)
                        .clamp(0.005, 0.2);
                JetView {
                    origin: tip - s * lateral * (0.25 * a.spec.thickness as f32),
                    direction: blow,
                    length,
                    radius: 0.35 * length,
                }
            });
            frame.actuators.push(ActuatorView { segments, jet });
        }
        frame
    }
}
