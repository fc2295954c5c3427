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
//! [`crate::linalg::BorderedBandLu`] instead (a banded interior plus a dense border eliminated
//! last, linear in the ring size).
//!
//! Two assembly paths fill the same values: [`SparseAssembler::assemble`] (serial) and
//! [`SparseAssembler::assemble_parallel`] (rayon). The parallel path evaluates every element of
//! a kernel concurrently into its own slot of a per-kernel scratch buffer, then scatters the
//! buffers serially in the serial path's order (kernel by kernel, element by element), so both
//! paths perform the same floating-point additions in the same order and agree bitwise; a
//! failing kernel reports the same (first) element in both. The analyses use the serial path;
//! whether the parallel one pays is measured in `benches/assembly.rs` (docs/performance.md).
//!
//! Layer: imports only `crate::linalg` (docs/architecture.md). [`DofMap`] names the contiguous
//! unknown ranges through which the subsystems of a model meet.

mod dofmap;
mod sparse;
#[cfg(test)]
pub(crate) mod testing;

pub use dofmap::DofMap;
pub use sparse::SparseAssembler;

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
    // One set of element buffers for all kernels (a Newton residual pass is many short
    // kernels), zeroed for each kernel as fresh ones were.
    let largest = kernels.iter().map(|k| k.n_local_dofs()).max().unwrap_or(0);
    let (mut dofs_buffer, mut local_buffer) = (vec![0; largest], vec![0.0; largest]);
    let mut force_buffer = vec![0.0; largest];
    for kernel in kernels {
        let n = kernel.n_local_dofs();
        let dofs = &mut dofs_buffer[..n];
        let local = &mut local_buffer[..n];
        let force = &mut force_buffer[..n];
        dofs.iter_mut().for_each(|d| *d = 0);
        local.iter_mut().for_each(|v| *v = 0.0);
        force.iter_mut().for_each(|v| *v = 0.0);
        for e in 0..kernel.n_elements() {
            kernel.local_dofs_into(e, dofs);
            gather(state, dofs, local);
            kernel.internal_force_into(e, local, force)?;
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
