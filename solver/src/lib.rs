//! softjet-solver: the physics and numerics of softjet.
//!
//! Module map (each folder is one piece of the physics, see `docs/physics.md`):
//! `case` (schema, validation), `rod` (rod kinematics), `lumped` (the paper's model),
//! `output` (HDF5 writer and summary), `simulation` (drivers), `structure` (finite-element
//! ring of the wall), `cables` (tension-only cables).

pub mod cables;
pub mod structure;
