//! MP4 (H.264) output: the frames a run draws as a video that journals, slides, browsers and
//! Jupyter take, at the full frame rate and size.
//!
//! - **Codec**: Cisco's OpenH264 (the `openh264` crate, built from source), Constrained Baseline
//!   profile, 4:2:0 chroma (`yuv420p`), one thread, so the same frames give the same bytes.
//!   The rate control aims at a bitrate; frame skipping is off, so every frame is in the file.
//!   A keyframe every 2 s of video lets a player seek.
//! - **Colour**: limited ("TV") range, the range every player assumes; BT.601 below 720 lines
//!   and BT.709 from 720 lines, the matrices players assume for those sizes when a file does
//!   not say, and the stream's VUI says which (colour primaries, transfer, matrix, range), so a
//!   player that reads it cannot get it wrong either.
//! - **Size**: H.264's 4:2:0 needs even dimensions; an odd width or height gets one more column
//!   or row, a copy of the last. Transparent pixels are composited over white (MP4 has no alpha).
//! - **Container**: `muxide`, a pure-Rust muxer, with `moov` first ("fast start", so a browser
//!   plays while downloading). The file's title (`©nam`) names jetflex, the scene and the
//!   playback speed against real time: how jetflex recognises its own MP4 before replacing one
//!   ([`mp4_is_ours`]).

use std::path::Path;

use rayon::prelude::*;

use super::write_atomic;
use crate::error::{Error, Result};

/// How to encode a video: frame rate, bitrate and the title written into the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Mp4Settings {
    /// Frames per second of video.
    pub fps: f64,
    /// Target bitrate (kbit/s); [`default_bitrate_kbps`] when `None`.
    pub bitrate_kbps: Option<u32>,
    /// Simulated seconds per second of video (the scene's `render.playback`), written into the
    /// title.
    pub playback: f64,
    /// What the video shows (the scene's name), written into the title.
    pub name: String,
}

/// The first word of the title of every MP4 jetflex writes.
pub const MP4_TITLE_PREFIX: &str = "jetflex";

/// Lowest bitrate a video is encoded at (kbit/s): below it H.264 at these sizes is a smear.
pub const MIN_BITRATE_KBPS: u32 = 16;

/// Highest bitrate a scene may ask for (kbit/s): 100 Mbit/s, above any delivery format.
pub const MAX_BITRATE_KBPS: u32 = 100_000;

/// Bits per pixel and frame of [`default_bitrate_kbps`]: far above camera video's usual 0.1,
/// because rendered frames are all hard edges (the ground's grid lines, the actuators'
/// outlines, text). Measured on the first 1.5 s of the quadruped at 360×270 and 20 fps (its
/// ground grid and trail are the hardest frames jetflex draws), worst frame's PSNR against its
/// PNG: 28.8 dB at 0.1 bit/px, 33.9 at 0.4, 36.5 at 0.8 and no better above (4:2:0 chroma
/// costs the last dBs at coloured edges); Model D reaches 38.5 dB. At 0.75 the quadruped's
/// MP4 is a fifth of its GIF.
pub const DEFAULT_BITS_PER_PIXEL: f64 = 0.75;

/// The bitrate (kbit/s) a video of `width`×`height` at `fps` gets when the scene names none:
/// [`DEFAULT_BITS_PER_PIXEL`] per pixel and frame, at least 200 kbit/s (3240 kbit/s at
/// 480×360 and 25 fps, 1458 at 360×270 and 20).
pub fn default_bitrate_kbps(width: u32, height: u32, fps: f64) -> u32 {
    let kbps = DEFAULT_BITS_PER_PIXEL * width as f64 * height as f64 * fps / 1000.0;
    (kbps.round() as u32).clamp(200, MAX_BITRATE_KBPS)
}

impl Mp4Settings {
    /// The title written into the file: `jetflex: NAME, playback P× real time`.
    pub fn title(&self) -> String {
        format!(
            "{MP4_TITLE_PREFIX}: {}, playback {}× real time ({} simulated s per video s)",
            self.name,
            fmt_g(self.playback),
            fmt_g(self.playback)
        )
    }
}

/// A number without trailing zeros (`0.25`, `1`).
fn fmt_g(x: f64) -> String {
    let s = format!("{x:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// What an encoded MP4 came out as.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mp4Fit {
    /// Frame rate written (frames per second; every frame is written).
    pub fps: f64,
    /// Size written (px): the frames' size, rounded up to even.
    pub width: u32,
    /// Size written (px).
    pub height: u32,
    /// Bitrate the encoder aimed at (kbit/s).
    pub bitrate_kbps: u32,
    /// File size (bytes).
    pub bytes: usize,
}

/// The colour matrix of a video `height` lines tall: BT.709 from 720 lines, BT.601 below.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Matrix {
    /// ITU-R BT.601 (SMPTE 170M): Kr 0.299, Kb 0.114.
    Bt601,
    /// ITU-R BT.709: Kr 0.2126, Kb 0.0722.
    Bt709,
}

impl Matrix {
    /// The matrix a video `height` lines tall is written with.
    pub fn for_height(height: u32) -> Self {
        if height >= 720 {
            Self::Bt709
        } else {
            Self::Bt601
        }
    }

    /// `(Kr, Kb)`: the red and blue weights of luma.
    pub fn kr_kb(self) -> (f32, f32) {
        match self {
            Self::Bt601 => (0.299, 0.114),
            Self::Bt709 => (0.2126, 0.0722),
        }
    }

    fn vui(self) -> openh264::encoder::VuiConfig {
        match self {
            Self::Bt601 => openh264::encoder::VuiConfig::bt601(),
            Self::Bt709 => openh264::encoder::VuiConfig::bt709(),
        }
    }
}

/// `n` rounded up to even.
fn even(n: u32) -> u32 {
    n + n % 2
}

/// One RGBA frame as planar 4:2:0 YUV (I420: Y, then U, then V), limited range, in `matrix`,
/// `even(w)`×`even(h)` with the last column/row repeated where `w`/`h` is odd; alpha composited
/// over white. Chroma is the mean of each 2×2 block's colour.
pub fn rgba_to_i420(img: &image::RgbaImage, matrix: Matrix) -> Vec<u8> {
    let (w, h) = img.dimensions();
    let (ew, eh) = (even(w) as usize, even(h) as usize);
    let (kr, kb) = matrix.kr_kb();
    let kg = 1.0 - kr - kb;
    let rgb = |x: usize, y: usize| -> [f32; 3] {
        let p = img.get_pixel(x.min(w as usize - 1) as u32, y.min(h as usize - 1) as u32);
        let a = p[3] as f32 / 255.0;
        [0, 1, 2].map(|c| p[c] as f32 * a + 255.0 * (1.0 - a))
    };
    let luma = |[r, g, b]: [f32; 3]| kr * r + kg * g + kb * b;
    let mut out = vec![0u8; ew * eh * 3 / 2];
    let (ys, uv) = out.split_at_mut(ew * eh);
    let (us, vs) = uv.split_at_mut(ew * eh / 4);
    for y in 0..eh {
        for x in 0..ew {
            ys[y * ew + x] = (16.0 + 219.0 / 255.0 * luma(rgb(x, y))).round() as u8;
        }
    }
    for cy in 0..eh / 2 {
        for cx in 0..ew / 2 {
            let mut m = [0.0f32; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = rgb(2 * cx + dx, 2 * cy + dy);
                for c in 0..3 {
                    m[c] += 0.25 * p[c];
                }
            }
            let l = luma(m);
            let i = cy * (ew / 2) + cx;
            us[i] = (128.0 + 224.0 / 255.0 * (m[2] - l) / (2.0 * (1.0 - kb))).round() as u8;
            vs[i] = (128.0 + 224.0 / 255.0 * (m[0] - l) / (2.0 * (1.0 - kr))).round() as u8;
        }
    }
    out
}

/// Writes `frames` (all the same size) as an MP4 at `settings`, atomically.
pub fn write_mp4(
    path: &Path,
    frames: &[image::RgbaImage],
    settings: &Mp4Settings,
) -> Result<Mp4Fit> {
    let (bytes, fit) = encode_mp4(path, frames, settings)?;
    write_atomic(path, &bytes)?;
    Ok(fit)
}

/// Writes an MP4 no larger than `max_bytes`, every frame kept at its size: while it is too
/// large, the bitrate is lowered in proportion to the excess (with 10% to spare), down to
/// [`MIN_BITRATE_KBPS`]. Fails, writing nothing, if even that does not fit.
pub fn write_mp4_within(
    path: &Path,
    frames: &[image::RgbaImage],
    settings: &Mp4Settings,
    max_bytes: usize,
) -> Result<Mp4Fit> {
    let mut s = settings.clone();
    loop {
        let (bytes, fit) = encode_mp4(path, frames, &s)?;
        if bytes.len() <= max_bytes {
            write_atomic(path, &bytes)?;
            return Ok(fit);
        }
        if fit.bitrate_kbps <= MIN_BITRATE_KBPS {
            return Err(Error::Encode {
                path: path.to_path_buf(),
                what: "mp4",
                message: format!(
                    "cannot fit {} KiB: at the lowest bitrate ({MIN_BITRATE_KBPS} kbit/s) the video is {} KiB; raise --max-kib or shorten the run",
                    max_bytes / 1024,
                    bytes.len().div_ceil(1024)
                ),
            });
        }
        let lower = fit.bitrate_kbps as f64 * 0.9 * max_bytes as f64 / bytes.len() as f64;
        s.bitrate_kbps = Some((lower.floor() as u32).clamp(MIN_BITRATE_KBPS, fit.bitrate_kbps - 1));
    }
}

/// Encodes `frames` as MP4 bytes (see the module docs); `path` only names errors.
pub fn encode_mp4(
    path: &Path,
    frames: &[image::RgbaImage],
    settings: &Mp4Settings,
) -> Result<(Vec<u8>, Mp4Fit)> {
    let err = |message: String| Error::Encode {
        path: path.to_path_buf(),
        what: "mp4",
        message,
    };
    let Some(first) = frames.first() else {
        return Err(err("no frames to write".into()));
    };
    if frames.len() < 2 {
        // MP4 gives a sample the time to the next one; a lone frame would last one tick.
        return Err(err(
            "one frame is not a video: run for at least two frames (longer than render.playback / render.fps), or write a PNG".into(),
        ));
    }
    let (w, h) = first.dimensions();
    if frames.iter().any(|f| f.dimensions() != (w, h)) {
        return Err(err("frames differ in size".into()));
    }
    let (ew, eh) = (even(w), even(h));
    if ew.max(eh) > 3840 || ew.min(eh) > 2160 {
        return Err(err(format!(
            "{w}×{h} is larger than the H.264 encoder takes (3840×2160): lower render.width/height"
        )));
    }
    let fps = settings.fps;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(err(format!("frame rate must be positive (got {fps})")));
    }
    let kbps = settings
        .bitrate_kbps
        .unwrap_or_else(|| default_bitrate_kbps(ew, eh, fps))
        .clamp(MIN_BITRATE_KBPS, MAX_BITRATE_KBPS);
    let matrix = Matrix::for_height(eh);
    let gop = (2.0 * fps).round().max(1.0) as u32;
    let config = openh264::encoder::EncoderConfig::new()
        .bitrate(openh264::encoder::BitRate::from_bps(kbps * 1000))
        .max_frame_rate(openh264::encoder::FrameRate::from_hz(fps as f32))
        .rate_control_mode(openh264::encoder::RateControlMode::Bitrate)
        .skip_frames(false)
        .num_threads(1)
        .intra_frame_period(openh264::encoder::IntraFramePeriod::from_num_frames(gop))
        .vui(matrix.vui());
    let mut encoder =
        openh264::encoder::Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
            .map_err(|e| err(format!("cannot start the H.264 encoder: {e}")))?;
    // OpenH264 logs its parameter checks to stderr when it starts, at warning level, before
    // openh264-rs applies the configured (quiet) trace level; among them that a bitrate "can't be
    // controlled" without frame skipping, which jetflex turns off on purpose (the size cap
    // re-encodes instead). The library never prints: quiet it first. SetOption takes the trace
    // level before initialisation (welsEncoderExt.cpp, CWelsH264SVCEncoder::SetOption).
    let mut quiet = openh264_sys2::WELS_LOG_QUIET as std::os::raw::c_int;
    // SAFETY: the encoder was created (WelsCreateSVCEncoder) by with_api_config, and the option
    // points to a live int for the call's duration, as the API asks.
    let rc = unsafe {
        encoder.raw_api().set_option(
            openh264_sys2::ENCODER_OPTION_TRACE_LEVEL,
            (&raw mut quiet).cast(),
        )
    };
    if rc != 0 {
        return Err(err(format!(
            "cannot quiet the H.264 encoder's log (code {rc})"
        )));
    }
    let metadata = muxide::api::Metadata::new()
        .with_title(settings.title())
        .with_language("und");
    let mut muxer = muxide::api::MuxerBuilder::new(std::io::Cursor::new(Vec::new()))
        .video(muxide::api::VideoCodec::H264, ew, eh, fps)
        .with_metadata(metadata)
        .with_fast_start(true)
        .build()
        .map_err(|e| err(format!("cannot start the MP4 muxer: {e}")))?;
    // The colour conversion, frame by frame in parallel, a window at a time (memory stays at a
    // window of YUV frames); the encoder itself is sequential.
    let window = 4 * rayon::current_num_threads().max(1);
    let mut packet = Vec::new();
    for (c, chunk) in frames.chunks(window).enumerate() {
        let yuv: Vec<Vec<u8>> = chunk.par_iter().map(|f| rgba_to_i420(f, matrix)).collect();
        for (k, planes) in yuv.into_iter().enumerate() {
            crate::interrupt::check()?;
            let i = c * window + k;
            let src = openh264::formats::YUVBuffer::from_vec(planes, ew as usize, eh as usize);
            let pts = i as f64 / fps;
            let stream = encoder
                .encode_at(
                    &src,
                    openh264::Timestamp::from_millis((pts * 1000.0).round() as u64),
                )
                .map_err(|e| err(format!("frame {i}: {e}")))?;
            let key = matches!(
                stream.frame_type(),
                openh264::encoder::FrameType::IDR | openh264::encoder::FrameType::I
            );
            packet.clear();
            stream.write_vec(&mut packet);
            if packet.is_empty() {
                return Err(err(format!("frame {i}: the encoder skipped it")));
            }
            muxer
                .write_video(pts, &packet, key)
                .map_err(|e| err(format!("frame {i}: {e}")))?;
        }
    }
    muxer.finish_in_place().map_err(|e| err(e.to_string()))?;
    let bytes = muxer.into_writer().into_inner();
    let fit = Mp4Fit {
        fps,
        width: ew,
        height: eh,
        bitrate_kbps: kbps,
        bytes: bytes.len(),
    };
    Ok((bytes, fit))
}

/// The boxes directly inside `data` (an MP4 box's payload): `(type, payload)`; stops at the
/// first malformed header.
fn boxes(data: &[u8]) -> impl Iterator<Item = ([u8; 4], &[u8])> {
    let mut rest = data;
    std::iter::from_fn(move || {
        if rest.len() < 8 {
            return None;
        }
        let size = u32::from_be_bytes(rest[0..4].try_into().expect("4 bytes")) as usize;
        let kind: [u8; 4] = rest[4..8].try_into().expect("4 bytes");
        if size < 8 || size > rest.len() {
            return None;
        }
        let payload = &rest[8..size];
        rest = &rest[size..];
        Some((kind, payload))
    })
}

/// The first box of type `kind` directly inside `data`.
fn child<'a>(data: &'a [u8], kind: &[u8; 4]) -> Option<&'a [u8]> {
    boxes(data).find(|(k, _)| k == kind).map(|(_, p)| p)
}

/// The title (`moov/udta/meta/ilst/©nam`) of the MP4 `bytes`, if it has one.
pub fn mp4_title(bytes: &[u8]) -> Option<String> {
    let moov = child(bytes, b"moov")?;
    let meta = child(child(moov, b"udta")?, b"meta")?;
    // `meta` is a full box: 4 bytes of version and flags before its children.
    let ilst = child(meta.get(4..)?, b"ilst")?;
    let data = child(child(ilst, b"\xa9nam")?, b"data")?;
    // `data`: 4 bytes of type, 4 of locale, then the text.
    String::from_utf8(data.get(8..)?.to_vec()).ok()
}

/// Whether the file at `path` is an MP4 that jetflex wrote (its title starts with
/// [`MP4_TITLE_PREFIX`]). jetflex writes `moov` at the front, so only the start of the file
/// is read.
pub fn mp4_is_ours(path: &Path) -> bool {
    use std::io::Read as _;
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    let mut head = Vec::new();
    if file.take(1 << 20).read_to_end(&mut head).is_err() {
        return false;
    }
    mp4_title(&head).is_some_and(|t| t.split(':').next() == Some(MP4_TITLE_PREFIX))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> Mp4Settings {
        Mp4Settings {
            fps: 20.0,
            bitrate_kbps: None,
            playback: 0.25,
            name: "test".into(),
        }
    }

    /// A moving gradient: something an encoder must really code.
    fn frames(n: usize, w: u32, h: u32) -> Vec<image::RgbaImage> {
        (0..n)
            .map(|i| {
                image::RgbaImage::from_fn(w, h, |x, y| {
                    let d = ((x as i64 - 4 * i as i64 - 20).pow(2) + (y as i64 - 30).pow(2)) < 200;
                    if d {
                        image::Rgba([200, 40, 40, 255])
                    } else {
                        image::Rgba([(x * 2) as u8, (y * 2) as u8, 120, 255])
                    }
                })
            })
            .collect()
    }

    #[test]
    fn limited_range_matrices_map_black_white_and_primaries_to_the_standards_codes() {
        // BT.601 (Rec. ITU-R BT.601-7, Table 3): white Y 235, black Y 16, grey chroma 128;
        // pure red Y = 16 + 219·0.299 = 81.48 → 81, Cr = 128 + 112 = 240.
        let px = |c: [u8; 4]| image::RgbaImage::from_pixel(2, 2, image::Rgba(c));
        let yuv = |c, m| rgba_to_i420(&px(c), m);
        assert_eq!(
            yuv([255, 255, 255, 255], Matrix::Bt601),
            [235, 235, 235, 235, 128, 128]
        );
        assert_eq!(
            yuv([0, 0, 0, 255], Matrix::Bt601),
            [16, 16, 16, 16, 128, 128]
        );
        let red = yuv([255, 0, 0, 255], Matrix::Bt601);
        assert_eq!((red[0], red[5]), (81, 240));
        let blue = yuv([0, 0, 255, 255], Matrix::Bt709);
        // BT.709: Y = 16 + 219·0.0722 = 31.8, Cb = 240.
        assert_eq!((blue[0], blue[4]), (32, 240));
        // A transparent pixel is white.
        assert_eq!(yuv([0, 0, 0, 0], Matrix::Bt709)[0], 235);
    }

    #[test]
    fn odd_sizes_are_padded_with_the_last_column_and_row() {
        let img = image::RgbaImage::from_fn(3, 1, |x, _| {
            image::Rgba(if x == 2 { [255; 4] } else { [0, 0, 0, 255] })
        });
        let yuv = rgba_to_i420(&img, Matrix::Bt601);
        // 4×2 luma: the third column repeated into the fourth, the row into the second.
        assert_eq!(&yuv[..8], &[16, 16, 235, 235, 16, 16, 235, 235]);
        assert_eq!(yuv.len(), 8 + 2 + 2);
    }

    #[test]
    fn the_same_frames_give_the_same_bytes_and_the_title_names_jetflex() {
        let f = frames(12, 64, 48);
        let (a, fit) = encode_mp4(Path::new("a.mp4"), &f, &settings()).unwrap();
        let (b, _) = encode_mp4(Path::new("a.mp4"), &f, &settings()).unwrap();
        assert_eq!(a, b);
        assert_eq!((fit.width, fit.height, fit.bytes), (64, 48, a.len()));
        let title = mp4_title(&a).unwrap();
        assert!(
            title.starts_with("jetflex: test, playback 0.25× real time"),
            "{title}"
        );
    }

    #[test]
    fn only_mp4s_jetflex_wrote_are_ours() {
        let tmp = tempfile::tempdir().unwrap();
        let ours = tmp.path().join("ours.mp4");
        write_mp4(&ours, &frames(3, 32, 32), &settings()).unwrap();
        assert!(mp4_is_ours(&ours));
        let other = tmp.path().join("other.mp4");
        let (mut bytes, _) = encode_mp4(&other, &frames(3, 32, 32), &settings()).unwrap();
        // Another program's title: same length, another first word.
        let at = bytes.windows(7).position(|w| w == b"jetflex").unwrap();
        bytes[at..at + 7].copy_from_slice(b"ffmpeg!");
        std::fs::write(&other, &bytes).unwrap();
        assert!(!mp4_is_ours(&other));
        std::fs::write(&other, b"not a video").unwrap();
        assert!(!mp4_is_ours(&other));
        assert!(!mp4_is_ours(&tmp.path().join("missing.mp4")));
    }

    #[test]
    fn a_size_cap_lowers_the_bitrate_and_keeps_every_frame() {
        let tmp = tempfile::tempdir().unwrap();
        let f = frames(40, 160, 120);
        let s = Mp4Settings {
            bitrate_kbps: Some(2000),
            ..settings()
        };
        let free = write_mp4(&tmp.path().join("free.mp4"), &f, &s).unwrap();
        let cap = free.bytes / 2;
        let fit = write_mp4_within(&tmp.path().join("cap.mp4"), &f, &s, cap).unwrap();
        assert!(fit.bytes <= cap, "{} > {cap}", fit.bytes);
        assert!(fit.bitrate_kbps < 2000);
        assert_eq!((fit.fps, fit.width, fit.height), (20.0, 160, 120));
        let err = write_mp4_within(&tmp.path().join("tiny.mp4"), &f, &s, 100).unwrap_err();
        assert!(err.to_string().contains("raise --max-kib"), "{err}");
        assert!(!tmp.path().join("tiny.mp4").exists());
    }

    #[test]
    fn no_frames_one_frame_or_mixed_sizes_are_errors() {
        let p = Path::new("x.mp4");
        assert!(encode_mp4(p, &[], &settings()).is_err());
        let one = encode_mp4(p, &frames(1, 32, 32), &settings())
            .unwrap_err()
            .to_string();
        assert!(one.contains("at least two frames"), "{one}");
        let mut f = frames(2, 32, 32);
        f.push(image::RgbaImage::new(16, 16));
        let e = encode_mp4(p, &f, &settings()).unwrap_err().to_string();
        assert!(e.contains("x.mp4") && e.contains("differ in size"), "{e}");
    }
}
