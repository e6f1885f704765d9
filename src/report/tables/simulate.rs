//! `advisor simulate`: the run's header, its metrics, its warnings and the solver's counts.

use super::{header, metrics_table};
use crate::problem::Problem;
use crate::simulate::Simulation;
use crate::spelling::{sentences, Spelling};
use std::fmt::Write;

/// `simulate` table; the wall time only with `--timing` (`wall_time_s`).
pub fn simulation_table(
    p: &Problem,
    sim: &Simulation,
    wall_time_s: Option<f64>,
    spelling: &dyn Spelling,
) -> String {
    let mut s = String::new();
    header(&mut s, "advisor simulate", p);
    metrics_table(&mut s, &sim.metrics);
    if !sim.warnings.is_empty() {
        let _ = writeln!(s, "warnings:");
        for w in sentences(&sim.warnings, spelling) {
            let _ = writeln!(s, "  - {w}");
        }
    }
    let st = &sim.stats;
    let _ = writeln!(
        s,
        "solver: {}, rtol {:e}: {} steps ({} rejected), {} rhs and {} Jacobian evaluations{}",
        p.method.label(),
        p.params.rtol,
        st.steps,
        st.rejected_steps,
        st.rhs_evaluations,
        st.jacobian_evaluations,
        wall_time_s.map_or(String::new(), |t| format!(", {:.2} ms", t * 1e3))
    );
    s
}
