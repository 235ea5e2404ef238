//! The manual's "Using the library (Rust)" example (docs/src/library.md, and README.md), built
//! by `cargo test` so that it keeps compiling:
//! simulate Model D for 0.1 s, render the frame, and compare it with a second render of the same
//! frame (`jetflex::compare`, as the golden tests and `jetflex compare` do). The test suite runs
//! it and checks that its stderr carries no stray `error:` line (Mesa's XDG_RUNTIME_DIR notice).

use jetflex::physics::Sim;
use jetflex::render::{RenderSettings, Renderer};
use jetflex::scene::{Overrides, Scene};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenes/model_d.toml".into());
    let scene = Scene::load(path.as_ref(), &Overrides::default())?;
    let mut sim = Sim::new(&scene);
    for _ in 0..200 {
        sim.step()?;
    }
    let mut renderer = Renderer::new(RenderSettings {
        width: 256,
        height: 192,
        ..Default::default()
    })?;
    let image = renderer.render(&sim.frame(), &scene.render.camera)?; // image::RgbaImage
    let again = renderer.render(&sim.frame(), &scene.render.camera)?;
    let c = jetflex::compare::compare(&image, &again, jetflex::compare::Bounds::default())?;
    println!(
        "{}×{} frame at t = {:.3} s, {} pixels changed, FLIP mean {} against a re-render",
        image.width(),
        image.height(),
        sim.time(),
        c.pixels.changed,
        c.flip.mean
    );
    Ok(())
}
