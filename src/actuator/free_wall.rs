//! The free wall (Fig. 7 of the paper): the 9 mm flexible tip of the actuator's inner wall, as a
//! quasi-static cantilever flap that splits the supply flow between the two exit channels. Off by
//! default (a scene's `[actuator.free_wall]` turns it on); without it the wall is rigid and
//! sealed and all of Q leaves through the open channel, as in the paper's model.
//!
//! **Flow network** (incompressible at Mach ≤ 0.15, quasi-steady). One plenum feeds three paths
//! to ambient: the open channel, the nominally closed one and a thrust-free leak. With the flap's
//! tip lifted `y` off the closed seat, the tip passages are `a_c = w·(δ₀ + y)` and
//! `a_o = w·(δ₀ + slot − y)`. Each passage (discharge coefficient C_d) is in series with its
//! channel exit of area A, so its effective area is `(1/(C_d·a)² + 1/A²)^(−1/2)`; the leak's is
//! `C_d·λ·A`. The flows are in proportion to the effective areas and the open channel takes the
//! remainder, so `q_open + q_closed + q_leak = Q` exactly.
//!
//! **Thrust.** Each channel's jet is turned 90° at the tip (eq. 3), so the two lateral momentum
//! fluxes oppose: `F = ρ·(q_open² − q_closed²)/A` toward the open side, written
//! `F = TF·ρQ²/A` with the thrust factor `TF = (q_open² − q_closed²)/Q²`. A centred flap
//! (`a_o = a_c`) gives TF = 0: the two venting channels cancel (Fig. 12). A rigid, sealed wall
//! gives TF = 1, today's ρQ²/A.
//!
//! **Loads on the flap**, positive toward the centre:
//! - the face (length L − ℓ): the open channel's flow at q_open/A lowers the static pressure on
//!   its side against the slower closed side, `w·(L − ℓ)·½ρ·[(q_o/A)² − (q_c/A)²]`, the Bernoulli
//!   suction of Fig. 12;
//! - the tip land (length ℓ): it sees the tip-passage (vena contracta) velocities,
//!   `w·ℓ·½ρ·[(q_o/(C_d·a_o))² − (q_c/(C_d·a_c))²]`;
//! - the cantilever pulls back to the seat with `K_f·(y + y_p)`, `K_f = 8·E·I_f/L³` (the resultant
//!   of a uniform load over the tip deflection it causes, `p·w·L⁴/(8·E·I_f)`), `I_f = w·t³/12`,
//!   and `y_p` the seat preload.
//!
//! **Equilibrium.** At every switch the flap is thrown onto the new seat; it then lifts along the
//! net load to the first equilibrium, clamped at the centre. The flap's first mode (59 Hz for the
//! default set, [`FreeWall::natural_frequency`]) is 8–30× the actuators' 2–7 Hz, so it settles
//! within a small part of a half period, and at a constant flow every half period sees the same
//! (mirrored) split: the split is a function of Q alone.
//!
//! **Sources** (one parameter set for Models A–D; [`FreeWall::default`]): E = 1 MPa and L = 9 mm
//! are measured (Table I, Fig. 7); K_f and C_d = 0.62 (a sharp-edged slot) are derived; the width,
//! thickness, slot, residual gap and land are assumed (Fig. 7 does not give them); the preload
//! `y_p` is the one constant calibrated to the paper's observed stop band (the flap lifts off at
//! 40 L/min, its lower edge). The measurement that would replace it: a clamped actuator's channel
//! split against Q (the flow at which the closed channel starts to carry flow), or CFD of the tip.
//! The flap's quasi-static lift only grows with Q (every fluid load is ρQ² times a function of
//! the lift, the spring does not depend on Q), so whatever band it gives has no upper edge from
//! the flap alone: the manual's page on the switch's physics says what that means.

/// Geometry, material and the one calibrated constant of the free wall (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct FreeWall {
    /// Young's modulus E (Pa). Measured: Table I, 1 MPa.
    pub youngs_modulus: f64,
    /// Flap thickness t (m). Assumed 1.0 mm, the thinnest reliable wall of such a print.
    pub thickness: f64,
    /// Free length L (m). Measured: Fig. 7, 9 mm.
    pub free_length: f64,
    /// Flap (and channel) width w (m). Assumed 10 mm, so a channel of A = 2.8e-5 m² is 2.8 mm
    /// high.
    pub width: f64,
    /// Tip slot (m): the open tip passage when latched; the centre is at lift `slot/2`. Assumed
    /// one channel height, A/w = 2.8 mm, so a latched open passage passes area A.
    pub slot: f64,
    /// Residual gap δ₀ (m) between the latched tip and its seat. Assumed 0.125 mm, a print gap
    /// for which the latched thrust factor is 0.90 (the φ of Table II's Ψ law).
    pub seat_gap: f64,
    /// Thrust-free leak area as a fraction of A (-). 0: the paper's bond is sealed.
    pub leak_ratio: f64,
    /// Discharge coefficient C_d of the tip passages and the leak (-). Derived: 0.62, a
    /// sharp-edged slot.
    pub discharge_coefficient: f64,
    /// Length ℓ of the tip land that sees the tip-passage velocity (m). Assumed 1 mm.
    pub land: f64,
    /// **The calibrated constant**: the seat preload y_p (m), the interference by which the
    /// unloaded flap would pass its seat (it is pressed on with K_f·y_p). Set so the flap lifts
    /// off at 40 L/min ([`FreeWall::CALIBRATION_LPM`]) with the other defaults.
    pub preload: f64,
}

/// The flow split at one flap position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// Flow through the open channel (m³/s).
    pub q_open: f64,
    /// Flow through the nominally closed channel (m³/s).
    pub q_closed: f64,
    /// Thrust-free leak flow (m³/s).
    pub q_leak: f64,
    /// Flap lift as a fraction of the way to the centre: 0 latched, 1 centred (-).
    pub lift: f64,
    /// Net lateral thrust toward the open side in units of ρQ²/A, `(q_open² − q_closed²)/Q²`.
    pub thrust_factor: f64,
}

impl Split {
    /// The rigid, sealed wall's split: all of `q` through the open channel.
    pub fn sealed(q: f64) -> Self {
        Self {
            q_open: q,
            q_closed: 0.0,
            q_leak: 0.0,
            lift: 0.0,
            thrust_factor: if q > 0.0 { 1.0 } else { 0.0 },
        }
    }

    /// The open and closed channels' shares of the supply (-), (1, 0) without flow.
    pub fn shares(&self) -> (f64, f64) {
        let q = self.q_open + self.q_closed + self.q_leak;
        if q > 0.0 {
            (self.q_open / q, self.q_closed / q)
        } else {
            (1.0, 0.0)
        }
    }
}

impl Default for FreeWall {
    fn default() -> Self {
        let width = 10e-3;
        Self {
            youngs_modulus: 1e6,
            thickness: 1.0e-3,
            free_length: 9e-3,
            width,
            slot: 2.8e-5 / width,
            seat_gap: 0.125e-3,
            leak_ratio: 0.0,
            discharge_coefficient: 0.62,
            land: 1.0e-3,
            preload: Self::DEFAULT_PRELOAD,
        }
    }
}

impl FreeWall {
    /// The flow (L/min) the default preload is calibrated to: the flap lifts off its seat there,
    /// the lower edge of the paper's observed 40–50 L/min stop band.
    pub const CALIBRATION_LPM: f64 = 40.0;

    /// The default preload (m): [`Self::calibrated_preload`] of the default set at
    /// [`Self::CALIBRATION_LPM`], ρ = 1.2 kg/m³ and A = 2.8e-5 m² (a test recomputes it).
    pub const DEFAULT_PRELOAD: f64 = 2.3514e-3;

    /// A rigid, sealed wall: no lift, no leak; the paper's switch, all of Q through the open
    /// channel at ρQ²/A.
    pub fn rigid() -> Self {
        Self {
            youngs_modulus: f64::INFINITY,
            seat_gap: 0.0,
            leak_ratio: 0.0,
            preload: 0.0,
            ..Self::default()
        }
    }

    /// Flap second moment of area I_f = w·t³/12 (m⁴).
    pub fn second_moment(&self) -> f64 {
        self.width * self.thickness.powi(3) / 12.0
    }

    /// Flap stiffness K_f (N/m): a uniform load's resultant over the tip deflection it causes,
    /// `8·E·I_f/L³`; infinite for a rigid wall.
    pub fn stiffness(&self) -> f64 {
        8.0 * self.youngs_modulus * self.second_moment() / self.free_length.powi(3)
    }

    /// Tip deflection (m) of the flap under a uniform pressure `p` (Pa), from this model's
    /// stiffness: resultant `p·w·L` over [`Self::stiffness`].
    pub fn tip_deflection_uniform(&self, p: f64) -> f64 {
        p * self.width * self.free_length / self.stiffness()
    }

    /// First bending natural frequency (Hz) of the flap in vacuo for a material density `rho_s`
    /// (kg/m³): `(1.8751²/2π)·√(E·t²/(12·ρ_s·L⁴))`.
    pub fn natural_frequency(&self, rho_s: f64) -> f64 {
        1.875_104_f64.powi(2) / std::f64::consts::TAU
            * (self.youngs_modulus * self.thickness.powi(2)
                / (12.0 * rho_s * self.free_length.powi(4)))
            .sqrt()
    }

    /// The tip passages' areas (open, closed) at lift `y` (m²).
    fn passages(&self, y: f64) -> (f64, f64) {
        (
            self.width * (self.seat_gap + self.slot - y),
            self.width * (self.seat_gap + y),
        )
    }

    /// The split at supply flow `q` (m³/s) with the tip held at lift `y` (m) for channel exits
    /// of area `area` (m²); no equilibrium is sought.
    pub fn split_at(&self, q: f64, area: f64, y: f64) -> Split {
        let cd = self.discharge_coefficient;
        let eff = |a: f64| {
            if a > 0.0 {
                ((cd * a).powi(-2) + area.powi(-2)).powf(-0.5)
            } else {
                0.0
            }
        };
        let (a_o, a_c) = self.passages(y);
        let (e_o, e_c, e_l) = (eff(a_o), eff(a_c), cd * self.leak_ratio * area);
        let total = e_o + e_c + e_l;
        let (q_closed, q_leak) = if total > 0.0 {
            (q * e_c / total, q * e_l / total)
        } else {
            (0.0, 0.0)
        };
        let q_open = q - q_closed - q_leak;
        Split {
            q_open,
            q_closed,
            q_leak,
            lift: y / (0.5 * self.slot),
            thrust_factor: if q > 0.0 {
                (q_open * q_open - q_closed * q_closed) / (q * q)
            } else {
                0.0
            },
        }
    }

    /// The fluid load on the flap toward the centre (N) at flow `q` (m³/s), lift `y` (m), air
    /// density `rho` (kg/m³) and channel area `area` (m²): face suction plus tip land.
    pub fn fluid_load(&self, q: f64, rho: f64, area: f64, y: f64) -> f64 {
        let s = self.split_at(q, area, y);
        let (a_o, a_c) = self.passages(y);
        let cd = self.discharge_coefficient;
        let v2 = |qi: f64, a: f64| {
            if a > 0.0 {
                (qi / (cd * a)).powi(2)
            } else {
                0.0
            }
        };
        let face = self.width
            * (self.free_length - self.land)
            * 0.5
            * rho
            * ((s.q_open / area).powi(2) - (s.q_closed / area).powi(2));
        let land = self.width * self.land * 0.5 * rho * (v2(s.q_open, a_o) - v2(s.q_closed, a_c));
        face + land
    }

    /// Net load toward the centre (N): the fluid load less the cantilever's pull to the seat.
    fn net_load(&self, q: f64, rho: f64, area: f64, y: f64) -> f64 {
        self.fluid_load(q, rho, area, y) - self.stiffness() * (y + self.preload)
    }

    /// The quasi-static split at flow `q` (m³/s), air density `rho` (kg/m³) and channel area
    /// `area` (m²): the flap, thrown onto its seat at the switch, lifts along the net load to
    /// the first equilibrium (clamped at the centre). A rigid wall stays on its seat.
    pub fn split(&self, q: f64, rho: f64, area: f64) -> Split {
        let h = 0.5 * self.slot;
        if !self.stiffness().is_finite() || q <= 0.0 || self.net_load(q, rho, area, 0.0) <= 0.0 {
            return self.split_at(q, area, 0.0);
        }
        // March up from the seat until the net load turns, then bisect the step.
        const STEPS: usize = 400;
        let f = |y: f64| self.net_load(q, rho, area, y);
        let mut y = 0.0;
        for i in 1..=STEPS {
            let next = h * i as f64 / STEPS as f64;
            if f(next) <= 0.0 {
                let (mut a, mut b) = (y, next);
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if f(m) > 0.0 { a = m } else { b = m }
                }
                return self.split_at(q, area, 0.5 * (a + b));
            }
            y = next;
        }
        self.split_at(q, area, h)
    }

    /// The flow (m³/s) at which the flap lifts off its seat (the net load at the seat turns
    /// positive), searched up to `q_max`; `None` if it stays seated (a rigid wall always does).
    pub fn lift_off_flow(&self, rho: f64, area: f64, q_max: f64) -> Option<f64> {
        if !self.stiffness().is_finite() {
            return None;
        }
        let lifts = |q: f64| self.net_load(q, rho, area, 0.0) > 0.0;
        if !lifts(q_max) {
            return None;
        }
        let (mut lo, mut hi) = (0.0, q_max);
        for _ in 0..80 {
            let m = 0.5 * (lo + hi);
            if lifts(m) { hi = m } else { lo = m }
        }
        Some(hi)
    }

    /// The preload (m) at which this flap lifts off at flow `q` (m³/s): the seat's fluid load
    /// over K_f. It is how [`Self::DEFAULT_PRELOAD`] is calibrated.
    pub fn calibrated_preload(&self, q: f64, rho: f64, area: f64) -> f64 {
        self.fluid_load(q, rho, area, 0.0) / self.stiffness()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::lpm_to_m3s;

    const RHO: f64 = 1.2;
    const AREA: f64 = 2.8e-5;

    #[test]
    fn the_channels_and_the_leak_carry_all_of_q_at_every_lift_and_flow() {
        let w = FreeWall {
            leak_ratio: 0.05,
            ..FreeWall::default()
        };
        for i in 0..=40 {
            let y = 0.5 * w.slot * i as f64 / 40.0;
            for lpm in [5.0, 20.0, 45.0, 80.0, 150.0] {
                let q = lpm_to_m3s(lpm);
                for s in [w.split_at(q, AREA, y), w.split(q, RHO, AREA)] {
                    assert!((s.q_open + s.q_closed + s.q_leak - q).abs() <= 1e-15 * q);
                    assert!(s.q_open > 0.0 && s.q_closed > 0.0 && s.q_leak > 0.0);
                }
            }
        }
    }

    #[test]
    fn the_flap_under_uniform_pressure_deflects_as_a_cantilever() {
        // Euler–Bernoulli, clamped-free, uniform load q = p·w per length: δ = qL⁴/(8EI).
        let w = FreeWall::default();
        let p = 250.0;
        let i = 10e-3 * 1e-3_f64.powi(3) / 12.0;
        let expect = p * 10e-3 * 9e-3_f64.powi(4) / (8.0 * 1e6 * i);
        assert!((w.tip_deflection_uniform(p) - expect).abs() <= 1e-12 * expect);
        // The same against the beam's own clamped-free static shape integrated numerically:
        // EI·y'''' = q, y(0) = y'(0) = 0, M(L) = V(L) = 0 ⇒ EI·y'' = q(L − x)²/2.
        let n = 20_000;
        let (l, ei, load) = (9e-3, 1e6 * i, p * 10e-3);
        let dx = l / n as f64;
        let (mut slope, mut defl) = (0.0, 0.0);
        for k in 0..n {
            let x = (k as f64 + 0.5) * dx;
            let curv = load * (l - x).powi(2) / (2.0 * ei);
            defl += slope * dx + 0.5 * curv * dx * dx;
            slope += curv * dx;
        }
        assert!((defl - expect).abs() < 1e-6 * expect, "{defl} vs {expect}");
    }

    #[test]
    fn a_rigid_sealed_wall_is_the_papers_switch() {
        let w = FreeWall::rigid();
        for lpm in [10.0, 40.0, 45.0, 80.0, 200.0] {
            let q = lpm_to_m3s(lpm);
            let s = w.split(q, RHO, AREA);
            assert_eq!(s, Split::sealed(q));
            assert_eq!(s.thrust_factor * RHO * q * q / AREA, RHO * q * q / AREA);
        }
        assert_eq!(w.lift_off_flow(RHO, AREA, 1.0), None);
    }

    #[test]
    fn a_centred_flap_gives_no_net_thrust() {
        let w = FreeWall::default();
        let s = w.split_at(lpm_to_m3s(45.0), AREA, 0.5 * w.slot);
        assert!((s.q_open - s.q_closed).abs() < 1e-18);
        assert!(s.thrust_factor.abs() < 1e-12 && (s.lift - 1.0).abs() < 1e-12);
        assert_eq!(s.shares(), (0.5, 0.5));
    }

    #[test]
    fn the_default_preload_is_its_calibration_and_the_flap_lifts_off_there() {
        let w = FreeWall::default();
        let q40 = lpm_to_m3s(FreeWall::CALIBRATION_LPM);
        let y_p = w.calibrated_preload(q40, RHO, AREA);
        assert!((y_p - FreeWall::DEFAULT_PRELOAD).abs() < 1e-7, "{y_p}");
        let q = w.lift_off_flow(RHO, AREA, lpm_to_m3s(200.0)).unwrap();
        assert!((crate::actuator::m3s_to_lpm(q) - 40.0).abs() < 0.01);
        assert_eq!(w.split(lpm_to_m3s(39.0), RHO, AREA).lift, 0.0);
        assert!(w.split(lpm_to_m3s(41.0), RHO, AREA).lift > 0.0);
    }

    #[test]
    fn the_settled_flap_is_an_equilibrium_and_the_split_weakens_with_flow() {
        let w = FreeWall::default();
        let mut last = f64::INFINITY;
        for lpm in [45.0, 50.0, 60.0, 80.0] {
            let q = lpm_to_m3s(lpm);
            let s = w.split(q, RHO, AREA);
            let y = s.lift * 0.5 * w.slot;
            // The load balances the spring there, to the bisection's precision.
            let scale = w.stiffness() * w.preload;
            assert!(w.net_load(q, RHO, AREA, y).abs() < 1e-9 * scale, "{lpm}");
            assert!(
                s.lift > 0.0 && s.lift < 1.0 && s.thrust_factor < last,
                "{lpm}: {s:?}"
            );
            last = s.thrust_factor;
        }
    }

    #[test]
    fn the_flap_is_quasi_static_against_the_actuators() {
        // Resin about 1150 kg/m³: 59 Hz against the actuators' 2–7 Hz.
        let f = FreeWall::default().natural_frequency(1150.0);
        assert!((55.0..65.0).contains(&f), "{f}");
    }
}
