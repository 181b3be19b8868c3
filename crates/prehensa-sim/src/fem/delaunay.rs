//! Unstructured tetrahedral meshes by Delaunay tetrahedralization (Bowyer 1981; Watson 1981):
//! the kind of mesh the thesis's benchmarks used (its sphere of 180 nodes, 200 surface triangles
//! and 1 137 tetrahedra; Table IV.5's spheres and blocks), rebuilt here from a node count and a
//! seed, so their exact node and element counts can be met.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

use super::mesh::{MeshError, TetMesh};

fn orient(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    (b - a).dot(&(c - a).cross(&(d - a)))
}

/// Positive when `e` lies strictly inside the circumsphere of the positively oriented `(a, b, c, d)`.
fn in_sphere(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>, e: &Vector3<f64>) -> f64 {
    let rows = [a - e, b - e, c - e, d - e];
    let det3 = |p: &Vector3<f64>, q: &Vector3<f64>, r: &Vector3<f64>| p.dot(&q.cross(r));
    // det [r_i, |r_i|²] expanded along the lifted column; it is negative inside for a positive
    // orientation with this row order.
    let det = -rows[0].norm_squared() * det3(&rows[1], &rows[2], &rows[3]) + rows[1].norm_squared() * det3(&rows[0], &rows[2], &rows[3])
        - rows[2].norm_squared() * det3(&rows[0], &rows[1], &rows[3])
        + rows[3].norm_squared() * det3(&rows[0], &rows[1], &rows[2]);
    -det
}

/// Delaunay tetrahedra of `points` (each positively oriented), covering their convex hull; the
/// points must be in general position (no five on a sphere, no four on a plane), which random
/// or slightly perturbed points are.
pub fn delaunay(points: &[Vector3<f64>]) -> Result<Vec<[usize; 4]>, MeshError> {
    let n = points.len();
    if n < 4 || !points.iter().all(|p| p.iter().all(|x| x.is_finite())) {
        return Err(MeshError::Parameter(format!("Delaunay: expected at least 4 finite points, got {n}")));
    }
    let min = points.iter().fold(Vector3::repeat(f64::INFINITY), |m, p| m.inf(p));
    let max = points.iter().fold(Vector3::repeat(f64::NEG_INFINITY), |m, p| m.sup(p));
    let centre = (min + max) * 0.5;
    let size = (max - min).amax().max(f64::MIN_POSITIVE);
    // A tetrahedron around every point: far enough that its corners fall in no circumsphere of
    // the points' own Delaunay tetrahedra (checked: the result must tile the hull), near enough
    // that the in-sphere tests against its corners keep their precision.
    let far = 20.0 * size;
    let mut all: Vec<Vector3<f64>> = points.to_vec();
    all.extend(
        [Vector3::new(1.0, 1.0, 1.0), Vector3::new(1.0, -1.0, -1.0), Vector3::new(-1.0, 1.0, -1.0), Vector3::new(-1.0, -1.0, 1.0)].map(|d| centre + d * far),
    );
    let mut tets: Vec<[usize; 4]> = vec![[n, n + 1, n + 2, n + 3]];
    if orient(&all[n], &all[n + 1], &all[n + 2], &all[n + 3]) < 0.0 {
        tets[0].swap(2, 3);
    }
    let mut alive = vec![true];
    let mut faces: BTreeMap<[usize; 3], (usize, [usize; 3])> = BTreeMap::new();
    for p in 0..n {
        let x = all[p];
        faces.clear();
        let mut any = false;
        for t in 0..tets.len() {
            if !alive[t] {
                continue;
            }
            let [a, b, c, d] = tets[t];
            if in_sphere(&all[a], &all[b], &all[c], &all[d], &x) > 0.0 {
                alive[t] = false;
                any = true;
                for face in [[b, c, d], [a, d, c], [a, b, d], [a, c, b]] {
                    let mut key = face;
                    key.sort_unstable();
                    faces.entry(key).and_modify(|e| e.0 += 1).or_insert((1, face));
                }
            }
        }
        if !any {
            return Err(MeshError::Parameter(format!("Delaunay: point {p} lies in no circumsphere (a repeated point?)")));
        }
        for (count, face) in faces.values() {
            if *count == 1 {
                let mut t = [face[0], face[1], face[2], p];
                // Relative to the new point, which is near: fewer digits lost to the far corners.
                let o = orient(&all[p], &all[t[0]], &all[t[1]], &all[t[2]]);
                if o == 0.0 {
                    return Err(MeshError::Parameter(format!("Delaunay: point {p} is coplanar with a cavity face (points not in general position)")));
                }
                // orient(p, f0, f1, f2) = −orient(f0, f1, f2, p).
                if o > 0.0 {
                    t.swap(0, 1);
                }
                tets.push(t);
                alive.push(true);
            }
        }
        // Drop dead tetrahedra now and then: the scan is over the living ones.
        if alive.iter().filter(|a| !**a).count() > tets.len() / 2 {
            let kept: Vec<[usize; 4]> = tets.iter().zip(&alive).filter(|(_, a)| **a).map(|(t, _)| *t).collect();
            tets = kept;
            alive = vec![true; tets.len()];
        }
    }
    Ok(tets.into_iter().zip(alive).filter(|(t, a)| *a && t.iter().all(|&v| v < n)).map(|(t, _)| t).collect())
}

/// Full extents of the Table IV.5 blocks ("rectangles"; the thesis does not give them), m.
pub const TABLE_IV_5_BLOCK_SIZE: Vector3<f64> = Vector3::new(0.06, 0.04, 0.01);

/// Radius of the Table IV.5 spheres (not given by the thesis), m.
pub const TABLE_IV_5_SPHERE_RADIUS: f64 = 0.01;

/// Surface nodes of an unstructured ball of `nodes` in all, in the thesis sphere's proportion
/// (102 of its 180 on the skin, which its 200 triangles imply), scaled as `nodes^(2/3)`.
pub fn sphere_surface_nodes(nodes: usize) -> usize {
    ((102.0 * (nodes as f64 / 180.0).powf(2.0 / 3.0)).round() as usize).clamp(4, nodes)
}

/// The generator of a Table IV.5 mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableMeshKind {
    /// [`TetMesh::box_delaunay`] of [`TABLE_IV_5_BLOCK_SIZE`] (the thesis's "rectangles").
    Block,
    /// [`TetMesh::sphere_delaunay`] of [`TABLE_IV_5_SPHERE_RADIUS`], [`sphere_surface_nodes`] on
    /// the skin.
    Sphere,
}

/// One mesh of the thesis's Table IV.5 at its exact element count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableIv5Mesh {
    /// Generator.
    pub kind: TableMeshKind,
    /// Tetrahedra, as in the thesis.
    pub tets: usize,
    /// The thesis's node count (its mesher put more tetrahedra on a node than Delaunay does).
    pub thesis_nodes: usize,
    /// Our node count and seed giving exactly `tets` (found by
    /// `cargo run --release -p prehensa-sim --example thesis_mesh_seeds`).
    pub nodes: usize,
    /// Seed of the scattered nodes.
    pub seed: u64,
}

/// Table IV.5's blocks of 240 / 994 / 3 006 / 6 096 and spheres of 406 / 779 / 1 954 / 6 131
/// tetrahedra.
pub const TABLE_IV_5: [TableIv5Mesh; 8] = [
    TableIv5Mesh { kind: TableMeshKind::Block, tets: 240, thesis_nodes: 44, nodes: 49, seed: 7 },
    TableIv5Mesh { kind: TableMeshKind::Block, tets: 994, thesis_nodes: 154, nodes: 175, seed: 4 },
    TableIv5Mesh { kind: TableMeshKind::Block, tets: 3006, thesis_nodes: 453, nodes: 490, seed: 3 },
    TableIv5Mesh { kind: TableMeshKind::Block, tets: 6096, thesis_nodes: 940, nodes: 966, seed: 2 },
    TableIv5Mesh { kind: TableMeshKind::Sphere, tets: 406, thesis_nodes: 70, nodes: 107, seed: 1 },
    TableIv5Mesh { kind: TableMeshKind::Sphere, tets: 779, thesis_nodes: 108, nodes: 181, seed: 2 },
    TableIv5Mesh { kind: TableMeshKind::Sphere, tets: 1954, thesis_nodes: 274, nodes: 400, seed: 7 },
    TableIv5Mesh { kind: TableMeshKind::Sphere, tets: 6131, thesis_nodes: 861, nodes: 1125, seed: 8 },
];

impl TableIv5Mesh {
    /// The mesh.
    pub fn build(&self) -> Result<TetMesh, MeshError> {
        match self.kind {
            TableMeshKind::Block => TetMesh::box_delaunay(TABLE_IV_5_BLOCK_SIZE, self.nodes - 8, self.seed),
            TableMeshKind::Sphere => {
                let surface = sphere_surface_nodes(self.nodes);
                TetMesh::sphere_delaunay(TABLE_IV_5_SPHERE_RADIUS, surface, self.nodes - surface, self.seed)
            }
        }
    }
}

/// Random points at least `spacing` apart inside a region (`inside` says whether a point is in
/// it, `sample` draws a candidate); gives up on a point after many rejections.
fn scatter(
    count: usize,
    spacing: f64,
    existing: &[Vector3<f64>],
    rng: &mut rand_chacha::ChaCha8Rng,
    sample: impl Fn(&mut rand_chacha::ChaCha8Rng) -> Vector3<f64>,
) -> Result<Vec<Vector3<f64>>, MeshError> {
    let mut out: Vec<Vector3<f64>> = Vec::with_capacity(count);
    let mut tries = 0usize;
    while out.len() < count {
        tries += 1;
        if tries > 2000 * (count + 1) {
            return Err(MeshError::Parameter(format!("cannot place {count} nodes {spacing} m apart in the region")));
        }
        let p = sample(rng);
        if existing.iter().chain(&out).all(|q| (p - q).norm() >= spacing) {
            out.push(p);
        }
    }
    Ok(out)
}

impl TetMesh {
    /// An unstructured ball of `radius`: `surface` nodes on the sphere (a Fibonacci lattice,
    /// every one a hull vertex, so the skin has 2 · surface − 4 triangles) and `interior` nodes
    /// scattered inside by `seed`, joined by their Delaunay tetrahedra.
    pub fn sphere_delaunay(radius: f64, surface: usize, interior: usize, seed: u64) -> Result<TetMesh, MeshError> {
        if !(radius > 0.0 && radius.is_finite()) || surface < 4 {
            return Err(MeshError::Parameter(format!("unstructured sphere: radius {radius} must be positive and surface nodes ({surface}) at least 4")));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        // A radial jitter of a millionth keeps five surface nodes off one sphere (general
        // position); the nodes are put back on the sphere once the tetrahedra are known.
        let mut nodes: Vec<Vector3<f64>> = (0..surface)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / surface as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * i as f64;
                Vector3::new(r * phi.cos(), r * phi.sin(), z) * radius * (1.0 + 1e-6 * rng.random_range(-1.0..1.0))
            })
            .collect();
        // Interior nodes about as far apart as the skin's, kept half a spacing under it.
        let spacing = radius * (4.0 * std::f64::consts::PI / surface as f64).sqrt();
        let inner = radius - 0.5 * spacing;
        let placed = scatter(interior, 0.6 * spacing.min(inner * 2.0), &nodes, &mut rng, |rng| loop {
            let p = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            if p.norm() <= 1.0 {
                return p * inner;
            }
        })?;
        nodes.extend(placed);
        let tets = delaunay(&nodes)?;
        for p in nodes.iter_mut().take(surface) {
            *p *= radius / p.norm();
        }
        TetMesh::new(nodes, tets)
    }

    /// An unstructured block of full extents `size` (base at z = 0, centred in x and y, as
    /// [`TetMesh::box_mesh`]): its 8 corners and `interior` nodes scattered inside by `seed`,
    /// joined by their Delaunay tetrahedra.
    pub fn box_delaunay(size: Vector3<f64>, interior: usize, seed: u64) -> Result<TetMesh, MeshError> {
        if !size.iter().all(|s| *s > 0.0 && s.is_finite()) {
            return Err(MeshError::Parameter(format!("unstructured block: sizes {:?} must be positive", size.as_slice())));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let half = size * 0.5;
        let corners: Vec<Vector3<f64>> = (0..8)
            .map(|c: usize| {
                Vector3::new(if c & 1 == 0 { -half[0] } else { half[0] }, if c & 2 == 0 { -half[1] } else { half[1] }, if c & 4 == 0 { 0.0 } else { size[2] })
            })
            .collect();
        // The corners are four to a face and eight to a sphere: a jitter of a billionth puts
        // them in general position for the tetrahedralization, and they are put back after.
        let mut nodes: Vec<Vector3<f64>> = corners.iter().map(|c| c + Vector3::from_fn(|_, _| 1e-9 * size.amax() * rng.random_range(-1.0..1.0))).collect();
        let spacing = (size.product() / (interior + 8) as f64).cbrt();
        // Nodes kept a little inside the faces: four on one face plane would be degenerate.
        let margin = 0.05 * spacing.min(size.min() / 4.0);
        let placed = scatter(interior, 0.4 * spacing.min(size.min() / 2.0), &nodes, &mut rng, |rng| {
            Vector3::new(
                rng.random_range(-half[0] + margin..half[0] - margin),
                rng.random_range(-half[1] + margin..half[1] - margin),
                rng.random_range(margin..size[2] - margin),
            )
        })?;
        nodes.extend(placed);
        let tets = delaunay(&nodes)?;
        nodes[..8].copy_from_slice(&corners);
        // A tetrahedron of four corners of one face is flat once they are back: it lies in the
        // face, and dropping it leaves the face triangulated by its neighbours.
        let mean = size.product() / tets.len() as f64;
        let tets = tets.into_iter().filter(|t| orient(&nodes[t[0]], &nodes[t[1]], &nodes[t[2]], &nodes[t[3]]) / 6.0 > 1e-9 * mean).collect();
        TetMesh::new(nodes, tets)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delaunay_tetrahedra_fill_the_hull_and_are_empty() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let points: Vec<Vector3<f64>> =
            (0..120).map(|_| Vector3::new(rng.random_range(0.0..1.0), rng.random_range(0.0..2.0), rng.random_range(0.0..0.5))).collect();
        let tets = delaunay(&points).unwrap();
        // The empty-sphere property, checked by brute force.
        for t in &tets {
            assert!(orient(&points[t[0]], &points[t[1]], &points[t[2]], &points[t[3]]) > 0.0);
            for (i, p) in points.iter().enumerate() {
                if !t.contains(&i) {
                    assert!(in_sphere(&points[t[0]], &points[t[1]], &points[t[2]], &points[t[3]], p) <= 1e-12, "point {i} inside the sphere of {t:?}");
                }
            }
        }
        // They tile the convex hull: volumes add up to the hull's (parry3d's hull).
        let volume: f64 = tets.iter().map(|t| orient(&points[t[0]], &points[t[1]], &points[t[2]], &points[t[3]]) / 6.0).sum();
        let hull = crate::collision::trimesh::TriMesh::convex_hull(&points).unwrap();
        let hull_volume: f64 = hull.triangles().iter().map(|f| hull.vertices()[f[0]].dot(&hull.vertices()[f[1]].cross(&hull.vertices()[f[2]])) / 6.0).sum();
        assert!((volume - hull_volume).abs() < 1e-12 * hull_volume.abs().max(1.0), "{volume} vs {hull_volume}");
    }

    #[test]
    fn the_table_iv_5_meshes_have_the_thesis_element_counts() {
        for m in TABLE_IV_5 {
            let mesh = m.build().unwrap();
            assert_eq!((mesh.tets().len(), mesh.nodes().len()), (m.tets, m.nodes), "{m:?}");
        }
    }

    #[test]
    fn an_unstructured_ball_has_the_skin_euler_predicts() {
        let mesh = TetMesh::sphere_delaunay(0.01, 102, 78, 1).unwrap();
        assert_eq!(mesh.nodes().len(), 180);
        assert_eq!(mesh.boundary_faces().len(), 200);
        assert!(mesh.boundary_nodes().len() == 102);
        for v in mesh.boundary_nodes() {
            assert!((mesh.nodes()[v].norm() - 0.01).abs() < 1e-15);
        }
        // The volume of the inscribed polyhedron, a little under the ball's.
        let ball = 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
        assert!(mesh.volume() < ball && mesh.volume() > 0.9 * ball, "{}", mesh.volume());
        let block = TetMesh::box_delaunay(Vector3::new(0.06, 0.04, 0.02), 60, 2).unwrap();
        assert_eq!(block.nodes().len(), 68);
        assert!((block.volume() - 0.06 * 0.04 * 0.02).abs() < 1e-15);
    }
}
