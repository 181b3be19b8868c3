//! The step pipeline: closed-form free fall, hard joint limits, implicit stability for any gain,
//! NaN rollback, determinism.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use prehensa_sim::dynamics::Base;
use prehensa_sim::step::{step, Actuation, FallbackReason, InputError, Inputs};
use prehensa_sim::world::{ArticulationModel, Model, State, StepOptions};
use prehensa_sim::{Body, Inertia, Joint, JointKind, MultiBody, Pose};

fn block(mass: f64) -> MultiBody {
    let inertia = Inertia::solid_box(mass / 1e-3, Vector3::new(0.1, 0.1, 0.1), Vector3::zeros());
    MultiBody::new(
        "block",
        vec![Body {
            name: "block".into(),
            parent: None,
            joint: Joint { name: "root".into(), kind: JointKind::Fixed, placement: Pose::identity() },
            inertia,
            geometries: vec![],
        }],
    )
    .unwrap()
}

/// A two-link arm hanging from a fixed base, limits ±0.5 rad on both joints.
fn arm() -> MultiBody {
    let link = |name: &str, parent, x| Body {
        name: name.into(),
        parent: Some(parent),
        joint: Joint {
            name: format!("{name}_joint"),
            kind: JointKind::Revolute { axis: Vector3::y(), lower: -0.5, upper: 0.5 },
            placement: Pose::from_translation(Vector3::new(x, 0.0, 0.0)),
        },
        inertia: Inertia::solid_cylinder_along_x(1000.0, 0.01, 0.1),
        geometries: vec![],
    };
    MultiBody::new("arm", vec![Body::fixed_root("base"), link("l1", 0, 0.0), link("l2", 1, 0.1)]).unwrap()
}

fn model_of(body: MultiBody, base: Base, timestep: f64) -> Model {
    let dof = body.dof();
    Model::new(vec![ArticulationModel { name: "a".into(), body, base, joint_damping: vec![0.0; dof] }], StepOptions { timestep, ..Default::default() }).unwrap()
}

#[test]
fn free_fall_follows_the_semi_implicit_euler_closed_form() {
    let h = 1e-3;
    let model = model_of(block(2.0), Base::Free, h);
    let mut state = State::new(&model, &[Pose::identity()]);
    let inputs = Inputs::NONE;
    let n = 500;
    for _ in 0..n {
        step(&model, &mut state, &inputs).unwrap();
    }
    // v_k = −g k h, x_n = −g h² n(n+1)/2 exactly for this scheme.
    let z = state.articulations[0].base_pose.translation[2];
    let expected = -9.81 * h * h * (n * (n + 1)) as f64 / 2.0;
    assert!((z - expected).abs() < 1e-12, "{z} vs {expected}");
}

#[test]
fn joints_never_leave_their_limits() {
    let model = model_of(arm(), Base::Fixed, 1e-3);
    let mut state = State::new(&model, &[]);
    // Large alternating torques slam both joints into both stops.
    for k in 0..3000 {
        let sign = if (k / 500) % 2 == 0 { 1.0 } else { -1.0 };
        let act = Actuation { force: DVector::from_vec(vec![5.0 * sign, -5.0 * sign]), stiffness: DMatrix::zeros(2, 2), damping: DMatrix::zeros(2, 2) };
        let report = step(&model, &mut state, &Inputs { actuation: &[act] }).unwrap();
        for q in &state.articulations[0].q {
            assert!((-0.5..=0.5).contains(q), "step {k}: {q}");
        }
        assert!(report.fallbacks.is_empty());
        assert!(report.solver.converged && report.solver.residual <= 1e-6);
    }
}

#[test]
fn a_locked_joint_is_held_by_one_row_pushed_either_way() {
    // The second joint's range is the single value 0.2 rad (as the middle finger's MCP
    // abduction is 0): one bilateral row holds it, whatever the torque's sign — not a lower and
    // an upper row in exact opposition, which would make the island's Delassus operator singular.
    let locked = 0.2;
    let link = |name: &str, parent, x, (lower, upper)| Body {
        name: name.into(),
        parent: Some(parent),
        joint: Joint {
            name: format!("{name}_joint"),
            kind: JointKind::Revolute { axis: Vector3::y(), lower, upper },
            placement: Pose::from_translation(Vector3::new(x, 0.0, 0.0)),
        },
        inertia: Inertia::solid_cylinder_along_x(1000.0, 0.01, 0.1),
        geometries: vec![],
    };
    let arm = MultiBody::new("arm", vec![Body::fixed_root("base"), link("l1", 0, 0.0, (-1e3, 1e3)), link("l2", 1, 0.1, (locked, locked))]).unwrap();
    let model = model_of(arm, Base::Fixed, 1e-3);
    let mut state = State::new(&model, &[]);
    state.articulations[0].q[1] = locked;
    for k in 0..2000 {
        let sign = if (k / 250) % 2 == 0 { 1.0 } else { -1.0 };
        let act = Actuation { force: DVector::from_vec(vec![0.0, 5.0 * sign]), stiffness: DMatrix::zeros(2, 2), damping: DMatrix::zeros(2, 2) };
        let report = step(&model, &mut state, &Inputs { actuation: &[act] }).unwrap();
        let q = state.articulations[0].q[1];
        assert!((q - locked).abs() < 1e-9, "step {k}: the locked joint moved to {q}");
        assert!(report.solver.converged && report.solver.residual <= 1e-6, "step {k}: {:?}", report.solver);
        assert_eq!(report.active_limits, 1, "step {k}: the locked joint is held by one row (q = {:?})", state.articulations[0].q);
    }
}

#[test]
fn implicit_coupling_is_stable_for_any_positive_gain() {
    // A 1 g body on a 1e12 N/m spring with no damping: explicit Euler would explode at once.
    for h in [1e-4, 1e-3, 1e-2] {
        let model = model_of(block(1e-3), Base::Free, h);
        let mut state = State::new(&model, &[Pose::from_translation(Vector3::new(0.01, 0.0, 0.0))]);
        let k = 1e12;
        for _ in 0..2000 {
            let p = state.articulations[0].base_pose.translation;
            let mut force = DVector::zeros(6);
            for i in 0..3 {
                force[i] = -k * p[i];
            }
            let mut stiffness = DMatrix::zeros(6, 6);
            for i in 0..3 {
                stiffness[(i, i)] = k;
            }
            let act = Actuation { force, stiffness, damping: DMatrix::zeros(6, 6) };
            let report = step(&model, &mut state, &Inputs { actuation: &[act] }).unwrap();
            assert!(report.fallbacks.is_empty());
        }
        let p = state.articulations[0].base_pose.translation;
        assert!(p.norm() < 0.01, "h = {h}: {p}");
    }
}

#[test]
fn non_finite_inputs_roll_back_and_are_reported() {
    let model = model_of(arm(), Base::Fixed, 1e-3);
    let mut state = State::new(&model, &[]);
    step(&model, &mut state, &Inputs::NONE).unwrap();
    let before = state.articulations[0].q.clone();
    let bad = Actuation { force: DVector::from_vec(vec![f64::NAN, 0.0]), stiffness: DMatrix::zeros(2, 2), damping: DMatrix::zeros(2, 2) };
    let report = step(&model, &mut state, &Inputs { actuation: &[bad] }).unwrap();
    assert_eq!(report.fallbacks.len(), 1);
    assert_eq!(report.fallbacks[0].reason, FallbackReason::NonFiniteActuation);
    assert_eq!(state.articulations[0].q, before);
    assert!(state.articulations[0].v.iter().all(|v| *v == 0.0));
    // The world goes on from there.
    let report = step(&model, &mut state, &Inputs::NONE).unwrap();
    assert!(report.fallbacks.is_empty());
}

#[test]
fn an_actuation_that_does_not_fit_is_refused_before_anything_moves() {
    let model = model_of(arm(), Base::Fixed, 1e-3);
    let mut state = State::new(&model, &[]);
    let before = state.articulations[0].clone();
    let short = Actuation::zero(1);
    let err = step(&model, &mut state, &Inputs { actuation: &[short] }).unwrap_err();
    assert!(matches!(err, InputError::Size { nv: 2, force: 1, .. }), "{err}");
    assert!(err.to_string().contains("expected 2 and 2 × 2"), "{err}");
    let err = step(&model, &mut state, &Inputs { actuation: &[Actuation::zero(2), Actuation::zero(2)] }).unwrap_err();
    assert_eq!(err, InputError::TooMany { given: 2, articulations: 1 });
    assert_eq!(state.articulations[0], before);
    assert_eq!(state.time, 0.0);
}

#[test]
fn runaway_is_rolled_back() {
    let model = model_of(block(1e-3), Base::Free, 1e-3);
    let mut state = State::new(&model, &[Pose::identity()]);
    let mut force = DVector::zeros(6);
    force[0] = 1e12;
    let report =
        step(&model, &mut state, &Inputs { actuation: &[Actuation { force, stiffness: DMatrix::zeros(6, 6), damping: DMatrix::zeros(6, 6) }] }).unwrap();
    assert_eq!(report.fallbacks.len(), 1, "{report:?}");
    assert!(matches!(report.fallbacks[0].reason, FallbackReason::Runaway { .. }), "{}", report.fallbacks[0].reason);
    assert_eq!(state.articulations[0].base_pose, Pose::identity());
}

#[test]
fn stepping_is_deterministic() {
    let model = model_of(arm(), Base::Free, 1e-3);
    let start = Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 1.0));
    let mut a = State::new(&model, &[start]);
    let mut b = State::new(&model, &[start]);
    for k in 0..500 {
        let mut force = DVector::zeros(8);
        force[6] = (k as f64 * 0.01).sin();
        force[3] = 0.01;
        let actuation = [Actuation { force, stiffness: DMatrix::zeros(8, 8), damping: DMatrix::zeros(8, 8) }];
        let inputs = Inputs { actuation: &actuation };
        step(&model, &mut a, &inputs).unwrap();
        step(&model, &mut b, &inputs).unwrap();
    }
    assert_eq!(a.articulations, b.articulations);
}

#[test]
fn unsupported_timesteps_are_refused() {
    let err = Model::new(vec![], StepOptions { timestep: 0.05, ..Default::default() }).unwrap_err();
    assert!(err.to_string().contains("0.05"));
}

fn shape_body(name: &str, shape: prehensa_sim::Shape, mass: f64) -> MultiBody {
    let inertia = if mass > 0.0 { Inertia::solid_sphere(mass, 0.05) } else { Inertia::zero() };
    MultiBody::rigid(name, inertia, vec![prehensa_sim::Geometry { name: format!("{name}_shape"), shape, pose: Pose::identity(), material: "steel".into() }])
}

#[test]
fn a_sphere_rests_on_a_box_with_its_weight_as_contact_force() {
    let ground = shape_body("ground", prehensa_sim::Shape::Box { half_extents: Vector3::new(1.0, 1.0, 0.1) }, 0.0);
    let ball = shape_body("ball", prehensa_sim::Shape::Sphere { radius: 0.05 }, 2.0);
    let model = Model::new(
        vec![
            ArticulationModel { name: "ground".into(), body: ground, base: Base::Fixed, joint_damping: vec![] },
            ArticulationModel { name: "ball".into(), body: ball, base: Base::Free, joint_damping: vec![] },
        ],
        StepOptions::default(),
    )
    .unwrap();
    // Dropped from 5 cm above the surface (top face at z = 0.1).
    let mut state = State::new(&model, &[Pose::identity(), Pose::from_translation(Vector3::new(0.2, -0.1, 0.2))]);
    let mut last = None;
    for _ in 0..1500 {
        last = Some(step(&model, &mut state, &Inputs::NONE).unwrap());
    }
    let report = last.unwrap();
    let z = state.articulations[1].base_pose.translation[2];
    assert!((z - 0.15).abs() < 1e-6, "resting height {z}");
    assert_eq!(report.contacts.len(), 1);
    let c = &report.contacts[0];
    // The pair is (a = ground, b = ball) and the normal points from b towards a: downwards.
    assert!((c.normal + Vector3::z()).norm() < 1e-9);
    assert!((c.force - 2.0 * 9.81).abs() < 1e-6, "contact force {} N", c.force);
    assert!(report.fallbacks.is_empty());
}

#[test]
fn a_solve_stopped_at_its_cap_is_reported_unconverged() {
    // A tilted box landing on a plane, corner first and sliding, is not solved in one sweep to
    // 1e-12 m/s: with the direct solve off, the step still applies the (feasible) impulses and
    // says the solve did not converge, and why; with it on, the same step converges.
    let ground = shape_body("ground", prehensa_sim::Shape::HalfSpace, 0.0);
    let half = Vector3::new(0.05, 0.03, 0.02);
    let cube = MultiBody::new(
        "cube",
        vec![Body {
            name: "cube".into(),
            parent: None,
            joint: Joint { name: "cube_root".into(), kind: JointKind::Fixed, placement: Pose::identity() },
            inertia: Inertia::solid_box(1000.0, 2.0 * half, Vector3::zeros()),
            geometries: vec![prehensa_sim::Geometry {
                name: "cube_shape".into(),
                shape: prehensa_sim::Shape::Box { half_extents: half },
                pose: Pose::identity(),
                material: "steel".into(),
            }],
        }],
    )
    .unwrap();
    let mut options = StepOptions::default();
    options.contact.gs_sweeps = 1;
    options.contact.max_sweeps = 1;
    options.contact.direct_rows = 0;
    options.contact.tolerance = 1e-12;
    let mut model = Model::new(
        vec![
            ArticulationModel { name: "ground".into(), body: ground, base: Base::Fixed, joint_damping: vec![] },
            ArticulationModel { name: "cube".into(), body: cube, base: Base::Free, joint_damping: vec![] },
        ],
        options,
    )
    .unwrap();
    let tilted = Pose::from_xyz_rpy(Vector3::new(0.0, 0.0, 0.0215), Vector3::new(0.02, -0.03, 0.0));
    let mut state = State::new(&model, &[Pose::identity(), tilted]);
    state.articulations[1].v[2] = -0.5;
    let start = state.clone();
    let report = step(&model, &mut state, &Inputs::NONE).unwrap();
    assert!(report.contacts.iter().any(|c| c.force > 0.0), "{:?}", report.contacts);
    assert!(!report.solver.converged && report.solver.residual > 1e-12, "{:?}", report.solver);
    let failure = report.solver.failure.expect("the unconverged island is named");
    assert_eq!((failure.reason, failure.articulation), (prehensa_sim::step::UnconvergedReason::TooLarge, 1));
    assert!(report.fallbacks.is_empty());
    model.options.contact.direct_rows = 600;
    let mut state = start;
    let report = step(&model, &mut state, &Inputs::NONE).unwrap();
    assert!(report.solver.converged && report.solver.residual <= 1e-12 && report.solver.direct_islands > 0, "{:?}", report.solver);
}

/// A link falling about a hinge onto a block carried by its own articulation's base: with
/// self-collision on it comes to rest where its capsule end touches the block's top, in closed
/// form; off, it swings through.
#[test]
fn self_collision_stops_a_link_on_its_own_base() {
    use prehensa_sim::Geometry;
    use prehensa_sim::Shape;
    let capsule = |name: &str| Geometry {
        name: name.into(),
        shape: Shape::Capsule { radius: 0.01, half_length: 0.05 },
        pose: Pose::from_translation(Vector3::new(0.05, 0.0, 0.0)),
        material: "steel".into(),
    };
    let link = |name: &str, parent, x, range: f64| Body {
        name: name.into(),
        parent: Some(parent),
        joint: Joint {
            name: format!("{name}_joint"),
            kind: JointKind::Revolute { axis: Vector3::y(), lower: -range, upper: range },
            placement: Pose::from_translation(Vector3::new(x, 0.0, 0.0)),
        },
        inertia: Inertia::solid_cylinder_along_x(1000.0, 0.01, 0.1),
        geometries: vec![capsule(&format!("{name}_capsule"))],
    };
    // Block top at z = −0.03, from x = 0.13 to 0.25; the first link held level by its limits.
    let block = Geometry {
        name: "block".into(),
        shape: Shape::Box { half_extents: Vector3::new(0.06, 0.05, 0.085) },
        pose: Pose::from_translation(Vector3::new(0.19, 0.0, -0.115)),
        material: "steel".into(),
    };
    let arm = MultiBody::new(
        "arm",
        vec![
            Body {
                name: "base".into(),
                parent: None,
                joint: Joint { name: "root".into(), kind: JointKind::Fixed, placement: Pose::identity() },
                inertia: Inertia::zero(),
                geometries: vec![block],
            },
            link("l1", 0, 0.0, 1e-3),
            link("l2", 1, 0.1, 3.0),
        ],
    )
    .unwrap();
    for on in [true, false] {
        let mut model = model_of(arm.clone(), Base::Fixed, 1e-3);
        model.set_self_collision(0, on).unwrap();
        assert_eq!(model.self_pairs[0].iter().copied().collect::<Vec<_>>(), if on { vec![(0, 2)] } else { vec![] }, "only base–l2 is not adjacent");
        let mut state = State::new(&model, &[]);
        let mut last = None;
        for _ in 0..1500 {
            last = Some(step(&model, &mut state, &Inputs::NONE).unwrap());
        }
        let angle = state.articulations[0].q[1];
        let report = last.unwrap();
        if on {
            // The capsule's end touches z = −0.03 when 0.1 sin q1 + 0.1 sin(q1 + q2) + 0.01 = 0.03
            // (q1 sags to its 1 mrad limit).
            let q1 = state.articulations[0].q[0];
            let expected = (0.2 - q1.sin()).asin() - q1;
            assert!((angle - expected).abs() < 1e-6, "rests at {angle} rad, expected {expected}");
            let touching: Vec<_> = report.contacts.iter().filter(|c| c.force > 0.0).collect();
            assert!(!touching.is_empty() && touching.iter().all(|c| c.a.0 == 0 && c.b.0 == 0 && c.gap > -1e-6), "{touching:?}");
        } else {
            assert!(angle > 1.0, "swung to {angle}");
        }
    }
}
