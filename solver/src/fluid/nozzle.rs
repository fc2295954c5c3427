//! Nozzle: unsteady quasi-1D Bernoulli on the water column, in both directions.
//!
//! Momentum of the column between the chamber (uniform pressure p_c) and the exit plane
//! (pressure p_e, gauge; the ambient 0 or the vortex over-pressure, chosen by the caller):
//!
//! ```text
//! r_n = I dQ/dt − (p_c − p_e) + Δp_loss(Q) = 0        (Pa)
//! I   = ρ L_eff / A_n,   L_eff = L + δ_in + δ_out,   A_n = π D²/4,   u = Q/A_n
//! ```
//!
//! End corrections (δ = k a, a = D/2): the entrance sits in the chamber wall, which acts as a
//! baffle around it, so it takes the flanged value δ_in = 0.8217 a; the exit is the end of a
//! tube standing in open water, so it takes the unflanged value δ_out = 0.6133 a (Levine &
//! Schwinger). Both are selectable per end ([`EndCorrection`]).
//!
//! Losses, written as Δp_loss = K(u) ½ρ u|u| + Δp_f(u):
//! - outflow (u > 0): entrance loss K_in⁺ (0.5, square-edged entrance from the chamber) plus the
//!   exit loss 1.0: the jet leaves with its dynamic head, which is not recovered as pressure;
//!   steady outflow p_c = (1 + K_in⁺ + f L/D) ½ρu².
//! - inflow (backflow, u < 0): water enters the tube end from the wake with entrance loss K_in⁻
//!   (0.5) and its dynamic head is dissipated in the chamber (exit loss 1.0 again, the sudden
//!   expansion into a large volume); steady inflow −p_c = (1 + K_in⁻ + f L/D) ½ρu².
//! - wall friction over the tube length L: Darcy f(Re), Re = ρ|u|D/μ, laminar 64/Re (the
//!   Poiseuille drop 32 μ L u/D², linear in u) blended by ½(1 + tanh((Re − Re_t)/ΔRe)) into
//!   Blasius 0.3164 Re^-¼ (smooth pipes, Re ≲ 1e5), or a constant f, or none.
//!
//! Regularisation for Newton at Q = 0: |u| → sqrt(u² + ε²) and the direction switch of K is
//! ½(1 + tanh(u/ε)), ε = `regularisation_velocity`; Δp_loss is then C∞ and odd-like around 0.
//! With ε = 0 it is exactly quadratic and still C¹ (d(u|u|)/du = 2|u|).
//!
//! No ram pressure of the free stream is added at the exit: the exit faces downstream (−x) and
//! sits in the body's wake, where the free stream U does not stagnate; the base pressure there
//! is slightly below ambient and not known for this body, so p_e defaults to the ambient 0.
//!
//! Units: SI. References: Idelchik, *Handbook of Hydraulic Resistance* (entrance 0.5, exit 1.0);
//! Levine & Schwinger 1948 (unflanged end correction 0.6133 a); Rayleigh / Norris & Sheng
//! (flanged 0.8217 a); Blasius 1913.

use crate::common::{check, non_negative, positive, ParamError, ParamProblem, WaterParams};

/// End correction of one end of the nozzle, as a length added to the column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EndCorrection {
    /// No correction.
    None,
    /// Unflanged pipe end radiating into open water: 0.6133 a.
    Unflanged,
    /// Pipe end in a large flat baffle: 0.8217 a.
    Flanged,
    /// Given length (m), ≥ 0.
    Length(f64),
}

impl EndCorrection {
    /// The added length (m) for a nozzle of radius `radius` (m).
    pub fn length(&self, radius: f64) -> f64 {
        match *self {
            EndCorrection::None => 0.0,
            EndCorrection::Unflanged => 0.6133 * radius,
            EndCorrection::Flanged => 0.8217 * radius,
            EndCorrection::Length(l) => l,
        }
    }
}

/// Wall-friction law of the nozzle tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrictionModel {
    /// No wall friction.
    None,
    /// Constant Darcy factor f (quadratic in u; used by the closed-form tests).
    ConstantDarcy(f64),
    /// Laminar 64/Re blended into Blasius 0.3164 Re^-¼ around `transition_reynolds` over a
    /// tanh of half-width `transition_width` (both dimensionless).
    LaminarTurbulent {
        transition_reynolds: f64,
        transition_width: f64,
    },
}

/// Nozzle geometry and loss parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NozzleParams {
    /// Tube length L (m). Default 0.020 (Nozzle-1, paper Table II). Valid: > 0.
    pub length: f64,
    /// Tube inner diameter D (m). Default 0.030 (Nozzle-1). Valid: > 0.
    pub diameter: f64,
    /// End correction at the chamber side. Default flanged (the chamber wall is a baffle).
    pub inlet_end_correction: EndCorrection,
    /// End correction at the exit. Default unflanged (tube end in open water).
    pub outlet_end_correction: EndCorrection,
    /// Entrance loss coefficient for outflow, chamber → tube (−). Default 0.5 (square-edged
    /// entrance, Idelchik). Valid: ≥ 0.
    pub outflow_entrance_loss: f64,
    /// Entrance loss coefficient for backflow, wake → tube end (−). Default 0.5 (square-edged;
    /// a thin re-entrant tube end would be 0.8–1.0). Valid: ≥ 0.
    pub inflow_entrance_loss: f64,
    /// Loss of the leaving dynamic head, both directions (−). Default 1.0 (free jet out; sudden
    /// expansion into the chamber in). Valid: ≥ 0.
    pub exit_loss: f64,
    /// Wall friction. Default laminar/Blasius blend at Re_t = 2300, ΔRe = 300.
    pub friction: FrictionModel,
    /// ε of the regularisation at Q = 0 (m/s). Default 1e-4 (far below jet speeds ~1 m/s; the
    /// relative change of the loss at 1 cm/s is 5e-5). Valid: ≥ 0.
    pub regularisation_velocity: f64,
}

impl Default for NozzleParams {
    fn default() -> Self {
        Self {
            length: 0.020,
            diameter: 0.030,
            inlet_end_correction: EndCorrection::Flanged,
            outlet_end_correction: EndCorrection::Unflanged,
            outflow_entrance_loss: 0.5,
            inflow_entrance_loss: 0.5,
            exit_loss: 1.0,
            friction: FrictionModel::LaminarTurbulent {
                transition_reynolds: 2300.0,
                transition_width: 300.0,
            },
            regularisation_velocity: 1e-4,
        }
    }
}

impl NozzleParams {
    /// Problems with the parameters, empty when valid.
    pub fn validate(&self) -> Vec<ParamProblem> {
        let mut p = Vec::new();
        positive(&mut p, "length", self.length);
        positive(&mut p, "diameter", self.diameter);
        for (field, end) in [
            ("inlet_end_correction", self.inlet_end_correction),
            ("outlet_end_correction", self.outlet_end_correction),
        ] {
            if let EndCorrection::Length(l) = end {
                non_negative(&mut p, field, l);
            }
        }
        non_negative(&mut p, "outflow_entrance_loss", self.outflow_entrance_loss);
        non_negative(&mut p, "inflow_entrance_loss", self.inflow_entrance_loss);
        non_negative(&mut p, "exit_loss", self.exit_loss);
        match self.friction {
            FrictionModel::None => {}
            FrictionModel::ConstantDarcy(f) => non_negative(&mut p, "friction", f),
            FrictionModel::LaminarTurbulent {
                transition_reynolds,
                transition_width,
            } => {
                positive(&mut p, "friction.transition_reynolds", transition_reynolds);
                positive(&mut p, "friction.transition_width", transition_width);
            }
        }
        non_negative(
            &mut p,
            "regularisation_velocity",
            self.regularisation_velocity,
        );
        if self.outflow_entrance_loss + self.exit_loss <= 0.0
            || self.inflow_entrance_loss + self.exit_loss <= 0.0
        {
            p.push((
                "exit_loss",
                "entrance + exit loss must be > 0 in both directions (else no steady state)".into(),
            ));
        }
        p
    }
}

/// Nozzle momentum residual and its partial derivatives (see module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NozzleResidual {
    /// r_n = I dQ/dt − (p_c − p_e) + Δp_loss(Q) (Pa).
    pub value: f64,
    /// ∂r_n/∂Q (Pa s/m³).
    pub d_flow: f64,
    /// ∂r_n/∂(dQ/dt) = I (kg/m⁴).
    pub d_flow_rate: f64,
    /// ∂r_n/∂p_c = −1.
    pub d_chamber_pressure: f64,
    /// ∂r_n/∂p_e = +1.
    pub d_exit_pressure: f64,
}

/// A validated nozzle with its derived constants.
#[derive(Clone, Debug, PartialEq)]
pub struct Nozzle {
    params: NozzleParams,
    water: WaterParams,
    area: f64,
    effective_length: f64,
    internal_column_length: f64,
}

impl Nozzle {
    /// Validates the parameters and derives area and lengths.
    pub fn try_new(params: NozzleParams, water: WaterParams) -> Result<Self, ParamError> {
        let mut problems = params.validate();
        problems.extend(water.validate());
        check("nozzle", problems)?;
        let radius = 0.5 * params.diameter;
        let inlet = params.inlet_end_correction.length(radius);
        let outlet = params.outlet_end_correction.length(radius);
        Ok(Self {
            params,
            water,
            area: std::f64::consts::PI * radius * radius,
            effective_length: params.length + inlet + outlet,
            internal_column_length: params.length + inlet,
        })
    }

    pub fn params(&self) -> &NozzleParams {
        &self.params
    }

    /// Cross-section A_n = π D²/4 (m²).
    pub fn area(&self) -> f64 {
        self.area
    }

    pub fn diameter(&self) -> f64 {
        self.params.diameter
    }

    /// L_eff = L + δ_in + δ_out (m).
    pub fn effective_length(&self) -> f64 {
        self.effective_length
    }

    /// L + δ_in (m): the part of the accelerated column inside the body's control volume
    /// (the tube and the chamber-side end correction); used by the body's column reaction.
    pub fn internal_column_length(&self) -> f64 {
        self.internal_column_length
    }

    /// Inertance I = ρ L_eff / A_n (kg/m⁴).
    pub fn inertance(&self) -> f64 {
        self.water.density * self.effective_length / self.area
    }

    /// Mean velocity u = Q/A_n (m/s) of a flow Q (m³/s).
    pub fn velocity(&self, flow: f64) -> f64 {
        flow / self.area
    }

    /// Loss coefficient of the quadratic part for outflow (+) and inflow (−), excluding friction.
    pub fn minor_loss_coefficients(&self) -> (f64, f64) {
        let p = &self.params;
        (
            p.outflow_entrance_loss + p.exit_loss,
            p.inflow_entrance_loss + p.exit_loss,
        )
    }

    /// Δp_loss(Q) (Pa) and dΔp_loss/dQ (Pa s/m³).
    pub fn loss(&self, flow: f64) -> (f64, f64) {
        let p = &self.params;
        let rho = self.water.density;
        let mu = self.water.viscosity;
        let d = p.diameter;
        let eps = p.regularisation_velocity;
        let u = flow / self.area;
        let m = (u * u + eps * eps).sqrt();
        // d(u m)/du = (2u² + ε²)/m, which tends to 2|u| and is 0 at u = m = 0.
        let dum = if m > 0.0 {
            (2.0 * u * u + eps * eps) / m
        } else {
            0.0
        };
        let dm = if m > 0.0 { u / m } else { 0.0 };

        let (k_out, k_in) = self.minor_loss_coefficients();
        let (s, ds) = crate::common::smooth_step(u, eps);
        let k = k_in + (k_out - k_in) * s;
        let dk = (k_out - k_in) * ds;
        let mut dp = k * 0.5 * rho * u * m;
        let mut ddp = dk * 0.5 * rho * u * m + k * 0.5 * rho * dum;

        match p.friction {
            FrictionModel::None => {}
            FrictionModel::ConstantDarcy(f) => {
                let c = f * p.length / d * 0.5 * rho;
                dp += c * u * m;
                ddp += c * dum;
            }
            FrictionModel::LaminarTurbulent {
                transition_reynolds,
                transition_width,
            } => {
                let re = (rho * m * d / mu).max(1e-12);
                let dre = rho * d / mu * dm;
                let (w, dw) =
                    crate::common::smooth_step(re - transition_reynolds, transition_width);
                let lam_c = 32.0 * mu * p.length / (d * d);
                let lam = lam_c * u;
                let c = p.length / d * 0.5 * rho * 0.3164;
                let re_q = re.powf(-0.25);
                let turb = c * re_q * u * m;
                let dturb = c * (-0.25 * re_q / re * dre * u * m + re_q * dum);
                dp += (1.0 - w) * lam + w * turb;
                ddp += (1.0 - w) * lam_c + w * dturb + dw * dre * (turb - lam);
            }
        }
        (dp, ddp / self.area)
    }

    /// Momentum residual of the column, see the module docs. `flow_rate` is dQ/dt (m³/s²),
    /// `chamber_pressure` p_c and `exit_pressure` p_e are gauge (Pa).
    pub fn momentum_residual(
        &self,
        flow: f64,
        flow_rate: f64,
        chamber_pressure: f64,
        exit_pressure: f64,
    ) -> NozzleResidual {
        let (dp, ddp) = self.loss(flow);
        let inertance = self.inertance();
        NozzleResidual {
            value: inertance * flow_rate - (chamber_pressure - exit_pressure) + dp,
            d_flow: ddp,
            d_flow_rate: inertance,
            d_chamber_pressure: -1.0,
            d_exit_pressure: 1.0,
        }
    }

    /// Split of the loss power Q Δp_loss(Q) ≥ 0 (W) into the kinetic-energy flux the jet takes
    /// away, exit_loss ½ρu² Q for outflow, and the rest, dissipated in the nozzle and (for
    /// backflow) in the chamber: (jet_energy_flux, dissipation).
    pub fn loss_power(&self, flow: f64) -> (f64, f64) {
        let total = flow * self.loss(flow).0;
        let u = flow / self.area;
        let jet = self.params.exit_loss * 0.5 * self.water.density * u * u * flow.max(0.0);
        (jet, total - jet)
    }

    /// Steady flow Q (m³/s) under a pressure difference p_c − p_e (Pa): solves Δp_loss(Q) = Δp
    /// by safeguarded Newton (Δp_loss is strictly increasing).
    pub fn steady_flow(&self, pressure_difference: f64) -> f64 {
        let (k_out, k_in) = self.minor_loss_coefficients();
        let k = if pressure_difference >= 0.0 {
            k_out
        } else {
            k_in
        };
        let rho = self.water.density;
        let u_guess = (2.0 * pressure_difference.abs() / (rho * k)).sqrt();
        // Bracket [lo, hi] on Q: the quadratic-only guess bounds |Q| from above.
        let q_max = 2.0 * u_guess * self.area + 1e-12;
        let (mut lo, mut hi) = (-q_max, q_max);
        let mut q = pressure_difference.signum() * u_guess * self.area;
        for _ in 0..200 {
            let (f, df) = self.loss(q);
            let r = f - pressure_difference;
            if r > 0.0 {
                hi = q;
            } else {
                lo = q;
            }
            let mut next = if df > 0.0 { q - r / df } else { f64::NAN };
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - q).abs() <= 1e-15 * q_max {
                return next;
            }
            q = next;
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::central_difference;
    use crate::time::bdf::{Bdf2, DaeSystem, History, NewtonParams};
    use nalgebra::DMatrix;

    fn nozzle(params: NozzleParams) -> Nozzle {
        Nozzle::try_new(params, WaterParams::default()).unwrap()
    }

    #[test]
    fn inertance_of_nozzle_1_with_end_corrections() {
        let n = nozzle(NozzleParams::default());
        let bare = 1000.0 * 0.020 / n.area();
        // 0.020 + (0.8217 + 0.6133) * 0.015 = 0.041525 m.
        assert!((n.effective_length() - 0.041525).abs() < 1e-15);
        assert!((bare - 2.829e4).abs() < 5.0, "bare inertance {bare}");
        assert!(
            (n.inertance() - 5.874e4).abs() < 10.0,
            "inertance {}",
            n.inertance()
        );
    }

    #[test]
    fn loss_jacobian_matches_finite_differences_across_zero_flow() {
        let frictions = [
            FrictionModel::None,
            FrictionModel::ConstantDarcy(0.03),
            NozzleParams::default().friction,
        ];
        for friction in frictions {
            for eps in [0.0, 1e-4, 1e-2] {
                let n = nozzle(NozzleParams {
                    friction,
                    regularisation_velocity: eps,
                    inflow_entrance_loss: 0.8,
                    ..NozzleParams::default()
                });
                let a = n.area();
                // Velocities from backflow through zero to turbulent jets, incl. the laminar
                // transition band Re 2000-2600 (u ≈ 0.07-0.09 m/s for D = 30 mm).
                for u in [
                    -1.5, -0.08, -1e-3, -2e-5, 0.0, 2e-5, 1e-3, 0.05, 0.0767, 0.09, 2.0,
                ] {
                    let q = u * a;
                    let (_, d) = n.loss(q);
                    // At u = 0 with ε = 0 the central difference of u|u| is O(h): shrink h.
                    let h = if eps == 0.0 && u == 0.0 {
                        1e-10 * a
                    } else {
                        1e-7 * a * (1.0 + u.abs())
                    };
                    let fd = central_difference(|q| n.loss(q).0, q, h);
                    let tol =
                        1e-6 * d.abs().max(1.0) + if eps == 0.0 && u == 0.0 { 1e-3 } else { 0.0 };
                    assert!(
                        (d - fd).abs() <= tol,
                        "{friction:?} eps={eps} u={u}: analytic {d:e} vs fd {fd:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn residual_partials_match_finite_differences() {
        let n = nozzle(NozzleParams::default());
        let (q, qd, pc, pe) = (3e-4, 1e-3, 800.0, 30.0);
        let r = n.momentum_residual(q, qd, pc, pe);
        let h = 1e-6;
        let fd_q = central_difference(|x| n.momentum_residual(x, qd, pc, pe).value, q, 1e-10);
        let fd_qd = central_difference(|x| n.momentum_residual(q, x, pc, pe).value, qd, h);
        let fd_pc = central_difference(|x| n.momentum_residual(q, qd, x, pe).value, pc, h);
        let fd_pe = central_difference(|x| n.momentum_residual(q, qd, pc, x).value, pe, h);
        assert!((r.d_flow - fd_q).abs() < 1e-6 * r.d_flow.abs());
        assert!((r.d_flow_rate - fd_qd).abs() < 1e-6 * r.d_flow_rate);
        assert!((r.d_chamber_pressure - fd_pc).abs() < 1e-8);
        assert!((r.d_exit_pressure - fd_pe).abs() < 1e-8);
    }

    /// Steady limits: outflow p_c = (K_in⁺ + 1 + fL/D) ½ρu², inflow −p_c = (K_in⁻ + 1 + fL/D) ½ρu².
    #[test]
    fn steady_flow_matches_bernoulli_with_losses_both_directions() {
        let f = 0.025;
        let n = nozzle(NozzleParams {
            friction: FrictionModel::ConstantDarcy(f),
            inflow_entrance_loss: 0.8,
            regularisation_velocity: 0.0,
            ..NozzleParams::default()
        });
        let fl = f * 0.020 / 0.030;
        for dp in [50.0, 1000.0, 5000.0] {
            let u_out = n.velocity(n.steady_flow(dp));
            let expected_out = (2.0 * dp / (1000.0 * (1.5 + fl))).sqrt();
            let u_in = n.velocity(n.steady_flow(-dp));
            let expected_in = -(2.0 * dp / (1000.0 * (1.8 + fl))).sqrt();
            let e_out = (u_out - expected_out).abs() / expected_out;
            let e_in = (u_in - expected_in).abs() / expected_in.abs();
            println!("dp {dp} Pa: u_out {u_out:.6} (rel err {e_out:.1e}), u_in {u_in:.6} (rel err {e_in:.1e})");
            assert!(e_out < 1e-12 && e_in < 1e-12);
        }
        // Laminar limit with the blended friction: Poiseuille + minor losses, closed form of
        // K ½ρu² + 32 μ L u/D² = Δp at Re ≈ 230, where the tanh blend still gives the Blasius
        // branch a weight of 1.1e-6; the friction drop is 11 % of Δp, so expect ~1e-7.
        let n = nozzle(NozzleParams {
            regularisation_velocity: 0.0,
            ..NozzleParams::default()
        });
        let dp: f64 = 0.05;
        let (a, b): (f64, f64) = (1.5 * 0.5 * 1000.0, 32.0 * 1e-3 * 0.020 / (0.030 * 0.030));
        let u_exact = (-b + (b * b + 4.0 * a * dp).sqrt()) / (2.0 * a);
        let u = n.velocity(n.steady_flow(dp));
        let e = (u - u_exact).abs() / u_exact;
        println!("laminar: u {u:.6e} exact {u_exact:.6e} rel err {e:.1e}");
        assert!(e < 1e-6);
    }

    #[test]
    fn invalid_params_name_their_fields() {
        let err = Nozzle::try_new(
            NozzleParams {
                length: 0.0,
                outlet_end_correction: EndCorrection::Length(-1.0),
                ..NozzleParams::default()
            },
            WaterParams::default(),
        )
        .unwrap_err();
        let ParamError::InvalidParams { problems, .. } = err;
        let fields: Vec<_> = problems.iter().map(|p| p.0).collect();
        assert_eq!(fields, vec!["length", "outlet_end_correction"]);
    }

    /// The nozzle column alone under a constant chamber pressure, exit at ambient.
    struct ImpulsiveStart {
        nozzle: Nozzle,
        pressure: f64,
    }

    impl DaeSystem for ImpulsiveStart {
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
            let n = self
                .nozzle
                .momentum_residual(y[0], yd[0], self.pressure, 0.0);
            r[0] = n.value;
            dy[(0, 0)] = n.d_flow;
            dyd[(0, 0)] = n.d_flow_rate;
        }
        fn scale(&self, _i: usize) -> f64 {
            1e-4
        }
    }

    /// Max over t ∈ (0, 3τ] of |u − u∞ tanh(t/τ)|/u∞ for `steps_per_tau` steps per τ.
    fn impulsive_start_error(steps_per_tau: usize) -> (f64, f64, f64) {
        let f = 0.02;
        let system = ImpulsiveStart {
            nozzle: nozzle(NozzleParams {
                friction: FrictionModel::ConstantDarcy(f),
                regularisation_velocity: 0.0,
                ..NozzleParams::default()
            }),
            pressure: 500.0,
        };
        let n = &system.nozzle;
        // ρ L_eff du/dt = Δp − K ½ρu²  ⇒  u = u∞ tanh(t/τ), u∞ = sqrt(2Δp/(ρK)), τ = ρ L_eff u∞/Δp.
        let k = 1.5 + f * 0.020 / 0.030;
        let u_inf = (2.0 * system.pressure / (1000.0 * k)).sqrt();
        let tau = 1000.0 * n.effective_length() * u_inf / system.pressure;
        let h = tau / steps_per_tau as f64;
        let mut bdf = Bdf2::new(1);
        let mut y = vec![0.0];
        let mut prev: Option<Vec<f64>> = None;
        let mut worst = 0.0_f64;
        for k in 1..=3 * steps_per_tau {
            let old = y.clone();
            let history = prev.as_ref().map(|s| History { state: s, step: h });
            bdf.step(
                &system,
                k as f64 * h,
                h,
                &mut y,
                history,
                &NewtonParams::default(),
            )
            .unwrap();
            prev = Some(old);
            let exact = u_inf * (k as f64 * h / tau).tanh();
            worst = worst.max((n.velocity(y[0]) - exact).abs() / u_inf);
        }
        (worst, u_inf, tau)
    }

    #[test]
    fn impulsive_start_matches_tanh_and_converges_at_second_order() {
        let mut previous: Option<f64> = None;
        for steps in [25, 50, 100, 200, 400] {
            let (e, u_inf, tau) = impulsive_start_error(steps);
            let order = previous.map(|p| (p / e).log2());
            println!("u∞ = {u_inf:.6} m/s, τ = {tau:.6} s, τ/dt = {steps}: max |u − u∞ tanh(t/τ)|/u∞ = {e:.3e}, observed order {order:?}");
            if let Some(order) = order {
                assert!((order - 2.0).abs() < 0.15, "order {order}");
            }
            if steps >= 50 {
                assert!(e < 1e-3, "error {e} at τ/dt = {steps}");
            }
            previous = Some(e);
        }
    }
}
