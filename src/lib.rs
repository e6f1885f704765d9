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

// Every public item, field and variant is documented; deny (not warn) so that a new undocumented
// one fails the build instead of adding a warning nobody reads.
#![deny(missing_docs)]

// The bottom layers are the crate `advisor-kernel` (compiled optimised in every profile: see
// its header), re-exported under their own names so that every path reads `advisor::model`,
// `crate::model` inside this crate.
pub use advisor_kernel::{
    cosim, digest, interrupt, limits, metrics, model, numerics, params, problem, simulate, solver,
    spelling, units, validate,
};
pub use advisor_kernel::{Metrics, Problem, SimError, SimulateOptions, Simulation};

pub mod analysis;
pub mod calibrate;
pub mod contract;
pub mod control;
pub mod duty;
pub mod files;
pub mod fmu;
pub mod optimize;
pub mod progress;
pub mod report;
pub mod request;
pub mod study;
pub mod surrogate;

pub use request::{run_optimize as optimize, OptimizeAnswer, OptimizeRequest, RequestError};
