//! Static equilibrium of the ring under cables, chamber pressure and dead point loads.
//!
//! Unknowns: ring `q` (`3 n_nodes`), cable tensions `T` (`n_cables`), gauge multipliers (3).
//! Equations: stationarity of `ℒ = Π_int(q) − p w A_inner(q) − F·x + cables + gauge` (see
//! `cables`, `area`, `constraints`). Loads are applied along a load factor `λ ∈ (0, 1]`
//! (contraction `λc`, pressure `λp`, forces `λF`, prescribed tensions `λT`): steps start at
//! `1/initial_steps`, grow ×1.5 after an easy step (≤ 6 Newton iterations), and are halved when
//! Newton fails (no convergence, a fibre stretch through zero, a singular tangent) down to
//! `min_step`; then [`StaticError::NoConvergence`] reports where. Each Newton step backtracks
//! (halves) when the trial state is refused by a kernel. At each load level the cable active set
//! is iterated until no taut cable has `T < −tension_tolerance` and no slack cable has
//! `g < −gap_tolerance`. After each converged step the inner and outer wall surfaces are checked
//! for self-intersection ([`StaticError::SelfContact`]).
//!
//! Gauge: without constraint cables all three rigid motions are fixed; with cables only the
//! rotation about the (first) fairlead, since taut cables fix the translations.

use crate::assembly::{assemble_residual_into, ElementKernel, KernelError, SparseAssembler};
use crate::cables::{ActiveSetRule, Cable, CableKernel, CableMode, CableState};
use crate::linalg::LinearSolveError;
use crate::structure::area::SurfaceAreaKernel;
use crate::structure::beam::WallKernel;
use crate::structure::constraints::{GaugeKernel, NodalForce, NodalForceKernel};
use crate::structure::contact::{self, ContactKernel, ContactParams, ContactSet};
use crate::structure::ring::{first_self_intersection, polygon_area, RingModel};
use crate::time::newton::{self, Jacobian, NewtonError, NewtonParams, NewtonSystem};

/// Loads of a static analysis (all at load factor 1).
#[derive(Debug, Clone, Default)]
pub struct StaticLoads {
    pub cables: Vec<Cable>,
    /// Cable contraction c (m) for constraint cables.
    pub contraction: f64,
    /// Prescribed tensions (N), one per cable, instead of the contraction constraint.
    pub cable_tensions: Option<Vec<f64>>,
    /// Uniform chamber pressure on the inner surface (Pa, positive outwards).
    pub chamber_pressure: f64,
    /// Surface the pressure acts on, as a signed offset along the inward normal (m); `None`
    /// is the inner surface `+h/2` (the chamber), `Some(0.0)` the mid-surface.
    pub pressure_surface_offset: Option<f64>,
    /// Dead nodal forces (N).
    pub nodal_forces: Vec<NodalForce>,
    /// Contact of the inner surface with a rigid core and with itself
    /// (`structure::contact`); `None` (default): none, and a wall that crosses itself is a
    /// [`StaticError::SelfContact`].
    pub contact: Option<ContactParams>,
}

/// Parameters of the static solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticParams {
    pub initial_steps: usize,
    /// Smallest load-factor step before giving up.
    pub min_step: f64,
    pub max_step: f64,
    pub max_newton_iterations: usize,
    /// Newton converges when the correction is below `correction_tolerance · R_m` in positions
    /// and `correction_tolerance` in rotations.
    pub correction_tolerance: f64,
    pub max_active_set_changes: usize,
    /// Release a taut cable when `T < −tension_tolerance` (N).
    pub tension_tolerance: f64,
    /// Engage a slack cable when `g < −gap_tolerance · R_m`.
    pub gap_tolerance: f64,
    pub check_self_contact: bool,
}

impl Default for StaticParams {
    fn default() -> Self {
        Self {
            initial_steps: 10,
            min_step: 1e-4,
            max_step: 0.25,
            max_newton_iterations: 30,
            correction_tolerance: 1e-10,
            max_active_set_changes: 20,
            tension_tolerance: 1e-12,
            gap_tolerance: 1e-12,
            check_self_contact: true,
        }
    }
}

/// What the static solver did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StaticInfo {
    pub load_steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub active_set_changes: usize,
    /// Largest |gauge multiplier| at the solution (N; zero up to round-off for
    /// self-equilibrated loads).
    pub max_gauge_reaction: f64,
}

/// A static solution.
#[derive(Debug, Clone)]
pub struct StaticSolution {
    /// Ring state `q`.
    pub state: Vec<f64>,
    /// Area enclosed by the inner surface, per slice (m², not times width).
    pub enclosed_area: f64,
    /// The same at the reference state (m²).
    pub reference_area: f64,
    /// Inward radial displacement (towards the mesh centre) of each cable's attachment (m).
    pub attachment_inward_displacement: Vec<f64>,
    /// Outward radial displacement of the node midway between each attachment and the next
    /// counter-clockwise (m).
    pub midway_outward_displacement: Vec<f64>,
    pub cables: Vec<CableState>,
    /// Self-intersection of a wall surface at the solution, `(surface, edges)`; only ever `Some`
    /// when `check_self_contact` is off (otherwise it is an error).
    pub self_contact: Option<(&'static str, (usize, usize))>,
    /// Active contact pairs at the solution: node, force (N on the slice), whether the target
    /// is the core.
    pub contacts: Vec<(usize, f64, bool)>,
    pub info: StaticInfo,
}

/// Why a static analysis failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StaticError {
    #[error(
        "the wall cannot follow: no equilibrium at load factor {load_factor} (last converged \
         {converged_load_factor}, step {step} < minimum {min_step}): {reason}"
    )]
    NoConvergence {
        load_factor: f64,
        converged_load_factor: f64,
        step: f64,
        min_step: f64,
        reason: NewtonError,
    },
    #[error(
        "{surface} wall surface touches itself at load factor {load_factor} (contraction \
         {contraction} m): edges {edges:?} intersect"
    )]
    SelfContact {
        surface: &'static str,
        load_factor: f64,
        contraction: f64,
        edges: (usize, usize),
    },
    #[error(
        "cable active set did not settle after {changes} changes at load factor {load_factor}"
    )]
    ActiveSetCycling { changes: usize, load_factor: f64 },
    #[error(
        "the wall penetrates the core or itself by {depth:.3e} m at node {node} at load factor \
         {load_factor}, more than the contact tolerance"
    )]
    Penetration {
        load_factor: f64,
        node: usize,
        depth: f64,
    },
    #[error("invalid static problem: {0}")]
    Invalid(String),
}

/// The Newton system at one load level: the kernels on the solver's assembler, the correction
/// measured as the largest nodal displacement over the mid radius or rotation (rad), and every
/// trial state a kernel refuses (fibre through zero) inadmissible, so that Newton backtracks.
pub(crate) struct LevelProblem<'s, 'k> {
    pub assembler: &'s mut SparseAssembler,
    pub kernels: &'s [&'k dyn ElementKernel],
    pub n_nodes: usize,
    pub mid_radius: f64,
    /// Residual scratch of the admissibility test (empty when backtracking is off).
    pub scratch: Vec<f64>,
}

impl NewtonSystem for LevelProblem<'_, '_> {
    fn dimension(&self) -> usize {
        self.assembler.n_dofs()
    }
    fn evaluate(
        &mut self,
        x: &[f64],
        residual: &mut [f64],
        jacobian: bool,
    ) -> Result<(), KernelError> {
        if jacobian {
            self.assembler.assemble(self.kernels, x, residual)
        } else {
            // A simplified-Newton iteration keeps its factors: the residual alone.
            assemble_residual_into(self.kernels, x, residual)
        }
    }
    fn factorise(&mut self) -> Result<(), LinearSolveError> {
        self.assembler.factorise()
    }
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        self.assembler.solve_factored_in_place(rhs)
    }
    fn update_norm(&self, delta: &[f64], _x: &[f64]) -> (f64, usize) {
        nodal_correction(delta, self.n_nodes, self.mid_radius)
    }
    fn admissible(&mut self, x: &[f64]) -> bool {
        assemble_residual_into(self.kernels, x, &mut self.scratch).is_ok()
    }
}

/// max over nodes of max(|δx|, |δy|)/R_m and |δθ|, with the node's first unknown: the
/// correction measure of the ring's static and Newmark solves.
pub(crate) fn nodal_correction(delta: &[f64], n_nodes: usize, mid_radius: f64) -> (f64, usize) {
    let mut norm = 0.0;
    let mut worst = 0;
    for i in 0..n_nodes {
        let c = (delta[3 * i].abs().max(delta[3 * i + 1].abs()) / mid_radius)
            .max(delta[3 * i + 2].abs());
        if c > norm {
            worst = 3 * i;
        }
        norm = f64::max(norm, c);
    }
    (norm, worst)
}

/// Static solver holding the problem, the scratch and the sparse pattern.
pub struct StaticSolver<'a> {
    ring: &'a RingModel,
    loads: &'a StaticLoads,
    params: StaticParams,
    n_ring: usize,
    n_total: usize,
    gauge_active: [bool; 3],
    fairlead: [f64; 2],
    assembler: SparseAssembler,
    /// Tracked contact pairs; their forces are the unknowns after the gauge multipliers.
    contact: ContactSet,
}

impl<'a> StaticSolver<'a> {
    pub fn try_new(
        ring: &'a RingModel,
        loads: &'a StaticLoads,
        params: StaticParams,
    ) -> Result<Self, StaticError> {
        for (i, c) in loads.cables.iter().enumerate() {
            if c.attachment_node >= ring.n_nodes() {
                return Err(StaticError::Invalid(format!(
                    "cable {i} attached to node {} of a ring with {} nodes",
                    c.attachment_node,
                    ring.n_nodes()
                )));
            }
        }
        if let Some(t) = &loads.cable_tensions {
            if t.len() != loads.cables.len() {
                return Err(StaticError::Invalid(format!(
                    "{} prescribed tensions for {} cables",
                    t.len(),
                    loads.cables.len()
                )));
            }
        }
        let n_ring = ring.n_dofs();
        let n_total = n_ring + loads.cables.len() + 3;
        let constrained = loads.cable_tensions.is_none() && !loads.cables.is_empty();
        let gauge_active = if constrained {
            [false, false, true]
        } else {
            [true; 3]
        };
        let fairlead = loads.cables.first().map_or([0.0, 0.0], |c| c.fairlead);
        let mut solver = Self {
            ring,
            loads,
            params,
            n_ring,
            n_total,
            gauge_active,
            fairlead,
            assembler: SparseAssembler::new(0, &[]),
            contact: ContactSet::default(),
        };
        solver.rebuild_assembler();
        Ok(solver)
    }

    /// The pattern of the current unknowns (ring, tensions, gauge, contact forces).
    fn rebuild_assembler(&mut self) {
        let modes = vec![CableMode::Slack; self.loads.cables.len()];
        let kernels = self.kernels(1.0, &modes);
        let refs: Vec<&dyn ElementKernel> = kernels.iter().map(|k| k.as_ref()).collect();
        let assembler = SparseAssembler::new(self.n_total, &refs);
        drop(kernels);
        self.assembler = assembler;
    }

    /// First unknown of the contact forces.
    fn contact_offset(&self) -> usize {
        self.n_ring + self.loads.cables.len() + 3
    }

    /// Re-projects the contact pairs at `x` (`structure::contact`), resizing `x`'s contact
    /// tail (forces carried over by pair) and the pattern when the pairs change.
    fn refresh_contacts(&mut self, x: &mut Vec<f64>) {
        let Some(params) = &self.loads.contact else {
            return;
        };
        let (set, old) = self.contact.rescan(self.ring, params, &x[..self.n_ring]);
        let n = self.ring.n_nodes();
        if set.pattern(n) == self.contact.pattern(n) {
            self.contact = set;
            return;
        }
        let base = self.contact_offset();
        let forces = ContactSet::carried_forces(&old, &x[base..]);
        x.truncate(base);
        x.extend(forces);
        self.n_total = x.len();
        self.contact = set;
        self.rebuild_assembler();
    }

    fn kernels(&self, load_factor: f64, modes: &[CableMode]) -> Vec<Box<dyn ElementKernel + 'a>> {
        let ring = self.ring;
        let loads = self.loads;
        vec![
            Box::new(WallKernel::elastic(ring)),
            Box::new(SurfaceAreaKernel::chamber_pressure(
                ring,
                load_factor * loads.chamber_pressure,
            )),
            Box::new(CableKernel {
                cables: &loads.cables,
                contraction: load_factor * loads.contraction,
                modes: modes.to_vec(),
                tension_offset: self.n_ring,
            }),
            Box::new(GaugeKernel {
                ring,
                active: self.gauge_active,
                centre: self.fairlead,
                multiplier_offset: self.n_ring + loads.cables.len(),
            }),
            Box::new(NodalForceKernel {
                forces: &loads.nodal_forces,
                factor: load_factor,
            }),
            Box::new(ContactKernel::new(
                ring,
                &loads
                    .contact
                    .unwrap_or_else(|| ContactParams::off(ring.section.thickness)),
                &self.contact,
                self.contact_offset(),
            )),
        ]
    }

    fn modes_for(&self, load_factor: f64, taut: &[bool]) -> Vec<CableMode> {
        match &self.loads.cable_tensions {
            Some(t) => t
                .iter()
                .map(|&ti| CableMode::PrescribedTension(load_factor * ti))
                .collect(),
            None => taut
                .iter()
                .map(|&t| if t { CableMode::Taut } else { CableMode::Slack })
                .collect(),
        }
    }

    /// Newton at fixed load factor and cable modes (`time::newton`, backtracking on refused
    /// states down to α = 1e-3); returns iterations.
    fn newton(
        &mut self,
        x: &mut [f64],
        load_factor: f64,
        modes: &[CableMode],
    ) -> Result<usize, NewtonError> {
        let kernels = self.kernels(load_factor, modes);
        let refs: Vec<&dyn ElementKernel> = kernels.iter().map(|k| k.as_ref()).collect();
        let mut problem = LevelProblem {
            assembler: &mut self.assembler,
            kernels: &refs,
            n_nodes: self.ring.n_nodes(),
            mid_radius: self.ring.mesh.mid_radius,
            scratch: vec![0.0; self.n_total],
        };
        let params = NewtonParams {
            tolerance: self.params.correction_tolerance,
            max_iterations: self.params.max_newton_iterations,
            jacobian: Jacobian::Full,
            min_step_fraction: 1e-3,
            estimated_error_stop: false,
            round_off_floor: 0.0,
        };
        Ok(newton::solve(&mut problem, x, &params, 0.0)?.iterations)
    }

    /// Solves from the reference state.
    pub fn solve(&mut self) -> Result<StaticSolution, StaticError> {
        let mut x = vec![0.0; self.n_total];
        x[..self.n_ring].copy_from_slice(&self.ring.reference_state());
        self.solve_from(&mut x, 0.0)
    }

    /// Continues from `x` (full unknown vector, equilibrium at `start_load_factor`) to 1.
    pub fn solve_from(
        &mut self,
        x: &mut Vec<f64>,
        start_load_factor: f64,
    ) -> Result<StaticSolution, StaticError> {
        // A vector from another solver (a sweep's previous point) carries its own contact
        // tail: start this solver's pairs empty and re-project from the wall state.
        self.contact = ContactSet::default();
        x.truncate(self.contact_offset());
        x.resize(self.contact_offset(), 0.0);
        self.n_total = x.len();
        self.rebuild_assembler();
        let n_cables = self.loads.cables.len();
        let mut info = StaticInfo::default();
        // Every constraint cable starts taut: at zero contraction `g = 0, T = 0` satisfies the
        // complementarity, and the active-set check releases whatever pushes.
        let mut taut = vec![true; n_cables];
        let mut converged = start_load_factor;
        let mut step = (1.0 / self.params.initial_steps as f64).min(self.params.max_step);
        while converged < 1.0 {
            let target = (converged + step).min(1.0);
            self.refresh_contacts(x);
            let mut trial = x.to_vec();
            match self.solve_level(&mut trial, target, &mut taut, &mut info) {
                Ok(iterations) => {
                    x.copy_from_slice(&trial);
                    converged = target;
                    info.load_steps += 1;
                    if self.params.check_self_contact && self.loads.contact.is_none() {
                        self.check_contact(x, converged)?;
                    }
                    if iterations <= 6 {
                        step = (step * 1.5).min(self.params.max_step);
                    }
                }
                Err(LevelFailure::Cycling(changes)) => {
                    return Err(StaticError::ActiveSetCycling {
                        changes,
                        load_factor: target,
                    })
                }
                Err(LevelFailure::Penetration { node, depth }) => {
                    info.rejected_steps += 1;
                    step *= 0.5;
                    if step < self.params.min_step {
                        return Err(StaticError::Penetration {
                            load_factor: target,
                            node,
                            depth,
                        });
                    }
                }
                Err(LevelFailure::Newton(reason)) => {
                    info.rejected_steps += 1;
                    step *= 0.5;
                    if step < self.params.min_step {
                        return Err(StaticError::NoConvergence {
                            load_factor: target,
                            converged_load_factor: converged,
                            step,
                            min_step: self.params.min_step,
                            reason,
                        });
                    }
                }
            }
        }
        Ok(self.solution(x, &taut, info))
    }

    fn solve_level(
        &mut self,
        x: &mut [f64],
        load_factor: f64,
        taut: &mut [bool],
        info: &mut StaticInfo,
    ) -> Result<usize, LevelFailure> {
        let mut iterations = 0;
        let mut changes = 0;
        loop {
            let modes = self.modes_for(load_factor, taut);
            iterations += self
                .newton(x, load_factor, &modes)
                .map_err(LevelFailure::Newton)?;
            if self.loads.cable_tensions.is_some() && self.loads.contact.is_none() {
                break;
            }
            let kernel = CableKernel {
                cables: &self.loads.cables,
                contraction: load_factor * self.loads.contraction,
                modes: modes.clone(),
                tension_offset: self.n_ring,
            };
            let rule = ActiveSetRule {
                tension_tolerance: self.params.tension_tolerance,
                gap_tolerance: self.params.gap_tolerance * self.ring.mesh.mid_radius,
            };
            let (n_ring, cables, ring) = (self.n_ring, &self.loads.cables, self.ring);
            let tensions: Vec<f64> = x[n_ring..n_ring + cables.len()].to_vec();
            let gap = |i: usize| kernel.gap(i, ring.node_position(x, cables[i].attachment_node));
            let mut released = Vec::new();
            // Prescribed tensions have no active set.
            let mut changed = self.loads.cable_tensions.is_none()
                && rule.update(taut, |i| tensions[i], gap, |i| released.push(i));
            for i in released {
                x[n_ring + i] = 0.0;
            }
            if let Some(params) = &self.loads.contact {
                let base = self.contact_offset();
                let q = &x[..n_ring];
                let pairs = &self.contact.pairs;
                let forces: Vec<f64> = x[base..].to_vec();
                let mut active = self.contact.active.clone();
                let contact_rule = ActiveSetRule {
                    tension_tolerance: self.params.tension_tolerance,
                    gap_tolerance: self.params.gap_tolerance * self.ring.mesh.mid_radius,
                };
                changed |= contact_rule.update(
                    &mut active,
                    |k| forces[k],
                    |k| contact::gap(ring, params, q, &pairs[k]),
                    |_| {},
                );
                self.contact.active = active;
                if !changed {
                    {
                        let found = contact::smallest_gap(ring, params, q, 0.0);
                        if let Some((g, pair)) =
                            found.filter(|f| -f.0 > params.penetration_tolerance)
                        {
                            return Err(LevelFailure::Penetration {
                                node: pair.node,
                                depth: -g,
                            });
                        }
                    }
                }
            }
            if !changed {
                break;
            }
            changes += 1;
            info.active_set_changes += 1;
            if changes > self.params.max_active_set_changes {
                return Err(LevelFailure::Cycling(changes));
            }
        }
        info.newton_iterations += iterations;
        Ok(iterations)
    }

    fn check_contact(&self, x: &[f64], load_factor: f64) -> Result<(), StaticError> {
        let h = self.ring.section.thickness;
        for (surface, z) in [("inner", 0.5 * h), ("outer", -0.5 * h)] {
            let points = self.ring.surface_points(x, z);
            if let Some(edges) = first_self_intersection(&points) {
                return Err(StaticError::SelfContact {
                    surface,
                    load_factor,
                    contraction: load_factor * self.loads.contraction,
                    edges,
                });
            }
        }
        Ok(())
    }

    fn solution(&self, x: &[f64], taut: &[bool], mut info: StaticInfo) -> StaticSolution {
        let ring = self.ring;
        let q = &x[..self.n_ring];
        let h = ring.section.thickness;
        let reference = ring.reference_state();
        let radial = |node: usize| {
            let x0 = ring.mesh.nodes[node];
            let r0 = x0[0].hypot(x0[1]);
            let p = ring.node_position(q, node);
            ((p[0] - x0[0]) * x0[0] + (p[1] - x0[1]) * x0[1]) / r0
        };
        let attachment_inward_displacement = self
            .loads
            .cables
            .iter()
            .map(|c| -radial(c.attachment_node))
            .collect();
        let midway_outward_displacement = ring.midway_nodes().into_iter().map(radial).collect();
        let modes = self.modes_for(1.0, &vec![false; self.loads.cables.len()]);
        let kernel = CableKernel {
            cables: &self.loads.cables,
            contraction: self.loads.contraction,
            modes,
            tension_offset: self.n_ring,
        };
        let cables = self
            .loads
            .cables
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let tension = x[self.n_ring + i];
                let gap = kernel.gap(i, ring.node_position(q, c.attachment_node));
                CableState {
                    tension,
                    gap,
                    taut: self.loads.cable_tensions.is_some() || taut[i],
                }
            })
            .collect();
        info.max_gauge_reaction = x[self.n_ring + self.loads.cables.len()..self.contact_offset()]
            .iter()
            .fold(0.0, |m: f64, v| m.max(v.abs()));
        let self_contact = [("inner", 0.5 * h), ("outer", -0.5 * h)]
            .into_iter()
            .find_map(|(surface, z)| {
                first_self_intersection(&ring.surface_points(q, z)).map(|edges| (surface, edges))
            });
        let base = self.contact_offset();
        let contacts = self
            .contact
            .pairs
            .iter()
            .zip(&self.contact.active)
            .enumerate()
            .filter(|(_, (_, &a))| a)
            .map(|(k, (p, _))| {
                (
                    p.node,
                    x[base + k],
                    matches!(p.target, crate::structure::contact::Target::Core),
                )
            })
            .collect();
        StaticSolution {
            contacts,
            self_contact,
            state: q.to_vec(),
            enclosed_area: polygon_area(&ring.surface_points(q, 0.5 * h)),
            reference_area: polygon_area(&ring.surface_points(&reference, 0.5 * h)),
            attachment_inward_displacement,
            midway_outward_displacement,
            cables,
            info,
        }
    }

    /// Number of unknowns (ring, tensions, gauge).
    pub fn n_unknowns(&self) -> usize {
        self.n_total
    }
}

enum LevelFailure {
    Newton(NewtonError),
    Cycling(usize),
    Penetration { node: usize, depth: f64 },
}

/// Convenience: static solution of `loads` on `ring` from the reference state.
pub fn solve_static(
    ring: &RingModel,
    loads: &StaticLoads,
    params: StaticParams,
) -> Result<StaticSolution, StaticError> {
    StaticSolver::try_new(ring, loads, params)?.solve()
}

/// Static contraction sweep: solutions at each contraction of `contractions` (increasing, m),
/// each continued from the previous one ([`ContractionSweep`] point by point).
pub fn contraction_sweep(
    ring: &RingModel,
    cables: &[Cable],
    contractions: &[f64],
    params: StaticParams,
) -> Result<Vec<StaticSolution>, StaticError> {
    let mut sweep = ContractionSweep::new(ring, cables, contractions.to_vec(), params);
    (0..sweep.n_points()).map(|_| sweep.solve_next()).collect()
}

/// A contraction sweep in progress, one point per [`ContractionSweep::solve_next`]: the sweep
/// is a continuation in the contraction, each point solved from the previous point's
/// equilibrium (its load factor starting at `c_prev / c`), the first (or any at c = 0) from
/// the reference state.
pub struct ContractionSweep<'a> {
    ring: &'a RingModel,
    cables: &'a [Cable],
    contractions: Vec<f64>,
    params: StaticParams,
    /// The last solved point: its full unknown vector and its contraction.
    previous: Option<(Vec<f64>, f64)>,
    solved: usize,
    /// Contact of the wall with the core and itself at every point (`None`: none).
    contact: Option<ContactParams>,
}

impl<'a> ContractionSweep<'a> {
    /// A sweep over `contractions` (increasing, m) with nothing solved yet.
    pub fn new(
        ring: &'a RingModel,
        cables: &'a [Cable],
        contractions: Vec<f64>,
        params: StaticParams,
    ) -> Self {
        ContractionSweep {
            ring,
            cables,
            contractions,
            params,
            previous: None,
            solved: 0,
            contact: None,
        }
    }

    /// The same sweep with wall contact (`structure::contact`) at every point.
    pub fn with_contact(mut self, contact: Option<ContactParams>) -> Self {
        self.contact = contact;
        self
    }

    /// Points of the sweep.
    pub fn n_points(&self) -> usize {
        self.contractions.len()
    }

    /// Points solved so far.
    pub fn n_solved(&self) -> usize {
        self.solved
    }

    /// The contraction of point `k` (m).
    pub fn contraction(&self, k: usize) -> f64 {
        self.contractions[k]
    }

    /// Solves the next point, continued from the last one.
    pub fn solve_next(&mut self) -> Result<StaticSolution, StaticError> {
        assert!(
            self.solved < self.contractions.len(),
            "solve_next after the sweep's last point"
        );
        let c = self.contractions[self.solved];
        let loads = StaticLoads {
            cables: self.cables.to_vec(),
            contraction: c,
            contact: self.contact,
            ..Default::default()
        };
        let mut solver = StaticSolver::try_new(self.ring, &loads, self.params)?;
        let (mut x, start) = match self.previous.take() {
            Some((x, c_prev)) if c > 0.0 => (x, c_prev / c),
            _ => {
                let mut x = vec![0.0; solver.n_unknowns()];
                x[..self.ring.n_dofs()].copy_from_slice(&self.ring.reference_state());
                (x, 0.0)
            }
        };
        let solution = solver.solve_from(&mut x, start)?;
        self.previous = Some((x, c));
        self.solved += 1;
        Ok(solution)
    }
}
