//! The thesis's failing case (§V.5.3): a tool driven by a 6-DOF haptic device through the 6D
//! coupling, pressed against a hand that is itself coupled to its tracker. Both couplings run
//! together, stably, at 1 ms and 3 ms, with the Table III.4 gains and stiffer ones; the device
//! renders the coupling force clamped to its 35 N limit.

use nalgebra::{Matrix3, Vector3, Vector6};
use prehensa_hand::controllers::FingerControl;
use prehensa_hand::scene::{BodyShape, DeviceCoupling, Scene, SceneBody};
use prehensa_hand::simulation::Simulation;
use prehensa_hand::{Hand, Side};
use prehensa_sim::se3::rotation_about_axis;
use prehensa_sim::Pose;

#[test]
fn tool_pressing_on_the_tracked_hand_stays_stable() {
    let hand = Hand::default_hand(Side::Right);
    let half_thickness = 0.5 * hand.spec().palm.thickness;
    for timestep in [1e-3, 3e-3] {
        for gain_scale in [1.0, 100.0] {
            // Palm up: the palmar face (−z of the palm frame) looks at +z of the world.
            let palm = Pose::new(rotation_about_axis(&Vector3::x(), std::f64::consts::PI), Vector3::new(0.0, 0.0, 1.0));
            let mut scene = Scene { timestep, ..Scene::new() };
            scene.add_hand("hand", hand.clone(), FingerControl::JointPd, gain_scale, gain_scale, palm);
            // The thesis's rigid contact at any force: at gains ×100 the tool presses with tens of
            // kN, far past the force at which a real hand's contacts give way.
            scene.hands[0].contact_force_limit = f64::INFINITY;
            let radius = 0.03;
            let mass = 0.3;
            let start = Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 1.0 + half_thickness + radius + 0.02));
            let mut device = DeviceCoupling::virtuose(mass, 0.4 * mass * radius * radius, timestep);
            device.spring = device.spring.scaled(gain_scale);
            let k_tool = device.spring.k_translation[(0, 0)];
            scene.add_body(SceneBody {
                name: "tool".into(),
                shape: BodyShape::Sphere(radius),
                mass,
                pose: start,
                device: Some(device),
                material: "steel".into(),
            });
            let mut sim = Simulation::new(&scene).unwrap();
            let steps = (2.0 / timestep) as usize;
            let mut max_penetration: f64 = 0.0;
            let mut last = None;
            for k in 0..steps {
                // The user pushes the device handle 2 cm into the palm over 0.5 s, then holds.
                let t = (k as f64 * timestep / 0.5).min(1.0);
                let z = 1.0 + half_thickness + radius + 0.02 - t * 0.04;
                sim.set_device_pose("tool", Pose::from_translation(Vector3::new(0.0, 0.0, z)), Vector6::zeros()).unwrap();
                let report = sim.step();
                assert!(report.fallbacks.is_empty(), "h {timestep} gains ×{gain_scale}: {:?}", report.fallbacks);
                for c in &report.contacts {
                    max_penetration = max_penetration.max(-c.gap);
                }
                last = Some(report);
            }
            let report = last.unwrap();
            // Pressing: the contacts (pads and bones against the tool) carry the push, the
            // penetration stays small, all settles. The hand is side a: the tool feels minus the
            // contacts' forces, upwards.
            let force: f64 = -report.contacts.iter().map(|c| c.force_vector()[2]).sum::<f64>();
            assert!(force > 10.0, "h {timestep} gains ×{gain_scale}: contact force {force}");
            assert!(max_penetration < 2e-3, "penetration {max_penetration}");
            for v in sim.velocities() {
                assert!(v.iter().all(|x| x.abs() < 0.05), "not settled: {v}");
            }
            // The device renders the coupling force, clamped to 35 N.
            let (wrench, saturated) = sim.device_wrench("tool").unwrap();
            let rendered = Vector3::new(wrench[0], wrench[1], wrench[2]).norm();
            assert!(rendered <= 35.0 + 1e-9);
            assert!(saturated == (force - mass * 9.81 > 35.0), "force {force}, rendered {rendered}");
            // Equilibrium of the tool: contact = coupling pull + weight (unclamped coupling force).
            let (tool_pose, _) = sim.body_state("tool").unwrap();
            let z_device = 1.0 + half_thickness + radius - 0.02;
            let expected = k_tool * (tool_pose.translation[2] - z_device) + mass * 9.81;
            assert!((force - expected).abs() < 1e-3 * expected, "contact {force} vs coupling + weight {expected}");
            println!(
                "h {timestep} ×{gain_scale}: contact {force:.2} N, rendered {rendered:.2} N, penetration {:.3} mm, tool z {:.4}",
                max_penetration * 1e3,
                tool_pose.translation[2]
            );
        }
    }
}
