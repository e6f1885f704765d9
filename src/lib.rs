//! `advisor`: a design advisor for hydraulic actuators with discrete control.
//!
//! A 4/3 spool valve switched by a pulse command drives an asymmetric single-rod cylinder; the
//! crate simulates the braking that follows the valve closing (the lumped model of
//! `docs/spec.md`, after the paper "Study on the braking process of the hydraulic actuator with
//! discrete control") and answers design questions on top of it.
//!
//! Data flows one way: [`problem`] (validated SI input, parameter table in [`params`], units in
//! [`units`]) → [`simulate`](mod@simulate) (kernel: [`model`] + [`solver`] + [`metrics`]) → outputs.
//!
//! # Front door
//!
//! The types most embedders need are re-exported here: a [`Problem`] (the paper's actuator by
//! default, changed with [`Problem::set_text`] or a problem file, [`Problem::from_toml`]),
//! [`simulate()`] with its [`SimulateOptions`] giving a [`Simulation`] and its [`Metrics`], and
//! [`optimize()`] with its [`OptimizeRequest`] (the question `advisor optimize` asks, with its
//! envelope, limits and checks; every door asks through [`request`]). One design, simulated:
//!
//! ```
//! use advisor::{simulate, Problem, SimulateOptions};
//! let mut problem = Problem::default(); // the paper's actuator, Table 1
//! problem.set_text("opening", "0.42mm")?;
//! let run = simulate(&problem, &SimulateOptions::default())?;
//! assert!(run.metrics.braking_time_s > 0.0 && run.metrics.peak_pressure_pa > 1e6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! More in `examples/`: `simulate.rs` (one design's metrics), `sweep.rs` (a parameter study),
//! `optimize.rs` (the fastest-braking design under a pressure limit); run one with
//! `cargo run --release --example simulate`.

pub mod analysis;
pub mod calibrate;
pub mod contract;
pub mod control;
pub mod cosim;
pub mod fmu;
pub mod interrupt;
pub mod limits;
pub mod metrics;
pub mod model;
pub mod numerics;
pub mod optimize;
pub mod params;
pub mod problem;
pub mod progress;
pub mod report;
pub mod request;
pub mod simulate;
pub mod solver;
pub mod spelling;
pub mod study;
pub mod surrogate;
pub mod units;
pub mod validate;

pub use metrics::Metrics;
pub use problem::Problem;
pub use request::{run_optimize as optimize, OptimizeAnswer, OptimizeRequest, RequestError};
pub use simulate::{simulate, Options as SimulateOptions, SimError, Simulation};
