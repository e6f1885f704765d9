//! Sections 1 and 2 of the design report: the problem with its envelope (masses, directions,
//! uncertain box, samples), limits and parameters; the baseline against the reported design,
//! each worst over the envelope with its point, then both at the reference point.

use super::*;

/// Section 1: The problem: limits, pulse, direction, response model and the parameters (the design
/// variables only when the design was given).
pub(super) fn problem_section(c: &Ctx) -> Section {
    let Ctx {
        problem,
        pmax_pa,
        r,
        optimized,
        ..
    } = *c;
    let q = &problem.params;
    let mut rows = vec![
        vec![
            "pressure limit pmax".into(),
            fmt_pressure(pmax_pa),
            "peak pressure allowed during braking".into(),
        ],
        vec![
            "required steady speed".into(),
            fmt_speed(r.required_speed_m_s),
            if optimized {
                "the baseline's highest speed under pmax, unless a required speed was given".into()
            } else {
                "the given design's own speed, unless a required speed was given".into()
            },
        ],
        vec![
            "pulse".into(),
            format!(
                "{} → {}",
                format_quantity(q.pulse_on, Dim::Time),
                format_quantity(q.pulse_off, Dim::Time)
            ),
            "rising and falling edge of the valve command".into(),
        ],
        vec![
            "response model".into(),
            problem.response_model.name().into(),
            "spool response law".into(),
        ],
    ];
    rows.extend(envelope_rows(c));
    rows.extend(parameter_rows(problem, optimized));
    section(
        SECTIONS[0],
        vec![
            Block::Text(format!(
                "Braking of a hydraulic cylinder driven by a 4/3 spool valve with a pulse command: {} design for the least braking time with peak pressure ≤ {} and steady speed ≥ {}. Every figure below is a simulation of the full model (no surrogate).",
                if optimized { "the optimizer searched the" } else { "the report checks a given" },
                fmt_pressure(pmax_pa),
                fmt_speed(r.required_speed_m_s)
            )),
            Block::Text(format!(
                "{}. The envelope: {}. Every number below names the point it belongs to: a mass, a direction, a set of the uncertain parameters and the physics, or \"worst over the envelope\" with the point where it is worst. The single-run studies (time histories, physics, sensitivity) are at the reference point {}: the envelope's heaviest mass in its first direction at the nominal parameters; the maps, curves and the control table span the envelope's masses.",
                c.identity.summary(),
                c.envelope,
                c.reference
            )),
            table(&["quantity", "value", "meaning"], rows),
            Block::Text("Assumptions and limits of the model:".into()),
            Block::List(assumptions()),
        ],
    )
}

/// The envelope's rows of section 1: the masses (with those checked), the directions, each
/// uncertain parameter's span and the Monte Carlo samples.
fn envelope_rows(c: &Ctx) -> Vec<Vec<String>> {
    let mut rows = vec![
        vec![
            "masses".into(),
            {
                let (lo, hi) = c.robust.envelope.masses.range();
                if lo == hi {
                    format_quantity(lo, Dim::Mass)
                } else {
                    format!(
                        "{} .. {} (checked at {})",
                        format_quantity(lo, Dim::Mass),
                        format_quantity(hi, Dim::Mass),
                        c.robust
                            .coverage
                            .masses_kg
                            .iter()
                            .map(|m| format_quantity(*m, Dim::Mass))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }
            },
            "the loads the design must carry".into(),
        ],
        vec![
            "directions".into(),
            c.robust
                .envelope
                .directions
                .iter()
                .map(|d| d.name())
                .collect::<Vec<_>>()
                .join(" and "),
            "directions of motion".into(),
        ],
    ];
    for u in &c.robust.envelope.uncertain {
        rows.push(vec![
            format!("uncertain {}", u.name),
            u.span_text(),
            "every point is judged at the nominal value and at both ends (every corner of the box)"
                .into(),
        ]);
    }
    if let Some(r) = &c.robust.reliability {
        rows.push(vec![
            "Monte Carlo samples".into(),
            format!("{} (seed {})", r.samples, r.seed),
            "uniform over the masses, directions and uncertainty box".into(),
        ]);
    }
    rows
}

/// The parameters of section 1: every parameter but the design variables (the optimizer's
/// output, in the next section, unless the design was given) and the mass (the envelope's).
fn parameter_rows(problem: &Problem, optimized: bool) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for p in PARAMS {
        // The design variables are in the next section (they are the optimizer's output); the
        // mass is the envelope's.
        if (crate::optimize::Var::from_name(p.name).is_some() && optimized) || p.name == "mass" {
            continue;
        }
        if let Some(v) = p.get(&problem.params) {
            rows.push(vec![p.name.into(), format_quantity(v, p.dim), p.doc.into()]);
        }
    }
    rows
}

/// Section 2: Baseline against the reported design: the worst over the envelope of each (with
/// its point), then both at the reference point: design values, metrics, margin.
pub(super) fn comparison_section(c: &Ctx) -> Section {
    let Ctx {
        pmax_pa,
        best,
        label,
        ..
    } = *c;
    let (base_eval, design) = (c.a.baseline, c.design);
    let mut blocks = Vec::new();
    worst_blocks(c, &mut blocks);
    let names = ["opening", "response time", "throttle A", "throttle B"];
    let bd = base_eval.map(|(d, _)| design_values(&d));
    let rd = design_values(&design);
    let mut rows: Vec<Vec<String>> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            vec![
                n.to_string(),
                bd.as_ref().map_or_else(dash, |b| b[i].clone()),
                rd[i].clone(),
            ]
        })
        .collect();
    let bm = c.bm;
    type MetricRow = (&'static str, fn(&Metrics) -> String);
    let metric_rows: [MetricRow; 9] = [
        ("steady speed", |m| fmt_speed(m.steady_speed_m_s)),
        ("required flow", |m| {
            crate::report::peaks::flow_text(m.required_flow_m3_s)
        }),
        ("braking time", |m| fmt_time(m.braking_time_s)),
        ("settling time", |m| {
            format!(
                "{} (into ±{})",
                fmt_time(m.settling_time_s),
                fmt_distance(m.settle_band_m)
            )
        }),
        ("braking peak pressure", |m| {
            fmt_pressure(m.peak_pressure_pa)
        }),
        (
            "rating pressure (the cycle's highest, supply at a stall included)",
            |m| crate::report::peaks::rating_text(m),
        ),
        ("min pressure", |m| fmt_pressure(m.min_pressure_pa)),
        ("stopping distance", |m| fmt_distance(m.stopping_distance_m)),
        ("speed fluctuations", |m| m.speed_fluctuations.to_string()),
    ];
    for (n, f) in metric_rows {
        rows.push(vec![n.into(), bm.as_ref().map_or_else(dash, f), f(&best)]);
    }
    rows.push(vec![
        "margin to pmax (on the rating pressure)".into(),
        bm.map_or_else(dash, |m| fmt_pressure(pmax_pa - m.rating_pressure_pa)),
        fmt_pressure(pmax_pa - best.rating_pressure_pa),
    ]);
    let head = format!("at {}", c.reference);
    blocks.push(table(&[head.as_str(), "baseline", label], rows));
    blocks.extend(chamber_blocks(&best, label, &c.reference));
    if let Some(b) = bm {
        blocks.push(Block::Text(format!(
            "Braking time at {}: {} → {} ({:+.1} %). The baseline is t_sp = 0 without throttles at the largest opening whose peak stays within pmax over the envelope.",
            c.reference,
            fmt_time(b.braking_time_s),
            fmt_time(best.braking_time_s),
            100.0 * (best.braking_time_s - b.braking_time_s) / b.braking_time_s
        )));
    } else {
        blocks.push(Block::Text(
            "No baseline: even the smallest opening exceeds pmax at t_sp = 0 without throttles."
                .into(),
        ));
    }
    section(SECTIONS[1], blocks)
}

/// The `label` design's pressures per chamber (`best`, at `reference`): what they are, and
/// their table.
fn chamber_blocks(best: &Metrics, label: &str, reference: &str) -> [Block; 2] {
    let chambers = (1..=2u8)
        .map(|k| {
            let mut row = vec![crate::report::peaks::chamber_label(k).to_string()];
            row.extend(crate::report::peaks::chamber_cells(best, k));
            row
        })
        .collect();
    [
        Block::Text(format!(
            "The {label} design's pressures per chamber at {reference}: the level at the falling edge, the rise the braking adds above it, the highest pressure over the whole cycle (acceleration, motion, braking) and the level at a stall (the supply pressure in the chamber the valve feeds, at every stall and end of stroke). A cylinder, its hoses and fittings are rated for the highest of them, the rating pressure {}.",
            crate::report::peaks::rating_text(best)
        )),
        table(
            &[
                "chamber",
                "falling edge",
                "braking rise",
                "cycle peak",
                "stall",
                "peak from",
            ],
            chambers,
        ),
    ]
}

/// Section 2's first table: the worst over the envelope of each design, with its point.
fn worst_blocks(c: &Ctx, blocks: &mut Vec<Block>) {
    let (pmax_pa, label) = (c.pmax_pa, c.label);
    let env = &c.robust.envelope;
    if let Some(w) = &c.robust.worst {
        let at = |i: usize| point_words(&env.points[i], env);
        let bw = c.robust.baseline_worst.as_ref();
        let base_bt = bw.map_or_else(dash, |b| {
            format!(
                "{} (at {})",
                fmt_time(b.braking_time_s),
                at(b.braking_time_at)
            )
        });
        let base_pk = bw.map_or_else(dash, |b| {
            format!(
                "{} (at {})",
                fmt_pressure(b.peak_pressure_pa),
                at(b.peak_pressure_at)
            )
        });
        let rows = vec![
            vec![
                "braking time, worst over the envelope".to_string(),
                base_bt,
                format!(
                    "{} (at {})",
                    fmt_time(w.braking_time_s),
                    at(w.braking_time_at)
                ),
            ],
            vec![
                "rating pressure (the cycle's highest), worst over the envelope".to_string(),
                base_pk,
                format!(
                    "{} (at {})",
                    fmt_pressure(w.peak_pressure_pa),
                    at(w.peak_pressure_at)
                ),
            ],
            vec![
                "margin to pmax (on the rating pressure), worst over the envelope".to_string(),
                bw.map_or_else(dash, |b| fmt_pressure(pmax_pa - b.peak_pressure_pa)),
                fmt_pressure(pmax_pa - w.peak_pressure_pa),
            ],
        ];
        blocks.push(Block::Text(format!(
            "Over the envelope ({}), each design at its worst point:",
            c.envelope
        )));
        blocks.push(table(&["worst over the envelope", "baseline", label], rows));
    }
}
