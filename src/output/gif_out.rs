//! Animated GIF output: one global palette, frame differencing, loops forever, frame delays
//! exact on average for any fps.
//!
//! The palette is quantised once (NeuQuant, from `color_quant`) over pixels sampled from every
//! frame, so colours do not flicker between frames. Each frame after the first stores only the
//! rectangle that changed, with unchanged pixels transparent over the previous frame: a mostly
//! still background then costs almost nothing. Only the pixels whose colour changed are looked
//! up in the palette, through a cache that follows a thread's run of frames.

use std::path::Path;

use color_quant::NeuQuant;
use rayon::prelude::*;

use super::write_atomic;
use crate::error::{Error, Result};

/// The comment every GIF jetflex writes carries, right after its palette and loop block: how
/// jetflex recognises its own GIFs before replacing one ([`gif_is_ours`]).
const GIF_COMMENT: &[u8] = b"jetflex";

/// Whether the file at `path` is a GIF that jetflex wrote: its comment block, among the first
/// blocks of the file, says so.
pub fn gif_is_ours(path: &Path) -> bool {
    use std::io::Read as _;
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    let mut head = Vec::new();
    // Header, screen descriptor, a palette of up to 768 bytes, the loop block, the comment.
    if file.take(1024).read_to_end(&mut head).is_err() || !head.starts_with(b"GIF89a") {
        return false;
    }
    let mut comment = vec![0x21, 0xFE, GIF_COMMENT.len() as u8];
    comment.extend_from_slice(GIF_COMMENT);
    comment.push(0);
    head.windows(comment.len()).any(|w| w == comment)
}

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

/// Builds the global palette: 255 colours from up to ~1 M pixels sampled evenly from all frames
/// (every `stride`-th pixel of the frames laid end to end).
fn palette(frames: &[image::RgbaImage]) -> NeuQuant {
    let total: usize = frames.iter().map(|f| f.as_raw().len() / 4).sum();
    let stride = (total / 1_000_000).max(1);
    let mut sample = Vec::with_capacity(4 * (total / stride + 1));
    // Index, in the whole run, of each frame's first pixel.
    let mut first = 0usize;
    for f in frames {
        let pixels = f.as_raw().len() / 4;
        let skip = (stride - first % stride) % stride;
        for px in f.as_raw().chunks_exact(4).skip(skip).step_by(stride) {
            sample.extend_from_slice(&[px[0], px[1], px[2], 255]);
        }
        first += pixels;
    }
    NeuQuant::new(10, 255, &sample)
}

/// Slots of [`ColourCache`] (a power of two: the top bits of a multiplicative hash).
const CACHE_BITS: u32 = 16;

/// NeuQuant's answers, kept in a direct-mapped cache keyed by colour: a rendered frame repeats
/// few colours, and the next frame mostly the same ones, so one cache serves a thread's frames.
struct ColourCache(Vec<(u32, u8)>);

impl ColourCache {
    fn new() -> Self {
        // (rgb + 1, index); 0 marks an empty slot.
        Self(vec![(0, 0); 1 << CACHE_BITS])
    }

    /// The palette index of colour `p` (RGB), searched on a miss.
    fn index(&mut self, nq: &NeuQuant, p: &[u8]) -> u8 {
        let rgb = u32::from_le_bytes([p[0], p[1], p[2], 0]);
        let slot = (rgb.wrapping_mul(0x9E37_79B1) >> (32 - CACHE_BITS)) as usize;
        let (key, index) = self.0[slot];
        if key == rgb + 1 {
            return index;
        }
        let index = nq.index_of(&[p[0], p[1], p[2], 255]) as u8;
        self.0[slot] = (rgb + 1, index);
        index
    }
}

/// Frame `i`'s part of the GIF: the smallest rectangle `(x0, y0, x1, y1)` holding every pixel
/// whose palette index differs from frame i − 1's there (the whole frame for the first, one
/// pixel for a frame like the one before), and its indices, [`TRANSPARENT`] where unchanged.
/// After the first, only pixels inside `colour_rect` (where the colours changed; `None`:
/// nowhere) can differ, and only those are searched: both colours, the previous frame's through
/// the same cache.
fn patch(
    nq: &NeuQuant,
    cache: &mut ColourCache,
    frames: &[image::RgbaImage],
    i: usize,
    colour_rect: Option<Rect>,
) -> (Rect, Vec<u8>) {
    let f = &frames[i];
    let w = f.width() as usize;
    let Some(prev) = i.checked_sub(1).map(|j| &frames[j]) else {
        let all = f
            .as_raw()
            .chunks_exact(4)
            .map(|p| cache.index(nq, p))
            .collect();
        return ((0, 0, w, f.height() as usize), all);
    };
    let unchanged = ((0, 0, 1, 1), vec![TRANSPARENT]);
    let Some((x0, y0, x1, y1)) = colour_rect else {
        return unchanged;
    };
    // The rectangle's indices, and the box of those that changed.
    let mut buf = Vec::with_capacity((x1 - x0) * (y1 - y0));
    let (mut bx0, mut bx1, mut by0, mut by1) = (x1, x0, y1, y0);
    for y in y0..y1 {
        let row = 4 * (y * w + x0)..4 * (y * w + x1);
        let pixels = f.as_raw()[row.clone()].chunks_exact(4);
        let before = prev.as_raw()[row].chunks_exact(4);
        for (x, (p, q)) in (x0..).zip(pixels.zip(before)) {
            let v = if p == q {
                TRANSPARENT
            } else {
                let v = cache.index(nq, p);
                if v == cache.index(nq, q) {
                    TRANSPARENT
                } else {
                    v
                }
            };
            if v != TRANSPARENT {
                bx0 = bx0.min(x);
                bx1 = bx1.max(x + 1);
                by0 = by0.min(y);
                by1 = by1.max(y + 1);
            }
            buf.push(v);
        }
    }
    if bx0 >= bx1 {
        return unchanged;
    }
    if (bx0, by0, bx1, by1) == (x0, y0, x1, y1) {
        return ((x0, y0, x1, y1), buf);
    }
    let rw = x1 - x0;
    let mut cropped = Vec::with_capacity((bx1 - bx0) * (by1 - by0));
    for y in by0..by1 {
        let row = (y - y0) * rw;
        cropped.extend_from_slice(&buf[row + bx0 - x0..row + bx1 - x0]);
    }
    ((bx0, by0, bx1, by1), cropped)
}

/// A rectangle of a frame, `(x0, y0, x1, y1)`, ends exclusive.
type Rect = (usize, usize, usize, usize);

/// Frame `i`'s GIF frame: its patch's `buf` (palette indices) at `rect`, kept under the next
/// frames, shown for `delay` centiseconds; transparent where [`TRANSPARENT`] after the first.
fn patch_frame(i: usize, delay: u16, (x0, y0, x1, y1): Rect, buf: Vec<u8>) -> gif::Frame<'static> {
    gif::Frame {
        delay,
        dispose: gif::DisposalMethod::Keep,
        transparent: (i > 0).then_some(TRANSPARENT),
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0) as u16,
        height: (y1 - y0) as u16,
        buffer: buf.into(),
        ..gif::Frame::default()
    }
}

/// The smallest rectangle `(x0, y0, x1, y1)` (ends exclusive) holding every pixel where `a` and
/// `b` (`w` pixels a row of `bpp` bytes) differ; `None` where they are equal.
fn changed_rect(a: &[u8], b: &[u8], w: usize, bpp: usize) -> Option<Rect> {
    let (mut x0, mut x1) = (w, 0);
    let (mut y0, mut y1) = (None, 0);
    for (y, (ra, rb)) in a
        .chunks_exact(w * bpp)
        .zip(b.chunks_exact(w * bpp))
        .enumerate()
    {
        let Some(first) = ra.iter().zip(rb).position(|(p, q)| p != q) else {
            continue;
        };
        let last = ra
            .iter()
            .zip(rb)
            .rposition(|(p, q)| p != q)
            .unwrap_or(first);
        x0 = x0.min(first / bpp);
        x1 = x1.max(last / bpp + 1);
        y0.get_or_insert(y);
        y1 = y + 1;
    }
    y0.map(|y0| (x0, y0, x1, y1))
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
pub fn encode_gif(path: &Path, frames: &[image::RgbaImage], fps: f64) -> Result<Vec<u8>> {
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
    // The palette is learnt on one thread while the others find where each frame's colours
    // changed; then each frame's patch and LZW stream, which depend only on it and the one
    // before, are built in parallel, and the encoder writes them in order.
    let wu = w as usize;
    let (nq, colour_rects) = rayon::join(
        || palette(frames),
        || {
            frames
                .par_windows(2)
                .map(|p| changed_rect(p[1].as_raw(), p[0].as_raw(), wu, 4))
                .collect::<Vec<_>>()
        },
    );
    let mut pal = nq.color_map_rgb();
    pal.extend_from_slice(&[0, 0, 0]); // index 255: transparent
    let delays = gif_delays_cs(frames.len(), fps);
    // Consecutive frames share most colours: one run of frames per thread, each through its
    // own cache.
    let run = frames.len().div_ceil(rayon::current_num_threads().max(1));
    let lzw: Vec<gif::Frame<'static>> = frames
        .par_chunks(run)
        .enumerate()
        .flat_map_iter(|(c, chunk)| {
            let mut cache = ColourCache::new();
            (c * run..c * run + chunk.len())
                .map(|i| {
                    let colour_rect = i.checked_sub(1).and_then(|j| colour_rects[j]);
                    let (rect, buf) = patch(&nq, &mut cache, frames, i, colour_rect);
                    let mut frame = patch_frame(i, delays[i], rect, buf);
                    frame.make_lzw_pre_encoded();
                    frame
                })
                .collect::<Vec<_>>()
        })
        .collect();

    let mut bytes = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut bytes, w as u16, h as u16, &pal)
            .map_err(|e| encode_err(e.to_string()))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| encode_err(e.to_string()))?;
        enc.write_raw_extension(gif::AnyExtension(0xFE), &[GIF_COMMENT])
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
    fn only_gifs_jetflex_wrote_are_ours() {
        let tmp = tempfile::tempdir().unwrap();
        let frames = vec![image::RgbaImage::from_pixel(8, 8, image::Rgba([9, 80, 200, 255])); 2];
        let ours = tmp.path().join("ours.gif");
        write_gif(&ours, &frames, 10.0).unwrap();
        assert!(gif_is_ours(&ours));
        // The same frames through the gif crate alone: no comment.
        let theirs = tmp.path().join("theirs.gif");
        {
            let mut f = std::fs::File::create(&theirs).unwrap();
            let mut enc = gif::Encoder::new(&mut f, 8, 8, &[0, 0, 0, 255, 255, 255]).unwrap();
            enc.write_frame(&gif::Frame::from_indexed_pixels(8, 8, vec![1; 64], None))
                .unwrap();
        }
        assert!(!gif_is_ours(&theirs));
        std::fs::write(tmp.path().join("t.gif"), b"GIF89a jetflex").unwrap();
        assert!(!gif_is_ours(&tmp.path().join("t.gif")));
        assert!(!gif_is_ours(&tmp.path().join("missing.gif")));
    }

    #[test]
    fn cached_indices_equal_a_search_of_every_pixel() {
        // Many colours and flat runs, in two frames of different colours looked up through one
        // cache: 2 × 76 800 pixels, most of their colours distinct, so slots collide and the
        // second frame finds the first one's answers in its slots.
        let frame = |salt: u32| {
            image::RgbaImage::from_fn(320, 240, move |x, y| {
                let v = if y < 40 {
                    200
                } else {
                    ((x * 7919 + y * 104_729 + salt) % 251) as u8
                };
                let g = (y as u8).wrapping_mul(3) ^ salt as u8;
                image::Rgba([v, g, (x as u8).wrapping_add(v), 255])
            })
        };
        let frames = [frame(0), frame(77)];
        let nq = palette(&frames);
        let mut cache = ColourCache::new();
        for f in &frames {
            for p in f.as_raw().chunks_exact(4) {
                assert_eq!(
                    cache.index(&nq, p),
                    nq.index_of(&[p[0], p[1], p[2], 255]) as u8
                );
            }
        }
    }

    /// Three 90×70 frames: many colours, the second a copy of the first with a block changed,
    /// the third a copy of the second with a few scattered pixels changed.
    fn changing_frames() -> Vec<image::RgbaImage> {
        let a = image::RgbaImage::from_fn(90, 70, |x, y| {
            let v = ((x * 7919 + y * 104_729) % 251) as u8;
            image::Rgba([v, 255 - v, (x + y) as u8, 255])
        });
        let mut b = a.clone();
        for (x, y) in (20..50).flat_map(|x| (10..30).map(move |y| (x, y))) {
            b.put_pixel(x, y, image::Rgba([(x * y) as u8, 7, 9, 255]));
        }
        let mut c = b.clone();
        for (x, y) in [(3, 60), (88, 2), (45, 45)] {
            c.put_pixel(x, y, image::Rgba([1, 2, 3, 255]));
        }
        vec![a, b, c]
    }

    /// The GIF written the plain way (with jetflex's comment): every pixel of every frame
    /// searched in the palette, each
    /// frame after the first cut to the rectangle where its indices differ from the frame
    /// before's, unchanged ones transparent.
    fn plain_gif(frames: &[image::RgbaImage], fps: f64) -> Vec<u8> {
        let nq = palette(frames);
        let mut pal = nq.color_map_rgb();
        pal.extend_from_slice(&[0, 0, 0]);
        let (w, h) = frames[0].dimensions();
        let idx: Vec<Vec<u8>> = frames
            .iter()
            .map(|f| {
                f.as_raw()
                    .chunks_exact(4)
                    .map(|p| nq.index_of(&[p[0], p[1], p[2], 255]) as u8)
                    .collect()
            })
            .collect();
        let delays = gif_delays_cs(frames.len(), fps);
        let mut bytes = Vec::new();
        let mut enc = gif::Encoder::new(&mut bytes, w as u16, h as u16, &pal).unwrap();
        enc.set_repeat(gif::Repeat::Infinite).unwrap();
        enc.write_raw_extension(gif::AnyExtension(0xFE), &[GIF_COMMENT])
            .unwrap();
        let wu = w as usize;
        for i in 0..frames.len() {
            let (x0, y0, x1, y1) = match i {
                0 => (0, 0, wu, h as usize),
                _ => changed_rect(&idx[i], &idx[i - 1], wu, 1).unwrap_or((0, 0, 1, 1)),
            };
            let mut buf = Vec::new();
            for y in y0..y1 {
                for x in x0..x1 {
                    let k = y * wu + x;
                    let same = i > 0 && idx[i][k] == idx[i - 1][k];
                    buf.push(if same { TRANSPARENT } else { idx[i][k] });
                }
            }
            enc.write_frame(&patch_frame(i, delays[i], (x0, y0, x1, y1), buf))
                .unwrap();
        }
        drop(enc);
        bytes
    }

    #[test]
    fn the_gif_is_the_plain_encoding_byte_for_byte() {
        // The changing frames; then a run with a frame repeated, one whose only change is in
        // alpha, and one whose changed colours fall on the same palette entries (no index
        // changes: a one-pixel transparent patch).
        let frames = changing_frames();
        let path = Path::new("t.gif");
        assert_eq!(
            encode_gif(path, &frames, 10.0).unwrap(),
            plain_gif(&frames, 10.0)
        );
        let mut more = frames.clone();
        more.push(frames[2].clone());
        let mut alpha = frames[2].clone();
        alpha.get_pixel_mut(5, 5)[3] = 7;
        more.push(alpha);
        let mut near = frames[2].clone();
        let p = near.get_pixel_mut(40, 20);
        p[2] ^= 1; // one level off: the palette entry it maps to is the same
        more.push(near.clone());
        // Colours changed over a wide box (an alpha-only change at its top-left corner, one
        // that keeps its palette entry at its bottom-right), palette entries inside it only:
        // the patch is cut down to those.
        let mut inner = near.clone();
        inner.get_pixel_mut(4, 3)[3] = 9;
        inner.get_pixel_mut(85, 66)[1] ^= 1;
        for (x, y) in [(30, 40), (52, 47)] {
            let p = inner.get_pixel_mut(x, y);
            p[0] = p[0].wrapping_add(128);
        }
        more.push(inner);
        more.push(frames[0].clone());
        let nq = palette(&more);
        let q = |p: &image::Rgba<u8>| nq.index_of(&[p[0], p[1], p[2], 255]);
        assert_eq!(q(more[5].get_pixel(40, 20)), q(more[4].get_pixel(40, 20)));
        assert_eq!(q(more[6].get_pixel(85, 66)), q(more[5].get_pixel(85, 66)));
        for (x, y) in [(30, 40), (52, 47)] {
            assert_ne!(q(more[6].get_pixel(x, y)), q(more[5].get_pixel(x, y)));
        }
        let mut cache = ColourCache::new();
        let colour = changed_rect(more[6].as_raw(), more[5].as_raw(), 90, 4);
        assert_eq!(colour, Some((4, 3, 86, 67)));
        let (rect, buf) = patch(&palette(&more), &mut cache, &more, 6, colour);
        assert_eq!(rect, (30, 40, 53, 48), "cut down to the changed entries");
        assert_eq!(buf.len(), 23 * 8);
        assert_eq!(
            encode_gif(path, &more, 25.0).unwrap(),
            plain_gif(&more, 25.0)
        );
    }

    #[test]
    fn changed_rect_bounds_every_difference_and_nothing_more() {
        let frames = changing_frames();
        let brute = |a: &[u8], b: &[u8], bpp: usize| {
            let diff: Vec<(usize, usize)> = (0..a.len())
                .filter(|&k| a[k] != b[k])
                .map(|k| ((k / bpp) % 90, (k / bpp) / 90))
                .collect();
            (!diff.is_empty()).then(|| {
                let xs = diff.iter().map(|d| d.0);
                let ys = diff.iter().map(|d| d.1);
                (
                    xs.clone().min().unwrap(),
                    ys.clone().min().unwrap(),
                    xs.max().unwrap() + 1,
                    ys.max().unwrap() + 1,
                )
            })
        };
        // On RGBA pixels, and on one byte a pixel (a frame's red channel).
        let red: Vec<Vec<u8>> = frames
            .iter()
            .map(|f| f.as_raw().iter().step_by(4).copied().collect())
            .collect();
        for (a, b) in [(0, 1), (1, 2), (0, 2), (1, 1)] {
            let (fa, fb) = (frames[a].as_raw(), frames[b].as_raw());
            assert_eq!(changed_rect(fb, fa, 90, 4), brute(fb, fa, 4), "{a}→{b}");
            assert_eq!(
                changed_rect(&red[b], &red[a], 90, 1),
                brute(&red[b], &red[a], 1),
                "{a}→{b}"
            );
        }
        let (f1, f2) = (frames[1].as_raw(), frames[2].as_raw());
        assert_eq!(changed_rect(f2, f1, 90, 4), Some((3, 2, 89, 61)));
        assert_eq!(changed_rect(f1, f1, 90, 4), None);
    }

    #[test]
    fn the_palette_samples_every_stride_th_pixel_of_the_run() {
        // 3 frames of 800×500 = 1.2 M pixels: stride 1, so every pixel; 5 frames: stride 2,
        // and the odd-sized frames make the sampled phase alternate between frames.
        for n in [3usize, 5] {
            let frames: Vec<image::RgbaImage> = (0..n)
                .map(|k| {
                    image::RgbaImage::from_fn(801, 499, |x, y| {
                        image::Rgba([(x % 256) as u8, (y % 256) as u8, (k * 40) as u8, 255])
                    })
                })
                .collect();
            let all: Vec<u8> = frames
                .iter()
                .flat_map(|f| f.as_raw().chunks_exact(4))
                .enumerate()
                .filter(|(k, _)| k % (n * 801 * 499 / 1_000_000).max(1) == 0)
                .flat_map(|(_, p)| [p[0], p[1], p[2], 255])
                .collect();
            let expected = NeuQuant::new(10, 255, &all).color_map_rgb();
            assert_eq!(palette(&frames).color_map_rgb(), expected, "{n} frames");
        }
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
        // The third changes two far corners only: its patch spans them, transparent between.
        let mut c = b.clone();
        c.put_pixel(2, 3, image::Rgba([40, 90, 220, 255]));
        c.put_pixel(61, 45, image::Rgba([230, 120, 40, 255]));
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("t.gif");
        write_gif(&p, &[a.clone(), b.clone(), c.clone()], 10.0).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut dec = opts.read_info(std::fs::File::open(&p).unwrap()).unwrap();
        let mut canvas = vec![0u8; w * h * 4];
        let (mut rects, mut transparent) = (Vec::new(), Vec::new());
        for expected in [&a, &b, &c] {
            let f = dec.read_next_frame().unwrap().unwrap().clone();
            rects.push((f.left, f.top, f.width, f.height));
            transparent.push(f.transparent);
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
        // The first frame is opaque, the later ones see through index 255 to the one before.
        let see_through = Some(TRANSPARENT);
        assert_eq!(transparent, [None, see_through, see_through]);
        // The second frame stored only the changed block, the third the box of its corners.
        assert_eq!(
            rects,
            vec![(0, 0, 64, 48), (40, 30, 16, 12), (2, 3, 60, 43)]
        );
    }
}
