//! The rule file of `control --out FILE.json`, read back by `simulate --rule FILE.json`: the
//! problem it was made on (its canonical parameter set, fingerprint and differences from the
//! paper's: [`crate::problem::identity`]), the design, the move (start, target, tolerance, pmax,
//! and the proven target range `target_range_m` when `control` was given one), the envelope it
//! was proven for, the controller, the proof and one switch-off table per
//! direction. SI values in keys that carry the unit; a table entry with another key
//! (`leads_mm`) is an error, and so are leads or speeds no actuator of the stroke could have
//! (a file written in mm, not m).
//!
//! **The seal.** What was proven is sealed when the file is written: `seal` holds one SHA-256
//! per part (problem, design, move, envelope, controller, proof, rules) of the part's JSON as
//! written. Reading a file recomputes them; a part that no longer matches its digest was edited
//! after `control` proved it, and the file is refused naming the part (exit 2): a claim the
//! file makes about itself (feasible, the worst error, the envelope's masses, the scan time) is
//! only believed as `control` wrote it. `controller` and `proof` are required, and the
//! uncertainty box is checked as `--uncertain` is (`Uncertain::spanning`).

use super::{check_tolerance, ControlResult, ControlSpec};
use crate::digest::sha256_hex;
use crate::optimize::{throttle_statement, Design, Uncertain, Var};
use crate::problem::identity::{Canonical, Difference};
use crate::problem::{Direction, Field, InputError, Physics, Problem};
use crate::simulate::{Controller, SwitchBy, SwitchOffRule};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Version of the file layout: 2 carries the problem and the seal.
pub const RULE_FILE_VERSION: u32 = 2;
/// Largest speed a table may name, m/s (far above any valve-controlled cylinder).
pub(crate) const MAX_TABLE_SPEED_M_S: f64 = 20.0;
/// Relative rounding allowed at the ends of the envelope's ranges (masses, the uncertainty box)
/// when judging whether a run lies inside them.
pub(crate) const INSIDE_SLACK: f64 = 1e-9;

/// The problem a rule was made on: where it came from, its fingerprint, what differs from the
/// paper's, and the canonical parameter set that rebuilds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileProblem {
    /// Where the problem came from (`paper.toml`, a file's path).
    pub origin: String,
    /// Hash of the problem's values: two answers with one fingerprint ran the same problem.
    pub fingerprint: String,
    /// Each parameter whose value differs from the paper's: `name`, `value`, `other` (the paper's), SI.
    pub differs_from_paper: Vec<Difference>,
    /// Every numeric parameter's value, SI (null: absent).
    pub parameters: BTreeMap<String, Option<f64>>,
    /// Every choice's value, by name.
    pub choices: BTreeMap<String, String>,
}

impl FileProblem {
    /// The problem `p` (read from `origin`) as a rule file carries it.
    pub fn of(p: &Problem, origin: &str) -> Self {
        let id = p.identity(origin);
        let Canonical {
            parameters,
            choices,
        } = p.canonical();
        Self {
            origin: id.origin,
            fingerprint: id.fingerprint,
            differs_from_paper: id.differs_from_paper,
            parameters,
            choices,
        }
    }

    /// The problem it describes (each value checked as a problem file's is).
    pub fn problem(&self) -> Result<Problem, InputError> {
        Problem::from_canonical(
            &Canonical {
                parameters: self.parameters.clone(),
                choices: self.choices.clone(),
            },
            "problem",
        )
    }
}

/// One digest per proven part of a rule file (see the module's header); empty before
/// [`RuleFile::sealed`] sets it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seal {
    /// SHA-256 of the `problem` part.
    pub problem: String,
    /// SHA-256 of the `design` part.
    pub design: String,
    /// SHA-256 of the `move` part.
    #[serde(rename = "move")]
    pub move_: String,
    /// SHA-256 of the `envelope` part.
    pub envelope: String,
    /// SHA-256 of the `controller` part.
    pub controller: String,
    /// SHA-256 of the `proof` part.
    pub proof: String,
    /// SHA-256 of the `rules` part.
    pub rules: String,
}

/// The move of a rule file as its seal covers it: start, target, tolerance and pmax, and the
/// target range (absent for one target, so that a one-target file's seal covers the same
/// fields as a file written without this key).
#[derive(Serialize)]
struct SealedMove {
    from_m: f64,
    target_m: f64,
    tolerance_m: f64,
    pmax_pa: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    target_range_m: Option<[f64; 2]>,
}

/// The design of a rule file (the optimizer's `design` keys), and the top of each throttle's
/// search box when it was free (so that a throttle there is stated as every output states it:
/// [`crate::optimize::throttle_statement`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileDesign {
    /// The spool's opening, m.
    pub opening_m: f64,
    /// The valve's response time t_sp (0: an instant spool), s.
    pub response_time_s: f64,
    /// Throttle area on port A (null: none), m².
    pub throttle_a_m2: Option<f64>,
    /// Throttle area on port B (null: none), m².
    pub throttle_b_m2: Option<f64>,
    /// The relief valve's setting (null: none), Pa.
    pub relief_pressure_pa: Option<f64>,
    /// The top of throttle A's search box, when the design sits on it, m².
    pub throttle_a_box_top_m2: Option<f64>,
    /// The top of throttle B's search box, when the design sits on it, m².
    pub throttle_b_box_top_m2: Option<f64>,
}

impl FileDesign {
    /// Throttles A and B as every output states them.
    pub(crate) fn throttle_statements(&self) -> [String; 2] {
        [
            throttle_statement(self.throttle_a_m2, self.throttle_a_box_top_m2),
            throttle_statement(self.throttle_b_m2, self.throttle_b_box_top_m2),
        ]
    }
}

/// One direction's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRule {
    /// The stroke: `extend` or `retract`.
    pub direction: Direction,
    /// The target, m.
    pub target_m: f64,
    /// The table's speeds, ascending, m/s.
    pub speeds_m_s: Vec<f64>,
    /// The lead at each speed, m.
    pub leads_m: Vec<f64>,
}

/// The envelope the rule was proven for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileEnvelope {
    /// The lightest mass, kg.
    pub mass_min_kg: f64,
    /// The heaviest mass, kg.
    pub mass_max_kg: f64,
    /// The strokes: `extend`, `retract`.
    pub directions: Vec<Direction>,
    /// The uncertainty box the rule was proven over (`control --uncertain`): parameter name →
    /// `[lo, hi]`, SI. Absent (and not written) without one.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub uncertain: BTreeMap<String, [f64; 2]>,
}

/// The controller the rule was proven for (`control --scan-time --io-delay --switch-by`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileController {
    /// The PLC task's cycle, s.
    pub scan_time_s: f64,
    /// Input filtering plus output delay, from the decision to the valve's falling edge, s.
    pub io_delay_s: f64,
    /// `scan` (the task decides) or `compare` (a compare output switches at the position).
    pub switch_by: SwitchBy,
}

impl FileController {
    /// The controller as the rule file writes it.
    pub fn of(c: &Controller) -> Self {
        Self {
            scan_time_s: c.scan_time_s,
            io_delay_s: c.io_delay_s,
            switch_by: c.switch_by,
        }
    }

    /// The controller at scan offset 0.
    pub(crate) fn controller(&self) -> Controller {
        Controller {
            scan_time_s: self.scan_time_s,
            io_delay_s: self.io_delay_s,
            scan_offset_s: 0.0,
            switch_by: self.switch_by,
        }
    }
}

/// What the rule was checked against: the physics, the scan offsets per point, the worst
/// landing error, whether every check passed. Sealed with the rest: the Structured Text's header
/// and a replay's verdict quote it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileProof {
    /// The physics every point was checked under (`paper`, `realistic`).
    pub physics: Vec<String>,
    /// Scan offsets run per point (1 without a scan time).
    pub scan_offsets: usize,
    /// Largest |final position − target| over the checks, m.
    pub worst_error_m: f64,
    /// Whether every check met the tolerance and pmax.
    pub feasible: bool,
    /// Worst cycle time over the checks, s.
    pub worst_cycle_time_s: f64,
    /// The problem's stroke and the stroke margin the rule kept, m.
    pub stroke_m: f64,
    /// Distance left to the nearer end of the stroke at rest, m.
    pub stroke_margin_m: f64,
    /// The stop speed of the braking time (the rod is at rest below it), m/s.
    pub stop_speed_m_s: f64,
}

/// A rule file (the keys `simulate --rule` reads; the results beside them are for people and
/// scripts and are ignored on reading).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleFile {
    /// The rule file's format version.
    pub advisor_rule_version: u32,
    /// The problem it was proven for.
    pub problem: FileProblem,
    /// The valve settings.
    pub design: FileDesign,
    /// The move's start, from the cap end, m.
    pub from_m: f64,
    /// The move's target (for a target range, the end farthest from the start: the tables'
    /// target and a replay's default).
    pub target_m: f64,
    /// The proven target range `[nearest, farthest]` from the cap end, m (`control --target
    /// A..B`; absent for one target): every target in it is proven, and the return move from
    /// every one of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_range_m: Option<[f64; 2]>,
    /// The allowed landing error (±), m.
    pub tolerance_m: f64,
    /// The pressure limit, Pa.
    pub pmax_pa: f64,
    /// What the rule holds over: the mass range and the directions.
    pub envelope: FileEnvelope,
    /// The controller it was proven for.
    pub controller: FileController,
    /// What was proven.
    pub proof: FileProof,
    /// One table per direction.
    pub rules: Vec<FileRule>,
    /// SHA-256 of each part (`problem`, `design`, `move`, `envelope`, `controller`, `proof`, `rules`): an edited file is refused.
    pub seal: Seal,
}

fn bad(field: &str, message: String) -> InputError {
    InputError::bad(Field::key(field), message)
}

/// An error about key `field` of rule file `origin`.
fn bad_key(origin: &str, field: &str, message: String) -> InputError {
    bad(field, message).in_file(origin, None)
}

/// The digest of one part of a rule file: its JSON, tagged with the layout's version and the
/// part's name.
fn digest<T: Serialize>(part: &str, value: &T) -> String {
    let json = serde_json::to_string(value).unwrap_or_default();
    sha256_hex(&format!(
        "advisor rule file {RULE_FILE_VERSION} {part}: {json}"
    ))
}

impl RuleFile {
    /// The rule file of a `control` answer for `base` (read from `origin`), sealed.
    pub(crate) fn of(base: &Problem, origin: &str, spec: &ControlSpec, r: &ControlResult) -> Self {
        let proof = FileProof {
            physics: r.physics.iter().map(|p| p.name().to_string()).collect(),
            scan_offsets: r.offsets(),
            worst_error_m: r.worst_error_m(),
            feasible: r.feasible,
            worst_cycle_time_s: r.worst_cycle_time_s(),
            stroke_m: base.params.stroke,
            stroke_margin_m: spec.stroke_margin_m,
            stop_speed_m_s: base.params.stop_speed,
        };
        Self::new(base, origin, spec, &r.best.design, &r.best.rules, proof)
    }

    /// The sealed rule file of `design` and its `rules` for the question `spec` on `base` (read
    /// from `origin`), proven as `proof` says.
    pub fn new(
        base: &Problem,
        origin: &str,
        spec: &ControlSpec,
        d: &Design,
        rules: &[(Direction, SwitchOffRule)],
        proof: FileProof,
    ) -> Self {
        let (lo, hi) = spec.mass_range();
        Self {
            advisor_rule_version: RULE_FILE_VERSION,
            problem: FileProblem::of(base, origin),
            design: FileDesign {
                opening_m: d.opening_m,
                response_time_s: d.response_time_s,
                throttle_a_m2: d.throttle_a_m2,
                throttle_b_m2: d.throttle_b_m2,
                relief_pressure_pa: d.relief_pressure_pa,
                throttle_a_box_top_m2: spec.space.box_top(Var::ThrottleA),
                throttle_b_box_top_m2: spec.space.box_top(Var::ThrottleB),
            },
            from_m: spec.from_m,
            target_m: spec.target_m(),
            target_range_m: spec.has_target_range().then(|| {
                let (lo, hi) = spec.target_range();
                [lo, hi]
            }),
            tolerance_m: spec.tolerance_m,
            pmax_pa: spec.pmax_pa,
            envelope: FileEnvelope {
                mass_min_kg: lo,
                mass_max_kg: hi,
                directions: spec.directions.clone(),
                uncertain: spec
                    .uncertain
                    .iter()
                    .map(|u| (u.name.clone(), [u.lo, u.hi]))
                    .collect(),
            },
            controller: FileController::of(&spec.timing),
            proof,
            rules: rules
                .iter()
                .map(|(direction, rule)| FileRule {
                    direction: *direction,
                    target_m: rule.target_m,
                    speeds_m_s: rule.speeds_m_s.clone(),
                    leads_m: rule.leads_m.clone(),
                })
                .collect(),
            seal: Seal::default(),
        }
        .sealed()
    }

    /// The seal of the file's parts as they are now.
    pub(crate) fn compute_seal(&self) -> Seal {
        Seal {
            problem: digest("problem", &self.problem),
            design: digest("design", &self.design),
            move_: digest(
                "move",
                &SealedMove {
                    from_m: self.from_m,
                    target_m: self.target_m,
                    tolerance_m: self.tolerance_m,
                    pmax_pa: self.pmax_pa,
                    target_range_m: self.target_range_m,
                },
            ),
            envelope: digest("envelope", &self.envelope),
            controller: digest("controller", &self.controller),
            proof: digest("proof", &self.proof),
            rules: digest("rules", &self.rules),
        }
    }

    /// The file with its seal set to its parts as they are (what `control` writes).
    pub fn sealed(mut self) -> Self {
        self.seal = self.compute_seal();
        self
    }

    /// The parts whose content no longer matches the seal.
    pub(crate) fn unsealed_parts(&self) -> Vec<&'static str> {
        let now = self.compute_seal();
        let s = &self.seal;
        [
            ("problem", now.problem == s.problem),
            ("design", now.design == s.design),
            ("move", now.move_ == s.move_),
            ("envelope", now.envelope == s.envelope),
            ("controller", now.controller == s.controller),
            ("proof", now.proof == s.proof),
            ("rules", now.rules == s.rules),
        ]
        .into_iter()
        .filter(|(_, same)| !same)
        .map(|(part, _)| part)
        .collect()
    }

    /// Read and check a rule file; `origin` names it in messages.
    pub(crate) fn parse(text: &str, origin: &str) -> Result<Self, InputError> {
        let f: RuleFile = crate::limits::json_as(text).map_err(|e| {
            bad(
                origin,
                format!("not a rule file of `advisor control --out`: {e}"),
            )
        })?;
        if f.advisor_rule_version != RULE_FILE_VERSION {
            return Err(bad_key(
                origin,
                "advisor_rule_version",
                format!(
                    "{} is not a version this advisor reads ({RULE_FILE_VERSION})",
                    f.advisor_rule_version
                ),
            ));
        }
        for (i, r) in f.rules.iter().enumerate() {
            f.table(i, r).map_err(|e| match e {
                e @ InputError::BadValue { .. } => e.in_file(origin, None),
                other => other,
            })?;
        }
        if f.rules.is_empty() {
            return Err(bad_key(origin, "rules", "has no table".into()));
        }
        let problem = f.problem.problem().map_err(|e| e.in_file(origin, None))?;
        f.consistent(&problem)
            .map_err(|(key, message)| bad_key(origin, &key, message))?;
        f.uncertain(&problem).map_err(|e| e.in_file(origin, None))?;
        let edited = f.unsealed_parts();
        if !edited.is_empty() {
            return Err(bad_key(
                origin,
                "seal",
                format!(
                    "{} no longer match{} the seal advisor control wrote: the file was changed after its proof, so what it claims was not proven; run advisor control again for another rule",
                    join_words(&edited),
                    if edited.len() == 1 { "es" } else { "" },
                ),
            ));
        }
        Ok(f)
    }

    /// The uncertainty box as the runs it covers: each span checked as `--uncertain` checks
    /// one, about the value in the file's problem.
    pub(crate) fn uncertain(&self, problem: &Problem) -> Result<Vec<Uncertain>, InputError> {
        self.envelope
            .uncertain
            .iter()
            .map(|(name, [lo, hi])| {
                Uncertain::spanning(
                    name,
                    *lo,
                    *hi,
                    problem,
                    Field::key(format!("envelope.uncertain.{name}")),
                )
            })
            .collect()
    }

    /// The direction of the move `from → target`.
    pub(crate) fn forward(&self) -> Direction {
        if self.target_m > self.from_m {
            Direction::Extend
        } else {
            Direction::Retract
        }
    }

    /// The move's start and target in `direction`.
    pub(crate) fn move_of(&self, direction: Direction) -> (f64, f64) {
        if direction == self.forward() {
            (self.from_m, self.target_m)
        } else {
            (self.target_m, self.from_m)
        }
    }

    /// The proven targets `[nearest, farthest]` from the cap end, m: the range, or the one
    /// target at both ends.
    pub(crate) fn targets(&self) -> [f64; 2] {
        self.target_range_m
            .unwrap_or([self.target_m, self.target_m])
    }

    /// The proven starts and targets of the move in `direction`, each `[lo, hi]` from the cap
    /// end: from the start to every proven target, and back from every one of them.
    pub(crate) fn proven_move(&self, direction: Direction) -> ([f64; 2], [f64; 2]) {
        let from = [self.from_m, self.from_m];
        if direction == self.forward() {
            (from, self.targets())
        } else {
            (self.targets(), from)
        }
    }

    /// Whether the problem, the design, the move, the envelope, the controller, the proof and
    /// the tables agree: the key that does not and why.
    fn consistent(&self, problem: &Problem) -> Result<(), (String, String)> {
        let key = |k: &str, m: String| Err((k.to_string(), m));
        let stroke = problem.params.stroke;
        for (k, x) in [("from_m", self.from_m), ("target_m", self.target_m)] {
            if !(x.is_finite() && x > 0.0 && x < stroke) {
                return key(
                    k,
                    format!("{x} m must be a position inside the problem's stroke (0, {stroke} m)"),
                );
            }
        }
        self.consistent_proof(problem)?;
        if self.from_m == self.target_m {
            return key("target_m", "equals from_m: nothing to move".into());
        }
        self.consistent_range(stroke)?;
        // The tolerance's one range (control's), against the shortest move: at rtol 1e-6, where
        // the file was proven.
        let nearest = self
            .targets()
            .map(|t| t - self.from_m)
            .into_iter()
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap_or(self.target_m - self.from_m);
        check_tolerance(self.tolerance_m, Some(nearest), 1e-6)
            .or_else(|m| key("tolerance_m", m))?;
        if !(self.pmax_pa > 0.0 && self.pmax_pa.is_finite()) {
            return key("pmax_pa", format!("{} Pa must be > 0", self.pmax_pa));
        }
        self.consistent_envelope()?;
        let d = &self.design;
        if !(d.opening_m > 0.0 && d.opening_m.is_finite()) {
            return key("design.opening_m", format!("{} m must be > 0", d.opening_m));
        }
        if !(d.response_time_s >= 0.0 && d.response_time_s.is_finite()) {
            return key(
                "design.response_time_s",
                format!("{} s must be >= 0", d.response_time_s),
            );
        }
        self.controller
            .controller()
            .validate()
            .or_else(|err| match err {
                InputError::BadValue { field, message, .. } => key(
                    &format!("controller.{}_s", field.name().unwrap_or_default()),
                    message,
                ),
                other => key("controller", other.to_string()),
            })?;
        self.consistent_rules()
    }

    /// The proof: the file's problem's stroke and stop speed, the physics named, a worst
    /// error and scan offsets a proof records.
    fn consistent_proof(&self, problem: &Problem) -> Result<(), (String, String)> {
        let key = |k: &str, m: String| Err((k.to_string(), m));
        let stroke = problem.params.stroke;
        let p = &self.proof;
        if p.stroke_m != stroke {
            return key(
                "proof.stroke_m",
                format!(
                    "{} m is not the stroke of the file's problem ({stroke} m)",
                    p.stroke_m
                ),
            );
        }
        if p.stop_speed_m_s != problem.params.stop_speed {
            return key(
                "proof.stop_speed_m_s",
                format!(
                    "{} m/s is not the stop speed of the file's problem ({} m/s)",
                    p.stop_speed_m_s, problem.params.stop_speed
                ),
            );
        }
        if p.physics.is_empty() {
            return key("proof.physics", "names no physics".into());
        }
        if let Some(bad) = p.physics.iter().find(|n| Physics::from_name(n).is_none()) {
            return key(
                "proof.physics",
                format!("{bad:?} is not a physics of this advisor (paper, realistic)"),
            );
        }
        if !(p.worst_error_m >= 0.0 && p.worst_error_m.is_finite()) || p.scan_offsets == 0 {
            return key(
                "proof",
                "a worst error >= 0 and at least one scan offset are what a proof records".into(),
            );
        }
        Ok(())
    }

    /// The target range: inside the stroke, its ends in order, on the target's side of the
    /// start and ending at the target (the end farthest from the start).
    fn consistent_range(&self, stroke: f64) -> Result<(), (String, String)> {
        let Some([lo, hi]) = self.target_range_m else {
            return Ok(());
        };
        let k = "target_range_m";
        let len = |x: f64| format!("{x} m");
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi < stroke && lo < hi) {
            return Err((
                k.into(),
                format!(
                    "[{}, {}] must be two positions inside the problem's stroke (0, {stroke} m), the nearer first",
                    len(lo),
                    len(hi)
                ),
            ));
        }
        let far = if self.forward() == Direction::Extend {
            hi
        } else {
            lo
        };
        if (lo - self.from_m) * (hi - self.from_m) <= 0.0 || far != self.target_m {
            return Err((
                k.into(),
                format!(
                    "[{}, {}] must lie on one side of from_m {} and end at target_m {} (the target farthest from the start)",
                    len(lo),
                    len(hi),
                    len(self.from_m),
                    len(self.target_m)
                ),
            ));
        }
        Ok(())
    }

    /// The envelope: masses > 0, the lightest not above the heaviest, a direction at least.
    fn consistent_envelope(&self) -> Result<(), (String, String)> {
        let key = |k: &str, m: String| Err((k.to_string(), m));
        let e = &self.envelope;
        for (k, m) in [
            ("envelope.mass_min_kg", e.mass_min_kg),
            ("envelope.mass_max_kg", e.mass_max_kg),
        ] {
            if !(m > 0.0 && m.is_finite()) {
                return key(k, format!("{m} kg must be a mass > 0"));
            }
        }
        if e.mass_min_kg > e.mass_max_kg {
            return key(
                "envelope.mass_min_kg",
                format!(
                    "{} kg is above envelope.mass_max_kg {} kg",
                    e.mass_min_kg, e.mass_max_kg
                ),
            );
        }
        if e.directions.is_empty() {
            return key("envelope.directions", "names no direction".into());
        }
        Ok(())
    }

    /// The tables: one per direction, each for the target of its direction's move.
    fn consistent_rules(&self) -> Result<(), (String, String)> {
        let key = |k: &str, m: String| Err((k.to_string(), m));
        for (i, r) in self.rules.iter().enumerate() {
            if let Some(j) = self.rules[..i]
                .iter()
                .position(|o| o.direction == r.direction)
            {
                return key(
                    "rules",
                    format!(
                        "rules[{j}] and rules[{i}] are both tables for {}: one table per direction",
                        r.direction.name()
                    ),
                );
            }
            let (_, target) = self.move_of(r.direction);
            if r.target_m != target {
                return key(
                    &format!("rules[{i}].target_m"),
                    format!(
                        "{} m is not the target of the {} move ({} m, from from_m and target_m)",
                        r.target_m,
                        r.direction.name(),
                        target
                    ),
                );
            }
        }
        Ok(())
    }

    fn table(&self, i: usize, r: &FileRule) -> Result<SwitchOffRule, InputError> {
        let field = format!("rules[{i}] ({})", r.direction.name());
        if let Some(v) = r.speeds_m_s.iter().find(|v| v.abs() > MAX_TABLE_SPEED_M_S) {
            return Err(bad(
                &field,
                format!(
                    "speed {v} m/s is beyond {MAX_TABLE_SPEED_M_S} m/s: are the speeds in m/s?"
                ),
            ));
        }
        if let Some(l) = r.leads_m.iter().find(|l| l.abs() >= 1.0) {
            return Err(bad(
                &field,
                format!("lead {l} m is longer than any stroke it could serve: are the leads in m?"),
            ));
        }
        SwitchOffRule::new(r.target_m, r.speeds_m_s.clone(), r.leads_m.clone(), &field)
    }

    /// The table for `direction`.
    pub fn rule(&self, direction: Direction) -> Result<SwitchOffRule, InputError> {
        let (i, r) = self
            .rules
            .iter()
            .enumerate()
            .find(|(_, r)| r.direction == direction)
            .ok_or_else(|| {
                bad(
                    "direction",
                    format!("the rule file has no table for {}", direction.name()),
                )
            })?;
        self.table(i, r)
    }

    /// The design it carries.
    pub(crate) fn design(&self) -> Design {
        Design {
            opening_m: self.design.opening_m,
            response_time_s: self.design.response_time_s,
            throttle_a_m2: self.design.throttle_a_m2,
            throttle_b_m2: self.design.throttle_b_m2,
            relief_pressure_pa: self.design.relief_pressure_pa,
        }
    }

    /// Apply the design and the move in `direction` (start position, direction) to `base`;
    /// the target of that move.
    pub fn apply(
        &self,
        base: &Problem,
        direction: Direction,
    ) -> Result<(Problem, f64), InputError> {
        let mut p = self.design().apply(base);
        let (start, target) = self.move_of(direction);
        p.direction = direction;
        p.set_value("initial_position", Some(start))?;
        p.params.switch_off_position = None;
        Ok((p, target))
    }
}

/// `a`, `a and b`, `a, b and c`.
pub(crate) fn join_words(words: &[&str]) -> String {
    match words {
        [] => String::new(),
        [one] => one.to_string(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// Whether `v` lies within `lo..hi`, to the rounding of the range's ends.
pub(crate) fn within(v: f64, lo: f64, hi: f64) -> bool {
    let slack = INSIDE_SLACK * lo.abs().max(hi.abs());
    v >= lo - slack && v <= hi + slack
}
