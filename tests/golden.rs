//! Contract: the renderer's output matches the reference images in `screenshots/golden/`
//! within the bounds `jetflex compare` uses by default (`jetflex::compare`: a per-pixel
//! tolerance in levels and a budget of pixels beyond it), on every machine of this kind, not
//! only the one that made the references. Hand-built frames (no physics) cover a straight and a
//! strongly bent actuator, the jet on each side, shadows on and off, both themes, orthographic
//! and perspective; one short physics run covers the whole path.
//!
//! `tests/data/renders/lavapipe-amd-epyc/` holds the same 13 references rendered on a second
//! machine (its README says which): each machine's references must pass against the other's,
//! and every defect of the meta-test must fail against both.
//!
//! A missing reference fails. On failure `<name>.actual.png` and `<name>.diff.png` (the changed
//! pixels in magenta) are written under the target directory (`target/tmp/golden/`, never the
//! source tree) and their paths printed. `JETFLEX_UPDATE_GOLDEN=1 cargo test --release golden`
//! rewrites the references.

use std::path::PathBuf;

use glam::{Quat, Vec3};
use jetflex::compare::{Bounds, Comparison, FlipBounds};
use jetflex::render::{
    ActuatorView, Camera, Cuboid, Frame, JetView, Projection, RenderSettings, Renderer, Theme,
};

use crate::common::{load, root};

/// The 13 golden references.
pub(crate) const NAMES: [&str; 13] = [
    "bent",
    "channel_tint",
    "dark",
    "jet_negative",
    "jet_positive",
    "model_d_0p3s",
    "no_shadows",
    "ortho_top",
    "perspective_side",
    "rig_trail",
    "straight",
    "strobe",
    "transparent",
];

const W: u32 = 200;
const H: u32 = 150;

pub(crate) fn golden_dir() -> PathBuf {
    root().join("screenshots").join("golden")
}

/// The same references, rendered on the second machine.
pub(crate) fn other_machine_dir() -> PathBuf {
    root().join("tests/data/renders/lavapipe-amd-epyc")
}

/// Where a failing golden leaves its actual image and diff: under the target directory.
fn failure_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("golden")
}

pub(crate) fn read(path: &std::path::Path) -> image::RgbaImage {
    match image::open(path) {
        Ok(i) => i.to_rgba8(),
        Err(e) => panic!(
            "{}: {e} (create a missing reference with JETFLEX_UPDATE_GOLDEN=1 cargo test --release golden)",
            path.display()
        ),
    }
}

/// `img` against `expected` at the default bounds.
pub(crate) fn compare(expected: &image::RgbaImage, img: &image::RgbaImage) -> Comparison {
    jetflex::compare::compare(expected, img, Bounds::default()).expect("same size")
}

/// An N-segment actuator along +X from `base`, bent uniformly in the horizontal plane (about +Y)
/// by a total tip angle `bend` (rad) toward −Z, the lateral direction (bend_normal × axis =
/// Y × X = −Z), with the physics' segment convention: local x along the segment, local y lateral
/// (the bending direction), local z the bending normal. The jet blows to the side opposite the
/// thrust sign `s`.
fn actuator(
    base: Vec3,
    length: f32,
    n: usize,
    bend: f32,
    jet_side: Option<f32>,
) -> (Cuboid, ActuatorView) {
    let h = length / n as f32;
    let (t, w) = (0.012, 0.010);
    let straight = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2); // y → −Z, z → +Y
    let mut p = base;
    let mut segments = Vec::new();
    let mut rot = straight;
    for i in 0..n {
        rot = Quat::from_rotation_y(bend * (i as f32 + 0.5) / n as f32) * straight;
        let dir = rot * Vec3::X;
        segments.push(Cuboid {
            center: p + dir * (0.5 * h),
            rotation: rot,
            half_extents: Vec3::new(0.5 * h, 0.5 * t, 0.5 * w),
        });
        p += dir * h;
    }
    let (dir, lateral) = (rot * Vec3::X, rot * Vec3::Y);
    let jet = jet_side.map(|s| JetView {
        origin: p - s * lateral * 0.003,
        direction: (0.5 * dir - s * lateral).normalize(),
        length: 0.035,
        radius: 0.012,
    });
    let base_box = Cuboid {
        center: base - Vec3::X * 0.011,
        rotation: straight,
        half_extents: Vec3::new(0.011, 0.0096, 0.008),
    };
    (
        base_box,
        ActuatorView {
            segments,
            jet,
            counter_jet: None,
        },
    )
}

pub(crate) fn frame(bend: f32, jet: Option<f32>, ground: bool) -> Frame {
    let (base, act) = actuator(Vec3::new(0.0, 0.02, 0.0), 0.14, 8, bend, jet);
    Frame {
        time: 0.0,
        bases: vec![base],
        actuators: vec![act],
        ground_y: ground.then_some(0.0),
        ..Default::default()
    }
}

pub(crate) fn three_quarter() -> Camera {
    Camera {
        position: Vec3::new(0.02, 0.23, 0.21),
        target: Vec3::new(0.06, 0.02, -0.02),
        up: Vec3::Y,
        fov_deg: 40.0,
        projection: Projection::Perspective,
    }
}

pub(crate) fn top_ortho() -> Camera {
    Camera {
        position: Vec3::new(0.06, 0.4, -0.02),
        target: Vec3::new(0.06, 0.02, -0.02),
        up: Vec3::X,
        fov_deg: 40.0,
        projection: Projection::Orthographic { height: 0.22 },
    }
}

pub(crate) fn settings() -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        ..Default::default()
    }
}

/// Renders and compares with `screenshots/golden/<name>.png`.
fn check(name: &str, settings: RenderSettings, frame: &Frame, camera: &Camera) {
    let mut r =
        Renderer::new(settings).expect("a graphics adapter (run scripts/setup for lavapipe)");
    let img = r.render(frame, camera).expect("renders");
    hold(name, &img, &r.adapter_info());
}

/// Compares `img`, rendered on the adapter `info` describes, with `screenshots/golden/<name>.png`
/// (or rewrites the reference under `JETFLEX_UPDATE_GOLDEN`). One set of bounds for every
/// adapter: the library's defaults.
pub(crate) fn hold(name: &str, img: &image::RgbaImage, info: &str) {
    let dir = golden_dir();
    let reference = dir.join(format!("{name}.png"));
    if std::env::var_os("JETFLEX_UPDATE_GOLDEN").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        img.save(&reference).unwrap();
        eprintln!("{name}: reference rewritten");
        return;
    }
    let expected = read(&reference);
    assert_eq!(
        expected.dimensions(),
        img.dimensions(),
        "{name}: reference size differs"
    );
    let c = compare(&expected, img);
    let summary = c.summary(FlipBounds::default());
    eprintln!("{name}: {summary} on {info}");
    if !c.matches(FlipBounds::default()) {
        let out = failure_dir();
        std::fs::create_dir_all(&out).unwrap();
        let actual = out.join(format!("{name}.actual.png"));
        let diff = out.join(format!("{name}.diff.png"));
        img.save(&actual).unwrap();
        jetflex::compare::diff_image(img, &c.pixels)
            .save(&diff)
            .unwrap();
        panic!(
            "{name}: {summary} against {}; see {} and {} (changed pixels in magenta)",
            reference.display(),
            actual.display(),
            diff.display()
        );
    }
}

#[test]
fn golden_straight_actuator() {
    check(
        "straight",
        settings(),
        &frame(0.0, Some(1.0), true),
        &three_quarter(),
    );
}

#[test]
fn golden_strongly_bent_actuator() {
    check(
        "bent",
        settings(),
        &frame(1.6, Some(-1.0), true),
        &three_quarter(),
    );
}

#[test]
fn golden_jet_on_each_side() {
    check(
        "jet_positive",
        settings(),
        &frame(0.6, Some(1.0), true),
        &top_ortho(),
    );
    check(
        "jet_negative",
        settings(),
        &frame(0.6, Some(-1.0), true),
        &top_ortho(),
    );
}

#[test]
fn golden_shadows_off() {
    check(
        "no_shadows",
        RenderSettings {
            shadows: false,
            ..settings()
        },
        &frame(0.8, Some(1.0), true),
        &three_quarter(),
    );
}

#[test]
fn golden_dark_theme() {
    check(
        "dark",
        RenderSettings {
            theme: Theme::Dark,
            ..settings()
        },
        &frame(0.8, Some(1.0), true),
        &three_quarter(),
    );
}

#[test]
fn golden_orthographic_and_perspective() {
    check(
        "ortho_top",
        settings(),
        &frame(1.0, Some(1.0), true),
        &top_ortho(),
    );
    let side = Camera {
        position: Vec3::new(0.07, 0.05, 0.35),
        target: Vec3::new(0.07, 0.02, -0.03),
        up: Vec3::Y,
        fov_deg: 35.0,
        projection: Projection::Perspective,
    };
    check(
        "perspective_side",
        settings(),
        &frame(1.0, Some(1.0), true),
        &side,
    );
}

#[test]
fn golden_short_physics_run() {
    // Model D, 8 segments, 0.3 s of Rapier: short, so float noise cannot grow through the
    // hysteresis into a visible difference.
    let s = crate::common::rapier_chain(load(
        &root().join("scenes/model_d.toml"),
        None,
        None,
        Some(0.3),
    ));
    let run = jetflex::run::simulate(&s, true, &mut |_, _| {}).unwrap();
    let mut f = run.frames.last().unwrap().clone();
    f.overlay = vec![format!("t = {:.2} s", f.time)];
    check("model_d_0p3s", settings(), &f, &s.render.camera);
}

#[test]
fn golden_compare_command_passes_the_other_machine_and_fails_defects() {
    // `jetflex compare` on the real binary, at its defaults: every reference of the second
    // machine against the committed one exits 0; a missing jet and another bend exit 1.
    let bin = env!("CARGO_BIN_EXE_jetflex");
    let tmp = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = std::process::Command::new(bin)
            .arg("compare")
            .args(args)
            .current_dir(tmp.path())
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        eprintln!("compare {args:?}: {} {out}{err}", o.status);
        (o.status.code(), out, err)
    };
    for name in NAMES {
        let reference = golden_dir().join(format!("{name}.png"));
        let other = other_machine_dir().join(format!("{name}.png"));
        let (code, out, err) = run(&[reference.to_str().unwrap(), other.to_str().unwrap()]);
        assert_eq!(code, Some(0), "{name}: {out}{err}");
        assert!(
            out.contains(" ok") && out.contains("0 pixels beyond"),
            "{out}"
        );
    }
    let mut r = Renderer::new(settings()).expect("a graphics adapter");
    let save = |name: &str, img: &image::RgbaImage| {
        let p = tmp.path().join(name);
        img.save(&p).unwrap();
        p.to_str().unwrap().to_string()
    };
    let reference = save(
        "ref.png",
        &r.render(&frame(0.6, Some(1.0), true), &top_ortho())
            .unwrap(),
    );
    let no_jet = save(
        "no_jet.png",
        &r.render(&frame(0.6, None, true), &top_ortho()).unwrap(),
    );
    let bent = save(
        "bent.png",
        &r.render(&frame(0.7, Some(1.0), true), &top_ortho())
            .unwrap(),
    );
    let small = save("small.png", &image::RgbaImage::new(W / 2, H / 2));
    let (code, out, _) = run(&[
        &reference,
        &reference,
        "--tolerance",
        "0",
        "--max-pixels",
        "0",
    ]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("FLIP mean 0.00000") && out.contains("ok"),
        "{out}"
    );
    for defect in [&no_jet, &bent] {
        let (code, out, err) = run(&[&reference, defect, "--diff", "diff.png"]);
        assert_eq!(code, Some(1), "{out}{err}");
        assert!(
            out.contains("differs") && err.contains("see diff.png"),
            "{err}"
        );
        // Where: the count beyond the tolerance and their bounding box.
        assert!(
            out.contains("pixels beyond 6 levels (max 8) in") && out.contains("box x "),
            "{out}"
        );
        assert!(jetflex::output::png_is_ours(&tmp.path().join("diff.png")));
    }
    // The diff picture marks the changed pixels in magenta, inside the box the printout names.
    let picture = image::open(tmp.path().join("diff.png")).unwrap().to_rgba8();
    let magenta = picture
        .pixels()
        .filter(|p| p.0 == [255, 0, 200, 255])
        .count();
    let c = jetflex::compare::compare(
        &read(std::path::Path::new(&reference)),
        &read(std::path::Path::new(&bent)),
        Bounds::default(),
    )
    .unwrap();
    assert_eq!(magenta as u32, c.pixels.changed);
    // A wide tolerance, or a large budget, lets the missing jet through; a FLIP bound, when
    // asked for, is checked too.
    assert_eq!(run(&[&reference, &no_jet, "--tolerance", "255"]).0, Some(0));
    assert_eq!(
        run(&[&reference, &no_jet, "--max-pixels", "30000"]).0,
        Some(0)
    );
    let other = other_machine_dir().join("straight.png");
    let committed = golden_dir().join("straight.png");
    let (code, out, _) = run(&[
        committed.to_str().unwrap(),
        other.to_str().unwrap(),
        "--max-mean",
        "0.001",
    ]);
    assert_eq!(
        code,
        Some(1),
        "the machines' FLIP mean is above 0.001: {out}"
    );
    let (code, _, err) = run(&[&reference, &reference, "--max-mean", "2"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--max-mean"), "{err}");
    let (code, _, err) = run(&[&reference, &small]);
    assert_eq!(code, Some(2));
    assert!(err.contains("differ in size"), "{err}");
    let (code, _, err) = run(&[&reference, "missing.png"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("missing.png"), "{err}");
    // --help names the tolerance and the budget.
    let help = std::process::Command::new(bin)
        .args(["compare", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(
        help.contains("--tolerance <LEVELS>") && help.contains("--max-pixels <PIXELS>"),
        "{help}"
    );
}

#[test]
fn golden_transparent_tint_and_rig() {
    // The paths the other references leave out: a transparent background (alpha compared: the
    // comparison composites over black and over white), the channel tint, and a rig frame with
    // a body, a loose object and a fading trail.
    let f = frame(0.6, Some(1.0), false);
    check(
        "transparent",
        RenderSettings {
            transparent: true,
            ..settings()
        },
        &f,
        &three_quarter(),
    );
    check(
        "channel_tint",
        RenderSettings {
            channel_tint: true,
            ..settings()
        },
        &frame(0.6, Some(1.0), true),
        &three_quarter(),
    );
    let mut rig = frame(0.6, Some(1.0), true);
    rig.solids = vec![
        jetflex::render::SolidView {
            center: Vec3::new(-0.03, 0.012, 0.0),
            rotation: Quat::IDENTITY,
            shape: jetflex::render::SolidShape::Box {
                half_extents: Vec3::new(0.02, 0.012, 0.03),
            },
            role: jetflex::render::SolidRole::Body,
        },
        jetflex::render::SolidView {
            center: Vec3::new(0.09, 0.008, 0.06),
            rotation: Quat::IDENTITY,
            shape: jetflex::render::SolidShape::Capsule {
                radius: 0.008,
                half_length: 0.0,
            },
            role: jetflex::render::SolidRole::Object,
        },
    ];
    rig.trail = (0..40)
        .map(|i| {
            Vec3::new(
                -0.12 + 0.0022 * i as f32,
                0.0,
                0.02 * (i as f32 * 0.2).sin(),
            )
        })
        .collect();
    check("rig_trail", settings(), &rig, &three_quarter());
}

#[test]
fn golden_strobe() {
    // `render --strobe`: six poses of Model D over one period, composited over the background
    // (older poses fainter), through the library call the CLI makes. 3 s of physics: the period
    // comes from the last two upward crossings.
    let mut s = crate::common::rapier_chain(load(
        &root().join("scenes/model_d.toml"),
        None,
        None,
        Some(3.0),
    ));
    s.render.width = W;
    s.render.height = H;
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("strobe.png");
    let period = jetflex::strobe::render_strobe(&s, 6, &out).expect("strobes");
    assert!((0.3..0.45).contains(&period), "period {period} s");
    let img = image::open(&out).unwrap().to_rgba8();
    let info = Renderer::new(settings()).unwrap().adapter_info();
    hold("strobe", &img, &info);
}
