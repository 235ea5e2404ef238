//! Contract: every ground shape renders as its reference in `screenshots/golden/terrain_*.png`
//! within the bounds every golden image is held to (issue 18's: `jetflex compare`'s defaults).
//! Each reference is a short physics run (0.3 s, as `model_d_0p3s`) of a scene in
//! `tests/data/terrain/`: a tilted ground, rough ground, a PNG heightfield, stairs and the three
//! obstacle shapes, each with a solid resting on it and an actuator standing by. The second
//! machine's renders (`tests/data/renders/`) predate terrain: these references are this
//! machine's alone, held to the bounds measured across machines on the older ones.

use crate::common::{load, root};

fn check(name: &str) {
    let path = root()
        .join("tests/data/terrain")
        .join(format!("{name}.toml"));
    let s = load(&path, None, None, None);
    let run = jetflex::run::simulate(&s, true, &mut |_, _| {}).unwrap();
    let f = run.frames.last().unwrap();
    assert!(
        f.terrain.is_some() || s.ground.is_some_and(|g| g.slope != 0.0),
        "{name}: the frame carries its terrain"
    );
    let mut r = jetflex::render::Renderer::new(super::golden::settings())
        .expect("a graphics adapter (run scripts/setup for lavapipe)");
    let img = r.render(f, &s.render.camera).expect("renders");
    super::golden::hold(&format!("terrain_{name}"), &img, &r.adapter_info());
}

#[test]
fn golden_terrain_tilted_ground() {
    check("slope");
}

#[test]
fn golden_terrain_rough_ground() {
    check("rough");
}

#[test]
fn golden_terrain_png_heightfield() {
    check("heightfield");
}

#[test]
fn golden_terrain_stairs() {
    check("stairs");
}

#[test]
fn golden_terrain_obstacles() {
    check("obstacles");
}
