//! Linear algebra that knows no physics: the direct solvers of the Newton systems.
//!
//! - [`SparseLu`]: faer's sparse LU with the symbolic analysis (fill-reducing ordering and
//!   elimination structure) computed on the first factorisation and reused for every later
//!   one, since the pattern of an assembled tangent never changes during a run.
//! - [`BorderedBandLu`]: a banded interior plus a dense border eliminated last, linear in the
//!   ring size ([`bordered`]).
//! - [`SparseCholesky`]: faer's sparse `L Lᵀ` of a symmetric positive definite matrix (the
//!   shell's stiffness), its symbolic analysis likewise done once.
//! - [`LinearSolver`]: either of them behind one `factorise` / `solve_in_place` pair, which
//!   is what `crate::assembly::SparseAssembler` holds.
//!
//! Every failure is a [`LinearSolveError`]. Layer: imports nothing of the crate
//! (docs/architecture.md).

pub mod bordered;
mod sparse_cholesky;
mod sparse_lu;

pub use bordered::{ring_border, BorderedBandLu};
pub use sparse_cholesky::SparseCholesky;
pub use sparse_lu::{LinearSolver, SparseLu};

/// Sets the number of threads faer's sparse factorisations use, process-wide (faer's global
/// parallelism; 1: sequential). faer's default is every rayon thread; on the 2-core machines
/// here the shell's 28 mm static sweep (5 967 unknowns, supernodal LU) took 17.7 s so and
/// 13.3 s sequentially (docs/performance.md, session 12), so the command line starts
/// sequential unless `SOFTJET_FACTORISATION_THREADS` asks for more.
pub fn set_factorisation_threads(threads: usize) {
    let par = match std::num::NonZeroUsize::new(threads) {
        Some(n) if n.get() > 1 => faer::Par::Rayon(n),
        _ => faer::Par::Seq,
    };
    faer::set_global_parallelism(par);
}

/// Why a factorisation or a solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearSolveError {
    #[error("sparse LU failed: {message}")]
    Factorisation { message: String },
    #[error("tangent is singular: the solution of the Newton system is not finite")]
    Singular,
    /// The bordered band LU ([`bordered`]) met a zero or non-finite pivot.
    #[error("tangent is singular: pivot {pivot} in the column of unknown {unknown} ({block})")]
    ZeroPivot {
        /// Global index of the unknown whose column had no usable pivot.
        unknown: usize,
        /// The pivot found (0 or not finite).
        pivot: f64,
        /// Which factor failed: "interior band" or "Schur complement".
        block: &'static str,
    },
    /// The interior block of a bordered band LU ([`bordered`]) is not banded: its
    /// bandwidths are as large as the block itself, so the border misses a coupling (e.g. the
    /// ring's wrap-around node).
    #[error(
        "interior block of {n_interior} unknowns is not banded (lower bandwidth {lower}, \
         upper {upper}): the border misses a coupling"
    )]
    NotBanded {
        /// Number of interior unknowns.
        n_interior: usize,
        /// Lower bandwidth of the interior block.
        lower: usize,
        /// Upper bandwidth of the interior block.
        upper: usize,
    },
}
