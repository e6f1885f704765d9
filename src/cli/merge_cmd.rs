//! `advisor merge PARTS... [--out FILE]`: the flags, the merge request
//! ([`advisor::request::merge`]), and where its answer goes: a sweep's bytes to `--out` (under a
//! temporary name, renamed when complete) or stdout, a Monte Carlo study's statistics as JSON.

use super::error::CliError;
use super::{files, output};
use advisor::request::merge::{MergeAnswer, MergeRequest};
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The part files, in any order (e.g. parts/part-*.csv).
    #[arg(value_name = "PARTS", required = true)]
    pub parts: Vec<PathBuf>,
    /// Write the merged study to this file instead of stdout (not created unless the parts are
    /// complete and of one study).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &MergeArgs) -> Result<String, CliError> {
    for part in &args.parts {
        files::note_input("PARTS", part);
    }
    if let Some(path) = &args.out {
        files::check_output("--out", path, &[])?;
    }
    let req = MergeRequest {
        parts: args.parts.clone(),
    };
    // The bytes' destination is made before the merge reads a record: a part given as --out
    // is refused first; a failed merge drops its temporary file, the destination stays as it
    // was.
    let answer = match &args.out {
        Some(path) => {
            match req.run(|| files::AtomicFile::create("--out", path).map_err(CliError::from))? {
                MergeAnswer::Bytes(file) => return Ok(file.commit().map(|()| String::new())?),
                MergeAnswer::Reliability(r) => r,
            }
        }
        None => match req.run(|| Ok::<_, CliError>(std::io::stdout().lock()))? {
            MergeAnswer::Bytes(_) => return Ok(String::new()),
            MergeAnswer::Reliability(r) => r,
        },
    };
    let json = output::json(&answer);
    let text = match &args.out {
        Some(path) => files::write_file("--out", path, json).map(|()| String::new())?,
        None => json,
    };
    output::finish(&answer, text, None)
}
