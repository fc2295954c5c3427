//! The coupled model (docs/physics.md §6): finite-element ring with tension-only cables, chamber,
//! nozzle, valve, vortex over-pressure and swimming body, advanced together in ONE implicit
//! Newton per step.
//!
//! Unknowns (contiguous ranges of [`DofMap`]):
//!
//! ```text
//! x = [ q (3 n_nodes: x, y, θ per node) | T (n_cables) |
//!       V_c, p_c, Q_n, Q_v, y_v, p_o, S, x_b, U, W_n, W_v ]
//! ```
//!
//! q the ring state, T the cable tensions (multipliers of the taut cables, pinned to 0 when
//! slack), V_c the chamber volume of the slice, p_c the chamber pressure (multiplier of the
//! volume constraint), Q_n nozzle flow (+ out), Q_v valve flow (+ in), y_v valve opening, p_o
//! exit over-pressure, S stroke ∫u dt, x_b and U body position and velocity (+x forward),
//! W_n = ∫Q_n dt and W_v = ∫Q_v dt (volume bookkeeping). The rod angle α(t) = α₀ + w t is
//! prescribed, or with the optional DC gearmotor ([`MotorParams`]) α and ω = dα/dt are unknowns
//! in a fourth range: dα/dt − ω = 0 and J dω/dt = τ_s (1 − ω/ω₀) − Σ T_i dc/dα (the cable
//! load through the rod). The cable contraction is c = 2 l |sin(α/2)| (`crate::rod`).
//!
//! Equations (rows in the same ranges):
//!
//! ```text
//! wall:   M q̈ + f_int(q) + f_visc(q, q̇) − p_c w ∂A/∂q + Σ_taut T_i ∂d_i/∂q = 0      (N)
//! cables: taut: d_i(q) − (L_i0 − c(t)) = 0;  slack: −T_i = 0                         (m)
//! V_c:    V_c − w A(q) = 0                                                            (m³)
//! p_c:    dV_c/dt − Q_v + Q_n = 0           (incompressible mass balance)             (m³/s)
//! Q_n:    nozzle momentum  I dQ_n/dt − (p_c − 0) + Δp_loss(Q_n) = 0                   (Pa)
//! Q_v:    valve orifice law, y_v: valve lag, p_o: over-pressure, S: dS/dt − Q_n/A_n
//! x_b:    dx_b/dt − U = 0,   U: body momentum (`crate::body`),   W: dW/dt − Q = 0
//! ```
//!
//! The fluid and body rows are the shared set `crate::fluid::equations` with the V_c row
//! `VolumeRow::Wall` (its −w A(q) part is the chamber coupling kernel's) and ambient nozzle
//! exit pressure; `kernels::FluidBodyKernel` only folds in the BDF rates and the row weights.
//!
//! A is the area enclosed by the inner surface of the ring (`structure::area`, exact gradient
//! and Hessian), w = w_eff the slice width. The pressure's generalised force on the wall,
//! p_c w ∂A/∂q, is the transpose of the volume constraint's gradient, so the coupling is
//! work-conjugate: the power the wall does on the water, −p_c dV_c/dt, is what the nozzle and
//! valve equations receive. The body sees the chamber volume V_body = V_c0,body + (V_c − w A₀),
//! i.e. the slice carries the volume change and the body's reference volume the rest.
//!
//! Time integration: variable-step BDF2 on every differential unknown, the wall as the
//! first-order system (q, v) with v eliminated, ż = (a0/h)(z − z_n) − (a2/h)(z_n − z_{n−1}),
//! a0 = (1+2ω)/(1+ω), a2 = ω²/(1+ω), ω = h/h_prev (first step BDF1). So v and q̈ are affine in
//! q_{n+1} and the Newton unknown is q_{n+1} alone. BDF2 for all (rather than Newmark for the
//! wall) because the fluid is a DAE of index up to 2 (p_c, p_o), which needs a stiffly
//! accurate method, and one formula for every unknown makes every linear row (mass balance,
//! W_n, W_v) hold to round-off after each Newton iteration, so the discrete mass balance
//! (V_c − V_c(0)) − (W_v − W_n) is exact. Its price is O(h²) numerical damping of the wall's
//! undamped high modes, which the Kelvin-Voigt viscosity damps physically anyway; it shows in
//! the energy balance as an O(h²) residue. Details and energy terms: docs/physics.md §6.
//!
//! Cables: active set per step (as in `structure::dynamics`): solve with the current set,
//! release taut cables with T < 0, engage slack ones with negative gap, re-solve. The Jacobian
//! pattern contains every cable entry whether taut or slack, so it never changes; pattern and
//! symbolic LU are built once (`structure::SparseAssembler`).
//!
//! Step control: fixed step with step cutting (halving) on Newton failure or active-set
//! cycling, growing back by doubling after successes; optionally local error control
//! (`IntegratorParams::error_tolerance`: the BDF2 error from the quadratic through the last
//! three levels). Event location (`events.rs`): steps end on cable slack/taut, the
//! valve's cracking and full-open pressures, nozzle flow reversal and rod turns.

mod channels;
mod checkpoint;
mod energy;
mod events;
mod kernels;
mod model;
mod params;
mod state;
mod step;
#[cfg(test)]
mod tests;

pub use model::{CoupledError, CoupledModel, StepFailure};
pub use params::{
    AddedMassParams, CoupledParams, IntegratorParams, MotorParams, RingParams, RodParams,
};
pub use state::{
    CoupledInfo, CoupledState, EnergyLedger, EventKind, LedgerPowers, StepDiagnostics,
};

pub use crate::assembly::DofMap;

/// Local positions of the fluid and body unknowns inside [`DofMap::fluid`]: the order of the
/// shared fluid-body equation set.
pub use crate::fluid::equations::index as fluid_index;

// The fluid adapter, for the test that both models' adapters see the same equations
// (`analyses::prescribed_volume`), and the chamber coupling, for the bordered LU's test on a
// real coupled matrix (`analyses::bordered_ring_tests`).
#[cfg(test)]
pub(crate) use kernels::{ChamberCouplingKernel, FluidBodyKernel, Rate, ROW_WEIGHTS};

/// Local positions of the rod unknowns inside [`DofMap::rod`] (motor model only).
pub mod rod_index {
    /// Rod angle α (rad).
    pub const ANGLE: usize = 0;
    /// Rod angular velocity ω (rad/s).
    pub const SPEED: usize = 1;
    /// Number of rod unknowns.
    pub const COUNT: usize = 2;
}
