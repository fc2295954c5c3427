//! Lumped inertia of the ring as an element kernel: `M (q − q*) c` with the time integrator's
//! factor `c` (Newmark `1/(β Δt²)`, BDF2 `(a0/h)²`) and predictor `q*`.

use crate::assembly::{ElementKernel, KernelError};

/// Lumped inertia `M (q − q*)/(β Δt²)` on the ring unknowns: element `k` acts on unknown `k`
/// alone. Public so that benches, tests and the coupled model (with its BDF2 factor and
/// predictor) can build the step's Newton system.
pub struct InertiaKernel<'a> {
    /// Lumped mass of every ring unknown (kg, or kg m² for rotations).
    pub masses: &'a [f64],
    /// Newmark predictor `q*` (global ring vector).
    pub predictor: &'a [f64],
    /// `1/(β Δt²)` (1/s²).
    pub factor: f64,
}

impl ElementKernel for InertiaKernel<'_> {
    fn n_elements(&self) -> usize {
        self.masses.len()
    }
    fn n_local_dofs(&self) -> usize {
        1
    }
    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        dofs[0] = element;
    }
    fn energy(&self, _element: usize, _local: &[f64]) -> Result<f64, KernelError> {
        Ok(0.0)
    }
    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        force[0] = self.masses[element] * self.factor * (local[0] - self.predictor[element]);
        Ok(())
    }
    fn stiffness_into(
        &self,
        element: usize,
        _local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        stiffness[0] = self.masses[element] * self.factor;
        Ok(())
    }
}
