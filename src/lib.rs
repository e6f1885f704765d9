//! `advisor`: a design advisor for hydraulic actuators with discrete control.
//!
//! A 4/3 spool valve switched by a pulse command drives an asymmetric single-rod cylinder; the
//! crate simulates the braking that follows the valve closing (the lumped model of
//! `shared/SPEC.md`, after the paper "Study on the braking process of the hydraulic actuator with
//! discrete control") and answers design questions on top of it.
//!
//! Data flows one way: [`problem`] (validated SI input, parameter table in [`params`], units in
//! [`units`]) → [`simulate`] (kernel: [`model`] + [`solver`] + [`metrics`]) → outputs.

pub mod analysis;
pub mod calibrate;
pub mod contract;
pub mod control;
pub mod cosim;
pub mod fmu;
pub mod metrics;
pub mod model;
pub mod numerics;
pub mod optimize;
pub mod params;
pub mod problem;
pub mod progress;
pub mod report;
pub mod simulate;
pub mod solver;
pub mod spelling;
pub mod study;
pub mod surrogate;
pub mod units;
pub mod validate;
