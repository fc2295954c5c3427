//! Leaf helpers that every physics component shares: the water, the reference robot's numbers
//! ([`robot`]), parameter problems and their error, and the smooth switching functions of the
//! fluid laws, and the Gauss-Legendre rule. Imports nothing of the crate; `case/` may import it
//! (both are leaves).

use thiserror::Error;

/// Water density at 20 °C, kg/m³: the default of `fluid.density` and of [`WaterParams`].
pub const WATER_DENSITY: f64 = 1000.0;
/// Dynamic viscosity of water at 20 °C, Pa s: the default of `fluid.viscosity` and of
/// [`WaterParams`].
pub const WATER_VISCOSITY: f64 = 1.0e-3;

/// The reference robot (Serchi et al. 2013, Table I), its wall material and the slice the ring
/// model stands for. Each number is both the default of a case key (`case/schema.rs`) and the
/// `Default` of a physics Params field; it is written once here because `case/` must not
/// import physics and physics must not import `case/` (the rule is in `setup.rs`'s module doc).
pub mod robot {
    /// Dry mass M of silicone and mechanical parts, kg (Table I).
    pub const BODY_MASS: f64 = 0.550;
    /// Overall body length, m (Table I).
    pub const BODY_LENGTH: f64 = 0.210;
    /// Outer radius of the cylindrical body, m (Table I: 80 mm diameter).
    pub const BODY_OUTER_RADIUS: f64 = 0.040;
    /// Drag coefficient C_d on the frontal area (paper, Sec. VI).
    pub const DRAG_COEFFICIENT: f64 = 0.8;
    /// Water in the chamber at rest V_c0, m³: the outer volume of the 210 x 80 mm torpedo
    /// (0.92 l) less the solid volume 550 g / 1.1 g/cm³ (assumed, not in the paper).
    pub const CHAMBER_VOLUME: f64 = 4.2e-4;
    /// Wall thickness h, m (paper, Sec. III).
    pub const WALL_THICKNESS: f64 = 0.005;
    /// Axial width w_eff of the wall slice the ring stands for, m: the full 28 mm stroke of the
    /// ring (A/A₀ = 0.1925 at 64 elements) then expels the measured 100 ml,
    /// 1e-4 / (0.8075 π 0.035²) = 0.0322, rounded.
    pub const WALL_EFFECTIVE_WIDTH: f64 = 0.032;
    /// Shear correction factor k_s of the wall's rectangular section.
    pub const SHEAR_CORRECTION: f64 = 5.0 / 6.0;
    /// Ring elements of the finite-element wall.
    pub const RING_ELEMENTS: usize = 64;
    /// Refinement n of the shell's capsule mesh (16 n elements around): the coarsest on which
    /// the 5 mm attachment patch is resolved (docs/validation.md §7.8).
    pub const SHELL_REFINEMENT: usize = 4;
    /// Radius of the wall patch each cable of the shell is tied over, m [E]: a knot or washer
    /// about the wall's thickness; the paper gives none.
    pub const SHELL_ATTACHMENT_RADIUS: f64 = 0.005;
    /// Gauss points through the shell's thickness: the ring's section law takes 8; with 2 the
    /// lobes' bending at large strain is under-integrated (docs/validation.md §7.8).
    pub const SHELL_THICKNESS_POINTS: usize = 8;
    /// Fourier modes n = 1..=N of the wall's radial displacement that carry the water's added
    /// mass (`structure::added_mass`): N = 4 reaches the 4-cable lobe mode; 8 and 16 change
    /// no swim metric in the fourth digit and cost 20-45 % more per step (docs/validation.md
    /// §2.9).
    pub const ADDED_MASS_MODES: usize = 4;
    /// Cables, equispaced from 0 (paper).
    pub const CABLES: usize = 4;
    /// EcoFlex 00-30 neo-Hookean shear modulus μ, Pa (fit, physics-data.md).
    pub const ECOFLEX_SHEAR_MODULUS: f64 = 16.0e3;
    /// EcoFlex 00-30 density ρ_s, kg/m³ (datasheet).
    pub const ECOFLEX_DENSITY: f64 = 1070.0;
    /// Kelvin-Voigt viscosity η of the wall, Pa s (Renda et al. 2018).
    pub const ECOFLEX_VISCOSITY: f64 = 500.0;
    /// Rod length l on the gearmotor shaft, m (Table I).
    pub const ROD_LENGTH: f64 = 0.014;
    /// Rod angular velocity w, rad/s (Table II test 1, the paper's model value for the test
    /// labelled 1.88 Hz).
    pub const ROD_ANGULAR_VELOCITY: f64 = 3.76;

    /// The two points of the GM12A gearmotor's line in Table I: (voltage V, unloaded speed
    /// rad/s, stall torque N m) at 3 V (85 rpm, 0.110 N m) and at 6 V (169 rpm, 0.192 N m).
    pub const GEARMOTOR_TABLE_I: [(f64, f64, f64); 2] = [
        (3.0, 85.0 * std::f64::consts::TAU / 60.0, 0.110),
        (6.0, 169.0 * std::f64::consts::TAU / 60.0, 0.192),
    ];
    /// Highest motor voltage a case may ask for, V: the robot's two 3.7 V LiPo cells (Sec. III)
    /// charged full (2 × 4.2 V); the tests ran at "about 8 V and 6.5 V" (Sec. IV).
    pub const GEARMOTOR_MAX_VOLTAGE: f64 = 8.4;

    /// The gearmotor at `voltage` V, as (unloaded speed ω₀ rad/s, stall torque τ_s N m): the
    /// straight line through the two points of Table I, ω₀ = 85 + 28 (V − 3) rpm and
    /// τ_s = 0.110 + 0.02733 (V − 3) N m. Between 3 and 6 V an interpolation; above 6 V (the
    /// tests' 6.5 and 8 V) an extrapolation, which is what a permanent-magnet DC motor's
    /// back-EMF and winding resistance give while friction and saturation stay small
    /// (docs/physics.md, "Which rod speed").
    pub fn gearmotor_at_voltage(voltage: f64) -> (f64, f64) {
        let [(v0, w0, t0), (v1, w1, t1)] = GEARMOTOR_TABLE_I;
        let s = (voltage - v0) / (v1 - v0);
        (w0 + s * (w1 - w0), t0 + s * (t1 - t0))
    }

    /// The `n` equispaced cable attachment angles from 0, rad.
    pub fn equispaced_angles(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| std::f64::consts::TAU * i as f64 / n as f64)
            .collect()
    }
}

/// One problem found by a `validate()`: (field name, message).
pub type ParamProblem = (&'static str, String);

/// Properties of the (incompressible) water.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaterParams {
    /// Density ρ (kg/m³). Default 1000 (fresh water near 20 °C). Valid: > 0.
    pub density: f64,
    /// Dynamic viscosity μ (Pa s). Default 1.0e-3 (water at 20 °C). Valid: > 0.
    pub viscosity: f64,
}

impl Default for WaterParams {
    fn default() -> Self {
        Self {
            density: WATER_DENSITY,
            viscosity: WATER_VISCOSITY,
        }
    }
}

impl WaterParams {
    /// Problems with the parameters, empty when valid.
    pub fn validate(&self) -> Vec<ParamProblem> {
        let mut problems = Vec::new();
        positive(&mut problems, "density", self.density);
        positive(&mut problems, "viscosity", self.viscosity);
        problems
    }
}

/// Errors of the physics components' constructors.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamError {
    /// A Params struct failed `validate()`.
    #[error("invalid {component} parameters: {}", describe_problems(.problems))]
    InvalidParams {
        component: &'static str,
        problems: Vec<ParamProblem>,
    },
}

/// Turns a non-empty problem list into an error.
pub(crate) fn check(
    component: &'static str,
    problems: Vec<ParamProblem>,
) -> Result<(), ParamError> {
    if problems.is_empty() {
        Ok(())
    } else {
        Err(ParamError::InvalidParams {
            component,
            problems,
        })
    }
}

fn describe_problems(problems: &[ParamProblem]) -> String {
    problems
        .iter()
        .map(|(field, message)| format!("{field}: {message}"))
        .collect::<Vec<_>>()
        .join("; ")
}

pub(crate) fn positive(problems: &mut Vec<ParamProblem>, field: &'static str, value: f64) {
    if !(value.is_finite() && value > 0.0) {
        problems.push((field, format!("must be finite and > 0, got {value}")));
    }
}

pub(crate) fn non_negative(problems: &mut Vec<ParamProblem>, field: &'static str, value: f64) {
    if !(value.is_finite() && value >= 0.0) {
        problems.push((field, format!("must be finite and >= 0, got {value}")));
    }
}

/// Smooth positive part ½(x + sqrt(x² + ε²)) and its derivative; exact `max(x, 0)` when ε = 0.
pub fn smooth_positive_part(x: f64, epsilon: f64) -> (f64, f64) {
    if epsilon == 0.0 {
        if x > 0.0 {
            (x, 1.0)
        } else {
            (0.0, 0.0)
        }
    } else {
        let r = (x * x + epsilon * epsilon).sqrt();
        (0.5 * (x + r), 0.5 * (1.0 + x / r))
    }
}

/// Smooth step ½(1 + tanh(x/w)) and its derivative; the sharp step when w = 0.
pub fn smooth_step(x: f64, width: f64) -> (f64, f64) {
    if width == 0.0 {
        (if x > 0.0 { 1.0 } else { 0.0 }, 0.0)
    } else {
        let th = (x / width).tanh();
        (0.5 * (1.0 + th), 0.5 * (1.0 - th * th) / width)
    }
}

/// Central finite difference of a scalar function, for the tangent tests.
#[cfg(test)]
pub(crate) fn central_difference(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

/// Deterministic pseudo-random numbers in [−1, 1) (64-bit LCG, fixed seed).
#[cfg(test)]
pub(crate) struct Lcg(u64);

#[cfg(test)]
impl Lcg {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Gauss-Legendre points and weights on [−1, 1], ascending (Newton on the Legendre
/// polynomial): the through-thickness rule of the ring's section law and of the shell.
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut points = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut derivative = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            if n == 1 {
                p1 = x;
                p0 = 1.0;
            }
            derivative = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / derivative;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        points.push((x, 2.0 / ((1.0 - x * x) * derivative * derivative)));
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_helpers_match_their_derivatives() {
        for &x in &[-2.0, -1e-3, 0.0, 1e-3, 3.0] {
            for &eps in &[1e-3, 0.5] {
                let (_, d) = smooth_positive_part(x, eps);
                let fd = central_difference(|x| smooth_positive_part(x, eps).0, x, 1e-7);
                assert!(
                    (d - fd).abs() < 1e-6,
                    "positive part x={x} eps={eps}: {d} vs {fd}"
                );
                let (_, d) = smooth_step(x, eps);
                let fd = central_difference(|x| smooth_step(x, eps).0, x, 1e-8);
                assert!(
                    (d - fd).abs() < 1e-5 * (1.0 + d.abs()),
                    "step x={x}: {d} vs {fd}"
                );
            }
        }
        assert_eq!(smooth_positive_part(-1.0, 0.0), (0.0, 0.0));
        assert_eq!(smooth_positive_part(2.0, 0.0), (2.0, 1.0));
    }

    #[test]
    fn invalid_water_is_reported_with_field_names() {
        let water = WaterParams {
            density: -1.0,
            viscosity: f64::NAN,
        };
        let problems = water.validate();
        assert_eq!(problems.len(), 2);
        assert_eq!(problems[0].0, "density");
        assert_eq!(problems[1].0, "viscosity");
    }

    #[test]
    fn the_gearmotor_line_passes_through_table_i_and_extrapolates_linearly() {
        let rpm = |w: f64| w * 60.0 / std::f64::consts::TAU;
        let at = |v: f64| {
            let (w, t) = robot::gearmotor_at_voltage(v);
            (rpm(w), t)
        };
        for (v, speed, torque) in [
            (3.0, 85.0, 0.110),
            (6.0, 169.0, 0.192),
            (6.5, 183.0, 0.110 + 3.5 * 0.082 / 3.0),
            (8.0, 225.0, 0.110 + 5.0 * 0.082 / 3.0),
        ] {
            let (s, t) = at(v);
            assert!((s - speed).abs() < 1e-9, "{v} V: {s} rpm");
            assert!((t - torque).abs() < 1e-12, "{v} V: {t} N m");
        }
    }
}
