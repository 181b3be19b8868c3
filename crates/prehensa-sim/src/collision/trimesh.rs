//! Closed triangle meshes (press tools, a bent sheet, a deformed pad's skin) as shapes: signed
//! distance from a point through a box tree and angle-weighted pseudonormals (Bærentzen &
//! Aanæs 2005: the sign of `(p − c) · n` at the closest feature is exact for closed, consistently
//! oriented meshes), closest points on triangles after Ericson, *Real-Time Collision Detection*,
//! §5.1.5.

use nalgebra::Vector3;

use super::bvh::Bvh;
use super::volumes::Aabb;

/// Which part of a triangle a closest point lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Feature {
    Vertex(usize),
    Edge(usize, usize),
    Face,
}

/// Closest point on triangle `(a, b, c)` to `p`, and the feature it lies on (indices 0–2).
fn closest_on_triangle(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> (Vector3<f64>, Feature) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, Feature::Vertex(0));
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3)), Feature::Edge(0, 1));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6)), Feature::Edge(0, 2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), Feature::Edge(1, 2));
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom), Feature::Face)
}

/// A closed, outward-oriented triangle mesh with a tree for distance queries.
#[derive(Clone, Debug)]
pub struct TriMesh {
    vertices: Vec<Vector3<f64>>,
    triangles: Vec<[usize; 3]>,
    face_normals: Vec<Vector3<f64>>,
    vertex_normals: Vec<Vector3<f64>>,
    /// Edge slot of each triangle's edges (0–1, 1–2, 2–0), into `edge_normals`.
    edge_slots: Vec<[usize; 3]>,
    edge_normals: Vec<Vector3<f64>>,
    tree: Bvh<Aabb>,
}

impl TriMesh {
    /// A mesh from vertices and outward-oriented triangles (the caller guarantees it is closed).
    pub fn new(vertices: Vec<Vector3<f64>>, triangles: Vec<[usize; 3]>) -> TriMesh {
        // Number the edges once; the pseudonormals are then recomputed without lookups.
        let mut slots = std::collections::BTreeMap::new();
        let edge_slots: Vec<[usize; 3]> = triangles
            .iter()
            .map(|t| {
                std::array::from_fn(|k| {
                    let (i, j) = (t[k], t[(k + 1) % 3]);
                    let n = slots.len();
                    *slots.entry((i.min(j), i.max(j))).or_insert(n)
                })
            })
            .collect();
        let edges = slots.len();
        let mut mesh = TriMesh {
            vertices,
            triangles,
            face_normals: Vec::new(),
            vertex_normals: Vec::new(),
            edge_slots,
            edge_normals: vec![Vector3::zeros(); edges],
            tree: Bvh::build(&[], 1),
        };
        mesh.recompute();
        let prims: Vec<Vec<Vector3<f64>>> = mesh.triangles.iter().map(|t| t.iter().map(|&v| mesh.vertices[v]).collect()).collect();
        mesh.tree = Bvh::build(&prims, 2);
        mesh
    }

    /// The convex hull of points as a closed, outward-oriented mesh (hull by parry3d); `None` for
    /// fewer than four affinely independent points.
    pub fn convex_hull(points: &[Vector3<f64>]) -> Option<TriMesh> {
        use parry3d_f64::math::Vector as PVec;
        if points.len() < 4 || !points.iter().all(|p| p.iter().all(|x| x.is_finite())) {
            return None;
        }
        let input: Vec<PVec> = points.iter().map(|p| PVec::new(p[0], p[1], p[2])).collect();
        let (vertices, faces) = parry3d_f64::transformation::convex_hull(&input);
        if faces.len() < 4 {
            return None;
        }
        let vertices: Vec<Vector3<f64>> = vertices.iter().map(|v| Vector3::new(v.x, v.y, v.z)).collect();
        let mut triangles: Vec<[usize; 3]> = faces.iter().map(|f| f.map(|i| i as usize)).collect();
        // Orient every face away from the centroid (whatever the hull routine's convention).
        let centre = vertices.iter().fold(Vector3::zeros(), |s, v| s + v) / vertices.len() as f64;
        for t in &mut triangles {
            let n = (vertices[t[1]] - vertices[t[0]]).cross(&(vertices[t[2]] - vertices[t[0]]));
            if n.dot(&(vertices[t[0]] - centre)) < 0.0 {
                t.swap(1, 2);
            }
        }
        Some(TriMesh::new(vertices, triangles))
    }

    /// Moves the vertices (a deforming skin) and refits the tree and normals.
    pub fn update(&mut self, vertices: &[Vector3<f64>]) {
        self.vertices.copy_from_slice(vertices);
        self.recompute();
        let (v, t) = (&self.vertices, &self.triangles);
        self.tree.refit_by(|k| Aabb::around(&[v[t[k][0]], v[t[k][1]], v[t[k][2]]]));
    }

    fn recompute(&mut self) {
        let v = &self.vertices;
        self.face_normals.clear();
        self.face_normals.extend(self.triangles.iter().map(|t| (v[t[1]] - v[t[0]]).cross(&(v[t[2]] - v[t[0]])).normalize()));
        self.vertex_normals.clear();
        self.vertex_normals.resize(v.len(), Vector3::zeros());
        self.edge_normals.iter_mut().for_each(|e| *e = Vector3::zeros());
        for (f, t) in self.triangles.iter().enumerate() {
            let n = self.face_normals[f];
            for k in 0..3 {
                let (i, j, l) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let angle = (v[j] - v[i]).normalize().dot(&(v[l] - v[i]).normalize()).clamp(-1.0, 1.0).acos();
                self.vertex_normals[i] += n * angle;
                self.edge_normals[self.edge_slots[f][k]] += n;
            }
        }
    }

    /// Vertices, m.
    pub fn vertices(&self) -> &[Vector3<f64>] {
        &self.vertices
    }

    /// Triangles.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// Box around the mesh.
    pub fn bounds(&self) -> Aabb {
        self.tree.root().copied().unwrap_or(Aabb::around(&[]))
    }

    /// Signed distance (negative inside), the closest point, the outward normal there (the
    /// direction from the closest point to `p`, or the pseudonormal when `p` is on the surface),
    /// and the triangle; `None` if no triangle is closer than `limit`.
    pub fn signed_distance(&self, p: &Vector3<f64>, limit: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>, usize)> {
        let (v, t) = (&self.vertices, &self.triangles);
        let (tri, dist) =
            self.tree.nearest(|b: &Aabb| b.distance_to(p), |k| (closest_on_triangle(p, &v[t[k][0]], &v[t[k][1]], &v[t[k][2]]).0 - p).norm(), limit)?;
        let (c, feature) = closest_on_triangle(p, &v[t[tri][0]], &v[t[tri][1]], &v[t[tri][2]]);
        let pseudo = match feature {
            Feature::Face => self.face_normals[tri],
            Feature::Vertex(k) => self.vertex_normals[t[tri][k]],
            // Edges 0–1, 1–2, 2–0 are slots 0, 1, 2; the closest-point routine names them (0, 1), (1, 2), (0, 2).
            Feature::Edge(a, b) => {
                self.edge_normals[self.edge_slots[tri][match (a, b) {
                    (0, 1) => 0,
                    (1, 2) => 1,
                    _ => 2,
                }]]
            }
        };
        let d = p - c;
        let sign = if d.dot(&pseudo) < 0.0 { -1.0 } else { 1.0 };
        let normal = if dist > 1e-14 { d / dist * sign } else { pseudo.normalize() };
        Some((sign * dist, c, normal, tri))
    }
}

/// A sampled signed distance of a mesh on a regular grid (in the mesh's frame), for cheap
/// conservative culling: distance is 1-Lipschitz, so a trilinear sample `s` at a point means the
/// true distance is at least `s − √3 · cell` (the interpolation error of a 1-Lipschitz field on a
/// cell is below its diagonal).
#[derive(Clone, Debug)]
pub struct DistanceGrid {
    /// The mesh's own box: outside the grid, the distance to it bounds the mesh distance.
    mesh_box: Aabb,
    origin: Vector3<f64>,
    cell: f64,
    dims: [usize; 3],
    values: Vec<f64>,
}

impl DistanceGrid {
    /// Samples `mesh` over its box grown by `pad`, with cells of `cell`.
    pub fn new(mesh: &TriMesh, cell: f64, pad: f64) -> DistanceGrid {
        let b = mesh.bounds().inflated(pad);
        let dims = [0, 1, 2].map(|i| (((b.max[i] - b.min[i]) / cell).ceil() as usize).max(1) + 1);
        let mut values = Vec::with_capacity(dims[0] * dims[1] * dims[2]);
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let p = b.min + Vector3::new(i as f64, j as f64, k as f64) * cell;
                    values.push(mesh.signed_distance(&p, f64::INFINITY).map_or(f64::INFINITY, |r| r.0));
                }
            }
        }
        DistanceGrid { mesh_box: mesh.bounds(), origin: b.min, cell, dims, values }
    }

    /// A lower bound of the signed distance at `p` (mesh frame); outside the grid, the distance
    /// to the mesh's box.
    pub fn lower_bound(&self, p: &Vector3<f64>) -> f64 {
        let u = (p - self.origin) / self.cell;
        let mut base = [0usize; 3];
        let mut frac = [0.0; 3];
        for a in 0..3 {
            if !(u[a] >= 0.0 && u[a] <= (self.dims[a] - 1) as f64) {
                return self.mesh_box.distance_to(p);
            }
            let f = u[a].floor().min((self.dims[a] - 2) as f64).max(0.0);
            base[a] = f as usize;
            frac[a] = u[a] - f;
        }
        let at = |i: usize, j: usize, k: usize| self.values[(base[0] + i) + self.dims[0] * ((base[1] + j) + self.dims[1] * (base[2] + k))];
        let mut s = 0.0;
        for (i, wi) in [(0, 1.0 - frac[0]), (1, frac[0])] {
            for (j, wj) in [(0, 1.0 - frac[1]), (1, frac[1])] {
                for (k, wk) in [(0, 1.0 - frac[2]), (1, frac[2])] {
                    s += wi * wj * wk * at(i, j, k);
                }
            }
        }
        s - 3f64.sqrt() * self.cell
    }
}
