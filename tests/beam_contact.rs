//! Contract: a `model = "beam"` actuator in contact carries a continuum beam's forces. Two
//! small-deflection Euler–Bernoulli references, typed in here: a cantilever propped at its tip
//! on a rigid support puts 3/8 of its weight on the prop, and a tip held δ off its rest line
//! by a rigid obstacle presses on it with 3EI·δ/l³. Both come from one formula (below), the
//! force P at a distance a from the clamp that holds the centre line δₐ off its rest line
//! under a uniform load w. The force is read from Rapier's contact impulses (λ/dt, the
//! overlays' `contact_forces`), the contact point and the beam's deflection there from the
//! world, at N = 16, 32 and 64.
//!
//! The support is a box whose near top edge lies across the tip segment, 1 mm short of the
//! tip: the beam's slope there is small and positive, so the edge is where it touches (a
//! box-on-box corner would not be a point on the centre line). Its friction is 0 (a roller,
//! as the references assume). Static contact forces depend on the contact solver's
//! convergence, so the scenes step with 16 PGS iterations and stiff (1 kHz) contacts; at the
//! rigs' settings (4 substeps, 2 PGS iterations, 500 Hz) the force reads about 1% low (the last
//! test; the manual's "A continuum actuator" page tables both).

use std::path::Path;

use jetflex::physics::Sim;
use jetflex::scene::{Overrides, Scene};

/// Model D as a beam from Table II: (l, EI = k·l/4, μ = 3I/l³), Table II typed in.
fn model_d() -> (f64, f64, f64) {
    let (l, i, k) = (0.140, 7.90e-5, 0.0163);
    (l, k * l / 4.0, 3.0 * i / l.powi(3))
}

/// The force (N, against the load) that holds a clamped-free beam of length `l` and stiffness
/// `ei` with the centre line `delta` (m, against the load) off its rest line at `a` (m from the
/// clamp), under a uniform load `w` (N/m): its deflection at a is P·a³/(3EI) less the load's
/// w·a²(6l² − 4la + a²)/(24EI), so P = 3EI·δₐ/a³ + w(6l² − 4la + a²)/(8a). At a = l, δ = 0 it is
/// 3wl/8; with w = 0 it is 3EI·δ/l³.
fn holding_force(l: f64, ei: f64, w: f64, a: f64, delta: f64) -> f64 {
    debug_assert!(a > 0.0 && a <= 1.01 * l);
    3.0 * ei * delta / a.powi(3) + w * (6.0 * l * l - 4.0 * l * a + a * a) / (8.0 * a)
}

/// The contact solve converged: 16 PGS iterations, stiff (1 kHz) contacts.
const CONVERGED: &str = "dt = 0.001\npgs_iterations = 16\ncontact_frequency_hz = 1000";
/// The bundled rigs' solver settings.
const RIGS: &str = "dt = 0.0005\nsolver_iterations = 4\npgs_iterations = 2\ncontact_frequency_hz = 500\ncontact_damping_ratio = 1";

/// The rest line's height (m): the base's centre.
const REST_Y: f64 = 0.100;
/// Where the support's near top edge lies (m from the clamp): inside the tip segment for
/// every N up to 140.
const EDGE_X: f64 = 0.139;

/// What one run measured, averaged over its last half second.
struct Held {
    /// Upward contact force on the beam (N).
    force: f64,
    /// Force-weighted position of the contact points along the beam (m from the clamp).
    a: f64,
    /// The centre line's height above the rest line there (m).
    delta: f64,
}

/// A Model D beam of `n` segments clamped horizontal at [`REST_Y`], bending in the vertical
/// plane under gravity `g` (m/s², downward), its tip on a frictionless box whose top is
/// `raise` (m) above the beam's rest underside; it starts bent up by `start_deg`.
fn hold(n: usize, g: f64, raise: f64, start_deg: f64, solver: &str) -> Held {
    let thickness_mm = 12.0;
    let top_mm = (REST_Y * 1e3 - 0.5 * thickness_mm) + raise * 1e3;
    let text = format!(
        "[sim]\nduration = 4.0\ngravity = [0.0, {gy}, 0.0]\n{solver}\n\n\
         [[actuator]]\npreset = \"D\"\nmodel = \"beam\"\nsegments = {n}\nflow_lpm = 0\n\
         thickness_mm = {thickness_mm}\ninitial_angle_deg = {start}\nbase_mm = [0.0, {base}, 0.0]\n\
         axis = [1.0, 0.0, 0.0]\nbend_normal = [0.0, 0.0, 1.0]\n\n\
         [[obstacle]]\nname = \"support\"\nshape = \"box\"\nsize_mm = [12.0, 10.0, 30.0]\n\
         position_mm = [{cx}, {cy}, 0.0]\nfriction = 0.0\n",
        gy = -g,
        // A positive initial angle bends this beam up (+y).
        start = start_deg,
        base = REST_Y * 1e3,
        cx = EDGE_X * 1e3 + 6.0,
        cy = top_mm - 5.0,
    );
    let scene = Scene::parse(Path::new("beam_contact.toml"), &text, &Overrides::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Sim::new(&scene);
    let (mut force, mut moment, mut delta, mut samples) = (0.0, 0.0, 0.0, 0);
    while sim.time() < 4.0 - 0.5 * sim.dt() {
        sim.step().unwrap();
        if sim.time() > 3.5 {
            let (f, m) = sim.contact_forces().iter().fold((0.0, 0.0), |(f, m), c| {
                (f + c.force.y as f64, m + (c.force.y * c.point.x) as f64)
            });
            force += f;
            moment += m;
            delta += centre_line_height(&sim, if f > 0.0 { m / f } else { EDGE_X }) - REST_Y;
            samples += 1;
        }
    }
    let k = samples as f64;
    assert!(
        force > 0.0,
        "N = {n}: the beam never pressed on its support"
    );
    Held {
        force: force / k,
        a: moment / force,
        delta: delta / k,
    }
}

/// The beam's centre line height (m) at `x` (m from the clamp, along the world x axis), on the
/// segment over it (the tip segment, extended, past its end).
fn centre_line_height(sim: &Sim, x: f64) -> f64 {
    let frame = sim.frame();
    let segments = &frame.actuators[0].segments;
    for (k, c) in segments.iter().enumerate() {
        let dir = c.rotation * glam::Vec3::X;
        let s = (x as f32 - c.center.x) / dir.x;
        if s <= c.half_extents.x || k + 1 == segments.len() {
            return (c.center.y + dir.y * s) as f64;
        }
    }
    unreachable!("an actuator has segments")
}

#[test]
fn a_beam_propped_at_its_tip_puts_three_eighths_of_its_weight_on_the_prop() {
    let (l, ei, mu) = model_d();
    // Full gravity: the free cantilever would sag w·l⁴/(8EI) = 71 mm, the propped one
    // 0.0054·w·l⁴/EI = 3 mm (2% of l) with a 4.9° slope at the prop: small deflection.
    let g = 9.81;
    let w = mu * g;
    for n in [16, 32, 64] {
        let held = hold(n, g, 0.0, 0.0, CONVERGED);
        let reference = holding_force(l, ei, w, held.a, held.delta);
        let err = held.force / reference - 1.0;
        eprintln!(
            "propped N = {n}: prop {:.5e} N, reference {reference:.5e} N ({err:+.4}), \
             3/8 of the weight {:.5e} N, contact at {:.3} mm, centre line {:+.4} mm",
            held.force,
            0.375 * w * l,
            held.a * 1e3,
            held.delta * 1e3
        );
        // The support holds the tip on its rest line: within 1% of the free sag.
        assert!(held.delta.abs() < 0.01 * w * l.powi(4) / (8.0 * ei));
        // Where Rapier puts the contact: the edge, or the tip's underside 1 mm beyond it.
        assert!((EDGE_X - 1e-4..l + 1e-3).contains(&held.a), "{}", held.a);
        let tolerance = if n >= 32 { 0.02 } else { 0.04 };
        assert!(
            err.abs() < tolerance,
            "N = {n}: the prop carries {} N, Euler–Bernoulli {reference} N",
            held.force
        );
        // And the number itself: 3/8 of the weight.
        assert!((held.force / (0.375 * w * l) - 1.0).abs() < tolerance);
    }
}

#[test]
fn a_beam_tip_held_off_its_rest_line_presses_with_three_ei_delta_over_l_cubed() {
    let (l, ei, _) = model_d();
    let delta = 0.002;
    for n in [16, 32, 64] {
        // No gravity; the beam starts bent 3° up and settles on the raised support.
        let held = hold(n, 0.0, delta, 3.0, CONVERGED);
        let reference = holding_force(l, ei, 0.0, held.a, held.delta);
        let err = held.force / reference - 1.0;
        eprintln!(
            "held N = {n}: force {:.5e} N, reference {reference:.5e} N ({err:+.4}), \
             3EIδ/l³ {:.5e} N, contact at {:.3} mm, centre line {:+.4} mm",
            held.force,
            3.0 * ei * delta / l.powi(3),
            held.a * 1e3,
            held.delta * 1e3
        );
        // The obstacle holds the tip δ off: within 1% (the contact's give, the segment's tilt).
        assert!((held.delta / delta - 1.0).abs() < 0.01, "{}", held.delta);
        assert!((EDGE_X - 1e-4..l + 1e-3).contains(&held.a), "{}", held.a);
        let tolerance = if n >= 32 { 0.02 } else { 0.04 };
        assert!(
            err.abs() < tolerance,
            "N = {n}: the tip presses with {} N, Euler–Bernoulli {reference} N",
            held.force
        );
        // And the number itself: 3EI·δ/l³ at the nominal δ.
        assert!((held.force / (3.0 * ei * delta / l.powi(3)) - 1.0).abs() < tolerance);
    }
}

#[test]
fn at_the_rigs_solver_settings_a_lightly_loaded_beams_contact_force_holds_to_2_percent() {
    // Two PGS iterations converge the contact solve against the multibody less: the same two
    // references at the rigs' settings, N = 32. The propped beam carries a fifth of its weight
    // (g = 2 m/s²): under its full weight, at the rigs' 500 Hz contacts, its tip slips off the
    // 1 mm of support past the edge within the 4 s (at 1 kHz it holds; the manual's table).
    let (l, ei, mu) = model_d();
    let propped = hold(32, 2.0, 0.0, 0.0, RIGS);
    let held = hold(32, 0.0, 0.002, 3.0, RIGS);
    let e1 = propped.force / holding_force(l, ei, mu * 2.0, propped.a, propped.delta) - 1.0;
    let e2 = held.force / holding_force(l, ei, 0.0, held.a, held.delta) - 1.0;
    eprintln!(
        "rigs' settings, N = 32: propped {e1:+.4} (centre line {:+.4} mm), held {e2:+.4} \
         (centre line {:+.4} mm)",
        propped.delta * 1e3,
        held.delta * 1e3
    );
    assert!(e1.abs() < 0.02 && e2.abs() < 0.02, "{e1} {e2}");
}
