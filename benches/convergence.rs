//! Convergence study of the time step: for each (dt, substeps) setting, the frequency and
//! amplitude of Models A–D at their Table II flows (N = 8) and of the rigs (walker4, conveyor,
//! array12), as errors against a converged run (dt = 1/16 ms with 4 substeps for the chains,
//! 1/8 ms with 4 substeps for the rigs). Prints the tables the manual quotes (docs/src/time-step.md) and the cheapest
//! setting whose chain frequencies stay within 0.1% of converged.
//!
//! `JETFLEX_STUDY=gaits` studies the gaits of the contact rigs (quadruped, walker4, walker6,
//! conveyor) over dt × substeps × solver (PGS) iterations: each solid's speed and heading
//! drift, each leg's duty factor and the regime, against the finest setting; the row marked
//! "(scene)" is the scene file's own setting. `JETFLEX_RIGS=quadruped` limits it to those named.
//!
//! `JETFLEX_STUDY=all cargo bench --bench convergence` (about 10 min of CPU on 2 cores);
//! `JETFLEX_STUDY=chains`, `=rigs` or `=gaits` runs one part; without `JETFLEX_STUDY` (a plain
//! `cargo bench`) it only says how to run it. Cost is reported as Rapier substeps per simulated
//! second (steps/s × substeps): the step cost is nearly proportional to it.

use std::path::Path;

use jetflex::run::{RunResult, simulate};
use jetflex::scene::{Overrides, Scene};
use rayon::prelude::*;

/// (dt (s), substeps) settings studied, finest first.
const CHAIN_GRID: &[(f64, usize)] = &[
    (0.25e-3, 4),
    (0.25e-3, 1),
    (0.5e-3, 4),
    (0.5e-3, 2),
    (0.5e-3, 1),
    (1e-3, 4),
    (1e-3, 2),
    (1e-3, 1),
    (2e-3, 2),
    (2e-3, 1),
    (4e-3, 1),
];
const CHAIN_REFERENCE: (f64, usize) = (0.0625e-3, 4);
const RIG_GRID: &[(f64, usize)] = &[
    (0.25e-3, 4),
    (0.25e-3, 1),
    (0.5e-3, 4),
    (0.5e-3, 2),
    (0.5e-3, 1),
    (1e-3, 4),
    (1e-3, 1),
    (2e-3, 1),
];
const RIG_REFERENCE: (f64, usize) = (0.125e-3, 4);

/// The chain cases: Models A–D at the two flows of Table II (L/min).
const CHAINS: &[(&str, f64)] = &[
    ("model_a", 30.0),
    ("model_a", 60.0),
    ("model_b", 20.0),
    ("model_b", 60.0),
    ("model_c", 20.0),
    ("model_c", 60.0),
    ("model_d", 30.0),
    ("model_d", 60.0),
];
const RIGS: &[&str] = &["walker4", "conveyor", "array12"];

/// What one run measured: per actuator (frequency Hz, amplitude °), per solid its net
/// displacement (mm); `None` if it blew up.
#[derive(Clone, Debug)]
struct Measure {
    actuators: Vec<(Option<f64>, f64)>,
    displacement: Vec<f64>,
}

fn load(name: &str, flow: Option<f64>) -> Scene {
    let ov = Overrides {
        flow_lpm: flow,
        ..Default::default()
    };
    Scene::load(Path::new(&format!("scenes/{name}.toml")), &ov).expect("bundled scene")
}

fn measure(scene: &Scene, (dt, substeps): (f64, usize)) -> Option<Measure> {
    let mut s = scene.clone();
    s.sim.dt = dt;
    s.sim.solver_iterations = substeps;
    // The damping compensation needs dt / substeps < c/k (validation enforces dt < c/k).
    if s.actuators
        .iter()
        .any(|a| a.params.damping / a.params.stiffness <= dt / substeps as f64)
    {
        return None;
    }
    let r: RunResult = simulate(&s, false, &mut |_, _| {}).ok()?;
    Some(Measure {
        actuators: r
            .oscillations
            .iter()
            .map(|o| {
                (
                    o.frequency_hz.filter(|_| o.sustained.is_yes()),
                    o.amplitude_deg,
                )
            })
            .collect(),
        displacement: s
            .solids
            .iter()
            .enumerate()
            .map(|(i, sp)| {
                jetflex::gait::motion(
                    &r.trace.t,
                    &r.trace.solid_pos[i],
                    &r.trace.solid_rot[i],
                    sp.forward,
                )
                .map_or(f64::NAN, |m| m.net_displacement_mm)
            })
            .collect(),
    })
}

/// Worst relative error (%) of frequencies, amplitudes and displacements against `reference`;
/// a frequency present in one and not the other is infinite.
fn errors(m: &Measure, reference: &Measure) -> (f64, f64, f64) {
    let rel = |a: f64, b: f64| 100.0 * ((a - b) / b).abs();
    let mut ef: f64 = 0.0;
    let mut ea: f64 = 0.0;
    for (a, b) in m.actuators.iter().zip(&reference.actuators) {
        ef = ef.max(match (a.0, b.0) {
            (Some(x), Some(y)) => rel(x, y),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        });
        // The amplitude of an oscillation that dies out is only how far it has decayed.
        if b.0.is_some() {
            ea = ea.max(rel(a.1, b.1));
        }
    }
    let ed = m
        .displacement
        .iter()
        .zip(&reference.displacement)
        .map(|(a, b)| rel(*a, *b))
        .fold(0.0, f64::max);
    (ef, ea, ed)
}

fn cost((dt, substeps): (f64, usize)) -> f64 {
    substeps as f64 / dt
}

fn label((dt, substeps): (f64, usize)) -> String {
    format!("{} ms × {substeps}", dt * 1e3)
}

fn pct(x: f64) -> String {
    if x.is_infinite() {
        "lost".into()
    } else {
        format!("{x:.3}%")
    }
}

/// Runs `cases` × (`reference` + `grid`) in parallel; prints one row per setting with the worst
/// errors over all cases and per-case errors; returns per setting the worst frequency error.
fn study(
    title: &str,
    cases: &[(String, Scene)],
    grid: &[(f64, usize)],
    reference: (f64, usize),
) -> Vec<f64> {
    let settings: Vec<(f64, usize)> = std::iter::once(reference)
        .chain(grid.iter().copied())
        .collect();
    let jobs: Vec<(usize, usize)> = (0..cases.len())
        .flat_map(|c| (0..settings.len()).map(move |s| (c, s)))
        .collect();
    let results: Vec<Option<Measure>> = jobs
        .par_iter()
        .map(|&(c, s)| measure(&cases[c].1, settings[s]))
        .collect();
    let at = |c: usize, s: usize| &results[c * settings.len() + s];
    println!("\n### {title}: worst error against {}\n", label(reference));
    let mut head = String::from("| dt × substeps | substeps/s |");
    let mut rule = String::from("| --- | --- |");
    for (name, _) in cases {
        head += &format!(" {name} Δf / ΔA |");
        rule += " --- |";
    }
    println!(
        "{head} worst Δf | worst ΔA |{}",
        if cases.iter().any(|c| !c.1.solids.is_empty()) {
            " worst Δx |"
        } else {
            ""
        }
    );
    println!(
        "{rule} --- | --- |{}",
        if cases.iter().any(|c| !c.1.solids.is_empty()) {
            " --- |"
        } else {
            ""
        }
    );
    // Reference values first.
    let mut row = format!(
        "| {} (reference) | {:.0} |",
        label(reference),
        cost(reference)
    );
    for c in 0..cases.len() {
        row += &match at(c, 0) {
            Some(m) => {
                let f = m
                    .actuators
                    .iter()
                    .map(|a| a.0.map_or("—".into(), |f| format!("{f:.4}")))
                    .collect::<Vec<_>>();
                let disp = m
                    .displacement
                    .iter()
                    .map(|d| format!(", x {d:.1} mm"))
                    .collect::<String>();
                format!(" {} Hz, {:.2}°{disp} |", f[0], m.actuators[0].1)
            }
            None => " blew up |".into(),
        };
    }
    println!(
        "{row} | |{}",
        if cases.iter().any(|c| !c.1.solids.is_empty()) {
            " |"
        } else {
            ""
        }
    );
    let mut worst_f = Vec::new();
    for (s, &setting) in settings.iter().enumerate().skip(1) {
        let mut row = format!("| {} | {:.0} |", label(setting), cost(setting));
        let (mut wf, mut wa, mut wd): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for c in 0..cases.len() {
            row += &match (at(c, s), at(c, 0)) {
                (Some(m), Some(r)) => {
                    let (ef, ea, ed) = errors(m, r);
                    wf = wf.max(ef);
                    wa = wa.max(ea);
                    wd = wd.max(ed);
                    let d = if m.displacement.is_empty() {
                        String::new()
                    } else {
                        format!(" / Δx {}", pct(ed))
                    };
                    format!(" {} / {}{d} |", pct(ef), pct(ea))
                }
                (None, _) => {
                    wf = f64::INFINITY;
                    " blew up |".into()
                }
                (_, None) => " — |".into(),
            };
        }
        let d = if cases.iter().any(|c| !c.1.solids.is_empty()) {
            format!(" {} |", pct(wd))
        } else {
            String::new()
        };
        println!("{row} {} | {} |{d}", pct(wf), pct(wa));
        worst_f.push(wf);
    }
    worst_f
}

/// (dt (s), substeps, PGS iterations) of the gait study, finest (the reference) first; the
/// rigs' default is 0.5 ms × 4 × 1, the quadruped's 0.5 ms × 4 × 2.
const GAIT_GRID: &[(f64, usize, usize)] = &[
    (0.125e-3, 8, 2),
    (0.125e-3, 4, 1),
    (0.25e-3, 8, 1),
    (0.25e-3, 4, 2),
    (0.25e-3, 4, 1),
    (0.5e-3, 8, 2),
    (0.5e-3, 8, 1),
    (0.5e-3, 4, 2),
    (0.5e-3, 4, 1),
    (1e-3, 4, 1),
];
const GAIT_RIGS: &[&str] = &["quadruped", "walker4", "walker6", "conveyor"];

/// A rig's gait at one setting: per solid (speed mm/s, heading drift °), per leg its duty
/// factor, the regime, and the CPU seconds the run took.
struct Gait {
    solids: Vec<(f64, f64)>,
    duty: Vec<f64>,
    regime: String,
    seconds: f64,
}

fn gait(scene: &Scene, (dt, substeps, pgs): (f64, usize, usize)) -> Option<Gait> {
    let mut s = scene.clone();
    s.sim.dt = dt;
    s.sim.solver_iterations = substeps;
    s.sim.pgs_iterations = pgs;
    let t0 = std::time::Instant::now();
    let r = simulate(&s, false, &mut |_, _| {}).ok()?;
    let seconds = t0.elapsed().as_secs_f64();
    let rig = r.rig?;
    Some(Gait {
        solids: rig
            .solids
            .iter()
            .map(|b| {
                (
                    b.mean_speed_mm_s.unwrap_or(f64::NAN),
                    b.heading_drift_deg.unwrap_or(f64::NAN),
                )
            })
            .collect(),
        duty: rig
            .actuators
            .iter()
            .map(|a| a.leg.gait.duty_factor)
            .collect(),
        regime: rig.regime.name().to_string(),
        seconds,
    })
}

/// The gait study's table: per rig and setting, speed and heading of its first solid, the
/// worst duty-factor difference and the regime, against the finest setting.
fn gait_study() {
    // `JETFLEX_RIGS=quadruped,conveyor` studies only those.
    let only = std::env::var("JETFLEX_RIGS").unwrap_or_default();
    let rigs: Vec<&str> = GAIT_RIGS
        .iter()
        .copied()
        .filter(|r| only.is_empty() || only.split(',').any(|o| o.trim() == *r))
        .collect();
    let jobs: Vec<(usize, usize)> = (0..rigs.len())
        .flat_map(|r| (0..GAIT_GRID.len()).map(move |g| (r, g)))
        .collect();
    let scenes: Vec<Scene> = rigs.iter().map(|n| load(n, None)).collect();
    let results: Vec<Option<Gait>> = jobs
        .par_iter()
        .map(|&(r, g)| gait(&scenes[r], GAIT_GRID[g]))
        .collect();
    println!(
        "\n### Gaits: against {} ms × {} × {}\n",
        GAIT_GRID[0].0 * 1e3,
        GAIT_GRID[0].1,
        GAIT_GRID[0].2
    );
    println!(
        "| rig | dt × substeps × PGS | speed mm/s (Δ) | heading ° | worst Δduty | regime | CPU s |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for (r, name) in rigs.iter().enumerate() {
        let own = &scenes[r].sim;
        let at = |g: usize| results[r * GAIT_GRID.len() + g].as_ref();
        let reference = at(0);
        for (g, &(dt, sub, pgs)) in GAIT_GRID.iter().enumerate() {
            let Some(m) = at(g) else {
                println!(
                    "| {name} | {} ms × {sub} × {pgs} | blew up | | | | |",
                    dt * 1e3
                );
                continue;
            };
            let (v, h) = m.solids.first().copied().unwrap_or((f64::NAN, f64::NAN));
            let (dv, dd) = match reference {
                Some(rf) if g > 0 => {
                    let v0 = rf.solids.first().map_or(f64::NAN, |s| s.0);
                    let dd = m
                        .duty
                        .iter()
                        .zip(&rf.duty)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    (
                        format!(" ({:+.1}%)", 100.0 * (v - v0) / v0),
                        format!("{dd:.3}"),
                    )
                }
                _ => (" (reference)".into(), "—".into()),
            };
            // The scene's own setting, what `jetflex run` uses.
            let mark = if (own.dt, own.solver_iterations, own.pgs_iterations) == (dt, sub, pgs) {
                " (scene)"
            } else {
                ""
            };
            println!(
                "| {name} | {} ms × {sub} × {pgs}{mark} | {v:.1}{dv} | {h:+.1} | {dd} | {} | {:.1} |",
                dt * 1e3,
                m.regime,
                m.seconds
            );
        }
    }
}

fn main() {
    let which = std::env::var("JETFLEX_STUDY").unwrap_or_default();
    if !matches!(which.as_str(), "all" | "chains" | "rigs" | "gaits") {
        println!(
            "convergence study skipped (about 10 min of CPU): run it with \
             JETFLEX_STUDY=all|chains|rigs|gaits cargo bench --bench convergence"
        );
        return;
    }
    if which == "all" || which == "gaits" {
        gait_study();
    }
    if which == "all" || which == "chains" {
        let cases: Vec<(String, Scene)> = CHAINS
            .iter()
            .map(|&(n, q)| {
                (
                    format!("{} {q:.0}", n.trim_start_matches("model_").to_uppercase()),
                    load(n, Some(q)),
                )
            })
            .collect();
        let worst = study(
            "Chains (Models A–D, N = 8, Table II flows, 10 s)",
            &cases,
            CHAIN_GRID,
            CHAIN_REFERENCE,
        );
        let best = CHAIN_GRID
            .iter()
            .zip(&worst)
            .filter(|(_, w)| **w <= 0.1)
            .min_by(|a, b| cost(*a.0).total_cmp(&cost(*b.0)));
        match best {
            Some((s, w)) => println!(
                "\ncheapest chain setting within 0.1% of converged: {} (worst Δf {})",
                label(*s),
                pct(*w)
            ),
            None => println!("\nno setting keeps the chain frequencies within 0.1%"),
        }
    }
    if which == "all" || which == "rigs" {
        let cases: Vec<(String, Scene)> = RIGS
            .iter()
            .map(|&n| (n.to_string(), load(n, None)))
            .collect();
        study("Rigs", &cases, RIG_GRID, RIG_REFERENCE);
    }
}
