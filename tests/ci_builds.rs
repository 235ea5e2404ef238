//! CI builds the crate's dependencies once: `cargo build --release --bin jetflex` (the scripts
//! after the tests) and `pip install ./python` (maturin, the `jetflex-python` package alone)
//! after `cargo test --release` (jetflex with its dev-dependencies) find every shared dependency
//! built with the same features, so the first builds nothing and the second only the Python
//! binding (they had rebuilt everything: about 2.5 and 4 minutes on 2 cores). This holds while
//! the root Cargo.toml's [dependencies] name the features the dev-dependencies add and its
//! [build-dependencies] the host features pyo3's macros add; cargo's resolver says whether it
//! still does.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// Each package (name and version, host and target alike) and the sets of features cargo
/// resolves for it when building `args`.
fn features(args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(crate::common::root())
        .args([
            "tree",
            "--offline",
            "--locked",
            "--prefix",
            "none",
            "-f",
            "{p}|{f}",
        ])
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Some((p, f)) = line.split_once('|') else {
            continue;
        };
        let package = p.split(" (").next().unwrap().trim().to_string();
        map.entry(package)
            .or_default()
            .insert(f.replace(" (*)", "").trim().to_string());
    }
    map
}

#[test]
fn the_binary_and_the_wheel_resolve_every_shared_dependency_with_the_tests_features() {
    let tests = features(&["-p", "jetflex", "-e", "features,normal,dev,build"]);
    let builds = [
        (
            "cargo build",
            features(&["-p", "jetflex", "-e", "features,normal,build"]),
        ),
        (
            "the wheel",
            features(&["-p", "jetflex-python", "-e", "features,normal,build"]),
        ),
    ];
    for (what, other) in &builds {
        let differ: Vec<String> = tests
            .iter()
            .filter_map(|(p, f)| {
                let w = other.get(p)?;
                (w != f).then(|| format!("{p}: tests {f:?}, {what} {w:?}"))
            })
            .collect();
        assert!(
            tests.len() > 100 && other.len() > 100,
            "{} and {} packages",
            tests.len(),
            other.len()
        );
        assert!(
            differ.is_empty(),
            "add these features to the root Cargo.toml's [dependencies] (or its \
             [build-dependencies] for a host crate) so that {what} reuses the tests' build:\n{}",
            differ.join("\n")
        );
    }
}
