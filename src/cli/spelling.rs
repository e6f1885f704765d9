//! How the command line spells the settings the library's messages point to: the flag of a
//! scenario parameter or of a command's option (`--physics realistic`, `--pmax`, `--inputs`),
//! `--set NAME=VALUE` for any other parameter. The library words its messages through
//! [`Spelling`] and never writes a flag itself.

use advisor::params::spec;
use advisor::problem::CHOICE_KEYS;
use advisor::spelling::{Setting, Spelling};

/// Problem parameters and choices with a flag of their own (the scenario flags), and the flag.
pub const SCENARIO_FLAGS: [(&str, &str); 11] = [
    ("physics", "--physics"),
    ("permissible_pressure", "--p-perm"),
    ("mass", "--mass"),
    ("opening", "--opening"),
    ("response_time", "--response-time"),
    ("response_model", "--response-model"),
    ("throttle_a", "--throttle-a"),
    ("throttle_b", "--throttle-b"),
    ("direction", "--direction"),
    ("switch_off_position", "--switch-off-at"),
    ("settle_band", "--settle-band"),
];

/// Problem parameters with a flag of their own in some commands (besides the scenario's).
pub const PARAMETER_FLAGS: [(&str, &str); 1] = [("relief_pressure", "--relief-pressure")];

/// The flag of a scenario parameter, if it has one.
pub fn scenario_flag(name: &str) -> Option<&'static str> {
    SCENARIO_FLAGS
        .iter()
        .chain(&PARAMETER_FLAGS)
        .find(|(n, _)| *n == name)
        .map(|f| f.1)
}

/// The parameters this run gave by `--set NAME=VALUE`: a message about one of them names
/// `--set NAME`, as the user wrote it, whatever other flag the parameter has.
static GIVEN_BY_SET: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// Remember that `name` was given by `--set`.
pub fn given_by_set(name: &str) {
    if let Ok(mut names) = GIVEN_BY_SET.lock() {
        if !names.iter().any(|n| n == name) {
            names.push(name.to_string());
        }
    }
}

fn is_given_by_set(name: &str) -> bool {
    GIVEN_BY_SET
        .lock()
        .is_ok_and(|names| names.iter().any(|n| n == name))
}

/// Settings as flags.
#[derive(Debug, Clone, Copy)]
pub struct Flags;

/// The command line's spelling.
pub const FLAGS: Flags = Flags;

/// How one setting is given on the command line.
enum Given {
    /// By a flag of its own.
    Flag(String),
    /// By `--set NAME=VALUE` (a parameter without a flag of its own).
    Set,
}

fn given(name: &str) -> Given {
    if is_given_by_set(name) {
        return Given::Set;
    }
    match scenario_flag(name) {
        Some(f) => Given::Flag(f.into()),
        None if spec(name).is_some() || CHOICE_KEYS.contains(&name) => Given::Set,
        // An option of a command: `stroke_margin` is `--stroke-margin`.
        None => Given::Flag(format!("--{}", name.replace('_', "-"))),
    }
}

impl Spelling for Flags {
    fn spell(&self, setting: Setting<'_>) -> String {
        match setting {
            Setting::Name(name) => match given(name) {
                Given::Flag(f) => f,
                Given::Set => format!("--set {name}"),
            },
            Setting::Value(name, value) => match given(name) {
                Given::Flag(f) => format!("{f} {value}"),
                Given::Set => format!("--set {name}={value}"),
            },
            Setting::AnyParameter => "--set".into(),
            Setting::ParamList => "`advisor params`".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_become_flags() {
        let s = |x| FLAGS.spell(x);
        assert_eq!(s(Setting::Name("pmax")), "--pmax");
        assert_eq!(s(Setting::Name("stroke_margin")), "--stroke-margin");
        assert_eq!(s(Setting::Name("permissible_pressure")), "--p-perm");
        assert_eq!(
            s(Setting::Value("physics", "realistic")),
            "--physics realistic"
        );
        assert_eq!(s(Setting::Value("family", "poly")), "--family poly");
        assert_eq!(
            s(Setting::Value("bulk_modulus", "2GPa")),
            "--set bulk_modulus=2GPa"
        );
        assert_eq!(s(Setting::Name("cavitation")), "--set cavitation");
        assert_eq!(s(Setting::AnyParameter), "--set");
    }
}
