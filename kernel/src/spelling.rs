//! How messages name the settings they point to.
//!
//! A message that tells the user what to change ("drop it from the inputs", "design against that
//! with realistic physics", "give bounds for it") names a setting, and how a setting is written
//! depends on the front end: a problem-file key or a field of a settings struct for a program
//! that embeds the library (`physics = realistic`), a flag on the command line
//! (`--physics realistic`). So the library never writes a flag: its messages refer to settings by
//! their library names ([`Setting`]) and are worded through a [`Spelling`] ([`Describe`]); their
//! `Display` uses [`Plain`], and the binary supplies its own spelling with the flags.

/// The names of a C-like enum, from one list: `NAMES` (every name, in declaration order),
/// `name()` and `from_name()` (which also takes the aliases after `|`; with `fold = f`, the
/// text is first mapped by `str::f`, e.g. `to_ascii_lowercase`). The command line's choices
/// come from `NAMES` too, so a name is written once. `name()` is an exhaustive match: a new
/// variant without a name does not compile.
#[macro_export]
#[doc(hidden)]
macro_rules! names {
    ($ty:ident $(, fold = $fold:ident)?; $($var:ident => $name:literal $(| $alias:literal)*),+ $(,)?) => {
        impl $ty {
            /// Every name, in declaration order, as written in problem files and on the command
            /// line.
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];

            /// The name of `self`.
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$var => $name,)+
                }
            }

            /// The value named `s` (a name of [`Self::NAMES`] or an alias).
            pub fn from_name(s: &str) -> Option<Self> {
                $(let folded = s.$fold(); let s = folded.as_str();)?
                match s {
                    $($name $(| $alias)* => Some(Self::$var),)+
                    _ => None,
                }
            }
        }
    };
}
// Exported at the crate root (a `macro_rules!` crosses crates only so), used from here as
// `spelling::names` by this crate and by `advisor`.
pub use crate::names;

/// A setting a message refers to, by the library's name for it: a problem parameter or choice
/// (`mass`, `physics`) or an option of a library call (optimize's `pmax`, fit's `inputs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting<'a> {
    /// The setting itself: `pmax`, `inputs`, `bounds`.
    Name(&'a str),
    /// The setting with a value: `family` = `poly`, `physics` = `realistic`.
    Value(&'a str, &'a str),
    /// The means of giving any problem parameter a value.
    AnyParameter,
    /// Where the list of every parameter is.
    ParamList,
}

/// A setting a message or an input error is about, by the library's name for it (the door
/// spells it: [`Spelling::field`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Field {
    /// No one setting (a syntax error, a whole file).
    None,
    /// A problem parameter or choice: `mass`, `physics`, `bulk_modulus`.
    Param(String),
    /// An option of a request that is not a problem parameter: `pmax`, `speed`, `free`,
    /// `samples`, `tolerance`.
    Option(String),
    /// One item of an option: (`bounds`, `opening`), (`uncertain`, `bulk_modulus`), (`pulse`,
    /// `T_ON`).
    Item(String, String),
    /// A key of a file as the file writes it: `[optimize] opening`, `rules[0].target_m`.
    Key(String),
    /// Several settings that disagree with each other.
    Several(Vec<Field>),
}

impl Field {
    /// A problem parameter or choice.
    pub fn param(name: &str) -> Self {
        Self::Param(name.into())
    }

    /// A request option.
    pub fn option(name: &str) -> Self {
        Self::Option(name.into())
    }

    /// One item of an option.
    pub fn item(option: &str, item: &str) -> Self {
        Self::Item(option.into(), item.into())
    }

    /// A key of a file.
    pub fn key(key: impl Into<String>) -> Self {
        Self::Key(key.into())
    }

    /// The library's name of the setting (the option of an item), `None` for a file key or no
    /// setting.
    pub fn name(&self) -> Option<&str> {
        match self {
            Self::Param(n) | Self::Option(n) | Self::Item(n, _) => Some(n),
            Self::Key(_) | Self::None | Self::Several(_) => None,
        }
    }

    /// The field as `spelling` writes it.
    pub fn spell(&self, spelling: &dyn Spelling) -> String {
        spelling.field(self)
    }
}

/// How a front end writes settings.
pub trait Spelling {
    /// How this front end writes `setting` (a flag, a keyword, a key).
    fn spell(&self, setting: Setting<'_>) -> String;

    /// How the front end names a field of an input error: a parameter or option as
    /// [`Setting::Name`], an item after its option (`--bounds opening`), a file key as written.
    fn field(&self, field: &Field) -> String {
        match field {
            Field::None => String::new(),
            Field::Param(n) | Field::Option(n) => self.spell(Setting::Name(n)),
            Field::Item(o, i) => format!("{} {i}", self.spell(Setting::Name(o))),
            Field::Key(k) => k.clone(),
            Field::Several(v) => v
                .iter()
                .map(|f| self.field(f))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

/// The library's own spelling: problem-file keys and option names (`pmax`, `family = poly`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Plain;

impl Spelling for Plain {
    fn spell(&self, setting: Setting<'_>) -> String {
        match setting {
            Setting::Name(name) => name.to_string(),
            Setting::Value(name, value) => format!("{name} = {value}"),
            Setting::AnyParameter => "a problem-file key (or Problem::set_text)".to_string(),
            Setting::ParamList => "advisor::params::PARAMS".to_string(),
        }
    }
}

/// A message worded for a front end. `Display` of the library's messages is
/// `describe(&Plain)`.
pub trait Describe {
    /// The message with its settings written by `spelling`.
    fn describe(&self, spelling: &dyn Spelling) -> String;
}

impl<T: Describe + ?Sized> Describe for &T {
    fn describe(&self, spelling: &dyn Spelling) -> String {
        (**self).describe(spelling)
    }
}

/// Messages as sentences in `spelling`.
pub fn sentences<T: Describe>(items: &[T], spelling: &dyn Spelling) -> Vec<String> {
    items.iter().map(|w| w.describe(spelling)).collect()
}

/// The typed form of messages beside their sentences, as JSON outputs carry it next to
/// `warnings`: `[{"kind": ..., <its numbers>, "message": ...}]` (the item serialised with its
/// tag, and its sentence in `spelling`).
pub fn diagnostics<T: Describe + serde::Serialize>(
    items: &[T],
    spelling: &dyn Spelling,
) -> serde_json::Value {
    let typed = items.iter().map(|w| {
        let mut v = serde_json::to_value(w).unwrap_or(serde_json::Value::Null);
        if let serde_json::Value::Object(fields) = &mut v {
            fields.insert("message".into(), w.describe(spelling).into());
        }
        v
    });
    serde_json::Value::Array(typed.collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A front end that spells settings as flags, as the binary does.
    struct Flags;
    impl Spelling for Flags {
        fn spell(&self, setting: Setting<'_>) -> String {
            match setting {
                Setting::Name(n) => format!("--{n}"),
                Setting::Value(n, v) => format!("--{n} {v}"),
                Setting::AnyParameter => "--set".into(),
                Setting::ParamList => "`advisor params`".into(),
            }
        }
    }

    #[test]
    fn a_message_reads_in_either_spelling() {
        struct Hint;
        impl Describe for Hint {
            fn describe(&self, s: &dyn Spelling) -> String {
                format!(
                    "use {} or {}",
                    s.spell(Setting::Value("family", "poly")),
                    s.spell(Setting::Name("filter"))
                )
            }
        }
        assert_eq!(Hint.describe(&Plain), "use family = poly or filter");
        assert_eq!(Hint.describe(&Flags), "use --family poly or --filter");
    }
}
