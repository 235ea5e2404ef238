//! Contract: the real `jetflex` binary — a good run writes summary.json, trace.csv, PNG frames
//! and a GIF that decodes with the expected frame count, size and delays; bad input to `run`,
//! `check`, `sweep`, `plot`, `render` and `design` exits 2 with a one-line error naming the file,
//! the field and the line (every rig and render field error as `file:line:col:`, pointing at the
//! field's key), and writes no output directory; an unwritable output exits 1 with one line.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::root;

pub(crate) fn jetflex(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Number of files and directories directly in `dir`.
pub(crate) fn entries(dir: &Path) -> usize {
    std::fs::read_dir(dir).unwrap().count()
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The error line (the driver may print its own noise on stderr before it).
pub(crate) fn error_line(o: &Output) -> String {
    stderr(o)
        .lines()
        .rfind(|l| l.starts_with("error: "))
        .unwrap_or_default()
        .to_string()
}

#[test]
fn run_writes_all_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let out = tmp.path().join("run");
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            scene.to_str().unwrap(),
            "--duration",
            "1.2",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("model_d"), "{stdout}");

    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scene"], "model_d");
    assert_eq!(summary["engine"], "rapier");
    let a = &summary["actuators"][0];
    assert_eq!(a["segments"], 8);
    assert_eq!(a["flow_lpm"], 60.0);
    assert!(a["frequency_hz"].as_f64().unwrap() > 1.0);
    assert!(a["amplitude_deg"].as_f64().unwrap() > 1.0);
    // 1.2 s leaves 0.6 s after the transient: too short to tell (null, not a guess).
    assert!(a["sustained"].is_null(), "{a}");

    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,model_d_theta_deg,model_d_s,model_d_tip_x_mm,model_d_tip_y_mm,model_d_tip_z_mm"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(
        rows.len(),
        1201,
        "one row per 1 ms step (the scene's dt), t = 0 included"
    );
    assert!((rows[0][1] - 57.2958).abs() < 1e-3, "starts at 1 rad");
    assert!(rows.iter().all(|r| r[2] == 1.0 || r[2] == -1.0));

    // 20 fps over 1.2 s: frames at t = 0, 0.05, …, 1.2.
    let frames: Vec<_> = std::fs::read_dir(out.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(frames.len(), 25);
    let first = image::open(out.join("frames/frame_00000.png"))
        .unwrap()
        .to_rgba8();
    assert_eq!(first.dimensions(), (360, 270));
    assert!(out.join("frames/frame_00024.png").exists());

    let file = std::fs::File::open(out.join("model_d.gif")).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(file).unwrap();
    assert_eq!((dec.width(), dec.height()), (360, 270));
    let mut n = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(f.delay, 5, "20 fps = 5 cs per frame");
        n += 1;
    }
    assert_eq!(n, 25);
    assert_eq!(dec.repeat(), gif::Repeat::Infinite);
    // Nothing but the output directory was created.
    assert_eq!(entries(tmp.path()), 1);
}

#[test]
fn check_accepts_every_bundled_scene() {
    for m in ["a", "b", "c", "d"] {
        let p = root().join(format!("scenes/model_{m}.toml"));
        let o = jetflex(&root(), &["check", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
}

fn bad_scene(body: &str, args: &[&str]) -> (Output, tempfile::TempDir) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("bad.toml"), body).unwrap();
    let mut all = vec!["run", "bad.toml"];
    all.extend_from_slice(args);
    let o = jetflex(tmp.path(), &all);
    (o, tmp)
}

fn assert_bad(body: &str, args: &[&str], must_contain: &[&str]) {
    let (o, tmp) = bad_scene(body, args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let line = error_line(&o);
    for s in must_contain {
        assert!(line.contains(s), "`{s}` missing in: {line}");
    }
    assert_eq!(
        stderr(&o)
            .lines()
            .filter(|l| l.starts_with("error"))
            .count(),
        1,
        "one error line: {}",
        stderr(&o)
    );
    assert!(
        !tmp.path().join("out").exists(),
        "no output directory after bad input"
    );
    let left: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("bad.toml")],
        "nothing written"
    );
}

const GOOD: &str = "# test\n[sim]\nduration = 0.1\n\n[[actuator]]\npreset = \"D\"\nflow_lpm = 60\n";

#[test]
fn unknown_field_names_file_field_and_line() {
    assert_bad(
        &format!("{GOOD}stifness = 0.01\n"),
        &[],
        &["bad.toml:8:", "stifness"],
    );
}

#[test]
fn negative_stiffness_names_file_field_and_line() {
    assert_bad(
        &format!("{GOOD}stiffness = -0.01\n"),
        &[],
        &["bad.toml:8:1", "actuator[0].stiffness", "positive"],
    );
}

#[test]
fn unknown_overlay_names_file_line_field_and_the_names() {
    assert_bad(
        &format!("{GOOD}[render]\noverlays = [\"contacts\", \"forces\"]\n"),
        &[],
        &[
            "bad.toml:9:25",
            "field `render.overlays[1]`",
            "`forces`",
            "\"contacts\", \"thrust\", \"joints\", \"com\", \"support\"",
        ],
    );
    // The same through --set, which takes the array as TOML.
    assert_bad(
        GOOD,
        &["--set", "render.overlays=[\"com\", \"forces\"]"],
        &["render.overlays[1]", "`forces`", "\"support\""],
    );
}

#[test]
fn zero_segments_names_file_field_and_line() {
    assert_bad(
        &format!("{GOOD}segments = 0\n"),
        &[],
        &["bad.toml:8:1", "actuator[0].segments", "at least one"],
    );
    assert_bad(GOOD, &["--segments", "0"], &["--segments"]);
}

#[test]
fn unparseable_toml_names_file_and_line() {
    assert_bad("[sim\ndt = 0.001\n", &[], &["bad.toml:1:"]);
    // A wrong type names the field and its line:column (not a duplicate key: GOOD has no
    // flow_lpm of its own in this table).
    let good_without_flow = GOOD.replace("flow_lpm = 60\n", "");
    assert_bad(
        &format!("{good_without_flow}flow_lpm = \"lots\"\n"),
        &[],
        &[
            "bad.toml:7:12:",
            "field `actuator[0].flow_lpm`",
            "invalid type",
            "expected f64",
        ],
    );
}

#[test]
fn missing_file_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(tmp.path(), &["run", "nope.toml"]);
    assert_eq!(o.status.code(), Some(2));
    let line = error_line(&o);
    assert!(
        line.contains("nope.toml") && line.contains("cannot read scene"),
        "{line}"
    );
    assert_eq!(entries(tmp.path()), 0);
}

#[test]
fn no_render_needs_no_adapter_and_writes_no_images() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), GOOD).unwrap();
    let o = jetflex(tmp.path(), &["run", "s.toml", "--no-render"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = tmp.path().join("out/s");
    assert!(out.join("summary.json").exists() && out.join("trace.csv").exists());
    assert!(!out.join("frames").exists() && !out.join("s.gif").exists());
}

#[test]
fn a_simulation_that_blows_up_exits_1_and_writes_nothing() {
    // 900 L/min through a 0.1 mm² channel: a thrust no actuator survives.
    let (o, tmp) = bad_scene(
        "# blow-up\n[sim]\nduration = 1\n[[actuator]]\npreset = \"A\"\nflow_lpm = 900\nchannel_area = 1e-7\n",
        &[],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = error_line(&o);
    assert!(
        line.contains("bad.toml") && line.contains("blew up") && line.contains("sim.dt"),
        "{line}"
    );
    assert_eq!(entries(tmp.path()), 1, "only the scene file remains");
}

#[test]
fn no_graphics_adapter_is_a_clear_error_naming_the_setup_script() {
    // Ask wgpu for a backend this Linux machine cannot have.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), GOOD).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(["run", "s.toml"])
        .env("WGPU_BACKEND", "dx12")
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let line = error_line(&o);
    assert!(
        line.contains("no graphics adapter") && line.contains("scripts/setup"),
        "{line}"
    );
    assert_eq!(entries(tmp.path()), 1, "no output directory");
}

#[test]
fn sweep_writes_csv_and_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let scenes: Vec<String> = ["model_c", "model_d"]
        .iter()
        .map(|m| {
            root()
                .join(format!("scenes/{m}.toml"))
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    std::fs::write(
        tmp.path().join("m.csv"),
        "scene,flow_lpm,frequency_hz\nmodel_c,30,3.0\nmodel_d,60,2.3\n",
    )
    .unwrap();
    let mut args = vec!["sweep"];
    args.extend(scenes.iter().map(String::as_str));
    args.extend([
        "--flow",
        "20:60:20",
        "--engine",
        "both",
        "--segments",
        "2",
        "--measured",
        "m.csv",
        "--out",
        "sw",
    ]);
    let o = jetflex(tmp.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(tmp.path().join("sw/sweep.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "scene,actuator,engine,segments,flow_lpm,frequency_hz,amplitude_deg,sustained,envelope"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows.len(),
        2 * 2 * 3,
        "2 scenes × (rod + rapier N=2) × 3 flows"
    );
    for r in &rows {
        assert!(r[0] == "model_c" || r[0] == "model_d");
        assert!(r[2] == "rod" || r[2] == "rapier");
        assert!(r[4].parse::<f64>().is_ok() && r[6].parse::<f64>().is_ok());
        assert!(r[7] == "true" || r[7] == "false");
        if r[7] == "true" {
            assert!(r[5].parse::<f64>().unwrap() > 0.5);
        }
    }
    assert!(
        rows.iter()
            .any(|r| r[0] == "model_c" && r[2] == "rod" && r[4] == "40" && r[7] == "false"),
        "stall band at 40 L/min"
    );
    // The envelope column: Model C was measured at 20 and 60 L/min, Model D at 30 and 60, and
    // both stop at 40 (the paper's 40–50 L/min band). Model D at 20 L/min is below its table
    // and does not sustain there (the jet's work per cycle, 4·F·l·Ψ, falls short of the
    // damper's, on either engine): not "extrapolated" but "no-sustain".
    for r in &rows {
        let want = match (r[0], r[4]) {
            (_, "40") => "stall",
            ("model_d", "20") => {
                assert_eq!(r[7], "false", "{r:?}");
                "no-sustain"
            }
            _ => "inside",
        };
        assert_eq!(r[8], want, "{r:?}");
    }
    let png = image::open(tmp.path().join("sw/frequency_vs_flow.png")).unwrap();
    assert!(png.width() >= 800);
    let svg = std::fs::read_to_string(tmp.path().join("sw/frequency_vs_flow.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Flow (L/min)"));
}

#[test]
fn plot_writes_the_paper_figures_for_a_run() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            scene.to_str().unwrap(),
            "--engine",
            "rod",
            "--no-render",
            "--duration",
            "4",
            "--out",
            "r",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = jetflex(tmp.path(), &["plot", "r"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for stem in ["waveform", "hysteresis", "zero_crossings"] {
        let img = image::open(tmp.path().join(format!("r/{stem}.png")))
            .unwrap()
            .to_rgb8();
        // Not blank: plenty of non-white pixels (axes, text, curves).
        let inked = img
            .pixels()
            .filter(|p| p.0.iter().any(|&c| c < 200))
            .count();
        assert!(inked > 5_000, "{stem}: {inked} inked pixels");
        assert!(
            std::fs::read_to_string(tmp.path().join(format!("r/{stem}.svg")))
                .unwrap()
                .contains("<svg")
        );
    }
}

#[test]
fn design_prints_and_writes_a_runnable_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "design",
            "--target-hz",
            "3.0",
            "--flow",
            "60",
            "--out",
            "d.toml",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("length l") && out.contains("stiffness k"),
        "{out}"
    );
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            "d.toml",
            "--engine",
            "rod",
            "--no-render",
            "--out",
            "dr",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("dr/summary.json")).unwrap())
            .unwrap();
    let f = s["actuators"][0]["frequency_hz"].as_f64().unwrap();
    assert!((f - 3.0).abs() < 0.03, "designed scene runs at {f} Hz");
}

/// Runs `args` in an empty temp dir; asserts exit 2, one `error:` line containing `needles`,
/// and that nothing was written.
fn assert_arg_error(args: &[&str], files: &[(&str, &str)], needles: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    for (name, body) in files {
        std::fs::write(tmp.path().join(name), body).unwrap();
    }
    let o = jetflex(tmp.path(), args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    for n in needles {
        assert!(lines[0].contains(n), "`{n}` missing in {}", lines[0]);
    }
    assert_eq!(entries(tmp.path()), files.len(), "{args:?} wrote something");
}

#[test]
fn sweep_bad_input_is_one_line_and_writes_nothing() {
    let d = root().join("scenes/model_d.toml");
    let d = d.to_str().unwrap();
    for bad in ["10:5:1", "a:b:c", "10:20:0", "10:20:-2"] {
        assert_arg_error(
            &["sweep", d, "--flow", bad, "--out", "o"],
            &[],
            &["--flow", bad],
        );
    }
    assert_arg_error(
        &[
            "sweep", d, "--flow", "10:20:5", "--engine", "mujoco", "--out", "o",
        ],
        &[],
        &["--engine", "mujoco"],
    );
    assert_arg_error(
        &[
            "sweep",
            d,
            "--flow",
            "10:20:5",
            "--measured",
            "m.csv",
            "--out",
            "o",
        ],
        &[("m.csv", "scene,flow_lpm\nmodel_d,30\n")],
        &["m.csv:1:1", "frequency_hz"],
    );
    assert_arg_error(
        &[
            "sweep",
            d,
            "--flow",
            "10:20:5",
            "--measured",
            "m.csv",
            "--out",
            "o",
        ],
        &[(
            "m.csv",
            "scene,flow_lpm,frequency_hz\nmodel_d,30,2.1\nmodel_d,x,2.2\n",
        )],
        &["m.csv:3:1", "flow_lpm", "`x`"],
    );
}

#[test]
fn design_bad_input_is_one_line() {
    for t in ["0", "-2"] {
        assert_arg_error(
            &["design", "--target-hz", t, "--flow", "60"],
            &[],
            &["--target-hz"],
        );
    }
    assert_arg_error(
        &["design", "--target-hz", "40", "--flow", "60"],
        &[],
        &["--target-hz", "outside"],
    );
    assert_arg_error(
        &["design", "--target-hz", "3", "--flow", "45"],
        &[],
        &["--flow", "stop band"],
    );
}

#[test]
fn render_strobe_writes_one_png() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_b.toml");
    let o = jetflex(
        tmp.path(),
        &[
            "render",
            scene.to_str().unwrap(),
            "--strobe",
            "6",
            "--engine",
            "rod",
            "--out",
            "s.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(tmp.path().join("s.png")).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (360, 270));
    // Several poses: actuator-coloured (orange) pixels spread over a wide span of columns.
    let cols: Vec<u32> = (0..img.width())
        .filter(|&x| {
            (0..img.height()).any(|y| {
                let p = img.get_pixel(x, y).0;
                p[0] as i32 - p[2] as i32 > 80
            })
        })
        .collect();
    assert!(cols.len() > 120, "poses span {} columns", cols.len());
    assert_eq!(entries(tmp.path()), 1);
}

#[test]
fn render_bad_input_is_one_line_and_writes_nothing() {
    let d = root().join("scenes/model_d.toml");
    let d = d.to_str().unwrap();
    assert_arg_error(
        &["render", d, "--strobe", "1", "--out", "s.png"],
        &[],
        &["--strobe", "between 2 and 64"],
    );
    // An unwritable output path: a directory that does not exist.
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "render",
            d,
            "--strobe",
            "3",
            "--engine",
            "rod",
            "--out",
            "no/such/dir/s.png",
        ],
    );
    assert!(!o.status.success());
    let line = error_line(&o);
    assert!(line.contains("no/such/dir/s.png"), "{line}");
    assert_eq!(entries(tmp.path()), 0, "no partial file");
    // Zero or huge image sizes, a camera looking along its own up vector.
    for (body, field) in [
        ("[render]\nwidth = 0\n", "render.width"),
        ("[render]\nheight = 100000\n", "render.height"),
        (
            "[render]\ncamera = { position_mm = [0.0, 300.0, 0.0], target_mm = [0.0, 0.0, 0.0], up = [0.0, 1.0, 0.0] }\n",
            "render.camera.up",
        ),
        ("[render]\nmsaa = 2\n", "render.msaa"),
        ("[render]\ntheme = \"sepia\"\n", "render.theme"),
    ] {
        assert_bad(&format!("{GOOD}{body}"), &[], &["bad.toml:", field]);
    }
}

#[test]
fn gif_budget_is_respected() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            scene.to_str().unwrap(),
            "--engine",
            "rod",
            "--duration",
            "2",
            "--max-kib",
            "60",
            "--out",
            "g",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let gif = tmp.path().join("g/model_d.gif");
    assert!(std::fs::metadata(&gif).unwrap().len() <= 60 * 1024);
    let dec = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert!(dec.width() <= 360);
}

#[test]
fn a_rig_s_frames_drawn_during_its_run_are_its_snapshots() {
    // `run` draws each frame while the simulation goes on, its trail from the body's path
    // recorded so far and its camera following the body; `snapshot` simulates up to the time
    // and draws the last frame after. walker4 at 20 fps: frame 40 is t = 2 s, its trail the
    // body's path since t = 0 (trail_s 5; by then it shows beside the body), the camera moved
    // with the body.
    let tmp = tempfile::tempdir().unwrap();
    let w = root().join("scenes/walker4.toml");
    let w = w.to_str().unwrap();
    let run = |out: &str, set: &str| {
        let o = jetflex(
            tmp.path(),
            &["run", w, "--duration", "2.05", "--set", set, "--out", out],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        image::open(tmp.path().join(out).join("frames/frame_00040.png")).unwrap()
    };
    let frame = run("run", "render.trail_s=5");
    let o = jetflex(
        tmp.path(),
        &["snapshot", w, "--at", "2", "--out", "snap.png"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let snap = image::open(tmp.path().join("snap.png")).unwrap();
    assert!(
        frame.as_bytes() == snap.as_bytes(),
        "frame 40 differs from the snapshot"
    );
    // The trail is there to compare: without it, frame 40 differs.
    let bare = run("bare", "render.trail_s=0");
    assert!(
        bare.as_bytes() != frame.as_bytes(),
        "no trail drawn at frame 40"
    );
}

#[test]
fn overlays_reach_the_run_s_frames_and_the_snapshot() {
    // The quadruped at 20 fps: frame 38 is t = 1.9 s, four feet down (the trace's contacts).
    // With contacts and the support polygon on, the run's frame is the snapshot's, and
    // holds pixels of the contacts' magenta and the polygon's green, which the plain frame has
    // none of.
    let tmp = tempfile::tempdir().unwrap();
    let q = root().join("scenes/quadruped.toml");
    let q = q.to_str().unwrap();
    let on = "render.overlays=[\"contacts\", \"support\"]";
    let o = jetflex(
        tmp.path(),
        &["run", q, "--duration", "1.9", "--set", on, "--out", "run"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let frame = image::open(tmp.path().join("run/frames/frame_00038.png"))
        .unwrap()
        .to_rgba8();
    let snap = |out: &str, set: &[&str]| {
        let mut args = vec!["snapshot", q, "--at", "1.9", "--out", out];
        args.extend_from_slice(set);
        let o = jetflex(tmp.path(), &args);
        assert!(o.status.success(), "{}", stderr(&o));
        image::open(tmp.path().join(out)).unwrap().to_rgba8()
    };
    let marked = snap("marked.png", &["--set", on]);
    assert!(frame == marked, "frame 38 differs from the snapshot");
    let plain = snap("plain.png", &[]);
    let count = |img: &image::RgbaImage, c: [u8; 3]| {
        img.pixels()
            .filter(|p| (0..3).all(|i| (i32::from(p[i]) - i32::from(c[i])).abs() <= 3))
            .count()
    };
    for (what, c) in [
        ("contacts", jetflex::physics::colors::CONTACT),
        ("support", jetflex::physics::colors::SUPPORT),
    ] {
        assert!(
            count(&marked, c) > 20,
            "{what}: {} pixels",
            count(&marked, c)
        );
        assert_eq!(count(&plain, c), 0, "{what} in the plain frame");
    }
}

#[test]
fn snapshot_is_the_run_s_frame_at_that_time() {
    let tmp = tempfile::tempdir().unwrap();
    let d = root().join("scenes/model_d.toml");
    let d = d.to_str().unwrap();
    let o = jetflex(tmp.path(), &["run", d, "--duration", "0.3", "--out", "run"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = jetflex(
        tmp.path(),
        &["snapshot", d, "--at", "0.3", "--out", "snap.png"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("error"),
        "no stray error lines (XDG_RUNTIME_DIR): {}",
        stderr(&o)
    );
    // model_d renders at 20 fps: frame 6 is t = 0.3 s.
    let frame = tmp.path().join("run/frames/frame_00006.png");
    let same = jetflex(
        tmp.path(),
        &[
            "compare",
            frame.to_str().unwrap(),
            "snap.png",
            "--tolerance",
            "0",
            "--max-pixels",
            "0",
        ],
    );
    assert_eq!(same.status.code(), Some(0), "{}", stderr(&same));
    // A later time is another pose.
    let o = jetflex(
        tmp.path(),
        &["snapshot", d, "--at", "0.35", "--out", "later.png"],
    );
    assert!(o.status.success());
    let other = jetflex(tmp.path(), &["compare", "snap.png", "later.png"]);
    assert_eq!(other.status.code(), Some(1), "{}", stderr(&other));
    // --set changes what is drawn: another flow, another pose.
    let o = jetflex(
        tmp.path(),
        &[
            "snapshot",
            d,
            "--at",
            "0.3",
            "--out",
            "set.png",
            "--set",
            "actuator[0].flow_lpm=30",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let other = jetflex(tmp.path(), &["compare", "snap.png", "set.png"]);
    assert_eq!(other.status.code(), Some(1), "{}", stderr(&other));
    // A bad time is bad input.
    let o = jetflex(tmp.path(), &["snapshot", d, "--at", "-1", "--out", "x.png"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(error_line(&o).contains("--at"), "{}", error_line(&o));
}

#[test]
fn the_library_example_runs_without_stray_error_lines() {
    // cargo builds examples for `cargo test`; the example sits beside the binary's directory.
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_jetflex"));
    let example = bin.parent().unwrap().join("examples/library");
    let o = Command::new(&example)
        .arg(root().join("scenes/model_d.toml"))
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap_or_else(|e| panic!("{}: {e}", example.display()));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("0 pixels changed, FLIP mean 0"));
    assert!(
        !stderr(&o).contains("error"),
        "stray error lines: {}",
        stderr(&o)
    );
}

const RIG: &str = "[ground]\n[[body]]\nname = \"chassis\"\nsize_mm = [100.0, 20.0, 40.0]\nmass_g = 30.0\nposition_mm = [0.0, 10.0, 0.0]\n";
const ONE: &str = "[[actuator]]\npreset = \"A\"\nflow_lpm = 60\n";
const LEG: &str = "[[actuator]]\nname = \"l\"\npreset = \"A\"\nflow_lpm = 60\nbody = \"chassis\"\n";

/// Asserts `o` failed with exit 2 and exactly one stderr line, `error: FILE:LINE:COL: field
/// `FIELD`: …`, whose LINE:COL points into `src` at the field's key (or, for a missing field,
/// at its table's header).
fn assert_located(o: &Output, file: &str, src: &str, field: &str) {
    assert_eq!(o.status.code(), Some(2), "{field}: {}", stderr(o));
    let err = stderr(o);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    let rest = lines[0]
        .strip_prefix(&format!("error: {file}:"))
        .unwrap_or_else(|| panic!("`error: {file}:` prefix: {}", lines[0]));
    let mut parts = rest.splitn(3, ':');
    let line: usize = parts.next().unwrap().parse().expect("a line number");
    let col: usize = parts.next().unwrap().parse().expect("a column number");
    let message = parts.next().unwrap();
    assert!(
        message.starts_with(&format!(" field `{field}`")),
        "names `{field}`: {}",
        lines[0]
    );
    let text: String = src
        .lines()
        .nth(line - 1)
        .unwrap()
        .chars()
        .skip(col - 1)
        .collect();
    let key = field.rsplit('.').next().unwrap();
    assert!(
        text.starts_with(key) || (message.contains("is missing") && text.starts_with("[[")),
        "{}: line {line} col {col} is `{text}`, not `{key}`",
        lines[0]
    );
}

#[test]
fn every_rig_and_render_error_is_one_line_with_file_line_col() {
    let cases: Vec<(String, &str)> = vec![
        (
            format!(
                "{RIG}{}base_mm = [0.0, 0.0, 20.0]\naxis = [0.0, 0.0, 1.0]\n",
                LEG.replace("chassis", "chasis")
            ),
            "actuator[0].body",
        ),
        (
            format!(
                "{RIG}[[object]]\nname = \"box\"\nsize_mm = [10.0, 10.0, 10.0]\nmass_g = 5.0\nposition_mm = [20.0, 12.0, 0.0]\n{LEG}base_mm = [0.0, 0.0, 20.0]\naxis = [0.0, 0.0, 1.0]\n"
            ),
            "object[0].position_mm",
        ),
        (
            format!(
                "{RIG}{LEG}base_mm = [0.0, -10.0, 0.0]\naxis = [0.0, -1.0, 0.0]\nbend_normal = [0.0, 0.0, 1.0]\n"
            ),
            "actuator[0].base_mm",
        ),
        (
            format!(
                "{RIG}{LEG}base_mm = [0.0, 0.0, 20.0]\naxis = [0.0, 0.0, 1.0]\nfoot_ratchet = -1.0\n"
            ),
            "actuator[0].foot_ratchet",
        ),
        (
            format!(
                "{ONE}[[actuator]]\nname = \"b\"\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 0.0, 5.0]\n"
            ),
            "actuator[1].base_mm",
        ),
        (
            format!(
                "[[body]]\nshape = \"sphere\"\nradius_mm = 5.0\nmass_g = 1.0\nposition_mm = [0.0, 0.0, 0.0]\n{ONE}base_mm = [0.0, 100.0, 0.0]\n"
            ),
            "body[0].shape",
        ),
        (
            format!(
                "[[object]]\nsize_mm = [10.0, 10.0, 10.0]\nposition_mm = [0.0, 0.0, 0.0]\n{ONE}base_mm = [0.0, 100.0, 0.0]\n"
            ),
            "object[0].mass_g",
        ),
        (
            format!(
                "[[object]]\nsize_mm = [10.0, -1.0, 10.0]\nmass_g = 1.0\nposition_mm = [0.0, 0.0, 0.0]\n{ONE}base_mm = [0.0, 100.0, 0.0]\n"
            ),
            "object[0].size_mm",
        ),
        (format!("{ONE}[render]\nwidth = 5\n"), "render.width"),
        (format!("{ONE}[render]\nfps = 0\n"), "render.fps"),
        (format!("{ONE}[render]\nmsaa = 2\n"), "render.msaa"),
        (format!("{ONE}[render]\ntheme = \"blue\"\n"), "render.theme"),
        (format!("{ONE}[render]\ntrail_s = -1.0\n"), "render.trail_s"),
        (
            format!("{ONE}[render]\noverlay_mm_per_newton = 0.0\n"),
            "render.overlay_mm_per_newton",
        ),
        (
            format!("{ONE}[render]\ncamera = {{ preset = \"fisheye\" }}\n"),
            "render.camera.preset",
        ),
        (
            format!("{ONE}[render]\ncamera = {{ preset = \"top\", projection = \"fish\" }}\n"),
            "render.camera.projection",
        ),
        (
            format!(
                "{ONE}[render]\ncamera = {{ position_mm = [0.0, 0.0, 0.0], target_mm = [0.0, 0.0, 0.0] }}\n"
            ),
            "render.camera.position_mm",
        ),
    ];
    let tmp = tempfile::tempdir().unwrap();
    for (src, field) in &cases {
        std::fs::write(tmp.path().join("bad.toml"), src).unwrap();
        // `check` validates only; `run` must refuse the same way, before any work.
        assert_located(
            &jetflex(tmp.path(), &["check", "bad.toml"]),
            "bad.toml",
            src,
            field,
        );
        let o = jetflex(tmp.path(), &["run", "bad.toml", "--no-render"]);
        assert_eq!(o.status.code(), Some(2), "run, {field}: {}", stderr(&o));
        let err = stderr(&o);
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "run, {field}: {err}");
        assert!(
            lines[0].contains("bad.toml:") && lines[0].contains(&format!("field `{field}`")),
            "run: {}",
            lines[0]
        );
        assert_eq!(entries(tmp.path()), 1, "{field}: nothing written");
    }
}

#[test]
fn check_sweep_and_plot_on_bad_input_exit_2_with_one_line() {
    let bad = "[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nstiffness = -0.01\n";
    // check: a missing file, a bad field, a bad --set.
    assert_arg_error(
        &["check", "missing.toml"],
        &[],
        &["missing.toml", "check the path"],
    );
    assert_arg_error(
        &["check", "bad.toml"],
        &[("bad.toml", bad)],
        &["bad.toml:4:1", "actuator[0].stiffness"],
    );
    assert_arg_error(
        &["check", "s.toml", "--set", "actuator[0].stifness=1"],
        &[("s.toml", "[[actuator]]\npreset = \"A\"\nflow_lpm = 60\n")],
        &["actuator[0].stifness"],
    );
    // sweep: a bad scene (flow and vary sweeps) and a bad --vary field.
    assert_arg_error(
        &["sweep", "bad.toml", "--flow", "50:60:10", "--out", "o"],
        &[("bad.toml", bad)],
        &["bad.toml:4:1", "actuator[0].stiffness"],
    );
    assert_arg_error(
        &[
            "sweep",
            "bad.toml",
            "--vary",
            "actuator[0].flow_lpm=50:60:10",
            "--out",
            "o",
        ],
        &[("bad.toml", bad)],
        &["bad.toml:4:1", "actuator[0].stiffness"],
    );
    let walker = root().join("scenes/walker4.toml");
    assert_arg_error(
        &[
            "sweep",
            walker.to_str().unwrap(),
            "--vary",
            "ground.frction=0.1:0.2:0.1",
            "--out",
            "o",
        ],
        &[],
        &["ground.frction"],
    );
    // plot: no such directory, a directory without a run, a summary that is not JSON.
    assert_arg_error(&["plot", "nowhere"], &[], &["nowhere/summary.json"]);
    let tmp = tempfile::tempdir().unwrap();
    // `plot DIR` refuses with exit 2 and one line naming `names`, and leaves DIR's `kept` entries.
    let refuses = |dir: &str, names: &str, kept: usize| {
        let o = jetflex(tmp.path(), &["plot", dir]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
        assert!(error_line(&o).contains(names), "{}", stderr(&o));
        assert_eq!(
            entries(&tmp.path().join(dir)),
            kept,
            "plot wrote into {dir}/"
        );
    };
    std::fs::create_dir(tmp.path().join("empty")).unwrap();
    refuses("empty", "empty/summary.json", 0);
    std::fs::create_dir(tmp.path().join("broken")).unwrap();
    std::fs::write(tmp.path().join("broken/summary.json"), "{\n").unwrap();
    refuses("broken", "broken/summary.json:2:", 1);
}

#[test]
fn an_unwritable_output_exits_1_with_one_line() {
    // Tests run as root, so a read-only directory would not stop them: put the output under a
    // regular file instead, which no user can create a directory in.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("afile"), "mine").unwrap();
    let a = root().join("scenes/model_a.toml");
    let a = a.to_str().unwrap();
    for args in [
        vec![
            "run",
            a,
            "--duration",
            "0.2",
            "--no-render",
            "--out",
            "afile/sub/out",
        ],
        vec![
            "sweep",
            a,
            "--flow",
            "50:60:10",
            "--engine",
            "rod",
            "--out",
            "afile/sub",
        ],
        vec![
            "render",
            a,
            "--strobe",
            "4",
            "--engine",
            "rod",
            "--out",
            "afile/x.png",
        ],
        vec![
            "design",
            "--target-hz",
            "5",
            "--flow",
            "60",
            "--out",
            "afile/x.toml",
        ],
    ] {
        let o = jetflex(tmp.path(), &args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
        assert_eq!(lines.len(), 1, "{args:?}: {err}");
        assert!(
            lines[0].contains("afile/"),
            "{args:?}: names the path: {}",
            lines[0]
        );
        assert_eq!(
            std::fs::read_to_string(tmp.path().join("afile")).unwrap(),
            "mine",
            "{args:?} left the file alone"
        );
        assert_eq!(entries(tmp.path()), 1, "{args:?} left nothing behind");
    }
}
