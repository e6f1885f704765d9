//! The bytes of a sweep: one [`Row`] as a CSV line or a JSON-lines object, and [`RowWriter`],
//! the [`RowSink`] that streams them to any `Write`, whole or as one shard's part file.
//!
//! * CSV: a header (varied inputs, [`METRIC_COLUMNS`], `warnings` joined by "; ", `error`),
//!   fields quoted only when they hold `,`, `"`, CR or LF (RFC 4180 doubling of `"`); an absent
//!   value is an empty cell, an absent optional input `none`.
//! * JSON lines: one object per point and line, keys in column order; `warnings` an array of
//!   sentences and `diagnostics` their typed form, `error` a string or null, absent metrics
//!   null.
//!
//! The warnings' sentences name settings in the writer's [`Spelling`] (the binary's flags).
//!
//! One formatter for both the unsharded sweep and the shards: a part's record is the unsharded
//! line with its global index put in front ([`super::shard::tag`]), so that `advisor merge`
//! can give back the unsharded bytes exactly by taking it off again.

use super::shard::{self, PartHeader};
use super::{metric_values, Row, RowSink, METRIC_COLUMNS};
use crate::spelling::{diagnostics, sentences, Spelling};
use std::io::Write;

/// How rows are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowFormat {
    /// CSV with a header line.
    Csv,
    /// JSON lines, no header.
    Json,
}

impl RowFormat {
    pub const NAMES: [&'static str; 2] = ["csv", "json"];

    pub fn name(self) -> &'static str {
        match self {
            Self::Csv => "csv",
            Self::Json => "json",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "csv" => Some(Self::Csv),
            "json" => Some(Self::Json),
            _ => None,
        }
    }
}

/// One CSV line (with its `\n`) of `fields`.
fn csv_line(fields: impl Iterator<Item = String>) -> String {
    let mut line = String::new();
    for (i, f) in fields.enumerate() {
        if i > 0 {
            line.push(',');
        }
        if f.contains([',', '"', '\n', '\r']) {
            line.push('"');
            line.push_str(&f.replace('"', "\"\""));
            line.push('"');
        } else {
            line.push_str(&f);
        }
    }
    line.push('\n');
    line
}

fn value_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The header line of a sweep over input `columns` (CSV), `None` for JSON lines.
pub fn header_line(format: RowFormat, columns: &[String]) -> Option<String> {
    (format == RowFormat::Csv).then(|| {
        let fixed = METRIC_COLUMNS.iter().chain(&["warnings", "error"]);
        csv_line(columns.iter().cloned().chain(fixed.map(|c| c.to_string())))
    })
}

/// The JSON object of one row, keys in column order (no newline).
pub fn row_json(columns: &[String], row: &Row, spelling: &dyn Spelling) -> String {
    let mut parts: Vec<(String, serde_json::Value)> = columns
        .iter()
        .zip(&row.inputs)
        .map(|(c, v)| (c.clone(), serde_json::to_value(v).unwrap_or_default()))
        .collect();
    let (metrics, warnings, typed, error) = match &row.result {
        Ok(r) => (
            metric_values(&r.metrics),
            serde_json::Value::from(sentences(&r.warnings, spelling)),
            diagnostics(&r.warnings, spelling),
            serde_json::Value::Null,
        ),
        Err(e) => (
            vec![serde_json::Value::Null; METRIC_COLUMNS.len()],
            serde_json::Value::Array(vec![]),
            serde_json::Value::Array(vec![]),
            serde_json::Value::String(e.to_string()),
        ),
    };
    parts.extend(METRIC_COLUMNS.iter().map(|k| k.to_string()).zip(metrics));
    parts.push(("warnings".into(), warnings));
    parts.push(("diagnostics".into(), typed));
    parts.push(("error".into(), error));
    let body: Vec<String> = parts
        .iter()
        .map(|(k, v)| format!("{}:{}", serde_json::Value::from(k.as_str()), v))
        .collect();
    format!("{{{}}}", body.join(","))
}

/// One row as its line, `\n` included.
pub fn row_line(
    format: RowFormat,
    columns: &[String],
    row: &Row,
    spelling: &dyn Spelling,
) -> String {
    match format {
        RowFormat::Json => row_json(columns, row, spelling) + "\n",
        RowFormat::Csv => {
            let inputs = row.inputs.iter().map(|v| v.to_string());
            let rest: Vec<String> = match &row.result {
                Ok(r) => metric_values(&r.metrics)
                    .iter()
                    .map(value_text)
                    .chain([sentences(&r.warnings, spelling).join("; "), String::new()])
                    .collect(),
                Err(e) => std::iter::repeat_n(String::new(), METRIC_COLUMNS.len() + 1)
                    .chain([e.to_string()])
                    .collect(),
            };
            csv_line(inputs.chain(rest))
        }
    }
}

/// Streams rows to `out`: the header before the first row (or at [`RowWriter::finish`] for a
/// study without rows), a flush after each chunk. A part (one shard of a sweep) starts with its
/// [`PartHeader`] line and carries each row's global index.
pub struct RowWriter<'s, W: Write> {
    out: W,
    format: RowFormat,
    columns: Vec<String>,
    part: Option<PartHeader>,
    started: bool,
    spelling: &'s dyn Spelling,
}

impl<'s, W: Write> RowWriter<'s, W> {
    /// The unsharded sweep's bytes.
    pub fn new(
        out: W,
        format: RowFormat,
        columns: Vec<String>,
        spelling: &'s dyn Spelling,
    ) -> Self {
        Self {
            out,
            format,
            columns,
            part: None,
            started: false,
            spelling,
        }
    }

    /// One shard's part file, described by `part` (its format is the part's).
    pub fn part(
        out: W,
        columns: Vec<String>,
        part: PartHeader,
        spelling: &'s dyn Spelling,
    ) -> Self {
        Self {
            out,
            format: part.format,
            columns,
            part: Some(part),
            started: false,
            spelling,
        }
    }

    fn start(&mut self) -> std::io::Result<()> {
        if self.started {
            return Ok(());
        }
        self.started = true;
        if let Some(p) = &self.part {
            self.out.write_all(p.line().as_bytes())?;
        }
        if let Some(h) = header_line(self.format, &self.columns) {
            let h = match self.part {
                Some(_) => shard::tag_header(&h),
                None => h,
            };
            self.out.write_all(h.as_bytes())?;
        }
        Ok(())
    }

    /// Write the header if no row did, flush, and give the writer back.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.start()?;
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> RowSink for RowWriter<'_, W> {
    type Error = std::io::Error;

    fn row(&mut self, row: Row) -> std::io::Result<()> {
        self.start()?;
        let line = row_line(self.format, &self.columns, &row, self.spelling);
        match self.part {
            Some(_) => self
                .out
                .write_all(shard::tag(self.format, row.point, &line).as_bytes()),
            None => self.out.write_all(line.as_bytes()),
        }
    }

    fn end_chunk(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}
