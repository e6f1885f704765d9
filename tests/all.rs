//! The integration tests, one binary: every file of `tests/` is a module of this crate (a test
//! binary per file linked the whole library once per file). Run one file's tests with a filter,
//! `cargo test --test all kernel::`, and the long runs with `cargo test --test all -- --ignored`.

mod common;

mod answers;
mod basins;
mod cli;
mod control;
mod convergence;
mod envelope;
mod envelope_brute;
mod figures;
mod files;
mod fit;
mod fmu;
mod front_door;
mod full_range;
mod fuzz;
mod help;
mod input;
mod kernel;
mod layers;
mod messages;
mod optimize;
mod options;
mod physics;
mod profile;
mod rating;
mod readme;
mod reference;
mod report;
mod results;
mod rule_files;
mod serve;
mod shard;
mod solver_physics;
mod sweep;
mod target_range;
mod validate;
