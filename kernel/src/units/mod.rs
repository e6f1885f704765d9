//! Physical quantities at the edges of the program.
//!
//! Everything inside `advisor` is SI (m, s, kg, N, Pa, m³). Units appear only
//! where text comes in (command line, TOML) and where text goes out (reports).
//! This module turns text such as `0.32mm` or `0ms..50ms:11` into SI numbers,
//! and SI numbers back into readable text such as `20.63 MPa`.
//!
//! # Grammar
//!
//! ```text
//! list      = element { "," element }
//! element   = quantity | range
//! range     = quantity ".." quantity ":" COUNT        (COUNT: whole number >= 1)
//! quantity  = number [ " "* unit ]
//! number    = [ "+" | "-" ] digits [ "." digits ] [ ("e" | "E") [ "+" | "-" ] digits ]
//!             (".5" and "5." are accepted too)
//! ```
//!
//! Whitespace around elements and between a number and its unit is ignored.
//!
//! * A bare number (no unit) is SI.
//! * A bare **pressure** (or bulk modulus) whose absolute value is below 1000
//!   and not zero is rejected, because `20.63` Pa is almost certainly a typo
//!   for `20.63MPa`; the error says `did you mean 20.63MPa?`.
//! * In a list, a unit written on the **last** element applies to every
//!   element that has no unit of its own: `0.12,0.22,0.32mm` is three lengths
//!   in mm. Elements with their own unit keep it.
//! * A range `START..END:COUNT` gives COUNT evenly spaced values, both ends
//!   included. If only one end carries a unit, the other end uses it too
//!   (`0..50ms:11`). COUNT = 1 is allowed only when START equals END.
//!   A range without any unit takes the list's last-element unit like any
//!   other element. Ranges and values mix: `0,5ms..50ms:10`.
//! * NaN and infinities are rejected everywhere.
//!
//! # Units
//!
//! Unit symbols are case-sensitive. `µ` (micro sign or Greek mu) may be
//! written `u`; `^2`/`²` and `^3`/`³` may be written `2` and `3`; `·` may be
//! written `*`.
//!
//! | dimension            | SI          | accepted units                                         |
//! |----------------------|-------------|--------------------------------------------------------|
//! | dimensionless        | (none)      | `%` (= 0.01)                                           |
//! | mass                 | kg          | kg, g, t                                               |
//! | length               | m           | m, mm, cm, um, µm                                      |
//! | area                 | m2          | m2, cm2, mm2 (also m^2, cm^2, mm^2)                    |
//! | volume               | m3          | m3, cm3, mm3, l, L, ml, cc (also ^3 forms)             |
//! | time                 | s           | s, ms, us, µs, min                                     |
//! | pressure, bulk mod.  | Pa          | Pa, kPa, MPa, GPa, bar, mbar, psi, atm                 |
//! | force                | N           | N, kN                                                  |
//! | velocity             | m/s         | m/s, mm/s, cm/s                                        |
//! | density              | kg/m3       | kg/m3, kg/m^3, g/cm3                                   |
//! | stiffness            | N/m         | N/m, N/mm, kN/m, MN/m                                  |
//! | damping              | N*s/m       | N*s/m, Ns/m, N·s/m, N*s/mm                             |
//! | leakage, flow gain   | m3/(s*Pa)   | m3/(s*Pa), m3/s/Pa, l/min/bar                          |
//! | flow                 | m3/s        | m3/s, l/min, L/min, l/s                                |
//!
//! psi = 6894.757293168 Pa, atm = 101325 Pa, bar = 1e5 Pa,
//! 1 l/min/bar = 1e-3 / 60 / 1e5 m³/(s·Pa).

use std::fmt::Write as _;

mod format;
pub use format::*;

/// The physical dimension a piece of text is expected to have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dim {
    /// A plain number (ratios, counts, coefficients); `%` is accepted.
    Dimensionless,
    /// kg
    Mass,
    /// m
    Length,
    /// m²
    Area,
    /// m³
    Volume,
    /// s
    Time,
    /// Pa; bare values below 1000 are rejected.
    Pressure,
    /// N
    Force,
    /// m/s
    Velocity,
    /// kg/m³
    Density,
    /// N/m
    Stiffness,
    /// N·s/m
    Damping,
    /// m³/(s·Pa)
    Leakage,
    /// m³/(s·Pa), same units as [`Dim::Leakage`].
    FlowGain,
    /// Pa, same units and rules as [`Dim::Pressure`].
    BulkModulus,
    /// m³/s
    Flow,
}

impl Dim {
    /// Every dimension, in declaration order.
    pub const ALL: [Dim; 16] = [
        Dim::Dimensionless,
        Dim::Mass,
        Dim::Length,
        Dim::Area,
        Dim::Volume,
        Dim::Time,
        Dim::Pressure,
        Dim::Force,
        Dim::Velocity,
        Dim::Density,
        Dim::Stiffness,
        Dim::Damping,
        Dim::Leakage,
        Dim::FlowGain,
        Dim::BulkModulus,
        Dim::Flow,
    ];

    /// The SI unit symbol (ASCII); empty for [`Dim::Dimensionless`].
    pub fn si_unit(self) -> &'static str {
        match self {
            Dim::Dimensionless => "",
            Dim::Mass => "kg",
            Dim::Length => "m",
            Dim::Area => "m2",
            Dim::Volume => "m3",
            Dim::Time => "s",
            Dim::Pressure | Dim::BulkModulus => "Pa",
            Dim::Force => "N",
            Dim::Velocity => "m/s",
            Dim::Density => "kg/m3",
            Dim::Stiffness => "N/m",
            Dim::Damping => "N*s/m",
            Dim::Leakage | Dim::FlowGain => "m3/(s*Pa)",
            Dim::Flow => "m3/s",
        }
    }

    /// Lower-case English name, as used in messages: `"pressure"`, `"length"`, ...
    pub fn name(self) -> &'static str {
        match self {
            Dim::Dimensionless => "dimensionless",
            Dim::Mass => "mass",
            Dim::Length => "length",
            Dim::Area => "area",
            Dim::Volume => "volume",
            Dim::Time => "time",
            Dim::Pressure => "pressure",
            Dim::Force => "force",
            Dim::Velocity => "velocity",
            Dim::Density => "density",
            Dim::Stiffness => "stiffness",
            Dim::Damping => "damping",
            Dim::Leakage => "leakage",
            Dim::FlowGain => "flow gain",
            Dim::BulkModulus => "bulk modulus",
            Dim::Flow => "flow",
        }
    }

    /// The dimension whose unit table this one shares.
    fn family(self) -> Dim {
        match self {
            Dim::BulkModulus => Dim::Pressure,
            Dim::FlowGain => Dim::Leakage,
            d => d,
        }
    }

    /// Whether the bare-below-1000 rule applies.
    fn is_pressure_like(self) -> bool {
        self.family() == Dim::Pressure
    }

    /// A typical unit for examples in messages.
    fn example_unit(self) -> &'static str {
        match self {
            Dim::Dimensionless => "",
            Dim::Mass => "kg",
            Dim::Length => "mm",
            Dim::Area => "mm2",
            Dim::Volume => "l",
            Dim::Time => "ms",
            Dim::Pressure => "MPa",
            Dim::BulkModulus => "GPa",
            Dim::Force => "N",
            Dim::Velocity => "mm/s",
            Dim::Density => "kg/m3",
            Dim::Stiffness => "N/mm",
            Dim::Damping => "N*s/m",
            Dim::Leakage | Dim::FlowGain => "l/min/bar",
            Dim::Flow => "l/min",
        }
    }
}

impl std::fmt::Display for Dim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `"a length"`, `"an area"`, `"a dimensionless number"`.
fn expected_phrase(dim: Dim) -> String {
    match dim {
        Dim::Dimensionless => "a dimensionless number".to_string(),
        d => with_article(d.name()),
    }
}

/// `"a mass"`, `"an area"`.
fn with_article(word: &str) -> String {
    let an = word
        .chars()
        .next()
        .is_some_and(|c| matches!(c, 'a' | 'e' | 'i' | 'o' | 'u'));
    format!("{} {word}", if an { "an" } else { "a" })
}

/// Example text for a range of this dimension, e.g. `0mm..10mm:11`.
fn range_example(dim: Dim) -> String {
    let u = dim.example_unit();
    format!("0{u}..10{u}:11")
}

/// Why a piece of text could not be read as a quantity.
///
/// Every message starts with the offending text in quotes and says what was
/// expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// Nothing (or only whitespace) was given.
    #[error("{}: empty, expected {}", quote(.text), expected_phrase(*.dim))]
    Empty {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
    },

    /// The text does not start with a number.
    #[error("{}: not a number (expected {}, e.g. 2{})", quote(.text), expected_phrase(*.dim), .dim.example_unit())]
    NotANumber {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
    },

    /// NaN, an infinity, or a value that overflows once converted to SI.
    #[error("{}: not a finite number (expected {})", quote(.text), expected_phrase(*.dim))]
    NotFinite {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
    },

    /// The unit is not known at all.
    #[error("{}: unknown {} unit {} ({help})", quote(.text), .dim.name(), quote(.unit))]
    UnknownUnit {
        /// The text as given.
        text: String,
        /// The unit that is not known.
        unit: String,
        /// The dimension expected.
        dim: Dim,
        /// e.g. `use m, mm, cm, um`
        help: String,
    },

    /// The unit is known but belongs to another dimension.
    #[error("{}: expected {}, got {} unit", quote(.text), expected_phrase(*.expected), with_article(.got.name()))]
    WrongDimension {
        /// The text as given.
        text: String,
        /// The dimension expected.
        expected: Dim,
        /// The dimension of the unit given.
        got: Dim,
    },

    /// A bare pressure below 1000 Pa (and not zero). `hint` is the same number with a unit
    /// (`20.63MPa`), or `None` when no unit gives an acceptable value.
    #[error("{}: a bare {} is read as Pa; {}", quote(.text), .dim.name(), bare_advice(.hint.as_deref()))]
    BarePressure {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
        /// The value with the unit it probably meant, if one fits.
        hint: Option<String>,
    },

    /// A list or range was given where a single value is expected.
    #[error("{}: expected a single value ({}), not a list or range{}", quote(.text), expected_phrase(*.dim), if .text.contains(',') { "; write decimals with '.'" } else { "" })]
    NotSingle {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
    },

    /// A list has an empty element (`1,,2` or a trailing comma).
    #[error("{}: empty element in list (expected a list of {} values)", quote(.text), .dim.name())]
    EmptyElement {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
    },

    /// Malformed range.
    #[error("{}: a range needs START..END:COUNT (expected {} range, e.g. {})", quote(.text), with_article(.dim.name()), range_example(*.dim))]
    RangeSyntax {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
    },

    /// COUNT is not a whole number in `1..=MAX_COUNT`.
    #[error("{}: range COUNT {} must be a whole number from 1 to {max} (in {} range)", quote(.text), quote(.count), with_article(.dim.name()))]
    RangeCount {
        /// The text as given.
        text: String,
        /// The count as given.
        count: String,
        /// The largest count allowed.
        max: usize,
        /// The dimension expected.
        dim: Dim,
    },

    /// COUNT = 1 but START != END.
    #[error("{}: a range with COUNT 1 needs START equal to END (in {} range)", quote(.text), with_article(.dim.name()))]
    RangeSingle {
        /// The text as given.
        text: String,
        /// The dimension expected.
        dim: Dim,
    },

    /// The list expands to more than `MAX_COUNT` values.
    #[error("{}: the list has more than {max} values (expected a list of {} values)", quote(.text), .dim.name())]
    ListTooLong {
        /// The text as given.
        text: String,
        /// The largest number of elements allowed.
        max: usize,
        /// The dimension expected.
        dim: Dim,
    },
}

/// `did you mean 20.63MPa?`, or a plain request for a unit when no hint fits.
fn bare_advice(hint: Option<&str>) -> String {
    match hint {
        Some(h) => format!("did you mean {h}?"),
        None => "write the number with its unit".into(),
    }
}

/// The hint for a bare pressure-like number when nothing is known of the parameter it is for:
/// MPa for a pressure, GPa or MPa for a bulk modulus.
fn generic_bare_hint(number: &str, dim: Dim) -> String {
    match dim {
        Dim::BulkModulus => format!("{number}GPa or {number}MPa"),
        _ => format!("{number}MPa"),
    }
}

/// Characters of user input an error message quotes; longer input is cut (see [`quote`]).
pub(crate) const ECHO_CHARS: usize = 60;

/// User input as an error message quotes it: in double quotes (escaped like Rust's `{:?}`),
/// cut after `ECHO_CHARS` characters with `…` and the full length, so that a 10 000-character
/// argument does not flood the terminal: `"aaaa…" (10000 characters)`.
/// Every message that echoes input goes through this (or `shorten`).
pub fn quote(text: &str) -> String {
    let n = text.chars().count();
    if n <= ECHO_CHARS {
        format!("{text:?}")
    } else {
        let head: String = text.chars().take(ECHO_CHARS).collect();
        format!("{head:?}… ({n} characters)")
    }
}

/// User input shown without quotes (a name, a path), cut like [`quote`]:
/// `aaaa… (10000 characters)`.
pub(crate) fn shorten(text: &str) -> std::borrow::Cow<'_, str> {
    let n = text.chars().count();
    if n <= ECHO_CHARS {
        std::borrow::Cow::Borrowed(text)
    } else {
        let head: String = text.chars().take(ECHO_CHARS).collect();
        std::borrow::Cow::Owned(format!("{head}… ({n} characters)"))
    }
}

/// Longest word [`shorten_words`] leaves whole: long enough for any real path.
pub(crate) const WORD_CHARS: usize = 240;

/// A whole message with every overlong word (a run of more than `WORD_CHARS` non-blank
/// characters: an argument echoed by the argument parser, or input some message forgot to
/// [`quote`]) cut to `ECHO_CHARS` like `shorten`. The binary passes every error through it.
pub fn shorten_words(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(4096));
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        if word.chars().count() > WORD_CHARS {
            out.push_str(&shorten(word));
        } else {
            out.push_str(word);
        }
        word.clear();
    };
    for c in message.chars() {
        if c.is_whitespace() {
            flush(&mut word, &mut out);
            out.push(c);
        } else {
            word.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}

/// The most values a range, or a whole list, may expand to.
pub(crate) const MAX_COUNT: usize = 1_000_000;

const PSI: f64 = 6894.757293168;
const L_MIN_BAR: f64 = 1e-3 / 60.0 / 1e5;

struct Unit {
    /// Normalized symbol (see [`normalize_unit`]).
    sym: &'static str,
    fam: Dim,
    factor: f64,
    /// Shown in the "use ..." help of an unknown-unit error.
    listed: bool,
    /// Offered in "did you mean" hints for bare numbers (the common units only).
    hint: bool,
}

const fn u(sym: &'static str, fam: Dim, factor: f64, listed: bool) -> Unit {
    Unit {
        sym,
        fam,
        factor,
        listed,
        hint: listed,
    }
}

/// A unit written and understood but never suggested (`mbar`, `psi`, `min`, …).
const fn rare(sym: &'static str, fam: Dim, factor: f64) -> Unit {
    Unit {
        sym,
        fam,
        factor,
        listed: true,
        hint: false,
    }
}

#[rustfmt::skip]
const UNITS: &[Unit] = &[
    u("%", Dim::Dimensionless, 0.01, true),

    u("kg", Dim::Mass, 1.0, true),
    u("g", Dim::Mass, 1e-3, true),
    u("t", Dim::Mass, 1e3, true),

    u("m", Dim::Length, 1.0, true),
    u("mm", Dim::Length, 1e-3, true),
    rare("cm", Dim::Length, 1e-2),
    u("um", Dim::Length, 1e-6, true),

    u("m2", Dim::Area, 1.0, true),
    rare("cm2", Dim::Area, 1e-4),
    u("mm2", Dim::Area, 1e-6, true),

    u("m3", Dim::Volume, 1.0, true),
    rare("cm3", Dim::Volume, 1e-6),
    u("mm3", Dim::Volume, 1e-9, true),
    u("l", Dim::Volume, 1e-3, true),
    rare("L", Dim::Volume, 1e-3),
    u("ml", Dim::Volume, 1e-6, true),
    u("mL", Dim::Volume, 1e-6, false),
    rare("cc", Dim::Volume, 1e-6),

    u("s", Dim::Time, 1.0, true),
    u("ms", Dim::Time, 1e-3, true),
    rare("us", Dim::Time, 1e-6),
    rare("min", Dim::Time, 60.0),

    u("Pa", Dim::Pressure, 1.0, true),
    u("kPa", Dim::Pressure, 1e3, true),
    u("MPa", Dim::Pressure, 1e6, true),
    u("GPa", Dim::Pressure, 1e9, true),
    u("bar", Dim::Pressure, 1e5, true),
    rare("mbar", Dim::Pressure, 1e2),
    rare("psi", Dim::Pressure, PSI),
    rare("atm", Dim::Pressure, 101_325.0),

    u("N", Dim::Force, 1.0, true),
    u("kN", Dim::Force, 1e3, true),

    u("m/s", Dim::Velocity, 1.0, true),
    u("mm/s", Dim::Velocity, 1e-3, true),
    rare("cm/s", Dim::Velocity, 1e-2),

    u("kg/m3", Dim::Density, 1.0, true),
    u("g/cm3", Dim::Density, 1e3, true),

    u("N/m", Dim::Stiffness, 1.0, true),
    u("N/mm", Dim::Stiffness, 1e3, true),
    u("kN/m", Dim::Stiffness, 1e3, true),
    u("MN/m", Dim::Stiffness, 1e6, true),

    u("N*s/m", Dim::Damping, 1.0, true),
    rare("Ns/m", Dim::Damping, 1.0),
    u("N*s/mm", Dim::Damping, 1e3, true),
    u("Ns/mm", Dim::Damping, 1e3, false),

    u("m3/(s*Pa)", Dim::Leakage, 1.0, true),
    rare("m3/s/Pa", Dim::Leakage, 1.0),
    u("l/min/bar", Dim::Leakage, L_MIN_BAR, true),
    u("L/min/bar", Dim::Leakage, L_MIN_BAR, false),

    u("m3/s", Dim::Flow, 1.0, true),
    u("l/min", Dim::Flow, 1e-3 / 60.0, true),
    u("L/min", Dim::Flow, 1e-3 / 60.0, false),
    rare("l/s", Dim::Flow, 1e-3),
];

/// Canonical spelling of a unit: no whitespace, `µ`/`μ` → `u`,
/// `^2`/`²` → `2`, `^3`/`³` → `3`, `·`/`⋅` → `*`.
fn normalize_unit(unit: &str) -> String {
    let mut out = String::with_capacity(unit.len());
    for c in unit.chars() {
        match c {
            c if c.is_whitespace() => {}
            '^' => {}
            '\u{00B5}' | '\u{03BC}' => out.push('u'),
            '\u{00B2}' => out.push('2'),
            '\u{00B3}' => out.push('3'),
            '\u{00B7}' | '\u{22C5}' => out.push('*'),
            c => out.push(c),
        }
    }
    out
}

/// SI factor of `unit` for `dim`; `text` is quoted in errors.
fn unit_factor(unit: &str, dim: Dim, text: &str) -> Result<f64, UnitError> {
    let norm = normalize_unit(unit);
    let fam = dim.family();
    if let Some(found) = UNITS.iter().find(|x| x.fam == fam && x.sym == norm) {
        return Ok(found.factor);
    }
    if let Some(other) = UNITS.iter().find(|x| x.sym == norm) {
        return Err(UnitError::WrongDimension {
            text: text.to_string(),
            expected: dim,
            got: other.fam,
        });
    }
    let mut help = String::new();
    if let Some(close) = UNITS
        .iter()
        .find(|x| x.fam == fam && x.sym.eq_ignore_ascii_case(&norm))
    {
        let _ = write!(help, "did you mean {:?}? ", close.sym);
    }
    if fam == Dim::Dimensionless {
        help.push_str("use a plain number or %");
    } else {
        let list: Vec<&str> = UNITS
            .iter()
            .filter(|x| x.fam == fam && x.listed)
            .map(|x| x.sym)
            .collect();
        let _ = write!(help, "use {}", list.join(", "));
    }
    Err(UnitError::UnknownUnit {
        text: text.to_string(),
        unit: unit.to_string(),
        dim,
        help,
    })
}

/// Splits `s` (already trimmed) into its leading number and the rest
/// (trimmed). The number part is empty when `s` does not start with one.
fn split_number(s: &str) -> (&str, &str) {
    let b = s.as_bytes();
    let at = |i: usize| b.get(i).copied();
    let mut i = 0;
    if matches!(at(i), Some(b'+' | b'-')) {
        i += 1;
    }
    let mut digits = 0;
    while at(i).is_some_and(|c| c.is_ascii_digit()) {
        i += 1;
        digits += 1;
    }
    if at(i) == Some(b'.') {
        i += 1;
        while at(i).is_some_and(|c| c.is_ascii_digit()) {
            i += 1;
            digits += 1;
        }
    }
    if digits == 0 {
        return ("", s);
    }
    if matches!(at(i), Some(b'e' | b'E')) {
        let mut j = i + 1;
        if matches!(at(j), Some(b'+' | b'-')) {
            j += 1;
        }
        let start = j;
        while at(j).is_some_and(|c| c.is_ascii_digit()) {
            j += 1;
        }
        if j > start {
            i = j;
        }
    }
    // Only ASCII bytes were consumed, so `i` is on a char boundary.
    match (s.get(..i), s.get(i..)) {
        (Some(num), Some(rest)) => (num, rest.trim()),
        _ => ("", s),
    }
}

/// Whether `s` spells NaN or an infinity (as Rust's float parser would read it).
fn is_non_finite_word(s: &str) -> bool {
    let t = s.trim_start_matches(['+', '-']).to_ascii_lowercase();
    t.starts_with("nan") || t.starts_with("inf")
}

/// A number as typed plus its (possibly empty) unit.
struct Piece<'a> {
    text: &'a str,
    number: &'a str,
    value: f64,
    unit: &'a str,
}

fn read_piece(text: &str, dim: Dim) -> Result<Piece<'_>, UnitError> {
    let text = text.trim();
    if text.is_empty() {
        return Err(UnitError::Empty {
            text: text.to_string(),
            dim,
        });
    }
    let (number, unit) = split_number(text);
    let err_nan = || {
        if is_non_finite_word(text) {
            UnitError::NotFinite {
                text: text.to_string(),
                dim,
            }
        } else {
            UnitError::NotANumber {
                text: text.to_string(),
                dim,
            }
        }
    };
    if number.is_empty() {
        return Err(err_nan());
    }
    let value: f64 = number.parse().map_err(|_| err_nan())?;
    if !value.is_finite() {
        return Err(UnitError::NotFinite {
            text: text.to_string(),
            dim,
        });
    }
    Ok(Piece {
        text,
        number,
        value,
        unit,
    })
}

/// `value · factor`, rounded to 15 significant digits so that `0.52 mm` is the double nearest
/// to 0.00052 (as if typed in SI), not `0.52·0.001 = 0.0005200000000000001`: sweep columns and
/// JSON then show the values the user wrote.
fn apply_factor(value: f64, factor: f64) -> f64 {
    round15(value * factor)
}

/// Round to 15 significant decimal digits (identity for non-finite values).
pub(crate) fn round15(v: f64) -> f64 {
    if v.is_finite() && v != 0.0 {
        format!("{v:.14e}").parse().unwrap_or(v)
    } else {
        v
    }
}

/// Converts a piece to SI. `factor` is the piece's own unit factor if it has
/// a unit, else the inherited one; `None` means bare.
fn piece_to_si(
    p: &Piece<'_>,
    factor: Option<f64>,
    quote: &str,
    dim: Dim,
) -> Result<f64, UnitError> {
    match factor {
        None => {
            check_bare(p.value, dim, quote, p.number)?;
            Ok(p.value)
        }
        Some(f) => {
            let v = apply_factor(p.value, f);
            if v.is_finite() {
                Ok(v)
            } else {
                Err(UnitError::NotFinite {
                    text: quote.to_string(),
                    dim,
                })
            }
        }
    }
}

fn own_factor(p: &Piece<'_>, dim: Dim) -> Result<Option<f64>, UnitError> {
    if p.unit.is_empty() {
        Ok(None)
    } else {
        unit_factor(p.unit, dim, p.text).map(Some)
    }
}

fn check_bare(value: f64, dim: Dim, text: &str, number: &str) -> Result<f64, UnitError> {
    if !value.is_finite() {
        return Err(UnitError::NotFinite {
            text: text.to_string(),
            dim,
        });
    }
    if dim.is_pressure_like() && value != 0.0 && value.abs() < 1000.0 {
        return Err(UnitError::BarePressure {
            text: text.to_string(),
            dim,
            hint: Some(generic_bare_hint(&hint_number(number, value), dim)),
        });
    }
    Ok(value)
}

/// The number of a hint as the user typed it, or in short scientific form when the typed form
/// is overlong (`0.000…01` with hundreds of zeros).
pub(crate) fn hint_number(typed: &str, value: f64) -> String {
    const LONGEST: usize = 24;
    if typed.len() <= LONGEST {
        typed.to_string()
    } else {
        format!("{value:e}")
    }
}

/// The number of `text` when it is one bare number (no unit, no list), with the number as
/// typed: `bare_number("0.32") == Some((0.32, "0.32"))`, `bare_number("0.32mm") == None`.
/// A bare number is SI; the parameter layer uses this to offer a unit hint.
pub(crate) fn bare_number(text: &str) -> Option<(f64, &str)> {
    let t = text.trim();
    let (number, rest) = split_number(t);
    if number.is_empty() || !rest.is_empty() {
        return None;
    }
    number
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .map(|v| (v, number))
}

/// The units a hint may suggest for `dim` (the common ones of its unit table), with their SI
/// factors.
pub(crate) fn hint_units(dim: Dim) -> impl Iterator<Item = (&'static str, f64)> {
    let fam = dim.family();
    UNITS
        .iter()
        .filter(move |u| u.fam == fam && u.hint)
        .map(|u| (u.sym, u.factor))
}

/// Applies the rules for a number that came without a unit (it is SI):
/// NaN and infinities are rejected, and so is a pressure-like value whose
/// absolute value is below 1000 and not zero. `text_for_hint` is the number
/// as the user wrote it; it is quoted in the error and reused in the
/// `did you mean …MPa?` hint. Used by the TOML reader for plain TOML numbers.
///
/// # Errors
/// [`UnitError::NotFinite`] or [`UnitError::BarePressure`].
pub fn check_bare_si(value: f64, dim: Dim, text_for_hint: &str) -> Result<f64, UnitError> {
    let t = text_for_hint.trim();
    check_bare(value, dim, t, t)
}

/// Reads one quantity (number with optional unit) and returns it in SI.
///
/// ```
/// use advisor_kernel::units::{parse_quantity, Dim};
/// let opening = parse_quantity("0.32mm", Dim::Length)?;
/// assert!((opening - 3.2e-4).abs() < 1e-15);
/// let pmax = parse_quantity("20.63MPa", Dim::Pressure)?;
/// assert!((pmax - 20.63e6).abs() < 1e-6);
/// assert!(parse_quantity("3kg", Dim::Length).is_err()); // a mass is not a length
/// # Ok::<(), advisor_kernel::units::UnitError>(())
/// ```
///
/// # Errors
/// Any [`UnitError`] about a single value: empty text, not a number, not
/// finite, unknown unit, unit of another dimension, bare small pressure, or
/// a list/range given where one value is expected.
pub fn parse_quantity(text: &str, dim: Dim) -> Result<f64, UnitError> {
    let t = text.trim();
    if t.contains(',') || t.contains("..") || t.contains(':') {
        return Err(UnitError::NotSingle {
            text: t.to_string(),
            dim,
        });
    }
    let p = read_piece(t, dim)?;
    let f = own_factor(&p, dim)?;
    piece_to_si(&p, f, p.text, dim)
}

enum Element<'a> {
    Value(Piece<'a>),
    Range {
        text: &'a str,
        start: Piece<'a>,
        end: Piece<'a>,
        count: usize,
    },
}

impl Element<'_> {
    /// The unit this element carries (END's unit for a range, else START's).
    fn unit(&self) -> &str {
        match self {
            Element::Value(p) => p.unit,
            Element::Range { start, end, .. } => {
                if end.unit.is_empty() {
                    start.unit
                } else {
                    end.unit
                }
            }
        }
    }

    fn text(&self) -> &str {
        match self {
            Element::Value(p) => p.text,
            Element::Range { text, .. } => text,
        }
    }
}

fn read_element(text: &str, dim: Dim) -> Result<Element<'_>, UnitError> {
    let text = text.trim();
    if !text.contains("..") && !text.contains(':') {
        return read_piece(text, dim).map(Element::Value);
    }
    let syntax = || UnitError::RangeSyntax {
        text: text.to_string(),
        dim,
    };
    let (lhs, count_text) = text.rsplit_once(':').ok_or_else(syntax)?;
    let (start_text, end_text) = lhs.split_once("..").ok_or_else(syntax)?;
    if end_text.contains("..") || end_text.starts_with('.') || lhs.contains(':') {
        return Err(syntax());
    }
    let (start_text, end_text) = (start_text.trim(), end_text.trim());
    if start_text.is_empty() || end_text.is_empty() {
        return Err(syntax());
    }
    let count_text = count_text.trim();
    let count = count_text
        .parse::<usize>()
        .ok()
        .filter(|c| (1..=MAX_COUNT).contains(c))
        .ok_or_else(|| UnitError::RangeCount {
            text: text.to_string(),
            count: count_text.to_string(),
            max: MAX_COUNT,
            dim,
        })?;
    Ok(Element::Range {
        text,
        start: read_piece(start_text, dim)?,
        end: read_piece(end_text, dim)?,
        count,
    })
}

/// The `count` values of the range `start..end` (`text` as written) into `out`: each end in its
/// own unit, else in the other end's, else in the list's `inherited` one.
fn expand_range(
    text: &str,
    (start, end): (&Piece<'_>, &Piece<'_>),
    count: usize,
    inherited: Option<f64>,
    dim: Dim,
    out: &mut Vec<f64>,
) -> Result<(), UnitError> {
    let fs = own_factor(start, dim)?;
    let fe = own_factor(end, dim)?;
    let (fs, fe) = match (fs, fe) {
        (None, None) => (inherited, inherited),
        (Some(a), None) => (Some(a), Some(a)),
        (None, Some(b)) => (Some(b), Some(b)),
        (Some(a), Some(b)) => (Some(a), Some(b)),
    };
    let a = piece_to_si(start, fs, text, dim)?;
    let b = piece_to_si(end, fe, text, dim)?;
    let n = count;
    // With one unit on both ends, step in that unit and convert each value, so that
    // `0.12mm..0.52mm:5` gives 0.22 mm as 0.22/1000, not 0.12e-3 + 1e-4.
    let typed = match (fs, fe) {
        (Some(x), Some(y)) if x == y => Some((start.value, end.value, x)),
        _ => None,
    };
    if n == 1 {
        let tol = 1e-12 * a.abs().max(b.abs());
        if (a - b).abs() > tol {
            return Err(UnitError::RangeSingle {
                text: text.to_string(),
                dim,
            });
        }
        out.push(a);
        return Ok(());
    }
    let steps = (n - 1) as f64;
    for i in 0..n {
        let v = match typed {
            _ if i == n - 1 => b,
            Some((ta, tb, f)) => apply_factor(ta + (tb - ta) * (i as f64 / steps), f),
            None => round15(a + (b - a) * (i as f64 / steps)),
        };
        out.push(v);
    }
    Ok(())
}

/// Reads a comma-separated list of quantities and ranges, in SI.
///
/// `parse_list("0.12,0.22,0.32mm", Dim::Length)` gives three lengths in mm;
/// `parse_list("0ms..50ms:11", Dim::Time)` gives 0, 5, …, 50 ms.
/// See the module docs for the rules.
///
/// # Errors
/// The first [`UnitError`] met, quoting the offending element (or the whole
/// list for empty elements and over-long lists).
pub fn parse_list(text: &str, dim: Dim) -> Result<Vec<f64>, UnitError> {
    let t = text.trim();
    if t.is_empty() {
        return Err(UnitError::Empty {
            text: t.to_string(),
            dim,
        });
    }
    let mut elements = Vec::new();
    for raw in t.split(',') {
        if raw.trim().is_empty() {
            return Err(UnitError::EmptyElement {
                text: t.to_string(),
                dim,
            });
        }
        elements.push(read_element(raw, dim)?);
    }
    // Validate the inherited unit first, so that a wrong unit is reported on
    // the element that carries it.
    let inherited = match elements.last() {
        Some(last) if !last.unit().is_empty() => Some(unit_factor(last.unit(), dim, last.text())?),
        _ => None,
    };

    let total: usize = elements
        .iter()
        .map(|e| match e {
            Element::Value(_) => 1,
            Element::Range { count, .. } => *count,
        })
        .fold(0usize, |a, b| a.saturating_add(b));
    if total > MAX_COUNT {
        return Err(UnitError::ListTooLong {
            text: t.to_string(),
            max: MAX_COUNT,
            dim,
        });
    }

    let mut out = Vec::with_capacity(total);
    for e in &elements {
        match e {
            Element::Value(p) => {
                let f = own_factor(p, dim)?.or(inherited);
                out.push(piece_to_si(p, f, p.text, dim)?);
            }
            Element::Range {
                text,
                start,
                end,
                count,
            } => expand_range(text, (start, end), *count, inherited, dim, &mut out)?,
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
    }

    fn q(text: &str, dim: Dim) -> f64 {
        match parse_quantity(text, dim) {
            Ok(v) => v,
            Err(e) => panic!("{text:?} as {dim}: {e}"),
        }
    }

    fn l(text: &str, dim: Dim) -> Vec<f64> {
        match parse_list(text, dim) {
            Ok(v) => v,
            Err(e) => panic!("{text:?} as {dim}: {e}"),
        }
    }

    fn err(text: &str, dim: Dim) -> UnitError {
        match parse_quantity(text, dim) {
            Ok(v) => panic!("{text:?} as {dim} unexpectedly gave {v}"),
            Err(e) => e,
        }
    }

    fn list_err(text: &str, dim: Dim) -> UnitError {
        match parse_list(text, dim) {
            Ok(v) => panic!("{text:?} as {dim} unexpectedly gave {v:?}"),
            Err(e) => e,
        }
    }

    fn assert_vec(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "got {got:?}, want {want:?}");
        for (g, w) in got.iter().zip(want) {
            assert!(close(*g, *w), "got {got:?}, want {want:?}");
        }
    }

    #[test]
    fn every_unit_factor() {
        use Dim::*;
        let cases: &[(&str, Dim, f64)] = &[
            ("50%", Dimensionless, 0.5),
            ("2kg", Mass, 2.0),
            ("2g", Mass, 2e-3),
            ("2t", Mass, 2e3),
            ("2m", Length, 2.0),
            ("2cm", Length, 2e-2),
            ("2mm", Length, 2e-3),
            ("2um", Length, 2e-6),
            ("2µm", Length, 2e-6),
            ("2μm", Length, 2e-6),
            ("2m2", Area, 2.0),
            ("2cm2", Area, 2e-4),
            ("2mm2", Area, 2e-6),
            ("2m^2", Area, 2.0),
            ("2cm^2", Area, 2e-4),
            ("2mm^2", Area, 2e-6),
            ("2mm²", Area, 2e-6),
            ("2m3", Volume, 2.0),
            ("2cm3", Volume, 2e-6),
            ("2mm3", Volume, 2e-9),
            ("2m^3", Volume, 2.0),
            ("2cm^3", Volume, 2e-6),
            ("2mm^3", Volume, 2e-9),
            ("2l", Volume, 2e-3),
            ("2L", Volume, 2e-3),
            ("2ml", Volume, 2e-6),
            ("2cc", Volume, 2e-6),
            ("2s", Time, 2.0),
            ("2ms", Time, 2e-3),
            ("2us", Time, 2e-6),
            ("2µs", Time, 2e-6),
            ("2min", Time, 120.0),
            ("2000Pa", Pressure, 2000.0),
            ("2kPa", Pressure, 2e3),
            ("2MPa", Pressure, 2e6),
            ("2GPa", Pressure, 2e9),
            ("2bar", Pressure, 2e5),
            ("2mbar", Pressure, 200.0),
            ("2psi", Pressure, 2.0 * 6894.757293168),
            ("2atm", Pressure, 2.0 * 101325.0),
            ("1.5GPa", BulkModulus, 1.5e9),
            ("15000bar", BulkModulus, 1.5e9),
            ("2N", Force, 2.0),
            ("2kN", Force, 2e3),
            ("2m/s", Velocity, 2.0),
            ("2mm/s", Velocity, 2e-3),
            ("2cm/s", Velocity, 2e-2),
            ("2kg/m3", Density, 2.0),
            ("2kg/m^3", Density, 2.0),
            ("2g/cm3", Density, 2e3),
            ("2N/m", Stiffness, 2.0),
            ("2N/mm", Stiffness, 2e3),
            ("2kN/m", Stiffness, 2e3),
            ("2MN/m", Stiffness, 2e6),
            ("2N*s/m", Damping, 2.0),
            ("2Ns/m", Damping, 2.0),
            ("2N·s/m", Damping, 2.0),
            ("2N*s/mm", Damping, 2e3),
            ("2m3/(s*Pa)", Leakage, 2.0),
            ("2m3/s/Pa", Leakage, 2.0),
            ("2m^3/(s·Pa)", Leakage, 2.0),
            ("2l/min/bar", Leakage, 2.0 * 1e-3 / 60.0 / 1e5),
            ("2l/min/bar", FlowGain, 2.0 * 1e-3 / 60.0 / 1e5),
            ("2m3/s/Pa", FlowGain, 2.0),
        ];
        for &(text, dim, want) in cases {
            let got = q(text, dim);
            assert!(close(got, want), "{text}: got {got}, want {want}");
        }
    }

    #[test]
    fn spec_examples() {
        assert_eq!(q("47", Dim::Mass), 47.0);
        assert_eq!(q("47kg", Dim::Mass), 47.0);
        assert!(close(q("0.32mm", Dim::Length), 3.2e-4));
        assert!(close(q("10ms", Dim::Time), 0.01));
        assert!(close(q("20.63MPa", Dim::Pressure), 2.063e7));
        assert!(close(q("206.3bar", Dim::Pressure), 2.063e7));
        assert!(close(q("3000psi", Dim::Pressure), 3000.0 * 6894.757293168));
        assert!(close(q("16mm2", Dim::Area), 1.6e-5));
        assert!(close(q("0.32 mm", Dim::Length), 3.2e-4));
        assert!(close(q("  0.32   mm  ", Dim::Length), 3.2e-4));
    }

    #[test]
    fn number_forms() {
        assert_eq!(q("1e8", Dim::Pressure), 1e8);
        assert!(close(q("1.5E-3mm", Dim::Length), 1.5e-6));
        assert_eq!(q("+3", Dim::Length), 3.0);
        assert_eq!(q("-3", Dim::Length), -3.0);
        assert!(close(q("-2.5mm", Dim::Length), -2.5e-3));
        assert_eq!(q(".5", Dim::Length), 0.5);
        assert_eq!(q("5.", Dim::Length), 5.0);
        assert_eq!(q("1e+2", Dim::Length), 100.0);
        assert_eq!(q("0.5", Dim::Dimensionless), 0.5);
        assert_eq!(q("2E3 kPa", Dim::Pressure), 2e6);
    }

    #[test]
    fn bare_pressure_rule() {
        let e = err("20.63", Dim::Pressure);
        assert!(matches!(e, UnitError::BarePressure { .. }));
        let msg = e.to_string();
        assert!(msg.contains("did you mean 20.63MPa?"), "{msg}");
        assert_eq!(
            msg,
            "\"20.63\": a bare pressure is read as Pa; did you mean 20.63MPa?"
        );
        assert!(err("-5", Dim::Pressure)
            .to_string()
            .contains("did you mean -5MPa?"));
        assert!(err("999.9", Dim::Pressure).to_string().contains("999.9MPa"));
        assert!(matches!(
            err("1.5", Dim::BulkModulus),
            UnitError::BarePressure { .. }
        ));
        assert_eq!(q("0", Dim::Pressure), 0.0);
        assert_eq!(q("1000", Dim::Pressure), 1000.0);
        assert_eq!(q("-2e7", Dim::Pressure), -2e7);
        assert_eq!(q("2e7", Dim::Pressure), 2e7);
        // With a unit, small values are fine.
        assert_eq!(q("5Pa", Dim::Pressure), 5.0);
        // Other dimensions have no such rule.
        assert_eq!(q("5", Dim::Force), 5.0);
    }

    #[test]
    fn check_bare_si_rules() {
        assert_eq!(check_bare_si(2e7, Dim::Pressure, "2e7"), Ok(2e7));
        assert_eq!(check_bare_si(0.0, Dim::Pressure, "0"), Ok(0.0));
        assert_eq!(check_bare_si(5.0, Dim::Length, "5"), Ok(5.0));
        let e = check_bare_si(20.63, Dim::Pressure, "20.63").unwrap_err();
        assert!(e.to_string().contains("did you mean 20.63MPa?"), "{e}");
        assert!(e.to_string().starts_with("\"20.63\""), "{e}");
        let e = check_bare_si(f64::NAN, Dim::Length, "nan").unwrap_err();
        assert!(matches!(e, UnitError::NotFinite { .. }));
        assert!(check_bare_si(f64::INFINITY, Dim::Mass, "inf").is_err());
        assert!(check_bare_si(f64::NEG_INFINITY, Dim::Pressure, "-inf").is_err());
    }

    #[test]
    fn rejects_non_finite() {
        let cases: &[(&str, Dim)] = &[
            ("NaN", Dim::Length),
            ("nan", Dim::Length),
            ("inf", Dim::Length),
            ("-inf", Dim::Mass),
            ("+infinity", Dim::Time),
            ("1e999", Dim::Length),
            ("1e308GPa", Dim::Pressure),
            ("infmm", Dim::Length),
        ];
        for &(t, dim) in cases {
            let e = err(t, dim);
            assert!(matches!(e, UnitError::NotFinite { .. }), "{t}: {e:?}");
            assert!(e.to_string().contains("not a finite number"), "{t}: {e}");
        }
        assert_eq!(
            err("NaN", Dim::Length).to_string(),
            "\"NaN\": not a finite number (expected a length)"
        );
        assert!(matches!(
            list_err("1,nan,2", Dim::Length),
            UnitError::NotFinite { .. }
        ));
    }

    #[test]
    fn error_messages_from_spec() {
        assert_eq!(
            err("0.32 furlong", Dim::Length).to_string(),
            "\"0.32 furlong\": unknown length unit \"furlong\" (use m, mm, cm, um)"
        );
        assert!(err("abc", Dim::Length)
            .to_string()
            .starts_with("\"abc\": not a number"));
        assert_eq!(
            err("3kg", Dim::Length).to_string(),
            "\"3kg\": expected a length, got a mass unit"
        );
        assert!(list_err("1..2", Dim::Length)
            .to_string()
            .starts_with("\"1..2\": a range needs START..END:COUNT"));
    }

    #[test]
    fn unknown_unit_suggests_case() {
        let msg = err("20mpa", Dim::Pressure).to_string();
        assert!(msg.contains("did you mean \"MPa\"?"), "{msg}");
        assert!(
            msg.contains("use Pa, kPa, MPa, GPa, bar, mbar, psi, atm"),
            "{msg}"
        );
        let msg = err("3Mm", Dim::Length).to_string();
        assert!(msg.contains("did you mean \"mm\"?"), "{msg}");
        let msg = err("3x", Dim::Dimensionless).to_string();
        assert!(msg.contains("unknown dimensionless unit \"x\""), "{msg}");
    }

    #[test]
    fn wrong_dimension_shares_tables() {
        assert_eq!(q("2GPa", Dim::BulkModulus), 2e9);
        assert!(matches!(
            err("2mm", Dim::Pressure),
            UnitError::WrongDimension {
                expected: Dim::Pressure,
                got: Dim::Length,
                ..
            }
        ));
        assert_eq!(
            err("2mm2", Dim::Length).to_string(),
            "\"2mm2\": expected a length, got an area unit"
        );
        assert_eq!(
            err("2mm", Dim::Area).to_string(),
            "\"2mm\": expected an area, got a length unit"
        );
        assert!(matches!(
            err("5%", Dim::Length),
            UnitError::WrongDimension {
                got: Dim::Dimensionless,
                ..
            }
        ));
        assert!(matches!(
            err("5kg", Dim::Dimensionless),
            UnitError::WrongDimension { got: Dim::Mass, .. }
        ));
    }

    #[test]
    fn list_unit_propagation() {
        assert_vec(
            &l("0.12,0.22,0.32mm", Dim::Length),
            &[1.2e-4, 2.2e-4, 3.2e-4],
        );
        assert_vec(&l("1m, 2, 3mm", Dim::Length), &[1.0, 2e-3, 3e-3]);
        // A unit on an earlier element does not carry forward: bare is SI.
        assert_vec(&l("1mm,2", Dim::Length), &[1e-3, 2.0]);
        assert_vec(&l("5", Dim::Length), &[5.0]);
        assert_vec(&l("10,20MPa", Dim::Pressure), &[1e7, 2e7]);
        // Without the propagated unit the bare pressure rule fires.
        let e = list_err("10,20", Dim::Pressure);
        assert!(e.to_string().contains("did you mean 10MPa?"), "{e}");
        // The inherited unit is checked on the element that carries it.
        assert_eq!(
            list_err("1,2,3kg", Dim::Length).to_string(),
            "\"3kg\": expected a length, got a mass unit"
        );
    }

    #[test]
    fn ranges() {
        let v = l("0ms..50ms:11", Dim::Time);
        assert_eq!(v.len(), 11);
        assert_eq!(v.first().copied(), Some(0.0));
        assert_eq!(v.last().copied(), Some(0.05));
        for (i, x) in v.iter().enumerate() {
            assert!((x - i as f64 * 0.005).abs() < 1e-15, "{v:?}");
        }
        assert_vec(&l("0..50ms:11", Dim::Time), &v);
        assert_vec(&l("0ms..50:11", Dim::Time), &v);
        assert_vec(&l("0ms..0.05s:11", Dim::Time), &v);
        assert_vec(&l("1..2:2", Dim::Length), &[1.0, 2.0]);
        assert_vec(&l("3mm..1mm:3", Dim::Length), &[3e-3, 2e-3, 1e-3]);
        assert_vec(&l("5mm..5mm:1", Dim::Length), &[5e-3]);
        assert_vec(&l(" 1 mm .. 3 mm : 3 ", Dim::Length), &[1e-3, 2e-3, 3e-3]);
        assert_vec(&l("10MPa..20MPa:3", Dim::Pressure), &[1e7, 1.5e7, 2e7]);
        // The bare rule applies to each end.
        assert!(matches!(
            list_err("0..20:3", Dim::Pressure),
            UnitError::BarePressure { .. }
        ));
        // A bare range takes the list's last unit.
        assert_vec(&l("1..2:2,3mm", Dim::Length), &[1e-3, 2e-3, 3e-3]);
    }

    #[test]
    fn mixed_lists() {
        let v = l("0,5ms..50ms:10", Dim::Time);
        assert_eq!(v.len(), 11);
        assert_vec(
            &v,
            &[
                0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05,
            ],
        );
        assert_vec(&l("1,2..3:2,4mm", Dim::Length), &[1e-3, 2e-3, 3e-3, 4e-3]);
        assert_vec(&l("1m,2..3mm:2", Dim::Length), &[1.0, 2e-3, 3e-3]);
    }

    #[test]
    fn range_errors() {
        for t in [
            "1..2",
            "1:2",
            "..2:3",
            "1..:3",
            "1...2:3",
            "1..2..3:3",
            "1..2:3:4",
        ] {
            let e = list_err(t, Dim::Length);
            assert!(matches!(e, UnitError::RangeSyntax { .. }), "{t}: {e:?}");
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("{t:?}")) && msg.contains("length"),
                "{msg}"
            );
        }
        for t in [
            "1..2:0",
            "1..2:x",
            "1..2:-1",
            "1..2:",
            "1..2:2.5",
            "1..2:1000001",
        ] {
            let e = list_err(t, Dim::Length);
            assert!(matches!(e, UnitError::RangeCount { .. }), "{t}: {e:?}");
        }
        let e = list_err("0ms..50ms:1", Dim::Time);
        assert!(matches!(e, UnitError::RangeSingle { .. }), "{e:?}");
        let e = list_err("0..1:1000000,2", Dim::Length);
        assert!(matches!(e, UnitError::ListTooLong { .. }), "{e:?}");
        assert_eq!(l("0..1:1000000", Dim::Length).len(), 1_000_000);
        let e = list_err("0..abc:3", Dim::Length);
        assert_eq!(
            e,
            UnitError::NotANumber {
                text: "abc".into(),
                dim: Dim::Length
            }
        );
    }

    #[test]
    fn list_errors() {
        assert!(matches!(
            list_err("1,,2", Dim::Length),
            UnitError::EmptyElement { .. }
        ));
        assert!(matches!(
            list_err("1,2,", Dim::Length),
            UnitError::EmptyElement { .. }
        ));
        assert!(matches!(list_err("", Dim::Length), UnitError::Empty { .. }));
        assert!(matches!(
            list_err("1,x,2", Dim::Length),
            UnitError::NotANumber { .. }
        ));
    }

    #[test]
    fn single_rejects_lists() {
        let e = err("1,5", Dim::Length);
        assert!(matches!(e, UnitError::NotSingle { .. }));
        assert!(e.to_string().contains("decimals"), "{e}");
        assert!(matches!(
            err("1..2:3", Dim::Length),
            UnitError::NotSingle { .. }
        ));
        assert!(matches!(err("", Dim::Length), UnitError::Empty { .. }));
        assert!(matches!(err("   ", Dim::Length), UnitError::Empty { .. }));
    }

    #[test]
    fn every_error_names_text_and_dimension() {
        let cases: &[(&str, Dim, bool)] = &[
            ("", Dim::Length, false),
            ("abc", Dim::Length, false),
            ("mm", Dim::Length, false),
            ("-", Dim::Length, false),
            ("NaN", Dim::Area, false),
            ("1e999", Dim::Volume, false),
            ("0.32 furlong", Dim::Length, false),
            ("3kg", Dim::Length, false),
            ("20.63", Dim::Pressure, false),
            ("1.5", Dim::BulkModulus, false),
            ("1,5", Dim::Time, false),
            ("1,,2", Dim::Force, true),
            ("1..2", Dim::Velocity, true),
            ("1..2:0", Dim::Density, true),
            ("1..2:1", Dim::Stiffness, true),
            ("0..1:999999,1,2", Dim::Damping, true),
            ("3xyz", Dim::Leakage, false),
            ("3xyz", Dim::FlowGain, false),
            ("3xyz", Dim::Dimensionless, false),
            ("3 kg", Dim::Time, false),
        ];
        for &(text, dim, list) in cases {
            let e = if list {
                list_err(text, dim)
            } else {
                err(text, dim)
            };
            let msg = e.to_string();
            assert!(
                msg.starts_with(&format!("{:?}", text.trim())),
                "{text}: {msg}"
            );
            assert!(msg.contains(dim.name()), "{text} ({dim}): {msg}");
        }
    }

    #[test]
    fn format_examples() {
        assert_eq!(format_quantity(2.063e7, Dim::Pressure), "20.63 MPa");
        assert_eq!(format_quantity(3.2e-4, Dim::Length), "0.32 mm");
        assert_eq!(format_quantity(0.01, Dim::Time), "10 ms");
        assert_eq!(format_quantity(47.0, Dim::Mass), "47 kg");
        assert_eq!(format_quantity(1.6e-5, Dim::Area), "16 mm2");
        assert_eq!(format_quantity(0.0, Dim::Pressure), "0 Pa");
        assert_eq!(format_quantity(-0.0, Dim::Length), "0 m");
        assert_eq!(format_quantity(0.0, Dim::Dimensionless), "0");
        assert_eq!(format_quantity(0.5, Dim::Dimensionless), "0.5");
        assert_eq!(format_quantity(1.5e9, Dim::BulkModulus), "1.5 GPa");
        assert_eq!(format_quantity(-2.063e7, Dim::Pressure), "-20.63 MPa");
        assert_eq!(format_quantity(123456.0, Dim::Force), "123.5 kN");
        assert_eq!(format_quantity(0.999996, Dim::Length), "1 m");
        assert_eq!(
            format_quantity(1.234e-13, Dim::Leakage),
            "1.234e-13 m3/(s*Pa)"
        );
        assert_eq!(format_quantity(850.0, Dim::Density), "850 kg/m3");
        assert_eq!(format_quantity(f64::NAN, Dim::Length), "NaN m");
    }

    #[test]
    fn echoed_input_is_cut() {
        assert_eq!(quote("abc"), "\"abc\"");
        let long = "x".repeat(10_000);
        let q = quote(&long);
        assert!(q.ends_with("… (10000 characters)") && q.len() < 90, "{q}");
        assert_eq!(shorten("abc"), "abc");
        assert!(shorten(&long).len() < 90);
        let e = parse_quantity(&format!("{long}mm"), Dim::Length).unwrap_err();
        assert!(e.to_string().len() < 200, "{e}");
        let msg = format!("invalid value '{long}' for '--format'");
        let cut = shorten_words(&msg);
        assert!(cut.len() < 120 && cut.ends_with("for '--format'"), "{cut}");
        // Paths and ordinary words stay whole.
        let path = format!("/tmp/{}/f.csv", "d".repeat(100));
        assert_eq!(shorten_words(&path), path);
    }

    #[test]
    fn exact_and_distinct_formats() {
        let mpa = ("MPa", 1e6);
        assert_eq!(format_exact_in(1e8, mpa), "100 MPa");
        assert_eq!(format_exact_in(-101_325.0, mpa), "-0.101325 MPa");
        assert_eq!(format_distinct(100.0000001e6, 1e8, mpa), "100.0000001 MPa");
        assert_eq!(format_distinct(1e8, 1e8, mpa), "100 MPa");
        assert_eq!(format_distinct(2e8, 1e8, mpa), "200 MPa");
        assert_eq!(format_in(0.0, mpa, 4), "0 MPa");
        assert_eq!(display_unit(3.2e-4, Dim::Length), ("mm", 1e-3));
        assert_eq!(display_unit(0.0, Dim::Pressure), ("Pa", 1.0));
        assert_eq!(format_quantity(47_000.0, Dim::Mass), "47000 kg");
    }

    #[test]
    fn bare_numbers_and_hint_units() {
        assert_eq!(bare_number(" 0.32 "), Some((0.32, "0.32")));
        assert_eq!(bare_number("0.32mm"), None);
        assert_eq!(bare_number("1,2"), None);
        assert_eq!(bare_number("nan"), None);
        assert_eq!(bare_number("1e999"), None);
        let p: Vec<&str> = hint_units(Dim::Pressure).map(|u| u.0).collect();
        assert_eq!(p, ["Pa", "kPa", "MPa", "GPa", "bar"]);
        assert!(hint_units(Dim::BulkModulus).any(|u| u.0 == "GPa"));
        for dim in Dim::ALL {
            assert!(hint_units(dim).count() >= 1, "{dim}");
        }
        // Without a parameter, the bare pressure hint is MPa (SPEC §4).
        assert!(err("20.63", Dim::Pressure)
            .to_string()
            .ends_with("did you mean 20.63MPa?"));
    }

    #[test]
    fn si_units_parse_back() {
        for dim in Dim::ALL {
            let u = dim.si_unit();
            if u.is_empty() {
                continue;
            }
            assert_eq!(
                parse_quantity(&format!("1000 {u}"), dim),
                Ok(1000.0),
                "{dim}"
            );
        }
    }

    /// xorshift64*: a tiny deterministic generator, no extra dependencies.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
        fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn format_round_trips() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for dim in Dim::ALL {
            for _ in 0..2000 {
                let exp = rng.unit() * 40.0 - 20.0;
                let sign = if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
                let v = sign * 10f64.powf(exp);
                let s = format_quantity(v, dim);
                let back = match parse_quantity(&s, dim) {
                    Ok(b) => b,
                    Err(e) => panic!("{v} {dim} -> {s:?}: {e}"),
                };
                assert!(
                    ((back - v) / v).abs() <= 1e-3,
                    "{v} {dim} -> {s:?} -> {back}"
                );
            }
        }
    }

    #[test]
    fn no_panics_on_junk() {
        let mut rng = Rng(12345);
        let alphabet: Vec<char> = "0123456789.,:+-eE mkgMPaµ²^/*()%·sNl".chars().collect();
        for _ in 0..20000 {
            let len = (rng.next() % 12) as usize;
            let s: String = (0..len)
                .map(|_| alphabet[(rng.next() % alphabet.len() as u64) as usize])
                .collect();
            for dim in [Dim::Length, Dim::Pressure, Dim::Dimensionless] {
                if let Ok(v) = parse_quantity(&s, dim) {
                    assert!(v.is_finite(), "{s:?}");
                }
                if let Ok(v) = parse_list(&s, dim) {
                    assert!(v.iter().all(|x| x.is_finite()), "{s:?}");
                }
            }
        }
    }
}
