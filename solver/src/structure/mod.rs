//! The wall as a finite-element ring (docs/physics.md §4).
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
//! (gauge constraints and dead loads), [`contact`] (the wall against the rigid core and itself),
//! [`inertia`] (lumped inertia kernel), [`added_mass`] (the water's added mass for the wall's
//! shape changes), [`ring`]
//! (discretised ring and geometric queries). The analyses that solve with these kernels
//! (statics, dynamic wall, modal) are in `crate::analyses`; the kernel trait and assembler in
//! `crate::assembly`; the cables in `crate::cables`. Derivations: docs/physics.md §4; verification:
//! docs/validation.md §2.
//!
//! A static contraction of the robot's ring (4 cables at 45°, 135°, ..., centred fairlead), solved
//! by `crate::analyses::statics`:
//! ```
//! use softjet_mesh::{ring_mesh, RingMeshParams};
//! use softjet_solver::cables::Cable;
//! use softjet_solver::analyses::{contraction_sweep, StaticParams};
//! use softjet_solver::structure::{RingModel, WallMaterial, WallSection};
//! let angles = (0..4).map(|k| std::f64::consts::FRAC_PI_4 * (1 + 2 * k) as f64).collect();
//! let mesh = ring_mesh(&RingMeshParams {
//!     mid_radius: 0.040 - 0.0025,
//!     attachment_angles_rad: angles,
//!     n_elements: 32,
//! })
//! .unwrap();
//! let ring = RingModel::new(mesh, WallMaterial::ecoflex_00_30(), WallSection::new(0.005, 0.03));
//! let cables: Vec<Cable> = ring
//!     .mesh
//!     .attachment_nodes
//!     .iter()
//!     .map(|&node| Cable::taut_at_reference(node, ring.mesh.nodes[node], [0.0, 0.0]))
//!     .collect();
//! let solutions =
//!     contraction_sweep(&ring, &cables, &[0.005, 0.010], StaticParams::default()).unwrap();
//! let last = &solutions[1];
//! assert!(last.enclosed_area < last.reference_area);
//! assert!(last.cables.iter().all(|c| c.taut && c.tension > 0.0));
//! ```

pub mod added_mass;
pub mod area;
pub mod beam;
pub mod constraints;
pub mod contact;
pub mod inertia;
pub mod ring;
pub mod section;

pub use added_mass::{AddedMass, AddedMassError, AddedMassKernel};
pub use area::SurfaceAreaKernel;
pub use area::{inner_area, inner_area_gradient_into, inner_area_hessian};
pub use beam::WallKernel;
pub use contact::{ContactKernel, ContactPair, ContactParams, ContactSet};
pub use inertia::InertiaKernel;
pub use ring::RingModel;
pub use section::{MaterialModel, WallMaterial, WallSection};
