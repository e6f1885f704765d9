//! Control programs: the position-triggered switch-off of the kernel, the switch-off
//! rule, and `advisor control` / `simulate --rule` through the real binary.

use crate::common;
use common::*;

use advisor::model::actuator::{V, X};
use advisor::problem::Problem;
use advisor::simulate::{simulate, simulate_with, Options, SimError, Simulation, SwitchOffRule};

const KEEP: Options = Options { keep_steps: true };

fn with(pairs: &[(&str, &str)]) -> Problem {
    let mut p = Problem::default();
    for (k, v) in pairs {
        p.set_text(k, v)
            .unwrap_or_else(|e| panic!("{k} = {v}: {e}"));
    }
    p.validate().expect("valid problem");
    p
}

/// The time-triggered run of `p` with the falling edge at `t_off`.
fn timed(p: &Problem, t_off: f64) -> Simulation {
    let mut q = p.clone();
    q.params.switch_off_position = None;
    q.params.pulse_off = t_off;
    simulate(&q, &KEEP).expect("time-triggered run")
}

/// Largest difference of x (m) and v (m/s) between two runs, sampled every 0.5 ms.
fn trajectory_gap(a: &Simulation, b: &Simulation) -> (f64, f64) {
    let end = a.end_time_s.min(b.end_time_s);
    let (mut dx, mut dv) = (0.0f64, 0.0f64);
    let mut t = 0.0;
    while t < end {
        let (ya, yb) = (a.state_at(t).unwrap(), b.state_at(t).unwrap());
        dx = dx.max((ya[X] - yb[X]).abs());
        dv = dv.max((ya[V] - yb[V]).abs());
        t += 5e-4;
    }
    (dx, dv)
}

#[test]
fn position_event_equals_a_time_triggered_run_started_at_the_event_time() {
    // Extend and retract, an instantaneous and a ramped spool (the event then falls after the
    // ramp), and a first-order spool.
    for (pairs, target) in [
        (vec![("initial_position", "100mm")], 0.6),
        (
            vec![("initial_position", "100mm"), ("response_time", "20ms")],
            0.6,
        ),
        (
            vec![
                ("initial_position", "700mm"),
                ("direction", "retract"),
                ("mass", "57kg"),
            ],
            0.25,
        ),
        (
            vec![
                ("initial_position", "100mm"),
                ("response_time", "30ms"),
                ("response_model", "first-order"),
                ("opening", "0.5mm"),
            ],
            0.5,
        ),
    ] {
        let mut p = with(&pairs);
        p.params.switch_off_position = Some(target);
        let event = simulate(&p, &KEEP).expect("position-triggered run");
        let m = &event.metrics;
        // The falling edge is where the rod reached the position (on the integrator's solution).
        let y_off = event.state_at(m.switch_off_time_s).unwrap();
        assert!(
            (y_off[X] - target).abs() < 1e-9,
            "{pairs:?}: x(t_off) = {} m, target {target} m",
            y_off[X]
        );
        let time = timed(&p, m.switch_off_time_s);
        let n = &time.metrics;
        let (dx, dv) = trajectory_gap(&event, &time);
        // Solver tolerance: rtol 1e-6 with atol 1e-8 m, 1e-6 m/s; the two runs step alike
        // except for the last step before the edge.
        assert!(dx < 1e-6, "{pairs:?}: trajectories differ by {dx} m");
        assert!(dv < 1e-4, "{pairs:?}: speeds differ by {dv} m/s");
        assert_eq!(m.switch_off_time_s, n.switch_off_time_s);
        assert!(
            (m.final_position_m - n.final_position_m).abs() < 1e-6,
            "{pairs:?}"
        );
        assert!(
            (m.peak_pressure_pa - n.peak_pressure_pa).abs() < 1e-4 * n.peak_pressure_pa,
            "{pairs:?}: peaks {} vs {}",
            m.peak_pressure_pa,
            n.peak_pressure_pa
        );
        assert!(
            (m.steady_speed_m_s - n.steady_speed_m_s).abs() < 1e-5,
            "{pairs:?}"
        );
        assert!((m.cycle_time_s - n.cycle_time_s).abs() < 2e-3, "{pairs:?}");
        // The new metrics by their definitions.
        assert!(
            (m.cycle_time_s - (m.switch_off_time_s - p.params.pulse_on + m.braking_time_s)).abs()
                < 1e-12
        );
        assert!(
            (m.final_position_m - (target + m.stopping_distance_m)).abs() < 1e-9,
            "{pairs:?}"
        );
    }
}

#[test]
fn time_triggered_metrics_name_the_pulse() {
    let sim = simulate(&Problem::default(), &Options::default()).unwrap();
    let m = sim.metrics;
    assert_eq!(m.switch_off_time_s, 0.21);
    assert!((m.cycle_time_s - (0.2 + m.braking_time_s)).abs() < 1e-12);
    // Mid-stroke start, extend: the rod ends beyond 400 mm by its travel.
    assert!(m.final_position_m > 0.4 + 0.1 && m.final_position_m < 0.8);
}

#[test]
fn a_switch_off_position_never_reached_is_a_physical_failure_naming_the_position() {
    // A load far above what the pump can push (6.3 MPa × S1 = 7.9 kN) drives the rod back.
    let mut p = with(&[("initial_position", "100mm"), ("load_force", "20kN")]);
    p.params.switch_off_position = Some(0.6);
    let e = simulate(&p, &Options::default()).unwrap_err();
    assert!(e.is_physical(), "{e}");
    let SimError::SwitchOffNotReached {
        position_m,
        reached_m,
        ..
    } = e
    else {
        panic!("{e}")
    };
    assert_eq!(position_m, 0.6);
    assert!((reached_m - 0.1).abs() < 1e-3, "reached {reached_m}");
}

#[test]
fn a_rule_switches_off_early_by_its_lead_at_the_measured_speed() {
    let p = with(&[("initial_position", "100mm")]);
    let speed = 0.7919; // the steady speed of the default design
                        // A lead of 5 mm at the steady speed, from a table whose lead grows with speed.
    let rule = SwitchOffRule::new(0.6, vec![0.5, 1.0], vec![3.0e-3, 5.0e-3], "rule").unwrap();
    let lead = rule.lead(speed);
    assert!((lead - (3e-3 + 4e-3 * (speed - 0.5))).abs() < 1e-12);
    let sim = simulate_with(&p, &KEEP, Some(&rule)).unwrap();
    let y = sim.state_at(sim.metrics.switch_off_time_s).unwrap();
    let v = y[V];
    assert!(
        (y[X] - (0.6 - rule.lead(v))).abs() < 1e-8,
        "switched off at x = {}, v = {v}: expected 0.6 m - lead {}",
        y[X],
        rule.lead(v)
    );
    // Same as the plain position trigger at that position.
    let mut q = p.clone();
    q.params.switch_off_position = Some(y[X]);
    let plain = simulate(&q, &Options::default()).unwrap();
    assert!((plain.metrics.final_position_m - sim.metrics.final_position_m).abs() < 1e-6);
}

#[test]
fn a_rule_table_must_be_monotone_and_in_range() {
    let bad = [
        (vec![0.5, 1.0], vec![5e-3, 4e-3], "not monotone"),
        (vec![1.0, 0.5], vec![4e-3, 5e-3], "increase strictly"),
        (vec![0.5], vec![-1e-3], ">= 0"),
        (vec![0.5, 1.0], vec![1e-3], "as many"),
    ];
    for (speeds, leads, why) in bad {
        let e = SwitchOffRule::new(0.6, speeds, leads, "rule.table").unwrap_err();
        assert!(e.to_string().contains(why), "{e}");
        assert!(e.to_string().contains("rule.table"), "{e}");
    }
}

#[test]
fn cli_switch_off_at_reports_the_new_metrics_in_every_format() {
    let v = json_of(&[
        "simulate",
        "--switch-off-at",
        "600mm",
        "--set",
        "initial_position=100mm",
        "--format",
        "json",
    ]);
    let m = &v["metrics"];
    for k in ["switch_off_time_s", "final_position_m", "cycle_time_s"] {
        assert!(m[k].is_number(), "{k}: {v}");
    }
    assert!((m["final_position_m"].as_f64().unwrap() - 0.6).abs() < 1e-3);
    assert_eq!(v["inputs"]["switch_off_position_m"], 0.6);
    assert!(v["inputs"]["pulse_off_s"].is_null());
    let out = advisor()
        .args([
            "simulate",
            "--switch-off-at",
            "600mm",
            "--set",
            "initial_position=100mm",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for label in [
        "switch-off time",
        "final position",
        "cycle time",
        "at x = 600 mm",
    ] {
        assert!(text.contains(label), "{label}: {text}");
    }
    // Sweeps carry the columns.
    let out = advisor()
        .args([
            "sweep",
            "--mass",
            "17,57kg",
            "--set",
            "initial_position=100mm",
            "--set",
            "switch_off_position=600mm",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8_lossy(&out.stdout);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |k: &str| {
        header
            .iter()
            .position(|h| *h == k)
            .unwrap_or_else(|| panic!("{k}"))
    };
    let x: f64 = row[col("final_position_m")].parse().unwrap();
    assert!((x - 0.6).abs() < 1e-3, "{x}");
    let _ = row[col("cycle_time_s")].parse::<f64>().unwrap();
    let _ = row[col("switch_off_time_s")].parse::<f64>().unwrap();
}

#[test]
fn cli_bad_switch_off_input_exits_2_naming_the_flag() {
    for (args, needle) in [
        (
            vec![
                "simulate",
                "--switch-off-at",
                "600mm",
                "--pulse",
                "10ms,200ms",
            ],
            "--pulse and --switch-off-at",
        ),
        (
            vec![
                "simulate",
                "--switch-off-at",
                "600mm",
                "--set",
                "pulse_off=0.3",
            ],
            "--set pulse_off and --switch-off-at",
        ),
        (
            vec!["simulate", "--switch-off-at", "50mm"],
            "switch_off_position",
        ),
        (
            vec!["simulate", "--switch-off-at", "900mm"],
            "switch_off_position",
        ),
        (
            vec!["simulate", "--switch-off-at", "6kg"],
            "--switch-off-at",
        ),
    ] {
        advisor()
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicates::str::contains(needle));
    }
    // Never reached: a physical failure (exit 1) naming the position reached.
    advisor()
        .args([
            "simulate",
            "--switch-off-at",
            "600mm",
            "--set",
            "initial_position=100mm",
            "--set",
            "load_force=20kN",
        ])
        .assert()
        .code(1)
        .stderr(predicates::str::contains(
            "never reached the switch-off position",
        ))
        .stderr(predicates::str::contains("it got to x = 0.1"));
}

#[test]
fn a_problem_file_with_both_triggers_is_rejected() {
    let e = Problem::from_toml(
        "pulse_off = \"300 ms\"\nswitch_off_position = \"600 mm\"\ninitial_position = \"100 mm\"\n",
        "f.toml",
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("pulse_off, switch_off_position"),
        "{e}"
    );
    let ok = Problem::from_toml(
        "switch_off_position = \"600 mm\"\ninitial_position = \"100 mm\"\n",
        "f.toml",
    )
    .unwrap();
    // Written back without the unused pulse_off, it reads back equal.
    assert_eq!(Problem::from_toml(&ok.to_toml(), "again").unwrap(), ok);
}

// ---------------------------------------------------------------------------------------------
// advisor control, its files and simulate --rule
// ---------------------------------------------------------------------------------------------

const CONTROL: [&str; 9] = [
    "control",
    "--from",
    "100mm",
    "--target",
    "600mm",
    "--pmax",
    PAPER_PMAX,
    "--mass",
    "17kg..57kg",
];

/// The guide's `control` case (docs/control.md), run once per test process (four tests read
/// it): its rule file, block and CSV in a directory under the target's temporary directory, and
/// its JSON.
fn control_case() -> (&'static std::path::Path, &'static serde_json::Value) {
    static CASE: std::sync::OnceLock<(std::path::PathBuf, serde_json::Value)> =
        std::sync::OnceLock::new();
    let (dir, v) = CASE.get_or_init(|| {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("control-case");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (out, st, csv) = (
            dir.join("rule.json"),
            dir.join("rule.st"),
            dir.join("rule.csv"),
        );
        let mut args: Vec<&str> = CONTROL.to_vec();
        let (o, s) = (out.to_str().unwrap(), st.to_str().unwrap());
        args.extend(["--out", o, "--out-st", s, "--format", "json"]);
        let v = json_of(&args);
        let mut args: Vec<&str> = CONTROL.to_vec();
        args.extend(["--out", csv.to_str().unwrap()]);
        advisor().args(&args).assert().success();
        (dir, v)
    });
    (dir.as_path(), v)
}

fn rule_run(dir: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let rule = dir.join("rule.json");
    let mut args = vec![
        "simulate",
        "--rule",
        rule.to_str().unwrap(),
        "--format",
        "json",
    ];
    args.extend(extra);
    json_of(&args)
}

#[test]
#[ignore = "long: the guide's control search (shared by four tests) and a simulate --rule run per load, ~19 s (cargo test --test all -- --ignored)"]
fn control_answer_lands_every_load_within_tolerance_under_simulate_rule() {
    let (dir, v) = control_case();
    let res = &v["results"];
    assert_eq!(res["feasible"], true, "{v:#}");
    let tol = v["tolerance_m"].as_f64().unwrap();
    assert_eq!(tol, 0.5e-3);
    let pmax = 20.63e6;
    // The rule was proven for the default controller: a 1 ms task, switched by the scan.
    assert_eq!(v["controller"]["scan_time_s"], 1e-3, "{v:#}");
    assert_eq!(v["controller"]["switch_by"], "scan");
    // Five masses across the envelope, each simulated under the rule file at
    // eight offsets of the 1 ms scan, with the paper's and with realistic physics.
    for mass in ["17kg", "27kg", "37kg", "47kg", "57kg"] {
        for k in 0..8 {
            let offset = format!("{}ms", k as f64 / 8.0);
            for physics in ["paper", "realistic"] {
                let args = [
                    "--mass",
                    mass,
                    "--scan-offset",
                    &offset,
                    "--physics",
                    physics,
                ];
                let r = rule_run(dir, &args);
                let m = &r["metrics"];
                let x = m["final_position_m"].as_f64().unwrap();
                let what = format!("{mass}, offset {offset}, {physics}");
                assert!((x - 0.6).abs() <= tol, "{what}: final {x} m");
                assert!(
                    m["peak_pressure_pa"].as_f64().unwrap() <= pmax,
                    "{what}: {m}"
                );
                assert_eq!(r["rule"]["inside_envelope"], true, "{what}: {r:#}");
                assert_eq!(r["rule"]["within_tolerance"], true, "{what}");
                assert_eq!(r["rule"]["controller"]["scan_offset_s"], k as f64 / 8e3);
                assert_eq!(r["inputs"]["initial_position_m"], 0.1);
            }
        }
    }
    // The control answer's own figures are those runs.
    let worst = res["worst_error_m"].as_f64().unwrap();
    assert!(worst <= tol && worst > 0.0);
    assert!((res["tolerance_margin_m"].as_f64().unwrap() - (tol - worst)).abs() < 1e-15);
    assert!(res["worst_cycle_time_s"].as_f64().unwrap() > 0.5 / 1.3);
    assert_eq!(res["points"].as_array().unwrap().len(), 5);
}

#[test]
#[ignore = "long: the guide's control search and its real-oil runs, ~10 s (cargo test --test all -- --ignored)"]
fn control_answer_passes_the_real_oil_check_unless_waived() {
    // The contract of control: "peak <= pmax (and the realistic check, as in optimize)". Without the
    // check the multi-start search's answer (opening 0.98 mm) has a peak of 30.4 MPa at 57 kg
    // with realistic physics (pmax 20.63 MPa).
    let (dir, v) = control_case();
    let pmax = 20.63e6;
    let res = &v["results"];
    assert!(
        res["realistic_check"].as_str().unwrap().starts_with("on: "),
        "{res:#}"
    );
    for p in res["points"].as_array().unwrap() {
        let real = p["realistic_peak_pressure_pa"].as_f64().unwrap();
        assert!(real <= pmax, "{p}");
        // The landing holds with real oil too, at every offset.
        let r = &p["realistic"];
        for k in ["error_min_m", "error_max_m"] {
            assert!(r[k].as_f64().unwrap().abs() <= 0.5e-3, "{p}");
        }
        assert!(r["offsets"].as_u64().unwrap() >= 170, "{p}");
    }
    // simulate --rule's real-oil warning quotes the peak of the same switch-off with realistic
    // physics: that of `--physics realistic` for the same command, within 0.5 %.
    for mass in ["17kg", "57kg"] {
        for offset in ["0ms", "0.6ms"] {
            let paper = rule_run(dir, &["--mass", mass, "--scan-offset", offset]);
            let real = rule_run(
                dir,
                &[
                    "--mass",
                    mass,
                    "--scan-offset",
                    offset,
                    "--physics",
                    "realistic",
                ],
            );
            let peak = real["metrics"]["peak_pressure_pa"].as_f64().unwrap();
            let verdict = paper["rule"]["realistic"]["peak_pressure_pa"]
                .as_f64()
                .unwrap();
            assert!(
                (verdict - peak).abs() <= 5e-3 * peak,
                "{mass} {offset}: {verdict} vs {peak}"
            );
            let e = real["metrics"]["final_position_m"].as_f64().unwrap() - 0.6;
            let ve = paper["rule"]["realistic"]["error_m"].as_f64().unwrap();
            assert!((e - ve).abs() < 1e-9, "{mass} {offset}: {ve} vs {e}");
            let warned = paper["warnings"]
                .as_array()
                .unwrap()
                .iter()
                .filter_map(|w| w.as_str())
                .find(|w| w.contains("with realistic physics"));
            if let Some(w) = warned {
                let quoted = format!("{:.2} MPa instead", peak / 1e6);
                assert!(w.contains(&quoted), "{mass} {offset}: {w} vs {peak}");
            }
        }
    }
    for mass in ["17kg", "57kg"] {
        let r = rule_run(dir, &["--mass", mass, "--physics", "realistic"]);
        let peak = r["metrics"]["peak_pressure_pa"].as_f64().unwrap();
        assert!(peak <= pmax, "{mass}: realistic peak {peak} Pa");
    }
    // Waived, the output says so and no realistic peak is reported.
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend([
        "--free",
        "opening,response_time",
        "--allow-cavitation",
        "--format",
        "json",
    ]);
    let v = json_of(&args);
    let res = &v["results"];
    assert!(res["realistic_check"]
        .as_str()
        .unwrap()
        .starts_with("waived"));
    assert!(res["points"][0]["realistic_peak_pressure_pa"].is_null());
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend(["--free", "opening,response_time", "--allow-cavitation"]);
    let out = advisor().args(&args).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout)
        .contains("real-oil check: waived (--allow-cavitation)"));
}

#[test]
#[ignore = "long: a control search over the uncertainty box, ~9 s (cargo test --test all -- --ignored)"]
fn control_holds_at_every_corner_of_the_uncertainty_box() {
    // The contract of control: `[--uncertain ...]`, the envelope of optimize. The pump pressure moves
    // the steady speed, so the rule needs a table of more than one speed, and every point is
    // checked at the nominal pressure and at both ends.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rule.json");
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend([
        "--uncertain",
        "pump_pressure=±5%",
        "--free",
        "opening,response_time",
        "--scan-time",
        "0",
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let v = json_of(&args);
    let res = &v["results"];
    assert_eq!(res["feasible"], true, "{v:#}");
    let points = res["points"].as_array().unwrap();
    // (3 design masses + 2 between) × (nominal + 2 corners).
    assert_eq!(points.len(), 15);
    let mut pressures: Vec<f64> = points
        .iter()
        .map(|p| p["parameters"]["pump_pressure"].as_f64().unwrap())
        .collect();
    pressures.sort_by(f64::total_cmp);
    pressures.dedup();
    assert_eq!(pressures.len(), 3, "{pressures:?}");
    assert!((pressures[0] - 0.95 * 6.3e6).abs() < 1.0 && (pressures[2] - 1.05 * 6.3e6).abs() < 1.0);
    for p in points {
        assert!(p["error_m"].as_f64().unwrap().abs() <= 0.5e-3, "{p}");
    }
    assert!(
        v["rules"][0]["speeds_m_s"].as_array().unwrap().len() > 1,
        "{v:#}"
    );
    // The low-pressure corner re-simulated by hand under the rule file.
    let r = rule_run(
        dir.path(),
        &["--mass", "57kg", "--set", "pump_pressure=5.985MPa"],
    );
    let x = r["metrics"]["final_position_m"].as_f64().unwrap();
    assert!((x - 0.6).abs() <= 0.5e-3, "{x}");
    // The rule file records the box: a pressure inside it is inside the envelope, one outside
    // it is reported as outside, naming the box.
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let b = &file["envelope"]["uncertain"]["pump_pressure"];
    assert!((b[0].as_f64().unwrap() - 5.985e6).abs() < 1.0, "{file:#}");
    assert!((b[1].as_f64().unwrap() - 6.615e6).abs() < 1.0, "{file:#}");
    assert_eq!(r["rule"]["inside_envelope"], true, "{r:#}");
    let outside = ["--mass", "57kg", "--set", "pump_pressure=5.5MPa"];
    let rule = dir.path().join("rule.json");
    let mut args = vec!["simulate", "--rule", rule.to_str().unwrap()];
    args.extend(outside);
    let (code, r) = rule_answer(&args);
    assert_eq!(code, 1, "{r:#}");
    assert_eq!(r["rule"]["inside_envelope"], false, "{r:#}");
    let o = advisor().args(&args).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("OUTSIDE what the rule was proven for: pump_pressure 5.5 MPa below the proven 5.985 MPa .. 6.615 MPa"),
        "{text}"
    );
    // A bad box names the flag.
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend(["--uncertain", "pump_pressure=5%"]);
    advisor()
        .args(&args)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--uncertain"));
    // A box beyond the parameter's range names the flag and the parameter once.
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend(["--uncertain", "pump_pressure=±500%"]);
    advisor()
        .args(&args)
        .assert()
        .code(2)
        .stderr(predicates::str::contains(
            "error: --uncertain pump_pressure: -25.2 MPa..37.8 MPa is out of range",
        ));
}

#[test]
#[ignore = "long: two control searches, ~11 s (cargo test --test all -- --ignored)"]
fn a_looser_tolerance_never_gives_a_slower_answer() {
    // Every design that lands within 0.25 mm lands within 0.5 mm and 1 mm at the same cycle
    // time, so the optimum can only get faster as the tolerance grows. The compass search from
    // the baseline alone found 0.570 s at 0.25 mm but 0.621 s at 0.5 mm on this problem (it
    // stalled on the oblique tolerance edge of the feasible wedge; no real-oil check then); the
    // multi-start search finds 0.626 / 0.568 / 0.489 s with the check. Two free variables keep
    // it to a few seconds.
    let mut worst = Vec::new();
    for tol in ["0.25mm", "0.5mm", "1mm"] {
        let mut args: Vec<&str> = CONTROL.to_vec();
        args.extend([
            "--free",
            "opening,response_time",
            "--tolerance",
            tol,
            "--format",
            "json",
        ]);
        let v = json_of(&args);
        assert_eq!(v["results"]["feasible"], true, "{tol}: {v:#}");
        worst.push((tol, v["results"]["worst_cycle_time_s"].as_f64().unwrap()));
    }
    for w in worst.windows(2) {
        assert!(w[1].1 <= w[0].1, "slower at a looser tolerance: {worst:?}");
    }
}

#[test]
#[ignore = "long: reads the guide's control search (~16 s when it runs first) (cargo test --test all -- --ignored)"]
fn loads_outside_the_envelope_are_reported_as_outside_it() {
    let (dir, _) = control_case();
    let rule = dir.join("rule.json");
    for (mass, words) in [
        ("12kg", "mass 12 kg below the proven 17 kg .. 57 kg"),
        ("70kg", "mass 70 kg above the proven 17 kg .. 57 kg"),
    ] {
        let (code, r) =
            rule_answer(&["simulate", "--rule", rule.to_str().unwrap(), "--mass", mass]);
        assert_eq!(code, 1, "{mass}: {r:#}");
        assert_eq!(r["rule"]["inside_envelope"], false, "{mass}: {r:#}");
        advisor()
            .args(["simulate", "--rule", rule.to_str().unwrap(), "--mass", mass])
            .assert()
            .code(1)
            .stdout(predicates::str::contains(format!(
                "OUTSIDE what the rule was proven for: {words}"
            )))
            .stderr(predicates::str::contains(words));
    }
    // A load inside is not; a target other than the proven one is.
    let r = rule_run(dir, &["--mass", "40kg"]);
    assert_eq!(r["rule"]["inside_envelope"], true);
    let (code, r) = rule_answer(&[
        "simulate",
        "--rule",
        rule.to_str().unwrap(),
        "--mass",
        "40kg",
        "--target",
        "550mm",
    ]);
    assert_eq!(code, 1);
    assert_eq!(r["rule"]["target_m"], 0.55);
    assert_eq!(r["rule"]["outside"][0]["kind"], "target", "{r:#}");
}

#[test]
#[ignore = "long: reads the guide's control search (~16 s when it runs first) (cargo test --test all -- --ignored)"]
fn control_writes_structured_text_and_csv_with_the_rule() {
    let (dir, v) = control_case();
    let st = std::fs::read_to_string(dir.join("rule.st")).unwrap();
    for needle in [
        "FUNCTION_BLOCK FB_AdvisorStopOnTarget",
        "VAR_INPUT",
        "Position_mm : REAL",
        "Speed_mm_s : REAL",
        "Target_mm : REAL",
        "Execute : BOOL",
        "Valve : INT",
        "extend table",
        "physics paper and realistic",
        "called every 1.000 ms",
        "END_FUNCTION_BLOCK",
    ] {
        assert!(st.contains(needle), "{needle} missing:\n{st}");
    }
    // The table's lead is in the block, in mm, and the block parses.
    let lead_mm = v["rules"][0]["leads_m"][0].as_f64().unwrap() * 1e3;
    assert!(st.contains(&format!("{lead_mm:.4}")), "{lead_mm}\n{st}");
    Block::parse(&st).unwrap_or_else(|e| panic!("{e}\n{st}"));
    // Every IF/FOR is closed.
    for (open, close) in [("IF ", "END_IF;"), ("FOR ", "END_FOR;")] {
        let opens = st
            .lines()
            .filter(|l| l.trim_start().starts_with(open))
            .count();
        assert_eq!(opens, st.matches(close).count(), "{open}\n{st}");
    }
    let csv = std::fs::read_to_string(dir.join("rule.csv")).unwrap();
    assert!(csv.starts_with("kind,direction,mass_kg,speed_m_s,lead_m,"));
    for kind in ["design,", "rule,extend,", "point,extend,17,"] {
        assert!(csv.contains(kind), "{kind}\n{csv}");
    }
}

#[test]
fn control_bad_input_exits_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let with = |from: &str, target: &str, extra: &[&str]| {
        let mut a = vec![
            "control",
            "--from",
            from,
            "--target",
            target,
            "--pmax",
            PAPER_PMAX,
            "--mass",
            "17kg..57kg",
        ];
        a.extend(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    for (args, needle) in [
        (with("100mm", "900mm", &[]), "--target"),
        (
            with("100mm", "600mm", &["--direction", "retract"]),
            "behind the start",
        ),
        (
            with("100mm", "600mm", &["--tolerance", "0mm"]),
            "--tolerance",
        ),
        (
            with("100mm", "600mm", &["--tolerance", "-1mm"]),
            "--tolerance",
        ),
        (with("-5mm", "600mm", &[]), "--from"),
        (with("100mm", "600kg", &[]), "--target"),
    ] {
        advisor()
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicates::str::contains(needle));
    }
    // Rule files: a table that is not monotone, a key with another unit, leads in mm.
    let good = hand_rule();
    let table = |v: &mut serde_json::Value| v["rules"][0].as_object_mut().unwrap().clone();
    type Edit<'s> = (Box<dyn Fn(&mut serde_json::Value)>, &'s str);
    let edits: Vec<Edit> = vec![
        (
            Box::new(|v| v["rules"][0]["leads_m"] = serde_json::json!([0.002, 0.001])),
            "not monotone",
        ),
        (
            Box::new(move |v| {
                let mut t = table(v);
                let leads = t.remove("leads_m").unwrap();
                t.insert("leads_mm".into(), leads);
                v["rules"][0] = serde_json::Value::Object(t);
            }),
            "leads_mm",
        ),
        (
            Box::new(|v| v["rules"][0]["leads_m"] = serde_json::json!([1.0, 2.0])),
            "in m?",
        ),
        (
            Box::new(|v| v["rules"][0]["speeds_m_s"] = serde_json::json!([700, 800])),
            "in m/s?",
        ),
    ];
    for (edit, needle) in edits {
        let mut v = good.clone();
        edit(&mut v);
        let path = dir.path().join("bad.json");
        std::fs::write(&path, v.to_string()).unwrap();
        let flag = format!("--rule {}", path.display());
        advisor()
            .args(["simulate", "--rule", path.to_str().unwrap()])
            .assert()
            .code(2)
            .stderr(predicates::str::contains(needle))
            .stderr(predicates::str::contains(flag));
    }
    let path = dir.path().join("good.json");
    std::fs::write(&path, good.to_string()).unwrap();
    advisor()
        .args([
            "simulate",
            "--rule",
            path.to_str().unwrap(),
            "--target",
            "900mm",
        ])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--target"));
    // The hand-made table does not land within the tolerance: a run that does not meet its
    // rule exits 1 and says how far it landed.
    advisor()
        .args(["simulate", "--rule", path.to_str().unwrap()])
        .assert()
        .code(1)
        .stderr(predicates::str::contains("outside the ±0.500 mm tolerance"));
}

/// A sealed rule file for the paper's problem with a hand-made table (the move 100 -> 600 mm
/// over 17..57 kg, a 1 ms scan), as JSON: what the key checks edit.
fn hand_rule() -> serde_json::Value {
    let base = Problem::default();
    let file = RuleFile {
        advisor_rule_version: RULE_FILE_VERSION,
        problem: FileProblem::of(&base, "paper.toml"),
        design: FileDesign {
            opening_m: 0.3e-3,
            response_time_s: 0.0,
            throttle_a_m2: None,
            throttle_b_m2: None,
            relief_pressure_pa: None,
            throttle_a_box_top_m2: None,
            throttle_b_box_top_m2: None,
        },
        from_m: 0.1,
        target_m: 0.6,
        target_range_m: None,
        tolerance_m: 0.5e-3,
        pmax_pa: 20.63e6,
        envelope: FileEnvelope {
            mass_min_kg: 17.0,
            mass_max_kg: 57.0,
            directions: vec![Direction::Extend],
            uncertain: Default::default(),
        },
        controller: FileController::of(&timing(1e-3, 0.0, SwitchBy::Scan)),
        proof: FileProof {
            physics: vec!["paper".into()],
            scan_offsets: 8,
            worst_error_m: 0.4e-3,
            feasible: true,
            worst_cycle_time_s: 0.8,
            stroke_m: base.params.stroke,
            stroke_margin_m: 0.016,
            stop_speed_m_s: base.params.stop_speed,
        },
        rules: vec![FileRule {
            direction: Direction::Extend,
            target_m: 0.6,
            speeds_m_s: vec![0.7, 0.8],
            leads_m: vec![0.001, 0.002],
        }],
        seal: Default::default(),
    }
    .sealed();
    serde_json::to_value(&file).unwrap()
}

/// `optimize --objective cycle-time` on the guide's move: `control`'s flags.
/// The ideal controller (`--scan-time 0`): its answer is checked against plain
/// `--switch-off-at` runs, which switch at the exact crossing.
fn cycle_time_args(format: &'static str) -> Vec<&'static str> {
    let mut args = vec!["optimize", "--objective", "cycle-time"];
    args.extend(&CONTROL[1..]);
    args.extend(["--scan-time", "0", "--format", format]);
    args
}

#[test]
#[ignore = "long: a cycle-time search and its re-simulation at every load, ~20 s (cargo test --test all -- --ignored)"]
fn cycle_time_answer_re_simulated_at_its_constant_lead_lands_within_tolerance() {
    let v = json_of(&cycle_time_args("json"));
    assert_eq!(v["objective"], "cycle-time");
    let res = &v["results"];
    assert_eq!(res["feasible"], true, "{v:#}");
    // One lead, and the rule is that lead alone (one table point).
    let leads = v["constant_leads"].as_array().unwrap();
    assert_eq!(leads.len(), 1);
    assert_eq!(leads[0]["direction"], "extend");
    let lead = leads[0]["lead_m"].as_f64().unwrap();
    assert_eq!(v["rules"][0]["leads_m"].as_array().unwrap().len(), 1);
    assert_eq!(v["rules"][0]["leads_m"][0].as_f64().unwrap(), lead);
    assert!(lead > 0.0 && lead < 0.5, "{lead}");
    // By hand: the design, started at 100 mm and switched off at 600 mm - lead, with plain
    // `simulate --switch-off-at` (no rule file), at five loads across the envelope.
    let d = &v["design"];
    let area = |k: &str| {
        d[k].as_f64()
            .map_or("none".to_string(), |a| format!("{a}m2"))
    };
    let (tol, pmax) = (0.5e-3, 20.63e6);
    // The worst cycle time over the five loads of the design with its opening scaled by
    // `scale`, the same lead; at scale 1 each run must land and keep the peak.
    let by_hand = |scale: f64| -> f64 {
        let mut worst = 0.0f64;
        for mass in ["17kg", "27kg", "37kg", "47kg", "57kg"] {
            let (opening, response) = (
                format!("{}m", scale * d["opening_m"].as_f64().unwrap()),
                format!("{}s", d["response_time_s"].as_f64().unwrap()),
            );
            let (ta, tb, off) = (
                area("throttle_a_m2"),
                area("throttle_b_m2"),
                format!("{}m", 0.6 - lead),
            );
            let r = json_of(&[
                "simulate",
                "--mass",
                mass,
                "--opening",
                &opening,
                "--response-time",
                &response,
                "--throttle-a",
                &ta,
                "--throttle-b",
                &tb,
                "--set",
                "initial_position=100mm",
                "--switch-off-at",
                &off,
                "--format",
                "json",
            ]);
            let m = &r["metrics"];
            if scale == 1.0 {
                let x = m["final_position_m"].as_f64().unwrap();
                assert!((x - 0.6).abs() <= tol, "{mass}: final {x} m");
                assert!(m["peak_pressure_pa"].as_f64().unwrap() <= pmax, "{mass}");
            }
            worst = worst.max(m["cycle_time_s"].as_f64().unwrap());
        }
        worst
    };
    let worst = by_hand(1.0);
    // The answer's worst cycle time is that of those runs (the ends of the envelope are among
    // them and set it), to the solver's tolerance: the answer's runs locate the switch-off by
    // the rule's event (distance to go = lead), these by the position event (measured 1.4e-6).
    let answer = res["worst_cycle_time_s"].as_f64().unwrap();
    assert!(
        (answer - worst).abs() <= 1e-5 * worst,
        "{answer} vs {worst}"
    );
    // The objective's own fragility: the
    // design's worst cycle time, and its ±1 % neighbours under the same constant lead. By hand,
    // the opening 1 % narrower and 1 % wider (two of those neighbours) run within the
    // neighbourhood's range.
    let f = &res["fragility"];
    let (c0, hi, spread) = (
        f["cycle_time_s"].as_f64().unwrap(),
        f["worst_cycle_time_s"].as_f64().unwrap(),
        f["cycle_time_spread_s"].as_f64().unwrap(),
    );
    assert!((c0 - answer).abs() <= 1e-9 * answer, "{f} vs {answer}");
    assert!(hi >= c0 && spread >= hi - c0 && spread < 0.1 * c0, "{f}");
    let n = f["neighbours"].as_u64().unwrap();
    assert!(n >= 4 && n.is_multiple_of(2) && f["failed"] == 0, "{f}");
    assert!(f["worst_error_m"].as_f64().unwrap() > 0.0, "{f}");
    for scale in [0.99, 1.01] {
        let c = by_hand(scale);
        assert!(
            c <= hi * (1.0 + 1e-5) && c >= (hi - spread) * (1.0 - 1e-5),
            "opening ×{scale}: {c} s outside the neighbourhood {f}"
        );
    }
    let text = res["fragility_text"].as_str().unwrap();
    assert!(
        text.starts_with("fragility (±1 % of each free variable")
            && text.contains(&format!("worst cycle time {c0:.4} s"))
            && text.contains(&format!("worst in the neighbourhood {hi:.4} s")),
        "{text}"
    );
    // The comparison hint is a command line that runs.
    let cmd = v["compare"]["command"].as_str().unwrap();
    assert!(
        cmd.starts_with("advisor control --from 100mm --target 600mm"),
        "{cmd}"
    );
    let mut words: Vec<&str> = cmd.split_whitespace().skip(1).collect();
    words.extend(["--format", "json"]);
    let c = json_of(&words);
    assert!(c["results"]["worst_cycle_time_s"].as_f64().unwrap() > 0.0);
    // The table says the same.
    advisor()
        .args(cycle_time_args("table"))
        .assert()
        .success()
        .stdout(predicates::str::contains("one constant lead per direction"))
        .stdout(predicates::str::contains(format!(
            "extend   {:.3} mm",
            lead * 1e3
        )))
        .stdout(predicates::str::contains("compare: `advisor control"))
        .stdout(predicates::str::contains(text));
}

#[test]
fn cycle_time_flags_and_the_other_objectives_do_not_mix() {
    for (args, needle) in [
        (
            vec!["optimize", "--pmax", PAPER_PMAX, "--from", "100mm"],
            "--from",
        ),
        (
            vec!["optimize", "--pmax", PAPER_PMAX, "--tolerance", "1mm"],
            "--tolerance",
        ),
        (
            vec![
                "optimize",
                "--objective",
                "cycle-time",
                "--pmax",
                PAPER_PMAX,
                "--target",
                "600mm",
            ],
            "--from and --target",
        ),
        (
            vec![
                "optimize",
                "--objective",
                "cycle-time",
                "--pmax",
                PAPER_PMAX,
                "--from",
                "100mm",
                "--target",
                "600mm",
                "--speed",
                "1m/s",
            ],
            "--speed",
        ),
        (
            vec![
                "optimize",
                "--objective",
                "cycle-time",
                "--pmax",
                PAPER_PMAX,
                "--from",
                "100mm",
                "--target",
                "900mm",
            ],
            "--target",
        ),
        (
            vec!["report", "--objective", "cycle-time", "--pmax", PAPER_PMAX],
            "cycle-time",
        ),
        // A list of directions is an envelope's: one run takes one.
        (
            vec!["simulate", "--direction", "extend,retract"],
            "--direction",
        ),
        (vec!["simulate", "--direction", "up"], "not a direction"),
    ] {
        advisor()
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicates::str::contains(needle));
    }
}

#[test]
#[ignore = "long: a control search for both directions and its report (cargo test --test all -- --ignored)"]
fn control_report_has_every_section_and_figure() {
    use advisor::report::design::control_program::PROGRAM_SECTIONS;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    // Two free variables keep the report's four searches (its own and the tolerance figure's
    // three) to seconds.
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend([
        "--direction",
        "extend,retract",
        "--free",
        "opening,response_time",
        "--report",
        out.to_str().unwrap(),
    ]);
    let run = advisor().args(&args).assert().success();
    let text = String::from_utf8_lossy(&run.get_output().stdout).to_string();
    // The checks' table in order of direction, then mass (design points and the masses between
    // them interleaved).
    let masses = |dir: &str| -> Vec<f64> {
        text.lines()
            .filter_map(|l| l.trim_start().strip_prefix(dir))
            .filter_map(|l| l.split_whitespace().next())
            .filter_map(|m| m.trim_end_matches('*').parse().ok())
            .collect()
    };
    for dir in ["extend ", "retract "] {
        let m = masses(dir);
        assert!(
            m.len() >= 3 && m.windows(2).all(|w| w[0] < w[1]),
            "{dir}{m:?}\n{text}"
        );
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for (i, heading) in PROGRAM_SECTIONS.iter().enumerate() {
        assert!(
            md.contains(&format!("## {}. {heading}", i + 1)),
            "{heading}\n{md}"
        );
        assert!(html.contains(heading), "{heading}");
    }
    let svg = |name: &str| {
        let s = std::fs::read_to_string(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            s.contains("<svg") && s.trim_end().ends_with("</svg>"),
            "{name}"
        );
        assert!(md.contains(&format!("]({name})")), "{name} not linked");
        crate::common::svg::assert_readable(name, &s);
        s
    };
    // The lightest and heaviest load in both directions, with the tolerance band.
    let landing = svg("landing.svg");
    for label in [
        "17 kg, extend",
        "57 kg, extend",
        "17 kg, retract",
        "57 kg, retract",
        "+0.5 mm",
    ] {
        assert!(landing.contains(label), "{label}");
    }
    assert!(svg("rule.svg").contains("envelope points, retract"));
    let error = svg("error-across-loads.svg");
    assert!(error.contains("lightest load") && error.contains("heaviest load"));
    assert!(svg("cycle-time-tolerance.svg").contains("tolerance asked"));
    let offsets = svg("landing-offsets.svg");
    for label in [
        "17 kg, extend, paper physics",
        "57 kg, retract, realistic physics",
    ] {
        assert!(offsets.contains(label), "{label}");
    }
    // The error table goes beyond the envelope on both sides; the tolerance table has the
    // tolerance asked and three more.
    assert!(md.contains("| outside |") && md.contains("| inside |"));
    let tolerance_rows = md
        .lines()
        .skip_while(|l| !l.contains("| tolerance | worst cycle time"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .count();
    assert_eq!(tolerance_rows, 4, "{md}");
    assert!(md.contains("| 0.500 mm |"));
}

// ---------------------------------------------------------------------------------------------
// The Structured Text block: an independent parser, and its logic run against the kernel.
// ---------------------------------------------------------------------------------------------

use crate::common::st;

use advisor::control::rule_file::{
    FileController, FileDesign, FileEnvelope, FileProblem, FileProof, FileRule, RuleFile,
    RULE_FILE_VERSION,
};
use advisor::control::{self, ControlSpec, RuleKind};
use advisor::cosim::{CosimInput, Stepper};
use advisor::optimize::{Design, DesignSpace};
use advisor::problem::Direction;
use advisor::simulate::{simulate_controlled, Controller, SwitchBy};
use st::{Block, Val};

/// A rule file for the move 100 -> 600 mm over 17..57 kg, made with the library (the landings
/// of one design at the centred delay of `timing`, fitted): what `control` writes, without
/// its search.
fn test_rule(timing: Controller, directions: &[Direction]) -> (Problem, RuleFile) {
    let base = Problem::default();
    let spec = ControlSpec {
        from_m: 0.1,
        targets_m: vec![0.6],
        pmax_pa: 20.63e6,
        masses_kg: vec![17.0, 57.0],
        directions: directions.to_vec(),
        tolerance_m: 0.5e-3,
        stroke_margin_m: 0.02,
        space: DesignSpace { vars: vec![] },
        rule: RuleKind::SpeedTable,
        max_evaluations: 1,
        realistic_check: false,
        uncertain: vec![],
        timing,
        proof: control::Proof::default(),
    };
    let design = Design {
        opening_m: 0.35e-3,
        response_time_s: 4.1e-3,
        ..Design::of(&base)
    };
    let e = control::reland(&base, &spec, &design);
    assert!(e.failure.is_none(), "{:?}", e.failure);
    let proof = FileProof {
        physics: vec!["paper".into()],
        scan_offsets: 1,
        worst_error_m: e.worst_error_m(),
        feasible: true,
        worst_cycle_time_s: e.worst_cycle_time_s,
        stroke_m: base.params.stroke,
        stroke_margin_m: spec.stroke_margin_m,
        stop_speed_m_s: base.params.stop_speed,
    };
    let file = RuleFile::new(&base, "paper.toml", &spec, &design, &e.rules, proof);
    (base, file)
}

fn timing(scan_s: f64, delay_s: f64, switch_by: SwitchBy) -> Controller {
    Controller {
        scan_time_s: scan_s,
        io_delay_s: delay_s,
        scan_offset_s: 0.0,
        switch_by,
    }
}

#[test]
fn every_generated_block_passes_an_independent_iec_61131_parser() {
    for switch_by in [SwitchBy::Scan, SwitchBy::Compare] {
        for dirs in [
            vec![Direction::Extend],
            vec![Direction::Extend, Direction::Retract],
        ] {
            let (_, file) = test_rule(timing(1e-3, 0.0, switch_by), &dirs);
            let text = control::st::structured_text(&file);
            let b = Block::parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert_eq!(b.name, control::st::BLOCK_NAME);
            for name in [
                "Execute",
                "Stop",
                "Target_mm",
                "Position_mm",
                "Speed_mm_s",
                "ScanTime_ms",
                "MoveTimeout_s",
                "Valve",
                "Busy",
                "Done",
                "InPosition",
                "CommandAborted",
                "Error",
                "ErrorID",
            ] {
                assert!(b.has(name), "{name} missing:\n{text}");
            }
            let compare = switch_by == SwitchBy::Compare;
            assert_eq!(b.has("ComparePosition_mm"), compare);
            assert_eq!(b.has("CompareEnable"), compare);
            // Every code of the header is set somewhere, and the header lists every code set.
            let set: std::collections::BTreeSet<u16> = text
                .match_indices("ErrorID := ")
                .filter_map(|(i, _)| {
                    text[i + 11..]
                        .split(';')
                        .next()
                        .and_then(|n| n.trim().parse().ok())
                })
                .filter(|&n| n != 0)
                .collect();
            let mut listed: std::collections::BTreeSet<u16> = Default::default();
            for (code, what) in control::st::ERROR_CODES {
                if text.contains(&format!("     {code} {what}")) {
                    listed.insert(code);
                }
            }
            // Code 1 (no table) only exists where a direction has none.
            let mut expected: std::collections::BTreeSet<u16> = listed.clone();
            if dirs.len() == 2 {
                expected.remove(&1);
            }
            assert_eq!(set, expected, "{text}");
            // The proof is in the header.
            for needle in [
                "loads 17.0 kg .. 57.0 kg",
                "tolerance +/-0.500 mm",
                "called every 1.000 ms",
                "I/O delay 0.000 ms",
                "physics paper",
            ] {
                assert!(text.contains(needle), "{needle}\n{text}");
            }
        }
    }
}

#[test]
fn a_broken_block_fails_the_parser_test() {
    let (_, file) = test_rule(timing(1e-3, 0.0, SwitchBy::Scan), &[Direction::Extend]);
    let text = control::st::structured_text(&file);
    Block::parse(&text).unwrap();
    let last_end_if = text.rfind("END_IF;").unwrap();
    let breaks: Vec<(&str, String)> = vec![
        (
            "an IF without END_IF",
            format!("{}{}", &text[..last_end_if], &text[last_end_if + 7..]),
        ),
        (
            "an undeclared variable",
            text.replacen("Quiet_s := 0.0;", "Quiet := 0.0;", 1),
        ),
        (
            "a REAL into an INT",
            text.replacen("Valve := 0;", "Valve := 0.0;", 1),
        ),
        (
            "an integer literal into a REAL",
            text.replacen("Elapsed_s := 0.0;", "Elapsed_s := 0;", 1),
        ),
        (
            "an assignment to an input",
            text.replacen("ExecutePrev := Execute;", "Execute := FALSE;", 1),
        ),
        (
            "a missing semicolon",
            text.replacen("Busy := TRUE; State := 1;", "Busy := TRUE State := 1;", 1),
        ),
        (
            "no END_FUNCTION_BLOCK",
            text.replace("END_FUNCTION_BLOCK", ""),
        ),
    ];
    for (what, broken) in breaks {
        assert_ne!(broken, text, "{what}: the mutation did not apply");
        assert!(Block::parse(&broken).is_err(), "{what} passed:\n{broken}");
    }
}

/// Run the block `text` as a PLC would against the co-simulation stepper: a call at every
/// scan instant from `t_on − D` on (so the valve, D after the block's first output, rises at
/// `t_on`), the valve command `D` after each call, a compare output (when the block has one)
/// that centres the valve `D` after the exact crossing. The time the valve went to centre,
/// the final position at `end_s`, and the block's outputs at the end.
fn run_block(
    p: &Problem,
    text: &str,
    t: &Controller,
    target_m: f64,
    end_s: f64,
) -> (f64, f64, Block) {
    let mut b = Block::parse(text).unwrap();
    let (scan, delay) = (t.scan_time_s, t.io_delay_s);
    let t_on = p.params.pulse_on;
    let start = t_on - delay;
    let mut stepper = Stepper::new(p, 0.0).unwrap();
    let hold = |stepper: &mut Stepper, u: f64, until: f64| {
        if until > stepper.time() {
            let input = CosimInput {
                spool_command: u,
                external_force_n: 0.0,
            };
            stepper.advance(input, until).unwrap();
        }
    };
    hold(&mut stepper, 0.0, start);
    let (mut applied, mut off_at) = (0.0, f64::NAN);
    let mut hardware_off: Option<f64> = None;
    for k in 0.. {
        let tk = start + k as f64 * scan;
        if tk > end_s {
            break;
        }
        let y = *stepper.state();
        b.set("Execute", Val::Bool(true));
        b.set("Target_mm", Val::Real(target_m * 1e3));
        b.set("Position_mm", Val::Real(y[X] * 1e3));
        b.set("Speed_mm_s", Val::Real(y[V] * 1e3));
        b.set("ScanTime_ms", Val::Real(scan * 1e3));
        b.call();
        let mut commanded = b.get("Valve").int() as f64;
        let next = tk + scan;
        // The compare output: armed by this call, it fires at the exact crossing.
        if hardware_off.is_none() && b.has("CompareEnable") && b.get("CompareEnable").bool() {
            let xc = b.get("ComparePosition_mm").real() * 1e-3;
            let s = if target_m > y[X] { 1.0 } else { -1.0 };
            if s * (y[X] - xc) >= 0.0 {
                hardware_off = Some(tk);
            } else {
                let mut probe = stepper.clone();
                let mut found = None;
                probe
                    .advance_observed(
                        CosimInput {
                            spool_command: applied,
                            external_force_n: 0.0,
                        },
                        next,
                        |step| {
                            if found.is_none() && s * (step.y1[X] - xc) >= 0.0 {
                                let (c, n) = step.component(X).crossings(xc);
                                found = Some(if n > 0 { c[0] } else { step.t1 });
                            }
                        },
                    )
                    .unwrap();
                hardware_off = found;
            }
        }
        if let Some(t_hw) = hardware_off {
            commanded = 0.0;
            if off_at.is_nan() && t_hw + delay < next + delay {
                // The valve follows the compare output D after the crossing.
                hold(&mut stepper, applied, t_hw + delay);
                applied = 0.0;
                off_at = t_hw + delay;
            }
        }
        // The block's command reaches the valve D after the call.
        hold(&mut stepper, applied, (tk + delay).min(next));
        if applied != 0.0 && commanded == 0.0 && off_at.is_nan() {
            off_at = tk + delay;
        }
        applied = commanded;
        hold(&mut stepper, applied, next);
    }
    (off_at, stepper.state()[X], b)
}

#[test]
fn the_block_run_at_the_scan_instants_lands_where_the_kernel_says() {
    // (scan, delay): the block's first call at t_on − D puts the kernel's scan offset at
    // (−D) mod T: 0 without a delay, 0.37 ms with a 0.63 ms delay.
    for switch_by in [SwitchBy::Scan, SwitchBy::Compare] {
        for (scan, delay) in [(1e-3, 0.0), (1e-3, 0.63e-3)] {
            let t = timing(scan, delay, switch_by);
            let (base, file) = test_rule(t, &[Direction::Extend]);
            let text = control::st::structured_text(&file);
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("rule.json");
            std::fs::write(&path, serde_json::to_string(&file).unwrap()).unwrap();
            let offset = (scan - delay) % scan;
            for mass in [17.0, 57.0] {
                let (mut p, target) = file.apply(&base, Direction::Extend).unwrap();
                p.params.mass = mass;
                let rule = file.rule(Direction::Extend).unwrap();
                let c = Controller {
                    scan_offset_s: offset,
                    ..t
                };
                let kernel = simulate_controlled(&p, &Options::default(), Some(&rule), &c).unwrap();
                let m = &kernel.metrics;
                let (off, x, b) = run_block(&p, &text, &t, target, kernel.end_time_s);
                let what = format!("{switch_by:?}, D {delay} s, {mass} kg");
                // By scan the valve centres at the same call; by compare at the crossing of a
                // position the block computes from its table's literals, which round the leads
                // to 0.1 um (0.05 um of travel at the rod's speed).
                let dt = match switch_by {
                    SwitchBy::Scan => 1e-9,
                    SwitchBy::Compare => 0.05e-6 / m.switch_off_speed_m_s.abs() + 1e-9,
                };
                assert!(
                    (off - m.switch_off_time_s).abs() < dt,
                    "{what}: the block centred the valve at {off} s, the kernel at {} s",
                    m.switch_off_time_s
                );
                assert!(
                    (x - m.final_position_m).abs() < 1e-6,
                    "{what}: block {x} m, kernel {} m",
                    m.final_position_m
                );
                // The block settled and says it is in position (the kernel lands within).
                assert!(
                    (m.final_position_m - target).abs() <= file.tolerance_m,
                    "{what}"
                );
                assert!(!b.get("Busy").bool(), "{what}: still busy");
                assert!(b.get("Done").bool() && b.get("InPosition").bool(), "{what}");
                assert_eq!(b.get("ErrorID").int(), 0, "{what}");
                // simulate --rule of the same file at the same offset says the same.
                let mass_arg = format!("{mass}kg");
                let offset_arg = format!("{}ms", offset * 1e3);
                let v = json_of(&[
                    "simulate",
                    "--rule",
                    path.to_str().unwrap(),
                    "--mass",
                    &mass_arg,
                    "--scan-offset",
                    &offset_arg,
                    "--format",
                    "json",
                ]);
                let cli = v["metrics"]["final_position_m"].as_f64().unwrap();
                assert!(
                    (cli - x).abs() < 1e-6,
                    "{what}: simulate --rule {cli} m, block {x} m"
                );
            }
        }
    }
}

#[test]
fn the_block_refuses_what_it_cannot_do_and_stops_on_stop() {
    let (_, file) = test_rule(timing(1e-3, 0.0, SwitchBy::Scan), &[Direction::Extend]);
    let text = control::st::structured_text(&file);
    let call = |inputs: &[(&str, Val)]| {
        let mut b = Block::parse(&text).unwrap();
        let base = [
            ("Execute", Val::Bool(true)),
            ("Target_mm", Val::Real(600.0)),
            ("Position_mm", Val::Real(100.0)),
            ("Speed_mm_s", Val::Real(0.0)),
            ("ScanTime_ms", Val::Real(1.0)),
        ];
        for (n, v) in base.iter().chain(inputs) {
            b.set(n, *v);
        }
        b.call();
        b
    };
    let code = |inputs: &[(&str, Val)]| call(inputs).get("ErrorID").int();
    assert_eq!(code(&[]), 0);
    assert_eq!(call(&[]).get("Valve").int(), 1);
    assert_eq!(
        code(&[("Position_mm", Val::Real(700.0))]),
        1,
        "retract: no table"
    );
    assert_eq!(
        code(&[("Target_mm", Val::Real(990.0))]),
        2,
        "beyond the stroke margin"
    );
    assert_eq!(
        code(&[("Position_mm", Val::Real(599.0))]),
        3,
        "shorter than the lead"
    );
    assert_eq!(code(&[("ScanTime_ms", Val::Real(2.0))]), 5, "a slower task");
    let b = call(&[("Position_mm", Val::Real(599.8))]);
    assert!(
        b.get("Done").bool() && !b.get("Busy").bool(),
        "already in position"
    );
    // Stop centres the valve and aborts; a timeout ends a move that never gets there.
    let mut b = call(&[]);
    b.set("Stop", Val::Bool(true));
    b.call();
    assert_eq!(b.get("Valve").int(), 0);
    assert!(b.get("CommandAborted").bool() && !b.get("Busy").bool());
    let mut b = call(&[("MoveTimeout_s", Val::Real(0.01))]);
    for _ in 0..20 {
        b.call();
    }
    assert_eq!(b.get("ErrorID").int(), 4);
    assert_eq!(b.get("Valve").int(), 0);
    assert!(b.get("Error").bool() && !b.get("Busy").bool());
}

/// A block of the 100 -> 600 mm rule at rest at 100 mm, its inputs set (Execute FALSE).
fn block_at_rest() -> Block {
    let (_, file) = test_rule(timing(1e-3, 0.0, SwitchBy::Scan), &[Direction::Extend]);
    let mut b = Block::parse(&control::st::structured_text(&file)).unwrap();
    for (n, v) in [
        ("Target_mm", Val::Real(600.0)),
        ("Position_mm", Val::Real(100.0)),
        ("Speed_mm_s", Val::Real(0.0)),
        ("ScanTime_ms", Val::Real(1.0)),
    ] {
        b.set(n, v);
    }
    b.call();
    b
}

/// Drive `b`'s move to its end: the rod at the switch point, then at rest on target, calls
/// until the block is no longer busy; the calls made.
fn settle(b: &mut Block) -> usize {
    b.set("Position_mm", Val::Real(599.9));
    b.set("Speed_mm_s", Val::Real(0.0));
    for k in 1..10_000 {
        b.call();
        if !b.get("Busy").bool() {
            return k;
        }
    }
    panic!("the block never settled");
}

#[test]
fn the_block_resets_its_outputs_as_plcopen_says() {
    let ends =
        |b: &Block| ["Done", "InPosition", "Error", "CommandAborted"].map(|n| b.get(n).bool());
    // Execute held through the move: Done holds until Execute falls, then every end output
    // is reset in that call.
    let mut b = block_at_rest();
    b.set("Execute", Val::Bool(true));
    b.call();
    assert!(b.get("Busy").bool() && b.get("Valve").int() == 1);
    settle(&mut b);
    assert_eq!(ends(&b), [true, true, false, false]);
    for _ in 0..5 {
        b.call();
        assert!(b.get("Done").bool(), "Done holds while Execute is TRUE");
    }
    b.set("Execute", Val::Bool(false));
    b.call();
    assert_eq!(
        ends(&b),
        [false, false, false, false],
        "reset by the falling edge"
    );
    // Execute dropped during the move: the move goes on, and Done is set for exactly one call.
    let mut b = block_at_rest();
    b.set("Execute", Val::Bool(true));
    b.call();
    b.set("Execute", Val::Bool(false));
    b.call();
    assert!(
        b.get("Busy").bool(),
        "a falling edge does not stop the move"
    );
    settle(&mut b);
    assert!(b.get("Done").bool(), "set in the call the move ended");
    b.call();
    assert!(
        !b.get("Done").bool() && !b.get("InPosition").bool(),
        "and reset in the next"
    );
    // An error at the start holds while Execute is TRUE and is reset by its falling edge; so is
    // CommandAborted after a Stop.
    let mut b = block_at_rest();
    b.set("Target_mm", Val::Real(500.0));
    b.set("Execute", Val::Bool(true));
    b.call();
    assert_eq!(b.get("ErrorID").int(), 7);
    b.call();
    assert!(b.get("Error").bool() && b.get("ErrorID").int() == 7);
    b.set("Execute", Val::Bool(false));
    b.call();
    assert!(!b.get("Error").bool() && b.get("ErrorID").int() == 0);
    let mut b = block_at_rest();
    b.set("Execute", Val::Bool(true));
    b.call();
    b.set("Stop", Val::Bool(true));
    b.call();
    assert!(b.get("CommandAborted").bool() && b.get("Valve").int() == 0);
    b.set("Stop", Val::Bool(false));
    b.call();
    assert!(b.get("CommandAborted").bool(), "held while Execute is TRUE");
    b.set("Execute", Val::Bool(false));
    b.call();
    assert!(!b.get("CommandAborted").bool());
}

#[test]
fn a_rising_edge_of_execute_while_busy_stops_the_move_with_an_error() {
    let mut b = block_at_rest();
    b.set("Execute", Val::Bool(true));
    b.call();
    b.set("Position_mm", Val::Real(300.0));
    b.set("Speed_mm_s", Val::Real(800.0));
    b.set("Execute", Val::Bool(false));
    b.call();
    assert!(b.get("Busy").bool() && b.get("Valve").int() == 1);
    b.set("Execute", Val::Bool(true));
    b.call();
    assert_eq!(b.get("Valve").int(), 0, "the valve is centred at once");
    assert!(!b.get("Busy").bool() && b.get("Error").bool());
    assert_eq!(b.get("ErrorID").int(), 8);
    // No new move starts from the same edge; the next rising edge starts one.
    b.call();
    assert_eq!(b.get("Valve").int(), 0);
    b.set("Execute", Val::Bool(false));
    b.call();
    assert!(!b.get("Error").bool());
    b.set("Position_mm", Val::Real(100.0));
    b.set("Speed_mm_s", Val::Real(0.0));
    b.set("Execute", Val::Bool(true));
    b.call();
    assert!(b.get("Busy").bool() && b.get("Valve").int() == 1 && b.get("ErrorID").int() == 0);
}

#[test]
fn the_block_accepts_the_proven_targets_only() {
    let start = |target: f64, position: f64| {
        let mut b = block_at_rest();
        b.set("Position_mm", Val::Real(position));
        b.set("Target_mm", Val::Real(target));
        b.set("Execute", Val::Bool(true));
        b.call();
        (b.get("ErrorID").int(), b.get("Busy").bool())
    };
    assert_eq!(start(600.0, 100.0), (0, true));
    // Within the REAL rounding of the proven target, it is that target.
    assert_eq!(start(600.0005, 100.0), (0, true));
    for target in [80.0, 420.0, 599.99, 600.01] {
        assert_eq!(start(target, 50.0), (7, false), "{target} mm");
    }
    // The header says which targets are proven.
    let (_, file) = test_rule(timing(1e-3, 0.0, SwitchBy::Scan), &[Direction::Extend]);
    let text = control::st::structured_text(&file);
    assert!(text.contains("EXT_TARGET_MM : REAL := 600.0000;"), "{text}");
    assert!(text.contains("     7 target not proven"), "{text}");
}

#[test]
fn short_moves_and_tolerances_outside_the_range_exit_2_with_what_works() {
    let run = |args: &[&str]| advisor().args(args).output().unwrap();
    // Moves too short to land: exit 2 naming the shortest move, never a panic.
    for target in ["100.001mm", "100.01mm", "100.1mm"] {
        for cmd in [&["control"][..], &["optimize", "--objective", "cycle-time"]] {
            let mut args = cmd.to_vec();
            args.extend(["--pmax", PAPER_PMAX, "--from", "100mm", "--target", target]);
            args.extend(["--mass", "37kg"]);
            let o = run(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains("--target") && err.contains("the shortest move"),
                "{err}"
            );
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    // At a tolerance that allows so short a move, the physical limit speaks: the rod travels
    // further than the move even switched off at once.
    // (An instant spool and the smallest opening of the space travel 0.054 mm.)
    let o = run(&[
        "control",
        "--pmax",
        PAPER_PMAX,
        "--from",
        "100mm",
        "--target",
        "100.03mm",
        "--tolerance",
        "0.01mm",
        "--mass",
        "37kg",
        "--free",
        "opening",
        "--set",
        "response_time=0ms",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("shorter than a rule can land")
            && err.contains("the shortest move that can work is"),
        "{err}"
    );
    // Below the solver's resolution of the final position: refused with the smallest allowed.
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend(["--tolerance", "1e-9mm"]);
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--tolerance")
            && err.contains("resolution")
            && err.contains("allowed 0.01 mm"),
        "{err}"
    );
    // 1 m: more than half the move, refused by control as by the rule file.
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend(["--tolerance", "1m"]);
    assert_eq!(run(&args).status.code(), Some(2));
    // Timing flags out of range name the flag.
    for (flag, value) in [
        ("--scan-time", "-1ms"),
        ("--scan-time", "2s"),
        ("--io-delay", "5s"),
    ] {
        let mut args: Vec<&str> = CONTROL.to_vec();
        args.extend([flag, value]);
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(err.contains(flag), "{flag}: {err}");
    }
    // The timing of a run without a triggered switch-off means nothing: refused.
    let o = run(&["simulate", "--scan-time", "1ms"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--switch-off-at"));
}

#[test]
fn the_solver_resolves_the_final_position_to_the_resolution_the_tolerance_floor_assumes() {
    // The smallest tolerance is 100 times FINAL_POSITION_RESOLUTION_M: the final position
    // changes by less than that from rtol 1e-6 to 1e-10 (the guide's case: 0.35 mm
    // opening, 4.1 ms response, switched at 597.3 mm, both physics, both ends of the loads).
    let mut worst = 0.0f64;
    for physics in ["paper", "realistic"] {
        for mass in ["17kg", "57kg"] {
            let final_at = |rtol: &str| {
                let p = with(&[
                    ("physics", physics),
                    ("mass", mass),
                    ("opening", "0.35mm"),
                    ("response_time", "4.1ms"),
                    ("initial_position", "100mm"),
                    ("switch_off_position", "597.3mm"),
                    ("rtol", rtol),
                ]);
                simulate(&p, &Options::default())
                    .unwrap()
                    .metrics
                    .final_position_m
            };
            worst = worst.max((final_at("1e-6") - final_at("1e-10")).abs());
        }
    }
    assert!(worst < control::FINAL_POSITION_RESOLUTION_M, "{worst}");
    assert!(worst > 0.0);
    assert_eq!(
        control::min_tolerance_m(1e-6),
        100.0 * control::FINAL_POSITION_RESOLUTION_M
    );
}

/// `simulate ARGS --format json` of a rule's run: its exit status and JSON (a run that does
/// not meet its rule exits 1 with its output).
fn rule_answer(args: &[&str]) -> (i32, serde_json::Value) {
    let mut all = args.to_vec();
    all.extend(["--format", "json"]);
    let o = advisor().args(&all).output().unwrap();
    let code = o.status.code().unwrap_or(-1);
    assert!(
        code == 0 || code == 1,
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (code, serde_json::from_slice(&o.stdout).expect("valid JSON"))
}

#[test]
fn rule_files_whose_keys_disagree_exit_2_naming_the_key() {
    use serde_json::json;
    let dir = tempfile::tempdir().unwrap();
    let good = hand_rule();
    let table = good["rules"][0].clone();
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let edits: Vec<(Edit, &str)> = vec![
        (
            Box::new(move |v| v["rules"] = json!([table.clone(), table.clone()])),
            "rules",
        ),
        (
            Box::new(|v| v["rules"][0]["target_m"] = json!(0.55)),
            "rules[0].target_m",
        ),
        (Box::new(|v| v["pmax_pa"] = json!(0)), "pmax_pa"),
        (Box::new(|v| v["pmax_pa"] = json!(-1e6)), "pmax_pa"),
        (
            Box::new(|v| v["envelope"]["mass_min_kg"] = json!(-17)),
            "envelope.mass_min_kg",
        ),
        (
            Box::new(|v| v["envelope"]["mass_max_kg"] = json!(7)),
            "envelope.mass_min_kg",
        ),
        (Box::new(|v| v["tolerance_m"] = json!(1)), "tolerance_m"),
        (Box::new(|v| v["tolerance_m"] = json!(1e-12)), "tolerance_m"),
        (
            Box::new(|v| v["controller"]["scan_time_s"] = json!(-0.001)),
            "controller.scan_time_s",
        ),
        (
            Box::new(|v| v["controller"]["switch_by"] = json!("cam")),
            "not a rule file",
        ),
        (
            Box::new(|v| v["problem"]["parameters"]["stroke"] = json!(-1)),
            "problem.stroke",
        ),
        (
            Box::new(|v| v["proof"]["stroke_m"] = json!(100)),
            "proof.stroke_m",
        ),
    ];
    for (edit, key) in edits {
        let mut v = good.clone();
        edit(&mut v);
        let path = dir.path().join("bad.json");
        std::fs::write(&path, v.to_string()).unwrap();
        let o = advisor()
            .args(["simulate", "--rule", path.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(
            err.contains(&format!("--rule {}: {key}", path.display())) || err.contains(key),
            "{key}: {err}"
        );
    }
    // The good file runs, with its controller (and flags on top of it); a controller other
    // than the proven one is outside what was proven, said in words.
    let path = dir.path().join("good.json");
    std::fs::write(&path, good.to_string()).unwrap();
    let rule = path.to_str().unwrap();
    let (_, v) = rule_answer(&["simulate", "--rule", rule]);
    assert_eq!(v["rule"]["controller"]["scan_time_s"], 1e-3);
    assert_eq!(
        v["rule"]["rule_fingerprint"],
        good["problem"]["fingerprint"]
    );
    assert_eq!(v["rule"]["run_fingerprint"], good["problem"]["fingerprint"]);
    let (code, v) = rule_answer(&[
        "simulate",
        "--rule",
        rule,
        "--scan-time",
        "0.5ms",
        "--scan-offset",
        "0.2ms",
        "--switch-by",
        "compare",
    ]);
    assert_eq!(code, 1);
    assert_eq!(v["rule"]["controller"]["scan_time_s"], 0.5e-3);
    assert_eq!(v["rule"]["controller"]["scan_offset_s"], 0.2e-3);
    assert_eq!(v["rule"]["controller"]["switch_by"], "compare");
    let kinds: Vec<&str> = v["rule"]["outside"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["switch_by"], "{v:#}");
    let o = advisor()
        .args(["simulate", "--rule", rule, "--scan-offset", "1ms"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--scan-offset"));
}

#[test]
fn outputs_naming_one_file_or_one_unwritable_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let same = dir.path().join("rule.json");
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend([
        "--out",
        same.to_str().unwrap(),
        "--out-st",
        same.to_str().unwrap(),
    ]);
    let t0 = std::time::Instant::now();
    let o = advisor().args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--out") && err.contains("--out-st") && err.contains("same file"),
        "{err}"
    );
    assert!(
        t0.elapsed().as_secs_f64() < 5.0,
        "refused only after the search"
    );
    assert!(!same.exists());
    // --out-st into a folder that does not exist: --out is not written either.
    let out = dir.path().join("rule2.json");
    let st = dir.path().join("missing").join("rule.st");
    let mut args: Vec<&str> = CONTROL.to_vec();
    args.extend(["--free", "opening,response_time", "--scan-time", "0"]);
    args.extend([
        "--out",
        out.to_str().unwrap(),
        "--out-st",
        st.to_str().unwrap(),
    ]);
    let o = advisor().args(&args).output().unwrap();
    assert!(!o.status.success());
    assert!(!out.exists() && !st.exists());
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
#[ignore = "long: four control searches, ~15 s (cargo test --test all -- --ignored)"]
fn a_faster_task_or_compare_switching_gives_a_faster_answer() {
    // At 1 ms the scan's spread (|v|·T, 0.84 mm at 0.84 m/s) is most of
    // the ±0.5 mm tolerance, so the answer runs slower than at 0.1 ms; a compare output
    // switches at the position itself and does not spread with the scan.
    // Two free variables (the throttles stay open) keep the four searches to a few seconds.
    let at = |extra: &[&str]| {
        let mut args: Vec<&str> = CONTROL.to_vec();
        args.extend(extra);
        args.extend(["--free", "opening,response_time", "--format", "json"]);
        json_of(&args)
    };
    let v1 = &at(&["--scan-time", "1ms"]);
    let fast = at(&["--scan-time", "0.1ms"]);
    let compare = at(&["--scan-time", "1ms", "--switch-by", "compare"]);
    let cycle = |v: &serde_json::Value| v["results"]["worst_cycle_time_s"].as_f64().unwrap();
    for v in [v1, &fast, &compare] {
        assert_eq!(v["results"]["feasible"], true, "{v:#}");
    }
    assert!(
        cycle(&fast) < cycle(v1),
        "{} vs {}",
        cycle(&fast),
        cycle(v1)
    );
    assert!(
        cycle(&compare) < cycle(v1),
        "{} vs {}",
        cycle(&compare),
        cycle(v1)
    );
    // The output says what binds: the tolerance at this scan time at 1 ms.
    let active = v1["results"]["active_limits"].as_array().unwrap();
    assert!(
        active
            .iter()
            .any(|a| a.as_str().unwrap().contains("at this scan time")),
        "{active:?}"
    );
    assert_eq!(compare["controller"]["switch_by"], "compare");
    // ... and warns that the task period forces the speed down, with the speed and cycle time
    // of the answer and those compare switching gives.
    let r = &v1["results"];
    let forced = format!(
        "the 1 ms task period forces the speed down: at {:.4} m/s (worst cycle time {:.4} s)",
        r["limits"]["speed_m_s"].as_f64().unwrap(),
        cycle(v1)
    );
    let warnings: Vec<&str> = r["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    let w = warnings
        .iter()
        .find(|w| w.starts_with(&forced))
        .unwrap_or_else(|| panic!("{forced} in {warnings:?}"));
    let alt = &r["compare_alternative"];
    assert!(
        w.contains(&format!(
            "finds {:.4} m/s and a worst cycle time of {:.4} s",
            alt["speed_m_s"].as_f64().unwrap(),
            alt["worst_cycle_time_s"].as_f64().unwrap()
        )),
        "{w}"
    );
    // The alternative is the compare search of the same move on its budget (60 evaluations,
    // `ALTERNATIVE_EVALUATIONS`, which stop it here), started from the answer's pressure edge
    // (found once for both): the same answer as that search on its own.
    assert_eq!(alt["evaluations"], 60);
    let budget = "60";
    let own = at(&[
        "--scan-time",
        "1ms",
        "--switch-by",
        "compare",
        "--max-evaluations",
        budget,
    ]);
    let own = &own["results"];
    assert_eq!(alt["worst_cycle_time_s"], own["worst_cycle_time_s"]);
    assert_eq!(alt["speed_m_s"], own["limits"]["speed_m_s"]);
    assert_eq!(alt["simulations"], own["simulations"]);
    // The offsets are fine enough: neighbouring landings within 1 % of the tolerance (their
    // number follows the speed: 95 at this design's, at least 170 at the default answer's).
    for p in v1["results"]["points"].as_array().unwrap() {
        assert!(
            p["largest_gap_m"].as_f64().unwrap() <= 0.01 * 0.5e-3 + 1e-12,
            "{p}"
        );
        assert!(p["offsets"].as_u64().unwrap() >= 50, "{p}");
    }
}

/// The proof that follows the scan (each offset's run branched from one approach per point and
/// physics) and the exhaustive one (every offset from the start) give the same proof: the same
/// landings at every offset, point and physics, the same verdict and counts, on a short search
/// of the guide's move; the branched one shares an approach per point and physics. The bounded
/// one agrees with them within the landing's step between neighbouring offsets.
#[test]
#[ignore = "long: two short control searches, every offset proven both ways, ~10 s (cargo test --test all -- --ignored)"]
fn the_branched_proof_is_the_exhaustive_one() {
    let run = |proof: &str| {
        let mut args: Vec<&str> = CONTROL.to_vec();
        args.extend([
            "--max-evaluations",
            "4",
            "--format",
            "json",
            "--proof",
            proof,
        ]);
        json_of(&args)
    };
    let (b, e) = (run("branched"), run("exhaustive"));
    let (rb, re) = (&b["results"], &e["results"]);
    assert!(
        rb["points"].as_array().is_some_and(|p| !p.is_empty()),
        "{b:#}"
    );
    for key in [
        "points",
        "worst_error_m",
        "feasible",
        "offsets",
        "simulations",
    ] {
        assert_eq!(rb[key], re[key], "{key}");
    }
    let (sb, se) = (&rb["simulations_by_step"], &re["simulations_by_step"]);
    assert_eq!(sb["proof"], se["proof"]);
    assert_eq!(se["proof_approaches"], 0);
    // Points × physics (5 points, paper and realistic), at least once each.
    let approaches = sb["proof_approaches"].as_u64().unwrap();
    assert!(approaches >= 10, "{sb}");
    assert!(approaches * 8 < sb["proof"].as_u64().unwrap(), "{sb}");
    // The bounded proof (the default) runs a few offsets and bounds the rest: the same design
    // and verdict, the worst landing within 0.01 mm of the exhaustive proof's, every point's
    // extremes within its largest step between neighbouring offsets of the exhaustive ones, in
    // a fraction of the runs.
    let d = run("bounded");
    let rd = &d["results"];
    assert_eq!(d["design"], e["design"]);
    assert_eq!(rd["feasible"], re["feasible"]);
    let worst = |r: &serde_json::Value| r["worst_error_m"].as_f64().unwrap();
    assert!(
        (worst(rd) - worst(re)).abs() <= 1e-5,
        "{} {}",
        worst(rd),
        worst(re)
    );
    let points = |r: &serde_json::Value| r["points"].as_array().unwrap().clone();
    for (pd, pe) in points(rd).iter().zip(points(re).iter()) {
        assert_eq!(pd["mass_kg"], pe["mass_kg"]);
        for (od, oe) in [(pd, pe), (&pd["realistic"], &pe["realistic"])] {
            let f = |o: &serde_json::Value, k: &str| o[k].as_f64().unwrap();
            let step = f(od, "largest_gap_m").max(f(oe, "largest_gap_m"));
            for k in ["error_min_m", "error_max_m"] {
                assert!((f(od, k) - f(oe, k)).abs() <= step, "{k}: {od} {oe}");
            }
            assert!(f(od, "bound_m") <= 0.01 * 0.5e-3, "{od}");
            assert!(f(od, "simulated") * 4.0 < f(od, "offsets"), "{od}");
        }
    }
    let proof = |r: &serde_json::Value| r["simulations_by_step"]["proof"].as_u64().unwrap();
    assert!(4 * proof(rd) < proof(re), "{} {}", proof(rd), proof(re));
}
