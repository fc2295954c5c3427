//! Bordered band LU: a direct solver for a banded block with a few dense rows and columns.
//!
//! The Newton matrix of the ring models is, up to a symmetric permutation,
//!
//! ```text
//!     K = [ A  B ]    A  interior (n_I × n_I), banded: kl sub-, ku super-diagonals
//!         [ C  D ]    B  interior × border,  C  border × interior,  D  border × border (m × m)
//! ```
//!
//! with the "border" a short list of unknowns chosen by the caller: for the ring, node 0's three
//! dofs (which cuts the wrap-around coupling node N−1 ↔ node 0, leaving the rest of the wall
//! block-tridiagonal) and every unknown outside the wall (cable tensions, chamber volume and
//! pressure, flows, body, rod); [`ring_border`] builds that list. A general sparse LU with a
//! fill-reducing ordering does not keep the dense pressure column and volume row last, so its
//! factors fill; this solver keeps them last by construction. Block elimination gives
//!
//! ```text
//!     A = P L U                       banded LU, threshold pivoting on equilibrated rows
//!     Z = A⁻¹ B                       only the k border columns whose B column is non-zero
//!     S = D − C Z                     Schur complement, m × m, only rows with non-zero C rows
//!     S = P_S L_S U_S                 dense LU with partial pivoting
//! ```
//!
//! and a solve `K x = r` is `y = A⁻¹ r_I`, `x_B = S⁻¹ (r_B − C y)`, `x_I = y − Z x_B`.
//!
//! The interior is factorised in one of two ways. When its pattern is block tridiagonal in
//! 3 × 3 blocks (the ring's wall with node 0 cut out: each node couples only to its
//! neighbours), by block elimination (`blocks.rs`): the same arithmetic as the band LU
//! without interchanges, as fixed-size products; it refuses a pivot block that is too close to
//! singular or grown too large, and then, as for every other pattern, the band LU with
//! threshold pivoting takes over. On test1-ring the blocks halved the instructions of the
//! factorisation and of the solves (docs/performance.md, session 11).
//!
//! Storage: `A` in LAPACK band layout (`2 kl + ku + 1` rows per column; the top `kl` rows take
//! the fill of the row interchanges, which widen `U` to `kl + ku` super-diagonals), `Z` dense
//! `n_I × k` by rows (its `k` columns are solved together) and a copy by columns for the solves,
//! `C` compressed by rows, `S` dense. Every array, the solves' work vectors included, is
//! allocated at construction: neither [`BorderedBandLu::factorise`] nor
//! [`BorderedBandLu::solve_in_place`] allocates.
//!
//! The solve's `Z x_B` runs down the columns of `Z` (length `n_I`, one vectorised loop each)
//! instead of along its short rows, and the short loops (a band column, `kl` or up to
//! `kl + ku`; a row of `Z`, `k`) take a copy with their length a constant (`sub_scaled_short`);
//! every value is computed by the same operations in the same order as the textbook loops, so
//! the factors and solutions are bitwise theirs (tested against them in `tests.rs`).
//!
//! Cost: factorisation `O(n_I kl (kl + ku))` for the band, `O(n_I (2 kl + ku) k)` for `Z`,
//! `O(nnz(C) k + m³)` for the Schur complement; a solve `O(n_I (2 kl + ku) + nnz(C) + k n_I +
//! m²)`. For the ring (kl = ku = 5 with 3 dofs per node, k ≈ m ≈ 15–20) both are linear in the
//! number of nodes.
//!
//! When it is appropriate: the interior block must be banded after removing the border
//! (checked: [`LinearSolveError::NotBanded`] when `kl + ku ≥ n_I`, where a dense LU would be as
//! cheap) and non-singular on its own, because its pivots are chosen inside the band only; the
//! border is eliminated last. For the wall block (mass/h² + stiffness + viscosity) that holds
//! with a wide margin. A static problem whose wall block is singular without the border
//! (rigid-body modes held only by gauge constraints) is a case for the general sparse LU. A
//! pivot that is exactly zero or not finite is reported ([`LinearSolveError::ZeroPivot`]), as
//! is a solution that is not finite ([`LinearSolveError::Singular`]).
//!
//! Pivoting: the band's pivot is the diagonal unless a candidate below it is more than ten
//! times larger, each measured relative to its own row's largest entry (`band_lu_in_place`).
//! LAPACK's partial pivoting on raw values compares force rows with moment rows; on the ring it
//! swapped rows in most columns and widened `U` from `ku` = 5 to 8 super-diagonals, so that
//! every elimination, `Z` column and solve paid for the fill.

use super::LinearSolveError;
use blocks::BlockTridiagonal;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

mod blocks;

/// Where an unknown sits in the block partition.
#[derive(Debug, Clone, Copy)]
enum Place {
    /// Interior unknown with this position in the interior block.
    Interior(usize),
    /// Border unknown with this position in the border list.
    Border(usize),
}

/// The border for a ring of `n_nodes` nodes (wall unknowns `[0, 3 n_nodes)`) in a system of
/// `n_dofs` unknowns: node 0's three dofs, which cut the wrap-around coupling, and every
/// unknown after the wall.
pub fn ring_border(n_nodes: usize, n_dofs: usize) -> Vec<usize> {
    assert!(
        n_nodes >= 1 && 3 * n_nodes <= n_dofs,
        "the ring's {n_nodes} nodes must fit in the {n_dofs} unknowns"
    );
    (0..3).chain(3 * n_nodes..n_dofs).collect()
}

/// LU factors of a bordered band matrix with a pattern fixed at construction (see the module
/// docs for the algorithm and when it applies).
#[derive(Debug, Clone)]
pub struct BorderedBandLu {
    n_dofs: usize,
    /// Global indices of the interior unknowns, increasing.
    interior: Vec<usize>,
    /// Global indices of the border unknowns, increasing.
    border: Vec<usize>,
    /// `interior` followed by `border`: the global index of each position of the partitioned
    /// system.
    order: Vec<usize>,
    /// Lower bandwidth `kl` of the interior block.
    lower: usize,
    /// Upper bandwidth `ku` of the interior block (before pivoting).
    upper: usize,
    /// Band storage of the interior block (column-major, `A(i, j)` at row `kl + ku + i − j`
    /// of column `j`), overwritten by its LU factors.
    band: Vec<f64>,
    /// Super-diagonals of the band's `U` factor (`ku` up to `kl + ku`, widened by pivoting).
    factor_upper: usize,
    /// Row interchanges of the band LU: row `j` was swapped with `band_pivots[j] ≥ j`.
    band_pivots: Vec<usize>,
    /// Row equilibration of the band LU's pivot choice (1 / largest magnitude of each row).
    row_scale: Vec<f64>,
    /// `(value slot, position in band)` of every interior × interior entry.
    band_slots: Vec<(usize, usize)>,
    /// The interior as 3 × 3 blocks, when its pattern is block tridiagonal (`blocks.rs`).
    blocks: Option<BlockTridiagonal>,
    /// Whether [`Self::factorise`] tries the block elimination first (default true).
    allow_blocks: bool,
    /// Whether the current factors are the blocks' (else the band's).
    by_blocks: bool,
    /// Border positions whose column of B is non-zero in the pattern.
    coupled_columns: Vec<usize>,
    /// `B` and then `Z = A⁻¹ B`, `n_I × k` row-major (the `k` columns are solved together,
    /// so the inner loops run over contiguous rows), columns in `coupled_columns` order.
    z: Vec<f64>,
    /// `Z` again, `k × n_I` (column `c` of `Z` contiguous at `c n_I`), for the solves' `Z x_B`.
    z_by_columns: Vec<f64>,
    /// `(value slot, position in z)` of every interior × border entry.
    z_slots: Vec<(usize, usize)>,
    /// Border positions whose row of C is non-zero in the pattern.
    coupled_rows: Vec<usize>,
    /// Row starts of C (compressed rows, in `coupled_rows` order), length `coupled_rows + 1`.
    c_row_start: Vec<usize>,
    /// Interior position of every stored entry of C.
    c_columns: Vec<usize>,
    /// Values of C.
    c_values: Vec<f64>,
    /// `(value slot, position in c_values)` of every border × interior entry.
    c_slots: Vec<(usize, usize)>,
    /// `D` and then the LU factors of `S = D − C Z`, `m × m` column-major.
    schur: Vec<f64>,
    /// Row interchanges of the Schur LU.
    schur_pivots: Vec<usize>,
    /// `(value slot, position in schur)` of every border × border entry.
    d_slots: Vec<(usize, usize)>,
    /// Whether the factors belong to the last successful [`Self::factorise`].
    factorised: bool,
    /// The solve's partitioned right-hand side and solution (`n` values).
    work: Vec<f64>,
    /// The solve's `Z x_B` (`n_I` values).
    work_interior: Vec<f64>,
    /// `k` values: a row of `S` in the factorisation, the coupled part of `x_B` in the solve.
    work_coupled: Vec<f64>,
}

impl BorderedBandLu {
    /// Analyses the square `pattern` with the given `border` (global indices, strictly
    /// increasing, each below the dimension): partition, bandwidths of the interior block and
    /// all storage. Fails with [`LinearSolveError::NotBanded`] when the interior block is not
    /// banded (`kl + ku ≥ n_I`).
    pub fn try_new(
        pattern: SymbolicSparseColMatRef<'_, usize>,
        border: &[usize],
    ) -> Result<Self, LinearSolveError> {
        let n_dofs = pattern.nrows();
        assert_eq!(
            pattern.ncols(),
            n_dofs,
            "a bordered LU needs a square matrix"
        );
        assert!(
            border.windows(2).all(|w| w[0] < w[1]),
            "the border indices must be strictly increasing"
        );
        assert!(
            border.last().is_none_or(|&last| last < n_dofs),
            "the border indices must be below the dimension {n_dofs}"
        );

        let mut places = vec![Place::Interior(0); n_dofs];
        let mut interior = Vec::with_capacity(n_dofs - border.len());
        let mut next_border = 0;
        for (global, place) in places.iter_mut().enumerate() {
            if border.get(next_border) == Some(&global) {
                *place = Place::Border(next_border);
                next_border += 1;
            } else {
                *place = Place::Interior(interior.len());
                interior.push(global);
            }
        }
        let n_interior = interior.len();
        let m = border.len();

        // Bandwidths and which border columns (B) and rows (C) are coupled to the interior.
        let (mut lower, mut upper) = (0, 0);
        let mut column_coupled = vec![false; m];
        let mut row_entries = vec![0usize; m];
        for col in 0..n_dofs {
            for &row in &pattern.row_idx()[pattern.col_range(col)] {
                match (places[row], places[col]) {
                    (Place::Interior(i), Place::Interior(j)) => {
                        lower = lower.max(i.saturating_sub(j));
                        upper = upper.max(j.saturating_sub(i));
                    }
                    (Place::Interior(_), Place::Border(b)) => column_coupled[b] = true,
                    (Place::Border(b), Place::Interior(_)) => row_entries[b] += 1,
                    (Place::Border(_), Place::Border(_)) => {}
                }
            }
        }
        if n_interior > 1 && lower + upper >= n_interior {
            return Err(LinearSolveError::NotBanded {
                n_interior,
                lower,
                upper,
            });
        }
        let band_rows = 2 * lower + upper + 1;
        let diagonal_row = lower + upper;

        let coupled_columns: Vec<usize> = (0..m).filter(|&b| column_coupled[b]).collect();
        let mut z_column = vec![usize::MAX; m];
        for (k, &b) in coupled_columns.iter().enumerate() {
            z_column[b] = k;
        }
        let coupled_rows: Vec<usize> = (0..m).filter(|&b| row_entries[b] > 0).collect();
        let mut c_row_start = Vec::with_capacity(coupled_rows.len() + 1);
        let mut c_fill = vec![0usize; m];
        c_row_start.push(0);
        for &b in &coupled_rows {
            c_fill[b] = *c_row_start.last().expect("starts with 0");
            c_row_start.push(c_fill[b] + row_entries[b]);
        }
        let nnz_c = *c_row_start.last().expect("starts with 0");
        let mut c_columns = vec![0; nnz_c];

        let (mut band_slots, mut z_slots, mut c_slots, mut d_slots) = (
            Vec::new(),
            Vec::new(),
            Vec::with_capacity(nnz_c),
            Vec::new(),
        );
        for col in 0..n_dofs {
            let range = pattern.col_range(col);
            for (slot, &row) in range.clone().zip(&pattern.row_idx()[range]) {
                match (places[row], places[col]) {
                    (Place::Interior(i), Place::Interior(j)) => {
                        band_slots.push((slot, j * band_rows + diagonal_row + i - j));
                    }
                    (Place::Interior(i), Place::Border(b)) => {
                        z_slots.push((slot, i * coupled_columns.len() + z_column[b]));
                    }
                    (Place::Border(b), Place::Interior(j)) => {
                        // Columns are visited in increasing order, so every row of C comes
                        // out sorted by interior position.
                        c_columns[c_fill[b]] = j;
                        c_slots.push((slot, c_fill[b]));
                        c_fill[b] += 1;
                    }
                    (Place::Border(a), Place::Border(b)) => d_slots.push((slot, b * m + a)),
                }
            }
        }

        let k = coupled_columns.len();
        let order = interior.iter().chain(border).copied().collect();
        // The block elimination when every interior entry lies in the 3 × 3 block tridiagonal
        // pattern (the ring's wall block with node 0 cut out).
        let places = &places;
        let interior_entries = (0..n_dofs).flat_map(|col| {
            let range = pattern.col_range(col);
            range
                .clone()
                .zip(&pattern.row_idx()[range])
                .filter_map(move |(slot, &row)| match (places[row], places[col]) {
                    (Place::Interior(i), Place::Interior(j)) => Some((slot, i, j)),
                    _ => None,
                })
        });
        let blocks = BlockTridiagonal::try_new(n_interior, interior_entries);
        Ok(Self {
            n_dofs,
            interior,
            border: border.to_vec(),
            order,
            lower,
            upper,
            factor_upper: upper,
            band: vec![0.0; band_rows * n_interior],
            band_pivots: vec![0; n_interior],
            row_scale: vec![0.0; n_interior],
            band_slots,
            blocks,
            allow_blocks: true,
            by_blocks: false,
            z: vec![0.0; k * n_interior],
            z_by_columns: vec![0.0; k * n_interior],
            coupled_columns,
            z_slots,
            coupled_rows,
            c_row_start,
            c_columns,
            c_values: vec![0.0; nnz_c],
            c_slots,
            schur: vec![0.0; m * m],
            schur_pivots: vec![0; m],
            d_slots,
            factorised: false,
            work: vec![0.0; n_dofs],
            work_interior: vec![0.0; n_interior],
            work_coupled: vec![0.0; k],
        })
    }

    /// Number of unknowns.
    pub fn n_dofs(&self) -> usize {
        self.n_dofs
    }

    /// Global indices of the border unknowns.
    pub fn border(&self) -> &[usize] {
        &self.border
    }

    /// Lower bandwidth `kl` of the interior block.
    pub fn lower_bandwidth(&self) -> usize {
        self.lower
    }

    /// Upper bandwidth `ku` of the interior block.
    pub fn upper_bandwidth(&self) -> usize {
        self.upper
    }

    /// Number `k` of border columns coupled to the interior (columns of `Z = A⁻¹ B`).
    pub fn n_coupled_columns(&self) -> usize {
        self.coupled_columns.len()
    }

    /// Layout of the band storage and the current width of its `U` factor.
    fn band_shape(&self) -> BandShape {
        BandShape {
            n: self.interior.len(),
            lower: self.lower,
            upper: self.upper,
            factor_upper: self.factor_upper,
        }
    }

    /// Factorises `matrix`, whose pattern must be the one given to [`Self::try_new`]. On
    /// failure the previous factors are gone: [`Self::solve_in_place`] refuses until the next
    /// successful factorisation.
    pub fn factorise(
        &mut self,
        matrix: SparseColMatRef<'_, usize, f64>,
    ) -> Result<(), LinearSolveError> {
        assert!(
            matrix.nrows() == self.n_dofs && matrix.ncols() == self.n_dofs,
            "factorise a matrix of the analysed pattern"
        );
        self.factorised = false;
        let values = matrix.val();
        scatter(values, &self.z_slots, &mut self.z);
        scatter(values, &self.c_slots, &mut self.c_values);
        scatter(values, &self.d_slots, &mut self.schur);

        let k = self.coupled_columns.len();
        self.by_blocks = false;
        if let Some(blocks) = self.blocks.as_mut().filter(|_| self.allow_blocks) {
            let (slots, matrix) = blocks.slots_and_matrix();
            scatter(values, slots, matrix);
            if blocks.factorise().is_ok() {
                blocks.solve_rows_in_place(&mut self.z, k);
                self.by_blocks = true;
            }
        }
        if !self.by_blocks {
            scatter(values, &self.band_slots, &mut self.band);
            let shape = self.band_shape();
            let interior = &self.interior;
            self.factor_upper = band_lu_in_place(
                &mut self.band,
                shape,
                &mut self.band_pivots,
                &mut self.row_scale,
            )
            .map_err(|(j, pivot)| LinearSolveError::ZeroPivot {
                unknown: interior[j],
                pivot,
                block: "interior band",
            })?;
            band_solve_rows_in_place(
                &self.band,
                self.band_shape(),
                &self.band_pivots,
                &mut self.z,
                k,
            );
        }

        let n_interior = self.interior.len();
        for (c, column) in self
            .z_by_columns
            .chunks_exact_mut(n_interior.max(1))
            .enumerate()
        {
            for (value, row) in column.iter_mut().zip(self.z.chunks_exact(k)) {
                *value = row[c];
            }
        }

        // S = D − C Z one row at a time: the row's coupled entries gathered into a buffer of
        // k values, each entry of C subtracting c · (its row of Z) in the order of the entries.
        let m = self.border.len();
        let s_row = &mut self.work_coupled;
        for (r, &row) in self.coupled_rows.iter().enumerate() {
            for (s, &col) in s_row.iter_mut().zip(&self.coupled_columns) {
                *s = self.schur[col * m + row];
            }
            let entries = self.c_row_start[r]..self.c_row_start[r + 1];
            for (&j, &c) in self.c_columns[entries.clone()]
                .iter()
                .zip(&self.c_values[entries])
            {
                sub_scaled_short(s_row, &self.z[j * k..(j + 1) * k], c);
            }
            for (&s, &col) in s_row.iter().zip(&self.coupled_columns) {
                self.schur[col * m + row] = s;
            }
        }
        dense_lu_in_place(&mut self.schur, m, &mut self.schur_pivots).map_err(|(j, pivot)| {
            LinearSolveError::ZeroPivot {
                unknown: self.border[j],
                pivot,
                block: "Schur complement",
            }
        })?;
        self.factorised = true;
        Ok(())
    }

    /// Solves `K x = rhs` with the factors of the last [`Self::factorise`], `rhs` overwritten
    /// by `x` (original ordering). Works in buffers of its own (no allocation).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        if !self.factorised {
            return Err(LinearSolveError::Factorisation {
                message: "bordered band solve without valid factors".to_string(),
            });
        }
        assert_eq!(
            rhs.len(),
            self.n_dofs,
            "right-hand side of the pattern's size"
        );
        let n_interior = self.interior.len();
        let shape = self.band_shape();
        let work = &mut self.work;
        for (w, &i) in work.iter_mut().zip(&self.order) {
            *w = rhs[i];
        }
        let (y, x_border) = work.split_at_mut(n_interior);
        match self.blocks.as_ref().filter(|_| self.by_blocks) {
            Some(blocks) => blocks.solve_in_place(y),
            None => band_solve_in_place(&self.band, shape, &self.band_pivots, y),
        }
        for (r, &row) in self.coupled_rows.iter().enumerate() {
            let entries = self.c_row_start[r]..self.c_row_start[r + 1];
            let mut cy = -0.0;
            for (&j, &c) in self.c_columns[entries.clone()]
                .iter()
                .zip(&self.c_values[entries])
            {
                cy += c * y[j];
            }
            x_border[row] -= cy;
        }
        dense_solve_in_place(&self.schur, self.border.len(), &self.schur_pivots, x_border);
        if !self.coupled_columns.is_empty() && n_interior > 0 {
            // y − Z x_B, each row's Σ_c z_ic x_c summed over c in order (from −0, as `sum`),
            // one column of Z at a time.
            let zx = &mut self.work_interior;
            zx.iter_mut().for_each(|v| *v = -0.0);
            for (&col, z_column) in self
                .coupled_columns
                .iter()
                .zip(self.z_by_columns.chunks_exact(n_interior))
            {
                add_scaled(zx, z_column, x_border[col]);
            }
            for (yi, &v) in y.iter_mut().zip(zx.iter()) {
                *yi -= v;
            }
        }
        for (&i, &value) in self.order.iter().zip(work.iter()) {
            rhs[i] = value;
        }
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearSolveError::Singular)
        }
    }
}

/// `y_i −= x_i a` for every `i` (`y` and `x` of one length): the plain loop, which the
/// compiler vectorises (a version in fixed chunks of four compiled to scalar code and cost
/// 25 % more instructions in the factorisation).
#[inline(always)]
fn sub_scaled(y: &mut [f64], x: &[f64], a: f64) {
    debug_assert_eq!(y.len(), x.len());
    for (y, x) in y.iter_mut().zip(x) {
        *y -= x * a;
    }
}

/// [`sub_scaled`] for the short vectors of the band (`kl`, `kl + ku`) and the rows of `Z`
/// (`k`): each length up to 16 has a copy of the loop with the length a constant, which
/// compiles to straight-line code (the plain loop spends most of a length-5 call setting up
/// its vectorised body and remainder); longer ones take the plain loop. The same operation
/// on every element either way.
#[inline(always)]
fn sub_scaled_short(y: &mut [f64], x: &[f64], a: f64) {
    #[inline(always)]
    fn fixed<const N: usize>(y: &mut [f64], x: &[f64], a: f64) {
        let y: &mut [f64; N] = y.try_into().expect("a slice of the matched length");
        // Everything loaded before anything is stored: `x` and `y` may lie in one buffer as
        // far as the compiler can tell, and this order lets it vectorise without a check.
        let x: [f64; N] = *<&[f64; N]>::try_from(x).expect("x as long as y");
        let mut out = *y;
        for i in 0..N {
            out[i] -= x[i] * a;
        }
        *y = out;
    }
    macro_rules! by_length {
        ($($n:literal)*) => {
            match y.len() {
                $($n => fixed::<$n>(y, x, a),)*
                _ => sub_scaled(y, x, a),
            }
        };
    }
    debug_assert_eq!(y.len(), x.len());
    by_length!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

/// `y_i += x_i a` for every `i` (`y` and `x` of one length), as [`sub_scaled`].
#[inline(always)]
fn add_scaled(y: &mut [f64], x: &[f64], a: f64) {
    debug_assert_eq!(y.len(), x.len());
    for (y, x) in y.iter_mut().zip(x) {
        *y += x * a;
    }
}

/// Zeroes `target` and adds `values[slot]` at every `(slot, position)`.
fn scatter(values: &[f64], slots: &[(usize, usize)], target: &mut [f64]) {
    target.iter_mut().for_each(|t| *t = 0.0);
    for &(slot, position) in slots {
        target[position] += values[slot];
    }
}

/// Size and bandwidths of a band matrix in LAPACK layout.
#[derive(Debug, Clone, Copy)]
struct BandShape {
    /// Dimension `n`.
    n: usize,
    /// Sub-diagonals `kl`.
    lower: usize,
    /// Super-diagonals `ku` of the matrix (the layout has room for `kl + ku`).
    upper: usize,
    /// Super-diagonals of the `U` factor actually filled by the factorisation (`ku` without
    /// row interchanges), so that the solves skip the unused fill rows.
    factor_upper: usize,
}

/// Pivot threshold of the band LU: the diagonal is kept as the pivot while its row-scaled
/// magnitude is at least this fraction of the largest row-scaled candidate in its column
/// (threshold pivoting as in MA48 and UMFPACK, whose default is also 0.1: each elimination
/// step grows the entries by at most 1 + 1/τ = 11).
pub const BAND_PIVOT_THRESHOLD: f64 = 0.1;

/// LU factorisation with threshold pivoting of the `n × n` band matrix in LAPACK layout `ab`
/// (`2 kl + ku + 1` rows per column, entry `(i, j)` at row `kl + ku + i − j`; the top `kl` rows
/// zero on entry), in place, in the loop order of LAPACK's unblocked `dgbtf2`: `L` (unit,
/// multipliers below the diagonal row) and `U` (at most `kl + ku` super-diagonals; returns how
/// many it has).
///
/// The pivot of column `j` is the diagonal unless some candidate below it is larger by more
/// than 1/[`BAND_PIVOT_THRESHOLD`], each candidate measured relative to the largest entry of
/// its row in the matrix (`row_scale`, which travels with its row). Partial pivoting on the
/// raw values (LAPACK's rule) compares entries of different units: for the ring, a moment row
/// (N m per unknown) against a force row (N), so it swapped rows in 150 to 185 of the 189
/// columns of test1-ring and widened `U` from 5 to 8 super-diagonals; the wall block is
/// dominated by its mass and stiffness diagonals, so on equilibrated rows the diagonal passes
/// and `U` keeps the matrix's own width, which is what the factorisation, `Z = A⁻¹ B` and every
/// solve then cost. Fails with the column and the pivot when a pivot is zero or not finite.
/// `shape.factor_upper` is not read.
fn band_lu_in_place(
    ab: &mut [f64],
    shape: BandShape,
    pivots: &mut [usize],
    row_scale: &mut [f64],
) -> Result<usize, (usize, f64)> {
    let BandShape {
        n,
        lower: kl,
        upper: ku,
        ..
    } = shape;
    let ldab = 2 * kl + ku + 1;
    let kv = kl + ku;
    // 1 / (largest magnitude of each row), from the band as given (rows of zeros keep 1, their
    // zero pivot is reported below).
    row_scale.iter_mut().for_each(|r| *r = 0.0);
    for j in 0..n {
        let first = j.saturating_sub(ku);
        let last = (j + kl).min(n - 1);
        for (i, r) in row_scale.iter_mut().enumerate().take(last + 1).skip(first) {
            *r = r.max(ab[j * ldab + kv + i - j].abs());
        }
    }
    row_scale.iter_mut().for_each(|r| {
        *r = if *r > 0.0 && r.is_finite() {
            1.0 / *r
        } else {
            1.0
        }
    });
    let mut factor_upper = ku;
    // Last column touched by the row interchanges so far.
    let mut last_column = 0;
    for j in 0..n {
        let km = kl.min(n - 1 - j);
        let column = &ab[j * ldab + kv..j * ldab + kv + km + 1];
        let scales = &row_scale[j..j + km + 1];
        let mut jp = 0;
        let mut largest = column[0].abs() * scales[0];
        for (r, (v, s)) in column.iter().zip(scales).enumerate().skip(1) {
            if v.abs() * s > largest {
                largest = v.abs() * s;
                jp = r;
            }
        }
        if jp != 0 && column[0].abs() * scales[0] >= BAND_PIVOT_THRESHOLD * largest {
            jp = 0;
        }
        pivots[j] = j + jp;
        let pivot = column[jp];
        if pivot == 0.0 || !pivot.is_finite() {
            return Err((j, pivot));
        }
        last_column = last_column.max((j + ku + jp).min(n - 1));
        factor_upper = factor_upper.max(last_column - j);
        if jp != 0 {
            row_scale.swap(j, j + jp);
            for c in j..=last_column {
                ab.swap(c * ldab + kv + j - c, c * ldab + kv + j + jp - c);
            }
        }
        if km > 0 {
            let (left, right) = ab.split_at_mut((j + 1) * ldab);
            let multipliers = &mut left[j * ldab + kv + 1..j * ldab + kv + km + 1];
            multipliers.iter_mut().for_each(|l| *l /= pivot);
            for c in j + 1..=last_column {
                let base = (c - j - 1) * ldab + kv + j - c;
                let u = right[base];
                if u != 0.0 {
                    sub_scaled_short(&mut right[base + 1..base + 1 + km], multipliers, u);
                }
            }
        }
    }
    Ok(factor_upper)
}

/// Solves `A x = b` in place with the factors of [`band_lu_in_place`] (LAPACK's `dgbtrs`).
fn band_solve_in_place(ab: &[f64], shape: BandShape, pivots: &[usize], b: &mut [f64]) {
    let BandShape {
        n,
        lower: kl,
        upper: ku,
        factor_upper,
    } = shape;
    let ldab = 2 * kl + ku + 1;
    let kv = kl + ku;
    for j in 0..n {
        b.swap(j, pivots[j]);
        let bj = b[j];
        // Leading zeros (a column of B that starts late) cost nothing.
        if bj != 0.0 {
            let km = kl.min(n - 1 - j);
            let multipliers = &ab[j * ldab + kv + 1..j * ldab + kv + km + 1];
            sub_scaled_short(&mut b[j + 1..j + 1 + km], multipliers, bj);
        }
    }
    for j in (0..n).rev() {
        b[j] /= ab[j * ldab + kv];
        let bj = b[j];
        if bj != 0.0 {
            let top = j.saturating_sub(factor_upper);
            let column = &ab[j * ldab + kv - (j - top)..j * ldab + kv];
            sub_scaled_short(&mut b[top..j], column, bj);
        }
    }
}

/// [`band_solve_in_place`] for the `k` right-hand sides of the row-major `n × k` matrix `b`.
fn band_solve_rows_in_place(
    ab: &[f64],
    shape: BandShape,
    pivots: &[usize],
    b: &mut [f64],
    k: usize,
) {
    if k == 0 {
        return;
    }
    let BandShape {
        n,
        lower: kl,
        upper: ku,
        factor_upper,
    } = shape;
    let ldab = 2 * kl + ku + 1;
    let kv = kl + ku;
    for j in 0..n {
        let p = pivots[j];
        if p != j {
            let (upper, lower) = b.split_at_mut(p * k);
            upper[j * k..(j + 1) * k].swap_with_slice(&mut lower[..k]);
        }
        let (done, rest) = b.split_at_mut((j + 1) * k);
        let row_j = &done[j * k..];
        // Leading zero rows (columns of B that start late) cost nothing.
        if row_j.iter().all(|&v| v == 0.0) {
            continue;
        }
        let km = kl.min(n - 1 - j);
        let multipliers = &ab[j * ldab + kv + 1..j * ldab + kv + km + 1];
        for (row, &l) in rest.chunks_exact_mut(k).zip(multipliers) {
            sub_scaled_short(row, row_j, l);
        }
    }
    for j in (0..n).rev() {
        let (before, from_j) = b.split_at_mut(j * k);
        let row_j = &mut from_j[..k];
        let diagonal = ab[j * ldab + kv];
        row_j.iter_mut().for_each(|v| *v /= diagonal);
        let top = j.saturating_sub(factor_upper);
        let column = &ab[j * ldab + kv - (j - top)..j * ldab + kv];
        for (row, &u) in before[top * k..].chunks_exact_mut(k).zip(column) {
            sub_scaled_short(row, row_j, u);
        }
    }
}

/// LU factorisation with partial pivoting of the dense column-major `m × m` matrix `a`, in
/// place; row interchanges swap whole rows (as LAPACK's `dgetf2`). Fails with the column and the pivot when a pivot is zero or not finite.
fn dense_lu_in_place(a: &mut [f64], m: usize, pivots: &mut [usize]) -> Result<(), (usize, f64)> {
    for j in 0..m {
        let mut p = j;
        let mut largest = a[j * m + j].abs();
        for i in j + 1..m {
            if a[j * m + i].abs() > largest {
                largest = a[j * m + i].abs();
                p = i;
            }
        }
        pivots[j] = p;
        let pivot = a[j * m + p];
        if pivot == 0.0 || !pivot.is_finite() {
            return Err((j, pivot));
        }
        if p != j {
            for c in 0..m {
                a.swap(c * m + j, c * m + p);
            }
        }
        let (left, right) = a.split_at_mut((j + 1) * m);
        let multipliers = &mut left[j * m + j + 1..(j + 1) * m];
        multipliers.iter_mut().for_each(|l| *l /= pivot);
        for column in right.chunks_exact_mut(m) {
            let u = column[j];
            if u != 0.0 {
                for (a, l) in column[j + 1..].iter_mut().zip(&*multipliers) {
                    *a -= l * u;
                }
            }
        }
    }
    Ok(())
}

/// Solves `S x = b` in place with the factors of [`dense_lu_in_place`].
fn dense_solve_in_place(lu: &[f64], m: usize, pivots: &[usize], b: &mut [f64]) {
    // The factorisation swapped whole rows (L included), so all interchanges come first.
    for (j, &p) in pivots.iter().enumerate() {
        b.swap(j, p);
    }
    for j in 0..m {
        let bj = b[j];
        for (bi, l) in b[j + 1..].iter_mut().zip(&lu[j * m + j + 1..(j + 1) * m]) {
            *bi -= l * bj;
        }
    }
    for j in (0..m).rev() {
        b[j] /= lu[j * m + j];
        let bj = b[j];
        for (bi, u) in b[..j].iter_mut().zip(&lu[j * m..j * m + j]) {
            *bi -= u * bj;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests;
