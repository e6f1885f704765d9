//! The bytes of a sweep: one [`Row`] as a CSV line or a JSON-lines object, and `RowWriter`,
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
//! line with its global index and checksum put in front (`super::shard::tag`), so that
//! `advisor merge` can give back the unsharded bytes exactly by taking them off again.

use super::shard::{PartHeader, PartWriter};
use super::{metric_values, Row, RowSink, METRIC_COLUMNS};
use crate::spelling::{diagnostics, names, sentences, Spelling};
use std::io::Write;

/// How rows are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowFormat {
    /// CSV with a header line.
    Csv,
    /// JSON lines, no header.
    Json,
}

names!(RowFormat; Csv => "csv", Json => "json");

/// One CSV line (with its `\n`) of `fields`, by [`csv::Writer`]: a field is quoted only when
/// it holds `,`, `"`, CR or LF, a `"` doubled (RFC 4180).
fn csv_line(fields: impl Iterator<Item = String>) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing to memory cannot fail, and the fields are UTF-8 (they are `String`s).
    let bytes = w
        .write_record(fields.collect::<Vec<_>>())
        .ok()
        .and_then(|()| w.into_inner().ok())
        .unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

fn value_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The header line of a sweep over input `columns` (CSV), `None` for JSON lines.
pub(crate) fn header_line(format: RowFormat, columns: &[String]) -> Option<String> {
    (format == RowFormat::Csv).then(|| {
        let fixed = METRIC_COLUMNS.iter().chain(&["warnings", "error"]);
        csv_line(columns.iter().cloned().chain(fixed.map(|c| c.to_string())))
    })
}

/// The JSON object of one row, keys in column order (no newline).
pub(crate) fn row_json(columns: &[String], row: &Row, spelling: &dyn Spelling) -> String {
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
pub(crate) fn row_line(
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
/// study without rows), a flush after each chunk. A part (one shard of a sweep) is written by a
/// [`PartWriter`]: its [`PartHeader`] line first, each row's global index and checksum, and the
/// end line with the checksum of the whole part.
pub(crate) struct RowWriter<'s, W: Write> {
    out: Out<W>,
    format: RowFormat,
    columns: Vec<String>,
    spelling: &'s dyn Spelling,
}

/// Where a [`RowWriter`]'s rows go.
enum Out<W: Write> {
    /// The unsharded sweep; `started` once its header is written.
    Whole {
        out: W,
        started: bool,
    },
    Part(PartWriter<W>),
}

impl<'s, W: Write> RowWriter<'s, W> {
    /// The unsharded sweep's bytes.
    pub(crate) fn new(
        out: W,
        format: RowFormat,
        columns: Vec<String>,
        spelling: &'s dyn Spelling,
    ) -> Self {
        Self {
            out: Out::Whole {
                out,
                started: false,
            },
            format,
            columns,
            spelling,
        }
    }

    /// One shard's part file, described by `part` (its format is the part's).
    pub(crate) fn part(
        out: W,
        columns: Vec<String>,
        part: PartHeader,
        spelling: &'s dyn Spelling,
    ) -> Self {
        let header = header_line(part.format, &columns);
        Self {
            out: Out::Part(PartWriter::new(out, &part, header.as_deref())),
            format: part.format,
            columns,
            spelling,
        }
    }

    /// The unsharded sweep's header line, before its first row.
    fn start(&mut self) -> std::io::Result<()> {
        if let Out::Whole { out, started } = &mut self.out {
            if !*started {
                *started = true;
                if let Some(h) = header_line(self.format, &self.columns) {
                    out.write_all(h.as_bytes())?;
                }
            }
        }
        Ok(())
    }

    /// Write the header if no row did (and a part's end line), flush, and give the writer back.
    pub(crate) fn finish(mut self) -> std::io::Result<W> {
        self.start()?;
        match self.out {
            Out::Whole { mut out, .. } => {
                out.flush()?;
                Ok(out)
            }
            Out::Part(p) => p.finish(),
        }
    }
}

impl<W: Write> RowSink for RowWriter<'_, W> {
    type Error = std::io::Error;

    fn row(&mut self, row: Row) -> std::io::Result<()> {
        self.start()?;
        let line = row_line(self.format, &self.columns, &row, self.spelling);
        match &mut self.out {
            Out::Whole { out, .. } => out.write_all(line.as_bytes()),
            Out::Part(p) => p.record(row.point, &line),
        }
    }

    fn end_chunk(&mut self) -> std::io::Result<()> {
        match &mut self.out {
            Out::Whole { out, .. } => out.flush(),
            Out::Part(p) => p.flush(),
        }
    }
}
