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
//!
//! Here: the problem, its choices and errors, its derived quantities and [`Problem::validate`];
//! module `file` reads and writes problem files ([`Problem::from_toml`], [`Problem::to_toml`]),
//! module `set` sets parameters by name and reads lists ([`Problem::set_text`],
//! [`Problem::parse_values`]).

use crate::params::{closest, spec, ParamNote, ParamSpec, Params, PARAMS, VAPOUR_PRESSURE_PA};
use crate::solver::Method;
use crate::spelling::names;
use crate::units::format_quantity;
use std::f64::consts::PI;

mod error;
mod file;
pub mod identity;
mod set;

pub use error::{fill, Field, InputError, Location};

pub use identity::{Canonical, Difference, ParamRole, ProblemIdentity};
pub use set::Values;

/// The embedded default problem file (identical to `problems/paper.toml`).
pub const PAPER_TOML: &str = include_str!("../../../problems/paper.toml");

/// The out-of-range error for parameter `s` at value `v` (SI), named `field`; `hint` is a unit
/// hint (`0.32mm`) for a bare number.
pub(crate) fn out_of_range(
    s: &ParamSpec,
    v: f64,
    at: &Location,
    field: Field,
    hint: Option<String>,
) -> InputError {
    InputError::OutOfRange {
        at: at.clone(),
        field,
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

/// A named set of physics options: `paper` reproduces the paper's figures,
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
pub(crate) const REALISTIC_STOP_STIFFNESS: f64 = 1e9;
/// End-stop damping of the realistic preset, N·s/m (about half of critical at 37 kg).
pub(crate) const REALISTIC_STOP_DAMPING: f64 = 1e5;
/// Air fraction of the realistic preset.
pub(crate) const REALISTIC_AIR_FRACTION: f64 = 0.005;

/// How long the nominal run goes on after the falling edge without an `end_time`, s (SPEC §2:
/// `t_off + 0.4 s`, extended while the rod still moves).
pub(crate) const RUN_AFTER_FALLING_EDGE_S: f64 = 0.4;

/// The run-up before a braking position (`switch_off_position`) when no start is given, as a
/// fraction of the stroke: a quarter, the paper's own travel at its 1.015 m/s headline (its
/// 200 ms pulse from mid-stroke brakes at 598 mm). So `switch_off_position = 600 mm` starts at
/// mid-stroke, as the paper does, and a braking position anywhere else is reached at the same
/// steady speed from the same run-up.
pub(crate) const RUN_UP_FRACTION: f64 = 0.25;
/// A run-up start keeps this fraction of the stroke from either end (twice the optimizer's
/// default stroke margin), shortening the run-up near an end.
pub(crate) const START_CLEARANCE_FRACTION: f64 = 0.04;
/// The shortest run-up a braking position may leave, as a fraction of the stroke: below it the
/// rod would not reach its steady speed.
pub(crate) const MIN_RUN_UP_FRACTION: f64 = 0.05;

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
    /// Every numeric parameter, SI.
    pub params: Params,
    /// The spool law: ramp or first-order.
    pub response_model: ResponseModel,
    /// Extend or retract.
    pub direction: Direction,
    /// The cavitation model: none, clamp or vapour.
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

/// A relation between parameters that must hold: `fields` (comma-separated names) and the
/// message when it does not.
fn relation(ok: bool, fields: &str, message: String) -> Result<(), InputError> {
    if ok {
        Ok(())
    } else {
        Err(InputError::Inconsistent {
            at: Location::Given,
            fields: fields.split(", ").map(Field::param).collect(),
            message,
        })
    }
}

impl Problem {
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

    /// Remarks about the values set (far outside the paper's range, …), for the user to see.
    /// They follow the values: a parameter set again loses its old note.
    pub fn notes(&self) -> &[ParamNote] {
        &self.notes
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

    /// The oil volume of line A, `π·d²/4·l`, m³ (0 without a line).
    pub fn line_volume_a(&self) -> f64 {
        line_volume(self.params.line_a_length, self.params.line_a_diameter)
    }

    /// The oil volume of line B, m³.
    pub(crate) fn line_volume_b(&self) -> f64 {
        line_volume(self.params.line_b_length, self.params.line_b_diameter)
    }

    /// The wall compliance of line A, `V_l·(1/E_l − 1/E)` (0 for a rigid pipe), m³/Pa.
    pub(crate) fn wall_compliance_a(&self) -> f64 {
        self.wall_compliance(self.line_volume_a(), self.params.line_a_modulus)
    }

    /// The wall compliance of line B, m³/Pa.
    pub(crate) fn wall_compliance_b(&self) -> f64 {
        self.wall_compliance(self.line_volume_b(), self.params.line_b_modulus)
    }

    fn wall_compliance(&self, volume: f64, modulus: Option<f64>) -> f64 {
        let e = self.params.bulk_modulus;
        modulus.map_or(0.0, |el| (volume * (1.0 / el - 1.0 / e)).max(0.0))
    }

    /// The line's oil volume at the liquid's modulus: `V_l·E/E_l`, the dead volume that is as
    /// stiff as the line, m³ (A, B).
    pub fn line_equivalent_volumes(&self) -> (f64, f64) {
        let e = self.params.bulk_modulus;
        (
            self.line_volume_a() + e * self.wall_compliance_a(),
            self.line_volume_b() + e * self.wall_compliance_b(),
        )
    }

    /// The pressure wave's round trip in line A and B, `2·l/c` with `c = √(E_l/ρ)`, s (`None`
    /// without a line).
    pub(crate) fn line_round_trips(&self) -> [Option<f64>; 2] {
        let p = &self.params;
        let trip = |l: f64, e: Option<f64>| {
            (l > 0.0).then(|| 2.0 * l / (e.unwrap_or(p.bulk_modulus) / p.density).sqrt())
        };
        [
            trip(p.line_a_length, p.line_a_modulus),
            trip(p.line_b_length, p.line_b_modulus),
        ]
    }

    /// Whether the problem has any volume beyond the swept one (dead volumes or lines).
    pub fn has_line_or_dead_volume(&self) -> bool {
        let p = &self.params;
        p.dead_volume_a > 0.0
            || p.dead_volume_b > 0.0
            || p.line_a_length > 0.0
            || p.line_b_length > 0.0
    }

    /// Rod position at t = 0, m: the given one; else, for a braking position
    /// (`switch_off_position`), `Problem::run_up_start` before it; else mid-stroke.
    pub fn initial_position(&self) -> f64 {
        match (
            self.params.initial_position,
            self.params.switch_off_position,
        ) {
            (Some(x0), _) => x0,
            (None, Some(x)) => self.run_up_start(x),
            (None, None) => 0.5 * self.params.stroke,
        }
    }

    /// The start of the run-up to braking position `x` in the problem's direction:
    /// [`RUN_UP_FRACTION`] of the stroke before it, at most up to [`START_CLEARANCE_FRACTION`]
    /// of the stroke from the end behind it, m.
    pub(crate) fn run_up_start(&self, x: f64) -> f64 {
        let l = self.params.stroke;
        let (run_up, clear) = (RUN_UP_FRACTION * l, START_CLEARANCE_FRACTION * l);
        match self.direction {
            Direction::Extend => (x - run_up).max(clear),
            Direction::Retract => (x + run_up).min(l - clear),
        }
    }

    /// The braking positions a run-up start allows in the problem's direction: from
    /// [`START_CLEARANCE_FRACTION`] + [`MIN_RUN_UP_FRACTION`] of the stroke behind to the end
    /// ahead (exclusive), m.
    pub(crate) fn braking_range(&self) -> (f64, f64) {
        let l = self.params.stroke;
        let near = (START_CLEARANCE_FRACTION + MIN_RUN_UP_FRACTION) * l;
        match self.direction {
            Direction::Extend => (near, l),
            Direction::Retract => (0.0, l - near),
        }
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
                    return Err(out_of_range(
                        s,
                        v,
                        &Location::Given,
                        Field::param(s.name),
                        None,
                    ));
                }
            } else if !s.optional {
                return Err(InputError::bad(Field::param(s.name), "needs a value"));
            }
        }
        self.relations()?;
        self.trigger_relations()
    }

    /// The relations between the parameters of the actuator and the pulse.
    fn relations(&self) -> Result<(), InputError> {
        let p = &self.params;
        if p.area_b.is_none() {
            relation(
                p.rod_diameter < p.piston_diameter,
                "rod_diameter, piston_diameter",
                format!(
                    "the rod ({}) must be narrower than the piston ({})",
                    format_quantity(p.rod_diameter, crate::units::Dim::Length),
                    format_quantity(p.piston_diameter, crate::units::Dim::Length)
                ),
            )?;
        }
        relation(
            p.tank_pressure < p.pump_pressure,
            "tank_pressure, pump_pressure",
            "the tank pressure must be below the pump pressure".into(),
        )?;
        relation(
            self.cavitation == CavitationModel::None || p.vapour_pressure < p.pump_pressure,
            "vapour_pressure, pump_pressure",
            format!(
                "the cavitation floor ({}) must be below the pump pressure ({})",
                format_quantity(p.vapour_pressure, crate::units::Dim::Pressure),
                format_quantity(p.pump_pressure, crate::units::Dim::Pressure)
            ),
        )?;
        for (line, length, diameter, modulus) in [
            ("a", p.line_a_length, p.line_a_diameter, p.line_a_modulus),
            ("b", p.line_b_length, p.line_b_diameter, p.line_b_modulus),
        ] {
            relation(
                length == 0.0 || diameter.is_some(),
                &format!("line_{line}_length, line_{line}_diameter"),
                format!("line {} has a length but no inner diameter: give line_{line}_diameter (a ½\" hose is 12.7 mm)", line.to_uppercase()),
            )?;
            relation(
                modulus.is_none_or(|e| e <= p.bulk_modulus),
                &format!("line_{line}_modulus, bulk_modulus"),
                format!(
                    "the effective modulus of line {} ({}) cannot exceed the oil's ({}): the wall only adds compliance",
                    line.to_uppercase(),
                    format_quantity(modulus.unwrap_or(0.0), crate::units::Dim::BulkModulus),
                    format_quantity(p.bulk_modulus, crate::units::Dim::BulkModulus)
                ),
            )?;
        }
        relation(
            p.stiction_friction >= p.coulomb_friction,
            "stiction_friction, coulomb_friction",
            "stiction friction must be at least the Coulomb friction".into(),
        )?;
        let x0 = self.initial_position();
        // A start derived from the braking position is checked with that position, below.
        relation(
            (x0 > 0.0 && x0 < p.stroke)
                || (p.initial_position.is_none() && p.switch_off_position.is_some()),
            "initial_position, stroke",
            format!(
                "the start position must lie inside the stroke (0, {} m)",
                p.stroke
            ),
        )?;
        relation(
            p.pulse_on < p.pulse_off,
            "pulse_on, pulse_off",
            "the rising edge must come before the falling edge".into(),
        )?;
        Ok(())
    }

    /// Where the falling edge is: after the rising edge and before the run's end, or at a
    /// switch-off position inside the stroke and ahead of the start.
    fn trigger_relations(&self) -> Result<(), InputError> {
        let p = &self.params;
        let x0 = self.initial_position();
        match p.switch_off_position {
            None => relation(
                self.end_time() > p.pulse_off,
                "end_time, pulse_off",
                "the run must end after the falling edge".into(),
            )?,
            Some(xs) => {
                let ahead = match self.direction {
                    Direction::Extend => xs > x0,
                    Direction::Retract => xs < x0,
                };
                relation(
                    xs < p.stroke,
                    "switch_off_position, stroke",
                    format!(
                        "the switch-off position {} must lie inside the stroke (0, {})",
                        format_quantity(xs, crate::units::Dim::Length),
                        format_quantity(p.stroke, crate::units::Dim::Length)
                    ),
                )?;
                if p.initial_position.is_none() {
                    let (lo, hi) = self.braking_range();
                    let len = |x: f64| format_quantity(x, crate::units::Dim::Length);
                    relation(
                        xs >= lo && xs <= hi,
                        "switch_off_position, direction",
                        format!(
                            "braking at {} leaves the rod too short a run-up {}: the start keeps {} from the end and the run-up is at least {}, so the switch-off position must be {} (or give initial_position)",
                            len(xs),
                            match self.direction {
                                Direction::Extend => "from the cap end",
                                Direction::Retract => "from the rod end",
                            },
                            len(START_CLEARANCE_FRACTION * p.stroke),
                            len(MIN_RUN_UP_FRACTION * p.stroke),
                            match self.direction {
                                Direction::Extend => format!("at least {} extending", len(lo)),
                                Direction::Retract => format!("at most {} retracting", len(hi)),
                            }
                        ),
                    )?;
                }
                relation(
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

/// The oil volume of a line of length `l` and inner diameter `d`, m³ (0 without a line).
fn line_volume(l: f64, d: Option<f64>) -> f64 {
    d.map_or(0.0, |d| PI * d * d / 4.0 * l)
}

/// The error for an unknown parameter name read at `at` within `within` (a table, an option;
/// [`Field::None`] at the top level), with a "did you mean" hint.
pub fn unknown(name: &str, at: &Location, within: Field) -> InputError {
    InputError::UnknownParameter {
        at: at.clone(),
        within,
        name: name.into(),
        closest: closest(name, &CHOICE_KEYS).map(str::to_string),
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
