//! The default hand's pads: valid meshes on every phalanx and the palm, fixed to their bones,
//! mirrored on the left hand; the human fingertip meets the thesis's stiffness bound.

use prehensa_hand::pads::pad_compression;
use prehensa_hand::spec::PadMaterial;
use prehensa_hand::{Finger, Hand, Side};

#[test]
fn every_pad_is_a_valid_mesh_fixed_to_its_bone() {
    let hand = Hand::default_hand(Side::Right);
    let pads = hand.pads().unwrap();
    // 5 pulps, 9 phalangeal pads (the thumb has two phalanges), 3 palm pads.
    assert_eq!(pads.len(), 17);
    let tets: usize = pads.iter().map(|p| p.mesh.tets().len()).sum();
    assert!(tets >= 1500, "{tets} tetrahedra");
    for p in &pads {
        assert!(!p.fixed.is_empty(), "{} has no fixed node", p.name);
        assert!(p.fixed.len() < p.mesh.nodes().len(), "{} is entirely fixed", p.name);
        assert!(hand.link_names().contains(&p.link), "{} on unknown link {}", p.name, p.link);
        let q = p.mesh.quality();
        assert!(q.min_dihedral_deg > 10.0, "{}: {q:?}", p.name);
    }
    println!("{} pads, {tets} tetrahedra", pads.len());
}

#[test]
fn left_pads_mirror_the_right() {
    let right = Hand::default_hand(Side::Right).pads().unwrap();
    let left = Hand::default_hand(Side::Left).pads().unwrap();
    for (r, l) in right.iter().zip(&left) {
        assert_eq!(r.name, l.name);
        assert!((r.mesh.volume() - l.mesh.volume()).abs() < 1e-15);
        for (a, b) in r.mesh.nodes().iter().zip(l.mesh.nodes()) {
            assert_eq!((a[0], -a[1], a[2]), (b[0], b[1], b[2]));
        }
    }
}

#[test]
fn human_fingertip_gives_less_than_5_n_at_2_5_mm_and_rubber_is_stiffer() {
    let hand = Hand::default_hand(Side::Right);
    let depths = [0.5e-3, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3];
    let human = pad_compression(&hand, Finger::Index, "distal", &depths, 0.0).unwrap();
    let f = human.last().unwrap().force;
    println!("human index pulp: {:?}", human.iter().map(|p| (p.depth * 1e3, p.force, p.contact_area * 1e6)).collect::<Vec<_>>());
    // SPEC's bound (< 5 N at 2.5 mm, from the pulp compressions the thesis cites), and the value
    // measured on the default mesh (4.34 N, docs/pads.md) within 5 %: a change of the pad model
    // that moves it shows here.
    assert!(f < 5.0 && (f - 4.34).abs() < 0.05 * 4.34, "human pulp at 2.5 mm: {f} N (SPEC: < 5 N; measured 4.34 N)");
    assert!(human.windows(2).all(|w| w[1].force > w[0].force && w[1].contact_area >= w[0].contact_area));
    let mut spec = hand.spec().clone();
    spec.pads.material = PadMaterial::Rubber;
    let rubber = pad_compression(&Hand::from_spec(spec, Side::Right), Finger::Index, "distal", &depths, 0.0).unwrap();
    assert!(rubber.last().unwrap().force > 20.0 * f);
    // A tilted plate touches, too.
    let tilted = pad_compression(&hand, Finger::Index, "distal", &depths, 30f64.to_radians()).unwrap();
    assert!(tilted.last().unwrap().force > 0.0);
    assert!(pad_compression(&hand, Finger::Index, "nail", &depths, 0.0).unwrap_err().to_string().contains("index_nail_pad"));
}

#[test]
fn pad_compression_converges_with_mesh_resolution() {
    let depths = [1.0e-3, 2.5e-3];
    let mut forces = Vec::new();
    for resolution in [4, 6, 8, 10, 12] {
        let mut spec = Hand::default_hand(Side::Right).spec().clone();
        spec.pads.resolution = resolution;
        let curve = pad_compression(&Hand::from_spec(spec, Side::Right), Finger::Index, "distal", &depths, 0.0).unwrap();
        println!(
            "resolution {resolution:>2}: F(1 mm) {:.4} N, F(2.5 mm) {:.4} N, area(2.5 mm) {:.1} mm²",
            curve[0].force,
            curve[1].force,
            curve[1].contact_area * 1e6
        );
        forces.push(curve[1].force);
    }
    // Successive refinements change the force less and less (and by under 10 % at the end).
    let changes: Vec<f64> = forces.windows(2).map(|w| (w[1] - w[0]).abs() / w[1]).collect();
    println!("relative changes {changes:?}");
    assert!(changes.last().unwrap() < &0.10 && changes.last().unwrap() < &changes[0], "{changes:?}");
}
