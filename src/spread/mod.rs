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

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::rig::RigReport;
use crate::rig::intervals::Members;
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
    /// Every flow (each actuator's own and every supply's schedule) multiplied by this: a
    /// margin, not in [`VARIANTS`] (it should change the speed, not the regime).
    FlowScaled(f64),
    /// The ground's friction multiplied by this: a margin, not in [`VARIANTS`].
    GroundFrictionScaled(f64),
    /// Every actuator's stiffness k multiplied by this (Table II's uncertainty, [`UNCERTAINTY`]).
    StiffnessScaled(f64),
    /// Every actuator's damping c multiplied by this ([`UNCERTAINTY`]).
    DampingScaled(f64),
    /// Every actuator's Ψ moved by this many σ of its reading ([`UNCERTAINTY`]): ±2° where
    /// measured, the law's held-out error added in quadrature where extrapolated.
    PsiShifted(f64),
}

/// The members of `run --uncertainty`: what Table II cannot pin down, one at a time. k ±5% (a
/// deflection under the actuator's own weight), c ±10% (an amplitude decay), Ψ ± its reading
/// ([`crate::actuator::PSI_READING_DEG`], with the release law's error where extrapolated).
pub const UNCERTAINTY: [Variant; 7] = [
    Variant::Nominal,
    Variant::StiffnessScaled(1.05),
    Variant::StiffnessScaled(0.95),
    Variant::DampingScaled(1.1),
    Variant::DampingScaled(0.9),
    Variant::PsiShifted(1.0),
    Variant::PsiShifted(-1.0),
];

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
            Variant::FlowScaled(f) => format!("flow ×{f}"),
            Variant::GroundFrictionScaled(f) => format!("ground friction ×{f}"),
            Variant::StiffnessScaled(f) => format!("k {}", percent(f)),
            Variant::DampingScaled(f) => format!("c {}", percent(f)),
            Variant::PsiShifted(s) if s > 0.0 => "Ψ +σ".into(),
            Variant::PsiShifted(_) => "Ψ −σ".into(),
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
            Variant::FlowScaled(f) => {
                for a in &mut s.actuators {
                    a.flow *= f;
                }
                for sup in &mut s.supplies {
                    for p in &mut sup.schedule {
                        p.1 *= f;
                    }
                }
            }
            Variant::GroundFrictionScaled(f) => {
                if let Some(g) = s.ground.as_mut() {
                    g.friction *= f;
                }
            }
            Variant::FinerAndTurned(deg) => {
                s.sim.dt /= 2.0;
                turn(&mut s, deg);
            }
            Variant::StiffnessScaled(f) => {
                for a in &mut s.actuators {
                    a.params.stiffness *= f;
                    a.params.hysteresis = a.params.hysteresis.clone().with_stiffness_scaled(f);
                }
            }
            Variant::DampingScaled(f) => {
                for a in &mut s.actuators {
                    a.params.damping *= f;
                }
            }
            Variant::PsiShifted(sigmas) => {
                for a in &mut s.actuators {
                    a.params.hysteresis = a.params.hysteresis.clone().shifted(sigmas);
                }
            }
        }
        s
    }
}

/// "+5%" or "−5%" (a true minus sign) for a factor of 1.05 or 0.95.
fn percent(f: f64) -> String {
    let p = (f - 1.0) * 100.0;
    format!("{}{:.0}%", if p < 0.0 { '−' } else { '+' }, p.abs())
}

/// Turns every actuator and solid of `scene` about the vertical axis through the origin by
/// `deg` degrees (counter-clockwise seen from above, +Y up). The ground is an infinite plane
/// and gravity vertical, so only the heading changes; a solid's `forward` is in its own frame
/// and turns with it.
pub fn turn(scene: &mut Scene, deg: f64) {
    let r = DQuat::from_rotation_y(deg.to_radians());
    crate::scene::rotate_contents(
        &mut scene.actuators,
        &mut scene.solids,
        &mut scene.terrain,
        r,
        DVec3::ZERO,
    );
    if let Some(g) = scene.ground.as_mut() {
        g.uphill = r * g.uphill;
    }
}

/// Which members bound a run's (or a sweep cell's) gait numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bounds {
    /// `--spread K`: the first K of [`VARIANTS`] (the numerics).
    Spread(usize),
    /// `--uncertainty`: [`UNCERTAINTY`] (Table II's own uncertainty).
    Uncertainty,
}

impl Bounds {
    /// Whether these members can run on `scene` (a rig; K in range).
    pub fn check(self, scene: &Scene) -> Result<()> {
        match self {
            Bounds::Spread(k) => check(scene, k),
            Bounds::Uncertainty => check_rig(scene, "--uncertainty"),
        }
    }

    /// The members of `scene` other than the nominal, run in parallel (physics only).
    pub fn others(self, scene: &Scene) -> Result<Members> {
        match self {
            Bounds::Spread(k) => run_others(scene, k),
            Bounds::Uncertainty => run_uncertainty(scene),
        }
    }

    /// The flag that asks for them: `--spread K` or `--uncertainty`.
    pub fn flag(self) -> String {
        match self {
            Bounds::Spread(k) => format!("--spread {k}"),
            Bounds::Uncertainty => "--uncertainty".into(),
        }
    }
}

/// `jetflex run` with `--spread k` or `--uncertainty` (`None`: a plain run): the members other
/// than the nominal run in parallel once the output path is known to be replaceable, then the
/// nominal run renders and writes its files with every gait number's interval
/// ([`crate::run::run_to_dir`]).
pub fn run_to_dir(
    scene: &Scene,
    opts: &crate::run::RunOptions,
    bounds: Option<Bounds>,
    progress: &mut dyn FnMut(crate::run::Progress),
) -> Result<crate::run::RunResult> {
    match bounds {
        None => crate::run::run_to_dir(scene, opts, progress),
        Some(b) => {
            b.check(scene)?;
            crate::run::run_to_dir_with(scene, opts, Some(&|| b.others(scene)), progress)
        }
    }
}

/// The [`UNCERTAINTY`] members of `scene` other than the nominal, run in parallel (physics
/// only); the scene must be a rig.
pub fn run_uncertainty(scene: &Scene) -> Result<Members> {
    check_rig(scene, "--uncertainty")?;
    Ok(Members {
        labels: UNCERTAINTY.iter().map(|v| v.label()).collect(),
        others: run_variants(scene, &UNCERTAINTY[1..])?,
    })
}

/// Every member 0..`k` of `scene` run in parallel (physics only): their labels and rig reports,
/// in member order. `k` must be 1..=[`MAX_MEMBERS`] and the scene a rig.
pub fn run_members(scene: &Scene, k: usize) -> Result<(Vec<String>, Vec<RigReport>)> {
    let members = &VARIANTS[..k.clamp(1, MAX_MEMBERS)];
    Ok((
        members.iter().map(|v| v.label()).collect(),
        run_variants(scene, members)?,
    ))
}

/// The margins of a design (`design gait --margins`): flow ±10% and ground friction ±20%.
pub const MARGINS: [Variant; 4] = [
    Variant::FlowScaled(0.9),
    Variant::FlowScaled(1.1),
    Variant::GroundFrictionScaled(0.8),
    Variant::GroundFrictionScaled(1.2),
];

/// `variants` of `scene` run in parallel (physics only): their rig reports, in order.
pub fn run_variants(scene: &Scene, variants: &[Variant]) -> Result<Vec<RigReport>> {
    let reports: Vec<Result<RigReport>> = variants
        .par_iter()
        .map(|v| {
            let member = v.apply(scene);
            // A turned member is checked as the scene was: nothing may start overlapping.
            if matches!(v, Variant::Turned(_) | Variant::FinerAndTurned(_)) {
                crate::scene::recheck_start(&member)?;
            }
            let r = crate::run::simulate(&member, false, &mut |_, _| {})?;
            r.rig.ok_or_else(|| Error::BadArgument {
                arg: "--spread",
                message:
                    "the scene is not a rig (no ground, bodies or objects): it has no gait to bound"
                        .into(),
            })
        })
        .collect();
    reports.into_iter().collect()
}

/// Runs members 1..`k` of `scene` in parallel (physics only; member 0 is the scene itself,
/// which the caller runs). `k` must be 2..=[`MAX_MEMBERS`] and the scene a rig ([`check`]).
pub fn run_others(scene: &Scene, k: usize) -> Result<Members> {
    check(scene, k)?;
    let members = &VARIANTS[..k];
    Ok(Members {
        labels: members.iter().map(|v| v.label()).collect(),
        others: run_variants(scene, &members[1..])?,
    })
}

/// Whether `--spread k` can run on `scene`: 2 ≤ k ≤ [`MAX_MEMBERS`], and a rig.
pub fn check(scene: &Scene, k: usize) -> Result<()> {
    if !(2..=MAX_MEMBERS).contains(&k) {
        return Err(Error::BadArgument {
            arg: "--spread",
            message: format!(
                "must be between 2 and {MAX_MEMBERS} (got {k}): the members are the scene and the variants of the manual's \"Error bars\" (docs/src/spread.md)"
            ),
        });
    }
    check_rig(scene, "--spread")
}

/// Whether `scene` is a rig, which `arg` needs.
fn check_rig(scene: &Scene, arg: &'static str) -> Result<()> {
    if !scene.is_rig() {
        return Err(Error::BadArgument {
            arg,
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
