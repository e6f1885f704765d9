//! `results/` is current with the code. The cheap subset of `results/regenerate.sh` (Fig. 4's
//! time history and its metrics, the 25-point sweep of Figs. 5-7: the script's `ONLY=cheap`, so
//! the commands are the script's own) is run with this build's binary into a temporary
//! directory, and every CSV it writes must equal the committed file of the same name.
//!
//! Equal means: the same header and rows, text cells identical, numbers within 1e-9 of the
//! largest magnitude in their column of the committed file. On this machine the files come out
//! byte for byte equal; the tolerance leaves room for another platform's libm in the last printed
//! digits, and is far below what a change of the model or the solver moves (the integrator's
//! rtol is 1e-6). The figure the subset draws (`fig4.svg`) must carry the committed file's texts
//! (ticks, labels, legend, title, in order): its coordinates are the plots' to choose, its texts
//! are what a reader reads, and they change with the plotting code (the tick labels did once,
//! unnoticed while only the CSVs were compared).

use std::path::Path;
use std::process::Command;

/// The relative tolerance, against the column's largest magnitude.
const COLUMN_TOLERANCE: f64 = 1e-9;

/// Compares a regenerated CSV with the committed one; `Err` names the first difference.
fn compare_csv(name: &str, committed: &str, fresh: &str) -> Result<(), String> {
    let rows = |t: &str| -> Vec<Vec<String>> {
        t.lines()
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect()
    };
    let (old, new) = (rows(committed), rows(fresh));
    if old.len() != new.len() {
        return Err(format!(
            "results/{name}: {} lines committed, {} regenerated",
            old.len(),
            new.len()
        ));
    }
    let columns = old.first().map_or(0, Vec::len);
    let scale: Vec<f64> = (0..columns)
        .map(|c| {
            old.iter()
                .filter_map(|r| r.get(c)?.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .fold(0.0_f64, |m, v| m.max(v.abs()))
        })
        .collect();
    for (line, (a, b)) in old.iter().zip(&new).enumerate() {
        if a.len() != b.len() {
            return Err(format!(
                "results/{name} line {}: {} cells committed, {} regenerated",
                line + 1,
                a.len(),
                b.len()
            ));
        }
        for (c, (x, y)) in a.iter().zip(b).enumerate() {
            let same = x == y
                || match (x.parse::<f64>(), y.parse::<f64>()) {
                    (Ok(p), Ok(q)) => {
                        (p - q).abs() <= COLUMN_TOLERANCE * scale.get(c).copied().unwrap_or(0.0)
                    }
                    _ => false,
                };
            if !same {
                return Err(format!(
                    "results/{name} line {} column {}: committed {x}, regenerated {y}",
                    line + 1,
                    c + 1
                ));
            }
        }
    }
    Ok(())
}

#[test]
fn cheap_subset_of_results_is_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("bash")
        .arg(root.join("results/regenerate.sh"))
        .env("ADVISOR", env!("CARGO_BIN_EXE_advisor"))
        .env("RESULTS", dir.path())
        .env("ONLY", "cheap")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "results/regenerate.sh failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut written: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".csv"))
        .collect();
    written.sort();
    assert_eq!(written, ["fig4-metrics.csv", "fig4.csv", "figs5-7.csv"]);
    let read = |d: &Path, name: &str| std::fs::read_to_string(d.join(name)).unwrap();
    for name in &written {
        let (committed, fresh) = (read(&root.join("results"), name), read(dir.path(), name));
        if let Err(e) = compare_csv(name, &committed, &fresh) {
            panic!("{e}: results/ is stale, run results/regenerate.sh");
        }
    }
    let texts = |svg: &str| -> Vec<String> {
        crate::common::svg::parse(svg)
            .texts
            .into_iter()
            .map(|t| t.text)
            .collect()
    };
    let (committed, fresh) = (
        texts(&read(&root.join("results"), "fig4.svg")),
        texts(&read(dir.path(), "fig4.svg")),
    );
    assert!(committed.len() > 20, "fig4.svg: {committed:?}");
    assert_eq!(
        fresh, committed,
        "fig4.svg's texts differ: results/ is stale, run results/regenerate.sh"
    );
}

#[test]
fn the_comparison_sees_a_change_in_a_late_digit() {
    let committed = "t_s,p_pa,note\n0,1e7,\n0.1,-2.5e6,ok\n";
    assert_eq!(compare_csv("x.csv", committed, committed), Ok(()));
    // 1e-10 of the column's largest value passes, 1e-8 does not.
    assert!(compare_csv(
        "x.csv",
        committed,
        "t_s,p_pa,note\n0,1.000000001e7,\n0.1,-2.5e6,ok\n"
    )
    .is_ok());
    let err = compare_csv(
        "x.csv",
        committed,
        "t_s,p_pa,note\n0,1e7,\n0.1,-2.5001e6,ok\n",
    )
    .unwrap_err();
    assert!(err.contains("line 3 column 2"), "{err}");
    assert!(compare_csv("x.csv", committed, "t_s,p_pa,note\n0,1e7,\n0.1,-2.5e6,no\n").is_err());
    assert!(compare_csv("x.csv", committed, "t_s,p_pa,note\n0,1e7,\n").is_err());
}
