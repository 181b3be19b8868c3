//! Kinematic articulations (no degrees of freedom, moved by the caller with a known twist): a
//! box resting on a rising platform rises with it without sinking in, a platform sliding under
//! a box drags it by friction at μ g, a platform moving away lets the box fall freely, and a ram
//! closing on a box with a force limit crushes it at that force in converged steps.

use nalgebra::{Vector3, Vector6};
use prehensa_sim::dynamics::Base;
use prehensa_sim::friction::{FrictionCoefficients, FrictionTable};
use prehensa_sim::step::{step, Inputs};
use prehensa_sim::world::{ArticulationModel, Model, State, StepOptions};
use prehensa_sim::{Geometry, Inertia, MultiBody, Pose, Shape};

const H: f64 = 1e-3;
const HALF: f64 = 0.05;

/// A single-body articulation: a steel box of half extents `half`.
fn slab(name: &str, inertia: Inertia, half: Vector3<f64>, base: Base) -> ArticulationModel {
    let geometry = Geometry { name: name.into(), shape: Shape::Box { half_extents: half }, pose: Pose::identity(), material: "steel".into() };
    ArticulationModel { name: name.into(), body: MultiBody::single(name, inertia, vec![geometry]), base, joint_damping: vec![] }
}

/// A 1 kg box of 0.1 m on a 1 m × 1 m × 0.1 m platform whose top is at z = 0, and `more`
/// articulations at their poses after them.
fn scene_with(mu: f64, more: Vec<(ArticulationModel, Pose)>) -> (Model, State) {
    let platform = slab("platform", Inertia::zero(), Vector3::new(0.5, 0.5, 0.05), Base::Fixed);
    let box_body = slab("box", Inertia::solid_box(1000.0, Vector3::repeat(2.0 * HALF), Vector3::zeros()), Vector3::repeat(HALF), Base::Free);
    let mut poses = vec![Pose::from_translation(Vector3::new(0.0, 0.0, -0.05)), Pose::from_translation(Vector3::new(0.0, 0.0, HALF))];
    let mut articulations = vec![platform, box_body];
    for (articulation, pose) in more {
        articulations.push(articulation);
        poses.push(pose);
    }
    let mut model = Model::new(articulations, StepOptions::default()).unwrap();
    model.friction = FrictionTable::uniform(FrictionCoefficients::same(mu));
    let state = State::new(&model, &poses);
    (model, state)
}

fn scene(mu: f64) -> (Model, State) {
    scene_with(mu, Vec::new())
}

/// Moves the platform by its twist over one step, as a caller driving it would.
fn drive(state: &mut State, twist: Vector6<f64>) {
    let platform = &mut state.articulations[0];
    platform.kinematic_twist = twist;
    platform.base_pose.translation += twist.fixed_rows::<3>(0) * H;
}

#[test]
fn a_rising_platform_lifts_the_box_without_sinking() {
    let (model, mut state) = scene(0.5);
    for _ in 0..200 {
        step(&model, &mut state, &Inputs::NONE).unwrap();
    }
    let speed = 0.1;
    for k in 0..1000 {
        // The twist applies to the coming step; the pose moves with it after the step.
        state.articulations[0].kinematic_twist = Vector6::new(0.0, 0.0, speed, 0.0, 0.0, 0.0);
        let r = step(&model, &mut state, &Inputs::NONE).unwrap();
        assert!(r.fallbacks.is_empty() && r.solver.converged);
        state.articulations[0].base_pose.translation.z += speed * H;
        let top = state.articulations[0].base_pose.translation.z + 0.05;
        let bottom = state.articulations[1].base_pose.translation.z - HALF;
        if k > 10 {
            assert!((bottom - top).abs() < 2e-5, "step {k}: box bottom {bottom} vs platform top {top}");
            assert!((state.articulations[1].v[2] - speed).abs() < 1e-3, "rises with it: {}", state.articulations[1].v[2]);
        }
    }
}

#[test]
fn a_sliding_platform_drags_the_box_at_mu_g() {
    let mu = 0.3;
    let (model, mut state) = scene(mu);
    for _ in 0..200 {
        step(&model, &mut state, &Inputs::NONE).unwrap();
    }
    // The platform slides at 1 m/s: the box slips and speeds up at μ g (its speed, the root's
    // linear velocity in its own frame, stays along x while it does not rotate).
    let mut speeds = Vec::new();
    for _ in 0..100 {
        step(&model, &mut state, &Inputs::NONE).unwrap();
        drive(&mut state, Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        speeds.push(state.articulations[1].v[0]);
    }
    let acceleration = (speeds[90] - speeds[10]) / (80.0 * H);
    assert!((acceleration - mu * 9.81).abs() < 0.02 * mu * 9.81, "{acceleration} vs {}", mu * 9.81);
}

#[test]
fn a_platform_moving_away_lets_the_box_fall() {
    let (model, mut state) = scene(0.5);
    for _ in 0..200 {
        step(&model, &mut state, &Inputs::NONE).unwrap();
    }
    // Dropping at 5 m/s, faster than anything falls in 0.2 s: the box is in free fall.
    for _ in 0..200 {
        state.articulations[0].kinematic_twist = Vector6::new(0.0, 0.0, -5.0, 0.0, 0.0, 0.0);
        step(&model, &mut state, &Inputs::NONE).unwrap();
        state.articulations[0].base_pose.translation.z -= 5.0 * H;
    }
    let vz = state.articulations[1].v[2];
    assert!((vz + 9.81 * 0.2).abs() < 0.02, "{vz}");
}

#[test]
fn a_box_crushed_between_a_ram_and_the_platform_carries_its_force_limit_in_converged_steps() {
    // A descending ram over the box on the platform: no impulse keeps the box out of both, and
    // with a force limit its contacts carry that force while the ram closes through it. Each
    // face touches the box at its corners, a hyperstatic set whose W is singular.
    let ram = slab("ram", Inertia::zero(), Vector3::new(0.5, 0.5, 0.05), Base::Fixed);
    let above = Pose::from_translation(Vector3::new(0.0, 0.0, 2.0 * HALF + 0.05 + 0.002));
    let (mut crushed, mut state) = scene_with(0.5, vec![(ram, above)]);
    let limit = 400.0;
    crushed.set_contact_force_limit(1, limit).unwrap();
    let speed = 0.05;
    let mut limited_steps = 0;
    for k in 0..300 {
        state.articulations[2].kinematic_twist = Vector6::new(0.0, 0.0, -speed, 0.0, 0.0, 0.0);
        let r = step(&crushed, &mut state, &Inputs::NONE).unwrap();
        state.articulations[2].base_pose.translation.z -= speed * H;
        assert!(r.solver.converged, "step {k}: {:?}", r.solver);
        if r.solver.force_limited > 0 {
            limited_steps += 1;
            let largest = r.contacts.iter().map(|c| c.force).fold(0.0, f64::max);
            assert!(largest <= limit * (1.0 + 1e-9), "step {k}: {largest} N over the {limit} N limit");
        }
    }
    // The ram reached the box after 40 steps and closed through it for the rest.
    assert!(limited_steps > 200, "{limited_steps} steps at the limit");
}
