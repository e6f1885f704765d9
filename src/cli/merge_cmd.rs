//! `advisor merge PARTS... [--out FILE]`: the part files of a sharded sweep
//! (`advisor sweep --shard I/N`) back into the unsharded sweep's bytes, checked by
//! [`advisor::study::merge::merge`]: parts of different sweeps or doubled exit 2, missing shards
//! or rows exit 1, naming them.

use super::error::CliError;
use super::files;
use advisor::study::merge::{self, Concat, PartSource};
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The part files, in any order (e.g. parts/part-*.csv).
    #[arg(value_name = "PARTS", required = true)]
    pub parts: Vec<PathBuf>,
    /// Write the merged sweep to this file instead of stdout (not created unless the parts are
    /// complete and of one sweep).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &MergeArgs) -> Result<String, CliError> {
    let parts: Vec<&dyn PartSource> = args.parts.iter().map(|p| p as &dyn PartSource).collect();
    match &args.out {
        Some(path) => {
            for part in &args.parts {
                files::note_input("PARTS", part);
            }
            // Created before the merge reads anything: a part given as --out is refused first.
            let mut sink = Concat(files::AtomicFile::create("--out", path)?);
            // A failed merge drops the temporary file: the destination stays as it was.
            merge::merge(&parts, &mut sink)?;
            sink.0.commit()?;
        }
        None => merge::merge(&parts, &mut Concat(std::io::stdout().lock()))?,
    }
    Ok(String::new())
}
