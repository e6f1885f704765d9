//! The control request: the move over a load envelope that `advisor control`,
//! `advisor.control(...)` and `POST /api/control` ask (and `optimize --objective cycle-time`,
//! the same move with one constant lead per direction). It owns the move's rules: the envelope's
//! masses (a list, or a range with `mass_points` masses), its targets (one, a list, or a range
//! `A..B` with `DEFAULT_TARGET_POINTS` of them or `A..B:COUNT`: where a control program brakes
//! is set by its target, so a target range is its range of braking positions), its directions
//! (default the move's own, from `from` to `target`), the default stroke margin (2 % of the stroke), the PLC's timing
//! (default a 1 ms scan), the design space and the uncertainty box. Its answer's
//! [`ControlAnswer::json`] is the rule file's keys and the results, the same for every door.

use super::calibrated::Calibrated;
use super::envelope::{self, directions, real_oil_check, required, uncertain_box, uncertain_texts};
use super::input::{flag, names, opt_positive, positive, quantity, text, whole, Input};
use super::optimize::design_space;
use super::scenario::{self, Source};
use super::RequestError;
use crate::contract::control::{control_csv, control_json, cycle_time_json};
use crate::control::program::program_study;
use crate::control::rule_file::RuleFile;
use crate::control::st::structured_text;
use crate::control::{self, ControlResult, ControlSpec, Proof, RuleKind, DEFAULT_SCAN_TIME_S};
use crate::optimize::DEFAULT_STROKE_MARGIN_FRACTION;
use crate::problem::{Direction, Field, InputError, Problem};
use crate::report::design::control_program::{build_program, ProgramInput};
use crate::report::design::Report;
use crate::simulate::{Controller, SwitchBy};
use crate::units::{parse_list, Dim};

/// The options of a control request (besides the problem's parameters).
pub const OPTIONS: &[&str] = &[
    "from",
    "target",
    "pmax",
    "tolerance",
    "stroke_margin",
    "free",
    "mass",
    "mass_points",
    "direction",
    "max_evaluations",
    "allow_cavitation",
    "uncertain",
    "scan_time",
    "io_delay",
    "switch_by",
    "proof",
    "calibrated",
    "calibrated_k",
    "rule",
    "report",
];

/// The shapes of the switch-off rule by name: a speed → lead table (`control`'s), one constant
/// lead per direction (`optimize --objective cycle-time`'s).
pub(crate) const RULES: [&str; 2] = ["speed-table", "constant-lead"];

/// The options of `optimize`'s other objectives, which the cycle-time objective does not use.
pub(crate) const NOT_CYCLE_TIME: [&str; 7] = [
    "speed", "tmax", "report", "control", "samples", "bounds", "shard",
];

/// Masses of the envelope when `mass` is a range without a count.
pub const DEFAULT_MASS_POINTS: usize = 3;
/// Targets of the envelope when `target` is a range without a count: its ends and its middle,
/// as the optimizer's braking positions.
pub(crate) const DEFAULT_TARGET_POINTS: usize = 3;
/// Most masses of such a range.
pub const MAX_MASS_POINTS: u64 = 1000;
/// Design evaluations of the search by default.
pub const DEFAULT_MAX_EVALUATIONS: usize = 600;
/// Design evaluations of the search at most.
pub const MAX_EVALUATIONS: u64 = 100_000;
/// Default positioning tolerance, as text (the help's and the signatures'): the kernel's
/// `DEFAULT_POSITIONING_TOLERANCE_M`, which a test holds it to.
pub const DEFAULT_TOLERANCE: &str = "0.5mm";

/// The task period forces the answer's speed down when the tolerance is an active limit and the
/// scan spreads the landing by at least this fraction of the error the landing uses (the fit's
/// and the scan's): the scan's share binds more than the fit's, so a faster task or compare
/// switching would allow a faster move. (Measured against the error used, not the tolerance:
/// a coarser fit leaves the scan less of the tolerance without making it bind less.)
pub(crate) const FORCED_SPREAD_FRACTION: f64 = 0.5;
/// Design evaluations of the short search that measures what compare switching would give
/// when the task period forces the speed down. On the README's move 60 find 81 % of the cycle
/// time that 100 save, for 54 % of the CPU (docs/numerics.md): the warning needs the size of
/// the gain, and the search runs beside the answer, on the same cores.
pub(crate) const ALTERNATIVE_EVALUATIONS: usize = 60;

/// The controller the search designs for when no timing is given: a 1 ms scan.
pub(crate) const DEFAULT_CONTROLLER: Controller = Controller {
    scan_time_s: DEFAULT_SCAN_TIME_S,
    ..Controller::IDEAL
};

/// The question of a control program, typed and SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlRequest {
    /// The problem to control.
    pub problem: Problem,
    /// Where the problem came from (the problem file, or `paper.toml`), for the rule file and
    /// the outputs that name the problem.
    pub origin: String,
    /// The move and the controller.
    pub spec: ControlSpec,
    /// Build the control-program report (its studies run the search again at three more
    /// tolerances).
    pub report: bool,
}

/// The controller of the timing settings of `input` (`scan_time`, `io_delay`, `switch_by`,
/// and `scan_offset` when `with_offset`), each one not given taken from `default`.
pub(crate) fn controller(
    input: &mut Input,
    default: Controller,
    with_offset: bool,
) -> Result<Controller, InputError> {
    let mut time = |name: &str, default: f64| -> Result<f64, InputError> {
        match input.take(name) {
            None => Ok(default),
            Some(v) => quantity(&v, Field::option(name), Dim::Time),
        }
    };
    let scan_time_s = time("scan_time", default.scan_time_s)?;
    let io_delay_s = time("io_delay", default.io_delay_s)?;
    let scan_offset_s = if with_offset {
        time("scan_offset", 0.0)?
    } else {
        0.0
    };
    let switch_by = match input.take("switch_by") {
        None => default.switch_by,
        Some(v) => {
            let t = text(&v, Field::option("switch_by"))?;
            SwitchBy::from_name(&t).ok_or_else(|| {
                InputError::bad_choice(Field::option("switch_by"), &t, "scan, compare")
            })?
        }
    };
    let c = Controller {
        scan_time_s,
        io_delay_s,
        scan_offset_s,
        switch_by,
    };
    c.validate()?;
    Ok(c)
}

impl ControlRequest {
    /// `optimize --objective cycle-time`: the move of `input` with one constant lead per
    /// direction. The options of the other objectives are refused, and the move is required.
    pub fn cycle_time(source: &Source, mut input: Input) -> Result<Self, InputError> {
        let opt = Field::option;
        input.take("objective");
        for name in NOT_CYCLE_TIME {
            if input.has(name) {
                return Err(InputError::bad(
                    opt(name),
                    "is not used by ⟨objective=cycle-time⟩ (the move and the envelope are: ⟨from⟩, ⟨target⟩, ⟨tolerance⟩, ⟨mass⟩; control's ⟨report⟩ reports a control program)",
                ));
            }
        }
        if !(input.has("from") && input.has("target")) {
            return Err(InputError::bad(
                opt("objective"),
                "cycle-time needs the move: ⟨from⟩ and ⟨target⟩, e.g. ⟨from=100mm⟩ ⟨target=600mm⟩",
            ));
        }
        input.push("rule", RULES[1]);
        Self::from_input(source, input)
    }

    /// The request a door was given; `rule` is the shape of the switch-off rule (`RULES`: a
    /// speed table by default, one constant lead for `optimize --objective cycle-time`).
    pub fn from_input(source: &Source, mut input: Input) -> Result<Self, InputError> {
        let opt = Field::option;
        let rule = rule_kind(&mut input)?;
        let report = input
            .take("report")
            .map(|v| flag(&v, opt("report")))
            .transpose()?
            .unwrap_or(false);
        refuse_switch_off(&input)?;
        let from_m = quantity(
            &required(&mut input, "from", "100mm")?,
            opt("from"),
            Dim::Length,
        )?;
        let targets_m = targets(&required(&mut input, "target", "600mm")?)?;
        let pmax_pa = positive(
            &required(&mut input, "pmax", "20.63MPa")?,
            opt("pmax"),
            Dim::Pressure,
        )?;
        let tolerance_m = tolerance(&mut input)?;
        let stroke_margin = opt_positive(
            input.take("stroke_margin"),
            opt("stroke_margin"),
            Dim::Length,
        )?;
        let free = input
            .take("free")
            .map(|v| names(&v, opt("free")))
            .transpose()?;
        let (masses, max_evaluations) = counts_and_masses(&mut input)?;
        let realistic_check = real_oil_check(&mut input)?;
        let uncertain_text = uncertain_texts(&mut input)?;
        let directions = directions(&mut input)?;
        let (timing, proof) = timing_and_proof(&mut input)?;
        let calibrated = Calibrated::take(&mut input)?;
        let origin = source.origin().to_string();
        let problem = settle_band_of_tolerance(
            envelope::calibrated(
                scenario::problem(source, input, OPTIONS)?,
                calibrated.as_ref(),
            )?,
            tolerance_m,
        )?;
        let uncertain = uncertain_box(&uncertain_text, &problem, calibrated.as_ref())?;
        // The move's own direction unless the envelope names others (the return: the other).
        let forward = if targets_m.iter().any(|&t| t >= from_m) {
            Direction::Extend
        } else {
            Direction::Retract
        };
        let spec = ControlSpec {
            from_m,
            targets_m,
            pmax_pa,
            masses_kg: masses.unwrap_or_else(|| vec![problem.params.mass]),
            directions: directions.unwrap_or_else(|| vec![forward]),
            tolerance_m,
            stroke_margin_m: stroke_margin
                .unwrap_or(DEFAULT_STROKE_MARGIN_FRACTION * problem.params.stroke),
            space: design_space(free.as_deref(), &[], &[], &problem, &origin)?.0,
            rule,
            max_evaluations,
            realistic_check,
            uncertain,
            timing,
            proof,
        };
        spec.validate(&problem)?;
        Ok(Self {
            problem,
            origin,
            spec,
            report,
        })
    }

    /// The remarks about the request's values the user should see (a unit slip such as
    /// `47g`): the problem's, and the envelope's masses.
    pub fn notes(&self) -> Vec<crate::params::ParamNote> {
        scenario::envelope_notes(&self.problem, &self.spec.masses_kg)
    }

    /// Design the valve settings and the switch-off rule.
    pub fn run(&self) -> Result<ControlAnswer, RequestError> {
        // The compare alternative is searched beside the answer (it is independent of it), and
        // kept only when the answer's speed is forced down by the task period.
        // Both searches start from the move's pressure edge, found once.
        let failed = |e| match e {
            control::ControlError::Input(i) => RequestError::Input(i),
            other => RequestError::Control(Box::new(other)),
        };
        let edge = control::pressure_edge(&self.problem, &self.spec).map_err(failed)?;
        let (result, alternative) = rayon::join(
            || control::control_from(&self.problem, &self.spec, &edge),
            || {
                self.may_be_forced()
                    .then(|| self.alternative(&edge))
                    .flatten()
            },
        );
        let result = result.map_err(failed)?;
        let report = self
            .report
            .then(|| {
                let study = program_study(&self.problem, &self.spec, &result);
                build_program(ProgramInput {
                    problem: &self.problem,
                    spec: &self.spec,
                    result: &result,
                    study: &study,
                })
            })
            .transpose()?;
        let alternative = alternative.filter(|_| self.forced(&result));
        Ok(ControlAnswer {
            file: RuleFile::of(&self.problem, &self.origin, &self.spec, &result),
            request: self.clone(),
            result,
            report,
            alternative,
        })
    }

    /// Whether the task period forces the answer's speed down: switched by the scan, the
    /// tolerance active, and the scan's spread most of the error that uses it
    /// ([`FORCED_SPREAD_FRACTION`]).
    fn forced(&self, r: &ControlResult) -> bool {
        self.may_be_forced()
            && r.limits
                .uses
                .iter()
                .any(|u| u.name == "tolerance" && u.active)
            && r.limits.scan_spread_m >= FORCED_SPREAD_FRACTION * r.limits.tolerance_needed_m
    }

    /// Whether the task period may force the answer's speed down (`forced` needs the answer):
    /// switched by the scan, with a scan time.
    fn may_be_forced(&self) -> bool {
        let t = &self.spec.timing;
        t.switch_by == SwitchBy::Scan && t.scan_time_s > 0.0
    }

    /// The same move switched by compare (the scan's spread removed), by a short search of
    /// [`ALTERNATIVE_EVALUATIONS`] designs: how much faster the move could be.
    fn alternative(&self, edge: &control::search::PressureEdge) -> Option<CompareAlternative> {
        let mut spec = self.spec.clone();
        spec.timing.switch_by = SwitchBy::Compare;
        spec.max_evaluations = spec.max_evaluations.min(ALTERNATIVE_EVALUATIONS);
        let r = control::control_from(&self.problem, &spec, edge).ok()?;
        Some(CompareAlternative {
            speed_m_s: r.limits.speed_m_s,
            worst_cycle_time_s: r.worst_cycle_time_s(),
            feasible: r.feasible,
            evaluations: r.evaluations,
            simulations: r.simulations,
        })
    }
}

/// What compare switching gives on the same move, by a short search (when the task period
/// forces the answer's speed down).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CompareAlternative {
    /// The design's top speed at a decision, m/s.
    pub speed_m_s: f64,
    /// The worst cycle time, s.
    pub worst_cycle_time_s: f64,
    /// Every check within the tolerance and pmax.
    pub feasible: bool,
    /// Designs evaluated.
    pub evaluations: usize,
    /// Simulations in all.
    pub simulations: usize,
}

/// The positioning tolerance, m (the kernel's default, [`DEFAULT_TOLERANCE`] as text, when not
/// given: the default settle band is a fraction of it).
fn tolerance(input: &mut Input) -> Result<f64, InputError> {
    match input.take("tolerance") {
        None => Ok(crate::metrics::DEFAULT_POSITIONING_TOLERANCE_M),
        Some(v) => quantity(&v, Field::option("tolerance"), Dim::Length),
    }
}

/// The rule to design (`rule`: `speed-table` by default, or `constant-lead`).
fn rule_kind(input: &mut Input) -> Result<RuleKind, InputError> {
    let opt = Field::option;
    Ok(match input.take("rule") {
        None => RuleKind::SpeedTable,
        Some(v) => match text(&v, opt("rule"))?.as_str() {
            "speed-table" => RuleKind::SpeedTable,
            "constant-lead" => RuleKind::ConstantLead,
            other => {
                return Err(InputError::bad_choice(
                    opt("rule"),
                    other,
                    &RULES.join(", "),
                ))
            }
        },
    })
}

/// The switch-off is what a control request designs: a pulse or a switch-off position given
/// with it is refused (braking positions are given as a target range: the rod brakes just
/// before its target).
fn refuse_switch_off(input: &Input) -> Result<(), InputError> {
    for trigger in ["pulse", "pulse_off", "switch_off_position"] {
        if input.has(trigger) {
            return Err(InputError::bad(
                if trigger == "pulse" {
                    Field::option(trigger)
                } else {
                    Field::param(trigger)
                },
                "the switch-off is what is designed here: drop ⟨pulse⟩ and ⟨switch_off_position⟩; the rod brakes just before its target, so give the braking positions as a target range, e.g. ⟨target=200mm..700mm⟩ (its ends and middle, or ⟨target=200mm..700mm:5⟩)",
            ));
        }
    }
    Ok(())
}

/// `problem` with the settle band following the move's tolerance (`tolerance_m`) unless given;
/// it is left absent where that is the default band, so that the problem stays the one given.
fn settle_band_of_tolerance(mut problem: Problem, tolerance_m: f64) -> Result<Problem, InputError> {
    let band = crate::metrics::SETTLE_BAND_FRACTION * tolerance_m;
    if problem.params.settle_band.is_none() && band != crate::metrics::DEFAULT_SETTLE_BAND_M {
        problem
            .set_value("settle_band", Some(band))
            .map_err(|e| e.for_field(Field::option("tolerance")))?;
    }
    Ok(problem)
}

/// The envelope's masses (a range without a count has `mass_points` of them) and the search's
/// budget of design evaluations.
fn counts_and_masses(input: &mut Input) -> Result<(Option<Vec<f64>>, usize), InputError> {
    let opt = Field::option;
    let mass_points = input
        .take("mass_points")
        .map(|v| whole(&v, opt("mass_points"), 2, MAX_MASS_POINTS))
        .transpose()?
        .map_or(DEFAULT_MASS_POINTS, |n| n as usize);
    let max_evaluations = input
        .take("max_evaluations")
        .map(|v| whole(&v, opt("max_evaluations"), 1, MAX_EVALUATIONS))
        .transpose()?
        .map_or(DEFAULT_MAX_EVALUATIONS, |n| n as usize);
    let masses = input
        .take("mass")
        .map(|v| masses(&v, mass_points))
        .transpose()?;
    Ok((masses, max_evaluations))
}

/// The controller of a control request and how its checks run the scan offsets (`proof`:
/// bounded, the default, branched or exhaustive).
fn timing_and_proof(input: &mut Input) -> Result<(Controller, Proof), InputError> {
    let timing = controller(input, DEFAULT_CONTROLLER, false)?;
    let Some(v) = input.take("proof") else {
        return Ok((timing, Proof::default()));
    };
    let field = Field::option("proof");
    let t = text(&v, field.clone())?;
    let proof = Proof::from_name(&t)
        .ok_or_else(|| InputError::bad_choice(field, &t, "bounded, branched, exhaustive"))?;
    Ok((timing, proof))
}

/// The targets of a control envelope: one quantity, a list, or a range with or without `:COUNT`
/// ([`DEFAULT_TARGET_POINTS`] without), sorted and each once.
fn targets(v: &serde_json::Value) -> Result<Vec<f64>, InputError> {
    let field = Field::option("target");
    let many = match v {
        serde_json::Value::String(t) => t.contains("..") || t.contains(','),
        v => v.is_array(),
    };
    if many {
        envelope_values(v, DEFAULT_TARGET_POINTS, field, Dim::Length)
    } else {
        Ok(vec![quantity(v, field, Dim::Length)?])
    }
}

/// The masses of a control envelope: a list, or a range with or without `:COUNT` (`points`
/// masses without), sorted and each once.
pub(crate) fn masses(v: &serde_json::Value, points: usize) -> Result<Vec<f64>, InputError> {
    envelope_values(v, points, Field::param("mass"), Dim::Mass)
}

/// The values of one dimension of a control envelope (`field`, of `dim`): a list, or a range
/// with or without `:COUNT` (`points` values without), sorted and each once.
fn envelope_values(
    v: &serde_json::Value,
    points: usize,
    field: Field,
    dim: Dim,
) -> Result<Vec<f64>, InputError> {
    let mut m = match v.as_str() {
        Some(t) => {
            let t = t.trim();
            let full = if t.contains("..") && !t.contains(':') {
                format!("{t}:{}", points.max(2))
            } else {
                t.to_string()
            };
            parse_list(&full, dim).map_err(|c| InputError::unit(field, c))?
        }
        None => super::input::quantities(v, field, dim)?,
    };
    m.sort_by(f64::total_cmp);
    m.dedup();
    Ok(m)
}

/// The answer of a control request.
#[derive(Debug, Clone)]
pub struct ControlAnswer {
    /// The request answered.
    pub request: ControlRequest,
    /// The control result.
    pub result: ControlResult,
    /// The rule file of the answer (`control --out FILE.json`, read back by `simulate --rule`).
    pub file: RuleFile,
    /// The control-program report, when asked.
    pub report: Option<Report>,
    /// The same move switched by compare, when the task period forces the speed down.
    pub alternative: Option<CompareAlternative>,
}

impl ControlAnswer {
    /// The problem the answer was made on: where it came from, its fingerprint and what
    /// differs from the paper's.
    pub fn identity(&self) -> crate::problem::ProblemIdentity {
        self.request.problem.identity(&self.request.origin)
    }

    /// Whether the design lands every point within the tolerance under every limit.
    pub(crate) fn feasible(&self) -> bool {
        self.result.feasible
    }

    /// The JSON every door returns: the rule file's keys, then the results (and, for one
    /// constant lead per direction, the leads and the comparison with a speed table), with the
    /// warnings and the compare-switched alternative.
    pub fn json(&self) -> serde_json::Value {
        let mut v = match self.request.spec.rule {
            RuleKind::SpeedTable => control_json(&self.request.spec, &self.result, &self.file),
            RuleKind::ConstantLead => cycle_time_json(&self.request.spec, &self.result, &self.file),
        };
        v["results"]["warnings"] = serde_json::json!(self.warnings(&crate::spelling::Plain));
        v["results"]["notes"] = serde_json::json!(self.notes(&crate::spelling::Plain));
        v["results"]["compare_alternative"] = serde_json::json!(self.alternative);
        v
    }

    /// What the user should know about the answer, as `optimize` says it: the values outside
    /// the paper's studied ranges (the design, the masses, the machine), and when the task
    /// period forces the speed down, what compare switching would give.
    pub fn warnings(&self, spelling: &dyn crate::spelling::Spelling) -> Vec<String> {
        use crate::spelling::Describe;
        let spec = &self.request.spec;
        let r = &self.result;
        let mut out: Vec<String> = crate::optimize::robust::extrapolations(
            &self.request.problem,
            &r.best.design,
            spec.mass_range(),
        )
        .iter()
        .map(|a| a.describe(spelling))
        .collect();
        if self.request.forced(r) {
            let t = &spec.timing;
            let time = |x: f64| crate::units::format_quantity(x, Dim::Time);
            let len = |x: f64| crate::units::format_quantity(x, Dim::Length);
            let head = format!(
                "the {} task period forces the speed down: at {:.4} m/s (worst cycle time {:.4} s) the scan spreads the landing by ±{} of the ±{} tolerance",
                time(t.scan_time_s),
                r.limits.speed_m_s,
                r.worst_cycle_time_s(),
                len(r.limits.scan_spread_m),
                len(spec.tolerance_m),
            );
            let rest = match &self.alternative {
                Some(a) if a.feasible && a.worst_cycle_time_s < r.worst_cycle_time_s() => format!(
                    "; switched by compare ({}), which removes that spread, a short search ({} design evaluations) finds {:.4} m/s and a worst cycle time of {:.4} s ({:.0} % faster), and a faster task lies between the two: run with {} or a shorter {} for that design and its proof",
                    spelling.spell(crate::spelling::Setting::Value("switch_by", "compare")),
                    a.evaluations,
                    a.speed_m_s,
                    a.worst_cycle_time_s,
                    100.0 * (1.0 - a.worst_cycle_time_s / r.worst_cycle_time_s()),
                    spelling.spell(crate::spelling::Setting::Value("switch_by", "compare")),
                    spelling.spell(crate::spelling::Setting::Name("scan_time")),
                ),
                Some(a) => format!(
                    "; switched by compare a short search ({} design evaluations) found nothing faster ({:.4} s): the other limits set the speed there",
                    a.evaluations, a.worst_cycle_time_s
                ),
                None => String::new(),
            };
            out.push(format!("{head}{rest}"));
        }
        out
    }

    /// What else the user should know: how the peak moves with the braking position (the
    /// target), per direction, with the target range to check.
    pub fn notes(&self, spelling: &dyn crate::spelling::Spelling) -> Vec<String> {
        use crate::spelling::Describe;
        self.result
            .positions
            .iter()
            .map(|(d, p)| format!("{}: {}", d.name(), p.describe(spelling)))
            .collect()
    }

    /// The rule as an IEC 61131-3 Structured Text function block.
    pub fn structured_text(&self) -> String {
        structured_text(&self.file)
    }

    /// The design, the rule tables and the per-point results as CSV (the writer's message when
    /// it fails).
    pub fn csv(&self) -> Result<String, String> {
        control_csv(&self.request.spec, &self.result).map_err(|e| e.to_string())
    }

    /// The report's files (name, text), when one was asked.
    pub fn report_files(&self) -> Vec<(String, String)> {
        self.report
            .as_ref()
            .map_or_else(Vec::new, super::report::files)
    }

    /// Why no design lands every point (`None` when one does): the limits, and what would work
    /// at the closest design's speed (the largest scan time, the tolerance, compare switching).
    pub fn failure_message(&self, spelling: &dyn crate::spelling::Spelling) -> Option<String> {
        if self.feasible() {
            return None;
        }
        let spec = &self.request.spec;
        Some(format!(
            "no design lands every envelope point within ±{} under pmax {}: the closest is shown above; {}",
            crate::units::format_quantity(spec.tolerance_m, Dim::Length),
            crate::units::format_quantity(spec.pmax_pa, Dim::Pressure),
            crate::contract::control::switching_text(spec, &self.result, spelling)
        ))
    }
}

impl serde::Serialize for ControlAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.json().serialize(s)
    }
}

impl super::Answer for ControlAnswer {
    fn status(&self) -> super::ExitStatus {
        if self.feasible() {
            super::ExitStatus::Success
        } else {
            super::ExitStatus::Unmet
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::units::{parse_quantity, Dim};

    #[test]
    fn the_default_tolerance_text_is_the_kernels_default() {
        assert_eq!(
            parse_quantity(super::DEFAULT_TOLERANCE, Dim::Length).unwrap(),
            crate::metrics::DEFAULT_POSITIONING_TOLERANCE_M
        );
    }
}
