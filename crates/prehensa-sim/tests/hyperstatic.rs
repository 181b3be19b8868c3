//! Hyperstatic contact sets — more contacts than the bodies have freedoms, `W` rank-deficient:
//! a plate resting on four supports (sixteen corner contacts, 48 rows on 6 freedoms) is solved to
//! the tolerance at every step within the direct solve's budget, rigid and with a surface
//! stiffness; with the stiffness the load splits as a rigid plate's on equal springs does; pushed
//! past its friction, every contact changes from sticking to sliding in one step, converged.

use nalgebra::{DVector, Vector3};
use prehensa_sim::dynamics::Base;
use prehensa_sim::friction::{FrictionCoefficients, FrictionTable};
use prehensa_sim::step::{step, Actuation, Inputs, StepReport};
use prehensa_sim::world::{ArticulationModel, Model, State, StepOptions};
use prehensa_sim::{Geometry, Inertia, MultiBody, Pose, Shape};

const PLATE_HALF: [f64; 3] = [0.2, 0.15, 0.005];
/// The supports' centres, x and y, m (the plate's corners rest on them).
const SUPPORTS: [[f64; 2]; 4] = [[-0.17, -0.12], [0.17, -0.12], [-0.17, 0.12], [0.17, 0.12]];
const SUPPORT_HALF: f64 = 0.02;

/// The supports (fixed, tops at z = 0) and a steel plate whose centre of mass sits `com` from
/// its middle, laid on them at rest; the plate's contact stiffness `stiffness`, N/m.
fn plate_on_supports(com: Vector3<f64>, stiffness: f64) -> (Model, State) {
    let supports = SUPPORTS
        .iter()
        .enumerate()
        .map(|(i, [x, y])| Geometry {
            name: format!("support{i}"),
            shape: Shape::Box { half_extents: Vector3::new(SUPPORT_HALF, SUPPORT_HALF, 0.05) },
            pose: Pose::from_translation(Vector3::new(*x, *y, -0.05)),
            material: "steel".into(),
        })
        .collect();
    let half = Vector3::from(PLATE_HALF);
    let plate = Geometry { name: "plate".into(), shape: Shape::Box { half_extents: half }, pose: Pose::identity(), material: "steel".into() };
    let options = StepOptions::default();
    let mut model = Model::new(
        vec![
            ArticulationModel {
                name: "supports".into(),
                body: MultiBody::rigid("supports", Inertia::zero(), supports),
                base: Base::Fixed,
                joint_damping: vec![],
            },
            ArticulationModel {
                name: "plate".into(),
                body: MultiBody::rigid("plate", Inertia::solid_box(7850.0, 2.0 * half, com), vec![plate]),
                base: Base::Free,
                joint_damping: vec![],
            },
        ],
        options,
    )
    .unwrap();
    if stiffness.is_finite() {
        model.set_contact_stiffness(1, stiffness).unwrap();
    }
    let state = State::new(&model, &[Pose::identity(), Pose::from_translation(Vector3::new(0.0, 0.0, PLATE_HALF[2]))]);
    (model, state)
}

/// Steps `seconds`, asserting every step converged within the direct solve's budget; returns the
/// last report.
fn settle(model: &Model, state: &mut State, seconds: f64) -> StepReport {
    let steps = (seconds / model.options.timestep).round() as usize;
    let contact = &model.options.contact;
    let budget = prehensa_sim::step::direct_solve_bound(contact);
    let mut last = None;
    for k in 0..steps {
        let report = step(model, state, &Inputs::NONE).unwrap();
        assert!(report.solver.converged && report.solver.residual <= contact.tolerance, "step {k}: {:?}", report.solver);
        assert!(report.solver.newton_iterations + report.solver.admm_iterations <= budget, "step {k}: {:?} against {budget}", report.solver);
        assert!(report.fallbacks.is_empty());
        last = Some(report);
    }
    last.unwrap()
}

fn weight(model: &Model) -> f64 {
    model.articulations[1].body.bodies()[0].inertia.mass * 9.81
}

#[test]
fn a_rigid_plate_on_sixteen_corner_contacts_is_solved_at_every_step() {
    let (model, mut state) = plate_on_supports(Vector3::zeros(), f64::INFINITY);
    let report = settle(&model, &mut state, 1.0);
    let pressing: Vec<_> = report.contacts.iter().filter(|c| c.force > 0.0).collect();
    assert!(pressing.len() >= 8, "a hyperstatic set: {} pressing contacts", pressing.len());
    // Rigid, the split among the contacts is undetermined; their sum is the weight, and the plate
    // neither sinks nor creeps.
    let total: f64 = pressing.iter().map(|c| c.force).sum();
    assert!((total - weight(&model)).abs() < 1e-6 * weight(&model), "{total} N against {} N", weight(&model));
    let p = state.articulations[1].base_pose.translation;
    assert!((p - Vector3::new(0.0, 0.0, PLATE_HALF[2])).norm() < 1e-6, "{p:?}");
}

#[test]
fn with_a_surface_stiffness_the_load_splits_as_on_springs() {
    // A rigid plate on n equal springs at (x_i, y_i), symmetric about its middle, with its centre
    // of mass at (xc, yc): F_i = W (1/n + xc x_i / Σ x_j² + yc y_i / Σ y_j²); each support's top
    // carries four, at its corners.
    let com = Vector3::new(0.05, -0.03, 0.0);
    let k = 1e8;
    let (model, mut state) = plate_on_supports(com, k);
    let report = settle(&model, &mut state, 1.0);
    let w = weight(&model);
    let corners: Vec<[f64; 2]> = SUPPORTS
        .iter()
        .flat_map(|[x, y]| [[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]].map(|[sx, sy]| [x + sx * SUPPORT_HALF, y + sy * SUPPORT_HALF]))
        .collect();
    let (sxx, syy) = (corners.iter().map(|c| c[0] * c[0]).sum::<f64>(), corners.iter().map(|c| c[1] * c[1]).sum::<f64>());
    for [x, y] in SUPPORTS {
        // The support's share: the forces of the contacts on its top.
        let share: f64 = report
            .contacts
            .iter()
            .filter(|c| (c.point[0] - x).abs() <= SUPPORT_HALF + 1e-9 && (c.point[1] - y).abs() <= SUPPORT_HALF + 1e-9)
            .map(|c| c.force)
            .sum();
        let expected = w * (0.25 + com.x * 4.0 * x / sxx + com.y * 4.0 * y / syy);
        assert!((share - expected).abs() < 1e-3 * w, "support at ({x}, {y}): {share} N against {expected} N");
    }
    // It sinks by the springs' give: W / (16 k) per contact on average, with the tilt.
    let sink = PLATE_HALF[2] - state.articulations[1].base_pose.translation.z;
    assert!(sink > 0.0 && sink < 4.0 * w / (16.0 * k), "{sink} m");
}

#[test]
fn a_plate_pushed_past_its_friction_starts_sliding_in_converged_steps() {
    // A push rising from half to one and a half times μ W: below μ W the sixteen contacts stick
    // and the plate stays; past it all of them change to sliding at once, and the plate then
    // speeds up at (F − μ W) / m.
    let mu = 0.3;
    for stiffness in [f64::INFINITY, 1e8] {
        let (mut model, mut state) = plate_on_supports(Vector3::zeros(), stiffness);
        model.friction = FrictionTable::uniform(FrictionCoefficients::same(mu));
        settle(&model, &mut state, 0.1);
        let (w, mass) = (weight(&model), model.articulations[1].body.bodies()[0].inertia.mass);
        let contact = &model.options.contact;
        let steps = 400;
        let mut speeds = Vec::new();
        for k in 0..steps {
            let push = mu * w * (0.5 + k as f64 / steps as f64);
            let mut actuation = [Actuation::zero(0), Actuation::zero(6)];
            // The free base's generalised force: its frame's force first.
            actuation[1].force = DVector::from_column_slice(&[push, 0.0, 0.0, 0.0, 0.0, 0.0]);
            let report = step(&model, &mut state, &Inputs { actuation: &actuation }).unwrap();
            assert!(report.solver.converged && report.solver.residual <= contact.tolerance, "k = {stiffness}, step {k}: {:?}", report.solver);
            let x = state.articulations[1].base_pose.translation.x;
            if push < 0.98 * mu * w {
                assert!(x.abs() < 1e-6, "k = {stiffness}, step {k}: crept {x} m at {push} N against μ W = {} N", mu * w);
            }
            speeds.push((push, state.articulations[1].v[0]));
        }
        // Over the last quarter the push rises linearly: the speed's second difference is
        // the push's rise over m, its mean slope (F̄ − μ W) / m.
        let (first, last) = (speeds[3 * steps / 4], speeds[steps - 1]);
        let h = model.options.timestep;
        let slope = (last.1 - first.1) / ((steps - 1 - 3 * steps / 4) as f64 * h);
        let mean_push = 0.5 * (first.0 + last.0);
        let expected = (mean_push - mu * w) / mass;
        assert!((slope - expected).abs() < 0.02 * expected, "k = {stiffness}: {slope} m/s² against {expected}");
    }
}
