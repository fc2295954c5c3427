//! The shell model's `static` and `compliance` analyses, from a case to a result file: each a
//! [`Model`] run by the one driver ([`super::drive`]) on its own levels, one driver step per
//! load level, streamed into the recorder with the shell's surface mesh
//! ([`Recorder::begin_surface`]: `/shell/reference_nodes`, `/shell/connectivity`, and per
//! level the displaced nodes and fields; the XDMF sidecar lets ParaView play the levels).
//!
//! Static: the cable contraction sweep of [`ShellCableSweep`] (the library's, unchanged), the
//! levels `static.contraction · k / sweep_points` for k = 0 ..= `sweep_points` (one level at
//! the contraction for `sweep_points = 0`), each continued from the previous equilibrium with
//! the sweep's own step control; the "time" of a level is k. Compliance: the chamber's
//! pressure-volume path with the cables slack (no cables: a slack cable exerts nothing) and no
//! core, by [`PressurePath`]: the secant compliance at rest (solved at setup, not stored as
//! levels), then levels under internal pressure up to `compliance.max_pressure`, then from
//! rest under suction in steps of `compliance.suction_step` until an equilibrium is unstable,
//! whose bracket is bisected within the same step to the buckling pressure; the level stored
//! there is the last stable equilibrium of the bisection. Its "time" is the level index, the
//! XDMF's time the pressure.

use super::shell_statics::{ShellCableModel, ShellCableSweep, ShellStaticParams, ShellStaticPoint};
use super::{drive, failed_at_setup, RunControl, RunError, Sampling};
use crate::case::LoadedCase;
use crate::output::{Channel, Recorder, StepRecord, Summary, SurfaceMesh};
use crate::shell::compliance::{ComplianceParams, PathPoint, PathState, PressurePath};
use crate::shell::{NodalTriads, ShellStructure, NODE_DOFS};
use crate::time::{Model, StepError};
use serde_json::json;
use softjet_mesh::capsule::Sector;
use std::time::Instant;

/// The group of the shell's datasets.
const GROUP: &str = "shell";

/// The surface mesh of the model's sector as the result file stores it.
fn surface_mesh(model: &ShellCableModel, time_label: &'static str) -> SurfaceMesh {
    SurfaceMesh {
        group: GROUP,
        nodes: model.mesh.nodes.clone(),
        quads: model.mesh.quads.clone(),
        geometry: "shell/nodes",
        node_fields: vec!["shell/displacement", "shell/director"],
        element_fields: vec!["shell/thickness_stretch"],
        time_label,
    }
}

/// The per-level field channels, after the analysis's own.
fn field_channels(model: &ShellCableModel) -> Vec<Channel> {
    let (n, e) = (model.mesh.n_nodes(), model.mesh.n_elements());
    vec![
        Channel::field(
            "shell/nodes",
            "m",
            n,
            3,
            "displaced mid-surface nodes (x, y, z) at each level",
        ),
        Channel::field(
            "shell/displacement",
            "m",
            n,
            3,
            "mid-surface displacement of every node at each level",
        ),
        Channel::field(
            "shell/director",
            "1",
            n,
            3,
            "unit director (the wall's fibre through the thickness) of every node",
        ),
        Channel::field(
            "shell/thickness_stretch",
            "1",
            e,
            1,
            "thickness stretch at each element's centre, 1/J of the mid-surface area ratio J \
             (incompressible law)",
        ),
    ]
}

/// Appends the fields of `state` (nodal unknowns first) in [`field_channels`] order.
fn record_fields(
    structure: &ShellStructure,
    triads: &NodalTriads,
    state: &[f64],
    out: &mut Vec<f64>,
) {
    let n = structure.n_nodes();
    let u = |a: usize, k: usize| state[NODE_DOFS * a + k];
    for a in 0..n {
        let x = structure.node(a);
        out.extend((0..3).map(|k| x[k] + u(a, k)));
    }
    for a in 0..n {
        out.extend((0..3).map(|k| u(a, k)));
    }
    for a in 0..n {
        let d = triads.director(a, state);
        out.extend_from_slice(&[d[0], d[1], d[2]]);
    }
    for e in 0..structure.n_elements() {
        let q = structure.element_nodes(e);
        // Tangents at the centre of the bilinear element, reference and current.
        let tangents = |p: &dyn Fn(usize) -> [f64; 3]| {
            let [x0, x1, x2, x3] = q.map(p);
            let r: [f64; 3] = std::array::from_fn(|k| 0.25 * (-x0[k] + x1[k] + x2[k] - x3[k]));
            let s: [f64; 3] = std::array::from_fn(|k| 0.25 * (-x0[k] - x1[k] + x2[k] + x3[k]));
            let c = [
                r[1] * s[2] - r[2] * s[1],
                r[2] * s[0] - r[0] * s[2],
                r[0] * s[1] - r[1] * s[0],
            ];
            (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
        };
        let area0 = tangents(&|a| structure.node(a));
        let area = tangents(&|a| {
            let x = structure.node(a);
            std::array::from_fn(|k| x[k] + u(a, k))
        });
        out.push(area0 / area);
    }
}

/// The summary keys both shell analyses share: the discretisation.
fn mesh_keys(model: &ShellCableModel, summary: &mut Summary, dofs: usize) {
    let p = &model.mesh.params;
    let sector = match p.sector {
        Sector::Full => "full",
        Sector::Quarter => "quarter",
        Sector::Eighth => "eighth",
    };
    for (key, value) in [
        ("nodes", json!(model.mesh.n_nodes())),
        ("elements", json!(model.mesh.n_elements())),
        ("dofs", json!(dofs)),
        ("refinement", json!(p.refinement)),
        ("sector", json!(sector)),
        ("sector_copies", json!(model.copies)),
    ] {
        summary.extra.insert(key.into(), value);
    }
}

fn setup_error(e: impl std::fmt::Display) -> RunError {
    RunError::Setup(format!("shell: {e}"))
}

/// The static sweep as a driver model (module docs).
struct ShellStaticRun<'m> {
    sweep: ShellCableSweep<'m>,
    /// Contraction of every level, the first 0.
    contractions: Vec<f64>,
    /// Index of the latest solved level and its point.
    level: usize,
    latest: ShellStaticPoint,
    peak_tension: f64,
    newton_iterations: usize,
    failure: Option<String>,
}

impl Model for ShellStaticRun<'_> {
    fn time(&self) -> f64 {
        self.level as f64
    }
    fn max_step(&self) -> f64 {
        1.0
    }
    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        super::assert_own_level("the shell's static sweep", dt, self.max_step());
        let k = self.level + 1;
        let c = self.contractions[k];
        match self.sweep.advance_to(c) {
            Ok(point) => {
                self.newton_iterations += point.newton_iterations;
                self.peak_tension = point
                    .tensions
                    .iter()
                    .fold(self.peak_tension, |m, t| m.max(*t));
                self.latest = point;
                self.level = k;
                Ok(())
            }
            Err(e) => {
                let message = format!(
                    "sweep failed at level {k} of {} (contraction {c} m): {e}",
                    self.contractions.len() - 1
                );
                self.failure = Some(message.clone());
                Err(StepError { message })
            }
        }
    }
    fn channels(&self) -> Vec<Channel> {
        let nc = self.latest.tensions.len();
        let mut channels = vec![
            Channel::new(
                "shell/contraction",
                "m",
                1,
                "cable contraction c of each level",
            ),
            Channel::new(
                "shell/enclosed_volume",
                "m^3",
                1,
                "chamber volume V(c) inside the deformed inner surface, opening capped, whole capsule",
            ),
            Channel::new(
                "shell/expelled_volume",
                "m^3",
                1,
                "V(0) - V(c), whole capsule, no effective width",
            ),
            Channel::new(
                "shell/cable_tension",
                "N",
                nc,
                "tension of each cable of the sector (the whole cable's)",
            ),
            Channel::flags("shell/cable_taut", nc, "whether each cable of the sector is taut"),
            Channel::new(
                "shell/attachment_inward_displacement",
                "m",
                nc,
                "inward radial displacement of each cable's attachment node",
            ),
            Channel::new(
                "shell/midway_outward_displacement",
                "m",
                1,
                "outward radial displacement of the section node midway between the first two cables",
            ),
            Channel::new(
                "shell/smallest_core_gap",
                "m",
                1,
                "smallest gap of the inner surface to the core (NaN: no core)",
            ),
            Channel::new(
                "shell/core_contacts",
                "1",
                1,
                "active core contacts on the sector",
            ),
            Channel::new(
                "shell/core_force",
                "N",
                1,
                "total core contact force on the sector",
            ),
            Channel::new(
                "shell/closest_self_approach",
                "m",
                1,
                "closest approach of the inner surface to itself (self-contact is not modelled)",
            ),
            Channel::new(
                "shell/newton_iterations",
                "1",
                1,
                "Newton iterations spent reaching the level",
            ),
        ];
        channels.extend(field_channels(self.sweep.model));
        channels
    }
    fn record_into(&self, out: &mut Vec<f64>) {
        let p = &self.latest;
        out.extend_from_slice(&[p.contraction, p.volume, p.expelled_volume]);
        out.extend_from_slice(&p.tensions);
        out.extend(p.taut.iter().map(|&t| f64::from(u8::from(t))));
        out.extend_from_slice(&p.attachment_inward_displacement);
        out.extend_from_slice(&[
            p.midway_outward_displacement,
            p.smallest_core_gap.unwrap_or(f64::NAN),
            p.core_contacts as f64,
            p.core_force,
            p.closest_self_approach,
            p.newton_iterations as f64,
        ]);
        let (state, triads) = self.sweep.state();
        record_fields(&self.sweep.model.structure, triads, state, out);
    }
    fn step_record(&self) -> StepRecord {
        StepRecord::default()
    }
    fn surface_mesh(&self) -> Option<SurfaceMesh> {
        Some(surface_mesh(self.sweep.model, "shell/contraction"))
    }
    fn solver_counts(&self) -> Vec<(&'static str, u64)> {
        vec![("newton_iterations", self.newton_iterations as u64)]
    }
}

/// `shell.static` (module docs).
pub(super) fn run_static(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let start = Instant::now();
    let model =
        ShellCableModel::try_new(&ShellStaticParams::from_case(case)).map_err(setup_error)?;
    let s = &case.static_analysis;
    let c_end = s.contraction.expect("a resolved case");
    let points = s.sweep_points.expect("a resolved case");
    let contractions: Vec<f64> = if points == 0 {
        vec![0.0, c_end]
    } else {
        (0..=points)
            .map(|k| c_end * k as f64 / points as f64)
            .collect()
    };
    let mut sweep = ShellCableSweep::new(&model);
    let rest = match sweep.advance_to(0.0) {
        Ok(rest) => rest,
        Err(e) => {
            return failed_at_setup(
                loaded,
                recorder,
                None,
                format!("shell at rest: {e}"),
                |_| {},
            )
        }
    };
    let setup_s = start.elapsed().as_secs_f64();
    let run = ShellStaticRun {
        sweep,
        contractions,
        level: 0,
        latest: rest,
        peak_tension: 0.0,
        newton_iterations: 0,
        failure: None,
    };
    let n_levels = run.contractions.len() - 1;
    let sampling = Sampling::OwnLevels {
        end: n_levels as f64,
        interval: None,
        snapshot_every: 0,
    };
    drive(
        loaded,
        run,
        None,
        recorder,
        control,
        sampling,
        |m: &ShellStaticRun| m.level == n_levels,
        |m, _, summary| {
            let p = &m.latest;
            let reference = m.sweep.reference_volume();
            for (key, value) in [
                ("contraction_m", json!(p.contraction)),
                ("expelled_volume_m3", json!(p.expelled_volume)),
                ("reference_volume_m3", json!(reference)),
                ("enclosed_volume_m3", json!(p.volume)),
                ("cable_tension_n", json!(p.tensions)),
                ("peak_cable_tension_n", json!(m.peak_tension)),
                (
                    "attachment_inward_displacement_m",
                    json!(p.attachment_inward_displacement),
                ),
                (
                    "midway_outward_displacement_m",
                    json!([p.midway_outward_displacement]),
                ),
                ("smallest_core_gap_m", json!(p.smallest_core_gap)),
                ("core_contacts", json!(p.core_contacts)),
                ("core_force_n", json!(p.core_force)),
                ("closest_self_approach_m", json!(p.closest_self_approach)),
                ("newton_iterations", json!(m.newton_iterations)),
                ("sweep_points", json!(points)),
                ("levels_completed", json!(m.level)),
            ] {
                summary.extra.insert(key.into(), value);
            }
            mesh_keys(m.sweep.model, summary, m.sweep.model.n_unknowns());
            summary.simulated_time_s = 0.0;
            summary.wall_time_s += setup_s;
            if let Some(failure) = &m.failure {
                summary.message = failure.clone();
            }
        },
    )
}

/// What the compliance path does next.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Internal pressure: the next level's index (1, 2, ...).
    Inflate(usize),
    /// Suction from rest: the next level's index.
    Suction(usize),
    /// Nothing left.
    Done,
}

/// The compliance path as a driver model (module docs).
struct ComplianceRun<'m> {
    model: &'m ShellCableModel,
    path: PressurePath<'m>,
    params: ComplianceParams,
    phase: Phase,
    /// The state shown by the latest level and its point.
    current: PathState,
    point: PathPoint,
    /// The inflation path's last state (the suction restarts from rest).
    level: usize,
    reference_volume: f64,
    /// `[stable, unstable]` bracket and the volume at its stable end, once found.
    buckling: Option<([f64; 2], f64)>,
    /// Volume at the largest internal pressure reached.
    inflated: Option<(f64, f64)>,
    newton_iterations: usize,
    failure: Option<String>,
}

impl ComplianceRun<'_> {
    fn n_inflate(&self) -> usize {
        (self.params.max_pressure / self.params.pressure_step + 1e-9).floor() as usize
    }
    fn n_suction(&self) -> usize {
        (self.params.max_suction / self.params.suction_step + 1e-9).floor() as usize
    }
    /// Solves at `pressure` from `from`; the point with the whole chamber's volume.
    fn solve(&mut self, from: &mut PathState, pressure: f64) -> Result<PathPoint, StepError> {
        let mut point = self.path.solve(from, pressure).map_err(|e| {
            let message = format!("no equilibrium at chamber pressure {pressure} Pa: {e}");
            self.failure = Some(message.clone());
            StepError { message }
        })?;
        self.newton_iterations += point.iterations;
        point.volume *= self.model.copies;
        Ok(point)
    }
}

impl Model for ComplianceRun<'_> {
    fn time(&self) -> f64 {
        self.level as f64
    }
    fn max_step(&self) -> f64 {
        1.0
    }
    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        super::assert_own_level("the shell's compliance path", dt, self.max_step());
        match self.phase {
            Phase::Inflate(k) => {
                let pressure = self.params.pressure_step * k as f64;
                let mut state = self.current.clone();
                let point = self.solve(&mut state, pressure)?;
                self.inflated = Some((pressure, point.volume));
                (self.current, self.point) = (state, point);
                self.phase = if k < self.n_inflate() {
                    Phase::Inflate(k + 1)
                } else {
                    Phase::Suction(1)
                };
            }
            Phase::Suction(k) => {
                let mut stable = if k == 1 {
                    self.path.reference()
                } else {
                    self.current.clone()
                };
                let pressure = -self.params.suction_step * k as f64;
                let mut trial = stable.clone();
                let point = self.solve(&mut trial, pressure)?;
                if point.stable {
                    (self.current, self.point) = (trial, point);
                    self.phase = if k < self.n_suction() {
                        Phase::Suction(k + 1)
                    } else {
                        Phase::Done
                    };
                } else {
                    // Bisection between the last stable level and this unstable one, each
                    // trial continued from the last stable state (`PressurePath::critical_pressure`).
                    let mut low = if k == 1 { 0.0 } else { self.point.pressure };
                    let mut low_point = if k == 1 {
                        PathPoint {
                            pressure: 0.0,
                            volume: self.reference_volume,
                            stable: true,
                            iterations: 0,
                        }
                    } else {
                        self.point
                    };
                    let mut high = pressure;
                    while (high - low).abs() > self.params.buckling_tolerance * high.abs() {
                        let mid = 0.5 * (low + high);
                        let mut trial = stable.clone();
                        let point = self.solve(&mut trial, mid)?;
                        if point.stable {
                            (low, low_point, stable) = (mid, point, trial);
                        } else {
                            high = mid;
                        }
                    }
                    self.buckling = Some(([low, high], low_point.volume));
                    (self.current, self.point) = (stable, low_point);
                    self.phase = Phase::Done;
                }
            }
            Phase::Done => unreachable!("the driver stops a finished path"),
        }
        self.level += 1;
        Ok(())
    }
    fn channels(&self) -> Vec<Channel> {
        let mut channels = vec![
            Channel::new(
                "shell/pressure",
                "Pa",
                1,
                "chamber gauge pressure of each level (negative: suction)",
            ),
            Channel::new(
                "shell/enclosed_volume",
                "m^3",
                1,
                "chamber volume inside the deformed inner surface, opening capped, whole capsule",
            ),
            Channel::new(
                "shell/volume_change",
                "m^3",
                1,
                "enclosed volume minus its value at rest",
            ),
            Channel::flags(
                "shell/stable",
                1,
                "whether the equilibrium is stable (tangent positive definite)",
            ),
            Channel::new(
                "shell/newton_iterations",
                "1",
                1,
                "Newton iterations of the level",
            ),
        ];
        channels.extend(field_channels(self.model));
        channels
    }
    fn record_into(&self, out: &mut Vec<f64>) {
        let p = &self.point;
        out.extend_from_slice(&[
            p.pressure,
            p.volume,
            p.volume - self.reference_volume,
            f64::from(u8::from(p.stable)),
            p.iterations as f64,
        ]);
        record_fields(
            &self.model.structure,
            &self.current.triads,
            &self.current.state,
            out,
        );
    }
    fn step_record(&self) -> StepRecord {
        StepRecord::default()
    }
    fn surface_mesh(&self) -> Option<SurfaceMesh> {
        Some(surface_mesh(self.model, "shell/pressure"))
    }
    fn solver_counts(&self) -> Vec<(&'static str, u64)> {
        vec![("newton_iterations", self.newton_iterations as u64)]
    }
}

/// `shell.compliance` (module docs).
pub(super) fn run_compliance(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let start = Instant::now();
    let mut static_params = ShellStaticParams::from_case(case);
    // Cables slack and no core: only the wall, its supports and the pressure.
    static_params.core_radius = None;
    let model = ShellCableModel::try_new(&static_params).map_err(setup_error)?;
    let params = case.compliance_params();
    let mut path = PressurePath::new(&model.structure, Some(&model.cap));
    let reference = path.reference();
    let reference_volume = model.copies
        * crate::shell::compliance::chamber_volume(
            &model.structure,
            &reference.triads,
            Some(&model.cap),
            &reference.state,
        )
        .map_err(setup_error)?;
    let dp = params.compliance_increment;
    let secant = (|| {
        let plus = path.solve(&mut path.reference(), dp)?;
        let minus = path.solve(&mut path.reference(), -dp)?;
        Ok::<_, crate::shell::ShellNewtonError>(
            model.copies * (plus.volume - minus.volume) / (2.0 * dp),
        )
    })();
    let compliance = match secant {
        Ok(c) => c,
        Err(e) => {
            let message = format!("no equilibrium at ±{dp} Pa for the compliance at rest: {e}");
            return failed_at_setup(loaded, recorder, None, message, |_| {});
        }
    };
    let setup_s = start.elapsed().as_secs_f64();
    let run = ComplianceRun {
        model: &model,
        path,
        params,
        phase: Phase::Inflate(1),
        current: reference,
        point: PathPoint {
            pressure: 0.0,
            volume: reference_volume,
            stable: true,
            iterations: 0,
        },
        level: 0,
        reference_volume,
        buckling: None,
        inflated: None,
        newton_iterations: 0,
        failure: None,
    };
    let end = (run.n_inflate() + run.n_suction()) as f64;
    let sampling = Sampling::OwnLevels {
        end,
        interval: None,
        snapshot_every: 0,
    };
    drive(
        loaded,
        run,
        None,
        recorder,
        control,
        sampling,
        |m: &ComplianceRun| m.phase == Phase::Done,
        |m, _, summary| {
            let (buckling, bracket, at_buckling) = match m.buckling {
                Some((bracket, volume)) => (
                    json!(0.5 * (bracket[0] + bracket[1])),
                    json!(bracket),
                    json!(volume - m.reference_volume),
                ),
                None => (json!(null), json!(null), json!(null)),
            };
            let (max_p, at_max) = match m.inflated {
                Some((p, v)) => (json!(p), json!(v - m.reference_volume)),
                None => (json!(null), json!(null)),
            };
            for (key, value) in [
                ("reference_volume_m3", json!(m.reference_volume)),
                ("compliance_m3_per_pa", json!(compliance)),
                ("buckling_pressure_pa", buckling),
                ("buckling_bracket_pa", bracket),
                ("volume_change_at_buckling_m3", at_buckling),
                ("max_pressure_pa", max_p),
                ("volume_change_at_max_pressure_m3", at_max),
                ("newton_iterations", json!(m.newton_iterations)),
                ("levels_completed", json!(m.level)),
            ] {
                summary.extra.insert(key.into(), value);
            }
            mesh_keys(m.model, summary, NODE_DOFS * m.model.structure.n_nodes());
            summary.simulated_time_s = 0.0;
            summary.wall_time_s += setup_s;
            if let Some(failure) = &m.failure {
                summary.message = failure.clone();
            } else if m.buckling.is_none() && summary.message.is_empty() {
                summary.message = format!(
                    "no suction buckling down to compliance.max_suction = {} Pa",
                    m.params.max_suction
                );
            }
        },
    )
}
