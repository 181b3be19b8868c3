//! The benchmark scenes run and do what they claim (timings are reported by `prehensa bench`,
//! never asserted here).

use prehensa_hand::benchmarks::run_scene;
use prehensa_hand::{Hand, Side};

#[test]
fn the_stepped_scenes_run_converged() {
    let hand = Hand::default_hand(Side::Right);
    for name in ["hand-free", "grasp-rigid", "two-hands-sheet"] {
        let runs = run_scene(name, &hand, 100).unwrap();
        let b = &runs[0];
        assert_eq!(b.steps, 100);
        assert!(b.median_step_s > 0.0 && b.p99_step_s >= b.median_step_s);
        assert_eq!(b.unconverged, 0, "{name}: {b:?}");
        assert!(b.stages.iter().any(|(n, _)| n == "solve"));
        if name != "hand-free" {
            assert!(b.pressing > 5.0, "{name}: {b:?}");
        }
    }
    assert!(run_scene("no-such-scene", &hand, 10).is_err());
}
