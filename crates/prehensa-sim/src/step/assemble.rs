//! Contact assembly: each contact's Jacobian in its frame (normal, two tangents), the velocity
//! response of each articulation to its impulse, and the Delassus operator
//! `W = Σ J A⁻¹ Jᵀ + C_s / h²` (thesis Eq. IV-113, IV-122–125; SPEC §4): the articulations'
//! contact-space inverse inertia plus, for pad nodes, the pad's condensed compliance — a quasi-static
//! pad under force `P/h` moves its nodes by `C_s P / h` within the step. With the pad's damping
//! time `α` (`K (δ + α δ̇) = f`), `δ⁺ = (C_s P + α δ⁻) / (h + α)`, so the node moves at
//! `(C_s P − h δ⁻) / (h (h + α))`: the compliance term becomes `C_s / (h (h + α))`. Contacts on one
//! pad are coupled through the off-diagonal blocks of its compliance.

use nalgebra::{Matrix3, Matrix3x6, Vector3};

use super::collide::{ContactPoint, Poses};
use super::workspace::VelocitySystem;
use crate::dynamics::Base;
use crate::friction::FrictionCoefficients;
use crate::se3::{skew, Pose};
use crate::world::{ArticulationState, Model, State};

/// One articulation's share of a contact: `u += J v` over the touched coordinates, and
/// `v += R P` for an impulse `P`.
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactPart {
    pub articulation: usize,
    /// The generalised coordinates the contact's Jacobian touches (a finger contact: the free
    /// root and that finger's chain only), ascending, for `J v` without the zeros.
    pub touched: Vec<usize>,
    /// The Jacobian's columns at the touched coordinates: `jacobian[t]` is column `touched[t]`.
    pub jacobian: Vec<[f64; 3]>,
    /// `A⁻¹ Jᵀ`, nv × 3 column-major (column `c` at `c · nv`).
    pub response: Vec<f64>,
}

/// A contact ready for the solve.
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactBlock {
    /// One part per moving side (the first `sides`).
    pub parts: [ContactPart; 2],
    pub sides: usize,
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
    /// The largest normal impulse the contact carries, N·s (the sides' force limits × h).
    pub max_impulse: f64,
}

impl ContactBlock {
    /// The moving sides' parts.
    pub fn parts(&self) -> &[ContactPart] {
        &self.parts[..self.sides]
    }
}

/// Below this tangential speed at the start of a step a contact counts as sticking, m/s.
const STICK_SPEED: f64 = 1e-5;

/// A body's velocity map and its response, shared by every contact on that body this step:
/// `J6` (6 × nv) gives the world velocity `(v_origin; ω)` of the body frame's origin, and
/// `R6 = A⁻¹ J6ᵀ`. A contact at `p` then has `J = X J6` and `A⁻¹ Jᵀ = R6 Xᵀ` with the 3 × 6
/// `X = Fᵀ [I  −[p − o]×]`: one factor solve per body, not per contact.
#[derive(Clone, Debug, Default)]
struct BodyMap {
    key: (usize, usize),
    origin: Vector3<f64>,
    /// The coordinates `J6` touches, ascending.
    chain: Vec<usize>,
    /// `J6` at the chain's coordinates: `j6[t]` is column `chain[t]`, rows `(v; ω)`.
    j6: Vec<[f64; 6]>,
    /// `R6`, nv × 6 column-major.
    r6: Vec<f64>,
}

/// The assembly stage's buffers: pools of body maps and blocks, the first `live` of each in use.
#[derive(Clone, Debug)]
pub(crate) struct AssemblyWork {
    maps: Vec<BodyMap>,
    live_maps: usize,
    pub blocks: Vec<ContactBlock>,
    pub live_blocks: usize,
    /// (pad, free index, contact, sign) of every contact end on a free pad node.
    ends: Vec<(usize, usize, usize, i8)>,
    to_contact: Vec<Matrix3<f64>>,
    /// Largest articulation, for sizing pooled buffers once.
    max_nv: usize,
}

impl AssemblyWork {
    pub fn new(model: &Model) -> AssemblyWork {
        AssemblyWork {
            maps: Vec::new(),
            live_maps: 0,
            blocks: Vec::new(),
            live_blocks: 0,
            ends: Vec::new(),
            to_contact: Vec::new(),
            max_nv: model.articulations.iter().map(|a| a.nv()).max().unwrap_or(0),
        }
    }

    /// The blocks in use.
    pub fn live(&mut self) -> &mut [ContactBlock] {
        &mut self.blocks[..self.live_blocks]
    }
}

/// Grows a pool by half its size at least (so that a slowly growing contact set reallocates
/// rarely), each new entry's buffers reserved for the largest articulation.
fn grow<T>(pool: &mut Vec<T>, needed: usize, make: impl Fn() -> T) {
    if needed > pool.len() {
        let target = needed.max(pool.len() + pool.len() / 2).max(8);
        pool.extend((pool.len()..target).map(|_| make()));
    }
}

fn new_block(max_nv: usize) -> ContactBlock {
    let part =
        || ContactPart { articulation: 0, touched: Vec::with_capacity(max_nv), jacobian: Vec::with_capacity(max_nv), response: Vec::with_capacity(3 * max_nv) };
    ContactBlock { parts: [part(), part()], couplings: Vec::with_capacity(8), ..Default::default() }
}

fn body_map(model: &Model, state: &ArticulationState, poses: &Poses, system: &VelocitySystem, a: usize, body: usize, map: &mut BodyMap) {
    let art = &model.articulations[a];
    let kin = &poses.kinematics[a];
    let nb = art.base.dof();
    let nv = art.nv();
    let r0 = state.base_pose.rotation;
    let origin_root = kin.poses[body].translation;
    map.key = (a, body);
    map.origin = poses.world[a][body].translation;
    map.chain.clear();
    map.j6.clear();
    if art.base == Base::Free {
        // (v; ω) of the origin from the root's twist (linear; angular) in its own frame.
        let coupling = -r0 * skew(&origin_root);
        for k in 0..6 {
            let mut col = [0.0; 6];
            for r in 0..3 {
                if k < 3 {
                    col[r] = r0[(r, k)];
                } else {
                    col[r] = coupling[(r, k - 3)];
                    col[3 + r] = r0[(r, k - 3)];
                }
            }
            map.chain.push(k);
            map.j6.push(col);
        }
    }
    // The joints from the body up to the root: the spatial Jacobian's column
    // `Ad_{before} T̂_d`, moved to the body's origin and turned into world axes.
    let first_joint = map.chain.len();
    let twists = art.body.space_twists();
    let mut b = Some(body);
    while let Some(i) = b {
        let parent = art.body.bodies()[i].parent;
        if let Some(d) = art.body.dof_of_body(i) {
            let before = parent.map(|p| kin.products[p]).unwrap_or_else(Pose::identity);
            let s = before.adjoint_apply(&twists[d]);
            let w = Vector3::new(s[3], s[4], s[5]);
            let v = r0 * (Vector3::new(s[0], s[1], s[2]) + w.cross(&origin_root));
            let w = r0 * w;
            map.chain.push(nb + d);
            map.j6.push([v[0], v[1], v[2], w[0], w[1], w[2]]);
        }
        b = parent;
    }
    map.chain[first_joint..].reverse();
    map.j6[first_joint..].reverse();
    map.r6.clear();
    map.r6.resize(6 * nv, 0.0);
    for (t, &k) in map.chain.iter().enumerate() {
        for r in 0..6 {
            map.r6[r * nv + k] = map.j6[t][r];
        }
    }
    system.factor.solve_columns(&mut map.r6);
}

/// Columns: normal, first tangent, second tangent (world frame).
fn frame(c: &ContactPoint) -> Matrix3<f64> {
    Matrix3::from_columns(&[c.normal, c.tangents.0, c.tangents.1])
}

/// The assembly stage: the blocks of this step's contacts, their pad couplings, and the warm
/// start (last step's impulse of the same contact, kept inside this step's cone) applied.
pub(crate) fn stage(model: &Model, state: &mut State) {
    let State { articulations, pads, work, warm_start, .. } = state;
    let h = model.options.timestep;
    let beta = model.options.contact.penetration_correction;
    let contacts = &work.contacts;
    let aw = &mut work.assembly;
    aw.live_maps = 0;
    grow(&mut aw.blocks, contacts.len(), || new_block(aw.max_nv));
    aw.live_blocks = contacts.len();
    for (i, c) in contacts.iter().enumerate() {
        let f = frame(c);
        let block = &mut aw.blocks[i];
        block.sides = 0;
        // A side without degrees of freedom moves only as its caller moves it (a press ram): its
        // point's velocity is known, a term of the relative velocity that no impulse changes.
        let mut kinematic = Vector3::zeros();
        for (side, sign, point) in [(c.a, 1.0, &c.point_a), (c.b, -1.0, &c.point_b)] {
            let nv = model.articulations[side.0].nv();
            if nv == 0 {
                let st = &articulations[side.0];
                let twist = &st.kinematic_twist;
                let (linear, angular) = (twist.fixed_rows::<3>(0).into_owned(), twist.fixed_rows::<3>(3).into_owned());
                kinematic += f.transpose() * (linear + angular.cross(&(point - st.base_pose.translation))) * sign;
                continue;
            }
            let m = match aw.maps[..aw.live_maps].iter().position(|m| m.key == side) {
                Some(k) => k,
                None => {
                    let k = aw.live_maps;
                    if k == aw.maps.len() {
                        aw.maps.push(BodyMap::default());
                    }
                    body_map(model, &articulations[side.0], &work.poses, &work.systems[side.0], side.0, side.1, &mut aw.maps[k]);
                    aw.live_maps += 1;
                    k
                }
            };
            let m = &aw.maps[m];
            let mut x = Matrix3x6::zeros();
            x.fixed_view_mut::<3, 3>(0, 0).copy_from(&(f.transpose() * sign));
            x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-f.transpose() * skew(&(point - m.origin)) * sign));
            let part = &mut block.parts[block.sides];
            block.sides += 1;
            part.articulation = side.0;
            part.touched.clone_from(&m.chain);
            part.jacobian.clear();
            part.jacobian.extend(m.j6.iter().map(|col| std::array::from_fn(|c| (0..6).map(|r| x[(c, r)] * col[r]).sum())));
            part.response.clear();
            part.response.resize(3 * nv, 0.0);
            for c in 0..3 {
                for r in 0..6 {
                    let xr = x[(c, r)];
                    if xr != 0.0 {
                        for (out, r6) in part.response[c * nv..(c + 1) * nv].iter_mut().zip(&m.r6[r * nv..(r + 1) * nv]) {
                            *out += xr * r6;
                        }
                    }
                }
            }
        }
        let mut w = Matrix3::zeros();
        let mut sliding_speed = kinematic;
        for p in block.parts() {
            let nv = model.articulations[p.articulation].nv();
            let v = &articulations[p.articulation].v;
            for (t, &k) in p.touched.iter().enumerate() {
                for r in 0..3 {
                    for c in 0..3 {
                        w[(r, c)] += p.jacobian[t][r] * p.response[c * nv + k];
                    }
                    sliding_speed[r] += p.jacobian[t][r] * v[k];
                }
            }
        }
        let mut offset = kinematic;
        let mut pad_self = Matrix3::zeros();
        for (pad, k, sign) in c.pad_ends() {
            let pm = &model.pads[pad];
            let rotation = work.poses.world[pm.articulation][pm.body].rotation;
            // The node moves by (δ⁺ − δ⁻)/h over the step; its δ⁻ part is known now. On side b the
            // node feels −P and counts negatively in the relative velocity: the signs cancel in
            // the compliance term and flip the known part.
            let alpha = pm.damping_time;
            offset -= (f.transpose() * rotation * pads[pad].displacement[k]) * (sign / (h + alpha));
            if let Some(i) = pm.free_index[k] {
                let to_contact = f.transpose() * rotation;
                pad_self += to_contact * pm.block(i, i) * to_contact.transpose() / (h * (h + alpha));
            }
        }
        w += pad_self;
        block.bound = if c.gap >= 0.0 { -c.gap / h } else { -beta * c.gap / h };
        block.max_impulse = model.contact_force_limits[c.a.0].min(model.contact_force_limits[c.b.0]) * h;
        // Stick–slip (annex A.2): a contact at rest at the start of the step obeys Coulomb with
        // the static coefficient for the whole step, a sliding one with the dynamic coefficient.
        // One coefficient per contact and step keeps the step's problem a single Coulomb law
        // (deciding per Gauss–Seidel visit would let a sticking assembly slip at μ_d).
        let at_rest = sliding_speed[1].hypot(sliding_speed[2]) < STICK_SPEED;
        block.friction = FrictionCoefficients::same(if at_rest { c.friction.static_mu } else { c.friction.dynamic_mu });
        block.w = w;
        block.offset = offset;
        block.couplings.clear();
        block.pad_velocity = Vector3::zeros();
        block.pad_self = pad_self;
    }
    couple_pad_contacts(model, &work.poses, contacts, aw);
    work.impulse.clear();
    work.impulse.extend(contacts.iter().map(|c| match warm_start.binary_search_by(|(k, _)| k.cmp(&c.key)) {
        Ok(i) => super::coulomb::project_on_cone(&warm_start[i].1, c.friction.static_mu),
        Err(_) => Vector3::zeros(),
    }));
    work.status.clear();
    work.status.resize(contacts.len(), super::coulomb::ContactStatus::Open);
    super::solve::warm_start(&mut aw.blocks[..aw.live_blocks], &work.impulse, &mut work.systems);
}

/// Off-diagonal pad-compliance blocks between contacts on the same pad's free nodes (a pad–pad
/// contact has an end on each pad, with the sign of its side).
fn couple_pad_contacts(model: &Model, poses: &Poses, contacts: &[ContactPoint], aw: &mut AssemblyWork) {
    let h = model.options.timestep;
    let AssemblyWork { ends, to_contact, blocks, .. } = aw;
    ends.clear();
    ends.extend(
        contacts
            .iter()
            .enumerate()
            .flat_map(|(i, c)| c.pad_ends().filter_map(move |(p, k, sign)| model.pads[p].free_index[k].map(|free| (p, free, i, sign as i8)))),
    );
    ends.sort_unstable();
    for group in ends.chunk_by(|x, y| x.0 == y.0) {
        let pm = &model.pads[group[0].0];
        let scale = 1.0 / (h * (h + pm.damping_time));
        let rotation = poses.world[pm.articulation][pm.body].rotation;
        to_contact.clear();
        to_contact.extend(group.iter().map(|&(_, _, i, _)| frame(&contacts[i]).transpose() * rotation));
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
