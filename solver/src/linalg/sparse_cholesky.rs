//! faer's sparse Cholesky `K = L Lᵀ` of a symmetric positive definite matrix, with the
//! symbolic analysis (AMD fill-reducing ordering and elimination tree) computed on the first
//! factorisation and reused for every later one of the same pattern (the shell's stiffness).

use super::LinearSolveError;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::SparseColMatRef;
use faer::Side;

/// Sparse Cholesky: the symbolic analysis of the first factorisation, reused, and the numeric
/// factor of the last. Only the lower triangle of the matrix is read.
#[derive(Default)]
pub struct SparseCholesky {
    symbolic: Option<SymbolicLlt<usize>>,
    llt: Option<Llt<usize, f64>>,
}

impl SparseCholesky {
    /// Factorises `matrix` (whose pattern must be that of the first call). A matrix that is
    /// not positive definite is a [`LinearSolveError::Factorisation`].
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
            self.symbolic =
                Some(SymbolicLlt::try_new(matrix.symbolic(), Side::Lower).map_err(failed)?);
        }
        let analysis = self.symbolic.clone().expect("set above");
        self.llt = None;
        self.llt = Some(Llt::try_new_with_symbolic(analysis, matrix, Side::Lower).map_err(failed)?);
        Ok(())
    }

    /// Whether the symbolic analysis has been done (it is done once).
    pub fn has_symbolic(&self) -> bool {
        self.symbolic.is_some()
    }

    /// Solves with the last factor, `rhs` overwritten by the solution.
    pub fn solve_in_place(&self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        let llt = self.llt.as_ref().ok_or(LinearSolveError::Factorisation {
            message: "solve before any factorisation".to_string(),
        })?;
        let n = rhs.len();
        let mut x = faer::MatMut::from_column_major_slice_mut(rhs, n, 1);
        llt.solve_in_place(x.as_mut());
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LinearSolveError::Singular)
        }
    }
}
