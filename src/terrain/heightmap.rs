//! A heightfield read from a grayscale PNG: black at height 0, white at `height`; 8- or 16-bit
//! (colour images are read as their luma). Pixel columns run along +X, rows along +Z.

use std::path::Path;

use super::HeightGrid;

/// Fewest and most pixels along a side.
pub const PIXELS: (u32, u32) = (2, 1024);

/// The heightfield of the PNG at `path`, `size_x` × `size_z` (m), white at `height` (m); the
/// error is one line saying what is wrong with the file.
pub fn from_png(path: &Path, size_x: f64, size_z: f64, height: f64) -> Result<HeightGrid, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Err(format!(
            "{} is not a PNG: give a grayscale PNG heightmap",
            path.display()
        ));
    }
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| format!("cannot decode {}: {e}", path.display()))?;
    let (w, h) = (img.width(), img.height());
    if w < PIXELS.0 || h < PIXELS.0 || w > PIXELS.1 || h > PIXELS.1 {
        return Err(format!(
            "{} is {w}×{h} pixels: a heightmap needs {} to {} pixels a side",
            path.display(),
            PIXELS.0,
            PIXELS.1
        ));
    }
    let img = img.to_luma16();
    let heights = img
        .pixels()
        .map(|p| f64::from(p.0[0]) / 65535.0 * height)
        .collect();
    Ok(HeightGrid {
        nrows: h as usize,
        ncols: w as usize,
        heights,
        size_x,
        size_z,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_become_heights_rows_along_z() {
        let dir = std::env::temp_dir().join(format!("jetflex-hm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("ramp.png");
        // 3 wide, 2 high: the first row black to white along x, the second all white.
        let img = image::GrayImage::from_raw(3, 2, vec![0, 128, 255, 255, 255, 255]).unwrap();
        img.save(&p).unwrap();
        let g = from_png(&p, 0.3, 0.1, 0.01).unwrap();
        assert_eq!((g.nrows, g.ncols), (2, 3));
        assert_eq!(g.at(0, 0), 0.0);
        assert!((g.at(0, 2) - 0.01).abs() < 1e-15);
        assert!((g.at(0, 1) - 0.01 * 128.0 / 255.0).abs() < 1e-12);
        assert!((g.at(1, 0) - 0.01).abs() < 1e-15);
        let tiny = dir.join("tiny.png");
        image::GrayImage::from_raw(1, 5, vec![0; 5])
            .unwrap()
            .save(&tiny)
            .unwrap();
        assert!(
            from_png(&tiny, 0.1, 0.1, 0.01)
                .unwrap_err()
                .contains("1×5 pixels")
        );
        let text = dir.join("not.png");
        std::fs::write(&text, "hello").unwrap();
        assert!(
            from_png(&text, 0.1, 0.1, 0.01)
                .unwrap_err()
                .contains("not a PNG")
        );
        assert!(
            from_png(&dir.join("absent.png"), 0.1, 0.1, 0.01)
                .unwrap_err()
                .contains("cannot open")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
