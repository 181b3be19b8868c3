//! The hand collider finds exactly the pad-node contacts a brute-force test of every node finds.

use nalgebra::Vector3;
use prehensa_hand::collider::{ColliderOptions, HandCollider, WorldShape};
use prehensa_hand::{Hand, Side};
use prehensa_sim::collision::signed_distance_placed;
use prehensa_sim::kinematics::forward_kinematics;
use prehensa_sim::{Pose, Shape};

#[test]
fn hand_contacts_match_brute_force() {
    // The study meshing (finer than the real-time default), so that reduction has work to do.
    let mut spec = Hand::default_hand(Side::Right).spec().clone();
    spec.pads.resolution = 6;
    spec.pads.shell_resolution = 2;
    let hand = Hand::from_spec(spec, Side::Right);
    let mut collider = HandCollider::new(&hand).unwrap();
    let plate = WorldShape { body: 9, shape: Shape::Box { half_extents: Vector3::new(0.3, 0.3, 0.005) }, pose: Pose::from_translation(Vector3::new(0.0, 0.0, -0.005)) };
    let bar = WorldShape { body: 4, shape: Shape::Cylinder { radius: 0.015, half_length: 0.2 }, pose: Pose::from_xyz_rpy(Vector3::new(0.08, 0.0, 0.03), Vector3::new(0.0, 0.0, 1.5)) };
    let world = vec![plate, bar];
    let limits = hand.joint_limits();
    let q: Vec<f64> = limits.iter().map(|(lo, hi)| lo + 0.4 * (hi - lo)).collect();
    let half = 0.5 * hand.spec().palm.thickness;
    let palm = Pose::from_translation(Vector3::new(0.0, 0.0, half + 0.009));
    let options = ColliderOptions { margin: 1e-3, max_per_pair: usize::MAX, reduction_cell: 1e-3, pad_pad: true };
    let mut found = Vec::new();
    collider.detect(&hand, &palm, &q, &world, &[], &options, &mut found);
    // Brute force: every surface node of every pad against every shape.
    let poses = forward_kinematics(hand.multibody(), &q);
    let mut expected = Vec::new();
    for (i, pad) in hand.pads().unwrap().iter().enumerate() {
        let link = palm.compose(&poses[hand.multibody().body_index(&pad.link).unwrap()]);
        for v in pad.mesh.boundary_nodes() {
            let p = link.transform_point(&pad.mesh.nodes()[v]);
            for (g, w) in world.iter().enumerate() {
                let (d, _) = signed_distance_placed(&w.shape, &w.pose, &p);
                if d <= options.margin {
                    expected.push((i as u32, v as u32, w.body, g as u32, d));
                }
            }
        }
    }
    // Pad–world contacts only (pad–pad ones are checked below).
    let mut got: Vec<(u32, u32, u32, u32, f64)> = found.iter().filter(|c| c.id.body < prehensa_hand::collider::PAD_BODY_BASE).map(|c| (c.id.pad, c.id.node, c.id.body, c.id.geometry, c.gap)).collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    expected.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(got.len(), expected.len());
    for (a, b) in got.iter().zip(&expected) {
        assert_eq!((a.0, a.1, a.2, a.3), (b.0, b.1, b.2, b.3));
        assert!((a.4 - b.4).abs() < 1e-12);
    }
    assert!(got.len() > 50, "{} contacts", got.len());
    // With reduction the flat palm on the plate keeps its spread but far fewer points.
    collider.detect(&hand, &palm, &q, &world, &[], &ColliderOptions::default(), &mut found);
    assert!(found.len() < got.len());
}

#[test]
fn pads_of_a_flexed_finger_press_on_each_other_and_not_at_rest() {
    use prehensa_hand::anatomy::{dof_index, Finger};
    use prehensa_hand::collider::PAD_BODY_BASE;
    let hand = Hand::default_hand(Side::Right);
    let mut collider = HandCollider::new(&hand).unwrap();
    let options = ColliderOptions { margin: 0.0, max_per_pair: usize::MAX, reduction_cell: 1e-3, pad_pad: true };
    let mut found = Vec::new();
    let rest = vec![0.0; 20];
    let mut q = rest.clone();
    q[dof_index(Finger::Thumb, 2)] = 10f64.to_radians();
    collider.detect(&hand, &Pose::identity(), &q, &[], &[], &options, &mut found);
    assert!(found.is_empty(), "pads touch at rest: {:?}", found.iter().map(|c| c.id).collect::<Vec<_>>());
    // Index fully flexed (thesis Fig. IV.104): its pads press on each other.
    q[dof_index(Finger::Index, 1)] = 90f64.to_radians();
    q[dof_index(Finger::Index, 2)] = 110f64.to_radians();
    q[dof_index(Finger::Index, 3)] = 65f64.to_radians();
    collider.detect(&hand, &Pose::identity(), &q, &[], &[], &options, &mut found);
    let pads = hand.pads().unwrap();
    let index_pads: Vec<u32> = pads.iter().enumerate().filter(|(_, p)| p.link.starts_with("index")).map(|(i, _)| i as u32).collect();
    let pad_pad: Vec<_> = found.iter().filter(|c| c.id.body >= PAD_BODY_BASE).collect();
    assert!(!pad_pad.is_empty(), "no pad–pad contact on a fully flexed finger");
    for c in &pad_pad {
        let other = c.id.body - PAD_BODY_BASE;
        assert_ne!(pads[c.id.pad as usize].link, pads[other as usize].link);
        assert!(c.gap <= 0.0);
    }
    assert!(pad_pad.iter().any(|c| index_pads.contains(&c.id.pad) && index_pads.contains(&(c.id.body - PAD_BODY_BASE))));
    println!("{} pad–pad contacts, deepest {:.2} mm", pad_pad.len(), pad_pad.iter().map(|c| -c.gap).fold(0.0, f64::max) * 1e3);
}


#[test]
fn a_convex_hull_mesh_gives_the_same_contacts_as_the_primitive() {
    use prehensa_hand::collider::WorldMesh;
    use prehensa_sim::collision::trimesh::TriMesh;
    let hand = Hand::default_hand(Side::Right);
    let mut collider = HandCollider::new(&hand).unwrap();
    let half = Vector3::new(0.3, 0.3, 0.005);
    let corners: Vec<Vector3<f64>> = (0..8).map(|c: usize| Vector3::from_fn(|i, _| if (c >> i) & 1 == 0 { -half[i] } else { half[i] })).collect();
    let hull = std::sync::Arc::new(TriMesh::convex_hull(&corners).unwrap());
    let pose = Pose::from_xyz_rpy(Vector3::new(0.01, -0.02, -0.005), Vector3::new(0.02, -0.01, 0.3));
    let palm = Pose::from_translation(Vector3::new(0.0, 0.0, 0.5 * hand.spec().palm.thickness + 0.009));
    let q = vec![0.0; 20];
    let options = ColliderOptions { margin: 1e-3, max_per_pair: usize::MAX, reduction_cell: 1e-3, pad_pad: false };
    let (mut as_box, mut as_mesh) = (Vec::new(), Vec::new());
    collider.detect(&hand, &palm, &q, &[WorldShape { body: 2, shape: Shape::Box { half_extents: half }, pose }], &[], &options, &mut as_box);
    collider.detect(&hand, &palm, &q, &[], &[WorldMesh { body: 2, mesh: hull, pose }], &options, &mut as_mesh);
    // Nodes deeper than the mesh search depth are not looked for in a mesh; compare the rest.
    let shallow = |c: &&prehensa_sim::collision::narrow::NodeContact| c.gap > -4e-3;
    let a: Vec<_> = as_box.iter().filter(shallow).map(|c| (c.id.pad, c.id.node, c.gap)).collect();
    let b: Vec<_> = as_mesh.iter().filter(shallow).map(|c| (c.id.pad, c.id.node, c.gap)).collect();
    assert!(a.len() > 20);
    assert_eq!(a.len(), b.len());
    for ((pa, na, ga), (pb, nb, gb)) in a.iter().zip(&b) {
        assert_eq!((pa, na), (pb, nb));
        assert!((ga - gb).abs() < 1e-12, "{ga} vs {gb}");
    }
}
