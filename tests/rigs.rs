//! Contract (the multi-actuator rigs): a supply's manifold splits its flow by weights, the
//! twelve-actuator array of Figs. 13–14 runs every chain at a single Model A chain's frequency
//! (≤ 1e-6 relative), a scheduled supply changes the flow over time, and bad supplies are clear
//! errors; and each bundled rig's figures in the manual (docs/src/bundled-rigs.md) hold, read from the files the binary writes
//! (`summary.json` → `rig`, `trace.csv`'s `_contact` and `_yaw_deg` columns): speeds,
//! displacements and cost of transport within 10%, leg frequencies within 1%, phases within 10°,
//! duty factors within 10% (or exactly 0 where the manual says a tip never touches), with jet
//! power Σ ½ρq³/A² and thrust ρq²/A recomputed here from Table II.

use std::path::Path;

use crate::common::{AREA, RHO, TABLE_II, load, root};
use jetflex::actuator::m3s_to_lpm;
use jetflex::physics::Sim;
use jetflex::run::simulate;
use jetflex::scene::{Overrides, Scene};

#[test]
fn array12_runs_every_actuator_at_its_share_and_the_single_frequency() {
    let s = load(&root().join("scenes/array12.toml"), None, None, Some(5.0));
    assert_eq!(s.actuators.len(), 12);
    let total: f64 = s.actuators.iter().map(|a| m3s_to_lpm(a.flow)).sum();
    assert!(
        (total - m3s_to_lpm(s.supplies[0].flow_at(0.0))).abs() < 1e-9,
        "q_i sum to the supply: {total}"
    );
    let run = simulate(&s, false, &mut |_, _| {}).unwrap();
    let freq = |s: &Scene| {
        simulate(s, false, &mut |_, _| {}).unwrap().oscillations[0]
            .frequency_hz
            .unwrap()
    };
    let q = m3s_to_lpm(s.actuators[0].flow);
    let alone = s
        .with_overrides(&Overrides {
            flow_lpm: Some(q),
            ..Default::default()
        })
        .unwrap();
    // The manual's reference: the bundled single Model A scene at N = 8, same step and duration.
    let model_a = load(
        &root().join("scenes/model_a.toml"),
        Some(8),
        Some(q),
        Some(5.0),
    );
    assert_eq!(model_a.sim.dt, alone.sim.dt, "same step as the array");
    assert_eq!(
        model_a.actuators[0].initial_angle,
        s.actuators[0].initial_angle
    );
    for (i, (a, o)) in s.actuators.iter().zip(&run.oscillations).enumerate() {
        assert!(
            (m3s_to_lpm(a.flow) - 60.0).abs() < 1e-9,
            "{}: equal weights give 60 L/min",
            a.name
        );
        assert!(o.sustained.is_yes(), "{} does not sustain", a.name);
        let f = o.frequency_hz.unwrap();
        // Twelve non-touching chains, each its own Rapier world: cross-talk of any size shows
        // against the same chain alone (same base, same start).
        let mut one = alone.clone();
        one.actuators = vec![alone.actuators[i].clone()];
        // And against model_a.toml's chain started with the same bend (the odd actuators start
        // at −1 rad: a mirror image, whose f32 rounding differs, docs/src/bundled-rigs.md).
        let mut single = model_a.clone();
        single.actuators[0].initial_angle = a.initial_angle;
        for (reference, what) in [
            (freq(&one), "its own chain alone"),
            (freq(&single), "model_a.toml at N = 8, same start"),
        ] {
            assert!(
                ((f - reference) / reference).abs() <= 1e-6,
                "{}: {f} Hz vs {what} {reference} Hz",
                a.name
            );
        }
    }
}

fn scene(src: &str) -> jetflex::Result<Scene> {
    Scene::parse(Path::new("rig.toml"), src, &Overrides::default())
}

const TWO: &str = "[[actuator]]\nname = \"a\"\npreset = \"D\"\n[[actuator]]\nname = \"b\"\npreset = \"D\"\nbase_mm = [0.0, 40.0, 0.0]\n";

#[test]
fn weights_split_the_flow() {
    let s = scene(&format!(
        "{TWO}[[supply]]\nflow_lpm = 90\nactuators = [\"a\", \"b\"]\nweights = [1.0, 2.0]\n"
    ))
    .unwrap();
    assert!((m3s_to_lpm(s.actuators[0].flow) - 30.0).abs() < 1e-9);
    assert!((m3s_to_lpm(s.actuators[1].flow) - 60.0).abs() < 1e-9);
}

#[test]
fn a_scheduled_supply_ramps_the_flow() {
    let s = scene(&format!("{TWO}[sim]\nduration = 1.0\n[[supply]]\nschedule = [[0.0, 0.0], [1.0, 120.0]]\nactuators = [\"a\", \"b\"]\n")).unwrap();
    let mut sim = Sim::new(&s);
    while sim.time() < 0.5 - 0.25 * sim.dt() {
        sim.step().unwrap();
    }
    // t = 0.5 s: half of 120 L/min, split in two.
    assert!(
        (m3s_to_lpm(sim.flow(0)) - 30.0).abs() < 0.1,
        "{}",
        m3s_to_lpm(sim.flow(0))
    );
    let mut rod = s.clone();
    rod.sim.engine = jetflex::scene::Engine::Rod;
    let e = simulate(&rod, false, &mut |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("constant flows"), "{e}");
}

#[test]
fn bad_supplies_name_the_field_and_line() {
    for (supply, field, needle) in [
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"zz\"]\n",
            "supply[0].actuators",
            "`zz`",
        ),
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"b\"]\nweights = [1.0, -1.0]\n",
            "supply[0].weights",
            "≥ 0",
        ),
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"b\"]\nweights = [0.0, 0.0]\n",
            "supply[0].weights",
            "all zero",
        ),
        (
            "[[supply]]\nschedule = [[0.0, 10.0], [2.0, 20.0], [2.0, 30.0]]\nactuators = [\"a\", \"b\"]\n",
            "supply[0].schedule",
            "strictly increasing",
        ),
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"a\"]\n",
            "supply[0].actuators",
            "fed twice",
        ),
    ] {
        let src = format!("{TWO}{supply}");
        let e = scene(&src).unwrap_err().to_string();
        assert!(
            e.contains(&format!("field `{field}`")) && e.contains(needle),
            "{e}"
        );
        assert!(e.starts_with("rig.toml:"), "names file and line: {e}");
    }
    let e = scene(&format!(
        "{TWO}[[supply]]\nflow_lpm = 60\nactuators = [\"a\"]\n"
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("actuator[1].flow_lpm") && e.contains("missing"),
        "{e}"
    );
    let e = scene("[[actuator]]\nname = \"a\"\npreset = \"D\"\nflow_lpm = 60\n[[supply]]\nflow_lpm = 60\nactuators = [\"a\"]\n").unwrap_err().to_string();
    assert!(
        e.contains("actuator[0].flow_lpm") && e.contains("supply"),
        "{e}"
    );
}

/// `scene` reflected through the plane x = 0: positions and directions mirrored. A reflection
/// flips cross products, so the bending normal is −R·n to keep each lateral direction R·b and
/// every initial bend the mirror image of the original.
fn mirrored(mut s: Scene) -> Scene {
    let r = |v: glam::DVec3| glam::DVec3::new(-v.x, v.y, v.z);
    for a in &mut s.actuators {
        a.base = r(a.base);
        a.axis = r(a.axis);
        a.normal = -r(a.normal);
    }
    for b in &mut s.solids {
        assert_eq!(
            b.rotation,
            glam::DQuat::IDENTITY,
            "the bundled rigs start unrotated"
        );
        b.position = r(b.position);
    }
    s
}

fn displacement_x(s: &Scene, solid: usize) -> f64 {
    let run = simulate(s, false, &mut |_, _| {}).unwrap();
    let p = &run.trace.solid_pos[solid];
    (p[p.len() - 1].x - p[0].x) * 1e3
}

#[test]
fn walker4_crawls_forward_and_its_mirror_image_backward() {
    let s = load(&root().join("scenes/walker4.toml"), None, None, Some(5.0));
    // A tenth of the 100 mm body length in 5 s.
    let body = 100.0;
    let dx = displacement_x(&s, 0);
    assert!(dx > 0.1 * body, "forward {dx} mm in 5 s");
    let back = displacement_x(&mirrored(s), 0);
    assert!(back < -0.1 * body, "mirrored: {back} mm");
    // A mirror image moves by the same amount (to float-level differences in the solver).
    assert!(((dx + back) / dx).abs() < 0.1, "{dx} vs {back}");
}

#[test]
fn conveyor_carries_the_box_forward_and_not_with_the_air_off() {
    // The scene's own 0.8 s (the box stays over the array; at 1.2 s, before issue 26, boxes fell
    // off the far end).
    let s = load(&root().join("scenes/conveyor.toml"), None, None, None);
    let dx = displacement_x(&s, 0);
    // Well beyond settling (below): at least one actuator pitch (25 mm) in 0.8 s.
    assert!(dx > 25.0, "box moved {dx} mm");
    let back = displacement_x(&mirrored(s.clone()), 0);
    assert!(back < -25.0, "leaning the other way: {back} mm");
    // Air off, actuators at rest (released from their 40° start bends they would ring down
    // freely for about a second and shake the box along just the same): the box only settles.
    let mut off = s
        .with_overrides(&Overrides {
            flow_lpm: Some(0.0),
            ..Default::default()
        })
        .unwrap();
    off.actuators.iter_mut().for_each(|a| a.initial_angle = 0.0);
    let still = displacement_x(&off, 0);
    assert!(still.abs() < 2.0, "air off: box moved {still} mm");
}

#[test]
fn an_actuator_on_a_heavy_free_body_matches_its_fixed_base() {
    // 10 kg block on the ground: the mount barely moves, so the leg is the fixed-base chain.
    let src = "[sim]\nduration = 4.0\n[ground]\n[[body]]\nname = \"block\"\nsize_mm = [100.0, 40.0, 100.0]\nmass_g = 10000.0\nposition_mm = [0.0, 20.0, 0.0]\n[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 60\nbody = \"block\"\nbase_mm = [50.0, 0.0, 0.0]\n";
    let mounted = scene(src).unwrap();
    assert_eq!(mounted.actuators[0].mount, Some(0));
    let fixed = scene("[sim]\nduration = 4.0\n[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [50.0, 20.0, 0.0]\n").unwrap();
    let f = |s: &Scene| {
        simulate(s, false, &mut |_, _| {}).unwrap().oscillations[0]
            .frequency_hz
            .unwrap()
    };
    let (fm, ff) = (f(&mounted), f(&fixed));
    assert!(
        ((fm - ff) / ff).abs() < 0.005,
        "mounted {fm} Hz, fixed {ff} Hz"
    );
}

fn rig_error(src: &str) -> String {
    scene(src).unwrap_err().to_string()
}

const BODY: &str = "[ground]\n[[body]]\nname = \"chassis\"\nsize_mm = [100.0, 20.0, 40.0]\nmass_g = 30.0\nposition_mm = [0.0, 10.0, 0.0]\n";

#[test]
fn rig_mistakes_are_one_line_errors_naming_the_field() {
    let leg = |body: &str, base: &str| {
        format!(
            "[[actuator]]\nname = \"l\"\npreset = \"A\"\nflow_lpm = 60\nbody = \"{body}\"\nbase_mm = {base}\naxis = [0.0, 0.0, 1.0]\n"
        )
    };
    let e = rig_error(&format!("{BODY}{}", leg("chasis", "[0.0, 0.0, 20.0]")));
    assert!(
        e.contains("actuator[0].body")
            && e.contains("chasis")
            && e.contains("chassis")
            && e.contains("rig.toml:"),
        "{e}"
    );
    let e = rig_error(&format!(
        "{BODY}[[object]]\nname = \"box\"\nsize_mm = [10.0, 10.0, 10.0]\nmass_g = 5.0\nposition_mm = [0.0, 50.0, 0.0]\n{}",
        leg("box", "[0.0, 0.0, 20.0]")
    ));
    assert!(
        e.contains("actuator[0].body") && e.contains("[[object]]"),
        "{e}"
    );
    // A box inside the chassis.
    let e = rig_error(&format!(
        "{BODY}[[object]]\nname = \"box\"\nsize_mm = [10.0, 10.0, 10.0]\nmass_g = 5.0\nposition_mm = [20.0, 12.0, 0.0]\n{}",
        leg("chassis", "[0.0, 0.0, 20.0]")
    ));
    assert!(
        e.contains("object[0].position_mm")
            && e.contains("overlaps body `chassis`")
            && e.contains("rig.toml:"),
        "{e}"
    );
    // A leg that starts in the ground (pointing down from a body resting on it).
    let e = rig_error(&format!(
        "{BODY}[[actuator]]\nname = \"l\"\npreset = \"A\"\nflow_lpm = 60\nbody = \"chassis\"\nbase_mm = [0.0, -10.0, 0.0]\naxis = [0.0, -1.0, 0.0]\nbend_normal = [0.0, 0.0, 1.0]\n"
    ));
    assert!(
        e.contains("actuator[0].base_mm") && e.contains("below the ground"),
        "{e}"
    );
    // Two fixed actuators crossing each other.
    let e = rig_error(
        "[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 60\n[[actuator]]\nname = \"b\"\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 0.0, 5.0]\n",
    );
    assert!(
        e.contains("actuator[1].base_mm") && e.contains("overlaps actuator `a`"),
        "{e}"
    );
    // Shapes and masses.
    let e = rig_error(
        "[[body]]\nshape = \"sphere\"\nradius_mm = 5.0\nmass_g = 1.0\nposition_mm = [0.0, 0.0, 0.0]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n",
    );
    assert!(e.contains("body[0].shape") && e.contains("capsule"), "{e}");
    let e = rig_error(
        "[[object]]\nsize_mm = [10.0, 10.0, 10.0]\nposition_mm = [0.0, 0.0, 0.0]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n",
    );
    assert!(e.contains("object[0].mass_g") && e.contains("grams"), "{e}");
    let e = rig_error(
        "[[object]]\nsize_mm = [10.0, -1.0, 10.0]\nmass_g = 1.0\nposition_mm = [0.0, 0.0, 0.0]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n",
    );
    assert!(e.contains("object[0].size_mm"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn the_rod_engine_refuses_free_bodies() {
    let s = scene(&format!("{BODY}[sim]\nengine = \"rod\"\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n")).unwrap();
    let e = simulate(&s, false, &mut |_, _| {}).unwrap_err().to_string();
    assert!(e.contains("sim.engine") && e.contains("rapier"), "{e}");
}

/// A bundled rig's outputs, as the binary writes them (`run --no-render`).
struct RigRun {
    summary: serde_json::Value,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    _dir: tempfile::TempDir,
}

impl RigRun {
    fn new(scene: &str) -> RigRun {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let path = root().join("scenes").join(scene);
        let o = crate::cli::jetflex(
            dir.path(),
            &[
                "run",
                path.to_str().unwrap(),
                "--no-render",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", crate::cli::stderr(&o));
        let summary =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let mut lines = trace.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        RigRun {
            summary,
            header,
            rows,
            _dir: dir,
        }
    }

    fn column(&self, name: &str) -> Vec<f64> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("trace.csv has no column `{name}`: {:?}", self.header));
        self.rows.iter().map(|r| r[i]).collect()
    }

    /// The fraction of the analysis window's rows in which `actuator`'s tip touched (`_contact`).
    fn contact_fraction(&self, actuator: &str) -> f64 {
        let w = &self.summary["rig"]["window_s"];
        let (t0, t1) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
        let t = self.column("t_s");
        let c = self.column(&format!("{actuator}_contact"));
        let inside: Vec<f64> = t
            .iter()
            .zip(&c)
            .filter(|(t, _)| (t0..=t1).contains(*t))
            .map(|(_, &c)| {
                assert!(c == 0.0 || c == 1.0, "{actuator}_contact is 0/1: {c}");
                c
            })
            .collect();
        inside.iter().sum::<f64>() / inside.len() as f64
    }

    fn solid(&self, i: usize) -> &serde_json::Value {
        &self.summary["rig"]["solids"][i]
    }

    /// `rig.actuators[]` entry and top-level `actuators[]` entry of `name`.
    fn actuator(&self, name: &str) -> (&serde_json::Value, &serde_json::Value) {
        let find = |v: &'static str| -> &serde_json::Value {
            let list = if v == "rig" {
                &self.summary["rig"]["actuators"]
            } else {
                &self.summary["actuators"]
            };
            list.as_array()
                .unwrap()
                .iter()
                .find(|a| a["name"] == name)
                .unwrap_or_else(|| panic!("no actuator `{name}`"))
        };
        (find("rig"), find("top"))
    }

    /// Checks the solid's motion against the trace: its net displacement (along world +x, the
    /// bundled rigs' initial forward axis) and its heading drift (the `_yaw_deg` column).
    fn check_solid_against_trace(&self, i: usize) {
        let s = self.solid(i);
        let name = s["name"].as_str().unwrap();
        let x = self.column(&format!("{name}_x_mm"));
        let dx = x[x.len() - 1] - x[0];
        let net = s["net_displacement_mm"].as_f64().unwrap();
        assert!(
            (dx - net).abs() < 0.01,
            "{name}: trace Δx {dx} vs summary {net}"
        );
        let duration = self.summary["duration_s"].as_f64().unwrap();
        let v = s["mean_speed_mm_s"].as_f64().unwrap();
        assert!(
            (v - net / duration).abs() < 1e-6 * v.abs().max(1.0),
            "{name}: {v} mm/s"
        );
        let yaw = self.column(&format!("{name}_yaw_deg"));
        let drift = s["heading_drift_deg"].as_f64().unwrap();
        let turned = yaw[yaw.len() - 1] - yaw[0];
        let wrapped = (turned - drift + 180.0).rem_euclid(360.0) - 180.0;
        assert!(
            wrapped.abs() < 0.01,
            "{name}: trace yaw turned {turned}° vs heading drift {drift}°"
        );
    }
}

/// `x` within `rel` of `want`.
fn near(x: f64, want: f64, rel: f64, what: &str) {
    assert!(
        ((x - want) / want).abs() <= rel,
        "{what}: {x} vs the manual's {want} (±{}%)",
        rel * 100.0
    );
}

/// [`near`] for each `(field, the manual's value, what)` of the JSON object `obj`, within 10%.
fn near_fields(obj: &serde_json::Value, rows: &[(&str, f64, &str)]) {
    for &(field, want, what) in rows {
        near(obj[field].as_f64().unwrap(), want, 0.1, what);
    }
}

/// Phase `x` (degrees) within `tol` of `want` on the circle.
fn near_phase(x: f64, want: f64, tol: f64, what: &str) {
    let d = (x - want + 180.0).rem_euclid(360.0) - 180.0;
    assert!(
        d.abs() <= tol,
        "{what}: phase {x}° vs the manual's {want}° (±{tol}°)"
    );
}

/// Table II's Model A or B (l, I, k) and the jet's power and thrust at `q_lpm`, from the paper
/// (tests/common), not from the library's presets: P = ½ρq³/A², F = ρq²/A.
fn jet_power_and_thrust(q_lpm: f64) -> (f64, f64) {
    let q = q_lpm / 60_000.0;
    (0.5 * RHO * q.powi(3) / (AREA * AREA), RHO * q * q / AREA)
}

/// Jet power, thrust, switch margin and cost of transport of a body whose legs are the Table II
/// models `legs` (0..4 = A..D), each at `q_lpm`, each with N = 4 segments.
fn check_power_and_load(r: &RigRun, legs: &[usize], q_lpm: f64) {
    let (p, f) = jet_power_and_thrust(q_lpm);
    let body = r.solid(0);
    let power = body["jet_power_w"].as_f64().unwrap();
    let want = legs.len() as f64 * p;
    assert!(
        ((power - want) / want).abs() < 1e-9,
        "jet power {power} W vs Σ ½ρq³/A² = {want} W"
    );
    let load = &r.summary["rig"]["load"];
    for (a, &m) in load["actuators"].as_array().unwrap().iter().zip(legs) {
        let (_, l, i, k, _, [(q0, p0), (q1, p1)]) = TABLE_II[m];
        assert!((a["thrust_n"].as_f64().unwrap() - f).abs() < 1e-12, "{a}");
        // Inside the table Ψ is its straight line; beyond it the release law adds
        // φ·(θ_s(Q) − θ_s(Q₁)), θ_s = ρQ²l/(A·k) (φ fitted to Table II, tested in the library).
        let psi = if q_lpm <= q1 {
            (p0 + (p1 - p0) * (q_lpm - q0) / (q1 - q0)).to_radians()
        } else {
            let th = |lpm: f64| {
                let q = lpm / 60_000.0;
                1.2 * q * q * l / (2.8e-5 * k)
            };
            p1.to_radians() + jetflex::actuator::PsiLaw::table_ii().phi * (th(q_lpm) - th(q1))
        };
        let margin = a["switch_margin"].as_f64().unwrap();
        assert!(((margin - f * l / (k * psi)) / margin).abs() < 1e-9, "{a}");
        // Leg mass: the uniform bar's 3I/l² × α(N = 4) = 1.234 (tests/calibration.rs).
        let leg = a["leg_mass_kg"].as_f64().unwrap();
        assert!(
            ((leg - 1.234 * 3.0 * i / (l * l)) / leg).abs() < 1e-3,
            "{a}"
        );
    }
    let total = load["bodies"][0]["total_thrust_n"].as_f64().unwrap();
    assert!((total - legs.len() as f64 * f).abs() < 1e-12);
    // Cost of transport P/(m g v), with the body's mass, its legs and their 1 g clamps.
    let leg_mass: f64 = load["actuators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["leg_mass_kg"].as_f64().unwrap() + 1e-3)
        .sum();
    let m = body["mass_kg"].as_f64().unwrap() + leg_mass;
    let v = body["mean_speed_mm_s"].as_f64().unwrap() * 1e-3;
    let cot = body["cost_of_transport"].as_f64().unwrap();
    assert!(
        ((cot - want / (m * 9.81 * v)) / cot).abs() < 1e-3,
        "cost of transport {cot} vs P/(m g v) = {}",
        want / (m * 9.81 * v)
    );
}

// The rig rows below are single runs. walker4 and walker6 converge (tests/rig_convergence.rs:
// the 8 headings, dt/2 and 2 × substeps agree within 0.2%), so their rows are the rig's
// numbers; the conveyor stays chaotic (the manual: docs/src/bundled-rigs.md, docs/src/time-step.md), its row is one sample
// and its `--spread` interval is held in tests/rig_convergence.rs. Any change to the physics or
// the step moves the conveyor's row, and then this test fails until the manual's row is rerun
// with the change. That is its job.

/// The jet of `leg` is still switching at the end of the run: its last switch (`<leg>_s`) lies
/// in the last `within` seconds, and after the transient its bend swings past ±Ψ (10° at
/// 60 L/min), which a parked leg ringing inside Ψ does not reach.
fn keeps_switching(r: &RigRun, leg: &str, within: f64) {
    let s = r.column(&format!("{leg}_s"));
    let t = r.column("t_s");
    let theta = r.column(&format!("{leg}_theta_deg"));
    let end = t[t.len() - 1];
    let last = (1..s.len()).rev().find(|&i| s[i] != s[i - 1]).unwrap();
    assert!(
        t[last] > end - within,
        "{leg}'s last switch at {} s of {end} s",
        t[last]
    );
    let late = r.summary["transient_s"].as_f64().unwrap();
    let swing = theta
        .iter()
        .zip(&t)
        .filter(|(_, time)| **time > late)
        .fold(0.0f64, |m, (th, _)| m.max(th.abs()));
    assert!(swing > 10.0, "{leg} swings only to {swing}° (parked?)");
}

#[test]
fn walker4_matches_its_readme_row() {
    // The manual: +369.5 mm in 5 s (73.9 mm/s), heading drift 0.0°, all four legs switching in
    // phase at 8.34 Hz (phases within 0.4° of the front left leg's, coherence 1.00; 7.10 Hz on
    // fixed bases), none parked; cost of transport 34.1; gait diagram empty (no leg touches the
    // ground).
    let r = RigRun::new("walker4.toml");
    let body = r.solid(0);
    near_fields(
        body,
        &[
            ("net_displacement_mm", 369.5, "displacement"),
            ("mean_speed_mm_s", 73.9, "speed"),
            ("cost_of_transport", 34.1, "cost of transport"),
        ],
    );
    // The manual's 0.0° at the precision printed (it converged: ≤ 1° at every heading and step,
    // tests/rig_convergence.rs). Before issue 26 it was −65°.
    let drift = body["heading_drift_deg"].as_f64().unwrap();
    assert!(
        drift.abs() < 0.05,
        "heading drift {drift}° vs the manual's 0.0°"
    );
    assert_eq!(body["regime"], "vibrating");
    r.check_solid_against_trace(0);
    check_power_and_load(&r, &[0; 4], 60.0);
    // The row's contrast: the same leg (Model A, N = 4, 60 L/min) on a fixed base, at the
    // manual's printed precision.
    let fixed = load(
        &root().join("scenes/model_a.toml"),
        Some(4),
        Some(60.0),
        Some(5.0),
    );
    let f_fixed = simulate(&fixed, false, &mut |_, _| {})
        .unwrap()
        .oscillations[0]
        .frequency_hz
        .unwrap();
    assert!((f_fixed - 7.10).abs() < 0.005, "fixed base: {f_fixed} Hz");
    for name in ["fl", "fr", "rl", "rr"] {
        let (rig, top) = r.actuator(name);
        // 1%: 10% would take in the fixed-base 7.10 Hz the row contrasts.
        near(top["frequency_hz"].as_f64().unwrap(), 8.34, 0.01, name);
        assert_eq!(top["sustained"], true, "{name}");
        // "In phase": within 10° of the front left leg, and coherent.
        near_phase(rig["phase_deg"].as_f64().unwrap(), 0.0, 10.0, name);
        let coherence = rig["phase_coherence"].as_f64().unwrap();
        assert!(coherence > 0.99, "{name}: coherence {coherence}");
        assert_eq!(
            rig["duty_factor"].as_f64().unwrap(),
            0.0,
            "{name} never touches"
        );
        assert_eq!(r.contact_fraction(name), 0.0, "{name}: trace _contact");
        // None parked (before issue 26 the front right leg's jet stopped at 2.6 s): every jet
        // switches to the end, a switch every half cycle (0.06 s).
        assert_eq!(rig["switching"], true, "{name}");
        keeps_switching(&r, name, 0.1);
    }
}

#[test]
fn walker6_matches_its_readme_row() {
    // The manual: +124.7 mm in 5 s (24.9 mm/s), heading drift 0.0°; A legs 7.82 Hz in phase, B legs
    // 4.52 Hz (phase coherence 0.035: they drift against the A legs); no tip touches the ground
    // (before issue 26 the B tips brushed it, duty 0.033–0.036); cost of transport 87.1.
    let r = RigRun::new("walker6.toml");
    let body = r.solid(0);
    near_fields(
        body,
        &[
            ("net_displacement_mm", 124.7, "displacement"),
            ("mean_speed_mm_s", 24.9, "speed"),
            ("cost_of_transport", 87.1, "cost of transport"),
        ],
    );
    let drift = body["heading_drift_deg"].as_f64().unwrap();
    assert!(
        drift.abs() < 0.05,
        "heading drift {drift}° vs the manual's 0.0°"
    );
    assert_eq!(body["regime"], "vibrating");
    r.check_solid_against_trace(0);
    check_power_and_load(&r, &[0, 0, 1, 1, 0, 0], 60.0);
    for name in ["fl", "fr", "rl", "rr"] {
        let (rig, top) = r.actuator(name);
        near(top["frequency_hz"].as_f64().unwrap(), 7.82, 0.01, name);
        near_phase(rig["phase_deg"].as_f64().unwrap(), 0.0, 10.0, name);
        let coherence = rig["phase_coherence"].as_f64().unwrap();
        assert!(coherence > 0.99, "A leg {name}: coherence {coherence}");
    }
    for name in ["ml", "mr"] {
        let (rig, top) = r.actuator(name);
        near(top["frequency_hz"].as_f64().unwrap(), 4.52, 0.01, name);
        // "They drift": coherence at the manual's 0.035, ±0.005 as printed before issue 26.
        let coherence = rig["phase_coherence"].as_f64().unwrap();
        assert!(
            (0.03..0.04).contains(&coherence),
            "{name}: coherence {coherence}"
        );
    }
    for name in ["fl", "fr", "ml", "mr", "rl", "rr"] {
        let (rig, _) = r.actuator(name);
        assert_eq!(
            rig["duty_factor"].as_f64().unwrap(),
            0.0,
            "{name} never touches"
        );
        // The trace's unmerged contact column agrees with the summary's contact fraction: none.
        assert_eq!(r.contact_fraction(name), 0.0, "{name}: trace _contact");
        assert_eq!(rig["contact_fraction"].as_f64().unwrap(), 0.0, "{name}");
        assert_eq!(rig["switching"], true, "{name}");
        // A B leg switches every 0.11 s, an A leg every 0.064 s.
        keeps_switching(&r, name, 0.15);
    }
}

#[test]
fn the_conveyor_matches_its_readme_row() {
    // The manual: box +203.5 mm in 0.8 s (254.4 mm/s), heading +5.4°, tip duty factors 0–0.36; one
    // sample of a chaotic rig, whose `--spread 12` interval (229.3 [141.4, 279.5] mm/s)
    // tests/rig_convergence.rs holds.
    let r = RigRun::new("conveyor.toml");
    assert_eq!(r.summary["duration_s"], 0.8);
    let the_box = r.solid(0);
    assert_eq!(the_box["name"], "box");
    near_fields(
        the_box,
        &[
            ("net_displacement_mm", 203.5, "box displacement"),
            ("mean_speed_mm_s", 254.4, "box speed"),
            ("heading_drift_deg", 5.4, "box heading drift"),
        ],
    );
    assert!(the_box["jet_power_w"].is_null(), "a loose box has no jets");
    r.check_solid_against_trace(0);
    // The box stays over the array (why the run is 0.8 s): its centre ends short of the last
    // tips at x = 275 mm.
    let x = r.column("box_x_mm");
    let end = x[x.len() - 1];
    assert!(end < 275.0, "box ends at x = {end} mm");
    let duties: Vec<f64> = r.summary["rig"]["actuators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["duty_factor"].as_f64().unwrap())
        .collect();
    assert_eq!(duties.len(), 24);
    let min = duties.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = duties.iter().cloned().fold(0.0, f64::max);
    assert_eq!(min, 0.0, "some tips never touch the box");
    near(max, 0.36, 0.1, "largest tip duty factor");
    assert_eq!(r.contact_fraction("c00"), 0.0, "c00's tip never touches");
}

#[test]
fn the_quadruped_matches_its_readme_row() {
    // The manual, "Previewing a gait" (docs/src/gaits.md), nominal row (550 L/min, Ψ by the
    // release law): 164.8 mm/s, heading −0.3°, duty 0.28 / 0.28 / 0.38 / 0.38, stride 8.7 / 8.7 /
    // 9.1 / 9.1 Hz (jet 8.7 Hz), footfall phase to fl −1 (1.00) / −39 (1.00) / −40 (1.00).
    let r = RigRun::new("quadruped.toml");
    // summary.json says what the step was solved with: the scene's substeps, PGS iterations
    // and contact, the same for every contact.
    let spring =
        |hz: f64, ratio: f64| serde_json::json!({"frequency_hz": hz, "damping_ratio": ratio});
    assert_eq!(
        r.summary["solver"],
        serde_json::json!({
            "substeps": 4,
            "pgs_iterations": 2,
            "contact": spring(500.0, 1.0),
            "contact_between_moving_bodies": spring(500.0, 1.0),
        })
    );
    // array12 sets none of them: Rapier's 60 Hz against fixed bodies, 30 Hz between moving ones,
    // one PGS iteration. (walker4, walker6 and the conveyor set the quadruped's contact since
    // issue 26; their rows above are read on it.)
    let w = RigRun::new("array12.toml");
    assert_eq!(w.summary["solver"]["pgs_iterations"], 1);
    assert_eq!(w.summary["solver"]["contact"], spring(60.0, 10.0));
    assert_eq!(
        w.summary["solver"]["contact_between_moving_bodies"],
        spring(30.0, 10.0)
    );
    let body = r.solid(0);
    near_fields(body, &[("mean_speed_mm_s", 164.8, "speed")]);
    // Held at the precision printed.
    let drift = body["heading_drift_deg"].as_f64().unwrap();
    assert!(
        (-0.35..-0.25).contains(&drift),
        "heading drift {drift}° vs the manual's −0.3°"
    );
    assert_eq!(body["regime"], "stepping");
    r.check_solid_against_trace(0);
    check_power_and_load(&r, &[0; 4], 137.5);
    for (name, duty, stride, phase, coherence) in [
        ("fl", 0.28, 8.7, None, None),
        ("fr", 0.28, 8.7, Some(-1.0), Some(1.0)),
        ("rl", 0.38, 9.1, Some(-39.0), Some(1.0)),
        ("rr", 0.38, 9.1, Some(-40.0), Some(1.0)),
    ] {
        let (rig, top) = r.actuator(name);
        near(rig["duty_factor"].as_f64().unwrap(), duty, 0.1, name);
        near(
            rig["stride_frequency_hz"].as_f64().unwrap(),
            stride,
            0.1,
            name,
        );
        near(top["frequency_hz"].as_f64().unwrap(), 8.7, 0.1, name);
        let c = r.contact_fraction(name);
        assert!(
            c > 0.0 && c <= rig["duty_factor"].as_f64().unwrap() + 1e-9,
            "{name}: {c}"
        );
        if let (Some(p), Some(k)) = (phase, coherence) {
            near_phase(rig["footfall_phase_deg"].as_f64().unwrap(), p, 10.0, name);
            near(rig["footfall_coherence"].as_f64().unwrap(), k, 0.1, name);
        }
    }
}

#[test]
fn a_free_body_that_runs_away_is_a_clear_error_naming_it() {
    // 900 L/min through a 0.01 mm² channel on a 5 g body with no ground: 27 kN of thrust, so
    // the body passes the 100 m/s runaway speed within the first steps, before its actuator's
    // chord angle gives out.
    let src = "[sim]\nduration = 0.5\n[[body]]\nname = \"chassis\"\nsize_mm = [100.0, 20.0, 40.0]\nmass_g = 5.0\nposition_mm = [0.0, 100.0, 0.0]\n[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 900\nchannel_area = 1e-8\nbody = \"chassis\"\nbase_mm = [50.0, 0.0, 0.0]\n";
    let e = simulate(&scene(src).unwrap(), false, &mut |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("rig.toml") && e.contains("`chassis`") && e.contains("m/s"),
        "{e}"
    );
}
