//! What a door hands a request: named values in the order given ([`Input`]), each a JSON value
//! ([`Value`]: the command line's flags are strings, Python's keywords numbers, strings, lists
//! and dicts, the server's request bodies JSON), and the readers that turn one value into a
//! typed, SI, range-checked setting. Every door reads a value with the same reader, so a value
//! one door refuses every door refuses, with the same message (the setting spelled the door's
//! way: [`crate::spelling::Spelling`]).
//!
//! A number is SI (a bare pressure below 1000 Pa is refused with a hint, as on the command
//! line); a string is a quantity with its unit (`"47 kg"`, `"0.32mm"`), a list text
//! (`"17,37,57kg"`, `"17kg..57kg"`) or a name; `null` leaves an optional setting at its default.

use crate::problem::{Field, InputError};
use crate::units::{check_bare_si, parse_list, parse_quantity, quote, Dim};
pub use serde_json::Value;

/// Named values in the order given; a name may come more than once (the last one counts).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Input {
    entries: Vec<(String, Value)>,
}

impl Input {
    /// No options given.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add `name = value` (after those already there).
    pub fn push(&mut self, name: &str, value: impl Into<Value>) -> &mut Self {
        self.entries.push((name.to_string(), value.into()));
        self
    }

    /// The members of a JSON object, in order; anything else is refused.
    pub fn from_json(v: &Value) -> Result<Self, InputError> {
        let Value::Object(map) = v else {
            return Err(InputError::bad(
                Field::None,
                format!("a request is a JSON object of settings, got {}", kind(v)),
            ));
        };
        Ok(Self {
            entries: map.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
        })
    }

    /// Take every value of `name` out (in order); `null` values are dropped.
    pub(crate) fn take_all(&mut self, name: &str) -> Vec<Value> {
        let (taken, kept): (Vec<_>, Vec<_>) = self.entries.drain(..).partition(|(k, _)| k == name);
        self.entries = kept;
        taken
            .into_iter()
            .map(|(_, v)| v)
            .filter(|v| !v.is_null())
            .collect()
    }

    /// Take `name` out: its last value, `None` when absent or `null`.
    pub fn take(&mut self, name: &str) -> Option<Value> {
        self.take_all(name).pop()
    }

    /// Whether `name` was given (not `null`).
    pub fn has(&self, name: &str) -> bool {
        self.entries.iter().any(|(k, v)| k == name && !v.is_null())
    }

    /// The entries not taken yet, in order.
    pub fn into_entries(self) -> Vec<(String, Value)> {
        self.entries
    }

    /// The names not taken yet.
    pub fn names(&self) -> Vec<&str> {
        self.entries.iter().map(|(k, _)| k.as_str()).collect()
    }
}

/// What a JSON value is, in a person's words.
pub(crate) fn kind(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("a boolean ({b})"),
        Value::Number(n) => format!("a number ({n})"),
        Value::String(s) => format!("a string ({})", quote(s)),
        Value::Array(_) => "a list".into(),
        Value::Object(_) => "a dict".into(),
    }
}

/// A value as text: a string as it is, a number as written (the readers of lists and names
/// take both).
fn as_text(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    }
}

/// One quantity of dimension `dim`: a number (SI) or a string with its unit.
pub(crate) fn quantity(v: &Value, field: Field, dim: Dim) -> Result<f64, InputError> {
    match v {
        Value::String(s) => parse_quantity(s, dim).map_err(|c| InputError::unit(field, c)),
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            check_bare_si(x, dim, &n.to_string()).map_err(|c| InputError::unit(field, c))
        }
        other => Err(InputError::bad(
            field,
            format!(
                "expected a number (SI) or a quantity string such as \"{}\", got {}",
                example(dim),
                kind(other)
            ),
        )),
    }
}

/// An example quantity of `dim` for messages.
fn example(dim: Dim) -> &'static str {
    match dim {
        Dim::Mass => "47 kg",
        Dim::Pressure => "20.63MPa",
        Dim::Length => "0.32mm",
        Dim::Time => "10ms",
        Dim::Velocity => "1m/s",
        Dim::Area => "10mm2",
        _ => "1",
    }
}

/// [`quantity`] of a setting whose value must be positive and finite (a limit, a speed, a
/// time): outside that is refused naming the range, and a bare number's unit hint is offered
/// only when the value it suggests would be accepted.
pub(crate) fn positive(v: &Value, field: Field, dim: Dim) -> Result<f64, InputError> {
    let x = quantity(v, field.clone(), dim).map_err(|e| match e {
        InputError::Unit { at, field, cause } => {
            let cause = match *cause {
                crate::units::UnitError::BarePressure { text, dim, hint } => {
                    let ok =
                        |h: &String| parse_quantity(h, dim).is_ok_and(|y| y > 0.0 && y.is_finite());
                    crate::units::UnitError::BarePressure {
                        text,
                        dim,
                        hint: hint.filter(ok),
                    }
                }
                other => other,
            };
            InputError::Unit {
                at,
                field,
                cause: Box::new(cause),
            }
        }
        other => other,
    })?;
    if !(x > 0.0 && x.is_finite()) {
        return Err(InputError::out_of_range(
            field,
            crate::units::format_quantity(x, dim),
            format!("> 0 {}", dim.si_unit()).trim_end().to_string(),
        ));
    }
    Ok(x)
}

/// [`positive`] of an optional setting.
pub(crate) fn opt_positive(
    v: Option<Value>,
    field: Field,
    dim: Dim,
) -> Result<Option<f64>, InputError> {
    v.map(|v| positive(&v, field, dim)).transpose()
}

/// A positive quantity, or a band of two (`"0.9m/s..1.1m/s"`, a unit on the last end applying
/// to both, or a list of two): `(low, Some(high))` for a band, `(value, None)` for one value.
pub(crate) fn positive_band(
    v: &Value,
    field: Field,
    dim: Dim,
) -> Result<(f64, Option<f64>), InputError> {
    let ends: Option<Vec<Value>> = match v {
        Value::String(t) => t.split_once("..").map(|(a, b)| {
            let b = b.trim();
            // `0.9..1.1m/s`: the unit of the upper end is the lower end's too.
            let unit = b.trim_start_matches(|c: char| c.is_ascii_digit() || ".eE+-".contains(c));
            let a = a.trim();
            let a = if a.parse::<f64>().is_ok() && !unit.is_empty() {
                format!("{a}{unit}")
            } else {
                a.to_string()
            };
            vec![Value::String(a), Value::String(b.to_string())]
        }),
        Value::Array(items) => Some(items.clone()),
        _ => None,
    };
    let Some(ends) = ends else {
        return Ok((positive(v, field, dim)?, None));
    };
    let [lo, hi] = ends.as_slice() else {
        return Err(InputError::bad(
            field,
            "a band has two ends, MIN..MAX (e.g. 0.9m/s..1.1m/s)",
        ));
    };
    let (lo, hi) = (
        positive(lo, field.clone(), dim)?,
        positive(hi, field.clone(), dim)?,
    );
    if lo >= hi {
        return Err(InputError::bad(
            field,
            format!(
                "the band's lower end {} must be below its upper end {}",
                crate::units::format_quantity(lo, dim),
                crate::units::format_quantity(hi, dim)
            ),
        ));
    }
    Ok((lo, Some(hi)))
}

/// [`quantity`] of an optional setting.
pub(crate) fn opt_quantity(
    v: Option<Value>,
    field: Field,
    dim: Dim,
) -> Result<Option<f64>, InputError> {
    v.map(|v| quantity(&v, field, dim)).transpose()
}

/// A list of quantities: a list text (`"17,37,57kg"`, `"0ms..50ms:11"`), one number, or a list
/// of numbers and quantity strings.
pub(crate) fn quantities(v: &Value, field: Field, dim: Dim) -> Result<Vec<f64>, InputError> {
    match v {
        Value::Array(items) => items
            .iter()
            .map(|i| quantity(i, field.clone(), dim))
            .collect(),
        Value::String(s) => parse_list(s, dim).map_err(|c| InputError::unit(field, c)),
        other => Ok(vec![quantity(other, field, dim)?]),
    }
}

/// A whole number in `lo..=hi`: a JSON integer or its digits as text.
pub(crate) fn whole(v: &Value, field: Field, lo: u64, hi: u64) -> Result<u64, InputError> {
    let n = match v {
        Value::Number(n) => n.as_u64(),
        Value::String(s) => s.trim().parse::<u64>().ok(),
        _ => None,
    };
    match n {
        Some(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(InputError::bad(
            field,
            format!(
                "{}: expected a whole number in {lo}..={hi}",
                as_text(v).map_or_else(|| kind(v), |t| quote(&t))
            ),
        )),
    }
}

/// A yes/no setting: a boolean (or the text `true`/`false`).
pub(crate) fn flag(v: &Value, field: Field) -> Result<bool, InputError> {
    match v {
        Value::Bool(b) => Ok(*b),
        Value::String(s) if s.eq_ignore_ascii_case("true") => Ok(true),
        Value::String(s) if s.eq_ignore_ascii_case("false") => Ok(false),
        other => Err(InputError::bad(
            field,
            format!("expected true or false, got {}", kind(other)),
        )),
    }
}

/// A text (a string; a number as written).
pub(crate) fn text(v: &Value, field: Field) -> Result<String, InputError> {
    as_text(v).ok_or_else(|| InputError::bad(field, format!("expected a string, got {}", kind(v))))
}

/// Names: a comma-separated text (`"opening,response_time"`) or a list of strings; empty items
/// are dropped.
pub fn names(v: &Value, field: Field) -> Result<Vec<String>, InputError> {
    let items: Vec<String> = match v {
        Value::Array(items) => items
            .iter()
            .map(|i| text(i, field.clone()))
            .collect::<Result<_, _>>()?,
        other => vec![text(other, field.clone())?],
    };
    Ok(items
        .iter()
        .flat_map(|s| s.split(','))
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect())
}

/// `NAME=VALUE` items: a text `"a=1,b=2"` (split at commas that start a new `NAME=`), a list
/// of such texts, or a dict `{"a": 1, "b": "2mm"}` (a dict value is kept as its text).
pub(crate) fn assignments(v: &Value, field: Field) -> Result<Vec<(String, String)>, InputError> {
    let pair = |item: &str| {
        item.split_once('=')
            .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
            .filter(|(k, _)| !k.is_empty())
            .ok_or_else(|| {
                InputError::bad(
                    field.clone(),
                    format!("{}: expected NAME=VALUE", quote(item)),
                )
            })
    };
    match v {
        Value::Object(map) => map
            .iter()
            .map(|(k, v)| Ok((k.clone(), text(v, Field::item(&field_name(&field), k))?)))
            .collect(),
        Value::Array(items) => {
            let mut out = Vec::new();
            for i in items {
                out.extend(assignments(i, field.clone())?);
            }
            Ok(out)
        }
        other => split_assignments(&text(other, field.clone())?)
            .iter()
            .map(|s| pair(s))
            .collect(),
    }
}

fn field_name(f: &Field) -> String {
    f.name().unwrap_or_default().to_string()
}

/// Split `a=1,b=0.1mm..0.5mm,c=3` at the commas before a `NAME=` (a value may hold commas: a
/// list `0.1,0.5mm`).
pub(crate) fn split_assignments(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for part in text.split(',') {
        let starts_item = part
            .split_once('=')
            .is_some_and(|(k, _)| !k.trim().is_empty() && k.trim().chars().all(is_name_char));
        match out.last_mut() {
            Some(last) if !starts_item => {
                last.push(',');
                last.push_str(part);
            }
            _ => out.push(part.to_string()),
        }
    }
    out.into_iter()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn readers_take_numbers_and_texts_alike() {
        let f = || Field::option("pmax");
        assert_eq!(
            quantity(&json!("20.63MPa"), f(), Dim::Pressure),
            Ok(20.63e6)
        );
        assert_eq!(quantity(&json!(20.63e6), f(), Dim::Pressure), Ok(20.63e6));
        let e = quantity(&json!(20.63), f(), Dim::Pressure).unwrap_err();
        assert!(e.to_string().contains("did you mean 20.63MPa"), "{e}");
        let e = quantity(&json!(true), f(), Dim::Pressure).unwrap_err();
        assert!(e.to_string().starts_with("pmax: expected a number"), "{e}");
        assert_eq!(
            quantities(&json!("17,37kg"), f(), Dim::Mass),
            Ok(vec![17.0, 37.0])
        );
        assert_eq!(
            quantities(&json!([17, "37kg"]), f(), Dim::Mass),
            Ok(vec![17.0, 37.0])
        );
        let s = || Field::option("samples");
        assert_eq!(whole(&json!(5), s(), 0, 10), Ok(5));
        assert_eq!(whole(&json!("5"), s(), 0, 10), Ok(5));
        for bad in [json!(-1), json!(11), json!(2.5), json!("x")] {
            let e = whole(&bad, s(), 0, 10).unwrap_err().to_string();
            assert!(e.ends_with("expected a whole number in 0..=10"), "{e}");
        }
        assert_eq!(
            names(&json!("opening, response_time"), f()),
            Ok(vec!["opening".to_string(), "response_time".to_string()])
        );
        assert_eq!(
            names(&json!(["opening"]), f()),
            Ok(vec!["opening".to_string()])
        );
    }

    #[test]
    fn assignments_split_where_a_name_starts() {
        assert_eq!(
            split_assignments("opening=0.1,0.5mm,response_time=0ms..50ms"),
            vec!["opening=0.1,0.5mm", "response_time=0ms..50ms"]
        );
        let f = || Field::option("bounds");
        assert_eq!(
            assignments(&json!({"opening": "0.1mm..0.5mm"}), f()),
            Ok(vec![("opening".into(), "0.1mm..0.5mm".into())])
        );
        assert!(assignments(&json!("opening"), f()).is_err());
    }

    #[test]
    fn input_keeps_order_and_takes_the_last() {
        let mut i = Input::new();
        i.push("mass", 17).push("opening", "0.3mm").push("mass", 27);
        assert_eq!(i.take("mass"), Some(json!(27)));
        assert_eq!(i.names(), vec!["opening"]);
        // A JSON object's members come sorted by name (serde_json's map), which is harmless:
        // an object has each name once, and the physics preset is applied first anyway.
        let i = Input::from_json(&json!({"pmax": "20MPa", "mass": 47})).unwrap();
        assert_eq!(i.names(), vec!["mass", "pmax"]);
        assert!(Input::from_json(&json!([1])).is_err());
    }
}
