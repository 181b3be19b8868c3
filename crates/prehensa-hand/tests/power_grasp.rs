//! The power grasp: the padded hand closes on a 0.3 kg cylinder, lifts it, holds it for 10 s,
//! releases it (the contact issue's "must show": penetration ≤ 0.5 mm, drift ≤ 1 mm, no force
//! jitter beyond the solver tolerance, dropped on release).

use prehensa_hand::experiments::power_grasp::PowerGrasp;
use prehensa_hand::{Hand, Side};

#[test]
fn the_padded_hand_holds_a_cylinder_and_drops_it_when_it_opens() {
    let hand = Hand::default_hand(Side::Right);
    let r = PowerGrasp::default().run(&hand).unwrap();
    eprintln!("{r:?}");
    assert!(r.held, "{r:?}");
    // Measured over the 10 s hold: drift 1.1e-6 m, penetration 1.1e-9 m (docs/contact.md). The
    // bounds leave a 9× margin on the drift and allow 0.1 µm of penetration — far inside the
    // issue's 1 mm and 0.5 mm.
    assert!(r.drift < 1e-5, "drift {} m", r.drift);
    assert!(r.max_penetration < 1e-7, "penetration {} m", r.max_penetration);
    assert!(r.dropped, "{r:?}");
    assert_eq!(r.unconverged_steps, 0);
    assert!(r.force_jitter < 1e-3 * r.grip_force, "grip force {} N varies by {} N", r.grip_force, r.force_jitter);
    assert!(r.mean_contacts > 20.0);
}
