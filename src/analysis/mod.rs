//! Traces → numbers: the steady operating frequency from zero crossings (the paper's Fig. 10
//! method), the amplitude, and whether the oscillation is sustained. Reads plain arrays only.

/// A sampled signal: times (s, increasing) and values (here the chord angle, rad).
#[derive(Clone, Copy, Debug)]
pub struct Signal<'a> {
    /// Sample times (s), increasing.
    pub t: &'a [f64],
    /// Samples (rad).
    pub y: &'a [f64],
}

/// The oscillation found in one actuator's chord-angle trace.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Oscillation {
    /// Steady frequency (Hz): mean 1/T over the upward zero crossings after the transient;
    /// `None` when fewer than two crossings remain.
    pub frequency_hz: Option<f64>,
    /// Half the peak-to-peak chord angle after the transient (degrees).
    pub amplitude_deg: f64,
    /// The oscillation is still there in the last second: half peak-to-peak above 1° and the
    /// chord angle still crosses zero.
    pub sustained: bool,
    /// Full cycles the frequency was measured over.
    pub cycles: usize,
}

/// Amplitude (degrees) below which an oscillation counts as gone.
pub const SUSTAIN_AMPLITUDE_DEG: f64 = 1.0;

/// Times of upward zero crossings (y goes from < 0 to ≥ 0), linearly interpolated.
pub fn upward_crossings(s: Signal) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..s.y.len().min(s.t.len()) {
        let (y0, y1) = (s.y[i - 1], s.y[i]);
        if y0 < 0.0 && y1 >= 0.0 {
            let f = y0 / (y0 - y1);
            out.push(s.t[i - 1] + f * (s.t[i] - s.t[i - 1]));
        }
    }
    out
}

/// All zero crossings, both directions, linearly interpolated.
pub fn zero_crossings(s: Signal) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..s.y.len().min(s.t.len()) {
        let (y0, y1) = (s.y[i - 1], s.y[i]);
        if (y0 < 0.0 && y1 >= 0.0) || (y0 >= 0.0 && y1 < 0.0) {
            let f = y0 / (y0 - y1);
            out.push(s.t[i - 1] + f * (s.t[i] - s.t[i - 1]));
        }
    }
    out
}

fn half_peak_to_peak(y: &[f64]) -> f64 {
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if y.is_empty() { 0.0 } else { 0.5 * (hi - lo) }
}

/// Analyses a chord-angle trace, ignoring everything before `transient` (s).
pub fn analyse(s: Signal, transient: f64) -> Oscillation {
    let n = s.t.len().min(s.y.len());
    let start = s.t[..n].partition_point(|&t| t < transient);
    let steady = Signal {
        t: &s.t[start..n],
        y: &s.y[start..n],
    };
    let ups = upward_crossings(steady);
    let (frequency_hz, cycles) = if ups.len() >= 2 {
        let cycles = ups.len() - 1;
        (Some(cycles as f64 / (ups[ups.len() - 1] - ups[0])), cycles)
    } else {
        (None, 0)
    };
    let amplitude_deg = half_peak_to_peak(steady.y).to_degrees();
    let t_end = s.t.get(n.wrapping_sub(1)).copied().unwrap_or(0.0);
    let last = s.t[..n].partition_point(|&t| t < t_end - 1.0);
    let tail = Signal {
        t: &s.t[last..n],
        y: &s.y[last..n],
    };
    let sustained = half_peak_to_peak(tail.y).to_degrees() > SUSTAIN_AMPLITUDE_DEG
        && !zero_crossings(tail).is_empty();
    Oscillation {
        frequency_hz,
        amplitude_deg,
        sustained,
        cycles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampled(f: impl Fn(f64) -> f64, dt: f64, dur: f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=(dur / dt) as usize).map(|i| i as f64 * dt).collect();
        let y = t.iter().map(|&t| f(t)).collect();
        (t, y)
    }

    #[test]
    fn sine_frequency_and_amplitude() {
        let (t, y) = sampled(
            |t| 0.3 * (std::f64::consts::TAU * 3.7 * t + 0.4).sin(),
            1e-3,
            10.0,
        );
        let o = analyse(Signal { t: &t, y: &y }, 5.0);
        assert!((o.frequency_hz.unwrap() - 3.7).abs() < 1e-4, "{o:?}");
        assert!((o.amplitude_deg - 0.3f64.to_degrees()).abs() < 0.01);
        assert!(o.sustained);
        assert!(o.cycles >= 17);
    }

    #[test]
    fn decayed_to_a_static_bend_is_not_sustained() {
        let (t, y) = sampled(|t| 0.2 + 0.5 * (-t).exp() * (20.0 * t).cos(), 1e-3, 10.0);
        let o = analyse(Signal { t: &t, y: &y }, 5.0);
        assert!(!o.sustained);
        assert!(o.frequency_hz.is_none());
    }

    #[test]
    fn small_oscillation_is_not_sustained() {
        let (t, y) = sampled(|t| 0.01 * (20.0 * t).sin(), 1e-3, 10.0);
        let o = analyse(Signal { t: &t, y: &y }, 5.0);
        assert!(!o.sustained, "0.57° is below the 1° threshold");
        assert!(o.frequency_hz.is_some());
    }
}
