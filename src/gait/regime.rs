//! What a run's legs and body are doing, as one word: the [`Regime`], classified from plain
//! per-leg and per-body numbers over the analysis window.
//!
//! The rules, checked in this order:
//! 1. **lifted**: the body is off the ground for at least [`LIFTED_AIRBORNE`] of the window:
//!    the jets' net thrust carries it.
//! 2. **hopping**: the body is off the ground for at least [`HOP_AIRBORNE`] of the window, in
//!    airborne spells (longer than the stance debounce) that recur at least once every
//!    [`HOP_CYCLES`] leg cycles.
//! 3. **parked**: fewer than half of the legs still switch (two jet switches, a full cycle, in
//!    the last second).
//! 4. Of the legs that switch, the median merged stance duty factor decides: below
//!    [`TOUCH_DUTY`] **vibrating** (no tip contact), above 1 − [`TOUCH_DUTY`] **dragging** (the
//!    tips never leave the ground), otherwise **stepping** (stance and swing phases).
//!
//! 5. **jet-driven** replaces **parked** when the body nonetheless moves at
//!    [`JET_DRIVEN_SPEED_MM_S`] or more: the jets stopped switching (Ψ out of their reach), but
//!    each still blows to one side, and their steady thrust pushes the body along, sliding and
//!    accelerating, with no gait ([`with_motion`]).
//!
//! `dragging` is not among the five words; it is the sixth case the rules have to put
//! somewhere (legs that switch with their tips sliding on the ground all the time), and calling
//! it stepping or vibrating would be wrong.

/// Airborne fraction of the window from which the body counts as lifted.
pub const LIFTED_AIRBORNE: f64 = 0.5;
/// Airborne fraction of the window from which recurring airborne spells count as hops.
pub const HOP_AIRBORNE: f64 = 0.05;
/// Hops must recur at least once every this many leg cycles.
pub const HOP_CYCLES: f64 = 2.0;
/// Median duty factor below which switching legs only vibrate (and above one minus which they
/// drag).
pub const TOUCH_DUTY: f64 = 0.05;

/// Mean speed (mm/s) from which a body whose legs stopped switching counts as jet-driven, not
/// parked: a hundredth of the slowest bundled gait's (walker60, about 22 mm/s) would be 0.2;
/// 5 mm/s keeps contact creep and settling out.
pub const JET_DRIVEN_SPEED_MM_S: f64 = 5.0;

/// A run's regime.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Regime {
    /// Most legs stopped switching.
    Parked,
    /// Switching, with no tip contact.
    Vibrating,
    /// Switching, with stance and swing phases.
    Stepping,
    /// Switching with the tips on the ground all the time.
    Dragging,
    /// The whole body is airborne for part of each cycle.
    Hopping,
    /// The jets carry the body off the ground.
    Lifted,
    /// The jets stopped switching, and their steady thrust pushes the body along (no gait).
    #[serde(rename = "jet-driven")]
    JetDriven,
}

impl Regime {
    /// All regimes, in the order of the gait map's legend.
    pub const ALL: [Regime; 7] = [
        Regime::Parked,
        Regime::Vibrating,
        Regime::Stepping,
        Regime::Dragging,
        Regime::Hopping,
        Regime::Lifted,
        Regime::JetDriven,
    ];

    /// The word written in CSV and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Parked => "parked",
            Self::Vibrating => "vibrating",
            Self::Stepping => "stepping",
            Self::Dragging => "dragging",
            Self::Hopping => "hopping",
            Self::Lifted => "lifted",
            Self::JetDriven => "jet-driven",
        }
    }
}

/// One leg over the analysis window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegState {
    /// Its jet still switches (a full cycle in the last second).
    pub switching: bool,
    /// Merged stance duty factor, 0…1.
    pub duty_factor: f64,
}

/// The body the legs carry, over the analysis window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyAir {
    /// Fraction of the window in which neither the body nor any of its legs touched the ground.
    pub airborne_fraction: f64,
    /// Airborne spells (longer than the stance debounce) in the window.
    pub airborne_spells: usize,
    /// Leg cycles in the window (window length × the legs' median switching frequency).
    pub cycles: f64,
}

/// The regime of a run whose legs are `legs`, carried by `body` (`None`: actuators on fixed
/// bases, or no ground).
pub fn classify(legs: &[LegState], body: Option<BodyAir>) -> Regime {
    if let Some(b) = body {
        if b.airborne_fraction >= LIFTED_AIRBORNE {
            return Regime::Lifted;
        }
        if b.airborne_fraction >= HOP_AIRBORNE
            && b.cycles > 0.0
            && b.airborne_spells as f64 * HOP_CYCLES >= b.cycles
        {
            return Regime::Hopping;
        }
    }
    let mut duty: Vec<f64> = legs
        .iter()
        .filter(|l| l.switching)
        .map(|l| l.duty_factor)
        .collect();
    if legs.is_empty() || 2 * duty.len() < legs.len() {
        return Regime::Parked;
    }
    duty.sort_by(f64::total_cmp);
    let median = super::median(&duty);
    if median < TOUCH_DUTY {
        Regime::Vibrating
    } else if median > 1.0 - TOUCH_DUTY {
        Regime::Dragging
    } else {
        Regime::Stepping
    }
}

/// `regime` read with the body's mean speed (mm/s) over the window: [`Regime::Parked`] becomes
/// [`Regime::JetDriven`] when the body moves at [`JET_DRIVEN_SPEED_MM_S`] or more.
pub fn with_motion(regime: Regime, mean_speed_mm_s: Option<f64>) -> Regime {
    match (regime, mean_speed_mm_s) {
        (Regime::Parked, Some(v)) if v.abs() >= JET_DRIVEN_SPEED_MM_S => Regime::JetDriven,
        _ => regime,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn legs(duty: &[f64], parked: usize) -> Vec<LegState> {
        let switching = duty.iter().map(|&duty_factor| LegState {
            switching: true,
            duty_factor,
        });
        let stopped = (0..parked).map(|_| LegState {
            switching: false,
            duty_factor: 0.5,
        });
        switching.chain(stopped).collect()
    }

    fn air(airborne_fraction: f64, airborne_spells: usize, cycles: f64) -> Option<BodyAir> {
        Some(BodyAir {
            airborne_fraction,
            airborne_spells,
            cycles,
        })
    }

    #[test]
    fn the_body_decides_first_lifted_then_hopping() {
        let stepping = legs(&[0.5, 0.5], 0);
        assert_eq!(classify(&stepping, air(0.5, 0, 10.0)), Regime::Lifted);
        // Three spells in six cycles: one every two cycles, just often enough.
        assert_eq!(classify(&stepping, air(0.1, 3, 6.0)), Regime::Hopping);
        assert_eq!(classify(&stepping, air(0.1, 2, 6.0)), Regime::Stepping);
        // Recurring spells but too little time in the air, or no cycles to count against.
        assert_eq!(classify(&stepping, air(0.04, 10, 10.0)), Regime::Stepping);
        assert_eq!(classify(&stepping, air(0.1, 0, 0.0)), Regime::Stepping);
        assert_eq!(classify(&stepping, None), Regime::Stepping);
    }

    #[test]
    fn half_the_legs_switching_is_enough_not_to_park() {
        assert_eq!(classify(&legs(&[0.5; 3], 3), None), Regime::Stepping);
        assert_eq!(classify(&legs(&[0.5; 2], 3), None), Regime::Parked);
        assert_eq!(classify(&[], None), Regime::Parked);
    }

    #[test]
    fn the_median_duty_factor_names_the_rest() {
        // Odd counts take the middle value, even counts the mean of the two middle ones.
        for (duty, regime) in [
            (&[0.0, 0.09][..], Regime::Vibrating),
            (&[0.0, 0.2], Regime::Stepping),
            (&[0.0, 0.06, 0.06], Regime::Stepping),
            (&[0.0, 0.0, 0.09, 0.5], Regime::Vibrating),
            (&[0.0, 0.0, 0.06, 0.06, 0.06], Regime::Stepping),
            (&[0.96, 0.97, 1.0], Regime::Dragging),
            (&[0.9, 0.96, 1.0], Regime::Dragging),
            (&[0.9, 0.94, 1.0], Regime::Stepping),
            // The bounds themselves step.
            (&[TOUCH_DUTY], Regime::Stepping),
            (&[1.0 - TOUCH_DUTY], Regime::Stepping),
        ] {
            assert_eq!(classify(&legs(duty, 0), None), regime, "{duty:?}");
        }
    }

    #[test]
    fn stopped_jets_with_a_moving_body_are_jet_driven_not_parked() {
        assert_eq!(with_motion(Regime::Parked, Some(483.0)), Regime::JetDriven);
        assert_eq!(with_motion(Regime::Parked, Some(-6.0)), Regime::JetDriven);
        assert_eq!(with_motion(Regime::Parked, Some(1.0)), Regime::Parked);
        assert_eq!(with_motion(Regime::Parked, None), Regime::Parked);
        assert_eq!(with_motion(Regime::Stepping, Some(483.0)), Regime::Stepping);
        assert_eq!(Regime::JetDriven.name(), "jet-driven");
        assert_eq!(
            serde_json::to_string(&Regime::JetDriven).unwrap(),
            "\"jet-driven\""
        );
    }
}
