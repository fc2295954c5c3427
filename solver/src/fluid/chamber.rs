//! Chamber mass balance.
//!
//! The chamber is a control volume of volume V_c (m³) bounded by the inner wall, the nozzle
//! entrance and the valve. Water is incompressible and the pressure p_c (gauge, Pa) is uniform,
//! so mass conservation is the volume balance
//!
//! ```text
//! r_c = dV_c/dt − Q_v + Q_n = 0        (m³/s)
//! ```
//!
//! with Q_n > 0 out through the nozzle and Q_v > 0 in through the valve (leakage out of the
//! valve is Q_v < 0). p_c does not appear in r_c: it is the Lagrange multiplier of this
//! constraint, fixed by the nozzle and valve laws (and, in the coupled model, loading the wall
//! through the generalised force p_c ∂V_c/∂q, which keeps the coupling energy-consistent).

/// The chamber residual and its (constant) partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChamberResidual {
    /// r_c = dV_c/dt − Q_v + Q_n (m³/s).
    pub value: f64,
    /// ∂r_c/∂(dV_c/dt) = 1.
    pub d_volume_rate: f64,
    /// ∂r_c/∂Q_v = −1.
    pub d_valve_flow: f64,
    /// ∂r_c/∂Q_n = +1.
    pub d_nozzle_flow: f64,
}

/// Mass balance of the chamber, see the module docs.
pub fn mass_balance_residual(
    volume_rate: f64,
    valve_flow: f64,
    nozzle_flow: f64,
) -> ChamberResidual {
    ChamberResidual {
        value: volume_rate - valve_flow + nozzle_flow,
        d_volume_rate: 1.0,
        d_valve_flow: -1.0,
        d_nozzle_flow: 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balance_signs() {
        // Shrinking chamber pushes water out of the nozzle: −1e-4 + 0 + 1e-4 = 0.
        let r = mass_balance_residual(-1e-4, 0.0, 1e-4);
        assert_eq!(r.value, 0.0);
        // Refill through the valve.
        let r = mass_balance_residual(2e-4, 2e-4, 0.0);
        assert_eq!(r.value, 0.0);
    }
}
