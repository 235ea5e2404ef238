//! The actuator as a continuum: an Euler–Bernoulli beam of bending stiffness EI and mass per
//! length μ, clamped at its base, for the chain to discretise (`model = "beam"`,
//! [`super::ChainCalibration::beam`]). Two ways to its numbers:
//!
//! - **From Table II** ([`BeamProps::from_table`]). The paper measured k "by the amount of
//!   deflection when deflected by its own weight": a horizontal cantilever under its weight μg
//!   per length sags at the tip by δ = μgl⁴/(8EI), and the rod reads that as a chord angle
//!   θ = δ/l under the weight's moment μgl²/2, so k = (μgl²/2)/θ = 4EI/l: **EI = k·l/4**. I is
//!   "calculated from the mass and length, assuming a cuboid", I = m·l²/3: **μ = 3I/l³**.
//! - **From the material and section** ([`BeamProps::from_material`]). E from Table I (1 MPa),
//!   the section a `thickness × width` box with a shell of `shell` around two channels of area A
//!   each, either side of a central wall, and the print's density.
//!
//! The first mode of the Table II beam, 1.8751²·√(EI/(μl⁴)) = 1.015·√(k/I), is within 1.5% of
//! the rod's: the two measurements agree on the frequency. A tip load bends it to a chord angle
//! of F·l²/(3EI) = (4/3)·F·l/k, a third more than the rod, because k was measured under a
//! distributed load.

/// βₙl of a clamped-free Euler–Bernoulli beam's first three modes: ωₙ = (βₙl)²·√(EI/(μl⁴)).
pub const CLAMPED_FREE_BETA_L: [f64; 3] = [
    1.875_104_068_711_961,
    4.694_091_132_974_174,
    7.854_757_438_237_613,
];

/// Where a beam's EI and μ come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BeamSource {
    /// From Table II's k and I (EI = k·l/4, μ = 3I/l³).
    Table,
    /// From the material's E and density and the section's geometry.
    Material,
}

impl BeamSource {
    /// "table" or "material", as in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Table => "table",
            Self::Material => "material",
        }
    }
}

/// A beam's bending stiffness and mass per length (SI).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BeamProps {
    /// Bending stiffness EI (N·m²).
    pub ei: f64,
    /// Mass per length μ (kg/m).
    pub mu: f64,
    /// Where they come from.
    pub source: BeamSource,
}

/// The section of [`BeamProps::from_material`] (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Outer size in the bending direction (m).
    pub thickness: f64,
    /// Outer size along the bending normal (m).
    pub width: f64,
    /// Shell around the channels, on the outer faces (m).
    pub shell: f64,
    /// Each channel's area A (m²).
    pub channel_area: f64,
}

impl Section {
    /// The channels' height in the bending direction (m): A over the width inside the shell.
    pub fn channel_height(&self) -> f64 {
        self.channel_area / (self.width - 2.0 * self.shell)
    }

    /// The central wall between the two channels (m): what the shell and channels leave.
    pub fn central_wall(&self) -> f64 {
        self.thickness - 2.0 * self.shell - 2.0 * self.channel_height()
    }

    /// Second moment of area about the bending axis (m⁴): the outer box less the two channels,
    /// each a rectangle whose centre sits half the central wall plus half its height off the
    /// axis (parallel axis theorem).
    pub fn second_moment(&self) -> f64 {
        let (b, h) = (self.width - 2.0 * self.shell, self.channel_height());
        let d = 0.5 * self.central_wall() + 0.5 * h;
        self.width * self.thickness.powi(3) / 12.0 - 2.0 * (b * h.powi(3) / 12.0 + b * h * d * d)
    }

    /// Material area (m²).
    pub fn area(&self) -> f64 {
        self.thickness * self.width - 2.0 * self.channel_area
    }
}

impl BeamProps {
    /// From the rod's Table II numbers: EI = k·l/4, μ = 3I/l³ (module docs).
    pub fn from_table(p: &super::ActuatorParams) -> Self {
        Self {
            ei: p.stiffness * p.length / 4.0,
            mu: 3.0 * p.inertia / p.length.powi(3),
            source: BeamSource::Table,
        }
    }

    /// From Young's modulus `e` (Pa), the print's `density` (kg/m³) and `section`; an `Err`
    /// says which dimension does not fit (the channels must leave a central wall).
    pub fn from_material(e: f64, density: f64, section: &Section) -> Result<Self, String> {
        if section.width <= 2.0 * section.shell {
            return Err("the shell leaves no width for the channels".into());
        }
        if section.central_wall() <= 0.0 {
            return Err(format!(
                "two channels of {:.1} mm² in a {:.1} × {:.1} mm section with a {:.2} mm shell leave no central wall",
                section.channel_area * 1e6,
                section.thickness * 1e3,
                section.width * 1e3,
                section.shell * 1e3
            ));
        }
        Ok(Self {
            ei: e * section.second_moment(),
            mu: density * section.area(),
            source: BeamSource::Material,
        })
    }

    /// The Euler–Bernoulli natural frequency of mode `n` (0, 1, 2) of a clamped-free beam of
    /// length `l` (Hz).
    pub fn natural_frequency(&self, l: f64, n: usize) -> f64 {
        CLAMPED_FREE_BETA_L[n].powi(2) * (self.ei / (self.mu * l.powi(4))).sqrt()
            / std::f64::consts::TAU
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::Preset;

    #[test]
    fn the_table_beam_has_the_rods_frequency_and_bends_a_third_more_under_a_tip_load() {
        for p in Preset::ALL {
            let r = p.params();
            let b = BeamProps::from_table(&r);
            // 1.8751²/√12 = 1.01499…
            let ratio = b.natural_frequency(r.length, 0) / r.natural_frequency();
            assert!(
                (ratio - 1.8751_f64.powi(2) / 12f64.sqrt()).abs() < 1e-4,
                "{ratio}"
            );
            // The self-weight sag the paper measured k by: δ/l under μgl²/2 is k's reading.
            let g = 9.81;
            let sag = b.mu * g * r.length.powi(4) / (8.0 * b.ei);
            let k = (b.mu * g * r.length.powi(2) / 2.0) / (sag / r.length);
            assert!((k / r.stiffness - 1.0).abs() < 1e-12);
            // The cuboid: I = (μl)·l²/3.
            assert!((b.mu * r.length.powi(3) / 3.0 / r.inertia - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_material_section_is_the_box_less_its_channels() {
        let s = Section {
            thickness: 12e-3,
            width: 10e-3,
            shell: 1e-3,
            channel_area: 28e-6,
        };
        // Channels 8 × 3.5 mm, central wall 3 mm, centres 3.25 mm off the axis.
        assert!((s.channel_height() - 3.5e-3).abs() < 1e-12);
        assert!((s.central_wall() - 3e-3).abs() < 1e-12);
        let expect = 10.0 * 12f64.powi(3) / 12.0
            - 2.0 * (8.0 * 3.5f64.powi(3) / 12.0 + 28.0 * 3.25f64.powi(2));
        assert!(
            (s.second_moment() * 1e12 - expect).abs() < 1e-6,
            "{}",
            s.second_moment() * 1e12
        );
        let b = BeamProps::from_material(1e6, 1150.0, &s).unwrap();
        assert!((b.mu - 1150.0 * 64e-6).abs() < 1e-12);
        let tight = Section {
            thickness: 8e-3,
            ..s
        };
        assert!(
            BeamProps::from_material(1e6, 1150.0, &tight)
                .unwrap_err()
                .contains("central wall")
        );
    }
}
