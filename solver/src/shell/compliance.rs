//! The chamber's pressure-volume path and its buckling under suction, with the nonlinear shell
//! and the follower pressure on the capped inner surface (the `compliance` analysis of issue
//! 13, cables slack).
//!
//! - [`chamber_volume`]: the volume enclosed by the deformed inner surface and the opening's cap
//!   (for a symmetry sector, the sector's share).
//! - [`PressurePath`]: load control in the chamber pressure from the reference state, each
//!   increment a [`ShellNewton`] solve continued from the previous one, with the stability of
//!   every equilibrium (positive definiteness of the tangent at the solution, by its Cholesky
//!   factorisation). On the perfect structure the fundamental path stays an equilibrium past
//!   the bifurcation, where the tangent stops being positive definite: the critical pressure is
//!   located by bisection between the last stable and the first unstable increment, each trial
//!   continued from the last stable state ([`PressurePath::critical_pressure`]).

use super::cap::{CapPressureKernel, OpeningCap};
use super::mitc4::NODE_DOFS;
use super::model::ShellStructure;
use super::newton::{Chamber, ShellNewton, ShellNewtonError};
use super::pressure::PressureKernel;
use super::rotations::NodalTriads;
use crate::assembly::{total_energy, ElementKernel};

/// The volume enclosed by the inner surface of `structure` at `state` (rotations incremental
/// from `triads`) and the cap of the opening if any (m³): `−Π/p` of the pressure kernels.
pub fn chamber_volume(
    structure: &ShellStructure,
    triads: &NodalTriads,
    cap: Option<&OpeningCap>,
    state: &[f64],
) -> Result<f64, ShellNewtonError> {
    let wall = PressureKernel {
        structure,
        triads,
        pressure: 1.0,
    };
    let lid = cap.map(|cap| CapPressureKernel {
        structure,
        triads,
        cap,
        pressure: 1.0,
    });
    let mut kernels: Vec<&dyn ElementKernel> = vec![&wall];
    if let Some(l) = &lid {
        kernels.push(l);
    }
    Ok(-total_energy(&kernels, state)?)
}

/// Parameters of the `compliance` study of a chamber: the secant compliance at rest, the
/// internal-pressure path and the suction path to buckling (all pressures gauge, Pa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComplianceParams {
    /// Largest internal pressure of the path (Pa, > 0). Default 300.
    pub max_pressure: f64,
    /// Increment of the internal-pressure path (Pa, > 0). Default 50.
    pub pressure_step: f64,
    /// Increment of the suction path (Pa, a magnitude > 0). Default 10.
    pub suction_step: f64,
    /// Largest suction tried (Pa, a magnitude). Default 1000.
    pub max_suction: f64,
    /// Relative width of the buckling pressure's final bracket. Default 1e-3.
    pub buckling_tolerance: f64,
    /// ±Δp of the secant compliance at rest (Pa). Default 1.
    pub compliance_increment: f64,
}

impl Default for ComplianceParams {
    /// The study of docs/validation.md §7.7 (`examples/shell_compliance.rs`).
    fn default() -> Self {
        Self {
            max_pressure: 300.0,
            pressure_step: 50.0,
            suction_step: 10.0,
            max_suction: 1000.0,
            buckling_tolerance: 1e-3,
            compliance_increment: 1.0,
        }
    }
}

/// One converged equilibrium of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Chamber pressure (Pa, gauge; negative is suction).
    pub pressure: f64,
    /// Chamber volume (m³; the sector's share for a sector mesh).
    pub volume: f64,
    /// Whether the tangent at the solution is positive definite (a stable equilibrium).
    pub stable: bool,
    /// Newton iterations of the increment.
    pub iterations: usize,
}

/// The state of the shell along a pressure path.
#[derive(Debug, Clone)]
pub struct PathState {
    pub state: Vec<f64>,
    pub triads: NodalTriads,
    pub pressure: f64,
}

/// Load control in the chamber pressure on one structure (module docs).
pub struct PressurePath<'a> {
    pub structure: &'a ShellStructure,
    pub cap: Option<&'a OpeningCap>,
    pub newton: ShellNewton,
}

/// The result of [`PressurePath::critical_pressure`].
#[derive(Debug, Clone)]
pub struct Critical {
    /// The stable path from the reference state up to the last stable increment.
    pub path: Vec<PathPoint>,
    /// The critical pressure: the midpoint of the final bracket (Pa).
    pub pressure: f64,
    /// The bracket `[stable, unstable]` it lies in (Pa).
    pub bracket: [f64; 2],
    /// The chamber volume at the last stable point of the bracket (m³).
    pub volume: f64,
}

impl<'a> PressurePath<'a> {
    /// A path on `structure` (constraints set) with the opening's `cap`.
    pub fn new(structure: &'a ShellStructure, cap: Option<&'a OpeningCap>) -> Self {
        let mut newton = ShellNewton::default();
        newton.check_stability = true;
        Self {
            structure,
            cap,
            newton,
        }
    }

    /// The reference (unloaded) state.
    pub fn reference(&self) -> PathState {
        PathState {
            state: vec![0.0; NODE_DOFS * self.structure.n_nodes()],
            triads: NodalTriads::reference(self.structure),
            pressure: 0.0,
        }
    }

    /// Solves for the equilibrium at `pressure`, continued from `from` (updated in place).
    pub fn solve(
        &mut self,
        from: &mut PathState,
        pressure: f64,
    ) -> Result<PathPoint, ShellNewtonError> {
        let load = vec![0.0; from.state.len()];
        let report = self.newton.solve(
            self.structure,
            &mut from.triads,
            &load,
            Some(Chamber {
                pressure,
                cap: self.cap,
            }),
            &mut from.state,
        )?;
        from.pressure = pressure;
        Ok(PathPoint {
            pressure,
            volume: chamber_volume(self.structure, &from.triads, self.cap, &from.state)?,
            stable: report.positive_definite,
            iterations: report.iterations,
        })
    }

    /// Increments of `step` (Pa, signed) from the reference state until an equilibrium is
    /// unstable (at most `max_steps`), then bisection to a bracket narrower than
    /// `relative_tolerance` of the pressure; `None` if every increment stayed stable.
    pub fn critical_pressure(
        &mut self,
        step: f64,
        max_steps: usize,
        relative_tolerance: f64,
    ) -> Result<Option<Critical>, ShellNewtonError> {
        let mut stable = self.reference();
        let volume0 = chamber_volume(self.structure, &stable.triads, self.cap, &stable.state)?;
        let mut path = vec![PathPoint {
            pressure: 0.0,
            volume: volume0,
            stable: true,
            iterations: 0,
        }];
        let mut unstable_pressure = None;
        for k in 1..=max_steps {
            let mut trial = stable.clone();
            let point = self.solve(&mut trial, step * k as f64)?;
            if !point.stable {
                unstable_pressure = Some(point.pressure);
                break;
            }
            path.push(point);
            stable = trial;
        }
        let Some(mut high) = unstable_pressure else {
            return Ok(None);
        };
        let mut low = stable.pressure;
        let mut volume = path.last().expect("the reference point").volume;
        while (high - low).abs() > relative_tolerance * high.abs() {
            let mid = 0.5 * (low + high);
            let mut trial = stable.clone();
            let point = self.solve(&mut trial, mid)?;
            if point.stable {
                low = mid;
                volume = point.volume;
                stable = trial;
            } else {
                high = mid;
            }
        }
        Ok(Some(Critical {
            path,
            pressure: 0.5 * (low + high),
            bracket: [low, high],
            volume,
        }))
    }
}
