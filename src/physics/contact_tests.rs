//! Contract: the friction of every contact a rig makes is Coulomb's and the same at every
//! heading. Analytic cases, each at 8 headings about the vertical: a block sliding to rest at
//! deceleration μg; a block on a slope (gravity tilted by θ) that sticks below tan θ = μ and
//! slides at g(sin θ − μ cos θ) above it; a table on four leg tips (the chain's tip segments,
//! the contact the quadruped walks on) on the same slopes, its tips' friction μN opposite their
//! slip (the whole robot accelerating at g(sin θ − μ cos θ) straight down the fall line);
//! and a ratchet foot, whose friction while its tip swings forward relative to its body is that
//! of an isotropic foot of r·μ, and μ while it swings back. Every case runs twice: on Rapier's
//! default contact (every rig but the quadruped) and on the quadruped's stiffer one, read from
//! `scenes/quadruped.toml`.

use std::path::Path;

use glam::DVec3;

use super::Sim;
use crate::scene::{Overrides, Scene};

/// The 8 headings (degrees about +Y).
pub(super) const HEADINGS: [f64; 8] = [0.0, 30.0, 45.0, 60.0, 90.0, 135.0, 180.0, 270.0];

pub(super) const G: f64 = 9.81;

pub(super) fn scene(src: &str) -> Scene {
    Scene::parse(Path::new("contact.toml"), src, &Overrides::default())
        .unwrap_or_else(|e| panic!("{e:#}\n{src}"))
}

/// The horizontal unit vector at heading `deg` (0: +X, 90: −Z, turning about +Y).
pub(super) fn heading(deg: f64) -> DVec3 {
    let a = deg.to_radians();
    DVec3::new(a.cos(), 0.0, -a.sin())
}

/// A contact model every case runs under: its name, the `[sim]` fields that set it, and the
/// substeps per 0.5 ms step (the rigs' 4).
#[derive(Clone)]
pub(super) struct Contact {
    pub(super) name: &'static str,
    pub(super) sim: String,
    pub(super) substeps: usize,
}

/// Rapier's default contact (every rig but the quadruped), and the quadruped's stiffer one, read
/// from `scenes/quadruped.toml` (its contact fields and PGS iterations).
pub(super) fn contacts() -> [Contact; 2] {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/quadruped.toml");
    let q = Scene::load(&path, &Overrides::default()).expect("the bundled quadruped loads");
    let c = q.sim.contact.expect("the quadruped sets its contact");
    [
        Contact {
            name: "Rapier's contact",
            sim: String::new(),
            substeps: 4,
        },
        Contact {
            name: "the quadruped's contact",
            sim: format!(
                "contact_frequency_hz = {}\ncontact_damping_ratio = {}\npgs_iterations = {}",
                c.frequency_hz, c.damping_ratio, q.sim.pgs_iterations
            ),
            substeps: q.sim.solver_iterations,
        },
    ]
}

#[test]
fn the_contact_fields_reach_rapier_for_every_contact() {
    let [rapier, quadruped] = contacts();
    let ip = |c: &Contact| {
        let mut sim = Sim::new(&block(c, 0.5, 0.0, DVec3::new(0.0, -G, 0.0)));
        *solid_world(&mut sim).integration_parameters()
    };
    let (a, b) = (ip(&rapier), ip(&quadruped));
    let default = rapier3d::prelude::IntegrationParameters::default();
    assert_eq!(a.static_contact_softness, default.static_contact_softness);
    assert_eq!(a.contact_softness, default.contact_softness);
    assert_eq!(b.static_contact_softness, b.contact_softness);
    assert_eq!(b.static_contact_softness.natural_frequency, 500.0);
    assert_eq!(b.static_contact_softness.damping_ratio, 1.0);
    assert_eq!(
        (a.num_internal_pgs_iterations, b.num_internal_pgs_iterations),
        (1, 2)
    );
}

/// The `[sim]` and `[ground]` tables of every case: the rigs' step, gravity `g`, friction `mu`,
/// the contact model `contact`.
fn world(contact: &Contact, mu: f64, g: DVec3) -> String {
    format!(
        r#"
[sim]
dt = 0.0005
solver_iterations = {}
duration = 2.0
gravity = [{}, {}, {}]
{}
[ground]
friction = {mu}
restitution = 0.0
"#,
        contact.substeps, g.x, g.y, g.z, contact.sim
    )
}

fn block(contact: &Contact, mu: f64, rot_deg: f64, gravity: DVec3) -> Scene {
    scene(&format!(
        r#"{}
[[object]]
name = "block"
size_mm = [40.0, 10.0, 30.0]
mass_g = 50.0
friction = 1.0
restitution = 0.0
position_mm = [0.0, 5.0, 0.0]
rotation_deg = [0.0, {rot_deg}, 0.0]
{FAR_ACTUATOR}"#,
        world(contact, mu, gravity)
    ))
}

/// A scene needs an actuator: one standing up, air off, 5 m away from everything.
pub(super) const FAR_ACTUATOR: &str = r#"
[[actuator]]
name = "far"
preset = "A"
segments = 1
flow_lpm = 0.0
base_mm = [5000.0, 20.0, 0.0]
axis = [0.0, 1.0, 0.0]
bend_normal = [0.0, 0.0, 1.0]
initial_angle_deg = 0.0
"#;

/// The world that holds the scene's solids.
fn solid_world(sim: &mut Sim) -> &mut super::world::World {
    sim.worlds
        .iter_mut()
        .find(|w| !w.solids.is_empty())
        .expect("a world with the solids")
}

/// Sets solid 0's linear velocity.
fn push(sim: &mut Sim, v: DVec3) {
    let w = solid_world(sim);
    let h = w.solids[0].handle.unwrap();
    w.bodies_mut()[h].set_linvel(v.as_vec3(), true);
}

/// Steps until solid 0 has been still (below 0.1 mm/s) for 10 steps, or `limit` s; returns its
/// displacement (m) and the time it stopped (s): the start of the still steps.
fn slide(sim: &mut Sim, limit: f64) -> (DVec3, f64) {
    let p0 = sim.solid_states()[0].position;
    let (mut still, mut since) = (0, limit);
    while sim.time() < limit {
        let t = sim.time();
        sim.step().unwrap();
        let v = sim.solid_states()[0].velocity;
        if DVec3::new(v.x, 0.0, v.z).length() < 1e-4 {
            if still == 0 {
                since = t;
            }
            still += 1;
            if still == 10 {
                break;
            }
        } else {
            still = 0;
        }
    }
    (sim.solid_states()[0].position - p0, since)
}

pub(super) fn near(x: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (x - want).abs() <= rel * want.abs(),
        "{what}: {x:.5} against {want:.5} (±{:.1}%)",
        rel * 100.0
    );
}

/// `v` has the length `want` (within `rel`) and points along heading `deg` (within 0.5°).
fn along(v: DVec3, deg: f64, want: f64, rel: f64, what: &str) {
    near(v.length(), want, rel, what);
    let off = off_heading(v, deg);
    assert!(off < 0.5, "{what}: {off:.2}° off the heading");
}

/// The angle (degrees) between `d`'s horizontal part and heading `deg`.
fn off_heading(d: DVec3, deg: f64) -> f64 {
    let h = DVec3::new(d.x, 0.0, d.z).normalize();
    h.dot(heading(deg)).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn a_block_slides_to_rest_at_mu_g_at_every_heading() {
    let (mu, v0) = (0.5, 0.4);
    let (d_want, t_want) = (v0 * v0 / (2.0 * mu * G), v0 / (mu * G));
    for contact in &contacts() {
        for deg in HEADINGS {
            // The block turned to the heading too, so its contact patch turns with it.
            let mut sim = Sim::new(&block(contact, mu, deg, DVec3::new(0.0, -G, 0.0)));
            push(&mut sim, heading(deg) * v0);
            let (d, t) = slide(&mut sim, 1.0);
            let what = format!("{}, heading {deg}°", contact.name);
            along(
                d,
                deg,
                d_want,
                0.02,
                &format!("{what}: stopping distance (m)"),
            );
            near(t, t_want, 0.03, &format!("{what}: stopping time (s)"));
        }
    }
}

#[test]
fn a_block_on_a_slope_sticks_below_tan_mu_and_slides_above_it_at_every_heading() {
    let mu: f64 = 0.5;
    for contact in &contacts() {
        for deg in HEADINGS {
            for theta_deg in [20.0f64, 35.0] {
                let th = theta_deg.to_radians();
                // A slope of θ falling toward the heading: gravity tilted by θ toward it.
                let g = heading(deg) * (G * th.sin()) - DVec3::Y * (G * th.cos());
                let mut sim = Sim::new(&block(contact, mu, deg, g));
                let t = 0.3;
                let p0 = sim.solid_states()[0].position;
                sim.advance((t / sim.dt()).round() as usize).unwrap();
                let d = sim.solid_states()[0].position - p0;
                let what = format!("{}, heading {deg}°, slope {theta_deg}°", contact.name);
                if th.tan() < mu {
                    // Rapier's contacts are soft: a stuck block settles by a few hundredths of a
                    // millimetre, against 72 mm of sliding at 35°.
                    assert!(
                        d.length() < 2e-4,
                        "{what}: crept {:.3} mm",
                        d.length() * 1e3
                    );
                } else {
                    let a = G * (th.sin() - mu * th.cos());
                    along(
                        d,
                        deg,
                        0.5 * a * t * t,
                        0.03,
                        &format!("{what}: distance (m)"),
                    );
                }
            }
        }
    }
}

/// A 40 g table whose only contacts with the ground are the tips of four stiffened Model A
/// legs pointing down from its corners (no flow: the legs are springs), turned to `deg`, the legs bent
/// `bend_deg` toward the table's forward (+x turned) and the whole table lowered so that the
/// tips start on the ground.
pub(super) fn table(
    contact: &Contact,
    mu: f64,
    deg: f64,
    ratchet: f64,
    bend_deg: f64,
    gravity: DVec3,
) -> Scene {
    // Legs 25 times as stiff as Model A's (and damped to match), so that the load of a slope
    // bends them by a fraction of a degree: the table stands on its tips like a rigid one.
    let (stiffness, damping) = (1.0, 0.01);
    let src = |drop_mm: f64| {
        let mut src = format!(
            r#"{}
[[body]]
name = "table"
size_mm = [140.0, 10.0, 140.0]
mass_g = 40.0
friction = 1.0
position_mm = [0.0, {}, 0.0]
rotation_deg = [0.0, {deg}, 0.0]
"#,
            world(contact, mu, gravity),
            85.0 - drop_mm
        );
        // In the table's frame: the corners of its underside, pointing down, bending toward
        // its forward (+x): lateral = normal × axis = z × (−y) = x.
        for (name, x, z) in [
            ("a", 60.0, 60.0),
            ("b", 60.0, -60.0),
            ("c", -60.0, 60.0),
            ("d", -60.0, -60.0),
        ] {
            src += &format!(
                r#"
[[actuator]]
name = "{name}"
preset = "A"
stiffness = {stiffness}
damping = {damping}
segments = 4
flow_lpm = 0.0
body = "table"
base_mm = [{x}, -5.0, {z}]
axis = [0.0, -1.0, 0.0]
bend_normal = [0.0, 0.0, 1.0]
initial_angle_deg = {bend_deg}
foot_ratchet = {ratchet}
"#
            );
        }
        src
    };
    // Built high first, to find how far the tips' boxes reach; then lowered onto the ground.
    let first = scene(&src(-100.0));
    let mut sim = Sim::new(&first);
    let w = solid_world(&mut sim);
    let lowest = w
        .actuators
        .iter()
        .map(|a| {
            let tip = a.segments.last().expect("a segment");
            let (p, r) = {
                let pose = w.bodies()[*tip].position();
                (pose.translation.as_dvec3(), pose.rotation.as_dquat())
            };
            let half = DVec3::new(
                0.5 * a.calibration.segment_length,
                0.5 * a.spec.thickness,
                0.5 * a.spec.width,
            );
            let corners = (0..8).map(|k| {
                let s = |b: usize| if k & b == 0 { -1.0 } else { 1.0 };
                (p + r * DVec3::new(s(1) * half.x, s(2) * half.y, s(4) * half.z)).y
            });
            corners.fold(f64::MAX, f64::min)
        })
        .fold(f64::MAX, f64::min);
    scene(&src(lowest * 1e3 - 100.0 - 0.01))
}

/// The constant acceleration of a least-squares parabola through `path` (time s, position m).
fn fitted_acceleration(path: &[(f64, DVec3)]) -> DVec3 {
    // x(t) = a + b·τ + c·τ² with τ = t − mean(t): solve the 3×3 normal equations by Cramer.
    let n = path.len() as f64;
    let mean = path.iter().map(|p| p.0).sum::<f64>() / n;
    let m = |k: i32| path.iter().map(|p| (p.0 - mean).powi(k)).sum::<f64>();
    let (s0, s1, s2, s3, s4) = (n, m(1), m(2), m(3), m(4));
    let det3 = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let normal = [[s0, s1, s2], [s1, s2, s3], [s2, s3, s4]];
    let d = det3(normal);
    let component = |f: fn(DVec3) -> f64| {
        let r = |k: i32| {
            path.iter()
                .map(|p| f(p.1) * (p.0 - mean).powi(k))
                .sum::<f64>()
        };
        let mut a = normal;
        (a[0][2], a[1][2], a[2][2]) = (r(0), r(1), r(2));
        2.0 * det3(a) / d
    };
    DVec3::new(component(|v| v.x), component(|v| v.y), component(|v| v.z))
}

#[test]
fn a_fitted_acceleration_recovers_a_parabola_under_ringing() {
    // x = 1 + 2t + ½·3t² plus a 2 µm ring at 400 Hz: the fit reads 3 m/s² within 0.1%.
    let path: Vec<(f64, DVec3)> = (0..=600)
        .map(|k| {
            let t = 0.1 + k as f64 * 5e-4;
            let ring = 2e-6 * (2.0 * std::f64::consts::PI * 400.0 * t).sin();
            (
                t,
                DVec3::new(1.0 + 2.0 * t + 1.5 * t * t + ring, -ring, 0.5 * t * t),
            )
        })
        .collect();
    let a = fitted_acceleration(&path);
    assert!(
        (a.x - 3.0).abs() < 3e-3 && a.y.abs() < 3e-3 && (a.z - 1.0).abs() < 1e-3,
        "{a}"
    );
}

/// The centre of mass of every dynamic body of the scene's world: table, clamps, segments.
fn centre_of_mass(sim: &Sim) -> DVec3 {
    let (mut m, mut x) = (0.0, DVec3::ZERO);
    let w = sim
        .worlds
        .iter()
        .find(|w| !w.solids.is_empty())
        .expect("a world with the solids");
    for (_, b) in w.bodies().iter() {
        if b.is_dynamic() {
            let mi = f64::from(b.mass());
            m += mi;
            x += b.center_of_mass().as_dvec3() * mi;
        }
    }
    x / m
}

/// The fastest a table may creep on a slope below tan θ = μ (m/s): 1% of the quadruped's walk
/// (240 mm/s), 0.08 mm over one of its 35 ms stances.
const MAX_CREEP: f64 = 2.4e-3;

/// How fast the table's centre of mass moves (m/s) from 0.5 to 1.1 s after it landed: after its
/// legs have bent under the slope's load (0.1–0.2 mm, elastic) and settled.
fn creep_rate(sim: &mut Sim) -> f64 {
    sim.advance(1000).unwrap();
    let c0 = centre_of_mass(sim);
    sim.advance(1200).unwrap();
    (centre_of_mass(sim) - c0).length() / 0.6
}

#[test]
fn a_table_on_four_leg_tips_sticks_on_a_slope_below_tan_mu_and_slides_at_every_heading() {
    // Below tan θ = μ it sticks but for a creep that is Rapier's step, not friction: Rapier
    // solves friction only in each substep's unbiased pass, after the positions have moved with
    // the velocity gravity's slope component gave them, so a loaded tip slips a little every
    // substep; doubling the substeps must cut that creep.
    // The tips' friction is μN opposite their slip: over the whole robot, M a = M g sin θ −
    // μ M g cos θ along the fall line, and no drift across it.
    let mu: f64 = 0.5;
    for contact in &contacts() {
        let mut slid = Vec::new();
        for deg in HEADINGS {
            for theta_deg in [20.0f64, 35.0] {
                let th = theta_deg.to_radians();
                let g = heading(deg) * (G * th.sin()) - DVec3::Y * (G * th.cos());
                let mut sim = Sim::new(&table(contact, mu, deg, 1.0, 0.0, g));
                // Let it land on its tips (it starts 0.01 mm above), then measure.
                sim.advance(100).unwrap();
                let what = format!("{}, heading {deg}°, slope {theta_deg}°", contact.name);
                if th.tan() < mu {
                    let rate = creep_rate(&mut sim);
                    assert!(rate < MAX_CREEP, "{what}: creeps {:.2} mm/s", rate * 1e3);
                    // The creep is the step's, not the friction's: twice the substeps cut it
                    // (measured, mm/s: Rapier's 0.31–0.54 → 0.11–0.23, the quadruped's
                    // 0.40–0.91 → 0.23–0.27).
                    let finer = Contact {
                        substeps: 2 * contact.substeps,
                        ..contact.clone()
                    };
                    let mut sim = Sim::new(&table(&finer, mu, deg, 1.0, 0.0, g));
                    sim.advance(100).unwrap();
                    let fine = creep_rate(&mut sim);
                    assert!(
                        fine < rate,
                        "{what}: creeps {:.3} mm/s at {} substeps against {:.3} at {}",
                        fine * 1e3,
                        finer.substeps,
                        rate * 1e3,
                        contact.substeps
                    );
                } else {
                    // The acceleration of the centre of mass between 0.1 and 0.4 s: a parabola
                    // fitted to its path at every step (the tips' contacts ring, so a velocity
                    // read over one step is not the body's).
                    sim.advance(100).unwrap();
                    let mut path = Vec::with_capacity(601);
                    for _ in 0..=600 {
                        path.push((sim.time(), centre_of_mass(&sim)));
                        sim.step().unwrap();
                    }
                    let acc = fitted_acceleration(&path);
                    let want = G * (th.sin() - mu * th.cos());
                    along(
                        acc,
                        deg,
                        want,
                        0.03,
                        &format!("{what}: acceleration (m/s²)"),
                    );
                    slid.push(acc.length());
                }
            }
        }
        let (lo, hi) = slid
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
        assert!(
            (hi - lo) / hi < 0.01,
            "{}: spread over headings {lo:.5}..{hi:.5} m/s²",
            contact.name
        );
    }
}

/// The mean tip position over the first `steps` steps.
fn tips_path(sim: &mut Sim, steps: usize) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        sim.step().unwrap();
        let s = sim.states();
        out.push(s.iter().map(|a| a.tip).sum::<DVec3>() / s.len() as f64);
    }
    out
}

#[test]
fn a_ratchet_foot_swinging_forward_has_r_mu_and_swinging_back_mu_at_every_heading() {
    // Legs start bent with their tips on the ground and spring back straight: the tips slide
    // forward relative to the table (bend −20°: the tips start behind) or backward (+20°). A
    // ratchet foot of r = 0.4 on a μ = 0.5 ground must move as an isotropic foot on μ = 0.2
    // while it swings forward, and as one on μ = 0.5 while it swings back.
    let (mu, r) = (0.5, 0.4);
    let g = DVec3::new(0.0, -G, 0.0);
    // The first 15 ms: the swing, before the springs turn the tips around.
    let steps = 30;
    for contact in &contacts() {
        for deg in HEADINGS {
            for (bend, equivalent, other) in [(-20.0, r * mu, mu), (20.0, mu, r * mu)] {
                let path = |ratchet: f64, ground: f64| {
                    tips_path(
                        &mut Sim::new(&table(contact, ground, deg, ratchet, bend, g)),
                        steps,
                    )
                };
                let (ratchet, iso, other) = (path(r, mu), path(1.0, equivalent), path(1.0, other));
                let err = |a: &[DVec3], b: &[DVec3]| {
                    a.iter()
                        .zip(b)
                        .map(|(p, q)| (*p - *q).length())
                        .fold(0.0, f64::max)
                };
                let (same, diff) = (err(&ratchet, &iso), err(&ratchet, &other));
                let what = format!("{}, heading {deg}°, bend {bend}°", contact.name);
                // The hook reads a foot's direction from the velocities its step starts with,
                // so a foot that starts at rest grips with μ for its first step (0.5 ms) before
                // it moves forward: measured 1.6–2.4% of the gap to the other foot with Rapier's
                // contact and 2.2–5.3% with the quadruped's (whose stiffer contact turns that
                // step into more slip), and exactly 0 swinging back, where μ is right from the
                // start.
                let bound = if bend < 0.0 { 0.08 } else { 0.01 };
                assert!(
                    diff > 1e-4 && same < bound * diff,
                    "{what}: {same:.2e} m from the equivalent isotropic foot, {diff:.2e} m from the other"
                );
            }
        }
    }
}

#[test]
fn a_rigid_tip_keeps_the_chains_dynamics() {
    // Model D (N = 8) standing free: in a rig (a ground 0.5 m below, so its tip is the rigid
    // body on an impulse joint) and alone (every segment a multibody link), at the same step.
    let src = |ground: &str| {
        format!(
            r#"
[sim]
dt = 0.0005
solver_iterations = 4
duration = 6.0
{ground}
[[actuator]]
preset = "D"
flow_lpm = 60.0
segments = 8
base_mm = [0.0, 20.0, 0.0]
"#
        )
    };
    let run = |s: &str| crate::run::simulate(&scene(s), false, &mut |_, _| {}).unwrap();
    let (rig, alone) = (run(&src("[ground]\ny_mm = -500.0")), run(&src("")));
    assert!(rig.rig.is_some() && alone.rig.is_none());
    let (a, b) = (&rig.oscillations[0], &alone.oscillations[0]);
    let (fa, fb) = (a.frequency_hz.unwrap(), b.frequency_hz.unwrap());
    near(
        fa,
        fb,
        0.001,
        "frequency (Hz), rigid tip against multibody tip",
    );
    near(a.amplitude_deg, b.amplitude_deg, 0.01, "amplitude (°)");
}
