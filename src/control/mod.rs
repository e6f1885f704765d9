//! Control programs: the valve settings and the switch-off rule that stop the rod on a target,
//! for every load of an envelope, in the least cycle time, as a PLC applies them.
//!
//! A control program switches the valve on, watches the rod and switches off when the distance
//! still to go falls to a lead. The lead is the rod's run-out after the decision (the travel
//! while the I/O delay passes and the spool closes, plus the braking), which grows with the
//! speed and the mass. The controller can measure the speed but not the load, so the rule is a
//! table speed → lead ([`SwitchOffRule`](crate::simulate::SwitchOffRule), linear between points, monotone).
//!
//! **The controller** ([`ControlSpec::timing`], a [`Controller`](crate::simulate::Controller) without its offset) sees the
//! rod at scan instants `t_on + offset + k·T` (task period `T`, offset unknown) and the valve
//! follows its decision `D` later (input filtering plus output delay). With
//! [`SwitchBy::Scan`](crate::simulate::SwitchBy::Scan) the decision is the first scan at which the rule holds: if the continuous
//! crossing of the rule is at `t*`, every offset decides in `[t*, t* + T)`, so the landing over
//! all offsets is that of a continuous trigger delayed by `δ ∈ [D, D + T)`; at a steady approach
//! the landing grows monotonically with `δ` (by about `|v|·dδ`), so it spreads over `|v|·T`
//! and its ends are those of `δ = D` and `δ = D + T`. With [`SwitchBy::Compare`](crate::simulate::SwitchBy::Compare) the block
//! writes the compare position once per move and the hardware switches at the crossing
//! itself: `δ = D` whatever the offset.
//!
//! For one design:
//!
//! 1. **Leads.** At each envelope point (a mass, a direction and a target; `envelope`: a
//!    target range is the program's range of braking positions) the lead that
//!    lands exactly on target with the centred delay (`centred_delay_s`: `D + T/2` by scan,
//!    `D` by compare) is found by the fixed point `lead ← lead + s·(x_final − x_target)` on
//!    position-triggered runs (`s = ±1` by direction); the run-out barely depends on where the
//!    decision falls, so two or three runs settle it to `LEAD_SETTLE_FRACTION` of the
//!    tolerance. When the real-oil check applies (`real_check`) every point is landed under
//!    realistic physics too, and both landings enter the fit: the rule must hold with either.
//! 2. **Rule.** Per direction, the points are grouped by speed at the decision (points closer
//!    than `SPEED_RESOLUTION_M_S` are one table point: a controller cannot tell them apart)
//!    and the leads fitted by the minimax isotonic regression
//!    `f_i = (max_{j≤i} L_j + min_{j≥i} L_j)/2`, the monotone table whose largest error
//!    `max |f(v_k) − L_k|` is least. A point's positioning error under the rule is
//!    `s·(L_k − f(v_k)) ± w_k`, `w_k = |v_k|·T/2` by scan (`scan_spread_m`), 0 by compare.
//! 3. **Merit.** Objective: the worst cycle time (rising edge to the stop) over the envelope.
//!    Constraints as normalised values `g ≤ 0`: `peak/(0.998·pmax) − 1`
//!    (`DESIGN_PEAK_FRACTION`: a margin for the scan offsets the search does not run),
//!    `(|error| + w)/(0.9·tolerance) − 1` (`DESIGN_TOLERANCE_FRACTION`: a margin for the
//!    masses between the design points), `1 − margin/margin_required` at every point and
//!    physics; a run that fails (end of stroke, target never reached) violates by
//!    `crate::optimize::FAILED_RUN_VIOLATION`. The rule itself is then simulated at every
//!    design point and physics with the centred delay, and its peak and its error (plus `w`)
//!    must meet pmax and the tolerance too: it decides up to the tolerance away from the
//!    landing run, and the fastest designs lie on the pressure limit, where that moves the peak.
//!
//! The design search ([`search`]) ranks designs by feasibility rules over the optimizer's
//! design space and bounds ([`crate::optimize::DesignSpace`]): a first batch of the pressure
//! edge (the optimizer's baseline bisection, `crate::optimize::baseline_with`, at several
//! response times), the centre and a Latin hypercube, then runs placed by constrained
//! expected improvement on kriging models, over the whole space and then in a trust region
//! around the best design (each phase an argmin `Solver`).
//!
//! **Checks.** The answer is then simulated under the rule as the PLC applies it
//! ([`crate::simulate::simulate_controlled`]) at the envelope points and at the masses and
//! targets between them, under each physics, at `offsets` scan offsets spread evenly over one period: enough
//! that the landing moves by at most `OFFSET_GAP_FRACTION` of the tolerance from one offset
//! to the next (measured on the runs and doubled where it is not); the offsets' runs share their
//! approach ([`Proof`]). Where an in-between point
//! lands outside the tolerance its own lead becomes a table point (`MAX_REFINEMENTS` times at
//! most). How the peak moves with the braking position is measured at the worst point of each
//! direction (`position_checks`: two runs a direction).
//!
//! **Where each step lives.** [`spec`](ControlSpec): what the program must achieve and its
//! validation; `points`: the envelope's points and their problems; `timing`: the scan's
//! window, the offsets and the runs over them (`run_offsets`); `landing`: the lead of one
//! point (`land`); `fit`: the rule fit (`fit_rule`); `evaluate`: one design's merit
//! (`evaluate()`); [`search`]: the design search; `verify`: the checks (`verify()`);
//! `fragility` and `limits`: how far to trust the answer; `position`: the peak against the
//! braking position (`position_checks`); `driver`: [`control()`], which runs
//! them in that order. [`rule_file`], [`st`] and [`program`] carry the answer to the PLC.

mod driver;
mod evaluate;
mod fit;
mod fragility;
mod landing;
mod limits;
mod points;
mod position;
pub mod program;
pub mod replay;
pub mod rule_file;
pub mod search;
mod spec;
pub mod st;
mod timing;
mod verify;

pub use driver::*;
pub use evaluate::*;
pub(crate) use fit::*;
pub use fragility::*;
pub use landing::*;
pub use limits::*;
pub use points::*;
pub use spec::*;
pub use timing::*;
pub use verify::*;
