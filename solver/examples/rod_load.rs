//! The rod's speed and the wall's load torque on it, for ring swim cases: what the gearmotor of
//! Table I has to deliver, and, with `drive = "motor"`, the speed its line settles at under the
//! model's load (docs/physics.md §1.1, "Which rod speed").
//!
//! ```text
//! cargo run --release -p softjet-solver --example rod_load -- [CASE ...] [--end S]
//! ```
//! CASE: ring swim case files (default: every file in `cases/serchi2013/motor/`, the Nozzle-1
//! robot on the motor line at 6.5 V and 8 V). `--end S` overrides `time.end`.
//!
//! Per case: status and simulated time; the mean rod speed over the last half of the run
//! (rod-angle difference over time) next to the 2π f of the case's pulsation label; the mean
//! load torque over the same window (work on the cables over rod angle, channels
//! `energy/motor_work` and `rod/angle`) and the peak of the sampled load torque Σ T_i dc/dα
//! (channel `rod/torque`, every `output.interval`); the mean body
//! speed; and the contact the wall makes (`CoupledInfo::contact_touches` and the first time the
//! inner surface crosses itself, from a second, bare run of the coupled model at the case's
//! fixed step).

use softjet_solver::case::Drive;
use softjet_solver::coupled::CoupledModel;
use softjet_solver::prelude::*;
use softjet_solver::time::Model;
use std::f64::consts::TAU;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut paths = Vec::new();
    let mut end: Option<f64> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--end" {
            end = Some(args.next().ok_or("--end needs a value")?.parse()?);
        } else {
            paths.push(PathBuf::from(a));
        }
    }
    if paths.is_empty() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../cases/serchi2013/motor");
        let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        found.sort();
        paths = found;
    }

    println!(
        "| case | drive | status (t s) | 2π f (rad/s) | mean rod speed (rad/s, rpm) | mean / peak load torque (mN m) | motor stall torque (mN m) | mean speed (mm/s) | contact touches | wall time (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for path in &paths {
        let mut loaded = load_case(path)?;
        if let Some(end) = end {
            loaded.case.time.end = end;
        }
        let a = &loaded.case.actuation;
        let motor = a.drive == Some(Drive::Motor);
        let drive = match (motor, a.motor_voltage) {
            (true, Some(v)) => format!("motor {v} V"),
            (true, None) => "motor".to_string(),
            (false, _) => format!("prescribed {:.2} rad/s", a.angular_velocity()),
        };
        let stall = match a.motor_stall_torque {
            Some(t) if motor => format!("{:.0}", 1e3 * t),
            _ => "-".to_string(),
        };
        let two_pi_f = a.pulsation_label_hz.map_or(f64::NAN, |f| TAU * f);
        let started = std::time::Instant::now();
        let (summary, series) = run_case_in_memory(&loaded)?;
        let wall_time = started.elapsed().as_secs_f64();

        let t = &series.time;
        let angle = series.scalar("rod/angle").ok_or("no rod/angle")?;
        let torque = series.scalar("rod/torque").ok_or("no rod/torque")?;
        let (i0, i1) = (t.len() / 2, t.len() - 1);
        let rod_speed = (angle[i1] - angle[i0]) / (t[i1] - t[i0]);
        // The mean load from the work done on the cables (integrated every step, so exact
        // where samples of a spiky torque are not): τ̄ = ΔW / Δα.
        let work = series
            .scalar("energy/motor_work")
            .ok_or("no energy/motor_work")?;
        let mean_torque = (work[i1] - work[i0]) / (angle[i1] - angle[i0]);
        let peak_torque = torque[i0..=i1]
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max);
        let speed = summary
            .swim
            .as_ref()
            .map_or(f64::NAN, |s| s.mean_speed_m_per_s);
        let contact = match contact_touches(&loaded.case, summary.simulated_time_s) {
            Ok((0, _)) => "none".to_string(),
            Ok((n, first)) => format!("{n} steps, first at {:.2} s", first.unwrap_or(f64::NAN)),
            Err(e) => format!("bare run failed: {e}"),
        };
        println!(
            "| {} | {drive} | {} ({:.2}) | {two_pi_f:.2} | {rod_speed:.2}, {:.0} | {:.1} / {:.1} | {stall} | {:.2} | {contact} | {wall_time:.1} |",
            summary.case,
            summary.status.as_str(),
            summary.simulated_time_s,
            rod_speed * 60.0 / TAU,
            1e3 * mean_torque,
            1e3 * peak_torque,
            1e3 * speed,
        );
    }
    Ok(())
}

/// Self-contact steps of the coupled model of `case` run bare (fixed steps, no output) to
/// `end`: (count, time of the first).
fn contact_touches(
    case: &Case,
    end: f64,
) -> Result<(usize, Option<f64>), Box<dyn std::error::Error>> {
    let mut model = CoupledModel::try_new(case.coupled_params())?;
    let h = case.time.step;
    for k in 1..=(end / h).round() as usize {
        let dt = k as f64 * h - model.time();
        if dt > 0.0 {
            model.step(dt)?;
        }
    }
    let info = model.info();
    Ok((info.contact_touches, info.first_inner_crossing_time))
}
