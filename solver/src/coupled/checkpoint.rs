//! The coupled model's checkpoint: everything a resumed run needs to continue bit for bit, in
//! one place (`output::checkpoint` gives the exact byte form).
//!
//! Saved: the prognostic state ([`CoupledState`]: time, unknowns, wall velocity, cable active
//! set, contact pairs and flags, vortex pulse state, the two BDF2 history levels, the energy
//! ledger with its current powers), the fluid rates of the last BDF formula, the step the error
//! control proposes, the counters and run maxima ([`super::CoupledInfo`]), the located events,
//! and the tangent behind the LU factors that simplified Newton may still reuse (with the BDF
//! rate factor, cable modes and contact flags they were made for).
//!
//! Rebuilt on restore, deterministically from the above: the DofMap and scales for the
//! restored contact pairs, the assembler's pattern, the factors (the saved tangent factorised
//! again gives the same factors), and the diagnostics of the current level. Scratch
//! (`last_attempt_located`) is set before it is read in every attempt and is not saved.
//!
//! Anyone adding state to the model adds it here, in `save` and `restore` alike, and bumps
//! `output::checkpoint::CHECKPOINT_VERSION`; the restart test
//! (`tests/durability.rs`) compares every dataset of a resumed swim with an uninterrupted one.

use super::model::CoupledModel;
use super::state::{EnergyLedger, EventKind, LedgerPowers, PreviousLevel, Restart};
use crate::cables::CableMode;
use crate::fluid::vortex::PulseState;
use crate::output::checkpoint::{Checkpoint, CheckpointError, StateReader, StateWriter};
use crate::structure::contact::{ContactPair, Face, Target};
use crate::structure::ContactSet;

fn layout(what: impl std::fmt::Display) -> CheckpointError {
    CheckpointError::Layout(what.to_string())
}

fn save_level(w: &mut StateWriter, level: &Option<PreviousLevel>) {
    w.bool(level.is_some());
    if let Some(l) = level {
        w.f64(l.step);
        w.f64s(&l.unknowns);
        w.f64s(&l.wall_velocity);
    }
}

fn restore_level(r: &mut StateReader<'_>) -> Result<Option<PreviousLevel>, CheckpointError> {
    if !r.bool()? {
        return Ok(None);
    }
    Ok(Some(PreviousLevel {
        step: r.f64()?,
        unknowns: r.f64s()?,
        wall_velocity: r.f64s()?,
    }))
}

fn save_contact(w: &mut StateWriter, set: &ContactSet) {
    w.usize(set.pairs.len());
    for p in &set.pairs {
        w.usize(p.node);
        match p.target {
            Target::Core => w.bool(false),
            Target::Surface {
                start,
                s,
                normal,
                face,
            } => {
                w.bool(true);
                w.usize(start);
                w.f64(s);
                w.f64(normal[0]);
                w.f64(normal[1]);
                w.bool(face == Face::Outer);
            }
        }
    }
    w.bools(&set.active);
}

fn restore_contact(r: &mut StateReader<'_>) -> Result<ContactSet, CheckpointError> {
    let n = r.usize()?;
    let mut pairs = Vec::with_capacity(n.min(1 << 16));
    for _ in 0..n {
        let node = r.usize()?;
        let target = if r.bool()? {
            Target::Surface {
                start: r.usize()?,
                s: r.f64()?,
                normal: [r.f64()?, r.f64()?],
                face: if r.bool()? { Face::Outer } else { Face::Inner },
            }
        } else {
            Target::Core
        };
        pairs.push(ContactPair { node, target });
    }
    let active = r.bools()?;
    if active.len() != pairs.len() {
        return Err(layout("contact flags do not match the pairs"));
    }
    Ok(ContactSet { pairs, active })
}

fn powers_fields(p: &mut LedgerPowers) -> [&mut f64; 13] {
    [
        &mut p.motor,
        &mut p.contact,
        &mut p.wall_viscous,
        &mut p.fluid_dissipation,
        &mut p.jet,
        &mut p.frame,
        &mut p.overpressure,
        &mut p.backflow_thrust,
        &mut p.drag,
        &mut p.ram,
        &mut p.leakage,
        &mut p.added_mass_variation,
        &mut p.jet_ground,
    ]
}

fn ledger_fields(e: &mut EnergyLedger) -> [&mut f64; 17] {
    [
        &mut e.motor_work,
        &mut e.contact_work,
        &mut e.wall_dissipated,
        &mut e.fluid_dissipated,
        &mut e.jet_energy,
        &mut e.impact_dissipated,
        &mut e.impact_dissipated_ground,
        &mut e.frame_work,
        &mut e.overpressure_work,
        &mut e.backflow_work,
        &mut e.drag_work,
        &mut e.ram_dissipated,
        &mut e.leakage_energy,
        &mut e.added_mass_variation_energy,
        &mut e.jet_energy_ground,
        &mut e.initial_energy,
        &mut e.initial_ground_energy,
    ]
}

fn event_code(kind: EventKind) -> (u64, usize) {
    match kind {
        EventKind::CableSlack(i) => (0, i),
        EventKind::CableTaut(i) => (1, i),
        EventKind::ValveCracking => (2, 0),
        EventKind::ValveFullOpen => (3, 0),
        EventKind::FlowReversal => (4, 0),
        EventKind::RodTurn => (5, 0),
        EventKind::ContactTouch(i) => (6, i),
        EventKind::ContactRelease(i) => (7, i),
    }
}

fn event_kind(code: u64, i: usize) -> Result<EventKind, CheckpointError> {
    Ok(match code {
        0 => EventKind::CableSlack(i),
        1 => EventKind::CableTaut(i),
        2 => EventKind::ValveCracking,
        3 => EventKind::ValveFullOpen,
        4 => EventKind::FlowReversal,
        5 => EventKind::RodTurn,
        6 => EventKind::ContactTouch(i),
        7 => EventKind::ContactRelease(i),
        c => return Err(layout(format!("unknown event code {c}"))),
    })
}

fn save_mode(w: &mut StateWriter, m: CableMode) {
    match m {
        CableMode::Taut => w.u64(0),
        CableMode::Slack => w.u64(1),
        CableMode::PrescribedTension(t) => {
            w.u64(2);
            w.f64(t);
        }
    }
}

fn restore_mode(r: &mut StateReader<'_>) -> Result<CableMode, CheckpointError> {
    Ok(match r.u64()? {
        0 => CableMode::Taut,
        1 => CableMode::Slack,
        2 => CableMode::PrescribedTension(r.f64()?),
        c => return Err(layout(format!("unknown cable mode {c}"))),
    })
}

/// The counters of [`super::CoupledInfo`] that are counts, and those that are reals, in a
/// fixed order (a macro would hide the list; the list is the layout).
macro_rules! info_fields {
    ($info:expr) => {{
        let i = $info;
        (
            [
                &mut i.steps,
                &mut i.cut_steps,
                &mut i.in_step_restarts,
                &mut i.penetration_retakes,
                &mut i.rejected_steps,
                &mut i.newton_iterations,
                &mut i.active_set_changes,
                &mut i.inner_crossing_steps,
                &mut i.outer_crossing_steps,
                &mut i.contact_touches,
                &mut i.contact_rebuilds,
                &mut i.factorisations,
            ],
            [
                &mut i.max_relative_energy_balance_error,
                &mut i.max_relative_energy_balance_error_ground,
                &mut i.max_relative_mass_balance_error,
                &mut i.max_relative_volume_constraint_error,
                &mut i.max_mass_balance_residual,
                &mut i.max_volume_constraint_residual,
                &mut i.max_expelled_volume,
                &mut i.contact_time,
                &mut i.peak_contact_force,
                &mut i.peak_total_contact_force,
                &mut i.max_penetration,
                &mut i.assembly_s,
                &mut i.factorisation_s,
                &mut i.solve_s,
            ],
            &mut i.first_inner_crossing_time,
        )
    }};
}

impl Checkpoint for CoupledModel {
    fn save(&self, w: &mut StateWriter) {
        w.section("coupled");
        w.usize(self.dofs.n_dofs());
        let s = &self.state;
        w.f64(s.time);
        w.f64s(&s.unknowns);
        w.f64s(&s.wall_velocity);
        w.bools(&s.taut);
        save_contact(w, &s.contact);
        w.bool(s.pulse.in_pulse);
        w.f64(s.pulse.stroke_at_start);
        w.f64(s.pulse.start_time);
        w.usize(s.pulse.count);
        save_level(w, &s.previous);
        save_level(w, &s.older);
        w.u64(match s.restart {
            Restart::None => 0,
            Restart::Jump => 1,
            Restart::Settle => 2,
        });
        let mut e = s.energy;
        for x in ledger_fields(&mut e) {
            w.f64(*x);
        }
        for x in powers_fields(&mut e.powers) {
            w.f64(*x);
        }
        w.f64s(&self.rates);
        w.f64(self.next_step);
        w.bool(self.factors_for.is_some());
        if let Some((rate, modes, contact)) = &self.factors_for {
            w.f64(*rate);
            w.usize(modes.len());
            for &m in modes {
                save_mode(w, m);
            }
            w.bools(contact);
            w.f64s(self.assembler.values());
        }
        w.section("coupled/info");
        let mut info = self.info;
        let (counts, reals, first) = info_fields!(&mut info);
        for c in counts {
            w.usize(*c);
        }
        for x in reals {
            w.f64(*x);
        }
        w.opt_f64(*first);
        w.usize(self.last.newton_iterations);
        w.usize(self.events.len());
        for &(t, kind) in &self.events {
            let (code, i) = event_code(kind);
            w.f64(t);
            w.u64(code);
            w.usize(i);
        }
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), CheckpointError> {
        r.section("coupled")?;
        let n_dofs = r.usize()?;
        let time = r.f64()?;
        let unknowns = r.f64s()?;
        let wall_velocity = r.f64s()?;
        let taut = r.bools()?;
        let contact = restore_contact(r)?;
        let pulse = PulseState {
            in_pulse: r.bool()?,
            stroke_at_start: r.f64()?,
            start_time: r.f64()?,
            count: r.usize()?,
        };
        let previous = restore_level(r)?;
        let older = restore_level(r)?;
        let restart = match r.u64()? {
            0 => Restart::None,
            1 => Restart::Jump,
            2 => Restart::Settle,
            code => return Err(layout(format!("unknown restart phase {code}"))),
        };
        let mut energy = EnergyLedger::default();
        for x in ledger_fields(&mut energy) {
            *x = r.f64()?;
        }
        for x in powers_fields(&mut energy.powers) {
            *x = r.f64()?;
        }
        let rates = r.f64s()?;
        let next_step = r.f64()?;

        // The unknowns' layout follows the contact pairs: size the DofMap, scales and pattern
        // for them first, as `refresh_contacts` does when the pairs change.
        let base = self.dofs.contacts.start;
        if n_dofs != base + contact.len()
            || unknowns.len() != n_dofs
            || wall_velocity.len() != self.state.wall_velocity.len()
            || taut.len() != self.state.taut.len()
            || rates.len() != self.rates.len()
        {
            return Err(layout(format!(
                "the coupled state has {n_dofs} unknowns for {} contact pairs; this case's \
                 model has {base} before its contact forces",
                contact.len()
            )));
        }
        for level in [&previous, &older].into_iter().flatten() {
            if level.unknowns.len() != n_dofs || level.wall_velocity.len() != wall_velocity.len() {
                return Err(layout("a history level does not fit the unknowns"));
            }
        }
        self.scales.truncate(base);
        self.scales.resize(n_dofs, 1.0);
        self.dofs = self.dofs.with_contacts(contact.len());
        self.state.time = time;
        self.state.unknowns = unknowns;
        self.state.wall_velocity = wall_velocity;
        self.state.taut = taut;
        self.state.contact = contact;
        self.state.pulse = pulse;
        self.state.previous = previous;
        self.state.older = older;
        self.state.restart = restart;
        self.state.energy = energy;
        // Measured again from the restored state when first needed: the same function of the
        // same unknowns as the accepted attempt's, so the resumed run retakes the same steps.
        self.state_penetration = None;
        self.rates.copy_from_slice(&rates);
        self.next_step = next_step;
        self.assembler = self
            .build_assembler()
            .map_err(|e| layout(format!("rebuilding the pattern: {e}")))?;
        self.factors_for = None;
        if r.bool()? {
            let rate = r.f64()?;
            let n = r.usize()?;
            let modes = (0..n)
                .map(|_| restore_mode(r))
                .collect::<Result<Vec<_>, _>>()?;
            let flags = r.bools()?;
            let values = r.f64s()?;
            if values.len() != self.assembler.values().len() {
                return Err(layout("the saved tangent does not fit the pattern"));
            }
            // The same matrix factorised again: the same factors, so simplified Newton goes on
            // reusing them exactly where the uninterrupted run did.
            self.assembler.set_values(&values);
            self.assembler
                .factorise()
                .map_err(|e| layout(format!("refactorising the saved tangent: {e}")))?;
            self.factors_for = Some((rate, modes, flags));
        }
        r.section("coupled/info")?;
        let (counts, reals, first) = info_fields!(&mut self.info);
        for c in counts {
            *c = r.usize()?;
        }
        for x in reals {
            *x = r.f64()?;
        }
        *first = r.opt_f64()?;
        let iterations = r.usize()?;
        let n_events = r.usize()?;
        self.events.clear();
        for _ in 0..n_events {
            let t = r.f64()?;
            let code = r.u64()?;
            let i = r.usize()?;
            self.events.push((t, event_kind(code, i)?));
        }
        self.last = self
            .diagnostics(iterations)
            .map_err(|e| layout(format!("diagnostics of the restored state: {e}")))?;
        Ok(())
    }
}
