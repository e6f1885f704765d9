//! The rule fit: per direction, the landings are grouped by speed at the decision (points closer
//! than [`SPEED_RESOLUTION_M_S`] are one table point: a controller cannot tell them apart) and
//! the leads fitted by the minimax isotonic regression
//! `f_i = (max_{j≤i} L_j + min_{j≥i} L_j)/2`, the monotone table whose largest error
//! `max |f(v_k) − L_k|` is least.

use super::evaluate::Evaluated;
use super::{ControlSpec, RuleKind};
use crate::simulate::SwitchOffRule;

/// Switch-off speeds closer than this share one table point, m/s (a speed measurement on a
/// PLC resolves a few mm/s at best).
pub(crate) const SPEED_RESOLUTION_M_S: f64 = 0.005;

/// Fit the rule of one direction to its landings (module docs, step 2).
pub(crate) fn fit_rule(target_m: f64, landings: &[(f64, f64)], kind: RuleKind) -> SwitchOffRule {
    let mut pts: Vec<(f64, f64)> = landings.to_vec();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Group by speed: (mean speed, min lead, max lead).
    let mut groups: Vec<(f64, f64, f64, usize)> = Vec::new();
    for &(v, l) in &pts {
        let join = kind == RuleKind::ConstantLead
            || groups
                .last()
                .is_some_and(|g| v - g.0 / g.3 as f64 <= SPEED_RESOLUTION_M_S);
        match groups.last_mut() {
            Some(g) if join => {
                g.0 += v;
                g.1 = g.1.min(l);
                g.2 = g.2.max(l);
                g.3 += 1;
            }
            _ => groups.push((v, l, l, 1)),
        }
    }
    let n = groups.len();
    // Minimax isotonic fit: midpoint of the running max of minima... of the prefix max of the
    // highest leads and the suffix min of the lowest.
    let mut prefix_max = vec![0.0; n];
    let mut acc = f64::NEG_INFINITY;
    for (i, g) in groups.iter().enumerate() {
        acc = acc.max(g.2);
        prefix_max[i] = acc;
    }
    let mut suffix_min = vec![0.0; n];
    let mut acc = f64::INFINITY;
    for i in (0..n).rev() {
        acc = acc.min(groups[i].1);
        suffix_min[i] = acc;
    }
    let speeds: Vec<f64> = groups.iter().map(|g| g.0 / g.3 as f64).collect();
    let leads: Vec<f64> = (0..n)
        .map(|i| (0.5 * (prefix_max[i] + suffix_min[i])).max(0.0))
        .collect();
    SwitchOffRule {
        target_m,
        speeds_m_s: speeds,
        leads_m: leads,
    }
}

/// Would one lead per direction (the midrange of the landing leads) keep every landing within
/// the tolerance?
pub(crate) fn constant_lead_enough(spec: &ControlSpec, e: &Evaluated) -> bool {
    spec.directions.iter().all(|&d| {
        let leads: Vec<(f64, f64)> = e
            .points
            .iter()
            .filter(|p| p.landing.point.direction == d)
            .map(|p| (p.landing.lead_m, p.spread_m))
            .collect();
        let lo = leads.iter().map(|l| l.0).fold(f64::INFINITY, f64::min);
        let hi = leads.iter().map(|l| l.0).fold(f64::NEG_INFINITY, f64::max);
        let spread = leads.iter().map(|l| l.1).fold(0.0, f64::max);
        leads.is_empty() || 0.5 * (hi - lo) + spread <= spec.tolerance_m
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimax_isotonic_fit_halves_the_largest_violation() {
        // Leads fall from 3 to 1 mm between two speeds: the monotone fit with the least largest
        // error is flat at 2 mm there (error 1 mm each); the last point keeps its own lead.
        let r = fit_rule(
            0.6,
            &[(0.5, 3e-3), (0.6, 1e-3), (0.9, 5e-3)],
            RuleKind::SpeedTable,
        );
        assert_eq!(r.speeds_m_s, vec![0.5, 0.6, 0.9]);
        for (a, b) in r.leads_m.iter().zip([2e-3, 2e-3, 5e-3]) {
            assert!((a - b).abs() < 1e-15, "{:?}", r.leads_m);
        }
        // Speeds within the resolution are one point at their mean speed, midrange lead.
        let r = fit_rule(0.6, &[(0.8, 1e-3), (0.802, 2e-3)], RuleKind::SpeedTable);
        assert_eq!(r.speeds_m_s.len(), 1);
        assert!((r.speeds_m_s[0] - 0.801).abs() < 1e-12);
        assert!((r.leads_m[0] - 1.5e-3).abs() < 1e-15);
        // A constant lead is one point whatever the speeds.
        let r = fit_rule(0.6, &[(0.5, 1e-3), (0.9, 4e-3)], RuleKind::ConstantLead);
        assert_eq!(r.leads_m, vec![2.5e-3]);
    }
}
