//! The figure job of `benches/mujoco_compare.py figure`, timed in-process like its MuJoCo side:
//! `benches/scenes/array12_figure.toml` (12 Model D actuators × 8 segments) simulated for 2 s,
//! a frame every 20 steps (100 frames), each rendered at 640×480 with shadows and 4× MSAA and
//! read back (one warm-up frame first, untimed), then the GIF of the 100 frames encoded and
//! written.
//!
//!     cargo run --release --example figure_job
//!
//! Prints one line: `frame_ms <median ms per frame> gif_s <s for the GIF>`. The GIF is written
//! into a fresh temporary directory, removed afterwards, so no file of the user's is touched.

use std::path::Path;
use std::time::Instant;

use jetflex::physics::Sim;
use jetflex::render::{RenderSettings, Renderer};
use jetflex::scene::{Overrides, Scene};

fn main() -> anyhow::Result<()> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenes/array12_figure.toml");
    let scene = Scene::load(&path, &Overrides::default())?;
    let out = tempfile::tempdir()?;
    let mut sim = Sim::new(&scene);
    let mut frames = Vec::new();
    for k in 0..2000 {
        sim.step()?;
        if k % 20 == 0 {
            frames.push(sim.frame());
        }
    }
    let settings = RenderSettings {
        width: scene.render.width,
        height: scene.render.height,
        ..Default::default()
    };
    let mut r = Renderer::new(settings)?;
    let camera = &scene.render.camera;
    r.render(&frames[0], camera)?;
    let mut ms = Vec::with_capacity(frames.len());
    let mut images = Vec::with_capacity(frames.len());
    for f in &frames {
        let t = Instant::now();
        images.push(r.render(f, camera)?);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    let t = Instant::now();
    jetflex::output::write_gif(&out.path().join("figure_job.gif"), &images, 25.0)?;
    let gif_s = t.elapsed().as_secs_f64();
    println!("frame_ms {:.2} gif_s {:.3}", ms[ms.len() / 2], gif_s);
    Ok(())
}
