//! The table `advisor optimize` and `advisor report` print: the heading (the problem, its
//! physics, how the envelope was covered, the goal), the baseline beside the answer, the worst
//! case over the envelope point by point, fragility and reliability, the frontier, the warnings
//! and the simulation count.

use super::{design_brief, metrics_table, throttles_brief};
use crate::metrics::{Metrics, DEFAULT_SETTLE_BAND_M};
use crate::optimize::envelope::Role;
use crate::optimize::robust::fragility_neighbourhood;
use crate::optimize::robust::{Robustness, Worst};
use crate::optimize::{
    throttle_statement, Design, DesignSpace, Envelope, Evaluation, Masses, Objective,
    OptimizeOutcome, OptimizeResult, RobustResult, Settings, Var,
};
use crate::problem::{Problem, ProblemIdentity};
use crate::spelling::{Describe, Spelling};
use crate::units::{format_quantity, Dim};
use std::fmt::Write;

/// What the sections share: the study, the answer, and how the envelope is named.
struct Table<'a> {
    p: &'a Problem,
    identity: &'a ProblemIdentity,
    stt: &'a Settings,
    env: &'a Envelope,
    rr: &'a RobustResult,
    r: &'a OptimizeResult,
    /// False for a given design (`report --no-optimize`).
    optimized: bool,
    outcome: OptimizeOutcome,
    /// The envelope is one point.
    single: bool,
    /// `"worst-case "` over an envelope, empty at one point.
    worst: &'static str,
    /// The envelope's directions are named (not extend only).
    named_dir: bool,
    /// The direction of the speed requirement, `" (extend)"`, when directions are named.
    speed_dir: String,
    spelling: &'a dyn Spelling,
}

/// An optimize answer's parts a table shows.
pub struct OptimizeView<'a> {
    /// The problem optimised.
    pub problem: &'a Problem,
    /// Where the problem came from and its fingerprint.
    pub identity: &'a ProblemIdentity,
    /// The search's settings.
    pub settings: &'a Settings,
    /// The load range, directions and uncertainty the answer holds over.
    pub envelope: &'a Envelope,
    /// The robust result.
    pub result: &'a RobustResult,
    /// The wall time, when measured.
    pub wall_time_s: Option<f64>,
    /// False for a given design (`report --no-optimize`).
    pub optimized: bool,
    /// `recommended`, `infeasible` or `no_baseline`.
    pub outcome: OptimizeOutcome,
}

/// The result as a table, the simulation count last (with the wall time when measured), the
/// settings in messages spelled by `spelling`.
pub fn optimize_table(view: OptimizeView, spelling: &dyn Spelling) -> String {
    let OptimizeView {
        problem: p,
        identity,
        settings: stt,
        envelope: env,
        result: rr,
        wall_time_s: wall,
        optimized,
        outcome,
    } = view;
    let single = env.len() == 1;
    let named_dir = env.directions.iter().map(|d| d.name()).collect::<Vec<_>>() != ["extend"];
    let t = Table {
        p,
        identity,
        stt,
        env,
        rr,
        r: &rr.result,
        optimized,
        outcome,
        single,
        worst: if single { "" } else { "worst-case " },
        named_dir,
        speed_dir: if named_dir {
            format!(" ({})", env.speed_direction().name())
        } else {
            String::new()
        },
        spelling,
    };
    let mut s = String::new();
    t.heading(&mut s);
    t.goal(&mut s);
    t.comparison(&mut s);
    t.worst_case(&mut s);
    t.fragility(&mut s);
    t.alternatives(&mut s);
    t.reliability(&mut s);
    t.frontier(&mut s);
    t.advice(&mut s);
    let n = &t.rr.simulations;
    let mc = if n.monte_carlo > 0 {
        format!(", Monte Carlo {}", n.monte_carlo)
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "\n{} simulations{} (seed {}): search {}, fragility {}, frontier {}, proof {}{mc}",
        t.r.evaluations,
        wall.map_or(String::new(), |t| format!(" in {t:.2} s")),
        stt.seed,
        n.search,
        n.fragility,
        n.frontier,
        n.proof,
    );
    s
}

impl Table<'_> {
    /// The command, the masses and directions, the pulse and the spool; the physics; the
    /// envelope's coverage.
    fn heading(&self, s: &mut String) {
        let (p, env) = (self.p, self.env);
        let mass = if self.single {
            format!("m = {}", format_quantity(p.params.mass, Dim::Mass))
        } else {
            match &env.masses {
                Masses::Interval { lo_kg, hi_kg } => format!(
                    "m = {}..{}",
                    format_quantity(*lo_kg, Dim::Mass),
                    format_quantity(*hi_kg, Dim::Mass)
                ),
                Masses::List { masses_kg } => format!(
                    "m = {}",
                    masses_kg
                        .iter()
                        .map(|m| format_quantity(*m, Dim::Mass))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }
        };
        let dirs: Vec<&str> = env.directions.iter().map(|d| d.name()).collect();
        let pulse = match &env.positions {
            None => format!(
                "pulse {} -> {}",
                format_quantity(p.params.pulse_on, Dim::Time),
                format_quantity(p.params.pulse_off, Dim::Time)
            ),
            Some(pos) => {
                let (lo, hi) = pos.range();
                format!(
                    "switched on at {}, off at braking positions {}..{}",
                    format_quantity(p.params.pulse_on, Dim::Time),
                    format_quantity(lo, Dim::Length),
                    format_quantity(hi, Dim::Length)
                )
            }
        };
        let _ = writeln!(
            s,
            "advisor {}: pmax {}, {mass}{}, {pulse}, {} spool",
            if self.optimized {
                "optimize"
            } else {
                "report (given design)"
            },
            format_quantity(self.stt.pmax_pa, Dim::Pressure),
            if self.named_dir {
                format!(", {}", dirs.join(" + "))
            } else {
                String::new()
            },
            p.response_model.name()
        );
        let _ = writeln!(s, "physics: {}", p.physics_summary());
        let _ = writeln!(s, "{}", self.identity.summary());
        if !self.single {
            let _ = writeln!(s, "envelope: {}", coverage_line(env, self.rr));
        }
    }

    /// The objective and the limits, with where the required speed comes from.
    fn goal(&self, s: &mut String) {
        let (stt, r, worst, speed_dir) = (self.stt, self.r, self.worst, &self.speed_dir);
        match stt.objective {
            Objective::BrakingTime | Objective::SettlingTime => {
                let speed = if r.required_speed_m_s > 0.0
                    || r.baseline.is_some()
                    || stt.speed_m_s.is_some()
                {
                    let band = match stt.max_speed_m_s {
                        Some(hi) => format!(" {:.4}..{hi:.4} m/s", r.required_speed_m_s),
                        None => format!(" >= {:.4} m/s", r.required_speed_m_s),
                    };
                    format!(
                        "steady speed{speed_dir}{band}{}",
                        if stt.speed_m_s.is_some() {
                            ""
                        } else if self.optimized {
                            " (the baseline's highest speed under pmax and the stroke margin)"
                        } else {
                            " (the given design's own speed)"
                        }
                    )
                } else {
                    "a steady speed to be given (no baseline to take it from, see below)".into()
                };
                let time = match stt.objective {
                    Objective::SettlingTime => format!(
                        "settling time (into ±{} of the rest position)",
                        format_quantity(
                            self.p.params.settle_band.unwrap_or(DEFAULT_SETTLE_BAND_M),
                            Dim::Length
                        )
                    ),
                    _ => "braking time".to_string(),
                };
                let _ = writeln!(
                    s,
                    "goal: least {worst}{time} with {worst}peak <= {} and {speed}",
                    format_quantity(stt.pmax_pa, Dim::Pressure),
                );
            }
            Objective::Speed => {
                let _ = writeln!(
                    s,
                    "goal: highest steady speed{speed_dir}{} with {worst}peak <= {} and {worst}braking time <= {:.4} s",
                    stt.max_speed_m_s
                        .map_or(String::new(), |v| format!(" up to {v:.4} m/s")),
                    format_quantity(stt.pmax_pa, Dim::Pressure),
                    r.tmax_s.unwrap_or(f64::NAN)
                );
            }
        }
    }

    /// The baseline beside the answer: the designs, the metrics, the change, and the answer's
    /// metrics in detail (or why its run failed).
    fn comparison(&self, s: &mut String) {
        let r = self.r;
        let answer = match (self.optimized, r.feasible) {
            (true, true) => "recommended",
            (true, false) if self.outcome == OptimizeOutcome::NoBaseline => "smallest opening",
            (true, false) => "closest (infeasible)",
            (false, true) => "given",
            (false, false) => "given (infeasible)",
        };
        if !self.single {
            let _ = writeln!(
                s,
                "\nbaseline and {answer}, each the worst over the envelope (at the points named under worst case):"
            );
        }
        let _ = writeln!(s, "\n  {:<22} {:<18} {answer}", "", "baseline");
        design_rows(
            s,
            r.baseline.as_ref().map(|e| &e.design),
            &r.best.design,
            &self.stt.space,
        );
        let bm = r
            .baseline
            .as_ref()
            .and_then(Evaluation::metrics)
            .map(|m| magnitudes(&m));
        let Some(m) = r.best.metrics().map(|m| magnitudes(&m)) else {
            let _ = writeln!(
                s,
                "  the closest design failed: {}",
                r.best
                    .failure()
                    .map(ToString::to_string)
                    .unwrap_or_default()
            );
            return;
        };
        metric_rows(s, bm.as_ref(), &m);
        if let Some(b) = bm {
            self.change(s, &b, &m);
        }
        let _ = writeln!(
            s,
            "\n{} in detail{}:",
            match (self.optimized, self.outcome) {
                (false, OptimizeOutcome::Recommended) => "given design",
                (false, _) => "given design (infeasible)",
                (true, OptimizeOutcome::Recommended) => "recommended design",
                (true, OptimizeOutcome::Infeasible) => "closest design (infeasible)",
                (true, OptimizeOutcome::NoBaseline) =>
                    "smallest instant-spool opening (infeasible)",
            },
            if self.single {
                ""
            } else {
                " (worst case over the envelope)"
            }
        );
        metrics_table(s, &m);
    }

    /// The change of the objective from the baseline `b` to the answer `m` (braking time, or
    /// steady speed for the speed objective, with the braking time beside it), and the peak's
    /// margin.
    fn change(&self, s: &mut String, b: &Metrics, m: &Metrics) {
        let pct = |a: f64, b: f64| 100.0 * (a - b) / b;
        let margin = format!(
            "margin to pmax {:.2} MPa (on the cycle's highest pressure {}, {})",
            (self.stt.pmax_pa - m.rating_pressure_pa) / 1e6,
            format_quantity(m.rating_pressure_pa, Dim::Pressure),
            m.rating_source.text()
        );
        if self.stt.objective == Objective::Speed {
            let _ = writeln!(
                s,
                "\n  steady speed {:.4} m/s -> {:.4} m/s ({:+.1} %), braking time {:.4} s -> {:.4} s within the limit {:.4} s, {margin}",
                b.steady_speed_m_s,
                m.steady_speed_m_s,
                pct(m.steady_speed_m_s, b.steady_speed_m_s),
                b.braking_time_s,
                m.braking_time_s,
                self.r.tmax_s.unwrap_or(f64::NAN),
            );
            return;
        }
        // Like with like: the change of braking time is read at equal speed only when the
        // speeds match (a given design may run at another one).
        let same_speed =
            (b.steady_speed_m_s - m.steady_speed_m_s).abs() <= 0.01 * b.steady_speed_m_s.max(1e-9);
        let objective = self.stt.objective;
        let (tb, tm) = (objective.time_of(b), objective.time_of(m));
        let _ = writeln!(
            s,
            "\n  {} {tb:.4} s -> {tm:.4} s ({:+.1} %{}), {margin}",
            objective.time_name(),
            pct(tm, tb),
            if same_speed {
                String::new()
            } else {
                format!(
                    ", at {:.4} m/s against the baseline's {:.4} m/s: not the same speed",
                    m.steady_speed_m_s, b.steady_speed_m_s
                )
            },
        );
    }

    /// The worst case over the envelope and the answer at each of its design points (and the
    /// baseline's worst, compared at the same points).
    fn worst_case(&self, s: &mut String) {
        let rr = self.rr;
        let Some(w) = &rr.worst else { return };
        let _ = writeln!(s, "\nworst case: {}", worst_words(w, rr));
        if let Some(b) = &rr.baseline_worst {
            let _ = writeln!(s, "baseline's worst case: {}", worst_words(b, rr));
        }
        envelope_table(s, rr);
    }

    /// The fragility, measured on the objective (and the braking time and peak beside it).
    fn fragility(&self, s: &mut String) {
        let Some(rb) = &self.rr.robustness else {
            return;
        };
        let over = if self.single {
            ""
        } else {
            ", over the envelope"
        };
        let pct = 100.0 * rb.objective_spread / rb.objective_value;
        let rest = match self.stt.objective {
            Objective::SettlingTime => format!(
                "settling time {:.4} s, worst in the neighbourhood {:.4} s (spread {:.4} s, {pct:.1} %), braking time spread {:.4} s",
                rb.objective_value, rb.objective_worst, rb.objective_spread, rb.braking_time_spread_s,
            ),
            Objective::BrakingTime => format!(
                "braking time {:.4} s, worst in the neighbourhood {:.4} s (spread {:.4} s, {pct:.1} %)",
                rb.braking_time_s, rb.worst_braking_time_s, rb.braking_time_spread_s,
            ),
            Objective::Speed => format!(
                "steady speed {:.4} m/s, slowest in the neighbourhood {:.4} m/s (spread {:.4} m/s, {pct:.1} %), worst braking time {:.4} s",
                rb.objective_value, rb.objective_worst, rb.objective_spread, rb.worst_braking_time_s,
            ),
        };
        let _ = writeln!(
            s,
            "\nfragility ({}{over}): {rest}, worst peak {}",
            fragility_neighbourhood(),
            format_quantity(rb.worst_peak_pressure_pa, Dim::Pressure),
        );
    }

    /// The best local answer of each other basin of the landscape: the engineer chooses.
    fn alternatives(&self, s: &mut String) {
        if !self.optimized {
            return;
        }
        let lines = alternative_lines(self.r, self.stt, self.rr.robustness.as_ref(), self.spelling);
        if lines.is_empty() {
            return;
        }
        let _ = writeln!(
            s,
            "\nanother basin: the best design found at a different {}steady speed (a speed band `--speed LO..HI` around it designs there):",
            self.worst
        );
        for line in lines {
            let _ = writeln!(s, "  {line}");
        }
    }

    fn reliability(&self, s: &mut String) {
        let Some(rel) = &self.rr.reliability else {
            return;
        };
        let _ = writeln!(
            s,
            "reliability ({} Monte Carlo samples, seed {}): P(peak > pmax) = {:.4} (95 % interval {:.4}..{:.4}), braking time median {:.4} s, 95th percentile {:.4} s",
            rel.samples,
            rel.seed,
            rel.exceedance_probability,
            rel.exceedance_ci95[0],
            rel.exceedance_ci95[1],
            rel.braking_time_p50_s,
            rel.braking_time_p95_s
        );
    }

    /// The least braking time at each required speed (a feasible optimised braking-time answer).
    fn frontier(&self, s: &mut String) {
        let r = self.r;
        if !(self.stt.objective == Objective::BrakingTime
            && r.feasible
            && self.optimized
            && !r.frontier.is_empty())
        {
            return;
        }
        let _ = writeln!(
            s,
            "\nfrontier (least {}braking time found at each required speed{}, each row below the top searched for at its own speed):",
            self.worst, self.speed_dir
        );
        let _ = writeln!(
            s,
            "  {:<16} {:<14} {:<12} {:<12} {:<12} throttles A/B",
            "speed >= m/s", "braking s", "peak MPa", "opening", "t_sp"
        );
        for f in &r.frontier {
            let mut marks = Vec::new();
            if f.recommended {
                marks.push("<- recommended".to_string());
            }
            if let Some(v) = f.same_design_as_m_s {
                marks.push(format!("same design as the {v:.4} m/s row"));
            }
            let marks = if marks.is_empty() {
                String::new()
            } else {
                format!("  {}", marks.join(", "))
            };
            match (f.braking_time_s, f.design) {
                (Some(t), Some(d)) => {
                    let (ta, tb) = throttles_brief(&d, &self.stt.space);
                    let _ = writeln!(
                        s,
                        "  {:<16.4} {:<14.4} {:<12.3} {:<12} {:<12} {}/{}{marks}",
                        f.required_speed_m_s,
                        t,
                        f.peak_pressure_pa.unwrap_or(f64::NAN) / 1e6,
                        format_quantity(d.opening_m, Dim::Length),
                        format_quantity(d.response_time_s, Dim::Time),
                        ta,
                        tb
                    );
                }
                _ => {
                    let _ = writeln!(s, "  {:<16.4} none found", f.required_speed_m_s);
                }
            }
        }
        self.frontier_points(s);
    }

    /// Over an envelope, the point where each row is worst, the rows that share one together:
    /// its braking time's and its peak's.
    fn frontier_points(&self, s: &mut String) {
        // At one design point the envelope's heading names it already.
        if self.rr.worst.is_none() {
            return;
        }
        let env = &self.rr.envelope;
        let braking: fn((usize, usize)) -> usize = |w| w.0;
        let peak: fn((usize, usize)) -> usize = |w| w.1;
        for (what, pick) in [("braking time", braking), ("peak", peak)] {
            // (point, the rows' speeds) in the order the points first appear.
            let mut groups: Vec<(usize, Vec<String>)> = Vec::new();
            for f in &self.r.frontier {
                let Some(at) = f.worst_at.map(pick) else {
                    continue;
                };
                let v = format!("{:.4}", f.required_speed_m_s);
                match groups.iter_mut().find(|g| g.0 == at) {
                    Some(g) if g.1.last() != Some(&v) => g.1.push(v),
                    Some(_) => {}
                    None => groups.push((at, vec![v])),
                }
            }
            if groups.is_empty() {
                continue;
            }
            let parts: Vec<String> = groups
                .iter()
                .map(|(at, speeds)| {
                    format!("{} m/s: {}", speeds.join(", "), env.points[*at].label(env))
                })
                .collect();
            let _ = writeln!(s, "  {what} worst at: {}", parts.join("; "));
        }
    }

    /// The warnings, then the notes: one sentence each.
    fn advice(&self, s: &mut String) {
        for (heading, items) in [("warnings", &self.rr.warnings), ("notes", &self.rr.notes)] {
            if items.is_empty() {
                continue;
            }
            let _ = writeln!(s, "\n{heading}:");
            for w in items {
                let _ = writeln!(s, "  - {}", w.describe(self.spelling));
            }
        }
    }
}

/// The metric rows, the baseline's `b` (when there is one) beside the answer's `m`.
fn metric_rows(s: &mut String, b: Option<&Metrics>, m: &Metrics) {
    let metric = |x: Option<f64>, f: &dyn Fn(f64) -> String| x.map_or("-".to_string(), f);
    type Row<'a> = (&'a str, Option<f64>, f64, &'a dyn Fn(f64) -> String);
    let rows: [Row; 6] = [
        (
            "steady speed",
            b.map(|b| b.steady_speed_m_s),
            m.steady_speed_m_s,
            &|v| format!("{v:.4} m/s"),
        ),
        (
            "braking time",
            b.map(|b| b.braking_time_s),
            m.braking_time_s,
            &|v| format!("{v:.4} s"),
        ),
        (
            "settling time",
            b.map(|b| b.settling_time_s),
            m.settling_time_s,
            &|v| format!("{v:.4} s"),
        ),
        (
            "peak pressure",
            b.map(|b| b.peak_pressure_pa),
            m.peak_pressure_pa,
            &|v| format!("{:.3} MPa", v / 1e6),
        ),
        (
            "rating pressure",
            b.map(|b| b.rating_pressure_pa),
            m.rating_pressure_pa,
            &|v| format!("{:.3} MPa", v / 1e6),
        ),
        (
            "stopping distance",
            b.map(|b| b.stopping_distance_m),
            m.stopping_distance_m,
            &|v| format!("{:.3} mm", v * 1e3),
        ),
    ];
    for (label, b, v, f) in rows {
        let _ = writeln!(s, "  {label:<22} {:<18} {}", metric(b, f), f(v));
    }
}

/// Metrics as the tables show them: speeds and distances as magnitudes (the direction is named
/// in the header).
fn magnitudes(m: &Metrics) -> Metrics {
    let mut m = *m;
    m.steady_speed_m_s = m.steady_speed_m_s.abs();
    m.stopping_distance_m = m.stopping_distance_m.abs();
    m
}

/// The design rows, the baseline's `b` (when there is one) beside `d`; a throttle as every
/// output states it (`space`: the box, for a throttle at its top).
fn design_rows(s: &mut String, b: Option<&Design>, d: &Design, space: &DesignSpace) {
    let none = || "none".to_string();
    let top_a = space.box_top(Var::ThrottleA);
    let top_b = space.box_top(Var::ThrottleB);
    type Row<'a> = (&'a str, Box<dyn Fn(&Design) -> String + 'a>);
    let rows: [Row; 4] = [
        (
            "opening",
            Box::new(|d: &Design| format_quantity(d.opening_m, Dim::Length)),
        ),
        (
            "response time",
            Box::new(|d: &Design| format_quantity(d.response_time_s, Dim::Time)),
        ),
        (
            "throttle A",
            Box::new(move |d: &Design| throttle_statement(d.throttle_a_m2, top_a)),
        ),
        (
            "throttle B",
            Box::new(move |d: &Design| throttle_statement(d.throttle_b_m2, top_b)),
        ),
    ];
    let relief = |d: &Design| {
        d.relief_pressure_pa
            .map_or_else(none, |p| format_quantity(p, Dim::Pressure))
    };
    // The relief row only when a relief valve is part of either design.
    let with_relief =
        d.relief_pressure_pa.is_some() || b.is_some_and(|b| b.relief_pressure_pa.is_some());
    let relief_row: Row = ("relief valves", Box::new(relief));
    let shown = rows.iter().chain(with_relief.then_some(&relief_row));
    for (label, f) in shown {
        let _ = writeln!(s, "  {label:<22} {:<18} {}", b.map_or("-".into(), f), f(d));
    }
}

/// How the envelope was covered, in one line.
fn coverage_line(env: &Envelope, rr: &RobustResult) -> String {
    let c = &rr.coverage;
    let masses: Vec<String> = c
        .masses_kg
        .iter()
        .map(|m| {
            format!("{m:.4}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        })
        .collect();
    let positions = match &env.positions {
        None => String::new(),
        Some(p) => format!(
            " x braking positions {}",
            p.check_points()
                .iter()
                .map(|x| format_quantity(*x, Dim::Length))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut s = format!(
        "{} x {} direction(s){positions} x {} parameter set(s): checked at {} kg",
        match &env.masses {
            Masses::Interval { lo_kg, hi_kg } => format!(
                "masses {}..{}",
                format_quantity(*lo_kg, Dim::Mass),
                format_quantity(*hi_kg, Dim::Mass)
            ),
            Masses::List { masses_kg } => format!("{} mass(es)", masses_kg.len()),
        },
        env.directions.len(),
        if env.uncertain.is_empty() {
            1
        } else {
            1 + (1usize << env.uncertain.len())
        },
        masses.join(", ")
    );
    if !c.scanned_masses_kg.is_empty() {
        let _ = write!(
            s,
            " and scanned at {} masses between them",
            c.scanned_masses_kg.len()
        );
    }
    if !env.uncertain.is_empty() {
        let u: Vec<String> = env.uncertain.iter().map(|u| u.span_text()).collect();
        let _ = write!(s, "; uncertain {} (nominal and every corner)", u.join(", "));
    }
    let _ = write!(
        s,
        "; {} points verified ({} real-oil checks), the search ran on the {} that bind, in {} round(s)",
        c.checked_points,
        rr.envelope
            .points
            .iter()
            .filter(|p| p.role == Role::PeakCheck)
            .count(),
        c.searched_points,
        c.rounds
    );
    s
}

/// The recommended design at each design point of the envelope (braking time and peak), the
/// worst marked.
fn envelope_table(s: &mut String, rr: &RobustResult) {
    let Some(w) = &rr.worst else { return };
    let _ = writeln!(
        s,
        "  {:<58} {:<12} {:<12} {:<12} speed m/s",
        "point", "braking s", "peak MPa", "rating MPa"
    );
    for (i, (p, e)) in rr.envelope.points.iter().zip(&rr.points).enumerate() {
        if p.role != Role::Design {
            continue;
        }
        let worst_peak = i == w.peak_pressure_at && w.peak_ties <= 1;
        let mark = match (i == w.braking_time_at, worst_peak) {
            (true, true) => "  <- worst braking time and peak",
            (true, false) => "  <- worst braking time",
            (false, true) => "  <- worst peak",
            _ => "",
        };
        match e.metrics() {
            Some(m) => {
                let _ = writeln!(
                    s,
                    "  {:<58} {:<12.4} {:<12.3} {:<12.3} {:.4}{mark}",
                    p.label(&rr.envelope),
                    m.braking_time_s,
                    m.peak_pressure_pa / 1e6,
                    m.rating_pressure_pa / 1e6,
                    m.steady_speed_m_s.abs()
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "  {:<58} failed: {}",
                    p.label(&rr.envelope),
                    e.failure().map(ToString::to_string).unwrap_or_default()
                );
            }
        }
    }
}

/// A worst case over the envelope in words: the longest braking time and the cycle's highest
/// pressure, each with its point (or the tie that no load sets).
fn worst_words(w: &Worst, rr: &RobustResult) -> String {
    let design_points = rr
        .envelope
        .points
        .iter()
        .filter(|p| p.role == Role::Design)
        .count();
    let peak_at = if w.peak_ties > 1 {
        format!(
            "{} of the {design_points} points alike (a tie: no load sets it)",
            w.peak_ties
        )
    } else {
        rr.envelope.points[w.peak_pressure_at].label(&rr.envelope)
    };
    format!(
        "braking time {:.4} s at {}; cycle's highest pressure {} ({}) at {peak_at}",
        w.braking_time_s,
        rr.envelope.points[w.braking_time_at].label(&rr.envelope),
        format_quantity(w.peak_pressure_pa, Dim::Pressure),
        w.peak_source.text(),
    )
}

/// One line per other basin of `r` (module `optimize::robust::basins`): its speed, braking time
/// and gap to the recommended design against the fragility spread of `robustness`, its peak
/// and design, what limits it, and whether its search converged there. Shared by the table and
/// the design report.
pub(crate) fn alternative_lines(
    r: &OptimizeResult,
    stt: &Settings,
    robustness: Option<&Robustness>,
    spelling: &dyn Spelling,
) -> Vec<String> {
    let spread = robustness.map(|rb| rb.braking_time_spread_s);
    crate::optimize::robust::alternatives(r, stt, robustness)
        .into_iter()
        .filter_map(|a| {
            let m = a.evaluation.metrics()?;
            let gap = match (a.beyond_fragility_spread, spread) {
                (Some(true), Some(w)) => format!(", more than the fragility spread {w:.4} s"),
                (Some(false), Some(w)) => format!(", within the fragility spread {w:.4} s"),
                _ => String::new(),
            };
            let limits: Vec<String> = a
                .active_limits
                .iter()
                .map(|l| l.describe(spelling))
                .collect();
            // Only a converged search has found a local optimum, and an interior one only there.
            let active = if limits.is_empty() {
                "no limit active".to_string()
            } else {
                format!("limited by {}", limits.join(", "))
            };
            let limited = match (&a.stopped, limits.is_empty()) {
                (None, true) => "an interior minimum, no limit active".to_string(),
                (None, false) => active,
                (Some(why), _) => format!(
                    "{active} there; its search stopped before converging ({why}), so a faster design of this basin may lie near it"
                ),
            };
            Some(format!(
                "{:.4} m/s: braking time {:.4} s ({:.4} s {} than the recommended design{gap}), peak {}; {}; {}",
                m.steady_speed_m_s.abs(),
                m.braking_time_s,
                a.braking_time_gap_s.abs(),
                if a.braking_time_gap_s >= 0.0 { "later" } else { "sooner" },
                format_quantity(m.peak_pressure_pa, Dim::Pressure),
                design_brief(&a.evaluation.design, &stt.space),
                limited
            ))
        })
        .collect()
}
