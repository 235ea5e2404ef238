//! Shared test helpers: an independent rod integrator (the reference the engine is checked
//! against), Table II as printed in the paper, and small utilities.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// Table II, typed in from the paper (not read from the library's presets):
/// (name, l m, I kg·m², k N·m/rad, c N·m·s/rad, [(Q L/min, Ψ deg); 2]); A = 2.80e-5 m².
/// (name, l, I, k, c, [(Q, Ψ); 2]) of one model.
pub type Model = (&'static str, f64, f64, f64, f64, [(f64, f64); 2]);

pub const TABLE_II: [Model; 4] = [
    (
        "A",
        0.080,
        2.58e-5,
        0.0391,
        2.22e-4,
        [(30.0, 6.0), (60.0, 10.0)],
    ),
    (
        "B",
        0.100,
        4.03e-5,
        0.0206,
        1.96e-4,
        [(20.0, 10.0), (60.0, 19.0)],
    ),
    (
        "C",
        0.120,
        5.80e-5,
        0.0173,
        1.92e-4,
        [(20.0, 10.0), (60.0, 24.0)],
    ),
    (
        "D",
        0.140,
        7.90e-5,
        0.0163,
        2.57e-4,
        [(30.0, 21.0), (60.0, 35.0)],
    ),
];
pub const AREA: f64 = 2.80e-5;

/// The bundled scene of each Table II model, A to D.
pub const SCENES: [&str; 4] = [
    "model_a.toml",
    "model_b.toml",
    "model_c.toml",
    "model_d.toml",
];

/// The two flows (L/min) at which Table II gives Ψ for model `m` (0..4 = A..D).
pub fn table_flows(m: usize) -> [f64; 2] {
    TABLE_II[m].5.map(|(q, _)| q)
}
pub const RHO: f64 = 1.2;

/// The paper's rod: I θ'' + c θ' + k θ = s·F·l.
#[derive(Clone, Copy, Debug)]
pub struct Rod {
    pub l: f64,
    pub i: f64,
    pub k: f64,
    pub c: f64,
    /// F (N).
    pub f: f64,
    /// Ψ (rad).
    pub psi: f64,
}

impl Rod {
    /// Model `m` (0..4 = A..D) of Table II at flow `q_lpm`, Ψ interpolated linearly between the two
    /// table points (and extrapolated), clamped at 0.
    pub fn table(m: usize, q_lpm: f64) -> Self {
        let (_, l, i, k, c, [(q0, p0), (q1, p1)]) = TABLE_II[m];
        let psi_deg = (p0 + (p1 - p0) * (q_lpm - q0) / (q1 - q0)).max(0.0);
        let q = q_lpm / 60_000.0;
        Self {
            l,
            i,
            k,
            c,
            f: RHO * q * q / AREA,
            psi: psi_deg.to_radians(),
        }
    }

    fn accel(&self, th: f64, om: f64, s: f64) -> f64 {
        (s * self.f * self.l - self.c * om - self.k * th) / self.i
    }

    fn rk4(&self, th: f64, om: f64, s: f64, h: f64) -> (f64, f64) {
        let (k1t, k1o) = (om, self.accel(th, om, s));
        let (k2t, k2o) = (
            om + 0.5 * h * k1o,
            self.accel(th + 0.5 * h * k1t, om + 0.5 * h * k1o, s),
        );
        let (k3t, k3o) = (
            om + 0.5 * h * k2o,
            self.accel(th + 0.5 * h * k2t, om + 0.5 * h * k2o, s),
        );
        let (k4t, k4o) = (om + h * k3o, self.accel(th + h * k3t, om + h * k3o, s));
        (
            th + h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t),
            om + h / 6.0 * (k1o + 2.0 * k2o + 2.0 * k3o + k4o),
        )
    }

    /// Integrates from θ₀ at rest with small RK4 steps `h`; a switch (s → −1 at θ ≥ Ψ,
    /// s → +1 at θ ≤ −Ψ) inside a step is located by bisection on the step length. Returns
    /// upward zero-crossing times (located by bisection too) and the samples at each step.
    pub fn run(&self, theta0: f64, duration: f64, h: f64) -> RodRun {
        let mut s = if theta0 > 0.0 { -1.0 } else { 1.0 };
        let (mut t, mut th, mut om) = (0.0, theta0, 0.0);
        let mut ups = Vec::new();
        let mut downs = Vec::new();
        let mut samples = vec![(t, th)];
        let crosses = |s: f64, th: f64| (s > 0.0 && th >= self.psi) || (s < 0.0 && th <= -self.psi);
        while t < duration {
            let (nt, no) = self.rk4(th, om, s, h);
            if crosses(s, nt) {
                // Bisect for the switching instant within this step.
                let (mut lo, mut hi) = (0.0, h);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if crosses(s, self.rk4(th, om, s, mid).0) {
                        hi = mid
                    } else {
                        lo = mid
                    }
                }
                let (st, so) = self.rk4(th, om, s, hi);
                if th < 0.0 && st >= 0.0 {
                    ups.push(t + self.bisect_zero(th, om, s, hi));
                } else if th >= 0.0 && st < 0.0 {
                    downs.push(t + self.bisect_zero(th, om, s, hi));
                }
                t += hi;
                th = st;
                om = so;
                s = -s;
            } else {
                if th < 0.0 && nt >= 0.0 {
                    ups.push(t + self.bisect_zero(th, om, s, h));
                } else if th >= 0.0 && nt < 0.0 {
                    downs.push(t + self.bisect_zero(th, om, s, h));
                }
                t += h;
                th = nt;
                om = no;
            }
            samples.push((t, th));
        }
        RodRun {
            ups,
            downs,
            samples,
        }
    }

    /// Where θ passes zero within the step of length `h` from (θ, ω), by bisection, in either
    /// direction.
    fn bisect_zero(&self, th: f64, om: f64, s: f64, h: f64) -> f64 {
        let rising = th < 0.0;
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if (self.rk4(th, om, s, mid).0 >= 0.0) == rising {
                hi = mid
            } else {
                lo = mid
            }
        }
        0.5 * (lo + hi)
    }
}

pub struct RodRun {
    /// Upward zero crossings (s).
    pub ups: Vec<f64>,
    /// Downward zero crossings (s).
    pub downs: Vec<f64>,
    pub samples: Vec<(f64, f64)>,
}

impl RodRun {
    /// Mean frequency over the upward crossings at t ≥ `from`.
    pub fn frequency(&self, from: f64) -> Option<f64> {
        let u: Vec<f64> = self.ups.iter().copied().filter(|&t| t >= from).collect();
        (u.len() >= 2).then(|| (u.len() - 1) as f64 / (u[u.len() - 1] - u[0]))
    }

    /// Still oscillating in the last second: half peak-to-peak > 1° and a zero crossing.
    pub fn sustained(&self) -> bool {
        let end = self.samples.last().unwrap().0;
        let tail: Vec<f64> = self
            .samples
            .iter()
            .filter(|s| s.0 >= end - 1.0)
            .map(|s| s.1)
            .collect();
        let hi = tail.iter().cloned().fold(f64::MIN, f64::max);
        let lo = tail.iter().cloned().fold(f64::MAX, f64::min);
        let crosses = tail.windows(2).any(|w| (w[0] < 0.0) != (w[1] < 0.0));
        0.5 * (hi - lo) > 1f64.to_radians() && crosses
    }
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A bundled scene's path.
pub fn scene(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// A bundled scene's path as a command-line argument.
pub fn scene_arg(name: &str) -> String {
    scene(name).to_string_lossy().into_owned()
}

/// The rig report of `scene` turned by `deg` about the vertical (`spread::turn`), run whole.
pub fn turned_rig(scene: &jetflex::scene::Scene, deg: f64) -> jetflex::rig::RigReport {
    let mut s = scene.clone();
    jetflex::spread::turn(&mut s, deg);
    jetflex::run::simulate(&s, false, &mut |_, _| {})
        .unwrap()
        .rig
        .unwrap()
}

/// Loads a scene with overrides.
/// `s` with its lone chains stepped by Rapier's multibody (`sim.chain_solver = "rapier"`): the
/// golden images and the other machine's renders of them (`../shared/renders/`) were made so,
/// and the cross-machine bounds hold only for the same poses. The planar solver that steps such
/// chains by default follows Rapier's to about 0.1° (`physics/planar.rs`), a few pixels' edge.
pub fn rapier_chain(mut s: jetflex::scene::Scene) -> jetflex::scene::Scene {
    s.sim.chain_solver = jetflex::scene::ChainSolver::Rapier;
    s
}

pub fn load(
    path: &Path,
    segments: Option<usize>,
    flow_lpm: Option<f64>,
    duration: Option<f64>,
) -> jetflex::scene::Scene {
    jetflex::scene::Scene::load(
        path,
        &jetflex::scene::Overrides {
            segments,
            flow_lpm,
            duration,
            engine: None,
            envelope: None,
            video: None,
        },
    )
    .expect("bundled scene loads")
}

impl RodRun {
    /// Half the peak-to-peak angle (degrees) over the samples at t ≥ `from`.
    pub fn amplitude_deg(&self, from: f64) -> f64 {
        let tail = self.samples.iter().filter(|s| s.0 >= from).map(|s| s.1);
        let (lo, hi) = tail.fold((f64::MAX, f64::MIN), |(lo, hi), y| (lo.min(y), hi.max(y)));
        0.5 * (hi - lo).to_degrees()
    }
}

/// The manual's text: README.md, then the pages of docs/src in docs/src/SUMMARY.md's order (the
/// figures the tests hold live in the manual's tables, most of them in docs/src).
pub fn manual_text() -> &'static str {
    // Read once for the whole test binary: every held figure comes from the same files.
    static MANUAL: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    MANUAL.get_or_init(|| {
        let read = |p: &std::path::Path| {
            std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        };
        let src = root().join("docs/src");
        let mut text = read(&root().join("README.md"));
        let mut seen = Vec::new();
        for line in read(&src.join("SUMMARY.md")).lines() {
            // `- [Title](page.md)` (or `[Title](page.md)` for a prefix chapter)
            let Some((_, rest)) = line.split_once("](") else {
                continue;
            };
            let Some((page, _)) = rest.split_once(')') else {
                continue;
            };
            let page = page.split('#').next().unwrap_or_default();
            if page.ends_with(".md") && !seen.iter().any(|p| p == page) {
                seen.push(page.to_string());
                text.push('\n');
                text.push_str(&read(&src.join(page)));
            }
        }
        assert!(!seen.is_empty(), "docs/src/SUMMARY.md lists no pages");
        text
    })
}

/// The rows of the manual's table whose header line starts with `header` (README.md, then
/// docs/src in SUMMARY order: [`manual_text`]): each row's cells, trimmed, without the header
/// and the `| --- |` line. Panics (a test failure) when the manual has no such table: a test that
/// holds the manual must find what it holds.
pub fn manual_table(header: &str) -> Vec<Vec<String>> {
    let mut lines = manual_text().lines().skip_while(|l| !l.starts_with(header));
    assert!(
        lines.next().is_some(),
        "the manual (README.md and docs/src/*.md) has no table starting `{header}`"
    );
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

/// A number as the manual prints it (`+0.35%`, `−0.06%`, `6.4717 Hz`, `15.43°`): its value and
/// its stated precision, one unit of its last digit.
pub fn manual_figure(cell: &str) -> Option<(f64, f64)> {
    let s = cell.replace('−', "-");
    let num: String = s
        .trim()
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '+' | '-' | '.'))
        .collect();
    let value: f64 = num.parse().ok()?;
    let decimals = num.split_once('.').map_or(0, |(_, d)| d.len());
    Some((value, 10f64.powi(-(decimals as i32))))
}

/// Of two signed errors, the one larger in size (the manual quotes the signed worst).
pub fn worse(a: f64, b: f64) -> f64 {
    if b.abs() > a.abs() { b } else { a }
}

/// The manual's table of the checks without the jet (docs/src/references.md).
pub const NO_JET: &str = "| check (no jet; Rapier, 1 ms × 1)";

/// Holds `measured` against the manual's cell in the table starting `header`, row `label`
/// (its first cell starts with it), column `col` (0 = the first after the label), at 3× the
/// precision the cell is printed to. `Err` names the cell and both numbers.
pub fn hold_manual(header: &str, label: &str, col: usize, measured: f64) -> Result<(), String> {
    let rows = manual_table(header);
    let row = rows
        .iter()
        .find(|r| r[0].starts_with(label))
        .ok_or_else(|| format!("manual `{header}` has no row `{label}`"))?;
    let cell = row
        .get(col + 1)
        .ok_or_else(|| format!("manual `{header}` row `{label}` has no column {col}"))?;
    let (value, unit) =
        manual_figure(cell).ok_or_else(|| format!("manual `{label}`: `{cell}` is not a figure"))?;
    if (measured - value).abs() <= 3.0 * unit {
        Ok(())
    } else {
        Err(format!(
            "manual `{label}` column {col}: `{cell}`, measured {measured:+.4} (held at ±{:.4})",
            3.0 * unit
        ))
    }
}

/// Fails unless `extrema` (an engine's exact extrema, `(t, θ)`) are the local extrema of the
/// reference `samples` (10 µs apart): as many, each within a sample step, its value within the
/// sampling's (ω·h)²/2 ≈ 10⁻⁷ of it plus the reference's own error (10⁻⁹ rad after 10 s).
pub fn assert_extrema_match(label: &str, extrema: &[(f64, f64)], samples: &[(f64, f64)]) {
    let y = samples;
    let sampled: Vec<(f64, f64)> = (1..y.len() - 1)
        .filter(|&j| {
            (y[j].1 > y[j - 1].1 && y[j].1 >= y[j + 1].1)
                || (y[j].1 < y[j - 1].1 && y[j].1 <= y[j + 1].1)
        })
        .map(|j| y[j])
        .collect();
    if extrema.len() != sampled.len() {
        let k = extrema
            .iter()
            .zip(&sampled)
            .position(|(a, b)| (a.0 - b.0).abs() > 1e-5)
            .unwrap_or(extrema.len().min(sampled.len()));
        panic!(
            "{label}: {} extrema, the reference {}; first difference at #{k}: {:?} vs {:?}",
            extrema.len(),
            sampled.len(),
            extrema.get(k),
            sampled.get(k)
        );
    }
    for (&(te, ye), &(ts, ys)) in extrema.iter().zip(&sampled) {
        assert!(
            (te - ts).abs() <= 1e-5,
            "{label}: extremum at {te} vs {ts} s"
        );
        assert!(
            (ye - ys).abs() <= 1e-6 * ye.abs() + 1e-8,
            "{label}: extremum {ye} vs {ys}"
        );
    }
}
