//! The physics overlays ("see the physics"): [`Sim::marks`] turns the state of the Rapier worlds
//! into plain [`Mark`]s (lines, arrows, dots in world metres) that the renderer draws over the
//! shaded scene:
//!
//! - [`Overlay::Contacts`]: every contact point that carried a normal impulse λ in the last
//!   step, a dot, and an arrow of the normal force F = λ / dt on the body it holds (a moving
//!   body against a fixed one: the moving one; two moving bodies: the one pushed upward), of
//!   length F × [`Sim::overlay_scale`].
//! - [`Overlay::Thrust`]: each jet's thrust as the next step applies it at the tip
//!   (perpendicular to the tip segment, in the bending plane, signed by the switch; F = ρQ²/A
//!   away from a switch), an arrow from the tip of length |F| × scale.
//! - [`Overlay::Joints`]: each revolute joint's anchor (the child segment's base end) with the
//!   child segment's axes: x (along the chain) red, y (lateral, the thrust's line) green, z (the
//!   hinge axis) blue, each half a segment long.
//! - [`Overlay::Com`]: the centre of mass of each body with everything mounted on it (clamps,
//!   segments) and of each loose object, a dot, with a vertical line down to the ground and a
//!   dot there (a ray cast down on the ground and terrain; without them, the reference plane).
//! - [`Overlay::Support`]: for each body, the convex hull (seen from above) of the ground
//!   contacts of its legs in stance, a closed loop; two contacts draw a segment, one a dot.
//!
//! Colours: [`colors`]. Nothing here changes the simulation: it only reads it.

use glam::{DVec2, Vec3};
use rapier3d::prelude::*;

use super::chain::{carrier_of, is_leg};
use super::sim::Sim;
use super::world::World;
use crate::frame::Mark;
pub use crate::scene::Overlay;
use crate::scene::Role;

/// The overlays' colours (sRGB): apart from each other where they are drawn together (the
/// centre of mass, the support polygon and the contacts above all; the joint axes keep the
/// usual x red, y green, z blue) and from the scene's own (the actuators' orange and teal, the
/// light-blue jets, the amber objects, the greys).
pub mod colors {
    /// Contact points and their normal forces: magenta.
    pub const CONTACT: [u8; 3] = [210, 0, 210];
    /// Jet thrust: deep blue.
    pub const THRUST: [u8; 3] = [20, 40, 200];
    /// A joint's x axis (along the chain): red.
    pub const JOINT_X: [u8; 3] = [230, 30, 30];
    /// A joint's y axis (lateral): green.
    pub const JOINT_Y: [u8; 3] = [30, 170, 30];
    /// A joint's z axis (the hinge): blue.
    pub const JOINT_Z: [u8; 3] = [40, 110, 255];
    /// Centres of mass and their ground projections: red.
    pub const COM: [u8; 3] = [225, 20, 20];
    /// The support polygon: green.
    pub const SUPPORT: [u8; 3] = [0, 150, 70];
}

/// One contact's normal force, as [`Overlay::Contacts`] draws it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// The contact point (m): the middle of the two surfaces' solver points.
    pub point: Vec3,
    /// The normal force (N) on the body it is drawn for: λ / dt along the contact normal.
    pub force: Vec3,
    /// The contact is between the ground (or terrain) and a leg, the leg of this solid.
    pub leg_on_ground: Option<usize>,
}

/// The legend of the force arrows: `arrows: 10 mm = 0.25 N` at `m_per_newton` metres per newton.
pub fn force_legend(m_per_newton: f64) -> String {
    let n = 0.01 / m_per_newton;
    // Three significant digits, trailing zeros dropped.
    let decimals = (2 - n.log10().floor() as i32).max(0) as usize;
    let s = format!("{n:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    format!("arrows: 10 mm = {s} N")
}

impl Sim {
    /// The marks of the overlays `which`, in that order (see the module docs), at the current
    /// state; contact forces are those of the last step (none before the first).
    pub fn marks(&self, which: &[Overlay]) -> Vec<Mark> {
        let mut out = Vec::new();
        let scale = self.overlay_scale() as f32;
        for o in which {
            match o {
                Overlay::Contacts => {
                    for c in self.contact_forces() {
                        out.push(Mark::Dot {
                            at: c.point,
                            color: colors::CONTACT,
                        });
                        out.push(Mark::Line {
                            from: c.point,
                            to: c.point + c.force * scale,
                            color: colors::CONTACT,
                            arrow: true,
                        });
                    }
                }
                Overlay::Thrust => {
                    for (from, force) in self.thrusts() {
                        if force != Vec3::ZERO {
                            out.push(Mark::Line {
                                from,
                                to: from + force * scale,
                                color: colors::THRUST,
                                arrow: true,
                            });
                        }
                    }
                }
                Overlay::Joints => out.extend(self.joint_marks()),
                Overlay::Com => {
                    for (com, ground) in self.centres_of_mass() {
                        out.push(Mark::Dot {
                            at: com,
                            color: colors::COM,
                        });
                        if let Some(g) = ground {
                            out.push(Mark::Line {
                                from: com,
                                to: g,
                                color: colors::COM,
                                arrow: false,
                            });
                            out.push(Mark::Dot {
                                at: g,
                                color: colors::COM,
                            });
                        }
                    }
                }
                Overlay::Support => {
                    for hull in self.support_polygons() {
                        match hull.as_slice() {
                            [] => {}
                            [p] => out.push(Mark::Dot {
                                at: *p,
                                color: colors::SUPPORT,
                            }),
                            [a, b] => out.push(Mark::Line {
                                from: *a,
                                to: *b,
                                color: colors::SUPPORT,
                                arrow: false,
                            }),
                            ps => {
                                for (k, a) in ps.iter().enumerate() {
                                    out.push(Mark::Line {
                                        from: *a,
                                        to: ps[(k + 1) % ps.len()],
                                        color: colors::SUPPORT,
                                        arrow: false,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// Every contact point of every world that carried a normal impulse in the last step, with
    /// its normal force (see [`ContactForce`]), in Rapier's (deterministic) pair order.
    pub fn contact_forces(&self) -> Vec<ContactForce> {
        let dt = self.dt() as f32;
        self.worlds
            .iter()
            .flat_map(|w| world_contacts(w, dt))
            .collect()
    }

    /// Each actuator's tip and the thrust (N) the next step applies there, in scene order: the
    /// tip segment's lateral direction times the jet's signed step thrust (zero when stalled).
    pub fn thrusts(&self) -> Vec<(Vec3, Vec3)> {
        self.actuators_in_worlds()
            .map(|(a, bodies)| {
                let (tip, _, lateral) = a.tip(bodies);
                (tip, lateral * a.jet.step_thrust() as f32)
            })
            .collect()
    }

    /// For each solid in the world (bodies first, in scene order; an object that appears
    /// later is left out until it does): the centre of mass of the body with the
    /// clamps and segments of the actuators mounted on it (a loose object's own), and the point
    /// below it on the ground or terrain (the reference plane where there is none under it;
    /// `None` without either).
    pub fn centres_of_mass(&self) -> Vec<(Vec3, Option<Vec3>)> {
        let mut out = Vec::new();
        for w in &self.worlds {
            let bodies = w.bodies();
            for (s, solid) in w.solids.iter().enumerate() {
                // The model's masses and centres (Rapier computes its own only at the first
                // step): a solid's is its shape's centre (uniform density), a segment's its
                // middle, a clamp's its mount point.
                let Some(handle) = solid.handle else {
                    // An object not there yet (`spawn_at_s`) has no centre to show.
                    continue;
                };
                let m0 = solid.spec.mass as f32;
                let (mut m, mut mc) = (m0, bodies[handle].position().translation * m0);
                if solid.spec.role == Role::Body {
                    for a in w.actuators.iter().filter(|a| a.spec.mount == Some(s)) {
                        let ms = a.calibration.segment_mass as f32;
                        for h in &a.segments {
                            m += ms;
                            mc += bodies[*h].position().translation * ms;
                        }
                        let mr = super::chain::CLAMP_MASS as f32;
                        m += mr;
                        mc += bodies[a.root].position().translation * mr;
                    }
                }
                let com = mc / m;
                out.push((com, self.ground_below(w, com)));
            }
        }
        out
    }

    /// For each body (in scene order; loose objects have none): the support polygon, the convex
    /// hull seen from above (in x and z) of the points where its legs pressed on the ground in
    /// the last step, counter-clockwise seen from above; fewer than 3 points when the contacts
    /// are fewer or on one line.
    pub fn support_polygons(&self) -> Vec<Vec<Vec3>> {
        let dt = self.dt() as f32;
        let mut out = Vec::new();
        for w in &self.worlds {
            let contacts = world_contacts(w, dt);
            for (s, solid) in w.solids.iter().enumerate() {
                if solid.spec.role != Role::Body {
                    continue;
                }
                let points: Vec<Vec3> = contacts
                    .iter()
                    .filter(|c| c.leg_on_ground == Some(s))
                    .map(|c| c.point)
                    .collect();
                out.push(convex_hull_xz(&points));
            }
        }
        out
    }

    /// The joint frames: at each segment's base end (its joint with the previous segment, the
    /// first one's with the mount), its x, y and z axes, half a segment long.
    fn joint_marks(&self) -> Vec<Mark> {
        let mut out = Vec::new();
        for (a, bodies) in self.actuators_in_worlds() {
            let h = a.calibration.segment_length as f32;
            for s in &a.segments {
                let pose = bodies[*s].position();
                let anchor = pose * Vec3::new(-0.5 * h, 0.0, 0.0);
                for (axis, color) in [
                    (Vec3::X, colors::JOINT_X),
                    (Vec3::Y, colors::JOINT_Y),
                    (Vec3::Z, colors::JOINT_Z),
                ] {
                    out.push(Mark::Line {
                        from: anchor,
                        to: anchor + pose.rotation * axis * (0.5 * h),
                        color,
                        arrow: false,
                    });
                }
            }
        }
        out
    }

    /// The point straight below `p` on `w`'s ground or terrain (the highest hit of a ray cast
    /// down), else on the reference plane.
    fn ground_below(&self, w: &World, p: Vec3) -> Option<Vec3> {
        let physics = w.physics();
        let ray = Ray::new(p, -Vec3::Y);
        let hit = w
            .ground_colliders()
            .iter()
            .filter_map(|&g| {
                let co = &physics.colliders[g];
                co.shape().cast_ray(co.position(), &ray, f32::MAX, true)
            })
            .min_by(f32::total_cmp);
        match hit {
            Some(t) => Some(ray.point_at(t)),
            None => self
                .plane_y()
                .map(|y| Vec3::new(p.x, y as f32, p.z))
                .filter(|g| g.y <= p.y),
        }
    }
}

/// The contacts of one world that carried a normal impulse in the last step.
fn world_contacts(w: &World, dt: f32) -> Vec<ContactForce> {
    let physics = w.physics();
    let (bodies, colliders) = (&physics.bodies, &physics.colliders);
    let ground = w.ground_colliders();
    let moving = |c: ColliderHandle| {
        colliders[c]
            .parent()
            .is_some_and(|b| bodies[b].is_dynamic())
    };
    let mut out = Vec::new();
    for pair in physics.contact_pairs() {
        let (c1, c2) = (pair.collider1, pair.collider2);
        let leg_on_ground = |leg: ColliderHandle, other: ColliderHandle| {
            let tag = colliders[leg].user_data;
            (ground.contains(&other) && is_leg(tag))
                .then(|| carrier_of(tag))
                .flatten()
        };
        let leg_on_ground = leg_on_ground(c1, c2).or_else(|| leg_on_ground(c2, c1));
        for m in pair.solver_manifolds() {
            // The force on collider 2's body is +n·λ/dt (n points from 1 to 2), on 1's −n·λ/dt.
            let n = m.data.normal;
            for sc in &m.data.solver_contacts {
                let [id] = sc.contact_indices();
                let Some(point) = m.points.get(id as usize) else {
                    continue;
                };
                let impulse = point.data.impulse;
                if !impulse.is_finite() || impulse <= 0.0 {
                    continue;
                }
                let (p1, p2) = m.data.solver_contact_world_points(sc, bodies);
                let on2 = n * (impulse / dt);
                let force = match (moving(c1), moving(c2)) {
                    (true, false) => -on2,
                    (false, true) => on2,
                    // Two moving bodies: the one the contact holds up.
                    _ if on2.y < 0.0 => -on2,
                    _ => on2,
                };
                out.push(ContactForce {
                    point: 0.5 * (p1 + p2),
                    force,
                    leg_on_ground,
                });
            }
        }
    }
    out
}

/// A hull vertex closer than this to the line through its neighbours is dropped (m): the
/// contacts along one edge of a foot differ by float noise.
const COLLINEAR_M: f64 = 1e-5;

/// The convex hull of `points` seen from above (in x and z; each keeps its own height),
/// counter-clockwise seen from above (+y), from the point of least x (then z); collinear (within
/// [`COLLINEAR_M`]) and repeated points dropped (Andrew's monotone chain).
pub(crate) fn convex_hull_xz(points: &[Vec3]) -> Vec<Vec3> {
    let mut ps: Vec<(DVec2, Vec3)> = points
        .iter()
        .map(|p| (DVec2::new(f64::from(p.x), f64::from(p.z)), *p))
        .collect();
    ps.sort_by(|a, b| a.0.x.total_cmp(&b.0.x).then(a.0.y.total_cmp(&b.0.y)));
    ps.dedup_by(|a, b| (a.0 - b.0).length() < 1e-9);
    if ps.len() < 3 {
        return ps.into_iter().map(|(_, p)| p).collect();
    }
    // Seen from above (+y) with x right, z points down the page: a turn from x towards −z is
    // counter-clockwise. cross > 0 ⇔ a → b → c turns counter-clockwise seen from +y.
    let cross = |o: DVec2, a: DVec2, b: DVec2| -((a - o).perp_dot(b - o));
    let mut hull: Vec<(DVec2, Vec3)> = Vec::with_capacity(2 * ps.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(DVec2, Vec3)>> = if pass == 0 {
            Box::new(ps.iter())
        } else {
            Box::new(ps.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2].0, hull[hull.len() - 1].0, p.0) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop(); // the last point starts the other half
    }
    // Points along one edge reach the chain in the order of their float noise across it: drop,
    // round the loop, every vertex still within the tolerance of its neighbours' line.
    let mut k = 0;
    while hull.len() >= 3 && k < hull.len() {
        let n = hull.len();
        let (o, a, b) = (hull[(k + n - 1) % n].0, hull[k].0, hull[(k + 1) % n].0);
        if cross(o, a, b) <= COLLINEAR_M * (b - o).length() {
            hull.remove(k);
            k = k.saturating_sub(1);
        } else {
            k += 1;
        }
    }
    hull.into_iter().map(|(_, p)| p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlay_names_round_trip() {
        for (o, n) in Overlay::ALL.iter().zip(Overlay::NAMES) {
            assert_eq!(Overlay::parse(n), Some(*o));
            assert_eq!(o.name(), n);
        }
        assert_eq!(Overlay::parse("forces"), None);
    }

    #[test]
    fn the_legend_reads_newtons_per_10_mm() {
        assert_eq!(force_legend(0.040), "arrows: 10 mm = 0.25 N");
        assert_eq!(force_legend(0.010), "arrows: 10 mm = 1 N");
        assert_eq!(force_legend(0.003), "arrows: 10 mm = 3.33 N");
        assert_eq!(force_legend(1.0), "arrows: 10 mm = 0.01 N");
        assert_eq!(force_legend(0.0001), "arrows: 10 mm = 100 N");
    }

    /// Against a hull written out by hand: a square's corners with points inside, on an edge
    /// and repeated.
    #[test]
    fn hull_of_a_square_with_clutter() {
        let p = |x: f32, z: f32| Vec3::new(x, 0.0, z);
        let pts = [
            p(0.5, 0.5),
            p(1.0, 1.0),
            p(0.0, 0.0),
            p(0.5, 0.0), // on an edge: dropped
            p(1.0, 0.0),
            p(0.2, 0.7),
            p(0.0, 1.0),
            p(1.0, 1.0), // repeated
        ];
        let hull = convex_hull_xz(&pts);
        // Counter-clockwise seen from +y: from (0,0) towards −z is impossible, so the order is
        // (0,0) → (0,1) → (1,1) → (1,0) (x right, z down the page).
        assert_eq!(
            hull,
            vec![p(0.0, 0.0), p(0.0, 1.0), p(1.0, 1.0), p(1.0, 0.0)]
        );
        assert_eq!(
            convex_hull_xz(&[p(0.0, 0.0), p(0.5, 0.0), p(1.0, 0.0)]).len(),
            2
        );
        assert_eq!(convex_hull_xz(&[p(0.3, 0.2)]), vec![p(0.3, 0.2)]);
        assert!(convex_hull_xz(&[]).is_empty());
    }
}
