//! The one Newton iteration of softjet: every implicit solve (the ring's statics, the wall-only
//! dynamics, the coupled model's step, the dense BDF2 of the prescribed-volume fluid) runs
//! through [`solve`].
//!
//! For a system F(x) = 0 with Jacobian J, one iteration is
//!
//! ```text
//! J δ = −F(x),    x ← x + α δ,    converged when ‖δ‖ ≤ tol and α = 1,
//! ```
//!
//! where the norm ‖δ‖ is the system's own ([`NewtonSystem::update_norm`]: each analysis scales
//! its unknowns differently, e.g. displacements by the ring radius, or each unknown by its
//! typical magnitude plus its value) and α = 1 unless the system rejects the full step
//! ([`NewtonSystem::admissible`], e.g. a fibre stretch that is not positive): then α is halved
//! until the trial state is admissible, down to [`NewtonParams::min_step_fraction`].
//!
//! Simplified Newton ([`Jacobian::Simplified`]): the factors of an earlier Jacobian are reused
//! while each update is at most `refactor_ratio` times the previous one (a contraction rate
//! that still converges fast), and refreshed otherwise. Such a chord iteration converges
//! linearly, with the rate θ = ‖δ_k‖/‖δ_{k−1}‖, so the distance of the iterate from the
//! solution after the update δ_k is about θ/(1 − θ) ‖δ_k‖, not ‖δ_k‖;
//! [`NewtonParams::estimated_error_stop`] stops on that estimate (Hairer & Wanner, *Solving
//! Ordinary Differential Equations II*, §IV.8, eq. 8.10), one iteration earlier than the
//! update test when θ is small, with the same bound on the error left. The system evaluates its Jacobian only
//! when it will be factorised (`jacobian = true`), so reused iterations cost a residual alone.
//!
//! The Newton owns only scratch (the residual vector); the system owns its matrix, factors and
//! counters. Failures are typed and keep the numbers needed to diagnose them.

use crate::assembly::KernelError;
use crate::linalg::LinearSolveError;

/// A nonlinear system that [`solve`] can drive.
pub trait NewtonSystem {
    /// Number of unknowns (= residuals).
    fn dimension(&self) -> usize;
    /// F(x) into `residual` (every entry overwritten); with `jacobian`, also evaluates the
    /// Jacobian that the next [`Self::factorise`] will factorise.
    fn evaluate(
        &mut self,
        x: &[f64],
        residual: &mut [f64],
        jacobian: bool,
    ) -> Result<(), KernelError>;
    /// Factorises the Jacobian of the last `evaluate(.., jacobian = true)`.
    fn factorise(&mut self) -> Result<(), LinearSolveError>;
    /// Solves J δ = rhs with the last factors, `rhs` overwritten by δ.
    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError>;
    /// The scaled size of the update `delta` that took the iterate to `x` (dimensionless),
    /// and the unknown where it is largest.
    fn update_norm(&self, delta: &[f64], x: &[f64]) -> (f64, usize);
    /// Whether a trial iterate may be accepted (default: always). Only asked when
    /// [`NewtonParams::min_step_fraction`] is below 1.
    fn admissible(&mut self, _x: &[f64]) -> bool {
        true
    }
}

/// How the Jacobian is refreshed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Jacobian {
    /// Evaluated and factorised every iteration.
    Full,
    /// Reused while the updates contract by at least `refactor_ratio` per iteration; the first
    /// iteration reuses the factors already held when `factors_current`.
    Simplified {
        refactor_ratio: f64,
        factors_current: bool,
    },
}

/// Newton parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonParams {
    /// Convergence tolerance on [`NewtonSystem::update_norm`] (−).
    pub tolerance: f64,
    /// Maximum iterations.
    pub max_iterations: usize,
    /// Jacobian refresh strategy.
    pub jacobian: Jacobian,
    /// Smallest step fraction α of the backtracking on inadmissible iterates; 1 switches the
    /// backtracking off (every full step is taken).
    pub min_step_fraction: f64,
    /// Also converged when θ/(1 − θ) ‖δ‖ ≤ tolerance, θ the contraction rate of two
    /// successive updates with the same factors (module docs); the update test alone
    /// otherwise.
    pub estimated_error_stop: bool,
    /// Also converged when two successive iterations, each on a freshly evaluated and
    /// factorised Jacobian, stop contracting (θ > 1/2, where Newton from that close would
    /// square the error) at an update of at most `round_off_floor` × tolerance: the residual
    /// has reached its round-off floor and further iterations only repeat the update.
    /// 0 (default) switches it off.
    pub round_off_floor: f64,
}

impl Default for NewtonParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-11,
            max_iterations: 30,
            jacobian: Jacobian::Full,
            min_step_fraction: 1.0,
            estimated_error_stop: false,
            round_off_floor: 0.0,
        }
    }
}

/// What a converged solve took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonInfo {
    pub iterations: usize,
    /// Factorisations performed.
    pub factorisations: usize,
    /// The last update norm (≤ tolerance).
    pub update_norm: f64,
}

/// Why a solve failed. Every variant carries the time it was solving for (s; 0 for static
/// problems) and the iteration it stopped in.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NewtonError {
    #[error("Newton did not converge at t = {time} s after {iterations} iterations (scaled update {update_norm:.3e}, residual max {residual_norm:.3e}, worst unknown {worst_unknown})")]
    NoConvergence {
        time: f64,
        iterations: usize,
        update_norm: f64,
        residual_norm: f64,
        worst_unknown: usize,
    },
    #[error("Newton at t = {time} s, iteration {iteration}: every step down to α = {min_step_fraction} leads to an inadmissible state (scaled update {update_norm:.3e})")]
    Backtracking {
        time: f64,
        iteration: usize,
        update_norm: f64,
        min_step_fraction: f64,
    },
    #[error(
        "Newton at t = {time} s, iteration {iteration}: non-finite residual in row {equation}"
    )]
    NonFinite {
        time: f64,
        iteration: usize,
        equation: usize,
    },
    #[error("Newton at t = {time} s, iteration {iteration}: {source}")]
    Kernel {
        time: f64,
        iteration: usize,
        source: KernelError,
    },
    #[error("Newton at t = {time} s, iteration {iteration}: {source}")]
    Linear {
        time: f64,
        iteration: usize,
        source: LinearSolveError,
    },
}

impl NewtonError {
    /// The time the failed solve was for (s).
    pub fn time(&self) -> f64 {
        match self {
            Self::NoConvergence { time, .. }
            | Self::Backtracking { time, .. }
            | Self::NonFinite { time, .. }
            | Self::Kernel { time, .. }
            | Self::Linear { time, .. } => *time,
        }
    }
}

/// Solves `system` from the initial iterate `x` (overwritten by the solution); `time` only
/// labels the errors.
pub fn solve(
    system: &mut impl NewtonSystem,
    x: &mut [f64],
    params: &NewtonParams,
    time: f64,
) -> Result<NewtonInfo, NewtonError> {
    let n = system.dimension();
    assert_eq!(x.len(), n, "iterate length must equal the system dimension");
    let mut residual = vec![0.0; n];
    let backtracking = params.min_step_fraction < 1.0;
    let mut trial = if backtracking { x.to_vec() } else { Vec::new() };
    let (simplified, refactor_ratio, mut refactor) = match params.jacobian {
        Jacobian::Full => (false, 0.0, true),
        Jacobian::Simplified {
            refactor_ratio,
            factors_current,
        } => (true, refactor_ratio, !factors_current),
    };
    let mut factorisations = 0;
    let mut norm = f64::INFINITY;
    let mut worst_unknown = 0;
    let mut residual_norm = f64::INFINITY;
    let mut previous_fresh = false;
    for iteration in 1..=params.max_iterations {
        refactor = refactor || !simplified;
        // θ measures a contraction only between two updates with the same factors.
        let same_factors = iteration > 1 && !refactor;
        system
            .evaluate(x, &mut residual, refactor)
            .map_err(|source| NewtonError::Kernel {
                time,
                iteration,
                source,
            })?;
        if let Some(equation) = residual.iter().position(|r| !r.is_finite()) {
            return Err(NewtonError::NonFinite {
                time,
                iteration,
                equation,
            });
        }
        residual_norm = residual.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
        residual.iter_mut().for_each(|r| *r = -*r);
        let linear = |source| NewtonError::Linear {
            time,
            iteration,
            source,
        };
        if refactor {
            factorisations += 1;
            system.factorise().map_err(linear)?;
        }
        system.solve_in_place(&mut residual).map_err(linear)?;
        let delta = &residual;
        let previous_norm = norm;
        let mut alpha = 1.0;
        if backtracking {
            loop {
                for ((t, xi), di) in trial.iter_mut().zip(x.iter()).zip(delta) {
                    *t = xi + alpha * di;
                }
                if system.admissible(&trial) {
                    break;
                }
                alpha *= 0.5;
                if alpha < params.min_step_fraction {
                    return Err(NewtonError::Backtracking {
                        time,
                        iteration,
                        update_norm: system.update_norm(delta, x).0,
                        min_step_fraction: params.min_step_fraction,
                    });
                }
            }
            x.copy_from_slice(&trial);
        } else {
            for (xi, di) in x.iter_mut().zip(delta) {
                *xi += di;
            }
        }
        (norm, worst_unknown) = system.update_norm(delta, x);
        let theta = norm / previous_norm;
        let estimate_converged = params.estimated_error_stop
            && same_factors
            && theta < 1.0
            && theta / (1.0 - theta) * norm <= params.tolerance;
        let fresh = refactor;
        let at_round_off = fresh
            && previous_fresh
            && theta > 0.5
            && norm <= params.round_off_floor * params.tolerance;
        previous_fresh = fresh;
        if (norm <= params.tolerance || estimate_converged || at_round_off) && alpha == 1.0 {
            return Ok(NewtonInfo {
                iterations: iteration,
                factorisations,
                update_norm: norm,
            });
        }
        refactor = norm.is_nan() || norm >= refactor_ratio * previous_norm;
    }
    Err(NewtonError::NoConvergence {
        time,
        iterations: params.max_iterations,
        update_norm: norm,
        residual_norm,
        worst_unknown,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// F(x) = (x0² − 2, x0 x1 − 1) with a dense 2×2 solve; admissible for 0 < x0 < `limit`.
    struct Quadratic {
        jacobian: [f64; 4],
        factors: Option<[f64; 4]>,
        evaluations_with_jacobian: usize,
        limit: f64,
        refused: usize,
        largest_accepted: f64,
    }

    impl NewtonSystem for Quadratic {
        fn dimension(&self) -> usize {
            2
        }
        fn evaluate(
            &mut self,
            x: &[f64],
            residual: &mut [f64],
            jacobian: bool,
        ) -> Result<(), KernelError> {
            residual[0] = x[0] * x[0] - 2.0;
            residual[1] = x[0] * x[1] - 1.0;
            if jacobian {
                self.evaluations_with_jacobian += 1;
                self.jacobian = [2.0 * x[0], 0.0, x[1], x[0]];
            }
            Ok(())
        }
        fn factorise(&mut self) -> Result<(), LinearSolveError> {
            self.factors = Some(self.jacobian);
            Ok(())
        }
        fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
            let [a, b, c, d] = self.factors.expect("factorised");
            let det = a * d - b * c;
            let (r0, r1) = (rhs[0], rhs[1]);
            rhs[0] = (d * r0 - b * r1) / det;
            rhs[1] = (a * r1 - c * r0) / det;
            Ok(())
        }
        fn update_norm(&self, delta: &[f64], x: &[f64]) -> (f64, usize) {
            let a = delta[0].abs() / (1.0 + x[0].abs());
            let b = delta[1].abs() / (1.0 + x[1].abs());
            if b > a {
                (b, 1)
            } else {
                (a, 0)
            }
        }
        fn admissible(&mut self, x: &[f64]) -> bool {
            let ok = x[0] > 0.0 && x[0] < self.limit;
            if ok {
                self.largest_accepted = self.largest_accepted.max(x[0]);
            } else {
                self.refused += 1;
            }
            ok
        }
    }

    fn quadratic() -> Quadratic {
        Quadratic {
            jacobian: [0.0; 4],
            factors: None,
            evaluations_with_jacobian: 0,
            limit: f64::INFINITY,
            refused: 0,
            largest_accepted: 0.0,
        }
    }

    #[test]
    fn full_newton_converges_quadratically_to_the_root() {
        let mut system = quadratic();
        let mut x = [1.0, 1.0];
        let info = solve(&mut system, &mut x, &NewtonParams::default(), 0.0).unwrap();
        assert!((x[0] - 2f64.sqrt()).abs() < 1e-15, "{x:?}");
        assert!((x[1] - 0.5f64.sqrt()).abs() < 1e-15, "{x:?}");
        // Quadratic convergence from 1: six iterations reach 1e-11 (linear would need ~35).
        assert!(info.iterations <= 7, "{info:?}");
        assert_eq!(info.factorisations, info.iterations);
    }

    #[test]
    fn simplified_newton_reuses_factors_while_updates_contract() {
        let mut system = quadratic();
        let mut x = [1.4, 0.7];
        let params = NewtonParams {
            jacobian: Jacobian::Simplified {
                refactor_ratio: 0.5,
                factors_current: false,
            },
            ..NewtonParams::default()
        };
        let info = solve(&mut system, &mut x, &params, 0.0).unwrap();
        assert!((x[0] - 2f64.sqrt()).abs() < 1e-12);
        assert!(info.factorisations < info.iterations, "{info:?}");
        assert_eq!(system.evaluations_with_jacobian, info.factorisations);
    }

    #[test]
    fn estimated_error_stop_saves_iterations_and_keeps_the_error_within_tolerance() {
        // A chord iteration from x0 = 1.3 on x² = 2 with the factors of x0 contracts at
        // θ ≈ |1 − x*/x0| ≈ 0.09 per iteration; the estimate stops at least one iteration
        // earlier, and the error it leaves is still below the tolerance.
        let run = |estimated_error_stop: bool| {
            let mut system = quadratic();
            let mut x = [1.3, 0.7];
            let params = NewtonParams {
                tolerance: 1e-10,
                jacobian: Jacobian::Simplified {
                    refactor_ratio: 0.99,
                    factors_current: false,
                },
                estimated_error_stop,
                ..NewtonParams::default()
            };
            let info = solve(&mut system, &mut x, &params, 0.0).unwrap();
            assert_eq!(info.factorisations, 1, "{info:?}");
            (info.iterations, x)
        };
        let (plain, _) = run(false);
        let (estimated, x) = run(true);
        assert!(estimated < plain, "{estimated} against {plain}");
        let (e0, e1) = (x[0] - 2f64.sqrt(), x[1] - 0.5f64.sqrt());
        assert!(e0.abs() / (1.0 + x[0]) <= 1e-10, "{e0:e}");
        assert!(e1.abs() / (1.0 + x[1]) <= 1e-10, "{e1:e}");
    }

    /// x² = 2 whose residual carries a floor of ±1e-8 that changes with every evaluation,
    /// as round-off in a large assembled residual does: full Newton reaches the floor and then
    /// repeats updates of about 1e-8 / 2√2, above a tolerance of 1e-10.
    struct Floored {
        evaluations: u64,
    }

    impl NewtonSystem for Floored {
        fn dimension(&self) -> usize {
            1
        }
        fn evaluate(&mut self, x: &[f64], r: &mut [f64], _: bool) -> Result<(), KernelError> {
            self.evaluations += 1;
            let sign = if self.evaluations % 2 == 0 { 1.0 } else { -1.0 };
            r[0] = x[0] * x[0] - 2.0 + sign * 1e-8;
            Ok(())
        }
        fn factorise(&mut self) -> Result<(), LinearSolveError> {
            Ok(())
        }
        fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
            rhs[0] /= 2.0 * 2f64.sqrt();
            Ok(())
        }
        fn update_norm(&self, delta: &[f64], x: &[f64]) -> (f64, usize) {
            (delta[0].abs() / (1.0 + x[0].abs()), 0)
        }
    }

    #[test]
    fn a_residual_at_its_round_off_floor_is_accepted_only_with_the_floor_test() {
        let params = |round_off_floor: f64| NewtonParams {
            tolerance: 1e-10,
            round_off_floor,
            ..NewtonParams::default()
        };
        let mut x = [1.0];
        let err = solve(&mut Floored { evaluations: 0 }, &mut x, &params(0.0), 0.0);
        assert!(
            matches!(err, Err(NewtonError::NoConvergence { .. })),
            "{err:?}"
        );
        // 1e-8/(2√2)/(1 + √2) ≈ 1.5e-9 = 15 tolerances: a floor of 10 is still too tight,
        // 100 accepts, within a few iterations of reaching it.
        let mut x = [1.0];
        let err = solve(&mut Floored { evaluations: 0 }, &mut x, &params(10.0), 0.0);
        assert!(err.is_err(), "{err:?}");
        let mut x = [1.0];
        let info = solve(&mut Floored { evaluations: 0 }, &mut x, &params(100.0), 0.0).unwrap();
        assert!(info.iterations <= 8, "{info:?}");
        assert!((x[0] - 2f64.sqrt()).abs() < 1e-8, "{x:?}");
    }

    #[test]
    fn backtracking_keeps_iterates_admissible() {
        // From x0 = 1 the full step goes to 1.5; with states x0 ≥ 1.45 refused, α = 1/2 gives
        // 1.25, and from there full steps converge to √2 ≈ 1.414 inside the admissible set.
        let mut system = quadratic();
        system.limit = 1.45;
        let params = NewtonParams {
            min_step_fraction: 1e-3,
            ..NewtonParams::default()
        };
        let mut x = [1.0, 1.0];
        solve(&mut system, &mut x, &params, 0.0).unwrap();
        assert!((x[0] - 2f64.sqrt()).abs() < 1e-15);
        assert!(
            system.refused > 0,
            "the full first step must have been refused"
        );
        assert!(system.largest_accepted < 1.45);
        // With nothing admissible beyond x0 = 1.2 the root cannot be reached.
        let mut system = quadratic();
        system.limit = 1.2;
        let mut x = [1.0, 1.0];
        assert!(matches!(
            solve(&mut system, &mut x, &params, 0.5),
            Err(NewtonError::Backtracking { time, .. }) if time == 0.5
        ));
    }

    #[test]
    fn failures_keep_their_numbers() {
        let mut system = quadratic();
        let mut x = [1.0, 1.0];
        let params = NewtonParams {
            max_iterations: 2,
            ..NewtonParams::default()
        };
        match solve(&mut system, &mut x, &params, 1.5) {
            Err(NewtonError::NoConvergence {
                time,
                iterations,
                update_norm,
                residual_norm,
                ..
            }) => {
                assert_eq!((time, iterations), (1.5, 2));
                assert!(update_norm > params.tolerance && residual_norm > 0.0);
            }
            other => panic!("expected NoConvergence, got {other:?}"),
        }
        let mut x = [f64::NAN, 1.0];
        assert!(matches!(
            solve(&mut quadratic(), &mut x, &NewtonParams::default(), 2.0),
            Err(NewtonError::NonFinite {
                iteration: 1,
                equation: 0,
                ..
            })
        ));
    }
}
