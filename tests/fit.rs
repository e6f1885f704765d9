//! `advisor fit` / `advisor predict` and the surrogate library: exact recovery of polynomials,
//! honest cross-validated error, shape constraints between the grid points, JSON round trip,
//! and the CLI contract on bad input (exit 2, message naming the column or row).

use advisor::numerics::table::Table;
use advisor::surrogate::{self, Dataset, Family, FitOptions, ModelFile, Surface};
use assert_cmd::Command;
use predicates::prelude::*;
use std::path::Path;

fn advisor() -> Command {
    Command::cargo_bin("advisor").expect("binary built")
}

/// Deterministic uniform numbers in [0, 1) (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn dataset(inputs: &[&str], x: Vec<Vec<f64>>, y: Vec<f64>) -> Dataset {
    Dataset {
        inputs: inputs.iter().map(|s| s.to_string()).collect(),
        response: "y_s".into(),
        x,
        y,
        skipped: vec![],
    }
}

fn poly(degree: usize) -> FitOptions {
    FitOptions {
        family: Family::Poly,
        degree: Some(degree),
        ..FitOptions::default()
    }
}

#[test]
fn exact_polynomial_is_recovered_exactly() {
    // y = Σ c_k u^e_k in the scaled variables, on a 7 x 6 grid spanning the box.
    let terms = surrogate::basis::exponents(2, 3);
    let c: Vec<f64> = (0..terms.len())
        .map(|k| 0.5 + k as f64 * 0.37 - 1.1 * (k % 3) as f64)
        .collect();
    let (a, b) = ((17.0, 57.0), (0.3, 1.2));
    let (mut x, mut y) = (vec![], vec![]);
    for i in 0..7 {
        for j in 0..6 {
            let (u, v) = (-1.0 + 2.0 * i as f64 / 6.0, -1.0 + 2.0 * j as f64 / 5.0);
            x.push(vec![
                a.0 + (u + 1.0) / 2.0 * (a.1 - a.0),
                b.0 + (v + 1.0) / 2.0 * (b.1 - b.0),
            ]);
            let row = surrogate::basis::poly_row(&terms, &[u, v]);
            y.push(row.iter().zip(&c).map(|(p, q)| p * q).sum());
        }
    }
    let d = dataset(&["mass_kg", "steady_speed_m_s"], x, y);
    let m = surrogate::fit(&d, &poly(3)).unwrap();
    let Surface::Poly {
        coefficients,
        terms: t,
        ..
    } = &m.surface
    else {
        panic!("poly expected")
    };
    assert_eq!(t, &terms);
    for (got, want) in coefficients.iter().zip(&c) {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }
    assert!(m.quality.cv_rmse < 1e-9 && (m.quality.r2 - 1.0).abs() < 1e-12);
    // auto selection: no candidate beats the exact cubic by more than round-off
    let auto = surrogate::fit(&d, &FitOptions::default()).unwrap();
    assert!(auto.quality.cv_rmse < 1e-8, "{}", auto.summary());
    assert_eq!(m.inputs[0].unit, "kg");
    assert_eq!(m.inputs[1].unit, "m/s");
}

fn smooth(a: f64, b: f64) -> f64 {
    0.05 + 0.002 * a * b.sqrt() + 0.01 * (2.0 * b).sin() + 1e-5 * a * a
}

#[test]
fn cross_validated_error_is_honest() {
    let mut rng = Rng(7);
    let sample = |n: usize, rng: &mut Rng| {
        let mut x = vec![
            vec![17.0, 0.3],
            vec![57.0, 1.2],
            vec![17.0, 1.2],
            vec![57.0, 0.3],
        ];
        while x.len() < n {
            x.push(vec![17.0 + 40.0 * rng.next(), 0.3 + 0.9 * rng.next()]);
        }
        let y = x
            .iter()
            .map(|p| smooth(p[0], p[1]) * (1.0 + 0.01 * (rng.next() - 0.5)))
            .collect::<Vec<_>>();
        (x, y)
    };
    let (x, y) = sample(60, &mut rng);
    let (hx, hy) = sample(44, &mut rng);
    for family in [Family::Auto, Family::Poly, Family::Rbf, Family::Kriging] {
        let d = dataset(&["mass_kg", "steady_speed_m_s"], x.clone(), y.clone());
        let opts = FitOptions {
            family,
            ..FitOptions::default()
        };
        let m = surrogate::fit(&d, &opts).unwrap();
        let pred: Vec<f64> = hx.iter().map(|p| m.predict(p)).collect();
        let held = surrogate::quality::rmse(&hy, &pred);
        assert!(
            held <= 2.0 * m.quality.cv_rmse,
            "{family:?}: held-out RMSE {held:e} vs CV RMSE {:e} ({})",
            m.quality.cv_rmse,
            m.summary()
        );
        assert!(held >= 0.25 * m.quality.cv_rmse, "CV too pessimistic?");
    }
}

#[test]
fn fig8_curve_held_out_points_within_the_cv_band() {
    // Fig. 8 (57 kg): fit every other point of the sweep, predict the others.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/fig8a.csv");
    let t = Table::from_csv(&std::fs::read_to_string(path).unwrap()).unwrap();
    let all = Dataset::from_table(
        &t,
        &["response_time_s".into()],
        "braking_time_s",
        &[("mass_kg".into(), 57.0)],
    )
    .unwrap();
    assert_eq!(all.y.len(), 26);
    let pick = |even: bool| {
        let idx: Vec<usize> = (0..26).filter(|i| (i % 2 == 0) == even).collect();
        let mut d = all.clone();
        d.x = idx.iter().map(|&i| all.x[i].clone()).collect();
        d.y = idx.iter().map(|&i| all.y[i]).collect();
        d
    };
    let (train, test) = (pick(true), pick(false));
    let m = surrogate::fit(&train, &FitOptions::default()).unwrap();
    let pred: Vec<f64> = test.x.iter().map(|p| m.predict(p)).collect();
    let held = surrogate::quality::rmse(&test.y, &pred);
    assert!(
        held <= 2.0 * m.quality.cv_rmse,
        "held-out {held:e} vs CV {:e}: {}",
        m.quality.cv_rmse,
        m.summary()
    );
    // the sharp minimum needs an interpolant: the full fit picks RBF or kriging
    let full = surrogate::fit(&all, &FitOptions::default()).unwrap();
    assert!(
        matches!(full.surface, Surface::Rbf { .. } | Surface::Kriging(_)),
        "{}",
        full.summary()
    );
    assert!(full.quality.cv_rrmse_pct < 10.0, "{}", full.summary());
}

#[test]
#[ignore = "long: shape-constrained fits checked on a dense grid, ~10 s (cargo test --test all -- --ignored)"]
fn shape_constraints_hold_between_grid_points() {
    shape_constraints_hold_at_degrees(&[4]);
}

/// The lower degrees too (each fit solves a constrained QP per cross-validation fold: 12 s a
/// degree in the test build).
#[test]
#[ignore = "long: cargo test --test all -- --ignored"]
fn shape_constraints_hold_between_grid_points_at_degrees_2_and_3() {
    shape_constraints_hold_at_degrees(&[2, 3]);
}

fn shape_constraints_hold_at_degrees(degrees: &[usize]) {
    // Data that decreases in a over part of the box; the fit must not.
    let mut rng = Rng(11);
    let (mut x, mut y) = (vec![], vec![]);
    for _ in 0..80 {
        let (a, b) = (rng.next(), 2.0 * rng.next());
        x.push(vec![a, b]);
        y.push((4.0 * a).sin() + 0.3 * b - 0.2);
    }
    x.push(vec![0.0, 0.0]);
    y.push(-0.2);
    x.push(vec![1.0, 2.0]);
    y.push((4.0f64).sin() + 0.4);
    let d = dataset(&["a_m", "b_m"], x, y);
    for &degree in degrees {
        let opts = FitOptions {
            monotone: vec!["a_m".into(), "b_m".into()],
            positive: true,
            ..poly(degree)
        };
        let m = surrogate::fit(&d, &opts).unwrap();
        assert!(m.constraints[0].active > 0, "the a-constraint must bite");
        // Imposed at grid points only: between them the derivative may dip by O(h²) (h = grid
        // step in scaled units); measured worst dip ~3e-4 of the largest slope. Tolerance 1e-3.
        let mut r = Rng(99);
        let pts: Vec<[f64; 2]> = (0..5000).map(|_| [r.next(), 2.0 * r.next()]).collect();
        let slope = pts
            .iter()
            .flat_map(|p| (0..2).map(|j| m.scaled_derivative(p, j).abs()))
            .fold(0.0f64, f64::max);
        let scale = m.quality.rmse.max(1.0);
        for p in &pts {
            for j in 0..2 {
                let g = m.scaled_derivative(p, j);
                assert!(
                    g >= -1e-3 * slope,
                    "degree {degree}: ∂f/∂x{j} = {g} at {p:?} (largest slope {slope})"
                );
            }
            assert!(m.predict(p) >= -1e-6 * scale);
        }
    }
}

#[test]
fn json_round_trip_is_bit_exact() {
    let mut rng = Rng(3);
    let x: Vec<Vec<f64>> = (0..40)
        .map(|_| vec![17.0 + 40.0 * rng.next(), 0.3 + 0.9 * rng.next()])
        .collect();
    let y: Vec<f64> = x.iter().map(|p| smooth(p[0], p[1])).collect();
    let d = dataset(&["mass_kg", "steady_speed_m_s"], x, y);
    for family in [Family::Poly, Family::Rbf] {
        let m = surrogate::fit(
            &d,
            &FitOptions {
                family,
                log: family == Family::Poly,
                ..FitOptions::default()
            },
        )
        .unwrap();
        let file = ModelFile::new("test", vec![m.clone()]);
        let back = ModelFile::from_json(&file.to_json()).unwrap();
        assert_eq!(back, file);
        for _ in 0..200 {
            let p = [10.0 + 60.0 * rng.next(), 0.2 + rng.next()];
            assert_eq!(
                m.predict(&p).to_bits(),
                back.models[0].predict(&p).to_bits()
            );
        }
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const FIGS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/results/figs5-7.csv");

#[test]
fn fit_contour_is_drawn_or_refused() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.json").display().to_string();
    let svg = dir.path().join("m.svg").display().to_string();
    let fit = |extra: &[&str]| {
        advisor()
            .args(["fit", "--data", FIGS, "--out", &model, "--plot", &svg])
            .args(extra)
            .assert()
    };
    // one level for two responses: which plot it belongs to would be a guess
    fit(&[
        "--response",
        "peak_pressure_pa,braking_time_s",
        "--inputs",
        "steady_speed_m_s,mass_kg",
        "--contour",
        "20.63MPa",
    ])
    .code(2)
    .stderr(predicate::str::contains(
        "--contour: give one level per --response",
    ));
    // a 1-input fit has no heat map to draw it on
    let one = [
        "--response",
        "braking_time_s",
        "--inputs",
        "steady_speed_m_s",
        "--filter",
        "mass_kg=47",
    ];
    fit(&[&one[..], &["--contour", "0.183s"]].concat())
        .code(2)
        .stderr(predicate::str::contains("heat map of a fit of 2 inputs"));
    // a level the fitted surface never reaches draws no iso-line: the run says so (stderr and
    // the figure's title) instead of leaving the reader looking for it
    let two = [
        "--response",
        "peak_pressure_pa",
        "--inputs",
        "steady_speed_m_s,mass_kg",
    ];
    fit(&[&two[..], &["--contour", "95MPa"]].concat())
        .success()
        .stderr(predicate::str::contains(
            "note: --contour 95 MPa: outside the fitted peak_pressure_pa over the data box",
        ));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("no iso-line: p_max = 95"),
        "the title does not name the missing level"
    );
    // a level inside it draws one, with no note
    fit(&[&two[..], &["--contour", "20.63MPa"]].concat())
        .success()
        .stderr(predicate::str::contains("no iso-line").not());
    // the 1-input plot names the filtered mass
    fit(&one).success();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("at m = 47 kg"), "no filter in the title");
}

#[test]
fn fit_slices_draw_each_slice_data_in_its_colour() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.json").display().to_string();
    let svg = dir.path().join("m.svg").display().to_string();
    advisor()
        .args(["fit", "--data", FIGS, "--out", &model, "--plot", &svg])
        .args([
            "--response",
            "peak_pressure_pa",
            "--inputs",
            "steady_speed_m_s,mass_kg",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(dir.path().join("m-slices.svg")).unwrap();
    let fill = |c: &str| c.split("fill=\"").nth(1).map(|f| f[..7].to_string());
    let dots: Vec<String> = text.split("<circle").skip(1).filter_map(fill).collect();
    // 5 masses × 5 openings, each dot in its mass's curve colour: 5 colours, 5 dots each
    assert_eq!(dots.len(), 25, "{dots:?}");
    let mut colours = dots.clone();
    colours.sort();
    colours.dedup();
    assert_eq!(colours.len(), 5, "{colours:?}");
    for c in &colours {
        assert_eq!(dots.iter().filter(|d| *d == c).count(), 5);
        assert!(text.contains(&format!("stroke=\"{c}\"")), "no curve in {c}");
    }
}

#[test]
fn cli_fit_predict_and_inverse() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.json").display().to_string();
    let svg = dir.path().join("m.svg").display().to_string();
    advisor()
        .args([
            "fit",
            "--data",
            FIGS,
            "--response",
            "peak_pressure_pa,braking_time_s",
        ])
        .args([
            "--inputs",
            "steady_speed_m_s,mass_kg",
            "--out",
            &model,
            "--plot",
            &svg,
        ])
        .args([
            "--monotone",
            "steady_speed_m_s,mass_kg",
            "--contour",
            "20.63MPa,0.183s",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("RRMSE").and(predicate::str::contains("excellent")));
    for f in ["m-peak_pressure_pa.svg", "m-braking_time_s-slices.svg"] {
        assert!(std::fs::read_to_string(dir.path().join(f))
            .unwrap()
            .starts_with("<svg"));
    }
    // each response's heat map carries its own level: none is dropped silently
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
    assert!(read("m-peak_pressure_pa.svg").contains("p_max = 20.6"));
    assert!(read("m-braking_time_s.svg").contains("t_b = 0.183"));
    let file = ModelFile::from_json(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(file.models.len(), 2);
    // predictions from the CLI are the library's, bit for bit
    let out = advisor()
        .args([
            "predict",
            "--model",
            &model,
            "--at",
            "mass_kg=47kg,steady_speed_m_s=1.015",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let lib = file.models[0].predict(&[1.015, 47.0]);
    assert_eq!(
        j["prediction"]["peak_pressure_pa"]
            .as_f64()
            .unwrap()
            .to_bits(),
        lib.to_bits()
    );
    assert!((lib / 20.63e6 - 1.0).abs() < 0.02, "{lib}");
    assert_eq!(j["extrapolation"].as_array().unwrap().len(), 0);
    // outside the box: a warning
    let out = advisor()
        .args([
            "predict",
            "--model",
            &model,
            "--at",
            "mass_kg=80,steady_speed_m_s=1",
        ])
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["extrapolation"][0].as_str().unwrap().contains("mass_kg"));
    // inverse: highest speed at 47 kg with peak <= 20.63 MPa (paper: 1.015 m/s)
    let out = advisor()
        .args([
            "predict",
            "--model",
            &model,
            "--solve-for",
            "steady_speed_m_s",
            "--max",
        ])
        .args([
            "--subject-to",
            "peak_pressure_pa<=20.63MPa",
            "--at",
            "mass_kg=47",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = j["solution"]["steady_speed_m_s"].as_f64().unwrap();
    assert!((v - 1.015).abs() < 0.02, "{v}");
    // an impossible limit is a result, exit 1
    advisor()
        .args(["predict", "--model", &model, "--solve-for", "mass_kg"])
        .args([
            "--subject-to",
            "braking_time_s<=1ms",
            "--at",
            "steady_speed_m_s=1",
        ])
        .assert()
        .code(1);
}

#[test]
fn bad_input_exits_2_naming_the_culprit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.json").display().to_string();
    let fit = |data: &str, resp: &str, inputs: &str, extra: &[&str]| {
        let mut c = advisor();
        c.args([
            "fit",
            "--data",
            data,
            "--response",
            resp,
            "--inputs",
            inputs,
            "--out",
            &out,
        ]);
        c.args(extra);
        c.assert().code(2)
    };
    fit(FIGS, "peak_pressure_pa", "steady_speed_m_s,mas_kg", &[])
        .stderr(predicate::str::contains("'mas_kg'").and(predicate::str::contains("mass_kg")));
    fit(FIGS, "peak_pressure_pa", "mass_kg", &["--degree", "7"]).stderr(
        predicate::str::contains("invalid value '7' for '--degree <N>'")
            .and(predicate::str::contains("1..=4")),
    );
    let small = write(
        dir.path(),
        "small.csv",
        "mass_kg,steady_speed_m_s,peak_pressure_pa\n17,0.3,4e6\n27,0.5,6e6\n37,0.8,9e6\n47,1.0,13e6\n57,1.2,20e6\n",
    );
    fit(
        &small,
        "peak_pressure_pa",
        "mass_kg,steady_speed_m_s",
        &["--degree", "2"],
    )
    .stderr(
        predicate::str::contains("too few points").and(predicate::str::contains("6 coefficients")),
    );
    let nan = write(
        dir.path(),
        "nan.csv",
        "mass_kg,peak_pressure_pa\n17,4e6\n27,NaN\n37,9e6\n47,13e6\n",
    );
    fit(&nan, "peak_pressure_pa", "mass_kg", &[]).stderr(
        predicate::str::contains("row 2").and(predicate::str::contains("'peak_pressure_pa'")),
    );
    let bad = write(
        dir.path(),
        "bad.csv",
        "mass_kg,peak_pressure_pa\n17,4e6\n27\n37,9e6\n",
    );
    fit(&bad, "peak_pressure_pa", "mass_kg", &[]).stderr(predicate::str::contains("line: 3"));
    fit(
        FIGS,
        "peak_pressure_pa",
        "mass_kg,opening_m",
        &["--log", "--monotone", "speed"],
    )
    .stderr(predicate::str::contains("'speed'"));
    // predict: unknown input, malformed --at, missing model file
    let model = dir.path().join("ok.json").display().to_string();
    advisor()
        .args(["fit", "--data", FIGS, "--response", "braking_time_s"])
        .args([
            "--inputs",
            "mass_kg",
            "--out",
            &model,
            "--filter",
            "opening_m=0.32mm",
        ])
        .assert()
        .success();
    for at in ["mass=47", "mass_kg", "mass_kg=47lb"] {
        advisor()
            .args(["predict", "--model", &model, "--at", at])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("mass"));
    }
    advisor()
        .args([
            "predict",
            "--model",
            "/nonexistent/m.json",
            "--at",
            "mass_kg=47",
        ])
        .assert()
        .code(2);
}

/// Fit `args` to the Figs. 5–7 grid with the CLI and predict at `at`: the JSON answer.
fn fit_and_predict(dir: &Path, args: &[&str], at: &str, format: &str) -> String {
    let model = dir.join("k.json").display().to_string();
    advisor()
        .args([
            "fit",
            "--data",
            FIGS,
            "--inputs",
            "steady_speed_m_s,mass_kg",
        ])
        .args(["--out", &model])
        .args(args)
        .assert()
        .success();
    let out = advisor()
        .args(["predict", "--model", &model, "--at", at, "--format", format])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn cli_kriging_prediction_carries_its_standard_error() {
    let dir = tempfile::tempdir().unwrap();
    let k = ["--response", "peak_pressure_pa", "--family", "kriging"];
    let se_at = |at: &str| {
        let j: serde_json::Value =
            serde_json::from_str(&fit_and_predict(dir.path(), &k, at, "json")).unwrap();
        assert_eq!(j["standard_error_basis"]["peak_pressure_pa"], "kriging");
        (
            j["prediction"]["peak_pressure_pa"].as_f64().unwrap(),
            j["standard_error"]["peak_pressure_pa"].as_f64().unwrap(),
            j["extrapolation"].as_array().unwrap().len(),
        )
    };
    // At a grid point (47 kg, 0.42 mm: 1.01517 m/s, 20.6408 MPa) the model reproduces the
    // simulation within its error, which is small; between grid points it is larger, and
    // outside the box larger still, with the extrapolation warning.
    let (p, se_grid, w) = se_at("mass_kg=47,steady_speed_m_s=1.015170571414115");
    assert_eq!(w, 0);
    assert!(
        (p - 20_640_833.0).abs() < 3.0 * se_grid + 1e3,
        "{p} ± {se_grid}"
    );
    let (_, se_mid, _) = se_at("mass_kg=42,steady_speed_m_s=0.9");
    let (_, se_out, w) = se_at("mass_kg=70,steady_speed_m_s=1.5");
    assert!(
        se_grid < se_mid && se_mid < se_out,
        "{se_grid} {se_mid} {se_out}"
    );
    assert_eq!(w, 2);
    // The table shows it beside the prediction.
    let t = fit_and_predict(dir.path(), &k, "mass_kg=42,steady_speed_m_s=0.9", "table");
    assert!(
        t.contains("± ") && t.contains("kriging's error at the point"),
        "{t}"
    );
    // A polynomial has no error of its own at a point: its cross-validated RMSE is given, and said.
    let poly = ["--response", "peak_pressure_pa", "--family", "poly"];
    let j: serde_json::Value = serde_json::from_str(&fit_and_predict(
        dir.path(),
        &poly,
        "mass_kg=42,steady_speed_m_s=0.9",
        "json",
    ))
    .unwrap();
    assert_eq!(
        j["standard_error_basis"]["peak_pressure_pa"],
        "cross_validated"
    );
    let file =
        ModelFile::from_json(&std::fs::read_to_string(dir.path().join("k.json")).unwrap()).unwrap();
    assert_eq!(
        j["standard_error"]["peak_pressure_pa"].as_f64(),
        Some(file.models[0].quality.cv_rmse)
    );
}

/// A candidate the cross-validation cannot fit is named with its reason, in the table and the
/// model file: on 4 masses, a level left out leaves 3, which determine no cubic in the mass.
#[test]
fn a_candidate_the_cross_validation_cannot_fit_is_named_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let csv = figs5_7_sweep(dir.path(), "22,32,42,52kg", "0.17,0.22,0.27,0.37,0.47mm");
    let out = dir.path().join("m.json");
    advisor()
        .arg("fit")
        .arg("--data")
        .arg(&csv)
        .args(["--response", "peak_pressure_pa", "--inputs", "steady_speed_m_s,mass_kg"])
        .args(["--family", "kriging", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "not fitted: kriging squared exponential + cubic trend: 15 points do not determine a cubic trend's 10 coefficients",
        ));
    let file = ModelFile::from_json(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let names: Vec<&str> = file.models[0]
        .not_fitted
        .iter()
        .map(|c| c.model.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "kriging squared exponential + cubic trend",
            "kriging Matérn 5/2 + cubic trend"
        ]
    );
    // The others were cross-validated and one of them chosen.
    assert_eq!(file.models[0].selection.len(), 6);
}

#[test]
fn kriging_options_belong_to_the_kriging_family() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.json").display().to_string();
    for (extra, says) in [
        (&["--family", "kriging", "--degree", "2"][..], "--degree"),
        (
            &["--family", "poly", "--kernel", "matern52"][..],
            "--kernel",
        ),
        (&["--family", "rbf", "--trend", "linear"][..], "--trend"),
    ] {
        advisor()
            .args(["fit", "--data", FIGS, "--response", "peak_pressure_pa"])
            .args(["--inputs", "steady_speed_m_s,mass_kg", "--out", &out])
            .args(extra)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(says));
    }
    // --kernel and --trend alone imply the family, as --degree implies poly.
    advisor()
        .args(["fit", "--data", FIGS, "--response", "peak_pressure_pa"])
        .args(["--inputs", "steady_speed_m_s,mass_kg", "--out", &out])
        .args(["--kernel", "matern52", "--trend", "quadratic"])
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "kriging Matérn 5/2 + quadratic trend in",
        ));
}

/// egobox's `Gpx` (egobox 1.0.0, Python, default squared-exponential correlation, linear trend,
/// `Gpx.builder(regr_spec=RegressionSpec.LINEAR).fit(x, y)` on the raw inputs steady speed and
/// mass), fitted to `results/figs5-7.csv` and scored on the 16 points of
/// [`off_grid_points`]: RRMSE (%) of braking time and peak pressure. Measured outside the build
/// (no foreign code in this project's build).
const GPX_HELD_OUT_RRMSE_PCT: (f64, f64) = (1.313, 0.117);

/// The Figs. 5–7 scenario swept at these masses and openings into `dir`: the CSV's path.
fn figs5_7_sweep(dir: &Path, masses: &str, openings: &str) -> std::path::PathBuf {
    let csv = dir.join("sweep.csv");
    advisor()
        .args(["sweep", "--problem"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/figs5-7.toml"))
        .args(["--mass", masses, "--opening", openings])
        .arg("--out")
        .arg(&csv)
        .assert()
        .success();
    csv
}

/// The Figs. 5–7 scenario simulated between the grid's points: 22–52 kg × 0.17–0.47 mm.
fn off_grid_points(dir: &Path) -> Table {
    let csv = figs5_7_sweep(dir, "22,32,42,52kg", "0.17,0.27,0.37,0.47mm");
    Table::from_csv(&std::fs::read_to_string(csv).unwrap()).unwrap()
}

#[test]
#[ignore = "long: kriging fits of the Figs. 5-7 grid, ~10 s (cargo test --test all -- --ignored)"]
fn kriging_beats_the_polynomial_and_egobox_gpx_between_the_grid_points() {
    let dir = tempfile::tempdir().unwrap();
    let off = off_grid_points(dir.path());
    let grid = Table::from_csv(&std::fs::read_to_string(FIGS).unwrap()).unwrap();
    let inputs = ["steady_speed_m_s".to_string(), "mass_kg".to_string()];
    for (response, gpx) in [
        ("braking_time_s", GPX_HELD_OUT_RRMSE_PCT.0),
        ("peak_pressure_pa", GPX_HELD_OUT_RRMSE_PCT.1),
    ] {
        let train = Dataset::from_table(&grid, &inputs, response, &[]).unwrap();
        let test = Dataset::from_table(&off, &inputs, response, &[]).unwrap();
        let fitted = |family| {
            let opts = FitOptions {
                family,
                ..FitOptions::default()
            };
            let m = surrogate::fit(&train, &opts).unwrap();
            let pred: Vec<f64> = test.x.iter().map(|p| m.predict(p)).collect();
            (surrogate::quality::rrmse_pct(&test.y, &pred), m)
        };
        // Each family with its own cross-validated choice (kernel and trend; degree).
        let (held, m) = fitted(Family::Kriging);
        let (poly, p) = fitted(Family::Poly);
        assert!(
            held < gpx && held < poly,
            "{response}: {held:.3} % vs Gpx {gpx} % and {} {poly:.3} %: {}",
            p.describe(),
            m.summary()
        );
        // The standard error is of the size of the errors between the points (the grid's five
        // speeds leave the model less sure than it says near the box's edges, hence the band).
        let z: Vec<f64> = test
            .x
            .iter()
            .zip(&test.y)
            .map(|(p, y)| (m.predict(p) - y) / m.standard_error(p).0)
            .collect();
        let rms_z = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
        assert!(
            (0.3..5.0).contains(&rms_z),
            "{response}: rms(error/se) {rms_z}: {z:?}"
        );
    }
}

/// On a sweep's grid the choice between families must see interpolation along each input: the
/// family chosen by `--family auto` (the README's log-log fit with its monotonicity) predicts
/// the points between the grid's as well as the best family's own choice, within 5 %. Leave-one-out
/// alone chose a kriging surface for the peak (0.24 % RRMSE there against the quartic's 0.09 %).
#[test]
#[ignore = "long: kriging fits of the Figs. 5-7 grid, ~15 s (cargo test --test all -- --ignored)"]
fn the_auto_choice_predicts_between_the_grid_points_as_the_best_family() {
    let dir = tempfile::tempdir().unwrap();
    let off = off_grid_points(dir.path());
    let grid = Table::from_csv(&std::fs::read_to_string(FIGS).unwrap()).unwrap();
    let inputs = ["steady_speed_m_s".to_string(), "mass_kg".to_string()];
    for response in ["braking_time_s", "peak_pressure_pa"] {
        let train = Dataset::from_table(&grid, &inputs, response, &[]).unwrap();
        let test = Dataset::from_table(&off, &inputs, response, &[]).unwrap();
        let held = |family| {
            let opts = FitOptions {
                family,
                log: true,
                monotone: inputs.to_vec(),
                ..FitOptions::default()
            };
            let m = surrogate::fit(&train, &opts).unwrap();
            let pred: Vec<f64> = test.x.iter().map(|p| m.predict(p)).collect();
            (surrogate::quality::rrmse_pct(&test.y, &pred), m.describe())
        };
        let (auto, chosen) = held(Family::Auto);
        let (poly, _) = held(Family::Poly);
        let (krig, _) = held(Family::Kriging);
        assert!(
            auto <= 1.05 * poly.min(krig),
            "{response}: auto chose {chosen}: {auto:.3} % between the points, poly {poly:.3} %, kriging {krig:.3} %"
        );
    }
}
