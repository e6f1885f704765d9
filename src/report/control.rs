//! The control-program settings ([`crate::analysis::control`]) as files for a control program:
//! CSV with a header ([`CONTROL_COLUMNS`]) or JSON with the design and what the lead means.

use crate::analysis::control::ControlTable;
use serde_json::json;

/// CSV columns of [`to_csv`], in order.
pub const CONTROL_COLUMNS: [&str; 9] = [
    "opening_m",
    "steady_speed_m_s",
    "mass_kg",
    "switch_off_lead_m",
    "lead_mass_minus_10_m",
    "lead_mass_plus_10_m",
    "lead_spread_m",
    "stopping_distance_m",
    "braking_time_s",
];

/// CSV with the header [`CONTROL_COLUMNS`]; an empty field where a run failed.
pub fn to_csv(table: &ControlTable) -> String {
    let mut s = CONTROL_COLUMNS.join(",");
    s.push('\n');
    let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
    for r in &table.rows {
        let fields = [
            format!("{}", r.opening_m),
            f(r.steady_speed_m_s),
            format!("{}", r.mass_kg),
            f(r.switch_off_lead_m),
            f(r.lead_mass_minus_10_m),
            f(r.lead_mass_plus_10_m),
            f(r.lead_spread_m),
            f(r.stopping_distance_m),
            f(r.braking_time_s),
        ];
        s.push_str(&fields.join(","));
        s.push('\n');
    }
    s
}

/// JSON: the design, what the lead means, and the rows.
pub fn to_json(table: &ControlTable) -> serde_json::Value {
    json!({
        "design": table.design,
        "response_model": table.response_model,
        "direction": table.direction,
        "meaning": "switch the valve off switch_off_lead_m before the target position; the rod then stops on target (lead = |stopping distance from the falling edge|); lead_mass_minus_10_m / lead_mass_plus_10_m: the same at mass -10 % / +10 %",
        "rows": table.rows,
    })
}
