//! The shell's recovery law of the lumped model (Serchi et al. 2013, Sec. V and Fig. 6b).
//!
//! Released by the rod, the shell springs back on its own clock; the cable is slack while the
//! shell lags the rod, and the next pull starts only where the rod's profile meets the shell's:
//! the contraction of the attachments is c = max(c_rod, c_shell). The paper calls the law "a
//! simple quadratic function" with a coefficient Ve = 9 "which sets the inflation time of the
//! shell to 0.67 s", and gives neither the quadratic nor its units; softjet keeps the inflation
//! time T as the parameter (a full-stroke recovery from c_max = 2 l to 0 takes T) and offers
//! both quadratics through (0, c_max) and (T, 0), in u = τ/T:
//!
//! ```text
//! decelerating:  c = c_max (1 − u)²      (fast at first, arrives at rest; default)
//! accelerating:  c = c_max (1 − u²)      (starts from rest, arrives at full speed)
//! ```
//!
//! and two readings of the clock τ (see [`RecoveryClock`]): the law as an autonomous ODE that
//! advances the shell from wherever it is, or τ measured from the rod's release at α = π.
//! docs/physics.md discusses the choice; docs/validation.md reports what each does.

/// Which quadratic the recovery follows, in u = τ/T.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecoveryShape {
    /// c = c_max (1 − u)²: fast at first, arriving at rest (an overdamped spring-back).
    Decelerating,
    /// c = c_max (1 − u²): starts from rest, arrives at full speed (constant acceleration).
    Accelerating,
}

/// What the clock τ of the recovery law measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecoveryClock {
    /// The law is autonomous: each step advances the shell from where it is, so a shell held
    /// back by a slowly releasing rod resumes its recovery from the held contraction.
    State,
    /// τ is the time since the rod began to release (α = π); the shell contraction is
    /// max(c_rod, c_shell(τ)).
    Release,
}

/// The recovery law: c_shell(u) = c_max s(u), u = τ/T in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecoveryLaw {
    /// Which quadratic.
    pub shape: RecoveryShape,
    /// What the clock measures.
    pub clock: RecoveryClock,
    /// Contraction at the start of a full-stroke recovery (2 l), m.
    pub full_stroke: f64,
    /// Duration T of a full-stroke recovery, s.
    pub inflation_time: f64,
}

impl RecoveryLaw {
    /// Shell contraction at phase u = τ/T (clamped to [0, 1]), m.
    pub fn contraction_at_phase(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        let s = match self.shape {
            RecoveryShape::Decelerating => (1.0 - u) * (1.0 - u),
            RecoveryShape::Accelerating => 1.0 - u * u,
        };
        self.full_stroke * s
    }

    /// Phase u at which the law passes contraction `c` (the inverse of
    /// [`Self::contraction_at_phase`]; contractions above the full stroke map to u = 0).
    pub fn phase_of(&self, c: f64) -> f64 {
        let s = (c / self.full_stroke).clamp(0.0, 1.0);
        match self.shape {
            RecoveryShape::Decelerating => 1.0 - s.sqrt(),
            RecoveryShape::Accelerating => (1.0 - s).sqrt(),
        }
    }

    /// The autonomous law advanced by `dt` from contraction `c`: exact for the quadratic.
    pub fn advance(&self, c: f64, dt: f64) -> f64 {
        self.contraction_at_phase(self.phase_of(c) + dt / self.inflation_time)
    }

    /// Shell contraction a time `since_release` after the rod's release (release clock).
    pub fn since_release(&self, since_release: f64) -> f64 {
        self.contraction_at_phase(since_release / self.inflation_time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(shape: RecoveryShape) -> RecoveryLaw {
        RecoveryLaw {
            shape,
            clock: RecoveryClock::State,
            full_stroke: 0.028,
            inflation_time: 0.67,
        }
    }

    #[test]
    fn full_recovery_takes_the_inflation_time() {
        for shape in [RecoveryShape::Decelerating, RecoveryShape::Accelerating] {
            let l = law(shape);
            assert_eq!(l.contraction_at_phase(0.0), 0.028);
            assert_eq!(l.since_release(0.67), 0.0);
            assert!(l.since_release(0.66) > 0.0);
            // Stepping the autonomous law in small steps follows the closed-form curve.
            let mut c = 0.028;
            for k in 1..=67 {
                c = l.advance(c, 0.01);
                let exact = l.since_release(0.01 * k as f64);
                assert!(
                    (c - exact).abs() < 1e-12,
                    "{shape:?} at step {k}: {c} vs {exact}"
                );
            }
            assert!(c.abs() < 1e-12);
        }
    }

    #[test]
    fn phase_inverts_contraction() {
        for shape in [RecoveryShape::Decelerating, RecoveryShape::Accelerating] {
            let l = law(shape);
            for k in 0..=10 {
                let u = k as f64 / 10.0;
                assert!((l.phase_of(l.contraction_at_phase(u)) - u).abs() < 1e-12);
            }
        }
    }
}
