//! The constraint solve: nonlinear block Gauss–Seidel over the contacts (each a 3 × 3 local
//! Coulomb problem, `coulomb.rs`) and the joint-limit rows, on impulses, warm-started, stopped by
//! the largest residual of the contact law (thesis §IV.3.3.4; SPEC §4).

use nalgebra::{Matrix3, Vector3};

use super::assemble::ContactBlock;
use super::constraints::Row;
use super::coulomb::{residual, solve_local, ContactStatus};
use super::joint_limits;
use super::report::{SolverReport, StepReport};
use super::workspace::VelocitySystem;
use crate::world::{ContactOptions, Model, State};

/// The solve stage: contacts and joint limits together. Limits join when the velocities would
/// cross them; impulses on one row move the others, so crossed limits are looked for again
/// after each solve.
pub(crate) fn stage(model: &Model, state: &mut State, report: &mut StepReport) {
    let State { articulations, work, limit_warm_start, .. } = state;
    let options = &model.options.contact;
    work.live_rows = 0;
    // The limits that held last step start from their impulse (warm start, as the contacts do).
    joint_limits::add_held(model, articulations, &mut work.systems, limit_warm_start, &mut work.rows, &mut work.live_rows);
    joint_limits::add_crossed(model, articulations, &work.systems, &mut work.rows, &mut work.live_rows);
    let blocks = &mut work.assembly.blocks[..work.assembly.live_blocks];
    for _round in 0..4 {
        let rows = &mut work.rows[..work.live_rows];
        let r = solve(blocks, &mut work.impulse, &mut work.status, rows, &mut work.systems, options);
        report.solver = SolverReport { sweeps: report.solver.sweeps + r.sweeps, ..r };
        if !joint_limits::add_crossed(model, articulations, &work.systems, &mut work.rows, &mut work.live_rows) {
            break;
        }
    }
    let held = &work.rows[..work.live_rows];
    report.active_limits = held.iter().filter(|r| r.lambda > 0.0).count();
    limit_warm_start.clear();
    limit_warm_start.extend(held.iter().filter(|r| r.lambda > 0.0).map(|r| (r.articulation, r.coordinate, r.sign, r.lambda)));
}

/// Sweeps between residual measurements.
const RESIDUAL_EVERY: usize = 4;

/// A stalled solve stops early only while its residual is above this many tolerances.
const STALL_FLOOR: f64 = 100.0;

/// Relative velocity of a contact now (contact frame), bound not subtracted.
fn contact_velocity(block: &ContactBlock, impulse: &Vector3<f64>, systems: &[VelocitySystem]) -> Vector3<f64> {
    let mut u = block.offset + block.pad_velocity + block.pad_self * impulse;
    for p in block.parts() {
        // Only the coordinates of the touched body's chain (the tree's sparsity).
        let v = &systems[p.articulation].velocity;
        for (&k, j) in p.touched.iter().zip(&p.jacobian) {
            let vk = v[k];
            u[0] += j[0] * vk;
            u[1] += j[1] * vk;
            u[2] += j[2] * vk;
        }
    }
    u
}

/// Applies an impulse change on contact `i` to the articulations and to the contacts sharing its pad.
fn apply(blocks: &mut [ContactBlock], i: usize, delta: &Vector3<f64>, systems: &mut [VelocitySystem]) {
    for p in blocks[i].parts() {
        let v = systems[p.articulation].velocity.as_mut_slice();
        let nv = v.len();
        let (r0, rest) = p.response.split_at(nv);
        let (r1, r2) = rest.split_at(nv);
        for (k, vk) in v.iter_mut().enumerate() {
            *vk += delta[0] * r0[k] + delta[1] * r1[k] + delta[2] * r2[k];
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
pub(crate) fn solve(
    blocks: &mut [ContactBlock],
    impulse: &mut [Vector3<f64>],
    status: &mut [ContactStatus],
    rows: &mut [Row],
    systems: &mut [VelocitySystem],
    options: &ContactOptions,
) -> SolverReport {
    let ContactOptions { max_sweeps, tolerance, proximal, stall_sweeps, stall_ratio, .. } = *options;
    let mut report = SolverReport::default();
    // The residual a stall window started from, and the sweep it was measured at.
    let (mut window_residual, mut window_start) = (f64::INFINITY, 0);
    for sweep in 0..max_sweeps {
        report.sweeps += 1;
        // Contacts left open are skipped between full sweeps (most of a margin's speculative
        // contacts stay open); the residual measurement looks at every contact, so the solve
        // cannot stop while one of them is violated, and the next full sweep solves it.
        let full = sweep % RESIDUAL_EVERY == 0;
        sweep_once(blocks, impulse, status, rows, systems, proximal, full);
        // The residual costs about half a sweep: measured on every fourth sweep and at the cap.
        if sweep % RESIDUAL_EVERY == RESIDUAL_EVERY - 1 || sweep + 1 == max_sweeps || sweep == 0 {
            report.residual = measure(blocks, impulse, status, rows, systems);
            if report.residual <= tolerance {
                report.converged = true;
                break;
            }
            if stall_sweeps > 0 && sweep >= window_start + stall_sweeps {
                // Only far from the tolerance: near it, a slowly settling solve (a box rocking to
                // rest on a mesh's corners) still needs its sweeps.
                if report.residual > stall_ratio * window_residual && report.residual > STALL_FLOOR * tolerance {
                    report.stalled = true;
                    break;
                }
                (window_residual, window_start) = (report.residual, sweep);
            } else if window_residual == f64::INFINITY {
                (window_residual, window_start) = (report.residual, sweep);
            }
        }
    }
    report
}

/// One Gauss–Seidel sweep: every contact's local problem (only those carrying an impulse or not
/// yet open unless `full`), then every row.
pub(crate) fn sweep_once(
    blocks: &mut [ContactBlock],
    impulse: &mut [Vector3<f64>],
    status: &mut [ContactStatus],
    rows: &mut [Row],
    systems: &mut [VelocitySystem],
    proximal: f64,
    full: bool,
) {
    for i in 0..blocks.len() {
        if !full && status[i] == ContactStatus::Open && impulse[i] == Vector3::zeros() {
            continue;
        }
        let u = contact_velocity(&blocks[i], &impulse[i], systems);
        // Proximal local problem: the law between P and u(P) + ρ (P − P_previous), i.e. the block
        // W + ρ I with q shifted by −ρ P_previous (ρ relative to the block's mean diagonal).
        let rho = proximal * blocks[i].w.trace() / 3.0;
        let local = blocks[i].w + Matrix3::identity() * rho;
        let mut q = u - local * impulse[i];
        q[0] -= blocks[i].bound;
        let (mut p, st) = solve_local(&local, &q, blocks[i].friction, &impulse[i]);
        if p[0] > blocks[i].max_impulse {
            // The side gives way: the whole impulse scaled onto the limit stays in the cone.
            p *= blocks[i].max_impulse / p[0];
        }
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
        if impulse[i][0] >= b.max_impulse {
            // Yielding at its limit: the law there is the limit itself.
            continue;
        }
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
