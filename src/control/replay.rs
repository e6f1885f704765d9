//! A run under a rule file judged against what the file proves (`simulate --rule`): where it
//! landed against the tolerance, its peak against pmax, and every way in which the run lies
//! outside what was proven ([`Outside`]): another machine (replayed there by request), another
//! design, a mass, direction, uncertain value, target or start outside the envelope (the proven
//! target range, and the return move's starts in it, when the file has one), a
//! switch-off speed beyond the table, a controller whose delays the proof did not cover, or a
//! proof that did not meet its own limits. The verdict ([`RuleVerdict`]) says in words which
//! quantity is outside; a run outside the tolerance or what was proven does not meet the rule
//! (`RuleVerdict::met`: exit status 1 at every door).
//!
//! **The controller.** The proof covers every delay from the rule's decision to the valve's
//! falling edge in `[D, D + T]` (I/O delay `D`, task period `T`; `D` alone when switching by
//! compare). A replay's controller is inside when its own interval `[D', D' + T']` lies within
//! that one and it switches the same way: a faster task with the same I/O delay is inside.

use super::rule_file::{within, FileController, FileEnvelope, RuleFile};
use super::SPEED_RESOLUTION_M_S;
use crate::problem::identity::Difference;
use crate::problem::{Direction, Problem};
use crate::simulate::{Controller, SimError, Simulation, SwitchBy, SwitchOffRule};
use crate::spelling::{Describe, Spelling};
use crate::units::{format_quantity, Dim};
use serde::Serialize;

/// One way a run lies outside what its rule file proves.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OutsideKind {
    /// The run's machine is not the rule's (a deliberate replay on another problem).
    Machine {
        /// The problem fingerprint the rule was proven for.
        rule_fingerprint: String,
        /// The run's problem fingerprint.
        run_fingerprint: String,
        /// Each parameter or choice whose value differs between the two problems.
        differences: Vec<Difference>,
    },
    /// The design differs from the rule's.
    Design {
        /// Each design setting that differs from the rule's.
        differences: Vec<Difference>,
    },
    /// The mass lies outside the rule's mass range.
    Mass {
        /// The run's moving mass, kg.
        mass_kg: f64,
        /// The rule's mass range `[lo, hi]`, kg.
        proven_kg: [f64; 2],
    },
    /// The direction is not one the rule was proven for.
    Direction {
        /// The run's direction.
        direction: Direction,
        /// The directions the rule was proven for.
        proven: Vec<Direction>,
    },
    /// An uncertain parameter outside its proven span.
    Uncertain {
        /// The uncertain parameter's name.
        name: String,
        /// The run's value, SI.
        value: f64,
        /// The rule's box `[lo, hi]` for it, SI.
        proven: [f64; 2],
    },
    /// The speed at the decision beyond the table's speeds.
    Speed {
        /// The run's switch-off speed, m/s.
        speed_m_s: f64,
        /// The rule's table speed range `[lo, hi]`, m/s.
        proven_m_s: [f64; 2],
    },
    /// The controller's delays from the decision to the valve beyond the proven ones.
    Timing {
        /// The run's PLC task cycle, s.
        scan_time_s: f64,
        /// The run's input filtering plus output delay, s.
        io_delay_s: f64,
        /// The scan time the rule was proven for, s.
        proven_scan_time_s: f64,
        /// The I/O delay the rule was proven for, s.
        proven_io_delay_s: f64,
    },
    /// The run switches by another mechanism than the rule was proven for.
    SwitchBy {
        /// The run's switching: `scan` or `compare`.
        switch_by: SwitchBy,
        /// The switching the rule was proven for.
        proven: SwitchBy,
    },
    /// The target outside the proven ones (`[lo, hi]`, one target at both ends).
    Target {
        /// The run's target, from the cap end, m.
        target_m: f64,
        /// The rule's target range `[lo, hi]`, m.
        proven_m: [f64; 2],
    },
    /// The start outside the proven ones (`[lo, hi]`: the return move's are the target range).
    Start {
        /// The run's start of the move, m.
        start_m: f64,
        /// The rule's start range `[lo, hi]`, m.
        proven_m: [f64; 2],
    },
    /// The file's own proof did not meet its limits.
    ProofFailed {
        /// The worst landing error over the proof, m.
        worst_error_m: f64,
    },
}

/// [`OutsideKind`] with its sentence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outside {
    /// Which way the run lies outside, with the run's value and the rule's.
    #[serde(flatten)]
    pub kind: OutsideKind,
    /// The same as a sentence.
    pub text: String,
}

impl From<OutsideKind> for Outside {
    fn from(kind: OutsideKind) -> Self {
        let text = kind.sentence();
        Self { kind, text }
    }
}

/// `lo .. hi` of quantities of `dim`.
fn span(ends: [f64; 2], dim: Dim) -> String {
    format!(
        "{} .. {}",
        format_quantity(ends[0], dim),
        format_quantity(ends[1], dim)
    )
}

/// `above` or `below` the span.
fn side(v: f64, ends: [f64; 2]) -> &'static str {
    if v > ends[1] {
        "above"
    } else {
        "below"
    }
}

fn list(differences: &[Difference], other: &str) -> String {
    differences
        .iter()
        .map(|d| d.text(other))
        .collect::<Vec<_>>()
        .join(", ")
}

/// An uncertain parameter's value outside the proven span, in words.
fn uncertain_sentence(name: &str, value: f64, proven: [f64; 2]) -> String {
    let dim = crate::params::spec(name).map_or(Dim::Dimensionless, |s| s.dim);
    format!(
        "{name} {} {} the proven {}",
        format_quantity(value, dim),
        side(value, proven),
        span(proven, dim)
    )
}

/// A position (`what`: target or start) outside the proven one or range, in words.
fn position_sentence(what: &str, x: f64, proven: [f64; 2]) -> String {
    let len = |x: f64| format_quantity(x, Dim::Length);
    if proven[0] == proven[1] {
        format!(
            "{what} {} is not the proven {what} {}",
            len(x),
            len(proven[0])
        )
    } else {
        format!(
            "{what} {} {} the proven {what}s {}",
            len(x),
            side(x, proven),
            span(proven, Dim::Length)
        )
    }
}

/// A controller's timing (`[task period, I/O delay]`) outside the proven one, in words: when
/// each closes the valve after the crossing.
fn timing_sentence([scan, delay]: [f64; 2], [proven_scan, proven_delay]: [f64; 2]) -> String {
    let time = |x: f64| format_quantity(x, Dim::Time);
    format!(
        "controller: a {} task period with a {} I/O delay closes the valve {} .. {} after the crossing, the proof covers {} .. {} (a {} task, {} I/O delay)",
        time(scan),
        time(delay),
        time(delay),
        time(delay + scan),
        time(proven_delay),
        time(proven_delay + proven_scan),
        time(proven_scan),
        time(proven_delay)
    )
}

impl OutsideKind {
    /// The quantity outside, in words.
    pub(crate) fn sentence(&self) -> String {
        let len = |x: f64| format_quantity(x, Dim::Length);
        match self {
            Self::Machine {
                rule_fingerprint,
                run_fingerprint,
                differences,
            } => format!(
                "machine: replayed on problem {run_fingerprint}, not the rule's {rule_fingerprint} ({})",
                list(differences, "rule's")
            ),
            Self::Design { differences } => {
                format!("design: {}", list(differences, "rule's"))
            }
            Self::Mass { mass_kg, proven_kg } => format!(
                "mass {} {} the proven {}",
                format_quantity(*mass_kg, Dim::Mass),
                side(*mass_kg, *proven_kg),
                span(*proven_kg, Dim::Mass)
            ),
            Self::Direction { direction, proven } => format!(
                "direction {} not proven (the rule covers {})",
                direction.name(),
                proven
                    .iter()
                    .map(|d| d.name())
                    .collect::<Vec<_>>()
                    .join(" and ")
            ),
            Self::Uncertain {
                name,
                value,
                proven,
            } => uncertain_sentence(name, *value, *proven),
            Self::Speed {
                speed_m_s,
                proven_m_s,
            } => format!(
                "speed {speed_m_s:.4} m/s at the switch-off {} the table's {:.4} .. {:.4} m/s",
                side(*speed_m_s, *proven_m_s),
                proven_m_s[0],
                proven_m_s[1]
            ),
            Self::Timing {
                scan_time_s,
                io_delay_s,
                proven_scan_time_s,
                proven_io_delay_s,
            } => timing_sentence(
                [*scan_time_s, *io_delay_s],
                [*proven_scan_time_s, *proven_io_delay_s],
            ),
            Self::SwitchBy { switch_by, proven } => format!(
                "switched by {}, proven switched by {}",
                switch_by.name(),
                proven.name()
            ),
            Self::Target { target_m, proven_m } => format!(
                "{}: the rule was proven for {} only",
                position_sentence("target", *target_m, *proven_m),
                if proven_m[0] == proven_m[1] {
                    "that move"
                } else {
                    "the moves to those"
                }
            ),
            Self::Start { start_m, proven_m } => {
                position_sentence("start", *start_m, *proven_m)
            }
            Self::ProofFailed { worst_error_m } => format!(
                "the rule's own proof did not meet its limits (worst landing error {})",
                len(*worst_error_m)
            ),
        }
    }
}

/// The same run with realistic physics (when the run's own is the paper's).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RealisticReplay {
    /// The realistic run finished.
    Ran {
        /// The landing error: final position minus target, m.
        error_m: f64,
        /// Whether `error_m` is within the tolerance.
        within_tolerance: bool,
        /// The braking peak, Pa.
        peak_pressure_pa: f64,
        /// Whether the peak is within pmax.
        within_pmax: bool,
        /// Start of the run to the end of braking, s.
        cycle_time_s: f64,
    },
    /// The realistic run failed.
    Failed {
        /// Why it failed.
        failed: String,
    },
}

/// A run under a rule file, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleVerdict {
    /// The target, from the cap end, m.
    pub target_m: f64,
    /// The landing error: final position minus target, m.
    pub error_m: f64,
    /// The allowed landing error (±), m.
    pub tolerance_m: f64,
    /// Whether `error_m` is within the tolerance.
    pub within_tolerance: bool,
    /// The pressure limit, Pa.
    pub pmax_pa: f64,
    /// Whether the peak is within pmax.
    pub within_pmax: bool,
    /// The lead the rule chose for the run, m.
    pub lead_m: f64,
    /// |v| when the controller decided (the valve follows the I/O delay later), m/s.
    pub switch_off_speed_m_s: f64,
    /// No [`Outside`]: the run is one the rule was proven for.
    pub inside_envelope: bool,
    /// Each way the run lies outside what the rule proves (empty: inside).
    pub outside: Vec<Outside>,
    /// What the rule holds over.
    pub envelope: FileEnvelope,
    /// The table's speed range `[lo, hi]`, m/s.
    pub table_speeds_m_s: [f64; 2],
    /// The controller of the run.
    pub controller: Controller,
    /// The controller the rule was proven for.
    pub proven_controller: FileController,
    /// The rule's machine and the run's (their fingerprints), and whether the run is on
    /// another machine by request.
    pub rule_fingerprint: String,
    /// The run's problem fingerprint.
    pub run_fingerprint: String,
    /// Whether the run's problem is not the rule's (a deliberate replay on another machine).
    pub other_problem: bool,
    /// The physics the proof checked; the realistic run counts in `RuleVerdict::met` when
    /// it is one of them.
    pub proven_physics: Vec<String>,
    /// The same run with realistic physics, when the run's own is the paper's.
    pub realistic: Option<RealisticReplay>,
}

/// What a verdict is judged from: the rule file, the rule as run (its target), the run's
/// problem and controller, and the machine's differences when replayed elsewhere.
pub(crate) struct Replay<'a> {
    pub file: &'a RuleFile,
    pub rule: &'a SwitchOffRule,
    pub problem: &'a Problem,
    pub controller: &'a Controller,
    /// Machine differences from the rule's problem (non-empty only for a deliberate replay on
    /// another problem).
    pub machine: &'a [Difference],
    pub other_problem: bool,
    /// The design's differences from the rule's.
    pub design: &'a [Difference],
}

impl Replay<'_> {
    /// Every way the run lies outside what the file proves.
    fn outside(&self, speed_m_s: f64) -> Vec<Outside> {
        let mut out = self.outside_envelope();
        out.extend(self.outside_move(speed_m_s));
        out.extend(self.outside_controller());
        out.into_iter().map(Outside::from).collect()
    }

    /// The machine, the design, the mass, the direction and the uncertain parameters outside
    /// the rule's problem and envelope.
    fn outside_envelope(&self) -> Vec<OutsideKind> {
        let f = self.file;
        let e = &f.envelope;
        let p = self.problem;
        let mut out: Vec<OutsideKind> = Vec::new();
        if !self.machine.is_empty() {
            out.push(OutsideKind::Machine {
                rule_fingerprint: f.problem.fingerprint.clone(),
                run_fingerprint: p.fingerprint(),
                differences: self.machine.to_vec(),
            });
        }
        if !self.design.is_empty() {
            out.push(OutsideKind::Design {
                differences: self.design.to_vec(),
            });
        }
        let masses = [e.mass_min_kg, e.mass_max_kg];
        if !within(p.params.mass, masses[0], masses[1]) {
            out.push(OutsideKind::Mass {
                mass_kg: p.params.mass,
                proven_kg: masses,
            });
        }
        if !e.directions.contains(&p.direction) {
            out.push(OutsideKind::Direction {
                direction: p.direction,
                proven: e.directions.clone(),
            });
        }
        for (name, [lo, hi]) in &e.uncertain {
            if let Some(v) = p.get(name).filter(|v| !within(*v, *lo, *hi)) {
                out.push(OutsideKind::Uncertain {
                    name: name.clone(),
                    value: v,
                    proven: [*lo, *hi],
                });
            }
        }
        out
    }

    /// The move (start and target) and the speed at the decision outside the proven ones.
    fn outside_move(&self, speed_m_s: f64) -> Vec<OutsideKind> {
        let f = self.file;
        let p = self.problem;
        let mut out: Vec<OutsideKind> = Vec::new();
        let (starts, targets) = f.proven_move(p.direction);
        if !within(self.rule.target_m, targets[0], targets[1]) {
            out.push(OutsideKind::Target {
                target_m: self.rule.target_m,
                proven_m: targets,
            });
        }
        if !within(p.initial_position(), starts[0], starts[1]) {
            out.push(OutsideKind::Start {
                start_m: p.initial_position(),
                proven_m: starts,
            });
        }
        let speeds = table_speeds(self.rule);
        if speed_m_s < speeds[0] - SPEED_RESOLUTION_M_S
            || speed_m_s > speeds[1] + SPEED_RESOLUTION_M_S
        {
            out.push(OutsideKind::Speed {
                speed_m_s,
                proven_m_s: speeds,
            });
        }
        out
    }

    /// The controller's timing outside the proven one, and a proof that failed its limits.
    fn outside_controller(&self) -> Vec<OutsideKind> {
        let f = self.file;
        let mut out: Vec<OutsideKind> = Vec::new();
        let c = self.controller;
        let pc = &f.controller;
        // The delays from the decision to the valve: [D, D + T] by scan, D by compare.
        let reach = |scan: f64, delay: f64, by: SwitchBy| match by {
            SwitchBy::Scan => delay + scan,
            SwitchBy::Compare => delay,
        };
        let slack = 1e-12;
        if c.switch_by != pc.switch_by {
            out.push(OutsideKind::SwitchBy {
                switch_by: c.switch_by,
                proven: pc.switch_by,
            });
        } else if c.io_delay_s < pc.io_delay_s - slack
            || reach(c.scan_time_s, c.io_delay_s, c.switch_by)
                > reach(pc.scan_time_s, pc.io_delay_s, pc.switch_by) + slack
        {
            out.push(OutsideKind::Timing {
                scan_time_s: c.scan_time_s,
                io_delay_s: c.io_delay_s,
                proven_scan_time_s: pc.scan_time_s,
                proven_io_delay_s: pc.io_delay_s,
            });
        }
        if !f.proof.feasible {
            out.push(OutsideKind::ProofFailed {
                worst_error_m: f.proof.worst_error_m,
            });
        }
        out
    }

    /// The verdict on `sim` (and its realistic twin `realistic`, run when the problem's physics
    /// is the paper's).
    pub(crate) fn verdict(
        &self,
        sim: &Simulation,
        realistic: Option<&Result<Simulation, SimError>>,
    ) -> RuleVerdict {
        let f = self.file;
        let m = &sim.metrics;
        let target = self.rule.target_m;
        let error = m.final_position_m - target;
        let speed = sim
            .fired
            .map_or(m.switch_off_speed_m_s, |fired| fired.velocity_m_s)
            .abs();
        let outside = self.outside(speed);
        let realistic = realistic.map(|run| match run {
            Ok(s) => {
                let e = s.metrics.final_position_m - target;
                RealisticReplay::Ran {
                    error_m: e,
                    within_tolerance: e.abs() <= f.tolerance_m,
                    peak_pressure_pa: s.metrics.peak_pressure_pa,
                    within_pmax: s.metrics.peak_pressure_pa <= f.pmax_pa,
                    cycle_time_s: s.metrics.cycle_time_s,
                }
            }
            Err(e) => RealisticReplay::Failed {
                failed: e.to_string(),
            },
        });
        RuleVerdict {
            target_m: target,
            error_m: error,
            tolerance_m: f.tolerance_m,
            within_tolerance: error.abs() <= f.tolerance_m,
            pmax_pa: f.pmax_pa,
            within_pmax: m.peak_pressure_pa <= f.pmax_pa,
            lead_m: self.rule.lead(speed),
            switch_off_speed_m_s: speed,
            inside_envelope: outside.is_empty(),
            outside,
            envelope: f.envelope.clone(),
            table_speeds_m_s: table_speeds(self.rule),
            controller: *self.controller,
            proven_controller: f.controller,
            rule_fingerprint: f.problem.fingerprint.clone(),
            run_fingerprint: self.problem.fingerprint(),
            other_problem: self.other_problem,
            proven_physics: f.proof.physics.clone(),
            realistic,
        }
    }
}

/// The lowest and highest speed of a table.
fn table_speeds(rule: &SwitchOffRule) -> [f64; 2] {
    [
        rule.speeds_m_s.first().copied().unwrap_or(0.0),
        rule.speeds_m_s.last().copied().unwrap_or(0.0),
    ]
}

impl RuleVerdict {
    /// Whether the realistic twin counts: the proof checked realistic physics.
    fn realistic_counts(&self) -> bool {
        self.proven_physics.iter().any(|p| p == "realistic")
    }

    /// The limits the run does not meet, in words (empty when it meets them all): the landing,
    /// the peak (with realistic physics too when the proof checked it), then each quantity
    /// outside what was proven.
    pub(crate) fn unmet(&self) -> Vec<String> {
        let mm = |x: f64| format!("{:+.4} mm", x * 1e3);
        let mut out = Vec::new();
        if !self.within_tolerance {
            out.push(format!(
                "landing {} from the target, outside the ±{:.3} mm tolerance",
                mm(self.error_m),
                self.tolerance_m * 1e3
            ));
        }
        if !self.within_pmax {
            out.push(format!(
                "the braking peak exceeds the rule's pmax {}",
                format_quantity(self.pmax_pa, Dim::Pressure)
            ));
        }
        if self.realistic_counts() {
            match &self.realistic {
                Some(RealisticReplay::Ran {
                    error_m,
                    within_tolerance,
                    within_pmax,
                    ..
                }) => {
                    if !within_tolerance {
                        out.push(format!(
                            "with realistic physics the landing is {} from the target, outside the tolerance",
                            mm(*error_m)
                        ));
                    }
                    if !within_pmax {
                        out.push("with realistic physics the braking peak exceeds pmax".into());
                    }
                }
                Some(RealisticReplay::Failed { failed }) => {
                    out.push(format!("with realistic physics the run failed: {failed}"));
                }
                None => {}
            }
        }
        out.extend(
            self.outside
                .iter()
                .map(|o| format!("outside what was proven: {}", o.text)),
        );
        out
    }

    /// Whether the run meets the rule: within the tolerance and pmax, inside what was proven.
    pub(crate) fn met(&self) -> bool {
        self.unmet().is_empty()
    }

    /// The sentences a table shows under the run's metrics.
    pub fn lines(&self, spelling: &dyn Spelling) -> Vec<String> {
        let mut out = vec![format!(
            "rule: target {:.3} mm, final error {:+.4} mm ({} the ±{:.3} mm tolerance), lead {:.3} mm at {:.4} m/s",
            self.target_m * 1e3,
            self.error_m * 1e3,
            if self.within_tolerance { "within" } else { "OUTSIDE" },
            self.tolerance_m * 1e3,
            self.lead_m * 1e3,
            self.switch_off_speed_m_s,
        )];
        if self.other_problem {
            out.push(format!(
                "rule: replayed on another problem than the rule's ({}), by request: the tolerance was not proven here",
                spelling.spell(crate::spelling::Setting::Name("other_problem"))
            ));
        }
        for o in &self.outside {
            out.push(format!(
                "rule: OUTSIDE what the rule was proven for: {}",
                o.text
            ));
        }
        if !self.within_pmax {
            out.push(format!(
                "rule: the braking peak exceeds the rule's pmax {:.2} MPa",
                self.pmax_pa / 1e6
            ));
        }
        let c = &self.controller;
        let pc = &self.proven_controller;
        let time = |x: f64| format_quantity(x, Dim::Time);
        out.push(format!(
            "rule: switched by {}, scan time {}, offset {}, I/O delay {} (proven for {} by {}, I/O delay {}, every offset)",
            c.switch_by.name(),
            time(c.scan_time_s),
            time(c.scan_offset_s),
            time(c.io_delay_s),
            time(pc.scan_time_s),
            pc.switch_by.name(),
            time(pc.io_delay_s),
        ));
        match &self.realistic {
            Some(RealisticReplay::Ran {
                error_m,
                within_tolerance,
                peak_pressure_pa,
                within_pmax,
                cycle_time_s,
            }) => out.push(format!(
                "rule: with realistic physics the same run ends {:+.4} mm from the target ({} the tolerance), peak {:.2} MPa ({} pmax), cycle time {:.4} s",
                error_m * 1e3,
                if *within_tolerance { "within" } else { "OUTSIDE" },
                peak_pressure_pa / 1e6,
                if *within_pmax { "within" } else { "ABOVE" },
                cycle_time_s,
            )),
            Some(RealisticReplay::Failed { failed }) => {
                out.push(format!("rule: with realistic physics the same run failed: {failed}"))
            }
            None => {}
        }
        out
    }
}

impl Describe for RuleVerdict {
    /// Why the run does not meet its rule (empty when it does).
    fn describe(&self, _spelling: &dyn Spelling) -> String {
        let unmet = self.unmet();
        if unmet.is_empty() {
            return String::new();
        }
        format!("the run does not meet its rule: {}", unmet.join("; "))
    }
}
