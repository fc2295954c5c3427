//! The case-file schema: one serde struct per TOML table.
//!
//! Every field's doc comment gives its unit, default and valid range; `docs/case-format.md` is the
//! user-facing copy of the same text and must be kept in step with it. All quantities are SI.
//! Physics constructors never see these structs' TOML: `crate::setup` translates a validated
//! [`Case`] into plain parameter structs. A default that is also a physics Params' `Default`
//! (the robot of Table I, the wall material, the water) is read from [`crate::common`], never
//! written here as a number; `Option` keys take the physics Params' `Default` in
//! [`Case::resolve`] (see `setup.rs`).

use crate::common::{robot, WATER_DENSITY, WATER_VISCOSITY};
use serde::{Deserialize, Serialize};

/// A whole case file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// `[case]`: name, model and analysis. Required.
    pub case: CaseTable,
    /// `[body]`: the swimming body (Table I of the paper by default).
    #[serde(default)]
    pub body: Body,
    /// `[wall]`: the elastic wall cross-section at the cable plane and the cable attachments.
    #[serde(default)]
    pub wall: Wall,
    /// `[actuation]`: the rod that winds the cables.
    #[serde(default)]
    pub actuation: Actuation,
    /// `[contact]`: the wall against the central mould and against itself (ring model).
    #[serde(default)]
    pub contact: Contact,
    /// `[nozzle]`: the rear nozzle. Required (length and diameter have no default).
    pub nozzle: Nozzle,
    /// `[lumped]`: parameters of the paper's lumped model only.
    #[serde(default)]
    pub lumped: Lumped,
    /// `[valve]`: the passive inflow valve (fluid models).
    #[serde(default)]
    pub valve: Valve,
    /// `[vortex]`: the slug-model vortex over-pressure (fluid models).
    #[serde(default)]
    pub vortex: Vortex,
    /// `[static]`: the static analysis (ring and shell).
    #[serde(default, rename = "static")]
    pub static_analysis: StaticAnalysis,
    /// `[shell]`: the finite-element shell's mesh, cables and core (shell model).
    #[serde(default)]
    pub shell: Shell,
    /// `[compliance]`: the chamber's pressure-volume path (shell model).
    #[serde(default)]
    pub compliance: ComplianceAnalysis,
    /// `[dynamic_wall]`: the wall-only dynamic analysis.
    #[serde(default)]
    pub dynamic_wall: DynamicWall,
    /// `[prescribed_volume]`: the chamber-volume programme of a prescribed-volume analysis.
    #[serde(default)]
    pub prescribed_volume: PrescribedVolume,
    /// `[fluid]`: the surrounding water.
    #[serde(default)]
    pub fluid: Fluid,
    /// `[time]`: time span and step.
    #[serde(default)]
    pub time: Time,
    /// `[output]`: what is stored in the result file and how often.
    #[serde(default)]
    pub output: Output,
    /// `[solver]`: the coupled (ring swim) solver's Newton and step control.
    #[serde(default)]
    pub solver: Solver,
}

/// `[solver]`: the monolithic coupled solver (ring model, swim and free-inflation). The time
/// step is `time.step` (the largest step when error control is on).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// Newton stops when every |Δx_i| <= tol (s_i + |x_i|). Default 1e-9. > 0.
    pub newton_tolerance: Option<f64>,
    /// Local error control: relative tolerance of the BDF2 error estimate; absent (default):
    /// fixed steps. > 0.
    pub error_tolerance: Option<f64>,
    /// Halvings of a failed step before the run fails (exit 3). Default 8. 0 ..= 30.
    pub max_step_cuts: Option<usize>,
    /// Shorten steps to end on cable slack/taut, valve corners, nozzle flow reversal and rod
    /// turns. Default true.
    pub event_location: Option<bool>,
    /// Spin-up time constant of the prescribed rod speed w (1 − e^(−t/t_s)), s. Default 0.02
    /// (a rod at full speed at t = 0 would jerk the resting wall). >= 0.
    pub rod_spin_up_time: Option<f64>,
}

/// Which model answers the case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// The paper's lumped model (Serchi et al. 2013, eqs. 1-12).
    Lumped,
    /// The finite-element ring of the wall (higher-fidelity model).
    Ring,
    /// The finite-element shell of the whole wall (issue 13; "static" and "compliance").
    Shell,
}

impl ModelKind {
    /// The name used in case files, summaries and result files.
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::Lumped => "lumped",
            ModelKind::Ring => "ring",
            ModelKind::Shell => "shell",
        }
    }
}

/// What is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AnalysisKind {
    /// The robot swims from rest: the headline analysis.
    Swim,
    /// Static wall under prescribed cable contraction or loads (ring model).
    Static,
    /// The wall alone under a cable programme (ring model).
    DynamicWall,
    /// A prescribed chamber-volume programme drives the fluid and the body.
    PrescribedVolume,
    /// Contract to full stroke, release, measure the inflation time.
    FreeInflation,
    /// The chamber's pressure-volume path with the cables slack, up to suction buckling
    /// (shell model).
    Compliance,
}

impl AnalysisKind {
    /// The name used in case files, summaries and result files.
    pub fn as_str(self) -> &'static str {
        match self {
            AnalysisKind::Swim => "swim",
            AnalysisKind::Static => "static",
            AnalysisKind::DynamicWall => "dynamic-wall",
            AnalysisKind::PrescribedVolume => "prescribed-volume",
            AnalysisKind::FreeInflation => "free-inflation",
            AnalysisKind::Compliance => "compliance",
        }
    }
}

/// `[case]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CaseTable {
    /// Case name; names the default output folder `runs/<name>/`. Required; letters, digits,
    /// `-`, `_` and `.` only.
    pub name: String,
    /// `"lumped"`, `"ring"` or `"shell"`. Required.
    pub model: ModelKind,
    /// `"swim"`, `"static"`, `"dynamic-wall"`, `"prescribed-volume"`, `"free-inflation"` or
    /// `"compliance"`. Default `"swim"`.
    #[serde(default = "default_analysis")]
    pub analysis: AnalysisKind,
    /// Free text describing the case. Default empty.
    #[serde(default)]
    pub description: String,
}

fn default_analysis() -> AnalysisKind {
    AnalysisKind::Swim
}

/// How the added mass of the body is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AddedMassModel {
    /// Daniel (1985), the paper's reference [24]: coefficient (2 h/d)^-1.4 with h the body
    /// length and d its diameter, times the displaced mass.
    Daniel,
    /// Lamb's prolate spheroid of the body's length and diameter, coefficient k1.
    Lamb,
    /// The coefficient `body.added_mass_coefficient` times the displaced mass.
    Coefficient,
    /// No added mass.
    None,
}

/// `[body]`: Table I of the paper unless stated.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Dry mass M of silicone and mechanical parts, kg. Default 0.550 (Table I). > 0.
    #[serde(default = "d_mass")]
    pub mass: f64,
    /// Overall length, m. Default 0.210 (Table I). > 0.
    #[serde(default = "d_length")]
    pub length: f64,
    /// Outer radius of the cylindrical body, m. Default 0.040 (Table I: 80 mm diameter). > 0.
    #[serde(default = "d_outer_radius")]
    pub outer_radius: f64,
    /// Drag coefficient Cd on the frontal area. Default 0.8 (paper, Sec. VI). >= 0.
    #[serde(default = "d_drag_coefficient")]
    pub drag_coefficient: f64,
    /// Reference area of the drag law, m². Default: frontal area π R². > 0.
    #[serde(default)]
    pub reference_area: Option<f64>,
    /// Water in the chamber at rest, m³. Default 4.2e-4: the outer volume of the 210 x 80 mm
    /// torpedo (0.92 l) less the solid volume 550 g / 1.1 g/cm³ (assumed, not in the paper).
    /// > 0.
    #[serde(default = "d_chamber_volume")]
    pub chamber_volume: f64,
    /// `"daniel"` (default, the paper's reference [24]), `"lamb"`, `"coefficient"` or `"none"`.
    #[serde(default = "d_added_mass")]
    pub added_mass: AddedMassModel,
    /// Added-mass coefficient used when `added_mass = "coefficient"`, dimensionless. Default
    /// 0.1. >= 0.
    #[serde(default = "d_added_mass_coefficient")]
    pub added_mass_coefficient: f64,
    /// Measured maximum expelled volume, m³. Default 1.0e-4 (Table I: 100 ml). Used for the
    /// nominal stroke ratio that `softjet check` prints (the paper's L/D of Table II). > 0.
    #[serde(default = "d_max_expelled_volume")]
    pub max_expelled_volume: f64,
    /// Fluid models: include the added-mass variation −U dm_a/dt as the body volume changes.
    /// Default true.
    #[serde(default)]
    pub added_mass_variation: Option<bool>,
    /// Fluid models: include the nozzle-column reaction ρ (L + δ_in) dQ_n/dt on the body and,
    /// with it, the body-frame term ρ (L + δ_in) dU/dt on the column. Default true.
    #[serde(default)]
    pub column_reaction: Option<bool>,
    /// Fluid models: fraction of the backflow's momentum flux recovered as thrust, in [−1, 1];
    /// negative for re-ingestion of the previous jet (its backward momentum adds drag).
    /// Default 0 (ideal sink flow; docs/physics.md §5.6).
    #[serde(default)]
    pub backflow_momentum_recovery: Option<f64>,
}

impl Body {
    /// Outer volume of the torpedo: a cylinder of length L − 2R with hemispherical ends, m³.
    pub fn torpedo_volume(&self) -> f64 {
        use std::f64::consts::PI;
        let (len, r) = (self.length, self.outer_radius);
        PI * r * r * (len - 2.0 * r).max(0.0) + 4.0 / 3.0 * PI * r.powi(3)
    }
}

fn d_mass() -> f64 {
    robot::BODY_MASS
}
fn d_length() -> f64 {
    robot::BODY_LENGTH
}
fn d_outer_radius() -> f64 {
    robot::BODY_OUTER_RADIUS
}
fn d_drag_coefficient() -> f64 {
    robot::DRAG_COEFFICIENT
}
fn d_chamber_volume() -> f64 {
    robot::CHAMBER_VOLUME
}
fn d_added_mass() -> AddedMassModel {
    AddedMassModel::Daniel
}
fn d_added_mass_coefficient() -> f64 {
    0.1
}
fn d_max_expelled_volume() -> f64 {
    1.0e-4
}

impl Default for Body {
    fn default() -> Self {
        Body {
            mass: d_mass(),
            length: d_length(),
            outer_radius: d_outer_radius(),
            drag_coefficient: d_drag_coefficient(),
            reference_area: None,
            chamber_volume: d_chamber_volume(),
            added_mass: d_added_mass(),
            added_mass_coefficient: d_added_mass_coefficient(),
            max_expelled_volume: d_max_expelled_volume(),
            added_mass_variation: None,
            column_reaction: None,
            backflow_momentum_recovery: None,
        }
    }
}

/// `[wall]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// Wall thickness h, m. Default 0.005 (paper, Sec. III). > 0 and < `body.outer_radius`.
    #[serde(default = "d_thickness")]
    pub thickness: f64,
    /// Number of cables, used when `attachment_angles_deg` is not given (equispaced from 0°).
    /// Default 4 (paper). 2 ..= 64.
    #[serde(default = "d_cables")]
    pub cables: usize,
    /// Angles of the cable attachments on the cross-section, degrees from the y axis towards
    /// z. Default: `cables` equispaced angles from 0. Distinct modulo 360°, at least 2.
    #[serde(default)]
    pub attachment_angles_deg: Option<Vec<f64>>,
    /// Fairlead (fixed pulley) position in the cross-section, m, relative to the body axis.
    /// Default [0, 0] (centred, as in the paper). Strictly inside the wall.
    #[serde(default = "d_fairlead")]
    pub fairlead: [f64; 2],
    /// Ring model: `"neo-hookean"` (default), `"linear"` or `"yeoh"`.
    #[serde(default = "d_material")]
    pub material: WallMaterialKind,
    /// Neo-Hookean shear modulus μ, Pa. Default 16e3 (EcoFlex 00-30 fit, physics-data.md). > 0.
    #[serde(default = "d_shear_modulus")]
    pub shear_modulus: f64,
    /// Linear material: Young's modulus E, Pa. Default 48e3 (3μ). > 0.
    #[serde(default = "d_youngs_modulus")]
    pub youngs_modulus: f64,
    /// Linear material: Poisson's ratio ν. Default 0.49 (nearly incompressible). In (−1, 0.5).
    #[serde(default = "d_poisson_ratio")]
    pub poisson_ratio: f64,
    /// Yeoh C10, Pa. Default 7.2e3 (EcoFlex 00-30 fit). > 0.
    #[serde(default = "d_yeoh_c10")]
    pub yeoh_c10: f64,
    /// Yeoh C20, Pa. Default 350. >= 0.
    #[serde(default = "d_yeoh_c20")]
    pub yeoh_c20: f64,
    /// Wall density ρ_s, kg/m³. Default 1070 (EcoFlex 00-30 datasheet). > 0.
    #[serde(default = "d_wall_density")]
    pub density: f64,
    /// Kelvin-Voigt viscosity η, Pa s. Default 500 (Renda et al. 2018). >= 0.
    #[serde(default = "d_wall_viscosity")]
    pub viscosity: f64,
    /// Axial width w_eff of the wall slice the ring stands for, m. Default 0.032: the full 28 mm
    /// stroke of the ring (A/A_0 = 0.1925 at 64 elements) then expels the measured 100 ml.
    /// `softjet check` prints the volume a ring case's width gives. > 0.
    #[serde(default = "d_effective_width")]
    pub effective_width: f64,
    /// Ring model: number of elements. Default 64. 2 x cables ..= 4096.
    #[serde(default = "d_elements")]
    pub elements: usize,
    /// Shear correction factor κ of the section. Default 5/6 (rectangle). In (0, 1].
    #[serde(default = "d_shear_correction")]
    pub shear_correction: f64,
    /// Ring model: the water's added mass on the wall for its shape changes (potential flow
    /// outside and inside the ring, Fourier modes 1..=`added_mass_modes`; docs/physics.md
    /// §4.9). Default false: on, it costs 1.7-1.8x and test 3's energy ledger misses 1e-3
    /// (docs/validation.md §6.2); true is accepted by "swim" and "free-inflation", refused by "dynamic-wall" (the wall in
    /// vacuum); not used by the other analyses.
    #[serde(default)]
    pub added_mass: Option<bool>,
    /// Highest Fourier mode N of the added mass. Default 4, or (elements − 1)/2 on a coarser
    /// ring. 1 ..= (elements − 1)/2 (the projection on the nodes is exact for n < elements/2).
    #[serde(default)]
    pub added_mass_modes: Option<usize>,
}

/// The wall's constitutive law (ring model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallMaterialKind {
    /// Incompressible neo-Hookean in plane strain, integrated through the thickness.
    NeoHookean,
    /// Small-strain linear elasticity (E, ν), plane strain.
    Linear,
    /// Incompressible Yeoh (C10, C20) in plane strain.
    Yeoh,
}

fn d_material() -> WallMaterialKind {
    WallMaterialKind::NeoHookean
}
fn d_shear_modulus() -> f64 {
    robot::ECOFLEX_SHEAR_MODULUS
}
fn d_youngs_modulus() -> f64 {
    // 3μ: the small-strain modulus of the incompressible neo-Hookean default.
    3.0 * robot::ECOFLEX_SHEAR_MODULUS
}
fn d_poisson_ratio() -> f64 {
    0.49
}
fn d_yeoh_c10() -> f64 {
    7.2e3
}
fn d_yeoh_c20() -> f64 {
    350.0
}
fn d_wall_density() -> f64 {
    robot::ECOFLEX_DENSITY
}
fn d_wall_viscosity() -> f64 {
    robot::ECOFLEX_VISCOSITY
}
fn d_effective_width() -> f64 {
    robot::WALL_EFFECTIVE_WIDTH
}
fn d_elements() -> usize {
    robot::RING_ELEMENTS
}
fn d_shear_correction() -> f64 {
    robot::SHEAR_CORRECTION
}

fn d_thickness() -> f64 {
    robot::WALL_THICKNESS
}
fn d_cables() -> usize {
    robot::CABLES
}
fn d_fairlead() -> [f64; 2] {
    [0.0, 0.0]
}

impl Default for Wall {
    fn default() -> Self {
        Wall {
            thickness: d_thickness(),
            cables: d_cables(),
            attachment_angles_deg: None,
            fairlead: d_fairlead(),
            material: d_material(),
            shear_modulus: d_shear_modulus(),
            youngs_modulus: d_youngs_modulus(),
            poisson_ratio: d_poisson_ratio(),
            yeoh_c10: d_yeoh_c10(),
            yeoh_c20: d_yeoh_c20(),
            density: d_wall_density(),
            viscosity: d_wall_viscosity(),
            effective_width: d_effective_width(),
            elements: d_elements(),
            shear_correction: d_shear_correction(),
            added_mass: None,
            added_mass_modes: None,
        }
    }
}

impl Wall {
    /// The attachment angles in radians, explicit or equispaced.
    pub fn attachment_angles_rad(&self) -> Vec<f64> {
        match &self.attachment_angles_deg {
            Some(angles) => angles.iter().map(|a| a.to_radians()).collect(),
            None => robot::equispaced_angles(self.cables),
        }
    }
}

/// `[actuation]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Actuation {
    /// Rod length l on the gearmotor shaft, m. Default 0.014 (Table I). The cable contraction
    /// is c = 2 l sin(α/2) (eq. 7), at most 2 l. > 0.
    #[serde(default = "d_rod_length")]
    pub rod_length: f64,
    /// Rod angular velocity w, rad/s. Default: `rate_reading` applied to `pulsation_label_hz`;
    /// without a label, 3.76 (the paper's model value for the test labelled 1.88 Hz). Given
    /// together with `rate_reading` it must equal what the reading gives (the resolved case
    /// carries both); otherwise give one of them. > 0.
    #[serde(default)]
    pub angular_velocity: Option<f64>,
    /// The pulsation rate the paper labels the test with, Hz (Table II: 1.88 and 2.66).
    /// Default: none. > 0 if given.
    #[serde(default)]
    pub pulsation_label_hz: Option<f64>,
    /// How `pulsation_label_hz` becomes the rod speed when `angular_velocity` is not given:
    /// `"pulse-frequency"` (w = 2π f: f pulses per second, one rod revolution each, as the
    /// experiments ran) or `"paper-model"` (w = 2 f, the paper's Sec. VI values as published).
    /// Default: `"paper-model"` for the lumped model (it reproduces the paper's model),
    /// `"pulse-frequency"` for the ring model. Needs `pulsation_label_hz`. See
    /// docs/physics.md, "Which rod speed".
    #[serde(default)]
    pub rate_reading: Option<RateReading>,
    /// Ring model: `"prescribed"` (default: α = w t with a short spin-up) or `"motor"` (the DC
    /// gearmotor's torque-speed line, loaded by the cables; `angular_velocity` is then unused
    /// except for the cycle length of the metrics).
    #[serde(default)]
    pub drive: Option<Drive>,
    /// Motor: voltage across the gearmotor, V. Sets `motor_no_load_speed` and
    /// `motor_stall_torque` from the line through Table I's 3 V and 6 V points (extrapolated
    /// above 6 V). Default: none (the two keys' own defaults, i.e. 3 V). Given together with
    /// either key, that key must equal the line's value. 0 < V <= 8.4 (two LiPo cells).
    #[serde(default)]
    pub motor_voltage: Option<f64>,
    /// Motor: unloaded speed, rad/s. Default 8.90 (85 rpm at 3 V, Table I), or the line at
    /// `motor_voltage`. > 0.
    #[serde(default)]
    pub motor_no_load_speed: Option<f64>,
    /// Motor: stall torque, N m. Default 0.110 (3 V, Table I), or the line at `motor_voltage`.
    /// > 0.
    #[serde(default)]
    pub motor_stall_torque: Option<f64>,
    /// Motor: inertia on the rod shaft, kg m². Default 1e-3 (assumed). >= 0.
    #[serde(default)]
    pub motor_inertia: Option<f64>,
}

/// How a pulsation rate f (Hz, the paper's test labels) becomes a rod speed w.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RateReading {
    /// w = 2π f: f pulses per second, one rod revolution per pulse (Fig. 3(d) plots "pps"
    /// against "Frequency [Hz]"); the rates the experiments ran at.
    PulseFrequency,
    /// w = 2 f: the values the paper's model section uses (3.76 and 5.32 rad/s).
    PaperModel,
}

impl RateReading {
    /// The name used in case files.
    pub fn as_str(self) -> &'static str {
        match self {
            RateReading::PulseFrequency => "pulse-frequency",
            RateReading::PaperModel => "paper-model",
        }
    }

    /// The short label of tables and legends: "2πf" or "paper rate".
    pub fn label(self) -> &'static str {
        match self {
            RateReading::PulseFrequency => "2πf",
            RateReading::PaperModel => "paper rate",
        }
    }

    /// w / f, rad per pulse: 2π or 2.
    pub fn factor(self) -> f64 {
        match self {
            RateReading::PulseFrequency => std::f64::consts::TAU,
            RateReading::PaperModel => 2.0,
        }
    }

    /// The reading a model uses when the case does not say: the lumped model reproduces the
    /// paper's model as published; every higher-fidelity model drives the rod at 2π f.
    pub fn default_for(model: ModelKind) -> Self {
        match model {
            ModelKind::Lumped => RateReading::PaperModel,
            ModelKind::Ring | ModelKind::Shell => RateReading::PulseFrequency,
        }
    }
}

/// How the rod is driven (ring model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Drive {
    /// The rod turns at the prescribed `angular_velocity`.
    Prescribed,
    /// The DC gearmotor drives the rod against the cable load.
    Motor,
}

impl Actuation {
    /// The rod speed w of a resolved case, rad/s.
    pub fn angular_velocity(&self) -> f64 {
        self.angular_velocity.expect("a resolved case")
    }

    /// One rod revolution (one pulse) 2π/w, s (a resolved case).
    pub fn revolution_period(&self) -> f64 {
        std::f64::consts::TAU / self.angular_velocity()
    }

    /// The rod speed `reading` gives the pulsation label, rad/s; `None` without a label.
    pub fn read_rate(&self, reading: RateReading) -> Option<f64> {
        self.pulsation_label_hz.map(|f| reading.factor() * f)
    }
}

fn d_rod_length() -> f64 {
    robot::ROD_LENGTH
}

impl Default for Actuation {
    fn default() -> Self {
        Actuation {
            rod_length: d_rod_length(),
            angular_velocity: None,
            pulsation_label_hz: None,
            rate_reading: None,
            drive: None,
            motor_voltage: None,
            motor_no_load_speed: None,
            motor_stall_torque: None,
            motor_inertia: None,
        }
    }
}

/// `[nozzle]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Nozzle {
    /// Nozzle length, m. Required. > 0.
    pub length: f64,
    /// Nozzle exit diameter D_n, m. Required. > 0 and smaller than the body's inner diameter.
    pub diameter: f64,
    /// Flow loss coefficient Cf of the lumped model's jet speed q = Cf Q/A_N − U (eq. 4).
    /// Default 0.6 (paper, Sec. VI). 0 < Cf <= 1.
    #[serde(default = "d_flow_coefficient")]
    pub flow_coefficient: f64,
    /// Fluid models: end correction at the chamber side, `"none"`, `"unflanged"` (0.6133 a) or
    /// `"flanged"` (0.8217 a). Default `"flanged"` (the chamber wall is a baffle).
    #[serde(default)]
    pub inlet_end_correction: Option<EndCorrectionKind>,
    /// Fluid models: end correction at the exit. Default `"unflanged"` (tube end in open water).
    #[serde(default)]
    pub outlet_end_correction: Option<EndCorrectionKind>,
    /// Fluid models: entrance loss coefficient for outflow. Default 0.5 (square edge). >= 0.
    #[serde(default)]
    pub outflow_entrance_loss: Option<f64>,
    /// Fluid models: entrance loss coefficient for backflow. Default 0.5. >= 0.
    #[serde(default)]
    pub inflow_entrance_loss: Option<f64>,
    /// Fluid models: loss of the leaving dynamic head, both directions. Default 1.0. >= 0.
    #[serde(default)]
    pub exit_loss: Option<f64>,
    /// Fluid models: wall friction, `"none"` or `"laminar-turbulent"` (64/Re blended into
    /// Blasius at Re 2300). Default `"laminar-turbulent"`.
    #[serde(default)]
    pub friction: Option<FrictionKind>,
}

/// A nozzle end correction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndCorrectionKind {
    /// No added length.
    None,
    /// Unflanged pipe end: 0.6133 a.
    Unflanged,
    /// Flanged pipe end: 0.8217 a.
    Flanged,
}

/// The nozzle's wall-friction law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionKind {
    /// No wall friction.
    None,
    /// Laminar 64/Re blended into Blasius.
    LaminarTurbulent,
}

impl Nozzle {
    /// Exit area A_n = π D²/4, m².
    pub fn area(&self) -> f64 {
        0.25 * std::f64::consts::PI * self.diameter * self.diameter
    }

    /// A_n D_n, the volume of a unit stroke ratio, m³.
    pub fn area_times_diameter(&self) -> f64 {
        self.area() * self.diameter
    }
}

fn d_flow_coefficient() -> f64 {
    0.6
}

/// How far a cable attachment moves for a cable contraction c (lumped model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttachmentTravel {
    /// The attachment moves c/2 towards the fairlead: the reading for which Cs = 3.0 gives the
    /// paper's 100 ml (99 ml). Default.
    Half,
    /// The attachment moves c towards the fairlead (a centred fairlead and radial cables
    /// suggest it; gives 233 ml with Cs = 3.0).
    Full,
}

impl AttachmentTravel {
    /// Attachment displacement per unit cable contraction.
    pub fn factor(self) -> f64 {
        match self {
            AttachmentTravel::Half => 0.5,
            AttachmentTravel::Full => 1.0,
        }
    }
}

/// The shape of the shell's recovery law (lumped model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RecoveryShape {
    /// c = c_max (1 − τ/T)²: fast at first, arriving at rest (an overdamped spring-back).
    /// Default.
    Decelerating,
    /// c = c_max (1 − (τ/T)²): starts from rest, arrives at full speed (constant acceleration).
    Accelerating,
}

/// What the clock of the recovery law measures (lumped model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RecoveryClock {
    /// The law is autonomous: each step advances the shell from where it is, so a shell held
    /// back by a slowly releasing rod resumes its recovery from the held contraction. Default.
    State,
    /// τ is the time since the rod began to release (α = π); the shell contraction is
    /// max(c_rod, c_shell(τ)).
    Release,
}

/// `[lumped]`: the paper's model only (ignored by the ring model).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Lumped {
    /// Cs of ΔS = Cs c (eq. 3), dimensionless. Default 3.0 (paper, Sec. VI). > 0.
    #[serde(default = "d_volume_coefficient")]
    pub volume_coefficient: f64,
    /// `"half"` (default) or `"full"`: attachment displacement per cable contraction.
    #[serde(default = "d_attachment_travel")]
    pub attachment_travel: AttachmentTravel,
    /// Inflation time T of the shell: time of a full-stroke recovery from c = 2 l to 0, s.
    /// Default 0.67 (paper, Sec. VI). > 0.
    #[serde(default = "d_inflation_time")]
    pub inflation_time: f64,
    /// `"decelerating"` (default) or `"accelerating"`: which quadratic the recovery follows.
    #[serde(default = "d_recovery_shape")]
    pub recovery_shape: RecoveryShape,
    /// `"state"` (default) or `"release"`: what the recovery clock measures.
    #[serde(default = "d_recovery_clock")]
    pub recovery_clock: RecoveryClock,
    /// Points per lobe in the stored wall outlines. Default 24. 2 ..= 1000.
    #[serde(default = "d_outline_points")]
    pub outline_points_per_lobe: usize,
}

fn d_volume_coefficient() -> f64 {
    3.0
}
fn d_attachment_travel() -> AttachmentTravel {
    AttachmentTravel::Half
}
fn d_inflation_time() -> f64 {
    0.67
}
fn d_recovery_shape() -> RecoveryShape {
    RecoveryShape::Decelerating
}
fn d_recovery_clock() -> RecoveryClock {
    RecoveryClock::State
}
fn d_outline_points() -> usize {
    24
}

impl Default for Lumped {
    fn default() -> Self {
        Lumped {
            volume_coefficient: d_volume_coefficient(),
            attachment_travel: d_attachment_travel(),
            inflation_time: d_inflation_time(),
            recovery_shape: d_recovery_shape(),
            recovery_clock: d_recovery_clock(),
            outline_points_per_lobe: d_outline_points(),
        }
    }
}

/// `[fluid]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Water density ρ, kg/m³. Default 1000. > 0.
    #[serde(default = "d_density")]
    pub density: f64,
    /// Dynamic viscosity μ, Pa s. Default 1.0e-3. > 0.
    #[serde(default = "d_viscosity")]
    pub viscosity: f64,
}

fn d_density() -> f64 {
    WATER_DENSITY
}
fn d_viscosity() -> f64 {
    WATER_VISCOSITY
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: d_density(),
            viscosity: d_viscosity(),
        }
    }
}

/// `[time]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// End time, s. Default 40 (the paper's runs). 0 < end <= 1e5.
    #[serde(default = "d_end")]
    pub end: f64,
    /// Time step, s. Default 1e-3. 0 < step; at most 1/50 of a rod revolution (explicit
    /// Euler must resolve the stroke); end/step <= 1e9.
    #[serde(default = "d_step")]
    pub step: f64,
}

fn d_end() -> f64 {
    40.0
}
fn d_step() -> f64 {
    1.0e-3
}

impl Default for Time {
    fn default() -> Self {
        Time {
            end: d_end(),
            step: d_step(),
        }
    }
}

/// `[output]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Interval between stored time-series samples, s. Default 0.01. A whole multiple of
    /// `time.step`.
    #[serde(default = "d_interval")]
    pub interval: f64,
    /// Interval between stored wall outlines, s. Default 0.05. A whole multiple of
    /// `output.interval`.
    #[serde(default = "d_snapshot_interval")]
    pub snapshot_interval: f64,
    /// Simulated time between checkpoints of a swim (`RUN/checkpoint.bin`, for `softjet run
    /// --resume`), s. Default 1.0. Positive. A checkpoint is taken at the first step at or
    /// after each multiple; it does not shorten any step.
    #[serde(default = "d_checkpoint_interval")]
    pub checkpoint_interval: f64,
}

fn d_interval() -> f64 {
    0.01
}
fn d_snapshot_interval() -> f64 {
    0.05
}
fn d_checkpoint_interval() -> f64 {
    1.0
}

impl Default for Output {
    fn default() -> Self {
        Output {
            interval: d_interval(),
            snapshot_interval: d_snapshot_interval(),
            checkpoint_interval: d_checkpoint_interval(),
        }
    }
}

/// `[valve]`: the passive check valve in the side wall. Every key defaults to the value in
/// docs/case-format.md (the physics defaults of `fluid::valve::ValveParams`); `softjet check`
/// prints them resolved.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Valve {
    /// Cracking pressure, Pa: below it the flap stays shut. Default 10. >= 0.
    pub cracking_pressure: Option<f64>,
    /// Pressure difference at which the flap is fully open, Pa. Default 100. > cracking.
    pub full_open_pressure: Option<f64>,
    /// Open area at full opening, m². Default 4e-4 (assumed). > 0.
    pub max_area: Option<f64>,
    /// Always-open leakage area, m². Default 1e-6. >= 0.
    pub leakage_area: Option<f64>,
    /// Discharge coefficient. Default 0.62. In (0, 1].
    pub discharge_coefficient: Option<f64>,
    /// Opening/closing time constant, s. Default 0.030 (a soft flap; free parameter). > 0.
    pub time_constant: Option<f64>,
}

/// `[contact]`: frictionless contact of the wall's inner surface with the rigid central mould
/// (the PCL block around the fixed pulley) and with itself (ring model; docs/physics.md §4.10).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Whether contact is modelled at all. Default true.
    pub enabled: Option<bool>,
    /// Radius of the rigid core at the cable plane, centred on the fairlead, m. Default 0.006
    /// (estimate: the mould around the fixed pulley beside the 12 mm GM12A gearmotor; the paper
    /// gives no dimension). 0 for no core. >= 0, inside the wall, and leaving room for the
    /// full contraction 2 l.
    pub core_radius: Option<f64>,
    /// Contact of the inner surface with itself. Default true.
    pub self_contact: Option<bool>,
}

/// `[vortex]`: the slug-model over-pressure at the nozzle exit.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Vortex {
    /// Whether the over-pressure acts. Default true.
    pub enabled: Option<bool>,
    /// Formation number F. Default 4 (Gharib et al. 1998). > 0.
    pub formation_number: Option<f64>,
    /// C of p_o = C ρ D du/dt. Default 2/(3π) = 0.2122 (free disk); 4/(3π) flush in a flat face.
    /// >= 0.
    pub exit_added_mass_coefficient: Option<f64>,
    /// κ of the impulse-ratio enhancement during formation. Default 1 (off). >= 1.
    pub formation_impulse_ratio: Option<f64>,
}

/// `[static]`: a static analysis. Ring: exactly one load, `contraction` (default) or
/// `cable_tensions`. Shell: `contraction` and `sweep_points` only (the chamber vented).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StaticAnalysis {
    /// Prescribed cable contraction, m. Default: the full stroke 2 l. > 0.
    pub contraction: Option<f64>,
    /// Prescribed cable tensions, N, one per cable, instead of a contraction. >= 0.
    pub cable_tensions: Option<Vec<f64>>,
    /// Uniform chamber pressure on the inner surface, Pa (positive outwards). Default 0.
    pub chamber_pressure: Option<f64>,
    /// With a contraction: also solve at this many equally spaced contractions from 0 and
    /// store the sweep (`/static/...`; the shell: `/shell/...`, one load level each). Default 0
    /// (no sweep; the shell then stores the one level at `contraction`). 0 ..= 1000.
    pub sweep_points: Option<usize>,
}

/// How the cables are driven in a dynamic-wall analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallProgramme {
    /// The rod: c = 2 l |sin(w t / 2)| with `[actuation]`.
    Rod,
    /// Pull linearly to `contraction` over `pull_time`, hold for `hold_time`, release linearly
    /// over `release_time`, then stay released.
    PullRelease,
    /// Prescribed cable tensions `cable_tensions` from t = 0 (a step load), no contraction.
    Tensions,
}

/// `[dynamic_wall]`: the wall alone under a cable programme.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicWall {
    /// `"rod"` or `"pull-release"`. Default `"pull-release"`.
    pub programme: Option<WallProgramme>,
    /// Pull-release: contraction at the end of the pull, m. Default 2 l. > 0.
    pub contraction: Option<f64>,
    /// Pull-release: duration of the pull, s. Default 0.5. > 0.
    pub pull_time: Option<f64>,
    /// Pull-release: hold at full contraction, s. Default 0. >= 0.
    pub hold_time: Option<f64>,
    /// Pull-release: duration of the release, s. Default 0.01 (faster than the wall recovers).
    /// > 0.
    pub release_time: Option<f64>,
    /// Pull-release: repeat the programme with this period, s (>= pull + hold + release).
    /// Default: no repetition.
    pub period: Option<f64>,
    /// Uniform chamber pressure, Pa (positive outwards). Default 0.
    pub chamber_pressure: Option<f64>,
    /// Spectral radius ρ∞ of the generalised-α integrator, in [0, 1]. Default 0.9; 1 is the
    /// trapezoidal rule.
    pub spectral_radius: Option<f64>,
    /// `programme = "tensions"`: the tension of each cable, N, one per cable, >= 0 (each
    /// pulls its node towards the fairlead from t = 0).
    pub cable_tensions: Option<Vec<f64>>,
}

/// The chamber-volume programme of a prescribed-volume analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum VolumeProgrammeKind {
    /// The lumped model's expelled volume V_e(t) for this case (default).
    Lumped,
    /// V_e = ½ amplitude (1 − cos(2π t / period)).
    Sinusoid,
}

/// `[prescribed_volume]`
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PrescribedVolume {
    /// `"lumped"` (default) or `"sinusoid"`.
    pub programme: Option<VolumeProgrammeKind>,
    /// Sinusoid: peak expelled volume, m³. Default `body.max_expelled_volume`. > 0.
    pub amplitude: Option<f64>,
    /// Sinusoid: period, s. Default one rod revolution 2π/w. > 0.
    pub period: Option<f64>,
}

/// Which part of the capsule the shell meshes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShellSector {
    /// The whole capsule.
    Full,
    /// A quarter `φ ∈ [0, π/2]` between two mirror planes (loads symmetric about both: the
    /// cables a multiple of 4).
    Quarter,
}

/// `[shell]`: the finite-element shell of the whole wall (model = "shell"). The capsule's
/// geometry is the body's (`body.length`, `body.outer_radius`), the wall's (`wall.thickness`,
/// `wall.cables`, `wall.shear_modulus`, `wall.shear_correction`) and the nozzle's
/// (`nozzle.diameter`: the opening at the rear pole); the core is `[contact] core_radius`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Shell {
    /// Mesh refinement n: 16 n elements around the circumference, the cylinder and caps meshed
    /// alike (docs/validation.md §7.1). Default 4. 1 ..= 16.
    pub refinement: Option<usize>,
    /// `"quarter"` (default) or `"full"`.
    pub sector: Option<ShellSector>,
    /// Axial position of the cable cross-section, m, from the middle of the cylinder (+x
    /// towards the nose). Default 0 (the actuator plane). Within the cylinder part,
    /// |x| <= (body.length − 2 body.outer_radius)/2.
    pub cable_section_x: Option<f64>,
    /// Radius of the patch of wall each cable is tied over, m (paraboloid weights; 0 ties it
    /// to one node, a point load). Default 0.005 (an estimate). 0 ..= body.outer_radius.
    pub attachment_radius: Option<f64>,
    /// Gauss points through the thickness of the neo-Hookean section. Default 8. 1 ..= 16.
    pub thickness_points: Option<usize>,
    /// Axial extent `[x_start, x_end]` of the rigid core's cylinder (hemispherical ends
    /// beyond), m from the middle of the cylinder. Default the cylinder part
    /// `[−L_c/2, L_c/2]`. x_start <= x_end.
    pub core_extent: Option<[f64; 2]>,
}

/// `[compliance]`: the chamber's pressure-volume path with the cables slack (shell model): the
/// secant compliance at rest, a path under internal pressure and one under suction up to the
/// first unstable equilibrium (the suction buckling pressure, by bisection).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ComplianceAnalysis {
    /// Largest internal (inflating) gauge pressure of the path, Pa. Default 300. > 0.
    pub max_pressure: Option<f64>,
    /// Increment of the internal-pressure path, Pa. Default 50. > 0 and <= max_pressure.
    pub pressure_step: Option<f64>,
    /// Increment of the suction path towards buckling, Pa (a magnitude). Default 10. > 0 and
    /// <= max_suction.
    pub suction_step: Option<f64>,
    /// Largest suction tried, Pa (a magnitude). Default 1000; a path stable down to it
    /// reports no buckling pressure. > 0.
    pub max_suction: Option<f64>,
    /// Relative width of the bisection bracket of the buckling pressure. Default 1e-3. In
    /// (0, 0.1].
    pub buckling_tolerance: Option<f64>,
    /// Pressure increment ±Δp of the secant compliance at rest, Pa. Default 1. > 0.
    pub compliance_increment: Option<f64>,
}
