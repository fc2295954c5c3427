//! The nonlinear shell's material laws at a point (St. Venant-Kirchhoff and plane-stress
//! neo-Hookean), used by the element (`nonlinear.rs`) and chosen on the structure (`model.rs`);
//! a file of its own so that both import it without a cycle. docs/physics.md §7.

use super::mitc4::ShellMaterial;
use nalgebra::SMatrix;

/// The material law of the nonlinear shell at a point, on the local Cartesian Green-Lagrange
/// strains `ε = (E_11, E_22, 2E_12, 2E_13, 2E_23)`.
///
/// - `SaintVenantKirchhoff`: `W = ½ εᵀ D ε` with the plane-stress `D` of the structure's
///   [`ShellMaterial`].
/// - `NeoHookean`: the incompressible neo-Hookean solid in plane stress (σ₃₃ = 0 fixes the
///   thickness stretch `λ₃² = 1/det C`, `C = I + 2E` the in-plane 2 × 2 Cauchy-Green tensor),
///   `W = μ/2 (C_11 + C_22 + 1/det C − 2)`, plus the transverse shear `½ k μ (γ_13² + γ_23²)`
///   (linear, with the material's shear correction `k`): the ring's section law (structure/
///   section.rs) in two dimensions. With `J = det C`,
///   `S_11 = μ (1 − C_22/J²)`, `S_22 = μ (1 − C_11/J²)`, `S_12 = μ C_12/J²`, and its exact
///   tangent; at small strain it is the plane-stress law with `E = 3μ`, `ν = 0.5`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShellLaw {
    SaintVenantKirchhoff,
    NeoHookean { shear_modulus: f64 },
}

impl ShellLaw {
    /// Energy density, stress `∂W/∂ε` and tangent `∂²W/∂ε²`; a NaN energy where `det C ≤ 0`.
    pub(crate) fn evaluate(
        &self,
        material: &ShellMaterial,
        eps: &SMatrix<f64, 5, 1>,
    ) -> (f64, SMatrix<f64, 5, 1>, SMatrix<f64, 5, 5>) {
        match *self {
            Self::SaintVenantKirchhoff => {
                let d = material.d_matrix();
                let sigma = d * eps;
                (0.5 * eps.dot(&sigma), sigma, d)
            }
            Self::NeoHookean { shear_modulus: mu } => {
                let (c11, c22, c12) = (1.0 + 2.0 * eps[0], 1.0 + 2.0 * eps[1], eps[2]);
                let j = c11 * c22 - c12 * c12;
                let ks = material.shear_correction * mu;
                let mut sigma = SMatrix::<f64, 5, 1>::zeros();
                let mut d = SMatrix::<f64, 5, 5>::zeros();
                if j.is_nan() || j <= 0.0 {
                    return (f64::NAN, sigma, d);
                }
                let (j2, j3) = (j * j, j * j * j);
                let w = 0.5 * mu * (c11 + c22 + 1.0 / j - 2.0)
                    + 0.5 * ks * (eps[3] * eps[3] + eps[4] * eps[4]);
                sigma[0] = mu * (1.0 - c22 / j2);
                sigma[1] = mu * (1.0 - c11 / j2);
                sigma[2] = mu * c12 / j2;
                sigma[3] = ks * eps[3];
                sigma[4] = ks * eps[4];
                d[(0, 0)] = 4.0 * mu * c22 * c22 / j3;
                d[(1, 1)] = 4.0 * mu * c11 * c11 / j3;
                d[(0, 1)] = -mu * (2.0 / j2 - 4.0 * c11 * c22 / j3);
                d[(0, 2)] = -4.0 * mu * c22 * c12 / j3;
                d[(1, 2)] = -4.0 * mu * c11 * c12 / j3;
                d[(2, 2)] = mu * (1.0 / j2 + 4.0 * c12 * c12 / j3);
                d[(1, 0)] = d[(0, 1)];
                d[(2, 0)] = d[(0, 2)];
                d[(2, 1)] = d[(1, 2)];
                d[(3, 3)] = ks;
                d[(4, 4)] = ks;
                (w, sigma, d)
            }
        }
    }
}
