//! The geometrically nonlinear MITC4 element (total Lagrangian), its energy, internal force and
//! exact tangent, and an [`ElementKernel`] face so that the assembler's finite-difference
//! checker (`assembly::testing`) and later the sparse assembler can use it.
//!
//! Unknowns per node as in the linear element, `[u_x, u_y, u_z, α, β]`: total translations and
//! a rotation vector `θ = α V_1 + β V_2` in the node's *current* triad `(V_1, V_2, V_n)`
//! ([`super::rotations::NodalTriads`], the reference triad until the first update), which turns
//! the current director (Rodrigues, with `θ ⟂ V_n`):
//!
//! ```text
//! d(α, β) = C(z) V_n + S(z) w,     w = −α V_2 + β V_1,   z = α² + β² = ψ²,
//! C = cos ψ,  S = sin ψ / ψ,  C' = −S/2,  S' = (C − S)/(2z),  S'' = (−S/2 − 3S')/(2z)
//! ```
//!
//! (series in z near 0), valid for `ψ < π`, where `∂d/∂(α, β)` has full rank; the driver folds
//! `θ` into the triad after every iteration ([`super::rotations`]), so only one iteration's
//! rotation is bounded by π. Position `x(r, s, t) = Σ h_a (X_a + u_a + ½ t h d_a)`; Green-Lagrange covariant strains
//! `E_ij = ½ (g_i · g_j − G_i · G_j)` (`ε̃_tt` dropped), the transverse shear components tied at
//! A, B, C, D as in the linear element; Cartesian strains `ε = T Ẽ` with the *reference*
//! contravariant transformation `T` (constant per point); energy `Π = ½ ∫ εᵀ D ε dV₀`
//! (St. Venant-Kirchhoff, small strains, large rotations). Then
//!
//! ```text
//! f = ∫ Bᵀ σ dV₀,  B = T ∂Ẽ/∂q,  σ = D ε;    K = ∫ (Bᵀ D B + Σ_k S̃_k ∂²Ẽ_k/∂q²) dV₀,  S̃ = Tᵀ σ
//! ∂Ẽ_ij/∂q = ½ (g_iᵀ ∂g_j + g_jᵀ ∂g_i),  ∂²Ẽ_ij/∂q² = ½ (∂g_iᵀ ∂g_j + ∂g_jᵀ ∂g_i) + ½ (g_i · ∂²g_j + g_j · ∂²g_i)
//! ```
//!
//! At zero displacement the tangent is the linear element's stiffness.

use super::director::{director, Director};
use super::law::ShellLaw;
use super::mitc4::{Mitc4Geometry, ShellMaterial, ELEMENT_DOFS, NODE_DOFS};
use super::model::ShellStructure;
use super::rotations::NodalTriads;
use crate::assembly::{ElementKernel, KernelError};
use crate::common::gauss_legendre;
use nalgebra::{SMatrix, Vector3};

type Row = SMatrix<f64, 1, ELEMENT_DOFS>;
type Square = SMatrix<f64, ELEMENT_DOFS, ELEMENT_DOFS>;
type Jac3 = SMatrix<f64, 3, ELEMENT_DOFS>;

const NODE_RS: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

/// Covariant strains at a point with their first and second derivatives in the unknowns.
struct PointStrains {
    e: [f64; 5],
    de: [Row; 5],
    dde: [Square; 5],
}

/// The element in a deformed state: reference geometry and current nodal data.
struct Deformed<'a> {
    geometry: &'a Mitc4Geometry,
    /// Reference directors (the `G_i` of the undeformed configuration).
    u: [Vector3<f64>; 4],
    directors: [Director; 4],
}

fn shape(r: f64, s: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let mut h = [0.0; 4];
    let mut hr = [0.0; 4];
    let mut hs = [0.0; 4];
    for (a, &(ra, sa)) in NODE_RS.iter().enumerate() {
        h[a] = 0.25 * (1.0 + ra * r) * (1.0 + sa * s);
        hr[a] = 0.25 * ra * (1.0 + sa * s);
        hs[a] = 0.25 * sa * (1.0 + ra * r);
    }
    (h, hr, hs)
}

impl<'a> Deformed<'a> {
    fn new(geometry: &'a Mitc4Geometry, triads: &[[Vector3<f64>; 3]; 4], q: &[f64]) -> Self {
        let u = std::array::from_fn(|a| {
            Vector3::new(q[NODE_DOFS * a], q[NODE_DOFS * a + 1], q[NODE_DOFS * a + 2])
        });
        let directors = std::array::from_fn(|a| {
            let [v1, v2, vn] = triads[a];
            director(v1, v2, vn, q[NODE_DOFS * a + 3], q[NODE_DOFS * a + 4])
        });
        Self {
            geometry,
            u,
            directors,
        }
    }

    /// The covariant base vectors at `(r, s, t)` (current `g`, reference `G`), the derivatives
    /// of the current ones in the unknowns, and the shape functions behind them.
    fn kinematics(&self, r: f64, s: f64, t: f64) -> Kinematics {
        let g0 = self.geometry;
        let (h, hr, hs) = shape(r, s);
        let half = 0.5 * g0.thickness;
        // Weights of node a in g_r, g_s, g_t: its position part and its director part.
        let wpos: [[f64; 3]; 4] = std::array::from_fn(|a| [hr[a], hs[a], 0.0]);
        let wdir: [[f64; 3]; 4] =
            std::array::from_fn(|a| [hr[a] * t * half, hs[a] * t * half, h[a] * half]);
        let mut g = [Vector3::zeros(); 3];
        let mut big_g = [Vector3::zeros(); 3];
        let mut dg = [Jac3::zeros(); 3];
        for a in 0..4 {
            let (wp, wd) = (wpos[a], wdir[a]);
            let c = NODE_DOFS * a;
            for i in 0..3 {
                g[i] += wp[i] * (g0.x[a] + self.u[a]) + wd[i] * self.directors[a].d;
                big_g[i] += wp[i] * g0.x[a] + wd[i] * g0.vn[a];
                for k in 0..3 {
                    dg[i][(k, c + k)] = wp[i];
                    dg[i][(k, c + 3)] = wd[i] * self.directors[a].dd[0][k];
                    dg[i][(k, c + 4)] = wd[i] * self.directors[a].dd[1][k];
                }
            }
        }
        Kinematics {
            wpos,
            wdir,
            g,
            big_g,
            dg,
        }
    }

    /// Component `k` of the covariant strains `[E_rr, E_ss, E_rs, E_rt, E_st]` at the point of
    /// `kin`: its value, its gradient and (into `dde`, overwritten, when given) its Hessian.
    fn component(&self, kin: &Kinematics, k: usize, dde: Option<&mut Square>) -> (f64, Row) {
        const PAIRS: [(usize, usize); 5] = [(0, 0), (1, 1), (0, 1), (0, 2), (1, 2)];
        let (i, j) = PAIRS[k];
        let (g, big_g, dg) = (&kin.g, &kin.big_g, &kin.dg);
        let e = 0.5 * (g[i].dot(&g[j]) - big_g[i].dot(&big_g[j]));
        let de = 0.5 * (g[i].transpose() * dg[j] + g[j].transpose() * dg[i]);
        if let Some(dde) = dde {
            self.symmetric_product_into(kin, i, j, dde);
            // Second derivatives of g: the directors' rotation blocks.
            for a in 0..4 {
                let wd = kin.wdir[a];
                let c = NODE_DOFS * a + 3;
                for p in 0..2 {
                    for q in 0..2 {
                        let d2 = self.directors[a].ddd[p][q];
                        dde[(c + p, c + q)] +=
                            0.5 * (g[i].dot(&(wd[j] * d2)) + g[j].dot(&(wd[i] * d2)));
                    }
                }
            }
        }
        (e, de)
    }

    /// `½ (dg_iᵀ dg_j + dg_jᵀ dg_i)` into `out`, node block by node block from the structure of
    /// `dg` (a node's translations enter g_i as `wp_i I`, its two rotations as `wd_i ∂d/∂θ_p`):
    /// every entry the same products, summed in the same order, as the dense 20 × 3 × 20
    /// products, without their 90 % of multiplications by zero.
    fn symmetric_product_into(&self, kin: &Kinematics, i: usize, j: usize, out: &mut Square) {
        // Entry `k` of column `m` of node `a`'s block of dg_l (the dense matrix's value).
        let entry = |l: usize, a: usize, m: usize, k: usize| -> f64 {
            if m < 3 {
                if m == k {
                    kin.wpos[a][l]
                } else {
                    0.0
                }
            } else {
                kin.wdir[a][l] * self.directors[a].dd[m - 3][k]
            }
        };
        // Column m of node a's block of dg_l against column n of node b's block of dg_r.
        let dot = |l: usize, a: usize, m: usize, r: usize, b: usize, n: usize| -> f64 {
            match (m < 3, n < 3) {
                (true, true) => {
                    if m == n {
                        kin.wpos[a][l] * kin.wpos[b][r]
                    } else {
                        0.0
                    }
                }
                (true, false) => kin.wpos[a][l] * entry(r, b, n, m),
                (false, true) => entry(l, a, m, n) * kin.wpos[b][r],
                (false, false) => {
                    let mut sum = entry(l, a, m, 0) * entry(r, b, n, 0);
                    sum += entry(l, a, m, 1) * entry(r, b, n, 1);
                    sum += entry(l, a, m, 2) * entry(r, b, n, 2);
                    sum
                }
            }
        };
        for a in 0..4 {
            for m in 0..NODE_DOFS {
                let row = NODE_DOFS * a + m;
                for b in 0..4 {
                    for n in 0..NODE_DOFS {
                        let col = NODE_DOFS * b + n;
                        out[(row, col)] = 0.5 * (dot(i, a, m, j, b, n) + dot(j, a, m, i, b, n));
                    }
                }
            }
        }
    }

    /// The MITC4 tying strains of the thickness coordinate `t`: E_rt at A (0, 1) and C (0, −1),
    /// E_st at B (−1, 0) and D (1, 0), the same for every in-plane point.
    fn tying(&self, t: f64, hessian: bool) -> [TyingStrain; 4] {
        [
            ((0.0, 1.0), 3),
            ((0.0, -1.0), 3),
            ((-1.0, 0.0), 4),
            ((1.0, 0.0), 4),
        ]
        .map(|((r, s), k)| {
            let kin = self.kinematics(r, s, t);
            let mut dde = Square::zeros();
            let (e, de) = self.component(&kin, k, hessian.then_some(&mut dde));
            TyingStrain { e, de, dde }
        })
    }

    /// Strains with the MITC4 transverse shear at `(r, s, t)` into `p` (every entry that is
    /// read overwritten: the Hessians only with `hessian`), from the tying strains `tying` of
    /// `t` ([`Self::tying`]). One buffer serves every point of an element: a fresh one was a
    /// 16 kB fill and move per point.
    fn mitc_strains_into(
        &self,
        (r, s, t): (f64, f64, f64),
        tying: &[TyingStrain; 4],
        hessian: bool,
        p: &mut PointStrains,
    ) {
        let kin = self.kinematics(r, s, t);
        for k in 0..3 {
            (p.e[k], p.de[k]) = self.component(&kin, k, hessian.then_some(&mut p.dde[k]));
        }
        let [a, c, b, d] = tying;
        let (wa, wc) = (0.5 * (1.0 + s), 0.5 * (1.0 - s));
        let (wd, wb) = (0.5 * (1.0 + r), 0.5 * (1.0 - r));
        p.e[3] = wa * a.e + wc * c.e;
        p.de[3] = wa * a.de + wc * c.de;
        p.e[4] = wd * d.e + wb * b.e;
        p.de[4] = wd * d.de + wb * b.de;
        if hessian {
            // In place, entry by entry the same `wa a + wc c` as the expression.
            for (k, (w1, m1), (w2, m2)) in [
                (3, (wa, &a.dde), (wc, &c.dde)),
                (4, (wd, &d.dde), (wb, &b.dde)),
            ] {
                let out = &mut p.dde[k];
                out.zip_zip_apply(m1, m2, |o, x, y| *o = w1 * x + w2 * y);
            }
        }
    }
}

/// The covariant base vectors at a point and their derivatives ([`Deformed::kinematics`]).
struct Kinematics {
    /// Weights of node a's position in g_r, g_s, g_t.
    wpos: [[f64; 3]; 4],
    /// Weights of node a's director in g_r, g_s, g_t.
    wdir: [[f64; 3]; 4],
    g: [Vector3<f64>; 3],
    big_g: [Vector3<f64>; 3],
    dg: [Jac3; 3],
}

/// One tying strain of MITC4: value, gradient and Hessian (zero when not asked for).
struct TyingStrain {
    e: f64,
    de: Row,
    dde: Square,
}

/// Energy, internal force and tangent of one element at local unknowns `q` (20), the rotation
/// unknowns incremental from the nodes' current `triads` (`(V_1, V_2, V_n)` per node; the
/// reference ones of `geometry` before any update, [`super::rotations`]), St.
/// Venant-Kirchhoff.
pub fn element_response(
    geometry: &Mitc4Geometry,
    triads: &[[Vector3<f64>; 3]; 4],
    material: &ShellMaterial,
    q: &[f64],
    want_tangent: bool,
) -> (f64, SMatrix<f64, ELEMENT_DOFS, 1>, Square) {
    element_response_with_law(
        geometry,
        triads,
        material,
        &ShellLaw::SaintVenantKirchhoff,
        q,
        want_tangent,
    )
}

/// [`element_response`] with the material law `law` (energy NaN where the law is undefined).
pub fn element_response_with_law(
    geometry: &Mitc4Geometry,
    triads: &[[Vector3<f64>; 3]; 4],
    material: &ShellMaterial,
    law: &ShellLaw,
    q: &[f64],
    want_tangent: bool,
) -> (f64, SMatrix<f64, ELEMENT_DOFS, 1>, Square) {
    element_response_with_quadrature(geometry, triads, material, law, 2, q, want_tangent)
}

/// [`element_response_with_law`] with `thickness_points` Gauss points through the thickness
/// (2 × 2 in the plane). Two points integrate the energy exactly only at small strain (the
/// St. Venant-Kirchhoff energy is quartic in `t` once the strains' `t²` terms count, the
/// neo-Hookean one not polynomial): the bending of a lobe at large strain needs more
/// (docs/validation.md §7.8).
pub fn element_response_with_quadrature(
    geometry: &Mitc4Geometry,
    triads: &[[Vector3<f64>; 3]; 4],
    material: &ShellMaterial,
    law: &ShellLaw,
    thickness_points: usize,
    q: &[f64],
    want_tangent: bool,
) -> (f64, SMatrix<f64, ELEMENT_DOFS, 1>, Square) {
    let deformed = Deformed::new(geometry, triads, q);
    let g = 1.0 / 3.0_f64.sqrt();
    let through = if thickness_points == 2 {
        vec![(-g, 1.0), (g, 1.0)]
    } else {
        gauss_legendre(thickness_points)
    };
    let mut energy = 0.0;
    let mut force = SMatrix::<f64, ELEMENT_DOFS, 1>::zeros();
    let mut tangent = Square::zeros();
    // The tying strains depend on t alone: once per thickness point, not per in-plane point
    // (with the points' own shear components, which MITC4 replaces, no longer computed: the
    // same numbers, a sixth of the strain evaluations).
    let tying: Vec<[TyingStrain; 4]> = through
        .iter()
        .map(|&(t, _)| deformed.tying(t, want_tangent))
        .collect();
    let mut p = PointStrains {
        e: [0.0; 5],
        de: [Row::zeros(); 5],
        dde: [Square::zeros(); 5],
    };
    for &r in &[-g, g] {
        for &s in &[-g, g] {
            for (&(t, weight), tying) in through.iter().zip(&tying) {
                let (transform, det) = geometry.strain_transform(r, s, t);
                let det = det * weight;
                deformed.mitc_strains_into((r, s, t), tying, want_tangent, &mut p);
                let e_cov = SMatrix::<f64, 5, 1>::from_column_slice(&p.e);
                let eps = transform * e_cov;
                let (w, sigma, d) = law.evaluate(material, &eps);
                energy += w * det;
                let mut de = SMatrix::<f64, 5, ELEMENT_DOFS>::zeros();
                for k in 0..5 {
                    de.set_row(k, &p.de[k]);
                }
                let b = transform * de;
                force += b.transpose() * sigma * det;
                if want_tangent {
                    // In place, entry by entry the same `t + x det` and `t + h (s_k det)` as
                    // the expressions (without a 3.2 kB temporary for each product).
                    let material_part = b.transpose() * (d * b);
                    tangent.zip_apply(&material_part, |t, x| *t += x * det);
                    let s_cov = transform.transpose() * sigma;
                    for k in 0..5 {
                        let factor = s_cov[k] * det;
                        tangent.zip_apply(&p.dde[k], |t, h| *t += h * factor);
                    }
                }
            }
        }
    }
    (energy, force, tangent)
}

/// The nonlinear shell as an [`ElementKernel`] on the full nodal unknowns
/// (`NODE_DOFS × n_nodes`, node-major; constraints are the caller's), the rotation unknowns
/// incremental from `triads`.
pub struct NonlinearShellKernel<'a> {
    pub structure: &'a ShellStructure,
    pub triads: &'a NodalTriads,
}

impl NonlinearShellKernel<'_> {
    fn response(
        &self,
        element: usize,
        q: &[f64],
        want_tangent: bool,
    ) -> Result<(f64, SMatrix<f64, ELEMENT_DOFS, 1>, Square), KernelError> {
        self.check(element, q)?;
        let g = self.structure.geometry(element);
        let triads = self
            .structure
            .element_nodes(element)
            .map(|n| self.triads.triad(n));
        let response = element_response_with_quadrature(
            &g,
            &triads,
            self.structure.material(),
            &self.structure.law(),
            self.structure.thickness_points(),
            q,
            want_tangent,
        );
        if response.0.is_finite() {
            Ok(response)
        } else {
            Err(KernelError::NonFinite { element })
        }
    }

    fn check(&self, element: usize, q: &[f64]) -> Result<(), KernelError> {
        if q.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(KernelError::NonFinite { element })
        }
    }
}

impl ElementKernel for NonlinearShellKernel<'_> {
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
        Ok(self.response(element, q, false)?.0)
    }

    fn internal_force_into(
        &self,
        element: usize,
        q: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let (_, f, _) = self.response(element, q, false)?;
        force.copy_from_slice(f.as_slice());
        Ok(())
    }

    fn stiffness_into(
        &self,
        element: usize,
        q: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let (_, _, k) = self.response(element, q, true)?;
        for a in 0..ELEMENT_DOFS {
            for b in 0..ELEMENT_DOFS {
                stiffness[a * ELEMENT_DOFS + b] = k[(a, b)];
            }
        }
        Ok(())
    }

    fn force_and_stiffness_into(
        &self,
        element: usize,
        q: &[f64],
        force: &mut [f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let (_, f, k) = self.response(element, q, true)?;
        force.copy_from_slice(f.as_slice());
        for a in 0..ELEMENT_DOFS {
            for b in 0..ELEMENT_DOFS {
                stiffness[a * ELEMENT_DOFS + b] = k[(a, b)];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
