//! Camera validation and matrices (right-handed, wgpu depth range 0..1).

use glam::{Mat4, Vec3};

use super::frame::Camera;
use super::renderer::RenderError;

fn fmt_vec(v: Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

impl Camera {
    /// Checks the camera and returns `(distance from position to target, view matrix)`.
    fn checked_view(&self) -> Result<(f32, Mat4), RenderError> {
        let bad = |reason: String| Err(RenderError::BadCamera { reason });
        if !self.position.is_finite() || !self.target.is_finite() || !self.up.is_finite() {
            return bad(format!(
                "position {}, target {} and up {} must all be finite",
                fmt_vec(self.position),
                fmt_vec(self.target),
                fmt_vec(self.up)
            ));
        }
        if !(self.fov_deg.is_finite() && self.fov_deg > 0.0 && self.fov_deg < 180.0) {
            return bad(format!(
                "fov_deg is {}: the vertical field of view must lie strictly between 0 and 180 degrees (45 is typical)",
                self.fov_deg
            ));
        }
        let forward = self.target - self.position;
        let distance = forward.length();
        if !(distance.is_finite() && distance > 1e-9) {
            return bad(format!(
                "position and target are both {}: move the camera away from the point it looks at",
                fmt_vec(self.position)
            ));
        }
        let up_len = self.up.length();
        if !(up_len.is_finite() && up_len > 1e-12) {
            return bad(format!(
                "up is {}: give a non-zero up direction, e.g. (0, 1, 0)",
                fmt_vec(self.up)
            ));
        }
        let sin_angle = (forward / distance).cross(self.up / up_len).length();
        if sin_angle.is_nan() || sin_angle <= 1e-4 {
            return bad(format!(
                "up {} is parallel to the view direction {}: choose an up not along target - position (for a top-down view use (0, 0, -1))",
                fmt_vec(self.up),
                fmt_vec(forward / distance)
            ));
        }
        let view =
            glam::camera::rh::view::look_at_mat4(self.position, self.target, self.up / up_len);
        Ok((distance, view))
    }

    /// View and projection with explicit clip distances (m); used by the renderer, which
    /// fits them to the scene.
    pub(crate) fn view_proj_with_depth(
        &self,
        aspect: f32,
        near: f32,
        far: f32,
    ) -> Result<Mat4, RenderError> {
        let (_, view) = self.checked_view()?;
        if !(aspect.is_finite() && aspect > 0.0) {
            return Err(RenderError::BadCamera {
                reason: format!("aspect ratio {aspect} must be finite and positive"),
            });
        }
        if !(near.is_finite() && far.is_finite() && near > 0.0 && far > near) {
            return Err(RenderError::BadCamera {
                reason: format!(
                    "clip distances near {near} m and far {far} m must be finite with 0 < near < far"
                ),
            });
        }
        // Right-handed, depth 0..1 (the DirectX/WebGPU convention; what `Mat4::perspective_rh`
        // gave before glam deprecated it).
        let proj = glam::camera::rh::proj::directx::perspective(
            self.fov_deg.to_radians(),
            aspect,
            near,
            far,
        );
        Ok(proj * view)
    }

    /// Distance from `position` to `target` (m), after validating the camera.
    pub(crate) fn checked_distance(&self) -> Result<f32, RenderError> {
        self.checked_view().map(|(d, _)| d)
    }

    /// The combined view-projection matrix (right-handed, depth 0..1 as wgpu expects) for an
    /// image of the given width / height `aspect`.
    ///
    /// The clip planes sit at 1/100 and 100 times the distance from `position` to `target`.
    ///
    /// # Errors
    ///
    /// [`RenderError::BadCamera`] when any field is not finite, `position == target`, `up`
    /// is zero or parallel to the view direction, `fov_deg` is not strictly between 0 and
    /// 180, or `aspect` is not finite and positive.
    pub fn view_proj(&self, aspect: f32) -> Result<Mat4, RenderError> {
        let distance = self.checked_distance()?;
        self.view_proj_with_depth(aspect, distance * 0.01, distance * 100.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            position: Vec3::new(0.0, 0.1, 0.2),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_deg: 45.0,
        }
    }

    #[test]
    fn target_projects_to_centre() {
        let m = camera().view_proj(4.0 / 3.0).expect("valid camera");
        let p = m.project_point3(Vec3::ZERO);
        assert!(p.x.abs() < 1e-5 && p.y.abs() < 1e-5, "{p}");
        assert!(p.z > 0.0 && p.z < 1.0, "depth {p}");
    }

    #[test]
    fn rejects_bad_cameras() {
        let cases = [
            Camera {
                up: Vec3::new(0.0, 1.0, 2.0),
                ..camera()
            },
            Camera {
                target: camera().position,
                ..camera()
            },
            Camera {
                fov_deg: 0.0,
                ..camera()
            },
            Camera {
                fov_deg: 180.0,
                ..camera()
            },
            Camera {
                fov_deg: f32::NAN,
                ..camera()
            },
            Camera {
                up: Vec3::ZERO,
                ..camera()
            },
            Camera {
                position: Vec3::new(f32::INFINITY, 0.0, 0.0),
                ..camera()
            },
        ];
        for c in cases {
            match c.view_proj(1.0) {
                Err(RenderError::BadCamera { reason }) => {
                    assert!(!reason.contains('\n'), "{reason}");
                }
                other => panic!("{c:?} gave {other:?}"),
            }
        }
        assert!(matches!(
            camera().view_proj(0.0),
            Err(RenderError::BadCamera { .. })
        ));
    }
}
