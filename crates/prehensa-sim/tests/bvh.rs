//! Bounding-volume trees against brute force on meshes in random poses, refit against rebuild,
//! smallest enclosing balls.

use nalgebra::Vector3;
use prehensa_sim::collision::{enclosing_ball, Aabb, Ball, Bvh, Volume};
use prehensa_sim::fem::TetMesh;
use prehensa_sim::se3::Pose;
use rand::{Rng, SeedableRng};

fn triangles(mesh: &TetMesh, pose: &Pose) -> Vec<Vec<Vector3<f64>>> {
    mesh.boundary_faces().iter().map(|f| f.iter().map(|&v| pose.transform_point(&mesh.nodes()[v])).collect()).collect()
}

fn brute_force<V: Volume>(a: &[Vec<Vector3<f64>>], b: &[Vec<Vector3<f64>>], margin: f64, same: bool) -> Vec<(usize, usize)> {
    let va: Vec<V> = a.iter().map(|t| V::around(t)).collect();
    let vb: Vec<V> = b.iter().map(|t| V::around(t)).collect();
    let mut out = Vec::new();
    for (i, x) in va.iter().enumerate() {
        for (j, y) in vb.iter().enumerate() {
            if (!same || i < j) && x.inflated(margin).overlaps(y) {
                out.push((i, j));
            }
        }
    }
    out
}

fn random_pose(rng: &mut impl Rng, spread: f64) -> Pose {
    let rpy = Vector3::new(rng.random_range(-3.0..3.0), rng.random_range(-1.5..1.5), rng.random_range(-3.0..3.0));
    let xyz = Vector3::new(rng.random_range(-spread..spread), rng.random_range(-spread..spread), rng.random_range(-spread..spread));
    Pose::from_xyz_rpy(xyz, rpy)
}

fn check_against_brute_force<V: Volume>(seed: u64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let sphere = TetMesh::sphere(0.01, 6).unwrap();
    let plate = TetMesh::box_mesh(Vector3::new(0.04, 0.03, 0.004), 0.004).unwrap();
    let mut found = 0;
    for _ in 0..20 {
        let a = triangles(&sphere, &random_pose(&mut rng, 0.012));
        let b = triangles(&plate, &random_pose(&mut rng, 0.012));
        let margin = rng.random_range(0.0..0.002);
        let (ta, tb) = (Bvh::<V>::build(&a, 1), Bvh::<V>::build(&b, 1));
        let mut pairs = Vec::new();
        ta.overlapping_pairs(&tb, margin, &mut pairs);
        assert_eq!(pairs, brute_force::<V>(&a, &b, margin, false));
        found += pairs.len();
        // Self pairs are reported once.
        ta.overlapping_pairs(&ta, margin, &mut pairs);
        assert_eq!(pairs, brute_force::<V>(&a, &a, margin, true));
    }
    assert!(found > 0, "the random poses never brought the meshes together");
}

#[test]
fn aabb_tree_finds_exactly_the_overlapping_pairs() {
    check_against_brute_force::<Aabb>(1);
}

#[test]
fn ball_tree_finds_exactly_the_overlapping_pairs() {
    check_against_brute_force::<Ball>(2);
}

#[test]
fn refit_after_deformation_matches_a_rebuild() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mesh = TetMesh::ellipsoid(Vector3::new(0.012, 0.009, 0.008), 6).unwrap();
    let other = triangles(&TetMesh::box_mesh(Vector3::new(0.03, 0.03, 0.004), 0.003).unwrap(), &Pose::from_translation(Vector3::new(0.0, 0.0, -0.011)));
    let rest = triangles(&mesh, &Pose::identity());
    let mut tree = Bvh::<Aabb>::build(&rest, 2);
    let plate = Bvh::<Aabb>::build(&other, 2);
    for step in 0..10 {
        // A pad squashed and wobbling, as under contact.
        let squash = 1.0 - 0.02 * step as f64;
        let moved: Vec<Vec<Vector3<f64>>> = rest
            .iter()
            .map(|t| t.iter().map(|p| Vector3::new(p[0] * (1.0 + 0.01 * rng.random_range(-1.0..1.0)), p[1], p[2] * squash - 0.0005 * step as f64)).collect())
            .collect();
        tree.refit(&moved);
        let rebuilt = Bvh::<Aabb>::build(&moved, 2);
        assert_eq!(tree.root(), rebuilt.root(), "a refitted box tree's root is the exact box");
        let (mut a, mut b) = (Vec::new(), Vec::new());
        tree.overlapping_pairs(&plate, 1e-3, &mut a);
        rebuilt.overlapping_pairs(&plate, 1e-3, &mut b);
        // Different topologies may pair leaves differently, but both must cover every primitive pair
        // whose own boxes overlap.
        let truth: Vec<(usize, usize)> = brute_force::<Aabb>(&moved, &other, 1e-3, false);
        for p in &truth {
            assert!(a.binary_search(p).is_ok() && b.binary_search(p).is_ok());
        }
    }
}

#[test]
fn enclosing_ball_is_small_and_contains_everything() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    for n in [1, 2, 3, 4, 5, 10, 50, 300] {
        let pts: Vec<Vector3<f64>> =
            (0..n).map(|_| Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-0.5..0.5), rng.random_range(-0.2..0.2))).collect();
        let ball = enclosing_ball(&pts);
        for p in &pts {
            assert!((p - ball.centre).norm() <= ball.radius * (1.0 + 1e-12) + 1e-15);
        }
        // A smallest ball touches at least two points (one for a single point) …
        let touching = pts.iter().filter(|p| ((*p - ball.centre).norm() - ball.radius).abs() < 1e-9).count();
        assert!(touching >= n.min(2), "n {n}: {touching} touching");
        // … and is no larger than the ball around the bounding box centre.
        let b = Aabb::around(&pts);
        let c = (b.min + b.max) * 0.5;
        let around_box = pts.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
        assert!(ball.radius <= around_box + 1e-12);
    }
    // Points on a sphere: the enclosing ball is that sphere.
    let on_sphere: Vec<Vector3<f64>> =
        (0..200).map(|_| Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)).normalize() * 0.3).collect();
    let ball = enclosing_ball(&on_sphere);
    assert!(ball.centre.norm() < 0.01 && (ball.radius - 0.3).abs() < 0.01, "{ball:?}");
}
