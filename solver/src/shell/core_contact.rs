//! Frictionless contact of the shell's inner surface with the rigid central core (the mould
//! holding motor and pulley, DESIGN §4.2c): the ring's core contact (`structure::contact`,
//! docs/physics.md §4.10) carried over to the shell's nodes.
//!
//! The contacting point of node `a` is its inner-surface point `y_a = X_a + u_a − ½ h d_a`
//! (`pressure::inner_point`, directors outward). The core is the set of points within `r_c` of
//! the axial segment `{(x, 0, 0): x_0 ≤ x ≤ x_1}`: a cylinder of radius `r_c` capped by two
//! hemispheres (the capped cylinder whose distance function is C¹, so that Newton sees a
//! continuous gap gradient across the rims; a flat-ended mould would have an edge there). With
//! `t = clamp(y_x, x_0, x_1)`, `δ = y − (t, 0, 0)` and `ρ = |δ|`,
//!
//! ```text
//! g = ρ − r_c,   ∂g/∂y = n = δ/ρ,   ∂²g/∂y² = (P − n nᵀ)/ρ,
//! P = I on the caps (t clamped), diag(0, 1, 1) along the cylinder,
//! ∇_q g = Jᵀ n,   ∇²_q g = Jᵀ (∂²g/∂y²) J + Σ_k n_k ∂²y_k/∂q²,   J = ∂y/∂q
//! ```
//!
//! (the second term only in the node's rotation block). Each pair is a unilateral constraint
//! like a cable: `g ≥ 0`, contact force `λ ≥ 0` (N), `λ g = 0`, the Lagrangian term `−s λ g`
//! of an active pair (`s` the node's share on a symmetry sector: ½ on one mirror plane, so that
//! `λ` is the whole node's force; `1/m` for a node on the axis shared by `m` images), an
//! inactive one `−½ c λ²` (c = 1 m/N) pinning `λ = 0`, so the pattern does not depend on the
//! active set. The set is updated by the cables' rule (`cables::ActiveSetRule`) in the
//! analyses. No regularising compliance: a node against a rigid core is no redundant pair.

use super::mitc4::NODE_DOFS;
use super::model::ShellStructure;
use super::pressure::inner_point;
use super::rotations::NodalTriads;
use crate::assembly::{ElementKernel, KernelError};
use nalgebra::{Matrix3, Vector3};

/// The rigid core: radius `radius` about the axial segment from `x_start` to `x_end` (m) on
/// the x axis, capped by hemispheres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidCore {
    pub radius: f64,
    pub x_start: f64,
    pub x_end: f64,
}

/// Compliance pinning the force of an inactive pair to zero (m/N), as for a slack cable.
const INACTIVE_COMPLIANCE: f64 = 1.0;

impl RigidCore {
    /// Gap `g`, unit normal `n = ∂g/∂y` and `∂²g/∂y²` at the point `y`; `None` on the
    /// segment itself (no normal).
    pub fn gap(&self, y: Vector3<f64>) -> Option<(f64, Vector3<f64>, Matrix3<f64>)> {
        let t = y[0].clamp(self.x_start, self.x_end);
        let clamped = t != y[0];
        let delta = Vector3::new(y[0] - t, y[1], y[2]);
        let rho = delta.norm();
        if rho.is_nan() || rho <= 1e-12 * self.radius {
            return None;
        }
        let n = delta / rho;
        let mut p = Matrix3::identity();
        if !clamped {
            p[(0, 0)] = 0.0;
        }
        Some((rho - self.radius, n, (p - n * n.transpose()) / rho))
    }
}

/// The gap of `node` against `core` at the node's unknowns `q` (5), rotations incremental from
/// `triads` (m); `None` for a point on the core's axis.
pub fn core_gap(
    structure: &ShellStructure,
    triads: &NodalTriads,
    core: &RigidCore,
    node: usize,
    q: &[f64],
) -> Option<f64> {
    core.gap(inner_point(structure, triads, node, q).y)
        .map(|(g, _, _)| g)
}

/// The core contact pairs as an [`ElementKernel`]: element `k` acts on the five unknowns of
/// `nodes[k]` and the force `λ_k` at `multiplier_offset + k`.
pub struct CoreContactKernel<'a> {
    pub structure: &'a ShellStructure,
    pub triads: &'a NodalTriads,
    pub core: RigidCore,
    /// The candidate nodes (every pair tracked whether active or not).
    pub nodes: &'a [usize],
    /// Share `s` of every pair (module docs).
    pub shares: &'a [f64],
    pub active: &'a [bool],
    pub multiplier_offset: usize,
}

impl CoreContactKernel<'_> {
    /// g, ∇_q g (5) and ∇²_q g (5 × 5 row-major) of pair `k` at its node's unknowns.
    fn gap_derivatives(
        &self,
        k: usize,
        q: &[f64],
    ) -> Result<(f64, [f64; NODE_DOFS], [f64; NODE_DOFS * NODE_DOFS]), KernelError> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(KernelError::NonFinite { element: k });
        }
        let point = inner_point(self.structure, self.triads, self.nodes[k], q);
        let (g, n, h) = self
            .core
            .gap(point.y)
            .ok_or(KernelError::NonFinite { element: k })?;
        let j = &point.jacobian;
        let grad_m = j.transpose() * n;
        let hess_m = j.transpose() * h * j;
        let mut grad = [0.0; NODE_DOFS];
        let mut hess = [0.0; NODE_DOFS * NODE_DOFS];
        for a in 0..NODE_DOFS {
            grad[a] = grad_m[a];
            for b in 0..NODE_DOFS {
                hess[NODE_DOFS * a + b] = hess_m[(a, b)];
            }
        }
        for p in 0..2 {
            for r in 0..2 {
                hess[NODE_DOFS * (3 + p) + 3 + r] += n.dot(&point.second[p][r]);
            }
        }
        Ok((g, grad, hess))
    }
}

impl ElementKernel for CoreContactKernel<'_> {
    fn n_elements(&self) -> usize {
        self.nodes.len()
    }

    fn n_local_dofs(&self) -> usize {
        NODE_DOFS + 1
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let first = NODE_DOFS * self.nodes[element];
        for (d, dof) in dofs.iter_mut().take(NODE_DOFS).enumerate() {
            *dof = first + d;
        }
        dofs[NODE_DOFS] = self.multiplier_offset + element;
    }

    fn energy(&self, element: usize, local: &[f64]) -> Result<f64, KernelError> {
        let lambda = local[NODE_DOFS];
        Ok(if self.active[element] {
            let (g, _, _) = self.gap_derivatives(element, &local[..NODE_DOFS])?;
            -self.shares[element] * lambda * g
        } else {
            -0.5 * INACTIVE_COMPLIANCE * lambda * lambda
        })
    }

    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut stiffness = [0.0; (NODE_DOFS + 1) * (NODE_DOFS + 1)];
        self.force_and_stiffness_into(element, local, force, &mut stiffness)
    }

    fn stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut force = [0.0; NODE_DOFS + 1];
        self.force_and_stiffness_into(element, local, &mut force, stiffness)
    }

    fn force_and_stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let m = NODE_DOFS + 1;
        let lambda = local[NODE_DOFS];
        force.iter_mut().for_each(|f| *f = 0.0);
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        if self.active[element] {
            let s = self.shares[element];
            let (g, grad, hess) = self.gap_derivatives(element, &local[..NODE_DOFS])?;
            for a in 0..NODE_DOFS {
                force[a] = -s * lambda * grad[a];
                for b in 0..NODE_DOFS {
                    stiffness[m * a + b] = -s * lambda * hess[NODE_DOFS * a + b];
                }
                stiffness[m * a + NODE_DOFS] = -s * grad[a];
                stiffness[m * NODE_DOFS + a] = -s * grad[a];
            }
            force[NODE_DOFS] = -s * g;
        } else {
            force[NODE_DOFS] = -INACTIVE_COMPLIANCE * lambda;
            stiffness[m * NODE_DOFS + NODE_DOFS] = -INACTIVE_COMPLIANCE;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::testing::{check_kernels, check_kernels_with_scaled_tangent};
    use crate::shell::ShellMaterial;
    use softjet_mesh::capsule::{capsule_mesh, CapsuleParams, Sector};

    /// A quarter of the Table I capsule (coarsest mesh) at a random large-ish state, against a
    /// core that some inner points face along its cylinder and others beyond its ends (the
    /// hemispherical caps): both branches of the gap, active and inactive pairs, shares 1
    /// and ½.
    #[test]
    fn tangent_and_force_match_finite_differences_on_both_branches_and_a_scaled_block_fails() {
        let mesh = capsule_mesh(&CapsuleParams::from_outer(
            0.210,
            0.040,
            0.005,
            0.030,
            1,
            Sector::Quarter,
        ))
        .unwrap();
        let material = ShellMaterial {
            young_modulus: 48e3,
            poisson_ratio: 0.5,
            shear_correction: 5.0 / 6.0,
        };
        let s = ShellStructure::try_new(
            &mesh.nodes,
            &mesh.normals,
            &mesh.quads,
            0.005,
            material,
            [1.0, 0.0, 0.0],
        )
        .unwrap();
        let mut triads = NodalTriads::reference(&s);
        let n = NODE_DOFS * s.n_nodes();
        let mut seed = 5u64;
        let mut random = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        // A rotated current triad (one update) so that the rotations are incremental from a
        // triad that is not the reference one.
        let mut warm: Vec<f64> = (0..n)
            .map(|i| {
                if i % NODE_DOFS < 3 {
                    0.0
                } else {
                    0.4 * random()
                }
            })
            .collect();
        triads.update(&mut warm);
        let core = RigidCore {
            radius: 0.006,
            x_start: -0.04,
            x_end: 0.04,
        };
        let nodes: Vec<usize> = (0..s.n_nodes()).step_by(5).collect();
        let beyond = nodes
            .iter()
            .filter(|&&a| mesh.nodes[a][0].abs() > 0.045)
            .count();
        assert!(beyond >= 3 && nodes.len() - beyond >= 3, "{beyond}");
        let shares: Vec<f64> = nodes
            .iter()
            .enumerate()
            .map(|(k, _)| if k % 4 == 1 { 0.5 } else { 1.0 })
            .collect();
        let active: Vec<bool> = (0..nodes.len()).map(|k| k % 3 != 2).collect();
        let kernel = CoreContactKernel {
            structure: &s,
            triads: &triads,
            core,
            nodes: &nodes,
            shares: &shares,
            active: &active,
            multiplier_offset: n,
        };
        let mut state: Vec<f64> = (0..n)
            .map(|i| {
                if i % NODE_DOFS < 3 {
                    0.01 * random()
                } else {
                    0.6 * random()
                }
            })
            .collect();
        state.extend((0..nodes.len()).map(|k| 0.2 + 0.05 * k as f64));
        // Steps of 1e-6 m (1.6e-4 of the wall's 5 mm) and 1e-5 rad: with 1e-7 m the energy
        // differences lose digits (force error 1.1e-7), the gap's second derivatives are smooth
        // enough that the truncation error stays far below (tangent error 3e-10).
        let steps: Vec<f64> = (0..state.len())
            .map(|i| {
                if i < n && i % NODE_DOFS < 3 {
                    1e-6
                } else {
                    1e-5
                }
            })
            .collect();
        let classes: Vec<usize> = (0..state.len())
            .map(|i| {
                if i >= n {
                    2
                } else {
                    usize::from(i % NODE_DOFS >= 3)
                }
            })
            .collect();
        let check = check_kernels(&[&kernel], &state, &steps, &classes, true);
        println!("core contact kernel: {check:?}");
        assert!(check.force_error < 1e-7, "{check:?}");
        assert!(check.tangent_error < 1e-6, "{check:?}");
        for (rows, cols) in [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 0), (2, 2)] {
            let scaled = check_kernels_with_scaled_tangent(
                &[&kernel],
                &state,
                &steps,
                &classes,
                true,
                |i, j| {
                    if classes[i] == rows && classes[j] == cols {
                        1.001
                    } else {
                        1.0
                    }
                },
            );
            assert!(
                scaled.tangent_error > 1e-6,
                "block ({rows}, {cols}) scaled by 1.001 passed: {scaled:?}"
            );
        }
    }

    #[test]
    fn the_gap_is_the_distance_to_the_capped_cylinder() {
        let core = RigidCore {
            radius: 0.006,
            x_start: -0.05,
            x_end: 0.02,
        };
        let (g, n, _) = core.gap(Vector3::new(0.0, 0.03, 0.04)).unwrap();
        assert!((g - 0.044).abs() < 1e-15 && n[0] == 0.0);
        let (g, n, _) = core.gap(Vector3::new(0.05, 0.04, 0.0)).unwrap();
        assert!((g - 0.044).abs() < 1e-15 && (n[0] - 0.6).abs() < 1e-15);
        assert!(core.gap(Vector3::new(0.01, 0.0, 0.0)).is_none());
    }
}
