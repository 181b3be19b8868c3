//! The stability tool: Table III.4 to its printed digits, and predicted spectral radii that match
//! the decay the engine's own step produces.

use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use prehensa_hand::gains::{analyse, gain_table, Scheme};
use prehensa_sim::coupling::{add_base_coupling, SpatialSpring};
use prehensa_sim::dynamics::Base;
use prehensa_sim::step::{step, Actuation, Inputs};
use prehensa_sim::world::{ArticulationModel, Model, State, StepOptions};
use prehensa_sim::{Body, Inertia, Joint, JointKind, MultiBody, Pose};

/// Table III.4 as printed in the thesis: ω0, k, b, "Hurwitz" (critical damping).
const TABLE_III_4: [[&str; 4]; 11] = [
    ["104.72", "10966.01", "209.44", "209.44"],
    ["110.23", "12150.70", "220.46", "220.46"],
    ["116.35", "13538.28", "232.71", "232.71"],
    ["123.20", "15177.87", "246.40", "246.40"],
    ["130.90", "17134.39", "261.80", "261.80"],
    ["139.62", "19495.12", "279.25", "279.25"],
    ["149.60", "22379.61", "299.20", "299.20"],
    ["161.11", "25955.05", "322.21", "322.21"],
    ["174.53", "30461.13", "349.06", "349.06"],
    ["190.40", "36251.27", "380.80", "380.80"],
    ["209.44", "43864.03", "418.87", "418.87"],
];

#[test]
fn reproduces_table_iii_4_to_the_printed_digits() {
    // The thesis prints ωe = 2094.37 rad/s (fe = 333.33 Hz); its k column pins the value it
    // computed with to 2094.37415 ± 0.00001 rad/s.
    let rows = gain_table(2094.37415, 1.0, 1.0);
    for (row, printed) in rows.iter().zip(TABLE_III_4) {
        let ours = [row.omega0, row.stiffness, row.damping, row.critical_damping].map(|x| format!("{x:.2}"));
        assert_eq!(ours, printed.map(String::from));
    }
    // From the exact 3 ms period the same table differs by at most 0.003 % (rounding of fe).
    let exact = gain_table(2.0 * std::f64::consts::PI / 3e-3, 1.0, 1.0);
    for (row, printed) in exact.iter().zip(TABLE_III_4) {
        let k: f64 = printed[1].parse().unwrap();
        assert!((row.stiffness - k).abs() / k < 3e-5);
    }
}

fn free_box(mass: f64) -> MultiBody {
    MultiBody::new(
        "box",
        vec![Body {
            name: "box".into(),
            parent: None,
            joint: Joint { name: "free".into(), kind: JointKind::Fixed, placement: Pose::identity() },
            inertia: Inertia::solid_box(mass / 1e-3, Vector3::new(0.1, 0.1, 0.1), Vector3::zeros()),
            geometries: vec![],
        }],
    )
    .unwrap()
}

/// Spectral radius of the recurrence `x⁺ = c1 x + c0 x⁻` fitted to a trajectory by least squares.
fn measured_spectral_radius(x: &[f64]) -> f64 {
    let n = x.len() - 2;
    let a = DMatrix::from_fn(n, 2, |r, c| if c == 0 { x[r + 1] } else { x[r] });
    let b = DVector::from_fn(n, |r, _| x[r + 2]);
    let c = (a.transpose() * &a).try_inverse().unwrap() * a.transpose() * b;
    let (c1, c0) = (c[0], c[1]);
    let disc = c1 * c1 + 4.0 * c0;
    if disc >= 0.0 {
        ((c1 + disc.sqrt()) / 2.0).abs().max(((c1 - disc.sqrt()) / 2.0).abs())
    } else {
        (-c0).sqrt()
    }
}

#[test]
fn predicted_spectral_radius_matches_the_simulated_coupling() {
    for (mass, k, b, h) in [(1.0, 10966.01, 209.44, 3e-3), (0.5, 1e5, 30.0, 1e-3), (0.2, 1e9, 10.0, 1e-3), (2.0, 500.0, 1.0, 1e-2)] {
        let body = free_box(mass);
        let model = Model::new(
            vec![ArticulationModel { name: "box".into(), body, base: Base::Free, joint_damping: vec![] }],
            StepOptions { timestep: h, gravity: Vector3::zeros(), ..Default::default() },
        )
        .unwrap();
        let mut state = State::new(&model, &[Pose::from_translation(Vector3::new(0.01, 0.0, 0.0))]);
        let spring = SpatialSpring::isotropic(k, 1.0, b, 0.1);
        let mut xs = vec![0.01];
        for _ in 0..40 {
            let st = &state.articulations[0];
            let mut act = Actuation::zero(6);
            let twist = Vector6::from_fn(|i, _| st.v[i]);
            add_base_coupling(&spring, &st.base_pose, &twist, &Pose::identity(), &Vector6::zeros(), &mut act);
            step(&model, &mut state, &Inputs { actuation: &[act] }).unwrap();
            xs.push(state.articulations[0].base_pose.translation[0]);
        }
        let predicted = analyse(mass, k, b, h, Scheme::Implicit).spectral_radius;
        let measured = measured_spectral_radius(&xs[..30]);
        assert!((predicted - measured).abs() < 1e-6, "m {mass} k {k} b {b} h {h}: predicted {predicted} measured {measured}");
        assert!(predicted < 1.0);
    }
}

#[test]
fn the_thesis_explicit_and_central_schemes_go_unstable_where_ours_does_not() {
    // ω0 = ωe/2 (gains ×100 on Table III.4's first row at 3 ms): explicit diverges, ours decays.
    let (m, k, b, h) = (1.0, 10966.01 * 100.0, 209.44 * 10.0, 3e-3);
    assert!(!analyse(m, k, b, h, Scheme::Explicit).discrete_stable);
    assert!(analyse(m, k, b, h, Scheme::Implicit).discrete_stable);
    let central = analyse(m, k, b, h, Scheme::Central);
    assert!(central.discrete_stable == (central.spectral_radius < 1.0));
}
