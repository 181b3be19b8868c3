//! The constraint solve: nonlinear block Gauss–Seidel over the contacts (each a 3 × 3 local
//! Coulomb problem, `coulomb.rs`) and the joint-limit rows, on impulses, warm-started, stopped by
//! the largest residual of the contact law (thesis §IV.3.3.4; SPEC §4).

use nalgebra::{Matrix3, Vector3};

use super::assemble::ContactBlock;
use super::constraints::Row;
use super::coulomb::{residual, solve_local, ContactStatus};
use super::report::SolverReport;
use super::VelocitySystem;

/// Sweeps between residual measurements.
const RESIDUAL_EVERY: usize = 4;

/// Relative velocity of a contact now (contact frame), bound not subtracted.
fn contact_velocity(block: &ContactBlock, impulse: &Vector3<f64>, systems: &[VelocitySystem]) -> Vector3<f64> {
    let mut u = block.offset + block.pad_velocity + block.pad_self * impulse;
    for p in &block.parts {
        // Only the coordinates of the touched body's chain (the tree's sparsity).
        let v = &systems[p.articulation].velocity;
        for &k in &p.touched {
            let vk = v[k];
            u[0] += p.jacobian_t[(k, 0)] * vk;
            u[1] += p.jacobian_t[(k, 1)] * vk;
            u[2] += p.jacobian_t[(k, 2)] * vk;
        }
    }
    u
}

/// Applies an impulse change on contact `i` to the articulations and to the contacts sharing its pad.
fn apply(blocks: &mut [ContactBlock], i: usize, delta: &Vector3<f64>, systems: &mut [VelocitySystem]) {
    for p in &blocks[i].parts {
        let v = &mut systems[p.articulation].velocity;
        for c in 0..3 {
            v.axpy(delta[c], &p.response.column(c), 1.0);
        }
    }
    for k in 0..blocks[i].couplings.len() {
        let (j, w_ji) = blocks[i].couplings[k];
        blocks[j].pad_velocity += w_ji * delta;
    }
}

/// Starts from the previous step's impulses (already projected into the cones).
pub(crate) fn warm_start(blocks: &mut [ContactBlock], impulse: &[Vector3<f64>], systems: &mut [VelocitySystem]) {
    for (i, p) in impulse.iter().enumerate() {
        if *p != Vector3::zeros() {
            apply(blocks, i, p, systems);
        }
    }
}

/// Solves contacts and rows together from the current impulses; velocities in `systems` end
/// constrained.
pub(crate) fn solve(blocks: &mut [ContactBlock], impulse: &mut [Vector3<f64>], status: &mut [ContactStatus], rows: &mut [Row], systems: &mut [VelocitySystem], max_sweeps: usize, tolerance: f64, proximal: f64) -> SolverReport {
    let mut report = SolverReport::default();
    for sweep in 0..max_sweeps {
        report.sweeps += 1;
        sweep_once(blocks, impulse, status, rows, systems, proximal);
        // The residual costs about half a sweep: measured on every fourth sweep and at the cap.
        if sweep % RESIDUAL_EVERY == RESIDUAL_EVERY - 1 || sweep + 1 == max_sweeps || sweep == 0 {
            report.residual = measure(blocks, impulse, status, rows, systems);
            if report.residual <= tolerance {
                report.converged = true;
                break;
            }
        }
    }
    report
}

/// One Gauss–Seidel sweep: every contact's local problem, then every row.
pub(crate) fn sweep_once(blocks: &mut [ContactBlock], impulse: &mut [Vector3<f64>], status: &mut [ContactStatus], rows: &mut [Row], systems: &mut [VelocitySystem], proximal: f64) {
    for i in 0..blocks.len() {
        let u = contact_velocity(&blocks[i], &impulse[i], systems);
        // Proximal local problem: the law between P and u(P) + ρ (P − P_previous), i.e. the block
        // W + ρ I with q shifted by −ρ P_previous (ρ relative to the block's mean diagonal).
        let rho = proximal * blocks[i].w.trace() / 3.0;
        let local = blocks[i].w + Matrix3::identity() * rho;
        let mut q = u - local * impulse[i];
        q[0] -= blocks[i].bound;
        let (p, st) = solve_local(&local, &q, blocks[i].friction, &impulse[i]);
        let delta = p - impulse[i];
        if delta != Vector3::zeros() {
            apply(blocks, i, &delta, systems);
            impulse[i] = p;
        }
        status[i] = st;
    }
    for row in rows.iter_mut() {
        row.relax(systems);
    }
}

/// Largest residual over contacts and rows.
pub(crate) fn measure(blocks: &[ContactBlock], impulse: &[Vector3<f64>], status: &[ContactStatus], rows: &[Row], systems: &[VelocitySystem]) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, b) in blocks.iter().enumerate() {
        let mut u = contact_velocity(b, &impulse[i], systems);
        u[0] -= b.bound;
        let mu = if status[i] == ContactStatus::Slip { b.friction.dynamic_mu } else { b.friction.static_mu };
        worst = worst.max(residual(&b.w, &impulse[i], &u, mu));
    }
    for r in rows {
        worst = worst.max(r.residual(systems));
    }
    worst
}
