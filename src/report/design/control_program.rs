//! The control-program report of `advisor control --report DIR`: the
//! answer of `control` ([`crate::control::ControlResult`]) and its studies
//! (`crate::control::program::ProgramStudy`, simulated below this layer) as a [`Report`] that
//! the design report's renderers draw ([`crate::report::html`], [`crate::report::markdown`]).
//! It formats; it simulates nothing.

use super::{design_values, fmt_throttle, Report, ReportError, Section};
use super::{figure, fmt_distance, fmt_pressure, fmt_speed, fmt_time, section, table, Block};
use crate::analysis::control::ControlTable;
use crate::control::program::ProgramStudy;
use crate::control::{ControlResult, ControlSpec};
use crate::problem::Problem;
use crate::report::plot::control::{
    cycle_time_svg, error_across_loads_svg, landing_svg, offsets_svg, rule_svg,
};
use crate::units::{format_quantity, Dim};

/// Section headings, in order (the tests look for each).
pub const PROGRAM_SECTIONS: [&str; 7] = [
    "Move, envelope and design",
    "Switch-off rule",
    "Landing of the lightest and heaviest load",
    "Landing against the scan offset",
    "Positioning error across the loads",
    "Cycle time against the tolerance",
    "Every point under the rule",
];

/// What the report is about.
#[derive(Clone, Copy)]
pub(crate) struct ProgramInput<'a> {
    pub problem: &'a Problem,
    pub spec: &'a ControlSpec,
    pub result: &'a ControlResult,
    pub study: &'a ProgramStudy,
}

fn design_section(i: &ProgramInput) -> Section {
    let (s, r) = (i.spec, i.result);
    let (lo, hi) = s.mass_range();
    let [opening, response, _, _] = design_values(&r.best.design);
    let d = &r.best.design;
    let upper = |v: crate::optimize::Var| s.space.bounds(v).map(|b| b.1);
    let ta = fmt_throttle(d.throttle_a_m2, upper(crate::optimize::Var::ThrottleA));
    let tb = fmt_throttle(d.throttle_b_m2, upper(crate::optimize::Var::ThrottleB));
    section(
        PROGRAM_SECTIONS[0],
        vec![
            Block::Text(format!(
                "Move {} → {} within ±{}, peak pressure ≤ {}, for every load from {} to {} ({} design points), {}; physics: {}; controller: PLC task {}, I/O delay {}, switched by {} (every check at {} scan offsets). {}",
                format_quantity(s.from_m, Dim::Length),
                s.targets_text(),
                format_quantity(s.tolerance_m, Dim::Length),
                format_quantity(s.pmax_pa, Dim::Pressure),
                format_quantity(lo, Dim::Mass),
                format_quantity(hi, Dim::Mass),
                s.masses_kg.len(),
                s.directions.iter().map(|d| d.name()).collect::<Vec<_>>().join(" and "),
                i.problem.physics_summary(),
                format_quantity(s.timing.scan_time_s, Dim::Time),
                format_quantity(s.timing.io_delay_s, Dim::Time),
                s.timing.switch_by.name(),
                r.offsets(),
                if r.feasible && s.realistic_check {
                    "Every checked point lands within the tolerance under pmax, with realistic physics (cavitating oil, air, end stops) too."
                } else if r.feasible {
                    "Every checked point lands within the tolerance under pmax (the realistic-physics check waived)."
                } else {
                    "No design met every limit: the closest one is shown."
                }
            )),
            table(
                &["opening", "response time", "throttle A", "throttle B"],
                vec![vec![opening, response, ta, tb]],
            ),
            table(
                &["worst cycle time", "worst positioning error", "margin to the tolerance", "design evaluations", "simulations"],
                vec![vec![
                    fmt_time(r.worst_cycle_time_s()),
                    fmt_distance(r.worst_error_m()),
                    fmt_distance(s.tolerance_m - r.worst_error_m()),
                    r.evaluations.to_string(),
                    r.simulations.to_string(),
                ]],
            ),
        ],
    )
}

fn rule_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let r = i.result;
    let mut blocks = vec![Block::Text(format!(
        "The controller switches the valve off when the distance still to go falls to the lead at the speed it measures (linear between the table's points, the end values beyond them). A constant lead per direction {} have been enough.",
        if r.constant_lead_enough { "would" } else { "would not" }
    ))];
    for (d, rule) in &r.best.rules {
        let rows = rule
            .speeds_m_s
            .iter()
            .zip(&rule.leads_m)
            .map(|(v, l)| vec![fmt_speed(*v), fmt_distance(*l)])
            .collect();
        blocks.push(Block::Text(format!("Table, {}:", d.name())));
        blocks.push(table(&["speed at switch-off", "lead"], rows));
    }
    let points: Vec<_> = r
        .best
        .points
        .iter()
        .map(|p| {
            (
                p.landing.point.direction,
                p.landing.speed_m_s,
                p.landing.lead_m,
            )
        })
        .collect();
    blocks.push(figure(
        "rule",
        "The rule (lead against the speed at switch-off) with the envelope points: the lead that lands each design point exactly.".into(),
        rule_svg(&r.best.rules, &points)?,
    ));
    Ok(section(PROGRAM_SECTIONS[1], blocks))
}

fn landing_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let svg = landing_svg(
        &i.study.landings,
        |d| i.spec.move_of(d).1,
        i.spec.tolerance_m,
    )?;
    Ok(section(
        PROGRAM_SECTIONS[2],
        vec![figure(
            "landing",
            "Position (as distance to the target) and speed against time near the target for the lightest and the heaviest load under the rule; dashed lines: the falling edges and the tolerance band.".into(),
            svg,
        )],
    ))
}

fn offsets_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let t = &i.spec.timing;
    let text = if t.scan_time_s > 0.0 {
        format!(
            "The PLC sees the rod once per scan of {}; where the first scan falls after the rising edge is unknown, so every check ran at {} offsets over one period. {}",
            format_quantity(t.scan_time_s, Dim::Time),
            i.result.offsets(),
            match t.switch_by {
                crate::simulate::SwitchBy::Scan => "Switched by the scan, the landing spreads by about the travel of one scan (speed × scan time), centred on the target by the leads.",
                crate::simulate::SwitchBy::Compare => "Switched by a compare output, the landing barely moves with the scan.",
            }
        )
    } else {
        "No scan time: the controller switches at the exact crossing (one offset).".into()
    };
    Ok(section(
        PROGRAM_SECTIONS[3],
        vec![
            Block::Text(text),
            figure(
                "landing-offsets",
                "Final position − target of the lightest and the heaviest load against the offset of the first scan after the rising edge, under each physics (dashed: realistic physics); the tolerance band.".into(),
                offsets_svg(&i.study.offsets, i.spec.tolerance_m)?,
            ),
        ],
    ))
}

fn error_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let envelope = i.spec.mass_range();
    let svg = error_across_loads_svg(&i.study.scans, envelope, i.spec.tolerance_m)?;
    let rows = i
        .study
        .scans
        .iter()
        .flat_map(|s| {
            s.mass_kg.iter().zip(&s.error_m).map(move |(m, e)| {
                let inside = *m >= envelope.0 && *m <= envelope.1;
                vec![
                    s.direction.name().to_string(),
                    format_quantity(*m, Dim::Mass),
                    fmt_distance(*e),
                    if inside { "inside" } else { "outside" }.to_string(),
                ]
            })
        })
        .collect();
    Ok(section(
        PROGRAM_SECTIONS[4],
        vec![
            figure(
                "error-across-loads",
                "Final position − target under the rule across the loads, beyond the envelope's ends too (where the rule was not proven).".into(),
                svg,
            ),
            table(&["direction", "mass", "error", "envelope"], rows),
        ],
    ))
}

fn cycle_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let t = &i.study.tolerance;
    let rows = t
        .tolerance_m
        .iter()
        .zip(t.searched_s.iter().zip(&t.best_known_s))
        .map(|(tol, (c, b))| {
            let time = |c: f64| {
                if c.is_finite() {
                    fmt_time(c)
                } else {
                    "no design".into()
                }
            };
            vec![fmt_distance(*tol), time(*c), time(*b)]
        })
        .collect();
    Ok(section(
        PROGRAM_SECTIONS[5],
        vec![
            figure(
                "cycle-time-tolerance",
                "The worst cycle time the search reaches at tighter and looser tolerances than the one asked (the whole search again at each), and the best known at each: a design that lands within a tighter tolerance lands within a looser one at the same cycle time. The search is multi-start but not proven global; where the two differ, it stopped in a slower design than one found at a tighter tolerance.".into(),
                cycle_time_svg(t, i.spec.tolerance_m)?,
            ),
            table(&["tolerance", "worst cycle time, searched", "best known"], rows),
        ],
    ))
}

fn points_section(i: &ProgramInput) -> Section {
    let rows = i
        .result
        .checks
        .iter()
        .map(|c| {
            vec![
                c.point.direction.name().to_string(),
                format_quantity(c.point.mass_kg, Dim::Mass),
                if c.design_point {
                    "design point"
                } else {
                    "in between"
                }
                .to_string(),
                fmt_speed(c.runs.switch_off_speed_m_s),
                format!(
                    "{} .. {}",
                    fmt_distance(c.runs.error_min_m),
                    fmt_distance(c.runs.error_max_m)
                ),
                fmt_time(c.runs.cycle_time_s),
                fmt_pressure(c.runs.peak_pressure_pa),
                c.realistic.as_ref().map_or_else(
                    || "not checked".into(),
                    |o| {
                        format!(
                            "{} .. {}",
                            fmt_distance(o.error_min_m),
                            fmt_distance(o.error_max_m)
                        )
                    },
                ),
                c.realistic_peak_pa()
                    .map_or_else(|| "not checked".into(), fmt_pressure),
            ]
        })
        .collect();
    section(
        PROGRAM_SECTIONS[6],
        vec![table(
            &[
                "direction",
                "mass",
                "point",
                "speed at switch-off",
                "error over the scan offsets",
                "worst cycle time",
                "peak pressure",
                "error, realistic physics",
                "peak, realistic physics",
            ],
            rows,
        )],
    )
}

/// Build the control-program report: the sections in order ([`PROGRAM_SECTIONS`]).
pub(crate) fn build_program(input: ProgramInput) -> Result<Report, ReportError> {
    let sections = vec![
        design_section(&input),
        rule_section(&input)?,
        landing_section(&input)?,
        offsets_section(&input)?,
        error_section(&input)?,
        cycle_section(&input)?,
        points_section(&input),
    ];
    Ok(Report {
        title: "Control program: stop on target for every load".into(),
        sections,
        // The design report's switch-off table has no rows here: the rule is its own section.
        control: ControlTable {
            design: input.result.best.design,
            response_model: input.problem.response_model.name().into(),
            direction: input.spec.forward().name().into(),
            rows: vec![],
        },
        problem: None,
        envelope: String::new(),
    })
}
