//! What the user should know about the answer over an envelope, typed ([`Advice`]) and sorted
//! by [`Level`]: *warnings* need the user's attention (a limit exceeded or nearly, cavitation,
//! fragility, extrapolation, a waived check); *notes* are context and all-clears (the real-oil
//! result within pmax, the limits the answer sits on, an answer set by the test scenario, the
//! fragility rule's choice, a Monte Carlo check skipped). Each is one sentence, numbers with
//! units. The step that collects them is [`advice`].

use super::fragility_steps;
use super::points::design_points;
use super::{Alternative, Ctx, Envelopes, Realistic, Robustness, FRAGILE_SPREAD_FRACTION};
use super::{NEAR_BEST_FRACTION, PAPER_MASS_KG, PAPER_OPENING_M, PAPER_RESPONSE_TIME_S};
use crate::metrics::{PeakSource, CAVITATION_PRESSURE_PA};
use crate::optimize::{ActiveLimit, Design, Evaluation, Objective};
use crate::problem::{Direction, Physics, Problem};
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::units::{format_quantity, Dim};

/// A realistic peak above this fraction of pmax is "nearly" over the limit: a warning, not a
/// note.
pub(crate) const NEAR_LIMIT_FRACTION: f64 = 0.95;

/// The width of the speed band a test-scenario note suggests, as a fraction of the speed
/// required (the band runs from the requirement to this much above it).
const SUGGESTED_BAND_FRACTION: f64 = 0.1;

/// Whether an item needs the user's attention or is context.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// Needs attention.
    Warning,
    /// Context.
    Note,
}

/// What the user should know about the answer (the `warnings` and `notes` of the output).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Advice {
    /// The ideal liquid goes below the vapour pressure.
    Cavitation {
        /// The lowest chamber pressure (gauge), Pa.
        min_pressure_pa: f64,
        /// The envelope point where it happened (`17 kg extend`).
        at: String,
    },
    /// The same design with realistic physics.
    RealisticPeak {
        /// The braking peak, Pa.
        peak_pressure_pa: f64,
        /// The cycle's highest pressure with the supply at a stall (what pmax checks), Pa.
        rating_pressure_pa: f64,
        /// What sets the rating pressure: `braking` or `stall`.
        rating_source: PeakSource,
        /// The braking time with realistic physics (`None`: the run failed), s.
        braking_time_s: Option<f64>,
        /// The pressure limit, Pa.
        pmax_pa: f64,
        /// The envelope point where it happened (`17 kg extend`).
        at: String,
        /// Whether the real-oil check was waived (`--allow-cavitation`).
        waived: bool,
    },
    /// The real-oil check was waived.
    CavitationAllowed,
    /// A design variable or mass outside the paper's studied range.
    Extrapolation {
        /// The variable's name (a design variable or `mass`).
        name: &'static str,
        /// Its value, SI.
        value: f64,
        /// Lower end of the paper's studied range, SI.
        lo: f64,
        /// Upper end of the paper's studied range, SI.
        hi: f64,
    },
    /// Limits the answer sits on.
    ActiveLimits {
        /// The limits the answer sits on.
        limits: Vec<ActiveLimit>,
    },
    /// The stroke margin binds: the test pulse's length and the start position set the answer,
    /// not the hydraulics.
    TestScenario {
        /// The command pulse's rising edge, s.
        pulse_on_s: f64,
        /// The command pulse's falling edge (the switch-off) when timed, s.
        pulse_off_s: f64,
        /// The rod's start, from the cap end, m.
        initial_position_m: f64,
        /// The cylinder's stroke, m.
        stroke_m: f64,
        /// The stroke: `extend` or `retract`.
        direction: Direction,
        /// The rod's mean speed in the steady window before the falling edge (unsigned), m/s.
        steady_speed_m_s: f64,
        /// The band suggested instead, m/s.
        band_m_s: [f64; 2],
    },
    /// The objective's spread at ±1 % of the design.
    Fragile {
        /// The objective.
        objective: Objective,
        /// Its value at the design, SI.
        value: f64,
        /// Its spread at ±1 % of the design, SI.
        spread: f64,
    },
    /// The least fragile design near the best was recommended instead of the best.
    LeastFragile {
        /// The objective whose fragility is measured.
        objective: Objective,
        /// Designs within 1 % of the best the fragility rule chose among.
        candidates: usize,
        /// The best design it passed over.
        alternative: Alternative,
    },
    /// Monte Carlo samples were asked for over an envelope of one scenario: every draw would
    /// be the same run, so none was drawn.
    SamplesSkipped {
        /// The Monte Carlo draws asked for.
        samples: usize,
    },
    /// How the peak moves with the braking position (`crate::duty`).
    BrakingPosition(crate::duty::PositionCheck),
    /// The highest braking peak at each braking position of the envelope, per direction.
    PositionSpan {
        /// The stroke: `extend` or `retract`.
        direction: Direction,
        /// (position m, peak Pa), ascending in position.
        peaks: Vec<(f64, f64)>,
    },
    /// The braking time hangs on the friction (`crate::duty`).
    FrictionDependence(crate::duty::FrictionCheck),
    /// The problem has no line volume: what a typical line does (`crate::duty`).
    NoLineVolume(crate::duty::LineCheck),
    /// The metering time the response time implies and the valve that delivers it
    /// (`crate::duty`).
    Valve(crate::duty::ValveCheck),
}

impl Advice {
    /// Whether the item is a warning or a note.
    pub(crate) fn level(&self) -> Level {
        match self {
            Self::RealisticPeak {
                rating_pressure_pa,
                pmax_pa,
                ..
            } if *rating_pressure_pa <= NEAR_LIMIT_FRACTION * pmax_pa => Level::Note,
            Self::RealisticPeak { .. }
            | Self::Cavitation { .. }
            | Self::CavitationAllowed
            | Self::Extrapolation { .. }
            | Self::Fragile { .. } => Level::Warning,
            Self::ActiveLimits { .. }
            | Self::TestScenario { .. }
            | Self::LeastFragile { .. }
            | Self::SamplesSkipped { .. }
            | Self::BrakingPosition(_)
            | Self::PositionSpan { .. }
            | Self::FrictionDependence(_)
            | Self::NoLineVolume(_)
            | Self::Valve(_) => Level::Note,
        }
    }
}

/// An objective's value with its unit.
fn objective_value(objective: Objective, x: f64) -> String {
    match objective {
        Objective::BrakingTime | Objective::SettlingTime => format!("{x:.4} s"),
        Objective::Speed => format!("{x:.4} m/s"),
    }
}

impl Describe for Advice {
    fn describe(&self, s: &dyn Spelling) -> String {
        let p = |x: f64| format_quantity(x, Dim::Pressure);
        let name = |n| s.spell(Setting::Name(n));
        match self {
            Self::Cavitation { min_pressure_pa, at } => format!(
                "the ideal liquid falls to {} at {at}, below the vapour pressure {}: real oil cavitates there, which the real-oil check simulates",
                p(*min_pressure_pa),
                p(CAVITATION_PRESSURE_PA)
            ),
            Self::RealisticPeak { .. } => realistic_peak(self, s),
            Self::CavitationAllowed => format!(
                "the real-oil check is waived ({}): the design is judged with the ideal liquid only",
                name("allow_cavitation")
            ),
            Self::Extrapolation { name: n, value, lo, hi } => {
                let dim = crate::params::spec(n).map_or(Dim::Length, |s| s.dim);
                let f = |x: f64| format_quantity(x, dim);
                format!(
                    "{} {} lies outside the paper's studied range {}..{}: the model is extrapolated there",
                    n.replace('_', " "),
                    f(*value),
                    f(*lo),
                    f(*hi)
                )
            }
            Self::ActiveLimits { limits } => format!(
                "the answer sits on {}",
                crate::optimize::verdict::describe_active(limits, s)
            ),
            Self::TestScenario { .. } => test_scenario(self, s),
            Self::Fragile {
                objective,
                value,
                spread,
            } => format!(
                "fragile: {} of a design variable ({} of the response time) moves the {} by up to {} ({:.1} % of {}), so build with margin",
                fragility_steps().0,
                fragility_steps().1,
                match objective {
                    Objective::BrakingTime => "worst braking time",
                    Objective::SettlingTime => "worst settling time",
                    Objective::Speed => "steady speed",
                },
                objective_value(*objective, *spread),
                100.0 * spread / value,
                objective_value(*objective, *value)
            ),
            Self::LeastFragile {
                objective,
                candidates,
                alternative,
            } => least_fragile(*objective, *candidates, alternative),
            Self::SamplesSkipped { samples } => format!(
                "no Monte Carlo draws: with one mass, one direction and nothing uncertain all {samples} samples would repeat the same run; give a mass range ({}) or uncertain parameters ({}) to sample",
                s.spell(Setting::Value("mass", "17kg..57kg")),
                s.spell(Setting::Value("uncertain", "bulk_modulus=±15%")),
            ),
            Self::BrakingPosition(p) => p.describe(s),
            Self::PositionSpan { direction, peaks } => format!(
                "{}, the highest braking peak at the envelope's braking positions is {}: the nearer the end the rod moves to, the stiffer the trapped oil",
                match direction {
                    Direction::Extend => "extending",
                    Direction::Retract => "retracting",
                },
                peaks
                    .iter()
                    .map(|(x, pk)| format!("{} at {}", p(*pk), format_quantity(*x, Dim::Length)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Self::FrictionDependence(f) => f.describe(s),
            Self::NoLineVolume(l) => l.describe(s),
            Self::Valve(v) => v.describe(s),
        }
    }
}

/// The sentence of the real-oil check: the braking peak, the cycle's highest pressure when it
/// is higher (what pmax checks), the braking time and the verdict.
fn realistic_peak(advice: &Advice, s: &dyn Spelling) -> String {
    let Advice::RealisticPeak {
        peak_pressure_pa,
        rating_pressure_pa,
        rating_source,
        braking_time_s,
        pmax_pa,
        at,
        waived,
    } = advice
    else {
        return String::new();
    };
    let (rating, pmax) = (*rating_pressure_pa, *pmax_pa);
    let p = |x: f64| format_quantity(x, Dim::Pressure);
    let name = |n| s.spell(Setting::Name(n));

    let bt = braking_time_s.map_or("a failed run".into(), |t| format!("braking {t:.4} s"));
    let verdict = if rating > pmax {
        if *waived {
            format!(
                "over pmax {}, accepted only because {} waives the check",
                p(pmax),
                name("allow_cavitation")
            )
        } else {
            format!("over pmax {}, so the design is not feasible", p(pmax))
        }
    } else if rating > NEAR_LIMIT_FRACTION * pmax {
        format!(
            "{:.1} % of pmax {}: little margin left",
            100.0 * rating / pmax,
            p(pmax)
        )
    } else {
        format!("within pmax {}", p(pmax))
    };
    let braking = if (rating - peak_pressure_pa).abs() > 0.0 {
        format!(
            "braking peak {}, cycle's highest {} ({})",
            p(*peak_pressure_pa),
            p(rating),
            rating_source.text()
        )
    } else {
        format!("peak {}", p(*peak_pressure_pa))
    };
    format!("real oil (cavitation, entrained air, end stops) at {at}: {braking}, {bt}, {verdict}")
}

/// The sentence of an answer set by the test scenario: the pulse and the start carry the rod to
/// the stroke margin; what to give instead.
fn test_scenario(advice: &Advice, s: &dyn Spelling) -> String {
    let Advice::TestScenario {
        pulse_on_s,
        pulse_off_s,
        initial_position_m,
        stroke_m,
        direction,
        steady_speed_m_s,
        band_m_s,
    } = advice
    else {
        return String::new();
    };
    let name = |n| s.spell(Setting::Name(n));

    let l = |x: f64| format_quantity(x, Dim::Length);
    let t = |x: f64| format_quantity(x, Dim::Time);
    let end = match direction {
        Direction::Extend => "extended",
        Direction::Retract => "retracted",
    };
    let band = format!("{:.2}m/s..{:.2}m/s", band_m_s[0], band_m_s[1]);
    format!(
            "the test scenario, not the hydraulics, sets this answer: at {steady_speed_m_s:.4} m/s the {} pulse ({} to {}) from the start at {} of the {} stroke runs the rod up to the stroke margin before the {end} end; give the speed you need as a band ({}), a longer stroke ({}) or an earlier start ({}), or design the real move with advisor control",
            t(pulse_off_s - pulse_on_s),
            t(*pulse_on_s),
            t(*pulse_off_s),
            l(*initial_position_m),
            l(*stroke_m),
            s.spell(Setting::Value("speed", &band)),
            name("stroke"),
            name("initial_position"),
        )
}

/// The fragility rule's sentence: the least fragile of the designs near the best, against the
/// best.
fn least_fragile(objective: Objective, candidates: usize, a: &Alternative) -> String {
    let pct = |spread: f64, v: f64| 100.0 * spread / v;
    let what = match objective {
        Objective::BrakingTime => "least braking time",
        Objective::SettlingTime => "least settling time",
        Objective::Speed => "highest speed",
    };
    let v = |x: f64| objective_value(objective, x);
    format!(
            "recommended by the fragility rule, the least fragile of {candidates} designs within {:.0} % of the {what}: {} with a spread of {} ({:.1} %), against {} with {} ({:.1} %) for the best",
            100.0 * NEAR_BEST_FRACTION,
            v(a.recommended_value),
            v(a.recommended_spread),
            pct(a.recommended_spread, a.recommended_value),
            v(a.objective_value),
            v(a.objective_spread),
            pct(a.objective_spread, a.objective_value),
        )
}

impl std::fmt::Display for Advice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

/// The notes of the scenario's checks, as [`crate::duty::DutyChecks::notes`] gives them.
pub(super) fn duty_advice(d: &crate::duty::DutyChecks) -> Vec<Advice> {
    let mut out = Vec::new();
    if let Some(p) = &d.position {
        out.push(Advice::BrakingPosition(p.clone()));
    }
    if let Some(l) = &d.line {
        out.push(Advice::NoLineVolume(l.clone()));
    }
    if let Some(f) = d.friction.as_ref().filter(|f| f.large()) {
        out.push(Advice::FrictionDependence(f.clone()));
    }
    if let Some(v) = &d.valve {
        out.push(Advice::Valve(v.clone()));
    }
    out
}

/// What [`advice`] reads besides the context: the answer's worst case (`best`) and its
/// evaluation at every checked point (`all`), the real-oil check, the fragility, the active
/// limits, and whether the Monte Carlo draws were skipped.
pub(super) struct Findings<'a> {
    pub best: &'a Evaluation,
    pub all: &'a [Evaluation],
    pub realistic: Option<&'a Realistic>,
    pub robustness: Option<&'a Robustness>,
    pub active_limits: &'a [ActiveLimit],
    pub samples_skipped: bool,
    /// The speed the answer was required to reach, m/s.
    pub required_speed_m_s: f64,
}

/// Cavitation under the paper's ideal liquid: the best design's lowest pressure, at the point
/// of the envelope where it is lowest (`None` above the cavitation pressure or under another
/// physics).
fn cavitation(ctx: &Ctx, envs: &Envelopes, f: &Findings) -> Option<Advice> {
    let m = f.best.metrics()?;
    if ctx.base.physics != Physics::Paper || m.min_pressure_pa >= CAVITATION_PRESSURE_PA {
        return None;
    }
    let i = design_points(&envs.check)
        .into_iter()
        .min_by(|&a, &b| {
            let v = |i: usize| {
                f.all[i]
                    .metrics()
                    .map_or(f64::INFINITY, |m| m.min_pressure_pa)
            };
            v(a).total_cmp(&v(b))
        })
        .unwrap_or(0);
    Some(Advice::Cavitation {
        min_pressure_pa: m.min_pressure_pa,
        at: envs.check.points[i].label(&envs.check),
    })
}

/// The real-oil check's advice: its peaks and braking time at its point.
fn realistic_advice(ctx: &Ctx, envs: &Envelopes, rc: &Realistic) -> Advice {
    // The point as a scenario: its physics is said by the sentence itself.
    let at = crate::optimize::envelope::Point {
        physics: ctx.base.physics,
        ..rc.at.clone()
    };
    let m = rc.evaluation.metrics();
    Advice::RealisticPeak {
        peak_pressure_pa: m.map_or(f64::NAN, |m| m.peak_pressure_pa),
        rating_pressure_pa: m.map_or(f64::NAN, |m| m.rating_pressure_pa),
        rating_source: m.map_or(PeakSource::Braking, |m| m.rating_source),
        braking_time_s: m.map(|m| m.braking_time_s),
        pmax_pa: ctx.s.pmax_pa,
        at: at.label(&envs.check),
        waived: rc.waived,
    }
}

/// Everything the user should know about the answer, in the order the output lists it:
/// cavitation, the real-oil check, extrapolation, the active limits and the test scenario,
/// fragility and the fragility rule's choice, the Monte Carlo check. Split it by
/// [`Advice::level`].
pub(super) fn advice(ctx: &Ctx, envs: &Envelopes, f: &Findings) -> Vec<Advice> {
    let mut out: Vec<Advice> = cavitation(ctx, envs, f).into_iter().collect();
    let best = f.best;
    if let Some(rc) = f.realistic {
        if rc.waived {
            out.push(Advice::CavitationAllowed);
        }
        out.push(realistic_advice(ctx, envs, rc));
    }
    out.extend(extrapolations(
        ctx.base,
        &best.design,
        envs.design.masses.range(),
    ));
    if !f.active_limits.is_empty() {
        out.push(Advice::ActiveLimits {
            limits: f.active_limits.to_vec(),
        });
    }
    // The stroke margin sets the answer when it binds there, or at the best design the
    // fragility rule stepped back from.
    let margin_binds = f
        .active_limits
        .iter()
        .any(|l| matches!(l, ActiveLimit::StrokeMargin { .. }))
        || f.robustness
            .and_then(|rb| rb.best_by_objective)
            .is_some_and(|a| a.at_stroke_margin);
    if let (true, Some(m)) = (margin_binds, best.metrics()) {
        let q = &ctx.base.params;
        let speed = m.steady_speed_m_s.abs();
        let low = ctx.s.speed_m_s.unwrap_or(f.required_speed_m_s).min(speed);
        out.push(Advice::TestScenario {
            pulse_on_s: q.pulse_on,
            pulse_off_s: q.pulse_off,
            initial_position_m: ctx.base.initial_position(),
            stroke_m: q.stroke,
            direction: envs.design.speed_direction(),
            steady_speed_m_s: speed,
            band_m_s: [low, low * (1.0 + SUGGESTED_BAND_FRACTION)],
        });
    }
    if let Some(rb) = f.robustness {
        let objective = ctx.s.objective;
        if rb.objective_spread > FRAGILE_SPREAD_FRACTION * rb.objective_value {
            out.push(Advice::Fragile {
                objective,
                value: rb.objective_value,
                spread: rb.objective_spread,
            });
        }
        if let Some(alternative) = rb.best_by_objective {
            out.push(Advice::LeastFragile {
                objective,
                candidates: rb.candidates,
                alternative,
            });
        }
    }
    if f.samples_skipped {
        out.push(Advice::SamplesSkipped {
            samples: ctx.rs.samples,
        });
    }
    out.extend(position_spans(envs, f.all));
    out
}

/// The highest braking peak (of the chamber the braking compresses) at each braking position,
/// per direction (none without positions).
fn position_spans(envs: &Envelopes, all: &[Evaluation]) -> Vec<Advice> {
    let check = &envs.check;
    let mut out = Vec::new();
    for &direction in &check.directions {
        let mut peaks: Vec<(f64, f64)> = Vec::new();
        for i in design_points(check) {
            let pt = &check.points[i];
            let (Some(x), Some(m)) = (pt.switch_off_m, all[i].metrics()) else {
                continue;
            };
            if pt.direction != direction {
                continue;
            }
            // The peak of the chamber the braking compresses: in one direction the driving
            // pressure at the falling edge is the same at every position and would hide it.
            let braking = m.braking_rise().1;
            match peaks.iter_mut().find(|(y, _)| *y == x) {
                Some(e) => e.1 = e.1.max(braking),
                None => peaks.push((x, braking)),
            }
        }
        if peaks.len() > 1 {
            peaks.sort_by(|a, b| a.0.total_cmp(&b.0));
            out.push(Advice::PositionSpan { direction, peaks });
        }
    }
    out
}

/// The design's opening and response time, the envelope's lightest and heaviest mass (one item
/// for one mass, `masses_kg` its range) and the machine's parameters (`base`: the pump
/// pressure), outside the paper's studied ranges.
pub fn extrapolations(base: &Problem, d: &Design, masses_kg: (f64, f64)) -> Vec<Advice> {
    let mut out = Vec::new();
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
    let (mlo, mhi) = masses_kg;
    let masses: &[f64] = if mlo == mhi { &[mlo] } else { &[mlo, mhi] };
    for &m in masses {
        if m < PAPER_MASS_KG.0 || m > PAPER_MASS_KG.1 {
            out.push(Advice::Extrapolation {
                name: "mass",
                value: m,
                lo: PAPER_MASS_KG.0,
                hi: PAPER_MASS_KG.1,
            });
        }
    }
    out.extend(
        base.outside_paper_ranges()
            .into_iter()
            .map(|o| Advice::Extrapolation {
                name: o.name,
                value: o.value,
                lo: o.lo,
                hi: o.hi,
            }),
    );
    out
}
