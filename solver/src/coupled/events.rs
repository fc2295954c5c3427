//! Event location: steps end where a switch of the model happens.
//!
//! The model has switches that a fixed step would otherwise step over: a cable goes slack
//! (its tension T_i reaches zero) or taut again (its gap d reaches zero), the valve starts to
//! open or saturates (Δp = p_amb − p_c crosses the cracking or the full-open pressure, the two
//! corners of its opening law), the nozzle flow reverses (Q_n = 0, where the loss law changes
//! branch), and the prescribed or motor-driven rod passes α = 2πk, where the contraction
//! c = 2 l |sin(α/2)| turns round with a jump in dc/dt. Each is the sign change of an event
//! function g(x) that is positive on one side.
//!
//! A step from x_n to x_{n+1} is first solved with the cable set it starts with. When some g
//! changes sign over it (and did not start at its zero), the step is shortened to the earliest
//! such zero by the Illinois variant of regula falsi on the step length, each trial a full
//! Newton solve of the shortened step, until |g| ≤ its tolerance or the bracket is 10⁻⁶ h.
//! The step then ends at the event; the cable active set (and the smooth regularisations of
//! the valve and the nozzle) take the new branch in the next step, whose g starts at zero.
//!
//! A cable that goes taut stops its attachment node, a plastic impact whose kinetic-energy
//! loss the ledger books (`CoupledModel::jump_loss`); the node's velocity jumps, so the
//! multistep history is not smooth across it, and BDF2 restarts there with two backward-Euler
//! steps (`state::Restart`).

use super::model::CoupledModel;
use super::state::EventKind;
use super::step::StepContext;
use crate::cables::{CableKernel, CableMode};
use crate::coupled::fluid_index as fi;
use crate::structure::contact;

/// Regula-falsi trials per located event.
const MAX_TRIALS: usize = 6;

/// One event function: kind, value, tolerance.
type EventValue = (EventKind, f64, f64);

impl CoupledModel {
    /// The event functions at `x` (time `time`, cable set `modes`), each positive on the side
    /// the step starts on when the cable set is `modes`.
    pub(super) fn event_functions(
        &self,
        x: &[f64],
        time: f64,
        modes: &[CableMode],
        contact_active: &[bool],
    ) -> Vec<EventValue> {
        let (angle, _) = self.rod_at(x, time);
        let kernel = CableKernel {
            cables: &self.cables,
            contraction: self.contraction_at(x, time).0,
            modes: Vec::new(),
            tension_offset: self.dofs.cables.start,
        };
        let r_m = self.params.ring.outer_radius - 0.5 * self.params.ring.thickness;
        let mut g = Vec::with_capacity(modes.len() + 4);
        for (i, mode) in modes.iter().enumerate() {
            let dof = self.dofs.cables.start + i;
            g.push(match mode {
                CableMode::Taut => (EventKind::CableSlack(i), x[dof], 1e-8 * self.scales[dof]),
                CableMode::Slack => {
                    let node = self.cables[i].attachment_node;
                    let gap = kernel.gap(i, self.ring.node_position(x, node));
                    (EventKind::CableTaut(i), gap, 1e-8 * r_m)
                }
                // A prescribed tension has no switch.
                CableMode::PrescribedTension(_) => continue,
            });
        }
        let pressure = self.dofs.fluid_dof(fi::PRESSURE);
        let vp = self.valve.params();
        let dp = vp.ambient_pressure - x[pressure];
        let p_tol = 1e-8 * self.scales[pressure];
        g.push((EventKind::ValveCracking, dp - vp.cracking_pressure, p_tol));
        g.push((EventKind::ValveFullOpen, dp - vp.full_open_pressure, p_tol));
        let flow = self.dofs.fluid_dof(fi::NOZZLE_FLOW);
        g.push((EventKind::FlowReversal, x[flow], 1e-8 * self.scales[flow]));
        if self.params.rod.release_time.is_none() || self.params.motor.is_some() {
            g.push((EventKind::RodTurn, (0.5 * angle).sin(), 1e-12));
        }
        // Contacts: an active pair releases when its force reaches zero, an inactive one
        // touches when its gap (held geometry) does.
        let q = &x[self.dofs.wall.clone()];
        let h = self.params.ring.thickness;
        for (k, pair) in self.state.contact.pairs.iter().enumerate() {
            g.push(if contact_active[k] {
                let dof = self.dofs.contacts.start + k;
                (EventKind::ContactRelease(pair.node), x[dof], 1e-8)
            } else {
                let gap = contact::gap(&self.ring, &self.params.contact, q, pair);
                (EventKind::ContactTouch(pair.node), gap, 1e-6 * h)
            });
        }
        g
    }

    /// The earliest event over a step: its index in the event list and the fraction θ of the
    /// step at which the linear interpolation of g crosses zero.
    fn earliest_event(start: &[EventValue], end: &[EventValue]) -> Option<(usize, f64)> {
        let mut earliest: Option<(usize, f64)> = None;
        for (k, (&(_, g0, tol), &(_, g1, _))) in start.iter().zip(end).enumerate() {
            if g0.abs() > tol && g0.signum() != g1.signum() && g1 != 0.0 {
                let theta = g0 / (g0 - g1);
                if earliest.is_none_or(|(_, t)| theta < t) {
                    earliest = Some((k, theta));
                }
            }
        }
        earliest
    }

    /// Shortens the step of length `h` whose solution with the starting cable set is `x` so
    /// that it ends at the earliest event inside it (module docs). Returns the solution, its
    /// context, the Newton iterations spent locating, and the event, or the full step
    /// unchanged when nothing switches, the event is too close to the start, or a trial fails.
    pub(super) fn locate_event(
        &mut self,
        h: f64,
        x: Vec<f64>,
        ctx: StepContext,
    ) -> (Vec<f64>, StepContext, usize, Option<EventKind>) {
        let modes = ctx.modes.clone();
        let contact = ctx.contact_active.clone();
        let start = self.event_functions(&self.state.unknowns, self.state.time, &modes, &contact);
        let end = self.event_functions(&x, ctx.time, &modes, &contact);
        let Some((k, theta)) = Self::earliest_event(&start, &end) else {
            return (x, ctx, 0, None);
        };
        let (kind, g_start, tol) = start[k];
        // An event in the first 5 % of the step is left to the active set of the full step: a
        // located sliver step before a re-engaging cable makes the node stop within
        // microseconds, and the impulsive tension and chamber pressure that follow defeat
        // Newton (measured at 2π f: test3-ring at 3.77 s with 1e-3 here; the dynamic-contact
        // test at 1 ms with 5 % for engagements only).
        let shortest = self.params.integrator.min_time_step.max(0.05 * h);
        if theta * h < shortest {
            return (x, ctx, 0, None);
        }
        // Bracket on the step length: `before` still on the starting side, `past` beyond the
        // event (with its solution, the fallback).
        let (mut before, mut g_before) = (0.0, g_start);
        let (mut past, mut g_past) = (h, end[k].1);
        let mut past_solution = (x, ctx);
        let mut iterations = 0;
        let mut side = 0i8;
        for _ in 0..MAX_TRIALS {
            let trial = before + (past - before) * g_before / (g_before - g_past);
            if !(trial > before && trial < past) || trial < shortest {
                break;
            }
            let Ok((xt, ct, it)) = self.solve_fixed_set(trial) else {
                break;
            };
            iterations += it;
            let g = self.event_functions(&xt, ct.time, &modes, &contact)[k].1;
            if g.abs() <= tol {
                return (xt, ct, iterations, Some(kind));
            }
            if g.signum() == g_start.signum() {
                (before, g_before) = (trial, g);
                if side == -1 {
                    g_past *= 0.5;
                }
                side = -1;
            } else {
                (past, g_past) = (trial, g);
                past_solution = (xt, ct);
                if side == 1 {
                    g_before *= 0.5;
                }
                side = 1;
            }
            if past - before <= 1e-6 * h {
                break;
            }
        }
        // The shortest step found past the event; the full step when no trial got there.
        let (xt, ct) = past_solution;
        (xt, ct, iterations, (past < h).then_some(kind))
    }
}
