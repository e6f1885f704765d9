//! What the user should know about the answer over an envelope: the `warnings` of the output,
//! typed ([`Advice`]), and the step that collects them ([`warnings`]).

use super::points::design_points;
use super::{Ctx, Envelopes, Realistic, Robustness, FRAGILE_SPREAD_FRACTION};
use super::{PAPER_MASS_KG, PAPER_OPENING_M, PAPER_RESPONSE_TIME_S};
use crate::metrics::CAVITATION_PRESSURE_PA;
use crate::optimize::{ActiveLimit, Evaluation, Var};
use crate::problem::Physics;
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::units::{format_quantity, Dim};

/// What the user should know about the answer (the `warnings` of the output).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Advice {
    /// The ideal liquid goes below the vapour pressure.
    Cavitation { min_pressure_pa: f64, at: String },
    /// The same design with realistic physics.
    RealisticPeak {
        peak_pressure_pa: f64,
        braking_time_s: Option<f64>,
        pmax_pa: f64,
        at: String,
        waived: bool,
    },
    /// The real-oil check was waived.
    CavitationAllowed,
    /// A design variable or mass outside the paper's studied range.
    Extrapolation {
        name: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
    },
    /// Limits the answer sits on.
    ActiveLimits { limits: Vec<String> },
    /// Braking time spread at ±1 % of the design.
    Fragile {
        braking_time_s: f64,
        braking_time_spread_s: f64,
    },
}

impl Describe for Advice {
    fn describe(&self, s: &dyn Spelling) -> String {
        let p = |x: f64| format_quantity(x, Dim::Pressure);
        match self {
            Self::Cavitation { min_pressure_pa, at } => format!(
                "pressure falls to {} at {at}, below the vapour pressure {}: a real oil cavitates there (the real-oil check below simulates it)",
                p(*min_pressure_pa),
                p(CAVITATION_PRESSURE_PA)
            ),
            Self::RealisticPeak {
                peak_pressure_pa,
                braking_time_s,
                pmax_pa,
                at,
                waived,
            } => {
                let bt = braking_time_s.map_or("failed".into(), |t| format!("{t:.4} s"));
                let verdict = if peak_pressure_pa > pmax_pa {
                    if *waived {
                        format!("over pmax {} (waived by {})", p(*pmax_pa), s.spell(Setting::Name("allow_cavitation")))
                    } else {
                        format!("over pmax {}: not feasible", p(*pmax_pa))
                    }
                } else {
                    format!("within pmax {}", p(*pmax_pa))
                };
                format!(
                    "with realistic physics (cavitating oil, air, end stops) at {at}: peak {}, braking time {bt}, {verdict}",
                    p(*peak_pressure_pa)
                )
            }
            Self::CavitationAllowed => format!(
                "the real-oil check is waived ({}): the design is judged with the ideal liquid only",
                s.spell(Setting::Name("allow_cavitation"))
            ),
            Self::Extrapolation { name, value, lo, hi } => {
                let dim = match *name {
                    "mass" => Dim::Mass,
                    n => Var::from_name(n).map_or(Dim::Length, Var::dim),
                };
                let f = |x: f64| format_quantity(x, dim);
                format!(
                    "{name} {} is outside the paper's studied range {}..{}: the model is extrapolated there",
                    f(*value),
                    f(*lo),
                    f(*hi)
                )
            }
            Self::ActiveLimits { limits } => {
                format!("active limits at the answer: {}", limits.join("; "))
            }
            Self::Fragile {
                braking_time_s,
                braking_time_spread_s,
            } => format!(
                "fragile: ±1 % of a design variable (±0.5 ms of the response time) changes the worst braking time by up to {:.4} s ({:.1} % of {:.4} s); build with margin",
                braking_time_spread_s,
                100.0 * braking_time_spread_s / braking_time_s,
                braking_time_s
            ),
        }
    }
}

impl std::fmt::Display for Advice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

/// The warnings about `best` (the answer's worst case, `all` its evaluation at every checked
/// point), in the order the output lists them: cavitation, the real-oil check, extrapolation,
/// the active limits, fragility.
pub(super) fn warnings(
    ctx: &Ctx,
    envs: &Envelopes,
    best: &Evaluation,
    all: &[Evaluation],
    realistic: Option<&Realistic>,
    robustness: Option<&Robustness>,
    active_limits: &[ActiveLimit],
) -> Vec<Advice> {
    let mut warnings = Vec::new();
    if let Some(m) = best.metrics() {
        if ctx.base.physics == Physics::Paper && m.min_pressure_pa < CAVITATION_PRESSURE_PA {
            let i = design_points(&envs.check)
                .into_iter()
                .min_by(|&a, &b| {
                    let v = |i: usize| {
                        all[i]
                            .metrics()
                            .map_or(f64::INFINITY, |m| m.min_pressure_pa)
                    };
                    v(a).total_cmp(&v(b))
                })
                .unwrap_or(0);
            warnings.push(Advice::Cavitation {
                min_pressure_pa: m.min_pressure_pa,
                at: envs.check.points[i].label(&envs.check),
            });
        }
    }
    if let Some(rc) = realistic {
        if rc.waived {
            warnings.push(Advice::CavitationAllowed);
        }
        warnings.push(Advice::RealisticPeak {
            peak_pressure_pa: rc
                .evaluation
                .metrics()
                .map_or(f64::NAN, |m| m.peak_pressure_pa),
            braking_time_s: rc.evaluation.metrics().map(|m| m.braking_time_s),
            pmax_pa: ctx.s.pmax_pa,
            at: rc.at.label(&envs.check),
            waived: rc.waived,
        });
    }
    warnings.extend(extrapolations(envs, best));
    if !active_limits.is_empty() {
        warnings.push(Advice::ActiveLimits {
            limits: active_limits.iter().map(ToString::to_string).collect(),
        });
    }
    if let Some(rb) = robustness {
        if rb.braking_time_spread_s > FRAGILE_SPREAD_FRACTION * rb.braking_time_s {
            warnings.push(Advice::Fragile {
                braking_time_s: rb.braking_time_s,
                braking_time_spread_s: rb.braking_time_spread_s,
            });
        }
    }
    warnings
}

/// The design's opening and response time, and the envelope's lightest and heaviest mass,
/// outside the paper's studied ranges.
fn extrapolations(envs: &Envelopes, best: &Evaluation) -> Vec<Advice> {
    let mut out = Vec::new();
    let d = &best.design;
    let ranges: [(&'static str, Option<f64>, (f64, f64)); 2] = [
        ("opening", Some(d.opening_m), PAPER_OPENING_M),
        (
            "response_time",
            Some(d.response_time_s),
            PAPER_RESPONSE_TIME_S,
        ),
    ];
    for (name, v, (lo, hi)) in ranges {
        if let Some(v) = v.filter(|v| *v < lo * (1.0 - 1e-9) || *v > hi * (1.0 + 1e-9)) {
            out.push(Advice::Extrapolation {
                name,
                value: v,
                lo,
                hi,
            });
        }
    }
    let (mlo, mhi) = envs.design.masses.range();
    for m in [mlo, mhi] {
        if m < PAPER_MASS_KG.0 || m > PAPER_MASS_KG.1 {
            out.push(Advice::Extrapolation {
                name: "mass",
                value: m,
                lo: PAPER_MASS_KG.0,
                hi: PAPER_MASS_KG.1,
            });
        }
    }
    out
}
