//! The director of a shell node rotated by the incremental rotation vector `ψ = α V_1 + β V_2`
//! from its current triad `(V_1, V_2, V_n)`: `d = C(ψ²) V_n + S(ψ²) (−α V_2 + β V_1)` with
//! `C = cos ψ`, `S = sin ψ / ψ` (Rodrigues), and its first and second derivatives in `(α, β)`
//! for the exact tangent of the nonlinear element (`nonlinear.rs`) and the triad update
//! (`rotations.rs`); docs/physics.md §7. A file of its own so that both import it without a
//! cycle.

use nalgebra::Vector3;

/// `C(z)`, `S(z)` and their first two derivatives in `z = ψ²`.
fn rotation_functions(z: f64) -> [f64; 6] {
    if z < 0.1 {
        // Σ (−1)^k z^k / (2k)! and Σ (−1)^k z^k / (2k + 1)!, differentiated termwise.
        let (mut c, mut c1, mut c2, mut s, mut s1, mut s2) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut fact_even = 1.0; // (2k)!
        let mut fact_odd = 1.0; // (2k + 1)!
        for k in 0..10 {
            if k > 0 {
                fact_even *= (2 * k - 1) as f64 * (2 * k) as f64;
                fact_odd *= (2 * k) as f64 * (2 * k + 1) as f64;
            }
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let kf = k as f64;
            c += sign * z.powi(k) / fact_even;
            s += sign * z.powi(k) / fact_odd;
            if k >= 1 {
                c1 += sign * kf * z.powi(k - 1) / fact_even;
                s1 += sign * kf * z.powi(k - 1) / fact_odd;
            }
            if k >= 2 {
                c2 += sign * kf * (kf - 1.0) * z.powi(k - 2) / fact_even;
                s2 += sign * kf * (kf - 1.0) * z.powi(k - 2) / fact_odd;
            }
        }
        [c, c1, c2, s, s1, s2]
    } else {
        let psi = z.sqrt();
        let c = psi.cos();
        let s = psi.sin() / psi;
        let c1 = -0.5 * s;
        let s1 = (c - s) / (2.0 * z);
        let c2 = -0.5 * s1;
        let s2 = (-0.5 * s - 3.0 * s1) / (2.0 * z);
        [c, c1, c2, s, s1, s2]
    }
}

/// The director of a node, its derivatives in `(α, β)` and second derivatives.
pub(crate) struct Director {
    pub d: Vector3<f64>,
    pub dd: [Vector3<f64>; 2],
    pub ddd: [[Vector3<f64>; 2]; 2],
}

pub(crate) fn director(
    v1: Vector3<f64>,
    v2: Vector3<f64>,
    vn: Vector3<f64>,
    alpha: f64,
    beta: f64,
) -> Director {
    let z = alpha * alpha + beta * beta;
    let [c, c1, c2, s, s1, s2] = rotation_functions(z);
    let w = -alpha * v2 + beta * v1;
    let wp = [-v2, v1];
    let zp = [2.0 * alpha, 2.0 * beta];
    let d = c * vn + s * w;
    let dd = [0, 1].map(|p| c1 * zp[p] * vn + s1 * zp[p] * w + s * wp[p]);
    let ddd = [0, 1].map(|p| {
        [0, 1].map(|q| {
            let zpq = if p == q { 2.0 } else { 0.0 };
            (c2 * zp[p] * zp[q] + c1 * zpq) * vn
                + (s2 * zp[p] * zp[q] + s1 * zpq) * w
                + s1 * (zp[p] * wp[q] + zp[q] * wp[p])
        })
    });
    Director { d, dd, ddd }
}
