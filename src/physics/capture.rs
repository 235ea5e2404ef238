//! Snapshots of the simulation as a plain [`Frame`] for the renderer.

use glam::Vec3;

use super::sim::Sim;
use crate::frame::{
    ActuatorView, Cuboid, Frame, SolidRole, SolidShape, SolidView, actuator_frame, base_cuboid,
    jet_views,
};
use crate::scene::{Role, Shape};
use rapier3d::prelude::Pose;

impl Sim {
    /// The current poses, sizes and jet states as a plain [`Frame`].
    pub fn frame(&self) -> Frame {
        let mut frame = Frame {
            time: self.time() as f32,
            ground_y: self.plane_y().map(|y| y as f32),
            terrain: self.terrain_view(),
            ..Default::default()
        };
        for (i, (a, bodies)) in self.actuators_in_worlds().enumerate() {
            // The block moves with its root (a clamp on a free body; a fixed base stays put).
            let b0 = base_cuboid(&a.spec);
            frame.bases.push(match a.spec.mount {
                None => b0,
                Some(_) => {
                    // The block's pose relative to the mount is that at t = 0.
                    let mount0 = Pose::from_parts(a.spec.base.as_vec3(), actuator_frame(&a.spec));
                    let moved = a.mount_pose(bodies) * mount0.inverse();
                    Cuboid {
                        center: moved * b0.center,
                        rotation: moved.rotation * b0.rotation,
                        half_extents: b0.half_extents,
                    }
                }
            });
            let h = a.calibration.segment_length as f32;
            let half = Vec3::new(
                0.5 * h,
                0.5 * a.spec.thickness as f32,
                0.5 * a.spec.width as f32,
            );
            let segments = self
                .segment_poses(i)
                .map(|(center, rotation)| Cuboid {
                    center,
                    rotation,
                    half_extents: half,
                })
                .collect();
            let (tip, dir, lateral) = a.tip(bodies);
            let s = a.jet.switch.side().sign() as f32;
            let (jet, counter_jet) =
                jet_views(&a.spec, a.jet.flow, a.jet.shares, s, tip, dir, lateral);
            frame.actuators.push(ActuatorView {
                segments,
                jet,
                counter_jet,
            });
        }
        for w in &self.worlds {
            for (k, s) in w.solids.iter().enumerate() {
                if !w.solid_shown(k) {
                    continue;
                }
                let st = w.solid_state(k);
                // The body's frame is its centre of mass (uniform density).
                let (center, rotation) = (st.position.as_vec3(), st.rotation.as_quat());
                frame.solids.push(SolidView {
                    center,
                    rotation,
                    shape: match s.spec.shape {
                        Shape::Box { half_extents } => SolidShape::Box {
                            half_extents: half_extents.as_vec3(),
                        },
                        Shape::Capsule {
                            radius,
                            half_length,
                        } => SolidShape::Capsule {
                            radius: radius as f32,
                            half_length: half_length as f32,
                        },
                        Shape::Sphere { radius } => SolidShape::Sphere {
                            radius: radius as f32,
                        },
                    },
                    role: match s.spec.role {
                        Role::Body => SolidRole::Body,
                        Role::Object => SolidRole::Object,
                    },
                });
            }
        }
        frame
    }
}
