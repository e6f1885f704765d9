//! The operating-envelope section of the design report: how the envelope was
//! covered, the design's braking time and peak across the mass range in each direction with the
//! worst points marked, the uncertainty corners, the fragility, the real-oil check and, with
//! `samples`, the Monte Carlo check and its histograms. Everything is read off the optimizer's
//! [`RobustResult`] (computed below this layer); this file only formats.

use super::SECTIONS;
use super::{dash, figure, fmt_pressure, fmt_time, section, table, Block, ReportError, Section};
use crate::optimize::robust::{fragility_neighbourhood, NEAR_BEST_FRACTION};
use crate::optimize::{MassCurve, RobustResult};
use crate::problem::Physics;
use crate::report::plot::{
    envelope_svg, histogram_svg, EnvelopeFigure, HistogramPanel, Marker, Series, WorstMark,
};
use crate::spelling::{Setting, Spelling};
use crate::units::{format_quantity, Dim};

/// Index of this section in [`SECTIONS`].
const SECTION: usize = 9;

/// A pressure in the plots' unit (MPa).
fn mpa(pa: f64) -> f64 {
    pa * Dim::Pressure.display_unit().1
}

/// A curve's legend label: `extend, realistic physics, worst over the box`.
fn curve_label(c: &MassCurve, problem_physics: Physics) -> String {
    let mut s = c.direction.name().to_string();
    if c.physics != problem_physics {
        s.push_str(&format!(", {} physics", c.physics.name()));
    }
    s.push_str(if c.over_box {
        ", worst over the uncertainty box"
    } else {
        ", nominal parameters"
    });
    s
}

/// The envelope figure: each direction's curves, the worst braking time and peak marked.
fn envelope_figure(
    rr: &RobustResult,
    physics: Physics,
    pmax_pa: f64,
) -> Result<Block, ReportError> {
    let env = &rr.envelope;
    let (point, values) = match &rr.worst {
        Some(w) => (
            format!(
                "worst over the envelope (braking time at {}, rating pressure at {})",
                super::point_words(&env.points[w.braking_time_at], env),
                super::point_words(&env.points[w.peak_pressure_at], env)
            ),
            vec![
                ("worst_braking_time_s", w.braking_time_s),
                ("worst_rating_pressure_pa", w.peak_pressure_pa),
            ],
        ),
        None => (String::new(), Vec::new()),
    };
    Ok(super::figure_at(
        "envelope",
        "The design across the mass range of its envelope: braking time (top) and peak pressure (middle) at every checked mass under the problem's physics, and the real-oil check's peaks with realistic physics (bottom), for each direction — one colour per direction and physics, solid at the nominal parameters and dashed for the worst over the uncertainty box. The longest braking time and the highest braking peak (of the problem's physics) are marked in black; the worst rating pressure (the cycle's highest, the supply at a stall included) is section 2's.".into(),
        envelope_figure_svg(rr, physics, pmax_pa)?,
        point,
        values,
    ))
}

/// The SVG of the envelope figure (the report's, and the live envelope view of
/// `advisor serve`): the design's braking time and peak across the mass range of `rr`'s
/// envelope, per direction, in the problem's `physics`, with `pmax_pa` drawn.
pub fn envelope_figure_svg(
    rr: &RobustResult,
    physics: Physics,
    pmax_pa: f64,
) -> Result<String, crate::report::plot::PlotError> {
    let curves = rr.mass_curves();
    // One colour per direction and physics, solid at the nominal parameters and dashed for the
    // worst over the box: a reader pairs the two curves of one case at a glance.
    let mut cases: Vec<(crate::problem::Direction, Physics)> = Vec::new();
    for c in &curves {
        if !cases.contains(&(c.direction, c.physics)) {
            cases.push((c.direction, c.physics));
        }
    }
    let series = |c: &MassCurve, y: Vec<f64>| Series {
        label: curve_label(c, physics),
        x: c.masses_kg.clone(),
        y,
        dashed: c.over_box,
        markers: true,
        colour: cases.iter().position(|k| *k == (c.direction, c.physics)),
    };
    let braking = curves
        .iter()
        .filter(|c| c.physics == physics)
        .map(|c| series(c, c.braking_time_s.clone()))
        .collect();
    // The peaks of each physics in a panel of their own: a real-oil curve drawn over the
    // paper's would hide it, and one panel's legend would name every case.
    let peak = curves
        .iter()
        .filter(|c| c.physics == physics)
        .map(|c| series(c, c.peak_pressure_pa.iter().map(|&p| mpa(p)).collect()))
        .collect();
    let realistic_peak = curves
        .iter()
        .filter(|c| c.physics != physics)
        .map(|c| series(c, c.peak_pressure_pa.iter().map(|&p| mpa(p)).collect()))
        .collect();
    let env = &rr.envelope;
    let mark = |i: usize, value: f64, what: &str| WorstMark {
        mass_kg: env.points[i].mass_kg,
        value,
        label: format!("worst {what}: {}", env.points[i].label(env)),
    };
    let worst_braking = rr
        .worst
        .as_ref()
        .map(|w| mark(w.braking_time_at, w.braking_time_s, "braking time"));
    let worst_peak = highest_braking_peak(&curves, physics);
    let fig = EnvelopeFigure {
        braking,
        peak,
        realistic_peak,
        worst_braking,
        worst_peak,
        pmax_mpa: mpa(pmax_pa),
    };
    envelope_svg(&fig)
}

/// The peak panel's mark: the highest braking peak of its own curves (`physics`'). The worst
/// case's pressure is the rating pressure, which a stall's supply level may set at every load:
/// drawn on the braking peaks' panel it would lie on none of them.
fn highest_braking_peak(curves: &[MassCurve], physics: Physics) -> Option<WorstMark> {
    curves
        .iter()
        .filter(|c| c.physics == physics)
        .flat_map(|c| {
            c.masses_kg
                .iter()
                .zip(&c.peak_pressure_pa)
                .map(move |(m, p)| (c, *m, *p))
        })
        .filter(|x| x.2.is_finite())
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(c, m, p)| WorstMark {
            mass_kg: m,
            value: mpa(p),
            label: format!(
                "highest braking peak: {} {}",
                format_quantity(m, Dim::Mass),
                curve_label(c, physics)
            ),
        })
}

/// How the envelope was covered, in words.
fn coverage_text(rr: &RobustResult) -> String {
    let env = &rr.envelope;
    let c = &rr.coverage;
    let masses: Vec<String> = c
        .masses_kg
        .iter()
        .map(|m| format_quantity(*m, Dim::Mass))
        .collect();
    let dirs: Vec<&str> = env.directions.iter().map(|d| d.name()).collect();
    let sets = if env.uncertain.is_empty() {
        "the nominal parameters".to_string()
    } else {
        format!(
            "the nominal parameters and the {} corners of the uncertainty box",
            1u32 << env.uncertain.len()
        )
    };
    let mut s = format!(
        "The design must meet every limit at every point of its operating envelope: masses {}, direction {}, {}. It was verified at {} points ({} simulated by the last search round, {} round(s) of outer approximation).",
        masses.join(", "),
        dirs.join(" and "),
        sets,
        c.checked_points,
        c.searched_points,
        c.rounds
    );
    if !c.scanned_masses_kg.is_empty() {
        s.push_str(&format!(
            " Between the checked masses, {} masses were scanned per direction at its worst parameter set.",
            c.scanned_masses_kg.len()
        ));
    }
    s
}

/// An uncertain parameter's span: `bulk_modulus 1.1 GPa..1.5 GPa (nominal 1.3 GPa)`.
fn uncertain_span(u: &crate::optimize::Uncertain) -> String {
    let f = |x| format_quantity(x, u.dim());
    format!(
        "{} {}..{} (nominal {})",
        u.name,
        f(u.lo),
        f(u.hi),
        f(u.nominal)
    )
}

/// The uncertainty corners: the design's worst case at each parameter set.
fn corners_blocks(rr: &RobustResult, spelling: &dyn Spelling) -> Vec<Block> {
    let env = &rr.envelope;
    if env.uncertain.is_empty() {
        return vec![Block::Text(format!(
            "Uncertainty corners: none — no uncertain parameters were given ({} adds them), so the design is checked at the nominal parameters only.",
            spelling.spell(Setting::Value("uncertain", "NAME=±X%"))
        ))];
    }
    let rows = rr
        .corner_cases()
        .iter()
        .map(|c| {
            let at = |i: usize| {
                let p = &env.points[i];
                format!(
                    "{} {}",
                    format_quantity(p.mass_kg, Dim::Mass),
                    p.direction.name()
                )
            };
            let set = if c.corner.is_none() {
                "nominal".to_string()
            } else {
                env.parameters_label(&c.parameters)
            };
            let found = c.braking_time_s.is_finite();
            vec![
                set,
                if found {
                    fmt_time(c.braking_time_s)
                } else {
                    dash()
                },
                if found { at(c.braking_time_at) } else { dash() },
                if found {
                    fmt_pressure(c.peak_pressure_pa)
                } else {
                    dash()
                },
                if found {
                    at(c.peak_pressure_at)
                } else {
                    dash()
                },
                c.realistic_peak_pa.map_or_else(dash, fmt_pressure),
                c.failed.to_string(),
            ]
        })
        .collect();
    let boxes: Vec<String> = env.uncertain.iter().map(uncertain_span).collect();
    vec![
        Block::Text(format!(
            "Uncertainty corners: the uncertain parameters vary in the box {}; the design is judged at the nominal point and at every corner. Each row is the design's worst case at one parameter set, over the masses and directions.",
            boxes.join(", ")
        )),
        table(
            &[
                "parameter set",
                "worst braking time",
                "at",
                "worst peak",
                "at",
                "realistic peak",
                "failed runs",
            ],
            rows,
        ),
    ]
}

/// The fragility of the design: its neighbourhood ([`fragility_neighbourhood`]).
fn fragility_blocks(rr: &RobustResult) -> Vec<Block> {
    let Some(r) = &rr.robustness else {
        return vec![Block::Text(
            "Fragility: not measured (no design met the limits, or the design was given).".into(),
        )];
    };
    vec![
        Block::Text(format!(
            "Fragility: the design's worst case over the envelope at {}, {} neighbours; among {} design(s) found within {:.0} % of the best worst-case braking time, this one has the smallest spread.",
            fragility_neighbourhood(),
            r.neighbours,
            r.candidates,
            100.0 * NEAR_BEST_FRACTION
        )),
        table(
            &["", "value"],
            vec![
                vec!["worst braking time of the design".into(), fmt_time(r.braking_time_s)],
                vec!["worst braking time in its neighbourhood".into(), fmt_time(r.worst_braking_time_s)],
                vec![
                    "braking-time spread".into(),
                    format!(
                        "{} ({:.1} % of the braking time)",
                        fmt_time(r.braking_time_spread_s),
                        100.0 * r.braking_time_spread_s / r.braking_time_s
                    ),
                ],
                vec!["worst peak in its neighbourhood".into(), fmt_pressure(r.worst_peak_pressure_pa)],
            ],
        ),
    ]
}

/// The real-oil check: the design with realistic physics at its worst point.
fn realistic_blocks(rr: &RobustResult, pmax_pa: f64, spelling: &dyn Spelling) -> Vec<Block> {
    let Some(r) = &rr.realistic else {
        return vec![Block::Text(
            "Real-oil check: the problem already uses realistic physics, so every point above is simulated with cavitating oil.".into(),
        )];
    };
    let at = r.at.label(&rr.envelope);
    let (peak, bt, min) = match r.evaluation.metrics() {
        Some(m) => (
            fmt_pressure(m.peak_pressure_pa),
            fmt_time(m.braking_time_s),
            fmt_pressure(m.min_pressure_pa),
        ),
        None => ("run failed".into(), dash(), dash()),
    };
    let verdict = match r.evaluation.metrics() {
        Some(m) if m.peak_pressure_pa <= pmax_pa => "within pmax".to_string(),
        _ if r.waived => format!(
            "over pmax, waived by {}",
            spelling.spell(Setting::Name("allow_cavitation"))
        ),
        _ => "over pmax: not feasible".to_string(),
    };
    vec![
        Block::Text(
            "Real-oil check: the design simulated with realistic physics (vapour cavitation, entrained air, end stops) at its worst point; under paper physics its realistic peak must stay within pmax.".into(),
        ),
        table(
            &["at", "peak pressure", "braking time", "min pressure", "pmax", "verdict"],
            vec![vec![at, peak, bt, min, fmt_pressure(pmax_pa), verdict]],
        ),
    ]
}

/// The Monte Carlo check and its histograms, when sampled.
fn reliability_blocks(
    rr: &RobustResult,
    pmax_pa: f64,
    spelling: &dyn Spelling,
) -> Result<Vec<Block>, ReportError> {
    let Some(r) = &rr.reliability else {
        return Ok(vec![Block::Text(format!(
            "Monte Carlo check: not run ({} adds one).",
            spelling.spell(Setting::Value("samples", "N"))
        ))]);
    };
    let mut blocks = vec![
        Block::Text(format!(
            "Monte Carlo check: {} samples (seed {}) uniform over the masses, directions and uncertainty box.",
            r.samples, r.seed
        )),
        table(
            &["", "value"],
            vec![
                vec![
                    "P(peak > pmax)".into(),
                    format!(
                        "{:.4} (95 % interval {:.4}..{:.4})",
                        r.exceedance_probability, r.exceedance_ci95[0], r.exceedance_ci95[1]
                    ),
                ],
                vec!["braking time, median".into(), fmt_time(r.braking_time_p50_s)],
                vec!["braking time, 95th percentile".into(), fmt_time(r.braking_time_p95_s)],
                vec!["failed runs".into(), r.failed.to_string()],
            ],
        ),
    ];
    let (unit, scale) = Dim::Pressure.display_unit();
    let line = |x: f64, label: &str| Marker {
        x,
        label: label.into(),
    };
    let panels = [
        HistogramPanel {
            title: "Braking time of the samples".into(),
            x_label: "braking time (s)".into(),
            histogram: &r.braking_time_histogram,
            scale: 1.0,
            markers: vec![
                line(r.braking_time_p50_s, "median"),
                line(r.braking_time_p95_s, "95th percentile"),
            ],
        },
        HistogramPanel {
            title: "Peak pressure of the samples".into(),
            x_label: format!("peak pressure ({unit})"),
            histogram: &r.peak_pressure_histogram,
            scale,
            markers: vec![line(pmax_pa * scale, "pmax")],
        },
    ];
    if r.braking_time_histogram.counts.is_empty() {
        blocks.push(Block::Text(
            "No histogram: every sample's run failed.".into(),
        ));
    } else {
        blocks.push(figure(
            "monte-carlo",
            "Histograms of the Monte Carlo samples: braking time (median and 95th percentile marked) and peak pressure (pmax marked).".into(),
            histogram_svg(&panels)?,
        ));
    }
    Ok(blocks)
}

/// The section: coverage, the envelope figure, corners, fragility, real-oil check, Monte Carlo.
pub(super) fn envelope_section(
    rr: &RobustResult,
    physics: Physics,
    pmax_pa: f64,
    spelling: &dyn Spelling,
) -> Result<Section, ReportError> {
    let mut blocks = vec![Block::Text(coverage_text(rr))];
    if rr.worst.is_some() {
        blocks.push(envelope_figure(rr, physics, pmax_pa)?);
    } else {
        blocks.push(Block::Text(format!(
            "One scenario, so no envelope figure: a mass interval or list ({}) and both directions ({}) make the design hold across the load range.",
            spelling.spell(Setting::Value("mass", "17kg..57kg")),
            spelling.spell(Setting::Value("direction", "extend,retract"))
        )));
    }
    blocks.extend(corners_blocks(rr, spelling));
    blocks.extend(fragility_blocks(rr));
    blocks.extend(realistic_blocks(rr, pmax_pa, spelling));
    blocks.extend(reliability_blocks(rr, pmax_pa, spelling)?);
    Ok(section(SECTIONS[SECTION], blocks))
}
