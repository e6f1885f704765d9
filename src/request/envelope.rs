//! The readers every question over a load envelope shares (`optimize`, `report`, `control`,
//! `optimize --objective cycle-time`): the directions, the uncertain parameters, the real-oil
//! check, the calibration (its values applied to the problem, its spans added to the
//! uncertainty box) and the required options.

use super::calibrated::Calibrated;
use super::input::{assignments, flag, names, Input, Value};
use crate::optimize::Uncertain;
use crate::problem::{Direction, Field, InputError, Problem};

/// The directions of `direction` (a name or a list), each once, in order; `None` when absent.
pub(crate) fn directions(input: &mut Input) -> Result<Option<Vec<Direction>>, InputError> {
    let Some(v) = input.take("direction") else {
        return Ok(None);
    };
    let mut out = Vec::new();
    for n in names(&v, Field::param("direction"))? {
        let d = Direction::from_name(&n).ok_or_else(|| {
            InputError::bad_choice(
                Field::param("direction"),
                &n,
                "extend, retract (or a list extend,retract)",
            )
        })?;
        if !out.contains(&d) {
            out.push(d);
        }
    }
    Ok(Some(out))
}

/// The `uncertain` entries as `NAME=±X` texts, in order (each read against the problem once it
/// is known: [`uncertain_box`]).
pub(crate) fn uncertain_texts(input: &mut Input) -> Result<Vec<String>, InputError> {
    let mut out = Vec::new();
    for v in input.take_all("uncertain") {
        for (name, amount) in assignments(&v, Field::option("uncertain"))? {
            out.push(format!("{name}={amount}"));
        }
    }
    Ok(out)
}

/// The uncertainty box of `texts` on `problem`, with the calibration's spans after them.
pub(crate) fn uncertain_box(
    texts: &[String],
    problem: &Problem,
    calibrated: Option<&Calibrated>,
) -> Result<Vec<Uncertain>, InputError> {
    let mut uncertain = texts
        .iter()
        .map(|u| Uncertain::parse(u, problem))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(c) = calibrated {
        let spans = c.uncertain(&uncertain)?;
        uncertain.extend(spans);
    }
    Ok(uncertain)
}

/// Whether the real-oil check runs: unless `allow_cavitation` waives it.
pub(crate) fn real_oil_check(input: &mut Input) -> Result<bool, InputError> {
    Ok(!input
        .take("allow_cavitation")
        .map(|v| flag(&v, Field::option("allow_cavitation")))
        .transpose()?
        .unwrap_or(false))
}

/// `problem` with the calibration's values (unchanged without one).
pub(crate) fn calibrated(
    mut problem: Problem,
    c: Option<&Calibrated>,
) -> Result<Problem, InputError> {
    if let Some(c) = c {
        c.apply(&mut problem)?;
    }
    Ok(problem)
}

/// A required option: its value, or an error with an example.
pub(crate) fn required(input: &mut Input, name: &str, example: &str) -> Result<Value, InputError> {
    input
        .take(name)
        .ok_or_else(|| InputError::bad(Field::option(name), format!("is required, e.g. {example}")))
}
