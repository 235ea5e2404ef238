//! A rig's numbers over the members of a spread (the scene run K ways that should not matter,
//! [`crate::spread`]): each gait number as median [min, max], and whether every member found
//! the same regime. Pure statistics of [`RigReport`]s; the runs themselves are the spread's.

use super::RigReport;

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
    /// The same in body lengths per second.
    pub mean_speed_body_lengths_s: Option<[f64; 3]>,
    /// Speed uphill along the surface (mm/s); absent on level ground.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uphill_speed_mm_s: Option<[f64; 3]>,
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
                mean_speed_body_lengths_s: of(&|r| r.solids[i].mean_speed_body_lengths_s),
                uphill_speed_mm_s: of(&|r| r.solids[i].uphill_speed_mm_s),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_are_median_min_max() {
        assert_eq!(interval(&[3.0, 1.0, 2.0]), Some([2.0, 1.0, 3.0]));
        assert_eq!(interval(&[4.0, 1.0, 2.0, 3.0]), Some([2.5, 1.0, 4.0]));
        assert_eq!(interval(&[]), None);
        assert_eq!(interval(&[1.0, f64::NAN]), None);
    }
}
