//! jetflex's own frame of a scene at simulated time T, as the three.js check of the glTF export
//! compares it (scripts/test-gltf): the frame `run` would draw at T (its camera following the
//! rig from t = 0 as `run`'s does), with the ground, the terrain, the trail and the text left out, so that
//! what is not background is the bases, bodies, objects, actuators and plumes alone.
//!
//!   cargo run --release --example gltf_frame -- SCENE T OUT.png [--set FIELD=VALUE]...

use std::process::ExitCode;

use jetflex::run::{Capture, render_images, simulate_with};
use jetflex::scene::{Overrides, Scene, SetField};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, at, out, rest @ ..] = &args[..] else {
        anyhow::bail!("usage: gltf_frame SCENE T OUT.png [--set FIELD=VALUE]...");
    };
    let t: f64 = at.parse().map_err(|e| anyhow::anyhow!("T `{at}`: {e}"))?;
    let mut sets = Vec::new();
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        anyhow::ensure!(
            a == "--set",
            "unexpected argument `{a}`: only --set FIELD=VALUE"
        );
        let v = it
            .next()
            .ok_or_else(|| anyhow::anyhow!("--set needs FIELD=VALUE"))?;
        sets.push(SetField::parse(v).map_err(|e| anyhow::anyhow!("--set {v}: {e}"))?);
    }
    let mut scene =
        Scene::load_with_sets(std::path::Path::new(scene), &Overrides::default(), &sets)?;
    // No text or marks over the scene: the glTF has none.
    scene.render.overlay = false;
    scene.render.overlays.clear();
    scene.sim.duration = scene.sim.duration.max(t);
    let result = simulate_with(&scene, &Capture::At(vec![0.0, t]), &mut |_, _| {})?;
    let frames = result
        .frames
        .into_iter()
        .map(|mut f| {
            f.ground_y = None;
            f.terrain = None;
            f.trail.clear();
            f
        })
        .collect();
    let images = render_images(&scene, frames, &mut |_| {})?;
    images[1].save(out)?;
    Ok(())
}
