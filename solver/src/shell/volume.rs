//! The volume enclosed by a closed surface of bilinear quadrilaterals, with its exact gradient
//! and Hessian with respect to the node positions: the functional to which the chamber
//! pressure is work-conjugate (`W = p V`, the follower load `f = p ∂V/∂x`, its load stiffness
//! `p ∂²V/∂x²`).
//!
//! By the divergence theorem `V = ⅓ ∮ x · n dA`, and on a bilinear element
//! `x(r, s) = Σ h_a x_a` the integrand `T = x · (x_,r × x_,s)` is a polynomial of degree
//! ≤ 2 in r and ≤ 2 in s (`x_,r × x_,s` is affine in r and s since `x_,rs × x_,rs = 0`), so
//! 2 × 2 Gauss points integrate it exactly:
//!
//! ```text
//! V_e = ⅓ ∫∫ x · (x_,r × x_,s) dr ds
//! ∂T/∂x_a = h_a (x_,r × x_,s) + h_a,r (x_,s × x) + h_a,s (x × x_,r)
//! ∂²T/∂x_a∂x_b = E(x_,s)(h_a h_b,r − h_a,r h_b) + E(x_,r)(h_a,s h_b − h_a h_b,s)
//!              + E(x)(h_a,r h_b,s − h_a,s h_b,r),           E(v)_pq = ε_pqk v_k
//! ```
//!
//! The sum over elements is the enclosed volume for a closed surface whose elements are
//! oriented with the outward normal (independent of the origin); for an open one it is the
//! volume of the cone from the origin, which the caller closes (the nozzle opening's cap).

use nalgebra::{Matrix3, SMatrix, Vector3};

const NODE_RS: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

fn levi_civita(v: Vector3<f64>) -> Matrix3<f64> {
    // E(v)_pq = ε_pqk v_k
    Matrix3::new(0.0, v[2], -v[1], -v[2], 0.0, v[0], v[1], -v[0], 0.0)
}

/// Gauss points of the exact rule and the shape functions there: `(h, h_,r, h_,s)`.
fn gauss() -> [([f64; 4], [f64; 4], [f64; 4]); 4] {
    let g = 1.0 / 3.0_f64.sqrt();
    [(-g, -g), (g, -g), (g, g), (-g, g)].map(|(r, s)| {
        let mut h = [0.0; 4];
        let mut hr = [0.0; 4];
        let mut hs = [0.0; 4];
        for (a, &(ra, sa)) in NODE_RS.iter().enumerate() {
            h[a] = 0.25 * (1.0 + ra * r) * (1.0 + sa * s);
            hr[a] = 0.25 * ra * (1.0 + sa * s);
            hs[a] = 0.25 * sa * (1.0 + ra * r);
        }
        (h, hr, hs)
    })
}

/// Volume contribution of one element with nodes `x` (m³).
pub fn element_volume(x: &[Vector3<f64>; 4]) -> f64 {
    gauss()
        .iter()
        .map(|(h, hr, hs)| {
            let (p, pr, ps) = interpolate(x, h, hr, hs);
            p.dot(&pr.cross(&ps)) / 3.0
        })
        .sum()
}

fn interpolate(
    x: &[Vector3<f64>; 4],
    h: &[f64; 4],
    hr: &[f64; 4],
    hs: &[f64; 4],
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let mut p = Vector3::zeros();
    let mut pr = Vector3::zeros();
    let mut ps = Vector3::zeros();
    for a in 0..4 {
        p += h[a] * x[a];
        pr += hr[a] * x[a];
        ps += hs[a] * x[a];
    }
    (p, pr, ps)
}

/// Gradient `∂V_e/∂x` of one element (12 entries, node-major).
pub fn element_volume_gradient(x: &[Vector3<f64>; 4]) -> SMatrix<f64, 12, 1> {
    let mut g = SMatrix::<f64, 12, 1>::zeros();
    for (h, hr, hs) in gauss().iter() {
        let (p, pr, ps) = interpolate(x, h, hr, hs);
        for a in 0..4 {
            let d = h[a] * pr.cross(&ps) + hr[a] * ps.cross(&p) + hs[a] * p.cross(&pr);
            for k in 0..3 {
                g[3 * a + k] += d[k] / 3.0;
            }
        }
    }
    g
}

/// Hessian `∂²V_e/∂x²` of one element (12 × 12, node-major, symmetric).
pub fn element_volume_hessian(x: &[Vector3<f64>; 4]) -> SMatrix<f64, 12, 12> {
    let mut hess = SMatrix::<f64, 12, 12>::zeros();
    for (h, hr, hs) in gauss().iter() {
        let (p, pr, ps) = interpolate(x, h, hr, hs);
        let (ep, er, es) = (levi_civita(p), levi_civita(pr), levi_civita(ps));
        for a in 0..4 {
            for b in 0..4 {
                let block = es * (h[a] * hr[b] - hr[a] * h[b])
                    + er * (hs[a] * h[b] - h[a] * hs[b])
                    + ep * (hr[a] * hs[b] - hs[a] * hr[b]);
                let mut view = hess.fixed_view_mut::<3, 3>(3 * a, 3 * b);
                view += block / 3.0;
            }
        }
    }
    hess
}

/// Volume enclosed by the quadrilaterals `quads` on `nodes` (m³).
pub fn enclosed_volume(nodes: &[[f64; 3]], quads: &[[usize; 4]]) -> f64 {
    quads
        .iter()
        .map(|q| element_volume(&q.map(|n| Vector3::from(nodes[n]))))
        .sum()
}

/// Gradient of [`enclosed_volume`] per node (m²).
pub fn enclosed_volume_gradient(nodes: &[[f64; 3]], quads: &[[usize; 4]]) -> Vec<[f64; 3]> {
    let mut grad = vec![[0.0; 3]; nodes.len()];
    for q in quads {
        let g = element_volume_gradient(&q.map(|n| Vector3::from(nodes[n])));
        for (a, &n) in q.iter().enumerate() {
            for k in 0..3 {
                grad[n][k] += g[3 * a + k];
            }
        }
    }
    grad
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_quad(seed: u64) -> [Vector3<f64>; 4] {
        // Deterministic pseudo-random perturbation of a unit square lifted off the plane.
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let base = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        base.map(|[u, v]| {
            Vector3::new(
                u + 0.2 * next() + 0.3,
                v + 0.2 * next() - 0.1,
                0.4 + 0.3 * next(),
            )
        })
    }

    #[test]
    fn gradient_and_hessian_match_finite_differences() {
        for seed in 1..6 {
            let x = random_quad(seed);
            let g = element_volume_gradient(&x);
            let hess = element_volume_hessian(&x);
            assert!((hess - hess.transpose()).abs().max() < 1e-14);
            let step = 1e-6;
            let (mut gerr, mut herr) = (0.0_f64, 0.0_f64);
            for j in 0..12 {
                let mut plus = x;
                let mut minus = x;
                plus[j / 3][j % 3] += step;
                minus[j / 3][j % 3] -= step;
                let fd = (element_volume(&plus) - element_volume(&minus)) / (2.0 * step);
                gerr = gerr.max((fd - g[j]).abs());
                let fd_col = (element_volume_gradient(&plus) - element_volume_gradient(&minus))
                    / (2.0 * step);
                herr = herr.max((fd_col - hess.column(j)).abs().max());
            }
            let (gs, hs) = (g.abs().max(), hess.abs().max());
            assert!(gerr < 1e-9 * gs, "gradient error {}", gerr / gs);
            assert!(herr < 1e-8 * hs, "Hessian error {}", herr / hs);
        }
    }

    #[test]
    fn volume_is_exact_for_a_cube_and_independent_of_the_origin() {
        // A unit cube of six quads, outward.
        let c = |i: usize| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64];
        let nodes: Vec<[f64; 3]> = (0..8).map(c).collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        assert!((enclosed_volume(&nodes, &quads) - 1.0).abs() < 1e-15);
        let shifted: Vec<[f64; 3]> = nodes
            .iter()
            .map(|p| [p[0] + 3.0, p[1] - 2.0, p[2] + 7.0])
            .collect();
        assert!((enclosed_volume(&shifted, &quads) - 1.0).abs() < 1e-13);
        // Gradient of a closed surface sums to zero (translation invariance).
        let g = enclosed_volume_gradient(&shifted, &quads);
        for k in 0..3 {
            assert!(g.iter().map(|v| v[k]).sum::<f64>().abs() < 1e-13);
        }
    }
}
