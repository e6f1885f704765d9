//! The checked streaming merge of a sharded study's part files ([`super::shard`]) into the
//! unsharded study's bytes.
//!
//! [`merge`] reads the parts' first lines, then verifies every part on its own in one streaming
//! pass, then writes in a second pass; nothing is written unless the whole set is right:
//! * a damaged part (a record that does not match its checksum, a line cut off, a row out of
//!   order, doubled, of another shard or missing, no end line, bytes that do not match the end
//!   line's checksum, anything after it), a file that is not a part, a part of an earlier
//!   layout or of another advisor version, parts of different studies (ids, kinds or shard
//!   counts differ), a shard given twice: refused ([`MergeError::exit_code`] 2), naming the
//!   part and the first bad row. Rows are never re-ordered: a writer writes them in ascending
//!   order, so any other order is an edit.
//! * shards missing from the set (a task that failed leaves no part: its output is renamed
//!   into place only when complete): named with the shard indices (exit 1, incomplete: run
//!   them, then merge again).
//!
//! Shards are interleaved round robin (modulo sharding, see [`super::shard`]): one open file,
//! one buffered reader and one record (at most `MAX_RECORD_BYTES`) per part, so memory grows
//! with the number of parts, not with the study. On Linux the default `ulimit -n` of 1024
//! bounds the parts a merge can open; the error says so.
//!
//! The records go to a [`MergeSink`]: [`Concat`] writes them (the sweep's bytes); another sink
//! can take the same checked stream in global order, e.g. to accumulate the statistics of
//! sharded Monte Carlo samples.

use super::rows::RowFormat;
use super::shard::{
    parse_end_line, untag, Fnv1a64, PartHeader, Shard, CHECKSUM_COLUMN, PART_END, ROW_COLUMN,
};
use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};

/// Most bytes of one record of a part (a sweep's row is a few hundred): a longer line is a
/// damaged part, refused before it is held in memory whole.
pub(crate) const MAX_RECORD_BYTES: u64 = 1024 * 1024;

/// Where a part's bytes come from: a file, or memory (tests). Opened once per pass.
pub trait PartSource {
    /// Name in messages (the file's path).
    fn name(&self) -> String;
    /// The part's bytes, from the start.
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
    /// The part's name, for messages.
    pub name: String,
    /// Its bytes.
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

/// Where in a part a damage is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// The record of this global row (its index and checksum read).
    Row(usize),
    /// The `number`-th record (1-based, after the header lines), whose index could not be
    /// read; `after` is the last good row before it.
    Record {
        /// The record's number (1-based, after the header lines).
        number: usize,
        /// The last good row before it.
        after: Option<usize>,
    },
    /// The end line, or where it should be.
    End,
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Row(g) => write!(f, "row {g}"),
            Self::Record {
                number,
                after: Some(g),
            } => write!(f, "record {number} (after row {g})"),
            Self::Record {
                number,
                after: None,
            } => write!(f, "record {number}"),
            Self::End => f.write_str("its end"),
        }
    }
}

/// Why a merge did not happen. [`MergeError::exit_code`]: 1 when shards are missing (run them,
/// then merge again), 2 for everything else (a damaged file, or a wrong set of files).
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No part file was given.
    #[error("no part files given")]
    NoParts,
    #[error("{part}: {source}{hint}", hint = if source.raw_os_error() == Some(24) {
        " (the merge holds one open file per part: raise `ulimit -n` above the number of parts)"
    } else { "" })]
    /// A part could not be read.
    Io {
        /// The part's name.
        part: String,
        /// The system's error.
        source: std::io::Error,
    },
    /// A file that is not a part of a sharded study.
    #[error("{part} is not a part file of a sharded study: {reason}")]
    NotAPart {
        /// The file's name.
        part: String,
        /// Why it is not a part.
        reason: String,
    },
    /// A part written by another version of advisor.
    #[error("{part} was written by advisor {version}; this is advisor {}: run the shards again with one advisor", env!("CARGO_PKG_VERSION"))]
    OtherVersion {
        /// The part's name.
        part: String,
        /// The version that wrote it.
        version: String,
    },
    #[error("the parts are of {} different studies, refusing to mix them: {}", groups.len(),
        groups.iter().map(|(d, p)| format!("{d}: {}", p.join(", "))).collect::<Vec<_>>().join("; "))]
    /// Parts of different studies.
    Foreign {
        /// Each study (described) with its parts.
        groups: Vec<(String, Vec<String>)>,
    },
    /// One shard given twice.
    #[error("shard {shard} is given twice: {first} and {second}")]
    Doubled {
        /// The shard.
        shard: Shard,
        /// The first part holding it.
        first: String,
        /// The second part holding it.
        second: String,
    },
    /// A part that is not as its writer wrote it.
    #[error("{part} (shard {shard}) is damaged at {place}: {message}; refusing to merge it (run shard {shard} again, or copy its file again)")]
    Damaged {
        /// The part's name.
        part: String,
        /// Its shard.
        shard: Shard,
        /// The first bad row (or record, or the end).
        place: Place,
        /// What is wrong there.
        message: String,
    },
    /// Shards without a part.
    #[error("incomplete: {}", describe_incomplete(*count, missing))]
    Incomplete {
        /// Shard count of the study.
        count: usize,
        /// Shard indices without a part.
        missing: Vec<usize>,
    },
    /// The merged rows could not be written.
    #[error("writing the merged rows: {0}")]
    Write(std::io::Error),
}

/// Missing shards named in a message: the first ones (a list of thousands says nothing more).
const LISTED_SHARDS: usize = 20;

fn describe_incomplete(count: usize, missing: &[usize]) -> String {
    let mut list: Vec<String> = missing
        .iter()
        .take(LISTED_SHARDS)
        .map(usize::to_string)
        .collect();
    if missing.len() > LISTED_SHARDS {
        list.push(format!("… ({} more)", missing.len() - LISTED_SHARDS));
    }
    format!(
        "{} of {count} shards missing (no part given): shard{} {} (0-based: shard I holds the rows ≡ I mod {count}); run those shards, then merge again",
        missing.len(),
        if missing.len() == 1 { "" } else { "s" },
        list.join(", ")
    )
}

impl MergeError {
    /// 1: incomplete (missing shards); 2: a damaged or wrong file, or I/O.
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
    /// column header line (the part's without `row,checksum,`).
    fn begin(&mut self, study: &PartHeader, header: Option<&[u8]>) -> std::io::Result<()>;
    /// Global row `g`, as the unsharded study's line (`\n` included).
    fn record(&mut self, g: usize, line: &[u8]) -> std::io::Result<()>;
    /// After the last record: flush what is held.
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

/// A part opened for reading: its header, then records one at a time (one buffered record),
/// each checked against its checksum, the bytes hashed for the end line.
struct Reader<'a> {
    name: String,
    header: PartHeader,
    input: Box<dyn BufRead + 'a>,
    /// CSV: the study's column header (the part's without `row,checksum,`).
    columns: Option<Vec<u8>>,
    raw: Vec<u8>,
    /// The last record's untagged line.
    line: Vec<u8>,
    /// Records read (after the header lines).
    records: usize,
    /// The last good row.
    last: Option<usize>,
    /// Every byte before the end line.
    hash: Fnv1a64,
}

/// One step through a part.
enum Next {
    /// A record whose checksum matches.
    Row(usize),
    /// The end line, matching the part (and nothing after it).
    End,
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
        read_line(&mut input, &mut first).map_err(io)?;
        let not_part = |reason: String| MergeError::NotAPart {
            part: name.clone(),
            reason,
        };
        if first.is_empty() {
            return Err(not_part("it is empty".into()));
        }
        let text = std::str::from_utf8(&first).map_err(|_| not_part("not UTF-8 text".into()))?;
        let header = PartHeader::parse(text).map_err(not_part)?;
        if header.version != env!("CARGO_PKG_VERSION") {
            return Err(MergeError::OtherVersion {
                part: name,
                version: header.version,
            });
        }
        let mut hash = Fnv1a64::new();
        hash.update(&first);
        Ok(Self {
            name: name.clone(),
            header,
            input,
            columns: None,
            raw: Vec::new(),
            line: Vec::new(),
            records: 0,
            last: None,
            hash,
        })
    }

    /// For CSV, read the second line, the study's column header behind `row,checksum,`.
    fn with_columns(mut self) -> Result<Self, MergeError> {
        if self.header.format != RowFormat::Csv {
            return Ok(self);
        }
        let prefix = format!("{ROW_COLUMN},{CHECKSUM_COLUMN},");
        let whole = self.read_record().map_err(|e| MergeError::Io {
            part: self.name.clone(),
            source: e,
        })?;
        if whole && self.raw.starts_with(prefix.as_bytes()) {
            self.hash.update(&self.raw);
            self.columns = Some(self.raw[prefix.len()..].to_vec());
            return Ok(self);
        }
        Err(MergeError::NotAPart {
            part: self.name.clone(),
            reason: format!("its second line is not a CSV header starting with '{prefix}'"),
        })
    }

    /// Read one complete record into `raw`: a line, or for CSV as many lines as it takes to
    /// close the quotes (a quoted field may hold a newline), at most [`MAX_RECORD_BYTES`].
    /// `false` at the end of the input or on a cut-off record (`raw` then non-empty).
    fn read_record(&mut self) -> std::io::Result<bool> {
        self.raw.clear();
        loop {
            if read_line(&mut self.input, &mut self.raw)? == 0 || !self.raw.ends_with(b"\n") {
                return Ok(false);
            }
            let quotes = self.raw.iter().filter(|&&b| b == b'"').count();
            if self.header.format == RowFormat::Json
                || quotes % 2 == 0
                || self.raw.len() as u64 >= MAX_RECORD_BYTES
            {
                return Ok(true);
            }
        }
    }

    fn damaged(&self, place: Place, message: impl Into<String>) -> MergeError {
        MergeError::Damaged {
            part: self.name.clone(),
            shard: self.header.shard,
            place,
            message: message.into(),
        }
    }

    /// Where the record just read is, when its index could not be read.
    fn here(&self) -> Place {
        Place::Record {
            number: self.records,
            after: self.last,
        }
    }

    /// The next record, checked against its checksum, or the end line checked against the
    /// part's bytes.
    fn next(&mut self) -> Result<Next, MergeError> {
        let whole = self.read_record().map_err(|e| MergeError::Io {
            part: self.name.clone(),
            source: e,
        })?;
        if !whole {
            self.records += 1;
            return Err(if self.raw.is_empty() {
                self.damaged(
                    Place::End,
                    format!("the file ends without its end line '{PART_END} …': it is cut short"),
                )
            } else if self.raw.starts_with(PART_END.as_bytes()) {
                self.damaged(
                    Place::End,
                    "its end line is cut off (no newline): the file is cut short",
                )
            } else if self.raw.len() as u64 >= MAX_RECORD_BYTES {
                self.damaged(
                    self.here(),
                    format!("a record longer than {MAX_RECORD_BYTES} bytes"),
                )
            } else {
                self.damaged(
                    self.here(),
                    "the last line is cut off (no newline): the file is cut short",
                )
            });
        }
        if self.raw.starts_with(PART_END.as_bytes()) {
            return self.end();
        }
        self.records += 1;
        self.hash.update(&self.raw);
        self.line.clear();
        let Some(t) = untag(self.header.format, &self.raw, &mut self.line) else {
            return Err(self.damaged(
                self.here(),
                format!("it does not start with a {ROW_COLUMN} index and a {CHECKSUM_COLUMN}"),
            ));
        };
        if !t.intact {
            return Err(self.damaged(
                Place::Row(t.row),
                "the record does not match its checksum (it was changed after it was written)",
            ));
        }
        Ok(Next::Row(t.row))
    }

    /// The end line just read into `raw`: it must hold the number of records and the checksum
    /// of every byte before it, and be the last line.
    fn end(&mut self) -> Result<Next, MergeError> {
        let Some((rows, sum)) = parse_end_line(&self.raw) else {
            return Err(self.damaged(Place::End, "its end line is malformed"));
        };
        let records = self.records;
        if rows != records {
            return Err(self.damaged(
                Place::End,
                format!("its end line counts {rows} records, the file holds {records}"),
            ));
        }
        if sum != self.hash.finish() {
            return Err(self.damaged(
                Place::End,
                "its bytes do not match the checksum of its end line (the header lines or a record were changed)",
            ));
        }
        let mut rest = [0u8; 1];
        let more = self.input.read(&mut rest).map_err(|e| MergeError::Io {
            part: self.name.clone(),
            source: e,
        })?;
        if more > 0 {
            return Err(self.damaged(Place::End, "there is more after its end line"));
        }
        Ok(Next::End)
    }

    /// The next row, which must be the shard's `k`-th (global `want`): ascending, owned, in
    /// the study. `None` at a verified end.
    fn expect(&mut self, k: usize) -> Result<Option<usize>, MergeError> {
        let shard = self.header.shard;
        let expected = self.header.rows();
        match self.next()? {
            Next::End if k == expected => Ok(None),
            Next::End => Err(self.damaged(
                Place::End,
                format!(
                    "it holds {k} of the shard's {expected} rows (row {} is missing)",
                    shard.point(k)
                ),
            )),
            Next::Row(g) => {
                let want = shard.point(k);
                let place = Place::Row(g);
                if g >= self.header.points {
                    return Err(self.damaged(
                        place,
                        format!("beyond the study's {} rows", self.header.points),
                    ));
                }
                if !shard.owns(g) {
                    return Err(self.damaged(place, format!("not a row of shard {shard}")));
                }
                if g < want {
                    let after = self
                        .last
                        .map_or(String::new(), |l| format!(", after row {l}"));
                    return Err(self.damaged(
                        place,
                        format!("doubled or out of order (a part holds its rows in ascending order{after})"),
                    ));
                }
                if g > want {
                    return Err(self.damaged(
                        place,
                        format!("out of order or row {want} missing (expected row {want}; a part holds its rows in ascending order)"),
                    ));
                }
                self.last = Some(g);
                Ok(Some(g))
            }
        }
    }

    /// Read the whole part and check that it is as written: exactly its shard's rows, in
    /// order, every record and the end line matching their checksums.
    fn check(&mut self) -> Result<(), MergeError> {
        let mut k = 0;
        while self.expect(k)?.is_some() {
            k += 1;
        }
        Ok(())
    }

    fn bad_header(&self, other: &str) -> MergeError {
        MergeError::NotAPart {
            part: self.name.clone(),
            reason: format!("its column header differs from {other}'s (same id: edited by hand?)"),
        }
    }
}

/// `read_until` newline, at most [`MAX_RECORD_BYTES`] (a longer line is returned cut, without
/// its newline).
fn read_line(input: &mut dyn BufRead, buf: &mut Vec<u8>) -> std::io::Result<usize> {
    let room = MAX_RECORD_BYTES.saturating_sub(buf.len() as u64);
    input.take(room).read_until(b'\n', buf)
}

/// Merge the parts of one sharded study into `sink` in global order, after checking that they
/// are the complete set of one study, each as its writer wrote it (see the module header for
/// what is refused). Memory: one buffered reader and record per part.
pub fn merge<S: MergeSink + ?Sized>(
    parts: &[&dyn PartSource],
    sink: &mut S,
) -> Result<(), MergeError> {
    let first = parts.first().map(|p| Reader::open_header(*p));
    merge_from(parts, first, sink)
}

/// What `merge_by_kind` delivered the records to.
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
pub(crate) fn merge_by_kind<B: MergeSink, E: From<MergeError>>(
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

/// The parts' headers name one study: otherwise each study with the parts of it.
fn one_study(readers: &[Reader]) -> Result<(), MergeError> {
    let mut groups: Vec<(PartHeader, Vec<String>)> = Vec::new();
    for r in readers {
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
    Ok(())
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
    one_study(&readers)?;
    // By shard index; the count is at most `shard::MAX_SHARDS`.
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
    // Pass 1: each part on its own, streaming; a damaged part is refused before the set is
    // judged complete or not.
    for r in &mut readers {
        r.check()?;
    }
    let missing: Vec<usize> = (0..count).filter(|&i| by_shard[i].is_none()).collect();
    if !missing.is_empty() {
        return Err(MergeError::Incomplete { count, missing });
    }
    // Pass 2: round robin, in shard order; every record checked again (a file changed since
    // pass 1 is refused, and nothing committed).
    let columns = readers[0].columns.clone();
    drop(readers);
    let mut readers: Vec<(Reader, usize)> = by_shard
        .iter()
        .map(|i| Reader::open(parts[i.expect("checked: every shard present")]).map(|r| (r, 0)))
        .collect::<Result<_, _>>()?;
    sink.begin(&first, columns.as_deref())
        .map_err(MergeError::Write)?;
    for g in 0..first.points {
        let (r, k) = &mut readers[g % count];
        if r.expect(*k)? != Some(g) {
            return Err(r.damaged(Place::Row(g), "the file changed during the merge"));
        }
        *k += 1;
        sink.record(g, &r.line).map_err(MergeError::Write)?;
    }
    for (r, k) in &mut readers {
        if r.expect(*k)?.is_some() {
            return Err(r.damaged(Place::End, "the file changed during the merge"));
        }
    }
    sink.finish().map_err(MergeError::Write)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::shard::{PartWriter, SWEEP_KIND};

    /// Row `g` of the test study: g², and every third row a quoted field with a newline in it.
    fn line(g: usize) -> String {
        let note = if g.is_multiple_of(3) {
            "\"two\nlines\""
        } else {
            "plain"
        };
        format!("{},{note}\n", g * g)
    }

    /// The header of shard `i/count` of the test study.
    fn header(points: usize, count: usize, i: usize, id: u64) -> PartHeader {
        PartHeader {
            kind: SWEEP_KIND.into(),
            id,
            shard: Shard::new(i, count).unwrap(),
            points,
            format: RowFormat::Csv,
            version: env!("CARGO_PKG_VERSION").into(),
            seed: None,
            problem: None,
        }
    }

    /// A part of `header` holding the rows `rows` (as a writer would write them, checksums
    /// and end line right, whatever the rows).
    fn part(name: &str, header: &PartHeader, rows: &[usize]) -> MemoryPart {
        let mut w = PartWriter::new(Vec::new(), header, Some("x,note\n"));
        for &g in rows {
            w.record(g, &line(g)).unwrap();
        }
        MemoryPart {
            name: name.into(),
            bytes: w.finish().unwrap(),
        }
    }

    /// A study of `points` CSV rows `g,<g squared>` split into `count` parts, as a writer would.
    fn csv_parts(points: usize, count: usize, id: u64) -> Vec<MemoryPart> {
        (0..count)
            .map(|i| {
                let h = header(points, count, i, id);
                let rows: Vec<usize> = (0..h.rows()).map(|k| h.shard.point(k)).collect();
                part(&format!("part-{i}.csv"), &h, &rows)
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
    fn merge_names_missing_shards() {
        let mut parts = csv_parts(10, 4, 7);
        parts.remove(3);
        parts.remove(1);
        let e = run(&parts).unwrap_err();
        assert_eq!(e.exit_code(), 1);
        assert!(
            matches!(&e, MergeError::Incomplete { missing, count: 4 } if missing == &[1, 3]),
            "{e}"
        );
        assert!(e.to_string().contains("shards 1, 3"), "{e}");
        // Thousands missing: the first ones are named.
        let one = csv_parts(10, 3000, 7).remove(0);
        let e = run(&[one]).unwrap_err().to_string();
        assert!(
            e.contains("2999 of 3000 shards missing") && e.contains(", 20, … (2979 more)"),
            "{e}"
        );
    }

    /// The error of merging the set with part `i` replaced by `bytes`: it must be a damaged
    /// part named with `place`, exit 2.
    fn damaged(i: usize, bytes: Vec<u8>, place: Place, needle: &str) {
        let mut parts = csv_parts(10, 4, 7);
        parts[i].bytes = bytes;
        let e = run(&parts).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        match &e {
            MergeError::Damaged { part, place: p, .. } => {
                assert_eq!(
                    (part.as_str(), *p),
                    (format!("part-{i}.csv").as_str(), place),
                    "{e}"
                )
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains(needle), "'{needle}' not in: {e}");
    }

    #[test]
    fn a_damaged_part_is_refused_naming_it_and_its_first_bad_row() {
        let parts = csv_parts(10, 4, 7);
        let text = |i: usize| String::from_utf8(parts[i].bytes.clone()).unwrap();
        // Part 2 holds rows 2 and 6 (6 quoted over two lines).
        let p2 = text(2);
        // A value changed: row 6's record no longer matches its checksum.
        damaged(
            2,
            p2.replace(",36,", ",37,").into_bytes(),
            Place::Row(6),
            "checksum",
        );
        // A trailing space, a CR, an extra field: the same.
        for edit in [",plain \n", ",plain\r\n", ",plain,x\n"] {
            let p1 = text(1); // rows 1, 5, 9
            let edited = p1.replacen(",plain\n", edit, 1);
            damaged(1, edited.into_bytes(), Place::Row(1), "checksum");
        }
        // Cut in the middle of the last record, and at a line boundary before the end line.
        let end = p2.find(PART_END).unwrap();
        damaged(
            2,
            p2.as_bytes()[..end - 3].to_vec(),
            Place::Record {
                number: 2,
                after: Some(2),
            },
            "cut off",
        );
        damaged(2, p2.as_bytes()[..end].to_vec(), Place::End, "cut short");
        // The header changed (a trailing space): the end line's checksum no longer matches.
        let p0 = text(0).replacen(" version=", "  version=", 1);
        damaged(0, p0.into_bytes(), Place::End, "do not match the checksum");
        // Something after the end line; an end line that counts otherwise.
        damaged(
            3,
            (text(3) + "7,x\n").into_bytes(),
            Place::End,
            "more after",
        );
        let recount = text(3).replace(" rows=2 ", " rows=3 ");
        damaged(3, recount.into_bytes(), Place::End, "counts 3 records");
        // A record without its index and checksum.
        damaged(
            1,
            text(1).replacen("\n1,", "\nx,", 1).into_bytes(),
            Place::Record {
                number: 1,
                after: None,
            },
            "row index",
        );
        // A line without end.
        let p1 = text(1);
        let mut long = p1.as_bytes()[..p1.find(PART_END).unwrap()].to_vec();
        long.extend(std::iter::repeat_n(b'7', MAX_RECORD_BYTES as usize + 10));
        damaged(
            1,
            long,
            Place::Record {
                number: 4,
                after: Some(9),
            },
            "longer than",
        );
    }

    #[test]
    fn rows_in_another_order_doubled_or_missing_are_refused_even_with_right_checksums() {
        let h = |i| header(10, 4, i, 7);
        // Shard 1 holds rows 1, 5, 9; written by a writer, checksums right, order wrong.
        let check = |rows: &[usize], place: Place, needle: &str| {
            damaged(1, part("part-1.csv", &h(1), rows).bytes, place, needle)
        };
        check(&[1, 9, 5], Place::Row(9), "out of order or row 5 missing");
        check(&[5, 1, 9], Place::Row(5), "out of order");
        check(&[1, 5, 5, 9], Place::Row(5), "doubled or out of order");
        check(&[1, 5], Place::End, "row 9 is missing");
        check(&[1, 5, 9, 13], Place::Row(13), "beyond the study's 10 rows");
        check(&[1, 6, 9], Place::Row(6), "not a row of shard 1/4");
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
        // Another advisor's part, and one of the layout before checksums.
        let mut parts = csv_parts(10, 1, 7);
        let text = String::from_utf8(parts[0].bytes.clone()).unwrap();
        parts[0].bytes = text
            .replacen(" version=", " version=9.9.9 old=", 1)
            .into_bytes();
        let e = run(&parts).unwrap_err();
        assert!(
            matches!(&e, MergeError::OtherVersion { version, .. } if version == "9.9.9"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
        parts[0].bytes = text.replacen(" v2 ", " v1 ", 1).into_bytes();
        let e = run(&parts).unwrap_err();
        assert!(
            e.to_string().contains("earlier advisor (part layout v1"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
    }
}
