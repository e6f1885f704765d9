//! The checked streaming merge of a sharded study's part files ([`super::shard`]) into the
//! unsharded study's bytes.
//!
//! [`merge`] reads the parts' first lines, then checks every part on its own in one streaming
//! pass, then writes in a second pass; nothing is written unless the whole set is right:
//! * parts of different sweeps (ids, kinds or shard counts differ), a file that is not a part,
//!   a shard given twice, a row not of its shard, out of order or doubled: refused
//!   ([`MergeError::exit_code`] 2);
//! * shards missing from the set, or parts cut short (a task killed mid-write, a last line
//!   without its newline, a gap): named with the shard indices and rows (exit 1, incomplete).
//!
//! Shards are interleaved round robin (modulo sharding, see [`super::shard`]): one open file,
//! one buffered reader and one record per part, so memory grows with the number of parts, not
//! with the study. On Linux the default `ulimit -n` of 1024 bounds the parts a merge can open;
//! the error says so.
//!
//! The records go to a [`MergeSink`]: [`Concat`] writes them (the sweep's bytes); another sink
//! can take the same checked stream in global order, e.g. to accumulate the statistics of
//! sharded Monte Carlo samples.

use super::rows::RowFormat;
use super::shard::{untag, PartHeader, Shard, ROW_COLUMN};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// Where a part's bytes come from: a file, or memory (tests). Opened once per pass.
pub trait PartSource {
    /// Name in messages (the file's path).
    fn name(&self) -> String;
    fn open(&self) -> std::io::Result<Box<dyn BufRead + '_>>;
}

impl PartSource for Path {
    fn name(&self) -> String {
        self.display().to_string()
    }
    fn open(&self) -> std::io::Result<Box<dyn BufRead + '_>> {
        Ok(Box::new(std::io::BufReader::new(std::fs::File::open(
            self,
        )?)))
    }
}

impl PartSource for PathBuf {
    fn name(&self) -> String {
        self.as_path().name()
    }
    fn open(&self) -> std::io::Result<Box<dyn BufRead + '_>> {
        self.as_path().open()
    }
}

/// A part held in memory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryPart {
    pub name: String,
    pub bytes: Vec<u8>,
}

impl PartSource for MemoryPart {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn open(&self) -> std::io::Result<Box<dyn BufRead + '_>> {
        Ok(Box::new(self.bytes.as_slice()))
    }
}

/// A shard whose part is cut short: where the rows stop.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShortPart {
    pub part: String,
    pub shard: Shard,
    /// Complete rows in order before the first missing one.
    pub rows: usize,
    /// Rows the shard must hold.
    pub expected: usize,
    /// Global index of the first missing row.
    pub first_missing: usize,
    /// The last record has no newline (a write cut off).
    pub cut: bool,
}

/// Why a merge did not happen. [`MergeError::exit_code`]: 1 when shards or rows are missing
/// (run them again), 2 for everything else (a wrong set of files).
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("no part files given")]
    NoParts,
    #[error("{part}: {source}{hint}", hint = if source.raw_os_error() == Some(24) {
        " (the merge holds one open file per part: raise `ulimit -n` above the number of parts)"
    } else { "" })]
    Io {
        part: String,
        source: std::io::Error,
    },
    #[error("{part} is not a part file of a sharded study: {reason}")]
    NotAPart { part: String, reason: String },
    #[error("the parts are of {} different studies, refusing to mix them: {}", groups.len(),
        groups.iter().map(|(d, p)| format!("{d}: {}", p.join(", "))).collect::<Vec<_>>().join("; "))]
    Foreign {
        /// Each study (described) with its parts.
        groups: Vec<(String, Vec<String>)>,
    },
    #[error("shard {shard} is given twice: {first} and {second}")]
    Doubled {
        shard: Shard,
        first: String,
        second: String,
    },
    #[error("{part} (shard {shard}): record {record}: {message}")]
    BadRecord {
        part: String,
        shard: Shard,
        /// 1-based record number after the header lines.
        record: usize,
        message: String,
    },
    #[error("incomplete: {}", describe_incomplete(*count, missing, short))]
    Incomplete {
        /// Shard count of the study.
        count: usize,
        /// Shard indices without a part.
        missing: Vec<usize>,
        /// Parts cut short.
        short: Vec<ShortPart>,
    },
    #[error("writing the merged rows: {0}")]
    Write(std::io::Error),
}

fn describe_incomplete(count: usize, missing: &[usize], short: &[ShortPart]) -> String {
    let mut parts = Vec::new();
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(usize::to_string).collect();
        parts.push(format!(
            "{} of {count} shards missing (no part given): shard{} {} (0-based: shard I holds the rows ≡ I mod {count})",
            missing.len(),
            if missing.len() == 1 { "" } else { "s" },
            list.join(", ")
        ));
    }
    for s in short {
        parts.push(format!(
            "{} (shard {}) has {} of its {} rows, missing from row {}{}",
            s.part,
            s.shard,
            s.rows,
            s.expected,
            s.first_missing,
            if s.cut {
                " (its last line is cut off: was the task killed?)"
            } else {
                ""
            }
        ));
    }
    parts.push("run those shards again, then merge".into());
    parts.join("; ")
}

impl MergeError {
    /// 1: incomplete (missing shards or rows); 2: a wrong set of files or I/O.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Incomplete { .. } => 1,
            _ => 2,
        }
    }
}

/// What a merge delivers the records to, in global order.
pub trait MergeSink {
    /// Before the first record: the study (of the first part) and, for CSV, the study's
    /// column header line (the part's without `row`).
    fn begin(&mut self, study: &PartHeader, header: Option<&[u8]>) -> std::io::Result<()>;
    /// Global row `g`, as the unsharded study's line (`\n` included).
    fn record(&mut self, g: usize, line: &[u8]) -> std::io::Result<()>;
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The unsharded study's bytes, written to `W`.
#[derive(Debug)]
pub struct Concat<W: Write>(pub W);

impl<W: Write> MergeSink for Concat<W> {
    fn begin(&mut self, _study: &PartHeader, header: Option<&[u8]>) -> std::io::Result<()> {
        header.map_or(Ok(()), |h| self.0.write_all(h))
    }
    fn record(&mut self, _g: usize, line: &[u8]) -> std::io::Result<()> {
        self.0.write_all(line)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// One step of a part's records.
enum Next {
    Row(usize),
    /// The record has no row index in front.
    Untagged,
    /// The last record has no newline.
    Cut,
    End,
}

/// A part opened for reading: its header, then records one at a time (one buffered record).
struct Reader<'a> {
    name: String,
    header: PartHeader,
    input: Box<dyn BufRead + 'a>,
    /// CSV: the study's column header (the part's without `row,`).
    columns: Option<Vec<u8>>,
    raw: Vec<u8>,
    /// The last record's untagged line.
    line: Vec<u8>,
    records: usize,
}

impl<'a> Reader<'a> {
    fn open(source: &'a dyn PartSource) -> Result<Self, MergeError> {
        Self::open_header(source)?.with_columns()
    }

    /// Open the part and read its first line, the part header.
    fn open_header(source: &'a dyn PartSource) -> Result<Self, MergeError> {
        let name = source.name();
        let io = |e| MergeError::Io {
            part: name.clone(),
            source: e,
        };
        let mut input = source.open().map_err(io)?;
        let mut first = Vec::new();
        input.read_until(b'\n', &mut first).map_err(io)?;
        let not_part = |reason: String| MergeError::NotAPart {
            part: name.clone(),
            reason,
        };
        if first.is_empty() {
            return Err(not_part("it is empty".into()));
        }
        let text = std::str::from_utf8(&first).map_err(|_| not_part("not UTF-8 text".into()))?;
        let header = PartHeader::parse(text).map_err(not_part)?;
        Ok(Self {
            name: name.clone(),
            header,
            input,
            columns: None,
            raw: Vec::new(),
            line: Vec::new(),
            records: 0,
        })
    }

    /// For CSV, read the second line, the study's column header behind `row,`.
    fn with_columns(mut self) -> Result<Self, MergeError> {
        if self.header.format != RowFormat::Csv {
            return Ok(self);
        }
        let prefix = format!("{ROW_COLUMN},");
        let whole = self.read_record().map_err(|e| MergeError::Io {
            part: self.name.clone(),
            source: e,
        })?;
        if whole && self.raw.starts_with(prefix.as_bytes()) {
            self.columns = Some(self.raw[prefix.len()..].to_vec());
            return Ok(self);
        }
        Err(MergeError::NotAPart {
            part: self.name.clone(),
            reason: format!("its second line is not a CSV header starting with '{ROW_COLUMN},'"),
        })
    }

    /// Read one complete record into `raw`: a line, or for CSV as many lines as it takes to
    /// close the quotes (a quoted field may hold a newline). `false` at the end of the input or
    /// on a cut-off record (`raw` then non-empty).
    fn read_record(&mut self) -> std::io::Result<bool> {
        self.raw.clear();
        loop {
            if self.input.read_until(b'\n', &mut self.raw)? == 0 || !self.raw.ends_with(b"\n") {
                return Ok(false);
            }
            let quotes = self.raw.iter().filter(|&&b| b == b'"').count();
            if self.header.format == RowFormat::Json || quotes % 2 == 0 {
                return Ok(true);
            }
        }
    }

    fn next(&mut self) -> Result<Next, MergeError> {
        let whole = self.read_record().map_err(|e| MergeError::Io {
            part: self.name.clone(),
            source: e,
        })?;
        if !whole {
            return Ok(if self.raw.is_empty() {
                Next::End
            } else {
                Next::Cut
            });
        }
        self.records += 1;
        self.line.clear();
        Ok(match untag(self.header.format, &self.raw, &mut self.line) {
            Some(g) => Next::Row(g),
            None => Next::Untagged,
        })
    }

    fn bad_header(&self, other: &str) -> MergeError {
        MergeError::NotAPart {
            part: self.name.clone(),
            reason: format!("its column header differs from {other}'s (same id: edited by hand?)"),
        }
    }

    fn bad(&self, message: String) -> MergeError {
        MergeError::BadRecord {
            part: self.name.clone(),
            shard: self.header.shard,
            record: self.records,
            message,
        }
    }

    /// Read the whole part and check that it holds exactly its shard's rows, in order.
    fn check(&mut self) -> Result<Option<ShortPart>, MergeError> {
        let shard = self.header.shard;
        let expected = self.header.rows();
        let name = self.name.clone();
        let short = |rows: usize, cut: bool| ShortPart {
            part: name.clone(),
            shard,
            rows,
            expected,
            first_missing: shard.point(rows),
            cut,
        };
        let mut k = 0;
        loop {
            match self.next()? {
                Next::End if k == expected => return Ok(None),
                Next::End => return Ok(Some(short(k, false))),
                Next::Cut => return Ok(Some(short(k, true))),
                Next::Untagged => return Err(self.bad(format!("no {ROW_COLUMN} index in front"))),
                Next::Row(g) => {
                    let want = shard.point(k);
                    if g >= self.header.points {
                        return Err(self.bad(format!(
                            "row {g} is beyond the study's {} rows",
                            self.header.points
                        )));
                    }
                    if !shard.owns(g) {
                        return Err(self.bad(format!("row {g} does not belong to shard {shard}")));
                    }
                    if g < want {
                        return Err(self.bad(format!("row {g} is doubled or out of order")));
                    }
                    if g > want {
                        return Ok(Some(short(k, false)));
                    }
                    k += 1;
                }
            }
        }
    }
}

/// Merge the parts of one sharded study into `sink` in global order, after checking that they
/// are the complete set of one study (see the module header for what is refused). Memory: one
/// buffered reader and record per part.
pub fn merge<S: MergeSink + ?Sized>(
    parts: &[&dyn PartSource],
    sink: &mut S,
) -> Result<(), MergeError> {
    let first = parts.first().map(|p| Reader::open_header(*p));
    merge_from(parts, first, sink)
}

/// What [`merge_by_kind`] delivered the records to.
#[derive(Debug)]
pub enum Merged<B> {
    /// The study's bytes, to the destination made for them.
    Bytes(B),
    /// The statistics sink of the parts' kind: its index in the sinks given.
    Statistics(usize),
}

/// Merge the parts into the sink their kind calls for: the kind of the first part's header
/// ([`PartHeader::kind`]) chooses among `statistics` (kind, sink); any other kind, or a first
/// file that is not a part (the merge then says why), gets the study's bytes, written to the
/// destination `bytes` makes. It is made after the first part's header is read and before any
/// record is: a destination that is refused (an output that is an input) is refused first, and
/// nothing is written to it unless the merge succeeds up to its last record.
pub fn merge_by_kind<B: MergeSink, E: From<MergeError>>(
    parts: &[&dyn PartSource],
    statistics: &mut [(&str, &mut dyn MergeSink)],
    bytes: impl FnOnce() -> Result<B, E>,
) -> Result<Merged<B>, E> {
    let first = parts.first().map(|p| Reader::open_header(*p));
    let kind = first
        .as_ref()
        .and_then(|r| r.as_ref().ok())
        .map(|r| r.header.kind.as_str());
    if let Some(i) = kind.and_then(|k| statistics.iter().position(|(name, _)| *name == k)) {
        merge_from(parts, first, &mut *statistics[i].1)?;
        return Ok(Merged::Statistics(i));
    }
    let mut sink = bytes()?;
    merge_from(parts, first, &mut sink)?;
    Ok(Merged::Bytes(sink))
}

/// [`merge`] with the first part's header already read (`None`: no parts).
fn merge_from<'a, S: MergeSink + ?Sized>(
    parts: &[&'a dyn PartSource],
    first: Option<Result<Reader<'a>, MergeError>>,
    sink: &mut S,
) -> Result<(), MergeError> {
    // Pass 0: the headers.
    let mut readers: Vec<Reader> = Vec::with_capacity(parts.len());
    if let Some(first) = first {
        readers.push(first?.with_columns()?);
    }
    for p in parts.iter().skip(1) {
        readers.push(Reader::open(*p)?);
    }
    let first = readers.first().ok_or(MergeError::NoParts)?.header.clone();
    let mut groups: Vec<(PartHeader, Vec<String>)> = Vec::new();
    for r in &readers {
        match groups.iter_mut().find(|(h, _)| h.same_study(&r.header)) {
            Some((_, names)) => names.push(r.name.clone()),
            None => groups.push((r.header.clone(), vec![r.name.clone()])),
        }
    }
    if groups.len() > 1 {
        return Err(MergeError::Foreign {
            groups: groups
                .into_iter()
                .map(|(h, names)| (h.describe(), names))
                .collect(),
        });
    }
    let count = first.shard.count();
    let mut by_shard: Vec<Option<usize>> = vec![None; count];
    for (i, r) in readers.iter().enumerate() {
        let slot = &mut by_shard[r.header.shard.index()];
        if let Some(j) = *slot {
            return Err(MergeError::Doubled {
                shard: r.header.shard,
                first: readers[j].name.clone(),
                second: r.name.clone(),
            });
        }
        *slot = Some(i);
    }
    // The column headers are part of the identity; a difference means a tampered file.
    for r in &readers {
        if r.columns != readers[0].columns {
            return Err(r.bad_header(&readers[0].name));
        }
    }
    // Pass 1: each part on its own, streaming.
    let mut short = Vec::new();
    for r in &mut readers {
        short.extend(r.check()?);
    }
    let missing: Vec<usize> = (0..count).filter(|&i| by_shard[i].is_none()).collect();
    if !missing.is_empty() || !short.is_empty() {
        return Err(MergeError::Incomplete {
            count,
            missing,
            short,
        });
    }
    // Pass 2: round robin, in shard order.
    let columns = readers[0].columns.clone();
    drop(readers);
    let mut readers: Vec<Reader> = by_shard
        .iter()
        .map(|i| Reader::open(parts[i.expect("checked: every shard present")]))
        .collect::<Result<_, _>>()?;
    sink.begin(&first, columns.as_deref())
        .map_err(MergeError::Write)?;
    for g in 0..first.points {
        let r = &mut readers[g % count];
        match r.next()? {
            Next::Row(h) if h == g => {}
            _ => {
                return Err(r.bad(format!(
                    "expected row {g}: the file changed during the merge"
                )))
            }
        }
        sink.record(g, &r.line).map_err(MergeError::Write)?;
    }
    sink.finish().map_err(MergeError::Write)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::shard::{tag, tag_header, SWEEP_KIND};

    /// Row `g` of the test study: g², and every third row a quoted field with a newline in it.
    fn line(g: usize) -> String {
        let note = if g.is_multiple_of(3) {
            "\"two\nlines\""
        } else {
            "plain"
        };
        format!("{},{note}\n", g * g)
    }

    /// A study of `points` CSV rows `g,<g squared>` split into `count` parts, as a writer would.
    fn csv_parts(points: usize, count: usize, id: u64) -> Vec<MemoryPart> {
        (0..count)
            .map(|i| {
                let shard = Shard::new(i, count).unwrap();
                let header = PartHeader {
                    kind: SWEEP_KIND.into(),
                    id,
                    shard,
                    points,
                    format: RowFormat::Csv,
                    version: "0.1.0".into(),
                    seed: None,
                };
                let mut text = header.line() + &tag_header("x,note\n");
                for k in 0..shard.len(points) {
                    let g = shard.point(k);
                    text += &tag(RowFormat::Csv, g, &line(g));
                }
                MemoryPart {
                    name: format!("part-{i}.csv"),
                    bytes: text.into_bytes(),
                }
            })
            .collect()
    }

    fn unsharded(points: usize) -> String {
        let mut text = String::from("x,note\n");
        for g in 0..points {
            text += &line(g);
        }
        text
    }

    fn run(parts: &[MemoryPart]) -> Result<String, MergeError> {
        let refs: Vec<&dyn PartSource> = parts.iter().map(|p| p as &dyn PartSource).collect();
        let mut out = Concat(Vec::new());
        merge(&refs, &mut out)?;
        Ok(String::from_utf8(out.0).unwrap())
    }

    /// Counts the records it is given.
    #[derive(Default)]
    struct Count(usize);

    impl MergeSink for Count {
        fn begin(&mut self, _study: &PartHeader, _header: Option<&[u8]>) -> std::io::Result<()> {
            Ok(())
        }
        fn record(&mut self, _g: usize, _line: &[u8]) -> std::io::Result<()> {
            self.0 += 1;
            Ok(())
        }
    }

    #[test]
    fn merge_by_kind_gives_a_statistics_kind_its_sink_and_any_other_the_bytes() {
        let parts = csv_parts(10, 3, 7);
        let refs: Vec<&dyn PartSource> = parts.iter().map(|p| p as &dyn PartSource).collect();
        let no_bytes = || -> Result<Concat<Vec<u8>>, MergeError> { panic!("no bytes wanted") };
        let mut count = Count::default();
        let merged = merge_by_kind(&refs, &mut [(SWEEP_KIND, &mut count)], no_bytes).unwrap();
        assert!(matches!(merged, Merged::Statistics(0)), "{merged:?}");
        assert_eq!(count.0, 10);
        // Another kind's sink is not used: the parts' bytes are, the same as `merge` gives.
        let mut unused = Count::default();
        let bytes = || Ok::<_, MergeError>(Concat(Vec::new()));
        let merged = merge_by_kind(&refs, &mut [("samples", &mut unused)], bytes).unwrap();
        let Merged::Bytes(out) = merged else {
            panic!("{merged:?}")
        };
        assert_eq!(String::from_utf8(out.0).unwrap(), unsharded(10));
        assert_eq!(unused.0, 0);
        // A first file that is not a part: the bytes' destination is made, then the merge
        // says why.
        let bad = MemoryPart {
            name: "notes.txt".into(),
            bytes: b"hello\n".to_vec(),
        };
        let mut made = false;
        let bytes = || {
            made = true;
            Ok::<_, MergeError>(Concat(Vec::new()))
        };
        let err = merge_by_kind(&[&bad], &mut [], bytes).unwrap_err();
        assert!(made && matches!(err, MergeError::NotAPart { .. }), "{err}");
    }

    #[test]
    fn merge_gives_back_the_unsharded_bytes_in_any_part_order() {
        for (points, count) in [(10, 4), (25, 1), (3, 5), (0, 2), (100, 7)] {
            let mut parts = csv_parts(points, count, 7);
            parts.reverse();
            assert_eq!(run(&parts).unwrap(), unsharded(points), "{points}/{count}");
        }
    }

    #[test]
    fn merge_names_missing_shards_and_short_parts() {
        let mut parts = csv_parts(10, 4, 7);
        parts.remove(3);
        parts.remove(1);
        let e = run(&parts).unwrap_err();
        assert_eq!(e.exit_code(), 1);
        match &e {
            MergeError::Incomplete { missing, short, .. } => {
                assert_eq!(missing, &[1, 3]);
                assert!(short.is_empty());
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("shards 1, 3"), "{e}");
        // A part cut mid-line: the rows before the cut count, the cut one is missing.
        let mut parts = csv_parts(10, 4, 7);
        let b = &mut parts[2].bytes; // rows 2, 6 (6 quoted over two lines)
        b.truncate(b.len() - 8);
        let e = run(&parts).unwrap_err();
        match &e {
            MergeError::Incomplete { missing, short, .. } => {
                assert!(missing.is_empty());
                assert_eq!(
                    short,
                    &[ShortPart {
                        part: "part-2.csv".into(),
                        shard: Shard::new(2, 4).unwrap(),
                        rows: 1,
                        expected: 2,
                        first_missing: 6,
                        cut: true,
                    }]
                );
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("cut off"), "{e}");
        // A part that ends early on a line boundary.
        let mut parts = csv_parts(10, 4, 7);
        let text = String::from_utf8(parts[0].bytes.clone()).unwrap();
        parts[0].bytes = text.as_bytes()[..text.find("\n8,").unwrap() + 1].to_vec();
        match run(&parts).unwrap_err() {
            MergeError::Incomplete { short, .. } => {
                assert_eq!(
                    (short[0].rows, short[0].first_missing, short[0].cut),
                    (2, 8, false)
                );
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn merge_refuses_foreign_doubled_and_bad_parts() {
        let mut parts = csv_parts(10, 4, 7);
        parts[2] = csv_parts(10, 4, 8).remove(2);
        let e = run(&parts).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(
            matches!(&e, MergeError::Foreign { groups } if groups.len() == 2),
            "{e}"
        );
        assert!(
            e.to_string().contains("part-0.csv, part-1.csv, part-3.csv"),
            "{e}"
        );
        // Same sweep, other shard count.
        let mut parts = csv_parts(10, 4, 7);
        parts[3] = csv_parts(10, 5, 7).remove(3);
        assert!(matches!(
            run(&parts).unwrap_err(),
            MergeError::Foreign { .. }
        ));
        // A shard twice, even under another name.
        let mut parts = csv_parts(10, 4, 7);
        let mut copy = parts[1].clone();
        copy.name = "copy.csv".into();
        parts.push(copy);
        let e = run(&parts).unwrap_err();
        assert!(
            matches!(&e, MergeError::Doubled { shard, .. } if shard.index() == 1),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
        // A row doubled inside a part.
        let mut parts = csv_parts(10, 4, 7);
        parts[1].bytes.extend_from_slice(b"5,25,plain\n");
        let e = run(&parts).unwrap_err();
        assert!(e.to_string().contains("row 5 is doubled"), "{e}");
        assert_eq!(e.exit_code(), 2);
        // A row of another shard.
        let mut parts = csv_parts(10, 4, 7);
        parts[1].bytes.extend_from_slice(b"6,36,plain\n");
        assert!(run(&parts)
            .unwrap_err()
            .to_string()
            .contains("does not belong to shard 1/4"));
        // A row past the study.
        let mut parts = csv_parts(10, 4, 7);
        parts[1].bytes.extend_from_slice(b"13,169,plain\n");
        assert!(run(&parts).unwrap_err().to_string().contains("beyond"));
        // Not a part: the unsharded output itself.
        let plain = MemoryPart {
            name: "all.csv".into(),
            bytes: unsharded(10).into_bytes(),
        };
        let e = run(&[plain]).unwrap_err();
        assert!(
            matches!(&e, MergeError::NotAPart { part, .. } if part == "all.csv"),
            "{e}"
        );
        assert!(matches!(run(&[]).unwrap_err(), MergeError::NoParts));
    }
}
