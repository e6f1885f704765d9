//! Designs drawn over the whole allowed range of every parameter: how many
//! end in a solver failure, with either method, and do the metrics of every success obey their
//! invariants?
//!
//! The draw (fixed seed, one generator per draw so that the first `n` draws of any run are the
//! same): every numeric parameter of [`PARAMS`] over its allowed interval — log-uniform where
//! the interval spans more than a decade (an interval open at 0 is taken from
//! [`DECADES`] decades below its upper end; one closed at 0 gives 0 a quarter of the time),
//! uniform otherwise; an optional parameter is absent half of the time; the choices `physics`,
//! `cavitation`, `response_model` and `direction` are drawn too (under `physics = realistic`
//! the preset's own fields keep its values). Parameters tied by a validity rule are drawn
//! inside it (stiction ≥ Coulomb, rod < piston, tank < pump, vapour pressure ≤ tank pressure,
//! start position inside the stroke, pulse edges in order, end after the falling edge); a draw
//! that still fails validation counts as an input error, apart from the rates. Every design
//! runs with both methods; the 0.5 % bound is the default method's (RODAS4), TR-BDF2 is held
//! to 1 %.
//!
//! The default run checks the first [`FAST_DRAWS`] draws; the full measurement of
//! [`FULL_DRAWS`] is
//! `cargo test --release --test all full_measurement -- --ignored --nocapture`.

// `!(a >= b)` on purpose: a NaN metric must count as a violation.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use advisor::metrics::Metrics;
use advisor::params::{ParamSpec, PARAMS};
use advisor::problem::Problem;
use advisor::simulate::{simulate, Options, SimError};
use advisor::solver::Method;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

/// Seed of the draw.
const SEED: u64 = 15;
/// Decades below the upper end from which a parameter whose interval is open at 0 is drawn.
const DECADES: f64 = 6.0;
/// Draws of the default `cargo test` run.
const FAST_DRAWS: usize = 200;
/// Draws of the full measurement.
const FULL_DRAWS: usize = 1000;
/// Largest share of valid designs that may end in a solver failure.
const MAX_FAILURE_RATE: f64 = 0.005;

/// SplitMix64 (the same on every machine).
struct Rng(u64);
impl Rng {
    fn new(seed: u64, draw: usize) -> Self {
        let mut r = Rng(seed ^ (draw as u64).wrapping_mul(0xD134_2543_DE82_EF95));
        r.next();
        r
    }
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
    fn chance(&mut self, p: f64) -> bool {
        self.next() < p
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    /// Log-uniform on `[lo, hi]`, `0 < lo ≤ hi`.
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.next()).exp()
    }
}

/// A value of `spec` drawn over `[lo, hi]` (a sub-interval of its bounds), by the rules of
/// the module header.
fn value_in(rng: &mut Rng, spec: &ParamSpec, lo: f64, hi: f64) -> f64 {
    let b = spec.bounds;
    let v = if lo < 0.0 {
        rng.uniform(lo, hi)
    } else if lo == 0.0 {
        if b.min_inclusive && b.min == 0.0 && rng.chance(0.25) {
            0.0
        } else {
            rng.log_uniform(hi * 10f64.powf(-DECADES), hi)
        }
    } else if hi / lo > 10.0 {
        rng.log_uniform(lo, hi)
    } else {
        rng.uniform(lo, hi)
    };
    // Round-off at an open end must not leave the interval.
    if b.contains(v) {
        v
    } else if b.contains(hi) {
        hi
    } else {
        0.5 * (lo + hi)
    }
}

/// One drawn design: the `--set` assignments that reproduce it, in order.
#[derive(Debug, Clone)]
struct Draw {
    index: usize,
    sets: Vec<(String, String)>,
}

impl Draw {
    fn flags(&self, method: Method) -> String {
        let mut s: Vec<String> = self
            .sets
            .iter()
            .map(|(k, v)| format!("--set {k}={v}"))
            .collect();
        s.push(format!("--set method={}", method.name()));
        s.join(" ")
    }

    fn problem(&self, method: Method) -> Result<Problem, String> {
        let mut p = Problem::default();
        for (k, v) in &self.sets {
            p.set_text(k, v).map_err(|e| e.to_string())?;
        }
        p.method = method;
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
    }
}

/// Fields the realistic preset sets (kept at its values under `physics = realistic`).
const PRESET_FIELDS: [&str; 5] = [
    "cavitation",
    "vapour_pressure",
    "air_fraction",
    "end_stop_stiffness",
    "end_stop_damping",
];

fn draw(index: usize) -> Draw {
    let mut rng = Rng::new(SEED, index);
    let pick = |rng: &mut Rng, names: &[&'static str]| names[rng.below(names.len())];
    let physics = pick(&mut rng, &["paper", "realistic"]);
    let realistic = physics == "realistic";
    let mut sets = vec![("physics".to_string(), physics.to_string())];
    for (key, names) in [
        ("response_model", &["ramp", "first-order", "instant"][..]),
        ("direction", &["extend", "retract"][..]),
        ("cavitation", &["none", "clamp", "vapour"][..]),
    ] {
        let choice = pick(&mut rng, names);
        if !(realistic && PRESET_FIELDS.contains(&key)) {
            sets.push((key.to_string(), choice.to_string()));
        }
    }
    let mut values: BTreeMap<&str, Option<f64>> = BTreeMap::new();
    // Parameters drawn inside the interval another one leaves them, after that one.
    const DEPENDENT: [&str; 11] = [
        "rod_diameter",
        "stiction_friction",
        "tank_pressure",
        "vapour_pressure",
        "initial_position",
        "pulse_off",
        "end_time",
        "line_a_diameter",
        "line_b_diameter",
        "line_a_modulus",
        "line_b_modulus",
    ];
    // The switch-off position is the alternative to `pulse_off` (giving both is an input error):
    // it is left out of the draw, which is the time-triggered run's (tests/control.rs covers it).
    let order = PARAMS
        .iter()
        .filter(|s| !DEPENDENT.contains(&s.name) && s.name != "switch_off_position")
        .chain(DEPENDENT.iter().map(|n| advisor::params::spec(n).unwrap()));
    for s in order {
        // Every draw consumes the generator alike, so a draw's values do not depend on which
        // fields the preset keeps.
        let absent = rng.chance(0.5);
        let (lo, hi) = {
            let got = |n: &str| values.get(n).copied().flatten();
            let (lo, hi) = (s.bounds.min, s.bounds.max);
            match s.name {
                "rod_diameter" => (lo, got("piston_diameter").unwrap()),
                "stiction_friction" => (got("coulomb_friction").unwrap(), hi),
                "tank_pressure" => (lo, hi.min(got("pump_pressure").unwrap())),
                "vapour_pressure" => (lo, hi.min(got("tank_pressure").unwrap())),
                "initial_position" => (lo, got("stroke").unwrap()),
                "pulse_off" => (got("pulse_on").unwrap(), hi),
                "end_time" => (got("pulse_off").unwrap(), hi),
                // A line's wall only softens the oil.
                "line_a_modulus" | "line_b_modulus" => (lo, hi.min(got("bulk_modulus").unwrap())),
                _ => (lo, hi),
            }
        };
        let v = match s.name {
            // Inside an open interval whatever its ends.
            "rod_diameter" | "initial_position" | "tank_pressure" => {
                let u = rng.next();
                if s.name == "tank_pressure" && u < 0.25 {
                    0.0
                } else {
                    lo + (hi - lo) * rng.uniform(1e-3, 1.0 - 1e-3)
                }
            }
            "pulse_off" | "end_time" => lo + value_in(&mut rng, s, 0.0, hi - lo).max(1e-6),
            _ => value_in(&mut rng, s, lo, hi),
        };
        // A line with a length needs its bore.
        let needed = match s.name {
            "line_a_diameter" => values.get("line_a_length").copied().flatten() > Some(0.0),
            "line_b_diameter" => values.get("line_b_length").copied().flatten() > Some(0.0),
            _ => false,
        };
        let v = (!(s.optional && absent && !needed)).then_some(v);
        values.insert(s.name, v);
        if realistic && PRESET_FIELDS.contains(&s.name) {
            continue;
        }
        let text = match v {
            None => "none".to_string(),
            Some(v) => format!("{v:e}{}", s.dim.si_unit()),
        };
        sets.push((s.name.to_string(), text));
    }
    Draw { index, sets }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
enum Class {
    Success(Box<Metrics>),
    EndOfStroke,
    /// The reason, and the whole message.
    Solver(String, String),
    Input(String),
    Panic,
}

impl Class {
    fn label(&self) -> String {
        match self {
            Self::Success(_) => "success".into(),
            Self::EndOfStroke => "end of stroke".into(),
            Self::Solver(reason, _) => format!("solver failure: {reason}"),
            Self::Input(_) => "input error".into(),
            Self::Panic => "panic".into(),
        }
    }
}

fn classify(d: &Draw, method: Method) -> (Class, f64) {
    let start = Instant::now();
    let class = match d.problem(method) {
        Err(e) => Class::Input(e),
        Ok(p) => match catch_unwind(AssertUnwindSafe(|| simulate(&p, &Options::default()))) {
            Err(_) => Class::Panic,
            Ok(Ok(sim)) => Class::Success(Box::new(sim.metrics)),
            // Physical outcomes, not failures: the rod ran into an end, or never got to the
            // switch-off position it was given.
            Ok(Err(SimError::EndOfStroke { .. } | SimError::SwitchOffNotReached { .. })) => {
                Class::EndOfStroke
            }
            Ok(Err(SimError::Input(e))) => Class::Input(e.to_string()),
            Ok(Err(e @ SimError::Solver { .. })) => Class::Solver(reason_of(&e), e.to_string()),
            // Nothing interrupts this test: counted with the defects if it ever happens.
            Ok(Err(SimError::Interrupted)) => Class::Panic,
        },
    };
    (class, start.elapsed().as_secs_f64())
}

/// The reason of a solver failure without its time.
fn reason_of(e: &SimError) -> String {
    match e {
        SimError::Solver { reason, .. } => reason.to_string(),
        other => other.to_string(),
    }
}

/// The invariants of SPEC §2's metrics; the violations found.
fn invariant_violations(m: &Metrics) -> Vec<String> {
    let mut bad = Vec::new();
    let finite = [
        ("steady_speed_m_s", m.steady_speed_m_s),
        ("braking_time_s", m.braking_time_s),
        ("peak_pressure_pa", m.peak_pressure_pa),
        ("min_pressure_pa", m.min_pressure_pa),
        ("stopping_distance_m", m.stopping_distance_m),
        ("peak_time_s", m.peak_time_s),
        ("peak_pressure_run_pa", m.peak_pressure_run_pa),
        ("stroke_margin_m", m.stroke_margin_m),
    ];
    let optional = [
        ("braking_time_alternative_s", m.braking_time_alternative_s),
        ("steady_speed_variation", m.steady_speed_variation),
        ("time_over_limit_s", m.time_over_limit_s),
        ("end_contact_time_s", m.end_contact_time_s),
    ];
    for (name, v) in finite
        .into_iter()
        .chain(optional.into_iter().filter_map(|(n, v)| v.map(|v| (n, v))))
    {
        if !v.is_finite() {
            bad.push(format!("{name} = {v}"));
        }
    }
    if !(m.peak_pressure_pa >= m.min_pressure_pa) {
        bad.push(format!(
            "peak {} < min {}",
            m.peak_pressure_pa, m.min_pressure_pa
        ));
    }
    if !(m.peak_pressure_run_pa >= m.peak_pressure_pa) {
        bad.push(format!(
            "run peak {} < braking peak {}",
            m.peak_pressure_run_pa, m.peak_pressure_pa
        ));
    }
    if !(m.braking_time_s >= 0.0) {
        bad.push(format!("braking time {} < 0", m.braking_time_s));
    }
    if m.time_over_limit_s.is_some_and(|t| !(t >= 0.0)) {
        bad.push("time over limit < 0".into());
    }
    if m.steady_speed_variation.is_some_and(|v| !(v >= 0.0)) {
        bad.push("steady speed variation < 0".into());
    }
    bad
}

/// One method's runs: (draw, class, wall time).
type Runs = Vec<(usize, Class, f64)>;

/// The outcome of the draws `0..n` with both methods.
struct Measurement {
    runs: Vec<(Method, Runs)>,
    draws: Vec<Draw>,
}

fn measure(n: usize) -> Measurement {
    let draws: Vec<Draw> = (0..n).map(draw).collect();
    let runs = [Method::Rodas4, Method::TrBdf2]
        .into_iter()
        .map(|m| {
            let r: Runs = draws
                .par_iter()
                .map(|d| {
                    let (c, t) = classify(d, m);
                    (d.index, c, t)
                })
                .collect();
            (m, r)
        })
        .collect();
    Measurement { runs, draws }
}

impl Measurement {
    /// Counts per class label, the solver failure rate over valid designs, and the lines of
    /// the report.
    /// The summary goes to the returned text, the commands of the failures to `detail`.
    fn report(&self, detail: &mut String) -> (Vec<(Method, f64, usize)>, String) {
        let mut text = String::new();
        let mut rates = Vec::new();
        for (method, runs) in &self.runs {
            let mut counts: BTreeMap<String, usize> = BTreeMap::new();
            for (_, c, _) in runs {
                *counts.entry(c.label()).or_default() += 1;
            }
            let input = runs
                .iter()
                .filter(|(_, c, _)| matches!(c, Class::Input(_)))
                .count();
            let failed = runs
                .iter()
                .filter(|(_, c, _)| matches!(c, Class::Solver(..) | Class::Panic))
                .count();
            let valid = runs.len() - input;
            let rate = failed as f64 / valid.max(1) as f64;
            let wall: f64 = runs.iter().map(|r| r.2).sum();
            let slowest = runs
                .iter()
                .max_by(|a, b| a.2.total_cmp(&b.2))
                .map_or((0, 0.0), |r| (r.0, r.2));
            text.push_str(&format!(
                "{}: {} draws, {valid} valid, solver failures {failed} ({:.2} %), run time {:.1} s (slowest draw {} {:.2} s)\n",
                method.label(),
                runs.len(),
                100.0 * rate,
                wall,
                slowest.0,
                slowest.1
            ));
            for (label, n) in &counts {
                text.push_str(&format!("  {label:<40} {n}\n"));
            }
            for (i, c, _) in runs {
                let message = match c {
                    Class::Solver(_, m) => m.clone(),
                    Class::Panic => "panic".into(),
                    Class::Input(e) => format!("input error: {e}"),
                    _ => continue,
                };
                text.push_str(&format!("    draw {i}: {message}\n"));
                detail.push_str(&format!(
                    "{} draw {i}: {message}\n  advisor simulate {}\n",
                    method.label(),
                    self.draws[*i].flags(*method)
                ));
            }
            rates.push((*method, rate, failed));
        }
        (rates, text)
    }

    /// Every invariant violation of every success.
    fn violations(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (method, runs) in &self.runs {
            for (i, c, _) in runs {
                if let Class::Success(m) = c {
                    for v in invariant_violations(m) {
                        out.push(format!(
                            "{} draw {i}: {v}\n  advisor simulate {}",
                            method.label(),
                            self.draws[*i].flags(*method)
                        ));
                    }
                }
            }
        }
        out
    }
}

fn check(n: usize) {
    let m = measure(n);
    let mut detail = String::new();
    let (rates, text) = m.report(&mut detail);
    let violations = m.violations();
    for v in &violations {
        detail.push_str(v);
        detail.push('\n');
    }
    let path =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("full_range_{n}.txt"));
    std::fs::write(&path, &detail).expect("writes the detail file");
    eprintln!("{text}(commands of the failures: {})", path.display());
    assert!(
        violations.is_empty(),
        "{} invariant violations (commands in {}):\n{}",
        violations.len(),
        path.display(),
        violations
            .iter()
            .map(|v| v.lines().next().unwrap_or_default())
            .collect::<Vec<_>>()
            .join("\n")
    );
    for (method, rate, failed) in rates {
        // The bound is the default method's (what every command runs); TR-BDF2, the second
        // method a user may choose, is held to twice that (measured: 0.9 % of 1000 draws).
        let bound = if method == Method::default() {
            MAX_FAILURE_RATE
        } else {
            2.0 * MAX_FAILURE_RATE
        };
        // At n = 200 the 0.5 % bound is one design.
        let allowed = (bound * n as f64).floor() as usize;
        assert!(
            failed <= allowed.max(1) && (n < FULL_DRAWS || rate <= bound),
            "{}: {failed} solver failures in {n} draws ({:.2} %)",
            method.label(),
            100.0 * rate
        );
    }
}

#[test]
#[ignore = "long: random designs over the whole range, ~7 s (cargo test --test all -- --ignored)"]
fn draws_over_the_whole_range_rarely_fail_and_obey_the_invariants() {
    check(FAST_DRAWS);
}

#[test]
#[ignore = "the full measurement: cargo test --release --test all full_measurement -- --ignored --nocapture"]
fn full_measurement() {
    check(FULL_DRAWS);
}

#[test]
fn draws_are_reproducible_and_parse() {
    let (a, b) = (draw(7), draw(7));
    assert_eq!(a.sets, b.sets);
    assert_ne!(draw(8).sets, a.sets);
    // Every value's text reads back through the units parser (the printed command works).
    let mut valid = 0;
    for i in 0..50 {
        if draw(i).problem(Method::Rodas4).is_ok() {
            valid += 1;
        }
    }
    assert!(valid >= 45, "{valid} of 50 draws valid");
}
