//! Added mass of the water outside and inside the ring for its shape changes (docs/physics.md
//! §4.9).
//!
//! Potential flow around and inside a circle (Lamb, Hydrodynamics §68-§72; the 2D slice of a
//! long cylinder). A radial wall displacement `u_r = a_n cos nθ` (n ≥ 1) drives the outer water
//! (wetted radius `R_o`) with `φ = −(R_o/n)(R_o/r)^n ȧ_n cos nθ` and the inner water (`R_i`)
//! with `φ = (R_i/n)(r/R_i)^n ȧ_n cos nθ`; the linearised pressure on each side is
//! `ρ R/n ä_n cos nθ` against the acceleration, and the water's kinetic energy per slice of
//! width `w` is
//!
//! ```text
//! T = ½ Σ_{n=1..N} C_n (ȧ_n² + ḃ_n²),   C_n = ρ π w (R_o² + R_i²) / n      (kg)
//! ```
//!
//! (the sine modes `u_r = b_n sin nθ` alike). n = 0 (the volume change) is excluded: the
//! chamber and nozzle carry that motion (the nozzle inertance is the kinetic energy of the
//! water the volume change moves), so counting it here would count it twice. n = 1 (the slice
//! translating relative to the fairlead) is kept: in the 2D slice the outer water is the
//! translating cylinder's added mass `ρ π R_o²` and the enclosed water moves with the wall
//! (`ρ π R_i²`); the symmetric robot does not excite it.
//!
//! Discretisation on the reference configuration (a constant, low-rank mass matrix): the
//! radial displacement of node i is `u_i = e_r(θ_i)·(x_i − X_i)` (mid-surface node; to first
//! order every surface of the wall moves radially with it), and its Fourier amplitudes are the
//! quadrature `a_n = (1/π) Σ_i w_i u_i cos nθ_i`, `b_n = (1/π) Σ_i w_i u_i sin nθ_i` with the
//! nodal angular weight `w_i` (half of each adjacent element's angle). On a uniform mesh of
//! `N_e` elements this is the discrete Fourier transform, exact for every mode `n < N_e/2`
//! (hence `N < N_e / 2`). With the amplitude vector `η = Φᵀ (q − q₀)` (Φ: 2 entries per node
//! and amplitude) the added mass is `M_a = Φ C Φᵀ` and the kinetic energy `½ q̇ᵀ M_a q̇`.
//!
//! In the coupled Newton system `M_a` is never formed (a dense wall × wall block would destroy
//! the band of the bordered LU): the 2N amplitudes are extra unknowns in the border, with
//!
//! ```text
//! wall rows:      + Φ C η̈,             η̈ = c² (η − η*)                            (N)
//! amplitude rows: Φᵀ (q − q₀) − η = 0                                                (m)
//! ```
//!
//! `c² (η − η*)` the BDF2 acceleration of the wall (`η* = Φᵀ (q* − q₀)` from the wall's own
//! predictor `q*`), exact because η is linear in q. The Jacobian block is
//! `[[K, Φ C c²], [Φᵀ, −I]]`, whose Schur complement on the wall is `K + c² M_a`. The amplitude
//! rows stay in metres with entries of order 1, like the cable rows: weighted by `C c²` (which
//! would make the block symmetric) they were 10⁴-10⁵ times larger than the other border rows,
//! and the partial pivoting of the dense Schur complement then lost the cable tensions' last
//! digits (Newton stalled between 1e-8 and 1e-9 on an off-centre fairlead).

use crate::assembly::{ElementKernel, KernelError};

use super::ring::RingModel;

/// Modal added mass of the water on the ring (module docs): the Fourier projection of the
/// nodes' radial displacement and the modal masses.
#[derive(Debug, Clone, PartialEq)]
pub struct AddedMass {
    /// Reference node positions `X_i` (m).
    reference: Vec<[f64; 2]>,
    /// `Φ` by amplitudes: for amplitude k the coefficients of `(x_i, y_i)`, at `[k][2i..2i+2]`
    /// (1/π w_i e_r(θ_i) cos nθ_i or sin nθ_i).
    projection: Vec<Vec<f64>>,
    /// `C_k` of every amplitude (kg): `a_1, b_1, a_2, b_2, ...`.
    coefficients: Vec<f64>,
}

/// Why the added mass cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AddedMassError {
    #[error(
        "added mass: {modes} modes need more than {needed} ring elements (the projection is \
         exact only for n < elements / 2); the ring has {elements}"
    )]
    TooManyModes {
        modes: usize,
        needed: usize,
        elements: usize,
    },
    #[error("added mass: water density {0} kg/m³ must be > 0 and radii R_i < R_o positive")]
    Invalid(f64),
}

impl AddedMass {
    /// Modes n = 1..=`modes` of the water of density `density` (kg/m³) on `ring`, wetted
    /// radii `R_o = R_m + h/2` outside and `R_i = R_m − h/2` inside.
    pub fn try_new(ring: &RingModel, density: f64, modes: usize) -> Result<Self, AddedMassError> {
        let n_nodes = ring.n_nodes();
        if 2 * modes >= ring.n_elements() {
            return Err(AddedMassError::TooManyModes {
                modes,
                needed: 2 * modes,
                elements: ring.n_elements(),
            });
        }
        let r_m = ring.mesh.mid_radius;
        let h = ring.section.thickness;
        let (r_o, r_i) = (r_m + 0.5 * h, r_m - 0.5 * h);
        if !(density > 0.0 && r_i > 0.0) {
            return Err(AddedMassError::Invalid(density));
        }
        let angles = &ring.mesh.node_angles_rad;
        let mut weights = vec![0.0; n_nodes];
        for &[i, j] in &ring.mesh.elements {
            let gap = (angles[j] - angles[i]).rem_euclid(std::f64::consts::TAU);
            weights[i] += 0.5 * gap;
            weights[j] += 0.5 * gap;
        }
        let w = ring.section.width;
        let mut projection = Vec::with_capacity(2 * modes);
        let mut coefficients = Vec::with_capacity(2 * modes);
        for n in 1..=modes {
            let c_n = density * std::f64::consts::PI * w * (r_o * r_o + r_i * r_i) / n as f64;
            for harmonic in [f64::cos, f64::sin] {
                let mut row = vec![0.0; 2 * n_nodes];
                for i in 0..n_nodes {
                    let s = weights[i] / std::f64::consts::PI * harmonic(n as f64 * angles[i]);
                    row[2 * i] = s * angles[i].cos();
                    row[2 * i + 1] = s * angles[i].sin();
                }
                projection.push(row);
                coefficients.push(c_n);
            }
        }
        Ok(Self {
            reference: ring.mesh.nodes.clone(),
            projection,
            coefficients,
        })
    }

    /// Number of amplitudes (2 per mode).
    pub fn n_amplitudes(&self) -> usize {
        self.coefficients.len()
    }

    /// Modal masses `C_k` (kg), in amplitude order `a_1, b_1, a_2, ...`.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Coefficient of amplitude `k` on ring unknown `dof` (0 for rotations).
    pub fn projection(&self, k: usize, dof: usize) -> f64 {
        match dof % 3 {
            2 => 0.0,
            c => self.projection[k][2 * (dof / 3) + c],
        }
    }

    /// `Φᵀ v` of a ring vector `v` (3 unknowns per node) into `out` (one per amplitude):
    /// with `v = q − q₀` the amplitudes, with `v = q̇` their rates.
    pub fn project_into(&self, v: &[f64], out: &mut [f64]) {
        for (o, row) in out.iter_mut().zip(&self.projection) {
            *o = row
                .chunks_exact(2)
                .zip(v.chunks_exact(3))
                .map(|(p, v)| p[0] * v[0] + p[1] * v[1])
                .sum();
        }
    }

    /// Amplitudes `η = Φᵀ (q − q₀)` (m) of the ring state `q`.
    pub fn amplitudes(&self, q: &[f64]) -> Vec<f64> {
        let displacement: Vec<f64> = q
            .chunks_exact(3)
            .zip(&self.reference)
            .flat_map(|(q, x0)| [q[0] - x0[0], q[1] - x0[1], 0.0])
            .collect();
        let mut eta = vec![0.0; self.n_amplitudes()];
        self.project_into(&displacement, &mut eta);
        eta
    }

    /// Kinetic energy of the water `½ q̇ᵀ M_a q̇ = ½ Σ C_k (Φᵀ q̇)_k²` (J) of ring velocity `v`.
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        let mut rates = vec![0.0; self.n_amplitudes()];
        self.project_into(v, &mut rates);
        0.5 * rates
            .iter()
            .zip(&self.coefficients)
            .map(|(r, c)| c * r * r)
            .sum::<f64>()
    }

    /// Mobility `G_ab = e_aᵀ (M + M_a)⁻¹ e_b` of unit loads `e_a` at ring nodes
    /// (`(node, direction)`), with the lumped masses `masses` (one per ring unknown): the
    /// velocity response of the wall and its water to impulses there. By Woodbury,
    /// `(M + Φ C Φᵀ)⁻¹ = M⁻¹ − M⁻¹ Φ (C⁻¹ + Φᵀ M⁻¹ Φ)⁻¹ Φᵀ M⁻¹`, a solve of the amplitudes'
    /// size only.
    pub fn mobility(&self, masses: &[f64], loads: &[(usize, [f64; 2])]) -> nalgebra::DMatrix<f64> {
        let k_count = self.n_amplitudes();
        let s = nalgebra::DMatrix::from_fn(k_count, k_count, |k, l| {
            let coupling: f64 = self.projection[k]
                .iter()
                .zip(&self.projection[l])
                .enumerate()
                .map(|(j, (a, b))| a * b / masses[3 * (j / 2) + j % 2])
                .sum();
            coupling
                + if k == l {
                    1.0 / self.coefficients[k]
                } else {
                    0.0
                }
        });
        // Φᵀ M⁻¹ e_a, one column per load.
        let b = nalgebra::DMatrix::from_fn(k_count, loads.len(), |k, a| {
            let (node, e) = loads[a];
            let p = &self.projection[k][2 * node..2 * node + 2];
            (p[0] * e[0] + p[1] * e[1]) / masses[3 * node]
        });
        let s_inv_b = s
            .cholesky()
            .expect("C⁻¹ + Φᵀ M⁻¹ Φ is symmetric positive definite")
            .solve(&b);
        let correction = b.transpose() * s_inv_b;
        nalgebra::DMatrix::from_fn(loads.len(), loads.len(), |a, c| {
            let ((na, ea), (nc, ec)) = (loads[a], loads[c]);
            let direct = if na == nc {
                (ea[0] * ec[0] + ea[1] * ec[1]) / masses[3 * na]
            } else {
                0.0
            };
            direct - correction[(a, c)]
        })
    }

    /// The dense added-mass matrix `M_a = Φ C Φᵀ` on the ring unknowns (modal analysis only:
    /// the coupled model keeps the amplitudes as unknowns instead).
    pub fn dense_matrix(&self) -> nalgebra::DMatrix<f64> {
        let n = 3 * self.reference.len();
        let mut phi = nalgebra::DMatrix::<f64>::zeros(n, self.n_amplitudes());
        for k in 0..self.n_amplitudes() {
            for d in 0..n {
                phi[(d, k)] = self.projection(k, d);
            }
        }
        let c = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
            &self.coefficients,
        ));
        &phi * c * phi.transpose()
    }
}

/// The added mass in the step's Newton system (module docs): element i acts on
/// `[x_i, y_i, η_0 .. η_{2N−1}]`, adding `Σ_k Φ_ik C_k c² (η_k − η*_k)` to node i's rows and
/// `Φ_ik (q_i − q₀_i)` to amplitude row k; element 0 also carries the `−η_k`.
pub struct AddedMassKernel<'a> {
    pub added_mass: &'a AddedMass,
    /// Global index of amplitude 0 (the amplitudes are contiguous).
    pub amplitude_offset: usize,
    /// Predictor `η* = Φᵀ (q* − q₀)` (m), one per amplitude.
    pub predictor: &'a [f64],
    /// The integrator's acceleration factor c² (BDF2 `(a0/h)²`, 1/s²).
    pub factor: f64,
}

impl AddedMassKernel<'_> {
    fn n_amplitudes(&self) -> usize {
        self.added_mass.n_amplitudes()
    }
}

impl ElementKernel for AddedMassKernel<'_> {
    fn n_elements(&self) -> usize {
        self.added_mass.reference.len()
    }
    fn n_local_dofs(&self) -> usize {
        2 + self.n_amplitudes()
    }
    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        dofs[0] = 3 * element;
        dofs[1] = 3 * element + 1;
        for (k, d) in dofs[2..].iter_mut().enumerate() {
            *d = self.amplitude_offset + k;
        }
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
        let am = self.added_mass;
        let x0 = am.reference[element];
        let u = [local[0] - x0[0], local[1] - x0[1]];
        force[0] = 0.0;
        force[1] = 0.0;
        for k in 0..self.n_amplitudes() {
            let p = &am.projection[k][2 * element..2 * element + 2];
            let m = am.coefficients[k] * self.factor;
            let eta = local[2 + k];
            force[0] += p[0] * m * (eta - self.predictor[k]);
            force[1] += p[1] * m * (eta - self.predictor[k]);
            force[2 + k] = p[0] * u[0] + p[1] * u[1];
            if element == 0 {
                force[2 + k] -= eta;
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
        let am = self.added_mass;
        let n = self.n_local_dofs();
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        for k in 0..self.n_amplitudes() {
            let p = &am.projection[k][2 * element..2 * element + 2];
            let m = am.coefficients[k] * self.factor;
            for a in 0..2 {
                stiffness[a * n + 2 + k] = p[a] * m;
                stiffness[(2 + k) * n + a] = p[a];
            }
            if element == 0 {
                stiffness[(2 + k) * n + 2 + k] = -1.0;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::testing::check_kernels;
    use crate::structure::{WallMaterial, WallSection};
    use softjet_mesh::{ring_mesh, RingMeshParams};
    use std::f64::consts::PI;

    fn ring(n_elements: usize, attachments: &[f64]) -> RingModel {
        let mesh = ring_mesh(&RingMeshParams {
            mid_radius: 0.0375,
            attachment_angles_rad: attachments.to_vec(),
            n_elements,
        })
        .unwrap();
        RingModel::new(
            mesh,
            WallMaterial::ecoflex_00_30(),
            WallSection::new(0.005, 0.032),
        )
    }

    /// A displacement `u_r = cos mθ` (or sin) projects to amplitude 1 on its own mode and 0
    /// on every other one, for every m < N_e/2: the discrete projection is exact.
    #[test]
    fn fourier_modes_project_onto_themselves() {
        let model = ring(32, &[0.0, 0.5 * PI, PI, 1.5 * PI]);
        let am = AddedMass::try_new(&model, 1000.0, 15).unwrap();
        for m in 1..=15 {
            for (s, harmonic) in [f64::cos, f64::sin].into_iter().enumerate() {
                let q: Vec<f64> = model
                    .mesh
                    .nodes
                    .iter()
                    .zip(&model.mesh.node_angles_rad)
                    .flat_map(|(x, &a)| {
                        let u = 1e-3 * harmonic(m as f64 * a);
                        [x[0] + u * a.cos(), x[1] + u * a.sin(), 0.3]
                    })
                    .collect();
                let eta = am.amplitudes(&q);
                for (k, e) in eta.iter().enumerate() {
                    let expected = if k == 2 * (m - 1) + s { 1e-3 } else { 0.0 };
                    assert!((e - expected).abs() < 1e-15, "m {m}, k {k}: {e}");
                }
            }
        }
        assert!(matches!(
            AddedMass::try_new(&model, 1000.0, 16),
            Err(AddedMassError::TooManyModes { .. })
        ));
    }

    /// The kinetic energy of a mode-n radial velocity field is the closed form
    /// ½ C_n ȧ², C_n = ρ π w (R_o² + R_i²)/n, and `dense_matrix` gives the same energy.
    #[test]
    fn kinetic_energy_is_the_potential_flow_closed_form() {
        let model = ring(48, &[]);
        let rho = 998.0;
        let am = AddedMass::try_new(&model, rho, 6).unwrap();
        let (r_o, r_i) = (0.040, 0.035);
        for n in 1..=6 {
            let v: Vec<f64> = model
                .mesh
                .node_angles_rad
                .iter()
                .flat_map(|&a| {
                    let u = 0.2 * (n as f64 * a + 0.3).cos();
                    [u * a.cos(), u * a.sin(), 5.0]
                })
                .collect();
            let closed = 0.5 * rho * PI * 0.032 * (r_o * r_o + r_i * r_i) / n as f64 * 0.2 * 0.2;
            let t = am.kinetic_energy(&v);
            assert!((t / closed - 1.0).abs() < 1e-12, "n {n}: {t} vs {closed}");
            let vv = nalgebra::DVector::from_column_slice(&v);
            let dense = 0.5 * (vv.transpose() * am.dense_matrix() * &vv)[(0, 0)];
            assert!((dense / t - 1.0).abs() < 1e-12);
        }
    }

    /// The Woodbury mobility equals the dense `e_aᵀ (M + M_a)⁻¹ e_b`.
    #[test]
    fn mobility_is_the_inverse_of_the_total_mass() {
        let model = ring(20, &[0.0, 2.0, 4.1]);
        let am = AddedMass::try_new(&model, 1000.0, 6).unwrap();
        let masses: Vec<f64> = model
            .lumped_masses()
            .iter()
            .flat_map(|m| [m[0], m[0], m[1]])
            .collect();
        let total =
            nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&masses))
                + am.dense_matrix();
        let inverse = total.try_inverse().unwrap();
        let loads = [
            (0, [1.0, 0.0]),
            (5, [0.6, 0.8]),
            (5, [0.0, 1.0]),
            (13, [-0.8, 0.6]),
        ];
        let g = am.mobility(&masses, &loads);
        for (a, &(na, ea)) in loads.iter().enumerate() {
            for (c, &(nc, ec)) in loads.iter().enumerate() {
                let dense: f64 = (0..2)
                    .flat_map(|i| (0..2).map(move |j| (i, j)))
                    .map(|(i, j)| ea[i] * inverse[(3 * na + i, 3 * nc + j)] * ec[j])
                    .sum();
                assert!(
                    (g[(a, c)] - dense).abs() < 1e-10 * g[(a, a)].abs(),
                    "({a}, {c}): {} vs {dense}",
                    g[(a, c)]
                );
            }
        }
    }

    /// Force and tangent of the kernel against central differences, on a non-uniform mesh
    /// (three unequal attachment gaps) at a random state.
    #[test]
    fn kernel_tangent_matches_central_differences() {
        let model = ring(24, &[0.0, 2.0, 4.1]);
        let am = AddedMass::try_new(&model, 1000.0, 5).unwrap();
        let n_ring = model.n_dofs();
        let n = n_ring + am.n_amplitudes();
        let mut rng = crate::common::Lcg::new(7);
        let mut state = model.reference_state();
        state.iter_mut().for_each(|x| *x += 1e-3 * rng.next());
        state.extend((0..am.n_amplitudes()).map(|_| 1e-3 * rng.next()));
        let predictor: Vec<f64> = (0..am.n_amplitudes()).map(|k| 1e-4 * k as f64).collect();
        let kernel = AddedMassKernel {
            added_mass: &am,
            amplitude_offset: n_ring,
            predictor: &predictor,
            factor: 2.5e5,
        };
        let steps = vec![1e-6; n];
        let classes: Vec<usize> = (0..n)
            .map(|i| {
                if i >= n_ring {
                    2
                } else {
                    usize::from(i % 3 == 2)
                }
            })
            .collect();
        let check = check_kernels(&[&kernel], &state, &steps, &classes, false);
        assert!(check.tangent_error < 1e-9, "{check:?}");
        // The amplitude rows vanish where η = Φᵀ (q − q₀).
        let eta = am.amplitudes(&state[..n_ring]);
        state[n_ring..].copy_from_slice(&eta);
        let mut r = vec![0.0; n];
        crate::assembly::assemble_residual_into(&[&kernel], &state, &mut r).unwrap();
        assert!(r[n_ring..].iter().all(|v| v.abs() < 1e-18), "{r:?}");
    }
}
