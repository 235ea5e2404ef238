//! Contract: `[actuator.free_wall]` makes the stop band an output. A rigid sealed wall is the
//! paper's switch in both engines, to the bit. With the default wall the band each of Models
//! A–D gets is where an independent RK4 rod, pushed by the wall's thrust, stops and a rigid wall
//! still runs; the Rapier chain stops there too. `check` and `summary.json` say what the wall
//! does. Its fields are checked where they are written. Along a ramped supply the channels and
//! the leak carry the whole flow at every step.

use std::path::Path;

use jetflex::actuator::{AIR_DENSITY, FreeWall, Preset, lpm_to_m3s, m3s_to_lpm};
use jetflex::physics::Sim;
use jetflex::rod::start::{FREE_WALL_SCAN_LPM, free_wall_bands};
use jetflex::run::simulate;
use jetflex::scene::{Overrides, Scene};

use crate::cli::{error_line, jetflex, stderr};
use crate::common::{Rod, scene_arg};

fn parse(src: &str) -> jetflex::Result<Scene> {
    Scene::parse(Path::new("t.toml"), src, &Overrides::default())
}

/// Model D alone at 60 L/min for 3 s on `engine`, with `wall` appended to its actuator table.
fn model_d(engine: &str, wall: &str) -> Scene {
    parse(&format!(
        "[sim]\nengine = \"{engine}\"\nduration = 3.0\n[[actuator]]\npreset = \"D\"\nflow_lpm = 60\nsegments = 6\n{wall}"
    ))
    .unwrap()
}

#[test]
fn a_stiff_sealed_wall_is_the_papers_switch_in_both_engines() {
    // No gap at the seat and a wall 10⁵ times stiffer: the flap never lifts, the closed channel
    // carries nothing, and F = ρQ²/A exactly; the runs are those without a free wall, bit for bit.
    let stiff = "[actuator.free_wall]\nseat_gap_mm = 0\nyoungs_modulus_mpa = 1e5\n";
    for engine in ["rod", "rapier"] {
        let (plain, walled) = (model_d(engine, ""), model_d(engine, stiff));
        let p = &walled.actuators[0].params;
        assert!(p.free_wall.is_some());
        let q = lpm_to_m3s(60.0);
        assert_eq!(p.thrust(AIR_DENSITY, q), AIR_DENSITY * q * q / 2.8e-5);
        assert_eq!(p.split(AIR_DENSITY, q).shares(), (1.0, 0.0));
        let (a, b) = (
            simulate(&plain, false, &mut |_, _| {}).unwrap(),
            simulate(&walled, false, &mut |_, _| {}).unwrap(),
        );
        assert_eq!(a.trace.theta, b.trace.theta, "{engine}");
        assert_eq!(a.trace.side, b.trace.side, "{engine}");
    }
}

#[test]
fn each_models_band_is_where_an_independent_rk4_stops_and_a_rigid_wall_runs() {
    let w = FreeWall::default();
    let (lo, hi) = FREE_WALL_SCAN_LPM;
    for (m, preset) in Preset::ALL.into_iter().enumerate() {
        let mut p = preset.params();
        p.free_wall = Some(w.clone());
        let bands = free_wall_bands(&p, AIR_DENSITY, 1.0, lo, hi);
        // The flap's lift only grows with Q, so one band, and it does not close in the scan.
        assert_eq!(bands.len(), 1, "Model {}: {bands:?}", preset.name());
        let (from, to) = bands[0];
        assert_eq!(to, hi, "Model {}", preset.name());
        // The reference: the RK4 rod of tests/common, Table II typed in by hand, pushed by the
        // wall's thrust (its split is checked in src/actuator/free_wall.rs), Ψ as the law gives.
        let rod_at = |lpm: f64, wall: bool| {
            let q = lpm_to_m3s(lpm);
            let mut r = Rod::table(m, lpm);
            r.psi = p.hysteresis.psi(q);
            if wall {
                r.f *= p.split(AIR_DENSITY, q).thrust_factor;
            }
            r.run(1.0, 20.0, 2e-4).sustained()
        };
        assert!(
            rod_at(from - 1.0, true),
            "Model {} below {from}",
            preset.name()
        );
        assert!(
            !rod_at(from + 1.0, true),
            "Model {} above {from}",
            preset.name()
        );
        assert!(
            !rod_at(from + 20.0, true),
            "Model {} well above {from}",
            preset.name()
        );
        assert!(
            rod_at(from + 1.0, false),
            "Model {}: a rigid wall runs",
            preset.name()
        );
        // The wall is off its seat there, and the channels' split is what cancels the thrust.
        let s = p.split(AIR_DENSITY, lpm_to_m3s(from + 1.0));
        assert!(s.lift > 0.5 && s.shares().1 > 0.3, "{s:?}");
    }
}

#[test]
fn the_chain_stops_in_the_band_as_the_rod_does() {
    let mut p = Preset::A.params();
    p.free_wall = Some(FreeWall::default());
    let from = free_wall_bands(&p, AIR_DENSITY, 1.0, 60.0, 150.0)[0].0;
    for (lpm, runs) in [(from - 10.0, true), (from + 10.0, false)] {
        let s = parse(&format!(
            "[sim]\nduration = 10.0\n[[actuator]]\npreset = \"A\"\nflow_lpm = {lpm}\n[actuator.free_wall]\n"
        ))
        .unwrap();
        let r = simulate(&s, false, &mut |_, _| {}).unwrap();
        assert_eq!(r.oscillations[0].sustained.is_yes(), runs, "{lpm} L/min");
    }
}

#[test]
fn check_and_the_summary_say_what_the_wall_does() {
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "check",
            &scene_arg("free_wall.toml"),
            "--set",
            "actuator[*].flow_lpm=120",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        out.matches("envelope stall: in the free wall's stop band")
            .count(),
        4,
        "{out}"
    );
    assert!(out.contains("lifts off its seat at 40.0 L/min"), "{out}");
    let dir = tmp.path().join("run");
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &scene_arg("free_wall_b.toml"),
            "--no-render",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let e = &j["actuators"][0]["envelope"];
    assert_eq!(e["stall_source"], "free-wall", "{e}");
    let w = &e["free_wall"];
    assert!(
        (w["lift_off_lpm"].as_f64().unwrap() - 40.0).abs() < 0.05,
        "{w}"
    );
    let band = w["bands_lpm"][0].as_array().unwrap();
    assert_eq!(band[1].as_f64().unwrap(), FREE_WALL_SCAN_LPM.1);
    assert_eq!(e["stall_band_lpm"][0], band[0]);
    // At 60 L/min it runs, with a quarter of the flow through the "closed" channel.
    let shares = w["shares"].as_array().unwrap();
    let closed = shares[1].as_f64().unwrap();
    assert!((0.2..0.3).contains(&closed), "{w}");
    assert!(j["actuators"][0]["sustained"].as_bool().unwrap(), "{j}");
}

#[test]
fn free_wall_fields_are_checked_where_they_are_written() {
    let head = "[[actuator]]\npreset = \"B\"\nflow_lpm = 60\n[actuator.free_wall]\n";
    for (field, needle) in [
        ("thickness_mm = -1", "actuator[0].free_wall.thickness_mm"),
        ("thicknes_mm = 1", "thicknes_mm"),
        ("land_mm = 9", "actuator[0].free_wall.land_mm"),
        (
            "discharge_coefficient = 1.5",
            "actuator[0].free_wall.discharge_coefficient",
        ),
        (
            "youngs_modulus_mpa = 0",
            "actuator[0].free_wall.youngs_modulus_mpa",
        ),
    ] {
        let e = parse(&format!("{head}{field}\n")).unwrap_err().to_string();
        assert!(e.starts_with("t.toml:5:"), "{field}: {e}");
        assert!(e.contains(needle) && !e.contains('\n'), "{field}: {e}");
    }
    let off = parse(&format!("{head}enabled = false\n")).unwrap();
    assert!(off.actuators[0].params.free_wall.is_none());
    let on = parse(head).unwrap();
    assert_eq!(on.actuators[0].params.free_wall, Some(FreeWall::default()));
    // `--set` reaches every field, and makes the table where the scene has none.
    let set = |s: &str| jetflex::scene::SetField::parse(s).unwrap();
    let s = Scene::parse_with_sets(
        Path::new("t.toml"),
        "[[actuator]]\npreset = \"B\"\nflow_lpm = 60\n",
        &Overrides::default(),
        &[set("actuator[0].free_wall.thickness_mm=0.8")],
    )
    .unwrap();
    let w = s.actuators[0].params.free_wall.as_ref().unwrap();
    assert!((w.thickness - 0.8e-3).abs() < 1e-12);
}

#[test]
fn along_a_ramped_supply_the_channels_and_the_leak_carry_the_whole_flow_at_every_step() {
    let s = parse(
        "[sim]\nduration = 2.0\n[[supply]]\nschedule = [[0.0, 0.0], [2.0, 120.0]]\nactuators = [\"a\"]\n[[actuator]]\nname = \"a\"\npreset = \"A\"\n[actuator.free_wall]\nleak_ratio = 0.05\n",
    )
    .unwrap();
    let mut sim = Sim::new(&s);
    let (mut lifted, mut steps) = (false, 0);
    while sim.time() < 2.0 - 0.5 * sim.dt() {
        sim.step().unwrap();
        let a = sim.actuators().next().unwrap();
        let q = a.jet.flow;
        let split = a.spec.params.split(AIR_DENSITY, q);
        let (open, closed) = a.jet.shares;
        assert!(
            ((open + closed) * q + split.q_leak - q).abs() <= 1e-12 * q.max(1e-9),
            "t = {}: {open} + {closed} + leak",
            sim.time()
        );
        if q > 0.0 {
            assert!(split.q_leak > 0.0 && closed > 0.0);
            // The jet pushes with the split's thrust.
            let f = split.thrust_factor * AIR_DENSITY * q * q / 2.8e-5;
            assert!((a.jet.thrust - f).abs() <= 1e-12 * f);
        }
        lifted |= split.lift > 0.0;
        if split.lift > 0.0 {
            assert!(m3s_to_lpm(q) > 35.0, "lifted at {} L/min", m3s_to_lpm(q));
        }
        steps += 1;
    }
    assert!(lifted && steps > 1000);
}

#[test]
fn the_wall_chart_fields_sweep_and_a_bad_one_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sw");
    let o = jetflex(
        tmp.path(),
        &[
            "sweep",
            &scene_arg("free_wall_b.toml"),
            "--vary",
            "actuator[0].free_wall.thickness_mm=0.8:1.2:0.4",
            "--vary",
            "actuator[0].flow_lpm=50:130:80",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    // The thin flap stops at 130 L/min and runs at 50; the thick one runs at both.
    let regime = |t: &str, q: &str| {
        csv.lines()
            .find(|l| l.starts_with(&format!("{t},{q},")))
            .and_then(|l| l.split(',').nth(2))
            .unwrap_or_else(|| panic!("{t},{q} in {csv}"))
            .to_string()
    };
    assert_eq!(regime("0.8", "130"), "parked");
    assert_eq!(regime("0.8", "50"), "vibrating");
    assert_eq!(regime("1.2", "130"), "vibrating");
    assert!(out.join("gait_map.png").exists());
    let o = jetflex(
        tmp.path(),
        &[
            "sweep",
            &scene_arg("free_wall_b.toml"),
            "--vary",
            "actuator[0].free_wall.thickness_mm=-1:1:1",
            "--out",
            tmp.path().join("bad").to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        error_line(&o).contains("actuator[0].free_wall.thickness_mm"),
        "{}",
        error_line(&o)
    );
    assert!(!tmp.path().join("bad").exists());
}

#[test]
fn check_names_the_free_walls_thrust_factor_in_the_load_capacity_and_prints_that_thrust() {
    let tmp = tempfile::tempdir().unwrap();
    let path = crate::common::root().join("scenes/free_wall.toml");
    let o = jetflex(tmp.path(), &["check", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("load capacity (F = TF·ρq²/A"), "{out}");
    // Each jet's F is the wall's split of ρq²/A at its flow, to the printed 3 decimals.
    let s = Scene::load(&path, &Overrides::default()).unwrap();
    for a in &s.actuators {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(&a.name) && l.contains(" F = "))
            .unwrap_or_else(|| panic!("{out}"));
        // The number after `label` on the line.
        let after = |label: &str| -> f64 {
            let rest = line.split(label).nth(1).unwrap();
            rest.split(' ').next().unwrap().parse().unwrap()
        };
        let (f, q) = (after(" F = "), after(" at "));
        let want = a.params.thrust(AIR_DENSITY, lpm_to_m3s(q));
        let sealed = AIR_DENSITY * lpm_to_m3s(q).powi(2) / a.params.channel_area;
        assert!(
            (f - want).abs() <= 0.0005 && want < 0.9 * sealed,
            "{line}: {want} of {sealed}"
        );
    }
    let walker = crate::common::root().join("scenes/walker60.toml");
    let o = jetflex(tmp.path(), &["check", walker.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("load capacity (F = ρq²/A at"));
}
