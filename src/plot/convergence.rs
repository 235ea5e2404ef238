//! A search's convergence: per generation, the best feasible objective so far and the
//! generation's median objective (penalised and infeasible candidates left out), one pair of
//! lines per restart (shard), against the generation; below, on its own axis, how many of each
//! generation's candidates were infeasible and how many penalised.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, PALETTE, msg, padded};

/// One restart's history.
#[derive(Clone, Debug, Default)]
pub struct ConvergenceSeries {
    /// Legend label ("restart 1/2", or "" alone).
    pub label: String,
    /// Per generation: (generation, best feasible objective so far, the generation's median
    /// feasible objective); `None` where there is none yet.
    pub points: Vec<(f64, Option<f64>, Option<f64>)>,
    /// Per generation: (generation, infeasible candidates, penalised candidates).
    pub counts: Vec<(f64, usize, usize)>,
}

/// The convergence figure.
#[derive(Clone, Debug, Default)]
pub struct Convergence {
    /// The objective's axis ("forward speed (mm/s)").
    pub y_label: String,
    /// The restarts.
    pub series: Vec<ConvergenceSeries>,
}

/// Generations are whole: one label each (at most 11), none between them.
fn generation_label(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-6 && *x >= 0.0 {
        format!("{}", x.round() as i64)
    } else {
        String::new()
    }
}

impl Figure for Convergence {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let h = area.dim_in_pixel().1;
        let (top, bottom) = area.split_vertically(h * 64 / 100);
        let mut x1 = 1.0f64;
        let (mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut cmax = 1usize;
        for s in &self.series {
            for &(g, b, m) in &s.points {
                x1 = x1.max(g);
                for v in [b, m].into_iter().flatten() {
                    ylo = ylo.min(v);
                    yhi = yhi.max(v);
                }
            }
            for &(_, i, p) in &s.counts {
                cmax = cmax.max(i).max(p);
            }
        }
        let yr = if ylo.is_finite() {
            padded(ylo, yhi)
        } else {
            0.0..1.0
        };
        let xr = -0.2..(x1 + 0.2);
        let labels = ((x1 as usize) + 1).min(11);
        let mut chart = ChartBuilder::on(&top)
            .margin(24)
            .x_label_area_size(40)
            .y_label_area_size(110)
            .build_cartesian_2d(xr.clone(), yr)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .y_desc(&self.y_label)
            .x_labels(labels)
            .x_label_formatter(&generation_label)
            .label_style((FONT, 24))
            .axis_desc_style((FONT, 26))
            .light_line_style(WHITE)
            .draw()
            .map_err(msg)?;
        let name = |s: &ConvergenceSeries, what: &str| {
            if s.label.is_empty() {
                what.to_string()
            } else {
                format!("{what}, {}", s.label)
            }
        };
        for (k, s) in self.series.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let best: Vec<(f64, f64)> = s.points.iter().filter_map(|p| Some((p.0, p.1?))).collect();
            let median: Vec<(f64, f64)> =
                s.points.iter().filter_map(|p| Some((p.0, p.2?))).collect();
            chart
                .draw_series(LineSeries::new(best.iter().copied(), c.stroke_width(4)))
                .map_err(msg)?
                .label(name(s, "best feasible so far"))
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
                .label(name(s, "generation median (feasible)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font((FONT, 20))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(msg)?;
        // The candidates the objective's axis leaves out, counted.
        let mut counts = ChartBuilder::on(&bottom)
            .margin(24)
            .margin_top(4)
            .x_label_area_size(60)
            .y_label_area_size(110)
            .build_cartesian_2d(xr, 0.0..(cmax as f64 * 1.15))
            .map_err(msg)?;
        counts
            .configure_mesh()
            .x_desc("generation")
            .y_desc("candidates")
            .x_labels(labels)
            .x_label_formatter(&generation_label)
            .y_labels(4)
            .y_label_formatter(&|y| format!("{y:.0}"))
            .label_style((FONT, 22))
            .axis_desc_style((FONT, 24))
            .light_line_style(WHITE)
            .draw()
            .map_err(msg)?;
        for (k, s) in self.series.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let inf: Vec<(f64, f64)> = s.counts.iter().map(|p| (p.0, p.1 as f64)).collect();
            let pen: Vec<(f64, f64)> = s.counts.iter().map(|p| (p.0, p.2 as f64)).collect();
            counts
                .draw_series(LineSeries::new(inf.iter().copied(), c.stroke_width(3)))
                .map_err(msg)?
                .label(name(s, "infeasible"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(3))
                });
            counts
                .draw_series(inf.iter().map(|&p| TriangleMarker::new(p, 7, c.filled())))
                .map_err(msg)?;
            counts
                .draw_series(DashedLineSeries::new(
                    pen.iter().copied(),
                    9,
                    6,
                    c.stroke_width(2),
                ))
                .map_err(msg)?
                .label(name(s, "penalised"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(2))
                });
        }
        counts
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(msg)?;
        Ok(())
    }
}
