//! The free wall as a mechanism (`[actuator.free_wall]`): its split against flow, and the stop
//! band each of Models A–D gets from the one parameter set, on the rod.
//!
//! `cargo run --release --example free_wall`

use jetflex::actuator::{AIR_DENSITY, FreeWall, Preset, lpm_to_m3s, m3s_to_lpm};
use jetflex::rod::start::{FREE_WALL_SCAN_LPM, free_wall_bands};

fn main() {
    let w = FreeWall::default();
    let area = 2.8e-5;
    println!(
        "free wall: K_f = {:.2} N/m, f1 = {:.0} Hz (resin 1150 kg/m³), preload {:.4} mm (calibrated: lift-off at {} L/min)",
        w.stiffness(),
        w.natural_frequency(1150.0),
        w.preload * 1e3,
        FreeWall::CALIBRATION_LPM
    );
    if let Some(q) = w.lift_off_flow(AIR_DENSITY, area, lpm_to_m3s(FREE_WALL_SCAN_LPM.1)) {
        println!("lift-off at {:.2} L/min", m3s_to_lpm(q));
    }
    println!("\n  Q (L/min)   lift   thrust factor   open/closed share");
    for lpm in (20..=80).step_by(5).chain([100, 120, 150]) {
        let s = w.split(lpm_to_m3s(lpm as f64), AIR_DENSITY, area);
        let (o, c) = s.shares();
        println!(
            "  {lpm:>9}   {:.3}   {:.3}           {:.3} / {:.3}",
            s.lift, s.thrust_factor, o, c
        );
    }
    println!(
        "\nstop bands from 1 rad, {}–{} L/min:",
        FREE_WALL_SCAN_LPM.0, FREE_WALL_SCAN_LPM.1
    );
    for p in Preset::ALL {
        let mut params = p.params();
        params.free_wall = Some(w.clone());
        let bands = free_wall_bands(
            &params,
            AIR_DENSITY,
            1.0,
            FREE_WALL_SCAN_LPM.0,
            FREE_WALL_SCAN_LPM.1,
        );
        println!("  Model {}: {bands:?}", p.name());
    }
}
