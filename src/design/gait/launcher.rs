//! Where a candidate is evaluated: on a thread of this process's pool (the default), or as a
//! job step of the Slurm allocation the search runs in (`design gait --launcher srun`, inside
//! `sbatch --ntasks=N`). A step runs `srun --ntasks=1 --exact` of this same binary with the
//! search's own arguments and a hidden `--evaluate-one GENERATION:KEY`. That worker evaluates the
//! one candidate exactly as a thread would ([`super::evaluate_point`]) and prints its journal
//! entry as one JSON line. The search keeps its journal, its CMA-ES state and its outputs in
//! this process, so `--resume` and the outputs are as without the launcher. Up to `--jobs`
//! candidates (default: the allocation's SLURM_NTASKS) are out at once, and Slurm places each
//! step on a free CPU of the allocation, on whichever node has one.

use std::process::Command;

use super::journal::{self, Entry};
use crate::error::{Error, Result};

/// How a search evaluates its candidates.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Launcher {
    /// On the threads of this process.
    #[default]
    Local,
    /// Each as a one-task `srun` job step running `worker`: the arguments of `jetflex` (after
    /// the program's name) that evaluate a candidate of this search.
    Srun {
        /// The worker's arguments, without `--evaluate-one`.
        worker: Vec<String>,
    },
}

/// The arguments a worker step is started with: this search's command line less what only the
/// search itself uses (`--launcher`, `--jobs`, `--resume`, `--shard`).
pub fn worker_args(args: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut out = Vec::new();
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        let flag = a.split('=').next().unwrap_or_default();
        match flag {
            "--launcher" | "--jobs" | "--shard" => {
                if !a.contains('=') {
                    it.next();
                }
            }
            "--resume" => {}
            _ => out.push(a),
        }
    }
    out
}

/// `GENERATION:KEY` for `--evaluate-one`: the candidate's generation and its point's key
/// (each coordinate's bits in hex, comma-separated).
pub fn point_arg(generation: usize, x: &[f64]) -> String {
    format!("{generation}:{}", journal::key(x).join(","))
}

/// Parses [`point_arg`]'s text.
pub fn parse_point(s: &str) -> Result<(usize, Vec<f64>)> {
    let bad = || Error::BadArgument {
        arg: "--evaluate-one",
        message: format!("`{s}` is not GENERATION:KEY (as the search's launcher writes it)"),
    };
    let (g, key) = s.split_once(':').ok_or_else(bad)?;
    let g: usize = g.parse().map_err(|_| bad())?;
    let key: Vec<String> = key.split(',').map(str::to_string).collect();
    if key
        .iter()
        .any(|h| h.len() != 16 || u64::from_str_radix(h, 16).is_err())
    {
        return Err(bad());
    }
    Ok((g, journal::point(&key)))
}

/// Evaluates candidate `x` of `generation` as an `srun` job step running `worker`.
pub(super) fn srun(worker: &[String], x: &[f64], generation: usize) -> Result<Entry> {
    let exe = std::env::current_exe().map_err(|e| Error::BadArgument {
        arg: "--launcher",
        message: format!("cannot find this program to start on the allocation: {e}"),
    })?;
    let out = Command::new("srun")
        .args([
            "--ntasks=1",
            "--nodes=1",
            "--cpus-per-task=1",
            "--exact",
            "--quiet",
        ])
        .arg(exe)
        .args(worker)
        .arg("--evaluate-one")
        .arg(point_arg(generation, x))
        .output()
        .map_err(|e| Error::BadArgument {
            arg: "--launcher",
            message: format!(
                "could not start srun ({e}): run the search inside a Slurm allocation \
                 (sbatch --ntasks=N) where srun is on PATH"
            ),
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().rev().find(|l| l.starts_with('{'));
    match (out.status.success(), line) {
        (true, Some(line)) => serde_json::from_str(line).map_err(|e| Error::BadArgument {
            arg: "--launcher",
            message: format!("a job step printed an entry that does not parse: {e}"),
        }),
        _ => {
            // A step cancelled with the search (scancel, Ctrl-C) is the search's interruption.
            crate::interrupt::check()?;
            let err = String::from_utf8_lossy(&out.stderr);
            Err(Error::BadArgument {
                arg: "--launcher",
                message: format!(
                    "a job step failed ({}): {}",
                    out.status,
                    err.lines().last().unwrap_or("no message")
                ),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_worker_gets_the_searchs_arguments_less_its_own_and_a_point_survives_the_trip() {
        let args = "design gait w.toml --vary a=1:2 --launcher srun --jobs 4 --resume --shard=1/2 --budget 8 --out o";
        assert_eq!(
            worker_args(args.split(' ').map(str::to_string)).join(" "),
            "design gait w.toml --vary a=1:2 --budget 8 --out o"
        );
        let x = [0.25, -1.0 / 3.0, 1e-300];
        let (g, y) = parse_point(&point_arg(7, &x)).unwrap();
        assert_eq!(
            (g, y.iter().map(|v| v.to_bits()).collect::<Vec<_>>()),
            (7, x.iter().map(|v| v.to_bits()).collect())
        );
        assert!(parse_point("7").is_err() && parse_point("x:00").is_err());
    }
}
