//! Contract: a scene split into independent Rapier worlds (parts that cannot touch; the lone
//! chains that can touch nothing packed into one world per thread) gives the same trace bytes
//! whatever the number of threads stepping them, so whichever chains share a world, and its
//! actuators behave as they do alone: array12's first actuator, in a world with its neighbours or
//! on its own, matches a lone Model A run bit for bit. A blow-up is reported the same way too.

use crate::common::{load, scene};
use jetflex::physics::Sim;
use jetflex::run::simulate;
use jetflex::scene::{Overrides, Scene};

fn on_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn trace_bytes_do_not_depend_on_the_number_of_threads() {
    let s = load(&scene("array12.toml"), None, None, Some(1.0));
    // Twelve chains that can touch nothing, packed into one world per thread (12 = one each).
    for n in [1, 2, 3, 12] {
        assert_eq!(on_threads(n, || Sim::new(&s).world_count()), n);
    }
    let one = on_threads(1, || simulate(&s, true, &mut |_, _| {}).unwrap());
    let two = on_threads(2, || simulate(&s, true, &mut |_, _| {}).unwrap());
    let five = on_threads(5, || simulate(&s, true, &mut |_, _| {}).unwrap());
    let twelve = on_threads(12, || simulate(&s, true, &mut |_, _| {}).unwrap());
    assert_eq!(one.trace.to_csv(), two.trace.to_csv());
    assert_eq!(one.trace.to_csv(), five.trace.to_csv());
    assert_eq!(one.trace.to_csv(), twelve.trace.to_csv());
    assert_eq!(one.frames, two.frames);
}

#[test]
fn a_blow_up_names_the_same_actuator_whatever_the_threads() {
    // `wild1` and `wild2` are the same chain driven at 1000 L/min and blow up at the same step.
    // `wild1` shares a world with `facing` (they can reach each other); `calm` and `wild2` can
    // touch nothing, so on one thread they share a world, which comes first (it holds actuator
    // 0). The earliest failure with the lowest actuator is the one reported: `wild1`, always.
    let src = r#"
[sim]
duration = 0.2
# The two wild chains blow up at the same step only where one solver steps both: `wild1` can
# touch `facing`, so Rapier's multibody steps it, and `wild2` is a lone chain.
chain_solver = "rapier"
[[actuator]]
name = "calm"
preset = "A"
flow_lpm = 60
base_mm = [0, 20, 0]
[[actuator]]
name = "wild1"
preset = "A"
flow_lpm = 1000
base_mm = [0, 60, 0]
[[actuator]]
name = "facing"
preset = "A"
flow_lpm = 60
base_mm = [150, 60, 0]
axis = [-1, 0, 0]
[[actuator]]
name = "wild2"
preset = "A"
flow_lpm = 1000
base_mm = [0, 140, 0]
"#;
    let s = Scene::parse("wild.toml".as_ref(), src, &Overrides::default()).unwrap();
    for n in [1, 2, 4] {
        let (worlds, err) = on_threads(n, || {
            let worlds = Sim::new(&s).world_count();
            (
                worlds,
                simulate(&s, false, &mut |_, _| {}).unwrap_err().to_string(),
            )
        });
        assert_eq!(worlds, if n == 1 { 2 } else { 3 }, "{n} threads");
        assert!(
            err.contains("t = 0.0520 s (actuator `wild1`"),
            "{n} threads: {err}"
        );
    }
}

#[test]
fn an_actuator_that_can_touch_nothing_is_the_actuator_alone() {
    // array12's first actuator is a Model A chain at 60 L/min (a 720 L/min supply split 12
    // ways), bent +1 rad: the same as scenes/model_a.toml at 60 L/min, whose base is at the same
    // place. In its own world or one shared with its neighbours (on one thread, all twelve
    // share one), it must not feel them at all.
    let arr = load(&scene("array12.toml"), None, None, Some(1.0));
    let alone = load(&scene("model_a.toml"), Some(8), Some(60.0), Some(1.0));
    assert_eq!(arr.actuators[0].base, alone.actuators[0].base);
    let b = simulate(&alone, false, &mut |_, _| {}).unwrap();
    for n in [1, 12] {
        let a = on_threads(n, || simulate(&arr, false, &mut |_, _| {}).unwrap());
        assert_eq!(a.trace.theta[0], b.trace.theta[0], "{n} threads");
        assert_eq!(a.trace.tip[0], b.trace.tip[0], "{n} threads");
    }
}
