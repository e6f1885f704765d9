//! The recommended design over its envelope, summarised for a report: its
//! braking time and peak along the mass range for each direction and physics — at the nominal
//! parameters and, with an uncertainty box, the worst over the box at each mass
//! ([`RobustResult::mass_curves`]) — and its worst case at each parameter set of the box, the
//! uncertainty corners ([`RobustResult::corner_cases`]). Everything is read off the evaluations
//! the [`RobustResult`] holds: nothing is simulated here.

use super::envelope::{ParameterSet, Point, Role};
use super::robust::RobustResult;
use crate::metrics::Metrics;
use crate::problem::{Direction, Physics};

/// The design's metrics along the mass range for one direction and physics.
#[derive(Debug, Clone, PartialEq)]
pub struct MassCurve {
    /// The stroke: `extend` or `retract`.
    pub direction: Direction,
    /// The physics of the curve.
    pub physics: Physics,
    /// True: the worst over every parameter set of the box at each mass; false: the nominal
    /// parameters.
    pub over_box: bool,
    /// Masses in increasing order, kg.
    pub masses_kg: Vec<f64>,
    /// Braking time at each mass, s (NaN where the run failed).
    pub braking_time_s: Vec<f64>,
    /// Peak pressure at each mass, Pa (NaN where the run failed).
    pub peak_pressure_pa: Vec<f64>,
}

/// The design's worst case at one parameter set of the uncertainty box, over the masses and
/// directions (design points; the real-oil peak apart).
#[derive(Debug, Clone, PartialEq)]
pub struct CornerCase {
    /// `None`: the nominal parameters; `Some(bits)`: the corner (see [`Point::corner`]).
    pub corner: Option<u32>,
    /// The uncertain parameters' values, SI.
    pub parameters: Vec<(String, f64)>,
    /// Longest braking time, s, and the index of its point in the envelope.
    pub braking_time_s: f64,
    /// Index of the longest braking time's point in the envelope.
    pub braking_time_at: usize,
    /// Highest peak pressure, Pa, and the index of its point.
    pub peak_pressure_pa: f64,
    /// Index of the highest peak's point in the envelope.
    pub peak_pressure_at: usize,
    /// Highest peak with realistic physics at this parameter set, Pa (when checked).
    pub realistic_peak_pa: Option<f64>,
    /// Runs at this parameter set that failed.
    pub failed: usize,
}

impl RobustResult {
    /// The points with their metrics (`None`: the run failed).
    fn point_metrics(&self) -> impl Iterator<Item = (usize, &Point, Option<Metrics>)> {
        self.envelope
            .points
            .iter()
            .zip(&self.points)
            .enumerate()
            .map(|(i, (p, e))| (i, p, e.metrics()))
    }

    /// The design along the mass range: for each direction (in the envelope's order) and
    /// physics (the problem's, then realistic when checked), the nominal curve and, with an
    /// uncertainty box, the worst over the box.
    pub(crate) fn mass_curves(&self) -> Vec<MassCurve> {
        let env = &self.envelope;
        let mut physics: Vec<Physics> = Vec::new();
        for p in &env.points {
            if !physics.contains(&p.physics) {
                physics.push(p.physics);
            }
        }
        let boxes: &[bool] = if env.uncertain.is_empty() {
            &[false]
        } else {
            &[false, true]
        };
        let mut out = Vec::new();
        for &direction in &env.directions {
            for &ph in &physics {
                for &over_box in boxes {
                    let at = |p: &Point| {
                        p.direction == direction
                            && p.physics == ph
                            && (over_box || p.corner.is_none())
                    };
                    let mut masses: Vec<f64> = env
                        .points
                        .iter()
                        .filter(|p| at(p))
                        .map(|p| p.mass_kg)
                        .collect();
                    masses.sort_by(f64::total_cmp);
                    masses.dedup();
                    let worst = |m: f64, f: fn(&Metrics) -> f64| {
                        self.point_metrics()
                            .filter(|(_, p, _)| at(p) && p.mass_kg == m)
                            .map(|(_, _, r)| r.map_or(f64::NAN, |r| f(&r)))
                            .fold(f64::NEG_INFINITY, |a, b| {
                                if a.is_nan() || b.is_nan() {
                                    f64::NAN
                                } else {
                                    a.max(b)
                                }
                            })
                    };
                    out.push(MassCurve {
                        direction,
                        physics: ph,
                        over_box,
                        braking_time_s: masses
                            .iter()
                            .map(|&m| worst(m, |r| r.braking_time_s))
                            .collect(),
                        peak_pressure_pa: masses
                            .iter()
                            .map(|&m| worst(m, |r| r.peak_pressure_pa))
                            .collect(),
                        masses_kg: masses,
                    });
                }
            }
        }
        out
    }

    /// The worst case at each parameter set, nominal first, then the corners in order.
    pub(crate) fn corner_cases(&self) -> Vec<CornerCase> {
        let mut sets: Vec<ParameterSet> = Vec::new();
        for p in &self.envelope.points {
            if !sets.iter().any(|s| s.0 == p.corner) {
                sets.push((p.corner, p.parameters.clone()));
            }
        }
        sets.sort_by_key(|s| s.0.map_or(0, |b| u64::from(b) + 1));
        sets.into_iter()
            .map(|(corner, parameters)| {
                let mut c = CornerCase {
                    corner,
                    parameters,
                    braking_time_s: f64::NEG_INFINITY,
                    braking_time_at: 0,
                    peak_pressure_pa: f64::NEG_INFINITY,
                    peak_pressure_at: 0,
                    realistic_peak_pa: None,
                    failed: 0,
                };
                for (i, p, m) in self.point_metrics().filter(|(_, p, _)| p.corner == corner) {
                    let Some(m) = m else {
                        c.failed += 1;
                        continue;
                    };
                    if p.role == Role::PeakCheck {
                        let r = c.realistic_peak_pa.get_or_insert(f64::NEG_INFINITY);
                        *r = r.max(m.peak_pressure_pa);
                        continue;
                    }
                    if m.braking_time_s > c.braking_time_s {
                        (c.braking_time_s, c.braking_time_at) = (m.braking_time_s, i);
                    }
                    if m.peak_pressure_pa > c.peak_pressure_pa {
                        (c.peak_pressure_pa, c.peak_pressure_at) = (m.peak_pressure_pa, i);
                    }
                }
                c
            })
            .collect()
    }
}
