//! Animated GIF output: loops forever, frame delays exact on average for any fps.

use std::path::Path;

use rayon::prelude::*;

use super::write_atomic;
use crate::error::{Error, Result};

/// Per-frame delays (centiseconds, GIF's unit) for `n` frames at `fps`: frame i lasts
/// round(100·(i+1)/fps) − round(100·i/fps), so the running total never drifts by more than
/// half a centisecond from the true time (25 fps → 4 cs each; 30 fps → 3, 4, 3, …).
pub fn gif_delays_cs(n: usize, fps: f64) -> Vec<u16> {
    (0..n)
        .map(|i| {
            let a = (100.0 * i as f64 / fps).round();
            let b = (100.0 * (i + 1) as f64 / fps).round();
            (b - a).clamp(1.0, u16::MAX as f64) as u16
        })
        .collect()
}

/// Writes `frames` (all the same size) as an animated GIF at `fps`, looping forever, atomically.
/// Each frame is quantised to its own 256-colour palette (NeuQuant), in parallel.
pub fn write_gif(path: &Path, frames: &[image::RgbaImage], fps: f64) -> Result<()> {
    let encode_err = |message: String| Error::Encode { path: path.to_path_buf(), what: "gif", message };
    let Some(first) = frames.first() else {
        return Err(encode_err("no frames to write".into()));
    };
    let (w, h) = first.dimensions();
    if w > u16::MAX as u32 || h > u16::MAX as u32 {
        return Err(encode_err(format!("{w}×{h} is larger than GIF allows (65535)")));
    }
    let delays = gif_delays_cs(frames.len(), fps);
    let quantised: Vec<gif::Frame<'static>> = frames
        .par_iter()
        .zip(delays.par_iter())
        .map(|(img, &delay)| {
            let mut rgba = img.as_raw().clone();
            let mut f = gif::Frame::from_rgba_speed(w as u16, h as u16, &mut rgba, 10);
            f.delay = delay;
            f
        })
        .collect();
    let mut bytes = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut bytes, w as u16, h as u16, &[]).map_err(|e| encode_err(e.to_string()))?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(|e| encode_err(e.to_string()))?;
        for f in &quantised {
            enc.write_frame(f).map_err(|e| encode_err(e.to_string()))?;
        }
    }
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_are_exact_on_average() {
        assert_eq!(gif_delays_cs(4, 25.0), vec![4, 4, 4, 4]);
        let d = gif_delays_cs(30, 30.0);
        assert_eq!(d.iter().map(|&x| x as u32).sum::<u32>(), 100);
        assert!(d.iter().all(|&x| x == 3 || x == 4));
    }
}
