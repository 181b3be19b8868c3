//! Triangle-mesh signed distance against brute force: nearest triangle over all, and inside or
//! outside by point-in-tetrahedron over the volume mesh the surface came from.

use nalgebra::{Matrix3, Vector3};
use prehensa_sim::collision::trimesh::TriMesh;
use prehensa_sim::fem::TetMesh;
use rand::{Rng, SeedableRng};

fn point_triangle_distance(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> f64 {
    // Independent route: minimise over a fine barycentric grid refined around the best point.
    let mut best = f64::INFINITY;
    let (mut u0, mut v0, mut span) = (0.0, 0.0, 1.0);
    for _ in 0..30 {
        let n = 12;
        let (mut bu, mut bv) = (u0, v0);
        for i in 0..=n {
            for j in 0..=n {
                let u = (u0 + span * (i as f64 / n as f64 - 0.5)).clamp(0.0, 1.0);
                let v = (v0 + span * (j as f64 / n as f64 - 0.5)).clamp(0.0, 1.0 - u);
                let q = a + (b - a) * u + (c - a) * v;
                let d = (q - p).norm();
                if d < best {
                    best = d;
                    bu = u;
                    bv = v;
                }
            }
        }
        u0 = bu;
        v0 = bv;
        span *= 0.5;
    }
    best
}

fn inside(mesh: &TetMesh, p: &Vector3<f64>) -> bool {
    (0..mesh.tets().len()).any(|t| {
        let c = mesh.corners(t);
        let m = Matrix3::from_columns(&[c[1] - c[0], c[2] - c[0], c[3] - c[0]]);
        let l = m.try_inverse().unwrap() * (p - c[0]);
        l.iter().all(|x| *x >= -1e-12) && l.sum() <= 1.0 + 1e-12
    })
}

#[test]
fn signed_distance_matches_brute_force() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    for volume in [
        TetMesh::sphere(0.01, 4).unwrap(),
        TetMesh::box_mesh(Vector3::new(0.02, 0.01, 0.01), 0.005).unwrap(),
        TetMesh::cylindrical_shell(0.004, 0.008, 0.02, 3.0, 1).unwrap(),
    ] {
        let faces = volume.boundary_faces();
        let surface = TriMesh::new(volume.nodes().to_vec(), faces.clone());
        for _ in 0..300 {
            let p = Vector3::new(rng.random_range(-0.015..0.025), rng.random_range(-0.015..0.015), rng.random_range(-0.015..0.015));
            let (d, c, n, _) = surface.signed_distance(&p, f64::INFINITY).unwrap();
            let brute = faces
                .iter()
                .map(|f| point_triangle_distance(&p, &volume.nodes()[f[0]], &volume.nodes()[f[1]], &volume.nodes()[f[2]]))
                .fold(f64::INFINITY, f64::min);
            assert!((d.abs() - brute).abs() < 1e-9, "|d| {} vs {brute}", d.abs());
            if brute > 1e-9 {
                assert_eq!(d < 0.0, inside(&volume, &p), "sign at {p:?} (d = {d})");
                assert!((c + n * d - p).norm() < 1e-12, "p = c + d n");
            }
        }
    }
}

#[test]
fn a_deformed_surface_is_tracked_after_update() {
    let volume = TetMesh::sphere(0.01, 4).unwrap();
    let mut surface = TriMesh::new(volume.nodes().to_vec(), volume.boundary_faces());
    let squashed: Vec<Vector3<f64>> = volume.nodes().iter().map(|p| Vector3::new(p[0], p[1], 0.5 * p[2])).collect();
    surface.update(&squashed);
    let (d, _, n, _) = surface.signed_distance(&Vector3::new(0.0, 0.0, 0.008), f64::INFINITY).unwrap();
    assert!((d - 0.003).abs() < 1e-3 && n[2] > 0.9, "{d} {n:?}");
    assert!(surface.signed_distance(&Vector3::new(0.0, 0.0, 0.1), 0.01).is_none(), "nothing within the limit");
}

#[test]
fn distance_grid_is_a_lower_bound() {
    use prehensa_sim::collision::trimesh::DistanceGrid;
    let volume = TetMesh::ellipsoid(Vector3::new(0.012, 0.009, 0.008), 6).unwrap();
    let mesh = TriMesh::new(volume.nodes().to_vec(), volume.boundary_faces());
    let grid = DistanceGrid::new(&mesh, 1e-3, 3e-3);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(32);
    for _ in 0..2000 {
        let p = Vector3::new(rng.random_range(-0.016..0.016), rng.random_range(-0.013..0.013), rng.random_range(-0.012..0.012));
        let exact = mesh.signed_distance(&p, f64::INFINITY).unwrap().0;
        let bound = grid.lower_bound(&p);
        assert!(bound <= exact + 1e-12, "bound {bound} above exact {exact} at {p:?}");
        if exact < 2e-3 {
            assert!(exact - bound < 4e-3, "bound too loose near the surface: {bound} vs {exact}");
        }
    }
}
