//! Sharded studies: one sweep split over N tasks of a cluster (a Slurm job array, a Kubernetes
//! Indexed Job), each writing a *part file*; [`super::merge`] gives back the bytes of the
//! unsharded sweep from the parts.
//!
//! **Which rows a shard runs: modulo.** Shard `I/N` evaluates the global rows `g ≡ I (mod N)`,
//! i.e. `g = I, I + N, I + 2N, …`, in ascending order. Grid order puts the last axis fastest,
//! so expensive points cluster in blocks (a `physics=paper,realistic` first axis makes the
//! second half of the grid several times slower; large masses and openings brake longer);
//! contiguous blocks would hand one task all of them and the array would wait for it, while
//! modulo gives every task the same mix. The price is the merge: it interleaves the N parts
//! round robin instead of concatenating them, holding one open file and one buffered record
//! per part (memory ∝ N, flat in the sweep size; N open files, so `ulimit -n` must exceed N).
//!
//! **Indices are 0-based**, `0 ≤ I < N`: `--array=0-3` gives `$SLURM_ARRAY_TASK_ID` = 0…3 and
//! `$SLURM_ARRAY_TASK_COUNT` = 4; Kubernetes' `JOB_COMPLETION_INDEX` runs 0…completions−1.
//!
//! **A part identifies its sweep** by its first line (no sidecar to lose):
//!
//! ```text
//! #advisor-part v2 kind=sweep id=5f0c2b0e9d4e1a37 shard=2/4 points=10000 format=csv version=0.1.0 problem=4d424ddeecaaf8ff
//! ```
//!
//! `id` is `sweep_id`: the 64-bit FNV-1a hash ([`fnv1a64`]) of the sweep's canonical
//! definition (`sweep_definition`): the advisor version, the output format, every parameter
//! of the resolved base problem (after the problem file, the flags and `--set`) as the exact
//! bits of its SI value, the choices, and the grid's axes with their values. `problem` is the
//! base problem's fingerprint ([`crate::problem::identity`]): the machine the part was made on,
//! for a person reading the file (the `id` covers it already). It does not
//! depend on the machine, the run, the thread count, file paths or the shard. FNV-1a is a
//! fixed, documented function (unlike std's randomly seeded hasher) and is enough to catch
//! mixed-up parts; it is no defence against forgery. A `#` line, not a JSON object or a CSV
//! row, so that a part fed by mistake to a reader of sweeps fails loudly instead of being read
//! as a data row.
//!
//! **Records carry their global 0-based index and a checksum** in front: the CSV line gets
//! `row` and `checksum` columns first (`row,checksum,mass_kg,…` / `42,9c0d…,37,…`), the JSON
//! object `"row"` and `"checksum"` keys first (`{"row":42,"checksum":"9c0d…",…}`). Everything
//! after them is byte for byte the unsharded sweep's line (`tag` / `untag`), so the merge
//! does not re-format numbers and cannot change them. The checksum (`record_checksum`) is
//! FNV-1a 64 of the index as written, a comma and that line (newline included), 16 lower-case
//! hex digits: a record edited after it was written (a value, a quote, a trailing space, a CR,
//! an extra field, data moved to another index) no longer matches it, and the merge names it.
//!
//! **A part ends with its end line**, written when the last record is (`PartWriter`):
//!
//! ```text
//! #advisor-part-end rows=2500 checksum=0c1f9e3b27d85a64
//! ```
//!
//! `rows` is the number of records, `checksum` FNV-1a 64 of every byte of the file before the
//! end line (header, column header, records), computed as they are streamed. A part without it
//! is cut short; a part whose bytes differ from it was changed. FNV-1a is no defence against a
//! deliberate forgery (anyone can recompute it), but a copy error, a hand edit or a mix-up does
//! not survive it; a cryptographic hash would add a dependency and a slower merge for no gain
//! against that.
//!
//! Parts of the earlier layout `v1` (no checksums) are refused with a message saying so.
//!
//! Nothing here is sweep-specific but `sweep_definition` and `PartHeader::sweep`: shards,
//! the part header and the tagging work on any stream of records with a global index (e.g.
//! Monte Carlo samples, sharded the same way, with a `kind` and an id of their own).

use super::rows::RowFormat;
use super::Grid;
use crate::params::PARAMS;
use crate::problem::Problem;
use std::fmt::Write as _;
use std::io::Write;

/// The layout version of part files written by this build.
pub(crate) const PART_LAYOUT: &str = "v2";
/// Layouts of earlier builds, refused by name.
pub(crate) const OLD_LAYOUTS: [&str; 1] = ["v1"];
/// First word of a part file.
pub(crate) const PART_MAGIC: &str = "#advisor-part";
/// First word of a part's end line.
pub(crate) const PART_END: &str = "#advisor-part-end";
/// The CSV column a part puts second, and the JSON key: the record's checksum.
pub(crate) const CHECKSUM_COLUMN: &str = "checksum";
/// Most shards of one study: the merge holds one open file per part, and a count this large
/// is already far beyond any `ulimit -n`.
pub(crate) const MAX_SHARDS: usize = 100_000;
/// `kind` of a sweep's parts.
pub(crate) const SWEEP_KIND: &str = "sweep";
/// The CSV column a part puts first, and the JSON key.
pub(crate) const ROW_COLUMN: &str = "row";

/// A bad shard designation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not `I/N`.
    #[error("'{text}' is not I/N (expected two whole numbers, e.g. 0/4)")]
    Malformed {
        /// The text as given.
        text: String,
    },
    /// A shard count of 0.
    #[error("the shard count N must be at least 1, got 0")]
    ZeroCount,
    /// A shard count above the maximum.
    #[error("the shard count N must be at most {MAX_SHARDS}, got {count}")]
    TooMany {
        /// The count given.
        count: usize,
    },
    /// An index not below the count.
    #[error("shard index {index} is not below the shard count {count} (indices are 0-based: 0..={last})", last = count - 1)]
    IndexTooLarge {
        /// The index given.
        index: usize,
        /// The count given.
        count: usize,
    },
}

/// Shard `index` of `count`: the global rows `g` with `g % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole study, unsharded.
    pub(crate) const WHOLE: Shard = Shard { index: 0, count: 1 };

    pub(crate) fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 {
            return Err(ShardError::ZeroCount);
        }
        if count > MAX_SHARDS {
            return Err(ShardError::TooMany { count });
        }
        if index >= count {
            return Err(ShardError::IndexTooLarge { index, count });
        }
        Ok(Self { index, count })
    }

    /// Parse `I/N` (0-based `I`).
    pub(crate) fn parse(text: &str) -> Result<Self, ShardError> {
        let malformed = || ShardError::Malformed { text: text.into() };
        let (i, n) = text.split_once('/').ok_or_else(malformed)?;
        let whole = |s: &str| {
            let s = s.trim();
            // `usize::from_str` takes a leading `+`; an index does not need one.
            if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
                return Err(malformed());
            }
            s.parse::<usize>().map_err(|_| malformed())
        };
        Self::new(whole(i)?, whole(n)?)
    }

    pub(crate) fn index(self) -> usize {
        self.index
    }

    pub(crate) fn count(self) -> usize {
        self.count
    }

    /// Number of rows of a study of `total` rows that this shard holds.
    pub(crate) fn len(self, total: usize) -> usize {
        if self.index >= total {
            0
        } else {
            (total - self.index).div_ceil(self.count)
        }
    }

    /// Global index of the shard's `k`-th row.
    pub(crate) fn point(self, k: usize) -> usize {
        self.index + k * self.count
    }

    /// Whether global row `g` belongs to this shard.
    pub(crate) fn owns(self, g: usize) -> bool {
        g % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Self, ShardError> {
        Self::parse(s)
    }
}

/// 64-bit FNV-1a (Fowler–Noll–Vo): offset basis 0xcbf29ce484222325, prime 0x100000001b3, one
/// xor-then-multiply per byte. Fixed by its definition, so the same bytes hash the same on
/// every machine and in every run.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a64::new();
    h.update(bytes);
    h.finish()
}

/// [`fnv1a64`] over bytes given in pieces (a file as it is streamed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Fnv1a64(u64);

impl Fnv1a64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    pub(crate) fn new() -> Self {
        Self(Self::OFFSET)
    }

    pub(crate) fn update(&mut self, bytes: &[u8]) {
        self.0 = bytes
            .iter()
            .fold(self.0, |h, &b| (h ^ u64::from(b)).wrapping_mul(Self::PRIME));
    }

    pub(crate) fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self::new()
    }
}

/// The checksum of a record: [`fnv1a64`] of its index as written (`digits`), a comma and the
/// study's line (newline included).
pub(crate) fn record_checksum(digits: &[u8], line: &[u8]) -> u64 {
    let mut h = Fnv1a64::new();
    h.update(digits);
    h.update(b",");
    h.update(line);
    h.finish()
}

/// The canonical text of a sweep: what its rows' bytes depend on, and nothing else. One item a
/// line: `version`, `format`, `param NAME BITS|none` for every parameter of the table (the SI
/// value's IEEE-754 bits in hex: exact, no formatting question), `choice NAME VALUE`, then
/// `axis NAME V1,V2,…` in grid order (number axes as bits, choice axes as written, since the
/// rows repeat the text).
pub(crate) fn sweep_definition(base: &Problem, grid: &Grid, format: RowFormat) -> String {
    let bits = |v: Option<f64>| v.map_or("none".to_string(), |x| format!("{:016x}", x.to_bits()));
    let mut s = format!(
        "advisor sweep definition {PART_LAYOUT}\nversion {}\nformat {}\n",
        env!("CARGO_PKG_VERSION"),
        format.name()
    );
    for p in PARAMS {
        let _ = writeln!(s, "param {} {}", p.name, bits(p.get(&base.params)));
    }
    for (name, value) in [
        ("response_model", base.response_model.name()),
        ("direction", base.direction.name()),
        ("cavitation", base.cavitation.name()),
        ("physics", base.physics.name()),
    ] {
        let _ = writeln!(s, "choice {name} {value}");
    }
    for a in grid.axes() {
        let values: Vec<String> = match &a.values {
            super::Values::Numbers(v) => v.iter().map(|&x| bits(x)).collect(),
            super::Values::Choices(v) => v.clone(),
        };
        let _ = writeln!(s, "axis {} {}", a.name, values.join(","));
    }
    s
}

/// The identity of a sweep: [`fnv1a64`] of its [`sweep_definition`].
pub(crate) fn sweep_id(base: &Problem, grid: &Grid, format: RowFormat) -> u64 {
    fnv1a64(sweep_definition(base, grid, format).as_bytes())
}

/// The first line of a part file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PartHeader {
    /// What the records are (`SWEEP_KIND`).
    pub kind: String,
    /// Identity of the whole study (`sweep_id`).
    pub id: u64,
    /// Which shard the part holds.
    pub shard: Shard,
    /// Rows of the whole study.
    pub points: usize,
    /// The rows' format.
    pub format: RowFormat,
    /// Version of the advisor that wrote it (also inside `id`; here for messages).
    pub version: String,
    /// A Monte Carlo study's seed (also inside `id`; here so that the merge can report it),
    /// written as a last `seed=` word; `None` for a sweep.
    pub seed: Option<u64>,
    /// The fingerprint of the machine the study ran on (also inside `id`), a `problem=` word;
    /// `None` in a part that names none.
    pub problem: Option<String>,
}

impl PartHeader {
    /// The header of shard `shard` of a sweep.
    pub(crate) fn sweep(base: &Problem, grid: &Grid, format: RowFormat, shard: Shard) -> Self {
        Self {
            kind: SWEEP_KIND.into(),
            id: sweep_id(base, grid, format),
            shard,
            points: grid.len(),
            format,
            version: env!("CARGO_PKG_VERSION").into(),
            seed: None,
            problem: Some(base.fingerprint()),
        }
    }

    /// The line, `\n` included.
    pub(crate) fn line(&self) -> String {
        let seed = self.seed.map(|s| format!(" seed={s}")).unwrap_or_default();
        let problem = self
            .problem
            .as_ref()
            .map(|p| format!(" problem={p}"))
            .unwrap_or_default();
        format!(
            "{PART_MAGIC} {PART_LAYOUT} kind={} id={:016x} shard={} points={} format={} version={}{seed}{problem}\n",
            self.kind,
            self.id,
            self.shard,
            self.points,
            self.format.name(),
            self.version
        )
    }

    /// Rows this part must hold.
    pub(crate) fn rows(&self) -> usize {
        self.shard.len(self.points)
    }

    /// Parse a part's first line (with or without its newline); the error says what is wrong.
    pub(crate) fn parse(line: &str) -> Result<Self, String> {
        let mut words = line.trim_end_matches(['\n', '\r']).split(' ');
        if words.next() != Some(PART_MAGIC) {
            return Err(format!("its first line does not start with '{PART_MAGIC}'"));
        }
        match words.next() {
            Some(PART_LAYOUT) => {}
            Some(old) if OLD_LAYOUTS.contains(&old) => {
                return Err(format!(
                    "it was written by an earlier advisor (part layout {old}, without checksums; \
                     this advisor reads {PART_LAYOUT}): run the shards again with this advisor"
                ))
            }
            other => {
                return Err(format!(
                    "part layout {} (this advisor reads {PART_LAYOUT})",
                    other.unwrap_or("missing")
                ))
            }
        }
        let fields: Vec<(&str, &str)> = words.filter_map(|w| w.split_once('=')).collect();
        let get = |key: &str| {
            fields
                .iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| *v)
                .ok_or_else(|| format!("its header has no {key}="))
        };
        let bad = |key: &str, v: &str| format!("its header has a bad {key}={v}");
        let id = get("id")?;
        let shard = get("shard")?;
        let points = get("points")?;
        let format = get("format")?;
        Ok(Self {
            kind: get("kind")?.into(),
            id: u64::from_str_radix(id, 16).map_err(|_| bad("id", id))?,
            shard: Shard::parse(shard).map_err(|_| bad("shard", shard))?,
            points: points.parse().map_err(|_| bad("points", points))?,
            format: RowFormat::from_name(format).ok_or_else(|| bad("format", format))?,
            version: get("version")?.into(),
            seed: match get("seed") {
                Ok(v) => Some(v.parse().map_err(|_| bad("seed", v))?),
                Err(_) => None,
            },
            problem: get("problem").ok().map(str::to_string),
        })
    }

    /// Same study: kind, id, shard count and size.
    pub(super) fn same_study(&self, other: &Self) -> bool {
        self.kind == other.kind
            && self.id == other.id
            && self.shard.count == other.shard.count
            && self.points == other.points
            && self.format == other.format
    }

    pub(super) fn describe(&self) -> String {
        format!(
            "{} {:016x} (advisor {}, {}, {} points, {} shards{})",
            self.kind,
            self.id,
            self.version,
            self.format.name(),
            self.points,
            self.shard.count,
            self.problem
                .as_ref()
                .map(|p| format!(", problem {p}"))
                .unwrap_or_default()
        )
    }
}

/// A part's CSV column header from the study's: `row` and `checksum` first.
pub(crate) fn tag_header(header: &str) -> String {
    format!("{ROW_COLUMN},{CHECKSUM_COLUMN},{header}")
}

/// A part's record: the study's `line` (`\n` included) with global index `g` and its
/// [`record_checksum`] in front.
pub(crate) fn tag(format: RowFormat, g: usize, line: &str) -> String {
    let digits = g.to_string();
    let sum = record_checksum(digits.as_bytes(), line.as_bytes());
    match format {
        RowFormat::Csv => format!("{digits},{sum:016x},{line}"),
        RowFormat::Json => {
            let front = format!("{{\"{ROW_COLUMN}\":{digits},\"{CHECKSUM_COLUMN}\":\"{sum:016x}\"");
            match line.strip_prefix('{') {
                Some(rest) if rest.starts_with('}') => format!("{front}{rest}"),
                Some(rest) => format!("{front},{rest}"),
                // Not an object: nothing this crate writes; kept whole behind the index.
                None => format!("{front}}}{line}"),
            }
        }
    }
}

/// A record taken apart by [`untag`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tagged {
    /// The global index.
    pub row: usize,
    /// The checksum the record carries.
    pub checksum: u64,
    /// Whether it matches the record's index and line.
    pub intact: bool,
}

/// The inverse of [`tag`]: the index and checksum of `record`, its study's line appended to
/// `line`. `None` when the record does not start with an index and a checksum (16 lower-case
/// hex digits) in the part's form.
pub(crate) fn untag(format: RowFormat, record: &[u8], line: &mut Vec<u8>) -> Option<Tagged> {
    let rest = match format {
        RowFormat::Csv => record,
        RowFormat::Json => record.strip_prefix(format!("{{\"{ROW_COLUMN}\":").as_bytes())?,
    };
    let n = rest.iter().take_while(|b| b.is_ascii_digit()).count();
    let (digits, rest) = rest.split_at(n);
    let row: usize = std::str::from_utf8(digits).ok()?.parse().ok()?;
    let rest = match format {
        RowFormat::Csv => rest.strip_prefix(b",")?,
        RowFormat::Json => rest.strip_prefix(format!(",\"{CHECKSUM_COLUMN}\":\"").as_bytes())?,
    };
    let hex = rest.get(..16)?;
    if !hex.iter().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f')) {
        return None;
    }
    let checksum = u64::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?;
    let after = &rest[16..];
    let start = line.len();
    match (format, after) {
        (RowFormat::Csv, [b',', tail @ ..]) => line.extend_from_slice(tail),
        (RowFormat::Json, [b'"', b',', tail @ ..]) => {
            line.push(b'{');
            line.extend_from_slice(tail);
        }
        (RowFormat::Json, [b'"', tail @ ..]) if tail.first() == Some(&b'}') => {
            line.push(b'{');
            line.extend_from_slice(tail);
        }
        _ => return None,
    }
    let intact = record_checksum(digits, &line[start..]) == checksum;
    Some(Tagged {
        row,
        checksum,
        intact,
    })
}

/// A part's last line, `\n` included: the number of records and the checksum of every byte
/// before it.
pub(crate) fn end_line(rows: usize, checksum: u64) -> String {
    format!("{PART_END} rows={rows} checksum={checksum:016x}\n")
}

/// Parse a part's end line (with its newline): `(rows, checksum)`.
pub(crate) fn parse_end_line(line: &[u8]) -> Option<(usize, u64)> {
    let text = std::str::from_utf8(line.strip_suffix(b"\n")?).ok()?;
    let rest = text.strip_prefix(PART_END)?.strip_prefix(" rows=")?;
    let (rows, sum) = rest.split_once(" checksum=")?;
    let canonical = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !canonical(rows)
        || sum.len() != 16
        || !sum.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
    {
        return None;
    }
    Some((rows.parse().ok()?, u64::from_str_radix(sum, 16).ok()?))
}

/// Writes one part file as it is streamed: the header line and (CSV) the column header before
/// the first record (or at `PartWriter::finish` for a shard without rows), each record tagged
/// (`tag`), and the end line (`end_line`) with the checksum of everything before it.
pub(crate) struct PartWriter<W: Write> {
    out: W,
    format: RowFormat,
    /// The header lines, until written.
    pending: Option<String>,
    hash: Fnv1a64,
    rows: usize,
}

impl<W: Write> PartWriter<W> {
    /// A part described by `header`; `columns` is the study's CSV column header line (`\n`
    /// included), `None` for JSON lines.
    pub(crate) fn new(out: W, header: &PartHeader, columns: Option<&str>) -> Self {
        let mut pending = header.line();
        if let Some(c) = columns {
            pending.push_str(&tag_header(c));
        }
        Self {
            out,
            format: header.format,
            pending: Some(pending),
            hash: Fnv1a64::new(),
            rows: 0,
        }
    }

    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.hash.update(bytes);
        self.out.write_all(bytes)
    }

    fn start(&mut self) -> std::io::Result<()> {
        match self.pending.take() {
            Some(p) => self.put(p.as_bytes()),
            None => Ok(()),
        }
    }

    /// Global row `g`, the study's `line` (`\n` included).
    pub(crate) fn record(&mut self, g: usize, line: &str) -> std::io::Result<()> {
        self.start()?;
        let record = tag(self.format, g, line);
        self.put(record.as_bytes())?;
        self.rows += 1;
        Ok(())
    }

    pub(crate) fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Write the end line, flush, and give the writer back.
    pub(crate) fn finish(mut self) -> std::io::Result<W> {
        self.start()?;
        let end = end_line(self.rows, self.hash.finish());
        self.out.write_all(end.as_bytes())?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // From the FNV reference (Noll's test suite): "", "a", "foobar".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn shards_partition_the_rows() {
        for total in [0, 1, 5, 25, 26, 10_000] {
            for count in [1, 2, 3, 4, 7, 30] {
                let mut seen = vec![0u8; total];
                for i in 0..count {
                    let s = Shard::new(i, count).unwrap();
                    for k in 0..s.len(total) {
                        let g = s.point(k);
                        assert!(s.owns(g) && g < total, "{s}: {g}");
                        seen[g] += 1;
                    }
                    // The next one would be past the end.
                    assert!(s.point(s.len(total)) >= total);
                }
                assert!(seen.iter().all(|&n| n == 1), "{total} rows, {count} shards");
            }
        }
        assert_eq!(Shard::new(1, 4).unwrap().len(10), 3); // 1, 5, 9
        assert_eq!(Shard::new(3, 4).unwrap().len(10), 2); // 3, 7
        assert_eq!(Shard::new(5, 8).unwrap().len(5), 0);
    }

    #[test]
    fn bad_shards_are_refused() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard::new(2, 4).unwrap());
        assert_eq!(Shard::parse(" 0 / 1 ").unwrap(), Shard::WHOLE);
        assert_eq!(
            Shard::parse("4/4"),
            Err(ShardError::IndexTooLarge { index: 4, count: 4 })
        );
        assert_eq!(Shard::parse("0/0"), Err(ShardError::ZeroCount));
        assert_eq!(
            Shard::parse("0/100001"),
            Err(ShardError::TooMany { count: 100_001 })
        );
        assert!(Shard::parse("99999/100000").is_ok());
        for text in [
            "",
            "3",
            "1/",
            "/4",
            "-1/4",
            "+1/4",
            "1.5/4",
            "a/b",
            "1/4/2",
            "99999999999999999999999/4",
        ] {
            assert!(
                matches!(Shard::parse(text), Err(ShardError::Malformed { .. })),
                "{text}"
            );
        }
        let e = Shard::parse("4/4").unwrap_err().to_string();
        assert!(e.contains("0-based") && e.contains("0..=3"), "{e}");
    }

    #[test]
    fn tag_and_untag_are_inverse() {
        let sum = |line: &str| record_checksum(b"12", line.as_bytes());
        let cases = [
            (
                RowFormat::Csv,
                "37,0.00032,,\"a, b\"\n",
                format!(
                    "12,{:016x},37,0.00032,,\"a, b\"\n",
                    sum("37,0.00032,,\"a, b\"\n")
                ),
            ),
            (
                RowFormat::Json,
                "{\"mass_kg\":37,\"error\":null}\n",
                format!(
                    "{{\"row\":12,\"checksum\":\"{:016x}\",\"mass_kg\":37,\"error\":null}}\n",
                    sum("{\"mass_kg\":37,\"error\":null}\n")
                ),
            ),
            (
                RowFormat::Json,
                "{}\n",
                format!("{{\"row\":12,\"checksum\":\"{:016x}\"}}\n", sum("{}\n")),
            ),
        ];
        for (format, line, record) in cases {
            assert_eq!(tag(format, 12, line), record);
            let mut back = Vec::new();
            let t = untag(format, record.as_bytes(), &mut back).unwrap();
            assert_eq!((t.row, t.checksum, t.intact), (12, sum(line), true));
            assert_eq!(back, line.as_bytes());
        }
        // The checksum by hand: FNV-1a of "12,x\n".
        assert_eq!(record_checksum(b"12", b"x\n"), fnv1a64(b"12,x\n"));
        let mut sink = Vec::new();
        assert_eq!(untag(RowFormat::Csv, b"x,1\n", &mut sink), None);
        assert_eq!(untag(RowFormat::Csv, b"1,x\n", &mut sink), None);
        // Upper-case or short hex is not what a writer writes.
        let good = tag(RowFormat::Csv, 3, "7\n");
        assert_eq!(
            untag(RowFormat::Csv, b"3,ABCDEF0123456789,7\n", &mut sink),
            None
        );
        assert_eq!(untag(RowFormat::Csv, b"1,0123,7\n", &mut sink), None);
        assert_eq!(
            untag(RowFormat::Json, b"{\"mass_kg\":1}\n", &mut sink),
            None
        );
        // Edited after tagging: still parsed, no longer intact.
        let edited = good.replace(",7", ",8");
        let t = untag(RowFormat::Csv, edited.as_bytes(), &mut sink).unwrap();
        assert!(!t.intact);
        // The index as written counts: 03 is not 3.
        let padded = format!("0{good}");
        assert!(
            !untag(RowFormat::Csv, padded.as_bytes(), &mut sink)
                .unwrap()
                .intact
        );
    }

    #[test]
    fn a_part_ends_with_the_checksum_of_everything_before_its_end_line() {
        let header = PartHeader {
            kind: SWEEP_KIND.into(),
            id: 7,
            shard: Shard::new(1, 2).unwrap(),
            points: 4,
            format: RowFormat::Csv,
            version: env!("CARGO_PKG_VERSION").into(),
            seed: None,
            problem: None,
        };
        let mut w = PartWriter::new(Vec::new(), &header, Some("x\n"));
        w.record(1, "10\n").unwrap();
        w.record(3, "30\n").unwrap();
        let bytes = w.finish().unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let (body, end) = text.split_at(text.rfind(PART_END).unwrap());
        assert_eq!(
            parse_end_line(end.as_bytes()),
            Some((2, fnv1a64(body.as_bytes())))
        );
        assert_eq!(end, end_line(2, fnv1a64(body.as_bytes())));
        assert!(body.starts_with(&header.line()));
        assert!(body.contains("\nrow,checksum,x\n1,"), "{body}");
        // A shard without rows still has its headers and end line.
        let empty = PartWriter::new(Vec::new(), &header, Some("x\n"))
            .finish()
            .unwrap();
        let empty = String::from_utf8(empty).unwrap();
        assert_eq!(empty.lines().count(), 3, "{empty}");
        assert!(empty.ends_with(&end_line(
            0,
            fnv1a64(empty.rsplit_once(PART_END).unwrap().0.as_bytes())
        )));
        for bad in [
            "#advisor-part-end rows=2 checksum=0123\n",
            "#advisor-part-end rows=+2 checksum=0123456789abcdef\n",
            "#advisor-part-end rows=2 checksum=0123456789abcdef",
            "#advisor-part-end rows=2 checksum=0123456789ABCDEF\n",
            "#advisor-part-end rows=2 checksum=0123456789abcdef \n",
        ] {
            assert_eq!(parse_end_line(bad.as_bytes()), None, "{bad}");
        }
    }

    #[test]
    fn a_header_line_round_trips() {
        let h = PartHeader {
            kind: SWEEP_KIND.into(),
            id: 0x05f0_c2b0_e9d4_e1a3,
            shard: Shard::new(2, 4).unwrap(),
            points: 10_000,
            format: RowFormat::Csv,
            version: "0.1.0".into(),
            seed: None,
            problem: Some("4d424ddeecaaf8ff".into()),
        };
        let line = h.line();
        assert_eq!(
            line,
            "#advisor-part v2 kind=sweep id=05f0c2b0e9d4e1a3 shard=2/4 points=10000 format=csv version=0.1.0 problem=4d424ddeecaaf8ff\n"
        );
        assert_eq!(PartHeader::parse(&line), Ok(h));
        assert!(PartHeader::parse("mass_kg,opening_m")
            .unwrap_err()
            .contains("#advisor-part"));
        assert!(PartHeader::parse("#advisor-part v9 kind=sweep")
            .unwrap_err()
            .contains("v9"));
        let e = PartHeader::parse(&line.replace(" v2 ", " v1 ")).unwrap_err();
        assert!(
            e.contains("earlier advisor") && e.contains("run the shards again"),
            "{e}"
        );
        let e = PartHeader::parse(&line.replace("shard=2/4", "shard=4/4")).unwrap_err();
        assert!(e.contains("shard=4/4"), "{e}");
        let e = PartHeader::parse(&line.replace(" points=10000", "")).unwrap_err();
        assert!(e.contains("points="), "{e}");
    }

    #[test]
    fn definitions_differ_where_the_rows_would() {
        let base = Problem::default();
        let grid = Grid::parse(
            &[("mass".into(), "17,27kg".into())],
            &crate::study::Origin::Given,
        )
        .unwrap();
        let id = sweep_id(&base, &grid, RowFormat::Csv);
        assert_eq!(id, sweep_id(&base.clone(), &grid.clone(), RowFormat::Csv));
        assert_ne!(id, sweep_id(&base, &grid, RowFormat::Json));
        let mut other = base.clone();
        other.set_text("bulk_modulus", "1500MPa").unwrap();
        assert_ne!(id, sweep_id(&other, &grid, RowFormat::Csv));
        let finer = Grid::parse(
            &[("mass".into(), "17,27.000001kg".into())],
            &crate::study::Origin::Given,
        )
        .unwrap();
        assert_ne!(id, sweep_id(&base, &finer, RowFormat::Csv));
        // The [sweep] table text of the problem file is not the grid: it does not count.
        let mut tabled = base.clone();
        tabled.sweep = vec![("opening".into(), "0.1mm".into())];
        assert_eq!(id, sweep_id(&tabled, &grid, RowFormat::Csv));
        let def = sweep_definition(&base, &grid, RowFormat::Csv);
        assert!(def.contains("\nparam mass 4042800000000000\n"), "{def}"); // 37 kg
        assert!(
            def.contains("\naxis mass 4031000000000000,403b000000000000\n"),
            "{def}"
        );
        assert!(def.contains("\nparam throttle_a none\n"), "{def}");
    }
}
