//! Rig figures: the footfall (gait) diagram and the top view of a body's path.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, PALETTE, msg, padded};

/// The classic gait diagram: one row per actuator, a bar wherever its tip is in contact.
#[derive(Clone, Debug, Default)]
pub struct GaitDiagram {
    /// Per actuator, top to bottom: its name and its contact intervals `(t0, t1)` (s).
    pub rows: Vec<(String, Vec<(f64, f64)>)>,
    /// The time window shown (s).
    pub window: (f64, f64),
    /// Per row, a note drawn above its bars at the right (a `--spread`'s duty-factor interval);
    /// empty for none.
    pub notes: Vec<String>,
}

impl GaitDiagram {
    /// Contact intervals of `contact[k]` sampled at `t[k]`, clipped to `window`.
    pub fn intervals(t: &[f64], contact: &[bool], window: (f64, f64)) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let mut start = None;
        for (k, (&tk, &c)) in t.iter().zip(contact).enumerate() {
            if tk < window.0 || tk > window.1 {
                continue;
            }
            match (c, start) {
                (true, None) => start = Some(tk),
                (false, Some(s)) => {
                    out.push((s, tk));
                    start = None;
                }
                _ => {}
            }
            if k + 1 == t.len().min(contact.len())
                && let Some(s) = start.take()
            {
                out.push((s, tk));
            }
        }
        if let Some(s) = start {
            out.push((s, window.1));
        }
        out
    }
}

impl Figure for GaitDiagram {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let n = self.rows.len().max(1);
        let (t0, t1) = self.window;
        let xr = if t1 > t0 { t0..t1 } else { t0..t0 + 1.0 };
        let mut chart = ChartBuilder::on(area)
            .margin(24)
            .x_label_area_size(70)
            .y_label_area_size(140)
            .build_cartesian_2d(xr, 0.0..n as f64)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc("Time (s)")
            .y_labels(0)
            .disable_y_mesh()
            .label_style((FONT, 26))
            .axis_desc_style((FONT, 30))
            .light_line_style(WHITE)
            .draw()
            .map_err(msg)?;
        // Row names in the label area, centred on their rows (font shrinks for many rows).
        let size = (26.0f64).min(0.6 * chart.plotting_area().dim_in_pixel().1 as f64 / n as f64);
        let font = (FONT, size.max(9.0)).into_font();
        for (i, (name, _)) in self.rows.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(self.window.0, (n - i) as f64 - 0.5));
            let (ax, ay) = area.get_base_pixel();
            area.draw(&Text::new(
                name.clone(),
                (
                    px - ax - 12 - (name.len() as f64 * size * 0.55) as i32,
                    py - ay - (size * 0.5) as i32,
                ),
                font.clone(),
            ))
            .map_err(msg)?;
        }
        for (i, (_, bars)) in self.rows.iter().enumerate() {
            let y = (n - i - 1) as f64;
            let c = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(
                    bars.iter()
                        .map(|&(a, b)| Rectangle::new([(a, y + 0.2), (b, y + 0.8)], c.filled())),
                )
                .map_err(msg)?;
            if let Some(note) = self.notes.get(i).filter(|s| !s.is_empty()) {
                let grey = BLACK.mix(0.7);
                let style = TextStyle::from((FONT, (0.75 * size).max(9.0)).into_font())
                    .color(&grey)
                    .pos(plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Right,
                        plotters::style::text_anchor::VPos::Center,
                    ));
                chart
                    .draw_series(std::iter::once(Text::new(
                        note.clone(),
                        (t1 - 0.005 * (t1 - t0), y + 0.9),
                        style,
                    )))
                    .map_err(msg)?;
            }
        }
        if self.rows.iter().all(|r| r.1.is_empty()) {
            chart
                .draw_series(std::iter::once(Text::new(
                    "no tip touched anything in this window",
                    (t0 + 0.05 * (t1 - t0), 0.5 * n as f64),
                    (FONT, 28).into_font().color(&BLACK.mix(0.6)),
                )))
                .map_err(msg)?;
        }
        Ok(())
    }
}

/// Top view (X right, Z down the page as seen from above with Y up) of solids' paths (mm).
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Per solid: its name and its path `(x, z)` (mm).
    pub paths: Vec<(String, Vec<(f64, f64)>)>,
}

impl Figure for Trajectory {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let pts = self.paths.iter().flat_map(|p| p.1.iter());
        let (mut x0, mut x1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, z) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            z0 = z0.min(z);
            z1 = z1.max(z);
        }
        if x0 > x1 {
            (x0, x1, z0, z1) = (-1.0, 1.0, -1.0, 1.0);
        }
        // Equal scales: widen the narrower range to the figure's aspect.
        let (w, h) = area.dim_in_pixel();
        let aspect = (w as f64 - 120.0) / (h as f64 - 100.0);
        let (cx, cz) = (0.5 * (x0 + x1), 0.5 * (z0 + z1));
        let mut sx = (x1 - x0).max(10.0);
        let mut sz = (z1 - z0).max(10.0);
        if sx / sz > aspect {
            sz = sx / aspect;
        } else {
            sx = sz * aspect;
        }
        let xr = padded(cx - 0.5 * sx, cx + 0.5 * sx);
        // Seen from above with Y up, +Z points down the page.
        let zr = padded(cz - 0.5 * sz, cz + 0.5 * sz);
        let zr = zr.end..zr.start;
        let mut chart = ChartBuilder::on(area)
            .margin(24)
            .x_label_area_size(70)
            .y_label_area_size(100)
            .build_cartesian_2d(xr, zr)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc("x (mm)")
            .y_desc("z (mm)")
            .label_style((FONT, 26))
            .axis_desc_style((FONT, 30))
            .light_line_style(WHITE)
            .draw()
            .map_err(msg)?;
        for (i, (name, path)) in self.paths.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(path.iter().copied(), c.stroke_width(3)))
                .map_err(msg)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(3))
                });
            if let (Some(&a), Some(&b)) = (path.first(), path.last()) {
                chart
                    .draw_series([
                        Circle::new(a, 8, c.stroke_width(3)),
                        Circle::new(b, 8, c.filled()),
                    ])
                    .map_err(msg)?;
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 26))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.3))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_runs_become_intervals() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let c = [false, true, true, false, true, true];
        assert_eq!(
            GaitDiagram::intervals(&t, &c, (0.0, 5.0)),
            vec![(1.0, 3.0), (4.0, 5.0)]
        );
        assert_eq!(GaitDiagram::intervals(&t, &c, (2.5, 5.0)), vec![(4.0, 5.0)]);
    }
}
