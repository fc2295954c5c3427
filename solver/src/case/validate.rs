//! Physical validation of a parsed case: every problem is collected with its TOML path.

use super::schema::*;
use crate::common::robot;
use std::f64::consts::PI;

/// Problems as (TOML path, message); empty when the case is valid.
pub fn validate(case: &Case) -> Vec<(String, String)> {
    let mut v = Validator::default();
    v.case_table(&case.case);
    v.body(&case.body);
    v.wall(&case.wall, &case.body);
    v.added_mass(case);
    v.actuation(&case.actuation);
    v.nozzle(&case.nozzle, &case.body, &case.wall);
    v.lumped(&case.lumped);
    v.geometry_takes_contraction(case);
    v.contact(case);
    v.fluid(&case.fluid);
    // The rod's revolution bounds the step only where the rod drives the run: a dynamic wall
    // under a pull-release programme or prescribed tensions never turns it.
    let rod_drives = case.case.analysis != AnalysisKind::DynamicWall
        || case.dynamic_wall.programme == Some(WallProgramme::Rod);
    v.time(&case.time, &case.actuation, rod_drives);
    v.output(&case.output, &case.time);
    v.ring(case);
    v.fluid_components(case);
    v.analyses(case);
    v.shell(case);
    v.model_and_analysis(case);
    v.problems
}

#[derive(Default)]
struct Validator {
    problems: Vec<(String, String)>,
}

impl Validator {
    fn push(&mut self, key: &str, message: String) {
        self.problems.push((key.to_string(), message));
    }

    fn positive(&mut self, key: &str, value: f64, unit: &str) {
        if !(value.is_finite() && value > 0.0) {
            self.push(
                key,
                format!(
                    "must be positive and finite (got {})",
                    with_unit(value, unit)
                ),
            );
        }
    }

    fn non_negative(&mut self, key: &str, value: f64, unit: &str) {
        if !(value.is_finite() && value >= 0.0) {
            self.push(
                key,
                format!("must be >= 0 and finite (got {})", with_unit(value, unit)),
            );
        }
    }

    fn case_table(&mut self, c: &CaseTable) {
        let ok = |ch: char| ch.is_ascii_alphanumeric() || "-_.".contains(ch);
        if c.name.is_empty() || !c.name.chars().all(ok) || c.name.starts_with('.') {
            self.push(
                "case.name",
                format!(
                    "must be non-empty and use only letters, digits, '-', '_' and '.', not \
                     starting with '.' (got {:?}); it names the output folder",
                    c.name
                ),
            );
        }
    }

    fn body(&mut self, b: &Body) {
        self.positive("body.mass", b.mass, "kg");
        self.positive("body.length", b.length, "m");
        self.positive("body.outer_radius", b.outer_radius, "m");
        self.non_negative("body.drag_coefficient", b.drag_coefficient, "");
        if let Some(a) = b.reference_area {
            self.positive("body.reference_area", a, "m²");
        }
        self.positive("body.chamber_volume", b.chamber_volume, "m³");
        self.non_negative("body.added_mass_coefficient", b.added_mass_coefficient, "");
        self.positive("body.max_expelled_volume", b.max_expelled_volume, "m³");
    }

    fn wall(&mut self, w: &Wall, b: &Body) {
        self.positive("wall.thickness", w.thickness, "m");
        if w.thickness.is_finite() && w.thickness >= b.outer_radius {
            self.push(
                "wall.thickness",
                format!(
                    "must be smaller than body.outer_radius = {} m (got {} m)",
                    b.outer_radius, w.thickness
                ),
            );
        }
        match &w.attachment_angles_deg {
            None => {
                if !(2..=64).contains(&w.cables) {
                    self.push(
                        "wall.cables",
                        format!("must be between 2 and 64 (got {})", w.cables),
                    );
                }
            }
            Some(angles) => {
                if angles.len() < 2 || angles.len() > 64 {
                    self.push(
                        "wall.attachment_angles_deg",
                        format!("needs 2 to 64 angles (got {})", angles.len()),
                    );
                }
                for (i, a) in angles.iter().enumerate() {
                    if !a.is_finite() {
                        self.push(
                            &format!("wall.attachment_angles_deg[{i}]"),
                            format!("must be finite (got {a})"),
                        );
                    }
                }
                for i in 0..angles.len() {
                    for j in 0..i {
                        let d = (angles[i] - angles[j]).rem_euclid(360.0);
                        if d.min(360.0 - d) < 1e-3 {
                            self.push(
                                &format!("wall.attachment_angles_deg[{i}]"),
                                format!(
                                    "cable angles must be distinct modulo 360°: {}° coincides \
                                     with angle {j} ({}°)",
                                    angles[i], angles[j]
                                ),
                            );
                        }
                    }
                }
            }
        }
        let inner = b.outer_radius - w.thickness;
        let [oy, oz] = w.fairlead;
        if !(oy.is_finite() && oz.is_finite()) || oy.hypot(oz) >= inner {
            self.push(
                "wall.fairlead",
                format!(
                    "must lie strictly inside the wall's inner radius {inner} m (got [{oy}, {oz}] m)"
                ),
            );
        }
    }

    fn actuation(&mut self, a: &Actuation) {
        self.positive("actuation.rod_length", a.rod_length, "m");
        let label_ok = a
            .pulsation_label_hz
            .is_none_or(|f| f.is_finite() && f > 0.0);
        if let Some(f) = a.pulsation_label_hz {
            self.positive("actuation.pulsation_label_hz", f, "Hz");
        }
        // A w read from a bad label would repeat the label's problem.
        if label_ok || a.rate_reading.is_none() {
            let w = a.angular_velocity.unwrap_or(f64::NAN);
            self.positive("actuation.angular_velocity", w, "rad/s");
        }
        let Some(reading) = a.rate_reading else {
            return;
        };
        match (a.read_rate(reading), a.angular_velocity) {
            (None, _) => self.push(
                "actuation.rate_reading",
                format!(
                    "\"{}\" reads actuation.pulsation_label_hz, which the case does not give",
                    reading.as_str()
                ),
            ),
            // Equal to rounding: the resolved case (`softjet check`) carries both and must
            // read back; a hand-written pair that disagrees is an error, not a silent choice.
            (Some(read), Some(w)) if label_ok && (w - read).abs() > 1e-12 * read.abs() => self
                .push(
                    "actuation.angular_velocity",
                    format!(
                        "{w} rad/s is given together with rate_reading = \"{}\", which reads \
                         pulsation_label_hz = {} Hz as {:.6} rad/s; give angular_velocity or \
                         rate_reading, not both",
                        reading.as_str(),
                        a.pulsation_label_hz.unwrap_or(f64::NAN),
                        read
                    ),
                ),
            _ => {}
        }
    }

    fn nozzle(&mut self, n: &Nozzle, b: &Body, w: &Wall) {
        self.positive("nozzle.length", n.length, "m");
        self.positive("nozzle.diameter", n.diameter, "m");
        let inner_diameter = 2.0 * (b.outer_radius - w.thickness);
        if n.diameter.is_finite() && n.diameter > 0.0 && n.diameter >= inner_diameter {
            self.push(
                "nozzle.diameter",
                format!(
                    "the nozzle ({} m) is wider than the body's inner diameter {} m",
                    n.diameter, inner_diameter
                ),
            );
        }
        let cf = n.flow_coefficient;
        if !(cf.is_finite() && cf > 0.0 && cf <= 1.0) {
            self.push(
                "nozzle.flow_coefficient",
                format!("must be in (0, 1] (got {cf})"),
            );
        }
    }

    fn lumped(&mut self, l: &Lumped) {
        self.positive("lumped.volume_coefficient", l.volume_coefficient, "");
        self.positive("lumped.inflation_time", l.inflation_time, "s");
        if !(2..=1000).contains(&l.outline_points_per_lobe) {
            self.push(
                "lumped.outline_points_per_lobe",
                format!(
                    "must be between 2 and 1000 (got {})",
                    l.outline_points_per_lobe
                ),
            );
        }
    }

    /// The attachments must be able to travel the largest contraction the case asks towards
    /// the fairlead: the lumped model moves each point (travel factor) x 2 l, and the arcs
    /// through the moved points exist only while the points stay short of the fairlead; the
    /// ring's inner surface at an attachment, pulled along its cable, must stay short of it
    /// too (the static and dynamic-wall analyses ask their own contraction, which the solver
    /// could otherwise only fail on).
    fn geometry_takes_contraction(&mut self, case: &Case) {
        let (b, w, a) = (&case.body, &case.wall, &case.actuation);
        if !(a.rod_length.is_finite() && a.rod_length > 0.0 && b.outer_radius > 0.0) {
            return;
        }
        let max_contraction = 2.0 * a.rod_length;
        let (radius, travel, key, what) = match case.case.model {
            // The shell's own geometry checks (`Validator::shell`).
            ModelKind::Shell => return,
            ModelKind::Lumped => (
                b.outer_radius,
                case.lumped.attachment_travel.factor() * max_contraction,
                "actuation.rod_length",
                "the lumped model's attachment travel",
            ),
            ModelKind::Ring => {
                let Some((c, key)) = ring_contraction(case) else {
                    return;
                };
                (
                    b.outer_radius - w.thickness,
                    c,
                    key,
                    "the cable contraction",
                )
            }
        };
        if !travel.is_finite() || travel <= 0.0 {
            return;
        }
        let closest = nearest_attachment(w, radius);
        // Keep 2 % of the distance: points that meet at the fairlead leave no lobe to compute.
        if travel >= 0.98 * closest {
            let message = if key == "actuation.rod_length" {
                format!(
                    "the full stroke 2 l = {max_contraction} m needs {what} {travel} m, but the \
                     nearest cable attachment is only {closest:.4} m from the fairlead (at most \
                     98 % of it can be travelled)"
                )
            } else {
                format!(
                    "the contraction {travel} m is more than the geometry allows: the nearest \
                     cable attachment's inner surface is only {closest:.4} m from the fairlead \
                     (at most 98 % of it, {:.4} m, can be travelled)",
                    0.98 * closest
                )
            };
            self.push(key, message);
        }
    }

    /// The core must sit inside the wall and leave room for the largest contraction the case
    /// asks of the ring: an attachment's inner-surface point, pulled along its cable to
    /// L₀ − c from the fairlead (the core's centre), stays outside the core.
    fn contact(&mut self, case: &Case) {
        let (k, w, b) = (&case.contact, &case.wall, &case.body);
        let Some(r) = k.core_radius else { return };
        if !(r.is_finite() && r >= 0.0) {
            self.push(
                "contact.core_radius",
                format!("must be >= 0 and finite (got {r} m; 0 for no core)"),
            );
            return;
        }
        if r == 0.0 || k.enabled == Some(false) || case.case.model != ModelKind::Ring {
            return;
        }
        let inner = b.outer_radius - w.thickness;
        let [oy, oz] = w.fairlead;
        if r + oy.hypot(oz) >= inner {
            self.push(
                "contact.core_radius",
                format!(
                    "the core ({r} m about the fairlead) must lie inside the wall's inner \
                     radius {inner:.4} m"
                ),
            );
            return;
        }
        let Some((contraction, key)) = ring_contraction(case) else {
            return;
        };
        let closest = nearest_attachment(w, b.outer_radius - 0.5 * w.thickness);
        let reach = closest - contraction - 0.5 * w.thickness;
        if contraction.is_finite() && reach < r {
            self.push(
                key,
                format!(
                    "the contraction {contraction} m is impossible with the core of \
                     contact.core_radius = {r} m: the nearest attachment's inner surface would \
                     reach {reach:.4} m from the fairlead, inside the core"
                ),
            );
        }
    }

    fn fluid(&mut self, f: &Fluid) {
        self.positive("fluid.density", f.density, "kg/m³");
        self.positive("fluid.viscosity", f.viscosity, "Pa s");
    }

    fn time(&mut self, t: &Time, a: &Actuation, rod_drives: bool) {
        self.positive("time.end", t.end, "s");
        self.positive("time.step", t.step, "s");
        if t.end.is_finite() && t.end > 1e5 {
            self.push(
                "time.end",
                format!("must be at most 1e5 s (got {} s)", t.end),
            );
        }
        if !(t.step > 0.0 && t.end > 0.0 && t.step.is_finite() && t.end.is_finite()) {
            return;
        }
        if t.step > t.end {
            self.push(
                "time.step",
                format!("must not exceed time.end = {} s (got {} s)", t.end, t.step),
            );
        }
        if t.end / t.step > 1e9 {
            self.push(
                "time.step",
                format!("{} s over {} s is more than 1e9 steps", t.step, t.end),
            );
        }
        let w = a.angular_velocity.unwrap_or(f64::NAN);
        if rod_drives && w > 0.0 && w.is_finite() {
            let period = 2.0 * PI / w;
            if t.step > period / 50.0 {
                self.push(
                    "time.step",
                    format!(
                        "must resolve a rod revolution ({period:.4} s) with at least 50 steps: at \
                         most {:.3e} s (got {} s)",
                        period / 50.0,
                        t.step
                    ),
                );
            }
        }
    }

    fn output(&mut self, o: &Output, t: &Time) {
        self.positive("output.interval", o.interval, "s");
        self.positive("output.snapshot_interval", o.snapshot_interval, "s");
        self.positive("output.checkpoint_interval", o.checkpoint_interval, "s");
        if !(o.interval > 0.0 && o.snapshot_interval > 0.0 && t.step > 0.0) {
            return;
        }
        if !is_whole_multiple(o.interval, t.step) {
            self.push(
                "output.interval",
                format!(
                    "must be a whole multiple of time.step = {} s so that samples land on steps \
                     (got {} s)",
                    t.step, o.interval
                ),
            );
        }
        if !is_whole_multiple(o.snapshot_interval, o.interval) {
            self.push(
                "output.snapshot_interval",
                format!(
                    "must be a whole multiple of output.interval = {} s (got {} s)",
                    o.interval, o.snapshot_interval
                ),
            );
        }
    }

    fn model_and_analysis(&mut self, case: &Case) {
        let (m, a) = (case.case.model, case.case.analysis);
        let supported = matches!(
            (m, a),
            (ModelKind::Lumped, AnalysisKind::Swim)
                | (ModelKind::Lumped, AnalysisKind::PrescribedVolume)
                | (ModelKind::Ring, AnalysisKind::Static)
                | (ModelKind::Ring, AnalysisKind::DynamicWall)
                | (ModelKind::Ring, AnalysisKind::Swim)
                | (ModelKind::Ring, AnalysisKind::FreeInflation)
                | (ModelKind::Shell, AnalysisKind::Static)
                | (ModelKind::Shell, AnalysisKind::Compliance)
        );
        if !supported {
            self.push(
                "case.analysis",
                format!(
                    "analysis \"{}\" is not available for model \"{}\" in this version \
                     (lumped: \"swim\", \"prescribed-volume\"; ring: \"swim\", \"static\", \
                     \"dynamic-wall\", \"free-inflation\"; shell: \"static\", \"compliance\")",
                    a.as_str(),
                    m.as_str()
                ),
            );
        }
    }

    fn ring(&mut self, case: &Case) {
        let w = &case.wall;
        self.positive("wall.shear_modulus", w.shear_modulus, "Pa");
        self.positive("wall.youngs_modulus", w.youngs_modulus, "Pa");
        if !(w.poisson_ratio > -1.0 && w.poisson_ratio < 0.5) {
            self.push(
                "wall.poisson_ratio",
                format!("must be in (-1, 0.5) (got {})", w.poisson_ratio),
            );
        }
        self.positive("wall.yeoh_c10", w.yeoh_c10, "Pa");
        self.non_negative("wall.yeoh_c20", w.yeoh_c20, "Pa");
        self.positive("wall.density", w.density, "kg/m³");
        self.non_negative("wall.viscosity", w.viscosity, "Pa s");
        self.positive("wall.effective_width", w.effective_width, "m");
        if !(w.shear_correction > 0.0 && w.shear_correction <= 1.0) {
            self.push(
                "wall.shear_correction",
                format!("must be in (0, 1] (got {})", w.shear_correction),
            );
        }
        let n_cables = w.attachment_angles_deg.as_ref().map_or(w.cables, Vec::len);
        let min_elements = (2 * n_cables).max(8);
        if w.elements < min_elements || w.elements > 4096 {
            self.push(
                "wall.elements",
                format!(
                    "must be between {min_elements} (two per cable, at least 8) and 4096 (got {})",
                    w.elements
                ),
            );
        } else if let Some(modes) = w.added_mass_modes {
            let most = (w.elements - 1) / 2;
            if modes < 1 || modes > most {
                self.push(
                    "wall.added_mass_modes",
                    format!(
                        "must be between 1 and (wall.elements − 1)/2 = {most}: the projection on \
                         the {} nodes is exact only for modes n < elements/2 (got {modes})",
                        w.elements
                    ),
                );
            }
        }
    }

    /// The shell model: its keys, the keys of the other tables it reads, and the mesh they
    /// generate (built here, so that a capsule the solver could not mesh, or a mesh that fails
    /// the element-quality or closure check, is a case error at the key that causes it).
    fn shell(&mut self, case: &Case) {
        let (sh, w, b) = (&case.shell, &case.wall, &case.body);
        let c = &case.compliance;
        for (key, value) in [
            ("compliance.max_pressure", c.max_pressure),
            ("compliance.pressure_step", c.pressure_step),
            ("compliance.suction_step", c.suction_step),
            ("compliance.max_suction", c.max_suction),
            ("compliance.compliance_increment", c.compliance_increment),
        ] {
            if let Some(v) = value {
                self.positive(key, v, "Pa");
            }
        }
        if let (Some(step), Some(max)) = (c.pressure_step, c.max_pressure) {
            if step > max {
                self.push(
                    "compliance.pressure_step",
                    format!("must not exceed compliance.max_pressure = {max} Pa (got {step} Pa)"),
                );
            }
        }
        if let (Some(step), Some(max)) = (c.suction_step, c.max_suction) {
            if step > max {
                self.push(
                    "compliance.suction_step",
                    format!("must not exceed compliance.max_suction = {max} Pa (got {step} Pa)"),
                );
            }
        }
        if let Some(t) = c.buckling_tolerance {
            if !(t > 0.0 && t <= 0.1) {
                self.push(
                    "compliance.buckling_tolerance",
                    format!("must be in (0, 0.1] (got {t})"),
                );
            }
        }
        if let Some(n) = sh.refinement {
            if !(1..=16).contains(&n) {
                self.push(
                    "shell.refinement",
                    format!("must be between 1 and 16 (got {n})"),
                );
            }
        }
        if let Some(n) = sh.thickness_points {
            if !(1..=16).contains(&n) {
                self.push(
                    "shell.thickness_points",
                    format!("must be between 1 and 16 (got {n})"),
                );
            }
        }
        if let Some(a) = sh.attachment_radius {
            if !(a.is_finite() && a >= 0.0 && a <= b.outer_radius) {
                self.push(
                    "shell.attachment_radius",
                    format!(
                        "must be in [0, body.outer_radius = {} m] (got {a} m; 0 ties each cable \
                         to one node)",
                        b.outer_radius
                    ),
                );
            }
        }
        if let Some([x0, x1]) = sh.core_extent {
            if !(x0.is_finite() && x1.is_finite() && x0 <= x1) {
                self.push(
                    "shell.core_extent",
                    format!("must be [x_start, x_end] with x_start <= x_end (got [{x0}, {x1}] m)"),
                );
            }
        }
        if case.case.model != ModelKind::Shell {
            return;
        }
        let half = 0.5 * (b.length - 2.0 * b.outer_radius);
        if b.length.is_finite() && b.outer_radius.is_finite() && half < 0.0 {
            self.push(
                "body.length",
                format!(
                    "the shell's capsule needs a cylinder between its caps: body.length must be \
                     at least 2 body.outer_radius = {} m (got {} m)",
                    2.0 * b.outer_radius,
                    b.length
                ),
            );
        }
        if let Some(x) = sh.cable_section_x {
            if !(x.is_finite() && x.abs() <= half) && half >= 0.0 {
                self.push(
                    "shell.cable_section_x",
                    format!(
                        "the cable cross-section at x = {x} m lies off the mesh's cylinder part \
                         (|x| <= (body.length − 2 body.outer_radius)/2 = {half} m): the cables \
                         must sit on a cross-section of the cylinder"
                    ),
                );
            }
        }
        if w.material != WallMaterialKind::NeoHookean {
            self.push(
                "wall.material",
                "the shell model has the neo-Hookean law only (\"neo-hookean\")".into(),
            );
        }
        if w.attachment_angles_deg.is_some() {
            self.push(
                "wall.attachment_angles_deg",
                "the shell's cables are equispaced from 0° on the section: give wall.cables \
                 instead"
                    .into(),
            );
        }
        if w.fairlead != [0.0, 0.0] {
            self.push(
                "wall.fairlead",
                format!(
                    "the shell's fairlead is on the body axis at the cable section: must be \
                     [0, 0] (got {:?} m)",
                    w.fairlead
                ),
            );
        }
        let s = &case.static_analysis;
        if case.case.analysis == AnalysisKind::Static {
            if s.cable_tensions.is_some() {
                self.push(
                    "static.cable_tensions",
                    "the shell's static analysis prescribes the contraction, not tensions".into(),
                );
            }
            if s.chamber_pressure.is_some_and(|p| p != 0.0) {
                self.push(
                    "static.chamber_pressure",
                    "the shell's static analysis vents the chamber (pressure 0); the pressure \
                     path is analysis = \"compliance\""
                        .into(),
                );
            }
            // The patch's mean point starts on the mid-surface, R_m from the fairlead; its
            // inner surface must stay outside the core.
            let core = match (case.contact.enabled, case.contact.core_radius) {
                (Some(true), Some(r)) if r.is_finite() => r.max(0.0),
                _ => 0.0,
            };
            let room = b.outer_radius - w.thickness - core;
            if let Some(c) = s.contraction.filter(|c| c.is_finite() && *c > 0.0) {
                if room > 0.0 && c >= room {
                    self.push(
                        "static.contraction",
                        format!(
                            "the contraction {c} m would pull the attachments' inner surface \
                             through the core: at most body.outer_radius − wall.thickness − \
                             contact.core_radius = {room:.4} m"
                        ),
                    );
                }
            }
        }
        if !self.problems.is_empty() {
            // A mesh of keys already refused would only repeat their problems.
            return;
        }
        let mesh = match softjet_mesh::capsule_mesh(&case.shell_capsule_params()) {
            Ok(mesh) => mesh,
            Err(e) => {
                use softjet_mesh::CapsuleError as E;
                let key = match e {
                    E::BadRadius(_) => "wall.thickness",
                    E::BadCylinderLength(_) => "body.length",
                    E::BadNozzle { .. } => "nozzle.diameter",
                    E::SectionOffCylinder { .. } => "shell.cable_section_x",
                    E::NoRefinement => "shell.refinement",
                    E::CableOffMesh { .. } | E::AsymmetricCables { .. } => "wall.cables",
                };
                self.push(key, e.to_string());
                return;
            }
        };
        if let Err(e) = mesh.check_quality(&softjet_mesh::capsule::QualityBounds::default()) {
            self.push(
                "shell.refinement",
                format!(
                    "the generated capsule mesh fails the element-quality check ({e}); change \
                     the refinement or the geometry"
                ),
            );
        }
        if let Err(e) = mesh.check_closed() {
            self.push("shell.refinement", format!("the generated capsule {e}"));
        }
    }

    fn added_mass(&mut self, case: &Case) {
        if case.case.analysis == AnalysisKind::DynamicWall && case.wall.added_mass == Some(true) {
            self.push(
                "wall.added_mass",
                "the dynamic-wall analysis is the wall in vacuum and has no added mass: set it \
                 to false or leave it out"
                    .to_string(),
            );
        }
    }

    /// The fluid components' own checks, placed at their case keys; a key this validator has
    /// already reported is not reported twice.
    fn fluid_components(&mut self, case: &Case) {
        let mut add = |table: &str, problems: Vec<(&'static str, String)>| {
            for (field, message) in problems {
                // The body's physics names differ from its case keys in two places.
                let field = match (table, field) {
                    ("body", "diameter") => "outer_radius",
                    ("body", "reference_chamber_volume") => "chamber_volume",
                    _ => field,
                };
                let key = format!("{table}.{field}");
                if !self.problems.iter().any(|(k, _)| *k == key) {
                    self.problems.push((key, message));
                }
            }
        };
        add("nozzle", case.nozzle_params().validate());
        add("valve", case.valve_params().validate());
        add("vortex", case.vortex_params().validate());
        add("body", case.body_params().validate());
    }

    fn analyses(&mut self, case: &Case) {
        let s = &case.static_analysis;
        if let Some(c) = s.contraction {
            self.positive("static.contraction", c, "m");
        }
        if let Some(t) = &s.cable_tensions {
            let n = case.wall.attachment_angles_rad().len();
            if t.len() != n {
                self.push(
                    "static.cable_tensions",
                    format!("needs one tension per cable ({n}), got {}", t.len()),
                );
            }
            for (i, ti) in t.iter().enumerate() {
                if !(ti.is_finite() && *ti >= 0.0) {
                    self.push(
                        &format!("static.cable_tensions[{i}]"),
                        format!("cables only pull: must be >= 0 (got {ti} N)"),
                    );
                }
            }
            if s.contraction.is_some() {
                self.push(
                    "static.contraction",
                    "give either a contraction or cable tensions, not both".into(),
                );
            }
        }
        if s.sweep_points.unwrap_or(0) > 1000 {
            self.push(
                "static.sweep_points",
                format!("at most 1000 (got {})", s.sweep_points.unwrap_or(0)),
            );
        }
        let d = &case.dynamic_wall;
        for (key, value) in [
            ("dynamic_wall.contraction", d.contraction),
            ("dynamic_wall.pull_time", d.pull_time),
            ("dynamic_wall.release_time", d.release_time),
        ] {
            if let Some(v) = value {
                self.positive(
                    key,
                    v,
                    if key.ends_with("contraction") {
                        "m"
                    } else {
                        "s"
                    },
                );
            }
        }
        if let Some(h) = d.hold_time {
            self.non_negative("dynamic_wall.hold_time", h, "s");
        }
        let tensions_programme = d.programme == Some(WallProgramme::Tensions);
        match (&d.cable_tensions, tensions_programme) {
            (Some(t), true) => {
                let n = case.wall.cables;
                if t.len() != n {
                    self.push(
                        "dynamic_wall.cable_tensions",
                        format!("one tension per cable: wall.cables = {n}, got {}", t.len()),
                    );
                }
                for (i, &ti) in t.iter().enumerate() {
                    self.non_negative(&format!("dynamic_wall.cable_tensions[{i}]"), ti, "N");
                }
            }
            (None, true) => self.push(
                "dynamic_wall.programme",
                "\"tensions\" needs dynamic_wall.cable_tensions (N, one per cable)".into(),
            ),
            (Some(_), false) => self.push(
                "dynamic_wall.cable_tensions",
                "read only with dynamic_wall.programme = \"tensions\"".into(),
            ),
            (None, false) => {}
        }
        if let Some(r) = d.spectral_radius {
            if !(0.0..=1.0).contains(&r) {
                self.push(
                    "dynamic_wall.spectral_radius",
                    format!("must be in [0, 1] (got {r})"),
                );
            }
        }
        if let Some(period) = d.period {
            let busy = d.pull_time.unwrap_or(0.0)
                + d.hold_time.unwrap_or(0.0)
                + d.release_time.unwrap_or(0.0);
            if !(period.is_finite() && period >= busy) {
                self.push(
                    "dynamic_wall.period",
                    format!("must be at least pull + hold + release = {busy} s (got {period} s)"),
                );
            }
        }
        let p = &case.prescribed_volume;
        if let Some(a) = p.amplitude {
            self.positive("prescribed_volume.amplitude", a, "m³");
            if a >= case.body.chamber_volume {
                self.push(
                    "prescribed_volume.amplitude",
                    format!(
                        "cannot expel more than the chamber holds ({} m³; got {a} m³)",
                        case.body.chamber_volume
                    ),
                );
            }
        }
        if let Some(t) = p.period {
            self.positive("prescribed_volume.period", t, "s");
        }
        let sv = &case.solver;
        if let Some(t) = sv.newton_tolerance {
            self.positive("solver.newton_tolerance", t, "");
        }
        if let Some(t) = sv.error_tolerance {
            self.positive("solver.error_tolerance", t, "");
        }
        if let Some(n) = sv.max_step_cuts {
            if n > 30 {
                self.push("solver.max_step_cuts", format!("at most 30 (got {n})"));
            }
        }
        if let Some(t) = sv.rod_spin_up_time {
            self.non_negative("solver.rod_spin_up_time", t, "s");
        }
        let a = &case.actuation;
        for (key, value) in [
            ("actuation.motor_no_load_speed", a.motor_no_load_speed),
            ("actuation.motor_stall_torque", a.motor_stall_torque),
        ] {
            if let Some(v) = value {
                self.positive(key, v, "");
            }
        }
        if let Some(j) = a.motor_inertia {
            self.non_negative("actuation.motor_inertia", j, "kg m²");
        }
        if let Some(v) = a.motor_voltage {
            let max = robot::GEARMOTOR_MAX_VOLTAGE;
            if !(v.is_finite() && v > 0.0 && v <= max) {
                self.push(
                    "actuation.motor_voltage",
                    format!("must be in (0, {max}] V (got {v} V)"),
                );
            } else {
                // As for rate_reading: equal to rounding (the resolved case carries all three).
                let (speed, torque) = robot::gearmotor_at_voltage(v);
                for (key, value, line, unit) in [
                    ("motor_no_load_speed", a.motor_no_load_speed, speed, "rad/s"),
                    ("motor_stall_torque", a.motor_stall_torque, torque, "N m"),
                ] {
                    if let Some(x) = value.filter(|x| (x - line).abs() > 1e-12 * line) {
                        self.push(
                            &format!("actuation.{key}"),
                            format!(
                                "{x} {unit} is given together with motor_voltage = {v} V, whose \
                                 Table I line gives {line:.6} {unit}; give the voltage or the \
                                 motor's numbers, not both"
                            ),
                        );
                    }
                }
            }
        }
    }
}

/// Whether `a` is a whole multiple (>= 1) of `b`, to a relative 1e-9.
pub(crate) fn is_whole_multiple(a: f64, b: f64) -> bool {
    let k = a / b;
    k >= 1.0 - 1e-9 && (k - k.round()).abs() <= 1e-9 * k.max(1.0)
}

/// The largest cable contraction a ring analysis asks, and the key that sets it: the static
/// contraction, the dynamic wall's pull (or the rod's full stroke under `programme = "rod"`),
/// else the rod's full stroke 2 l. `None` for a static analysis under prescribed tensions.
fn ring_contraction(case: &Case) -> Option<(f64, &'static str)> {
    let full = (2.0 * case.actuation.rod_length, "actuation.rod_length");
    match case.case.analysis {
        AnalysisKind::Static => match (
            case.static_analysis.contraction,
            &case.static_analysis.cable_tensions,
        ) {
            (_, Some(_)) => None,
            (Some(c), None) => Some((c, "static.contraction")),
            (None, None) => Some(full),
        },
        AnalysisKind::DynamicWall => {
            match (case.dynamic_wall.programme, case.dynamic_wall.contraction) {
                (Some(WallProgramme::Tensions), _) => None,
                (Some(WallProgramme::Rod), _) | (_, None) => Some(full),
                (_, Some(c)) => Some((c, "dynamic_wall.contraction")),
            }
        }
        _ => Some(full),
    }
}

/// Distance from the fairlead to the nearest cable attachment on the circle of `radius`
/// about the body axis, m.
fn nearest_attachment(w: &Wall, radius: f64) -> f64 {
    let [oy, oz] = w.fairlead;
    w.attachment_angles_rad()
        .iter()
        .map(|t| (radius * t.cos() - oy).hypot(radius * t.sin() - oz))
        .fold(f64::INFINITY, f64::min)
}

/// `0.03 m`, or `3` for a dimensionless value.
fn with_unit(value: f64, unit: &str) -> String {
    if unit.is_empty() {
        format!("{value}")
    } else {
        format!("{value} {unit}")
    }
}
