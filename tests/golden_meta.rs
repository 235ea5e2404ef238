//! Contract: the default bounds of `jetflex::compare` tell rendering noise from a real change.
//! The noise between two machines (the committed references against the second machine's
//! renders of the same frames, both ways) passes; every defect below, rendered here, fails
//! against both machines' references. The tables and margins are printed (`cargo test --release
//! golden_meta -- --nocapture`), and the manual's meta-test table (docs/src/golden.md) holds them.

use image::RgbaImage;
use jetflex::compare::{Bounds, Comparison, DEFAULT_MAX_PIXELS, DEFAULT_TOLERANCE, FlipBounds};
use jetflex::render::{Frame, RenderSettings, Renderer};

use crate::common::{load, root};
use crate::golden::{
    NAMES, compare, frame, golden_dir, other_machine_dir, read, settings, three_quarter,
};

/// Which machine made a reference.
const MACHINES: [&str; 2] = ["committed", "AMD EPYC"];

fn references(name: &str) -> [RgbaImage; 2] {
    [
        read(&golden_dir().join(format!("{name}.png"))),
        read(&other_machine_dir().join(format!("{name}.png"))),
    ]
}

fn row(c: &Comparison) -> String {
    format!(
        "{:>5} px beyond, max {:>3} levels, {:>5} differ, FLIP {:.4}",
        c.pixels.changed, c.pixels.max_level, c.pixels.differing, c.flip.mean
    )
}

#[test]
fn golden_references_from_two_machines_pass_against_each_other() {
    // Pure images, no GPU: each machine's render of the 13 frames against the other's.
    let (mut worst_level, mut worst_changed) = (0u8, 0u32);
    for name in NAMES {
        let [committed, amd] = references(name);
        for (label, a, b) in [
            ("committed vs AMD", &committed, &amd),
            ("AMD vs committed", &amd, &committed),
        ] {
            let c = compare(a, b);
            eprintln!("{name:>16} {label}: {}", row(&c));
            assert!(
                c.matches(FlipBounds::default()),
                "{name}: {label}: {}",
                c.summary(FlipBounds::default())
            );
            worst_level = worst_level.max(c.pixels.max_level);
            worst_changed = worst_changed.max(c.pixels.changed);
        }
    }
    eprintln!(
        "worst noise: {worst_level} levels (tolerance {DEFAULT_TOLERANCE}), {worst_changed} pixels beyond it (budget {DEFAULT_MAX_PIXELS})"
    );
    // The manual's figures (docs/src/golden.md, docs/src/render-tests-ci.md): at most 2 levels of noise, none of it beyond the tolerance.
    assert!(
        worst_level <= 2,
        "the manual: the noise is at most 2 levels ({worst_level})"
    );
    assert_eq!(
        worst_changed, 0,
        "the manual: no noise pixel beyond the tolerance"
    );
    // The references really are another machine's: identical images would test nothing.
    let [a, b] = references("model_d_0p3s");
    assert!(compare(&a, &b).pixels.differing > 1000);
}

/// `img` with the pixels where `mask` is opaque shifted by 16 levels in red (down where red is
/// bright, up where it is dark): the actuator's colour changed by 16 levels.
fn recoloured(img: &RgbaImage, mask: &RgbaImage) -> RgbaImage {
    let mut out = img.clone();
    for (p, m) in out.pixels_mut().zip(mask.pixels()) {
        if m[3] == 255 {
            p[0] = if p[0] >= 128 { p[0] - 16 } else { p[0] + 16 };
        }
    }
    out
}

/// `img` with the 6×6 block of opaque `mask` pixels nearest the mask's centroid taken from
/// `behind` (the frame drawn without the actuator): a piece of the actuator missing.
fn holed(img: &RgbaImage, mask: &RgbaImage, behind: &RgbaImage) -> RgbaImage {
    let inside = |x: u32, y: u32| mask.get_pixel(x, y)[3] == 255;
    let (mut sx, mut sy, mut n) = (0f64, 0f64, 0f64);
    for (x, y, _) in mask.enumerate_pixels().filter(|(x, y, _)| inside(*x, *y)) {
        (sx, sy, n) = (sx + f64::from(x), sy + f64::from(y), n + 1.0);
    }
    assert!(n > 100.0, "the actuator covers {n} pixels");
    let (cx, cy) = (sx / n, sy / n);
    let (w, h) = mask.dimensions();
    let block = (0..h - 6)
        .flat_map(|y| (0..w - 6).map(move |x| (x, y)))
        .filter(|&(x, y)| (0..6).all(|dy| (0..6).all(|dx| inside(x + dx, y + dy))))
        .min_by(|a, b| {
            let d = |p: &(u32, u32)| (f64::from(p.0) + 2.5 - cx).hypot(f64::from(p.1) + 2.5 - cy);
            d(a).total_cmp(&d(b))
        })
        .expect("a 6×6 block inside the actuator");
    let mut out = img.clone();
    for dy in 0..6 {
        for dx in 0..6 {
            let (x, y) = (block.0 + dx, block.1 + dy);
            out.put_pixel(x, y, *behind.get_pixel(x, y));
        }
    }
    out
}

#[test]
fn golden_meta_every_defect_fails_against_both_machines_references() {
    // Base: the `channel_tint` golden (Model D's geometry bent 0.6 rad, jet on, tint on), and
    // the physics golden for the overlay. Each defect is rendered here and compared with both
    // machines' reference of its base.
    let tinted = RenderSettings {
        channel_tint: true,
        ..settings()
    };
    let camera = three_quarter();
    let intact = frame(0.6, Some(1.0), true);
    let mut r = Renderer::new(tinted.clone()).expect("a graphics adapter (run scripts/setup)");
    let render = |r: &mut Renderer, f: &Frame| r.render(f, &camera).unwrap();
    let base = render(&mut r, &intact);
    let again = render(&mut r, &intact);
    assert!(
        base == again,
        "a re-render on one adapter is byte-identical"
    );

    let mut defects: Vec<(&str, &str, RgbaImage)> = Vec::new();
    let mut f = intact.clone();
    if let Some(j) = f.actuators[0].jet.as_mut() {
        j.length *= 0.5;
    }
    defects.push(("half a jet", "channel_tint", render(&mut r, &f)));
    let mut f = intact.clone();
    f.actuators[0].segments.remove(3);
    defects.push(("one segment missing", "channel_tint", render(&mut r, &f)));
    let mut f = intact.clone();
    f.actuators[0].jet = None;
    defects.push(("the jet removed", "channel_tint", render(&mut r, &f)));
    defects.push((
        "a pose 0.1 rad off",
        "channel_tint",
        render(&mut r, &frame(0.7, Some(1.0), true)),
    ));
    defects.push((
        "a pose 0.02 rad off",
        "channel_tint",
        render(&mut r, &frame(0.62, Some(1.0), true)),
    ));
    for (name, s) in [
        (
            "MSAA off",
            RenderSettings {
                msaa: 1,
                ..tinted.clone()
            },
        ),
        ("the channel tint toggled", settings()),
        (
            "the shadow missing",
            RenderSettings {
                shadows: false,
                ..tinted.clone()
            },
        ),
    ] {
        let mut other = Renderer::new(s).unwrap();
        defects.push((name, "channel_tint", render(&mut other, &intact)));
    }
    // The actuator's own pixels: drawn alone, without base, ground or jet, on transparency.
    let mut alone = intact.clone();
    alone.bases.clear();
    alone.ground_y = None;
    alone.actuators[0].jet = None;
    let mask = render(
        &mut Renderer::new(RenderSettings {
            transparent: true,
            ..tinted.clone()
        })
        .unwrap(),
        &alone,
    );
    let mut without = intact.clone();
    without.actuators[0].segments.clear();
    let behind = render(&mut r, &without);
    defects.push((
        "the actuator's colour 16 levels off",
        "channel_tint",
        recoloured(&base, &mask),
    ));
    defects.push((
        "a 6×6-pixel piece of the actuator missing",
        "channel_tint",
        holed(&base, &mask, &behind),
    ));
    // The overlay, on the physics golden.
    let s = crate::common::rapier_chain(load(
        &root().join("scenes/model_d.toml"),
        None,
        None,
        Some(0.3),
    ));
    let run = jetflex::run::simulate(&s, true, &mut |_, _| {}).unwrap();
    let mut f = run.frames.last().unwrap().clone();
    let mut plain = Renderer::new(settings()).unwrap();
    f.overlay = vec![format!("t = {:.2} s", f.time)];
    let with_overlay = plain.render(&f, &s.render.camera).unwrap();
    f.overlay.clear();
    let without_overlay = plain.render(&f, &s.render.camera).unwrap();

    // The intact frames pass against both machines' references.
    for (name, img) in [("channel_tint", &base), ("model_d_0p3s", &with_overlay)] {
        for (machine, reference) in MACHINES.iter().zip(references(name)) {
            let c = compare(&reference, img);
            eprintln!("intact {name} vs {machine}: {}", row(&c));
            assert!(
                c.matches(FlipBounds::default()),
                "intact {name} vs {machine}"
            );
        }
    }
    defects.push(("the overlay text missing", "model_d_0p3s", without_overlay));

    let mut mildest: Option<(u32, &str)> = None;
    eprintln!("| defect | {} | {} |", MACHINES[0], MACHINES[1]);
    for (name, base_name, img) in &defects {
        let cs: Vec<Comparison> = references(base_name)
            .iter()
            .map(|reference| compare(reference, img))
            .collect();
        eprintln!("| {name} | {} | {} |", row(&cs[0]), row(&cs[1]));
        for (machine, c) in MACHINES.iter().zip(&cs) {
            assert!(
                !c.matches(FlipBounds::default()),
                "{name} passed against the {machine} reference: {}",
                c.summary(FlipBounds::default())
            );
            if mildest.is_none_or(|(m, _)| c.pixels.changed < m) {
                mildest = Some((c.pixels.changed, name));
            }
        }
    }
    let (least, which) = mildest.unwrap();
    eprintln!(
        "mildest defect: {which}, {least} pixels beyond {DEFAULT_TOLERANCE} levels ({:.1}× the budget of {DEFAULT_MAX_PIXELS})",
        f64::from(least) / f64::from(DEFAULT_MAX_PIXELS)
    );
    // The manual's margin (docs/src/golden.md): the mildest defect is several budgets beyond the bound.
    assert!(
        least >= 3 * DEFAULT_MAX_PIXELS,
        "the manual: the mildest defect ({which}) changes {least} pixels, at least 3 budgets"
    );
    // The margin holds at the tolerance's neighbours too: the verdict is not on a knife edge.
    for tolerance in [DEFAULT_TOLERANCE - 1, DEFAULT_TOLERANCE + 1] {
        let b = Bounds {
            tolerance,
            max_pixels: DEFAULT_MAX_PIXELS,
        };
        for (name, base_name, img) in &defects {
            for reference in references(base_name) {
                let c = jetflex::compare::compare(&reference, img, b).unwrap();
                assert!(
                    !c.matches(FlipBounds::default()),
                    "{name} at tolerance {tolerance}"
                );
            }
        }
    }
}
