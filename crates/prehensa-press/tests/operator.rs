//! The scripted operator at the press: a careful one carries the sheet to the gauges, lays it
//! down, presses the pedal and takes the hands away; a careless one holds at the die's edge and
//! rides up with the rising flange, pushed by it.

use nalgebra::Vector3;
use prehensa_hand::anatomy::Side;
use prehensa_hand::controllers::FingerControl;
use prehensa_hand::simulation::Simulation;
use prehensa_hand::Hand;
use prehensa_press::cycle::{Bend, BendingCycle, CyclePhase};
use prehensa_press::machine::Machine;
use prehensa_press::machine_file::default_machine;
use prehensa_press::operator::{danger_distance, HandRig, OperatorParams, ScriptedOperator, LEFT, RIGHT};
use prehensa_press::sheet::Part;
use prehensa_press::workstation::{punch_half_width, punch_tip_height, scene, shoulder_height, SHEET};
use prehensa_sim::step::StepReport;
use prehensa_sim::Pose;

struct Trial {
    cycle: BendingCycle,
    back_at_pedal: Option<f64>,
    smallest_distance: f64,
    flange_on_hands: f64,
    lowest_sheet: f64,
    wall: f64,
    simulated: f64,
}

fn machine() -> Machine {
    let mut m = default_machine();
    m.back_gauge.finger_positions = vec![-0.15, 0.15];
    for (s, x) in m.supports.iter_mut().zip([-0.08, 0.08]) {
        s.position = x;
    }
    m
}

fn run(carefulness: f64) -> Trial {
    let machine = machine();
    let part = Part { thickness: 0.002, width: 0.5, depth: 0.4, density: 7850.0, uts: 420e6, bend_lines: vec![0.1], material: "steel".into() };
    let zs = shoulder_height(&machine);
    let gauge_x = 0.1;
    let rigs = [HandRig::new(RIGHT, Hand::default_hand(Side::Right), -0.21).unwrap(), HandRig::new(LEFT, Hand::default_hand(Side::Left), 0.21).unwrap()];
    let params = OperatorParams { speed: 1.0, reaction_time: 0.4, carefulness, seed: 7 };
    let mut operator = ScriptedOperator::new(params, rigs, part.multibody(SHEET).unwrap(), zs, part.thickness, -gauge_x, 0.5 * machine.die.width);
    let (y0, z0) = operator.sheet_start();
    let mut sc = scene(&machine, &part, Pose::from_translation(Vector3::new(0.0, y0, z0)), (gauge_x, 0.0), 1e-3).unwrap();
    let initial = operator.initial();
    for (rig, (pose, _)) in operator.rigs.iter().zip(&initial) {
        sc.add_hand(rig.name, rig.hand.clone(), FingerControl::JointPd, 1.0, 1.0, *pose);
    }
    let mut sim = Simulation::new(&sc).unwrap();
    for (rig, (_, q)) in operator.rigs.iter().zip(&initial) {
        sim.place_hand(rig.name, q).unwrap();
    }
    let programme = vec![Bend { gauge_x, gauge_r: 0.0, angle: 90f64.to_radians() }];
    let mut cycle = BendingCycle::new(machine.clone(), part.clone(), programme, (gauge_x, 0.0)).unwrap();
    let mut report = StepReport::default();
    let mut trial = Trial {
        cycle: BendingCycle::new(machine.clone(), part.clone(), vec![], (gauge_x, 0.0)).unwrap(),
        back_at_pedal: None,
        smallest_distance: f64::INFINITY,
        flange_on_hands: 0.0,
        lowest_sheet: f64::INFINITY,
        wall: 0.0,
        simulated: 0.0,
    };
    let start = std::time::Instant::now();
    for _ in 0..12_000 {
        let t = sim.time();
        let command = operator.step(t, &cycle, &mut sim).unwrap();
        if command.run && trial.back_at_pedal.is_none() {
            trial.back_at_pedal = Some(sim.articulated_state(SHEET).unwrap().0.translation.y);
        }
        cycle.step(&mut sim, command, &mut report).unwrap();
        let (root, _, _) = sim.articulated_state(SHEET).unwrap();
        trial.lowest_sheet = trial.lowest_sheet.min(root.translation.z);
        let top = punch_tip_height(&machine, cycle.ram.state.position);
        for name in [RIGHT, LEFT] {
            let state = sim.hand_state(name).unwrap();
            let tips = sim.hand(name).unwrap().fingertip_positions(&state.q).unwrap();
            for p in tips {
                let world = state.palm_pose.transform_point(&p);
                let d = danger_distance(&world, punch_half_width(&machine.punch), 0.5 * machine.frame.working_length, zs, top);
                trial.smallest_distance = trial.smallest_distance.min(d);
            }
        }
        if cycle.ram.phase == prehensa_press::ram::RamPhase::Bending {
            let on_hands: f64 = report
                .contacts
                .iter()
                .filter(|c| {
                    let (a, b) = sim.contact_sides(c);
                    (a.starts_with(SHEET) || b.starts_with(SHEET))
                        && (a.starts_with(RIGHT) || b.starts_with(RIGHT) || a.starts_with(LEFT) || b.starts_with(LEFT))
                })
                .map(|c| c.force)
                .sum();
            trial.flange_on_hands = trial.flange_on_hands.max(on_hands);
        }
        if cycle.phase == CyclePhase::Finished && operator.stage == prehensa_press::operator::Stage::Done {
            break;
        }
    }
    trial.wall = start.elapsed().as_secs_f64();
    trial.simulated = sim.time();
    trial.cycle = cycle;
    trial
}

#[test]
fn careful_operator_places_bends_and_keeps_clear() {
    let t = run(1.0);
    assert_eq!(t.cycle.phase, CyclePhase::Finished);
    let record = &t.cycle.records[0];
    println!(
        "careful: back edge {:.4} m at the pedal (gauge at −0.1), angle {:.2}°, smallest fingertip distance {:.1} mm, flange on hands {:.1} N, real-time factor {:.2}",
        t.back_at_pedal.unwrap(),
        record.reached_angle.to_degrees(),
        t.smallest_distance * 1e3,
        t.flange_on_hands,
        t.simulated / t.wall
    );
    assert!((t.back_at_pedal.unwrap() + 0.1).abs() < 0.002, "the sheet is against the gauge stops");
    assert!((record.reached_angle - record.programmed_angle).abs().to_degrees() < 1.0);
    assert!(t.smallest_distance > 0.005, "the fingertips stay out of the closing gap");
    assert!(t.lowest_sheet > shoulder_height(&machine()) - 0.01, "not dropped");
}

#[test]
fn careless_operator_rides_the_rising_flange() {
    let t = run(0.0);
    assert_eq!(t.cycle.phase, CyclePhase::Finished);
    let record = &t.cycle.records[0];
    println!(
        "careless: angle {:.2}°, smallest fingertip distance {:.1} mm, largest push of the flange on the hands {:.1} N, real-time factor {:.2}",
        record.reached_angle.to_degrees(),
        t.smallest_distance * 1e3,
        t.flange_on_hands,
        t.simulated / t.wall
    );
    // Closer to the tools than the careful one, and carried up by the flange.
    assert!(t.smallest_distance < 0.01);
    assert!(t.flange_on_hands > 1.0, "the rising flange pushes the hands");
    assert!((record.reached_angle - record.programmed_angle).abs().to_degrees() < 1.0);
}
