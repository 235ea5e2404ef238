//! Image comparison for render tests, used by the golden suite and by `jetflex compare`, so a
//! lab's CI and jetflex's own suite judge images the same way.
//!
//! The verdict is a per-pixel tolerance in levels with a budget of pixels beyond it
//! ([`Bounds`]): a pixel *changed* when any channel differs by more than `tolerance` levels
//! (0–255), and two images match when at most `max_pixels` pixels changed. Rendering noise
//! between machines is faint and scattered (1–2 levels, see [`DEFAULT_TOLERANCE`]); a real
//! change is local and coherent and moves its pixels by far more. The NVIDIA FLIP perceptual
//! error (mean and 99th percentile, the metric wgpu's tests use) is reported beside it, and
//! may be bounded too ([`FlipBounds`]), but is not the default verdict: scattered 1-level noise
//! scores a higher FLIP mean than a missing segment does.
//!
//! Transparent images are compared composited over black and over white (the worse of the two
//! counts per pixel), so a change of alpha alone is a change too. Reads plain RGBA images only.

mod pixels;

use image::RgbaImage;

pub use pixels::{PixelDiff, Rect, diff_image};

/// Levels (of 255) a channel may differ by before its pixel counts as changed. Measured
/// between two machines of the same kind (Debian 12, Mesa 22.3.6 lavapipe, an Intel and an AMD
/// processor) over the 13 golden references: at most 2 levels, in 42–5,351 pixels per image.
/// 6 leaves 4 levels of room above that noise; the mildest defect the golden meta-test injects
/// (an actuator's colour changed by 16 levels) sits 10 levels above it.
pub const DEFAULT_TOLERANCE: u8 = 6;
/// Pixels allowed beyond the tolerance. The cross-machine noise puts none there; the smallest
/// defect the meta-test injects (a 6×6-pixel piece of an actuator missing) puts about 30 there,
/// a pose 0.02 rad off about 60 (the manual's meta-test table, docs/src/golden.md, has each figure). 8 leaves a few
/// pixels for a rasteriser that rounds one edge pixel differently.
pub const DEFAULT_MAX_PIXELS: u32 = 8;

/// The verdict's bounds: a per-pixel tolerance and a pixel budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bounds {
    /// Levels (0–255) a channel may differ by before its pixel counts as changed.
    pub tolerance: u8,
    /// Changed pixels allowed.
    pub max_pixels: u32,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            tolerance: DEFAULT_TOLERANCE,
            max_pixels: DEFAULT_MAX_PIXELS,
        }
    }
}

/// Optional bounds on the FLIP figures, on top of [`Bounds`] (`jetflex compare --max-mean`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlipBounds {
    /// Largest mean FLIP error allowed, if any.
    pub max_mean: Option<f32>,
    /// Largest 99th-percentile FLIP error allowed, if any.
    pub max_p99: Option<f32>,
}

impl FlipBounds {
    /// Whether `score` is within the bounds that are set.
    pub fn admit(self, score: FlipScore) -> bool {
        self.max_mean.is_none_or(|m| score.mean <= m) && self.max_p99.is_none_or(|m| score.p99 <= m)
    }
}

/// The FLIP error of one image against another.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlipScore {
    /// Mean error over the pixels (0 = identical, 1 = maximal).
    pub mean: f32,
    /// 99th percentile of the per-pixel error.
    pub p99: f32,
}

/// The comparison of two images: the per-pixel figures, FLIP beside them, and FLIP's error map.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The pixels beyond the tolerance: how many, where, in how many clusters.
    pub pixels: PixelDiff,
    /// Mean and 99th-percentile FLIP error.
    pub flip: FlipScore,
    /// FLIP's per-pixel error map, as an image of the same size (magma: dark none, bright large).
    pub flip_map: image::RgbImage,
    /// The bounds the comparison was made for.
    pub bounds: Bounds,
}

impl Comparison {
    /// Whether the images match: at most the budget of pixels beyond the tolerance (and FLIP
    /// within `flip`, where set).
    pub fn matches(&self, flip: FlipBounds) -> bool {
        self.pixels.changed <= self.bounds.max_pixels && flip.admit(self.flip)
    }

    /// The margin of the verdict: changed pixels over the budget (below 1 passes). A budget of
    /// 0 gives 0 for no changed pixel and infinity otherwise.
    pub fn budget_used(&self) -> f64 {
        match (self.pixels.changed, self.bounds.max_pixels) {
            (0, _) => 0.0,
            (_, 0) => f64::INFINITY,
            (c, m) => f64::from(c) / f64::from(m),
        }
    }

    /// The figures of a comparison in one line: the changed pixels against the budget, where they
    /// are, the largest difference, FLIP (with its bounds where set).
    pub fn summary(&self, flip: FlipBounds) -> String {
        let (c, p, bounds) = (self, &self.pixels, self.bounds);
        let mut s = format!(
            "{} pixels beyond {} levels (max {})",
            p.changed, bounds.tolerance, bounds.max_pixels
        );
        if let Some(r) = p.bbox {
            let (w, h) = r.size();
            s += &format!(
                " in {} cluster{} (largest {}), box x {}..{} y {}..{} ({w}×{h})",
                p.clusters,
                if p.clusters == 1 { "" } else { "s" },
                p.largest_cluster,
                r.x0,
                r.x1,
                r.y0,
                r.y1
            );
        }
        s += &format!(
            "; largest difference {} levels, {} pixels differ at all; FLIP mean {:.5}",
            p.max_level, p.differing, c.flip.mean
        );
        if let Some(m) = flip.max_mean {
            s += &format!(" (max {m})");
        }
        s += &format!(", p99 {:.5}", c.flip.p99);
        if let Some(m) = flip.max_p99 {
            s += &format!(" (max {m})");
        }
        s
    }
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

/// Compares `test` with `reference` for `bounds` (the per-pixel tolerance and the budget). Opaque images are
/// compared as they are; where either has transparency, both are composited over black and
/// over white: a pixel's difference is the larger of the two, FLIP the worse of the two.
pub fn compare(
    reference: &RgbaImage,
    test: &RgbaImage,
    bounds: Bounds,
) -> Result<Comparison, CompareError> {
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
    let composites: Vec<(Vec<u8>, Vec<u8>)> = backgrounds
        .iter()
        .map(|&bg| (over(reference, bg), over(test, bg)))
        .collect();
    let levels = pixels::levels(w, &composites);
    let pixels = PixelDiff::measure(w, h, &levels, bounds.tolerance);
    let (flip, error) = composites
        .iter()
        .map(|(r, t)| flip_rgb(w, h, r, t))
        .max_by(|a, b| a.0.mean.total_cmp(&b.0.mean))
        .expect("at least one background");
    let map = error.apply_color_lut(&nv_flip::magma_lut());
    let flip_map =
        image::RgbImage::from_raw(w, h, map.to_vec()).expect("the map has the image's size");
    Ok(Comparison {
        pixels,
        flip,
        flip_map,
        bounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(alpha: u8, shift: i32, color: [u8; 3]) -> RgbaImage {
        RgbaImage::from_fn(64, 48, |x, y| {
            let (dx, dy) = (x as i32 - 32 - shift, y as i32 - 24);
            if dx * dx + dy * dy < 100 {
                image::Rgba([color[0], color[1], color[2], alpha])
            } else {
                image::Rgba([240, 240, 240, 255])
            }
        })
    }

    const ORANGE: [u8; 3] = [200, 80, 30];

    fn exact() -> Bounds {
        Bounds {
            tolerance: 0,
            max_pixels: 0,
        }
    }

    #[test]
    fn identical_images_score_zero_and_a_moved_shape_does_not() {
        let a = disc(255, 0, ORANGE);
        let same = compare(&a, &a, exact()).unwrap();
        assert_eq!(
            same.flip,
            FlipScore {
                mean: 0.0,
                p99: 0.0
            }
        );
        assert_eq!(same.pixels.changed, 0);
        assert_eq!(same.pixels.max_level, 0);
        assert!(same.matches(FlipBounds::default()));
        let moved = compare(&a, &disc(255, 6, ORANGE), Bounds::default()).unwrap();
        assert!(!moved.matches(FlipBounds::default()));
        // The disc (radius 10) moved 6 px right: a crescent on each side, one cluster each.
        assert_eq!(moved.pixels.clusters, 2, "{:?}", moved.pixels);
        let b = moved.pixels.bbox.unwrap();
        assert_eq!((b.x0, b.x1), (23, 47), "{b:?}");
        assert!(moved.flip.p99 > 0.15, "{:?}", moved.flip);
    }

    #[test]
    fn noise_within_the_tolerance_passes_and_a_colour_change_beyond_it_does_not() {
        let a = disc(255, 0, ORANGE);
        // Every pixel off by 2 levels in one channel: the cross-machine noise, everywhere.
        let mut noisy = a.clone();
        for p in noisy.pixels_mut() {
            p[1] = p[1].saturating_sub(2);
        }
        let c = compare(&a, &noisy, Bounds::default()).unwrap();
        assert_eq!((c.pixels.max_level, c.pixels.changed), (2, 0));
        assert_eq!(c.pixels.differing, 64 * 48);
        assert!(c.matches(FlipBounds::default()));
        // The disc's colour 16 levels off: its ~300 pixels, one cluster.
        let c = compare(&a, &disc(255, 0, [216, 80, 30]), Bounds::default()).unwrap();
        assert_eq!(c.pixels.clusters, 1);
        assert!(c.pixels.changed > 250, "{:?}", c.pixels);
        assert_eq!(c.pixels.max_level, 16);
        assert!(!c.matches(FlipBounds::default()));
        // Exactly at the tolerance is within it.
        let c = compare(&a, &disc(255, 0, [206, 80, 30]), Bounds::default()).unwrap();
        assert_eq!(c.pixels.changed, 0);
        let c = compare(&a, &disc(255, 0, [207, 80, 30]), Bounds::default()).unwrap();
        assert!(c.pixels.changed > 250);
    }

    #[test]
    fn alpha_alone_counts() {
        let c = compare(
            &disc(255, 0, ORANGE),
            &disc(40, 0, ORANGE),
            Bounds::default(),
        )
        .unwrap();
        assert!(!c.matches(FlipBounds::default()), "{:?}", c.pixels);
        assert!(c.pixels.changed > 250);
    }

    #[test]
    fn flip_bounds_apply_only_where_set() {
        let a = disc(255, 0, ORANGE);
        let c = compare(
            &a,
            &disc(255, 1, ORANGE),
            Bounds {
                tolerance: 255,
                max_pixels: 0,
            },
        )
        .unwrap();
        assert_eq!(c.pixels.changed, 0, "a tolerance of 255 admits every pixel");
        assert!(c.matches(FlipBounds::default()));
        let strict = FlipBounds {
            max_mean: Some(0.0),
            max_p99: None,
        };
        assert!(!c.matches(strict));
        let strict = FlipBounds {
            max_mean: None,
            max_p99: Some(0.0),
        };
        assert!(!c.matches(strict));
    }

    #[test]
    fn budget_used_is_the_changed_pixels_over_the_budget() {
        let a = disc(255, 0, ORANGE);
        let c = compare(&a, &a, exact()).unwrap();
        assert_eq!(c.budget_used(), 0.0);
        let mut b = a.clone();
        for x in 0..4 {
            b.put_pixel(x, 0, image::Rgba([0, 0, 0, 255]));
        }
        let c = compare(
            &a,
            &b,
            Bounds {
                tolerance: 6,
                max_pixels: 8,
            },
        )
        .unwrap();
        assert_eq!(c.pixels.changed, 4);
        assert_eq!(c.budget_used(), 0.5);
        let c = compare(
            &a,
            &b,
            Bounds {
                tolerance: 6,
                max_pixels: 0,
            },
        )
        .unwrap();
        assert!(c.budget_used().is_infinite());
    }

    #[test]
    fn sizes_must_match() {
        let e = compare(
            &RgbaImage::new(4, 4),
            &RgbaImage::new(4, 5),
            Bounds::default(),
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "the images differ in size: 4×4 against 4×5");
    }
}

/// Reads an image to compare, as `jetflex compare` reads it (any format `image` knows, as RGBA).
pub fn read_image(path: &std::path::Path) -> crate::Result<RgbaImage> {
    image::open(path)
        .map(|i| i.to_rgba8())
        .map_err(|e| crate::Error::BadImage {
            path: path.to_path_buf(),
            message: format!("cannot read the image: {e}"),
        })
}

/// [`compare`], its refusal (images of different sizes) as the error `jetflex compare` gives,
/// naming the new image and the reference.
pub fn compare_named(
    reference: &RgbaImage,
    test: &RgbaImage,
    bounds: Bounds,
    reference_name: &std::path::Path,
    test_name: &std::path::Path,
) -> crate::Result<Comparison> {
    compare(reference, test, bounds).map_err(|e| crate::Error::BadImage {
        path: test_name.to_path_buf(),
        message: format!("{e} ({})", reference_name.display()),
    })
}

impl FlipBounds {
    /// Each bound, if given, is a FLIP error between 0 and 1; `args` name the mean's and the
    /// 99th percentile's in the error.
    pub fn check(self, args: [&'static str; 2]) -> crate::Result<()> {
        for (v, arg) in [(self.max_mean, args[0]), (self.max_p99, args[1])] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && (0.0..=1.0).contains(v))) {
                return Err(crate::Error::BadArgument {
                    arg,
                    message: format!("must be a FLIP error between 0 and 1 (got {v})"),
                });
            }
        }
        Ok(())
    }
}
