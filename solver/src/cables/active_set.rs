//! The one active-set rule of the tension-only cables.
//!
//! A cable is a unilateral constraint: gap g = L_free − |x − O| ≥ 0, tension T ≥ 0, T g = 0.
//! Every solver (statics, wall-only dynamics, the coupled model) solves with a fixed set of
//! taut cables (g = 0 enforced, T free) and slack ones (T = 0), then updates the set:
//!
//! ```text
//! taut  and T < −tension_tolerance   →  slack   (the cable would push)
//! slack and g < −gap_tolerance       →  taut    (the attachment is beyond the free length)
//! ```
//!
//! and solves again until nothing changes. The tolerances (N and m) keep round-off from
//! toggling a cable that sits exactly at the switch; [`ActiveSetRule::EXACT`] has none.

/// Tolerances of the active-set update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveSetRule {
    /// A taut cable is released below −tension_tolerance (N).
    pub tension_tolerance: f64,
    /// A slack cable is engaged below −gap_tolerance (m).
    pub gap_tolerance: f64,
}

impl ActiveSetRule {
    /// No tolerance: release at T < 0, engage at g < 0.
    pub const EXACT: Self = Self {
        tension_tolerance: 0.0,
        gap_tolerance: 0.0,
    };

    /// Updates `taut` from the tensions and gaps of a solve; `released(i)` is called for every
    /// cable let go (e.g. to zero its tension in the next initial iterate). Returns whether
    /// anything changed.
    pub fn update(
        &self,
        taut: &mut [bool],
        tension: impl Fn(usize) -> f64,
        gap: impl Fn(usize) -> f64,
        mut released: impl FnMut(usize),
    ) -> bool {
        let mut changed = false;
        for (i, t) in taut.iter_mut().enumerate() {
            if *t && tension(i) < -self.tension_tolerance {
                *t = false;
                released(i);
                changed = true;
            } else if !*t && gap(i) < -self.gap_tolerance {
                *t = true;
                changed = true;
            }
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn releases_pushing_cables_and_engages_stretched_ones_beyond_the_tolerances() {
        let rule = ActiveSetRule {
            tension_tolerance: 1e-9,
            gap_tolerance: 1e-12,
        };
        let tensions = [-1.0, -1e-10, 2.0, 0.0, 0.0];
        let gaps = [0.0, 0.0, 0.0, -1e-6, -1e-13];
        let mut taut = [true, true, true, false, false];
        let mut released = Vec::new();
        let changed = rule.update(
            &mut taut,
            |i| tensions[i],
            |i| gaps[i],
            |i| released.push(i),
        );
        assert!(changed);
        assert_eq!(taut, [false, true, true, true, false]);
        assert_eq!(released, [0]);
        let again = rule.update(&mut taut, |_| 1.0, |_| 1.0, |_| {});
        assert!(!again, "a settled set does not change");
    }
}
