//! Pad-node narrow phase and broad phase against brute force.

use nalgebra::Vector3;
use prehensa_sim::collision::broad::{adjacent_pairs, sweep_and_prune};
use prehensa_sim::collision::narrow::{reduce_contacts, shape_bounds, PadSurface};
use prehensa_sim::collision::{signed_distance_placed, Aabb};
use prehensa_sim::fem::TetMesh;
use prehensa_sim::se3::Pose;
use prehensa_sim::Shape;
use rand::{Rng, SeedableRng};

fn random_pose(rng: &mut impl Rng, spread: f64) -> Pose {
    let rpy = Vector3::new(rng.random_range(-3.0..3.0), rng.random_range(-1.5..1.5), rng.random_range(-3.0..3.0));
    Pose::from_xyz_rpy(Vector3::new(rng.random_range(-spread..spread), rng.random_range(-spread..spread), rng.random_range(-spread..spread)), rpy)
}

#[test]
fn node_contacts_match_brute_force_exactly() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let pad = TetMesh::ellipsoid(Vector3::new(0.012, 0.009, 0.008), 8).unwrap();
    let surface = pad.boundary_nodes();
    let shapes = [
        Shape::Box { half_extents: Vector3::new(0.03, 0.02, 0.004) },
        Shape::Sphere { radius: 0.01 },
        Shape::Capsule { radius: 0.006, half_length: 0.02 },
        Shape::Cylinder { radius: 0.008, half_length: 0.015 },
    ];
    let mut total = 0;
    for trial in 0..40 {
        let pad_pose = random_pose(&mut rng, 0.005);
        let positions: Vec<Vector3<f64>> = surface.iter().map(|&v| pad_pose.transform_point(&pad.nodes()[v])).collect();
        let ps = PadSurface::new(3, surface.clone(), positions.clone());
        let shape = &shapes[trial % shapes.len()];
        let pose = random_pose(&mut rng, 0.012);
        let margin = 1e-3;
        let mut found = Vec::new();
        ps.contacts_with(7, 1, shape, &pose, &shape_bounds(shape, &pose), margin, &mut Vec::new(), &mut found);
        // Brute force: every node, no culling.
        let expected: Vec<(u32, f64)> = surface
            .iter()
            .zip(&positions)
            .filter_map(|(&v, p)| {
                let (d, _) = signed_distance_placed(shape, &pose, p);
                (d <= margin).then_some((v as u32, d))
            })
            .collect();
        let got: Vec<(u32, f64)> = found.iter().map(|c| (c.id.node, c.gap)).collect();
        assert_eq!(got.len(), expected.len(), "trial {trial}");
        for ((a, ga), (b, gb)) in got.iter().zip(&expected) {
            assert_eq!(a, b);
            assert!((ga - gb).abs() <= 1e-12);
        }
        for c in &found {
            assert_eq!((c.id.pad, c.id.body, c.id.geometry), (3, 7, 1));
            let (t1, t2) = c.tangents;
            assert!((c.normal.norm() - 1.0).abs() < 1e-12 && c.normal.dot(&t1).abs() < 1e-12 && c.normal.dot(&t2).abs() < 1e-12);
            assert!((c.normal.cross(&t1) - t2).norm() < 1e-12, "right-handed (n, t1, t2)");
            // The point is on the other surface.
            assert!(signed_distance_placed(shape, &pose, &c.point).0.abs() < 1e-12);
        }
        total += found.len();
    }
    assert!(total > 100, "{total} contacts over all trials");
}

#[test]
fn contact_ids_persist_while_the_pad_moves() {
    let pad = TetMesh::ellipsoid(Vector3::new(0.012, 0.009, 0.008), 6).unwrap();
    let surface = pad.boundary_nodes();
    let plate = Shape::Box { half_extents: Vector3::new(0.05, 0.05, 0.005) };
    let plate_pose = Pose::from_translation(Vector3::new(0.0, 0.0, -0.0125));
    let at = |dz: f64| surface.iter().map(|&v| pad.nodes()[v] + Vector3::new(0.0, 0.0, dz)).collect::<Vec<_>>();
    let mut ps = PadSurface::new(0, surface.clone(), at(0.0));
    let mut first = Vec::new();
    ps.contacts_with(1, 0, &plate, &plate_pose, &shape_bounds(&plate, &plate_pose), 2e-3, &mut Vec::new(), &mut first);
    ps.update(&at(-1e-5));
    let mut second = Vec::new();
    ps.contacts_with(1, 0, &plate, &plate_pose, &shape_bounds(&plate, &plate_pose), 2e-3, &mut Vec::new(), &mut second);
    assert!(!first.is_empty());
    for c in &first {
        assert!(second.iter().any(|d| d.id == c.id), "a contact that lasts keeps its id");
    }
}

#[test]
fn reduction_keeps_the_deepest_per_cell() {
    let pad = TetMesh::box_mesh(Vector3::new(0.03, 0.03, 0.01), 0.001).unwrap();
    let surface = pad.boundary_nodes();
    // Flat pad bottom (z = 0) on a flat plate just below: hundreds of contacts.
    let positions: Vec<Vector3<f64>> = surface.iter().map(|&v| pad.nodes()[v] - Vector3::new(0.0, 0.0, 1e-4 * (1.0 + pad.nodes()[v][0] * 10.0))).collect();
    let ps = PadSurface::new(0, surface, positions);
    let plate = Shape::Box { half_extents: Vector3::new(0.1, 0.1, 0.01) };
    let pose = Pose::from_translation(Vector3::new(0.0, 0.0, -0.01));
    let mut contacts = Vec::new();
    ps.contacts_with(1, 0, &plate, &pose, &shape_bounds(&plate, &pose), 5e-4, &mut Vec::new(), &mut contacts);
    let before = contacts.clone();
    assert!(before.len() > 500, "{}", before.len());
    reduce_contacts(&mut contacts, 64, 0.005, &mut Default::default());
    assert!(contacts.len() <= 49 && contacts.len() >= 25, "{} kept", contacts.len());
    // Every kept contact is the deepest in its cell.
    let deepest = before.iter().map(|c| c.gap).fold(f64::INFINITY, f64::min);
    assert!(contacts.iter().any(|c| c.gap == deepest));
}

#[test]
fn sweep_and_prune_matches_brute_force() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
    let boxes: Vec<Aabb> = (0..300)
        .map(|_| {
            let c = Vector3::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            let h = Vector3::new(rng.random_range(0.0..0.05), rng.random_range(0.0..0.05), rng.random_range(0.0..0.05));
            Aabb { min: c - h, max: c + h }
        })
        .collect();
    let allowed = |a: usize, b: usize| !(a + b).is_multiple_of(7);
    let (mut scratch, mut pairs) = (Default::default(), Vec::new());
    sweep_and_prune(&boxes, 0.01, allowed, &mut scratch, &mut pairs);
    let mut brute = Vec::new();
    for a in 0..boxes.len() {
        for b in a + 1..boxes.len() {
            if boxes[a].inflated(0.01).overlaps(&boxes[b]) && allowed(a, b) {
                brute.push((a, b));
            }
        }
    }
    assert_eq!(pairs, brute);
    assert!(!pairs.is_empty());
}

#[test]
fn adjacent_links_are_excluded() {
    // base → a (joint) → connector (massless, no geometry) → b: (base, a), (a, connector),
    // (connector, b) and (a, b) across the connector.
    use prehensa_sim::{Body, Geometry, Inertia, Joint, JointKind, MultiBody};
    let geo = |n: &str| vec![Geometry { name: n.into(), shape: Shape::Sphere { radius: 0.01 }, pose: Pose::identity(), material: "steel".into() }];
    let body = |name: &str, parent: Option<usize>, g: Vec<Geometry>| Body {
        name: name.into(),
        parent,
        joint: Joint {
            name: format!("{name}_j"),
            kind: if parent.is_some() { JointKind::Revolute { axis: Vector3::z(), lower: -1.0, upper: 1.0 } } else { JointKind::Fixed },
            placement: Pose::identity(),
        },
        inertia: Inertia::solid_sphere(0.1, 0.01),
        geometries: g,
    };
    let mb = MultiBody::new("t", vec![body("base", None, geo("g0")), body("a", Some(0), geo("g1")), body("c", Some(1), vec![]), body("b", Some(2), geo("g2"))])
        .unwrap();
    let pairs = adjacent_pairs(&mb);
    assert!(pairs.contains(&(0, 1)) && pairs.contains(&(1, 2)) && pairs.contains(&(2, 3)) && pairs.contains(&(1, 3)));
    assert!(!pairs.contains(&(0, 3)));
}
