//! `advisor sweep`: the cartesian grid over list flags (or the problem file's `[sweep]`
//! table), evaluated by [`advisor::study`], written row by row as CSV or JSON lines to stdout or
//! `--out FILE`, with an indicatif progress bar on stderr when stderr is a terminal.
//! `--shard I/N` runs one shard as a part file ([`advisor::study::shard`]).

use super::args::{split_assignment, ScenarioArgs};
use super::error::CliError;
use super::files;
use advisor::problem::Problem;
use advisor::progress::{Observer, Phase};
use advisor::spelling::Plain;
use advisor::study::rows::{RowFormat, RowWriter};
use advisor::study::shard::{PartHeader, Shard};
use advisor::study::{self, Grid, Origin, Row};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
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
    #[arg(long, value_name = "I/N", value_parser = super::args::parse_shard, allow_hyphen_values = true)]
    pub shard: Option<Shard>,
}

impl From<SweepFormat> for RowFormat {
    fn from(f: SweepFormat) -> Self {
        match f {
            SweepFormat::Csv => Self::Csv,
            SweepFormat::Json => Self::Json,
        }
    }
}

impl SweepArgs {
    /// The base problem (every flag but the lists) and the grid.
    pub fn study(&self) -> Result<(Problem, Grid), CliError> {
        let sc = &self.scenario;
        let base = ScenarioArgs {
            mass: None,
            opening: None,
            response_time: None,
            switch_off_at: None,
            set: Vec::new(),
            ..sc.clone()
        }
        .problem()?;
        // The lists of the flags, else the problem file's [sweep] table.
        let mut entries: Vec<(String, String)> = Vec::new();
        for (name, value) in [
            ("mass", &sc.mass),
            ("opening", &sc.opening),
            ("response_time", &sc.response_time),
            ("switch_off_position", &sc.switch_off_at),
        ] {
            if let Some(v) = value {
                entries.push((name.into(), v.clone()));
            }
        }
        for a in &sc.set {
            let (k, v) = split_assignment(a)?;
            entries.push((k.into(), v.into()));
        }
        let file = sc
            .problem
            .as_ref()
            .map_or("paper.toml".into(), |p| p.display().to_string());
        let origin = if entries.is_empty() {
            entries = base.sweep.clone();
            Origin::Table {
                file: &file,
                table: "sweep",
            }
        } else {
            Origin::Given
        };
        let axes = entries
            .iter()
            .map(|(k, v)| study::Axis::parse(k, v, &origin))
            .collect::<Result<Vec<_>, _>>()?;
        for note in axes.iter().filter_map(study::Axis::note) {
            eprintln!("note: {note}");
        }
        Ok((base, Grid::new(axes)?))
    }
}

/// An indicatif bar on stderr, hidden unless stderr is a terminal.
struct Bar(ProgressBar);

impl Observer<Row> for Bar {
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

/// Run the study (or its shard) into `out`, header first (even for an empty grid), flushed at
/// the end.
fn stream<W: Write>(
    out: W,
    args: &SweepArgs,
    base: &Problem,
    grid: &Grid,
    bar: &mut Bar,
) -> std::io::Result<study::Summary> {
    let format = args.format.into();
    let columns = grid.columns();
    let (mut w, shard) = match args.shard {
        Some(shard) => {
            let part = PartHeader::sweep(base, grid, format, shard);
            (RowWriter::part(out, columns, part, &Plain), shard)
        }
        None => (RowWriter::new(out, format, columns, &Plain), Shard::WHOLE),
    };
    let summary = study::run_shard(base, grid, shard, bar, &mut w)?;
    w.finish()?;
    Ok(summary)
}

/// The note on failed points (stderr); nothing for stdout.
fn report_failures(summary: &study::Summary) -> String {
    if summary.failed > 0 {
        eprintln!(
            "advisor sweep: {} of {} points failed (see the error column)",
            summary.failed, summary.points
        );
    }
    String::new()
}

pub fn run(args: &SweepArgs) -> Result<String, CliError> {
    let (base, grid) = args.study()?;
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    let mut bar = progress_bar(shard.len(grid.len()));
    let result = match &args.out {
        Some(path) => {
            let mut file = files::AtomicFile::create("--out", path)?;
            // Only a complete sweep replaces the file: an interrupted or failed one leaves the
            // old file (the temporary one is removed when `file` drops).
            match stream(&mut file, args, &base, &grid, &mut bar) {
                Ok(summary) => file.commit().map(|()| summary).map_err(CliError::from),
                Err(e) => Err(CliError::io(path, e)),
            }
        }
        None => match stream(std::io::stdout().lock(), args, &base, &grid, &mut bar) {
            Ok(summary) => Ok(summary),
            // `advisor sweep | head`: the reader went away; not an error.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(String::new()),
            Err(e) => Err(CliError::io(std::path::Path::new("stdout"), e)),
        },
    };
    bar.0.finish_and_clear();
    Ok(report_failures(&result?))
}
