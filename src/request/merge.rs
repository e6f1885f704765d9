//! The merge request: the part files of a sharded study back together (`advisor merge`),
//! checked record by record ([`crate::study::merge`]: parts of different studies, damaged or
//! doubled exit 2, missing shards exit 1, naming them). The parts' kind chooses the answer: a
//! sweep's parts give the unsharded sweep's bytes, written to the destination the door makes
//! (after the first part's header is read, before any record is); a Monte Carlo study's parts
//! (`optimize --samples N --shard I/N`) give its statistics, the `{"reliability": ...}` object
//! of the unsharded `optimize --samples N --format json`.

use super::{Answer, ExitStatus, RequestError};
use crate::optimize::montecarlo::{ReliabilitySink, SAMPLES_KIND};
use crate::optimize::robust::Reliability;
use crate::study::merge::{self, Concat, MergeSink, Merged, PartSource};
use std::io::Write;
use std::path::PathBuf;

/// A merge: the part files, in any order.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeRequest {
    /// The part files.
    pub parts: Vec<PathBuf>,
}

/// What a merge gives: the study's bytes (written to the destination, returned), or the
/// statistics of a Monte Carlo study.
#[derive(Debug)]
pub enum MergeAnswer<W> {
    /// The merged study's bytes.
    Bytes(W),
    /// The statistics of merged Monte Carlo parts.
    Reliability(ReliabilityAnswer),
}

/// The statistics of merged Monte Carlo parts.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReliabilityAnswer {
    /// The Monte Carlo check over the merged draws.
    pub reliability: Reliability,
}

impl Answer for ReliabilityAnswer {
    fn status(&self) -> ExitStatus {
        ExitStatus::Success
    }
}

impl MergeRequest {
    /// Merge the parts; a study's bytes go to the writer `out` makes.
    pub fn run<W: Write, E: From<RequestError>>(
        &self,
        out: impl FnOnce() -> Result<W, E>,
    ) -> Result<MergeAnswer<W>, E> {
        let parts: Vec<&dyn PartSource> = self.parts.iter().map(|p| p as &dyn PartSource).collect();
        let mut stats = ReliabilitySink::default();
        let mut statistics: [(&str, &mut dyn MergeSink); 1] = [(SAMPLES_KIND, &mut stats)];
        let bytes = || out().map(Concat).map_err(Failed);
        let merged = merge::merge_by_kind(&parts, &mut statistics, bytes).map_err(|e| e.0)?;
        Ok(match merged {
            Merged::Bytes(sink) => MergeAnswer::Bytes(sink.0),
            Merged::Statistics(_) => MergeAnswer::Reliability(ReliabilityAnswer {
                reliability: stats.reliability(),
            }),
        })
    }
}

/// A merge's failure as the door's error.
struct Failed<E>(E);

impl<E: From<RequestError>> From<merge::MergeError> for Failed<E> {
    fn from(e: merge::MergeError) -> Self {
        Self(E::from(RequestError::Merge(e)))
    }
}
