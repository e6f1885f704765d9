//! Figures of the operating envelope, drawn as line panels
//! ([`panels_svg`]): [`envelope_svg`] — a design's braking time and peak pressure across the
//! mass range, one curve per direction (and physics, nominal or worst over the uncertainty box),
//! the worst points marked and pmax drawn; [`histogram_svg`] — samples of a Monte Carlo check as
//! step histograms, one panel per quantity, with labelled reference lines (pmax, percentiles).
//!
//! As everywhere in this module, values come in display units (the caller converts).

use super::panels::{panels_svg, Marker, Panel, Series};
use super::PlotError;
use crate::numerics::histogram::Histogram;

/// A marked point of the envelope figure: the worst case, at its mass.
#[derive(Clone, Debug)]
pub struct WorstMark {
    /// The mass of the worst point, kg.
    pub mass_kg: f64,
    /// The worst value, SI.
    pub value: f64,
    /// The point in words (`17 kg extend`).
    pub label: String,
}

/// The envelope figure: its two panels' curves (mass in kg on x), the worst points and pmax.
#[derive(Clone, Debug)]
pub struct EnvelopeFigure {
    /// Braking time (s) against mass.
    pub braking: Vec<Series>,
    /// Peak pressure (MPa) against mass.
    pub peak: Vec<Series>,
    /// Peak pressure (MPa) against mass with realistic physics (the real-oil check; empty
    /// without one): a panel of its own.
    pub realistic_peak: Vec<Series>,
    /// The longest braking time (s).
    pub worst_braking: Option<WorstMark>,
    /// The highest peak (MPa).
    pub worst_peak: Option<WorstMark>,
    /// The pressure limit, MPa.
    pub pmax_mpa: f64,
}

/// Width and height of one panel of the envelope and histogram figures, px.
const PANEL_W: u32 = 1000;
const PANEL_H: u32 = 400;

/// A worst point as a one-point series with a marker.
fn mark(m: &Option<WorstMark>) -> Option<Series> {
    m.as_ref().map(|m| Series {
        label: m.label.clone(),
        x: vec![m.mass_kg],
        y: vec![m.value],
        dashed: false,
        markers: true,
        colour: None,
    })
}

/// The envelope figure: braking time against mass above, peak pressure against mass below
/// (with the pmax line), each with its worst point marked.
pub fn envelope_svg(f: &EnvelopeFigure) -> Result<String, PlotError> {
    let braking = Panel {
        marks: mark(&f.worst_braking).into_iter().collect(),
        ..Panel::new(
            "Braking time across the mass range",
            "moving mass (kg)",
            "braking time (s)",
            f.braking.clone(),
        )
    };
    let peak = Panel {
        hlines: vec![Marker {
            x: f.pmax_mpa,
            label: format!("pmax {} MPa", super::fmt_num(f.pmax_mpa)),
        }],
        marks: mark(&f.worst_peak).into_iter().collect(),
        ..Panel::new(
            "Peak pressure across the mass range",
            "moving mass (kg)",
            "peak pressure (MPa)",
            f.peak.clone(),
        )
    };
    let pmax = || Marker {
        x: f.pmax_mpa,
        label: format!("pmax {} MPa", super::fmt_num(f.pmax_mpa)),
    };
    let mut panels = vec![braking, peak];
    if !f.realistic_peak.is_empty() {
        panels.push(Panel {
            hlines: vec![pmax()],
            ..Panel::new(
                "Peak pressure with realistic physics (the real-oil check)",
                "moving mass (kg)",
                "peak pressure (MPa)",
                f.realistic_peak.clone(),
            )
        });
    }
    panels_svg(&panels, PANEL_W, PANEL_H)
}

/// One panel of [`histogram_svg`].
#[derive(Clone, Debug)]
pub struct HistogramPanel<'a> {
    /// The panel's title.
    pub title: String,
    /// The x axis' label.
    pub x_label: String,
    /// The histogram drawn.
    pub histogram: &'a Histogram,
    /// Display units per SI unit of the histogram's values (1e-6 for Pa → MPa).
    pub scale: f64,
    /// Vertical reference lines, in display units.
    pub markers: Vec<Marker>,
}

/// The outline of a histogram as a step line: up and down at every bin edge.
fn steps(h: &Histogram, scale: f64) -> (Vec<f64>, Vec<f64>) {
    let edges = h.edges();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (i, &c) in h.counts.iter().enumerate() {
        let c = c as f64;
        let prev = if i == 0 { 0.0 } else { h.counts[i - 1] as f64 };
        x.extend([edges[i] * scale, edges[i] * scale]);
        y.extend([prev, c]);
    }
    if let (Some(&last), Some(&c)) = (edges.last(), h.counts.last()) {
        x.extend([last * scale, last * scale]);
        y.extend([c as f64, 0.0]);
    }
    (x, y)
}

/// Step histograms stacked, one panel each, counts per bin on y.
pub fn histogram_svg(panels: &[HistogramPanel]) -> Result<String, PlotError> {
    let panels: Vec<Panel> = panels
        .iter()
        .map(|p| {
            let (x, y) = steps(p.histogram, p.scale);
            let n: usize = p.histogram.counts.iter().sum();
            Panel {
                markers: p.markers.clone(),
                ..Panel::new(
                    p.title.clone(),
                    p.x_label.clone(),
                    "samples per bin",
                    vec![Series {
                        label: format!("{n} samples"),
                        x,
                        y,
                        dashed: false,
                        markers: false,
                        colour: None,
                    }],
                )
            }
        })
        .collect();
    panels_svg(&panels, PANEL_W, PANEL_H)
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{assert_has, s};
    use super::*;

    #[test]
    fn envelope_figure_marks_the_worst_points_and_pmax() {
        let f = EnvelopeFigure {
            braking: vec![s("extend", vec![17.0, 37.0, 57.0], vec![0.03, 0.04, 0.05])],
            peak: vec![s("extend", vec![17.0, 37.0, 57.0], vec![15.0, 18.0, 20.6])],
            realistic_peak: vec![],
            worst_braking: Some(WorstMark {
                mass_kg: 57.0,
                value: 0.05,
                label: "worst braking time".into(),
            }),
            worst_peak: Some(WorstMark {
                mass_kg: 57.0,
                value: 20.6,
                label: "worst peak".into(),
            }),
            pmax_mpa: 20.63,
        };
        let svg = envelope_svg(&f).unwrap();
        assert_has(
            &svg,
            &[
                "Braking time across the mass range",
                "Peak pressure across the mass range",
                "worst braking time",
                "worst peak",
                "pmax 20.63 MPa",
                "moving mass (kg)",
            ],
        );
    }

    #[test]
    fn histogram_outline_steps_through_every_bin() {
        let h = Histogram {
            lo: 1.0,
            hi: 4.0,
            counts: vec![2, 5, 1],
            non_finite: 0,
        };
        let (x, y) = steps(&h, 10.0);
        // Up at 10 to 2, to 5 at 20, to 1 at 30, down to 0 at 40.
        assert_eq!(x, vec![10.0, 10.0, 20.0, 20.0, 30.0, 30.0, 40.0, 40.0]);
        assert_eq!(y, vec![0.0, 2.0, 2.0, 5.0, 5.0, 1.0, 1.0, 0.0]);
        let svg = histogram_svg(&[HistogramPanel {
            title: "Braking time of the samples".into(),
            x_label: "braking time (ms)".into(),
            histogram: &h,
            scale: 10.0,
            markers: vec![Marker {
                x: 25.0,
                label: "median".into(),
            }],
        }])
        .unwrap();
        assert_has(&svg, &["8 samples", "median", "samples per bin"]);
        let empty = Histogram::default();
        let none = HistogramPanel {
            title: "empty".into(),
            x_label: "x".into(),
            histogram: &empty,
            scale: 1.0,
            markers: vec![],
        };
        assert!(histogram_svg(&[none]).is_err());
    }
}
