//! One robot's gait from its series: per leg the merged stance bouts and the numbers read from
//! them, whether its jet still switches, and for the robot the airborne spells and the
//! [`Regime`]. Plain series in, plain numbers out.

use super::regime::{BodyAir, LegState, Regime, classify};
use super::stance::{LegGait, STANCE_GAP_S, bouts, footfalls, fraction, gaps, leg_gait};

/// A leg's series, one sample per time step.
#[derive(Clone, Copy, Debug)]
pub struct LegSeries<'a> {
    /// Jet side s = ±1.
    pub side: &'a [i8],
    /// The tip pressed on something.
    pub contact: &'a [bool],
}

/// What [`summarise`] reads.
#[derive(Clone, Debug)]
pub struct GaitInput<'a> {
    /// Sample times (s), increasing.
    pub t: &'a [f64],
    /// The legs, leg 0 (the phase reference) first.
    pub legs: Vec<LegSeries<'a>>,
    /// Whether the body or any of its legs touched the ground, per sample; `None` without a
    /// free body on a ground.
    pub grounded: Option<&'a [bool]>,
    /// The analysis window (s).
    pub window: (f64, f64),
}

/// One leg's gait and switching.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LegSummary {
    /// Stance numbers.
    #[serde(flatten)]
    pub gait: LegGait,
    /// Its jet switched at least twice (a full cycle) in the last second.
    pub switching: bool,
    /// Half the jet switches per second in the window (Hz): the oscillation's frequency.
    pub switch_frequency_hz: f64,
    /// Merged stance bouts inside the window `(t0, t1)` (s).
    #[serde(skip)]
    pub bouts: Vec<(f64, f64)>,
}

/// A robot's gait over the window.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSummary {
    /// Per leg, in input order.
    pub legs: Vec<LegSummary>,
    /// Fraction of the window the robot was off the ground (`None` without a body).
    pub airborne_fraction: Option<f64>,
    /// Airborne spells longer than the stance debounce.
    pub airborne_spells: usize,
    /// The regime.
    pub regime: Regime,
}

/// Jet switches of `side` at samples with `t` in `(from, to]`.
fn switches(t: &[f64], side: &[i8], from: f64, to: f64) -> usize {
    t.windows(2)
        .zip(side.windows(2))
        .filter(|(tw, sw)| tw[1] > from && tw[1] <= to && sw[0] != sw[1])
        .count()
}

/// The gait of the robot described by `input`.
pub fn summarise(input: &GaitInput) -> GaitSummary {
    let w = input.window;
    let t = input.t;
    let end = t.last().copied().unwrap_or(0.0);
    let all_bouts: Vec<Vec<(f64, f64)>> = input
        .legs
        .iter()
        .map(|l| bouts(t, l.contact, w, STANCE_GAP_S))
        .collect();
    let reference = all_bouts
        .first()
        .map(|b| footfalls(b, w))
        .unwrap_or_default();
    let span = (w.1 - w.0).max(0.0);
    let legs: Vec<LegSummary> = input
        .legs
        .iter()
        .zip(all_bouts)
        .map(|(l, b)| LegSummary {
            gait: leg_gait(&b, w, &reference),
            switching: switches(t, l.side, end - 1.0, end) >= 2,
            switch_frequency_hz: if span > 0.0 {
                0.5 * switches(t, l.side, w.0, w.1) as f64 / span
            } else {
                0.0
            },
            bouts: b,
        })
        .collect();
    let (airborne_fraction, spells) = match input.grounded {
        Some(g) => {
            let on = bouts(t, g, w, STANCE_GAP_S);
            let off = gaps(&on, w, STANCE_GAP_S);
            (Some(fraction(&off, w)), off.len())
        }
        None => (None, 0),
    };
    let mut f: Vec<f64> = legs
        .iter()
        .filter(|l| l.switching)
        .map(|l| l.switch_frequency_hz)
        .collect();
    f.sort_by(f64::total_cmp);
    let median_f = f.get(f.len() / 2).copied().unwrap_or(0.0);
    let regime = classify(
        &legs
            .iter()
            .map(|l| LegState {
                switching: l.switching,
                duty_factor: l.gait.duty_factor,
            })
            .collect::<Vec<_>>(),
        airborne_fraction.map(|a| BodyAir {
            airborne_fraction: a,
            airborne_spells: spells,
            cycles: median_f * span,
        }),
    );
    GaitSummary {
        legs,
        airborne_fraction,
        airborne_spells: spells,
        regime,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switch_frequency_counts_the_switches_inside_the_window() {
        // 3 s at 1 ms; the jet switches every 0.1 s (a 5 Hz oscillation), the first time
        // exactly at t = 0.1 s, so one switch falls exactly on the window's start (t = 1 s:
        // left out, the window is (t0, t1]) and one on its end (t = 3 s: counted).
        let t: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-3).collect();
        let side: Vec<i8> = (0..=3000)
            .map(|k| if (k / 100) % 2 == 0 { 1 } else { -1 })
            .collect();
        let contact = vec![false; t.len()];
        let input = GaitInput {
            t: &t,
            legs: vec![LegSeries {
                side: &side,
                contact: &contact,
            }],
            grounded: None,
            window: (1.0, 3.0),
        };
        let s = summarise(&input);
        // 20 switches in (1, 3]: 0.5 × 20 / 2 s.
        assert_eq!(s.legs[0].switch_frequency_hz, 5.0);
        assert!(s.legs[0].switching);
        assert_eq!(s.regime, Regime::Vibrating);
        assert_eq!(switches(&t, &side, 1.0, 3.0), 20);
        assert_eq!(switches(&t, &side, 0.95, 3.0), 21);
        // A window of no length has no frequency.
        let s = summarise(&GaitInput {
            window: (2.0, 2.0),
            ..input
        });
        assert_eq!(s.legs[0].switch_frequency_hz, 0.0);
    }

    #[test]
    fn hops_are_counted_against_the_median_legs_cycles() {
        // Legs at 2 and 5 Hz: the median of two is the upper one, so the 2 s window holds 10
        // cycles. Four 50 ms airborne spells (10% of the window) are one every 2.5 cycles:
        // not often enough to hop. Counted against 2 Hz (4 cycles) they would be.
        let t: Vec<f64> = (0..=3000).map(|k| k as f64 * 1e-3).collect();
        let every = |period_ms: usize| -> Vec<i8> {
            (0..=3000)
                .map(|k| {
                    if (k / period_ms).is_multiple_of(2) {
                        1
                    } else {
                        -1
                    }
                })
                .collect()
        };
        let (slow, fast) = (every(250), every(100));
        let contact = vec![false; t.len()];
        let grounded: Vec<bool> = (0..=3000)
            .map(|k| {
                ![1200, 1600, 2000, 2400]
                    .iter()
                    .any(|&s| (s..s + 50).contains(&k))
            })
            .collect();
        let input = GaitInput {
            t: &t,
            legs: vec![
                LegSeries {
                    side: &slow,
                    contact: &contact,
                },
                LegSeries {
                    side: &fast,
                    contact: &contact,
                },
            ],
            grounded: Some(&grounded),
            window: (1.0, 3.0),
        };
        let s = summarise(&input);
        assert_eq!(s.airborne_spells, 4);
        assert!((s.airborne_fraction.unwrap() - 0.1).abs() < 1e-9, "{s:?}");
        assert_eq!(s.regime, Regime::Vibrating, "{s:?}");
    }
}
