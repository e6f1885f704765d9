//! SI numbers back into readable text: the display units of each dimension and the one number
//! formatter every table, report and figure uses ([`format_quantity`], [`format_fixed`],
//! [`format_in`], …). The parsing side is the parent module.

use super::{round15, Dim};

/// Display units per dimension: (symbol, SI factor, smallest SI magnitude
/// for which this unit is chosen). Ordered from largest to smallest; the
/// last entry is the fallback.
fn display_units(dim: Dim) -> &'static [(&'static str, f64, f64)] {
    match dim {
        Dim::Dimensionless => &[("", 1.0, 0.0)],
        // No tonnes: actuator loads read best in kg (`1e6 kg`, not `1000 t`).
        Dim::Mass => &[("kg", 1.0, 0.1), ("g", 1e-3, 0.0)],
        Dim::Length => &[("m", 1.0, 1.0), ("mm", 1e-3, 1e-5), ("um", 1e-6, 0.0)],
        Dim::Area => &[("m2", 1.0, 1e-2), ("mm2", 1e-6, 0.0)],
        Dim::Volume => &[
            ("m3", 1.0, 1.0),
            ("l", 1e-3, 1e-4),
            ("ml", 1e-6, 1e-7),
            ("mm3", 1e-9, 0.0),
        ],
        Dim::Time => &[("s", 1.0, 1.0), ("ms", 1e-3, 1e-4), ("us", 1e-6, 0.0)],
        Dim::Pressure | Dim::BulkModulus => &[
            ("GPa", 1e9, 1e9),
            ("MPa", 1e6, 1e5),
            ("kPa", 1e3, 1e3),
            ("Pa", 1.0, 0.0),
        ],
        Dim::Force => &[("kN", 1e3, 1e3), ("N", 1.0, 0.0)],
        Dim::Velocity => &[("m/s", 1.0, 1.0), ("mm/s", 1e-3, 0.0)],
        Dim::Density => &[("kg/m3", 1.0, 0.0)],
        Dim::Stiffness => &[("MN/m", 1e6, 1e6), ("kN/m", 1e3, 1e3), ("N/m", 1.0, 0.0)],
        Dim::Damping => &[("N*s/m", 1.0, 0.0)],
        Dim::Leakage | Dim::FlowGain => &[("m3/(s*Pa)", 1.0, 0.0)],
        Dim::Flow => &[("l/min", 1e-3 / 60.0, 0.0)],
    }
}

impl Dim {
    /// The one unit tables and plots show this dimension in, and the factor from SI to it
    /// (`value × factor`): MPa, mm, mm², s, kg, m/s; other dimensions in their SI unit.
    pub fn display_unit(self) -> (&'static str, f64) {
        match self {
            Dim::Pressure | Dim::BulkModulus => ("MPa", 1e-6),
            Dim::Area => ("mm²", 1e6),
            Dim::Length => ("mm", 1e3),
            Dim::Flow => ("l/min", 6e4),
            other => (other.si_unit(), 1.0),
        }
    }
}

/// A value in its dimension's [`Dim::display_unit`] with a fixed number of decimals, as result
/// tables show it (the `optimize` table, the design report): times and speeds with 4 decimals
/// (`0.0684 s`, `1.0148 m/s`), pressures and lengths with 3 (`20.630 MPa`, `18.663 mm`).
///
/// ```
/// use advisor_kernel::units::{format_fixed, Dim};
/// assert_eq!(format_fixed(20.63e6, Dim::Pressure), "20.630 MPa");
/// assert_eq!(format_fixed(0.018663, Dim::Length), "18.663 mm");
/// assert_eq!(format_fixed(0.0684, Dim::Time), "0.0684 s");
/// ```
pub fn format_fixed(value_si: f64, dim: Dim) -> String {
    let (unit, factor) = dim.display_unit();
    let decimals = match dim {
        Dim::Time | Dim::Velocity => 4,
        _ => 3,
    };
    let v = match dim {
        // the report's and the optimize table's arithmetic: Pa / 1e6
        Dim::Pressure | Dim::BulkModulus => value_si / 1e6,
        _ => value_si * factor,
    };
    if unit.is_empty() {
        format!("{v:.decimals$}")
    } else {
        format!("{v:.decimals$} {unit}")
    }
}

/// Significant digits of [`format_quantity`].
const DISPLAY_DIGITS: usize = 4;

/// Most significant digits any formatter here shows (all a double holds).
const MAX_DIGITS: usize = 17;

/// Rounds to `sig` significant digits (non-finite values pass through).
fn round_sig(x: f64, sig: usize) -> f64 {
    let decimals = sig.clamp(1, MAX_DIGITS) - 1;
    format!("{x:.decimals$e}").parse().unwrap_or(x)
}

/// Formats a finite number with `sig` significant digits, without trailing zeros; scientific
/// notation outside 1e-3 ..< 1e6.
fn format_number(x: f64, sig: usize) -> String {
    format_significant(x, sig, 6)
}

/// The crate's number formatter: `sig` significant digits (1 to 17) without trailing zeros, in
/// scientific notation (`2.5e6`) when the decimal exponent (after rounding) is below −3 or at
/// least `sci_from`. Non-finite values print as Rust does (`NaN`, `inf`). [`format_quantity`]
/// uses it with 4 digits, the plots' tick labels with 4 digits and scientific from 1e5.
///
/// ```
/// use advisor_kernel::units::format_significant;
/// assert_eq!(format_significant(20.63, 4, 6), "20.63");
/// assert_eq!(format_significant(0.30000000000000004, 4, 6), "0.3");
/// assert_eq!(format_significant(2.5e6, 4, 6), "2.5e6");
/// assert_eq!(format_significant(2.5e6, 4, 7), "2500000");
/// ```
pub fn format_significant(x: f64, sig: usize, sci_from: i32) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let sig = sig.clamp(1, MAX_DIGITS);
    let decimals = sig - 1;
    let sci = format!("{x:.decimals$e}");
    let (mantissa, exp) = match sci.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (sci.as_str(), 0),
    };
    if (-3..sci_from).contains(&exp) {
        let decimals = usize::try_from(decimals as i32 - exp).unwrap_or(0);
        trim_zeros(&format!("{x:.decimals$}")).to_string()
    } else {
        format!("{}e{exp}", trim_zeros(mantissa))
    }
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// A display unit: symbol (ASCII, parses back) and SI factor.
pub(crate) type DisplayUnit = (&'static str, f64);

/// The unit [`format_quantity`] shows a value of magnitude `magnitude_si` in: `2.063e7` Pa →
/// MPa, `3.2e-4` m → mm; the SI unit for zero and non-finite magnitudes.
pub fn display_unit(magnitude_si: f64, dim: Dim) -> DisplayUnit {
    let units = display_units(dim);
    let mag = round_sig(magnitude_si.abs(), DISPLAY_DIGITS);
    if mag == 0.0 || !mag.is_finite() {
        return (dim.si_unit(), 1.0);
    }
    units
        .iter()
        .find(|(_, _, from)| mag >= from * (1.0 - 1e-12))
        .or(units.last())
        .map_or((dim.si_unit(), 1.0), |&(sym, factor, _)| (sym, factor))
}

/// `value_si` in `unit` with `sig` significant digits: `"100.0000001 MPa"`. Parses back with
/// [`parse_quantity`](super::parse_quantity).
pub fn format_in(value_si: f64, unit: DisplayUnit, sig: usize) -> String {
    let (sym, factor) = unit;
    let num = if value_si == 0.0 {
        "0".to_string()
    } else {
        format_number(round_sig(value_si / factor, sig), sig)
    };
    if sym.is_empty() {
        num
    } else {
        format!("{num} {sym}")
    }
}

/// `value_si` in `unit` with as few digits as show it exactly (to the 15 digits the unit parser
/// keeps): a range bound such as `-0.101325 MPa`, never rounded to a value that would pass
/// or fail differently.
pub(crate) fn format_exact_in(value_si: f64, unit: DisplayUnit) -> String {
    let target = round15(value_si / unit.1);
    (1..=15)
        .map(|sig| format_in(value_si, unit, sig))
        .find(|t| {
            let num = t.split(' ').next().unwrap_or("");
            num.parse::<f64>().is_ok_and(|x| round15(x) == target)
        })
        .unwrap_or_else(|| format_in(value_si, unit, MAX_DIGITS))
}

/// `value_si` in `unit` with enough digits to differ from `other_si` shown by
/// [`format_exact_in`] (4 at least): the value in an out-of-range message next to the bound it
/// violates (`100.0000001 MPa`, not `100 MPa`). Equal values show equal text.
pub(crate) fn format_distinct(value_si: f64, other_si: f64, unit: DisplayUnit) -> String {
    let other = format_exact_in(other_si, unit);
    (DISPLAY_DIGITS..=MAX_DIGITS)
        .map(|sig| format_in(value_si, unit, sig))
        .find(|t| *t != other)
        .unwrap_or_else(|| format_in(value_si, unit, MAX_DIGITS))
}

/// Human form of an SI value with a well-chosen unit and 4 significant
/// digits: `2.063e7` Pa → `"20.63 MPa"`, `3.2e-4` m → `"0.32 mm"`,
/// `0.01` s → `"10 ms"`, `1.6e-5` m² → `"16 mm2"`, `0` → `"0 Pa"`.
/// Units are ASCII; the result parses back with [`parse_quantity`](super::parse_quantity).
/// Dimensionless values have no unit (`"0.5"`).
///
/// ```
/// use advisor_kernel::units::{format_quantity, Dim};
/// assert_eq!(format_quantity(2.063e7, Dim::Pressure), "20.63 MPa");
/// assert_eq!(format_quantity(0.01, Dim::Time), "10 ms");
/// ```
pub fn format_quantity(value_si: f64, dim: Dim) -> String {
    if value_si == 0.0 || !value_si.is_finite() {
        let num = if value_si == 0.0 {
            "0".to_string()
        } else {
            format!("{value_si}")
        };
        let unit = dim.si_unit();
        return if unit.is_empty() {
            num
        } else {
            format!("{num} {unit}")
        };
    }
    format_in(value_si, display_unit(value_si, dim), DISPLAY_DIGITS)
}
