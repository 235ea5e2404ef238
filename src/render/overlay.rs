//! Overlay text drawn on the CPU after readback, with the embedded DejaVu Sans (no system
//! fonts, so the result is the same on every machine).

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use image::RgbaImage;

/// Colours of the overlay: text and the translucent box behind it (sRGB bytes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct OverlayLook {
    pub text: [u8; 3],
    pub panel: [u8; 3],
    pub panel_alpha: f32,
}

/// Parses the embedded DejaVu Sans.
pub(crate) fn font() -> Result<FontRef<'static>, String> {
    FontRef::try_from_slice(dejavu::sans::regular()).map_err(|e| e.to_string())
}

/// Composites `rgb` with opacity `alpha` (0..1) over the pixel at (x, y), keeping the
/// image's (straight, not premultiplied) alpha correct. Out-of-range pixels are ignored.
pub(super) fn blend(img: &mut RgbaImage, x: i64, y: i64, rgb: [u8; 3], alpha: f32) {
    if x < 0 || y < 0 || x >= i64::from(img.width()) || y >= i64::from(img.height()) {
        return;
    }
    let alpha = alpha.clamp(0.0, 1.0);
    if alpha <= 0.0 {
        return;
    }
    let px = img.get_pixel_mut(x as u32, y as u32);
    let da = f32::from(px[3]) / 255.0;
    let out_a = alpha + da * (1.0 - alpha);
    if out_a <= 0.0 {
        return;
    }
    for (c, &s) in rgb.iter().enumerate() {
        let d = f32::from(px[c]);
        let v = (f32::from(s) * alpha + d * da * (1.0 - alpha)) / out_a;
        px[c] = v.round().clamp(0.0, 255.0) as u8;
    }
    px[3] = (out_a * 255.0).round().clamp(0.0, 255.0) as u8;
}

/// Draws `lines` top-left in `img`: text about height/22 px tall on a translucent panel.
pub(crate) fn draw(
    img: &mut RgbaImage,
    font: &FontRef<'static>,
    lines: &[String],
    look: OverlayLook,
) {
    let lines: Vec<String> = lines
        .iter()
        .map(|l| l.chars().filter(|c| !c.is_control()).collect::<String>())
        .collect();
    if lines.iter().all(|l| l.trim().is_empty()) || img.width() == 0 || img.height() == 0 {
        return;
    }
    let px = (img.height() as f32 / 22.0).max(9.0);
    let scale = PxScale::from(px);
    let scaled = font.as_scaled(scale);
    let line_height = (scaled.height() + scaled.line_gap()) * 1.1;
    let margin = (0.45 * px).round();
    let pad = (0.35 * px).round();
    // Lay out every glyph first, to size the panel.
    let mut glyphs = Vec::new();
    let mut width = 0.0f32;
    for (i, line) in lines.iter().enumerate() {
        let baseline = margin + pad + scaled.ascent() + i as f32 * line_height;
        let mut x = margin + pad;
        let mut prev = None;
        for c in line.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                x += scaled.kern(p, id);
            }
            glyphs.push(id.with_scale_and_position(scale, point(x, baseline)));
            x += scaled.h_advance(id);
            prev = Some(id);
        }
        width = width.max(x - margin - pad);
    }
    let height = scaled.ascent() - scaled.descent() + (lines.len() - 1) as f32 * line_height;
    let (x0, y0) = (margin as i64, margin as i64);
    let x1 = (margin + 2.0 * pad + width).ceil() as i64;
    let y1 = (margin + 2.0 * pad + height).ceil() as i64;
    let radius = pad.max(1.0);
    for y in y0..y1.min(i64::from(img.height())) {
        for x in x0..x1.min(i64::from(img.width())) {
            // Rounded corners: distance outside the inner rectangle, anti-aliased.
            let fx = x as f32 + 0.5;
            let fy = y as f32 + 0.5;
            let dx = (x0 as f32 + radius - fx)
                .max(fx - (x1 as f32 - radius))
                .max(0.0);
            let dy = (y0 as f32 + radius - fy)
                .max(fy - (y1 as f32 - radius))
                .max(0.0);
            let cover = (radius - (dx * dx + dy * dy).sqrt() + 0.5).clamp(0.0, 1.0);
            blend(img, x, y, look.panel, look.panel_alpha * cover);
        }
    }
    for glyph in glyphs {
        if let Some(outlined) = font.outline_glyph(glyph) {
            let bounds = outlined.px_bounds();
            let (bx, by) = (bounds.min.x as i64, bounds.min.y as i64);
            outlined.draw(|gx, gy, c| {
                blend(img, bx + i64::from(gx), by + i64::from(gy), look.text, c);
            });
        }
    }
}
