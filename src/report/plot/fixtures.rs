//! Test data shared by the plot tests: series, panels like a braking run's, a heat-map grid.

use super::{CellGrid, Marker, Panel, Series};

/// Every needle occurs in the SVG text.
pub(super) fn assert_has(svg: &str, needles: &[&str]) {
    for needle in needles {
        assert!(svg.contains(needle), "missing {needle}");
    }
}

pub(super) fn s(label: &str, x: Vec<f64>, y: Vec<f64>) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        dashed: false,
        markers: false,
        colour: None,
    }
}

pub(super) fn panel(title: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: "pressure (MPa)".into(),
        series,
        right: None,
        markers: vec![],
        hlines: vec![],
        log_x: false,
        marks: vec![],
        y_range: None,
    }
}

pub(super) fn braking_panels() -> Vec<Panel> {
    let t: Vec<f64> = (0..=400).map(|i| i as f64 * 0.001).collect();
    let p: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.1 {
                2.0
            } else {
                2.0 + 16.0 * (1.0 - (-(t - 0.1) * 30.0).exp()) * (-(t - 0.1) * 4.0).exp()
                    + 3.0 * ((t - 0.1) * 60.0).sin() * (-(t - 0.1) * 15.0).exp()
            }
        })
        .collect();
    let p_rod: Vec<f64> = p.iter().map(|v| v * 0.4 + 0.5).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.1 {
                0.5
            } else {
                0.5 * (-(t - 0.1) * 12.0).exp()
            }
        })
        .collect();
    let x: Vec<f64> = v
        .iter()
        .scan(0.0, |acc, v| {
            *acc += v * 0.001 * 1000.0;
            Some(*acc)
        })
        .collect();
    let mut p1 = panel(
        "Cylinder pressures",
        vec![
            s("cap side", t.clone(), p),
            Series {
                dashed: true,
                ..s("rod side", t.clone(), p_rod)
            },
        ],
    );
    p1.markers = vec![
        Marker {
            x: 0.1,
            label: "valve closes".into(),
        },
        Marker {
            x: 0.115,
            label: "peak".into(),
        },
    ];
    p1.hlines = vec![Marker {
        x: 20.63,
        label: "pmax 20.63 MPa".into(),
    }];
    let mut p2 = panel("Piston motion", vec![s("velocity", t.clone(), v)]);
    p2.y_label = "velocity (m/s)".into();
    p2.right = Some((
        "position (mm)".into(),
        vec![Series {
            markers: false,
            colour: None,
            dashed: true,
            ..s("position", t.clone(), x)
        }],
    ));
    p2.markers = vec![Marker {
        x: 0.1,
        label: "valve closes".into(),
    }];
    vec![p1, p2]
}

pub(super) fn grid() -> CellGrid {
    let x = vec![2.0, 3.0, 4.0, 6.0, 8.0];
    let y = vec![0.2, 0.3, 0.5, 0.8];
    let z = y
        .iter()
        .map(|&v| {
            x.iter()
                .map(|&d| {
                    if d == 2.0 && v == 0.8 {
                        f64::NAN
                    } else {
                        8.0e6 + 3.0e7 * v / d * 2.0
                    }
                })
                .collect()
        })
        .collect();
    CellGrid {
        title: "Peak pressure vs orifice and speed".into(),
        x_label: "orifice diameter (mm)".into(),
        y_label: "piston speed (m/s)".into(),
        value_label: "peak pressure (MPa)".into(),
        x,
        y,
        z,
        value_format: |v| format!("{:.1}", v / 1e6),
        contour: Some((20.63e6, "pmax".into())),
        continuous: false,
        scale: None,
    }
}

pub(super) fn count_text(svg: &str) -> usize {
    svg.matches("<text").count()
}
