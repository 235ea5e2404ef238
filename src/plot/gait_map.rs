//! The gait map: forward speed as a heat map over two swept fields, each cell marked with the
//! regime's initial, so the stepping band shows at a glance; cells whose flows lie outside the
//! actuators' measured envelope (extrapolated Ψ, or the stall band) are shaded grey.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, msg};

/// A two-field sweep's map.
#[derive(Clone, Debug, Default)]
pub struct GaitMap {
    /// The first field (x axis).
    pub x_label: String,
    /// The second field (y axis).
    pub y_label: String,
    /// Its values, increasing.
    pub xs: Vec<f64>,
    /// Its values, increasing.
    pub ys: Vec<f64>,
    /// Per case: x, y, the value coloured (`None`: none, or diverged), regime word.
    pub cells: Vec<(f64, f64, Option<f64>, &'static str)>,
    /// What the cells' value is: the first body's forward speed, or for a scene without a
    /// body the first actuator's frequency.
    pub value: MapValue,
    /// Per case, in the order of `cells`: the members of a `--spread` found different regimes
    /// (the cell's letter gets a `*`). Empty without a spread.
    pub mixed: Vec<bool>,
    /// Per case, in the order of `cells`: some actuator is outside its measured envelope
    /// (the cell is shaded). Empty: none is.
    pub outside: Vec<bool>,
}

/// What a gait map's cells are coloured by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MapValue {
    /// The first body's forward speed (mm/s), blue backward to red forward.
    #[default]
    Speed,
    /// The first actuator's operating frequency (Hz), for a scene without a body: white at 0
    /// to red; a cell where it does not sustain has none.
    Frequency,
}

impl MapValue {
    /// The scale's title.
    pub fn title(self) -> &'static str {
        match self {
            Self::Speed => "speed (mm/s)",
            Self::Frequency => "frequency (Hz)",
        }
    }
}

/// The shade over a cell outside the envelope.
pub(super) fn shade() -> RGBAColor {
    RGBColor(70, 70, 70).mix(0.5)
}

/// Blue (backward) – white (0) – red (forward), by speed over the largest |speed|.
fn colour(v: f64, vmax: f64) -> RGBColor {
    let s = (v / vmax).clamp(-1.0, 1.0);
    let mix = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if s >= 0.0 {
        RGBColor(
            mix(255.0, 178.0, s),
            mix(255.0, 24.0, s),
            mix(255.0, 43.0, s),
        )
    } else {
        RGBColor(
            mix(255.0, 33.0, -s),
            mix(255.0, 102.0, -s),
            mix(255.0, 172.0, -s),
        )
    }
}

/// Cell edges around sorted centres: midpoints, the ends half a step out.
pub(super) fn edges(c: &[f64]) -> Vec<f64> {
    match c {
        [] => vec![0.0, 1.0],
        [x] => vec![x - 0.5, x + 0.5],
        _ => {
            let mut e = vec![c[0] - 0.5 * (c[1] - c[0])];
            e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(c[c.len() - 1] + 0.5 * (c[c.len() - 1] - c[c.len() - 2]));
            e
        }
    }
}

/// The letter a regime word is marked with (`X`: diverged).
pub fn letter(regime: &str) -> String {
    match regime {
        "diverged" => "X".into(),
        r => r.get(..1).unwrap_or("?").to_ascii_uppercase(),
    }
}

fn index(c: &[f64], v: f64) -> usize {
    c.iter()
        .enumerate()
        .min_by(|a, b| (a.1 - v).abs().total_cmp(&(b.1 - v).abs()))
        .map_or(0, |(i, _)| i)
}

impl Figure for GaitMap {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let (main, side) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 190);
        let (ex, ey) = (edges(&self.xs), edges(&self.ys));
        let mut chart = ChartBuilder::on(&main)
            .margin(24)
            .x_label_area_size(70)
            .y_label_area_size(110)
            .build_cartesian_2d(ex[0]..ex[ex.len() - 1], ey[0]..ey[ey.len() - 1])
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .disable_mesh()
            .label_style((FONT, 24))
            .axis_desc_style((FONT, 28))
            .draw()
            .map_err(msg)?;
        let vmax = self
            .cells
            .iter()
            .filter_map(|c| c.2)
            .fold(1e-9f64, |m, v| m.max(v.abs()));
        let size = {
            let (w, h) = chart.plotting_area().dim_in_pixel();
            let per = (w as f64 / self.xs.len().max(1) as f64)
                .min(h as f64 / self.ys.len().max(1) as f64);
            (0.45 * per).clamp(10.0, 34.0)
        };
        for (k, &(x, y, v, regime)) in self.cells.iter().enumerate() {
            let (i, j) = (index(&self.xs, x), index(&self.ys, y));
            let fill = match v {
                Some(v) => colour(v, vmax),
                None => RGBColor(200, 200, 200),
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                    fill.filled(),
                )))
                .map_err(msg)?;
            if self.outside.get(k).copied().unwrap_or(false) {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                        shade().filled(),
                    )))
                    .map_err(msg)?;
            }
            let mut letter = letter(regime);
            if self.mixed.get(k).copied().unwrap_or(false) {
                letter.push('*');
            }
            let style = TextStyle::from((FONT, size).into_font()).color(&BLACK).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            );
            chart
                .draw_series(std::iter::once(Text::new(letter, (x, y), style)))
                .map_err(msg)?;
        }
        // Legend: the speed scale and the regime letters.
        let font = (FONT, 22).into_font();
        side.draw(&Text::new(self.value.title(), (10, 30), font.clone()))
            .map_err(msg)?;
        let (top, bottom) = (60, 330);
        // A frequency is never negative: its scale runs from 0.
        let s_min = match self.value {
            MapValue::Speed => -1.0,
            MapValue::Frequency => 0.0,
        };
        for k in 0..=40 {
            let s = 1.0 - (1.0 - s_min) * k as f64 / 40.0;
            let y = top + (bottom - top) * k / 40;
            side.draw(&Rectangle::new(
                [(20, y), (50, y + (bottom - top) / 40 + 1)],
                colour(s * vmax, vmax).filled(),
            ))
            .map_err(msg)?;
        }
        let (mid, low) = (0.5 * (1.0 + s_min), s_min);
        for (s, y) in [(1.0, top), (mid, (top + bottom) / 2), (low, bottom)] {
            side.draw(&Text::new(
                match self.value {
                    MapValue::Speed => format!("{:+.0}", s * vmax),
                    MapValue::Frequency => format!("{:.1}", s * vmax),
                },
                (58, y - 10),
                font.clone(),
            ))
            .map_err(msg)?;
        }
        for (k, r) in crate::gait::Regime::ALL.iter().enumerate() {
            let n = r.name();
            side.draw(&Text::new(
                format!("{}  {n}", letter(n)),
                (10, 380 + 30 * k as i32),
                font.clone(),
            ))
            .map_err(msg)?;
        }
        side.draw(&Text::new(
            "X  diverged",
            (10, 380 + 30 * crate::gait::Regime::ALL.len() as i32),
            font.clone(),
        ))
        .map_err(msg)?;
        let mut row = crate::gait::Regime::ALL.len() as i32 + 1;
        if self.mixed.iter().any(|m| *m) {
            side.draw(&Text::new(
                "*  regimes differ",
                (10, 380 + 30 * row),
                font.clone(),
            ))
            .map_err(msg)?;
            side.draw(&Text::new(
                "   over --spread",
                (10, 380 + 30 * (row + 1)),
                font.clone(),
            ))
            .map_err(msg)?;
            row += 2;
        }
        if self.outside.iter().any(|m| *m) {
            let y = 380 + 30 * row;
            side.draw(&Rectangle::new([(10, y), (30, y + 20)], shade().filled()))
                .map_err(msg)?;
            side.draw(&Text::new("outside the", (38, y), font.clone()))
                .map_err(msg)?;
            side.draw(&Text::new("   envelope", (10, y + 30), font.clone()))
                .map_err(msg)?;
        }
        Ok(())
    }
}
