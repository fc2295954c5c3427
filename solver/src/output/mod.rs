//! Results: where a run's series go ([`Recorder`]: the HDF5 result file with the `hdf5`
//! feature, or memory), the run summary and the swim metrics.

pub mod channels;
pub mod checkpoint;
#[cfg(feature = "hdf5")]
mod hdf5_writer;
pub mod metrics;
mod recorder;
mod summary;
#[cfg(feature = "hdf5")]
pub mod xdmf;

pub use channels::{Channel, StepRecord};
pub use checkpoint::{Checkpoint, CheckpointError, StateReader, StateWriter};
#[cfg(feature = "hdf5")]
pub use hdf5_writer::{open_result, Hdf5Recorder, ResultWriter, FLUSH_EVERY};
pub use recorder::{
    MemoryDataset, MemoryRecorder, MemorySeries, OutputError, Recorder, SurfaceMesh,
};
pub use summary::{ContactSummary, StaticSummary, Status, Summary, SwimSummary};

/// The file name of a completed run's result.
pub const RESULT_FILE: &str = "result.h5";
/// The file name of a failed or interrupted run's result.
pub const FAILED_RESULT_FILE: &str = "result.failed.h5";

/// What identifies a run in its result file.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMeta {
    /// `[case] name`.
    pub case_name: String,
    /// "lumped" | "ring".
    pub model: String,
    /// The analysis.
    pub analysis: String,
    /// softjet's version.
    pub softjet_version: String,
    /// `git describe` of the build, or "unknown".
    pub git_commit: String,
    /// The case file's text, verbatim.
    pub case_toml: String,
    /// The case with every default filled in.
    pub resolved_toml: String,
    /// The overrides applied to the case text (`key=value`, in order; empty: none).
    pub overrides: Vec<String>,
}
