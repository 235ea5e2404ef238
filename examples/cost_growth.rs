//! How jetflex's cost grows (the manual's "Benchmarks", "How cost grows"): physics time per
//! simulated second against the number of actuators on one supply (12–192 Model D × 10
//! segments) and against the segments of one actuator (4–64, chain and beam); a flow sweep's
//! wall time against `--jobs`; a design search's evaluations per second against its `--jobs`. Each series' exponent is the least-squares slope of log time against log size.
//! Wall-clock times on this machine, the median of `REPEATS` runs, alternating the sizes.
//! Writes `cost_growth.png` (physics) and `cost_parallel.png` (sweep and design) with `.svg`s.
//!
//! `cargo run --release --example cost_growth -- screenshots` (about 4 minutes on 2 cores;
//! the sweep and design rows run the release CLI, so build it first)

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use jetflex::plot::{ErrorSeries, ErrorVsSegments, save};
use jetflex::scene::{Overrides, Scene};

const REPEATS: usize = 3;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `n` Model D actuators of `segments` each, 20 mm apart, bending in their own horizontal
/// planes, on one supply of 60 L/min per actuator.
fn stack(n: usize, segments: usize, model: &str, duration: f64) -> Scene {
    let mut src = format!("[sim]\nduration = {duration}\n");
    let names: Vec<String> = (0..n).map(|i| format!("\"a{i}\"")).collect();
    src += &format!(
        "[[supply]]\nflow_lpm = {}\nactuators = [{}]\n",
        60.0 * n as f64,
        names.join(", ")
    );
    for i in 0..n {
        src += &format!(
            "[[actuator]]\nname = \"a{i}\"\npreset = \"D\"\nmodel = \"{model}\"\nsegments = {segments}\n\
             initial_angle_deg = {}\nbase_mm = [0.0, {}, 0.0]\n",
            if i % 2 == 0 { 57.3 } else { -57.3 },
            20.0 + 20.0 * i as f64
        );
    }
    Scene::parse(Path::new("stack.toml"), &src, &Overrides::default()).expect("a valid scene")
}

/// Seconds of wall time per simulated second (no frames).
fn physics(scene: &Scene) -> f64 {
    let t = Instant::now();
    jetflex::run::simulate(scene, false, &mut |_, _| {}).expect("a run");
    t.elapsed().as_secs_f64() / scene.sim.duration
}

/// Runs the release CLI with `args` (and `env`), returning its wall time (s).
fn cli(args: &[&str], env: &[(&str, &str)]) -> f64 {
    let bin = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release/jetflex");
    let t = Instant::now();
    let out = Command::new(&bin)
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("the release CLI (cargo build --release first)");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    t.elapsed().as_secs_f64()
}

/// Measures `f` at each size, `REPEATS` rounds over all sizes in turn; the medians.
fn measure(sizes: &[usize], mut f: impl FnMut(usize) -> f64) -> Vec<(f64, f64)> {
    let mut samples = vec![Vec::new(); sizes.len()];
    for _ in 0..REPEATS {
        for (k, &n) in sizes.iter().enumerate() {
            samples[k].push(f(n));
        }
    }
    sizes
        .iter()
        .zip(samples)
        .map(|(&n, s)| (n as f64, median(s)))
        .collect()
}

/// Prints one table row and returns it as a figure's series in palette colour `color`.
fn row(label: &str, unit: &str, pts: &[(f64, f64)], color: usize, dashed: bool) -> ErrorSeries {
    let s = ErrorSeries {
        label: label.into(),
        points: pts.to_vec(),
        color,
        dashed,
    };
    let cells: Vec<String> = pts.iter().map(|(n, t)| format!("{n:.0}: {t:.4}")).collect();
    println!(
        "| {label} | {} | {unit} | {:.2} |",
        cells.join(", "),
        s.slope()
    );
    s
}

fn main() {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "screenshots".into()),
    );
    std::fs::create_dir_all(&dir).expect("the output folder");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("{threads} hardware threads");
    println!("| series | size: value | unit | exponent |");
    println!("| --- | --- | --- | --- |");
    let mut series = Vec::new();
    let mut parallel = Vec::new();

    let actuators = measure(&[12, 24, 48, 96, 192], |n| {
        physics(&stack(n, 10, "chain", 2.0))
    });
    series.push(row(
        "actuators (Model D chain, N = 10, one supply)",
        "s per simulated s",
        &actuators,
        0,
        false,
    ));

    for (k, model) in ["chain", "beam"].into_iter().enumerate() {
        let pts = measure(&[4, 8, 16, 32, 64], |n| physics(&stack(1, n, model, 10.0)));
        series.push(row(
            &format!("segments of one Model D {model}"),
            "s per simulated s",
            &pts,
            1 + k,
            true,
        ));
    }

    let scratch = tempfile::tempdir().expect("a scratch folder");
    let tmp = scratch.path();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/model_d.toml");
    let scene = scene.to_str().expect("a UTF-8 path");
    let mut round = 0;
    let sweep = measure(&[1, 2], |jobs| {
        round += 1;
        let out = tmp.join(format!("sweep{round}"));
        let j = jobs.to_string();
        cli(
            &[
                "sweep",
                scene,
                "--flow",
                "20:60:4",
                "--engine",
                "rapier",
                "--jobs",
                &j,
                "--out",
                out.to_str().unwrap(),
            ],
            &[],
        )
    });
    parallel.push(row(
        "flow sweep of Model D (11 runs of 10 s) against --jobs",
        "s wall",
        &sweep,
        3,
        false,
    ));

    let walker = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/walker60.toml");
    let walker = walker.to_str().expect("a UTF-8 path");
    let budget = 12;
    let design = measure(&[1, 2], |threads| {
        round += 1;
        let out = tmp.join(format!("design{round}"));
        let t = cli(
            &[
                "design",
                "gait",
                walker,
                "--vary",
                "supply[0].flow_lpm=100:120",
                "--budget",
                &budget.to_string(),
                "--population",
                "6",
                "--duration",
                "2",
                "--jobs",
                &threads.to_string(),
                "--out",
                out.to_str().unwrap(),
            ],
            &[],
        );
        budget as f64 / t
    });
    parallel.push(row(
        "design search of walker60 (12 candidates of 2 s) against --jobs",
        "evaluations per s",
        &design,
        4,
        false,
    ));

    let fig = ErrorVsSegments {
        x_label: "actuators, or segments N".into(),
        y_label: "wall s per simulated s".into(),
        series,
        legend_lower_right: true,
    };
    save(&fig, &dir, "cost_growth").expect("the figure");
    let fig = ErrorVsSegments {
        x_label: "--jobs".into(),
        y_label: "sweep wall s; design evaluations/s".into(),
        series: parallel,
        legend_lower_right: false,
    };
    save(&fig, &dir, "cost_parallel").expect("the figure");
    println!("→ {}", dir.display());
}
