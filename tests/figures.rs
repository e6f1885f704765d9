//! Figures of `plot-sweep` read at a glance: the panels of one quantity share its scale, and
//! reference lines (a tolerance band, the ends of an envelope) are drawn and labelled apart.
//! The report's and the control report's figures are checked where those tests write them
//! (`report.rs`, `control.rs`), with the same helper (`common::svg`).

use crate::common::advisor;
use crate::common::svg::{assert_readable, parse};

fn plot(csv: &str, args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    std::fs::write(&data, csv).unwrap();
    let out = dir.path().join("p.svg");
    advisor()
        .arg("plot-sweep")
        .arg("--data")
        .arg(&data)
        .args(args)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    std::fs::read_to_string(out).unwrap()
}

/// The y tick labels of each panel (those left of the plot, from the top).
fn tick_columns(svg: &str) -> Vec<Vec<String>> {
    let s = parse(svg);
    let mut panels: Vec<Vec<String>> = Vec::new();
    let mut last_y = f64::NEG_INFINITY;
    let mut ticks: Vec<_> = s
        .texts
        .iter()
        .filter(|t| !t.rotated && t.b[2] < 90.0 && t.text.parse::<f64>().is_ok())
        .collect();
    ticks.sort_by(|a, b| a.b[1].total_cmp(&b.b[1]));
    for t in ticks {
        // a gap of more than a panel's tick spacing starts the next panel
        if t.b[1] - last_y > 100.0 {
            panels.push(Vec::new());
        }
        last_y = t.b[1];
        panels.last_mut().unwrap().push(t.text.clone());
    }
    panels
}

#[test]
fn panels_of_one_quantity_share_the_y_scale() {
    // Two physics, two masses, the realistic peaks higher: without a shared scale the panels
    // get different ticks.
    let mut csv = String::from("physics,mass_kg,steady_speed_m_s,peak_pressure_pa\n");
    for (ph, k) in [("paper", 1.0), ("realistic", 1.6)] {
        for m in [17, 57] {
            for v in [0.3, 0.6, 0.9, 1.2] {
                let p = k * f64::from(m) * v * 0.3e6;
                csv.push_str(&format!("{ph},{m},{v},{p}\n"));
            }
        }
    }
    let svg = plot(
        &csv,
        &[
            "--x",
            "steady_speed_m_s",
            "--y",
            "peak_pressure_pa",
            "--group",
            "physics,mass_kg",
        ],
    );
    assert_readable("physics grid", &svg);
    let cols = tick_columns(&svg);
    assert_eq!(cols.len(), 2, "{cols:?}");
    assert_eq!(cols[0], cols[1], "the two panels' y ticks differ");
}

#[test]
fn reference_lines_mark_a_band_and_the_envelope_ends() {
    let mut csv = String::from("mass_kg,error_m,cycle_time_s\n");
    for i in 0..13 {
        let m = 10.0 + 5.0 * f64::from(i);
        csv.push_str(&format!(
            "{m},{},{}\n",
            4e-4 * (f64::from(i) * 1.7).sin(),
            0.6 + m / 300.0
        ));
    }
    let svg = plot(
        &csv,
        &[
            "--x",
            "mass_kg",
            "--y",
            "error_m,cycle_time_s",
            "--vline",
            "17kg,57kg",
            "--hline",
            "error_m=0.5mm,-0.5mm",
        ],
    );
    let s = assert_readable("loads", &svg);
    for label in ["17 kg", "57 kg", "0.5 mm", "-0.5 mm"] {
        assert!(
            s.text(label).is_some(),
            "{label} missing: {:?}",
            s.texts.iter().map(|t| &t.text).collect::<Vec<_>>()
        );
    }
    // the band only on the error panel: the ±0.5 mm labels once each
    assert_eq!(s.texts.iter().filter(|t| t.text == "0.5 mm").count(), 1);
    // the ends of the envelope on both panels
    assert_eq!(s.texts.iter().filter(|t| t.text == "17 kg").count(), 2);
    // refused: a column that is not plotted
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    std::fs::write(&data, &csv).unwrap();
    advisor()
        .args([
            "plot-sweep",
            "--x",
            "mass_kg",
            "--y",
            "cycle_time_s",
            "--hline",
            "error_m=1mm",
        ])
        .arg("--data")
        .arg(&data)
        .arg("--out")
        .arg(dir.path().join("x.svg"))
        .assert()
        .code(2);
}

#[test]
fn a_triggered_switch_off_is_marked_where_it_fired_not_at_the_pulse_edge() {
    use advisor::report::time_history_markers;
    use advisor::simulate::{simulate, Options};
    use advisor::Problem;
    let mut p = Problem::default();
    p.params.switch_off_position = Some(0.5);
    let sim = simulate(&p, &Options::default()).unwrap();
    let t = sim.metrics.switch_off_time_s;
    // the paper's rod reaches 500 mm at 139 ms, well before its 210 ms pulse edge
    assert!((t - p.params.pulse_off).abs() > 0.05, "{t}");
    let m = time_history_markers(&p, &sim);
    assert_eq!(m[0].x, t);
    assert!((m[1].x - (t + sim.metrics.braking_time_s)).abs() < 1e-12);
    // a pulse run: the pulse's own edge
    let p = Problem::default();
    let sim = simulate(&p, &Options::default()).unwrap();
    assert_eq!(time_history_markers(&p, &sim)[0].x, p.params.pulse_off);
}
