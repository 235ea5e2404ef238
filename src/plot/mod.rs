//! Figures with plotters, each written as PNG and SVG (atomically): frequency against flow
//! (Fig. 11 style), waveform and torques (Fig. 5), the jet-torque hysteresis loop (Fig. 2), zero
//! crossings with 1/T per cycle (Fig. 10), and a `--vary` sweep's gait map (two fields) or gait
//! curve (one field). Fonts are embedded (DejaVu Sans), so figures look the same on every
//! machine and need no system fonts.
//!
//! Reads plain series only; knows nothing of scenes or engines.

mod beam;
mod convergence;
mod figures;
mod gait;
mod gait_curve;
mod gait_map;
mod run_dir;

pub use beam::{Centrelines, ErrorSeries, ErrorVsSegments};
pub use convergence::{Convergence, ConvergenceSeries};
pub use figures::{FrequencyVsFlow, HysteresisLoop, Series, Waveform, ZeroCrossingsPlot};
pub use gait::{GaitDiagram, Trajectory};
pub use gait_curve::{CurvePoint, GaitCurve};
pub use gait_map::{GaitMap, MapValue};
pub use run_dir::plot_run_dir;

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::output::write_atomic;

/// Figure size (px): about a paper column (3.5 in) at 300 dpi, 3:2.
pub const SIZE: (u32, u32) = (1050, 700);

/// The font family used by every figure.
pub(crate) const FONT: &str = "sans-serif";

static FONTS: Once = Once::new();

fn register_fonts() {
    FONTS.call_once(|| {
        // The embedded font is a valid TTF, so registration cannot fail.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    /// Draws the whole figure on `area`.
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>;
}

/// Maps any plotters error to its message.
pub(crate) fn msg<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Writes `DIR/<stem>.png` and `DIR/<stem>.svg`.
pub fn save(fig: &impl Figure, dir: &Path, stem: &str) -> Result<()> {
    register_fonts();
    let png = dir.join(format!("{stem}.png"));
    let err = |path: &Path, message: String| Error::Encode {
        path: path.to_path_buf(),
        what: "plot",
        message,
    };
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        fig.draw(&area).map_err(|m| err(&png, m))?;
        area.present().map_err(|e| err(&png, msg(e)))?;
    }
    let bytes = crate::output::encode_png(&rgb, SIZE, png::ColorType::Rgb, &png)?;
    write_atomic(&png, &bytes)?;

    let svg_path = dir.join(format!("{stem}.svg"));
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        fig.draw(&area).map_err(|m| err(&svg_path, m))?;
        area.present().map_err(|e| err(&svg_path, msg(e)))?;
    }
    write_atomic(&svg_path, svg.as_bytes())
}

/// Colours for successive series: colour-blind-safe (Okabe–Ito).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// `[lo, hi]` padded by 5% (or ±1 when flat).
pub(crate) fn padded(lo: f64, hi: f64) -> std::ops::Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let span = hi - lo;
    if span <= 1e-12 {
        return (lo - 1.0)..(hi + 1.0);
    }
    (lo - 0.05 * span)..(hi + 0.05 * span)
}
