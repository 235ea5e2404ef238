//! The continuum actuator's figures for the manual ("A continuum actuator"): the beam's error
//! against Euler–Bernoulli over N (linearised chain and Rapier, modes 1–3, log–log), and Model
//! D's centreline at its turning point, rod, calibrated chain and beam; walker60's left leg in
//! mid-stance, on chain and on beam legs. Prints the numbers.
//!
//! `cargo run --release --example beam_figures -- screenshots` (about a minute)

use std::path::{Path, PathBuf};

use glam::DVec3;
use jetflex::actuator::{BeamProps, ChainCalibration, Preset};
use jetflex::physics::Sim;
use jetflex::plot::{Centrelines, ErrorSeries, ErrorVsSegments, save};
use jetflex::scene::{Overrides, Scene};

const BETA_L: [f64; 3] = [1.875_104_07, 4.694_091_13, 7.854_757_44];

fn mode_slope(m: usize, x: f64, l: f64) -> f64 {
    let b = BETA_L[m] / l;
    let sigma = ((b * l).cosh() + (b * l).cos()) / ((b * l).sinh() + (b * l).sin());
    b * ((b * x).sinh() + (b * x).sin() - sigma * ((b * x).cosh() - (b * x).cos()))
}

fn scene(src: &str) -> Scene {
    Scene::parse(Path::new("beam.toml"), src, &Overrides::default()).expect("a valid scene")
}

/// Rapier's frequency of mode `m` of an `n`-segment Model D beam, set in the mode's shape.
fn rapier_mode(n: usize, m: usize, l: f64) -> f64 {
    let dt = [5e-4, 2.5e-4, 1e-4][m];
    let s = scene(&format!(
        "[sim]\ndt = {dt}\nduration = 10.0\n[[actuator]]\npreset = \"D\"\nmodel = \"beam\"\nsegments = {n}\nflow_lpm = 0\ndamping = {}\ninitial_angle_deg = 0\n",
        2.0 * dt * 0.0163
    ));
    let a = &s.actuators[0];
    let h = l / n as f64;
    let raw: Vec<f64> = (0..n)
        .map(|i| mode_slope(m, (i as f64 + 0.5) * h, l))
        .collect();
    let top = raw.iter().fold(0.0f64, |x, v| x.max(v.abs()));
    let phi: Vec<f64> = raw.iter().map(|v| 5e-3 * v / top).collect();
    let q: Vec<f64> = (0..n)
        .map(|i| if i == 0 { phi[0] } else { phi[i] - phi[i - 1] })
        .collect();
    let mut sim = Sim::new(&s);
    sim.set_joint_angles(0, &q)
        .expect("a chain on a fixed base");
    let (_, ei, mu) = d();
    let f_eb = BETA_L[m].powi(2) * (ei / (mu * l.powi(4))).sqrt() / std::f64::consts::TAU;
    let mut y = Vec::new();
    while sim.time() < 12.0 / f_eb {
        sim.step().expect("a free vibration");
        y.push((sim.states()[0].tip - a.base).dot(a.lateral()));
    }
    let t: Vec<f64> = y
        .windows(2)
        .enumerate()
        .filter(|(_, w)| (w[0] < 0.0) != (w[1] < 0.0))
        .map(|(i, w)| (i as f64 + w[0] / (w[0] - w[1])) * dt)
        .collect();
    let zeta1 = 2.0 * dt * 0.0163 / (2.0 * (0.0163f64 * 7.90e-5).sqrt());
    let zeta = zeta1 * BETA_L[m].powi(2) / BETA_L[0].powi(2);
    (t.len() - 1) as f64 / (2.0 * (t[t.len() - 1] - t[0])) / (1.0 - zeta * zeta).sqrt()
}

fn d() -> (f64, f64, f64) {
    let p = Preset::D.params();
    let b = BeamProps::from_table(&p);
    (p.length, b.ei, b.mu)
}

/// The centreline (along, across; mm) of actuator 0 of `src` at the first turning point of its
/// chord angle after `from` s.
fn turning_shape(src: &str, from: f64) -> (Vec<(f64, f64)>, f64) {
    let s = scene(src);
    let a = &s.actuators[0];
    let mut sim = Sim::new(&s);
    let (mut last, mut rising) = (0.0, false);
    loop {
        sim.step().expect("a run");
        let th = sim.states()[0].chord_angle;
        if sim.time() > from && rising && th < last {
            break;
        }
        rising = th > last;
        last = th;
    }
    let pts = centreline(&sim, a, |p| p);
    (pts, sim.states()[0].chord_angle.to_degrees())
}

/// Actuator 0's centreline (along its straight axis, across it in its bending plane; mm): the
/// pivot, then each segment's far end, each first moved by `undo` (world → the t = 0 frame).
fn centreline(
    sim: &Sim,
    a: &jetflex::scene::ActuatorSpec,
    undo: impl Fn(glam::Vec3) -> glam::Vec3,
) -> Vec<(f64, f64)> {
    let to_plane = |p: DVec3| {
        let r = p - a.base;
        (r.dot(a.axis) * 1e3, r.dot(a.lateral()) * 1e3)
    };
    let mut pts = vec![(0.0, 0.0)];
    for c in &sim.frame().actuators[0].segments {
        let end = c.center + c.rotation * glam::Vec3::X * c.half_extents.x;
        pts.push(to_plane(undo(end).as_dvec3()));
    }
    pts
}

/// walker60's left leg (actuator 0 of `path`, with `sets`) in mid-stance: its centreline (mm)
/// in the leg's own clamp frame (along the straight leg, across it in its bending plane), the
/// first time after 3 s that its tip has been on the ground for `into` s. Returns the line and
/// the time.
fn stance_shape(path: &Path, sets: &[&str], into: f64) -> (Vec<(f64, f64)>, f64) {
    let sets: Vec<jetflex::scene::SetField> = sets
        .iter()
        .map(|s| jetflex::scene::SetField::parse(s).expect("a --set"))
        .collect();
    let s = Scene::load_with_sets(path, &Overrides::default(), &sets).expect("the scene");
    let a = &s.actuators[0];
    let mut sim = Sim::new(&s);
    let mut since = None;
    loop {
        sim.step().expect("a run");
        let on = sim.tip_contacts()[0];
        since = match (on, since) {
            (true, None) => Some(sim.time()),
            (true, k) => k,
            (false, _) => None,
        };
        if sim.time() > 3.0 && since.is_some_and(|t0| sim.time() - t0 >= into) {
            break;
        }
    }
    // The clamp has moved with the chassis: undo its motion since t = 0.
    let (b0, b) = (jetflex::frame::base_cuboid(a), sim.frame().bases[0]);
    let undo = b0.rotation * b.rotation.inverse();
    let pts = centreline(&sim, a, |p| undo * (p - b.center) + b0.center);
    (pts, sim.time())
}

fn main() {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "screenshots".into()),
    );
    std::fs::create_dir_all(&dir).expect("the output folder");
    let (l, ei, mu) = d();
    let props = BeamProps::from_table(&Preset::D.params());
    let f_eb: Vec<f64> = (0..3)
        .map(|m| BETA_L[m].powi(2) * (ei / (mu * l.powi(4))).sqrt() / std::f64::consts::TAU)
        .collect();
    println!(
        "Model D beam: EI = {ei:.4e} N·m², μ = {mu:.4} kg/m; Euler–Bernoulli {:.4} / {:.4} / {:.4} Hz",
        f_eb[0], f_eb[1], f_eb[2]
    );
    let mut series = Vec::new();
    for m in 0..3 {
        let lin: Vec<(f64, f64)> = [4, 8, 16, 32, 64]
            .iter()
            .map(|&n| {
                let f = ChainCalibration::beam(l, &props, 0.1, n).natural_frequencies()[m];
                (n as f64, (f / f_eb[m] - 1.0).abs())
            })
            .collect();
        let rap: Vec<(f64, f64)> = [16, 32, 64]
            .iter()
            .map(|&n| (n as f64, (rapier_mode(n, m, l) / f_eb[m] - 1.0).abs()))
            .collect();
        println!("mode {}: linearised {lin:?}", m + 1);
        println!("mode {}: Rapier     {rap:?}", m + 1);
        series.push(ErrorSeries {
            label: format!("mode {}, linearised", m + 1),
            points: lin,
            dashed: true,
            color: m,
        });
        series.push(ErrorSeries {
            label: format!("mode {}, Rapier", m + 1),
            points: rap,
            dashed: false,
            color: m,
        });
    }
    for s in &series {
        println!("  {}: slope {:.2}", s.label, s.slope());
    }
    let fig = ErrorVsSegments {
        x_label: String::new(),
        legend_lower_right: false,
        y_label: "|f / f_Euler–Bernoulli − 1|".into(),
        series,
    };
    save(&fig, &dir, "beam_convergence").expect("the figure");
    // Model D at 60 L/min from 1 rad: its centreline at a turning point after 5 s.
    let base = "[sim]\ndt = 0.001\nduration = 10.0\n[[actuator]]\npreset = \"D\"\nflow_lpm = 60\n";
    let (beam, bt) = turning_shape(&format!("{base}model = \"beam\"\nsegments = 32\n"), 5.0);
    let (chain, ct) = turning_shape(&format!("{base}segments = 8\n"), 5.0);
    let rod_s = scene(&format!(
        "[sim]\nengine = \"rod\"\nduration = 10.0\n[[actuator]]\npreset = \"D\"\nflow_lpm = 60\n"
    ));
    let rod = jetflex::run::simulate(&rod_s, false, &mut |_, _| {}).expect("the rod");
    let amp = rod.oscillations[0].amplitude_deg;
    let th = amp.to_radians();
    let rod_line = vec![(0.0, 0.0), (l * 1e3 * th.cos(), l * 1e3 * th.sin())];
    println!("turning points: rod {amp:.1}°, chain {ct:.1}°, beam {bt:.1}° (chord angles)");
    let fig = Centrelines {
        lines: vec![
            (format!("rod, {amp:.1}°"), rod_line, 0),
            (format!("chain N = 8, {ct:.1}°"), chain, 1),
            (format!("beam N = 32, {bt:.1}°"), beam, 2),
        ],
    };
    save(&fig, &dir, "beam_shape_model_d").expect("the figure");
    // walker60's left leg 40 ms into a stance (a stance lasts about 90 ms).
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut lines = Vec::new();
    for (k, (file, sets, label)) in [
        ("walker60.toml", vec![], "chain N = 4 (walker60)"),
        ("walker60_beam.toml", vec![], "beam N = 8 (walker60_beam)"),
        (
            "walker60_beam.toml",
            vec!["actuator[*].segments=16"],
            "beam N = 16",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let (line, t) = stance_shape(&root.join(file), &sets, 0.04);
        let tip = line[line.len() - 1];
        let angles: Vec<String> = line
            .windows(2)
            .map(|w| {
                format!(
                    "{:.0}",
                    (w[1].1 - w[0].1).atan2(w[1].0 - w[0].0).to_degrees()
                )
            })
            .collect();
        println!(
            "walker60 stance, {label}: t = {t:.4} s, tip ({:.1}, {:.1}) mm in the clamp frame, \
             segments at {}° to the straight leg",
            tip.0,
            tip.1,
            angles.join(", ")
        );
        lines.push((format!("{label}, t = {t:.3} s"), line, k));
    }
    save(&Centrelines { lines }, &dir, "beam_stance_walker60").expect("the figure");
    println!("→ {}", dir.display());
}
