//! Swimming dynamics of the body along x (the body moves along +x, the nozzle points to −x).
//!
//! Control volume: the body's solid parts, the chamber water and the water in the nozzle tube
//! (and the chamber-side end correction), moving with the body at speed U (derivation and signs
//! in `docs/physics.md §5`):
//!
//! ```text
//! (M + ρV_c + m_a) dU/dt = T_jet + T_o + T_col + T_back − R_valve − R_nozzle − D − U dm_a/dt
//! T_jet    = ρ Q⁺ Q / A_n           jet momentum flux ρ A_n u², outflow only
//! T_o      = A_n p_o                exit over-pressure (fluid::vortex)
//! T_col    = ρ (L + δ_in) dQ_n/dt   reaction of the accelerating nozzle column (switchable)
//! T_back   = β ρ Q⁻² / A_n          backflow momentum recovered (β > 0) or re-ingested (β < 0)
//! R_valve  = ρ Q_v⁺ U               ram drag: water drawn in at rest is brought to speed U
//! R_nozzle = ρ Q⁻ U                 the same for backflow through the nozzle
//! D        = ½ ρ C_d A_ref U|U|     hydrodynamic drag (paper eq. 1, C_d = 0.8)
//! m_a      = k ρ V_b,  V_b = V_b0 + (V_c − V_c0),  dm_a/dt = k ρ dV_c/dt
//! ```
//!
//! Q⁺, Q⁻ are the (smoothly regularised) positive parts of Q_n and −Q_n, Q_v⁺ of Q_v. Leakage
//! out of the valve leaves sideways with the body's own axial velocity and carries no thrust.
//!
//! Backflow: the ingested water comes from the wake, at −U in the body frame, and ends at rest
//! in the chamber (its jet momentum is given back to the chamber wall when it stops). The net
//! force is then the Lagally force of a sink in the stream, −ρ|Q_n|U: the suction of the
//! converging inflow on the rear of the body cancels the momentum influx through the exit plane
//! (the ideal reverse-sprinkler balance), and only the ram drag remains: β = 0 (default).
//! β = ½ is the naive estimate that only the inlet-plane suction −½ρu² A acts. β < 0 is
//! re-ingestion: the backflow draws in the previous jet's water, which still moves backwards
//! at some v_w in the ground frame, so the ingested momentum adds −ρ|Q_n| v_w to the ram drag;
//! β = −v_w/|u| (u the backflow velocity). Valid range [−1, 1]: the momentum flux recovered or
//! re-ingested is at most the inflow's own ρA u². A documented modelling choice, not a
//! measured one (docs/physics.md §5.6).
//!
//! Added mass: k from Daniel 1985, α = (2h/d)^−1.4 on the capsule's volume (default, the
//! paper's reference [24], as the cases), or Lamb's prolate spheroid on the spheroid's own
//! volume (semi-axes a = L/2 > b = D/2, Imlay 1961 form)
//! ```text
//! e = sqrt(1 − (b/a)²),  α0 = 2(1 − e²)/e³ (½ ln((1+e)/(1−e)) − e),  k1 = α0/(2 − α0)
//! ```
//! (a/b = 2.625: k1 = 0.146), or a given k. The volume
//! change of the body follows the chamber's; −U dm_a/dt is the force of a body whose added mass
//! changes (Weymouth & Triantafyllou 2013, JFM 717) [R].
//!
//! Units: SI. Paper: Serchi et al. ICRA 2013, eq. 1 and Table I.

use crate::common::{
    check, non_negative, positive, robot, smooth_positive_part, ParamError, ParamProblem,
    WaterParams,
};

/// Axial added-mass model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AddedMassModel {
    /// Lamb's k1 of the prolate spheroid with the body's length and diameter.
    LambSpheroid,
    /// Daniel 1985, α = (2h/d)^−1.4 with h the body length and d its diameter.
    Daniel,
    /// A given coefficient k (−), ≥ 0.
    Coefficient(f64),
}

/// Body parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyParams {
    /// Mass M of the robot without the chamber water (kg). Default 0.550 (Table I). Valid: > 0.
    pub mass: f64,
    /// Length (m). Default 0.210 (Table I). Valid: > 0.
    pub length: f64,
    /// Outer diameter (m). Default 0.080 (Table I). Valid: > 0, ≤ length for Lamb.
    pub diameter: f64,
    /// Drag coefficient C_d on A_ref (−). Default 0.8 (paper, model section). Valid: ≥ 0.
    pub drag_coefficient: f64,
    /// Drag reference area (m²); `None`: the frontal area π d²/4 = 5.03e-3 m². Valid: > 0.
    pub reference_area: Option<f64>,
    /// Added-mass model. Default Daniel 1985 (α = 0.098 for the robot: m_a = 0.090 kg on the
    /// capsule), the paper's reference [24] and the cases' default (docs/physics.md §5.6).
    pub added_mass: AddedMassModel,
    /// Displaced volume V_b0 at the reference chamber volume (m³); `None`: for Lamb the
    /// spheroid 4/3 π (L/2)(d/2)² = 7.04e-4 m³ (his coefficient belongs to it), otherwise the
    /// capsule of Table I, a cylinder of length L − d with hemispherical ends,
    /// π (d/2)² (L − d) + π d³/6 = 9.22e-4 m³. Valid: > 0.
    pub displaced_volume: Option<f64>,
    /// Chamber volume V_c0 at which the displaced volume is V_b0 (m³). Default 4.2e-4: the
    /// capsule of Table I (cylinder 130 mm + two hemispheres, radius 40 mm: 0.921 l) minus the
    /// 0.500 l of solids (550 g at 1.1 g/cm³) [D]. Valid: ≥ 0.
    pub reference_chamber_volume: f64,
    /// Include −U dm_a/dt. Default true.
    pub added_mass_variation: bool,
    /// Include the nozzle-column reaction ρ(L + δ_in) dQ_n/dt. Default true.
    pub column_reaction: bool,
    /// β, fraction of the backflow's momentum flux recovered as thrust (−); negative: the
    /// re-ingested previous jet's backward momentum (see module docs). Default 0.0.
    /// Valid: [−1, 1].
    pub backflow_momentum_recovery: f64,
    /// ε of the smooth positive parts of the flows (m³/s). Default 1e-9 (1 ml/s is 1e-6).
    /// Valid: ≥ 0.
    pub flow_regularisation: f64,
}

impl Default for BodyParams {
    fn default() -> Self {
        Self {
            mass: robot::BODY_MASS,
            length: robot::BODY_LENGTH,
            diameter: 2.0 * robot::BODY_OUTER_RADIUS,
            drag_coefficient: robot::DRAG_COEFFICIENT,
            reference_area: None,
            added_mass: AddedMassModel::Daniel,
            displaced_volume: None,
            reference_chamber_volume: robot::CHAMBER_VOLUME,
            added_mass_variation: true,
            column_reaction: true,
            backflow_momentum_recovery: 0.0,
            flow_regularisation: 1e-9,
        }
    }
}

impl BodyParams {
    pub fn validate(&self) -> Vec<ParamProblem> {
        let mut p = Vec::new();
        positive(&mut p, "mass", self.mass);
        positive(&mut p, "length", self.length);
        positive(&mut p, "diameter", self.diameter);
        non_negative(&mut p, "drag_coefficient", self.drag_coefficient);
        if let Some(a) = self.reference_area {
            positive(&mut p, "reference_area", a);
        }
        match self.added_mass {
            AddedMassModel::LambSpheroid => {
                if self.diameter > self.length {
                    p.push((
                        "added_mass",
                        format!(
                            "Lamb's prolate spheroid needs diameter <= length, got {} > {}",
                            self.diameter, self.length
                        ),
                    ));
                }
            }
            AddedMassModel::Daniel => {}
            AddedMassModel::Coefficient(k) => non_negative(&mut p, "added_mass", k),
        }
        if let Some(v) = self.displaced_volume {
            positive(&mut p, "displaced_volume", v);
        }
        non_negative(
            &mut p,
            "reference_chamber_volume",
            self.reference_chamber_volume,
        );
        if !(-1.0..=1.0).contains(&self.backflow_momentum_recovery) {
            p.push((
                "backflow_momentum_recovery",
                format!(
                    "must be in [-1, 1], got {}",
                    self.backflow_momentum_recovery
                ),
            ));
        }
        non_negative(&mut p, "flow_regularisation", self.flow_regularisation);
        p
    }
}

/// Lamb's axial added-mass coefficient k1 of a prolate spheroid with axis ratio a/b ≥ 1.
pub fn lamb_k1(axis_ratio: f64) -> f64 {
    assert!(
        axis_ratio >= 1.0,
        "Lamb's k1 needs a/b >= 1, got {axis_ratio}"
    );
    let e2 = 1.0 - 1.0 / (axis_ratio * axis_ratio);
    let e = e2.sqrt();
    // ½ ln((1+e)/(1−e)) − e = e³ Σ_{j≥0} e^{2j}/(2j+3): the series avoids the cancellation
    // near the sphere (e → 0); 12 terms leave < e^26 relative for e < 0.3.
    let bracket_over_e3 = if e < 0.3 {
        (0..12)
            .map(|j| e2.powi(j) / (2 * j + 3) as f64)
            .sum::<f64>()
    } else {
        (0.5 * ((1.0 + e) / (1.0 - e)).ln() - e) / (e2 * e)
    };
    let alpha0 = 2.0 * (1.0 - e2) * bracket_over_e3;
    alpha0 / (2.0 - alpha0)
}

/// Volume of the prolate spheroid of the body's length and diameter, 4/3 π (L/2)(d/2)² (m³).
pub fn spheroid_volume(length: f64, diameter: f64) -> f64 {
    std::f64::consts::PI / 6.0 * length * diameter * diameter
}

/// Volume of the capsule of the body's length and diameter: a cylinder of length L − d (none
/// when L < d) with hemispherical ends, π (d/2)² (L − d) + π d³/6 (m³).
pub fn capsule_volume(length: f64, diameter: f64) -> f64 {
    let r = 0.5 * diameter;
    std::f64::consts::PI * r * r * (length - diameter).max(0.0)
        + 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

/// Daniel 1985's added-mass coefficient α = (2h/d)^−1.4 [R].
pub fn daniel_coefficient(height: f64, diameter: f64) -> f64 {
    (2.0 * height / diameter).powf(-1.4)
}

/// Instantaneous quantities the body equation needs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyInputs {
    /// U (m/s).
    pub velocity: f64,
    /// dU/dt (m/s²).
    pub acceleration: f64,
    /// Q_n (m³/s, > 0 out).
    pub nozzle_flow: f64,
    /// dQ_n/dt (m³/s²).
    pub nozzle_flow_rate: f64,
    /// Q_v (m³/s, > 0 in).
    pub valve_flow: f64,
    /// V_c (m³).
    pub chamber_volume: f64,
    /// dV_c/dt (m³/s).
    pub chamber_volume_rate: f64,
    /// p_o (Pa).
    pub overpressure: f64,
}

/// The force decomposition (N, +x forward) and the mass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyForces {
    pub jet_thrust: f64,
    pub overpressure_thrust: f64,
    pub column_reaction: f64,
    pub backflow_thrust: f64,
    /// R_valve + R_nozzle (≥ 0 for U ≥ 0; subtracted).
    pub ram_drag: f64,
    /// ½ρC_dA_ref U|U| (subtracted).
    pub drag: f64,
    /// −U dm_a/dt (added).
    pub added_mass_variation: f64,
    /// Sum with signs: the right-hand side.
    pub net: f64,
    /// M + ρV_c + m_a (kg).
    pub total_mass: f64,
    /// m_a (kg).
    pub added_mass: f64,
}

/// Body momentum residual r_U = m_tot dU/dt − net and its partials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyResidual {
    /// r_U (N).
    pub value: f64,
    pub d_velocity: f64,
    pub d_acceleration: f64,
    pub d_nozzle_flow: f64,
    pub d_nozzle_flow_rate: f64,
    pub d_valve_flow: f64,
    pub d_chamber_volume: f64,
    pub d_chamber_volume_rate: f64,
    pub d_overpressure: f64,
}

/// A validated body bound to its nozzle's area and internal column length.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    params: BodyParams,
    density: f64,
    added_mass_coefficient: f64,
    displaced_volume: f64,
    reference_area: f64,
    nozzle_area: f64,
    column_length: f64,
}

impl Body {
    /// `nozzle_area` A_n (m²) and `column_length` L + δ_in (m), e.g. from `fluid::nozzle::Nozzle`.
    pub fn try_new(
        params: BodyParams,
        water: WaterParams,
        nozzle_area: f64,
        column_length: f64,
    ) -> Result<Self, ParamError> {
        let mut problems = params.validate();
        problems.extend(water.validate());
        positive(&mut problems, "nozzle_area", nozzle_area);
        non_negative(&mut problems, "column_length", column_length);
        check("body", problems)?;
        let (a, b) = (0.5 * params.length, 0.5 * params.diameter);
        let k = match params.added_mass {
            AddedMassModel::LambSpheroid => lamb_k1(a / b),
            AddedMassModel::Daniel => daniel_coefficient(params.length, params.diameter),
            AddedMassModel::Coefficient(k) => k,
        };
        let default_volume = match params.added_mass {
            AddedMassModel::LambSpheroid => spheroid_volume(params.length, params.diameter),
            _ => capsule_volume(params.length, params.diameter),
        };
        Ok(Self {
            params,
            density: water.density,
            added_mass_coefficient: k,
            displaced_volume: params.displaced_volume.unwrap_or(default_volume),
            reference_area: params
                .reference_area
                .unwrap_or(std::f64::consts::PI * b * b),
            nozzle_area,
            column_length,
        })
    }

    pub fn params(&self) -> &BodyParams {
        &self.params
    }

    /// ρ L_col (kg/m²): the coefficient of the column reaction ρ L_col dQ_n/dt on the body and
    /// of the body-frame term ρ L_col dU/dt on the column (`fluid::equations`); 0 when
    /// `column_reaction` is off.
    pub fn column_inertia(&self) -> f64 {
        if self.params.column_reaction {
            self.density * self.column_length
        } else {
            0.0
        }
    }

    /// The added-mass coefficient k in use (−).
    pub fn added_mass_coefficient(&self) -> f64 {
        self.added_mass_coefficient
    }

    /// m_a (kg) at chamber volume V_c.
    pub fn added_mass(&self, chamber_volume: f64) -> f64 {
        self.added_mass_coefficient
            * self.density
            * (self.displaced_volume + chamber_volume - self.params.reference_chamber_volume)
    }

    /// The force decomposition, see the module docs.
    pub fn forces(&self, x: &BodyInputs) -> BodyForces {
        self.evaluate(x).0
    }

    /// The momentum residual r_U and its partials.
    pub fn momentum_residual(&self, x: &BodyInputs) -> BodyResidual {
        self.evaluate(x).1
    }

    fn evaluate(&self, x: &BodyInputs) -> (BodyForces, BodyResidual) {
        let p = &self.params;
        let rho = self.density;
        let area = self.nozzle_area;
        let eps = p.flow_regularisation;
        let k = self.added_mass_coefficient;
        let u_body = x.velocity;
        let q = x.nozzle_flow;

        let (q_out, dq_out) = smooth_positive_part(q, eps);
        let (q_back, dq_back_neg) = smooth_positive_part(-q, eps);
        let dq_back = -dq_back_neg;
        let (q_valve, dq_valve) = smooth_positive_part(x.valve_flow, eps);

        let jet_thrust = rho * q_out * q / area;
        let d_jet = rho * (dq_out * q + q_out) / area;
        let overpressure_thrust = area * x.overpressure;
        let column = self.column_inertia();
        let column_reaction = column * x.nozzle_flow_rate;
        let beta = p.backflow_momentum_recovery;
        let backflow_thrust = beta * rho * q_back * q_back / area;
        let d_back = 2.0 * beta * rho * q_back * dq_back / area;
        let ram_drag = rho * u_body * (q_valve + q_back);
        let drag_c = 0.5 * rho * p.drag_coefficient * self.reference_area;
        let drag = drag_c * u_body * u_body.abs();
        let variation = if p.added_mass_variation { k * rho } else { 0.0 };
        let added_mass_variation = -variation * x.chamber_volume_rate * u_body;

        let net =
            jet_thrust + overpressure_thrust + column_reaction + backflow_thrust - ram_drag - drag
                + added_mass_variation;
        let added_mass = self.added_mass(x.chamber_volume);
        let total_mass = p.mass + rho * x.chamber_volume + added_mass;

        let forces = BodyForces {
            jet_thrust,
            overpressure_thrust,
            column_reaction,
            backflow_thrust,
            ram_drag,
            drag,
            added_mass_variation,
            net,
            total_mass,
            added_mass,
        };
        let residual = BodyResidual {
            value: total_mass * x.acceleration - net,
            d_velocity: rho * (q_valve + q_back)
                + 2.0 * drag_c * u_body.abs()
                + variation * x.chamber_volume_rate,
            d_acceleration: total_mass,
            d_nozzle_flow: -(d_jet + d_back - rho * u_body * dq_back),
            d_nozzle_flow_rate: -column,
            d_valve_flow: rho * u_body * dq_valve,
            d_chamber_volume: (rho + k * rho) * x.acceleration,
            d_chamber_volume_rate: variation * u_body,
            d_overpressure: -area,
        };
        (forces, residual)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::common::central_difference;

    #[test]
    fn lamb_k1_table() {
        // Lamb / Imlay values, 3 decimals.
        let table = [
            (1.0, 0.500),
            (1.0 + 1e-9, 0.500),
            (2.0, 0.210),
            (2.5, 0.156),
            (2.625, 0.146),
            (3.0, 0.122),
        ];
        for (ratio, expected) in table {
            let k = lamb_k1(ratio);
            println!("a/b = {ratio}: k1 = {k:.5} (table {expected:.3})");
            assert!((k - expected).abs() < 5e-4, "a/b {ratio}: {k}");
        }
        // Series and closed form agree where they meet, and the sphere limit is 1/2.
        assert!((lamb_k1(1.0) - 0.5).abs() < 1e-15);
        let e = 0.3f64;
        let r = 1.0 / (1.0 - e * e).sqrt();
        assert!((lamb_k1(r * (1.0 - 1e-12)) - lamb_k1(r * (1.0 + 1e-12))).abs() < 1e-10);
        // Robot, Lamb: spheroid 0.704 l, m_a ≈ 0.103 kg.
        let lamb = BodyParams {
            added_mass: AddedMassModel::LambSpheroid,
            ..BodyParams::default()
        };
        let body = Body::try_new(lamb, WaterParams::default(), 7.07e-4, 0.03).unwrap();
        let m_a = body.added_mass(4.2e-4);
        println!(
            "robot: k1 = {:.4}, m_a = {m_a:.4} kg",
            body.added_mass_coefficient()
        );
        assert!((m_a - 0.103).abs() < 1e-3);
        // The default, Daniel: α = 0.098 on the capsule's 0.922 l, m_a ≈ 0.090 kg.
        let daniel = daniel_coefficient(0.210, 0.080);
        println!("Daniel α = {daniel:.4}");
        assert!((daniel - 0.098).abs() < 1e-3);
        assert!((capsule_volume(0.210, 0.080) - 9.215e-4).abs() < 1e-7);
        let body =
            Body::try_new(BodyParams::default(), WaterParams::default(), 7.07e-4, 0.03).unwrap();
        let m_a = body.added_mass(4.2e-4);
        println!("robot, default (Daniel): m_a = {m_a:.4} kg");
        assert_eq!(body.added_mass_coefficient(), daniel);
        assert!((m_a - 0.0903).abs() < 5e-4);
    }

    #[test]
    fn residual_partials_match_finite_differences() {
        let params = BodyParams {
            backflow_momentum_recovery: 0.5,
            flow_regularisation: 1e-7,
            ..BodyParams::default()
        };
        let body = Body::try_new(params, WaterParams::default(), 7.07e-4, 0.032).unwrap();
        let cases = [
            BodyInputs {
                velocity: 0.05,
                acceleration: 0.3,
                nozzle_flow: 2e-4,
                nozzle_flow_rate: 1e-3,
                valve_flow: 1e-6,
                chamber_volume: 3.5e-4,
                chamber_volume_rate: -2e-4,
                overpressure: 40.0,
            },
            BodyInputs {
                velocity: -0.02,
                acceleration: -0.1,
                nozzle_flow: -5e-5,
                nozzle_flow_rate: -1e-3,
                valve_flow: 1.5e-4,
                chamber_volume: 3.9e-4,
                chamber_volume_rate: 1e-4,
                overpressure: 0.0,
            },
            BodyInputs {
                velocity: 0.1,
                acceleration: 0.0,
                nozzle_flow: 1e-8,
                nozzle_flow_rate: 0.0,
                valve_flow: -1e-8,
                chamber_volume: 4e-4,
                chamber_volume_rate: 0.0,
                overpressure: -3.0,
            },
        ];
        for x in cases {
            let r = body.momentum_residual(&x);
            type Setter = fn(&mut BodyInputs, f64);
            let fields: [(&str, f64, Setter, f64, f64); 8] = [
                ("U", r.d_velocity, |b, v| b.velocity = v, x.velocity, 1e-6),
                (
                    "dU/dt",
                    r.d_acceleration,
                    |b, v| b.acceleration = v,
                    x.acceleration,
                    1e-6,
                ),
                (
                    "Q_n",
                    r.d_nozzle_flow,
                    |b, v| b.nozzle_flow = v,
                    x.nozzle_flow,
                    1e-10,
                ),
                (
                    "dQ_n/dt",
                    r.d_nozzle_flow_rate,
                    |b, v| b.nozzle_flow_rate = v,
                    x.nozzle_flow_rate,
                    1e-8,
                ),
                (
                    "Q_v",
                    r.d_valve_flow,
                    |b, v| b.valve_flow = v,
                    x.valve_flow,
                    1e-10,
                ),
                (
                    "V_c",
                    r.d_chamber_volume,
                    |b, v| b.chamber_volume = v,
                    x.chamber_volume,
                    1e-9,
                ),
                (
                    "dV_c/dt",
                    r.d_chamber_volume_rate,
                    |b, v| b.chamber_volume_rate = v,
                    x.chamber_volume_rate,
                    1e-9,
                ),
                (
                    "p_o",
                    r.d_overpressure,
                    |b, v| b.overpressure = v,
                    x.overpressure,
                    1e-4,
                ),
            ];
            for (name, analytic, set, at, h) in fields {
                let fd = central_difference(
                    |v| {
                        let mut y = x;
                        set(&mut y, v);
                        body.momentum_residual(&y).value
                    },
                    at,
                    h,
                );
                assert!(
                    (analytic - fd).abs() <= 1e-6 * analytic.abs().max(fd.abs()) + 1e-9,
                    "{name} at {x:?}: {analytic:e} vs {fd:e}"
                );
            }
        }
    }

    /// β may be negative (re-ingestion of the previous jet) down to −1 and up to 1; outside
    /// that the parameters are rejected with the field's name. A negative β turns the
    /// backflow term into extra drag.
    #[test]
    fn backflow_recovery_range_admits_re_ingestion() {
        let with = |beta: f64| BodyParams {
            backflow_momentum_recovery: beta,
            flow_regularisation: 0.0,
            ..BodyParams::default()
        };
        for beta in [-1.0, -0.4, 0.0, 0.5, 1.0] {
            assert!(with(beta).validate().is_empty(), "β = {beta}");
        }
        for beta in [-1.01, 1.01, f64::NAN] {
            let problems = with(beta).validate();
            assert_eq!(problems.len(), 1, "β = {beta}");
            assert_eq!(problems[0].0, "backflow_momentum_recovery");
        }
        let water = WaterParams::default();
        let inputs = BodyInputs {
            velocity: 0.05,
            nozzle_flow: -1e-4,
            chamber_volume: 4.2e-4,
            ..BodyInputs::default()
        };
        let area = 7.0e-4;
        let force = |beta: f64| {
            Body::try_new(with(beta), water, area, 0.03)
                .unwrap()
                .forces(&inputs)
        };
        let (neutral, reingested) = (force(0.0), force(-0.4));
        let flux = 1000.0 * 1e-8 / area;
        assert!((reingested.backflow_thrust + 0.4 * flux).abs() < 1e-12);
        assert!((reingested.net - (neutral.net - 0.4 * flux)).abs() < 1e-12);
    }

    #[test]
    fn force_signs() {
        let body = Body::try_new(
            BodyParams {
                flow_regularisation: 0.0,
                ..BodyParams::default()
            },
            WaterParams::default(),
            7.0e-4,
            0.03,
        )
        .unwrap();
        let f = body.forces(&BodyInputs {
            velocity: 0.1,
            nozzle_flow: 3.5e-4,
            chamber_volume: 4e-4,
            chamber_volume_rate: -3.5e-4,
            ..BodyInputs::default()
        });
        // Jet: ρ Q²/A = 1000 * 1.225e-7 / 7e-4 = 0.175 N forward; drag and the shrinking added
        // mass act on U > 0 with opposite signs.
        assert!((f.jet_thrust - 0.175).abs() < 1e-12);
        assert!(f.drag > 0.0 && f.added_mass_variation > 0.0 && f.ram_drag == 0.0);
        let f = body.forces(&BodyInputs {
            velocity: 0.1,
            nozzle_flow: -1e-4,
            valve_flow: 1e-4,
            chamber_volume: 4e-4,
            chamber_volume_rate: 2e-4,
            ..BodyInputs::default()
        });
        assert_eq!(f.jet_thrust, 0.0);
        assert!((f.ram_drag - 1000.0 * 0.1 * 2e-4).abs() < 1e-12);
    }

    /// Body under a constant jet (no valve flow, chamber volume constant):
    /// m U̇ = T − c U|U|, U(0) = 0  ⇒  U = U_t tanh(t/τ), x = U_t τ ln cosh(t/τ),
    /// U_t = sqrt(T/c), τ = m/sqrt(T c).
    struct ConstantJet {
        body: Body,
        inputs: BodyInputs,
    }

    impl crate::time::bdf::DaeSystem for ConstantJet {
        fn dimension(&self) -> usize {
            2
        }
        fn residual_jacobian_into(
            &self,
            _t: f64,
            y: &[f64],
            yd: &[f64],
            r: &mut [f64],
            dy: &mut nalgebra::DMatrix<f64>,
            dyd: &mut nalgebra::DMatrix<f64>,
        ) {
            dy.fill(0.0);
            dyd.fill(0.0);
            r[0] = yd[0] - y[1];
            dyd[(0, 0)] = 1.0;
            dy[(0, 1)] = -1.0;
            let b = self.body.momentum_residual(&BodyInputs {
                velocity: y[1],
                acceleration: yd[1],
                ..self.inputs
            });
            r[1] = b.value;
            dy[(1, 1)] = b.d_velocity;
            dyd[(1, 1)] = b.d_acceleration;
        }
        fn scale(&self, _i: usize) -> f64 {
            0.1
        }
    }

    #[test]
    fn constant_jet_reaches_the_closed_form_terminal_speed() {
        use crate::time::bdf::{Bdf2, History, NewtonParams};
        let area = 7.0686e-4;
        let body =
            Body::try_new(BodyParams::default(), WaterParams::default(), area, 0.032).unwrap();
        let q = 2e-4;
        let inputs = BodyInputs {
            nozzle_flow: q,
            chamber_volume: 4.2e-4,
            ..BodyInputs::default()
        };
        let forces = body.forces(&inputs);
        let thrust = 1000.0 * q * q / area;
        assert!((forces.jet_thrust - thrust).abs() < 1e-9 * thrust);
        let c = 0.5 * 1000.0 * 0.8 * std::f64::consts::PI * 0.04 * 0.04;
        let m = forces.total_mass;
        assert!((m - (0.55 + 0.42 + body.added_mass(4.2e-4))).abs() < 1e-12);
        let (u_t, tau) = ((thrust / c).sqrt(), m / (thrust * c).sqrt());
        let system = ConstantJet { body, inputs };
        let mut previous: Option<f64> = None;
        for steps_per_tau in [20, 40, 80] {
            let h = tau / steps_per_tau as f64;
            let mut bdf = Bdf2::new(2);
            let mut y = vec![0.0, 0.0];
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
                let t = k as f64 * h;
                worst = worst.max((y[1] - u_t * (t / tau).tanh()).abs() / u_t);
                worst = worst.max((y[0] - u_t * tau * (t / tau).cosh().ln()).abs() / (u_t * tau));
            }
            let order = previous.map(|p| (p / worst).log2());
            println!("U_t = {u_t:.5} m/s, τ = {tau:.4} s, τ/dt = {steps_per_tau}: max rel. error (U, x) {worst:.3e}, order {order:?}");
            if let Some(order) = order {
                assert!((order - 2.0).abs() < 0.15, "order {order}");
            }
            previous = Some(worst);
        }
        assert!(previous.unwrap() < 1e-3);
    }
}
