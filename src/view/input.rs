//! The window's camera controls: orbit (drag), pan (shift- or right-drag), zoom (wheel),
//! applied on top of the camera the scene draws with (its preset, and the follow shift).

use glam::{Quat, Vec3};

use crate::frame::Camera;

/// What the user did to the camera since the scene's: angles about the target, a distance
/// factor and a shift of eye and target together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// Turn about the camera's up axis (rad).
    pub yaw: f32,
    /// Turn about the camera's right axis (rad).
    pub pitch: f32,
    /// Distance to the target, as a factor of the scene's (1: unchanged).
    pub zoom: f32,
    /// Shift of eye and target (m).
    pub pan: Vec3,
}

impl Default for Orbit {
    fn default() -> Self {
        Orbit {
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
            pan: Vec3::ZERO,
        }
    }
}

/// The ray through pixel `(x, y)` (from the top-left corner) of an image `size` pixels drawn
/// by `camera`: its origin on the near plane and its unit direction, as the renderer projects.
pub fn pixel_ray(camera: &Camera, size: (u32, u32), x: f32, y: f32) -> Option<(Vec3, Vec3)> {
    let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
    let inv = camera.view_proj(w / h).ok()?.inverse();
    let ndc = glam::Vec2::new(2.0 * x / w - 1.0, 1.0 - 2.0 * y / h);
    let near = inv.project_point3(ndc.extend(0.0));
    let far = inv.project_point3(ndc.extend(1.0));
    let dir = (far - near).normalize_or_zero();
    (near.is_finite() && dir != Vec3::ZERO).then_some((near, dir))
}

/// Where point `p` (m) is drawn in an image `size` pixels drawn by `camera` (pixels from the
/// top-left corner); `None` behind the camera.
pub fn project(camera: &Camera, size: (u32, u32), p: Vec3) -> Option<(f32, f32)> {
    let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
    let clip = camera.view_proj(w / h).ok()? * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some(((ndc.x + 1.0) * 0.5 * w, (1.0 - ndc.y) * 0.5 * h))
}

/// Radians of orbit per pixel dragged.
const ORBIT_PER_PX: f32 = 0.008;
/// Zoom factor per wheel notch (one notch: 50 points of scroll).
const ZOOM_PER_NOTCH: f32 = 0.9;

impl Orbit {
    /// Untouched: the scene's own camera.
    pub fn is_identity(&self) -> bool {
        *self == Orbit::default()
    }

    /// Orbits by a drag of `(dx, dy)` pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * ORBIT_PER_PX;
        self.pitch = (self.pitch - dy * ORBIT_PER_PX).clamp(-1.5, 1.5);
    }

    /// Pans by a drag of `(dx, dy)` pixels of a view `height` pixels tall, seen by `camera`.
    pub fn pan_by(&mut self, camera: &Camera, dx: f32, dy: f32, height: f32) {
        let c = self.apply(camera);
        let forward = (c.target - c.position).normalize_or_zero();
        let right = forward.cross(c.up).normalize_or_zero();
        let up = right.cross(forward);
        let dist = (c.target - c.position).length();
        let per_px = 2.0 * dist * (0.5 * c.fov_deg.to_radians()).tan() / height.max(1.0);
        self.pan += (-right * dx + up * dy) * per_px;
    }

    /// Zooms by `notches` wheel notches (positive: closer).
    pub fn zoom_by(&mut self, notches: f32) {
        self.zoom = (self.zoom * ZOOM_PER_NOTCH.powf(notches)).clamp(0.05, 20.0);
    }

    /// `camera` as the user moved it; `camera` itself when untouched.
    pub fn apply(&self, camera: &Camera) -> Camera {
        if self.is_identity() {
            return *camera;
        }
        let offset = camera.position - camera.target;
        let up = camera.up.normalize_or_zero();
        let right = offset.cross(up).normalize_or_zero();
        let turn = Quat::from_axis_angle(up, self.yaw) * Quat::from_axis_angle(right, self.pitch);
        let target = camera.target + self.pan;
        Camera {
            position: target + turn * offset * self.zoom,
            target,
            ..*camera
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Projection;

    fn camera() -> Camera {
        Camera {
            position: Vec3::new(0.0, 0.3, 0.5),
            target: Vec3::new(0.0, 0.0, 0.0),
            up: Vec3::Y,
            fov_deg: 40.0,
            projection: Projection::Perspective,
        }
    }

    #[test]
    fn a_pixels_ray_passes_through_what_it_shows() {
        // Projected and cast back: the ray from a point's pixel passes through the point; the
        // centre pixel's ray runs along the view direction.
        for c in [
            camera(),
            Camera {
                projection: Projection::Orthographic { height: 0.2 },
                ..camera()
            },
        ] {
            let size = (640, 480);
            let p = Vec3::new(0.03, 0.02, -0.01);
            let (x, y) = project(&c, size, p).unwrap();
            let (o, d) = pixel_ray(&c, size, x, y).unwrap();
            let off = (p - o) - d * (p - o).dot(d);
            assert!(off.length() < 1e-5, "{off:?}");
            let (_, d) = pixel_ray(&c, size, 320.0, 240.0).unwrap();
            assert!((d - (c.target - c.position).normalize()).length() < 1e-5);
        }
    }

    #[test]
    fn untouched_is_the_scenes_camera_exactly() {
        assert_eq!(Orbit::default().apply(&camera()), camera());
    }

    #[test]
    fn orbit_keeps_the_distance_zoom_scales_it_pan_moves_both() {
        let c = camera();
        let d = (c.position - c.target).length();
        let mut o = Orbit::default();
        o.drag(100.0, 30.0);
        let m = o.apply(&c);
        assert!(((m.position - m.target).length() - d).abs() < 1e-5);
        assert!((m.position - c.position).length() > 0.1);
        o.zoom_by(2.0);
        let z = o.apply(&c);
        assert!(((z.position - z.target).length() - d * 0.81).abs() < 1e-4);
        let mut p = Orbit::default();
        p.pan_by(&c, 10.0, 0.0, 100.0);
        let q = p.apply(&c);
        assert!(((q.position - q.target) - (c.position - c.target)).length() < 1e-6);
        assert!(
            q.target.x < 0.0,
            "dragging right moves the scene right: the camera left"
        );
    }
}
