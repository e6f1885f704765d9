//! Bad input: what was wrong, about which setting ([`Field`]) and where it was given
//! ([`Location`]).
//!
//! The library never writes a flag or a keyword: an error carries the setting by the library's
//! name for it, and each door spells it its own way through [`Spelling`] (the command line as
//! `--mass` or `--set bulk_modulus`, Python as the keyword `mass`, the server as the JSON key). A
//! value read from a file is named as the file writes it (`f.toml line 3: mass`), whatever the
//! door. `Display` is the library's own spelling ([`Plain`]).

pub use crate::spelling::Field;
use crate::spelling::{Plain, Setting, Spelling};
use crate::units::{quote, shorten, UnitError};

/// Where a bad value was given.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Location {
    /// Through the door itself (a flag, a keyword, a key of a request): the field says where.
    #[default]
    Given,
    /// In a file (`origin` names it), at a line when known.
    File {
        /// Where the problem came from (`paper.toml`, a file's path).
        origin: String,
        /// The line in that file (`None`: not from a line).
        line: Option<usize>,
    },
}

impl Location {
    /// A line of file `origin`.
    pub(crate) fn line(origin: &str, line: usize) -> Self {
        Self::File {
            origin: origin.into(),
            line: Some(line),
        }
    }

    /// File `origin` as a whole.
    pub fn file(origin: &str) -> Self {
        Self::File {
            origin: origin.into(),
            line: None,
        }
    }

    /// The prefix of a message: `f.toml line 3: `, `rule.json: ` or nothing.
    pub(crate) fn prefix(&self) -> String {
        match self {
            Self::Given => String::new(),
            Self::File {
                origin,
                line: Some(l),
            } => format!("{origin} line {l}: "),
            Self::File { origin, line: None } => format!("{origin}: "),
        }
    }
}

/// Bad input, with the setting it concerns and where it was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.describe(&Plain))]
pub enum InputError {
    /// A quantity that could not be read as a value of its dimension (`cause` says why).
    Unit {
        /// Where the input came from.
        at: Location,
        /// The flag or key at fault.
        field: Field,
        /// Boxed: it is the largest variant, and every `Result` carrying an `InputError` pays
        /// for it.
        cause: Box<UnitError>,
    },
    /// `value` and `range` are formatted ([`crate::params::ParamSpec::violation_text`],
    /// [`crate::params::ParamSpec::range_text`]); `hint` is empty or `; did you mean 0.32mm?`.
    OutOfRange {
        /// Where the input came from.
        at: Location,
        /// The flag or key at fault.
        field: Field,
        /// The value, shown distinct from the bound it violates.
        value: String,
        /// The allowed range, in one unit.
        range: String,
        /// A unit hint, empty or `; did you mean 0.32mm?`.
        hint: String,
    },
    /// A name no parameter (or option) has, read within `within` (a table of a file, an
    /// option; [`Field::None`] at the top level); `closest` is the nearest name, if any is near.
    UnknownParameter {
        /// Where the input came from.
        at: Location,
        /// The table or flag the name was given in.
        within: Field,
        /// The unknown name.
        name: String,
        /// The closest known name, if one is close.
        closest: Option<String>,
    },
    /// A choice that is not one of the allowed names.
    BadChoice {
        /// Where the input came from.
        at: Location,
        /// The flag or key at fault.
        field: Field,
        /// The choice as given.
        value: String,
        /// The allowed choices, listed.
        allowed: String,
    },
    /// A value that cannot be read (wrong type or syntax).
    BadValue {
        /// Where the input came from.
        at: Location,
        /// The flag or key at fault.
        field: Field,
        /// What is wrong with the value.
        message: String,
    },
    /// Settings that disagree with each other.
    Inconsistent {
        /// Where the input came from.
        at: Location,
        /// The flags or keys that contradict each other.
        fields: Vec<Field>,
        /// What is inconsistent.
        message: String,
    },
    /// A setting that is read only together with another one: `field` needs `needs` (given as
    /// `example`, e.g. `N` for a count).
    Needs {
        /// The flag or key given.
        field: Field,
        /// The flag or key it needs.
        needs: Field,
        /// An example of the input that works.
        example: String,
        /// Why it is needed.
        why: String,
    },
    /// Two settings that exclude each other.
    Conflict {
        /// The first of the two settings.
        first: Field,
        /// The setting that conflicts with it.
        second: Field,
        /// Why they cannot go together.
        why: String,
    },
    /// A syntax error of a file.
    Toml {
        /// Where the input came from.
        at: Location,
        /// The TOML parser's message.
        message: String,
    },
}

impl InputError {
    /// A bad value given through the door (no file location).
    pub fn bad(field: Field, message: impl Into<String>) -> Self {
        Self::BadValue {
            at: Location::Given,
            field,
            message: message.into(),
        }
    }

    /// A value whose unit could not be read.
    pub fn unit(field: Field, cause: UnitError) -> Self {
        Self::Unit {
            at: Location::Given,
            field,
            cause: Box::new(cause),
        }
    }

    /// A value outside its range (`value` and `range` formatted).
    pub fn out_of_range(field: Field, value: impl Into<String>, range: impl Into<String>) -> Self {
        Self::OutOfRange {
            at: Location::Given,
            field,
            value: value.into(),
            range: range.into(),
            hint: String::new(),
        }
    }

    /// A name that is not one of `allowed` (the names, in words).
    pub fn bad_choice(field: Field, value: &str, allowed: &str) -> Self {
        Self::BadChoice {
            at: Location::Given,
            field,
            value: value.into(),
            allowed: allowed.into(),
        }
    }

    /// The setting the error is about.
    pub fn field(&self) -> Field {
        match self {
            Self::Unit { field, .. }
            | Self::OutOfRange { field, .. }
            | Self::BadChoice { field, .. }
            | Self::BadValue { field, .. }
            | Self::Needs { field, .. } => field.clone(),
            Self::UnknownParameter { name, .. } => Field::Param(name.clone()),
            Self::Inconsistent { fields, .. } => Field::Several(fields.clone()),
            Self::Conflict { first, .. } => first.clone(),
            Self::Toml { .. } => Field::None,
        }
    }

    /// Where the value was given.
    pub(crate) fn location(&self) -> Location {
        match self {
            Self::Unit { at, .. }
            | Self::OutOfRange { at, .. }
            | Self::UnknownParameter { at, .. }
            | Self::BadChoice { at, .. }
            | Self::BadValue { at, .. }
            | Self::Inconsistent { at, .. }
            | Self::Toml { at, .. } => at.clone(),
            Self::Needs { .. } | Self::Conflict { .. } => Location::Given,
        }
    }

    /// The place of an error that carries one (all but `Needs` and `Conflict`, which are about
    /// how options were given together), to change.
    fn at_mut(&mut self) -> Option<&mut Location> {
        match self {
            Self::Unit { at, .. }
            | Self::OutOfRange { at, .. }
            | Self::UnknownParameter { at, .. }
            | Self::BadChoice { at, .. }
            | Self::BadValue { at, .. }
            | Self::Inconsistent { at, .. }
            | Self::Toml { at, .. } => Some(at),
            Self::Needs { .. } | Self::Conflict { .. } => None,
        }
    }

    /// The field as the error names it: spelled by the door when it was given through the door,
    /// as the file writes it when it came from a file.
    pub fn spelled_field(&self, spelling: &dyn Spelling) -> String {
        self.spell(&self.field(), spelling)
    }

    fn spell(&self, field: &Field, spelling: &dyn Spelling) -> String {
        match self.location() {
            Location::Given => field.spell(spelling),
            Location::File { .. } => field.spell(&Plain),
        }
    }

    /// The same error about `field` instead (the option the door read a parameter for, e.g. an
    /// envelope's `mass`); errors about several fields, unknown names and whole files keep
    /// theirs.
    pub fn for_field(mut self, field: Field) -> Self {
        match &mut self {
            Self::Unit { field: f, .. }
            | Self::OutOfRange { field: f, .. }
            | Self::BadChoice { field: f, .. }
            | Self::BadValue { field: f, .. } => *f = field,
            _ => {}
        }
        self
    }

    /// The same error located in file `origin` (at `line` when known), for an error of a
    /// value read from that file.
    pub fn in_file(mut self, origin: &str, line: Option<usize>) -> Self {
        if let Some(at) = self.at_mut() {
            *at = Location::File {
                origin: origin.into(),
                line,
            };
        }
        self
    }

    /// The error located at `at` when that is a file (unchanged when given through the door).
    pub fn in_file_if(self, at: &Location) -> Self {
        match at {
            Location::Given => self,
            Location::File { origin, line } => self.in_file(origin, *line),
        }
    }

    /// The message, with the settings spelled by `spelling` (the door's).
    pub fn describe(&self, spelling: &dyn Spelling) -> String {
        let at = self.location().prefix();
        let f = |field: &Field| shorten(&self.spell(field, spelling)).to_string();
        match self {
            Self::Unit { field, cause, .. } => format!("{at}{}: {cause}", f(field)),
            Self::OutOfRange {
                field,
                value,
                range,
                hint,
                ..
            } => format!(
                "{at}{}: {value} is out of range, allowed {range}{hint}",
                f(field)
            ),
            Self::UnknownParameter {
                within,
                name,
                closest,
                ..
            } => {
                let hint = match closest {
                    Some(c) => format!(" (did you mean '{c}'?)"),
                    None => format!(" (see {} for the list)", spelling.spell(Setting::ParamList)),
                };
                // A file's table is a heading (`[sweep] unknown ...`), an option a field.
                let within = match within {
                    Field::None => String::new(),
                    Field::Key(k) => format!("{k} "),
                    other => format!("{}: ", f(other)),
                };
                format!("{at}{within}unknown parameter '{}'{hint}", shorten(name))
            }
            Self::BadChoice {
                field,
                value,
                allowed,
                ..
            } => format!("{at}{}: {} is not one of {allowed}", f(field), quote(value)),
            Self::BadValue { field, message, .. } => {
                let message = fill(message, spelling);
                match field {
                    Field::None => format!("{at}{message}"),
                    _ => format!("{at}{}: {message}", f(field)),
                }
            }
            Self::Inconsistent {
                fields, message, ..
            } => {
                // A relation between parameters names them as parameters: some of them were not
                // given at all (their defaults are part of the relation).
                let names: Vec<String> = fields.iter().map(|x| x.spell(&Plain)).collect();
                format!("{at}{}: {message}", names.join(", "))
            }
            Self::Needs {
                field,
                needs,
                example,
                why,
            } => {
                let needs = needs.spell(spelling);
                let example = if example.is_empty() {
                    needs
                } else {
                    format!("{needs} {example}")
                };
                format!("{} needs {example}: {}", f(field), fill(why, spelling))
            }
            Self::Conflict { first, second, why } => {
                format!("{} and {} {}", f(first), f(second), fill(why, spelling))
            }
            Self::Toml { message, .. } => format!("{at}{message}"),
        }
    }
}

/// A message with the settings it names spelled: `⟨free⟩` is the setting `free` as `spelling`
/// writes it (`--free`, `free`), `⟨physics=realistic⟩` the setting with a value. The library's
/// messages that tell the user what to give write settings this way, never as a flag.
pub fn fill(message: &str, spelling: &dyn Spelling) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find('⟨') {
        out.push_str(&rest[..i]);
        let after = &rest[i + '⟨'.len_utf8()..];
        match after.find('⟩') {
            Some(j) => {
                let inner = &after[..j];
                out.push_str(&match inner.split_once('=') {
                    Some((n, v)) => spelling.spell(Setting::Value(n, v)),
                    None => spelling.spell(Setting::Name(inner)),
                });
                rest = &after[j + '⟩'.len_utf8()..];
            }
            None => {
                out.push_str(&rest[i..]);
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}
