//! The figures.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FONT, Figure, PALETTE, msg, padded};

/// One labelled series, possibly broken into pieces (gaps where there is no value).
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Contiguous pieces of (x, y).
    pub pieces: Vec<Vec<(f64, f64)>>,
    /// Colour index into the palette (e.g. one per scene).
    pub color: usize,
    /// Dashed line (e.g. the Rapier engine next to the solid rod).
    pub dashed: bool,
    /// Marker: 0 circle, 1 square, 2 triangle, 3 cross.
    pub marker: usize,
    /// Flows (x) at which the series has no value because the oscillation died out: marked on
    /// the axis (×) instead of left as a gap.
    pub stopped: Vec<f64>,
}

fn marker<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    pts: &[(f64, f64)],
    kind: usize,
    c: RGBColor,
) -> Result<(), String> {
    match kind % 4 {
        0 => chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 5, c.filled())))
            .map(|_| ()),
        1 => chart
            .draw_series(
                pts.iter()
                    .map(|&p| EmptyElement::at(p) + Rectangle::new([(-5, -5), (5, 5)], c.filled())),
            )
            .map(|_| ()),
        2 => chart
            .draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 7, c.filled())))
            .map(|_| ()),
        _ => chart
            .draw_series(pts.iter().map(|&p| Cross::new(p, 6, c.stroke_width(2))))
            .map(|_| ()),
    }
    .map_err(msg)
}

/// A legend drawn in its own panel: (label, colour, dashed, marker or None for a hollow
/// triangle of measured data).
fn legend_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, bool, Option<usize>)],
) -> Result<(), String> {
    let font = (FONT, 21).into_font();
    for (i, (label, c, dashed, mk)) in entries.iter().enumerate() {
        let y = 40 + 34 * i as i32;
        let c = *c;
        match mk {
            Some(kind) => {
                if *dashed {
                    for k in 0..3 {
                        area.draw(&PathElement::new(
                            vec![(8 + 14 * k, y), (16 + 14 * k, y)],
                            c.stroke_width(3),
                        ))
                        .map_err(msg)?;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(8, y), (46, y)], c.stroke_width(3)))
                        .map_err(msg)?;
                }
                let p = (27, y);
                match kind % 4 {
                    0 => area.draw(&Circle::new(p, 5, c.filled())).map_err(msg)?,
                    1 => area
                        .draw(&Rectangle::new([(22, y - 5), (32, y + 5)], c.filled()))
                        .map_err(msg)?,
                    2 => area
                        .draw(&TriangleMarker::new(p, 7, c.filled()))
                        .map_err(msg)?,
                    _ => area
                        .draw(&Cross::new(p, 6, c.stroke_width(2)))
                        .map_err(msg)?,
                }
            }
            // The "not sustained" key: a cross alone, as drawn on the axis.
            None if label.starts_with("not sustained") => area
                .draw(&Cross::new((27, y), 9, c.stroke_width(3)))
                .map_err(msg)?,
            None => area
                .draw(&TriangleMarker::new((27, y), 9, c.stroke_width(2)))
                .map_err(msg)?,
        }
        area.draw(&Text::new(label.clone(), (56, y - 11), font.clone()))
            .map_err(msg)?;
    }
    Ok(())
}

/// Fig. 11 style: operating frequency against flow, one line per model series, measured points
/// as markers.
#[derive(Clone, Debug, Default)]
pub struct FrequencyVsFlow {
    /// Model series (lines with dots), gaps where the actuator does not sustain.
    pub model: Vec<Series>,
    /// Measured series (hollow markers).
    pub measured: Vec<Series>,
}

fn bounds<'a>(pts: impl Iterator<Item = &'a (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    pts.fold(
        (
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
        ),
        |((x0, x1), (y0, y1)), &(x, y)| ((x0.min(x), x1.max(x)), (y0.min(y), y1.max(y))),
    )
}

impl Figure for FrequencyVsFlow {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let has_legend = !self.model.is_empty() || !self.measured.is_empty();
        let (plot, side) = area.split_horizontally(if has_legend {
            area.dim_in_pixel().0 * 70 / 100
        } else {
            area.dim_in_pixel().0
        });
        let stopped: Vec<(f64, f64)> = self
            .model
            .iter()
            .flat_map(|s| s.stopped.iter().map(|&x| (x, 0.0)))
            .collect();
        let all = self
            .model
            .iter()
            .chain(&self.measured)
            .flat_map(|s| s.pieces.iter().flatten())
            .chain(&stopped);
        let ((x0, x1), (_, y1)) = bounds(all);
        let (xr, yr) = if x0.is_finite() {
            (padded(x0, x1), 0.0..(y1 * 1.1).max(1.0))
        } else {
            (0.0..100.0, 0.0..10.0)
        };
        let mut chart = ChartBuilder::on(&plot)
            .margin(24)
            .x_label_area_size(70)
            .y_label_area_size(90)
            .build_cartesian_2d(xr, yr)
            .map_err(msg)?;
        chart
            .configure_mesh()
            .x_desc("Flow (L/min)")
            .y_desc("Operating frequency (Hz)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .label_style((FONT, 26))
            .axis_desc_style((FONT, 30))
            .light_line_style(WHITE)
            .draw()
            .map_err(msg)?;
        let mut entries = Vec::new();
        // Crosses for the flows that do not sustain: one row per series along the bottom, so
        // that models stopping at the same flow do not hide each other.
        let row = 0.022 * (y1 * 1.1).max(1.0);
        for (k, s) in self.model.iter().enumerate() {
            let c = PALETTE[s.color % PALETTE.len()];
            for piece in &s.pieces {
                if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(
                            piece.iter().copied(),
                            9,
                            6,
                            c.stroke_width(3),
                        ))
                        .map_err(msg)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(piece.iter().copied(), c.stroke_width(3)))
                        .map_err(msg)?;
                }
                marker(&mut chart, piece, s.marker, c)?;
            }
            // Where it does not sustain: a cross in the series' own row along the bottom.
            let y = row * (0.6 + k as f64);
            chart
                .draw_series(
                    s.stopped
                        .iter()
                        .map(|&x| Cross::new((x, y), 7, c.stroke_width(3))),
                )
                .map_err(msg)?;
            entries.push((s.label.clone(), c, s.dashed, Some(s.marker)));
        }
        if self.model.iter().any(|s| !s.stopped.is_empty()) {
            entries.push(("not sustained".into(), BLACK, false, None));
        }
        for s in &self.measured {
            let c = PALETTE[s.color % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s.pieces.iter().flatten().copied().collect();
            chart
                .draw_series(
                    pts.iter()
                        .map(|&p| TriangleMarker::new(p, 9, c.stroke_width(2))),
                )
                .map_err(msg)?;
            entries.push((s.label.clone(), c, false, None));
        }
        if has_legend {
            legend_panel(&side, &entries)?;
        }
        Ok(())
    }
}

/// The charts here: f64 × f64.
type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// One panel of a stacked figure: axes with labels, no minor grid; `x_desc` only on the bottom.
fn panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: Option<&str>,
    y_desc: &str,
) -> Result<Chart<'a, DB>, String> {
    let mut c = ChartBuilder::on(area)
        .margin(16)
        .x_label_area_size(if x_desc.is_some() { 60 } else { 40 })
        .y_label_area_size(90)
        .build_cartesian_2d(x, y)
        .map_err(msg)?;
    let mut mesh = c.configure_mesh();
    mesh.y_desc(y_desc)
        .label_style((FONT, 22))
        .axis_desc_style((FONT, 26))
        .light_line_style(WHITE);
    if let Some(d) = x_desc {
        mesh.x_desc(d);
    }
    mesh.draw().map_err(msg)?;
    Ok(c)
}

/// The series legend, boxed, at `pos`.
fn legend<'a, DB: DrawingBackend + 'a>(
    c: &mut Chart<'a, DB>,
    pos: SeriesLabelPosition,
) -> Result<(), String> {
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 20))
        .position(pos)
        .draw()
        .map_err(msg)
}

/// Fig. 5 style: chord angle θ (top) and the restoring torques (bottom) against time.
#[derive(Clone, Debug, Default)]
pub struct Waveform {
    /// Title (actuator, engine, flow).
    pub title: String,
    /// Time (s).
    pub t: Vec<f64>,
    /// Chord angle (deg).
    pub theta_deg: Vec<f64>,
    /// Spring torque −k·θ (mN·m).
    pub spring: Vec<f64>,
    /// Jet torque s·F·l (mN·m).
    pub jet: Vec<f64>,
}

impl Figure for Waveform {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let area = area.titled(&self.title, (FONT, 28)).map_err(msg)?;
        let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 / 2);
        let tr = padded(
            self.t.first().copied().unwrap_or(0.0),
            self.t.last().copied().unwrap_or(1.0),
        );
        let th = self.theta_deg.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let mut c1 = panel(&top, tr.clone(), -1.1 * th..1.1 * th, None, "θ (deg)")?;
        c1.draw_series(LineSeries::new(
            self.t.iter().copied().zip(self.theta_deg.iter().copied()),
            PALETTE[0].stroke_width(2),
        ))
        .map_err(msg)?;

        let total: Vec<f64> = self
            .spring
            .iter()
            .zip(&self.jet)
            .map(|(a, b)| a + b)
            .collect();
        let tq = self
            .spring
            .iter()
            .chain(&self.jet)
            .chain(&total)
            .fold(1e-9f64, |m, v| m.max(v.abs()));
        let mut c2 = panel(
            &bottom,
            tr,
            -1.15 * tq..1.7 * tq,
            Some("Time (s)"),
            "Torque (mN·m)",
        )?;
        for (name, ys, c) in [
            ("spring −kθ", &self.spring, PALETTE[1]),
            ("jet s·F·l", &self.jet, PALETTE[2]),
            ("total", &total, PALETTE[6]),
        ] {
            c2.draw_series(LineSeries::new(
                self.t.iter().copied().zip(ys.iter().copied()),
                c.stroke_width(2),
            ))
            .map_err(msg)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(3)));
        }
        legend(&mut c2, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}

/// Fig. 2 style: jet torque against θ over the steady oscillation, with the spring line and ±Ψ.
#[derive(Clone, Debug, Default)]
pub struct HysteresisLoop {
    /// Title.
    pub title: String,
    /// Chord angle (deg).
    pub theta_deg: Vec<f64>,
    /// Jet torque s·F·l (mN·m).
    pub jet: Vec<f64>,
    /// Stiffness k (mN·m/deg), for the spring line −k·θ.
    pub k_per_deg: f64,
    /// Ψ (deg).
    pub psi_deg: f64,
}

impl Figure for HysteresisLoop {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let area = area.titled(&self.title, (FONT, 28)).map_err(msg)?;
        let th = self
            .theta_deg
            .iter()
            .fold(self.psi_deg.max(1.0), |m, v| m.max(v.abs()))
            * 1.1;
        let tq = self
            .jet
            .iter()
            .fold((self.k_per_deg * th).abs().max(1e-9), |m, v| m.max(v.abs()))
            * 1.1;
        let mut c = ChartBuilder::on(&area)
            .margin(20)
            .x_label_area_size(70)
            .y_label_area_size(90)
            .build_cartesian_2d(-th..th, -tq..tq)
            .map_err(msg)?;
        c.configure_mesh()
            .x_desc("θ (deg)")
            .y_desc("Torque (mN·m)")
            .label_style((FONT, 24))
            .axis_desc_style((FONT, 28))
            .light_line_style(WHITE)
            .draw()
            .map_err(msg)?;
        let spring = PALETTE[1];
        c.draw_series(LineSeries::new(
            [(-th, self.k_per_deg * th), (th, -self.k_per_deg * th)],
            spring.stroke_width(2),
        ))
        .map_err(msg)?
        .label("spring −kθ")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], spring.stroke_width(3)));
        let jet = PALETTE[0];
        c.draw_series(LineSeries::new(
            self.theta_deg.iter().copied().zip(self.jet.iter().copied()),
            jet.stroke_width(3),
        ))
        .map_err(msg)?
        .label("jet s·F·l (traced)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], jet.stroke_width(3)));
        let grey = RGBColor(120, 120, 120);
        for p in [-self.psi_deg, self.psi_deg] {
            c.draw_series(DashedLineSeries::new(
                [(p, -tq), (p, tq)],
                10,
                8,
                grey.stroke_width(2),
            ))
            .map_err(msg)?;
        }
        c.draw_series(std::iter::once(Text::new(
            format!("±Ψ = ±{:.1}°", self.psi_deg),
            (self.psi_deg, 0.9 * tq),
            (FONT, 22),
        )))
        .map_err(msg)?;
        legend(&mut c, SeriesLabelPosition::LowerLeft)?;
        Ok(())
    }
}

/// Fig. 10 style: θ(t) with its upward zero crossings marked (top) and 1/T per cycle (bottom).
#[derive(Clone, Debug, Default)]
pub struct ZeroCrossingsPlot {
    /// Title.
    pub title: String,
    /// Time (s).
    pub t: Vec<f64>,
    /// Chord angle (deg).
    pub theta_deg: Vec<f64>,
    /// Upward zero crossings (s).
    pub ups: Vec<f64>,
    /// Steady frequency (Hz) reported by the analysis, drawn as a line.
    pub frequency_hz: Option<f64>,
}

impl Figure for ZeroCrossingsPlot {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(msg)?;
        let area = area.titled(&self.title, (FONT, 28)).map_err(msg)?;
        let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 * 55 / 100);
        let tr = padded(
            self.t.first().copied().unwrap_or(0.0),
            self.t.last().copied().unwrap_or(1.0),
        );
        let th = self.theta_deg.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let mut c1 = panel(&top, tr.clone(), -1.15 * th..1.6 * th, None, "θ (deg)")?;
        c1.draw_series(LineSeries::new(
            self.t.iter().copied().zip(self.theta_deg.iter().copied()),
            PALETTE[0].stroke_width(2),
        ))
        .map_err(msg)?;
        let mark = PALETTE[1];
        c1.draw_series(
            self.ups
                .iter()
                .map(|&t| Circle::new((t, 0.0), 6, mark.filled())),
        )
        .map_err(msg)?
        .label("upward zero crossing")
        .legend(move |(x, y)| Circle::new((x + 15, y), 6, mark.filled()));
        legend(&mut c1, SeriesLabelPosition::UpperRight)?;

        let per_cycle: Vec<(f64, f64)> = self
            .ups
            .windows(2)
            .map(|w| (0.5 * (w[0] + w[1]), 1.0 / (w[1] - w[0])))
            .collect();
        let fmax = per_cycle
            .iter()
            .map(|p| p.1)
            .chain(self.frequency_hz)
            .fold(1.0f64, f64::max)
            * 1.2;
        let mut c2 = panel(&bottom, tr.clone(), 0.0..fmax, Some("Time (s)"), "1/T (Hz)")?;
        let dots = PALETTE[2];
        c2.draw_series(per_cycle.iter().map(|&p| Circle::new(p, 6, dots.filled())))
            .map_err(msg)?
            .label("1/T per cycle")
            .legend(move |(x, y)| Circle::new((x + 15, y), 6, dots.filled()));
        if let Some(f) = self.frequency_hz {
            let c = PALETTE[6];
            c2.draw_series(DashedLineSeries::new(
                [(tr.start, f), (tr.end, f)],
                10,
                8,
                c.stroke_width(2),
            ))
            .map_err(msg)?
            .label(format!("steady frequency {f:.3} Hz"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 30, y)], c.stroke_width(2)));
        }
        legend(&mut c2, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}
