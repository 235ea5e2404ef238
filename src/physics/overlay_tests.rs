//! The physics overlays against references worked out apart from the code that draws them: a
//! block's contact forces carry its weight m·g; a jet's arrow is ρQ²/A (Table II's A) times the
//! scale, across its tip segment, against its bend; the joint frames sit where the scene puts a
//! straight chain's joints; the centre of mass is the mass-weighted mean of the scene's bodies,
//! clamps and segments, over the ground; the support polygon of a table on four legs is the
//! rectangle around its feet, and in general the hull of its legs' ground contacts.

use glam::{DVec3, Vec3};

use super::Sim;
use super::contact_tests::{FAR_ACTUATOR, G, contacts, scene, table};
use crate::actuator::ChainCalibration;
use crate::frame::Mark;
use crate::physics::{CLAMP_MASS, Overlay, colors};

/// A 50 g block, 40 × 10 × 30 mm, lying on the ground (y = 0), and an actuator far away.
fn block() -> crate::scene::Scene {
    scene(&format!(
        r#"
[sim]
dt = 0.0005
solver_iterations = 4
duration = 1.0
[ground]
friction = 0.8
restitution = 0.0
[[object]]
name = "block"
size_mm = [40.0, 10.0, 30.0]
mass_g = 50.0
restitution = 0.0
position_mm = [0.0, 5.0, 0.0]
[render]
overlay_mm_per_newton = 100.0
{FAR_ACTUATOR}"#
    ))
}

/// The arrows (`from`, `to`) of `marks` in `color`.
fn arrows(marks: &[Mark], color: [u8; 3]) -> Vec<(Vec3, Vec3)> {
    marks
        .iter()
        .filter_map(|m| match *m {
            Mark::Line {
                from,
                to,
                color: c,
                arrow: true,
            } if c == color => Some((from, to)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_resting_blocks_contact_forces_sum_to_its_weight() {
    let mut sim = Sim::new(&block());
    assert!(
        sim.contact_forces().is_empty(),
        "no step, no contact impulse"
    );
    sim.advance(600).unwrap(); // 0.3 s: settled
    let weight = 0.050 * G;
    for _ in 0..5 {
        sim.step().unwrap();
        let forces = sim.contact_forces();
        assert!(forces.len() >= 3, "{} contact points", forces.len());
        let total: Vec3 = forces.iter().map(|c| c.force).sum();
        let (fy, side) = (
            f64::from(total.y),
            f64::from(Vec3::new(total.x, 0.0, total.z).length()),
        );
        assert!(
            (fy - weight).abs() < 0.01 * weight,
            "Σ F_y = {fy:.5} N against m·g = {weight:.5} N"
        );
        assert!(side < 1e-3 * weight, "sideways {side} N");
        for c in &forces {
            assert!(c.force.y > 0.0, "the ground pushes up: {:?}", c.force);
            // On the block's underside, within its footprint.
            assert!(c.point.y.abs() < 5e-4, "{:?}", c.point);
            assert!(
                c.point.x.abs() < 0.0205 && c.point.z.abs() < 0.0155,
                "{c:?}"
            );
        }
        // Each arrow: from its point, along its force, 100 mm per newton.
        let marks = sim.marks(&[Overlay::Contacts]);
        let drawn = arrows(&marks, colors::CONTACT);
        assert_eq!(drawn.len(), forces.len());
        for ((from, to), c) in drawn.iter().zip(&forces) {
            assert_eq!(*from, c.point);
            assert!(((*to - *from) - c.force * 0.1).length() < 1e-7);
        }
    }
}

#[test]
fn a_thrust_arrow_is_rho_q_squared_over_a_times_the_scale() {
    let s = scene(
        r#"
[sim]
dt = 0.001
[[actuator]]
preset = "A"
segments = 4
flow_lpm = 60.0
base_mm = [0.0, 20.0, 0.0]
axis = [1.0, 0.0, 0.0]
bend_normal = [0.0, 1.0, 0.0]
initial_angle_deg = 30.0
[render]
overlay_mm_per_newton = 500.0
"#,
    );
    let sim = Sim::new(&s);
    // Table II: A = 2.80e-5 m² for every model; ρ = 1.2 kg/m³; 60 L/min = 1e-3 m³/s.
    let f = 1.2 * 1e-3f64.powi(2) / 2.80e-5;
    let marks = sim.marks(&[Overlay::Thrust]);
    let drawn = arrows(&marks, colors::THRUST);
    assert_eq!(drawn.len(), 1);
    let (from, to) = drawn[0];
    let len = f64::from((to - from).length());
    assert!(
        (len - f * 0.5).abs() < 1e-6 * f,
        "{len} m against {} m",
        f * 0.5
    );
    // From the tip, across the tip segment, against the 30° bend (toward −lateral, the
    // lateral being normal × axis = y × x = −z).
    let frame = sim.frame();
    let tip_seg = frame.actuators[0].segments.last().unwrap();
    let tip_axis = tip_seg.rotation * Vec3::X;
    let tip = tip_seg.center + tip_axis * tip_seg.half_extents.x;
    assert!((from - tip).length() < 1e-6);
    let d = (to - from).normalize();
    assert!(d.dot(tip_axis).abs() < 1e-5);
    assert!(d.dot(Vec3::new(0.0, 0.0, -1.0)) < -0.5, "{d}");
    // The jets off: nothing drawn.
    let mut off = s.clone();
    off.actuators[0].flow = 0.0;
    assert!(Sim::new(&off).marks(&[Overlay::Thrust]).is_empty());
}

#[test]
fn joint_frames_sit_on_a_straight_chains_joints() {
    let s = scene(
        r#"
[[actuator]]
preset = "B"
segments = 5
flow_lpm = 40.0
base_mm = [10.0, 30.0, -5.0]
axis = [0.0, 0.0, 1.0]
bend_normal = [0.0, 1.0, 0.0]
initial_angle_deg = 0.0
"#,
    );
    let marks = Sim::new(&s).marks(&[Overlay::Joints]);
    assert_eq!(marks.len(), 3 * 5);
    // Model B is 100 mm: joints every 20 mm from the base along +z; the hinge (blue) along the
    // bend normal, x (red) along the axis, y (green) along normal × axis = y × z = x.
    let base = Vec3::new(0.010, 0.030, -0.005);
    let h = 0.020;
    for (k, m) in marks.chunks(3).enumerate() {
        let anchor = base + Vec3::Z * (k as f32 * h);
        for (mark, (want, color)) in m.iter().zip([
            (Vec3::Z, colors::JOINT_X),
            (Vec3::X, colors::JOINT_Y),
            (Vec3::Y, colors::JOINT_Z),
        ]) {
            let Mark::Line {
                from,
                to,
                color: c,
                arrow: false,
            } = *mark
            else {
                panic!("{mark:?}")
            };
            assert_eq!(c, color);
            assert!(
                (from - anchor).length() < 1e-6,
                "joint {k}: {from} ≠ {anchor}"
            );
            assert!(
                ((to - from) - want * (0.5 * h)).length() < 1e-6,
                "{k}: {to}"
            );
        }
    }
}

/// The table's centre of mass by hand: its body, and each leg's clamp (at its base) and
/// straight segments (centres every h along the axis from the base), weighed by the scene's
/// masses (the body's `mass_g`, [`CLAMP_MASS`], the calibration's segment mass).
fn table_com_by_hand(s: &crate::scene::Scene) -> DVec3 {
    let body = &s.solids[0];
    let (mut m, mut mc) = (body.mass, body.position * body.mass);
    for a in &s.actuators {
        let cal = ChainCalibration::for_model(&a.params, &a.model, a.segments);
        let h = a.params.length / a.segments as f64;
        m += CLAMP_MASS;
        mc += a.base * CLAMP_MASS;
        for i in 0..a.segments {
            let c = a.base + a.axis * ((i as f64 + 0.5) * h);
            m += cal.segment_mass;
            mc += c * cal.segment_mass;
        }
    }
    mc / m
}

#[test]
fn the_centre_of_mass_is_the_mass_weighted_mean_over_the_ground() {
    let [contact, _] = contacts();
    let s = table(&contact, 1.0, 0.0, 1.0, 0.0, DVec3::new(0.0, -G, 0.0));
    let want = table_com_by_hand(&s);
    let mut sim = Sim::new(&s);
    let check = |sim: &Sim, tol: f64| {
        let com = sim.centres_of_mass();
        assert_eq!(com.len(), 1);
        let (c, ground) = com[0];
        let off = (c.as_dvec3() - want).length();
        assert!(off < tol, "COM {c} against {want} by hand ({off:e} m off)");
        let g = ground.expect("a ground below");
        assert!(g.y.abs() < 1e-6 && g.x == c.x && g.z == c.z, "{g}");
        let marks = sim.marks(&[Overlay::Com]);
        assert_eq!(
            marks,
            vec![
                Mark::Dot {
                    at: c,
                    color: colors::COM
                },
                Mark::Line {
                    from: c,
                    to: g,
                    color: colors::COM,
                    arrow: false
                },
                Mark::Dot {
                    at: g,
                    color: colors::COM
                },
            ]
        );
    };
    check(&sim, 1e-6);
    // Standing: the stiff legs hardly bend, the tips just touched at the start.
    sim.advance(600).unwrap();
    check(&sim, 5e-4);
}

#[test]
fn a_tables_support_polygon_is_the_rectangle_around_its_feet() {
    let [contact, _] = contacts();
    let s = table(&contact, 1.0, 0.0, 1.0, 0.0, DVec3::new(0.0, -G, 0.0));
    let mut sim = Sim::new(&s);
    sim.advance(600).unwrap();
    let polys = sim.support_polygons();
    assert_eq!(polys.len(), 1);
    let hull = &polys[0];
    // Legs under (±60, ±60) mm pointing down, their tips' ends 12 mm (thickness, along x: the
    // lateral normal × axis = z × −y) by 10 mm (width, along z): the hull is their outer
    // corners.
    let want = [
        (-0.066, -0.065),
        (-0.066, 0.065),
        (0.066, 0.065),
        (0.066, -0.065),
    ];
    assert_eq!(hull.len(), 4, "{hull:?}");
    for w in want {
        assert!(
            hull.iter()
                .any(|p| (p.x - w.0).abs() < 1e-3 && (p.z - w.1).abs() < 1e-3),
            "no corner at {w:?}: {hull:?}"
        );
    }
    for p in hull {
        assert!(p.y.abs() < 5e-4, "on the ground: {p}");
    }
    // The loop: one line per edge, closed.
    let marks = sim.marks(&[Overlay::Support]);
    assert_eq!(marks.len(), 4);
    for (k, m) in marks.iter().enumerate() {
        assert_eq!(
            *m,
            Mark::Line {
                from: hull[k],
                to: hull[(k + 1) % 4],
                color: colors::SUPPORT,
                arrow: false
            }
        );
    }
}

/// The support polygon of the walking quadruped, at moments with two to four feet down, against
/// a hull computed here by brute force: every polygon vertex is a leg's ground contact, and
/// every such contact is inside or on the polygon.
#[test]
fn the_quadrupeds_support_polygon_holds_its_feet_contacts() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/quadruped.toml");
    let s = crate::scene::Scene::load(&path, &crate::scene::Overrides::default()).unwrap();
    let mut sim = Sim::new(&s);
    let mut seen = [0usize; 5];
    for _ in 0..200 {
        sim.advance(10).unwrap();
        let feet: Vec<Vec3> = sim
            .contact_forces()
            .iter()
            .filter(|c| c.leg_on_ground == Some(0))
            .map(|c| c.point)
            .collect();
        let hull = &sim.support_polygons()[0];
        seen[hull.len().min(4)] += 1;
        for v in hull {
            assert!(feet.contains(v), "{v} is no foot contact");
        }
        if hull.len() >= 3 {
            for p in &feet {
                // Inside or on: on the inner side of every edge (counter-clockwise seen from
                // above, x right and z down the page: inside is where (b − a) × (p − a) · y ≥ 0).
                for k in 0..hull.len() {
                    let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
                    let side = (b - a).cross(*p - a).y;
                    assert!(side >= -1e-9, "{p} outside edge {a}–{b} ({side})");
                }
            }
        }
    }
    assert!(seen[0] > 0 && seen[3] + seen[4] > 0, "{seen:?}");
}
