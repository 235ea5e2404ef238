//! Everything jetflex writes: trace CSV, summary JSON, PNG frames, GIF and MP4. Writes are atomic: a run
//! stages its whole output directory and renames it into place only when everything succeeded,
//! and single files go through a temporary name, so a failed run leaves nothing half-written.

mod gif_out;
mod mp4_out;
pub mod report;
mod stage;

pub use gif_out::{GifFit, encode_gif, gif_delays_cs, gif_is_ours, write_gif, write_gif_within};
pub use mp4_out::{
    DEFAULT_BITS_PER_PIXEL, MAX_BITRATE_KBPS, MIN_BITRATE_KBPS, MP4_TITLE_PREFIX, Matrix, Mp4Fit,
    Mp4Settings, default_bitrate_kbps, encode_mp4, mp4_is_ours, mp4_title, rgba_to_i420, write_mp4,
    write_mp4_within,
};
pub use stage::{
    MARKER, StagedDir, fresh_dir, marked_dir, may_replace_dir, may_replace_file, may_replace_in,
    record_dir_in, record_growing_in, record_in, reopen_dir, write_atomic,
};

use std::path::Path;

use crate::error::{Error, Result};

/// The `Software` text every PNG jetflex writes carries: how jetflex recognises its own images
/// before replacing one ([`png_is_ours`]).
pub const PNG_SOFTWARE: &str = "jetflex";

/// Encodes an RGBA image as PNG bytes, with a `Software` text chunk naming jetflex.
pub fn png_bytes(img: &image::RgbaImage, path: &Path) -> Result<Vec<u8>> {
    encode_png(img.as_raw(), img.dimensions(), png::ColorType::Rgba, path)
}

/// Encodes 8-bit pixels (`color` RGB or RGBA) as PNG bytes, with a `Software` text chunk naming
/// jetflex.
pub(crate) fn encode_png(
    pixels: &[u8],
    (width, height): (u32, u32),
    color: png::ColorType,
    path: &Path,
) -> Result<Vec<u8>> {
    let err = |e: png::EncodingError| Error::Encode {
        path: path.to_path_buf(),
        what: "png",
        message: e.to_string(),
    };
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        // zlib level 3 with adaptive filtering: on a 360x270 run frame, 2.4x faster than
        // level 6 (`image`'s default; 4.5 against 11 ms, the largest share of a `run` job's CPU
        // time once the shaders were split) for files 7% larger. fdeflate's ultra-fast mode took
        // 0.9 ms but made them 55% larger.
        enc.set_deflate_compression(png::DeflateCompression::Level(3));
        enc.set_filter(png::Filter::Adaptive);
        enc.add_text_chunk(
            "Software".into(),
            format!("{PNG_SOFTWARE} {}", env!("CARGO_PKG_VERSION")),
        )
        .map_err(err)?;
        let mut w = enc.write_header().map_err(err)?;
        w.write_image_data(pixels).map_err(err)?;
        w.finish().map_err(err)?;
    }
    Ok(out)
}

/// Whether the file at `path` is a PNG that jetflex wrote (its `Software` text names jetflex).
pub fn png_is_ours(path: &Path) -> bool {
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    let Ok(reader) = png::Decoder::new(std::io::BufReader::new(file)).read_info() else {
        return false;
    };
    reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .any(|t| t.keyword == "Software" && t.text.split(' ').next() == Some(PNG_SOFTWARE))
}

/// The two video formats jetflex writes, as a file's name asks for them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VideoKind {
    /// An animated GIF (`.gif`).
    Gif,
    /// An H.264 MP4 (`.mp4`).
    Mp4,
}

impl VideoKind {
    /// The format `path`'s extension names (`.gif`, `.mp4`, any case), if it names one.
    pub fn of(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "gif" => Some(Self::Gif),
            "mp4" => Some(Self::Mp4),
            _ => None,
        }
    }

    /// Whether the file at `path` is a video of this kind that jetflex wrote.
    pub fn is_ours(self, path: &Path) -> bool {
        match self {
            Self::Gif => gif_is_ours(path),
            Self::Mp4 => mp4_is_ours(path),
        }
    }
}

/// Writes `frames` to `path` as a video of `kind`, atomically, at `settings` (a GIF takes only
/// its fps). The caller has checked `path` ([`check_video_path`]) before doing the work.
pub fn write_video(
    kind: VideoKind,
    path: &Path,
    frames: &[image::RgbaImage],
    settings: &Mp4Settings,
) -> Result<()> {
    match kind {
        VideoKind::Gif => write_gif(path, frames, settings.fps),
        VideoKind::Mp4 => write_mp4(path, frames, settings).map(drop),
    }
}

/// The video `path` asks for, if jetflex may write it there: its name ends in `.gif` or `.mp4`
/// and it is absent or a video of that kind jetflex wrote. `arg` names the option in errors.
pub fn check_video_path(path: &Path, arg: &'static str) -> Result<VideoKind> {
    let Some(kind) = VideoKind::of(path) else {
        return Err(Error::BadArgument {
            arg,
            message: format!(
                "{}: name a .gif or .mp4 file (the name says which to write)",
                path.display()
            ),
        });
    };
    may_replace_file(path, "video", |p| kind.is_ours(p))?;
    Ok(kind)
}

/// Writes an RGBA image as a PNG file, atomically.
pub fn write_png(img: &image::RgbaImage, path: &Path) -> Result<()> {
    write_atomic(path, &png_bytes(img, path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pngs_carry_jetflex_s_name_and_decode_unchanged() {
        let tmp = tempfile::tempdir().unwrap();
        let img = image::RgbaImage::from_fn(7, 5, |x, y| {
            image::Rgba([x as u8 * 30, y as u8 * 40, 9, 200])
        });
        let ours = tmp.path().join("ours.png");
        write_png(&img, &ours).unwrap();
        assert!(png_is_ours(&ours));
        assert_eq!(image::open(&ours).unwrap().to_rgba8(), img);
        let theirs = tmp.path().join("theirs.png");
        img.save(&theirs).unwrap();
        assert!(!png_is_ours(&theirs), "a PNG written by another program");
        std::fs::write(tmp.path().join("text.png"), b"not a png").unwrap();
        assert!(!png_is_ours(&tmp.path().join("text.png")));
    }
}
