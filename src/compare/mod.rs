//! Image comparison for render tests: the NVIDIA FLIP perceptual error (the metric wgpu's own
//! tests use) of a new image against a reference, with alpha taken into account. Used by the
//! golden tests and by `jetflex compare`, so a lab's CI and jetflex's own suite judge images the
//! same way. Reads plain RGBA images only.

use image::RgbaImage;

/// Mean FLIP error allowed by default. Set on Mesa lavapipe (llvmpipe, LLVM 15, Debian 12): a
/// re-render there gives exactly 0.0; a missing jet gives a mean of 0.0065 and a pose 0.1 rad off
/// 0.029, so 0.004 rejects both while leaving room for rasterisation and filtering differences
/// between adapters.
pub const DEFAULT_MAX_MEAN: f32 = 0.004;
/// 99th percentile FLIP error allowed by default: a local defect pushes the tail up even when
/// the mean stays small (missing jet: 0.25; pose off: 0.59).
pub const DEFAULT_MAX_P99: f32 = 0.15;

/// The FLIP error of one image against another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlipScore {
    /// Mean error over the pixels (0 = identical, 1 = maximal).
    pub mean: f32,
    /// 99th percentile of the per-pixel error.
    pub p99: f32,
}

impl FlipScore {
    /// Whether both figures are within the bounds.
    pub fn within(self, max_mean: f32, max_p99: f32) -> bool {
        self.mean <= max_mean && self.p99 <= max_p99
    }
}

/// The comparison of two images: the score and the per-pixel error map (magma colours).
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Mean and 99th percentile.
    pub score: FlipScore,
    /// The error map, as an image of the same size (dark: no error, bright: large).
    pub diff: image::RgbImage,
}

/// Why two images cannot be compared.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CompareError {
    /// The images differ in size.
    #[error("the images differ in size: {}×{} against {}×{}", .reference.0, .reference.1, .test.0, .test.1)]
    Size {
        /// Width and height of the reference.
        reference: (u32, u32),
        /// Width and height of the new image.
        test: (u32, u32),
    },
}

/// The image composited over a uniform background `bg` (0 or 255), as RGB bytes.
fn over(img: &RgbaImage, bg: f32) -> Vec<u8> {
    img.pixels()
        .flat_map(|p| {
            let a = f32::from(p[3]) / 255.0;
            [0, 1, 2].map(|c| (f32::from(p[c]) * a + bg * (1.0 - a)).round() as u8)
        })
        .collect()
}

fn flip_rgb(w: u32, h: u32, reference: &[u8], test: &[u8]) -> (FlipScore, nv_flip::FlipImageFloat) {
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, reference),
        nv_flip::FlipImageRgb8::with_data(w, h, test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mut pool = nv_flip::FlipPool::from_image(&error);
    let score = FlipScore {
        mean: pool.mean(),
        p99: pool.get_percentile(0.99, false),
    };
    (score, error)
}

/// Compares `test` with `reference`. Opaque images are compared as they are; where either has
/// transparency, both are composited over black and over white and the worse of the two counts,
/// so that a change of alpha alone is an error too.
pub fn compare(reference: &RgbaImage, test: &RgbaImage) -> Result<Comparison, CompareError> {
    if reference.dimensions() != test.dimensions() {
        return Err(CompareError::Size {
            reference: reference.dimensions(),
            test: test.dimensions(),
        });
    }
    let (w, h) = reference.dimensions();
    let opaque = |i: &RgbaImage| i.pixels().all(|p| p[3] == 255);
    let backgrounds: &[f32] = if opaque(reference) && opaque(test) {
        &[0.0]
    } else {
        &[0.0, 255.0]
    };
    let (score, error) = backgrounds
        .iter()
        .map(|&bg| flip_rgb(w, h, &over(reference, bg), &over(test, bg)))
        .max_by(|a, b| a.0.mean.total_cmp(&b.0.mean))
        .expect("at least one background");
    let map = error.apply_color_lut(&nv_flip::magma_lut());
    let diff = image::RgbImage::from_raw(w, h, map.to_vec()).expect("the map has the image's size");
    Ok(Comparison { score, diff })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(alpha: u8, shift: i32) -> RgbaImage {
        RgbaImage::from_fn(64, 48, |x, y| {
            let (dx, dy) = (x as i32 - 32 - shift, y as i32 - 24);
            if dx * dx + dy * dy < 100 {
                image::Rgba([200, 80, 30, alpha])
            } else {
                image::Rgba([240, 240, 240, 255])
            }
        })
    }

    #[test]
    fn identical_images_score_zero_and_a_moved_shape_does_not() {
        let a = disc(255, 0);
        assert_eq!(
            compare(&a, &a).unwrap().score,
            FlipScore {
                mean: 0.0,
                p99: 0.0
            }
        );
        let moved = compare(&a, &disc(255, 6)).unwrap().score;
        assert!(moved.p99 > DEFAULT_MAX_P99, "{moved:?}");
    }

    #[test]
    fn alpha_alone_counts() {
        let s = compare(&disc(255, 0), &disc(40, 0)).unwrap().score;
        assert!(!s.within(DEFAULT_MAX_MEAN, DEFAULT_MAX_P99), "{s:?}");
    }

    #[test]
    fn sizes_must_match() {
        let e = compare(&RgbaImage::new(4, 4), &RgbaImage::new(4, 5)).unwrap_err();
        assert_eq!(e.to_string(), "the images differ in size: 4×4 against 4×5");
    }
}
