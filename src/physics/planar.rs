//! The chain of an actuator that can touch nothing, stepped in its own reduced coordinates.
//!
//! An actuator on a fixed base with no colliders (a "lone" chain of [`super::partition`]) is a
//! planar mechanism: every joint turns about the bending normal, nothing else acts on it but
//! its springs and dampers, gravity, the jet and a user's pull. Rapier steps it as a multibody
//! and pays for generality: each step it forms every link's 6×6 spatial quadratic forms into
//! the N×N mass matrix and factorises it (about 70 % of the time of twelve 10-segment chains;
//! benchmarks page, "Physics against MuJoCo"). Here the same chain is stepped in the plane:
//!
//! - Absolute segment angles φ (segment k's axis from the mount's axis) and their rates ω. The
//!   mass matrix in these coordinates is A_il = B_il cos(φ_i − φ_l) + δ_il J, with
//!   B_il = Σ_{k ≥ max(i,l)} m a_ki a_kl constant (a_ki = h for i < k, h/2 for i = k: the
//!   lever from joint i to segment k's centre), J the segment's calibrated inertia; the
//!   velocity terms are b_i = Σ_l B_il sin(φ_i − φ_l) ω_l² (Lagrange's equations of the chain).
//! - Relative joint angles θ = S⁻¹ φ (S: ones on and below the diagonal), in which the springs
//!   κ and dampers d act: M = Sᵀ A S, forces Sᵀ(Q − b) − κθ − dθ̇.
//! - The discrete scheme `chain.rs` gives Rapier's chain (its module docs): symplectic Euler
//!   with the damping implicit, (M + dt·D) θ̇⁺ = M θ̇ + dt (Sᵀ(Q − b) − Kθ), θ⁺ = θ + dt θ̇⁺.
//!
//! The forces Q are read off the segments' bodies (the jet's thrust and a pull, as added with
//! `add_force_at_point`, and gravity), and the new state is written back into them as poses and
//! velocities, so every reader of the world (the trace, the frames, the overlays, the rewind
//! ring) sees the chain as before. The state is kept in f64 and taken from the bodies again
//! whenever they were moved from outside (a rewind, `set_joint_angles`).

use glam::{DQuat, DVec2, DVec3};
use rapier3d::prelude::*;

use super::chain::ActuatorBody;

/// One lone chain's constants and state.
#[derive(Clone, Debug)]
pub(crate) struct PlanarChain {
    /// The segments' bodies, base to tip.
    segments: Vec<RigidBodyHandle>,
    /// The pivot (m) and the mount's frame (x = axis, y = lateral, z = normal).
    pivot: DVec3,
    frame: DQuat,
    /// Segment length (m), mass (kg), inertia about the normal (kg m²).
    h: f64,
    m: f64,
    j: f64,
    /// Joint springs (N m/rad) and dampers (N m s/rad), base to tip.
    kappa: Vec<f64>,
    damping: Vec<f64>,
    /// B_il (see the module docs), row-major N×N.
    b: Vec<f64>,
    /// Relative joint angles (rad) and their rates (rad/s).
    theta: Vec<f64>,
    theta_dot: Vec<f64>,
    /// The poses last written into the bodies: a body found elsewhere was moved from outside.
    written: Vec<Pose>,
    /// Scratch: the N×N system and the right-hand side.
    a: Vec<f64>,
    rhs: Vec<f64>,
    /// Scratch: absolute angles and rates, generalised forces, the angles' sines and cosines.
    phi: Vec<f64>,
    omega: Vec<f64>,
    q: Vec<f64>,
    sc: Vec<(f64, f64)>,
}

impl PlanarChain {
    /// The chain of `actuator` (on a fixed base, without colliders), in the state its bodies
    /// hold.
    pub(crate) fn new(actuator: &ActuatorBody, bodies: &RigidBodySet) -> Self {
        let cal = &actuator.calibration;
        let n = actuator.segments.len();
        let h = cal.segment_length;
        let m = cal.segment_mass;
        let lever = |k: usize, i: usize| match i.cmp(&k) {
            std::cmp::Ordering::Less => h,
            std::cmp::Ordering::Equal => 0.5 * h,
            std::cmp::Ordering::Greater => 0.0,
        };
        let mut b = vec![0.0; n * n];
        for i in 0..n {
            for l in 0..n {
                b[i * n + l] = (i.max(l)..n).map(|k| m * lever(k, i) * lever(k, l)).sum();
            }
        }
        let mount = actuator.mount_pose(bodies);
        let mut c = PlanarChain {
            segments: actuator.segments.clone(),
            pivot: mount.translation.as_dvec3(),
            frame: mount.rotation.as_dquat(),
            h,
            m,
            j: cal.segment_inertia,
            kappa: (0..n).map(|k| cal.stiffness_at(k)).collect(),
            damping: (0..n).map(|k| cal.damping_at(k)).collect(),
            b,
            theta: vec![0.0; n],
            theta_dot: vec![0.0; n],
            written: Vec::new(),
            a: vec![0.0; n * n],
            rhs: vec![0.0; n],
            phi: vec![0.0; n],
            omega: vec![0.0; n],
            q: vec![0.0; n],
            sc: vec![(0.0, 1.0); n],
        };
        c.read(bodies);
        c
    }

    /// The state from the bodies' poses and velocities.
    fn read(&mut self, bodies: &RigidBodySet) {
        let inv = self.frame.inverse();
        let (mut phi_prev, mut omega_prev) = (0.0, 0.0);
        for (k, h) in self.segments.iter().enumerate() {
            let rb = &bodies[*h];
            let axis = inv * (rb.position().rotation.as_dquat() * DVec3::X);
            let phi = axis.y.atan2(axis.x);
            let omega = (inv * rb.angvel().as_dvec3()).z;
            // A joint never turns half a revolution: the relative angle in (−π, π].
            let mut rel = phi - phi_prev;
            rel -= std::f64::consts::TAU
                * ((rel + std::f64::consts::PI) / std::f64::consts::TAU).floor();
            self.theta[k] = rel;
            self.theta_dot[k] = omega - omega_prev;
            phi_prev += rel;
            omega_prev = omega;
        }
        self.written = self
            .segments
            .iter()
            .map(|h| *bodies[*h].position())
            .collect();
    }

    /// One step of `dt` under `gravity` and the forces queued on the bodies; the new poses and
    /// velocities go into the bodies.
    pub(crate) fn step(&mut self, bodies: &mut RigidBodySet, dt: f64, gravity: DVec3) {
        let moved = self
            .segments
            .iter()
            .zip(&self.written)
            .any(|(h, p)| bodies[*h].position() != p);
        if moved {
            self.read(bodies);
        }
        let n = self.segments.len();
        let inv = self.frame.inverse();
        // Absolute angles and rates.
        let (phi, omega, q, sc) = (&mut self.phi, &mut self.omega, &mut self.q, &mut self.sc);
        let (mut p, mut w) = (0.0, 0.0);
        for k in 0..n {
            p += self.theta[k];
            w += self.theta_dot[k];
            phi[k] = p;
            omega[k] = w;
        }
        // Generalised forces in the absolute coordinates: Q_i = Σ_{k ≥ i} a_ki e⊥(φ_i)·F_k + τ_i.
        let weight = inv * (gravity * self.m);

        // Suffix sums of the segments' planar forces: F_{≥ i} and F_i itself.
        let mut beyond = DVec2::ZERO;
        for i in (0..n).rev() {
            let rb = &bodies[self.segments[i]];
            let f = inv * rb.user_force().as_dvec3() + weight;
            let tau = (inv * rb.user_torque().as_dvec3()).z;
            let f2 = DVec2::new(f.x, f.y);
            let (s, c) = phi[i].sin_cos();
            let perp = DVec2::new(-s, c);
            q[i] = perp.dot(0.5 * self.h * f2 + self.h * beyond) + tau;
            beyond += f2;
        }
        // sin and cos of the differences from each angle's own (N sincos, not N² of each).
        for (s, p) in sc.iter_mut().zip(phi.iter()) {
            *s = p.sin_cos();
        }
        // q − b, b_i = Σ_l B_il sin(φ_i − φ_l) ω_l²; A in absolute coordinates.
        let a = &mut self.a;
        for i in 0..n {
            let (si, ci) = sc[i];
            let mut bias = 0.0;
            for l in 0..n {
                let (sl, cl) = sc[l];
                let bil = self.b[i * n + l];
                bias += bil * (si * cl - ci * sl) * omega[l] * omega[l];
                a[i * n + l] = bil * (ci * cl + si * sl) + if i == l { self.j } else { 0.0 };
            }
            q[i] -= bias;
        }
        // M = Sᵀ A S by suffix sums: M_ij = Σ_{k≥i} Σ_{l≥j} A_kl.
        for i in 0..n {
            for l in (0..n - 1).rev() {
                a[i * n + l] += a[i * n + l + 1];
            }
        }
        for i in (0..n - 1).rev() {
            for l in 0..n {
                a[i * n + l] += a[(i + 1) * n + l];
            }
        }
        // Sᵀ(Q − b): suffix sums.
        for i in (0..n - 1).rev() {
            q[i] += q[i + 1];
        }
        // (M + dt D) θ̇⁺ = M θ̇ + dt (Sᵀ(Q − b) − K θ).
        for i in 0..n {
            let m_theta_dot: f64 = (0..n).map(|l| a[i * n + l] * self.theta_dot[l]).sum();
            self.rhs[i] = m_theta_dot + dt * (q[i] - self.kappa[i] * self.theta[i]);
        }
        for i in 0..n {
            a[i * n + i] += dt * self.damping[i];
        }
        cholesky_solve(a, &mut self.rhs, n);
        for k in 0..n {
            self.theta_dot[k] = self.rhs[k];
            self.theta[k] += dt * self.rhs[k];
        }
        self.write(bodies);
    }

    /// The state into the bodies: poses and velocities.
    fn write(&mut self, bodies: &mut RigidBodySet) {
        let n = self.segments.len();
        let (mut phi, mut omega) = (0.0, 0.0);
        // The end of the previous segment, and its velocity (mount plane).
        let (mut joint, mut joint_v) = (DVec2::ZERO, DVec2::ZERO);
        let normal = self.frame * DVec3::Z;
        self.written.clear();
        for k in 0..n {
            phi += self.theta[k];
            omega += self.theta_dot[k];
            let e = DVec2::new(phi.cos(), phi.sin());
            let perp = DVec2::new(-e.y, e.x);
            let centre = joint + 0.5 * self.h * e;
            let centre_v = joint_v + 0.5 * self.h * omega * perp;
            let pos = self.pivot + self.frame * centre.extend(0.0);
            let rot = self.frame * DQuat::from_rotation_z(phi);
            let pose = Pose::from_parts(pos.as_vec3(), rot.as_quat().normalize());
            let rb = &mut bodies[self.segments[k]];
            rb.set_position(pose, false);
            rb.set_linvel((self.frame * centre_v.extend(0.0)).as_vec3(), false);
            rb.set_angvel((normal * omega).as_vec3(), false);
            self.written.push(pose);
            joint += self.h * e;
            joint_v += self.h * omega * perp;
        }
    }
}

/// Solves `a x = rhs` in place for a symmetric positive definite `a` (n×n, row-major; its lower
/// triangle is overwritten by the Cholesky factor).
fn cholesky_solve(a: &mut [f64], rhs: &mut [f64], n: usize) {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = rhs[i];
        for k in 0..i {
            s -= a[i * n + k] * rhs[k];
        }
        rhs[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = rhs[i];
        for k in i + 1..n {
            s -= a[k * n + i] * rhs[k];
        }
        rhs[i] = s / a[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::super::Sim;
    use crate::scene::{Overrides, Scene};

    /// A scene of one actuator on a fixed base, stepped by `solver`.
    fn sim(body: &str, solver: &str) -> Sim {
        let src = format!("[sim]\nchain_solver = \"{solver}\"\n{body}");
        let scene = Scene::parse(
            std::path::Path::new("planar.toml"),
            &src,
            &Overrides::default(),
        )
        .unwrap();
        Sim::new(&scene)
    }

    /// Chord angles (rad) of every actuator at every step for `steps` steps.
    fn run(sim: &mut Sim, steps: usize) -> Vec<Vec<f64>> {
        (0..steps)
            .map(|_| {
                sim.step().unwrap();
                sim.states().iter().map(|s| s.chord_angle).collect()
            })
            .collect()
    }

    /// Zero crossings (upward) of actuator `k`'s chord angle per second, after `skip` steps.
    fn frequency(trace: &[Vec<f64>], k: usize, dt: f64, skip: usize) -> f64 {
        let ups: Vec<f64> = trace
            .windows(2)
            .enumerate()
            .skip(skip)
            .filter(|(_, w)| w[0][k] < 0.0 && w[1][k] >= 0.0)
            .map(|(i, w)| (i as f64 + w[0][k] / (w[0][k] - w[1][k])) * dt)
            .collect();
        (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0])
    }

    /// The planar chain against Rapier's multibody, an integrator written apart from it, on the
    /// same discrete model: Model D of 10 segments switching under its jet, one bending in the
    /// horizontal plane (gravity along the normal, where the joints carry it) and one in the
    /// vertical plane (gravity in the plane, through the mass matrix's coupling), 10 s each.
    /// The two agree to 0.4° of chord angle over 10 s of ±57° oscillation (0.12° in the
    /// first 2 s, measured) and to 0.01 % in frequency.
    #[test]
    fn the_planar_chain_follows_rapiers_multibody() {
        let scene = "
[[actuator]]
name = \"flat\"
preset = \"D\"
flow_lpm = 60.0
segments = 10
initial_angle_deg = 57.3
base_mm = [0.0, 0.0, 0.0]
axis = [1.0, 0.0, 0.0]
bend_normal = [0.0, 1.0, 0.0]

[[actuator]]
name = \"upright\"
preset = \"D\"
flow_lpm = 60.0
segments = 10
initial_angle_deg = 30.0
base_mm = [0.0, 0.0, 300.0]
axis = [0.0, 1.0, 0.0]
bend_normal = [0.0, 0.0, 1.0]
";
        let (mut a, mut b) = (sim(scene, "planar"), sim(scene, "rapier"));
        let dt = a.dt();
        let steps = (10.0 / dt).round() as usize;
        let (ta, tb) = (run(&mut a, steps), run(&mut b, steps));
        for k in 0..2 {
            let worst = |n: usize| {
                ta[..n]
                    .iter()
                    .zip(&tb[..n])
                    .map(|(x, y)| (x[k] - y[k]).abs())
                    .fold(0.0, f64::max)
                    .to_degrees()
            };
            let (early, all) = (worst(2000), worst(steps));
            assert!(
                early < 0.3 && all < 1.0,
                "actuator {k}: {early}° in 2 s, {all}° in 10 s"
            );
            let amplitude = ta
                .iter()
                .map(|x| x[k].abs())
                .fold(0.0, f64::max)
                .to_degrees();
            assert!(amplitude > 20.0, "actuator {k} oscillates: {amplitude}°");
            let (fa, fb) = (frequency(&ta, k, dt, 2000), frequency(&tb, k, dt, 2000));
            assert!(
                ((fa - fb) / fb).abs() < 1e-3,
                "actuator {k}: {fa} Hz against Rapier's {fb} Hz"
            );
        }
    }

    /// The scheme is first order in the step, as Rapier's chain is (manual: In Rapier): Model D
    /// of 10 segments at dt = 1, 0.5, 0.25 and 0.125 ms, 10 s each. The frequency's change halves
    /// with each halving of dt (measured ratios 2.01 and 2.00 between 0.25 and 1 ms, with
    /// `summary.json`'s frequency; here from the zero crossings after 2 s).
    #[test]
    fn the_planar_chain_converges_at_first_order_in_the_step() {
        let body = "
[[actuator]]
preset = \"D\"
flow_lpm = 60.0
segments = 10
initial_angle_deg = 57.3
";
        let f: Vec<f64> = [0.001, 0.0005, 0.00025, 0.000125]
            .iter()
            .map(|dt| {
                let mut s = sim(&format!("dt = {dt}\n{body}"), "planar");
                let steps = (10.0 / dt) as usize;
                let trace = run(&mut s, steps);
                frequency(&trace, 0, *dt, (2.0 / dt) as usize)
            })
            .collect();
        let d: Vec<f64> = f.windows(2).map(|w| w[0] - w[1]).collect();
        for w in d.windows(2) {
            let ratio = w[0] / w[1];
            assert!((1.6..2.5).contains(&ratio), "{f:?}: change ratio {ratio}");
        }
    }

    /// The velocities written into the segments' bodies (what a pull's damper, the overlays and
    /// the trace read) are the time derivatives of the poses written: against the finite
    /// difference of each segment's centre and angle over one 0.1 ms step, the upright Model D
    /// chain of the test above, under its jet, sampled every 50 ms for 2 s. The angle's is exact
    /// (θ ← θ + dt·θ̇) but for the poses' f32 rounding (0.0016 rad/s measured); the centre's
    /// differs by the chain's curvature over the step, about ω·dt/2 of the speed (0.0015 m/s at
    /// up to 1.9 m/s measured, 0.08 %).
    #[test]
    fn the_velocities_written_are_the_derivatives_of_the_poses() {
        let scene = "
dt = 0.0001

[[actuator]]
preset = \"D\"
flow_lpm = 60.0
segments = 10
initial_angle_deg = 30.0
axis = [0.0, 1.0, 0.0]
bend_normal = [0.0, 0.0, 1.0]
";
        let mut s = sim(scene, "planar");
        let dt = s.dt();
        let poses = |s: &Sim| -> Vec<(glam::Vec3, glam::Quat, glam::Vec3, glam::Vec3)> {
            s.actuators_in_worlds()
                .flat_map(|(a, bodies)| {
                    a.segments.iter().map(move |&h| {
                        let rb = &bodies[h];
                        let p = rb.position();
                        (p.translation, p.rotation, rb.linvel(), rb.angvel())
                    })
                })
                .collect()
        };
        let (mut worst_v, mut worst_w, mut fastest) = (0.0f32, 0.0f32, 0.0f32);
        for _ in 0..40 {
            run(&mut s, 499);
            let before = poses(&s);
            run(&mut s, 1);
            let after = poses(&s);
            assert_eq!(before.len(), 10);
            for ((x0, q0, _, _), (x1, q1, v, w)) in before.iter().zip(&after) {
                let fd_v = (*x1 - *x0) / dt as f32;
                let turn = *q1 * q0.inverse();
                let (axis, angle) = turn.to_axis_angle();
                let fd_w = axis * angle / dt as f32;
                worst_v = worst_v.max((fd_v - *v).length());
                worst_w = worst_w.max((fd_w - *w).length());
                fastest = fastest.max(v.length());
            }
        }
        assert!(fastest > 0.5, "the chain moves: {fastest} m/s");
        assert!(
            worst_v < 0.003 * fastest,
            "linear: {worst_v} m/s off, at up to {fastest} m/s"
        );
        assert!(worst_w < 0.01, "angular: {worst_w} rad/s off");
    }

    /// The state is read from the bodies again whenever they were moved from outside: a chain
    /// whose bodies are given another chain's poses and velocities mid-swing goes on as that one
    /// does. Model D of 8 segments under its jet, let go curled at 0.6 rad a joint (4.8 rad at
    /// the tip, so the segments' absolute angles cross atan2's cut at ±π), copied at 0.3 s while
    /// it swings (29 rad/s), compared over the next 0.3 s: 4 × 10⁻⁸ m apart at most, measured
    /// (the f32 rounding of the copied bodies). Reading a joint's rate as the sum of the two
    /// segments' rates, or unwrapping the angle the wrong way, fails it (the wrong unwrapping:
    /// 0.47 mm apart).
    #[test]
    fn a_chain_given_anothers_bodies_goes_on_as_that_one_does() {
        let scene = "
[[actuator]]
preset = \"D\"
flow_lpm = 60.0
segments = 8
initial_angle_deg = 0.0
";
        let (mut a, mut b) = (sim(scene, "planar"), sim(scene, "planar"));
        a.set_joint_angles(0, &[0.6; 8]).unwrap();
        run(&mut a, 300);
        let segments = a.actuators().next().unwrap().segments.clone();
        let mut fastest = 0.0f32;
        for &h in &segments {
            let from = &a.worlds[0].bodies()[h];
            let (pose, v, w) = (*from.position(), from.linvel(), from.angvel());
            fastest = fastest.max(w.length());
            let to = &mut b.worlds[0].bodies_mut()[h];
            to.set_position(pose, false);
            to.set_linvel(v, false);
            to.set_angvel(w, false);
        }
        assert!(fastest > 1.0, "copied mid-swing: {fastest} rad/s");
        let mut worst = 0.0f32;
        for _ in 0..300 {
            a.step().unwrap();
            b.step().unwrap();
            for &h in &segments {
                let (pa, pb) = (
                    a.worlds[0].bodies()[h].translation(),
                    b.worlds[0].bodies()[h].translation(),
                );
                worst = worst.max((pa - pb).length());
            }
        }
        assert!(worst < 1e-6, "{worst} m apart after the copy");
    }

    /// A misspelt solver is one line naming the field, its place and the two values.
    #[test]
    fn an_unknown_chain_solver_is_one_error_naming_the_field() {
        let src = "[sim]\nchain_solver = \"mujoco\"\n[[actuator]]\npreset = \"D\"\n";
        let e = Scene::parse(std::path::Path::new("s.toml"), src, &Overrides::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml") && e.contains("sim.chain_solver") && e.contains("\"planar\""),
            "{e}"
        );
        assert!(e.contains("\"rapier\"") && !e.contains('\n'), "{e}");
    }

    /// A chain put at new joint angles from outside (as a rewind or `set_joint_angles` does)
    /// goes on from there: its state is taken from the bodies again, and it moves as Rapier's
    /// does from the same pose, here under a constant tip load with no jet (flow 0).
    #[test]
    fn a_chain_moved_from_outside_goes_on_from_where_it_was_put() {
        let scene = "
[[actuator]]
preset = \"D\"
flow_lpm = 0.0
segments = 6
initial_angle_deg = 0.0
";
        let q = [0.1, -0.05, 0.2, 0.0, 0.15, -0.1];
        let mut traces = Vec::new();
        for solver in ["planar", "rapier"] {
            let mut s = sim(scene, solver);
            run(&mut s, 100);
            s.set_joint_angles(0, &q).unwrap();
            let put = s.states()[0].chord_angle;
            s.set_tip_load(0, glam::DVec3::new(0.0, 0.0, 0.002));
            let t = run(&mut s, 1000);
            traces.push((put, t));
        }
        let ((put_a, a), (put_b, b)) = (&traces[0], &traces[1]);
        assert!((put_a - put_b).abs() < 1e-6, "{put_a} against {put_b}");
        // The first step leaves from the pose put, not from where the chain had been.
        assert!((a[0][0] - put_a).abs() < 0.01, "{} from {put_a}", a[0][0]);
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x[0] - y[0]).abs())
            .fold(0.0, f64::max)
            .to_degrees();
        assert!(worst < 0.2, "{worst}° from Rapier's");
        let moved = (a[999][0] - put_a).abs().to_degrees();
        assert!(moved > 1.0, "the load moved the tip: {moved}°");
    }
}
