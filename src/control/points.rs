//! The envelope's points (a mass, a direction, a target and a corner of the uncertainty box) and
//! the problem of each for a design: the move's start, its direction, the mass and the uncertain
//! parameters' values; the rule of a direction at a point's target; the physics every point is
//! landed and checked under, and the masses and targets between the envelope's, where the rule
//! is checked besides them.

use super::ControlSpec;
use crate::optimize::Design;
use crate::problem::{Direction, Physics, Problem};
use crate::simulate::SwitchOffRule;

/// The physics every point is landed and checked under: the problem's, and realistic physics
/// when the real-oil check applies.
pub(crate) fn physics_sets(base: &Problem, spec: &ControlSpec) -> Vec<Physics> {
    if real_check(base, spec) {
        vec![base.physics, Physics::Realistic]
    } else {
        vec![base.physics]
    }
}

/// `+1` extending, `−1` retracting.
pub(crate) fn sense(d: Direction) -> f64 {
    match d {
        Direction::Extend => 1.0,
        Direction::Retract => -1.0,
    }
}

/// One point of the envelope: a load, a direction, a target and a parameter set.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MovePoint {
    /// The moving mass, kg.
    pub mass_kg: f64,
    /// The stroke: `extend` or `retract`.
    pub direction: Direction,
    /// The envelope's target the point moves to (forward) or back from (the return move, whose
    /// own target is the start), m.
    pub target_m: f64,
    /// The corner of the uncertainty box (bit `i` set: parameter `i` at its upper end), `None`
    /// for the nominal parameters (the optimizer's `Point::corner`).
    pub corner: Option<u32>,
}

impl MovePoint {
    /// A nominal point.
    pub(crate) fn nominal(mass_kg: f64, direction: Direction, target_m: f64) -> Self {
        Self {
            mass_kg,
            direction,
            target_m,
            corner: None,
        }
    }
}

/// The parameter sets of the envelope: the nominal one, then every corner of the uncertainty
/// box.
pub(crate) fn parameter_sets(spec: &ControlSpec) -> Vec<Option<u32>> {
    let k = spec.uncertain.len() as u32;
    let corners = if k == 0 { 0 } else { 1u32 << k };
    std::iter::once(None)
        .chain((0..corners).map(Some))
        .collect()
}

/// The uncertain parameters' values at `corner` (nominal values for `None`).
pub(crate) fn corner_values(spec: &ControlSpec, corner: Option<u32>) -> Vec<(String, f64)> {
    spec.uncertain
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let v = match corner {
                None => u.nominal,
                Some(bits) if bits & (1 << i) != 0 => u.hi,
                Some(_) => u.lo,
            };
            (u.name.clone(), v)
        })
        .collect()
}

/// The envelope's points: every mass in every direction to every target at every parameter set.
/// The one place that says what the envelope is (the optimizer's masses × directions ×
/// uncertainty, with the targets as its braking positions).
pub(crate) fn envelope(spec: &ControlSpec) -> Vec<MovePoint> {
    at_points(spec, &spec.masses_kg, &spec.targets_m)
}

/// `masses` in every direction to every one of `targets` at every parameter set.
pub(crate) fn at_points(spec: &ControlSpec, masses: &[f64], targets: &[f64]) -> Vec<MovePoint> {
    let sets = parameter_sets(spec);
    let mut out = Vec::new();
    for &direction in &spec.directions {
        for &mass_kg in masses {
            for &target_m in targets {
                for &corner in &sets {
                    out.push(MovePoint {
                        mass_kg,
                        direction,
                        target_m,
                        corner,
                    });
                }
            }
        }
    }
    out
}

/// The points between the envelope's, where the rule is checked besides them: the masses
/// between the envelope's at each of its targets, and the targets between its targets at each
/// of its masses.
pub(crate) fn in_between(spec: &ControlSpec) -> Vec<MovePoint> {
    let mut out = at_points(spec, &between(&spec.masses_kg), &spec.targets_m);
    out.extend(at_points(spec, &spec.masses_kg, &between(&spec.targets_m)));
    out
}

/// `rule` (a direction's table, written for the move's target) at the target of `at`'s move.
pub(crate) fn rule_at(spec: &ControlSpec, rule: &SwitchOffRule, at: &MovePoint) -> SwitchOffRule {
    SwitchOffRule {
        target_m: spec.move_at(at).1,
        ..rule.clone()
    }
}

/// The problem of one envelope point for a design: the move's start, direction and mass.
pub(crate) fn point_problem(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    at: &MovePoint,
) -> Problem {
    let mut p = design.apply(base);
    let (start, _) = spec.move_at(at);
    p.params.mass = at.mass_kg;
    p.params.initial_position = Some(start);
    p.direction = at.direction;
    p.params.switch_off_position = None;
    for (name, v) in corner_values(spec, at.corner) {
        // Uncertain::parse checked the name and that the box lies within the allowed range.
        let _ = p.set_value(&name, Some(v));
    }
    p
}

/// The problem of one envelope point under `physics`.
pub(crate) fn point_problem_under(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    at: &MovePoint,
    physics: Physics,
) -> Problem {
    let mut p = point_problem(base, spec, design, at);
    if physics != p.physics {
        p.apply_physics(physics);
    }
    p
}

/// Whether the real-oil check applies: asked for, and the problem's physics is the paper's.
pub(crate) fn real_check(base: &Problem, spec: &ControlSpec) -> bool {
    spec.realistic_check && base.physics == Physics::Paper
}

/// Values between an envelope's values (midpoints: masses or targets), where the rule is
/// checked besides them.
pub(crate) fn between(masses: &[f64]) -> Vec<f64> {
    let mut m = masses.to_vec();
    m.sort_by(f64::total_cmp);
    m.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
}
