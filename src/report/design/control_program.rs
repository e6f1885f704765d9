//! The control-program report of `advisor control --report DIR`: the
//! answer of `control` ([`crate::control::ControlResult`]) and its studies
//! (`crate::control::program::ProgramStudy`, simulated below this layer) as a [`Report`] that
//! the design report's renderers draw ([`crate::report::html`], [`crate::report::markdown`]).
//! It formats; it simulates nothing. Every figure and table says which target(s) it shows:
//! the landings are drawn at the nearest and the farthest target of a target range, the error
//! across the loads at each target, the scan offsets at the farthest.

use super::{design_values, fmt_throttle, Report, ReportError, Section};
use super::{figure, fmt_distance, fmt_pressure, fmt_speed, fmt_time, section, table, Block};
use crate::analysis::control::ControlTable;
use crate::control::program::{landing_targets, scan_targets, ProgramStudy};
use crate::control::{ControlResult, ControlSpec, MovePoint};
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

/// A length in words.
fn len(x: f64) -> String {
    format_quantity(x, Dim::Length)
}

/// The targets a whole-envelope figure covers: `target 600 mm`, `targets 300 mm .. 600 mm`.
fn targets_about(s: &ControlSpec) -> String {
    let (lo, hi) = s.target_range();
    if s.has_target_range() {
        format!("targets {} .. {}", len(lo), len(hi))
    } else {
        format!("target {}", len(hi))
    }
}

/// The move to (and back from) one target `t` in words, with its place in a target range:
/// `move 100 mm → 300 mm and back (nearest target)`.
fn move_about(s: &ControlSpec, t: f64) -> String {
    let forward = s.forward();
    let out = s.directions.contains(&forward);
    let back = s.directions.iter().any(|&d| d != forward);
    let mut text = match (out, back) {
        (true, true) => format!("move {} → {} and back", len(s.from_m), len(t)),
        (false, true) => format!("move {} → {}", len(t), len(s.from_m)),
        _ => format!("move {} → {}", len(s.from_m), len(t)),
    };
    if s.has_target_range() {
        let end = if t == s.target_m() {
            "farthest"
        } else {
            "nearest"
        };
        text.push_str(&format!(" ({end} target)"));
    }
    text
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
    let about = targets_about(i.spec);
    blocks.push(figure(
        "rule",
        format!("The rule (lead against the speed at switch-off) with the envelope points at the {about}: the lead that lands each design point exactly."),
        rule_svg(&r.best.rules, &points, &about)?,
    ));
    Ok(section(PROGRAM_SECTIONS[1], blocks))
}

/// One landing figure per target shown ([`landing_targets`]): `landing` for one target,
/// `landing-nearest` and `landing-farthest` for a range.
fn landing_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let s = i.spec;
    let blocks = landing_targets(s)
        .into_iter()
        .map(|t| {
            let traces: Vec<_> = i
                .study
                .landings
                .iter()
                .filter(|l| l.point.target_m == t)
                .cloned()
                .collect();
            let about = move_about(s, t);
            let svg = landing_svg(
                &traces,
                |pt: &MovePoint| s.move_at(pt).1,
                s.tolerance_m,
                &about,
            )?;
            let name = match (s.has_target_range(), t == s.target_m()) {
                (false, _) => "landing",
                (true, true) => "landing-farthest",
                (true, false) => "landing-nearest",
            };
            Ok(figure(
                name,
                format!("Position (as distance to the target) and speed against time near the target for the lightest and the heaviest load under the rule, {about}; dashed lines: the falling edges and the tolerance band."),
                svg,
            ))
        })
        .collect::<Result<Vec<_>, ReportError>>()?;
    Ok(section(PROGRAM_SECTIONS[2], blocks))
}

fn offsets_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let t = &i.spec.timing;
    let text = if t.scan_time_s > 0.0 {
        format!(
            "The PLC sees the rod once per scan of {}; where the first scan falls after the rising edge is unknown, so every check covered {} offsets over one period{}. {}",
            format_quantity(t.scan_time_s, Dim::Time),
            i.result.offsets(),
            i.result
                .bounded_text()
                .map_or(String::new(), |t| format!(" ({t})")),
            match t.switch_by {
                crate::simulate::SwitchBy::Scan => "Switched by the scan, the landing spreads by about the travel of one scan (speed × scan time), centred on the target by the leads.",
                crate::simulate::SwitchBy::Compare => "Switched by a compare output, the landing barely moves with the scan.",
            }
        )
    } else {
        "No scan time: the controller switches at the exact crossing (one offset).".into()
    };
    let about = move_about(i.spec, i.spec.target_m());
    Ok(section(
        PROGRAM_SECTIONS[3],
        vec![
            Block::Text(text),
            figure(
                "landing-offsets",
                format!("Final position − target of the lightest and the heaviest load against the offset of the first scan after the rising edge, {about}, under each physics (dashed: realistic physics); the tolerance band."),
                offsets_svg(&i.study.offsets, i.spec.tolerance_m, &about)?,
            ),
        ],
    ))
}

fn error_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let envelope = i.spec.mass_range();
    let ranged = i.spec.has_target_range();
    let scans = &i.study.scans;
    let (shown, all) = (scan_targets(i.spec).len(), i.spec.targets_m.len());
    let about = if shown < all {
        format!("{} ({shown} of the {all})", targets_about(i.spec))
    } else {
        targets_about(i.spec)
    };
    let svg = error_across_loads_svg(scans, envelope, i.spec.tolerance_m, &about)?;
    let rows = scans
        .iter()
        .flat_map(|s| {
            s.mass_kg.iter().zip(&s.error_m).map(move |(m, e)| {
                let inside = *m >= envelope.0 && *m <= envelope.1;
                let mut row = vec![s.direction.name().to_string()];
                if ranged {
                    row.push(len(s.target_m));
                }
                row.extend([
                    format_quantity(*m, Dim::Mass),
                    fmt_distance(*e),
                    if inside { "inside" } else { "outside" }.to_string(),
                ]);
                row
            })
        })
        .collect();
    let header: &[&str] = if ranged {
        &["direction", "target", "mass", "error", "envelope"]
    } else {
        &["direction", "mass", "error", "envelope"]
    };
    Ok(section(
        PROGRAM_SECTIONS[4],
        vec![
            figure(
                "error-across-loads",
                format!("Final position − target under the rule across the loads at the {about}, beyond the envelope's ends too (where the rule was not proven)."),
                svg,
            ),
            table(header, rows),
        ],
    ))
}

fn cycle_section(i: &ProgramInput) -> Result<Section, ReportError> {
    let t = &i.study.tolerance;
    let about = targets_about(i.spec);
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
                format!("The worst cycle time over the envelope ({about}) the search reaches at tighter and looser tolerances than the one asked (the whole search again at each), and the best known at each: a design that lands within a tighter tolerance lands within a looser one at the same cycle time. The search is multi-start but not proven global; where the two differ, it stopped in a slower design than one found at a tighter tolerance."),
                cycle_time_svg(t, i.spec.tolerance_m, &about)?,
            ),
            table(&["tolerance", "worst cycle time, searched", "best known"], rows),
        ],
    ))
}

/// A row of the per-point table (with the point's target for a target range).
fn point_row(c: &crate::control::Check, ranged: bool) -> Vec<String> {
    let mut row = vec![c.point.direction.name().to_string()];
    if ranged {
        row.push(len(c.point.target_m));
    }
    let range = |lo: f64, hi: f64| format!("{} .. {}", fmt_distance(lo), fmt_distance(hi));
    row.extend([
        format_quantity(c.point.mass_kg, Dim::Mass),
        if c.design_point {
            "design point"
        } else {
            "in between"
        }
        .to_string(),
        fmt_speed(c.runs.switch_off_speed_m_s),
        range(c.runs.error_min_m, c.runs.error_max_m),
        fmt_time(c.runs.cycle_time_s),
        fmt_pressure(c.runs.peak_pressure_pa),
        c.realistic.as_ref().map_or_else(
            || "not checked".into(),
            |o| range(o.error_min_m, o.error_max_m),
        ),
        c.realistic_peak_pa()
            .map_or_else(|| "not checked".into(), fmt_pressure),
    ]);
    row
}

fn points_section(i: &ProgramInput) -> Section {
    // A target column for a target range only (as the command line's table).
    let ranged = i.spec.has_target_range();
    let rows = i
        .result
        .checks
        .iter()
        .map(|c| point_row(c, ranged))
        .collect();
    let mut header = vec!["direction"];
    if ranged {
        header.push("target");
    }
    header.extend([
        "mass",
        "point",
        "speed at switch-off",
        "error over the scan offsets",
        "worst cycle time",
        "peak pressure",
        "error, realistic physics",
        "peak, realistic physics",
    ]);
    let between = if ranged {
        "a mass or a target between the design points; a return move's row names the target it comes back from"
    } else {
        "a mass between the design points"
    };
    section(
        PROGRAM_SECTIONS[6],
        vec![
            Block::Text(format!(
                "Every point checked under the rule, at the {} (in between: {between}).",
                targets_about(i.spec)
            )),
            table(&header, rows),
        ],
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
