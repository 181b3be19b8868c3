//! Hand kinematics: IK reaches reachable targets within limits, left is the mirror of right,
//! masses are plausible.

use nalgebra::Vector3;
use prehensa_hand::anatomy::{dof_index, Finger};
use prehensa_hand::{Hand, Sex, Side};
use rand::{Rng, SeedableRng};

fn random_q(hand: &Hand, rng: &mut impl Rng) -> Vec<f64> {
    hand.joint_limits().iter().map(|&(lo, hi)| if hi > lo { rng.random_range(lo..hi) } else { lo }).collect()
}

#[test]
fn ik_reaches_reachable_fingertip_targets_within_limits() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for hand in
        [Hand::default_hand(Side::Right), Hand::default_hand(Side::Left), Hand::from_anthropometry(Side::Right, None, Some((Sex::Female, 5.0))).unwrap()]
    {
        let limits = hand.joint_limits();
        let mut worst: f64 = 0.0;
        for _ in 0..300 {
            let q_true = random_q(&hand, &mut rng);
            let targets = hand.fingertip_positions(&q_true).unwrap();
            let q0 = random_q(&hand, &mut rng);
            let r = hand.inverse_kinematics(&targets, &q0, false, 1e-9).unwrap();
            for (v, (lo, hi)) in r.q.iter().zip(&limits) {
                assert!(v >= lo && v <= hi, "IK left the joint limits");
            }
            let reached = hand.fingertip_positions(&r.q).unwrap();
            for (a, b) in reached.iter().zip(&targets) {
                worst = worst.max((a - b).norm());
            }
        }
        assert!(worst <= 1e-6, "{} hand: worst fingertip error {worst} m", hand.side());
    }
}

#[test]
fn coupled_ik_keeps_the_thesis_posture() {
    let hand = Hand::default_hand(Side::Right);
    // A coupled posture (Eq. III-55) is reachable by the coupled solver.
    let mut q = vec![0.0; 20];
    for f in &Finger::ALL[1..] {
        q[dof_index(*f, 1)] = 0.4;
        q[dof_index(*f, 2)] = 0.8;
        q[dof_index(*f, 3)] = 0.8 * 2.0 / 3.0;
    }
    q[dof_index(Finger::Thumb, 1)] = 0.9;
    q[dof_index(Finger::Thumb, 2)] = 2.0 * (0.9 - std::f64::consts::PI / 6.0);
    q[dof_index(Finger::Thumb, 3)] = 1.4 * q[dof_index(Finger::Thumb, 2)];
    let targets = hand.fingertip_positions(&q).unwrap();
    let mid: Vec<f64> = hand.joint_limits().iter().map(|(a, b)| 0.5 * (a + b)).collect();
    let r = hand.inverse_kinematics(&targets, &mid, true, 1e-9).unwrap();
    assert!(r.converged, "{:?}", r.errors);
    for f in &Finger::ALL[1..] {
        let m = r.q[dof_index(*f, 1)];
        assert!((r.q[dof_index(*f, 2)] - 2.0 * m).abs() < 1e-12);
        assert!((r.q[dof_index(*f, 3)] - 4.0 / 3.0 * m).abs() < 1e-12);
    }
}

#[test]
fn left_hand_is_the_mirror_of_the_right() {
    let right = Hand::default_hand(Side::Right);
    let left = Hand::default_hand(Side::Left);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    for _ in 0..50 {
        let q = random_q(&right, &mut rng);
        let r = right.fingertip_positions(&q).unwrap();
        let l = left.fingertip_positions(&q).unwrap();
        for (a, b) in r.iter().zip(&l) {
            assert!((Vector3::new(a[0], -a[1], a[2]) - b).norm() < 1e-14);
        }
    }
    // Same angles, same anatomy: flexing the index moves its tip palmar (−z) on both hands.
    let mut q = vec![0.0; 20];
    let before = left.fingertip_positions(&q).unwrap()[1];
    q[dof_index(Finger::Index, 1)] = 0.5;
    let after = left.fingertip_positions(&q).unwrap()[1];
    assert!(after[2] < before[2] - 0.01);
    // The thumb is on the +y side of a right hand and the −y side of a left hand.
    assert!(right.fingertip_positions(&[0.0; 20]).unwrap()[0][1] > 0.0);
    assert!(left.fingertip_positions(&[0.0; 20]).unwrap()[0][1] < 0.0);
}

#[test]
fn flexed_thumb_opposes_the_fingers() {
    let hand = Hand::default_hand(Side::Right);
    let mut q = vec![0.0; 20];
    q[dof_index(Finger::Thumb, 2)] = 10f64.to_radians();
    let rest = hand.fingertip_positions(&q).unwrap()[0];
    q[dof_index(Finger::Thumb, 1)] = 60f64.to_radians();
    q[dof_index(Finger::Thumb, 0)] = 30f64.to_radians();
    q[dof_index(Finger::Thumb, 2)] = 40f64.to_radians();
    q[dof_index(Finger::Thumb, 3)] = 40f64.to_radians();
    let flexed = hand.fingertip_positions(&q).unwrap()[0];
    // Flexion brings the thumb tip across the palm (towards −y) and in front of it (−z).
    assert!(flexed[1] < rest[1] - 0.02, "rest {rest:?} flexed {flexed:?}");
    assert!(flexed[2] < 0.0, "rest {rest:?} flexed {flexed:?}");
}

#[test]
fn masses_come_from_geometry_and_are_plausible() {
    // A hand is ≈ 0.6 % of body mass (Dempster 1955): about 0.3 kg (50 kg woman) to 0.6 kg.
    for (sex, p) in [(Sex::Female, 5.0), (Sex::Male, 50.0), (Sex::Male, 95.0)] {
        let hand = Hand::from_anthropometry(Side::Right, None, Some((sex, p))).unwrap();
        let m = hand.multibody().total_mass();
        assert!((0.2..0.8).contains(&m), "{sex:?} p{p}: {m} kg");
    }
    // Mass scales with the cube of hand length.
    let small = Hand::from_anthropometry(Side::Right, Some(0.16), None).unwrap().multibody().total_mass();
    let large = Hand::from_anthropometry(Side::Right, Some(0.20), None).unwrap().multibody().total_mass();
    assert!((large / small - (0.20f64 / 0.16).powi(3)).abs() < 1e-9);
}
