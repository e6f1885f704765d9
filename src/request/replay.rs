//! The rule of a simulate request (`simulate --rule FILE`, the explorer's move after Control):
//! a rule file's design and move on its own machine, with the door's settings on top.
//!
//! Its rules:
//!
//! * the rule sets the falling edge: a time (`pulse`) or a position (`switch_off_position`)
//!   given with it is refused;
//! * the problem is the file's own (it carries its canonical parameter set), unless the door
//!   gives a problem file; the file's design, start and direction apply, then the door's
//!   parameters (`mass`, `physics`, `set`), then `target`;
//! * the run's machine (its fingerprint) must be the rule's: a machine parameter that differs
//!   (and is not one of the envelope's uncertain parameters, whose span is part of what was
//!   proven) is refused naming each difference and how to replay the file on its own machine,
//!   unless `other_problem` asks for the replay there deliberately, which the answer then says;
//! * the controller is the file's, each timing setting given replacing its value.

use super::control::controller;
use super::input::{flag, quantity, text, Input};
use super::scenario::{self, Source};
use crate::control::replay::Replay;
use crate::control::rule_file::RuleFile;
use crate::problem::identity::{Difference, ParamRole};
use crate::problem::{Direction, Field, InputError, Problem};
use crate::simulate::{Controller, SwitchOffRule};
use crate::units::{format_quantity, Dim};

/// The settings a rule brings to a simulate request (besides the problem's parameters).
pub(crate) const OPTIONS: &[&str] = &[
    "rule",
    "target",
    "other_problem",
    "scan_time",
    "io_delay",
    "switch_by",
    "scan_offset",
];

/// A rule file as a door hands it over: its text (or JSON) and the name messages give it.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleSource {
    /// The file's text.
    pub text: String,
    /// `--rule FILE` on the command line, `rule` in a request body.
    pub origin: String,
}

impl RuleSource {
    /// The `rule` of a request body: a JSON object (the file's content) or the file's text.
    pub(crate) fn of_request(value: serde_json::Value) -> Self {
        Self {
            text: match value {
                serde_json::Value::String(text) => text,
                v => v.to_string(),
            },
            origin: "rule".into(),
        }
    }
}

/// The rule of a simulate request, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleReplay {
    /// The rule file, read and checked.
    pub file: RuleFile,
    /// The file's switch-off table of the run's direction, at the run's target.
    pub rule: SwitchOffRule,
    /// The rule's own problem (rebuilt from the file).
    pub rule_problem: Problem,
    /// The run's machine differences from the rule's (only with `other_problem`).
    pub machine: Vec<Difference>,
    /// The design's differences from the rule's (a design parameter set over the file's).
    pub design: Vec<Difference>,
    /// Whether the run's problem is not the rule's (a deliberate replay on another machine).
    pub other_problem: bool,
}

impl RuleReplay {
    /// What the verdict is judged from, for the run of `problem` under `controller`.
    pub(crate) fn replay<'a>(
        &'a self,
        problem: &'a Problem,
        controller: &'a Controller,
    ) -> Replay<'a> {
        Replay {
            file: &self.file,
            rule: &self.rule,
            problem,
            controller,
            machine: &self.machine,
            other_problem: self.other_problem,
            design: &self.design,
        }
    }
}

/// The problem, the rule and the controller of a simulate request under the rule `rule`, from
/// the problem of `source` and the settings of `input` (the simulate request's own taken
/// already); `options` are every name the request knows, for the unknown-name hint.
pub(crate) fn rule_problem(
    source: &Source,
    mut input: Input,
    rule: &RuleSource,
    options: &[&'static str],
) -> Result<(Problem, RuleReplay, Controller), InputError> {
    refuse_switch_off_settings(&input)?;
    let file = RuleFile::parse(&rule.text, &rule.origin)?;
    let rule_problem = file
        .problem
        .problem()
        .map_err(|e| e.in_file(&rule.origin, None))?;
    let other_problem = input
        .take("other_problem")
        .map(|v| flag(&v, Field::option("other_problem")))
        .transpose()?
        .unwrap_or(false);
    let target = input
        .take("target")
        .map(|v| quantity(&v, Field::option("target"), Dim::Length))
        .transpose()?;
    let direction = rule_direction(&mut input, &file)?;
    let timing = controller(&mut input, file.controller.controller(), true)?;
    // The file's machine unless a problem file is given.
    let base = match source {
        Source::Default => rule_problem.clone(),
        Source::Toml { .. } => source.problem()?,
    };
    let (with_rule, file_target) = file.apply(&base, direction)?;
    let problem = scenario::apply(with_rule, input, options)?;
    let boxed: Vec<&String> = file.envelope.uncertain.keys().collect();
    let machine: Vec<Difference> = problem
        .differences(&rule_problem, &[ParamRole::Machine])
        .into_iter()
        .filter(|d| !boxed.contains(&&d.name))
        .collect();
    if !machine.is_empty() && !other_problem {
        return Err(other_machine(
            &file,
            &rule.origin,
            &problem,
            &machine,
            source,
        ));
    }
    let target_m = target.unwrap_or(file_target);
    check_target(&problem, target_m, direction)?;
    let proven = file.design().apply(&rule_problem);
    let design = problem.differences(&proven, &[ParamRole::Design]);
    let mut table = file.rule(direction)?;
    table.target_m = target_m;
    Ok((
        problem,
        RuleReplay {
            file,
            rule: table,
            rule_problem,
            machine: if other_problem { machine } else { Vec::new() },
            design,
            other_problem,
        },
        timing,
    ))
}

/// A rule file sets the switch-off: the request's own pulse and switch-off settings are refused.
fn refuse_switch_off_settings(input: &Input) -> Result<(), InputError> {
    for (name, field) in [
        ("pulse", Field::option("pulse")),
        ("pulse_off", Field::param("pulse_off")),
        ("switch_off_position", Field::param("switch_off_position")),
    ] {
        if input.has(name) {
            return Err(InputError::bad(
                field,
                "is set by the rule file's switch-off rule: drop ⟨pulse⟩ and ⟨switch_off_position⟩ with ⟨rule⟩",
            ));
        }
    }
    Ok(())
}

/// The direction given, else the rule file's move's.
fn rule_direction(input: &mut Input, file: &RuleFile) -> Result<Direction, InputError> {
    Ok(match input.take("direction") {
        Some(v) => {
            let d = text(&v, Field::param("direction"))?;
            Direction::from_name(&d).ok_or_else(|| {
                InputError::bad_choice(Field::param("direction"), &d, "extend, retract")
            })?
        }
        None if file.target_m > file.from_m => Direction::Extend,
        None => Direction::Retract,
    })
}

/// The target must lie inside the stroke and ahead of the start in the move's direction.
fn check_target(problem: &Problem, target_m: f64, direction: Direction) -> Result<(), InputError> {
    let x0 = problem.initial_position();
    let stroke = problem.params.stroke;
    let ahead = match direction {
        Direction::Extend => target_m > x0,
        Direction::Retract => target_m < x0,
    };
    if !(target_m > 0.0 && target_m < stroke && ahead) {
        return Err(InputError::bad(
            Field::option("target"),
            format!(
                "{} must lie inside the stroke (0, {}) and ahead of the start {} for {}",
                format_quantity(target_m, Dim::Length),
                format_quantity(stroke, Dim::Length),
                format_quantity(x0, Dim::Length),
                direction.name()
            ),
        ));
    }
    Ok(())
}

/// The refusal of a replay on another machine: the differences, and how to run the file on its
/// own.
fn other_machine(
    file: &RuleFile,
    origin: &str,
    problem: &Problem,
    machine: &[Difference],
    source: &Source,
) -> InputError {
    let given = match source {
        Source::Default => "the parameters given".to_string(),
        Source::Toml { origin, .. } => format!("problem {origin}"),
    };
    let n = machine.len();
    InputError::bad(
        Field::key(origin),
        format!(
            "was proven on problem {} (fingerprint {}), and {given} is another machine (fingerprint {}): {n} machine parameter{} differ{} ({}); replay the file on its own machine without ⟨problem⟩ and without those parameters (the file carries its problem), or give ⟨other_problem⟩ to replay it on this one deliberately",
            file.problem.origin,
            file.problem.fingerprint,
            problem.fingerprint(),
            if n == 1 { "" } else { "s" },
            if n == 1 { "s" } else { "" },
            machine
                .iter()
                .map(|d| d.text("rule's"))
                .collect::<Vec<_>>()
                .join(", "),
        ),
    )
}
