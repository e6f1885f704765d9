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

use crate::params::{closest, spec, ParamSpec, Params, PARAMS, VAPOUR_PRESSURE_PA};
use crate::solver::Method;
use crate::units::{check_bare_si, format_quantity, parse_quantity, UnitError};
use std::collections::BTreeMap;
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
    #[error("{at}{field} = {value} is out of range: allowed {range}")]
    OutOfRange {
        at: String,
        field: String,
        value: String,
        range: String,
    },
    #[error("{at}unknown parameter '{name}'{hint}")]
    UnknownParameter {
        at: String,
        name: String,
        hint: String,
    },
    #[error("{at}{field}: '{value}' is not one of {allowed}")]
    BadChoice {
        at: String,
        field: String,
        value: String,
        allowed: String,
    },
    #[error("{at}{field}: {message}")]
    BadValue {
        at: String,
        field: String,
        message: String,
    },
    #[error("{fields}: {message}")]
    Inconsistent { fields: String, message: String },
    #[error("problem file{at}: {message}")]
    Toml { at: String, message: String },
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

impl Direction {
    pub const NAMES: [&'static str; 2] = ["extend", "retract"];
    pub fn name(self) -> &'static str {
        match self {
            Self::Extend => "extend",
            Self::Retract => "retract",
        }
    }
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "extend" => Some(Self::Extend),
            "retract" => Some(Self::Retract),
            _ => None,
        }
    }
}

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

impl ResponseModel {
    /// All names, as written in problem files and on the command line.
    pub const NAMES: [&'static str; 3] = ["ramp", "first-order", "instant"];

    pub fn name(self) -> &'static str {
        match self {
            Self::Ramp => "ramp",
            Self::FirstOrder => "first-order",
            Self::Instant => "instant",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "ramp" => Some(Self::Ramp),
            "first-order" | "first_order" => Some(Self::FirstOrder),
            "instant" => Some(Self::Instant),
            _ => None,
        }
    }
}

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

impl CavitationModel {
    pub const NAMES: [&'static str; 3] = ["none", "clamp", "vapour"];
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "none" => Some(Self::None),
            "clamp" => Some(Self::Clamp),
            "vapour" | "vapor" => Some(Self::Vapour),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Clamp => "clamp",
            Self::Vapour => "vapour",
        }
    }
}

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

impl Physics {
    pub const NAMES: [&'static str; 2] = ["paper", "realistic"];
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "paper" => Some(Self::Paper),
            "realistic" => Some(Self::Realistic),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Realistic => "realistic",
        }
    }
}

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

/// Text form of a TOML scalar for the sweep/optimize tables.
fn scalar_text(v: &toml::Value) -> Option<String> {
    match v {
        toml::Value::String(s) => Some(s.clone()),
        toml::Value::Integer(i) => Some(i.to_string()),
        toml::Value::Float(f) => Some(f.to_string()),
        toml::Value::Boolean(b) => Some(b.to_string()),
        toml::Value::Array(items) => {
            let parts: Option<Vec<String>> = items.iter().map(scalar_text).collect();
            parts.map(|p| p.join(","))
        }
        _ => None,
    }
}

impl Problem {
    /// Read a problem file on top of the default problem. `origin` names the file in messages.
    pub fn from_toml(src: &str, origin: &str) -> Result<Self, InputError> {
        let table: BTreeMap<String, toml::Spanned<toml::Value>> =
            toml::from_str(src).map_err(|e| InputError::Toml {
                at: match e.span() {
                    Some(sp) => format!(" {origin} line {}", line_of(src, sp.start)),
                    None => format!(" {origin}"),
                },
                message: e.message().to_string(),
            })?;
        let mut p = Problem::default();
        // A preset first, so that the file's own keys refine it whatever their order.
        let physics_first = table.iter().filter(|(k, _)| k.as_str() == "physics");
        let rest = table.iter().filter(|(k, _)| k.as_str() != "physics");
        for (key, value) in physics_first.chain(rest) {
            let at = format!("{origin} line {}: ", line_of(src, value.span().start));
            let v = value.get_ref();
            if TABLE_KEYS.contains(&key.as_str()) {
                let toml::Value::Table(t) = v else {
                    return Err(InputError::BadValue {
                        at,
                        field: key.clone(),
                        message: "must be a table ([sweep])".into(),
                    });
                };
                let mut entries = Vec::new();
                for (k, item) in t {
                    let text = scalar_text(item).ok_or_else(|| InputError::BadValue {
                        at: at.clone(),
                        field: format!("{key}.{k}"),
                        message: "must be a number, a string or an array of them".into(),
                    })?;
                    entries.push((k.clone(), text));
                }
                if key == "sweep" {
                    p.sweep = entries;
                } else {
                    p.optimize = entries;
                }
                continue;
            }
            match v {
                toml::Value::String(s) => p.set_text_at(key, s, &at)?,
                toml::Value::Integer(_) | toml::Value::Float(_) => {
                    let x = match v {
                        toml::Value::Integer(i) => *i as f64,
                        toml::Value::Float(f) => *f,
                        _ => unreachable!(),
                    };
                    let s = p.spec_at(key, &at)?;
                    let x = check_bare_si(x, s.dim, &x.to_string()).map_err(|cause| {
                        InputError::Unit {
                            at: at.clone(),
                            field: key.clone(),
                            cause: Box::new(cause),
                        }
                    })?;
                    p.set_value_at(s, Some(x), &at)?;
                }
                _ => {
                    // Tables or booleans under a parameter key.
                    p.spec_or_choice_at(key, &at)?;
                    return Err(InputError::BadValue {
                        at,
                        field: key.clone(),
                        message: "must be a number (SI) or a quantity string such as \"6.3 MPa\""
                            .into(),
                    });
                }
            }
        }
        // Two triggers for one falling edge: the file must say which it means.
        let given = |k: &str| {
            table
                .get(k)
                .is_some_and(|v| !matches!(v.get_ref(), toml::Value::String(s) if s.trim().eq_ignore_ascii_case("none")))
        };
        if given("pulse_off") && given("switch_off_position") {
            return Err(InputError::Inconsistent {
                fields: format!("{origin}: pulse_off, switch_off_position"),
                message: "give either the time of the falling edge (pulse_off) or the position that triggers it (switch_off_position), not both".into(),
            });
        }
        p.validate()?;
        Ok(p)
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

    fn spec_or_choice_at(&self, name: &str, at: &str) -> Result<(), InputError> {
        if CHOICE_KEYS.contains(&name) {
            Ok(())
        } else {
            self.spec_at(name, at).map(|_| ())
        }
    }

    /// Set a parameter from text: a quantity with unit, `none` for an optional one, or a choice.
    pub fn set_text(&mut self, name: &str, text: &str) -> Result<(), InputError> {
        self.set_text_at(name, text, "")
    }

    fn set_text_at(&mut self, name: &str, text: &str, at: &str) -> Result<(), InputError> {
        let text = text.trim();
        match name {
            "response_model" => {
                self.response_model =
                    ResponseModel::from_name(text).ok_or_else(|| InputError::BadChoice {
                        at: at.into(),
                        field: name.into(),
                        value: text.into(),
                        allowed: ResponseModel::NAMES.join(" | "),
                    })?;
                return Ok(());
            }
            "cavitation" => {
                self.cavitation =
                    CavitationModel::from_name(text).ok_or_else(|| InputError::BadChoice {
                        at: at.into(),
                        field: name.into(),
                        value: text.into(),
                        allowed: CavitationModel::NAMES.join(" | "),
                    })?;
                return Ok(());
            }
            "physics" => {
                let preset = Physics::from_name(text).ok_or_else(|| InputError::BadChoice {
                    at: at.into(),
                    field: name.into(),
                    value: text.into(),
                    allowed: Physics::NAMES.join(" | "),
                })?;
                self.apply_physics(preset);
                return Ok(());
            }
            "method" => {
                self.method = Method::from_name(text).ok_or_else(|| InputError::BadChoice {
                    at: at.into(),
                    field: name.into(),
                    value: text.into(),
                    allowed: Method::NAMES.join(" | "),
                })?;
                return Ok(());
            }
            "direction" => {
                self.direction =
                    Direction::from_name(text).ok_or_else(|| InputError::BadChoice {
                        at: at.into(),
                        field: name.into(),
                        value: text.into(),
                        allowed: Direction::NAMES.join(" | "),
                    })?;
                return Ok(());
            }
            _ => {}
        }
        let s = self.spec_at(name, at)?;
        if text.eq_ignore_ascii_case("none") {
            if !s.optional {
                return Err(InputError::BadValue {
                    at: at.into(),
                    field: name.into(),
                    message: "cannot be none: it needs a value".into(),
                });
            }
            return self.set_value_at(s, None, at);
        }
        let v = parse_quantity(text, s.dim).map_err(|cause| InputError::Unit {
            at: at.into(),
            field: name.into(),
            cause: Box::new(cause),
        })?;
        self.set_value_at(s, Some(v), at)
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
        self.set_value_at(s, value, "")
    }

    fn set_value_at(
        &mut self,
        s: &ParamSpec,
        value: Option<f64>,
        at: &str,
    ) -> Result<(), InputError> {
        if let Some(v) = value {
            if !s.bounds.contains(v) {
                return Err(InputError::OutOfRange {
                    at: at.into(),
                    field: s.name.into(),
                    value: format_quantity(v, s.dim),
                    range: s.bounds.describe(s.dim),
                });
            }
        } else if !s.optional {
            return Err(InputError::BadValue {
                at: at.into(),
                field: s.name.into(),
                message: "cannot be none: it needs a value".into(),
            });
        }
        s.set_unchecked(&mut self.params, value);
        Ok(())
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
                    return Err(InputError::OutOfRange {
                        at: String::new(),
                        field: s.name.into(),
                        value: format_quantity(v, s.dim),
                        range: s.bounds.describe(s.dim),
                    });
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
            assert_eq!(Problem::from_toml(&text, "round trip").unwrap(), p, "{text}");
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
