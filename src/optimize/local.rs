//! The local phase as an argmin [`Solver`]: a model-based trust region in one subspace, over
//! [`SearchState`] (centre, radius), evaluating through the cached [`Evaluator`].
//!
//! One iteration: every evaluated design within `2Δ` of the centre (∞-norm, unit cube) is used
//! to fit the local models ([`super::trust::fit`]); a coordinate no usable design in that window
//! spans by `Δ/2` first gets a point at ±Δ along it (all such points in one parallel batch, the
//! best of them replacing the centre when better). Otherwise the QP step
//! ([`super::trust::step`]) is simulated and kept when the design is better by the feasibility
//! rules (Δ doubles, up to [`MAX_RADIUS`], when the step used at least half of it); else Δ
//! halves. Termination (argmin's [`TerminationReason`]): the radius falls below `min_step`
//! (`SolverConverged`), the iteration limit (`MaxItersReached`, set on the state), or a centre
//! without a usable run (a failed run or one that ends on an end stop: `SolverExit`), a centre
//! that has entered the speed band of a known local answer without beating it (`SolverExit`,
//! [`MERGED`]): from there the search would only find that basin again, or a poise whose every
//! point is a failed run already (`SolverExit`, [`FAILED_POISE`]): it would propose the same
//! runs again, cache hits, until the iteration limit.
//!
//! Reference: Conn, Scheinberg & Vicente, *Introduction to Derivative-Free Optimization* (SIAM,
//! 2009), ch. 10–11.

use super::constraints::{Constraints, Values};
use super::evaluator::{evaluate_batch, Evaluator};
use super::search::other_basin;
use super::state::SearchState;
use super::subspace::Subspace;
use super::trust;
use super::Evaluation;
use argmin::core::{Error, Problem, Solver, State, TerminationReason, TerminationStatus, KV};

/// The largest trust-region radius, unit cube: half the box.
pub(super) const MAX_RADIUS: f64 = 0.5;
/// A trial coordinate this close to a bound of the unit cube is put on it: the interior-point QP
/// stops 1e-10 or so short of an active bound, and a design at its bound should be exactly there
/// (t_sp = 0, not 4e-13 s).
const SNAP: f64 = 1e-8;
/// A poise point within this distance (unit cube, each coordinate) of a failed run is that run:
/// a design decoded from the cube and encoded again moves by an ulp or so.
const POISE_MATCH: f64 = 1e-9;
/// Why a trust region stops when every point it must add to its models is a failed run already
/// (a failed run spans nothing, so the same point would be proposed again and again).
pub(super) const FAILED_POISE: &str = "its models' next points are failed runs";
/// Why a trust region stops at a centre whose run the models cannot use.
pub(super) const UNUSABLE_CENTRE: &str = "centre without a usable run";
/// Why a trust region stops in another search's basin.
pub(super) const MERGED: &str = "merged into a known basin";

/// The model-based trust region of one subspace.
pub(super) struct TrustRegion<'a> {
    prob: &'a Constraints,
    sub: &'a Subspace,
    /// The search stops when the radius falls below this, unit cube.
    min_step: f64,
    /// The answers of earlier local searches: the search stops when its centre lies in one's
    /// speed band (both runs succeeded, steady speeds within `BASIN_SPEED_RATIO` of each other)
    /// and does not beat it.
    known: Vec<Evaluation>,
}

impl<'a> TrustRegion<'a> {
    pub(crate) fn new(prob: &'a Constraints, sub: &'a Subspace, min_step: f64) -> Self {
        Self {
            prob,
            sub,
            min_step,
            known: Vec::new(),
        }
    }

    /// Stop on entering the basin of one of `known` (earlier answers) without beating it.
    pub(crate) fn merging(mut self, known: Vec<Evaluation>) -> Self {
        self.known = known;
        self
    }

    /// True when `centre` lies in the speed band of a known answer it does not beat.
    fn merged(&self, centre: &Evaluation) -> bool {
        let score = self.prob.score(centre);
        centre.metrics().is_some()
            && self.known.iter().any(|a| {
                a.metrics().is_some()
                    && !other_basin(centre, a)
                    && !score.better(&self.prob.score(a))
            })
    }

    /// The usable evaluations within `2Δ` of `u` (coordinates and values; `None` for a run the
    /// models cannot use, which still counts as a point of the window).
    fn window(&self, ev: &Evaluator<'_>, u: &[f64], delta: f64) -> Vec<(Vec<f64>, Option<Values>)> {
        ev.all()
            .iter()
            .filter_map(|e| {
                let p = self.sub.coords(&e.design)?;
                let near = p.iter().zip(u).all(|(a, b)| (a - b).abs() <= 2.0 * delta);
                near.then(|| (p, self.prob.model_values(e)))
            })
            .collect()
    }

    /// Points at ±Δ along each coordinate no usable design of the window spans by Δ/2.
    fn poise(window: &[(Vec<f64>, Option<Values>)], u: &[f64], delta: f64) -> Vec<Vec<f64>> {
        (0..u.len())
            .filter(|&j| {
                // Only runs the models can use count (a failed run spans nothing).
                window
                    .iter()
                    .filter(|(_, v)| v.is_some())
                    .all(|(p, _)| (p[j] - u[j]).abs() < 0.5 * delta)
            })
            .map(|j| {
                let mut p = u.to_vec();
                p[j] = if u[j] + delta <= 1.0 {
                    u[j] + delta
                } else {
                    (u[j] - delta).max(0.0)
                };
                p
            })
            .collect()
    }

    /// True when `p` is a failed run of the window (within [`POISE_MATCH`] in every coordinate).
    fn failed_at(window: &[(Vec<f64>, Option<Values>)], p: &[f64]) -> bool {
        window
            .iter()
            .any(|(q, v)| v.is_none() && q.iter().zip(p).all(|(a, b)| (a - b).abs() <= POISE_MATCH))
    }

    /// The models' step from the centre `u` with values `(f_c, g_c)`, snapped onto the box;
    /// `None` when a model cannot be fitted or the QP fails.
    fn trial(
        &self,
        window: &[(Vec<f64>, Option<Values>)],
        u: &[f64],
        (f_c, g_c): Values,
        delta: f64,
    ) -> Option<(Vec<f64>, f64)> {
        let usable: Vec<(&[f64], f64, &[f64])> = window
            .iter()
            .filter_map(|(p, v)| v.as_ref().map(|(f, g)| (p.as_slice(), *f, g.as_slice())))
            .collect();
        let obj: Vec<(&[f64], f64)> = usable.iter().map(|(p, f, _)| (*p, *f)).collect();
        let m_f = trust::fit(&obj, u, f_c, delta, true)?;
        let cons = (0..g_c.len())
            .map(|k| {
                let g: Vec<(&[f64], f64)> = usable.iter().map(|(p, _, g)| (*p, g[k])).collect();
                trust::fit(&g, u, g_c[k], delta, false)
            })
            .collect::<Option<Vec<_>>>()?;
        let step = trust::step(&m_f, &cons, u, delta)?;
        let len = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let trial = u
            .iter()
            .zip(&step)
            .map(|(a, b)| match (a + b).clamp(0.0, 1.0) {
                x if x < SNAP => 0.0,
                x if x > 1.0 - SNAP => 1.0,
                x => x,
            })
            .collect();
        Some((trial, len))
    }
}

impl<'e> Solver<&'e Evaluator<'e>, SearchState> for TrustRegion<'_> {
    fn name(&self) -> &str {
        "model-based trust region"
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<&'e Evaluator<'e>>,
        mut state: SearchState,
    ) -> Result<(SearchState, Option<KV>), Error> {
        state.trace.clear();
        let (Some(u), Some(cur), Some(cur_score)) =
            (state.param.clone(), state.centre.clone(), state.score)
        else {
            return Ok((state.terminate_with(unusable()), None));
        };
        let Some(values) = self.prob.model_values(&cur) else {
            return Ok((state.terminate_with(unusable()), None));
        };
        let delta = state.radius;
        let ev = problem.problem.ok_or_else(|| Error::msg("no evaluator"))?;
        let window = self.window(ev, &u, delta);
        let poised = Self::poise(&window, &u, delta);
        if !poised.is_empty() && poised.iter().all(|p| Self::failed_at(&window, p)) {
            // Its runs would all be cache hits: the search cannot model past the centre.
            let why = TerminationReason::SolverExit(FAILED_POISE.into());
            return Ok((state.terminate_with(why), None));
        }
        if !poised.is_empty() {
            let designs: Vec<_> = poised.iter().map(|p| self.sub.design(p)).collect();
            let batch = evaluate_batch(problem, &designs)?;
            let mut best = cur_score;
            for (p, e) in poised.into_iter().zip(batch.evaluations) {
                let score = self.prob.score(&e);
                if score.better(&best) {
                    best = score;
                    state.accept(p, e, score);
                }
            }
            state.trace = batch.fresh;
            state.simulations = batch.simulations;
            return Ok((state, None));
        }
        let Some((trial, len)) = self.trial(&window, &u, values, delta) else {
            state.radius = 0.5 * delta;
            return Ok((state, None));
        };
        let te = if len < 0.5 * self.min_step {
            None
        } else {
            let batch = evaluate_batch(problem, &[self.sub.design(&trial)])?;
            state.trace = batch.fresh;
            state.simulations = batch.simulations;
            batch.evaluations.into_iter().next()
        };
        match te.map(|e| (self.prob.score(&e), e)) {
            Some((score, e)) if score.better(&cur_score) => {
                state.accept(trial, e, score);
                if len >= 0.5 * delta {
                    state.radius = (2.0 * delta).min(MAX_RADIUS);
                }
            }
            _ => state.radius = 0.5 * delta,
        }
        Ok((state, None))
    }

    fn terminate(&mut self, state: &SearchState) -> TerminationStatus {
        // A failed centre has no values to anchor the models to.
        let usable = state
            .centre
            .as_ref()
            .and_then(|e| self.prob.model_values(e));
        if usable.is_none() {
            TerminationStatus::Terminated(unusable())
        } else if state.centre.as_ref().is_some_and(|c| self.merged(c)) {
            TerminationStatus::Terminated(TerminationReason::SolverExit(MERGED.into()))
        } else if state.radius < self.min_step {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

fn unusable() -> TerminationReason {
    TerminationReason::SolverExit(UNUSABLE_CENTRE.into())
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::metrics::Metrics;
    use crate::optimize::{Design, DesignSpace, Evaluation, Objective, Var};
    use argmin::core::Executor;

    /// A closed-form stand-in for the simulation: steady speed 2500 s⁻¹ × opening, braking time
    /// `0.05 + 40 (t_sp − 0.03)² + 100 (opening − 0.3 mm)`, peak 5 MPa. With v_req = 1 m/s the
    /// optimum is on the speed limit: opening 0.4 mm, t_sp 30 ms, t_b = 0.06 s; in the box below
    /// that is u* = (0.5, 0.6). Shared with the global phase's tests (module `infill`).
    pub(in crate::optimize) fn closed_form(d: &Design) -> Evaluation {
        let m = Metrics {
            steady_speed_m_s: 2500.0 * d.opening_m,
            braking_time_s: 0.05
                + 40.0 * (d.response_time_s - 0.03).powi(2)
                + 100.0 * (d.opening_m - 0.3e-3),
            peak_pressure_pa: 5e6,
            peak_chamber: 2,
            peak_pressure_run_pa: 5e6,
            rating_pressure_pa: 5e6,
            rating_chamber: 2,
            steady_speed_variation: Some(0.0),
            stroke_margin_m: 0.1,
            switch_off_time_s: 0.21,
            final_position_m: 0.4,
            cycle_time_s: 0.2,
            switch_off_speed_m_s: 0.75,
            ..Metrics::default()
        };
        Evaluation {
            design: *d,
            run: Ok(m),
        }
    }

    /// The closed form's box: opening 0.2–0.6 mm and response time 0–50 ms free, around a
    /// design at 0.4 mm and 0 ms without throttles.
    pub(in crate::optimize) fn closed_form_subspace() -> Subspace {
        Subspace {
            space: DesignSpace {
                vars: vec![
                    (Var::Opening, 0.2e-3, 0.6e-3),
                    (Var::ResponseTime, 0.0, 0.05),
                ],
            },
            fixed: Design {
                opening_m: 0.4e-3,
                response_time_s: 0.0,
                throttle_a_m2: None,
                throttle_b_m2: None,
                relief_pressure_pa: None,
            },
        }
    }

    /// Run one local search from `u0` through argmin's executor; the result's design, the
    /// simulations used and the final state.
    fn local_from(u0: [f64; 2]) -> (Design, usize, SearchState) {
        local_merging(u0, Vec::new())
    }

    /// [`local_from`] with the earlier answers `known`.
    fn local_merging(u0: [f64; 2], known: Vec<Evaluation>) -> (Design, usize, SearchState) {
        let sub = closed_form_subspace();
        let prob = Constraints::new(Objective::BrakingTime, 20e6, 1.0, f64::INFINITY, 0.01, None);
        let ev = Evaluator::new(&closed_form, &[], 0);
        let start = ev.batch(&[sub.design(&u0)]).evaluations.remove(0);
        let score = prob.score(&start);
        let res = Executor::new(&ev, TrustRegion::new(&prob, &sub, 1e-3).merging(known))
            .configure(|s| {
                s.centre(u0.to_vec(), start, score)
                    .radius(0.2)
                    .max_iters(200)
            })
            .run()
            .unwrap();
        let state = res.state().clone();
        (
            state.centre.as_ref().unwrap().design,
            ev.simulations(),
            state,
        )
    }

    #[test]
    fn trust_region_finds_the_optimum_on_the_active_limit_from_either_side() {
        // From a feasible start (1.4 m/s) and from an infeasible one (0.6 m/s, t_sp 45 ms).
        for u0 in [[0.9, 0.1], [0.1, 0.9]] {
            let (d, sims, state) = local_from(u0);
            assert!(
                (d.opening_m - 0.4e-3).abs() < 1e-7,
                "from {u0:?}: opening {} mm",
                d.opening_m * 1e3
            );
            // The search stops at a radius of 1e-3 of the box: 0.05 ms of t_sp.
            assert!(
                (d.response_time_s - 0.03).abs() < 1e-4,
                "from {u0:?}: t_sp {} ms",
                d.response_time_s * 1e3
            );
            // Feasible, on the limit, within twice the back-off of the QP.
            let v = 2500.0 * d.opening_m;
            assert!(
                (1.0..1.0 + 2.0 * trust::BACKOFF).contains(&v),
                "from {u0:?}: v {v}"
            );
            // Measured 26 and 29 (the start included).
            assert!(sims <= 35, "from {u0:?}: {sims} simulations");
            // It stopped on the radius, argmin's count of simulations matches the evaluator's
            // (the start was evaluated outside the executor), and the radius is below min_step.
            assert_eq!(
                state.get_termination_reason(),
                Some(&TerminationReason::SolverConverged)
            );
            assert_eq!(state.get_func_counts()["simulations"] as usize, sims - 1);
            assert!(state.radius < 1e-3 && state.get_iter() < 200);
        }
    }

    #[test]
    fn a_search_that_enters_a_known_answers_basin_without_beating_it_stops_there() {
        // The start at 1.4 m/s lies in another speed band than the optimum's 1 m/s (a factor
        // above `BASIN_SPEED_RATIO`); the optimum is already a known answer.
        let u0 = [0.9, 0.1];
        let (alone, alone_sims, _) = local_from(u0);
        let optimum = closed_form(&Design {
            opening_m: 0.4e-3,
            response_time_s: 0.03,
            ..alone
        });
        let (d, sims, state) = local_merging(u0, vec![optimum.clone()]);
        assert_eq!(
            state.get_termination_reason(),
            Some(&TerminationReason::SolverExit(MERGED.into()))
        );
        let centre = closed_form(&d);
        assert!(
            !other_basin(&centre, &optimum),
            "stopped at {} m/s",
            2500.0 * d.opening_m
        );
        assert!(
            sims < alone_sims,
            "{sims} simulations, {alone_sims} without the answer"
        );
        // An answer in another band (2 m/s) changes nothing.
        let far = closed_form(&Design {
            opening_m: 0.8e-3,
            ..optimum.design
        });
        let (d2, sims2, state2) = local_merging(u0, vec![far]);
        assert_eq!((d2, sims2), (alone, alone_sims));
        assert_eq!(
            state2.get_termination_reason(),
            Some(&TerminationReason::SolverConverged)
        );
    }

    #[test]
    fn a_search_whose_next_poise_point_is_a_failed_run_stops_instead_of_repeating_it() {
        // Runs above 0.5 mm end on an end stop (unusable). From 0.44 mm the first iteration
        // poises at +Δ in both coordinates; the opening's point (0.52 mm) fails, so the opening
        // stays unspanned and its poise point would be that failed run again, a cache hit.
        fn stops_above_half_a_millimetre(d: &Design) -> Evaluation {
            let mut e = closed_form(d);
            if let (Ok(m), true) = (&mut e.run, d.opening_m > 0.5e-3) {
                m.end_contact_time_s = Some(0.1);
            }
            e
        }
        let sub = Subspace {
            space: DesignSpace {
                vars: vec![
                    (Var::Opening, 0.2e-3, 0.6e-3),
                    (Var::ResponseTime, 0.0, 0.05),
                ],
            },
            fixed: Design::of(&crate::problem::Problem::default()),
        };
        let prob = Constraints::new(Objective::BrakingTime, 20e6, 1.0, f64::INFINITY, 0.01, None);
        let ev = Evaluator::new(&stops_above_half_a_millimetre, &[], 0);
        let u0 = vec![0.6, 0.5];
        let start = ev.batch(&[sub.design(&u0)]).evaluations.remove(0);
        let score = prob.score(&start);
        let res = Executor::new(&ev, TrustRegion::new(&prob, &sub, 1e-3))
            .configure(|s| s.centre(u0, start, score).radius(0.2).max_iters(200))
            .run()
            .unwrap();
        let st = res.state();
        assert_eq!(
            st.get_termination_reason(),
            Some(&TerminationReason::SolverExit(FAILED_POISE.into()))
        );
        // The start and the two poise points; the second iteration stops (argmin counts it).
        assert_eq!(ev.simulations(), 3);
        assert_eq!(st.get_iter(), 2);
        // The response time's poise point (35 ms) brakes as late as the start (25 ms, as far from
        // the optimum's 30 ms): the start stays the centre.
        let c = st.centre.as_ref().unwrap().design;
        assert!((c.response_time_s - 0.025).abs() < 1e-12, "{c:?}");
    }

    #[test]
    fn a_failed_centre_stops_the_search_before_any_simulation() {
        let sub = Subspace {
            space: DesignSpace {
                vars: vec![(Var::Opening, 0.2e-3, 0.6e-3)],
            },
            fixed: Design::of(&crate::problem::Problem::default()),
        };
        let prob = Constraints::new(Objective::BrakingTime, 20e6, 1.0, f64::INFINITY, 0.01, None);
        let ev = Evaluator::new(&closed_form, &[], 0);
        let mut start = ev.batch(&[sub.design(&[0.5])]).evaluations.remove(0);
        if let Ok(m) = &mut start.run {
            m.end_contact_time_s = Some(0.1);
        }
        let score = prob.score(&start);
        let res = Executor::new(&ev, TrustRegion::new(&prob, &sub, 1e-3))
            .configure(|s| s.centre(vec![0.5], start, score).radius(0.2))
            .run()
            .unwrap();
        assert_eq!(
            res.state().get_termination_reason(),
            Some(&TerminationReason::SolverExit(UNUSABLE_CENTRE.into()))
        );
        assert_eq!(res.state().get_iter(), 0);
        assert_eq!(ev.simulations(), 1);
    }
}
