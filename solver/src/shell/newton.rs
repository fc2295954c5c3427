//! The sparse Newton driver of the nonlinear shell: equilibrium `f_int(q) + f_p(q) = f_ext` on
//! the free unknowns for dead nodal loads `f_ext` and the follower chamber pressure `p`
//! ([`super::pressure`]), with the incremental rotations folded into the nodal triads after
//! every iteration ([`super::rotations`]).
//!
//! Linear algebra: the tangent is assembled into the fixed pattern of
//! [`crate::assembly::SparseAssembler`] over all nodal unknowns; a fixed unknown's row and
//! column are replaced by the identity (its residual zeroed), which leaves the free block
//! unchanged. The tangent of conservative loads is symmetric, so it is factorised by
//! [`SparseCholesky`] (faer's supernodal `L Lᵀ`, AMD ordering, symbolic analysis once); where
//! it is not positive definite (past a limit or bifurcation point, where the equilibrium is
//! unstable) by the assembler's sparse LU (COLAMD, symbolic analysis once), and the report says
//! so: the Cholesky's failure is the stability test.
//!
//! Convergence: `|r_free| ≤ tolerance · max(|f_ext,free|, |f_p,free|)` (Euclidean norms), with
//! `f_p` the pressure's nodal force at the current state.
//!
//! Constraints ([`ShellNewton::solve_constrained`]): unknowns beyond the shell's (cable
//! tensions, contact forces: Lagrange multipliers, numbered after the `NODE_DOFS n_nodes` nodal
//! unknowns) with the kernels that act on them ([`ShellConstraints`], rebuilt every iteration
//! for the current triads). The tangent is then a saddle point (indefinite), factorised by the
//! sparse LU only; the wall rows converge as above with the constraint forces on the wall in the
//! reference, the constraint rows (gaps in m, pinned multipliers) when their largest entry is
//! below `constraint_tolerance`. The kernels must keep one pattern for the life of the solver
//! (inactive pairs pinned rather than dropped); a different count of unknowns or elements
//! rebuilds it.

use super::cap::{CapPressureKernel, OpeningCap};
use super::mitc4::NODE_DOFS;
use super::model::{ShellError, ShellStructure};
use super::nonlinear::NonlinearShellKernel;
use super::pressure::PressureKernel;
use super::rotations::NodalTriads;
use crate::assembly::{assemble_residual_into, ElementKernel, KernelError, SparseAssembler};
use crate::linalg::{LinearSolveError, SparseCholesky};

/// Why a Newton solve of the shell failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShellNewtonError {
    #[error("element evaluation failed: {0}")]
    Kernel(#[from] KernelError),
    #[error("tangent could not be factorised: {0}")]
    Solve(#[from] LinearSolveError),
    #[error(
        "Newton did not converge in {iterations} iterations (residual {residual:e} of the load)"
    )]
    NotConverged { iterations: usize, residual: f64 },
    #[error("{0}")]
    Shell(#[from] ShellError),
}

/// The chamber's follower pressure: `pressure` (Pa) on the inner surface, and on the cap of
/// the opening if there is one (so that it is work-conjugate to the enclosed volume).
#[derive(Debug, Clone, Copy)]
pub struct Chamber<'a> {
    pub pressure: f64,
    pub cap: Option<&'a OpeningCap>,
}

/// Unknowns beyond the shell's and the kernels on them (module docs).
pub trait ShellConstraints {
    /// Number of extra unknowns (numbered after the shell's nodal unknowns).
    fn n_unknowns(&self) -> usize;
    /// The kernels at the current `triads` (rotation unknowns incremental from them).
    fn kernels<'a>(
        &'a self,
        structure: &'a ShellStructure,
        triads: &'a NodalTriads,
    ) -> Vec<Box<dyn ElementKernel + 'a>>;
}

/// What one converged solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonReport {
    /// Newton iterations (tangent factorisations).
    pub iterations: usize,
    /// Final residual relative to the load.
    pub residual: f64,
    /// Whether the last factorised tangent (free block) was positive definite (`true` if the
    /// solve factorised none); with [`ShellNewton::check_stability`], the tangent at the
    /// solution.
    pub positive_definite: bool,
}

/// The sparse Newton solver of one shell structure (pattern, slots of the constraints and
/// symbolic factorisations built on the first solve and reused).
pub struct ShellNewton {
    /// Relative residual tolerance.
    pub tolerance: f64,
    /// Largest number of iterations per solve.
    pub max_iterations: usize,
    /// Evaluate the elements on the rayon pool.
    pub parallel: bool,
    /// Factorise the tangent at the solution too, so that the report's `positive_definite`
    /// is the stability of the equilibrium found (one more Cholesky per solve).
    pub check_stability: bool,
    /// Largest entry of the constraint rows at convergence ([`Self::solve_constrained`]): m
    /// for gaps, N for pinned multipliers.
    pub constraint_tolerance: f64,
    /// The patterns of the kernel sets used so far: without a chamber, with it, with it and
    /// a cap; then the same with constraints.
    assemblers: [Option<Assembly>; 6],
    /// The shape (unknowns, elements per kernel) each constrained pattern was built for.
    shapes: [Vec<usize>; 6],
    cholesky: SparseCholesky,
}

struct Assembly {
    assembler: SparseAssembler,
    /// Slots of the matrix in a fixed unknown's row or column (zeroed).
    constrained: Vec<usize>,
    /// Slots of the fixed unknowns' diagonal entries (set to one).
    diagonal: Vec<usize>,
    values: Vec<f64>,
}

impl Default for ShellNewton {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            max_iterations: 30,
            parallel: false,
            check_stability: false,
            constraint_tolerance: 1e-11,
            assemblers: [None, None, None, None, None, None],
            shapes: Default::default(),
            cholesky: SparseCholesky::default(),
        }
    }
}

impl Assembly {
    fn new(structure: &ShellStructure, n_extra: usize, kernels: &[&dyn ElementKernel]) -> Self {
        let n_shell = NODE_DOFS * structure.n_nodes();
        let n = n_shell + n_extra;
        let assembler = SparseAssembler::new(n, kernels);
        let fixed = structure.fixed();
        let is_fixed = |i: usize| i < n_shell && fixed[i];
        let matrix = assembler.matrix();
        let symbolic = matrix.symbolic();
        let (mut constrained, mut diagonal) = (Vec::new(), Vec::new());
        for col in 0..n {
            for k in symbolic.col_ptr()[col]..symbolic.col_ptr()[col + 1] {
                let row = symbolic.row_idx()[k];
                if is_fixed(row) || is_fixed(col) {
                    constrained.push(k);
                    if row == col {
                        diagonal.push(k);
                    }
                }
            }
        }
        let nnz = assembler.nnz();
        Self {
            assembler,
            constrained,
            diagonal,
            values: vec![0.0; nnz],
        }
    }

    fn constrain(&mut self) {
        self.values.copy_from_slice(self.assembler.values());
        for &k in &self.constrained {
            self.values[k] = 0.0;
        }
        for &k in &self.diagonal {
            self.values[k] = 1.0;
        }
        self.assembler.set_values(&self.values);
    }
}

fn norm(v: &[f64], fixed: &[bool]) -> f64 {
    v.iter()
        .zip(fixed)
        .filter(|(_, &f)| !f)
        .map(|(x, _)| x * x)
        .sum::<f64>()
        .sqrt()
}

impl ShellNewton {
    /// Solves for equilibrium under the dead nodal loads `load` (generalised forces on the
    /// nodal unknowns, node-major; moments on `α`, `β` act about the current `V_1`, `V_2`) and
    /// the chamber's follower pressure (`None` for none), from
    /// `state` (fixed unknowns must be zero) with `triads` the current triads; both are
    /// updated to the solution (rotation unknowns zero, folded into the triads).
    pub fn solve(
        &mut self,
        structure: &ShellStructure,
        triads: &mut NodalTriads,
        load: &[f64],
        chamber: Option<Chamber>,
        state: &mut [f64],
    ) -> Result<NewtonReport, ShellNewtonError> {
        self.solve_with(structure, triads, load, chamber, None, state)
    }

    /// [`Self::solve`] with the extra unknowns and kernels of `constraints` (module docs):
    /// `state` holds the nodal unknowns followed by the `constraints.n_unknowns()` extra ones,
    /// `load` the nodal unknowns' only. The report's `positive_definite` is `false` (the
    /// saddle-point tangent is factorised by LU, its definiteness not tested).
    pub fn solve_constrained(
        &mut self,
        structure: &ShellStructure,
        triads: &mut NodalTriads,
        load: &[f64],
        chamber: Option<Chamber>,
        constraints: &dyn ShellConstraints,
        state: &mut [f64],
    ) -> Result<NewtonReport, ShellNewtonError> {
        self.solve_with(structure, triads, load, chamber, Some(constraints), state)
    }

    fn solve_with(
        &mut self,
        structure: &ShellStructure,
        triads: &mut NodalTriads,
        load: &[f64],
        chamber: Option<Chamber>,
        constraints: Option<&dyn ShellConstraints>,
        state: &mut [f64],
    ) -> Result<NewtonReport, ShellNewtonError> {
        let n_shell = NODE_DOFS * structure.n_nodes();
        let n_extra = constraints.map_or(0, |c| c.n_unknowns());
        let n = n_shell + n_extra;
        assert!(
            load.len() == n_shell && state.len() == n,
            "one load per nodal unknown, one state per unknown"
        );
        let shell_fixed = structure.fixed();
        let mut fixed = shell_fixed.to_vec();
        fixed.resize(n, false);
        let fixed = &fixed[..];
        let load_norm = norm(load, shell_fixed);
        let mut residual = vec![0.0; n];
        let mut pressure_force = vec![0.0; n];
        let mut constraint_force = vec![0.0; n];
        let mut positive_definite = constraints.is_none();
        let slot = match chamber {
            None => 0,
            Some(Chamber { cap: None, .. }) => 1,
            Some(Chamber { cap: Some(_), .. }) => 2,
        } + if constraints.is_some() { 3 } else { 0 };
        for iteration in 0..=self.max_iterations {
            let shell = NonlinearShellKernel { structure, triads };
            let wall = chamber.map(|c| PressureKernel {
                structure,
                triads,
                pressure: c.pressure,
            });
            let lid = chamber.and_then(|c| {
                c.cap.map(|cap| CapPressureKernel {
                    structure,
                    triads,
                    cap,
                    pressure: c.pressure,
                })
            });
            let owned = constraints.map_or_else(Vec::new, |c| c.kernels(structure, triads));
            let mut kernels: Vec<&dyn ElementKernel> = vec![&shell];
            let mut loads: Vec<&dyn ElementKernel> = Vec::new();
            if let Some(w) = &wall {
                kernels.push(w);
                loads.push(w);
            }
            if let Some(l) = &lid {
                kernels.push(l);
                loads.push(l);
            }
            let extra: Vec<&dyn ElementKernel> = owned.iter().map(|k| k.as_ref()).collect();
            kernels.extend(extra.iter().copied());
            let shape: Vec<usize> = std::iter::once(n)
                .chain(kernels.iter().map(|k| k.n_elements()))
                .collect();
            if self.shapes[slot] != shape {
                self.assemblers[slot] = None;
                self.shapes[slot] = shape;
            }
            let assembly = self.assemblers[slot]
                .get_or_insert_with(|| Assembly::new(structure, n_extra, &kernels));
            if self.parallel {
                assembly
                    .assembler
                    .assemble_parallel(&kernels, state, &mut residual)?;
            } else {
                assembly
                    .assembler
                    .assemble(&kernels, state, &mut residual)?;
            }
            let mut reference = load_norm;
            if !loads.is_empty() {
                assemble_residual_into(&loads, state, &mut pressure_force)?;
                reference = reference.max(norm(&pressure_force[..n_shell], shell_fixed));
            }
            if !extra.is_empty() {
                assemble_residual_into(&extra, state, &mut constraint_force)?;
                reference = reference.max(norm(&constraint_force[..n_shell], shell_fixed));
            }
            for i in 0..n {
                let applied = if i < n_shell { load[i] } else { 0.0 };
                residual[i] = if fixed[i] { 0.0 } else { residual[i] - applied };
            }
            let wall_residual = norm(&residual[..n_shell], shell_fixed);
            // An unloaded structure at rest: nothing to measure against, and nothing left.
            let relative = if reference == 0.0 && wall_residual == 0.0 {
                0.0
            } else {
                wall_residual / reference.max(f64::MIN_POSITIVE)
            };
            let constraint_residual = residual[n_shell..]
                .iter()
                .fold(0.0_f64, |m, r| m.max(r.abs()));
            if std::env::var_os("SHELL_NEWTON_TRACE").is_some() {
                eprintln!(
                    "shell Newton iteration {iteration}: residual {relative:.3e}, constraints \
                     {constraint_residual:.3e}"
                );
            }
            if relative <= self.tolerance && constraint_residual <= self.constraint_tolerance {
                if self.check_stability && constraints.is_none() {
                    assembly.constrain();
                    positive_definite =
                        self.cholesky.factorise(assembly.assembler.matrix()).is_ok();
                }
                return Ok(NewtonReport {
                    iterations: iteration,
                    residual: relative,
                    positive_definite,
                });
            }
            if iteration == self.max_iterations {
                return Err(ShellNewtonError::NotConverged {
                    iterations: iteration,
                    residual: relative,
                });
            }
            assembly.constrain();
            residual.iter_mut().for_each(|r| *r = -*r);
            positive_definite = constraints.is_none()
                && self.cholesky.factorise(assembly.assembler.matrix()).is_ok();
            if positive_definite {
                self.cholesky.solve_in_place(&mut residual)?;
            } else {
                assembly.assembler.solve_in_place(&mut residual)?;
            }
            for i in 0..n {
                state[i] += residual[i];
            }
            drop(extra);
            drop(owned);
            triads.update(&mut state[..n_shell]);
        }
        unreachable!("the loop returns")
    }
}
