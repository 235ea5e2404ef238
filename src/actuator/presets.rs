//! Table II of the paper: the four measured prototypes, Models A–D.

use super::{ActuatorParams, Hysteresis, lpm_to_m3s};

/// One of the paper's four prototypes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// Model A, l = 80 mm.
    A,
    /// Model B, l = 100 mm.
    B,
    /// Model C, l = 120 mm.
    C,
    /// Model D, l = 140 mm.
    D,
}

/// Preset names as written in scene files.
pub const PRESET_NAMES: [&str; 4] = ["A", "B", "C", "D"];

/// The two flows (L/min) at which Table II gives Ψ, per model A–D.
pub const TABLE_II_FLOWS_LPM: [[f64; 2]; 4] =
    [[30.0, 60.0], [20.0, 60.0], [20.0, 60.0], [30.0, 60.0]];

impl Preset {
    /// All four, A to D.
    pub const ALL: [Preset; 4] = [Preset::A, Preset::B, Preset::C, Preset::D];

    /// Parses "A".."D" (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        match name.to_ascii_uppercase().as_str() {
            "A" => Some(Self::A),
            "B" => Some(Self::B),
            "C" => Some(Self::C),
            "D" => Some(Self::D),
            _ => None,
        }
    }

    /// "A".."D".
    pub fn name(self) -> &'static str {
        PRESET_NAMES[self as usize]
    }

    /// The two Table II flows (L/min) at which Ψ was measured.
    pub fn table_flows_lpm(self) -> [f64; 2] {
        TABLE_II_FLOWS_LPM[self as usize]
    }

    /// The Table II parameters in SI units, Ψ extrapolated outside the measured flows by the
    /// release law fitted to Table II ([`super::PsiLaw`]).
    pub fn params(self) -> ActuatorParams {
        let mut p = self.measured_params();
        p.hysteresis =
            p.hysteresis
                .with_law(super::AIR_DENSITY, p.length, p.channel_area, p.stiffness);
        p
    }

    /// The Table II parameters in SI units as measured: Ψ's two points extrapolated linearly
    /// (the law is fitted to these).
    pub fn measured_params(self) -> ActuatorParams {
        // (l mm, I kg·m², k N·m/rad, c N·m·s/rad, [(Q L/min, Ψ deg); 2]); A = 2.80e-5 m² for all.
        let (l_mm, inertia, stiffness, damping, psi) = match self {
            Self::A => (80.0, 2.58e-5, 0.0391, 2.22e-4, [(30.0, 6.0), (60.0, 10.0)]),
            Self::B => (
                100.0,
                4.03e-5,
                0.0206,
                1.96e-4,
                [(20.0, 10.0), (60.0, 19.0)],
            ),
            Self::C => (
                120.0,
                5.80e-5,
                0.0173,
                1.92e-4,
                [(20.0, 10.0), (60.0, 24.0)],
            ),
            Self::D => (
                140.0,
                7.90e-5,
                0.0163,
                2.57e-4,
                [(30.0, 21.0), (60.0, 35.0)],
            ),
        };
        let points = psi
            .iter()
            .map(|&(q, deg)| (lpm_to_m3s(q), f64::to_radians(deg)))
            .collect();
        ActuatorParams {
            length: l_mm * 1e-3,
            inertia,
            stiffness,
            damping,
            channel_area: 2.80e-5,
            hysteresis: Hysteresis::new(points).expect("Table II's hysteresis table is valid"),
            free_wall: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_the_table_flows_are_those_of_the_psi_points() {
        for (p, name) in Preset::ALL.into_iter().zip(["A", "B", "C", "D"]) {
            assert_eq!(p.name(), name);
            assert_eq!(Preset::from_name(&name.to_ascii_lowercase()), Some(p));
            // The flows typed for the sweep's measured points and those of the Ψ table.
            let psi_flows: Vec<f64> = p
                .params()
                .hysteresis
                .points()
                .iter()
                .map(|&(q, _)| (super::super::m3s_to_lpm(q) * 1e9).round() / 1e9)
                .collect();
            assert_eq!(p.table_flows_lpm().to_vec(), psi_flows, "Model {name}");
        }
        assert_eq!(Preset::from_name("E"), None);
    }
}
