//! Results: the HDF5 result file and the run summary.

mod hdf5_writer;
pub mod metrics;
mod summary;

pub use hdf5_writer::{OutputError, ResultWriter, RunMeta, FAILED_RESULT_FILE, RESULT_FILE};
pub use summary::{StaticSummary, Status, Summary, SwimSummary};
