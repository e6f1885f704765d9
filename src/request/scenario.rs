//! The scenario every request starts from: a problem (the embedded default or a problem file's
//! text) with the parameters the door was given, applied by the rules every door shares:
//!
//! * the physics preset first, so that the other parameters refine it;
//! * then every parameter in the order given (a later value of the same name wins): a number is
//!   SI, a string a quantity with its unit, a choice's name, or `none` (`null` too) for an
//!   optional parameter left absent;
//! * `pulse`: the command's two edges `T_ON,T_OFF` (a text or a list of two);
//! * the falling edge has one trigger, a time (`pulse`, `pulse_off`) or a position
//!   (`switch_off_position`): both is an error;
//! * a name that is neither a parameter nor an option of the request is an error naming the
//!   closest one.

use super::input::{kind, quantities, quantity, Input, Value};
use crate::params::{closest, spec};
use crate::problem::{Field, InputError, Location, Problem, CHOICE_KEYS, PAPER_TOML};
use crate::units::Dim;

/// The problem's choices by name (`physics`, `direction`, ...), set like its parameters.
pub const CHOICES: [&str; 5] = CHOICE_KEYS;

/// Where a request's problem comes from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Source {
    /// The paper's problem (`problems/paper.toml`, embedded).
    #[default]
    Default,
    /// The text of a problem file; `origin` names it in messages (its path).
    Toml {
        /// The file's text.
        text: String,
        /// The file's name, for messages.
        origin: String,
    },
}

impl Source {
    /// The problem of the source alone.
    pub fn problem(&self) -> Result<Problem, InputError> {
        match self {
            Self::Default => Problem::from_toml(PAPER_TOML, "paper.toml"),
            Self::Toml { text, origin } => Problem::from_toml(text, origin),
        }
    }

    /// The name of the source in messages: the file's origin, or `paper.toml`.
    pub(crate) fn origin(&self) -> &str {
        match self {
            Self::Default => "paper.toml",
            Self::Toml { origin, .. } => origin,
        }
    }
}

/// Whether `name` is a problem parameter or choice.
pub(crate) fn is_parameter(name: &str) -> bool {
    spec(name).is_some() || CHOICE_KEYS.contains(&name)
}

/// Set parameter `name` of `p` from a value given through the door.
pub(crate) fn set_parameter(p: &mut Problem, name: &str, v: &Value) -> Result<(), InputError> {
    let field = Field::param(name);
    match v {
        Value::Null => p.set_text(name, "none"),
        Value::String(s) => p.set_text(name, s),
        Value::Number(_) if spec(name).is_some() => {
            let s = spec(name).expect("checked");
            let x = quantity(v, field.clone(), s.dim)?;
            p.set_value(name, Some(x))
        }
        other => Err(InputError::bad(
            field,
            match spec(name) {
                Some(_) => format!(
                    "expected one value, a number (SI) or a quantity string, got {}",
                    kind(other)
                ),
                None => format!("expected a name (a string), got {}", kind(other)),
            },
        )),
    }
}

/// The problem of `source` with the parameters of `input` (everything left in it once the
/// request took its own options, whose names `options` are, for the unknown-name hint).
pub fn problem(
    source: &Source,
    input: Input,
    options: &[&'static str],
) -> Result<Problem, InputError> {
    apply(source.problem()?, input, options)
}

/// [`problem`] on a problem already read.
pub(crate) fn apply(
    mut p: Problem,
    mut input: Input,
    options: &[&'static str],
) -> Result<Problem, InputError> {
    let file_position = p.params.switch_off_position.is_some();
    let pulse = input.take("pulse");
    let entries = input.into_entries();
    for (name, v) in entries.iter().filter(|(k, _)| k == "physics") {
        set_parameter(&mut p, name, v)?;
    }
    let mut time_given = pulse.is_some();
    let time_field = if pulse.is_some() {
        Field::option("pulse")
    } else {
        Field::param("pulse_off")
    };
    let mut position_given = false;
    for (name, v) in entries.iter().filter(|(k, _)| k != "physics") {
        if !is_parameter(name) {
            let mut known: Vec<&'static str> = CHOICE_KEYS.to_vec();
            known.extend_from_slice(options);
            return Err(InputError::UnknownParameter {
                at: Location::Given,
                within: Field::None,
                name: name.clone(),
                closest: closest(name, &known).map(str::to_string),
            });
        }
        let given = !v.is_null()
            && !v
                .as_str()
                .is_some_and(|s| s.trim().eq_ignore_ascii_case("none"));
        match name.as_str() {
            "pulse_off" => time_given |= given,
            "switch_off_position" => position_given |= given,
            _ => {}
        }
        set_parameter(&mut p, name, v)?;
    }
    if let Some(v) = pulse {
        let edges = quantities(&v, Field::option("pulse"), Dim::Time)?;
        let [on, off] = edges[..] else {
            return Err(InputError::bad(
                Field::option("pulse"),
                format!(
                    "{} edges: expected two, T_ON,T_OFF, e.g. 10ms,210ms",
                    edges.len()
                ),
            ));
        };
        for (name, edge, x) in [("pulse_on", "T_ON", on), ("pulse_off", "T_OFF", off)] {
            p.set_value(name, Some(x))
                .map_err(|e| e.for_field(Field::item("pulse", edge)))?;
        }
    }
    if time_given && (position_given || file_position) {
        return Err(InputError::Conflict {
            first: time_field,
            second: if position_given {
                Field::param("switch_off_position")
            } else {
                Field::key("the problem file's switch_off_position")
            },
            why: "both set the falling edge of the command: give a time or a position, not both"
                .into(),
        });
    }
    p.validate()?;
    Ok(p)
}

/// The remarks a user should see about the values of a request over the envelope's masses
/// (`masses_kg`; empty: the problem's own mass): the problem's notes (its own mass's only when it
/// is the envelope), then one per envelope mass far outside the paper's range, each value once.
pub fn envelope_notes(problem: &Problem, masses_kg: &[f64]) -> Vec<crate::params::ParamNote> {
    let mut notes: Vec<_> = problem
        .notes()
        .iter()
        .filter(|n| masses_kg.is_empty() || n.name() != "mass")
        .cloned()
        .collect();
    if let Some(s) = spec("mass") {
        for &m in masses_kg {
            if let Some(n) = s.note(m, None) {
                if !notes.contains(&n) {
                    notes.push(n);
                }
            }
        }
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn physics_first_then_the_rest_in_order() {
        let mut i = Input::new();
        i.push("cavitation", "none")
            .push("physics", "realistic")
            .push("mass", 20)
            .push("mass", "30kg");
        let p = problem(&Source::Default, i, &[]).unwrap();
        assert_eq!(p.params.mass, 30.0);
        assert_eq!(p.physics, crate::problem::Physics::Realistic);
        assert_eq!(p.cavitation, crate::problem::CavitationModel::None);
        let mut i = Input::new();
        i.push("throttle_a", Value::Null).push("opening", 0.3e-3);
        let p = problem(&Source::Default, i, &[]).unwrap();
        assert_eq!(p.params.throttle_a, None);
    }

    #[test]
    fn unknown_names_and_two_triggers_are_refused() {
        let mut i = Input::new();
        i.push("pmx", "20MPa");
        let e = problem(&Source::Default, i, &["pmax"]).unwrap_err();
        assert!(e.to_string().contains("did you mean 'pmax'"), "{e}");
        let mut i = Input::new();
        i.push("pulse", "10ms,210ms")
            .push("switch_off_position", "0.6m");
        let e = problem(&Source::Default, i, &[]).unwrap_err().to_string();
        assert!(
            e.starts_with("pulse and switch_off_position both set"),
            "{e}"
        );
        let mut i = Input::new();
        i.push("pulse", json!(["10ms", "5s", "6s"]));
        assert!(problem(&Source::Default, i, &[]).is_err());
        let mut i = Input::new();
        i.push("pulse", "-1ms,210ms");
        let e = problem(&Source::Default, i, &[]).unwrap_err().to_string();
        assert!(e.starts_with("pulse T_ON:"), "{e}");
    }
}
