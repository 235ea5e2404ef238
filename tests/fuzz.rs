//! Contract: no scene text makes jetflex panic or hang. Property-based fuzzing on stable Rust
//! (proptest): the bundled scenes mutated at the TOML level (keys dropped, duplicated, retyped,
//! extreme numbers, NaN/inf, huge arrays, deep nesting, unknown keys, truncation, random bytes
//! and non-UTF-8). Every case either loads (and then simulates a few steps without panicking)
//! or is rejected as bad input with a one-line message naming the file; a subset goes through
//! the real binary, which must exit 0 or 2 with one `error:` line.
//!
//! `JETFLEX_FUZZ_CASES` sets the case count (default 2000, as in CI) and `JETFLEX_FUZZ_SEED`
//! the seed (default fixed, so that CI is repeatable; vary it to explore).

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use toml_edit::{DocumentMut, Item, Value};

use crate::common::root;

/// The bundled scenes' text, by file name.
fn bundled() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// A step into a TOML document: a key of a table or an index into an array (of tables).
#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Every path to a value in `doc` (tables and arrays included), depth first.
fn paths(doc: &DocumentMut) -> Vec<Vec<Seg>> {
    fn item(it: &Item, at: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
        match it {
            Item::Table(t) => {
                for (k, v) in t.iter() {
                    at.push(Seg::Key(k.to_string()));
                    out.push(at.clone());
                    item(v, at, out);
                    at.pop();
                }
            }
            Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    at.push(Seg::Index(i));
                    out.push(at.clone());
                    for (k, v) in t.iter() {
                        at.push(Seg::Key(k.to_string()));
                        out.push(at.clone());
                        item(v, at, out);
                        at.pop();
                    }
                    at.pop();
                }
            }
            Item::Value(v) => value(v, at, out),
            Item::None => {}
        }
    }
    fn value(v: &Value, at: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
        match v {
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    at.push(Seg::Index(i));
                    out.push(at.clone());
                    value(x, at, out);
                    at.pop();
                }
            }
            Value::InlineTable(t) => {
                for (k, x) in t.iter() {
                    at.push(Seg::Key(k.to_string()));
                    out.push(at.clone());
                    value(x, at, out);
                    at.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    item(doc.as_item(), &mut Vec::new(), &mut out);
    out
}

/// A place in a document: an item, a table of an array of tables (`[[actuator]]`), or a value
/// inside an inline array or table.
enum Slot<'a> {
    Item(&'a mut Item),
    Tab(&'a mut toml_edit::Table),
    Value(&'a mut Value),
}

fn slot<'a>(doc: &'a mut DocumentMut, path: &[Seg]) -> Option<Slot<'a>> {
    let mut cur = Slot::Item(doc.as_item_mut());
    for seg in path {
        cur = match (cur, seg) {
            (Slot::Item(Item::Table(t)) | Slot::Tab(t), Seg::Key(k)) => Slot::Item(t.get_mut(k)?),
            (Slot::Item(Item::ArrayOfTables(a)), Seg::Index(i)) => Slot::Tab(a.get_mut(*i)?),
            (Slot::Item(Item::Value(v)) | Slot::Value(v), seg) => match (v, seg) {
                (Value::Array(a), Seg::Index(i)) => Slot::Value(a.get_mut(*i)?),
                (Value::InlineTable(t), Seg::Key(k)) => Slot::Value(t.get_mut(k)?),
                _ => return None,
            },
            _ => return None,
        };
    }
    Some(cur)
}

/// The values a retyped field gets: extreme numbers, NaN/inf, other types.
fn pool(k: usize) -> Value {
    let f = |x: f64| Value::from(x);
    match k % 32 {
        0 => f(0.0),
        1 => f(-0.0),
        2 => f(1e308),
        3 => f(-1e308),
        4 => f(5e-324),
        5 => f(f64::NAN),
        6 => f(f64::INFINITY),
        7 => f(f64::NEG_INFINITY),
        8 => f(-1.0),
        9 => f(1e9),
        10 => Value::from(0i64),
        11 => Value::from(-1i64),
        12 => Value::from(i64::MAX),
        13 => Value::from(i64::MIN),
        14 => Value::from(65i64),
        15 => Value::from(100_000i64),
        16 => Value::from(""),
        17 => Value::from("lots"),
        18 => Value::from("Ψ"),
        19 => Value::from("x".repeat(100_000)),
        20 => Value::from(true),
        21 => Value::Array(toml_edit::Array::new()),
        22 => Value::from_iter([1.0f64]),
        23 => Value::from_iter([f64::NAN, f64::NAN, f64::NAN]),
        24 => Value::from_iter(["a", "b"]),
        25 => Value::from_iter((0..100_000).map(|i| i as f64)),
        26 => {
            let mut t = toml_edit::InlineTable::new();
            t.insert("x", Value::from(1i64));
            Value::InlineTable(t)
        }
        27 => "1979-05-27T07:32:00Z".parse().unwrap(),
        28 => f(3600.0),
        29 => f(1e-9),
        30 => Value::from_iter([1e308f64, -1e308, 1e308]),
        _ => f(123456.789),
    }
}

/// One mutation, with indices into the document's paths, lines and bytes.
#[derive(Clone, Debug)]
enum Op {
    Drop(usize),
    Retype(usize, usize),
    DuplicateLine(usize),
    UnknownKey(usize),
    DeepNesting(usize, usize),
    Truncate(usize),
    Bytes(usize, Vec<u8>),
    Garbage(Vec<u8>),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => any::<usize>().prop_map(Op::Drop),
        6 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Op::Retype(a, b)),
        2 => any::<usize>().prop_map(Op::DuplicateLine),
        1 => any::<usize>().prop_map(Op::UnknownKey),
        1 => (any::<usize>(), 1usize..100_000).prop_map(|(a, d)| Op::DeepNesting(a, d)),
        1 => any::<usize>().prop_map(Op::Truncate),
        1 => (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(a, b)| Op::Bytes(a, b)),
        1 => proptest::collection::vec(any::<u8>(), 0..512).prop_map(Op::Garbage),
    ]
}

/// Applies `ops` to `text` and returns the mutated bytes.
fn mutate(text: &str, ops: &[Op]) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for o in ops {
        let s = String::from_utf8_lossy(&bytes).into_owned();
        match o {
            Op::DeepNesting(i, depth) => {
                // `key = [[[…1…]]]` or `key = {a = {a = …}}`, `depth` levels, after line `i`:
                // the scene parser sees it as written.
                let deep = if depth % 2 == 0 {
                    format!("{}1{}", "[".repeat(*depth), "]".repeat(*depth))
                } else {
                    format!("{}1{}", "{a = ".repeat(*depth), "}".repeat(*depth))
                };
                let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
                let k = i % (lines.len() + 1);
                lines.insert(k, format!("fuzz_deep = {deep}"));
                bytes = (lines.join("\n") + "\n").into_bytes();
            }
            Op::Drop(i) | Op::Retype(i, _) | Op::UnknownKey(i) => {
                let Ok(mut doc) = s.parse::<DocumentMut>() else {
                    continue;
                };
                let all = paths(&doc);
                if all.is_empty() {
                    continue;
                }
                let path = &all[i % all.len()];
                apply(&mut doc, path, o);
                bytes = doc.to_string().into_bytes();
            }
            Op::DuplicateLine(i) => {
                let lines: Vec<&str> = s.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let k = i % lines.len();
                let mut v: Vec<&str> = lines.clone();
                v.insert(k, lines[k]);
                bytes = (v.join("\n") + "\n").into_bytes();
            }
            Op::Truncate(i) => bytes.truncate(i % (bytes.len() + 1)),
            Op::Bytes(i, b) => {
                let k = i % (bytes.len() + 1);
                bytes.splice(k..k, b.iter().copied());
            }
            Op::Garbage(b) => bytes = b.clone(),
        }
    }
    bytes
}

fn apply(doc: &mut DocumentMut, path: &[Seg], o: &Op) {
    let (parent, last) = path.split_at(path.len() - 1);
    let Some(slot) = slot(doc, parent) else {
        return;
    };
    match (o, slot, &last[0]) {
        (Op::Drop(_), Slot::Item(Item::Table(t)), Seg::Key(k))
        | (Op::Drop(_), Slot::Tab(t), Seg::Key(k)) => {
            t.remove(k);
        }
        (Op::Drop(_), Slot::Item(Item::ArrayOfTables(a)), Seg::Index(i)) => {
            a.remove(*i);
        }
        (
            Op::Drop(_),
            Slot::Item(Item::Value(Value::Array(a))) | Slot::Value(Value::Array(a)),
            Seg::Index(i),
        ) => {
            a.remove(*i);
        }
        (
            Op::Drop(_),
            Slot::Item(Item::Value(Value::InlineTable(t))) | Slot::Value(Value::InlineTable(t)),
            Seg::Key(k),
        ) => {
            t.remove(k);
        }
        (Op::Retype(_, v), s, seg) => set(s, seg, pool(*v)),
        (Op::UnknownKey(_), Slot::Item(Item::Table(t)) | Slot::Tab(t), _) => {
            t.insert("fuzz_unknown", toml_edit::value(1i64));
        }
        _ => {}
    }
}

fn set(s: Slot, seg: &Seg, new: Value) {
    match (s, seg) {
        (Slot::Item(Item::Table(t)) | Slot::Tab(t), Seg::Key(k)) => {
            t.insert(k, Item::Value(new));
        }
        (
            Slot::Item(Item::Value(Value::Array(a))) | Slot::Value(Value::Array(a)),
            Seg::Index(i),
        ) if *i < a.len() => {
            a.replace(*i, new);
        }
        (
            Slot::Item(Item::Value(Value::InlineTable(t))) | Slot::Value(Value::InlineTable(t)),
            Seg::Key(k),
        ) => {
            t.insert(k, new);
        }
        _ => {}
    }
}

/// Cases that loaded and simulated (the rest were rejected).
static LOADED: AtomicUsize = AtomicUsize::new(0);

/// Loads `bytes` as `name` in-process and, when it loads, simulates a few steps.
fn check_in_process(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let outcome = std::panic::catch_unwind(|| {
        let scene = jetflex::scene::Scene::load(&path, &Default::default())?;
        // A few steps: enough to build the world, apply the jets and step, bounded whatever the
        // scene's duration.
        let short = scene.with_overrides(&jetflex::scene::Overrides {
            duration: Some((scene.sim.dt * 20.0).min(scene.sim.duration)),
            ..Default::default()
        })?;
        jetflex::run::simulate(&short, false, &mut |_, _| {}).map(|_| ())
    });
    match outcome {
        Err(_) => Err(TestCaseError::fail(format!(
            "panicked on:\n{}",
            String::from_utf8_lossy(bytes)
        ))),
        Ok(Ok(())) => {
            LOADED.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
        Ok(Err(e)) => {
            let msg = e.to_string();
            prop_assert!(
                e.is_bad_input() || matches!(e, jetflex::Error::Diverged { .. }),
                "not a bad-input error: {msg}"
            );
            prop_assert!(!msg.contains('\n'), "one line: {msg}");
            prop_assert!(msg.contains(name), "names the file: {msg}");
            Ok(())
        }
    }
}

/// Runs `jetflex check` on `bytes`: exit 0 or 2, one error line naming the file, no panic,
/// within a minute.
fn check_binary(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    std::fs::write(dir.join(name), bytes).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_jetflex"))
        .args(["check", name])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read stderr while waiting (a long message must not fill the pipe and stall the child),
    // with a bound on the time.
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let o = match rx.recv_timeout(Duration::from_secs(60)) {
        Ok(o) => o.unwrap(),
        Err(_) => {
            // SAFETY: signalling our own child, which has not been reaped (its waiter is blocked).
            unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
            return Err(TestCaseError::fail("`jetflex check` ran past 60 s"));
        }
    };
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    prop_assert!(!err.contains("panicked"), "{err}");
    match o.status.code() {
        Some(0) => {}
        Some(2) => {
            let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
            prop_assert_eq!(lines.len(), 1, "{}", err);
            prop_assert!(lines[0].contains(name), "{}", lines[0]);
            prop_assert!(
                lines[0].chars().count() <= 2000,
                "a readable line, not {} characters",
                lines[0].chars().count()
            );
        }
        other => prop_assert!(false, "exit {:?}: {}", other, err),
    }
    Ok(())
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn runner(cases: u64) -> TestRunner {
    TestRunner::new(Config {
        cases: cases as u32,
        failure_persistence: None,
        // A failing case is reported as found: shrinking a scene that runs for up to a minute
        // through the binary would take hours.
        max_shrink_iters: 32,
        max_shrink_time: 60_000,
        rng_seed: RngSeed::Fixed(env_number("JETFLEX_FUZZ_SEED", 0x6a65_7466)),
        ..Config::default()
    })
}

#[test]
fn mutated_scenes_load_or_are_rejected_cleanly() {
    let scenes = bundled();
    let tmp = tempfile::tempdir().unwrap();
    let cases = env_number("JETFLEX_FUZZ_CASES", 2000);
    let strategy = (0..scenes.len(), proptest::collection::vec(op(), 1..4));
    runner(cases)
        .run(&strategy, |(k, ops)| {
            let bytes = mutate(&scenes[k].1, &ops);
            check_in_process(tmp.path(), "fuzzed.toml", &bytes)
        })
        .unwrap();
    let loaded = LOADED.load(Ordering::Relaxed);
    eprintln!("fuzz: {cases} cases, {loaded} loaded and simulated, the rest rejected cleanly");
    // The mutations must leave enough scenes valid (about 10% do), or the simulation is never
    // fuzzed.
    assert!(
        loaded as u64 * 20 >= cases,
        "only {loaded} of {cases} loaded"
    );
}

#[test]
fn mutated_scenes_through_the_binary() {
    let scenes = bundled();
    let tmp = tempfile::tempdir().unwrap();
    let cases = (env_number("JETFLEX_FUZZ_CASES", 2000) / 50).max(10);
    let strategy = (0..scenes.len(), proptest::collection::vec(op(), 1..4));
    runner(cases)
        .run(&strategy, |(k, ops)| {
            let bytes = mutate(&scenes[k].1, &ops);
            check_binary(tmp.path(), "fuzzed.toml", &bytes)
        })
        .unwrap();
}
