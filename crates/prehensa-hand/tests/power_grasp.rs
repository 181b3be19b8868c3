//! The power grasp: the padded hand closes on a 0.3 kg cylinder, lifts it, holds it, releases it.

use prehensa_hand::experiments::power_grasp::PowerGrasp;
use prehensa_hand::{Hand, Side};

#[test]
fn the_padded_hand_holds_a_cylinder_and_drops_it_when_it_opens() {
    let mut spec = Hand::default_hand(Side::Right).spec().clone();
    if let Ok(r) = std::env::var("PAD_RES") { spec.pads.resolution = r.parse().unwrap(); spec.pads.shell_resolution = 1; }
    let hand = Hand::from_spec(spec, Side::Right);
    let r = PowerGrasp { duration: 2.0, ..Default::default() }.run(&hand).unwrap();
    eprintln!("{r:?}");
    assert!(r.held, "{r:?}");
    assert!(r.drift < 1e-3, "drift {} m", r.drift);
    assert!(r.max_penetration < 5e-4, "penetration {} m", r.max_penetration);
    assert!(r.dropped, "{r:?}");
    assert_eq!(r.unconverged_steps, 0);
}
