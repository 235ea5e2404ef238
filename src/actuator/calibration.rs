//! Calibration of an N-segment chain against the paper's rigid rod.
//!
//! # The model
//! The actuator (length l) is cut into N rigid segments of length h = l/N, each a uniform bar of
//! mass m with its centre of mass at its middle and centroidal inertia J = m·h²/12 about the
//! bending axis. Joint j (j = 0 … N−1) sits at the base of segment j (joint 0 on the fixed base)
//! and is a torsional spring κ with a damper d. The joint angles q are relative; the absolute
//! angle of segment i is φᵢ = Σ_{j≤i} q_j.
//!
//! Linearised about the straight chain (small angles, in the bending plane):
//! - lateral position of segment i's centre: yᵢ = h·Σ_{j<i} φ_j + (h/2)·φᵢ, so y = A·φ with
//!   A_{ij} = h (j < i), h/2 (j = i), 0 (j > i);
//! - mass matrix in absolute angles M_φ = Aᵀ·m·A + J·𝟙; in joint angles M = Lᵀ·M_φ·L, where
//!   L is the lower-triangular matrix of ones (φ = L·q);
//! - stiffness matrix K = κ·𝟙, damping matrix D = d·𝟙 (joint-space, diagonal);
//! - the chord angle (angle of the base→tip line) θ = y_tip/l = gᵀq with g_j = (N − j)/N;
//! - a tip force F perpendicular to the chain does virtual work F·δy_tip = F·l·gᵀδq, so its
//!   generalised force is F·l·g.
//!
//! # The three calibration conditions
//! (a) **static chord angle**: K·q = F·l·g gives θ = F·l·gᵀK⁻¹g = F·l·Σg_j²/κ
//!     = F·l·(N+1)(2N+1)/(6Nκ). Equal to the rod's F·l/k when
//!     **κ = k·(N+1)(2N+1)/(6N)**.
//! (b) **first natural frequency**: start from the uniform bar that has the rod's inertia about the
//!     base (total mass 3I/l², so Σ(J + m·rᵢ²) = I exactly) and scale every segment's mass and
//!     inertia by **α = ω₁,uniform²·I/k**, where ω₁,uniform² is the smallest generalised
//!     eigenvalue of K·v = ω²·M·v for the uniform bar. Scaling M by α divides every ω² by α, so
//!     the calibrated chain's first mode is exactly sqrt(k/I). (The static shape in (a) does not
//!     depend on mass, so (a) still holds.)
//! (c) **first-mode damping ratio**: stiffness-proportional damping D = β·K gives every mode
//!     ζₙ = β·ωₙ/2; with ω₁ = sqrt(k/I), **β = c/k** makes ζ₁ = c/(2·sqrt(k·I)), the rod's.
//!     Higher modes are damped more (ζₙ ∝ ωₙ), as in a real elastomer beam.
//!
//! For N = 1: κ = k, α = 1 (m = 3I/l², J + m·h²/4 = I), d = c: exactly the paper's rod.

/// Per-segment and per-joint numbers of a calibrated chain (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct ChainCalibration {
    /// Number of segments N.
    pub segments: usize,
    /// Segment length h = l/N (m).
    pub segment_length: f64,
    /// Mass of each segment m (kg).
    pub segment_mass: f64,
    /// Centroidal moment of inertia of each segment about the bending axis J (kg·m²).
    pub segment_inertia: f64,
    /// Torsional stiffness of each joint κ (N·m/rad).
    pub joint_stiffness: f64,
    /// Torsional damping of each joint d (N·m·s/rad).
    pub joint_damping: f64,
    /// Mass scale α relative to the uniform bar with the rod's inertia (1 for N = 1).
    pub mass_scale: f64,
    /// Joint 0's (the clamp's) stiffness and damping over the others': 1 for the calibrated
    /// chain, 2 for a beam ([`Self::beam`]).
    pub clamp_factor: f64,
}

/// The linearised chain in joint coordinates: M q'' + D q' + K q = F·l·g for a tip force F.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainMatrices {
    /// N.
    pub n: usize,
    /// Mass matrix, row-major N×N (kg·m²).
    pub mass: Vec<f64>,
    /// Joint stiffnesses, the diagonal of K (N·m/rad).
    pub stiffness: Vec<f64>,
    /// Joint dampings, the diagonal of D (N·m·s/rad).
    pub damping: Vec<f64>,
    /// Chord-angle weights g: θ = gᵀq.
    pub chord: Vec<f64>,
}

/// Mass matrix of the linearised chain in joint angles (see the module docs).
fn mass_matrix(n: usize, h: f64, m: f64, j: f64) -> Vec<f64> {
    // M_φ[a][b] = Σ_i m·A[i][a]·A[i][b] + J·δ_ab.
    let a = |i: usize, k: usize| -> f64 {
        if k < i {
            h
        } else if k == i {
            0.5 * h
        } else {
            0.0
        }
    };
    let mut m_phi = vec![0.0; n * n];
    for p in 0..n {
        for q in 0..n {
            let mut s = 0.0;
            for i in 0..n {
                s += m * a(i, p) * a(i, q);
            }
            if p == q {
                s += j;
            }
            m_phi[p * n + q] = s;
        }
    }
    // M = Lᵀ M_φ L with L[i][k] = 1 for k ≤ i: M[r][s] = Σ_{p ≥ r} Σ_{q ≥ s} M_φ[p][q].
    // Suffix sums in both indices.
    let mut out = vec![0.0; n * n];
    for r in (0..n).rev() {
        for s in (0..n).rev() {
            let mut v = m_phi[r * n + s];
            if r + 1 < n {
                v += out[(r + 1) * n + s];
            }
            if s + 1 < n {
                v += out[r * n + s + 1];
            }
            if r + 1 < n && s + 1 < n {
                v -= out[(r + 1) * n + s + 1];
            }
            out[r * n + s] = v;
        }
    }
    out
}

/// Smallest ω² of K·v = ω²·M·v for K = κ·𝟙: power iteration on M (largest μ = κ/ω²).
/// The chain's first mode is well separated (ω₂/ω₁ > 2.5 for every N ≥ 2), so this converges in
/// a few dozen iterations; it runs a fixed maximum so it is deterministic.
fn lowest_eigenvalue(mass: &[f64], n: usize, kappa: f64) -> f64 {
    // Start from the static (first-mode-like) shape: (N − j).
    let mut v: Vec<f64> = (0..n).map(|j| (n - j) as f64).collect();
    let mut mu = 0.0;
    for _ in 0..500 {
        let w: Vec<f64> = (0..n)
            .map(|r| (0..n).map(|s| mass[r * n + s] * v[s]).sum())
            .collect();
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        let new_mu = v.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() / vv;
        v = w.into_iter().map(|x| x / norm).collect();
        let converged = (new_mu - mu).abs() <= 1e-15 * new_mu.abs();
        mu = new_mu;
        if converged {
            break;
        }
    }
    kappa / mu
}

impl ChainCalibration {
    /// Calibrates an `n`-segment chain (n ≥ 1) for a rod of length `length` (m), inertia about
    /// the base `inertia` (kg·m²), stiffness `stiffness` (N·m/rad) and damping `damping`
    /// (N·m·s/rad). All must be positive (the scene validation guarantees it).
    pub fn new(length: f64, inertia: f64, stiffness: f64, damping: f64, n: usize) -> Self {
        assert!(n >= 1, "a chain has at least one segment");
        let nf = n as f64;
        let h = length / nf;
        let kappa = stiffness * (nf + 1.0) * (2.0 * nf + 1.0) / (6.0 * nf);
        // Uniform bar with the rod's inertia about the base.
        let m_u = 3.0 * inertia / (length * length) / nf;
        let j_u = m_u * h * h / 12.0;
        let w2_uniform = lowest_eigenvalue(&mass_matrix(n, h, m_u, j_u), n, kappa);
        let alpha = if n == 1 {
            1.0
        } else {
            w2_uniform * inertia / stiffness
        };
        Self {
            segments: n,
            segment_length: h,
            segment_mass: alpha * m_u,
            segment_inertia: alpha * j_u,
            joint_stiffness: kappa,
            joint_damping: damping / stiffness * kappa,
            mass_scale: alpha,
            clamp_factor: 1.0,
        }
    }

    /// An `n`-segment discretisation of a clamped-free Euler–Bernoulli beam of length `length`
    /// (m) with `props` (EI, μ), damped to the first-mode damping ratio `zeta` (the rod's).
    ///
    /// Each segment carries μ·h (h = l/N), as a thin bar (J = μh³/12), and each joint between
    /// two segments EI/h: it stands for the curvature over the half segments either side of it.
    /// The clamp's joint stands for the half segment on one side only, so it carries **2EI/h**.
    /// With it the natural frequencies and the static tip deflection converge as O(1/N²)
    /// (a uniform clamp joint, EI/h, would give O(1/N)); the tip needs no treatment, as the
    /// curvature vanishes at a free end. Damping is stiffness-proportional, D = β·K, with β set
    /// so that the discrete chain's first mode has `zeta`; mode n then has ζ·ωₙ/ω₁ (6.3ζ and
    /// 17.5ζ for the second and third).
    pub fn beam(length: f64, props: &super::BeamProps, zeta: f64, n: usize) -> Self {
        assert!(n >= 1, "a chain has at least one segment");
        let h = length / n as f64;
        let (m, j) = (props.mu * h, props.mu * h * h * h / 12.0);
        let kappa = props.ei / h;
        let mut c = Self {
            segments: n,
            segment_length: h,
            segment_mass: m,
            segment_inertia: j,
            joint_stiffness: kappa,
            joint_damping: 0.0,
            mass_scale: 1.0,
            clamp_factor: 2.0,
        };
        let omega1 = c.first_natural_frequency() * std::f64::consts::TAU;
        c.joint_damping = 2.0 * zeta / omega1 * kappa;
        c
    }

    /// The chain for an actuator: a beam for `model = "beam"`, the calibrated chain otherwise.
    pub fn for_model(p: &super::ActuatorParams, model: &super::Model, n: usize) -> Self {
        match model {
            super::Model::Chain => Self::for_params(p, n),
            super::Model::Beam(b) => Self::beam(p.length, b, p.damping_ratio(), n),
        }
    }

    /// Joint `j`'s torsional stiffness (N·m/rad).
    pub fn stiffness_at(&self, j: usize) -> f64 {
        if j == 0 {
            self.clamp_factor * self.joint_stiffness
        } else {
            self.joint_stiffness
        }
    }

    /// Joint `j`'s torsional damping (N·m·s/rad).
    pub fn damping_at(&self, j: usize) -> f64 {
        if j == 0 {
            self.clamp_factor * self.joint_damping
        } else {
            self.joint_damping
        }
    }

    /// The linearised chain's natural frequencies (Hz), lowest first: K·v = ω²·M·v solved as
    /// the symmetric S = K^(−½)·M·K^(−½) (K is diagonal), by Jacobi rotations.
    pub fn natural_frequencies(&self) -> Vec<f64> {
        let m = self.matrices();
        let n = m.n;
        let mut a: Vec<f64> = (0..n * n)
            .map(|i| m.mass[i] / (m.stiffness[i / n] * m.stiffness[i % n]).sqrt())
            .collect();
        jacobi_eigenvalues(&mut a, n);
        let mut w: Vec<f64> = (0..n)
            .map(|i| (1.0 / a[i * n + i]).sqrt() / std::f64::consts::TAU)
            .collect();
        w.sort_by(f64::total_cmp);
        w
    }

    /// The linearised chain's first natural frequency (Hz).
    pub fn first_natural_frequency(&self) -> f64 {
        let m = self.matrices();
        let n = m.n;
        let scaled: Vec<f64> = (0..n * n)
            .map(|i| m.mass[i] / (m.stiffness[i / n] * m.stiffness[i % n]).sqrt())
            .collect();
        lowest_eigenvalue(&scaled, n, 1.0).sqrt() / std::f64::consts::TAU
    }

    /// Calibrates for the given rod parameters.
    pub fn for_params(p: &super::ActuatorParams, n: usize) -> Self {
        Self::new(p.length, p.inertia, p.stiffness, p.damping, n)
    }

    /// The linearised chain's matrices (see the module docs).
    pub fn matrices(&self) -> ChainMatrices {
        let n = self.segments;
        ChainMatrices {
            n,
            mass: mass_matrix(
                n,
                self.segment_length,
                self.segment_mass,
                self.segment_inertia,
            ),
            stiffness: (0..n).map(|j| self.stiffness_at(j)).collect(),
            damping: (0..n).map(|j| self.damping_at(j)).collect(),
            chord: (0..n).map(|j| (n - j) as f64 / n as f64).collect(),
        }
    }

    /// Joint angles (rad) of the static shape under a tip force, scaled so that the chord angle
    /// of the *nonlinear* chain equals `chord_angle` (rad). With equal joints the static shape
    /// is q_j ∝ (N − j): the bend is shared among joints as if the tip had been pushed, the
    /// way the paper's experimenter deflects the actuator.
    pub fn initial_joint_angles(&self, chord_angle: f64) -> Vec<f64> {
        let n = self.segments;
        // The tip force's moment at joint j over its stiffness.
        let shape: Vec<f64> = (0..n)
            .map(|j| (n - j) as f64 * self.joint_stiffness / self.stiffness_at(j))
            .collect();
        if chord_angle == 0.0 {
            return vec![0.0; n];
        }
        // chord(s) increases monotonically while the tip segment's angle s·Σshape stays below π,
        // and reaches ≥ 90° before it does, so bisect on that bracket.
        let chord = |s: f64| chord_angle_of(&shape.iter().map(|x| x * s).collect::<Vec<_>>());
        let target = chord_angle.abs().min(0.5 * std::f64::consts::PI);
        let (mut lo, mut hi) = (0.0, std::f64::consts::PI / shape.iter().sum::<f64>());
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if chord(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let s = 0.5 * (lo + hi) * chord_angle.signum();
        shape.iter().map(|x| x * s).collect()
    }
}

/// Overwrites the symmetric `n`×`n` matrix `a` (row-major) with its eigenvalues on the
/// diagonal, by cyclic Jacobi rotations (a fixed number of sweeps at most, so deterministic).
fn jacobi_eigenvalues(a: &mut [f64], n: usize) {
    for _ in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|p| ((p + 1)..n).map(move |q| (p, q)))
            .map(|(p, q)| a[p * n + q] * a[p * n + q])
            .sum();
        let diag: f64 = (0..n).map(|p| a[p * n + p] * a[p * n + p]).sum();
        if off <= 1e-30 * diag {
            break;
        }
        for p in 0..n {
            for q in (p + 1)..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
            }
        }
    }
}

/// Chord angle (rad) of a planar chain of equal segments with relative joint angles `q`.
pub fn chord_angle_of(q: &[f64]) -> f64 {
    let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
    for &qj in q {
        phi += qj;
        x += phi.cos();
        y += phi.sin();
    }
    y.atan2(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_segment_is_the_rod() {
        let c = ChainCalibration::new(0.14, 7.9e-5, 0.0163, 2.57e-4, 1);
        assert_eq!(c.joint_stiffness, 0.0163);
        assert_eq!(c.mass_scale, 1.0);
        assert!((c.joint_damping - 2.57e-4).abs() < 1e-18);
        let i_base = c.segment_inertia + c.segment_mass * (0.07f64).powi(2);
        assert!((i_base - 7.9e-5).abs() < 1e-15, "{i_base}");
        let m = c.matrices();
        assert!((m.mass[0] - 7.9e-5).abs() < 1e-15);
    }

    #[test]
    fn uniform_bar_mass_matrix_has_the_rod_inertia() {
        // With all joints moving together (q = e_0), the chain is a rigid rod about the base.
        for n in [1, 2, 5, 16] {
            let l = 0.1;
            let m_tot = 3.0 * 4.0e-5 / (l * l);
            let h = l / n as f64;
            let m = mass_matrix(n, h, m_tot / n as f64, m_tot / n as f64 * h * h / 12.0);
            assert!((m[0] - 4.0e-5).abs() < 1e-15, "n = {n}: {}", m[0]);
        }
    }

    #[test]
    fn initial_angles_hit_the_chord_angle() {
        let c = ChainCalibration::new(0.14, 7.9e-5, 0.0163, 2.57e-4, 8);
        let rod = ChainCalibration::new(0.14, 7.9e-5, 0.0163, 2.57e-4, 1);
        assert!((rod.initial_joint_angles(1.0)[0] - 1.0).abs() < 1e-12);
        for target in [1.0, -0.3, 0.01, 80f64.to_radians()] {
            let q = c.initial_joint_angles(target);
            assert!((chord_angle_of(&q) - target).abs() < 1e-12);
            // Shape ∝ (N − j).
            assert!((q[0] / q[7] - 8.0).abs() < 1e-9);
        }
        assert!(c.initial_joint_angles(0.0).iter().all(|&x| x == 0.0));
        // Beyond 90° the bend is held at 90° (the bracket's end), either way.
        for target in [2.0, -3.0] {
            let q = c.initial_joint_angles(target);
            let expected = 0.5 * std::f64::consts::PI * f64::signum(target);
            assert!((chord_angle_of(&q) - expected).abs() < 1e-12, "{target}");
        }
    }

    #[test]
    fn lowest_eigenvalue_is_kappa_over_the_largest_of_the_mass_matrix() {
        // [[2, −1], [−1, 2]] has eigenvalues 3 and 1, its top eigenvector (1, −1) of mixed
        // sign; diag(1e100, 1) would overflow an iteration that does not normalise.
        assert!((lowest_eigenvalue(&[2.0, -1.0, -1.0, 2.0], 2, 6.0) - 2.0).abs() < 1e-12);
        let w2 = lowest_eigenvalue(&[1e100, 0.0, 0.0, 1.0], 2, 3.0);
        assert!((w2 * 1e100 - 3.0).abs() < 1e-12, "{w2}");
    }

    #[test]
    fn chord_weights_give_the_rods_static_chord_angle() {
        // Condition (a) from the matrices: θ = F·l·gᵀK⁻¹g must be the rod's F·l/k, with
        // g_j = (N − j)/N.
        for n in [1usize, 2, 5, 16] {
            let c = ChainCalibration::new(0.14, 7.9e-5, 0.0163, 2.57e-4, n);
            let m = c.matrices();
            let g: Vec<f64> = (0..n).map(|j| (n - j) as f64 / n as f64).collect();
            assert_eq!(m.chord, g, "N = {n}");
            let gkg: f64 = m
                .chord
                .iter()
                .zip(&m.stiffness)
                .map(|(g, k)| g * g / k)
                .sum();
            assert!((gkg * 0.0163 - 1.0).abs() < 1e-12, "N = {n}: {gkg}");
        }
    }
}
