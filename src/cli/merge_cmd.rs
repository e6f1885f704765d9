//! `advisor merge PARTS... [--out FILE]`: the part files of a sharded study back together,
//! checked by [`advisor::study::merge::merge_by_kind`], which also chooses what the records go
//! to by the parts' kind (parts of different studies or doubled exit 2,
//! missing shards or rows exit 1, naming them). A sweep's parts (`advisor sweep --shard I/N`)
//! give the unsharded sweep's bytes; a Monte Carlo study's (`advisor optimize --samples N
//! --shard I/N`) give its statistics, `{"reliability": {...}}`, the same object as the unsharded
//! `optimize --samples N --format json` reports.

use super::error::CliError;
use super::files;
use advisor::optimize::montecarlo::{ReliabilitySink, SAMPLES_KIND};
use advisor::study::merge::{self, Concat, MergeSink, Merged, PartSource};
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
    let parts: Vec<&dyn PartSource> = args.parts.iter().map(|p| p as &dyn PartSource).collect();
    for part in &args.parts {
        files::note_input("PARTS", part);
    }
    if let Some(path) = &args.out {
        files::check_output("--out", path, &[])?;
    }
    let mut stats = ReliabilitySink::default();
    let mut statistics: [(&str, &mut dyn MergeSink); 1] = [(SAMPLES_KIND, &mut stats)];
    // The bytes' destination is made before the merge reads a record: a part given as --out
    // is refused first; a failed merge drops its temporary file, the destination stays as it
    // was.
    match &args.out {
        Some(path) => {
            let out = || {
                files::AtomicFile::create("--out", path)
                    .map(Concat)
                    .map_err(CliError::from)
            };
            if let Merged::Bytes(sink) = merge::merge_by_kind(&parts, &mut statistics, out)? {
                sink.0.commit()?;
                return Ok(String::new());
            }
        }
        None => {
            let out = || Ok::<_, CliError>(Concat(std::io::stdout().lock()));
            if let Merged::Bytes(_) = merge::merge_by_kind(&parts, &mut statistics, out)? {
                return Ok(String::new());
            }
        }
    }
    let json = format!(
        "{:#}\n",
        serde_json::json!({ "reliability": stats.reliability() })
    );
    match &args.out {
        Some(path) => {
            files::write_file("--out", path, json)?;
            Ok(String::new())
        }
        None => Ok(json),
    }
}
