//! The pressures a rating needs, in words: each chamber's level at the falling edge, the rise
//! the braking adds above it, its highest pressure over the cycle and its stall level, and which
//! of them is its peak; the rating pressure over both (`crate::metrics::ChamberPeaks`). One
//! wording for the command line's tables, the design report and the explorer.

use crate::metrics::{litres_per_minute, Metrics, PeakSource};
use crate::units::{format_fixed, Dim};

/// `cap end (1)`, `rod end (2)`.
pub(crate) fn chamber_label(k: u8) -> &'static str {
    if k == 1 {
        "cap end (1)"
    } else {
        "rod end (2)"
    }
}

fn mpa(pa: f64) -> String {
    format_fixed(pa, Dim::Pressure)
}

/// The braking peak's origin after its value: `braking overpressure` or, where the braking adds
/// no rise, `the driving pressure at the falling edge, not a braking rise`.
pub(crate) fn braking_peak_note(m: &Metrics) -> &'static str {
    match m.peak_source {
        PeakSource::Driving => "the driving pressure at the falling edge, not a braking rise",
        _ => "braking overpressure",
    }
}

/// The cells of chamber `k`'s row: falling-edge level, braking rise (with its time), cycle peak
/// (with its time), stall level, and where its peak comes from.
pub(crate) fn chamber_cells(m: &Metrics, k: u8) -> [String; 5] {
    let c = m.chamber(k);
    let rise = if c.braking_overpressure_pa > 0.0 {
        format!(
            "+{} to {} at t = {:.4} s",
            mpa(c.braking_overpressure_pa),
            mpa(c.braking_peak_pa),
            c.braking_peak_time_s
        )
    } else {
        "none".to_string()
    };
    let supply = m
        .chamber_1
        .stall_pressure_pa
        .max(m.chamber_2.stall_pressure_pa);
    let stall = if c.stall_pressure_pa >= supply {
        format!("{} (supply)", mpa(c.stall_pressure_pa))
    } else {
        format!("{} (tank)", mpa(c.stall_pressure_pa))
    };
    [
        mpa(c.falling_edge_pressure_pa),
        rise,
        format!(
            "{} at t = {:.4} s",
            mpa(c.cycle_peak_pa),
            c.cycle_peak_time_s
        ),
        stall,
        c.peak_source.text().to_string(),
    ]
}

/// Chamber `k` in one line: `falling edge 2.460 MPa, braking +1.026 MPa to 3.486 MPa at t =
/// 0.2522 s, cycle peak 3.486 MPa at t = 0.2522 s, stall 0.000 MPa (tank): braking overpressure`.
pub(crate) fn chamber_line(m: &Metrics, k: u8) -> String {
    let [edge, rise, cycle, stall, source] = chamber_cells(m, k);
    format!("falling edge {edge}, braking {rise}, cycle peak {cycle}, stall {stall}: peak from {source}")
}

/// The rating pressure with its chamber and source: `6.300 MPa (rod end (2), the supply
/// pressure at a stall)`.
pub(crate) fn rating_text(m: &Metrics) -> String {
    format!(
        "{} ({}, {})",
        mpa(m.rating_pressure_pa),
        chamber_label(m.rating_chamber),
        m.rating_source.text()
    )
}

/// The required flow: `76.54 L/min`.
pub(crate) fn flow_text(q_m3_s: f64) -> String {
    format!("{:.2} L/min", litres_per_minute(q_m3_s))
}
