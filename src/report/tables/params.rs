//! `advisor params`: every parameter with its unit, default, allowed range and meaning, then the
//! choices with their names.

use crate::params::PARAMS;
use crate::problem::{choice_names, Problem, CHOICE_KEYS};
use crate::units::format_quantity;
use std::fmt::Write;

/// One parameter as a row: name, SI unit, default (`None`: absent by default), allowed range
/// and meaning.
pub(crate) type ParamRow = (
    &'static str,
    &'static str,
    Option<f64>,
    String,
    &'static str,
);

/// Every parameter as a row, in the table's order (`advisor params`, Python's
/// `advisor.parameters()`).
pub fn param_rows() -> Vec<ParamRow> {
    PARAMS
        .iter()
        .map(|p| {
            (
                p.name,
                p.dim.si_unit(),
                p.default,
                p.bounds.describe(p.dim),
                p.doc,
            )
        })
        .collect()
}

/// `advisor params`: every parameter with unit, default and range.
pub fn params_table() -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<22} {:<10} {:<14} {:<34} meaning",
        "name", "unit", "default", "allowed"
    );
    for (p, (name, unit, default, allowed, doc)) in PARAMS.iter().zip(param_rows()) {
        let default = default.map_or("none".to_string(), |v| format_quantity(v, p.dim));
        let _ = writeln!(s, "{name:<22} {unit:<10} {default:<14} {allowed:<34} {doc}");
    }
    // The choices (every key of CHOICE_KEYS), with the default problem's value.
    let d = Problem::default();
    for key in CHOICE_KEYS {
        let (default, meaning) = match key {
            "response_model" => (d.response_model.name(), "spool response law"),
            "direction" => (d.direction.name(), "direction of motion"),
            "cavitation" => (
                d.cavitation.name(),
                "cavitation model below vapour_pressure (clamp: pressure floor; vapour: vapour fraction)",
            ),
            "physics" => (
                d.physics.name(),
                "preset applied first: realistic = vapour cavitation, entrained air, end stops",
            ),
            "method" => (d.method.name(), "integration method (rtol sets its accuracy)"),
            _ => ("", ""),
        };
        let names = choice_names(key).map_or(String::new(), |n| n.join(" | "));
        let _ = writeln!(
            s,
            "{key:<22} {:<10} {default:<14} {names:<34} {meaning}",
            ""
        );
    }
    s
}
