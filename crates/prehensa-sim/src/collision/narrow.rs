//! Narrow phase for deforming pads: each pad surface node against another body's shape, by the
//! shape's signed distance, giving contacts that carry the node's id (so the contact solver can
//! use the pad's compliance) and persist across steps while they last (for warm starts).

use nalgebra::Vector3;

use super::bvh::Bvh;
use super::sdf::{signed_distance_placed, tangents};
use super::trimesh::{DistanceGrid, TriMesh};
use super::volumes::Aabb;
use crate::multibody::Shape;
use crate::se3::Pose;

/// What a contact is between: the same four numbers identify it from one step to the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ContactId {
    /// The pad.
    pub pad: u32,
    /// The pad's node.
    pub node: u32,
    /// The other body.
    pub body: u32,
    /// The other body's geometry.
    pub geometry: u32,
}

/// One node–shape contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeContact {
    /// Persistent id.
    pub id: ContactId,
    /// Closest point on the other shape's surface, world frame, m.
    pub point: Vector3<f64>,
    /// Unit normal from the other shape towards the node, world frame.
    pub normal: Vector3<f64>,
    /// Tangents completing `(normal, t1, t2)`.
    pub tangents: (Vector3<f64>, Vector3<f64>),
    /// Signed gap (negative: the node is inside the shape), m.
    pub gap: f64,
}

/// A pad's surface nodes in the world, with a tree over them (refitted, not rebuilt, as the pad
/// moves and deforms).
#[derive(Clone, Debug)]
pub struct PadSurface {
    /// Pad index (goes into the contact ids).
    pub pad: u32,
    /// Mesh node index of each surface node.
    pub nodes: Vec<usize>,
    /// Current world position of each surface node, m.
    pub positions: Vec<Vector3<f64>>,
    tree: Bvh<Aabb>,
}

impl PadSurface {
    /// Surface nodes `nodes` at `positions` (same order).
    pub fn new(pad: u32, nodes: Vec<usize>, positions: Vec<Vector3<f64>>) -> PadSurface {
        let prims: Vec<Vec<Vector3<f64>>> = positions.iter().map(|p| vec![*p]).collect();
        let tree = Bvh::build(&prims, 4);
        PadSurface { pad, nodes, positions, tree }
    }

    /// Moves the nodes (bone motion and deformation) and refits the tree.
    pub fn update(&mut self, positions: &[Vector3<f64>]) {
        self.positions.copy_from_slice(positions);
        let points = &self.positions;
        self.tree.refit_by(|k| Aabb { min: points[k], max: points[k] });
    }

    /// Indices (into `positions`) of the nodes inside `region`.
    pub fn nodes_in(&self, region: &Aabb, out: &mut Vec<usize>) {
        self.tree.leaves_overlapping(region, out);
        out.retain(|&k| region.overlaps(&Aabb { min: self.positions[k], max: self.positions[k] }));
    }

    /// Box around the surface.
    pub fn bounds(&self) -> Aabb {
        self.tree.root().copied().unwrap_or(Aabb::around(&[]))
    }

    /// Contacts of every node within `margin` of `shape` (placed at `pose`, world frame),
    /// appended to `out`; nodes are culled through the tree against the shape's box (a mesh's
    /// own box).
    /// `candidates` is scratch, reused between calls.
    #[allow(clippy::too_many_arguments)]
    pub fn contacts_with(
        &self,
        body: u32,
        geometry: u32,
        shape: &Shape,
        pose: &Pose,
        shape_box: &Aabb,
        margin: f64,
        candidates: &mut Vec<usize>,
        out: &mut Vec<NodeContact>,
    ) {
        if let Shape::Mesh(m) = shape {
            // The contact is the node's against this geometry, whichever triangle is nearest.
            return self.mesh_contacts(body, geometry, m.mesh(), pose, margin, candidates, out);
        }
        self.tree.leaves_overlapping(&shape_box.inflated(margin), candidates);
        candidates.sort_unstable();
        for &k in candidates.iter() {
            let p = self.positions[k];
            let (gap, normal) = signed_distance_placed(shape, pose, &p);
            if gap <= margin {
                out.push(NodeContact {
                    id: ContactId { pad: self.pad, node: self.nodes[k] as u32, body, geometry },
                    point: p - normal * gap,
                    normal,
                    tangents: tangents(&normal),
                    gap,
                });
            }
        }
    }
}

/// How deep below a mesh's surface (a rigid mesh, another pad's skin) a pad node is still found
/// (a node cannot sink further in one step at the margins and speeds a hand reaches), m.
pub const MESH_DEPTH: f64 = 5e-3;

impl PadSurface {
    /// Contacts of every node within `margin` of a closed mesh placed at `pose` (nodes already
    /// inside are found down to [`MESH_DEPTH`]), whichever triangle is nearest.
    #[allow(clippy::too_many_arguments)]
    fn mesh_contacts(&self, body: u32, geometry: u32, mesh: &TriMesh, pose: &Pose, margin: f64, near: &mut Vec<usize>, out: &mut Vec<NodeContact>) {
        self.nodes_in(&mesh.bounds().transformed(pose).inflated(margin), near);
        near.sort_unstable();
        let to_mesh = pose.inverse();
        for &k in near.iter() {
            let p = self.positions[k];
            if let Some((gap, point, normal, _)) = mesh.signed_distance(&to_mesh.transform_point(&p), margin.max(0.0) + MESH_DEPTH) {
                if gap <= margin {
                    let normal = pose.rotation * normal;
                    out.push(NodeContact {
                        id: ContactId { pad: self.pad, node: self.nodes[k] as u32, body, geometry },
                        point: pose.transform_point(&point),
                        normal,
                        tangents: tangents(&normal),
                        gap,
                    });
                }
            }
        }
    }
}

impl PadSurface {
    /// The nodes near another pad's skin. `skin` is at rest in its own frame, placed in the
    /// world at `skin_pose`; every node inside `region` that `keep` accepts and whose sampled
    /// distance (`grid`) may be within `cull` is searched up to `limit` (deep enough to find a
    /// node already inside), and `found(k, gap, point, normal, triangle)` gets it, point and
    /// normal in the skin's frame. `near` is scratch, reused between calls.
    #[allow(clippy::too_many_arguments)]
    pub fn near_skin(
        &self,
        region: &Aabb,
        skin_pose: &Pose,
        skin: &TriMesh,
        grid: &DistanceGrid,
        cull: f64,
        limit: f64,
        keep: impl Fn(usize) -> bool,
        near: &mut Vec<usize>,
        mut found: impl FnMut(usize, f64, Vector3<f64>, Vector3<f64>, usize),
    ) {
        self.nodes_in(region, near);
        near.sort_unstable();
        let to_skin = skin_pose.inverse();
        for k in near.iter().copied().filter(|&k| keep(k)) {
            let local = to_skin.transform_point(&self.positions[k]);
            if grid.lower_bound(&local) > cull {
                continue;
            }
            if let Some((gap, point, normal, triangle)) = skin.signed_distance(&local, limit) {
                found(k, gap, point, normal, triangle);
            }
        }
    }
}

/// World box of a placed shape.
pub fn shape_bounds(shape: &Shape, pose: &Pose) -> Aabb {
    if matches!(shape, Shape::HalfSpace) {
        // Unbounded: every pad is a candidate, and its nodes' distances are a dot product each.
        return Aabb { min: Vector3::repeat(f64::NEG_INFINITY), max: Vector3::repeat(f64::INFINITY) };
    }
    if let Shape::Mesh(m) = shape {
        return m.mesh().bounds().transformed(pose);
    }
    let local_half = match *shape {
        Shape::HalfSpace | Shape::Mesh(_) => unreachable!("handled above"),
        Shape::Sphere { radius } => Vector3::repeat(radius),
        Shape::Box { half_extents } => half_extents,
        Shape::Capsule { radius, half_length } => Vector3::new(half_length + radius, radius, radius),
        Shape::Cylinder { radius, half_length } => Vector3::new(half_length, radius, radius),
    };
    // |R| h bounds the rotated box.
    let half = pose.rotation.abs() * local_half;
    Aabb { min: pose.translation - half, max: pose.translation + half }
}

/// Buffers of [`reduce_contacts`], reused between calls.
#[derive(Clone, Debug, Default)]
pub struct ReduceScratch {
    /// (pad, body, geometry, contact index), sorted: the pairs' contacts grouped.
    by_pair: Vec<(u32, u32, u32, usize)>,
    /// (cell, contact index) of one crowded pair, sorted: its contacts grouped by cell.
    by_cell: Vec<((i64, i64), usize)>,
    keep: Vec<bool>,
}

/// Keeps at most one contact per `cell` × `cell` square of the contact plane for each
/// (pad, body, geometry) pair — the deepest, the first of equals — when a pair has more than
/// `max_per_pair`: a flat pad on a flat plate keeps its spread, not hundreds of redundant
/// points. Order is kept.
pub fn reduce_contacts(contacts: &mut Vec<NodeContact>, max_per_pair: usize, cell: f64, scratch: &mut ReduceScratch) {
    let ReduceScratch { by_pair, by_cell, keep } = scratch;
    by_pair.clear();
    by_pair.extend(contacts.iter().enumerate().map(|(i, c)| (c.id.pad, c.id.body, c.id.geometry, i)));
    by_pair.sort_unstable();
    keep.clear();
    keep.resize(contacts.len(), true);
    for group in by_pair.chunk_by(|x, y| (x.0, x.1, x.2) == (y.0, y.1, y.2)) {
        if group.len() <= max_per_pair {
            continue;
        }
        let (t1, t2) = tangents(&contacts[group[0].3].normal);
        by_cell.clear();
        by_cell.extend(group.iter().map(|&(.., i)| {
            let p = contacts[i].point;
            (((p.dot(&t1) / cell).floor() as i64, (p.dot(&t2) / cell).floor() as i64), i)
        }));
        by_cell.sort_unstable();
        for same_cell in by_cell.chunk_by(|x, y| x.0 == y.0) {
            // Indices ascend within a cell: the first of the deepest wins.
            let best = same_cell.iter().map(|&(_, i)| i).fold(same_cell[0].1, |b, i| if contacts[i].gap < contacts[b].gap { i } else { b });
            for &(_, i) in same_cell {
                keep[i] = i == best;
            }
        }
    }
    let mut k = 0;
    contacts.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}
