//! The sparse assembler: pattern once, values every Newton iteration (module docs of
//! [`crate::assembly`]).

use super::{gather, ElementKernel, KernelError};
use crate::linalg::{BorderedBandLu, LinearSolveError, LinearSolver};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use rayon::prelude::*;

/// Sparse assembler with a fixed pattern and a reused symbolic LU (see the module docs).
pub struct SparseAssembler {
    n_dofs: usize,
    /// The tangent: pattern fixed at construction, values refilled by `assemble`.
    matrix: SparseColMat<usize, f64>,
    /// For kernel `k`, element `e`, local entry `(a, b)`: slot in `values`.
    slots: Vec<Vec<usize>>,
    /// How the tangent is factorised, with the factors of the last factorisation.
    solver: LinearSolver,
    /// Scratch of the parallel path: for kernel `k`, element `e`, its force (`n`) followed by
    /// its row-major tangent (`n²`).
    element_buffers: Vec<Vec<f64>>,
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

impl Default for SparseAssembler {
    /// The assembler of no unknowns (a placeholder while the real one is lent out).
    fn default() -> Self {
        Self::new(0, &[])
    }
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
            solver: LinearSolver::default(),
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
        // One set of element buffers for all kernels, zeroed for each kernel as fresh ones were.
        let largest = kernels.iter().map(|k| k.n_local_dofs()).max().unwrap_or(0);
        let (mut dofs_buffer, mut local_buffer) = (vec![0; largest], vec![0.0; largest]);
        let mut force_buffer = vec![0.0; largest];
        let mut k_buffer = vec![0.0; largest * largest];
        for (k, kernel) in kernels.iter().enumerate() {
            let n = kernel.n_local_dofs();
            let dofs = &mut dofs_buffer[..n];
            let local = &mut local_buffer[..n];
            let force = &mut force_buffer[..n];
            let k_local = &mut k_buffer[..n * n];
            dofs.iter_mut().for_each(|d| *d = 0);
            local.iter_mut().for_each(|v| *v = 0.0);
            force.iter_mut().for_each(|v| *v = 0.0);
            k_local.iter_mut().for_each(|v| *v = 0.0);
            for e in 0..kernel.n_elements() {
                kernel.local_dofs_into(e, dofs);
                gather(state, dofs, local);
                kernel.force_and_stiffness_into(e, local, force, k_local)?;
                for (a, &da) in dofs.iter().enumerate() {
                    residual[da] += force[a];
                }
                let slots = &self.slots[k][e * n * n..(e + 1) * n * n];
                for (slot, value) in slots.iter().zip(k_local.iter()) {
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

    /// The values of the last assembled tangent (in the pattern's order), e.g. for a
    /// checkpoint of the matrix that the held factors came from.
    pub fn values(&self) -> &[f64] {
        self.matrix.val()
    }

    /// Replaces the tangent's values (as [`Self::values`] gave them), e.g. to refactorise a
    /// checkpointed matrix; the factors are not touched.
    pub fn set_values(&mut self, values: &[f64]) {
        let v = self.matrix.val_mut();
        assert_eq!(v.len(), values.len(), "values for the whole pattern");
        v.copy_from_slice(values);
    }

    /// Solves `K x = rhs` with the last assembled tangent, `rhs` overwritten by `x`.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        self.factorise()?;
        self.solve_factored_in_place(rhs)
    }

    /// From now on factorise with a [`BorderedBandLu`] on `border` (global indices, strictly
    /// increasing; for a ring [`crate::linalg::ring_border`]) instead of the sparse LU.
    /// Discards any earlier factors. Fails when the unknowns outside the border are not banded
    /// ([`LinearSolveError::NotBanded`]).
    pub fn use_bordered_band(&mut self, border: &[usize]) -> Result<(), LinearSolveError> {
        let bordered = BorderedBandLu::try_new(self.matrix.symbolic(), border)?;
        self.solver = LinearSolver::BorderedBand(bordered);
        Ok(())
    }

    /// LU-factorises the last assembled tangent and keeps the factors for
    /// [`Self::solve_factored_in_place`]: the sparse LU (symbolic factorisation on the first
    /// call, reused afterwards), or the bordered band LU after [`Self::use_bordered_band`]. A
    /// failed bordered factorisation leaves no factors to solve with.
    pub fn factorise(&mut self) -> Result<(), LinearSolveError> {
        self.solver.factorise(self.matrix.as_ref())
    }

    /// Solves with the factors of the last [`Self::factorise`] (which may be older than the
    /// last assembly: simplified Newton), `rhs` overwritten by `x`.
    pub fn solve_factored_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        self.solver.solve_in_place(rhs)
    }
}
