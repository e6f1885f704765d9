//! A small parameter study: braking time and peak pressure over mass × spool response time,
//! evaluated in parallel and delivered in grid order (the last axis varies fastest).
//!
//! ```sh
//! cargo run --release --example sweep
//! ```

use advisor::study::{self, Axis, Grid, Row};
use advisor::Problem;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base = Problem::default();
    let grid = Grid::new(vec![
        Axis::numbers("mass", vec![17.0, 37.0, 57.0])?,
        Axis::numbers("response_time", vec![0.0, 0.02, 0.05])?,
    ])?;
    let mut rows: Vec<Row> = Vec::new();
    let summary = study::run(&base, &grid, &mut (), &mut rows)?;
    println!("mass_kg  response_time_ms  braking_time_s  peak_pressure_mpa");
    for (row, idx) in rows.iter().zip(0..) {
        let at = grid.indices(idx);
        let (mass, t_sp) = ([17.0, 37.0, 57.0][at[0]], [0.0, 20.0, 50.0][at[1]]);
        match row.metrics() {
            Some(m) => println!(
                "{mass:>7}  {t_sp:>16}  {:>14.4}  {:>17.3}",
                m.braking_time_s,
                m.peak_pressure_pa / 1e6
            ),
            None => println!("{mass:>7}  {t_sp:>16}  failed"),
        }
    }
    println!("{} points, {} failed", summary.points, summary.failed);
    Ok(())
}
