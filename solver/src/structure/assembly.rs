//! Element kernels and the global assembler.
//!
//! Every contribution to the ring's equations (beam elements, the pressure/area functional,
//! cables, gauge constraints, inertia) is an [`ElementKernel`]: a set of "elements", each acting
//! on a fixed number of global unknowns, that fills local buffers with its energy, its force
//! (the gradient of the energy, or a non-potential force such as inertia or viscosity) and its
//! tangent `∂force/∂state` (row-major, `n_local × n_local`). The residual of the global system
//! is the sum of the kernel forces; Newton solves `K δ = −r`.
//!
//! [`SparseAssembler`] builds the sparsity pattern once from the kernels' element dof lists
//! (entries of inactive cables stay in the pattern as explicit zeros), stores for every local
//! entry its slot in the value array, and refills values each Newton iteration; the sparse LU
//! symbolic factorisation is computed on the first factorisation and reused afterwards. The
//! assembler knows no physics. With [`SparseAssembler::use_bordered_band`] it factorises with
//! [`BorderedBandLu`] instead (a banded interior plus a dense border eliminated last, linear in
//! the ring size; see [`super::bordered`]).
//!
//! Two assembly paths fill the same values: [`SparseAssembler::assemble`] (serial) and
//! [`SparseAssembler::assemble_parallel`] (rayon). The parallel path evaluates every element of
//! a kernel concurrently into its own slot of a per-kernel scratch buffer, then scatters the
//! buffers serially in the serial path's order (kernel by kernel, element by element), so both
//! paths perform the same floating-point additions in the same order and agree bitwise; a
//! failing kernel reports the same (first) element in both. The analyses use the serial path;
//! whether the parallel one pays is measured in `benches/assembly.rs` (docs/performance.md).

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use rayon::prelude::*;

use super::bordered::BorderedBandLu;

/// A kernel refused a state (e.g. a fibre stretch that is not positive).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KernelError {
    #[error(
        "element {element}: fibre stretch {stretch} is not positive (wall folded through itself)"
    )]
    NonPositiveStretch { element: usize, stretch: f64 },
    #[error(
        "element {element}: cable attachment coincides with the fairlead (distance {distance} m)"
    )]
    CableAtFairlead { element: usize, distance: f64 },
    #[error("element {element}: non-finite value in the kernel")]
    NonFinite { element: usize },
}

/// One contribution to the global residual and tangent (see the module docs).
///
/// Kernels are `Sync` (they are read-only descriptions of a state-dependent operator) so that
/// [`SparseAssembler::assemble_parallel`] can evaluate elements on several threads.
pub trait ElementKernel: Sync {
    /// Number of elements of this kernel.
    fn n_elements(&self) -> usize;
    /// Number of global unknowns each element acts on.
    fn n_local_dofs(&self) -> usize;
    /// Global unknown indices of `element`, in local order.
    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]);
    /// Energy of the element (the potential whose gradient the force is; 0 for kernels that
    /// are not potential, such as inertia and viscosity).
    fn energy(&self, element: usize, local_state: &[f64]) -> Result<f64, KernelError>;
    /// Fills `force` (length `n_local`) with the element's contribution to the residual.
    fn internal_force_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError>;
    /// Fills `stiffness` (row-major `n_local × n_local`) with `∂force/∂local_state`.
    fn stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError>;
    /// Both at once (what the assembler calls); kernels override it to share the constitutive
    /// evaluation.
    fn force_and_stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        self.internal_force_into(element, local_state, force)?;
        self.stiffness_into(element, local_state, stiffness)
    }
}

/// Sum of all kernel energies at `state`.
pub fn total_energy(kernels: &[&dyn ElementKernel], state: &[f64]) -> Result<f64, KernelError> {
    let mut total = 0.0;
    for kernel in kernels {
        let n = kernel.n_local_dofs();
        let mut dofs = vec![0; n];
        let mut local = vec![0.0; n];
        for e in 0..kernel.n_elements() {
            kernel.local_dofs_into(e, &mut dofs);
            gather(state, &dofs, &mut local);
            total += kernel.energy(e, &local)?;
        }
    }
    Ok(total)
}

/// Global residual (sum of kernel forces) at `state`, written into `residual`.
pub fn assemble_residual_into(
    kernels: &[&dyn ElementKernel],
    state: &[f64],
    residual: &mut [f64],
) -> Result<(), KernelError> {
    residual.iter_mut().for_each(|r| *r = 0.0);
    for kernel in kernels {
        let n = kernel.n_local_dofs();
        let mut dofs = vec![0; n];
        let mut local = vec![0.0; n];
        let mut force = vec![0.0; n];
        for e in 0..kernel.n_elements() {
            kernel.local_dofs_into(e, &mut dofs);
            gather(state, &dofs, &mut local);
            kernel.internal_force_into(e, &local, &mut force)?;
            for (a, &da) in dofs.iter().enumerate() {
                residual[da] += force[a];
            }
        }
    }
    Ok(())
}

/// Dense global tangent (for eigenvalue analyses and tests), `n_dofs × n_dofs`.
pub fn assemble_dense_tangent(
    kernels: &[&dyn ElementKernel],
    state: &[f64],
) -> Result<nalgebra::DMatrix<f64>, KernelError> {
    let n_dofs = state.len();
    let mut k_global = nalgebra::DMatrix::zeros(n_dofs, n_dofs);
    for kernel in kernels {
        let n = kernel.n_local_dofs();
        let mut dofs = vec![0; n];
        let mut local = vec![0.0; n];
        let mut k_local = vec![0.0; n * n];
        for e in 0..kernel.n_elements() {
            kernel.local_dofs_into(e, &mut dofs);
            gather(state, &dofs, &mut local);
            kernel.stiffness_into(e, &local, &mut k_local)?;
            for a in 0..n {
                for b in 0..n {
                    k_global[(dofs[a], dofs[b])] += k_local[a * n + b];
                }
            }
        }
    }
    Ok(k_global)
}

fn gather(state: &[f64], dofs: &[usize], local: &mut [f64]) {
    for (l, &d) in local.iter_mut().zip(dofs) {
        *l = state[d];
    }
}

/// Why a linear solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearSolveError {
    #[error("kernel failed during assembly: {0}")]
    Kernel(#[from] KernelError),
    #[error("sparse LU failed: {message}")]
    Factorisation { message: String },
    #[error("tangent is singular: the solution of the Newton system is not finite")]
    Singular,
    /// The bordered band LU ([`super::bordered`]) met a zero or non-finite pivot.
    #[error("tangent is singular: pivot {pivot} in the column of unknown {unknown} ({block})")]
    ZeroPivot {
        /// Global index of the unknown whose column had no usable pivot.
        unknown: usize,
        /// The pivot found (0 or not finite).
        pivot: f64,
        /// Which factor failed: "interior band" or "Schur complement".
        block: &'static str,
    },
    /// The interior block of a bordered band LU ([`super::bordered`]) is not banded: its
    /// bandwidths are as large as the block itself, so the border misses a coupling (e.g. the
    /// ring's wrap-around node).
    #[error(
        "interior block of {n_interior} unknowns is not banded (lower bandwidth {lower}, \
         upper {upper}): the border misses a coupling"
    )]
    NotBanded {
        /// Number of interior unknowns.
        n_interior: usize,
        /// Lower bandwidth of the interior block.
        lower: usize,
        /// Upper bandwidth of the interior block.
        upper: usize,
    },
}

/// Sparse assembler with a fixed pattern and a reused symbolic LU (see the module docs).
pub struct SparseAssembler {
    n_dofs: usize,
    /// The tangent: pattern fixed at construction, values refilled by `assemble`.
    matrix: SparseColMat<usize, f64>,
    /// For kernel `k`, element `e`, local entry `(a, b)`: slot in `values`.
    slots: Vec<Vec<usize>>,
    /// How the tangent is factorised, with the factors of the last factorisation.
    factoriser: Factoriser,
    /// Scratch of the parallel path: for kernel `k`, element `e`, its force (`n`) followed by
    /// its row-major tangent (`n²`).
    element_buffers: Vec<Vec<f64>>,
}

/// The assembler's linear solver.
enum Factoriser {
    /// faer's sparse LU: the symbolic analysis of the first factorisation, reused, and the
    /// numeric factors of the last.
    Sparse {
        symbolic: Option<SymbolicLu<usize>>,
        lu: Option<Lu<usize, f64>>,
    },
    /// The bordered band LU ([`super::bordered`]), which holds its own factors.
    BorderedBand(BorderedBandLu),
}

/// Smallest number of elements one rayon task evaluates (a wall element costs about half a
/// microsecond, so smaller tasks would be dominated by scheduling).
const PARALLEL_MIN_ELEMENTS: usize = 32;
/// Smallest number of local tangent entries one rayon task fills, so that kernels with tiny
/// elements (inertia: one entry each) get correspondingly longer tasks.
const PARALLEL_MIN_ENTRIES: usize = 2048;

/// Fills `buffer` with every element's force and tangent (layout of `element_buffers`), on the
/// rayon pool when the kernel has enough work for two tasks; returns the error of the first
/// failing element in element order, whichever thread found it.
fn evaluate_elements(
    kernel: &dyn ElementKernel,
    state: &[f64],
    buffer: &mut Vec<f64>,
) -> Option<KernelError> {
    let n = kernel.n_local_dofs();
    let stride = n + n * n;
    buffer.resize(kernel.n_elements() * stride, 0.0);
    let evaluate = |(dofs, local): &mut (Vec<usize>, Vec<f64>), (e, chunk): (usize, &mut [f64])| {
        kernel.local_dofs_into(e, dofs);
        gather(state, dofs, local);
        let (force, k_local) = chunk.split_at_mut(n);
        kernel
            .force_and_stiffness_into(e, local, force, k_local)
            .err()
            .map(|error| (e, error))
    };
    let min_len = PARALLEL_MIN_ELEMENTS.max(PARALLEL_MIN_ENTRIES / (n * n).max(1));
    let failure = if kernel.n_elements() < 2 * min_len {
        let mut scratch = (vec![0; n], vec![0.0; n]);
        buffer
            .chunks_mut(stride)
            .enumerate()
            .find_map(|item| evaluate(&mut scratch, item))
    } else {
        buffer
            .par_chunks_mut(stride)
            .enumerate()
            .with_min_len(min_len)
            .map_init(|| (vec![0; n], vec![0.0; n]), evaluate)
            .filter_map(|failure| failure)
            .min_by_key(|(e, _)| *e)
    };
    failure.map(|(_, error)| error)
}

impl SparseAssembler {
    /// Builds the pattern of all kernels on `n_dofs` unknowns (every diagonal entry included).
    pub fn new(n_dofs: usize, kernels: &[&dyn ElementKernel]) -> Self {
        let mut columns: Vec<Vec<usize>> = (0..n_dofs).map(|j| vec![j]).collect();
        for kernel in kernels {
            let n = kernel.n_local_dofs();
            let mut dofs = vec![0; n];
            for e in 0..kernel.n_elements() {
                kernel.local_dofs_into(e, &mut dofs);
                for &col in &dofs {
                    for &row in &dofs {
                        columns[col].push(row);
                    }
                }
            }
        }
        let mut col_ptr = Vec::with_capacity(n_dofs + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for column in &mut columns {
            column.sort_unstable();
            column.dedup();
            row_idx.extend_from_slice(column);
            col_ptr.push(row_idx.len());
        }
        let mut slots = Vec::with_capacity(kernels.len());
        for kernel in kernels {
            let n = kernel.n_local_dofs();
            let mut dofs = vec![0; n];
            let mut kernel_slots = Vec::with_capacity(kernel.n_elements() * n * n);
            for e in 0..kernel.n_elements() {
                kernel.local_dofs_into(e, &mut dofs);
                for &row in &dofs {
                    for &col in &dofs {
                        let column = &row_idx[col_ptr[col]..col_ptr[col + 1]];
                        let offset = column
                            .binary_search(&row)
                            .expect("pattern holds every local entry");
                        kernel_slots.push(col_ptr[col] + offset);
                    }
                }
            }
            slots.push(kernel_slots);
        }
        let nnz = row_idx.len();
        let symbolic = SymbolicSparseColMat::new_checked(n_dofs, n_dofs, col_ptr, None, row_idx);
        Self {
            n_dofs,
            matrix: SparseColMat::new(symbolic, vec![0.0; nnz]),
            slots,
            factoriser: Factoriser::Sparse {
                symbolic: None,
                lu: None,
            },
            element_buffers: Vec::new(),
        }
    }

    /// Number of unknowns.
    pub fn n_dofs(&self) -> usize {
        self.n_dofs
    }

    /// Number of stored entries of the pattern.
    pub fn nnz(&self) -> usize {
        self.matrix.val().len()
    }

    /// The last assembled tangent as a dense matrix (for finite-difference checks in tests).
    pub fn to_dense(&self) -> nalgebra::DMatrix<f64> {
        let mut dense = nalgebra::DMatrix::zeros(self.n_dofs, self.n_dofs);
        let symbolic = self.matrix.symbolic();
        let values = self.matrix.val();
        for col in 0..self.n_dofs {
            let start = symbolic.col_ptr()[col];
            let end = symbolic.col_ptr()[col + 1];
            for k in start..end {
                dense[(symbolic.row_idx()[k], col)] += values[k];
            }
        }
        dense
    }

    /// Refills residual and tangent values at `state`. `kernels` must be the list (same order)
    /// the pattern was built from.
    pub fn assemble(
        &mut self,
        kernels: &[&dyn ElementKernel],
        state: &[f64],
        residual: &mut [f64],
    ) -> Result<(), KernelError> {
        assert_eq!(
            kernels.len(),
            self.slots.len(),
            "assemble with the kernels of the pattern"
        );
        assert_eq!(
            state.len(),
            self.n_dofs,
            "state length must match the pattern"
        );
        let values = self.matrix.val_mut();
        values.iter_mut().for_each(|v| *v = 0.0);
        residual.iter_mut().for_each(|r| *r = 0.0);
        for (k, kernel) in kernels.iter().enumerate() {
            let n = kernel.n_local_dofs();
            let mut dofs = vec![0; n];
            let mut local = vec![0.0; n];
            let mut force = vec![0.0; n];
            let mut k_local = vec![0.0; n * n];
            for e in 0..kernel.n_elements() {
                kernel.local_dofs_into(e, &mut dofs);
                gather(state, &dofs, &mut local);
                kernel.force_and_stiffness_into(e, &local, &mut force, &mut k_local)?;
                for (a, &da) in dofs.iter().enumerate() {
                    residual[da] += force[a];
                }
                let slots = &self.slots[k][e * n * n..(e + 1) * n * n];
                for (slot, value) in slots.iter().zip(&k_local) {
                    values[*slot] += value;
                }
            }
        }
        Ok(())
    }

    /// Same values as [`Self::assemble`], bitwise, with the element evaluations on the rayon
    /// thread pool (see the module docs).
    pub fn assemble_parallel(
        &mut self,
        kernels: &[&dyn ElementKernel],
        state: &[f64],
        residual: &mut [f64],
    ) -> Result<(), KernelError> {
        assert_eq!(
            kernels.len(),
            self.slots.len(),
            "assemble with the kernels of the pattern"
        );
        assert_eq!(
            state.len(),
            self.n_dofs,
            "state length must match the pattern"
        );
        self.element_buffers.resize_with(kernels.len(), Vec::new);
        let buffers = &mut self.element_buffers;
        // One entry into the pool per assembly (not one per kernel): the parallel iterators
        // inside the scope run on its worker without another cross-thread hand-off.
        let failure = rayon::scope(|_| {
            for (kernel, buffer) in kernels.iter().zip(buffers.iter_mut()) {
                if let Some(error) = evaluate_elements(*kernel, state, buffer) {
                    return Some(error);
                }
            }
            None
        });
        if let Some(error) = failure {
            return Err(error);
        }
        let values = self.matrix.val_mut();
        values.iter_mut().for_each(|v| *v = 0.0);
        residual.iter_mut().for_each(|r| *r = 0.0);
        for (k, kernel) in kernels.iter().enumerate() {
            let n = kernel.n_local_dofs();
            let stride = n + n * n;
            let mut dofs = vec![0; n];
            for (e, chunk) in self.element_buffers[k].chunks_exact(stride).enumerate() {
                kernel.local_dofs_into(e, &mut dofs);
                let (force, k_local) = chunk.split_at(n);
                for (a, &da) in dofs.iter().enumerate() {
                    residual[da] += force[a];
                }
                let slots = &self.slots[k][e * n * n..(e + 1) * n * n];
                for (slot, value) in slots.iter().zip(k_local) {
                    values[*slot] += value;
                }
            }
        }
        Ok(())
    }

    /// The tangent of the last assembly (pattern fixed at construction), e.g. to factorise it
    /// by other means in benches and tests.
    pub fn matrix(&self) -> SparseColMatRef<'_, usize, f64> {
        self.matrix.as_ref()
    }

    /// Solves `K x = rhs` with the last assembled tangent, `rhs` overwritten by `x`.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        self.factorise()?;
        self.solve_factored_in_place(rhs)
    }

    /// From now on factorise with a [`BorderedBandLu`] on `border` (global indices, strictly
    /// increasing; for a ring [`super::bordered::ring_border`]) instead of the sparse LU.
    /// Discards any earlier factors. Fails when the unknowns outside the border are not banded
    /// ([`LinearSolveError::NotBanded`]).
    pub fn use_bordered_band(&mut self, border: &[usize]) -> Result<(), LinearSolveError> {
        let bordered = BorderedBandLu::try_new(self.matrix.symbolic(), border)?;
        self.factoriser = Factoriser::BorderedBand(bordered);
        Ok(())
    }

    /// LU-factorises the last assembled tangent and keeps the factors for
    /// [`Self::solve_factored_in_place`]: the sparse LU (symbolic factorisation on the first
    /// call, reused afterwards), or the bordered band LU after [`Self::use_bordered_band`]. A
    /// failed bordered factorisation leaves no factors to solve with.
    pub fn factorise(&mut self) -> Result<(), LinearSolveError> {
        let (symbolic, lu) = match &mut self.factoriser {
            Factoriser::BorderedBand(bordered) => return bordered.factorise(self.matrix.as_ref()),
            Factoriser::Sparse { symbolic, lu } => (symbolic, lu),
        };
        fn failed(e: impl std::fmt::Debug) -> LinearSolveError {
            LinearSolveError::Factorisation {
                message: format!("{e:?}"),
            }
        }
        if symbolic.is_none() {
            *symbolic = Some(SymbolicLu::try_new(self.matrix.symbolic()).map_err(failed)?);
        }
        let analysis = symbolic.clone().expect("set above");
        *lu = Some(Lu::try_new_with_symbolic(analysis, self.matrix.as_ref()).map_err(failed)?);
        Ok(())
    }

    /// Solves with the factors of the last [`Self::factorise`] (which may be older than the
    /// last assembly: simplified Newton), `rhs` overwritten by `x`.
    pub fn solve_factored_in_place(&self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        let lu = match &self.factoriser {
            Factoriser::BorderedBand(bordered) => return bordered.solve_in_place(rhs),
            Factoriser::Sparse { lu, .. } => lu.as_ref(),
        };
        let lu = lu.ok_or(LinearSolveError::Factorisation {
            message: "solve before any factorisation".to_string(),
        })?;
        let mut x = faer::MatMut::from_column_major_slice_mut(rhs, self.n_dofs, 1);
        lu.solve_in_place(x.as_mut());
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearSolveError::Singular)
        }
    }
}
