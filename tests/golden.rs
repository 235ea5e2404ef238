//! Contract: the renderer's output matches the reference images in `screenshots/golden/` within
//! a perceptual tolerance (NVIDIA FLIP, the metric wgpu's own tests use). Hand-built frames (no
//! physics) cover a straight and a strongly bent actuator, the jet on each side, shadows on and
//! off, both themes, orthographic and perspective; one short physics run covers the whole path.
//!
//! A missing reference fails. On failure `<name>.actual.png` and `<name>.diff.png` (a FLIP error
//! map) are written next to the reference (gitignored) and their paths printed.
//! `JETFLEX_UPDATE_GOLDEN=1 cargo test --release golden` rewrites the references.

use std::path::PathBuf;

use glam::{Quat, Vec3};
use jetflex::render::{
    ActuatorView, Camera, Cuboid, Frame, JetView, Projection, RenderSettings, Renderer, Theme,
};

use crate::common::{load, root};

/// Mean and 99th-percentile FLIP error allowed: the library's defaults, which `jetflex
/// compare` uses too (see `jetflex::compare` for how they were set).
const MAX_MEAN_FLIP: f32 = jetflex::compare::DEFAULT_MAX_MEAN;
const MAX_P99_FLIP: f32 = jetflex::compare::DEFAULT_MAX_P99;

/// Near-exact bounds on Mesa lavapipe, where the references were made: a re-render there scores
/// exactly 0, so anything above a mean of 10⁻⁴ or a p99 of 0.01 is a change. Other adapters get
/// the wider defaults above (rasterisation and filtering differ between adapters).
const LAVAPIPE_MAX_MEAN: f32 = 1e-4;
const LAVAPIPE_MAX_P99: f32 = 0.01;

/// The bounds for the adapter `info` describes.
fn bounds(info: &str) -> (f32, f32) {
    if info.contains("llvmpipe") {
        (LAVAPIPE_MAX_MEAN, LAVAPIPE_MAX_P99)
    } else {
        (MAX_MEAN_FLIP, MAX_P99_FLIP)
    }
}

const W: u32 = 200;
const H: u32 = 150;

fn golden_dir() -> PathBuf {
    root().join("screenshots").join("golden")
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
    (base_box, ActuatorView { segments, jet })
}

fn frame(bend: f32, jet: Option<f32>, ground: bool) -> Frame {
    let (base, act) = actuator(Vec3::new(0.0, 0.02, 0.0), 0.14, 8, bend, jet);
    Frame {
        time: 0.0,
        bases: vec![base],
        actuators: vec![act],
        ground_y: ground.then_some(0.0),
        ..Default::default()
    }
}

fn three_quarter() -> Camera {
    Camera {
        position: Vec3::new(0.02, 0.23, 0.21),
        target: Vec3::new(0.06, 0.02, -0.02),
        up: Vec3::Y,
        fov_deg: 40.0,
        projection: Projection::Perspective,
    }
}

fn top_ortho() -> Camera {
    Camera {
        position: Vec3::new(0.06, 0.4, -0.02),
        target: Vec3::new(0.06, 0.02, -0.02),
        up: Vec3::X,
        fov_deg: 40.0,
        projection: Projection::Orthographic { height: 0.22 },
    }
}

fn settings() -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        ..Default::default()
    }
}

/// FLIP error of `img` against `expected`: (mean, 99th percentile) and the error map.
fn flip(expected: &image::RgbaImage, img: &image::RgbaImage) -> (f32, f32, image::RgbImage) {
    let c = jetflex::compare::compare(expected, img).expect("same size");
    (c.score.mean, c.score.p99, c.diff)
}

/// Renders and compares with `screenshots/golden/<name>.png`.
fn check(name: &str, settings: RenderSettings, frame: &Frame, camera: &Camera) {
    let mut r =
        Renderer::new(settings).expect("a graphics adapter (run scripts/setup for lavapipe)");
    let img = r.render(frame, camera).expect("renders");
    hold(name, &img, &r.adapter_info());
}

/// Compares `img`, rendered on the adapter `info` describes, with `screenshots/golden/<name>.png`
/// (or rewrites the reference under `JETFLEX_UPDATE_GOLDEN`).
fn hold(name: &str, img: &image::RgbaImage, info: &str) {
    let dir = golden_dir();
    let reference = dir.join(format!("{name}.png"));
    if std::env::var_os("JETFLEX_UPDATE_GOLDEN").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        img.save(&reference).unwrap();
        eprintln!("{name}: reference rewritten");
        return;
    }
    let Ok(expected) = image::open(&reference) else {
        panic!(
            "{name}: missing reference {} (create it with JETFLEX_UPDATE_GOLDEN=1 cargo test --release golden)",
            reference.display()
        );
    };
    let expected = expected.to_rgba8();
    assert_eq!(
        expected.dimensions(),
        img.dimensions(),
        "{name}: reference size differs"
    );
    let (mean, p99, error) = flip(&expected, img);
    eprintln!("{name}: FLIP mean {mean:.5}, p99 {p99:.5} on {info}");
    let (max_mean, max_p99) = bounds(info);
    if mean > max_mean || p99 > max_p99 {
        let actual = dir.join(format!("{name}.actual.png"));
        let diff = dir.join(format!("{name}.diff.png"));
        img.save(&actual).unwrap();
        error.save(&diff).unwrap();
        panic!(
            "{name}: FLIP mean {mean:.4} (max {max_mean}), p99 {p99:.4} (max {max_p99}); see {} and {}",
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
    let s = load(&root().join("scenes/model_d.toml"), None, None, Some(0.3));
    let run = jetflex::run::simulate(&s, true, &mut |_, _| {}).unwrap();
    let mut f = run.frames.last().unwrap().clone();
    f.overlay = vec![format!("t = {:.2} s", f.time)];
    check("model_d_0p3s", settings(), &f, &s.render.camera);
}

#[test]
fn golden_tolerance_catches_a_missing_jet_and_a_changed_bend() {
    // The thresholds must reject real defects, not only accept re-renders.
    let Ok(reference) = image::open(golden_dir().join("jet_positive.png")) else {
        panic!("missing reference jet_positive.png");
    };
    let reference = reference.to_rgba8();
    let mut r = Renderer::new(settings()).expect("a graphics adapter");
    let no_jet = r.render(&frame(0.6, None, true), &top_ortho()).unwrap();
    let (mean, p99, _) = flip(&reference, &no_jet);
    eprintln!("missing jet: FLIP mean {mean:.4}, p99 {p99:.4}");
    assert!(
        mean > MAX_MEAN_FLIP || p99 > MAX_P99_FLIP,
        "a missing jet passed: mean {mean}, p99 {p99}"
    );
    let other_bend = r
        .render(&frame(0.7, Some(1.0), true), &top_ortho())
        .unwrap();
    let (mean, p99, _) = flip(&reference, &other_bend);
    eprintln!("0.1 rad more bend: FLIP mean {mean:.4}, p99 {p99:.4}");
    assert!(
        mean > MAX_MEAN_FLIP || p99 > MAX_P99_FLIP,
        "a different pose passed: mean {mean}, p99 {p99}"
    );
}

#[test]
fn golden_compare_command_exits_by_the_same_bounds() {
    // `jetflex compare` on the real binary: the same defects the tolerance test uses.
    let tmp = tempfile::tempdir().unwrap();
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
    let same = save(
        "same.png",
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
    let compare = |new: &str, extra: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_jetflex"))
            .args(["compare", &reference, new])
            .args(extra)
            .current_dir(tmp.path())
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        eprintln!("compare {new}: {} {out}{err}", o.status);
        (o.status.code(), out, err)
    };
    let (code, out, _) = compare(&same, &[]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("FLIP mean 0.00000") && out.contains("ok"),
        "{out}"
    );
    for defect in [&no_jet, &bent] {
        let (code, out, err) = compare(defect, &["--diff", "diff.png"]);
        assert_eq!(code, Some(1), "{out}{err}");
        assert!(
            out.contains("differs") && err.contains("see diff.png"),
            "{err}"
        );
        assert!(jetflex::output::png_is_ours(&tmp.path().join("diff.png")));
    }
    // Looser bounds let the missing jet through.
    assert_eq!(
        compare(&no_jet, &["--max-mean", "0.5", "--max-p99", "1"]).0,
        Some(0)
    );
    let (code, _, err) = compare(&small, &[]);
    assert_eq!(code, Some(2));
    assert!(err.contains("differ in size"), "{err}");
    let (code, _, err) = compare("missing.png", &[]);
    assert_eq!(code, Some(2));
    assert!(err.contains("missing.png"), "{err}");
}

#[test]
fn golden_lavapipe_bounds_catch_small_defects() {
    // Each plausible defect, rendered beside the intact frame, must exceed the near-exact
    // lavapipe bounds (defects of well under 1% of the pixels: the old bounds let them pass).
    let mut r = Renderer::new(settings()).expect("a graphics adapter");
    if !r.adapter_info().contains("llvmpipe") {
        eprintln!(
            "skipped: the near-exact bounds are lavapipe's ({})",
            r.adapter_info()
        );
        return;
    }
    let camera = three_quarter();
    let mut intact = frame(0.6, Some(1.0), true);
    intact.overlay = vec!["t = 0.30 s".into()];
    let reference = r.render(&intact, &camera).unwrap();
    let mut defects: Vec<(&str, image::RgbaImage)> = Vec::new();
    let mut f = intact.clone();
    f.overlay.clear();
    defects.push(("overlay text missing", r.render(&f, &camera).unwrap()));
    let mut f = intact.clone();
    if let Some(j) = f.actuators[0].jet.as_mut() {
        j.length *= 0.5;
    }
    defects.push(("half a jet", r.render(&f, &camera).unwrap()));
    let mut f = intact.clone();
    f.actuators[0].segments.remove(3);
    defects.push(("a segment missing", r.render(&f, &camera).unwrap()));
    for (name, s) in [
        (
            "MSAA off",
            RenderSettings {
                msaa: 1,
                ..settings()
            },
        ),
        (
            "channel tint changed",
            RenderSettings {
                channel_tint: !settings().channel_tint,
                ..settings()
            },
        ),
    ] {
        let mut other = Renderer::new(s).unwrap();
        defects.push((name, other.render(&intact, &camera).unwrap()));
    }
    let (same_mean, same_p99, _) = flip(&reference, &r.render(&intact, &camera).unwrap());
    assert_eq!(
        (same_mean, same_p99),
        (0.0, 0.0),
        "a re-render is exact on lavapipe"
    );
    for (name, img) in &defects {
        let (mean, p99, _) = flip(&reference, img);
        eprintln!("{name}: FLIP mean {mean:.6}, p99 {p99:.5}");
        assert!(
            mean > LAVAPIPE_MAX_MEAN || p99 > LAVAPIPE_MAX_P99,
            "{name} passed: mean {mean}, p99 {p99}"
        );
    }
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
    let mut s = load(&root().join("scenes/model_d.toml"), None, None, Some(3.0));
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
