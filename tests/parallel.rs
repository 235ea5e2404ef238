//! Contract: a scene split into independent Rapier worlds (parts that cannot touch) gives the
//! same trace bytes whatever the number of threads stepping them, and its actuators behave as
//! they do alone: each of array12's twelve worlds matches a lone Model A run bit for bit.

use crate::common::{load, scene};
use jetflex::physics::Sim;
use jetflex::run::simulate;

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
    assert_eq!(Sim::new(&s).world_count(), 12, "twelve independent worlds");
    let one = on_threads(1, || simulate(&s, true, &mut |_, _| {}).unwrap());
    let two = on_threads(2, || simulate(&s, true, &mut |_, _| {}).unwrap());
    let three = on_threads(3, || simulate(&s, true, &mut |_, _| {}).unwrap());
    assert_eq!(one.trace.to_csv(), two.trace.to_csv());
    assert_eq!(one.trace.to_csv(), three.trace.to_csv());
    assert_eq!(one.frames, two.frames);
}

#[test]
fn an_actuator_in_its_own_world_is_the_actuator_alone() {
    // array12's first actuator is a Model A chain at 60 L/min (a 720 L/min supply split 12
    // ways), bent +1 rad: the same as scenes/model_a.toml at 60 L/min, whose base is at the same
    // place. Split into its own world, it must not feel its eleven neighbours at all.
    let arr = load(&scene("array12.toml"), None, None, Some(1.0));
    let alone = load(&scene("model_a.toml"), Some(8), Some(60.0), Some(1.0));
    assert_eq!(arr.actuators[0].base, alone.actuators[0].base);
    let a = simulate(&arr, false, &mut |_, _| {}).unwrap();
    let b = simulate(&alone, false, &mut |_, _| {}).unwrap();
    assert_eq!(a.trace.theta[0], b.trace.theta[0]);
    assert_eq!(a.trace.tip[0], b.trace.tip[0]);
}
