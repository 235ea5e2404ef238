//! The search's journal, `journal.jsonl` in its output directory: a first line naming the
//! search it belongs to (a fingerprint of the scene's text and every setting that changes what
//! is evaluated), then one JSON line per evaluated candidate, keyed by the exact bits of the
//! search point. Rewritten whole (atomically) after every evaluation, so a killed search leaves
//! exactly the candidates it finished. `--resume` replays the same seeded search, taking each
//! journaled candidate's score instead of running it again, so it reaches the result of an
//! uninterrupted search.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::score::Measured;
use crate::error::{Error, Result};
use crate::output::{record_growing_in, write_atomic};

/// The journal's file name.
pub const JOURNAL: &str = "journal.jsonl";

/// The first line's `journal` value.
const KIND: &str = "jetflex design gait";

/// One evaluated candidate.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Entry {
    /// The generation it was sampled in (0-based, counted over restarts).
    pub generation: usize,
    /// The search point, each coordinate's bits in hex: the key a replay finds it by.
    pub x: Vec<String>,
    /// The fields' values it was run with.
    pub values: Vec<f64>,
    /// Its score.
    pub score: f64,
    /// Why it is infeasible (`None`: it was run and scored).
    pub infeasible: Option<String>,
    /// What its members did (feasible candidates).
    pub measured: Option<Measured>,
}

/// The key of search point `x`: each coordinate's bits in hex.
pub fn key(x: &[f64]) -> Vec<String> {
    x.iter().map(|v| format!("{:016x}", v.to_bits())).collect()
}

/// The search point of a key (the inverse of [`key`]).
pub fn point(key: &[String]) -> Vec<f64> {
    key.iter()
        .map(|h| f64::from_bits(u64::from_str_radix(h, 16).unwrap_or(0)))
        .collect()
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Head {
    journal: String,
    fingerprint: String,
}

/// The journal of one search, shared by the threads that evaluate candidates.
pub struct Journal {
    dir: PathBuf,
    head: String,
    entries: Mutex<BTreeMap<Vec<String>, Entry>>,
}

impl Journal {
    /// A new, empty journal for the search `fingerprint` in `dir` (written at once).
    pub fn create(dir: &Path, fingerprint: &str) -> Result<Self> {
        let j = Self {
            dir: dir.to_path_buf(),
            head: head_line(fingerprint),
            entries: Mutex::new(BTreeMap::new()),
        };
        // Its size changes with every write, and a kill may land between a write and a marker's
        // update: the marker knows it by its first line instead (recorded before it exists).
        record_growing_in(dir, JOURNAL, &j.head)?;
        j.write(&j.entries.lock().expect("no journal writer panicked"))?;
        Ok(j)
    }

    /// The journal in `dir`, which must belong to the search `fingerprint`.
    pub fn open(dir: &Path, fingerprint: &str) -> Result<Self> {
        let path = dir.join(JOURNAL);
        let text = std::fs::read_to_string(&path).map_err(|source| Error::Io {
            path: path.clone(),
            action: "cannot read the search's journal (nothing to resume: run without --resume)",
            source,
        })?;
        // The user's --resume does not fit what is there: a bad argument (exit 2).
        let bad = |message: String| Error::BadArgument {
            arg: "--resume",
            message: format!("{}: {message}", path.display()),
        };
        let mut lines = text.lines();
        let head: Head = lines
            .next()
            .and_then(|l| serde_json::from_str(l).ok())
            .filter(|h: &Head| h.journal == KIND)
            .ok_or_else(|| bad("is not a journal jetflex design gait wrote".into()))?;
        if head.fingerprint != fingerprint {
            return Err(bad("was written by another search (another scene text, fields, bounds, objective, seed, spread, duration or population): rerun without --resume to start afresh, or use another --out".into()));
        }
        let mut entries = BTreeMap::new();
        for (n, line) in lines.enumerate() {
            let e: Entry = serde_json::from_str(line)
                .map_err(|e| bad(format!("line {} is not a journal entry: {e}", n + 2)))?;
            entries.insert(e.x.clone(), e);
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            head: head_line(fingerprint),
            entries: Mutex::new(entries),
        })
    }

    /// The journaled entry of search point `x`, if any.
    pub fn get(&self, x: &[String]) -> Option<Entry> {
        self.entries
            .lock()
            .expect("no journal writer panicked")
            .get(x)
            .cloned()
    }

    /// How many candidates are journaled.
    pub fn len(&self) -> usize {
        self.entries
            .lock()
            .expect("no journal writer panicked")
            .len()
    }

    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Adds `e` and rewrites the file.
    pub fn add(&self, e: Entry) -> Result<()> {
        let mut entries = self.entries.lock().expect("no journal writer panicked");
        entries.insert(e.x.clone(), e);
        self.write(&entries)
    }

    /// Every entry, in (generation, key) order.
    pub fn entries(&self) -> Vec<Entry> {
        let mut v: Vec<Entry> = self
            .entries
            .lock()
            .expect("no journal writer panicked")
            .values()
            .cloned()
            .collect();
        v.sort_by(|a, b| (a.generation, &a.x).cmp(&(b.generation, &b.x)));
        v
    }

    fn write(&self, entries: &BTreeMap<Vec<String>, Entry>) -> Result<()> {
        let mut text = self.head.clone();
        let mut sorted: Vec<&Entry> = entries.values().collect();
        sorted.sort_by(|a, b| (a.generation, &a.x).cmp(&(b.generation, &b.x)));
        for e in sorted {
            text.push_str(&serde_json::to_string(e).expect("an entry serialises"));
            text.push('\n');
        }
        write_atomic(&self.dir.join(JOURNAL), text.as_bytes())
    }
}

fn head_line(fingerprint: &str) -> String {
    serde_json::to_string(&Head {
        journal: KIND.into(),
        fingerprint: fingerprint.into(),
    })
    .expect("a head serialises")
        + "\n"
}
