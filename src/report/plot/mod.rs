//! SVG plots for the advisor report.
//!
//! This module draws these kinds of figures and returns each as an SVG
//! document in a `String` (it never touches the file system):
//!
//! * [`panels_svg`]: one or more line-plot panels stacked vertically (e.g.
//!   pressure, velocity and position against time). Each panel has a left
//!   y axis, an optional secondary right y axis, vertical marker lines
//!   (events such as "valve closes") and horizontal reference lines (limits
//!   such as "pmax").
//! * [`heatmap_svg`]: a parameter map, one coloured cell per (x, y) pair, the
//!   value printed in each cell, a colour bar, and optionally the iso-line of
//!   one value (e.g. the pressure limit).
//! * [`bar_chart_svg`]: a horizontal tornado chart of sensitivities.
//! * [`envelope_svg`] and [`histogram_svg`]: line panels of a design across the mass range of
//!   its operating envelope, and step histograms of Monte Carlo samples.
//!
//! Conventions:
//! * Values are plotted as given: the caller converts to display units and
//!   puts the unit in the axis label, e.g. `"pressure (MPa)"`.
//! * Non-finite values (NaN, ±inf) are never plotted: a line series is broken
//!   into separate pieces at such points; on a log x axis, x ≤ 0 is treated the
//!   same way. Empty series (or series with no finite point) are skipped and
//!   get no legend entry. A panel with nothing to draw is
//!   [`PlotError::Empty`]; x/y (or z) arrays of different lengths are
//!   [`PlotError::Invalid`].
//! * Axis ranges come from the data (plus marker / reference-line positions)
//!   with a small margin; constant data gets a non-zero range.
//! * Colours come from a fixed palette of 8; within a panel every series
//!   (left and right axis together) gets the next colour (series 9-16 reuse
//!   the colours with the opposite solid/dashed style). Right-axis series are
//!   marked "(right axis)" in the legend.
//! * Legend: inside the plot, in the corner where it hides no data; when every
//!   corner would hide data it is drawn in rows above the plot instead.
//! * Markers (vertical) and hlines (horizontal) are dashed grey; marker labels
//!   sit at the top of the plot (staggered when they would overlap), hline
//!   labels at the right end above the line.
//! * Text is emitted as SVG `<text>` elements (sans-serif); plotters is used
//!   without its `ttf` feature, so text widths are only estimated for layout.
//! * No function panics on any input; as a last resort, a panic inside
//!   plotters is caught and reported as [`PlotError::Draw`].
//!
//! Files by concept: `canvas` (style, text, ranges and ticks shared by all figures),
//! `panels` (line panels and their axes), `legend` (where a panel's legend goes and how it
//! is drawn), `heatmap` (cells, axes and colour bar), `contour` (the iso-line on a heat
//! map), `tornado` (the sensitivity bar chart), `control` (the control-program report's figures),
//! `envelope` (the operating envelope across the mass range and the Monte Carlo histograms, as
//! line panels).

mod canvas;
mod contour;
pub mod control;
mod envelope;
mod heatmap;
mod legend;
mod panels;
mod tornado;

#[cfg(test)]
mod fixtures;

pub use canvas::fmt_num;
pub use envelope::{envelope_svg, histogram_svg, EnvelopeFigure, HistogramPanel, WorstMark};
pub use heatmap::{heatmap_svg, CellGrid};
pub use panels::{panels_svg, Marker, Panel, Series};
pub use tornado::{bar_chart_svg, bar_chart_svg_sized};

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (or plotters panicked).
    #[error("plot: {0}")]
    Draw(String),
    /// Nothing to draw: the argument names what was empty.
    #[error("plot: no data for {0}")]
    Empty(String),
    /// Inconsistent input, e.g. x and y of different lengths, or a size too small to draw.
    #[error("plot: invalid input: {0}")]
    Invalid(String),
}

#[cfg(test)]
#[allow(clippy::manual_is_multiple_of)]
mod tests {
    use super::fixtures::{grid, panel};
    use super::*;

    #[test]
    fn fuzz_never_panics_and_draws_whole_svg_or_says_why_not() {
        // Each drawing is one whole SVG document with finite numbers in it, or an error that
        // says what is missing; some of the drawings must succeed.
        let mut drawn = 0usize;
        let mut check = |what: &str, r: Result<String, PlotError>| match r {
            Ok(svg) => {
                let t = svg.trim_end();
                assert!(
                    t.starts_with("<svg") && t.ends_with("</svg>"),
                    "{what}: not one SVG document: {}",
                    &t[..t.len().min(80)]
                );
                assert_eq!(
                    t.matches("<svg").count(),
                    t.matches("</svg>").count(),
                    "{what}"
                );
                for bad in ["NaN", "inf\"", "=\"inf", "-inf"] {
                    assert!(!t.contains(bad), "{what}: '{bad}' in the SVG");
                }
                drawn += 1;
            }
            Err(e) => assert!(!e.to_string().trim().is_empty(), "{what}: an empty error"),
        };
        let mut st = 0x2545F4914F6CDD1Du64;
        let mut rnd = move || {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            st
        };
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            1e-300,
            1e300,
            -1e300,
            f64::MIN_POSITIVE,
            1.0,
        ];
        let mut val = |r: u64| {
            if r % 4 == 0 {
                specials[(r / 4 % 10) as usize]
            } else {
                (r % 2000) as f64 / 100.0 - 10.0
            }
        };
        for _ in 0..150 {
            let n = (rnd() % 6) as usize;
            let mk = |rnd: &mut dyn FnMut() -> u64, val: &mut dyn FnMut(u64) -> f64| -> Series {
                let nx = (rnd() % 5) as usize;
                let ny = if rnd() % 5 == 0 { nx + 1 } else { nx };
                Series {
                    label: "s".into(),
                    x: (0..nx).map(|_| val(rnd())).collect(),
                    y: (0..ny).map(|_| val(rnd())).collect(),
                    dashed: rnd() % 2 == 0,
                    markers: rnd() % 2 == 0,
                    colour: None,
                }
            };
            let series: Vec<Series> = (0..n).map(|_| mk(&mut rnd, &mut val)).collect();
            let right: Vec<Series> = (0..(rnd() % 3)).map(|_| mk(&mut rnd, &mut val)).collect();
            let mut p = panel("fuzz", series);
            p.right = if right.is_empty() {
                None
            } else {
                Some(("r".into(), right))
            };
            p.log_x = rnd() % 2 == 0;
            p.markers = (0..(rnd() % 3))
                .map(|_| Marker {
                    x: val(rnd()),
                    label: "m".into(),
                })
                .collect();
            p.hlines = (0..(rnd() % 3))
                .map(|_| Marker {
                    x: val(rnd()),
                    label: "h".into(),
                })
                .collect();
            check(
                "panels",
                panels_svg(&[p], 250 + (rnd() % 900) as u32, 150 + (rnd() % 400) as u32),
            );
            let nx = (rnd() % 4) as usize + 1;
            let ny = (rnd() % 4) as usize + 1;
            let g = CellGrid {
                x: (0..nx).map(|_| val(rnd())).collect(),
                y: (0..ny).map(|_| val(rnd())).collect(),
                z: (0..ny)
                    .map(|_| (0..nx).map(|_| val(rnd())).collect())
                    .collect(),
                contour: Some((val(rnd()), "c".into())),
                continuous: rnd() % 2 == 0,
                scale: None,
                ..grid()
            };
            check(
                "heat map",
                heatmap_svg(&g, 250 + (rnd() % 900) as u32, 200 + (rnd() % 400) as u32),
            );
            let k = (rnd() % 4) as usize;
            let labels: Vec<String> = (0..k).map(|i| "p".repeat(i * 30)).collect();
            let lo: Vec<f64> = (0..k).map(|_| val(rnd())).collect();
            let hi: Vec<f64> = (0..k).map(|_| val(rnd())).collect();
            check("bar chart", bar_chart_svg("t", &labels, &lo, &hi, "x"));
        }
        assert!(drawn > 150, "only {drawn} of 450 drawings succeeded");
    }
}
