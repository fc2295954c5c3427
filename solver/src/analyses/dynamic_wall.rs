//! Time integration of the wall alone under a cable contraction programme and a chamber
//! pressure history ("dynamic-wall").
//!
//! Semi-discrete equations (per slice): `M q̈ + f_int(q) + f_visc(q, q̇) − p(t) w ∂A/∂q +
//! Σ_taut T_i ∂d_i/∂q = 0` with the tension-only cable complementarity of `crate::cables`
//! enforced at every step, `M` the lumped mass (translational `ρ h w L`, rotary
//! `ρ h³/12 w L`), `f_visc` the Kelvin-Voigt section forces.
//!
//! Integrator: generalised-α in the form of Arnold & Brüls (`time::newmark::GeneralisedAlpha`),
//! spectral radius ρ∞ = 0.9 by default: the equations hold at t_{n+1}, Newmark's update runs on
//! an auxiliary acceleration ā, second order, unconditionally stable for linear problems.
//! ρ∞ = 1 is the trapezoidal rule (β = 1/4, γ = 1/2: no numerical dissipation, bitwise the
//! integrator before session 8), under which the tensions of cables held at a fixed length
//! flip between two values from step to step (−50 % to +2000x at the last step, issue 17);
//! ρ∞ < 1 damps that step-to-step mode by ρ∞ per step, and the held tensions converge to the
//! static ones (test `held_cables_converge_to_the_static_tension`: 5e-13 relative after 3 s).
//! Per step the unknown is `q_{n+1}`: `ā_{n+1} = (q_{n+1} − q*)/(β Δt²)`,
//! `q* = q_n + Δt v_n + Δt²(1/2 − β) ā_n`; `v_{n+1} = v* + γ/(β Δt) (q_{n+1} − q*)`,
//! `v* = v_n + Δt(1 − γ) ā_n`; the inertia `M a_{n+1} = M c (q_{n+1} − q**)`.
//! Newton on `[q_{n+1}, T_{n+1}]` with the sparse pattern and symbolic LU built once; cable
//! active set as in the statics (release `T < 0`, engage `g < 0`, re-solve the step); a step
//! that fails is retried as two half steps (up to `max_step_halvings` deep).
//! The initial acceleration solves `M a₀ = −f_int(q₀) − f_visc(q₀, v₀) + p w ∂A/∂q` (cables
//! carry no tension at `t = 0`).
//!
//! Energies reported per sample: kinetic `½ vᵀ M v`, elastic `Σ Π_e`, dissipated
//! `∫ f_visc·dq`, cable work `∫ F_cable·dq` and pressure work `∫ p w ∂A/∂q·dq`, each summed
//! per step as `½ (f_n + f_{n+1})·(q_{n+1} − q_n)`, and the integrator's own dissipation
//! `Σ ½ (M a_n + M a_{n+1})·Δq − ΔK` (zero to round-off for the trapezoidal rule, whose exact
//! discrete identity `ΔK = ½ (M a_n + M a_{n+1})·Δq` it is; positive for ρ∞ < 1). With the
//! equations of motion holding at both levels the balance below is then violated only by the
//! elastic term (`½ (f_n + f_{n+1})·Δq` vs `ΔU`, O(Δt³) per step) and by Newton tolerance:
//! `kinetic + elastic + dissipated + algorithmic − cable − pressure = initial kinetic + elastic`.

use crate::analyses::statics::LevelProblem;
use crate::assembly::{
    assemble_residual_into, total_energy, ElementKernel, KernelError, SparseAssembler,
};
use crate::cables::{ActiveSetRule, Cable, CableKernel, CableMode};
use crate::structure::area::SurfaceAreaKernel;
use crate::structure::beam::{ViscousVelocity, WallKernel};
use crate::structure::inertia::InertiaKernel;
use crate::structure::ring::{first_self_intersection_reusing, polygon_area, RingModel};
use crate::time::newmark::GeneralisedAlpha;
use crate::time::newton::{self, Jacobian, NewtonError, NewtonParams};

/// Prognostic state of the wall (plain data).
#[derive(Debug, Clone, PartialEq)]
pub struct WallState {
    /// Time (s).
    pub time: f64,
    /// Ring unknowns `q` (m, rad).
    pub position: Vec<f64>,
    /// `q̇` (m/s, rad/s).
    pub velocity: Vec<f64>,
    /// `q̈` (m/s², rad/s²).
    pub acceleration: Vec<f64>,
    /// The generalised-α method's auxiliary acceleration ā (`time::newmark::GeneralisedAlpha`;
    /// m/s², rad/s²): `q̈` itself at the start of a run and under the trapezoidal rule.
    pub aux_acceleration: Vec<f64>,
}

/// Loading programme of a dynamic-wall run.
pub struct DynamicLoads<'a> {
    pub cables: Vec<Cable>,
    /// Cable contraction c(t) (m).
    pub contraction: &'a dyn Fn(f64) -> f64,
    /// Chamber pressure p(t) on the inner surface (Pa, positive outwards).
    pub chamber_pressure: &'a dyn Fn(f64) -> f64,
    /// Prescribed cable tensions T_i(t) (N, one per cable) instead of the contraction
    /// programme: each cable pulls its node towards its fairlead with that tension, always
    /// (no complementarity, `contraction` unused); `None`: the contraction programme.
    pub tensions: Option<&'a dyn Fn(f64) -> Vec<f64>>,
}

/// Parameters of the dynamic-wall integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicParams {
    /// Time step Δt (s).
    pub time_step: f64,
    /// End time (s).
    pub end_time: f64,
    /// Spectral radius ρ∞ of the generalised-α integrator at infinite frequency (−), in
    /// [0, 1]: 1 is the trapezoidal rule (no numerical dissipation; the tensions of held
    /// cables flip from step to step), below 1 the step-to-step mode decays by ρ∞ per step.
    /// Default 0.9.
    pub spectral_radius: f64,
    pub max_newton_iterations: usize,
    /// Newton converges when the correction is below this times `R_m` (positions) and this
    /// (rotations).
    pub correction_tolerance: f64,
    pub max_active_set_changes: usize,
    pub max_step_halvings: usize,
    /// Store node coordinates every this many steps (0: never).
    pub snapshot_every: usize,
    pub check_self_contact: bool,
    /// Simplified Newton: the factors are kept across iterations and steps (same Δt, same
    /// kind of drive on every cable) while the updates contract by at least
    /// [`SIMPLIFIED_REFACTOR_RATIO`], and refreshed otherwise; a step that fails so is
    /// retried with a fresh Jacobian every iteration. Off: full Newton.
    pub simplified_newton: bool,
}

/// Contraction rate below which the dynamic wall's simplified Newton keeps its factors (the
/// swim's default, `IntegratorParams::refactor_ratio`).
pub const SIMPLIFIED_REFACTOR_RATIO: f64 = 0.3;

impl Default for DynamicParams {
    fn default() -> Self {
        Self {
            time_step: 1e-3,
            end_time: 1.0,
            spectral_radius: crate::time::newmark::DEFAULT_SPECTRAL_RADIUS,
            max_newton_iterations: 25,
            correction_tolerance: 1e-10,
            max_active_set_changes: 10,
            max_step_halvings: 6,
            snapshot_every: 0,
            check_self_contact: true,
            simplified_newton: true,
        }
    }
}

/// One output sample (after each step).
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicSample {
    pub time: f64,
    pub contraction: f64,
    pub chamber_pressure: f64,
    /// Inner-surface area per slice (m²).
    pub enclosed_area: f64,
    pub tensions: Vec<f64>,
    pub gaps: Vec<f64>,
    pub taut: Vec<bool>,
    pub kinetic_energy: f64,
    pub elastic_energy: f64,
    pub dissipated_energy: f64,
    /// The integrator's own dissipation so far (J; 0 for ρ∞ = 1).
    pub algorithmic_dissipation: f64,
    pub cable_work: f64,
    pub pressure_work: f64,
    pub newton_iterations: usize,
}

/// Node coordinates at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub time: f64,
    pub nodes: Vec<[f64; 2]>,
}

/// What the integrator did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DynamicInfo {
    pub steps: usize,
    pub halved_steps: usize,
    pub newton_iterations: usize,
    pub active_set_changes: usize,
    /// Largest |energy balance residual| relative to the largest energy seen.
    pub max_relative_energy_balance_error: f64,
}

/// A dynamic-wall result.
#[derive(Debug, Clone)]
pub struct DynamicResult {
    pub samples: Vec<DynamicSample>,
    pub snapshots: Vec<Snapshot>,
    pub final_state: WallState,
    pub info: DynamicInfo,
}

/// A dynamic-wall run in progress (plain data; the solver keeps only scratch and the pattern):
/// the wall state, the cable multipliers and active set, the work ledger, the counters and the
/// latest sample.
#[derive(Debug, Clone)]
pub struct DynamicRun {
    /// The wall now.
    pub state: WallState,
    tensions: Vec<f64>,
    taut: Vec<bool>,
    ledger: EnergyLedger,
    /// What the integrator did so far (`steps`: the steps of `time_step` taken).
    pub info: DynamicInfo,
    initial_energy: f64,
    energy_scale: f64,
    t_start: f64,
    n_steps: usize,
    /// The sample of the current state.
    pub sample: DynamicSample,
}

impl DynamicRun {
    /// Whether the run has reached the end time.
    pub fn finished(&self) -> bool {
        self.info.steps >= self.n_steps
    }
}

/// Why a dynamic-wall run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicError {
    #[error(
        "the wall cannot follow at t = {time} s: no convergence with Δt = {time_step} s after \
         {halvings} halvings ({reason})"
    )]
    NoConvergence {
        time: f64,
        time_step: f64,
        halvings: usize,
        reason: NewtonError,
    },
    #[error("cable active set did not settle at t = {time} s after {changes} changes")]
    ActiveSetCycling { time: f64, changes: usize },
    #[error("{surface} wall surface touches itself at t = {time} s: edges {edges:?} intersect")]
    SelfContact {
        time: f64,
        surface: &'static str,
        edges: (usize, usize),
    },
    #[error("invalid dynamic problem: {0}")]
    Invalid(String),
}

/// Work and dissipation accumulated over the run (J per slice).
#[derive(Debug, Clone, Copy, Default)]
struct EnergyLedger {
    dissipated: f64,
    cable_work: f64,
    pressure_work: f64,
    /// The generalised-α method's own dissipation: Σ ½ (a_n + a_{n+1})ᵀ M Δq − ΔK, the inertia's
    /// trapezoidal work less the change of kinetic energy (zero to round-off for the
    /// trapezoidal rule, ρ∞ = 1, whose identity the rest of the ledger relies on).
    algorithmic: f64,
}

enum StepFailure {
    Newton(NewtonError),
    Cycling(usize),
}

impl From<NewtonError> for StepFailure {
    fn from(e: NewtonError) -> Self {
        Self::Newton(e)
    }
}

/// The viscous wall force `force` at one state (time, position, velocity).
struct ViscousAt {
    time: f64,
    position: Vec<f64>,
    velocity: Vec<f64>,
    force: Vec<f64>,
}

/// The dynamic-wall integrator: problem, scratch, and the fixed sparse pattern.
pub struct DynamicWallSolver<'a> {
    ring: &'a RingModel,
    loads: &'a DynamicLoads<'a>,
    params: DynamicParams,
    masses: Vec<f64>,
    n_ring: usize,
    assembler: SparseAssembler,
    /// The viscous force of the last accepted state (time, position, velocity, force): the
    /// next step's ledger starts from it instead of assembling it again.
    viscous_at_end: Option<ViscousAt>,
    /// What the assembler's factors were computed for: the step Δt and the kind of drive of
    /// each cable (a simplified Newton may reuse them only for the same).
    factors_for: Option<(f64, Vec<std::mem::Discriminant<CableMode>>)>,
    /// The self-contact sweep's order of each surface, kept between steps
    /// (`ring::first_self_intersection_reusing`).
    crossing_orders: [Vec<usize>; 2],
}

impl<'a> DynamicWallSolver<'a> {
    pub fn try_new(
        ring: &'a RingModel,
        loads: &'a DynamicLoads<'a>,
        params: DynamicParams,
    ) -> Result<Self, DynamicError> {
        if !(params.time_step > 0.0 && params.end_time > 0.0) {
            return Err(DynamicError::Invalid(format!(
                "time step {} s and end time {} s must be positive",
                params.time_step, params.end_time
            )));
        }
        if !(0.0..=1.0).contains(&params.spectral_radius) {
            return Err(DynamicError::Invalid(format!(
                "spectral radius {} outside [0, 1]",
                params.spectral_radius
            )));
        }
        if let Some(t) = loads.tensions {
            let t0 = t(0.0);
            if t0.len() != loads.cables.len() || t0.iter().any(|&ti| ti.is_nan() || ti < 0.0) {
                return Err(DynamicError::Invalid(format!(
                    "prescribed tensions {t0:?} for {} cables: one non-negative tension each",
                    loads.cables.len()
                )));
            }
        }
        for (i, c) in loads.cables.iter().enumerate() {
            if c.attachment_node >= ring.n_nodes() {
                return Err(DynamicError::Invalid(format!(
                    "cable {i} attached to node {} of a ring with {} nodes",
                    c.attachment_node,
                    ring.n_nodes()
                )));
            }
        }
        let masses: Vec<f64> = ring
            .lumped_masses()
            .iter()
            .flat_map(|m| [m[0], m[0], m[1]])
            .collect();
        let n_ring = ring.n_dofs();
        let zero = vec![0.0; n_ring];
        let wall = WallKernel {
            ring,
            viscous: Some(std::borrow::Cow::Owned(ViscousVelocity {
                velocity_offset: zero.clone(),
                state_offset: zero.clone(),
                rate: 1.0,
            })),
        };
        let pressure = SurfaceAreaKernel::chamber_pressure(ring, 0.0);
        let cables = CableKernel {
            cables: &loads.cables,
            contraction: 0.0,
            modes: vec![CableMode::Slack; loads.cables.len()],
            tension_offset: n_ring,
        };
        let inertia = InertiaKernel {
            masses: &masses,
            predictor: &zero,
            factor: 1.0,
        };
        let kernels: [&dyn ElementKernel; 4] = [&wall, &pressure, &cables, &inertia];
        let n_dofs = n_ring + loads.cables.len();
        let mut assembler = SparseAssembler::new(n_dofs, &kernels);
        // The wall block by block elimination with node 0 and the cables as the border
        // (linalg::bordered), as in the swim: on the damped-ring case faer's simplicial LU was
        // 29 % of the run. A ring too small to be banded keeps the sparse LU.
        match assembler.use_bordered_band(&crate::linalg::ring_border(ring.n_nodes(), n_dofs)) {
            Ok(()) | Err(crate::linalg::LinearSolveError::NotBanded { .. }) => {}
            Err(e) => unreachable!("the ring's border is valid: {e}"),
        }
        Ok(Self {
            ring,
            loads,
            params,
            masses,
            n_ring,
            assembler,
            viscous_at_end: None,
            factors_for: None,
            crossing_orders: Default::default(),
        })
    }

    /// Runs from rest in the reference configuration.
    pub fn run(&mut self) -> Result<DynamicResult, DynamicError> {
        self.run_from(self.rest_state())
    }

    /// Rest in the reference configuration at t = 0.
    pub fn rest_state(&self) -> WallState {
        WallState {
            time: 0.0,
            position: self.ring.reference_state(),
            velocity: vec![0.0; self.n_ring],
            acceleration: vec![0.0; self.n_ring],
            aux_acceleration: vec![0.0; self.n_ring],
        }
    }

    /// Runs from `initial` (its acceleration is recomputed) to `end_time`, in steps of
    /// `time_step` from the state's own time ([`DynamicWallSolver::start`], then
    /// [`DynamicWallSolver::step`] until [`DynamicRun::finished`]). The cables restart taut at
    /// zero tension: a [`WallState`] carries no cable multipliers, so a state saved with taut,
    /// loaded cables does not continue exactly (a faithful restart needs the tensions and the
    /// active set in the state).
    pub fn run_from(&mut self, state: WallState) -> Result<DynamicResult, DynamicError> {
        let mut run = self.start(state)?;
        let mut samples = vec![run.sample.clone()];
        let mut snapshots = Vec::new();
        if self.params.snapshot_every > 0 {
            snapshots.push(self.snapshot(&run.state));
        }
        while !run.finished() {
            self.step(&mut run)?;
            samples.push(run.sample.clone());
            if self.params.snapshot_every > 0 && run.info.steps % self.params.snapshot_every == 0 {
                snapshots.push(self.snapshot(&run.state));
            }
        }
        Ok(DynamicResult {
            samples,
            snapshots,
            final_state: run.state,
            info: run.info,
        })
    }

    /// A run from `state` (its acceleration is recomputed) with no step taken: its sample at
    /// the start, the cables taut at zero tension (see [`DynamicWallSolver::run_from`]).
    pub fn start(&self, mut state: WallState) -> Result<DynamicRun, DynamicError> {
        let n_cables = self.loads.cables.len();
        state.acceleration = self.initial_acceleration(&state)?;
        state.aux_acceleration.clone_from(&state.acceleration);
        let tensions = match self.loads.tensions {
            Some(t) => t(state.time),
            None => vec![0.0; n_cables],
        };
        let taut = vec![true; n_cables];
        let initial_energy = self.kinetic(&state.velocity) + self.elastic(&state.position)?;
        let sample = self.sample(&state, &tensions, &taut, &EnergyLedger::default(), 0, None)?;
        // Steps count from the state's own time, so that a run continued from a saved state
        // lands on the same time levels as the run it continues.
        let t_start = state.time;
        let n_steps = ((self.params.end_time - t_start) / self.params.time_step - 1e-9)
            .ceil()
            .max(0.0) as usize;
        Ok(DynamicRun {
            state,
            tensions,
            taut,
            ledger: EnergyLedger::default(),
            info: DynamicInfo::default(),
            initial_energy,
            energy_scale: initial_energy.abs(),
            t_start,
            n_steps,
            sample,
        })
    }

    /// The time level the next step of `run` ends on (s): `t_start + k Δt`, the last one cut
    /// to `end_time`.
    pub fn next_time(&self, run: &DynamicRun) -> f64 {
        let step = run.info.steps + 1;
        (run.t_start + step as f64 * self.params.time_step).min(self.params.end_time)
    }

    /// Takes the next step of `run` (halved on failure), updates its energy ledger, counters
    /// and sample, and checks the wall surfaces for self-contact.
    pub fn step(&mut self, run: &mut DynamicRun) -> Result<(), DynamicError> {
        assert!(!run.finished(), "a dynamic-wall step after the end time");
        let ring = self.ring;
        let dt = self.next_time(run) - run.state.time;
        let iterations = self.advance(
            &mut run.state,
            &mut run.tensions,
            &mut run.taut,
            dt,
            0,
            &mut run.ledger,
            &mut run.info,
        )?;
        run.info.steps += 1;
        run.info.newton_iterations += iterations;
        let h = ring.section.thickness;
        let area1 = polygon_area(&ring.surface_points(&run.state.position, 0.5 * h));
        let EnergyLedger {
            dissipated,
            cable_work,
            pressure_work,
            algorithmic,
        } = run.ledger;
        run.sample = self.sample(
            &run.state,
            &run.tensions,
            &run.taut,
            &run.ledger,
            iterations,
            Some(area1),
        )?;
        let sample = &run.sample;
        let balance = sample.kinetic_energy + sample.elastic_energy + dissipated + algorithmic
            - cable_work
            - pressure_work
            - run.initial_energy;
        run.energy_scale = run
            .energy_scale
            .max(sample.kinetic_energy + sample.elastic_energy)
            .max(cable_work.abs());
        if run.energy_scale > 0.0 {
            run.info.max_relative_energy_balance_error = run
                .info
                .max_relative_energy_balance_error
                .max(balance.abs() / run.energy_scale);
        }
        if self.params.check_self_contact {
            for ((surface, z), order) in [("inner", 0.5 * h), ("outer", -0.5 * h)]
                .into_iter()
                .zip(&mut self.crossing_orders)
            {
                let points = ring.surface_points(&run.state.position, z);
                if let Some(edges) = first_self_intersection_reusing(&points, order) {
                    return Err(DynamicError::SelfContact {
                        time: run.state.time,
                        surface,
                        edges,
                    });
                }
            }
        }
        Ok(())
    }

    /// The node coordinates of `state`.
    pub fn snapshot(&self, state: &WallState) -> Snapshot {
        Snapshot {
            time: state.time,
            nodes: (0..self.ring.n_nodes())
                .map(|i| self.ring.node_position(&state.position, i))
                .collect(),
        }
    }

    fn kinetic(&self, v: &[f64]) -> f64 {
        0.5 * v
            .iter()
            .zip(&self.masses)
            .map(|(vi, m)| m * vi * vi)
            .sum::<f64>()
    }

    fn elastic(&self, q: &[f64]) -> Result<f64, DynamicError> {
        total_energy(&[&WallKernel::elastic(self.ring)], q)
            .map_err(|e| DynamicError::Invalid(format!("elastic energy: {e}")))
    }

    /// Viscous force `f_visc(q, v)` (the wall force with viscosity minus the elastic one).
    fn viscous_force(&self, q: &[f64], v: &[f64]) -> Result<Vec<f64>, KernelError> {
        let viscous = WallKernel {
            ring: self.ring,
            viscous: Some(std::borrow::Cow::Owned(ViscousVelocity {
                velocity_offset: v.to_vec(),
                state_offset: q.to_vec(),
                rate: 0.0,
            })),
        };
        let mut total = vec![0.0; self.n_ring];
        let mut elastic = vec![0.0; self.n_ring];
        // One kinematic and constitutive pass for both (bitwise the two assemblies).
        viscous.elastic_and_total_forces_into(q, &mut elastic, &mut total)?;
        Ok(total.iter().zip(&elastic).map(|(t, e)| t - e).collect())
    }

    /// Work increments over one step, each as `½ (f_n + f_{n+1})·(q_{n+1} − q_n)`: the form
    /// in which the trapezoidal rule's discrete energy identity
    /// `ΔK = ½ (M a_n + M a_{n+1})·Δq` splits exactly by force.
    fn ledger_increment(
        &mut self,
        a: &WallState,
        b: &WallState,
        tensions_a: &[f64],
        tensions_b: &[f64],
        ledger: &mut EnergyLedger,
    ) -> Result<(), KernelError> {
        let dq: Vec<f64> = b
            .position
            .iter()
            .zip(&a.position)
            .map(|(x1, x0)| x1 - x0)
            .collect();
        let dot = |f: &[f64]| f.iter().zip(&dq).map(|(fi, di)| fi * di).sum::<f64>();
        let fa = match self.viscous_at_end.take() {
            Some(at)
                if at.time == a.time && at.position == a.position && at.velocity == a.velocity =>
            {
                at.force
            }
            _ => self.viscous_force(&a.position, &a.velocity)?,
        };
        let fb = self.viscous_force(&b.position, &b.velocity)?;
        ledger.dissipated += 0.5 * (dot(&fa) + dot(&fb));
        let pressure_force = |s: &WallState| -> Result<Vec<f64>, KernelError> {
            let kernel = SurfaceAreaKernel::chamber_pressure(
                self.ring,
                (self.loads.chamber_pressure)(s.time),
            );
            let mut f = vec![0.0; self.n_ring];
            assemble_residual_into(&[&kernel], &s.position, &mut f)?;
            Ok(f)
        };
        // The kernel's force is −p w ∂A/∂q; the work done on the wall is its negative.
        ledger.pressure_work -= 0.5 * (dot(&pressure_force(a)?) + dot(&pressure_force(b)?));
        ledger.cable_work += self.cable_work_increment(a, b, tensions_a, tensions_b);
        let inertia_work: f64 = (0..self.n_ring)
            .map(|k| 0.5 * self.masses[k] * (a.acceleration[k] + b.acceleration[k]) * dq[k])
            .sum();
        ledger.algorithmic +=
            inertia_work - (self.kinetic(&b.velocity) - self.kinetic(&a.velocity));
        self.viscous_at_end = Some(ViscousAt {
            time: b.time,
            position: b.position.clone(),
            velocity: b.velocity.clone(),
            force: fb,
        });
        Ok(())
    }

    /// `½ (F_n + F_{n+1})·(x_{n+1} − x_n)` with the cable force `T (O − x)/|O − x|`.
    fn cable_work_increment(
        &self,
        a: &WallState,
        b: &WallState,
        tensions_a: &[f64],
        tensions_b: &[f64],
    ) -> f64 {
        let force = |s: &WallState, t: f64, cable: &Cable| {
            let x = self.ring.node_position(&s.position, cable.attachment_node);
            let r = [cable.fairlead[0] - x[0], cable.fairlead[1] - x[1]];
            let d = r[0].hypot(r[1]);
            [t * r[0] / d, t * r[1] / d]
        };
        self.loads
            .cables
            .iter()
            .enumerate()
            .map(|(i, cable)| {
                let fa = force(a, tensions_a[i], cable);
                let fb = force(b, tensions_b[i], cable);
                let xa = self.ring.node_position(&a.position, cable.attachment_node);
                let xb = self.ring.node_position(&b.position, cable.attachment_node);
                0.5 * ((fa[0] + fb[0]) * (xb[0] - xa[0]) + (fa[1] + fb[1]) * (xb[1] - xa[1]))
            })
            .sum()
    }

    fn sample(
        &self,
        state: &WallState,
        tensions: &[f64],
        taut: &[bool],
        ledger: &EnergyLedger,
        iterations: usize,
        area: Option<f64>,
    ) -> Result<DynamicSample, DynamicError> {
        let contraction = (self.loads.contraction)(state.time);
        let h = self.ring.section.thickness;
        let kernel = CableKernel {
            cables: &self.loads.cables,
            contraction,
            modes: vec![CableMode::Slack; self.loads.cables.len()],
            tension_offset: self.n_ring,
        };
        let gaps = self
            .loads
            .cables
            .iter()
            .enumerate()
            .map(|(i, c)| {
                kernel.gap(
                    i,
                    self.ring.node_position(&state.position, c.attachment_node),
                )
            })
            .collect();
        Ok(DynamicSample {
            time: state.time,
            contraction,
            chamber_pressure: (self.loads.chamber_pressure)(state.time),
            enclosed_area: area.unwrap_or_else(|| {
                polygon_area(&self.ring.surface_points(&state.position, 0.5 * h))
            }),
            tensions: tensions.to_vec(),
            gaps,
            taut: taut.to_vec(),
            kinetic_energy: self.kinetic(&state.velocity),
            elastic_energy: self.elastic(&state.position)?,
            dissipated_energy: ledger.dissipated,
            algorithmic_dissipation: ledger.algorithmic,
            cable_work: ledger.cable_work,
            pressure_work: ledger.pressure_work,
            newton_iterations: iterations,
        })
    }

    fn initial_acceleration(&self, state: &WallState) -> Result<Vec<f64>, DynamicError> {
        let ring = self.ring;
        let wall = WallKernel {
            ring,
            viscous: Some(std::borrow::Cow::Owned(ViscousVelocity {
                velocity_offset: state.velocity.clone(),
                state_offset: state.position.clone(),
                rate: 0.0,
            })),
        };
        let pressure =
            SurfaceAreaKernel::chamber_pressure(ring, (self.loads.chamber_pressure)(state.time));
        let mut r = vec![0.0; self.n_ring];
        assemble_residual_into(&[&wall, &pressure], &state.position, &mut r)
            .map_err(|e| DynamicError::Invalid(format!("initial state refused: {e}")))?;
        // Prescribed tensions act from the start: T (O − x)/|O − x| on each attachment.
        if let Some(t) = self.loads.tensions {
            for (cable, ti) in self.loads.cables.iter().zip(t(state.time)) {
                let node = cable.attachment_node;
                let x = self.ring.node_position(&state.position, node);
                let d = [cable.fairlead[0] - x[0], cable.fairlead[1] - x[1]];
                let length = d[0].hypot(d[1]);
                r[3 * node] -= ti * d[0] / length;
                r[3 * node + 1] -= ti * d[1] / length;
            }
        }
        Ok(r.iter().zip(&self.masses).map(|(ri, m)| -ri / m).collect())
    }

    /// One step of size `dt` (halved recursively on failure); returns Newton iterations.
    #[allow(clippy::too_many_arguments)]
    fn advance(
        &mut self,
        state: &mut WallState,
        tensions: &mut [f64],
        taut: &mut [bool],
        dt: f64,
        depth: usize,
        ledger: &mut EnergyLedger,
        info: &mut DynamicInfo,
    ) -> Result<usize, DynamicError> {
        let mut trial = state.clone();
        let mut trial_tensions = tensions.to_vec();
        let mut trial_taut = taut.to_vec();
        match self.try_step(&mut trial, &mut trial_tensions, &mut trial_taut, dt, info) {
            Ok(iterations) => {
                self.ledger_increment(state, &trial, tensions, &trial_tensions, ledger)
                    .map_err(|e| DynamicError::Invalid(format!("energy bookkeeping: {e}")))?;
                *state = trial;
                tensions.copy_from_slice(&trial_tensions);
                taut.copy_from_slice(&trial_taut);
                Ok(iterations)
            }
            Err(StepFailure::Cycling(changes)) if depth >= self.params.max_step_halvings => {
                Err(DynamicError::ActiveSetCycling {
                    time: state.time + dt,
                    changes,
                })
            }
            Err(StepFailure::Newton(reason)) if depth >= self.params.max_step_halvings => {
                Err(DynamicError::NoConvergence {
                    time: state.time,
                    time_step: dt,
                    halvings: depth,
                    reason,
                })
            }
            Err(_) => {
                info.halved_steps += 1;
                let a = self.advance(state, tensions, taut, 0.5 * dt, depth + 1, ledger, info)?;
                let b = self.advance(state, tensions, taut, 0.5 * dt, depth + 1, ledger, info)?;
                Ok(a + b)
            }
        }
    }

    fn try_step(
        &mut self,
        state: &mut WallState,
        tensions: &mut [f64],
        taut: &mut [bool],
        dt: f64,
        info: &mut DynamicInfo,
    ) -> Result<usize, StepFailure> {
        let newmark = GeneralisedAlpha::new(self.params.spectral_radius, dt);
        let n = self.n_ring;
        let (q_star, v_star) =
            newmark.predictors(&state.position, &state.velocity, &state.aux_acceleration);
        let inertia_predictor: Vec<f64> = (0..n)
            .map(|k| {
                newmark.inertia_predictor(
                    q_star[k],
                    state.aux_acceleration[k],
                    state.acceleration[k],
                )
            })
            .collect();
        let time = state.time + dt;
        let contraction = (self.loads.contraction)(time);
        let pressure = (self.loads.chamber_pressure)(time);
        let prescribed = self.loads.tensions.map(|t| t(time));
        let rate = newmark.velocity_factor();
        let wall = WallKernel {
            ring: self.ring,
            viscous: (self.ring.material.viscosity > 0.0).then(|| {
                std::borrow::Cow::Owned(ViscousVelocity {
                    velocity_offset: v_star.clone(),
                    state_offset: q_star.clone(),
                    rate,
                })
            }),
        };
        let pressure_kernel = SurfaceAreaKernel::chamber_pressure(self.ring, pressure);
        let inertia = InertiaKernel {
            masses: &self.masses,
            predictor: &inertia_predictor,
            factor: newmark.inertia_factor(),
        };
        // Predictor: the previous position (the cable constraints hold there).
        let mut x: Vec<f64> = state.position.clone();
        x.extend_from_slice(tensions);
        let r_m = self.ring.mesh.mid_radius;
        let mut total_iterations = 0;
        let mut changes = 0;
        loop {
            let modes: Vec<CableMode> = match &prescribed {
                Some(t) => t
                    .iter()
                    .map(|&ti| CableMode::PrescribedTension(ti))
                    .collect(),
                None => taut
                    .iter()
                    .map(|&t| if t { CableMode::Taut } else { CableMode::Slack })
                    .collect(),
            };
            let cables = CableKernel {
                cables: &self.loads.cables,
                contraction,
                modes,
                tension_offset: n,
            };
            let kernels: [&dyn ElementKernel; 4] = [&wall, &pressure_kernel, &cables, &inertia];
            let mut problem = LevelProblem {
                assembler: &mut self.assembler,
                kernels: &kernels,
                n_nodes: self.ring.n_nodes(),
                mid_radius: r_m,
                scratch: Vec::new(),
            };
            let kinds: Vec<_> = cables.modes.iter().map(std::mem::discriminant).collect();
            // Δt = t_(k+1) − t_k differs from step to step in its last bits; a matrix of a Δt
            // that close is as good a chord.
            let reusable = matches!(&self.factors_for,
                Some((h, k)) if (h - dt).abs() <= 1e-9 * dt && *k == kinds);
            let full = NewtonParams {
                tolerance: self.params.correction_tolerance,
                max_iterations: self.params.max_newton_iterations,
                jacobian: Jacobian::Full,
                min_step_fraction: 1.0,
                estimated_error_stop: false,
                round_off_floor: 0.0,
            };
            let params = if self.params.simplified_newton {
                NewtonParams {
                    jacobian: Jacobian::Simplified {
                        refactor_ratio: SIMPLIFIED_REFACTOR_RATIO,
                        factors_current: reusable,
                    },
                    ..full
                }
            } else {
                full
            };
            let start = x.clone();
            // Whatever happens below, the factors are of this Δt and these cable kinds once a
            // solve succeeds; a failed one may have left them half-made.
            self.factors_for = None;
            let solved = newton::solve(&mut problem, &mut x, &params, time);
            let solved = match solved {
                Ok(solved) => solved,
                Err(_) if self.params.simplified_newton => {
                    x.copy_from_slice(&start);
                    newton::solve(&mut problem, &mut x, &full, time)?
                }
                Err(e) => return Err(e.into()),
            };
            self.factors_for = Some((dt, kinds));
            total_iterations += solved.iterations;
            if prescribed.is_some() {
                break;
            }
            let rule = ActiveSetRule {
                tension_tolerance: 0.0,
                gap_tolerance: 1e-12 * r_m,
            };
            let tensions: Vec<f64> = x[n..].to_vec();
            let ring = self.ring;
            let gap = |i: usize| {
                let node = self.loads.cables[i].attachment_node;
                cables.gap(i, ring.node_position(&x, node))
            };
            let mut released = Vec::new();
            let changed = rule.update(taut, |i| tensions[i], gap, |i| released.push(i));
            for i in released {
                x[n + i] = 0.0;
            }
            if !changed {
                break;
            }
            changes += 1;
            info.active_set_changes += 1;
            if changes > self.params.max_active_set_changes {
                return Err(StepFailure::Cycling(changes));
            }
        }
        for k in 0..n {
            let (aux, a) = (state.aux_acceleration[k], state.acceleration[k]);
            let (aux_new, a_new, v_new) = newmark.correct(x[k], q_star[k], v_star[k], aux, a);
            state.velocity[k] = v_new;
            state.acceleration[k] = a_new;
            state.aux_acceleration[k] = aux_new;
            state.position[k] = x[k];
        }
        tensions.copy_from_slice(&x[n..]);
        state.time = time;
        Ok(total_iterations)
    }
}

/// Convenience: a dynamic-wall run from rest in the reference configuration.
pub fn run_dynamic_wall(
    ring: &RingModel,
    loads: &DynamicLoads<'_>,
    params: DynamicParams,
) -> Result<DynamicResult, DynamicError> {
    DynamicWallSolver::try_new(ring, loads, params)?.run()
}
