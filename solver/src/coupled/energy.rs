//! The coupled model's energy ledger terms and diagnostics: the impact loss of a re-engaging
//! cable, the powers, the wall's and the body's energies, and the per-step mass and energy
//! balances, in the body frame and in the ground frame (docs/physics.md §6.5).
//!
//! Body frame (the wall equation dotted with q̇ plus the fluid rows times their flows):
//!
//! ```text
//! W_motor + W_frame = Δ(½q̇ᵀMq̇ + Π + ½IQ_n²) + D_wall + D_fluid + D_impact + E_jet
//! W_frame = ∫ ρL_col (dU/dt) Q_n dt       (the accelerating frame's force on the column)
//! ```
//!
//! Ground frame: the body frame's balance plus U times the body row. The column reaction's
//! power U ρL_col dQ_n/dt and W_frame make d/dt(ρL_col Q_n U); the chamber water's and the
//! added mass's changing mass and the ram drag split into kinetic energy carried in or out
//! and dissipation:
//!
//! ```text
//! W_motor + W_o + W_back = ΔE_ground + D_wall + D_fluid + D_impact + E_jet,ground
//!                          + W_drag + D_ram + E_leak + E_am
//! E_ground = ½q̇ᵀMq̇ + Π + ½IQ_n² − ρL_col Q_n U + ½ m_tot U²,  m_tot = M + ρV_b + m_a
//! E_jet,ground = ∫ (exit_loss ½ρu²Q⁺ − U T_jet + ½ρQ⁺U²) dt     (= ½ρQ(u − U)², outflow)
//! W_drag = ∫ D U dt,   D_ram = ∫ ½ρ(Q_v⁺ + Q⁻)U² dt,   E_leak = ∫ ½ρ(Q_v⁺ − Q_v)U² dt
//! E_am = ∫ (−U F_var − ½ ṁ_a U²) dt,  W_o = ∫ U A_n p_o dt,  W_back = ∫ U T_back dt
//! ```
//!
//! Every integral is trapezoidal over the accepted steps; both balances close to the time
//! discretisation's error when every term is right.

use super::fluid_index as fi;
use super::kernels::{FluidBodyKernel, Rate};
use super::model::{CoupledError, CoupledModel};
use super::state::{LedgerPowers, StepDiagnostics};
use super::step::StepContext;
use crate::assembly::{total_energy, KernelError};
use crate::body::{BodyForces, BodyInputs};
use crate::cables::rod;
use crate::cables::CableMode;
use crate::common::smooth_positive_part;
use crate::structure::beam::ViscousVelocity;
use crate::structure::contact;
use crate::structure::{inner_area, WallKernel};

impl CoupledModel {
    /// Kinetic energy lost (J) by the cables that are slack now and taut at the end of the
    /// step to `x` (context `ctx`): Σ ½ m ġ² over those closing their gap (ġ < 0), with m the
    /// attachment node's lumped mass and ġ = −dc/dt − e·v the gap rate with the node's
    /// velocity v now (before the impact) and the rod's dc/dt at the step's end (after a rod
    /// turn, which is where the cables re-engage); e is the unit vector from the fairlead to
    /// the node. With lumped masses the plastic impulse stops the node alone, so this is the
    /// loss of the discrete system as h → 0 (docs/physics.md §6.8). With the water's added
    /// mass the impulses move the whole wall, and the loss is ½ ġᵀ G⁻¹ ġ with the mobility G.
    pub(super) fn impact_loss(&self, x: &[f64], ctx: &StepContext) -> f64 {
        let s = &self.state;
        let contraction_rate = self.contraction_at(x, ctx.time).1;
        // (attachment node, unit vector e, gap rate ġ) of every cable that closes its gap.
        let mut closing = Vec::new();
        for (i, mode) in ctx.modes.iter().enumerate() {
            if s.taut[i] || *mode != CableMode::Taut {
                continue;
            }
            let node = self.cables[i].attachment_node;
            let x = self.ring.node_position(&s.unknowns, node);
            let o = self.cables[i].fairlead;
            let d = (x[0] - o[0]).hypot(x[1] - o[1]);
            let v = [s.wall_velocity[3 * node], s.wall_velocity[3 * node + 1]];
            let along = ((x[0] - o[0]) * v[0] + (x[1] - o[1]) * v[1]) / d;
            let gap_rate = -contraction_rate - along;
            if gap_rate < 0.0 {
                closing.push((node, [(x[0] - o[0]) / d, (x[1] - o[1]) / d], gap_rate));
            }
        }
        self.cable_impact_loss(&closing) + self.contact_impact_loss(ctx)
    }

    /// The impact loss of the cables in `closing` (node, unit vector, gap rate).
    fn cable_impact_loss(&self, closing: &[(usize, [f64; 2], f64)]) -> f64 {
        let Some(added_mass) = &self.added_mass else {
            return closing
                .iter()
                .map(|&(node, _, g)| 0.5 * self.masses[3 * node] * g * g)
                .sum();
        };
        if closing.is_empty() {
            return 0.0;
        }
        // With the water's added mass the impulses move the whole wall: the plastic impact
        // that zeroes the gap rates ġ loses ½ ġᵀ G⁻¹ ġ, G = E (M + M_a)⁻¹ Eᵀ the mobility.
        let loads: Vec<(usize, [f64; 2])> = closing.iter().map(|&(n, e, _)| (n, e)).collect();
        let g = added_mass.mobility(&self.masses, &loads);
        let rates = nalgebra::DVector::from_iterator(closing.len(), closing.iter().map(|c| c.2));
        match g.cholesky() {
            Some(chol) => 0.5 * rates.dot(&chol.solve(&rates)),
            // Two cables on one node (a singular G): the single-cable losses bound it.
            None => closing
                .iter()
                .zip(&loads)
                .map(|(&(_, _, gr), &load)| {
                    0.5 * gr * gr / added_mass.mobility(&self.masses, &[load])[(0, 0)]
                })
                .fold(0.0, f64::max),
        }
    }

    /// The impact loss of the contacts that close over the step: ġ = ∇g · v before the impact,
    /// effective mass 1/m = Σ_a ∇_a g · M_a⁻¹ ∇_a g over the nodes the gap involves, with the
    /// lumped M (the water's added mass is not in this estimate; docs/physics.md §4.10).
    fn contact_impact_loss(&self, ctx: &StepContext) -> f64 {
        let s = &self.state;
        let q = &s.unknowns[self.dofs.wall.clone()];
        let mut loss = 0.0;
        for (k, pair) in s.contact.pairs.iter().enumerate() {
            if s.contact.active[k] || !ctx.contact_active[k] {
                continue;
            }
            let mut rate = 0.0;
            let mut compliance = 0.0;
            for (node, g) in contact::gap_gradient(&self.ring, &self.params.contact, q, pair) {
                for (a, ga) in g.iter().enumerate() {
                    rate += ga * s.wall_velocity[3 * node + a];
                    compliance += ga * ga / self.masses[3 * node + a];
                }
            }
            if rate < 0.0 && compliance > 0.0 {
                loss += 0.5 * rate * rate / compliance;
            }
        }
        loss
    }

    /// The impact loss (J) of the backward-Euler step from the current level to `x` (wall
    /// velocity `v`) across a velocity jump: (body frame, what the ground frame adds).
    ///
    /// Carnot's theorem: a perfectly plastic impact (a cable that goes taut, a contact that
    /// closes, each with a non-zero closing speed) loses the kinetic energy of the velocity
    /// change, ½ Δẋᵀ 𝕄 Δẋ. Backward Euler dissipates exactly that over its step,
    /// ẋ_{n+1}ᵀ𝕄(ẋ_{n+1} − ẋ_n) = Δ(½ẋᵀ𝕄ẋ) + ½ Δẋᵀ𝕄Δẋ, with the impulsive forces' work
    /// taken at the step's end (the rectangle rule the ledger uses on backward-Euler
    /// steps), so that the booked loss is the scheme's own, and the physical one as h → 0.
    /// 𝕄 is the wall's lumped mass with the water's added mass, the column's inertance I
    /// and, in the ground frame, the body's m_tot and the column's cross term −ρL_col:
    /// body frame ½ Δvᵀ(M + M_a)Δv + ½ I ΔQ_n², ground frame adds ½ m_tot ΔU² − ρ L_col ΔQ_n ΔU.
    pub(super) fn jump_loss(&self, x: &[f64], v: &[f64]) -> (f64, f64) {
        let s = &self.state;
        let dv: Vec<f64> = v.iter().zip(&s.wall_velocity).map(|(a, b)| a - b).collect();
        let mut body = 0.5
            * dv.iter()
                .zip(&self.masses)
                .map(|(d, m)| m * d * d)
                .sum::<f64>();
        if let Some(a) = &self.added_mass {
            body += a.kinetic_energy(&dv);
        }
        let (qn, u) = (
            self.dofs.fluid_dof(fi::NOZZLE_FLOW),
            self.dofs.fluid_dof(fi::VELOCITY),
        );
        let dq = x[qn] - s.unknowns[qn];
        let du = x[u] - s.unknowns[u];
        body += 0.5 * self.nozzle.inertance() * dq * dq;
        let (_, forces) = self.body_now();
        let ground = 0.5 * forces.total_mass * du * du - self.body.column_inertia() * dq * du;
        (body, ground)
    }

    /// The fluid-body kernel at the current level (rates from the last accepted step), for
    /// the body's inputs and forces.
    fn fluid_kernel_now(&self) -> FluidBodyKernel<'_> {
        let rates: [Rate; fi::COUNT] = std::array::from_fn(|k| Rate {
            start: 0.0,
            history: self.rates[k],
        });
        FluidBodyKernel {
            dofs: &self.dofs,
            nozzle: &self.nozzle,
            valve: &self.valve,
            vortex: &self.vortex,
            body: &self.body,
            pulse: self.state.pulse,
            rate_factor: 0.0,
            rates,
            body_volume_offset: self.body_volume_offset,
        }
    }

    /// The body's inputs and forces at the current level.
    pub(super) fn body_now(&self) -> (BodyInputs, BodyForces) {
        let local = &self.state.unknowns[self.dofs.fluid.clone()];
        let inputs = self.fluid_kernel_now().body_inputs(local);
        (inputs, self.body.forces(&inputs))
    }

    /// The ground frame's extra kinetic energy ½ m_tot U² and −ρ L_col Q_n U (J) now.
    pub(super) fn ground_kinetic(&self) -> (f64, f64) {
        let (inputs, forces) = self.body_now();
        let u = inputs.velocity;
        (
            0.5 * forces.total_mass * u * u,
            -self.body.column_inertia() * inputs.nozzle_flow * u,
        )
    }

    /// The ledger's powers (W) at the new level (docs/physics.md §6.5).
    /// With the wall's elastic energy at the level (J), from the same pass over the elements
    /// (for [`Self::diagnostics`]).
    pub(super) fn powers(&self, ctx: &StepContext) -> Result<(LedgerPowers, f64), CoupledError> {
        let q = &self.state.unknowns[self.dofs.wall.clone()];
        let v = &self.state.wall_velocity;
        let c_rate = self.contraction_at(&self.state.unknowns, self.state.time).1;
        let motor: f64 = self.tensions().iter().map(|t| t * c_rate).sum();
        let viscous = WallKernel {
            ring: &self.ring,
            viscous: Some(std::borrow::Cow::Owned(ViscousVelocity {
                velocity_offset: v.clone(),
                state_offset: q.to_vec(),
                rate: 0.0,
            })),
        };
        let n = q.len();
        let mut total = vec![0.0; n];
        let mut elastic = vec![0.0; n];
        // Both force vectors and the elastic energy from one pass (bitwise the two residual
        // passes of the kernels and `total_energy`).
        let elastic_energy = viscous
            .elastic_and_total_forces_into(q, &mut elastic, &mut total)
            .map_err(|e: KernelError| CoupledError::Invalid(format!("energy: {e}")))?;
        let wall: f64 = (0..n).map(|i| (total[i] - elastic[i]) * v[i]).sum();
        let qn = self.fluid(fi::NOZZLE_FLOW);
        let (jet, nozzle_loss) = self.nozzle.loss_power(qn);
        let valve_loss = self
            .valve
            .dissipation(self.fluid(fi::OPENING), self.fluid(fi::PRESSURE));
        let _ = ctx;
        // The contact forces' power on the wall, Σ λ_k ∇g_k · q̇ over the step's active pairs
        // with their held geometry (EnergyLedger::contact_work).
        let forces = &self.state.unknowns[self.dofs.contacts.clone()];
        let mut contact_power = 0.0;
        for (k, pair) in self.state.contact.pairs.iter().enumerate() {
            if !self.state.contact.active[k] {
                continue;
            }
            for (node, g) in contact::gap_gradient(&self.ring, &self.params.contact, q, pair) {
                contact_power += forces[k] * (0..3).map(|a| g[a] * v[3 * node + a]).sum::<f64>();
            }
        }

        // Ground frame: U times the body row, term by term (docs/physics.md §6.5). The flows'
        // positive parts are the body's own (same regularisation), so Q⁺ − Q⁻ = Q exactly.
        let (inputs, f) = self.body_now();
        let (u, rho) = (inputs.velocity, self.params.water.density);
        let eps = self.body.params().flow_regularisation;
        let q_out = smooth_positive_part(qn, eps).0;
        let q_back = smooth_positive_part(-qn, eps).0;
        let q_valve_in = smooth_positive_part(inputs.valve_flow, eps).0;
        let q_valve_out = q_valve_in - inputs.valve_flow;
        let half_u2 = 0.5 * rho * u * u;
        let added_mass_rate = self.body.added_mass_coefficient() * rho * inputs.chamber_volume_rate;
        let powers = LedgerPowers {
            motor,
            contact: contact_power,
            wall_viscous: wall,
            fluid_dissipation: nozzle_loss + valve_loss,
            jet,
            frame: self.body.column_inertia() * inputs.acceleration * qn,
            // p_e = 0: the coupled model's nozzle exit is ambient (kernels::FluidBodyKernel).
            overpressure: u * f.overpressure_thrust,
            backflow_thrust: u * f.backflow_thrust,
            drag: u * f.drag,
            ram: half_u2 * (q_valve_in + q_back),
            leakage: half_u2 * q_valve_out,
            added_mass_variation: -u * f.added_mass_variation - 0.5 * added_mass_rate * u * u,
            jet_ground: jet - u * f.jet_thrust + half_u2 * q_out,
        };
        Ok((powers, elastic_energy))
    }

    /// The wall's kinetic energy (with the added mass) and its elastic energy at (x, v) (J).
    pub(super) fn wall_energies(&self, x: &[f64], v: &[f64]) -> Result<(f64, f64), CoupledError> {
        let elastic = total_energy(
            &[&WallKernel::elastic(&self.ring)],
            &x[self.dofs.wall.clone()],
        )
        .map_err(|e| CoupledError::Invalid(format!("elastic energy: {e}")))?;
        Ok((self.wall_kinetic(v), elastic))
    }

    fn wall_kinetic(&self, v: &[f64]) -> f64 {
        let mut kinetic = 0.5
            * v.iter()
                .zip(&self.masses)
                .map(|(v, m)| m * v * v)
                .sum::<f64>();
        if let Some(a) = &self.added_mass {
            kinetic += a.kinetic_energy(v);
        }
        kinetic
    }

    pub(super) fn diagnostics(
        &self,
        newton_iterations: usize,
    ) -> Result<StepDiagnostics, CoupledError> {
        let (_, elastic) = self.wall_energies(&self.state.unknowns, &self.state.wall_velocity)?;
        self.diagnostics_with_elastic(newton_iterations, elastic)
    }

    /// [`Self::diagnostics`] with the wall's elastic energy at the current level already
    /// evaluated (the accepted step has it from [`Self::powers`]).
    pub(super) fn diagnostics_with_elastic(
        &self,
        newton_iterations: usize,
        elastic: f64,
    ) -> Result<StepDiagnostics, CoupledError> {
        let s = &self.state;
        let wall_kinetic = self.wall_kinetic(&s.wall_velocity);
        let qn = self.fluid(fi::NOZZLE_FLOW);
        let column_kinetic = 0.5 * self.nozzle.inertance() * qn * qn;
        let e = &s.energy;
        let stored = wall_kinetic + elastic + column_kinetic - e.initial_energy;
        let energy_balance = e.motor_work + e.frame_work - stored - e.dissipated() - e.jet_energy;
        let scale = (e.motor_work.abs() + e.frame_work.abs()).max(stored.abs());
        let (body_kinetic, column_cross_kinetic) = self.ground_kinetic();
        let stored_ground = stored + body_kinetic + column_cross_kinetic - e.initial_ground_energy;
        let inputs_ground = e.motor_work + e.overpressure_work + e.backflow_work;
        let energy_balance_ground = inputs_ground
            - stored_ground
            - e.dissipated()
            - e.jet_energy_ground
            - e.ground_losses();
        let scale_ground = (e.motor_work.abs() + e.overpressure_work.abs() + e.backflow_work.abs())
            .max(stored_ground.abs());
        let relative = |balance: f64, scale: f64| {
            if scale > 0.0 {
                balance.abs() / scale
            } else {
                0.0
            }
        };
        let (alpha, _) = self.rod_now();
        let slope = rod::contraction_slope(self.params.rod.length, alpha);
        let (inputs, forces) = self.body_now();
        let area_volume =
            self.params.ring.width * inner_area(&self.ring, &s.unknowns[self.dofs.wall.clone()]);
        let v = self.fluid(fi::VOLUME);
        let mass_balance_residual = ((v - self.reference_volume)
            - (self.fluid(fi::VALVE_VOLUME) - self.fluid(fi::NOZZLE_VOLUME)))
        .abs();
        let volume_constraint_residual = (v - area_volume).abs();
        Ok(StepDiagnostics {
            rod_angle: alpha,
            contraction: self.contraction_at(&s.unknowns, s.time).0,
            rod_torque: self.tensions().iter().map(|t| t * slope).sum(),
            forces,
            acceleration: inputs.acceleration,
            wall_kinetic,
            elastic,
            column_kinetic,
            body_kinetic,
            column_cross_kinetic,
            energy_balance,
            relative_energy_balance_error: relative(energy_balance, scale),
            energy_balance_ground,
            relative_energy_balance_error_ground: relative(energy_balance_ground, scale_ground),
            mass_balance_residual,
            volume_constraint_residual,
            formation_time: self.vortex.formation_time(self.fluid(fi::STROKE), &s.pulse),
            newton_iterations,
        })
    }
}
