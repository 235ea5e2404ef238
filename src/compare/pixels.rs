//! The per-pixel side of a comparison: each pixel's largest channel difference in levels, the
//! pixels beyond a tolerance, their bounding box and 8-connected clusters, and a picture of them.

use image::{Rgba, RgbaImage};

/// A rectangle of pixels, inclusive on both ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Leftmost column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// Rightmost column.
    pub x1: u32,
    /// Bottom row.
    pub y1: u32,
}

impl Rect {
    /// Width and height in pixels.
    pub fn size(self) -> (u32, u32) {
        (self.x1 - self.x0 + 1, self.y1 - self.y0 + 1)
    }
}

/// What differs between two images, per pixel, at one tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct PixelDiff {
    /// The tolerance (levels) the figures below were taken at.
    pub tolerance: u8,
    /// Largest difference of any channel of any pixel (levels, 0–255).
    pub max_level: u8,
    /// Pixels that differ at all.
    pub differing: u32,
    /// Pixels whose difference exceeds the tolerance: the verdict counts these.
    pub changed: u32,
    /// The bounding box of the changed pixels (`None` when there is none).
    pub bbox: Option<Rect>,
    /// 8-connected clusters of changed pixels.
    pub clusters: u32,
    /// Pixels in the largest cluster.
    pub largest_cluster: u32,
    /// Each pixel's largest channel difference (levels), row by row.
    pub levels: Vec<u8>,
    /// Width of the image (pixels).
    pub width: u32,
}

/// Each pixel's largest channel difference over the composites `(reference, test)` (RGB bytes
/// of a `w`-wide image, one pair per background).
pub(super) fn levels(w: u32, composites: &[(Vec<u8>, Vec<u8>)]) -> Vec<u8> {
    let n = composites.first().map_or(0, |(r, _)| r.len() / 3);
    debug_assert!(w == 0 || n.is_multiple_of(w as usize));
    let mut out = vec![0u8; n];
    for (r, t) in composites {
        for ((o, a), b) in out.iter_mut().zip(r.chunks_exact(3)).zip(t.chunks_exact(3)) {
            let d = a
                .iter()
                .zip(b)
                .map(|(x, y)| x.abs_diff(*y))
                .max()
                .unwrap_or(0);
            *o = (*o).max(d);
        }
    }
    out
}

impl PixelDiff {
    /// The figures of the per-pixel differences `levels` (a `w` × `h` image) at `tolerance`.
    pub(super) fn measure(w: u32, h: u32, levels: &[u8], tolerance: u8) -> PixelDiff {
        let changed_at = |i: usize| levels[i] > tolerance;
        let mut bbox: Option<Rect> = None;
        let mut changed = 0;
        for (i, _) in levels.iter().enumerate().filter(|&(i, _)| changed_at(i)) {
            changed += 1;
            let (x, y) = ((i % w as usize) as u32, (i / w as usize) as u32);
            bbox = Some(match bbox {
                None => Rect {
                    x0: x,
                    y0: y,
                    x1: x,
                    y1: y,
                },
                Some(r) => Rect {
                    x0: r.x0.min(x),
                    y0: r.y0.min(y),
                    x1: r.x1.max(x),
                    y1: r.y1.max(y),
                },
            });
        }
        let (clusters, largest_cluster) = clusters(w, h, levels, tolerance);
        PixelDiff {
            tolerance,
            max_level: levels.iter().copied().max().unwrap_or(0),
            differing: levels.iter().filter(|&&l| l > 0).count() as u32,
            changed,
            bbox,
            clusters,
            largest_cluster,
            levels: levels.to_vec(),
            width: w,
        }
    }
}

/// The number of 8-connected clusters of pixels beyond `tolerance`, and the largest one's size.
fn clusters(w: u32, h: u32, levels: &[u8], tolerance: u8) -> (u32, u32) {
    let (w, h) = (w as usize, h as usize);
    let mut seen = vec![false; levels.len()];
    let (mut count, mut largest) = (0u32, 0u32);
    let mut stack = Vec::new();
    for start in 0..levels.len() {
        if seen[start] || levels[start] <= tolerance {
            continue;
        }
        count += 1;
        let mut size = 0u32;
        seen[start] = true;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = (i % w, i / w);
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let j = ny * w + nx;
                    if !seen[j] && levels[j] > tolerance {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        largest = largest.max(size);
    }
    (count, largest)
}

/// Magenta: a pixel beyond the tolerance.
const CHANGED: Rgba<u8> = Rgba([255, 0, 200, 255]);
/// Amber: a pixel that differs within the tolerance (noise).
const WITHIN: Rgba<u8> = Rgba([255, 170, 0, 255]);
/// Cyan: the bounding box of the changed pixels.
const BOX: Rgba<u8> = Rgba([0, 200, 255, 255]);

/// A picture of what changed, for a person to see at a glance: the new image faded to a light
/// grey, the pixels beyond the tolerance in magenta, those that differ within it in amber, and
/// the bounding box of the changed pixels (one pixel out from them) in cyan.
pub fn diff_image(test: &RgbaImage, diff: &PixelDiff) -> RgbaImage {
    let mut out = RgbaImage::from_fn(test.width(), test.height(), |x, y| {
        let p = test.get_pixel(x, y);
        let a = f32::from(p[3]) / 255.0;
        let luma = (0.2126 * f32::from(p[0]) + 0.7152 * f32::from(p[1]) + 0.0722 * f32::from(p[2]))
            * a
            + 255.0 * (1.0 - a);
        let v = (150.0 + 0.35 * luma).round() as u8;
        Rgba([v, v, v, 255])
    });
    for (i, &l) in diff.levels.iter().enumerate() {
        let (x, y) = (i as u32 % diff.width, i as u32 / diff.width);
        if l > diff.tolerance {
            out.put_pixel(x, y, CHANGED);
        } else if l > 0 {
            out.put_pixel(x, y, WITHIN);
        }
    }
    if let Some(r) = diff.bbox {
        let (w, h) = out.dimensions();
        let (x0, y0) = (r.x0.saturating_sub(1), r.y0.saturating_sub(1));
        let (x1, y1) = ((r.x1 + 1).min(w - 1), (r.y1 + 1).min(h - 1));
        for x in x0..=x1 {
            for y in [y0, y1] {
                if out.get_pixel(x, y) != &CHANGED {
                    out.put_pixel(x, y, BOX);
                }
            }
        }
        for y in y0..=y1 {
            for x in [x0, x1] {
                if out.get_pixel(x, y) != &CHANGED {
                    out.put_pixel(x, y, BOX);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measure(w: u32, h: u32, changed: &[(u32, u32)], tolerance: u8) -> PixelDiff {
        let mut levels = vec![0u8; (w * h) as usize];
        for &(x, y) in changed {
            levels[(y * w + x) as usize] = 10;
        }
        levels[0] = levels[0].max(1);
        PixelDiff::measure(w, h, &levels, tolerance)
    }

    #[test]
    fn clusters_are_eight_connected_and_the_box_holds_them_all() {
        // A diagonal pair (one cluster), a lone pixel at the far corner, a pair two apart.
        let d = measure(10, 6, &[(1, 1), (2, 2), (9, 5), (5, 0), (7, 0)], 6);
        assert_eq!(d.changed, 5);
        assert_eq!(d.clusters, 4);
        assert_eq!(d.largest_cluster, 2);
        assert_eq!(
            d.bbox,
            Some(Rect {
                x0: 1,
                y0: 0,
                x1: 9,
                y1: 5
            })
        );
        assert_eq!(d.bbox.unwrap().size(), (9, 6));
        assert_eq!(
            d.differing, 6,
            "the 1-level pixel differs, within the tolerance"
        );
        assert_eq!(d.max_level, 10);
    }

    #[test]
    fn nothing_beyond_the_tolerance_has_no_box() {
        let d = measure(4, 4, &[], 6);
        assert_eq!(
            (d.changed, d.clusters, d.largest_cluster, d.bbox),
            (0, 0, 0, None)
        );
        let d = measure(4, 4, &[(3, 3)], 10);
        assert_eq!(d.changed, 0, "10 levels at a tolerance of 10 is within it");
    }

    #[test]
    fn levels_take_the_worst_channel_and_background() {
        let over_black = (vec![10, 10, 10, 0, 0, 0], vec![10, 13, 9, 0, 0, 0]);
        let over_white = (
            vec![10, 10, 10, 255, 255, 255],
            vec![10, 10, 10, 250, 255, 255],
        );
        assert_eq!(levels(2, &[over_black, over_white]), vec![3, 5]);
    }

    #[test]
    fn the_diff_picture_marks_changed_noise_and_the_box() {
        let d = measure(10, 6, &[(4, 2), (5, 3)], 6);
        let img = diff_image(&RgbaImage::from_pixel(10, 6, Rgba([20, 20, 20, 255])), &d);
        assert_eq!(img.get_pixel(4, 2), &CHANGED);
        assert_eq!(img.get_pixel(5, 3), &CHANGED);
        assert_eq!(img.get_pixel(0, 0), &WITHIN);
        assert_eq!(img.get_pixel(3, 1), &BOX);
        assert_eq!(img.get_pixel(6, 4), &BOX);
        assert_eq!(img.get_pixel(6, 2), &BOX);
        let grey = img.get_pixel(8, 5);
        assert!(
            grey[0] == grey[1] && grey[1] == grey[2] && grey[0] >= 150,
            "{grey:?}"
        );
    }
}
