//! Supplies (one air input, a manifold splitting it by weights among actuators, a flow that may
//! follow a schedule), validated, in SI units.

/// An actuator's share of a supply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feed {
    /// Index of the supply in [`crate::scene::Scene::supplies`].
    pub supply: usize,
    /// Fraction of the supply's flow this actuator gets (weights normalised to sum 1).
    pub share: f64,
}

/// One supply, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct SupplySpec {
    /// Name.
    pub name: String,
    /// Total flow against time `(t (s), q (m³/s))`, times strictly increasing; one point for a
    /// constant flow.
    pub schedule: Vec<(f64, f64)>,
    /// The actuators fed, as indices into the scene's actuators, with their shares.
    pub members: Vec<(usize, f64)>,
}

impl SupplySpec {
    /// Total flow at time `t` (m³/s): piecewise-linear, held at the ends.
    pub fn flow_at(&self, t: f64) -> f64 {
        let p = &self.schedule;
        match p.iter().position(|&(ti, _)| ti > t) {
            Some(0) => p[0].1,
            None => p[p.len() - 1].1,
            Some(i) => {
                let ((t0, q0), (t1, q1)) = (p[i - 1], p[i]);
                q0 + (q1 - q0) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// The flow changes over time.
    pub fn is_scheduled(&self) -> bool {
        self.schedule.windows(2).any(|w| w[0].1 != w[1].1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_is_piecewise_linear_and_held_at_the_ends() {
        let s = SupplySpec {
            name: "s".into(),
            schedule: vec![(1.0, 0.0), (3.0, 2.0)],
            members: vec![],
        };
        assert_eq!(s.flow_at(0.0), 0.0);
        assert_eq!(s.flow_at(2.0), 1.0);
        assert_eq!(s.flow_at(5.0), 2.0);
        assert!(s.is_scheduled());
    }
}
