//! `advisor sweep` and the study runner: agreement with `simulate`, row order under any thread
//! count, failure rows, and the paper's qualitative findings (Figs. 5–8) on our model.

use crate::common;
use common::*;

use advisor::problem::Problem;
use advisor::study::{self, Grid, Row};
use assert_cmd::Command;
use predicates::prelude::*;
use std::path::Path;

fn stdout_of(cmd: &mut Command) -> String {
    let out = cmd.output().expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

fn json_lines(text: &str) -> Vec<serde_json::Value> {
    text.lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect()
}

/// Run a problem file's `[sweep]` table through the library.
fn study_of(file: &str) -> Vec<Row> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(file);
    let src = std::fs::read_to_string(&path).expect("problem file");
    let base = Problem::from_toml(&src, file).expect("valid problem");
    let grid = Grid::parse(
        &base.sweep,
        &advisor::study::Origin::Table {
            file: "figs9-11.toml",
            table: "sweep",
        },
    )
    .expect("valid [sweep]");
    let mut rows: Vec<Row> = Vec::new();
    let summary = study::run(&base, &grid, &mut (), &mut rows).expect("collects");
    assert_eq!(summary.points, grid.len());
    assert_eq!(summary.failed, 0, "{file}: failed points");
    rows
}

fn num(v: &study::InputValue) -> f64 {
    match v {
        study::InputValue::Number(x) => *x,
        other => panic!("numeric axis expected, got {other:?}"),
    }
}

#[test]
fn a_sweep_row_equals_simulate() {
    let rows = json_lines(&stdout_of(advisor().args([
        "sweep",
        "--mass",
        "27,47kg",
        "--opening",
        "0.42mm",
        "--response-time",
        "0,10ms",
        "--format",
        "json",
    ])));
    assert_eq!(rows.len(), 4);
    let row = &rows[2]; // 47 kg, 0.42 mm, 0 ms
    assert_eq!(row["mass_kg"], 47.0);
    assert_eq!(row["response_time_s"], 0.0);
    let sim: serde_json::Value = serde_json::from_str(&stdout_of(advisor().args([
        "simulate",
        "--mass",
        "47kg",
        "--opening",
        "0.42mm",
        "--response-time",
        "0ms",
        "--format",
        "json",
    ])))
    .unwrap();
    for k in SPEC_METRIC_KEYS {
        assert_eq!(row[k], sim["metrics"][k], "{k}");
    }
    // `simulate` adds one warning a sweep does not compute (the realistic-physics re-run when the
    // ideal liquid goes below the vapour pressure); the run's own warnings are the same.
    let own: Vec<_> = sim["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| !w.as_str().unwrap().starts_with("with realistic physics"))
        .cloned()
        .collect();
    assert_eq!(row["warnings"], serde_json::Value::Array(own));
    assert!(row["error"].is_null());
}

#[test]
fn row_order_does_not_depend_on_the_thread_count() {
    // 5 × 9 = 45 points: more than one chunk with 1 thread (16) and with 2 threads (32).
    let args = [
        "sweep",
        "--mass",
        "17kg..57kg:5",
        "--response-time",
        "0ms..40ms:9",
        "--opening",
        "0.12mm",
    ];
    let one = stdout_of(advisor().args(args).env("RAYON_NUM_THREADS", "1"));
    let two = stdout_of(advisor().args(args).env("RAYON_NUM_THREADS", "2"));
    assert_eq!(one, two);
    let lines: Vec<&str> = one.lines().collect();
    assert_eq!(lines.len(), 46);
    assert!(lines[0].starts_with("mass_kg,opening_m,response_time_s,steady_speed_m_s,braking_time_s,peak_pressure_pa,min_pressure_pa,stopping_distance_m,speed_fluctuations,peak_chamber,time_over_limit_s,braking_time_alternative_s,switch_off_time_s,final_position_m,cycle_time_s,settling_time_s,rating_pressure_pa,required_flow_m3_s,warnings,error"), "{}", lines[0]);
    // Last axis fastest.
    assert!(lines[1].starts_with("17,0.00012,0,"), "{}", lines[1]);
    assert!(lines[2].starts_with("17,0.00012,0.005,"), "{}", lines[2]);
    assert!(lines[10].starts_with("27,0.00012,0,"), "{}", lines[10]);
}

#[test]
fn a_failed_point_is_a_row_and_the_sweep_goes_on() {
    // 1.228 m/s for 0.49 s from mid-stroke runs into the extended end; 0.311 m/s does not.
    let out = advisor()
        .args([
            "sweep",
            "--opening",
            "0.12,0.52,0.22mm",
            "--pulse",
            "10ms,500ms",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 of 3 points failed"));
    let rows = json_lines(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(rows.len(), 3);
    assert!(rows[0]["error"].is_null() && rows[0]["braking_time_s"].is_number());
    let e = rows[1]["error"].as_str().expect("error text");
    assert!(e.contains("end of the stroke"), "{e}");
    assert!(rows[1]["braking_time_s"].is_null());
    assert!(rows[2]["error"].is_null() && rows[2]["braking_time_s"].is_number());
    // Same in CSV: metric cells empty, error last.
    let csv =
        stdout_of(advisor().args(["sweep", "--opening", "0.12,0.52mm", "--pulse", "10ms,500ms"]));
    let failed = csv.lines().nth(2).unwrap();
    assert!(
        failed.starts_with("0.00052,,,,,,,,,,,,,,,,,\"the rod reached"),
        "{failed}"
    );
}

#[test]
fn the_problem_files_sweep_table_runs_without_flags() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/figs9-11.toml");
    let text = stdout_of(advisor().args(["sweep", "--problem"]).arg(&path));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4);
    assert!(lines[0].starts_with("response_time_s,steady_speed_m_s"));
    assert!(lines[3].starts_with("0.05,"));
    // List flags replace the table.
    let text = stdout_of(
        advisor()
            .args(["sweep", "--problem"])
            .arg(&path)
            .args(["--set", "mass=17,27kg"]),
    );
    assert!(text.starts_with("mass_kg,steady_speed_m_s"));
    assert_eq!(text.lines().count(), 3);
}

#[test]
fn out_file_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rows.csv");
    advisor()
        .args(["sweep", "--mass", "17,57kg", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout("");
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 3);
    advisor()
        .args(["sweep", "--set", "pump_presure=5,6MPa"])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("pump_presure").and(predicate::str::contains("pump_pressure")),
        );
    advisor()
        .args(["sweep", "--opening", "0.1,0.2furlong"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--opening").and(predicate::str::contains("furlong")));
    advisor()
        .args(["sweep", "--mass", "17,-5kg"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("mass").and(predicate::str::contains("out of range")));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[sweep]\nmas = \"17,27kg\"\n").unwrap();
    advisor()
        .args(["sweep", "--problem"])
        .arg(&bad)
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("bad.toml line 2: [sweep] unknown parameter 'mas'")
                .and(predicate::str::contains("did you mean 'mass'")),
        );
    advisor()
        .args(["sweep", "--set", "mass"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("NAME=VALUE"));
}

/// Braking time of `rows` grouped by the first axis, in the order of the second.
fn curves(rows: &[Row], metric: fn(&study::PointResult) -> f64) -> Vec<(f64, Vec<(f64, f64)>)> {
    let mut out: Vec<(f64, Vec<(f64, f64)>)> = Vec::new();
    for r in rows {
        let (g, x) = (num(&r.inputs[0]), num(&r.inputs[1]));
        let y = metric(r.result.as_ref().expect("point ran"));
        match out.last_mut() {
            Some((last, pts)) if *last == g => pts.push((x, y)),
            _ => out.push((g, vec![(x, y)])),
        }
    }
    out
}

#[test]
fn fig8a_braking_time_has_an_interior_minimum_in_response_time() {
    // Paper Fig. 8a: 0.12 mm (0.311 m/s), pulse 0 → 0.25 s, t_sp 0…50 ms, every mass.
    let rows = study_of("fig8a.toml");
    let curves = curves(&rows, |r| r.metrics.braking_time_s);
    assert_eq!(curves.len(), 5);
    for (mass, pts) in &curves {
        assert!((pts[0].0 - 0.0).abs() < 1e-12 && (pts.last().unwrap().0 - 0.05).abs() < 1e-12);
        let best = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let (first, last) = (pts[0].1, pts.last().unwrap().1);
        assert!(
            best < first && best < last,
            "{mass} kg: min {best} not below the ends {first}, {last}"
        );
        // A clear minimum, not a flat curve: at least 25 % below both ends.
        assert!(best < 0.75 * first.min(last), "{mass} kg: {pts:?}");
    }
}

#[test]
fn figs5_to_7_trends_grow_with_mass_and_opening() {
    // 5 masses (slow axis) × 5 openings (fast axis) at t_sp = 0.
    let rows = study_of("figs5-7.toml");
    assert_eq!(rows.len(), 25);
    type Metric = fn(&study::PointResult) -> f64;
    let metrics: [(&str, Metric); 2] = [
        ("braking time", |r| r.metrics.braking_time_s),
        ("peak pressure", |r| r.metrics.peak_pressure_pa),
    ];
    for (name, f) in metrics {
        let value =
            |i_mass: usize, i_open: usize| f(rows[i_mass * 5 + i_open].result.as_ref().unwrap());
        for i in 0..5 {
            for j in 0..4 {
                // with opening (steady speed) at fixed mass
                assert!(
                    value(i, j + 1) > value(i, j),
                    "{name} does not grow with opening at mass index {i}"
                );
                // with mass at fixed opening
                assert!(
                    value(j + 1, i) > value(j, i),
                    "{name} does not grow with mass at opening index {i}"
                );
            }
        }
    }
    // Steady speed: a function of the opening alone (SPEC §2: 0.311 … 1.228 m/s, 0.3 %).
    let paper = [0.311, 0.557, 0.792, 1.015, 1.228];
    for (k, r) in rows.iter().enumerate() {
        let v = r.result.as_ref().unwrap().metrics.steady_speed_m_s;
        let want = paper[k % 5];
        assert!((v - want).abs() < 0.003 * want, "row {k}: {v} vs {want}");
    }
}

#[test]
fn library_rows_match_thread_pools() {
    let base = Problem::default();
    let grid = Grid::parse(
        &[
            ("mass".into(), "17,57kg".into()),
            ("response_time".into(), "0,20ms".into()),
        ],
        &advisor::study::Origin::Given,
    )
    .unwrap();
    let collect = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut rows: Vec<Row> = Vec::new();
            study::run(&base, &grid, &mut (), &mut rows).unwrap();
            rows
        })
    };
    assert_eq!(collect(1), collect(3));
}

#[test]
fn plot_sweep_draws_lines_and_heat_maps() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("grid.csv");
    advisor()
        .args([
            "sweep",
            "--mass",
            "17,57kg",
            "--opening",
            "0.12,0.32mm",
            "--out",
        ])
        .arg(&data)
        .assert()
        .success();
    let lines = dir.path().join("lines.svg");
    let flags = [
        "--x",
        "steady_speed_m_s",
        "--y",
        "braking_time_s,peak_pressure_pa",
        "--group",
        "mass_kg",
    ];
    plot_sweep(&data, &flags, &lines).success();
    let svg = std::fs::read_to_string(&lines).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("m = 57 kg"));
    let heat = dir.path().join("heat.svg");
    let flags = [
        "--x",
        "steady_speed_m_s",
        "--y",
        "mass_kg",
        "--heatmap",
        "peak_pressure_pa",
        "--contour",
        "10MPa",
    ];
    plot_sweep(&data, &flags, &heat).success();
    assert!(std::fs::read_to_string(&heat)
        .unwrap()
        .contains("p_max = 10.00"));
    let flags = ["--x", "speed", "--y", "braking_time_s"];
    plot_sweep(&data, &flags, &dir.path().join("x.svg"))
        .code(2)
        .stderr(predicate::str::contains("no column 'speed'"));
}

#[test]
fn plot_sweep_refuses_bad_cells_and_an_ungrouped_2d_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.svg");
    let data = dir.path().join("d.csv");
    let flags = [
        "--x",
        "steady_speed_m_s",
        "--y",
        "peak_pressure_pa",
        "--group",
        "mass_kg",
    ];
    std::fs::write(
        &data,
        "mass_kg,steady_speed_m_s,peak_pressure_pa\n17,0.3,1e7\n27kg,0.4,2e7\n",
    )
    .unwrap();
    plot_sweep(&data, &flags, &out)
        .code(2)
        .stderr(predicate::str::contains(
            "row 2 (line 3), column 'mass_kg': '27kg'",
        ));
    std::fs::write(
        &data,
        "mass_kg,steady_speed_m_s,peak_pressure_pa\n17,0.3,1e7\n17,0.4,abc\n",
    )
    .unwrap();
    plot_sweep(&data, &flags, &out)
        .code(2)
        .stderr(predicate::str::contains(
            "row 2 (line 3), column 'peak_pressure_pa': 'abc'",
        ));
    assert!(!out.exists(), "no figure from a refused file");
    // Figs. 5-7 (5 masses x 5 openings) against speed without --group: one zig-zag line
    let figs = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/figs5-7.csv");
    plot_sweep(&figs, &flags[..4], &out)
        .code(2)
        .stderr(predicate::str::contains("give --group").and(predicate::str::contains("mass_kg")));
    plot_sweep(&figs, &flags, &out).success();
}

/// `advisor plot-sweep --data DATA FLAGS --out OUT`, run.
fn plot_sweep(
    data: &std::path::Path,
    flags: &[&str],
    out: &std::path::Path,
) -> assert_cmd::assert::Assert {
    advisor()
        .args(["plot-sweep", "--data"])
        .arg(data)
        .args(flags)
        .arg("--out")
        .arg(out)
        .assert()
}
