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
//! #advisor-part v1 kind=sweep id=5f0c2b0e9d4e1a37 shard=2/4 points=10000 format=csv version=0.1.0
//! ```
//!
//! `id` is [`sweep_id`]: the 64-bit FNV-1a hash ([`fnv1a64`]) of the sweep's canonical
//! definition ([`sweep_definition`]): the advisor version, the output format, every parameter
//! of the resolved base problem (after the problem file, the flags and `--set`) as the exact
//! bits of its SI value, the choices, and the grid's axes with their values. It does not
//! depend on the machine, the run, the thread count, file paths or the shard. FNV-1a is a
//! fixed, documented function (unlike std's randomly seeded hasher) and is enough to catch
//! mixed-up parts; it is no defence against forgery. A `#` line, not a JSON object or a CSV
//! row, so that a part fed by mistake to a reader of sweeps fails loudly instead of being read
//! as a data row.
//!
//! **Records carry their global 0-based index** in front: the CSV line gets a `row` column
//! first (`row,mass_kg,…` / `42,37,…`), the JSON object a `"row"` key first (`{"row":42,…}`).
//! Everything after it is byte for byte the unsharded sweep's line ([`tag`] / [`untag`]), so
//! the merge does not re-format numbers and cannot change them.
//!
//! Nothing here is sweep-specific but [`sweep_definition`] and [`PartHeader::sweep`]: shards,
//! the part header and the tagging work on any stream of records with a global index (e.g.
//! Monte Carlo samples, sharded the same way, with a `kind` and an id of their own).

use super::rows::RowFormat;
use super::Grid;
use crate::params::PARAMS;
use crate::problem::Problem;
use std::fmt::Write as _;

/// The layout version of part files written by this build.
pub const PART_LAYOUT: &str = "v1";
/// First word of a part file.
pub const PART_MAGIC: &str = "#advisor-part";
/// `kind` of a sweep's parts.
pub const SWEEP_KIND: &str = "sweep";
/// The CSV column a part puts first, and the JSON key.
pub const ROW_COLUMN: &str = "row";

/// A bad shard designation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("'{text}' is not I/N (expected two whole numbers, e.g. 0/4)")]
    Malformed { text: String },
    #[error("the shard count N must be at least 1, got 0")]
    ZeroCount,
    #[error("shard index {index} is not below the shard count {count} (indices are 0-based: 0..={last})", last = count - 1)]
    IndexTooLarge { index: usize, count: usize },
}

/// Shard `index` of `count`: the global rows `g` with `g % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole study, unsharded.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 {
            return Err(ShardError::ZeroCount);
        }
        if index >= count {
            return Err(ShardError::IndexTooLarge { index, count });
        }
        Ok(Self { index, count })
    }

    /// Parse `I/N` (0-based `I`).
    pub fn parse(text: &str) -> Result<Self, ShardError> {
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

    pub fn index(self) -> usize {
        self.index
    }

    pub fn count(self) -> usize {
        self.count
    }

    /// Number of rows of a study of `total` rows that this shard holds.
    pub fn len(self, total: usize) -> usize {
        if self.index >= total {
            0
        } else {
            (total - self.index).div_ceil(self.count)
        }
    }

    /// Whether the shard of a study of `total` rows holds none.
    pub fn is_empty(self, total: usize) -> bool {
        self.len(total) == 0
    }

    /// Global index of the shard's `k`-th row.
    pub fn point(self, k: usize) -> usize {
        self.index + k * self.count
    }

    /// Whether global row `g` belongs to this shard.
    pub fn owns(self, g: usize) -> bool {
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
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

/// The canonical text of a sweep: what its rows' bytes depend on, and nothing else. One item a
/// line: `version`, `format`, `param NAME BITS|none` for every parameter of the table (the SI
/// value's IEEE-754 bits in hex: exact, no formatting question), `choice NAME VALUE`, then
/// `axis NAME V1,V2,…` in grid order (number axes as bits, choice axes as written, since the
/// rows repeat the text).
pub fn sweep_definition(base: &Problem, grid: &Grid, format: RowFormat) -> String {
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
pub fn sweep_id(base: &Problem, grid: &Grid, format: RowFormat) -> u64 {
    fnv1a64(sweep_definition(base, grid, format).as_bytes())
}

/// The first line of a part file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PartHeader {
    /// What the records are ([`SWEEP_KIND`]).
    pub kind: String,
    /// Identity of the whole study ([`sweep_id`]).
    pub id: u64,
    pub shard: Shard,
    /// Rows of the whole study.
    pub points: usize,
    pub format: RowFormat,
    /// Version of the advisor that wrote it (also inside `id`; here for messages).
    pub version: String,
    /// A Monte Carlo study's seed (also inside `id`; here so that the merge can report it),
    /// written as a last `seed=` word; `None` for a sweep.
    pub seed: Option<u64>,
}

impl PartHeader {
    /// The header of shard `shard` of a sweep.
    pub fn sweep(base: &Problem, grid: &Grid, format: RowFormat, shard: Shard) -> Self {
        Self {
            kind: SWEEP_KIND.into(),
            id: sweep_id(base, grid, format),
            shard,
            points: grid.len(),
            format,
            version: env!("CARGO_PKG_VERSION").into(),
            seed: None,
        }
    }

    /// The line, `\n` included.
    pub fn line(&self) -> String {
        let seed = self.seed.map(|s| format!(" seed={s}")).unwrap_or_default();
        format!(
            "{PART_MAGIC} {PART_LAYOUT} kind={} id={:016x} shard={} points={} format={} version={}{seed}\n",
            self.kind,
            self.id,
            self.shard,
            self.points,
            self.format.name(),
            self.version
        )
    }

    /// Rows this part must hold.
    pub fn rows(&self) -> usize {
        self.shard.len(self.points)
    }

    /// Parse a part's first line (with or without its newline); the error says what is wrong.
    pub fn parse(line: &str) -> Result<Self, String> {
        let mut words = line.trim_end_matches(['\n', '\r']).split(' ');
        if words.next() != Some(PART_MAGIC) {
            return Err(format!("its first line does not start with '{PART_MAGIC}'"));
        }
        match words.next() {
            Some(PART_LAYOUT) => {}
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
            "{} {:016x} (advisor {}, {}, {} points, {} shards)",
            self.kind,
            self.id,
            self.version,
            self.format.name(),
            self.points,
            self.shard.count
        )
    }
}

/// A part's CSV column header from the study's: `row` first.
pub fn tag_header(header: &str) -> String {
    format!("{ROW_COLUMN},{header}")
}

/// A part's record: the study's `line` (`\n` included) with global index `g` in front.
pub fn tag(format: RowFormat, g: usize, line: &str) -> String {
    match format {
        RowFormat::Csv => format!("{g},{line}"),
        RowFormat::Json => match line.strip_prefix('{') {
            Some(rest) if rest.starts_with('}') => format!("{{\"{ROW_COLUMN}\":{g}{rest}"),
            Some(rest) => format!("{{\"{ROW_COLUMN}\":{g},{rest}"),
            // Not an object: nothing this crate writes; kept whole behind the index.
            None => format!("{{\"{ROW_COLUMN}\":{g}}}{line}"),
        },
    }
}

/// The inverse of [`tag`]: the global index and the study's line, appended to `line`.
pub fn untag(format: RowFormat, record: &[u8], line: &mut Vec<u8>) -> Option<usize> {
    let rest = match format {
        RowFormat::Csv => record,
        RowFormat::Json => record.strip_prefix(format!("{{\"{ROW_COLUMN}\":").as_bytes())?,
    };
    let digits = rest.iter().take_while(|b| b.is_ascii_digit()).count();
    let g: usize = std::str::from_utf8(&rest[..digits]).ok()?.parse().ok()?;
    let after = &rest[digits..];
    match (format, after.first()) {
        (RowFormat::Csv, Some(b',')) => line.extend_from_slice(&after[1..]),
        (RowFormat::Json, Some(b',')) => {
            line.push(b'{');
            line.extend_from_slice(&after[1..]);
        }
        (RowFormat::Json, Some(b'}')) => {
            line.push(b'{');
            line.extend_from_slice(after);
        }
        _ => return None,
    }
    Some(g)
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
        assert!(Shard::new(5, 8).unwrap().is_empty(5));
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
        let cases = [
            (
                RowFormat::Csv,
                "37,0.00032,,\"a, b\"\n",
                "12,37,0.00032,,\"a, b\"\n",
            ),
            (
                RowFormat::Json,
                "{\"mass_kg\":37,\"error\":null}\n",
                "{\"row\":12,\"mass_kg\":37,\"error\":null}\n",
            ),
            (RowFormat::Json, "{}\n", "{\"row\":12}\n"),
        ];
        for (format, line, record) in cases {
            assert_eq!(tag(format, 12, line), record);
            let mut back = Vec::new();
            assert_eq!(untag(format, record.as_bytes(), &mut back), Some(12));
            assert_eq!(back, line.as_bytes());
        }
        let mut sink = Vec::new();
        assert_eq!(untag(RowFormat::Csv, b"x,1\n", &mut sink), None);
        assert_eq!(
            untag(RowFormat::Json, b"{\"mass_kg\":1}\n", &mut sink),
            None
        );
        assert_eq!(untag(RowFormat::Json, b"{\"row\":1x}\n", &mut sink), None);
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
        };
        let line = h.line();
        assert_eq!(
            line,
            "#advisor-part v1 kind=sweep id=05f0c2b0e9d4e1a3 shard=2/4 points=10000 format=csv version=0.1.0\n"
        );
        assert_eq!(PartHeader::parse(&line), Ok(h));
        assert!(PartHeader::parse("mass_kg,opening_m")
            .unwrap_err()
            .contains("#advisor-part"));
        assert!(PartHeader::parse("#advisor-part v9 kind=sweep")
            .unwrap_err()
            .contains("v9"));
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
