//! Stance bouts: the intervals a tip spends on the ground, with contact chatter merged, and the
//! per-leg gait numbers read from them (duty factor, stride frequency, footfall phase).
//!
//! A tip that is pressed on the ground does not report a contact every step: Rapier's contact
//! impulse drops to zero for a step or two while the tip bounces at the 0.1 restitution or
//! slides over the solver's slop. Gaps shorter than [`STANCE_GAP_S`] are that chatter and are
//! merged into the stance around them; a real swing phase of a leg stepping at 5–10 Hz lasts
//! tens of milliseconds.

/// Contact gaps shorter than this (s) are chatter inside one stance: 10 ms, a tenth of the
/// shortest swing phase of a leg stepping at 10 Hz with a duty factor of 0.8 (20 ms), and
/// twenty 0.5 ms steps.
pub const STANCE_GAP_S: f64 = 0.010;

/// The intervals `(t0, t1)` (s) in which `flag` holds, inside `window`, with gaps shorter than
/// `gap` (s) merged. A sample at `t[k]` counts for `[t[k], t[k+1])`, so an interval ends at the
/// first sample where the flag is off; an interval still open at the window's end is closed
/// there.
pub fn bouts(t: &[f64], flag: &[bool], window: (f64, f64), gap: f64) -> Vec<(f64, f64)> {
    let n = t.len().min(flag.len());
    let mut raw: Vec<(f64, f64)> = Vec::new();
    let mut start = None;
    for k in 0..n {
        let tk = t[k];
        if tk < window.0 || tk > window.1 {
            continue;
        }
        match (flag[k], start) {
            (true, None) => start = Some(tk),
            (false, Some(s)) => {
                raw.push((s, tk));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        raw.push((s, window.1.min(t[n - 1])));
    }
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(raw.len());
    for b in raw {
        match out.last_mut() {
            Some(last) if b.0 - last.1 < gap => last.1 = b.1,
            _ => out.push(b),
        }
    }
    out
}

/// The gaps between `bouts` inside `window` (s), longer than `min` (s): e.g. the airborne
/// spells between the intervals a body touches the ground.
pub fn gaps(bouts: &[(f64, f64)], window: (f64, f64), min: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut from = window.0;
    for &(a, b) in bouts {
        if a - from >= min {
            out.push((from, a));
        }
        from = from.max(b);
    }
    if window.1 - from >= min {
        out.push((from, window.1));
    }
    out
}

/// Total length of `bouts` over the window's length (0 for an empty window).
pub fn fraction(bouts: &[(f64, f64)], window: (f64, f64)) -> f64 {
    let span = window.1 - window.0;
    if span <= 0.0 {
        return 0.0;
    }
    // `+ 0.0`: an empty sum is −0.0 in Rust, which would print as "-0.0".
    (bouts.iter().map(|(a, b)| b - a).sum::<f64>() + 0.0) / span
}

/// A leg's gait over an analysis window, from its merged stance bouts.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LegGait {
    /// Fraction of the window in stance (merged bouts), 0…1.
    pub duty_factor: f64,
    /// Stance bouts that began inside the window (footfalls).
    pub footfalls: usize,
    /// Footfalls per second: (n − 1) over the time from the first to the last (Hz); `None`
    /// with fewer than two.
    pub stride_frequency_hz: Option<f64>,
    /// Footfall phase to leg 0's footfalls (degrees, positive lags), from
    /// [`super::phase`]; `None` when either leg has too few footfalls.
    pub footfall_phase_deg: Option<f64>,
    /// Coherence of that phase, 0…1 (1: locked).
    pub footfall_coherence: Option<f64>,
}

/// Times (s) at which the bouts began, leaving out one already running at the window's start.
pub fn footfalls(bouts: &[(f64, f64)], window: (f64, f64)) -> Vec<f64> {
    bouts
        .iter()
        .map(|b| b.0)
        .filter(|&a| a > window.0)
        .collect()
}

/// The gait of a leg with stance `bouts` in `window`, its footfall phase taken against the
/// reference leg's footfalls `reference`.
pub fn leg_gait(bouts: &[(f64, f64)], window: (f64, f64), reference: &[f64]) -> LegGait {
    let ff = footfalls(bouts, window);
    let stride = (ff.len() >= 2).then(|| (ff.len() - 1) as f64 / (ff[ff.len() - 1] - ff[0]));
    let p = super::phase(reference, &ff);
    LegGait {
        duty_factor: fraction(bouts, window),
        footfalls: ff.len(),
        stride_frequency_hz: stride,
        footfall_phase_deg: p.map(|p| p.phase_deg),
        footfall_coherence: p.map(|p| p.coherence),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(pattern: &str, dt: f64) -> (Vec<f64>, Vec<bool>) {
        let c: Vec<bool> = pattern.chars().map(|ch| ch == '#').collect();
        let t = (0..c.len()).map(|k| k as f64 * dt).collect();
        (t, c)
    }

    #[test]
    fn a_sample_at_the_windows_end_counts_and_later_ones_do_not() {
        let t = [0.0, 1.0, 2.0, 3.0];
        // On from t = 2, the window's end: a bout of no length there, nothing after.
        assert_eq!(
            bouts(&t, &[false, false, true, true], (0.0, 2.0), 0.0),
            vec![(2.0, 2.0)]
        );
        // A bout still open at a sample past the window is closed at the window's end.
        assert_eq!(
            bouts(&t, &[false, true, true, true], (0.0, 2.5), 0.0),
            vec![(1.0, 2.5)]
        );
        assert_eq!(
            bouts(&t, &[true, true, false, true], (1.0, 3.0), 0.0),
            vec![(1.0, 2.0), (3.0, 3.0)]
        );
    }

    #[test]
    fn a_gap_of_exactly_the_limit_is_kept() {
        let t = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(
            bouts(&t, &[true, false, true, false], (0.0, 3.0), 1.0),
            vec![(0.0, 1.0), (2.0, 3.0)]
        );
        assert_eq!(
            bouts(&t, &[true, false, true, false], (0.0, 3.0), 1.5),
            vec![(0.0, 3.0)]
        );
    }

    #[test]
    fn a_bout_from_the_windows_start_is_no_footfall() {
        // It may have begun before the window: only bouts that begin inside it are footfalls.
        assert_eq!(footfalls(&[(1.0, 1.5), (2.0, 2.5)], (1.0, 3.0)), vec![2.0]);
        assert_eq!(
            footfalls(&[(1.01, 1.5), (2.0, 2.5)], (1.0, 3.0)),
            vec![1.01, 2.0]
        );
    }

    #[test]
    fn no_stance_is_a_duty_factor_of_plus_zero() {
        // Written to CSV and JSON: "0", never "-0".
        let f = fraction(&[], (0.0, 2.0));
        assert!(f == 0.0 && f.is_sign_positive(), "{f}");
        assert_eq!(fraction(&[(0.5, 1.0), (1.5, 2.0)], (0.0, 2.0)), 0.5);
        assert_eq!(fraction(&[(0.5, 1.0)], (1.0, 1.0)), 0.0);
    }

    #[test]
    fn gaps_lie_between_bouts_from_the_windows_start() {
        // Before, between and after the bouts, each at least `min` long (0.5 s exactly
        // counts); with 0.9 s only the 2 s and 1 s spells remain.
        let b = [(2.5, 3.0), (5.0, 5.2), (6.0, 8.0)];
        assert_eq!(
            gaps(&b, (2.0, 9.0), 0.5),
            vec![(2.0, 2.5), (3.0, 5.0), (5.2, 6.0), (8.0, 9.0)]
        );
        assert_eq!(gaps(&b, (2.0, 9.0), 0.9), vec![(3.0, 5.0), (8.0, 9.0)]);
    }

    #[test]
    fn chatter_is_merged_and_real_gaps_are_kept() {
        // 1 ms samples: a 2 ms gap (chatter) inside a stance, then a 20 ms swing.
        let p = format!(
            "{}..{}{}{}",
            "#".repeat(10),
            "#".repeat(10),
            ".".repeat(20),
            "#".repeat(8)
        );
        let (t, c) = series(&p, 1e-3);
        let w = (0.0, t[t.len() - 1]);
        let b = bouts(&t, &c, w, STANCE_GAP_S);
        assert_eq!(b.len(), 2, "{b:?}");
        assert!(
            (b[0].0 - 0.0).abs() < 1e-12 && (b[0].1 - 0.022).abs() < 1e-12,
            "{b:?}"
        );
        assert!((b[1].0 - 0.042).abs() < 1e-12, "{b:?}");
        // Unmerged there are three.
        assert_eq!(bouts(&t, &c, w, 0.0).len(), 3);
        let g = gaps(&b, w, 0.005);
        assert_eq!(g.len(), 1);
        assert!((g[0].0 - 0.022).abs() < 1e-12 && (g[0].1 - 0.042).abs() < 1e-12);
    }

    #[test]
    fn a_regular_gait_has_its_duty_frequency_and_phase() {
        // 10 Hz stepping, stance 40 ms of each 100 ms, leg 1 a quarter period behind leg 0.
        let dt = 1e-3;
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * dt).collect();
        let leg = |lag: f64| -> Vec<bool> {
            t.iter()
                .map(|&s| ((s - lag).rem_euclid(0.1)) < 0.04)
                .collect()
        };
        let w = (0.5, 1.95);
        let b0 = bouts(&t, &leg(0.0), w, STANCE_GAP_S);
        let b1 = bouts(&t, &leg(0.025), w, STANCE_GAP_S);
        let r = footfalls(&b0, w);
        let g0 = leg_gait(&b0, w, &r);
        let g1 = leg_gait(&b1, w, &r);
        assert!((g0.duty_factor - 0.4).abs() < 0.02, "{g0:?}");
        // Onsets fall on the 1 ms sample grid (rounding can move one by a sample): over the
        // ~1.4 s of footfalls that is at most 10 Hz · 1 ms / 1.4 s = 0.007 Hz.
        assert!(
            (g0.stride_frequency_hz.unwrap() - 10.0).abs() < 0.01,
            "{g0:?}"
        );
        assert!(g0.footfall_phase_deg.unwrap().abs() < 1.0, "{g0:?}");
        assert!(
            (g1.footfall_phase_deg.unwrap() - 90.0).abs() < 1.0,
            "{g1:?}"
        );
        assert!(g1.footfall_coherence.unwrap() > 0.99);
    }
}
