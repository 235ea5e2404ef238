//! Contract: terrain is real ground. Analytic cases on parry3d's shapes, each at the 8 headings
//! of [`super::contact_tests`] and on both contact models: a block on a tilted ground plane (not
//! gravity tilted: the plane itself) that sticks below tan θ = μ and slides at
//! g(sin θ − μ cos θ) above it; a ball rolling without slipping down a ramp obstacle at
//! (5/7)·g·sin θ; a block coming to rest on a heightfield's flat patch exactly as on a plane at
//! that height; and a sphere dropped by a step's edge, resting on the upper tread when its
//! centre is over it and rolling off onto the lower one when it is not.

use glam::DVec3;

use super::Sim;
use super::contact_tests::{Contact, FAR_ACTUATOR, G, HEADINGS, contacts, heading, near, scene};

/// `[sim]` for every case: the rigs' step and substeps under `contact`.
fn sim_table(contact: &Contact) -> String {
    format!(
        "[sim]\ndt = 0.0005\nsolver_iterations = {}\nduration = 2.0\n{}\n",
        contact.substeps, contact.sim
    )
}

/// The angle (degrees) between `a` and `b`.
fn angle(a: DVec3, b: DVec3) -> f64 {
    a.normalize()
        .dot(b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn a_block_on_a_tilted_ground_sticks_below_tan_mu_and_slides_above_it_at_every_heading() {
    let mu: f64 = 0.5;
    for contact in &contacts() {
        for deg in HEADINGS {
            for theta_deg in [20.0f64, 35.0] {
                let u = heading(deg);
                // Written as on level ground; the scene stands on the slope.
                let s = scene(&format!(
                    r#"{}
[ground]
friction = {mu}
restitution = 0.0
slope_deg = {theta_deg}
uphill = [{}, 0.0, {}]
[[object]]
name = "block"
size_mm = [40.0, 10.0, 30.0]
mass_g = 50.0
friction = 1.0
restitution = 0.0
position_mm = [0.0, 5.0, 0.0]
rotation_deg = [0.0, {deg}, 0.0]
{FAR_ACTUATOR}"#,
                    sim_table(contact),
                    u.x,
                    u.z
                ));
                let plane = s.ground.unwrap().plane();
                let mut sim = Sim::new(&s);
                let t = 0.3;
                let p0 = sim.solid_states()[0].position;
                // It starts on the plane.
                assert!((plane.distance(p0) - 0.005).abs() < 1e-9);
                sim.advance((t / sim.dt()).round() as usize).unwrap();
                let d = sim.solid_states()[0].position - p0;
                let what = format!("{}, uphill at {deg}°, slope {theta_deg}°", contact.name);
                let th = theta_deg.to_radians();
                if th.tan() < mu {
                    assert!(
                        d.length() < 2e-4,
                        "{what}: crept {:.3} mm",
                        d.length() * 1e3
                    );
                } else {
                    let a = G * (th.sin() - mu * th.cos());
                    near(
                        d.length(),
                        0.5 * a * t * t,
                        0.03,
                        &format!("{what}: distance (m)"),
                    );
                    let down = -plane.uphill_in_plane();
                    let off = angle(d, down);
                    assert!(off < 0.5, "{what}: {off:.2}° off the fall line");
                }
            }
        }
    }
}

#[test]
fn a_ball_rolls_down_a_ramp_at_five_sevenths_g_sin_theta_at_every_heading() {
    let theta = 10f64.to_radians();
    let (hx, hz) = (0.2, 0.1);
    let hy = hx * theta.tan();
    let r = 0.01;
    for contact in &contacts() {
        for deg in HEADINGS {
            // On the ramp's slope at 100 mm up its local x, just clear of it.
            let xl = 0.1;
            let surface = DVec3::new(xl, -hy + (xl + hx) * theta.tan(), 0.0);
            let n = DVec3::new(-theta.sin(), theta.cos(), 0.0);
            let local = surface + n * (r + 5e-5);
            let turn = glam::DQuat::from_rotation_y(deg.to_radians());
            let centre = DVec3::new(0.0, hy, 0.0) + turn * local;
            let s = scene(&format!(
                r#"{}
[ground]
friction = 0.8
restitution = 0.0
[[obstacle]]
name = "ramp"
shape = "ramp"
size_mm = [{}, {}, {}]
position_mm = [0.0, {}, 0.0]
rotation_deg = [0.0, {deg}, 0.0]
restitution = 0.0
[[object]]
name = "ball"
shape = "sphere"
radius_mm = {}
mass_g = 10.0
friction = 0.8
restitution = 0.0
position_mm = [{}, {}, {}]
{FAR_ACTUATOR}"#,
                sim_table(contact),
                2e3 * hx,
                2e3 * hy,
                2e3 * hz,
                hy * 1e3,
                r * 1e3,
                centre.x * 1e3,
                centre.y * 1e3,
                centre.z * 1e3
            ));
            let mut sim = Sim::new(&s);
            // Let it settle onto the ramp (50 µm), then time the roll.
            sim.advance(20).unwrap();
            let p0 = sim.solid_states()[0].position;
            let v0 = sim.solid_states()[0].velocity;
            let t = 0.3;
            sim.advance((t / sim.dt()).round() as usize).unwrap();
            let d = sim.solid_states()[0].position - p0;
            let a = 5.0 / 7.0 * G * theta.sin();
            let down = turn * DVec3::new(-theta.cos(), -theta.sin(), 0.0);
            let what = format!("{}, ramp at {deg}°", contact.name);
            near(
                d.dot(down),
                v0.dot(down) * t + 0.5 * a * t * t,
                0.03,
                &format!("{what}: distance rolled (m)"),
            );
            let off = angle(d, down);
            assert!(off < 0.5, "{what}: {off:.2}° off the ramp's fall line");
        }
    }
}

/// A 64 × 64 PNG, 200 mm square and 10 mm high: a flat plateau of gray 200 in its middle 24
/// pixels (±38 mm), bumps of every gray elsewhere.
fn plateau_png(path: &std::path::Path) -> f64 {
    let img = image::GrayImage::from_fn(64, 64, |x, y| {
        let inside = (20..44).contains(&x) && (20..44).contains(&y);
        image::Luma([if inside {
            200
        } else {
            ((x * 37 + y * 91 + x * y * 13) % 256) as u8
        }])
    });
    img.save(path).unwrap();
    200.0 / 255.0 * 10.0
}

#[test]
fn a_block_comes_to_rest_on_a_heightfields_flat_patch_as_on_the_plane() {
    let dir = std::env::temp_dir().join(format!("jetflex-plateau-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let top_mm = plateau_png(&dir.join("plateau.png"));
    let block = |deg: f64, y_mm: f64| {
        format!(
            r#"[[object]]
name = "block"
size_mm = [40.0, 10.0, 30.0]
mass_g = 50.0
friction = 0.8
restitution = 0.0
position_mm = [0.0, {y_mm}, 0.0]
rotation_deg = [0.0, {deg}, 0.0]
{FAR_ACTUATOR}"#
        )
    };
    let rest = |src: String| {
        let s = crate::scene::Scene::parse(&dir.join("case.toml"), &src, &Default::default())
            .unwrap_or_else(|e| panic!("{e:#}\n{src}"));
        let mut sim = Sim::new(&s);
        let p0 = sim.solid_states()[0].position;
        sim.advance(1000).unwrap();
        let st = sim.solid_states()[0];
        (st.position, st.position - p0, st.velocity.length())
    };
    for contact in &contacts() {
        for deg in HEADINGS {
            let drop = top_mm + 5.0 + 1.0;
            let on_field = rest(format!(
                "{}[ground]\nfriction = 0.8\nrestitution = 0.0\n[ground.heightfield]\npng = \"plateau.png\"\nsize_mm = [200.0, 200.0]\nheight_mm = 10.0\n{}",
                sim_table(contact),
                block(deg, drop)
            ));
            let on_plane = rest(format!(
                "{}[ground]\ny_mm = {top_mm}\nfriction = 0.8\nrestitution = 0.0\n{}",
                sim_table(contact),
                block(deg, drop)
            ));
            let what = format!("{}, block at {deg}°", contact.name);
            for (name, (p, d, v)) in [("heightfield", on_field), ("plane", on_plane)] {
                let sideways = DVec3::new(d.x, 0.0, d.z).length();
                assert!(
                    sideways < 5e-5,
                    "{what} on the {name}: drifted {:.3} mm",
                    sideways * 1e3
                );
                assert!(v < 1e-3, "{what} on the {name}: still moving at {v} m/s");
                assert!(p.is_finite());
            }
            let dy = (on_field.0.y - on_plane.0.y).abs();
            assert!(
                dy < 1e-5,
                "{what}: rests {:.4} mm from where it rests on the plane",
                dy * 1e3
            );
            near(
                on_field.0.y,
                (top_mm + 5.0) * 1e-3,
                0.01,
                &format!("{what}: height (m)"),
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sphere_dropped_by_a_step_edge_rests_on_the_tread_its_centre_is_over_at_every_heading() {
    let (rise, r, edge) = (0.01, 0.008, 0.1);
    for contact in &contacts() {
        for deg in HEADINGS {
            let u = heading(deg);
            for offset in [0.003f64, -0.003] {
                let c = u * (edge + offset) + DVec3::Y * (rise + r + 0.001);
                let s = scene(&format!(
                    r#"{}
[ground]
friction = 0.8
restitution = 0.0
uphill = [{}, 0.0, {}]
[ground.stairs]
rise_mm = {}
tread_mm = 50.0
count = 1
start_mm = {}
[[object]]
name = "ball"
shape = "sphere"
radius_mm = {}
mass_g = 5.0
friction = 0.8
restitution = 0.0
position_mm = [{}, {}, {}]
{FAR_ACTUATOR}"#,
                    sim_table(contact),
                    u.x,
                    u.z,
                    rise * 1e3,
                    edge * 1e3,
                    r * 1e3,
                    c.x * 1e3,
                    c.y * 1e3,
                    c.z * 1e3
                ));
                let mut sim = Sim::new(&s);
                sim.advance(1000).unwrap();
                let p = sim.solid_states()[0].position;
                let along = p.dot(u);
                let what = format!(
                    "{}, step at {deg}°, dropped {:+.0} mm from the edge",
                    contact.name,
                    offset * 1e3
                );
                if offset > 0.0 {
                    assert!(
                        (p.y - (rise + r)).abs() < 1e-4,
                        "{what}: at y = {:.3} mm",
                        p.y * 1e3
                    );
                    assert!(along > edge, "{what}: at {:.1} mm along", along * 1e3);
                } else {
                    assert!((p.y - r).abs() < 1e-4, "{what}: at y = {:.3} mm", p.y * 1e3);
                    assert!(along < edge - r, "{what}: at {:.1} mm along", along * 1e3);
                }
            }
        }
    }
}

#[test]
fn a_box_slides_from_the_plane_onto_a_heightfield_at_its_height_as_on_the_plane() {
    // A 150 g box (the quadruped's chassis) sent at 0.6 m/s on μ = 0.2 slides 91.7 mm to rest;
    // 10 mm ahead of its front lies the border of an all-black heightfield, level with the
    // plane. Without the heightfield's skirt it stopped dead at the seam (9.3 mm); over the
    // skirt it slides on within 10% of the plane's distance, in every direction across the
    // border.
    let dir = std::env::temp_dir().join(format!("jetflex-seam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    image::GrayImage::from_pixel(64, 64, image::Luma([0]))
        .save(dir.join("black.png"))
        .unwrap();
    let (mu, v0) = (0.2, 0.6);
    let free = v0 * v0 / (2.0 * mu * G);
    for contact in &contacts() {
        for deg in HEADINGS {
            let u = heading(deg);
            // The patch's border crosses the heading's line 60 mm out (at a corner of its 400 mm
            // square for the diagonal headings, obliquely for the others).
            let c = u * (0.06 + 0.2 / u.x.abs().max(u.z.abs()));
            let src = format!(
                "{}[ground]\nfriction = {mu}\nrestitution = 0.0\n[ground.heightfield]\npng = \"black.png\"\nsize_mm = [400.0, 400.0]\nheight_mm = 1.0\ncenter_mm = [{}, {}]\n[[object]]\nname = \"block\"\nsize_mm = [100.0, 20.0, 40.0]\nmass_g = 150.0\nfriction = {mu}\nrestitution = 0.0\nposition_mm = [0.0, 10.0, 0.0]\nrotation_deg = [0.0, {deg}, 0.0]\n{FAR_ACTUATOR}",
                sim_table(contact),
                c.x * 1e3,
                c.z * 1e3
            );
            let s = crate::scene::Scene::parse(&dir.join("c.toml"), &src, &Default::default())
                .unwrap_or_else(|e| panic!("heading {deg}°: {e:#}"));
            let mut sim = Sim::new(&s);
            {
                let w = sim
                    .worlds
                    .iter_mut()
                    .find(|w| !w.solids.is_empty())
                    .unwrap();
                let h = w.solids[0].handle.unwrap();
                w.bodies_mut()[h].set_linvel((u * v0).as_vec3(), true);
            }
            sim.advance(1000).unwrap();
            let d = sim.solid_states()[0].position.dot(u);
            eprintln!(
                "{}, heading {deg}°: {:.1} mm (plane: {:.1})",
                contact.name,
                d * 1e3,
                free * 1e3
            );
            near(
                d,
                free,
                0.10,
                &format!(
                    "{}, heading {deg}°: distance slid across the seam (m)",
                    contact.name
                ),
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_box_flush_on_a_flat_heightfield_is_on_it_not_inside_it() {
    // parry3d reads a face lying exactly on a heightfield's flat cells (here a plateau 5 mm up)
    // as the box's whole height inside it; the start check must not refuse a box resting there,
    // and must refuse one sunk 1 mm into it.
    let dir = std::env::temp_dir().join(format!("jetflex-flush-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    image::GrayImage::from_pixel(16, 16, image::Luma([255]))
        .save(dir.join("white.png"))
        .unwrap();
    let src = |y_mm: f64, deg: f64| {
        format!(
            "[ground]\n[ground.heightfield]\npng = \"white.png\"\nsize_mm = [300.0, 300.0]\nheight_mm = 5.0\n[[object]]\nname = \"block\"\nsize_mm = [100.0, 20.0, 40.0]\nmass_g = 150.0\nposition_mm = [0.0, {y_mm}, 0.0]\nrotation_deg = [0.0, {deg}, 0.0]\n{FAR_ACTUATOR}"
        )
    };
    let parse =
        |s: String| crate::scene::Scene::parse(&dir.join("c.toml"), &s, &Default::default());
    for deg in HEADINGS {
        assert!(parse(src(15.0, deg)).is_ok(), "flush at {deg}°");
        let e = parse(src(14.0, deg)).unwrap_err().to_string();
        assert!(
            e.contains("starts 1.0 mm inside the ground's heightfield"),
            "{deg}°: {e}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
