//! The bordered band LU against dense LU (nalgebra) and the sparse LU (faer).

use super::*;
use crate::common::Lcg;
use crate::linalg::LinearSolveError;
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeMap;

/// Dimension and entries of a test matrix, with its border.
struct TestMatrix {
    n: usize,
    entries: BTreeMap<(usize, usize), f64>,
    border: Vec<usize>,
}

impl TestMatrix {
    fn sparse(&self) -> SparseColMat<usize, f64> {
        let triplets: Vec<_> = self
            .entries
            .iter()
            .map(|(&(i, j), &v)| Triplet::new(i, j, v))
            .collect();
        SparseColMat::try_new_from_triplets(self.n, self.n, &triplets).expect("valid triplets")
    }

    fn dense(&self) -> DMatrix<f64> {
        let mut dense = DMatrix::zeros(self.n, self.n);
        for (&(i, j), &v) in &self.entries {
            dense[(i, j)] += v;
        }
        dense
    }
}

/// A ring-like bordered matrix: `n_nodes` nodes of 3 unknowns, random 6 × 6 element blocks
/// coupling nodes `i` and `i + 1 mod n_nodes` (so node 0 couples to the last node), made
/// diagonally strong; `n_extra ≥ 4` global unknowns placed after node `split` (at the end
/// when `split == n_nodes`): extra 0 has a dense column over the wall (a pressure), extra 1 a
/// dense row (a volume constraint), extras 2.. up to the last couple to two wall unknowns each
/// in row and column with a zero diagonal (cables), the last couples to the other extras only.
/// Border: node 0 and the extras.
fn ring_like(n_nodes: usize, n_extra: usize, split: usize, seed: u64) -> TestMatrix {
    assert!(n_extra >= 4 && split <= n_nodes && split >= 1);
    let mut rng = Lcg::new(seed);
    let wall = |node: usize, d: usize| 3 * node + d + if node >= split { n_extra } else { 0 };
    let extra = |k: usize| 3 * split + k;
    let n = 3 * n_nodes + n_extra;
    let mut entries = BTreeMap::new();
    let mut add = |i: usize, j: usize, v: f64| *entries.entry((i, j)).or_insert(0.0) += v;
    for e in 0..n_nodes {
        let nodes = [e, (e + 1) % n_nodes];
        let dofs: Vec<usize> = nodes
            .iter()
            .flat_map(|&node| (0..3).map(move |d| wall(node, d)))
            .collect();
        for &i in &dofs {
            for &j in &dofs {
                add(i, j, rng.next());
            }
        }
    }
    for node in 0..n_nodes {
        for d in 0..3 {
            add(wall(node, d), wall(node, d), 12.0);
        }
    }
    for node in 0..n_nodes {
        for d in 0..3 {
            add(wall(node, d), extra(0), rng.next());
            add(extra(1), wall(node, d), rng.next());
        }
    }
    for k in 2..n_extra - 1 {
        let node = (k * 5 + 1) % n_nodes;
        for d in 0..2 {
            let v = rng.next();
            add(wall(node, d), extra(k), v);
            add(extra(k), wall(node, d), v);
        }
    }
    for a in 0..n_extra {
        for b in 0..n_extra {
            let cable = (2..n_extra - 1).contains(&a) || (2..n_extra - 1).contains(&b);
            if !cable {
                add(
                    extra(a),
                    extra(b),
                    rng.next() + if a == b { 4.0 } else { 0.0 },
                );
            }
        }
    }
    // The pressure column also feeds the dense row, as p_c does the mass balance.
    add(extra(1), extra(0), 1.0);
    let mut border: Vec<usize> = (0..3)
        .map(|d| wall(0, d))
        .chain((0..n_extra).map(extra))
        .collect();
    border.sort_unstable();
    TestMatrix { n, entries, border }
}

pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn random_rhs(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Lcg::new(seed);
    (0..n).map(|_| rng.next()).collect()
}

/// Solves with the bordered LU and returns (relative error against nalgebra's dense LU,
/// relative residual ‖Ax − b‖ / (‖A‖_F ‖x‖)).
fn errors_against_dense(test: &TestMatrix, lu: &mut BorderedBandLu, seed: u64) -> (f64, f64) {
    let sparse = test.sparse();
    lu.factorise(sparse.as_ref()).expect("non-singular");
    let rhs = random_rhs(test.n, seed);
    let mut x = rhs.clone();
    lu.solve_in_place(&mut x).expect("finite solution");
    let dense = test.dense();
    let reference = dense
        .clone()
        .lu()
        .solve(&DVector::from_vec(rhs.clone()))
        .unwrap();
    let difference: Vec<f64> = x.iter().zip(reference.iter()).map(|(a, b)| a - b).collect();
    let residual = &dense * DVector::from_vec(x.clone()) - DVector::from_vec(rhs);
    (
        norm(&difference) / reference.norm(),
        residual.norm() / (dense.norm() * norm(&x)),
    )
}

#[test]
fn bordered_ring_like_matrices_match_dense_lu() {
    for (n_nodes, n_extra, split, seed) in [(12, 6, 12, 1), (40, 9, 40, 2), (25, 5, 13, 3)] {
        let test = ring_like(n_nodes, n_extra, split, seed);
        let sparse = test.sparse();
        let mut lu = BorderedBandLu::try_new(sparse.symbolic(), &test.border).unwrap();
        // Node blocks of 3 coupled to the next node: 5 sub- and super-diagonals.
        assert_eq!((lu.lower_bandwidth(), lu.upper_bandwidth()), (5, 5));
        // Node 0 (3), the pressure, the volume row's own column and the cables; the last
        // extra has no interior column entries.
        assert_eq!(lu.n_coupled_columns(), 3 + 1 + (n_extra - 3));
        let (error, residual) = errors_against_dense(&test, &mut lu, seed + 10);
        println!("N = {n_nodes}, m = {n_extra}, split {split}: error {error:.1e}, residual {residual:.1e}");
        assert!(error < 1e-12, "relative error {error:e}");
        assert!(residual < 1e-14, "relative residual {residual:e}");
    }
}

#[test]
fn bordered_refactorisation_with_new_values_matches_dense_lu() {
    let first = ring_like(20, 6, 20, 4);
    let mut second = ring_like(20, 6, 20, 5);
    // Same pattern, other values: one analysis serves both.
    second
        .entries
        .retain(|key, _| first.entries.contains_key(key));
    assert_eq!(second.entries.len(), first.entries.len());
    let mut lu = BorderedBandLu::try_new(first.sparse().symbolic(), &first.border).unwrap();
    for test in [&first, &second] {
        let (error, residual) = errors_against_dense(test, &mut lu, 7);
        assert!(error < 1e-12 && residual < 1e-14, "{error:e} {residual:e}");
    }
}

#[test]
fn bordered_empty_border_and_empty_interior_match_dense_lu() {
    // Without border: a plain band (an open chain of nodes, no wrap-around).
    let mut chain = ring_like(10, 4, 10, 6);
    let wall_end = 30;
    chain
        .entries
        .retain(|&(i, j), _| i < wall_end && j < wall_end);
    chain
        .entries
        .retain(|&(i, j), _| !(i < 3 && j >= 27 || j < 3 && i >= 27));
    chain.n = wall_end;
    chain.border.clear();
    let mut lu = BorderedBandLu::try_new(chain.sparse().symbolic(), &[]).unwrap();
    let (error, residual) = errors_against_dense(&chain, &mut lu, 8);
    assert!(error < 1e-12 && residual < 1e-14, "{error:e} {residual:e}");
    // Everything border: a dense LU.
    let test = ring_like(3, 4, 3, 9);
    let all: Vec<usize> = (0..test.n).collect();
    let mut lu = BorderedBandLu::try_new(test.sparse().symbolic(), &all).unwrap();
    let (error, residual) = errors_against_dense(&test, &mut lu, 10);
    assert!(error < 1e-12 && residual < 1e-14, "{error:e} {residual:e}");
}

#[test]
fn bordered_zero_diagonal_in_the_band_is_pivoted() {
    // Interior: tridiagonal with a zero diagonal (non-singular for an even size), so every
    // step needs a row interchange; border: two unknowns coupled densely.
    let (n_interior, n) = (40, 42);
    let mut rng = Lcg::new(11);
    let mut entries = BTreeMap::new();
    for i in 0..n_interior {
        entries.insert((i, i), 0.0);
        if i + 1 < n_interior {
            entries.insert((i, i + 1), 1.0 + 0.5 * rng.next());
            entries.insert((i + 1, i), 1.0 + 0.5 * rng.next());
        }
        for b in n_interior..n {
            entries.insert((i, b), rng.next());
            entries.insert((b, i), rng.next());
        }
    }
    for a in n_interior..n {
        for b in n_interior..n {
            entries.insert((a, b), rng.next() + if a == b { 3.0 } else { 0.0 });
        }
    }
    let test = TestMatrix {
        n,
        entries,
        border: (n_interior..n).collect(),
    };
    let mut lu = BorderedBandLu::try_new(test.sparse().symbolic(), &test.border).unwrap();
    let (error, residual) = errors_against_dense(&test, &mut lu, 12);
    let swaps = lu
        .band_pivots
        .iter()
        .enumerate()
        .filter(|&(j, &p)| p != j)
        .count();
    println!("{swaps} row interchanges, error {error:.1e}, residual {residual:.1e}");
    assert!(swaps >= n_interior / 2, "only {swaps} row interchanges");
    assert!(error < 1e-12 && residual < 1e-14, "{error:e} {residual:e}");
}

#[test]
fn bordered_singular_matrices_are_errors_not_nan() {
    let test = ring_like(12, 6, 12, 13);
    let sparse = test.sparse();
    let mut lu = BorderedBandLu::try_new(sparse.symbolic(), &test.border).unwrap();
    let mut rhs = random_rhs(test.n, 14);
    assert!(
        lu.solve_in_place(&mut rhs).is_err(),
        "no solve before a factorisation"
    );

    // A zero column of an interior unknown (border rows included): the band has no pivot.
    let column = 3 * 5 + 1;
    let mut values = sparse.val().to_vec();
    for k in sparse.symbolic().col_range(column) {
        values[k] = 0.0;
    }
    let singular = SparseColMat::new(sparse.symbolic().to_owned().unwrap(), values);
    match lu.factorise(singular.as_ref()) {
        Err(LinearSolveError::ZeroPivot { unknown, block, .. }) => {
            assert_eq!((unknown, block), (column, "interior band"));
        }
        other => panic!("expected a zero interior pivot, got {other:?}"),
    }
    assert!(lu.solve_in_place(&mut rhs).is_err(), "failed factors solve");
    assert!(rhs.iter().all(|v| v.is_finite()));

    // A zero row of a border unknown: the Schur complement has a zero row.
    let row = test.border[4];
    let mut values = sparse.val().to_vec();
    for col in 0..test.n {
        let range = sparse.symbolic().col_range(col);
        for (k, &r) in range.clone().zip(&sparse.symbolic().row_idx()[range]) {
            if r == row {
                values[k] = 0.0;
            }
        }
    }
    let singular = SparseColMat::new(sparse.symbolic().to_owned().unwrap(), values);
    match lu.factorise(singular.as_ref()) {
        Err(LinearSolveError::ZeroPivot { block, .. }) => assert_eq!(block, "Schur complement"),
        other => panic!("expected a zero Schur pivot, got {other:?}"),
    }

    // A NaN entry is an error somewhere, never a NaN solution.
    let mut values = sparse.val().to_vec();
    values[sparse.symbolic().col_range(test.border[5]).start] = f64::NAN;
    let poisoned = SparseColMat::new(sparse.symbolic().to_owned().unwrap(), values);
    let mut rhs = random_rhs(test.n, 15);
    let result = lu
        .factorise(poisoned.as_ref())
        .and_then(|()| lu.solve_in_place(&mut rhs));
    assert!(result.is_err(), "NaN entry gave {result:?}");
}

#[test]
fn bordered_uncut_ring_is_not_banded() {
    let test = ring_like(12, 6, 12, 16);
    // The extras only: node 0 stays interior and the wrap-around coupling spans the block.
    let extras: Vec<usize> = (36..42).collect();
    let result = BorderedBandLu::try_new(test.sparse().symbolic(), &extras);
    assert!(
        matches!(
            result,
            Err(LinearSolveError::NotBanded { n_interior: 36, .. })
        ),
        "{result:?}"
    );
}

/// The textbook loops of the factorisation's `Z = A⁻¹ B` (row by row, element by element)
/// and of `S = D − C Z` before its LU, and of the solve: the optimised loops (a row of `S`
/// gathered, `Z` by columns, work buffers) must give bitwise the same factors and solutions.
fn reference_factors(lu: &BorderedBandLu, values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let k = lu.coupled_columns.len();
    let m = lu.border.len();
    let mut z = vec![0.0; lu.z.len()];
    scatter(values, &lu.z_slots, &mut z);
    let shape = lu.band_shape();
    let (n, kl, ku) = (shape.n, shape.lower, shape.upper);
    let (ldab, kv) = (2 * kl + ku + 1, kl + ku);
    let ab = &lu.band;
    for j in 0..n {
        let p = lu.band_pivots[j];
        for c in 0..k {
            z.swap(j * k + c, p * k + c);
        }
        if (0..k).all(|c| z[j * k + c] == 0.0) {
            continue;
        }
        for r in 1..=kl.min(n - 1 - j) {
            let l = ab[j * ldab + kv + r];
            for c in 0..k {
                z[(j + r) * k + c] -= l * z[j * k + c];
            }
        }
    }
    for j in (0..n).rev() {
        for c in 0..k {
            z[j * k + c] /= ab[j * ldab + kv];
        }
        for i in j.saturating_sub(shape.factor_upper)..j {
            let u = ab[j * ldab + kv - (j - i)];
            for c in 0..k {
                z[i * k + c] -= u * z[j * k + c];
            }
        }
    }
    let mut schur = vec![0.0; m * m];
    scatter(values, &lu.d_slots, &mut schur);
    for (r, &row) in lu.coupled_rows.iter().enumerate() {
        for e in lu.c_row_start[r]..lu.c_row_start[r + 1] {
            let (j, c) = (lu.c_columns[e], lu.c_values[e]);
            for (kk, &col) in lu.coupled_columns.iter().enumerate() {
                schur[col * m + row] -= c * z[j * k + kk];
            }
        }
    }
    let mut pivots = vec![0; m];
    dense_lu_in_place(&mut schur, m, &mut pivots).expect("non-singular Schur complement");
    assert_eq!(pivots, lu.schur_pivots);
    (z, schur)
}

/// The solve as plain loops over the factors (the version before the work buffers).
fn reference_solve(lu: &BorderedBandLu, rhs: &[f64]) -> Vec<f64> {
    let n_interior = lu.interior.len();
    let mut work: Vec<f64> = lu
        .interior
        .iter()
        .chain(&lu.border)
        .map(|&i| rhs[i])
        .collect();
    let (y, x_border) = work.split_at_mut(n_interior);
    band_solve_in_place(&lu.band, lu.band_shape(), &lu.band_pivots, y);
    for (r, &row) in lu.coupled_rows.iter().enumerate() {
        let entries = lu.c_row_start[r]..lu.c_row_start[r + 1];
        let cy: f64 = lu.c_columns[entries.clone()]
            .iter()
            .zip(&lu.c_values[entries])
            .map(|(&j, &c)| c * y[j])
            .sum();
        x_border[row] -= cy;
    }
    dense_solve_in_place(&lu.schur, lu.border.len(), &lu.schur_pivots, x_border);
    let k = lu.coupled_columns.len();
    if k > 0 {
        for (yi, z_row) in y.iter_mut().zip(lu.z.chunks_exact(k)) {
            let zx: f64 = z_row
                .iter()
                .zip(&lu.coupled_columns)
                .map(|(z, &col)| z * x_border[col])
                .sum();
            *yi -= zx;
        }
    }
    let mut x = vec![0.0; rhs.len()];
    for (&i, &value) in lu.interior.iter().chain(&lu.border).zip(&work) {
        x[i] = value;
    }
    x
}

#[test]
fn bordered_factors_and_solves_are_bitwise_those_of_the_plain_loops() {
    // k = 3 + 1 + (n_extra − 3) coupled columns from 5 to 13, with the extras after the wall
    // or inside it.
    for (case, n_extra) in (4..=12).enumerate() {
        let seed = 100 + case as u64;
        let split = if case % 2 == 0 { 17 } else { 9 };
        let test = ring_like(17, n_extra, split, seed);
        let sparse = test.sparse();
        let mut lu = BorderedBandLu::try_new(sparse.symbolic(), &test.border).unwrap();
        // The band's loops (the block elimination has its own tests below).
        lu.allow_blocks = false;
        lu.factorise(sparse.as_ref()).expect("non-singular");
        assert!(!lu.by_blocks);
        let (z, schur) = reference_factors(&lu, sparse.val());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&lu.z), bits(&z), "Z, n_extra = {n_extra}");
        assert_eq!(bits(&lu.schur), bits(&schur), "S, n_extra = {n_extra}");
        // Several right-hand sides through the same work buffers, one with leading zeros.
        for r in 0..3 {
            let mut rhs = random_rhs(test.n, seed + 10 * r);
            if r == 1 {
                rhs[..20].iter_mut().for_each(|v| *v = 0.0);
            }
            let expected = reference_solve(&lu, &rhs);
            lu.solve_in_place(&mut rhs).expect("finite solution");
            assert_eq!(
                bits(&rhs),
                bits(&expected),
                "x, n_extra = {n_extra}, rhs {r}"
            );
        }
    }
}

#[test]
fn block_elimination_serves_the_ring_and_matches_dense_lu_and_the_band() {
    for (case, n_extra) in [4, 7, 12].into_iter().enumerate() {
        let test = ring_like(
            23,
            n_extra,
            if case == 1 { 9 } else { 23 },
            300 + case as u64,
        );
        let mut lu = BorderedBandLu::try_new(test.sparse().symbolic(), &test.border).unwrap();
        assert!(
            lu.blocks.is_some(),
            "the cut ring's interior is block tridiagonal"
        );
        let (error, residual) = errors_against_dense(&test, &mut lu, 31);
        assert!(lu.by_blocks, "factorised by blocks");
        assert!(error < 1e-12 && residual < 1e-14, "{error:e} {residual:e}");
        // The band path on the same matrix agrees to round-off.
        let rhs = random_rhs(test.n, 32);
        let mut by_blocks = rhs.clone();
        lu.solve_in_place(&mut by_blocks).unwrap();
        lu.allow_blocks = false;
        lu.factorise(test.sparse().as_ref()).unwrap();
        assert!(!lu.by_blocks);
        let mut by_band = rhs;
        lu.solve_in_place(&mut by_band).unwrap();
        let difference: Vec<f64> = by_blocks.iter().zip(&by_band).map(|(a, b)| a - b).collect();
        assert!(norm(&difference) < 1e-13 * norm(&by_band));
    }
}

#[test]
fn a_singular_diagonal_block_falls_back_to_the_pivoting_band() {
    // Node 1's diagonal block (the first pivot block: node 0 is in the border) made singular,
    // only its last unknown coupled to its own equations: the matrix stays regular through
    // the neighbours, and the block elimination must refuse it rather than divide by a zero
    // determinant.
    let mut test = ring_like(17, 5, 17, 77);
    let node = 1;
    for r in 0..3 {
        for c in 0..3 {
            test.entries.insert((3 * node + r, 3 * node + c), 0.0);
        }
    }
    test.entries.insert((3 * node + 2, 3 * node + 2), 3.0);
    let mut lu = BorderedBandLu::try_new(test.sparse().symbolic(), &test.border).unwrap();
    let (error, residual) = errors_against_dense(&test, &mut lu, 78);
    assert!(!lu.by_blocks, "the singular block was accepted");
    assert!(error < 1e-10 && residual < 1e-14, "{error:e} {residual:e}");
}
