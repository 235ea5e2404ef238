//! The renderer's unit tests: whole frames rendered on the adapter at hand (lavapipe on
//! machines with no GPU) and checked pixel by pixel.

use glam::{Quat, Vec2, Vec3};

use super::look::LIGHT_TOWARDS;
use super::*;

const W: u32 = 160;
const H: u32 = 120;
/// Actuator: 8 segments of 12.5 mm, 5 mm thick (bending direction), 10 mm wide, 20 mm
/// above the ground, along +X, bending in the horizontal plane.
const SEGMENTS: usize = 8;
const SEG_LEN: f32 = 0.0125;
const HALF_THICK: f32 = 0.0025;
const HALF_WIDTH: f32 = 0.005;
const HEIGHT: f32 = 0.02;

fn settings(width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        ..Default::default()
    }
}

fn renderer_with(s: RenderSettings) -> Renderer {
    match Renderer::new(s) {
        Ok(r) => r,
        // No skipping: this machine is expected to have lavapipe.
        Err(e) => panic!("Renderer::new failed: {e}"),
    }
}

fn renderer(width: u32, height: u32) -> Renderer {
    renderer_with(settings(width, height))
}

/// Straight pose: local x = axis (+X), y = lateral (−Z), z = bending normal (+Y).
fn straight() -> Quat {
    Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2)
}

/// `n` segments starting at `base`, bent by `bend_deg` in total, and the tip.
fn chain(base: Vec3, n: usize, bend_deg: f32) -> (Vec<Cuboid>, Vec3) {
    let step = bend_deg.to_radians() / n as f32;
    let len = SEG_LEN * SEGMENTS as f32 / n as f32;
    let mut p = base;
    let mut segs = Vec::new();
    for i in 0..n {
        let rotation = Quat::from_rotation_y(step * (i as f32 + 0.5)) * straight();
        let dir = rotation * Vec3::X;
        segs.push(Cuboid {
            center: p + dir * (len / 2.0),
            rotation,
            half_extents: Vec3::new(len / 2.0, HALF_THICK, HALF_WIDTH),
        });
        p += dir * len;
    }
    (segs, p)
}

/// The jet blowing to side `s` (±1 along the tip's lateral axis).
fn jet(segs: &[Cuboid], tip: Vec3, s: f32) -> JetView {
    let last = segs.last().expect("segments");
    let dir = last.rotation * Vec3::X;
    let lateral = last.rotation * Vec3::Y;
    JetView {
        origin: tip + lateral * (s * 0.6 * HALF_THICK),
        direction: (0.5 * dir + s * lateral).normalize(),
        length: 0.03,
        radius: 0.01,
    }
}

fn frame_with(bend_deg: f32, jet_side: Option<f32>) -> Frame {
    let (segs, tip) = chain(Vec3::new(0.0, HEIGHT, 0.0), SEGMENTS, bend_deg);
    let jet = jet_side.map(|s| jet(&segs, tip, s));
    Frame {
        time: 0.0,
        bases: vec![Cuboid {
            center: Vec3::new(-0.006, HEIGHT, 0.0),
            rotation: straight(),
            half_extents: Vec3::new(0.006, 0.004, 0.008),
        }],
        actuators: vec![ActuatorView {
            segments: segs,
            jet,
            counter_jet: None,
        }],
        solids: Vec::new(),
        trail: Vec::new(),
        ground_y: Some(0.0),
        terrain: None,
        overlay: Vec::new(),
        marks: Vec::new(),
    }
}

fn frame(jet_side: Option<f32>) -> Frame {
    frame_with(30.0, jet_side)
}

fn camera() -> Camera {
    Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.045, HEIGHT, -0.01),
        0.07,
        Vec3::Y,
    )
}

/// Pixel coordinates of world point `p` in a `w`x`h` image seen by `cam`.
fn project_with(cam: &Camera, w: u32, h: u32, p: Vec3) -> (u32, u32) {
    let m = cam.view_proj(w as f32 / h as f32).expect("valid camera");
    let ndc = m.project_point3(p);
    let x = ((ndc.x * 0.5 + 0.5) * w as f32).floor();
    let y = ((0.5 - ndc.y * 0.5) * h as f32).floor();
    assert!(
        (0.0..w as f32).contains(&x) && (0.0..h as f32).contains(&y),
        "{p} is off screen"
    );
    (x as u32, y as u32)
}

fn project(p: Vec3) -> (u32, u32) {
    project_with(&camera(), W, H, p)
}

fn diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> i32 {
    (0..3)
        .map(|i| (i32::from(a[i]) - i32::from(b[i])).abs())
        .sum()
}

const WHITE: image::Rgba<u8> = image::Rgba([255, 255, 255, 255]);

/// The top of segment `s` (its upper face, seen from above).
fn segment_top(f: &Frame, s: usize) -> Vec3 {
    let seg = &f.actuators[0].segments[s];
    seg.center + seg.rotation * Vec3::new(0.0, 0.0, HALF_WIDTH * 0.9)
}

#[test]
fn renders_actuator_scene() {
    let mut r = renderer(W, H);
    let f = frame(Some(1.0));
    let img = r.render(&f, &camera()).expect("render");
    let _ = img.save(std::env::temp_dir().join("render_test.png"));
    assert_eq!(img.dimensions(), (W, H));

    let differing = img.pixels().filter(|p| diff(p, &WHITE) > 6).count();
    assert!(
        differing > (W * H / 4) as usize,
        "only {differing} of {} pixels differ from the background",
        W * H
    );
    let ground_only = r
        .render(
            &Frame {
                ground_y: Some(0.0),
                ..Frame::default()
            },
            &camera(),
        )
        .expect("render ground");
    for s in [1, 3, 5] {
        let (cx, cy) = project(segment_top(&f, s));
        for (x, y) in [(cx, cy), (cx + 1, cy), (cx, cy + 1), (cx - 1, cy)] {
            let p = img.get_pixel(x, y);
            let g = ground_only.get_pixel(x, y);
            assert!(
                diff(p, &WHITE) > 40,
                "body pixel ({x},{y}) {p:?} looks like the background"
            );
            assert!(
                diff(p, g) > 40,
                "body pixel ({x},{y}) {p:?} looks like the ground {g:?}"
            );
            // Soft orange: red clearly above blue.
            assert!(p[0] > p[2] + 30, "body pixel ({x},{y}) {p:?} is not orange");
        }
    }
}

#[test]
fn smooth_body_has_no_gap() {
    // 90° in total, seen straight down onto the bending plane (orthographic, no ground):
    // every image row that crosses the body meets one unbroken run of body pixels.
    let (w, h) = (256, 192);
    let mut r = renderer(w, h);
    let mut f = frame_with(90.0, None);
    f.bases.clear();
    f.ground_y = None;
    let cam = Camera {
        position: Vec3::new(0.04, 0.3, -0.04),
        target: Vec3::new(0.04, HEIGHT, -0.04),
        up: Vec3::X,
        fov_deg: 45.0,
        projection: Projection::Orthographic { height: 0.12 },
    };
    let img = r.render(&f, &cam).expect("render");
    let _ = img.save(std::env::temp_dir().join("render_test_gap.png"));
    let mut rows = 0;
    for y in 0..h {
        let body: Vec<u32> = (0..w)
            .filter(|&x| diff(img.get_pixel(x, y), &WHITE) > 90)
            .collect();
        let (Some(&first), Some(&last)) = (body.first(), body.last()) else {
            continue;
        };
        rows += 1;
        for x in first..=last {
            let p = img.get_pixel(x, y);
            assert!(
                diff(p, &WHITE) > 12,
                "row {y}: background pixel at x = {x} between the body's edges {first} and {last}"
            );
        }
    }
    assert!(rows > 40, "the body covers only {rows} rows");
    // The outer edge of each joint (where boxes would open a wedge) is body.
    let segs = &f.actuators[0].segments;
    for pair in segs.windows(2) {
        let joint = pair[1].center - pair[1].rotation * Vec3::X * pair[1].half_extents.x;
        let lateral = pair[1].rotation * Vec3::Y;
        for side in [-0.8f32, 0.8] {
            let (x, y) = project_with(&cam, w, h, joint + lateral * (side * HALF_THICK));
            let p = img.get_pixel(x, y);
            assert!(diff(p, &WHITE) > 60, "joint edge ({x},{y}) is {p:?}");
        }
    }
}

#[test]
fn one_segment_rod_is_a_straight_beam() {
    let mut r = renderer(W, H);
    let (segs, _) = chain(Vec3::new(0.0, HEIGHT, 0.0), 1, 0.0);
    let f = Frame {
        actuators: vec![ActuatorView {
            segments: segs.clone(),
            jet: None,
            counter_jet: None,
        }],
        ground_y: Some(0.0),
        ..Frame::default()
    };
    let img = r.render(&f, &camera()).expect("render rod");
    for along in [0.1f32, 0.5, 0.9] {
        let p = segs[0].center
            + segs[0].rotation
                * Vec3::new(
                    (along - 0.5) * 2.0 * segs[0].half_extents.x,
                    0.0,
                    HALF_WIDTH * 0.9,
                );
        let (x, y) = project(p);
        let px = img.get_pixel(x, y);
        assert!(px[0] > px[2] + 30, "rod pixel at {along} is {px:?}");
    }
}

#[test]
fn jet_on_each_side_differs() {
    let mut r = renderer(W, H);
    let plus = r.render(&frame(Some(1.0)), &camera()).expect("render +");
    let minus = r.render(&frame(Some(-1.0)), &camera()).expect("render -");
    let none = r.render(&frame(None), &camera()).expect("render no jet");
    assert!(plus.as_raw() != minus.as_raw());
    let f = frame(None);
    let segs = &f.actuators[0].segments;
    let tip = segs[SEGMENTS - 1].center
        + segs[SEGMENTS - 1].rotation * Vec3::X * segs[SEGMENTS - 1].half_extents.x;
    // A third of the way along each plume, where it is dense and wide.
    let j_plus = jet(segs, tip, 1.0);
    let j_minus = jet(segs, tip, -1.0);
    let (px, py) = project(j_plus.origin + j_plus.direction * 0.012);
    let (mx, my) = project(j_minus.origin + j_minus.direction * 0.012);
    let bluer = |a: &image::Rgba<u8>, b: &image::Rgba<u8>| {
        i32::from(a[2]) - i32::from(a[0]) > i32::from(b[2]) - i32::from(b[0]) + 20
    };
    assert!(
        bluer(plus.get_pixel(px, py), none.get_pixel(px, py)),
        "{:?}",
        plus.get_pixel(px, py)
    );
    assert!(
        bluer(minus.get_pixel(mx, my), none.get_pixel(mx, my)),
        "{:?}",
        minus.get_pixel(mx, my)
    );
    assert!(!bluer(minus.get_pixel(px, py), none.get_pixel(px, py)));
    assert!(!bluer(plus.get_pixel(mx, my), none.get_pixel(mx, my)));
}

#[test]
fn a_venting_closed_channel_shows_a_second_plume() {
    // A free wall lifted off its seat (or a stalled one) lets air out of both channels: the
    // frame's counter jet is drawn as a second plume on the other side.
    let mut r = renderer(W, H);
    let none = r.render(&frame(None), &camera()).expect("render no jet");
    let mut both = frame(Some(1.0));
    let segs = both.actuators[0].segments.clone();
    let tip = segs[SEGMENTS - 1].center
        + segs[SEGMENTS - 1].rotation * Vec3::X * segs[SEGMENTS - 1].half_extents.x;
    both.actuators[0].counter_jet = Some(jet(&segs, tip, -1.0));
    let two = r.render(&both, &camera()).expect("render both");
    let bluer = |a: &image::Rgba<u8>, b: &image::Rgba<u8>| {
        i32::from(a[2]) - i32::from(a[0]) > i32::from(b[2]) - i32::from(b[0]) + 20
    };
    for s in [1.0, -1.0] {
        let j = jet(&segs, tip, s);
        let (x, y) = project(j.origin + j.direction * 0.012);
        assert!(
            bluer(two.get_pixel(x, y), none.get_pixel(x, y)),
            "side {s}: {:?}",
            two.get_pixel(x, y)
        );
    }
    // A counter jet that is not finite is a bad frame, not a panic.
    both.actuators[0].counter_jet = Some(JetView {
        length: f32::NAN,
        ..jet(&segs, tip, -1.0)
    });
    assert!(r.render(&both, &camera()).is_err());
}

#[test]
fn channel_tint_colours_the_active_side() {
    let mut plain = renderer(W, H);
    let mut tinted = renderer_with(RenderSettings {
        channel_tint: true,
        ..settings(W, H)
    });
    let f = frame(Some(1.0));
    let a = plain.render(&f, &camera()).expect("plain");
    let b = tinted.render(&f, &camera()).expect("tinted");
    assert!(a.as_raw() != b.as_raw());
    // No jet, no tint.
    let g = frame(None);
    assert!(
        plain.render(&g, &camera()).unwrap().as_raw()
            == tinted.render(&g, &camera()).unwrap().as_raw()
    );
    // The base end is untouched.
    let (x, y) = project(segment_top(&f, 0));
    assert_eq!(a.get_pixel(x, y), b.get_pixel(x, y));
}

#[test]
fn themes_set_the_background() {
    let mut f = frame(None);
    f.ground_y = None;
    let mut light = renderer(W, H);
    let mut dark = renderer_with(RenderSettings {
        theme: Theme::Dark,
        ..settings(W, H)
    });
    let l = light.render(&f, &camera()).expect("light");
    let d = dark.render(&f, &camera()).expect("dark");
    assert_eq!(*l.get_pixel(0, 0), WHITE);
    let c = d.get_pixel(0, 0);
    assert!(
        diff(c, &image::Rgba([0x16, 0x18, 0x1c, 255])) <= 3 && c[3] == 255,
        "dark background {c:?}"
    );
    // Same body either way.
    let (x, y) = project(segment_top(&f, 3));
    assert!(l.get_pixel(x, y)[0] > 120 && d.get_pixel(x, y)[0] > 120);
}

#[test]
fn transparent_background_keeps_alpha() {
    let mut r = renderer_with(RenderSettings {
        transparent: true,
        ..settings(W, H)
    });
    let mut f = frame(Some(1.0));
    f.ground_y = None;
    let img = r.render(&f, &camera()).expect("render");
    let _ = img.save(std::env::temp_dir().join("render_test_transparent.png"));
    assert_eq!(img.get_pixel(0, 0)[3], 0);
    assert_eq!(img.get_pixel(W - 1, H - 1)[3], 0);
    let (x, y) = project(segment_top(&f, 3));
    let body = img.get_pixel(x, y);
    assert_eq!(body[3], 255, "{body:?}");
    assert!(body[0] > body[2] + 30, "{body:?}");
    // The plume is see-through: some pixels partly transparent.
    assert!(img.pixels().any(|p| p[3] > 20 && p[3] < 230));
    // With the ground, the ground is drawn (opaque near the actuator).
    f.ground_y = Some(0.0);
    let img = r.render(&f, &camera()).expect("render with ground");
    let (gx, gy) = project(Vec3::new(0.03, 0.0, 0.03));
    assert_eq!(img.get_pixel(gx, gy)[3], 255);
}

#[test]
fn orthographic_camera_renders() {
    let mut r = renderer(W, H);
    let f = frame(Some(1.0));
    let cam = Camera {
        projection: Projection::Orthographic { height: 0.1 },
        ..camera()
    };
    let img = r.render(&f, &cam).expect("ortho render");
    let (x, y) = project_with(&cam, W, H, segment_top(&f, 3));
    let p = img.get_pixel(x, y);
    assert!(p[0] > p[2] + 30, "{p:?}");
    let persp = r.render(&f, &camera()).expect("perspective");
    assert!(img.as_raw() != persp.as_raw());
}

#[test]
fn shadows_darken_the_ground_under_the_actuator() {
    let mut on = renderer(W, H);
    let mut off = renderer_with(RenderSettings {
        shadows: false,
        ..settings(W, H)
    });
    let f = frame(None);
    let a = on.render(&f, &camera()).expect("shadows on");
    let b = off.render(&f, &camera()).expect("shadows off");
    let _ = a.save(std::env::temp_dir().join("render_test_shadow.png"));
    let light = Vec3::from(LIGHT_TOWARDS).normalize();
    let mut darker = 0;
    for s in 2..6 {
        let seg = &f.actuators[0].segments[s];
        // Where the light ray through the segment's centre meets the ground.
        let g = seg.center - light * (seg.center.y / light.y);
        let (x, y) = project(g);
        let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
        if i32::from(pb[0]) - i32::from(pa[0]) > 25 {
            darker += 1;
        }
    }
    assert!(
        darker >= 3,
        "only {darker} of 4 shadow points are darker with shadows on"
    );
    // Far from the actuator the ground is the same.
    let (x, y) = project(Vec3::new(0.09, 0.0, 0.04));
    assert!(diff(a.get_pixel(x, y), b.get_pixel(x, y)) <= 3);
}

#[test]
fn overlay_text_draws_top_left_only() {
    let mut r = renderer(320, 240);
    let f = frame(Some(1.0));
    let plain = r.render(&f, &camera()).expect("plain");
    let with_text = Frame {
        overlay: vec!["t = 1.250 s".into(), "Q = 60.0 L/min".into()],
        ..f.clone()
    };
    let text = r.render(&with_text, &camera()).expect("text");
    let _ = text.save(std::env::temp_dir().join("render_test_overlay.png"));
    let mut changed = 0;
    for (x, y, p) in text.enumerate_pixels() {
        if p != plain.get_pixel(x, y) {
            changed += 1;
            assert!(x < 160 && y < 80, "overlay changed ({x},{y})");
        }
    }
    assert!(changed > 500, "overlay changed only {changed} pixels");
    let again = r.render(&with_text, &camera()).expect("text again");
    assert!(again.as_raw() == text.as_raw());
}

#[test]
fn bad_msaa_is_rejected() {
    for msaa in [0, 2, 3, 8] {
        match Renderer::new(RenderSettings {
            msaa,
            ..settings(32, 24)
        }) {
            Err(RenderError::BadSettings { reason }) => {
                assert!(
                    reason.contains("msaa") && !reason.contains('\n'),
                    "{reason}"
                )
            }
            other => panic!("msaa {msaa}: {other:?}"),
        }
    }
    let mut one = renderer_with(RenderSettings {
        msaa: 1,
        ..settings(W, H)
    });
    assert_eq!(one.settings().msaa, 1);
    one.render(&frame(Some(1.0)), &camera())
        .expect("msaa 1 renders");
}

#[test]
fn bad_sizes_are_rejected_before_the_gpu() {
    for (width, height) in [(0, 10), (100_000, 10), (10, 0), (10, 8193)] {
        match Renderer::new(settings(width, height)) {
            Err(RenderError::BadSize {
                width: w,
                height: h,
                max,
            }) => {
                assert_eq!((w, h, max), (width, height, MAX_SIDE));
                let msg = RenderError::BadSize {
                    width: w,
                    height: h,
                    max,
                }
                .to_string();
                assert!(
                    msg.contains(&width.to_string()) && msg.contains("8192"),
                    "{msg}"
                );
            }
            other => panic!("{width}x{height}: {other:?}"),
        }
    }
}

#[test]
fn bad_camera_is_an_error() {
    let mut r = renderer(32, 24);
    let c = camera();
    let bad = Camera {
        up: c.target - c.position,
        ..c
    };
    match r.render(&frame(None), &bad) {
        Err(e @ RenderError::BadCamera { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("parallel") && !msg.contains('\n'), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    let flat = Camera {
        projection: Projection::Orthographic { height: 0.0 },
        ..c
    };
    match r.render(&frame(None), &flat) {
        Err(e @ RenderError::BadCamera { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("orthographic height") && !msg.contains('\n'),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
    // The renderer still works afterwards.
    r.render(&frame(None), &c).expect("render after error");
}

#[test]
fn bad_frames_are_errors_not_panics() {
    let mut r = renderer(32, 24);
    let mut f = frame(Some(1.0));
    f.actuators[0].segments[2].center.x = f32::NAN;
    assert!(matches!(
        r.render(&f, &camera()),
        Err(RenderError::BadFrame { .. })
    ));
    let mut f = frame(Some(1.0));
    if let Some(j) = &mut f.actuators[0].jet {
        j.direction = Vec3::ZERO;
    }
    assert!(matches!(
        r.render(&f, &camera()),
        Err(RenderError::BadFrame { .. })
    ));
    let mut g = frame(None);
    g.ground_y = Some(f32::INFINITY);
    assert!(matches!(
        r.render(&g, &camera()),
        Err(RenderError::BadFrame { .. })
    ));
    // Degenerate but finite input draws without complaint.
    f.actuators[0].jet = Some(JetView {
        origin: Vec3::ZERO,
        direction: Vec3::X,
        length: 0.0,
        radius: -1.0,
    });
    f.bases[0].half_extents = Vec3::ZERO;
    f.bases[0].rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    f.actuators[0].segments[1].half_extents = Vec3::ZERO;
    f.actuators[0].segments[2].rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    f.ground_y = None;
    f.overlay = vec![String::new(), "\u{7}\n\tx\u{1F600}".into()];
    r.render(&f, &camera()).expect("degenerate frame");
    r.render(&Frame::default(), &camera()).expect("empty frame");
    f.actuators.push(ActuatorView {
        segments: Vec::new(),
        jet: None,
        counter_jet: None,
    });
    r.render(&f, &camera()).expect("empty actuator");
}

#[test]
fn many_segments_grow_the_buffers() {
    let mut r = renderer(32, 24);
    let mut f = frame(None);
    let seg = f.actuators[0].segments[0];
    f.actuators[0].segments = vec![seg; 1000];
    r.render(&f, &camera()).expect("render many");
    r.render(&frame(None), &camera())
        .expect("render after growing");
}

#[test]
fn rendering_is_deterministic() {
    for s in [
        settings(W, H),
        RenderSettings {
            transparent: true,
            theme: Theme::Dark,
            channel_tint: true,
            ..settings(W, H)
        },
    ] {
        let mut r = renderer_with(s);
        let mut f = frame(Some(1.0));
        f.overlay = vec!["t = 0.500 s".into()];
        let a = r.render(&f, &camera()).expect("first render");
        let b = r.render(&f, &camera()).expect("second render");
        assert!(a.as_raw() == b.as_raw(), "two renders of one frame differ");
    }
}

fn ground_frame() -> Frame {
    Frame {
        ground_y: Some(0.0),
        ..Frame::default()
    }
}

fn solid(center: Vec3, shape: SolidShape, role: SolidRole) -> SolidView {
    SolidView {
        center,
        rotation: Quat::from_rotation_y(0.4),
        shape,
        role,
    }
}

/// Where the solids of the tests stand: near the point the camera looks at.
const SOLID_AT: Vec3 = Vec3::new(0.045, 0.012, -0.01);

fn shapes() -> [(&'static str, SolidShape); 3] {
    [
        (
            "box",
            SolidShape::Box {
                half_extents: Vec3::new(0.012, 0.008, 0.009),
            },
        ),
        (
            "capsule",
            SolidShape::Capsule {
                radius: 0.007,
                half_length: 0.01,
            },
        ),
        ("sphere", SolidShape::Sphere { radius: 0.01 }),
    ]
}

/// Pixels far from the solids (image corners and a ground point beyond them).
fn far_pixels() -> Vec<(u32, u32)> {
    let mut v = vec![(0, 0), (W - 1, 0), (0, H - 1), (W - 1, H - 1)];
    v.push(project(Vec3::new(0.09, 0.0, 0.04)));
    v
}

#[test]
fn solids_draw_where_they_project() {
    for theme in [Theme::Light, Theme::Dark] {
        let mut r = renderer_with(RenderSettings {
            theme,
            ..settings(W, H)
        });
        let ground = r.render(&ground_frame(), &camera()).expect("ground");
        for (name, shape) in shapes() {
            for role in [SolidRole::Body, SolidRole::Object] {
                let f = Frame {
                    solids: vec![solid(SOLID_AT, shape, role)],
                    ..ground_frame()
                };
                let img = r.render(&f, &camera()).expect("render solid");
                let _ = img.save(std::env::temp_dir().join(format!("render_test_{name}.png")));
                // Its centre and a point just inside its top, seen from above.
                for p in [SOLID_AT, SOLID_AT + Vec3::Y * 0.006] {
                    let (x, y) = project(p);
                    let (a, b) = (img.get_pixel(x, y), ground.get_pixel(x, y));
                    assert!(
                        diff(a, b) > 40,
                        "{theme:?} {name} {role:?} at ({x},{y}): {a:?} looks like the ground {b:?}"
                    );
                }
                for (x, y) in far_pixels() {
                    let (a, b) = (img.get_pixel(x, y), ground.get_pixel(x, y));
                    assert!(
                        diff(a, b) <= 3,
                        "{name}: far pixel ({x},{y}) {a:?} vs {b:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn bodies_and_objects_differ_in_colour() {
    let mut r = renderer(W, H);
    let (x, y) = project(SOLID_AT + Vec3::Y * 0.006);
    let mut colours = Vec::new();
    for role in [SolidRole::Body, SolidRole::Object] {
        let f = Frame {
            solids: vec![solid(SOLID_AT, SolidShape::Sphere { radius: 0.01 }, role)],
            ..ground_frame()
        };
        colours.push(*r.render(&f, &camera()).expect("render").get_pixel(x, y));
    }
    let (body, object) = (colours[0], colours[1]);
    assert!(
        diff(&body, &object) > 60,
        "body {body:?}, object {object:?}"
    );
    // The body is a grey (channels close), the object amber (red well above blue).
    let spread = |p: &image::Rgba<u8>| i32::from(p[0]) - i32::from(p[2]);
    assert!(spread(&body).abs() < 40, "body {body:?} is not greyish");
    assert!(spread(&object) > 80, "object {object:?} is not amber");
    // Neither looks like the bases or the actuators.
    let base = frame(None);
    let img = r.render(&base, &camera()).expect("actuator frame");
    let (bx, by) = project(segment_top(&base, 3));
    let actuator = img.get_pixel(bx, by);
    assert!(
        diff(actuator, &object) > 40,
        "{actuator:?} vs object {object:?}"
    );
}

#[test]
fn solids_cast_shadows_on_the_ground() {
    let mut on = renderer(W, H);
    let mut off = renderer_with(RenderSettings {
        shadows: false,
        ..settings(W, H)
    });
    let light = Vec3::from(LIGHT_TOWARDS).normalize();
    // High enough, and seen from above, that the shadow lies clear of the solid.
    let center = Vec3::new(0.05, 0.035, 0.0);
    let cam = Camera::preset(
        CameraPreset::Top,
        Vec3::new(0.04, 0.0, -0.015),
        0.05,
        Vec3::Y,
    );
    let project = |p: Vec3| project_with(&cam, W, H, p);
    for (name, shape) in shapes() {
        let f = Frame {
            solids: vec![solid(center, shape, SolidRole::Object)],
            ..ground_frame()
        };
        let a = on.render(&f, &cam).expect("shadows on");
        let b = off.render(&f, &cam).expect("shadows off");
        let _ = a.save(std::env::temp_dir().join(format!("render_test_shadow_{name}.png")));
        // Where the light ray through the centre meets the ground.
        let g = center - light * (center.y / light.y);
        let (x, y) = project(g);
        let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
        assert!(
            i32::from(pb[0]) - i32::from(pa[0]) > 25,
            "{name}: ground in the shadow {pa:?}, unshadowed {pb:?}"
        );
        // Darker than the ground beside the shadow, too, which shadows leave alone.
        let (fx, fy) = project(g - Vec3::new(0.025, 0.0, 0.0));
        let beside = a.get_pixel(fx, fy);
        assert!(
            i32::from(beside[0]) - i32::from(pa[0]) > 25,
            "{name}: {pa:?} vs {beside:?}"
        );
        assert!(diff(beside, b.get_pixel(fx, fy)) <= 3);
    }
}

/// An arc of `n` points on the ground (at a height the trail ignores), oldest first.
fn arc(n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let a = 2.6 * i as f32 / (n - 1) as f32;
            Vec3::new(0.045 + 0.03 * a.cos(), 0.01, -0.01 + 0.03 * a.sin())
        })
        .collect()
}

fn trail_camera() -> Camera {
    Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.045, 0.0, -0.01),
        0.04,
        Vec3::Y,
    )
}

#[test]
fn trail_fades_in_along_its_path() {
    let mut r = renderer(W, H);
    let cam = trail_camera();
    let ground = r.render(&ground_frame(), &cam).expect("ground");
    let points = arc(60);
    let f = Frame {
        trail: points.clone(),
        ..ground_frame()
    };
    let img = r.render(&f, &cam).expect("trail");
    let _ = img.save(std::env::temp_dir().join("render_test_trail.png"));
    let change = |i: usize| {
        let p = Vec3::new(points[i].x, 0.0, points[i].z);
        let (x, y) = project_with(&cam, W, H, p);
        diff(img.get_pixel(x, y), ground.get_pixel(x, y))
    };
    let (oldest, newest) = (change(2), change(57));
    assert!(
        newest > 60,
        "the newest end changes the ground by only {newest}"
    );
    assert!(newest > oldest + 40, "newest {newest}, oldest {oldest}");
    let changed = (10..60).filter(|&i| change(i) > 12).count();
    assert!(
        changed >= 45,
        "only {changed} of 50 points along the trail show it"
    );
    // Away from the path the ground is untouched.
    let (x, y) = project_with(&cam, W, H, Vec3::new(0.045, 0.0, -0.01));
    assert_eq!(img.get_pixel(x, y), ground.get_pixel(x, y));
    // Repeated points change nothing; none without a ground.
    let mut doubled = Vec::new();
    for p in &points {
        doubled.extend([*p, *p, *p]);
    }
    let g = Frame {
        trail: doubled,
        ..ground_frame()
    };
    assert!(r.render(&g, &cam).expect("doubled").as_raw() == img.as_raw());
    let no_ground = Frame {
        trail: points,
        ..Frame::default()
    };
    let empty = r.render(&Frame::default(), &cam).expect("empty");
    assert!(r.render(&no_ground, &cam).expect("no ground").as_raw() == empty.as_raw());
}

#[test]
fn short_trails_draw_nothing() {
    let mut r = renderer(W, H);
    let cam = trail_camera();
    let ground = r.render(&ground_frame(), &cam).expect("ground");
    let p = Vec3::new(0.05, 0.0, 0.0);
    for trail in [vec![], vec![p], vec![p; 7], vec![p, p + Vec3::Y * 0.01]] {
        let f = Frame {
            trail,
            ..ground_frame()
        };
        let img = r.render(&f, &cam).expect("short trail");
        assert!(img.as_raw() == ground.as_raw());
    }
}

#[test]
fn bad_solids_and_trails_are_errors() {
    let mut r = renderer(32, 24);
    let good = solid(
        SOLID_AT,
        SolidShape::Sphere { radius: 0.01 },
        SolidRole::Body,
    );
    let nan = f32::NAN;
    let bad = [
        SolidView {
            center: Vec3::new(nan, 0.0, 0.0),
            ..good
        },
        SolidView {
            rotation: Quat::from_xyzw(0.0, f32::INFINITY, 0.0, 1.0),
            ..good
        },
        SolidView {
            shape: SolidShape::Box {
                half_extents: Vec3::new(0.01, 0.0, 0.01),
            },
            ..good
        },
        SolidView {
            shape: SolidShape::Box {
                half_extents: Vec3::new(0.01, nan, 0.01),
            },
            ..good
        },
        SolidView {
            shape: SolidShape::Sphere { radius: -0.01 },
            ..good
        },
        SolidView {
            shape: SolidShape::Sphere {
                radius: f32::INFINITY,
            },
            ..good
        },
        SolidView {
            shape: SolidShape::Capsule {
                radius: 0.0,
                half_length: 0.01,
            },
            ..good
        },
        SolidView {
            shape: SolidShape::Capsule {
                radius: 0.01,
                half_length: -0.01,
            },
            ..good
        },
    ];
    for b in bad {
        let f = Frame {
            solids: vec![good, b],
            ..frame(None)
        };
        match r.render(&f, &camera()) {
            Err(RenderError::BadFrame { reason }) => {
                assert!(
                    reason.contains("solid 1 (body)") && !reason.contains('\n'),
                    "{reason}"
                );
            }
            other => panic!("{b:?}: {other:?}"),
        }
    }
    let mut trail = arc(5);
    trail[2].z = f32::NEG_INFINITY;
    // Checked even when there is no ground to draw it on.
    for ground_y in [Some(0.0), None] {
        let f = Frame {
            trail: trail.clone(),
            ground_y,
            ..Frame::default()
        };
        match r.render(&f, &camera()) {
            Err(RenderError::BadFrame { reason }) => {
                assert!(reason.contains("trail point 2"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
    }
    // Degenerate but usable: a zero quaternion (drawn unrotated), a capsule with no
    // cylinder.
    let f = Frame {
        solids: vec![
            SolidView {
                rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                ..good
            },
            SolidView {
                shape: SolidShape::Capsule {
                    radius: 0.005,
                    half_length: 0.0,
                },
                ..good
            },
        ],
        trail: arc(5),
        ..frame(Some(1.0))
    };
    r.render(&f, &camera()).expect("usable solids");
}

/// The largest difference of any channel of any pixel, and how many pixels differ by more
/// than `by`.
fn max_diff(a: &image::RgbaImage, b: &image::RgbaImage, by: i32) -> (i32, usize) {
    let mut worst = 0;
    let mut over = 0;
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d = (0..4)
            .map(|k| (p[k] as i32 - q[k] as i32).abs())
            .max()
            .unwrap();
        worst = worst.max(d);
        over += usize::from(d > by);
    }
    (worst, over)
}

#[test]
fn a_split_frame_matches_one_multisampled_pass() {
    // The single-sampled ground and trail, with the multisampled solids and plumes laid over
    // them, against everything in one multisampled pass: a bent actuator with its jet, a free
    // box and a sphere pressed half into the ground (the ground's depth hides their lower
    // halves in one pass; the split pass drops them in the shader), and a trail, seen from
    // above, opaque and transparent.
    let mut f = frame_with(40.0, Some(1.0));
    f.solids = vec![
        solid(
            SOLID_AT + Vec3::new(0.0, -0.008, 0.02),
            SolidShape::Sphere { radius: 0.006 },
            SolidRole::Object,
        ),
        solid(
            SOLID_AT + Vec3::new(0.02, -0.01, 0.0),
            SolidShape::Box {
                half_extents: Vec3::splat(0.004),
            },
            SolidRole::Body,
        ),
    ];
    f.trail = arc(40);
    for transparent in [false, true] {
        let mut r = renderer_with(RenderSettings {
            transparent,
            ..settings(W, H)
        });
        let split = r.render(&f, &camera()).unwrap();
        r.split_frames = false;
        let one = r.render(&f, &camera()).unwrap();
        // Rounding only: the overlay is stored 8-bit sRGB before it is composited, so an edge
        // or plume pixel can move by a few levels; and where a solid meets the ground, the
        // split frame cuts it per pixel instead of per sample (a handful of pixels).
        let (_, over1) = max_diff(&split, &one, 1);
        let (worst, over6) = max_diff(&split, &one, 6);
        assert!(
            over1 <= W as usize * H as usize / 100 && over6 <= 12,
            "transparent {transparent}: {over1} pixels differ by more than 1, {over6} by more than 6 (worst {worst})"
        );
        // The ground alone is shaded once a pixel either way: the same bytes but for the
        // resolve's rounding (a level, at a few pixels).
        let bare = r.render(&ground_frame(), &camera()).unwrap();
        r.split_frames = true;
        let bare_split = r.render(&ground_frame(), &camera()).unwrap();
        let (worst, over0) = max_diff(&bare, &bare_split, 0);
        assert!(
            worst <= 1 && over0 <= 20,
            "transparent {transparent}: {over0} pixels differ, by up to {worst}"
        );
    }
}

#[test]
fn a_split_frame_draws_its_region_where_it_lies_in_the_frame() {
    // 320×240, the actuator and its jet with the camera moved so that they sit in the middle
    // (region 70..262 × 79..143), then against the right edge (its region ends at the frame's,
    // 128..320), then across the left edge, the base partly out of the frame (0..192): the
    // region's pass must land its pixels where one multisampled pass puts them.
    let f = frame_with(40.0, Some(1.0));
    let (w, h) = (320, 240);
    let mut r = renderer(w, h);
    for shift in [
        Vec3::ZERO,
        Vec3::new(-0.04, 0.0, 0.02),
        Vec3::new(0.05, 0.03, -0.03),
    ] {
        let mut cam = camera();
        cam.target += shift;
        cam.position += shift;
        r.split_frames = true;
        let split = r.render(&f, &cam).unwrap();
        let region = r.last_region.expect("the actuator is overlaid");
        assert!(
            region.w * region.h < w * h / 2,
            "{shift}: region {region:?} is not much smaller than the frame"
        );
        assert!(region.x + region.w <= w && region.y + region.h <= h);
        r.split_frames = false;
        let one = r.render(&f, &cam).unwrap();
        assert_eq!(r.last_region, None);
        let (_, over1) = max_diff(&split, &one, 1);
        let (worst, over6) = max_diff(&split, &one, 6);
        assert!(
            over1 <= (w * h / 100) as usize && over6 <= 12,
            "{shift}: {over1} pixels differ by more than 1, {over6} by more than 6 (worst {worst})"
        );
    }
}

#[test]
fn renderer_is_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Renderer>();
}

/// `n` actuators of 8 segments in a row along Z, 30 mm apart, each bent differently.
fn row_of_actuators(n: usize) -> Frame {
    let mut f = Frame {
        ground_y: Some(0.0),
        ..Frame::default()
    };
    for i in 0..n {
        let z = -0.03 * i as f32;
        let bend = -60.0 + 120.0 * i as f32 / (n.max(2) - 1) as f32;
        let (segs, tip) = chain(Vec3::new(0.0, HEIGHT, z), SEGMENTS, bend);
        let s = if i % 2 == 0 { 1.0 } else { -1.0 };
        let j = jet(&segs, tip, s);
        f.bases.push(Cuboid {
            center: Vec3::new(-0.006, HEIGHT, z),
            rotation: straight(),
            half_extents: Vec3::new(0.006, 0.004, 0.008),
        });
        f.actuators.push(ActuatorView {
            segments: segs,
            jet: Some(j),
            counter_jet: None,
        });
    }
    f
}

fn time(r: &mut Renderer, f: &Frame, cam: &Camera, label: &str) {
    r.render(f, cam).expect("warm-up render");
    let n = 20;
    let start = std::time::Instant::now();
    for _ in 0..n {
        r.render(f, cam).expect("render");
    }
    let ms = start.elapsed().as_secs_f64() * 1000.0 / f64::from(n);
    eprintln!(
        "{}: 640x480, {label}: {ms:.1} ms per frame",
        r.adapter_info()
    );
}

/// Times 640x480 renders (4x MSAA, shadows); run with `--ignored --nocapture`.
#[test]
#[ignore]
fn time_640x480() {
    let mut r = renderer(640, 480);
    let mut one = frame(Some(1.0));
    one.overlay = vec!["t = 1.250 s".into(), "Q = 60.0 L/min".into()];
    time(&mut r, &one, &camera(), "1 actuator x 8 segments");
    let row = row_of_actuators(12);
    let cam = Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.05, HEIGHT, -0.165),
        0.2,
        Vec3::Y,
    );
    let _ = r
        .render(&row, &cam)
        .map(|img| img.save(std::env::temp_dir().join("render_test_row.png")));
    time(&mut r, &row, &cam, "12 actuators x 8 segments");
    let look = Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.02, 0.01, 0.005),
        0.09,
        Vec3::Y,
    );
    time(
        &mut r,
        &solids_scene(),
        &look,
        "3 solids, 4 legs, 1 actuator, trail",
    );
    let mut plain = renderer_with(RenderSettings {
        shadows: false,
        msaa: 1,
        ..settings(640, 480)
    });
    time(&mut plain, &row, &cam, "12 x 8, no shadows, no MSAA");
    let mut no_shadow = renderer_with(RenderSettings {
        shadows: false,
        ..settings(640, 480)
    });
    time(
        &mut no_shadow,
        &one,
        &camera(),
        "1 actuator, no shadows, MSAA 4",
    );
}

/// A box body on four short legs with an actuator on top, a sphere and a capsule object
/// and the body's curved trail.
fn solids_scene() -> Frame {
    let body_at = Vec3::new(0.045, 0.02, -0.01);
    let turn = Quat::from_rotation_y(0.35);
    let half = Vec3::new(0.03, 0.006, 0.02);
    let mut f = ground_frame();
    f.solids.push(SolidView {
        center: body_at,
        rotation: turn,
        shape: SolidShape::Box { half_extents: half },
        role: SolidRole::Body,
    });
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let corner = turn * Vec3::new(sx * (half.x - 0.005), 0.0, sz * (half.z - 0.005));
        f.bases.push(Cuboid {
            center: Vec3::new(body_at.x, 0.007, body_at.z) + corner,
            rotation: turn,
            half_extents: Vec3::new(0.003, 0.007, 0.003),
        });
    }
    let (segs, tip) = chain(Vec3::ZERO, SEGMENTS, 50.0);
    let mount = body_at + turn * Vec3::new(half.x, half.y + HALF_WIDTH, 0.0);
    let segments: Vec<Cuboid> = segs
        .iter()
        .map(|s| Cuboid {
            center: mount + turn * s.center * 0.6,
            rotation: turn * s.rotation,
            half_extents: s.half_extents * 0.6,
        })
        .collect();
    let j = jet(&segments, mount + turn * tip * 0.6, 1.0);
    f.actuators.push(ActuatorView {
        segments,
        jet: Some(JetView {
            length: 0.02,
            radius: 0.007,
            ..j
        }),
        counter_jet: None,
    });
    f.solids.push(SolidView {
        center: Vec3::new(0.115, 0.012, 0.03),
        rotation: Quat::IDENTITY,
        shape: SolidShape::Sphere { radius: 0.012 },
        role: SolidRole::Object,
    });
    f.solids.push(SolidView {
        center: Vec3::new(-0.005, 0.006, 0.045),
        rotation: Quat::from_rotation_y(-0.8),
        shape: SolidShape::Capsule {
            radius: 0.006,
            half_length: 0.012,
        },
        role: SolidRole::Object,
    });
    // The body's path so far: a bend towards where it stands now.
    f.trail = (0..=80)
        .map(|i| {
            let t = i as f32 / 80.0;
            Vec3::new(
                -0.09 + 0.135 * t,
                0.0,
                0.06 * (1.0 - t) * (1.0 - t) - 0.01 + 0.03 * (std::f32::consts::PI * t).sin(),
            )
        })
        .collect();
    f.overlay = vec!["t = 2.000 s".into()];
    f
}

/// Writes /tmp/solids_look.png, /tmp/solids_look_dark.png and /tmp/solids_look_back.png
/// (640x480); run with `--ignored`.
#[test]
#[ignore]
fn save_solids_look() {
    let f = solids_scene();
    let cam = Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.02, 0.01, 0.005),
        0.09,
        Vec3::Y,
    );
    // From the other side too, where the shadows are not hidden behind what casts them.
    let back = Camera {
        position: cam.target + Vec3::new(-0.2, 0.18, 0.16),
        ..cam
    };
    for (theme, cam, name) in [
        (Theme::Light, cam, ""),
        (Theme::Dark, cam, "_dark"),
        (Theme::Light, back, "_back"),
    ] {
        let mut r = renderer_with(RenderSettings {
            theme,
            ..settings(640, 480)
        });
        r.render(&f, &cam)
            .expect("render")
            .save(format!("/tmp/solids_look{name}.png"))
            .expect("save");
    }
}

/// Writes figure renders (light and dark) to /tmp/render_light.png and
/// /tmp/render_dark.png; run with `--ignored`.
#[test]
#[ignore]
fn save_figures() {
    let mut f = frame_with(60.0, Some(1.0));
    f.overlay = vec!["t = 1.250 s".into(), "Q = 60.0 L/min".into()];
    for (theme, name) in [(Theme::Light, "light"), (Theme::Dark, "dark")] {
        let mut r = renderer_with(RenderSettings {
            theme,
            channel_tint: true,
            ..settings(480, 360)
        });
        let img = r.render(&f, &camera()).expect("render");
        img.save(format!("/tmp/render_{name}.png")).expect("save");
    }
    let mut r = renderer(480, 360);
    let row = row_of_actuators(12);
    let cam = Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.05, HEIGHT, -0.165),
        0.2,
        Vec3::Y,
    );
    r.render(&row, &cam)
        .expect("row")
        .save("/tmp/render_row.png")
        .expect("save");
    for (preset, name) in [(CameraPreset::Top, "top"), (CameraPreset::Side, "side")] {
        let cam = Camera::preset(preset, Vec3::new(0.045, HEIGHT, -0.01), 0.07, Vec3::Y);
        r.render(&f, &cam)
            .expect(name)
            .save(format!("/tmp/render_{name}.png"))
            .expect("save");
    }
}

// ---- Terrain: tilted ground, steps, heightfields, obstacles ----

use std::sync::Arc;

/// A square of half side `half` centred at `center`, tilted by `deg` about the world X axis
/// (rising towards −Z), counter-clockwise from above.
fn tilted_quad(center: Vec3, half: f32, deg: f32) -> TerrainPiece {
    let q = Quat::from_rotation_x(deg.to_radians());
    let corners = [(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)];
    TerrainPiece {
        positions: corners
            .iter()
            .map(|&(x, z)| center + q * Vec3::new(x * half, 0.0, z * half))
            .collect(),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        smooth: false,
        kind: TerrainKind::Ground,
    }
}

/// An axis-aligned box from `lo` to `hi`: 8 shared corners, 12 triangles wound outwards.
fn box_piece(lo: Vec3, hi: Vec3, kind: TerrainKind) -> TerrainPiece {
    let positions = super::terrain::corners((lo, hi)).to_vec();
    // Corner i has x from bit 0, y from bit 1, z from bit 2; each face as (a, b, c, d)
    // counter-clockwise from outside.
    let faces = [
        [1, 3, 7, 5], // +x
        [0, 4, 6, 2], // −x
        [2, 6, 7, 3], // +y
        [0, 1, 5, 4], // −y
        [4, 5, 7, 6], // +z
        [0, 2, 3, 1], // −z
    ];
    TerrainPiece {
        positions,
        triangles: faces
            .iter()
            .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
            .collect(),
        smooth: false,
        kind,
    }
}

/// `n` box steps standing on y = 0, climbing along +X from `x0`: step `i` covers
/// `x0 + i·run .. x0 + (i + 1)·run`, `(i + 1)·rise` high, `z0..z1` wide.
fn stairs(n: usize, x0: f32, run: f32, rise: f32, (z0, z1): (f32, f32)) -> Vec<TerrainPiece> {
    (0..n)
        .map(|i| {
            let x = x0 + i as f32 * run;
            box_piece(
                Vec3::new(x, 0.0, z0),
                Vec3::new(x + run, (i + 1) as f32 * rise, z1),
                TerrainKind::Ground,
            )
        })
        .collect()
}

/// A vertical cylinder standing on `base`: its side smooth (one piece), its caps flat (another).
fn cylinder(base: Vec3, radius: f32, height: f32, kind: TerrainKind) -> [TerrainPiece; 2] {
    let n = 32u32;
    let ring = |y: f32| {
        (0..n).map(move |i| {
            let a = std::f32::consts::TAU * i as f32 / n as f32;
            base + Vec3::new(radius * a.cos(), y, -radius * a.sin())
        })
    };
    // Bottom ring 0..n, top ring n..2n; angle grows counter-clockwise seen from above.
    let positions: Vec<Vec3> = ring(0.0).chain(ring(height)).collect();
    let side = (0..n)
        .flat_map(|i| {
            let j = (i + 1) % n;
            [[i, j, n + j], [i, n + j, n + i]]
        })
        .collect();
    let mut caps_pos = positions.clone();
    caps_pos.push(base + Vec3::Y * height);
    caps_pos.push(base);
    let (top, bottom) = (2 * n, 2 * n + 1);
    let caps = (0..n)
        .flat_map(|i| {
            let j = (i + 1) % n;
            [[top, n + i, n + j], [bottom, j, i]]
        })
        .collect();
    [
        TerrainPiece {
            positions,
            triangles: side,
            smooth: true,
            kind,
        },
        TerrainPiece {
            positions: caps_pos,
            triangles: caps,
            smooth: false,
            kind,
        },
    ]
}

/// A heightfield of `n` × `n` vertices over the square of half side `half` around `center`,
/// bumps of about `amp` (m) on it, counter-clockwise from above.
fn heightfield(center: Vec3, half: f32, n: u32, amp: f32, smooth: bool) -> TerrainPiece {
    let step = 2.0 * half / (n - 1) as f32;
    let mut positions = Vec::with_capacity((n * n) as usize);
    for i in 0..n {
        for j in 0..n {
            let (x, z) = (-half + i as f32 * step, -half + j as f32 * step);
            let (u, v) = (x / half, z / half);
            let y = amp
                * (0.55 * (7.0 * u + 0.3).sin() * (5.0 * v - 0.4).cos()
                    + 0.3 * (13.0 * u - 11.0 * v).sin()
                    + 0.15 * (23.0 * u + 17.0 * v + 1.0).sin());
            positions.push(center + Vec3::new(x, y, z));
        }
    }
    let at = |i: u32, j: u32| i * n + j;
    let mut triangles = Vec::new();
    for i in 0..n - 1 {
        for j in 0..n - 1 {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    TerrainPiece {
        positions,
        triangles,
        smooth,
        kind: TerrainKind::Ground,
    }
}

fn with_terrain(f: Frame, pieces: Vec<TerrainPiece>) -> Frame {
    Frame {
        terrain: Some(Arc::new(TerrainView { pieces })),
        ..f
    }
}

/// The tilted-ground scene: the actuator above a 8 m × 8 m plane tilted by `deg`, no flat
/// ground.
fn slope_frame(deg: f32) -> Frame {
    let mut f = frame(Some(1.0));
    f.ground_y = None;
    with_terrain(f, vec![tilted_quad(Vec3::new(0.045, 0.0, -0.01), 4.0, deg)])
}

/// Where the light ray through `p` meets the plane through `o` with unit normal `n`.
fn shadow_on_plane(p: Vec3, o: Vec3, n: Vec3) -> Vec3 {
    let light = Vec3::from(LIGHT_TOWARDS).normalize();
    p - light * ((p - o).dot(n) / light.dot(n))
}

/// The stair scene: three steps of 10 mm beside the actuator, on the ground plane.
fn stair_frame() -> Frame {
    with_terrain(frame(None), stairs(3, 0.02, 0.02, 0.01, (0.02, 0.06)))
}

/// From above, in front and behind the stair's foot (−X): the risers face it, and the steps'
/// shadows fall towards it.
fn stair_camera() -> Camera {
    let target = Vec3::new(0.045, 0.01, 0.02);
    Camera {
        position: target + Vec3::new(-0.11, 0.13, 0.15),
        target,
        up: Vec3::Y,
        fov_deg: 35.0,
        projection: Projection::Perspective,
    }
}

/// The obstacle scene: a box and a cylinder on the ground beside the actuator.
fn obstacle_pieces() -> Vec<TerrainPiece> {
    let mut pieces = vec![box_piece(
        Vec3::new(0.06, 0.0, 0.02),
        Vec3::new(0.085, 0.03, 0.045),
        TerrainKind::Obstacle,
    )];
    pieces.extend(cylinder(
        Vec3::new(0.0, 0.0, 0.04),
        0.012,
        0.025,
        TerrainKind::Obstacle,
    ));
    pieces
}

fn obstacle_camera() -> Camera {
    Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.04, 0.01, 0.02),
        0.075,
        Vec3::Y,
    )
}

/// Writes the terrain scenes (light and dark, 640x480) to /tmp/terrain_*.png; run with
/// `--ignored`.
#[test]
#[ignore]
fn save_terrain_look() {
    let bumps = {
        let mut f = frame(Some(1.0));
        f.ground_y = None;
        with_terrain(
            f,
            vec![heightfield(
                Vec3::new(0.045, 0.0, -0.01),
                0.12,
                60,
                0.004,
                true,
            )],
        )
    };
    let rough = {
        let mut f = frame(Some(1.0));
        f.ground_y = None;
        with_terrain(
            f,
            vec![heightfield(
                Vec3::new(0.045, -0.004, -0.01),
                0.12,
                90,
                0.01,
                true,
            )],
        )
    };
    let row = with_terrain(
        frame(Some(1.0)),
        (0..10)
            .map(|i| {
                let x = -0.12 + 0.04 * i as f32;
                box_piece(
                    Vec3::new(x, 0.0, 0.03),
                    Vec3::new(x + 0.015, 0.02, 0.045),
                    TerrainKind::Obstacle,
                )
            })
            .collect(),
    );
    let wide = Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.045, 0.0, 0.0),
        0.16,
        Vec3::Y,
    );
    let wide_back = Camera {
        position: wide.target + Vec3::new(-0.3, 0.35, -0.35),
        ..wide
    };
    let scenes = [
        ("row", row.clone(), wide),
        ("row_back", row, wide_back),
        ("slope10", slope_frame(10.0), camera()),
        ("slope30_away", slope_frame(-30.0), camera()),
        ("rough", rough, camera()),
        ("slope30", slope_frame(30.0), camera()),
        ("stairs", stair_frame(), stair_camera()),
        ("bumps", bumps, camera()),
        (
            "obstacles",
            with_terrain(frame(Some(1.0)), obstacle_pieces()),
            obstacle_camera(),
        ),
    ];
    for theme in [Theme::Light, Theme::Dark] {
        let mut r = renderer_with(RenderSettings {
            theme,
            ..settings(640, 480)
        });
        for (name, f, cam) in &scenes {
            let suffix = if theme == Theme::Dark { "_dark" } else { "" };
            r.render(f, cam)
                .expect("render")
                .save(format!("/tmp/terrain_{name}{suffix}.png"))
                .expect("save");
        }
    }
}

fn red(p: &image::Rgba<u8>) -> i32 {
    i32::from(p[0])
}

#[test]
fn a_tilted_ground_draws_where_it_lies_and_takes_the_actuators_shadow() {
    let mut on = renderer(W, H);
    let mut off = renderer_with(RenderSettings {
        shadows: false,
        ..settings(W, H)
    });
    let f = slope_frame(10.0);
    let a = on.render(&f, &camera()).expect("slope");
    let b = off.render(&f, &camera()).expect("slope, no shadows");
    let bare = on
        .render(
            &Frame {
                terrain: None,
                ..f.clone()
            },
            &camera(),
        )
        .expect("no terrain");
    let _ = a.save(std::env::temp_dir().join("render_test_slope.png"));
    let o = Vec3::new(0.045, 0.0, -0.01);
    let tilt = Quat::from_rotation_x(10f32.to_radians());
    let n = tilt * Vec3::Y;
    // Points of the plane clear of the actuator: the ground's light grey there, the
    // background without the terrain.
    for (x, z) in [(0.07, 0.04), (-0.03, 0.04), (0.09, -0.05), (0.0, -0.06)] {
        let (px, py) = project(o + tilt * Vec3::new(x, 0.0, z));
        let (p, q) = (a.get_pixel(px, py), bare.get_pixel(px, py));
        assert_eq!(*q, WHITE, "({x}, {z}) without terrain");
        assert!(
            (15..120).contains(&diff(p, &WHITE)) && (i32::from(p[0]) - i32::from(p[2])).abs() < 12,
            "plane point ({x}, {z}) at ({px},{py}) is {p:?}"
        );
    }
    // The actuator's shadow falls on the plane.
    let mut darker = 0;
    for s in 2..6 {
        let g = shadow_on_plane(f.actuators[0].segments[s].center, o, n);
        let (x, y) = project(g);
        if red(b.get_pixel(x, y)) - red(a.get_pixel(x, y)) > 25 {
            darker += 1;
        }
    }
    assert!(darker >= 3, "only {darker} of 4 shadow points are darker");
    // And the actuator is drawn over it.
    let (x, y) = project(segment_top(&f, 3));
    let p = a.get_pixel(x, y);
    assert!(p[0] > p[2] + 30, "{p:?}");
}

#[test]
fn steps_show_grid_lines_on_their_risers_and_cast_shadows() {
    let (w, h) = (320, 240);
    let mut on = renderer(w, h);
    let mut off = renderer_with(RenderSettings {
        shadows: false,
        ..settings(w, h)
    });
    let (f, cam) = (stair_frame(), stair_camera());
    let a = on.render(&f, &cam).expect("stairs");
    let b = off.render(&f, &cam).expect("stairs, no shadows");
    let ground = on.render(&frame(None), &cam).expect("no stairs");
    let _ = a.save(std::env::temp_dir().join("render_test_stairs.png"));
    let project = |p: Vec3| project_with(&cam, w, h, p);
    // The top step's riser (facing −X, towards the camera), between the tread below it
    // (y = 0.02) and its own (0.03), across the stair (z = 0.02..0.06): unlit by the sun, far
    // darker than the background and the ground it stands on, and crossed by the grid's
    // lines at z = 0.03, 0.04, 0.05 (seen as dips in a row across it).
    let row: Vec<i32> = (0..=72)
        .map(|k| {
            let z = 0.022 + 0.036 * k as f32 / 72.0;
            let (x, y) = project(Vec3::new(0.0599, 0.025, z));
            let p = a.get_pixel(x, y);
            assert!(diff(p, &WHITE) > 120, "riser at z = {z}: {p:?}");
            assert!(
                diff(p, ground.get_pixel(x, y)) > 60,
                "riser at z = {z}: {p:?}"
            );
            red(p)
        })
        .collect();
    let (lo, hi) = (row.iter().min().unwrap(), row.iter().max().unwrap());
    assert!(hi - lo >= 10, "no grid lines on the riser: {row:?}");
    // A cell's middle against the major line at z = 0.05.
    let at = |z: f32| {
        red(a.get_pixel(
            project(Vec3::new(0.0599, 0.025, z)).0,
            project(Vec3::new(0.0599, 0.025, z)).1,
        ))
    };
    assert!(at(0.045) - at(0.05) >= 8, "{} vs {}", at(0.045), at(0.05));
    // Each riser's shadow: on the ground before the first step, on the treads before the
    // others (the light comes from +X), only with shadows on.
    for step in 0..3 {
        let x = 0.02 + 0.02 * step as f32;
        let riser_middle = Vec3::new(x, 0.01 * step as f32 + 0.005, 0.045);
        let floor = Vec3::new(0.0, 0.01 * step as f32, 0.0);
        let g = shadow_on_plane(riser_middle, floor, Vec3::Y);
        let (px, py) = project(g);
        let (pa, pb) = (a.get_pixel(px, py), b.get_pixel(px, py));
        assert!(
            red(pb) - red(pa) > 25,
            "step {step}: shadowed {pa:?}, unshadowed {pb:?}"
        );
    }
}

#[test]
fn a_smooth_heightfield_covers_its_ground_and_differs_from_a_faceted_one() {
    let mut r = renderer(W, H);
    let center = Vec3::new(0.045, 0.0, -0.01);
    let mut f = frame(None);
    f.ground_y = None;
    let smooth = with_terrain(f.clone(), vec![heightfield(center, 0.06, 24, 0.004, true)]);
    let faceted = with_terrain(f, vec![heightfield(center, 0.06, 24, 0.004, false)]);
    let a = r.render(&smooth, &camera()).expect("smooth");
    let b = r.render(&faceted, &camera()).expect("faceted");
    let _ = a.save(std::env::temp_dir().join("render_test_bumps.png"));
    let _ = b.save(std::env::temp_dir().join("render_test_bumps_faceted.png"));
    // Inside the field, clear of the actuator: terrain; outside it: the background.
    let piece = &smooth.terrain.as_ref().unwrap().pieces[0];
    for (i, j) in [(3, 3), (3, 20), (20, 20), (12, 20)] {
        let p = piece.positions[i * 24 + j];
        let (x, y) = project(p);
        let px = a.get_pixel(x, y);
        assert!(diff(px, &WHITE) > 12 && px[3] == 255, "{p}: {px:?}");
    }
    let (x, y) = project(center + Vec3::new(-0.075, 0.0, -0.075));
    assert_eq!(*a.get_pixel(x, y), WHITE);
    // Faceted, each triangle shades flat: many pixels differ.
    let (_, over) = max_diff(&a, &b, 3);
    assert!(
        over > 300,
        "only {over} pixels differ between smooth and faceted"
    );
}

#[test]
fn obstacles_have_their_own_colour_and_cast_shadows_on_the_ground() {
    let cam = Camera::preset(
        CameraPreset::Top,
        Vec3::new(0.045, 0.0, 0.02),
        0.06,
        Vec3::Y,
    );
    let project = |p: Vec3| project_with(&cam, W, H, p);
    let f = with_terrain(ground_frame(), obstacle_pieces());
    // Points of the box's top (0.06..0.085 × 0.02..0.045, 30 mm high) and the cylinder's (at
    // (0, 0.04), r 12 mm, 25 mm high), clear of the grid's lines.
    // With each, a point whose shadow falls on the ground clear of it: the box's top centre,
    // and a point halfway up the cylinder's side away from the light.
    let tops = [
        (
            Vec3::new(0.0725, 0.03, 0.0325),
            Vec3::new(0.0725, 0.03, 0.0325),
        ),
        (
            Vec3::new(0.004, 0.025, 0.045),
            Vec3::new(-0.0072, 0.0125, 0.0304),
        ),
    ];
    for theme in [Theme::Light, Theme::Dark] {
        let mut on = renderer_with(RenderSettings {
            theme,
            ..settings(W, H)
        });
        let mut off = renderer_with(RenderSettings {
            theme,
            shadows: false,
            ..settings(W, H)
        });
        let a = on.render(&f, &cam).expect("obstacles");
        let b = off.render(&f, &cam).expect("obstacles, no shadows");
        let ground = on.render(&ground_frame(), &cam).expect("ground");
        let _ = a.save(std::env::temp_dir().join(format!("render_test_obstacles_{theme:?}.png")));
        for (top, caster) in tops {
            let (x, y) = project(top);
            let (p, g) = (a.get_pixel(x, y), ground.get_pixel(x, y));
            assert!(
                diff(p, g) > 40,
                "{theme:?} {top}: {p:?} looks like the ground {g:?}"
            );
            // Slate blue: blue above red.
            assert!(
                i32::from(p[2]) > i32::from(p[0]) + 15,
                "{theme:?} {top}: {p:?}"
            );
            // Its shadow on the ground, only with shadows on.
            let (sx, sy) = project(shadow_on_plane(caster, Vec3::ZERO, Vec3::Y));
            let (pa, pb) = (a.get_pixel(sx, sy), b.get_pixel(sx, sy));
            let by = if theme == Theme::Light { 25 } else { 6 };
            assert!(
                red(pb) - red(pa) > by,
                "{theme:?} {top}: shadowed {pa:?}, unshadowed {pb:?}"
            );
        }
        // Far from them, the ground is untouched.
        let (x, y) = project(Vec3::new(0.03, 0.0, -0.02));
        assert!(diff(a.get_pixel(x, y), ground.get_pixel(x, y)) <= 3);
    }
}

#[test]
fn bad_terrain_is_a_bad_frame_not_a_panic() {
    let mut r = renderer(32, 24);
    let good = obstacle_pieces();
    let mut out_of_range = good.clone();
    out_of_range[1].triangles[5][2] = out_of_range[1].positions.len() as u32;
    let mut nan = good.clone();
    nan[2].positions[7].y = f32::NAN;
    let mut inf = good.clone();
    inf[0].positions[0].x = f32::INFINITY;
    for (pieces, want) in [
        (out_of_range, "terrain piece 1: triangle 5"),
        (nan, "terrain piece 2: vertex 7"),
        (inf, "terrain piece 0: vertex 0"),
    ] {
        match r.render(&with_terrain(frame(None), pieces), &camera()) {
            Err(RenderError::BadFrame { reason }) => {
                assert!(reason.contains(want) && !reason.contains('\n'), "{reason}")
            }
            other => panic!("{want}: {other:?}"),
        }
    }
    // The renderer goes on: with good terrain, and with none.
    r.render(&with_terrain(frame(None), good), &camera())
        .expect("good terrain");
    r.render(&frame(None), &camera()).expect("no terrain");
}

#[test]
fn terrain_is_built_once_per_arc_and_renders_deterministically() {
    let mut r = renderer(W, H);
    let plain = r.render(&frame(Some(1.0)), &camera()).expect("plain");
    let f = with_terrain(frame(Some(1.0)), obstacle_pieces());
    let first = r.render(&f, &camera()).expect("first");
    let arc = f.terrain.clone().unwrap();
    assert!(r.terrain.as_ref().is_some_and(|t| t.is(&arc)));
    // Another frame sharing the Arc reuses the buffers; the same bytes.
    let again = r.render(&f.clone(), &camera()).expect("again");
    assert!(r.terrain.as_ref().is_some_and(|t| t.is(&arc)));
    assert!(again.as_raw() == first.as_raw());
    // Equal terrain in a new Arc is rebuilt, to the same bytes.
    let copy = with_terrain(frame(Some(1.0)), obstacle_pieces());
    let rebuilt = r.render(&copy, &camera()).expect("copy");
    assert!(!r.terrain.as_ref().unwrap().is(&arc));
    assert!(rebuilt.as_raw() == first.as_raw());
    assert!(first.as_raw() != plain.as_raw());
    // A frame without terrain, or with an empty one, draws as before the terrain came.
    let after = r.render(&frame(Some(1.0)), &camera()).expect("after");
    assert!(after.as_raw() == plain.as_raw());
    let empty = with_terrain(frame(Some(1.0)), Vec::new());
    assert!(r.render(&empty, &camera()).unwrap().as_raw() == plain.as_raw());
    let hollow = with_terrain(
        frame(Some(1.0)),
        vec![TerrainPiece {
            positions: vec![Vec3::ZERO],
            triangles: Vec::new(),
            smooth: true,
            kind: TerrainKind::Obstacle,
        }],
    );
    assert!(r.render(&hollow, &camera()).unwrap().as_raw() == plain.as_raw());
    // Another renderer gives the same bytes.
    let mut other = renderer(W, H);
    assert!(other.render(&f, &camera()).unwrap().as_raw() == first.as_raw());
}

#[test]
fn transparent_background_keeps_terrain_opaque_and_fades_it_out() {
    let mut r = renderer_with(RenderSettings {
        transparent: true,
        ..settings(W, H)
    });
    // A level ground quad of 8 m fades out as the ground plane does: seen low, towards the
    // horizon, the same alpha everywhere, and the same colours but for the shadow lookup's
    // lift (a level or so).
    let o = Vec3::new(0.045, 0.0, -0.01);
    let cam = Camera {
        position: o + Vec3::new(0.0, 0.03, 0.2),
        target: o,
        up: Vec3::Y,
        fov_deg: 35.0,
        projection: Projection::Perspective,
    };
    let mut plane = frame(None);
    let level = with_terrain(
        Frame {
            ground_y: None,
            ..plane.clone()
        },
        vec![tilted_quad(o, 4.0, 0.0)],
    );
    plane.ground_y = Some(0.0);
    let a = r.render(&level, &cam).expect("transparent level quad");
    let b = r.render(&plane, &cam).expect("transparent ground plane");
    let _ = a.save(std::env::temp_dir().join("render_test_level_transparent.png"));
    let (mut fading, mut other) = (0, 0);
    for (p, q) in a.pixels().zip(b.pixels()) {
        assert!(
            (i32::from(p[3]) - i32::from(q[3])).abs() <= 1,
            "{p:?} vs {q:?}"
        );
        fading += usize::from(p[3] > 0 && p[3] < 250);
        // The shadow map is fitted wider with terrain: soft edges move a little.
        other += usize::from(p[3] == 255 && diff(p, q) > 9);
    }
    assert!(fading > 200, "only {fading} pixels fade");
    assert!(other < (W * H / 50) as usize, "{other} pixels differ");
    assert_eq!(a.get_pixel(0, 0)[3], 0, "the sky");
    let (x, y) = project_with(&cam, W, H, o + Vec3::new(0.0, 0.0, 0.05));
    assert_eq!(a.get_pixel(x, y)[3], 255);
    // Obstacles are opaque too.
    let g = with_terrain(ground_frame(), obstacle_pieces());
    let img = r.render(&g, &camera()).expect("transparent obstacles");
    let (x, y) = project(Vec3::new(0.0725, 0.03, 0.0325));
    assert_eq!(img.get_pixel(x, y)[3], 255);
}

#[test]
fn terrain_in_a_split_frame_matches_one_multisampled_pass() {
    // An obstacle beside the actuator and one sunk half into the ground (the ground's depth
    // hides its lower half in one pass, the split pass drops it in the shader): drawn in the
    // split frame's multisampled region, which holds them.
    let mut pieces = vec![box_piece(
        Vec3::new(0.05, 0.0, 0.015),
        Vec3::new(0.065, 0.012, 0.03),
        TerrainKind::Obstacle,
    )];
    pieces.push(box_piece(
        Vec3::new(0.02, -0.006, 0.01),
        Vec3::new(0.03, 0.006, 0.02),
        TerrainKind::Ground,
    ));
    let f = with_terrain(frame_with(40.0, Some(1.0)), pieces);
    let (w, h) = (320, 240);
    let cam = Camera::preset(
        CameraPreset::ThreeQuarter,
        Vec3::new(0.045, HEIGHT, -0.01),
        0.12,
        Vec3::Y,
    );
    for transparent in [false, true] {
        let mut r = renderer_with(RenderSettings {
            transparent,
            ..settings(w, h)
        });
        let split = r.render(&f, &cam).unwrap();
        let region = r.last_region.expect("split");
        assert!(region.w * region.h <= w * h / 2, "{region:?}");
        r.split_frames = false;
        let one = r.render(&f, &cam).unwrap();
        let (_, over1) = max_diff(&split, &one, 1);
        let (worst, over6) = max_diff(&split, &one, 6);
        assert!(
            over1 <= (w * h / 100) as usize && over6 <= 24,
            "transparent {transparent}: {over1} pixels differ by more than 1, {over6} by more than 6 (worst {worst})"
        );
    }
    // Terrain over most of the frame: one multisampled pass.
    let mut r = renderer(w, h);
    let field = with_terrain(
        frame(Some(1.0)),
        vec![heightfield(
            Vec3::new(0.045, 0.0, -0.01),
            0.3,
            40,
            0.003,
            true,
        )],
    );
    r.render(&field, &cam).unwrap();
    assert_eq!(r.last_region, None);
}

/// Times 640x480 renders of the actuator over a 200 × 200 heightfield (79 202 triangles)
/// against the same frame on the flat ground; run with `--ignored --nocapture`.
#[test]
#[ignore]
fn time_terrain() {
    let mut r = renderer(640, 480);
    let mut flat = frame(Some(1.0));
    flat.overlay = vec!["t = 1.250 s".into()];
    let mut field = flat.clone();
    field.ground_y = None;
    let field = with_terrain(
        field,
        vec![heightfield(
            Vec3::new(0.045, 0.0, -0.01),
            0.5,
            200,
            0.004,
            true,
        )],
    );
    time(&mut r, &flat, &camera(), "1 actuator on the flat ground");
    let colors = super::terrain::TerrainColors {
        ground: [0.8; 3],
        obstacle: [0.3; 3],
    };
    let start = std::time::Instant::now();
    let built = super::terrain::build(field.terrain.as_ref().unwrap(), &colors);
    eprintln!(
        "building its {} vertices, {} triangles and {} tiles on the CPU (once per Arc): {:.1} ms",
        built.mesh.vertices.len(),
        built.mesh.indices.len() / 3,
        built.tiles.len(),
        start.elapsed().as_secs_f64() * 1000.0
    );
    let start = std::time::Instant::now();
    r.render(&field, &camera()).expect("first terrain frame");
    eprintln!(
        "first frame with the 200x200 heightfield (built, uploaded): {:.1} ms",
        start.elapsed().as_secs_f64() * 1000.0
    );
    time(
        &mut r,
        &field,
        &camera(),
        "1 actuator on a 200x200 heightfield",
    );
    let _ = r
        .render(&field, &camera())
        .map(|img| img.save("/tmp/terrain_heightfield_200.png"));
    time(
        &mut r,
        &flat,
        &camera(),
        "1 actuator on the flat ground (again)",
    );
    let level = with_terrain(
        Frame {
            ground_y: None,
            ..flat.clone()
        },
        vec![tilted_quad(Vec3::new(0.045, 0.0, -0.01), 4.0, 0.0)],
    );
    time(
        &mut r,
        &level,
        &camera(),
        "1 actuator on a level 8 m quad (2 triangles)",
    );
    let mut no_shadow = renderer_with(RenderSettings {
        shadows: false,
        ..settings(640, 480)
    });
    time(&mut no_shadow, &field, &camera(), "heightfield, no shadows");
    time(&mut no_shadow, &level, &camera(), "level quad, no shadows");
    let mut one = renderer_with(RenderSettings {
        msaa: 1,
        ..settings(640, 480)
    });
    time(&mut one, &field, &camera(), "heightfield, no MSAA");
    time(&mut one, &flat, &camera(), "flat ground, no MSAA");
}

/// Marks: a dot where its point projects and an arrow along its line, in their colours, over
/// the actuator (no depth test), with one multisampled pass or the split one, in perspective
/// and orthographic; every pixel away from them as without marks, and the frame drawn without
/// marks afterwards the same bytes as before (nothing of them stays in the renderer).
#[test]
fn marks_draw_where_they_project_and_nowhere_else() {
    const DOT: [u8; 3] = [210, 0, 210];
    const LINE: [u8; 3] = [20, 40, 200];
    let mut base = frame(Some(1.0));
    base.ground_y = Some(0.0);
    // A point on top of a segment (hidden by nothing, but over the shaded actuator) and a line
    // beside the actuator, on the ground.
    let on_top = segment_top(&base, 4);
    let (from, to) = (Vec3::new(0.02, 0.0, 0.04), Vec3::new(0.07, 0.0, 0.04));
    let mut marked = base.clone();
    marked.marks = vec![
        crate::frame::Mark::Dot {
            at: on_top,
            color: DOT,
        },
        crate::frame::Mark::Line {
            from,
            to,
            color: LINE,
            arrow: true,
        },
    ];
    let ortho = Camera {
        projection: Projection::Orthographic { height: 0.12 },
        ..camera()
    };
    for msaa in [1, 4] {
        for cam in [camera(), ortho] {
            let mut r = renderer_with(RenderSettings {
                msaa,
                ..settings(W, H)
            });
            let plain = r.render(&base, &cam).expect("render");
            let img = r.render(&marked, &cam).expect("render with marks");
            let near = |p: &image::Rgba<u8>, c: [u8; 3]| {
                (0..3).all(|i| (i32::from(p[i]) - i32::from(c[i])).abs() <= 2)
            };
            // The projected point's pixel or a neighbour (a 1.5 px line may straddle two).
            let hit = |x: u32, y: u32, c: [u8; 3]| {
                (x.saturating_sub(1)..=x + 1)
                    .any(|i| (y.saturating_sub(1)..=y + 1).any(|j| near(img.get_pixel(i, j), c)))
            };
            let (x, y) = project_with(&cam, W, H, on_top);
            assert!(
                hit(x, y, DOT),
                "msaa {msaa}, {:?}: the dot's pixel is {:?}",
                cam.projection,
                img.get_pixel(x, y)
            );
            let (x, y) = project_with(&cam, W, H, from.lerp(to, 0.4));
            assert!(
                hit(x, y, LINE),
                "msaa {msaa}, {:?}: the line's pixel is {:?}",
                cam.projection,
                img.get_pixel(x, y)
            );
            // Everything more than 12 px from both marks is untouched.
            let marks_px: Vec<Vec2> = [on_top, from, to]
                .iter()
                .map(|p| {
                    let (x, y) = project_with(&cam, W, H, *p);
                    Vec2::new(x as f32, y as f32)
                })
                .collect();
            let (a, b) = (marks_px[1], marks_px[2]);
            for (x, y, p) in img.enumerate_pixels() {
                let q = Vec2::new(x as f32, y as f32);
                let t = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                let far =
                    (q - marks_px[0]).length() > 12.0 && (q - (a + (b - a) * t)).length() > 12.0;
                if far {
                    assert_eq!(p, plain.get_pixel(x, y), "msaa {msaa}: ({x}, {y}) changed");
                }
            }
            let again = r.render(&base, &cam).expect("render");
            assert!(again.as_raw() == plain.as_raw(), "marks left a trace");
        }
    }
}
