//! The coupled model as a `time::Model`: stepping, the datasets it writes (channels), the
//! per-step record for the metrics, the wall outline, stage timers and solver counters.

use super::fluid_index as fi;
use super::model::CoupledModel;
use super::state::EventKind;
use crate::output::{Channel, StepRecord};
use crate::time::{Model, StepError};

impl CoupledModel {
    /// The inner-surface outline now (m).
    pub fn inner_outline(&self) -> Vec<[f64; 2]> {
        self.ring.surface_points(
            &self.state.unknowns[self.dofs.wall.clone()],
            0.5 * self.params.ring.thickness,
        )
    }
}

impl Model for CoupledModel {
    fn time(&self) -> f64 {
        self.state.time
    }

    fn max_step(&self) -> f64 {
        self.next_step
    }

    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        self.advance_at_most(dt).map_err(|e| StepError {
            message: e.to_string(),
        })
    }

    fn channels(&self) -> Vec<Channel> {
        let n = self.cables.len();
        let ch = Channel::new;
        vec![
            ch("body/position", "m", 1, "body position along +x"),
            ch("body/velocity", "m/s", 1, "body velocity along +x"),
            ch(
                "body/acceleration",
                "m/s^2",
                1,
                "body acceleration (difference over the last step)",
            ),
            ch(
                "body/thrust",
                "N",
                1,
                "jet + over-pressure + column reaction + backflow thrust",
            ),
            ch("body/drag", "N", 1, "hydrodynamic drag ½ ρ Cd A_ref U|U|"),
            ch(
                "body/jet_thrust",
                "N",
                1,
                "jet momentum flux ρ Q⁺ Q_n / A_n",
            ),
            ch(
                "body/overpressure_thrust",
                "N",
                1,
                "exit over-pressure thrust A_n p_o",
            ),
            ch(
                "body/column_reaction",
                "N",
                1,
                "nozzle-column reaction ρ L_col dQ_n/dt",
            ),
            ch(
                "body/ram_drag",
                "N",
                1,
                "ram drag of ingested water ρ (Q_v⁺ + Q_n⁻) U",
            ),
            ch(
                "chamber/volume",
                "m^3",
                1,
                "chamber water V_c0,body + (V_c − w A₀)",
            ),
            ch(
                "chamber/pressure",
                "Pa",
                1,
                "chamber gauge pressure p_c (multiplier of the volume constraint)",
            ),
            ch(
                "chamber/expelled_volume",
                "m^3",
                1,
                "w A₀ − w A(q): volume squeezed out of the slice",
            ),
            ch(
                "nozzle/velocity",
                "m/s",
                1,
                "mean nozzle velocity Q_n/A_n (+ out)",
            ),
            ch(
                "nozzle/flow_rate",
                "m^3/s",
                1,
                "nozzle volume flow Q_n (+ out, − backflow)",
            ),
            ch(
                "nozzle/overpressure",
                "Pa",
                1,
                "exit over-pressure p_o of the forming vortex ring",
            ),
            ch(
                "nozzle/formation_time",
                "1",
                1,
                "formation time t* = (S − S_start)/D of the pulse",
            ),
            ch(
                "valve/opening",
                "1",
                1,
                "valve opening y (0 closed, 1 full)",
            ),
            ch(
                "valve/flow_rate",
                "m^3/s",
                1,
                "valve volume flow Q_v (+ in)",
            ),
            ch(
                "cables/contraction",
                "m",
                1,
                "rod contraction c = 2 l |sin(α/2)|",
            ),
            ch("cables/tension", "N", n, "cable tension T_i (0 when slack)"),
            Channel::flags("cables/taut", n, "cable in the taut (active) set"),
            ch(
                "rod/angle",
                "rad",
                1,
                "rod angle α (prescribed, with spin-up)",
            ),
            ch(
                "rod/angular_velocity",
                "rad/s",
                1,
                "rod angular velocity w (1 − e^(−t/t_s))",
            ),
            ch(
                "rod/torque",
                "N m",
                1,
                "load torque of the cables Σ T_i dc/dα",
            ),
            ch(
                "energy/kinetic",
                "J",
                1,
                "wall kinetic ½ q̇ᵀ M q̇ + nozzle column ½ I Q_n²",
            ),
            ch("energy/elastic", "J", 1, "wall elastic energy Σ Π_e"),
            ch(
                "energy/dissipated",
                "J",
                1,
                "∫ wall Kelvin-Voigt + nozzle and valve losses dt + cable impact losses",
            ),
            ch("energy/jet", "J", 1, "∫ kinetic-energy flux of the jet dt"),
            ch("energy/motor_work", "J", 1, "∫ Σ T_i dc/dt dt"),
            ch(
                "energy/balance_error",
                "1",
                1,
                "relative energy balance error (body frame)",
            ),
            ch(
                "energy/frame_work",
                "J",
                1,
                "∫ ρ L_col (dU/dt) Q_n dt: the body frame's inertial force on the column",
            ),
            ch(
                "energy/kinetic_ground",
                "J",
                1,
                "wall ½ q̇ᵀ M q̇ + ½ I Q_n² − ρ L_col Q_n U + ½ m_tot U² (ground frame)",
            ),
            ch(
                "energy/body_kinetic",
                "J",
                1,
                "½ (M + ρ V_b + m_a) U²: body, chamber water, added mass",
            ),
            ch(
                "energy/jet_ground",
                "J",
                1,
                "∫ kinetic-energy flux of the jet in the ground frame dt",
            ),
            ch("energy/drag_work", "J", 1, "∫ D U dt"),
            ch(
                "energy/ram_dissipated",
                "J",
                1,
                "∫ ½ ρ (Q_v⁺ + Q_n⁻) U² dt: ingested water brought to U",
            ),
            ch(
                "energy/leakage",
                "J",
                1,
                "∫ ½ ρ Q_v⁻ U² dt: kinetic energy of the valve leakage",
            ),
            ch(
                "energy/added_mass_variation",
                "J",
                1,
                "∫ (−U F_var − ½ (dm_a/dt) U²) dt",
            ),
            ch(
                "energy/overpressure_work",
                "J",
                1,
                "∫ U A_n p_o dt: work of the over-pressure thrust (an input)",
            ),
            ch(
                "energy/backflow_work",
                "J",
                1,
                "∫ U T_back dt: work of the backflow-recovery force (an input)",
            ),
            ch(
                "energy/balance_error_ground",
                "1",
                1,
                "relative energy balance error (ground frame)",
            ),
            ch(
                "contact/force",
                "N",
                1,
                "sum of the contact forces on the slice (core and wall on wall)",
            ),
            ch(
                "contact/active_pairs",
                "1",
                1,
                "number of active contact pairs",
            ),
            ch(
                "contact/work",
                "J",
                1,
                "∫ Σ λ ∇g · q̇ dt: work of the contact forces on the wall (0 for a rigid \
                 contact; not in the balances, which it therefore burdens)",
            ),
        ]
    }

    fn record_into(&self, out: &mut Vec<f64>) {
        let d = &self.last;
        let f = &d.forces;
        let e = &self.state.energy;
        let qn = self.fluid(fi::NOZZLE_FLOW);
        let v = self.fluid(fi::VOLUME);
        out.extend_from_slice(&[
            self.fluid(fi::POSITION),
            self.fluid(fi::VELOCITY),
            d.acceleration,
            f.jet_thrust + f.overpressure_thrust + f.column_reaction + f.backflow_thrust,
            f.drag,
            f.jet_thrust,
            f.overpressure_thrust,
            f.column_reaction,
            f.ram_drag,
            v + self.body_volume_offset,
            self.fluid(fi::PRESSURE),
            self.reference_volume - v,
            self.nozzle.velocity(qn),
            qn,
            self.fluid(fi::OVERPRESSURE),
            d.formation_time,
            self.fluid(fi::OPENING),
            self.fluid(fi::VALVE_FLOW),
            d.contraction,
        ]);
        out.extend_from_slice(self.tensions());
        out.extend(self.state.taut.iter().map(|&t| if t { 1.0 } else { 0.0 }));
        out.extend_from_slice(&[
            d.rod_angle,
            self.rod_now().1,
            d.rod_torque,
            d.wall_kinetic + d.column_kinetic,
            d.elastic,
            e.dissipated(),
            e.jet_energy,
            e.motor_work,
            d.relative_energy_balance_error,
            e.frame_work,
            d.wall_kinetic + d.column_kinetic + d.column_cross_kinetic + d.body_kinetic,
            d.body_kinetic,
            e.jet_energy_ground,
            e.drag_work,
            e.ram_dissipated,
            e.leakage_energy,
            e.added_mass_variation_energy,
            e.overpressure_work,
            e.backflow_work,
            d.relative_energy_balance_error_ground,
        ]);
        let forces = &self.state.unknowns[self.dofs.contacts.clone()];
        let active = &self.state.contact.active;
        let (total, count) = forces
            .iter()
            .zip(active)
            .filter(|(_, &a)| a)
            .fold((0.0, 0.0), |(t, c), (f, _)| (t + f, c + 1.0));
        out.extend_from_slice(&[total, count, e.contact_work]);
    }

    fn step_record(&self) -> StepRecord {
        let f = &self.last.forces;
        StepRecord {
            time: self.state.time,
            position: self.fluid(fi::POSITION),
            velocity: self.fluid(fi::VELOCITY),
            thrust: f.jet_thrust + f.overpressure_thrust + f.column_reaction + f.backflow_thrust,
            expelled_volume: self.reference_volume - self.fluid(fi::VOLUME),
            nozzle_flow_rate: self.fluid(fi::NOZZLE_FLOW),
            inflow_rate: self.fluid(fi::VALVE_FLOW),
        }
    }

    fn outline_into(&self, out: &mut Vec<[f64; 2]>) {
        out.clear();
        out.extend(self.inner_outline());
    }

    fn stage_times(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("assembly", self.info.assembly_s),
            ("factorisation", self.info.factorisation_s),
            ("solve", self.info.solve_s),
        ]
    }

    fn checkpoint(&self) -> Option<&dyn crate::output::Checkpoint> {
        Some(self)
    }

    fn checkpoint_mut(&mut self) -> Option<&mut dyn crate::output::Checkpoint> {
        Some(self)
    }

    fn solver_counts(&self) -> Vec<(&'static str, u64)> {
        let i = &self.info;
        let located = |of: fn(&EventKind) -> bool| {
            self.events.iter().filter(|(_, kind)| of(kind)).count() as u64
        };
        vec![
            ("accepted_steps", i.steps as u64),
            ("newton_iterations", i.newton_iterations as u64),
            ("factorisations", i.factorisations as u64),
            ("rejected_steps", i.rejected_steps as u64),
            ("cut_steps", i.cut_steps as u64),
            ("full_newton_retries", i.full_newton_retries as u64),
            ("in_step_restarts", i.in_step_restarts as u64),
            ("penetration_retakes", i.penetration_retakes as u64),
            ("active_set_changes", i.active_set_changes as u64),
            (
                "cable_events",
                located(|k| matches!(k, EventKind::CableSlack(_) | EventKind::CableTaut(_))),
            ),
            (
                "valve_events",
                located(|k| matches!(k, EventKind::ValveCracking | EventKind::ValveFullOpen)),
            ),
            (
                "flow_reversal_events",
                located(|k| *k == EventKind::FlowReversal),
            ),
            ("rod_turn_events", located(|k| *k == EventKind::RodTurn)),
            (
                "contact_events",
                located(|k| matches!(k, EventKind::ContactTouch(_) | EventKind::ContactRelease(_))),
            ),
            ("contact_touches", i.contact_touches as u64),
            ("contact_rebuilds", i.contact_rebuilds as u64),
        ]
    }
}
