//! What problem an answer was made on, in a form that travels with every file that leaves the
//! program (rule files, Structured Text, the FMU, calibrations, reports, sweep parts):
//!
//! * the **canonical parameter set** ([`Canonical`]): every numeric parameter in SI (`None` when
//!   absent) and every choice by its name, enough to rebuild the problem
//!   ([`Problem::from_canonical`]);
//! * its **fingerprint** ([`Problem::fingerprint`]): the first 16 hexadecimal digits of the
//!   SHA-256 of the *machine's* canonical values, each written to 12 significant digits, so that
//!   `"63 mm"`, `0.063` and `"6.3 cm"` give the same fingerprint. The machine is what a rule, a
//!   calibration or a design is made for: the supply, the valve, the cylinder, the oil, the
//!   friction and the spool's response law ([`ParamRole::Machine`]). The load and the move
//!   ([`ParamRole::Duty`]), the design variables ([`ParamRole::Design`]), the physics options a run may
//!   switch ([`ParamRole::Physics`]) and the solver's settings ([`ParamRole::Numerics`]) are not the
//!   machine: a rule replayed at another mass or with realistic physics runs on the same machine;
//! * the parameters that **differ from the paper's** problem (SPEC §1), every role included, so
//!   that a reader sees at once what was changed.
//!
//! [`ProblemIdentity`] is the short form (origin, fingerprint, differences) an answer's JSON
//! carries; [`Problem::outside_paper_ranges`] the machine parameters outside the range the paper
//! studied (the pump pressure: 2.5–12.5 MPa), which an answer warns about.

use super::{Field, InputError, Problem, CHOICE_KEYS};
use crate::digest::sha256_hex;
use crate::params::{spec, PARAMS};
use crate::units::{format_quantity, Dim};
use std::collections::BTreeMap;

/// Significant digits of a value in the fingerprint: below them two spellings of one value
/// (`6.3 cm`, `63 mm`) may differ in their last bit.
pub(crate) const FINGERPRINT_DIGITS: usize = 12;
/// Hexadecimal digits of a fingerprint (64 bits: no two machines a person compares collide).
pub(crate) const FINGERPRINT_HEX_DIGITS: usize = 16;

/// The parts of a machine the paper's model does not have: the lines, a flow-limited pump, the
/// valve's dead time and overlap. At their defaults (none) they stay out of the fingerprint,
/// so that a machine without them has the fingerprint of the paper's lumped model.
pub(crate) const OPTIONAL_PARTS: &[&str] = &[
    "line_a_length",
    "line_a_diameter",
    "line_a_modulus",
    "line_b_length",
    "line_b_diameter",
    "line_b_modulus",
    "pump_flow",
    "valve_dead_time",
    "valve_overlap",
];

/// What a parameter or choice is to a problem's identity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamRole {
    /// The actuator and its oil: supply, valve, cylinder, friction, leakage, cushions, relief
    /// gain, the spool's response law. The fingerprint covers these.
    Machine,
    /// The load and the move: mass, external force, start position, direction, the command's
    /// edges, the run's end.
    Duty,
    /// The design variables the searches set: opening, response time, throttles, relief
    /// pressure.
    Design,
    /// The physics preset and its options (cavitation, air, end stops).
    Physics,
    /// The solver's and the metrics' settings (tolerance, method, transition pressure, stop
    /// speed, permissible pressure).
    Numerics,
}

/// The role of parameter or choice `name` (a name no table knows is the machine's: a new
/// parameter is part of the machine unless listed here).
pub(crate) fn role(name: &str) -> ParamRole {
    match name {
        "mass"
        | "load_force"
        | "initial_position"
        | "direction"
        | "pulse_on"
        | "pulse_off"
        | "switch_off_position"
        | "end_time" => ParamRole::Duty,
        "opening" | "response_time" | "throttle_a" | "throttle_b" | "relief_pressure" => {
            ParamRole::Design
        }
        "physics" | "cavitation" | "vapour_pressure" | "air_fraction" | "polytropic_index"
        | "end_stop_stiffness" | "end_stop_damping" => ParamRole::Physics,
        "rtol"
        | "method"
        | "transition_pressure"
        | "stop_speed"
        | "settle_band"
        | "permissible_pressure" => ParamRole::Numerics,
        _ => ParamRole::Machine,
    }
}

/// Every parameter and choice of a problem by name: numbers SI (`None`: absent), choices by
/// their names.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Canonical {
    /// Every numeric parameter's value, SI (`None`: absent).
    pub parameters: BTreeMap<String, Option<f64>>,
    /// Every choice's value, by name.
    pub choices: BTreeMap<String, String>,
}

/// One setting's value: a number (SI, `None` when absent) or a choice's name.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum SettingValue {
    /// A numeric parameter's value, SI (`None`: absent).
    Number(Option<f64>),
    /// A choice's value.
    Choice(String),
}

impl SettingValue {
    /// The value as a person reads it: `16 MPa`, `none`, `first-order`.
    pub(crate) fn text(&self, name: &str) -> String {
        match self {
            Self::Number(None) => "none".into(),
            Self::Number(Some(v)) => {
                format_quantity(*v, spec(name).map_or(Dim::Dimensionless, |s| s.dim))
            }
            Self::Choice(c) => c.clone(),
        }
    }

    /// The value as the fingerprint writes it.
    fn canonical_text(&self) -> String {
        match self {
            Self::Number(None) => "none".into(),
            // One zero (no -0), 12 significant digits.
            Self::Number(Some(v)) if *v == 0.0 => "0".into(),
            Self::Number(Some(v)) => format!("{:.*e}", FINGERPRINT_DIGITS - 1, v),
            Self::Choice(c) => c.clone(),
        }
    }
}

/// A setting that differs between two problems: its value in this one and in the other.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Difference {
    /// The parameter's or choice's name.
    pub name: String,
    /// The problem's value (the paper's is alongside).
    pub value: SettingValue,
    /// The other problem's value (the paper's, for [`ProblemIdentity::differs_from_paper`]).
    pub other: SettingValue,
}

impl Difference {
    /// `pump_pressure 16 MPa (OTHER 6.3 MPa)`, the other problem named `other`.
    pub fn text(&self, other: &str) -> String {
        format!(
            "{} {} ({other} {})",
            self.name,
            self.value.text(&self.name),
            self.other.text(&self.name)
        )
    }
}

/// The problem an answer was made on, as the answer carries it: where it came from, its
/// fingerprint and what differs from the paper's.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemIdentity {
    /// The problem file (as given), or `paper.toml` for the embedded default.
    pub origin: String,
    /// [`Problem::fingerprint`].
    pub fingerprint: String,
    /// Every setting that differs from the paper's problem.
    pub differs_from_paper: Vec<Difference>,
}

impl ProblemIdentity {
    /// `problem press.toml (fingerprint 8c1e…): 5 parameters differ from the paper's: …`.
    pub fn summary(&self) -> String {
        let head = format!("problem {} (fingerprint {})", self.origin, self.fingerprint);
        match self.differs_from_paper.len() {
            0 => format!("{head}: the paper's actuator (no parameter differs from the paper's)"),
            n => format!(
                "{head}: {n} parameter{} differ{} from the paper's: {}",
                if n == 1 { "" } else { "s" },
                if n == 1 { "s" } else { "" },
                self.differs_from_paper
                    .iter()
                    .map(|d| d.text("paper"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// A machine parameter outside the range the paper studied.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutsidePaper {
    /// The variable's name (a design variable or `mass`).
    pub name: &'static str,
    /// Its value, SI.
    pub value: f64,
    /// Lower end of the paper's studied range, SI.
    pub lo: f64,
    /// Upper end of the paper's studied range, SI.
    pub hi: f64,
}

impl Problem {
    /// The value of choice `name`.
    fn choice(&self, name: &str) -> &'static str {
        match name {
            "response_model" => self.response_model.name(),
            "direction" => self.direction.name(),
            "cavitation" => self.cavitation.name(),
            "physics" => self.physics.name(),
            _ => self.method.name(),
        }
    }

    /// Every setting by name, parameters first (in the table's order), then the choices.
    fn settings(&self) -> impl Iterator<Item = (&'static str, SettingValue)> + '_ {
        PARAMS
            .iter()
            .map(|s| (s.name, SettingValue::Number(s.get(&self.params))))
            .chain(
                CHOICE_KEYS
                    .iter()
                    .map(|&k| (k, SettingValue::Choice(self.choice(k).to_string()))),
            )
    }

    /// The canonical parameter set.
    pub fn canonical(&self) -> Canonical {
        let mut c = Canonical {
            parameters: BTreeMap::new(),
            choices: BTreeMap::new(),
        };
        for (name, v) in self.settings() {
            match v {
                SettingValue::Number(x) => {
                    c.parameters.insert(name.to_string(), x);
                }
                SettingValue::Choice(t) => {
                    c.choices.insert(name.to_string(), t);
                }
            }
        }
        c
    }

    /// The problem of a canonical set, each value checked as a problem file's is; `field` names
    /// the set in messages (a key of a file). The physics preset is applied first, so that the
    /// options recorded after it are the set's own.
    pub fn from_canonical(c: &Canonical, field: &str) -> Result<Problem, InputError> {
        let mut p = Problem::default();
        let at = |k: &str| Field::key(format!("{field}.{k}"));
        for k in c.choices.keys().chain(c.parameters.keys()) {
            if spec(k).is_none() && !CHOICE_KEYS.contains(&k.as_str()) {
                return Err(InputError::bad(at(k), "is not a parameter of this advisor"));
            }
        }
        let order = ["physics"]
            .into_iter()
            .chain(CHOICE_KEYS.iter().copied().filter(|k| *k != "physics"));
        for k in order {
            let Some(v) = c.choices.get(k) else {
                return Err(InputError::bad(at(k), "is missing"));
            };
            p.set_text(k, v).map_err(|e| e.for_field(at(k)))?;
        }
        for s in PARAMS {
            let Some(v) = c.parameters.get(s.name) else {
                return Err(InputError::bad(at(s.name), "is missing"));
            };
            p.set_value(s.name, *v)
                .map_err(|e| e.for_field(at(s.name)))?;
        }
        p.validate().map_err(|e| e.for_field(Field::key(field)))?;
        Ok(p)
    }

    /// The fingerprint of the machine this problem describes (see the module's header). The
    /// machine's optional parts (`OPTIONAL_PARTS`) enter it only where they are given.
    pub fn fingerprint(&self) -> String {
        let base = Problem::default();
        let text: String = self
            .settings()
            .zip(base.settings())
            .filter(|((name, value), (_, default))| {
                role(name) == ParamRole::Machine
                    && !(OPTIONAL_PARTS.contains(name)
                        && value.canonical_text() == default.canonical_text())
            })
            .map(|((name, v), _)| (name, v))
            .map(|(name, v)| format!("{name}={}\n", v.canonical_text()))
            .collect();
        sha256_hex(&text)[..FINGERPRINT_HEX_DIGITS].to_string()
    }

    /// The settings of this problem that differ from `other`'s, in the table's order, those of
    /// the roles `roles` only.
    pub fn differences(&self, other: &Problem, roles: &[ParamRole]) -> Vec<Difference> {
        self.settings()
            .zip(other.settings())
            .filter(|((name, a), (_, b))| {
                roles.contains(&role(name)) && a.canonical_text() != b.canonical_text()
            })
            .map(|((name, value), (_, other))| Difference {
                name: name.to_string(),
                value,
                other,
            })
            .collect()
    }

    /// The problem as an answer carries it; `origin` names where it came from.
    pub fn identity(&self, origin: &str) -> ProblemIdentity {
        ProblemIdentity {
            origin: origin.to_string(),
            fingerprint: self.fingerprint(),
            differs_from_paper: self.differences(
                &Problem::default(),
                &[
                    ParamRole::Machine,
                    ParamRole::Duty,
                    ParamRole::Design,
                    ParamRole::Physics,
                    ParamRole::Numerics,
                ],
            ),
        }
    }

    /// The machine parameters outside the range the paper studied (its §5: the pump pressure
    /// 2.5–12.5 MPa): the model is extrapolated there.
    pub fn outside_paper_ranges(&self) -> Vec<OutsidePaper> {
        PARAMS
            .iter()
            .filter(|s| role(s.name) == ParamRole::Machine)
            .filter_map(|s| {
                let (lo, hi) = s.paper_range?;
                let v = s.get(&self.params)?;
                (v < lo || v > hi).then_some(OutsidePaper {
                    name: s.name,
                    value: v,
                    lo,
                    hi,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn press(texts: &[(&str, &str)]) -> Problem {
        let mut p = Problem::default();
        for (k, v) in texts {
            p.set_text(k, v).unwrap();
        }
        p
    }

    #[test]
    fn the_fingerprint_follows_the_machine_not_its_spelling() {
        let a = press(&[("piston_diameter", "63 mm"), ("pump_pressure", "16 MPa")]);
        let b = press(&[("piston_diameter", "6.3 cm"), ("pump_pressure", "160 bar")]);
        let c = press(&[("piston_diameter", "0.063"), ("pump_pressure", "16e6Pa")]);
        assert_eq!(a.fingerprint(), b.fingerprint());
        assert_eq!(a.fingerprint(), c.fingerprint());
        assert_eq!(a.fingerprint().len(), FINGERPRINT_HEX_DIGITS);
        assert!(a.fingerprint().chars().all(|ch| ch.is_ascii_hexdigit()));
        // Another machine, another fingerprint; another load, design or physics, the same.
        let d = press(&[("piston_diameter", "63.1 mm"), ("pump_pressure", "16 MPa")]);
        assert_ne!(a.fingerprint(), d.fingerprint());
        let mut e = a.clone();
        for (k, v) in [
            ("mass", "120 kg"),
            ("opening", "0.5mm"),
            ("physics", "realistic"),
            ("direction", "retract"),
            ("rtol", "1e-8"),
        ] {
            e.set_text(k, v).unwrap();
        }
        assert_eq!(a.fingerprint(), e.fingerprint());
        let mut f = a.clone();
        f.set_text("response_model", "first-order").unwrap();
        assert_ne!(a.fingerprint(), f.fingerprint());
    }

    #[test]
    fn differences_from_the_paper_are_named_with_both_values() {
        let p = press(&[
            ("piston_diameter", "63 mm"),
            ("rod_diameter", "36 mm"),
            ("stroke", "500 mm"),
            ("pump_pressure", "16 MPa"),
            ("mass", "120 kg"),
        ]);
        let id = p.identity("press.toml");
        let names: Vec<&str> = id
            .differs_from_paper
            .iter()
            .map(|d| d.name.as_str())
            .collect();
        assert_eq!(
            names,
            [
                "pump_pressure",
                "piston_diameter",
                "rod_diameter",
                "stroke",
                "mass"
            ]
        );
        let s = id.summary();
        assert!(
            s.starts_with(&format!("problem press.toml (fingerprint {})", p.fingerprint()))
                && s.contains("5 parameters differ from the paper's: pump_pressure 16 MPa (paper 6.3 MPa), piston_diameter 63 mm (paper 40 mm)"),
            "{s}"
        );
        assert!(Problem::default()
            .identity("paper.toml")
            .differs_from_paper
            .is_empty());
    }

    #[test]
    fn a_canonical_set_rebuilds_the_problem() {
        let mut p = press(&[("piston_diameter", "63 mm"), ("throttle_b", "20mm2")]);
        p.set_text("physics", "realistic").unwrap();
        p.set_text("air_fraction", "0.01").unwrap();
        let c = p.canonical();
        let q = Problem::from_canonical(&c, "problem").unwrap();
        assert_eq!(q.canonical(), c);
        assert_eq!(q.fingerprint(), p.fingerprint());
        // Through JSON as a file carries it.
        let text = serde_json::to_string(&c).unwrap();
        let back: Canonical = serde_json::from_str(&text).unwrap();
        assert_eq!(back, c);
        // A value out of range names its key.
        let mut bad = c.clone();
        bad.parameters.insert("stroke".into(), Some(-1.0));
        let e = Problem::from_canonical(&bad, "problem")
            .unwrap_err()
            .to_string();
        assert!(e.contains("problem.stroke"), "{e}");
        let mut bad = c;
        bad.parameters.remove("mass");
        let e = Problem::from_canonical(&bad, "problem")
            .unwrap_err()
            .to_string();
        assert!(e.contains("problem.mass") && e.contains("missing"), "{e}");
    }

    #[test]
    fn the_pump_pressure_outside_the_papers_range_is_named() {
        let p = press(&[("pump_pressure", "16 MPa"), ("mass", "120kg")]);
        let out = p.outside_paper_ranges();
        assert_eq!(out.len(), 1, "{out:?}");
        assert_eq!(out[0].name, "pump_pressure");
        assert_eq!((out[0].lo, out[0].hi), (2.5e6, 12.5e6));
        assert!(Problem::default().outside_paper_ranges().is_empty());
    }

    #[test]
    fn optional_parts_enter_the_fingerprint_only_when_given() {
        let paper = Problem::default();
        let same = press(&[("valve_dead_time", "0s"), ("line_b_length", "0m")]);
        assert_eq!(same.fingerprint(), paper.fingerprint());
        for (k, v) in [
            ("valve_dead_time", "10ms"),
            ("valve_overlap", "0.5mm"),
            ("pump_flow", "60l/min"),
        ] {
            assert_ne!(press(&[(k, v)]).fingerprint(), paper.fingerprint(), "{k}");
        }
        let line = press(&[("line_b_length", "2m"), ("line_b_diameter", "12.7mm")]);
        assert_ne!(line.fingerprint(), paper.fingerprint());
        // The settle band is a metric's setting, not the machine.
        let band = press(&[("settle_band", "1mm")]);
        assert_eq!(band.fingerprint(), paper.fingerprint());
        assert_eq!(role("settle_band"), ParamRole::Numerics);
    }
}
