//! The case-file schema: one serde struct per TOML table.
//!
//! Every field's doc comment gives its unit, default and valid range; `docs/case-format.md` is the
//! user-facing copy of the same text and must be kept in step with it. All quantities are SI.
//! Physics constructors never see these structs' TOML: `crate::lumped::LumpedParams::from_case`
//! and friends translate a validated [`Case`] into plain parameter structs.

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
    /// `[nozzle]`: the rear nozzle. Required (length and diameter have no default).
    pub nozzle: Nozzle,
    /// `[lumped]`: parameters of the paper's lumped model only.
    #[serde(default)]
    pub lumped: Lumped,
    /// `[fluid]`: the surrounding water.
    #[serde(default)]
    pub fluid: Fluid,
    /// `[time]`: time span and step.
    #[serde(default)]
    pub time: Time,
    /// `[output]`: what is stored in the result file and how often.
    #[serde(default)]
    pub output: Output,
}

/// Which model answers the case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// The paper's lumped model (Serchi et al. 2013, eqs. 1-12).
    Lumped,
    /// The finite-element ring of the wall (higher-fidelity model).
    Ring,
}

impl ModelKind {
    /// The name used in case files, summaries and result files.
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::Lumped => "lumped",
            ModelKind::Ring => "ring",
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
    /// `"lumped"` or `"ring"`. Required.
    pub model: ModelKind,
    /// `"swim"`, `"static"`, `"dynamic-wall"`, `"prescribed-volume"` or `"free-inflation"`.
    /// Default `"swim"`.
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
}

fn d_mass() -> f64 {
    0.550
}
fn d_length() -> f64 {
    0.210
}
fn d_outer_radius() -> f64 {
    0.040
}
fn d_drag_coefficient() -> f64 {
    0.8
}
fn d_chamber_volume() -> f64 {
    4.2e-4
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
}

fn d_thickness() -> f64 {
    0.005
}
fn d_cables() -> usize {
    4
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
        }
    }
}

impl Wall {
    /// The attachment angles in radians, explicit or equispaced.
    pub fn attachment_angles_rad(&self) -> Vec<f64> {
        match &self.attachment_angles_deg {
            Some(angles) => angles.iter().map(|a| a.to_radians()).collect(),
            None => (0..self.cables)
                .map(|i| 2.0 * std::f64::consts::PI * i as f64 / self.cables as f64)
                .collect(),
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
    /// Rod angular velocity w, rad/s. Default 3.76 (the paper's model value for the test
    /// labelled 1.88 Hz). > 0.
    #[serde(default = "d_angular_velocity")]
    pub angular_velocity: f64,
    /// The pulsation rate the paper labels the test with, Hz. Informative only (the paper's
    /// labels are w/2; see docs/physics.md). Default: none. > 0 if given.
    #[serde(default)]
    pub pulsation_label_hz: Option<f64>,
}

fn d_rod_length() -> f64 {
    0.014
}
fn d_angular_velocity() -> f64 {
    3.76
}

impl Default for Actuation {
    fn default() -> Self {
        Actuation {
            rod_length: d_rod_length(),
            angular_velocity: d_angular_velocity(),
            pulsation_label_hz: None,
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
    1000.0
}
fn d_viscosity() -> f64 {
    1.0e-3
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
}

fn d_interval() -> f64 {
    0.01
}
fn d_snapshot_interval() -> f64 {
    0.05
}

impl Default for Output {
    fn default() -> Self {
        Output {
            interval: d_interval(),
            snapshot_interval: d_snapshot_interval(),
        }
    }
}
