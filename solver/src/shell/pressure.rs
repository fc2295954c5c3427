//! The chamber pressure as a follower load on the shell: the work-conjugate of the volume
//! enclosed by the deformed *inner* surface, as an [`ElementKernel`] on the shell's unknowns.
//!
//! The inner surface point of node a is `y_a = X_a + u_a − ½ h d_a(α_a, β_a)` (directors
//! outward, `d` of `nonlinear.rs`); on every element the bilinear surface through the four
//! `y_a` bounds the volume of `volume.rs`. With a pressure `p` inside (Pa) the load potential is
//! `Π = −p V(y(q))`, so
//!
//! ```text
//! f = −p Jᵀ ∂V/∂y,     K = −p (Jᵀ ∂²V/∂y² J + Σ_a Σ_k (∂V/∂y_ak) ∂²y_ak/∂q²),
//! J = ∂y/∂q: I on u_a, −½ h ∂d_a/∂(α_a, β_a) on the rotations
//! ```
//!
//! (`∂²y` only in the rotation block of each node). The sum over a closed surface is the
//! enclosed volume (openings must be capped by the caller; not done yet).

use super::director::director;
use super::mitc4::{ELEMENT_DOFS, NODE_DOFS};
use super::model::ShellStructure;
use super::rotations::NodalTriads;
use super::volume::{element_volume, element_volume_gradient, element_volume_hessian};
use crate::assembly::{ElementKernel, KernelError};
use nalgebra::{SMatrix, Vector3};

/// The inner-surface point of one node, `y = X + u − ½ h d(α, β)`, its Jacobian in the node's
/// unknowns `[u_x, u_y, u_z, α, β]` and its second derivatives `∂²y/∂(α, β)²`.
pub(crate) struct InnerPoint {
    pub y: Vector3<f64>,
    pub jacobian: SMatrix<f64, 3, NODE_DOFS>,
    pub second: [[Vector3<f64>; 2]; 2],
}

/// [`InnerPoint`] of `node` at its unknowns `q` (5), rotations incremental from `triads`.
pub(crate) fn inner_point(
    structure: &ShellStructure,
    triads: &NodalTriads,
    node: usize,
    q: &[f64],
) -> InnerPoint {
    let half = 0.5 * structure.thickness();
    let [v1, v2, vn] = triads.triad(node);
    let d = director(v1, v2, vn, q[3], q[4]);
    let x = Vector3::from(structure.node(node));
    let mut jacobian = SMatrix::<f64, 3, NODE_DOFS>::zeros();
    for k in 0..3 {
        jacobian[(k, k)] = 1.0;
        jacobian[(k, 3)] = -half * d.dd[0][k];
        jacobian[(k, 4)] = -half * d.dd[1][k];
    }
    InnerPoint {
        y: x + Vector3::new(q[0], q[1], q[2]) - half * d.d,
        jacobian,
        second: d.ddd.map(|row| row.map(|v| -half * v)),
    }
}

/// Uniform pressure `pressure` (Pa) on the inner surface of `structure`.
pub struct PressureKernel<'a> {
    pub structure: &'a ShellStructure,
    /// The nodes' current triads (rotation unknowns incremental from them).
    pub triads: &'a NodalTriads,
    pub pressure: f64,
}

type Jacobian = SMatrix<f64, 12, ELEMENT_DOFS>;

impl PressureKernel<'_> {
    /// Inner-surface points, `J = ∂y/∂q`, and per node the second derivatives
    /// `∂²y_a/∂(α, β)²` (2 × 2 of vectors).
    #[allow(clippy::type_complexity)]
    fn inner(
        &self,
        element: usize,
        q: &[f64],
    ) -> Result<([Vector3<f64>; 4], Jacobian, [[[Vector3<f64>; 2]; 2]; 4]), KernelError> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(KernelError::NonFinite { element });
        }
        let mut y = [Vector3::zeros(); 4];
        let mut jac = Jacobian::zeros();
        let mut second = [[[Vector3::zeros(); 2]; 2]; 4];
        for (a, &node) in self.structure.element_nodes(element).iter().enumerate() {
            let c = NODE_DOFS * a;
            let point = inner_point(self.structure, self.triads, node, &q[c..c + NODE_DOFS]);
            y[a] = point.y;
            for k in 0..3 {
                for l in 0..NODE_DOFS {
                    jac[(3 * a + k, c + l)] = point.jacobian[(k, l)];
                }
            }
            second[a] = point.second;
        }
        Ok((y, jac, second))
    }
}

impl ElementKernel for PressureKernel<'_> {
    fn n_elements(&self) -> usize {
        self.structure.n_elements()
    }

    fn n_local_dofs(&self) -> usize {
        ELEMENT_DOFS
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let quad = self.structure.element_nodes(element);
        for (l, dof) in dofs.iter_mut().enumerate() {
            *dof = NODE_DOFS * quad[l / NODE_DOFS] + l % NODE_DOFS;
        }
    }

    fn energy(&self, element: usize, q: &[f64]) -> Result<f64, KernelError> {
        let (y, _, _) = self.inner(element, q)?;
        Ok(-self.pressure * element_volume(&y))
    }

    fn internal_force_into(
        &self,
        element: usize,
        q: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let (y, jac, _) = self.inner(element, q)?;
        let f = jac.transpose() * element_volume_gradient(&y) * (-self.pressure);
        force.copy_from_slice(f.as_slice());
        Ok(())
    }

    fn stiffness_into(
        &self,
        element: usize,
        q: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let (y, jac, second) = self.inner(element, q)?;
        let grad = element_volume_gradient(&y);
        let mut k = jac.transpose() * element_volume_hessian(&y) * jac;
        for a in 0..4 {
            let c = NODE_DOFS * a + 3;
            let g = Vector3::new(grad[3 * a], grad[3 * a + 1], grad[3 * a + 2]);
            for p in 0..2 {
                for r in 0..2 {
                    k[(c + p, c + r)] += g.dot(&second[a][p][r]);
                }
            }
        }
        k *= -self.pressure;
        for a in 0..ELEMENT_DOFS {
            for b in 0..ELEMENT_DOFS {
                stiffness[a * ELEMENT_DOFS + b] = k[(a, b)];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::testing::check_kernels;
    use crate::assembly::total_energy;
    use crate::shell::ShellMaterial;
    use softjet_mesh::capsule::{capsule_mesh, CapsuleParams, Sector};

    fn closed_sphere(refinement: usize) -> ShellStructure {
        let mesh = capsule_mesh(&CapsuleParams {
            mid_radius: 1.0,
            cylinder_length: 0.0,
            nozzle_radius: 0.0,
            cable_section_x: 0.0,
            n_cables: 4,
            refinement,
            sector: Sector::Full,
        })
        .unwrap();
        let material = ShellMaterial {
            young_modulus: 1.0e6,
            poisson_ratio: 0.3,
            shear_correction: 5.0 / 6.0,
        };
        ShellStructure::try_new(
            &mesh.nodes,
            &mesh.normals,
            &mesh.quads,
            0.1,
            material,
            [1.0, 0.0, 0.0],
        )
        .unwrap()
    }

    #[test]
    fn follower_pressure_tangent_matches_finite_differences() {
        // The coarsest sphere: the energy differences of the force check lose digits to the
        // sum over all elements (2.5e-8 here, 1.0e-7 at n = 2), the tangent check does not.
        let s = closed_sphere(1);
        let triads = NodalTriads::reference(&s);
        let kernel = PressureKernel {
            structure: &s,
            triads: &triads,
            pressure: 1.0e3,
        };
        let n = NODE_DOFS * s.n_nodes();
        let mut seed = 11u64;
        let state: Vec<f64> = (0..n)
            .map(|i| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
                if i % NODE_DOFS < 3 {
                    0.05 * r
                } else {
                    1.2 * r
                }
            })
            .collect();
        let classes: Vec<usize> = (0..n).map(|i| usize::from(i % NODE_DOFS >= 3)).collect();
        let check = check_kernels(&[&kernel], &state, &vec![1e-6; n], &classes, true);
        println!("pressure kernel: {check:?}");
        assert!(
            check.force_error < 1e-7 && check.tangent_error < 1e-7,
            "{check:?}"
        );
    }

    #[test]
    fn at_rest_the_load_potential_is_the_inner_volume() {
        // The closed sphere of radius 1 with h = 0.1: inner radius 0.95.
        let s = closed_sphere(2);
        let triads = NodalTriads::reference(&s);
        let kernel = PressureKernel {
            structure: &s,
            triads: &triads,
            pressure: 2.0,
        };
        let state = vec![0.0; NODE_DOFS * s.n_nodes()];
        let volume = -total_energy(&[&kernel], &state).unwrap() / 2.0;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.95_f64.powi(3);
        // Faceting: the mid-surface volume of this mesh is 0.9556 of the sphere's (validation §7.3).
        println!("n = 2 sphere: inner volume / exact = {}", volume / exact);
        assert!(
            volume < exact && volume > 0.95 * exact,
            "{volume} vs {exact}"
        );
        // A rigid translation leaves the volume of a closed surface unchanged.
        let shifted: Vec<f64> = (0..state.len())
            .map(|i| if i % NODE_DOFS == 1 { 0.3 } else { 0.0 })
            .collect();
        let moved = -total_energy(&[&kernel], &shifted).unwrap() / 2.0;
        assert!((moved - volume).abs() < 1e-12 * volume);
    }
}
