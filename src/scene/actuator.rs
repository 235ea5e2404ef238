//! An `[[actuator]]` table: a Table II preset or explicit rod parameters, its chain, mount,
//! flow and stall band, validated into an [`ActuatorSpec`].

use glam::DVec3;

use super::file::{ActuatorFile, BeamFile, FreeWallFile};
use super::solid::SolidSpec;
use super::supply::Feed;
use super::validate::{
    ActuatorSpec, Checker, DEFAULT_SEGMENTS, MAX_SEGMENTS, SimParams, check_name,
};
use crate::actuator::{
    ActuatorParams, BeamProps, FreeWall, Hysteresis, Model, PRESET_NAMES, Preset, PsiExtrapolation,
    Section, lpm_to_m3s,
};
use crate::error::Result;

pub(super) fn validate_actuator(
    c: &Checker,
    i: usize,
    a: &ActuatorFile,
    sim: &SimParams,
    feed: Option<(f64, Feed)>,
    mount: Option<(usize, SolidSpec)>,
) -> Result<ActuatorSpec> {
    let f = |name: &str| format!("actuator[{i}].{name}");
    let preset = match &a.preset {
        Some(p) => Some(Preset::from_name(p).ok_or_else(|| {
            c.err(
                &f("preset"),
                format!(
                    "unknown preset `{p}`: use one of {} (Table II)",
                    PRESET_NAMES.join(", ")
                ),
            )
        })?),
        None => None,
    };
    let base = preset.map(Preset::params);
    // A field comes from the file, else the preset; without a preset every physical field is required.
    let pick = |name: &str, v: Option<f64>, from: Option<f64>| -> Result<f64> {
        v.or(from).ok_or_else(|| {
            c.err(
                &f(name),
                format!("is missing: set `{name}` or a `preset` (\"A\"..\"D\") that provides it"),
            )
        })
    };
    let length_mm = pick(
        "length_mm",
        a.length_mm,
        base.as_ref().map(|p| p.length * 1e3),
    )?;
    let length = c.range(
        &f("length_mm"),
        length_mm,
        0.0,
        true,
        2000.0,
        "give the actuator length in millimetres",
    )? * 1e-3;
    let inertia = c.positive(
        &f("inertia"),
        pick("inertia", a.inertia, base.as_ref().map(|p| p.inertia))?,
        "the moment of inertia about the base, kg·m²",
    )?;
    let stiffness = c.positive(
        &f("stiffness"),
        pick("stiffness", a.stiffness, base.as_ref().map(|p| p.stiffness))?,
        "a stiffness ≤ 0 gives no restoring spring (N·m/rad)",
    )?;
    let damping = pick("damping", a.damping, base.as_ref().map(|p| p.damping))?;
    let damping = c.positive(
        &f("damping"),
        damping,
        "the damper c in N·m·s/rad (Table II: about 2e-4)",
    )?;
    let channel_area = c.positive(
        &f("channel_area"),
        pick(
            "channel_area",
            a.channel_area,
            base.as_ref().map(|p| p.channel_area),
        )?,
        "the flow-path cross-section in m² (Table II: 2.8e-5)",
    )?;
    let hysteresis = match (&a.hysteresis, &base) {
        (Some(points), _) => {
            let pts = points
                .iter()
                .map(|&[q, deg]| (lpm_to_m3s(q), deg.to_radians()))
                .collect();
            Hysteresis::new(pts).map_err(|m| {
                c.err(
                    &f("hysteresis"),
                    format!("{m} (points are [flow_lpm, psi_deg])"),
                )
            })?
        }
        (None, Some(p)) => p.hysteresis.clone(),
        (None, None) => {
            return Err(c.err(
                &f("hysteresis"),
                "is missing: set `hysteresis = [[flow_lpm, psi_deg], …]` or a `preset`",
            ));
        }
    };
    let hysteresis = match a.hysteresis_extrapolation.as_deref() {
        None | Some("law") => hysteresis.with_law(sim.air_density, length, channel_area, stiffness),
        Some("linear") => hysteresis.with_extrapolation(PsiExtrapolation::Linear),
        Some(other) => {
            return Err(c.err(
                &f("hysteresis_extrapolation"),
                format!("unknown rule `{other}`: use \"law\" (Table II's release law, the default) or \"linear\" (the end segment's straight line)"),
            ));
        }
    };
    // The damping compensation in physics (Rapier's implicit springs add κ·dt of numerical
    // damping, which the joint damping subtracts) needs c/k > dt.
    if damping / stiffness <= sim.dt {
        return Err(c.err(
            "sim.dt",
            format!(
                "must be below c/k = {:.3e} s of actuator {i} (got {} s): use a smaller step",
                damping / stiffness,
                sim.dt
            ),
        ));
    }
    let flow_lpm = match (feed, a.flow_lpm) {
        (Some(_), Some(_)) => {
            return Err(c.err(&f("flow_lpm"), "is set, but a [[supply]] feeds this actuator: remove flow_lpm (the manifold sets the flow)"));
        }
        (Some((q, _)), None) => q,
        (None, Some(q)) => q,
        (None, None) => {
            return Err(c.err(&f("flow_lpm"), "is missing: give the air flow in L/min (the paper uses 20–80), or feed it from a [[supply]]"));
        }
    };
    if !(flow_lpm.is_finite() && (0.0..=1000.0).contains(&flow_lpm)) {
        return Err(c.err(
            &f("flow_lpm"),
            format!("must be between 0 and 1000 L/min (got {flow_lpm})"),
        ));
    }
    let n = a.segments.unwrap_or(DEFAULT_SEGMENTS as i64);
    if n < 1 || n > MAX_SEGMENTS as i64 {
        return Err(c.err(&f("segments"), format!("must be between 1 and {MAX_SEGMENTS} (got {n}): an actuator needs at least one segment")));
    }
    let segments = n as usize;
    let theta0_deg = a.initial_angle_deg.unwrap_or(1f64.to_degrees());
    let initial_angle = c
        .range(
            &f("initial_angle_deg"),
            theta0_deg.abs(),
            0.0,
            false,
            80.0,
            "the initial chord angle in degrees (the paper uses 1 rad = 57.3°)",
        )?
        .copysign(theta0_deg)
        .to_radians();
    let base_pos = DVec3::from_array(a.base_mm.unwrap_or([0.0; 3]));
    c.coordinates(&f("base_mm"), base_pos.to_array())?;
    let axis = c.direction(&f("axis"), a.axis.unwrap_or([1.0, 0.0, 0.0]))?;
    let normal_raw = c.direction(&f("bend_normal"), a.bend_normal.unwrap_or([0.0, 1.0, 0.0]))?;
    let normal = normal_raw - axis * normal_raw.dot(axis);
    if normal.length() < 1e-3 {
        return Err(c.err(&f("bend_normal"), "is parallel to `axis`: it must be the normal of the bending plane, perpendicular to the actuator"));
    }
    let normal = normal.normalize();
    let thickness = c.range(
        &f("thickness_mm"),
        a.thickness_mm.unwrap_or(12.0),
        0.0,
        true,
        1000.0,
        "outer size in the bending direction, mm",
    )? * 1e-3;
    let width = c.range(
        &f("width_mm"),
        a.width_mm.unwrap_or(10.0),
        0.0,
        true,
        1000.0,
        "outer size along the bending normal, mm",
    )? * 1e-3;
    let stall_band = match a.stall_band_lpm {
        None => None,
        Some([lo, hi]) if lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi => {
            Some((lpm_to_m3s(lo), lpm_to_m3s(hi)))
        }
        Some(v) => {
            return Err(c.err(
                &f("stall_band_lpm"),
                format!("must be [lo, hi] in L/min with 0 ≤ lo < hi (got {v:?}); the paper observed [40, 50]"),
            ));
        }
    };
    let free_wall = match &a.free_wall {
        Some(w) if w.enabled != Some(false) => {
            Some(validate_free_wall(c, &f("free_wall"), w, channel_area)?)
        }
        _ => None,
    };
    let model = match a.model.as_deref() {
        None | Some("chain") => {
            if a.beam.is_some() {
                return Err(c.err(
                    &f("beam"),
                    "is set, but the actuator is a chain: add `model = \"beam\"` or remove [actuator.beam]",
                ));
            }
            Model::Chain
        }
        Some("beam") => {
            let rod = ActuatorParams {
                length,
                inertia,
                stiffness,
                damping,
                channel_area,
                hysteresis: hysteresis.clone(),
                free_wall: None,
            };
            let section = (thickness, width);
            Model::Beam(validate_beam(
                c,
                &f("beam"),
                a.beam.as_ref(),
                &rod,
                section,
            )?)
        }
        Some(other) => {
            return Err(c.err(
                &f("model"),
                format!("unknown model `{other}`: use \"chain\" (calibrated to the rod, the default) or \"beam\" (a discretised Euler–Bernoulli beam)"),
            ));
        }
    };
    let foot_ratchet = c.range(
        &f("foot_ratchet"),
        a.foot_ratchet.unwrap_or(1.0),
        0.0,
        true,
        1.0,
        "the forward/backward friction ratio of a directional foot (1 = isotropic)",
    )?;
    if foot_ratchet != 1.0 && mount.is_none() {
        return Err(c.err(
            &f("foot_ratchet"),
            "needs a mounted actuator: forward is its body's `forward`, so set `body` or remove foot_ratchet",
        ));
    }
    let name = a.name.clone().unwrap_or_else(|| format!("actuator{i}"));
    check_name(c, &f("name"), &name)?;
    // Mounted: the pose is given in the body's frame; store it in the world frame at t = 0.
    let (base_pos, axis, normal) = match &mount {
        None => (base_pos * 1e-3, axis, normal),
        Some((_, b)) => (
            b.position + b.rotation * (base_pos * 1e-3),
            b.rotation * axis,
            b.rotation * normal,
        ),
    };
    Ok(ActuatorSpec {
        name,
        preset,
        params: ActuatorParams {
            length,
            inertia,
            stiffness,
            damping,
            channel_area,
            hysteresis,
            free_wall,
        },
        flow: lpm_to_m3s(flow_lpm),
        feed: feed.map(|f| f.1),
        stall_band,
        segments,
        initial_angle,
        base: base_pos,
        axis,
        normal,
        thickness,
        width,
        mount: mount.map(|m| m.0),
        foot_ratchet,
        model,
    })
}

/// `[actuator.free_wall]` (field prefix `at`) into a [`FreeWall`] in SI units, every field
/// checked against the geometry it must fit.
fn validate_free_wall(
    c: &Checker,
    at: &str,
    w: &FreeWallFile,
    channel_area: f64,
) -> Result<FreeWall> {
    let d = FreeWall::default();
    let f = |name: &str| format!("{at}.{name}");
    // A length given in mm, checked, in metres; the default (in metres) when absent.
    let mm = |name: &str, v: Option<f64>, default: f64, lo_open: bool, hi: f64, why: &str| match v {
        Some(v) => c.range(&f(name), v, 0.0, lo_open, hi, why).map(|v| v / 1e3),
        None => Ok(default),
    };
    let youngs_modulus = match w.youngs_modulus_mpa {
        Some(v) => {
            c.range(
                &f("youngs_modulus_mpa"),
                v,
                0.0,
                true,
                1e5,
                "the print's Young's modulus in MPa (Table I: 1)",
            )? * 1e6
        }
        None => d.youngs_modulus,
    };
    let thickness = mm(
        "thickness_mm",
        w.thickness_mm,
        d.thickness,
        true,
        20.0,
        "the flap thickness in mm (default 1.0)",
    )?;
    let free_length = mm(
        "length_mm",
        w.length_mm,
        d.free_length,
        true,
        100.0,
        "the free tip's length in mm (Fig. 7: 9)",
    )?;
    let width = mm(
        "width_mm",
        w.width_mm,
        d.width,
        true,
        100.0,
        "the flap and channel width in mm (default 10)",
    )?;
    let slot = mm(
        "slot_mm",
        w.slot_mm,
        channel_area / width,
        true,
        50.0,
        "the open tip passage when latched, mm (default: the channel area over the width)",
    )?;
    let seat_gap = mm(
        "seat_gap_mm",
        w.seat_gap_mm,
        d.seat_gap,
        false,
        10.0,
        "the gap left at the latched seat in mm (default 0.125)",
    )?;
    let land = mm(
        "land_mm",
        w.land_mm,
        d.land,
        false,
        100.0,
        "the tip land in mm (default 1)",
    )?;
    if land >= free_length {
        return Err(c.err(
            &f("land_mm"),
            format!(
                "must be shorter than the free length ({} mm, got {} mm): the land is the tip's end of the flap",
                free_length * 1e3,
                land * 1e3
            ),
        ));
    }
    let preload = mm(
        "preload_mm",
        w.preload_mm,
        d.preload,
        false,
        100.0,
        "the seat preload in mm (default 2.3514, the flap lifting off at 40 L/min)",
    )?;
    let leak_ratio = c.range(
        &f("leak_ratio"),
        w.leak_ratio.unwrap_or(d.leak_ratio),
        0.0,
        false,
        10.0,
        "the leak's area as a fraction of the channel area (0 = sealed)",
    )?;
    let discharge_coefficient = c.range(
        &f("discharge_coefficient"),
        w.discharge_coefficient.unwrap_or(d.discharge_coefficient),
        0.0,
        true,
        1.0,
        "the tip passages' discharge coefficient (a sharp slot: 0.62)",
    )?;
    Ok(FreeWall {
        youngs_modulus,
        thickness,
        free_length,
        width,
        slot,
        seat_gap,
        leak_ratio,
        discharge_coefficient,
        land,
        preload,
    })
}

/// `[actuator.beam]` (field prefix `at`) of an actuator with rod parameters `rod` and outer
/// section `(thickness, width)` (m) into its EI and μ.
fn validate_beam(
    c: &Checker,
    at: &str,
    b: Option<&BeamFile>,
    rod: &ActuatorParams,
    (thickness, width): (f64, f64),
) -> Result<BeamProps> {
    let empty = BeamFile::default();
    let b = b.unwrap_or(&empty);
    let f = |name: &str| format!("{at}.{name}");
    match b.source.as_deref() {
        None | Some("table") => {
            for (name, set) in [
                ("youngs_modulus_mpa", b.youngs_modulus_mpa.is_some()),
                ("density_kg_m3", b.density_kg_m3.is_some()),
                ("shell_mm", b.shell_mm.is_some()),
            ] {
                if set {
                    return Err(c.err(
                        &f(name),
                        "is only used with source = \"material\": set it, or remove this field",
                    ));
                }
            }
            Ok(BeamProps::from_table(rod))
        }
        Some("material") => {
            let e = c.range(
                &f("youngs_modulus_mpa"),
                b.youngs_modulus_mpa.unwrap_or(1.0),
                0.0,
                true,
                1e5,
                "the print's Young's modulus in MPa (Table I: 1)",
            )? * 1e6;
            let density = c.range(
                &f("density_kg_m3"),
                b.density_kg_m3.unwrap_or(1150.0),
                0.0,
                true,
                30000.0,
                "the print's density in kg/m³ (an elastomer resin: about 1150)",
            )?;
            let shell = match b.shell_mm {
                Some(v) => c.range(&f("shell_mm"), v, 0.0, false, 100.0, "the shell around the channels in mm (default 1)")? / 1e3,
                None => 1e-3,
            };
            let section = Section {
                thickness,
                width,
                shell,
                channel_area: rod.channel_area,
            };
            BeamProps::from_material(e, density, &section).map_err(|m| {
                c.err(
                    &f("source"),
                    format!("{m}: make `thickness_mm`/`width_mm` larger, or `shell_mm` or `channel_area` smaller"),
                )
            })
        }
        Some(other) => Err(c.err(
            &f("source"),
            format!("unknown source `{other}`: use \"table\" (EI = k·l/4, μ = 3I/l³, the default) or \"material\" (E, density and section)"),
        )),
    }
}
