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
        assert!(o.sustained, "{} does not sustain", a.name);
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
    for _ in 0..1000 {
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
