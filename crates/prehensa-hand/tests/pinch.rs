//! The precision pinch against its closed form: held iff 2 μ F ≥ m g (vertical two-finger pinch).

use prehensa_hand::experiments::pinch::Pinch;
use prehensa_hand::{Hand, Side};

fn check(mass: f64, threshold: f64, cases: &[(f64, bool)]) {
    let hand = Hand::default_hand(Side::Right);
    let grip_force = mass * 9.81 / (2.0 * threshold);
    for &(mu, expect_held) in cases {
        let r = Pinch { mu, grip_force, mass, duration: 1.0, ..Default::default() }.run(&hand).unwrap();
        eprintln!(
            "m {mass} kg, F {grip_force:.3} N, mu {mu}: held {} slip {:.3e} m, speed {:.3e} m/s, contacts {:.1}, unconverged {}",
            r.held, r.slip, r.final_speed, r.mean_contacts, r.unconverged_steps
        );
        assert_eq!(r.held, expect_held, "mu = {mu}");
        if expect_held {
            assert!(r.slip < 5e-3, "held with {} m of slip", r.slip);
        } else {
            assert!(r.slip > 0.05, "slipped only {} m", r.slip);
        }
        assert_eq!(r.unconverged_steps, 0);
    }
}

#[test]
fn a_pinch_holds_above_the_friction_threshold_and_slips_below() {
    // μ* = 0.4, the thesis's threshold, resolved to ±2.5 %.
    check(0.1, 0.4, &[(0.3, false), (0.39, false), (0.41, true), (0.6, true)]);
}

#[test]
fn the_threshold_follows_weight_over_grip() {
    check(0.05, 0.25, &[(0.24, false), (0.26, true)]);
}
