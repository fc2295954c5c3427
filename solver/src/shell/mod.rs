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
//! - [`cap`]: the cap of the nozzle opening (fan from the loop's centroid), its volume with
//!   exact gradient and Hessian, and the pressure on it as an `assembly::ElementKernel`.
//! - [`core_contact`]: frictionless contact of the inner surface with the rigid central core
//!   (a capped cylinder on the axis), one unilateral pair per node, as an
//!   `assembly::ElementKernel`.
//! - [`compliance`]: the chamber volume, the pressure-volume path by load control and the
//!   critical (suction buckling) pressure by the stability of the equilibria.
//! - [`mitc4`]: the element (geometry, strains, stiffness, surface load), linear.
//! - [`model`]: [`ShellStructure`], nodal triads, constraints (fixed translations, rotations
//!   about global axes, mirror symmetry), assembly over the free unknowns and the linear static
//!   solve by [`crate::linalg::SparseCholesky`] (symbolic analysis once).
//! - [`newton`]: the sparse Newton driver (Cholesky where the tangent is positive definite,
//!   LU where not; symbolic analyses once) with the rotation update after every iteration.
//! - [`nonlinear`]: the total-Lagrangian element (large rotations of the director), energy,
//!   force and exact tangent, as an `assembly::ElementKernel`.
//! - [`pressure`]: the chamber pressure as a follower load on the deformed inner surface
//!   (work-conjugate to its enclosed volume), exact tangent, as an `assembly::ElementKernel`.
//! - [`rotations`]: the current nodal triads and their update by the incremental rotations
//!   (large rotations beyond the rotation vector's limit π).
//! - [`volume`]: the volume enclosed by a closed quadrilateral surface with its exact gradient
//!   and Hessian (the chamber pressure's work-conjugate).
//!
//! Units SI. Verification: the linear obstacle course of MacNeal & Harder (1985) and
//! Belytschko et al. (1985) with its convergence curves (`obstacle_tests.rs`,
//! docs/validation.md). Layer: imports `linalg` and `assembly` (docs/architecture.md).

pub mod cap;
pub mod compliance;
pub mod core_contact;
pub mod director;
pub mod law;
pub mod mitc4;
pub mod model;
pub mod newton;
pub mod nonlinear;
pub mod pressure;
pub mod rotations;
pub mod volume;

pub use cap::{CapPressureKernel, OpeningCap};
pub use law::ShellLaw;
pub use mitc4::{Mitc4Geometry, ShellMaterial, ELEMENT_DOFS, NODE_DOFS};
pub use model::{ShellError, ShellStructure};
pub use newton::{Chamber, NewtonReport, ShellConstraints, ShellNewton, ShellNewtonError};
pub use rotations::NodalTriads;

#[cfg(test)]
mod buckling_tests;
#[cfg(test)]
mod compliance_tests;
#[cfg(test)]
mod obstacle_tests;
#[cfg(test)]
mod tests;
