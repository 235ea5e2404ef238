//! Animated GIF output: one global palette, frame differencing, loops forever, frame delays
//! exact on average for any fps.
//!
//! The palette is quantised once (NeuQuant, from `color_quant`) over pixels sampled from every
//! frame, so colours do not flicker between frames. Each frame after the first stores only the
//! rectangle that changed, with unchanged pixels transparent over the previous frame: a mostly
//! still background then costs almost nothing.

use std::path::Path;

use color_quant::NeuQuant;
use rayon::prelude::*;

use super::write_atomic;
use crate::error::{Error, Result};

/// Palette index reserved for "unchanged from the previous frame".
const TRANSPARENT: u8 = 255;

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

/// Builds the global palette: 255 colours from up to ~1 M pixels sampled evenly from all frames.
fn palette(frames: &[image::RgbaImage]) -> NeuQuant {
    let total: usize = frames.iter().map(|f| f.as_raw().len() / 4).sum();
    let stride = (total / 1_000_000).max(1);
    let mut sample = Vec::with_capacity(4 * total / stride + 4);
    let mut k = 0usize;
    for f in frames {
        for px in f.as_raw().chunks_exact(4) {
            if k.is_multiple_of(stride) {
                sample.extend_from_slice(&[px[0], px[1], px[2], 255]);
            }
            k += 1;
        }
    }
    NeuQuant::new(10, 255, &sample)
}

/// Slots of [`index_frame`]'s colour cache (a power of two).
const CACHE_SLOTS: usize = 4096;

/// Each pixel's palette index. NeuQuant's search is the costly part and a rendered frame
/// repeats few colours, so the answers are kept in a small direct-mapped cache keyed by
/// colour: the same indices as searching every pixel, several times faster.
fn index_frame(nq: &NeuQuant, f: &image::RgbaImage) -> Vec<u8> {
    // (rgb + 1, index); 0 marks an empty slot.
    let mut cache = vec![(0u32, 0u8); CACHE_SLOTS];
    f.as_raw()
        .chunks_exact(4)
        .map(|p| {
            let rgb = u32::from_le_bytes([p[0], p[1], p[2], 0]);
            let slot = (rgb.wrapping_mul(0x9E37_79B1) >> 20) as usize % CACHE_SLOTS;
            let (key, index) = cache[slot];
            if key == rgb + 1 {
                return index;
            }
            let index = nq.index_of(&[p[0], p[1], p[2], 255]) as u8;
            cache[slot] = (rgb + 1, index);
            index
        })
        .collect()
}

/// Writes `frames` (all the same size) as an animated GIF at `fps`, looping forever, atomically.
pub fn write_gif(path: &Path, frames: &[image::RgbaImage], fps: f64) -> Result<()> {
    write_atomic(path, &encode_gif(path, frames, fps)?)
}

/// What [`write_gif_within`] settled on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GifFit {
    /// Frame rate written (frames per second).
    pub fps: f64,
    /// Size written (px).
    pub width: u32,
    /// Size written (px).
    pub height: u32,
    /// File size (bytes).
    pub bytes: usize,
}

/// Writes a GIF no larger than `max_bytes`: while it is too large, it first halves the frame rate
/// (keeping every other frame, down to 5 fps), then scales the frames by 3/4 (down to 64 px on the
/// shorter side). Fails, writing nothing, if even the smallest attempt does not fit.
pub fn write_gif_within(
    path: &Path,
    frames: &[image::RgbaImage],
    fps: f64,
    max_bytes: usize,
) -> Result<GifFit> {
    let mut frames: Vec<image::RgbaImage> = frames.to_vec();
    let mut fps = fps;
    loop {
        let bytes = encode_gif(path, &frames, fps)?;
        let (width, height) = frames.first().map_or((0, 0), |f| f.dimensions());
        if bytes.len() <= max_bytes {
            write_atomic(path, &bytes)?;
            return Ok(GifFit {
                fps,
                width,
                height,
                bytes: bytes.len(),
            });
        }
        if fps / 2.0 >= 5.0 && frames.len() >= 4 {
            frames = frames.into_iter().step_by(2).collect();
            fps /= 2.0;
        } else if width.min(height) * 3 / 4 >= 64 {
            let (w, h) = (width * 3 / 4, height * 3 / 4);
            frames = frames
                .par_iter()
                .map(|f| image::imageops::resize(f, w, h, image::imageops::FilterType::Triangle))
                .collect();
        } else {
            return Err(Error::Encode {
                path: path.to_path_buf(),
                what: "gif",
                message: format!(
                    "cannot fit {} KiB: the smallest attempt ({width}×{height} at {fps} fps) is {} KiB; raise --max-kib or shorten the run",
                    max_bytes / 1024,
                    bytes.len().div_ceil(1024)
                ),
            });
        }
    }
}

/// Encodes `frames` as GIF bytes (see the module docs); `path` only names errors.
fn encode_gif(path: &Path, frames: &[image::RgbaImage], fps: f64) -> Result<Vec<u8>> {
    let encode_err = |message: String| Error::Encode {
        path: path.to_path_buf(),
        what: "gif",
        message,
    };
    let Some(first) = frames.first() else {
        return Err(encode_err("no frames to write".into()));
    };
    let (w, h) = first.dimensions();
    if w > u16::MAX as u32 || h > u16::MAX as u32 {
        return Err(encode_err(format!(
            "{w}×{h} is larger than GIF allows (65535)"
        )));
    }
    if frames.iter().any(|f| f.dimensions() != (w, h)) {
        return Err(encode_err("frames differ in size".into()));
    }
    let nq = palette(frames);
    let mut pal = nq.color_map_rgb();
    pal.extend_from_slice(&[0, 0, 0]); // index 255: transparent
    let indexed: Vec<Vec<u8>> = frames.par_iter().map(|f| index_frame(&nq, f)).collect();
    let delays = gif_delays_cs(frames.len(), fps);
    let (wu, hu) = (w as usize, h as usize);

    // Each frame's changed rectangle and LZW stream depend only on it and the one before, so
    // they are built in parallel; the encoder then writes them in order.
    let lzw: Vec<gif::Frame<'static>> = (0..indexed.len())
        .into_par_iter()
        .map(|i| {
            let idx = &indexed[i];
            // The changed rectangle (the whole frame for the first one).
            let (mut x0, mut y0, mut x1, mut y1) = (0, 0, wu, hu);
            if i > 0 {
                let prev = &indexed[i - 1];
                let (mut a, mut b, mut c, mut d) = (wu, hu, 0, 0);
                for y in 0..hu {
                    for x in 0..wu {
                        if idx[y * wu + x] != prev[y * wu + x] {
                            a = a.min(x);
                            b = b.min(y);
                            c = c.max(x + 1);
                            d = d.max(y + 1);
                        }
                    }
                }
                (x0, y0, x1, y1) = if c == 0 { (0, 0, 1, 1) } else { (a, b, c, d) };
            }
            let mut buf = Vec::with_capacity((x1 - x0) * (y1 - y0));
            for y in y0..y1 {
                for x in x0..x1 {
                    let v = idx[y * wu + x];
                    let same = i > 0 && indexed[i - 1][y * wu + x] == v;
                    buf.push(if same { TRANSPARENT } else { v });
                }
            }
            let mut frame = gif::Frame {
                delay: delays[i],
                dispose: gif::DisposalMethod::Keep,
                transparent: (i > 0).then_some(TRANSPARENT),
                left: x0 as u16,
                top: y0 as u16,
                width: (x1 - x0) as u16,
                height: (y1 - y0) as u16,
                buffer: buf.into(),
                ..gif::Frame::default()
            };
            frame.make_lzw_pre_encoded();
            frame
        })
        .collect();

    let mut bytes = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut bytes, w as u16, h as u16, &pal)
            .map_err(|e| encode_err(e.to_string()))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| encode_err(e.to_string()))?;
        for frame in &lzw {
            crate::interrupt::check()?;
            enc.write_lzw_pre_encoded_frame(frame)
                .map_err(|e| encode_err(e.to_string()))?;
        }
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cached_indices_equal_a_search_of_every_pixel() {
        // Many colours (more than the cache holds, so slots collide) and flat runs.
        let f = image::RgbaImage::from_fn(160, 120, |x, y| {
            let v = if y < 40 {
                200
            } else {
                ((x * 7919 + y * 104_729) % 251) as u8
            };
            image::Rgba([v, v.wrapping_mul(3), (x as u8).wrapping_add(v), 255])
        });
        let nq = palette(std::slice::from_ref(&f));
        let searched: Vec<u8> = f
            .as_raw()
            .chunks_exact(4)
            .map(|p| nq.index_of(&[p[0], p[1], p[2], 255]) as u8)
            .collect();
        assert_eq!(index_frame(&nq, &f), searched);
    }

    #[test]
    fn delays_are_exact_on_average() {
        assert_eq!(gif_delays_cs(4, 25.0), vec![4, 4, 4, 4]);
        let d = gif_delays_cs(30, 30.0);
        assert_eq!(d.iter().map(|&x| x as u32).sum::<u32>(), 100);
        assert!(d.iter().all(|&x| x == 3 || x == 4));
    }

    #[test]
    fn budget_lowers_fps_then_size_and_fails_cleanly() {
        // Noisy frames compress badly, so a small budget forces both reductions.
        let frames: Vec<image::RgbaImage> = (0..16u32)
            .map(|k| {
                image::RgbaImage::from_fn(160, 120, |x, y| {
                    let v = ((x * 7919 + y * 104_729 + k * 15_485_863) % 251) as u8;
                    image::Rgba([v, v.wrapping_mul(3), v.wrapping_mul(7), 255])
                })
            })
            .collect();
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("b.gif");
        let full = encode_gif(&p, &frames, 20.0).unwrap().len();
        let fit = write_gif_within(&p, &frames, 20.0, full / 3).unwrap();
        assert!(
            fit.bytes <= full / 3 && fit.bytes == std::fs::metadata(&p).unwrap().len() as usize
        );
        assert!(fit.fps < 20.0, "{fit:?}");
        let e = write_gif_within(&tmp.path().join("c.gif"), &frames, 20.0, 100).unwrap_err();
        assert!(e.to_string().contains("cannot fit"), "{e}");
        assert!(!tmp.path().join("c.gif").exists(), "nothing written");
    }

    #[test]
    fn decoded_frames_reproduce_the_input() {
        // Two 64×48 frames of a few flat colours; the second adds a block. Decoding with the
        // transparency composited must give back (nearly) the input colours everywhere.
        let (w, h) = (64usize, 48usize);
        let mut a =
            image::RgbaImage::from_pixel(w as u32, h as u32, image::Rgba([250, 250, 250, 255]));
        for x in 0..w as u32 {
            for y in 10..20 {
                a.put_pixel(x, y, image::Rgba([230, 120, 40, 255]));
            }
        }
        let mut b = a.clone();
        for x in 40..56 {
            for y in 30..42 {
                b.put_pixel(x, y, image::Rgba([40, 90, 220, 255]));
            }
        }
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("t.gif");
        write_gif(&p, &[a.clone(), b.clone()], 10.0).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut dec = opts.read_info(std::fs::File::open(&p).unwrap()).unwrap();
        let mut canvas = vec![0u8; w * h * 4];
        let mut rects = Vec::new();
        for expected in [&a, &b] {
            let f = dec.read_next_frame().unwrap().unwrap().clone();
            rects.push((f.left, f.top, f.width, f.height));
            assert_eq!(f.delay, 10);
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    let s = &f.buffer[(y * f.width as usize + x) * 4..][..4];
                    if s[3] != 0 {
                        let o = ((y + f.top as usize) * w + x + f.left as usize) * 4;
                        canvas[o..o + 4].copy_from_slice(s);
                    }
                }
            }
            for (c, e) in canvas.chunks(4).zip(expected.as_raw().chunks(4)) {
                for k in 0..3 {
                    assert!((c[k] as i32 - e[k] as i32).abs() <= 12, "{c:?} vs {e:?}");
                }
            }
        }
        assert!(dec.read_next_frame().unwrap().is_none());
        // The second frame stored only the changed block.
        assert_eq!(rects, vec![(0, 0, 64, 48), (40, 30, 16, 12)]);
    }
}
