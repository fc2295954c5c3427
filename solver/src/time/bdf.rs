//! BDF2: the coefficients and the local-error estimate that every BDF2 user shares, and a
//! stepper for small dense implicit systems F(t, y, ẏ) = 0 (DAEs of index ≤ 2).
//!
//! Variable-step BDF2 (ω = h_n/h_{n−1}):
//!
//! ```text
//! ẏ_{n+1} ≈ [ (1+2ω)/(1+ω) y_{n+1} − (1+ω) y_n + ω²/(1+ω) y_{n−1} ] / h_n
//!         = [ a0 (y_{n+1} − y_n) − a2 (y_n − y_{n−1}) ] / h_n      (evaluated in this form)
//! ```
//!
//! ([`coefficients`]) started by one implicit-Euler (BDF1) step, whose O(h²) local error keeps
//! the global order 2. BDF2 is A-stable and stiffly decaying, so algebraic unknowns (chamber
//! pressure, valve flow, over-pressure) and the stiff valve lag need no special treatment, and
//! every *linear* residual (mass balance, accumulated volumes) is satisfied to round-off after
//! each Newton iteration, which is what makes the discrete mass balance exact.
//!
//! Local error ([`ErrorEstimate`]): the variable-step BDF2 error is C h³ y''' with
//! C = (1+ω)²/(6ω(1+2ω)); y''' is 6 × the third divided difference of the last four levels.
//! The quadratic through the last three levels is the coupled model's Newton predictor
//! ([`quadratic_extrapolation`]).
//!
//! [`Bdf2`] solves one step with the shared Newton (`super::newton`) on the combined Jacobian
//! J = ∂F/∂y + (a0/h) ∂F/∂ẏ, dense LU (nalgebra), equilibrated (columns by the unknowns'
//! scales, rows by their largest entry); convergence when every update satisfies
//! |Δy_i| ≤ tol (s_i + |y_i|), s_i the system's typical magnitude of unknown i.

use super::newton::{self, NewtonInfo, NewtonSystem};
use crate::assembly::KernelError;
use crate::linalg::LinearSolveError;
use nalgebra::{DMatrix, DVector};

pub use super::newton::{NewtonError, NewtonParams};

/// BDF coefficients (a0, a2) of a step `h` after a step `previous_step` (BDF2), or of the
/// first step (BDF1: (1, 0)).
pub fn coefficients(h: f64, previous_step: Option<f64>) -> (f64, f64) {
    match previous_step {
        Some(hp) => {
            let omega = h / hp;
            (
                (1.0 + 2.0 * omega) / (1.0 + omega),
                omega * omega / (1.0 + omega),
            )
        }
        None => (1.0, 0.0),
    }
}

/// Weights of the quadratic through the levels t_n, t_n − h1, t_n − h1 − h2 at t_n + h
/// (Lagrange): the Newton predictor and the error estimate's reference.
pub fn quadratic_extrapolation(h: f64, h1: f64, h2: f64) -> [f64; 3] {
    let (t1, t2) = (-h1, -h1 - h2);
    [
        (h - t1) * (h - t2) / (t1 * t2),
        h * (h - t2) / (t1 * (t1 - t2)),
        h * (h - t1) / (t2 * (t2 - t1)),
    ]
}

/// The BDF2 local error of the step from t_2 to t_3 after the steps t_0 → t_1 → t_2 (module
/// docs), per unknown: |C h³ y'''| with y''' = 6 × the third divided difference of the four
/// levels (the same as 6 (y_3 − y_pred)/Π_k (t_3 − t_k) of the quadratic through the first three).
#[derive(Clone, Copy, Debug)]
pub struct ErrorEstimate {
    /// The level times t_0 < t_1 < t_2 < t_3 (s).
    times: [f64; 4],
    /// C h³, h = t_3 − t_2, C = (1+ω)²/(6ω(1+2ω)), ω = h/(t_2 − t_1).
    constant: f64,
}

impl ErrorEstimate {
    /// For the levels at `times`, oldest first (the last is the new level).
    pub fn new(times: [f64; 4]) -> Self {
        let [_, t1, t2, t3] = times;
        let h = t3 - t2;
        let w = h / (t2 - t1);
        let c = (1.0 + w) * (1.0 + w) / (6.0 * w * (1.0 + 2.0 * w));
        Self {
            times,
            constant: c * h * h * h,
        }
    }

    /// |C h³ y'''| of one unknown from its values at the four levels, oldest first.
    pub fn error(&self, values: [f64; 4]) -> f64 {
        let [t0, t1, t2, t3] = self.times;
        let [a, b, c, d] = values;
        let ab = (b - a) / (t1 - t0);
        let bc = (c - b) / (t2 - t1);
        let cd = (d - c) / (t3 - t2);
        let abc = (bc - ab) / (t2 - t0);
        let bcd = (cd - bc) / (t3 - t1);
        let third = 6.0 * (bcd - abc) / (t3 - t0);
        (self.constant * third).abs()
    }
}

/// Largest ratio of successive steps h_{n+1}/h_n that the step control allows (variable-step
/// BDF2 is zero-stable for ratios below 1 + √2).
pub const MAX_STEP_RATIO: f64 = 2.0;

/// The factor of the next step from a scaled local-error norm (≤ 1 accepts): the error is
/// O(h³), so h·e^(−1/3) would meet the tolerance; with the safety factor 0.9, and within
/// [0.2, 2] so that one estimate neither collapses nor doubles the step beyond reason.
pub fn step_factor(error_norm: f64) -> f64 {
    (0.9 * error_norm.powf(-1.0 / 3.0)).clamp(0.2, 2.0)
}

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

/// What one step took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    pub iterations: usize,
    /// Final scaled update max_i |Δy_i|/(s_i + |y_i|).
    pub update_norm: f64,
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
    d_y: DMatrix<f64>,
    d_ydot: DMatrix<f64>,
    ydot: Vec<f64>,
    /// The equilibrated Jacobian's LU and its row scales.
    lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    row_scales: Vec<f64>,
}

/// One step's Newton system: the DAE with ẏ = c (y − y_n) + β.
struct StepSystem<'a, S: DaeSystem> {
    dae: &'a S,
    bdf: &'a mut Bdf2,
    time: f64,
    c: f64,
    old: &'a [f64],
    hist: &'a [f64],
}

impl<S: DaeSystem> NewtonSystem for StepSystem<'_, S> {
    fn dimension(&self) -> usize {
        self.old.len()
    }

    fn evaluate(
        &mut self,
        y: &[f64],
        residual: &mut [f64],
        _jacobian: bool,
    ) -> Result<(), KernelError> {
        let b = &mut *self.bdf;
        for (((d, yi), oi), hi) in b.ydot.iter_mut().zip(y).zip(self.old).zip(self.hist) {
            *d = self.c * (yi - oi) + hi;
        }
        self.dae
            .residual_jacobian_into(self.time, y, &b.ydot, residual, &mut b.d_y, &mut b.d_ydot);
        Ok(())
    }

    fn factorise(&mut self) -> Result<(), LinearSolveError> {
        // Equilibrate: columns by the unknowns' scales, rows by their largest entry. The
        // entries span ~15 decades (valve conductance vs. body mass), and without this the
        // LU's backward error shows up in the exactly-linear mass balance.
        let b = &mut *self.bdf;
        let n = self.old.len();
        let mut jacobian = &b.d_y + &b.d_ydot * self.c;
        for j in 0..n {
            let s = self.dae.scale(j);
            jacobian.column_mut(j).scale_mut(s);
        }
        for i in 0..n {
            let row_max = jacobian.row(i).amax();
            b.row_scales[i] = row_max;
            if row_max > 0.0 {
                jacobian.row_mut(i).scale_mut(1.0 / row_max);
            }
        }
        b.lu = Some(jacobian.lu());
        Ok(())
    }

    fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LinearSolveError> {
        let b = &*self.bdf;
        let n = rhs.len();
        let mut v = DVector::from_column_slice(rhs);
        for i in 0..n {
            if b.row_scales[i] > 0.0 {
                v[i] /= b.row_scales[i];
            }
        }
        let delta =
            b.lu.as_ref()
                .expect("factorised before solving")
                .solve(&v)
                .ok_or(LinearSolveError::Singular)?;
        for j in 0..n {
            rhs[j] = delta[j] * self.dae.scale(j);
        }
        Ok(())
    }

    fn update_norm(&self, delta: &[f64], y: &[f64]) -> (f64, usize) {
        let mut norm = 0.0;
        let mut worst = 0;
        for i in 0..y.len() {
            let scaled = delta[i].abs() / (self.dae.scale(i) + y[i].abs());
            // NaN updates count as worst, so they cannot pass the test.
            if scaled > norm || scaled.is_nan() {
                norm = scaled;
                worst = i;
            }
        }
        (norm, worst)
    }
}

impl Bdf2 {
    pub fn new(dimension: usize) -> Self {
        Self {
            d_y: DMatrix::zeros(dimension, dimension),
            d_ydot: DMatrix::zeros(dimension, dimension),
            ydot: vec![0.0; dimension],
            lu: None,
            row_scales: vec![0.0; dimension],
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
        let (a0, a2) = coefficients(step, previous.map(|p| p.step));
        let hist: Vec<f64> = match previous {
            None => vec![0.0; n],
            Some(prev) => state
                .iter()
                .zip(prev.state)
                .map(|(yn, ynm1)| -a2 * (yn - ynm1) / step)
                .collect(),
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
        let NewtonInfo {
            iterations,
            update_norm,
            ..
        } = newton::solve(
            &mut StepSystem {
                dae: system,
                bdf: self,
                time,
                c,
                old: &old,
                hist: &hist,
            },
            &mut y,
            params,
            time,
        )?;
        for i in 0..n {
            self.ydot[i] = c * (y[i] - old[i]) + hist[i];
        }
        state.copy_from_slice(&y);
        Ok((
            &self.ydot,
            StepInfo {
                iterations,
                update_norm,
            },
        ))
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
