//! Triangle–triangle intersection (Möller 1997, *A fast triangle-triangle intersection test*,
//! J. Graphics Tools 2(2)): plane rejection, then overlap of the two triangles' intervals on the
//! line where their planes meet; coplanar pairs by edge crossings and containment in 2D.

use nalgebra::{Vector2, Vector3};

use super::bvh::Bvh;
use super::volumes::Aabb;

type Tri = [Vector3<f64>; 3];

fn plane_distances(t: &Tri, other: &Tri) -> ([f64; 3], Vector3<f64>) {
    let n = (other[1] - other[0]).cross(&(other[2] - other[0]));
    let d = -n.dot(&other[0]);
    let scale = n.norm() * t.iter().chain(other.iter()).fold(0.0_f64, |m, p| m.max(p.amax())).max(1e-300);
    let eps = 1e-12 * scale;
    let dist = t.map(|p| {
        let s = n.dot(&p) + d;
        if s.abs() < eps {
            0.0
        } else {
            s
        }
    });
    (dist, n)
}

/// Interval of a triangle on the intersection line (projections `p`, plane distances `d`).
fn interval(p: [f64; 3], d: [f64; 3]) -> Option<(f64, f64)> {
    // The vertex alone on its side of the plane is `i`; the other two `j`, `k`.
    let (i, j, k) = if d[0] * d[1] > 0.0 {
        (2, 0, 1)
    } else if d[0] * d[2] > 0.0 {
        (1, 0, 2)
    } else if d[1] * d[2] > 0.0 || d[0] != 0.0 {
        (0, 1, 2)
    } else if d[1] != 0.0 {
        (1, 0, 2)
    } else if d[2] != 0.0 {
        (2, 0, 1)
    } else {
        return None; // coplanar
    };
    let a = p[i] + (p[j] - p[i]) * d[i] / (d[i] - d[j]);
    let b = p[i] + (p[k] - p[i]) * d[i] / (d[i] - d[k]);
    Some((a.min(b), a.max(b)))
}

fn segments_cross(a0: Vector2<f64>, a1: Vector2<f64>, b0: Vector2<f64>, b1: Vector2<f64>) -> bool {
    let cross = |o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>| (a - o).perp(&(b - o));
    let (d1, d2) = (cross(b0, b1, a0), cross(b0, b1, a1));
    let (d3, d4) = (cross(a0, a1, b0), cross(a0, a1, b1));
    ((d1 > 0.0) != (d2 > 0.0) || d1 == 0.0 || d2 == 0.0)
        && ((d3 > 0.0) != (d4 > 0.0) || d3 == 0.0 || d4 == 0.0)
        && !(d1 == 0.0
            && d2 == 0.0
            && d3 == 0.0
            && d4 == 0.0
            && (a0 - b0).dot(&(a1 - b0)) > 0.0
            && (a0 - b1).dot(&(a1 - b1)) > 0.0
            && (b0 - a0).dot(&(b1 - a0)) > 0.0)
}

fn inside_2d(p: Vector2<f64>, t: &[Vector2<f64>; 3]) -> bool {
    let s = |a: Vector2<f64>, b: Vector2<f64>| (b - a).perp(&(p - a));
    let (s0, s1, s2) = (s(t[0], t[1]), s(t[1], t[2]), s(t[2], t[0]));
    (s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0) || (s0 <= 0.0 && s1 <= 0.0 && s2 <= 0.0)
}

fn coplanar(a: &Tri, b: &Tri, n: &Vector3<f64>) -> bool {
    // Drop the normal's largest axis.
    let axis = n.iamax();
    let (u, v) = match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let a2 = a.map(|p| Vector2::new(p[u], p[v]));
    let b2 = b.map(|p| Vector2::new(p[u], p[v]));
    for i in 0..3 {
        for j in 0..3 {
            if segments_cross(a2[i], a2[(i + 1) % 3], b2[j], b2[(j + 1) % 3]) {
                return true;
            }
        }
    }
    inside_2d(a2[0], &b2) || inside_2d(b2[0], &a2)
}

/// Whether two triangles intersect (touching counts).
pub fn triangles_intersect(a: &Tri, b: &Tri) -> bool {
    let (da, nb) = plane_distances(a, b);
    if (da[0] > 0.0 && da[1] > 0.0 && da[2] > 0.0) || (da[0] < 0.0 && da[1] < 0.0 && da[2] < 0.0) {
        return false;
    }
    let (db, na) = plane_distances(b, a);
    if (db[0] > 0.0 && db[1] > 0.0 && db[2] > 0.0) || (db[0] < 0.0 && db[1] < 0.0 && db[2] < 0.0) {
        return false;
    }
    let line = na.cross(&nb);
    if da == [0.0; 3] || db == [0.0; 3] || line.norm() < 1e-15 * na.norm() * nb.norm() {
        return coplanar(a, b, &na);
    }
    // Project onto the line's largest axis (enough to compare intervals).
    let axis = line.iamax();
    let (Some((a0, a1)), Some((b0, b1))) = (interval(a.map(|p| p[axis]), da), interval(b.map(|p| p[axis]), db)) else {
        return coplanar(a, b, &na);
    };
    a0 <= b1 && b0 <= a1
}

/// Pairs of intersecting triangles between two meshes (triangle lists), through box trees.
pub fn mesh_intersections(a: &[Tri], b: &[Tri]) -> Vec<(usize, usize)> {
    let pa: Vec<Vec<Vector3<f64>>> = a.iter().map(|t| t.to_vec()).collect();
    let pb: Vec<Vec<Vector3<f64>>> = b.iter().map(|t| t.to_vec()).collect();
    let (ta, tb) = (Bvh::<Aabb>::build(&pa, 2), Bvh::<Aabb>::build(&pb, 2));
    let mut pairs = Vec::new();
    ta.overlapping_pairs(&tb, 0.0, &mut pairs);
    pairs.retain(|&(i, j)| triangles_intersect(&a[i], &b[j]));
    pairs
}
