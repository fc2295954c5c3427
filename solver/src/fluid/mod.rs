//! Fluid side of the thruster: chamber, nozzle, valve and vortex-ring over-pressure, and the
//! equation set that binds them to the body.
//!
//! Frames and signs (shared by every file in this folder and by `crate::body`):
//! - the body moves along +x, the nozzle points to −x;
//! - pressures are gauge, relative to the ambient pressure at the body (Pa);
//! - `Q_n` (m³/s) is the nozzle volume flow, positive out of the chamber (jet), negative for
//!   backflow; `Q_v` (m³/s) is the valve volume flow, positive into the chamber;
//! - chamber mass balance (incompressible water): dV_c/dt = Q_v − Q_n.
//!
//! Each component exposes its residual in implicit (DAE) form `F(y, ẏ) = 0` together with the
//! exact partial derivatives with respect to its own unknowns and the shared unknowns (chamber
//! pressure `p_c`, chamber volume and its rate, body speed `U`), so that a monolithic Newton can
//! assemble them: with a BDF formula ẏ = (a0 y + history)/h, the Jacobian block is
//! ∂F/∂y + (a0/h) ∂F/∂ẏ. The derivations are in `docs/physics.md §5`.
//!
//! Modules: [`equations`] (the whole fluid + body set, shared by the coupled and the
//! prescribed-volume models), [`chamber`] (mass balance), [`nozzle`] (unsteady quasi-1D Bernoulli, both
//! directions), [`valve`] (check valve with cracking pressure, lag and leakage), [`vortex`]
//! (slug model, formation time, exit over-pressure). The water, the parameter checks and the
//! smooth switching functions they share are in `crate::common`; the dense BDF2 in `crate::time`;
//! the prescribed-volume analysis in `crate::analyses`.

pub mod chamber;
pub mod equations;
pub mod nozzle;
pub mod valve;
pub mod vortex;
