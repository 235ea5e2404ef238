//! A run kept in memory, for programs that embed jetflex (the Python package): its frames drawn
//! into images, its GIF or MP4 as bytes, and its files saved later, with the same bytes and the same
//! rules as [`super::run_to_dir`] (staged, all or nothing, never over what jetflex did not
//! write).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::output::{StagedDir, encode_gif, encode_mp4, write_png};
use crate::render::Renderer;
use crate::scene::Scene;

use super::{RunResult, frame_name, mp4_settings, render_frames, write_result_files, write_videos};

/// Simulates `scene` as [`super::run_to_dir`] does, keeping everything in memory: with
/// `render` (and a scene that asks for frames or a video) its frames drawn, after the same checks
/// (the frame budget, then the adapter, before any simulating).
pub fn simulate_images(scene: &Scene, render: bool) -> Result<(RunResult, Vec<image::RgbaImage>)> {
    let render = render && (scene.render.frames || scene.render.video.any());
    if render {
        scene.check_render_limits(scene.render.frame_count(scene.sim.duration))?;
        drop(Renderer::new(scene.render.settings())?);
    }
    let mut result = super::simulate(scene, render, &mut |_, _| {})?;
    let frames = std::mem::take(&mut result.frames);
    let images = if render {
        render_images(scene, frames, &mut |_| {})?
    } else {
        Vec::new()
    };
    Ok((result, images))
}

/// The frames of a run of `scene` (captured at its fps, with their trails) drawn as `run` draws
/// them (camera, follow, overlay), in order; `done(k)` after the k-th. Fails before drawing when
/// the machine has no graphics adapter.
pub fn render_images(
    scene: &Scene,
    frames: Vec<Frame>,
    done: &mut dyn FnMut(usize),
) -> Result<Vec<image::RgbaImage>> {
    let mut renderer = Renderer::new(scene.render.settings())?;
    render_frames(scene, frames, &mut renderer, None, true, done)
}

/// The GIF `run` writes for these images, as bytes (`<scene>.gif` at the scene's fps),
/// whatever `render.video` says.
pub fn gif_bytes(scene: &Scene, images: &[image::RgbaImage]) -> Result<Vec<u8>> {
    encode_gif(
        Path::new(&format!("{}.gif", scene.name)),
        images,
        scene.render.fps,
    )
}

/// The MP4 `run` writes for these images, as bytes (`<scene>.mp4` at the scene's fps and
/// bitrate), whatever `render.video` says.
pub fn mp4_bytes(scene: &Scene, images: &[image::RgbaImage]) -> Result<Vec<u8>> {
    let name = format!("{}.mp4", scene.name);
    Ok(encode_mp4(Path::new(&name), images, &mp4_settings(scene))?.0)
}

/// Writes a run's files into `out` as `jetflex run` does: `summary.json`, `trace.csv`, a rig's
/// plots and, when `images` were drawn, `frames/` and `<scene>.gif`/`.mp4` as the scene asks. `out` is
/// replaced only if jetflex wrote it (or it is empty), and only once everything is written.
/// Returns the directory written.
pub fn save(
    scene: &Scene,
    result: &RunResult,
    images: &[image::RgbaImage],
    out: &Path,
    command: &str,
) -> Result<PathBuf> {
    let stage = StagedDir::new(out, command)?;
    let dir = stage.path().to_path_buf();
    write_result_files(scene, result, &dir)?;
    if !images.is_empty() {
        if scene.render.frames {
            let frames_dir = dir.join("frames");
            std::fs::create_dir(&frames_dir).map_err(|source| Error::Io {
                path: frames_dir.clone(),
                action: "cannot create frames directory",
                source,
            })?;
            for (k, img) in images.iter().enumerate() {
                crate::interrupt::check()?;
                write_png(img, &frames_dir.join(frame_name(k)))?;
            }
        }
        write_videos(scene, images, &dir, None, &mut |_| {})?;
    }
    stage.commit()
}
