//! Contract: the rod sweep reproduces the paper's qualitative claims — frequency almost
//! independent of flow (max/min < 1.25 over 30–80 L/min outside the stall band), higher for
//! shorter actuators (mean strictly increasing from D to A), no sustained operation inside the
//! 40–50 L/min stall band and sustained just outside it, on the rod and on the Rapier engine
//! (every model); the binary's sweep of a rig writes byte-identical files with `--jobs 1` and
//! `--jobs 2`; a one-field `--vary` sweep draws its gait curve, and its merged shards the same
//! bytes; and inverse design round-trips.

use crate::common::{SCENES, load, scene};
use jetflex::scene::Engine;
use jetflex::sweep::{FlowRange, SweepSpec, run};

fn rod_sweep(files: &[&str], flows: &str) -> Vec<jetflex::sweep::Row> {
    sweep(files, Engine::Rod, 1, None, flows)
}

fn sweep(
    files: &[&str],
    engine: Engine,
    segments: usize,
    duration: Option<f64>,
    flows: &str,
) -> Vec<jetflex::sweep::Row> {
    let spec = SweepSpec {
        scenes: files
            .iter()
            .map(|f| load(&scene(f), None, None, duration))
            .collect(),
        engines: vec![engine],
        segments: vec![segments],
        flows: FlowRange::parse(flows).unwrap().flows(),
        sets: Vec::new(),
    };
    run(&spec, 2, &|_, _| {}).unwrap()
}

#[test]
fn frequency_is_almost_independent_of_flow_and_grows_as_the_actuator_shortens() {
    let rows = rod_sweep(&SCENES, "30:80:2.5");
    let mut means = Vec::new();
    for s in ["model_a", "model_b", "model_c", "model_d"] {
        let f: Vec<f64> = rows
            .iter()
            .filter(|r| r.scene == s && !(40.0..=50.0).contains(&r.case.flow_lpm))
            .map(|r| {
                assert!(
                    r.oscillation.sustained.is_yes(),
                    "{s} at {} L/min",
                    r.case.flow_lpm
                );
                r.oscillation.frequency_hz.unwrap()
            })
            .collect();
        let (lo, hi) = f
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        eprintln!(
            "{s}: {lo:.3}–{hi:.3} Hz over 30–80 L/min, max/min {:.3}",
            hi / lo
        );
        assert!(hi / lo < 1.25, "{s}: max/min = {}", hi / lo);
        means.push(f.iter().sum::<f64>() / f.len() as f64);
    }
    eprintln!("mean frequency A..D: {means:.3?}");
    assert!(
        means.windows(2).all(|w| w[0] > w[1]),
        "A > B > C > D: {means:?}"
    );
}

#[test]
fn stall_band_stops_model_c_inside_and_not_outside() {
    let rows = rod_sweep(&["model_c.toml"], "35:55:10");
    let at = |q: f64| {
        rows.iter()
            .find(|r| r.case.flow_lpm == q)
            .unwrap()
            .oscillation
            .sustained
            .is_yes()
    };
    assert!(at(35.0), "35 L/min sustains");
    assert!(!at(45.0), "45 L/min is inside the 40–50 L/min band");
    assert!(at(55.0), "55 L/min sustains");
}

#[test]
fn stall_band_stops_the_rapier_chains_inside_and_not_outside() {
    // The default engine, N = 4 as in the manual's frequency-vs-flow figure (docs/src/cli.md), 4 s each (the
    // first half is transient; a stalled chain released from its 1 rad bend rings down with
    // ζ ≈ 0.1 in well under the 2 s tail). Just outside the 40–50 L/min band it sustains.
    let rows = sweep(&SCENES, Engine::Rapier, 4, Some(4.0), "38:52:7");
    assert_eq!(rows.len(), 12);
    for r in &rows {
        let o = &r.oscillation;
        let inside = (40.0..=50.0).contains(&r.case.flow_lpm);
        let what = format!("{} Rapier N = 4 at {} L/min", r.scene, r.case.flow_lpm);
        if inside {
            assert!(
                matches!(o.sustained, jetflex::analysis::Sustained::No),
                "{what}: inside the band, got {:?}",
                o.sustained
            );
        } else {
            assert!(o.sustained.is_yes(), "{what}: {:?}", o.sustained);
            assert!(o.frequency_hz.is_some(), "{what}");
        }
    }
}

/// The files a `sweep --vary` of a rig writes, with `jobs` threads.
fn rig_sweep_files(jobs: &str) -> Vec<(String, Vec<u8>)> {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let walker = scene("walker4.toml");
    let o = crate::cli::jetflex(
        tmp.path(),
        &[
            "sweep",
            walker.to_str().unwrap(),
            "--vary",
            "ground.friction=0.1:0.2:0.1",
            "--vary",
            "body[chassis].mass_g=60:90:30",
            "--set",
            "sim.duration=1.0",
            "--jobs",
            jobs,
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", crate::cli::stderr(&o));
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .filter(|(name, _)| name != ".jetflex")
        .collect();
    files.sort();
    files
}

#[test]
fn a_rig_sweep_writes_the_same_bytes_with_one_job_or_two() {
    let one = rig_sweep_files("1");
    let two = rig_sweep_files("2");
    let names: Vec<&str> = one.iter().map(|(n, _)| n.as_str()).collect();
    assert!(
        names.contains(&"sweep.csv") && names.contains(&"gait_map.png"),
        "{names:?}"
    );
    let csv = String::from_utf8_lossy(&one.iter().find(|(n, _)| n == "sweep.csv").unwrap().1)
        .into_owned();
    assert_eq!(csv.lines().count(), 5, "header and 4 cases: {csv}");
    assert_eq!(one.len(), two.len());
    for ((n1, b1), (n2, b2)) in one.iter().zip(&two) {
        assert_eq!(n1, n2);
        assert!(b1 == b2, "{n1} differs between --jobs 1 and --jobs 2");
    }
}

/// `jetflex ARGS` in `dir`, without the Slurm variables of a CI that runs under Slurm; must
/// succeed.
fn jetflex_ok(dir: &std::path::Path, args: &[&str]) {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_jetflex"));
    c.args(args).current_dir(dir);
    for v in crate::sweep_vars() {
        c.env_remove(v);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", crate::cli::stderr(&o));
}

#[test]
fn a_one_field_sweep_draws_its_gait_curve_and_merged_shards_draw_the_same() {
    // walker4 on a 0°, 5° and 10° slope for 0.3 s, each case 2 ways: the speed against the slope
    // with the spread's bars, as gait_map.png/.svg; two shards merged draw the same bytes.
    let tmp = tempfile::tempdir().unwrap();
    let walker = scene("walker4.toml");
    let args = |out: &'static str| {
        vec![
            "sweep",
            walker.to_str().unwrap(),
            "--vary",
            "ground.slope_deg=0:10:5",
            "--set",
            "sim.duration=0.3",
            "--spread",
            "2",
            "--jobs",
            "2",
            "--out",
            out,
        ]
    };
    jetflex_ok(tmp.path(), &args("full"));
    for k in ["1/2", "2/2"] {
        let mut a = args("sharded");
        a.extend(["--shard", k]);
        jetflex_ok(tmp.path(), &a);
    }
    jetflex_ok(tmp.path(), &["merge", "sharded"]);
    let (full, sharded) = (tmp.path().join("full"), tmp.path().join("sharded"));

    let csv = std::fs::read_to_string(full.join("sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |c: &str| header.iter().position(|h| *h == c).unwrap();
    assert_eq!(col("uphill_speed_mm_s"), col("airborne_fraction") + 1);
    assert_eq!(col("climb_mm"), col("airborne_fraction") + 2);
    assert_eq!(col("uphill_speed_mm_s_lo"), col("cost_of_transport_hi") + 1);
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{r:?}");
        // Uphill speed on the slopes only.
        assert_eq!(r[col("uphill_speed_mm_s")].is_empty(), r[0] == "0", "{r:?}");
    }
    let curve = jetflex::sweep::vary::gait_curve_from_csv(&csv).unwrap();
    assert_eq!(curve.x_label, "ground.slope_deg");
    let xs: Vec<f64> = curve.points.iter().map(|p| p.x).collect();
    assert_eq!(xs, [0.0, 5.0, 10.0]);
    assert!(
        curve.points.iter().all(|p| p.bounds_mm_s.is_some()),
        "{curve:?}"
    );

    let png = image::open(full.join("gait_map.png")).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), jetflex::plot::SIZE);
    let first = *png.get_pixel(0, 0);
    let differing = png.pixels().filter(|p| **p != first).count();
    assert!(
        differing > png.len() / 3 / 50,
        "{differing} pixels not the background's"
    );
    // Coloured pixels: the regimes' markers, not only black text on white.
    assert!(png.pixels().any(|p| {
        let [r, g, b] = p.0;
        r.max(g).max(b) - r.min(g).min(b) > 80
    }));
    for name in ["sweep.csv", "gait_map.png", "gait_map.svg"] {
        assert!(
            std::fs::read(full.join(name)).unwrap() == std::fs::read(sharded.join(name)).unwrap(),
            "{name}: merged shards differ from the unsharded sweep"
        );
    }
    // Both directories record the figure as jetflex's: a second merge may replace it.
    for dir in [&full, &sharded] {
        let marker = std::fs::read_to_string(dir.join(".jetflex")).unwrap();
        assert!(
            marker.contains("gait_map.png") && marker.contains("gait_map.svg"),
            "{marker}"
        );
    }
    jetflex_ok(tmp.path(), &["merge", "sharded"]);
}

#[test]
fn design_round_trips_model_b() {
    // Model B's own rod frequency at 60 L/min (from the rod engine on its bundled scene) must
    // design back to 100 mm.
    let mut s = load(&scene("model_b.toml"), None, Some(60.0), None);
    s.sim.engine = Engine::Rod;
    let f = jetflex::run::simulate(&s, false, &mut |_, _| {})
        .unwrap()
        .oscillations[0]
        .frequency_hz
        .unwrap();
    let d = jetflex::design::design(f, 60.0).unwrap();
    eprintln!(
        "target {f:.4} Hz → {:.2} mm ({:.4} Hz)",
        d.length_mm, d.frequency_hz
    );
    assert!((d.length_mm - 100.0).abs() < 3.0, "{} mm", d.length_mm);
    assert!(!d.extrapolated);
    // Outside what 60–180 mm reach: an error that says so.
    let e = jetflex::design::design(50.0, 60.0).unwrap_err().to_string();
    assert!(e.contains("--target-hz") && e.contains("outside"), "{e}");
}
