//! The hand's side of collision detection: every pad's surface nodes carried by their bones
//! (and the pads' own deformation, when there is one), tested against the world's shapes through
//! the broad phase and the node narrow phase, each step.

use nalgebra::Vector3;
use prehensa_sim::collision::broad::sweep_and_prune;
use prehensa_sim::collision::narrow::{reduce_contacts, shape_bounds, ContactId, NodeContact, PadSurface};
use prehensa_sim::collision::tangents;
use prehensa_sim::collision::trimesh::{DistanceGrid, TriMesh};
use prehensa_sim::collision::Aabb;
use prehensa_sim::fem::FemError;
use prehensa_sim::kinematics::{forward_kinematics_into, KinematicsState};
use prehensa_sim::{Pose, Shape};

use crate::hand::Hand;

/// A rigid shape of the world (a press tool, the sheet, a back gauge…).
#[derive(Clone, Debug)]
pub struct WorldShape {
    /// Body id used in contact ids.
    pub body: u32,
    /// The shape.
    pub shape: Shape,
    /// Its pose in the world.
    pub pose: Pose,
}

/// A closed triangle mesh of the world (a press tool, a bent sheet, a convex hull), in its own
/// frame, placed at `pose`.
#[derive(Clone, Debug)]
pub struct WorldMesh {
    /// Body id used in contact ids.
    pub body: u32,
    /// The mesh, shared between worlds and steps.
    pub mesh: std::sync::Arc<TriMesh>,
    /// Its pose in the world.
    pub pose: Pose,
}

/// Contact-detection settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColliderOptions {
    /// Contacts are reported this far before touching, m.
    pub margin: f64,
    /// Above this many contacts for one pad–shape pair, keep the deepest per cell.
    pub max_per_pair: usize,
    /// Cell size of that reduction, m.
    pub reduction_cell: f64,
    /// Whether pads on different links are tested against each other.
    pub pad_pad: bool,
}

impl Default for ColliderOptions {
    fn default() -> Self {
        Self { margin: 1e-3, max_per_pair: 32, reduction_cell: 3e-3, pad_pad: true }
    }
}

/// How deep inside a mesh (another pad, a world mesh) a node is still found, m; a deeper
/// penetration is a failure of the contact solve, reported there.
const MAX_DEPTH: f64 = 5e-3;

/// Cell of the pads' distance grids, m.
const GRID_CELL: f64 = 1.5e-3;

/// Contacts between two pads carry this plus the other pad's index as their `body`.
pub const PAD_BODY_BASE: u32 = 1_000_000;

/// Per-stage wall-clock seconds of one detection.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ColliderTimings {
    /// Moving the pad nodes with their bones and refitting their trees.
    pub update: f64,
    /// Sweep and prune.
    pub broad: f64,
    /// Node–shape tests and reduction.
    pub narrow: f64,
}

/// One hand's pads ready for contact detection.
pub struct HandCollider {
    /// Link index of each pad.
    links: Vec<usize>,
    /// Rest positions of each pad's surface nodes in its link frame.
    local: Vec<Vec<Vector3<f64>>>,
    surfaces: Vec<PadSurface>,
    /// Each pad's skin (its boundary triangles over its surface nodes) in its link frame, for
    /// pad–pad contact: queried there, so bone motion needs no update (a pad deformation would
    /// update these vertices, in the same frame).
    skins: Vec<TriMesh>,
    /// Each pad's sampled distance in its link frame at rest: culls far nodes before the exact
    /// search (exact for pads that move with their bone; conservative while deformations stay
    /// below the grid's slack).
    grids: Vec<DistanceGrid>,
    /// Each pad's link pose in the world at the last detection.
    link_poses: Vec<Pose>,
    kinematics: KinematicsState,
    world: Vec<Vector3<f64>>,
    boxes: Vec<Aabb>,
    scratch: Vec<usize>,
    pairs: Vec<(usize, usize)>,
}

impl HandCollider {
    /// The colliders of a hand's pads (all surface nodes, fixed ones included: they carry the skin).
    pub fn new(hand: &Hand) -> Result<HandCollider, FemError> {
        let pads = hand.pads()?;
        let body = hand.multibody();
        let mut links = Vec::new();
        let mut local = Vec::new();
        let mut surfaces = Vec::new();
        let mut skins = Vec::new();
        let mut grids = Vec::new();
        for (i, p) in pads.iter().enumerate() {
            let nodes = p.mesh.boundary_nodes();
            let positions: Vec<Vector3<f64>> = nodes.iter().map(|&v| p.mesh.nodes()[v]).collect();
            let index_of = |v: usize| nodes.binary_search(&v).expect("boundary faces use boundary nodes");
            let triangles: Vec<[usize; 3]> = p.mesh.boundary_faces().iter().map(|f| f.map(index_of)).collect();
            let skin = TriMesh::new(positions.clone(), triangles);
            grids.push(DistanceGrid::new(&skin, GRID_CELL, GRID_CELL));
            skins.push(skin);
            links.push(body.body_index(&p.link).expect("pads sit on the hand's links"));
            surfaces.push(PadSurface::new(i as u32, nodes, positions.clone()));
            local.push(positions);
        }
        let link_poses = vec![Pose::identity(); links.len()];
        Ok(HandCollider { links, local, surfaces, skins, grids, link_poses, kinematics: KinematicsState::new(body), world: Vec::new(), boxes: Vec::new(), scratch: Vec::new(), pairs: Vec::new() })
    }

    /// Number of surface nodes over all pads.
    pub fn surface_nodes(&self) -> usize {
        self.local.iter().map(Vec::len).sum()
    }

    /// Contacts between the hand (palm at `palm_pose`, joints `q`) and the world's shapes and
    /// meshes.
    pub fn detect(&mut self, hand: &Hand, palm_pose: &Pose, q: &[f64], world: &[WorldShape], meshes: &[WorldMesh], options: &ColliderOptions, out: &mut Vec<NodeContact>) -> ColliderTimings {
        let mut t = ColliderTimings::default();
        let clock = std::time::Instant::now();
        forward_kinematics_into(hand.multibody(), q, &mut self.kinematics);
        for (k, surface) in self.surfaces.iter_mut().enumerate() {
            let pose = palm_pose.compose(&self.kinematics.poses[self.links[k]]);
            self.link_poses[k] = pose;
            self.world.clear();
            self.world.extend(self.local[k].iter().map(|p| pose.transform_point(p)));
            surface.update(&self.world);
        }
        let after_update = std::time::Instant::now();
        t.update = (after_update - clock).as_secs_f64();
        // Boxes: pads first, then the world's shapes. Pairs: pad–world, and pad–pad on different
        // links (the pads of one finger pressing on each other when it flexes).
        let n_pads = self.surfaces.len();
        self.boxes.clear();
        self.boxes.extend(self.surfaces.iter().map(|s| s.bounds()));
        self.boxes.extend(world.iter().map(|w| shape_bounds(&w.shape, &w.pose)));
        self.boxes.extend(meshes.iter().map(|m| m.mesh.bounds().transformed(&m.pose)));
        let links = &self.links;
        let pad_pad = options.pad_pad;
        sweep_and_prune(&self.boxes, options.margin, |a, b| a < n_pads && (b >= n_pads || (pad_pad && links[a] != links[b])), &mut self.scratch, &mut self.pairs);
        let after_broad = std::time::Instant::now();
        t.broad = (after_broad - after_update).as_secs_f64();
        out.clear();
        for &(pad, other) in &self.pairs {
            if other < n_pads {
                // Both ways: the nodes of each pad against the other's skin.
                for (a, b) in [(pad, other), (other, pad)] {
                    self.pad_on_pad(a, b, options.margin, out);
                }
                continue;
            }
            if other < n_pads + world.len() {
                let w = &world[other - n_pads];
                self.surfaces[pad].contacts_with(w.body, (other - n_pads) as u32, &w.shape, &w.pose, &self.boxes[other], options.margin, out);
            } else {
                let m = &meshes[other - n_pads - world.len()];
                self.surfaces[pad].contacts_with_mesh(m.body, &m.mesh, &m.pose, options.margin, MAX_DEPTH, out);
            }
        }
        reduce_contacts(out, options.max_per_pair, options.reduction_cell);
        t.narrow = after_broad.elapsed().as_secs_f64();
        t
    }

    /// Contacts of pad `a`'s surface nodes within `margin` of pad `b`'s skin.
    fn pad_on_pad(&self, a: usize, b: usize, margin: f64, out: &mut Vec<NodeContact>) {
        let surface = &self.surfaces[a];
        let pose_b = self.link_poses[b];
        // Look MAX_DEPTH deep so that a node already inside the other pad is still found.
        surface.near_skin(&self.boxes[b].inflated(margin), &pose_b, &self.skins[b], &self.grids[b], margin, margin.max(0.0) + MAX_DEPTH, |_| true, |k, gap, point, normal, triangle| {
            if gap <= margin {
                let (point, normal) = (pose_b.transform_point(&point), pose_b.rotation * normal);
                out.push(NodeContact {
                    id: ContactId { pad: a as u32, node: surface.nodes[k] as u32, body: PAD_BODY_BASE + b as u32, geometry: triangle as u32 },
                    point,
                    normal,
                    tangents: tangents(&normal),
                    gap,
                });
            }
        });
    }
}
