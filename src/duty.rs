//! What the paper's scenario fixes that a machine does not: where the rod brakes, the volume of
//! the lines, how well the friction is known, and what valve closes the port. The answer of a
//! run, re-simulated with each changed, so that every answer says how far its numbers hang on
//! them (`check`, [`DutyChecks`]).
//!
//! * **Braking position.** With the paper's zero dead volume the trapped oil's stiffness grows as
//!   `E·S²/V`, `V = S·(distance to the end)`: the nearer the end the rod brakes, the higher the
//!   peak. The run is repeated braking `POSITION_SHIFT_FRACTION` of the stroke nearer the end
//!   it moves towards and as far farther away (position-triggered, from the run-up before it,
//!   `Problem::run_up_start`), and the answer suggests the range to check
//!   (`suggested_range`).
//! * **Line volume.** The paper's problem has no port, hose or pipe volume, so the trapped oil
//!   is the chamber's alone; a real line adds its oil and its wall's compliance, and the braking
//!   peak falls (20.6 → 6.6 MPa at 47 kg, 0.42 mm, an instant valve, with 2 m of ½″ hose per
//!   port). A problem without any dead or line volume is run again with `TYPICAL_LINE` on
//!   both ports, and the answer says what that does to its peak and braking time.
//! * **Friction.** The braking time is the last instant `|v|` exceeds v_stop: the decay of the
//!   ringing of the mass on the trapped oil, which the damping sets, that is the friction
//!   parameters, the least known inputs. The run is repeated at `FRICTION_FACTORS` of the
//!   viscous friction; a change of the braking time beyond `FRICTION_LARGE` is said, with the
//!   settling time and the peak beside it.
//! * **Valve.** A response time is a metering time: the port closes over it (SPEC §1), or over
//!   its last part with an overlap ([`SpoolLaw::metering_time_s`]). A standard on/off valve
//!   crosses its metering edges in a few ms whatever its switching time, so a longer metering
//!   needs a proportional valve's ramp, a soft-shift valve or a throttle that slows the spool
//!   ([`ValveKind`]). The run is repeated with the other law (ramp ↔ first-order) at the same
//!   `t_sp`, so that the answer says what the law's shape does.

use crate::metrics::{Metrics, PeakSource};
use crate::model::valve::SpoolLaw;
use crate::problem::{Direction, Problem, ResponseModel};
use crate::simulate::{simulate, Options};
use crate::spelling::{Describe, Setting, Spelling};
use crate::units::{format_quantity, Dim};

/// A typical line for the line-volume check: 2 m of ½″ hose (12.7 mm bore) at 400 MPa effective
/// modulus (its wall included), on each port: 253 cm³ of oil, as stiff as 1100 cm³ at the
/// paper's 1.74 GPa.
pub(crate) const TYPICAL_LINE: TypicalLine = TypicalLine {
    length_m: 2.0,
    diameter_m: 12.7e-3,
    modulus_pa: 400e6,
};

/// A line on both ports.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TypicalLine {
    /// The line's length, m.
    pub length_m: f64,
    /// The line's inner diameter, m.
    pub diameter_m: f64,
    /// Effective bulk modulus of the oil in it, the wall included, Pa.
    pub modulus_pa: f64,
}

impl TypicalLine {
    /// `problem` with this line on both ports (`None` when that is not a valid problem).
    pub(crate) fn on(&self, problem: &Problem) -> Option<Problem> {
        let mut q = problem.clone();
        for side in ["a", "b"] {
            q.set_value(&format!("line_{side}_length"), Some(self.length_m))
                .ok()?;
            q.set_value(&format!("line_{side}_diameter"), Some(self.diameter_m))
                .ok()?;
            q.set_value(&format!("line_{side}_modulus"), Some(self.modulus_pa))
                .ok()?;
        }
        q.validate().ok().map(|()| q)
    }
}

/// The line-volume check: the run with `TYPICAL_LINE` on both ports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LineCheck {
    /// The typical line.
    pub line: TypicalLine,
    /// Its oil volume per port, and the volume at the liquid's modulus as stiff as it, m³.
    pub volume_m3: f64,
    /// The volume at the oil's modulus as stiff as the line, m³.
    pub equivalent_volume_m3: f64,
    /// The run's own metrics and the run with the lines.
    pub nominal: Metrics,
    /// The run with the typical line on each port.
    pub with_lines: Metrics,
}

/// How far the braking position moves in the check, as a fraction of the stroke (150 mm of the
/// paper's 800 mm).
pub(crate) const POSITION_SHIFT_FRACTION: f64 = 0.1875;
/// Factors of the viscous friction the friction check runs at (700 and 2800 N·s/m around the
/// paper's 1395).
pub(crate) const FRICTION_FACTORS: [f64; 2] = [0.5, 2.0];
/// A relative change of the braking time beyond this in the friction check is large.
pub(crate) const FRICTION_LARGE: f64 = 0.25;
/// The peak moves by less than this fraction over the checked positions: the braking position
/// does not set it.
pub(crate) const POSITION_FLAT: f64 = 0.01;
/// The suggested range of braking positions to check, as fractions of the stroke: from a
/// quarter (the run-up) to an eighth from the far end.
pub(crate) const SUGGESTED_RANGE_FRACTIONS: (f64, f64) = (0.25, 0.875);

/// The longest metering a standard on/off solenoid valve gives, s: its spool crosses the
/// metering edges in a few ms, whatever its switching time (most of which is dead time and
/// overlap).
pub(crate) const ON_OFF_METERING_S: f64 = 5e-3;
/// The longest metering a soft-shift valve or a throttled spool gives, s (their switching times
/// run from tens to a few hundred ms); beyond it only a proportional valve's ramp meters that
/// slowly.
pub(crate) const SOFT_SHIFT_METERING_S: f64 = 0.3;

/// What valve or circuit delivers a metering time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValveKind {
    /// Up to `ON_OFF_METERING_S`: a standard on/off solenoid valve.
    OnOff,
    /// Up to `SOFT_SHIFT_METERING_S`: a proportional valve's ramp, a soft-shift valve, or a
    /// throttle that slows the spool (a pilot choke).
    SoftShift,
    /// Longer: a proportional valve's ramp.
    ProportionalRamp,
}

impl ValveKind {
    /// What delivers a metering of `metering_time_s`, in words.
    pub(crate) fn delivered_by(self, metering_time_s: f64) -> String {
        let metering = format_quantity(metering_time_s, Dim::Time);
        match self {
            Self::OnOff => "a standard on/off solenoid valve meters that fast".to_string(),
            Self::SoftShift => format!(
                "a standard on/off valve meters in a few ms (its switching time is mostly delay and overlap), so this takes a proportional valve's ramp (its amplifier's ramp set to {metering}), a soft-shift valve, or a throttle that slows the spool (a pilot choke)"
            ),
            Self::ProportionalRamp => format!(
                "only a proportional valve's ramp (its amplifier's ramp set to {metering}) meters that slowly"
            ),
        }
    }

    /// The kind that meters in `metering_time_s`.
    pub(crate) fn of(metering_time_s: f64) -> Self {
        if metering_time_s <= ON_OFF_METERING_S {
            Self::OnOff
        } else if metering_time_s <= SOFT_SHIFT_METERING_S {
            Self::SoftShift
        } else {
            Self::ProportionalRamp
        }
    }
}

/// The metering a spool law implies and what delivers it: `4.1 ms: a standard on/off solenoid
/// valve meters that fast` (`None` for an instant spool).
pub(crate) fn metering_text(law: &SpoolLaw) -> Option<String> {
    (!law.instant()).then(|| {
        let m = law.metering_time_s();
        format!(
            "{}: {}",
            format_quantity(m, Dim::Time),
            ValveKind::of(m).delivered_by(m)
        )
    })
}

/// The valve check: the metering time the response time implies, the valve kind that delivers
/// it, and the run with the other response law at the same `t_sp`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ValveCheck {
    /// The run's response law and time, s.
    pub response_model: ResponseModel,
    /// The valve's response time t_sp (0: an instant spool), s.
    pub response_time_s: f64,
    /// How long the port takes to close from full opening ([`SpoolLaw::metering_time_s`]), s.
    pub metering_time_s: f64,
    /// The spool's travel time through the overlap before the port starts to close, s.
    pub dead_time_s: f64,
    /// The spool's overlap, m.
    pub overlap_m: f64,
    /// The kind of valve the response time implies.
    pub kind: ValveKind,
    /// The other law (ramp ↔ first-order), its run at the same `t_sp` (`None`: it failed).
    pub other_model: ResponseModel,
    /// The run with the other spool law at the same response time (`None`: it failed).
    pub other: Option<Metrics>,
    /// The run's own metrics.
    pub nominal: Metrics,
}

/// One re-simulated variant: its braking position (or parameter value) and metrics.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Variant {
    /// The braking position, m, or the parameter's value (SI).
    pub at: f64,
    /// The variant's metrics.
    pub metrics: Metrics,
}

/// The braking-position check.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PositionCheck {
    /// Where the run braked (the rod position at the falling edge), m.
    pub braking_position_m: f64,
    /// Its braking peak, Pa, and where that comes from.
    pub peak_pressure_pa: f64,
    /// What sets the peak: `braking` (the braking overpressure) or `stall` (the supply pressure at a stall).
    pub peak_source: PeakSource,
    /// The chamber the braking compresses and its braking peak, Pa ([`Metrics::braking_rise`]).
    pub rise: (u8, f64),
    /// Braking nearer the end it moves towards (`None`: no room).
    pub nearer: Option<Variant>,
    /// Braking farther from it (`None`: no room for the run-up).
    pub farther: Option<Variant>,
    /// The braking positions to check, m.
    pub suggested_m: (f64, f64),
    /// The setting the suggestion is given as: `switch_off_position`, or `target` for a
    /// control program, whose target sets where it brakes.
    pub setting: &'static str,
}

impl PositionCheck {
    /// The check of the run of `problem` whose metrics are `m`, braking at `x_off`, from the
    /// runs braking nearer the end and farther (`None`: no room or the run failed).
    fn of(
        problem: &Problem,
        m: &Metrics,
        x_off: f64,
        [nearer, farther]: [Option<Variant>; 2],
    ) -> Self {
        Self {
            braking_position_m: x_off,
            peak_pressure_pa: m.peak_pressure_pa,
            peak_source: m.peak_source,
            rise: m.braking_rise(),
            nearer,
            farther,
            suggested_m: suggested_range(problem),
            setting: "switch_off_position",
        }
    }
}

/// The braking-position check alone of the run of `problem` whose metrics are `m` (the same
/// runs as [`check`]'s), and the simulations it ran.
pub(crate) fn position_check(problem: &Problem, m: &Metrics) -> (PositionCheck, usize) {
    let x_off = m.final_position_m - m.stopping_distance_m;
    let jobs = position_jobs(problem, x_off);
    let done = run_jobs(&jobs);
    let get = |k: usize| done.iter().find(|d| d.0 == k).and_then(|d| d.1);
    (
        PositionCheck::of(problem, m, x_off, [get(0), get(1)]),
        jobs.len(),
    )
}

/// The friction check.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrictionCheck {
    /// The run's own metrics.
    pub nominal: Metrics,
    /// The viscous friction of the run, N·s/m.
    pub viscous_friction_n_s_m: f64,
    /// The braking time's threshold v_stop, m/s.
    pub stop_speed_m_s: f64,
    /// The runs at `FRICTION_FACTORS` of it (`None` where the run failed).
    pub variants: Vec<Option<Variant>>,
}

impl FrictionCheck {
    /// The largest relative change of the braking time over the variants.
    pub(crate) fn braking_time_change(&self) -> f64 {
        self.variants
            .iter()
            .flatten()
            .map(|v| {
                (v.metrics.braking_time_s - self.nominal.braking_time_s).abs()
                    / self.nominal.braking_time_s.max(1e-12)
            })
            .fold(0.0, f64::max)
    }

    /// Whether the dependence is large enough to say ([`FRICTION_LARGE`]).
    pub(crate) fn large(&self) -> bool {
        self.braking_time_change() > FRICTION_LARGE
    }
}

/// What the scenario fixes, checked.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct DutyChecks {
    /// The braking-position check (`None`: it does not apply).
    pub position: Option<PositionCheck>,
    /// Only for a problem without any dead or line volume.
    pub line: Option<LineCheck>,
    /// The friction check (`None`: it does not apply).
    pub friction: Option<FrictionCheck>,
    /// Only for a spool with a response time.
    pub valve: Option<ValveCheck>,
    /// Simulations run.
    #[serde(skip)]
    pub runs: usize,
}

/// The braking positions to check for a problem's stroke ([`SUGGESTED_RANGE_FRACTIONS`]), m.
pub(crate) fn suggested_range(problem: &Problem) -> (f64, f64) {
    let l = problem.params.stroke;
    (
        SUGGESTED_RANGE_FRACTIONS.0 * l,
        SUGGESTED_RANGE_FRACTIONS.1 * l,
    )
}

/// `problem` braking at `x` (position-triggered, from the run-up before it unless the problem
/// gives a start), if that is a valid scenario.
pub(crate) fn braking_at(problem: &Problem, x: f64) -> Option<Problem> {
    let mut q = problem.clone();
    q.params.switch_off_position = Some(x);
    q.params.end_time = None;
    q.validate().ok().map(|()| q)
}

fn run(p: &Problem) -> Option<Metrics> {
    simulate(p, &Options::default()).ok().map(|s| s.metrics)
}

/// The checks of the run of `problem` whose metrics are `m` (in parallel; runs that fail are
/// left out). `position`: whether to check the braking position (not when the answer already
/// spans braking positions).
pub(crate) fn check(problem: &Problem, m: &Metrics, position: bool) -> DutyChecks {
    let x_off = m.final_position_m - m.stopping_distance_m;
    let mut jobs: Vec<Job> = Vec::new();
    if position {
        jobs.extend(position_jobs(problem, x_off));
    }
    let mu = problem.params.viscous_friction;
    for (i, f) in FRICTION_FACTORS.iter().enumerate() {
        let mut q = problem.clone();
        if q.set_value("viscous_friction", Some(mu * f)).is_ok() {
            jobs.push((2 + i, q, mu * f));
        }
    }
    let lined = if problem.has_line_or_dead_volume() {
        None
    } else {
        TYPICAL_LINE.on(problem)
    };
    if let Some(q) = &lined {
        jobs.push((4, q.clone(), 0.0));
    }
    let law = SpoolLaw::of(problem);
    let other_model = other_law(problem.response_model);
    let timed = !law.instant();
    if timed {
        let mut q = problem.clone();
        q.response_model = other_model;
        jobs.push((5, q, problem.params.response_time));
    }
    let done = run_jobs(&jobs);
    let get = |k: usize| done.iter().find(|d| d.0 == k).and_then(|d| d.1);
    DutyChecks {
        position: position.then(|| PositionCheck::of(problem, m, x_off, [get(0), get(1)])),
        line: lined.as_ref().and_then(|q| {
            get(4).map(|v| LineCheck {
                line: TYPICAL_LINE,
                volume_m3: q.line_volume_a(),
                equivalent_volume_m3: q.line_equivalent_volumes().0,
                nominal: *m,
                with_lines: v.metrics,
            })
        }),
        friction: Some(FrictionCheck {
            nominal: *m,
            viscous_friction_n_s_m: mu,
            stop_speed_m_s: problem.params.stop_speed,
            variants: (0..FRICTION_FACTORS.len()).map(|i| get(2 + i)).collect(),
        }),
        valve: timed.then(|| ValveCheck::of(&law, other_model, get(5).map(|v| v.metrics), m)),
        runs: jobs.len(),
    }
}

/// A re-run of the check: its slot, its problem, and the value it varies (SI).
type Job = (usize, Problem, f64);

/// The jobs run in parallel: each slot's variant (`None` where the run failed).
fn run_jobs(jobs: &[Job]) -> Vec<(usize, Option<Variant>)> {
    use rayon::prelude::*;
    jobs.par_iter()
        .map(|(k, q, at)| (*k, run(q).map(|metrics| Variant { at: *at, metrics })))
        .collect()
}

/// The runs braking [`POSITION_SHIFT_FRACTION`] of the stroke nearer the end the rod moves
/// towards (slot 0) and as far farther from it (slot 1), where that lies inside the stroke and
/// leaves a run-up.
fn position_jobs(problem: &Problem, x_off: f64) -> Vec<Job> {
    let l = problem.params.stroke;
    let toward = match problem.direction {
        Direction::Extend => 1.0,
        Direction::Retract => -1.0,
    };
    let shift = POSITION_SHIFT_FRACTION * l;
    [(0, 1.0), (1, -1.0)]
        .into_iter()
        .filter_map(|(k, sign)| {
            let x = x_off + toward * sign * shift;
            (x > 0.0 && x < l)
                .then(|| braking_at(problem, x).map(|q| (k, q, x)))
                .flatten()
        })
        .collect()
}

/// The law the valve check compares with: first-order for a ramp, else the ramp.
fn other_law(model: ResponseModel) -> ResponseModel {
    match model {
        ResponseModel::Ramp => ResponseModel::FirstOrder,
        _ => ResponseModel::Ramp,
    }
}

impl ValveCheck {
    /// The check of `law` against the run of `other_model` (`other`) for the run `nominal`.
    fn of(
        law: &SpoolLaw,
        other_model: ResponseModel,
        other: Option<Metrics>,
        nominal: &Metrics,
    ) -> Self {
        Self {
            response_model: law.model,
            response_time_s: law.response_time_s,
            metering_time_s: law.metering_time_s(),
            dead_time_s: law.dead_time_s,
            overlap_m: law.overlap_m,
            kind: ValveKind::of(law.metering_time_s()),
            other_model,
            other,
            nominal: *nominal,
        }
    }
}

fn mm(x: f64) -> String {
    format_quantity(x, Dim::Length)
}

fn mpa(x: f64) -> String {
    format_quantity(x, Dim::Pressure)
}

/// A range of positions as a flag's value: `200mm..700mm`.
pub(crate) fn range_value((lo, hi): (f64, f64)) -> String {
    let n = |x: f64| format!("{:.0}", x * 1e3);
    format!("{}mm..{}mm", n(lo), n(hi))
}

impl PositionCheck {
    /// Whether the peak stays within [`POSITION_FLAT`] of the run's at every checked position.
    pub(crate) fn flat(&self) -> bool {
        [&self.nearer, &self.farther].iter().all(|v| {
            v.is_none_or(|v| {
                (v.metrics.peak_pressure_pa - self.peak_pressure_pa).abs()
                    <= POSITION_FLAT * self.peak_pressure_pa
            })
        })
    }
}

impl Describe for PositionCheck {
    fn describe(&self, s: &dyn Spelling) -> String {
        let shifted = |v: &Variant, how: &str| {
            format!(
                "braking {} {how} ({}) it is {}",
                mm((v.at - self.braking_position_m).abs()),
                mm(v.at),
                mpa(v.metrics.peak_pressure_pa)
            )
        };
        let mut parts = Vec::new();
        if let Some(v) = &self.nearer {
            parts.push(shifted(v, "nearer the end"));
        }
        if let Some(v) = &self.farther {
            parts.push(shifted(v, "farther from it"));
        }
        let flat = self.flat() && !parts.is_empty();
        format!(
            "{}: this run brakes at {} with a peak of {}{}{}{}; the trapped oil stiffens as the rod nears the end, so check the positions where the machine brakes, for example {}",
            if flat {
                "the braking position hardly moves the peak here"
            } else {
                "the braking position sets the peak"
            },
            mm(self.braking_position_m),
            mpa(self.peak_pressure_pa),
            if parts.is_empty() { "" } else { "; " },
            parts.join(", "),
            if flat && self.peak_source != PeakSource::Braking {
                let (k, rise) = self.rise;
                let at = |v: &Option<Variant>, how: &str| {
                    v.map(|v| format!(", {} {how}", mpa(v.metrics.braking_rise().1)))
                        .unwrap_or_default()
                };
                format!(
                    " ({}, not a braking rise; the {}, which the braking compresses, peaks at {}{}{})",
                    self.peak_source.text(),
                    crate::metrics::chamber_name(k),
                    mpa(rise),
                    at(&self.nearer, "nearer the end"),
                    at(&self.farther, "farther from it")
                )
            } else {
                String::new()
            },
            s.spell(Setting::Value(self.setting, &range_value(self.suggested_m)))
        )
    }
}

impl Describe for FrictionCheck {
    fn describe(&self, s: &dyn Spelling) -> String {
        let n = &self.nominal;
        let runs: Vec<String> = self
            .variants
            .iter()
            .flatten()
            .map(|v| {
                format!(
                    "at {:.0} N*s/m {:.4} s (settling {:.4} s, peak {})",
                    v.at,
                    v.metrics.braking_time_s,
                    v.metrics.settling_time_s,
                    mpa(v.metrics.peak_pressure_pa)
                )
            })
            .collect();
        format!(
            "the braking time (the last instant |v| > {} mm/s) hangs on the friction, the least known parameter: {:.4} s at the viscous friction {:.0} N*s/m, {}; it times the decay of the ringing on the trapped oil below that speed, not the rod reaching its position, which the settling time says ({:.4} s into ±{}, {} sets the band)",
            crate::units::format_significant(self.stop_speed_m_s * 1e3, 3, 4),
            n.braking_time_s,
            self.viscous_friction_n_s_m,
            runs.join(", "),
            n.settling_time_s,
            mm(n.settle_band_m),
            s.spell(Setting::Name("settle_band"))
        )
    }
}

impl Describe for LineCheck {
    fn describe(&self, s: &dyn Spelling) -> String {
        let (n, w) = (&self.nominal, &self.with_lines);
        // Where the run's peak is a driving pressure, the trapped oil's peak is what the lines
        // move.
        let (peak, with, n_peak) = if n.peak_source == PeakSource::Braking {
            (
                "braking peak".to_string(),
                w.peak_pressure_pa,
                n.peak_pressure_pa,
            )
        } else {
            let k = n.braking_rise().0;
            (
                format!("braking peak in the {}", crate::metrics::chamber_name(k)),
                w.chamber(k).braking_peak_pa,
                n.chamber(k).braking_peak_pa,
            )
        };
        format!(
            "no line volume (the paper's scenario, which its figures need): the trapped oil is the chamber's alone; with a typical line on each port, {} m of {} mm hose at {} ({:.0} cm³ of oil, as stiff as {:.0} cm³ at the oil's modulus), this run's {peak} would be {} instead of {} and its braking time {:.4} s instead of {:.4} s; give the real lines with {}, {}, {} (and line_b_...)",
            self.line.length_m,
            crate::units::format_significant(self.line.diameter_m * 1e3, 3, 4),
            format_quantity(self.line.modulus_pa, Dim::BulkModulus),
            self.volume_m3 * 1e6,
            self.equivalent_volume_m3 * 1e6,
            mpa(with),
            mpa(n_peak),
            w.braking_time_s,
            n.braking_time_s,
            s.spell(Setting::Name("line_a_length")),
            s.spell(Setting::Name("line_a_diameter")),
            s.spell(Setting::Name("line_a_modulus")),
        )
    }
}

impl Describe for ValveCheck {
    fn describe(&self, s: &dyn Spelling) -> String {
        let t = |x: f64| format_quantity(x, Dim::Time);
        let metering = t(self.metering_time_s);
        let spool = if self.overlap_m > 0.0 || self.dead_time_s > 0.0 {
            format!(
                " (after {} of dead time and {} of overlap)",
                t(self.dead_time_s),
                mm(self.overlap_m)
            )
        } else {
            String::new()
        };
        let kind = self.kind.delivered_by(self.metering_time_s);
        let other = match &self.other {
            Some(o) => format!(
                "; a {} spool with the same response time gives braking {:.4} s and a peak of {} (against {:.4} s and {}; {} designs for it)",
                self.other_model.name(),
                o.braking_time_s,
                mpa(o.peak_pressure_pa),
                self.nominal.braking_time_s,
                mpa(self.nominal.peak_pressure_pa),
                s.spell(Setting::Value("response_model", self.other_model.name()))
            ),
            None => String::new(),
        };
        format!(
            "the {} {} spool meters the port over {metering}{spool}: {kind}{other}; give a real valve's dead time and overlap with {} and {}",
            t(self.response_time_s),
            self.response_model.name(),
            s.spell(Setting::Name("valve_dead_time")),
            s.spell(Setting::Name("valve_overlap")),
        )
    }
}

impl DutyChecks {
    /// The notes the checks give: the braking position always (when checked), the missing line
    /// volume, the friction when its effect is large, the valve a response time takes.
    pub fn notes(&self, s: &dyn Spelling) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(p) = &self.position {
            out.push(p.describe(s));
        }
        if let Some(l) = &self.line {
            out.push(l.describe(s));
        }
        if let Some(f) = self.friction.as_ref().filter(|f| f.large()) {
            out.push(f.describe(s));
        }
        if let Some(v) = &self.valve {
            out.push(v.describe(s));
        }
        out
    }
}
