//! Gauge constraints (rigid-body motions) and dead nodal forces.
//!
//! A free ring loaded by self-equilibrated forces (opposed point loads, a pressure, cables
//! pulling towards one fairlead) has rigid-body motions that leave its potential unchanged, so
//! the static tangent is singular. The gauge fixes them with Lagrange multipliers `λ_k` on the
//! linear constraints `c_x = Σ_i u_{x,i}/n = 0`, `c_y = Σ_i u_{y,i}/n = 0` (mean translation)
//! and `c_r = Σ_i (X_i − O) × u_i / (n R) = 0` (mean rotation about the point `O`), with
//! `u_i = x_i − X_i`. Because the loads are self-equilibrated, the multipliers (the reactions)
//! vanish at equilibrium: they carry no load, and the analyses report them as a check.
//! Components not used (e.g. translations when taut cables already fix them) are pinned to
//! `λ_k = 0` by a `−½ λ_k²` term, keeping the pattern fixed.

use super::ring::RingModel;
use crate::assembly::{ElementKernel, KernelError};

/// Gauge constraint kernel: element `i < n` acts on `(x_i, y_i, λ_x, λ_y, λ_r)`, element `n`
/// on `(λ_x, λ_y, λ_r)` alone. Multipliers at `multiplier_offset..+3`.
pub struct GaugeKernel<'a> {
    pub ring: &'a RingModel,
    /// Which of (translation x, translation y, rotation) are constrained.
    pub active: [bool; 3],
    /// Centre of the rotation constraint (m).
    pub centre: [f64; 2],
    pub multiplier_offset: usize,
}

impl GaugeKernel<'_> {
    /// `∂c_k/∂(x_i, y_i)` for node `i` (constant).
    fn gradients(&self, node: usize) -> [[f64; 2]; 3] {
        let n = self.ring.n_nodes() as f64;
        let r = self.ring.mesh.mid_radius;
        let x = self.ring.mesh.nodes[node];
        let (rx, ry) = (x[0] - self.centre[0], x[1] - self.centre[1]);
        [
            [1.0 / n, 0.0],
            [0.0, 1.0 / n],
            [-ry / (n * r), rx / (n * r)],
        ]
    }
}

impl ElementKernel for GaugeKernel<'_> {
    fn n_elements(&self) -> usize {
        self.ring.n_nodes() + 1
    }

    fn n_local_dofs(&self) -> usize {
        5
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let m = self.multiplier_offset;
        if element < self.ring.n_nodes() {
            dofs.copy_from_slice(&[3 * element, 3 * element + 1, m, m + 1, m + 2]);
        } else {
            // The multiplier-only element repeats λ_x in the two unused slots with zero values.
            dofs.copy_from_slice(&[m, m, m, m + 1, m + 2]);
        }
    }

    fn energy(&self, element: usize, local: &[f64]) -> Result<f64, KernelError> {
        if element < self.ring.n_nodes() {
            let reference = self.ring.mesh.nodes[element];
            let u = [local[0] - reference[0], local[1] - reference[1]];
            let g = self.gradients(element);
            Ok((0..3)
                .filter(|&k| self.active[k])
                .map(|k| local[2 + k] * (g[k][0] * u[0] + g[k][1] * u[1]))
                .sum())
        } else {
            Ok((0..3)
                .filter(|&k| !self.active[k])
                .map(|k| -0.5 * local[2 + k] * local[2 + k])
                .sum())
        }
    }

    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        force.iter_mut().for_each(|f| *f = 0.0);
        if element < self.ring.n_nodes() {
            let reference = self.ring.mesh.nodes[element];
            let u = [local[0] - reference[0], local[1] - reference[1]];
            let g = self.gradients(element);
            for k in (0..3).filter(|&k| self.active[k]) {
                force[0] += local[2 + k] * g[k][0];
                force[1] += local[2 + k] * g[k][1];
                force[2 + k] = g[k][0] * u[0] + g[k][1] * u[1];
            }
        } else {
            for k in (0..3).filter(|&k| !self.active[k]) {
                force[2 + k] = -local[2 + k];
            }
        }
        Ok(())
    }

    fn stiffness_into(
        &self,
        element: usize,
        _local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        if element < self.ring.n_nodes() {
            let g = self.gradients(element);
            for k in (0..3).filter(|&k| self.active[k]) {
                for a in 0..2 {
                    stiffness[a * 5 + 2 + k] = g[k][a];
                    stiffness[(2 + k) * 5 + a] = g[k][a];
                }
            }
        } else {
            for k in (0..3).filter(|&k| !self.active[k]) {
                stiffness[(2 + k) * 5 + 2 + k] = -1.0;
            }
        }
        Ok(())
    }
}

/// A dead (fixed-direction) force on a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodalForce {
    pub node: usize,
    /// Force (N) on the slice.
    pub force: [f64; 2],
}

/// Dead nodal forces scaled by `factor`: potential `−factor F·x`.
pub struct NodalForceKernel<'a> {
    pub forces: &'a [NodalForce],
    pub factor: f64,
}

impl ElementKernel for NodalForceKernel<'_> {
    fn n_elements(&self) -> usize {
        self.forces.len()
    }

    fn n_local_dofs(&self) -> usize {
        2
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let node = self.forces[element].node;
        dofs.copy_from_slice(&[3 * node, 3 * node + 1]);
    }

    fn energy(&self, element: usize, local: &[f64]) -> Result<f64, KernelError> {
        let f = self.forces[element].force;
        Ok(-self.factor * (f[0] * local[0] + f[1] * local[1]))
    }

    fn internal_force_into(
        &self,
        element: usize,
        _local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let f = self.forces[element].force;
        force.copy_from_slice(&[-self.factor * f[0], -self.factor * f[1]]);
        Ok(())
    }

    fn stiffness_into(
        &self,
        _element: usize,
        _local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        Ok(())
    }
}
