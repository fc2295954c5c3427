//! faer's sparse LU with the symbolic factorisation reused, and the solver choice.

use super::{BorderedBandLu, LinearSolveError};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::SparseColMatRef;

/// faer's sparse LU: the symbolic analysis of the first factorisation, reused, and the numeric
/// factors of the last.
#[derive(Default)]
pub struct SparseLu {
    symbolic: Option<SymbolicLu<usize>>,
    lu: Option<Lu<usize, f64>>,
}

impl SparseLu {
    /// Factorises `matrix` (whose pattern must be that of the first call).
    pub fn factorise(
        &mut self,
        matrix: SparseColMatRef<'_, usize, f64>,
    ) -> Result<(), LinearSolveError> {
        fn failed(e: impl std::fmt::Debug) -> LinearSolveError {
            LinearSolveError::Factorisation {
                message: format!("{e:?}"),
            }
        }
        if self.symbolic.is_none() {
            self.symbolic = Some(SymbolicLu::try_new(matrix.symbolic()).map_err(failed)?);
        }
        let analysis = self.symbolic.clone().expect("set above");
        self.lu = Some(Lu::try_new_with_symbolic(analysis, matrix).map_err(failed)?);
        Ok(())
    }

    /// Solves with the last factors, `rhs` overwritten by the solution.
    pub fn solve_in_place(&self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        let lu = self.lu.as_ref().ok_or(LinearSolveError::Factorisation {
            message: "solve before any factorisation".to_string(),
        })?;
        let n = rhs.len();
        let mut x = faer::MatMut::from_column_major_slice_mut(rhs, n, 1);
        lu.solve_in_place(x.as_mut());
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearSolveError::Singular)
        }
    }
}

/// The direct solver of a fixed-pattern sparse matrix. One lives in each assembler, so the
/// size of its variants (the bordered LU's indices and buffers, some 600 bytes) costs nothing.
#[allow(clippy::large_enum_variant)]
pub enum LinearSolver {
    /// The general sparse LU.
    Sparse(SparseLu),
    /// The bordered band LU, which holds its own factors.
    BorderedBand(BorderedBandLu),
}

impl Default for LinearSolver {
    fn default() -> Self {
        Self::Sparse(SparseLu::default())
    }
}

impl LinearSolver {
    /// Factorises `matrix` and keeps the factors. A failed bordered factorisation leaves no
    /// factors to solve with.
    pub fn factorise(
        &mut self,
        matrix: SparseColMatRef<'_, usize, f64>,
    ) -> Result<(), LinearSolveError> {
        match self {
            Self::Sparse(lu) => lu.factorise(matrix),
            Self::BorderedBand(lu) => lu.factorise(matrix),
        }
    }

    /// Solves with the factors of the last [`Self::factorise`], `rhs` overwritten (`&mut`: the
    /// bordered LU solves in work buffers of its own).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        match self {
            Self::Sparse(lu) => lu.solve_in_place(rhs),
            Self::BorderedBand(lu) => lu.solve_in_place(rhs),
        }
    }
}
