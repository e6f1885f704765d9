//! `advisor merge PARTS... [--out FILE]`: the part files of a sharded study back together,
//! checked by [`advisor::study::merge::merge`] (parts of different studies or doubled exit 2,
//! missing shards or rows exit 1, naming them). A sweep's parts (`advisor sweep --shard I/N`)
//! give the unsharded sweep's bytes; a Monte Carlo study's (`advisor optimize --samples N
//! --shard I/N`) give its statistics, `{"reliability": {...}}`, the same object as the unsharded
//! `optimize --samples N --format json` reports.

use super::error::CliError;
use super::files;
use advisor::optimize::montecarlo::{ReliabilitySink, SAMPLES_KIND};
use advisor::study::merge::{self, Concat, PartSource};
use advisor::study::shard::PartHeader;
use clap::Args;
use std::io::BufRead;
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

/// The kind of study the first part says it belongs to (`None` when it is not a part: the
/// merge itself then says why).
fn first_kind(parts: &[PathBuf]) -> Option<String> {
    let f = std::fs::File::open(parts.first()?).ok()?;
    let mut line = String::new();
    std::io::BufReader::new(f).read_line(&mut line).ok()?;
    PartHeader::parse(&line).ok().map(|h| h.kind)
}

pub fn run(args: &MergeArgs) -> Result<String, CliError> {
    let parts: Vec<&dyn PartSource> = args.parts.iter().map(|p| p as &dyn PartSource).collect();
    for part in &args.parts {
        files::note_input("PARTS", part);
    }
    if first_kind(&args.parts).as_deref() == Some(SAMPLES_KIND) {
        if let Some(path) = &args.out {
            files::check_output("--out", path, &[])?;
        }
        let mut sink = ReliabilitySink::default();
        merge::merge(&parts, &mut sink)?;
        let json = format!(
            "{:#}\n",
            serde_json::json!({ "reliability": sink.reliability() })
        );
        return match &args.out {
            Some(path) => files::write_file("--out", path, json).map(|()| String::new()),
            None => Ok(json),
        };
    }
    match &args.out {
        Some(path) => {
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
