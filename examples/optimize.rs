//! The headline question: the fastest-braking design of the paper's actuator at 47 kg under a
//! 20.63 MPa pressure limit, against the baseline (instant spool, no throttles).
//!
//! ```sh
//! cargo run --release --example optimize
//! ```

use advisor::{optimize, OptimizeSettings, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut problem = Problem::default();
    problem.set_text("mass", "47kg")?;
    let settings = OptimizeSettings::new(20.63e6);
    // `()` observes nothing; the command line draws its progress bar through an observer.
    let result = optimize(&problem, &settings, &mut ())?;
    println!("feasible: {}", result.feasible);
    println!("required speed: {:.4} m/s", result.required_speed_m_s);
    let d = &result.best.design;
    println!(
        "design: opening {:.4} mm, spool response time {:.2} ms, throttles A/B {:?} / {:?} m2",
        d.opening_m * 1e3,
        d.response_time_s * 1e3,
        d.throttle_a_m2,
        d.throttle_b_m2
    );
    if let Some(m) = result.best.metrics() {
        println!(
            "braking time {:.4} s, peak pressure {:.3} MPa",
            m.braking_time_s,
            m.peak_pressure_pa / 1e6
        );
    }
    if let Some(b) = result.baseline.as_ref().and_then(|b| b.metrics()) {
        println!("baseline braking time {:.4} s", b.braking_time_s);
    }
    println!("{} simulations", result.evaluations);
    Ok(())
}
