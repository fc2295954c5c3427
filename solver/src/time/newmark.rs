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
