//! The contact stages of one step run one at a time (no actuation), for micro-benchmarks and
//! profiling: free motion and collision once, then Delassus assembly and Gauss–Seidel sweeps as
//! often as wanted.

use nalgebra::Vector3;

use super::assemble::{assemble, ContactBlock};
use super::collide::{body_poses, detect, placed_shapes, update_pads, ContactPoint, Poses};
use super::coulomb::ContactStatus;
use super::solve::{measure, sweep_once};
use super::{free_motion, Actuation, VelocitySystem};
use crate::world::{Model, State};

/// One step's contact problem, held between its stages.
pub struct ContactStages<'m> {
    model: &'m Model,
    state: State,
    poses: Poses,
    systems: Vec<VelocitySystem>,
    free: Vec<nalgebra::DVector<f64>>,
    contacts: Vec<ContactPoint>,
    blocks: Vec<ContactBlock>,
    impulse: Vec<Vector3<f64>>,
    status: Vec<ContactStatus>,
}

impl<'m> ContactStages<'m> {
    /// Free motion and collision detection from `state`; the error says why free motion failed.
    pub fn new(model: &'m Model, state: &State) -> Result<ContactStages<'m>, String> {
        let mut state = state.clone();
        let systems = model
            .articulations
            .iter()
            .zip(&state.articulations)
            .map(|(art, st)| free_motion::solve(art, st, &Actuation::zero(art.nv()), &model.options))
            .collect::<Result<Vec<_>, _>>()?;
        let poses = body_poses(model, &state);
        update_pads(model, &mut state, &poses);
        let shapes = placed_shapes(model, &poses);
        let mut contacts = Vec::new();
        detect(model, &model.options.contact, &state, &poses, &shapes, &mut contacts);
        let free = systems.iter().map(|s| s.velocity.clone()).collect();
        let n = contacts.len();
        Ok(ContactStages { model, state, poses, systems, free, contacts, blocks: Vec::new(), impulse: vec![Vector3::zeros(); n], status: vec![ContactStatus::Open; n] })
    }

    /// Contacts found.
    pub fn contacts(&self) -> usize {
        self.contacts.len()
    }

    /// Builds the Delassus blocks (and resets impulses and velocities to the free motion).
    pub fn assemble(&mut self) {
        self.blocks = assemble(self.model, &self.state, &self.poses, &self.systems, &self.contacts);
        for (s, v) in self.systems.iter_mut().zip(&self.free) {
            s.velocity.copy_from(v);
        }
        self.impulse.iter_mut().for_each(|p| *p = Vector3::zeros());
    }

    /// One Gauss–Seidel sweep over the contacts (after `assemble`).
    pub fn sweep(&mut self) {
        sweep_once(&mut self.blocks, &mut self.impulse, &mut self.status, &mut [], &mut self.systems, self.model.options.contact.proximal);
    }

    /// The largest residual of the contact law now, m/s.
    pub fn residual(&self) -> f64 {
        measure(&self.blocks, &self.impulse, &self.status, &[], &self.systems)
    }
}
