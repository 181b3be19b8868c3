//! Closed-form signed distances, and a concave mesh's, against parry3d (the Rapier engine's
//! geometry crate).

use nalgebra::Vector3;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, HalfSpace};
use prehensa_sim::collision::signed_distance;
use prehensa_sim::Shape;
use rand::{Rng, SeedableRng};

fn parry_distance(shape: &Shape, p: &Vector3<f64>) -> (f64, PVec) {
    // parry's cylinder runs along y; ours along x: swap x and y (a reflection keeps distances).
    let (q, swap) = match shape {
        Shape::Cylinder { .. } => (PVec::new(p[1], p[0], p[2]), true),
        _ => (PVec::new(p[0], p[1], p[2]), false),
    };
    let proj = match *shape {
        Shape::Sphere { radius } => Ball::new(radius).project_local_point(q, false),
        Shape::Box { half_extents } => Cuboid::new(PVec::new(half_extents[0], half_extents[1], half_extents[2])).project_local_point(q, false),
        Shape::Capsule { radius, half_length } => {
            Capsule::new(PVec::new(-half_length, 0.0, 0.0), PVec::new(half_length, 0.0, 0.0), radius).project_local_point(q, false)
        }
        Shape::Cylinder { radius, half_length } => Cylinder::new(half_length, radius).project_local_point(q, false),
        Shape::HalfSpace => HalfSpace::new(PVec::Z).project_local_point(q, false),
        // parry's oriented mesh: inside/outside from its pseudonormals, as ours.
        Shape::Mesh(ref m) => m.parry().project_local_point(q, false),
    };
    let d = (q - proj.point).length();
    let signed = if proj.is_inside { -d } else { d };
    let mut closest = proj.point;
    if swap {
        closest = PVec::new(closest.y, closest.x, closest.z);
    }
    (signed, closest)
}

#[test]
fn primitives_match_parry3d() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let shapes = [
        Shape::Sphere { radius: 0.02 },
        Shape::Box { half_extents: Vector3::new(0.03, 0.01, 0.02) },
        Shape::Capsule { radius: 0.008, half_length: 0.02 },
        Shape::Cylinder { radius: 0.01, half_length: 0.025 },
        Shape::HalfSpace,
        // A die block with a V groove (concave), as a triangle mesh.
        Shape::Mesh(
            prehensa_sim::collision::MeshShape::prism(
                "die",
                &[[-0.03, -0.03], [0.03, -0.03], [0.03, 0.02], [0.008, 0.02], [0.0, 0.01], [-0.008, 0.02], [-0.03, 0.02]],
                0.06,
            )
            .unwrap(),
        ),
    ];
    for shape in &shapes {
        let mut worst: f64 = 0.0;
        for _ in 0..5000 {
            let p = Vector3::new(rng.random_range(-0.05..0.05), rng.random_range(-0.04..0.04), rng.random_range(-0.04..0.04));
            let (d, n) = signed_distance(shape, &p);
            let (dp, closest) = parry_distance(shape, &p);
            worst = worst.max((d - dp).abs());
            // Our normal points from the closest surface point through the query point.
            let surface = p - n * d;
            let gap = (surface - Vector3::new(closest.x, closest.y, closest.z)).norm();
            assert!(gap < 1e-9, "{shape:?} at {p:?}: closest points differ by {gap}");
        }
        assert!(worst < 1e-12, "{shape:?}: worst distance difference {worst}");
        println!("{shape:?}: worst |d − d_parry| = {worst:.2e}");
    }
}
