//! One step of the coupled model: the step context (BDF2 coefficients, history, predictor), the
//! residual and Jacobian of all kernels, the shared Newton on them (`time::newton`), the cable
//! active set, step cutting and growth, error control, and acceptance (docs/architecture.md,
//! "The life of one time step").

use std::time::Instant;

use super::fluid_index as fi;
use super::kernels::{motor_kernels, CableRodKernel, RodMotorKernel};
use super::kernels::{ChamberCouplingKernel, FluidBodyKernel, Rate};
use super::model::{CoupledError, CoupledModel, StepFailure};
use super::rod_index as ri;
use super::state::{EventKind, PreviousLevel, Restart};
use crate::assembly::{assemble_residual_into, ElementKernel, KernelError};
use crate::cables::rod;
use crate::cables::{ActiveSetRule, CableKernel, CableMode};
use crate::fluid::vortex::PulseState;
use crate::linalg::LinearSolveError;
use crate::structure::beam::ViscousVelocity;
use crate::structure::contact;
use crate::structure::inertia::InertiaKernel;
use crate::structure::ring::first_self_intersection_reusing;
use crate::structure::{AddedMassKernel, ContactKernel, ContactSet, WallKernel};
use crate::time::bdf::{self, quadratic_extrapolation, ErrorEstimate, MAX_STEP_RATIO};
use crate::time::newton::{self, Jacobian, NewtonParams, NewtonSystem};
use crate::time::{landing_step, LANDING_SLACK};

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
        m.factors_for = Some((
            self.ctx.rate_factor,
            self.ctx.modes.clone(),
            self.ctx.contact_active.clone(),
        ));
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

/// The kernels of one step (see [`CoupledModel::kernels`]).
pub(super) struct StepKernels<'a> {
    wall: WallKernel<'a>,
    inertia: InertiaKernel<'a>,
    cables: CableKernel<'a>,
    coupling: ChamberCouplingKernel<'a>,
    fluid: FluidBodyKernel<'a>,
    cable_rod: Option<CableRodKernel<'a>>,
    motor: Option<RodMotorKernel>,
    added_mass: Option<AddedMassKernel<'a>>,
    contact: ContactKernel<'a>,
}

impl StepKernels<'_> {
    /// Every kernel, in the fixed order of the pattern.
    pub(super) fn list(&self) -> Vec<&dyn ElementKernel> {
        let mut list: Vec<&dyn ElementKernel> = vec![
            &self.wall,
            &self.inertia,
            &self.cables,
            &self.coupling,
            &self.fluid,
        ];
        if let (Some(a), Some(b)) = (&self.cable_rod, &self.motor) {
            list.push(a);
            list.push(b);
        }
        if let Some(a) = &self.added_mass {
            list.push(a);
        }
        list.push(&self.contact);
        list
    }
}

/// A solved step, not yet accepted.
struct Attempt {
    pub(super) unknowns: Vec<f64>,
    pub(super) context: StepContext,
    pub(super) iterations: usize,
    pub(super) active_set_changes: usize,
    pub(super) event: Option<EventKind>,
    /// Penetration of the wall at `unknowns` (m; 0 without contact).
    pub(super) penetration: f64,
}

/// Everything fixed during one step attempt.
pub(super) struct StepContext {
    pub(super) time: f64,
    pub(super) step: f64,
    /// Whether the step is a BDF1 (backward Euler) step: the first of a run or after a restart.
    pub(super) first_order: bool,
    pub(super) rate_factor: f64,
    pub(super) contraction: f64,
    pub(super) modes: Vec<CableMode>,
    /// Active flags of the tracked contact pairs (`CoupledState::contact`).
    pub(super) contact_active: Vec<bool>,
    pub(super) viscous: ViscousVelocity,
    pub(super) inertia_factor: f64,
    pub(super) inertia_predictor: Vec<f64>,
    /// The added-mass amplitudes' predictor η* = Φᵀ (q* − q₀) (empty without added mass).
    pub(super) added_mass_predictor: Vec<f64>,
    pub(super) rates: [Rate; fi::COUNT],
    pub(super) rod_rates: [Rate; ri::COUNT],
    pub(super) pulse: PulseState,
}

impl CoupledModel {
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
        // η is linear in q, so its BDF2 acceleration is c² (η − Φᵀ (q* − q₀)) exactly.
        let added_mass_predictor = self
            .added_mass
            .as_ref()
            .map_or_else(Vec::new, |a| a.amplitudes(&predictor));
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
            first_order: s.previous.is_none(),
            rate_factor: c,
            contraction,
            modes,
            contact_active: s.contact.active.clone(),
            viscous,
            inertia_factor: c * c,
            inertia_predictor: predictor,
            added_mass_predictor,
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

    /// The kernels of the step problem in context `ctx`: the one list from which both the
    /// Newton matrix and its pattern (`CoupledModel::build_assembler`) are made.
    pub(super) fn kernels<'a>(
        &'a self,
        ctx: &'a StepContext,
        node_trig: Option<&'a [(f64, f64)]>,
    ) -> StepKernels<'a> {
        let motor_on = self.params.motor.is_some();
        let (cable_rod, motor) = motor_kernels(
            &self.params,
            &self.dofs,
            &ctx.modes,
            ctx.rate_factor,
            ctx.rod_rates,
        );
        StepKernels {
            wall: WallKernel {
                ring: &self.ring,
                viscous: Some(std::borrow::Cow::Borrowed(&ctx.viscous)),
            },
            inertia: InertiaKernel {
                masses: &self.masses,
                predictor: &ctx.inertia_predictor,
                factor: ctx.inertia_factor,
            },
            cables: CableKernel {
                cables: &self.cables,
                // With the motor the contraction c(α) enters through `CableRodKernel`.
                contraction: if motor_on { 0.0 } else { ctx.contraction },
                modes: ctx.modes.clone(),
                tension_offset: self.dofs.cables.start,
            },
            coupling: ChamberCouplingKernel {
                ring: &self.ring,
                node_trig,
                volume_dof: self.dofs.fluid_dof(fi::VOLUME),
                pressure_dof: self.dofs.fluid_dof(fi::PRESSURE),
            },
            fluid: FluidBodyKernel {
                dofs: &self.dofs,
                nozzle: &self.nozzle,
                valve: &self.valve,
                vortex: &self.vortex,
                body: &self.body,
                pulse: ctx.pulse,
                rate_factor: ctx.rate_factor,
                rates: ctx.rates,
                body_volume_offset: self.body_volume_offset,
            },
            cable_rod,
            motor,
            added_mass: self.added_mass.as_ref().map(|a| AddedMassKernel {
                added_mass: a,
                amplitude_offset: self.dofs.added_mass.start,
                predictor: &ctx.added_mass_predictor,
                factor: ctx.inertia_factor,
            }),
            contact: ContactKernel::new(
                &self.ring,
                &self.params.contact,
                &ContactSet {
                    pairs: self.state.contact.pairs.clone(),
                    active: ctx.contact_active.clone(),
                },
                self.dofs.contacts.start,
            ),
        }
    }

    /// Residual at `x`, and the Jacobian values into the assembler when `jacobian`.
    pub(super) fn evaluate(
        &mut self,
        ctx: &StepContext,
        x: &[f64],
        residual: &mut [f64],
        jacobian: bool,
    ) -> Result<(), KernelError> {
        let start = Instant::now();
        // The kernels borrow the model; the assembler is taken out for the fill.
        let mut assembler = std::mem::take(&mut self.assembler);
        // Each node's section angle, once for the two elements that share it.
        let mut node_trig = std::mem::take(&mut self.node_trig);
        node_trig.clear();
        node_trig.extend(
            (self.ring.node_tangent_angles.iter())
                .zip(x[self.dofs.wall.clone()].chunks_exact(3))
                .map(|(&angle, node)| (angle + node[2]).sin_cos()),
        );
        let kernels = self.kernels(ctx, Some(&node_trig));
        let list = kernels.list();
        let result = if jacobian {
            assembler.assemble(&list, x, residual)
        } else {
            assemble_residual_into(&list, x, residual)
        };
        drop(kernels);
        self.assembler = assembler;
        self.node_trig = node_trig;
        self.info.assembly_s += start.elapsed().as_secs_f64();
        result
    }

    /// Newton on the step problem from `x` (the shared `time::newton`); returns the
    /// iterations. With `IntegratorParams::simplified_newton` the LU factors are reused while
    /// each update is at most `refactor_ratio` times the previous one, else refreshed.
    pub(super) fn newton(
        &mut self,
        ctx: &StepContext,
        x: &mut [f64],
    ) -> Result<usize, StepFailure> {
        let ip = self.params.integrator;
        // Factors from an earlier step are reusable only for the same BDF rate factor a0/h
        // (step size and formula), cable set and contact set.
        let reusable = match &self.factors_for {
            Some((rate, modes, contact)) => {
                (rate - ctx.rate_factor).abs() <= 1e-6 * ctx.rate_factor
                    && *modes == ctx.modes
                    && *contact == ctx.contact_active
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
            // The chord iteration's error estimate (time::newton): about one iteration of
            // the 5.8 per step fewer, answers within 2e-6 (docs/performance.md).
            estimated_error_stop: ip.simplified_newton,
            // Contact multipliers slammed together can leave the residual at a round-off
            // floor just above the tolerance (test6-ring at 2π f with error control, t =
            // 6.816 s: updates of 4.7e-9 repeated on fresh Jacobians, residual 1.3e-8); the
            // step cuts that followed went down to 1e-9 s and failed.
            round_off_floor: 100.0,
        };
        let time = ctx.time;
        // The iterate the step starts from, kept for the full-Newton retry below (a buffer the
        // model owns: no allocation per solve).
        let mut start = std::mem::take(&mut self.newton_start);
        start.clear();
        start.extend_from_slice(x);
        let result = newton::solve(&mut StepProblem { model: self, ctx }, x, &params, time);
        let result = match result {
            Ok(info) => Ok(info.iterations),
            // Simplified Newton converges only linearly and stalls where the Jacobian changes
            // fast (a node slammed onto the core by a collapsing wall, test4-ring at 2π f):
            // the same step is tried once with a fresh Jacobian every iteration before it is
            // cut, since a shorter step only makes the problem stiffer.
            Err(_) if ip.simplified_newton => {
                x.copy_from_slice(&start);
                self.info.full_newton_retries += 1;
                let full = NewtonParams {
                    jacobian: Jacobian::Full,
                    ..params
                };
                newton::solve(&mut StepProblem { model: self, ctx }, x, &full, time)
                    .map(|info| info.iterations)
                    .map_err(Into::into)
            }
            Err(e) => Err(e.into()),
        };
        self.newton_start = start;
        result
    }

    /// Cable set after a solve: release taut cables in compression, engage slack ones that
    /// would be stretched. Returns whether anything changed.
    pub(super) fn update_active_set(&self, ctx: &mut StepContext, x: &[f64]) -> bool {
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
        // Contacts by the same rule: release a pair that pulls, close one that penetrates.
        let q = &x[self.dofs.wall.clone()];
        let pairs = &self.state.contact.pairs;
        let force = |k: usize| x[self.dofs.contacts.start + k];
        let gap = |k: usize| contact::gap(&self.ring, &self.params.contact, q, &pairs[k]);
        let contact_changed =
            ActiveSetRule::EXACT.update(&mut ctx.contact_active, force, gap, |_| {});
        changed || contact_changed
    }

    /// The penetration of the wall at `x` (m; 0 when nothing penetrates) and the node: minus
    /// the smallest gap of every pair, freshly projected, from both sides.
    pub(super) fn penetration(&mut self, x: &[f64]) -> (f64, usize) {
        let q = &x[self.dofs.wall.clone()];
        let params = &self.params.contact;
        let smallest = if contact::scan_contains_the_penetrating_pairs(
            &self.ring,
            params.detection_distance,
        ) {
            // One scan for this check and the next step's re-projection.
            let pairs = self
                .scans
                .scan(&self.ring, params, q, params.detection_distance);
            let smallest =
                contact::smallest_gap_of(&self.ring, params, q, &pairs).filter(|&(g, _)| g < 0.0);
            self.last_scan = Some((q.to_vec(), pairs));
            smallest
        } else {
            contact::smallest_gap(&self.ring, params, q, 0.0)
        };
        match smallest {
            Some((g, pair)) => (-g, pair.node),
            None => (0.0, 0),
        }
    }

    /// The step of length `h` solved with the cable set it starts with: unknowns, context and
    /// Newton iterations.
    pub(super) fn solve_fixed_set(
        &mut self,
        h: f64,
    ) -> Result<(Vec<f64>, StepContext, usize), StepFailure> {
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
        let locate = self.params.integrator.event_location;
        match self.attempt_with(h, locate) {
            // A located step that then fails (the active set's re-solve on a sliver step, where
            // an engaging cable must stop its node within microseconds) is taken whole, the
            // event left to the active set, before the step is cut: cutting would locate the
            // same sliver again (test3-ring at 2π f, t = 3.77 s, failed so at every cut).
            Err(_) if locate && self.last_attempt_located => self.attempt_with(h, false),
            result => result,
        }
    }

    /// [`Self::attempt`] with or without event location.
    fn attempt_with(&mut self, h: f64, locate: bool) -> Result<Attempt, StepFailure> {
        self.last_attempt_located = false;
        let (x, ctx, iterations) = self.solve_fixed_set(h)?;
        let (mut x, mut ctx, spent, event) = if locate {
            self.locate_event(h, x, ctx)
        } else {
            (x, ctx, 0, None)
        };
        self.last_attempt_located = event.is_some();
        let mut iterations = iterations + spent;
        for changes in 0..=self.params.integrator.max_active_set_changes {
            if changes > 0 {
                iterations += self.newton(&ctx, &mut x)?;
            }
            if !self.update_active_set(&mut ctx, &x) {
                let mut penetration = 0.0;
                if self.params.contact.enabled() {
                    let (depth, node) = self.penetration(&x);
                    if depth > self.params.contact.penetration_tolerance {
                        return Err(StepFailure::Penetration { node, depth });
                    }
                    penetration = depth;
                }
                return Ok(Attempt {
                    unknowns: x,
                    context: ctx,
                    iterations,
                    active_set_changes: changes,
                    event,
                    penetration,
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
        self.advance_towards(dt, true)
    }

    /// One accepted step of at most `dt` with error control (without it, exactly `dt` as
    /// [`Self::advance`]): the time loop's step. Landing exactly on `dt` after a rejected or
    /// event-shortened step forced two short steps where the controller asked for one
    /// (h, rejected, h/2, h/2: a third of test1-ring's steps, docs/performance.md).
    pub fn advance_at_most(&mut self, dt: f64) -> Result<(), CoupledError> {
        self.advance_towards(dt, self.params.integrator.error_tolerance.is_none())
    }

    fn advance_towards(&mut self, dt: f64, exact: bool) -> Result<(), CoupledError> {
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
            // The two backward-Euler steps after a velocity jump are short, so that their
            // damping of the fast transient the impact starts (the chamber pressure swinging
            // by a kilopascal while the valve shuts) stays small; BDF2 then grows the step
            // back by at most MAX_STEP_RATIO per step (docs/physics.md §6.5).
            if self.state.restart != Restart::None {
                let ip = &self.params.integrator;
                cap = cap.min(ip.restart_step_fraction * ip.time_step);
            }
            // Land on t_end without a sliver step: the last two steps share what is left.
            let step = if exact || remaining <= cap * (1.0 + LANDING_SLACK) {
                landing_step(remaining, cap)
            } else {
                // The time loop lands on its scheduled times; within a call the controller's
                // step stands.
                cap
            };
            if self.params.contact.enabled() {
                self.refresh_contacts()?;
            }
            let attempt = match self.attempt(step) {
                Ok(attempt) => attempt,
                Err(reason) => {
                    cuts += 1;
                    // The cuts of one call are bounded, and so is the step: with error control
                    // each call is one step, and a step that fails, is cut, succeeds and fails
                    // again would otherwise go on shrinking from call to call (test4-ring with
                    // a Newton tolerance of 1e-8 at 14.04 s: "accepted" steps of 1e-17 s,
                    // below the time's round-off, then a Newton singular at 1e-21 s).
                    let ip = &self.params.integrator;
                    let base = match ip.error_tolerance {
                        Some(_) => ip.min_time_step,
                        None => ip.time_step,
                    };
                    let shortest = base * 0.5_f64.powi(ip.max_step_cuts as i32);
                    if cuts > ip.max_step_cuts || 0.5 * step < shortest {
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
            // A cable that the active set engages inside a BDF2 step, or a contact it closes,
            // is a velocity jump that the step's BDF2 differences across, and whose loss
            // only an estimate could book. The step is taken again as the restart's first
            // backward-Euler step, whose own identity books the jump (Carnot, docs/physics.md
            // §6.5). With the water's added mass the estimate missed most of it: paper-rate
            // test2-ring at 1.2024 s, four cables engaging in a 1.4 ms step just after a rod
            // turn, estimated 2.9e-5 J against 1.5e-4 J lost, balance error 9e-3.
            if self.state.restart == Restart::None
                && !attempt.context.first_order
                && attempt.event.is_none()
                && self.jumps_inside(&attempt.context)
            {
                self.state.restart = Restart::Jump;
                self.state.previous = None;
                self.info.in_step_restarts += 1;
                continue;
            }
            let taken = attempt.context.step;
            let ip = self.params.integrator;
            // A step that deepens the fresh penetration by more than the contact's growth
            // bound is retaken shorter (the held geometry's residue falls as h², so the factor
            // is a square root), down to the shortest step, where the hard tolerance of
            // `attempt` alone applies (ContactParams::penetration_growth).
            if ip.error_tolerance.is_some() && self.params.contact.enabled() {
                let start = match self.state_penetration {
                    Some(depth) => depth,
                    None => {
                        let x = self.state.unknowns.clone();
                        self.penetration(&x).0
                    }
                };
                self.state_penetration = Some(start);
                let allowed = start.max(0.0) + self.params.contact.penetration_growth;
                if attempt.penetration > allowed && taken > ip.min_time_step * (1.0 + LANDING_SLACK)
                {
                    self.info.penetration_retakes += 1;
                    let factor = (0.9 * (allowed / attempt.penetration).sqrt()).clamp(0.1, 0.5);
                    h = (taken * factor).max(ip.min_time_step);
                    continue;
                }
            }
            if let Some(rtol) = ip.error_tolerance {
                let err = self.local_error(&attempt.unknowns, taken, rtol);
                let factor = bdf::step_factor(err);
                if rejects(err, taken, ip.min_time_step) {
                    self.info.rejected_steps += 1;
                    h = (taken * factor).max(ip.min_time_step);
                    continue;
                }
                self.accept_attempt(attempt)?;
                self.next_step = (taken * factor).clamp(ip.min_time_step, ip.time_step);
                if !exact {
                    return Ok(());
                }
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

    /// Whether the step in context `ctx` engages a cable that was slack at its start or
    /// closes a contact that was open: a velocity jump inside the step.
    fn jumps_inside(&self, ctx: &StepContext) -> bool {
        let engaged = (self.state.taut.iter())
            .zip(&ctx.modes)
            .any(|(&before, &after)| !before && after == CableMode::Taut);
        let closed = (self.state.contact.active.iter())
            .zip(&ctx.contact_active)
            .any(|(&before, &after)| !before && after);
        engaged || closed
    }

    fn accept_attempt(&mut self, attempt: Attempt) -> Result<(), CoupledError> {
        self.info.active_set_changes += attempt.active_set_changes;
        self.state_penetration = Some(attempt.penetration);
        let event = attempt.event;
        if let Some(kind) = event {
            self.events.push((attempt.context.time, kind));
        }
        self.info.max_penetration = self.info.max_penetration.max(attempt.penetration);
        let closed = (self.state.contact.active.iter())
            .zip(&attempt.context.contact_active)
            .any(|(&before, &after)| !before && after);
        // A located cable engagement, a contact that closes and a rod turn that reverses taut
        // cables each change some nodes' velocity at once: a velocity jump. The step after it
        // is a short backward-Euler step, whose own dissipation of the jump is the impact loss
        // (Carnot); the one after that is backward Euler again, so that BDF2's history never
        // differences across the jump (docs/physics.md §6.5). A cable that the active set
        // engages inside a step keeps the history and is booked by the estimate ½ m ġ².
        let jumps = closed
            || matches!(
                event,
                Some(EventKind::CableTaut(_) | EventKind::ContactTouch(_))
            )
            || (event == Some(EventKind::RodTurn)
                && attempt.context.modes.contains(&CableMode::Taut));
        let phase = self.state.restart;
        // The step across the jump books it (Carnot): the restart's first step, and any other
        // backward-Euler step with a jump inside (a contact closing in the restart's second
        // step, which before booked nothing); the step that ends before it books nothing; an
        // engagement inside a step that keeps the history books the estimate.
        let across = phase == Restart::Jump
            || (attempt.context.first_order && self.jumps_inside(&attempt.context));
        let estimate = if across || jumps {
            0.0
        } else {
            self.impact_loss(&attempt.unknowns, &attempt.context)
        };
        self.accept(
            attempt.unknowns,
            attempt.context,
            attempt.iterations,
            across,
        )?;
        self.state.energy.impact_dissipated += estimate;
        // Before this (session 7) only located engagements restarted BDF2, with one
        // full-length backward-Euler step; the next BDF2 step then differenced the velocity
        // across the jump (a spurious impulse, the chattering of a held cable) and the energy
        // residue did not fall with h (docs/physics.md §6.5).
        self.state.restart = if jumps {
            Restart::Jump
        } else if phase == Restart::Jump {
            Restart::Settle
        } else {
            Restart::None
        };
        if self.state.restart != Restart::None {
            self.state.previous = None;
        }
        if event.is_some() {
            // The solution's higher derivatives jump at an event: the error estimate must
            // not reach across it (its quadratic through three levels would see the jump).
            self.state.older = None;
        }
        Ok(())
    }

    /// Estimated BDF2 local error of a candidate `x` for a step `h`, scaled by
    /// rtol (s_i + |x_i|) and maximised over the differential unknowns (wall, Q_n, y_v, S,
    /// x_b, U, W_n, W_v, V_c and the rod; not the multipliers p_c, p_o, Q_v, T, λ, nor the
    /// added-mass amplitudes, which are linear in the wall's unknowns). y''' comes from
    /// the quadratic through the last three levels: x − x_pred = (y'''/6) Π_k (t − t_k); the
    /// variable-step BDF2 error is (1+ω)²/(6ω(1+2ω)) h³ y''' (`time::bdf::ErrorEstimate`). 0 until
    /// three levels exist.
    pub(super) fn local_error(&self, x: &[f64], h: f64, rtol: f64) -> f64 {
        let s = &self.state;
        let (Some(p1), Some(p2)) = (&s.previous, &s.older) else {
            return 0.0;
        };
        let t = s.time;
        let estimate = ErrorEstimate::new([t - p1.step - p2.step, t - p1.step, t, t + h]);
        let algebraic =
            [fi::PRESSURE, fi::OVERPRESSURE, fi::VALVE_FLOW].map(|k| self.dofs.fluid_dof(k));
        let mut worst: f64 = 0.0;
        for (i, &xi) in x.iter().enumerate() {
            if self.dofs.cables.contains(&i)
                || self.dofs.contacts.contains(&i)
                || self.dofs.added_mass.contains(&i)
                || algebraic.contains(&i)
            {
                continue;
            }
            let lte = estimate.error([p2.unknowns[i], p1.unknowns[i], s.unknowns[i], xi]);
            worst = worst.max(lte / (rtol * (self.scales[i] + xi.abs())));
        }
        worst
    }

    /// Books the contact counters of the step just accepted (`old_active`: the flags it
    /// started with).
    fn contact_statistics(&mut self, ctx: &StepContext, old_active: &[bool]) {
        let forces = &self.state.unknowns[self.dofs.contacts.clone()];
        if ctx.contact_active.iter().any(|&a| a) {
            self.info.contact_time += ctx.step;
        }
        let (mut total, mut peak) = (0.0_f64, 0.0_f64);
        for (k, &active) in ctx.contact_active.iter().enumerate() {
            if active {
                total += forces[k];
                peak = peak.max(forces[k]);
                if !old_active[k] {
                    self.info.contact_touches += 1;
                }
            }
        }
        self.info.peak_contact_force = self.info.peak_contact_force.max(peak);
        self.info.peak_total_contact_force = self.info.peak_total_contact_force.max(total);
    }

    /// Makes `x` the new level: rates, history, cable set, pulse, the ledger (with the
    /// step's cable impact loss `impact`, J, booked before the balances are evaluated, so that
    /// the run's maxima never see a step without its impact), diagnostics and counters.
    pub(super) fn accept(
        &mut self,
        x: Vec<f64>,
        ctx: StepContext,
        iterations: usize,
        across_jump: bool,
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
        let jump = across_jump.then(|| self.jump_loss(&x, &v));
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
        let old_active =
            std::mem::replace(&mut self.state.contact.active, ctx.contact_active.clone());
        let mut pulse = ctx.pulse;
        let u = self.nozzle.velocity(self.fluid(fi::NOZZLE_FLOW));
        self.vortex.end_step(&mut pulse, u);
        self.state.pulse = pulse;
        let (powers, elastic) = self.powers(&ctx)?;
        self.state
            .energy
            .integrate(powers, ctx.step, ctx.first_order);
        if let Some((body, ground)) = jump {
            self.state.energy.impact_dissipated += body;
            self.state.energy.impact_dissipated_ground += ground;
        }
        self.info.steps += 1;
        self.info.newton_iterations += iterations;
        self.last = self.diagnostics_with_elastic(iterations, elastic)?;
        if self.state.time > 0.1 {
            self.info.max_relative_energy_balance_error = self
                .info
                .max_relative_energy_balance_error
                .max(self.last.relative_energy_balance_error);
            self.info.max_relative_energy_balance_error_ground = self
                .info
                .max_relative_energy_balance_error_ground
                .max(self.last.relative_energy_balance_error_ground);
        }
        let q = &self.state.unknowns[self.dofs.wall.clone()];
        let h_wall = self.params.ring.thickness;
        let [inner, outer] = self
            .ring
            .surface_point_pair(q, [0.5 * h_wall, -0.5 * h_wall]);
        let [inner_order, outer_order] = &mut self.crossing_orders;
        if first_self_intersection_reusing(&inner, inner_order).is_some() {
            self.info.inner_crossing_steps += 1;
            self.info
                .first_inner_crossing_time
                .get_or_insert(self.state.time);
        }
        if first_self_intersection_reusing(&outer, outer_order).is_some() {
            self.info.outer_crossing_steps += 1;
        }
        self.contact_statistics(&ctx, &old_active);
        let expelled = self.reference_volume - self.fluid(fi::VOLUME);
        self.info.max_expelled_volume = self.info.max_expelled_volume.max(expelled);
        // The largest residuals over the run relative to the largest expelled volume so far
        // (a ratio of maxima: a running maximum of ratios would divide the first steps'
        // round-off by their nearly zero expelled volume).
        let i = &mut self.info;
        i.max_mass_balance_residual = i
            .max_mass_balance_residual
            .max(self.last.mass_balance_residual);
        i.max_volume_constraint_residual = i
            .max_volume_constraint_residual
            .max(self.last.volume_constraint_residual);
        if i.max_expelled_volume > 0.0 {
            i.max_relative_mass_balance_error = i.max_mass_balance_residual / i.max_expelled_volume;
            i.max_relative_volume_constraint_error =
                i.max_volume_constraint_residual / i.max_expelled_volume;
        }
        Ok(())
    }
}

/// Whether the error control rejects a step of length `taken` with the scaled error `err`:
/// above 1, unless the step is already the shortest the control allows. A step that lands on
/// a scheduled time may be stretched onto it by up to [`LANDING_SLACK`] relative, so a step at
/// the floor can come out a hair longer than `min_time_step`; rejecting it retried the same
/// stretched step for ever (test1-ring with the water's added mass at t = 32.63613 s, hung at
/// err = 4.6).
fn rejects(err: f64, taken: f64, min_time_step: f64) -> bool {
    err > 1.0 && taken > min_time_step * (1.0 + LANDING_SLACK)
}

#[cfg(test)]
mod error_control_tests {
    use super::*;

    /// A step at the floor that the landing stretched onto a scheduled time is accepted
    /// whatever its error (it was rejected, and retried unchanged, for ever); a longer one
    /// with an error above 1 is rejected, one with an error below 1 accepted.
    #[test]
    fn a_step_stretched_onto_the_floor_is_not_rejected_for_ever() {
        let floor = 1e-5;
        let stretched = landing_step(floor * (1.0 + 0.5 * LANDING_SLACK), floor);
        assert!(stretched > floor, "the landing stretches the step");
        assert!(!rejects(4.6, stretched, floor));
        assert!(!rejects(4.6, floor, floor));
        assert!(rejects(4.6, floor * (1.0 + 2.0 * LANDING_SLACK), floor));
        assert!(rejects(1.0 + 1e-12, 2.0 * floor, floor));
        assert!(!rejects(1.0, 2.0 * floor, floor));
    }
}
