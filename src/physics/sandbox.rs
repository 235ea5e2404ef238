//! The sandbox's hands on a running [`Sim`] (`jetflex view`): the body under a picking ray
//! (parry3d's ray casts against the shapes as drawn), a spring-damper pull of a grabbed point
//! toward a target or a twist toward an orientation (applied inside the step, like the jets'
//! thrust, so a run nothing pulls on is the same bits as `run`'s), objects dropped in and
//! deleted, and the snapshots a rewind restores.
//!
//! The pull's spring is sized by what it pulls: the grabbed body's whole assembly (a robot's
//! body with its legs, an actuator on a fixed base, a loose object) answers it as a
//! critically damped oscillator of [`PULL_HZ`], whatever its mass: k = m·ω², c = 2·m·ω. A twist
//! does the same with the assembly's moment of inertia about its centre of mass.

use glam::{Quat, Vec3};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{Ball, Capsule, Cuboid};
use rapier3d::prelude::*;

use super::push::{Push, Pushed};
use super::world::{SolidBody, World};
use super::{ActuatorBody, Sim};
use crate::scene::{Role, Shape, SolidSpec};

/// Natural frequency of the pull's and the twist's springs on the grabbed assembly (Hz).
pub const PULL_HZ: f32 = 4.0;

/// A body under the cursor, as [`Sim::pick`] found it.
#[derive(Clone, Debug, PartialEq)]
pub struct Grab {
    world: usize,
    body: RigidBodyHandle,
    /// The point hit (m).
    pub point: Vec3,
    /// Its distance along the ray (m).
    pub distance: f32,
    /// The hit point in the body's frame.
    local: Vec3,
    /// The body's orientation when grabbed.
    rotation: Quat,
    /// What was hit, e.g. "actuator `leg_fl`, segment 3" or "body `chassis`".
    pub label: String,
    /// Mass of the assembly the body belongs to (kg).
    pub mass: f32,
    /// Its moment of inertia about its centre of mass, the largest principal one (kg·m²).
    pub inertia: f32,
}

/// The simulation's state at one step, to go back to ([`Sim::restore`]): every world's
/// Rapier sets (bodies, colliders, joints, islands, broad and narrow phase with the contacts'
/// warm-start impulses) and jetflex's own (jets and their switches, schedules, solids, the
/// step count), without the recorded history (a restore cuts that back instead).
pub struct Snapshot {
    worlds: Vec<World>,
}

impl Snapshot {
    pub(crate) fn worlds(&self) -> &[World] {
        &self.worlds
    }

    /// Simulated time of the snapshot (s).
    pub fn time(&self) -> f64 {
        self.worlds[0].time
    }
}

impl Sim {
    /// The nearest moving body whose drawn shape (a segment's box, a solid's shape) the ray
    /// from `origin` along `dir` hits, within `max` metres.
    pub fn pick(&self, origin: Vec3, dir: Vec3, max: f32) -> Option<Grab> {
        let ray = Ray::new(origin, dir.normalize_or_zero());
        let mut best: Option<(f32, usize, RigidBodyHandle, String)> = None;
        let mut consider =
            |t: Option<f32>, w: usize, h: RigidBodyHandle, label: &dyn Fn() -> String| {
                if let Some(t) = t
                    && best.as_ref().is_none_or(|b| t < b.0)
                {
                    best = Some((t, w, h, label()));
                }
            };
        for (w, world) in self.worlds.iter().enumerate() {
            let bodies = world.bodies();
            for a in &world.actuators {
                let h = a.calibration.segment_length as f32;
                let shape = Cuboid::new(Vec3::new(
                    0.5 * h,
                    0.5 * a.spec.thickness as f32,
                    0.5 * a.spec.width as f32,
                ));
                for (j, &seg) in a.segments.iter().enumerate() {
                    let t = shape.cast_ray(bodies[seg].position(), &ray, max, true);
                    consider(t, w, seg, &|| {
                        format!("actuator `{}`, segment {}", a.spec.name, j + 1)
                    });
                }
            }
            for s in &world.solids {
                let Some(hd) = s.handle else { continue };
                let pose = bodies[hd].position();
                let t = match s.spec.shape {
                    Shape::Box { half_extents } => {
                        Cuboid::new(half_extents.as_vec3()).cast_ray(pose, &ray, max, true)
                    }
                    Shape::Capsule {
                        radius,
                        half_length,
                    } => Capsule::new_x(half_length as f32, radius as f32)
                        .cast_ray(pose, &ray, max, true),
                    Shape::Sphere { radius } => {
                        Ball::new(radius as f32).cast_ray(pose, &ray, max, true)
                    }
                };
                consider(t, w, hd, &|| {
                    format!("{} `{}`", s.spec.role.table(), s.spec.name)
                });
            }
        }
        let (distance, w, body, label) = best?;
        let world = &self.worlds[w];
        let point = ray.origin + ray.dir * distance;
        let rb = &world.bodies()[body];
        let (mass, inertia) = world.assembly_of(body);
        Some(Grab {
            world: w,
            body,
            point,
            distance,
            local: rb.position().inverse_transform_point(point),
            rotation: *rb.rotation(),
            label,
            mass,
            inertia,
        })
    }

    /// The nearest surface the ray hits (m): a moving body as drawn, a collider (the ground,
    /// terrain, obstacles), or the reference plane.
    pub fn surface_hit(&self, origin: Vec3, dir: Vec3, max: f32) -> Option<Vec3> {
        let dir = dir.normalize_or_zero();
        let ray = Ray::new(origin, dir);
        let mut best = self.pick(origin, dir, max).map(|g| g.distance);
        for w in &self.worlds {
            if let Some(t) = w.cast_ray(&ray, max)
                && best.is_none_or(|b| t < b)
            {
                best = Some(t);
            }
        }
        if best.is_none()
            && let Some(y) = self.plane_y()
            && dir.y != 0.0
        {
            let t = (y as f32 - origin.y) / dir.y;
            best = (t > 0.0 && t <= max).then_some(t);
        }
        best.map(|t| origin + dir * t)
    }

    /// Pulls `grab`'s point toward `target` (m) from the next step on, until released.
    pub fn pull(&mut self, grab: &Grab, target: Vec3) {
        let omega = 2.0 * std::f32::consts::PI * PULL_HZ;
        self.set_push(
            grab.world,
            Push::Pull {
                body: grab.body,
                local: grab.local,
                target,
                stiffness: grab.mass * omega * omega,
                damping: 2.0 * grab.mass * omega,
            },
        );
    }

    /// Turns `grab`'s body toward its orientation when grabbed turned by `turn` (world frame)
    /// from the next step on, until released.
    pub fn twist(&mut self, grab: &Grab, turn: Quat) {
        let omega = 2.0 * std::f32::consts::PI * PULL_HZ;
        self.set_push(
            grab.world,
            Push::Twist {
                body: grab.body,
                target: (turn * grab.rotation).normalize(),
                stiffness: grab.inertia * omega * omega,
                damping: 2.0 * grab.inertia * omega,
            },
        );
    }

    fn set_push(&mut self, world: usize, push: Push) {
        for (w, wd) in self.worlds.iter_mut().enumerate() {
            wd.push = (w == world).then_some(push);
        }
    }

    /// Lets go: no push from the next step on.
    pub fn release(&mut self) {
        for w in &mut self.worlds {
            w.push = None;
            w.pushed = None;
        }
    }

    /// What the push applied in the last step, if one is on.
    pub fn pushed(&self) -> Option<Pushed> {
        self.worlds
            .iter()
            .find(|w| w.push.is_some())
            .and_then(|w| w.pushed)
    }

    /// Drops an object into the scene at the coming step, at rest at `spec`'s position; its
    /// `spawn_at` is set to now and its index to the next object's. Only a scene with solids
    /// (one world, with colliders) takes one: elsewhere nothing could touch it.
    pub fn drop_object(&mut self, mut spec: SolidSpec) -> Result<SolidSpec, String> {
        let [world] = self.worlds.as_mut_slice() else {
            return Err(format!(
                "this scene's parts are stepped in {} separate worlds that cannot touch: add an [[object]] to the scene file to drop things into it",
                self.worlds.len()
            ));
        };
        if !world.has_solids {
            return Err(
                "this scene has no [[body]] or [[object]], so its actuators have no colliders: add an [[object]] to the scene file to drop things into it"
                    .into(),
            );
        }
        spec.role = Role::Object;
        spec.index = world
            .solids
            .iter()
            .filter(|s| s.spec.role == Role::Object)
            .count();
        spec.spawn_at = Some(world.time);
        if world.solids.iter().any(|s| s.spec.name == spec.name)
            || world.actuators.iter().any(|a| a.spec.name == spec.name)
        {
            return Err(format!("the name `{}` is taken", spec.name));
        }
        world.solids.push(SolidBody {
            spec: spec.clone(),
            handle: None,
        });
        // Its recorded history: where it appears, at every step before.
        if let Some((_, sols)) = world.history.as_mut() {
            let steps = sols.first().map_or(0, |h| h.position.len());
            let mut h = super::history::SolidHistory::with_capacity(steps);
            h.position.resize(steps, spec.position);
            h.rotation.resize(steps, spec.rotation);
            h.grounded.resize(steps, false);
            sols.push(h);
        }
        Ok(spec)
    }

    /// Removes the dropped object named `name` (one with `spawn_at`; the scene's own stay);
    /// later objects move down one index.
    pub fn remove_object(&mut self, name: &str) -> Result<(), String> {
        let [world] = self.worlds.as_mut_slice() else {
            return Err(format!("no dropped object `{name}`"));
        };
        world.remove_solid(name)
    }

    /// The state now, to come back to with [`Self::restore`].
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            worlds: self.worlds.iter().map(World::snapshot).collect(),
        }
    }

    /// Goes back to `snap`: every world as it was then (the push released), the recorded
    /// history cut back to that step. Stepping on from here gives the same bits as stepping
    /// on from there did.
    pub fn restore(&mut self, snap: &Snapshot) {
        for (w, s) in self.worlds.iter_mut().zip(&snap.worlds) {
            w.restore(s);
        }
    }
}

impl World {
    /// Mass (kg) and largest principal moment of inertia about its centre of mass (kg·m²) of
    /// the assembly `body` belongs to: a body with the actuators mounted on it, an actuator on
    /// a fixed base, a loose object.
    fn assembly_of(&self, body: RigidBodyHandle) -> (f32, f32) {
        let mounted_on = |a: &ActuatorBody| a.spec.mount;
        let solid = self
            .solids
            .iter()
            .position(|s| s.handle == Some(body))
            .or_else(|| {
                self.actuators
                    .iter()
                    .find(|a| a.segments.contains(&body))
                    .and_then(mounted_on)
            });
        let mut parts: Vec<RigidBodyHandle> = Vec::new();
        match solid {
            Some(s) => {
                parts.extend(self.solids[s].handle);
                for a in self.actuators.iter().filter(|a| a.spec.mount == Some(s)) {
                    parts.extend(&a.segments);
                }
            }
            None => {
                if let Some(a) = self.actuators.iter().find(|a| a.segments.contains(&body)) {
                    parts.extend(&a.segments);
                }
            }
        }
        let bodies = self.bodies();
        let mass: f32 = parts.iter().map(|h| bodies[*h].mass()).sum();
        let com = parts
            .iter()
            .map(|h| bodies[*h].mass() * bodies[*h].center_of_mass())
            .sum::<Vec3>()
            / mass.max(f32::MIN_POSITIVE);
        // About the common centre of mass: each part's own (its largest principal moment, a
        // bound on the others) plus m·r² (parallel axes).
        let inertia: f32 = parts
            .iter()
            .map(|h| {
                let rb = &bodies[*h];
                let own = rb
                    .mass_properties()
                    .local_mprops
                    .principal_inertia()
                    .max_element();
                own + rb.mass() * (rb.center_of_mass() - com).length_squared()
            })
            .sum();
        (mass, inertia)
    }

    /// Removes the dropped object `name` from the world and the history; later solids'
    /// colliders are tagged with their new index.
    fn remove_solid(&mut self, name: &str) -> Result<(), String> {
        let Some(i) = self
            .solids
            .iter()
            .position(|s| s.spec.name == name && s.spec.spawn_at.is_some())
        else {
            return Err(format!("no dropped object `{name}`"));
        };
        if let Some(h) = self.solids[i].handle {
            if self.push.is_some_and(|p| p.body() == h) {
                self.push = None;
                self.pushed = None;
            }
            self.remove_body(h);
        }
        self.solids.remove(i);
        if let Some((_, sols)) = self.history.as_mut() {
            sols.remove(i);
        }
        let mut moved = Vec::new();
        for (k, s) in self.solids.iter_mut().enumerate().skip(i) {
            if s.spec.role == Role::Object {
                s.spec.index -= 1;
            }
            moved.extend(s.handle.map(|h| (h, k)));
        }
        for (h, k) in moved {
            self.retag(h, k);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use glam::{DVec3, Vec3};

    use super::super::contact_tests::{FAR_ACTUATOR, scene};
    use super::*;
    use crate::scene::Overrides;

    const G: f64 = 9.81;

    /// A ground, no friction against it, and `objects` (TOML tables).
    fn world(objects: &str) -> Sim {
        Sim::new(&scene(&format!(
            "[sim]\ndt = 0.0005\nduration = 3.0\n[ground]\nfriction = 0.8\nrestitution = 0.0\n{objects}\n{FAR_ACTUATOR}"
        )))
    }

    const BALL: &str = r#"
[[object]]
name = "ball"
shape = "sphere"
radius_mm = 10.0
mass_g = 30.0
restitution = 0.0
position_mm = [0.0, 10.0, 0.0]
"#;

    fn every_body(sim: &Sim) -> Vec<[u32; 13]> {
        sim.worlds
            .iter()
            .flat_map(|w| w.bodies().iter().map(|(_, rb)| rb))
            .map(|rb| {
                let p = rb.position();
                let (t, q, v, w) = (p.translation, p.rotation, rb.linvel(), rb.angvel());
                [
                    t.x, t.y, t.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z,
                ]
                .map(f32::to_bits)
            })
            .collect()
    }

    #[test]
    fn a_pulled_ball_hangs_below_its_target_by_g_over_omega_squared() {
        // Pulled up by its top point toward 60 mm above the ground, the ball hangs where the
        // spring k = m·ω² holds its weight: g/ω² below the target (15.5 mm at 4 Hz), at rest
        // (critically damped). Reference: the statics of the spring, by hand.
        let mut sim = world(BALL);
        let grab = sim
            .pick(Vec3::new(0.0, 0.5, 0.0), Vec3::NEG_Y, 1.0)
            .expect("the ball is under the ray");
        assert!(grab.label.contains("ball"), "{}", grab.label);
        assert!((grab.point.y - 0.020).abs() < 1e-5, "{:?}", grab.point);
        assert!((grab.mass - 0.030).abs() < 1e-6);
        let target = Vec3::new(0.0, 0.060, 0.0);
        sim.pull(&grab, target);
        sim.advance(4000).unwrap();
        let omega = 2.0 * std::f64::consts::PI * PULL_HZ as f64;
        let top = sim.solid_states()[0].position.y + 0.010;
        let want = 0.060 - G / (omega * omega);
        assert!((top - want).abs() < 2e-4, "top at {top} m, want {want} m");
        let f = sim.pushed().expect("a push").force;
        assert!((f.y as f64 - 0.030 * G).abs() < 1e-3 * 0.030 * G, "{f:?}");
        sim.release();
        sim.advance(2000).unwrap();
        assert!(sim.pushed().is_none());
        let y = sim.solid_states()[0].position.y;
        assert!((y - 0.010).abs() < 5e-4, "released, it falls back: {y}");
    }

    #[test]
    fn a_twisted_box_turns_to_the_orientation_asked_and_holds_it() {
        // Weightless, a box grabbed and twisted 60° about +Y turns there (the torsional
        // spring is critically damped at 4 Hz: settled well inside 1.5 s) and stays; the
        // torque then vanishes. Reference: the orientation asked, by hand.
        let mut sim = Sim::new(&scene(&format!(
            "[sim]\ndt = 0.0005\nduration = 3.0\ngravity = [0.0, 0.0, 0.0]\n[[object]]\nname = \"box\"\nsize_mm = [40.0, 10.0, 20.0]\nmass_g = 30.0\nposition_mm = [0.0, 100.0, 0.0]\n{FAR_ACTUATOR}"
        )));
        let grab = sim
            .pick(Vec3::new(0.0, 0.5, 0.0), Vec3::NEG_Y, 1.0)
            .expect("the box is under the ray");
        let turn = glam::Quat::from_axis_angle(Vec3::Y, 60f32.to_radians());
        sim.twist(&grab, turn);
        sim.advance(3000).unwrap();
        let q = sim.solid_states()[0].rotation.as_quat();
        let off = (q * turn.inverse()).to_axis_angle().1;
        let off = off.min(2.0 * std::f32::consts::PI - off);
        assert!(
            off.to_degrees() < 0.5,
            "{:.2}° from the orientation asked",
            off.to_degrees()
        );
        let p = sim.pushed().expect("a twist");
        assert_eq!(p.force, Vec3::ZERO);
        assert!(p.torque.length() < 1e-5, "{:?}", p.torque);
        let d = sim.solid_states()[0].position - DVec3::new(0.0, 0.1, 0.0);
        assert!(d.length() < 1e-4, "a twist does not move it: {d:?}");
    }

    #[test]
    fn a_dropped_box_appears_at_its_step_and_falls_freely() {
        // Dropped at t = 0.5 s with its bottom 100 mm up, it waits there, then falls as
        // y = y0 − g(t − t0)²/2 (the reference, by hand) until it lands.
        let mut sim = world(BALL);
        sim.advance(1000).unwrap();
        let spec = SolidSpec {
            name: "box".into(),
            role: Role::Object,
            index: 0,
            shape: Shape::Box {
                half_extents: DVec3::splat(0.010),
            },
            mass: 0.020,
            position: DVec3::new(0.2, 0.110, 0.0),
            rotation: glam::DQuat::IDENTITY,
            friction: 0.6,
            restitution: 0.0,
            forward: DVec3::X,
            spawn_at: None,
        };
        let dropped = sim
            .drop_object(spec.clone())
            .expect("a scene with solids takes it");
        assert_eq!((dropped.index, dropped.spawn_at), (1, Some(0.5)));
        assert!(sim.drop_object(spec.clone()).unwrap_err().contains("taken"));
        assert_eq!(sim.frame().solids.len(), 2, "drawn where it appears");
        sim.advance(200).unwrap(); // 0.1 s
        let y = sim.solid_states()[1].position.y;
        let want = 0.110 - 0.5 * G * 0.1 * 0.1;
        assert!((y - want).abs() < 2e-4, "{y} against {want}");
        sim.advance(1000).unwrap();
        let y = sim.solid_states()[1].position.y;
        assert!((y - 0.010).abs() < 5e-4, "landed: {y}");
        sim.remove_object("box").unwrap();
        assert_eq!(sim.solid_states().len(), 1);
        assert!(sim.remove_object("ball").is_err(), "the scene's own stay");
        // Elsewhere, a scene whose parts cannot touch anything refuses.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/model_d.toml");
        let mut d = Sim::new(&crate::scene::Scene::load(&path, &Overrides::default()).unwrap());
        assert!(d.drop_object(spec).unwrap_err().contains("[[object]]"));
    }

    #[test]
    fn a_ray_through_a_drawn_segment_picks_it() {
        // The conveyor's actuator c01: a ray from the camera through its drawn tip segment's
        // centre grabs that segment, whatever lies behind.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/conveyor.toml");
        let scene = crate::scene::Scene::load(&path, &Overrides::default()).unwrap();
        let sim = Sim::new(&scene);
        let i = scene
            .actuators
            .iter()
            .position(|a| a.name == "c01")
            .unwrap();
        let f = sim.frame();
        let tip = f.actuators[i].segments.last().unwrap().center;
        let eye = scene.render.camera.position;
        let g = sim.pick(eye, tip - eye, 10.0).expect("the segment is hit");
        assert!(g.label.contains("`c01`"), "{}", g.label);
        assert!(g.distance <= (tip - eye).length() + 1e-6);
    }

    #[test]
    fn a_restored_snapshot_steps_on_as_a_fresh_run_does_bit_for_bit() {
        // The quadruped (contacts, ratchet feet, a multibody per leg): snapshot at 1 s, on to
        // 2 s, back to 1 s, on to 2 s again: every body equals a fresh run's at 2 s.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/quadruped.toml");
        let scene = crate::scene::Scene::load(&path, &Overrides::default()).unwrap();
        let steps = |t: f64| (t / scene.sim.dt).round() as usize;
        let mut fresh = Sim::new(&scene);
        fresh.advance(steps(2.0)).unwrap();
        let mut sim = Sim::new(&scene);
        sim.record(16);
        sim.advance(steps(1.0)).unwrap();
        let snap = sim.snapshot();
        assert_eq!(snap.time(), sim.time());
        sim.advance(steps(1.0)).unwrap();
        assert_eq!(every_body(&sim), every_body(&fresh));
        sim.restore(&snap);
        assert_eq!(sim.time(), snap.time());
        assert_eq!(
            sim.recorded_since(0).t.len(),
            steps(1.0) + 1,
            "history cut back"
        );
        sim.advance(steps(1.0)).unwrap();
        assert_eq!(every_body(&sim), every_body(&fresh));
        assert_eq!(sim.recorded_since(0).t.len(), steps(2.0) + 1);
    }
}
