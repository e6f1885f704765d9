//! The JSON and CSV of `control` (and `optimize --objective cycle-time`): the rule file's keys,
//! then the results over the envelope and the scan offsets, with the controller, the limits
//! used and what would work in words. Sentences that name a setting are worded through a
//! [`Spelling`] (`⟨switch_by=compare⟩` is the setting as each door writes it); the JSON every
//! door returns uses the library's own ([`crate::spelling::Plain`]).

use crate::control::rule_file::RuleFile;
use crate::control::{self, ControlResult, ControlSpec};
use crate::optimize::bounds_active;
use crate::optimize::robust::{fragility_neighbourhood, fragility_steps};
use crate::problem::fill;
use crate::simulate::{Controller, SwitchBy};
use crate::spelling::{Describe, Plain, Spelling};
use crate::units::{format_quantity, Dim};
use serde_json::{json, Value};

/// The JSON of one physics' runs over the scan offsets.
pub(crate) fn offset_json(r: &control::OffsetRuns) -> Value {
    json!({
        "physics": r.physics.name(),
        "offsets": r.offsets,
        "simulated": r.simulated,
        "bound_m": r.bound_m,
        "error_min_m": r.error_min_m,
        "error_max_m": r.error_max_m,
        "largest_gap_m": r.largest_gap_m,
        "cycle_time_s": r.cycle_time_s,
        "peak_pressure_pa": r.peak_pressure_pa,
        "switch_off_speed_m_s": r.switch_off_speed_m_s,
    })
}

/// The JSON of `control`: the rule file's keys, then the results.
pub(crate) fn control_json(spec: &ControlSpec, r: &ControlResult, file: &RuleFile) -> Value {
    let mut v = serde_json::to_value(file).unwrap_or(Value::Null);
    let checks: Vec<Value> = r
        .checks
        .iter()
        .map(|c| {
            json!({
                "mass_kg": c.point.mass_kg,
                "direction": c.point.direction,
                "start_m": spec.move_at(&c.point).0,
                "target_m": spec.move_at(&c.point).1,
                "parameters": control::corner_values(spec, c.point.corner)
                    .into_iter()
                    .map(|(k, v)| (k, json!(v)))
                    .collect::<serde_json::Map<String, Value>>(),
                "design_point": c.design_point,
                "switch_off_speed_m_s": c.metrics.switch_off_speed_m_s.abs(),
                "switch_off_time_s": c.metrics.switch_off_time_s,
                "final_position_m": c.metrics.final_position_m,
                "error_m": c.error_m,
                "error_min_m": c.runs.error_min_m,
                "error_max_m": c.runs.error_max_m,
                "offsets": c.runs.offsets,
                "simulated": c.runs.simulated,
                "bound_m": c.runs.bound_m,
                "largest_gap_m": c.runs.largest_gap_m,
                "cycle_time_s": c.runs.cycle_time_s,
                "peak_pressure_pa": c.runs.peak_pressure_pa,
                "realistic_peak_pressure_pa": c.realistic_peak_pa(),
                "realistic": c.realistic.as_ref().map(offset_json),
                "stroke_margin_m": c.metrics.stroke_margin_m,
            })
        })
        .collect();
    let worst = r.worst_error_m();
    let [throttle_a, throttle_b] = file.design.throttle_statements();
    v["throttles"] = json!({"a": throttle_a, "b": throttle_b});
    v["results"] = json!({
        "feasible": r.feasible,
        "worst_cycle_time_s": r.worst_cycle_time_s(),
        "worst_realistic_cycle_time_s": r.worst_realistic_cycle_time_s(),
        "worst_error_m": worst,
        "tolerance_margin_m": spec.tolerance_m - worst,
        "constant_lead_enough": r.constant_lead_enough,
        "realistic_check": real_check_text(spec, r),
        "offsets": r.offsets(),
        "limits": r.limits,
        "active_limits": active_limits(spec, r, &Plain),
        "switching": switching_text(spec, r, &Plain),
        "fragility": r.fragility,
        "fragility_text": fragility_text(spec, r),
        "evaluations": r.evaluations,
        "simulations": r.simulations,
        "simulations_by_step": r.counts,
        "targets_m": spec.targets_m,
        "braking_position": r.positions.iter().map(|(d, p)| json!({
            "direction": d, "check": p
        })).collect::<Vec<_>>(),
        "points": checks,
        "failures": r.check_failures.iter().map(|(p, e)| json!({
            "mass_kg": p.mass_kg, "direction": p.direction, "error": e.to_string()
        })).collect::<Vec<_>>(),
    });
    v
}

/// The simulations in words, with each step's: `9624 simulations (search 6886, relanding 18,
/// proof 2720 branched from 16 approaches, fragility 0)`.
pub(crate) fn simulations_text(r: &ControlResult) -> String {
    let c = &r.counts;
    let from = if c.proof_approaches > 0 {
        format!(" branched from {} approaches", c.proof_approaches)
    } else {
        String::new()
    };
    format!(
        "{} simulations (search {}, relanding {}, proof {}{from}, fragility {}, braking position {})",
        r.simulations, c.search, c.relanding, c.proof, c.fragility, c.position
    )
}

/// The controller in words: `1 ms scan, I/O delay 0 s, switched by scan`.
pub(crate) fn controller_text(t: &Controller) -> String {
    let time = |x: f64| format_quantity(x, Dim::Time);
    let task = if t.scan_time_s > 0.0 {
        format!("PLC task {}", time(t.scan_time_s))
    } else {
        "ideal controller (no scan)".into()
    };
    let how = match t.switch_by {
        SwitchBy::Scan => "switched by the block's output at the first scan where the rule holds",
        SwitchBy::Compare => {
            "switched by a compare output at the position the block wrote, independent of the scan"
        }
    };
    format!("{task}, I/O delay {}, {how}", time(t.io_delay_s))
}

/// The active limits in words (those whose use is [`control::ACTIVE_LIMIT_USE`] or more), and
/// the design variables at a bound of their search box.
pub(crate) fn active_limits(
    spec: &ControlSpec,
    r: &ControlResult,
    spelling: &dyn Spelling,
) -> Vec<String> {
    let len = |x: f64| format_quantity(x, Dim::Length);
    r.limits
        .uses
        .iter()
        .filter(|u| u.active)
        .map(|u| match u.name {
            "tolerance" => {
                let scan = if r.limits.scan_spread_m > 0.0 {
                    format!(
                        " at this scan time (the scan spreads the landing by ±{} of the ±{})",
                        len(r.limits.scan_spread_m),
                        len(spec.tolerance_m)
                    )
                } else {
                    String::new()
                };
                let oil = if r.limits.tolerance_binds_realistic {
                    ", through real oil (the landing with realistic physics)"
                } else {
                    ""
                };
                format!("the tolerance{scan}{oil}")
            }
            "pmax" => "pmax".into(),
            "stroke margin" => "the stroke margin".into(),
            "real-oil peak" => "real oil (the peak with realistic physics)".into(),
            other => other.into(),
        })
        .chain(
            bounds_active(&r.best.design, &spec.space)
                .iter()
                .map(|b| b.describe(spelling)),
        )
        .collect()
}

/// Whether scan switching suffices for this tolerance, or what would: the largest scan time at
/// the answer's speed, the tolerance needed at this scan time, compare switching.
pub(crate) fn switching_text(
    spec: &ControlSpec,
    r: &ControlResult,
    spelling: &dyn Spelling,
) -> String {
    fill(&switching_template(spec, r), spelling)
}

fn switching_template(spec: &ControlSpec, r: &ControlResult) -> String {
    let l = &r.limits;
    let len = |x: f64| format_quantity(x, Dim::Length);
    let time = |x: f64| format_quantity(x, Dim::Time);
    let t = &spec.timing;
    if t.switch_by == SwitchBy::Compare {
        return format!(
            "compare switching: the landing does not spread with the scan; the rule's own error is ±{} at {:.4} m/s; switched by the scan of {} this design would need a tolerance of ±{}",
            len(l.fit_error_m),
            l.speed_m_s,
            time(t.scan_time_s),
            len(l.tolerance_needed_m)
        );
    }
    let largest = l.largest_scan_time_s.map_or("no scan time".into(), |s| {
        format!("a task of up to {}", time(s))
    });
    if r.feasible && l.scan_suffices {
        format!(
            "scan switching suffices: at {:.4} m/s the {} scan spreads the landing by ±{}, the rule's own error is ±{} (tolerance ±{}); this design would take {}; ⟨switch_by=compare⟩ removes the scan's spread",
            l.speed_m_s,
            time(t.scan_time_s),
            len(l.scan_spread_m),
            len(l.fit_error_m),
            len(spec.tolerance_m),
            largest
        )
    } else {
        format!(
            "at the closest design's {:.4} m/s the {} scan spreads the landing by ±{} beside the rule's own error ±{}: scan switching needs a tolerance of ±{} at this scan time, or {} for ±{}; or switch by compare (⟨switch_by=compare⟩)",
            l.speed_m_s,
            time(t.scan_time_s),
            len(l.scan_spread_m),
            len(l.fit_error_m),
            len(l.tolerance_needed_m),
            largest,
            len(spec.tolerance_m)
        )
    }
}

/// The CSV of `--out FILE.csv`: one row per design value, table point and checked point.
pub(crate) fn control_csv(spec: &ControlSpec, r: &ControlResult) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "kind",
        "direction",
        "mass_kg",
        "speed_m_s",
        "lead_m",
        "final_position_m",
        "error_m",
        "cycle_time_s",
        "peak_pressure_pa",
        "realistic_peak_pressure_pa",
        "name",
        "value",
    ])?;
    let d = &r.best.design;
    let opt = |x: Option<f64>| x.map_or("none".to_string(), |x| x.to_string());
    for (name, value) in [
        ("opening_m", d.opening_m.to_string()),
        ("response_time_s", d.response_time_s.to_string()),
        ("throttle_a_m2", opt(d.throttle_a_m2)),
        ("throttle_b_m2", opt(d.throttle_b_m2)),
        ("from_m", spec.from_m.to_string()),
        ("target_m", spec.target_m().to_string()),
        ("tolerance_m", spec.tolerance_m.to_string()),
    ]
    .into_iter()
    .chain(spec.has_target_range().then(|| {
        let t: Vec<String> = spec.targets_m.iter().map(f64::to_string).collect();
        ("targets_m", t.join(" "))
    })) {
        w.write_record(["design", "", "", "", "", "", "", "", "", "", name, &value])?;
    }
    for (dir, rule) in &r.best.rules {
        for (v, l) in rule.speeds_m_s.iter().zip(&rule.leads_m) {
            w.write_record([
                "rule",
                dir.name(),
                "",
                &v.to_string(),
                &l.to_string(),
                "",
                "",
                "",
                "",
                "",
                "",
                "",
            ])?;
        }
    }
    for c in &r.checks {
        let rule = r.best.rule(c.point.direction);
        let speed = c.metrics.switch_off_speed_m_s.abs();
        w.write_record([
            "point",
            c.point.direction.name(),
            &c.point.mass_kg.to_string(),
            &speed.to_string(),
            &rule.map_or(String::new(), |r| r.lead(speed).to_string()),
            &c.metrics.final_position_m.to_string(),
            &c.error_m.to_string(),
            &c.metrics.cycle_time_s.to_string(),
            &c.metrics.peak_pressure_pa.to_string(),
            &c.realistic_peak_pa()
                .map_or(String::new(), |p| p.to_string()),
            "",
            "",
        ])?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// Which parameter set a point is at: `nominal`, or each uncertain parameter's end
/// (`pump_pressure 6.615 MPa`).
pub(crate) fn corner_label(spec: &ControlSpec, corner: Option<u32>) -> String {
    if corner.is_none() {
        return "nominal".into();
    }
    control::corner_values(spec, corner)
        .iter()
        .zip(&spec.uncertain)
        .map(|((name, v), u)| format!("{name} {}", format_quantity(*v, u.dim())))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What the real-oil check did: on (and whether every realistic peak met pmax and every
/// realistic landing the tolerance), waived, or not applicable (the physics is realistic
/// already).
pub(crate) fn real_check_text(spec: &ControlSpec, r: &ControlResult) -> String {
    let pmax = format_quantity(spec.pmax_pa, Dim::Pressure);
    if !spec.realistic_check {
        return "waived (--allow-cavitation): realistic-physics peaks and landings not checked"
            .into();
    }
    let real: Vec<&control::OffsetRuns> = r
        .checks
        .iter()
        .filter_map(|c| c.realistic.as_ref())
        .collect();
    if real.is_empty() && r.checks.iter().all(|c| c.real_failure.is_none()) {
        return "not needed (the physics is realistic already)".into();
    }
    let peak = real.iter().map(|o| o.peak_pressure_pa).fold(0.0, f64::max);
    let error = real
        .iter()
        .map(|o| o.worst_error_m().abs())
        .fold(0.0, f64::max);
    let failed = r.checks.iter().any(|c| c.real_failure.is_some());
    format!(
        "on: with realistic physics (cavitating oil, air, end stops) the highest peak is {} {} pmax {}, the largest landing error {} {} the tolerance ±{}{}",
        format_quantity(peak, Dim::Pressure),
        if peak <= spec.pmax_pa { "<=" } else { ">" },
        pmax,
        format_quantity(error, Dim::Length),
        if error <= spec.tolerance_m { "within" } else { "OUTSIDE" },
        format_quantity(spec.tolerance_m, Dim::Length),
        if failed {
            "; a realistic run failed"
        } else {
            ""
        }
    )
}

/// The constant lead of each direction, m (the rule's one table point).
pub(crate) fn constant_leads(r: &ControlResult) -> Vec<(crate::problem::Direction, f64)> {
    r.best
        .rules
        .iter()
        .map(|(d, rule)| (*d, rule.leads_m.first().copied().unwrap_or(0.0)))
        .collect()
}

/// The `advisor control` command line of the same problem: what to run to compare.
pub(crate) fn control_command(spec: &ControlSpec) -> String {
    let len = |x: f64| format_quantity(x, Dim::Length).replace(' ', "");
    let masses: Vec<String> = spec
        .masses_kg
        .iter()
        .map(|m| format_quantity(*m, Dim::Mass).replace(' ', ""))
        .collect();
    let directions: Vec<&str> = spec.directions.iter().map(|d| d.name()).collect();
    let time = |x: f64| format_quantity(x, Dim::Time).replace(' ', "");
    let t = &spec.timing;
    let delay = if t.io_delay_s > 0.0 {
        format!(" --io-delay {}", time(t.io_delay_s))
    } else {
        String::new()
    };
    let targets: Vec<String> = spec.targets_m.iter().map(|&t| len(t)).collect();
    format!(
        "advisor control --from {} --target {} --pmax {} --tolerance {} --mass {} --direction {} --scan-time {}{delay} --switch-by {}",
        len(spec.from_m),
        targets.join(","),
        format_quantity(spec.pmax_pa, Dim::Pressure).replace(' ', ""),
        len(spec.tolerance_m),
        masses.join(","),
        directions.join(","),
        time(t.scan_time_s),
        t.switch_by.name()
    )
}

/// What the comparison with `control` says.
pub(crate) const COMPARE_WHY: &str = "designs a speed -> lead table for the same move and envelope: the table follows the run-out as it changes with the load, so it may allow a faster design than one lead";

/// The JSON of cycle-time: `control`'s keys (design, rule, per-point results) and the constant
/// leads, the objective and the comparison.
pub(crate) fn cycle_time_json(spec: &ControlSpec, r: &ControlResult, file: &RuleFile) -> Value {
    let mut v = control_json(spec, r, file);
    v["objective"] = json!("cycle-time");
    v["constant_leads"] = constant_leads(r)
        .into_iter()
        .map(|(d, lead_m)| json!({"direction": d, "lead_m": lead_m}))
        .collect();
    v["compare"] = json!({"command": control_command(spec), "why": COMPARE_WHY});
    v
}

/// The fragility of a control answer on its objective, in one sentence (`None` without one):
/// how far the fragility's neighbourhood ([`fragility_neighbourhood`]) moves the worst cycle time and the landing under the
/// same rule.
pub(crate) fn fragility_text(spec: &ControlSpec, r: &ControlResult) -> Option<String> {
    let f = r.fragility.as_ref()?;
    Some(format!(
        "fragility ({}, the same rule, one scan offset): worst cycle time {:.4} s, worst in the neighbourhood {:.4} s (spread {:.4} s, {:.1} %), landing error up to {:.4} mm of the ±{:.4} mm tolerance{}",
        fragility_neighbourhood(),
        f.cycle_time_s,
        f.worst_cycle_time_s,
        f.cycle_time_spread_s,
        100.0 * f.cycle_time_spread_s / f.cycle_time_s,
        f.worst_error_m * 1e3,
        spec.tolerance_m * 1e3,
        if f.failed > 0 {
            format!(", {} of {} neighbours failed", f.failed, f.neighbours)
        } else if f.worst_error_m > spec.tolerance_m {
            format!(
                ": outside it, so hold the valve settings closer than {}",
                fragility_steps().0
            )
        } else {
            String::new()
        }
    ))
}
