//! Pad deformation after the solve: each pad's displacement under this step's contact impulses,
//! `δ⁺ = (C_s P + α δ⁻) / (h + α)` (body frame; `α` the pad's damping time, 0 for the
//! quasi-static `δ = C_s f`), kept in the state for the next step's collision and velocity terms.

use nalgebra::{DVector, Vector3};

use super::collide::{ContactPoint, Poses};
use crate::world::{Model, State};

pub(crate) fn update(model: &Model, state: &mut State, poses: &Poses, contacts: &[ContactPoint], impulses: &[Vector3<f64>]) {
    let h = model.options.timestep;
    let mut loads: Vec<Vec<(usize, Vector3<f64>)>> = vec![Vec::new(); model.pads.len()];
    for (c, p) in contacts.iter().zip(impulses) {
        if *p == Vector3::zeros() {
            continue;
        }
        let world = c.normal * p[0] + c.tangents.0 * p[1] + c.tangents.1 * p[2];
        // Side a feels +P, side b −P.
        for (pad, k, sign) in c.pad_ends() {
            let pm = &model.pads[pad];
            let Some(free) = pm.free_index[k] else { continue };
            let body = poses.world[pm.articulation][pm.body].rotation.transpose() * world * sign;
            loads[pad].push((free, body));
        }
    }
    for ((pm, ps), load) in model.pads.iter().zip(state.pads.iter_mut()).zip(&loads) {
        let alpha = pm.damping_time;
        let keep = alpha / (h + alpha);
        if load.is_empty() {
            ps.displacement.iter_mut().for_each(|d| *d *= keep);
            continue;
        }
        let mut u = DVector::zeros(pm.compliance.nrows());
        for (free, p) in load {
            u.gemv(1.0 / (h + alpha), &pm.compliance.columns(3 * free, 3), p, 1.0);
        }
        for (d, free) in ps.displacement.iter_mut().zip(&pm.free_index) {
            *d = free.map(|m| Vector3::new(u[3 * m], u[3 * m + 1], u[3 * m + 2]) + *d * keep).unwrap_or_else(Vector3::zeros);
        }
    }
}
