//! Inflow check valve in the side wall (the paper's crescent-shaped flap, section III).
//!
//! Pressure difference across the valve, positive when it drives water *into* the chamber:
//! Δp = p_amb − p_c (gauge; p_amb is the ambient at the valve, 0 by default).
//!
//! Opening y ∈ [0, 1] follows a first-order lag towards a static target:
//!
//! ```text
//! r_y = τ dy/dt − (y*(Δp) − y) = 0
//! y*(Δp) = [s(Δp − Δp_crack) − s(Δp − Δp_open)] / (Δp_open − Δp_crack),
//! s(x) = w ln(1 + e^{x/w})       (softplus; w → 0 gives the exact ramp 0 … 1)
//! ```
//!
//! so the area is closed below the cracking pressure, rises linearly with Δp − Δp_crack and
//! saturates at full opening Δp_open; the corners are rounded over w (Pa) for Newton.
//! Area A(y) = A_leak + y A_max (the leakage path is always open).
//!
//! Flow (orifice law with a laminar blend, Simscape-style):
//!
//! ```text
//! r_v = Q_v − C_d A(y) sqrt(2/ρ) Δp / (Δp² + Δp_lam²)^{1/4} = 0
//! Δp_lam = ½ρ (Re_cr μ / (ρ C_d D_h))²,   D_h = sqrt(4 A_max/π)
//! ```
//!
//! For |Δp| ≫ Δp_lam this is Q = C_d A sqrt(2|Δp|/ρ) sign(Δp), i.e. a loss coefficient 1/C_d²
//! on the orifice velocity; for |Δp| ≪ Δp_lam it is linear (laminar) with the finite slope
//! dQ/dΔp(0) = C_d A sqrt(2/ρ)/sqrt(Δp_lam). Q is C∞ and odd in Δp, so the flow passes through
//! zero continuously and differentiably (backward leakage when the chamber is pressurised).
//!
//! Time constant τ: hard check valves open in ~1 ms; this valve is a soft silicone (EcoFlex)
//! flap of a few cm whose opening is limited by its own bending inertia and the added mass of
//! the water it pushes aside, and by the slow elastic return. Its lowest bending frequency is a
//! few Hz to tens of Hz, so τ ≈ 1/(2π f) ≈ 10–50 ms; the default 30 ms is a free parameter to
//! report, to be calibrated (the paper only observes the flap open and close).
//!
//! References: Simscape Fluids "Check Valve" (cracking pressure, linear opening, laminar
//! transition by a critical Reynolds number, first-order opening dynamics) [R]; C_d 0.62 sharp
//! orifice (Idelchik) [V].

use crate::common::{check, non_negative, positive, ParamError, ParamProblem, WaterParams};

/// Check-valve parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveParams {
    /// Cracking pressure Δp_crack (Pa): below it the flap stays shut. Default 10 Pa (a soft
    /// flap held by its own light pre-stress; free parameter). Valid: ≥ 0.
    pub cracking_pressure: f64,
    /// Pressure difference Δp_open (Pa) at which the flap is fully open. Default 100 Pa (free
    /// parameter: an EcoFlex flap a few mm thick and a few cm long bends fully open under
    /// ~1e2 Pa; the refill suctions of the prescribed-volume runs are 50–300 Pa). Valid: >
    /// cracking_pressure.
    pub full_open_pressure: f64,
    /// Open area at full opening A_max (m²). Default 4.0e-4 (4 cm², comparable with the
    /// nozzle's 3.1–7.1 cm²; the crescent's area is not given in the paper). Valid: > 0.
    pub max_area: f64,
    /// Always-open leakage area A_leak (m²). Default 1.0e-6 (1 mm²). Valid: ≥ 0.
    pub leakage_area: f64,
    /// Discharge coefficient C_d (−). Default 0.62 (sharp-edged orifice). Valid: (0, 1].
    pub discharge_coefficient: f64,
    /// Opening/closing time constant τ (s). Default 0.030 (see module docs). Valid: > 0.
    pub time_constant: f64,
    /// Critical Reynolds number of the laminar blend (−). Default 150 [R, Simscape isothermal
    /// liquid orifices]. Valid: > 0.
    pub critical_reynolds: f64,
    /// Ambient pressure outside the valve p_amb (gauge, Pa). Default 0 (the ambient at the body;
    /// the side-wall valve sees the free stream's surface pressure, which is not modelled).
    pub ambient_pressure: f64,
    /// Rounding w of the opening ramp's corners (Pa). Default 0.5 Pa (the closed area at half the
    /// default cracking pressure is then e^-20 of A_max). Valid: ≥ 0.
    pub opening_smoothing: f64,
}

impl Default for ValveParams {
    fn default() -> Self {
        Self {
            cracking_pressure: 10.0,
            full_open_pressure: 100.0,
            max_area: 4.0e-4,
            leakage_area: 1.0e-6,
            discharge_coefficient: 0.62,
            time_constant: 0.030,
            critical_reynolds: 150.0,
            ambient_pressure: 0.0,
            opening_smoothing: 0.5,
        }
    }
}

impl ValveParams {
    /// Problems with the parameters, empty when valid.
    pub fn validate(&self) -> Vec<ParamProblem> {
        let mut p = Vec::new();
        non_negative(&mut p, "cracking_pressure", self.cracking_pressure);
        positive(&mut p, "full_open_pressure", self.full_open_pressure);
        if self.full_open_pressure <= self.cracking_pressure {
            p.push((
                "full_open_pressure",
                format!(
                    "must exceed cracking_pressure ({} Pa), got {} Pa",
                    self.cracking_pressure, self.full_open_pressure
                ),
            ));
        }
        positive(&mut p, "max_area", self.max_area);
        non_negative(&mut p, "leakage_area", self.leakage_area);
        if !(self.discharge_coefficient > 0.0 && self.discharge_coefficient <= 1.0) {
            p.push((
                "discharge_coefficient",
                format!("must be in (0, 1], got {}", self.discharge_coefficient),
            ));
        }
        positive(&mut p, "time_constant", self.time_constant);
        positive(&mut p, "critical_reynolds", self.critical_reynolds);
        non_negative(&mut p, "opening_smoothing", self.opening_smoothing);
        if !self.ambient_pressure.is_finite() {
            p.push((
                "ambient_pressure",
                format!("must be finite, got {}", self.ambient_pressure),
            ));
        }
        p
    }
}

/// Valve flow residual r_v = Q_v − Q(A(y), Δp) and its partials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveFlowResidual {
    pub value: f64,
    /// ∂r_v/∂Q_v = 1.
    pub d_valve_flow: f64,
    /// ∂r_v/∂y (m³/s).
    pub d_opening: f64,
    /// ∂r_v/∂p_c (m³/(s Pa)).
    pub d_chamber_pressure: f64,
}

/// Valve opening residual r_y = τ ẏ − (y*(Δp) − y) and its partials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveOpeningResidual {
    pub value: f64,
    /// ∂r_y/∂y = 1.
    pub d_opening: f64,
    /// ∂r_y/∂ẏ = τ (s).
    pub d_opening_rate: f64,
    /// ∂r_y/∂p_c (1/Pa).
    pub d_chamber_pressure: f64,
}

/// A validated check valve with its derived constants.
#[derive(Clone, Debug, PartialEq)]
pub struct Valve {
    params: ValveParams,
    water: WaterParams,
    laminar_pressure: f64,
}

impl Valve {
    pub fn try_new(params: ValveParams, water: WaterParams) -> Result<Self, ParamError> {
        let mut problems = params.validate();
        problems.extend(water.validate());
        check("valve", problems)?;
        let rho = water.density;
        let hydraulic_diameter = (4.0 * params.max_area / std::f64::consts::PI).sqrt();
        let u_cr = params.critical_reynolds * water.viscosity
            / (rho * params.discharge_coefficient * hydraulic_diameter);
        Ok(Self {
            params,
            water,
            laminar_pressure: 0.5 * rho * u_cr * u_cr,
        })
    }

    pub fn params(&self) -> &ValveParams {
        &self.params
    }

    /// Δp_lam (Pa) of the laminar blend.
    pub fn laminar_pressure(&self) -> f64 {
        self.laminar_pressure
    }

    /// Static target opening y*(Δp) and dy*/dΔp (1/Pa).
    pub fn target_opening(&self, pressure_difference: f64) -> (f64, f64) {
        let p = &self.params;
        let w = p.opening_smoothing;
        let range = p.full_open_pressure - p.cracking_pressure;
        let (a, da) = softplus(pressure_difference - p.cracking_pressure, w);
        let (b, db) = softplus(pressure_difference - p.full_open_pressure, w);
        ((a - b) / range, (da - db) / range)
    }

    /// Open area A(y) = A_leak + y A_max (m²).
    pub fn area(&self, opening: f64) -> f64 {
        self.params.leakage_area + opening * self.params.max_area
    }

    /// Orifice flow Q (m³/s, into the chamber) through `area` (m²) under Δp (Pa), with
    /// ∂Q/∂A and ∂Q/∂Δp.
    pub fn orifice_flow(&self, area: f64, pressure_difference: f64) -> (f64, f64, f64) {
        let c = self.params.discharge_coefficient * (2.0 / self.water.density).sqrt();
        let dp = pressure_difference;
        let s = dp * dp + self.laminar_pressure * self.laminar_pressure;
        let g = dp / s.powf(0.25);
        let dg = (0.5 * dp * dp + self.laminar_pressure * self.laminar_pressure) / s.powf(1.25);
        (c * area * g, c * g, c * area * dg)
    }

    /// Valve flow at opening y with chamber pressure p_c: (Q_v, ∂Q_v/∂y, ∂Q_v/∂p_c).
    pub fn flow(&self, opening: f64, chamber_pressure: f64) -> (f64, f64, f64) {
        let dp = self.params.ambient_pressure - chamber_pressure;
        let (q, dq_da, dq_ddp) = self.orifice_flow(self.area(opening), dp);
        (q, dq_da * self.params.max_area, -dq_ddp)
    }

    /// Power dissipated by the orifice, Q_v Δp ≥ 0 (W), at opening y and chamber pressure p_c.
    pub fn dissipation(&self, opening: f64, chamber_pressure: f64) -> f64 {
        let (q, _, _) = self.flow(opening, chamber_pressure);
        q * (self.params.ambient_pressure - chamber_pressure)
    }

    /// Flow residual, see the module docs.
    pub fn flow_residual(
        &self,
        valve_flow: f64,
        opening: f64,
        chamber_pressure: f64,
    ) -> ValveFlowResidual {
        let (q, dq_dy, dq_dpc) = self.flow(opening, chamber_pressure);
        ValveFlowResidual {
            value: valve_flow - q,
            d_valve_flow: 1.0,
            d_opening: -dq_dy,
            d_chamber_pressure: -dq_dpc,
        }
    }

    /// Opening-lag residual, see the module docs.
    pub fn opening_residual(
        &self,
        opening: f64,
        opening_rate: f64,
        chamber_pressure: f64,
    ) -> ValveOpeningResidual {
        let (target, dtarget) =
            self.target_opening(self.params.ambient_pressure - chamber_pressure);
        ValveOpeningResidual {
            value: self.params.time_constant * opening_rate - (target - opening),
            d_opening: 1.0,
            d_opening_rate: self.params.time_constant,
            d_chamber_pressure: dtarget,
        }
    }
}

/// Softplus w ln(1 + e^{x/w}) (stable form) and its derivative; max(x, 0) when w = 0.
fn softplus(x: f64, w: f64) -> (f64, f64) {
    if w == 0.0 {
        return if x > 0.0 { (x, 1.0) } else { (0.0, 0.0) };
    }
    let z = x / w;
    let value = x.max(0.0) + w * (-z.abs()).exp().ln_1p();
    let slope = if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    };
    (value, slope)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::central_difference;
    use crate::time::bdf::{Bdf2, DaeSystem, History, NewtonParams};
    use nalgebra::DMatrix;

    fn valve() -> Valve {
        Valve::try_new(ValveParams::default(), WaterParams::default()).unwrap()
    }

    #[test]
    fn below_cracking_pressure_only_leakage_flows() {
        let v = valve();
        let p = v.params;
        // Suction of half the cracking pressure, valve at its static opening.
        let dp = 0.5 * p.cracking_pressure;
        let (y, _) = v.target_opening(dp);
        let (q, _, _) = v.flow(y, -dp);
        let leak = p.discharge_coefficient * p.leakage_area * (2.0 * dp / 1000.0).sqrt();
        let rel = (q - leak) / leak;
        println!("dp {dp} Pa: y* = {y:.3e}, Q = {q:.6e} m3/s, leakage-only {leak:.6e}, rel diff {rel:.2e}");
        assert!(y < 1e-6, "opening below cracking {y}");
        assert!(rel.abs() < 1e-3, "flow {q} vs leakage {leak}");
        // Well below (and for outward pressure) the flap is closed to 1e-12.
        assert!(v.target_opening(0.0).0 < 1e-4);
        assert!(v.target_opening(-500.0).0 < 1e-12);
    }

    #[test]
    fn steady_flow_matches_orifice_bernoulli() {
        // Fully open: Δp = (1/C_d²) ½ρ (Q/A)², i.e. Q = C_d A sqrt(2Δp/ρ), A = A_max + A_leak.
        let v = valve();
        let p = v.params;
        for dp in [600.0, 1000.0, 3000.0] {
            let (y, _) = v.target_opening(dp);
            let (q, _, _) = v.flow(y, -dp);
            let exact = p.discharge_coefficient
                * (p.max_area + p.leakage_area)
                * (2.0 * dp / 1000.0).sqrt();
            let rel = (q - exact) / exact;
            println!("dp {dp} Pa: Q {q:.8e} vs Bernoulli {exact:.8e}, rel {rel:.2e}");
            // The laminar blend factor (1 + (Δp_lam/Δp)²)^(-1/4) is the only difference:
            // −2.3e-9 at 600 Pa.
            let blend = (1.0 + (v.laminar_pressure() / dp).powi(2)).powf(-0.25) - 1.0;
            assert!((rel - blend).abs() < 1e-12, "rel {rel} vs blend {blend}");
            assert!(rel.abs() < 1e-8, "rel {rel}");
        }
        // Half way up the ramp the area is half (plus leakage).
        let mid = 0.5 * (p.cracking_pressure + p.full_open_pressure);
        assert!((v.target_opening(mid).0 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn flow_is_continuous_and_differentiable_through_zero() {
        let v = valve();
        let area = v.area(0.3);
        let (_, _, slope0) = v.orifice_flow(area, 0.0);
        assert!(slope0.is_finite() && slope0 > 0.0);
        let dl = v.laminar_pressure();
        println!("Δp_lam = {dl:.4e} Pa, dQ/dΔp(0) = {slope0:.4e} m3/(s Pa)");
        // Derivative by finite differences left of, at and right of zero, several scales.
        for &dp in &[-1e-2 * dl, -1e-6, 0.0, 1e-6, 1e-2 * dl, dl, 10.0 * dl] {
            let (_, _, d) = v.orifice_flow(area, dp);
            let h = 1e-4 * dl;
            let fd = central_difference(|x| v.orifice_flow(area, x).0, dp, h);
            let rel = (d - fd).abs() / d.abs();
            assert!(rel < 1e-6, "dp {dp}: {d:e} vs {fd:e}");
        }
        // One-sided slopes at zero agree (no kink).
        let h = 1e-6 * dl;
        let right = (v.orifice_flow(area, h).0 - v.orifice_flow(area, 0.0).0) / h;
        let left = (v.orifice_flow(area, 0.0).0 - v.orifice_flow(area, -h).0) / h;
        println!("one-sided slopes at 0: left {left:.8e}, right {right:.8e}");
        assert!(((right - left) / slope0).abs() < 1e-9);
        assert_eq!(v.orifice_flow(area, 0.0).0, 0.0);
    }

    #[test]
    fn residual_partials_match_finite_differences() {
        let v = valve();
        for &(qv, y, pc) in &[
            (1e-4, 0.4, -300.0),
            (0.0, 0.01, -21.0),
            (0.0, 0.9, 5.0),
            (2e-5, 0.2, -510.0),
        ] {
            let r = v.flow_residual(qv, y, pc);
            let fd_y = central_difference(|x| v.flow_residual(qv, x, pc).value, y, 1e-6);
            let fd_pc = central_difference(|x| v.flow_residual(qv, y, x).value, pc, 1e-5);
            let fd_q = central_difference(|x| v.flow_residual(x, y, pc).value, qv, 1e-8);
            assert!(
                (r.d_opening - fd_y).abs() <= 1e-6 * r.d_opening.abs() + 1e-16,
                "y: {} vs {fd_y}",
                r.d_opening
            );
            assert!(
                (r.d_chamber_pressure - fd_pc).abs() <= 1e-5 * r.d_chamber_pressure.abs() + 1e-16,
                "pc: {} vs {fd_pc}",
                r.d_chamber_pressure
            );
            assert!((r.d_valve_flow - fd_q).abs() < 1e-8);
            let (yd, tau) = (0.7, v.params.time_constant);
            let o = v.opening_residual(y, yd, pc);
            let fd_y = central_difference(|x| v.opening_residual(x, yd, pc).value, y, 1e-6);
            let fd_yd = central_difference(|x| v.opening_residual(y, x, pc).value, yd, 1e-6);
            let fd_pc = central_difference(|x| v.opening_residual(y, yd, x).value, pc, 1e-4);
            assert!(
                (o.d_opening - fd_y).abs() < 1e-8,
                "y: {} vs {fd_y}",
                o.d_opening
            );
            assert!(
                (o.d_opening_rate - tau).abs() < 1e-15 && (fd_yd - tau).abs() < 1e-9,
                "yd: {fd_yd}"
            );
            assert!(
                (o.d_chamber_pressure - fd_pc).abs() <= 1e-6 * o.d_chamber_pressure.abs() + 1e-10,
                "pc: {} vs {fd_pc}",
                o.d_chamber_pressure
            );
        }
    }

    #[test]
    fn invalid_params_name_their_fields() {
        let err = Valve::try_new(
            ValveParams {
                full_open_pressure: 10.0,
                discharge_coefficient: 1.5,
                ..ValveParams::default()
            },
            WaterParams::default(),
        )
        .unwrap_err();
        let ParamError::InvalidParams { problems, .. } = err;
        let fields: Vec<_> = problems.iter().map(|p| p.0).collect();
        assert_eq!(fields, vec!["full_open_pressure", "discharge_coefficient"]);
        let shown = format!(
            "{}",
            Valve::try_new(
                ValveParams {
                    time_constant: 0.0,
                    ..ValveParams::default()
                },
                WaterParams::default()
            )
            .unwrap_err()
        );
        assert!(shown.contains("time_constant"), "{shown}");
    }

    /// The opening lag alone under a constant chamber pressure.
    struct Lag {
        valve: Valve,
        chamber_pressure: f64,
    }

    impl DaeSystem for Lag {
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
            let o = self
                .valve
                .opening_residual(y[0], yd[0], self.chamber_pressure);
            r[0] = o.value;
            dy[(0, 0)] = o.d_opening;
            dyd[(0, 0)] = o.d_opening_rate;
        }
        fn scale(&self, _i: usize) -> f64 {
            1.0
        }
    }

    #[test]
    fn opening_follows_the_first_order_lag() {
        // A suction step well past full opening: y* = 1, y(t) = 1 − e^{−t/τ}; 63.2 % at τ.
        let lag = Lag {
            valve: valve(),
            chamber_pressure: -1000.0,
        };
        let tau = lag.valve.params.time_constant;
        assert!((lag.valve.target_opening(1000.0).0 - 1.0).abs() < 1e-15);
        let steps_per_tau = 1000;
        let h = tau / steps_per_tau as f64;
        let mut bdf = Bdf2::new(1);
        let mut y = vec![0.0];
        let mut prev: Option<Vec<f64>> = None;
        let mut worst = 0.0_f64;
        let mut at_tau = 0.0;
        for k in 1..=3 * steps_per_tau {
            let old = y.clone();
            let history = prev.as_ref().map(|s| History { state: s, step: h });
            bdf.step(
                &lag,
                k as f64 * h,
                h,
                &mut y,
                history,
                &NewtonParams::default(),
            )
            .unwrap();
            prev = Some(old);
            let t = k as f64 * h;
            worst = worst.max((y[0] - (1.0 - (-t / tau).exp())).abs());
            if k == steps_per_tau {
                at_tau = y[0];
            }
        }
        println!("τ = {tau} s: y(τ) = {at_tau:.6} (1 − 1/e = {:.6}), max |y − (1 − e^(−t/τ))| = {worst:.2e} over 3τ", 1.0 - (-1.0f64).exp());
        assert!((at_tau - (1.0 - (-1.0f64).exp())).abs() < 1e-5);
        assert!(worst < 1e-5);
    }
}
