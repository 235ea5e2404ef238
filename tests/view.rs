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

/// The window is composited by copies (src/view/shell.rs): the view's pixels sit in the window
/// 1:1, the panel is painted by egui beside them, and egui paints on input and otherwise at most
/// ten times a second however often the view changes; between its paintings a new view is
/// copied in by a pass that lays no UI out.
#[test]
fn the_window_holds_the_view_pixel_for_pixel_and_paints_the_panel_at_its_own_rate() {
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let o = jetflex(
        tmp.path(),
        Some(&x.display),
        &[
            "view",
            scene.to_str().unwrap(),
            "--until",
            "3",
            "--screenshot",
            "v.png",
            "--window-screenshot",
            "w.png",
        ],
    );
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    let view = image::open(tmp.path().join("v.png")).unwrap().to_rgba8();
    let window = image::open(tmp.path().join("w.png")).unwrap().to_rgba8();
    assert!(
        window.width() > view.width() + 300,
        "the panel beside the view"
    );
    // The view's place: egui lays it out at the central panel's margin; found by search, so
    // that a margin of another egui version changes nothing here.
    let at = (0..32u32)
        .flat_map(|y| (0..32u32).map(move |x| (x, y)))
        .find(|&(ox, oy)| {
            view.enumerate_pixels()
                .all(|(x, y, p)| window.get_pixel(ox + x, oy + y) == p)
        });
    assert!(at.is_some(), "the view is not in the window 1:1");
    // The panel's text is there: dark pixels right of the view.
    let panel_ink = window
        .enumerate_pixels()
        .filter(|(x, _, p)| *x > view.width() + 40 && p.0[0] < 80)
        .count();
    assert!(panel_ink > 400, "{panel_ink} dark panel pixels");
    // "… egui painted the window in P of N passes (R a second)".
    let counts = out
        .split("egui painted the window in ")
        .nth(1)
        .unwrap_or_else(|| panic!("{out}"));
    let num = |s: &str| s.trim().parse::<f64>().unwrap();
    let painted = num(counts.split(" of ").next().unwrap());
    let per_s = num(counts
        .split('(')
        .nth(1)
        .unwrap()
        .split(" a second")
        .next()
        .unwrap());
    let passes = num(counts
        .split(" of ")
        .nth(1)
        .unwrap()
        .split(" passes")
        .next()
        .unwrap());
    // Ten a second and the passes with input (the window's first, its focus): never one per
    // view, whatever the view's rate.
    assert!(per_s <= 12.0, "egui painted {per_s} times a second: {out}");
    assert!(painted >= 5.0 && passes > painted, "{out}");
    // "…, V passes brought the view alone": a new view between the panel's paintings is
    // copied in without egui laying the UI out.
    let alone = num(counts
        .split("), ")
        .nth(1)
        .unwrap()
        .split(" passes brought")
        .next()
        .unwrap());
    assert!(
        alone >= 10.0 && alone + painted <= passes,
        "{alone} view-only passes: {out}"
    );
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

#[test]
fn a_recording_with_export_gltf_writes_its_frames_as_a_glb_beside_the_video() {
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let s = scene.to_str().unwrap();
    let d = Some(x.display.as_str());
    ok(&jetflex(
        tmp.path(),
        d,
        &[
            "view", s, "--until", "1", "--record", "rec.gif", "--export", "gltf",
        ],
    ));
    let gif = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(tmp.path().join("rec.gif")).unwrap())
        .unwrap()
        .into_iter()
        .count();
    let bytes = std::fs::read(tmp.path().join("rec.glb")).unwrap();
    assert!(jetflex::render::gltf::is_ours(&bytes));
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = g.blob.clone().unwrap();
    let anim = g.document.animations().next().expect("an animation");
    let times: Vec<f32> = anim
        .channels()
        .next()
        .unwrap()
        .reader(|_| Some(&blob[..]))
        .read_inputs()
        .unwrap()
        .collect();
    // One sample per recorded frame, over the recording's second.
    assert_eq!(times.len(), gif, "{times:?}");
    assert!((times.last().unwrap() - 1.0).abs() < 0.06, "{times:?}");
    // A .glb jetflex did not write is refused before the window opens, and left alone.
    std::fs::write(tmp.path().join("mine.glb"), b"my model").unwrap();
    let o = jetflex(
        tmp.path(),
        d,
        &[
            "view", s, "--until", "1", "--record", "mine.gif", "--export", "gltf",
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read(tmp.path().join("mine.glb")).unwrap(),
        b"my model"
    );
    assert!(!tmp.path().join("mine.gif").exists());
}

/// `view SCENE --until UNTIL --script S --trace view.csv` in `dir` (the scene given relative
/// to the repository, or inside `dir`), the script's text written to `dir/script.txt`; the
/// session's stderr and its trace.
fn scripted(
    x: &Xvfb,
    dir: &Path,
    scene: &Path,
    until: &str,
    script: &str,
    extra: &[&str],
) -> (String, String) {
    std::fs::write(dir.join("script.txt"), script).unwrap();
    let s = scene.to_str().unwrap();
    let mut args = vec![
        "view",
        s,
        "--until",
        until,
        "--script",
        "script.txt",
        "--trace",
        "view.csv",
    ];
    args.extend(extra);
    let err = ok(&jetflex(dir, Some(&x.display), &args));
    let trace = std::fs::read_to_string(dir.join("view.csv")).unwrap();
    (err, trace)
}

/// `run SCENE --duration T --no-render --out DIR`'s trace.csv.
fn run_trace(dir: &Path, scene: &Path, duration: &str, out: &str) -> String {
    ok(&jetflex(
        dir,
        None,
        &[
            "run",
            scene.to_str().unwrap(),
            "--duration",
            duration,
            "--no-render",
            "--out",
            out,
        ],
    ));
    std::fs::read_to_string(dir.join(out).join("trace.csv")).unwrap()
}

/// A trace column by name, and the sample times.
fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

/// The value of column `name` at time `t`.
fn at(csv: &str, name: &str, t: f64) -> f64 {
    let ts = column(csv, "t_s");
    let k = ts
        .iter()
        .position(|&s| (s - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no sample at {t} s"));
    column(csv, name)[k]
}

/// A copy of a bundled scene in `dir` (what the window saves goes beside it).
fn scene_copy(dir: &Path, name: &str) -> PathBuf {
    let to = dir.join(name);
    std::fs::copy(root().join("scenes").join(name), &to).unwrap();
    to
}

/// The quadruped at 640×480 to t = 2 s with `script`: the session's stderr and trace, and a
/// fresh `run`'s trace to 2 s.
fn quadruped_session(script: &str) -> (String, String, String) {
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/quadruped.toml");
    let (err, view) = scripted(&x, tmp.path(), &scene, "2", script, &["--size", "640x480"]);
    (err, view, run_trace(tmp.path(), &scene, "2", "fresh"))
}

#[test]
fn drag_lifts_the_quadrupeds_chassis_with_a_spring_toward_the_cursor() {
    // Ctrl-drag on the chassis at t = 0.5 s, the cursor 150 px up, let go at 1.5 s. Against a
    // fresh `run`: the chassis rises by a measured distance; with the robot hanging from it,
    // the grabbed point sits g/ω² below the cursor's point (the spring is sized so the whole
    // robot answers at 4 Hz, critically damped: 15.5 mm), the force then the robot's weight.
    let (err, view, fresh) = quadruped_session(
        "0.5 press @chassis ctrl\n0.5 move-by 0 -10\n0.5 move-by 0 -140\n1.5 release\n",
    );
    let rise = at(&view, "chassis_y_mm", 1.5) - at(&fresh, "chassis_y_mm", 1.5);
    let before = at(&view, "chassis_y_mm", 0.5) - at(&fresh, "chassis_y_mm", 0.5);
    assert_eq!(before, 0.0, "nothing pulled before the drag: the same bits");
    let line = err
        .lines()
        .find(|l| l.contains("let go of body `chassis`"))
        .unwrap_or_else(|| panic!("no release in: {err}"));
    let nums: Vec<f64> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter_map(|w| w.parse().ok())
        .collect();
    // its point at (x, y, z) mm, the target at (x, y, z) mm, F N
    let (point_y, target_y, force) = (nums[1], nums[4], nums[6]);
    let omega = 2.0 * std::f64::consts::PI * 4.0;
    let sag = 9.81 / (omega * omega) * 1e3;
    eprintln!(
        "chassis rose {rise:.1} mm; point {point_y:.1} mm, target {target_y:.1} mm, sag {sag:.1} mm, {force:.3} N"
    );
    assert!(rise > 20.0, "the chassis rose {rise:.1} mm");
    assert!(
        (target_y - point_y - sag).abs() < 0.25 * sag,
        "hanging: the point {:.1} mm below the target, g/ω² = {sag:.1} mm",
        target_y - point_y
    );
    // After the release it falls back and walks on: later samples differ from the fresh run.
    assert_ne!(
        at(&view, "chassis_x_mm", 2.0),
        at(&fresh, "chassis_x_mm", 2.0)
    );
}

#[test]
fn spawn_a_20_g_box_that_lands_on_the_conveyor_and_rides_it() {
    // B with the cursor on the tip of the conveyor's second actuator at t = 0.3 s (the
    // payload has moved on) drops a 20 g box (the panel's default mass) 5 mm above the tip;
    // it lands on the tips and is carried along +X, never falling off them.
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_copy(tmp.path(), "conveyor.toml");
    let (err, view) = scripted(
        &x,
        tmp.path(),
        &scene,
        "3",
        "0.3 move @c01\n0.3 key B\n",
        &[],
    );
    assert!(
        err.contains("dropped dropped_box_1 (20 g) at t = 0.300 s"),
        "{err}"
    );
    let t = column(&view, "t_s");
    let y = column(&view, "dropped_box_1_y_mm");
    let x0 = at(&view, "dropped_box_1_x_mm", 0.3);
    let landed = at(&view, "dropped_box_1_x_mm", 0.5);
    let end = at(&view, "dropped_box_1_x_mm", 3.0);
    let lowest = t
        .iter()
        .zip(&y)
        .filter(|(s, _)| **s >= 0.5)
        .map(|(_, y)| *y)
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "dropped box: x {x0:.1} (0.3 s) → {landed:.1} (0.5 s) → {end:.1} mm (3 s), lowest {lowest:.1} mm"
    );
    assert_eq!(
        at(&view, "dropped_box_1_y_mm", 0.3),
        y[0],
        "at rest until it appears"
    );
    assert!(end - landed > 30.0, "carried {:.1} mm", end - landed);
    // The tips stand about 90 mm up: it rides on them.
    assert!(lowest > 80.0, "it fell to {lowest:.1} mm");
}

#[test]
fn rewind_to_1_s_and_resume_equals_a_fresh_run_at_2_s() {
    // At 2 s, backspace shows the state of 1 s; space resumes from it; at 2 s the session's
    // whole trace (every step of every body) equals a fresh `run`'s to the last digit.
    let (err, view, fresh) = quadruped_session("2 key Backspace\n2 key Space\n");
    assert!(err.contains("resumed from t = 1.000 s"), "{err}");
    assert_eq!(view.lines().count(), fresh.lines().count());
    assert!(
        view == fresh,
        "the resumed session's trace differs from a fresh run's"
    );
}

#[test]
fn save_scene_as_writes_a_scene_that_run_reproduces() {
    // A box dropped at 0.3 s, ctrl-S at 0.4 s: the saved scene (beside the scene file, a new
    // name) holds it with its time, and `run` of it gives the session's trace exactly.
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_copy(tmp.path(), "conveyor.toml");
    let (err, view) = scripted(
        &x,
        tmp.path(),
        &scene,
        "1.5",
        "0.3 move @box\n0.3 key B\n0.4 key S ctrl\n",
        &[],
    );
    let saved = tmp.path().join("conveyor_saved_001.toml");
    assert!(err.contains("saved the scene as"), "{err}");
    let text = std::fs::read_to_string(&saved).unwrap();
    assert!(
        text.contains("name = \"dropped_box_1\"") && text.contains("spawn_at_s = 0.3"),
        "{text}"
    );
    let rerun = run_trace(tmp.path(), &saved, "1.5", "rerun");
    assert!(
        rerun == view,
        "run of the saved scene differs from the session"
    );
    // Saved again: a new name, the first one untouched.
    std::fs::remove_file(tmp.path().join("view.csv")).unwrap();
    let (err, _) = scripted(&x, tmp.path(), &scene, "0.1", "0 key S ctrl\n", &[]);
    assert!(err.contains("conveyor_saved_002.toml"), "{err}");
    assert_eq!(std::fs::read_to_string(&saved).unwrap(), text);
}

#[test]
fn a_bad_script_is_one_line_naming_its_line_before_any_window() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.txt"), "0.5 press 1 2\n0.2 release\n").unwrap();
    let s = root().join("scenes/model_d.toml");
    let o = jetflex(
        tmp.path(),
        Some(":9999"),
        &[
            "view",
            s.to_str().unwrap(),
            "--until",
            "1",
            "--script",
            "s.txt",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("s.txt:2") && err.contains("non-decreasing"),
        "{err}"
    );
}

#[test]
fn a_scripted_run_that_blows_up_exits_with_the_blow_up_not_a_hang() {
    // Model D at 400 L/min runs away in 0.06 s: the scripted view stops there with the
    // simulation's own one-line error and a non-zero exit (it used to hold the window open).
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    let s = root().join("scenes/model_d.toml");
    let o = jetflex(
        tmp.path(),
        Some(&x.display),
        &[
            "view",
            s.to_str().unwrap(),
            "--set",
            "actuator[0].flow_lpm=400",
            "--until",
            "1",
            "--screenshot",
            "v.png",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "{err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_else(|| panic!("no error line in: {err}"));
    assert!(
        line.contains("blew up") && line.contains("sim.dt"),
        "{line}"
    );
    assert!(
        !tmp.path().join("v.png").exists(),
        "no screenshot of a failed run"
    );
}

#[test]
fn a_script_naming_nothing_stops_the_window_with_its_error() {
    // `@nobody` is found when the event is due: the window closes at once with one line
    // naming the script's event, exit 2, instead of running on to --until.
    let x = Xvfb::start();
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.txt"), "0.1 move @nobody\n").unwrap();
    let s = root().join("scenes/model_d.toml");
    let o = jetflex(
        tmp.path(),
        Some(&x.display),
        &[
            "view",
            s.to_str().unwrap(),
            "--until",
            "30",
            "--script",
            "s.txt",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("at t = 0.1 s") && err.contains("`nobody`"),
        "{err}"
    );
}
