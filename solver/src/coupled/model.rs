//! The coupled model: its errors, the struct (components, DofMap, assembler, state), its
//! construction from [`CoupledParams`], accessors and the rod's kinematics. The step is in
//! `step.rs`, the energy ledger and diagnostics in `energy.rs`, the `Model` face in
//! `channels.rs`, event location in `events.rs`.

use super::fluid_index as fi;
use super::kernels::motor_kernels;
use super::kernels::{ChamberCouplingKernel, FluidBodyKernel, Rate};
use super::params::CoupledParams;
use super::rod_index as ri;
use super::state::{CoupledInfo, CoupledState, EnergyLedger, EventKind, StepDiagnostics};
use super::DofMap;
use crate::assembly::{ElementKernel, SparseAssembler};
use crate::body::Body;
use crate::cables::rod;
use crate::cables::{Cable, CableKernel, CableMode};
use crate::common::ParamError;
use crate::fluid::nozzle::Nozzle;
use crate::fluid::valve::Valve;
use crate::fluid::vortex::{PulseState, Vortex};
use crate::linalg::ring_border;
use crate::structure::beam::ViscousVelocity;
use crate::structure::inertia::InertiaKernel;
use crate::structure::{inner_area, RingModel, WallKernel};
use crate::time::newton::NewtonError;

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

/// The coupled model (see the module docs of `coupled`).
pub struct CoupledModel {
    pub(super) params: CoupledParams,
    pub(super) ring: RingModel,
    pub(super) cables: Vec<Cable>,
    pub(super) nozzle: Nozzle,
    pub(super) valve: Valve,
    pub(super) vortex: Vortex,
    pub(super) body: Body,
    pub(super) dofs: DofMap,
    pub(super) masses: Vec<f64>,
    pub(super) scales: Vec<f64>,
    pub(super) assembler: SparseAssembler,
    pub(super) reference_volume: f64,
    pub(super) body_volume_offset: f64,
    pub(super) state: CoupledState,
    /// ż of the fluid unknowns from the last step's BDF formula (zero at t = 0).
    pub(super) rates: [f64; fi::COUNT],
    /// Step the error control proposes next (s); the fixed step without it.
    pub(super) next_step: f64,
    /// Scratch: (BDF rate factor a0/h, cable modes) of the LU factors held by the assembler.
    pub(super) factors_for: Option<(f64, Vec<CableMode>)>,
    pub(super) last: StepDiagnostics,
    pub(super) info: CoupledInfo,
    /// Every located event: the time its step ends (s) and what switched.
    pub(super) events: Vec<(f64, EventKind)>,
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
        let (body_kinetic, column_cross) = model.ground_kinetic();
        model.state.energy.initial_ground_energy = body_kinetic + column_cross;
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
    pub(super) fn rod_at(&self, x: &[f64], time: f64) -> (f64, f64) {
        if self.params.motor.is_some() {
            let i = self.dofs.rod.start;
            (x[i + ri::ANGLE], x[i + ri::SPEED])
        } else {
            (self.rod_angle(time), self.rod_speed(time))
        }
    }

    /// Cable contraction c (m) and its rate dc/dt (m/s) of the unknowns `x` at `time`
    /// ([`Self::rod_at`]); both 0 after the prescribed rod's `release_time`.
    pub(super) fn contraction_at(&self, x: &[f64], time: f64) -> (f64, f64) {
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
}
