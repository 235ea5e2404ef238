//! Contract: jetflex never destroys what it did not write. Through the real binary: an output
//! path is replaced only when it is empty or carries jetflex's marker (and nothing foreign was
//! added); stale stagings of dead runs are cleaned and live ones kept; SIGTERM stops a run with
//! 143 and no leftovers; a file-size limit is a clean write error; concurrent runs into one
//! directory end with one complete run; positions far from the origin are checked in f64 and
//! refused beyond the accurate range; resource bounds refuse with the numbers; a short run's
//! `sustained` is unknown.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::cli::{entries, error_line, jetflex, stderr};
use crate::common::root;

fn model_d() -> String {
    root()
        .join("scenes/model_d.toml")
        .to_str()
        .unwrap()
        .to_string()
}

/// `jetflex run model_d --no-render` for `secs` into `out`.
fn run_into(dir: &Path, out: &Path, secs: &str) -> std::process::Output {
    jetflex(
        dir,
        &[
            "run",
            &model_d(),
            "--no-render",
            "--duration",
            secs,
            "--out",
            out.to_str().unwrap(),
        ],
    )
}

fn assert_refused(o: &std::process::Output, path: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    let line = error_line(o);
    assert!(line.contains(path), "names the path: {line}");
    assert!(
        line.contains("choose another output path"),
        "says the fix: {line}"
    );
    assert_eq!(
        stderr(o).lines().filter(|l| l.starts_with("error")).count(),
        1,
        "one line: {}",
        stderr(o)
    );
}

/// Hidden entries beside an output (stagings, replaced directories, temporary files).
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

#[test]
fn a_users_directory_or_file_is_never_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let precious = tmp.path().join("precious");
    std::fs::create_dir(&precious).unwrap();
    std::fs::write(precious.join("thesis.tex"), "my thesis").unwrap();
    assert_refused(&run_into(tmp.path(), &precious, "0.1"), "precious");
    assert_eq!(
        std::fs::read_to_string(precious.join("thesis.tex")).unwrap(),
        "my thesis"
    );
    assert_eq!(entries(&precious), 1);

    let afile = tmp.path().join("afile");
    std::fs::write(&afile, "data").unwrap();
    assert_refused(&run_into(tmp.path(), &afile, "0.1"), "afile");
    assert_eq!(std::fs::read_to_string(&afile).unwrap(), "data");

    // The sweep follows the same rule.
    let notes = tmp.path().join("notes");
    std::fs::create_dir(&notes).unwrap();
    std::fs::write(notes.join("notes.txt"), "mine").unwrap();
    let o = jetflex(
        tmp.path(),
        &["sweep", &model_d(), "--flow", "60", "--out", "notes"],
    );
    assert_refused(&o, "notes");
    assert!(notes.join("notes.txt").exists());

    // The default out/<scene> too.
    let out = tmp.path().join("out/model_d");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    let o = jetflex(
        tmp.path(),
        &["run", &model_d(), "--no-render", "--duration", "0.1"],
    );
    assert_refused(&o, "out/model_d");
    assert!(out.join("keep.txt").exists());
    assert!(
        leftovers(tmp.path()).is_empty(),
        "{:?}",
        leftovers(tmp.path())
    );
    assert!(leftovers(&tmp.path().join("out")).is_empty());
}

#[test]
fn jetflex_replaces_its_own_output_and_an_empty_directory_but_not_added_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    std::fs::create_dir(&out).unwrap();
    let o = run_into(tmp.path(), &out, "0.1");
    assert!(o.status.success(), "an empty directory: {}", stderr(&o));
    let marker: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(".jetflex")).unwrap()).unwrap();
    assert_eq!(marker["tool"], "jetflex");
    assert_eq!(marker["version"], env!("CARGO_PKG_VERSION"));
    assert!(marker["command"].as_str().unwrap().contains("jetflex run"));
    let size = std::fs::metadata(out.join("trace.csv")).unwrap().len();
    assert_eq!(marker["files"]["trace.csv"], size);

    let again = run_into(tmp.path(), &out, "0.2");
    assert!(again.status.success(), "its own output: {}", stderr(&again));
    assert!(std::fs::metadata(out.join("trace.csv")).unwrap().len() > size);

    // `plot` adds figures and records them, so a rerun may still replace the directory.
    let o = jetflex(tmp.path(), &["plot", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("waveform.png").exists());
    let o = run_into(tmp.path(), &out, "0.1");
    assert!(o.status.success(), "after plot: {}", stderr(&o));

    // A file a user put into a run directory is theirs: refused, kept.
    std::fs::write(out.join("notes.md"), "my notes").unwrap();
    let o = run_into(tmp.path(), &out, "0.1");
    assert_refused(&o, "run");
    assert!(error_line(&o).contains("notes.md"), "{}", error_line(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.md")).unwrap(),
        "my notes"
    );
    // So is a figure jetflex did not write, in a directory `plot` is pointed at.
    std::fs::remove_file(out.join("notes.md")).unwrap();
    std::fs::write(out.join("waveform.png"), "a user's figure").unwrap();
    let o = jetflex(tmp.path(), &["plot", out.to_str().unwrap()]);
    assert_refused(&o, "waveform.png");
    assert_eq!(
        std::fs::read_to_string(out.join("waveform.png")).unwrap(),
        "a user's figure"
    );
}

#[test]
fn single_file_outputs_replace_only_jetflex_files() {
    let tmp = tempfile::tempdir().unwrap();
    // A PNG of someone else's is kept; a strobe jetflex wrote may be rewritten.
    let png = tmp.path().join("fig.png");
    image::RgbaImage::new(4, 4).save(&png).unwrap();
    let before = std::fs::read(&png).unwrap();
    let strobe = |out: &str| {
        jetflex(
            tmp.path(),
            &[
                "render",
                &model_d(),
                "--strobe",
                "3",
                "--engine",
                "rod",
                "--out",
                out,
            ],
        )
    };
    assert_refused(&strobe("fig.png"), "fig.png");
    assert_eq!(std::fs::read(&png).unwrap(), before);

    // A scene `design` did not write is kept; its own may be rewritten.
    std::fs::write(tmp.path().join("mine.toml"), "# my scene\n").unwrap();
    let design = |out: &str| {
        jetflex(
            tmp.path(),
            &["design", "--target-hz", "4", "--flow", "60", "--out", out],
        )
    };
    assert_refused(&design("mine.toml"), "mine.toml");
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("mine.toml")).unwrap(),
        "# my scene\n"
    );
    assert!(design("new.toml").status.success());
    let o = design("new.toml");
    assert!(o.status.success(), "its own scene: {}", stderr(&o));
}

#[test]
fn stale_staging_of_a_dead_run_is_cleaned_and_a_live_one_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let live = std::process::id();
    let marker = r#"{"tool":"jetflex","version":"0","command":"x","files":{},"dirs":[]}"#;
    let mk = |name: String, marked: bool| -> PathBuf {
        let d = tmp.path().join(name);
        std::fs::create_dir(&d).unwrap();
        std::fs::write(d.join("frame_00000.png"), "half a frame").unwrap();
        if marked {
            std::fs::write(d.join(".jetflex"), marker).unwrap();
        }
        d
    };
    // An earlier output is in place, so a dead run's replaced directory is garbage (with the
    // target missing it would be moved back instead: the unit tests of `output::stage`).
    assert!(
        run_into(tmp.path(), &tmp.path().join("run"), "0.1")
            .status
            .success()
    );
    let stale = mk(format!(".run.partial-{dead}-0"), true);
    let stale_old = mk(format!(".run.old-{dead}-3"), true);
    let alive = mk(format!(".run.partial-{live}-0"), true);
    let unmarked = mk(format!(".run.partial-{dead}-1"), false);
    let other_target = mk(format!(".other.partial-{dead}-0"), true);
    let o = run_into(tmp.path(), &tmp.path().join("run"), "0.1");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stale.exists(), "dead PID, jetflex's marker: removed");
    assert!(
        !stale_old.exists(),
        "a replaced directory of a dead run: removed"
    );
    assert!(alive.exists(), "a live PID's staging is kept");
    assert!(
        unmarked.exists(),
        "without a marker it is not provably jetflex's"
    );
    assert!(
        other_target.exists(),
        "another target's staging is not this run's to clean"
    );
}

/// Starts a long run into `out` and returns the child once its staging directory exists.
fn start_long_run(dir: &Path, out: &Path) -> std::process::Child {
    let child = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args([
            "run",
            &model_d(),
            "--no-render",
            "--duration",
            "600",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !leftovers(dir).iter().any(|n| n.contains(".partial-")) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no staging appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Well into the step loop.
    std::thread::sleep(Duration::from_millis(300));
    child
}

#[test]
fn sigterm_and_sigint_stop_a_run_and_leave_the_old_output() {
    for (signal, status) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        assert!(run_into(tmp.path(), &out, "0.1").status.success());
        let old = std::fs::read(out.join("trace.csv")).unwrap();
        let child = start_long_run(tmp.path(), &out);
        let sent = Instant::now();
        // SAFETY: sending a signal to our own child process.
        assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
        let o = child.wait_with_output().unwrap();
        assert!(
            sent.elapsed() < Duration::from_secs(10),
            "stops promptly: {:?}",
            sent.elapsed()
        );
        assert_eq!(o.status.code(), Some(status), "{}", stderr(&o));
        assert!(error_line(&o).contains("interrupted"), "{}", stderr(&o));
        assert_eq!(std::fs::read(out.join("trace.csv")).unwrap(), old);
        assert!(
            leftovers(tmp.path()).is_empty(),
            "{:?}",
            leftovers(tmp.path())
        );
    }
}

#[test]
fn a_file_size_limit_is_a_clean_write_error() {
    let tmp = tempfile::tempdir().unwrap();
    // 64 blocks (32 KiB in sh, 64 KiB in bash): far less than a 1 s trace.csv.
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -f 64 && exec '{}' run '{}' --no-render --duration 1 --out run",
            env!("CARGO_BIN_EXE_jetflex"),
            model_d()
        ))
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = error_line(&o);
    assert!(
        line.contains("trace.csv") && line.contains("too large"),
        "{line}"
    );
    assert_eq!(entries(tmp.path()), 0, "no staging, no output");
}

#[test]
fn concurrent_runs_into_one_directory_end_with_one_complete_run() {
    let tmp = tempfile::tempdir().unwrap();
    let spawn = |secs: &str| {
        Command::new(env!("CARGO_BIN_EXE_jetflex"))
            .args([
                "run",
                &model_d(),
                "--no-render",
                "--duration",
                secs,
                "--out",
                "run",
            ])
            .current_dir(tmp.path())
            .output()
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| spawn("0.3").unwrap());
        let b = s.spawn(|| spawn("0.4").unwrap());
        (a.join().unwrap(), b.join().unwrap())
    });
    assert!(a.status.success() || b.status.success());
    let out = tmp.path().join("run");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let duration = summary["duration_s"].as_f64().unwrap();
    let dt = summary["dt_s"].as_f64().unwrap();
    let rows = std::fs::read_to_string(out.join("trace.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(
        rows,
        (duration / dt).round() as usize + 2,
        "trace of the same run"
    );
    assert!(
        leftovers(tmp.path()).is_empty(),
        "{:?}",
        leftovers(tmp.path())
    );
}

/// Two Model D actuators 20 mm apart along their bending normal, with their bases at
/// `(d, d, d)`, plus `extra` in the second actuator's table.
fn pair_at(d_mm: f64, gap_mm: f64) -> String {
    format!(
        "# far pair\n[sim]\nduration = 0.1\n\n[[actuator]]\nname = \"a\"\npreset = \"D\"\nflow_lpm = 60\nbase_mm = [{d_mm}, {d_mm}, {d_mm}]\n\n[[actuator]]\nname = \"b\"\npreset = \"D\"\nflow_lpm = 60\nbase_mm = [{d_mm}, {}, {d_mm}]\n",
        d_mm + gap_mm
    )
}

#[test]
fn the_start_check_does_not_depend_on_the_distance_from_the_origin() {
    let tmp = tempfile::tempdir().unwrap();
    let check = |body: String| {
        std::fs::write(tmp.path().join("pair.toml"), body).unwrap();
        jetflex(tmp.path(), &["check", "pair.toml"])
    };
    // 4 mm apart, the 10 mm wide bent segments overlap: by the same depth wherever they are.
    let near = check(pair_at(20.0, 4.0));
    assert_eq!(near.status.code(), Some(2), "{}", stderr(&near));
    assert!(error_line(&near).contains("overlaps actuator `a` by"));
    for d in [20.0, 1_000.0, 9_900.0, -9_900.0] {
        let o = check(pair_at(d, 20.0));
        assert!(o.status.success(), "20 mm apart at {d} mm: {}", stderr(&o));
        let o = check(pair_at(d, 4.0));
        assert_eq!(error_line(&o), error_line(&near), "at {d} mm");
    }
    // Beyond the accurate f32 range: refused with the range and the fix.
    let o = check(pair_at(32_000.0, 20.0));
    assert_eq!(o.status.code(), Some(2));
    let line = error_line(&o);
    for s in [
        "pair.toml:",
        "actuator[0].base_mm",
        "±10000 mm",
        "towards the origin",
    ] {
        assert!(line.contains(s), "`{s}` in {line}");
    }
}

#[test]
fn a_one_second_run_reports_sustained_unknown() {
    let tmp = tempfile::tempdir().unwrap();
    let o = run_into(tmp.path(), &tmp.path().join("run"), "1");
    assert!(o.status.success());
    let table = String::from_utf8_lossy(&o.stdout).into_owned();
    let row = table
        .lines()
        .find(|l| l.trim_start().starts_with("model_d"))
        .unwrap();
    // The sustained column, then the envelope's (60 L/min is inside Model D's 30–60 L/min).
    let cols: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(cols[cols.len() - 2..], ["unknown", "inside"], "{row}");
    assert!(row.contains('—'), "no frequency either: {row}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("run/summary.json")).unwrap(),
    )
    .unwrap();
    assert!(summary["actuators"][0]["sustained"].is_null());
    // 10 s is long enough to say yes.
    let o = run_into(tmp.path(), &tmp.path().join("run10"), "10");
    let table = String::from_utf8_lossy(&o.stdout).into_owned();
    let row = table
        .lines()
        .find(|l| l.trim_start().starts_with("model_d"))
        .unwrap();
    let cols: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(cols[cols.len() - 2..], ["yes", "inside"], "{row}");
}

#[test]
fn resource_bounds_refuse_with_the_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    let actuator = "[[actuator]]\npreset = \"A\"\nflow_lpm = 60\n";
    let many = |n: usize, extra: &str| {
        let mut body = String::from("# bounds\n[sim]\nduration = 0.1\n\n");
        for i in 0..n {
            body += &format!("{actuator}base_mm = [0.0, {}.0, 0.0]\n{extra}", 20 * i);
        }
        body
    };
    let cases: [(String, &[&str], &[&str]); 4] = [
        (
            many(257, ""),
            &["check", "s.toml"],
            &["257 actuators", "256"],
        ),
        (
            many(100, "segments = 64\n"),
            &["check", "s.toml"],
            &["6400 segments", "4096"],
        ),
        (
            // 24 × 3600 s at the default 1 ms step: 8.64e7 trace values.
            many(24, "").replace("duration = 0.1", "duration = 3600"),
            &["check", "s.toml"],
            &["sim.duration", "8.64e7", "values", "5e7"],
        ),
        (
            many(1, "").replace("duration = 0.1", "duration = 3600")
                + "[render]\nwidth = 640\nheight = 480\nfps = 30\n",
            &["run", "s.toml", "--out", "o"],
            &["render.fps", "108001 frames", "--no-render"],
        ),
    ];
    for (body, args, needles) in cases {
        std::fs::write(tmp.path().join("s.toml"), body).unwrap();
        let o = jetflex(tmp.path(), args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let line = error_line(&o);
        for n in needles {
            assert!(line.contains(n), "`{n}` in {line}");
        }
        assert!(!tmp.path().join("o").exists());
    }
    // `--segments` is held to the same bound.
    std::fs::write(tmp.path().join("s.toml"), many(100, "")).unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            "s.toml",
            "--no-render",
            "--segments",
            "64",
            "--out",
            "o",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        error_line(&o).contains("6400 segments"),
        "{}",
        error_line(&o)
    );
    assert!(!tmp.path().join("o").exists());
}

#[test]
fn a_fixed_chain_keeps_its_frequency_far_from_the_origin() {
    // What the ±10 m limit rests on (the manual, docs/src/limits.md): a fixed-base chain is computed in reduced
    // coordinates, so f32 positions barely matter to it; shifted past the limit (bypassing the
    // check, through the library) it keeps its frequency.
    let s = crate::common::load(&root().join("scenes/model_d.toml"), None, None, None);
    let f = |shift: f64| {
        let mut s = s.clone();
        for a in &mut s.actuators {
            a.base += glam::DVec3::splat(shift);
        }
        let run = jetflex::run::simulate(&s, false, &mut |_, _| {}).unwrap();
        run.oscillations[0].frequency_hz.unwrap()
    };
    let near = f(0.0);
    // The manual: 7·10⁻⁸ at 10 m, 6·10⁻⁷ at 100 m (bounds about 3× those).
    for (d, bound) in [(10.0, 3e-7), (100.0, 2e-6)] {
        let far = f(d);
        let rel = (far - near) / near;
        eprintln!("Model D N = 8: {near:.9} Hz at the origin, {far:.9} Hz at {d} m: {rel:.1e}");
        assert!(rel.abs() < bound, "at {d} m: {rel:e}");
    }
}

#[test]
fn a_body_rests_at_the_same_height_at_the_edge_of_the_range() {
    // The manual, docs/src/limits.md: a box resting on the ground sits at the same height to 0.1 µm at the
    // origin and 9.9 m away (bound 0.3 µm).
    let tmp = tempfile::tempdir().unwrap();
    let rest = |d_mm: f64| {
        let scene = format!(
            "# rest\n[sim]\nduration = 1.0\n[ground]\nfriction = 0.8\n[[body]]\nname = \"box\"\nshape = \"box\"\nsize_mm = [80.0, 20.0, 50.0]\nmass_g = 50.0\nposition_mm = [{d_mm}, 10.0, {d_mm}]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 0.0\ninitial_angle_deg = 0.0\nbody = \"box\"\nbase_mm = [0.0, 10.0, 0.0]\naxis = [0.0, 1.0, 0.0]\nbend_normal = [0.0, 0.0, 1.0]\n"
        );
        std::fs::write(tmp.path().join("rest.toml"), scene).unwrap();
        let o = jetflex(
            tmp.path(),
            &["run", "rest.toml", "--no-render", "--out", "o"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let trace = std::fs::read_to_string(tmp.path().join("o/trace.csv")).unwrap();
        let mut lines = trace.lines();
        let col = lines
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "box_y_mm")
            .unwrap();
        let ys: Vec<f64> = lines
            .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
            .collect();
        ys[ys.len() / 2..].iter().sum::<f64>() / (ys.len() - ys.len() / 2) as f64
    };
    let (near, far) = (rest(0.0), rest(9_900.0));
    eprintln!("box rests at y = {near:.6} mm at the origin, {far:.6} mm 9.9 m away");
    assert!((near - far).abs() < 3e-4, "{near} vs {far} mm");
}
