//! The option names: one list, each request's own. Every flag of a command is an option of
//! its request (by the same name, `stroke_margin` spelled `--stroke-margin`), a parameter or
//! choice of the problem (the scenario flags, `--set NAME=VALUE`), or one of the command
//! line's own flags (the files it reads and writes, the output format, help); and every option
//! of the request has its flag, or is named here with the flag that gives it. The server takes
//! the request's names as its keys, Python as its keywords (its own test checks the package's
//! signatures against the same lists, `python/tests/`).

use crate::common::advisor;
use advisor::params::spec;
use advisor::problem::CHOICE_KEYS;
use advisor::request;
use std::collections::BTreeSet;

/// The long flags of `advisor COMMAND --help`, as option names (`stroke-margin` →
/// `stroke_margin`).
fn flags(command: &str) -> BTreeSet<String> {
    let out = advisor().args([command, "--help"]).output().unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    help.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l.split_once(", ").map_or(
                l,
                |(short, rest)| {
                    if short.len() == 2 {
                        rest
                    } else {
                        l
                    }
                },
            );
            let name: String = l
                .strip_prefix("--")?
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            Some(name.replace('-', "_"))
        })
        .collect()
}

/// The scenario's flags and the parameters they set: `--p-perm` is `permissible_pressure`,
/// `--switch-off-at` `switch_off_position`; the others are the parameter's own name.
const SCENARIO: [(&str, &str); 2] = [
    ("p_perm", "permissible_pressure"),
    ("switch_off_at", "switch_off_position"),
];

/// The command line's own flags, common to every command.
const OWN: [&str; 4] = ["help", "problem", "set", "format"];

/// One command: its request's options, the flags of the command line's own (files, formats), and
/// the options given by another flag (option, the flag that gives it; empty: by another
/// command).
struct Case {
    command: &'static str,
    options: Vec<&'static str>,
    own: &'static [&'static str],
    given_by: &'static [(&'static str, &'static str)],
}

fn cases() -> Vec<Case> {
    let optimize: Vec<&str> = request::optimize::OPTIONS
        .iter()
        .chain(&request::optimize::MOVE_OPTIONS)
        .copied()
        .collect();
    vec![
        Case {
            command: "simulate",
            options: [&request::simulate::options()[..], &["pulse"]].concat(),
            // The rule file's run: the file, its target and the PLC's timing.
            own: &[
                "trace",
                "plot",
                "rule",
                "target",
                "scan_time",
                "io_delay",
                "switch_by",
                "scan_offset",
            ],
            given_by: &[],
        },
        Case {
            command: "sweep",
            options: [request::sweep::OPTIONS, &["pulse"]].concat(),
            own: &["out"],
            // The list flags (--mass, --opening, --response-time, --set NAME=LIST) are the axes.
            given_by: &[("axes", "mass")],
        },
        Case {
            command: "plot-sweep",
            options: request::plot_sweep::OPTIONS.to_vec(),
            own: &["data", "out"],
            given_by: &[],
        },
        Case {
            command: "optimize",
            options: [&optimize[..], &["pulse"]].concat(),
            own: &["part", "report", "control"],
            given_by: &[("switch_off_position", "switch_off_at")],
        },
        Case {
            command: "report",
            options: [&optimize[..], &["pulse", "no_optimize"]].concat(),
            own: &["part", "report", "control"],
            given_by: &[("switch_off_position", "switch_off_at")],
        },
        Case {
            command: "control",
            options: [request::control::OPTIONS, &["pulse"]].concat(),
            own: &["out", "out_st", "report"],
            // The rule's shape is the command's: a speed table here, one constant lead by
            // `optimize --objective cycle-time` (whose --objective is not control's).
            given_by: &[("rule", "")],
        },
        Case {
            command: "validate",
            options: [request::validate::OPTIONS, &["pulse"]].concat(),
            own: &["measured"],
            given_by: &[],
        },
        Case {
            command: "calibrate",
            options: [request::calibrate::OPTIONS, &["pulse"]].concat(),
            own: &["measured", "out"],
            given_by: &[],
        },
        Case {
            command: "fit",
            options: request::fit::FIT_OPTIONS.to_vec(),
            own: &["data", "out"],
            given_by: &[],
        },
        Case {
            command: "predict",
            options: request::fit::PREDICT_OPTIONS.to_vec(),
            own: &["model"],
            given_by: &[("goal", "min")],
        },
    ]
}

#[test]
fn every_flag_is_its_requests_option_a_parameter_or_the_doors_own() {
    for case in cases() {
        let flags = flags(case.command);
        assert!(flags.len() > 2, "{}: no flags read", case.command);
        for f in &flags {
            let parameter = spec(f).is_some()
                || CHOICE_KEYS.contains(&f.as_str())
                || SCENARIO.iter().any(|(flag, _)| flag == f);
            let ok = case.options.contains(&f.as_str())
                || parameter
                || OWN.contains(&f.as_str())
                || case.own.contains(&f.as_str())
                || case.given_by.iter().any(|(_, by)| by == f)
                || (case.command == "predict" && f == "max");
            assert!(
                ok,
                "advisor {} --{}: neither an option of its request ({:?}), a parameter, nor a flag of the command line's own",
                case.command,
                f.replace('_', "-"),
                case.options
            );
        }
        for o in &case.options {
            let given = flags.contains(*o)
                || case
                    .given_by
                    .iter()
                    .any(|(option, by)| option == o && (by.is_empty() || flags.contains(*by)));
            // `report`'s options are optimize's, but cycle-time's move is control's.
            let report_move =
                case.command == "report" && request::optimize::MOVE_OPTIONS.contains(o);
            assert!(
                given || report_move,
                "the {} request's option {o} has no flag in `advisor {} --help`",
                case.command,
                case.command
            );
        }
    }
}

#[test]
fn the_flag_reader_reads_long_flags_only() {
    let f = flags("predict");
    for name in [
        "model",
        "at",
        "solve_for",
        "max",
        "min",
        "subject_to",
        "format",
        "help",
    ] {
        assert!(f.contains(name), "{name}: {f:?}");
    }
    assert!(!f.contains("h"), "{f:?}");
}
