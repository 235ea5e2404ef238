//! Contract: every output says where each actuator's flow lies against its model's measured
//! envelope (Table II's Ψ flows, the paper's 40–50 L/min stall band), and `--envelope strict`
//! (or `[sim] envelope = "strict"`) refuses a flow outside it with one line naming the
//! actuator, its flow and the measured range, exit 2, nothing written. The numbers are the
//! paper's: Model A's Ψ is 6° at 30 and 10° at 60 L/min, so 26° at 180 L/min is 16° beyond the
//! nearest measured point; speed in body lengths is the speed over the chassis' 100 mm.

use std::path::Path;

use crate::cli::{error_line, jetflex, stderr};

use crate::common::scene_arg as scene;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn check_names_the_extrapolation_of_every_leg_of_the_quadruped() {
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(tmp.path(), &["check", &scene("quadruped.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for leg in ["fl", "fr", "rl", "rr"] {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(leg) && l.contains("envelope"))
            .unwrap_or_else(|| panic!("no envelope line for {leg}: {out}"));
        assert!(
            line.contains("envelope extrapolated: Ψ extrapolated to 26.0°, 16.0° from the nearest measured point (10.0° at 60 L/min); Model A's measured 30–60 L/min"),
            "{line}"
        );
    }
    assert!(
        stderr(&o).contains("warning: 4 of 4 actuator(s) run outside"),
        "{}",
        stderr(&o)
    );
    // Inside: the in-envelope walker says so, with no warning.
    let o = jetflex(tmp.path(), &["check", &scene("walker60.toml")]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        out.matches("envelope inside, Model C's measured 20–60 L/min")
            .count(),
        2,
        "{out}"
    );
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn strict_refuses_with_one_line_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let q = scene("quadruped.toml");
    for args in [
        vec!["check", &q, "--envelope", "strict"],
        vec![
            "run",
            &q,
            "--envelope",
            "strict",
            "--no-render",
            "--out",
            "o",
        ],
        vec![
            "run",
            &q,
            "--set",
            "sim.envelope=strict",
            "--no-render",
            "--out",
            "o",
        ],
    ] {
        let o = jetflex(tmp.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = error_line(&o);
        assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
        assert!(e.contains("quadruped.toml"), "{e}");
        assert!(e.contains("supply[0].flow_lpm"), "{e}");
        assert!(
            e.contains("actuator `fl` runs at 180.0 L/min, outside Model A's measured 30–60 L/min"),
            "{e}"
        );
        assert!(!tmp.path().join("o").exists());
    }
    // The file's own line, when the scene asks for it.
    let src = std::fs::read_to_string(&q)
        .unwrap()
        .replace("[sim]\n", "[sim]\nenvelope = \"strict\"\n");
    std::fs::write(tmp.path().join("q.toml"), src).unwrap();
    let o = jetflex(tmp.path(), &["check", "q.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        error_line(&o).starts_with("error: q.toml:"),
        "{}",
        error_line(&o)
    );
    // ... and a --set bringing the flow inside the range lets it run; warn overrides strict.
    let o = jetflex(
        tmp.path(),
        &["check", "q.toml", "--set", "supply[0].flow_lpm=240"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = jetflex(tmp.path(), &["check", "q.toml", "--envelope", "warn"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 45 L/min per leg: the stall band.
    let o = jetflex(
        tmp.path(),
        &["check", "q.toml", "--set", "supply[0].flow_lpm=180"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        error_line(&o).contains("45.0 L/min, in the stall band 40–50 L/min"),
        "{}",
        error_line(&o)
    );
    let o = jetflex(tmp.path(), &["check", &q, "--set", "sim.envelope=loose"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        error_line(&o).contains("sim.envelope"),
        "{}",
        error_line(&o)
    );
}

#[test]
fn summary_json_and_the_run_table_carry_the_envelope_and_body_lengths() {
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &scene("quadruped.toml"),
            "--no-render",
            "--duration",
            "0.5",
            "--out",
            "q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("envelope"), "{out}");
    assert_eq!(out.matches(" extrapolated\n").count(), 4, "{out}");
    assert!(
        out.lines().any(|l| l.trim_start().starts_with("fl ")
            && l.contains("Ψ extrapolated to 26.0°, 16.0° from the nearest measured point")),
        "{out}"
    );
    assert!(stderr(&o).contains("warning: 4 of 4"), "{}", stderr(&o));
    let s = json(&tmp.path().join("q/summary.json"));
    assert_eq!(s["envelope"], "extrapolated");
    assert_eq!(s["envelope_mode"], "warn");
    assert!((s["envelope_psi_beyond_deg"].as_f64().unwrap() - 16.0).abs() < 1e-9);
    for a in s["actuators"].as_array().unwrap() {
        let e = &a["envelope"];
        assert_eq!(e["status"], "extrapolated");
        assert_eq!(e["model"], "A");
        assert_eq!(e["measured_flow_lpm"], serde_json::json!([30.0, 60.0]));
        assert_eq!(e["stall_band_lpm"], serde_json::json!([40.0, 50.0]));
        assert!((e["flow_beyond_lpm"].as_f64().unwrap() - 120.0).abs() < 1e-9);
        assert!((e["psi_deg"].as_f64().unwrap() - 26.0).abs() < 1e-9);
    }
    let body = &s["rig"]["solids"][0];
    assert_eq!(body["body_length_mm"].as_f64().unwrap(), 100.0);
    let v = body["mean_speed_mm_s"].as_f64().unwrap();
    let bl = body["mean_speed_body_lengths_s"].as_f64().unwrap();
    assert!((bl - v / 100.0).abs() < 1e-12, "{bl} against {v}");
    assert!(out.contains(&format!("({bl:.3} BL/s)")), "{out}");
}

#[test]
fn sweeps_carry_the_envelope_of_every_case() {
    let tmp = tempfile::tempdir().unwrap();
    // The walker's supply feeds two legs: 45, 55 and 65 L/min each.
    let o = jetflex(
        tmp.path(),
        &[
            "sweep",
            &scene("walker60.toml"),
            "--vary",
            "supply[0].flow_lpm=90:130:20",
            "--vary",
            "ground.friction=0.5:0.6:0.1",
            "--set",
            "sim.duration=0.2",
            "--out",
            "sw",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(tmp.path().join("sw/sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "envelope").unwrap();
    let beyond = header
        .iter()
        .position(|h| *h == "envelope_psi_beyond_deg")
        .unwrap();
    for line in lines {
        let c: Vec<&str> = line.split(',').collect();
        let (want, psi) = match c[0] {
            "90" => ("stall", 0.0),
            "110" => ("inside", 0.0),
            // Model C: 10° at 20 and 24° at 60 L/min, so 0.35° per L/min: 1.75° beyond at 65.
            "130" => ("extrapolated", 1.75),
            other => panic!("flow {other}"),
        };
        assert_eq!(c[col], want, "{line}");
        assert!(
            (c[beyond].parse::<f64>().unwrap() - psi).abs() < 1e-4,
            "{line}"
        );
    }
    assert!(tmp.path().join("sw/gait_map.png").exists());
    // The map shades what the CSV says is outside.
    let map = jetflex::sweep::vary::gait_map_from_csv(&csv).unwrap();
    assert_eq!(map.outside, vec![true, true, false, false, true, true]);
}
