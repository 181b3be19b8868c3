//! The contact stages of one step run one at a time (no actuation), for micro-benchmarks and
//! profiling: the step's own stage functions — free motion and collision once, then the
//! assembly (without warm start) and Gauss–Seidel sweeps as often as wanted.

use super::report::FallbackReason;
use super::{assemble, collide, free_motion, solve, Inputs};
use crate::world::{Model, State};

/// One step's contact problem, held between its stages.
pub struct ContactStages<'m> {
    model: &'m Model,
    state: State,
    /// Free-motion velocities, per articulation.
    free: Vec<nalgebra::DVector<f64>>,
}

impl<'m> ContactStages<'m> {
    /// Free motion and collision detection from `state`; the error says why free motion failed.
    pub fn new(model: &'m Model, state: &State) -> Result<ContactStages<'m>, FallbackReason> {
        let mut state = state.clone();
        free_motion::stage(model, &mut state, &Inputs::NONE);
        if let Some(reason) = state.work.failures.iter().flatten().next() {
            return Err(*reason);
        }
        collide::stage(model, &model.options.contact, &mut state);
        // Timed from zero impulses.
        state.warm_start.clear();
        let free = state.work.systems.iter().map(|s| s.velocity.clone()).collect();
        Ok(ContactStages { model, state, free })
    }

    /// Contacts found.
    pub fn contacts(&self) -> usize {
        self.state.work.contacts.len()
    }

    /// Builds the Delassus blocks (and resets impulses and velocities to the free motion).
    pub fn assemble(&mut self) {
        for (s, v) in self.state.work.systems.iter_mut().zip(&self.free) {
            s.velocity.copy_from(v);
        }
        assemble::stage(self.model, &mut self.state);
    }

    /// One Gauss–Seidel sweep over the contacts (after `assemble`).
    pub fn sweep(&mut self) {
        let w = &mut self.state.work;
        solve::sweep_once(w.assembly.live(), &mut w.impulse, &mut w.status, &mut [], &mut w.systems, self.model.options.contact.proximal, true);
    }

    /// The largest residual of the contact law now, m/s.
    pub fn residual(&self) -> f64 {
        let w = &self.state.work;
        solve::measure(&w.assembly.blocks[..w.assembly.live_blocks], &w.impulse, &w.status, &[], &w.systems)
    }
}
