//! `advisor-kernel`: the bottom layers of `advisor`, compiled as a crate of their own.
//!
//! What is here: units and the parameter table ([`units`], [`params`]), the validated problem
//! ([`problem`]), the generic stiff solver ([`solver`], RODAS4), the shared numerics
//! ([`numerics`]), the actuator model of `docs/spec.md` ([`model`]: valve, cylinder, fluid, end
//! stops), one simulation and its metrics ([`simulate`](mod@simulate), [`metrics`]), the
//! co-simulation step behind the FMU ([`cosim`]) and the comparison with a measured record
//! ([`validate`]). Nothing here prints, parses a command line or runs a study.
//!
//! Why a crate of its own: this is the code every test and every answer runs millions of times,
//! so it is compiled optimised in every profile, while the layers above it (studies, the
//! optimizer, reports, requests, the command line) are mostly formatting and bookkeeping that a
//! test build compiles at a low optimisation level in a fraction of the time. Embedders use it
//! through `advisor`, which re-exports every module under the same path (`advisor::model`, ...).

// Every public item, field and variant is documented; deny (not warn) so that a new undocumented
// one fails the build instead of adding a warning nobody reads.
#![deny(missing_docs)]

pub mod cosim;
pub mod digest;
pub mod interrupt;
pub mod limits;
pub mod metrics;
pub mod model;
pub mod numerics;
pub mod params;
pub mod problem;
pub mod simulate;
pub mod solver;
pub mod spelling;
pub mod units;
pub mod validate;

pub use metrics::Metrics;
pub use problem::Problem;
pub use simulate::{simulate, Options as SimulateOptions, SimError, Simulation};
