//! The fluid + body equation set: chamber, nozzle, valve, vortex over-pressure, body and the
//! volume counters as ONE residual F(y, ẏ) = 0 of 11 rows in 11 unknowns, with its exact
//! partials ∂F/∂y and ∂F/∂ẏ. Both models that advance the fluid use it: the coupled model
//! (`crate::coupled`, as one element kernel on its fluid range) and the prescribed-volume
//! analysis (`crate::analyses::prescribed_volume`, as a dense DAE).
//!
//! Unknowns, in [`index`] order (the order of the rows too, and of `DofMap::fluid`):
//!
//! ```text
//! y = [V_c, p_c, Q_n, Q_v, y_v, p_o, S, x_b, U, W_n, W_v]
//! ```
//!
//! V_c chamber volume (m³), p_c chamber pressure (Pa, gauge), Q_n nozzle flow (m³/s, + out),
//! Q_v valve flow (m³/s, + in), y_v valve opening (−), p_o exit over-pressure (Pa), S stroke
//! ∫Q_n/A_n dt (m, for the formation time), x_b and U body position (m) and velocity (m/s,
//! +x forward), W_n = ∫Q_n dt and W_v = ∫Q_v dt (m³, volume bookkeeping).
//!
//! Rows (signs and frames as in [`crate::fluid`]; each row is the component's residual):
//!
//! ```text
//! V_c: V_c − V_ref = 0                                   (m³)   see "the V_c row" below
//! p_c: dV_c/dt − Q_v + Q_n = 0                           (m³/s) chamber::mass_balance_residual
//! Q_n: I dQ_n/dt − ρL_col dU/dt − (p_c − p_e) + Δp_loss(Q_n) = 0  (Pa)  nozzle, p_e = 0 or p_o
//! Q_v: Q_v − Q(A(y_v), p_amb − p_c) = 0                  (m³/s) valve orifice law
//! y_v: τ dy_v/dt − (y*(p_amb − p_c) − y_v) = 0           (−)    valve opening lag
//! p_o: p_o − P(Q_n, dQ_n/dt, S; pulse) = 0               (Pa)   vortex over-pressure
//! S:   dS/dt − Q_n/A_n = 0                               (m/s)  vortex stroke
//! x_b: dx_b/dt − U = 0                                   (m/s)
//! U:   body momentum r_U(U, dU/dt, Q_n, dQ_n/dt, Q_v, V_b, dV_c/dt, p_o) = 0  (N)  crate::body
//! W_n: dW_n/dt − Q_n = 0                                 (m³/s)
//! W_v: dW_v/dt − Q_v = 0                                 (m³/s)
//! ```
//!
//! p_c is the Lagrange multiplier of the mass balance (it does not appear in its row) and p_o
//! is algebraic; both are of index 2 and follow second differences of V_c. The body sees the
//! volume V_b = V_c + ΔV_b ([`FluidBodyEquations::body_volume_offset`]): 0 when V_c is the whole
//! chamber (prescribed volume), V_c0,body − w A₀ when V_c is the slice's (coupled model; the
//! slice carries the volume change, the body's reference volume the rest). The exit pressure is
//! ambient (p_e = 0) unless [`FluidBodyEquations::overpressure_loads_nozzle`] feeds p_o into it
//! (the outlet end correction already carries the outer fluid's inertia, docs/physics.md §5).
//!
//! The nozzle row is the column's momentum in the body's frame, which accelerates at dU/dt
//! along +x: the fictitious force −ρ dU/dt (per volume, along x) on the water of the tube and
//! of the chamber-side end correction (length L_col = L + δ_in, the part that moves with the
//! body) points along the flow direction −x, so it adds ρ L_col dU/dt to the driving pressure
//! (a body accelerating forwards leaves its column behind: outflow). Its coefficient is the
//! body's column-reaction coefficient ρL_col ([`Body::column_inertia`], 0 when the reaction is
//! switched off): the two are the off-diagonal entries of one symmetric inertia matrix
//! `[[m_tot, −ρL_col], [−ρL_col, I]]` on (U, Q_n), whose quadratic form is the kinetic energy
//! of body and column in the ground frame, ½m_tot U² − ρL_col Q_n U + ½ I Q_n²
//! (docs/physics.md §6.5). The outer end correction δ_out is water outside the body, in the
//! ground frame: it gets no such term.
//!
//! The V_c row is the only equation in which the two models differ, so it is a parameter
//! ([`VolumeRow`]), not a second copy of the set:
//! - coupled: V_ref = w A(q), the wall's enclosed area times the slice width. This set
//!   contributes V_c (∂/∂V_c = 1); the coupling kernel adds −w A(q) and its gradient on the
//!   wall's unknowns, where it also applies the pressure load p_c w ∂A/∂q (work-conjugate).
//! - prescribed volume: V_ref = V_prog(t). V_c stays an unknown pinned to the programme, so
//!   that its rate is the integrator's own difference of the programme, as a structural w A(q)
//!   would be.
//!
//! Layout of the linearisation ([`Linearisation`]): `residual[row]`, and the partials row-major,
//! `d_y[row * COUNT + col] = ∂F_row/∂y_col`, `d_ydot[row * COUNT + col] = ∂F_row/∂ẏ_col`, rows
//! and columns in [`index`] order. With a BDF formula ẏ = c (y − y_n) + β (c = a0/h) the Newton
//! block is J = ∂F/∂y + c ∂F/∂ẏ ([`Linearisation::combined_into`]).
//!
//! Why one set: the two models used to write these eleven equations twice, with different
//! unknown orderings, so that a change of the physics or a fix of a partial made in one could
//! silently miss the other. One set means one place for the physics, one finite-difference
//! test of the partials, and an adapter test (in `analyses::prescribed_volume`) that both
//! models see the same residual and the same Jacobian.
//! Component equations and derivations: the sibling modules and docs/physics.md §5.

// The rows index the unknowns by the formula names of `index`.
#![allow(clippy::needless_range_loop)]

use crate::body::{Body, BodyInputs};
use crate::fluid::chamber::mass_balance_residual;
use crate::fluid::nozzle::Nozzle;
use crate::fluid::valve::Valve;
use crate::fluid::vortex::{PulseState, Vortex};

/// Positions of the fluid and body unknowns (and of their rows) in the equation set; in the
/// coupled model, local positions inside `DofMap::fluid`.
pub mod index {
    /// Chamber volume V_c (m³).
    pub const VOLUME: usize = 0;
    /// Chamber pressure p_c (Pa).
    pub const PRESSURE: usize = 1;
    /// Nozzle flow Q_n (m³/s, + out).
    pub const NOZZLE_FLOW: usize = 2;
    /// Valve flow Q_v (m³/s, + in).
    pub const VALVE_FLOW: usize = 3;
    /// Valve opening y (−).
    pub const OPENING: usize = 4;
    /// Exit over-pressure p_o (Pa).
    pub const OVERPRESSURE: usize = 5;
    /// Stroke S = ∫u dt (m).
    pub const STROKE: usize = 6;
    /// Body position (m).
    pub const POSITION: usize = 7;
    /// Body velocity U (m/s).
    pub const VELOCITY: usize = 8;
    /// W_n = ∫Q_n dt (m³).
    pub const NOZZLE_VOLUME: usize = 9;
    /// W_v = ∫Q_v dt (m³).
    pub const VALVE_VOLUME: usize = 10;
    /// Number of fluid and body unknowns.
    pub const COUNT: usize = 11;
}

use index as fi;

const N: usize = fi::COUNT;

/// Typical magnitude of each unknown ([`index`] order, SI units) for the robot: 100 ml of
/// volume and flow per second, 100 Pa in the chamber, 10 Pa of over-pressure, a full opening,
/// 1 cm of stroke and travel, 1 cm/s of body speed. The absolute part of both models' Newton
/// and local-error tests (|δ_i| ≤ tol (s_i + |y_i|)), and the finite-difference steps of the
/// tests.
pub const SCALES: [f64; N] = [
    1e-4, 1e2, 1e-4, 1e-4, 1.0, 1e1, 1e-2, 1e-2, 1e-2, 1e-4, 1e-4,
];

/// The equation of the chamber-volume row ([`index::VOLUME`]), V_c − V_ref = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VolumeRow {
    /// Coupled model, V_ref = w A(q): this set contributes V_c; −w A(q) comes from the chamber
    /// coupling kernel on the wall's unknowns.
    Wall,
    /// Prescribed-volume model, V_ref = V_prog(t): the programme's volume (m³) at the time of
    /// the evaluation.
    Prescribed { volume: f64 },
}

/// Residual and partials of the set at one (y, ẏ); layout in the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearisation {
    /// F (row units in the module docs).
    pub residual: [f64; N],
    /// ∂F/∂y, row-major: `d_y[row * COUNT + col]`.
    pub d_y: [f64; N * N],
    /// ∂F/∂ẏ, row-major: `d_ydot[row * COUNT + col]`.
    pub d_ydot: [f64; N * N],
}

impl Default for Linearisation {
    fn default() -> Self {
        Self {
            residual: [0.0; N],
            d_y: [0.0; N * N],
            d_ydot: [0.0; N * N],
        }
    }
}

impl Linearisation {
    /// ∂F_row/∂y_col.
    pub fn d_y(&self, row: usize, col: usize) -> f64 {
        self.d_y[row * N + col]
    }

    /// ∂F_row/∂ẏ_col.
    pub fn d_ydot(&self, row: usize, col: usize) -> f64 {
        self.d_ydot[row * N + col]
    }

    /// J = ∂F/∂y + c ∂F/∂ẏ into `jacobian` (row-major, COUNT × COUNT), c = a0/h the BDF rate
    /// factor.
    pub fn combined_into(&self, c: f64, jacobian: &mut [f64]) {
        assert_eq!(jacobian.len(), N * N, "the Jacobian buffer must be COUNT²");
        for ((j, dy), dyd) in jacobian.iter_mut().zip(&self.d_y).zip(&self.d_ydot) {
            *j = dy + c * dyd;
        }
    }
}

/// The fluid components and the body of one run, bound together (no state: the pulse state
/// and the V_c row are arguments of each evaluation).
#[derive(Clone, Copy, Debug)]
pub struct FluidBodyEquations<'a> {
    pub nozzle: &'a Nozzle,
    pub valve: &'a Valve,
    pub vortex: &'a Vortex,
    pub body: &'a Body,
    /// Feed p_o into the nozzle's exit pressure (otherwise ambient, 0); see the module docs.
    pub overpressure_loads_nozzle: bool,
    /// ΔV_b = V_b − V_c (m³): what the body's chamber volume adds to V_c.
    pub body_volume_offset: f64,
}

impl FluidBodyEquations<'_> {
    /// Exit pressure p_e of the nozzle momentum (Pa): p_o or ambient.
    pub fn exit_pressure(&self, y: &[f64]) -> f64 {
        if self.overpressure_loads_nozzle {
            y[fi::OVERPRESSURE]
        } else {
            0.0
        }
    }

    /// The body's inputs at (y, ẏ).
    pub fn body_inputs(&self, y: &[f64], yd: &[f64]) -> BodyInputs {
        BodyInputs {
            velocity: y[fi::VELOCITY],
            acceleration: yd[fi::VELOCITY],
            nozzle_flow: y[fi::NOZZLE_FLOW],
            nozzle_flow_rate: yd[fi::NOZZLE_FLOW],
            valve_flow: y[fi::VALVE_FLOW],
            chamber_volume: y[fi::VOLUME] + self.body_volume_offset,
            chamber_volume_rate: yd[fi::VOLUME],
            overpressure: y[fi::OVERPRESSURE],
        }
    }

    /// Fills `out` with F(y, ẏ), ∂F/∂y and ∂F/∂ẏ (every entry overwritten) for the pulse state
    /// `pulse` and the V_c row `volume_row`.
    pub fn linearise_into(
        &self,
        y: &[f64],
        yd: &[f64],
        pulse: &PulseState,
        volume_row: VolumeRow,
        out: &mut Linearisation,
    ) {
        assert!(
            y.len() == N && yd.len() == N,
            "the fluid-body set needs {N} unknowns and rates, got {} and {}",
            y.len(),
            yd.len()
        );
        let Linearisation {
            residual: r,
            d_y,
            d_ydot,
        } = out;
        d_y.fill(0.0);
        d_ydot.fill(0.0);
        let mut jy = |row: usize, col: usize, value: f64| d_y[row * N + col] = value;
        let mut jyd = |row: usize, col: usize, value: f64| d_ydot[row * N + col] = value;
        let (v, p, qn, qv) = (
            y[fi::VOLUME],
            y[fi::PRESSURE],
            y[fi::NOZZLE_FLOW],
            y[fi::VALVE_FLOW],
        );

        r[fi::VOLUME] = match volume_row {
            VolumeRow::Wall => v,
            VolumeRow::Prescribed { volume } => v - volume,
        };
        jy(fi::VOLUME, fi::VOLUME, 1.0);

        let mb = mass_balance_residual(yd[fi::VOLUME], qv, qn);
        r[fi::PRESSURE] = mb.value;
        jyd(fi::PRESSURE, fi::VOLUME, mb.d_volume_rate);
        jy(fi::PRESSURE, fi::VALVE_FLOW, mb.d_valve_flow);
        jy(fi::PRESSURE, fi::NOZZLE_FLOW, mb.d_nozzle_flow);

        let nz = self
            .nozzle
            .momentum_residual(qn, yd[fi::NOZZLE_FLOW], p, self.exit_pressure(y));
        r[fi::NOZZLE_FLOW] = nz.value;
        jy(fi::NOZZLE_FLOW, fi::NOZZLE_FLOW, nz.d_flow);
        jyd(fi::NOZZLE_FLOW, fi::NOZZLE_FLOW, nz.d_flow_rate);
        jy(fi::NOZZLE_FLOW, fi::PRESSURE, nz.d_chamber_pressure);
        // The column in the accelerating body frame (module docs).
        let column = self.body.column_inertia();
        r[fi::NOZZLE_FLOW] -= column * yd[fi::VELOCITY];
        jyd(fi::NOZZLE_FLOW, fi::VELOCITY, -column);
        if self.overpressure_loads_nozzle {
            jy(fi::NOZZLE_FLOW, fi::OVERPRESSURE, nz.d_exit_pressure);
        }

        let vf = self.valve.flow_residual(qv, y[fi::OPENING], p);
        r[fi::VALVE_FLOW] = vf.value;
        jy(fi::VALVE_FLOW, fi::VALVE_FLOW, vf.d_valve_flow);
        jy(fi::VALVE_FLOW, fi::OPENING, vf.d_opening);
        jy(fi::VALVE_FLOW, fi::PRESSURE, vf.d_chamber_pressure);

        let vo = self
            .valve
            .opening_residual(y[fi::OPENING], yd[fi::OPENING], p);
        r[fi::OPENING] = vo.value;
        jy(fi::OPENING, fi::OPENING, vo.d_opening);
        jyd(fi::OPENING, fi::OPENING, vo.d_opening_rate);
        jy(fi::OPENING, fi::PRESSURE, vo.d_chamber_pressure);

        let op = self.vortex.overpressure_residual(
            y[fi::OVERPRESSURE],
            qn,
            yd[fi::NOZZLE_FLOW],
            y[fi::STROKE],
            pulse,
        );
        r[fi::OVERPRESSURE] = op.value;
        jy(fi::OVERPRESSURE, fi::OVERPRESSURE, op.d_overpressure);
        jy(fi::OVERPRESSURE, fi::NOZZLE_FLOW, op.d_flow);
        jyd(fi::OVERPRESSURE, fi::NOZZLE_FLOW, op.d_flow_rate);
        jy(fi::OVERPRESSURE, fi::STROKE, op.d_stroke);

        let st = self.vortex.stroke_residual(yd[fi::STROKE], qn);
        r[fi::STROKE] = st.value;
        jyd(fi::STROKE, fi::STROKE, st.d_stroke_rate);
        jy(fi::STROKE, fi::NOZZLE_FLOW, st.d_flow);

        r[fi::POSITION] = yd[fi::POSITION] - y[fi::VELOCITY];
        jyd(fi::POSITION, fi::POSITION, 1.0);
        jy(fi::POSITION, fi::VELOCITY, -1.0);

        let b = self.body.momentum_residual(&self.body_inputs(y, yd));
        r[fi::VELOCITY] = b.value;
        jy(fi::VELOCITY, fi::VELOCITY, b.d_velocity);
        jyd(fi::VELOCITY, fi::VELOCITY, b.d_acceleration);
        jy(fi::VELOCITY, fi::NOZZLE_FLOW, b.d_nozzle_flow);
        jyd(fi::VELOCITY, fi::NOZZLE_FLOW, b.d_nozzle_flow_rate);
        jy(fi::VELOCITY, fi::VALVE_FLOW, b.d_valve_flow);
        jy(fi::VELOCITY, fi::VOLUME, b.d_chamber_volume);
        jyd(fi::VELOCITY, fi::VOLUME, b.d_chamber_volume_rate);
        jy(fi::VELOCITY, fi::OVERPRESSURE, b.d_overpressure);

        r[fi::NOZZLE_VOLUME] = yd[fi::NOZZLE_VOLUME] - qn;
        jyd(fi::NOZZLE_VOLUME, fi::NOZZLE_VOLUME, 1.0);
        jy(fi::NOZZLE_VOLUME, fi::NOZZLE_FLOW, -1.0);
        r[fi::VALVE_VOLUME] = yd[fi::VALVE_VOLUME] - qv;
        jyd(fi::VALVE_VOLUME, fi::VALVE_VOLUME, 1.0);
        jy(fi::VALVE_VOLUME, fi::VALVE_FLOW, -1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyParams;
    use crate::common::WaterParams;
    use crate::fluid::nozzle::NozzleParams;
    use crate::fluid::valve::ValveParams;
    use crate::fluid::vortex::VortexParams;

    struct Components {
        nozzle: Nozzle,
        valve: Valve,
        vortex: Vortex,
        body: Body,
    }

    /// The robot's components with the impulse-ratio term and backflow recovery on, so that
    /// every coupling entry is non-zero.
    fn components() -> Components {
        let water = WaterParams::default();
        let nozzle = Nozzle::try_new(NozzleParams::default(), water).unwrap();
        let vortex = VortexParams {
            formation_impulse_ratio: 1.2,
            ..VortexParams::default()
        };
        let body = BodyParams {
            backflow_momentum_recovery: 0.3,
            flow_regularisation: 1e-7,
            ..BodyParams::default()
        };
        Components {
            valve: Valve::try_new(ValveParams::default(), water).unwrap(),
            vortex: Vortex::try_new(vortex, water, nozzle.diameter()).unwrap(),
            body: Body::try_new(body, water, nozzle.area(), nozzle.internal_column_length())
                .unwrap(),
            nozzle,
        }
    }

    /// ∂F/∂y and ∂F/∂ẏ against central differences, in outflow during ring formation and in
    /// backflow with the valve open, for both V_c rows, with and without p_o on the nozzle
    /// exit and with a body-volume offset.
    #[test]
    fn partials_match_finite_differences() {
        let c = components();
        let pulse = PulseState {
            in_pulse: true,
            stroke_at_start: 0.01,
            ..PulseState::default()
        };
        // [V_c, p_c, Q_n, Q_v, y_v, p_o, S, x_b, U, W_n, W_v] and their rates.
        let states: [[f64; N]; 2] = [
            [
                3.6e-4, 150.0, 2e-4, 1e-6, 0.1, 12.0, 0.12, 0.3, 0.05, 1e-4, 1e-6,
            ],
            [
                3.8e-4, -60.0, -6e-5, 1.2e-4, 0.6, -1.0, 0.14, 0.5, 0.08, 1.0e-4, 3e-5,
            ],
        ];
        let rates: [[f64; N]; 2] = [
            [-2e-4, 0.0, 1e-3, 0.0, -2.0, 0.0, 0.3, 0.05, 0.2, 2e-4, 1e-6],
            [
                1.5e-4, 0.0, -5e-4, 2e-4, 3.0, 0.0, -0.1, 0.08, -0.1, -6e-5, 1.2e-4,
            ],
        ];
        let rows = [VolumeRow::Wall, VolumeRow::Prescribed { volume: 3.7e-4 }];
        let variants = [(false, 0.0), (true, 0.0), (false, 1.5e-4)];
        let (mut lin, mut plus, mut minus) = (
            Linearisation::default(),
            Linearisation::default(),
            Linearisation::default(),
        );
        for (overpressure_loads_nozzle, body_volume_offset) in variants {
            let eq = FluidBodyEquations {
                nozzle: &c.nozzle,
                valve: &c.valve,
                vortex: &c.vortex,
                body: &c.body,
                overpressure_loads_nozzle,
                body_volume_offset,
            };
            for row in rows {
                for (y, yd) in states.iter().zip(&rates) {
                    eq.linearise_into(y, yd, &pulse, row, &mut lin);
                    for j in 0..N {
                        for which in ["y", "ẏ"] {
                            let h = 1e-6 * SCALES[j];
                            let (mut yp, mut ym, mut ydp, mut ydm) = (*y, *y, *yd, *yd);
                            if which == "y" {
                                yp[j] += h;
                                ym[j] -= h;
                            } else {
                                ydp[j] += h;
                                ydm[j] -= h;
                            }
                            eq.linearise_into(&yp, &ydp, &pulse, row, &mut plus);
                            eq.linearise_into(&ym, &ydm, &pulse, row, &mut minus);
                            for i in 0..N {
                                let fd = (plus.residual[i] - minus.residual[i]) / (2.0 * h);
                                let a = if which == "y" {
                                    lin.d_y(i, j)
                                } else {
                                    lin.d_ydot(i, j)
                                };
                                let row_scale = (0..N)
                                    .map(|k| (lin.d_y(i, k) * SCALES[k]).abs())
                                    .fold(0.0, f64::max);
                                assert!(
                                    (a - fd).abs() * SCALES[j] <= 1e-6 * row_scale + 1e-14,
                                    "{row:?}, p_o on nozzle {overpressure_loads_nozzle}, \
                                     offset {body_volume_offset}: d r{i}/d {which}{j}: \
                                     analytic {a:e} vs fd {fd:e}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// The nozzle row carries the body-frame term −ρ L_col dU/dt: a body accelerating forwards
    /// (dU/dt > 0) drives outflow, exactly as a chamber over-pressure of ρ L_col dU/dt would,
    /// with L_col = L + δ_in; its coefficient is the body's column reaction's (a symmetric
    /// inertia coupling), and it is off with the column reaction.
    #[test]
    fn nozzle_row_sees_the_body_acceleration() {
        let c = components();
        let y = [
            3.6e-4, 150.0, 2e-4, 1e-6, 0.1, 12.0, 0.12, 0.3, 0.05, 1e-4, 1e-6,
        ];
        let yd = [-2e-4, 0.0, 1e-3, 0.0, -2.0, 0.0, 0.3, 0.05, 0.2, 2e-4, 1e-6];
        let pulse = PulseState::default();
        let residual = |body: &Body, y: &[f64; N], yd: &[f64; N]| {
            let eq = FluidBodyEquations {
                nozzle: &c.nozzle,
                valve: &c.valve,
                vortex: &c.vortex,
                body,
                overpressure_loads_nozzle: false,
                body_volume_offset: 0.0,
            };
            let mut lin = Linearisation::default();
            eq.linearise_into(y, yd, &pulse, VolumeRow::Wall, &mut lin);
            lin
        };
        let rho_l = 1000.0 * c.nozzle.internal_column_length();
        assert_eq!(c.body.column_inertia(), rho_l);
        let a = 0.7;
        let mut accelerating = yd;
        accelerating[fi::VELOCITY] += a;
        let mut pressurised = y;
        pressurised[fi::PRESSURE] += rho_l * a;
        let (base, acc, press) = (
            residual(&c.body, &y, &yd),
            residual(&c.body, &y, &accelerating),
            residual(&c.body, &pressurised, &yd),
        );
        let change = acc.residual[fi::NOZZLE_FLOW] - base.residual[fi::NOZZLE_FLOW];
        println!("ρ L_col = {rho_l:.3} kg/m², row change at dU/dt = {a}: {change:.4} Pa");
        assert!((change + rho_l * a).abs() < 1e-9 * rho_l);
        assert!((acc.residual[fi::NOZZLE_FLOW] - press.residual[fi::NOZZLE_FLOW]).abs() < 1e-9);
        assert_eq!(base.d_ydot(fi::NOZZLE_FLOW, fi::VELOCITY), -rho_l);
        // The body row's ∂/∂(dQ_n/dt) is the same coefficient: a symmetric inertia matrix.
        assert_eq!(base.d_ydot(fi::VELOCITY, fi::NOZZLE_FLOW), -rho_l);
        let off = BodyParams {
            column_reaction: false,
            ..*c.body.params()
        };
        let off = Body::try_new(
            off,
            WaterParams::default(),
            c.nozzle.area(),
            c.nozzle.internal_column_length(),
        )
        .unwrap();
        let (base, acc) = (residual(&off, &y, &yd), residual(&off, &y, &accelerating));
        assert_eq!(
            acc.residual[fi::NOZZLE_FLOW],
            base.residual[fi::NOZZLE_FLOW]
        );
        assert_eq!(base.d_ydot(fi::NOZZLE_FLOW, fi::VELOCITY), 0.0);
    }

    /// The V_c row is the only one the two models differ in.
    #[test]
    fn volume_rows_differ_only_in_the_volume_residual() {
        let c = components();
        let eq = FluidBodyEquations {
            nozzle: &c.nozzle,
            valve: &c.valve,
            vortex: &c.vortex,
            body: &c.body,
            overpressure_loads_nozzle: false,
            body_volume_offset: 0.0,
        };
        let y = [
            3.6e-4, 150.0, 2e-4, 1e-6, 0.1, 12.0, 0.12, 0.3, 0.05, 1e-4, 1e-6,
        ];
        let yd = [-2e-4, 0.0, 1e-3, 0.0, -2.0, 0.0, 0.3, 0.05, 0.2, 2e-4, 1e-6];
        let pulse = PulseState::default();
        let (mut wall, mut prescribed) = (Linearisation::default(), Linearisation::default());
        eq.linearise_into(&y, &yd, &pulse, VolumeRow::Wall, &mut wall);
        let volume = 3.5e-4;
        let row = VolumeRow::Prescribed { volume };
        eq.linearise_into(&y, &yd, &pulse, row, &mut prescribed);
        assert_eq!(wall.residual[fi::VOLUME], y[fi::VOLUME]);
        assert_eq!(prescribed.residual[fi::VOLUME], y[fi::VOLUME] - volume);
        for i in (0..N).filter(|&i| i != fi::VOLUME) {
            assert_eq!(wall.residual[i], prescribed.residual[i], "row {i}");
        }
        assert_eq!(wall.d_y, prescribed.d_y);
        assert_eq!(wall.d_ydot, prescribed.d_ydot);
    }
}
