//! Bounding-volume hierarchies over primitives (triangles, pad nodes…): binary trees built top
//! down with the thesis's split (§IV.2.4.2: principal axes of the primitives' barycentres from a
//! PCA, primitives sent left or right by the sign of their barycentre's coordinate along the first
//! axis, the next axis tried if one side is empty), refitted bottom up when the primitives move
//! (deforming pads: no rebuild), and traversed against each other for overlapping leaf pairs.
//!
//! Two volume types: axis-aligned boxes (the default, and what the thesis concluded it needed)
//! and the thesis's bounding spheres (smallest enclosing ball, Welzl/Gärtner) for comparison.
//! Every node's volume contains its children's, so a pair is reported exactly when the two
//! leaves' volumes overlap.

use nalgebra::{Matrix3, Vector3};

use super::stack::InlineStack;
use super::volumes::{enclosing_ball, Aabb, Ball};

/// A bounding volume a tree can be built of.
pub trait Volume: Clone + std::fmt::Debug {
    /// The volume around a set of points.
    fn around(points: &[Vector3<f64>]) -> Self;
    /// Whether two volumes overlap (touching counts).
    fn overlaps(&self, other: &Self) -> bool;
    /// The volume grown by `margin` on every side.
    fn inflated(&self, margin: f64) -> Self;
    /// A volume containing both (exact for boxes; the smallest ball around both balls).
    fn union(&self, other: &Self) -> Self;
}

impl Volume for Aabb {
    fn around(points: &[Vector3<f64>]) -> Self {
        Aabb::around(points)
    }
    fn overlaps(&self, other: &Self) -> bool {
        Aabb::overlaps(self, other)
    }
    fn inflated(&self, margin: f64) -> Self {
        Aabb::inflated(self, margin)
    }
    fn union(&self, other: &Self) -> Self {
        Aabb::union(self, other)
    }
}

impl Volume for Ball {
    fn around(points: &[Vector3<f64>]) -> Self {
        enclosing_ball(points)
    }
    fn overlaps(&self, other: &Self) -> bool {
        (self.centre - other.centre).norm() <= self.radius + other.radius
    }
    fn inflated(&self, margin: f64) -> Self {
        Ball { centre: self.centre, radius: self.radius + margin }
    }
    fn union(&self, other: &Self) -> Self {
        Ball::union(self, other)
    }
}

/// One node: a leaf holds primitives `[first, first + count)` of the tree's order; an inner node
/// has two children.
#[derive(Clone, Debug)]
struct Node<V> {
    volume: V,
    first: usize,
    count: usize,
    children: Option<(usize, usize)>,
}

/// A bounding-volume tree over primitives given by their vertex lists.
#[derive(Clone, Debug)]
pub struct Bvh<V: Volume> {
    nodes: Vec<Node<V>>,
    /// Primitive indices in leaf order.
    order: Vec<usize>,
    max_leaf: usize,
}

/// Barycentres' principal axes (eigenvectors of their covariance), largest spread first.
fn principal_axes(centres: &[Vector3<f64>]) -> [Vector3<f64>; 3] {
    let n = centres.len().max(1) as f64;
    let mean = centres.iter().fold(Vector3::zeros(), |s, c| s + c) / n;
    let cov = centres.iter().fold(Matrix3::zeros(), |s, c| {
        let d = c - mean;
        s + d * d.transpose()
    }) / n;
    let eig = cov.symmetric_eigen();
    let mut idx = [0, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    idx.map(|i| eig.eigenvectors.column(i).into_owned())
}

impl<V: Volume> Bvh<V> {
    /// Builds the tree over `primitives` (each a list of vertex positions), leaves of at most
    /// `max_leaf` primitives.
    pub fn build(primitives: &[Vec<Vector3<f64>>], max_leaf: usize) -> Bvh<V> {
        let max_leaf = max_leaf.max(1);
        let centres: Vec<Vector3<f64>> = primitives.iter().map(|p| p.iter().fold(Vector3::zeros(), |s, v| s + v) / p.len().max(1) as f64).collect();
        let mut tree = Bvh { nodes: Vec::new(), order: (0..primitives.len()).collect(), max_leaf };
        if !primitives.is_empty() {
            tree.build_node(primitives, &centres, 0, primitives.len());
        }
        tree
    }

    fn volume_of(&self, primitives: &[Vec<Vector3<f64>>], first: usize, count: usize) -> V {
        let pts: Vec<Vector3<f64>> = self.order[first..first + count].iter().flat_map(|&p| primitives[p].iter().copied()).collect();
        V::around(&pts)
    }

    fn build_node(&mut self, primitives: &[Vec<Vector3<f64>>], centres: &[Vector3<f64>], first: usize, count: usize) -> usize {
        let id = self.nodes.len();
        let volume = self.volume_of(primitives, first, count);
        self.nodes.push(Node { volume, first, count, children: None });
        if count <= self.max_leaf {
            return id;
        }
        let slice: Vec<Vector3<f64>> = self.order[first..first + count].iter().map(|&p| centres[p]).collect();
        let mean = slice.iter().fold(Vector3::zeros(), |s, c| s + c) / count as f64;
        let mut split = None;
        for axis in principal_axes(&slice) {
            let left = self.order[first..first + count].iter().filter(|&&p| (centres[p] - mean).dot(&axis) < 0.0).count();
            if left > 0 && left < count {
                split = Some((axis, left));
                break;
            }
        }
        // Coincident barycentres on every axis: split the list in half.
        let (axis, left) = split.unwrap_or((Vector3::zeros(), count / 2));
        if axis != Vector3::zeros() {
            // Partition in place, keeping the relative order (deterministic).
            let (mut lo, mut hi): (Vec<usize>, Vec<usize>) = self.order[first..first + count].iter().partition(|&&p| (centres[p] - mean).dot(&axis) < 0.0);
            lo.append(&mut hi);
            self.order[first..first + count].copy_from_slice(&lo);
        }
        let a = self.build_node(primitives, centres, first, left);
        let b = self.build_node(primitives, centres, first + left, count - left);
        self.nodes[id].children = Some((a, b));
        // Keep the hierarchy nested: a smallest ball around a node's points need not contain its
        // children's balls, so grow it to (boxes are nested already).
        let nested = self.nodes[id].volume.union(&self.nodes[a].volume).union(&self.nodes[b].volume);
        self.nodes[id].volume = nested;
        id
    }

    /// Recomputes every volume bottom up for moved primitives (same topology, no rebuild):
    /// leaves from their primitives, inner nodes as the union of their children (exact for boxes;
    /// for balls, looser than a rebuild's smallest ball, as refitting trades tightness for speed).
    pub fn refit(&mut self, primitives: &[Vec<Vector3<f64>>]) {
        // Children always come after their parent: walk backwards.
        for id in (0..self.nodes.len()).rev() {
            let volume = match self.nodes[id].children {
                None => self.volume_of(primitives, self.nodes[id].first, self.nodes[id].count),
                Some((a, b)) => self.nodes[a].volume.union(&self.nodes[b].volume),
            };
            self.nodes[id].volume = volume;
        }
    }

    /// Like [`Bvh::refit`], with each primitive's volume given by `volume_of` (no allocation).
    pub fn refit_by(&mut self, volume_of: impl Fn(usize) -> V) {
        for id in (0..self.nodes.len()).rev() {
            let volume = match self.nodes[id].children {
                None => {
                    let (first, count) = (self.nodes[id].first, self.nodes[id].count);
                    let mut v = volume_of(self.order[first]);
                    for &p in &self.order[first + 1..first + count] {
                        v = v.union(&volume_of(p));
                    }
                    v
                }
                Some((a, b)) => self.nodes[a].volume.union(&self.nodes[b].volume),
            };
            self.nodes[id].volume = volume;
        }
    }

    /// The primitive minimising `exact` (and its value), by branch and bound: `lower_bound` of a
    /// volume must not exceed `exact` of any primitive inside it. Searches only below `limit`.
    pub fn nearest(&self, lower_bound: impl Fn(&V) -> f64, mut exact: impl FnMut(usize) -> f64, limit: f64) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        let mut bound = limit;
        if self.nodes.is_empty() {
            return None;
        }
        let mut stack: InlineStack<(f64, usize), 128> = InlineStack::with((lower_bound(&self.nodes[0].volume), 0usize));
        while let Some((lb, i)) = stack.pop() {
            if lb > bound {
                continue;
            }
            let node = &self.nodes[i];
            match node.children {
                None => {
                    for &p in &self.order[node.first..node.first + node.count] {
                        let d = exact(p);
                        if d < bound || (d == bound && best.is_none_or(|(q, _)| p < q)) {
                            bound = d;
                            best = Some((p, d));
                        }
                    }
                }
                Some((a, b)) => {
                    let (la, lb2) = (lower_bound(&self.nodes[a].volume), lower_bound(&self.nodes[b].volume));
                    // Visit the closer child first (pushed last).
                    if la <= lb2 {
                        stack.push((lb2, b));
                        stack.push((la, a));
                    } else {
                        stack.push((la, a));
                        stack.push((lb2, b));
                    }
                }
            }
        }
        best
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the tree is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Depth of the deepest leaf (root = 1).
    pub fn depth(&self) -> usize {
        fn d<V>(nodes: &[Node<V>], id: usize) -> usize {
            match nodes[id].children {
                None => 1,
                Some((a, b)) => 1 + d(nodes, a).max(d(nodes, b)),
            }
        }
        if self.nodes.is_empty() {
            0
        } else {
            d(&self.nodes, 0)
        }
    }

    /// The root volume.
    pub fn root(&self) -> Option<&V> {
        self.nodes.first().map(|n| &n.volume)
    }

    /// Primitives whose leaf volume overlaps `query` (unsorted), into `out` (cleared first).
    pub fn leaves_overlapping(&self, query: &V, out: &mut Vec<usize>) {
        out.clear();
        if self.nodes.is_empty() {
            return;
        }
        let mut stack: InlineStack<usize, 128> = InlineStack::with(0);
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i];
            if !node.volume.overlaps(query) {
                continue;
            }
            match node.children {
                None => out.extend_from_slice(&self.order[node.first..node.first + node.count]),
                Some((a, b)) => {
                    stack.push(a);
                    stack.push(b);
                }
            }
        }
    }

    /// Every pair of primitives `(a in self, b in other)` whose leaf volumes, grown by `margin`,
    /// overlap — the candidates a narrow phase then tests. `other` may be `self` (self-collision:
    /// pairs are then reported once, `a < b`).
    pub fn overlapping_pairs(&self, other: &Bvh<V>, margin: f64, out: &mut Vec<(usize, usize)>) {
        out.clear();
        if self.nodes.is_empty() || other.nodes.is_empty() {
            return;
        }
        let same = std::ptr::eq(self, other);
        let mut stack = vec![(0usize, 0usize)];
        while let Some((i, j)) = stack.pop() {
            let (a, b) = (&self.nodes[i], &other.nodes[j]);
            if !a.volume.inflated(margin).overlaps(&b.volume) {
                continue;
            }
            match (a.children, b.children) {
                (None, None) => {
                    for &p in &self.order[a.first..a.first + a.count] {
                        for &q in &other.order[b.first..b.first + b.count] {
                            if !same || p < q {
                                out.push((p, q));
                            }
                        }
                    }
                }
                (Some((a1, a2)), None) => stack.extend([(a1, j), (a2, j)]),
                (None, Some((b1, b2))) => stack.extend([(i, b1), (i, b2)]),
                (Some((a1, a2)), Some((b1, b2))) => {
                    // Descend the larger node (by primitive count) first.
                    if a.count >= b.count {
                        stack.extend([(a1, j), (a2, j)]);
                    } else {
                        stack.extend([(i, b1), (i, b2)]);
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}
