//! The wall as a finite-element ring (DESIGN §4.2).
//!
//! The cross-section of the wall at the cable plane is a closed planar ring on the mid-surface
//! radius `R_m = R_o − h/2`, discretised by geometrically exact 2-node Reissner beam elements
//! (extension, shear and bending, large rotations, one-point integration), unknowns
//! `(x, y, θ)` per node. The ring stands for an axial slice of width `w_eff`: stiffness, mass,
//! loads scale with it; areas are per slice (m²), volumes are `w_eff · A`.
//!
//! Sign conventions: the ring is numbered counter-clockwise; rotations and the section director
//! angle are counter-clockwise positive; the section normal `n` points inwards (towards the
//! chamber); the inner surface is at `z = +h/2` along `n`; curvature change `κ > 0` bends the
//! ring more strongly about its centre; the chamber pressure is positive when it pushes the
//! inner surface outwards; cable tensions are positive.
//!
//! Files: [`section`] (materials and section laws), [`beam`] (element kinematics and kernel),
//! [`area`] (enclosed area, exact gradient and Hessian, follower pressure), [`constraints`]
//! (gauge constraints and dead loads), [`assembly`] (kernel trait, sparse assembler),
//! [`ring`] (discretised ring and geometric queries), [`statics`], [`dynamics`], [`modal`].
//! The cables are in `crate::cables`. Derivations: docs/physics-ring.md.

pub mod area;
pub mod assembly;
pub mod beam;
pub mod constraints;
pub mod dynamics;
pub mod modal;
pub mod ring;
pub mod section;
pub mod statics;

pub use area::SurfaceAreaKernel;
pub use assembly::{ElementKernel, KernelError, SparseAssembler};
pub use beam::WallKernel;
pub use ring::RingModel;
pub use section::{MaterialModel, WallMaterial, WallSection};
pub use statics::{
    contraction_sweep, solve_static, StaticError, StaticInfo, StaticLoads, StaticParams,
    StaticSolution, StaticSolver,
};

#[cfg(test)]
mod tests;
