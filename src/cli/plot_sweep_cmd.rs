//! `advisor plot-sweep`: draw the CSV of `advisor sweep` as SVG — line plots (one curve per
//! value of `--group`, one panel per `--y` column) or a heat map with the value in each cell
//! (`--heatmap Z`, optional `--contour Q`).

use super::error::CliError;
use super::files;
use advisor::numerics::table::{column_dim, Table};
use advisor::problem::{Field, InputError};
use advisor::report::sweep::{heatmap, lines_svg_with, ReferenceLines, SweepPlotError};
use advisor::units::parse_quantity;
use clap::Args;
use std::path::PathBuf;

/// `advisor plot-sweep` flags.
#[derive(Debug, Args)]
pub struct PlotSweepArgs {
    /// CSV written by `advisor sweep`.
    #[arg(long, value_name = "FILE.csv")]
    pub data: PathBuf,
    /// Column on the x axis (heat map: the cell columns), e.g. steady_speed_m_s.
    #[arg(long, value_name = "COL", allow_hyphen_values = true)]
    pub x: String,
    /// Column(s) on the y axis, one panel each (heat map: one column, the cell rows).
    #[arg(
        long,
        value_name = "COL[,COL]",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub y: Vec<String>,
    /// One curve per distinct value of this column, e.g. mass_kg; OUTER,INNER (physics,mass_kg)
    /// draws one panel per OUTER value with one curve per INNER value.
    #[arg(long, value_name = "COL[,COL]", allow_hyphen_values = true)]
    pub group: Option<String>,
    /// Draw a heat map of this column over x and y, its value printed in each cell.
    #[arg(long, value_name = "COL", allow_hyphen_values = true)]
    pub heatmap: Option<String>,
    /// Heat map only: draw the iso-line at this value, e.g. 20.63MPa or 0.183s.
    #[arg(
        long,
        value_name = "Q",
        requires = "heatmap",
        allow_hyphen_values = true
    )]
    pub contour: Option<String>,
    /// Line plots: vertical reference lines at these x values, e.g. 17kg,57kg (the ends of an
    /// envelope), each labelled with its value.
    #[arg(
        long,
        value_name = "Q[,Q]",
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "heatmap"
    )]
    pub vline: Vec<String>,
    /// Line plots: horizontal reference lines on the panels of column COL, e.g.
    /// error_m=0.5mm,-0.5mm (a tolerance band); repeat for more columns.
    #[arg(
        long,
        value_name = "COL=Q[,Q]",
        allow_hyphen_values = true,
        conflicts_with = "heatmap"
    )]
    pub hline: Vec<String>,
    /// Title of the figure.
    #[arg(long, default_value = "")]
    pub title: String,
    /// SVG file to write.
    #[arg(long, value_name = "FILE.svg")]
    pub out: PathBuf,
}

pub fn run(args: &PlotSweepArgs) -> Result<String, CliError> {
    files::check_output("--out", &args.out, &[("--data", &args.data)])?;
    let text = files::read_input("--data", &args.data)?;
    let table = Table::from_csv(&text).map_err(|e| CliError::io(&args.data, e))?;
    let usage =
        |e: SweepPlotError| CliError::flag("--data", format!("{}: {e}", args.data.display()));
    if args.y.is_empty() {
        return Err(CliError::flag("--y", "give at least one column"));
    }
    let svg = match &args.heatmap {
        Some(z) => {
            let [y] = &args.y[..] else {
                return Err(CliError::flag("--heatmap", "takes exactly one --y column"));
            };
            let level = args
                .contour
                .as_deref()
                .map(|q| {
                    parse_quantity(q, column_dim(z))
                        .map_err(|cause| InputError::unit(Field::option("contour"), cause))
                })
                .transpose()?;
            heatmap(&table, &args.title, &args.x, y, z, level).map_err(usage)?
        }
        None => {
            let refs = reference_lines(args)?;
            lines_svg_with(
                &table,
                &args.title,
                &args.x,
                &args.y,
                args.group.as_deref(),
                &refs,
            )
            .map_err(usage)?
        }
    };
    files::write_file("--out", &args.out, svg)?;
    Ok(String::new())
}

/// `--vline` and `--hline` as SI values of their columns.
fn reference_lines(args: &PlotSweepArgs) -> Result<ReferenceLines, CliError> {
    let quantity = |flag: &'static str, column: &str, q: &str| {
        parse_quantity(q.trim(), column_dim(column))
            .map_err(|cause| CliError::from(InputError::unit(Field::option(flag), cause)))
    };
    let x = args
        .vline
        .iter()
        .map(|q| quantity("vline", &args.x, q))
        .collect::<Result<_, _>>()?;
    let mut y = Vec::new();
    for h in &args.hline {
        let Some((column, values)) = h.split_once('=') else {
            return Err(CliError::flag(
                "--hline",
                format!("'{h}': give COL=Q[,Q], e.g. error_m=0.5mm,-0.5mm"),
            ));
        };
        let column = column.trim();
        if !args.y.iter().any(|c| c == column) {
            return Err(CliError::flag(
                "--hline",
                format!("'{column}' is not a --y column ({})", args.y.join(", ")),
            ));
        }
        for q in values.split(',') {
            y.push((column.to_string(), quantity("hline", column, q)?));
        }
    }
    Ok(ReferenceLines { x, y })
}
