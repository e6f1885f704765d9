//! Simulate one design of the paper's actuator and print its metrics.
//!
//! ```sh
//! cargo run --release --example simulate
//! ```
//!
//! The problem starts from the paper's parameters (Table 1 with SPEC §1's values); a design is
//! set like a problem file or `--set` would set it, with units.

use advisor::{simulate, Problem, SimulateOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut problem = Problem::default();
    problem.set_text("mass", "47kg")?;
    problem.set_text("opening", "0.42mm")?;
    problem.set_text("response_time", "30ms")?;
    let run = simulate(&problem, &SimulateOptions::default())?;
    let m = &run.metrics;
    println!("design: m = 47 kg, opening 0.42 mm, spool response time 30 ms");
    println!("steady speed       {:.4} m/s", m.steady_speed_m_s);
    println!("braking time       {:.4} s", m.braking_time_s);
    println!(
        "peak pressure      {:.3} MPa (chamber {}, t = {:.4} s)",
        m.peak_pressure_pa / 1e6,
        m.peak_chamber,
        m.peak_time_s
    );
    println!("min pressure       {:.3} MPa", m.min_pressure_pa / 1e6);
    println!("stopping distance  {:.3} mm", m.stopping_distance_m * 1e3);
    println!("speed fluctuations {}", m.speed_fluctuations);
    for w in &run.warnings {
        println!("warning: {w}");
    }
    Ok(())
}
