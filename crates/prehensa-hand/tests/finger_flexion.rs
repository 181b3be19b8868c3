//! A finger closing on itself: its pads press on each other and stop it short of its targets.

use prehensa_hand::experiments::finger_flexion::finger_flexion;
use prehensa_hand::{Finger, Hand, Side};

#[test]
fn a_flexing_finger_presses_its_own_pads() {
    let hand = Hand::default_hand(Side::Right);
    for finger in [Finger::Index, Finger::Ring] {
        let r = finger_flexion(&hand, finger, 1.0).unwrap();
        eprintln!("{finger:?}: {r:?}");
        assert_eq!(r.contacts_at_rest, 0);
        assert!(r.pad_contacts >= 3, "{r:?}");
        assert!(r.pad_force > 0.05);
        assert!(r.max_deformation > 1e-4 && r.max_deformation < 1e-2);
        // The pads, not the limits, stop the finger: some joint stays clearly short of its target.
        assert!(r.angles.iter().zip(&r.targets).any(|(a, t)| t - a > 0.01), "{r:?}");
        assert_eq!(r.fallbacks, 0);
        assert_eq!(r.unconverged_steps, 0, "{r:?}");
        // Per finger: the flexing finger carries the pad forces; the others touch nothing.
        let flexing = r.finger_forces.iter().find(|f| f.name == format!("hand/{}", finger.name())).unwrap();
        assert!(flexing.normal > 0.05 && flexing.contacts >= 3, "{:?}", r.finger_forces);
        for f in r.finger_forces.iter().filter(|f| f.name != flexing.name && f.name != "hand/palm") {
            assert_eq!(f.contacts, 0, "{f:?}");
        }
    }
}
