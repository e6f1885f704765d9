//! What the tables and files say, through the real binary: `params`
//! lists every choice, `validate` and `calibrate` name the physics, the header echoes the
//! parameters changed from the paper's problem, `--free` lists every design variable, trace
//! times are the grid's decimal times.

use crate::common;
use common::*;

fn stdout(args: &[&str]) -> String {
    let o = advisor().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn params_lists_every_choice_with_its_names() {
    let text = stdout(&["params"]);
    for (key, names) in [
        ("physics", "paper | realistic"),
        ("cavitation", "none | clamp | vapour"),
        ("response_model", "ramp | first-order | instant"),
        ("direction", "extend | retract"),
        ("method", "rodas4 | trbdf2"),
    ] {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{key} ")))
            .unwrap_or_else(|| panic!("no {key} in params:\n{text}"));
        assert!(line.contains(names), "{line}");
    }
}

#[test]
fn the_header_echoes_what_was_changed_and_validate_names_the_physics() {
    let text = stdout(&[
        "simulate",
        "--set",
        "pump_pressure=10MPa",
        "--set",
        "cavitation=clamp",
    ]);
    let head: Vec<&str> = text.lines().take(3).collect();
    assert!(
        head[1].starts_with("physics: paper (cavitation clamp"),
        "{head:?}"
    );
    assert!(head[2].contains("pump_pressure = 10 MPa"), "{head:?}");
    // The paper's problem changes nothing.
    assert!(!stdout(&["simulate"]).contains("changed from"));
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.csv");
    let t = t.to_str().unwrap();
    stdout(&["simulate", "--trace", t, "--trace-step", "1ms"]);
    let table = stdout(&["validate", "--measured", t, "--physics", "realistic"]);
    assert!(
        table.lines().any(|l| l.starts_with("physics: realistic")),
        "{table}"
    );
    let v = json_of(&["validate", "--measured", t, "--format", "json"]);
    assert_eq!(v["physics"]["preset"], "paper", "{}", v["physics"]);
    // Trace times are the grid's: 0.344, not 0.34400000000000003.
    let csv = std::fs::read_to_string(t).unwrap();
    for line in csv.lines().skip(1).take(400) {
        let time = line.split(',').next().unwrap();
        assert!(time.len() <= 6, "{time}");
    }
}

#[test]
fn free_help_lists_every_design_variable() {
    let help = stdout(&["optimize", "--help"]);
    for v in [
        "opening",
        "response_time",
        "throttle_a",
        "throttle_b",
        "relief_pressure",
    ] {
        assert!(help.contains(v), "{v} missing from optimize --help");
    }
}

/// `predict --format table` in the columns' units; a hand-edited or damaged model file, a
/// header with a column twice and data of absurd magnitude are refused (exit 2), not answered
/// with nulls.
#[test]
fn surrogate_files_are_checked_and_predictions_have_units() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let (data, model) = (p("d.csv"), p("m.json"));
    stdout(&[&["sweep"], &SMALL_GRID[..], &["--out", &data]].concat());
    let fit_family = |data: &str, out: &str, family: &str| {
        advisor()
            .args(["fit", "--data", data, "--response", "peak_pressure_pa"])
            .args(["--inputs", "mass_kg,opening_m", "--out", out])
            .args(["--family", family])
            .output()
            .unwrap()
    };
    let fit = |data: &str, out: &str| fit_family(data, out, "poly");
    assert!(fit(&data, &model).status.success());
    // A kriging file whose length scale was edited to a negative number is refused, naming it.
    let kriging = p("k.json");
    assert!(fit_family(&data, &kriging, "kriging").status.success());
    let mut k: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&kriging).unwrap()).unwrap();
    k["models"][0]["surface"]["length_scales"][0] = serde_json::json!(-1.0);
    std::fs::write(&kriging, k.to_string()).unwrap();
    let o = advisor()
        .args([
            "predict",
            "--model",
            &kriging,
            "--at",
            "mass_kg=37,opening_m=0.3mm",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("kriging hyperparameters"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let at = ["--at", "mass_kg=37,opening_m=0.3mm"];
    let table = stdout(
        &[
            &["predict", "--model", &model, "--format", "table"],
            &at[..],
        ]
        .concat(),
    );
    assert!(
        table.contains("37 kg") && table.contains("0.3 mm"),
        "{table}"
    );
    let line = table
        .lines()
        .find(|l| l.contains("peak_pressure_pa"))
        .unwrap();
    assert!(line.ends_with(" MPa") && line.len() < 60, "{line}");

    damaged_model_files_are_refused(&model, &p);

    // A column twice in the header; values of 1e200.
    let text = std::fs::read_to_string(&data).unwrap();
    let (header, rows) = text.split_once('\n').unwrap();
    let twice = header.replacen("opening_m", "mass_kg", 1);
    std::fs::write(p("twice.csv"), format!("{twice}\n{rows}")).unwrap();
    let o = fit(&p("twice.csv"), &p("t.json"));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("'mass_kg' appears twice"));
    let col = header
        .split(',')
        .position(|c| c == "peak_pressure_pa")
        .unwrap();
    let huge: Vec<String> = rows
        .lines()
        .map(|r| {
            let mut cells: Vec<String> = r.split(',').map(String::from).collect();
            cells[col] = format!("{:e}", cells[col].parse::<f64>().unwrap() * 1e200);
            cells.join(",")
        })
        .collect();
    std::fs::write(p("huge.csv"), format!("{header}\n{}\n", huge.join("\n"))).unwrap();
    let o = fit(&p("huge.csv"), &p("h.json"));
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!dir.path().join("h.json").exists());
}

/// Each hand edit of the fitted `model` that breaks it is refused by `predict` (exit 2),
/// naming the file and what is wrong; `p` names a file in the test's folder.
fn damaged_model_files_are_refused(model: &str, p: &dyn Fn(&str) -> String) {
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model).unwrap()).unwrap();
    type Edit = fn(&mut serde_json::Value);
    let edits: [(&str, Edit, &str); 5] = [
        (
            "scale",
            |m| {
                m["models"][0]["inputs"][0]["scale"]["hi"] =
                    m["models"][0]["inputs"][0]["scale"]["lo"].clone()
            },
            "scale",
        ),
        (
            "input",
            |m| m["models"][0]["inputs"][1] = m["models"][0]["inputs"][0].clone(),
            "listed twice",
        ),
        (
            "model",
            |m| {
                let first = m["models"][0].clone();
                m["models"].as_array_mut().unwrap().push(first);
            },
            "two models",
        ),
        (
            "huge",
            |m| {
                for c in m["models"][0]["surface"]["coefficients"]
                    .as_array_mut()
                    .unwrap()
                {
                    *c = serde_json::json!(1.7e308);
                }
            },
            "gives inf at this point",
        ),
        (
            "absurd",
            |m| {
                // Finite, but no fit to measurable data predicts 1e300 Pa.
                for c in m["models"][0]["surface"]["coefficients"]
                    .as_array_mut()
                    .unwrap()
                {
                    *c = serde_json::json!(1e300);
                }
            },
            "beyond any measurable value",
        ),
    ];
    for (name, edit, needle) in edits {
        let mut m = good.clone();
        edit(&mut m);
        let path = p(&format!("{name}.json"));
        std::fs::write(&path, m.to_string()).unwrap();
        let o = advisor()
            .args(["predict", "--model", &path])
            // A corner of the box: there the huge coefficients' sum overflows.
            .args(["--at", "mass_kg=47,opening_m=0.42mm"])
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(e.contains(needle) && e.contains(&path), "{name}: {e}");
    }
}

#[test]
fn counts_out_of_range_name_the_flag_and_the_range() {
    for (args, flag, range) in [
        (
            &["optimize", "--pmax", "20MPa", "--samples", "-5"][..],
            "--samples",
            "0..=100000000",
        ),
        (
            &["optimize", "--pmax", "20MPa", "--seed", "-1"][..],
            "--seed",
            "0..=18446744073709551615",
        ),
        (
            &[
                "control",
                "--from",
                "100mm",
                "--target",
                "600mm",
                "--pmax",
                "20MPa",
                "--mass",
                "17kg..57kg",
                "--mass-points",
                "1",
            ][..],
            "--mass-points",
            "2..=1000",
        ),
        (
            &[
                "calibrate",
                "--measured",
                "m.csv",
                "--free",
                "dead_volume_a",
                "--max-iterations",
                "0",
            ][..],
            "--max-iterations",
            "1..=10000",
        ),
        (
            &[
                "fit",
                "--data",
                "d.csv",
                "--inputs",
                "a",
                "--response",
                "b",
                "--out",
                "m.json",
                "--degree",
                "5",
            ][..],
            "--degree",
            "1..=4",
        ),
    ] {
        let o = advisor().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(
            err.contains(&format!("expected a whole number in {range}")),
            "{args:?}: {err}"
        );
    }
}
