//! The trace of a run (every step's state) and its CSV, `trace.csv`.

use std::fmt::Write as _;

use glam::DVec3;
use rayon::prelude::*;

use crate::physics::History;
use crate::scene::Scene;

/// Every step's state, per actuator.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Actuator names (column prefixes).
    pub names: Vec<String>,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Chord angle θ (rad), `[actuator][sample]`.
    pub theta: Vec<Vec<f64>>,
    /// Switch sign s = ±1, `[actuator][sample]`.
    pub side: Vec<Vec<i8>>,
    /// Tip position (m), `[actuator][sample]`.
    pub tip: Vec<Vec<DVec3>>,
    /// Whether the tip pressed on something, `[actuator][sample]`; empty lists unless the scene
    /// is a rig (ground, bodies or objects).
    pub contact: Vec<Vec<bool>>,
    /// Names of the free bodies and objects.
    pub solid_names: Vec<String>,
    /// Their centre of mass (m), `[solid][sample]`.
    pub solid_pos: Vec<Vec<DVec3>>,
    /// Their orientation, `[solid][sample]`.
    pub solid_rot: Vec<Vec<glam::DQuat>>,
    /// Whether each solid, or a leg mounted on it, pressed on the ground, `[solid][sample]`
    /// (all false without a ground).
    pub grounded: Vec<Vec<bool>>,
}

impl Trace {
    /// The trace of a recorded simulation of `scene`.
    pub fn from_history(scene: &Scene, h: History) -> Self {
        let n = h.actuators.len();
        let mut trace = Trace {
            names: scene.actuators.iter().map(|a| a.name.clone()).collect(),
            t: h.t,
            theta: Vec::with_capacity(n),
            side: Vec::with_capacity(n),
            tip: Vec::with_capacity(n),
            contact: Vec::with_capacity(n),
            solid_names: scene.solids.iter().map(|s| s.name.clone()).collect(),
            solid_pos: Vec::with_capacity(h.solids.len()),
            solid_rot: Vec::with_capacity(h.solids.len()),
            grounded: Vec::with_capacity(h.solids.len()),
        };
        for a in h.actuators {
            trace.theta.push(a.chord_angle);
            trace.side.push(a.side);
            trace.tip.push(a.tip);
            trace.contact.push(a.contact);
        }
        for s in h.solids {
            trace.solid_pos.push(s.position);
            trace.solid_rot.push(s.rotation);
            trace.grounded.push(s.grounded);
        }
        trace
    }

    /// The trace as CSV: `t_s`, then per actuator `<name>_theta_deg,<name>_s,<name>_tip_{x,y,z}_mm`
    /// (and `<name>_contact`, 0/1, in a rig), then per body or object `<name>_{x,y,z}_mm` (centre
    /// of mass) and `<name>_yaw_deg` (heading of its local x axis about +Y, counter-clockwise seen
    /// from above). `t_s` has six decimals; the other values are the shortest text that reads
    /// back as the same single-precision number (the precision of Rapier's state), e.g.
    /// `57.29578` or `-1.25e-5`. Identical runs give identical bytes.
    pub fn to_csv(&self) -> String {
        let mut out = self.column_names().join(",");
        out.push('\n');
        // Rows in blocks formatted side by side on rayon's pool, then joined in order.
        const BLOCK: usize = 2048;
        let blocks: Vec<String> = (0..self.t.len().div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| self.csv_rows(b * BLOCK..((b + 1) * BLOCK).min(self.t.len())))
            .collect();
        out.reserve(blocks.iter().map(String::len).sum());
        for b in &blocks {
            out.push_str(b);
        }
        out
    }

    /// The names of [`Self::to_csv`]'s columns, in its order.
    pub fn column_names(&self) -> Vec<String> {
        let mut out = vec!["t_s".to_string()];
        for (i, n) in self.names.iter().enumerate() {
            for c in ["theta_deg", "s", "tip_x_mm", "tip_y_mm", "tip_z_mm"] {
                out.push(format!("{n}_{c}"));
            }
            if !self.contact[i].is_empty() {
                out.push(format!("{n}_contact"));
            }
        }
        for n in &self.solid_names {
            for c in ["x_mm", "y_mm", "z_mm", "yaw_deg"] {
                out.push(format!("{n}_{c}"));
            }
        }
        out
    }

    /// The columns of [`Self::to_csv`], named and in its order and units, at full precision:
    /// the CSV prints each value as the shortest text of its single-precision rounding (and
    /// `t_s` with six decimals), these are the doubles it rounds.
    pub fn columns(&self) -> Vec<(String, Vec<f64>)> {
        let names = self.column_names();
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(names.len());
        cols.push(self.t.clone());
        for i in 0..self.names.len() {
            cols.push(self.theta[i].iter().map(|x| x.to_degrees()).collect());
            cols.push(self.side[i].iter().map(|&s| f64::from(s)).collect());
            for c in 0..3 {
                cols.push(self.tip[i].iter().map(|p| (*p * 1e3)[c]).collect());
            }
            if !self.contact[i].is_empty() {
                cols.push(
                    self.contact[i]
                        .iter()
                        .map(|&c| if c { 1.0 } else { 0.0 })
                        .collect(),
                );
            }
        }
        for (p, r) in self.solid_pos.iter().zip(&self.solid_rot) {
            for c in 0..3 {
                cols.push(p.iter().map(|q| (*q * 1e3)[c]).collect());
            }
            cols.push(
                r.iter()
                    .map(|r| crate::gait::yaw_between(DVec3::X, *r * DVec3::X).to_degrees())
                    .collect(),
            );
        }
        names.into_iter().zip(cols).collect()
    }

    /// The CSV rows of samples `rows` (see [`Self::to_csv`]).
    fn csv_rows(&self, rows: std::ops::Range<usize>) -> String {
        let columns = 1 + 6 * self.names.len() + 4 * self.solid_names.len();
        let mut out = String::with_capacity(rows.len() * columns * 11);
        let mut float = zmij::Buffer::new();
        let mut value = |out: &mut String, x: f64| {
            out.push(',');
            out.push_str(float.format(x as f32));
        };
        let mut int = itoa::Buffer::new();
        for k in rows {
            push_fixed6(&mut out, self.t[k]);
            for i in 0..self.names.len() {
                value(&mut out, self.theta[i][k].to_degrees());
                out.push(',');
                out.push_str(int.format(self.side[i][k]));
                let p = self.tip[i][k] * 1e3;
                for c in [p.x, p.y, p.z] {
                    value(&mut out, c);
                }
                if let Some(c) = self.contact[i].get(k) {
                    out.push_str(if *c { ",1" } else { ",0" });
                }
            }
            for (p, r) in self.solid_pos.iter().zip(&self.solid_rot) {
                let q = p[k] * 1e3;
                let yaw = crate::gait::yaw_between(DVec3::X, r[k] * DVec3::X).to_degrees();
                for c in [q.x, q.y, q.z, yaw] {
                    value(&mut out, c);
                }
            }
            out.push('\n');
        }
        out
    }
}

/// Appends a time `x` ≥ 0 (s) with six decimals, rounded to the nearest millionth, without
/// `format!`'s cost; beyond 9·10¹² s as `format!` writes it.
fn push_fixed6(out: &mut String, x: f64) {
    let micro = (x * 1e6).round();
    if micro.is_nan() || micro.abs() >= 9e18 {
        let _ = write!(out, "{x:.6}");
        return;
    }
    let micro = micro as i64;
    if micro < 0 {
        out.push('-');
    }
    let m = micro.unsigned_abs();
    let mut int = itoa::Buffer::new();
    out.push_str(int.format(m / 1_000_000));
    out.push('.');
    let frac = int.format(m % 1_000_000);
    for _ in frac.len()..6 {
        out.push('0');
    }
    out.push_str(frac);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_columns_are_the_csvs_at_full_precision() {
        // A rig, so that contact and solid columns are there too: every column has the CSV's
        // header name, in its order, and prints as the CSV's text.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/walker4.toml");
        let scene = Scene::load(
            &path,
            &crate::scene::Overrides {
                duration: Some(0.05),
                ..Default::default()
            },
        )
        .expect("the bundled scene");
        let trace = crate::run::simulate(&scene, false, &mut |_, _| {})
            .expect("a short run")
            .trace;
        let csv = trace.to_csv();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
        let cols = trace.columns();
        assert_eq!(
            cols.iter().map(|c| c.0.as_str()).collect::<Vec<_>>(),
            header
        );
        assert!(
            header.iter().any(|h| h.ends_with("_contact"))
                && header.iter().any(|h| h.ends_with("_yaw_deg"))
        );
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), trace.t.len());
        for (k, (name, values)) in cols.iter().enumerate() {
            for (row, v) in rows.iter().zip(values) {
                let text = row[k];
                if name == "t_s" {
                    assert_eq!(format!("{v:.6}"), text, "{name}");
                } else {
                    assert_eq!(
                        *v as f32,
                        text.parse::<f32>().expect("a number"),
                        "{name}: {v} vs {text}"
                    );
                }
            }
        }
    }

    #[test]
    fn times_have_six_decimals_like_format() {
        let mut out = String::new();
        for dt in [0.0005, 0.001, 0.00025, 1.0 / 3.0e3] {
            for k in (0..200_000).step_by(7) {
                let t = k as f64 * dt;
                out.clear();
                push_fixed6(&mut out, t);
                assert_eq!(out, format!("{t:.6}"), "k = {k}, dt = {dt}");
            }
        }
    }
}
