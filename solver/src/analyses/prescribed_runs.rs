//! The prescribed-volume analysis: the chamber follows a volume programme (the lumped model's
//! V_e(t) for this case, or a sinusoid) and the nozzle, valve, vortex and body respond
//! (`analyses::prescribed_volume`), a driver model streamed into the result file step by
//! step.

use super::prescribed_volume::{
    run_prescribed_volume, PrescribedVolumeError, PrescribedVolumeModel, PrescribedVolumeParams,
    PrescribedVolumeResult, PrescribedVolumeRun, SinusoidalVolume, StepControl, VolumeProgramme,
};
use super::{drive, failed_at_setup, RunControl, RunError, Sampling};
use crate::case::{LoadedCase, VolumeProgrammeKind};
use crate::lumped::LumpedModel;
use crate::output::metrics::swim_metrics;
use crate::output::{Channel, StepRecord};
use crate::output::{Recorder, Summary, SwimSummary};
use crate::time::{Model, StepError};
use serde_json::json;

/// Width of the moving average applied to the lumped programme, s.
///
/// The lumped V_e(t) has jumps in its rate where the rod catches the recovering shell
/// (c = max(c_rod, c_shell) switches branch); an incompressible nozzle column would answer a
/// rate jump with an infinite pressure, and Newton fails there. Averaging over 10 ms (0.6 % of
/// a pulse) makes the rate continuous and changes the stroke volume by far less than 0.1 %.
pub const LUMPED_PROGRAMME_SMOOTHING: f64 = 0.010;

/// A volume table on a uniform grid, interpolated by cubic Hermite segments with centred
/// slopes: the rate is continuous (a piecewise-linear table's rate jumps at every node, which an
/// adaptive step would resolve into pressure spikes of the incompressible nozzle column).
pub struct HermiteVolume {
    step: f64,
    volumes: Vec<f64>,
    slopes: Vec<f64>,
}

impl HermiteVolume {
    /// Values `volumes[i]` at t = i `step`.
    pub fn new(step: f64, volumes: Vec<f64>) -> Self {
        assert!(volumes.len() >= 2, "a volume table needs two rows");
        let n = volumes.len();
        let slopes = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (volumes[b] - volumes[a]) / ((b - a) as f64 * step)
            })
            .collect();
        HermiteVolume {
            step,
            volumes,
            slopes,
        }
    }

    fn segment(&self, time: f64) -> (usize, f64) {
        let x = (time / self.step).max(0.0);
        let i = (x.floor() as usize).min(self.volumes.len() - 2);
        (i, (x - i as f64).min(1.0))
    }
}

impl VolumeProgramme for HermiteVolume {
    fn volume(&self, time: f64) -> f64 {
        let (i, s) = self.segment(time);
        let (h00, h10, h01, h11) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
            -2.0 * s * s * s + 3.0 * s * s,
            s * s * s - s * s,
        );
        h00 * self.volumes[i]
            + h10 * self.step * self.slopes[i]
            + h01 * self.volumes[i + 1]
            + h11 * self.step * self.slopes[i + 1]
    }

    fn volume_rate(&self, time: f64) -> f64 {
        let (i, s) = self.segment(time);
        let (d00, d10, d01, d11) = (
            6.0 * s * s - 6.0 * s,
            3.0 * s * s - 4.0 * s + 1.0,
            -6.0 * s * s + 6.0 * s,
            3.0 * s * s - 2.0 * s,
        );
        (d00 * self.volumes[i] + d01 * self.volumes[i + 1]) / self.step
            + d10 * self.slopes[i]
            + d11 * self.slopes[i + 1]
    }
}

/// The lumped model's expelled volume V_e(t) at every step of `[time]`, as chamber volumes,
/// smoothed by a centred moving average of width [`LUMPED_PROGRAMME_SMOOTHING`].
fn lumped_programme(loaded: &LoadedCase) -> Result<HermiteVolume, RunError> {
    let case = &loaded.case;
    let mut model =
        LumpedModel::new(case.lumped_params()).map_err(|e| RunError::Setup(e.message))?;
    let v0 = case.body.chamber_volume;
    let mut volumes = vec![v0];
    let dt = case.time.step;
    while model.time() < case.time.end * (1.0 - 1e-12) {
        let step = dt.min(case.time.end - model.time());
        model.step(step).map_err(|e| RunError::Setup(e.message))?;
        volumes.push(v0 - model.state.expelled_volume);
    }
    let half = ((0.5 * LUMPED_PROGRAMME_SMOOTHING / dt).round() as usize).max(1);
    let n = volumes.len();
    // Prefix sums give each window's mean in O(1); the window shrinks symmetrically at the ends
    // so that V(0) stays the chamber at rest.
    let mut prefix = vec![0.0; n + 1];
    for i in 0..n {
        prefix[i + 1] = prefix[i] + volumes[i];
    }
    let smoothed: Vec<f64> = (0..n)
        .map(|i| {
            let k = half.min(i).min(n - 1 - i);
            (prefix[i + k + 1] - prefix[i - k]) / (2 * k + 1) as f64
        })
        .collect();
    Ok(HermiteVolume::new(dt, smoothed))
}

/// The volume programme a case asks for.
enum CaseProgramme {
    Lumped(HermiteVolume),
    Sinusoid(SinusoidalVolume),
}

impl VolumeProgramme for CaseProgramme {
    fn volume(&self, time: f64) -> f64 {
        match self {
            CaseProgramme::Lumped(p) => p.volume(time),
            CaseProgramme::Sinusoid(p) => p.volume(time),
        }
    }
    fn volume_rate(&self, time: f64) -> f64 {
        match self {
            CaseProgramme::Lumped(p) => p.volume_rate(time),
            CaseProgramme::Sinusoid(p) => p.volume_rate(time),
        }
    }
}

/// The model, run parameters and programme of the prescribed-volume analysis of `loaded`.
fn setup(
    loaded: &LoadedCase,
) -> Result<(PrescribedVolumeModel, PrescribedVolumeParams, CaseProgramme), RunError> {
    let case = &loaded.case;
    let model = PrescribedVolumeModel {
        water: case.water_params(),
        nozzle: case.nozzle_params(),
        valve: case.valve_params(),
        vortex: case.vortex_params(),
        body: case.body_params(),
    };
    // Local-error control with `time.step` as the largest step: where the flow reverses and
    // the valve snaps open, a fixed step can leave Newton without a solution; the controller
    // retries such a step at a quarter.
    let params = PrescribedVolumeParams {
        end_time: case.time.end,
        time_step: case.time.step,
        step_control: Some(StepControl {
            tolerance: 1e-4,
            min_step: 1e-7,
            max_step: case.time.step,
        }),
        ..PrescribedVolumeParams::default()
    };
    let p = &case.prescribed_volume;
    let programme = match p.programme.unwrap_or(VolumeProgrammeKind::Lumped) {
        VolumeProgrammeKind::Lumped => CaseProgramme::Lumped(lumped_programme(loaded)?),
        VolumeProgrammeKind::Sinusoid => CaseProgramme::Sinusoid(SinusoidalVolume {
            full_volume: case.body.chamber_volume,
            max_expelled_volume: p.amplitude.unwrap_or(case.body.max_expelled_volume),
            period: p
                .period
                .unwrap_or_else(|| case.actuation.revolution_period()),
        }),
    };
    Ok((model, params, programme))
}

/// Solves the prescribed-volume analysis of `loaded` (no output): for studies and tests.
pub fn solve(
    loaded: &LoadedCase,
) -> Result<Result<PrescribedVolumeResult, PrescribedVolumeError>, RunError> {
    let (model, params, programme) = setup(loaded)?;
    Ok(run_prescribed_volume(&model, &programme, &params))
}

/// The run as a driver model: its own time levels (`max_step` is the step to
/// [`PrescribedVolumeRun::next_time`], one accepted step per driver step), its latest level as
/// the sample.
impl<P: VolumeProgramme> Model for PrescribedVolumeRun<'_, P> {
    fn time(&self) -> f64 {
        PrescribedVolumeRun::time(self)
    }
    fn max_step(&self) -> f64 {
        self.next_time() - PrescribedVolumeRun::time(self)
    }
    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        super::assert_own_level("the prescribed-volume run", dt, Model::max_step(self));
        PrescribedVolumeRun::step(self).map_err(|e| StepError {
            message: format!("prescribed-volume solver: {e}"),
        })
    }
    fn channels(&self) -> Vec<Channel> {
        let ch = |path, units, description| Channel::new(path, units, 1, description);
        vec![
            ch("body/position", "m", "body position along +x"),
            ch("body/velocity", "m/s", "body velocity along +x"),
            ch("body/acceleration", "m/s^2", "body acceleration"),
            ch(
                "body/thrust",
                "N",
                "total thrust: jet + over-pressure + column reaction + backflow − ram drag",
            ),
            ch(
                "body/jet_thrust",
                "N",
                "jet momentum flux ρ A_n u_j² (outflow)",
            ),
            ch(
                "body/overpressure_thrust",
                "N",
                "nozzle-exit over-pressure thrust A_n p_o",
            ),
            ch(
                "body/column_reaction",
                "N",
                "reaction of the accelerating nozzle column",
            ),
            ch(
                "body/backflow_thrust",
                "N",
                "momentum recovered from backflow",
            ),
            ch("body/ram_drag", "N", "ram drag of ingested water ρ Q_in U"),
            ch("body/drag", "N", "hydrodynamic drag ½ ρ Cd A_ref U|U|"),
            ch("chamber/volume", "m^3", "chamber volume (prescribed)"),
            ch("chamber/expelled_volume", "m^3", "V_c0 − V_c"),
            ch("chamber/pressure", "Pa", "chamber gauge pressure"),
            ch(
                "nozzle/velocity",
                "m/s",
                "mean nozzle velocity (positive out)",
            ),
            ch(
                "nozzle/flow_rate",
                "m^3/s",
                "nozzle volume flow (positive out)",
            ),
            ch(
                "nozzle/overpressure",
                "Pa",
                "exit over-pressure of the forming vortex ring",
            ),
            ch(
                "nozzle/formation_time",
                "1",
                "formation time t* of the current pulse",
            ),
            ch("valve/opening", "1", "valve opening (0 shut, 1 fully open)"),
            ch(
                "valve/flow_rate",
                "m^3/s",
                "valve volume flow (positive in)",
            ),
            ch("energy/jet_flux", "W", "kinetic-energy flux of the jet"),
            ch(
                "energy/dissipation_rate",
                "W",
                "rate of dissipation in nozzle and valve",
            ),
        ]
    }
    fn record_into(&self, out: &mut Vec<f64>) {
        let s = self.series();
        let i = s.time.len() - 1;
        out.extend_from_slice(&[
            s.position[i],
            s.velocity[i],
            s.acceleration[i],
            s.thrust[i],
            s.jet_thrust[i],
            s.overpressure_thrust[i],
            s.column_reaction[i],
            s.backflow_thrust[i],
            s.ram_drag[i],
            s.drag[i],
            s.chamber_volume[i],
            s.expelled_volume[i],
            s.chamber_pressure[i],
            s.nozzle_velocity[i],
            s.nozzle_flow[i],
            s.overpressure[i],
            s.formation_time[i],
            s.valve_opening[i],
            s.valve_flow[i],
            s.jet_energy_flux[i],
            s.dissipation_rate[i],
        ]);
    }
    fn step_record(&self) -> StepRecord {
        let s = self.series();
        let i = s.time.len() - 1;
        StepRecord {
            time: s.time[i],
            position: s.position[i],
            velocity: s.velocity[i],
            thrust: s.thrust[i],
            expelled_volume: s.expelled_volume[i],
            nozzle_flow_rate: s.nozzle_flow[i],
            inflow_rate: s.valve_flow[i],
        }
    }
}

/// `prescribed-volume`: the run streamed into `recorder` step by step, the pulse integrals and
/// balances over every level at the end.
pub(super) fn run(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let (model, params, programme) = setup(loaded)?;
    let run = match PrescribedVolumeRun::try_new(&model, &programme, &params) {
        Ok(run) => run,
        Err(e) => {
            let message = format!("prescribed-volume solver: {e}");
            return failed_at_setup(loaded, recorder, None, message, |_| {});
        }
    };
    let sampling = Sampling::OwnLevels {
        end: case.time.end,
        interval: Some(case.output.interval),
        snapshot_every: 0,
    };
    drive(
        loaded,
        run,
        None,
        recorder,
        control,
        sampling,
        |m: &PrescribedVolumeRun<'_, CaseProgramme>| m.finished(),
        |m, history, summary| {
            let (info, pulses) = m.statistics();
            summary.steps = info.steps;
            if history.len() >= 2 {
                let mut swim = SwimSummary::from_metrics(&swim_metrics(
                    history,
                    super::swim_cycle_period(case),
                    case.nozzle.area_times_diameter(),
                ));
                // The fluid solver's own discrete balances are the ones to report.
                swim.mass_balance_error = info.mass_balance_error;
                swim.energy_balance_error = Some(info.energy_balance_error);
                summary.swim = Some(swim);
            }
            let (valve, nozzle): (f64, f64) = pulses.iter().fold((0.0, 0.0), |(v, n), p| {
                (v + p.refill_valve, n + p.refill_nozzle)
            });
            let extra = &mut summary.extra;
            extra.insert("pulses".into(), json!(pulses.len()));
            extra.insert("refill_valve_m3".into(), json!(valve));
            extra.insert("refill_nozzle_m3".into(), json!(nozzle));
            extra.insert(
                "refill_valve_fraction".into(),
                json!(if valve + nozzle > 0.0 {
                    valve / (valve + nozzle)
                } else {
                    f64::NAN
                }),
            );
            let (jet, over): (f64, f64) = pulses.iter().fold((0.0, 0.0), |(j, o), p| {
                (j + p.jet_impulse, o + p.overpressure_impulse)
            });
            extra.insert("jet_impulse_n_s".into(), json!(jet));
            extra.insert("overpressure_impulse_n_s".into(), json!(over));
            extra.insert("newton_iterations".into(), json!(info.newton_iterations));
        },
    )
}
