//! The run summary: the stable JSON keys of docs/case-format.md (SI units, unit-suffixed names).

use serde::Serialize;

/// How a run ended, as written to the summary and the result file's `status` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Still running (only ever seen in a file whose writer was killed).
    Running,
    /// Reached the end time.
    Completed,
    /// The solver failed; the data up to the failure are kept.
    Failed,
    /// Stopped by the user (Ctrl-C); the data up to the stop are kept.
    Interrupted,
}

impl Status {
    /// The string stored in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Completed => "completed",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
        }
    }
}

/// The summary of a run. Keys may be added, never renamed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Case name.
    pub case: String,
    /// "lumped" | "ring".
    pub model: String,
    /// "swim" | "static" | "free-inflation" | ...
    pub analysis: String,
    /// How the run ended.
    pub status: Status,
    /// Human-readable outcome ("" when completed without remarks).
    pub message: String,
    /// Simulated time reached, s.
    pub simulated_time_s: f64,
    /// Wall time of the time loop, s.
    pub wall_time_s: f64,
    /// Time steps taken.
    pub steps: usize,
    /// Swim analysis keys (also prescribed-volume: the body swims there too).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub swim: Option<SwimSummary>,
    /// Static analysis keys.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub statics: Option<StaticSummary>,
    /// Extra keys of the wall-only, prescribed-volume and other analyses (name, value), each
    /// with its unit suffix.
    #[serde(flatten)]
    pub extra: std::collections::BTreeMap<String, serde_json::Value>,
    /// Wall time by stage, s (`step`, `step/<model stage>`, and each callback by name);
    /// `softjet run --timings` prints it.
    pub timings_s: std::collections::BTreeMap<String, f64>,
}

/// Keys of a swim analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwimSummary {
    /// Cycle-averaged speed over the last half of the run, m/s.
    pub mean_speed_m_per_s: f64,
    /// Final position, m.
    pub final_position_m: f64,
    /// Completed rod revolutions.
    pub cycles: usize,
    /// Expelled volume per cycle (mean over the last half), m³.
    pub expelled_volume_per_cycle_m3: f64,
    /// Largest expelled volume, m³.
    pub max_expelled_volume_m3: f64,
    /// Expelled volume per cycle / (A_n D_n).
    pub stroke_ratio: f64,
    /// Largest thrust, N.
    pub peak_thrust_n: f64,
    /// Mean thrust over the last half, N.
    pub mean_thrust_n: f64,
    /// Relative mass (volume) balance error: the chamber's volume change against the
    /// integrated flows, as the time stepper integrates them (round-off).
    pub mass_balance_error: f64,
    /// Coupled model: the largest relative residual of the chamber-volume constraint
    /// V_c = w A(q) (the volume unknown against the wall's enclosed area), which Newton meets to
    /// its tolerance, not to round-off; relative to the largest expelled volume.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub volume_constraint_error: Option<f64>,
    /// Relative energy balance error, the largest after the first 0.1 s of the run (coupled
    /// model: the body-frame ledger; prescribed volume: the fluid balance).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_balance_error: Option<f64>,
    /// Relative energy balance error of the ground-frame ledger, largest after the first 0.1 s
    /// (coupled model only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_balance_error_ground: Option<f64>,
    /// Start and end of the averaging window, s.
    pub averaging_window_s: [f64; 2],
    /// Refill through the valve per cycle (last half), m³; absent where the model has no
    /// refill paths (lumped).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refill_valve_per_cycle_m3: Option<f64>,
    /// Refill back through the nozzle per cycle (last half), m³.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refill_nozzle_per_cycle_m3: Option<f64>,
    /// Valve share of the refill, valve / (valve + nozzle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refill_valve_fraction: Option<f64>,
    /// Wall contact (ring model): what touched, how hard, how deep.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactSummary>,
}

/// Contact keys of a ring swim (docs/physics.md §4.10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactSummary {
    /// Fraction of the simulated time with at least one contact active.
    pub contact_time_fraction: f64,
    /// Largest force of one contact pair, N (on the slice).
    pub peak_contact_force_n: f64,
    /// Largest sum of the contact forces at one time, N.
    pub peak_total_contact_force_n: f64,
    /// Contacts that closed.
    pub contact_touches: usize,
    /// Largest penetration of the wall into the core or into itself of an accepted state,
    /// measured from both sides, m.
    pub max_penetration_m: f64,
    /// Accepted steps whose inner-surface polygon crosses itself.
    pub inner_surface_crossing_steps: usize,
    /// Accepted steps whose outer-surface polygon crosses itself (folds in the notches at the
    /// attachments, not modelled as contact).
    pub outer_surface_crossing_steps: usize,
    /// Work of the contact forces on the wall over the run, relative to the motor work (0 for
    /// rigid contact; the wall pairs' compliance and per-step re-projection make it nonzero,
    /// and since neither energy balance books it, it is part of their errors).
    pub contact_work_relative: f64,
}

impl SwimSummary {
    /// From the swim metrics of a run.
    pub fn from_metrics(m: &crate::output::metrics::SwimMetrics) -> Self {
        SwimSummary {
            mean_speed_m_per_s: m.mean_speed,
            final_position_m: m.final_position,
            cycles: m.cycles,
            expelled_volume_per_cycle_m3: m.expelled_volume_per_cycle,
            max_expelled_volume_m3: m.max_expelled_volume,
            stroke_ratio: m.stroke_ratio,
            peak_thrust_n: m.peak_thrust,
            mean_thrust_n: m.mean_thrust,
            mass_balance_error: m.mass_balance_error,
            energy_balance_error: None,
            energy_balance_error_ground: None,
            averaging_window_s: [m.window.0, m.window.1],
            refill_valve_per_cycle_m3: None,
            refill_nozzle_per_cycle_m3: None,
            refill_valve_fraction: None,
            volume_constraint_error: None,
            contact: None,
        }
    }

    /// Adds the refill split (models with a valve and a nozzle that can flow back).
    pub fn with_refill_split(mut self, m: &crate::output::metrics::SwimMetrics) -> Self {
        let (v, n) = (m.refill_valve_per_cycle, m.refill_nozzle_per_cycle);
        self.refill_valve_per_cycle_m3 = Some(v);
        self.refill_nozzle_per_cycle_m3 = Some(n);
        self.refill_valve_fraction = Some(if v + n > 0.0 { v / (v + n) } else { f64::NAN });
        self
    }
}

/// Keys of a static analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticSummary {
    /// Chamber cross-section (inner-surface area) at the solution, m².
    pub enclosed_area_m2: f64,
    /// The same undeformed, m².
    pub reference_area_m2: f64,
    /// w_eff (A_0 − A): the volume the slice has expelled, m³.
    pub expelled_volume_m3: f64,
    /// Inward radial displacement of each cable's attachment, m.
    pub attachment_inward_displacement_m: Vec<f64>,
    /// Outward radial displacement midway between neighbouring cables, m.
    pub midway_outward_displacement_m: Vec<f64>,
    /// Tension of each cable, N.
    pub cable_tension_n: Vec<f64>,
    /// Newton iterations over all load steps.
    pub newton_iterations: usize,
}

impl Summary {
    /// The summary as one JSON object.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a summary always serialises")
    }
}
