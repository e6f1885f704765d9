//! `advisor plot-sweep`: the flags, their translation into the plot-sweep request
//! ([`advisor::request::plot_sweep`]), the CSV read and the SVG written.

use super::error::CliError;
use super::{files, output};
use advisor::request::fit::Data;
use advisor::request::plot_sweep::PlotSweepRequest;
use advisor::request::Input;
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
    let data = Data {
        text: files::read_input("--data", &args.data)?,
        origin: args.data.display().to_string(),
    };
    let mut input = Input::new();
    input
        .push("x", args.x.as_str())
        .push("y", args.y.clone())
        .push("title", args.title.as_str());
    for (name, value) in [
        ("group", &args.group),
        ("heatmap", &args.heatmap),
        ("contour", &args.contour),
    ] {
        if let Some(v) = value {
            input.push(name, v.as_str());
        }
    }
    if !args.vline.is_empty() {
        input.push("vline", args.vline.clone());
    }
    for h in &args.hline {
        input.push("hline", h.as_str());
    }
    let answer = PlotSweepRequest::from_input(&data, input)?.run()?;
    files::write_file("--out", &args.out, &answer.svg)?;
    output::finish(&answer, String::new(), None)
}
