//! The gait curve: a one-field sweep's answer to the gait map. The first body's forward speed
//! against the swept field, one marker per case coloured by its regime with the regime's
//! letter above it (as in the map: `*` where the `--spread` members disagree, `X` diverged),
//! the spread's min–max as an error bar, a zero line, and a grey band behind the cases whose
//! flows lie outside the actuators' measured envelope.

use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::gait_map::{edges, letter, shade};
use super::{FONT, Figure, PALETTE, msg};

/// One case of the curve.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvePoint {
    /// The swept field's value.
    pub x: f64,
    /// The first body's forward speed (mm/s); `None`: no body, or diverged.
    pub speed_mm_s: Option<f64>,
    /// The speed's min and max over the `--spread` members (mm/s); `None` without a spread.
    pub bounds_mm_s: Option<(f64, f64)>,
    /// The regime word (`stepping`, …, `diverged`).
    pub regime: &'static str,
    /// The members of its `--spread` found different regimes (the letter gets a `*`).
    pub mixed: bool,
    /// Some actuator is outside its measured envelope (a grey band behind the case).
    pub outside: bool,
}

/// A one-field sweep's curve.
#[derive(Clone, Debug, Default)]
pub struct GaitCurve {
    /// The swept field (x axis).
    pub x_label: String,
    /// The cases, in any order (drawn by increasing x).
    pub points: Vec<CurvePoint>,
}

/// The colour a regime's marker and letter are drawn in (Okabe–Ito; black: diverged).
pub fn regime_colour(regime: &str) -> RGBColor {
    match regime {
        "stepping" => PALETTE[0],
        "hopping" => PALETTE[1],
        "dragging" => PALETTE[4],
        "lifted" => PALETTE[3],
        "vibrating" => PALETTE[5],
        "parked" => RGBColor(120, 120, 120),
        _ => BLACK,
    }
}

/// The band behind a case outside the envelope: the map's shade, lighter, as nothing is drawn
/// over it but the curve.
fn band() -> RGBAColor {
    shade().mix(0.35)
}

const LINE: RGBColor = RGBColor(90, 90, 90);

/// A tick label: whole numbers without a decimal point, others with the fewest decimals (up to
/// 6) that hold them (so 2.5, not 2.50 or 2.5000000000000004).
fn tick(v: f64) -> String {
    // Plotters' ticks near zero may be a rounding error off it: no "-0".
    let v = if v.abs() < 1e-9 { 0.0 } else { v };
    let close = |s: &str| {
        s.parse::<f64>()
            .is_ok_and(|p| (p - v).abs() <= 1e-9 * v.abs().max(1.0))
    };
    (0..=6)
        .map(|d| format!("{v:.d$}"))
        .find(|s| close(s))
        .unwrap_or_else(|| format!("{v:.3e}"))
}

/// Where a case's letter goes around its marker: the side (of eight, in pixels, y down) that
/// lies farthest in angle from what leaves the marker (the curve to its neighbours, its error
/// bar, the zero line through it), of those inside the plot; ties go to the first of `prefer`.
fn letter_side(
    blocked: &[(f64, f64)],
    prefer: &[(i32, i32)],
    fits: impl Fn((i32, i32)) -> bool,
) -> (i32, i32) {
    let angle = |a: (f64, f64), b: (f64, f64)| {
        let d = (a.1.atan2(a.0) - b.1.atan2(b.0)).abs();
        d.min(std::f64::consts::TAU - d)
    };
    let score = |s: (i32, i32)| {
        blocked
            .iter()
            .map(|&b| angle((s.0 as f64, s.1 as f64), b))
            .fold(std::f64::consts::PI, f64::min)
    };
    let mut best: Option<((i32, i32), f64)> = None;
    for &s in prefer.iter().filter(|&&s| fits(s)) {
        let v = score(s);
        // A side must be clearly better (10°) to beat an earlier one.
        if best.is_none_or(|(_, b)| v > b + 0.17) {
            best = Some((s, v));
        }
    }
    best.map_or(prefer[0], |(s, _)| s)
}

impl Figure for GaitCurve {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let (main, side) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 200);
        let mut pts = self.points.clone();
        pts.sort_by(|a, b| a.x.total_cmp(&b.x));
        let xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
        let ex = edges(&xs);
        // The y range holds zero, every speed and every bar, with room for the letters.
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for p in &pts {
            for v in p
                .speed_mm_s
                .into_iter()
                .chain(p.bounds_mm_s.into_iter().flat_map(|(a, b)| [a, b]))
            {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let span = if hi - lo > 1e-9 { hi - lo } else { 1.0 };
        let yr = (lo - 0.1 * span)..(hi + 0.1 * span);
        // A tick at each case while they are few, at every k-th when many.
        let every = xs.len().div_ceil(12).max(1);
        let keys: Vec<f64> = xs.iter().copied().step_by(every).collect();
        let mut chart = ChartBuilder::on(&main)
            .margin(24)
            .margin_right(12)
            .x_label_area_size(70)
            .y_label_area_size(110)
            .build_cartesian_2d(ex[0]..ex[ex.len() - 1], yr.clone())
            .map_err(msg)?;
        // The bands first, so that the grid and everything else lie over them.
        chart
            .draw_series(
                pts.iter()
                    .enumerate()
                    .filter(|(_, p)| p.outside)
                    .map(|(i, _)| {
                        Rectangle::new([(ex[i], yr.start), (ex[i + 1], yr.end)], band().filled())
                    }),
            )
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc("forward speed (mm/s)")
            // The x ticks are drawn below, one at each case's value.
            .x_labels(0)
            .y_label_formatter(&|y| tick(*y))
            .label_style((FONT, 24))
            .axis_desc_style((FONT, 28))
            .bold_line_style(BLACK.mix(0.08))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(msg)?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        let label = TextStyle::from((FONT, 24).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        for &k in &keys {
            let x = chart.backend_coord(&(k, yr.start)).0;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(k, yr.start), (k, yr.end)],
                    BLACK.mix(0.08),
                )))
                .map_err(msg)?;
            main.draw(&PathElement::new(vec![(x, py.end), (x, py.end + 5)], BLACK))
                .map_err(msg)?;
            main.draw(&Text::new(tick(k), (x, py.end + 9), label.clone()))
                .map_err(msg)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(ex[0], 0.0), (ex[ex.len() - 1], 0.0)],
                BLACK.mix(0.6).stroke_width(2),
            )))
            .map_err(msg)?;
        // The curve: runs of consecutive cases with a speed, broken at those without.
        let mut run: Vec<(f64, f64)> = Vec::new();
        let mut runs = Vec::new();
        for p in &pts {
            match p.speed_mm_s {
                Some(v) => run.push((p.x, v)),
                None => runs.push(std::mem::take(&mut run)),
            }
        }
        runs.push(run);
        for r in runs.into_iter().filter(|r| r.len() > 1) {
            chart
                .draw_series(LineSeries::new(r, LINE.stroke_width(2)))
                .map_err(msg)?;
        }
        // Marker and letter sizes shrink as the cases crowd.
        let per = f64::from(px.end - px.start) / pts.len().max(1) as f64;
        let radius = (0.18 * per).clamp(3.0, 8.0) as i32;
        let size = (0.45 * per).clamp(12.0, 26.0);
        let coord = chart.as_coord_spec().clone();
        let at = |x: f64, y: f64| {
            let (a, b) = coord.translate(&(x, y));
            (f64::from(a), f64::from(b))
        };
        let zero = at(ex[0], 0.0).1;
        for (i, p) in pts.iter().enumerate() {
            let c = regime_colour(p.regime);
            let mut text = letter(p.regime);
            if p.mixed {
                text.push('*');
            }
            let font = (FONT, size, FontStyle::Bold).into_font();
            let centred = TextStyle::from(font)
                .color(&c)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let (w, h) = (0.72 * size * text.chars().count() as f64, 0.75 * size);
            let Some(v) = p.speed_mm_s else {
                // No speed (diverged, or no body): the letter alone, on the zero line, which
                // stops short of it.
                let (hw, hh) = ((w / 2.0) as i32 + 3, (h / 2.0) as i32 + 3);
                let gap = |fill: RGBAColor| {
                    EmptyElement::at((p.x, 0.0))
                        + Rectangle::new([(-hw, -hh), (hw, hh)], fill.filled())
                };
                chart
                    .draw_series(
                        std::iter::once(gap(WHITE.to_rgba())).chain(p.outside.then(|| gap(band()))),
                    )
                    .map_err(msg)?;
                chart
                    .draw_series(std::iter::once(Text::new(text, (p.x, 0.0), centred)))
                    .map_err(msg)?;
                continue;
            };
            let me = at(p.x, v);
            let mut blocked = Vec::new();
            if let Some((a, b)) = p.bounds_mm_s {
                let style = c.stroke_width(2);
                let cap = |y: f64| {
                    EmptyElement::at((p.x, y))
                        + PathElement::new(vec![(-radius, 0), (radius, 0)], style)
                };
                chart.draw_series([cap(a), cap(b)]).map_err(msg)?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(p.x, a.min(v)), (p.x, b.max(v))],
                        style,
                    )))
                    .map_err(msg)?;
                let reach = f64::from(radius) + 2.0;
                if me.1 - at(p.x, b).1 > reach {
                    blocked.push((0.0, -1.0));
                }
                if at(p.x, a).1 - me.1 > reach {
                    blocked.push((0.0, 1.0));
                }
            }
            chart
                .draw_series([
                    EmptyElement::at((p.x, v)) + Circle::new((0, 0), radius, c.filled()),
                    EmptyElement::at((p.x, v)) + Circle::new((0, 0), radius, WHITE.stroke_width(1)),
                ])
                .map_err(msg)?;
            // Where the letter goes: clear of the curve, the bar and the zero line.
            for j in [i.wrapping_sub(1), i + 1] {
                if let Some(w) = pts.get(j).and_then(|q| q.speed_mm_s.map(|w| at(q.x, w))) {
                    blocked.push((w.0 - me.0, w.1 - me.1));
                }
            }
            if (me.1 - zero).abs() < size {
                blocked.extend([(1.0, 0.0), (-1.0, 0.0)]);
            }
            let gap = f64::from(radius) + 3.0;
            let offset = |(sx, sy): (i32, i32)| {
                let k = if sx != 0 && sy != 0 { 0.8 } else { 1.0 };
                (
                    (k * f64::from(sx) * (gap + w / 2.0)).round() as i32,
                    (k * f64::from(sy) * (gap + h / 2.0)).round() as i32,
                )
            };
            let inside = |s: (i32, i32)| {
                let (dx, dy) = offset(s);
                let (cx, cy) = (me.0 + f64::from(dx), me.1 + f64::from(dy));
                cx - w / 2.0 >= f64::from(px.start)
                    && cx + w / 2.0 <= f64::from(px.end)
                    && cy - h / 2.0 >= f64::from(py.start)
                    && cy + h / 2.0 <= f64::from(py.end)
            };
            let prefer = if v < 0.0 { &BELOW_FIRST } else { &ABOVE_FIRST };
            let (dx, dy) = offset(letter_side(&blocked, prefer, inside));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((p.x, v)) + Text::new(text, (dx, dy), centred),
                ))
                .map_err(msg)?;
        }
        legend(&side, self)
    }
}

/// The sides a letter may take around its marker, in order of preference, for a point at or
/// above zero (above it first) …
const ABOVE_FIRST: [(i32, i32); 8] = [
    (0, -1),
    (0, 1),
    (1, -1),
    (-1, -1),
    (1, 1),
    (-1, 1),
    (1, 0),
    (-1, 0),
];
/// … and below zero (below it first).
const BELOW_FIRST: [(i32, i32); 8] = [
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
    (1, 0),
    (-1, 0),
];

/// The side panel: the regime letters in their colours, then what a star, a bar and a band
/// mean where the figure has them.
fn legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: &GaitCurve) -> Result<(), String> {
    let at_left = |f: FontDesc<'static>| TextStyle::from(f).pos(Pos::new(HPos::Left, VPos::Center));
    let text = at_left((FONT, 22).into_font());
    let bold = (FONT, 22, FontStyle::Bold).into_font();
    let step = 30;
    let mut y = 30;
    area.draw(&Text::new("regime", (10, y), text.clone()))
        .map_err(msg)?;
    y += step + 4;
    let words = crate::gait::Regime::ALL
        .iter()
        .map(|r| r.name())
        .chain(["diverged"]);
    for w in words {
        let col = regime_colour(w);
        if w != "diverged" {
            area.draw(&Circle::new((20, y), 7, col.filled()))
                .map_err(msg)?;
        }
        let style = TextStyle::from(bold.clone())
            .color(&col)
            .pos(Pos::new(HPos::Center, VPos::Center));
        area.draw(&Text::new(letter(w), (44, y), style))
            .map_err(msg)?;
        area.draw(&Text::new(w, (62, y), text.clone()))
            .map_err(msg)?;
        y += step;
    }
    y += step / 2;
    let two_lines = |y: i32, a: &str, b: &str| -> Result<(), String> {
        area.draw(&Text::new(a.to_string(), (62, y), text.clone()))
            .map_err(msg)?;
        area.draw(&Text::new(b.to_string(), (62, y + step - 4), text.clone()))
            .map_err(msg)
    };
    if c.points.iter().any(|p| p.mixed) {
        let style = TextStyle::from(bold.clone()).pos(Pos::new(HPos::Center, VPos::Center));
        area.draw(&Text::new("*", (44, y + 4), style))
            .map_err(msg)?;
        two_lines(y, "regimes differ", "over --spread")?;
        y += 2 * step + 8;
    }
    if c.points.iter().any(|p| p.bounds_mm_s.is_some()) {
        let s = LINE.stroke_width(2);
        for e in [
            PathElement::new(vec![(38, y - 8), (50, y - 8)], s),
            PathElement::new(vec![(38, y + 22), (50, y + 22)], s),
            PathElement::new(vec![(44, y - 8), (44, y + 22)], s),
        ] {
            area.draw(&e).map_err(msg)?;
        }
        area.draw(&Circle::new((44, y + 7), 6, LINE.filled()))
            .map_err(msg)?;
        two_lines(y, "min–max over", "--spread")?;
        y += 2 * step + 8;
    }
    if c.points.iter().any(|p| p.outside) {
        area.draw(&Rectangle::new(
            [(10, y - 10), (52, y + 24)],
            band().filled(),
        ))
        .map_err(msg)?;
        two_lines(y, "outside the", "envelope")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_short() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-0.0), "0");
        assert_eq!(tick(-5.5e-17), "0");
        assert_eq!(tick(-350.0), "-350");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(0.1 + 0.2), "0.3");
        assert_eq!(tick(0.0001), "0.0001");
        assert_eq!(tick(12.5), "12.5");
    }

    #[test]
    fn the_letter_leaves_the_curve_alone() {
        // Nothing in the way: the first preferred side. The curve falling through the marker
        // (up-left to down-right) and a bar: a side across the curve.
        let all = |_| true;
        assert_eq!(letter_side(&[], &[(0, -1), (0, 1)], all), (0, -1));
        let up = ABOVE_FIRST;
        let side = letter_side(
            &[(-1.0, -1.0), (1.0, 1.0), (0.0, -1.0), (0.0, 1.0)],
            &up,
            all,
        );
        assert!(side == (1, -1) || side == (-1, 1), "{side:?}");
        // A side outside the plot is never taken.
        assert_eq!(letter_side(&[], &up, |s| s != (0, -1)), (0, 1));
    }
}
