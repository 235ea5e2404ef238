//! Contract: a sharded sweep is the unsharded sweep, split. Through the real binary: N shards
//! (N = 1, 3, 7) merge into a `sweep.csv` and figure byte-identical to the unsharded sweep's; a
//! shard killed mid-way and rerun with `--resume` ends with every case exactly once; a missing
//! or repeated case fails the merge naming the case and the shard; `--shard auto` follows the
//! Slurm array variables and refuses without them; a `--vary` sweep shards the same way.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use crate::cli::{error_line, stderr};
use crate::common::root;

fn scene(name: &str) -> String {
    root()
        .join("scenes")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

fn jetflex_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_jetflex"));
    c.args(args).current_dir(dir);
    for v in crate::sweep_vars() {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// Owned arguments.
fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", stderr(o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The rod sweep of Models A and D over 20–80 L/min in 5s: 26 cases.
fn rod_args(out: &str) -> Vec<String> {
    strings(&[
        &scene("model_a.toml"),
        &scene("model_d.toml"),
        "--flow",
        "20:80:5",
        "--out",
        out,
    ])
}

fn sweep(dir: &Path, mut args: Vec<String>, extra: &[&str]) -> Output {
    args.insert(0, "sweep".into());
    args.extend(extra.iter().map(|s| s.to_string()));
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    jetflex_env(dir, &a, &[])
}

fn read(p: impl AsRef<Path>) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

#[test]
fn shards_merge_into_the_unsharded_sweep_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    ok(&sweep(tmp.path(), rod_args("full"), &[]));
    for n in [1, 3, 7] {
        let out = format!("n{n}");
        let mut owned = 0;
        for k in 1..=n {
            let text = ok(&sweep(
                tmp.path(),
                rod_args(&out),
                &["--shard", &format!("{k}/{n}")],
            ));
            owned += text
                .split_whitespace()
                .nth(2)
                .and_then(|c| c.parse::<usize>().ok())
                .unwrap();
        }
        assert_eq!(owned, 26, "N = {n}: the shards own every case once");
        ok(&jetflex_env(tmp.path(), &["merge", &out], &[]));
        let d = tmp.path();
        assert_eq!(
            read(d.join(&out).join("sweep.csv")),
            read(d.join("full/sweep.csv")),
            "N = {n}"
        );
        assert_eq!(
            read(d.join(&out).join("frequency_vs_flow.svg")),
            read(d.join("full/frequency_vs_flow.svg")),
            "N = {n}"
        );
    }
    // After the merge the directory is jetflex's: an unsharded sweep may replace it.
    ok(&sweep(tmp.path(), rod_args("n3"), &[]));
}

#[test]
fn a_killed_shard_resumes_with_every_case_exactly_once() {
    let tmp = tempfile::tempdir().unwrap();
    // Model A, Rapier N = 4, 8 flows, one thread: a few tenths of a second a case.
    let args = |out: &str| -> Vec<String> {
        strings(&[
            &scene("model_a.toml"),
            "--flow",
            "30:100:10",
            "--engine",
            "rapier",
            "--segments",
            "4",
            "--jobs",
            "1",
            "--out",
            out,
        ])
    };
    ok(&sweep(tmp.path(), args("full"), &[]));
    let mut a = args("sharded");
    a.splice(0..0, ["sweep".to_string()]);
    a.extend(["--shard".to_string(), "1/1".to_string()]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(&a)
        .current_dir(tmp.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let file = tmp.path().join("sharded/shards/1-of-1.csv");
    let done = || {
        std::fs::read_to_string(&file)
            .map(|t| t.lines().count().saturating_sub(2))
            .unwrap_or(0)
    };
    let t0 = Instant::now();
    while done() < 2 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = done();
    assert!(
        (2..8).contains(&before),
        "killed mid-way: {before} of 8 cases done"
    );
    let text = ok(&sweep(
        tmp.path(),
        args("sharded"),
        &["--shard", "1/1", "--resume"],
    ));
    assert!(
        text.contains(&format!("({before} already done, {} run)", 8 - before)),
        "{text}"
    );
    ok(&jetflex_env(tmp.path(), &["merge", "sharded"], &[]));
    assert_eq!(
        read(tmp.path().join("sharded/sweep.csv")),
        read(tmp.path().join("full/sweep.csv"))
    );
}

#[test]
fn merge_names_missing_and_repeated_cases() {
    let tmp = tempfile::tempdir().unwrap();
    for k in 1..=3 {
        ok(&sweep(
            tmp.path(),
            rod_args("s"),
            &["--shard", &format!("{k}/3")],
        ));
    }
    std::fs::rename(
        tmp.path().join("s/shards/2-of-3.csv"),
        tmp.path().join("two.csv"),
    )
    .unwrap();
    let o = jetflex_env(tmp.path(), &["merge", "s"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = error_line(&o);
    for s in [
        "9 of 26 cases missing",
        "case 1 (model_a rod N=1 25 L/min) of shard 2/3",
        "--resume",
    ] {
        assert!(line.contains(s), "`{s}` in {line}");
    }
    assert!(!tmp.path().join("s/sweep.csv").exists());
    // Shards of another N in the same directory repeat cases.
    std::fs::rename(
        tmp.path().join("two.csv"),
        tmp.path().join("s/shards/2-of-3.csv"),
    )
    .unwrap();
    ok(&sweep(tmp.path(), rod_args("s"), &["--shard", "1/2"]));
    let o = jetflex_env(tmp.path(), &["merge", "s"], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = error_line(&o);
    assert!(
        line.contains("is in both") && line.contains("1-of-2.csv"),
        "{line}"
    );
    // A shard of another sweep is refused on --resume.
    let mut other = rod_args("s");
    other[3] = "20:80:10".into();
    let o = sweep(tmp.path(), other, &["--shard", "1/3", "--resume"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        error_line(&o).contains("another sweep"),
        "{}",
        error_line(&o)
    );
}

#[test]
fn shard_auto_follows_the_slurm_array_variables() {
    let tmp = tempfile::tempdir().unwrap();
    // --array=4-10:3 → tasks 4, 7, 10: task 7 is shard 2 of 3.
    let vars = [
        ("SLURM_ARRAY_TASK_ID", "7"),
        ("SLURM_ARRAY_TASK_MIN", "4"),
        ("SLURM_ARRAY_TASK_STEP", "3"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    let mut a: Vec<String> = vec!["sweep".into()];
    a.extend(rod_args("s"));
    a.extend(["--shard".to_string(), "auto".to_string()]);
    let args: Vec<&str> = a.iter().map(String::as_str).collect();
    let text = ok(&jetflex_env(tmp.path(), &args, &vars));
    assert!(text.starts_with("shard 2/3: 9 cases"), "{text}");
    assert!(tmp.path().join("s/shards/2-of-3.csv").exists());
    let o = jetflex_env(tmp.path(), &args, &[]);
    assert_eq!(o.status.code(), Some(2));
    let line = error_line(&o);
    assert!(
        line.contains("SLURM_ARRAY_TASK_ID") && line.contains("--shard K/N"),
        "{line}"
    );
}

#[test]
fn a_vary_sweep_shards_and_merges_too() {
    let tmp = tempfile::tempdir().unwrap();
    let args = |out: &str| -> Vec<String> {
        strings(&[
            &scene("walker4.toml"),
            "--set",
            "sim.duration=0.3",
            "--vary",
            "ground.friction=0.4:0.8:0.4",
            "--vary",
            "body[0].mass_g=60:80:20",
            "--out",
            out,
        ])
    };
    ok(&sweep(tmp.path(), args("full"), &[]));
    for k in 1..=3 {
        ok(&sweep(
            tmp.path(),
            args("s"),
            &["--shard", &format!("{k}/3")],
        ));
    }
    ok(&jetflex_env(tmp.path(), &["merge", "s"], &[]));
    assert_eq!(
        read(tmp.path().join("s/sweep.csv")),
        read(tmp.path().join("full/sweep.csv"))
    );
    assert!(tmp.path().join("s/gait_map.png").exists());
}

#[test]
fn shards_started_at_once_into_a_new_directory_all_run() {
    // As a Slurm array starts them: every shard creates the directory, its marker and the case
    // list at the same moment; none may take another's files for a user's.
    for round in 0..20 {
        let tmp = tempfile::tempdir().unwrap();
        let outs: Vec<Output> = std::thread::scope(|s| {
            let handles: Vec<_> = (1..=4)
                .map(|k| {
                    let dir = tmp.path();
                    s.spawn(move || sweep(dir, rod_args("s"), &["--shard", &format!("{k}/4")]))
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for o in &outs {
            assert!(o.status.success(), "round {round}: {}", stderr(o));
        }
        ok(&jetflex_env(tmp.path(), &["merge", "s"], &[]));
    }
}
