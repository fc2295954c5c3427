//! softjet-solver: the physics and numerics of softjet.
//!
//! The folders are layers; every import runs downward (docs/architecture.md, checked by
//! `tests/layers.rs`):
//!
//! ```text
//! analyses   statics, modal, dynamic wall, prescribed volume, free inflation, swim; run_case
//! setup      the one path from a case to every model's parameters
//! coupled    ring + cables + fluid + body in one implicit Newton per step
//! lumped · structure · cables · fluid · body      the physics
//! time       the driver (Simulation, Model), Newton, BDF2
//! assembly   element-kernel trait, sparse assembler, DofMap
//! output     channels, HDF5 writer, summary, metrics
//! linalg · case · common                          no physics / leaves
//! ```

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
pub mod structure;
pub mod time;
