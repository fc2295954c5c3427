//! softjet-solver: the physics and numerics of softjet.
//!
//! Module map (each module is one piece of the physics, see `docs/physics.md`):
//! [`case`] (schema, validation), [`rod`] (rod kinematics), [`lumped`] (the paper's model),
//! [`structure`] (finite-element ring of the wall), [`cables`] (tension-only cables),
//! [`fluid`] (chamber, nozzle, valve, vortex, prescribed-volume driver), [`body`] (swimming
//! dynamics), [`coupled`] (ring + cables + fluid + body in one implicit Newton), [`simulation`] (the time-loop driver), [`metrics`] (swim metrics), [`output`]
//! (HDF5 writer and summary), [`run`] (a case end to end).

pub mod body;
pub mod cables;
pub mod case;
pub mod coupled;
pub mod fluid;
pub mod lumped;
pub mod metrics;
pub mod output;
pub mod rod;
pub mod run;
pub mod simulation;
pub mod structure;
