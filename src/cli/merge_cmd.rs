//! `advisor merge PARTS... [--out FILE]`: the part files of a sharded sweep
//! (`advisor sweep --shard I/N`) back into the unsharded sweep's bytes, checked by
//! [`advisor::study::merge::merge`]: parts of different sweeps or doubled exit 2, missing shards
//! or rows exit 1, naming them.

use super::error::CliError;
use advisor::study::merge::{self, Concat, MergeSink, PartSource};
use advisor::study::shard::PartHeader;
use clap::Args;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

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
            let mut sink = ToFile { path, out: None };
            let result = merge::merge(&parts, &mut sink);
            if result.is_err() && sink.out.is_some() {
                // A merged file must be whole: remove what a failed write left.
                let _ = std::fs::remove_file(path);
            }
            result?;
        }
        None => merge::merge(&parts, &mut Concat(std::io::stdout().lock()))?,
    }
    Ok(String::new())
}

/// The merged sweep into a file created only once the checks have passed ([`MergeSink::begin`]).
struct ToFile<'a> {
    path: &'a Path,
    out: Option<Concat<BufWriter<File>>>,
}

impl ToFile<'_> {
    fn out(&mut self) -> std::io::Result<&mut Concat<BufWriter<File>>> {
        self.out
            .as_mut()
            .ok_or_else(|| std::io::Error::other("no output file"))
    }
}

impl MergeSink for ToFile<'_> {
    fn begin(&mut self, study: &PartHeader, header: Option<&[u8]>) -> std::io::Result<()> {
        let file = File::create(self.path)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", self.path.display())))?;
        self.out
            .insert(Concat(BufWriter::new(file)))
            .begin(study, header)
    }
    fn record(&mut self, g: usize, line: &[u8]) -> std::io::Result<()> {
        self.out()?.record(g, line)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.out()?.finish()
    }
}
