//! The free wall (Fig. 7 of the paper): the 9 mm flexible tip of the inner wall, modelled as a
//! quasi-static cantilever flap that splits the supply flow between the two exit channels.
//!
//! Flow network (incompressible, quasi-steady): one plenum feeds three paths to ambient, the open
//! channel, the closed channel and a thrust-free leak. The flap tip throttles the two channels:
//! with tip lift `y` (m) off the closed seat, the tip passages are `a_c = w·(δ₀ + y)` and
//! `a_o = w·(δ₀ + slot − y)`; each passage (discharge coefficient C_d) is in series with its
//! channel exit of area `A`, so its effective area is `(1/(C_d·a)² + 1/A²)^(-1/2)`. The flows
//! are in proportion to the effective areas; the open channel takes the remainder, so
//! `q_open + q_closed + q_leak = Q` by construction. Each channel jet is turned 90° at the tip
//! (eq. 3 of the paper), so the net lateral thrust is `ρ·(q_open² − q_closed²)/A` toward the
//! open side: `thrust_factor = (q_open² − q_closed²)/Q²`.
//!
//! Forces on the flap, positive toward the centre: the open-channel flow along the flap face
//! (length `L − land`) lowers its static pressure by `½ρ(q/A)²` against the nearly stagnant
//! closed side, the tip land (length `land`) sees the tip-passage velocities `q/(C_d·a)`, and
//! the cantilever pulls back toward the seat with stiffness `8·E·I_f/L³` (resultant of a
//! uniform load over tip deflection) plus the calibrated seat preload.

/// Geometry, material and the one calibrated constant of the free wall (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct FreeWall {
    /// Young's modulus E (Pa); Table I: 1 MPa. `f64::INFINITY` gives a rigid wall.
    pub youngs_modulus: f64,
    /// Flap thickness t (m). Assumed 1.0 mm: a typical thinnest reliable wall of a Shore A 25
    /// print; Fig. 7 does not give it.
    pub thickness: f64,
    /// Free length L (m); Fig. 7: 9 mm.
    pub free_length: f64,
    /// Flap (and channel) width w (m). Assumed 10 mm, so a channel of area A = 2.8e-5 m² is
    /// 2.8 mm high.
    pub width: f64,
    /// Tip slot (m): the open tip passage when latched; the centre is at lift `slot/2`. Assumed
    /// equal to one channel height A/w (2.8 mm), so a latched open passage passes area A.
    pub slot: f64,
    /// Residual gap δ₀ (m) between the latched tip and its seat. Assumed 0.125 mm, the value for
    /// which the latched thrust factor is 0.90, the φ of the Table II Ψ law.
    pub leak_gap: f64,
    /// Thrust-free leak area as a fraction of A (-). 0: the paper reports a sealed attachment.
    pub leak_ratio: f64,
    /// Discharge coefficient C_d of the tip passages and the leak (-); 0.62, sharp-edged slot.
    pub discharge_coefficient: f64,
    /// Length of the tip land (m) that sees the tip-passage velocity. Assumed 1 mm (seat lip).
    pub land: f64,
    /// THE calibrated constant: seat preload, the interference (m) by which the unloaded flap
    /// would pass its seat, i.e. the flap is pressed onto the seat with force `stiffness·preload`.
    /// Calibrated so that the flap lifts off at 40 L/min, the lower end of the paper's stop band
    /// (2.351 mm for the default set). A clamped actuator's channel split against Q (the flow at
    /// which the closed channel starts to carry flow), or CFD of the tip, would replace it.
    pub preload: f64,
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
            leak_gap: 0.125e-3,
            leak_ratio: 0.0,
            discharge_coefficient: 0.62,
            land: 1.0e-3,
            preload: 2.351e-3,
        }
    }
}

/// A rigid, sealed wall: no lift, no leak; reduces to the paper's switch (all of Q through the
/// open channel, thrust ρQ²/A).
pub fn stiff() -> FreeWall {
    FreeWall {
        youngs_modulus: f64::INFINITY,
        leak_gap: 0.0,
        leak_ratio: 0.0,
        preload: 0.0,
        ..FreeWall::default()
    }
}

/// The flap's hysteresis state: its tip lift off the closed seat (m). Reset with
/// [`WallState::latch`] whenever the jet switch flips (the flap is thrown onto the other seat).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallState {
    /// Tip lift y off the closed seat (m), 0 ..= slot/2.
    pub lift: f64,
}

impl WallState {
    /// Puts the flap back on its (new) seat: lift 0.
    pub fn latch(&mut self) {
        self.lift = 0.0;
    }
}

/// The flow split at one flap position (flows in m³/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// Flow through the open channel (m³/s).
    pub q_open: f64,
    /// Flow through the nominally closed channel (m³/s).
    pub q_closed: f64,
    /// Thrust-free leak flow (m³/s).
    pub q_leak: f64,
    /// Flap lift as a fraction of the way to the centre: 0 latched .. 1 centred (-).
    pub lift: f64,
    /// Net lateral thrust toward the open side in units of ρQ²/A:
    /// `(q_open² − q_closed²)/Q²` (-).
    pub thrust_factor: f64,
}

impl FreeWall {
    /// Flap bending stiffness I_f = w·t³/12 (m⁴).
    fn second_moment(&self) -> f64 {
        self.width * self.thickness.powi(3) / 12.0
    }

    /// Stiffness (N/m): resultant of a uniform load over the tip deflection it causes,
    /// `8·E·I_f/L³`; infinite for a rigid wall.
    pub fn stiffness(&self) -> f64 {
        8.0 * self.youngs_modulus * self.second_moment() / self.free_length.powi(3)
    }

    /// Tip deflection (m) of the flap under a uniform pressure `p` (Pa): `p·w·L⁴/(8·E·I_f)`.
    pub fn tip_deflection_uniform(&self, p: f64) -> f64 {
        p * self.width * self.free_length.powi(4)
            / (8.0 * self.youngs_modulus * self.second_moment())
    }

    /// First bending natural frequency (Hz) of the flap in vacuo, for a material density
    /// `rho_s` (kg/m³): `(1.875²/2π)·√(E·t²/(12·ρ_s·L⁴))`.
    pub fn natural_frequency(&self, rho_s: f64) -> f64 {
        let beta2 = 1.875_f64.powi(2);
        beta2 / (2.0 * std::f64::consts::PI)
            * (self.youngs_modulus * self.thickness.powi(2)
                / (12.0 * rho_s * self.free_length.powi(4)))
            .sqrt()
    }

    /// The split at supply flow `q` (m³/s) with the tip held at lift `y` (m), for a channel
    /// exit area `area` (m²); no equilibrium is sought.
    pub fn split_at(&self, q: f64, area: f64, y: f64) -> Split {
        let eff = |a: f64| {
            if a <= 0.0 {
                0.0
            } else {
                ((self.discharge_coefficient * a).powi(-2) + area.powi(-2)).powf(-0.5)
            }
        };
        let e_c = eff(self.width * (self.leak_gap + y));
        let e_o = eff(self.width * (self.leak_gap + self.slot - y));
        let e_l = self.discharge_coefficient * self.leak_ratio * area;
        let total = e_o + e_c + e_l;
        let q_closed = q * e_c / total;
        let q_leak = q * e_l / total;
        let q_open = q - q_closed - q_leak;
        Split {
            q_open,
            q_closed,
            q_leak,
            lift: y / (0.5 * self.slot),
            thrust_factor: if q == 0.0 {
                0.0
            } else {
                (q_open * q_open - q_closed * q_closed) / (q * q)
            },
        }
    }

    /// Net force on the flap toward the centre (N) at lift `y` (m): fluid load minus the
    /// cantilever's pull back to the seat, `stiffness·(y + preload)`.
    fn net_force(&self, q: f64, rho: f64, area: f64, y: f64) -> f64 {
        let s = self.split_at(q, area, y);
        let (a_o, a_c) = (
            self.width * (self.leak_gap + self.slot - y),
            self.width * (self.leak_gap + y),
        );
        let v2 = |qi: f64, a: f64| {
            if a > 0.0 {
                (qi / (self.discharge_coefficient * a)).powi(2)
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
        face + land - self.stiffness() * (y + self.preload)
    }

    /// The quasi-static split at flow `q` (m³/s), air density `rho` (kg/m³) and channel area
    /// `area` (m²): the flap moves from `state.lift` along the net force to the first
    /// equilibrium (a rigid wall stays latched); `state` is updated.
    pub fn split(&self, q: f64, rho: f64, area: f64, state: &mut WallState) -> Split {
        let h = 0.5 * self.slot;
        let mut y = state.lift.clamp(0.0, h);
        if self.stiffness().is_finite() {
            let f = |y: f64| self.net_force(q, rho, area, y);
            let dy = h / 400.0;
            let (up, step) = if f(y) > 0.0 { (true, dy) } else { (false, -dy) };
            loop {
                let next = (y + step).clamp(0.0, h);
                if next == y || (f(next) > 0.0) != up {
                    break;
                }
                y = next;
            }
            let next = (y + step).clamp(0.0, h);
            if next != y {
                let (mut a, mut b) = (y, next);
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if (f(m) > 0.0) == up {
                        a = m
                    } else {
                        b = m
                    }
                }
                y = 0.5 * (a + b);
            }
        } else {
            y = 0.0;
        }
        state.lift = y;
        self.split_at(q, area, y)
    }

    /// The quasi-static lift (0..1) reached from the seat at flow `q_lpm` (L/min).
    fn lift_from_seat(&self, q_lpm: f64, rho: f64, area: f64) -> f64 {
        self.split(q_lpm / 60e3, rho, area, &mut WallState::default())
            .lift
    }

    /// The flows (L/min) within `lo_lpm ..= hi_lpm` where the flap, starting from its seat,
    /// settles at a lift of at least `threshold` (0..1): the quasi-static "wall held toward the
    /// centre" band, from a 1 L/min scan refined by bisection at edges inside the range. `None`
    /// when no flow in the range reaches it. An edge at `hi_lpm` means the band runs on past it.
    pub fn centre_band_lpm(
        &self,
        rho: f64,
        area: f64,
        threshold: f64,
        lo_lpm: f64,
        hi_lpm: f64,
    ) -> Option<(f64, f64)> {
        let held = |q: f64| self.lift_from_seat(q, rho, area) >= threshold;
        let edge = |mut out: f64, mut inn: f64| {
            for _ in 0..40 {
                let m = 0.5 * (out + inn);
                if held(m) {
                    inn = m
                } else {
                    out = m
                }
            }
            inn
        };
        let n = (hi_lpm - lo_lpm).ceil() as usize;
        let qs: Vec<f64> = (0..=n).map(|i| (lo_lpm + i as f64).min(hi_lpm)).collect();
        let first = qs.iter().position(|&q| held(q))?;
        let last = qs.iter().rposition(|&q| held(q))?;
        let lo = if first == 0 {
            qs[0]
        } else {
            edge(qs[first - 1], qs[first])
        };
        let hi = if last == n {
            qs[n]
        } else {
            edge(qs[last + 1], qs[last])
        };
        Some((lo, hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RHO: f64 = 1.2;
    const AREA: f64 = 2.8e-5;

    #[test]
    fn flows_and_leak_sum_to_q() {
        let mut w = FreeWall::default();
        w.leak_ratio = 0.05;
        for i in 0..=40 {
            let y = w.slot * 0.5 * i as f64 / 40.0;
            for q_lpm in [5.0, 20.0, 45.0, 80.0, 150.0] {
                let q = q_lpm / 60e3;
                let s = w.split_at(q, AREA, y);
                assert!(((s.q_open + s.q_closed + s.q_leak) - q).abs() <= 1e-15 * q);
                assert!(s.q_open >= 0.0 && s.q_closed >= 0.0 && s.q_leak > 0.0);
                let t = w.split(q, RHO, AREA, &mut WallState { lift: y });
                assert!(((t.q_open + t.q_closed + t.q_leak) - q).abs() <= 1e-15 * q);
            }
        }
    }

    #[test]
    fn uniform_pressure_deflection_is_the_cantilever_formula() {
        let w = FreeWall::default();
        let p = 250.0;
        let i_f = 10e-3 * 1.0e-3_f64.powi(3) / 12.0;
        let expect = p * 10e-3 * 9e-3_f64.powi(4) / (8.0 * 1e6 * i_f);
        assert!((w.tip_deflection_uniform(p) - expect).abs() <= 1e-12 * expect);
        // The stiffness is the uniform load's resultant over that deflection.
        assert!((w.stiffness() * w.tip_deflection_uniform(p) - p * 10e-3 * 9e-3).abs() < 1e-15);
    }

    #[test]
    fn stiff_wall_is_the_paper_switch() {
        let w = stiff();
        for q_lpm in [10.0, 40.0, 45.0, 80.0, 200.0] {
            let q = q_lpm / 60e3;
            let mut st = WallState::default();
            let s = w.split(q, RHO, AREA, &mut st);
            assert_eq!(s.q_open, q);
            assert_eq!((s.q_closed, s.q_leak, s.lift), (0.0, 0.0, 0.0));
            assert_eq!(s.thrust_factor * RHO * q * q / AREA, RHO * q * q / AREA);
        }
    }

    #[test]
    fn centred_wall_gives_no_net_thrust() {
        let w = FreeWall::default();
        let s = w.split_at(45.0 / 60e3, AREA, 0.5 * w.slot);
        assert!((s.q_open - s.q_closed).abs() < 1e-18);
        assert!(s.thrust_factor.abs() < 1e-12);
        assert!((s.lift - 1.0).abs() < 1e-12);
    }

    #[test]
    fn latched_below_liftoff_and_lifted_above() {
        let w = FreeWall::default();
        let below = w.split(39.0 / 60e3, RHO, AREA, &mut WallState::default());
        assert_eq!(below.lift, 0.0);
        assert!((below.thrust_factor - 0.903).abs() < 1e-3); // rom.py: 0.903
        let mut st = WallState::default();
        let above = w.split(60.0 / 60e3, RHO, AREA, &mut st);
        assert!((above.lift - 0.4126).abs() < 2e-3); // rom.py: 0.4126
        assert!((above.thrust_factor - 0.500).abs() < 2e-3); // rom.py: 0.500
        st.latch();
        assert_eq!(st.lift, 0.0);
    }

    #[test]
    fn centre_band_lies_where_the_prototype_puts_it() {
        let w = FreeWall::default();
        // rom.py: lift-off at 40.00 L/min (the calibration), lift >= 0.5 from 66.67 L/min on.
        let (lo, hi) = w.centre_band_lpm(RHO, AREA, 1e-6, 20.0, 80.0).unwrap();
        assert!((lo - 40.0).abs() < 0.05 && hi == 80.0, "{lo} {hi}");
        let (lo, hi) = w.centre_band_lpm(RHO, AREA, 0.5, 20.0, 80.0).unwrap();
        assert!((lo - 66.67).abs() < 0.1 && hi == 80.0, "{lo} {hi}");
        assert_eq!(stiff().centre_band_lpm(RHO, AREA, 1e-6, 20.0, 80.0), None);
    }

    #[test]
    fn flap_is_quasi_static_against_the_actuator() {
        let f = FreeWall::default().natural_frequency(1150.0);
        assert!(f > 8.0 * 7.0, "{f}");
    }
}
