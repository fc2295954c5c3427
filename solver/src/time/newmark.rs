//! Newmark's method for M q̈ + f(q, q̇) = 0, the wall-only dynamics' integrator.
//!
//! With parameters (β, γ) and step h, the new level is written through the predictors
//!
//! ```text
//! q* = q_n + h q̇_n + h² (½ − β) q̈_n,     v* = q̇_n + h (1 − γ) q̈_n,
//! q̈_{n+1} = (q_{n+1} − q*)/(β h²),       q̇_{n+1} = v* + γ h q̈_{n+1},
//! ```
//!
//! so the step's unknown is q_{n+1} alone: the inertia is M (q − q*)/(β h²) and the velocity
//! v* + (γ/(β h)) (q − q*). The trapezoidal rule (β, γ) = (¼, ½) is second order and
//! conserves energy for linear systems; unconditional stability needs γ ≥ ½ and
//! β ≥ (γ + ½)²/4.

/// The generalised-α method (Chung & Hulbert 1993) in the form of Arnold & Brüls (2007,
/// *Multibody System Dynamics* 18:185) for M q̈ + f(q, q̇) + Gᵀλ = 0, g(q) = 0: the equations
/// hold at t_{n+1} with the true acceleration a_{n+1}, and Newmark's update runs on an
/// auxiliary acceleration ā,
///
/// ```text
/// (1 − α_m) ā_{n+1} + α_m ā_n = (1 − α_f) a_{n+1} + α_f a_n,
/// q_{n+1} = q_n + h q̇_n + h² (½ − β) ā_n + h² β ā_{n+1},   q̇_{n+1} = q̇_n + h (1 − γ) ā_n + h γ ā_{n+1}.
/// ```
///
/// So the step's unknown is again q_{n+1}: ā_{n+1} = (q_{n+1} − q*)/(β h²) with Newmark's
/// predictors of (q_n, q̇_n, ā_n), and the inertia M a_{n+1} = M c (q_{n+1} − q**) with
/// c = (1 − α_m)/((1 − α_f) β h²) and q** = q* − β h² (α_m ā_n − α_f a_n)/(1 − α_m).
/// From the spectral radius ρ∞ ∈ [0, 1] at infinite frequency: α_m = (2ρ∞ − 1)/(ρ∞ + 1),
/// α_f = ρ∞/(ρ∞ + 1), γ = ½ − α_m + α_f, β = ¼ (1 − α_m + α_f)²: second order for every ρ∞,
/// unconditionally stable, and the constraint forces λ converge with order 2 instead of
/// oscillating (Arnold & Brüls, Theorem 2). ρ∞ = 1 is the trapezoidal rule exactly
/// (α_m = α_f = ½, ā = a, bitwise): no numerical dissipation, and the multipliers of held
/// constraints flip between two values from step to step; ρ∞ < 1 damps that Nyquist mode by
/// ρ∞ per step.
/// The wall-only dynamics' default spectral radius ρ∞ (docs/physics.md §4.6): the held
/// cables' step-to-step mode decays by 0.9 per step, below 1e-6 within the 300 steps of a 3 s
/// run at 10 ms.
pub const DEFAULT_SPECTRAL_RADIUS: f64 = 0.9;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneralisedAlpha {
    pub alpha_m: f64,
    pub alpha_f: f64,
    pub beta: f64,
    pub gamma: f64,
    pub step: f64,
}

impl GeneralisedAlpha {
    /// The parameters of spectral radius `rho_inf` (clamped to [0, 1]) for a step `step`.
    pub fn new(rho_inf: f64, step: f64) -> Self {
        let r = rho_inf.clamp(0.0, 1.0);
        let alpha_m = (2.0 * r - 1.0) / (r + 1.0);
        let alpha_f = r / (r + 1.0);
        let d = 1.0 - alpha_m + alpha_f;
        Self {
            alpha_m,
            alpha_f,
            beta: 0.25 * d * d,
            gamma: 0.5 - alpha_m + alpha_f,
            step,
        }
    }

    fn newmark(&self) -> Newmark {
        Newmark {
            beta: self.beta,
            gamma: self.gamma,
            step: self.step,
        }
    }

    /// Newmark's predictors (q*, v*) from (q_n, q̇_n, ā_n).
    pub fn predictors(&self, q: &[f64], v: &[f64], aux: &[f64]) -> (Vec<f64>, Vec<f64>) {
        self.newmark().predictors(q, v, aux)
    }

    /// c = (1 − α_m)/((1 − α_f) β h²): the factor of the inertia M (q − q**).
    pub fn inertia_factor(&self) -> f64 {
        (1.0 - self.alpha_m) / ((1.0 - self.alpha_f) * self.beta * self.step * self.step)
    }

    /// γ/(β h): ∂q̇_{n+1}/∂q_{n+1}.
    pub fn velocity_factor(&self) -> f64 {
        self.newmark().velocity_factor()
    }

    /// q** = q* − β h² (α_m ā_n − α_f a_n)/(1 − α_m) of one unknown.
    pub fn inertia_predictor(&self, q_star: f64, aux: f64, acceleration: f64) -> f64 {
        let h2 = self.step * self.step;
        q_star
            - self.beta * h2 * (self.alpha_m * aux - self.alpha_f * acceleration)
                / (1.0 - self.alpha_m)
    }

    /// (ā_{n+1}, a_{n+1}, q̇_{n+1}) of one unknown from q_{n+1}, the predictors and
    /// (ā_n, a_n).
    pub fn correct(
        &self,
        q_new: f64,
        q_star: f64,
        v_star: f64,
        aux: f64,
        acceleration: f64,
    ) -> (f64, f64, f64) {
        let (aux_new, v_new) = self.newmark().correct(q_new, q_star, v_star);
        // a = [(1 − α_m) ā_{n+1} + α_m ā_n − α_f a_n]/(1 − α_f), written as ā_{n+1} plus a
        // correction that is exactly zero when α_m = α_f and ā_n = a_n (the trapezoidal rule).
        let a_new = aux_new
            + (self.alpha_m * (aux - aux_new) - self.alpha_f * (acceleration - aux_new))
                / (1.0 - self.alpha_f);
        (aux_new, a_new, v_new)
    }
}

/// Newmark's (β, γ) and one step h.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newmark {
    pub beta: f64,
    pub gamma: f64,
    pub step: f64,
}

impl Newmark {
    /// Whether (β, γ) make the method unconditionally stable (γ ≥ ½, β ≥ (γ + ½)²/4).
    pub fn is_unconditionally_stable(beta: f64, gamma: f64) -> bool {
        gamma >= 0.5 && beta >= 0.25 * (gamma + 0.5).powi(2) - 1e-14
    }

    /// The predictors (q*, v*) from the level (q_n, q̇_n, q̈_n).
    pub fn predictors(&self, q: &[f64], v: &[f64], a: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (h, beta, gamma) = (self.step, self.beta, self.gamma);
        let q_star = (0..q.len())
            .map(|k| q[k] + h * v[k] + h * h * (0.5 - beta) * a[k])
            .collect();
        let v_star = (0..q.len())
            .map(|k| v[k] + h * (1.0 - gamma) * a[k])
            .collect();
        (q_star, v_star)
    }

    /// 1/(β h²): the factor of the inertia M (q − q*).
    pub fn inertia_factor(&self) -> f64 {
        1.0 / (self.beta * self.step * self.step)
    }

    /// γ/(β h): ∂q̇_{n+1}/∂q_{n+1}.
    pub fn velocity_factor(&self) -> f64 {
        self.gamma / (self.beta * self.step)
    }

    /// The new acceleration and velocity of one unknown from its new value and predictors.
    pub fn correct(&self, q_new: f64, q_star: f64, v_star: f64) -> (f64, f64) {
        let a_new = self.inertia_factor() * (q_new - q_star);
        (a_new, v_star + self.gamma * self.step * a_new)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// q̈ = −q from q = 1, q̇ = 0 with the trapezoidal rule, solved exactly per step
    /// (q − q*)/(β h²) + q = 0: second-order accurate and energy conserving.
    fn oscillator(steps: usize) -> (f64, f64) {
        let h = 1.0 / steps as f64;
        let nm = Newmark {
            beta: 0.25,
            gamma: 0.5,
            step: h,
        };
        let (mut q, mut v, mut a) = (1.0, 0.0, -1.0);
        let mut energy_drift: f64 = 0.0;
        for _ in 0..steps {
            let (qs, vs) = nm.predictors(&[q], &[v], &[a]);
            let c = nm.inertia_factor();
            let q_new = c * qs[0] / (c + 1.0);
            let (a_new, v_new) = nm.correct(q_new, qs[0], vs[0]);
            (q, v, a) = (q_new, v_new, a_new);
            energy_drift = energy_drift.max((0.5 * (q * q + v * v) - 0.5).abs());
        }
        ((q - 1f64.cos()).abs(), energy_drift)
    }

    /// q̈ = −q from q = 1, q̇ = 0 with the generalised-α method of spectral radius `rho`:
    /// (error at t = 1, the last ten steps' |a − (−q)|, energy at the end).
    fn alpha_oscillator(rho: f64, steps: usize) -> (f64, f64, f64) {
        let h = 1.0 / steps as f64;
        let ga = GeneralisedAlpha::new(rho, h);
        let (mut q, mut v, mut a) = (1.0, 0.0, -1.0);
        let mut aux = a;
        let mut residual: f64 = 0.0;
        for k in 0..steps {
            let (qs, vs) = ga.predictors(&[q], &[v], &[aux]);
            let qss = ga.inertia_predictor(qs[0], aux, a);
            // c (q − q**) + q = 0.
            let c = ga.inertia_factor();
            let q_new = c * qss / (c + 1.0);
            let (aux_new, a_new, v_new) = ga.correct(q_new, qs[0], vs[0], aux, a);
            (q, v, a, aux) = (q_new, v_new, a_new, aux_new);
            if k + 10 >= steps {
                residual = residual.max((a + q).abs());
            }
        }
        ((q - 1f64.cos()).abs(), residual, 0.5 * (q * q + v * v))
    }

    #[test]
    fn generalised_alpha_is_second_order_and_the_trapezoidal_rule_at_rho_one() {
        for rho in [1.0, 0.9, 0.5, 0.0] {
            let (e1, r1, _) = alpha_oscillator(rho, 50);
            let (e2, _, _) = alpha_oscillator(rho, 100);
            let order = (e1 / e2).log2();
            println!("rho {rho}: error {e1:.3e} -> {e2:.3e}, order {order:.3}");
            assert!((order - 2.0).abs() < 0.1, "rho {rho}: order {order}");
            // The equation holds at t_{n+1} with the true acceleration, to the round-off of
            // c (q − q**), c = 1e4 here (measured up to 9e-13). The α_f weight of `correct`
            // 10 % off makes the method inconsistent: order −0.03 (checked by hand).
            assert!(r1 < 1e-11, "rho {rho}: residual {r1:e}");
        }
        // ρ∞ = 1 is the trapezoidal rule, bitwise; ρ∞ < 1 dissipates (the energy falls).
        assert_eq!(
            alpha_oscillator(1.0, 50).0.to_bits(),
            oscillator(50).0.to_bits()
        );
        let (_, _, e_trap) = alpha_oscillator(1.0, 20);
        let (_, _, e_damped) = alpha_oscillator(0.5, 20);
        assert!(
            (e_trap - 0.5).abs() < 1e-12 && e_damped < 0.5,
            "{e_trap} {e_damped}"
        );
        let ga = GeneralisedAlpha::new(1.0, 0.1);
        assert_eq!(
            (ga.alpha_m, ga.alpha_f, ga.beta, ga.gamma),
            (0.5, 0.5, 0.25, 0.5)
        );
    }

    #[test]
    fn trapezoidal_rule_is_second_order_and_conserves_the_oscillators_energy() {
        let (e1, d1) = oscillator(50);
        let (e2, d2) = oscillator(100);
        let order = (e1 / e2).log2();
        assert!((order - 2.0).abs() < 0.05, "order {order}");
        // Exact for the linear oscillator up to round-off (measured 2e-13 after 100 steps).
        assert!(d1.max(d2) < 1e-12, "energy drift {d1:e} {d2:e}");
        assert!(Newmark::is_unconditionally_stable(0.25, 0.5));
        assert!(!Newmark::is_unconditionally_stable(0.2, 0.5));
    }
}
