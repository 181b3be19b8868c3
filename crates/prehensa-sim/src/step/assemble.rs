//! Contact assembly: each contact's Jacobian in its frame (normal, two tangents), the velocity
//! response of each articulation to its impulse, and the Delassus operator
//! `W = Σ J A⁻¹ Jᵀ + C_s / h²` (thesis Eq. IV-113, IV-122–125; SPEC §4): the articulations'
//! contact-space inverse inertia plus, for pad nodes, the pad's condensed compliance — a quasi-static
//! pad under force `P/h` moves its nodes by `C_s P / h` within the step. With the pad's damping
//! time `α` (`K (δ + α δ̇) = f`), `δ⁺ = (C_s P + α δ⁻) / (h + α)`, so the node moves at
//! `(C_s P − h δ⁻) / (h (h + α))`: the compliance term becomes `C_s / (h (h + α))`. Contacts on one
//! pad are coupled through the off-diagonal blocks of its compliance.

use nalgebra::{Matrix3, Matrix3x6, Matrix6xX, MatrixXx3, MatrixXx6, Vector3};

use super::collide::{ContactPoint, Poses};
use super::VelocitySystem;
use crate::dynamics::Base;
use crate::friction::FrictionCoefficients;
use crate::kinematics::point_jacobian;
use crate::se3::skew;
use crate::world::{Model, State};

/// One articulation's share of a contact: `u += Jᵀᵀ v`, and `v += R P` for an impulse `P`.
pub(crate) struct ContactPart {
    pub articulation: usize,
    /// nv × 3: the transposed contact Jacobian (each column one row of `J`, contiguous).
    pub jacobian_t: MatrixXx3<f64>,
    /// nv × 3: `A⁻¹ Jᵀ`.
    pub response: MatrixXx3<f64>,
    /// The generalised coordinates the contact's Jacobian touches (a finger contact: the free
    /// root and that finger's chain only), for `J v` without the zeros.
    pub touched: Vec<usize>,
}

/// A contact ready for the solve.
pub(crate) struct ContactBlock {
    pub parts: Vec<ContactPart>,
    /// Diagonal Delassus block, contact frame.
    pub w: Matrix3<f64>,
    /// Velocity terms independent of the impulses (a pad node's previous deformation relaxing).
    pub offset: Vector3<f64>,
    /// Lowest normal velocity allowed (closes at most the gap; pushes out a fraction of a penetration).
    pub bound: f64,
    /// Contacts coupled through a shared pad: (other contact, its block `W_ji` of pad compliance).
    pub couplings: Vec<(usize, Matrix3<f64>)>,
    /// `Σ_{j≠i} W_pad,ij P_j`, kept up to date as impulses change.
    pub pad_velocity: Vector3<f64>,
    /// The contact's own pad-compliance block (part of `w`).
    pub pad_self: Matrix3<f64>,
    /// Friction of the material pair.
    pub friction: FrictionCoefficients,
}

/// Below this tangential speed at the start of a step a contact counts as sticking, m/s.
const STICK_SPEED: f64 = 1e-5;

/// A body's velocity map and its response, shared by every contact on that body this step:
/// `J6` (6 × nv) gives the world velocity `(v_origin; ω)` of the body frame's origin, and
/// `R6 = A⁻¹ J6ᵀ`. A contact at `p` then has `J = X J6` and `A⁻¹ Jᵀ = R6 Xᵀ` with the 3 × 6
/// `X = Fᵀ [I  −[p − o]×]`: one factor solve per body, not per contact.
struct BodyMap {
    key: (usize, usize),
    origin: Vector3<f64>,
    j6: Matrix6xX<f64>,
    r6: MatrixXx6<f64>,
}

fn body_map(model: &Model, state: &State, poses: &Poses, systems: &[VelocitySystem], a: usize, body: usize) -> BodyMap {
    let art = &model.articulations[a];
    let st = &state.articulations[a];
    let kin = &poses.kinematics[a];
    let nb = art.base.dof();
    let r0 = st.base_pose.rotation;
    let origin_root = kin.poses[body].translation;
    let joints = point_jacobian(&art.body, kin, body, &Vector3::zeros());
    let mut j6 = Matrix6xX::zeros(art.nv());
    if art.base == Base::Free {
        j6.fixed_view_mut::<3, 3>(0, 0).copy_from(&r0);
        j6.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-r0 * skew(&origin_root)));
        j6.fixed_view_mut::<3, 3>(3, 3).copy_from(&r0);
    }
    let dof = art.body.dof();
    j6.view_mut((0, nb), (3, dof)).copy_from(&(r0 * joints.rows(0, 3)));
    j6.view_mut((3, nb), (3, dof)).copy_from(&(r0 * joints.rows(3, 3)));
    let r6 = systems[a].factor.solve(&j6.transpose());
    BodyMap { key: (a, body), origin: poses.world[a][body].translation, j6, r6 }
}

/// Columns: normal, first tangent, second tangent (world frame).
fn frame(c: &ContactPoint) -> Matrix3<f64> {
    Matrix3::from_columns(&[c.normal, c.tangents.0, c.tangents.1])
}

/// Builds the blocks of this step's contacts.
pub(crate) fn assemble(model: &Model, state: &State, poses: &Poses, systems: &[VelocitySystem], contacts: &[ContactPoint]) -> Vec<ContactBlock> {
    let h = model.options.timestep;
    let beta = model.options.contact.penetration_correction;
    let mut maps: Vec<BodyMap> = Vec::new();
    let mut blocks = Vec::with_capacity(contacts.len());
    for c in contacts {
        let f = frame(c);
        let mut parts = Vec::with_capacity(2);
        for (side, sign, point) in [(c.a, 1.0, &c.point_a), (c.b, -1.0, &c.point_b)] {
            if model.articulations[side.0].nv() == 0 {
                continue;
            }
            let m = match maps.iter().position(|m| m.key == side) {
                Some(i) => &maps[i],
                None => {
                    maps.push(body_map(model, state, poses, systems, side.0, side.1));
                    maps.last().expect("just pushed")
                }
            };
            let mut x = Matrix3x6::zeros();
            x.fixed_view_mut::<3, 3>(0, 0).copy_from(&(f.transpose() * sign));
            x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-f.transpose() * skew(&(point - m.origin)) * sign));
            let jacobian_t = m.j6.transpose() * x.transpose();
            let response = &m.r6 * x.transpose();
            let touched = (0..jacobian_t.nrows()).filter(|&r| jacobian_t.row(r).iter().any(|x| *x != 0.0)).collect();
            parts.push(ContactPart { articulation: side.0, jacobian_t, response, touched });
        }
        let mut w = Matrix3::zeros();
        for p in &parts {
            w += p.jacobian_t.transpose() * &p.response;
        }
        let mut offset = Vector3::zeros();
        let mut pad_self = Matrix3::zeros();
        for (pad, k, sign) in c.pad_ends() {
            let pm = &model.pads[pad];
            let rotation = poses.world[pm.articulation][pm.body].rotation;
            // The node moves by (δ⁺ − δ⁻)/h over the step; its δ⁻ part is known now. On side b the
            // node feels −P and counts negatively in the relative velocity: the signs cancel in
            // the compliance term and flip the known part.
            let alpha = pm.damping_time;
            offset -= (f.transpose() * rotation * state.pads[pad].displacement[k]) * (sign / (h + alpha));
            if let Some(i) = pm.free_index[k] {
                let to_contact = f.transpose() * rotation;
                pad_self += to_contact * pm.block(i, i) * to_contact.transpose() / (h * (h + alpha));
            }
        }
        w += pad_self;
        let bound = if c.gap >= 0.0 { -c.gap / h } else { -beta * c.gap / h };
        // Stick–slip (annex A.2): a contact at rest at the start of the step obeys Coulomb with
        // the static coefficient for the whole step, a sliding one with the dynamic coefficient.
        // One coefficient per contact and step keeps the step's problem a single Coulomb law
        // (deciding per Gauss–Seidel visit would let a sticking assembly slip at μ_d).
        let mut sliding_speed = Vector3::zeros();
        for p in &parts {
            sliding_speed += p.jacobian_t.transpose() * &state.articulations[p.articulation].v;
        }
        let at_rest = sliding_speed[1].hypot(sliding_speed[2]) < STICK_SPEED;
        let friction = FrictionCoefficients::same(if at_rest { c.friction.static_mu } else { c.friction.dynamic_mu });
        blocks.push(ContactBlock { parts, w, offset, bound, couplings: Vec::new(), pad_velocity: Vector3::zeros(), pad_self, friction });
    }
    couple_pad_contacts(model, poses, contacts, &mut blocks);
    blocks
}

/// Off-diagonal pad-compliance blocks between contacts on the same pad's free nodes (a pad–pad
/// contact has an end on each pad, with the sign of its side).
fn couple_pad_contacts(model: &Model, poses: &Poses, contacts: &[ContactPoint], blocks: &mut [ContactBlock]) {
    let h = model.options.timestep;
    // (pad, free index, contact, sign) for every contact end on a free pad node, grouped by pad.
    let mut ends: Vec<(usize, usize, usize, i8)> = contacts
        .iter()
        .enumerate()
        .flat_map(|(i, c)| c.pad_ends().filter_map(move |(p, k, sign)| model.pads[p].free_index[k].map(|free| (p, free, i, sign as i8))))
        .collect();
    ends.sort_unstable();
    for group in ends.chunk_by(|x, y| x.0 == y.0) {
        let pm = &model.pads[group[0].0];
        let scale = 1.0 / (h * (h + pm.damping_time));
        let rotation = poses.world[pm.articulation][pm.body].rotation;
        let to_contact: Vec<Matrix3<f64>> = group.iter().map(|&(_, _, i, _)| frame(&contacts[i]).transpose() * rotation).collect();
        for (x, &(_, fi, i, si)) in group.iter().enumerate() {
            for (y, &(_, fj, j, sj)) in group.iter().enumerate() {
                if i != j {
                    // W_ji: the velocity of contact j per unit impulse on contact i.
                    let w_ji = to_contact[y] * pm.block(fj, fi) * to_contact[x].transpose() * (scale * f64::from(si * sj));
                    blocks[i].couplings.push((j, w_ji));
                }
            }
        }
    }
}
