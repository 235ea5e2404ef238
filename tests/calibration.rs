//! Contract: the chain calibration meets (a) static chord angle = F·l/k, (b) first natural
//! frequency = sqrt(k/I)/2π, (c) first-mode damping ratio = c/(2·sqrt(k·I)) for N = 1, 2, 4, 8, 16.
//! Checked twice, independently of the library's closed-form matrices: on a linearisation built
//! here from finite differences of the nonlinear planar kinematics with a Jacobi eigensolver, and
//! on the Rapier chain itself (static deflection under a constant tip force, free decay).

#![expect(
    clippy::needless_range_loop,
    reason = "index loops mirror the matrix formulas"
)]

use crate::common::{NO_JET, TABLE_II, hold_manual, worse};
use jetflex::actuator::ChainCalibration;
use jetflex::analysis::{Signal, analyse};
use jetflex::run::simulate;
use jetflex::scene::{Overrides, Scene};

const NS: [usize; 5] = [1, 2, 4, 8, 16];

/// Segment centres, absolute angles, tip.
type Kinematics = (Vec<(f64, f64)>, Vec<f64>, (f64, f64));

/// Planar kinematics of a chain with relative joint angles q: segment centres (x, y) and
/// absolute angles, and the tip.
fn kinematics(q: &[f64], h: f64) -> Kinematics {
    let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
    let mut centres = Vec::new();
    let mut angles = Vec::new();
    for &qj in q {
        phi += qj;
        centres.push((x + 0.5 * h * phi.cos(), y + 0.5 * h * phi.sin()));
        angles.push(phi);
        x += h * phi.cos();
        y += h * phi.sin();
    }
    (centres, angles, (x, y))
}

/// Mass matrix M = Σ m·JᵢᵀJᵢ + J·JφᵢᵀJφᵢ at q = 0, Jacobians by central differences.
fn mass_matrix_fd(n: usize, h: f64, m: f64, j: f64) -> Vec<Vec<f64>> {
    let eps = 1e-6;
    let mut jac_c = vec![vec![(0.0, 0.0); n]; n]; // [segment][dof]
    let mut jac_a = vec![vec![0.0; n]; n];
    for d in 0..n {
        let mut qp = vec![0.0; n];
        let mut qm = vec![0.0; n];
        qp[d] = eps;
        qm[d] = -eps;
        let (cp, ap, _) = kinematics(&qp, h);
        let (cm, am, _) = kinematics(&qm, h);
        for i in 0..n {
            jac_c[i][d] = (
                (cp[i].0 - cm[i].0) / (2.0 * eps),
                (cp[i].1 - cm[i].1) / (2.0 * eps),
            );
            jac_a[i][d] = (ap[i] - am[i]) / (2.0 * eps);
        }
    }
    let mut mm = vec![vec![0.0; n]; n];
    for r in 0..n {
        for c in 0..n {
            for i in 0..n {
                mm[r][c] += m * (jac_c[i][r].0 * jac_c[i][c].0 + jac_c[i][r].1 * jac_c[i][c].1)
                    + j * jac_a[i][r] * jac_a[i][c];
            }
        }
    }
    mm
}

/// d(chord angle)/dq at q = 0 by central differences.
fn chord_gradient(n: usize, h: f64) -> Vec<f64> {
    let eps = 1e-6;
    (0..n)
        .map(|d| {
            let mut qp = vec![0.0; n];
            let mut qm = vec![0.0; n];
            qp[d] = eps;
            qm[d] = -eps;
            let (_, _, tp) = kinematics(&qp, h);
            let (_, _, tm) = kinematics(&qm, h);
            (tp.1.atan2(tp.0) - tm.1.atan2(tm.0)) / (2.0 * eps)
        })
        .collect()
}

/// Cyclic Jacobi eigen-decomposition of a symmetric matrix: (eigenvalues, eigenvectors as columns).
fn jacobi(mut a: Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut v = vec![vec![0.0; n]; n];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|p| (0..n).filter(move |&q| q != p).map(move |q| (p, q)))
            .map(|(p, q)| a[p][q] * a[p][q])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i][i]).collect(), v)
}

#[test]
fn calibration_meets_a_b_c_on_an_independent_linearisation() {
    for (name, l, i, k, c, _) in TABLE_II {
        for n in NS {
            let cal = ChainCalibration::new(l, i, k, c, n);
            let h = l / n as f64;
            let mm = mass_matrix_fd(n, h, cal.segment_mass, cal.segment_inertia);
            let g = chord_gradient(n, h);
            let kappa = cal.joint_stiffness;
            // (a) K q = F·l·g (generalised force of a perpendicular tip force), θ = gᵀq.
            let f = 1.0;
            let theta: f64 = g.iter().map(|gj| gj * f * l * gj / kappa).sum();
            let a_err = (theta - f * l / k) / (f * l / k);
            // (b) K^{-1/2} M K^{-1/2} has eigenvalues 1/ω².
            let scaled: Vec<Vec<f64>> = mm
                .iter()
                .map(|row| row.iter().map(|x| x / kappa).collect())
                .collect();
            let (mu, vecs) = jacobi(scaled);
            let (imax, mu1) = mu
                .iter()
                .cloned()
                .enumerate()
                .fold((0, f64::MIN), |b, (j, x)| if x > b.1 { (j, x) } else { b });
            let w1 = (1.0 / mu1).sqrt();
            let b_err = (w1 - (k / i).sqrt()) / (k / i).sqrt();
            // (c) modal damping ratio φᵀDφ / (2 ω₁ φᵀMφ), D = d·𝟙.
            let phi: Vec<f64> = vecs.iter().map(|row| row[imax]).collect();
            let phi_m_phi: f64 = (0..n)
                .map(|r| (0..n).map(|s| phi[r] * mm[r][s] * phi[s]).sum::<f64>())
                .sum();
            let phi_d_phi: f64 = phi.iter().map(|p| p * p * cal.joint_damping).sum();
            let zeta = phi_d_phi / (2.0 * w1 * phi_m_phi);
            let zeta_rod = c / (2.0 * (k * i).sqrt());
            let c_err = (zeta - zeta_rod) / zeta_rod;
            eprintln!(
                "model {name} N={n:>2}: (a) {:+.1e} (b) {:+.1e} (c) {:+.1e}  α = {:.4}",
                a_err, b_err, c_err, cal.mass_scale
            );
            assert!(
                // The manual (docs/src/references.md): "exact to below 10⁻¹²".
                a_err.abs() < 1e-12 && b_err.abs() < 1e-12 && c_err.abs() < 1e-12,
                "model {name} N={n}: {a_err} {b_err} {c_err}"
            );
        }
    }
}

/// A scene for model `m` of Table II with `n` segments. `psi_deg` sets a constant Ψ.
fn explicit_scene(
    m: usize,
    n: usize,
    flow_lpm: f64,
    theta0_deg: f64,
    psi_deg: f64,
    duration: f64,
) -> Scene {
    let (_, l, i, k, c, _) = TABLE_II[m];
    let src = format!(
        "[sim]\nduration = {duration}\n[[actuator]]\nlength_mm = {}\ninertia = {i}\nstiffness = {k}\ndamping = {c}\n\
         channel_area = 2.8e-5\nhysteresis = [[0.0, {psi_deg}]]\nflow_lpm = {flow_lpm}\nsegments = {n}\ninitial_angle_deg = {theta0_deg}\n",
        l * 1e3
    );
    Scene::parse(
        std::path::Path::new("calibration.toml"),
        &src,
        &Overrides::default(),
    )
    .unwrap()
}

#[test]
fn rapier_chain_static_chord_angle_is_f_l_over_k() {
    // A constant thrust (Ψ = 80° is never reached, so s stays +1) at 12 L/min: F·l/k ≈ 1°,
    // small enough for linear theory. After 5 s (≈ 8 decay times) the chain is at rest.
    let mut failures = Vec::new();
    for m in 0..4 {
        let mut worst: f64 = 0.0;
        let (name, l, _, k, _, _) = TABLE_II[m];
        let q = 12.0 / 60_000.0;
        let expected = 1.2 * q * q / 2.8e-5 * l / k;
        for n in NS {
            let run = simulate(
                &explicit_scene(m, n, 12.0, 0.0, 80.0, 5.0),
                false,
                &mut |_, _| {},
            )
            .unwrap();
            let theta = *run.trace.theta[0].last().unwrap();
            let err = (theta - expected) / expected;
            eprintln!(
                "model {name} N={n:>2}: static chord {:.5}°, F·l/k {:.5}°, {:+.3}%",
                theta.to_degrees(),
                expected.to_degrees(),
                100.0 * err
            );
            assert!(
                err.abs() < 0.01,
                "model {name} N={n}: {theta} vs {expected}"
            );
            worst = worse(worst, err);
        }
        failures.extend(
            hold_manual(
                NO_JET,
                "N = 1 … 16: static chord angle",
                m + 1,
                100.0 * worst,
            )
            .err(),
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn rapier_chain_free_decay_has_the_rod_frequency_and_damping() {
    // No flow: free decay from 5° (linear regime). Frequency from zero crossings against the
    // rod's damped frequency; damping ratio from the decay of successive maxima.
    let mut failures = Vec::new();
    for m in 0..4 {
        let (mut worst_f, mut worst_z): (f64, f64) = (0.0, 0.0);
        let (name, _, i, k, c, _) = TABLE_II[m];
        let zeta_rod = c / (2.0 * (k * i).sqrt());
        let fd = (k / i).sqrt() * (1.0 - zeta_rod * zeta_rod).sqrt() / std::f64::consts::TAU;
        for n in NS {
            let run = simulate(
                &explicit_scene(m, n, 0.0, 5.0, 80.0, 2.0),
                false,
                &mut |_, _| {},
            )
            .unwrap();
            let y = &run.trace.theta[0];
            let o = analyse(Signal { t: &run.trace.t, y }, 0.0);
            let f = o.frequency_hz.unwrap();
            let peaks: Vec<f64> = (1..y.len() - 1)
                .filter(|&j| y[j] > y[j - 1] && y[j] >= y[j + 1] && y[j] > 0.0)
                .map(|j| y[j])
                .collect();
            let delta = (peaks[0] / peaks[2]).ln() / 2.0;
            let zeta = delta / (std::f64::consts::TAU.powi(2) + delta * delta).sqrt();
            let (f_err, z_err) = ((f - fd) / fd, (zeta - zeta_rod) / zeta_rod);
            eprintln!(
                "model {name} N={n:>2}: f {f:.4} Hz vs {fd:.4} ({:+.3}%), ζ {zeta:.4} vs {zeta_rod:.4} ({:+.2}%)",
                100.0 * f_err,
                100.0 * z_err
            );
            assert!(f_err.abs() < 0.01, "model {name} N={n}: f {f} vs {fd}");
            assert!(
                z_err.abs() < 0.05,
                "model {name} N={n}: ζ {zeta} vs {zeta_rod}"
            );
            worst_f = worse(worst_f, f_err);
            worst_z = worse(worst_z, z_err);
        }
        failures.extend(
            hold_manual(
                NO_JET,
                "N = 1 … 16: free-decay frequency",
                m + 1,
                100.0 * worst_f,
            )
            .err(),
        );
        failures.extend(
            hold_manual(
                NO_JET,
                "N = 1 … 16: free-decay damping ratio",
                m + 1,
                100.0 * worst_z,
            )
            .err(),
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
