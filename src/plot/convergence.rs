//! A search's convergence: per generation, the best score so far and the generation's median,
//! one pair of lines per restart (shard), against the generation.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, PALETTE, msg, padded};

/// One restart's history.
#[derive(Clone, Debug, Default)]
pub struct ConvergenceSeries {
    /// Legend label ("restart 1/2", or "" alone).
    pub label: String,
    /// Per generation: (generation, best score so far, median score of the generation).
    pub points: Vec<(f64, f64, f64)>,
}

/// The convergence figure.
#[derive(Clone, Debug, Default)]
pub struct Convergence {
    /// The y axis ("score (mm/s)").
    pub y_label: String,
    /// The restarts.
    pub series: Vec<ConvergenceSeries>,
}

impl Figure for Convergence {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let pts = self.series.iter().flat_map(|s| s.points.iter());
        let (mut x1, mut ylo, mut yhi) = (1.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for &(g, b, m) in pts {
            x1 = x1.max(g);
            for v in [b, m] {
                ylo = ylo.min(v);
                yhi = yhi.max(v);
            }
        }
        let yr = if ylo.is_finite() {
            padded(ylo, yhi)
        } else {
            0.0..1.0
        };
        let mut chart = ChartBuilder::on(area)
            .margin(24)
            .x_label_area_size(70)
            .y_label_area_size(110)
            .build_cartesian_2d(-0.2..(x1 + 0.2), yr)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc("generation")
            .y_desc(&self.y_label)
            // Generations are whole: one label each (at most 11), none between them.
            .x_labels(((x1 as usize) + 1).min(11))
            .x_label_formatter(&|x| {
                if (x - x.round()).abs() < 1e-6 && *x >= 0.0 {
                    format!("{}", x.round() as i64)
                } else {
                    String::new()
                }
            })
            .label_style((FONT, 24))
            .axis_desc_style((FONT, 28))
            .light_line_style(WHITE)
            .draw()
            .map_err(msg)?;
        for (k, s) in self.series.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let best: Vec<(f64, f64)> = s.points.iter().map(|p| (p.0, p.1)).collect();
            let median: Vec<(f64, f64)> = s.points.iter().map(|p| (p.0, p.2)).collect();
            let name = |what: &str| {
                if s.label.is_empty() {
                    what.to_string()
                } else {
                    format!("{what}, {}", s.label)
                }
            };
            chart
                .draw_series(LineSeries::new(best.iter().copied(), c.stroke_width(4)))
                .map_err(msg)?
                .label(name("best so far"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(4))
                });
            chart
                .draw_series(best.iter().map(|&p| Circle::new(p, 5, c.filled())))
                .map_err(msg)?;
            chart
                .draw_series(DashedLineSeries::new(
                    median.iter().copied(),
                    9,
                    6,
                    c.stroke_width(2),
                ))
                .map_err(msg)?
                .label(name("generation median"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font((FONT, 22))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}
