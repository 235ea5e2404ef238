//! Everything jetflex writes: trace CSV, summary JSON, PNG frames, GIF. Writes are atomic: a run
//! stages its whole output directory and renames it into place only when everything succeeded,
//! and single files go through a temporary name, so a failed run leaves nothing half-written.

mod gif_out;
mod stage;

pub use gif_out::{GifFit, gif_delays_cs, write_gif, write_gif_within};
pub use stage::{StagedDir, write_atomic};

use std::path::Path;

use crate::error::{Error, Result};

/// Encodes an RGBA image as PNG bytes.
pub fn png_bytes(img: &image::RgbaImage, path: &Path) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .map_err(|e| Error::Encode {
            path: path.to_path_buf(),
            what: "png",
            message: e.to_string(),
        })?;
    Ok(out)
}

/// Writes an RGBA image as a PNG file, atomically.
pub fn write_png(img: &image::RgbaImage, path: &Path) -> Result<()> {
    write_atomic(path, &png_bytes(img, path)?)
}
