//! CI builds the crate's dependencies once: `pip install ./python` (maturin, the `jetflex-python`
//! package alone) after `cargo test --release` (jetflex with its dev-dependencies) finds every
//! shared dependency built with the same features, so it compiles only the Python binding (was
//! about 4 minutes of rebuilding everything on 2 cores). This holds while python/Cargo.toml names
//! the features jetflex's dev-dependencies add and the root Cargo.toml's [build-dependencies]
//! names the host features pyo3's macros add; cargo's resolver says whether it still does.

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
fn the_wheel_build_resolves_every_shared_dependency_with_the_tests_features() {
    let tests = features(&["-p", "jetflex", "-e", "features,normal,dev,build"]);
    let wheel = features(&["-p", "jetflex-python", "-e", "features,normal,build"]);
    let differ: Vec<String> = tests
        .iter()
        .filter_map(|(p, f)| {
            let w = wheel.get(p)?;
            (w != f).then(|| format!("{p}: tests {f:?}, wheel {w:?}"))
        })
        .collect();
    assert!(
        tests.len() > 100 && wheel.len() > 100,
        "{} and {} packages",
        tests.len(),
        wheel.len()
    );
    assert!(
        differ.is_empty(),
        "add these features to python/Cargo.toml (or the root's [build-dependencies] for a host \
         crate) so that the wheel reuses the tests' build:\n{}",
        differ.join("\n")
    );
}
