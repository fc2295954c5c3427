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

/// The integrands of the ledger at one time level (W); see [`EnergyLedger`] for each term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LedgerPowers {
    pub motor: f64,
    pub contact: f64,
    pub wall_viscous: f64,
    pub fluid_dissipation: f64,
    pub jet: f64,
    pub frame: f64,
    pub overpressure: f64,
    pub backflow_thrust: f64,
    pub drag: f64,
    pub ram: f64,
    pub leakage: f64,
    pub added_mass_variation: f64,
    pub jet_ground: f64,
}

/// Works and dissipations accumulated since t = 0 (J), trapezoidal in time, and the powers at
/// the current level (W). Two balances are kept (docs/physics.md §6.5):
///
/// ```text
/// body frame:   W_motor + W_frame = ΔE_body-frame + D_wall + D_fluid + D_impact + E_jet
/// ground frame: W_motor + W_o + W_back = ΔE_ground + D_wall + D_fluid + D_impact + E_jet,ground
///                                        + W_drag + D_ram + E_leak + E_am
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyLedger {
    /// ∫ Σ T_i dc/dt dt: work of the rod on the cables.
    pub motor_work: f64,
    /// ∫ Σ λ_k ∇g_k · q̇ dt: work of the contact forces on the wall (J). A rigid contact
    /// does none; the compliance of the wall pairs and their re-projection at each step
    /// (`structure::contact`, held geometry) do. It is in neither balance, so that the
    /// balances show it (docs/physics.md §4.10).
    pub contact_work: f64,
    /// ∫ f_visc · q̇ dt: Kelvin-Voigt dissipation in the wall.
    pub wall_dissipated: f64,
    /// ∫ (nozzle losses other than the jet's dynamic head + valve orifice loss) dt.
    pub fluid_dissipated: f64,
    /// ∫ exit_loss ½ρu² Q_n⁺ dt: kinetic energy carried away by the jet (body frame).
    pub jet_energy: f64,
    /// Σ ½ Δẋᵀ𝕄Δẋ: kinetic energy lost when a slack cable goes taut or a contact closes (a
    /// perfectly plastic impact, Carnot's theorem, over the backward-Euler step across the
    /// velocity jump: wall with its added mass and the nozzle column; body frame).
    pub impact_dissipated: f64,
    /// What the ground frame adds to the impact losses: ½ m_tot ΔU² − ρ L_col ΔQ_n ΔU of the
    /// velocity jumps (J).
    pub impact_dissipated_ground: f64,
    /// ∫ ρL_col (dU/dt) Q_n dt: work of the body frame's inertial force on the nozzle column
    /// (body frame only; in the ground frame it is part of the column's kinetic energy).
    pub frame_work: f64,
    /// ∫ (U A_n p_o − p_e Q_n) dt: work of the over-pressure thrust on the body less the exit
    /// pressure's work on the column (p_e = 0 in the coupled model). The over-pressure models
    /// the outer water's response to the forming ring; the model keeps no energy account of
    /// that water, so in the ground frame this is an input.
    pub overpressure_work: f64,
    /// ∫ U β ρ (Q_n⁻)²/A_n dt: work of the backflow-recovery force, an input likewise.
    pub backflow_work: f64,
    /// ∫ D U dt: work against the hydrodynamic drag.
    pub drag_work: f64,
    /// ∫ ½ ρ (Q_v⁺ + Q_n⁻) U² dt: dissipated when ingested water at rest is brought to U (half
    /// the ram-drag power; the other half is the kinetic energy the water brings into the
    /// chamber's ½ρV_c U²).
    pub ram_dissipated: f64,
    /// ∫ ½ ρ Q_v⁻ U² dt, Q_v⁻ = Q_v⁺ − Q_v: kinetic energy of the leakage, which leaves
    /// sideways at U.
    pub leakage_energy: f64,
    /// ∫ (−U F_var − ½ (dm_a/dt) U²) dt: the added-mass variation force's work beyond the
    /// change of ½ m_a U² (½ (dm_a/dt) U² with the force on, −½ (dm_a/dt) U² without).
    pub added_mass_variation_energy: f64,
    /// ∫ (exit_loss ½ρu² Q_n⁺ − U T_jet + ½ ρ Q_n⁺ U²) dt: the jet's kinetic-energy flux in the
    /// ground frame, ½ ρ Q_n (u − U)² for outflow with exit_loss 1.
    pub jet_energy_ground: f64,
    /// Kinetic + elastic energy of the body-frame ledger at t = 0.
    pub initial_energy: f64,
    /// ½ m_tot U² − ρ L_col Q_n U at t = 0 (the ground frame's extra kinetic energy).
    pub initial_ground_energy: f64,
    pub(super) powers: LedgerPowers,
}

impl EnergyLedger {
    /// Adds the trapezoidal integrals over a step of length `h` from the stored powers to
    /// `powers`, which become the stored ones.
    pub(super) fn integrate(&mut self, powers: LedgerPowers, h: f64, first_order: bool) {
        let (a, b) = (self.powers, powers);
        let t = |x: f64, y: f64| {
            if first_order {
                h * y
            } else {
                0.5 * h * (x + y)
            }
        };
        self.motor_work += t(a.motor, b.motor);
        self.contact_work += t(a.contact, b.contact);
        self.wall_dissipated += t(a.wall_viscous, b.wall_viscous);
        self.fluid_dissipated += t(a.fluid_dissipation, b.fluid_dissipation);
        self.jet_energy += t(a.jet, b.jet);
        self.frame_work += t(a.frame, b.frame);
        self.overpressure_work += t(a.overpressure, b.overpressure);
        self.backflow_work += t(a.backflow_thrust, b.backflow_thrust);
        self.drag_work += t(a.drag, b.drag);
        self.ram_dissipated += t(a.ram, b.ram);
        self.leakage_energy += t(a.leakage, b.leakage);
        self.added_mass_variation_energy += t(a.added_mass_variation, b.added_mass_variation);
        self.jet_energy_ground += t(a.jet_ground, b.jet_ground);
        self.powers = powers;
    }

    /// Every dissipation of the body-frame ledger: wall, fluid, impacts (J).
    pub fn dissipated(&self) -> f64 {
        self.wall_dissipated + self.fluid_dissipated + self.impact_dissipated
    }

    /// What the ground frame adds to the losses: drag work, ram dissipation, leakage and
    /// added-mass variation (J).
    pub fn ground_losses(&self) -> f64 {
        self.drag_work
            + self.impact_dissipated_ground
            + self.ram_dissipated
            + self.leakage_energy
            + self.added_mass_variation_energy
    }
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
    /// Where the integrator stands after a velocity jump (a cable engaging, a contact
    /// closing): the history is dropped while this is not [`Restart::None`].
    pub restart: Restart,
    pub energy: EnergyLedger,
}

/// The integrator's restart after a velocity jump (docs/physics.md §6.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Restart {
    /// BDF2 with its history.
    #[default]
    None,
    /// The next step is the backward-Euler step across the jump; its dissipation of the jump
    /// is booked as the impact loss.
    Jump,
    /// The next step is backward Euler again, so that BDF2 never differences across the jump.
    Settle,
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
    /// ½ m_tot U²: body, chamber water and added mass moving at U (J).
    pub body_kinetic: f64,
    /// −ρ L_col Q_n U: the cross term of the nozzle column's ground-frame kinetic energy (J).
    pub column_cross_kinetic: f64,
    /// motor work + frame work − (ΔE_kin + ΔE_el + dissipated + jet) (J), body frame.
    pub energy_balance: f64,
    /// |energy_balance| / max(|motor work| + |frame work|, |stored energy|) (−).
    pub relative_energy_balance_error: f64,
    /// motor + over-pressure + backflow work − (ΔE_ground + dissipated + ground jet + drag +
    /// ram + leakage + added-mass variation) (J), ground frame.
    pub energy_balance_ground: f64,
    /// |energy_balance_ground| / max(|motor| + |over-pressure| + |backflow work|, |ΔE_ground|)
    /// (−).
    pub relative_energy_balance_error_ground: f64,
    /// |(V_c − V_c0) − (W_v − W_n)| (m³): the volume ledger, both sides integrated by the one
    /// BDF formula, so round-off.
    pub mass_balance_residual: f64,
    /// |V_c − w A(q)| (m³): the volume constraint, met to Newton's tolerance.
    pub volume_constraint_residual: f64,
    pub formation_time: f64,
    pub newton_iterations: usize,
}

/// What the model did so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CoupledInfo {
    pub steps: usize,
    pub cut_steps: usize,
    /// Newton solves retried with a fresh Jacobian every iteration after simplified Newton
    /// stalled.
    pub full_newton_retries: usize,
    /// BDF2 steps taken again as a restart's backward-Euler step because the active set
    /// engaged a cable or closed a contact inside them (docs/physics.md §6.5).
    pub in_step_restarts: usize,
    /// Steps retaken shorter because they deepened the fresh contact penetration beyond
    /// `ContactParams::penetration_growth`.
    pub penetration_retakes: usize,
    /// Steps rejected by the local error control.
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub active_set_changes: usize,
    /// Largest relative energy balance error seen after the first 0.1 s (−): earlier, every
    /// energy is so small that the ratio says little.
    pub max_relative_energy_balance_error: f64,
    /// The same for the ground-frame balance (−).
    pub max_relative_energy_balance_error_ground: f64,
    /// Largest mass balance residual seen / largest expelled volume (−).
    pub max_relative_mass_balance_error: f64,
    /// Largest volume constraint residual seen / largest expelled volume (−).
    pub max_relative_volume_constraint_error: f64,
    /// Largest mass balance residual seen (m³).
    pub max_mass_balance_residual: f64,
    /// Largest volume constraint residual seen (m³).
    pub max_volume_constraint_residual: f64,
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
