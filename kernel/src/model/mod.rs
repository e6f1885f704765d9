//! The physics of the actuator, one file per component (SPEC §1; paper §3):
//! [`valve`] (orifice law, throttles, spool response), [`cylinder`] (chambers),
//! [`friction`] (LuGre) and [`actuator`] (state, right-hand side, Jacobian).
//!
//! No I/O here; every quantity is SI.

pub mod actuator;
pub mod cylinder;
pub mod end_stop;
pub mod friction;
pub mod liquid;
pub mod valve;
