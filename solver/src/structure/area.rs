//! Area enclosed by a wall surface, its exact gradient and Hessian, and the follower pressure.
//!
//! The surface at signed offset `z` along the inward section normal passes through
//! `p_i = x_i + z n(ψ_i)` (see `ring`); the enclosed area is the shoelace sum over the ring's
//! elements `A = Σ_e ½ p_i × p_j` (`a × b = a_x b_y − a_y b_x`), positive for the
//! counter-clockwise ring. Per element (pair of nodes) with `J = ∂(p_i, p_j)/∂q_e`:
//! `∂A_e/∂p_i = ½(p_{j,y}, −p_{j,x})`, `∂A_e/∂p_j = ½(−p_{i,y}, p_{i,x})`,
//! `∂p/∂θ = −z t`, `∂²p/∂θ² = −z n`, so
//! `∇A_e = Jᵀ ∂A_e/∂p` and `∇²A_e = Jᵀ (∂²A_e/∂p²) J + Σ_node (∂A_e/∂p · ∂²p/∂θ²) e_θ e_θᵀ`
//! with the only non-zero `∂²A_e/∂p_{i,x}∂p_{j,y} = ½`, `∂²A_e/∂p_{i,y}∂p_{j,x} = −½`.
//!
//! A uniform chamber pressure `p` (Pa, positive pushing the inner surface outwards) acting on
//! the deformed inner surface is a follower load with potential `−p A(q)` (A of the inner
//! surface `z = +h/2`, per width `w_eff` of the slice times `w_eff`: the kernel's `scale` is
//! `−p w_eff`). Its generalised force `p w ∂A/∂q` is work-conjugate to the area, and its
//! tangent `−p w ∂²A/∂q²` is symmetric.

// Kernels index B[k][a], C[i][j] as in the formulas; iterators would hide the algebra.
#![allow(clippy::needless_range_loop)]

use super::ring::RingModel;
use crate::assembly::{ElementKernel, KernelError};

/// `scale · A(q)` of the surface at offset `z` as an [`ElementKernel`] on the ring unknowns.
pub struct SurfaceAreaKernel<'a> {
    pub ring: &'a RingModel,
    /// `(sin ψ_i, cos ψ_i)` of every node's section angle at the state the kernel will be
    /// evaluated at, when the caller has them (each node is shared by two elements, so the
    /// table halves the `sin_cos`); `None`: computed per element. Bitwise the same values.
    pub node_trig: Option<&'a [(f64, f64)]>,
    /// Signed offset of the surface along the inward normal (m): `+h/2` inner, 0 mid, `−h/2` outer.
    pub offset: f64,
    /// Factor multiplying the area (1 for the area itself, `−p w_eff` for a chamber pressure).
    pub scale: f64,
}

impl<'a> SurfaceAreaKernel<'a> {
    /// Kernel of the inner-surface area itself (energy = A in m²).
    pub fn inner_area(ring: &'a RingModel) -> Self {
        Self {
            ring,
            node_trig: None,
            offset: 0.5 * ring.section.thickness,
            scale: 1.0,
        }
    }

    /// Follower chamber pressure `pressure` (Pa) on the inner surface of the slice.
    pub fn chamber_pressure(ring: &'a RingModel, pressure: f64) -> Self {
        Self {
            ring,
            node_trig: None,
            offset: 0.5 * ring.section.thickness,
            scale: -pressure * ring.section.width,
        }
    }

    /// Surface points, their θ-derivatives and second θ-derivatives for element `e`.
    fn points(&self, element: usize, q: &[f64]) -> [[[f64; 2]; 3]; 2] {
        let [i, j] = self.ring.mesh.elements[element];
        let z = self.offset;
        let mut out = [[[0.0; 2]; 3]; 2];
        for (slot, (node, base)) in [(i, 0usize), (j, 3usize)].into_iter().enumerate() {
            let psi = self.ring.node_tangent_angles[node] + q[base + 2];
            let (s, c) = match self.node_trig {
                Some(table) => {
                    debug_assert_eq!(table[node], psi.sin_cos(), "node {node}'s table entry");
                    table[node]
                }
                None => psi.sin_cos(),
            };
            out[slot][0] = [q[base] - z * s, q[base + 1] + z * c];
            out[slot][1] = [-z * c, -z * s];
            out[slot][2] = [z * s, -z * c];
        }
        out
    }

    /// `scale ∂A_e/∂q_e` from the element's [`Self::points`].
    fn force_of(s: f64, points: &[[[f64; 2]; 3]; 2]) -> [f64; 6] {
        let [[pi, dpi, _], [pj, dpj, _]] = *points;
        let ga = [0.5 * pj[1], -0.5 * pj[0]];
        let gb = [-0.5 * pi[1], 0.5 * pi[0]];
        [
            s * ga[0],
            s * ga[1],
            s * (ga[0] * dpi[0] + ga[1] * dpi[1]),
            s * gb[0],
            s * gb[1],
            s * (gb[0] * dpj[0] + gb[1] * dpj[1]),
        ]
    }

    /// `scale A_e` from the element's [`Self::points`].
    fn energy_of(s: f64, points: &[[[f64; 2]; 3]; 2]) -> f64 {
        let [[pi, _, _], [pj, _, _]] = *points;
        s * 0.5 * (pi[0] * pj[1] - pi[1] * pj[0])
    }

    /// The element's area term `scale A_e`, its gradient and (when `hessian` is given) its
    /// row-major Hessian, from one evaluation of the surface points (two `sin_cos`): what the
    /// chamber coupling needs per element, bitwise the same as `energy`,
    /// `internal_force_into` and `stiffness_into` separately.
    pub fn area_gradient_hessian(
        &self,
        element: usize,
        q: &[f64],
        hessian: Option<&mut [f64]>,
    ) -> (f64, [f64; 6]) {
        let points = self.points(element, q);
        if let Some(h) = hessian {
            self.stiffness_of(&points, h);
        }
        (
            Self::energy_of(self.scale, &points),
            Self::force_of(self.scale, &points),
        )
    }

    fn stiffness_of(&self, points: &[[[f64; 2]; 3]; 2], stiffness: &mut [f64]) {
        let [[pi, dpi, ddpi], [pj, dpj, ddpj]] = *points;
        // J: rows p_i.x, p_i.y, p_j.x, p_j.y; columns the 6 local unknowns.
        let mut jac = [[0.0; 6]; 4];
        jac[0][0] = 1.0;
        jac[1][1] = 1.0;
        jac[0][2] = dpi[0];
        jac[1][2] = dpi[1];
        jac[2][3] = 1.0;
        jac[3][4] = 1.0;
        jac[2][5] = dpj[0];
        jac[3][5] = dpj[1];
        // Jᵀ H_p J with H_p the Hessian of ½ (p_i × p_j) in (p_i, p_j): ½ at (0, 3) and (3, 0),
        // −½ at (1, 2) and (2, 1). Only those four products of the full 4 × 4 sum, in its
        // order (the other twelve are exact zeros): bitwise the same entries, a quarter of
        // the work.
        let s = self.scale;
        for a in 0..6 {
            for b in 0..6 {
                let mut value = 0.0;
                value += jac[0][a] * 0.5 * jac[3][b];
                value += jac[1][a] * -0.5 * jac[2][b];
                value += jac[2][a] * -0.5 * jac[1][b];
                value += jac[3][a] * 0.5 * jac[0][b];
                stiffness[a * 6 + b] = s * value;
            }
        }
        let ga = [0.5 * pj[1], -0.5 * pj[0]];
        let gb = [-0.5 * pi[1], 0.5 * pi[0]];
        stiffness[2 * 6 + 2] += s * (ga[0] * ddpi[0] + ga[1] * ddpi[1]);
        stiffness[5 * 6 + 5] += s * (gb[0] * ddpj[0] + gb[1] * ddpj[1]);
    }
}

impl ElementKernel for SurfaceAreaKernel<'_> {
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

    // A zero scale (no chamber pressure) makes every term an exact zero: skipped, so that an
    // unpressurised wall (the dynamic wall's default) pays nothing for the kernel.
    fn energy(&self, element: usize, local_state: &[f64]) -> Result<f64, KernelError> {
        if self.scale == 0.0 {
            return Ok(0.0);
        }
        Ok(Self::energy_of(
            self.scale,
            &self.points(element, local_state),
        ))
    }

    fn internal_force_into(
        &self,
        element: usize,
        local_state: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        if self.scale == 0.0 {
            force.fill(0.0);
            return Ok(());
        }
        force.copy_from_slice(&Self::force_of(
            self.scale,
            &self.points(element, local_state),
        ));
        Ok(())
    }

    fn stiffness_into(
        &self,
        element: usize,
        local_state: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        if self.scale == 0.0 {
            stiffness.fill(0.0);
            return Ok(());
        }
        self.stiffness_of(&self.points(element, local_state), stiffness);
        Ok(())
    }
}

/// Area enclosed by the inner surface (`z = +h/2`) at ring state `q` (m², per slice).
pub fn inner_area(ring: &RingModel, q: &[f64]) -> f64 {
    super::ring::polygon_area(&ring.surface_points(q, 0.5 * ring.section.thickness))
}

/// Exact gradient `∂A_inner/∂q` (m² per unit of each unknown) into `gradient` (`3 n_nodes`).
pub fn inner_area_gradient_into(ring: &RingModel, q: &[f64], gradient: &mut [f64]) {
    crate::assembly::assemble_residual_into(&[&SurfaceAreaKernel::inner_area(ring)], q, gradient)
        .expect("the area kernel accepts every state");
}

/// Exact Hessian `∂²A_inner/∂q²` (dense, for analysis and tests; the sparse form is the
/// kernel's stiffness in any [`crate::assembly::SparseAssembler`]).
pub fn inner_area_hessian(ring: &RingModel, q: &[f64]) -> nalgebra::DMatrix<f64> {
    crate::assembly::assemble_dense_tangent(&[&SurfaceAreaKernel::inner_area(ring)], q)
        .expect("the area kernel accepts every state")
}
