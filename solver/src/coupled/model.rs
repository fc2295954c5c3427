//! The coupled model: its errors, the struct (components, DofMap, assembler, state), its
//! construction from [`CoupledParams`], accessors and the rod's kinematics. The step is in
//! `step.rs`, the energy ledger and diagnostics in `energy.rs`, the `Model` face in
//! `channels.rs`, event location in `events.rs`.

use super::fluid_index as fi;
use super::params::CoupledParams;
use super::rod_index as ri;
use super::state::{CoupledInfo, CoupledState, EnergyLedger, EventKind, Restart, StepDiagnostics};
use super::DofMap;
use crate::assembly::SparseAssembler;
use crate::body::Body;
use crate::cables::rod;
use crate::cables::{Cable, CableMode};
use crate::common::ParamError;
use crate::fluid::nozzle::Nozzle;
use crate::fluid::valve::Valve;
use crate::fluid::vortex::{PulseState, Vortex};
use crate::linalg::ring_border;
use crate::structure::{inner_area, AddedMass, ContactSet, RingModel};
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
    #[error(
        "the wall penetrates the core or itself by {depth:.3e} m at node {node} (more than the \
         contact tolerance)"
    )]
    Penetration { node: usize, depth: f64 },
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
    /// The water's added mass on the wall (`None`: off); its amplitudes are `dofs.added_mass`.
    pub(super) added_mass: Option<AddedMass>,
    pub(super) scales: Vec<f64>,
    pub(super) assembler: SparseAssembler,
    pub(super) reference_volume: f64,
    pub(super) body_volume_offset: f64,
    pub(super) state: CoupledState,
    /// ż of the fluid unknowns from the last step's BDF formula (zero at t = 0).
    pub(super) rates: [f64; fi::COUNT],
    /// Step the error control proposes next (s); the fixed step without it.
    pub(super) next_step: f64,
    /// Scratch: (BDF rate factor a0/h, cable modes, contact flags) of the LU factors held by
    /// the assembler.
    pub(super) factors_for: Option<(f64, Vec<CableMode>, Vec<bool>)>,
    /// Scratch: the iterate a Newton solve starts from (for its full-Newton retry).
    pub(super) newton_start: Vec<f64>,
    /// The last penetration check's scan at the detection distance and the wall state it
    /// scanned: an accepted attempt's end is the next step's start, whose re-projection
    /// (`refresh_contacts`) then reuses it instead of scanning the same state again.
    pub(super) last_scan: Option<(Vec<f64>, Vec<crate::structure::contact::ContactPair>)>,
    /// The wall's scans, skipped while it stays clear of contact (`contact::ClearScans`).
    pub(super) scans: crate::structure::contact::ClearScans,
    /// Scratch of `evaluate`: the nodes' `(sin ψ, cos ψ)` at the state evaluated.
    pub(super) node_trig: Vec<(f64, f64)>,
    /// The crossing checks' sweep orders of the inner and outer surface, kept between steps
    /// (`ring::first_self_intersection_reusing`).
    pub(super) crossing_orders: [Vec<usize>; 2],
    pub(super) last: StepDiagnostics,
    pub(super) info: CoupledInfo,
    /// Every located event: the time its step ends (s) and what switched.
    pub(super) events: Vec<(f64, EventKind)>,
    /// Scratch: whether the last step attempt was shortened to a located event.
    pub(super) last_attempt_located: bool,
    /// Fresh penetration of the current state (m; `structure::contact::smallest_gap`), the
    /// base of `ContactParams::penetration_growth`; `None` until measured.
    pub(super) state_penetration: Option<f64>,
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
            && ip.refactor_ratio < 1.0
            && ip.restart_step_fraction > 0.0
            && ip.restart_step_fraction <= 1.0)
        {
            return Err(CoupledError::Invalid(format!(
                "integrator: time_step ({}) and tolerance ({}) must be > 0, refactor_ratio ({}) in (0, 1), restart_step_fraction ({}) in (0, 1]",
                ip.time_step, ip.tolerance, ip.refactor_ratio, ip.restart_step_fraction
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
        check_contact(&params, &cables)?;
        let nozzle = Nozzle::try_new(params.nozzle, params.water)?;
        let valve = Valve::try_new(params.valve, params.water)?;
        let vortex = Vortex::try_new(params.vortex, params.water, nozzle.diameter())?;
        let body = Body::try_new(
            params.body,
            params.water,
            nozzle.area(),
            nozzle.internal_column_length(),
        )?;
        let added_mass = params
            .added_mass
            .map(|a| AddedMass::try_new(&ring, params.water.density, a.modes))
            .transpose()
            .map_err(|e| CoupledError::Invalid(e.to_string()))?;
        let dofs = DofMap::from_sizes(
            3 * ring.n_nodes(),
            cables.len(),
            fi::COUNT,
            if params.motor.is_some() { ri::COUNT } else { 0 },
        )
        .with_added_mass(added_mass.as_ref().map_or(0, AddedMass::n_amplitudes));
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
        // Amplitudes of the wall's radial displacement: a length like the wall positions.
        scales[dofs.added_mass.clone()]
            .iter_mut()
            .for_each(|s| *s = r_m);

        let q0 = ring.reference_state();
        let reference_volume = rp.width * inner_area(&ring, &q0);
        let mut unknowns = vec![0.0; dofs.n_dofs()];
        unknowns[dofs.wall.clone()].copy_from_slice(&q0);
        unknowns[dofs.fluid_dof(fi::VOLUME)] = reference_volume;
        if params.motor.is_some() {
            unknowns[dofs.rod.start + ri::ANGLE] = params.rod.initial_angle;
        }
        let n_ring = dofs.wall.len();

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
            added_mass,
            scales,
            assembler: SparseAssembler::default(),
            reference_volume,
            body_volume_offset,
            state: CoupledState {
                time: 0.0,
                unknowns,
                wall_velocity: vec![0.0; n_ring],
                taut: vec![true; n_cables],
                contact: ContactSet::default(),
                pulse: PulseState::default(),
                previous: None,
                older: None,
                restart: Restart::None,
                energy: EnergyLedger::default(),
            },
            rates: [0.0; fi::COUNT],
            factors_for: None,
            newton_start: Vec::new(),
            last_scan: None,
            scans: Default::default(),
            node_trig: Vec::new(),
            crossing_orders: Default::default(),
            next_step: 0.0,
            last: StepDiagnostics::default(),
            info: CoupledInfo::default(),
            events: Vec::new(),
            last_attempt_located: false,
            state_penetration: None,
        };
        model.next_step = model.params.integrator.time_step;
        model.assembler = model.build_assembler()?;
        let (kinetic, elastic) =
            model.wall_energies(&model.state.unknowns, &model.state.wall_velocity)?;
        model.state.energy.initial_energy = kinetic + elastic;
        let (body_kinetic, column_cross) = model.ground_kinetic();
        model.state.energy.initial_ground_energy = body_kinetic + column_cross;
        model.last = model.diagnostics(0)?;
        Ok(model)
    }

    /// The assembler of the current unknowns and contact pairs: the pattern of the step's
    /// kernel list (`step.rs`), factorised by the bordered band LU when chosen. Node 0 cuts the
    /// ring's wrap-around; the cables, chamber, fluid, body, rod and contact unknowns are the
    /// dense border (their rows and columns reach wall dofs anywhere on the ring).
    pub(super) fn build_assembler(&self) -> Result<SparseAssembler, CoupledError> {
        let ctx = self.context(self.params.integrator.time_step);
        let kernels = self.kernels(&ctx, None);
        let mut assembler = SparseAssembler::new(self.dofs.n_dofs(), &kernels.list());
        if self.params.integrator.bordered_band_lu {
            assembler
                .use_bordered_band(&ring_border(self.ring.n_nodes(), self.dofs.n_dofs()))
                .map_err(|e| CoupledError::Invalid(format!("bordered band LU: {e}")))?;
        }
        Ok(assembler)
    }

    /// Re-projects the tracked contact pairs at the current state (`structure::contact`): the
    /// held geometry of every pair is updated; when the pairs or the nodes they involve change,
    /// the contact unknowns are resized (forces carried over by pair), and the pattern rebuilt.
    pub(super) fn refresh_contacts(&mut self) -> Result<(), CoupledError> {
        let q = &self.state.unknowns[self.dofs.wall.clone()];
        let cp = &self.params.contact;
        let scanned = match self.last_scan.take() {
            Some((scanned_q, pairs)) if scanned_q.as_slice() == q => pairs,
            _ => self.scans.scan(&self.ring, cp, q, cp.detection_distance),
        };
        let (set, old) = self.state.contact.rescan_with(&self.ring, cp, q, scanned);
        let n = self.ring.n_nodes();
        if set.pattern(n) == self.state.contact.pattern(n) {
            self.state.contact = set;
            return Ok(());
        }
        let base = self.dofs.contacts.start;
        let remap = |x: &[f64]| -> Vec<f64> {
            let mut y = x[..base].to_vec();
            y.extend(ContactSet::carried_forces(&old, &x[base..]));
            y
        };
        self.state.unknowns = remap(&self.state.unknowns);
        for level in [&mut self.state.previous, &mut self.state.older]
            .into_iter()
            .flatten()
        {
            level.unknowns = remap(&level.unknowns);
        }
        self.scales.truncate(base);
        self.scales.resize(base + set.len(), 1.0);
        self.dofs = self.dofs.with_contacts(set.len());
        self.state.contact = set;
        self.assembler = self.build_assembler()?;
        self.factors_for = None;
        self.info.contact_rebuilds += 1;
        Ok(())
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

    /// The summary's contact keys from the counters so far.
    pub fn contact_summary(&self) -> crate::output::ContactSummary {
        let i = &self.info;
        crate::output::ContactSummary {
            contact_time_fraction: if self.state.time > 0.0 {
                i.contact_time / self.state.time
            } else {
                0.0
            },
            peak_contact_force_n: i.peak_contact_force,
            peak_total_contact_force_n: i.peak_total_contact_force,
            contact_touches: i.contact_touches,
            max_penetration_m: i.max_penetration,
            inner_surface_crossing_steps: i.inner_crossing_steps,
            outer_surface_crossing_steps: i.outer_crossing_steps,
            contact_work_relative: {
                let e = &self.state.energy;
                if e.motor_work != 0.0 {
                    e.contact_work / e.motor_work.abs()
                } else {
                    0.0
                }
            },
        }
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

/// The contact parameters against the wall and the rod: a core inside the wall's inner radius
/// (and clear of it at rest), and one that leaves room for every cable's full contraction
/// 2 l: the attachment's inner-surface point, pulled along its cable to L₀ − 2 l from the
/// fairlead, must stay outside the core.
fn check_contact(params: &CoupledParams, cables: &[Cable]) -> Result<(), CoupledError> {
    let cp = &params.contact;
    let rp = &params.ring;
    if !(cp.detection_distance > 0.0
        && cp.penetration_tolerance > 0.0
        && cp.penetration_growth > 0.0
        && cp.compliance_fraction > 0.0)
    {
        return Err(CoupledError::Invalid(format!(
            "contact: detection distance ({}), penetration tolerance ({}), penetration growth \
             ({}) and compliance fraction ({}) must be > 0",
            cp.detection_distance,
            cp.penetration_tolerance,
            cp.penetration_growth,
            cp.compliance_fraction
        )));
    }
    let Some(r) = cp.core_radius else {
        return Ok(());
    };
    let inner = rp.outer_radius - rp.thickness;
    let c = cp.core_centre;
    if !(r > 0.0 && c[0].hypot(c[1]) + r < inner) {
        return Err(CoupledError::Invalid(format!(
            "contact: the core (radius {r} m at {c:?}) must lie inside the wall's inner radius \
             {inner} m"
        )));
    }
    let c_max = 2.0 * params.rod.length;
    let r_m = rp.mid_radius();
    for (i, cable) in cables.iter().enumerate() {
        let (o, l0) = (cable.fairlead, cable.rest_length);
        let angle = rp.attachment_angles.get(i).copied().unwrap_or(0.0);
        let x = [r_m * angle.cos(), r_m * angle.sin()];
        let reach = (l0 - c_max - 0.5 * rp.thickness).max(0.0) / l0;
        let p = [o[0] + reach * (x[0] - o[0]), o[1] + reach * (x[1] - o[1])];
        let clearance = (p[0] - c[0]).hypot(p[1] - c[1]) - r;
        if clearance < 0.0 {
            return Err(CoupledError::Invalid(format!(
                "contact: the core (radius {r} m) makes the full contraction 2 l = {c_max} m \
                 impossible: cable {i}'s attachment would reach {:.4} m from the core centre",
                clearance + r
            )));
        }
    }
    Ok(())
}
