//! Contract: a bundled scene renders on this machine's adapter (lavapipe without a GPU) to
//! frames that are not blank: actuator pixels differ from the background and the ground.

use crate::common::{load, root};
use jetflex::render::{RenderSettings, Renderer};
use jetflex::run::simulate;

#[test]
fn bundled_scene_renders_visible_actuator() {
    let s = load(&root().join("scenes/model_b.toml"), None, None, Some(0.2));
    let run = simulate(&s, true, &mut |_, _| {}).unwrap();
    let mut r = Renderer::new(RenderSettings {
        width: 160,
        height: 120,
        ..Default::default()
    })
    .expect("an adapter (run scripts/setup for lavapipe)");
    let frame = &run.frames[0];
    let img = r.render(frame, &s.render.camera).unwrap();
    // Same frame with no actuator: pixels that change are the actuator (and its shadow, jet).
    let mut empty = frame.clone();
    empty.actuators.clear();
    let bg = r.render(&empty, &s.render.camera).unwrap();
    let changed = img
        .pixels()
        .zip(bg.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0.iter()).any(|(x, y)| x.abs_diff(*y) > 24))
        .count();
    let total = (img.width() * img.height()) as usize;
    assert!(
        changed > total / 200,
        "only {changed} of {total} pixels show the actuator"
    );
    // The actuator is orange-ish: red well above blue somewhere.
    assert!(
        img.pixels().any(|p| p.0[0] as i32 - p.0[2] as i32 > 80),
        "no actuator-coloured pixel"
    );
}
