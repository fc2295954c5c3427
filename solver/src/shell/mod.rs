//! The finite-element shell of the whole wall (issue 13, DESIGN §4.2b): the sibling of the
//! ring in `structure/`, for the chamber's compliance, its buckling under suction and the
//! expelled volume without an effective width.
//!
//! Element: MITC4 (Dvorkin & Bathe 1984), the 4-node degenerated shell with five unknowns per
//! node (three translations, two rotations of the director) and the transverse shear strains
//! assumed from four tying points, which makes it free of shear locking and, on the smooth
//! meshes of the capsule, of membrane locking to the accuracy the obstacle course asks
//! (docs/physics.md "The finite-element shell" gives the choice against the alternatives).
//!
//! - [`mitc4`]: the element (geometry, strains, stiffness, surface load), linear.
//! - [`model`]: [`ShellStructure`], nodal triads, constraints (fixed translations, rotations
//!   about global axes, mirror symmetry), assembly over the free unknowns and the linear static
//!   solve by [`crate::linalg::SparseCholesky`] (symbolic analysis once).
//! - [`nonlinear`]: the total-Lagrangian element (large rotations of the director), energy,
//!   force and exact tangent, as an `assembly::ElementKernel`.
//! - [`pressure`]: the chamber pressure as a follower load on the deformed inner surface
//!   (work-conjugate to its enclosed volume), exact tangent, as an `assembly::ElementKernel`.
//! - [`volume`]: the volume enclosed by a closed quadrilateral surface with its exact gradient
//!   and Hessian (the chamber pressure's work-conjugate).
//!
//! Units SI. Verification: the linear obstacle course of MacNeal & Harder (1985) and
//! Belytschko et al. (1985) with its convergence curves (`obstacle_tests.rs`,
//! docs/validation.md). Layer: imports `linalg` and `assembly` (docs/architecture.md).

pub mod mitc4;
pub mod model;
pub mod nonlinear;
pub mod pressure;
pub mod volume;

pub use mitc4::{Mitc4Geometry, ShellMaterial, ELEMENT_DOFS, NODE_DOFS};
pub use model::{ShellError, ShellStructure};

#[cfg(test)]
mod compliance_tests;
#[cfg(test)]
mod obstacle_tests;
#[cfg(test)]
mod tests;
