//! Rough ground: a Gaussian random heightfield with a stated RMS height `h` and correlation
//! length `ℓ`, its heights correlated as C(r) = h²·exp(−r²/ℓ²).
//!
//! White noise on a grid of spacing ℓ/4 (ChaCha8 seeded from the scene's seed, standard normal
//! samples) is smoothed by the separable kernel exp(−2r²/ℓ²), whose self-convolution is
//! exp(−r²/ℓ²); the grid wraps around (the field is periodic over its size). The result is
//! shifted to zero mean and scaled to exactly the stated RMS ([`generate`]).
//!
//! As ground ([`ground`]) it is lifted so that its lowest point is at the ground's height, as a
//! heightfield image's black is (and as MuJoCo's heightfields stand on their base), and faded to
//! that height over one correlation length at its edges, so that it meets the plane around it
//! without a cliff.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::HeightGrid;

/// Grid cells per correlation length.
pub const CELLS_PER_CORRELATION: f64 = 4.0;
/// The kernel reaches this many correlation lengths each side (exp(−8) ≈ 3·10⁻⁴ at its end).
const KERNEL_REACH: f64 = 2.0;
/// Most grid points along a side.
pub const MAX_POINTS: usize = 1025;

/// Grid points along a side of `size` for correlation length `corr` (both m).
pub fn points_along(size: f64, corr: f64) -> usize {
    ((size / corr * CELLS_PER_CORRELATION).round() as usize).max(1) + 1
}

/// The rough heightfield of `size_x` × `size_z` (m), RMS `rms` and correlation length `corr`
/// (m), from `seed`. The caller keeps [`points_along`] within [`MAX_POINTS`].
pub fn generate(rms: f64, corr: f64, seed: u64, size_x: f64, size_z: f64) -> HeightGrid {
    let (nx, nz) = (points_along(size_x, corr), points_along(size_z, corr));
    // The periodic field's period is the grid (the last row and column repeat the first).
    let (px, pz) = (nx - 1, nz - 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise: Vec<f64> = (0..px * pz)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let kernel = |spacing: f64| -> Vec<f64> {
        let reach = (KERNEL_REACH * corr / spacing).ceil() as isize;
        (-reach..=reach)
            .map(|k| {
                let d = k as f64 * spacing;
                (-2.0 * d * d / (corr * corr)).exp()
            })
            .collect()
    };
    let (kx, kz) = (kernel(size_x / px as f64), kernel(size_z / pz as f64));
    let smooth = |src: &[f64], k: &[f64], along_x: bool| -> Vec<f64> {
        let r = (k.len() / 2) as isize;
        let mut out = vec![0.0; src.len()];
        for i in 0..pz {
            for j in 0..px {
                let mut s = 0.0;
                for (t, w) in k.iter().enumerate() {
                    let o = t as isize - r;
                    let (ii, jj) = if along_x {
                        (i, (j as isize + o).rem_euclid(px as isize) as usize)
                    } else {
                        ((i as isize + o).rem_euclid(pz as isize) as usize, j)
                    };
                    s += w * src[ii * px + jj];
                }
                out[i * px + j] = s;
            }
        }
        out
    };
    let field = smooth(&smooth(&noise, &kx, true), &kz, false);
    let n = field.len() as f64;
    let mean = field.iter().sum::<f64>() / n;
    let var = field.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let scale = if var > 0.0 { rms / var.sqrt() } else { 0.0 };
    let mut heights = Vec::with_capacity(nx * nz);
    for i in 0..nz {
        for j in 0..nx {
            heights.push((field[(i % pz) * px + (j % px)] - mean) * scale);
        }
    }
    HeightGrid {
        nrows: nz,
        ncols: nx,
        heights,
        size_x,
        size_z,
    }
}

/// The rough patch as ground: [`generate`]d, lifted so that its lowest point is at 0, and faded
/// over one correlation length at its edges (a smoothstep in each direction) to one RMS height
/// *below* 0: its border lies under the plane around it, so that a body sliding from the plane
/// onto the patch meets the patch's rising surface, not the edge of its outer triangles (where
/// two colliders meet at one height, a box catches on the seam and stops).
pub fn ground(rms: f64, corr: f64, seed: u64, size_x: f64, size_z: f64) -> HeightGrid {
    let mut g = generate(rms, corr, seed, size_x, size_z);
    let (lo, _) = g.range();
    let fade = |d: f64| {
        let t = (d / corr).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let (nx, nz) = (g.ncols, g.nrows);
    for i in 0..nz {
        let z = size_z * i as f64 / (nz - 1) as f64;
        let wz = fade(z.min(size_z - z));
        for j in 0..nx {
            let x = size_x * j as f64 / (nx - 1) as f64;
            let w = wz * fade(x.min(size_x - x));
            let h = &mut g.heights[i * nx + j];
            *h = (*h - lo) * w - (1.0 - w) * rms;
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Normalised autocorrelation of the periodic grid at a lag of `lag` cells along x or z.
    fn autocorrelation(g: &HeightGrid, lag: usize, along_x: bool) -> f64 {
        let (px, pz) = (g.ncols - 1, g.nrows - 1);
        let (mut s, mut v) = (0.0, 0.0);
        for i in 0..pz {
            for j in 0..px {
                let a = g.at(i, j);
                let b = if along_x {
                    g.at(i, (j + lag) % px)
                } else {
                    g.at((i + lag) % pz, j)
                };
                s += a * b;
                v += a * a;
            }
        }
        s / v
    }

    #[test]
    fn rough_ground_has_its_rms_and_a_gaussian_correlation_of_its_length() {
        let (rms, corr) = (1.0e-3, 0.02);
        let g = generate(rms, corr, 7, 1.0, 1.0);
        assert_eq!((g.nrows, g.ncols), (201, 201));
        let (px, pz) = (g.ncols - 1, g.nrows - 1);
        let mut m = 0.0;
        let mut m2 = 0.0;
        for i in 0..pz {
            for j in 0..px {
                m += g.at(i, j);
                m2 += g.at(i, j).powi(2);
            }
        }
        let n = (px * pz) as f64;
        assert!((m / n).abs() < 1e-12, "mean {}", m / n);
        assert!(((m2 / n).sqrt() - rms).abs() < 1e-12);
        // C(r)/C(0) = exp(−r²/ℓ²): at r = ℓ/2, ℓ, 3ℓ/2 (2, 4, 6 cells), along both axes. The
        // estimate's noise over (1 m / 20 mm)² = 2500 correlation areas is about 0.03.
        for (cells, r) in [(2usize, 0.5f64), (4, 1.0), (6, 1.5)] {
            let want = (-r * r).exp();
            for along_x in [true, false] {
                let got = autocorrelation(&g, cells, along_x);
                assert!(
                    (got - want).abs() < 0.06,
                    "lag {r} ℓ along {}: {got:.3}, analytic {want:.3}",
                    if along_x { "x" } else { "z" }
                );
            }
        }
    }

    #[test]
    fn as_ground_it_stands_on_the_plane_and_meets_it_at_its_edges() {
        let (rms, corr) = (1.0e-3, 0.02);
        let field = generate(rms, corr, 9, 0.4, 0.3);
        let g = ground(rms, corr, 9, 0.4, 0.3);
        let (lo, _) = field.range();
        assert!(g.heights.iter().all(|h| *h >= -rms));
        for i in 0..g.nrows {
            for j in 0..g.ncols {
                let edge = i == 0 || j == 0 || i == g.nrows - 1 || j == g.ncols - 1;
                let inner = (4..g.nrows - 4).contains(&i) && (4..g.ncols - 4).contains(&j);
                if edge {
                    assert_eq!(g.at(i, j), -rms);
                } else if inner {
                    // Beyond a correlation length (4 cells) from the edges: the field, lifted.
                    assert!((g.at(i, j) - (field.at(i, j) - lo)).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_ground_and_another_seed_another() {
        let a = generate(1e-3, 0.02, 3, 0.2, 0.3);
        assert_eq!(a, generate(1e-3, 0.02, 3, 0.2, 0.3));
        assert_ne!(a.heights, generate(1e-3, 0.02, 4, 0.2, 0.3).heights);
        // The periodic field's last row and column repeat the first.
        assert_eq!(a.at(0, 0), a.at(a.nrows - 1, a.ncols - 1));
    }
}
