//! Contract: every output says where each actuator's flow lies against its model's measured
//! envelope (Table II's Ψ flows, the paper's 40–50 L/min stall band), and `--envelope strict`
//! (or `[sim] envelope = "strict"`) refuses a flow outside it with one line naming the
//! actuator, its flow and the measured range, exit 2, nothing written. The numbers are the
//! paper's: Model A's Ψ is 6° at 30 and 10° at 60 L/min; beyond 60 L/min the release law adds
//! φ·(θ_s(Q) − θ_s(60)), θ_s = ρQ²l/(A·k) computed here by hand, so at the quadruped's 137.5 L/min
//! per leg Ψ is about 29.2°, 19.2° beyond the nearest measured point; speed in body lengths is
//! the speed over the chassis' 100 mm. A flow the rod does not sustain at is "no-sustain"
//! (Model B at 20 L/min, which Table II lists), one it sustains at only from a bend "no-start".

use std::path::Path;

use crate::cli::{error_line, jetflex, stderr};

use crate::common::scene_arg as scene;

/// Model A's Ψ (degrees) at `lpm` per leg above its table: 10° + φ·(θ_s(Q) − θ_s(60)), and the
/// law's σ there.
fn law_psi_a(lpm: f64) -> (f64, f64) {
    let th = |lpm: f64| {
        let q = lpm / 60_000.0;
        (1.2 * q * q * 0.080 / (2.8e-5 * 0.0391)).to_degrees()
    };
    let law = jetflex::actuator::PsiLaw::table_ii_report();
    (
        10.0 + law.law.phi * (th(lpm) - th(60.0)),
        law.anchored_per_theta_s * (th(lpm) - th(60.0)),
    )
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn check_names_the_extrapolation_of_every_leg_of_the_quadruped() {
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(tmp.path(), &["check", &scene("quadruped.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let (psi, sigma) = law_psi_a(137.5);
    let want = format!(
        "envelope extrapolated: Ψ extrapolated by Table II's release law to {psi:.1}° ± {sigma:.1}° (1σ, held out), {:.1}° from the nearest measured point (10.0° at 60 L/min); Model A's measured 30–60 L/min",
        psi - 10.0
    );
    for leg in ["fl", "fr", "rl", "rr"] {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(leg) && l.contains("envelope"))
            .unwrap_or_else(|| panic!("no envelope line for {leg}: {out}"));
        assert!(line.contains(&want), "{line}\nwanted {want}");
        assert!(
            line.contains(&format!("Ψ = {psi:.1}° ± {sigma:.1}°")),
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
            e.contains("actuator `fl` runs at 137.5 L/min, outside Model A's measured 30–60 L/min"),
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
    // At 60 L/min per leg Model A's rod does not start from rest (below 69.9 L/min), but the
    // legs' 40° bend starts it: noted, not refused.
    let o = jetflex(
        tmp.path(),
        &["check", "q.toml", "--set", "supply[0].flow_lpm=240"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("envelope no-start: does not start from rest below 69.9 L/min: at 60.0 L/min it needs an initial bend past 2.1°"),
        "{out}"
    );
    assert!(
        stderr(&o).starts_with("note: 4 of 4 actuator(s) would not start from rest"),
        "{}",
        stderr(&o)
    );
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
    let (psi, sigma) = law_psi_a(137.5);
    assert!(
        out.lines().any(|l| l.trim_start().starts_with("fl ")
            && l.contains(&format!(
                "Ψ extrapolated by Table II's release law to {psi:.1}° ± {sigma:.1}°"
            ))),
        "{out}"
    );
    assert!(stderr(&o).contains("warning: 4 of 4"), "{}", stderr(&o));
    let s = json(&tmp.path().join("q/summary.json"));
    assert_eq!(s["envelope"], "extrapolated");
    assert_eq!(s["envelope_mode"], "warn");
    assert!((s["envelope_psi_beyond_deg"].as_f64().unwrap() - (psi - 10.0)).abs() < 1e-9);
    for a in s["actuators"].as_array().unwrap() {
        let e = &a["envelope"];
        assert_eq!(e["status"], "extrapolated");
        assert_eq!(e["model"], "A");
        assert_eq!(e["measured_flow_lpm"], serde_json::json!([30.0, 60.0]));
        assert_eq!(e["stall_band_lpm"], serde_json::json!([40.0, 50.0]));
        assert!((e["flow_beyond_lpm"].as_f64().unwrap() - 77.5).abs() < 1e-9);
        assert!((e["psi_deg"].as_f64().unwrap() - psi).abs() < 1e-9);
        assert!((e["psi_sigma_deg"].as_f64().unwrap() - sigma).abs() < 1e-9);
        assert_eq!(e["psi_rule"], "law");
        // 137.5 L/min starts Model A from rest (above its 69.9 L/min threshold).
        let st = &e["startup"];
        assert_eq!(st["sustains"], true, "{st}");
        assert_eq!(st["starts_from_rest"], true, "{st}");
        assert_eq!(st["start_flow_lpm"], 69.9, "{st}");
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
            // Model C: 24° at 60 L/min, and the law beyond: φ·(θ_s(65) − θ_s(60)).
            "130" => ("extrapolated", {
                let th = |lpm: f64| {
                    let q = lpm / 60_000.0;
                    (1.2 * q * q * 0.120 / (2.8e-5 * 0.0173)).to_degrees()
                };
                jetflex::actuator::PsiLaw::table_ii().phi * (th(65.0) - th(60.0))
            }),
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

#[test]
fn model_b_at_its_table_ii_20_lpm_does_not_sustain_and_check_says_where_it_starts() {
    // Table II lists Model B's Ψ at 20 L/min, yet the paper's rod from its 1 rad cannot keep
    // going there: the work the switch does per cycle, 4·F·l·Ψ, is below what the damper takes.
    // Where it starts from rest is where the step response's overshoot reaches Ψ, computed here
    // from the closed form of a damped step: θ_s·(1 + exp(−πζ/√(1 − ζ²))) = Ψ(Q), Ψ linear
    // between Table II's 10° at 20 and 19° at 60 L/min.
    let (i, k, c, l): (f64, f64, f64, f64) = (4.03e-5, 0.0206, 1.96e-4, 0.100);
    let zeta: f64 = c / (2.0 * (k * i).sqrt());
    let over = 1.0 + (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    let gap = |lpm: f64| {
        let q = lpm / 60_000.0;
        let th = (1.2 * q * q / 2.8e-5 * l / k).to_degrees();
        th * over - (10.0 + 9.0 * (lpm - 20.0) / 40.0)
    };
    let (mut lo, mut hi) = (20.0, 60.0);
    while hi - lo > 1e-6 {
        let m = 0.5 * (lo + hi);
        if gap(m) >= 0.0 { hi = m } else { lo = m }
    }
    let tmp = tempfile::tempdir().unwrap();
    let b = scene("model_b.toml");
    let o = jetflex(
        tmp.path(),
        &["check", &b, "--set", "actuator[0].flow_lpm=20"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("envelope no-sustain: does not sustain at 20.0 L/min from any bend"),
        "{out}"
    );
    let at = out
        .find("from rest it starts from ")
        .expect("the start-up threshold")
        + 25;
    let x: f64 = out[at..].split(' ').next().unwrap().parse().unwrap();
    assert!(
        (x - hi).abs() <= 0.15,
        "threshold {x} L/min against the closed form's {hi:.2}"
    );
    assert!(stderr(&o).contains("warning: 1 of 1"), "{}", stderr(&o));
    // Strict refuses it; the run says so too, and its own trace dies out.
    let o = jetflex(
        tmp.path(),
        &[
            "check",
            &b,
            "--set",
            "actuator[0].flow_lpm=20",
            "--envelope",
            "strict",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        error_line(&o).contains("does not sustain at 20.0 L/min"),
        "{}",
        error_line(&o)
    );
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &b,
            "--set",
            "actuator[0].flow_lpm=20",
            "--engine",
            "rod",
            "--no-render",
            "--out",
            "b",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&tmp.path().join("b/summary.json"));
    assert_eq!(s["envelope"], "no-sustain");
    let a = &s["actuators"][0];
    assert_eq!(a["sustained"], false, "{a}");
    assert_eq!(a["envelope"]["startup"]["sustains"], false);
    assert_eq!(a["envelope"]["startup"]["starts_from_rest"], false);
    // At 60 L/min, above the threshold, it starts from rest and is inside.
    let o = jetflex(tmp.path(), &["check", &b]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("envelope inside, Model B's measured 20–60 L/min"),
        "{out}"
    );
}

#[test]
fn legs_started_straight_below_the_start_up_flow_do_not_run_and_check_says_why() {
    // The quadruped with its legs straight (initial_angle_deg = 0) on a supply ramping from 0
    // to 240 L/min (60 a leg, below Model A's 69.9 L/min start-up flow): check calls it
    // no-sustain and says what would start it; the run's legs indeed never switch. Ramped to
    // 440 L/min (110 a leg) the legs start from rest.
    let tmp = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(scene("quadruped.toml")).unwrap();
    assert!(src.contains("flow_lpm = 550.0") && src.contains("initial_angle_deg = 40.0"));
    let ramp = |top: f64, name: &str| {
        let s = src
            .replace(
                "flow_lpm = 550.0",
                &format!("schedule = [[0.0, 0.0], [1.0, {top:.1}]]"),
            )
            .replace("initial_angle_deg = 40.0", "initial_angle_deg = 0.0");
        std::fs::write(tmp.path().join(name), s).unwrap();
    };
    ramp(240.0, "low.toml");
    ramp(440.0, "high.toml");
    let o = jetflex(tmp.path(), &["check", "low.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("envelope no-sustain: does not start at 60.0 L/min from its 0.0° bend: it needs a bend past 2.1°, or from rest it starts from 69.9 L/min"),
        "{out}"
    );
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            "low.toml",
            "--no-render",
            "--duration",
            "3",
            "--out",
            "r",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&tmp.path().join("r/summary.json"));
    for a in s["actuators"].as_array().unwrap() {
        assert_ne!(a["sustained"], true, "{}", a["name"]);
    }
    let o = jetflex(tmp.path(), &["check", "high.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        !out.contains("no-sustain") && !out.contains("no-start"),
        "{out}"
    );
}
