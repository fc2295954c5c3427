//! The coupled model's energy ledger terms and diagnostics: the impact loss of a re-engaging
//! cable, the powers (motor, wall viscosity, fluid dissipation, jet energy flux), the wall's
//! energies, and the per-step mass and energy balances (docs/physics.md §6.5).

use super::fluid_index as fi;
use super::kernels::{FluidBodyKernel, Rate};
use super::model::{CoupledError, CoupledModel};
use super::state::StepDiagnostics;
use super::step::StepContext;
use crate::assembly::{assemble_residual_into, total_energy, KernelError};
use crate::cables::rod;
use crate::cables::CableMode;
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

    /// [motor, wall viscous, fluid dissipation, jet energy flux] powers (W) at the new level.
    pub(super) fn powers(&self, ctx: &StepContext) -> Result<[f64; 4], CoupledError> {
        let q = &self.state.unknowns[self.dofs.wall.clone()];
        let v = &self.state.wall_velocity;
        let c_rate = self.contraction_at(&self.state.unknowns, self.state.time).1;
        let motor: f64 = self.tensions().iter().map(|t| t * c_rate).sum();
        let viscous = WallKernel {
            ring: &self.ring,
            viscous: Some(ViscousVelocity {
                velocity_offset: v.clone(),
                state_offset: q.to_vec(),
                rate: 0.0,
            }),
        };
        let n = q.len();
        let mut total = vec![0.0; n];
        let mut elastic = vec![0.0; n];
        let kernel_error = |e: KernelError| CoupledError::Invalid(format!("energy: {e}"));
        assemble_residual_into(&[&viscous], q, &mut total).map_err(kernel_error)?;
        assemble_residual_into(&[&WallKernel::elastic(&self.ring)], q, &mut elastic)
            .map_err(kernel_error)?;
        let wall: f64 = (0..n).map(|i| (total[i] - elastic[i]) * v[i]).sum();
        let (jet, nozzle_loss) = self.nozzle.loss_power(self.fluid(fi::NOZZLE_FLOW));
        let valve_loss = self
            .valve
            .dissipation(self.fluid(fi::OPENING), self.fluid(fi::PRESSURE));
        let _ = ctx;
        Ok([motor, wall, nozzle_loss + valve_loss, jet])
    }

    pub(super) fn wall_energies(&self, x: &[f64], v: &[f64]) -> Result<(f64, f64), CoupledError> {
        let mut kinetic = 0.5
            * v.iter()
                .zip(&self.masses)
                .map(|(v, m)| m * v * v)
                .sum::<f64>();
        if let Some(a) = &self.added_mass {
            kinetic += a.kinetic_energy(v);
        }
        let elastic = total_energy(
            &[&WallKernel::elastic(&self.ring)],
            &x[self.dofs.wall.clone()],
        )
        .map_err(|e| CoupledError::Invalid(format!("elastic energy: {e}")))?;
        Ok((kinetic, elastic))
    }

    pub(super) fn diagnostics(
        &self,
        newton_iterations: usize,
    ) -> Result<StepDiagnostics, CoupledError> {
        let s = &self.state;
        let (wall_kinetic, elastic) = self.wall_energies(&s.unknowns, &s.wall_velocity)?;
        let qn = self.fluid(fi::NOZZLE_FLOW);
        let column_kinetic = 0.5 * self.nozzle.inertance() * qn * qn;
        let e = &s.energy;
        let stored = wall_kinetic + elastic + column_kinetic - e.initial_energy;
        let energy_balance = e.motor_work
            - stored
            - e.wall_dissipated
            - e.fluid_dissipated
            - e.impact_dissipated
            - e.jet_energy;
        let scale = e.motor_work.abs().max(stored.abs());
        let (alpha, _) = self.rod_now();
        let slope = rod::contraction_slope(self.params.rod.length, alpha);
        let rates: [Rate; fi::COUNT] = std::array::from_fn(|k| Rate {
            start: 0.0,
            history: self.rates[k],
        });
        let fluid = FluidBodyKernel {
            dofs: &self.dofs,
            nozzle: &self.nozzle,
            valve: &self.valve,
            vortex: &self.vortex,
            body: &self.body,
            pulse: s.pulse,
            rate_factor: 0.0,
            rates,
            body_volume_offset: self.body_volume_offset,
        };
        let local = &s.unknowns[self.dofs.fluid.clone()];
        let forces = self.body.forces(&fluid.body_inputs(local));
        let area_volume =
            self.params.ring.width * inner_area(&self.ring, &s.unknowns[self.dofs.wall.clone()]);
        let v = self.fluid(fi::VOLUME);
        let mass_balance_residual = ((v - self.reference_volume)
            - (self.fluid(fi::VALVE_VOLUME) - self.fluid(fi::NOZZLE_VOLUME)))
        .abs()
            + (v - area_volume).abs();
        Ok(StepDiagnostics {
            rod_angle: alpha,
            contraction: self.contraction_at(&s.unknowns, s.time).0,
            rod_torque: self.tensions().iter().map(|t| t * slope).sum(),
            forces,
            acceleration: rates[fi::VELOCITY].history,
            wall_kinetic,
            elastic,
            column_kinetic,
            energy_balance,
            relative_energy_balance_error: if scale > 0.0 {
                energy_balance.abs() / scale
            } else {
                0.0
            },
            mass_balance_residual,
            formation_time: self.vortex.formation_time(self.fluid(fi::STROKE), &s.pulse),
            newton_iterations,
        })
    }
}
