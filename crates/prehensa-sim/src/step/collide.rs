//! Collision stage: the contacts of this step, between the rigid shapes of different
//! articulations (parry3d manifolds) and between each pad's deformed surface nodes and the
//! shapes of the other articulations (signed distances, thesis §IV.2), reduced per pair.

use nalgebra::Vector3;

use super::ContactKey;
use crate::collision::narrow::{reduce_contacts, shape_bounds, NodeContact};
use crate::collision::rigid::{rigid_contacts, RigidContact};
use crate::collision::{tangents, Aabb};
use crate::friction::FrictionCoefficients;
use crate::kinematics::{forward_kinematics_into, KinematicsState};
use crate::multibody::Shape;
use crate::se3::Pose;
use crate::world::{Model, State};

/// A contact found this step, before its impulse is known.
#[derive(Clone, Debug)]
pub(crate) struct ContactPoint {
    pub key: ContactKey,
    /// (articulation, body) of the first side (the pad's, for a pad contact).
    pub a: (usize, usize),
    /// (articulation, body) of the second side.
    pub b: (usize, usize),
    /// (pad, surface index) when side `a` is a pad node.
    pub pad: Option<(usize, usize)>,
    /// Where the contact acts on each side, world frame, m.
    pub point_a: Vector3<f64>,
    pub point_b: Vector3<f64>,
    /// Unit normal from `b` towards `a`, and two tangents.
    pub normal: Vector3<f64>,
    pub tangents: (Vector3<f64>, Vector3<f64>),
    /// Signed gap, m.
    pub gap: f64,
    pub friction: FrictionCoefficients,
}

/// One rigid shape placed in the world this step.
pub(crate) struct Placed<'a> {
    pub articulation: usize,
    pub body: usize,
    /// Index among the articulation's geometries (bodies in order, then their geometries).
    pub geometry: usize,
    pub shape: &'a Shape,
    pub material: &'a str,
    pub pose: Pose,
    pub bounds: Aabb,
}

/// Body poses and kinematics of every articulation at the start of the step.
pub(crate) struct Poses {
    /// World pose of each body, per articulation.
    pub world: Vec<Vec<Pose>>,
    /// Kinematics in the root frame, per articulation.
    pub kinematics: Vec<KinematicsState>,
}

pub(crate) fn body_poses(model: &Model, state: &State) -> Poses {
    let mut world = Vec::with_capacity(model.articulations.len());
    let mut kinematics = Vec::with_capacity(model.articulations.len());
    for (art, st) in model.articulations.iter().zip(&state.articulations) {
        let mut ks = KinematicsState::new(&art.body);
        forward_kinematics_into(&art.body, &st.q, &mut ks);
        world.push(ks.poses.iter().map(|p| st.base_pose.compose(p)).collect());
        kinematics.push(ks);
    }
    Poses { world, kinematics }
}

pub(crate) fn placed_shapes<'a>(model: &'a Model, poses: &Poses) -> Vec<Placed<'a>> {
    let mut out = Vec::new();
    for (a, art) in model.articulations.iter().enumerate() {
        let mut geometry = 0;
        for (b, body) in art.body.bodies().iter().enumerate() {
            for g in &body.geometries {
                let pose = poses.world[a][b].compose(&g.pose);
                out.push(Placed { articulation: a, body: b, geometry, shape: &g.shape, material: &g.material, bounds: shape_bounds(&g.shape, &pose), pose });
                geometry += 1;
            }
        }
    }
    out
}

/// Moves every pad's surface to its body's pose and its current deformation.
pub(crate) fn update_pads(model: &Model, state: &mut State, poses: &Poses) {
    let mut world = Vec::new();
    for (pad, ps) in model.pads.iter().zip(state.pads.iter_mut()) {
        let pose = poses.world[pad.articulation][pad.body];
        world.clear();
        world.extend(pad.rest.iter().zip(&ps.displacement).map(|(r, d)| pose.transform_point(&(r + d))));
        ps.surface.update(&world);
    }
}

/// Finds this step's contacts.
pub(crate) fn detect(model: &Model, state: &State, shapes: &[Placed], out: &mut Vec<ContactPoint>) {
    let margin = model.options.contact.margin;
    let nv = |a: usize| model.articulations[a].nv();
    out.clear();
    let mut rigid: Vec<RigidContact> = Vec::new();
    for (i, sa) in shapes.iter().enumerate() {
        for sb in &shapes[i + 1..] {
            if sa.articulation == sb.articulation || nv(sa.articulation) + nv(sb.articulation) == 0 || !sa.bounds.inflated(margin).overlaps(&sb.bounds) {
                continue;
            }
            rigid.clear();
            rigid_contacts((sa.shape, &sa.pose), (sb.shape, &sb.pose), margin, &mut rigid);
            let friction = model.friction.get(sa.material, sb.material);
            for c in &rigid {
                out.push(ContactPoint {
                    key: ContactKey::Rigid { a: (sa.articulation as u32, sa.geometry as u32), b: (sb.articulation as u32, sb.geometry as u32), features: c.features },
                    a: (sa.articulation, sa.body),
                    b: (sb.articulation, sb.body),
                    pad: None,
                    point_a: c.point_a,
                    point_b: c.point_b,
                    normal: c.normal,
                    tangents: tangents(&c.normal),
                    gap: c.gap,
                    friction,
                });
            }
        }
    }
    let mut nodes: Vec<NodeContact> = Vec::new();
    for (p, pad) in model.pads.iter().enumerate() {
        let surface = &state.pads[p].surface;
        let pad_box = surface.bounds();
        nodes.clear();
        for (k, s) in shapes.iter().enumerate() {
            if s.articulation == pad.articulation || !s.bounds.inflated(margin).overlaps(&pad_box) {
                continue;
            }
            surface.contacts_with(s.articulation as u32, k as u32, s.shape, &s.pose, &s.bounds, margin, &mut nodes);
        }
        reduce_contacts(&mut nodes, model.options.contact.max_per_pair, model.options.contact.reduction_cell);
        for c in &nodes {
            let s = &shapes[c.id.geometry as usize];
            let k = pad.surface_nodes.binary_search(&(c.id.node as usize)).expect("contacts name surface nodes");
            out.push(ContactPoint {
                key: ContactKey::PadNode { pad: p as u32, node: c.id.node, other: (s.articulation as u32, s.geometry as u32) },
                a: (pad.articulation, pad.body),
                b: (s.articulation, s.body),
                pad: Some((p, k)),
                point_a: surface.positions[k],
                point_b: c.point,
                normal: c.normal,
                tangents: c.tangents,
                gap: c.gap,
                friction: model.friction.get(&pad.material, s.material),
            });
        }
    }
}
