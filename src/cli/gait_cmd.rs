//! The command-line side of gait previewing: `sweep --vary` and the load-capacity lines of
//! `check`. Prints; the work is in [`crate::sweep::vary`] and [`crate::rig::load`].

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::scene::{Scene, SetField};
use crate::sweep::{FlowRange, Vary};

/// `jetflex sweep SCENE --vary …`.
#[expect(
    clippy::too_many_arguments,
    reason = "the sweep's arguments, as clap gives them"
)]
pub(super) fn vary(
    scenes: &[PathBuf],
    flow: Option<FlowRange>,
    vary: &[Vary],
    set: &[SetField],
    jobs: Option<usize>,
    out: &Path,
    shard: Option<crate::sweep::shard::Shard>,
    resume: bool,
) -> anyhow::Result<()> {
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
    if jobs == Some(0) {
        return bad("--jobs", "must be at least 1");
    }
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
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
    let rows = crate::sweep::vary::run_to_dir(scene, set, vary, jobs, out, &|done, total| {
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
        if vary.len() == 2 {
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
    println!(
        "  load capacity (F = ρq²/A at each jet's largest flow; margin F·l/(k·Ψ), < 1: switching relies on overshoot):"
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
