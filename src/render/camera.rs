//! Camera validation, matrices (right-handed, wgpu depth range 0..1) and framing presets.

use glam::{Mat4, Vec3};

use super::error::RenderError;
use crate::frame::{Camera, Projection};

/// Standard views for [`Camera::preset`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraPreset {
    /// Horizontal view perpendicular to the world X axis (the actuators' usual axis), from +Z
    /// towards −Z when `up_hint` is +Y.
    Side,
    /// Straight down along −`up_hint`, with +X pointing up the image.
    Top,
    /// From above, in front and to the side: a three-quarter view.
    ThreeQuarter,
}

/// Vertical field of view of the presets (degrees).
const PRESET_FOV_DEG: f32 = 35.0;
/// The framed sphere fills this share of the image height.
const PRESET_FILL: f32 = 0.9;

fn fmt_vec(v: Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

impl Camera {
    /// A perspective camera (35° vertical field of view) that frames the sphere of radius
    /// `extent` (m) around `center` from the direction `preset` names; `up_hint` is the
    /// world's up (usually +Y; zero or non-finite means +Y).
    ///
    /// Never fails: unusable input (a non-finite centre, say) gives a camera that
    /// [`Renderer::render`](super::Renderer::render) rejects with [`RenderError::BadCamera`].
    /// A non-positive `extent` frames 1 mm.
    pub fn preset(preset: CameraPreset, center: Vec3, extent: f32, up_hint: Vec3) -> Camera {
        let up = up_hint.try_normalize().unwrap_or(Vec3::Y);
        let extent = if extent > 0.0 { extent } else { 1e-3 };
        // Horizontal direction perpendicular to X (and to up); +Z for up = +Y.
        let side = Vec3::X
            .cross(up)
            .try_normalize()
            .unwrap_or_else(|| up.any_orthonormal_vector());
        // In-plane "forward" (X made perpendicular to up).
        let ahead = up.cross(side).try_normalize().unwrap_or(Vec3::X);
        let (to_eye, cam_up) = match preset {
            CameraPreset::Side => (side, up),
            CameraPreset::Top => (up, ahead),
            CameraPreset::ThreeQuarter => {
                ((0.35 * ahead + 0.62 * up + 0.75 * side).normalize(), up)
            }
        };
        let half_fov = (0.5 * PRESET_FOV_DEG).to_radians();
        let distance = extent / (half_fov.tan() * PRESET_FILL);
        Camera {
            position: center + to_eye * distance,
            target: center,
            up: cam_up,
            fov_deg: PRESET_FOV_DEG,
            projection: Projection::Perspective,
        }
    }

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
        match self.projection {
            Projection::Perspective => {
                if !(self.fov_deg.is_finite() && self.fov_deg > 0.0 && self.fov_deg < 180.0) {
                    return bad(format!(
                        "fov_deg is {}: the vertical field of view must lie strictly between 0 and 180 degrees (45 is typical)",
                        self.fov_deg
                    ));
                }
            }
            Projection::Orthographic { height } => {
                if !(height.is_finite() && height > 0.0) {
                    return bad(format!(
                        "orthographic height is {height}: give the visible height in metres, finite and > 0 (e.g. 0.2)"
                    ));
                }
            }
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
        let proj = match self.projection {
            Projection::Perspective => glam::camera::rh::proj::directx::perspective(
                self.fov_deg.to_radians(),
                aspect,
                near,
                far,
            ),
            Projection::Orthographic { height } => {
                let (h, w) = (0.5 * height, 0.5 * height * aspect);
                glam::camera::rh::proj::directx::orthographic(-w, w, -h, h, near, far)
            }
        };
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
    /// 180 (perspective), the orthographic height is not finite and positive, or `aspect` is
    /// not finite and positive.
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
            projection: Projection::Perspective,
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
            Camera {
                projection: Projection::Orthographic { height: 0.0 },
                ..camera()
            },
            Camera {
                projection: Projection::Orthographic { height: f32::NAN },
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

    #[test]
    fn orthographic_keeps_sizes() {
        let c = Camera {
            projection: Projection::Orthographic { height: 0.2 },
            // fov_deg is ignored by the orthographic projection.
            fov_deg: 0.0,
            ..camera()
        };
        let m = c.view_proj(1.0).expect("valid ortho camera");
        let p = m.project_point3(Vec3::ZERO);
        assert!(p.x.abs() < 1e-5 && p.y.abs() < 1e-5, "{p}");
        // 0.1 m along the view's right axis is the image's right edge (half of 0.2 m).
        let right = (c.target - c.position).cross(c.up).normalize();
        let q = m.project_point3(right * 0.1);
        assert!((q.x - 1.0).abs() < 1e-4, "{q}");
    }

    #[test]
    fn presets_frame_the_sphere() {
        let center = Vec3::new(0.05, 0.02, 0.0);
        for preset in [
            CameraPreset::Side,
            CameraPreset::Top,
            CameraPreset::ThreeQuarter,
        ] {
            let c = Camera::preset(preset, center, 0.06, Vec3::Y);
            let m = c.view_proj(4.0 / 3.0).expect("preset is a valid camera");
            let p = m.project_point3(center);
            assert!(p.x.abs() < 1e-4 && p.y.abs() < 1e-4, "{preset:?}: {p}");
            // The sphere's top and bottom (seen from the camera) stay inside the image.
            let view_up = c.up
                - (c.target - c.position).normalize()
                    * c.up.dot((c.target - c.position).normalize());
            let top = m.project_point3(center + view_up.normalize() * 0.06);
            assert!(top.y > 0.5 && top.y < 1.0, "{preset:?}: {top}");
        }
        let top = Camera::preset(CameraPreset::Top, Vec3::ZERO, 1.0, Vec3::Y);
        assert!((top.position - top.target).normalize().dot(Vec3::Y) > 0.999);
        let side = Camera::preset(CameraPreset::Side, Vec3::ZERO, 1.0, Vec3::Y);
        assert!(side.position.z > 0.0 && side.position.x.abs() < 1e-6);
        // Degenerate input still gives a camera (rejected at render time if unusable).
        let odd = Camera::preset(CameraPreset::Side, Vec3::NAN, -1.0, Vec3::ZERO);
        assert!(odd.view_proj(1.0).is_err());
        assert!(
            Camera::preset(CameraPreset::Top, Vec3::ZERO, 0.0, Vec3::X)
                .view_proj(1.0)
                .is_ok()
        );
    }
}
