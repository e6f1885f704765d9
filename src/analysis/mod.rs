//! The studies of one design that the design report shows, computed here so that the
//! report only formats: every number is a simulation of the full model (no surrogate), and the
//! studies go through [`crate::study`], so they run in parallel and in a fixed order.
//!
//! `analyse` takes the optimizer's answer (or a given design, `optimize::given_design`) and
//! simulates, about 900 runs in all:
//!
//! * the design under the paper's ideal liquid and under realistic physics;
//! * the time histories of the baseline and the design (dense output kept);
//! * braking time against spool response time (0–50 ms in 2 ms steps) at the design's opening,
//!   for the duty's lightest, middle and heaviest mass (one mass: it and ±20 %; paper Fig. 8
//!   style);
//! * openings around the design's (`GRID_FACTORS`) × the duty's masses (`DUTY_MASSES` from
//!   the lightest to the heaviest of the envelope; one mass: `GRID_FACTORS` around it), each
//!   mass also at ±10 % (kept within the duty's masses), for the speed × mass maps and the
//!   control-program table ([`control`]), and the same for the baseline;
//! * the sensitivity of braking time and peak pressure to ±`SENSITIVITY_STEP` in each of
//!   `SENSITIVITY_PARAMS` (a parameter at 0 is raised by `ZERO_VOLUME_STEP_M3` instead).

pub mod control;

use crate::limits::MAX_TRACE_SAMPLES;
use crate::metrics::Metrics;
use crate::model::actuator::X;
use crate::optimize::{Design, RobustResult};
use crate::params::spec;
use crate::problem::{InputError, Physics, Problem};
use crate::simulate::{simulate, Options, SimError, Simulation, TraceRow};
use crate::study::{self, Axis, Grid, Row};
use control::{Cell, ControlTable};

/// Why a design could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// The simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The input is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The design to analyse has no run (its simulation failed).
    #[error("no design to report: {0}")]
    NoDesign(SimError),
}

/// Factors around the design's opening (and the mass of a one-mass duty) for the maps and the
/// control table.
pub(crate) const GRID_FACTORS: [f64; 5] = [0.6, 0.8, 1.0, 1.2, 1.4];
/// Masses of the maps and the control table over a duty with a mass range: evenly from the
/// lightest to the heaviest.
pub(crate) const DUTY_MASSES: usize = 5;
/// Relative change of the sensitivity study.
pub(crate) const SENSITIVITY_STEP: f64 = 0.10;
/// Absolute change of a sensitivity parameter whose value is 0 (dead volumes), SI.
pub(crate) const ZERO_VOLUME_STEP_M3: f64 = 1e-5;
/// Parameters of the sensitivity study: (name, label).
pub(crate) const SENSITIVITY_PARAMS: [(&str, &str); 8] = [
    ("mass", "mass"),
    ("bulk_modulus", "bulk modulus"),
    ("coulomb_friction", "Coulomb friction"),
    ("stiction_friction", "stiction friction"),
    ("viscous_friction", "viscous friction"),
    ("pump_pressure", "pump pressure"),
    ("dead_volume_a", "dead volume A"),
    ("dead_volume_b", "dead volume B"),
];
/// Response times of the Fig. 8-style study: 0 to 50 ms in steps of 2 ms.
pub(crate) const RESPONSE_TIME_STEP_S: f64 = 0.002;
pub(crate) const RESPONSE_TIME_POINTS: usize = 26;
/// Masses of the Fig. 8-style study for a one-mass duty, as factors of the design mass (over a
/// mass range: the lightest, the middle and the heaviest).
pub(crate) const RESPONSE_MASS_FACTORS: [f64; 3] = [0.8, 1.0, 1.2];
/// Sampling interval of the time histories, s.
pub(crate) const TRACE_STEP_S: f64 = 1e-4;

/// The design under one physics preset.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PhysicsRun {
    /// The design's problem with the preset applied.
    pub problem: Problem,
    pub run: Result<Metrics, SimError>,
}

/// A time history: the run with its dense output and the sampled trace.
#[derive(Debug, Clone)]
pub(crate) struct History {
    pub problem: Problem,
    pub sim: Simulation,
    /// Sampled every [`TRACE_STEP_S`].
    pub trace: Vec<TraceRow>,
    /// Where the rod comes to rest, m (from the dense output at the falling edge).
    pub rest_position_m: Option<f64>,
}

/// Braking against spool response time at the design's opening and throttles.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ResponseTimeStudy {
    pub response_times_s: Vec<f64>,
    pub masses_kg: Vec<f64>,
    /// `metrics[i_mass][i_response_time]`, `None` where the run failed.
    pub metrics: Vec<Vec<Option<Metrics>>>,
}

/// One parameter of the sensitivity study.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SensitivityRun {
    pub name: &'static str,
    pub label: &'static str,
    pub nominal: f64,
    /// The low and high values (no low value for a parameter at 0).
    pub values: [Option<f64>; 2],
    /// The runs at them, `None` where there is no value or the run failed.
    pub runs: [Option<Metrics>; 2],
}

/// The speed × mass map of one design: its opening × mass cells.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DesignMap {
    pub design: Design,
    /// `cells[i_mass * openings + i_opening]`.
    pub cells: Vec<Cell>,
}

/// Everything a design report shows, simulated.
#[derive(Debug, Clone)]
pub(crate) struct DesignAnalysis {
    /// The design reported and its metrics.
    pub design: Design,
    pub metrics: Metrics,
    /// The baseline design and its metrics, when there is one.
    pub baseline: Option<(Design, Metrics)>,
    /// The design under the paper's and under realistic physics, in that order.
    pub physics: Vec<PhysicsRun>,
    /// Time histories: the baseline's (when there is one), then the design's.
    pub histories: Vec<History>,
    pub response_time: ResponseTimeStudy,
    /// Openings and masses of the design's map and control table.
    pub openings_m: Vec<f64>,
    pub masses_kg: Vec<f64>,
    /// The design's map, then the baseline's (when there is one).
    pub maps: Vec<DesignMap>,
    pub sensitivity: Vec<SensitivityRun>,
    /// The control-program table of the design (from its map's cells).
    pub control: ControlTable,
}

/// The masses of the load the design must carry: the envelope's lightest and heaviest (equal
/// for one mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Duty {
    pub lightest_kg: f64,
    pub heaviest_kg: f64,
}

impl Duty {
    /// A range of masses (not one).
    fn is_range(&self) -> bool {
        self.heaviest_kg > self.lightest_kg * (1.0 + 1e-9)
    }

    /// `n` masses evenly from the lightest to the heaviest.
    fn spread(&self, n: usize) -> Vec<f64> {
        let (lo, hi) = (self.lightest_kg, self.heaviest_kg);
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    }

    /// The masses of the maps and the control table around `mass_kg` (the design's).
    pub(crate) fn grid_masses(&self, mass_kg: f64) -> Vec<f64> {
        if self.is_range() {
            self.spread(DUTY_MASSES)
        } else {
            around("mass", mass_kg)
        }
    }

    /// The masses of the response-time curves around `mass_kg`.
    pub(crate) fn curve_masses(&self, mass_kg: f64) -> Vec<f64> {
        if self.is_range() {
            self.spread(RESPONSE_MASS_FACTORS.len())
        } else {
            RESPONSE_MASS_FACTORS
                .iter()
                .map(|f| mass_kg * f)
                .filter(|m| spec("mass").is_some_and(|s| s.bounds.contains(*m)))
                .collect()
        }
    }

    /// The range the control table's ±10 % mass runs are kept within (`None`: one mass, the
    /// runs go beyond it).
    pub(crate) fn clamp(&self) -> Option<(f64, f64)> {
        self.is_range()
            .then_some((self.lightest_kg, self.heaviest_kg))
    }
}

/// Run a grid on `base`, rows in grid order.
fn run_grid(base: &Problem, axes: Vec<Axis>) -> Result<Vec<Row>, InputError> {
    let grid = Grid::new(axes)?;
    let mut rows: Vec<Row> = Vec::new();
    let Ok(_) = study::run(base, &grid, &mut (), &mut rows);
    Ok(rows)
}

/// `value × factors`, keeping the values inside the parameter's range.
fn around(name: &str, value: f64) -> Vec<f64> {
    let ok = |v: &f64| spec(name).is_some_and(|s| s.bounds.contains(*v));
    GRID_FACTORS.iter().map(|f| value * f).filter(ok).collect()
}

/// Openings and masses of the speed × mass map and the control table: [`GRID_FACTORS`] around
/// the design's opening (inside the parameter's range) × the duty's masses.
pub(crate) fn control_grid(rec: &Problem, duty: &Duty) -> (Vec<f64>, Vec<f64>) {
    (
        around("opening", rec.params.opening),
        duty.grid_masses(rec.params.mass),
    )
}

/// The control-program table of `design` over `duty` alone (what the report's control file
/// holds, without the rest of the report).
pub(crate) fn control_table(
    problem: &Problem,
    design: &Design,
    duty: &Duty,
) -> Result<ControlTable, InputError> {
    let rec = design.apply(problem);
    let (openings, masses) = control_grid(&rec, duty);
    let cells = control::study(&rec, &openings, &masses, duty.clamp())?;
    Ok(ControlTable::from_cells(&rec, &cells))
}

/// The design under each physics preset.
fn physics_runs(problem: &Problem, design: &Design) -> Vec<PhysicsRun> {
    [Physics::Paper, Physics::Realistic]
        .into_iter()
        .map(|preset| {
            let mut p = design.apply(problem);
            p.apply_physics(preset);
            let run = simulate(&p, &Options::default()).map(|sim| sim.metrics);
            PhysicsRun { problem: p, run }
        })
        .collect()
}

/// A time history of `p`.
fn history(p: Problem) -> Result<History, SimError> {
    let sim = simulate(&p, &Options { keep_steps: true })?;
    // A fixed step over a run that lasts seconds at most: never thinned in practice.
    let trace = sim.thinned_trace(TRACE_STEP_S, MAX_TRACE_SAMPLES).collect();
    let rest_position_m = sim
        .state_at(p.params.pulse_off)
        .map(|y| y[X] + sim.metrics.stopping_distance_m);
    Ok(History {
        problem: p,
        sim,
        trace,
        rest_position_m,
    })
}

/// Braking time against response time at the design's opening, for the duty's masses.
fn response_time_study(rec: &Problem, duty: &Duty) -> Result<ResponseTimeStudy, InputError> {
    let tsp: Vec<f64> = (0..RESPONSE_TIME_POINTS)
        .map(|i| i as f64 * RESPONSE_TIME_STEP_S)
        .collect();
    let masses = duty.curve_masses(rec.params.mass);
    let rows = run_grid(
        rec,
        vec![
            Axis::numbers("mass", masses.clone())?,
            Axis::numbers("response_time", tsp.clone())?,
        ],
    )?;
    let metrics = rows
        .chunks(tsp.len())
        .map(|row| row.iter().map(Row::metrics).collect())
        .collect();
    Ok(ResponseTimeStudy {
        response_times_s: tsp,
        masses_kg: masses,
        metrics,
    })
}

/// The sensitivity runs of the design; the mass stays within the duty's masses (a change beyond
/// them has no value).
fn sensitivity(rec: &Problem, duty: &Duty) -> Result<Vec<SensitivityRun>, InputError> {
    let mut out = Vec::new();
    for (name, label) in SENSITIVITY_PARAMS {
        let Some(s) = spec(name) else { continue };
        let Some(v) = s.get(&rec.params) else {
            continue;
        };
        // A zero value cannot change by ±10 %: only a small absolute increase.
        let values = if v == 0.0 {
            [None, Some(ZERO_VOLUME_STEP_M3)]
        } else {
            [
                Some(v * (1.0 - SENSITIVITY_STEP)),
                Some(v * (1.0 + SENSITIVITY_STEP)),
            ]
        };
        let values = match duty.clamp() {
            Some((lo, hi)) if name == "mass" => {
                values.map(|x| x.filter(|m| *m >= lo * (1.0 - 1e-12) && *m <= hi * (1.0 + 1e-12)))
            }
            _ => values,
        };
        let given: Vec<f64> = values.iter().flatten().copied().collect();
        let rows = run_grid(rec, vec![Axis::numbers(name, given)?])?;
        let mut it = rows.iter();
        let runs = values.map(|x| x.and_then(|_| it.next().and_then(Row::metrics)));
        out.push(SensitivityRun {
            name,
            label,
            nominal: v,
            values,
            runs,
        });
    }
    Ok(out)
}

/// Simulate everything the report of `rr` on `problem` shows, the studies over the masses of
/// its envelope.
pub(crate) fn analyse(
    problem: &Problem,
    rr: &RobustResult,
) -> Result<DesignAnalysis, AnalysisError> {
    let result = &rr.result;
    let (lightest_kg, heaviest_kg) = rr.envelope.masses.range();
    let duty = Duty {
        lightest_kg,
        heaviest_kg,
    };
    let metrics = match &result.best.run {
        Ok(m) => *m,
        Err(e) => return Err(AnalysisError::NoDesign(e.clone())),
    };
    let design = result.best.design;
    let rec = design.apply(problem);
    let baseline = result
        .baseline
        .as_ref()
        .and_then(|e| e.metrics().map(|m| (e.design, m)));
    let mut histories = Vec::new();
    if let Some((d, _)) = baseline {
        histories.push(history(d.apply(problem))?);
    }
    histories.push(history(rec.clone())?);
    let (openings_m, masses_kg) = control_grid(&rec, &duty);
    let cells = control::study(&rec, &openings_m, &masses_kg, duty.clamp())?;
    let control = ControlTable::from_cells(&rec, &cells);
    let mut maps = vec![DesignMap { design, cells }];
    if let Some((d, _)) = baseline {
        let bp = d.apply(problem);
        let (bo, bm) = control_grid(&bp, &duty);
        maps.push(DesignMap {
            design: d,
            cells: control::study(&bp, &bo, &bm, duty.clamp())?,
        });
    }

    Ok(DesignAnalysis {
        design,
        metrics,
        baseline,
        physics: physics_runs(problem, &design),
        histories,
        response_time: response_time_study(&rec, &duty)?,
        openings_m,
        masses_kg,
        maps,
        sensitivity: sensitivity(&rec, &duty)?,
        control,
    })
}
