//! Sharded, resumable sweeps for clusters: `jetflex sweep … --shard K/N` runs every N-th case of
//! the sweep's deterministic case list (cases K−1, K−1+N, …) and appends each finished case to
//! `DIR/shards/K-of-N.csv`; `jetflex merge DIR` turns the shards into the `sweep.csv` and figures
//! an unsharded sweep writes, byte for byte.
//!
//! Any sweep is a [`Plan`]: the `sweep.csv` header, one description per case, and a function
//! that runs case i to its `sweep.csv` lines. The shard files carry the plan's fingerprint (a hash
//! of the header, the case descriptions and the scene texts), so `--resume` and `merge` refuse
//! shards of another sweep. Every write of a shard file is atomic (the whole file, renamed into
//! place), so a shard killed mid-way holds exactly the cases it finished, and `--resume` reruns
//! only the others.
//!
//! Inside a Slurm job array `--shard auto` reads K and N from `SLURM_ARRAY_TASK_ID`,
//! `SLURM_ARRAY_TASK_MIN`, `SLURM_ARRAY_TASK_STEP` and `SLURM_ARRAY_TASK_COUNT`, so any
//! `--array=a-b` or `--array=a-b:s` works.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::output::{MARKER, may_replace_dir, write_atomic};

/// Which part of a sweep one process runs: shard `k` of `n` (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1..=n.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

/// The Slurm variables `--shard auto` reads.
pub const SLURM_VARS: [&str; 4] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_STEP",
    "SLURM_ARRAY_TASK_COUNT",
];

fn bad_shard(message: String) -> Error {
    Error::BadArgument {
        arg: "--shard",
        message,
    }
}

impl Shard {
    /// Parses `K/N` (1 ≤ K ≤ N), or `auto` with the Slurm variables read through `env`.
    pub fn parse(s: &str, env: impl Fn(&str) -> Option<String>) -> Result<Self> {
        if s == "auto" {
            return Self::from_slurm(env);
        }
        let parsed = s
            .split_once('/')
            .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((k, n)) if (1..=n).contains(&k) && n <= 100_000 => Ok(Self { k, n }),
            _ => Err(bad_shard(format!(
                "`{s}` is not K/N with 1 ≤ K ≤ N (e.g. 2/8), nor `auto` (inside a Slurm job array)"
            ))),
        }
    }

    /// K and N of this task of a Slurm job array: K = (ID − MIN)/STEP + 1, N = COUNT.
    pub fn from_slurm(env: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let vals: Vec<Option<usize>> = SLURM_VARS
            .iter()
            .map(|v| env(v).and_then(|x| x.trim().parse().ok()))
            .collect();
        let [Some(id), Some(min), Some(step), Some(count)] = vals[..] else {
            let missing: Vec<&str> = SLURM_VARS
                .iter()
                .zip(&vals)
                .filter(|(_, v)| v.is_none())
                .map(|(n, _)| *n)
                .collect();
            return Err(bad_shard(format!(
                "`auto` reads K and N from the variables Slurm sets in a job array ({}), but {} not set (or not a number): run it inside `sbatch --array=…`, or give --shard K/N",
                SLURM_VARS.join(", "),
                if missing.len() == SLURM_VARS.len() {
                    "they are".to_string()
                } else {
                    format!("{} is", missing.join(", "))
                }
            )));
        };
        let step = step.max(1);
        if id < min || (id - min) % step != 0 || (id - min) / step >= count {
            return Err(bad_shard(format!(
                "task {id} is not in the array {min}..(step {step}, {count} tasks): use --array=a-b or a-b:s, or give --shard K/N"
            )));
        }
        Ok(Self {
            k: (id - min) / step + 1,
            n: count,
        })
    }

    /// Whether case `i` (0-based) is this shard's.
    pub fn owns(self, i: usize) -> bool {
        i % self.n == self.k - 1
    }

    /// `K-of-N.csv`.
    pub fn file_name(self) -> String {
        format!("{}-of-{}.csv", self.k, self.n)
    }
}

/// A sweep, as the shard runner sees it.
pub struct Plan<'a> {
    /// What kind of sweep: `flow` or `vary`, so that `merge` draws the right figures.
    pub kind: &'static str,
    /// The `sweep.csv` header line (no newline).
    pub header: String,
    /// One line per case describing it, in the case order.
    pub cases: Vec<String>,
    /// Texts whose change makes it another sweep (the scene files).
    pub inputs: Vec<String>,
    /// Runs case i: its `sweep.csv` lines, each ending in a newline.
    pub run: &'a (dyn Fn(usize) -> Result<String> + Sync),
}

/// FNV-1a, 64 bits: a fingerprint stable across platforms and Rust versions.
fn fnv(parts: &[&str]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain([0xff]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

impl Plan<'_> {
    /// The plan's fingerprint.
    fn fingerprint(&self) -> String {
        let mut parts: Vec<&str> = vec![self.kind, &self.header];
        parts.extend(self.cases.iter().map(String::as_str));
        parts.extend(self.inputs.iter().map(String::as_str));
        format!("{:016x}", fnv(&parts))
    }
}

const SHARD_HEAD: &str = "# jetflex sweep shard";
const CASES_HEAD: &str = "# jetflex sweep cases";

fn io<'a>(path: &'a Path, action: &'static str) -> impl FnOnce(std::io::Error) -> Error + 'a {
    move |source| Error::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

fn shards_error(path: &Path, message: String) -> Error {
    Error::Shards {
        path: path.to_path_buf(),
        message,
    }
}

/// A parsed shard file: its header fields and each case's lines.
struct ShardFile {
    kind: String,
    fingerprint: String,
    total: usize,
    /// Case index → its lines (in file order), and whether it appeared twice.
    cases: BTreeMap<usize, String>,
    repeated: Vec<usize>,
}

/// `# jetflex sweep shard K/N kind=… cases=… plan=…`, `case,<header>`, then `i,<line>` rows.
fn read_shard(path: &Path) -> Result<ShardFile> {
    let text = std::fs::read_to_string(path).map_err(io(path, "cannot read shard file"))?;
    let mut lines = text.lines();
    let head = lines.next().unwrap_or("");
    let bad = || {
        shards_error(
            path,
            "is not a jetflex shard file (its first line is not `# jetflex sweep shard …`)".into(),
        )
    };
    if !head.starts_with(SHARD_HEAD) {
        return Err(bad());
    }
    let field = |key: &str| {
        head.split_whitespace()
            .find_map(|w| w.strip_prefix(key))
            .map(str::to_string)
    };
    let (Some(kind), Some(fingerprint), Some(total)) = (
        field("kind="),
        field("plan="),
        field("cases=").and_then(|c| c.parse().ok()),
    ) else {
        return Err(bad());
    };
    lines.next(); // the column header
    let mut cases: BTreeMap<usize, String> = BTreeMap::new();
    let mut repeated = Vec::new();
    let mut last: Option<usize> = None;
    for (n, line) in lines.enumerate() {
        let Some((i, rest)) = line
            .split_once(',')
            .and_then(|(i, r)| Some((i.parse().ok()?, r)))
        else {
            return Err(shards_error(
                path,
                format!("line {} is not `case,…`", n + 3),
            ));
        };
        let entry = cases.entry(i).or_default();
        if !entry.is_empty() && last != Some(i) {
            repeated.push(i);
        }
        entry.push_str(rest);
        entry.push('\n');
        last = Some(i);
    }
    Ok(ShardFile {
        kind,
        fingerprint,
        total,
        cases,
        repeated,
    })
}

fn shard_text(plan: &Plan, fp: &str, shard: Shard, done: &BTreeMap<usize, String>) -> String {
    let mut out = format!(
        "{SHARD_HEAD} {}/{} kind={} cases={} plan={fp}\ncase,{}\n",
        shard.k,
        shard.n,
        plan.kind,
        plan.cases.len(),
        plan.header
    );
    for (i, lines) in done {
        for l in lines.lines() {
            let _ = writeln!(out, "{i},{l}");
        }
    }
    out
}

/// Prepares `dir` for shards: creates it (with jetflex's marker) or accepts it when it is empty
/// or jetflex's; refuses anything else, touching nothing.
fn open_dir(dir: &Path) -> Result<PathBuf> {
    let marked = || dir.join(MARKER).is_file();
    // The marker is checked again after the scan: another shard's may land while this one
    // reads the directory (found by CI: the scan met `.jetflex` half-way through).
    if !marked() && !only_shard_files(dir) && !marked() {
        // Empty or absent, or a refusal naming what is there.
        may_replace_dir(dir)?;
    }
    let shards = dir.join("shards");
    std::fs::create_dir_all(&shards).map_err(io(&shards, "cannot create shard directory"))?;
    if !marked() {
        let marker = serde_json::json!({
            "tool": "jetflex",
            "version": env!("CARGO_PKG_VERSION"),
            "command": "jetflex sweep --shard",
            "files": {},
            "dirs": ["shards"],
        });
        write_atomic(&dir.join(MARKER), format!("{marker:#}\n").as_bytes())?;
    }
    Ok(shards)
}

/// Whether `dir` is absent or holds nothing but what shards write before the marker lands: the
/// shards of an array start at the same moment, so one may find the directory another has just
/// created, with its `shards/` folder and temporary files, before that one's marker is in place. Only
/// jetflex's own names count (`shards/K-of-N.csv`, `shards/cases.csv`, temporary `.…tmp-PID-N`
/// files), and the case list must be jetflex's by its first line.
fn only_shard_files(dir: &Path) -> bool {
    let temp = |n: &str| n.starts_with('.') && n.contains(".tmp-");
    let top = match std::fs::read_dir(dir) {
        Ok(top) => top,
        // Not there (yet): nothing of a user's to protect. Deciding on this same look matters:
        // another shard may create the directory a moment later, with its `shards/` and no
        // marker yet (found by CI: the refusal then read the directory another shard had just
        // made).
        Err(e) => return e.kind() == std::io::ErrorKind::NotFound,
    };
    for e in top.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if temp(&name) {
            continue;
        }
        if name != "shards" || !e.path().is_dir() {
            return false;
        }
        let Ok(inner) = std::fs::read_dir(e.path()) else {
            return false;
        };
        for f in inner.flatten() {
            let n = f.file_name().to_string_lossy().into_owned();
            let ok = temp(&n)
                || (n == "cases.csv"
                    && std::fs::read_to_string(f.path()).is_ok_and(|t| t.starts_with(CASES_HEAD)))
                || (n.contains("-of-")
                    && n.ends_with(".csv")
                    && std::fs::read_to_string(f.path()).is_ok_and(|t| t.starts_with(SHARD_HEAD)));
            if !ok {
                return false;
            }
        }
    }
    true
}

/// What [`run_shard`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardOutcome {
    /// Cases of this shard.
    pub owned: usize,
    /// Of those, found done in the shard file (`--resume`).
    pub resumed: usize,
    /// Of those, run now.
    pub ran: usize,
}

/// Runs shard `shard` of `plan` on `jobs` threads into `dir/shards/K-of-N.csv`, appending each
/// case as it finishes. With `resume`, cases already in that file are kept and skipped;
/// without, the file (if jetflex's) starts afresh. `progress(done, total)` after each case.
pub fn run_shard(
    plan: &Plan,
    shard: Shard,
    resume: bool,
    jobs: usize,
    dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ShardOutcome> {
    let fp = plan.fingerprint();
    let shards = open_dir(dir)?;
    let path = shards.join(shard.file_name());
    let mut done: BTreeMap<usize, String> = BTreeMap::new();
    if path.exists() {
        let old = read_shard(&path)?;
        if resume {
            if old.fingerprint != fp || old.total != plan.cases.len() {
                return Err(shards_error(
                    &path,
                    "was written for another sweep (other scenes, flows, fields or engines): rerun without --resume to start it afresh, or use another --out".into(),
                ));
            }
            done = old
                .cases
                .into_iter()
                .filter(|(i, _)| shard.owns(*i) && *i < plan.cases.len())
                .collect();
        }
    }
    // The case list, for `merge` to name missing cases (identical from every shard).
    let mut cases = format!(
        "{CASES_HEAD} kind={} cases={} plan={fp}\n",
        plan.kind,
        plan.cases.len()
    );
    for (i, c) in plan.cases.iter().enumerate() {
        let _ = writeln!(cases, "{i},{c}");
    }
    let cases_path = shards.join("cases.csv");
    if cases_path.exists()
        && !std::fs::read_to_string(&cases_path).is_ok_and(|t| t.starts_with(CASES_HEAD))
    {
        return Err(Error::NotOurs {
            path: cases_path,
            reason: "exists and is not a case list jetflex wrote".into(),
        });
    }
    write_atomic(&cases_path, cases.as_bytes())?;
    write_atomic(&path, shard_text(plan, &fp, shard, &done).as_bytes())?;

    let todo: Vec<usize> = (0..plan.cases.len())
        .filter(|&i| shard.owns(i) && !done.contains_key(&i))
        .collect();
    let owned = (0..plan.cases.len()).filter(|&i| shard.owns(i)).count();
    let resumed = done.len();
    let total = todo.len();
    let finished = AtomicUsize::new(0);
    let file = Mutex::new(done);
    let pool = super::pool(jobs)?;
    pool.install(|| {
        todo.par_iter().try_for_each(|&i| -> Result<()> {
            crate::interrupt::check()?;
            let lines = (plan.run)(i)?;
            let mut done = file.lock().expect("no shard writer panicked");
            done.insert(i, lines);
            write_atomic(&path, shard_text(plan, &fp, shard, &done).as_bytes())?;
            drop(done);
            progress(finished.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(())
        })
    })?;
    Ok(ShardOutcome {
        owned,
        resumed,
        ran: total,
    })
}

/// The shards of `dir` merged: the sweep's kind and its `sweep.csv` text. Fails, naming the cases
/// and the shards, when a case is missing or done twice, or shards of different sweeps are mixed.
pub fn merge(dir: &Path) -> Result<(String, String)> {
    let shards = dir.join("shards");
    let cases_path = shards.join("cases.csv");
    let cases_text = std::fs::read_to_string(&cases_path).map_err(|source| Error::Io {
        path: cases_path.clone(),
        action: crate::error::READ_INPUT,
        source,
    })?;
    let mut lines = cases_text.lines();
    let head = lines.next().unwrap_or("");
    if !head.starts_with(CASES_HEAD) {
        return Err(shards_error(
            &cases_path,
            "is not a jetflex case list".into(),
        ));
    }
    let fp = head
        .split_whitespace()
        .find_map(|w| w.strip_prefix("plan="))
        .unwrap_or("")
        .to_string();
    let described: Vec<String> = lines
        .map(|l| l.split_once(',').map_or(l, |(_, d)| d).to_string())
        .collect();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&shards)
        .map_err(io(&shards, "cannot read shard directory"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.contains("-of-") && n.ends_with(".csv"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(shards_error(
            &shards,
            "holds no shard files (K-of-N.csv): run `jetflex sweep … --shard K/N --out DIR` first"
                .into(),
        ));
    }
    let mut kind = String::new();
    let mut header = String::new();
    let mut all: BTreeMap<usize, (String, PathBuf)> = BTreeMap::new();
    let name = |p: &Path| {
        p.file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned())
    };
    for f in &files {
        let s = read_shard(f)?;
        if s.fingerprint != fp || s.total != described.len() {
            return Err(shards_error(
                f,
                format!(
                    "belongs to another sweep than {} (plan {} against {fp}): move it away and merge again",
                    cases_path.display(),
                    s.fingerprint
                ),
            ));
        }
        if let Some(i) = s.repeated.first() {
            return Err(shards_error(
                f,
                format!("holds case {i} ({}) twice", described[*i]),
            ));
        }
        kind = s.kind.clone();
        header = std::fs::read_to_string(f)
            .ok()
            .and_then(|t| {
                t.lines()
                    .nth(1)
                    .map(|h| h.trim_start_matches("case,").to_string())
            })
            .unwrap_or_default();
        for (i, lines) in s.cases {
            if let Some((_, other)) = all.get(&i) {
                return Err(shards_error(
                    f,
                    format!(
                        "case {i} ({}) is in both {} and {}: each case must be in one shard (were shards of different N mixed?)",
                        described.get(i).map_or("?", String::as_str),
                        name(other),
                        name(f)
                    ),
                ));
            }
            all.insert(i, (lines, f.clone()));
        }
    }
    let missing: Vec<usize> = (0..described.len())
        .filter(|i| !all.contains_key(i))
        .collect();
    if !missing.is_empty() {
        let n = files
            .iter()
            .filter_map(|f| {
                let n = name(f);
                n.trim_end_matches(".csv")
                    .split("-of-")
                    .nth(1)?
                    .parse::<usize>()
                    .ok()
            })
            .next()
            .unwrap_or(1);
        let list: Vec<String> = missing
            .iter()
            .take(5)
            .map(|&i| format!("case {i} ({}) of shard {}/{n}", described[i], i % n + 1))
            .collect();
        return Err(shards_error(
            &shards,
            format!(
                "{} of {} cases missing: {}{}: rerun those shards with --resume, then merge again",
                missing.len(),
                described.len(),
                list.join(", "),
                if missing.len() > 5 { ", …" } else { "" }
            ),
        ));
    }
    let mut csv = header + "\n";
    for (lines, _) in all.values() {
        csv.push_str(lines);
    }
    Ok((kind, csv))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| vars.iter().find(|v| v.0 == k).map(|v| v.1.to_string())
    }

    #[test]
    fn shards_are_disjoint_and_cover_every_case() {
        for n in [1, 3, 7] {
            let mut seen = vec![0; 50];
            for k in 1..=n {
                let s = Shard::parse(&format!("{k}/{n}"), env(&[])).unwrap();
                for (i, c) in seen.iter_mut().enumerate() {
                    *c += usize::from(s.owns(i));
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "N = {n}: {seen:?}");
        }
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", ""] {
            assert!(Shard::parse(bad, env(&[])).is_err(), "{bad}");
        }
    }

    #[test]
    fn auto_reads_any_slurm_array() {
        // --array=0-3
        let v = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(Shard::parse("auto", env(&v)).unwrap(), Shard { k: 3, n: 4 });
        // --array=10-16:3 → tasks 10, 13, 16
        let v = [
            ("SLURM_ARRAY_TASK_ID", "16"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_STEP", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(Shard::parse("auto", env(&v)).unwrap(), Shard { k: 3, n: 3 });
        let e = Shard::parse("auto", env(&v[1..])).unwrap_err().to_string();
        assert!(
            e.contains("SLURM_ARRAY_TASK_ID") && e.contains("sbatch"),
            "{e}"
        );
        let e = Shard::parse("auto", env(&[])).unwrap_err().to_string();
        for var in SLURM_VARS {
            assert!(e.contains(var), "{e}");
        }
    }
}
