//! Geometrically exact 2-node Reissner beam element with one-point (reduced) integration.
//!
//! Local state `q_e = [x₁, y₁, θ₁, x₂, y₂, θ₂]`. With reference chord length `L` and chord
//! angle `φ₀`, at the element midpoint:
//! `d = (x₂ − x₁)/L`, `ψ = φ₀ + (θ₁ + θ₂)/2`, `t = (cos ψ, sin ψ)`, `n = (−sin ψ, cos ψ)`,
//! `ε = d·t − 1`, `γ = d·n`, `κ = (θ₂ − θ₁)/L`.
//! These vanish for every rigid motion (translation, and rotation by any angle φ with θ = φ),
//! exactly. Energy `Π_e = L Ψ(ε, γ, κ)`, force `f = L Bᵀσ`, tangent
//! `K = L (Bᵀ C B + Σ_k σ_k H_k)` with `B = ∂(ε,γ,κ)/∂q_e` and `H_k = ∂²e_k/∂q_e²`:
//! `∂ε/∂x₂ = −∂ε/∂x₁ = t/L`, `∂ε/∂θᵢ = γ/2`; `∂γ/∂x₂ = −∂γ/∂x₁ = n/L`, `∂γ/∂θᵢ = −(1+ε)/2`;
//! `∂κ/∂θ₂ = −∂κ/∂θ₁ = 1/L`; `∂²ε/∂x_{2,1}∂θⱼ = ±n/(2L)`, `∂²ε/∂θᵢ∂θⱼ = −(1+ε)/4`;
//! `∂²γ/∂x_{2,1}∂θⱼ = ∓t/(2L)`, `∂²γ/∂θᵢ∂θⱼ = −γ/4`.
//! One-point integration of the shear and membrane terms removes shear and membrane locking
//! of the linear-interpolation element (the rotation is constant and the chord straight).
//!
//! Kelvin-Voigt viscosity (optional, dynamic analyses): with velocity `v_e` given as an affine
//! function of the state `v_e = v* + c_v (q_e − q*)` (the time integrator's update),
//! `ė = B v_e`, `σ_v = D ė`, `D = τ C₀`, force `L Bᵀ σ_v` and tangent
//! `L [Σ_k σ_v,k H_k + Bᵀ D (H v_e) + c_v Bᵀ D B]` (not symmetric).

// Kernels index B[k][a], C[i][j] as in the formulas; iterators would hide the algebra.
#![allow(clippy::needless_range_loop)]

use super::ring::RingModel;
use crate::assembly::{ElementKernel, KernelError};

/// Strains, their gradient and Hessians at the element midpoint.
pub struct ElementStrains {
    /// `[ε, γ, κ]`.
    pub strain: [f64; 3],
    /// `B[k][a] = ∂e_k/∂q_a`.
    pub b: [[f64; 6]; 3],
    /// `H[k][a][b] = ∂²e_k/∂q_a∂q_b`.
    pub h: [[[f64; 6]; 6]; 3],
}

/// Kinematics of one element (see the module docs).
pub fn element_strains(length: f64, chord_angle: f64, q: &[f64]) -> ElementStrains {
    let (strain, b, frame) = first_order_strains(length, chord_angle, q);
    let h = strain_hessians(length, strain, frame);
    ElementStrains { strain, b, h }
}

/// `H[k][a][b] = ∂²e_k/∂q_a∂q_b` from the strains and the frame `[t, n]` of
/// [`first_order_strains`].
fn strain_hessians(length: f64, strain: [f64; 3], [t, n]: [[f64; 2]; 2]) -> [[[f64; 6]; 6]; 3] {
    let [eps, gam, _] = strain;
    let inv_l = 1.0 / length;
    let mut h = [[[0.0; 6]; 6]; 3];
    for (node_offset, sign) in [(0usize, -1.0), (3usize, 1.0)] {
        for comp in 0..2 {
            let a = node_offset + comp;
            for theta in [2usize, 5usize] {
                let he = sign * n[comp] * 0.5 * inv_l;
                let hg = -sign * t[comp] * 0.5 * inv_l;
                h[0][a][theta] = he;
                h[0][theta][a] = he;
                h[1][a][theta] = hg;
                h[1][theta][a] = hg;
            }
        }
    }
    for i in [2usize, 5usize] {
        for j in [2usize, 5usize] {
            h[0][i][j] = -0.25 * (1.0 + eps);
            h[1][i][j] = -0.25 * gam;
        }
    }
    h
}

/// The strains `[ε, γ, κ]`, their gradient `B` and the frame `[t, n]` of one element: what a
/// force needs; the Hessians (the tangent's geometric part) are [`element_strains`]' extra.
/// A residual-only pass skips them, with bitwise the same strains and gradient.
pub fn first_order_strains(
    length: f64,
    chord_angle: f64,
    q: &[f64],
) -> ([f64; 3], [[f64; 6]; 3], [[f64; 2]; 2]) {
    let inv_l = 1.0 / length;
    let d = [(q[3] - q[0]) * inv_l, (q[4] - q[1]) * inv_l];
    let psi = chord_angle + 0.5 * (q[2] + q[5]);
    let (s, c) = psi.sin_cos();
    let t = [c, s];
    let n = [-s, c];
    let eps = d[0] * t[0] + d[1] * t[1] - 1.0;
    let gam = d[0] * n[0] + d[1] * n[1];
    let kap = (q[5] - q[2]) * inv_l;
    let mut b = [[0.0; 6]; 3];
    b[0] = [
        -t[0] * inv_l,
        -t[1] * inv_l,
        0.5 * gam,
        t[0] * inv_l,
        t[1] * inv_l,
        0.5 * gam,
    ];
    b[1] = [
        -n[0] * inv_l,
        -n[1] * inv_l,
        -0.5 * (1.0 + eps),
        n[0] * inv_l,
        n[1] * inv_l,
        -0.5 * (1.0 + eps),
    ];
    b[2] = [0.0, 0.0, -inv_l, 0.0, 0.0, inv_l];
    ([eps, gam, kap], b, [t, n])
}

/// Viscous part of the wall kernel: the velocity as an affine function of the state.
#[derive(Debug, Clone)]
pub struct ViscousVelocity {
    /// `v*` (global ring vector).
    pub velocity_offset: Vec<f64>,
    /// `q*` (global ring vector).
    pub state_offset: Vec<f64>,
    /// `c_v = ∂v/∂q` (1/s).
    pub rate: f64,
}

/// The beam elements of a ring as an [`ElementKernel`] on the ring unknowns `[0, 3 n_nodes)`.
pub struct WallKernel<'a> {
    pub ring: &'a RingModel,
    /// Kelvin-Voigt viscosity with the integrator's velocity update, if any.
    pub viscous: Option<std::borrow::Cow<'a, ViscousVelocity>>,
}

impl<'a> WallKernel<'a> {
    /// Elastic-only kernel.
    pub fn elastic(ring: &'a RingModel) -> Self {
        Self {
            ring,
            viscous: None,
        }
    }

    /// Section strains `[ε, γ, κ]` and forces `[N, Q, M]` of `element` at ring state `q`.
    pub fn section_state(
        &self,
        element: usize,
        q: &[f64],
    ) -> Result<([f64; 3], [f64; 3]), KernelError> {
        let local = self.local_state(element, q);
        let g = self.ring.elements[element];
        let k = element_strains(g.length, g.chord_angle, &local);
        let response = self
            .ring
            .section_law
            .evaluate(k.strain)
            .map_err(|stretch| KernelError::NonPositiveStretch { element, stretch })?;
        Ok((k.strain, response.stress))
    }

    fn local_state(&self, element: usize, q: &[f64]) -> [f64; 6] {
        let mut dofs = [0; 6];
        self.local_dofs_into(element, &mut dofs);
        std::array::from_fn(|a| q[dofs[a]])
    }

    fn local_velocity(&self, element: usize, local_state: &[f64]) -> Option<([f64; 6], f64)> {
        let viscous = self.viscous.as_ref()?;
        let mut dofs = [0; 6];
        self.local_dofs_into(element, &mut dofs);
        let v = std::array::from_fn(|a| {
            viscous.velocity_offset[dofs[a]]
                + viscous.rate * (local_state[a] - viscous.state_offset[dofs[a]])
        });
        Some((v, viscous.rate))
    }

    /// Viscous section stresses `σ_v = τ C₀ B v` of `element` (zero without viscosity).
    fn viscous_stress(&self, b: &[[f64; 6]; 3], v: &[f64; 6]) -> [f64; 3] {
        let tau = self.ring.section_law.relaxation_time();
        let c0 = self.ring.section_law.small_strain_stiffness();
        std::array::from_fn(|i| {
            let rate: f64 = (0..6).map(|a| b[i][a] * v[a]).sum();
            tau * c0[i] * rate
        })
    }
}

impl ElementKernel for WallKernel<'_> {
    fn n_elements(&self) -> usize {
        self.ring.n_elements()
    }

    fn n_local_dofs(&self) -> usize {
        6
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let [i, j] = self.ring.mesh.elements[element];
        dofs.copy_from_slice(&[3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2]);
    }

    fn energy(&self, element: usize, local_state: &[f64]) -> Result<f64, KernelError> {
        let g = self.ring.elements[element];
        // The strains and the energy alone (bitwise those of `element_strains` and `evaluate`).
        let (strain, _, _) = first_order_strains(g.length, g.chord_angle, local_state);
        let energy = (self.ring.section_law.energy(strain))
            .map_err(|stretch| KernelError::NonPositiveStretch { element, stretch })?;
        Ok(g.length * energy)
    }

    fn internal_force_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        self.evaluate(element, local_state, Some(force), None)
    }

    fn stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        self.evaluate(element, local_state, None, Some(stiffness))
    }

    fn force_and_stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        self.evaluate(element, local_state, Some(force), Some(stiffness))
    }
}

/// The element force `L Bᵀσ`.
fn element_force(length: f64, b: &[[f64; 6]; 3], sigma: &[f64; 3]) -> [f64; 6] {
    std::array::from_fn(|a| length * (0..3).map(|i| b[i][a] * sigma[i]).sum::<f64>())
}

impl WallKernel<'_> {
    /// The elastic forces and the total (elastic + viscous) forces of the ring at state `q`,
    /// assembled into `elastic` and `total` (`3 n_nodes` each, overwritten): bitwise
    /// `assemble_residual_into` with [`WallKernel::elastic`] and with `self`, from one
    /// kinematic and constitutive evaluation per element instead of two (the energy ledger's
    /// viscous wall power is `(total − elastic) · v`). Returns the elastic energy, bitwise
    /// `total_energy` of [`WallKernel::elastic`] (the ledger's, from the same pass).
    pub fn elastic_and_total_forces_into(
        &self,
        q: &[f64],
        elastic: &mut [f64],
        total: &mut [f64],
    ) -> Result<f64, KernelError> {
        elastic.iter_mut().for_each(|f| *f = 0.0);
        total.iter_mut().for_each(|f| *f = 0.0);
        let mut energy = 0.0;
        let mut dofs = [0; 6];
        for element in 0..self.ring.n_elements() {
            self.local_dofs_into(element, &mut dofs);
            let local: [f64; 6] = std::array::from_fn(|a| q[dofs[a]]);
            let g = self.ring.elements[element];
            let (strain, b, _) = first_order_strains(g.length, g.chord_angle, &local);
            let (mut sigma, density) = (self.ring.section_law.stress_and_energy(strain))
                .map_err(|stretch| KernelError::NonPositiveStretch { element, stretch })?;
            energy += g.length * density;
            let elastic_force = element_force(g.length, &b, &sigma);
            if let Some((v, _)) = self.local_velocity(element, &local) {
                let sv = self.viscous_stress(&b, &v);
                for i in 0..3 {
                    sigma[i] += sv[i];
                }
            }
            let total_force = element_force(g.length, &b, &sigma);
            for a in 0..6 {
                elastic[dofs[a]] += elastic_force[a];
                total[dofs[a]] += total_force[a];
            }
        }
        Ok(energy)
    }

    /// Force and/or tangent of `element` from one kinematic and constitutive evaluation (the
    /// strain Hessians only when the tangent is asked for).
    fn evaluate(
        &self,
        element: usize,
        local_state: &[f64],
        force: Option<&mut [f64]>,
        stiffness: Option<&mut [f64]>,
    ) -> Result<(), KernelError> {
        let g = self.ring.elements[element];
        let (strain, b, frame) = first_order_strains(g.length, g.chord_angle, local_state);
        let law = &self.ring.section_law;
        let stretch_error = |stretch| KernelError::NonPositiveStretch { element, stretch };
        // A residual-only pass needs the section forces alone (bitwise those of `evaluate`).
        let (mut sigma, c) = if stiffness.is_some() {
            let response = law.evaluate(strain).map_err(stretch_error)?;
            (response.stress, response.tangent)
        } else {
            (law.stress(strain).map_err(stretch_error)?, [[0.0; 3]; 3])
        };
        let viscous = self.local_velocity(element, local_state);
        if let Some((v, _)) = viscous {
            let sv = self.viscous_stress(&b, &v);
            for i in 0..3 {
                sigma[i] += sv[i];
            }
        }
        if let Some(force) = force {
            force.copy_from_slice(&element_force(g.length, &b, &sigma));
        }
        let Some(stiffness) = stiffness else {
            return Ok(());
        };
        let h = strain_hessians(g.length, strain, frame);
        // K = L (Σ_i σ_i H_i + Bᵀ C B), each entry summed in the order of the textbook loop
        // (for i: σ_i H_i, then (B_ia C_ij) B_jb for j = 0..3) without its exact zeros: H_κ
        // vanishes, H_ε and H_γ vanish on the displacement-displacement block, and the
        // section laws couple γ with nothing (C_εγ = C_γκ = 0; the test
        // `beam_tangent_is_bitwise_the_textbook_sum` fails for a law that does). Bitwise the
        // textbook entries, with the products B_ia C_ij formed once.
        debug_assert!(c[0][1] == 0.0 && c[1][0] == 0.0 && c[1][2] == 0.0 && c[2][1] == 0.0);
        let bc: [[[f64; 6]; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| std::array::from_fn(|a| b[i][a] * c[i][j]))
        });
        for a in 0..6 {
            for bb in 0..6 {
                let material = |value: &mut f64, i: usize| {
                    if i == 1 {
                        *value += bc[1][1][a] * b[1][bb];
                    } else {
                        *value += bc[i][0][a] * b[0][bb];
                        *value += bc[i][2][a] * b[2][bb];
                    }
                };
                let mut value = 0.0;
                if a % 3 == 2 || bb % 3 == 2 {
                    value += sigma[0] * h[0][a][bb];
                    material(&mut value, 0);
                    value += sigma[1] * h[1][a][bb];
                    material(&mut value, 1);
                } else {
                    material(&mut value, 0);
                    material(&mut value, 1);
                }
                material(&mut value, 2);
                stiffness[a * 6 + bb] = g.length * value;
            }
        }
        if let Some((v, rate)) = viscous {
            let tau = self.ring.section_law.relaxation_time();
            let c0 = self.ring.section_law.small_strain_stiffness();
            for i in 0..3 {
                // ∂ė_i/∂q_b = (H_i v)_b + c_v B_ib.
                let mut de = [0.0; 6];
                for (bb, de_b) in de.iter_mut().enumerate() {
                    *de_b = (0..6).map(|m| h[i][bb][m] * v[m]).sum::<f64>() + rate * b[i][bb];
                }
                // Row a's factor L b_ia τ c0_i formed once (the same products in the same
                // order, so bitwise the same entries), its row updated as one short vector.
                for (a, row) in stiffness.chunks_exact_mut(6).enumerate() {
                    let w = g.length * b[i][a] * tau * c0[i];
                    for (k, &d) in row.iter_mut().zip(&de) {
                        *k += w * d;
                    }
                }
            }
        }
        if stiffness.iter().any(|v| !v.is_finite()) {
            return Err(KernelError::NonFinite { element });
        }
        Ok(())
    }
}
