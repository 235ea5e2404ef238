//! Honest error bars for a rig's gait: the scene run K ways that should not matter (finer time
//! steps, more solver iterations, the whole rig turned about the vertical, a start perturbed
//! far below what a scene file can say), each gait number reported as median [min, max] over
//! the members, and whether every member found the same regime.
//!
//! The members, in order (`--spread K` takes the first K; the first is always the scene as
//! written):
//!
//! | # | member |
//! | --- | --- |
//! | 0 | nominal |
//! | 1 | dt / 2 |
//! | 2 | 2 × solver iterations (substeps) |
//! | 3 | turned 90° |
//! | 4 | turned 45° |
//! | 5 | 2 × PGS iterations |
//! | 6 | turned 180° |
//! | 7 | first leg started 10⁻⁹ rad further |
//! | 8 | turned 270° |
//! | 9 | turned 30° |
//! | 10 | dt / 2 and turned 135° |
//! | 11 | turned 60° |

use glam::DQuat;
use rayon::prelude::*;

use super::RigReport;
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Largest K of `--spread K`.
pub const MAX_MEMBERS: usize = 12;

/// One way of running the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Variant {
    /// The scene as written.
    Nominal,
    /// The time step divided by this.
    FinerDt(f64),
    /// Substeps multiplied by this.
    MoreSubsteps(usize),
    /// PGS iterations multiplied by this.
    MorePgs(usize),
    /// The whole scene turned about the vertical (degrees, counter-clockwise from above).
    Turned(f64),
    /// The first actuator's initial angle increased by this (rad).
    Nudged(f64),
    /// dt / 2 and turned (degrees).
    FinerAndTurned(f64),
}

/// The members in order.
pub const VARIANTS: [Variant; MAX_MEMBERS] = [
    Variant::Nominal,
    Variant::FinerDt(2.0),
    Variant::MoreSubsteps(2),
    Variant::Turned(90.0),
    Variant::Turned(45.0),
    Variant::MorePgs(2),
    Variant::Turned(180.0),
    Variant::Nudged(1e-9),
    Variant::Turned(270.0),
    Variant::Turned(30.0),
    Variant::FinerAndTurned(135.0),
    Variant::Turned(60.0),
];

impl Variant {
    /// A short label ("dt/2", "turned 45°").
    pub fn label(self) -> String {
        match self {
            Variant::Nominal => "nominal".into(),
            Variant::FinerDt(k) => format!("dt/{k}"),
            Variant::MoreSubsteps(k) => format!("substeps ×{k}"),
            Variant::MorePgs(k) => format!("PGS iterations ×{k}"),
            Variant::Turned(d) => format!("turned {d}°"),
            Variant::Nudged(e) => format!("first leg +{e:e} rad"),
            Variant::FinerAndTurned(d) => format!("dt/2, turned {d}°"),
        }
    }

    /// `scene` changed by this variant.
    pub fn apply(self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        match self {
            Variant::Nominal => {}
            Variant::FinerDt(k) => s.sim.dt /= k,
            Variant::MoreSubsteps(k) => s.sim.solver_iterations *= k,
            Variant::MorePgs(k) => s.sim.pgs_iterations *= k,
            Variant::Turned(deg) => turn(&mut s, deg),
            Variant::Nudged(e) => {
                if let Some(a) = s.actuators.first_mut() {
                    a.initial_angle += e;
                }
            }
            Variant::FinerAndTurned(deg) => {
                s.sim.dt /= 2.0;
                turn(&mut s, deg);
            }
        }
        s
    }
}

/// Turns every actuator and solid of `scene` about the vertical axis through the origin by
/// `deg` degrees (counter-clockwise seen from above, +Y up). The ground is an infinite plane
/// and gravity vertical, so only the heading changes; a solid's `forward` is in its own frame
/// and turns with it.
pub fn turn(scene: &mut Scene, deg: f64) {
    let r = DQuat::from_rotation_y(deg.to_radians());
    for a in &mut scene.actuators {
        a.base = r * a.base;
        a.axis = r * a.axis;
        a.normal = r * a.normal;
    }
    for b in &mut scene.solids {
        b.position = r * b.position;
        b.rotation = r * b.rotation;
    }
}

/// Median, least and greatest of `xs` (the median of an even count is the mean of the middle
/// two); `None` when `xs` is empty or holds a NaN.
pub fn interval(xs: &[f64]) -> Option<[f64; 3]> {
    if xs.is_empty() || xs.iter().any(|x| x.is_nan()) {
        return None;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    Some([crate::gait::median(&v), v[0], v[v.len() - 1]])
}

/// One solid's numbers over the members: median, min, max.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SolidSpread {
    /// Name.
    pub name: String,
    /// Speed along its forward axis (mm/s).
    pub mean_speed_mm_s: Option<[f64; 3]>,
    /// Heading drift (degrees).
    pub heading_drift_deg: Option<[f64; 3]>,
    /// Cost of transport.
    pub cost_of_transport: Option<[f64; 3]>,
    /// Each member's regime, in member order (`None` for a solid without legs).
    pub regimes: Vec<Option<String>>,
    /// Whether every member found the same regime.
    pub regime_agrees: bool,
}

/// One leg's numbers over the members: median, min, max.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LegSpread {
    /// Name.
    pub name: String,
    /// Duty factor.
    pub duty_factor: Option<[f64; 3]>,
    /// Stride frequency (Hz).
    pub stride_frequency_hz: Option<[f64; 3]>,
}

/// `summary.json`'s `rig.spread`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    /// The members, in order: what each changed.
    pub members: Vec<String>,
    /// Each member's regime of the whole run, and whether they agree.
    pub regimes: Vec<String>,
    /// Whether every member found the same run regime.
    pub regime_agrees: bool,
    /// Per solid.
    pub solids: Vec<SolidSpread>,
    /// Per actuator.
    pub actuators: Vec<LegSpread>,
}

/// The spread of `reports` (one per member, member order) over `labels`.
pub fn spread(labels: Vec<String>, reports: &[RigReport]) -> Spread {
    let of = |f: &dyn Fn(&RigReport) -> Option<f64>| -> Option<[f64; 3]> {
        let xs: Option<Vec<f64>> = reports.iter().map(f).collect();
        xs.and_then(|xs| interval(&xs))
    };
    let regimes: Vec<String> = reports
        .iter()
        .map(|r| r.regime.name().to_string())
        .collect();
    let first = &reports[0];
    let solids = first
        .solids
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let regimes: Vec<Option<String>> = reports
                .iter()
                .map(|r| r.solids[i].regime.map(|g| g.name().to_string()))
                .collect();
            SolidSpread {
                name: b.name.clone(),
                mean_speed_mm_s: of(&|r| r.solids[i].mean_speed_mm_s),
                heading_drift_deg: of(&|r| r.solids[i].heading_drift_deg),
                cost_of_transport: of(&|r| r.solids[i].cost_of_transport),
                regime_agrees: regimes.iter().all(|g| *g == regimes[0]),
                regimes,
            }
        })
        .collect();
    let actuators = first
        .actuators
        .iter()
        .enumerate()
        .map(|(i, a)| LegSpread {
            name: a.name.clone(),
            duty_factor: of(&|r| Some(r.actuators[i].leg.gait.duty_factor)),
            stride_frequency_hz: of(&|r| r.actuators[i].leg.gait.stride_frequency_hz),
        })
        .collect();
    Spread {
        members: labels,
        regime_agrees: regimes.iter().all(|g| *g == regimes[0]),
        regimes,
        solids,
        actuators,
    }
}

/// The members of a spread other than the nominal run: their labels and rig reports.
#[derive(Clone, Debug)]
pub struct Members {
    /// Every member's label, the nominal's first.
    pub labels: Vec<String>,
    /// The reports of members 1.. (the nominal's comes from the run itself).
    pub others: Vec<RigReport>,
}

impl Members {
    /// The spread over the nominal run's report and the others'.
    pub fn with_nominal(&self, nominal: &RigReport) -> Spread {
        let mut all = Vec::with_capacity(self.others.len() + 1);
        all.push(nominal.clone());
        all.extend(self.others.iter().cloned());
        spread(self.labels.clone(), &all)
    }
}

/// Runs members 1..`k` of `scene` in parallel (physics only; member 0 is the scene itself,
/// which the caller runs). `k` must be 2..=[`MAX_MEMBERS`] and the scene a rig ([`check`]).
pub fn run_others(scene: &Scene, k: usize) -> Result<Members> {
    check(scene, k)?;
    let members = &VARIANTS[..k];
    let others: Vec<Result<RigReport>> = members[1..]
        .par_iter()
        .map(|v| {
            let r = crate::run::simulate(&v.apply(scene), false, &mut |_, _| {})?;
            Ok(r.rig.expect("a rig's run reports its gait"))
        })
        .collect();
    Ok(Members {
        labels: members.iter().map(|v| v.label()).collect(),
        others: others.into_iter().collect::<Result<Vec<_>>>()?,
    })
}

/// Whether `--spread k` can run on `scene`: 2 ≤ k ≤ [`MAX_MEMBERS`], and a rig.
pub fn check(scene: &Scene, k: usize) -> Result<()> {
    if !(2..=MAX_MEMBERS).contains(&k) {
        return Err(Error::BadArgument {
            arg: "--spread",
            message: format!(
                "must be between 2 and {MAX_MEMBERS} (got {k}): the members are the scene and the variants of the README's \"Error bars\""
            ),
        });
    }
    if !scene.is_rig() {
        return Err(Error::BadArgument {
            arg: "--spread",
            message:
                "the scene is not a rig (no ground, bodies or objects): it has no gait to bound"
                    .into(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn intervals_are_median_min_max() {
        assert_eq!(interval(&[3.0, 1.0, 2.0]), Some([2.0, 1.0, 3.0]));
        assert_eq!(interval(&[4.0, 1.0, 2.0, 3.0]), Some([2.5, 1.0, 4.0]));
        assert_eq!(interval(&[]), None);
        assert_eq!(interval(&[1.0, f64::NAN]), None);
    }

    #[test]
    fn turning_keeps_the_geometry_and_turns_the_heading() {
        let src = r#"
[ground]
[[body]]
name = "b"
size_mm = [100.0, 20.0, 40.0]
mass_g = 100.0
position_mm = [10.0, 10.0, 0.0]
[[actuator]]
preset = "A"
flow_lpm = 60.0
body = "b"
base_mm = [20.0, 10.0, 20.0]
axis = [0.0, 0.0, 1.0]
bend_normal = [0.0, 1.0, 0.0]
"#;
        let s = Scene::parse(
            std::path::Path::new("t.toml"),
            src,
            &crate::scene::Overrides::default(),
        )
        .unwrap();
        let t = Variant::Turned(90.0).apply(&s);
        // +X turns to −Z, +Z to +X (counter-clockwise from above).
        let (a, b) = (&t.actuators[0], &t.solids[0]);
        assert!((a.axis - DVec3::X).length() < 1e-12, "{:?}", a.axis);
        assert!((b.position - DVec3::new(0.0, 0.01, -0.01)).length() < 1e-12);
        assert!(((b.rotation * b.forward) - DVec3::NEG_Z).length() < 1e-12);
        // The leg's base keeps its place on the body.
        let rel = |s: &Scene| {
            s.solids[0].rotation.inverse() * (s.actuators[0].base - s.solids[0].position)
        };
        assert!((rel(&s) - rel(&t)).length() < 1e-12);
        assert_eq!(Variant::FinerDt(2.0).apply(&s).sim.dt, s.sim.dt / 2.0);
        assert_eq!(
            Variant::Nudged(1e-9).apply(&s).actuators[0].initial_angle,
            s.actuators[0].initial_angle + 1e-9
        );
    }
}
