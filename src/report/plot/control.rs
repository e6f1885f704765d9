//! The figures of the control-program report, drawn as line panels
//! ([`panels_svg`]) from studies computed below the report layer
//! ([`crate::control::program`]): the landing of the lightest and heaviest load, the rule with
//! the envelope points on it, the positioning error across the loads and the cycle time
//! against the tolerance. Values in display units: mm, m/s, kg, s. Each figure's first panel
//! title names the target(s) it shows (`about`, worded by the report).

use super::{panels_svg, Marker, Panel, PlotError, Series};
use crate::control::program::{LandingTrace, LoadScan, OffsetScan, ToleranceScan};
use crate::control::MovePoint;
use crate::problem::Direction;
use crate::simulate::SwitchOffRule;
use crate::units::{format_quantity, Dim};

/// Width of the figures, px.
const WIDTH: u32 = 900;
/// Height of one panel, px.
const PANEL_HEIGHT: u32 = 320;
/// mm per m.
const MM: f64 = 1e3;
/// The settling panel shows the landing from where the rod comes this close to the target, mm.
const SETTLING_WINDOW_MM: f64 = 2.0;

fn line(label: String, x: Vec<f64>, y: Vec<f64>) -> Series {
    Series {
        label,
        x,
        y,
        dashed: false,
        markers: false,
        colour: None,
    }
}

/// Points drawn unconnected: a NaN between every two breaks the line into single points, which
/// the panels draw as dots.
fn dots(label: String, pts: &[(f64, f64)]) -> Series {
    let mut x = Vec::with_capacity(2 * pts.len());
    let mut y = Vec::with_capacity(2 * pts.len());
    for &(a, b) in pts {
        x.extend([a, f64::NAN]);
        y.extend([b, f64::NAN]);
    }
    line(label, x, y)
}

/// The target and the tolerance band as horizontal lines, mm.
fn band(target_mm: f64, tolerance_mm: f64) -> Vec<Marker> {
    vec![
        Marker {
            x: target_mm + tolerance_mm,
            label: format!("+{tolerance_mm} mm"),
        },
        Marker {
            x: target_mm - tolerance_mm,
            label: format!("-{tolerance_mm} mm"),
        },
    ]
}

fn load_label(l: &LandingTrace) -> String {
    format!("{} kg, {}", l.point.mass_kg, l.point.direction.name())
}

/// (a) position and (b) the settling within `SETTLING_WINDOW_MM` of the target against time,
/// (c) speed, one line per load; the falling edges marked, the tolerance band around the
/// target (`target_of` a point: where its move ends).
pub(crate) fn landing_svg(
    landings: &[LandingTrace],
    target_of: impl Fn(&MovePoint) -> f64,
    tolerance_m: f64,
    about: &str,
) -> Result<String, PlotError> {
    let position = landings
        .iter()
        .map(|l| {
            let target = target_of(&l.point);
            // Distance to the target, so that both directions share one axis.
            let to_go = l.position_m.iter().map(|x| (x - target) * MM).collect();
            line(load_label(l), l.time_s.clone(), to_go)
        })
        .collect();
    // From the first sample within the window on: the settling, at a scale that shows the band.
    let settling = landings
        .iter()
        .map(|l| {
            let target = target_of(&l.point);
            let first = l
                .position_m
                .iter()
                .position(|x| ((x - target) * MM).abs() <= SETTLING_WINDOW_MM)
                .unwrap_or(l.position_m.len());
            let to_go = l.position_m[first..]
                .iter()
                .map(|x| (x - target) * MM)
                .collect();
            line(load_label(l), l.time_s[first..].to_vec(), to_go)
        })
        .collect();
    let speed = landings
        .iter()
        .map(|l| line(load_label(l), l.time_s.clone(), l.speed_m_s.clone()))
        .collect();
    let markers: Vec<Marker> = landings
        .iter()
        .map(|l| Marker {
            x: l.switch_off_time_s,
            label: format!("off, {} kg", l.point.mass_kg),
        })
        .collect();
    let a = Panel {
        markers: markers.clone(),
        hlines: band(0.0, tolerance_m * MM),
        ..Panel::new(
            format!("(a) position near the target, {about}"),
            "time (s)",
            "position - target (mm)",
            position,
        )
    };
    let b = Panel {
        hlines: band(0.0, tolerance_m * MM),
        ..Panel::new(
            format!("(b) settling, within {SETTLING_WINDOW_MM} mm of the target"),
            "time (s)",
            "position - target (mm)",
            settling,
        )
    };
    let c = Panel {
        markers,
        ..Panel::new("(c) speed", "time (s)", "speed |v| (m/s)", speed)
    };
    panels_svg(&[a, b, c], WIDTH, PANEL_HEIGHT)
}

/// The rule of each direction (lead against speed, the table's points joined as the controller
/// interpolates them) with the envelope points (speed at the falling edge, lead that lands
/// them) as dots.
pub(crate) fn rule_svg(
    rules: &[(Direction, SwitchOffRule)],
    points: &[(Direction, f64, f64)],
    about: &str,
) -> Result<String, PlotError> {
    let mut series = Vec::new();
    for (d, rule) in rules {
        let mut s = line(
            format!("rule, {}", d.name()),
            rule.speeds_m_s.clone(),
            rule.leads_m.iter().map(|l| l * MM).collect(),
        );
        s.markers = true;
        series.push(s);
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.0 == *d)
            .map(|p| (p.1, p.2 * MM))
            .collect();
        series.push(dots(format!("envelope points, {}", d.name()), &pts));
    }
    let panel = Panel::new(
        format!("switch-off lead against the speed measured at switch-off, {about}"),
        "speed at switch-off (m/s)",
        "lead (mm)",
        series,
    );
    panels_svg(&[panel], WIDTH, PANEL_HEIGHT)
}

/// Final position − target across the loads, the envelope's ends marked, the tolerance band:
/// one panel with a line per direction for one target, else a panel per direction with a line
/// per target.
pub(crate) fn error_across_loads_svg(
    scans: &[LoadScan],
    envelope_kg: (f64, f64),
    tolerance_m: f64,
    about: &str,
) -> Result<String, PlotError> {
    let ranged = scans.iter().any(|s| s.target_m != scans[0].target_m);
    let series = |of: &[&LoadScan]| {
        of.iter()
            .map(|s| {
                let label = if ranged {
                    format_quantity(s.target_m, Dim::Length)
                } else {
                    s.direction.name().to_string()
                };
                let mut l = line(
                    label,
                    s.mass_kg.clone(),
                    s.error_m.iter().map(|e| e * MM).collect(),
                );
                l.markers = true;
                l
            })
            .collect()
    };
    let mut directions: Vec<Direction> = scans.iter().map(|s| s.direction).collect();
    directions.dedup();
    let panels: Vec<Panel> = if ranged {
        directions
            .iter()
            .map(|&d| {
                let of: Vec<&LoadScan> = scans.iter().filter(|s| s.direction == d).collect();
                let title = format!("{}, {about} (one line per target)", d.name());
                error_panel(title, series(&of), envelope_kg, tolerance_m)
            })
            .collect()
    } else {
        let of: Vec<&LoadScan> = scans.iter().collect();
        vec![error_panel(
            about.into(),
            series(&of),
            envelope_kg,
            tolerance_m,
        )]
    };
    panels_svg(&panels, WIDTH, PANEL_HEIGHT)
}

/// One panel of the error across the loads, `about` its title's end.
fn error_panel(
    about: String,
    series: Vec<Series>,
    envelope_kg: (f64, f64),
    tolerance_m: f64,
) -> Panel {
    Panel {
        markers: vec![
            Marker {
                x: envelope_kg.0,
                label: "lightest load".into(),
            },
            Marker {
                x: envelope_kg.1,
                label: "heaviest load".into(),
            },
        ],
        hlines: band(0.0, tolerance_m * MM),
        ..Panel::new(
            format!("positioning error under the rule across the loads, {about}"),
            "mass (kg)",
            "final position - target (mm)",
            series,
        )
    }
}

/// The worst cycle time against the tolerance, searched and best known, the one asked marked.
pub(crate) fn cycle_time_svg(
    scan: &ToleranceScan,
    asked_m: f64,
    about: &str,
) -> Result<String, PlotError> {
    let tol: Vec<f64> = scan.tolerance_m.iter().map(|t| t * MM).collect();
    let mut searched = line(
        "the search at this tolerance".into(),
        tol.clone(),
        scan.searched_s.clone(),
    );
    searched.markers = true;
    let mut best = line(
        "best known (this or a tighter tolerance)".into(),
        tol,
        scan.best_known_s.clone(),
    );
    best.dashed = true;
    let panel = Panel {
        markers: vec![Marker {
            x: asked_m * MM,
            label: "tolerance asked".into(),
        }],
        ..Panel::new(
            format!(
                "worst cycle time over the envelope ({about}) against the positioning tolerance"
            ),
            "tolerance (mm)",
            "worst cycle time (s)",
            vec![searched, best],
        )
    };
    panels_svg(&[panel], WIDTH, PANEL_HEIGHT)
}

/// The final position − target of each load and physics against the scan offset, the
/// tolerance band.
pub(crate) fn offsets_svg(
    scans: &[OffsetScan],
    tolerance_m: f64,
    about: &str,
) -> Result<String, PlotError> {
    let series = scans
        .iter()
        .map(|s| {
            let mut l = line(
                format!(
                    "{} kg, {}, {} physics",
                    s.point.mass_kg,
                    s.point.direction.name(),
                    s.physics.name()
                ),
                s.offset_s.iter().map(|t| t * MM).collect(),
                s.error_m.iter().map(|e| e * MM).collect(),
            );
            l.dashed = s.physics == crate::problem::Physics::Realistic;
            l
        })
        .collect();
    let panel = Panel {
        hlines: band(0.0, tolerance_m * MM),
        ..Panel::new(
            format!("landing against the offset of the PLC's scan, {about}"),
            "first scan after the rising edge (ms)",
            "final position - target (mm)",
            series,
        )
    };
    panels_svg(&[panel], WIDTH, PANEL_HEIGHT)
}
