//! Contract: terrain through the binary, as a user meets it. Every new field of `[ground]` and
//! `[[obstacle]]` that is wrong gets one line naming the file, the field (with its line and
//! column) and the fix, exit 2, and nothing written over; a robot that starts inside terrain
//! is refused naming both. On a slope the gait line and `summary.json` read the motion along
//! the surface and uphill: the climb is the distance travelled times sin θ (straight up the
//! fall line), and turning the whole scene, slope and all, keeps the uphill speed.

use crate::cli::{error_line, jetflex, stderr};
use crate::common::root;

use crate::common::scene_arg as scene;

/// The bundled quadruped with its `[ground]` table replaced by `ground` (and `extra` tables
/// appended), written as `q.toml` in `dir`.
fn quadruped_with(dir: &std::path::Path, ground: &str, extra: &str) -> String {
    let src = std::fs::read_to_string(scene("quadruped.toml")).unwrap();
    let src = src.replace(
        "[ground]\nfriction = 0.5\nrestitution = 0.0\n",
        &format!("{ground}\n"),
    );
    assert!(src.contains(ground.lines().next().unwrap()));
    std::fs::write(dir.join("q.toml"), format!("{src}\n{extra}")).unwrap();
    "q.toml".into()
}

#[test]
fn every_bad_terrain_field_is_one_line_naming_it_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // A directory of the user's, not jetflex's: it must stay as it is.
    std::fs::create_dir(d.join("mine")).unwrap();
    std::fs::write(d.join("mine/notes.txt"), "mine").unwrap();
    let big = image::GrayImage::new(1025, 4);
    big.save(d.join("big.png")).unwrap();
    std::fs::write(d.join("text.png"), "not an image").unwrap();
    let cases: [(&str, &str, &str, &str); 12] = [
        (
            "[ground]\nslope_deg = 75.0",
            "",
            "ground.slope_deg",
            "must be ≥ 0 and < 60°",
        ),
        (
            "[ground]\nuphill = [0.0, 1.0, 0.0]",
            "",
            "ground.uphill",
            "must be a horizontal direction",
        ),
        (
            "[ground]\n[ground.rough]\nrms_mm = 0.5\ncorrelation_mm = 20.0\ncolour = 3",
            "",
            "colour",
            "unknown field",
        ),
        (
            "[ground]\n[ground.rough]\nrms_mm = 0.5\ncorrelation_mm = 1.0\nsize_mm = [5000.0, 100.0]",
            "",
            "ground.rough.size_mm",
            "correlation lengths",
        ),
        (
            "[ground]\n[ground.rough]\nrms_mm = -1.0\ncorrelation_mm = 20.0",
            "",
            "ground.rough.rms_mm",
            "must be > 0",
        ),
        (
            "[ground]\n[ground.heightfield]\npng = \"missing.png\"\nsize_mm = [100.0, 100.0]\nheight_mm = 2.0",
            "",
            "ground.heightfield.png",
            "cannot open",
        ),
        (
            "[ground]\n[ground.heightfield]\npng = \"big.png\"\nsize_mm = [100.0, 100.0]\nheight_mm = 2.0",
            "",
            "ground.heightfield.png",
            "1025×4 pixels",
        ),
        (
            "[ground]\n[ground.heightfield]\npng = \"text.png\"\nsize_mm = [100.0, 100.0]\nheight_mm = 2.0",
            "",
            "ground.heightfield.png",
            "is not a PNG",
        ),
        (
            "[ground]\nslope_deg = 5.0\n[ground.stairs]\nrise_mm = 2.0",
            "",
            "ground.stairs",
            "stands on a horizontal ground",
        ),
        (
            "[ground]\n[ground.stairs]\nrise_mm = 2.0\ncount = 0",
            "",
            "ground.stairs.count",
            "must be 1 to 100 steps",
        ),
        (
            "[ground]",
            "[[obstacle]]\nshape = \"pyramid\"\nposition_mm = [0.0, 0.0, 0.0]",
            "obstacle[0].shape",
            "unknown obstacle shape `pyramid`",
        ),
        (
            "[ground]",
            "[[obstacle]]\nname = \"rock\"\nsize_mm = [30.0, 10.0, 30.0]\nposition_mm = [0.0, 5.0, 0.0]",
            "body[0].position_mm",
            "body `chassis` starts 10.0 mm inside obstacle `rock`",
        ),
    ];
    for (ground, extra, field, says) in cases {
        let q = quadruped_with(d, ground, extra);
        for args in [
            vec!["check", q.as_str()],
            vec!["run", q.as_str(), "--no-render", "--out", "mine"],
        ] {
            let o = jetflex(d, &args);
            let e = error_line(&o);
            assert_eq!(o.status.code(), Some(2), "{ground} {extra}: {}", stderr(&o));
            assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
            assert!(e.starts_with("error: q.toml:"), "{e}");
            assert!(
                e.contains(field) && e.contains(says),
                "{field}, {says}: {e}"
            );
            let names: Vec<_> = std::fs::read_dir(d.join("mine")).unwrap().collect();
            assert_eq!(names.len(), 1, "the user's directory was touched");
        }
    }
    // The line and column of a field that is in the file.
    let q = quadruped_with(d, "[ground]\nslope_deg = 75.0", "");
    let o = jetflex(d, &["check", &q]);
    let line = std::fs::read_to_string(d.join("q.toml"))
        .unwrap()
        .lines()
        .position(|l| l.starts_with("slope_deg"))
        .unwrap()
        + 1;
    assert!(
        error_line(&o).starts_with(&format!("error: q.toml:{line}:1: field `ground.slope_deg`")),
        "{}",
        error_line(&o)
    );
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn on_a_slope_the_motion_is_read_along_the_surface_and_uphill() {
    let tmp = tempfile::tempdir().unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &scene("quadruped_slope.toml"),
            "--no-render",
            "--out",
            "o",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out.lines().find(|l| l.contains("chassis")).unwrap();
    let s = summary(&tmp.path().join("o"));
    let b = &s["rig"]["solids"][0];
    let v = b["mean_speed_mm_s"].as_f64().unwrap();
    let up = b["uphill_speed_mm_s"].as_f64().unwrap();
    assert!(
        line.contains(&format!("uphill {up:.1} mm/s on 3°")),
        "{line}"
    );
    assert_eq!(b["slope_deg"].as_f64().unwrap().round(), 3.0);
    // It walks up the fall line: its speed along its forward axis in the surface is its speed
    // uphill within the cosine of its drift, and it rises by the distance times sin 3°.
    let drift = b["heading_drift_deg"].as_f64().unwrap().to_radians();
    // (41 mm/s at 550 L/min with Ψ by the release law; 134 at 720 L/min on the straight line.)
    assert!(v > 20.0, "it climbs 3°: {v} mm/s");
    assert!(
        (up - v).abs() <= v * (1.0 - drift.cos()) + 0.02 * v,
        "{up} against {v}"
    );
    let d = b["net_displacement_mm"].as_f64().unwrap();
    let climb = b["climb_mm"].as_f64().unwrap();
    let want = d * 3f64.to_radians().sin();
    assert!(
        (climb - want).abs() < 0.03 * want + 0.5,
        "climb {climb} mm against {want} mm"
    );
    let share = b["climb_cost_of_transport"].as_f64().unwrap();
    assert!((share - climb / 5.0 / v).abs() < 1e-9, "{share}");
    // Level ground writes none of the slope's numbers.
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &scene("quadruped.toml"),
            "--no-render",
            "--duration",
            "0.5",
            "--out",
            "f",
        ],
    );
    assert!(o.status.success());
    let b = &summary(&tmp.path().join("f"))["rig"]["solids"][0];
    assert!(
        b.get("uphill_speed_mm_s").is_none() && b.get("slope_deg").is_none(),
        "{b}"
    );
    assert!(b["climb_mm"].as_f64().unwrap().abs() < 1.0);
}

#[test]
fn turning_a_slope_scene_keeps_its_uphill_speed() {
    use jetflex::scene::{Overrides, Scene};
    let base = Scene::load(
        &root().join("scenes/quadruped_slope.toml"),
        &Overrides::default(),
    )
    .unwrap();
    let speeds: Vec<(f64, f64)> = [0.0, 90.0, 225.0]
        .iter()
        .map(|&deg| {
            let rig = crate::common::turned_rig(&base, deg);
            (deg, rig.solids[0].uphill_speed_mm_s.unwrap())
        })
        .collect();
    // Issue 19 held the flat quadruped's speed within 5% over headings. On 3° it climbs at
    // 41 mm/s (550 L/min, Ψ by the release law; it was 134 mm/s at 720 L/min on the straight
    // line, within 1.9% over these headings), and turned by 90° and 225° it is within 4.6%: a
    // slow climb near its limit, held at the 5%.
    for &(deg, v) in &speeds {
        eprintln!("turned {deg}°: {v:.1} mm/s uphill");
        assert!(
            (v - speeds[0].1).abs() <= 0.05 * speeds[0].1,
            "turned {deg}°: {v:.1} mm/s uphill against {:.1}",
            speeds[0].1
        );
    }
}
