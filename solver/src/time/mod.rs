//! Time: the driver that runs a model on schedules, and the integrators' shared numerics.
//!
//! - [`simulation`]: the [`Model`] trait every time-stepped analysis implements and the
//!   [`Simulation`] driver (stop time, schedules, callbacks; steps land on scheduled times).
//! - [`bdf`]: BDF2 for small dense DAEs (the prescribed-volume fluid), on the shared Newton.
//!
//! Layer: imports `crate::linalg` and `crate::output::channels` only (docs/architecture.md).

pub mod bdf;
pub mod simulation;

pub use simulation::{
    landing_step, nan_check, Channel, Flow, Model, Outcome, RunInfo, Schedule, Simulation,
    SimulationError, StepError, StepRecord,
};
