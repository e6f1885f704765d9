//! The search's argmin problem: a cached, parallel evaluator of designs. Every phase's solver
//! evaluates through it (one batch of designs at a time, simulated in parallel with rayon), so a
//! design is simulated once per optimisation whatever phase asks for it again, and the local
//! models of every phase see every design evaluated so far, in evaluation order.
//!
//! The cache is keyed on the exact design (bit for bit); the solvers reach the evaluator through
//! argmin's [`Problem`], which counts the simulations (`"simulations"`) for the state.

use super::{Design, Evaluation};
use argmin::core::{Error, Problem};
use rayon::prelude::*;
use std::cell::{Ref, RefCell};
use std::collections::HashMap;

/// The key of argmin's function counts for simulations (cache misses).
pub(super) const SIMULATIONS: &str = "simulations";
/// The key of argmin's function counts for batches.
pub(super) const BATCHES: &str = "batches";

#[derive(Default)]
struct Store {
    index: HashMap<[u64; 5], usize>,
    /// Every evaluation, in evaluation order.
    all: Vec<Evaluation>,
}

/// Cached parallel evaluator.
pub(super) struct Evaluator<'a> {
    /// One design → one evaluation (the simulation; a closed form in the unit tests).
    simulate: &'a (dyn Fn(&Design) -> Evaluation + Sync),
    store: RefCell<Store>,
    /// Simulations counted before the first batch and not in the cache.
    offset: usize,
}

/// A batch's evaluations, in the order asked for, and the simulations it ran (numbered).
pub(super) struct Batch {
    pub evaluations: Vec<Evaluation>,
    pub fresh: Vec<(usize, Evaluation)>,
    /// Simulations of the optimisation so far, this batch's included.
    pub simulations: usize,
}

impl<'a> Evaluator<'a> {
    /// An evaluator whose cache starts with `known` (runs made before the search, the baseline
    /// bisection's), of which `counted` simulations were run (`known` may hold fewer: the
    /// infeasible baseline keeps only its closest run).
    pub(crate) fn new(
        simulate: &'a (dyn Fn(&Design) -> Evaluation + Sync),
        known: &[Evaluation],
        counted: usize,
    ) -> Self {
        let mut store = Store::default();
        for e in known {
            let k = e.design.key();
            if !store.index.contains_key(&k) {
                store.index.insert(k, store.all.len());
                store.all.push(e.clone());
            }
        }
        let offset = counted.saturating_sub(store.all.len());
        Self {
            simulate,
            store: RefCell::new(store),
            offset,
        }
    }

    /// Evaluate a batch (in parallel; results in input order).
    pub(crate) fn batch(&self, designs: &[Design]) -> Batch {
        let mut todo: Vec<Design> = Vec::new();
        {
            let store = self.store.borrow();
            for d in designs {
                let k = d.key();
                if !store.index.contains_key(&k) && !todo.iter().any(|t| t.key() == k) {
                    todo.push(*d);
                }
            }
        }
        let done: Vec<Evaluation> = todo.par_iter().map(self.simulate).collect();
        let mut store = self.store.borrow_mut();
        let mut fresh = Vec::with_capacity(done.len());
        for e in done {
            let at = store.all.len();
            store.index.insert(e.design.key(), at);
            store.all.push(e.clone());
            fresh.push((self.offset + store.all.len(), e));
        }
        let evaluations = designs
            .iter()
            .map(|d| store.all[store.index[&d.key()]].clone())
            .collect();
        let simulations = self.offset + store.all.len();
        Batch {
            evaluations,
            fresh,
            simulations,
        }
    }

    /// Every evaluation so far, in evaluation order.
    pub(crate) fn all(&self) -> Ref<'_, [Evaluation]> {
        Ref::map(self.store.borrow(), |s| &s.all[..])
    }

    /// Simulations so far (the ones counted before the first batch included).
    pub(crate) fn simulations(&self) -> usize {
        self.offset + self.store.borrow().all.len()
    }
}

/// Evaluate a batch through argmin's problem, counting the batches (`"batches"`) and their
/// simulations ([`SIMULATIONS`]).
pub(super) fn evaluate_batch(
    problem: &mut Problem<&Evaluator<'_>>,
    designs: &[Design],
) -> Result<Batch, Error> {
    let batch = problem.problem(BATCHES, |ev| Ok(ev.batch(designs)))?;
    *problem.counts.entry(SIMULATIONS).or_insert(0) += batch.fresh.len() as u64;
    Ok(batch)
}
