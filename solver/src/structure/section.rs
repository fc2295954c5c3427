//! Wall material and section law of the ring beam.
//!
//! Section strains (Reissner 2D, per unit reference length of the mid-line):
//! `ε` axial strain, `γ` shear strain, `κ` change of curvature (1/m), positive when the ring
//! bends more strongly about the centre (curvature of the counter-clockwise mid-line
//! increases). Section forces are the work conjugates `N = ∂Ψ/∂ε` (N, tension positive),
//! `Q = ∂Ψ/∂γ` (N), `M = ∂Ψ/∂κ` (N m), all for the slice of axial width `w_eff`.
//!
//! Linear law (plane strain along the cylinder axis): `E' = E/(1−ν²)`, `G = E/(2(1+ν))`,
//! `Ψ = w [½ E'h ε² + ½ k_s G h γ² + ½ E'h³/12 κ²]`, `k_s` the shear correction (5/6).
//!
//! Neo-Hookean law through the thickness. A fibre at distance `z` from the mid-line along the
//! inward section normal has reference length `(1 − z κ₀) ds` (κ₀ = 1/R_m the reference
//! curvature of the smooth ring) and current length `(1 + ε − z(κ₀ + κ)) ds`, so its stretch is
//! `λ(z) = (1 + ε − z(κ₀ + κ)) / (1 − z κ₀)`. In plane strain (axial stretch 1) and
//! incompressible (thickness stretch 1/λ) the neo-Hookean energy per reference volume is
//! `W(λ) = (μ/2)(λ² + λ⁻² − 2) = (μ/2)(λ − 1/λ)²`, nominal stress `S = W' = μ(λ − λ⁻³)`,
//! `S' = μ(1 + 3λ⁻⁴)` (small-strain modulus `S'(1) = 4μ = E/(1−ν²)` at `ν = ½, E = 3μ`).
//! Then `Ψ = w [∫ W(λ(z)) (1 − zκ₀) dz + ½ k_s μ h γ²]`, so
//! `N = w ∫ S dz`, `M = −w ∫ S z dz`, `∂N/∂ε = w ∫ S'/(1−zκ₀) dz`,
//! `∂N/∂κ = ∂M/∂ε = −w ∫ S' z/(1−zκ₀) dz`, `∂M/∂κ = w ∫ S' z²/(1−zκ₀) dz`,
//! integrated with Gauss-Legendre points over `z ∈ [−h/2, h/2]`. Shear stays linear (the
//! Reissner shear strain is small in a thin wall). The inner (chamber) surface is `z = +h/2`.
//!
//! Yeoh (optional): the same integration with `W = C₁₀ J + C₂₀ J²`, `J = I₁ − 3 = (λ − 1/λ)²`
//! (neo-Hookean is `C₁₀ = μ/2, C₂₀ = 0`; small-strain μ = 2C₁₀). EcoFlex 00-30 fit:
//! C₁₀ ≈ 7.2 kPa, C₂₀ ≈ 0.35 kPa (docs/physics-data.md).
//!
//! Kelvin-Voigt damping: section viscous forces `σ_v = τ C₀ ė`, `C₀` the small-strain section
//! stiffness and `τ = η / E` (η the Kelvin-Voigt viscosity of the material, Pa s; E its
//! small-strain Young's modulus, `3μ` for neo-Hookean). In 1D this is `σ = E ε + η ε̇`.

use crate::common::gauss_legendre;
use crate::common::robot;

/// Constitutive model of the wall material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaterialModel {
    /// Small-strain linear elasticity.
    LinearElastic {
        /// Young's modulus E (Pa).
        youngs_modulus: f64,
        /// Poisson's ratio ν (−), in (−1, 0.5).
        poisson_ratio: f64,
    },
    /// Incompressible neo-Hookean in plane strain, integrated through the thickness.
    NeoHookean {
        /// Shear modulus μ (Pa).
        shear_modulus: f64,
    },
    /// Incompressible Yeoh `W = C₁₀(I₁ − 3) + C₂₀(I₁ − 3)²` in plane strain, integrated through
    /// the thickness (neo-Hookean is `C₁₀ = μ/2, C₂₀ = 0`).
    Yeoh {
        /// C₁₀ (Pa).
        c10: f64,
        /// C₂₀ (Pa).
        c20: f64,
    },
}

/// Wall material: constitutive model, density and Kelvin-Voigt viscosity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallMaterial {
    pub model: MaterialModel,
    /// Density ρ_s (kg/m³).
    pub density: f64,
    /// Kelvin-Voigt viscosity η (Pa s), ≥ 0.
    pub viscosity: f64,
}

impl WallMaterial {
    /// EcoFlex 00-30 (docs/physics-data.md): neo-Hookean μ = 16 kPa, 1070 kg/m³, η = 500 Pa s.
    pub fn ecoflex_00_30() -> Self {
        Self {
            model: MaterialModel::NeoHookean {
                shear_modulus: robot::ECOFLEX_SHEAR_MODULUS,
            },
            density: robot::ECOFLEX_DENSITY,
            viscosity: robot::ECOFLEX_VISCOSITY,
        }
    }

    /// Small-strain Young's modulus E (Pa) (3μ for the incompressible neo-Hookean).
    pub fn small_strain_youngs_modulus(&self) -> f64 {
        match self.model {
            MaterialModel::LinearElastic { youngs_modulus, .. } => youngs_modulus,
            MaterialModel::NeoHookean { shear_modulus } => 3.0 * shear_modulus,
            MaterialModel::Yeoh { c10, .. } => 6.0 * c10,
        }
    }

    /// Plane-strain modulus E' = E/(1−ν²) (Pa) and shear modulus G (Pa) at small strain.
    pub fn plane_strain_moduli(&self) -> (f64, f64) {
        match self.model {
            MaterialModel::LinearElastic {
                youngs_modulus: e,
                poisson_ratio: nu,
            } => (e / (1.0 - nu * nu), e / (2.0 * (1.0 + nu))),
            MaterialModel::NeoHookean { shear_modulus } => (4.0 * shear_modulus, shear_modulus),
            MaterialModel::Yeoh { c10, .. } => (8.0 * c10, 2.0 * c10),
        }
    }
}

/// Geometry of the wall section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallSection {
    /// Wall thickness h (m).
    pub thickness: f64,
    /// Effective axial width w_eff of the slice the ring stands for (m).
    pub width: f64,
    /// Shear correction factor k_s (−), 5/6 for a rectangle.
    pub shear_correction: f64,
    /// Gauss-Legendre points through the thickness for the neo-Hookean law (1..=16).
    pub thickness_points: usize,
}

impl WallSection {
    /// A section of thickness `h`, width `w`, k_s = 5/6, 8 thickness points.
    pub fn new(thickness: f64, width: f64) -> Self {
        Self {
            thickness,
            width,
            shear_correction: robot::SHEAR_CORRECTION,
            thickness_points: 8,
        }
    }
}

/// Small-strain section stiffnesses of the slice: `(EA, k_s G A, EI)` with A = h w, I = h³w/12.
pub fn small_strain_section_stiffness(material: &WallMaterial, section: &WallSection) -> [f64; 3] {
    let (e_ps, g) = material.plane_strain_moduli();
    let (h, w) = (section.thickness, section.width);
    [
        e_ps * h * w,
        section.shear_correction * g * h * w,
        e_ps * h.powi(3) / 12.0 * w,
    ]
}

/// Response of the section law at one strain state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionResponse {
    /// Energy per unit reference length (J/m).
    pub energy: f64,
    /// Section forces `[N, Q, M]`.
    pub stress: [f64; 3],
    /// `∂[N, Q, M]/∂[ε, γ, κ]`.
    pub tangent: [[f64; 3]; 3],
}

/// The section law of one element (material, section and reference curvature fixed).
#[derive(Debug, Clone, PartialEq)]
pub struct SectionLaw {
    material: WallMaterial,
    section: WallSection,
    reference_curvature: f64,
    gauss_points: Vec<(f64, f64)>,
    small_strain: [f64; 3],
}

impl SectionLaw {
    /// Section law for `material`, `section` and reference curvature κ₀ (1/m).
    pub fn new(material: WallMaterial, section: WallSection, reference_curvature: f64) -> Self {
        assert!(
            (1..=16).contains(&section.thickness_points),
            "thickness_points must be in 1..=16"
        );
        let h = section.thickness;
        let gauss_points = gauss_legendre(section.thickness_points)
            .into_iter()
            .map(|(x, w)| (0.5 * h * x, 0.5 * h * w))
            .collect();
        Self {
            small_strain: small_strain_section_stiffness(&material, &section),
            material,
            section,
            reference_curvature,
            gauss_points,
        }
    }

    /// Small-strain section stiffnesses `(EA, k_s G A, EI)`.
    pub fn small_strain_stiffness(&self) -> [f64; 3] {
        self.small_strain
    }

    /// Kelvin-Voigt relaxation time τ = η/E (s).
    pub fn relaxation_time(&self) -> f64 {
        self.material.viscosity / self.material.small_strain_youngs_modulus()
    }

    /// Energy, section forces and tangent at strains `[ε, γ, κ]`; `Err(stretch)` if a fibre
    /// stretch is not positive.
    pub fn evaluate(&self, strain: [f64; 3]) -> Result<SectionResponse, f64> {
        self.respond::<true, true>(strain)
    }

    /// The section forces `[N, Q, M]` alone at strains `[ε, γ, κ]`: [`Self::evaluate`]'s
    /// `stress`, bitwise, without the energy and the tangent (a residual-only pass, the
    /// bulk of a simplified Newton's work). `Err(stretch)` as there.
    pub fn stress(&self, strain: [f64; 3]) -> Result<[f64; 3], f64> {
        Ok(self.respond::<false, false>(strain)?.stress)
    }

    /// The energy per unit reference length alone at strains `[ε, γ, κ]`: [`Self::evaluate`]'s
    /// `energy`, bitwise, without the tangent (the ledger's elastic energy, once per accepted
    /// step). `Err(stretch)` as there.
    pub fn energy(&self, strain: [f64; 3]) -> Result<f64, f64> {
        Ok(self.respond::<true, false>(strain)?.energy)
    }

    /// The stress and the energy per unit reference length from one pass: bitwise
    /// [`Self::stress`] and [`Self::energy`].
    pub fn stress_and_energy(&self, strain: [f64; 3]) -> Result<([f64; 3], f64), f64> {
        let response = self.respond::<true, false>(strain)?;
        Ok((response.stress, response.energy))
    }

    /// The section response with the energy (`ENERGY`) and the tangent (`TANGENT`) computed
    /// only when asked for (zero otherwise); the stress always. Each output is bitwise the
    /// same whichever others are computed: the flags only drop operations.
    fn respond<const ENERGY: bool, const TANGENT: bool>(
        &self,
        strain: [f64; 3],
    ) -> Result<SectionResponse, f64> {
        let [eps, gam, kap] = strain;
        match self.material.model {
            MaterialModel::LinearElastic { .. } => {
                let [ea, gas, ei] = self.small_strain;
                Ok(SectionResponse {
                    energy: 0.5 * (ea * eps * eps + gas * gam * gam + ei * kap * kap),
                    stress: [ea * eps, gas * gam, ei * kap],
                    tangent: [[ea, 0.0, 0.0], [0.0, gas, 0.0], [0.0, 0.0, ei]],
                })
            }
            MaterialModel::NeoHookean { shear_modulus: mu } => {
                self.fibres::<ENERGY, TANGENT>(strain, 0.5 * mu, 0.0)
            }
            MaterialModel::Yeoh { c10, c20 } => self.fibres::<ENERGY, TANGENT>(strain, c10, c20),
        }
    }

    /// Through-thickness integration of the plane-strain incompressible Yeoh fibre law, with
    /// `J = I₁ − 3 = (λ − 1/λ)²`, `W = C₁₀ J + C₂₀ J²`, `S = W'(J) J'(λ)`,
    /// `S' = W''(J) J'² + W'(J) J''`, `J' = 2(λ − λ⁻¹)(1 + λ⁻²)`,
    /// `J'' = 2[(1 + λ⁻²)² − 2(λ − λ⁻¹)λ⁻³]`; the energy and the tangent only with their flags.
    fn fibres<const ENERGY: bool, const TANGENT: bool>(
        &self,
        strain: [f64; 3],
        c10: f64,
        c20: f64,
    ) -> Result<SectionResponse, f64> {
        let [eps, gam, kap] = strain;
        let w = self.section.width;
        let k0 = self.reference_curvature;
        let gas = self.small_strain[1];
        let (mut energy, mut n, mut m) = (0.0, 0.0, 0.0);
        let (mut c_ee, mut c_ek, mut c_kk) = (0.0, 0.0, 0.0);
        for &(z, wz) in &self.gauss_points {
            let j = 1.0 - z * k0;
            let lambda = (1.0 + eps - z * (k0 + kap)) / j;
            if lambda <= 0.0 || !lambda.is_finite() {
                return Err(lambda);
            }
            let inv = 1.0 / lambda;
            let stretch_gap = lambda - inv;
            let invariant = stretch_gap * stretch_gap;
            let d_invariant = 2.0 * stretch_gap * (1.0 + inv * inv);
            let dw = c10 + 2.0 * c20 * invariant;
            let s = dw * d_invariant;
            if ENERGY {
                energy += wz * (c10 * invariant + c20 * invariant * invariant) * j;
            }
            n += wz * s;
            m -= wz * s * z;
            if TANGENT {
                let dd_invariant =
                    2.0 * ((1.0 + inv * inv).powi(2) - 2.0 * stretch_gap * inv.powi(3));
                let ds = 2.0 * c20 * d_invariant * d_invariant + dw * dd_invariant;
                c_ee += wz * ds / j;
                c_ek -= wz * ds * z / j;
                c_kk += wz * ds * z * z / j;
            }
        }
        Ok(SectionResponse {
            energy: w * energy + 0.5 * gas * gam * gam,
            stress: [w * n, gas * gam, w * m],
            tangent: [
                [w * c_ee, 0.0, w * c_ek],
                [0.0, gas, 0.0],
                [w * c_ek, 0.0, w * c_kk],
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in 1..=10 {
            let points = gauss_legendre(n);
            for degree in 0..(2 * n) {
                let numeric: f64 = points.iter().map(|(x, w)| w * x.powi(degree as i32)).sum();
                let exact = if degree % 2 == 0 {
                    2.0 / (degree as f64 + 1.0)
                } else {
                    0.0
                };
                assert!(
                    (numeric - exact).abs() < 1e-13,
                    "n {n} degree {degree}: {numeric}"
                );
            }
        }
    }

    #[test]
    fn yeoh_section_matches_finite_differences_and_reduces_to_neo_hookean() {
        let section = WallSection::new(5e-3, 0.03);
        let material = |model| WallMaterial {
            model,
            density: 1070.0,
            viscosity: 0.0,
        };
        let yeoh = SectionLaw::new(
            material(MaterialModel::Yeoh {
                c10: 7.2e3,
                c20: 0.35e3,
            }),
            section,
            1.0 / 0.0375,
        );
        let strain = [0.3, 0.01, -80.0];
        let r = yeoh.evaluate(strain).unwrap();
        for k in 0..3 {
            let step = [1e-6, 1e-6, 1e-4][k];
            let (mut plus, mut minus) = (strain, strain);
            plus[k] += step;
            minus[k] -= step;
            let (rp, rm) = (yeoh.evaluate(plus).unwrap(), yeoh.evaluate(minus).unwrap());
            let fd = (rp.energy - rm.energy) / (2.0 * step);
            assert!(
                (fd - r.stress[k]).abs() <= 1e-7 * r.stress[k].abs().max(1e-3),
                "stress {k}"
            );
            for i in 0..3 {
                let fd = (rp.stress[i] - rm.stress[i]) / (2.0 * step);
                let scale = r.tangent[i][i].abs().max(r.tangent[k][k].abs());
                assert!(
                    (fd - r.tangent[i][k]).abs() <= 1e-6 * scale,
                    "tangent {i}{k}"
                );
            }
        }
        let as_yeoh = SectionLaw::new(
            material(MaterialModel::Yeoh { c10: 8e3, c20: 0.0 }),
            section,
            1.0 / 0.0375,
        );
        let neo = SectionLaw::new(
            material(MaterialModel::NeoHookean {
                shear_modulus: 16e3,
            }),
            section,
            1.0 / 0.0375,
        );
        let (a, b) = (
            as_yeoh.evaluate(strain).unwrap(),
            neo.evaluate(strain).unwrap(),
        );
        assert!((a.energy - b.energy).abs() < 1e-12 * b.energy.abs());
        assert!((a.stress[2] - b.stress[2]).abs() < 1e-12 * b.stress[2].abs());
    }

    fn neo_hookean_law() -> SectionLaw {
        let material = WallMaterial::ecoflex_00_30();
        SectionLaw::new(material, WallSection::new(5e-3, 0.03), 1.0 / 0.0375)
    }

    #[test]
    fn neo_hookean_section_stress_and_tangent_match_finite_differences() {
        let law = neo_hookean_law();
        let strain = [0.05, 0.02, -30.0];
        let r = law.evaluate(strain).unwrap();
        for k in 0..3 {
            let step = [1e-6, 1e-6, 1e-4][k];
            let mut plus = strain;
            let mut minus = strain;
            plus[k] += step;
            minus[k] -= step;
            let (rp, rm) = (law.evaluate(plus).unwrap(), law.evaluate(minus).unwrap());
            let fd_stress = (rp.energy - rm.energy) / (2.0 * step);
            assert!(
                (fd_stress - r.stress[k]).abs() <= 1e-7 * r.stress[k].abs().max(1e-3),
                "stress {k}: fd {fd_stress} analytic {}",
                r.stress[k]
            );
            for i in 0..3 {
                let fd = (rp.stress[i] - rm.stress[i]) / (2.0 * step);
                let scale = r.tangent[i][i].abs().max(r.tangent[k][k].abs());
                assert!(
                    (fd - r.tangent[i][k]).abs() <= 1e-6 * scale,
                    "tangent {i}{k}"
                );
            }
        }
    }

    #[test]
    fn neo_hookean_small_strain_limit_is_the_curved_linear_section() {
        // At zero strain: N = M = 0, ∂N/∂ε = 4μ w ∫dz/(1 − zκ₀), which for a straight section
        // (κ₀ = 0) is exactly E'h w with E' = 4μ.
        let material = WallMaterial::ecoflex_00_30();
        let section = WallSection::new(5e-3, 0.03);
        let straight = SectionLaw::new(material, section, 0.0);
        let r = straight.evaluate([0.0; 3]).unwrap();
        let [ea, _, ei] = small_strain_section_stiffness(&material, &section);
        assert!(r.stress.iter().all(|s| s.abs() < 1e-15));
        assert!((r.tangent[0][0] / ea - 1.0).abs() < 1e-14);
        assert!((r.tangent[2][2] / ei - 1.0).abs() < 1e-14);
        assert!(r.tangent[0][2].abs() < 1e-12 * ea * 5e-3);
        // With κ₀ h = 0.133 the curved-beam coupling appears: ∂N/∂κ = −w∫4μ z/(1−zκ₀) ≠ 0.
        let curved = neo_hookean_law().evaluate([0.0; 3]).unwrap();
        assert!(curved.tangent[0][2] < 0.0);
        assert!((curved.tangent[0][0] / ea - 1.0).abs() < 2e-3);
    }

    #[test]
    fn stress_alone_is_bitwise_the_stress_of_the_full_evaluation() {
        // The residual-only path (`stress`) and the energy alone (`energy`) must give exactly
        // what `evaluate` gives, for every law, across stretched, compressed and bent states,
        // and refuse the same states.
        let eco = WallMaterial::ecoflex_00_30();
        let models = [
            eco.model,
            MaterialModel::Yeoh {
                c10: 8e3,
                c20: 1.5e3,
            },
            MaterialModel::LinearElastic {
                youngs_modulus: 48e3,
                poisson_ratio: 0.45,
            },
        ];
        for model in models {
            let material = WallMaterial { model, ..eco };
            let law = SectionLaw::new(material, WallSection::new(5e-3, 0.03), 1.0 / 0.0375);
            for eps in [-0.3, -0.05, 0.0, 0.02, 0.4] {
                for gam in [-0.1, 0.0, 0.03] {
                    for kap in [-150.0, -30.0, 0.0, 12.0, 200.0] {
                        let strain = [eps, gam, kap];
                        match (law.evaluate(strain), law.stress(strain)) {
                            (Ok(full), Ok(alone)) => assert_eq!(
                                full.stress.map(f64::to_bits),
                                alone.map(f64::to_bits),
                                "{model:?} at {strain:?}"
                            ),
                            (Err(a), Err(b)) => assert_eq!(a.to_bits(), b.to_bits()),
                            (a, b) => panic!("{model:?} at {strain:?}: {a:?} against {b:?}"),
                        }
                        match (law.evaluate(strain), law.energy(strain)) {
                            (Ok(full), Ok(alone)) => assert_eq!(
                                full.energy.to_bits(),
                                alone.to_bits(),
                                "energy, {model:?} at {strain:?}"
                            ),
                            (Err(a), Err(b)) => assert_eq!(a.to_bits(), b.to_bits()),
                            (a, b) => panic!("{model:?} at {strain:?}: {a:?} against {b:?}"),
                        }
                    }
                }
            }
        }
        // A refused state is among those checked.
        assert!(neo_hookean_law().stress([0.0, 0.0, -1000.0]).is_err());
    }

    #[test]
    fn fibre_through_zero_is_refused() {
        let law = neo_hookean_law();
        // Outer fibre z = −h/2: λ = (1 + h/2 (κ₀ + κ)) / (1 + h κ₀/2) -> 0 for κ ≈ −2/h − κ₀.
        assert!(law.evaluate([0.0, 0.0, -1000.0]).is_err());
    }
}
