//! The continuum actuator's figures: a discretisation's error against the number of segments
//! (log–log, with each series' fitted slope), and centrelines drawn side by side (the rod
//! against the beam at a turning point).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, PALETTE, msg};

/// One series of [`ErrorVsSegments`]: |relative error| at each N.
#[derive(Clone, Debug, Default)]
pub struct ErrorSeries {
    /// Legend label ("mode 1, linearised").
    pub label: String,
    /// (N, |relative error|), N increasing.
    pub points: Vec<(f64, f64)>,
    /// Dashed line.
    pub dashed: bool,
    /// Palette index.
    pub color: usize,
}

impl ErrorSeries {
    /// The least-squares slope of log|error| against log N: the observed order is its negative.
    pub fn slope(&self) -> f64 {
        let pts: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|&(n, e)| (n.ln(), e.ln()))
            .collect();
        let k = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / k,
            pts.iter().map(|p| p.1).sum::<f64>() / k,
        );
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        sxy / sxx
    }
}

/// Error (or any positive quantity) against N, log–log, each series with its fitted slope.
#[derive(Clone, Debug, Default)]
pub struct ErrorVsSegments {
    /// The x axis; empty: "segments N".
    pub x_label: String,
    /// The y axis.
    pub y_label: String,
    /// The series.
    pub series: Vec<ErrorSeries>,
    /// The legend in the lower right corner (default: lower left).
    pub legend_lower_right: bool,
}

impl Figure for ErrorVsSegments {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let pts = || {
            self.series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| p.1 > 0.0)
        };
        let (x0, x1) = pts().fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.0), a.1.max(p.0)));
        let (y0, y1) = pts().fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        if !x0.is_finite() {
            return Ok(());
        }
        let mut chart = ChartBuilder::on(area)
            .margin(24)
            .x_label_area_size(70)
            .y_label_area_size(120)
            .build_cartesian_2d(
                (x0 / 1.3..x1 * 1.3).log_scale(),
                (y0 / 2.0..y1 * 2.0).log_scale(),
            )
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc(if self.x_label.is_empty() {
                "segments N"
            } else {
                &self.x_label
            })
            .y_desc(&self.y_label)
            // 1, 2 and 5 in each decade: every minor value's label would overrun its neighbours.
            .x_label_formatter(&|x| {
                let m = x / 10f64.powf(x.log10().floor());
                if [1.0, 2.0, 5.0].iter().any(|d| (m - d).abs() < 1e-6) {
                    format!("{x:.0}")
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .label_style((FONT, 24))
            .axis_desc_style((FONT, 28))
            .draw()
            .map_err(msg)?;
        for s in &self.series {
            let c = PALETTE[s.color % PALETTE.len()];
            let style = c.stroke_width(3);
            let line: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| p.1 > 0.0).collect();
            let label = format!("{} (slope {:.2})", s.label, s.slope());
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(line.clone(), 12, 8, style))
                    .map_err(msg)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(3))
                    });
                chart
                    .draw_series(line.iter().map(|&p| TriangleMarker::new(p, 9, c.filled())))
                    .map_err(msg)?;
            } else {
                chart
                    .draw_series(LineSeries::new(line.clone(), style))
                    .map_err(msg)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(3))
                    });
                chart
                    .draw_series(line.iter().map(|&p| Circle::new(p, 7, c.filled())))
                    .map_err(msg)?;
            }
        }
        chart
            .configure_series_labels()
            .position(if self.legend_lower_right {
                SeriesLabelPosition::LowerRight
            } else {
                SeriesLabelPosition::LowerLeft
            })
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 20))
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}

/// Centrelines in the bending plane (mm), drawn to scale.
#[derive(Clone, Debug, Default)]
pub struct Centrelines {
    /// (label, points (along, across) in mm, palette index).
    pub lines: Vec<(String, Vec<(f64, f64)>, usize)>,
}

impl Figure for Centrelines {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let all = || self.lines.iter().flat_map(|l| l.1.iter());
        let xmax = all().fold(1.0f64, |m, p| m.max(p.0));
        let ymax = all().fold(1.0f64, |m, p| m.max(p.1.abs()));
        // Equal scales on both axes.
        let (w, h) = area.dim_in_pixel();
        let span = (xmax * 1.15).max(ymax * 1.15 * w as f64 / h as f64);
        let mut chart = ChartBuilder::on(area)
            .margin(24)
            .x_label_area_size(70)
            .y_label_area_size(90)
            .build_cartesian_2d(
                -0.05 * span..span,
                -0.1 * span * h as f64 / w as f64..0.9 * span * h as f64 / w as f64,
            )
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc("along the straight actuator (mm)")
            .y_desc("across (mm)")
            .label_style((FONT, 24))
            .axis_desc_style((FONT, 28))
            .draw()
            .map_err(msg)?;
        for (label, pts, color) in &self.lines {
            let c = PALETTE[*color % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(5)))
                .map_err(msg)?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(5))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 22))
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slope_is_the_order_of_a_power_law() {
        let s = |p: i32| ErrorSeries {
            points: [4.0, 8.0, 16.0, 32.0]
                .iter()
                .map(|&n: &f64| (n, 3.0 * n.powi(-p)))
                .collect(),
            ..Default::default()
        };
        assert!((s(2).slope() + 2.0).abs() < 1e-12 && (s(1).slope() + 1.0).abs() < 1e-12);
    }
}
