//! Rod kinematics (Serchi et al. 2013, eqs. 7-8).
//!
//! The cables are fixed to the tip of a rod of length l on the gearmotor shaft and run through
//! the fairlead, which sits on the shaft axis. At rod angle α (α = 0: tip at the fairlead, all
//! cables at full length) the tip is a chord 2 l sin(α/2) away from the fairlead, so every cable
//! is shortened by
//!
//! ```text
//! c_rod(α) = 2 l |sin(α/2)|,        dc_rod/dα = l cos(α/2) sign(sin(α/2)),
//! ```
//!
//! which peaks at 2 l for α = π (Table I: 28 mm = 2 x 14 mm) and is 2π-periodic. With a prescribed
//! angular velocity w, α = w t (eq. 8). Units: m, rad.

use std::f64::consts::TAU;

/// Cable contraction c_rod = 2 l |sin(α/2)| for a rod of length `rod_length` at angle `angle`.
pub fn contraction(rod_length: f64, angle: f64) -> f64 {
    2.0 * rod_length * (0.5 * angle).sin().abs()
}

/// dc_rod/dα; on the kink at α = 0 (mod 2π) the value of the pulling side is returned.
pub fn contraction_slope(rod_length: f64, angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    rod_length * (0.5 * a).cos()
}

/// c(α) = 2 l |sin(α/2)| and its first two derivatives in α, from one `sin_cos` (the
/// pulling-side values on the kink at α = 0 mod 2π): what a Newton on the rod angle needs.
pub fn contraction_derivatives(rod_length: f64, angle: f64) -> [f64; 3] {
    let a = angle.rem_euclid(TAU);
    let (s, c) = (0.5 * a).sin_cos();
    [2.0 * rod_length * s, rod_length * c, -0.5 * rod_length * s]
}

/// Whether the rod is releasing the cables (π < α < 2π mod 2π) rather than pulling them.
pub fn is_releasing(angle: f64) -> bool {
    angle.rem_euclid(TAU) > std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn full_stroke_is_twice_the_rod() {
        assert_eq!(contraction(0.014, 0.0), 0.0);
        assert!((contraction(0.014, PI) - 0.028).abs() < 1e-15);
        assert!((contraction(0.014, 2.0 * PI + 0.3) - contraction(0.014, 0.3)).abs() < 1e-15);
    }

    #[test]
    fn derivatives_agree_with_contraction_and_slope() {
        for &a in &[0.1, 1.0, 2.5, 3.5, 5.0, 6.2, 9.0] {
            let [c, dc, ddc] = contraction_derivatives(0.014, a);
            assert!((c - contraction(0.014, a)).abs() < 1e-15, "α = {a}");
            assert!((dc - contraction_slope(0.014, a)).abs() < 1e-15, "α = {a}");
            let h = 1e-5;
            let fd =
                (contraction_slope(0.014, a + h) - contraction_slope(0.014, a - h)) / (2.0 * h);
            assert!((fd - ddc).abs() < 1e-9, "α = {a}");
        }
    }

    /// The rod releases the cables exactly where the contraction falls with the angle
    /// (dc/dα < 0), over every turn, and pulls where it rises.
    #[test]
    fn releasing_is_where_the_contraction_falls() {
        for k in 0..400 {
            let a = -4.0 * PI + (k as f64 + 0.5) * (8.0 * PI / 400.0);
            let h = 1e-6;
            let falling = contraction(0.014, a + h) < contraction(0.014, a - h);
            assert_eq!(is_releasing(a), falling, "α = {a}");
        }
    }

    #[test]
    fn slope_matches_finite_difference() {
        for &a in &[0.1, 1.0, 2.5, 3.5, 5.0, 6.2] {
            let h = 1e-6;
            let fd = (contraction(0.014, a + h) - contraction(0.014, a - h)) / (2.0 * h);
            assert!((fd - contraction_slope(0.014, a)).abs() < 1e-9, "α = {a}");
        }
    }
}
