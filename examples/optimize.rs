//! The headline question: the fastest-braking design of the paper's actuator at 47 kg under a
//! 20.63 MPa pressure limit, against the baseline (instant spool, no throttles): the question
//! `advisor optimize --pmax 20.63MPa --mass 47` asks, through the same front door, so it prints
//! the same recommendation.
//!
//! ```sh
//! cargo run --release --example optimize
//! ```

use advisor::{optimize, OptimizeRequest, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut problem = Problem::default();
    problem.set_text("mass", "47kg")?;
    let answer = optimize(&OptimizeRequest::new(problem, 20.63e6))?;
    let r = &answer.result.result;
    println!("feasible: {}", r.feasible);
    println!("required speed: {:.4} m/s", r.required_speed_m_s);
    let d = &r.best.design;
    println!(
        "recommended design: opening {:.4} mm, spool response time {:.2} ms, throttles A/B {:?} / {:?} m2",
        d.opening_m * 1e3,
        d.response_time_s * 1e3,
        d.throttle_a_m2,
        d.throttle_b_m2
    );
    if let Some(m) = r.best.metrics() {
        println!(
            "braking time {:.4} s, peak pressure {:.3} MPa",
            m.braking_time_s,
            m.peak_pressure_pa / 1e6
        );
    }
    if let Some(b) = r.baseline.as_ref().and_then(|b| b.metrics()) {
        println!("baseline braking time {:.4} s", b.braking_time_s);
    }
    println!("{} simulations", r.evaluations);
    Ok(())
}
