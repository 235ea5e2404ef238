//! `jetflex view` in a real window: an Xvfb server each test starts itself, on a free display
//! number, and stops by its PID. Needs `Xvfb` (scripts/setup installs `xvfb`).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::root;

/// An Xvfb server, killed when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Self {
        // Xvfb picks a free display number itself and writes it to the pipe (-displayfd): tests
        // running side by side never race for one.
        use std::io::BufRead as _;
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1600x1200x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb (install it with scripts/setup: the xvfb package)");
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let n: u32 = line
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("Xvfb wrote {line:?}"));
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
        let t0 = Instant::now();
        while !socket.exists() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "Xvfb :{n} did not start"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        Xvfb {
            child,
            display: format!(":{n}"),
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn jetflex(dir: &Path, display: Option<&str>, args: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_jetflex"));
    c.args(args).current_dir(dir).env_remove("WAYLAND_DISPLAY");
    match display {
        Some(d) => c.env("DISPLAY", d),
        None => c.env_remove("DISPLAY"),
    };
    c.output().expect("the jetflex binary")
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    err
}

/// `view --until T --screenshot` against `snapshot --at T`: `jetflex compare` exits 0.
fn view_equals_snapshot(scene: &str, at: &str) {
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join(scene);
    let s = scene.to_str().unwrap();
    ok(&jetflex(
        tmp.path(),
        Some(&x.display),
        &["view", s, "--until", at, "--screenshot", "v.png"],
    ));
    ok(&jetflex(
        tmp.path(),
        None,
        &["snapshot", s, "--at", at, "--out", "s.png"],
    ));
    let c = jetflex(tmp.path(), None, &["compare", "s.png", "v.png"]);
    ok(&c);
    let out = String::from_utf8_lossy(&c.stdout).to_string();
    assert!(out.contains("ok"), "{out}");
    let (a, b) = (
        image::open(tmp.path().join("s.png")).unwrap(),
        image::open(tmp.path().join("v.png")).unwrap(),
    );
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
}

#[test]
fn the_views_screenshot_of_model_d_is_the_snapshot() {
    view_equals_snapshot("scenes/model_d.toml", "1.0");
}

#[test]
fn the_views_screenshot_of_the_quadruped_is_the_snapshot() {
    view_equals_snapshot("scenes/quadruped.toml", "1.0");
}

#[test]
fn the_view_draws_terrain_as_the_snapshot_does() {
    // A tilted ground (the conveyor on its incline), then stairs and the three obstacle shapes.
    view_equals_snapshot("scenes/conveyor_incline.toml", "0.3");
    view_equals_snapshot("tests/data/terrain/obstacles.toml", "0.3");
    view_equals_snapshot("tests/data/terrain/stairs.toml", "0.3");
}

#[test]
fn no_display_is_one_line_and_exit_1() {
    let tmp = tempfile::tempdir().unwrap();
    let s = root().join("scenes/model_d.toml");
    let o = jetflex(tmp.path(), None, &["view", s.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no display")
            && err.contains("jetflex run")
            && err.contains("jetflex snapshot"),
        "{err}"
    );
}

#[test]
fn a_bad_edit_shows_its_error_and_the_run_goes_on_until_the_fix_reloads_it() {
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(root().join("scenes/model_d.toml")).unwrap();
    let path = tmp.path().join("model_d.toml");
    std::fs::write(&path, &good).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(["view", "model_d.toml", "--until", "3"])
        .current_dir(tmp.path())
        .env("DISPLAY", &x.display)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    // An editor's save of a bad value, then of the fix: a new file renamed over the scene.
    let save = |text: &str| {
        std::fs::write(tmp.path().join("edit.tmp"), text).unwrap();
        std::fs::rename(tmp.path().join("edit.tmp"), &path).unwrap();
    };
    save(&good.replace("flow_lpm = 60.0", "flow_lpm = -1.0"));
    std::thread::sleep(Duration::from_millis(1000));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the view must keep running"
    );
    save(&good.replace("flow_lpm = 60.0", "flow_lpm = 30.0"));
    let o = child.wait_with_output().unwrap();
    let err = ok(&o);
    let n = good
        .lines()
        .position(|l| l.starts_with("flow_lpm"))
        .unwrap()
        + 1;
    let bad = err
        .lines()
        .find(|l| l.contains("reload failed"))
        .unwrap_or_else(|| panic!("no reload error in: {err}"));
    assert!(
        bad.contains(&format!("model_d.toml:{n}:1"))
            && bad.contains("flow_lpm")
            && bad.contains("last good scene"),
        "{bad}"
    );
    let reloaded = err
        .find("reloaded")
        .unwrap_or_else(|| panic!("no reload in: {err}"));
    assert!(reloaded > err.find("reload failed").unwrap(), "{err}");
    // Restarted by the fix, then run to t = 3 s.
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(out.contains("3.00 s simulated"), "{out}");
}

#[test]
fn a_scripted_recording_is_the_run_as_mp4_or_gif_and_never_replaces_a_foreign_file() {
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let s = scene.to_str().unwrap();
    let d = Some(x.display.as_str());
    ok(&jetflex(
        tmp.path(),
        d,
        &["view", s, "--until", "1", "--record", "rec.mp4"],
    ));
    ok(&jetflex(
        tmp.path(),
        d,
        &["view", s, "--until", "1", "--record", "rec.gif"],
    ));
    ok(&jetflex(
        tmp.path(),
        None,
        &["snapshot", s, "--at", "1", "--out", "s.png"],
    ));
    let mp4 = crate::video::read_mp4(&tmp.path().join("rec.mp4"));
    // 1 s at the scene's 20 fps, captured after each step from the start.
    assert!(
        (20..=21).contains(&mp4.frames.len()),
        "{} frames",
        mp4.frames.len()
    );
    let last = image::open(tmp.path().join("s.png")).unwrap().to_rgba8();
    let db = crate::video::psnr(&last, mp4.frames.last().unwrap());
    assert!(
        db >= crate::video::MIN_PSNR_DB,
        "last frame against the snapshot: {db:.1} dB"
    );
    let gif = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(tmp.path().join("rec.gif")).unwrap())
        .unwrap()
        .into_iter()
        .count();
    assert_eq!(gif, mp4.frames.len());
    // Recorded again over its own files: allowed.
    ok(&jetflex(
        tmp.path(),
        d,
        &["view", s, "--until", "0.2", "--record", "rec.mp4"],
    ));
    // A file jetflex did not write, a name that is no video, no --until: refused before any
    // window opens, nothing touched.
    std::fs::write(tmp.path().join("mine.mp4"), b"my holiday").unwrap();
    for (args, says) in [
        (
            vec!["--until", "1", "--record", "mine.mp4"],
            "not a video jetflex wrote",
        ),
        (vec!["--until", "1", "--record", "rec.avi"], ".gif or .mp4"),
        (vec!["--record", "new.mp4"], "--until"),
    ] {
        let mut all = vec!["view", s];
        all.extend(args);
        let o = jetflex(tmp.path(), d, &all);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{all:?}: {err}");
        assert!(err.contains(says), "{all:?}: {err}");
    }
    assert_eq!(
        std::fs::read(tmp.path().join("mine.mp4")).unwrap(),
        b"my holiday"
    );
    assert!(!tmp.path().join("rec.avi").exists() && !tmp.path().join("new.mp4").exists());
}
