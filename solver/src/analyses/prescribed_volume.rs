//! Prescribed-volume analysis: the chamber volume follows a programme V_c(t); nozzle, valve,
//! vortex over-pressure and body respond.
//!
//! The equations are the shared fluid-body set [`crate::fluid::equations`] (the coupled model
//! uses the same set), in its unknown order, all at the new time level, one Newton per step:
//!
//! ```text
//! y = [V_c, p_c, Q_n, Q_v, y_v, p_o, S, x, U, W_n, W_v]
//! ```
//!
//! with S = ∫Q_n/A_n dt (stroke, for the formation time), W_n = ∫Q_n dt and W_v = ∫Q_v dt
//! (volumes through nozzle and valve). Residuals: chamber mass balance dV_c/dt − Q_v + Q_n
//! (`chamber`), nozzle momentum (`nozzle`), valve flow and opening (`valve`), over-pressure and
//! stroke (`vortex`), dx/dt − U, body momentum (`crate::body`), dW_n/dt − Q_n, dW_v/dt − Q_v,
//! and the V_c row V_c − V_prog(t) = 0 (`VolumeRow::Prescribed`; the only row in which this
//! model differs from the coupled one). V_c is an unknown (pinned to the programme) so that its
//! rate is the integrator's own difference of the programme, exactly as a structural V_c(q)
//! would be in the coupled model; the programme's analytic rate is only reported. V_c is the
//! whole chamber, so the body sees V_b = V_c.
//!
//! Time integration: BDF2 ([`crate::time::bdf`]) with a fixed step (first step BDF1) or optional
//! local-error control ([`StepControl`]). Since the mass
//! balance, the volume counters and the programme residual are linear, the discrete balance
//! (V_c − V_c(0)) − (W_v − W_n) = 0 holds to round-off at every step; it is reported relative to
//! the programme's volume swing.
//!
//! Exit pressure in the nozzle momentum: ambient (0) by default, because the nozzle's outlet end
//! correction already carries the inertia of the outer fluid the over-pressure model describes
//! (see `docs/physics.md §5`); `overpressure_loads_nozzle` feeds p_o into it instead.
//!
//! Pulses: a pulse starts when outflow begins after a period without outflow ([`PulseState`]);
//! per-pulse integrals run from one pulse start to the next (or to the end of the run).

use crate::body::{Body, BodyParams};
use crate::common::{ParamError, ParamProblem, WaterParams};
use crate::fluid::equations::{index as fi, FluidBodyEquations, Linearisation, VolumeRow, SCALES};
use crate::fluid::nozzle::{Nozzle, NozzleParams};
use crate::fluid::valve::{Valve, ValveParams};
use crate::fluid::vortex::{PulseEvent, PulseState, Vortex, VortexParams};
use crate::time::bdf::{
    step_factor, Bdf2, DaeSystem, ErrorEstimate, History, NewtonError, NewtonParams,
};
use nalgebra::DMatrix;
use thiserror::Error;

/// A chamber-volume programme V_c(t) (m³) with its rate (m³/s).
pub trait VolumeProgramme {
    fn volume(&self, time: f64) -> f64;
    fn volume_rate(&self, time: f64) -> f64;
}

/// V_c(t) = V_full − ½ V_e,max (1 − cos(2π t/T)): expulsion in the first half-period, refill in
/// the second, from rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SinusoidalVolume {
    /// Full chamber volume V_full (m³).
    pub full_volume: f64,
    /// Maximum expelled volume V_e,max (m³); 100 ml for the robot (Table I).
    pub max_expelled_volume: f64,
    /// Pulsation period T (s); 1.67 s and 1.18 s for the paper's two rates.
    pub period: f64,
}

impl VolumeProgramme for SinusoidalVolume {
    fn volume(&self, time: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI / self.period;
        self.full_volume - 0.5 * self.max_expelled_volume * (1.0 - (w * time).cos())
    }
    fn volume_rate(&self, time: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI / self.period;
        -0.5 * self.max_expelled_volume * w * (w * time).sin()
    }
}

/// Piecewise-linear table V_c(t_i) (held constant outside the table), e.g. a lumped model's
/// V_e(t) mapped to V_full − V_e.
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedVolume {
    times: Vec<f64>,
    volumes: Vec<f64>,
}

impl TabulatedVolume {
    /// Times must be strictly increasing and finite, volumes finite and > 0, at least 2 rows.
    pub fn try_new(times: Vec<f64>, volumes: Vec<f64>) -> Result<Self, ParamError> {
        let mut problems: Vec<ParamProblem> = Vec::new();
        if times.len() != volumes.len() || times.len() < 2 {
            problems.push((
                "times",
                format!(
                    "need >= 2 rows of equal length, got {} times and {} volumes",
                    times.len(),
                    volumes.len()
                ),
            ));
        }
        if let Some(i) = times
            .windows(2)
            .position(|w| w[1] <= w[0] || !w[1].is_finite() || w[0].is_nan())
        {
            problems.push((
                "times",
                format!(
                    "must be finite and strictly increasing, row {} is {} after {}",
                    i + 1,
                    times[i + 1],
                    times[i]
                ),
            ));
        }
        if let Some(i) = volumes.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            problems.push((
                "volumes",
                format!("must be finite and > 0, row {i} is {}", volumes[i]),
            ));
        }
        crate::common::check("tabulated volume", problems)?;
        Ok(Self { times, volumes })
    }

    fn segment(&self, time: f64) -> usize {
        let i = self.times.partition_point(|t| *t <= time);
        i.clamp(1, self.times.len() - 1) - 1
    }
}

impl VolumeProgramme for TabulatedVolume {
    fn volume(&self, time: f64) -> f64 {
        let (t, v) = (&self.times, &self.volumes);
        if time <= t[0] {
            return v[0];
        }
        if time >= t[t.len() - 1] {
            return v[v.len() - 1];
        }
        let i = self.segment(time);
        v[i] + (v[i + 1] - v[i]) * (time - t[i]) / (t[i + 1] - t[i])
    }
    fn volume_rate(&self, time: f64) -> f64 {
        let t = &self.times;
        if time < t[0] || time >= t[t.len() - 1] {
            return 0.0;
        }
        let i = self.segment(time);
        (self.volumes[i + 1] - self.volumes[i]) / (t[i + 1] - t[i])
    }
}

/// A programme given by a closure returning (V_c, dV_c/dt).
pub struct FnVolume<F: Fn(f64) -> (f64, f64)>(pub F);

impl<F: Fn(f64) -> (f64, f64)> VolumeProgramme for FnVolume<F> {
    fn volume(&self, time: f64) -> f64 {
        (self.0)(time).0
    }
    fn volume_rate(&self, time: f64) -> f64 {
        (self.0)(time).1
    }
}

/// Physics of the prescribed-volume run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrescribedVolumeModel {
    pub water: WaterParams,
    pub nozzle: NozzleParams,
    pub valve: ValveParams,
    pub vortex: VortexParams,
    pub body: BodyParams,
}

/// Run parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrescribedVolumeParams {
    /// End time (s). Default 6.68 (four 1.67 s pulses). Valid: > 0.
    pub end_time: f64,
    /// Fixed time step (s); the last step is shortened to land on `end_time`. Default 1e-3.
    /// Valid: > 0.
    pub time_step: f64,
    pub newton: NewtonParams,
    /// Feed p_o into the nozzle's exit pressure (see module docs). Default false.
    pub overpressure_loads_nozzle: bool,
    /// Adaptive steps; `None` (default) keeps the fixed `time_step`, which is then the first
    /// step of the adaptive run.
    pub step_control: Option<StepControl>,
}

/// Local-error control of the BDF2 step.
///
/// The local error of variable-step BDF2 is −(1+ω)²/(6ω(1+2ω)) h³ y''' (ω = h_n/h_{n−1}); y''' is
/// estimated by the third divided difference of the last four time levels. A step is accepted
/// when max_i |err_i|/(tol (s_i + |y_i|)) ≤ 1 over the differential unknowns (Q_n, valve
/// opening, S, x, U, W_n, W_v; s_i their typical magnitudes), and the next
/// step is h·clamp(0.9 e^(−1/3), 0.2, 2). A Newton failure retries with h/4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepControl {
    /// Relative tolerance tol (−). Default 1e-5. Valid: > 0.
    pub tolerance: f64,
    /// Smallest step (s) before the run fails. Default 1e-7. Valid: > 0.
    pub min_step: f64,
    /// Largest step (s). Default 0.01. Valid: ≥ min_step.
    pub max_step: f64,
}

impl Default for StepControl {
    fn default() -> Self {
        Self {
            tolerance: 1e-5,
            min_step: 1e-7,
            max_step: 0.01,
        }
    }
}

impl Default for PrescribedVolumeParams {
    fn default() -> Self {
        Self {
            end_time: 4.0 * 1.67,
            time_step: 1e-3,
            newton: NewtonParams::default(),
            overpressure_loads_nozzle: false,
            step_control: None,
        }
    }
}

impl PrescribedVolumeParams {
    pub fn validate(&self) -> Vec<ParamProblem> {
        let mut p = Vec::new();
        crate::common::positive(&mut p, "end_time", self.end_time);
        crate::common::positive(&mut p, "time_step", self.time_step);
        crate::common::positive(&mut p, "newton.tolerance", self.newton.tolerance);
        if self.newton.max_iterations == 0 {
            p.push(("newton.max_iterations", "must be >= 1".into()));
        }
        if let Some(c) = &self.step_control {
            crate::common::positive(&mut p, "step_control.tolerance", c.tolerance);
            crate::common::positive(&mut p, "step_control.min_step", c.min_step);
            if c.max_step < c.min_step || c.max_step.is_nan() {
                p.push((
                    "step_control.max_step",
                    format!("must be >= min_step ({}), got {}", c.min_step, c.max_step),
                ));
            }
        }
        p
    }
}

/// Errors of the prescribed-volume run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PrescribedVolumeError {
    #[error(transparent)]
    InvalidParams(#[from] ParamError),
    #[error("step {step} failed: {source}")]
    Step { step: usize, source: NewtonError },
    #[error("step control needs a step below min_step {min_step} s at t = {time} s (last error: {reason})")]
    StepTooSmall {
        time: f64,
        min_step: f64,
        reason: String,
    },
}

/// Time series, one entry per time level (incl. t = 0). SI units; forces along +x.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimeSeries {
    pub time: Vec<f64>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
    pub jet_thrust: Vec<f64>,
    pub overpressure_thrust: Vec<f64>,
    pub column_reaction: Vec<f64>,
    pub backflow_thrust: Vec<f64>,
    pub ram_drag: Vec<f64>,
    pub drag: Vec<f64>,
    pub added_mass_variation: Vec<f64>,
    pub net_force: Vec<f64>,
    pub chamber_pressure: Vec<f64>,
    pub chamber_volume: Vec<f64>,
    /// The programme's analytic rate (the integrator uses its own difference of V_c).
    pub chamber_volume_rate: Vec<f64>,
    pub nozzle_velocity: Vec<f64>,
    pub nozzle_flow: Vec<f64>,
    pub valve_opening: Vec<f64>,
    pub valve_flow: Vec<f64>,
    pub overpressure: Vec<f64>,
    pub formation_time: Vec<f64>,
    /// (V_c − V_c(0)) − (W_v − W_n) (m³): the discrete mass-balance defect.
    pub mass_balance_defect: Vec<f64>,
    /// Sum of the thrust terms: jet + over-pressure + column reaction + backflow (N).
    pub thrust: Vec<f64>,
    /// V_c(0) − V_c (m³).
    pub expelled_volume: Vec<f64>,
    /// Power the chamber wall delivers to the water, −p_c dV_c/dt (W).
    pub chamber_power: Vec<f64>,
    /// Kinetic energy of the nozzle column, ½ I Q_n² (J).
    pub column_energy: Vec<f64>,
    /// Kinetic-energy flux carried away by the jet (W), see `Nozzle::loss_power`.
    pub jet_energy_flux: Vec<f64>,
    /// Power dissipated in nozzle, chamber (backflow) and valve (W).
    pub dissipation_rate: Vec<f64>,
    /// Work rate against the exit pressure, p_e Q_n (W); 0 unless p_o loads the nozzle.
    pub exit_work_rate: Vec<f64>,
    /// Power of the body-frame inertial force on the nozzle column, ρ L_col (dU/dt) Q_n (W): the
    /// column is in the accelerating body frame (`fluid::equations`).
    pub frame_work_rate: Vec<f64>,
}

/// Integrals over one pulse (from its start to the next pulse's start), trapezoidal rule.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PulseIntegrals {
    pub start_time: f64,
    pub end_time: f64,
    /// ∫ ρ Q⁺Q/A dt (N s).
    pub jet_impulse: f64,
    /// ∫ A p_o dt (N s).
    pub overpressure_impulse: f64,
    /// ∫ ρ(L+δ_in) dQ/dt dt (N s), ≈ 0 over a pulse that starts and ends at rest.
    pub column_impulse: f64,
    /// ∫ net force dt (N s).
    pub net_impulse: f64,
    /// ∫ max(Q_n, 0) dt (m³).
    pub volume_out: f64,
    /// ∫ max(Q_v, 0) dt (m³).
    pub refill_valve: f64,
    /// ∫ max(−Q_n, 0) dt (m³).
    pub refill_nozzle: f64,
    /// ∫ max(−Q_v, 0) dt (m³): outflow through the valve while the chamber is pressurised
    /// (leakage, or a lagging flap still open when the expulsion starts).
    pub leakage_out: f64,
    /// Largest t* reached in the pulse (−).
    pub max_formation_time: f64,
    /// V_c(end) − V_c(start) (m³); the window runs between pulse detections, not exactly over a
    /// programme period.
    pub volume_change: f64,
    /// Slug circulation Γ_U = ½ ∫ max(u, 0)² dt (m²/s).
    pub circulation: f64,
    /// Slug energy E_U = ½ρA ∫ max(u, 0)³ dt (J).
    pub slug_energy: f64,
}

impl PulseIntegrals {
    /// Fraction of the refill that came backwards through the nozzle.
    pub fn nozzle_refill_fraction(&self) -> f64 {
        self.refill_nozzle / (self.refill_nozzle + self.refill_valve)
    }
}

/// Run statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrescribedVolumeInfo {
    /// Accepted steps.
    pub steps: usize,
    /// Steps rejected by the step control (error too large or Newton failure).
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    pub max_newton_iterations: usize,
    /// max_n |(V_c − V_c(0)) − (W_v − W_n)| / max_n |V_c − V_c(0)| (−).
    pub mass_balance_error: f64,
    /// max over the run (after its first 0.1 s) of |∫(P_chamber + P_frame) dt − ΔE_column −
    /// ∫(jet + dissipation + exit work) dt| / ∫|P_chamber + P_frame| dt, the integrals from the
    /// start (trapezoidal sums; −): the body-frame fluid energy balance, closing at the
    /// integrator's O(h²); P_frame = ρL_col (dU/dt) Q_n is the work of the body frame's
    /// inertial force on the column.
    pub energy_balance_error: f64,
}

/// Everything a run returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PrescribedVolumeResult {
    pub series: TimeSeries,
    pub pulses: Vec<PulseIntegrals>,
    pub info: PrescribedVolumeInfo,
}

const N: usize = fi::COUNT;
/// Unknowns that carry their own dynamics; the algebraic ones (Q_v, p_c, p_o, V_c) are left out
/// of the error test, as usual for DAEs: p_c and p_o are of index 2 and follow second
/// differences of the programme, and V_c is pinned exactly.
const DIFFERENTIAL: [usize; 7] = [
    fi::NOZZLE_FLOW,
    fi::OPENING,
    fi::STROKE,
    fi::POSITION,
    fi::VELOCITY,
    fi::NOZZLE_VOLUME,
    fi::VALVE_VOLUME,
];

/// The components of a run; the equation set borrows them.
struct Components {
    nozzle: Nozzle,
    valve: Valve,
    vortex: Vortex,
    body: Body,
}

/// The fluid-body set as a dense DAE, with the V_c row pinned to the programme; the pulse state
/// is the only thing that changes between steps.
struct System<'a, P: VolumeProgramme> {
    equations: FluidBodyEquations<'a>,
    programme: &'a P,
    pulse: PulseState,
}

impl<P: VolumeProgramme> DaeSystem for System<'_, P> {
    fn dimension(&self) -> usize {
        N
    }

    fn residual_jacobian_into(
        &self,
        t: f64,
        y: &[f64],
        yd: &[f64],
        r: &mut [f64],
        jy: &mut DMatrix<f64>,
        jyd: &mut DMatrix<f64>,
    ) {
        let mut lin = Linearisation::default();
        let row = VolumeRow::Prescribed {
            volume: self.programme.volume(t),
        };
        self.equations
            .linearise_into(y, yd, &self.pulse, row, &mut lin);
        r.copy_from_slice(&lin.residual);
        for i in 0..N {
            for j in 0..N {
                jy[(i, j)] = lin.d_y(i, j);
                jyd[(i, j)] = lin.d_ydot(i, j);
            }
        }
    }

    fn scale(&self, i: usize) -> f64 {
        SCALES[i]
    }
}

/// Runs the prescribed-volume analysis from rest (Q_n = Q_v = U = x = 0, valve closed) at t = 0:
/// a thin loop over [`PrescribedVolumeRun`].
pub fn run_prescribed_volume<P: VolumeProgramme>(
    model: &PrescribedVolumeModel,
    programme: &P,
    params: &PrescribedVolumeParams,
) -> Result<PrescribedVolumeResult, PrescribedVolumeError> {
    let mut run = PrescribedVolumeRun::try_new(model, programme, params)?;
    while !run.finished() {
        run.step()?;
    }
    Ok(run.into_result())
}

fn equations(c: &Components, overpressure_loads_nozzle: bool) -> FluidBodyEquations<'_> {
    FluidBodyEquations {
        nozzle: &c.nozzle,
        valve: &c.valve,
        vortex: &c.vortex,
        body: &c.body,
        overpressure_loads_nozzle,
        // V_c is the whole chamber.
        body_volume_offset: 0.0,
    }
}

/// A prescribed-volume run in progress, one accepted BDF2 step per
/// [`PrescribedVolumeRun::step`] (rejected attempts of the step control are retried inside
/// it): the state, the series of every time level, the pulse bookkeeping and the counters.
pub struct PrescribedVolumeRun<'p, P: VolumeProgramme> {
    components: Components,
    programme: &'p P,
    params: PrescribedVolumeParams,
    pulse: PulseState,
    y: [f64; N],
    v0: f64,
    series: TimeSeries,
    pulse_starts: Vec<usize>,
    info: PrescribedVolumeInfo,
    bdf: Bdf2,
    /// The last two accepted levels before the current one: (state, time).
    previous: Option<([f64; N], f64)>,
    before_previous: Option<([f64; N], f64)>,
    time: f64,
    /// The step the next attempt tries (s).
    next_step: f64,
}

impl<'p, P: VolumeProgramme> PrescribedVolumeRun<'p, P> {
    /// The run at rest at t = 0, its first time level recorded.
    pub fn try_new(
        model: &PrescribedVolumeModel,
        programme: &'p P,
        params: &PrescribedVolumeParams,
    ) -> Result<Self, PrescribedVolumeError> {
        crate::common::check("prescribed-volume run", params.validate())?;
        let nozzle = Nozzle::try_new(model.nozzle, model.water)?;
        let valve = Valve::try_new(model.valve, model.water)?;
        let vortex = Vortex::try_new(model.vortex, model.water, nozzle.diameter())?;
        let body = Body::try_new(
            model.body,
            model.water,
            nozzle.area(),
            nozzle.internal_column_length(),
        )?;
        let components = Components {
            nozzle,
            valve,
            vortex,
            body,
        };
        let mut y = [0.0; N];
        y[fi::VOLUME] = programme.volume(0.0);
        let v0 = y[fi::VOLUME];
        let mut series = TimeSeries::default();
        let system = System {
            equations: equations(&components, params.overpressure_loads_nozzle),
            programme,
            pulse: PulseState::default(),
        };
        record(&mut series, &system, 0.0, &y, &[0.0; N], v0);
        Ok(PrescribedVolumeRun {
            components,
            programme,
            params: *params,
            pulse: PulseState::default(),
            y,
            v0,
            series,
            pulse_starts: Vec::new(),
            info: PrescribedVolumeInfo::default(),
            bdf: Bdf2::new(N),
            previous: None,
            before_previous: None,
            time: 0.0,
            next_step: params.time_step,
        })
    }

    /// Time of the current level (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Whether the run has reached the end time.
    pub fn finished(&self) -> bool {
        self.time >= self.params.end_time * (1.0 - 1e-14)
    }

    /// The level the next attempt ends on (s): the step control's step (clamped to its
    /// bounds) or the fixed step, stretched onto the end time when it reaches it.
    pub fn next_time(&self) -> f64 {
        let h = match &self.params.step_control {
            Some(c) => self.next_step.clamp(c.min_step, c.max_step),
            None => self.next_step,
        };
        let remaining = self.params.end_time - self.time;
        if h >= remaining * (1.0 - 1e-12) {
            self.params.end_time
        } else {
            self.time + h
        }
    }

    /// Every time level so far.
    pub fn series(&self) -> &TimeSeries {
        &self.series
    }

    /// One accepted step; with step control, rejected attempts are retried with a smaller
    /// step until one is accepted or the step falls below `min_step`. A failed step leaves the
    /// run at its last accepted level.
    pub fn step(&mut self) -> Result<(), PrescribedVolumeError> {
        assert!(
            !self.finished(),
            "a prescribed-volume step after the end time"
        );
        let params = self.params;
        let v0 = self.v0;
        let mut system = System {
            equations: equations(&self.components, params.overpressure_loads_nozzle),
            programme: self.programme,
            pulse: self.pulse,
        };
        let components = &self.components;
        let (y, info, h, t) = (&mut self.y, &mut self.info, &mut self.next_step, self.time);
        loop {
            if let Some(c) = &params.step_control {
                *h = h.clamp(c.min_step, c.max_step);
            }
            let remaining = params.end_time - t;
            let t_new = if *h >= remaining * (1.0 - 1e-12) {
                params.end_time
            } else {
                t + *h
            };
            let h_step = t_new - t;
            let old = *y;
            let old_pulse = system.pulse;
            components.vortex.begin_step(
                &mut system.pulse,
                y[fi::STROKE],
                components.nozzle.velocity(y[fi::NOZZLE_FLOW]),
                t,
            );
            let history = self.previous.as_ref().map(|(s, tp)| History {
                state: s,
                step: t - tp,
            });
            let result = self
                .bdf
                .step(&system, t_new, h_step, y, history, &params.newton);
            let (ydot, step_info) = match (result, &params.step_control) {
                (Ok((ydot, step_info)), _) => {
                    (<[f64; N]>::try_from(ydot).expect("dimension N"), step_info)
                }
                (Err(source), None) => {
                    *y = old;
                    return Err(PrescribedVolumeError::Step {
                        step: info.steps,
                        source,
                    });
                }
                (Err(source), Some(c)) => {
                    *y = old;
                    system.pulse = old_pulse;
                    info.rejected_steps += 1;
                    *h = 0.25 * h_step;
                    if *h < c.min_step {
                        return Err(PrescribedVolumeError::StepTooSmall {
                            time: t,
                            min_step: c.min_step,
                            reason: source.to_string(),
                        });
                    }
                    continue;
                }
            };
            info.newton_iterations += step_info.iterations;
            info.max_newton_iterations = info.max_newton_iterations.max(step_info.iterations);
            if let (Some(c), Some((y1, t1)), Some((y0, t0))) =
                (&params.step_control, &self.previous, &self.before_previous)
            {
                let e = local_error_norm([y0, y1, &old, y], [*t0, *t1, t, t_new], c.tolerance);
                let factor = step_factor(e);
                if e > 1.0 {
                    *y = old;
                    system.pulse = old_pulse;
                    info.rejected_steps += 1;
                    *h = h_step * factor;
                    if *h < c.min_step {
                        return Err(PrescribedVolumeError::StepTooSmall {
                            time: t,
                            min_step: c.min_step,
                            reason: format!("local error norm {e:.3e}"),
                        });
                    }
                    continue;
                }
                *h = h_step * factor;
            }
            info.steps += 1;
            record(&mut self.series, &system, t_new, y, &ydot, v0);
            if components.vortex.end_step(
                &mut system.pulse,
                components.nozzle.velocity(y[fi::NOZZLE_FLOW]),
            ) == PulseEvent::Started
            {
                self.pulse_starts.push(info.steps - 1);
            }
            self.before_previous = self.previous;
            self.previous = Some((old, t));
            self.time = t_new;
            self.pulse = system.pulse;
            return Ok(());
        }
    }

    /// The run's statistics and pulse integrals over the levels so far.
    pub fn statistics(&self) -> (PrescribedVolumeInfo, Vec<PulseIntegrals>) {
        let mut info = self.info;
        let v0 = self.v0;
        let swing = self
            .series
            .chamber_volume
            .iter()
            .fold(0.0_f64, |m, v| m.max((v - v0).abs()));
        let defect = self
            .series
            .mass_balance_defect
            .iter()
            .fold(0.0_f64, |m, d| m.max(d.abs()));
        info.mass_balance_error = if swing > 0.0 { defect / swing } else { defect };
        info.energy_balance_error = energy_balance_error(&self.series);
        (info, pulse_integrals(&self.series, &self.pulse_starts))
    }

    /// The result: the series with the statistics and pulse integrals.
    pub fn into_result(self) -> PrescribedVolumeResult {
        let (info, pulses) = self.statistics();
        PrescribedVolumeResult {
            series: self.series,
            pulses,
            info,
        }
    }
}

fn record<P: VolumeProgramme>(
    s: &mut TimeSeries,
    system: &System<'_, P>,
    t: f64,
    y: &[f64; N],
    yd: &[f64; N],
    v0: f64,
) {
    let c = &system.equations;
    let f = c.body.forces(&c.body_inputs(y, yd));
    s.time.push(t);
    s.position.push(y[fi::POSITION]);
    s.velocity.push(y[fi::VELOCITY]);
    s.acceleration.push(yd[fi::VELOCITY]);
    s.jet_thrust.push(f.jet_thrust);
    s.overpressure_thrust.push(f.overpressure_thrust);
    s.column_reaction.push(f.column_reaction);
    s.backflow_thrust.push(f.backflow_thrust);
    s.ram_drag.push(f.ram_drag);
    s.drag.push(f.drag);
    s.added_mass_variation.push(f.added_mass_variation);
    s.net_force.push(f.net);
    s.chamber_pressure.push(y[fi::PRESSURE]);
    s.chamber_volume.push(y[fi::VOLUME]);
    s.chamber_volume_rate.push(system.programme.volume_rate(t));
    s.nozzle_velocity
        .push(c.nozzle.velocity(y[fi::NOZZLE_FLOW]));
    s.nozzle_flow.push(y[fi::NOZZLE_FLOW]);
    s.valve_opening.push(y[fi::OPENING]);
    s.valve_flow.push(y[fi::VALVE_FLOW]);
    s.overpressure.push(y[fi::OVERPRESSURE]);
    s.formation_time
        .push(c.vortex.formation_time(y[fi::STROKE], &system.pulse));
    s.mass_balance_defect
        .push((y[fi::VOLUME] - v0) - (y[fi::VALVE_VOLUME] - y[fi::NOZZLE_VOLUME]));
    s.thrust
        .push(f.jet_thrust + f.overpressure_thrust + f.column_reaction + f.backflow_thrust);
    s.expelled_volume.push(v0 - y[fi::VOLUME]);
    s.chamber_power.push(-y[fi::PRESSURE] * yd[fi::VOLUME]);
    s.column_energy
        .push(0.5 * c.nozzle.inertance() * y[fi::NOZZLE_FLOW] * y[fi::NOZZLE_FLOW]);
    let (jet, nozzle_dissipation) = c.nozzle.loss_power(y[fi::NOZZLE_FLOW]);
    s.jet_energy_flux.push(jet);
    s.dissipation_rate
        .push(nozzle_dissipation + c.valve.dissipation(y[fi::OPENING], y[fi::PRESSURE]));
    s.exit_work_rate
        .push(c.exit_pressure(y) * y[fi::NOZZLE_FLOW]);
    s.frame_work_rate
        .push(c.body.column_inertia() * yd[fi::VELOCITY] * y[fi::NOZZLE_FLOW]);
}

/// max_i |C h³ y'''_i| / (tol (s_i + |y_i|)) over the differential unknowns, from the four
/// levels (oldest first) by the shared BDF2 estimate (`time::bdf::ErrorEstimate`).
fn local_error_norm(levels: [&[f64; N]; 4], times: [f64; 4], tolerance: f64) -> f64 {
    let estimate = ErrorEstimate::new(times);
    let mut norm = 0.0_f64;
    for i in DIFFERENTIAL {
        let values = levels.map(|l| l[i]);
        let err = estimate.error(values);
        norm = norm.max(err / (tolerance * (SCALES[i] + values[3].abs())));
    }
    norm
}

/// The largest relative fluid energy balance error over the levels at least 0.1 s after the
/// start (earlier every energy is so small that the ratio says little; the whole run when it is
/// shorter than that): |∫P_in − ΔE_column − ∫outputs| / ∫|P_in| up to each level.
fn energy_balance_error(s: &TimeSeries) -> f64 {
    let n = s.time.len();
    let p = |k: usize| s.chamber_power[k] + s.frame_work_rate[k];
    let out = |k: usize| s.jet_energy_flux[k] + s.dissipation_rate[k] + s.exit_work_rate[k];
    let from = s.time[0] + 0.1_f64.min(s.time[n - 1] - s.time[0]);
    let (mut input, mut input_abs, mut output) = (0.0, 0.0, 0.0);
    let mut worst = 0.0_f64;
    for i in 0..n - 1 {
        let dt = s.time[i + 1] - s.time[i];
        input += 0.5 * (p(i) + p(i + 1)) * dt;
        input_abs += 0.5 * (p(i).abs() + p(i + 1).abs()) * dt;
        output += 0.5 * (out(i) + out(i + 1)) * dt;
        let stored = s.column_energy[i + 1] - s.column_energy[0];
        if s.time[i + 1] >= from && input_abs > 0.0 {
            worst = worst.max((input - stored - output).abs() / input_abs);
        }
    }
    worst
}

fn pulse_integrals(s: &TimeSeries, starts: &[usize]) -> Vec<PulseIntegrals> {
    let last = s.time.len() - 1;
    let trapezoid = |f: &dyn Fn(usize) -> f64, a: usize, b: usize| -> f64 {
        (a..b)
            .map(|i| 0.5 * (f(i) + f(i + 1)) * (s.time[i + 1] - s.time[i]))
            .sum()
    };
    starts
        .iter()
        .enumerate()
        .map(|(k, &a)| {
            let b = starts.get(k + 1).copied().unwrap_or(last);
            PulseIntegrals {
                start_time: s.time[a],
                end_time: s.time[b],
                jet_impulse: trapezoid(&|i| s.jet_thrust[i], a, b),
                overpressure_impulse: trapezoid(&|i| s.overpressure_thrust[i], a, b),
                column_impulse: trapezoid(&|i| s.column_reaction[i], a, b),
                net_impulse: trapezoid(&|i| s.net_force[i], a, b),
                volume_out: trapezoid(&|i| s.nozzle_flow[i].max(0.0), a, b),
                refill_valve: trapezoid(&|i| s.valve_flow[i].max(0.0), a, b),
                refill_nozzle: trapezoid(&|i| (-s.nozzle_flow[i]).max(0.0), a, b),
                leakage_out: trapezoid(&|i| (-s.valve_flow[i]).max(0.0), a, b),
                volume_change: s.chamber_volume[b] - s.chamber_volume[a],
                circulation: trapezoid(&|i| 0.5 * s.nozzle_velocity[i].max(0.0).powi(2), a, b),
                slug_energy: trapezoid(&|i| s.jet_energy_flux[i], a, b),
                max_formation_time: s.formation_time[a..=b]
                    .iter()
                    .fold(0.0_f64, |m, v| m.max(*v)),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::nozzle::NozzleParams;
    use crate::fluid::valve::ValveParams;

    fn nozzle_1() -> NozzleParams {
        NozzleParams::default()
    }

    fn nozzle_2() -> NozzleParams {
        NozzleParams {
            length: 0.060,
            ..NozzleParams::default()
        }
    }

    fn nozzle_3() -> NozzleParams {
        NozzleParams {
            length: 0.060,
            diameter: 0.020,
            ..NozzleParams::default()
        }
    }

    fn sinusoid(period: f64) -> SinusoidalVolume {
        SinusoidalVolume {
            full_volume: 4.2e-4,
            max_expelled_volume: 1.0e-4,
            period,
        }
    }

    fn run(nozzle: NozzleParams, period: f64, pulses: f64, dt: f64) -> PrescribedVolumeResult {
        run_with(nozzle, ValveParams::default(), period, pulses, dt)
    }

    fn run_with(
        nozzle: NozzleParams,
        valve: ValveParams,
        period: f64,
        pulses: f64,
        dt: f64,
    ) -> PrescribedVolumeResult {
        let model = PrescribedVolumeModel {
            nozzle,
            valve,
            ..PrescribedVolumeModel::default()
        };
        let params = PrescribedVolumeParams {
            end_time: pulses * period,
            time_step: dt,
            ..PrescribedVolumeParams::default()
        };
        run_prescribed_volume(&model, &sinusoid(period), &params).unwrap()
    }

    /// The components of the Jacobian tests, with the impulse-ratio term and backflow recovery
    /// on so that every coupling block is non-zero.
    fn jacobian_test_components() -> Components {
        let model = PrescribedVolumeModel {
            vortex: VortexParams {
                formation_impulse_ratio: 1.2,
                ..VortexParams::default()
            },
            body: BodyParams {
                backflow_momentum_recovery: 0.3,
                flow_regularisation: 1e-7,
                ..BodyParams::default()
            },
            ..PrescribedVolumeModel::default()
        };
        let nozzle = Nozzle::try_new(model.nozzle, model.water).unwrap();
        Components {
            valve: Valve::try_new(model.valve, model.water).unwrap(),
            vortex: Vortex::try_new(model.vortex, model.water, nozzle.diameter()).unwrap(),
            body: Body::try_new(
                model.body,
                model.water,
                nozzle.area(),
                nozzle.internal_column_length(),
            )
            .unwrap(),
            nozzle,
        }
    }

    fn equations_of(
        components: &Components,
        overpressure_loads_nozzle: bool,
        body_volume_offset: f64,
    ) -> FluidBodyEquations<'_> {
        FluidBodyEquations {
            nozzle: &components.nozzle,
            valve: &components.valve,
            vortex: &components.vortex,
            body: &components.body,
            overpressure_loads_nozzle,
            body_volume_offset,
        }
    }

    fn ring_forming_pulse() -> PulseState {
        PulseState {
            in_pulse: true,
            stroke_at_start: 0.01,
            ..PulseState::default()
        }
    }

    /// Two states [V_c, p_c, Q_n, Q_v, y_v, p_o, S, x, U, W_n, W_v] and their rates: outflow
    /// during ring formation, and backflow with the valve open.
    const STATES: [[f64; N]; 2] = [
        [
            3.6e-4, 150.0, 2e-4, 1e-6, 0.1, 12.0, 0.12, 0.3, 0.05, 1e-4, 1e-6,
        ],
        [
            3.8e-4, -60.0, -6e-5, 1.2e-4, 0.6, -1.0, 0.14, 0.5, 0.08, 1.0e-4, 3e-5,
        ],
    ];
    const RATES: [[f64; N]; 2] = [
        [-2e-4, 0.0, 1e-3, 0.0, -2.0, 0.0, 0.3, 0.05, 0.2, 2e-4, 1e-6],
        [
            1.5e-4, 0.0, -5e-4, 2e-4, 3.0, 0.0, -0.1, 0.08, -0.1, -6e-5, 1.2e-4,
        ],
    ];

    /// The assembled Jacobians of the driver's system against central differences, with the
    /// over-pressure fed into the nozzle so that every coupling block is non-zero.
    #[test]
    fn assembled_jacobians_match_finite_differences() {
        let components = jacobian_test_components();
        let programme = sinusoid(1.18);
        let system = System {
            equations: equations_of(&components, true, 0.0),
            programme: &programme,
            pulse: ring_forming_pulse(),
        };
        let mut r = [0.0; N];
        let (mut jy, mut jyd) = (DMatrix::zeros(N, N), DMatrix::zeros(N, N));
        let (mut dummy_y, mut dummy_yd) = (DMatrix::zeros(N, N), DMatrix::zeros(N, N));
        for (y, yd) in STATES.iter().zip(&RATES) {
            system.residual_jacobian_into(0.3, y, yd, &mut r, &mut jy, &mut jyd);
            for j in 0..N {
                for (which, analytic) in [(0, &jy), (1, &jyd)] {
                    let h = 1e-6 * SCALES[j];
                    let (mut plus, mut minus) = ([0.0; N], [0.0; N]);
                    let (mut yp, mut ym, mut ydp, mut ydm) = (*y, *y, *yd, *yd);
                    if which == 0 {
                        yp[j] += h;
                        ym[j] -= h;
                    } else {
                        ydp[j] += h;
                        ydm[j] -= h;
                    }
                    system.residual_jacobian_into(
                        0.3,
                        &yp,
                        &ydp,
                        &mut plus,
                        &mut dummy_y,
                        &mut dummy_yd,
                    );
                    system.residual_jacobian_into(
                        0.3,
                        &ym,
                        &ydm,
                        &mut minus,
                        &mut dummy_y,
                        &mut dummy_yd,
                    );
                    for i in 0..N {
                        let fd = (plus[i] - minus[i]) / (2.0 * h);
                        let a = analytic[(i, j)];
                        let row_scale = (0..N)
                            .map(|k| (jy[(i, k)] * SCALES[k]).abs())
                            .fold(0.0, f64::max);
                        assert!(
                            (a - fd).abs() * SCALES[j] <= 1e-6 * row_scale + 1e-14,
                            "d r{i}/d {}{j}: analytic {a:e} vs fd {fd:e}",
                            if which == 0 { "y" } else { "ẏ" }
                        );
                    }
                }
            }
        }
    }

    /// The two adapters of `fluid::equations`, this DAE and the coupled model's element kernel,
    /// give the same residual and the same combined Jacobian ∂F/∂y + c ∂F/∂ẏ at the same state
    /// and rate, bit for bit up to the kernel's row weights, except the V_c row's residual
    /// (V_c − V_prog(t) here, V_c there, the wall adding −w A(q)). The coupled model has no
    /// `overpressure_loads_nozzle`, so the DAE runs with it off.
    #[test]
    fn dae_and_coupled_kernel_see_the_same_equations() {
        use crate::assembly::{DofMap, ElementKernel};
        use crate::coupled::{FluidBodyKernel, Rate, ROW_WEIGHTS};
        let components = jacobian_test_components();
        let programme = sinusoid(1.18);
        let dofs = DofMap::from_sizes(6, 2, N, 0);
        // A BDF2 step of 1.5 ms after one of 1 ms: c = a0/h with a0 = (1+2ω)/(1+ω).
        let (h, omega) = (1.5e-3, 1.5);
        let c = (1.0 + 2.0 * omega) / (1.0 + omega) / h;
        let t = 0.3;
        for body_volume_offset in [0.0, 1.5e-4] {
            let system = System {
                equations: equations_of(&components, false, body_volume_offset),
                programme: &programme,
                pulse: ring_forming_pulse(),
            };
            for (y, yd_target) in STATES.iter().zip(&RATES) {
                // Start values and histories that give the kernel the rate `yd_target`
                // (to round-off; both adapters then see the same ẏ below).
                let start: [f64; N] = std::array::from_fn(|k| y[k] - 0.5 * h * yd_target[k]);
                let rates: [Rate; N] = std::array::from_fn(|k| Rate {
                    start: start[k],
                    history: yd_target[k] - c * (y[k] - start[k]),
                });
                let kernel = FluidBodyKernel {
                    dofs: &dofs,
                    nozzle: &components.nozzle,
                    valve: &components.valve,
                    vortex: &components.vortex,
                    body: &components.body,
                    pulse: ring_forming_pulse(),
                    rate_factor: c,
                    rates,
                    body_volume_offset,
                };
                let (mut r_kernel, mut j_kernel) = ([0.0; N], [0.0; N * N]);
                kernel
                    .force_and_stiffness_into(0, y, &mut r_kernel, &mut j_kernel)
                    .unwrap();

                let yd: [f64; N] =
                    std::array::from_fn(|k| c * (y[k] - rates[k].start) + rates[k].history);
                let mut r = [0.0; N];
                let (mut jy, mut jyd) = (DMatrix::zeros(N, N), DMatrix::zeros(N, N));
                system.residual_jacobian_into(t, y, &yd, &mut r, &mut jy, &mut jyd);

                assert_eq!(r[fi::VOLUME], y[fi::VOLUME] - programme.volume(t));
                assert_eq!(
                    r_kernel[fi::VOLUME],
                    ROW_WEIGHTS[fi::VOLUME] * y[fi::VOLUME]
                );
                for i in 0..N {
                    if i != fi::VOLUME {
                        assert_eq!(r_kernel[i], ROW_WEIGHTS[i] * r[i], "residual row {i}");
                    }
                    for j in 0..N {
                        assert_eq!(
                            j_kernel[i * N + j],
                            ROW_WEIGHTS[i] * (jy[(i, j)] + c * jyd[(i, j)]),
                            "Jacobian ({i}, {j})"
                        );
                    }
                }
                // And the body sees the same inputs (the coupled diagnostics use them).
                let via_kernel = components.body.forces(&kernel.body_inputs(y));
                let via_dae = components
                    .body
                    .forces(&system.equations.body_inputs(y, &yd));
                assert_eq!(via_kernel, via_dae);
            }
        }
    }

    #[test]
    fn mass_balance_holds_to_round_off() {
        let r = run(nozzle_1(), 1.18, 3.0, 1e-3);
        println!(
            "steps {}, Newton iterations {} (max {} per step), mass balance error {:.3e}",
            r.info.steps,
            r.info.newton_iterations,
            r.info.max_newton_iterations,
            r.info.mass_balance_error
        );
        assert!(
            r.info.mass_balance_error < 1e-12,
            "{}",
            r.info.mass_balance_error
        );
        // The volume actually moved, through both paths.
        let p = r.pulses[1];
        assert!(
            p.volume_out > 0.9e-4 && p.refill_valve > 1e-6 && p.refill_nozzle > 1e-6,
            "{p:?}"
        );
    }

    /// The fluid energy balance −p_c dV_c/dt + ρL_col (dU/dt) Q_n = d(½IQ²)/dt + jet flux +
    /// dissipation closes at the integrator's second order (it is an identity of the
    /// continuous equations); the error is the largest over the run after 0.1 s.
    #[test]
    fn energy_balance_closes_at_second_order() {
        let mut previous: Option<f64> = None;
        for n in [800.0, 1600.0, 3200.0] {
            let r = run(nozzle_1(), 1.18, 1.0, 1.18 / n);
            let e = r.info.energy_balance_error;
            let order = previous.map(|p| (p / e).log2());
            println!("T/dt {n}: energy balance error {e:.3e}, observed order {order:?}");
            if let Some(order) = order {
                assert!(order > 1.8, "order {order}");
            }
            previous = Some(e);
        }
        assert!(previous.unwrap() < 1e-4);
    }

    /// Step control: the global error follows the tolerance. (It is not cheaper than the fixed
    /// step for this smooth programme: about 1.5 attempts per accepted step at the switches;
    /// see docs/validation.md §3.)
    #[test]
    fn step_control_meets_tolerances() {
        let period = 1.18;
        let reference = run(nozzle_1(), period, 1.0, period / 25600.0);
        let u_ref = *reference.series.velocity.last().unwrap();
        let mut errors = Vec::new();
        for tolerance in [1e-4, 1e-5, 1e-6] {
            let model = PrescribedVolumeModel::default();
            let params = PrescribedVolumeParams {
                end_time: period,
                time_step: 1e-4,
                step_control: Some(StepControl {
                    tolerance,
                    ..StepControl::default()
                }),
                ..PrescribedVolumeParams::default()
            };
            let r = run_prescribed_volume(&model, &sinusoid(period), &params).unwrap();
            let e = (r.series.velocity.last().unwrap() - u_ref).abs();
            assert_eq!(*r.series.time.last().unwrap(), period);
            assert!(r.info.mass_balance_error < 1e-12);
            println!(
                "tol {tolerance:e}: {} steps ({} rejected), |ΔU(T)| = {e:.3e} m/s",
                r.info.steps, r.info.rejected_steps
            );
            errors.push((tolerance, e, r.info.steps));
        }
        for w in errors.windows(2) {
            let ratio = w[0].1 / w[1].1;
            // Error per unit step ∝ tol with BDF2: global error ∝ tol^(2/3)·… ≥ 10^(2/3) ≈ 4.6 per
            // decade in the asymptotic regime; ask for 3.
            assert!(
                ratio > 3.0,
                "tol {} -> {}: error ratio {ratio}",
                w[0].0,
                w[1].0
            );
        }
        // The global error stays within 20 local tolerances of U's scale (0.1 m/s + |U|).
        for &(tolerance, e, _) in &errors {
            assert!(
                e < 20.0 * tolerance * (0.1 + u_ref.abs()),
                "tol {tolerance}: error {e}"
            );
        }
    }

    /// Table for docs/validation.md §3: Nozzle-1 vs Nozzle-3 at T = 1.67 s and 1.18 s.
    #[test]
    fn nozzle_and_rate_table() {
        println!("| nozzle | T (s) | L/D | max t* | jet impulse (mN s) | over-pressure impulse (mN s) | I_o/I_jet | net impulse (mN s) | volume out (ml) | refill valve (ml) | refill nozzle (ml) | nozzle share | peak p_c (Pa) | min p_c (Pa) | U end (mm/s) |");
        println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        let mut benefit = [[0.0; 2]; 4];
        let mut share = [[0.0; 2]; 4];
        let slow_valve = ValveParams {
            time_constant: 0.2,
            ..ValveParams::default()
        };
        let rows = [
            ("Nozzle-1", nozzle_1(), ValveParams::default()),
            ("Nozzle-3", nozzle_3(), ValveParams::default()),
            ("Nozzle-1, valve τ = 0.2 s", nozzle_1(), slow_valve),
            ("Nozzle-2", nozzle_2(), ValveParams::default()),
        ];
        for (i, (name, nozzle, valve)) in rows.into_iter().enumerate() {
            for (j, period) in [1.67, 1.18].into_iter().enumerate() {
                let r = run_with(nozzle, valve, period, 4.0, period / 1670.0);
                assert!(r.info.mass_balance_error < 1e-12);
                assert!(r.pulses.len() >= 4, "{} pulses", r.pulses.len());
                // Third pulse: past the start-up from rest, complete.
                let p = r.pulses[2];
                let a = 0.25 * std::f64::consts::PI * nozzle.diameter * nozzle.diameter;
                let pmax = r
                    .series
                    .chamber_pressure
                    .iter()
                    .fold(f64::MIN, |m, v| m.max(*v));
                let pmin = r
                    .series
                    .chamber_pressure
                    .iter()
                    .fold(f64::MAX, |m, v| m.min(*v));
                benefit[i][j] = p.overpressure_impulse / p.jet_impulse;
                share[i][j] = p.nozzle_refill_fraction();
                println!(
                    "| {name} | {period} | {:.2} | {:.2} | {:.3} | {:.4} | {:.4} | {:.3} | {:.2} | {:.2} | {:.2} | {:.3} | {:.0} | {:.0} | {:.1} |",
                    p.volume_out / (a * nozzle.diameter),
                    p.max_formation_time,
                    1e3 * p.jet_impulse,
                    1e3 * p.overpressure_impulse,
                    benefit[i][j],
                    1e3 * p.net_impulse,
                    1e6 * p.volume_out,
                    1e6 * p.refill_valve,
                    1e6 * p.refill_nozzle,
                    share[i][j],
                    pmax,
                    pmin,
                    1e3 * r.series.velocity.last().unwrap(),
                );
                // Over a pulse, out − in = −ΔV_c (trapezoidal sums of the same samples), and
                // at least the programme's 100 ml left the chamber (through the nozzle, more
                // when valve inflow runs straight through the decelerating column; a lagging
                // flap lets some out through the valve).
                let balance = p.volume_out + p.leakage_out - p.refill_nozzle - p.refill_valve
                    + p.volume_change;
                assert!(balance.abs() < 1e-12 * 1e-4, "pulse balance {balance}");
                assert!(
                    p.volume_out + p.leakage_out > 0.99e-4,
                    "volume out {}",
                    p.volume_out
                );
            }
        }
        for (n1, n3) in benefit[0].iter().zip(&benefit[1]) {
            assert!(
                n1 > n3,
                "over-pressure benefit Nozzle-1 {n1} vs Nozzle-3 {n3}"
            );
        }
        // The nozzle's share of the refill drops at the faster rate for every nozzle and
        // valve (docs/validation.md §3.6): the sign asserted, and each share to 1e-3 of the
        // table's values (printed to 3 digits there, measured 0.8512 → 0.7377, 0.4480 →
        // 0.4002, 0.8788 → 0.7964, 0.7296 → 0.5806).
        let documented = [
            [0.8512, 0.7377],
            [0.4480, 0.4002],
            [0.8788, 0.7964],
            [0.7296, 0.5806],
        ];
        for (i, s) in share.iter().enumerate() {
            println!(
                "nozzle {i}: refill share through the nozzle {:.4} (T 1.67 s) -> {:.4} (T 1.18 s)",
                s[0], s[1]
            );
            assert!(
                s[1] < s[0] - 0.01,
                "the nozzle's refill share does not drop with the rate: {s:?}"
            );
            for (value, expected) in s.iter().zip(&documented[i]) {
                assert!((value - expected).abs() < 1e-3, "share {s:?}");
            }
        }
    }

    /// dt-refinement of one 1.18 s pulse of Nozzle-1 against T/dt = 25600. The switches of the
    /// model (outflow indicator over u_th/2 = 5 mm/s, about 2.5 ms at the start of the
    /// sinusoid; pinch-off over ±0.2 t*, about 12 ms) must be resolved before the order shows.
    #[test]
    fn time_step_convergence_is_second_order() {
        let period = 1.18;
        let reference = run(nozzle_1(), period, 1.0, period / 25600.0);
        let mut errors = Vec::new();
        for n in [400.0, 800.0, 1600.0, 3200.0, 6400.0] {
            let r = run(nozzle_1(), period, 1.0, period / n);
            let e_u = (r.series.velocity.last().unwrap()
                - reference.series.velocity.last().unwrap())
            .abs();
            let e_x = (r.series.position.last().unwrap()
                - reference.series.position.last().unwrap())
            .abs();
            errors.push((n, e_u, e_x));
        }
        for w in errors.windows(2) {
            let order_u = (w[0].1 / w[1].1).log2();
            let order_x = (w[0].2 / w[1].2).log2();
            println!("T/dt {} -> {}: |ΔU| {:.3e} -> {:.3e} (order {order_u:.2}), |Δx| {:.3e} -> {:.3e} (order {order_x:.2})", w[0].0, w[1].0, w[0].1, w[1].1, w[0].2, w[1].2);
            if w[0].0 >= 800.0 {
                assert!(
                    order_x > 1.8 && order_u > 1.8,
                    "orders U {order_u}, x {order_x}"
                );
            }
        }
    }

    #[test]
    fn tabulated_and_closure_programmes_match_the_sinusoid() {
        let sin = sinusoid(1.18);
        let times: Vec<f64> = (0..=2360).map(|i| i as f64 * 5e-4).collect();
        let volumes: Vec<f64> = times.iter().map(|t| sin.volume(*t)).collect();
        let table = TabulatedVolume::try_new(times, volumes).unwrap();
        let closure = FnVolume(|t| (sin.volume(t), sin.volume_rate(t)));
        let params = PrescribedVolumeParams {
            end_time: 1.18,
            time_step: 1e-3,
            ..PrescribedVolumeParams::default()
        };
        let model = PrescribedVolumeModel::default();
        let a = run_prescribed_volume(&model, &sin, &params).unwrap();
        let b = run_prescribed_volume(&model, &table, &params).unwrap();
        let c = run_prescribed_volume(&model, &closure, &params).unwrap();
        assert_eq!(a.series, c.series);
        let du = (a.series.velocity.last().unwrap() - b.series.velocity.last().unwrap()).abs();
        let u_max = a
            .series
            .velocity
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        println!(
            "table vs analytic sinusoid: |ΔU(T)| = {du:.3e} m/s ({:.2e} of max |U|)",
            du / u_max
        );
        // Measured 1.8e-16 m/s, 5.4e-15 of max |U| (round-off): asserted within 10x.
        assert!(du < 3e-14 * u_max, "{du:e}");
        assert!(TabulatedVolume::try_new(vec![0.0, 0.0], vec![1.0, 1.0]).is_err());
    }
}
