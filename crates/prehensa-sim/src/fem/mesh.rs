//! Linear tetrahedral meshes: procedural generators (box, ball, ellipsoid, cylindrical shell),
//! validation, quality measures and the boundary surface.
//!
//! Generators start from a structured grid whose cubes are split into six tetrahedra around a
//! main diagonal (Kuhn / Freudenthal subdivision: the split of every face matches its
//! neighbour's, so the mesh is conforming) and map it onto the shape.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use thiserror::Error;

/// A problem that makes a mesh unusable.
#[derive(Debug, Error, PartialEq)]
pub enum MeshError {
    /// A tetrahedron refers to a node that does not exist.
    #[error("tetrahedron {tet} refers to node {node}, but the mesh has {nodes} nodes")]
    BadIndex {
        /// Offending tetrahedron.
        tet: usize,
        /// The index it holds.
        node: usize,
        /// Number of nodes.
        nodes: usize,
    },
    /// A tetrahedron with zero or negative volume.
    #[error("tetrahedron {tet} is inverted or flat (signed volume {volume:.3e} m³)")]
    Inverted {
        /// Offending tetrahedron.
        tet: usize,
        /// Its signed volume.
        volume: f64,
    },
    /// The boundary is not a closed 2-manifold.
    #[error("the boundary is not a closed manifold: edge ({0}, {1}) is shared by {2} boundary faces (expected 2)")]
    NonManifold(usize, usize, usize),
    /// A face shared by more than two tetrahedra.
    #[error("face ({0}, {1}, {2}) is shared by more than two tetrahedra")]
    OvershareFace(usize, usize, usize),
    /// Coordinates that are not finite.
    #[error("node {0} has non-finite coordinates")]
    NonFinite(usize),
    /// A generator parameter out of range.
    #[error("{0}")]
    Parameter(String),
    /// A mesh file that cannot be read.
    #[error("{file}: {what}")]
    File {
        /// The file.
        file: String,
        /// What is wrong, with the line where it applies.
        what: String,
    },
}

/// Shape quality of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshQuality {
    /// Smallest dihedral angle over all tetrahedra, degrees (70.5° for a regular one).
    pub min_dihedral_deg: f64,
    /// Largest dihedral angle, degrees.
    pub max_dihedral_deg: f64,
    /// Smallest radius ratio `3 r_in / r_circ` (1 for a regular tetrahedron, 0 for a flat one).
    pub min_radius_ratio: f64,
    /// Mean radius ratio.
    pub mean_radius_ratio: f64,
}

/// A tetrahedral mesh with validated, positively oriented tetrahedra.
#[derive(Clone, Debug, PartialEq)]
pub struct TetMesh {
    nodes: Vec<Vector3<f64>>,
    tets: Vec<[usize; 4]>,
}

/// The six tetrahedra of a unit cube around its (0,0,0)–(1,1,1) diagonal, as corner indices
/// `i + 2j + 4k`.
const KUHN: [[usize; 4]; 6] = [[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]];

fn signed_volume(p: &[Vector3<f64>; 4]) -> f64 {
    (p[1] - p[0]).cross(&(p[2] - p[0])).dot(&(p[3] - p[0])) / 6.0
}

/// A structured grid of `n = (nx, ny, nz)` cells mapped by `map` from grid coordinates in
/// `[0, nx] × [0, ny] × [0, nz]`; tetrahedra are reoriented to positive volume. With `mirrored`,
/// the split of each octant is the mirror image of the first's, so that every cell's diagonal
/// points away from the grid centre (a conforming split when every `n` is even).
fn structured(n: [usize; 3], mirrored: bool, map: impl Fn(f64, f64, f64) -> Vector3<f64>) -> (Vec<Vector3<f64>>, Vec<[usize; 4]>) {
    let [nx, ny, nz] = n;
    let id = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(map(i as f64, j as f64, k as f64));
            }
        }
    }
    let mut tets = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let flip = |cell: usize, cells: usize| mirrored && 2 * cell + 1 < cells;
                let (fx, fy, fz) = (flip(i, nx), flip(j, ny), flip(k, nz));
                let bit = |c: usize, shift: usize, f: bool| ((c >> shift) & 1) ^ (f as usize);
                let corner = |c: usize| id(i + bit(c, 0, fx), j + bit(c, 1, fy), k + bit(c, 2, fz));
                for t in KUHN {
                    tets.push(t.map(corner));
                }
            }
        }
    }
    (nodes, tets)
}

/// Drops nodes no tetrahedron uses (and merges nodes closer than `tol`), renumbering.
fn compact(nodes: Vec<Vector3<f64>>, tets: Vec<[usize; 4]>, tol: f64) -> (Vec<Vector3<f64>>, Vec<[usize; 4]>) {
    // Merge coincident nodes through a rounded-coordinate key (deterministic: BTreeMap).
    let key = |p: &Vector3<f64>| ((p[0] / tol).round() as i64, (p[1] / tol).round() as i64, (p[2] / tol).round() as i64);
    let mut canonical: BTreeMap<(i64, i64, i64), usize> = BTreeMap::new();
    let mut remap = vec![usize::MAX; nodes.len()];
    let mut used = vec![false; nodes.len()];
    for t in &tets {
        for &v in t {
            used[v] = true;
        }
    }
    let mut out = Vec::new();
    for (i, p) in nodes.iter().enumerate() {
        if !used[i] {
            continue;
        }
        let k = key(p);
        let idx = *canonical.entry(k).or_insert_with(|| {
            out.push(*p);
            out.len() - 1
        });
        remap[i] = idx;
    }
    let tets = tets
        .into_iter()
        .map(|t| t.map(|v| remap[v]))
        .filter(|t| {
            // A cell collapsed by the merge (e.g. at a shell's axis) is dropped.
            t[0] != t[1] && t[0] != t[2] && t[0] != t[3] && t[1] != t[2] && t[1] != t[3] && t[2] != t[3]
        })
        .collect();
    (out, tets)
}

/// Maps a point of the cube `[-1, 1]³` onto the unit ball: the cube shell through the point
/// (radius `|u|∞`) goes to the sphere of that radius by the "spherified cube" map, which keeps
/// cells far more even than a radial projection.
pub(super) fn cube_to_ball(u: Vector3<f64>) -> Vector3<f64> {
    let s = u.amax();
    if s < 1e-15 {
        return u;
    }
    let (x, y, z) = (u[0] / s, u[1] / s, u[2] / s);
    let (x2, y2, z2) = (x * x, y * y, z * z);
    s * Vector3::new(
        x * (1.0 - y2 / 2.0 - z2 / 2.0 + y2 * z2 / 3.0).sqrt(),
        y * (1.0 - z2 / 2.0 - x2 / 2.0 + z2 * x2 / 3.0).sqrt(),
        z * (1.0 - x2 / 2.0 - y2 / 2.0 + x2 * y2 / 3.0).sqrt(),
    )
}

impl TetMesh {
    /// A mesh from nodes and tetrahedra; checks indices, finiteness, orientation (reorienting
    /// negative tetrahedra, refusing flat ones) and the manifoldness of the boundary.
    pub fn new(nodes: Vec<Vector3<f64>>, tets: Vec<[usize; 4]>) -> Result<TetMesh, MeshError> {
        if let Some(i) = nodes.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(MeshError::NonFinite(i));
        }
        let scale = nodes.iter().fold(0.0_f64, |m, p| m.max(p.amax())).max(1e-300);
        let mut tets = tets;
        for (i, t) in tets.iter_mut().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| v >= nodes.len()) {
                return Err(MeshError::BadIndex { tet: i, node: v, nodes: nodes.len() });
            }
            let vol = signed_volume(&t.map(|v| nodes[v]));
            if vol.abs() <= 1e-12 * scale * scale * scale {
                return Err(MeshError::Inverted { tet: i, volume: vol });
            }
            if vol < 0.0 {
                t.swap(2, 3);
            }
        }
        let mesh = TetMesh { nodes, tets };
        mesh.check_boundary()?;
        Ok(mesh)
    }

    /// Like [`TetMesh::new`] but refusing negatively oriented tetrahedra instead of flipping them
    /// (for meshes read from files, where an inverted element is an error of the mesher).
    pub fn new_strict(nodes: Vec<Vector3<f64>>, tets: Vec<[usize; 4]>) -> Result<TetMesh, MeshError> {
        for (i, t) in tets.iter().enumerate() {
            if t.iter().all(|&v| v < nodes.len()) {
                let vol = signed_volume(&t.map(|v| nodes[v]));
                if vol < 0.0 {
                    return Err(MeshError::Inverted { tet: i, volume: vol });
                }
            }
        }
        TetMesh::new(nodes, tets)
    }

    /// A box of full extents `size`, base at z = 0, top at z = size_z, centred in x and y,
    /// with cells of about `spacing`.
    pub fn box_mesh(size: Vector3<f64>, spacing: f64) -> Result<TetMesh, MeshError> {
        if !(size.iter().all(|s| *s > 0.0) && spacing > 0.0) {
            return Err(MeshError::Parameter(format!("box: size {:?} and spacing {spacing} must be positive", size.as_slice())));
        }
        let n = [0, 1, 2].map(|i| ((size[i] / spacing).round() as usize).max(1));
        if n.iter().product::<usize>() > 2_000_000 {
            return Err(MeshError::Parameter(format!("box: {n:?} cells is more than 2 million")));
        }
        let (nodes, tets) =
            structured(n, false, |i, j, k| Vector3::new(size[0] * (i / n[0] as f64 - 0.5), size[1] * (j / n[1] as f64 - 0.5), size[2] * k / n[2] as f64));
        TetMesh::new(nodes, tets)
    }

    /// A box like [`TetMesh::box_mesh`] with `cells` per axis, graded so that cells are
    /// `refinement` times smaller at the centre of the top face than a uniform grid's (for
    /// indentation: fine where the indenter touches, coarse far away). `refinement ≥ 1`.
    pub fn box_graded(size: Vector3<f64>, cells: [usize; 3], refinement: f64) -> Result<TetMesh, MeshError> {
        if !(size.iter().all(|s| *s > 0.0) && cells.iter().all(|c| (1..=400).contains(c)) && refinement >= 1.0) {
            return Err(MeshError::Parameter(format!("graded box: size {:?} > 0, cells {cells:?} in 1…400, refinement {refinement} ≥ 1", size.as_slice())));
        }
        // s ↦ α s + (1 − α) s³ on [−1, 1]: slope α at 0, monotone for α > 0.
        let alpha = 1.0 / refinement;
        let grade = |s: f64| alpha * s + (1.0 - alpha) * s * s * s;
        let (nodes, tets) = structured(cells, false, |i, j, k| {
            let sx = 2.0 * i / cells[0] as f64 - 1.0;
            let sy = 2.0 * j / cells[1] as f64 - 1.0;
            let t = 1.0 - k / cells[2] as f64; // 0 at the top
            Vector3::new(0.5 * size[0] * grade(sx), 0.5 * size[1] * grade(sy), size[2] * (1.0 - grade(t)))
        });
        TetMesh::new(nodes, tets)
    }

    /// A ball of `radius` centred at the origin, `resolution` cells across its diameter.
    pub fn sphere(radius: f64, resolution: usize) -> Result<TetMesh, MeshError> {
        TetMesh::ellipsoid(Vector3::new(radius, radius, radius), resolution)
    }

    /// An ellipsoid of semi-axes `semi_axes` centred at the origin, `resolution` cells across.
    pub fn ellipsoid(semi_axes: Vector3<f64>, resolution: usize) -> Result<TetMesh, MeshError> {
        if !(semi_axes.iter().all(|a| *a > 0.0) && (2..=200).contains(&resolution)) {
            return Err(MeshError::Parameter(format!(
                "ellipsoid: semi-axes {:?} must be positive and resolution {resolution} within 2…200",
                semi_axes.as_slice()
            )));
        }
        // An even count keeps the mirrored split conforming across the symmetry planes.
        let n = resolution + resolution % 2;
        let (nodes, tets) = structured([n, n, n], true, |i, j, k| {
            let u = Vector3::new(i, j, k) * (2.0 / n as f64) - Vector3::repeat(1.0);
            cube_to_ball(u).component_mul(&semi_axes)
        });
        TetMesh::new(nodes, tets)
    }

    /// A cylindrical shell along x from 0 to `length`, between radii `inner` and `outer`, over
    /// the angular span `[−span/2, span/2]` around −z (the palmar side), `span` in radians (2π:
    /// a full tube); `resolution` cells through the thickness.
    pub fn cylindrical_shell(inner: f64, outer: f64, length: f64, span: f64, resolution: usize) -> Result<TetMesh, MeshError> {
        if !(inner > 0.0 && outer > inner && length > 0.0 && span > 0.0 && span <= 2.0 * std::f64::consts::PI && (1..=50).contains(&resolution)) {
            return Err(MeshError::Parameter(format!(
                "cylindrical shell: need 0 < inner ({inner}) < outer ({outer}), length {length} > 0, 0 < span {span} ≤ 2π, resolution {resolution} in 1…50"
            )));
        }
        let thickness = outer - inner;
        let nr = resolution;
        let h = thickness / nr as f64;
        let nt = ((span * 0.5 * (inner + outer) / h).round() as usize).max(2);
        let nl = ((length / h).round() as usize).max(1);
        let (nodes, tets) = structured([nr, nt, nl], false, |i, j, k| {
            let r = inner + thickness * i / nr as f64;
            let a = -0.5 * span + span * j / nt as f64;
            // a = 0 points to −z.
            Vector3::new(length * k / nl as f64, r * a.sin(), -r * a.cos())
        });
        let (nodes, tets) = compact(nodes, tets, 1e-9 * outer);
        TetMesh::new(nodes, tets)
    }

    /// Node positions, metres.
    pub fn nodes(&self) -> &[Vector3<f64>] {
        &self.nodes
    }

    /// Tetrahedra as node indices, positively oriented.
    pub fn tets(&self) -> &[[usize; 4]] {
        &self.tets
    }

    /// The corner positions of tetrahedron `t`.
    pub fn corners(&self, t: usize) -> [Vector3<f64>; 4] {
        self.tets[t].map(|v| self.nodes[v])
    }

    /// Volume of tetrahedron `t`, m³.
    pub fn tet_volume(&self, t: usize) -> f64 {
        signed_volume(&self.corners(t))
    }

    /// Total volume, m³.
    pub fn volume(&self) -> f64 {
        (0..self.tets.len()).map(|t| self.tet_volume(t)).sum()
    }

    /// The same mesh moved by `f` applied to every node (refused if it inverts an element).
    pub fn mapped(&self, f: impl Fn(&Vector3<f64>) -> Vector3<f64>) -> Result<TetMesh, MeshError> {
        let nodes = self.nodes.iter().map(f).collect();
        TetMesh::new_strict(nodes, self.tets.clone())
    }

    /// Boundary triangles (faces of one tetrahedron only), oriented outwards.
    pub fn boundary_faces(&self) -> Vec<[usize; 3]> {
        let mut count: BTreeMap<[usize; 3], (usize, [usize; 3])> = BTreeMap::new();
        for t in &self.tets {
            // Faces opposite each vertex, ordered so their normal points out of a positive tet.
            for f in [[t[1], t[2], t[3]], [t[0], t[3], t[2]], [t[0], t[1], t[3]], [t[0], t[2], t[1]]] {
                let mut key = f;
                key.sort_unstable();
                let e = count.entry(key).or_insert((0, f));
                e.0 += 1;
            }
        }
        count.into_values().filter(|(n, _)| *n == 1).map(|(_, f)| f).collect()
    }

    /// Indices of the nodes on the boundary, ascending.
    pub fn boundary_nodes(&self) -> Vec<usize> {
        let mut on = vec![false; self.nodes.len()];
        for f in self.boundary_faces() {
            for v in f {
                on[v] = true;
            }
        }
        (0..self.nodes.len()).filter(|&i| on[i]).collect()
    }

    fn check_boundary(&self) -> Result<(), MeshError> {
        let mut faces: BTreeMap<[usize; 3], usize> = BTreeMap::new();
        for t in &self.tets {
            for f in [[t[1], t[2], t[3]], [t[0], t[2], t[3]], [t[0], t[1], t[3]], [t[0], t[1], t[2]]] {
                let mut key = f;
                key.sort_unstable();
                *faces.entry(key).or_insert(0) += 1;
            }
        }
        if let Some((f, _)) = faces.iter().find(|(_, n)| **n > 2) {
            return Err(MeshError::OvershareFace(f[0], f[1], f[2]));
        }
        let mut edges: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        for (f, n) in &faces {
            if *n == 1 {
                for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[0], f[2])] {
                    *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                }
            }
        }
        if let Some(((a, b), n)) = edges.iter().find(|(_, n)| **n != 2) {
            return Err(MeshError::NonManifold(*a, *b, *n));
        }
        Ok(())
    }

    /// Dihedral angles and radius ratios over all tetrahedra.
    pub fn quality(&self) -> MeshQuality {
        let mut min_d = f64::INFINITY;
        let mut max_d: f64 = 0.0;
        let mut min_rr = f64::INFINITY;
        let mut sum_rr = 0.0;
        for t in 0..self.tets.len() {
            let p = self.corners(t);
            let faces = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
            let normals: Vec<Vector3<f64>> = faces
                .iter()
                .enumerate()
                .map(|(opp, f)| {
                    let n = (p[f[1]] - p[f[0]]).cross(&(p[f[2]] - p[f[0]]));
                    // Point the normal away from the opposite vertex.
                    if n.dot(&(p[opp] - p[f[0]])) > 0.0 {
                        -n
                    } else {
                        n
                    }
                })
                .collect();
            for a in 0..4 {
                for b in a + 1..4 {
                    let cos = -normals[a].dot(&normals[b]) / (normals[a].norm() * normals[b].norm());
                    let angle = cos.clamp(-1.0, 1.0).acos().to_degrees();
                    min_d = min_d.min(angle);
                    max_d = max_d.max(angle);
                }
            }
            let volume = signed_volume(&p);
            let area: f64 = normals.iter().map(|n| 0.5 * n.norm()).sum();
            let r_in = 3.0 * volume / area;
            let r_circ = circumradius(&p);
            let rr = 3.0 * r_in / r_circ;
            min_rr = min_rr.min(rr);
            sum_rr += rr;
        }
        MeshQuality { min_dihedral_deg: min_d, max_dihedral_deg: max_d, min_radius_ratio: min_rr, mean_radius_ratio: sum_rr / self.tets.len() as f64 }
    }
}

fn circumradius(p: &[Vector3<f64>; 4]) -> f64 {
    let (a, b, c) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let num = b.cross(&c) * a.norm_squared() + c.cross(&a) * b.norm_squared() + a.cross(&b) * c.norm_squared();
    num.norm() / (2.0 * a.dot(&b.cross(&c)).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generators_give_valid_meshes_of_the_right_volume() {
        let b = TetMesh::box_mesh(Vector3::new(0.02, 0.01, 0.005), 0.0025).unwrap();
        assert!((b.volume() - 1e-6).abs() < 1e-18);
        let s = TetMesh::sphere(0.01, 8).unwrap();
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
        // Linear facets inscribe the sphere: a few per cent low at this resolution, converging.
        assert!((s.volume() - exact).abs() / exact < 0.05, "{}", s.volume());
        let finer = TetMesh::sphere(0.01, 16).unwrap();
        assert!((finer.volume() - exact).abs() < (s.volume() - exact).abs());
        let shell = TetMesh::cylindrical_shell(0.005, 0.009, 0.03, std::f64::consts::PI, 3).unwrap();
        let exact_shell = 0.5 * std::f64::consts::PI * (0.009f64.powi(2) - 0.005f64.powi(2)) * 0.03;
        assert!((shell.volume() - exact_shell).abs() / exact_shell < 0.01, "{}", shell.volume());
        for (name, m) in [("box", &b), ("sphere", &s), ("shell", &shell)] {
            let q = m.quality();
            println!("{name}: {q:?}");
            assert!(q.min_dihedral_deg > 25.0 && q.min_radius_ratio > 0.5, "{name}: {q:?}");
        }
        let tube = TetMesh::cylindrical_shell(0.005, 0.009, 0.03, 2.0 * std::f64::consts::PI, 2).unwrap();
        assert!(!tube.boundary_faces().is_empty());
    }

    #[test]
    fn bad_meshes_are_refused() {
        let nodes = vec![Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
        assert!(TetMesh::new(nodes.clone(), vec![[0, 1, 2, 3]]).is_ok());
        assert!(matches!(TetMesh::new_strict(nodes.clone(), vec![[0, 2, 1, 3]]), Err(MeshError::Inverted { .. })));
        assert!(matches!(TetMesh::new(nodes.clone(), vec![[0, 1, 2, 7]]), Err(MeshError::BadIndex { .. })));
        let flat = vec![Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::new(1.0, 1.0, 0.0)];
        assert!(matches!(TetMesh::new(flat, vec![[0, 1, 2, 3]]), Err(MeshError::Inverted { .. })));
        // Two tetrahedra touching at one edge only: the boundary is not a manifold.
        let mut n2 = nodes.clone();
        n2.extend([Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, -1.0, 0.0)]);
        let err = TetMesh::new(n2, vec![[0, 1, 2, 3], [0, 3, 4, 5]]);
        assert!(matches!(err, Err(MeshError::NonManifold(..))), "{err:?}");
    }
}
