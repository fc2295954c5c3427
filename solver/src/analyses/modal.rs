//! Linearised stability and vibration of the ring about an equilibrium.
//!
//! Natural frequencies: the generalised eigenproblem `K φ = ω² M φ` with the lumped mass
//! (`ring::lumped_masses`), solved densely as the symmetric `M^{-1/2} K M^{-1/2}` (nalgebra);
//! the three rigid-body modes give `ω ≈ 0` and come first. In water
//! ([`natural_modes_in_water`]) the mass is `M + M_a` with the water's modal added mass
//! (`structure::added_mass`), dense: `L⁻¹ K L⁻ᵀ` with the Cholesky factor `M + M_a = L Lᵀ`.
//!
//! Buckling under a uniform follower pressure: along the fundamental (uniformly contracted)
//! path of a perfect ring under external pressure `p_ext = −p`, the tangent
//! `K_T(p) = K_int + K_pressure` (symmetric, since the follower pressure on a closed ring is
//! conservative with potential `−p w A`) loses positive definiteness at the critical pressure.
//! The rigid-body modes (exact zero modes at every equilibrium) are shifted away: the
//! stability matrix is `P K_T P + s (I − P)`, `P` the orthogonal projector off the current rigid
//! modes (translations and the infinitesimal rotation `(−y, x, 1)`), `s > 0` the largest
//! diagonal entry. The critical pressure is the root of its smallest eigenvalue, found by
//! bisection (the sign of the smallest eigenvalue is invariant to the units of the unknowns by
//! Sylvester's law of inertia). No imperfection is needed.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::analyses::statics::{solve_static, StaticError, StaticLoads, StaticParams};
use crate::assembly::{assemble_dense_tangent, ElementKernel, KernelError};
use crate::structure::added_mass::AddedMass;
use crate::structure::area::SurfaceAreaKernel;
use crate::structure::beam::WallKernel;
use crate::structure::ring::RingModel;

/// Sorted `ω²` (rad²/s²) of the elastic ring about state `q` (all `3 n_nodes` modes).
pub fn squared_natural_frequencies(ring: &RingModel, q: &[f64]) -> Result<Vec<f64>, KernelError> {
    Ok(natural_modes(ring, q)?
        .into_iter()
        .map(|(w2, _)| w2)
        .collect())
}

/// Sorted `(ω², φ)` pairs of the elastic ring about `q`, `φ` mass-normalised (`φᵀ M φ = 1`).
pub fn natural_modes(ring: &RingModel, q: &[f64]) -> Result<Vec<(f64, Vec<f64>)>, KernelError> {
    let wall = WallKernel::elastic(ring);
    let k = assemble_dense_tangent(&[&wall], q)?;
    let masses = ring.lumped_masses();
    let inv_sqrt: Vec<f64> = (0..ring.n_dofs())
        .map(|d| {
            let m = masses[d / 3][if d % 3 == 2 { 1 } else { 0 }];
            1.0 / m.sqrt()
        })
        .collect();
    let n = ring.n_dofs();
    let a = DMatrix::from_fn(n, n, |i, j| {
        0.5 * (k[(i, j)] + k[(j, i)]) * inv_sqrt[i] * inv_sqrt[j]
    });
    let eigen = SymmetricEigen::new(a);
    let mut modes: Vec<(f64, Vec<f64>)> = (0..n)
        .map(|m| {
            let shape = (0..n)
                .map(|i| eigen.eigenvectors[(i, m)] * inv_sqrt[i])
                .collect();
            (eigen.eigenvalues[m], shape)
        })
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(modes)
}

/// Sorted `(ω², φ)` pairs of the elastic ring about `q` in water: `K φ = ω² (M + M_a) φ` with
/// the added mass `added_mass` of the ring's water, `φ` normalised to `φᵀ (M + M_a) φ = 1`.
pub fn natural_modes_in_water(
    ring: &RingModel,
    q: &[f64],
    added_mass: &AddedMass,
) -> Result<Vec<(f64, Vec<f64>)>, KernelError> {
    let wall = WallKernel::elastic(ring);
    let k = assemble_dense_tangent(&[&wall], q)?;
    let masses = ring.lumped_masses();
    let n = ring.n_dofs();
    let mut total = added_mass.dense_matrix();
    for d in 0..n {
        total[(d, d)] += masses[d / 3][if d % 3 == 2 { 1 } else { 0 }];
    }
    let l = total
        .cholesky()
        .expect("the lumped mass plus the added mass is positive definite")
        .l();
    let l_inv = l
        .clone()
        .try_inverse()
        .expect("a Cholesky factor with a positive diagonal is invertible");
    let symmetric = 0.5 * (&k + k.transpose());
    let a = &l_inv * symmetric * l_inv.transpose();
    let a = 0.5 * (&a + a.transpose());
    let eigen = SymmetricEigen::new(a);
    let shapes = l_inv.transpose() * &eigen.eigenvectors;
    let mut modes: Vec<(f64, Vec<f64>)> = (0..n)
        .map(|m| {
            (
                eigen.eigenvalues[m],
                shapes.column(m).iter().copied().collect(),
            )
        })
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(modes)
}

/// Parameters of the buckling search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BucklingParams {
    /// External pressure known to be stable (Pa), usually 0.
    pub stable_pressure: f64,
    /// External pressure known to be unstable (Pa).
    pub unstable_pressure: f64,
    /// Stop when the bracket is narrower than this fraction of its upper end.
    pub relative_tolerance: f64,
    pub max_bisections: usize,
    /// Surface the pressure acts on (signed offset along the inward normal, m).
    pub surface_offset: f64,
}

/// Result of the buckling search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BucklingInfo {
    /// Critical external pressure (Pa), the bracket midpoint.
    pub critical_pressure: f64,
    /// Final bracket (Pa).
    pub bracket: (f64, f64),
    pub bisections: usize,
}

/// Why the buckling search failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BucklingError {
    #[error(
        "static solve on the fundamental path failed at external pressure {pressure} Pa: {source}"
    )]
    Static { pressure: f64, source: StaticError },
    #[error("tangent evaluation failed: {0}")]
    Kernel(#[from] KernelError),
    #[error(
        "bracket does not bracket: smallest eigenvalue {stable_value:e} at {stable} Pa and \
         {unstable_value:e} at {unstable} Pa"
    )]
    NotBracketed {
        stable: f64,
        unstable: f64,
        stable_value: f64,
        unstable_value: f64,
    },
}

/// Smallest eigenvalue of the rigid-mode-shifted tangent at external pressure `pressure`.
pub fn smallest_stability_eigenvalue(
    ring: &RingModel,
    pressure: f64,
    surface_offset: f64,
) -> Result<f64, BucklingError> {
    let (q, k) = fundamental_tangent(ring, pressure, surface_offset)?;
    let q = &q;
    let n = ring.n_dofs();
    // Orthonormal basis of the current rigid modes.
    let mut rigid = DMatrix::<f64>::zeros(n, 3);
    for i in 0..ring.n_nodes() {
        rigid[(3 * i, 0)] = 1.0;
        rigid[(3 * i + 1, 1)] = 1.0;
        rigid[(3 * i, 2)] = -q[3 * i + 1];
        rigid[(3 * i + 1, 2)] = q[3 * i];
        rigid[(3 * i + 2, 2)] = 1.0;
    }
    let basis = rigid.qr().q();
    let projector = DMatrix::<f64>::identity(n, n) - &basis * basis.transpose();
    let shift = (0..n).map(|i| k[(i, i)].abs()).fold(0.0, f64::max);
    let symmetric = 0.5 * (&k + k.transpose());
    let a = &projector * symmetric * &projector + (&basis * basis.transpose()) * shift;
    let values = SymmetricEigen::new(a).eigenvalues;
    Ok(values.iter().copied().fold(f64::INFINITY, f64::min))
}

/// Whether the fundamental path is stable at external pressure `pressure` (see module docs).
pub fn is_stable(
    ring: &RingModel,
    pressure: f64,
    surface_offset: f64,
) -> Result<bool, BucklingError> {
    let (q, k) = fundamental_tangent(ring, pressure, surface_offset)?;
    let n_nodes = ring.n_nodes();
    let quarter = n_nodes / 4;
    // Tangential unknown of the node a quarter turn from node 0: the larger of |x|, |y| motion
    // under a rotation about the centre.
    let p = ring.node_position(&q, quarter);
    let tangential = if p[1].abs() > p[0].abs() {
        3 * quarter
    } else {
        3 * quarter + 1
    };
    let pinned = [0usize, 1usize, tangential];
    let kept: Vec<usize> = (0..ring.n_dofs()).filter(|d| !pinned.contains(d)).collect();
    let reduced = DMatrix::from_fn(kept.len(), kept.len(), |i, j| {
        0.5 * (k[(kept[i], kept[j])] + k[(kept[j], kept[i])])
    });
    Ok(reduced.cholesky().is_some())
}

fn fundamental_tangent(
    ring: &RingModel,
    pressure: f64,
    surface_offset: f64,
) -> Result<(Vec<f64>, DMatrix<f64>), BucklingError> {
    let loads = StaticLoads {
        chamber_pressure: -pressure,
        pressure_surface_offset: Some(surface_offset),
        ..Default::default()
    };
    let params = StaticParams {
        initial_steps: 1,
        max_step: 1.0,
        check_self_contact: false,
        ..Default::default()
    };
    let solution = solve_static(ring, &loads, params)
        .map_err(|source| BucklingError::Static { pressure, source })?;
    let wall = WallKernel::elastic(ring);
    let load = SurfaceAreaKernel {
        node_trig: None,
        ring,
        offset: surface_offset,
        scale: pressure * ring.section.width,
    };
    let kernels: [&dyn ElementKernel; 2] = [&wall, &load];
    let k = assemble_dense_tangent(&kernels, &solution.state)?;
    Ok((solution.state, k))
}

/// Critical external follower pressure by bisection on the stability of the fundamental path.
pub fn buckling_pressure(
    ring: &RingModel,
    params: BucklingParams,
) -> Result<BucklingInfo, BucklingError> {
    let (mut lo, mut hi) = (params.stable_pressure, params.unstable_pressure);
    let bracketed =
        is_stable(ring, lo, params.surface_offset)? && !is_stable(ring, hi, params.surface_offset)?;
    if !bracketed {
        let value_lo = smallest_stability_eigenvalue(ring, lo, params.surface_offset)?;
        let value_hi = smallest_stability_eigenvalue(ring, hi, params.surface_offset)?;
        return Err(BucklingError::NotBracketed {
            stable: lo,
            unstable: hi,
            stable_value: value_lo,
            unstable_value: value_hi,
        });
    }
    let mut bisections = 0;
    while (hi - lo) > params.relative_tolerance * hi.abs() && bisections < params.max_bisections {
        let mid = 0.5 * (lo + hi);
        if is_stable(ring, mid, params.surface_offset)? {
            lo = mid;
        } else {
            hi = mid;
        }
        bisections += 1;
    }
    Ok(BucklingInfo {
        critical_pressure: 0.5 * (lo + hi),
        bracket: (lo, hi),
        bisections,
    })
}
