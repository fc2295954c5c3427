//! The paper's lumped model (Serchi, Arienti, Baldoli & Laschi, ICRA 2013, eqs. 1-12): the
//! published baseline every higher-fidelity model is compared with.
//!
//! Kinematics, per step: rod angle α = w t (eq. 8), rod contraction c_rod = 2 l sin(α/2)
//! (eq. 7); shell contraction c = max(c_rod, c_shell) with the recovery law of [`recovery`]
//! (Fig. 6b); the attachments move d = travel x c towards the fairlead (travel ½ or 1, the
//! case key `lumped.attachment_travel`); arc-of-circle lobes give the cross-section A_s(d) ([`lobes`],
//! eqs. 9-12); the expelled volume is V_e = ΔS (A_0 − A_s) with ΔS = Cs c (eqs. 2-3 read as a
//! volume balance). Dynamics (eq. 1), explicit Euler as in the paper:
//!
//! ```text
//! (M + m + χ) dU/dt = −½ ρ Cd A_ref U|U| + T,     m = ρ (V_c0 − V_e),
//! T = ρ Q (Cf Q/A_N − U)  while Q = dV_e/dt > 0 (expulsion), 0 during refill (eqs. 4-6),
//! ```
//!
//! where the eq. 1 added-mass term −χ dU/dt is moved to the left. Q over a step is the exact
//! difference quotient of V_e, so the expelled and jetted volumes agree to round-off. Sign
//! conventions: x and U positive forward (+x), thrust positive forward, V_e ≥ 0 is the volume
//! squeezed out of the chamber. docs/physics.md records every reading of the OCR'd equations.

pub mod lobes;
pub mod recovery;

use crate::cables::rod;
use crate::output::{Channel, Checkpoint, CheckpointError, StateReader, StateWriter, StepRecord};
use crate::time::{Model, StepError};
use lobes::{LobeGeometry, LobeShape};
use recovery::{RecoveryClock, RecoveryLaw};
use std::f64::consts::TAU;

/// Plain parameters of the lumped model, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct LumpedParams {
    /// Dry body mass M, kg.
    pub body_mass: f64,
    /// Water in the chamber at rest V_c0, m³.
    pub chamber_volume: f64,
    /// Added mass χ, kg.
    pub added_mass: f64,
    /// Drag coefficient Cd.
    pub drag_coefficient: f64,
    /// Drag reference area A_ref, m².
    pub reference_area: f64,
    /// Water density ρ, kg/m³.
    pub density: f64,
    /// Nozzle exit area A_N, m².
    pub nozzle_area: f64,
    /// Flow loss coefficient Cf.
    pub flow_coefficient: f64,
    /// ΔS coefficient Cs.
    pub volume_coefficient: f64,
    /// Attachment displacement per cable contraction (½ or 1).
    pub travel: f64,
    /// Rod length l, m.
    pub rod_length: f64,
    /// Rod angular velocity w, rad/s.
    pub angular_velocity: f64,
    /// Time step, s.
    pub time_step: f64,
    /// Recovery law of the shell.
    pub recovery: RecoveryLaw,
    /// Radius of the circle the attachments sit on, m.
    pub radius: f64,
    /// Cable attachment angles, rad.
    pub attachment_angles: Vec<f64>,
    /// Fairlead position, m.
    pub fairlead: [f64; 2],
    /// Outline points per lobe for the stored wall snapshots.
    pub outline_points_per_lobe: usize,
}

/// The prognostic state: plain data.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LumpedState {
    /// Time, s.
    pub time: f64,
    /// Shell (attachment) contraction c, m.
    pub contraction: f64,
    /// Expelled volume V_e, m³.
    pub expelled_volume: f64,
    /// Body position x, m.
    pub position: f64,
    /// Body velocity U, m/s.
    pub velocity: f64,
}

/// Quantities of the last step, kept for output.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct StepDiagnostics {
    rod_contraction: f64,
    flow_rate: f64,
    thrust: f64,
    drag: f64,
    acceleration: f64,
    taut: bool,
}

/// The lumped model: parameters, geometry, state and the diagnostics of the last step.
#[derive(Debug, Clone)]
pub struct LumpedModel {
    params: LumpedParams,
    geometry: LobeGeometry,
    /// The state, public so that tests and checkpoints can read it.
    pub state: LumpedState,
    last: StepDiagnostics,
    shape: LobeShape,
    /// Scratch: the next step's shape, swapped with `shape` when the step succeeds (no
    /// allocation per step).
    trial: LobeShape,
}

impl LumpedModel {
    /// The robot at rest at t = 0.
    pub fn new(params: LumpedParams) -> Result<Self, StepError> {
        let geometry = LobeGeometry::new(params.radius, &params.attachment_angles, params.fairlead);
        let shape = geometry.shape(0.0).map_err(|e| StepError {
            message: e.to_string(),
        })?;
        Ok(LumpedModel {
            params,
            geometry,
            state: LumpedState::default(),
            last: StepDiagnostics {
                taut: true,
                ..Default::default()
            },
            trial: shape.clone(),
            shape,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &LumpedParams {
        &self.params
    }

    /// Expelled volume V_e = Cs c (A_0 − A_s(travel c)) at shell contraction `c`, with the
    /// lobe shape.
    pub fn expelled_volume(&self, c: f64) -> Result<(f64, LobeShape), StepError> {
        let mut shape = LobeShape::default();
        let v = self.expelled_volume_into(c, &mut shape)?;
        Ok((v, shape))
    }

    /// [`Self::expelled_volume`] with the lobe shape into `shape`'s storage.
    fn expelled_volume_into(&self, c: f64, shape: &mut LobeShape) -> Result<f64, StepError> {
        let p = &self.params;
        self.geometry
            .shape_into(p.travel * c, shape)
            .map_err(|e| StepError {
                message: format!("lobe geometry at contraction {c:.6e} m: {e}"),
            })?;
        Ok(p.volume_coefficient * c * (self.geometry.reference_area() - shape.area))
    }

    fn rod_angle(&self, t: f64) -> f64 {
        self.params.angular_velocity * t
    }

    /// Shell contraction the recovery law allows at the end of a step from `state` to t1.
    fn shell_contraction(&self, t1: f64, dt: f64) -> f64 {
        let law = &self.params.recovery;
        match law.clock {
            RecoveryClock::State => law.advance(self.state.contraction, dt),
            RecoveryClock::Release => {
                // Releases happen at α = π + 2π k, i.e. t = (k + ½) P.
                let period = TAU / self.params.angular_velocity;
                let k = (t1 / period - 0.5).floor();
                if k < 0.0 {
                    0.0
                } else {
                    law.since_release(t1 - (k + 0.5) * period)
                }
            }
        }
    }
}

impl Model for LumpedModel {
    fn time(&self) -> f64 {
        self.state.time
    }

    fn max_step(&self) -> f64 {
        self.params.time_step
    }

    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        let p = &self.params;
        let s = self.state;
        let t1 = s.time + dt;
        let c_rod = rod::contraction(p.rod_length, self.rod_angle(t1));
        let c_shell = self.shell_contraction(t1, dt);
        let c = c_rod.max(c_shell);
        let mut shape = std::mem::take(&mut self.trial);
        let v1 = self.expelled_volume_into(c, &mut shape);
        let v1 = match v1 {
            Ok(v1) => v1,
            Err(e) => {
                self.trial = shape;
                return Err(e);
            }
        };
        let p = &self.params;
        // The flow over the time the step actually advances, t1 − t0 in floating point (it
        // differs from dt by the round-off of t, up to 1e-11 of a 1 ms step at t = 40 s): the
        // ledger's Σ Q (t1 − t0) then closes to round-off of the volumes at any t.
        let q = (v1 - s.expelled_volume) / (t1 - s.time);
        let u = s.velocity;
        let thrust = if q > 0.0 {
            p.density * q * (p.flow_coefficient * q / p.nozzle_area - u)
        } else {
            0.0
        };
        let drag = 0.5 * p.density * p.drag_coefficient * p.reference_area * u * u.abs();
        let total_mass =
            p.body_mass + p.density * (p.chamber_volume - s.expelled_volume) + p.added_mass;
        let acceleration = (thrust - drag) / total_mass;
        self.state = LumpedState {
            time: t1,
            contraction: c,
            expelled_volume: v1,
            position: s.position + dt * u,
            velocity: u + dt * acceleration,
        };
        self.last = StepDiagnostics {
            rod_contraction: c_rod,
            flow_rate: q,
            thrust,
            drag,
            acceleration,
            taut: c_rod >= c_shell,
        };
        self.trial = std::mem::replace(&mut self.shape, shape);
        Ok(())
    }

    fn channels(&self) -> Vec<Channel> {
        let n = self.geometry.n_cables();
        let ch = Channel::new;
        vec![
            ch("body/position", "m", 1, "body position along +x"),
            ch("body/velocity", "m/s", 1, "body velocity along +x"),
            ch(
                "body/acceleration",
                "m/s^2",
                1,
                "body acceleration over the step ending at this time (explicit Euler)",
            ),
            ch(
                "body/thrust",
                "N",
                1,
                "jet thrust, eq. 6 (zero during refill)",
            ),
            ch("body/drag", "N", 1, "hydrodynamic drag ½ ρ Cd A_ref U|U|"),
            ch(
                "chamber/volume",
                "m^3",
                1,
                "water in the chamber V_c0 − V_e",
            ),
            ch(
                "chamber/expelled_volume",
                "m^3",
                1,
                "expelled volume V_e = Cs c (A_0 − A_s)",
            ),
            ch(
                "nozzle/velocity",
                "m/s",
                1,
                "mean nozzle velocity Q/A_N (positive out; the lumped model does not say \
                 where refill water enters)",
            ),
            ch(
                "nozzle/flow_rate",
                "m^3/s",
                1,
                "Q = dV_e/dt over the step (positive out, negative during refill)",
            ),
            ch(
                "cables/contraction",
                "m",
                1,
                "shell (attachment) contraction c = max(c_rod, c_shell)",
            ),
            ch(
                "cables/rod_contraction",
                "m",
                1,
                "rod contraction c_rod = 2 l sin(α/2)",
            ),
            Channel::flags(
                "cables/taut",
                n,
                "cable taut (rod holds the shell) rather than slack (shell lags)",
            ),
            ch("rod/angle", "rad", 1, "rod angle α = w t"),
            ch("rod/angular_velocity", "rad/s", 1, "rod angular velocity w"),
        ]
    }

    fn record_into(&self, out: &mut Vec<f64>) {
        let (s, d, p) = (&self.state, &self.last, &self.params);
        out.extend_from_slice(&[
            s.position,
            s.velocity,
            d.acceleration,
            d.thrust,
            d.drag,
            p.chamber_volume - s.expelled_volume,
            s.expelled_volume,
            d.flow_rate / p.nozzle_area,
            d.flow_rate,
            s.contraction,
            d.rod_contraction,
        ]);
        let taut = if d.taut { 1.0 } else { 0.0 };
        out.extend(std::iter::repeat_n(taut, self.geometry.n_cables()));
        out.extend_from_slice(&[self.rod_angle(s.time), p.angular_velocity]);
    }

    fn step_record(&self) -> StepRecord {
        StepRecord {
            time: self.state.time,
            position: self.state.position,
            velocity: self.state.velocity,
            thrust: self.last.thrust,
            expelled_volume: self.state.expelled_volume,
            nozzle_flow_rate: self.last.flow_rate,
            inflow_rate: 0.0,
        }
    }

    fn outline_into(&self, out: &mut Vec<[f64; 2]>) {
        self.geometry
            .outline_into(&self.shape, self.params.outline_points_per_lobe, out);
    }

    fn checkpoint(&self) -> Option<&dyn Checkpoint> {
        Some(self)
    }

    fn checkpoint_mut(&mut self) -> Option<&mut dyn Checkpoint> {
        Some(self)
    }
}

/// The state and the last step's diagnostics, exactly; the lobe shape is solved again from the
/// contraction (the same solve from the same input: the same shape).
impl Checkpoint for LumpedModel {
    fn save(&self, w: &mut StateWriter) {
        w.section("lumped");
        let s = &self.state;
        for x in [
            s.time,
            s.contraction,
            s.expelled_volume,
            s.position,
            s.velocity,
        ] {
            w.f64(x);
        }
        let d = &self.last;
        for x in [
            d.rod_contraction,
            d.flow_rate,
            d.thrust,
            d.drag,
            d.acceleration,
        ] {
            w.f64(x);
        }
        w.bool(d.taut);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), CheckpointError> {
        r.section("lumped")?;
        self.state = LumpedState {
            time: r.f64()?,
            contraction: r.f64()?,
            expelled_volume: r.f64()?,
            position: r.f64()?,
            velocity: r.f64()?,
        };
        self.last = StepDiagnostics {
            rod_contraction: r.f64()?,
            flow_rate: r.f64()?,
            thrust: r.f64()?,
            drag: r.f64()?,
            acceleration: r.f64()?,
            taut: r.bool()?,
        };
        let (_, shape) = self
            .expelled_volume(self.state.contraction)
            .map_err(|e| CheckpointError::Layout(format!("lobe shape: {}", e.message)))?;
        self.shape = shape;
        Ok(())
    }
}

/// Reference (undeformed) outline with the same point count as [`Model::outline_into`].
pub fn reference_outline(model: &LumpedModel) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let shape = model
        .geometry
        .shape(0.0)
        .expect("the undeformed circle always has lobes");
    model
        .geometry
        .outline_into(&shape, model.params.outline_points_per_lobe, &mut out);
    out
}
