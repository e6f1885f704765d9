//! The rule file of `control --out FILE.json`, read back by `simulate --rule FILE.json`: the
//! design, the move (start, target, tolerance), the envelope it was proven for and one switch-off
//! table per direction. SI values in keys that carry the unit; a table entry with another key
//! (`leads_mm`) is an error, and so are leads or speeds no actuator of the stroke could have
//! (a file written in mm, not m).

use super::{check_tolerance, ControlResult, ControlSpec};
use crate::optimize::Design;
use crate::problem::{Direction, Field, InputError, Problem};
use crate::simulate::{Controller, SwitchBy, SwitchOffRule};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Version of the file layout.
pub const RULE_FILE_VERSION: u32 = 1;
/// Largest speed a table may name, m/s (far above any valve-controlled cylinder).
pub const MAX_TABLE_SPEED_M_S: f64 = 20.0;
/// Relative rounding allowed at the ends of the envelope's ranges (masses, the uncertainty box)
/// when judging whether a run lies inside them.
const INSIDE_SLACK: f64 = 1e-9;

/// The design of a rule file (the optimizer's `design` keys).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileDesign {
    pub opening_m: f64,
    pub response_time_s: f64,
    pub throttle_a_m2: Option<f64>,
    pub throttle_b_m2: Option<f64>,
    #[serde(default)]
    pub relief_pressure_pa: Option<f64>,
}

/// One direction's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRule {
    pub direction: Direction,
    pub target_m: f64,
    pub speeds_m_s: Vec<f64>,
    pub leads_m: Vec<f64>,
}

/// The envelope the rule was proven for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileEnvelope {
    pub mass_min_kg: f64,
    pub mass_max_kg: f64,
    pub directions: Vec<Direction>,
    /// The uncertainty box the rule was proven over (`control --uncertain`): parameter name →
    /// `[lo, hi]`, SI. Absent (and not written) without one.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub uncertain: BTreeMap<String, [f64; 2]>,
}

/// The controller the rule was proven for (`control --scan-time --io-delay --switch-by`).
/// Absent in files written before it was recorded: those were proven for the ideal controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileController {
    pub scan_time_s: f64,
    pub io_delay_s: f64,
    pub switch_by: SwitchBy,
}

impl Default for FileController {
    fn default() -> Self {
        Self::of(&Controller::IDEAL)
    }
}

impl FileController {
    pub fn of(c: &Controller) -> Self {
        Self {
            scan_time_s: c.scan_time_s,
            io_delay_s: c.io_delay_s,
            switch_by: c.switch_by,
        }
    }

    /// The controller at scan offset 0.
    pub fn controller(&self) -> Controller {
        Controller {
            scan_time_s: self.scan_time_s,
            io_delay_s: self.io_delay_s,
            scan_offset_s: 0.0,
            switch_by: self.switch_by,
        }
    }
}

/// What the rule was checked against: the physics, the scan offsets per point, the worst
/// landing error. Written for people and for the Structured Text's header; not needed to run
/// the rule.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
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
    pub stroke_margin_m: f64,
    /// The stop speed of the braking time (the rod is at rest below it), m/s.
    pub stop_speed_m_s: f64,
}

/// A rule file (the keys `simulate --rule` reads; the results beside them are for people and
/// scripts and are ignored on reading).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleFile {
    pub advisor_rule_version: u32,
    pub design: FileDesign,
    pub from_m: f64,
    pub target_m: f64,
    pub tolerance_m: f64,
    pub pmax_pa: f64,
    pub envelope: FileEnvelope,
    #[serde(default)]
    pub controller: FileController,
    #[serde(default)]
    pub proof: FileProof,
    pub rules: Vec<FileRule>,
}

fn bad(field: &str, message: String) -> InputError {
    InputError::bad(Field::key(field), message)
}

/// An error about key `field` of rule file `origin`.
fn bad_key(origin: &str, field: &str, message: String) -> InputError {
    bad(field, message).in_file(origin, None)
}

impl RuleFile {
    /// The rule file of a `control` answer for `base`.
    pub fn of(base: &Problem, spec: &ControlSpec, r: &ControlResult) -> Self {
        let d = &r.best.design;
        let (lo, hi) = spec.mass_range();
        Self {
            advisor_rule_version: RULE_FILE_VERSION,
            design: FileDesign {
                opening_m: d.opening_m,
                response_time_s: d.response_time_s,
                throttle_a_m2: d.throttle_a_m2,
                throttle_b_m2: d.throttle_b_m2,
                relief_pressure_pa: d.relief_pressure_pa,
            },
            from_m: spec.from_m,
            target_m: spec.target_m,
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
            proof: FileProof {
                physics: r.physics.iter().map(|p| p.name().to_string()).collect(),
                scan_offsets: r.offsets(),
                worst_error_m: r.worst_error_m(),
                feasible: r.feasible,
                worst_cycle_time_s: r.worst_cycle_time_s(),
                stroke_m: base.params.stroke,
                stroke_margin_m: spec.stroke_margin_m,
                stop_speed_m_s: base.params.stop_speed,
            },
            rules: r
                .best
                .rules
                .iter()
                .map(|(direction, rule)| FileRule {
                    direction: *direction,
                    target_m: rule.target_m,
                    speeds_m_s: rule.speeds_m_s.clone(),
                    leads_m: rule.leads_m.clone(),
                })
                .collect(),
        }
    }

    /// Read and check a rule file; `origin` names it in messages.
    pub fn parse(text: &str, origin: &str) -> Result<Self, InputError> {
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
        f.consistent()
            .map_err(|(key, message)| bad_key(origin, &key, message))?;
        Ok(f)
    }

    /// The move's start and target in `direction`.
    pub fn move_of(&self, direction: Direction) -> (f64, f64) {
        let forward = if self.target_m > self.from_m {
            Direction::Extend
        } else {
            Direction::Retract
        };
        if direction == forward {
            (self.from_m, self.target_m)
        } else {
            (self.target_m, self.from_m)
        }
    }

    /// Whether the design, the move, the envelope, the controller and the tables agree: the
    /// key that does not and why.
    fn consistent(&self) -> Result<(), (String, String)> {
        let key = |k: &str, m: String| Err((k.to_string(), m));
        for (k, x) in [("from_m", self.from_m), ("target_m", self.target_m)] {
            if !(x.is_finite() && x > 0.0 && x < 1e3) {
                return key(k, format!("{x} m must be a position from the cap end, > 0"));
            }
        }
        if self.from_m == self.target_m {
            return key("target_m", "equals from_m: nothing to move".into());
        }
        // The tolerance's one range (control's): at rtol 1e-6, where the file was proven.
        check_tolerance(self.tolerance_m, Some(self.target_m - self.from_m), 1e-6)
            .or_else(|m| key("tolerance_m", m))?;
        if !(self.pmax_pa > 0.0 && self.pmax_pa.is_finite()) {
            return key("pmax_pa", format!("{} Pa must be > 0", self.pmax_pa));
        }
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
    pub fn design(&self) -> Design {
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

    /// Whether a run of problem `p` lies inside the proven envelope: its mass, direction and
    /// the values of the uncertain parameters (within the box, to rounding).
    pub fn inside(&self, p: &Problem) -> bool {
        let e = &self.envelope;
        let within = |v: f64, lo: f64, hi: f64| {
            let slack = INSIDE_SLACK * lo.abs().max(hi.abs());
            v >= lo - slack && v <= hi + slack
        };
        within(p.params.mass, e.mass_min_kg, e.mass_max_kg)
            && e.directions.contains(&p.direction)
            && e.uncertain
                .iter()
                .all(|(name, [lo, hi])| p.get(name).is_some_and(|v| within(v, *lo, *hi)))
    }
}
