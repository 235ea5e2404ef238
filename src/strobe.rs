//! The stroboscopic figure (the paper's Fig. 9 shows the motion as photographs): K poses across one
//! steady oscillation period composited into one image, older poses fainter.

use std::path::Path;

use crate::analysis::{Events, Signal};
use crate::error::{Error, Result};
use crate::output::write_png;
use crate::render::{Frame, RenderSettings, Renderer};
use crate::run::{Capture, simulate, simulate_with};
use crate::scene::Scene;

/// Most poses a strobe may composite.
pub const MAX_POSES: usize = 64;

/// Opacity of pose `k` of `n` (oldest first): from 0.2 up to 1 for the newest.
fn opacity(k: usize, n: usize) -> f32 {
    0.2 + 0.8 * ((k + 1) as f32 / n as f32).powf(1.5)
}

/// Renders `poses` poses over the last full period of actuator 0 and writes the composite PNG
/// to `out` (atomically). Returns the period (s).
pub fn render_strobe(scene: &Scene, poses: usize, out: &Path) -> Result<f64> {
    crate::output::may_replace_file(out, "PNG", crate::output::png_is_ours)?;
    if !(2..=MAX_POSES).contains(&poses) {
        return Err(Error::BadArgument {
            arg: "--strobe",
            message: format!("must be between 2 and {MAX_POSES} poses (got {poses})"),
        });
    }
    let settings = RenderSettings {
        width: scene.render.width,
        height: scene.render.height,
        ..Default::default()
    };
    let mut background = Renderer::new(settings.clone())?;
    let mut poses_renderer = Renderer::new(RenderSettings {
        transparent: true,
        shadows: false,
        ..settings
    })?;

    // Pass 1: the period, from the last two upward zero crossings of actuator 0.
    let run = simulate(scene, false, &mut |_, _| {})?;
    let ev = Events::from_signal(Signal {
        t: &run.trace.t,
        y: &run.trace.theta[0],
    });
    let osc = &run.oscillations[0];
    let (t_a, t_b) = match ev.up.as_slice() {
        [.., a, b] if osc.sustained.is_yes() => (*a, *b),
        _ => {
            return Err(Error::BadArgument {
                arg: "--strobe",
                message: format!(
                    "{}: actuator `{}` does not oscillate steadily, so there is no period to strobe",
                    scene.path.display(),
                    scene.actuators[0].name
                ),
            });
        }
    };
    let period = t_b - t_a;
    // Pass 2: the same (deterministic) run, capturing the K instants.
    // t = 0 first: a following camera keeps its offset from where the rig started.
    let times: Vec<f64> = std::iter::once(0.0)
        .chain((0..poses).map(|k| t_a + period * k as f64 / poses as f64))
        .collect();
    let mut frames = simulate_with(scene, &Capture::At(times), &mut |_, _| {})?.frames;
    let start = frames.remove(0);

    let first = frames.first().expect("K ≥ 2 frames were captured");
    let camera = if scene.render.follow {
        crate::run::follow(
            &scene.render.camera,
            crate::run::rig_centre(first) - crate::run::rig_centre(&start),
        )
    } else {
        scene.render.camera
    };
    let bg_frame = Frame {
        actuators: Vec::new(),
        // Free bodies and objects move: they are drawn with each pose, not in the background.
        solids: Vec::new(),
        overlay: Vec::new(),
        marks: Vec::new(),
        ..first.clone()
    };
    let mut img = background.render(&bg_frame, &camera)?;
    for (k, f) in frames.iter().enumerate() {
        let pose = Frame {
            bases: Vec::new(),
            ground_y: None,
            overlay: Vec::new(),
            ..f.clone()
        };
        let layer = poses_renderer.render(&pose, &camera)?;
        let a_k = opacity(k, poses);
        for (dst, src) in img.pixels_mut().zip(layer.pixels()) {
            let a = a_k * src.0[3] as f32 / 255.0;
            for c in 0..3 {
                dst.0[c] = (dst.0[c] as f32 * (1.0 - a) + src.0[c] as f32 * a).round() as u8;
            }
        }
    }
    write_png(&img, out)?;
    Ok(period)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newest_pose_is_opaque_and_older_fade() {
        assert_eq!(opacity(4, 5), 1.0);
        assert!(opacity(0, 5) < opacity(1, 5) && opacity(0, 5) >= 0.2);
    }
}
