//! The interior block of [`super::BorderedBandLu`] as a block-tridiagonal matrix of 3 × 3
//! blocks (the ring's nodes, three unknowns each), factorised by block elimination.
//!
//! ```text
//!     A = tridiag(L_i, D_i, U_i)          i = 0 .. n_b − 1 (L_0, U_{n_b−1} absent)
//!     G_0 = D_0,   G_i = D_i − L_i E_{i−1},   E_i = G_i⁻¹ U_i
//!     solve:  y_i = G_i⁻¹ (b_i − L_i y_{i−1}),   x_i = y_i − E_i x_{i+1}
//! ```
//!
//! The same arithmetic as the band LU without row interchanges, but each node's work is a
//! handful of fixed-size 3 × 3 products that compile to straight-line code, where the band
//! loops spend most of their instructions on indexing a 5-wide column. There are no row
//! interchanges between blocks, so the elimination is only as safe as the blocks' own
//! conditioning: each `G_i` is inverted in closed form and refused
//! ([`BlockFailure::Conditioning`]) when its determinant is below [`HADAMARD_FLOOR`] of the
//! product of its row norms (Hadamard's bound, a measure unchanged by scaling a row, so a
//! moment row and a force row are compared fairly), or when the elimination has grown a block
//! beyond [`GROWTH_LIMIT`] times the largest matrix block. The caller then factorises with
//! the band LU and its threshold pivoting. For the ring's wall block (mass, stiffness and
//! viscosity, dominated by their diagonal blocks) neither happens.

/// A 3 × 3 block, by rows.
pub(super) type Block = [[f64; 3]; 3];

/// A node's three values.
pub(super) type Triple = [f64; 3];

/// The smallest accepted `|det G| / Π_r ‖row_r(G)‖` of a pivot block (1 for orthogonal
/// rows, 0 for a singular block).
pub const HADAMARD_FLOOR: f64 = 1e-12;

/// The largest accepted growth of the pivot blocks over the matrix blocks (largest entry).
pub const GROWTH_LIMIT: f64 = 1e8;

/// Why the block elimination refused a matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum BlockFailure {
    /// Pivot block `block` has a non-finite entry or is too close to singular.
    Conditioning { block: usize },
    /// The elimination grew the pivot blocks too much.
    Growth { block: usize },
}

/// The matrix blocks and, after [`BlockTridiagonal::factorise`], the factors.
#[derive(Debug, Clone)]
pub(super) struct BlockTridiagonal {
    /// Number of blocks `n_b` (the interior dimension is `3 n_b`).
    n_blocks: usize,
    /// `(value slot, position in the flattened matrix)` of every interior × interior entry.
    slots: Vec<(usize, usize)>,
    /// `L_i` (index `i`, `L_0` zero), then `D_i` (index `n_b + i`), then `U_i` (index
    /// `2 n_b + i`, `U_{n_b−1}` zero): the matrix as scattered.
    matrix: Vec<Block>,
    /// `G_i⁻¹`.
    pivot_inverses: Vec<Block>,
    /// `E_i = G_i⁻¹ U_i`.
    eliminated_upper: Vec<Block>,
}

impl BlockTridiagonal {
    /// The blocks of the interior of `n_interior` unknowns whose entries are
    /// `(value slot, interior row, interior column)`, or `None` when the interior is not made
    /// of whole 3 × 3 blocks or an entry lies outside the block tridiagonal pattern.
    pub(super) fn try_new(
        n_interior: usize,
        entries: impl Iterator<Item = (usize, usize, usize)>,
    ) -> Option<Self> {
        let n_blocks = n_interior / 3;
        if n_interior % 3 != 0 || n_blocks == 0 {
            return None;
        }
        let slots = entries
            .map(|(slot, i, j)| Some((slot, Self::position(n_blocks, i, j)?)))
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            n_blocks,
            slots,
            matrix: vec![[[0.0; 3]; 3]; 3 * n_blocks],
            pivot_inverses: vec![[[0.0; 3]; 3]; n_blocks],
            eliminated_upper: vec![[[0.0; 3]; 3]; n_blocks],
        })
    }

    /// Position in the flattened [`Self::matrix`] of interior entry `(i, j)` if it lies in
    /// the block tridiagonal pattern.
    fn position(n_blocks: usize, i: usize, j: usize) -> Option<usize> {
        let (bi, bj) = (i / 3, j / 3);
        let kind = if bj + 1 == bi {
            0
        } else if bj == bi {
            1
        } else if bj == bi + 1 {
            2
        } else {
            return None;
        };
        Some(((kind * n_blocks + bi) * 3 + i % 3) * 3 + j % 3)
    }

    /// The slot map and the flattened matrix it scatters into: `(value slot, position)` of
    /// every interior entry.
    pub(super) fn slots_and_matrix(&mut self) -> (&[(usize, usize)], &mut [f64]) {
        (
            &self.slots,
            self.matrix.as_flattened_mut().as_flattened_mut(),
        )
    }

    /// Block elimination of the scattered matrix.
    pub(super) fn factorise(&mut self) -> Result<(), BlockFailure> {
        let n = self.n_blocks;
        let largest_entry = |b: &Block| b.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
        let matrix_scale = self.matrix.iter().map(largest_entry).fold(0.0, f64::max);
        let (lower, rest) = self.matrix.split_at(n);
        let (diagonal, upper) = rest.split_at(n);
        for i in 0..n {
            let mut g = diagonal[i];
            if i > 0 {
                sub_product(&mut g, &lower[i], &self.eliminated_upper[i - 1]);
            }
            if largest_entry(&g) > GROWTH_LIMIT * matrix_scale {
                return Err(BlockFailure::Growth { block: i });
            }
            let inverse = inverse(&g).ok_or(BlockFailure::Conditioning { block: i })?;
            self.pivot_inverses[i] = inverse;
            if i + 1 < n {
                self.eliminated_upper[i] = product(&inverse, &upper[i]);
            }
        }
        Ok(())
    }

    /// Solves `A x = b` in place with the factors.
    pub(super) fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n_blocks;
        debug_assert_eq!(b.len(), 3 * n);
        let lower = &self.matrix[..n];
        let node = |b: &[f64], i: usize| -> Triple { [b[3 * i], b[3 * i + 1], b[3 * i + 2]] };
        let mut previous = [0.0; 3];
        for i in 0..n {
            let mut r = node(b, i);
            if i > 0 {
                sub_product_vector(&mut r, &lower[i], &previous);
            }
            previous = product_vector(&self.pivot_inverses[i], &r);
            b[3 * i..3 * i + 3].copy_from_slice(&previous);
        }
        for i in (0..n.saturating_sub(1)).rev() {
            let mut x = node(b, i);
            sub_product_vector(&mut x, &self.eliminated_upper[i], &previous);
            b[3 * i..3 * i + 3].copy_from_slice(&x);
            previous = x;
        }
    }

    /// Solves `A X = B` in place for the `k` columns of the row-major `3 n_b × k` matrix `b`.
    pub(super) fn solve_rows_in_place(&self, b: &mut [f64], k: usize) {
        if k == 0 {
            return;
        }
        let n = self.n_blocks;
        let lower = &self.matrix[..n];
        let block_len = 3 * k;
        for i in 0..n {
            let (done, rest) = b.split_at_mut(i * block_len);
            let rows = &mut rest[..block_len];
            if i > 0 {
                sub_block_rows(rows, &lower[i], &done[(i - 1) * block_len..], k);
            }
            apply_block_rows(rows, &self.pivot_inverses[i], k);
        }
        for i in (0..n.saturating_sub(1)).rev() {
            let (head, tail) = b.split_at_mut((i + 1) * block_len);
            sub_block_rows(
                &mut head[i * block_len..],
                &self.eliminated_upper[i],
                &tail[..block_len],
                k,
            );
        }
    }
}

/// `a b`.
#[inline(always)]
fn product(a: &Block, b: &Block) -> Block {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c])
    })
}

/// `g −= a b`.
#[inline(always)]
fn sub_product(g: &mut Block, a: &Block, b: &Block) {
    let ab = product(a, b);
    for (row, ab_row) in g.iter_mut().zip(&ab) {
        for (v, p) in row.iter_mut().zip(ab_row) {
            *v -= p;
        }
    }
}

/// `a v`.
#[inline(always)]
fn product_vector(a: &Block, v: &Triple) -> Triple {
    std::array::from_fn(|r| a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2])
}

/// `r −= a v`.
#[inline(always)]
fn sub_product_vector(r: &mut Triple, a: &Block, v: &Triple) {
    let av = product_vector(a, v);
    for (x, p) in r.iter_mut().zip(&av) {
        *x -= p;
    }
}

/// `rows −= a source` for the 3 × k row-major blocks `rows` and `source` (`source` may be
/// longer: its first `3 k` values are read).
#[inline(always)]
fn sub_block_rows(rows: &mut [f64], a: &Block, source: &[f64], k: usize) {
    let (s0, rest) = source.split_at(k);
    let (s1, rest) = rest.split_at(k);
    let s2 = &rest[..k];
    for (r, row) in rows.chunks_exact_mut(k).take(3).enumerate() {
        let [a0, a1, a2] = a[r];
        for (((x, &u), &v), &w) in row.iter_mut().zip(s0).zip(s1).zip(s2) {
            *x -= a0 * u + a1 * v + a2 * w;
        }
    }
}

/// `rows ← a rows` for the 3 × k row-major block `rows`.
#[inline(always)]
fn apply_block_rows(rows: &mut [f64], a: &Block, k: usize) {
    let (r0, rest) = rows.split_at_mut(k);
    let (r1, r2) = rest.split_at_mut(k);
    for ((u, v), w) in r0.iter_mut().zip(r1.iter_mut()).zip(r2[..k].iter_mut()) {
        let (x0, x1, x2) = (*u, *v, *w);
        *u = a[0][0] * x0 + a[0][1] * x1 + a[0][2] * x2;
        *v = a[1][0] * x0 + a[1][1] * x1 + a[1][2] * x2;
        *w = a[2][0] * x0 + a[2][1] * x1 + a[2][2] * x2;
    }
}

/// The inverse of `g` by cofactors, or `None` when an entry is not finite or
/// `|det g| < HADAMARD_FLOOR Π_r ‖row_r‖`.
#[inline(always)]
fn inverse(g: &Block) -> Option<Block> {
    let cofactor =
        |r0: usize, r1: usize, c0: usize, c1: usize| g[r0][c0] * g[r1][c1] - g[r0][c1] * g[r1][c0];
    // Adjugate: entry (c, r) is the cofactor of (r, c).
    let adjugate: Block = [
        [
            cofactor(1, 2, 1, 2),
            -cofactor(0, 2, 1, 2),
            cofactor(0, 1, 1, 2),
        ],
        [
            -cofactor(1, 2, 0, 2),
            cofactor(0, 2, 0, 2),
            -cofactor(0, 1, 0, 2),
        ],
        [
            cofactor(1, 2, 0, 1),
            -cofactor(0, 2, 0, 1),
            cofactor(0, 1, 0, 1),
        ],
    ];
    let det = g[0][0] * adjugate[0][0] + g[0][1] * adjugate[1][0] + g[0][2] * adjugate[2][0];
    let row_norms: f64 = g
        .iter()
        .map(|row| row.iter().map(|v| v * v).sum::<f64>().sqrt())
        .product();
    if !det.is_finite() || !row_norms.is_finite() || det.abs() < HADAMARD_FLOOR * row_norms {
        return None;
    }
    let scale = 1.0 / det;
    Some(adjugate.map(|row| row.map(|v| v * scale)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::Lcg;

    #[test]
    fn the_closed_form_inverse_inverts_and_refuses_a_singular_block() {
        let mut rng = Lcg::new(5);
        for _ in 0..20 {
            let g: Block = std::array::from_fn(|r| {
                std::array::from_fn(|c| rng.next() + if r == c { 2.0 } else { 0.0 })
            });
            // Rows of very different magnitudes (a moment row against force rows).
            let g = [g[0], g[1], g[2].map(|v| v * 1e-4)];
            let inv = inverse(&g).expect("regular");
            // g g⁻¹ = I, each entry to round-off of its own terms Σ_s |g_rs| |g⁻¹_sc| (the
            // scaled row scales a column of the inverse up by 1e4).
            let identity = product(&g, &inv);
            for (r, row) in identity.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    let expected = if r == c { 1.0 } else { 0.0 };
                    let size: f64 = (0..3).map(|s| (g[r][s] * inv[s][c]).abs()).sum();
                    assert!((v - expected).abs() < 1e-14 * size, "{identity:?}");
                }
            }
        }
        let singular = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]];
        assert_eq!(inverse(&singular), None);
        let nearly = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0 + 1e-13], [0.0, 1.0, 1.0]];
        assert_eq!(inverse(&nearly), None);
    }
}
