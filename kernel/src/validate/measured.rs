//! Reader of a measured time series (SPEC §4 "Time series"): CSV text with a header row, a
//! `time_s` column and any subset of the other trace columns of [`TRACE_COLUMNS`].
//!
//! Rules, checked once here so that everything downstream may assume a clean series:
//! * the header must name `time_s`; every other column must be a trace column. An unknown
//!   column is an **error** naming it (a misspelt `velocity_ms` silently ignored would let
//!   `validate` pass on nothing); a column may appear only once;
//! * every time is a finite number, ≥ 0, strictly increasing (the row is named otherwise);
//! * a signal cell is a finite number, or empty: an empty cell means "not sampled at this
//!   time" (signals may be sampled on different instants); `NaN`, `inf` and text are errors
//!   naming the row and the column;
//! * at least 2 data rows, and at least one sample of at least one signal.
//!
//! Rows are counted as in a spreadsheet: the header is row 1, the first data row is row 2.
//! No I/O: the caller passes the file's text.

use crate::simulate::{TraceRow, TRACE_COLUMNS};

/// A signal of the model that a measured file may carry (every trace column but time).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Signal {
    /// Spool position `spool_position_m`, m.
    SpoolPosition,
    /// Rod position `position_m`, m.
    Position,
    /// Rod velocity `velocity_m_s`, m/s.
    Velocity,
    /// Chamber 1 pressure `p1_pa`, Pa.
    P1,
    /// Chamber 2 pressure `p2_pa`, Pa.
    P2,
    /// Friction force `friction_n`, N.
    Friction,
}

impl Signal {
    /// All signals, in trace-column order.
    pub(crate) const ALL: [Signal; 6] = [
        Signal::SpoolPosition,
        Signal::Position,
        Signal::Velocity,
        Signal::P1,
        Signal::P2,
        Signal::Friction,
    ];

    /// Column name (SPEC §4).
    pub fn column(self) -> &'static str {
        TRACE_COLUMNS[self as usize + 1]
    }

    pub(crate) fn from_column(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.column() == name)
    }

    /// The signal's value in a trace row.
    pub fn of(self, r: &TraceRow) -> f64 {
        match self {
            Self::SpoolPosition => r.spool_position_m,
            Self::Position => r.position_m,
            Self::Velocity => r.velocity_m_s,
            Self::P1 => r.p1_pa,
            Self::P2 => r.p2_pa,
            Self::Friction => r.friction_n,
        }
    }

    /// Resolution floor in SI units: a mean |value| at or below it counts as zero for RRMSE
    /// (the integrator's absolute tolerances, SPEC §1: 1e-9 m, 1e-9 m/s, 1 Pa; 1e-6 N).
    pub fn floor(self) -> f64 {
        match self {
            Self::SpoolPosition | Self::Position | Self::Velocity => 1e-9,
            Self::P1 | Self::P2 => 1.0,
            Self::Friction => 1e-6,
        }
    }
}

/// One measured signal: its samples as (time, value) pairs, time increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Which signal.
    pub signal: Signal,
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Sample values, SI.
    pub value: Vec<f64>,
}

/// A parsed measured series.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// Time of every data row, strictly increasing, s.
    pub time_s: Vec<f64>,
    /// The signals present, in file-column order.
    pub channels: Vec<Channel>,
}

impl Measured {
    /// Last time of the file, s.
    pub fn last_time(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0)
    }
}

/// What is wrong with a measured file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasuredError {
    /// The file is empty.
    #[error(
        "the file is empty: expected a CSV header with time_s and at least one of {}",
        signal_list()
    )]
    Empty,
    /// The CSV reader's error.
    #[error("CSV: {0}")]
    Csv(String),
    /// The header has no `time_s`.
    #[error("no time_s column in the header ({found}); a measured file needs time_s and at least one of {}", signal_list())]
    NoTime {
        /// The header as found.
        found: String,
    },
    /// The header has columns that are not signals.
    #[error("unknown column(s) {names}: allowed are time_s, {}", signal_list())]
    UnknownColumns {
        /// The unknown columns, listed.
        names: String,
    },
    /// A column appears twice.
    #[error("column {name} appears twice")]
    DuplicateColumn {
        /// The repeated column.
        name: String,
    },
    /// The header has no signal column.
    #[error(
        "no signal column besides time_s: add at least one of {}",
        signal_list()
    )]
    NoSignal,
    /// A row has the wrong number of fields.
    #[error("row {row}: expected {expected} fields as in the header, found {found}")]
    FieldCount {
        /// The line in the file (the header is line 1).
        row: usize,
        /// Fields expected (the header's).
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// A field is not a number.
    #[error("row {row}, column {column}: '{text}' is not a finite number")]
    NotANumber {
        /// The line in the file (the header is line 1).
        row: usize,
        /// The column.
        column: String,
        /// The field as given.
        text: String,
    },
    /// A value is outside what the signal can physically be.
    #[error("row {row}, column {column}: {text} is beyond any measurement (the magnitude of a value in SI units is at most {MAX_MEASURED_SI:e})")]
    Implausible {
        /// The line in the file (the header is line 1).
        row: usize,
        /// The column.
        column: String,
        /// The field as given.
        text: String,
    },
    /// A row has no time.
    #[error("row {row}, column time_s: a time is needed in every row")]
    MissingTime {
        /// The line in the file (the header is line 1).
        row: usize,
    },
    /// A time is negative.
    #[error("row {row}, column time_s: {time} s is negative (the run starts at 0)")]
    NegativeTime {
        /// The line in the file (the header is line 1).
        row: usize,
        /// The time, s.
        time: f64,
    },
    /// The times do not increase.
    #[error("row {row}, column time_s: {time} s is not after the previous row's {previous} s (time must increase strictly)")]
    Unsorted {
        /// The line in the file (the header is line 1).
        row: usize,
        /// Its time, s.
        time: f64,
        /// The previous row's time, s.
        previous: f64,
    },
    /// Too few rows to compare.
    #[error("only {rows} data row(s): at least 2 are needed")]
    TooFewRows {
        /// Rows read.
        rows: usize,
    },
    /// No sample of any signal.
    #[error("no samples: every signal cell is empty")]
    NoSamples,
}

fn signal_list() -> String {
    TRACE_COLUMNS[1..].join(", ")
}

/// The header's columns: that of `time_s`, and each signal's with its index; a column given
/// twice, an unknown column, no time or no signal refused.
fn columns(header: &[String]) -> Result<(usize, Vec<(usize, Signal)>), MeasuredError> {
    let mut time_col = None;
    let mut cols: Vec<(usize, Signal)> = Vec::new();
    let mut unknown = Vec::new();
    for (i, h) in header.iter().enumerate() {
        if h == "time_s" {
            if time_col.replace(i).is_some() {
                return Err(MeasuredError::DuplicateColumn { name: h.clone() });
            }
        } else if let Some(s) = Signal::from_column(h) {
            if cols.iter().any(|&(_, c)| c == s) {
                return Err(MeasuredError::DuplicateColumn { name: h.clone() });
            }
            cols.push((i, s));
        } else {
            unknown.push(format!("'{h}'"));
        }
    }
    let Some(time_col) = time_col else {
        let mut found = header.join(", ");
        if found.contains(';') || found.contains('\t') {
            found.push_str("; columns must be separated by commas");
        }
        return Err(MeasuredError::NoTime { found });
    };
    if !unknown.is_empty() {
        return Err(MeasuredError::UnknownColumns {
            names: unknown.join(", "),
        });
    }
    if cols.is_empty() {
        return Err(MeasuredError::NoSignal);
    }
    Ok((time_col, cols))
}

/// The time of data row `row` from its text: a number, at least 0, after the `previous` row's.
fn row_time(t_text: &str, row: usize, previous: Option<f64>) -> Result<f64, MeasuredError> {
    if t_text.is_empty() {
        return Err(MeasuredError::MissingTime { row });
    }
    let t = number(t_text, row, "time_s")?;
    if t < 0.0 {
        return Err(MeasuredError::NegativeTime { row, time: t });
    }
    if let Some(previous) = previous {
        if t <= previous {
            return Err(MeasuredError::Unsorted {
                row,
                time: t,
                previous,
            });
        }
    }
    Ok(t)
}

/// Parse a measured series from CSV text (rules in the module header).
pub fn parse_measured(text: &str) -> Result<Measured, MeasuredError> {
    if text.trim().is_empty() {
        return Err(MeasuredError::Empty);
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| MeasuredError::Csv(e.to_string()))?
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').to_string())
        .collect();
    let (time_col, cols) = columns(&header)?;
    let mut out = Measured {
        time_s: Vec::new(),
        channels: cols
            .iter()
            .map(|&(_, signal)| Channel {
                signal,
                time_s: Vec::new(),
                value: Vec::new(),
            })
            .collect(),
    };
    for (k, rec) in rdr.records().enumerate() {
        let row = k + 2;
        let rec = rec.map_err(|e| MeasuredError::Csv(format!("row {row}: {e}")))?;
        if rec.iter().all(|f| f.is_empty()) {
            continue; // blank line
        }
        if rec.len() != header.len() {
            return Err(MeasuredError::FieldCount {
                row,
                expected: header.len(),
                found: rec.len(),
            });
        }
        let t = row_time(&rec[time_col], row, out.time_s.last().copied())?;
        out.time_s.push(t);
        for (ch, &(i, s)) in out.channels.iter_mut().zip(&cols) {
            let f = &rec[i];
            if f.is_empty() {
                continue;
            }
            ch.time_s.push(t);
            ch.value.push(number(f, row, s.column())?);
        }
    }
    if out.time_s.len() < 2 {
        return Err(MeasuredError::TooFewRows {
            rows: out.time_s.len(),
        });
    }
    out.channels.retain(|c| !c.value.is_empty());
    if out.channels.is_empty() {
        return Err(MeasuredError::NoSamples);
    }
    Ok(out)
}

/// Largest magnitude of a measured value in SI units (1 TPa, 10⁹ km, 10¹² s): far beyond any
/// real signal, and small enough that the errors computed from it (squares, sums) stay finite.
pub const MAX_MEASURED_SI: f64 = 1e12;

fn number(text: &str, row: usize, column: &str) -> Result<f64, MeasuredError> {
    let v = text
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| MeasuredError::NotANumber {
            row,
            column: column.into(),
            text: text.into(),
        })?;
    if v.abs() > MAX_MEASURED_SI {
        return Err(MeasuredError::Implausible {
            row,
            column: column.into(),
            text: crate::units::shorten(text).into_owned(),
        });
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_subset_with_gaps() {
        let m = parse_measured("time_s,velocity_m_s,p2_pa\n0,0,\n0.1,0.5,1e6\n0.2,,2e6\n").unwrap();
        assert_eq!(m.time_s, vec![0.0, 0.1, 0.2]);
        assert_eq!(m.channels.len(), 2);
        assert_eq!(m.channels[0].signal, Signal::Velocity);
        assert_eq!(m.channels[0].value, vec![0.0, 0.5]);
        assert_eq!(m.channels[1].time_s, vec![0.1, 0.2]);
    }

    #[test]
    fn errors_name_the_problem() {
        let e = |t: &str| parse_measured(t).unwrap_err().to_string();
        assert!(e("").contains("empty"));
        assert!(e("t,position_m\n0,1\n1,2\n").contains("no time_s"));
        assert!(e("time_s,position_m,foo\n0,1,2\n1,2,3\n").contains("'foo'"));
        assert!(e("time_s,position_m\n0,1\n0,2\n").contains("row 3"));
        let nan = e("time_s,position_m\n0,1\n1,NaN\n");
        assert!(nan.contains("row 3") && nan.contains("position_m"), "{nan}");
        assert!(e("time_s,position_m\n0,1\n").contains("at least 2"));
        assert!(e("time_s\n0\n1\n").contains("no signal"));
        assert!(e("time_s,position_m\n0,1\n1\n").contains("row 3"));
    }
}
