//! Contract: `jetflex run --video mp4` writes an H.264 MP4 that a reader independent of the
//! muxer that wrote it (the `mp4` crate) and a decoder independent of the encoder (OpenH264's
//! decoder, turned back into RGB here with the BT.601 formulas) read back as the run's own
//! frames: every frame, at the scene's frame rate, for n/fps seconds, each within
//! [`MIN_PSNR_DB`] of its PNG; smaller than the GIF of the same frames. A size cap lowers the
//! bitrate and keeps every frame; bad output paths and bad settings are refused as for GIF.

use std::io::BufReader;
use std::path::Path;

use crate::cli::{error_line, jetflex};
use crate::common::root;

/// The least PSNR (dB, over R, G and B) a decoded frame may have against the PNG it was
/// encoded from, at the default bitrate. Measured here (tests/video.rs's frames, 0.75 bit per
/// pixel): the quadruped's worst frame 36.5 dB, Model D's 38.5. 33 dB leaves 3 dB for a
/// machine that draws its frames slightly differently, and is far above what decoding the
/// limited range as full gives (23 dB on both scenes, measured). The matrix (BT.601 against
/// BT.709) is not caught by PSNR on these nearly grey frames (38.4 dB either way); the Python
/// tests check the stream's colour tags instead.
pub const MIN_PSNR_DB: f64 = 33.0;

/// What the independent reader found in an MP4.
pub struct Mp4Read {
    /// The sample entry's codec (`avc1`).
    pub codec: String,
    /// AVC profile (66: Baseline) and its constraint flags (0xC0: Constrained Baseline).
    pub profile: (u8, u8),
    pub width: u16,
    pub height: u16,
    /// Samples (frames) in the video track.
    pub samples: u32,
    /// The track's duration (s).
    pub duration_s: f64,
    /// Frame durations (s), each.
    pub frame_s: Vec<f64>,
    /// The decoded frames, RGB, at the file's (even) size.
    pub frames: Vec<image::RgbImage>,
}

/// Reads `path` with the `mp4` crate and decodes every sample with OpenH264's decoder.
pub fn read_mp4(path: &Path) -> Mp4Read {
    let file = std::fs::File::open(path).unwrap();
    let size = file.metadata().unwrap().len();
    let mut reader = mp4::Mp4Reader::read_header(BufReader::new(file), size).unwrap();
    let (&id, track) = reader.tracks().iter().next().expect("a track");
    assert_eq!(reader.tracks().len(), 1, "one (video) track");
    let codec = track.box_type().unwrap().to_string();
    let avcc = &track
        .trak
        .mdia
        .minf
        .stbl
        .stsd
        .avc1
        .as_ref()
        .expect("avc1")
        .avcc;
    let profile = (avcc.avc_profile_indication, avcc.profile_compatibility);
    let sps = track.sequence_parameter_set().unwrap().to_vec();
    let pps = track.picture_parameter_set().unwrap().to_vec();
    let (width, height) = (track.width(), track.height());
    let timescale = track.timescale() as f64;
    let duration_s = track.duration().as_secs_f64();
    let samples = reader.sample_count(id).unwrap();
    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let start = [0u8, 0, 0, 1];
    let mut frames = Vec::new();
    let mut frame_s = Vec::new();
    for k in 1..=samples {
        let s = reader.read_sample(id, k).unwrap().expect("sample");
        frame_s.push(s.duration as f64 / timescale);
        // Length-prefixed NAL units → Annex B, with the parameter sets before the first.
        let mut annexb = Vec::new();
        if k == 1 {
            for ps in [&sps, &pps] {
                annexb.extend_from_slice(&start);
                annexb.extend_from_slice(ps);
            }
        }
        let mut rest: &[u8] = &s.bytes;
        while rest.len() >= 4 {
            let n = u32::from_be_bytes(rest[..4].try_into().unwrap()) as usize;
            annexb.extend_from_slice(&start);
            annexb.extend_from_slice(&rest[4..4 + n]);
            rest = &rest[4 + n..];
        }
        if let Some(yuv) = decoder.decode(&annexb).unwrap() {
            frames.push(bt601_to_rgb(&yuv));
        }
    }
    for yuv in decoder.flush_remaining().unwrap() {
        frames.push(bt601_to_rgb(&yuv));
    }
    Mp4Read {
        codec,
        profile,
        width,
        height,
        samples,
        duration_s,
        frame_s,
        frames,
    }
}

/// Limited-range BT.601 (ITU-R BT.601-7) to 8-bit RGB: Y' = (Y − 16)·255/219,
/// Pb, Pr = (C − 128)·255/224, R = Y' + 1.402·Pr, B = Y' + 1.772·Pb, G from the luma weights.
fn bt601_to_rgb(yuv: &impl openh264::formats::YUVSource) -> image::RgbImage {
    let (w, h) = yuv.dimensions();
    let (sy, su, sv) = yuv.strides();
    let (kr, kb) = (0.299f64, 0.114f64);
    let kg = 1.0 - kr - kb;
    image::RgbImage::from_fn(w as u32, h as u32, |x, y| {
        let (x, y) = (x as usize, y as usize);
        let l = (yuv.y()[y * sy + x] as f64 - 16.0) * 255.0 / 219.0;
        let pb = (yuv.u()[y / 2 * su + x / 2] as f64 - 128.0) * 255.0 / 224.0;
        let pr = (yuv.v()[y / 2 * sv + x / 2] as f64 - 128.0) * 255.0 / 224.0;
        let r = l + 2.0 * (1.0 - kr) * pr;
        let b = l + 2.0 * (1.0 - kb) * pb;
        let g = (l - kr * r - kb * b) / kg;
        image::Rgb([r, g, b].map(|c| c.round().clamp(0.0, 255.0) as u8))
    })
}

/// PSNR (dB) of `decoded` against `png` over R, G and B of `png`'s pixels (the decoded frame
/// may be a column or row larger: H.264's even size).
pub fn psnr(png: &image::RgbaImage, decoded: &image::RgbImage) -> f64 {
    let mut se = 0.0;
    for (x, y, p) in png.enumerate_pixels() {
        let q = decoded.get_pixel(x, y);
        for c in 0..3 {
            se += (p[c] as f64 - q[c] as f64).powi(2);
        }
    }
    let mse = se / (3.0 * png.width() as f64 * png.height() as f64);
    10.0 * (255.0f64.powi(2) / mse.max(1e-12)).log10()
}

/// The PNG frames of a run directory, in order.
fn pngs(out: &Path) -> Vec<image::RgbaImage> {
    let mut names: Vec<_> = std::fs::read_dir(out.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| image::open(p).unwrap().to_rgba8())
        .collect()
}

/// Runs `scene` for `duration` s with `--video both` into `tmp/out`; checks the MP4 against
/// the PNGs, and that it is smaller than the GIF of the same frames.
fn run_both(tmp: &Path, scene: &str, duration: &str, fps: f64) {
    let scene = root().join(scene);
    let o = jetflex(
        tmp,
        &[
            "run",
            scene.to_str().unwrap(),
            "--duration",
            duration,
            "--video",
            "both",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("OpenH264"), "the encoder is quiet: {err}");
    let out = tmp.join("out");
    let name = scene.file_stem().unwrap().to_str().unwrap();
    let mp4 = out.join(format!("{name}.mp4"));
    let png = pngs(&out);
    let read = read_mp4(&mp4);
    assert_eq!(read.codec, "avc1");
    assert_eq!(read.profile, (66, 0xC0), "Constrained Baseline");
    let (w, h) = png[0].dimensions();
    assert_eq!(
        (read.width as u32, read.height as u32),
        (w + w % 2, h + h % 2)
    );
    assert_eq!(read.samples as usize, png.len(), "every frame is a sample");
    assert_eq!(
        read.frames.len(),
        png.len(),
        "every sample decodes to a frame"
    );
    for d in &read.frame_s {
        assert!(
            (d - 1.0 / fps).abs() < 1e-4,
            "frame lasts {d} s at {fps} fps"
        );
    }
    let want = png.len() as f64 / fps;
    assert!(
        (read.duration_s - want).abs() < 1e-3,
        "{} s, want {want}",
        read.duration_s
    );
    let worst = png
        .iter()
        .zip(&read.frames)
        .map(|(p, d)| psnr(p, d))
        .fold(f64::INFINITY, f64::min);
    assert!(worst >= MIN_PSNR_DB, "worst frame {worst:.1} dB");
    // The frames decode in order: each matches its own PNG better than its neighbours'.
    for k in 1..png.len() - 1 {
        let own = psnr(&png[k], &read.frames[k]);
        if png[k] != png[k - 1] {
            assert!(own > psnr(&png[k - 1], &read.frames[k]), "frame {k}");
        }
    }
    let gif = std::fs::metadata(out.join(format!("{name}.gif")))
        .unwrap()
        .len();
    let mp4 = std::fs::metadata(&mp4).unwrap().len();
    assert!(mp4 < gif, "MP4 {mp4} B, GIF {gif} B");
    eprintln!("{name} {duration} s: MP4 {mp4} B, GIF {gif} B, worst frame {worst:.1} dB");
}

#[test]
fn model_d_s_mp4_decodes_to_its_frames_and_is_smaller_than_its_gif() {
    run_both(
        tempfile::tempdir().unwrap().path(),
        "scenes/model_d.toml",
        "1",
        20.0,
    );
}

#[test]
fn the_quadruped_s_walk_decodes_at_full_frame_rate_and_is_smaller_than_its_gif() {
    run_both(
        tempfile::tempdir().unwrap().path(),
        "scenes/quadruped.toml",
        "1.5",
        20.0,
    );
}

#[test]
fn a_size_cap_lowers_the_bitrate_and_keeps_every_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    // `run --video mp4` of 2 s of Model D into `out`, with `extra` arguments.
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec!["run", scene.to_str().unwrap(), "--duration", "2"];
        args.extend_from_slice(&["--video", "mp4", "--out", out]);
        args.extend_from_slice(extra);
        jetflex(tmp.path(), &args)
    };
    let ok = |out: &str, extra: &[&str]| {
        let o = run(out, extra);
        assert!(o.status.success(), "{}", error_line(&o));
        tmp.path().join(out).join("model_d.mp4")
    };
    let rate = ["--set", "render.video_bitrate_kbps=2000"];
    let free = ok("free", &rate);
    let free_bytes = std::fs::metadata(&free).unwrap().len();
    let cap_kib = (free_bytes / 1024 / 2).max(1);
    let cap = cap_kib.to_string();
    let capped = ok("cap", &[&rate[..], &["--max-kib", &cap]].concat());
    let capped_bytes = std::fs::metadata(&capped).unwrap().len();
    assert!(
        capped_bytes <= cap_kib * 1024,
        "{capped_bytes} > {cap_kib} KiB"
    );
    let (a, b) = (read_mp4(&free), read_mp4(&capped));
    assert_eq!(a.samples, b.samples, "no frame dropped");
    assert_eq!(
        (a.width, a.height),
        (b.width, b.height),
        "nor the size lowered"
    );
    assert!(!tmp.path().join("free/model_d.gif").exists());
    // A cap no bitrate reaches: an error naming the fix, and no output directory.
    let o = run("tiny", &["--max-kib", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", error_line(&o));
    assert!(
        error_line(&o).contains("raise --max-kib"),
        "{}",
        error_line(&o)
    );
    assert!(!tmp.path().join("tiny").exists());
}

#[test]
fn bad_video_settings_are_one_line_errors_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    for (set, field, fix) in [
        ("render.video=webm", "render.video", "\"mp4\""),
        (
            "render.video_bitrate_kbps=5",
            "render.video_bitrate_kbps",
            "between 16 and 100000",
        ),
    ] {
        let o = jetflex(
            tmp.path(),
            &["run", scene.to_str().unwrap(), "--set", set, "--out", "o"],
        );
        assert_eq!(o.status.code(), Some(2), "{set}");
        let line = error_line(&o);
        assert!(line.contains(field) && line.contains(fix), "{set}: {line}");
        assert!(!tmp.path().join("o").exists());
    }
    // `gif = false` with `video = "gif"` contradict each other.
    let text = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("[render]", "[render]\ngif = false\nvideo = \"both\"");
    std::fs::write(tmp.path().join("s.toml"), text).unwrap();
    let o = jetflex(tmp.path(), &["check", "s.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(error_line(&o).contains("render.gif"), "{}", error_line(&o));
}

#[test]
fn snapshot_s_clip_is_the_run_s_frames_in_one_file_and_never_replaces_a_foreign_one() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let s = scene.to_str().unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "snapshot", s, "--at", "1", "--video", "c.mp4", "--out", "f.png",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let o = jetflex(
        tmp.path(),
        &["snapshot", s, "--at", "1", "--video", "c.gif"],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let o = jetflex(tmp.path(), &["run", s, "--duration", "1", "--out", "run"]);
    assert!(o.status.success(), "{}", error_line(&o));
    let png = pngs(&tmp.path().join("run"));
    let clip = read_mp4(&tmp.path().join("c.mp4"));
    assert_eq!(clip.frames.len(), png.len(), "the run's 21 frames");
    for (p, d) in png.iter().zip(&clip.frames) {
        assert!(psnr(p, d) >= MIN_PSNR_DB);
    }
    // The PNG is the clip's last frame.
    let last = image::open(tmp.path().join("f.png")).unwrap().to_rgba8();
    assert_eq!(&last, png.last().unwrap());
    let gif = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(tmp.path().join("c.gif")).unwrap())
        .unwrap()
        .into_iter()
        .count();
    assert_eq!(gif, png.len());
    // A file jetflex did not write, and a name that is no video: exit 2, nothing touched.
    std::fs::write(tmp.path().join("mine.mp4"), b"mine").unwrap();
    for (v, says) in [
        ("mine.mp4", "not a video jetflex wrote"),
        ("c.webm", ".gif or .mp4"),
    ] {
        let o = jetflex(
            tmp.path(),
            &["snapshot", s, "--at", "1", "--video", v, "--out", "g.png"],
        );
        assert_eq!(o.status.code(), Some(2), "{v}");
        assert!(error_line(&o).contains(says), "{v}: {}", error_line(&o));
        assert!(
            !tmp.path().join("g.png").exists(),
            "{v}: the PNG is not written either"
        );
    }
    assert_eq!(std::fs::read(tmp.path().join("mine.mp4")).unwrap(), b"mine");
}

#[test]
fn an_odd_frame_size_is_padded_to_even_and_decodes_to_the_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/model_d.toml");
    let s = scene.to_str().unwrap();
    let sets = ["--set", "render.width=201", "--set", "render.height=151"];
    let mut args = vec![
        "run",
        s,
        "--duration",
        "0.5",
        "--video",
        "mp4",
        "--out",
        "out",
    ];
    args.extend(sets);
    let o = jetflex(tmp.path(), &args);
    assert!(o.status.success(), "{}", error_line(&o));
    let png = pngs(&tmp.path().join("out"));
    assert_eq!(png[0].dimensions(), (201, 151));
    let read = read_mp4(&tmp.path().join("out/model_d.mp4"));
    assert_eq!((read.width, read.height), (202, 152));
    assert_eq!(read.frames.len(), png.len());
    for (p, d) in png.iter().zip(&read.frames) {
        assert!(psnr(p, d) >= MIN_PSNR_DB, "{:.1} dB", psnr(p, d));
        // The added column and row repeat the last ones (within the codec's error).
        for y in 0..151 {
            let (a, b) = (d.get_pixel(200, y), d.get_pixel(201, y));
            assert!(
                (0..3).all(|c| (a[c] as i32 - b[c] as i32).abs() <= 24),
                "row {y}: {a:?} {b:?}"
            );
        }
    }
}
