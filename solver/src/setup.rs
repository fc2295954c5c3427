//! From a case to the plain parameter structs of the physics modules: the one setup path.
//!
//! Every analysis gets its parameters here and nowhere else: [`Case::coupled_params`] (swim and
//! free inflation of the ring), [`Case::ring_model`] (static and dynamic wall; the same
//! [`RingParams::ring_and_cables`] builds the coupled model's ring, so mesh, material, section
//! with its shear correction and cables are the same wall in every ring analysis),
//! [`Case::lumped_params`] (the paper's model) and the fluid, body and water parts. No physics
//! module imports `crate::case`; only this file, `analyses/` and `case/` itself do. Where the
//! case and a physics module name the same thing with an enum (end corrections, friction,
//! added mass, recovery law), the case keeps its serde enum and this file maps it.
//!
//! One source per default. The rule:
//! - a default that is a physics fact (the robot of Table I, the wall material, the water, the
//!   section's shear correction) is a named constant in [`crate::common`] (a leaf, below both
//!   `case/` and the physics): the case schema's `d_*` serde default and the physics Params'
//!   `Default` both read it, so neither writes the number;
//! - a physics default that the schema leaves optional (`Option` keys: nozzle losses, valve,
//!   vortex, body switches, solver, motor) is owned by the physics Params' `Default`;
//!   [`Case::resolve`] writes that value back so that the resolved case shows every parameter
//!   that was used;
//! - a default that only the case knows (time span, output intervals, the lumped model's
//!   coefficients, the analysis programmes) is written once, in `case/schema.rs` or, when it
//!   depends on other keys (the full stroke 2 l), in [`Case::resolve`];
//! - docs/case-format.md and the doc comments repeat the numbers for the reader; the code
//!   never reads them from there.
//!
//! The added mass follows the rule too: the case's default model (Daniel 1985, the paper's
//! reference [24]) is `BodyParams::default()`'s, and the displaced volume it multiplies (the
//! torpedo's capsule; the spheroid's own for Lamb) is chosen by `crate::body` alone, so a case
//! and the library's robot carry the same added mass (test `added_mass_default_is_one`).

use crate::body::{self, BodyParams};
use crate::cables::Cable;
use crate::case::*;
use crate::common::{robot, WaterParams};
use crate::coupled::{
    AddedMassParams, CoupledParams, IntegratorParams, MotorParams, RingParams, RodParams,
};
use crate::fluid::nozzle::{EndCorrection, FrictionModel, NozzleParams};
use crate::fluid::valve::ValveParams;
use crate::fluid::vortex::VortexParams;
use crate::lumped::{recovery, LumpedParams};
use crate::shell::compliance::ComplianceParams;
use crate::structure::{ContactParams, MaterialModel, RingModel, WallMaterial};
use softjet_mesh::capsule::{CapsuleParams, Sector};
use softjet_mesh::RingMeshError;
use std::f64::consts::PI;

/// The case's name of `NozzleParams::default()`'s end correction.
fn default_end_correction_kind(end: EndCorrection) -> EndCorrectionKind {
    match end {
        EndCorrection::None => EndCorrectionKind::None,
        EndCorrection::Unflanged => EndCorrectionKind::Unflanged,
        EndCorrection::Flanged => EndCorrectionKind::Flanged,
        EndCorrection::Length(_) => {
            unreachable!("the nozzle's default end corrections are ones a case can name")
        }
    }
}

/// The case's name of `NozzleParams::default()`'s friction law.
fn default_friction_kind(friction: FrictionModel) -> FrictionKind {
    match friction {
        FrictionModel::None => FrictionKind::None,
        FrictionModel::LaminarTurbulent { .. } => FrictionKind::LaminarTurbulent,
        FrictionModel::ConstantDarcy(_) => {
            unreachable!("the nozzle's default friction law is one a case can name")
        }
    }
}

impl Case {
    /// Fills every optional key with the value the physics will use.
    pub fn resolve(&mut self) {
        let nd = NozzleParams::default();
        let n = &mut self.nozzle;
        n.inlet_end_correction
            .get_or_insert(default_end_correction_kind(nd.inlet_end_correction));
        n.outlet_end_correction
            .get_or_insert(default_end_correction_kind(nd.outlet_end_correction));
        n.outflow_entrance_loss
            .get_or_insert(nd.outflow_entrance_loss);
        n.inflow_entrance_loss
            .get_or_insert(nd.inflow_entrance_loss);
        n.exit_loss.get_or_insert(nd.exit_loss);
        n.friction.get_or_insert(default_friction_kind(nd.friction));

        let vd = ValveParams::default();
        let v = &mut self.valve;
        v.cracking_pressure.get_or_insert(vd.cracking_pressure);
        v.full_open_pressure.get_or_insert(vd.full_open_pressure);
        v.max_area.get_or_insert(vd.max_area);
        v.leakage_area.get_or_insert(vd.leakage_area);
        v.discharge_coefficient
            .get_or_insert(vd.discharge_coefficient);
        v.time_constant.get_or_insert(vd.time_constant);

        let xd = VortexParams::default();
        let x = &mut self.vortex;
        x.enabled.get_or_insert(xd.enabled);
        x.formation_number.get_or_insert(xd.formation_number);
        x.exit_added_mass_coefficient
            .get_or_insert(xd.exit_added_mass_coefficient);
        x.formation_impulse_ratio
            .get_or_insert(xd.formation_impulse_ratio);

        let k = &mut self.contact;
        k.enabled.get_or_insert(true);
        k.core_radius.get_or_insert(ContactParams::CORE_RADIUS);
        k.self_contact.get_or_insert(true);

        let bd = BodyParams::default();
        let b = &mut self.body;
        b.added_mass_variation
            .get_or_insert(bd.added_mass_variation);
        b.column_reaction.get_or_insert(bd.column_reaction);
        b.backflow_momentum_recovery
            .get_or_insert(bd.backflow_momentum_recovery);

        let full_stroke = 2.0 * self.actuation.rod_length;
        let s = &mut self.static_analysis;
        if s.cable_tensions.is_none() {
            s.contraction.get_or_insert(full_stroke);
        }
        s.chamber_pressure.get_or_insert(0.0);
        s.sweep_points.get_or_insert(0);

        let d = &mut self.dynamic_wall;
        d.programme.get_or_insert(WallProgramme::PullRelease);
        d.contraction.get_or_insert(full_stroke);
        d.pull_time.get_or_insert(0.5);
        d.hold_time.get_or_insert(0.0);
        d.release_time.get_or_insert(0.01);
        d.chamber_pressure.get_or_insert(0.0);
        d.spectral_radius
            .get_or_insert(crate::time::newmark::DEFAULT_SPECTRAL_RADIUS);

        let w = &mut self.wall;
        // Off by default until its interaction with wall contact is fixed: with both, all six
        // Table II ring cases at 2π f end in penetration or a stalled Newton (docs/physics.md
        // §4.9); on request it works for swims and free inflation.
        w.added_mass.get_or_insert(false);
        w.added_mass_modes.get_or_insert(
            AddedMassParams::default()
                .modes
                .min(w.elements.saturating_sub(1) / 2)
                .max(1),
        );

        // The rod speed: explicit, else the model's reading of the pulsation label, else the
        // rod's default. A reading without a label is left for `validate` to report.
        let model = self.case.model;
        let a = &mut self.actuation;
        if a.angular_velocity.is_none() {
            let reading = a.rate_reading.unwrap_or(RateReading::default_for(model));
            match a.read_rate(reading) {
                Some(w) => {
                    a.angular_velocity = Some(w);
                    a.rate_reading = Some(reading);
                }
                None => a.angular_velocity = Some(RodParams::default().angular_velocity),
            }
        }

        let md = match a.motor_voltage {
            Some(v) => MotorParams::at_voltage(v),
            None => MotorParams::default(),
        };
        a.drive.get_or_insert(Drive::Prescribed);
        a.motor_no_load_speed.get_or_insert(md.no_load_speed);
        a.motor_stall_torque.get_or_insert(md.stall_torque);
        a.motor_inertia.get_or_insert(md.inertia);

        let id = IntegratorParams::default();
        let sv = &mut self.solver;
        // Under error control Newton iterates to a fraction of the step's error tolerance.
        let newton_tolerance = match sv.error_tolerance {
            Some(rtol) => IntegratorParams::newton_tolerance_under_error_control(rtol),
            None => id.tolerance,
        };
        sv.newton_tolerance.get_or_insert(newton_tolerance);
        sv.max_step_cuts.get_or_insert(id.max_step_cuts);
        sv.event_location.get_or_insert(id.event_location);
        sv.rod_spin_up_time
            .get_or_insert(RodParams::default().spin_up_time);

        // The capsule's own default section (the middle of the cylinder).
        let capsule = CapsuleParams::from_outer(
            self.body.length,
            self.body.outer_radius,
            self.wall.thickness,
            self.nozzle.diameter,
            robot::SHELL_REFINEMENT,
            Sector::Quarter,
        );
        let half_cylinder = 0.5 * capsule.cylinder_length;
        let sh = &mut self.shell;
        sh.refinement.get_or_insert(robot::SHELL_REFINEMENT);
        sh.sector.get_or_insert(ShellSector::Quarter);
        sh.cable_section_x.get_or_insert(capsule.cable_section_x);
        sh.attachment_radius
            .get_or_insert(robot::SHELL_ATTACHMENT_RADIUS);
        sh.thickness_points
            .get_or_insert(robot::SHELL_THICKNESS_POINTS);
        sh.core_extent
            .get_or_insert([-half_cylinder, half_cylinder]);

        let cd = ComplianceParams::default();
        let co = &mut self.compliance;
        co.max_pressure.get_or_insert(cd.max_pressure);
        co.pressure_step.get_or_insert(cd.pressure_step);
        co.suction_step.get_or_insert(cd.suction_step);
        co.max_suction.get_or_insert(cd.max_suction);
        co.buckling_tolerance.get_or_insert(cd.buckling_tolerance);
        co.compliance_increment
            .get_or_insert(cd.compliance_increment);

        let period = self.actuation.revolution_period();
        let p = &mut self.prescribed_volume;
        p.programme.get_or_insert(VolumeProgrammeKind::Lumped);
        p.amplitude.get_or_insert(self.body.max_expelled_volume);
        p.period.get_or_insert(period);
    }

    /// Water properties.
    pub fn water_params(&self) -> WaterParams {
        WaterParams {
            density: self.fluid.density,
            viscosity: self.fluid.viscosity,
        }
    }

    /// Nozzle parameters (a resolved case).
    pub fn nozzle_params(&self) -> NozzleParams {
        let n = &self.nozzle;
        let end = |k: Option<EndCorrectionKind>| match k.expect("a resolved case") {
            EndCorrectionKind::None => EndCorrection::None,
            EndCorrectionKind::Unflanged => EndCorrection::Unflanged,
            EndCorrectionKind::Flanged => EndCorrection::Flanged,
        };
        let defaults = NozzleParams::default();
        NozzleParams {
            length: n.length,
            diameter: n.diameter,
            inlet_end_correction: end(n.inlet_end_correction),
            outlet_end_correction: end(n.outlet_end_correction),
            outflow_entrance_loss: n.outflow_entrance_loss.expect("a resolved case"),
            inflow_entrance_loss: n.inflow_entrance_loss.expect("a resolved case"),
            exit_loss: n.exit_loss.expect("a resolved case"),
            friction: match n.friction.expect("a resolved case") {
                FrictionKind::None => FrictionModel::None,
                FrictionKind::LaminarTurbulent => defaults.friction,
            },
            regularisation_velocity: defaults.regularisation_velocity,
        }
    }

    /// Valve parameters (a resolved case).
    pub fn valve_params(&self) -> ValveParams {
        let v = &self.valve;
        ValveParams {
            cracking_pressure: v.cracking_pressure.expect("a resolved case"),
            full_open_pressure: v.full_open_pressure.expect("a resolved case"),
            max_area: v.max_area.expect("a resolved case"),
            leakage_area: v.leakage_area.expect("a resolved case"),
            discharge_coefficient: v.discharge_coefficient.expect("a resolved case"),
            time_constant: v.time_constant.expect("a resolved case"),
            ..ValveParams::default()
        }
    }

    /// Vortex parameters (a resolved case).
    pub fn vortex_params(&self) -> VortexParams {
        let x = &self.vortex;
        VortexParams {
            enabled: x.enabled.expect("a resolved case"),
            formation_number: x.formation_number.expect("a resolved case"),
            exit_added_mass_coefficient: x.exit_added_mass_coefficient.expect("a resolved case"),
            formation_impulse_ratio: x.formation_impulse_ratio.expect("a resolved case"),
            ..VortexParams::default()
        }
    }

    /// Body parameters of the fluid models (a resolved case). The displaced volume is
    /// `crate::body`'s default: the torpedo's (cylinder with hemispherical ends, as in the
    /// lumped model), the spheroid's for Lamb.
    pub fn body_params(&self) -> BodyParams {
        let b = &self.body;
        let r = b.outer_radius;
        BodyParams {
            mass: b.mass,
            length: b.length,
            diameter: 2.0 * r,
            drag_coefficient: b.drag_coefficient,
            reference_area: b.reference_area,
            added_mass: match b.added_mass {
                AddedMassModel::Daniel => body::AddedMassModel::Daniel,
                AddedMassModel::Lamb => body::AddedMassModel::LambSpheroid,
                AddedMassModel::Coefficient => {
                    body::AddedMassModel::Coefficient(b.added_mass_coefficient)
                }
                AddedMassModel::None => body::AddedMassModel::Coefficient(0.0),
            },
            displaced_volume: None,
            reference_chamber_volume: b.chamber_volume,
            added_mass_variation: b.added_mass_variation.expect("a resolved case"),
            column_reaction: b.column_reaction.expect("a resolved case"),
            backflow_momentum_recovery: b.backflow_momentum_recovery.expect("a resolved case"),
            ..BodyParams::default()
        }
    }

    /// The wall material of the ring model.
    pub fn wall_material(&self) -> WallMaterial {
        let w = &self.wall;
        WallMaterial {
            model: match w.material {
                WallMaterialKind::NeoHookean => MaterialModel::NeoHookean {
                    shear_modulus: w.shear_modulus,
                },
                WallMaterialKind::Linear => MaterialModel::LinearElastic {
                    youngs_modulus: w.youngs_modulus,
                    poisson_ratio: w.poisson_ratio,
                },
                WallMaterialKind::Yeoh => MaterialModel::Yeoh {
                    c10: w.yeoh_c10,
                    c20: w.yeoh_c20,
                },
            },
            density: w.density,
            viscosity: w.viscosity,
        }
    }

    /// The wall ring and its cables: what every ring analysis builds its wall from.
    pub fn ring_params(&self) -> RingParams {
        let w = &self.wall;
        RingParams {
            outer_radius: self.body.outer_radius,
            thickness: w.thickness,
            width: w.effective_width,
            n_elements: w.elements,
            material: self.wall_material(),
            attachment_angles: w.attachment_angles_rad(),
            fairlead: w.fairlead,
            shear_correction: w.shear_correction,
        }
    }

    /// The ring model and its cables (just taut at rest, from the fairlead), built by
    /// [`RingParams::ring_and_cables`] as in the coupled model. Fails only on a mesh the
    /// validation should have refused.
    pub fn ring_model(&self) -> Result<(RingModel, Vec<Cable>), RingMeshError> {
        self.ring_params().ring_and_cables()
    }

    /// The shell's capsule mesh parameters (a resolved case, model = "shell"): the body's
    /// length and outer radius, the wall's thickness (mid-surface radius `R_o − h/2`), the
    /// nozzle's opening, `wall.cables` equispaced from 0° on the section
    /// `shell.cable_section_x`, the `[shell]` refinement and sector. The rest of the shell's
    /// parameters: `analyses::shell_statics::ShellStaticParams::from_case`.
    pub fn shell_capsule_params(&self) -> CapsuleParams {
        let sh = &self.shell;
        let sector = match sh.sector.expect("a resolved case") {
            ShellSector::Full => Sector::Full,
            ShellSector::Quarter => Sector::Quarter,
        };
        let mut capsule = CapsuleParams::from_outer(
            self.body.length,
            self.body.outer_radius,
            self.wall.thickness,
            self.nozzle.diameter,
            sh.refinement.expect("a resolved case"),
            sector,
        );
        capsule.cable_section_x = sh.cable_section_x.expect("a resolved case");
        capsule.n_cables = self.wall.cables;
        capsule
    }

    /// The compliance study's pressures (a resolved case).
    pub fn compliance_params(&self) -> ComplianceParams {
        let c = &self.compliance;
        ComplianceParams {
            max_pressure: c.max_pressure.expect("a resolved case"),
            pressure_step: c.pressure_step.expect("a resolved case"),
            suction_step: c.suction_step.expect("a resolved case"),
            max_suction: c.max_suction.expect("a resolved case"),
            buckling_tolerance: c.buckling_tolerance.expect("a resolved case"),
            compliance_increment: c.compliance_increment.expect("a resolved case"),
        }
    }

    /// Contact parameters of the ring (a resolved case): the core centred on the fairlead,
    /// detection and tolerance from the wall thickness.
    pub fn contact_params(&self) -> ContactParams {
        let k = &self.contact;
        let h = self.wall.thickness;
        if !k.enabled.expect("a resolved case") {
            return ContactParams::off(h);
        }
        let r = k.core_radius.expect("a resolved case");
        ContactParams {
            core_radius: (r > 0.0).then_some(r),
            core_centre: self.wall.fairlead,
            self_contact: k.self_contact.expect("a resolved case"),
            ..ContactParams::for_thickness(h)
        }
    }

    /// Parameters of the monolithic coupled model (a resolved case).
    pub fn coupled_params(&self) -> CoupledParams {
        let (a, sv) = (&self.actuation, &self.solver);
        CoupledParams {
            ring: self.ring_params(),
            rod: RodParams {
                length: a.rod_length,
                angular_velocity: a.angular_velocity(),
                spin_up_time: sv.rod_spin_up_time.expect("a resolved case"),
                ..RodParams::default()
            },
            water: self.water_params(),
            nozzle: self.nozzle_params(),
            valve: self.valve_params(),
            vortex: self.vortex_params(),
            body: self.body_params(),
            contact: self.contact_params(),
            integrator: IntegratorParams {
                time_step: self.time.step,
                tolerance: sv.newton_tolerance.expect("a resolved case"),
                max_step_cuts: sv.max_step_cuts.expect("a resolved case"),
                error_tolerance: sv.error_tolerance,
                event_location: sv.event_location.expect("a resolved case"),
                ..IntegratorParams::default()
            },
            added_mass: self
                .wall
                .added_mass
                .expect("a resolved case")
                .then(|| AddedMassParams {
                    modes: self.wall.added_mass_modes.expect("a resolved case"),
                }),
            motor: match a.drive.expect("a resolved case") {
                Drive::Prescribed => None,
                Drive::Motor => Some(MotorParams {
                    no_load_speed: a.motor_no_load_speed.expect("a resolved case"),
                    stall_torque: a.motor_stall_torque.expect("a resolved case"),
                    inertia: a.motor_inertia.expect("a resolved case"),
                }),
            },
        }
    }

    /// Added mass χ of the lumped model, kg. The displaced volume is the torpedo's: a cylinder
    /// of length L − 2R with hemispherical ends; Lamb's spheroid has the body's length and
    /// diameter.
    pub fn lumped_added_mass(&self) -> f64 {
        let b = &self.body;
        let rho = self.fluid.density;
        let (len, r) = (b.length, b.outer_radius);
        let displaced = b.torpedo_volume();
        match b.added_mass {
            AddedMassModel::Daniel => body::daniel_coefficient(len, 2.0 * r) * rho * displaced,
            AddedMassModel::Lamb => {
                body::lamb_k1(len / (2.0 * r)) * rho * 4.0 / 3.0 * PI * (0.5 * len) * r * r
            }
            AddedMassModel::Coefficient => b.added_mass_coefficient * rho * displaced,
            AddedMassModel::None => 0.0,
        }
    }

    /// Parameters of the paper's lumped model (a validated case).
    pub fn lumped_params(&self) -> LumpedParams {
        let b = &self.body;
        let n = &self.nozzle;
        let l = &self.lumped;
        let r = b.outer_radius;
        LumpedParams {
            body_mass: b.mass,
            chamber_volume: b.chamber_volume,
            added_mass: self.lumped_added_mass(),
            drag_coefficient: b.drag_coefficient,
            reference_area: b.reference_area.unwrap_or(PI * r * r),
            density: self.fluid.density,
            nozzle_area: n.area(),
            flow_coefficient: n.flow_coefficient,
            volume_coefficient: l.volume_coefficient,
            travel: l.attachment_travel.factor(),
            rod_length: self.actuation.rod_length,
            angular_velocity: self.actuation.angular_velocity(),
            time_step: self.time.step,
            recovery: recovery::RecoveryLaw {
                shape: match l.recovery_shape {
                    RecoveryShape::Decelerating => recovery::RecoveryShape::Decelerating,
                    RecoveryShape::Accelerating => recovery::RecoveryShape::Accelerating,
                },
                clock: match l.recovery_clock {
                    RecoveryClock::State => recovery::RecoveryClock::State,
                    RecoveryClock::Release => recovery::RecoveryClock::Release,
                },
                full_stroke: 2.0 * self.actuation.rod_length,
                inflation_time: l.inflation_time,
            },
            radius: r,
            attachment_angles: self.wall.attachment_angles_rad(),
            fairlead: self.wall.fairlead,
            outline_points_per_lobe: l.outline_points_per_lobe,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::total_energy;
    use crate::coupled::CoupledModel;
    use crate::structure::WallKernel;

    /// A small ring swim case, with `wall.shear_correction` if given.
    fn ring_case(shear_correction: Option<f64>) -> Case {
        let mut text = String::from(
            "[case]\nname = \"shear\"\nmodel = \"ring\"\n\
             [nozzle]\nlength = 0.020\ndiameter = 0.010\n\
             [wall]\nelements = 16\n",
        );
        if let Some(k) = shear_correction {
            text.push_str(&format!("shear_correction = {k}\n"));
        }
        parse_str(&text).expect("a valid case")
    }

    /// Elastic energy of the wall with every cross-section turned by 0.05 rad and the nodes
    /// left where they are: transverse shear γ ≈ 0.05 with an axial strain of only O(γ²), so
    /// the energy is ½ k_s G A γ² per length to within 0.3 %.
    fn sheared_energy(ring: &RingModel) -> f64 {
        let mut q = ring.reference_state();
        for i in 0..ring.n_nodes() {
            q[3 * i + 2] = 0.05;
        }
        total_energy(&[&WallKernel::elastic(ring)], &q).expect("a finite wall energy")
    }

    #[test]
    fn shear_correction_of_the_case_reaches_the_coupled_ring() {
        let soft = ring_case(Some(0.5));
        let (static_ring, _) = soft.ring_model().expect("a valid mesh");
        let coupled = CoupledModel::try_new(soft.coupled_params()).expect("a valid model");
        assert_eq!(coupled.ring().section.shear_correction, 0.5);
        assert_eq!(
            coupled.ring().section,
            static_ring.section,
            "the swim and the static analysis see the same section"
        );
        let sheared = sheared_energy(coupled.ring());
        assert_eq!(
            sheared,
            sheared_energy(&static_ring),
            "the swim and the static analysis see the same wall stiffness"
        );

        let default = CoupledModel::try_new(ring_case(None).coupled_params()).expect("valid");
        assert_eq!(default.ring().section.shear_correction, 5.0 / 6.0);
        // Shear energy ∝ k_s: 0.5 / (5/6) = 0.6.
        let ratio = sheared / sheared_energy(default.ring());
        assert!((ratio - 0.6).abs() < 0.003, "energy ratio {ratio}");
    }

    #[test]
    fn the_coupled_ring_is_the_static_ring() {
        let case = ring_case(None);
        let (static_ring, static_cables) = case.ring_model().expect("a valid mesh");
        let coupled = CoupledModel::try_new(case.coupled_params()).expect("a valid model");
        let ring = coupled.ring();
        assert_eq!(ring.mesh.nodes, static_ring.mesh.nodes);
        assert_eq!(ring.section, static_ring.section);
        assert_eq!(ring.material, static_ring.material);
        let (_, cables) = case.ring_params().ring_and_cables().expect("a valid mesh");
        assert_eq!(cables, static_cables);
    }

    #[test]
    fn resolved_nozzle_kinds_are_the_physics_defaults() {
        let case = ring_case(None);
        let (n, d) = (case.nozzle_params(), NozzleParams::default());
        assert_eq!(n.inlet_end_correction, d.inlet_end_correction);
        assert_eq!(n.outlet_end_correction, d.outlet_end_correction);
        assert_eq!(n.friction, d.friction);
    }

    #[test]
    fn an_empty_case_and_the_physics_defaults_are_the_same_robot() {
        let case = ring_case(None);
        let (ring, d) = (case.ring_params(), RingParams::default());
        assert_eq!(ring.outer_radius, d.outer_radius);
        assert_eq!(ring.thickness, d.thickness);
        assert_eq!(ring.width, d.width);
        assert_eq!(ring.material, d.material);
        assert_eq!(ring.attachment_angles, d.attachment_angles);
        assert_eq!(ring.fairlead, d.fairlead);
        assert_eq!(ring.shear_correction, d.shear_correction);
        assert_eq!(d.n_elements, Wall::default().elements);
        let rod = case.coupled_params().rod;
        assert_eq!(
            (rod.length, rod.angular_velocity, rod.spin_up_time),
            (
                RodParams::default().length,
                RodParams::default().angular_velocity,
                RodParams::default().spin_up_time
            )
        );
        let (b, bd) = (case.body_params(), BodyParams::default());
        assert_eq!(
            (b.mass, b.length, b.diameter, b.drag_coefficient),
            (bd.mass, bd.length, bd.diameter, bd.drag_coefficient)
        );
        assert_eq!(b.reference_chamber_volume, bd.reference_chamber_volume);
        assert_eq!(case.water_params(), WaterParams::default());
    }

    /// A case without `body.added_mass` and `BodyParams::default()` give the same added-mass
    /// model on the same displaced volume: one added mass (Daniel's on the capsule, 0.090 kg),
    /// which is also the lumped model's.
    #[test]
    fn added_mass_default_is_one() {
        let case = ring_case(None);
        let (b, bd) = (case.body_params(), BodyParams::default());
        assert_eq!(b.added_mass, bd.added_mass);
        assert_eq!(bd.added_mass, body::AddedMassModel::Daniel);
        let (water, area) = (WaterParams::default(), 7.0e-4);
        let of = |p: BodyParams| {
            body::Body::try_new(p, water, area, 0.03)
                .unwrap()
                .added_mass(p.reference_chamber_volume)
        };
        let (m_case, m_library) = (of(b), of(bd));
        println!("added mass: case {m_case:.5} kg, library {m_library:.5} kg");
        assert_eq!(m_case, m_library);
        assert!((m_case - case.lumped_added_mass()).abs() < 1e-15);
        assert!((m_case - 0.0903).abs() < 5e-4);
    }
}
