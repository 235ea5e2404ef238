//! Contract (first part of the multi-actuator rigs): a supply's manifold splits its flow by
//! weights, the twelve-actuator array of Figs. 13–14 runs every actuator at the flow it was given
//! and at the single actuator's frequency, a scheduled supply changes the flow over time, and bad
//! supplies are clear errors.

use std::path::Path;

use crate::common::{load, root};
use jetflex::actuator::m3s_to_lpm;
use jetflex::physics::Sim;
use jetflex::run::simulate;
use jetflex::scene::{Overrides, Scene};

#[test]
fn array12_runs_every_actuator_at_its_share_and_the_single_frequency() {
    let s = load(&root().join("scenes/array12.toml"), None, None, Some(5.0));
    assert_eq!(s.actuators.len(), 12);
    let total: f64 = s.actuators.iter().map(|a| m3s_to_lpm(a.flow)).sum();
    assert!(
        (total - m3s_to_lpm(s.supplies[0].flow_at(0.0))).abs() < 1e-9,
        "q_i sum to the supply: {total}"
    );
    let run = simulate(&s, false, &mut |_, _| {}).unwrap();
    // The single-actuator reference: the array's first actuator alone, at its flow.
    let q = m3s_to_lpm(s.actuators[0].flow);
    let mut single = s
        .with_overrides(&Overrides {
            flow_lpm: Some(q),
            ..Default::default()
        })
        .unwrap();
    single.actuators.truncate(1);
    let f1 = simulate(&single, false, &mut |_, _| {})
        .unwrap()
        .oscillations[0]
        .frequency_hz
        .unwrap();
    for (a, o) in s.actuators.iter().zip(&run.oscillations) {
        assert!(
            (m3s_to_lpm(a.flow) - 60.0).abs() < 1e-9,
            "{}: equal weights give 60 L/min",
            a.name
        );
        assert!(o.sustained.is_yes(), "{} does not sustain", a.name);
        let f = o.frequency_hz.unwrap();
        assert!(
            ((f - f1) / f1).abs() < 0.05,
            "{}: {f} Hz vs single {f1} Hz",
            a.name
        );
    }
}

fn scene(src: &str) -> jetflex::Result<Scene> {
    Scene::parse(Path::new("rig.toml"), src, &Overrides::default())
}

const TWO: &str = "[[actuator]]\nname = \"a\"\npreset = \"D\"\n[[actuator]]\nname = \"b\"\npreset = \"D\"\nbase_mm = [0.0, 40.0, 0.0]\n";

#[test]
fn weights_split_the_flow() {
    let s = scene(&format!(
        "{TWO}[[supply]]\nflow_lpm = 90\nactuators = [\"a\", \"b\"]\nweights = [1.0, 2.0]\n"
    ))
    .unwrap();
    assert!((m3s_to_lpm(s.actuators[0].flow) - 30.0).abs() < 1e-9);
    assert!((m3s_to_lpm(s.actuators[1].flow) - 60.0).abs() < 1e-9);
}

#[test]
fn a_scheduled_supply_ramps_the_flow() {
    let s = scene(&format!("{TWO}[sim]\nduration = 1.0\n[[supply]]\nschedule = [[0.0, 0.0], [1.0, 120.0]]\nactuators = [\"a\", \"b\"]\n")).unwrap();
    let mut sim = Sim::new(&s);
    while sim.time() < 0.5 - 0.25 * sim.dt() {
        sim.step().unwrap();
    }
    // t = 0.5 s: half of 120 L/min, split in two.
    assert!(
        (m3s_to_lpm(sim.flow(0)) - 30.0).abs() < 0.1,
        "{}",
        m3s_to_lpm(sim.flow(0))
    );
    let mut rod = s.clone();
    rod.sim.engine = jetflex::scene::Engine::Rod;
    let e = simulate(&rod, false, &mut |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("constant flows"), "{e}");
}

#[test]
fn bad_supplies_name_the_field_and_line() {
    for (supply, field, needle) in [
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"zz\"]\n",
            "supply[0].actuators",
            "`zz`",
        ),
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"b\"]\nweights = [1.0, -1.0]\n",
            "supply[0].weights",
            "≥ 0",
        ),
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"b\"]\nweights = [0.0, 0.0]\n",
            "supply[0].weights",
            "all zero",
        ),
        (
            "[[supply]]\nschedule = [[0.0, 10.0], [2.0, 20.0], [2.0, 30.0]]\nactuators = [\"a\", \"b\"]\n",
            "supply[0].schedule",
            "strictly increasing",
        ),
        (
            "[[supply]]\nflow_lpm = 60\nactuators = [\"a\", \"a\"]\n",
            "supply[0].actuators",
            "fed twice",
        ),
    ] {
        let src = format!("{TWO}{supply}");
        let e = scene(&src).unwrap_err().to_string();
        assert!(
            e.contains(&format!("field `{field}`")) && e.contains(needle),
            "{e}"
        );
        assert!(e.starts_with("rig.toml:"), "names file and line: {e}");
    }
    let e = scene(&format!(
        "{TWO}[[supply]]\nflow_lpm = 60\nactuators = [\"a\"]\n"
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("actuator[1].flow_lpm") && e.contains("missing"),
        "{e}"
    );
    let e = scene("[[actuator]]\nname = \"a\"\npreset = \"D\"\nflow_lpm = 60\n[[supply]]\nflow_lpm = 60\nactuators = [\"a\"]\n").unwrap_err().to_string();
    assert!(
        e.contains("actuator[0].flow_lpm") && e.contains("supply"),
        "{e}"
    );
}

/// `scene` reflected through the plane x = 0: positions and directions mirrored. A reflection
/// flips cross products, so the bending normal is −R·n to keep each lateral direction R·b and
/// every initial bend the mirror image of the original.
fn mirrored(mut s: Scene) -> Scene {
    let r = |v: glam::DVec3| glam::DVec3::new(-v.x, v.y, v.z);
    for a in &mut s.actuators {
        a.base = r(a.base);
        a.axis = r(a.axis);
        a.normal = -r(a.normal);
    }
    for b in &mut s.solids {
        assert_eq!(
            b.rotation,
            glam::DQuat::IDENTITY,
            "the bundled rigs start unrotated"
        );
        b.position = r(b.position);
    }
    s
}

fn displacement_x(s: &Scene, solid: usize) -> f64 {
    let run = simulate(s, false, &mut |_, _| {}).unwrap();
    let p = &run.trace.solid_pos[solid];
    (p[p.len() - 1].x - p[0].x) * 1e3
}

#[test]
fn walker4_crawls_forward_and_its_mirror_image_backward() {
    let s = load(&root().join("scenes/walker4.toml"), None, None, Some(5.0));
    // A tenth of the 100 mm body length in 5 s.
    let body = 100.0;
    let dx = displacement_x(&s, 0);
    assert!(dx > 0.1 * body, "forward {dx} mm in 5 s");
    let back = displacement_x(&mirrored(s), 0);
    assert!(back < -0.1 * body, "mirrored: {back} mm");
    // A mirror image moves by the same amount (to float-level differences in the solver).
    assert!(((dx + back) / dx).abs() < 0.1, "{dx} vs {back}");
}

#[test]
fn conveyor_carries_the_box_forward_and_not_with_the_air_off() {
    let s = load(&root().join("scenes/conveyor.toml"), None, None, Some(1.0));
    let dx = displacement_x(&s, 0);
    // Well beyond settling (below): at least one actuator pitch (25 mm) in 1 s.
    assert!(dx > 25.0, "box moved {dx} mm");
    let back = displacement_x(&mirrored(s.clone()), 0);
    assert!(back < -25.0, "leaning the other way: {back} mm");
    // Air off, actuators at rest (released from their 40° start bends they would ring down
    // freely for about a second and shake the box along just the same): the box only settles.
    let mut off = s
        .with_overrides(&Overrides {
            flow_lpm: Some(0.0),
            ..Default::default()
        })
        .unwrap();
    off.actuators.iter_mut().for_each(|a| a.initial_angle = 0.0);
    let still = displacement_x(&off, 0);
    assert!(still.abs() < 2.0, "air off: box moved {still} mm");
}

#[test]
fn an_actuator_on_a_heavy_free_body_matches_its_fixed_base() {
    // 10 kg block on the ground: the mount barely moves, so the leg is the fixed-base chain.
    let src = "[sim]\nduration = 4.0\n[ground]\n[[body]]\nname = \"block\"\nsize_mm = [100.0, 40.0, 100.0]\nmass_g = 10000.0\nposition_mm = [0.0, 20.0, 0.0]\n[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 60\nbody = \"block\"\nbase_mm = [50.0, 0.0, 0.0]\n";
    let mounted = scene(src).unwrap();
    assert_eq!(mounted.actuators[0].mount, Some(0));
    let fixed = scene("[sim]\nduration = 4.0\n[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [50.0, 20.0, 0.0]\n").unwrap();
    let f = |s: &Scene| {
        simulate(s, false, &mut |_, _| {}).unwrap().oscillations[0]
            .frequency_hz
            .unwrap()
    };
    let (fm, ff) = (f(&mounted), f(&fixed));
    assert!(
        ((fm - ff) / ff).abs() < 0.005,
        "mounted {fm} Hz, fixed {ff} Hz"
    );
}

fn rig_error(src: &str) -> String {
    scene(src).unwrap_err().to_string()
}

const BODY: &str = "[ground]\n[[body]]\nname = \"chassis\"\nsize_mm = [100.0, 20.0, 40.0]\nmass_g = 30.0\nposition_mm = [0.0, 10.0, 0.0]\n";

#[test]
fn rig_mistakes_are_one_line_errors_naming_the_field() {
    let leg = |body: &str, base: &str| {
        format!(
            "[[actuator]]\nname = \"l\"\npreset = \"A\"\nflow_lpm = 60\nbody = \"{body}\"\nbase_mm = {base}\naxis = [0.0, 0.0, 1.0]\n"
        )
    };
    let e = rig_error(&format!("{BODY}{}", leg("chasis", "[0.0, 0.0, 20.0]")));
    assert!(
        e.contains("actuator[0].body")
            && e.contains("chasis")
            && e.contains("chassis")
            && e.contains("rig.toml:"),
        "{e}"
    );
    let e = rig_error(&format!(
        "{BODY}[[object]]\nname = \"box\"\nsize_mm = [10.0, 10.0, 10.0]\nmass_g = 5.0\nposition_mm = [0.0, 50.0, 0.0]\n{}",
        leg("box", "[0.0, 0.0, 20.0]")
    ));
    assert!(
        e.contains("actuator[0].body") && e.contains("[[object]]"),
        "{e}"
    );
    // A box inside the chassis.
    let e = rig_error(&format!(
        "{BODY}[[object]]\nname = \"box\"\nsize_mm = [10.0, 10.0, 10.0]\nmass_g = 5.0\nposition_mm = [20.0, 12.0, 0.0]\n{}",
        leg("chassis", "[0.0, 0.0, 20.0]")
    ));
    assert!(
        e.contains("object[0].position_mm")
            && e.contains("overlaps body `chassis`")
            && e.contains("rig.toml:"),
        "{e}"
    );
    // A leg that starts in the ground (pointing down from a body resting on it).
    let e = rig_error(&format!(
        "{BODY}[[actuator]]\nname = \"l\"\npreset = \"A\"\nflow_lpm = 60\nbody = \"chassis\"\nbase_mm = [0.0, -10.0, 0.0]\naxis = [0.0, -1.0, 0.0]\nbend_normal = [0.0, 0.0, 1.0]\n"
    ));
    assert!(
        e.contains("actuator[0].base_mm") && e.contains("below the ground"),
        "{e}"
    );
    // Two fixed actuators crossing each other.
    let e = rig_error(
        "[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 60\n[[actuator]]\nname = \"b\"\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 0.0, 5.0]\n",
    );
    assert!(
        e.contains("actuator[1].base_mm") && e.contains("overlaps actuator `a`"),
        "{e}"
    );
    // Shapes and masses.
    let e = rig_error(
        "[[body]]\nshape = \"sphere\"\nradius_mm = 5.0\nmass_g = 1.0\nposition_mm = [0.0, 0.0, 0.0]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n",
    );
    assert!(e.contains("body[0].shape") && e.contains("capsule"), "{e}");
    let e = rig_error(
        "[[object]]\nsize_mm = [10.0, 10.0, 10.0]\nposition_mm = [0.0, 0.0, 0.0]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n",
    );
    assert!(e.contains("object[0].mass_g") && e.contains("grams"), "{e}");
    let e = rig_error(
        "[[object]]\nsize_mm = [10.0, -1.0, 10.0]\nmass_g = 1.0\nposition_mm = [0.0, 0.0, 0.0]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n",
    );
    assert!(e.contains("object[0].size_mm"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn the_rod_engine_refuses_free_bodies() {
    let s = scene(&format!("{BODY}[sim]\nengine = \"rod\"\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0.0, 100.0, 0.0]\n")).unwrap();
    let e = simulate(&s, false, &mut |_, _| {}).unwrap_err().to_string();
    assert!(e.contains("sim.engine") && e.contains("rapier"), "{e}");
}
