//! Shells extruded from a closed surface: the capsule shell around a phalanx (a tube with a
//! hemispherical cap at each end, between the bone's radius and the skin's), its layers of prisms
//! split into tetrahedra so that neighbours agree (Dompierre et al. 1999, *How to subdivide
//! pyramids, prisms and hexahedra into tetrahedra*: each quadrilateral face cut through its
//! vertex of smallest index).

use std::collections::BTreeMap;

use nalgebra::Vector3;

use super::mesh::{cube_to_ball, MeshError, TetMesh};

/// The three tetrahedra of the prism with bottom `(v0, v1, v2)` and top `(v3, v4, v5)` (v3 above
/// v0), its quadrilateral faces cut through their smallest index.
fn split_prism(v: [usize; 6]) -> [[usize; 4]; 3] {
    // Symmetries of the prism taking each vertex to position 0 (Dompierre et al., Table 2).
    const TO_FRONT: [[usize; 6]; 6] = [[0, 1, 2, 3, 4, 5], [1, 2, 0, 4, 5, 3], [2, 0, 1, 5, 3, 4], [3, 5, 4, 0, 2, 1], [4, 3, 5, 1, 0, 2], [5, 4, 3, 2, 1, 0]];
    let lowest = (0..6).min_by_key(|&i| v[i]).expect("six vertices");
    let p = TO_FRONT[lowest].map(|i| v[i]);
    if p[1].min(p[5]) < p[2].min(p[4]) {
        [[p[0], p[1], p[2], p[5]], [p[0], p[1], p[5], p[4]], [p[0], p[4], p[5], p[3]]]
    } else {
        [[p[0], p[1], p[2], p[4]], [p[0], p[4], p[2], p[5]], [p[0], p[4], p[5], p[3]]]
    }
}

impl TetMesh {
    /// A capsule shell along x from `−length/2 − outer` to `length/2 + outer`: the solid between
    /// two capsules of the same segment (from `−length/2` to `length/2` on the x axis), radii
    /// `inner` and `outer`; `resolution` cells through the thickness, the skin divided to match.
    pub fn capsule_shell(inner: f64, outer: f64, length: f64, resolution: usize) -> Result<TetMesh, MeshError> {
        if !(inner > 0.0 && outer > inner && length >= 0.0 && outer.is_finite() && length.is_finite() && (1..=20).contains(&resolution)) {
            return Err(MeshError::Parameter(format!(
                "capsule shell: need 0 < inner ({inner}) < outer ({outer}), length {length} ≥ 0, resolution {resolution} in 1…20"
            )));
        }
        let thickness = outer - inner;
        let h = thickness / resolution as f64;
        // Cells along a cube edge of the caps' spherified cube (even: the equator is a grid line).
        let n = (((std::f64::consts::FRAC_PI_2 * 0.5 * (inner + outer)) / h).round() as usize).max(1) * 2;
        let m = ((length / h).round() as usize).max(usize::from(length > 0.0));
        // The unit sphere's surface grid, nodes keyed by their cube coordinates; with a tube,
        // equator nodes (i = n/2) get one copy per cap (without one the caps share them).
        let mut surface: Vec<Vector3<f64>> = Vec::new();
        let mut keys: BTreeMap<([usize; 3], i8), usize> = BTreeMap::new();
        let half = n / 2;
        let split = m > 0;
        let mut node = |c: [usize; 3], side: i8, surface: &mut Vec<Vector3<f64>>| {
            let side = if c[0] == half && split { side } else { 0 };
            *keys.entry((c, side)).or_insert_with(|| {
                let u = Vector3::new(c[0] as f64, c[1] as f64, c[2] as f64) * (2.0 / n as f64) - Vector3::repeat(1.0);
                let mut p = cube_to_ball(u);
                p[0] = if c[0] == half { 0.0 } else { p[0] };
                surface.push(p);
                surface.len() - 1
            })
        };
        // Each surface node's offset along the axis: −length/2 on the −x cap, +length/2 on the +x.
        let mut shift: BTreeMap<usize, f64> = BTreeMap::new();
        let mut triangles: Vec<[usize; 3]> = Vec::new();
        let mut equator: Vec<(usize, usize)> = Vec::new();
        // The cube coordinates of each −x equator node, to find its +x copy.
        let mut equator_cube: BTreeMap<usize, [usize; 3]> = BTreeMap::new();
        for axis in 0..3 {
            for end in [0, n] {
                let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                for i in 0..n {
                    for j in 0..n {
                        let corner = |di: usize, dj: usize| {
                            let mut c = [0usize; 3];
                            c[axis] = end;
                            c[a] = i + di;
                            c[b] = j + dj;
                            c
                        };
                        let quad = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                        // Which cap the quad belongs to: the side of its centre.
                        let centre_x: usize = quad.iter().map(|c| c[0]).sum();
                        let side: i8 = if centre_x < 4 * half { -1 } else { 1 };
                        let ids = quad.map(|c| node(c, side, &mut surface));
                        for (k, c) in quad.iter().enumerate() {
                            shift.insert(ids[k], side as f64 * 0.5 * length);
                            // An equator edge of a −x quad: the tube starts there.
                            let next = quad[(k + 1) % 4];
                            if split && side < 0 && c[0] == half && next[0] == half {
                                equator.push((ids[k], ids[(k + 1) % 4]));
                                equator_cube.insert(ids[k], *c);
                                equator_cube.insert(ids[(k + 1) % 4], next);
                            }
                        }
                        // Cut along the shorter diagonal (the spherified cube's quads are skewed
                        // near the cube's corners).
                        if (surface[ids[0]] - surface[ids[2]]).norm_squared() <= (surface[ids[1]] - surface[ids[3]]).norm_squared() {
                            triangles.push([ids[0], ids[1], ids[2]]);
                            triangles.push([ids[0], ids[2], ids[3]]);
                        } else {
                            triangles.push([ids[0], ids[1], ids[3]]);
                            triangles.push([ids[1], ids[2], ids[3]]);
                        }
                    }
                }
            }
        }
        // The tube: rings from each −x equator node to its +x copy through m − 1 new rings.
        let mut ring: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        for (&id, c) in &equator_cube {
            ring.insert((id, 0), id);
            ring.insert((id, m), keys[&(*c, 1)]);
            for t in 1..m {
                surface.push(surface[id]);
                let new = surface.len() - 1;
                shift.insert(new, -0.5 * length + length * t as f64 / m as f64);
                ring.insert((id, t), new);
            }
        }
        for &(a, b) in &equator {
            for t in 0..m {
                let (a0, b0, a1, b1) = (ring[&(a, t)], ring[&(b, t)], ring[&(a, t + 1)], ring[&(b, t + 1)]);
                triangles.push([a0, b0, b1]);
                triangles.push([a0, b1, a1]);
            }
        }
        // Layers from the inner capsule to the outer one, a prism per triangle and layer.
        let s = surface.len();
        let mut nodes = Vec::with_capacity(s * (resolution + 1));
        for l in 0..=resolution {
            let r = inner + thickness * l as f64 / resolution as f64;
            nodes.extend(surface.iter().enumerate().map(|(k, p)| p * r + Vector3::new(shift[&k], 0.0, 0.0)));
        }
        let mut tets = Vec::with_capacity(3 * triangles.len() * resolution);
        for l in 0..resolution {
            for t in &triangles {
                tets.extend(split_prism([t[0] + l * s, t[1] + l * s, t[2] + l * s, t[0] + (l + 1) * s, t[1] + (l + 1) * s, t[2] + (l + 1) * s]));
            }
        }
        TetMesh::new(nodes, tets)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capsule_shell_is_closed_and_converges_to_its_volume() {
        let (r, big, l) = (0.005, 0.011, 0.03);
        let exact = std::f64::consts::PI * (big * big - r * r) * l + 4.0 / 3.0 * std::f64::consts::PI * (big.powi(3) - r.powi(3));
        let mut last = f64::INFINITY;
        for (resolution, bound) in [(1, 0.05), (2, 0.012), (4, 0.003)] {
            let mesh = TetMesh::capsule_shell(r, big, l, resolution).unwrap();
            // The faceted skins lie inside the true ones: the volume converges from below.
            let error = (exact - mesh.volume()) / exact;
            assert!(error > 0.0 && error < last && error < bound, "resolution {resolution}: volume off by {error}");
            last = error;
            // Inner and outer skins: every boundary node on one of the two capsules.
            for v in mesh.boundary_nodes() {
                let p = mesh.nodes()[v];
                let axis = Vector3::new(p[0].clamp(-l / 2.0, l / 2.0), 0.0, 0.0);
                let d = (p - axis).norm();
                assert!((d - r).abs() < 1e-12 || (d - big).abs() < 1e-12, "node {v} at {d}");
            }
            let q = mesh.quality();
            // Measured: min dihedral 11.6–11.8°, max 158°, radius ratio ≥ 0.28 at every
            // resolution (the prism splits near the cube-sphere's corners).
            assert!(q.min_dihedral_deg > 10.0 && q.min_radius_ratio > 0.25, "{q:?}");
        }
        // A zero-length capsule is a spherical shell, in one piece: no skin but the two spheres.
        let ball = TetMesh::capsule_shell(r, big, 0.0, 2).unwrap();
        let sphere_shell = 4.0 / 3.0 * std::f64::consts::PI * (big.powi(3) - r.powi(3));
        assert!((ball.volume() - sphere_shell).abs() / sphere_shell < 0.05);
        for v in ball.boundary_nodes() {
            let d = ball.nodes()[v].norm();
            assert!((d - r).abs() < 1e-12 || (d - big).abs() < 1e-12, "node {v} at {d}");
        }
        assert!(TetMesh::capsule_shell(0.01, 0.005, 0.02, 2).is_err());
    }
}
