//! Triangle–triangle intersection against parry3d, and mesh–mesh pairs against brute force.

use nalgebra::Vector3;
use parry3d_f64::math::{Pose as PPose, Vector as PVec};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::Triangle;
use prehensa_sim::collision::tritri::{mesh_intersections, triangles_intersect};
use prehensa_sim::fem::TetMesh;
use prehensa_sim::se3::Pose;
use rand::{Rng, SeedableRng};

fn random_triangle(rng: &mut impl Rng, centre: Vector3<f64>, size: f64) -> [Vector3<f64>; 3] {
    std::array::from_fn(|_| centre + Vector3::new(rng.random_range(-size..size), rng.random_range(-size..size), rng.random_range(-size..size)))
}

fn parry(a: &[Vector3<f64>; 3], b: &[Vector3<f64>; 3]) -> bool {
    let t =
        |x: &[Vector3<f64>; 3]| Triangle::new(PVec::new(x[0][0], x[0][1], x[0][2]), PVec::new(x[1][0], x[1][1], x[1][2]), PVec::new(x[2][0], x[2][1], x[2][2]));
    intersection_test(&PPose::IDENTITY, &t(a), &PPose::IDENTITY, &t(b)).unwrap().intersecting
}

#[test]
fn agrees_with_parry3d_on_random_triangles() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
    let (mut hits, mut n) = (0, 0);
    for _ in 0..20000 {
        let a = random_triangle(&mut rng, Vector3::zeros(), 1.0);
        let shift = Vector3::new(rng.random_range(-1.0..1.0), 0.0, 0.0);
        let b = random_triangle(&mut rng, shift, 1.0);
        let ours = triangles_intersect(&a, &b);
        assert_eq!(ours, parry(&a, &b), "{a:?} {b:?}");
        assert_eq!(ours, triangles_intersect(&b, &a), "symmetric");
        hits += ours as usize;
        n += 1;
    }
    assert!(hits > n / 10 && hits < n * 9 / 10, "{hits} of {n}");
}

#[test]
fn coplanar_and_touching_cases() {
    let z = |x: f64, y: f64| Vector3::new(x, y, 0.0);
    let a = [z(0.0, 0.0), z(1.0, 0.0), z(0.0, 1.0)];
    assert!(triangles_intersect(&a, &[z(0.2, 0.2), z(2.0, 0.2), z(0.2, 2.0)]), "coplanar overlap");
    assert!(triangles_intersect(&a, &[z(0.1, 0.1), z(0.2, 0.1), z(0.1, 0.2)]), "coplanar containment");
    assert!(!triangles_intersect(&a, &[z(2.0, 2.0), z(3.0, 2.0), z(2.0, 3.0)]), "coplanar apart");
    // A triangle standing on the other's interior, touching at one vertex.
    assert!(triangles_intersect(&a, &[Vector3::new(0.2, 0.2, 0.0), Vector3::new(0.2, 0.2, 1.0), Vector3::new(0.5, 0.2, 1.0)]));
    assert!(!triangles_intersect(&a, &[Vector3::new(0.2, 0.2, 0.1), Vector3::new(0.2, 0.2, 1.0), Vector3::new(0.5, 0.2, 1.0)]));
}

#[test]
fn mesh_pairs_equal_brute_force() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let tri = |m: &TetMesh, p: &Pose| m.boundary_faces().iter().map(|f| f.map(|v| p.transform_point(&m.nodes()[v]))).collect::<Vec<_>>();
    let ball = TetMesh::sphere(0.01, 4).unwrap();
    let plate = TetMesh::box_mesh(Vector3::new(0.04, 0.03, 0.004), 0.004).unwrap();
    let mut total = 0;
    for _ in 0..10 {
        let pa = Pose::from_xyz_rpy(
            Vector3::new(rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01), rng.random_range(-0.008..0.012)),
            Vector3::new(rng.random_range(-3.0..3.0), 0.3, 1.0),
        );
        let (a, b) = (tri(&ball, &pa), tri(&plate, &Pose::identity()));
        let fast = mesh_intersections(&a, &b);
        let mut brute = Vec::new();
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                if triangles_intersect(x, y) {
                    brute.push((i, j));
                }
            }
        }
        assert_eq!(fast, brute);
        total += fast.len();
    }
    assert!(total > 0);
}
