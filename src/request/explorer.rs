//! What the explorer (`advisor serve`'s page) starts from: the served problem's identity and the
//! defaults it gives the page's settings, so that a problem file's machine opens at its own duty
//! and not at the paper's:
//!
//! * the mass, the problem's own; the envelope's masses, the paper's studied range (17–57 kg)
//!   for the paper's problem, else the problem's mass ±`ENVELOPE_FRACTION` (80–160 kg for a
//!   120 kg press: the paper's range is 37 kg ±54 %, a band a duty of one given mass rarely
//!   needs);
//! * the envelope's directions, both (a move goes out and back: `control` proves both);
//! * the mass slider's range, up to `MASS_SLIDER_FACTOR` times the envelope's heaviest mass
//!   (at least `MASS_SLIDER_MAX_KG`), so that every mass of the duty lies on it;
//! * the move of Control, from `MOVE_FROM_FRACTION` to `MOVE_TARGET_FRACTION` of the stroke
//!   (100 → 600 mm on the paper's 800 mm), so that it lies inside any stroke;
//! * the tolerance, control's default; pmax, the problem's permissible pressure when it has one,
//!   else `DEFAULT_PMAX_PA` (the paper's limit).
//!
//! It also turns a rule file into its Structured Text for the page's download.

use super::control::DEFAULT_TOLERANCE;
use super::input::Input;
use super::replay::RuleSource;
use super::scenario::Source;
use crate::control::rule_file::RuleFile;
use crate::optimize::robust::PAPER_MASS_KG;
use crate::problem::{Direction, Field, InputError, ProblemIdentity};
use crate::units::{parse_quantity, Dim};
use serde_json::{json, Value};

/// The envelope around a problem's own mass: ± this fraction of it.
pub(crate) const ENVELOPE_FRACTION: f64 = 1.0 / 3.0;
/// The mass slider reaches this multiple of the envelope's heaviest mass ...
pub(crate) const MASS_SLIDER_FACTOR: f64 = 1.5;
/// ... and at least this, kg (the paper's 17–57 kg with room around it).
pub(crate) const MASS_SLIDER_MAX_KG: f64 = 150.0;
/// Where the default move starts and ends, as fractions of the stroke.
pub(crate) const MOVE_FROM_FRACTION: f64 = 0.125;
pub(crate) const MOVE_TARGET_FRACTION: f64 = 0.75;
/// The pressure limit the page starts at without a permissible pressure in the problem: the
/// paper's, Pa.
pub(crate) const DEFAULT_PMAX_PA: f64 = 20.63e6;

/// The explorer's start, SI.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ExplorerDefaults {
    /// The problem the page runs on.
    pub problem: ProblemIdentity,
    /// The stroke, m.
    pub stroke_m: f64,
    /// The page's mass, kg.
    pub mass_kg: f64,
    /// The envelope's lightest and heaviest mass.
    pub masses_kg: [f64; 2],
    /// The page's directions.
    pub directions: Vec<crate::problem::Direction>,
    /// The top of the mass slider.
    pub mass_slider_max_kg: f64,
    /// The page's move start, m.
    pub from_m: f64,
    /// The page's target, m.
    pub target_m: f64,
    /// The page's tolerance, m.
    pub tolerance_m: f64,
    /// The page's default pressure limit, Pa.
    pub pmax_pa: f64,
}

impl ExplorerDefaults {
    /// The defaults the served `source` gives.
    pub fn of(source: &Source) -> Result<Self, InputError> {
        let p = source.problem()?;
        let q = &p.params;
        let masses_kg = match source {
            Source::Default => [PAPER_MASS_KG.0, PAPER_MASS_KG.1],
            Source::Toml { .. } => [
                q.mass * (1.0 - ENVELOPE_FRACTION),
                q.mass * (1.0 + ENVELOPE_FRACTION),
            ],
        };
        Ok(Self {
            problem: p.identity(source.origin()),
            stroke_m: q.stroke,
            mass_kg: q.mass,
            masses_kg,
            directions: vec![Direction::Extend, Direction::Retract],
            mass_slider_max_kg: (MASS_SLIDER_FACTOR * masses_kg[1]).max(MASS_SLIDER_MAX_KG),
            from_m: MOVE_FROM_FRACTION * q.stroke,
            target_m: MOVE_TARGET_FRACTION * q.stroke,
            tolerance_m: parse_quantity(DEFAULT_TOLERANCE, Dim::Length)
                .expect("the default tolerance reads"),
            pmax_pa: q.permissible_pressure.unwrap_or(DEFAULT_PMAX_PA),
        })
    }

    /// The JSON the page reads, with the problem's summary line.
    pub fn json(&self) -> Value {
        let mut v = serde_json::to_value(self).unwrap_or(Value::Null);
        v["summary"] = json!(self.problem.summary());
        v
    }
}

/// The Structured Text of a rule file (checked and sealed as `simulate --rule` reads it).
pub(crate) fn structured_text(rule: &RuleSource) -> Result<String, InputError> {
    let file = RuleFile::parse(&rule.text, &rule.origin)?;
    Ok(crate::control::st::structured_text(&file))
}

/// The Structured Text of the rule file a request gives as `rule` (a control answer).
pub fn structured_text_of(mut input: Input) -> Result<String, InputError> {
    let rule = input.take("rule").ok_or_else(|| {
        InputError::bad(
            Field::option("rule"),
            "is required: the rule file of a control answer",
        )
    })?;
    structured_text(&RuleSource::of_request(rule))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_problem_file_opens_at_its_own_duty() {
        let paper = ExplorerDefaults::of(&Source::Default).unwrap();
        assert_eq!(paper.masses_kg, [17.0, 57.0]);
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(near(paper.from_m, 0.1) && near(paper.target_m, 0.6));
        assert_eq!(paper.pmax_pa, 20.63e6);
        assert_eq!(paper.mass_slider_max_kg, 150.0);
        assert_eq!(paper.directions, [Direction::Extend, Direction::Retract]);
        let press = Source::Toml {
            text: "stroke = \"500 mm\"\nmass = \"120 kg\"\npiston_diameter = \"63 mm\"\n".into(),
            origin: "press.toml".into(),
        };
        let d = ExplorerDefaults::of(&press).unwrap();
        assert_eq!(d.mass_kg, 120.0);
        assert!((d.masses_kg[0] - 80.0).abs() < 1e-9 && (d.masses_kg[1] - 160.0).abs() < 1e-9);
        assert!(d.target_m < d.stroke_m && d.from_m > 0.0);
        assert!(near(d.from_m, 0.0625) && near(d.target_m, 0.375));
        assert!((d.mass_slider_max_kg - 240.0).abs() < 1e-9);
        assert!(d.json()["summary"]
            .as_str()
            .unwrap()
            .starts_with("problem press.toml (fingerprint"));
    }
}
