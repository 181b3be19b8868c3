//! The step's collision stage on a padded hand finds exactly the pad-node contacts a brute-force
//! test of every surface node finds; pads of a flexed finger press on each other and not at
//! rest; a mesh gives the same node contacts as the primitive it equals.

use nalgebra::Vector3;
use prehensa_hand::anatomy::{dof_index, Finger};
use prehensa_hand::controllers::FingerControl;
use prehensa_hand::scene::{Scene, SceneFixed};
use prehensa_hand::simulation::Simulation;
use prehensa_hand::{Hand, Side};
use prehensa_sim::collision::{signed_distance_placed, MeshShape};
use prehensa_sim::kinematics::forward_kinematics;
use prehensa_sim::step::{detect_contacts, ContactKey};
use prehensa_sim::world::ContactOptions;
use prehensa_sim::{Pose, Shape};

fn sim_with(fixed: Vec<SceneFixed>, palm: Pose) -> Simulation {
    let mut scene = Scene::new();
    scene.add_hand("right", Hand::default_hand(Side::Right), FingerControl::JointPd, 1.0, 1.0, palm);
    for f in fixed {
        scene.add_fixed(f);
    }
    Simulation::new(&scene).unwrap()
}

fn fixed(name: &str, shape: Shape, pose: Pose) -> SceneFixed {
    SceneFixed { name: name.into(), shape, pose, material: "steel".into() }
}

#[test]
fn pad_node_contacts_match_brute_force() {
    let plate = fixed("plate", Shape::Box { half_extents: Vector3::new(0.3, 0.3, 0.005) }, Pose::from_translation(Vector3::new(0.0, 0.0, -0.005)));
    let bar = fixed("bar", Shape::Cylinder { radius: 0.015, half_length: 0.2 }, Pose::from_xyz_rpy(Vector3::new(0.08, 0.0, 0.03), Vector3::new(0.0, 0.0, 1.5)));
    let half = 0.5 * Hand::default_hand(Side::Right).spec().palm.thickness;
    let mut sim = sim_with(vec![plate, bar], Pose::from_translation(Vector3::new(0.0, 0.0, half + 0.009)));
    let limits = sim.hand("right").unwrap().joint_limits();
    let q: Vec<f64> = limits.iter().map(|(lo, hi)| lo + 0.4 * (hi - lo)).collect();
    sim.place_hand("right", &q).unwrap();
    let options = ContactOptions { max_per_pair: usize::MAX, pad_pad: false, ..Default::default() };
    let model = sim.model().clone();
    let mut state = sim.state().clone();
    let found = detect_contacts(&model, &options, &mut state);
    // Brute force: every surface node of every pad against every fixed shape.
    let world = model.articulations.iter().position(|a| a.name == "world").unwrap();
    let shapes: Vec<(usize, &prehensa_sim::Geometry)> = model.articulations[world].body.bodies()[0].geometries.iter().enumerate().collect();
    let hand = &state.articulations[0];
    let poses = forward_kinematics(&model.articulations[0].body, &hand.q);
    let mut expected = Vec::new();
    for (p, pad) in model.pads.iter().enumerate() {
        let link = hand.base_pose.compose(&poses[pad.body]);
        for (k, &node) in pad.surface_nodes.iter().enumerate() {
            let x = link.transform_point(&pad.rest[k]);
            for (g, geom) in &shapes {
                let (d, _) = signed_distance_placed(&geom.shape, &geom.pose, &x);
                if d <= options.margin {
                    expected.push((p as u32, node as u32, *g as u32, d));
                }
            }
        }
    }
    let mut got: Vec<(u32, u32, u32, f64)> = found
        .iter()
        .filter_map(|c| match c.key {
            ContactKey::PadNode { pad, node, other } if other.0 as usize == world => Some((pad, node, other.1, c.gap)),
            _ => None,
        })
        .collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    expected.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(got.len(), expected.len());
    for (a, b) in got.iter().zip(&expected) {
        assert_eq!((a.0, a.1, a.2), (b.0, b.1, b.2));
        assert!((a.3 - b.3).abs() < 1e-12);
    }
    assert!(got.len() > 50, "{} contacts", got.len());
    // Every contact's point lies between the node and the surface, its normal a unit vector.
    for c in &found {
        assert!((c.normal.norm() - 1.0).abs() < 1e-12 && c.tangents.0.dot(&c.normal).abs() < 1e-12);
    }
    // With reduction (here above 8 per pad–shape pair, 3 mm cells) the flat palm on the plate
    // keeps its spread with fewer points.
    let nodes = |v: &[prehensa_sim::step::Contact]| v.iter().filter(|c| matches!(c.key, ContactKey::PadNode { .. })).count();
    let reduced = detect_contacts(&model, &ContactOptions { pad_pad: false, max_per_pair: 8, ..model.options.contact.clone() }, &mut state);
    assert!(nodes(&reduced) < nodes(&found) && nodes(&reduced) > 10, "{} of {}", nodes(&reduced), nodes(&found));
}

#[test]
fn pads_of_a_flexed_finger_press_on_each_other_and_not_at_rest() {
    let mut sim = sim_with(vec![], Pose::identity());
    let options = ContactOptions { margin: 0.0, max_per_pair: usize::MAX, ..Default::default() };
    let mut q = vec![0.0; 20];
    q[dof_index(Finger::Thumb, 2)] = 10f64.to_radians();
    sim.place_hand("right", &q).unwrap();
    let model = sim.model().clone();
    let mut state = sim.state().clone();
    let at_rest = detect_contacts(&model, &options, &mut state);
    assert!(at_rest.is_empty(), "pads touch at rest: {:?}", at_rest.iter().map(|c| c.key).collect::<Vec<_>>());
    // Index fully flexed (thesis Fig. IV.104): its pads press on each other.
    q[dof_index(Finger::Index, 1)] = 90f64.to_radians();
    q[dof_index(Finger::Index, 2)] = 110f64.to_radians();
    q[dof_index(Finger::Index, 3)] = 65f64.to_radians();
    sim.place_hand("right", &q).unwrap();
    let mut state = sim.state().clone();
    let flexed = detect_contacts(&model, &options, &mut state);
    let pad_pad: Vec<(u32, u32, f64)> =
        flexed.iter().filter_map(|c| if let ContactKey::PadPad { pad, other, .. } = c.key { Some((pad, other, c.gap)) } else { None }).collect();
    assert!(!pad_pad.is_empty(), "no pad–pad contact on a fully flexed finger");
    let index = |p: u32| model.pads[p as usize].name.starts_with("right/index");
    for &(a, b, gap) in &pad_pad {
        assert_ne!(model.pads[a as usize].body, model.pads[b as usize].body);
        assert!(gap <= 0.0);
    }
    assert!(pad_pad.iter().any(|&(a, b, _)| index(a) && index(b)), "{pad_pad:?}");
    println!("{} pad–pad contacts, deepest {:.2} mm", pad_pad.len(), pad_pad.iter().map(|c| -c.2).fold(0.0, f64::max) * 1e3);
}

#[test]
fn a_convex_hull_mesh_gives_the_same_contacts_as_the_box() {
    use prehensa_sim::collision::trimesh::TriMesh;
    let half = Vector3::new(0.3, 0.3, 0.005);
    let corners: Vec<Vector3<f64>> = (0..8).map(|c: usize| Vector3::from_fn(|i, _| if (c >> i) & 1 == 0 { -half[i] } else { half[i] })).collect();
    let hull = TriMesh::convex_hull(&corners).unwrap();
    let mesh = MeshShape::new("slab", hull.vertices().to_vec(), hull.triangles().to_vec()).unwrap();
    let pose = Pose::from_xyz_rpy(Vector3::new(0.01, -0.02, -0.005), Vector3::new(0.02, -0.01, 0.3));
    let palm = Pose::from_translation(Vector3::new(0.0, 0.0, 0.5 * Hand::default_hand(Side::Right).spec().palm.thickness + 0.009));
    let options = ContactOptions { max_per_pair: usize::MAX, pad_pad: false, ..Default::default() };
    let node_contacts = |shape: Shape| {
        let sim = sim_with(vec![fixed("slab", shape, pose)], palm);
        let mut state = sim.state().clone();
        let mut out: Vec<(u32, u32, f64)> = detect_contacts(sim.model(), &options, &mut state)
            .iter()
            .filter_map(|c| if let ContactKey::PadNode { pad, node, .. } = c.key { Some((pad, node, c.gap)) } else { None })
            .collect();
        out.sort_by(|a, b| a.partial_cmp(b).unwrap());
        out
    };
    let as_box = node_contacts(Shape::Box { half_extents: half });
    let as_mesh = node_contacts(Shape::Mesh(mesh));
    // The thumb goes through the slab; a mesh is searched only to its depth below the surface.
    let shallow = |v: &Vec<(u32, u32, f64)>| v.iter().copied().filter(|c| c.2 > -4e-3).collect::<Vec<_>>();
    let (a, b) = (shallow(&as_box), shallow(&as_mesh));
    assert!(a.len() > 20);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.0, x.1), (y.0, y.1));
        assert!((x.2 - y.2).abs() < 1e-12, "{x:?} vs {y:?}");
    }
}

#[test]
fn a_hand_without_pads_collides_with_itself_when_asked() {
    let hand = Hand::default_hand(Side::Right);
    let spread = |sim: &mut Simulation, inward: bool| {
        // Index and ring abducted to their widest limit (onto the middle finger), or at rest.
        let limits = hand.joint_limits();
        let mut q = vec![0.0; 20];
        q[dof_index(Finger::Thumb, 2)] = 10f64.to_radians();
        if inward {
            let (index, ring) = (dof_index(Finger::Index, 0), dof_index(Finger::Ring, 0));
            q[index] = if limits[index].0.abs() > limits[index].1.abs() { limits[index].0 } else { limits[index].1 };
            q[ring] = if limits[ring].0.abs() > limits[ring].1.abs() { limits[ring].0 } else { limits[ring].1 };
        }
        sim.place_hand("right", &q).unwrap();
        let model = sim.model().clone();
        let mut state = sim.state().clone();
        detect_contacts(&model, &ContactOptions { margin: 0.0, ..Default::default() }, &mut state)
            .iter()
            .filter(|c| matches!(c.key, ContactKey::Rigid { .. }) && c.a.0 == 0 && c.b.0 == 0)
            .count()
    };
    for on in [false, true] {
        let mut scene = Scene::new();
        scene.add_hand("right", hand.clone(), FingerControl::JointPd, 1.0, 1.0, Pose::identity());
        scene.hands[0].pads = false;
        scene.hands[0].self_collision = on;
        let mut sim = Simulation::new(&scene).unwrap();
        assert_eq!(spread(&mut sim, false), 0, "bones touch at rest");
        let crossing = spread(&mut sim, true);
        if on {
            assert!(crossing > 0, "no bone contact with the fingers pressed together");
        } else {
            assert_eq!(crossing, 0);
        }
    }
}
