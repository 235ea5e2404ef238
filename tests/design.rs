//! Contract: `jetflex design gait` through the real binary, as a user checks it. One seed gives
//! the same search twice (every candidate's score, bit for bit, and the same best); a search
//! killed with SIGKILL mid-way and rerun with `--resume` reaches the uninterrupted result (and
//! Ctrl-C stops it with exit 130 and a line saying how to go on); the
//! best scene is runnable and its header states its score; candidates outside the measured
//! envelope are infeasible; shards merge into the best of their restarts; bad arguments are
//! one-line errors (exit 2) that leave a user's directory untouched. (That CMA-ES finds a known
//! optimum is checked against an analytic objective in `src/design/gait/mod.rs`.)

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::cli::{error_line, jetflex, stderr};
use crate::common::root;

fn walker60() -> String {
    root()
        .join("scenes/walker60.toml")
        .to_string_lossy()
        .into_owned()
}

/// A cheap search on the bundled in-envelope walker: 1 s runs, 2 members (nominal, dt/2),
/// generations of 4.
fn args<'a>(scene: &'a str, out: &'a str, budget: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "design",
        "gait",
        scene,
        "--vary",
        "body[0].mass_g=40:100",
        "--vary",
        "ground.friction=0.35:0.6",
        "--budget",
        budget,
        "--population",
        "4",
        "--spread",
        "2",
        "--duration",
        "1",
        "--seed",
        "5",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", stderr(o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The journal's candidate lines (its first line names the search).
fn journal(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap_or_default()
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect()
}

#[test]
fn one_seed_gives_one_search_and_a_killed_search_resumes_to_it() {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    ok(&jetflex(tmp.path(), &args(&w, "a", "12", &[])));
    ok(&jetflex(tmp.path(), &args(&w, "b", "12", &[])));
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    assert_eq!(journal(&a).len(), 12);
    assert_eq!(journal(&a), journal(&b), "same seed, same candidates");
    let best = json(&a.join("design.json"))["best"]["score"]
        .as_f64()
        .unwrap();
    assert_eq!(
        best,
        json(&b.join("design.json"))["best"]["score"]
            .as_f64()
            .unwrap()
    );
    assert_eq!(
        std::fs::read(a.join("best.toml")).unwrap(),
        std::fs::read(b.join("best.toml")).unwrap()
    );
    // Another seed searches elsewhere.
    let mut other = args(&w, "c", "4", &[]);
    let s = other.iter().position(|a| *a == "5").unwrap();
    other[s] = "6";
    ok(&jetflex(tmp.path(), &other));
    assert_ne!(journal(&tmp.path().join("c")), journal(&a)[..4].to_vec());

    // Killed (SIGKILL: no chance to tidy up) once it has journaled a few candidates.
    let k = tmp.path().join("k");
    let mut child = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(args(&w, "k", "12", &[]))
        .current_dir(tmp.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while journal(&k).len() < 3 && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let still_running = child.try_wait().unwrap().is_none();
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = journal(&k).len();
    assert!(
        still_running && (3..12).contains(&kept),
        "killed mid-way ({kept} journaled)"
    );
    assert!(
        !k.join("design.json").exists(),
        "no outputs from a killed search"
    );
    let out = ok(&jetflex(tmp.path(), &args(&w, "k", "12", &["--resume"])));
    assert!(out.contains(&format!("{kept} from the journal")), "{out}");
    assert_eq!(
        journal(&k),
        journal(&a),
        "resumed to the uninterrupted search"
    );
    assert_eq!(
        std::fs::read(k.join("best.toml")).unwrap(),
        std::fs::read(a.join("best.toml")).unwrap()
    );
    // --resume of another search is refused, the journal untouched.
    let mut changed = args(&w, "k", "12", &["--resume"]);
    let b = changed
        .iter()
        .position(|a| *a == "body[0].mass_g=40:100")
        .unwrap();
    changed[b] = "body[0].mass_g=40:90";
    let o = jetflex(tmp.path(), &changed);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        error_line(&o).contains("another search"),
        "{}",
        error_line(&o)
    );
    assert_eq!(journal(&k), journal(&a));
}

#[test]
fn ctrl_c_leaves_a_resumable_journal_and_says_how_to_go_on() {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    let i = tmp.path().join("i");
    let mut child = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(args(&w, "i", "8", &[]))
        .current_dir(tmp.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while journal(&i).len() < 2 && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "finished before the signal"
    );
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) },
        0
    );
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let e = error_line(&o);
    let kept = journal(&i).len();
    assert!(
        e.contains("interrupted by SIGINT")
            && e.contains(&format!("the {kept} candidate(s) finished are in"))
            && e.contains("--resume"),
        "{e}"
    );
    assert!(kept < 8 && !i.join("best.toml").exists());
    let out = ok(&jetflex(tmp.path(), &args(&w, "i", "8", &["--resume"])));
    assert!(out.contains(&format!("{kept} from the journal")), "{out}");
    assert_eq!(journal(&i).len(), 8);
}

#[test]
fn the_outputs_state_the_best_and_the_search_rises() {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    let out = ok(&jetflex(tmp.path(), &args(&w, "d", "12", &[])));
    let d = tmp.path().join("d");
    for f in [
        "best.toml",
        "convergence.csv",
        "convergence.png",
        "convergence.svg",
        "report.md",
        "design.json",
        "journal.jsonl",
    ] {
        assert!(d.join(f).is_file(), "{f}");
    }
    let design = json(&d.join("design.json"));
    let best = design["best"]["score"].as_f64().unwrap();
    assert!(out.contains(&format!("best score {best:.3}")), "{out}");
    // convergence.csv: the best so far never falls, and is the best of every candidate.
    let csv = std::fs::read_to_string(d.join("convergence.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let cells: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let so_far: Vec<f64> = cells
        .iter()
        .map(|c| c[col("best_so_far")].parse().unwrap())
        .collect();
    assert_eq!(so_far.len(), 3, "12 evaluations in generations of 4");
    assert!(so_far.windows(2).all(|w| w[1] >= w[0]), "{csv}");
    assert!((so_far[2] - best).abs() < 1e-6);
    // The objective's own columns: every candidate counted once, as infeasible, penalised or
    // clean, and the best clean objective so far never falls.
    for c in &cells {
        let n: usize = c[col("evaluated")].parse().unwrap();
        let (i, p): (usize, usize) = (
            c[col("infeasible")].parse().unwrap(),
            c[col("penalised")].parse().unwrap(),
        );
        assert!(i + p <= n, "{csv}");
        let has_median = !c[col("median_objective")].is_empty();
        assert_eq!(
            has_median,
            i + p < n,
            "a median objective where some candidate is clean: {csv}"
        );
    }
    let objective: Vec<f64> = cells
        .iter()
        .filter_map(|c| c[col("best_objective_so_far")].parse().ok())
        .collect();
    assert!(objective.windows(2).all(|w| w[1] >= w[0]), "{csv}");
    // The best scene runs as it is, its header carries the score and the fields.
    let toml = std::fs::read_to_string(d.join("best.toml")).unwrap();
    assert!(
        toml.starts_with("# Designed by `jetflex design gait`"),
        "{toml}"
    );
    assert!(toml.contains(&format!("# Score {best:.3}")), "{toml}");
    let mass = design["best"]["values"][0].as_f64().unwrap();
    assert!((40.0..=100.0).contains(&mass));
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            "d/best.toml",
            "--no-render",
            "--duration",
            "1",
            "--out",
            "r",
        ],
    );
    let stdout = ok(&o);
    assert!(stdout.contains("chassis"), "{stdout}");
    let summary = json(&tmp.path().join("r/summary.json"));
    assert_eq!(summary["envelope"], "inside");
    assert!((summary["rig"]["solids"][0]["mass_kg"].as_f64().unwrap() - mass * 1e-3).abs() < 1e-12);
    let report = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert!(report.contains("## Top candidates") && report.contains("speed"));
}

/// A one-member search of walker60 with `flag`, out to `out`: its design.json, after checking
/// that every top candidate ran the margin runs `labels` and scores the documented sum,
/// score = median speed − 1000 × (regime + legs + heading + spread + bounds + margins).
fn margin_search(flag: &str, out: &str, labels: &[&str]) -> serde_json::Value {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    let mut a = args(&w, out, "4", &[flag]);
    let s = a.iter().position(|a| *a == "2").unwrap();
    a[s] = "1";
    ok(&jetflex(tmp.path(), &a));
    let design = json(&tmp.path().join(out).join("design.json"));
    for c in design["top"].as_array().unwrap() {
        let m = &c["measured"];
        let ran: Vec<&str> = m["margins"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r[0].as_str().unwrap())
            .collect();
        assert_eq!(ran, labels);
        let p = &m["penalties"];
        let total: f64 = ["regime", "legs", "heading", "spread", "bounds", "margins"]
            .iter()
            .map(|k| p[k].as_f64().unwrap())
            .sum();
        let want = m["objective"].as_f64().unwrap() - 1000.0 * total;
        assert!((c["score"].as_f64().unwrap() - want).abs() < 1e-6, "{c:#}");
        assert_eq!(m["speed_mm_s"][0], m["objective"]);
    }
    design
}

#[test]
fn margins_run_each_candidate_off_nominal_and_the_score_is_the_documented_sum() {
    let design = margin_search(
        "--margins",
        "m",
        &[
            "flow ×0.9",
            "flow ×1.1",
            "ground friction ×0.8",
            "ground friction ×1.2",
        ],
    );
    assert_eq!(design["margins"], true);
}

#[test]
fn uncertainty_margins_run_table_ii_members_and_are_in_the_score() {
    // `--uncertainty-margins`: each feasible candidate also runs with k ±5%, c ±10% and Ψ ± its
    // reading (one at a time, as `run --uncertainty`), and a member that does not step is
    // penalised in the same sum as the flow and friction margins.
    let design = margin_search(
        "--uncertainty-margins",
        "u",
        &["k +5%", "k −5%", "c +10%", "c −10%", "Ψ +σ", "Ψ −σ"],
    );
    assert_eq!(design["margins"], false);
    assert_eq!(design["uncertainty_margins"], true);
}

#[test]
fn a_terrain_scores_each_candidate_on_it_too_and_the_worst_score_counts() {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    let mut a = args(&w, "t", "4", &["--terrain", "ground.slope_deg=2"]);
    let s = a.iter().position(|a| *a == "2").unwrap();
    a[s] = "1";
    ok(&jetflex(tmp.path(), &a));
    let design = json(&tmp.path().join("t/design.json"));
    assert_eq!(
        design["terrains"],
        serde_json::json!(["ground.slope_deg=2"])
    );
    for c in design["top"].as_array().unwrap() {
        let m = &c["measured"];
        let p = &m["penalties"];
        let total: f64 = ["regime", "legs", "heading", "spread", "bounds", "margins"]
            .iter()
            .map(|k| p[k].as_f64().unwrap())
            .sum();
        let flat = m["objective"].as_f64().unwrap() - 1000.0 * total;
        let t = &m["terrains"][0];
        assert_eq!(t["terrain"], "ground.slope_deg=2");
        let want = flat.min(t["score"].as_f64().unwrap());
        assert!((c["score"].as_f64().unwrap() - want).abs() < 1e-6, "{c:#}");
    }
    // The terrain's numbers are a plain run's: the best scene on 2°, one member, 1 s.
    let best = &design["best"]["measured"]["terrains"][0];
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            "t/best.toml",
            "--set",
            "ground.slope_deg=2",
            "--duration",
            "1",
            "--no-render",
            "--out",
            "r",
        ],
    );
    ok(&o);
    let r = json(&tmp.path().join("r/summary.json"));
    let v = r["rig"]["solids"][0]["mean_speed_mm_s"].as_f64().unwrap();
    assert!(
        (best["speed_mm_s"][0].as_f64().unwrap() - v).abs() < 1e-6,
        "{best} against {v}"
    );
    let report = std::fs::read_to_string(tmp.path().join("t/report.md")).unwrap();
    assert!(
        report.contains("on terrain `ground.slope_deg=2`"),
        "{report}"
    );
    assert!(report.contains("on ground.slope_deg=2: speed"), "{report}");
    // A terrain that names no field is refused before anything runs.
    let o = jetflex(tmp.path(), &args(&w, "u", "4", &["--terrain", ";"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(!tmp.path().join("u").exists());
}

#[test]
fn outside_the_envelope_is_infeasible_unless_asked() {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    // 65–75 L/min per leg: above Model C's measured 60.
    let mut a = args(&w, "e", "4", &[]);
    let f = a
        .iter()
        .position(|a| *a == "ground.friction=0.35:0.6")
        .unwrap();
    a[f] = "supply[0].flow_lpm=130:150";
    let out = ok(&jetflex(tmp.path(), &a));
    let design = json(&tmp.path().join("e/design.json"));
    assert!(
        design["best"]["infeasible"]
            .as_str()
            .unwrap()
            .starts_with("outside the envelope: actuator `left`"),
        "{design:#}"
    );
    assert!(out.contains("infeasible"), "{out}");
    // With --envelope warn they run (and are scored).
    a.extend(["--envelope", "warn"]);
    let s = a.iter().position(|a| *a == "e").unwrap();
    a[s] = "e2";
    ok(&jetflex(tmp.path(), &a));
    let design = json(&tmp.path().join("e2/design.json"));
    assert!(design["best"]["infeasible"].is_null(), "{design:#}");
}

#[test]
fn shards_are_independent_restarts_and_merge_keeps_the_best() {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    for k in ["1/2", "2/2"] {
        ok(&jetflex(tmp.path(), &args(&w, "s", "4", &["--shard", k])));
    }
    let shards = tmp.path().join("s/shards");
    let score = |k: &str| json(&shards.join(k).join("design.json"))["best"]["score"].as_f64();
    let (s1, s2) = (score("1-of-2").unwrap(), score("2-of-2").unwrap());
    assert_ne!(
        journal(&shards.join("1-of-2")),
        journal(&shards.join("2-of-2")),
        "different seeds"
    );
    let out = ok(&jetflex(tmp.path(), &["merge", "s"]));
    assert!(out.contains("best of the design shards"), "{out}");
    let merged = json(&tmp.path().join("s/design.json"));
    assert_eq!(merged["best"]["score"].as_f64().unwrap(), s1.max(s2));
    let best_shard = if s2 > s1 { "2-of-2" } else { "1-of-2" };
    assert_eq!(merged["best_restart"], best_shard);
    assert_eq!(
        std::fs::read(tmp.path().join("s/best.toml")).unwrap(),
        std::fs::read(shards.join(best_shard).join("best.toml")).unwrap()
    );
    let csv = std::fs::read_to_string(tmp.path().join("s/convergence.csv")).unwrap();
    assert!(csv.starts_with("restart,generation,"), "{csv}");
    assert_eq!(csv.lines().count(), 3, "{csv}");
}

#[test]
fn bad_arguments_are_one_line_errors_and_touch_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    // A user's directory is not replaced.
    let mine = tmp.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "keep").unwrap();
    let o = jetflex(tmp.path(), &args(&w, "mine", "4", &[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        error_line(&o).contains("jetflex did not write"),
        "{}",
        error_line(&o)
    );
    assert_eq!(
        std::fs::read_to_string(mine.join("notes.txt")).unwrap(),
        "keep"
    );
    assert_eq!(std::fs::read_dir(&mine).unwrap().count(), 1);
    for (change, needle) in [
        (
            ("body[0].mass_g=40:100", "body[0].mas_g=40:100"),
            "unknown field",
        ),
        (
            ("body[0].mass_g=40:100", "body[0].mass_g=100:40"),
            "HI must be above LO",
        ),
        (("12", "0"), "--budget"),
        (("2", "13"), "--spread"),
    ] {
        let mut a = args(&w, "x", "12", &[]);
        let i = a.iter().position(|a| *a == change.0).unwrap();
        a[i] = change.1;
        let o = jetflex(tmp.path(), &a);
        assert_eq!(o.status.code(), Some(2), "{change:?}: {}", stderr(&o));
        let e = error_line(&o);
        assert!(e.contains(needle), "{change:?}: {e}");
        assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
        assert!(
            !tmp.path().join("x").exists(),
            "{change:?} wrote its output"
        );
    }
    let o = jetflex(
        tmp.path(),
        &args(&w, "x", "4", &["--objective", "speed-at-flow"]),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        error_line(&o).contains("--max-flow-lpm"),
        "{}",
        error_line(&o)
    );
    let o = jetflex(tmp.path(), &args(&w, "x", "4", &["--resume"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(!tmp.path().join("x").exists());
    // A scene that is not a rig.
    let a = root()
        .join("scenes/model_d.toml")
        .to_string_lossy()
        .into_owned();
    let m = [
        "design",
        "gait",
        &a,
        "--vary",
        "actuator[0].flow_lpm=50:60",
        "--budget",
        "4",
        "--out",
        "x",
    ];
    let o = jetflex(tmp.path(), &m);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(error_line(&o).contains("not a rig"), "{}", error_line(&o));
}

#[test]
fn a_job_step_evaluates_one_candidate_as_the_search_does_and_srun_needs_an_allocation() {
    // `--launcher srun` outside a Slurm allocation: a one-line error naming the flag and the fix,
    // and nothing written. (scripts/test-slurm runs the search across a real allocation.)
    let tmp = tempfile::tempdir().unwrap();
    let w = walker60();
    let o = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(args(&w, "s", "4", &["--launcher", "srun"]))
        .current_dir(tmp.path())
        .env_remove("SLURM_JOB_ID")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = error_line(&o);
    assert!(
        e.contains("--launcher") && e.contains("sbatch --ntasks"),
        "{e}"
    );
    assert!(!tmp.path().join("s").exists());
    // What a job step prints for a candidate is the journal entry the search itself wrote.
    let out = ok(&jetflex(tmp.path(), &args(&w, "j", "4", &[])));
    assert!(out.contains("best score"), "{out}");
    let entries = journal(&tmp.path().join("j"));
    let first: serde_json::Value = serde_json::from_str(&entries[0]).unwrap();
    let key: Vec<&str> = first["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let point = format!("{}:{}", first["generation"], key.join(","));
    let step = ok(&jetflex(
        tmp.path(),
        &args(&w, "unused", "4", &["--evaluate-one", &point]),
    ));
    let printed: serde_json::Value = serde_json::from_str(step.trim()).unwrap();
    assert_eq!(printed, first);
    assert!(
        !tmp.path().join("unused").exists(),
        "a job step writes nothing"
    );
}
