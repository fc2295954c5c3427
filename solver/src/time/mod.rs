//! Time: the driver that runs a model on schedules, and the integrators' shared numerics.
//!
//! - [`simulation`]: the [`Model`] trait every time-stepped analysis implements and the
//!   [`Simulation`] driver (stop time, schedules, callbacks; steps land on scheduled times).
//! - [`newton`]: the one Newton iteration every implicit solve runs through.
//! - [`newmark`]: Newmark's predictors and corrector and the generalised-α method built on them (the wall-only dynamics).
//! - [`bdf`]: the BDF2 coefficients and local-error estimate shared by every BDF2 user, and
//!   BDF2 for small dense DAEs (the prescribed-volume fluid) on the shared Newton.
//!
//! Layer: imports `crate::linalg`, `crate::assembly` (the kernel error) and `crate::output`
//! (the channels a model declares) only (docs/architecture.md).

pub mod bdf;
pub mod newmark;
pub mod newton;
pub mod simulation;

pub use simulation::{
    landing_step, nan_check, Flow, Model, Outcome, RunInfo, Schedule, Simulation, SimulationError,
    StepError, LANDING_SLACK,
};
