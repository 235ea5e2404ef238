//! Gait and transport analysis of a rig: how far and how straight a body or object travelled,
//! what it cost, and, per actuator, its phase to actuator 0 and the fraction of time its tip
//! touched something (the duty factor of a gait diagram).
//!
//! Reads plain series only (times, positions, orientations, chord angles, contact flags).
//! [`stance`] merges contact chatter into stance bouts, [`regime`] names what a run is doing,
//! [`summary`] reads a robot's series into both.

pub mod regime;
pub mod stance;
pub mod summary;

pub use regime::{Regime, classify};
pub use stance::{LegGait, STANCE_GAP_S};
pub use summary::{GaitInput, GaitSummary, LegSeries, LegSummary, summarise};

use glam::{DQuat, DVec3};

/// How one free body or object moved over a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// Displacement along its initial forward axis, projected on the ground (mm, signed).
    pub net_displacement_mm: f64,
    /// `net_displacement_mm` / duration (mm/s, signed).
    pub mean_speed_mm_s: f64,
    /// Length of the horizontal path (mm).
    pub path_length_mm: f64,
    /// Change of heading: the forward axis's turn about +Y from start to end (degrees,
    /// counter-clockwise seen from above positive).
    pub heading_drift_deg: f64,
    /// Angle of the net horizontal displacement from the initial forward axis (degrees).
    pub path_angle_deg: f64,
    /// Rise of its centre against gravity, end minus start (mm).
    pub climb_mm: f64,
    /// On ground not level with gravity: the net displacement along the surface's uphill
    /// direction over the duration (mm/s, negative downhill); `None` on level ground.
    pub uphill_speed_mm_s: Option<f64>,
}

/// The frame motion is measured in: the ground's own surface (its unit `normal`) and the
/// direction against gravity (`up`). On level ground both are +Y; on a slope, speed, path and
/// heading are read in the tilted surface and the uphill direction is `up` projected on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceFrame {
    /// Unit normal of the ground's mean surface.
    pub normal: DVec3,
    /// Unit vector against gravity.
    pub up: DVec3,
}

impl SurfaceFrame {
    /// Horizontal ground under vertical gravity.
    pub const LEVEL: Self = Self {
        normal: DVec3::Y,
        up: DVec3::Y,
    };

    /// The part of `v` in the surface (for level ground exactly the horizontal part).
    pub fn along(&self, v: DVec3) -> DVec3 {
        if self.normal == DVec3::Y {
            horizontal(v)
        } else {
            v - self.normal * v.dot(self.normal)
        }
    }

    /// Signed angle (rad) from `a` to `b` about the normal, of their parts in the surface.
    pub fn yaw_between(&self, a: DVec3, b: DVec3) -> f64 {
        if self.normal == DVec3::Y {
            return yaw_between(a, b);
        }
        let (a, b) = (self.along(a), self.along(b));
        a.cross(b).dot(self.normal).atan2(a.dot(b))
    }

    /// Angle between the surface and the level (rad).
    pub fn slope(&self) -> f64 {
        self.normal.dot(self.up).clamp(-1.0, 1.0).acos()
    }

    /// The unit uphill direction in the surface, `None` when it is level with gravity.
    pub fn uphill(&self) -> Option<DVec3> {
        let u = self.along(self.up);
        (u.length() > 1e-9).then(|| u.normalize())
    }
}

/// Horizontal (XZ-plane) part of `v`.
fn horizontal(v: DVec3) -> DVec3 {
    DVec3::new(v.x, 0.0, v.z)
}

/// Signed angle (rad) from `a` to `b` about +Y (counter-clockwise seen from above), of their
/// horizontal parts.
pub fn yaw_between(a: DVec3, b: DVec3) -> f64 {
    let (a, b) = (horizontal(a), horizontal(b));
    a.cross(b).y.atan2(a.dot(b))
}

/// The motion of a solid whose centre went through `pos` with orientation `rot` at times `t`;
/// `forward` is its travel direction in its own frame. `None` with fewer than two samples.
pub fn motion(t: &[f64], pos: &[DVec3], rot: &[DQuat], forward: DVec3) -> Option<Motion> {
    motion_on(t, pos, rot, forward, &SurfaceFrame::LEVEL)
}

/// [`motion`] read in the ground's surface `s`: displacement, path and heading in the surface,
/// climbing against gravity, and the speed uphill on a slope.
pub fn motion_on(
    t: &[f64],
    pos: &[DVec3],
    rot: &[DQuat],
    forward: DVec3,
    s: &SurfaceFrame,
) -> Option<Motion> {
    let n = t.len().min(pos.len()).min(rot.len());
    if n < 2 {
        return None;
    }
    let f0 = s.along(rot[0] * forward);
    let f1 = s.along(rot[n - 1] * forward);
    let f0n = f0.try_normalize()?;
    let full = pos[n - 1] - pos[0];
    let d = s.along(full);
    let net = d.dot(f0n);
    let duration = t[n - 1] - t[0];
    let path: f64 = pos[..n]
        .windows(2)
        .map(|w| s.along(w[1] - w[0]).length())
        .sum();
    let heading = match f1.try_normalize() {
        Some(f1n) => s.yaw_between(f0n, f1n),
        None => f64::NAN,
    };
    let path_angle = if d.length() > 0.0 {
        s.yaw_between(f0n, d.normalize())
    } else {
        0.0
    };
    let per_s = |mm: f64| if duration > 0.0 { mm / duration } else { 0.0 };
    Some(Motion {
        net_displacement_mm: net * 1e3,
        mean_speed_mm_s: if duration > 0.0 {
            net * 1e3 / duration
        } else {
            0.0
        },
        path_length_mm: path * 1e3,
        heading_drift_deg: heading.to_degrees(),
        path_angle_deg: path_angle.to_degrees(),
        climb_mm: full.dot(s.up) * 1e3,
        uphill_speed_mm_s: s.uphill().map(|u| per_s(d.dot(u) * 1e3)),
    })
}

/// Dimensionless cost of transport P / (m·g·|v|): input power over weight times speed. `None`
/// where it is not defined (no speed, no mass).
pub fn cost_of_transport(power_w: f64, mass_kg: f64, g: f64, speed_m_s: f64) -> Option<f64> {
    let denom = mass_kg * g * speed_m_s.abs();
    (denom > 1e-12 && power_w.is_finite()).then(|| power_w / denom)
}

/// The median of `sorted` (ascending, not empty): the middle value, or the mean of the middle
/// two.
pub fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// Fraction of the samples from `from` on in which `contact` is true (0 without samples).
pub fn duty_factor(contact: &[bool], from: usize) -> f64 {
    let s = &contact[from.min(contact.len())..];
    if s.is_empty() {
        return 0.0;
    }
    s.iter().filter(|c| **c).count() as f64 / s.len() as f64
}

/// Upward zero crossings of `y(t)` at or after `t_from`, linearly interpolated (s).
pub fn upward_crossings(t: &[f64], y: &[f64], t_from: f64) -> Vec<f64> {
    t.windows(2)
        .zip(y.windows(2))
        .filter(|(tw, yw)| tw[0] >= t_from && yw[0] < 0.0 && yw[1] >= 0.0)
        .map(|(tw, yw)| tw[0] + (tw[1] - tw[0]) * (-yw[0]) / (yw[1] - yw[0]))
        .collect()
}

/// Phase of an oscillation to a reference one, from their upward zero crossings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// Circular mean of 360°·(tᵢ − t₀)/T₀ over the crossings, in (−180°, 180°]: positive lags
    /// the reference.
    pub phase_deg: f64,
    /// Length of the mean phase vector, 0…1: 1 = locked at one phase, near 0 = drifting (e.g.
    /// two different frequencies).
    pub coherence: f64,
}

/// The phase of crossings `c` relative to reference crossings `r` (at least two of each).
pub fn phase(r: &[f64], c: &[f64]) -> Option<Phase> {
    if r.len() < 2 || c.is_empty() {
        return None;
    }
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for &ti in c {
        // The reference period around ti: between the two reference crossings bracketing it.
        let k = match r.iter().rposition(|&tr| tr <= ti) {
            Some(k) if k + 1 < r.len() => k,
            _ => continue,
        };
        let phi = std::f64::consts::TAU * (ti - r[k]) / (r[k + 1] - r[k]);
        sx += phi.cos();
        sy += phi.sin();
        n += 1;
    }
    if n == 0 {
        return None;
    }
    let (mx, my) = (sx / n as f64, sy / n as f64);
    Some(Phase {
        phase_deg: my.atan2(mx).to_degrees(),
        coherence: (mx * mx + my * my).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_motion_along_forward() {
        let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        let pos: Vec<DVec3> = t.iter().map(|&t| DVec3::new(0.02 * t, 0.01, 0.0)).collect();
        let rot = vec![DQuat::IDENTITY; t.len()];
        let m = motion(&t, &pos, &rot, DVec3::X).unwrap();
        assert!((m.net_displacement_mm - 20.0).abs() < 1e-9);
        assert!((m.mean_speed_mm_s - 20.0).abs() < 1e-9);
        assert!((m.path_length_mm - 20.0).abs() < 1e-9);
        assert_eq!(m.heading_drift_deg, 0.0);
        // Backwards is negative.
        let back: Vec<DVec3> = pos.iter().map(|p| DVec3::new(-p.x, p.y, p.z)).collect();
        assert!(
            motion(&t, &back, &rot, DVec3::X)
                .unwrap()
                .net_displacement_mm
                < 0.0
        );
    }

    #[test]
    fn heading_drift_is_the_yaw_change() {
        let t = [0.0, 1.0];
        let pos = [DVec3::ZERO, DVec3::new(0.0, 0.0, -0.01)];
        let rot = [DQuat::IDENTITY, DQuat::from_rotation_y(0.3)];
        let m = motion(&t, &pos, &rot, DVec3::X).unwrap();
        // +X turned about +Y by 0.3 rad (toward −Z): counter-clockwise seen from above.
        assert!((m.heading_drift_deg - 0.3f64.to_degrees()).abs() < 1e-9);
        assert!((m.path_angle_deg.abs() - 90.0).abs() < 1e-9);
        assert!(m.net_displacement_mm.abs() < 1e-12);
    }

    #[test]
    fn phase_of_shifted_sines() {
        let dt = 1e-3;
        let t: Vec<f64> = (0..5000).map(|k| k as f64 * dt).collect();
        let f = 3.0;
        let y0: Vec<f64> = t
            .iter()
            .map(|&t| (std::f64::consts::TAU * f * t).sin())
            .collect();
        let y1: Vec<f64> = t
            .iter()
            .map(|&t| (std::f64::consts::TAU * f * t - 1.0).sin())
            .collect();
        let r = upward_crossings(&t, &y0, 0.0);
        let c = upward_crossings(&t, &y1, 0.0);
        let p = phase(&r, &c).unwrap();
        assert!((p.phase_deg - 1f64.to_degrees()).abs() < 0.5, "{p:?}");
        assert!(p.coherence > 0.999);
        // Different frequencies drift: low coherence.
        let y2: Vec<f64> = t
            .iter()
            .map(|&t| (std::f64::consts::TAU * 4.37 * t).sin())
            .collect();
        let p2 = phase(&r, &upward_crossings(&t, &y2, 0.0)).unwrap();
        assert!(p2.coherence < 0.5, "{p2:?}");
    }

    #[test]
    fn upward_crossings_are_interpolated_and_counted_once() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        // Up through zero a quarter of the way from t = 0 to 1; a sample exactly at zero
        // (t = 4) is one crossing, not two.
        let y = [-1.0, 3.0, -2.0, -2.0, 0.0, 1.0];
        assert_eq!(upward_crossings(&t, &y, 0.0), vec![0.25, 4.0]);
        let y = [-1.0, 3.0, -2.0, 2.0, -1.0, 1.0];
        assert_eq!(upward_crossings(&t, &y, 0.0), vec![0.25, 2.5, 4.5]);
        assert_eq!(upward_crossings(&t, &y, 2.0), vec![2.5, 4.5]);
        assert_eq!(upward_crossings(&t, &y, 2.5), vec![4.5]);
    }

    #[test]
    fn phase_needs_a_reference_period_and_a_crossing() {
        assert_eq!(phase(&[1.0], &[1.5]), None);
        assert_eq!(phase(&[0.0, 1.0], &[]), None);
        // Two reference crossings are one period, enough.
        let p = phase(&[0.0, 1.0], &[0.25]).unwrap();
        assert!((p.phase_deg - 90.0).abs() < 1e-9, "{p:?}");
        // A crossing outside every reference period has no phase.
        assert_eq!(phase(&[0.0, 1.0], &[1.5]), None);
        // A quarter period after the reference, twice, in periods of different lengths.
        let p = phase(&[0.0, 1.0, 3.0], &[0.25, 1.5]).unwrap();
        assert!((p.phase_deg - 90.0).abs() < 1e-9, "{p:?}");
        assert!((p.coherence - 1.0).abs() < 1e-12, "{p:?}");
        // Twice in phase and once half a period off: of the three unit vectors (0°, 0°,
        // 180°) one remains, a mean of length 1/3 at 0°.
        let p = phase(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 2.5]).unwrap();
        assert!(p.phase_deg.abs() < 1e-9, "{p:?}");
        assert!((p.coherence - 1.0 / 3.0).abs() < 1e-12, "{p:?}");
    }

    #[test]
    fn duty_factor_and_cost() {
        assert_eq!(duty_factor(&[true, false, true, true], 0), 0.75);
        assert_eq!(duty_factor(&[true, false, true, true], 2), 1.0);
        assert_eq!(duty_factor(&[], 0), 0.0);
        assert_eq!(cost_of_transport(1.0, 1.0, 10.0, 0.0), None);
        assert_eq!(cost_of_transport(1.0, 1.0, 10.0, -0.1), Some(1.0));
        // P / (m·g·|v|) = 2 W / (0.5 kg · 9.81 m/s² · 0.2 m/s).
        let cot = cost_of_transport(2.0, 0.5, 9.81, 0.2).unwrap();
        assert!((cot - 2.0 / 0.981).abs() < 1e-12, "{cot}");
    }

    #[test]
    fn speed_is_over_the_time_covered_not_the_time_since_zero() {
        // 30 mm in 1.5 s, sampled from t = 2 s to t = 3.5 s.
        let t: Vec<f64> = (0..=15).map(|k| 2.0 + k as f64 * 0.1).collect();
        // From (0.5 m, 0.01 m, −0.2 m), not the origin.
        let pos: Vec<DVec3> = t
            .iter()
            .map(|&t| DVec3::new(0.5 + 0.02 * (t - 2.0), 0.01, -0.2))
            .collect();
        let rot = vec![DQuat::IDENTITY; t.len()];
        let m = motion(&t, &pos, &rot, DVec3::X).unwrap();
        assert!((m.net_displacement_mm - 30.0).abs() < 1e-9, "{m:?}");
        assert!((m.mean_speed_mm_s - 20.0).abs() < 1e-9, "{m:?}");
        assert!(m.path_angle_deg.abs() < 1e-9, "{m:?}");
        // Out and back: no net displacement, a path angle of 0 (not NaN), the path both ways.
        let back: Vec<DVec3> = t
            .iter()
            .map(|&t| DVec3::new(0.5 + 0.02 * (0.75 - (t - 2.75).abs()), 0.01, -0.2))
            .collect();
        let m = motion(&t, &back, &rot, DVec3::X).unwrap();
        assert!(m.net_displacement_mm.abs() < 1e-9, "{m:?}");
        assert_eq!(m.path_angle_deg, 0.0, "{m:?}");
        // 14 mm out to t = 2.7 s, level to 2.8 s (the turn falls between samples), 14 mm back.
        assert!((m.path_length_mm - 28.0).abs() < 1e-9, "{m:?}");
        // Two samples at one instant: a displacement but no time, so no speed (not ±inf).
        let m = motion(&[1.0, 1.0], &pos[..2], &rot[..2], DVec3::X).unwrap();
        assert!(
            m.net_displacement_mm > 0.0 && m.mean_speed_mm_s == 0.0,
            "{m:?}"
        );
    }
}
