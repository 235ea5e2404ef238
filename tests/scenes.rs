//! Contract: every bundled scene passes validation and runs 0.5 s with finite, bounded state;
//! the same scene run twice gives identical trace bytes.

use crate::common::{load, root};
use jetflex::run::simulate;

fn bundled() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_bundled_scene_loads_and_runs_one_second_sanely() {
    let scenes = bundled();
    assert!(
        scenes.len() >= 8,
        "model_a … model_d, array12, walker4, walker6, conveyor"
    );
    for path in scenes {
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with('#'),
            "{}: begins with a comment saying where its numbers come from",
            path.display()
        );
        let s = load(&path, None, None, Some(1.0));
        let run = simulate(&s, true, &mut |_, _| {}).unwrap();
        for (i, a) in s.actuators.iter().enumerate() {
            for (k, (&th, tip)) in run.trace.theta[i].iter().zip(&run.trace.tip[i]).enumerate() {
                assert!(
                    th.is_finite() && th.abs() < 1.6,
                    "{}: θ = {th} at sample {k}",
                    path.display()
                );
                // The tip stays within the actuator's reach of its pivot; on a free body the
                // pivot rides at a fixed distance from the body's centre.
                let (centre, reach) = match a.mount {
                    None => (a.base, a.params.length),
                    Some(b) => (
                        run.trace.solid_pos[b][k],
                        a.params.length + (a.base - s.solids[b].position).length(),
                    ),
                };
                assert!(
                    tip.is_finite() && (*tip - centre).length() <= reach * 1.0001,
                    "{}: tip {tip} leaves the actuator's reach",
                    path.display()
                );
            }
        }
        for (i, sol) in s.solids.iter().enumerate() {
            for p in &run.trace.solid_pos[i] {
                assert!(
                    p.is_finite() && (*p - sol.position).length() < 1.0 && p.y > -0.01,
                    "{}: {} at {p} (m) is not finite, above the ground and within 1 m",
                    path.display(),
                    sol.name
                );
            }
        }
        // Frames at the scene's fps over 1 s: t = 0, 1/fps, … up to 1 s.
        assert_eq!(
            run.frames.len(),
            (1.0 * s.render.fps + 1e-9).floor() as usize + 1,
            "{}",
            path.display()
        );
    }
}

#[test]
fn same_scene_twice_gives_identical_trace_bytes() {
    let s = load(&root().join("scenes/model_c.toml"), None, None, Some(2.0));
    let a = simulate(&s, false, &mut |_, _| {}).unwrap().trace.to_csv();
    let b = simulate(&s, false, &mut |_, _| {}).unwrap().trace.to_csv();
    assert!(a.len() > 10_000);
    assert!(a == b, "trace differs between two runs of the same scene");
}

#[test]
fn bundled_models_lie_in_a_horizontal_bending_plane() {
    // The paper's model has no external force: gravity must act along the joints' axes.
    for name in ["model_a", "model_b", "model_c", "model_d"] {
        let s = load(
            &root().join(format!("scenes/{name}.toml")),
            None,
            None,
            None,
        );
        for a in &s.actuators {
            let g = s.sim.gravity;
            let in_plane = (g - a.normal * g.dot(a.normal)).length();
            assert!(
                in_plane < 1e-9,
                "{name}: gravity has {in_plane} m/s² in the bending plane"
            );
            assert_eq!(a.flow, 1.0e-3, "{name}: 60 L/min");
        }
    }
}

#[test]
fn every_bundled_scene_opens_with_a_short_header_that_names_its_manual_page() {
    let summary = std::fs::read_to_string(root().join("docs/src/SUMMARY.md")).unwrap();
    for path in bundled() {
        let text = std::fs::read_to_string(&path).unwrap();
        let header: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
        assert!(
            (1..=15).contains(&header.len()),
            "{}: a {}-line header; at most 15, the rest belongs on its manual page",
            path.display(),
            header.len()
        );
        let joined = header.join(" ");
        let page = joined
            .split("docs/src/")
            .nth(1)
            .and_then(|rest| rest.split(".md").next())
            .unwrap_or_else(|| panic!("{}: the header names no docs/src/ page", path.display()));
        assert!(
            root().join(format!("docs/src/{page}.md")).exists()
                && summary.contains(&format!("({page}.md)")),
            "{}: docs/src/{page}.md is not a page of the manual",
            path.display()
        );
    }
}
