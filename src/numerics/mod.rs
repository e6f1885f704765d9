//! Shared numerics that know no hydraulics: the convex QP and constrained least squares behind
//! the surrogates' shape constraints and the optimizer's trust-region step ([`qp`]), the
//! paper's accuracy measures RMSE, RRMSE and rating (eqs. 13–14, [`accuracy`]) used by the
//! validation against measurements and by the surrogates' cross-validation, tables of rows
//! held as text ([`table`]: a sweep CSV read back for plots and fits), and bisection on a
//! pass/fail test as an argmin solver ([`bisect`]: the optimizer's baseline, the surrogates'
//! inverse questions).
//!
//! This layer sits beside the generic ODE solver, above units and parameters and below the
//! model: nothing here imports a model, a simulation or a report.

pub mod accuracy;
pub mod bisect;
pub mod qp;
pub mod table;
