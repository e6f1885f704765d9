//! Setting a problem's parameters by name: from text (a flag, `--set NAME=VALUE`, a TOML value),
//! from a plain TOML number or an SI value, and lists of values (a sweep axis, a `[sweep]` entry),
//! each value checked against the parameter's range.

use super::{
    choice_names, out_of_range, unknown, Field, InputError, Location, Problem, CHOICE_KEYS,
};
use super::{CavitationModel, Direction, Physics, ResponseModel};

use crate::params::{spec, ParamSpec};
use crate::solver::Method;
use crate::units::{bare_number, check_bare_si, parse_list, parse_quantity, shorten, UnitError};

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
fn unit_error(s: &ParamSpec, cause: UnitError, at: &Location, field: &Field) -> InputError {
    let cause = match cause {
        UnitError::BarePressure { text, dim, .. } => {
            let hint = bare_number(&text).and_then(|(x, typed)| s.unit_hint(x, typed));
            UnitError::BarePressure { text, dim, hint }
        }
        other => other,
    };
    InputError::Unit {
        at: at.clone(),
        field: field.clone(),
        cause: Box::new(cause),
    }
}

impl Problem {
    fn spec_at(&self, name: &str, at: &Location) -> Result<&'static ParamSpec, InputError> {
        spec(name).ok_or_else(|| unknown(name, at, Field::None))
    }

    /// Set a parameter from text: a quantity with unit, `none` for an optional one, or a choice.
    pub fn set_text(&mut self, name: &str, text: &str) -> Result<(), InputError> {
        self.set_text_at(name, text, &Location::Given, &Field::param(name))
    }

    /// [`Problem::set_text`] with the place (a line of a file) and the field messages name.
    pub(crate) fn set_text_at(
        &mut self,
        name: &str,
        text: &str,
        at: &Location,
        field: &Field,
    ) -> Result<(), InputError> {
        let text = text.trim();
        if let Some(names) = choice_names(name) {
            let bad = || InputError::BadChoice {
                at: at.clone(),
                field: field.clone(),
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
    pub(super) fn set_number_at(
        &mut self,
        name: &str,
        x: f64,
        typed: &str,
        at: &Location,
    ) -> Result<(), InputError> {
        let s = self.spec_at(name, at)?;
        let field = Field::param(name);
        let x = check_bare_si(x, s.dim, typed).map_err(|cause| unit_error(s, cause, at, &field))?;
        self.set_checked(s, Some(x), at, &field, Some((x, typed)))
    }

    /// Set a parameter to an SI value (checked against its range).
    pub fn set_value(&mut self, name: &str, value: Option<f64>) -> Result<(), InputError> {
        let s = self.spec_at(name, &Location::Given)?;
        self.set_checked(s, value, &Location::Given, &Field::param(name), None)
    }

    /// Set `s` after the range check. `bare` is the number as typed when the value came
    /// without a unit: an out-of-range error then carries a unit hint, and so does the note of
    /// an implausible value.
    fn set_checked(
        &mut self,
        s: &'static ParamSpec,
        value: Option<f64>,
        at: &Location,
        field: &Field,
        bare: Option<(f64, &str)>,
    ) -> Result<(), InputError> {
        if let Some(v) = value {
            if !s.bounds.contains(v) {
                let hint = bare.and_then(|(x, typed)| s.unit_hint(x, typed));
                return Err(out_of_range(s, v, at, field.clone(), hint));
            }
        } else if !s.optional {
            return Err(InputError::BadValue {
                at: at.clone(),
                field: field.clone(),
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

    /// Read a list for parameter or choice `name` (a sweep axis, a `[sweep]` entry):
    /// `0.12,0.22,0.32mm`, `0ms..50ms:11`, `ramp,first-order`; an optional parameter also takes
    /// `none` elements (`none,5,10mm2`, where a unit on the last element applies back to the
    /// nearest `none`). Every value is checked against the parameter's range. `field` names the
    /// list in messages (the parameter, `sweep.mass`), `at` its place (a line of a file).
    pub fn parse_values(
        name: &str,
        text: &str,
        field: &Field,
        at: &Location,
    ) -> Result<Values, InputError> {
        let mut probe = Problem::default();
        if CHOICE_KEYS.contains(&name) {
            let items: Vec<String> = text.split(',').map(|s| s.trim().to_string()).collect();
            for it in &items {
                probe.set_text_at(name, it, at, field)?;
            }
            return Ok(Values::Choices(items));
        }
        let s = spec(name).ok_or_else(|| unknown(name, at, Field::None))?;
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
                        at: at.clone(),
                        field: field.clone(),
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
                return Err(out_of_range(s, x, at, field.clone(), list_hint()));
            }
            probe.set_checked(s, v, at, field, None)?;
        }
        Ok(Values::Numbers(values))
    }
}
