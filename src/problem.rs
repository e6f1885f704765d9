//! A validated problem: the actuator's parameters, the pulse scenario and the solver settings,
//! all SI, read from the embedded default (the paper's Table 1), a TOML problem file and
//! `--set NAME=VALUE` overrides.
//!
//! Everything a user types is checked here, once, against the ranges of [`crate::params`]; the
//! kernel downstream assumes a valid problem (the model builds its physical constants from it:
//! `model::actuator::Actuator::of`). This layer knows no model type: the choices it validates
//! ([`ResponseModel`], [`CavitationModel`], [`Direction`], [`Physics`]) are its own. Problem files are flat TOML: one key per parameter
//! (`mass = "37 kg"`, or an SI number `mass = 37`), the choices `response_model` and
//! `direction`, and optional tables (`[sweep]`) used by other commands. An unknown key is an error
//! naming the key and its line.

use crate::params::{closest, spec, ParamNote, ParamSpec, Params, PARAMS, VAPOUR_PRESSURE_PA};
use crate::solver::Method;
use crate::spelling::names;
use crate::units::{
    bare_number, check_bare_si, format_quantity, parse_list, parse_quantity, quote, shorten,
    UnitError,
};
use std::f64::consts::PI;

/// The embedded default problem file (identical to `problems/paper.toml`).
pub const PAPER_TOML: &str = include_str!("../problems/paper.toml");

/// Bad input, with the field it concerns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("{at}{field}: {cause}")]
    Unit {
        at: String,
        field: String,
        /// Boxed: it is the largest variant, and every `Result` carrying an `InputError` pays
        /// for it.
        cause: Box<UnitError>,
    },
    /// `value` and `range` are formatted ([`ParamSpec::violation_text`],
    /// [`ParamSpec::range_text`]); `hint` is empty or `; did you mean 0.32mm?`.
    #[error("{at}{}: {value} is out of range, allowed {range}{hint}", shorten(.field))]
    OutOfRange {
        at: String,
        field: String,
        value: String,
        range: String,
        hint: String,
    },
    #[error("{at}unknown parameter '{}'{hint}", shorten(.name))]
    UnknownParameter {
        at: String,
        name: String,
        hint: String,
    },
    #[error("{at}{}: {} is not one of {allowed}", shorten(.field), quote(.value))]
    BadChoice {
        at: String,
        field: String,
        value: String,
        allowed: String,
    },
    #[error("{at}{}: {message}", shorten(.field))]
    BadValue {
        at: String,
        field: String,
        message: String,
    },
    #[error("{fields}: {message}")]
    Inconsistent { fields: String, message: String },
    /// A syntax error: `at` is `f.toml line 3: `.
    #[error("{at}{message}")]
    Toml { at: String, message: String },
}

impl InputError {
    /// The field (parameter, flag or key) the error is about, as named in the message.
    pub fn field(&self) -> &str {
        match self {
            Self::Unit { field, .. }
            | Self::OutOfRange { field, .. }
            | Self::BadChoice { field, .. }
            | Self::BadValue { field, .. } => field,
            Self::UnknownParameter { name, .. } => name,
            Self::Inconsistent { fields, .. } => fields,
            Self::Toml { .. } => "",
        }
    }

    /// The same error about `field` instead (a flag such as `--opening` for the parameter
    /// `opening`); errors about several fields, unknown names and whole files keep theirs.
    pub fn for_field(self, field: &str) -> Self {
        let field = field.to_string();
        match self {
            Self::Unit { at, cause, .. } => Self::Unit { at, field, cause },
            Self::OutOfRange {
                at,
                value,
                range,
                hint,
                ..
            } => Self::OutOfRange {
                at,
                field,
                value,
                range,
                hint,
            },
            Self::BadChoice {
                at, value, allowed, ..
            } => Self::BadChoice {
                at,
                field,
                value,
                allowed,
            },
            Self::BadValue { at, message, .. } => Self::BadValue { at, field, message },
            other => other,
        }
    }
}

/// The out-of-range error for parameter `s` at value `v` (SI), named `field`; `hint` is a unit
/// hint (`0.32mm`) for a bare number.
pub fn out_of_range(
    s: &ParamSpec,
    v: f64,
    at: &str,
    field: &str,
    hint: Option<String>,
) -> InputError {
    InputError::OutOfRange {
        at: at.into(),
        field: field.into(),
        value: s.violation_text(v),
        range: s.range_text(),
        hint: hint.map_or(String::new(), |h| format!("; did you mean {h}?")),
    }
}

/// Direction of the commanded motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// `x_v > 0`: supply to chamber 1, the rod extends.
    Extend,
    /// `x_v < 0`: supply to chamber 2, the rod retracts.
    Retract,
}

names!(Direction; Extend => "extend", Retract => "retract");

/// How the spool follows its command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ResponseModel {
    /// Constant spool speed, full opening reached in `t_sp`.
    Ramp,
    /// First-order lag with time constant `t_sp/3`.
    FirstOrder,
    /// Instantaneous switching whatever `t_sp`.
    Instant,
}

names!(ResponseModel; Ramp => "ramp", FirstOrder => "first-order" | "first_order", Instant => "instant");

/// Cavitation model choice (the floor is `vapour_pressure`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CavitationModel {
    /// The paper's ideal liquid (any pressure).
    None,
    /// Pressure held at the floor while the chamber expands (Hopsan).
    Clamp,
    /// Mass-conserving vapour/air void at the floor.
    Vapour,
}

names!(CavitationModel; None => "none", Clamp => "clamp", Vapour => "vapour" | "vapor");

/// A named set of physics options (issue 7): `paper` reproduces the paper's figures,
/// `realistic` adds what a real oil and a real cylinder do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Physics {
    /// Ideal liquid, constant bulk modulus, no end stops (the paper's model).
    Paper,
    /// Vapour cavitation at −0.1 MPa gauge, 0.5 % entrained air, end stops.
    Realistic,
}

names!(Physics; Paper => "paper", Realistic => "realistic");

/// End-stop stiffness of the realistic preset, N/m (a steel stop: E·A/l ≈ 2e11·1e-3/0.2).
pub const REALISTIC_STOP_STIFFNESS: f64 = 1e9;
/// End-stop damping of the realistic preset, N·s/m (about half of critical at 37 kg).
pub const REALISTIC_STOP_DAMPING: f64 = 1e5;
/// Air fraction of the realistic preset.
pub const REALISTIC_AIR_FRACTION: f64 = 0.005;

/// How long the nominal run goes on after the falling edge without an `end_time`, s (SPEC §2:
/// `t_off + 0.4 s`, extended while the rod still moves).
pub const RUN_AFTER_FALLING_EDGE_S: f64 = 0.4;

/// Keys that are not numeric parameters.
pub const CHOICE_KEYS: [&str; 5] = [
    "response_model",
    "direction",
    "cavitation",
    "physics",
    "method",
];
/// Tables a problem file may carry for other commands.
pub const TABLE_KEYS: [&str; 2] = ["sweep", "optimize"];

/// A validated problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub params: Params,
    pub response_model: ResponseModel,
    pub direction: Direction,
    pub cavitation: CavitationModel,
    /// The last preset applied (options set afterwards refine it).
    pub physics: Physics,
    /// Integration method (`rodas4`, default, or `trbdf2`); `rtol` sets its accuracy.
    pub method: Method,
    /// `[sweep]` table of a problem file: parameter name → list text (validated by the sweep).
    pub sweep: Vec<(String, String)>,
    /// `[optimize]` table: key → value text (validated by the optimizer).
    pub optimize: Vec<(String, String)>,
    /// Remarks about the values set ([`ParamNote`]), at most one per parameter, kept in step
    /// with the values: setting a parameter again replaces its note.
    notes: Vec<ParamNote>,
}

impl Default for Problem {
    /// The paper's problem (Table 1 and SPEC §1).
    fn default() -> Self {
        Self {
            params: Params::default(),
            response_model: ResponseModel::Ramp,
            direction: Direction::Extend,
            cavitation: CavitationModel::None,
            physics: Physics::Paper,
            method: Method::default(),
            sweep: Vec::new(),
            optimize: Vec::new(),
            notes: Vec::new(),
        }
    }
}

fn line_of(src: &str, offset: usize) -> usize {
    src[..offset.min(src.len())]
        .bytes()
        .filter(|&c| c == b'\n')
        .count()
        + 1
}

/// The names a choice key takes (`response_model` → `ramp | first-order | instant`).
pub fn choice_names(name: &str) -> Option<&'static [&'static str]> {
    match name {
        "response_model" => Some(&ResponseModel::NAMES),
        "cavitation" => Some(&CavitationModel::NAMES),
        "physics" => Some(&Physics::NAMES),
        "direction" => Some(&Direction::NAMES),
        "method" => Some(&Method::NAMES),
        _ => None,
    }
}

/// What a TOML item is, in a person's words: `an integer (3)`, `a boolean (true)`, `a table`.
fn toml_kind(item: &toml_edit::Item) -> String {
    use toml_edit::{Item, Value};
    match item {
        Item::None => "nothing".into(),
        Item::Table(_) => "a table".into(),
        Item::ArrayOfTables(_) => "an array of tables".into(),
        Item::Value(v) => match v {
            Value::String(s) => format!("a string ({})", quote(s.value())),
            Value::Integer(i) => format!("an integer ({})", i.value()),
            Value::Float(f) => format!("a number ({})", f.value()),
            Value::Boolean(b) => format!("a boolean ({})", b.value()),
            Value::Datetime(d) => format!("a date-time ({})", d.value()),
            Value::Array(_) => "an array".into(),
            Value::InlineTable(_) => "an inline table".into(),
        },
    }
}

/// A TOML number as the user wrote it (for hints and list text), falling back to Rust's form.
fn number_text(src: &str, v: &toml_edit::Value) -> String {
    let raw = v.span().and_then(|sp| src.get(sp)).map(str::trim);
    match v {
        toml_edit::Value::Integer(i) => i.value().to_string(),
        toml_edit::Value::Float(f) => raw
            .filter(|r| r.parse::<f64>().is_ok())
            .map_or_else(|| format!("{:e}", f.value()), str::to_string),
        _ => raw.unwrap_or("").to_string(),
    }
}

/// Text of a `[sweep]` / `[optimize]` entry: a string, a number, or an array of them joined
/// by commas (`[17, 27, "37 kg"]` → `17,27,37 kg`).
fn entry_text(src: &str, v: &toml_edit::Value) -> Option<String> {
    use toml_edit::Value;
    match v {
        Value::String(s) => Some(s.value().clone()),
        Value::Integer(_) | Value::Float(_) => Some(number_text(src, v)),
        Value::Array(items) => {
            let parts: Option<Vec<String>> = items
                .iter()
                .map(|it| match it {
                    Value::Array(_) => None,
                    other => entry_text(src, other),
                })
                .collect();
            parts.map(|p| p.join(","))
        }
        _ => None,
    }
}

/// `a.b.c` for a dotted key or a table header `[a.b]`, each part written as in TOML (quoted
/// unless bare: `"".a`).
fn dotted_path(key: &str, item: &toml_edit::Item) -> String {
    let part = |k: &str| {
        let bare = !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if bare {
            k.to_string()
        } else {
            toml::Value::String(k.to_string()).to_string()
        }
    };
    let mut path = part(key);
    let mut cur = item;
    // Only tables the file did not open itself (`a` of `[a.b]` or of `a.b = 1`) are part of
    // the key; `[foo]`'s own keys are not.
    while let toml_edit::Item::Table(t) = cur {
        if !(t.is_implicit() || t.is_dotted()) {
            break;
        }
        let mut it = t.iter();
        match (it.next(), it.next()) {
            (Some((k, next)), None) => {
                path.push('.');
                path.push_str(&part(k));
                cur = next;
            }
            _ => break,
        }
    }
    path
}

/// A syntax error of the TOML reader in the user's words, with the line and, when the line
/// has one, the key (`mass = = 3` → `line 1: mass: …`).
fn toml_syntax_error(src: &str, origin: &str, e: &toml_edit::TomlError) -> InputError {
    let start = e.span().map(|sp| sp.start);
    let line_text = start.map(|at| {
        let begin = src[..at.min(src.len())].rfind('\n').map_or(0, |i| i + 1);
        let end = src[begin..].find('\n').map_or(src.len(), |i| begin + i);
        &src[begin..end]
    });
    let key = line_text
        .and_then(|l| l.split_once('='))
        .map(|(k, _)| k.trim().trim_matches('"'))
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    let raw = e.message().trim().replace('\n', "; ");
    let message = if raw.contains("number too large") {
        "the integer is too large for TOML (64 bits, at most 9223372036854775807): write it as \
         a float (1e23) or a quantity string (\"1e23 N/m\")"
            .to_string()
    } else if raw.contains("invalid floating-point number") {
        format!("{raw} (a TOML float looks like 0.32, 1e-6 or 6.3e6 and is at most 1.8e308)")
    } else {
        raw
    };
    InputError::Toml {
        at: match start {
            Some(at) => format!("{origin} line {}: ", line_of(src, at)),
            None => format!("{origin}: "),
        },
        message: match key {
            Some(k) => format!("{}: {message}", shorten(k)),
            None => message,
        },
    }
}

/// The values a list gives a parameter or a choice (a sweep axis, a `[sweep]` entry).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// A numeric parameter, SI; `None` is an optional parameter left absent (`none`).
    Numbers(Vec<Option<f64>>),
    /// A choice (`response_model`, `direction`, …).
    Choices(Vec<String>),
}

/// A unit error about parameter `s`, named `field`. A bare pressure's hint is recomputed for
/// the parameter, so that it suggests a value inside its range (or none).
fn unit_error(s: &ParamSpec, cause: UnitError, at: &str, field: &str) -> InputError {
    let cause = match cause {
        UnitError::BarePressure { text, dim, .. } => {
            let hint = bare_number(&text).and_then(|(x, typed)| s.unit_hint(x, typed));
            UnitError::BarePressure { text, dim, hint }
        }
        other => other,
    };
    InputError::Unit {
        at: at.into(),
        field: field.into(),
        cause: Box::new(cause),
    }
}

/// A known key whose TOML value has the wrong type: what is expected, and what was given.
fn wrong_type(name: &str, item: &toml_edit::Item, at: &str) -> InputError {
    let got = toml_kind(item);
    let message = match (choice_names(name), spec(name)) {
        (Some(names), _) => format!("expected a string, one of {}; got {got}", names.join(" | ")),
        (None, Some(s)) => {
            let example = format_quantity(s.reference().unwrap_or(1.0), s.dim);
            let lists = if matches!(item, toml_edit::Item::Value(toml_edit::Value::Array(_))) {
                " (lists belong in the [sweep] table)"
            } else {
                ""
            };
            format!(
                "expected one value, a quantity string such as \"{example}\" or a plain SI \
                 number; got {got}{lists}"
            )
        }
        (None, None) => format!("unexpected {got}"),
    };
    InputError::BadValue {
        at: at.into(),
        field: name.into(),
        message,
    }
}

impl Problem {
    /// Read a problem file on top of the default problem. `origin` names the file in messages.
    ///
    /// Every error names the key and its line: a syntax error, an unknown key or table, a value
    /// of the wrong type (a number, string, boolean, date, array or table where another is
    /// expected: the message says what is expected and what was given), a value out of range,
    /// and a bad entry of the `[sweep]` or `[optimize]` table.
    pub fn from_toml(src: &str, origin: &str) -> Result<Self, InputError> {
        // The origin (a path) is not cut: a real path may be long; absurd ones are the binary's
        // catch-all's job (`units::shorten_words`).
        let doc =
            toml_edit::ImDocument::parse(src).map_err(|e| toml_syntax_error(src, origin, &e))?;
        let root = doc.as_table();
        let at_of = |key: &toml_edit::Key, item: &toml_edit::Item| {
            let offset = key.span().or_else(|| item.span()).map_or(0, |sp| sp.start);
            format!("{origin} line {}: ", line_of(src, offset))
        };
        let mut p = Problem::default();
        // A preset first, so that the file's own keys refine it whatever their order.
        let mut keys: Vec<&str> = root.iter().map(|(k, _)| k).collect();
        keys.sort_by_key(|k| *k != "physics");
        for name in keys {
            let Some((key, item)) = root.get_key_value(name) else {
                continue;
            };
            let at = at_of(key, item);
            if TABLE_KEYS.contains(&name) {
                p.read_table(src, name, item, &at, &at_of)?;
                continue;
            }
            let known = spec(name).is_some() || CHOICE_KEYS.contains(&name);
            let value = match item {
                toml_edit::Item::Value(v) if known => v,
                toml_edit::Item::Table(t) if !known && !t.is_dotted() => {
                    return Err(InputError::BadValue {
                        at,
                        field: format!("[{}]", dotted_path(name, item)),
                        message: "unknown table (a problem file has one key per parameter and \
                                  the tables [sweep] and [optimize])"
                            .into(),
                    })
                }
                toml_edit::Item::ArrayOfTables(_) if !known => {
                    return Err(InputError::BadValue {
                        at,
                        field: format!("[[{name}]]"),
                        message: "unknown array of tables (a problem file has one key per \
                                  parameter and the tables [sweep] and [optimize])"
                            .into(),
                    })
                }
                _ if !known => return Err(unknown(&dotted_path(name, item), &at)),
                other => return Err(wrong_type(name, other, &at)),
            };
            match value {
                toml_edit::Value::String(s) => p.set_text_at(name, s.value(), &at, name)?,
                toml_edit::Value::Integer(_) | toml_edit::Value::Float(_)
                    if spec(name).is_some() =>
                {
                    let x = match value {
                        toml_edit::Value::Integer(i) => *i.value() as f64,
                        toml_edit::Value::Float(f) => *f.value(),
                        _ => f64::NAN,
                    };
                    p.set_number_at(name, x, &number_text(src, value), &at)?;
                }
                _ => return Err(wrong_type(name, item, &at)),
            }
        }
        // Two triggers for one falling edge: the file must say which it means.
        let given = |k: &str| {
            root.get(k).is_some_and(|item| {
                !item
                    .as_str()
                    .is_some_and(|s| s.trim().eq_ignore_ascii_case("none"))
            })
        };
        if given("pulse_off") && given("switch_off_position") {
            return Err(InputError::Inconsistent {
                fields: format!("{origin}: pulse_off, switch_off_position"),
                message: "give either the time of the falling edge (pulse_off) or the position that triggers it (switch_off_position), not both".into(),
            });
        }
        p.validate().map_err(|e| match e {
            // A relation between keys: name the lines of those the file sets.
            InputError::Inconsistent { fields, message } => {
                let lines: Vec<String> = fields
                    .split(", ")
                    .filter_map(|f| root.get_key_value(f))
                    .map(|(k, item)| at_of(k, item))
                    .map(|at| at.trim_end_matches(": ").to_string())
                    .collect();
                let fields = if lines.is_empty() {
                    fields
                } else {
                    format!("{}: {fields}", lines.join(", "))
                };
                InputError::Inconsistent { fields, message }
            }
            other => other,
        })?;
        Ok(p)
    }

    /// A `[sweep]` or `[optimize]` table: every entry is a parameter (or, for `[sweep]`, a
    /// choice) with a list that reads in its unit and lies in its range, checked here so that
    /// the message names the entry's line; the text is kept for the sweep / the optimizer.
    fn read_table(
        &mut self,
        src: &str,
        name: &str,
        item: &toml_edit::Item,
        at: &str,
        at_of: &dyn Fn(&toml_edit::Key, &toml_edit::Item) -> String,
    ) -> Result<(), InputError> {
        let Some(table) = item.as_table_like() else {
            return Err(InputError::BadValue {
                at: at.into(),
                field: name.into(),
                message: format!(
                    "expected a table ([{name}] followed by NAME = LIST lines), got {}",
                    toml_kind(item)
                ),
            });
        };
        let mut entries = Vec::new();
        for (k, _) in table.iter() {
            let Some((key, entry)) = table.get_key_value(k) else {
                continue;
            };
            let at = at_of(key, entry);
            let field = format!("{name}.{k}");
            let text = entry
                .as_value()
                .and_then(|v| entry_text(src, v))
                .ok_or_else(|| InputError::BadValue {
                    at: at.clone(),
                    field: field.clone(),
                    message: format!(
                        "expected a list: a string (\"17kg..57kg:5\"), a number or an array of \
                         them, got {}",
                        toml_kind(entry)
                    ),
                })?;
            let known = spec(k).is_some() || (name == "sweep" && CHOICE_KEYS.contains(&k));
            if !known {
                return Err(unknown(k, &format!("{at}[{name}] ")));
            }
            Self::parse_values(k, &text, &field, &at)?;
            entries.push((k.to_string(), text));
        }
        if name == "sweep" {
            self.sweep = entries;
        } else {
            self.optimize = entries;
        }
        Ok(())
    }

    /// The problem as a problem file that [`Problem::from_toml`] reads back to an equal problem
    /// (the `[sweep]` and `[optimize]` tables aside): every parameter as an SI quantity string
    /// with its unit in shortest round-trip form, `none` for an absent one, and the choices.
    pub fn to_toml(&self) -> String {
        let quote = |s: &str| toml::Value::String(s.to_string()).to_string();
        let mut out = format!(
            "physics = {}\nresponse_model = {}\ndirection = {}\ncavitation = {}\n",
            quote(self.physics.name()),
            quote(self.response_model.name()),
            quote(self.direction.name()),
            quote(self.cavitation.name()),
        );
        for s in PARAMS {
            // A position-triggered falling edge replaces the time-triggered one.
            if s.name == "pulse_off" && self.params.switch_off_position.is_some() {
                continue;
            }
            let text = match s.get(&self.params) {
                None => "none".to_string(),
                Some(v) => format!("{v:e} {}", s.dim.si_unit()).trim_end().to_string(),
            };
            out.push_str(&format!("{} = {}\n", s.name, quote(&text)));
        }
        out
    }

    fn spec_at(&self, name: &str, at: &str) -> Result<&'static ParamSpec, InputError> {
        spec(name).ok_or_else(|| unknown(name, at))
    }

    /// Set a parameter from text: a quantity with unit, `none` for an optional one, or a choice.
    pub fn set_text(&mut self, name: &str, text: &str) -> Result<(), InputError> {
        self.set_text_at(name, text, "", name)
    }

    /// [`Problem::set_text`] with the place (`f.toml line 3: `) and the field name for messages
    /// (`--opening` for a flag).
    fn set_text_at(
        &mut self,
        name: &str,
        text: &str,
        at: &str,
        field: &str,
    ) -> Result<(), InputError> {
        let text = text.trim();
        if let Some(names) = choice_names(name) {
            let bad = || InputError::BadChoice {
                at: at.into(),
                field: field.into(),
                value: text.into(),
                allowed: names.join(" | "),
            };
            match name {
                "response_model" => {
                    self.response_model = ResponseModel::from_name(text).ok_or_else(bad)?
                }
                "cavitation" => {
                    self.cavitation = CavitationModel::from_name(text).ok_or_else(bad)?
                }
                "physics" => self.apply_physics(Physics::from_name(text).ok_or_else(bad)?),
                "method" => self.method = Method::from_name(text).ok_or_else(bad)?,
                _ => self.direction = Direction::from_name(text).ok_or_else(bad)?,
            }
            return Ok(());
        }
        let s = self.spec_at(name, at)?;
        if text.eq_ignore_ascii_case("none") {
            return self.set_checked(s, None, at, field, None);
        }
        let bare = bare_number(text);
        let v = parse_quantity(text, s.dim).map_err(|cause| unit_error(s, cause, at, field))?;
        self.set_checked(s, Some(v), at, field, bare)
    }

    /// A plain TOML number for parameter `name` (SI; `typed` as written, for hints).
    fn set_number_at(
        &mut self,
        name: &str,
        x: f64,
        typed: &str,
        at: &str,
    ) -> Result<(), InputError> {
        let s = self.spec_at(name, at)?;
        let x = check_bare_si(x, s.dim, typed).map_err(|cause| unit_error(s, cause, at, name))?;
        self.set_checked(s, Some(x), at, name, Some((x, typed)))
    }

    /// Apply a physics preset: `paper` restores the ideal liquid without end stops, `realistic`
    /// sets vapour cavitation at −0.1 MPa, 0.5 % air and end stops. Other parameters are kept.
    pub fn apply_physics(&mut self, preset: Physics) {
        let p = &mut self.params;
        match preset {
            Physics::Paper => {
                self.cavitation = CavitationModel::None;
                p.air_fraction = 0.0;
                p.end_stop_stiffness = None;
                p.end_stop_damping = 0.0;
            }
            Physics::Realistic => {
                self.cavitation = CavitationModel::Vapour;
                p.vapour_pressure = VAPOUR_PRESSURE_PA;
                p.air_fraction = REALISTIC_AIR_FRACTION;
                p.end_stop_stiffness = Some(REALISTIC_STOP_STIFFNESS);
                p.end_stop_damping = REALISTIC_STOP_DAMPING;
            }
        }
        self.physics = preset;
    }

    /// Short description of the physics in force, for every output.
    pub fn physics_summary(&self) -> String {
        let p = &self.params;
        let mut parts = vec![format!("cavitation {}", self.cavitation.name())];
        if self.cavitation != CavitationModel::None {
            parts.push(format!("floor {:.3} MPa", p.vapour_pressure / 1e6));
        }
        if p.air_fraction > 0.0 {
            parts.push(format!("{:.2} % air", p.air_fraction * 100.0));
        }
        parts.push(if p.end_stop_stiffness.is_some() {
            "end stops".into()
        } else {
            "no end stops".to_string()
        });
        if p.cushion_length.is_some() {
            parts.push("cushions".into());
        }
        if p.piston_leakage > 0.0 || p.valve_leakage > 0.0 {
            parts.push("leakage".into());
        }
        if p.relief_pressure.is_some() {
            parts.push(format!(
                "relief valves at {:.2} MPa",
                p.relief_pressure.unwrap_or(0.0) / 1e6
            ));
        }
        format!("{} ({})", self.physics.name(), parts.join(", "))
    }

    /// Set a parameter to an SI value (checked against its range).
    pub fn set_value(&mut self, name: &str, value: Option<f64>) -> Result<(), InputError> {
        let s = self.spec_at(name, "")?;
        self.set_checked(s, value, "", name, None)
    }

    /// Set `s` after the range check. `bare` is the number as typed when the value came
    /// without a unit: an out-of-range error then carries a unit hint, and so does the note of
    /// an implausible value.
    fn set_checked(
        &mut self,
        s: &'static ParamSpec,
        value: Option<f64>,
        at: &str,
        field: &str,
        bare: Option<(f64, &str)>,
    ) -> Result<(), InputError> {
        if let Some(v) = value {
            if !s.bounds.contains(v) {
                let hint = bare.and_then(|(x, typed)| s.unit_hint(x, typed));
                return Err(out_of_range(s, v, at, field, hint));
            }
        } else if !s.optional {
            return Err(InputError::BadValue {
                at: at.into(),
                field: field.into(),
                message: "cannot be none: it needs a value".into(),
            });
        }
        s.set_unchecked(&mut self.params, value);
        self.notes.retain(|n| n.name() != s.name);
        if let Some(note) = value.and_then(|v| s.note(v, bare)) {
            self.notes.push(note);
        }
        Ok(())
    }

    /// Remarks about the values set (far outside the paper's range, …), for the user to see.
    /// They follow the values: a parameter set again loses its old note.
    pub fn notes(&self) -> &[ParamNote] {
        &self.notes
    }

    /// Read a list for parameter or choice `name` (a sweep axis, a `[sweep]` entry):
    /// `0.12,0.22,0.32mm`, `0ms..50ms:11`, `ramp,first-order`; an optional parameter also takes
    /// `none` elements (`none,5,10mm2`, where a unit on the last element applies back to the
    /// nearest `none`). Every value is checked against the parameter's range. `field` names the
    /// list in messages (`--mass`, `sweep.mass`), `at` its place (`f.toml line 9: `).
    pub fn parse_values(
        name: &str,
        text: &str,
        field: &str,
        at: &str,
    ) -> Result<Values, InputError> {
        let mut probe = Problem::default();
        if CHOICE_KEYS.contains(&name) {
            let items: Vec<String> = text.split(',').map(|s| s.trim().to_string()).collect();
            for it in &items {
                probe.set_text_at(name, it, at, field)?;
            }
            return Ok(Values::Choices(items));
        }
        let s = spec(name).ok_or_else(|| unknown(name, at))?;
        // A list of bare numbers only (`0.12,0.22,0.32`) gets a hint for the whole list.
        let bare: Option<Vec<f64>> = text
            .split(',')
            .map(|e| bare_number(e).map(|(x, _)| x))
            .collect();
        let list_hint = || {
            let numbers = bare.as_deref()?;
            let sym = s.hint_unit(numbers)?;
            Some(format!("{}{sym}", shorten(text.trim())))
        };
        let read = |part: &str| {
            parse_list(part, s.dim).map_err(|cause| match cause {
                UnitError::BarePressure { text: t, dim, .. } if bare.is_some() => {
                    InputError::Unit {
                        at: at.into(),
                        field: field.into(),
                        cause: Box::new(UnitError::BarePressure {
                            text: t,
                            dim,
                            hint: list_hint(),
                        }),
                    }
                }
                cause => unit_error(s, cause, at, field),
            })
        };
        let is_none = |e: &str| e.trim().eq_ignore_ascii_case("none");
        let mut values: Vec<Option<f64>> = Vec::new();
        if s.optional && text.split(',').any(is_none) {
            let mut run: Vec<&str> = Vec::new();
            for e in text.split(',') {
                if is_none(e) {
                    if !run.is_empty() {
                        values.extend(read(&run.join(","))?.into_iter().map(Some));
                        run.clear();
                    }
                    values.push(None);
                } else {
                    run.push(e);
                }
            }
            if !run.is_empty() {
                values.extend(read(&run.join(","))?.into_iter().map(Some));
            }
        } else {
            values.extend(read(text)?.into_iter().map(Some));
        }
        for &v in &values {
            if let Some(x) = v.filter(|x| !s.bounds.contains(*x)) {
                return Err(out_of_range(s, x, at, field, list_hint()));
            }
            probe.set_checked(s, v, at, field, None)?;
        }
        Ok(Values::Numbers(values))
    }

    /// Value of a numeric parameter (SI), `None` when absent or unknown.
    pub fn get(&self, name: &str) -> Option<f64> {
        spec(name).and_then(|s| s.get(&self.params))
    }

    /// Cap-end area S1, m².
    pub fn area_a(&self) -> f64 {
        let p = &self.params;
        p.area_a
            .unwrap_or(PI * p.piston_diameter * p.piston_diameter / 4.0)
    }

    /// Rod-end area S2, m².
    pub fn area_b(&self) -> f64 {
        let p = &self.params;
        p.area_b
            .unwrap_or(PI * (p.piston_diameter.powi(2) - p.rod_diameter.powi(2)) / 4.0)
    }

    /// Rod position at t = 0, m.
    pub fn initial_position(&self) -> f64 {
        self.params
            .initial_position
            .unwrap_or(0.5 * self.params.stroke)
    }

    /// End of the nominal run, s.
    pub fn end_time(&self) -> f64 {
        self.params
            .end_time
            .unwrap_or(self.params.pulse_off + RUN_AFTER_FALLING_EDGE_S)
    }

    /// Check every parameter's range and the relations between them.
    pub fn validate(&self) -> Result<(), InputError> {
        let p = &self.params;
        for s in PARAMS {
            if let Some(v) = s.get(p) {
                if !s.bounds.contains(v) {
                    return Err(out_of_range(s, v, "", s.name, None));
                }
            } else if !s.optional {
                return Err(InputError::BadValue {
                    at: String::new(),
                    field: s.name.into(),
                    message: "needs a value".into(),
                });
            }
        }
        let rel = |ok: bool, fields: &str, message: String| {
            if ok {
                Ok(())
            } else {
                Err(InputError::Inconsistent {
                    fields: fields.into(),
                    message,
                })
            }
        };
        if p.area_b.is_none() {
            rel(
                p.rod_diameter < p.piston_diameter,
                "rod_diameter, piston_diameter",
                format!(
                    "the rod ({}) must be narrower than the piston ({})",
                    format_quantity(p.rod_diameter, crate::units::Dim::Length),
                    format_quantity(p.piston_diameter, crate::units::Dim::Length)
                ),
            )?;
        }
        rel(
            p.tank_pressure < p.pump_pressure,
            "tank_pressure, pump_pressure",
            "the tank pressure must be below the pump pressure".into(),
        )?;
        rel(
            self.cavitation == CavitationModel::None || p.vapour_pressure < p.pump_pressure,
            "vapour_pressure, pump_pressure",
            format!(
                "the cavitation floor ({}) must be below the pump pressure ({})",
                format_quantity(p.vapour_pressure, crate::units::Dim::Pressure),
                format_quantity(p.pump_pressure, crate::units::Dim::Pressure)
            ),
        )?;
        rel(
            p.stiction_friction >= p.coulomb_friction,
            "stiction_friction, coulomb_friction",
            "stiction friction must be at least the Coulomb friction".into(),
        )?;
        let x0 = self.initial_position();
        rel(
            x0 > 0.0 && x0 < p.stroke,
            "initial_position, stroke",
            format!(
                "the start position must lie inside the stroke (0, {} m)",
                p.stroke
            ),
        )?;
        rel(
            p.pulse_on < p.pulse_off,
            "pulse_on, pulse_off",
            "the rising edge must come before the falling edge".into(),
        )?;
        match p.switch_off_position {
            None => rel(
                self.end_time() > p.pulse_off,
                "end_time, pulse_off",
                "the run must end after the falling edge".into(),
            )?,
            Some(xs) => {
                let ahead = match self.direction {
                    Direction::Extend => xs > x0,
                    Direction::Retract => xs < x0,
                };
                rel(
                    xs < p.stroke,
                    "switch_off_position, stroke",
                    format!(
                        "the switch-off position {} must lie inside the stroke (0, {})",
                        format_quantity(xs, crate::units::Dim::Length),
                        format_quantity(p.stroke, crate::units::Dim::Length)
                    ),
                )?;
                rel(
                    ahead,
                    "switch_off_position, initial_position, direction",
                    format!(
                        "the switch-off position {} lies behind the start {} for {}: the rod would never reach it",
                        format_quantity(xs, crate::units::Dim::Length),
                        format_quantity(x0, crate::units::Dim::Length),
                        self.direction.name()
                    ),
                )?;
            }
        }
        Ok(())
    }

    /// Signed spool amplitude, m.
    pub fn spool_amplitude(&self) -> f64 {
        match self.direction {
            Direction::Extend => self.params.opening,
            Direction::Retract => -self.params.opening,
        }
    }
}

/// The error for an unknown parameter name, with a "did you mean" hint.
pub fn unknown(name: &str, at: &str) -> InputError {
    let hint = match closest(name, &CHOICE_KEYS) {
        Some(c) => format!(" (did you mean '{c}'?)"),
        None => " (see `advisor params` for the list)".into(),
    };
    InputError::UnknownParameter {
        at: at.into(),
        name: name.into(),
        hint,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_file_equals_the_embedded_default() {
        let p = Problem::from_toml(PAPER_TOML, "paper.toml").unwrap();
        assert_eq!(p, Problem::default());
    }

    #[test]
    fn units_and_si_numbers_are_read() {
        let p = Problem::from_toml(
            "mass = \"47kg\"\nopening = 0.00042\npump_pressure = \"63 bar\"\n",
            "t",
        )
        .unwrap();
        assert_eq!(p.params.mass, 47.0);
        assert_eq!(p.params.opening, 0.00042);
        assert!((p.params.pump_pressure - 6.3e6).abs() < 1e-6);
    }

    #[test]
    fn unknown_key_names_key_and_line() {
        let e = Problem::from_toml("mass = 37\n\nmas = 3\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'mas'") && e.contains("line 3") && e.contains("did you mean 'mass'"),
            "{e}"
        );
    }

    #[test]
    fn bad_values_name_field_and_range() {
        let e = Problem::from_toml("mass = -3\n", "f")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mass") && e.contains("out of range") && e.contains("kg"),
            "{e}"
        );
        let e = Problem::from_toml("rod_diameter = \"45mm\"\n", "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rod_diameter") && e.contains("narrower"), "{e}");
        let e = Problem::from_toml("pump_pressure = 6.3\n", "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean 6.3MPa"), "{e}");
        let e = Problem::from_toml("mass = \"3 parsec\"\n", "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mass") && e.contains("parsec"), "{e}");
        let e = Problem::from_toml("mass = = 3\n", "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1"), "{e}");
        let e = Problem::from_toml("direction = \"up\"\n", "f")
            .unwrap_err()
            .to_string();
        assert!(e.contains("extend | retract"), "{e}");
    }

    #[test]
    fn optional_parameters_accept_none() {
        let mut p = Problem::default();
        p.set_text("throttle_a", "16mm2").unwrap();
        assert!((p.params.throttle_a.unwrap() - 16e-6).abs() < 1e-12);
        p.set_text("throttle_a", "none").unwrap();
        assert_eq!(p.params.throttle_a, None);
        assert!(p.set_text("mass", "none").is_err());
    }

    #[test]
    fn to_toml_reads_back_to_the_same_problem() {
        let mut cases = vec![Problem::default()];
        let mut p = Problem::default();
        p.set_text("physics", "realistic").unwrap();
        for (k, v) in [
            ("mass", "47kg"),
            ("opening", "0.4198mm"),
            ("throttle_b", "12.5mm2"),
            ("transition_pressure", "100Pa"),
            ("response_model", "first-order"),
            ("direction", "retract"),
            ("relief_gain", "0.3l/min/bar"),
            ("initial_position", "0.6m"),
        ] {
            p.set_text(k, v).unwrap();
        }
        cases.push(p);
        for p in cases {
            let text = p.to_toml();
            assert_eq!(
                Problem::from_toml(&text, "round trip").unwrap(),
                p,
                "{text}"
            );
        }
    }

    #[test]
    fn paper_geometry() {
        let p = Problem::default();
        assert!((p.area_a() / p.area_b() - 1.641).abs() < 1e-3);
        assert_eq!(p.initial_position(), 0.4);
        assert!((p.end_time() - 0.61).abs() < 1e-12);
    }
}
