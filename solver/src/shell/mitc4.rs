//! The MITC4 element (Dvorkin & Bathe 1984; Bathe, *Finite Element Procedures* §5.4.2 and
//! §6.5.2): the 4-node degenerated shell with assumed transverse shear strains, linear.
//!
//! Geometry, with nodal mid-surface points `x_a`, unit directors `V_n^a`, thickness `a`:
//!
//! ```text
//! X(r, s, t) = Σ h_a (x_a + ½ t a V_n^a),     h_a = ¼ (1 + r_a r)(1 + s_a s),   r, s, t ∈ [−1, 1]
//! u(r, s, t) = Σ h_a (u_a + ½ t a (−V_2^a α_a + V_1^a β_a))
//! ```
//!
//! with `(V_1, V_2, V_n)` a right-handed orthonormal triad at each node and `α`, `β` the
//! rotations about `V_1`, `V_2` (the rotation vector `θ = α V_1 + β V_2` turns the director by
//! `θ × V_n = −α V_2 + β V_1`). Five unknowns per node, local order `[u_x, u_y, u_z, α, β]`.
//!
//! Strains: the covariant components `ε̃_ij = ½ (g_i · u_,j + g_j · u_,i)` with
//! `g_i = ∂X/∂r_i`; `ε̃_tt` is dropped (plane stress through the thickness). The in-plane
//! components are taken from the displacement interpolation. The transverse shear components
//! are interpolated from the tying points A (0, 1), C (0, −1) and B (−1, 0), D (1, 0):
//!
//! ```text
//! ε̃_rt = ½ (1 + s) ε̃_rt^A + ½ (1 − s) ε̃_rt^C,     ε̃_st = ½ (1 + r) ε̃_st^D + ½ (1 − r) ε̃_st^B
//! ```
//!
//! which removes transverse shear locking (the Kirchhoff limit `γ → 0` no longer constrains the
//! bilinear bending field). The covariant strains are turned into a local Cartesian frame
//! `(e_1, e_2, e_3)`, `e_3` along `g_t`, by `ε_ab = ε̃_ij (g^i · e_a)(g^j · e_b)` with the
//! contravariant base `g^i` (rows of `J⁻¹`, `J = [g_r g_s g_t]`), and the stresses follow from
//! the plane-stress law with `σ_33 = 0` and the shear correction `k` on the transverse shear
//! (5/6). Stiffness `K = ∫ Bᵀ D B det J dr ds dt` by 2 × 2 × 2 Gauss points.

use nalgebra::{Matrix3, SMatrix, Vector3};

/// Unknowns per node: three translations and two rotations.
pub const NODE_DOFS: usize = 5;
/// Unknowns of one element.
pub const ELEMENT_DOFS: usize = 4 * NODE_DOFS;

/// Natural coordinates of the nodes.
const NODE_RS: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

/// Linear elastic isotropic material of the shell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShellMaterial {
    /// Young's modulus `E` (Pa), > 0.
    pub young_modulus: f64,
    /// Poisson's ratio `ν`, in `(−1, 0.5]` (plane stress: 0.5 is the incompressible limit).
    pub poisson_ratio: f64,
    /// Shear correction `k` of the transverse shear (5/6 for a homogeneous section).
    pub shear_correction: f64,
}

impl ShellMaterial {
    /// The plane-stress constitutive matrix on `(ε11, ε22, γ12, γ13, γ23)`.
    pub(crate) fn d_matrix(&self) -> SMatrix<f64, 5, 5> {
        let (e, nu) = (self.young_modulus, self.poisson_ratio);
        let c = e / (1.0 - nu * nu);
        let g = 0.5 * e / (1.0 + nu);
        let mut d = SMatrix::<f64, 5, 5>::zeros();
        d[(0, 0)] = c;
        d[(1, 1)] = c;
        d[(0, 1)] = c * nu;
        d[(1, 0)] = c * nu;
        d[(2, 2)] = g;
        d[(3, 3)] = self.shear_correction * g;
        d[(4, 4)] = self.shear_correction * g;
        d
    }
}

/// The reference geometry of one element: nodal points, nodal triads `(V_1, V_2, V_n)`, and
/// the thickness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mitc4Geometry {
    pub x: [Vector3<f64>; 4],
    pub v1: [Vector3<f64>; 4],
    pub v2: [Vector3<f64>; 4],
    pub vn: [Vector3<f64>; 4],
    pub thickness: f64,
}

/// Shape functions and their `r`, `s` derivatives.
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

type Row = SMatrix<f64, 1, ELEMENT_DOFS>;

impl Mitc4Geometry {
    /// Covariant base `[g_r, g_s, g_t]` at `(r, s, t)`.
    fn base(&self, r: f64, s: f64, t: f64) -> [Vector3<f64>; 3] {
        let (h, hr, hs) = shape(r, s);
        let half_a = 0.5 * self.thickness;
        let mut g = [Vector3::zeros(); 3];
        for a in 0..4 {
            let p = self.x[a] + t * half_a * self.vn[a];
            g[0] += hr[a] * p;
            g[1] += hs[a] * p;
            g[2] += h[a] * half_a * self.vn[a];
        }
        g
    }

    /// `[u_,r, u_,s, u_,t]` as 3 × 20 maps of the element unknowns.
    fn displacement_gradient(&self, r: f64, s: f64, t: f64) -> [SMatrix<f64, 3, ELEMENT_DOFS>; 3] {
        let (h, hr, hs) = shape(r, s);
        let half_a = 0.5 * self.thickness;
        let mut du = [SMatrix::<f64, 3, ELEMENT_DOFS>::zeros(); 3];
        for a in 0..4 {
            let c = NODE_DOFS * a;
            let (alpha, beta) = (-self.v2[a], self.v1[a]);
            for (d, (w_u, w_rot)) in [
                (hr[a], hr[a] * t * half_a),
                (hs[a], hs[a] * t * half_a),
                (0.0, h[a] * half_a),
            ]
            .into_iter()
            .enumerate()
            {
                for k in 0..3 {
                    du[d][(k, c + k)] = w_u;
                    du[d][(k, c + 3)] = w_rot * alpha[k];
                    du[d][(k, c + 4)] = w_rot * beta[k];
                }
            }
        }
        du
    }

    /// Covariant strains `[ε̃_rr, ε̃_ss, ε̃_rs, ε̃_rt, ε̃_st]` (tensor components) from the
    /// displacement interpolation, as rows over the element unknowns.
    fn covariant_strains(&self, r: f64, s: f64, t: f64) -> [Row; 5] {
        let g = self.base(r, s, t);
        let du = self.displacement_gradient(r, s, t);
        let gu = |i: usize, j: usize| -> Row { g[i].transpose() * du[j] };
        [
            gu(0, 0),
            gu(1, 1),
            0.5 * (gu(0, 1) + gu(1, 0)),
            0.5 * (gu(0, 2) + gu(2, 0)),
            0.5 * (gu(1, 2) + gu(2, 1)),
        ]
    }

    /// The 5 × 20 strain-displacement matrix on `(ε11, ε22, γ12, γ13, γ23)` at `(r, s, t)`,
    /// with the MITC4 shear, and `det J`.
    pub fn b_matrix(&self, r: f64, s: f64, t: f64) -> (SMatrix<f64, 5, ELEMENT_DOFS>, f64) {
        let mut e = self.covariant_strains(r, s, t);
        // Assumed transverse shear from the tying points at the same t.
        let ea = self.covariant_strains(0.0, 1.0, t)[3];
        let ec = self.covariant_strains(0.0, -1.0, t)[3];
        let eb = self.covariant_strains(-1.0, 0.0, t)[4];
        let ed = self.covariant_strains(1.0, 0.0, t)[4];
        e[3] = 0.5 * (1.0 + s) * ea + 0.5 * (1.0 - s) * ec;
        e[4] = 0.5 * (1.0 + r) * ed + 0.5 * (1.0 - r) * eb;

        let (transform, det) = self.strain_transform(r, s, t);
        let mut cov = SMatrix::<f64, 5, ELEMENT_DOFS>::zeros();
        for (k, row) in e.iter().enumerate() {
            cov.set_row(k, row);
        }
        (transform * cov, det)
    }

    /// The map `T` from the covariant strains `[ε̃_rr, ε̃_ss, ε̃_rs, ε̃_rt, ε̃_st]` (tensor
    /// components) to `(ε11, ε22, γ12, γ13, γ23)` in the local Cartesian frame at `(r, s, t)`
    /// of the reference geometry, and `det J`.
    pub fn strain_transform(&self, r: f64, s: f64, t: f64) -> (SMatrix<f64, 5, 5>, f64) {
        let g = self.base(r, s, t);
        let j = Matrix3::from_columns(&g);
        let det = j.determinant();
        let inv = j.try_inverse().expect("a valid element has det J > 0");
        // Local Cartesian frame: e3 along the director, e1 ⟂ g_s.
        let e3 = g[2].normalize();
        let e1 = g[1].cross(&e3).normalize();
        let e2 = e3.cross(&e1);
        let frame = [e1, e2, e3];
        // c[i][a] = g^i · e_a, g^i the rows of J⁻¹.
        let mut c = [[0.0; 3]; 3];
        for (i, ci) in c.iter_mut().enumerate() {
            let gi = inv.row(i).transpose();
            for (a, cia) in ci.iter_mut().enumerate() {
                *cia = gi.dot(&frame[a]);
            }
        }
        // ε_ab = Σ ε̃_ij c_ia c_jb over the symmetric covariant tensor (ε̃_tt = 0).
        let cart = |a: usize, b: usize| -> [f64; 5] {
            [
                c[0][a] * c[0][b],
                c[1][a] * c[1][b],
                c[0][a] * c[1][b] + c[1][a] * c[0][b],
                c[0][a] * c[2][b] + c[2][a] * c[0][b],
                c[1][a] * c[2][b] + c[2][a] * c[1][b],
            ]
        };
        let rows = [
            (cart(0, 0), 1.0),
            (cart(1, 1), 1.0),
            (cart(0, 1), 2.0),
            (cart(0, 2), 2.0),
            (cart(1, 2), 2.0),
        ];
        let mut transform = SMatrix::<f64, 5, 5>::zeros();
        for (k, (row, factor)) in rows.iter().enumerate() {
            for m in 0..5 {
                transform[(k, m)] = factor * row[m];
            }
        }
        (transform, det)
    }

    /// The element stiffness `K = ∫ Bᵀ D B det J` (2 × 2 × 2 Gauss).
    pub fn stiffness(&self, material: &ShellMaterial) -> SMatrix<f64, ELEMENT_DOFS, ELEMENT_DOFS> {
        let d = material.d_matrix();
        let g = 1.0 / 3.0_f64.sqrt();
        let mut k = SMatrix::<f64, ELEMENT_DOFS, ELEMENT_DOFS>::zeros();
        for &r in &[-g, g] {
            for &s in &[-g, g] {
                for &t in &[-g, g] {
                    let (b, det) = self.b_matrix(r, s, t);
                    k += b.transpose() * (d * b) * det;
                }
            }
        }
        k
    }

    /// Consistent nodal forces of a load `q` per unit mid-surface area (N/m²), 2 × 2 Gauss.
    pub fn surface_load(&self, q: Vector3<f64>) -> [Vector3<f64>; 4] {
        let g = 1.0 / 3.0_f64.sqrt();
        let mut f = [Vector3::zeros(); 4];
        for &r in &[-g, g] {
            for &s in &[-g, g] {
                let (h, _, _) = shape(r, s);
                let base = self.base(r, s, 0.0);
                let da = base[0].cross(&base[1]).norm();
                for a in 0..4 {
                    f[a] += h[a] * da * q;
                }
            }
        }
        f
    }
}
