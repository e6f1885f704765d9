//! Messages about bad or doubtful input, through the real binary: out-of-range
//! values shown distinct from their bound, unit hints that land in range, notes for values far
//! outside the paper's range, overlong input cut in every echo, hyphen values and flag names,
//! and problem-file errors that name the key and the line for every TOML shape.

use crate::common;
use common::*;

use std::io::Write;
use std::process::Output;

fn run(args: &[&str]) -> Output {
    advisor().args(args).output().expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `args` exit with `code`, stderr containing every needle and no panic; returns stderr.
fn expect(args: &[&str], code: i32, needles: &[&str]) -> String {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{n}' not in: {err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    err
}

/// The `did you mean X?` of a message.
fn hint_of(err: &str) -> Option<&str> {
    let rest = err.split("did you mean ").nth(1)?;
    rest.split('?').next()
}

#[test]
fn out_of_range_value_is_shown_distinct_from_its_bound() {
    let err = expect(
        &["simulate", "--set", "pump_pressure=100.0000001MPa"],
        2,
        &["pump_pressure", "100.0000001 MPa", "allowed (0, 100 MPa]"],
    );
    assert!(!err.contains("100 MPa is out"), "{err}");
    // The range in one unit, exact ends.
    expect(
        &["simulate", "--set", "vapour_pressure=-0.2MPa"],
        2,
        &["-0.2 MPa is out of range, allowed [-0.101325, 1 MPa]"],
    );
    expect(
        &["simulate", "--mass", "1000000.001kg"],
        2,
        &["--mass: 1.000000001e6 kg is out of range, allowed [0.001, 1e6 kg]"],
    );
    // At an open end the equal value is shown equal: the bracket says why.
    expect(
        &["simulate", "--mass", "0"],
        2,
        &["0 kg is out of range, allowed [0.001, 1e6 kg]"],
    );
}

#[test]
fn unit_hints_are_inside_the_range_and_near_the_default() {
    for (args, hint) in [
        (
            &["simulate", "--set", "transition_pressure=500"][..],
            "500Pa",
        ),
        (&["simulate", "--set", "pump_pressure=6.3"], "6.3MPa"),
        (&["simulate", "--set", "pump_pressure=63"], "63bar"),
        (&["simulate", "--set", "bulk_modulus=1.5"], "1.5GPa"),
        (&["simulate", "--opening", "0.32"], "0.32mm"),
        (&["simulate", "--response-time", "20"], "20ms"),
        (&["simulate", "--throttle-b", "20"], "20mm2"),
        (&["simulate", "--set", "stroke=800"], "800mm"),
        (&["simulate", "--set", "flow_coefficient=62"], "62%"),
        (&["simulate", "--set", "density=0.88"], "0.88g/cm3"),
    ] {
        let err = expect(args, 2, &[]);
        assert_eq!(hint_of(&err), Some(hint), "{args:?}: {err}");
    }
    // The hint is accepted as it stands (range and all).
    for (name, hint) in [("transition_pressure", "500Pa"), ("response_time", "20ms")] {
        let set = format!("{name}={hint}");
        let o = run(&["simulate", "--set", &set, "--format", "json"]);
        assert_eq!(o.status.code(), Some(0), "{set}: {}", stderr(&o));
    }
    // No unit puts it in range: no hint rather than a wrong one.
    let err = expect(
        &["simulate", "--set", "load_force=1e12"],
        2,
        &["out of range"],
    );
    assert_eq!(hint_of(&err), None, "{err}");
    // A list of bare numbers gets one unit for all.
    let err = expect(&["sweep", "--opening", "0.12,0.22,0.32"], 2, &["--opening"]);
    assert_eq!(hint_of(&err), Some("0.12,0.22,0.32mm"), "{err}");
    let err = expect(
        &["sweep", "--set", "pump_pressure=5,10"],
        2,
        &["pump_pressure"],
    );
    assert_eq!(hint_of(&err), Some("5,10MPa"), "{err}");
}

#[test]
fn values_far_outside_the_paper_get_a_note_not_an_error() {
    let err = expect(
        &["simulate", "--mass", "47g", "--format", "json"],
        0,
        &["note: mass = 47 g is far outside the range the paper studies (17–57 kg)"],
    );
    assert!(!err.contains("did you mean"), "a unit was typed: {err}");
    // A bare number that is merely implausible: a note with the hint, the run goes on.
    let err = expect(
        &["simulate", "--response-time", "1", "--format", "json"],
        0,
        &[
            "note: response_time = 1 s is far outside",
            "did you mean 1ms?",
        ],
    );
    assert!(!err.contains("error"), "{err}");
    // In range of the paper: silent.
    let o = run(&["simulate", "--mass", "57kg", "--format", "json"]);
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    // From a problem file and from a sweep list.
    let f = problem_file("mass = \"47 g\"\n");
    expect(
        &["simulate", "--problem", path(&f), "--format", "json"],
        0,
        &["note: mass = 47 g"],
    );
    expect(
        &["sweep", "--mass", "1kg,17kg", "--opening", "0.12mm"],
        0,
        &["note: mass = 1 kg is far outside"],
    );
}

#[test]
fn echoed_input_is_cut_in_every_message() {
    let long: String = "7".repeat(5000) + &"x".repeat(5000);
    let name_long = format!("{long}=1");
    let set_long = format!("mass={long}");
    let f = problem_file(&format!("{} = 1\n", "k".repeat(10_000)));
    let g = problem_file(&format!("mass = \"{long}\"\n"));
    let h = problem_file(&format!("response_model = \"{long}\"\n"));
    for args in [
        vec!["simulate", "--mass", &long],
        vec!["simulate", "--set", &name_long],
        vec!["simulate", "--set", &set_long],
        vec!["simulate", "--set", &long],
        vec!["simulate", "--pulse", &long],
        vec!["simulate", "--format", &long],
        vec!["simulate", "--response-model", &long],
        vec!["simulate", "--trace-step", &long],
        vec!["sweep", "--opening", &long],
        vec!["optimize", "--pmax", &long],
        vec!["optimize", "--pmax", "20MPa", "--free", &long],
        vec!["simulate", "--problem", path(&f)],
        vec!["simulate", "--problem", path(&g)],
        vec!["simulate", "--problem", path(&h)],
        vec!["simulate", &long],
    ] {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}", &err[..err.len().min(300)]);
        assert!(err.len() < 600, "{} bytes: {}", err.len(), &err[..600]);
        assert!(err.contains("characters)"), "{err}");
    }
}

#[test]
fn pulse_with_a_leading_hyphen_names_the_flag_and_the_range() {
    expect(
        &["simulate", "--pulse", "-10ms,210ms"],
        2,
        &["--pulse T_ON", "out of range", "allowed [0, 1000 s]"],
    );
    expect(
        &["simulate", "--p-perm", "5kg"],
        2,
        &["--p-perm", "expected a pressure"],
    );
    let err = expect(&["simulate", "--p-perm", "-5MPa"], 2, &["--p-perm"]);
    assert!(!err.contains("permissible"), "{err}");
    expect(
        &["simulate", "--response-time", "-1ms"],
        2,
        &["--response-time: -0.001 s is out of range, allowed [0, 10 s]"],
    );
}

#[test]
fn every_value_flag_takes_a_leading_hyphen_and_errors_name_it() {
    let dir = tempfile::tempdir().unwrap();
    fixtures(dir.path());
    let mut checked = 0;
    for cmd in COMMANDS {
        let flags = value_flags(cmd);
        assert!(!flags.is_empty(), "{cmd}: no flags parsed from --help");
        for (flag, value) in flags {
            if takes_a_path_or_text(&value) {
                continue;
            }
            let mut args: Vec<String> = vec![cmd.into()];
            args.extend(required(cmd, dir.path()));
            // Flags that need a partner get it.
            match flag.as_str() {
                "--contour" if cmd == "fit" => args.extend([
                    "--plot".into(),
                    dir.path().join("f.svg").display().to_string(),
                ]),
                "--contour" => args.extend(["--heatmap".into(), "braking_time_s".into()]),
                "--solve-for" => {
                    args.extend(["--subject-to".into(), "peak_pressure_pa<=20MPa".into()])
                }
                "--subject-to" => args.extend(["--solve-for".into(), "steady_speed_m_s".into()]),
                _ => {}
            }
            // Replace a required flag's value rather than giving the flag twice.
            if let Some(i) = args.iter().position(|a| *a == flag) {
                args.drain(i..i + 2);
            }
            args.push(flag.clone());
            args.push("-5 furlong".into());
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = advisor()
                .current_dir(dir.path())
                .args(&refs)
                .output()
                .expect("runs");
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{refs:?}: {err}");
            assert!(
                !err.contains("unexpected argument"),
                "{cmd} {flag} <{value}> refuses a leading hyphen: {err}"
            );
            // A column flag's error may name the column instead: that is the field typed.
            let names_it = err.contains(&flag)
                || (value.starts_with("COL") && err.contains("column '-5 furlong'"));
            assert!(
                names_it,
                "{cmd} {flag} <{value}>: the error does not name the flag: {err}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 40, "only {checked} flags checked");
}

fn problem_file(body: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
    f.write_all(body.as_bytes()).unwrap();
    f
}

fn path(f: &tempfile::NamedTempFile) -> &str {
    f.path().to_str().unwrap()
}

#[test]
fn problem_file_errors_name_the_key_and_the_line_for_every_shape() {
    let cases: &[(&str, &[&str])] = &[
        (
            "mass = \"37 kg\"\nresponse_model = 3\n",
            &["line 2", "response_model: expected a string, one of ramp | first-order | instant; got an integer (3)"],
        ),
        ("a.b.c = 1\n", &["line 1", "unknown parameter 'a.b.c'"]),
        (
            "\nstroke = 99999999999999999999999\n",
            &["line 2", "stroke: the integer is too large"],
        ),
        ("mass = 1e400\n", &["line 1", "mass: invalid floating-point number"]),
        ("mass = [1, 2]\n", &["line 1", "mass: expected one value", "got an array", "[sweep]"]),
        ("mass = true\n", &["line 1", "mass: expected one value", "got a boolean (true)"]),
        ("mass = 1979-05-27\n", &["line 1", "mass:", "got a date-time (1979-05-27)"]),
        ("mass = {x = 1}\n", &["line 1", "mass:", "got an inline table"]),
        ("\n[mass]\nx = 1\n", &["line 2", "mass:", "got a table"]),
        ("direction = true\n", &["line 1", "direction: expected a string, one of extend | retract"]),
        ("[foo]\nx = 1\n", &["line 1", "[foo]: unknown table", "[sweep] and [optimize]"]),
        ("[[foo]]\nx = 1\n", &["line 1", "[[foo]]: unknown array of tables"]),
        ("mass = 1\nmass = 2\n", &["line 2", "mass", "duplicate key"]),
        ("mass = = 3\n", &["line 1", "mass:"]),
        ("mass = \"\n", &["line 1", "mass:"]),
        ("sweep = 3\n", &["line 1", "sweep: expected a table", "got an integer (3)"]),
        (
            "mass = \"37 kg\"\n\n[sweep]\n\nmass = \"17,abc\"\n",
            &["line 5", "sweep.mass", "\"abc\": not a number"],
        ),
        ("[sweep]\nmass = [1, [2]]\n", &["line 2", "sweep.mass: expected a list"]),
        ("[sweep]\nopening = [0.12, 0.32]\n", &["line 2", "sweep.opening", "out of range", "did you mean 0.12,0.32mm?"]),
        ("[sweep]\nmas = \"1,2kg\"\n", &["line 2", "[sweep] unknown parameter 'mas'", "did you mean 'mass'"]),
        ("[optimize]\nopening = \"0.1mm,1mm\"\nfoo = \"1,2\"\n", &["line 3", "[optimize] unknown parameter 'foo'"]),
        ("pump_pressure = 63\n", &["line 1", "pump_pressure", "did you mean 63bar?"]),
        ("opening = 0.32\n", &["line 1", "opening: 320 mm is out of range", "did you mean 0.32mm?"]),
        ("mass = nan\n", &["line 1", "mass", "not a finite number"]),
    ];
    for (body, needles) in cases {
        let f = problem_file(body);
        let err = expect(&["simulate", "--problem", path(&f)], 2, needles);
        assert!(!err.contains("borrowed"), "{body:?}: {err}");
        assert!(
            !err.contains("did you mean 'response_model'"),
            "{body:?}: {err}"
        );
    }
}
