//! `jetflex snapshot`: the frame a run shows at one simulated time, as a PNG, for render tests in
//! a user's own CI, and with `--video` the clip up to that time as one GIF or MP4 file. The scene
//! is simulated up to that time only, and the frames are drawn exactly as `jetflex run` draws
//! them (camera, follow, trail, overlay).

use std::path::Path;

use crate::error::{Error, Result};
use crate::output::{may_replace_file, png_is_ours, write_png};
use crate::render::Renderer;
use crate::run::{Capture, as_drawn, rig_centre, simulate_with};
use crate::scene::{Overrides, Scene};

/// Latest time a snapshot may be taken at (s), the longest run a scene may describe.
pub const MAX_AT: f64 = 3600.0;

/// Simulates `scene` to `at` seconds and writes the frame there to `out` (atomically). Replaces
/// `out` only if it is a PNG jetflex wrote.
pub fn snapshot(scene: &Scene, at: f64, out: &Path) -> Result<()> {
    check_at(at)?;
    may_replace_file(out, "PNG", png_is_ours)?;
    write_png(&snapshot_image(scene, at)?, out)
}

/// The frame [`snapshot`] writes, as an image.
pub fn snapshot_image(scene: &Scene, at: f64) -> Result<image::RgbaImage> {
    check_at(at)?;
    // The adapter first, so a machine without one fails before simulating.
    let mut renderer = Renderer::new(scene.render.settings())?;
    let short = clip(scene, at)?;
    let run = simulate_with(&short, &Capture::At(vec![0.0, at]), &mut |_, _| {})?;
    let first = run
        .frames
        .first()
        .expect("two capture times give two frames");
    let last = run
        .frames
        .last()
        .expect("two capture times give two frames");
    let (frame, camera) = as_drawn(&short, Some(rig_centre(first)), last);
    Ok(renderer.render(&frame, &camera)?)
}

/// Simulates `scene` to `at` seconds and writes every frame `run` would capture up to there
/// (from t = 0, at the scene's fps and playback) to `out`, a GIF or an MP4 as its name ends,
/// atomically. Refuses, before simulating, a name that is neither and a file jetflex did not
/// write. Returns the number of frames.
pub fn snapshot_video(scene: &Scene, at: f64, out: &Path) -> Result<usize> {
    check_at(at)?;
    let kind = crate::output::check_video_path(out, "--video")?;
    let mut short = clip(scene, at)?;
    // The clip is drawn whatever the scene itself writes (its frames and videos may be off).
    short.render.frames = true;
    // The frame budget, then the adapter, are checked before simulating, as for `run`.
    let (_, images) = crate::run::simulate_images(&short, true)?;
    let settings = crate::run::mp4_settings(&short);
    crate::output::write_video(kind, out, &images, &settings)?;
    Ok(images.len())
}

/// Writes the clip from t = 0 to `at` as a binary glTF at `out` (atomically), sampled at the
/// frames' capture rate, its last pose the frame at `at`; returns how many samples it holds.
pub fn snapshot_gltf(scene: &Scene, at: f64, out: &Path) -> Result<usize> {
    check_at(at)?;
    check_gltf_path(out)?;
    let short = clip(scene, at)?;
    let export = crate::run::GltfExport::new(&short, None, "--export")?;
    // The last sample is the frame at `at`, even where the capture rate does not divide it.
    let mut times = export.times(&short);
    let end = (short.sim.duration / short.sim.dt).round() * short.sim.dt;
    if times
        .last()
        .is_none_or(|&t| (t - end).abs() > 0.5 * short.sim.dt)
    {
        times.push(end);
    }
    let result =
        crate::run::simulate_with(&short, &crate::run::Capture::At(times), &mut |_, _| {})?;
    let bytes = crate::run::glb_of_frames(&short, &result.frames)?;
    crate::output::write_atomic(out, &bytes)?;
    Ok(result.frames.len())
}

/// `scene` cut to the clip from t = 0 to `at` (at least one step), as `--video` and `--export`
/// take it.
fn clip(scene: &Scene, at: f64) -> Result<Scene> {
    scene.with_overrides(&Overrides {
        duration: Some(at.max(scene.sim.dt)),
        ..Default::default()
    })
}

/// Fails unless `path` may take a `.glb`: it does not exist, or it is a `.glb` jetflex wrote
/// (its `asset.generator` says so).
pub fn check_gltf_path(path: &Path) -> Result<()> {
    may_replace_file(path, "glTF file", |p| {
        std::fs::read(p).is_ok_and(|b| crate::render::gltf::is_ours(&b))
    })
}

/// `--at` must be a time between 0 and [`MAX_AT`].
fn check_at(at: f64) -> Result<()> {
    if !(at.is_finite() && (0.0..=MAX_AT).contains(&at)) {
        return Err(Error::BadArgument {
            arg: "--at",
            message: format!("must be a time between 0 and {MAX_AT} s (got {at})"),
        });
    }
    Ok(())
}
