//! Control-program settings: the switch-off lead of a design — how far before
//! a target position the valve must be switched off so that the rod stops on target. It is the
//! stopping distance measured from the falling edge of the command (it includes the travel while
//! the spool closes), so it depends on the speed (opening) and the moving mass.
//!
//! `study()` simulates a table of openings × masses, each mass also at −10 % and +10 % (the
//! spread a PLC program must tolerate when the load is not known exactly), in parallel through
//! [`mod@crate::study`]. [`ControlTable`] is that table as rows for a control program; the report
//! layer writes it as CSV or JSON (`report::control`).

use crate::metrics::Metrics;
use crate::optimize::Design;
use crate::problem::{InputError, Problem};
use crate::study::{self, Axis, Grid, PointError, Row};

/// Mass factors simulated for each mass of the table: −10 %, nominal, +10 %.
pub(crate) const MASS_FACTORS: [f64; 3] = [0.9, 1.0, 1.1];

/// One (opening, mass) cell: the runs at the three mass factors (`None` when a run failed).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cell {
    pub opening_m: f64,
    pub mass_kg: f64,
    /// Metrics at mass × [`MASS_FACTORS`].
    pub runs: [Option<Metrics>; 3],
    /// Why the nominal run failed, if it did.
    pub failure: Option<PointError>,
}

impl Cell {
    /// The run at the nominal mass.
    pub(crate) fn nominal(&self) -> Option<&Metrics> {
        self.runs[1].as_ref()
    }
}

/// Simulate `base` (the design already applied) over `openings` × `masses`, each mass also at
/// ±10 % (kept within `clamp`, the duty's lightest and heaviest mass, when given: a load the
/// machine never carries is no part of its table); cells in mass-major order
/// (`cells[i_mass * openings.len() + i_opening]`).
pub(crate) fn study(
    base: &Problem,
    openings: &[f64],
    masses: &[f64],
    clamp: Option<(f64, f64)>,
) -> Result<Vec<Cell>, InputError> {
    let keep = |m: f64| clamp.map_or(m, |(lo, hi)| m.clamp(lo, hi));
    let mass_values: Vec<f64> = masses
        .iter()
        .flat_map(|m| MASS_FACTORS.iter().map(move |f| keep(m * f)))
        .collect();
    let grid = Grid::new(vec![
        Axis::numbers("mass", mass_values)?,
        Axis::numbers("opening", openings.to_vec())?,
    ])?;
    let mut rows: Vec<Row> = Vec::new();
    let Ok(_) = study::run(base, &grid, &mut (), &mut rows);
    let no = openings.len();
    let metrics = |k: usize| rows.get(k).and_then(Row::metrics);
    let mut cells = Vec::with_capacity(masses.len() * no);
    for (im, &m) in masses.iter().enumerate() {
        for (io, &o) in openings.iter().enumerate() {
            let at = |j: usize| (3 * im + j) * no + io;
            cells.push(Cell {
                opening_m: o,
                mass_kg: m,
                runs: [metrics(at(0)), metrics(at(1)), metrics(at(2))],
                failure: rows
                    .get(at(1))
                    .and_then(|r| r.result.as_ref().err().cloned()),
            });
        }
    }
    Ok(cells)
}

/// One row of the control table (SI; `None` where the run failed).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ControlRow {
    /// The spool's opening, m.
    pub opening_m: f64,
    /// The rod's mean speed in the steady window before the falling edge (unsigned; `None`: the run failed), m/s.
    pub steady_speed_m_s: Option<f64>,
    /// The moving mass, kg.
    pub mass_kg: f64,
    /// Switch the valve off this far before the target (|stopping distance|).
    pub switch_off_lead_m: Option<f64>,
    /// Lead at mass −10 % and +10 %.
    pub lead_mass_minus_10_m: Option<f64>,
    /// The lead at mass +10 %, m.
    pub lead_mass_plus_10_m: Option<f64>,
    /// max − min of the three leads.
    pub lead_spread_m: Option<f64>,
    /// Signed stopping distance (x at rest − x at the falling edge) at the nominal mass.
    pub stopping_distance_m: Option<f64>,
    /// From the falling edge until the speed stays below v_stop (`None`: the run failed), s.
    pub braking_time_s: Option<f64>,
}

/// The switch-off leads of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlTable {
    /// The design the table is for.
    pub design: Design,
    /// The spool law: `ramp` or `first-order`.
    pub response_model: String,
    /// The stroke: `extend` or `retract`.
    pub direction: String,
    /// One row per opening and mass.
    pub rows: Vec<ControlRow>,
}

impl ControlTable {
    /// Rows from the cells of [`study()`].
    pub(crate) fn from_cells(problem: &Problem, cells: &[Cell]) -> Self {
        let rows = cells
            .iter()
            .map(|c| {
                let lead = |j: usize| c.runs[j].map(|m| m.stopping_distance_m.abs());
                let leads: Vec<f64> = (0..3).filter_map(lead).collect();
                let spread = (leads.len() == 3).then(|| {
                    leads.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                        - leads.iter().cloned().fold(f64::INFINITY, f64::min)
                });
                ControlRow {
                    opening_m: c.opening_m,
                    steady_speed_m_s: c.nominal().map(|m| m.steady_speed_m_s),
                    mass_kg: c.mass_kg,
                    switch_off_lead_m: lead(1),
                    lead_mass_minus_10_m: lead(0),
                    lead_mass_plus_10_m: lead(2),
                    lead_spread_m: spread,
                    stopping_distance_m: c.nominal().map(|m| m.stopping_distance_m),
                    braking_time_s: c.nominal().map(|m| m.braking_time_s),
                }
            })
            .collect();
        Self {
            design: Design::of(problem),
            response_model: problem.response_model.name().into(),
            direction: problem.direction.name().into(),
            rows,
        }
    }
}
