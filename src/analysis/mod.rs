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
    /// Whether the oscillation is still there at the end (see [`Sustained`]).
    pub sustained: Sustained,
    /// Full cycles the frequency was measured over.
    pub cycles: usize,
}

/// Amplitude (degrees) below which an oscillation counts as gone.
pub const SUSTAIN_AMPLITUDE_DEG: f64 = 1.0;

/// Fraction of the run treated as transient by the analysis: the first half.
pub const TRANSIENT_FRACTION: f64 = 0.5;

/// Full cycles after the transient needed to call an oscillation sustained.
pub const SUSTAIN_MIN_CYCLES: usize = 2;

/// Whether an oscillation is sustained, judged over the tail: the last second of the run, or
/// of the analysis window when that is shorter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sustained {
    /// In the tail, the half peak-to-peak is above [`SUSTAIN_AMPLITUDE_DEG`] and the chord
    /// angle crosses zero, and the window after the transient holds at least
    /// [`SUSTAIN_MIN_CYCLES`] full cycles.
    Yes,
    /// A full second of tail shows the oscillation gone: the half peak-to-peak is at most
    /// [`SUSTAIN_AMPLITUDE_DEG`], or the chord angle no longer crosses zero (a parked bend).
    No,
    /// The run is too short to tell: neither of the above (too few cycles after the transient,
    /// or less than a second of tail).
    Unknown,
}

impl Sustained {
    /// True only for [`Sustained::Yes`].
    pub fn is_yes(self) -> bool {
        self == Sustained::Yes
    }

    /// `yes`, `no` or `unknown`, for tables.
    pub fn word(self) -> &'static str {
        match self {
            Sustained::Yes => "yes",
            Sustained::No => "no",
            Sustained::Unknown => "unknown",
        }
    }
}

/// `true`, `false`, or `null` for unknown (JSON).
impl serde::Serialize for Sustained {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Sustained::Yes => s.serialize_bool(true),
            Sustained::No => s.serialize_bool(false),
            Sustained::Unknown => s.serialize_none(),
        }
    }
}

/// `true`, `false` or `unknown` (CSV).
impl std::fmt::Display for Sustained {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Sustained::Yes => "true",
            Sustained::No => "false",
            Sustained::Unknown => "unknown",
        })
    }
}

/// The features of a chord-angle history the analysis needs: zero crossings, extrema, the ends.
/// The Rapier engine derives them from its samples ([`Events::from_signal`]); the rod engine
/// computes them exactly.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Events {
    /// Upward zero crossings (θ goes from < 0 to ≥ 0), times (s).
    pub up: Vec<f64>,
    /// All zero crossings, times (s).
    pub zeros: Vec<f64>,
    /// Local extrema `(t (s), θ (rad))`, in time order.
    pub extrema: Vec<(f64, f64)>,
    /// Time (s) and θ (rad) at the end of the run.
    pub end: (f64, f64),
}

impl Events {
    /// Empty events of a history starting at θ₀ at t = 0.
    pub fn starting(theta0: f64) -> Self {
        Self {
            end: (0.0, theta0),
            ..Default::default()
        }
    }

    /// Records the end of the history.
    pub fn finish(&mut self, t: f64, theta: f64) {
        self.end = (t, theta);
    }

    /// Events of a sampled signal: crossings linearly interpolated between samples, extrema at
    /// the samples that are local extrema.
    pub fn from_signal(s: Signal) -> Self {
        let n = s.t.len().min(s.y.len());
        let mut ev = Events::starting(s.y.first().copied().unwrap_or(0.0));
        for i in 1..n {
            let (y0, y1) = (s.y[i - 1], s.y[i]);
            let crossing = || s.t[i - 1] + y0 / (y0 - y1) * (s.t[i] - s.t[i - 1]);
            if y0 < 0.0 && y1 >= 0.0 {
                ev.up.push(crossing());
                ev.zeros.push(crossing());
            } else if y0 >= 0.0 && y1 < 0.0 {
                ev.zeros.push(crossing());
            }
            if i + 1 < n {
                let y2 = s.y[i + 1];
                if (y1 > y0 && y1 >= y2) || (y1 < y0 && y1 <= y2) {
                    ev.extrema.push((s.t[i], y1));
                }
            }
        }
        if n > 0 {
            ev.finish(s.t[n - 1], s.y[n - 1]);
        }
        ev
    }
}

/// Half the peak-to-peak of the extrema at t ≥ `from`, and of the end value (rad).
fn half_peak_to_peak(ev: &Events, from: f64) -> f64 {
    let vals = ev
        .extrema
        .iter()
        .filter(|e| e.0 >= from)
        .map(|e| e.1)
        .chain(std::iter::once(ev.end.1));
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    0.5 * (hi - lo)
}

/// Analyses a chord-angle trace, ignoring everything before `transient` (s).
pub fn analyse(s: Signal, transient: f64) -> Oscillation {
    analyse_events(&Events::from_signal(s), transient)
}

/// Analyses events, ignoring everything before `transient` (s): the frequency is the number of
/// full cycles between the first and last upward crossing after it, divided by their time span
/// (the mean of 1/T per cycle, weighted by duration, as in the paper's Fig. 10).
pub fn analyse_events(ev: &Events, transient: f64) -> Oscillation {
    let ups: Vec<f64> = ev.up.iter().copied().filter(|&t| t >= transient).collect();
    let (frequency_hz, cycles) = if ups.len() >= 2 {
        let cycles = ups.len() - 1;
        (Some(cycles as f64 / (ups[ups.len() - 1] - ups[0])), cycles)
    } else {
        (None, 0)
    };
    let amplitude_deg = half_peak_to_peak(ev, transient).to_degrees();
    let last = (ev.end.0 - 1.0).max(transient);
    let alive = half_peak_to_peak(ev, last).to_degrees() > SUSTAIN_AMPLITUDE_DEG
        && ev.zeros.iter().any(|&t| t >= last);
    let sustained = if alive && cycles >= SUSTAIN_MIN_CYCLES {
        Sustained::Yes
    } else if !alive && ev.end.0 - last >= 1.0 {
        Sustained::No
    } else {
        Sustained::Unknown
    };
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
        assert_eq!(o.sustained, Sustained::Yes);
        assert!(o.cycles >= 17);
    }

    #[test]
    fn decayed_to_a_static_bend_is_not_sustained() {
        let (t, y) = sampled(|t| 0.2 + 0.5 * (-t).exp() * (20.0 * t).cos(), 1e-3, 10.0);
        let o = analyse(Signal { t: &t, y: &y }, 5.0);
        assert_eq!(o.sustained, Sustained::No);
        assert!(o.frequency_hz.is_none());
    }

    #[test]
    fn small_oscillation_is_not_sustained() {
        let (t, y) = sampled(|t| 0.01 * (20.0 * t).sin(), 1e-3, 10.0);
        let o = analyse(Signal { t: &t, y: &y }, 5.0);
        assert_eq!(
            o.sustained,
            Sustained::No,
            "0.57° is below the 1° threshold"
        );
        assert!(o.frequency_hz.is_some());
    }

    #[test]
    fn too_short_to_tell_is_unknown() {
        // 2.7 Hz from a 1 rad start, 1 s run: half a second after the transient holds one
        // upward crossing at most.
        let (t, y) = sampled(|t| (std::f64::consts::TAU * 2.7 * t).cos(), 1e-3, 1.0);
        let o = analyse(Signal { t: &t, y: &y }, 0.5);
        assert_eq!(o.sustained, Sustained::Unknown, "{o:?}");
        // The same oscillation over 10 s is sustained, and a decay over 10 s is not.
        let (t, y) = sampled(|t| (std::f64::consts::TAU * 2.7 * t).cos(), 1e-3, 10.0);
        assert_eq!(
            analyse(Signal { t: &t, y: &y }, 5.0).sustained,
            Sustained::Yes
        );
        // A short run whose oscillation has clearly died is still unknown: less than a second
        // of tail to judge by.
        let (t, y) = sampled(|t| 1e-4 * (40.0 * t).sin(), 1e-3, 1.0);
        assert_eq!(
            analyse(Signal { t: &t, y: &y }, 0.5).sustained,
            Sustained::Unknown
        );
        // Two full cycles are enough; one is not.
        let (t, y) = sampled(|t| (std::f64::consts::TAU * 5.0 * t).sin(), 1e-3, 2.0);
        assert_eq!(
            analyse(Signal { t: &t, y: &y }, 1.0).sustained,
            Sustained::Yes
        );
        let (t, y) = sampled(|t| (std::f64::consts::TAU * 1.2 * t).sin(), 1e-3, 4.0);
        assert_eq!(
            analyse(Signal { t: &t, y: &y }, 2.0).sustained,
            Sustained::Unknown
        );
    }

    #[test]
    fn crossings_are_interpolated_between_samples() {
        // θ from −1 to 3 over [0, 1] crosses zero at 0.25; from 2 to −2 over [1, 2] at 1.5.
        let ev = Events::from_signal(Signal {
            t: &[0.0, 1.0, 1.0 + 1e-9, 2.0],
            y: &[-1.0, 3.0, 2.0, -2.0],
        });
        assert_eq!(ev.up, vec![0.25]);
        assert_eq!(ev.zeros.len(), 2);
        assert!((ev.zeros[0] - 0.25).abs() < 1e-12 && (ev.zeros[1] - 1.5).abs() < 1e-8);
        assert_eq!(ev.end, (2.0, -2.0));
        // A sample exactly at zero is one crossing, at that sample.
        let ev = Events::from_signal(Signal {
            t: &[0.0, 1.0, 2.0],
            y: &[-1.0, 0.0, 1.0],
        });
        assert_eq!((ev.up.clone(), ev.zeros.clone()), (vec![1.0], vec![1.0]));
        let ev = Events::from_signal(Signal {
            t: &[0.0, 1.0, 2.0],
            y: &[1.0, 0.0, -1.0],
        });
        assert_eq!((ev.up.len(), ev.zeros.clone()), (0, vec![1.0]));
    }

    #[test]
    fn extrema_are_the_peaks_and_troughs_once_each() {
        // 2 Hz over 2 s, sampled off the peaks: 4 maxima at t = 1/8 + k/2, 4 minima at 3/8 + k/2.
        let (t, y) = sampled(|t| (std::f64::consts::TAU * 2.0 * t).sin(), 0.003, 2.0);
        let ev = Events::from_signal(Signal { t: &t, y: &y });
        assert_eq!(ev.extrema.len(), 8, "{:?}", ev.extrema);
        for (k, &(te, ye)) in ev.extrema.iter().enumerate() {
            let expected = 0.125 + 0.25 * k as f64;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            assert!(
                (te - expected).abs() <= 0.0015 + 1e-12,
                "extremum {k} at {te}"
            );
            assert!((ye - sign).abs() < 1e-3, "extremum {k} = {ye}");
        }
        // A flat top or bottom of two equal samples is one extremum, at its first sample.
        for (y, e) in [
            ([0.0, 1.0, 1.0, 0.0], (1.0, 1.0)),
            ([0.0, -1.0, -1.0, 0.0], (1.0, -1.0)),
        ] {
            let ev = Events::from_signal(Signal {
                t: &[0.0, 1.0, 2.0, 3.0],
                y: &y,
            });
            assert_eq!(ev.extrema, vec![e], "{y:?}");
        }
    }

    #[test]
    fn no_samples_or_one_is_unknown_and_does_not_panic() {
        // An unfinished history ends where it starts, at t = 0.
        assert_eq!(Events::starting(0.3).end, (0.0, 0.3));
        let ev = Events::from_signal(Signal { t: &[], y: &[] });
        assert_eq!(ev, Events::starting(0.0));
        let o = analyse(Signal { t: &[], y: &[] }, 0.0);
        assert_eq!((o.frequency_hz, o.sustained), (None, Sustained::Unknown));
        let ev = Events::from_signal(Signal {
            t: &[0.5],
            y: &[0.3],
        });
        assert_eq!(ev.end, (0.5, 0.3));
        assert!(ev.up.is_empty() && ev.extrema.is_empty());
    }

    #[test]
    fn a_downward_crossing_alone_keeps_a_slow_oscillation_alive() {
        // Period 2 s, 10° amplitude, 9.3 s: the last second [8.3, 9.3] holds the peak at 8.5
        // and the downward crossing at 9, and no upward one (those are at 8 and 10).
        let (t, y) = sampled(
            |t| 10f64.to_radians() * (std::f64::consts::TAU * t / 2.0).sin(),
            1e-3,
            9.3,
        );
        let o = analyse(Signal { t: &t, y: &y }, 0.0);
        assert_eq!(o.sustained, Sustained::Yes, "{o:?}");
        assert!((o.frequency_hz.unwrap() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn a_vibration_about_a_bend_that_no_longer_crosses_zero_is_not_sustained() {
        // Crosses zero once, at 1 s, then vibrates by ±0.1 rad (5.7°) about 0.3 rad: the jet no
        // longer switches sides, so the oscillation it drives is gone.
        let (t, y) = sampled(
            |t| {
                if t < 1.0 {
                    -0.5
                } else {
                    0.3 + 0.1 * (20.0 * t).sin()
                }
            },
            1e-3,
            6.0,
        );
        let o = analyse(Signal { t: &t, y: &y }, 0.0);
        assert_eq!(o.sustained, Sustained::No, "{o:?}");
    }
}
