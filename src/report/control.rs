//! The control-program settings ([`crate::analysis::control`]) as files for a control program:
//! CSV with a header ([`CONTROL_COLUMNS`]) or JSON with the design and what the lead means.

use crate::analysis::control::ControlTable;
use serde_json::json;

/// CSV columns of `to_csv`, in order.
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

/// A number as Rust prints it (shortest text that reads back, `47` not `47.0`), empty when
/// absent: the cells of the control CSV.
fn cell<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&v.map_or(String::new(), |v| format!("{v}")))
}

/// One row of the control CSV, in the order of [`CONTROL_COLUMNS`] (the field names).
#[derive(serde::Serialize)]
struct CsvRow {
    #[serde(serialize_with = "cell")]
    opening_m: Option<f64>,
    #[serde(serialize_with = "cell")]
    steady_speed_m_s: Option<f64>,
    #[serde(serialize_with = "cell")]
    mass_kg: Option<f64>,
    #[serde(serialize_with = "cell")]
    switch_off_lead_m: Option<f64>,
    #[serde(serialize_with = "cell")]
    lead_mass_minus_10_m: Option<f64>,
    #[serde(serialize_with = "cell")]
    lead_mass_plus_10_m: Option<f64>,
    #[serde(serialize_with = "cell")]
    lead_spread_m: Option<f64>,
    #[serde(serialize_with = "cell")]
    stopping_distance_m: Option<f64>,
    #[serde(serialize_with = "cell")]
    braking_time_s: Option<f64>,
}

/// CSV with the header [`CONTROL_COLUMNS`]; an empty field where a run failed.
pub(crate) fn to_csv(table: &ControlTable) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    if table.rows.is_empty() {
        // serde writes the header with the first row; a table without rows still has one
        let _ = w.write_record(CONTROL_COLUMNS);
    }
    for r in &table.rows {
        // Writing to memory cannot fail.
        let _ = w.serialize(CsvRow {
            opening_m: Some(r.opening_m),
            steady_speed_m_s: r.steady_speed_m_s,
            mass_kg: Some(r.mass_kg),
            switch_off_lead_m: r.switch_off_lead_m,
            lead_mass_minus_10_m: r.lead_mass_minus_10_m,
            lead_mass_plus_10_m: r.lead_mass_plus_10_m,
            lead_spread_m: r.lead_spread_m,
            stopping_distance_m: r.stopping_distance_m,
            braking_time_s: r.braking_time_s,
        });
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// JSON: the design, what the lead means, and the rows.
pub(crate) fn to_json(table: &ControlTable) -> serde_json::Value {
    json!({
        "design": table.design,
        "response_model": table.response_model,
        "direction": table.direction,
        "meaning": "switch the valve off switch_off_lead_m before the target position; the rod then stops on target (lead = |stopping distance from the falling edge|); lead_mass_minus_10_m / lead_mass_plus_10_m: the same at mass -10 % / +10 %",
        "rows": table.rows,
    })
}
