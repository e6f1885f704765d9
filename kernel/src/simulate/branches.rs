//! Runs of one problem and rule that differ only in their controller (a PLC's scan offsets),
//! sharing one approach: the command is on and the rod moves the same way in every run until
//! the first falling edge, so the on-phase is integrated once, every controller's decider
//! watching the same steps, up to the step that holds the last edge; each run then starts from
//! its own edge's step (integrated again to the edge exactly, as a single run does, module docs
//! of [`super`]) and brakes on its own. A run is the single run [`simulate_controlled`] of its
//! controller, step for step: the deciders see the steps that run would see, and it goes on
//! from the same state with the same step size. Where the shared approach fails (a decider
//! never fires before the rod stops or reaches a stroke end, which only a late edge may do),
//! every run is simulated alone.

use super::controller::{shared_approach, Shared};
use super::SwitchOffRule;
use super::{finish, simulate_controlled, Controller, Options, Run, SimError, Simulation};
use crate::problem::Problem;
use crate::solver::Stats;

/// The runs of `rule` on `problem` under each of several controllers (module docs).
pub struct ScanBranches<'a> {
    problem: &'a Problem,
    rule: &'a SwitchOffRule,
    controllers: Vec<Controller>,
    shared: Option<(Run<'a>, Shared, Stats)>,
}

impl<'a> ScanBranches<'a> {
    /// Integrate the approach shared by `rule`'s runs of `problem` under each of `controllers`.
    pub fn new(problem: &'a Problem, rule: &'a SwitchOffRule, controllers: &[Controller]) -> Self {
        let shared = Self::share(problem, rule, controllers).ok();
        Self {
            problem,
            rule,
            controllers: controllers.to_vec(),
            shared,
        }
    }

    fn share(
        problem: &Problem,
        rule: &'a SwitchOffRule,
        controllers: &[Controller],
    ) -> Result<(Run<'a>, Shared, Stats), SimError> {
        let first = controllers.first().copied().unwrap_or_default();
        let run = Run::new(problem, Some(rule), &first)?;
        for c in controllers {
            c.validate()?;
        }
        let trigger = run
            .trigger
            .ok_or_else(|| SimError::solver(0.0, "no trigger"))?;
        let mut stats = Stats::default();
        let shared = shared_approach(
            problem,
            &run.actuator,
            &run.settings,
            trigger,
            controllers,
            &mut stats,
        )?;
        Ok((run, shared, stats))
    }

    /// Number of runs (controllers).
    pub fn len(&self) -> usize {
        self.controllers.len()
    }

    /// Whether there are no runs.
    pub fn is_empty(&self) -> bool {
        self.controllers.is_empty()
    }

    /// Whether the runs share their approach (else each is simulated alone).
    pub fn shared(&self) -> bool {
        self.shared.is_some()
    }

    /// The run under the `i`-th controller. Its work counters include the whole shared
    /// approach's.
    pub fn run(&self, i: usize, options: &Options) -> Result<Simulation, SimError> {
        let Some((run, shared, stats)) = &self.shared else {
            return simulate_controlled(
                self.problem,
                options,
                Some(self.rule),
                &self.controllers[i],
            );
        };
        if crate::interrupt::requested() {
            return Err(SimError::Interrupted);
        }
        let mut stats = *stats;
        let on = shared.on_phase(i, &run.actuator, &run.settings, &mut stats)?;
        finish(
            self.problem,
            options,
            run.actuator,
            &run.settings,
            stats,
            Some(on),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Direction;
    use crate::simulate::SwitchBy;

    /// The paper's actuator moving 100 → 600 mm at 37 kg, with the lead of a rule that lands near
    /// the target (2.6 mm at 0.84 m/s and above, as `control` finds for this move).
    fn move_and_rule() -> (Problem, SwitchOffRule) {
        let mut p = Problem::default();
        p.params.mass = 37.0;
        p.params.initial_position = Some(0.1);
        p.params.opening = 0.3434e-3;
        p.direction = Direction::Extend;
        let rule = SwitchOffRule::new(0.6, vec![0.5, 0.9], vec![1.5e-3, 2.7e-3], "rule").unwrap();
        (p, rule)
    }

    #[test]
    fn branched_runs_are_the_single_runs_bit_for_bit() {
        let (p, rule) = move_and_rule();
        for switch_by in [SwitchBy::Scan, SwitchBy::Compare] {
            let controllers: Vec<Controller> = (0..7)
                .map(|i| Controller {
                    scan_time_s: 1e-3,
                    io_delay_s: 0.4e-3,
                    scan_offset_s: 1e-3 * i as f64 / 7.0,
                    switch_by,
                })
                .collect();
            let b = ScanBranches::new(&p, &rule, &controllers);
            assert!(b.shared() && b.len() == 7);
            let mut landings = Vec::new();
            for (i, c) in controllers.iter().enumerate() {
                let alone = simulate_controlled(&p, &Options::default(), Some(&rule), c).unwrap();
                let branch = b.run(i, &Options::default()).unwrap();
                assert_eq!(alone.metrics, branch.metrics, "{switch_by:?}, offset {i}");
                assert_eq!(alone.fired, branch.fired, "{switch_by:?}, offset {i}");
                assert_eq!(alone.end_time_s, branch.end_time_s);
                landings.push(branch.metrics.final_position_m);
            }
            // The offsets do move the landing by scan (a spread of about |v|·T).
            let spread = landings.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                - landings.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            if switch_by == SwitchBy::Scan {
                assert!((1e-4..1.5e-3).contains(&spread), "spread {spread}");
            }
        }
    }

    #[test]
    fn branches_that_cannot_share_are_run_alone() {
        // A lead beyond the move: the rule switches off before the rod moves, in every run.
        let (p, _) = move_and_rule();
        let rule = SwitchOffRule::new(0.6, vec![0.0], vec![0.6], "rule").unwrap();
        let b = ScanBranches::new(&p, &rule, &[Controller::IDEAL]);
        assert!(!b.shared());
        let alone = simulate_controlled(&p, &Options::default(), Some(&rule), &Controller::IDEAL);
        assert_eq!(b.run(0, &Options::default()).err(), alone.err());
    }
}
