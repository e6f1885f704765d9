//! The design report: one builder, `build`, turns an optimizer result and the
//! studies of its design (`crate::analysis::DesignAnalysis`, simulated below this layer) into
//! a [`Report`] — sections of paragraphs, lists, tables and SVG figures — that two renderers
//! draw: [`super::html`] (one self-contained page) and [`super::markdown`] (`report.md` + SVG
//! files). The builder formats; it simulates nothing. No I/O here.

use super::plot::{panels_svg, Marker, Panel};
use super::plot::{PlotError, Series};
use super::time_history_svg;
use crate::analysis::control::ControlTable;
use crate::analysis::{DesignAnalysis, PhysicsRun};
use crate::metrics::{Metrics, CAVITATION_PRESSURE_PA};
use crate::optimize::envelope::{Envelope, Point};
use crate::optimize::{Design, OptimizeResult, RobustResult, Settings};
use crate::params::{Params, PARAMS, VAPOUR_PRESSURE_PA};
use crate::problem::{Direction, Problem, ProblemIdentity};
use crate::spelling::{Describe, Spelling};
use crate::units::{format_fixed, format_quantity, Dim};

pub mod control_program;
mod envelope;
mod overview;
mod studies;

pub use envelope::envelope_figure_svg;
use envelope::envelope_section;
use overview::{comparison_section, problem_section};
use studies::{map_figures, response_time_section, sensitivity};

/// Why a report could not be built: a figure could not be drawn.
pub(crate) type ReportError = PlotError;

/// Section headings, in order (the tests look for each).
pub const SECTIONS: [&str; 12] = [
    "Problem, limits and assumptions",
    "Baseline versus recommended design",
    "The design under paper and realistic physics",
    "Time histories",
    "Speed and braking-time frontier",
    "Braking time against spool response time",
    "Peak pressure and braking time over speed and mass",
    "Sensitivity",
    "Control-program settings: switch-off lead",
    "Operating envelope, uncertainty and fragility",
    "Warnings",
    "Notes",
];

/// A table: header and rows of formatted cells.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportTable {
    /// The column headings.
    pub header: Vec<String>,
    /// The rows, one string per cell as shown.
    pub rows: Vec<Vec<String>>,
}

/// An SVG figure; `name` is the file stem the Markdown renderer uses. `point` says where its
/// numbers are (a point of the envelope, or "worst over the envelope"), `values` are the
/// numbers it states (its marks and annotations), by name, SI: `report.json` carries both, so
/// that a reader (and a test) can check them against the tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The figure's name (its file name without `.svg`).
    pub name: String,
    /// The figure's caption.
    pub caption: String,
    /// The figure as SVG.
    pub svg: String,
    /// The point the figure is drawn at, in words.
    pub point: String,
    /// The numbers the figure states, by name, SI.
    pub values: Vec<(String, f64)>,
}

/// A piece of a section.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph.
    Text(String),
    /// A bulleted list.
    List(Vec<String>),
    /// A table.
    Table(ReportTable),
    /// A figure.
    Figure(Figure),
}

/// A section of the report: its heading and its blocks, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Its heading.
    pub heading: String,
    /// Its blocks in order.
    pub blocks: Vec<Block>,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The report's title.
    pub title: String,
    /// The sections in order.
    pub sections: Vec<Section>,
    /// The control-program table shown in its section (also written by `--control`).
    pub control: ControlTable,
    /// The problem it was made on (`None` for a report of no one problem).
    pub problem: Option<ProblemIdentity>,
    /// The envelope in words, as the title and section 1 state it.
    pub envelope: String,
}

/// What the report is about.
#[derive(Clone, Copy)]
pub(crate) struct ReportInput<'a> {
    pub problem: &'a Problem,
    pub pmax_pa: f64,
    pub result: &'a OptimizeResult,
    /// False when the design was given, not optimised (`no_optimize`).
    pub optimized: bool,
    /// How the report names the settings it points to (the command line's flags, or
    /// [`crate::spelling::Plain`]).
    pub spelling: &'a dyn Spelling,
    /// The studies of `result`'s design ([`crate::analysis::analyse`]).
    pub analysis: &'a DesignAnalysis,
    /// The optimizer's answer over the operating envelope (`result` is its `result`): the
    /// envelope section's figures and tables.
    pub robust: &'a RobustResult,
    /// The problem the report is made on.
    pub identity: &'a ProblemIdentity,
    /// The optimizer's settings (the design space the other basins' designs are shown in).
    pub settings: &'a Settings,
}

/// The ranges the paper studied (§5): masses, openings, response times.
pub use crate::optimize::robust::{PAPER_MASS_KG, PAPER_OPENING_M, PAPER_RESPONSE_TIME_S};

/// The report warns when the rod comes to rest closer than this fraction of the stroke to an end.
pub(crate) const STROKE_WARNING_FRACTION: f64 = 0.05;

/// A pressure in MPa with one decimal and a typographic minus (`−0.1 MPa`), for prose.
fn prose_mpa(pa: f64) -> String {
    format!("{:.1} MPa", pa / 1e6).replace('-', "−")
}

/// The paper's studied range (§5), in words.
fn paper_range() -> String {
    format!(
        "{:.0}–{:.0} kg, openings {:.2}–{:.2} mm, t_sp {:.0}–{:.0} ms",
        PAPER_MASS_KG.0,
        PAPER_MASS_KG.1,
        PAPER_OPENING_M.0 * 1e3,
        PAPER_OPENING_M.1 * 1e3,
        PAPER_RESPONSE_TIME_S.0 * 1e3,
        PAPER_RESPONSE_TIME_S.1 * 1e3
    )
}

/// The model's assumptions (docs/simulate.md, "The model, its assumptions and limits").
fn assumptions() -> Vec<String> {
    let mut out: Vec<String> = ASSUMPTIONS.iter().map(|s| s.to_string()).collect();
    out.insert(
        5,
        format!(
            "ideal liquid: pressures may go below {} gauge, where a real oil cavitates (the report warns when they do)",
            prose_mpa(VAPOUR_PRESSURE_PA)
        ),
    );
    out
}

/// The model's assumptions but the ideal liquid's ([`assumptions`] words that one with the
/// vapour pressure).
const ASSUMPTIONS: [&str; 6] = [
    "lumped model of SPEC §1 (paper eqs. 1–12): zero-overlap 4/3 valve with port area π·d·|x_v|, orifice law regularised below the transition pressure, optional throttles in lines A and B in series with the valve",
    "compressible liquid with constant bulk modulus; chamber volumes = dead volume + piston area × stroke share",
    "LuGre friction (Coulomb, stiction, Stribeck, bristle stiffness and damping, viscous)",
    "constant supply pressure (pressure-compensated pump); no leakage, no overflow, no heat exchange",
    "no wave propagation in the lines; ideal valve, flow forces ignored",
    "braking time ends at the last instant |v| > v_stop; the stopping distance is measured from the falling edge of the command",
];

/// The design simulated with the paper's ideal liquid and with realistic physics (vapour
/// cavitation, entrained air, end stops), whichever the problem uses, with the pmax margin.
fn physics_section(
    problem: &Problem,
    runs: &[PhysicsRun],
    pmax_pa: f64,
    reference: &str,
) -> Section {
    let rows = runs
        .iter()
        .map(|r| match &r.run {
            Ok(m) => vec![
                r.problem.physics_summary(),
                fmt_pressure(m.peak_pressure_pa),
                fmt_pressure(pmax_pa - m.rating_pressure_pa),
                fmt_time(m.braking_time_s),
                fmt_pressure(m.min_pressure_pa),
            ],
            Err(e) => vec![
                r.problem.physics_summary(),
                e.to_string(),
                dash(),
                dash(),
                dash(),
            ],
        })
        .collect();
    section(
        SECTIONS[2],
        vec![
            Block::Text(format!(
                "The design at {} ({} physics is the report's problem's), under each physics. The ideal liquid of the paper lets a chamber go below the vapour pressure; real oil cavitates there, so the other chamber takes the kinetic energy alone and the braking peak rises. The margin is pmax less the cycle's highest pressure, the supply pressure at a stall included; a negative margin means the design exceeds pmax under that physics.{}",
                reference.rsplit_once(", ").map_or(reference, |(point, _)| point),
                problem.physics.name(),
                physics_differences(runs)
            )),
            table(&["physics (at the reference point)", "peak pressure", "margin to pmax", "braking time", "min pressure"], rows),
        ],
    )
}

/// The braking time and peak of every other physics against the first run's, in words (empty
/// when fewer than two runs succeeded).
fn physics_differences(runs: &[PhysicsRun]) -> String {
    let ok: Vec<(&'static str, &Metrics)> = runs
        .iter()
        .filter_map(|r| r.run.as_ref().ok().map(|m| (r.problem.physics.name(), m)))
        .collect();
    let Some((&(base_name, base), others)) = ok.split_first() else {
        return String::new();
    };
    let pct = |v: f64, of: f64| format!("{:+.0} %", (v / of - 1.0) * 100.0).replace('-', "−");
    others
        .iter()
        .map(|(name, m)| {
            let slower = if m.braking_time_s > base.braking_time_s {
                "longer, as expected: entrained air makes the liquid softer, so the braking oscillation is slower, and a chamber held at the vapour pressure no longer helps to brake the rod"
            } else {
                "not longer here"
            };
            format!(
                " Under {name} physics the design brakes in {} instead of {} under {base_name} physics ({}; the braking time is {slower}), with a peak of {} instead of {} ({}). The limits are checked under the problem's own physics; a design meant for real oil should keep its margin under both.",
                fmt_time(m.braking_time_s),
                fmt_time(base.braking_time_s),
                pct(m.braking_time_s, base.braking_time_s),
                fmt_pressure(m.peak_pressure_pa),
                fmt_pressure(base.peak_pressure_pa),
                pct(m.peak_pressure_pa, base.peak_pressure_pa),
            )
        })
        .collect()
}

// ---------------------------------------------------------------------------
// formatting (the same as the `optimize` table)

pub(crate) fn fmt_time(s: f64) -> String {
    format_fixed(s, Dim::Time)
}
pub(crate) fn fmt_pressure(pa: f64) -> String {
    format_fixed(pa, Dim::Pressure)
}
pub(crate) fn fmt_speed(v: f64) -> String {
    format_fixed(v, Dim::Velocity)
}
pub(crate) fn fmt_distance(m: f64) -> String {
    format_fixed(m, Dim::Length)
}
fn fmt_area(a: Option<f64>) -> String {
    a.map_or("none".into(), |a| format_quantity(a, Dim::Area))
}

/// A throttle's area in words, `upper_m2` the upper bound of its search box: the statement
/// every output gives ([`crate::optimize::throttle_statement`]).
pub(crate) fn fmt_throttle(a: Option<f64>, upper_m2: Option<f64>) -> String {
    crate::optimize::throttle_statement(a, upper_m2)
}

/// [`fmt_throttle`] for a table column ([`crate::optimize::throttle_brief`]).
pub(crate) fn fmt_throttle_short(a: Option<f64>, upper_m2: Option<f64>) -> String {
    crate::optimize::throttle_brief(a, upper_m2)
}

fn dash() -> String {
    "–".into()
}

fn design_values(d: &Design) -> [String; 4] {
    [
        format_quantity(d.opening_m, Dim::Length),
        format_quantity(d.response_time_s, Dim::Time),
        fmt_area(d.throttle_a_m2),
        fmt_area(d.throttle_b_m2),
    ]
}

fn section(heading: &str, blocks: Vec<Block>) -> Section {
    Section {
        heading: heading.into(),
        blocks,
    }
}

fn figure(name: &str, caption: String, svg: String) -> Block {
    figure_at(name, caption, svg, String::new(), Vec::new())
}

/// A figure whose numbers are at `point`, stating `values`.
fn figure_at(
    name: &str,
    caption: String,
    svg: String,
    point: String,
    values: Vec<(&str, f64)>,
) -> Block {
    Block::Figure(Figure {
        name: name.into(),
        caption,
        svg,
        point,
        values: values
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    })
}

fn table(header: &[&str], rows: Vec<Vec<String>>) -> Block {
    Block::Table(ReportTable {
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
    })
}

/// What every section builder needs: the input and what is derived from it once.
struct Ctx<'a> {
    problem: &'a Problem,
    pmax_pa: f64,
    r: &'a OptimizeResult,
    optimized: bool,
    spelling: &'a dyn Spelling,
    a: &'a DesignAnalysis,
    robust: &'a RobustResult,
    identity: &'a ProblemIdentity,
    settings: &'a Settings,
    /// The problem's parameters.
    q: &'a Params,
    /// The reported design and its metrics at the reference point.
    design: Design,
    best: Metrics,
    /// The baseline's metrics at the reference point, when there is a baseline.
    bm: Option<Metrics>,
    /// What the design is called: "recommended", "given design" or "closest (infeasible)".
    label: &'static str,
    /// The reference point in words: the point of the single-run studies (the envelope's
    /// heaviest mass in its first direction, nominal parameters, the problem's physics).
    reference: String,
    /// The envelope in words.
    envelope: String,
}

impl Ctx<'_> {
    /// True when the envelope has more than one design point (then the answer has a worst).
    fn many_points(&self) -> bool {
        self.robust.worst.is_some()
    }

    /// Where a design's number in the frontier and the other basins comes from: its worst over
    /// the envelope, or its one run when the envelope is one point.
    fn taken(&self) -> String {
        if self.many_points() {
            format!("the design's worst over the envelope ({})", self.envelope)
        } else {
            format!("the design's run at {}", self.reference)
        }
    }

    /// A column heading's qualifier for such a number: `, worst over the envelope`, or nothing
    /// for one point (the caption names it).
    fn worst_heading(&self) -> &'static str {
        if self.many_points() {
            ", worst over the envelope"
        } else {
            ""
        }
    }

    /// The point a figure of such numbers is at: "worst over the envelope", or the one point.
    fn worst_point(&self) -> String {
        if self.many_points() {
            "worst over the envelope".into()
        } else {
            self.reference.clone()
        }
    }
}

/// The metrics of the last history (the design's) and of the first when there are two (the
/// baseline's): the runs at the reference point.
fn reference_metrics(a: &DesignAnalysis) -> (Option<Metrics>, Option<Metrics>) {
    let design = a.histories.last().map(|h| h.sim.metrics);
    let baseline = (a.histories.len() == 2).then(|| a.histories[0].sim.metrics);
    (design, baseline)
}

/// What the report calls its design.
fn label_of(optimized: bool, feasible: bool) -> &'static str {
    match (optimized, feasible) {
        (false, _) => "given design",
        (true, true) => "recommended",
        (true, false) => "closest (infeasible)",
    }
}

/// Build the report: the sections in order ([`SECTIONS`]), the warnings gathered on the way.
pub(crate) fn build(input: ReportInput) -> Result<Report, ReportError> {
    let ReportInput {
        problem,
        pmax_pa,
        result: r,
        optimized,
        spelling,
        analysis: a,
        robust,
        identity,
        settings,
    } = input;
    let label = label_of(optimized, r.feasible);
    let (at_design, at_baseline) = reference_metrics(a);
    let c = Ctx {
        problem,
        pmax_pa,
        r,
        optimized,
        spelling,
        a,
        robust,
        identity,
        settings,
        q: &problem.params,
        design: a.design,
        best: at_design.unwrap_or(a.metrics),
        bm: at_baseline.or(a.baseline.map(|(_, m)| m)),
        label,
        reference: reference_words(problem, &robust.envelope),
        envelope: envelope_words(robust),
    };
    let mut warnings: Vec<String> = Vec::new();
    // Context and all-clears, apart from what needs the reader's attention.
    let mut notes: Vec<String> = Vec::new();
    if !r.feasible {
        warnings.push(format!(
            "the {label} design does not meet the limits (peak ≤ {}, steady speed ≥ {})",
            fmt_pressure(pmax_pa),
            fmt_speed(r.required_speed_m_s)
        ));
    }
    let mut sections = vec![
        problem_section(&c),
        comparison_section(&c),
        // the same design under both physics: the pressure limit's margin in each
        physics_section(problem, &a.physics, pmax_pa, &c.reference),
        time_history_section(&c, &mut warnings, &mut notes)?,
        frontier_section(&c)?,
        response_time_section(&c)?,
        maps_section(&c, &mut warnings)?,
        sensitivity(&a.sensitivity, &c.best, label, &c.reference)?,
        control_section(&c),
        envelope_section(robust, problem.physics, pmax_pa, spelling)?,
    ];
    closing_warnings(&c, &mut warnings, &mut notes);
    warnings.extend(robust.warnings.iter().map(|w| w.describe(spelling)));
    notes.extend(robust.notes.iter().map(|w| w.describe(spelling)));
    if warnings.is_empty() {
        warnings.push("none".into());
    }
    sections.push(section(SECTIONS[10], vec![Block::List(warnings)]));
    sections.push(section(SECTIONS[11], vec![Block::List(notes)]));
    Ok(Report {
        title: format!(
            "Braking design report — {}: {}, pmax = {}",
            identity.origin,
            c.envelope,
            fmt_pressure(pmax_pa)
        ),
        sections,
        control: a.control.clone(),
        problem: Some(identity.clone()),
        envelope: c.envelope.clone(),
    })
}

/// A point of the envelope in words with its physics: `160 kg retract, bulk_modulus -15 %,
/// paper physics` (the nominal parameters named as such).
pub(crate) fn point_words(p: &Point, env: &Envelope) -> String {
    match p.physics {
        crate::problem::Physics::Realistic => p.label(env),
        other => format!("{}, {} physics", p.label(env), other.name()),
    }
}

/// The reference point of `problem` (the envelope's carrier: its heaviest mass, first direction,
/// nominal parameters, own physics) in words.
fn reference_words(problem: &Problem, env: &Envelope) -> String {
    point_words(
        &Point {
            mass_kg: problem.params.mass,
            direction: problem.direction,
            switch_off_m: None,
            parameters: env
                .uncertain
                .iter()
                .map(|u| (u.name.clone(), u.nominal))
                .collect(),
            corner: None,
            physics: problem.physics,
            role: crate::optimize::envelope::Role::Design,
        },
        env,
    )
}

/// The envelope in words: `m = 80 kg .. 160 kg, extend and retract, bulk_modulus
/// 1.479 GPa..2.001 GPa, 200 Monte Carlo samples` (`m = 47 kg, extend` for one point).
pub(crate) fn envelope_words(rr: &RobustResult) -> String {
    let env = &rr.envelope;
    let (lo, hi) = env.masses.range();
    let mut s = if lo == hi {
        format!("m = {}", format_quantity(lo, Dim::Mass))
    } else {
        format!(
            "m = {} .. {}",
            format_quantity(lo, Dim::Mass),
            format_quantity(hi, Dim::Mass)
        )
    };
    s.push_str(&format!(
        ", {}",
        env.directions
            .iter()
            .map(|d| d.name())
            .collect::<Vec<_>>()
            .join(" and ")
    ));
    for u in &env.uncertain {
        s.push_str(&format!(", {}", u.span_text()));
    }
    if let Some(r) = &rr.reliability {
        s.push_str(&format!(", {} Monte Carlo samples", r.samples));
    }
    s
}

/// Section 3: Time histories (Fig. 4 style) of the baseline and the design, with their simulation
/// warnings and stroke margins (notes, warnings when short).
fn time_history_section(
    c: &Ctx,
    warnings: &mut Vec<String>,
    notes: &mut Vec<String>,
) -> Result<Section, ReportError> {
    let Ctx {
        q,
        label,
        spelling,
        a,
        ..
    } = *c;
    let base_eval = a.baseline;
    let mut blocks = Vec::new();
    let names: Vec<&str> = match base_eval {
        Some(_) => vec!["baseline", label],
        None => vec![label],
    };
    let mut rec_rest = None;
    for (i, (name, h)) in names.iter().zip(&a.histories).enumerate() {
        let (p, sim) = (&h.problem, &h.sim);
        let svg = time_history_svg(p, sim, &h.trace)?;
        blocks.push(figure_at(
            &format!("time-history-{}", if i + 1 == names.len() { "recommended" } else { "baseline" }),
            format!("Time history of the {name} design at {} (paper Fig. 4 style): spool position, rod velocity and chamber pressures; the falling edge and the end of braking are marked.", c.reference),
            svg,
            c.reference.clone(),
            vec![
                ("peak_pressure_pa", sim.metrics.peak_pressure_pa),
                ("braking_time_s", sim.metrics.braking_time_s),
            ],
        ));
        for w in &sim.warnings {
            warnings.push(format!("{name} design: {}", w.describe(spelling)));
        }
        if let Some(rest) = h.rest_position_m {
            if i + 1 == names.len() {
                rec_rest = Some(rest);
            }
            let to_end = match p.direction {
                Direction::Extend => q.stroke - rest,
                Direction::Retract => rest,
            };
            let msg =
                format!(
                "the {name} design stops the rod at x = {} of the {} stroke, {} before the {} end",
                fmt_distance(rest),
                fmt_distance(q.stroke),
                fmt_distance(to_end),
                if p.direction == Direction::Extend { "extended" } else { "retracted" }
            );
            if to_end < STROKE_WARNING_FRACTION * q.stroke {
                warnings.push(format!(
                    "{msg}: less than {:.0} % of the stroke, so a longer pulse or a larger opening reaches the end stop",
                    STROKE_WARNING_FRACTION * 100.0
                ));
            } else {
                notes.push(msg);
            }
        }
    }
    if rec_rest.is_none() {
        warnings.push("stroke margin: not available (no dense output)".into());
    }
    Ok(section(SECTIONS[3], blocks))
}

/// A frontier row with a braking time: the required speed, the braking time, the row.
type FrontierRow<'a> = (f64, f64, &'a crate::optimize::FrontierPoint);

/// The reported design on the frontier: the row marked recommended (the optimizer adds a row
/// for a recommendation no row holds), else at the required speed; with the mark's braking time
/// and speed. The frontier's rows are worst cases over the envelope: so is the design's mark.
fn frontier_marks(c: &Ctx, pts: &[FrontierRow]) -> (Vec<Series>, f64, f64) {
    let (best, label) = (c.a.metrics, c.label);
    let (mark_v, mark_t) = pts
        .iter()
        .filter(|p| p.2.recommended)
        .map(|p| (p.0, p.1))
        .next_back()
        .unwrap_or((c.r.required_speed_m_s, best.braking_time_s));
    let marks = vec![Series {
        label: format!(
            "{label} design: {} at {}",
            fmt_time(best.braking_time_s),
            fmt_speed(best.steady_speed_m_s.abs())
        ),
        x: vec![mark_v],
        y: vec![mark_t],
        dashed: false,
        markers: true,
        colour: None,
    }];
    (marks, mark_t, mark_v)
}

/// The frontier's rows as a table: speed, braking time, peak and the design.
fn frontier_table(c: &Ctx, pts: &[FrontierRow]) -> Block {
    let (braking, peak) = (
        format!("braking time{}", c.worst_heading()),
        format!("peak pressure{}", c.worst_heading()),
    );
    let mut header = vec![
        "speed ≥",
        &braking,
        &peak,
        "opening",
        "response time",
        "throttle A",
        "throttle B",
    ];
    // Over an envelope, the points where each row's braking time and peak are worst.
    let env = &c.robust.envelope;
    let label = |i: Option<usize>| i.map_or_else(dash, |i| env.points[i].label(env));
    if c.many_points() {
        header.extend(["braking time worst at", "peak worst at"]);
    }
    table(
        &header,
        pts.iter()
            .map(|(v, t, f)| {
                let d = f.design.map(|d| design_values(&d));
                let dv = |i: usize| d.as_ref().map_or_else(dash, |d| d[i].clone());
                let mut row = vec![
                    fmt_speed(*v),
                    fmt_time(*t),
                    f.peak_pressure_pa.map_or_else(dash, fmt_pressure),
                    dv(0),
                    dv(1),
                    dv(2),
                    dv(3),
                ];
                if c.many_points() {
                    row.push(label(f.worst_at.map(|w| w.0)));
                    row.push(label(f.worst_at.map(|w| w.1)));
                }
                row
            })
            .collect(),
    )
}

/// Section 4: The speed ↔ braking-time frontier of the search.
fn frontier_section(c: &Ctx) -> Result<Section, ReportError> {
    let Ctx {
        r, optimized, bm, ..
    } = *c;
    let pts: Vec<FrontierRow> = r
        .frontier
        .iter()
        .filter_map(|f| f.braking_time_s.map(|t| (f.required_speed_m_s, t, f)))
        .collect();
    let mut blocks = Vec::new();
    if pts.is_empty() {
        blocks.push(Block::Text(if optimized {
            "No frontier: the optimizer found no feasible design at any of the required speeds (or the objective was speed).".into()
        } else {
            "Not computed: the design was given, so there was no search.".into()
        }));
    } else {
        let series = vec![Series {
            label: "least braking time found (tuned design)".into(),
            x: pts.iter().map(|p| p.0).collect(),
            y: pts.iter().map(|p| p.1).collect(),
            dashed: false,
            markers: true,
            colour: None,
        }];
        let (marks, mark_t, mark_v) = frontier_marks(c, &pts);
        let panel = Panel {
            title: "Speed ↔ braking-time frontier (peak ≤ pmax)".into(),
            x_label: "required steady speed (m/s)".into(),
            y_label: "braking time (s)".into(),
            series,
            right: None,
            markers: vec![Marker {
                x: r.required_speed_m_s,
                label: format!("required {}", fmt_speed(r.required_speed_m_s)),
            }],
            hlines: vec![],
            log_x: false,
            marks,
            y_range: None,
        };
        // the baseline is stated, not drawn: far above the frontier, it would squeeze the
        // curve into the bottom of an otherwise empty plot
        let baseline = bm.map_or_else(String::new, |b| {
            format!(
                " The baseline brakes in {} at its steady speed of {} at {} (not drawn, so that the axis fits the frontier).",
                fmt_time(b.braking_time_s),
                fmt_speed(b.steady_speed_m_s.abs()),
                c.reference
            )
        });
        blocks.push(figure_at(
            "frontier",
            format!("The least braking time the search found for each required steady speed, all with peak ≤ pmax, each {}.{baseline}", c.taken()),
            panels_svg(&[panel], 1000, 420)?,
            c.worst_point(),
            vec![("recommended_braking_time_s", mark_t), ("recommended_speed_m_s", mark_v)],
        ));
        blocks.push(frontier_table(c, &pts));
    }
    blocks.extend(other_basins(c));
    Ok(section(SECTIONS[4], blocks))
}

/// The other basins the search found (the command line's "another basin" lines): a design far
/// from the recommended one, at another steady speed, that the engineer may prefer.
fn other_basins(c: &Ctx) -> Vec<Block> {
    if !c.optimized {
        return Vec::new();
    }
    let lines = super::tables::optimize::alternative_lines(
        c.r,
        c.settings,
        c.robust.robustness.as_ref(),
        c.spelling,
    );
    if lines.is_empty() {
        return Vec::new();
    }
    vec![
        Block::Text(format!(
            "Another basin: the best design the search found at a different steady speed, each {}; requiring a band of steady speed around it designs there.",
            c.taken()
        )),
        Block::List(lines),
    ]
}

/// Where the curves and maps of one direction are: the problem's direction, the nominal
/// parameters, its physics.
fn curve_point(c: &Ctx) -> String {
    let env = &c.robust.envelope;
    format!(
        "{}{}, {} physics",
        c.problem.direction.name(),
        if env.uncertain.is_empty() {
            ""
        } else {
            ", nominal parameters"
        },
        c.problem.physics.name()
    )
}

/// Section 6: The peak-pressure and braking-time maps over speed × mass (Figs. 6–7 read as maps).
fn maps_section(c: &Ctx, warnings: &mut Vec<String>) -> Result<Section, ReportError> {
    let Ctx {
        q,
        a,
        design,
        best,
        bm,
        label,
        pmax_pa,
        ..
    } = *c;
    let (openings, grid_masses) = (&a.openings_m, &a.masses_kg);
    let (lo, hi) = c.robust.envelope.masses.range();
    let mass_words = if lo < hi {
        format!(
            "{} masses from the envelope's lightest {} to its heaviest {}",
            grid_masses.len(),
            format_quantity(lo, Dim::Mass),
            format_quantity(hi, Dim::Mass)
        )
    } else {
        format!(
            "{} masses around {}",
            grid_masses.len(),
            format_quantity(q.mass, Dim::Mass)
        )
    };
    let mut blocks = vec![Block::Text(format!(
        "Paper Figs. 6–7 read as maps, {}: {} openings around {} × {mass_words}. Each column is one opening; its speed is that opening's steady speed at the lightest mass. The line on the peak-pressure map is the pmax contour (cells beyond it exceed the limit), and its colours run from 0 to pmax (cells beyond pmax in the last colour); on the braking-time map the line is the {}.",
        curve_point(c),
        openings.len(),
        format_quantity(design.opening_m, Dim::Length),
        if bm.is_some() { format!("baseline's braking time at {} (cells on the fast side brake faster than the baseline)", c.reference) } else { "recommended braking time".to_string() }
    ))];
    let tb_level = bm.map_or(best.braking_time_s, |b| b.braking_time_s);
    for (map, (name, file)) in a
        .maps
        .iter()
        .zip([(label, "recommended"), ("baseline", "baseline")])
    {
        blocks.extend(map_figures(
            name,
            file,
            &map.design,
            &map.cells,
            pmax_pa,
            tb_level,
            warnings,
        )?);
    }
    Ok(section(SECTIONS[6], blocks))
}

/// Section 8: The control-program table: switch-off lead against speed and mass.
fn control_section(c: &Ctx) -> Section {
    let Ctx { a, design, .. } = *c;
    let control = a.control.clone();
    let rows = control
        .rows
        .iter()
        .map(|c| {
            vec![
                format_quantity(c.opening_m, Dim::Length),
                c.steady_speed_m_s.map_or_else(dash, |v| fmt_speed(v.abs())),
                format_quantity(c.mass_kg, Dim::Mass),
                c.switch_off_lead_m.map_or_else(dash, fmt_distance),
                c.lead_mass_minus_10_m.map_or_else(dash, fmt_distance),
                c.lead_mass_plus_10_m.map_or_else(dash, fmt_distance),
                c.lead_spread_m.map_or_else(dash, fmt_distance),
                c.braking_time_s.map_or_else(dash, fmt_time),
            ]
        })
        .collect();
    section(
        SECTIONS[8],
        vec![
            Block::Text(format!(
                "Switch the valve off this far before the target position and the rod stops on target ({}): the lead is the stopping distance measured from the falling edge of the command (it includes the travel while the spool closes in t_sp = {}). It grows with speed and mass; the spread column is the range over mass −10 % … +10 %{}, the tolerance a control program must allow when the load is uncertain. The same table can be written as a CSV or JSON file for the control program.",
                curve_point(c),
                format_quantity(design.response_time_s, Dim::Time),
                if c.robust.envelope.masses.range().0 < c.robust.envelope.masses.range().1 {
                    " kept within the envelope's masses (at its lightest and heaviest mass the run beyond it is the mass itself)"
                } else {
                    ""
                },
            )),
            table(
                &["opening", "steady speed", "mass", "switch-off lead", "lead at −10 % mass", "lead at +10 % mass", "spread", "braking time"],
                rows,
            ),
        ],
    )
}

/// The values the studies around the design simulate beyond the paper's range: the maps' masses
/// and openings and the response-time curves' masses.
fn studies_beyond_paper(a: &DesignAnalysis) -> Vec<String> {
    let span = |v: &mut dyn Iterator<Item = f64>| {
        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
    };
    let cells = || a.maps.iter().flat_map(|m| &m.cells);
    let masses = span(
        &mut cells()
            .map(|c| c.mass_kg)
            .chain(a.response_time.masses_kg.iter().copied()),
    );
    let openings = span(&mut cells().map(|c| c.opening_m));
    let beyond = |(lo, hi): (f64, f64), paper: (f64, f64), dim: Dim| -> Vec<String> {
        [(lo, lo < paper.0 - 1e-12), (hi, hi > paper.1 + 1e-12)]
            .iter()
            .filter(|(v, out)| *out && v.is_finite())
            .map(|(v, _)| format_quantity(*v, dim))
            .collect()
    };
    beyond(masses, PAPER_MASS_KG, Dim::Mass)
        .into_iter()
        .chain(beyond(openings, PAPER_OPENING_M, Dim::Length))
        .collect()
}

/// Section 9: The warnings every report ends with: cavitation and extrapolation beyond the paper's
/// range (their all-clears are notes).
fn closing_warnings(c: &Ctx, warnings: &mut Vec<String>, notes: &mut Vec<String>) {
    let Ctx {
        a, design, label, ..
    } = *c;
    // The lowest pressure over the envelope (the worst case's).
    let lowest = a.metrics.min_pressure_pa;
    if lowest >= CAVITATION_PRESSURE_PA {
        notes.push(format!(
            "no cavitation in the {label} design: its lowest pressure over the envelope {} stays above {}",
            fmt_pressure(lowest),
            prose_mpa(CAVITATION_PRESSURE_PA)
        ));
    }
    let out = |v: f64, (lo, hi): (f64, f64)| v < lo - 1e-12 || v > hi + 1e-12;
    let mut extra = Vec::new();
    let (mlo, mhi) = c.robust.envelope.masses.range();
    for m in if mlo == mhi {
        vec![mlo]
    } else {
        vec![mlo, mhi]
    } {
        if out(m, PAPER_MASS_KG) {
            extra.push(format!("mass {}", format_quantity(m, Dim::Mass)));
        }
    }
    if out(design.opening_m, PAPER_OPENING_M) {
        extra.push(format!(
            "opening {}",
            format_quantity(design.opening_m, Dim::Length)
        ));
    }
    if out(design.response_time_s, PAPER_RESPONSE_TIME_S) {
        extra.push(format!(
            "response time {}",
            format_quantity(design.response_time_s, Dim::Time)
        ));
    }
    if design.throttle_a_m2.is_some() || design.throttle_b_m2.is_some() {
        extra.push("throttles (the paper studied none)".into());
    }
    let studies = studies_beyond_paper(a);
    if !studies.is_empty() {
        extra.push(format!(
            "the maps and response-time curves around the design reach {}",
            studies.join(", ")
        ));
    }
    if extra.is_empty() {
        notes.push(format!("no extrapolation: every value is simulated (no surrogate model), and the design lies within the paper's studied range ({})", paper_range()));
    } else {
        warnings.push(format!(
            "extrapolation: every value is simulated (no surrogate model), but the model is used outside the paper's studied range ({}): {}",
            paper_range(),
            extra.join(", ")
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_throttle_at_the_top_of_its_box_is_shown_as_simulated_and_marked() {
        let hi = Some(200e-6);
        assert_eq!(fmt_throttle_short(Some(200e-6), hi), "200 mm2 (box top)");
        assert!(fmt_throttle(Some(200e-6), hi).contains("the top of its search box"));
        assert_eq!(fmt_throttle_short(None, hi), "none");
        // Below the bound, or without a box, it is the area alone.
        assert_eq!(fmt_throttle_short(Some(126.5e-6), hi), "126.5 mm2");
        assert_eq!(fmt_throttle_short(Some(200e-6), None), "200 mm2");
    }
}
