//! The coupled model's prognostic state (plain data, what a checkpoint would hold), its energy
//! ledger, the per-step diagnostics, the solver counters, and the event kinds.

use crate::body::BodyForces;
use crate::fluid::vortex::PulseState;
use crate::structure::ContactSet;

/// Which switch an event is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// Cable `i`, taut, reaches zero tension.
    CableSlack(usize),
    /// Cable `i`, slack, reaches its length.
    CableTaut(usize),
    /// The valve's pressure difference crosses the cracking pressure.
    ValveCracking,
    /// The valve's pressure difference crosses the full-open pressure.
    ValveFullOpen,
    /// The nozzle flow changes direction.
    FlowReversal,
    /// The rod passes α = 2πk (contraction zero, dc/dt changes sign).
    RodTurn,
    /// The inner surface at node `i` touches the core or the wall.
    ContactTouch(usize),
    /// The contact force at node `i` reaches zero.
    ContactRelease(usize),
}

/// The state at the previous time level (for the two-step formula).
#[derive(Debug, Clone, PartialEq)]
pub struct PreviousLevel {
    /// h_{n−1} (s).
    pub step: f64,
    pub unknowns: Vec<f64>,
    pub wall_velocity: Vec<f64>,
}

/// Works and dissipations accumulated since t = 0 (J), trapezoidal in time, and the powers at
/// the current level (W).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyLedger {
    /// ∫ Σ T_i dc/dt dt: work of the rod on the cables.
    pub motor_work: f64,
    /// ∫ f_visc · q̇ dt: Kelvin-Voigt dissipation in the wall.
    pub wall_dissipated: f64,
    /// ∫ (nozzle losses other than the jet's dynamic head + valve orifice loss) dt.
    pub fluid_dissipated: f64,
    /// ∫ exit_loss ½ρu² Q_n⁺ dt: kinetic energy carried away by the jet.
    pub jet_energy: f64,
    /// Σ ½ m ġ²: kinetic energy lost when a slack cable goes taut or a contact closes (a
    /// perfectly plastic impact of the nodes involved, of effective mass m, closing the gap at
    /// rate ġ < 0).
    pub impact_dissipated: f64,
    /// Kinetic + elastic energy at t = 0.
    pub initial_energy: f64,
    pub(super) powers: [f64; 4],
}

/// Prognostic state (plain data).
#[derive(Debug, Clone, PartialEq)]
pub struct CoupledState {
    pub time: f64,
    /// All unknowns at `time` ([`DofMap`] order).
    pub unknowns: Vec<f64>,
    /// q̇ of the ring (from the BDF formula).
    pub wall_velocity: Vec<f64>,
    /// Cable active set.
    pub taut: Vec<bool>,
    /// Tracked contact pairs with their active flags (their forces are the unknowns of
    /// `DofMap::contacts`).
    pub contact: ContactSet,
    pub pulse: PulseState,
    pub previous: Option<PreviousLevel>,
    /// The level before `previous` (only its time step and unknowns are used: local error
    /// estimate).
    pub older: Option<PreviousLevel>,
    pub energy: EnergyLedger,
}

/// Derived quantities at the current level.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepDiagnostics {
    pub rod_angle: f64,
    pub contraction: f64,
    /// Σ T_i dc/dα (N m).
    pub rod_torque: f64,
    pub forces: BodyForces,
    pub acceleration: f64,
    pub wall_kinetic: f64,
    pub elastic: f64,
    /// ½ I Q_n².
    pub column_kinetic: f64,
    /// motor work − (ΔE_kin + ΔE_el + dissipated + jet) (J).
    pub energy_balance: f64,
    /// |energy_balance| / max(|motor work|, stored energy) (−).
    pub relative_energy_balance_error: f64,
    /// |(V_c − V_c0) − (W_v − W_n)| + |V_c − w A(q)| (m³).
    pub mass_balance_residual: f64,
    pub formation_time: f64,
    pub newton_iterations: usize,
}

/// What the model did so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CoupledInfo {
    pub steps: usize,
    pub cut_steps: usize,
    /// Steps rejected by the local error control.
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub active_set_changes: usize,
    /// Largest relative energy balance error seen after the first 0.1 s (−): earlier, every
    /// energy is so small that the ratio says little.
    pub max_relative_energy_balance_error: f64,
    /// Largest mass balance residual / max expelled volume seen (−).
    pub max_relative_mass_balance_error: f64,
    pub max_expelled_volume: f64,
    /// Accepted steps after which the inner-surface polygon crosses itself (with contact on,
    /// only by less than the penetration tolerance; without contact, a wall passing through
    /// itself).
    pub inner_crossing_steps: usize,
    /// Accepted steps after which the outer-surface polygon crosses itself: the fold in the
    /// notch at a pulled attachment, where the outer faces meet (not modelled as contact).
    pub outer_crossing_steps: usize,
    /// Time of the first inner crossing (s).
    pub first_inner_crossing_time: Option<f64>,
    /// Simulated time with at least one contact active (s).
    pub contact_time: f64,
    /// Largest contact force of one pair (N, on the slice).
    pub peak_contact_force: f64,
    /// Largest sum of the contact forces at one level (N).
    pub peak_total_contact_force: f64,
    /// Contacts that closed (inactive → active over a step).
    pub contact_touches: usize,
    /// Largest penetration of an accepted state, measured from both sides (m; 0 when nothing
    /// penetrates).
    pub max_penetration: f64,
    /// Times the tracked contact pairs changed so that the pattern was rebuilt.
    pub contact_rebuilds: usize,
    /// LU factorisations (fewer than Newton iterations with simplified Newton).
    pub factorisations: usize,
    pub assembly_s: f64,
    pub factorisation_s: f64,
    pub solve_s: f64,
}
