//! `advisor control` and `advisor optimize --objective cycle-time` as text: the move and the
//! PLC's timing, the design, the rule (a speed → lead table, or one constant lead per
//! direction), every point checked under the rule as the PLC applies it (the landing's range
//! over the scan offsets, the cycle time and the peak, with realistic physics beside), the
//! real-oil check, the limits used, the advice on the switching and the summary.

use crate::contract::control::{
    active_limits, constant_leads, control_command, controller_text, corner_label, fragility_text,
    real_check_text, switching_text, COMPARE_WHY,
};
use crate::control::{ControlResult, ControlSpec, OffsetRuns};
use crate::optimize::Var;
use crate::problem::{Problem, ProblemIdentity};
use crate::report::design::fmt_throttle;
use crate::spelling::Spelling;
use crate::units::{format_fixed, format_quantity, Dim};
use std::fmt::Write;

/// What a move's table shows: the problem and where it came from, the request's spec, the
/// result and its warnings.
pub struct MoveView<'a> {
    /// The problem the move runs on.
    pub problem: &'a Problem,
    /// Where the problem came from and its fingerprint.
    pub identity: &'a ProblemIdentity,
    /// The move asked for.
    pub spec: &'a ControlSpec,
    /// The control result.
    pub result: &'a ControlResult,
    /// The answer's warnings.
    pub warnings: &'a [String],
    /// What else the answer says: how its peak moves with the braking position.
    pub notes: &'a [String],
}

/// `advisor control`: the move, the design, the rule tables, every point checked under the rule,
/// the summary and the warnings.
pub fn move_table(view: &MoveView, spelling: &dyn Spelling) -> String {
    let r = view.result;
    let mut s = table_head("advisor control", view);
    for (dir, rule) in &r.best.rules {
        let _ = writeln!(
            s,
            "switch-off rule, {} (switch off when the distance to go <= lead at the measured speed):",
            dir.name()
        );
        let _ = writeln!(s, "  {:>12}  {:>10}", "speed m/s", "lead mm");
        for (v, l) in rule.speeds_m_s.iter().zip(&rule.leads_m) {
            let _ = writeln!(s, "  {v:>12.4}  {:>10.3}", l * 1e3);
        }
    }
    let _ = writeln!(
        s,
        "a constant lead per direction {} enough",
        if r.constant_lead_enough {
            "would be"
        } else {
            "would not be"
        }
    );
    table_checks(&mut s, view.spec, r, spelling);
    table_warnings(&mut s, view);
    s
}

/// The warnings and the notes of a move's answer, one a line under each heading (nothing
/// without any).
fn table_warnings(s: &mut String, view: &MoveView) {
    for (head, lines) in [("warnings", view.warnings), ("notes", view.notes)] {
        if !lines.is_empty() {
            let _ = writeln!(s, "{head}:");
            for w in lines {
                let _ = writeln!(s, "  - {w}");
            }
        }
    }
}

/// The first lines of a move's table: the move, the physics, the problem and the design.
fn table_head(title: &str, view: &MoveView) -> String {
    let (p, spec, r) = (view.problem, view.spec, view.result);
    let mut s = String::new();
    let len = |x: f64| format_quantity(x, Dim::Length);
    let (lo, hi) = spec.mass_range();
    let _ = writeln!(
        s,
        "{title}: move {} -> {}, tolerance ±{}, pmax {}, masses {} .. {} ({} points), {}",
        len(spec.from_m),
        spec.targets_text(),
        len(spec.tolerance_m),
        format_quantity(spec.pmax_pa, Dim::Pressure),
        format_quantity(lo, Dim::Mass),
        format_quantity(hi, Dim::Mass),
        spec.masses_kg.len(),
        spec.directions
            .iter()
            .map(|d| d.name())
            .collect::<Vec<_>>()
            .join(" + ")
    );
    let _ = writeln!(s, "physics: {}", p.physics_summary());
    let _ = writeln!(s, "{}", view.identity.summary());
    let _ = writeln!(s, "controller: {}", controller_text(&spec.timing));
    if !spec.uncertain.is_empty() {
        let boxes: Vec<String> = spec.uncertain.iter().map(|u| u.span_text()).collect();
        let _ = writeln!(
            s,
            "uncertain: {} (every point at the nominal values and at every corner)",
            boxes.join(", ")
        );
    }
    let d = &r.best.design;
    let area = |var: Var, x: Option<f64>| fmt_throttle(x, spec.space.box_top(var));
    let _ = writeln!(s, "design:");
    let _ = writeln!(s, "  opening                {}", len(d.opening_m));
    let _ = writeln!(
        s,
        "  response time          {}",
        format_quantity(d.response_time_s, Dim::Time)
    );
    let _ = writeln!(
        s,
        "  throttle A / B         {} / {}",
        area(Var::ThrottleA, d.throttle_a_m2),
        area(Var::ThrottleB, d.throttle_b_m2)
    );
    let law = crate::model::valve::SpoolLaw::of(&d.apply(p));
    if let Some(m) = crate::duty::metering_text(&law) {
        let _ = writeln!(s, "  metering               {m}");
    }
    s
}

/// The last lines of a move's table: every point simulated under the rule, and the summary.
fn table_checks(s: &mut String, spec: &ControlSpec, r: &ControlResult, spelling: &dyn Spelling) {
    check_rows(s, spec, r);
    summary_lines(s, spec, r, spelling);
}

/// The heading of the checked points: the offsets and the largest gap between them, and the
/// columns (the target's for a target range, the realistic runs' when checked).
fn check_header(s: &mut String, r: &ControlResult, ranged: bool, real: bool) {
    let n = r.offsets();
    let gap = format_quantity(r.largest_gap_m(), Dim::Length);
    // A bounded proof says how many offsets it ran and how far the others may lie.
    let bounded = r.bounded_text().map_or(String::new(), |t| format!("{t}; "));
    let _ = writeln!(
        s,
        "checked under the rule as the PLC applies it, at {n} scan offset{} per point ({bounded}the landing moves by at most {gap} between neighbouring offsets; * = a mass {}between the design points):",
        if n == 1 { "" } else { "s" },
        if ranged { "or a target " } else { "" }
    );
    let _ = write!(
        s,
        "  {:<8} {:>8} {:>10} {:>20} {:>8} {:>9}",
        "dir", "mass kg", "speed m/s", "error mm min..max", "cycle s", "peak MPa"
    );
    if ranged {
        let _ = write!(s, " {:>10}", "target mm");
    }
    if real {
        let _ = write!(
            s,
            " | {:>20} {:>8} {:>9}",
            "real: error mm", "cycle s", "peak MPa"
        );
    }
}

/// Every point simulated under the rule: its direction, mass, speed, landing range over the
/// offsets, cycle time and peak (with realistic physics beside, when checked).
fn check_rows(s: &mut String, spec: &ControlSpec, r: &ControlResult) {
    // A target column only for a target range, so that one target's table stays as it was.
    let ranged = spec.has_target_range();
    let real = r
        .checks
        .iter()
        .any(|c| c.realistic.is_some() || c.real_failure.is_some());
    check_header(s, r, ranged, real);
    s.push('\n');
    let range =
        |o: &OffsetRuns| format!("{:+.4} .. {:+.4}", o.error_min_m * 1e3, o.error_max_m * 1e3);
    // By direction (in the order asked), then by mass: the checks come design points first.
    let mut rows: Vec<_> = r.checks.iter().collect();
    let dir = |d| spec.directions.iter().position(|x| *x == d);
    rows.sort_by(|a, b| {
        dir(a.point.direction)
            .cmp(&dir(b.point.direction))
            .then(a.point.mass_kg.total_cmp(&b.point.mass_kg))
            .then(a.point.target_m.total_cmp(&b.point.target_m))
    });
    for c in rows {
        let _ = write!(
            s,
            "  {:<8} {:>7.1}{} {:>10.4} {:>20} {:>8.4} {:>9.3}",
            c.point.direction.name(),
            c.point.mass_kg,
            if c.design_point { " " } else { "*" },
            c.runs.switch_off_speed_m_s,
            range(&c.runs),
            c.runs.cycle_time_s,
            c.runs.peak_pressure_pa / 1e6,
        );
        if ranged {
            let _ = write!(s, " {:>10.1}", c.point.target_m * 1e3);
        }
        if real {
            match (&c.realistic, &c.real_failure) {
                (Some(o), _) => {
                    let _ = write!(
                        s,
                        " | {:>20} {:>8.4} {:>9.3}",
                        range(o),
                        o.cycle_time_s,
                        o.peak_pressure_pa / 1e6
                    );
                }
                (None, _) => s.push_str(" | failed"),
            }
        }
        s.push('\n');
        if !spec.uncertain.is_empty() {
            s.pop();
            let _ = writeln!(s, "  {}", corner_label(spec, c.point.corner));
        }
    }
}

/// The real-oil check, the limits used and active, the switching advice, the worst cycle time
/// and landing, and the fragility.
fn summary_lines(s: &mut String, spec: &ControlSpec, r: &ControlResult, spelling: &dyn Spelling) {
    let _ = writeln!(s, "real-oil check: {}", real_check_text(spec, r));
    for (pt, e) in &r.check_failures {
        let _ = writeln!(
            s,
            "  {} {:.1} kg failed: {e}",
            pt.direction.name(),
            pt.mass_kg
        );
    }
    let uses: Vec<String> = r
        .limits
        .uses
        .iter()
        .map(|u| format!("{} {:.0} %", u.name, 100.0 * u.used))
        .collect();
    let active = active_limits(spec, r, spelling);
    let _ = writeln!(
        s,
        "limits used: {}; active: {}",
        uses.join(", "),
        if active.is_empty() {
            "none".to_string()
        } else {
            active.join(", ")
        }
    );
    let _ = writeln!(s, "switching: {}", switching_text(spec, r, spelling));
    let worst = r.worst_error_m();
    let real_cycle = r.worst_realistic_cycle_time_s().map_or(String::new(), |c| {
        format!(" ({} with realistic physics)", format_fixed(c, Dim::Time))
    });
    let _ = writeln!(
        s,
        "worst cycle time {}{real_cycle}; worst positioning error {:.4} mm, margin to the tolerance {:.4} mm; {} design evaluations, {}",
        format_fixed(r.worst_cycle_time_s(), Dim::Time),
        worst * 1e3,
        (spec.tolerance_m - worst) * 1e3,
        r.evaluations,
        crate::contract::control::simulations_text(r)
    );
    if let Some(f) = fragility_text(spec, r) {
        let _ = writeln!(s, "{f}");
    }
}

/// `advisor optimize --objective cycle-time`: the move, the design, the constant leads, every
/// point checked and the summary, and the `control` command of the same problem to compare.
pub fn cycle_time_table(view: &MoveView, spelling: &dyn Spelling) -> String {
    let (spec, r) = (view.spec, view.result);
    let mut s = table_head("advisor optimize --objective cycle-time", view);
    let _ = writeln!(
        s,
        "switch-off rule: one constant lead per direction (switch off when the distance to go <= lead, whatever the speed):"
    );
    for (d, lead) in constant_leads(r) {
        let _ = writeln!(s, "  {:<8} {}", d.name(), format_fixed(lead, Dim::Length));
    }
    table_checks(&mut s, spec, r, spelling);
    let _ = writeln!(s, "compare: `{}` {COMPARE_WHY}", control_command(spec));
    table_warnings(&mut s, view);
    s
}
