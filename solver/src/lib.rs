//! softjet-solver: the physics and numerics of softjet.
//!
//! The folders are layers; every import runs downward (docs/architecture.md, checked by
//! `tests/layers.rs`):
//!
//! ```text
//! analyses   statics, modal, dynamic wall, prescribed volume, free inflation, swim; run_case
//! setup      the one path from a case to every model's parameters
//! coupled    ring + cables + fluid + body in one implicit Newton per step
//! lumped · structure · shell · cables · fluid · body   the physics
//! time       the driver (Simulation, Model), Newton, BDF2
//! assembly   element-kernel trait, sparse assembler, DofMap
//! output     recorders (HDF5 file, memory), summary, metrics
//! linalg · case · common                          no physics / leaves
//! ```
//!
//! Using it from Rust: [`prelude`] has what it takes to load a case, run it to memory or to a
//! result folder, and read its summary and series:
//!
//! ```no_run
//! use softjet_solver::prelude::*;
//!
//! let loaded = load_case("cases/serchi2013/test1.toml".as_ref())?;
//! let (summary, series) = run_case_in_memory(&loaded)?;
//! let swim = summary.swim.expect("a swim case has swim metrics");
//! println!("{:.1} mm/s", 1e3 * swim.mean_speed_m_per_s);
//! println!("{} samples of /body/velocity", series.scalar("body/velocity").unwrap().len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Feature `hdf5` (default): the HDF5 result file (`output::Hdf5Recorder`, `analyses::run_case`).
//! Without it the crate needs no HDF5 library and runs to memory.

pub mod analyses;
pub mod assembly;
pub mod body;
pub mod cables;
pub mod case;
pub mod common;
pub mod coupled;
pub mod fluid;
pub mod linalg;
pub mod lumped;
pub mod output;
pub mod setup;
pub mod shell;
pub mod structure;
pub mod time;

/// What a user needs to load a case, run it (to memory or to a folder) and read its metrics.
pub mod prelude {
    #[cfg(feature = "hdf5")]
    pub use crate::analyses::{default_output_dir, run_case, RunOptions, RunReport};
    pub use crate::analyses::{
        lumped_swim_metrics, run_case_in_memory, run_case_with, swim_cycle_period, RunControl,
        RunError,
    };
    pub use crate::case::{load as load_case, Case, CaseError, LoadedCase, ModelKind};
    pub use crate::output::metrics::{swim_metrics, SwimMetrics};
    pub use crate::output::{MemoryRecorder, Recorder, Status, Summary, SwimSummary};
}
