//! The optimizer against brute force, its reproducibility, and the `optimize` CLI contract.

use crate::common::{simulations_by_step, PAPER_PMAX};
use advisor::optimize::{evaluate, optimize, Design, DesignSpace, Settings, Var};
use advisor::problem::Problem;
use advisor::progress::{Observer, Phase};
use assert_cmd::Command;

fn p47() -> Problem {
    let mut p = Problem::default();
    p.set_text("mass", "47kg").unwrap();
    p
}

#[test]
fn baseline_reproduces_the_papers_reading_of_fig6() {
    // Paper: at 20.63 MPa and 47 kg the speed must stay under 1.015 m/s.
    let r = optimize(
        &p47(),
        &Settings {
            samples_per_var: 4,
            local_starts: 1,
            ..Settings::new(20.63e6)
        },
        &mut (),
    )
    .unwrap();
    let b = r.baseline.unwrap().metrics().unwrap();
    assert!(
        (b.steady_speed_m_s - 1.015).abs() < 0.005,
        "{}",
        b.steady_speed_m_s
    );
    assert!(b.peak_pressure_pa <= 20.63e6 && b.peak_pressure_pa > 20.5e6);
    // The requirement is the steady speed of the largest opening (no response delay, no
    // throttles) whose peak stays within pmax and whose rod keeps 2 % of the stroke from the
    // ends, found here by a bisection of its own on plain simulations; the search's slack is
    // far below the bisection's resolution.
    let v = bisected_baseline_speed(
        &p47(),
        20.63e6,
        Settings::new(20.63e6).space.opening_bounds(),
    );
    assert!(
        (r.required_speed_m_s - v).abs() <= 1e-4 * v,
        "required {} m/s, the bisection's largest opening under pmax runs at {v} m/s",
        r.required_speed_m_s
    );
    assert!(r.required_speed_m_s < b.steady_speed_m_s);
}

/// The steady speed at the largest opening in `(lo, hi)` whose run stays within `pmax_pa`, keeps
/// 2 % of the stroke from either end and touches no end stop (response time 0, no throttles):
/// 40 halvings of the interval on direct simulations.
fn bisected_baseline_speed(base: &Problem, pmax_pa: f64, (mut lo, mut hi): (f64, f64)) -> f64 {
    let run = |opening: f64| {
        let mut p = base.clone();
        p.params.opening = opening;
        p.params.response_time = 0.0;
        p.params.throttle_a = None;
        p.params.throttle_b = None;
        advisor::simulate::simulate(&p, &advisor::simulate::Options::default())
            .ok()
            .map(|s| s.metrics)
    };
    let ok = |opening: f64| {
        run(opening).is_some_and(|m| {
            m.peak_pressure_pa <= pmax_pa
                && m.end_contact_time_s.is_none()
                && m.stroke_margin_m >= 0.02 * base.params.stroke
        })
    };
    assert!(
        ok(lo) && !ok(hi),
        "the limit lies inside the opening's bounds"
    );
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    run(lo).expect("the feasible end runs").steady_speed_m_s
}

#[test]
fn optimizer_is_no_worse_than_brute_force_on_a_reduced_problem() {
    // Reduced problem: opening and response time free, no throttles, speed >= 0.79 m/s.
    let base = p47();
    let pmax = 20.63e6;
    let space = DesignSpace {
        vars: vec![
            (Var::Opening, 0.3e-3, 0.5e-3),
            (Var::ResponseTime, 0.0, 0.05),
        ],
    };
    let s = Settings {
        speed_m_s: Some(0.79),
        space: space.clone(),
        ..Settings::new(pmax)
    };
    let r = optimize(&base, &s, &mut ()).unwrap();
    assert!(r.feasible);
    let best = r.best.metrics().unwrap();
    assert!(best.peak_pressure_pa <= pmax && best.steady_speed_m_s >= 0.79);
    // Brute force: 21 x 51 grid over the same box.
    let mut brute = f64::INFINITY;
    for i in 0..21 {
        for j in 0..51 {
            let d = Design {
                opening_m: 0.3e-3 + 0.2e-3 * i as f64 / 20.0,
                response_time_s: 0.05 * j as f64 / 50.0,
                throttle_a_m2: None,
                throttle_b_m2: None,
                relief_pressure_pa: None,
            };
            if let Some(m) = evaluate(&base, &d).metrics() {
                if m.peak_pressure_pa <= pmax && m.steady_speed_m_s >= 0.79 {
                    brute = brute.min(m.braking_time_s);
                }
            }
        }
    }
    assert!(
        best.braking_time_s <= 1.01 * brute,
        "optimizer {} vs brute force {}",
        best.braking_time_s,
        brute
    );
    // And it does what the paper says tuning t_sp buys: much less than the baseline.
    let b = r.baseline.unwrap().metrics().unwrap();
    assert!(best.braking_time_s < 0.7 * b.braking_time_s);
}

fn run_json(args: &[&str], threads: &str) -> (i32, serde_json::Value) {
    let out = Command::cargo_bin("advisor")
        .unwrap()
        .env("RAYON_NUM_THREADS", threads)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap(),
        serde_json::from_slice(&out.stdout).unwrap_or_default(),
    )
}

#[test]
fn default_command_json_contract_and_reproducibility() {
    let args = [
        "optimize", "--pmax", PAPER_PMAX, "--mass", "47", "--format", "json",
    ];
    let (code, v) = run_json(&args, "2");
    assert_eq!(code, 0);
    assert_eq!(v["feasible"], true);
    for k in [
        "opening_m",
        "response_time_s",
        "throttle_a_m2",
        "throttle_b_m2",
    ] {
        assert!(v["design"].get(k).is_some(), "design.{k}");
        assert!(
            v["baseline"]["design"].get(k).is_some(),
            "baseline.design.{k}"
        );
    }
    for k in ["braking_time_s", "peak_pressure_pa", "steady_speed_m_s"] {
        assert!(
            v["metrics"][k].is_number() && v["baseline"]["metrics"][k].is_number(),
            "{k}"
        );
    }
    assert!(v["required_speed_m_s"].as_f64().unwrap() > 1.0);
    assert!(v["evaluations"].as_u64().unwrap() > 50);
    assert!(v["metrics"]["peak_pressure_pa"].as_f64().unwrap() <= 20.63e6);
    assert!(v["frontier"].as_array().unwrap().len() >= 5);
    // Same seed, one thread or two: the same design bit for bit.
    let (_, w) = run_json(&args, "1");
    assert_eq!(v["design"], w["design"]);
    assert_eq!(v["metrics"], w["metrics"]);
}

#[test]
fn infeasible_limit_exits_1_with_the_closest_design() {
    let out = Command::cargo_bin("advisor")
        .unwrap()
        .args([
            "optimize", "--pmax", "1MPa", "--mass", "47", "--speed", "0.3m/s",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    // 1 MPa is below the 6.3 MPa supply the cylinder sees at every stall: the message says so.
    assert!(
        err.contains("no design meets the limits")
            && err.contains("the supply pressure at a stall")
            && err.contains("lower --set pump_pressure"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("closest"));
}

#[test]
fn bare_pmax_and_bad_free_exit_2() {
    let out = Command::cargo_bin("advisor")
        .unwrap()
        .args(["optimize", "--pmax", "20.63", "--mass", "47"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("did you mean 20.63MPa?"));
    let out = Command::cargo_bin("advisor")
        .unwrap()
        .args(["optimize", "--pmax", "20MPa", "--free", "opening,spring"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("spring"));
}

#[test]
fn out_of_range_requirements_exit_2_naming_the_flag_and_the_range() {
    for (flag, value, range) in [
        ("--pmax", "0MPa", "> 0 Pa"),
        ("--speed", "-1m/s", "> 0 m/s"),
        ("--tmax", "0s", "> 0 s"),
        ("--stroke-margin", "-1mm", ">= 0 m"),
    ] {
        let mut args = vec!["optimize", "--mass", "47"];
        if flag != "--pmax" {
            args.extend(["--pmax", "20MPa"]);
        }
        args.extend([flag, value]);
        let out = Command::cargo_bin("advisor")
            .unwrap()
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(flag) && err.contains(range), "{args:?}: {err}");
    }
}

/// The headline's simulations by step, pinned (solver statistics, as diffsol pins its own):
/// 112 in all, search 70, fragility 11 (one candidate dropped after its first variable's two
/// steps, its spread already above the least), frontier 25 (the five rows below the required speed, at
/// most 3 runs per free variable of the 2-variable subspace each), proof 6, for the recommended design
/// (0.4199 mm, 35.2 ms, 0.0688 s) with the other basin near twice the required speed listed and
/// every frontier row braking faster than the row above it. A change to the search that moves a
/// count moves this test: say in its note what it bought (`benches/before_after.sh`).
#[test]
fn the_headline_simulations_by_step_are_pinned() {
    let args = [
        "optimize", "--pmax", PAPER_PMAX, "--mass", "47", "--format", "json",
    ];
    let (code, v) = run_json(&args, "2");
    assert_eq!(code, 0);
    let sims = &v["simulations"];
    let by_step = simulations_by_step(&v);
    assert_eq!(by_step, [70, 11, 25, 6, 0], "{sims}");
    let bt = v["metrics"]["braking_time_s"].as_f64().unwrap();
    let spread = v["robustness"]["objective_spread"].as_f64().unwrap();
    assert!(
        (bt - 0.06877).abs() <= spread,
        "braking time {bt} s, spread {spread} s"
    );
    let opening = v["design"]["opening_m"].as_f64().unwrap();
    assert!(
        (opening - 0.4199e-3).abs() < 0.005e-3,
        "opening {opening} m"
    );
    // One point: every row is worst there.
    for row in v["frontier"].as_array().unwrap() {
        assert_eq!(
            row["braking_time_at"], v["envelope"]["worst"]["at"],
            "{row}"
        );
        assert_eq!(row["peak_pressure_at"]["mass_kg"], 47.0, "{row}");
    }
    let alt = v["alternatives"].as_array().unwrap();
    let mut speeds = alt
        .iter()
        .filter_map(|a| a["metrics"]["steady_speed_m_s"].as_f64());
    assert!(
        speeds.any(|s| (1.7..2.1).contains(&s)),
        "the second basin near 1.9 m/s is missing: {alt:?}"
    );
    // That basin's search stops at its start, where every run its models need next fails: the
    // answer says so rather than calling the design a local optimum, in the JSON and the table.
    assert_eq!(alt[0]["converged"], false, "{}", alt[0]);
    assert_eq!(
        alt[0]["stopped"], "its models' next points are failed runs",
        "{}",
        alt[0]
    );
    let (_, table, _) = crate::common::run_advisor(&args[..5]);
    let line = table
        .lines()
        .find(|l| l.contains("1.8779 m/s: braking time"))
        .unwrap_or_else(|| panic!("{table}"));
    assert!(
        line.contains("no limit active there; its search stopped before converging")
            && !line.contains("interior minimum")
            && !line.contains("limited by no limit"),
        "{line}"
    );
    let rows: Vec<f64> = v["frontier"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| r["braking_time_s"].as_f64())
        .collect();
    assert!(rows.windows(2).all(|w| w[0] < w[1]), "frontier {rows:?}");
    // The slowest row (half the required speed) at least as fast as a trust region's 0.0499 s
    // from the same start (12 runs, against the row search's 6).
    assert!(rows[0] < 0.0499, "frontier {rows:?}");
}

#[test]
fn settings_validate_rejects_what_the_search_cannot_use() {
    let ok = Settings::new(20e6);
    assert!(ok.validate().is_ok());
    let with = |f: &dyn Fn(&mut Settings)| {
        let mut s = ok.clone();
        f(&mut s);
        s
    };
    let bad: [(Settings, &str); 9] = [
        (with(&|s| s.initial_radius = 0.0), "initial_radius"),
        (with(&|s| s.initial_radius = 0.6), "initial_radius"),
        (with(&|s| s.min_step = 0.3), "min_step"),
        (with(&|s| s.min_step = 0.0), "min_step"),
        (with(&|s| s.samples_per_var = 0), "samples_per_var"),
        (
            with(&|s| s.max_local_iterations = 0),
            "max_local_iterations",
        ),
        (
            with(&|s| s.frontier_fractions = vec![0.5, 1.5]),
            "frontier_fractions",
        ),
        (
            with(&|s| s.space.vars = vec![(Var::ThrottleA, 0.0, 1e-4)]),
            "bounds of throttle_a",
        ),
        (
            with(&|s| s.space.vars = vec![(Var::Opening, 1e-4, f64::INFINITY)]),
            "bounds of opening",
        ),
    ];
    for (s, field) in bad {
        let e = s.validate().expect_err(field).to_string();
        assert!(
            e.contains(field) && e.contains("out of range"),
            "{field}: {e}"
        );
    }
    // optimize() refuses them too, as an input error (exit 2 in the CLI), before simulating.
    let s = Settings {
        initial_radius: f64::NAN,
        ..ok
    };
    let err = optimize(&Problem::default(), &s, &mut ()).unwrap_err();
    assert!(
        matches!(err, advisor::optimize::OptimizeError::Settings(_)) && err.is_input(),
        "{err}"
    );
}

#[test]
fn the_answer_and_the_frontier_stay_in_the_searched_box() {
    // The bisection runs (t_sp = 0, opening varied) are reused by the search; they must not
    // come back as the answer or on the frontier when they lie outside the box.
    let base = p47();
    let boxed = Settings {
        space: DesignSpace {
            vars: vec![
                (Var::Opening, 0.3e-3, 0.4e-3),
                (Var::ResponseTime, 0.045, 0.05),
            ],
        },
        ..Settings::new(20.63e6)
    };
    let fixed_opening = Settings {
        space: DesignSpace {
            vars: vec![(Var::ResponseTime, 0.0, 0.05)],
        },
        ..Settings::new(20.63e6)
    };
    for (s, name) in [(boxed, "t_sp 45-50 ms"), (fixed_opening, "opening fixed")] {
        let r = optimize(&base, &s, &mut ()).unwrap();
        let inside = |d: &Design| {
            let opening_ok = match s.space.bounds(Var::Opening) {
                Some((lo, hi)) => (lo..=hi).contains(&d.opening_m),
                None => d.opening_m == base.params.opening,
            };
            let (lo, hi) = s.space.bounds(Var::ResponseTime).unwrap();
            opening_ok && (lo..=hi).contains(&d.response_time_s)
        };
        assert!(inside(&r.best.design), "{name}: {:?}", r.best.design);
        // A frontier without a design would check nothing: these boxes each have some.
        let designs: Vec<&Design> = r
            .frontier
            .iter()
            .filter_map(|f| f.design.as_ref())
            .collect();
        assert!(!designs.is_empty(), "{name}: no frontier design to check");
        for d in designs {
            assert!(inside(d), "{name}: frontier {d:?}");
        }
    }
}

#[test]
fn without_a_baseline_the_count_still_includes_its_one_run() {
    // At 1 MPa even the smallest opening exceeds the limit: the bisection stops after one run.
    // With an explicit speed the search goes on, and that run is counted (and numbered) too.
    struct Count(Vec<usize>);
    impl Observer<advisor::optimize::Evaluation> for Count {
        fn progress(&mut self, _: Phase, _: usize, _: Option<usize>) {}
        fn finished(&mut self, n: usize, _: &advisor::optimize::Evaluation) {
            self.0.push(n);
        }
    }
    let s = Settings {
        speed_m_s: Some(0.1),
        samples_per_var: 4,
        ..Settings::new(1e6)
    };
    let mut seen = Count(Vec::new());
    let r = optimize(&p47(), &s, &mut seen).unwrap();
    assert!(r.baseline.is_none());
    assert_eq!(seen.0.first(), Some(&2));
    assert_eq!(seen.0.last(), Some(&r.evaluations));
    assert_eq!(r.evaluations, seen.0.len() + 1);
}

#[test]
fn the_table_shows_the_relief_setting_when_it_is_designed() {
    let run = |extra: &[&str]| {
        let mut args = vec!["optimize", "--pmax", PAPER_PMAX, "--mass", "47"];
        args.extend(extra);
        let out = Command::cargo_bin("advisor")
            .unwrap()
            .args(&args)
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}");
        String::from_utf8(out.stdout).unwrap()
    };
    let with = run(&["--free", "opening,response_time,relief_pressure"]);
    let row = with
        .lines()
        .find(|l| l.trim_start().starts_with("relief valves"))
        .unwrap_or_else(|| panic!("no relief row:\n{with}"));
    // Baseline without relief valves, the recommendation with a cracking pressure.
    assert!(row.contains("none") && row.contains("MPa"), "{row}");
    assert!(!run(&[]).contains("relief valves"));
}

#[test]
fn speed_objective_with_bounds_from_the_problem_file() {
    // Bounds from the `[optimize]` table, `--objective speed --tmax`.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    std::fs::write(
        &file,
        "mass = \"47 kg\"\n\n[optimize]\nopening = \"0.3mm,0.4mm\"\nresponse_time = \"10ms,40ms\"\n",
    )
    .unwrap();
    let out = Command::cargo_bin("advisor")
        .unwrap()
        .args(["optimize", "--problem"])
        .arg(&file)
        .args(["--pmax", PAPER_PMAX, "--free", "opening,response_time"])
        .args(["--objective", "speed", "--tmax", "0.1s", "--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["objective"], "speed");
    assert_eq!(v["tmax_s"], 0.1);
    assert_eq!(v["feasible"], true);
    let (d, m) = (&v["design"], &v["metrics"]);
    let t_sp = d["response_time_s"].as_f64().unwrap();
    assert!((0.01..=0.04).contains(&t_sp), "{t_sp}");
    // The steady speed grows with the opening, and the limits leave room at the top of the box
    // (braking ~0.07 s, peak ~2.6 MPa): the fastest design is at the upper bound, and the one
    // recommended (the least fragile in speed of those within 1 % of the fastest) next to it.
    let opening = d["opening_m"].as_f64().unwrap();
    assert!((0.99 * 0.4e-3..=0.4e-3).contains(&opening), "{opening}");
    assert!(m["braking_time_s"].as_f64().unwrap() <= 0.1);
    assert!(m["peak_pressure_pa"].as_f64().unwrap() <= 20.63e6);
}

/// On the press the other basin's search stops on entering the speed band of a better design
/// found before it: the answer says so in a reader's words, not the search's own.
#[test]
fn an_alternative_whose_search_entered_a_better_band_says_so_in_words() {
    let args = [
        "optimize",
        "--problem",
        "problems/press.toml",
        "--pmax",
        "25MPa",
        "--mass",
        "80kg..160kg",
        "--format",
        "json",
    ];
    let (code, v) = run_json(&args, "2");
    assert_eq!(code, 0);
    let alt = &v["alternatives"][0];
    assert_eq!(alt["converged"], false, "{alt}");
    assert_eq!(
        alt["stopped"], "it entered the speed band of a better design found before it",
        "{alt}"
    );
}
