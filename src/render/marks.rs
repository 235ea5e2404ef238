//! The physics marks ([`Mark`]: lines, arrows, dots in world metres) drawn on the CPU after
//! readback, over the shaded scene and under the overlay text, like the text: no depth test
//! (they stay visible through the bodies they mark), the same pixels whatever the MSAA setting
//! or the split of the frame's passes, and deterministic (plain f32 arithmetic on the CPU).
//!
//! Each point goes through the camera's view-projection (perspective or orthographic); a line
//! is clipped where it passes behind the camera's near plane, and a dot there is not drawn.
//! Widths are in pixels, in proportion to the image's height ([`Style`]): lines with round
//! ends, an arrow head at a line's `to`, dots as discs, each edge anti-aliased by its
//! coverage, every mark first outlined in the background colour so it reads over the scene.

use glam::{Mat4, Vec2, Vec3, Vec4};
use image::RgbaImage;

use super::overlay::blend;
use crate::frame::Mark;

/// Sizes of the marks in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Style {
    /// Width of a line (px).
    pub line: f32,
    /// Radius of a dot (px).
    pub dot: f32,
    /// Length of an arrow head (px).
    pub head: f32,
    /// Width of the outline around every mark, each side (px).
    pub halo: f32,
}

impl Style {
    /// The sizes for an image `height` pixels high: lines height/150 (at least 1.5 px), dots
    /// of twice that radius, heads four line widths long.
    pub(crate) fn for_height(height: u32) -> Self {
        let line = (height as f32 / 150.0).max(1.5);
        Self {
            line,
            dot: 1.6 * line,
            head: 4.5 * line,
            halo: (0.5 * line).max(1.0),
        }
    }
}

/// One mark as pixels: shapes in image coordinates (x right, y down, pixel centres at +0.5).
enum Shape {
    /// A segment with round ends, of full width `w`.
    Segment { a: Vec2, b: Vec2, w: f32 },
    /// A filled triangle.
    Triangle([Vec2; 3]),
    /// A disc.
    Disc { c: Vec2, r: f32 },
}

impl Shape {
    /// Pixel bounds (x0, y0, x1, y1), inclusive-exclusive, grown by `grow` px.
    fn bounds(&self, grow: f32) -> (f32, f32, f32, f32) {
        let (lo, hi) = match self {
            Shape::Segment { a, b, w } => (a.min(*b) - 0.5 * w, a.max(*b) + 0.5 * w),
            Shape::Triangle(t) => (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])),
            Shape::Disc { c, r } => (*c - *r, *c + *r),
        };
        (
            lo.x - grow - 1.0,
            lo.y - grow - 1.0,
            hi.x + grow + 1.0,
            hi.y + grow + 1.0,
        )
    }

    /// Signed distance (px) from `p` to the shape's edge: negative inside.
    fn distance(&self, p: Vec2) -> f32 {
        match self {
            Shape::Segment { a, b, w } => {
                let ab = *b - *a;
                let t = if ab.length_squared() > 0.0 {
                    ((p - *a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p - (*a + ab * t)).length() - 0.5 * w
            }
            Shape::Triangle(t) => {
                // Counter-clockwise or not, the inside is where every edge's side agrees.
                let area = (t[1] - t[0]).perp_dot(t[2] - t[0]);
                let sign = if area < 0.0 { -1.0 } else { 1.0 };
                (0..3)
                    .map(|i| {
                        let (a, b) = (t[i], t[(i + 1) % 3]);
                        let e = b - a;
                        let len = e.length().max(1e-6);
                        // Outward distance from the edge's line.
                        -sign * e.perp_dot(p - a) / len
                    })
                    .fold(f32::NEG_INFINITY, f32::max)
            }
            Shape::Disc { c, r } => (p - *c).length() - r,
        }
    }
}

/// Projects world points to pixels, clipping at the near plane.
struct Projector {
    view_proj: Mat4,
    size: Vec2,
    /// Least clip-space w drawn (a small share of the viewing distance; 0 < w for ortho).
    near_w: f32,
}

impl Projector {
    fn clip(&self, p: Vec3) -> Vec4 {
        self.view_proj * p.extend(1.0)
    }

    fn pixel(&self, c: Vec4) -> Vec2 {
        let ndc = Vec2::new(c.x, c.y) / c.w;
        Vec2::new(
            (0.5 * ndc.x + 0.5) * self.size.x,
            (0.5 - 0.5 * ndc.y) * self.size.y,
        )
    }

    /// The segment's end points in pixels, clipped at the near plane; `None` wholly behind it.
    fn segment(&self, a: Vec3, b: Vec3) -> Option<(Vec2, Vec2, bool)> {
        let (mut ca, mut cb) = (self.clip(a), self.clip(b));
        let n = self.near_w;
        if ca.w < n && cb.w < n {
            return None;
        }
        // Whether the end `b` was kept (an arrow head goes there only then).
        let mut b_kept = true;
        if ca.w < n {
            ca = ca + (cb - ca) * ((n - ca.w) / (cb.w - ca.w));
        } else if cb.w < n {
            cb = ca + (cb - ca) * ((n - ca.w) / (cb.w - ca.w));
            b_kept = false;
        }
        Some((self.pixel(ca), self.pixel(cb), b_kept))
    }

    fn point(&self, p: Vec3) -> Option<Vec2> {
        let c = self.clip(p);
        (c.w >= self.near_w).then(|| self.pixel(c))
    }
}

/// The shapes of `mark`, in pixels, with its colour.
fn shapes(mark: &Mark, proj: &Projector, style: &Style) -> (Vec<Shape>, [u8; 3]) {
    let mut out = Vec::new();
    match *mark {
        Mark::Line {
            from,
            to,
            color,
            arrow,
        } => {
            if let Some((a, b, b_kept)) = proj.segment(from, to) {
                let d = b - a;
                let len = d.length();
                if arrow && b_kept && len > 1e-3 {
                    // The head: no longer than the line, as wide as 0.9 of its length.
                    let head = style.head.min(len);
                    let u = d / len;
                    let base = b - u * head;
                    let side = u.perp() * (0.45 * head).max(style.line);
                    out.push(Shape::Triangle([b, base + side, base - side]));
                    if len > head {
                        out.push(Shape::Segment {
                            a,
                            b: base + u * 0.5 * style.line,
                            w: style.line,
                        });
                    }
                } else {
                    out.push(Shape::Segment {
                        a,
                        b,
                        w: style.line,
                    });
                }
            }
            (out, color)
        }
        Mark::Dot { at, color } => {
            if let Some(c) = proj.point(at) {
                out.push(Shape::Disc { c, r: style.dot });
            }
            (out, color)
        }
    }
}

/// Draws `shape` into `img` in `rgb`, grown by `grow` px, its coverage times `alpha`.
fn fill(img: &mut RgbaImage, shape: &Shape, grow: f32, rgb: [u8; 3], alpha: f32) {
    let (w, h) = (img.width() as f32, img.height() as f32);
    let (x0, y0, x1, y1) = shape.bounds(grow);
    if !(x0 < w && y0 < h && x1 > 0.0 && y1 > 0.0) {
        return;
    }
    let (x0, y0) = (x0.max(0.0).floor() as i64, y0.max(0.0).floor() as i64);
    let (x1, y1) = (x1.min(w).ceil() as i64, y1.min(h).ceil() as i64);
    for y in y0..y1 {
        for x in x0..x1 {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let cover = (0.5 - (shape.distance(p) - grow)).clamp(0.0, 1.0);
            if cover > 0.0 {
                blend(img, x, y, rgb, alpha * cover);
            }
        }
    }
}

/// Draws `marks` seen through `view_proj` (the camera's, for this image's aspect) on `img`:
/// first every mark's outline in `halo` (the background colour), then the marks in order.
pub(crate) fn draw(
    img: &mut RgbaImage,
    marks: &[Mark],
    view_proj: Mat4,
    near_w: f32,
    halo: [u8; 3],
) {
    if marks.is_empty() || img.width() == 0 || img.height() == 0 {
        return;
    }
    let style = Style::for_height(img.height());
    let proj = Projector {
        view_proj,
        size: Vec2::new(img.width() as f32, img.height() as f32),
        near_w,
    };
    let all: Vec<(Vec<Shape>, [u8; 3])> = marks
        .iter()
        .filter(|m| match m {
            Mark::Line { from, to, .. } => from.is_finite() && to.is_finite(),
            Mark::Dot { at, .. } => at.is_finite(),
        })
        .map(|m| shapes(m, &proj, &style))
        .collect();
    for (shapes, _) in &all {
        for s in shapes {
            fill(img, s, style.halo, halo, 0.8);
        }
    }
    for (shapes, color) in &all {
        for s in shapes {
            fill(img, s, 0.0, *color, 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blank(w: u32, h: u32) -> RgbaImage {
        RgbaImage::from_pixel(w, h, image::Rgba([255, 255, 255, 255]))
    }

    /// With the identity as view-projection, world x and y are NDC: (0, 0) is the image's
    /// centre and y = 1 its top.
    #[test]
    fn a_dot_lands_where_its_point_projects() {
        let mut img = blank(100, 80);
        let mark = Mark::Dot {
            at: Vec3::new(0.5, 0.5, 0.0),
            color: [255, 0, 0],
        };
        draw(&mut img, &[mark], Mat4::IDENTITY, 1e-6, [255, 255, 255]);
        // x = 0.5 → 75 px, y = 0.5 → 20 px (from the top).
        assert_eq!(img.get_pixel(75, 20).0, [255, 0, 0, 255]);
        assert_eq!(img.get_pixel(25, 60).0, [255, 255, 255, 255]);
    }

    #[test]
    fn a_line_behind_the_camera_draws_nothing() {
        let mut img = blank(64, 64);
        let before = img.clone();
        // w = 1 for every point under the identity; a near plane beyond it hides the line.
        let mark = Mark::Line {
            from: Vec3::new(-0.5, 0.0, 0.0),
            to: Vec3::new(0.5, 0.0, 0.0),
            color: [0, 0, 255],
            arrow: true,
        };
        draw(
            &mut img,
            std::slice::from_ref(&mark),
            Mat4::IDENTITY,
            2.0,
            [255; 3],
        );
        assert_eq!(img, before);
        draw(&mut img, &[mark], Mat4::IDENTITY, 1e-6, [255; 3]);
        // y = 0 is the edge between rows 31 and 32: both mostly covered.
        let p = img.get_pixel(32, 32).0;
        assert!(p[2] == 255 && p[0] < 100, "{p:?}");
    }

    #[test]
    fn no_marks_leave_the_image_alone() {
        let mut img = blank(32, 32);
        let before = img.clone();
        draw(&mut img, &[], Mat4::IDENTITY, 1e-6, [0; 3]);
        assert_eq!(img, before);
    }
}
