//! Pad deformation after the solve: each pad's quasi-static displacement under this step's
//! contact forces, `δ = C_s f` with `f = P / h` on its contact nodes (body frame), kept in the
//! state for the next step's collision and relaxation term.

use nalgebra::{DVector, Vector3};

use super::collide::{ContactPoint, Poses};
use crate::world::{Model, State};

pub(crate) fn update(model: &Model, state: &mut State, poses: &Poses, contacts: &[ContactPoint], impulses: &[Vector3<f64>]) {
    let h = model.options.timestep;
    let mut loads: Vec<Vec<(usize, Vector3<f64>)>> = vec![Vec::new(); model.pads.len()];
    for (c, p) in contacts.iter().zip(impulses) {
        let Some((pad, k)) = c.pad else { continue };
        let Some(free) = model.pads[pad].free_index[k] else { continue };
        if *p == Vector3::zeros() {
            continue;
        }
        let pm = &model.pads[pad];
        let world = c.normal * p[0] + c.tangents.0 * p[1] + c.tangents.1 * p[2];
        let body = poses.world[pm.articulation][pm.body].rotation.transpose() * world / h;
        loads[pad].push((free, body));
    }
    for ((pm, ps), load) in model.pads.iter().zip(state.pads.iter_mut()).zip(&loads) {
        if load.is_empty() {
            ps.displacement.iter_mut().for_each(|d| *d = Vector3::zeros());
            continue;
        }
        let mut u = DVector::zeros(pm.compliance.nrows());
        for (free, f) in load {
            u.gemv(1.0, &pm.compliance.columns(3 * free, 3), f, 1.0);
        }
        for (d, free) in ps.displacement.iter_mut().zip(&pm.free_index) {
            *d = free.map(|m| Vector3::new(u[3 * m], u[3 * m + 1], u[3 * m + 2])).unwrap_or_else(Vector3::zeros);
        }
    }
}
