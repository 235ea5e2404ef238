//! `jetflex plot DIR`: the paper's figures from a run's `summary.json` and `trace.csv`.

use std::path::{Path, PathBuf};

use super::{HysteresisLoop, Waveform, ZeroCrossingsPlot, save};
use crate::analysis::{Events, Signal};
use crate::error::{Error, Location, READ_INPUT, Result};

/// One actuator's columns and parameters, read back from a run directory.
struct Actuator {
    name: String,
    theta_deg: Vec<f64>,
    side: Vec<f64>,
    /// F·l (mN·m).
    jet_torque: f64,
    /// k (mN·m/deg).
    k_per_deg: f64,
    psi_deg: f64,
    frequency_hz: Option<f64>,
    flow_lpm: f64,
}

fn syntax(path: &Path, line: Option<usize>, message: String) -> Error {
    Error::SceneSyntax {
        path: path.to_path_buf(),
        location: line.map(|line| Location { line, column: 1 }),
        message,
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        action: READ_INPUT,
        source,
    })
}

/// The figures written per actuator, in order.
const FIGURES: [&str; 3] = ["waveform", "hysteresis", "zero_crossings"];

/// Reads the run in `dir` and writes `waveform`, `hysteresis` and `zero_crossings` (PNG and SVG)
/// into it; with several actuators each file name gets the actuator's name (`waveform_<name>`).
/// Returns the files written.
pub fn plot_run_dir(dir: &Path) -> Result<Vec<PathBuf>> {
    let summary_path = dir.join("summary.json");
    let summary: serde_json::Value = serde_json::from_str(&read(&summary_path)?).map_err(|e| {
        syntax(
            &summary_path,
            Some(e.line()),
            format!("not a jetflex summary: {e}"),
        )
    })?;
    let engine = summary["engine"].as_str().unwrap_or("?").to_string();
    let transient = summary["transient_s"].as_f64().unwrap_or(0.0);
    let trace_path = dir.join("trace.csv");
    let text = read(&trace_path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    if header.first() != Some(&"t_s") {
        return Err(syntax(
            &trace_path,
            Some(1),
            "not a jetflex trace: the header must start with t_s".into(),
        ));
    }
    let actuators_json = summary["actuators"].as_array().cloned().unwrap_or_default();
    if actuators_json.is_empty() {
        return Err(syntax(
            &summary_path,
            None,
            "has no actuators: run `jetflex run` again".into(),
        ));
    }
    let mut acts = Vec::new();
    for a in &actuators_json {
        let field = |k: &str| {
            a[k].as_f64().ok_or_else(|| syntax(&summary_path, None, format!("actuator field `{k}` is missing or not a number: re-run with this version of jetflex")))
        };
        let name = a["name"].as_str().unwrap_or_default().to_string();
        let col = |suffix: &str| {
            header
                .iter()
                .position(|h| *h == format!("{name}_{suffix}"))
                .ok_or_else(|| {
                    syntax(
                        &trace_path,
                        Some(1),
                        format!("missing column `{name}_{suffix}`"),
                    )
                })
        };
        let _ = (col("theta_deg")?, col("s")?);
        acts.push(Actuator {
            jet_torque: field("thrust_n")? * field("length_m")? * 1e3,
            k_per_deg: field("stiffness_nm_per_rad")? * 1e3 / 57.295_779_513_082_32,
            psi_deg: field("psi_deg")?,
            frequency_hz: a["frequency_hz"].as_f64(),
            flow_lpm: field("flow_lpm")?,
            name,
            theta_deg: Vec::new(),
            side: Vec::new(),
        });
    }
    let cols: Vec<(usize, usize)> = acts
        .iter()
        .map(|a| {
            let c = |s: &str| {
                header
                    .iter()
                    .position(|h| *h == format!("{}_{s}", a.name))
                    .expect("checked above")
            };
            (c("theta_deg"), c("s"))
        })
        .collect();
    let mut t = Vec::new();
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let num = |c: usize| -> Result<f64> {
            cells
                .get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| {
                    syntax(
                        &trace_path,
                        Some(i + 2),
                        format!("column {} is not a number", c + 1),
                    )
                })
        };
        t.push(num(0)?);
        for (a, &(ct, cs)) in acts.iter_mut().zip(&cols) {
            a.theta_deg.push(num(ct)?);
            a.side.push(num(cs)?);
        }
    }
    if t.len() < 2 {
        return Err(syntax(
            &trace_path,
            None,
            "has fewer than two samples".into(),
        ));
    }
    let end = *t.last().expect("two samples");
    let multi = acts.len() > 1;
    let stem_of = |a: &Actuator, s: &str| {
        if multi {
            format!("{s}_{}", a.name)
        } else {
            s.to_string()
        }
    };
    let names: Vec<String> = acts
        .iter()
        .flat_map(|a| {
            FIGURES
                .iter()
                .flat_map(move |s| ["png", "svg"].map(|ext| format!("{}.{ext}", stem_of(a, s))))
        })
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    // Figures replace only figures jetflex wrote.
    crate::output::may_replace_in(dir, &names)?;
    for a in &acts {
        let stem = |s: &str| stem_of(a, s);
        let title = format!("{} · {engine} · {:.1} L/min", a.name, a.flow_lpm);
        // Waveform: the start, about five periods (at least 1 s).
        let span = a.frequency_hz.map_or(2.0, |f| (5.0 / f).max(1.0)).min(end);
        let k_end = t.partition_point(|&x| x <= span);
        let jet: Vec<f64> = a.side.iter().map(|s| s * a.jet_torque).collect();
        let wave = Waveform {
            title: title.clone(),
            t: t[..k_end].to_vec(),
            theta_deg: a.theta_deg[..k_end].to_vec(),
            spring: a.theta_deg[..k_end]
                .iter()
                .map(|th| -a.k_per_deg * th)
                .collect(),
            jet: jet[..k_end].to_vec(),
        };
        save(&wave, dir, &stem("waveform"))?;
        // Hysteresis: the steady part.
        let k0 = t.partition_point(|&x| x < transient);
        let hyst = HysteresisLoop {
            title: title.clone(),
            theta_deg: a.theta_deg[k0..].to_vec(),
            jet: jet[k0..].to_vec(),
            k_per_deg: a.k_per_deg,
            psi_deg: a.psi_deg,
        };
        save(&hyst, dir, &stem("hysteresis"))?;
        // Zero crossings: the last 3 s (at most the steady part).
        let k3 = t.partition_point(|&x| x < (end - 3.0).max(transient));
        let theta_rad: Vec<f64> = a.theta_deg[k3..].iter().map(|d| d.to_radians()).collect();
        let ups = Events::from_signal(Signal {
            t: &t[k3..],
            y: &theta_rad,
        })
        .up;
        let zc = ZeroCrossingsPlot {
            title,
            t: t[k3..].to_vec(),
            theta_deg: a.theta_deg[k3..].to_vec(),
            ups,
            frequency_hz: a.frequency_hz,
        };
        save(&zc, dir, &stem("zero_crossings"))?;
    }
    crate::output::record_in(dir, &names)?;
    Ok(names.iter().map(|n| dir.join(n)).collect())
}
