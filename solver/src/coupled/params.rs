//! Parameters of the coupled model: the ring and its cables, the rod and the optional gearmotor,
//! the integrator, and the whole set ([`CoupledParams`]). Plain data with documented defaults
//! (`crate::common::robot`); `crate::setup` builds them from a case.

use crate::body::BodyParams;
use crate::cables::Cable;
use crate::common::{robot, WaterParams};
use crate::fluid::nozzle::NozzleParams;
use crate::fluid::valve::ValveParams;
use crate::fluid::vortex::VortexParams;
use crate::structure::{ContactParams, RingModel, WallMaterial, WallSection};
use softjet_mesh::{ring_mesh, RingMeshError, RingMeshParams};

/// The wall ring and its cables.
#[derive(Debug, Clone, PartialEq)]
pub struct RingParams {
    /// Outer radius R_o (m). Default 0.040 (Table I). Valid: > thickness.
    pub outer_radius: f64,
    /// Wall thickness h (m). Default 0.005 (Table I). Valid: > 0.
    pub thickness: f64,
    /// Effective slice width w_eff (m). Default 0.032 ≈ 1e-4 / (0.8075 π 0.035²): the ring's
    /// A/A₀ at 28 mm contraction is 0.1925 (docs/validation.md §2), so the full stroke
    /// expels 100 ml (Table I). Valid: > 0.
    pub width: f64,
    /// Ring elements. Default 64. Valid: ≥ 3 and ≥ the number of cables.
    pub n_elements: usize,
    /// Wall material. Default EcoFlex 00-30 (neo-Hookean μ = 16 kPa, 1070 kg/m³, η = 500 Pa s).
    pub material: WallMaterial,
    /// Cable attachment angles (rad). Default 0°, 90°, 180°, 270° (4 equispaced cables, as a
    /// case without `wall.attachment_angles_deg`).
    pub attachment_angles: Vec<f64>,
    /// Fairlead point O (m). Default the centre.
    pub fairlead: [f64; 2],
    /// Shear correction factor k_s of the section (−). Default 5/6 (rectangle). Valid: (0, 1].
    pub shear_correction: f64,
}

impl Default for RingParams {
    fn default() -> Self {
        Self {
            outer_radius: robot::BODY_OUTER_RADIUS,
            thickness: robot::WALL_THICKNESS,
            width: robot::WALL_EFFECTIVE_WIDTH,
            n_elements: robot::RING_ELEMENTS,
            material: WallMaterial::ecoflex_00_30(),
            attachment_angles: robot::equispaced_angles(robot::CABLES),
            fairlead: [0.0, 0.0],
            shear_correction: robot::SHEAR_CORRECTION,
        }
    }
}

impl RingParams {
    /// Mid-surface radius R_m = R_o − h/2 (m).
    pub fn mid_radius(&self) -> f64 {
        self.outer_radius - 0.5 * self.thickness
    }

    /// The wall section: thickness, width and shear correction.
    pub fn section(&self) -> WallSection {
        WallSection {
            shear_correction: self.shear_correction,
            ..WallSection::new(self.thickness, self.width)
        }
    }

    /// The ring (mesh at R_m, material, [`Self::section`]) and its cables, just taut at rest
    /// from the fairlead. The one builder of every ring analysis (static, dynamic wall, swim,
    /// free inflation), so that all of them see the same wall.
    pub fn ring_and_cables(&self) -> Result<(RingModel, Vec<Cable>), RingMeshError> {
        let mesh = ring_mesh(&RingMeshParams {
            mid_radius: self.mid_radius(),
            attachment_angles_rad: self.attachment_angles.clone(),
            n_elements: self.n_elements,
        })?;
        let ring = RingModel::new(mesh, self.material, self.section());
        let cables = ring
            .mesh
            .attachment_nodes
            .iter()
            .map(|&node| Cable::taut_at_reference(node, ring.mesh.nodes[node], self.fairlead))
            .collect();
        Ok((ring, cables))
    }
}

/// The rod: prescribed angle α(t) = α₀ + w (t − t_s (1 − e^{−t/t_s})), i.e. the speed
/// w (1 − e^{−t/t_s}) spins up from rest with time constant t_s; contraction 2 l |sin(α/2)|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodParams {
    /// Rod length l (m). Default 0.014 (Table I). Valid: > 0.
    pub length: f64,
    /// Angular velocity w (rad/s). Default 3.76 (test 1, "1.88 Hz"). Valid: finite.
    pub angular_velocity: f64,
    /// Angle α₀ at t = 0 (rad). Default 0 (cables at full length).
    pub initial_angle: f64,
    /// Spin-up time constant t_s (s). Default 0.02 (lag w t_s = 0.075 rad afterwards). With
    /// t_s = 0 the rod starts at full speed, which jerks the resting wall (an impulsive cable
    /// pull: the attachment velocity jumps) and leaves an O(h) residue in the energy balance.
    /// Valid: ≥ 0.
    pub spin_up_time: f64,
    /// If set, the cables are let go at this time (s): c = 0 afterwards, so they go slack and
    /// the wall inflates freely (the free-inflation analysis). Default `None`.
    pub release_time: Option<f64>,
}

impl Default for RodParams {
    fn default() -> Self {
        Self {
            length: robot::ROD_LENGTH,
            angular_velocity: robot::ROD_ANGULAR_VELOCITY,
            initial_angle: 0.0,
            spin_up_time: 0.02,
            release_time: None,
        }
    }
}

/// Optional DC gearmotor driving the rod (docs/physics.md §6): linear torque-speed line
/// τ_m = τ_s (1 − ω/ω₀), loaded by the cables through dc/dα; rod inertia J (reflected rotor and
/// gear). Replaces the prescribed rod angle (and its spin-up) when set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    /// Unloaded speed ω₀ (rad/s). Default 85 rpm = 8.90 rad/s (Table I, 3 V; 169 rpm at 6 V).
    /// Valid: > 0.
    pub no_load_speed: f64,
    /// Stall torque τ_s (N m). Default 0.110 (Table I, 3 V; 0.192 at 6 V). Valid: > 0.
    pub stall_torque: f64,
    /// Inertia J on the rod shaft (kg m²). Default 1e-3 \[F\]: a small rotor (~1e-7 kg m²)
    /// through a ~100:1 gear; spin-up time J ω₀/τ_s ≈ 0.08 s. Valid: ≥ 0 (0: quasi-static,
    /// the speed then jumps at t = 0).
    pub inertia: f64,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            no_load_speed: robot::GEARMOTOR_TABLE_I[0].1,
            stall_torque: robot::GEARMOTOR_TABLE_I[0].2,
            inertia: 1e-3,
        }
    }
}

impl MotorParams {
    /// The Table I gearmotor at `voltage` V ([`robot::gearmotor_at_voltage`]: the line through
    /// 3 V and 6 V, extrapolated above 6 V), with the default inertia.
    pub fn at_voltage(voltage: f64) -> Self {
        let (no_load_speed, stall_torque) = robot::gearmotor_at_voltage(voltage);
        Self {
            no_load_speed,
            stall_torque,
            ..Self::default()
        }
    }
}

/// Time integration and Newton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorParams {
    /// Step h (s). Default 2e-3. Valid: > 0.
    pub time_step: f64,
    /// Newton iterations per solve. Default 25.
    pub max_newton_iterations: usize,
    /// Newton stops when every |Δx_i| ≤ tol (s_i + |x_i|), s_i a typical magnitude. Default 1e-9;
    /// a case with error control and no `solver.newton_tolerance` gets
    /// [`Self::newton_tolerance_under_error_control`].
    pub tolerance: f64,
    /// Halvings of a step before giving up. Default 8.
    pub max_step_cuts: usize,
    /// Cable active-set changes per step before the step counts as failed. Default 8.
    pub max_active_set_changes: usize,
    /// Reuse the LU factors across Newton iterations and steps (same step size and cable set)
    /// while the update shrinks fast (×0.3 per iteration), refreshing them otherwise.
    /// Default true.
    pub simplified_newton: bool,
    /// Local error control: `Some(rtol)` adapts the step (at most `time_step`) so that the
    /// estimated BDF2 local error of every differential unknown stays below
    /// rtol (s_i + |x_i|). Default `None` (fixed step).
    pub error_tolerance: Option<f64>,
    /// Smallest step error control may choose (s). Default 1e-5.
    pub min_time_step: f64,
    /// Largest ratio of successive Newton updates accepted with reused factors (−).
    /// Default 0.3. Valid: (0, 1).
    pub refactor_ratio: f64,
    /// Factorise the Newton matrix as a banded wall block with a dense border
    /// (`structure::bordered`), linear in the ring size, instead of faer's general sparse LU.
    /// Default true.
    pub bordered_band_lu: bool,
    /// Shorten steps to end on cable slack/taut, valve corners, flow reversal and rod turns
    /// (`events.rs`). Default true.
    pub event_location: bool,
    /// Length of the two backward-Euler steps after a velocity jump (a cable engaging, a
    /// contact closing, a rod turn with taut cables) as a fraction of `time_step` (−);
    /// BDF2 then grows the step back by at most `time::bdf::MAX_STEP_RATIO` per step.
    /// Default 1/16. Valid: (0, 1].
    pub restart_step_fraction: f64,
}

/// The Newton tolerance as a fraction of the local error tolerance under error control.
pub const NEWTON_FRACTION_OF_ERROR_TOLERANCE: f64 = 0.01;

impl IntegratorParams {
    /// The Newton tolerance that goes with the local error tolerance `rtol`: a hundredth of it
    /// (3e-7 at the bundled 3e-5). Both norms scale each unknown by `s_i + |x_i|`, so Newton
    /// then leaves an error a hundred times below the step's own, where Hairer & Wanner
    /// (*Solving ODEs II*, §IV.8) advise 1/10 to 1/100. Iterating on to 1e-9 bought nothing:
    /// test1-ring over 40 s gives the same mean speed to 1e-7 relative and the same balances
    /// with 17 % fewer Newton iterations (docs/performance.md, session 10).
    pub fn newton_tolerance_under_error_control(rtol: f64) -> f64 {
        NEWTON_FRACTION_OF_ERROR_TOLERANCE * rtol
    }
}

impl Default for IntegratorParams {
    fn default() -> Self {
        Self {
            time_step: 2e-3,
            max_newton_iterations: 25,
            tolerance: 1e-9,
            max_step_cuts: 8,
            max_active_set_changes: 8,
            simplified_newton: true,
            refactor_ratio: 0.3,
            error_tolerance: None,
            min_time_step: 1e-5,
            event_location: true,
            bordered_band_lu: true,
            restart_step_fraction: 1.0 / 16.0,
        }
    }
}

/// The water's added mass on the wall for its shape changes (`structure::added_mass`): the
/// potential-flow modal masses ρ π w (R_o² + R_i²)/n of the modes n = 1..=`modes`, with the
/// water's density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AddedMassParams {
    /// Highest Fourier mode N (−). Default 4 (`robot::ADDED_MASS_MODES`). Valid: ≥ 1 and
    /// < `ring.n_elements / 2`.
    pub modes: usize,
}

impl Default for AddedMassParams {
    fn default() -> Self {
        Self {
            modes: robot::ADDED_MASS_MODES,
        }
    }
}

/// Everything the coupled model needs, SI, no TOML.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoupledParams {
    pub ring: RingParams,
    pub rod: RodParams,
    pub water: WaterParams,
    pub nozzle: NozzleParams,
    pub valve: ValveParams,
    pub vortex: VortexParams,
    pub body: BodyParams,
    pub integrator: IntegratorParams,
    /// DC gearmotor; `None` (default): the rod angle is prescribed by `rod`.
    pub motor: Option<MotorParams>,
    /// The water's added mass on the wall; `None`: the wall moves as in vacuum (apart from
    /// the chamber's volume change, which the nozzle carries). Default `None` until it works
    /// together with wall contact (docs/physics.md §4.10).
    pub added_mass: Option<AddedMassParams>,
    /// Contact of the wall with the rigid core and with itself. Default on
    /// ([`ContactParams::default`]).
    pub contact: ContactParams,
}

impl CoupledParams {
    /// The robot of Table I with Nozzle-1 at w = 3.76 rad/s (Table II test 1); every default.
    pub fn robot_test1() -> Self {
        Self::default()
    }
}
