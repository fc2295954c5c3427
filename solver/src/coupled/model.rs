//! The coupled model: parameters, plain-data state, the per-step Newton with the cable active
//! set and step cutting, energy and mass diagnostics, and the [`Model`] implementation.

use std::time::Instant;

use super::fluid_index as fi;
use super::kernels::{CableRodKernel, RodMotorKernel};
use super::kernels::{ChamberCouplingKernel, FluidBodyKernel, Rate};
use super::rod_index as ri;
use super::DofMap;
use crate::assembly::{
    assemble_residual_into, total_energy, ElementKernel, KernelError, SparseAssembler,
};
use crate::body::{Body, BodyForces, BodyParams};
use crate::cables::rod;
use crate::cables::{ActiveSetRule, Cable, CableKernel, CableMode};
use crate::common::{robot, ParamError, WaterParams};
use crate::fluid::nozzle::{Nozzle, NozzleParams};
use crate::fluid::valve::{Valve, ValveParams};
use crate::fluid::vortex::{PulseState, Vortex, VortexParams};
use crate::linalg::{ring_border, LinearSolveError};
use crate::structure::beam::ViscousVelocity;
use crate::structure::inertia::InertiaKernel;
use crate::structure::ring::first_self_intersection;
use crate::structure::{inner_area, RingModel, WallKernel, WallMaterial, WallSection};
use crate::time::bdf::{self, quadratic_extrapolation, ErrorEstimate};
use crate::time::newton::{self, Jacobian, NewtonError, NewtonParams, NewtonSystem};
use crate::time::{landing_step, Channel, Model, StepError, StepRecord};
use softjet_mesh::{ring_mesh, RingMeshError, RingMeshParams};

mod events;
pub use events::EventKind;

/// The wall ring and its cables.
#[derive(Debug, Clone, PartialEq)]
pub struct RingParams {
    /// Outer radius R_o (m). Default 0.040 (Table I). Valid: > thickness.
    pub outer_radius: f64,
    /// Wall thickness h (m). Default 0.005 (Table I). Valid: > 0.
    pub thickness: f64,
    /// Effective slice width w_eff (m). Default 0.032 ≈ 1e-4 / (0.8075 π 0.035²): the ring's
    /// A/A₀ at 28 mm contraction is 0.1925 (docs/validation.md §2), so the full stroke
    /// expels 100 ml (Table I). Valid: > 0.
    pub width: f64,
    /// Ring elements. Default 64. Valid: ≥ 3 and ≥ the number of cables.
    pub n_elements: usize,
    /// Wall material. Default EcoFlex 00-30 (neo-Hookean μ = 16 kPa, 1070 kg/m³, η = 500 Pa s).
    pub material: WallMaterial,
    /// Cable attachment angles (rad). Default 0°, 90°, 180°, 270° (4 equispaced cables, as a
    /// case without `wall.attachment_angles_deg`).
    pub attachment_angles: Vec<f64>,
    /// Fairlead point O (m). Default the centre.
    pub fairlead: [f64; 2],
    /// Shear correction factor k_s of the section (−). Default 5/6 (rectangle). Valid: (0, 1].
    pub shear_correction: f64,
}

impl Default for RingParams {
    fn default() -> Self {
        Self {
            outer_radius: robot::BODY_OUTER_RADIUS,
            thickness: robot::WALL_THICKNESS,
            width: robot::WALL_EFFECTIVE_WIDTH,
            n_elements: robot::RING_ELEMENTS,
            material: WallMaterial::ecoflex_00_30(),
            attachment_angles: robot::equispaced_angles(robot::CABLES),
            fairlead: [0.0, 0.0],
            shear_correction: robot::SHEAR_CORRECTION,
        }
    }
}

impl RingParams {
    /// Mid-surface radius R_m = R_o − h/2 (m).
    pub fn mid_radius(&self) -> f64 {
        self.outer_radius - 0.5 * self.thickness
    }

    /// The wall section: thickness, width and shear correction.
    pub fn section(&self) -> WallSection {
        WallSection {
            shear_correction: self.shear_correction,
            ..WallSection::new(self.thickness, self.width)
        }
    }

    /// The ring (mesh at R_m, material, [`Self::section`]) and its cables, just taut at rest
    /// from the fairlead. The one builder of every ring analysis (static, dynamic wall, swim,
    /// free inflation), so that all of them see the same wall.
    pub fn ring_and_cables(&self) -> Result<(RingModel, Vec<Cable>), RingMeshError> {
        let mesh = ring_mesh(&RingMeshParams {
            mid_radius: self.mid_radius(),
            attachment_angles_rad: self.attachment_angles.clone(),
            n_elements: self.n_elements,
        })?;
        let ring = RingModel::new(mesh, self.material, self.section());
        let cables = ring
            .mesh
            .attachment_nodes
            .iter()
            .map(|&node| Cable::taut_at_reference(node, ring.mesh.nodes[node], self.fairlead))
            .collect();
        Ok((ring, cables))
    }
}

/// The rod: prescribed angle α(t) = α₀ + w (t − t_s (1 − e^{−t/t_s})), i.e. the speed
/// w (1 − e^{−t/t_s}) spins up from rest with time constant t_s; contraction 2 l |sin(α/2)|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodParams {
    /// Rod length l (m). Default 0.014 (Table I). Valid: > 0.
    pub length: f64,
    /// Angular velocity w (rad/s). Default 3.76 (test 1, "1.88 Hz"). Valid: finite.
    pub angular_velocity: f64,
    /// Angle α₀ at t = 0 (rad). Default 0 (cables at full length).
    pub initial_angle: f64,
    /// Spin-up time constant t_s (s). Default 0.02 (lag w t_s = 0.075 rad afterwards). With
    /// t_s = 0 the rod starts at full speed, which jerks the resting wall (an impulsive cable
    /// pull: the attachment velocity jumps) and leaves an O(h) residue in the energy balance.
    /// Valid: ≥ 0.
    pub spin_up_time: f64,
    /// If set, the cables are let go at this time (s): c = 0 afterwards, so they go slack and
    /// the wall inflates freely (the free-inflation analysis). Default `None`.
    pub release_time: Option<f64>,
}

impl Default for RodParams {
    fn default() -> Self {
        Self {
            length: robot::ROD_LENGTH,
            angular_velocity: robot::ROD_ANGULAR_VELOCITY,
            initial_angle: 0.0,
            spin_up_time: 0.02,
            release_time: None,
        }
    }
}

/// Optional DC gearmotor driving the rod (docs/physics.md §6): linear torque-speed line
/// τ_m = τ_s (1 − ω/ω₀), loaded by the cables through dc/dα; rod inertia J (reflected rotor and
/// gear). Replaces the prescribed rod angle (and its spin-up) when set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    /// Unloaded speed ω₀ (rad/s). Default 85 rpm = 8.90 rad/s (Table I, 3 V; 169 rpm at 6 V).
    /// Valid: > 0.
    pub no_load_speed: f64,
    /// Stall torque τ_s (N m). Default 0.110 (Table I, 3 V; 0.192 at 6 V). Valid: > 0.
    pub stall_torque: f64,
    /// Inertia J on the rod shaft (kg m²). Default 1e-3 \[F\]: a small rotor (~1e-7 kg m²)
    /// through a ~100:1 gear; spin-up time J ω₀/τ_s ≈ 0.08 s. Valid: ≥ 0 (0: quasi-static,
    /// the speed then jumps at t = 0).
    pub inertia: f64,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            no_load_speed: 85.0 * std::f64::consts::TAU / 60.0,
            stall_torque: 0.110,
            inertia: 1e-3,
        }
    }
}

/// Time integration and Newton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorParams {
    /// Step h (s). Default 2e-3. Valid: > 0.
    pub time_step: f64,
    /// Newton iterations per solve. Default 25.
    pub max_newton_iterations: usize,
    /// Newton stops when every |Δx_i| ≤ tol (s_i + |x_i|), s_i a typical magnitude. Default 1e-9.
    pub tolerance: f64,
    /// Halvings of a step before giving up. Default 8.
    pub max_step_cuts: usize,
    /// Cable active-set changes per step before the step counts as failed. Default 8.
    pub max_active_set_changes: usize,
    /// Reuse the LU factors across Newton iterations and steps (same step size and cable set)
    /// while the update shrinks fast (×0.3 per iteration), refreshing them otherwise.
    /// Default true.
    pub simplified_newton: bool,
    /// Local error control: `Some(rtol)` adapts the step (at most `time_step`) so that the
    /// estimated BDF2 local error of every differential unknown stays below
    /// rtol (s_i + |x_i|). Default `None` (fixed step).
    pub error_tolerance: Option<f64>,
    /// Smallest step error control may choose (s). Default 1e-5.
    pub min_time_step: f64,
    /// Largest ratio of successive Newton updates accepted with reused factors (−).
    /// Default 0.3. Valid: (0, 1).
    pub refactor_ratio: f64,
    /// Factorise the Newton matrix as a banded wall block with a dense border
    /// (`structure::bordered`), linear in the ring size, instead of faer's general sparse LU.
    /// Default true.
    pub bordered_band_lu: bool,
    /// Shorten steps to end on cable slack/taut, valve corners, flow reversal and rod turns
    /// (`model::events`). Default true.
    pub event_location: bool,
}

impl Default for IntegratorParams {
    fn default() -> Self {
        Self {
            time_step: 2e-3,
            max_newton_iterations: 25,
            tolerance: 1e-9,
            max_step_cuts: 8,
            max_active_set_changes: 8,
            simplified_newton: true,
            refactor_ratio: 0.3,
            error_tolerance: None,
            min_time_step: 1e-5,
            event_location: true,
            bordered_band_lu: true,
        }
    }
}

/// Everything the coupled model needs, SI, no TOML.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoupledParams {
    pub ring: RingParams,
    pub rod: RodParams,
    pub water: WaterParams,
    pub nozzle: NozzleParams,
    pub valve: ValveParams,
    pub vortex: VortexParams,
    pub body: BodyParams,
    pub integrator: IntegratorParams,
    /// DC gearmotor; `None` (default): the rod angle is prescribed by `rod`.
    pub motor: Option<MotorParams>,
}

impl CoupledParams {
    /// The robot of Table I with Nozzle-1 at w = 3.76 rad/s (Table II test 1); every default.
    pub fn robot_test1() -> Self {
        Self::default()
    }
}

/// The coupled model failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoupledError {
    /// Cutting the step did not help (the CLI maps this to exit code 3).
    #[error(
        "coupled step failed at t = {time} s: no convergence after {cuts} step cuts down to \
         h = {time_step:.3e} s ({reason})"
    )]
    NoConvergence {
        time: f64,
        time_step: f64,
        cuts: usize,
        reason: StepFailure,
    },
    /// Bad parameters.
    #[error("invalid coupled model: {0}")]
    Invalid(String),
    #[error(transparent)]
    Fluid(#[from] ParamError),
}

/// Why one step attempt failed (the step is then cut).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepFailure {
    #[error(transparent)]
    Newton(#[from] NewtonError),
    #[error("cable active set did not settle after {changes} changes")]
    ActiveSetCycling { changes: usize },
}

/// The Newton system of one step: the model's residual and Jacobian in the step context
/// `ctx`, its assembler's factors, and its stage timers and counters.
struct StepProblem<'a> {
    model: &'a mut CoupledModel,
    ctx: &'a StepContext,
}

impl NewtonSystem for StepProblem<'_> {
    fn dimension(&self) -> usize {
        self.model.dofs.n_dofs()
    }

    fn evaluate(
        &mut self,
        x: &[f64],
        residual: &mut [f64],
        jacobian: bool,
    ) -> Result<(), KernelError> {
        self.model.evaluate(self.ctx, x, residual, jacobian)
    }

    fn factorise(&mut self) -> Result<(), LinearSolveError> {
        let m = &mut *self.model;
        let start = Instant::now();
        let factorised = m.assembler.factorise();
        m.info.factorisation_s += start.elapsed().as_secs_f64();
        m.info.factorisations += 1;
        m.factors_for = None;
        factorised?;
        m.factors_for = Some((self.ctx.rate_factor, self.ctx.modes.clone()));
        Ok(())
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        let m = &mut *self.model;
        let start = Instant::now();
        let solved = m.assembler.solve_factored_in_place(rhs);
        m.info.solve_s += start.elapsed().as_secs_f64();
        solved
    }

    /// max_i |δ_i| / (s_i + |x_i|), s_i the unknown's typical magnitude.
    fn update_norm(&self, delta: &[f64], x: &[f64]) -> (f64, usize) {
        let scales = &self.model.scales;
        let mut norm = 0.0;
        let mut worst = 0;
        for i in 0..x.len() {
            let scaled = delta[i].abs() / (scales[i] + x[i].abs());
            if scaled > norm {
                worst = i;
            }
            norm = f64::max(norm, scaled);
        }
        (norm, worst)
    }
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
    /// Σ ½ m ġ²: kinetic energy lost when a slack cable goes taut (a perfectly plastic
    /// impact of its attachment node, of lumped mass m, closing its gap at rate ġ < 0).
    pub impact_dissipated: f64,
    /// Kinetic + elastic energy at t = 0.
    pub initial_energy: f64,
    powers: [f64; 4],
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
    /// Accepted steps after which the inner or outer wall surface intersects itself (the
    /// model has no contact: such states are reported, not prevented).
    pub self_contact_steps: usize,
    /// Time of the first such step (s).
    pub first_self_contact_time: Option<f64>,
    /// LU factorisations (fewer than Newton iterations with simplified Newton).
    pub factorisations: usize,
    pub assembly_s: f64,
    pub factorisation_s: f64,
    pub solve_s: f64,
}

/// Largest ratio of successive steps h_{n+1}/h_n.
pub const MAX_STEP_RATIO: f64 = 2.0;

/// A solved step, not yet accepted.
struct Attempt {
    unknowns: Vec<f64>,
    context: StepContext,
    iterations: usize,
    active_set_changes: usize,
    event: Option<EventKind>,
}

/// Everything fixed during one step attempt.
pub(super) struct StepContext {
    time: f64,
    step: f64,
    rate_factor: f64,
    contraction: f64,
    pub(super) modes: Vec<CableMode>,
    viscous: ViscousVelocity,
    inertia_factor: f64,
    inertia_predictor: Vec<f64>,
    rates: [Rate; fi::COUNT],
    rod_rates: [Rate; ri::COUNT],
    pulse: PulseState,
}

/// The coupled model (see the module docs of `coupled`).
pub struct CoupledModel {
    params: CoupledParams,
    ring: RingModel,
    cables: Vec<Cable>,
    nozzle: Nozzle,
    valve: Valve,
    vortex: Vortex,
    body: Body,
    dofs: DofMap,
    masses: Vec<f64>,
    scales: Vec<f64>,
    assembler: SparseAssembler,
    reference_volume: f64,
    body_volume_offset: f64,
    state: CoupledState,
    /// ż of the fluid unknowns from the last step's BDF formula (zero at t = 0).
    rates: [f64; fi::COUNT],
    /// Step the error control proposes next (s); the fixed step without it.
    next_step: f64,
    /// Scratch: (BDF rate factor a0/h, cable modes) of the LU factors held by the assembler.
    factors_for: Option<(f64, Vec<CableMode>)>,
    last: StepDiagnostics,
    info: CoupledInfo,
    /// Every located event: the time its step ends (s) and what switched.
    events: Vec<(f64, EventKind)>,
}

impl CoupledModel {
    pub fn try_new(params: CoupledParams) -> Result<Self, CoupledError> {
        let rp = &params.ring;
        if !(rp.thickness > 0.0
            && rp.outer_radius > rp.thickness
            && rp.width > 0.0
            && rp.shear_correction > 0.0
            && rp.shear_correction <= 1.0)
        {
            return Err(CoupledError::Invalid(format!(
                "ring: need 0 < thickness ({}) < outer_radius ({}), width ({}) > 0 and \
                 shear_correction ({}) in (0, 1]",
                rp.thickness, rp.outer_radius, rp.width, rp.shear_correction
            )));
        }
        let ip = &params.integrator;
        if !(ip.time_step > 0.0
            && ip.tolerance > 0.0
            && ip.refactor_ratio > 0.0
            && ip.refactor_ratio < 1.0)
        {
            return Err(CoupledError::Invalid(format!(
                "integrator: time_step ({}) and tolerance ({}) must be > 0, refactor_ratio ({}) in (0, 1)",
                ip.time_step, ip.tolerance, ip.refactor_ratio
            )));
        }
        if !(params.rod.length > 0.0
            && params.rod.angular_velocity.is_finite()
            && params.rod.spin_up_time >= 0.0)
        {
            return Err(CoupledError::Invalid(format!(
                "rod: length {} must be > 0, angular velocity {} finite, spin-up time {} >= 0",
                params.rod.length, params.rod.angular_velocity, params.rod.spin_up_time
            )));
        }
        if let Some(m) = &params.motor {
            if !(m.no_load_speed > 0.0 && m.stall_torque > 0.0 && m.inertia >= 0.0) {
                return Err(CoupledError::Invalid(format!(
                    "motor: no-load speed {} and stall torque {} must be > 0, inertia {} >= 0",
                    m.no_load_speed, m.stall_torque, m.inertia
                )));
            }
            if params.rod.release_time.is_some() {
                return Err(CoupledError::Invalid(
                    "rod.release_time needs the prescribed rod (no motor)".to_string(),
                ));
            }
        }
        let (ring, cables) = rp
            .ring_and_cables()
            .map_err(|e| CoupledError::Invalid(format!("ring mesh: {e}")))?;
        let nozzle = Nozzle::try_new(params.nozzle, params.water)?;
        let valve = Valve::try_new(params.valve, params.water)?;
        let vortex = Vortex::try_new(params.vortex, params.water, nozzle.diameter())?;
        let body = Body::try_new(
            params.body,
            params.water,
            nozzle.area(),
            nozzle.internal_column_length(),
        )?;
        let dofs = DofMap::from_sizes(
            3 * ring.n_nodes(),
            cables.len(),
            fi::COUNT,
            if params.motor.is_some() { ri::COUNT } else { 0 },
        );
        let masses: Vec<f64> = ring
            .lumped_masses()
            .iter()
            .flat_map(|m| [m[0], m[0], m[1]])
            .collect();
        let mut scales = vec![0.0; dofs.n_dofs()];
        let r_m = rp.outer_radius - 0.5 * rp.thickness;
        for (k, s) in scales[dofs.wall.clone()].iter_mut().enumerate() {
            *s = if k % 3 == 2 { 1.0 } else { r_m };
        }
        scales[dofs.cables.clone()]
            .iter_mut()
            .for_each(|s| *s = 1.0);
        scales[dofs.fluid.clone()].copy_from_slice(&crate::fluid::equations::SCALES);
        scales[dofs.rod.clone()].iter_mut().for_each(|s| *s = 1.0);

        let q0 = ring.reference_state();
        let reference_volume = rp.width * inner_area(&ring, &q0);
        let mut unknowns = vec![0.0; dofs.n_dofs()];
        unknowns[dofs.wall.clone()].copy_from_slice(&q0);
        unknowns[dofs.fluid_dof(fi::VOLUME)] = reference_volume;
        if params.motor.is_some() {
            unknowns[dofs.rod.start + ri::ANGLE] = params.rod.initial_angle;
        }
        let n_ring = dofs.wall.len();

        let assembler = {
            let zero = vec![0.0; n_ring];
            let wall = WallKernel {
                ring: &ring,
                viscous: Some(ViscousVelocity {
                    velocity_offset: zero.clone(),
                    state_offset: zero.clone(),
                    rate: 1.0,
                }),
            };
            let inertia = InertiaKernel {
                masses: &masses,
                predictor: &zero,
                factor: 1.0,
            };
            let cable_kernel = CableKernel {
                cables: &cables,
                contraction: 0.0,
                modes: vec![CableMode::Taut; cables.len()],
                tension_offset: dofs.cables.start,
            };
            let coupling = ChamberCouplingKernel {
                ring: &ring,
                volume_dof: dofs.fluid_dof(fi::VOLUME),
                pressure_dof: dofs.fluid_dof(fi::PRESSURE),
            };
            let fluid = FluidBodyKernel {
                dofs: &dofs,
                nozzle: &nozzle,
                valve: &valve,
                vortex: &vortex,
                body: &body,
                pulse: PulseState::default(),
                rate_factor: 1.0,
                rates: [Rate::default(); fi::COUNT],
                body_volume_offset: 0.0,
            };
            let modes = vec![CableMode::Taut; cables.len()];
            let (cable_rod, motor) =
                motor_kernels(&params, &dofs, &modes, 1.0, [Rate::default(); 2]);
            let mut kernels: Vec<&dyn ElementKernel> =
                vec![&wall, &inertia, &cable_kernel, &coupling, &fluid];
            if let (Some(a), Some(b)) = (&cable_rod, &motor) {
                kernels.push(a);
                kernels.push(b);
            }
            let mut assembler = SparseAssembler::new(dofs.n_dofs(), &kernels);
            // Node 0 cuts the ring's wrap-around; the cables, chamber, fluid, body and rod
            // unknowns are the dense border (their rows and columns reach every wall dof).
            if params.integrator.bordered_band_lu {
                assembler
                    .use_bordered_band(&ring_border(ring.n_nodes(), dofs.n_dofs()))
                    .map_err(|e| CoupledError::Invalid(format!("bordered band LU: {e}")))?;
            }
            assembler
        };
        let body_volume_offset = params.body.reference_chamber_volume - reference_volume;
        let n_cables = cables.len();
        let mut model = Self {
            params,
            ring,
            cables,
            nozzle,
            valve,
            vortex,
            body,
            dofs,
            masses,
            scales,
            assembler,
            reference_volume,
            body_volume_offset,
            state: CoupledState {
                time: 0.0,
                unknowns,
                wall_velocity: vec![0.0; n_ring],
                taut: vec![true; n_cables],
                pulse: PulseState::default(),
                previous: None,
                older: None,
                energy: EnergyLedger::default(),
            },
            rates: [0.0; fi::COUNT],
            factors_for: None,
            next_step: 0.0,
            last: StepDiagnostics::default(),
            info: CoupledInfo::default(),
            events: Vec::new(),
        };
        model.next_step = model.params.integrator.time_step;
        let (kinetic, elastic) =
            model.wall_energies(&model.state.unknowns, &model.state.wall_velocity)?;
        model.state.energy.initial_energy = kinetic + elastic;
        model.last = model.diagnostics(0)?;
        Ok(model)
    }

    pub fn params(&self) -> &CoupledParams {
        &self.params
    }
    pub fn ring(&self) -> &RingModel {
        &self.ring
    }
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }
    pub fn state(&self) -> &CoupledState {
        &self.state
    }
    pub fn diagnostics_now(&self) -> &StepDiagnostics {
        &self.last
    }
    /// Every event located so far: the time its step ends on (s) and its kind.
    pub fn located_events(&self) -> &[(f64, EventKind)] {
        &self.events
    }

    pub fn info(&self) -> CoupledInfo {
        self.info
    }
    /// Mutable state (tests set up states with slack cables, backflow, open valve).
    #[cfg(test)]
    pub(super) fn state_mut(&mut self) -> &mut CoupledState {
        &mut self.state
    }
    /// The last assembled Jacobian, dense.
    #[cfg(test)]
    pub(super) fn jacobian_dense(&self) -> nalgebra::DMatrix<f64> {
        self.assembler.to_dense()
    }
    #[cfg(test)]
    pub(super) fn scales(&self) -> &[f64] {
        &self.scales
    }
    /// Chamber volume of the slice at rest w A₀ (m³).
    pub fn reference_volume(&self) -> f64 {
        self.reference_volume
    }
    /// Fluid/body unknown `k` ([`super::fluid_index`]) now.
    pub fn fluid(&self, k: usize) -> f64 {
        self.state.unknowns[self.dofs.fluid_dof(k)]
    }
    /// Cable tensions now (N).
    pub fn tensions(&self) -> &[f64] {
        &self.state.unknowns[self.dofs.cables.clone()]
    }

    /// Prescribed rod angle α(t) (rad), see [`RodParams`].
    pub fn rod_angle(&self, time: f64) -> f64 {
        let r = &self.params.rod;
        let ts = r.spin_up_time;
        let lag = if ts > 0.0 {
            ts * (-(-time / ts).exp_m1())
        } else {
            0.0
        };
        r.initial_angle + r.angular_velocity * (time - lag)
    }

    /// Cable contraction c(t) (m): 2 l |sin(α/2)|, and 0 after `release_time`.
    pub fn contraction(&self, time: f64) -> f64 {
        match self.params.rod.release_time {
            Some(t) if time > t => 0.0,
            _ => rod::contraction(self.params.rod.length, self.rod_angle(time)),
        }
    }

    /// Rod angle and angular velocity now (rad, rad/s): the unknowns with the motor, the
    /// prescribed programme otherwise.
    pub fn rod_now(&self) -> (f64, f64) {
        self.rod_at(&self.state.unknowns, self.state.time)
    }

    /// Rod angle and angular velocity (rad, rad/s) of the unknowns `x` at `time`: `x`'s rod
    /// unknowns with the motor, the prescribed programme at `time` otherwise.
    fn rod_at(&self, x: &[f64], time: f64) -> (f64, f64) {
        if self.params.motor.is_some() {
            let i = self.dofs.rod.start;
            (x[i + ri::ANGLE], x[i + ri::SPEED])
        } else {
            (self.rod_angle(time), self.rod_speed(time))
        }
    }

    /// Cable contraction c (m) and its rate dc/dt (m/s) of the unknowns `x` at `time`
    /// ([`Self::rod_at`]); both 0 after the prescribed rod's `release_time`.
    fn contraction_at(&self, x: &[f64], time: f64) -> (f64, f64) {
        let released = matches!(self.params.rod.release_time, Some(t) if time > t);
        if released && self.params.motor.is_none() {
            return (0.0, 0.0);
        }
        let (angle, speed) = self.rod_at(x, time);
        let l = self.params.rod.length;
        (
            rod::contraction(l, angle),
            rod::contraction_slope(l, angle) * speed,
        )
    }

    /// Prescribed rod angular velocity dα/dt (rad/s).
    pub fn rod_speed(&self, time: f64) -> f64 {
        let r = &self.params.rod;
        let ts = r.spin_up_time;
        let ramp = if ts > 0.0 {
            -(-time / ts).exp_m1()
        } else {
            1.0
        };
        r.angular_velocity * ramp
    }

    /// Builds the step context for a step of length `h` from the current state.
    pub(super) fn context(&self, h: f64) -> StepContext {
        let s = &self.state;
        let (a0, a2) = bdf::coefficients(h, s.previous.as_ref().map(|p| p.step));
        let c = a0 / h;
        let history = |now: &[f64], before: Option<&[f64]>, i: usize| match before {
            Some(b) => -a2 / h * (now[i] - b[i]),
            None => 0.0,
        };
        let prev_x = s.previous.as_ref().map(|p| p.unknowns.as_slice());
        let prev_v = s.previous.as_ref().map(|p| p.wall_velocity.as_slice());
        let n_ring = self.dofs.wall.len();
        let beta_q: Vec<f64> = (0..n_ring)
            .map(|i| history(&s.unknowns, prev_x, i))
            .collect();
        let beta_v: Vec<f64> = (0..n_ring)
            .map(|i| history(&s.wall_velocity, prev_v, i))
            .collect();
        // v = c (q − q_n) + β_q;  q̈ = c (v − v_n) + β_v = c² (q − q*) with
        // q* = q_n − (c β_q − c v_n + β_v)/c².
        let predictor: Vec<f64> = (0..n_ring)
            .map(|i| s.unknowns[i] - (c * beta_q[i] - c * s.wall_velocity[i] + beta_v[i]) / (c * c))
            .collect();
        let viscous = ViscousVelocity {
            velocity_offset: beta_q,
            state_offset: s.unknowns[..n_ring].to_vec(),
            rate: c,
        };
        let mut rates = [Rate::default(); fi::COUNT];
        for (k, rate) in rates.iter_mut().enumerate() {
            let i = self.dofs.fluid_dof(k);
            *rate = Rate {
                start: s.unknowns[i],
                history: history(&s.unknowns, prev_x, i),
            };
        }
        let mut rod_rates = [Rate::default(); ri::COUNT];
        for (k, rate) in rod_rates.iter_mut().enumerate().take(self.dofs.rod.len()) {
            let i = self.dofs.rod.start + k;
            *rate = Rate {
                start: s.unknowns[i],
                history: history(&s.unknowns, prev_x, i),
            };
        }
        let mut pulse = s.pulse;
        let u = self.nozzle.velocity(self.fluid(fi::NOZZLE_FLOW));
        self.vortex
            .begin_step(&mut pulse, self.fluid(fi::STROKE), u, s.time);
        let time = s.time + h;
        let contraction = if self.params.motor.is_some() {
            // Predicted from the current rod state (the rod is an unknown).
            let (angle, speed) = self.rod_now();
            rod::contraction(self.params.rod.length, angle + h * speed)
        } else {
            self.contraction(time)
        };
        // A taut cable whose gap at the start of the step exceeds twice what the rod can pay
        // out in the step (|dc/dt| ≤ l w) was let go (release): start it slack rather than
        // let Newton pull the wall out to the cable's length in one step.
        let top_speed = match &self.params.motor {
            Some(m) => m.no_load_speed,
            None => self.params.rod.angular_velocity.abs(),
        };
        let step_change = self.params.rod.length * top_speed * h;
        let gaps = CableKernel {
            cables: &self.cables,
            contraction,
            modes: Vec::new(),
            tension_offset: self.dofs.cables.start,
        };
        let modes = (0..self.cables.len())
            .map(|i| {
                let x = self
                    .ring
                    .node_position(&s.unknowns, self.cables[i].attachment_node);
                if s.taut[i] && gaps.gap(i, x) <= 2.0 * step_change + 1e-12 {
                    CableMode::Taut
                } else {
                    CableMode::Slack
                }
            })
            .collect();
        StepContext {
            time,
            step: h,
            rate_factor: c,
            contraction,
            modes,
            viscous,
            inertia_factor: c * c,
            inertia_predictor: predictor,
            rates,
            rod_rates,
            pulse,
        }
    }

    /// Assembles residual and Jacobian of the step problem at `x`.
    #[cfg(test)]
    pub(super) fn assemble(
        &mut self,
        ctx: &StepContext,
        x: &[f64],
        residual: &mut [f64],
    ) -> Result<(), KernelError> {
        self.evaluate(ctx, x, residual, true)
    }

    /// The residual of the step problem at `x` alone (Newton's residual-only path).
    #[cfg(test)]
    pub(super) fn residual(
        &mut self,
        ctx: &StepContext,
        x: &[f64],
        residual: &mut [f64],
    ) -> Result<(), KernelError> {
        self.evaluate(ctx, x, residual, false)
    }

    /// Residual at `x`, and the Jacobian values into the assembler when `jacobian`.
    fn evaluate(
        &mut self,
        ctx: &StepContext,
        x: &[f64],
        residual: &mut [f64],
        jacobian: bool,
    ) -> Result<(), KernelError> {
        let start = Instant::now();
        let wall = WallKernel {
            ring: &self.ring,
            viscous: Some(ctx.viscous.clone()),
        };
        let inertia = InertiaKernel {
            masses: &self.masses,
            predictor: &ctx.inertia_predictor,
            factor: ctx.inertia_factor,
        };
        let motor_on = self.params.motor.is_some();
        let cable_kernel = CableKernel {
            cables: &self.cables,
            // With the motor the contraction c(α) enters through `CableRodKernel`.
            contraction: if motor_on { 0.0 } else { ctx.contraction },
            modes: ctx.modes.clone(),
            tension_offset: self.dofs.cables.start,
        };
        let coupling = ChamberCouplingKernel {
            ring: &self.ring,
            volume_dof: self.dofs.fluid_dof(fi::VOLUME),
            pressure_dof: self.dofs.fluid_dof(fi::PRESSURE),
        };
        let fluid = FluidBodyKernel {
            dofs: &self.dofs,
            nozzle: &self.nozzle,
            valve: &self.valve,
            vortex: &self.vortex,
            body: &self.body,
            pulse: ctx.pulse,
            rate_factor: ctx.rate_factor,
            rates: ctx.rates,
            body_volume_offset: self.body_volume_offset,
        };
        let (cable_rod, motor) = motor_kernels(
            &self.params,
            &self.dofs,
            &ctx.modes,
            ctx.rate_factor,
            ctx.rod_rates,
        );
        let mut kernels: Vec<&dyn ElementKernel> =
            vec![&wall, &inertia, &cable_kernel, &coupling, &fluid];
        if let (Some(a), Some(b)) = (&cable_rod, &motor) {
            kernels.push(a);
            kernels.push(b);
        }
        let result = if jacobian {
            self.assembler.assemble(&kernels, x, residual)
        } else {
            assemble_residual_into(&kernels, x, residual)
        };
        self.info.assembly_s += start.elapsed().as_secs_f64();
        result
    }

    /// Newton on the step problem from `x` (the shared `time::newton`); returns the
    /// iterations. With `IntegratorParams::simplified_newton` the LU factors are reused while
    /// each update is at most `refactor_ratio` times the previous one, else refreshed.
    fn newton(&mut self, ctx: &StepContext, x: &mut [f64]) -> Result<usize, StepFailure> {
        let ip = self.params.integrator;
        // Factors from an earlier step are reusable only for the same BDF rate factor a0/h
        // (step size and formula) and cable set.
        let reusable = match &self.factors_for {
            Some((rate, modes)) => {
                (rate - ctx.rate_factor).abs() <= 1e-6 * ctx.rate_factor && *modes == ctx.modes
            }
            None => false,
        };
        let params = NewtonParams {
            tolerance: ip.tolerance,
            max_iterations: ip.max_newton_iterations,
            jacobian: if ip.simplified_newton {
                Jacobian::Simplified {
                    refactor_ratio: ip.refactor_ratio,
                    factors_current: reusable,
                }
            } else {
                Jacobian::Full
            },
            min_step_fraction: 1.0,
        };
        let time = ctx.time;
        let info = newton::solve(&mut StepProblem { model: self, ctx }, x, &params, time)?;
        Ok(info.iterations)
    }

    /// Cable set after a solve: release taut cables in compression, engage slack ones that
    /// would be stretched. Returns whether anything changed.
    fn update_active_set(&self, ctx: &mut StepContext, x: &[f64]) -> bool {
        let contraction = self.contraction_at(x, ctx.time).0;
        let kernel = CableKernel {
            cables: &self.cables,
            contraction,
            modes: Vec::new(),
            tension_offset: self.dofs.cables.start,
        };
        let mut taut: Vec<bool> = ctx.modes.iter().map(|m| *m == CableMode::Taut).collect();
        let gap = |i: usize| {
            let node = self.cables[i].attachment_node;
            kernel.gap(i, self.ring.node_position(x, node))
        };
        let tension = |i: usize| x[self.dofs.cables.start + i];
        // The tension of a released cable stays in the iterate: its row −T = 0 is linear, so
        // the next Newton iteration zeroes it.
        let changed = ActiveSetRule::EXACT.update(&mut taut, tension, gap, |_| {});
        for (mode, t) in ctx.modes.iter_mut().zip(taut) {
            *mode = if t { CableMode::Taut } else { CableMode::Slack };
        }
        changed
    }

    /// The step of length `h` solved with the cable set it starts with: unknowns, context and
    /// Newton iterations.
    fn solve_fixed_set(&mut self, h: f64) -> Result<(Vec<f64>, StepContext, usize), StepFailure> {
        let ctx = self.context(h);
        // Initial guess: quadratic extrapolation through the last three levels (error O(h³)),
        // linear through two after a (re)start.
        let s = &self.state;
        let mut x = s.unknowns.clone();
        match (&s.previous, &s.older) {
            (Some(p1), Some(p2)) => {
                let [l0, l1, l2] = quadratic_extrapolation(h, p1.step, p2.step);
                for ((xi, a), b) in x.iter_mut().zip(&p1.unknowns).zip(&p2.unknowns) {
                    *xi = l0 * *xi + l1 * a + l2 * b;
                }
            }
            (Some(p1), None) => {
                let omega = h / p1.step;
                for (xi, p) in x.iter_mut().zip(&p1.unknowns) {
                    *xi += omega * (*xi - p);
                }
            }
            _ => {}
        }
        let iterations = self.newton(&ctx, &mut x)?;
        Ok((x, ctx, iterations))
    }

    /// One step attempt of at most `h`: shortened to the earliest event inside it when event
    /// location is on, then the cable active set settled. On success the new unknowns,
    /// context, Newton iterations, active-set changes and the located event.
    fn attempt(&mut self, h: f64) -> Result<Attempt, StepFailure> {
        let (x, ctx, iterations) = self.solve_fixed_set(h)?;
        let (mut x, mut ctx, spent, event) = if self.params.integrator.event_location {
            self.locate_event(h, x, ctx)
        } else {
            (x, ctx, 0, None)
        };
        let mut iterations = iterations + spent;
        for changes in 0..=self.params.integrator.max_active_set_changes {
            if changes > 0 {
                iterations += self.newton(&ctx, &mut x)?;
            }
            if !self.update_active_set(&mut ctx, &x) {
                return Ok(Attempt {
                    unknowns: x,
                    context: ctx,
                    iterations,
                    active_set_changes: changes,
                    event,
                });
            }
        }
        Err(StepFailure::ActiveSetCycling {
            changes: self.params.integrator.max_active_set_changes,
        })
    }

    /// Advances by exactly `dt` (the caller chooses dt ≤ the integrator's step), in one step
    /// unless an event, a failed Newton (the step is halved, then grows back by doubling) or
    /// the error control ask for shorter ones. Successive steps never grow by more than
    /// [`MAX_STEP_RATIO`] (variable-step BDF2 is zero-stable for ratios below 1 + √2).
    pub fn advance(&mut self, dt: f64) -> Result<(), CoupledError> {
        let t_end = self.state.time + dt;
        // The step the failures (halving) and the error control allow.
        let mut h = dt;
        let mut cuts = 0;
        while self.state.time < t_end - 1e-12 * dt.max(1e-300) {
            let remaining = t_end - self.state.time;
            let mut cap = h;
            if let Some(prev) = &self.state.previous {
                cap = cap.min(MAX_STEP_RATIO * prev.step);
            }
            // Land on t_end without a sliver step: the last two steps share what is left.
            let step = landing_step(remaining, cap);
            let attempt = match self.attempt(step) {
                Ok(attempt) => attempt,
                Err(reason) => {
                    cuts += 1;
                    if cuts > self.params.integrator.max_step_cuts {
                        return Err(CoupledError::NoConvergence {
                            time: self.state.time,
                            time_step: step,
                            cuts: cuts - 1,
                            reason,
                        });
                    }
                    h = 0.5 * step;
                    continue;
                }
            };
            let taken = attempt.context.step;
            let ip = self.params.integrator;
            if let Some(rtol) = ip.error_tolerance {
                let err = self.local_error(&attempt.unknowns, taken, rtol);
                let factor = (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 2.0);
                if err > 1.0 && taken > ip.min_time_step {
                    self.info.rejected_steps += 1;
                    h = (taken * factor).max(ip.min_time_step);
                    continue;
                }
                self.accept_attempt(attempt)?;
                self.next_step = (taken * factor).clamp(ip.min_time_step, ip.time_step);
                h = self.next_step;
                cuts = 0;
                continue;
            }
            self.accept_attempt(attempt)?;
            if cuts > 0 {
                self.info.cut_steps += 1;
                h *= 2.0;
                cuts -= 1;
            }
        }
        Ok(())
    }

    fn accept_attempt(&mut self, attempt: Attempt) -> Result<(), CoupledError> {
        self.info.active_set_changes += attempt.active_set_changes;
        let event = attempt.event;
        if let Some(kind) = event {
            self.events.push((attempt.context.time, kind));
        }
        let impact = self.impact_loss(&attempt.unknowns, &attempt.context);
        self.accept(attempt.unknowns, attempt.context, attempt.iterations)?;
        if impact > 0.0 {
            self.state.energy.impact_dissipated += impact;
            self.last = self.diagnostics(self.last.newton_iterations)?;
        }
        // A cable that goes taut stops its node (a velocity jump): BDF2 restarts after it.
        if matches!(event, Some(EventKind::CableTaut(_))) {
            self.state.previous = None;
        }
        if event.is_some() {
            // The solution's higher derivatives jump at an event: the error estimate must
            // not reach across it (its quadratic through three levels would see the jump).
            self.state.older = None;
        }
        Ok(())
    }

    /// Kinetic energy lost (J) by the cables that are slack now and taut at the end of the
    /// step to `x` (context `ctx`): Σ ½ m ġ² over those closing their gap (ġ < 0), with m the
    /// attachment node's lumped mass and ġ = −dc/dt − e·v the gap rate with the node's
    /// velocity v now (before the impact) and the rod's dc/dt at the step's end (after a rod
    /// turn, which is where the cables re-engage); e is the unit vector from the fairlead to
    /// the node. With lumped masses the plastic impulse stops the node alone, so this is the
    /// loss of the discrete system as h → 0 (docs/physics.md §6.8).
    fn impact_loss(&self, x: &[f64], ctx: &StepContext) -> f64 {
        let s = &self.state;
        let contraction_rate = self.contraction_at(x, ctx.time).1;
        let mut loss = 0.0;
        for (i, mode) in ctx.modes.iter().enumerate() {
            if s.taut[i] || *mode != CableMode::Taut {
                continue;
            }
            let node = self.cables[i].attachment_node;
            let x = self.ring.node_position(&s.unknowns, node);
            let o = self.cables[i].fairlead;
            let d = (x[0] - o[0]).hypot(x[1] - o[1]);
            let v = [s.wall_velocity[3 * node], s.wall_velocity[3 * node + 1]];
            let along = ((x[0] - o[0]) * v[0] + (x[1] - o[1]) * v[1]) / d;
            let gap_rate = -contraction_rate - along;
            if gap_rate < 0.0 {
                loss += 0.5 * self.masses[3 * node] * gap_rate * gap_rate;
            }
        }
        loss
    }

    /// Estimated BDF2 local error of a candidate `x` for a step `h`, scaled by
    /// rtol (s_i + |x_i|) and maximised over the differential unknowns (wall, Q_n, y_v, S,
    /// x_b, U, W_n, W_v, V_c and the rod; not the multipliers p_c, p_o, Q_v, T). y''' comes from
    /// the quadratic through the last three levels: x − x_pred = (y'''/6) Π_k (t − t_k); the
    /// variable-step BDF2 error is (1+ω)²/(6ω(1+2ω)) h³ y''' (`time::bdf::ErrorEstimate`). 0 until
    /// three levels exist.
    fn local_error(&self, x: &[f64], h: f64, rtol: f64) -> f64 {
        let s = &self.state;
        let (Some(p1), Some(p2)) = (&s.previous, &s.older) else {
            return 0.0;
        };
        let estimate = ErrorEstimate::new(h, p1.step, p2.step);
        let algebraic =
            [fi::PRESSURE, fi::OVERPRESSURE, fi::VALVE_FLOW].map(|k| self.dofs.fluid_dof(k));
        let mut worst: f64 = 0.0;
        for (i, &xi) in x.iter().enumerate() {
            if self.dofs.cables.contains(&i) || algebraic.contains(&i) {
                continue;
            }
            let lte = estimate.error(xi, [s.unknowns[i], p1.unknowns[i], p2.unknowns[i]]);
            worst = worst.max(lte / (rtol * (self.scales[i] + xi.abs())));
        }
        worst
    }

    fn accept(
        &mut self,
        x: Vec<f64>,
        ctx: StepContext,
        iterations: usize,
    ) -> Result<(), CoupledError> {
        let n_ring = self.dofs.wall.len();
        let v: Vec<f64> = (0..n_ring)
            .map(|i| {
                ctx.viscous.velocity_offset[i]
                    + ctx.rate_factor * (x[i] - ctx.viscous.state_offset[i])
            })
            .collect();
        let i0 = self.dofs.fluid.start;
        self.rates = std::array::from_fn(|k| {
            ctx.rate_factor * (x[i0 + k] - ctx.rates[k].start) + ctx.rates[k].history
        });
        let old_x = std::mem::replace(&mut self.state.unknowns, x);
        let old_v = std::mem::replace(&mut self.state.wall_velocity, v);
        self.state.older = self.state.previous.take();
        self.state.previous = Some(PreviousLevel {
            step: ctx.step,
            unknowns: old_x,
            wall_velocity: old_v,
        });
        self.state.time = ctx.time;
        self.state.taut = ctx.modes.iter().map(|m| *m == CableMode::Taut).collect();
        let mut pulse = ctx.pulse;
        let u = self.nozzle.velocity(self.fluid(fi::NOZZLE_FLOW));
        self.vortex.end_step(&mut pulse, u);
        self.state.pulse = pulse;
        let old_powers = self.state.energy.powers;
        let powers = self.powers(&ctx)?;
        let e = &mut self.state.energy;
        let half = 0.5 * ctx.step;
        e.motor_work += half * (old_powers[0] + powers[0]);
        e.wall_dissipated += half * (old_powers[1] + powers[1]);
        e.fluid_dissipated += half * (old_powers[2] + powers[2]);
        e.jet_energy += half * (old_powers[3] + powers[3]);
        e.powers = powers;
        self.info.steps += 1;
        self.info.newton_iterations += iterations;
        self.last = self.diagnostics(iterations)?;
        if self.state.time > 0.1 {
            self.info.max_relative_energy_balance_error = self
                .info
                .max_relative_energy_balance_error
                .max(self.last.relative_energy_balance_error);
        }
        let q = &self.state.unknowns[self.dofs.wall.clone()];
        let h_wall = self.params.ring.thickness;
        let touches = [0.5 * h_wall, -0.5 * h_wall]
            .iter()
            .any(|&z| first_self_intersection(&self.ring.surface_points(q, z)).is_some());
        if touches {
            self.info.self_contact_steps += 1;
            self.info
                .first_self_contact_time
                .get_or_insert(self.state.time);
        }
        let expelled = self.reference_volume - self.fluid(fi::VOLUME);
        self.info.max_expelled_volume = self.info.max_expelled_volume.max(expelled);
        if self.info.max_expelled_volume > 0.0 {
            self.info.max_relative_mass_balance_error = self
                .info
                .max_relative_mass_balance_error
                .max(self.last.mass_balance_residual / self.info.max_expelled_volume);
        }
        Ok(())
    }

    /// [motor, wall viscous, fluid dissipation, jet energy flux] powers (W) at the new level.
    fn powers(&self, ctx: &StepContext) -> Result<[f64; 4], CoupledError> {
        let q = &self.state.unknowns[self.dofs.wall.clone()];
        let v = &self.state.wall_velocity;
        let c_rate = self.contraction_at(&self.state.unknowns, self.state.time).1;
        let motor: f64 = self.tensions().iter().map(|t| t * c_rate).sum();
        let viscous = WallKernel {
            ring: &self.ring,
            viscous: Some(ViscousVelocity {
                velocity_offset: v.clone(),
                state_offset: q.to_vec(),
                rate: 0.0,
            }),
        };
        let n = q.len();
        let mut total = vec![0.0; n];
        let mut elastic = vec![0.0; n];
        let kernel_error = |e: KernelError| CoupledError::Invalid(format!("energy: {e}"));
        assemble_residual_into(&[&viscous], q, &mut total).map_err(kernel_error)?;
        assemble_residual_into(&[&WallKernel::elastic(&self.ring)], q, &mut elastic)
            .map_err(kernel_error)?;
        let wall: f64 = (0..n).map(|i| (total[i] - elastic[i]) * v[i]).sum();
        let (jet, nozzle_loss) = self.nozzle.loss_power(self.fluid(fi::NOZZLE_FLOW));
        let valve_loss = self
            .valve
            .dissipation(self.fluid(fi::OPENING), self.fluid(fi::PRESSURE));
        let _ = ctx;
        Ok([motor, wall, nozzle_loss + valve_loss, jet])
    }

    fn wall_energies(&self, x: &[f64], v: &[f64]) -> Result<(f64, f64), CoupledError> {
        let kinetic = 0.5
            * v.iter()
                .zip(&self.masses)
                .map(|(v, m)| m * v * v)
                .sum::<f64>();
        let elastic = total_energy(
            &[&WallKernel::elastic(&self.ring)],
            &x[self.dofs.wall.clone()],
        )
        .map_err(|e| CoupledError::Invalid(format!("elastic energy: {e}")))?;
        Ok((kinetic, elastic))
    }

    fn diagnostics(&self, newton_iterations: usize) -> Result<StepDiagnostics, CoupledError> {
        let s = &self.state;
        let (wall_kinetic, elastic) = self.wall_energies(&s.unknowns, &s.wall_velocity)?;
        let qn = self.fluid(fi::NOZZLE_FLOW);
        let column_kinetic = 0.5 * self.nozzle.inertance() * qn * qn;
        let e = &s.energy;
        let stored = wall_kinetic + elastic + column_kinetic - e.initial_energy;
        let energy_balance = e.motor_work
            - stored
            - e.wall_dissipated
            - e.fluid_dissipated
            - e.impact_dissipated
            - e.jet_energy;
        let scale = e.motor_work.abs().max(stored.abs());
        let (alpha, _) = self.rod_now();
        let slope = rod::contraction_slope(self.params.rod.length, alpha);
        let rates: [Rate; fi::COUNT] = std::array::from_fn(|k| Rate {
            start: 0.0,
            history: self.rates[k],
        });
        let fluid = FluidBodyKernel {
            dofs: &self.dofs,
            nozzle: &self.nozzle,
            valve: &self.valve,
            vortex: &self.vortex,
            body: &self.body,
            pulse: s.pulse,
            rate_factor: 0.0,
            rates,
            body_volume_offset: self.body_volume_offset,
        };
        let local = &s.unknowns[self.dofs.fluid.clone()];
        let forces = self.body.forces(&fluid.body_inputs(local));
        let area_volume =
            self.params.ring.width * inner_area(&self.ring, &s.unknowns[self.dofs.wall.clone()]);
        let v = self.fluid(fi::VOLUME);
        let mass_balance_residual = ((v - self.reference_volume)
            - (self.fluid(fi::VALVE_VOLUME) - self.fluid(fi::NOZZLE_VOLUME)))
        .abs()
            + (v - area_volume).abs();
        Ok(StepDiagnostics {
            rod_angle: alpha,
            contraction: self.contraction_at(&s.unknowns, s.time).0,
            rod_torque: self.tensions().iter().map(|t| t * slope).sum(),
            forces,
            acceleration: rates[fi::VELOCITY].history,
            wall_kinetic,
            elastic,
            column_kinetic,
            energy_balance,
            relative_energy_balance_error: if scale > 0.0 {
                energy_balance.abs() / scale
            } else {
                0.0
            },
            mass_balance_residual,
            formation_time: self.vortex.formation_time(self.fluid(fi::STROKE), &s.pulse),
            newton_iterations,
        })
    }

    /// The inner-surface outline now (m).
    pub fn inner_outline(&self) -> Vec<[f64; 2]> {
        self.ring.surface_points(
            &self.state.unknowns[self.dofs.wall.clone()],
            0.5 * self.params.ring.thickness,
        )
    }
}

impl Model for CoupledModel {
    fn time(&self) -> f64 {
        self.state.time
    }

    fn max_step(&self) -> f64 {
        self.next_step
    }

    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        self.advance(dt).map_err(|e| StepError {
            message: e.to_string(),
        })
    }

    fn channels(&self) -> Vec<Channel> {
        let n = self.cables.len();
        let ch = Channel::new;
        vec![
            ch("body/position", "m", 1, "body position along +x"),
            ch("body/velocity", "m/s", 1, "body velocity along +x"),
            ch(
                "body/acceleration",
                "m/s^2",
                1,
                "body acceleration (difference over the last step)",
            ),
            ch(
                "body/thrust",
                "N",
                1,
                "jet + over-pressure + column reaction + backflow thrust",
            ),
            ch("body/drag", "N", 1, "hydrodynamic drag ½ ρ Cd A_ref U|U|"),
            ch(
                "body/jet_thrust",
                "N",
                1,
                "jet momentum flux ρ Q⁺ Q_n / A_n",
            ),
            ch(
                "body/overpressure_thrust",
                "N",
                1,
                "exit over-pressure thrust A_n p_o",
            ),
            ch(
                "body/column_reaction",
                "N",
                1,
                "nozzle-column reaction ρ L_col dQ_n/dt",
            ),
            ch(
                "body/ram_drag",
                "N",
                1,
                "ram drag of ingested water ρ (Q_v⁺ + Q_n⁻) U",
            ),
            ch(
                "chamber/volume",
                "m^3",
                1,
                "chamber water V_c0,body + (V_c − w A₀)",
            ),
            ch(
                "chamber/pressure",
                "Pa",
                1,
                "chamber gauge pressure p_c (multiplier of the volume constraint)",
            ),
            ch(
                "chamber/expelled_volume",
                "m^3",
                1,
                "w A₀ − w A(q): volume squeezed out of the slice",
            ),
            ch(
                "nozzle/velocity",
                "m/s",
                1,
                "mean nozzle velocity Q_n/A_n (+ out)",
            ),
            ch(
                "nozzle/flow_rate",
                "m^3/s",
                1,
                "nozzle volume flow Q_n (+ out, − backflow)",
            ),
            ch(
                "nozzle/overpressure",
                "Pa",
                1,
                "exit over-pressure p_o of the forming vortex ring",
            ),
            ch(
                "nozzle/formation_time",
                "1",
                1,
                "formation time t* = (S − S_start)/D of the pulse",
            ),
            ch(
                "valve/opening",
                "1",
                1,
                "valve opening y (0 closed, 1 full)",
            ),
            ch(
                "valve/flow_rate",
                "m^3/s",
                1,
                "valve volume flow Q_v (+ in)",
            ),
            ch(
                "cables/contraction",
                "m",
                1,
                "rod contraction c = 2 l |sin(α/2)|",
            ),
            ch("cables/tension", "N", n, "cable tension T_i (0 when slack)"),
            Channel::flags("cables/taut", n, "cable in the taut (active) set"),
            ch(
                "rod/angle",
                "rad",
                1,
                "rod angle α (prescribed, with spin-up)",
            ),
            ch(
                "rod/angular_velocity",
                "rad/s",
                1,
                "rod angular velocity w (1 − e^(−t/t_s))",
            ),
            ch(
                "rod/torque",
                "N m",
                1,
                "load torque of the cables Σ T_i dc/dα",
            ),
            ch(
                "energy/kinetic",
                "J",
                1,
                "wall kinetic ½ q̇ᵀ M q̇ + nozzle column ½ I Q_n²",
            ),
            ch("energy/elastic", "J", 1, "wall elastic energy Σ Π_e"),
            ch(
                "energy/dissipated",
                "J",
                1,
                "∫ wall Kelvin-Voigt + nozzle and valve losses dt + cable impact losses",
            ),
            ch("energy/jet", "J", 1, "∫ kinetic-energy flux of the jet dt"),
            ch("energy/motor_work", "J", 1, "∫ Σ T_i dc/dt dt"),
            ch(
                "energy/balance_error",
                "1",
                1,
                "relative energy balance error",
            ),
        ]
    }

    fn record_into(&self, out: &mut Vec<f64>) {
        let d = &self.last;
        let f = &d.forces;
        let e = &self.state.energy;
        let qn = self.fluid(fi::NOZZLE_FLOW);
        let v = self.fluid(fi::VOLUME);
        out.extend_from_slice(&[
            self.fluid(fi::POSITION),
            self.fluid(fi::VELOCITY),
            d.acceleration,
            f.jet_thrust + f.overpressure_thrust + f.column_reaction + f.backflow_thrust,
            f.drag,
            f.jet_thrust,
            f.overpressure_thrust,
            f.column_reaction,
            f.ram_drag,
            v + self.body_volume_offset,
            self.fluid(fi::PRESSURE),
            self.reference_volume - v,
            self.nozzle.velocity(qn),
            qn,
            self.fluid(fi::OVERPRESSURE),
            d.formation_time,
            self.fluid(fi::OPENING),
            self.fluid(fi::VALVE_FLOW),
            d.contraction,
        ]);
        out.extend_from_slice(self.tensions());
        out.extend(self.state.taut.iter().map(|&t| if t { 1.0 } else { 0.0 }));
        out.extend_from_slice(&[
            d.rod_angle,
            self.rod_now().1,
            d.rod_torque,
            d.wall_kinetic + d.column_kinetic,
            d.elastic,
            e.wall_dissipated + e.fluid_dissipated + e.impact_dissipated,
            e.jet_energy,
            e.motor_work,
            d.relative_energy_balance_error,
        ]);
    }

    fn step_record(&self) -> StepRecord {
        let f = &self.last.forces;
        StepRecord {
            time: self.state.time,
            position: self.fluid(fi::POSITION),
            velocity: self.fluid(fi::VELOCITY),
            thrust: f.jet_thrust + f.overpressure_thrust + f.column_reaction + f.backflow_thrust,
            expelled_volume: self.reference_volume - self.fluid(fi::VOLUME),
            nozzle_flow_rate: self.fluid(fi::NOZZLE_FLOW),
            inflow_rate: self.fluid(fi::VALVE_FLOW),
        }
    }

    fn outline_into(&self, out: &mut Vec<[f64; 2]>) {
        out.clear();
        out.extend(self.inner_outline());
    }

    fn stage_times(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("assembly", self.info.assembly_s),
            ("factorisation", self.info.factorisation_s),
            ("solve", self.info.solve_s),
        ]
    }

    fn solver_counts(&self) -> Vec<(&'static str, u64)> {
        let i = &self.info;
        let located = |of: fn(&EventKind) -> bool| {
            self.events.iter().filter(|(_, kind)| of(kind)).count() as u64
        };
        vec![
            ("accepted_steps", i.steps as u64),
            ("newton_iterations", i.newton_iterations as u64),
            ("factorisations", i.factorisations as u64),
            ("rejected_steps", i.rejected_steps as u64),
            ("cut_steps", i.cut_steps as u64),
            ("active_set_changes", i.active_set_changes as u64),
            (
                "cable_events",
                located(|k| matches!(k, EventKind::CableSlack(_) | EventKind::CableTaut(_))),
            ),
            (
                "valve_events",
                located(|k| matches!(k, EventKind::ValveCracking | EventKind::ValveFullOpen)),
            ),
            (
                "flow_reversal_events",
                located(|k| *k == EventKind::FlowReversal),
            ),
            ("rod_turn_events", located(|k| *k == EventKind::RodTurn)),
        ]
    }
}

/// Result of [`free_inflation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeInflationInfo {
    /// Release time (s): when the rod reached the full stroke α = π.
    pub release_time_s: f64,
    /// Expelled volume at release (m³).
    pub max_expelled_volume_m3: f64,
    /// Release to 95 % recovery of the expelled volume (s).
    pub inflation_time_s: f64,
    /// Release to 99 % recovery (s).
    pub inflation_time_99_s: f64,
    pub steps: usize,
}

/// Free inflation: the rod contracts the cables to the full stroke (α from 0 to π at the
/// case's w, with its spin-up), the cables are then let go (c = 0, they go slack) and the wall
/// springs back against the water, refilling through valve and nozzle. Reports the time from
/// release to 95 % and 99 % recovery of the expelled volume (linear interpolation between
/// steps). Fails with `CoupledError::Invalid` if 99 % is not reached within `max_time` after
/// release.
pub fn free_inflation(
    mut params: CoupledParams,
    max_time: f64,
) -> Result<FreeInflationInfo, CoupledError> {
    let probe = CoupledModel::try_new(params.clone())?;
    // α(t) = π: invert the spin-up law by Newton on α(t) − π.
    let w = params.rod.angular_velocity;
    let mut t_release = std::f64::consts::PI / w + params.rod.spin_up_time;
    for _ in 0..50 {
        let f = probe.rod_angle(t_release) - std::f64::consts::PI;
        t_release -= f / probe.rod_speed(t_release);
    }
    params.rod.release_time = Some(t_release);
    let h = params.integrator.time_step;
    let mut model = CoupledModel::try_new(params)?;
    let n_contract = (t_release / h).ceil() as usize;
    for k in 1..=n_contract {
        let t = (k as f64 * t_release / n_contract as f64).min(t_release);
        model.advance(t - model.state().time)?;
    }
    let expelled = |m: &CoupledModel| m.reference_volume() - m.fluid(fi::VOLUME);
    let v_max = expelled(&model);
    let (mut t95, mut t99) = (None, None);
    let mut previous = (model.state().time, v_max);
    while model.state().time < t_release + max_time && t99.is_none() {
        model.advance(h)?;
        let now = (model.state().time, expelled(&model));
        for (level, slot) in [(0.05, &mut t95), (0.01, &mut t99)] {
            let target = level * v_max;
            if slot.is_none() && now.1 <= target {
                let f = (previous.1 - target) / (previous.1 - now.1);
                *slot = Some(previous.0 + f * (now.0 - previous.0) - t_release);
            }
        }
        previous = now;
    }
    match (t95, t99) {
        (Some(a), Some(b)) => Ok(FreeInflationInfo {
            release_time_s: t_release,
            max_expelled_volume_m3: v_max,
            inflation_time_s: a,
            inflation_time_99_s: b,
            steps: model.info().steps,
        }),
        _ => Err(CoupledError::Invalid(format!(
            "free inflation: 99 % recovery not reached within {max_time} s after release \
             (expelled {:.3e} of {v_max:.3e} m³ left)",
            expelled(&model)
        ))),
    }
}

/// The motor model's kernels (cable contraction through α, rod torque balance), if enabled.
fn motor_kernels<'a>(
    params: &CoupledParams,
    dofs: &DofMap,
    modes: &'a [CableMode],
    rate_factor: f64,
    rates: [Rate; ri::COUNT],
) -> (Option<CableRodKernel<'a>>, Option<RodMotorKernel>) {
    let Some(m) = &params.motor else {
        return (None, None);
    };
    let angle_dof = dofs.rod.start + ri::ANGLE;
    (
        Some(CableRodKernel {
            modes,
            tension_offset: dofs.cables.start,
            angle_dof,
            rod_length: params.rod.length,
        }),
        Some(RodMotorKernel {
            angle_dof,
            tension_offset: dofs.cables.start,
            n_cables: dofs.cables.len(),
            rod_length: params.rod.length,
            inertia: m.inertia,
            stall_torque: m.stall_torque,
            no_load_speed: m.no_load_speed,
            rate_factor,
            rates,
        }),
    )
}
