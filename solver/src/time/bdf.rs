//! BDF2 with Newton for small dense implicit systems F(t, y, ẏ) = 0 (DAEs of index ≤ 2).
//!
//! Variable-step BDF2 (ω = h_n/h_{n−1}):
//!
//! ```text
//! ẏ_{n+1} ≈ [ (1+2ω)/(1+ω) y_{n+1} − (1+ω) y_n + ω²/(1+ω) y_{n−1} ] / h_n
//!         = [ a0 (y_{n+1} − y_n) − a2 (y_n − y_{n−1}) ] / h_n      (evaluated in this form)
//! ```
//!
//! started by one implicit-Euler (BDF1) step, whose O(h²) local error keeps the global order 2.
//! BDF2 is A-stable and stiffly decaying, so algebraic unknowns (chamber pressure, valve flow,
//! over-pressure) and the stiff valve lag need no special treatment, and every *linear* residual
//! (mass balance, accumulated volumes) is satisfied to round-off after each Newton iteration,
//! which is what makes the discrete mass balance exact. Newton on the combined Jacobian
//! J = ∂F/∂y + (a0/h) ∂F/∂ẏ, dense LU (nalgebra); convergence when every update satisfies
//! |Δy_i| ≤ tol (s_i + |y_i|), s_i the system's typical magnitude of unknown i.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// A system of residuals F(t, y, ẏ) = 0 with dense Jacobians.
pub trait DaeSystem {
    /// Number of unknowns (= number of residuals).
    fn dimension(&self) -> usize;
    /// Fills `residual` with F(t, y, ẏ), `d_y` with ∂F/∂y and `d_ydot` with ∂F/∂ẏ (every entry
    /// is overwritten).
    fn residual_jacobian_into(
        &self,
        t: f64,
        y: &[f64],
        ydot: &[f64],
        residual: &mut [f64],
        d_y: &mut DMatrix<f64>,
        d_ydot: &mut DMatrix<f64>,
    );
    /// Typical magnitude s_i of unknown i (absolute part of the Newton test).
    fn scale(&self, i: usize) -> f64;
}

/// Newton parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonParams {
    /// Relative update tolerance (−). Default 1e-11.
    pub tolerance: f64,
    /// Maximum iterations per step. Default 30.
    pub max_iterations: usize,
}

impl Default for NewtonParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-11,
            max_iterations: 30,
        }
    }
}

/// What one step took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    pub iterations: usize,
    /// Final scaled update max_i |Δy_i|/(s_i + |y_i|).
    pub update_norm: f64,
}

/// Failures of a step.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum NewtonError {
    #[error("Newton did not converge at t = {time} s after {iterations} iterations (scaled update {update_norm:.3e}, residual max {residual_norm:.3e}, worst unknown {worst_unknown})")]
    NoConvergence {
        time: f64,
        iterations: usize,
        update_norm: f64,
        residual_norm: f64,
        worst_unknown: usize,
    },
    #[error("singular Newton Jacobian at t = {time} s, iteration {iteration}")]
    SingularJacobian { time: f64, iteration: usize },
    #[error("non-finite residual at t = {time} s, iteration {iteration}, equation {equation}")]
    NonFinite {
        time: f64,
        iteration: usize,
        equation: usize,
    },
}

/// The previous step, for the two-step formula.
#[derive(Clone, Copy, Debug)]
pub struct History<'a> {
    /// y_{n−1}.
    pub state: &'a [f64],
    /// h_{n−1} = t_n − t_{n−1} (s).
    pub step: f64,
}

/// BDF2 stepper; owns only scratch.
#[derive(Clone, Debug)]
pub struct Bdf2 {
    residual: Vec<f64>,
    d_y: DMatrix<f64>,
    d_ydot: DMatrix<f64>,
    ydot: Vec<f64>,
}

impl Bdf2 {
    pub fn new(dimension: usize) -> Self {
        Self {
            residual: vec![0.0; dimension],
            d_y: DMatrix::zeros(dimension, dimension),
            d_ydot: DMatrix::zeros(dimension, dimension),
            ydot: vec![0.0; dimension],
        }
    }

    /// One step from (t − h, `state`) to t: BDF2 when `previous` is given, else BDF1.
    /// On success `state` holds y(t) and the returned slice ẏ(t).
    pub fn step(
        &mut self,
        system: &impl DaeSystem,
        time: f64,
        step: f64,
        state: &mut [f64],
        previous: Option<History<'_>>,
        params: &NewtonParams,
    ) -> Result<(&[f64], StepInfo), NewtonError> {
        let n = system.dimension();
        assert_eq!(
            state.len(),
            n,
            "state length must equal the system dimension"
        );
        assert!(step > 0.0, "time step must be positive");
        // ẏ = [a0 (y − y_n) − a2 (y_n − y_{n−1})]/h (a0 + a1 + a2 = 0): written with
        // differences of states, so ẏ carries round-off relative to the increments, not to the
        // states (V_c ≈ 4e-4 m³ moves 1e-7 m³ per step; the other form loses 3 digits there).
        let (a0, hist): (f64, Vec<f64>) = match previous {
            None => (1.0, vec![0.0; n]),
            Some(prev) => {
                let w = step / prev.step;
                let a0 = (1.0 + 2.0 * w) / (1.0 + w);
                let a2 = w * w / (1.0 + w);
                let hist = state
                    .iter()
                    .zip(prev.state)
                    .map(|(yn, ynm1)| -a2 * (yn - ynm1) / step)
                    .collect();
                (a0, hist)
            }
        };
        let old: Vec<f64> = state.to_vec();
        // Predictor: linear extrapolation when the previous state is known.
        let mut y: Vec<f64> = match previous {
            None => state.to_vec(),
            Some(prev) => {
                let w = step / prev.step;
                state
                    .iter()
                    .zip(prev.state)
                    .map(|(yn, ynm1)| yn + w * (yn - ynm1))
                    .collect()
            }
        };
        let c = a0 / step;
        let mut update_norm = f64::INFINITY;
        let mut worst_unknown = 0;
        for iteration in 1..=params.max_iterations {
            for i in 0..n {
                self.ydot[i] = c * (y[i] - old[i]) + hist[i];
            }
            system.residual_jacobian_into(
                time,
                &y,
                &self.ydot,
                &mut self.residual,
                &mut self.d_y,
                &mut self.d_ydot,
            );
            if let Some(equation) = self.residual.iter().position(|r| !r.is_finite()) {
                return Err(NewtonError::NonFinite {
                    time,
                    iteration,
                    equation,
                });
            }
            // Equilibrate: columns by the unknowns' scales, rows by their largest entry. The
            // entries span ~15 decades (valve conductance vs. body mass), and without this the
            // LU's backward error shows up in the exactly-linear mass balance.
            let mut jacobian = &self.d_y + &self.d_ydot * c;
            for j in 0..n {
                let s = system.scale(j);
                jacobian.column_mut(j).scale_mut(s);
            }
            let mut rhs = DVector::from_iterator(n, self.residual.iter().map(|r| -r));
            for i in 0..n {
                let row_max = jacobian.row(i).amax();
                if row_max > 0.0 {
                    jacobian.row_mut(i).scale_mut(1.0 / row_max);
                    rhs[i] /= row_max;
                }
            }
            let mut delta = jacobian
                .lu()
                .solve(&rhs)
                .ok_or(NewtonError::SingularJacobian { time, iteration })?;
            for j in 0..n {
                delta[j] *= system.scale(j);
            }
            update_norm = 0.0;
            for i in 0..n {
                y[i] += delta[i];
                let scaled = delta[i].abs() / (system.scale(i) + y[i].abs());
                // NaN updates count as worst, so they cannot pass the test.
                if scaled > update_norm || scaled.is_nan() {
                    update_norm = scaled;
                    worst_unknown = i;
                }
            }
            if update_norm <= params.tolerance {
                for i in 0..n {
                    self.ydot[i] = c * (y[i] - old[i]) + hist[i];
                }
                state.copy_from_slice(&y);
                return Ok((
                    &self.ydot,
                    StepInfo {
                        iterations: iteration,
                        update_norm,
                    },
                ));
            }
        }
        let residual_norm = self.residual.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
        Err(NewtonError::NoConvergence {
            time,
            iterations: params.max_iterations,
            update_norm,
            residual_norm,
            worst_unknown,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẏ = −y, y(0) = 1, written as F = ẏ + y.
    struct Decay;
    impl DaeSystem for Decay {
        fn dimension(&self) -> usize {
            1
        }
        fn residual_jacobian_into(
            &self,
            _t: f64,
            y: &[f64],
            yd: &[f64],
            r: &mut [f64],
            dy: &mut DMatrix<f64>,
            dyd: &mut DMatrix<f64>,
        ) {
            r[0] = yd[0] + y[0];
            dy[(0, 0)] = 1.0;
            dyd[(0, 0)] = 1.0;
        }
        fn scale(&self, _i: usize) -> f64 {
            1.0
        }
    }

    fn decay_error(n_steps: usize, variable: bool) -> f64 {
        let mut bdf = Bdf2::new(1);
        let mut y = vec![1.0];
        let mut prev: Option<(Vec<f64>, f64)> = None;
        let mut t = 0.0;
        // Variable steps: alternate 0.8 h and 1.2 h (still lands on t = 1).
        let h0 = 1.0 / n_steps as f64;
        for k in 0..n_steps {
            let h = if variable {
                h0 * if k % 2 == 0 { 0.8 } else { 1.2 }
            } else {
                h0
            };
            let old = y.clone();
            t += h;
            let history = prev.as_ref().map(|(s, hp)| History {
                state: s,
                step: *hp,
            });
            bdf.step(&Decay, t, h, &mut y, history, &NewtonParams::default())
                .unwrap();
            prev = Some((old, h));
        }
        (y[0] - (-1.0f64).exp()).abs()
    }

    #[test]
    fn bdf2_is_second_order_fixed_and_variable_step() {
        for variable in [false, true] {
            let e1 = decay_error(40, variable);
            let e2 = decay_error(80, variable);
            let order = (e1 / e2).log2();
            println!("variable={variable}: errors {e1:.3e} {e2:.3e}, observed order {order:.3}");
            assert!((order - 2.0).abs() < 0.1, "order {order}");
        }
    }
}
