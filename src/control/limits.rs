//! How much of each limit a control answer uses (the tolerance under either physics, pmax, the
//! real-oil peak, the stroke margin), which are active, and the advice on the scan: what it
//! costs of the tolerance, the longest scan time that would do, the tolerance it needs.

use super::evaluate::Evaluated;
use super::timing::scan_spread_m;
use super::verify::Check;
use super::ControlSpec;
use crate::simulate::{Controller, SwitchBy};

/// The tolerance is reported as active when the answer uses this fraction of it or more (the
/// search keeps the design points within [`DESIGN_TOLERANCE_FRACTION`](super::DESIGN_TOLERANCE_FRACTION) of it, the masses in
/// between may come closer).
pub(crate) const ACTIVE_TOLERANCE_USE: f64 = 0.85;
/// The other limits (pmax, the real-oil peak, the stroke margin) are reported as active when
/// their use reaches this fraction: the search runs up to them.
pub(crate) const ACTIVE_LIMIT_USE: f64 = 0.97;

/// One limit of the answer and how much of it is used.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LimitUse {
    /// `tolerance` (the landing under either physics), `pmax`, `real-oil peak`,
    /// `stroke margin`.
    pub name: &'static str,
    /// Fraction of the limit used at the worst point (1: on it).
    pub used: f64,
    /// Whether the limit binds.
    pub active: bool,
}

/// How far the answer is from each limit, and the advice on the scan: what the scan costs of
/// the tolerance, the largest scan time that would do at the answer's speed, the tolerance the
/// scan needs, and whether compare switching is needed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LimitsUsed {
    /// How much of each limit is used.
    pub uses: Vec<LimitUse>,
    /// The landing error with realistic physics is the larger one (the tolerance binds through
    /// real oil).
    pub tolerance_binds_realistic: bool,
    /// Half the scan's spread at the answer's top speed, m (0 by compare or without a scan).
    pub scan_spread_m: f64,
    /// The rule's own largest error (the fit, without the scan's spread), m.
    pub fit_error_m: f64,
    /// The answer's top speed at a decision, m/s.
    pub speed_m_s: f64,
    /// The longest scan time with which scan switching lands this design within the
    /// tolerance, s (`None` when even the ideal controller does not: the fit alone is too
    /// coarse).
    pub largest_scan_time_s: Option<f64>,
    /// The tolerance scan switching needs at this scan time for this design, m.
    pub tolerance_needed_m: f64,
    /// Scan switching suffices at this scan time and tolerance (else `--switch-by compare`,
    /// a shorter task or a looser tolerance is needed).
    pub scan_suffices: bool,
}

/// The limits of the answer (see [`LimitsUsed`]).
pub fn limits(spec: &ControlSpec, best: &Evaluated, checks: &[Check], real: bool) -> LimitsUsed {
    let worst = |f: &dyn Fn(&Check) -> f64| checks.iter().map(f).fold(0.0, f64::max);
    let paper_land = worst(&|c| c.error_m.abs()) / spec.tolerance_m;
    let real_land = worst(&|c| {
        c.realistic
            .as_ref()
            .map_or(0.0, |r| r.worst_error_m().abs())
    }) / spec.tolerance_m;
    let pmax_use = worst(&|c| c.runs.peak_pressure_pa) / spec.pmax_pa;
    let margin_use = worst(&|c| spec.stroke_margin_m / c.runs.stroke_margin_m.max(1e-12));
    let mut uses = vec![
        ("tolerance", paper_land.max(real_land)),
        ("pmax", pmax_use),
        ("stroke margin", margin_use),
    ];
    if real {
        let peak = worst(&|c| c.realistic_peak_pa().unwrap_or(f64::INFINITY)) / spec.pmax_pa;
        uses.push(("real-oil peak", peak));
    }
    let speed = best.top_speed_m_s();
    let fit = best.worst_fit_error_m();
    let t = &spec.timing;
    let spread = scan_spread_m(t, speed);
    let room = spec.tolerance_m - fit;
    let needed = fit
        + scan_spread_m(
            &Controller {
                switch_by: SwitchBy::Scan,
                ..*t
            },
            speed,
        );
    LimitsUsed {
        uses: uses
            .into_iter()
            .map(|(name, used)| LimitUse {
                name,
                used,
                active: used
                    >= if name == "tolerance" {
                        ACTIVE_TOLERANCE_USE
                    } else {
                        ACTIVE_LIMIT_USE
                    },
            })
            .collect(),
        tolerance_binds_realistic: real_land > paper_land,
        scan_spread_m: spread,
        fit_error_m: fit,
        speed_m_s: speed,
        largest_scan_time_s: (room > 0.0 && speed > 0.0).then(|| 2.0 * room / speed),
        tolerance_needed_m: needed,
        scan_suffices: needed <= spec.tolerance_m,
    }
}
