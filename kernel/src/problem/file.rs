//! Problem files: a TOML problem file read on top of the default problem, every error naming
//! its key and line (a syntax error, an unknown key or table, a value of the wrong type, a value
//! out of range, a bad `[sweep]` or `[optimize]` entry), and a problem written back as one.

use super::{choice_names, unknown, Field, InputError, Location, Problem, CHOICE_KEYS, TABLE_KEYS};

use crate::params::{spec, PARAMS};
use crate::units::{format_quantity, quote, shorten};

fn line_of(src: &str, offset: usize) -> usize {
    src[..offset.min(src.len())]
        .bytes()
        .filter(|&c| c == b'\n')
        .count()
        + 1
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
        at: Location::File {
            origin: origin.into(),
            line: start.map(|at| line_of(src, at)),
        },
        message: match key {
            Some(k) => format!("{}: {message}", shorten(k)),
            None => message,
        },
    }
}

/// A known key whose TOML value has the wrong type: what is expected, and what was given.
fn wrong_type(name: &str, item: &toml_edit::Item, at: &Location) -> InputError {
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
        at: at.clone(),
        field: Field::param(name),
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
            Location::line(origin, line_of(src, offset))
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
            } else {
                p.read_key(src, name, item, &at)?;
            }
        }
        one_trigger(root, origin)?;
        p.validate()
            .map_err(|e| locate_relation(e, root, &at_of, origin))?;
        Ok(p)
    }

    /// One key of a problem file: a parameter's quantity or number, a choice's name; anything
    /// else (an unknown key or table, a value of the wrong type) refused at `at`.
    fn read_key(
        &mut self,
        src: &str,
        name: &str,
        item: &toml_edit::Item,
        at: &Location,
    ) -> Result<(), InputError> {
        let known = spec(name).is_some() || CHOICE_KEYS.contains(&name);
        let value = match item {
            toml_edit::Item::Value(v) if known => v,
            toml_edit::Item::Table(t) if !known && !t.is_dotted() => {
                return Err(InputError::BadValue {
                    at: at.clone(),
                    field: Field::key(format!("[{}]", dotted_path(name, item))),
                    message: "unknown table (a problem file has one key per parameter and \
                              the tables [sweep] and [optimize])"
                        .into(),
                })
            }
            toml_edit::Item::ArrayOfTables(_) if !known => {
                return Err(InputError::BadValue {
                    at: at.clone(),
                    field: Field::key(format!("[[{name}]]")),
                    message: "unknown array of tables (a problem file has one key per \
                              parameter and the tables [sweep] and [optimize])"
                        .into(),
                })
            }
            _ if !known => return Err(unknown(&dotted_path(name, item), at, Field::None)),
            other => return Err(wrong_type(name, other, at)),
        };
        match value {
            toml_edit::Value::String(s) => {
                self.set_text_at(name, s.value(), at, &Field::param(name))
            }
            toml_edit::Value::Integer(_) | toml_edit::Value::Float(_) if spec(name).is_some() => {
                let x = match value {
                    toml_edit::Value::Integer(i) => *i.value() as f64,
                    toml_edit::Value::Float(f) => *f.value(),
                    _ => f64::NAN,
                };
                self.set_number_at(name, x, &number_text(src, value), at)
            }
            _ => Err(wrong_type(name, item, at)),
        }
    }

    /// A `[sweep]` or `[optimize]` table: every entry is a parameter (or, for `[sweep]`, a
    /// choice) with a list that reads in its unit and lies in its range, checked here so that
    /// the message names the entry's line; the text is kept for the sweep / the optimizer.
    fn read_table(
        &mut self,
        src: &str,
        name: &str,
        item: &toml_edit::Item,
        at: &Location,
        at_of: &dyn Fn(&toml_edit::Key, &toml_edit::Item) -> Location,
    ) -> Result<(), InputError> {
        let Some(table) = item.as_table_like() else {
            return Err(InputError::BadValue {
                at: at.clone(),
                field: Field::key(name),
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
            let field = Field::key(format!("{name}.{k}"));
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
                return Err(unknown(k, &at, Field::key(format!("[{name}]"))));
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
}
/// Two triggers for one falling edge: the file must say which it means.
fn one_trigger(root: &toml_edit::Table, origin: &str) -> Result<(), InputError> {
    let given = |k: &str| {
        root.get(k).is_some_and(|item| {
            !item
                .as_str()
                .is_some_and(|s| s.trim().eq_ignore_ascii_case("none"))
        })
    };
    if given("pulse_off") && given("switch_off_position") {
        return Err(InputError::Inconsistent {
            at: Location::file(origin),
            fields: vec![Field::param("pulse_off"), Field::param("switch_off_position")],
            message: "give either the time of the falling edge (pulse_off) or the position that triggers it (switch_off_position), not both".into(),
        });
    }
    Ok(())
}

/// A relation between keys (an inconsistent problem) located in the file: the line of the
/// first key the file sets, the others named with their own lines; other errors unchanged.
fn locate_relation(
    e: InputError,
    root: &toml_edit::Table,
    at_of: &dyn Fn(&toml_edit::Key, &toml_edit::Item) -> Location,
    origin: &str,
) -> InputError {
    let InputError::Inconsistent {
        fields, message, ..
    } = e
    else {
        return e;
    };
    let line_of_key = |f: &Field| {
        f.name()
            .and_then(|n| root.get_key_value(n))
            .and_then(|(k, item)| match at_of(k, item) {
                Location::File { line, .. } => line,
                Location::Given => None,
            })
    };
    let first = fields.iter().find_map(line_of_key);
    let fields = fields
        .into_iter()
        .map(|f| match (f.name(), line_of_key(&f)) {
            (Some(n), Some(l)) if Some(l) != first => Field::key(format!("{n} (line {l})")),
            _ => f,
        })
        .collect();
    InputError::Inconsistent {
        at: Location::File {
            origin: origin.into(),
            line: first,
        },
        fields,
        message,
    }
}
