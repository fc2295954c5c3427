//! The ring model's static and wall-only dynamic analyses, from a case to a result file.
//!
//! Static: one solve at `static.contraction` (or `static.cable_tensions`), optionally a sweep of
//! `static.sweep_points` contractions from 0 continued one from the other, stored under
//! `/static`; the final shape is the one wall snapshot. Dynamic wall: the cable programme of
//! `[dynamic_wall]`, stored as time series at `output.interval` and snapshots at
//! `output.snapshot_interval`.

use super::dynamic_wall::{run_dynamic_wall as solve_dynamic, DynamicLoads, DynamicParams};
use super::statics::{contraction_sweep, solve_static, StaticLoads, StaticParams};
use super::{base_summary, OutputThinning, RunError};
use crate::cables::rod;
use crate::case::{LoadedCase, WallProgramme};
use crate::output::{Recorder, StaticSummary, Status, Summary};
use crate::time::Channel;
use serde_json::json;
use std::time::Instant;

/// The wall outline stored in `/wall`: the ring's nodes on the mid-surface.
fn mid_surface(ring: &crate::structure::RingModel, q: &[f64]) -> Vec<[f64; 2]> {
    (0..ring.n_nodes())
        .map(|i| ring.node_position(q, i))
        .collect()
}

/// `ring.static`: one solve (and an optional sweep).
pub(super) fn run_static(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let s = &case.static_analysis;
    let (ring, cables) = case
        .ring_model()
        .map_err(|e| RunError::Setup(e.to_string()))?;
    let reference = mid_surface(&ring, &ring.reference_state());
    recorder.begin(&[], Some(&reference))?;
    let loads = StaticLoads {
        cables: cables.clone(),
        contraction: s.contraction.unwrap_or(0.0),
        cable_tensions: s.cable_tensions.clone(),
        chamber_pressure: s.chamber_pressure.unwrap_or(0.0),
        ..Default::default()
    };
    let params = StaticParams::default();
    let start = Instant::now();
    let result = solve_static(&ring, &loads, params);
    let mut wall_time = start.elapsed().as_secs_f64();
    let width = case.wall.effective_width;

    let (status, message, statics, iterations) = match &result {
        Ok(sol) => {
            recorder.append_snapshot(0.0, &mid_surface(&ring, &sol.state))?;
            let summary = StaticSummary {
                enclosed_area_m2: sol.enclosed_area,
                reference_area_m2: sol.reference_area,
                expelled_volume_m3: width * (sol.reference_area - sol.enclosed_area),
                attachment_inward_displacement_m: sol.attachment_inward_displacement.clone(),
                midway_outward_displacement_m: sol.midway_outward_displacement.clone(),
                cable_tension_n: sol.cables.iter().map(|c| c.tension).collect(),
                newton_iterations: sol.info.newton_iterations,
            };
            (
                Status::Completed,
                String::new(),
                Some(summary),
                sol.info.newton_iterations,
            )
        }
        Err(e) => (Status::Failed, format!("static solver: {e}"), None, 0),
    };

    // The sweep, when asked for and the single solve succeeded.
    let mut sweep_message = String::new();
    let points = s.sweep_points.unwrap_or(0);
    if status == Status::Completed && points > 0 && s.cable_tensions.is_none() {
        let c_end = s.contraction.unwrap_or(0.0);
        let contractions: Vec<f64> = (0..=points)
            .map(|k| c_end * k as f64 / points as f64)
            .collect();
        let start = Instant::now();
        match contraction_sweep(&ring, &cables, &contractions, params) {
            Ok(sols) => {
                let n = cables.len();
                let area: Vec<f64> = sols.iter().map(|s| s.enclosed_area).collect();
                let volume: Vec<f64> = sols
                    .iter()
                    .map(|s| width * (s.reference_area - s.enclosed_area))
                    .collect();
                let tension: Vec<f64> = sols
                    .iter()
                    .flat_map(|s| s.cables.iter().map(|c| c.tension))
                    .collect();
                let inward: Vec<f64> = sols
                    .iter()
                    .flat_map(|s| s.attachment_inward_displacement.clone())
                    .collect();
                let k = sols.len();
                recorder.write_dataset(
                    "static/contraction",
                    "m",
                    "cable contraction of each sweep point",
                    &contractions,
                    &[k],
                )?;
                recorder.write_dataset(
                    "static/enclosed_area",
                    "m^2",
                    "inner-surface area of the cross-section",
                    &area,
                    &[k],
                )?;
                recorder.write_dataset(
                    "static/expelled_volume",
                    "m^3",
                    "w_eff (A_0 - A)",
                    &volume,
                    &[k],
                )?;
                recorder.write_dataset(
                    "static/cable_tension",
                    "N",
                    "tension of each cable",
                    &tension,
                    &[k, n],
                )?;
                recorder.write_dataset(
                    "static/attachment_inward_displacement",
                    "m",
                    "inward radial displacement of each attachment",
                    &inward,
                    &[k, n],
                )?;
            }
            Err(e) => sweep_message = format!("sweep failed: {e}"),
        }
        wall_time += start.elapsed().as_secs_f64();
    }
    let mut summary = base_summary(loaded, status, message.clone(), 0.0, wall_time, iterations);
    summary.statics = statics;
    if !sweep_message.is_empty() {
        summary.message = sweep_message.clone();
    }
    summary.extra.insert("sweep_points".into(), json!(points));
    let final_message = if sweep_message.is_empty() {
        message
    } else {
        sweep_message
    };
    recorder.finish(status, &final_message, &summary)?;
    Ok(summary)
}

/// `ring.dynamic-wall`: the wall alone under the cable programme.
pub(super) fn run_dynamic_wall(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let d = &case.dynamic_wall;
    let (ring, cables) = case
        .ring_model()
        .map_err(|e| RunError::Setup(e.to_string()))?;
    let n = cables.len();
    let width = case.wall.effective_width;
    let rod_length = case.actuation.rod_length;
    let w = case.actuation.angular_velocity;
    let (c_max, t_pull, t_hold, t_release) = (
        d.contraction.unwrap_or(2.0 * rod_length),
        d.pull_time.unwrap_or(0.5),
        d.hold_time.unwrap_or(0.0),
        d.release_time.unwrap_or(0.01),
    );
    let programme = d.programme.unwrap_or(WallProgramme::PullRelease);
    let period = d.period;
    let contraction = move |t: f64| match programme {
        WallProgramme::Rod => rod::contraction(rod_length, w * t),
        WallProgramme::PullRelease => {
            let t = period.map_or(t, |p| t.rem_euclid(p));
            if t <= t_pull {
                c_max * t / t_pull
            } else if t <= t_pull + t_hold {
                c_max
            } else {
                c_max * (1.0 - (t - t_pull - t_hold) / t_release).max(0.0)
            }
        }
    };
    let pressure = d.chamber_pressure.unwrap_or(0.0);
    let chamber_pressure = move |_t: f64| pressure;
    let loads = DynamicLoads {
        cables,
        contraction: &contraction,
        chamber_pressure: &chamber_pressure,
    };
    let step = case.time.step;
    let snapshot_every = (case.output.snapshot_interval / step).round().max(1.0) as usize;
    let params = DynamicParams {
        time_step: step,
        end_time: case.time.end,
        snapshot_every,
        ..DynamicParams::default()
    };
    let reference = mid_surface(&ring, &ring.reference_state());
    let ch = |path, units, width, flag, description| Channel {
        flag,
        ..Channel::new(path, units, width, description)
    };
    let channels = vec![
        ch(
            "chamber/volume_change",
            "m^3",
            1,
            false,
            "w_eff (A - A_0): chamber volume change of the slice",
        ),
        ch(
            "chamber/expelled_volume",
            "m^3",
            1,
            false,
            "w_eff (A_0 - A)",
        ),
        ch(
            "chamber/pressure",
            "Pa",
            1,
            false,
            "prescribed uniform chamber pressure",
        ),
        ch(
            "cables/contraction",
            "m",
            1,
            false,
            "prescribed cable contraction c(t)",
        ),
        ch("cables/tension", "N", n, false, "cable tensions"),
        ch("cables/gap", "m", n, false, "cable slack L - |x - O|"),
        ch(
            "cables/taut",
            "1",
            n,
            true,
            "cable in the taut (active) set",
        ),
        ch(
            "energy/kinetic",
            "J",
            1,
            false,
            "kinetic energy of the wall slice",
        ),
        ch(
            "energy/elastic",
            "J",
            1,
            false,
            "elastic energy of the wall slice",
        ),
        ch(
            "energy/dissipated",
            "J",
            1,
            false,
            "energy dissipated by Kelvin-Voigt damping so far",
        ),
        ch(
            "energy/cable_work",
            "J",
            1,
            false,
            "work done by the cables on the wall so far",
        ),
        ch(
            "energy/pressure_work",
            "J",
            1,
            false,
            "work done by the chamber pressure so far",
        ),
    ];
    recorder.begin(&channels, Some(&reference))?;
    let start = Instant::now();
    let result = solve_dynamic(&ring, &loads, params);
    let wall_time = start.elapsed().as_secs_f64();
    let a0 = crate::structure::area::inner_area(&ring, &ring.reference_state());
    let (status, message) = match &result {
        Ok(_) => (Status::Completed, String::new()),
        Err(e) => (Status::Failed, format!("dynamic-wall solver: {e}")),
    };
    let mut summary = base_summary(loaded, status, message.clone(), 0.0, wall_time, 0);
    if let Ok(res) = &result {
        let mut thinning = OutputThinning::new(case.output.interval);
        let mut row = Vec::new();
        let mut slack_samples = 0;
        let mut max_expelled: f64 = 0.0;
        for (i, s) in res.samples.iter().enumerate() {
            max_expelled = max_expelled.max(width * (a0 - s.enclosed_area));
            // At rest a cable is taut with zero tension and zero gap; slack means a gap.
            if s.gaps.iter().any(|&g| g > 1e-9) {
                slack_samples += 1;
            }
            if !thinning.keep(s.time, i + 1 == res.samples.len()) {
                continue;
            }
            row.clear();
            row.extend_from_slice(&[
                width * (s.enclosed_area - a0),
                width * (a0 - s.enclosed_area),
                s.chamber_pressure,
                s.contraction,
            ]);
            row.extend_from_slice(&s.tensions);
            row.extend_from_slice(&s.gaps);
            row.extend(s.taut.iter().map(|&t| if t { 1.0 } else { 0.0 }));
            row.extend_from_slice(&[
                s.kinetic_energy,
                s.elastic_energy,
                s.dissipated_energy,
                s.cable_work,
                s.pressure_work,
            ]);
            recorder.append(s.time, &row)?;
        }
        for snap in &res.snapshots {
            recorder.append_snapshot(snap.time, &snap.nodes)?;
        }
        let last = res.samples.last();
        summary.simulated_time_s = last.map_or(0.0, |s| s.time);
        summary.steps = res.info.steps;
        summary
            .extra
            .insert("max_expelled_volume_m3".into(), json!(max_expelled));
        summary.extra.insert(
            "slack_time_fraction".into(),
            json!(slack_samples as f64 / res.samples.len().max(1) as f64),
        );
        summary.extra.insert(
            "energy_balance_error".into(),
            json!(res.info.max_relative_energy_balance_error),
        );
        summary.extra.insert(
            "newton_iterations".into(),
            json!(res.info.newton_iterations),
        );
        summary
            .extra
            .insert("halved_steps".into(), json!(res.info.halved_steps));
    }
    recorder.finish(status, &message, &summary)?;
    Ok(summary)
}

/// `ring.free-inflation`: contract to the full stroke, let the cables go, time the recovery
/// (`analyses::free_inflation`). The result file holds the summary.
pub(super) fn run_free_inflation(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    recorder.begin(&[], None)?;
    let start = Instant::now();
    let result = super::free_inflation::free_inflation(case.coupled_params(), case.time.end);
    let wall_time = start.elapsed().as_secs_f64();
    let (status, message) = match &result {
        Ok(_) => (Status::Completed, String::new()),
        Err(e) => (Status::Failed, format!("coupled solver: {e}")),
    };
    let mut summary = base_summary(loaded, status, message.clone(), 0.0, wall_time, 0);
    if let Ok(info) = &result {
        summary.steps = info.steps;
        summary.simulated_time_s = info.release_time_s + info.inflation_time_99_s;
        summary
            .extra
            .insert("inflation_time_s".into(), json!(info.inflation_time_s));
        summary.extra.insert(
            "inflation_time_99_s".into(),
            json!(info.inflation_time_99_s),
        );
        summary.extra.insert(
            "max_expelled_volume_m3".into(),
            json!(info.max_expelled_volume_m3),
        );
        summary
            .extra
            .insert("release_time_s".into(), json!(info.release_time_s));
    }
    recorder.finish(status, &message, &summary)?;
    Ok(summary)
}
