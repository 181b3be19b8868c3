//! Criterion micro-benchmarks of the hot kernels, so that a regression is visible:
//! forward kinematics and the mass-matrix factorisation of the 26-DOF hand, the Delassus
//! assembly and one Gauss–Seidel sweep of the padded power grasp (`grasp-soft`), the local
//! Coulomb solve, and the refit of a deformed pad's bounding-volume tree.
//!
//! Run: `cargo bench -p prehensa-hand --bench kernels` (medians in `bench/RESULTS.md`).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, Vector3};
use prehensa_hand::experiments::power_grasp::PowerGrasp;
use prehensa_hand::{Hand, Side};
use prehensa_sim::collision::{Aabb, Bvh};
use prehensa_sim::dynamics::{mass_matrix, Base};
use prehensa_sim::fem::TetMesh;
use prehensa_sim::friction::FrictionCoefficients;
use prehensa_sim::kinematics::{forward_kinematics_into, KinematicsState};
use prehensa_sim::step::coulomb::solve_local;
use prehensa_sim::step::kernels::ContactStages;
use std::hint::black_box;

fn kinematics_and_dynamics(c: &mut Criterion) {
    let hand = Hand::default_hand(Side::Right);
    let body = hand.multibody();
    let q: Vec<f64> = hand.joint_limits().iter().map(|(lo, hi)| lo + 0.4 * (hi - lo)).collect();
    let mut ks = KinematicsState::new(body);
    c.bench_function("hand forward kinematics (20 joints)", |b| b.iter(|| forward_kinematics_into(body, black_box(&q), &mut ks)));
    c.bench_function("hand mass matrix + Cholesky (26 DOF)", |b| {
        b.iter(|| mass_matrix(body, Base::Free, black_box(&q)).cholesky().expect("positive definite"))
    });
}

fn contact(c: &mut Criterion) {
    let hand = Hand::default_hand(Side::Right);
    let (_, sim) = PowerGrasp::default().grasped(&hand).expect("the grasp builds");
    let mut stages = ContactStages::new(sim.model(), sim.state()).expect("free motion");
    let n = stages.contacts();
    c.bench_function(&format!("grasp-soft Delassus assembly ({n} contacts)"), |b| b.iter(|| stages.assemble()));
    stages.assemble();
    c.bench_function(&format!("grasp-soft one Gauss-Seidel sweep ({n} contacts)"), |b| b.iter(|| stages.sweep()));
    let a = Matrix3::new(1.0, 0.2, -0.3, 0.1, 0.8, 0.25, -0.2, 0.3, 0.9);
    let w = a * a.transpose() + Matrix3::identity() * 0.5;
    let q = Vector3::new(-1.0, 2.0, -1.5);
    c.bench_function("local Coulomb solve (sliding, coupled block)", |b| {
        b.iter(|| solve_local(black_box(&w), black_box(&q), FrictionCoefficients::same(0.5), &Vector3::zeros()))
    });
}

fn refit(c: &mut Criterion) {
    let mesh = TetMesh::sphere(0.01, 8).expect("a ball");
    let points: Vec<Vector3<f64>> = mesh.boundary_nodes().iter().map(|&v| mesh.nodes()[v]).collect();
    let prims: Vec<Vec<Vector3<f64>>> = points.iter().map(|p| vec![*p]).collect();
    let mut tree: Bvh<Aabb> = Bvh::build(&prims, 4);
    let moved: Vec<Vector3<f64>> = points.iter().map(|p| p * 1.01).collect();
    c.bench_function(&format!("pad tree refit ({} surface nodes)", points.len()), |b| b.iter(|| tree.refit_by(|k| Aabb { min: moved[k], max: moved[k] })));
}

criterion_group!(kernels, kinematics_and_dynamics, contact, refit);
criterion_main!(kernels);
