//! The command-line side of gait previewing: `sweep --vary` and the load-capacity lines of
//! `check`. Prints; the work is in [`crate::sweep::vary`] and [`crate::rig::load`].

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::scene::{Scene, SetField};
use crate::sweep::{FlowRange, Vary};

/// What a `--vary` sweep varies and sets, and its `--spread`.
pub(super) struct VaryArgs<'a> {
    /// The `--vary` fields.
    pub vary: &'a [Vary],
    /// The `--set` overrides.
    pub set: &'a [SetField],
    /// `--spread K` or `--uncertainty`.
    pub bounds: Option<crate::spread::Bounds>,
}

/// `jetflex sweep SCENE --vary …`.
pub(super) fn vary(
    scenes: &[PathBuf],
    flow: Option<FlowRange>,
    args: &VaryArgs,
    jobs: Option<usize>,
    out: &Path,
    shard: Option<crate::sweep::shard::Shard>,
    resume: bool,
) -> anyhow::Result<()> {
    let VaryArgs { vary, set, bounds } = *args;
    let bad = |arg: &'static str, message: &str| -> anyhow::Result<()> {
        Err(Error::BadArgument {
            arg,
            message: message.into(),
        }
        .into())
    };
    if vary.is_empty() {
        return bad(
            "--flow",
            "give --flow LO:HI:STEP, or --vary FIELD=LO:HI:STEP",
        );
    }
    if flow.is_some() {
        return bad(
            "--vary",
            "cannot be combined with --flow: vary the flow as a field, e.g. --vary supply[0].flow_lpm=400:800:100",
        );
    }
    let [scene] = scenes else {
        return bad("--vary", "sweeps one scene: give a single scene file");
    };
    let jobs = crate::sweep::worker_count(jobs, "--jobs")?;
    let bar = super::progress_bar("sweep");
    let started = std::time::Instant::now();
    if let Some(shard) = shard {
        let o = crate::sweep::vary::run_shard(
            scene,
            set,
            vary,
            shard,
            resume,
            jobs,
            bounds,
            out,
            &|done, total| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            },
        )?;
        bar.finish_and_clear();
        super::print_shard(shard, o, started, out);
        return Ok(());
    }
    let rows =
        crate::sweep::vary::run_to_dir(scene, set, vary, jobs, bounds, out, &|done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        })?;
    bar.finish_and_clear();
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for r in &rows {
        match counts.iter_mut().find(|c| c.0 == r.regime()) {
            Some(c) => c.1 += 1,
            None => counts.push((r.regime(), 1)),
        }
    }
    let summary: Vec<String> = counts.iter().map(|(r, n)| format!("{n} {r}")).collect();
    println!(
        "{} cases ({}) in {:.1} s on {jobs} thread(s) → {}{}",
        rows.len(),
        summary.join(", "),
        started.elapsed().as_secs_f64(),
        out.display(),
        if vary.len() <= 2 {
            " (sweep.csv, gait_map.png/.svg)"
        } else {
            " (sweep.csv)"
        }
    );
    Ok(())
}

/// The load-capacity lines of `jetflex check`.
pub(super) fn print_load(s: &Scene) {
    let load = crate::rig::load_capacity(s);
    // With a free wall the thrust is its split's share TF of ρq²/A (TF = 1 for a sealed wall).
    let law = if s.actuators.iter().any(|a| a.params.free_wall.is_some()) {
        "F = TF·ρq²/A, TF the free wall's thrust factor (1 for a sealed wall),"
    } else {
        "F = ρq²/A"
    };
    println!(
        "  load capacity ({law} at each jet's largest flow; margin F·l/(k·Ψ), < 1: switching relies on overshoot):"
    );
    for a in &load.actuators {
        let margin = a
            .switch_margin
            .map_or_else(|| "—".to_string(), |m| format!("{m:.2}"));
        println!(
            "  {:<12} F = {:.3} N at {:.1} L/min, F/leg weight = {:.2}, switch margin = {margin}{}",
            a.name,
            a.thrust_n,
            a.flow_lpm,
            a.thrust_to_leg_weight,
            if a.psi_extrapolated {
                " (Ψ extrapolated beyond its table)"
            } else {
                ""
            }
        );
    }
    for b in &load.bodies {
        println!(
            "  {:<12} robot {:.1} g, weight {:.3} N, total jet thrust {:.3} N ({:.2} × weight)",
            b.name,
            b.robot_mass_kg * 1e3,
            b.weight_n,
            b.total_thrust_n,
            b.thrust_to_weight
        );
        if b.could_lift_off {
            eprintln!(
                "warning: the jets on `{}` together push {:.2} times its weight: once the legs bend far enough to point them up they could lift it off the ground (lower the flow or add mass)",
                b.name, b.thrust_to_weight
            );
        }
    }
}

/// The gait lines of `jetflex run` for a rig: per solid its regime, speed along its forward
/// axis, heading drift and cost of transport, and its legs' duty factors and stride
/// frequencies (the same numbers as `summary.json`'s `rig`).
pub(super) fn gait_report(rig: &crate::rig::RigReport) -> Vec<String> {
    let mut out = Vec::new();
    if rig.solids.is_empty() {
        return out;
    }
    out.push(format!(
        "  gait over t = {:.2}…{:.2} s (regime {}):",
        rig.window_s[0],
        rig.window_s[1],
        rig.regime.name()
    ));
    out.extend(gait_lines(rig).into_iter().map(|l| format!("  {l}")));
    if let Some(sp) = &rig.spread {
        // The members say which: the numerics (--spread) or Table II's uncertainty.
        let what = if sp.members.iter().any(|m| m.starts_with("k ")) {
            "Table II's uncertainty"
        } else {
            "spread"
        };
        out.push(format!(
            "  {what} over {} runs ({}): median [min, max]{}",
            sp.members.len(),
            sp.members.join(", "),
            if sp.regime_agrees {
                String::new()
            } else {
                format!("; the regimes differ: {}", sp.regimes.join(", "))
            }
        ));
        out.extend(spread_lines(sp).into_iter().map(|l| format!("  {l}")));
    }
    out
}

/// `median [min, max]` with `digits` decimals, or a dash.
fn iv(v: Option<[f64; 3]>, digits: usize, signed: bool) -> String {
    match v {
        None => "—".into(),
        Some([m, lo, hi]) if signed => format!("{m:+.digits$} [{lo:+.digits$}, {hi:+.digits$}]"),
        Some([m, lo, hi]) => format!("{m:.digits$} [{lo:.digits$}, {hi:.digits$}]"),
    }
}

/// One line per solid, then one per leg, of a spread.
pub(super) fn spread_lines(sp: &crate::rig::intervals::Spread) -> Vec<String> {
    let mut out = Vec::new();
    for b in &sp.solids {
        out.push(format!(
            "{:<12} {} mm/s ({} BL/s)  heading {}°  CoT {}{}{}",
            b.name,
            iv(b.mean_speed_mm_s, 1, false),
            iv(b.mean_speed_body_lengths_s, 3, false),
            iv(b.heading_drift_deg, 1, true),
            iv(b.cost_of_transport, 0, false),
            b.uphill_speed_mm_s
                .map(|v| format!("  uphill {} mm/s", iv(Some(v), 1, false)))
                .unwrap_or_default(),
            if b.regime_agrees {
                String::new()
            } else {
                "  (regimes differ)".into()
            }
        ));
    }
    for a in &sp.actuators {
        out.push(format!(
            "{:<12} duty {}  stride {} Hz",
            a.name,
            iv(a.duty_factor, 2, false),
            iv(a.stride_frequency_hz, 2, false)
        ));
    }
    out
}

/// An angle in degrees as a person writes it: `10`, `12.5`.
pub(super) fn degrees(v: f64) -> String {
    let r = (v * 10.0).round() / 10.0;
    if r.fract() == 0.0 {
        format!("{r:.0}")
    } else {
        format!("{r:.1}")
    }
}

/// One line per solid: see [`print_gait`].
pub(super) fn gait_lines(rig: &crate::rig::RigReport) -> Vec<String> {
    let or_dash = |v: Option<String>| v.unwrap_or_else(|| "—".into());
    rig.solids
        .iter()
        .map(|b| {
            let mut line = format!(
                "{:<12} {:<9} {:>7} mm/s ({} BL/s)  heading {:>6}°  CoT {}",
                b.name,
                b.regime.map_or(b.kind, |r| r.name()),
                or_dash(b.mean_speed_mm_s.map(|v| format!("{v:.1}"))),
                or_dash(b.mean_speed_body_lengths_s.map(|v| format!("{v:.3}"))),
                or_dash(b.heading_drift_deg.map(|v| format!("{v:+.1}"))),
                or_dash(b.cost_of_transport.map(|v| format!("{v:.0}"))),
            );
            if let (Some(v), Some(slope)) = (b.uphill_speed_mm_s, b.slope_deg) {
                line += &format!("  uphill {v:.1} mm/s on {}°", degrees(slope));
            }
            let legs: Vec<_> = b
                .actuators
                .iter()
                .filter_map(|n| rig.actuators.iter().find(|a| &a.name == n))
                .collect();
            if !legs.is_empty() {
                let duty: Vec<String> = legs
                    .iter()
                    .map(|a| format!("{:.2}", a.leg.gait.duty_factor))
                    .collect();
                let stride: Vec<String> = legs
                    .iter()
                    .map(|a| or_dash(a.leg.gait.stride_frequency_hz.map(|f| format!("{f:.2}"))))
                    .collect();
                line += &format!("  duty {}  stride {} Hz", duty.join(" "), stride.join(" "));
            }
            line
        })
        .collect()
}
