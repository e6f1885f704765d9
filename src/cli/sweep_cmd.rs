//! `advisor sweep`: the flags (the scenario's, the list flags as the grid's axes), their
//! translation into the sweep request ([`advisor::request::sweep`]), the rows written as CSV or
//! JSON lines to stdout or `--out FILE`, and an indicatif progress bar on stderr when stderr is
//! a terminal.

use super::args::{print_note_list, print_notes, split_assignment, ScenarioArgs};
use super::error::CliError;
use super::spelling::given_by_set;
use super::{files, output};
use advisor::progress::{Observer, Phase};
use advisor::request::sweep::{RowFormat, SweepRequest};
use advisor::request::Input;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Output format of `sweep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SweepFormat {
    /// CSV with a header: varied inputs, metric columns, warnings (joined by "; "), error.
    Csv,
    /// JSON lines: one object per point and line, same keys as the CSV columns; `warnings` is
    /// an array of sentences and `diagnostics` their typed form, `error` a string or null,
    /// absent metrics null.
    Json,
}

/// `advisor sweep` flags: the scenario flags of `simulate` (one parsing path), except that
/// `--mass`, `--opening`, `--response-time` and `--set` take lists and define the grid.
#[derive(Debug, Args)]
#[command(
    mut_arg("mass", |a| a.value_name("LIST").help("Masses to sweep, e.g. 17,27,37kg or 17kg..57kg:5")),
    mut_arg("opening", |a| a.value_name("LIST").help("Spool openings to sweep, e.g. 0.12,0.22,0.32mm")),
    mut_arg("response_time", |a| a.value_name("LIST").help("Spool response times to sweep, e.g. 0ms..50ms:11")),
    mut_arg("set", |a| a.value_name("NAME=LIST").help(
        "Sweep any parameter (or response_model, direction), NAME=LIST, e.g. pump_pressure=2.5MPa..12.5MPa:5 \
         or throttle_b=none,5,10mm2 (optional parameters take none); repeatable. \
         Without any list flag the problem file's [sweep] table defines the grid (axes in alphabetical order); list flags replace that table")),
)]
pub struct SweepArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output format. Rows are in grid order (last axis fastest) whatever the thread count.
    #[arg(long, value_enum, default_value_t = SweepFormat::Csv, allow_hyphen_values = true)]
    pub format: SweepFormat,
    /// Write the rows to this file instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (0-based): the rows whose global index is I mod N, written as a
    /// part file for `advisor merge` (a header line with the sweep's id, a `row` column/key).
    /// For job arrays: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
}

impl SweepArgs {
    /// The request's input: every scenario flag but the lists, then each list flag and
    /// `--set NAME=LIST` as an axis, in order.
    fn input(&self) -> Result<Input, CliError> {
        let sc = &self.scenario;
        let mut input = ScenarioArgs {
            mass: None,
            opening: None,
            response_time: None,
            switch_off_at: None,
            set: Vec::new(),
            ..sc.clone()
        }
        .input()?;
        for (name, value) in [
            ("mass", &sc.mass),
            ("opening", &sc.opening),
            ("response_time", &sc.response_time),
            ("switch_off_position", &sc.switch_off_at),
        ] {
            if let Some(v) = value {
                input.push("axes", serde_json::json!([name, v]));
            }
        }
        for a in &sc.set {
            let (k, v) = split_assignment(a)?;
            given_by_set(k);
            input.push("axes", serde_json::json!([k, v]));
        }
        if let Some(s) = &self.shard {
            input.push("shard", s.as_str());
        }
        Ok(input)
    }
}

/// An indicatif bar on stderr, hidden unless stderr is a terminal.
struct Bar(ProgressBar);

impl<T: ?Sized> Observer<T> for Bar {
    fn progress(&mut self, _phase: Phase, done: usize, _total: Option<usize>) {
        self.0.set_position(done as u64);
    }
}

fn progress_bar(total: usize) -> Bar {
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total as u64), target);
    if let Ok(style) = ProgressStyle::with_template(
        "sweep {bar:40} {pos}/{len} points, {elapsed} elapsed, ETA {eta}",
    ) {
        bar.set_style(style);
    }
    Bar(bar)
}

pub fn run(args: &SweepArgs) -> Result<String, CliError> {
    let req = SweepRequest::from_input(&args.scenario.source()?, args.input()?)?;
    print_notes(&req.problem);
    print_note_list(&req.notes);
    let format = match args.format {
        SweepFormat::Csv => RowFormat::Csv,
        SweepFormat::Json => RowFormat::Json,
    };
    let mut bar = progress_bar(req.points());
    let result = match &args.out {
        Some(path) => {
            let mut file = files::AtomicFile::create("--out", path)?;
            // Only a complete sweep replaces the file: an interrupted or failed one leaves the
            // old file (the temporary one is removed when `file` drops).
            match req.write(&mut file, format, &mut bar) {
                Ok(summary) => file.commit().map(|()| summary).map_err(CliError::from),
                Err(e) => Err(CliError::io(path, e)),
            }
        }
        None => match req.write(std::io::stdout().lock(), format, &mut bar) {
            Ok(summary) => Ok(summary),
            // `advisor sweep | head`: the reader went away; not an error.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(String::new()),
            Err(e) => Err(CliError::io(std::path::Path::new("stdout"), e)),
        },
    };
    bar.0.finish_and_clear();
    let summary = result?;
    if summary.failed > 0 {
        eprintln!(
            "advisor sweep: {} of {} points failed (see the error column)",
            summary.failed, summary.points
        );
    }
    output::finish(&summary, String::new(), None)
}
