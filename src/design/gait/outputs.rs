//! What a search writes into its directory, and how `jetflex merge` keeps the best of a sharded
//! one:
//!
//! - `best.toml`: the scene with the best candidate's fields written in (runnable as it is), its
//!   score, intervals and the search's settings in a header comment;
//! - `convergence.csv` ([`CONVERGENCE_COLUMNS`]) and `convergence.png`/`.svg`: the best
//!   feasible objective so far and each generation's median on the objective's own axis, and
//!   below it how many candidates each generation had infeasible or penalised;
//! - `report.md`: the settings, the top candidates with their intervals and gait lines, and
//!   why the infeasible ones were;
//! - `design.json`: the same numbers for programs.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{Candidate, DesignOutcome, DesignSpec, sets_at};
use crate::error::{Error, Result};
use crate::output::{record_in, write_atomic};
use crate::plot::{Convergence, ConvergenceSeries};

/// The files a search writes besides its journal.
pub const FILES: [&str; 6] = [
    "best.toml",
    "convergence.csv",
    "convergence.png",
    "convergence.svg",
    "report.md",
    "design.json",
];

/// How many candidates `report.md` and `design.json` list.
const TOP: usize = 8;

/// One generation of a search, as `convergence.csv` and `design.json` hold it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Generation {
    /// The generation (0-based).
    pub generation: usize,
    /// Candidates evaluated in it.
    pub evaluated: usize,
    /// Its best score (penalties in).
    pub best_score: f64,
    /// Its median score.
    pub median_score: f64,
    /// The best score so far.
    pub best_so_far: f64,
    /// The objective of the best-scoring feasible, unpenalised candidate so far (`None` before
    /// the first): what the search has found, on the objective's own scale.
    pub best_objective_so_far: Option<f64>,
    /// The median objective of the generation's feasible, unpenalised candidates.
    pub median_objective: Option<f64>,
    /// Candidates ruled out before running (outside the envelope, or a scene that does not
    /// validate).
    pub infeasible: usize,
    /// Candidates run but penalised (a leg not stepping, another regime, drift, spread).
    pub penalised: usize,
}

/// `convergence.csv`'s columns after any `restart`.
pub const CONVERGENCE_COLUMNS: &str = "generation,evaluated,best_score,median_score,best_so_far,best_objective_so_far,median_objective,infeasible,penalised";

impl Generation {
    /// Its `convergence.csv` cells ([`CONVERGENCE_COLUMNS`]; an absent objective is empty).
    fn csv(&self) -> String {
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6}"));
        format!(
            "{},{},{:.6},{:.6},{:.6},{},{},{},{}",
            self.generation,
            self.evaluated,
            self.best_score,
            self.median_score,
            self.best_so_far,
            opt(self.best_objective_so_far),
            opt(self.median_objective),
            self.infeasible,
            self.penalised
        )
    }

    /// Its `design.json` object.
    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "generation": self.generation, "evaluated": self.evaluated,
            "best_score": self.best_score, "median_score": self.median_score,
            "best_so_far": self.best_so_far,
            "best_objective_so_far": self.best_objective_so_far,
            "median_objective": self.median_objective,
            "infeasible": self.infeasible, "penalised": self.penalised,
        })
    }

    /// Read back from [`Self::json`]; a `design.json` from before the objective columns gives
    /// `None` and 0 for them.
    fn from_json(r: &serde_json::Value) -> Self {
        Self {
            generation: r["generation"].as_u64().unwrap_or(0) as usize,
            evaluated: r["evaluated"].as_u64().unwrap_or(0) as usize,
            best_score: r["best_score"].as_f64().unwrap_or(f64::NAN),
            median_score: r["median_score"].as_f64().unwrap_or(f64::NAN),
            best_so_far: r["best_so_far"].as_f64().unwrap_or(f64::NAN),
            best_objective_so_far: r["best_objective_so_far"].as_f64(),
            median_objective: r["median_objective"].as_f64(),
            infeasible: r["infeasible"].as_u64().unwrap_or(0) as usize,
            penalised: r["penalised"].as_u64().unwrap_or(0) as usize,
        }
    }
}

/// Per generation: its scores, the objective of the feasible, unpenalised candidates, and how
/// many were infeasible or penalised.
pub fn convergence(candidates: &[Candidate]) -> Vec<Generation> {
    let last = candidates.iter().map(|c| c.generation).max().unwrap_or(0);
    let mut out = Vec::new();
    let mut so_far = f64::NEG_INFINITY;
    // (score, objective) of the best clean candidate so far.
    let mut clean_best: Option<(f64, f64)> = None;
    for g in 0..=last {
        let cands: Vec<&Candidate> = candidates.iter().filter(|c| c.generation == g).collect();
        let mut s: Vec<f64> = cands.iter().map(|c| c.score).collect();
        if s.is_empty() {
            continue;
        }
        s.sort_by(f64::total_cmp);
        let best = s[s.len() - 1];
        so_far = so_far.max(best);
        let clean: Vec<(f64, f64)> = cands
            .iter()
            .filter_map(|c| {
                let m = c.measured.as_ref()?;
                (c.infeasible.is_none() && m.penalties.total() == 0.0)
                    .then_some((c.score, m.objective))
            })
            .collect();
        for &(score, objective) in &clean {
            if clean_best.is_none_or(|(b, _)| score > b) {
                clean_best = Some((score, objective));
            }
        }
        let mut objectives: Vec<f64> = clean.iter().map(|c| c.1).collect();
        objectives.sort_by(f64::total_cmp);
        let infeasible = cands
            .iter()
            .filter(|c| c.infeasible.is_some() || c.measured.is_none())
            .count();
        out.push(Generation {
            generation: g,
            evaluated: s.len(),
            best_score: best,
            median_score: crate::gait::median(&s),
            best_so_far: so_far,
            best_objective_so_far: clean_best.map(|c| c.1),
            median_objective: (!objectives.is_empty()).then(|| crate::gait::median(&objectives)),
            infeasible,
            penalised: cands.len() - infeasible - clean.len(),
        });
    }
    out
}

fn iv(v: Option<[f64; 3]>, digits: usize) -> String {
    match v {
        None => "—".into(),
        Some([m, lo, hi]) => format!("{m:.digits$} [{lo:.digits$}, {hi:.digits$}]"),
    }
}

/// A candidate's gait line: its regimes, speed, heading and duty factors with their intervals.
pub fn gait_line(c: &Candidate) -> String {
    let Some(m) = &c.measured else {
        return format!(
            "infeasible: {}",
            c.infeasible.as_deref().unwrap_or("not run")
        );
    };
    let mut regimes: Vec<(String, usize)> = Vec::new();
    for r in &m.regimes {
        match regimes.iter_mut().find(|(n, _)| n == r) {
            Some(e) => e.1 += 1,
            None => regimes.push((r.clone(), 1)),
        }
    }
    let regimes: Vec<String> = regimes.iter().map(|(r, n)| format!("{r} ×{n}")).collect();
    let duty: Vec<String> = m
        .duty
        .iter()
        .map(|(n, d)| format!("{n} {}", iv(*d, 2)))
        .collect();
    let margins = if m.margins.is_empty() {
        String::new()
    } else {
        let runs: Vec<String> = m
            .margins
            .iter()
            .map(|(l, r, v)| {
                format!(
                    "{l} {r} {}",
                    v.map_or("—".to_string(), |v| format!("{v:.1}"))
                )
            })
            .collect();
        format!("; margins (mm/s): {}", runs.join(", "))
    };
    let terrains: String = m
        .terrains
        .iter()
        .map(|t| format!("; on {}: speed {} mm/s", t.terrain, iv(t.speed_mm_s, 1)))
        .collect();
    format!(
        "{}; speed {} mm/s ({} BL/s); heading {}°; CoT {}; duty {}{margins}{terrains}",
        regimes.join(", "),
        iv(m.speed_mm_s, 1),
        iv(m.speed_body_lengths_s, 3),
        iv(m.heading_deg, 1),
        iv(m.cost_of_transport, 0),
        duty.join(", ")
    )
}

fn fields_line(spec: &DesignSpec, c: &Candidate) -> String {
    spec.bounds
        .iter()
        .zip(&c.values)
        .map(|(b, v)| format!("{} = {}", b.path, super::toml_number(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn members(spec: &DesignSpec) -> Vec<String> {
    crate::spread::VARIANTS[..spec.spread]
        .iter()
        .map(|v| v.label())
        .collect()
}

/// The best scene's text: the scene with the best candidate's fields written in, under a
/// header comment with its score, intervals and the search's settings.
pub fn best_scene(spec: &DesignSpec, src: &str, o: &DesignOutcome) -> Result<String> {
    let x = super::journal::point(&o.best.x);
    let (_, sets) = sets_at(spec, &x);
    let (text, _) = crate::scene::apply_sets(&spec.scene, src, &sets)?;
    let mut head = String::new();
    let _ = writeln!(
        head,
        "# Designed by `jetflex design gait` (jetflex {}) from {}: objective {}, seed {}, budget {} ({} generations of {}, {} restart(s)).",
        env!("CARGO_PKG_VERSION"),
        spec.scene.display(),
        spec.objective.name(),
        spec.seed,
        spec.budget,
        o.generations,
        o.population,
        o.restarts
    );
    let _ = writeln!(head, "# Fields: {}.", fields_line(spec, &o.best));
    let _ = writeln!(
        head,
        "# Score {:.3}{} over {} run(s) ({}{}):",
        o.best.score,
        o.best.measured.as_ref().map_or(String::new(), |m| format!(
            " (penalties {:.3})",
            m.penalties.total()
        )),
        spec.spread,
        members(spec).join(", "),
        spec.duration
            .map_or(String::new(), |d| format!("; each {d} s long"))
    );
    let _ = writeln!(head, "#   {}", gait_line(&o.best));
    let _ = writeln!(
        head,
        "# Check it as a user would: jetflex run <this file> --spread 8\n#"
    );
    Ok(head + &text)
}

fn convergence_csv(rows: &[Generation]) -> String {
    let mut out = format!("{CONVERGENCE_COLUMNS}\n");
    for r in rows {
        let _ = writeln!(out, "{}", r.csv());
    }
    out
}

fn figure(y_label: &str, series: Vec<ConvergenceSeries>) -> Convergence {
    Convergence {
        y_label: y_label.to_string(),
        series,
    }
}

/// The figure's series for one search: the best feasible objective so far and the
/// generation's median objective on the objective's own axis (penalised and infeasible
/// candidates left out of it), and per generation how many were infeasible or penalised.
fn series(label: &str, rows: &[Generation]) -> ConvergenceSeries {
    ConvergenceSeries {
        label: label.to_string(),
        points: rows
            .iter()
            .map(|r| {
                (
                    r.generation as f64,
                    r.best_objective_so_far,
                    r.median_objective,
                )
            })
            .collect(),
        counts: rows
            .iter()
            .map(|r| (r.generation as f64, r.infeasible, r.penalised))
            .collect(),
    }
}

fn report_md(spec: &DesignSpec, o: &DesignOutcome) -> String {
    let mut md = String::new();
    let terrains: String = spec
        .terrains
        .iter()
        .map(|t| {
            format!(
                "; and on terrain `{}` (the worst score counts)",
                super::terrain_arg(t)
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "# `jetflex design gait` on `{}`\n",
        spec.scene.display()
    );
    let _ = writeln!(
        md,
        "- objective: {}{}\n- fields: {}\n- budget: {} evaluations ({} generations of {}, {} restart(s)), seed {}\n- each candidate: {} run(s) ({}){}{}{}\n- envelope: {}",
        spec.objective.name(),
        spec.max_flow_lpm.map_or(String::new(), |q| format!(
            ", at most {q} L/min per actuator"
        )),
        spec.bounds
            .iter()
            .map(|b| format!("`{}`", b.arg()))
            .collect::<Vec<_>>()
            .join(", "),
        spec.budget,
        o.generations,
        o.population,
        o.restarts,
        spec.seed,
        spec.spread,
        members(spec).join(", "),
        spec.duration
            .map_or(String::new(), |d| format!(", {d} s each")),
        match (spec.margins, spec.uncertainty_margins) {
            (true, false) => {
                "; and flow ×0.9, ×1.1, ground friction ×0.8, ×1.2 (margins: must step too)"
            }
            (false, true) => "; and k ±5%, c ±10%, Ψ ± its reading (margins: must step too)",
            (true, true) => {
                "; and flow ×0.9, ×1.1, ground friction ×0.8, ×1.2, k ±5%, c ±10%, Ψ ± its reading (margins: must step too)"
            }
            (false, false) => "",
        },
        terrains,
        spec.envelope.name()
    );
    let feasible = o.candidates.iter().filter(|c| c.measured.is_some()).count();
    let _ = writeln!(
        md,
        "\n{} candidates evaluated, {} feasible.\n\n## Best\n\n{}\n\n{}\n",
        o.candidates.len(),
        feasible,
        fields_line(spec, &o.best),
        gait_line(&o.best)
    );
    let _ = writeln!(md, "## Top candidates\n");
    let _ = writeln!(
        md,
        "| rank | generation | score | penalties | fields | gait (median [min, max] over the runs) |\n| --- | --- | --- | --- | --- | --- |"
    );
    for (i, c) in top(&o.candidates).iter().enumerate() {
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {} | {} | {} |",
            i + 1,
            c.generation,
            c.score,
            c.measured
                .as_ref()
                .map_or("—".into(), |m| format!("{:.3}", m.penalties.total())),
            fields_line(spec, c),
            gait_line(c)
        );
    }
    let mut why: Vec<(String, usize)> = Vec::new();
    for c in o.candidates.iter().filter(|c| c.measured.is_none()) {
        let reason = c.infeasible.clone().unwrap_or_default();
        // The kind of reason, not its numbers.
        let kind = reason.split(':').next().unwrap_or("").to_string();
        match why.iter_mut().find(|(k, _)| *k == kind) {
            Some(e) => e.1 += 1,
            None => why.push((kind, 1)),
        }
    }
    if !why.is_empty() {
        let _ = writeln!(md, "\n## Infeasible candidates\n");
        for (k, n) in why {
            let _ = writeln!(md, "- {n}: {k}");
        }
    }
    md
}

/// The best `TOP` candidates, best first (equal scores in (generation, key) order).
fn top(candidates: &[Candidate]) -> Vec<&Candidate> {
    let mut v: Vec<&Candidate> = candidates.iter().collect();
    v.sort_by(|a, b| b.score.total_cmp(&a.score));
    v.truncate(TOP);
    v
}

fn design_json(spec: &DesignSpec, o: &DesignOutcome, rows: &[Generation]) -> String {
    let v = serde_json::json!({
        "scene": spec.scene.display().to_string(),
        "objective": spec.objective.name(),
        "max_flow_lpm": spec.max_flow_lpm,
        "fields": spec.bounds.iter().map(|b| serde_json::json!({
            "path": b.path, "lo": b.lo, "hi": b.hi, "step": b.step,
        })).collect::<Vec<_>>(),
        "seed": spec.seed,
        "shard": spec.shard.map(|s| format!("{}/{}", s.k, s.n)),
        "budget": spec.budget,
        "population": o.population,
        "generations": o.generations,
        "restarts": o.restarts,
        "evaluated": o.candidates.len(),
        "resumed": o.resumed,
        "members": members(spec),
        "margins": spec.margins,
        "uncertainty_margins": spec.uncertainty_margins,
        "terrains": spec.terrains.iter().map(|t| super::terrain_arg(t)).collect::<Vec<_>>(),
        "duration_s": spec.duration,
        "envelope": spec.envelope.name(),
        "best": o.best,
        "best_gait": gait_line(&o.best),
        "top": top(&o.candidates),
        "convergence": rows.iter().map(Generation::json).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n"
}

/// Writes the search's outputs into `o.dir` (atomically, each recorded in its marker).
pub fn write(spec: &DesignSpec, src: &str, o: &DesignOutcome) -> Result<()> {
    let rows = convergence(&o.candidates);
    let dir = &o.dir;
    write_atomic(&dir.join("best.toml"), best_scene(spec, src, o)?.as_bytes())?;
    write_atomic(
        &dir.join("convergence.csv"),
        convergence_csv(&rows).as_bytes(),
    )?;
    crate::plot::save(
        &figure(spec.objective.objective_label(), vec![series("", &rows)]),
        dir,
        "convergence",
    )?;
    write_atomic(&dir.join("report.md"), report_md(spec, o).as_bytes())?;
    write_atomic(
        &dir.join("design.json"),
        design_json(spec, o, &rows).as_bytes(),
    )?;
    record_in(dir, &FILES)
}

/// The shard directories of a sharded search in `dir` (`dir/shards/K-of-N/design.json`),
/// sorted.
pub fn shard_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir.join("shards"))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir() && p.join("design.json").is_file())
        .collect();
    out.sort();
    Ok(out)
}

/// `jetflex merge DIR` of a sharded search: the best restart's `best.toml` and a report of every
/// restart, `convergence.csv` (with a `restart` column) and its figure, into `DIR`. Returns the
/// files written.
pub fn merge(dir: &Path) -> Result<Vec<String>> {
    let shards = shard_dirs(dir).map_err(|source| Error::Io {
        path: dir.join("shards"),
        action: crate::error::READ_INPUT,
        source,
    })?;
    let bad = |path: &Path, message: String| Error::Shards {
        path: path.to_path_buf(),
        message,
    };
    let mut runs: Vec<(String, serde_json::Value)> = Vec::new();
    for s in &shards {
        let p = s.join("design.json");
        let text = std::fs::read_to_string(&p).map_err(|source| Error::Io {
            path: p.clone(),
            action: crate::error::READ_INPUT,
            source,
        })?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| bad(&p, format!("is not a design.json jetflex wrote: {e}")))?;
        let name = s
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        runs.push((name, v));
    }
    let score = |v: &serde_json::Value| v["best"]["score"].as_f64().unwrap_or(f64::NEG_INFINITY);
    let objective = runs.first().map(|r| r.1["objective"].clone());
    if runs
        .iter()
        .any(|r| Some(r.1["objective"].clone()) != objective)
    {
        return Err(bad(
            dir,
            "holds shards of searches with different objectives: merge the shards of one search"
                .into(),
        ));
    }
    let Some(best) = runs
        .iter()
        .enumerate()
        .fold(None, |b: Option<usize>, (i, r)| match b {
            Some(j) if score(&runs[j].1) >= score(&r.1) => Some(j),
            _ => Some(i),
        })
    else {
        return Err(bad(
            dir,
            "holds no finished design shard (shards/K-of-N/design.json): run the shards first"
                .into(),
        ));
    };
    // Refuses, touching nothing, a file in DIR with one of these names that jetflex did not write.
    crate::output::may_replace_in(dir, &FILES)?;
    let best_toml = std::fs::read(shards[best].join("best.toml")).map_err(|source| Error::Io {
        path: shards[best].join("best.toml"),
        action: crate::error::READ_INPUT,
        source,
    })?;
    write_atomic(&dir.join("best.toml"), &best_toml)?;
    let mut csv = format!("restart,{CONVERGENCE_COLUMNS}\n");
    let mut all_series = Vec::new();
    for (name, v) in &runs {
        let rows: Vec<Generation> = v["convergence"]
            .as_array()
            .into_iter()
            .flatten()
            .map(Generation::from_json)
            .collect();
        for r in &rows {
            let _ = writeln!(csv, "{name},{}", r.csv());
        }
        all_series.push(series(&format!("restart {name}"), &rows));
    }
    write_atomic(&dir.join("convergence.csv"), csv.as_bytes())?;
    let unit = match objective.as_ref().and_then(|o| o.as_str()) {
        Some("cot") => "cost of transport",
        _ => "forward speed (mm/s)",
    };
    crate::plot::save(&figure(unit, all_series), dir, "convergence")?;
    let mut md = format!(
        "# `jetflex merge`: {} restarts of `jetflex design gait`\n\nThe best is restart {} (its `best.toml` is copied here).\n\n| restart | seed | best score | gait of its best |\n| --- | --- | --- | --- |\n",
        runs.len(),
        runs[best].0
    );
    for (name, v) in &runs {
        let _ = writeln!(
            md,
            "| {name} | {} | {:.2} | {} |",
            v["seed"],
            score(v),
            v["best_gait"].as_str().unwrap_or("")
        );
    }
    write_atomic(&dir.join("report.md"), md.as_bytes())?;
    let merged = serde_json::json!({
        "merged": runs.iter().map(|r| r.0.clone()).collect::<Vec<_>>(),
        "best_restart": runs[best].0,
        "best": runs[best].1["best"],
        "best_gait": runs[best].1["best_gait"],
    });
    write_atomic(
        &dir.join("design.json"),
        (serde_json::to_string_pretty(&merged).expect("JSON serialises") + "\n").as_bytes(),
    )?;
    let names = FILES.map(|s| s.to_string()).to_vec();
    record_in(dir, &FILES)?;
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::super::best_entry;
    use super::*;

    fn entry(generation: usize, score: f64) -> Candidate {
        Candidate {
            generation,
            x: vec![format!("{generation}{score}")],
            values: vec![],
            score,
            infeasible: None,
            measured: None,
        }
    }

    #[test]
    fn convergence_is_per_generation_best_median_and_best_so_far() {
        let c = [
            entry(0, 1.0),
            entry(0, 3.0),
            entry(0, 2.0),
            entry(1, 0.5),
            entry(1, 1.5),
        ];
        let rows = convergence(&c);
        let scores: Vec<_> = rows
            .iter()
            .map(|r| {
                (
                    r.generation,
                    r.evaluated,
                    r.best_score,
                    r.median_score,
                    r.best_so_far,
                )
            })
            .collect();
        assert_eq!(scores, vec![(0, 3, 3.0, 2.0, 3.0), (1, 2, 1.5, 1.0, 3.0)]);
        // None was measured: each counts as infeasible, and no objective is known.
        assert!(
            rows.iter()
                .all(|r| r.infeasible == r.evaluated && r.penalised == 0)
        );
        assert!(
            rows.iter()
                .all(|r| r.best_objective_so_far.is_none() && r.median_objective.is_none())
        );
        assert_eq!(best_entry(&c).map(|e| e.score), Some(3.0));
        // Equal scores: the earliest wins.
        let tie = [entry(0, 2.0), entry(1, 2.0)];
        assert_eq!(best_entry(&tie).map(|e| e.generation), Some(0));
    }
}
