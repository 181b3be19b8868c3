//! The constraint solve: the contacts and joint-limit rows, island by island (`islands.rs`).
//! Each island gets a few sweeps of nonlinear block Gauss–Seidel (each contact a 3 × 3 local
//! Coulomb problem, `coulomb.rs`; warm-started), which is enough where the island is well
//! conditioned (a free hand's limits, a grasp on soft pads). An island still above the
//! tolerance after them is solved directly: its working set (the contacts that press or would
//! close, and its rows) assembled densely (`delassus.rs`) and solved by Newton's method on the
//! Alart–Curnier function (`newton.rs`; searched steps, then full steps where those stall), ADMM
//! taking over where both fail (`admm.rs`), until the residual of the exact law is below the
//! tolerance; contacts outside the working set that the result violates join it and the island
//! is solved again.
//!
//! **Bound on the work.** Per island: `gs_sweeps` sweeps (each `O(Σ chain)`), then for a working
//! set of `n ≤ direct_rows` rows one assembly (`O(n nv)`), up to `DIRECT_ROUNDS` rounds of at
//! most `2 newton_iterations` factorisations (a searched solve, then a full-step one; Woodbury
//! over the island's `m` coordinates and the pads' groups, `woodbury.rs`: `O(n m² + m³)` each) and `admm_iterations` iterations (`O(n m)`
//! each, refactorised when ρ changes), over at most `WORKING_SET_ROUNDS` working sets:
//! [`direct_solve_bound`] iterations in all.
//! An island too large for the direct solve is swept to `max_sweeps`. A solve that ends above the
//! tolerance is reported with its reason and its island; a contact at its force limit is a
//! converged contact of a capped law, counted apart.

use nalgebra::{Matrix3, Vector3};

use super::admm;
use super::assemble::ContactBlock;
use super::constraints::{Row, RowKind};
use super::coulomb::{residual, solve_local_capped, ContactStatus};
use super::delassus;
use super::hinges;
use super::islands::Island;
use super::joint_limits;
use super::newton::{self, NewtonFailure, Steps};
use super::report::{SolverFailure, SolverReport, StepReport, UnconvergedReason};
use super::workspace::{SolveWork, VelocitySystem};
use crate::world::{ContactOptions, Model, State};

/// Rounds of Newton (searched, then full steps) then ADMM in one direct solve.
const DIRECT_ROUNDS: usize = 2;
/// Working sets tried per island (each one the last plus the contacts it violated).
const WORKING_SET_ROUNDS: usize = 4;

/// The most Newton and ADMM iterations one island's direct solve makes under `options` (the
/// bound on its work, above): an island that needs more is reported unconverged.
pub fn direct_solve_bound(options: &ContactOptions) -> usize {
    WORKING_SET_ROUNDS * DIRECT_ROUNDS * (2 * options.newton_iterations + options.admm_iterations)
}

/// The solve stage: contacts and joint limits together. Limits join when the velocities would
/// cross them; impulses on one row move the others, so crossed limits are looked for again
/// after each solve, and the islands they join are solved again.
pub(crate) fn stage(model: &Model, state: &mut State, report: &mut StepReport) {
    let State { articulations, work, limit_warm_start, hinges: hinge_states, .. } = state;
    let options = &model.options.contact;
    work.live_rows = 0;
    let scratch = &mut work.assembly_scratch;
    hinges::add_rows(model, articulations, hinge_states, &mut work.systems, &mut work.rows, &mut work.live_rows, scratch);
    // The limits that held last step start from their impulse (warm start, as the contacts do).
    joint_limits::add_held(model, articulations, &mut work.systems, limit_warm_start, &mut work.rows, &mut work.live_rows, scratch);
    finish_velocities(&mut work.systems);
    joint_limits::add_crossed(model, articulations, &work.systems, &mut work.rows, &mut work.live_rows, scratch);
    let blocks = &mut work.assembly.blocks[..work.assembly.live_blocks];
    report.solver = SolverReport { converged: true, warm_start: work.warm_stats, ..SolverReport::default() };
    let mut solved_rows = 0;
    for round in 0..4 {
        let rows = &mut work.rows[..work.live_rows];
        let sw = &mut work.solve;
        sw.islands.build(model.articulations.len(), blocks, rows);
        report.solver.islands = report.solver.islands.max(sw.islands.islands.len());
        for k in 0..sw.islands.islands.len() {
            let island = sw.islands.islands[k].clone();
            // After the first round only the islands a new row joined.
            if round > 0 && !sw.islands.rows_of(&island).iter().any(|&r| r >= solved_rows) {
                continue;
            }
            solve_island(&island, blocks, &mut work.impulse, &mut work.status, rows, &mut work.systems, options, sw, &mut report.solver);
        }
        solved_rows = work.live_rows;
        finish_velocities(&mut work.systems);
        if !joint_limits::add_crossed(model, articulations, &work.systems, &mut work.rows, &mut work.live_rows, scratch) {
            break;
        }
    }
    report.solver.force_limited = blocks.iter().zip(&work.impulse).filter(|(b, p)| p[0] >= b.max_impulse && b.max_impulse.is_finite()).count();
    let held = &work.rows[..work.live_rows];
    hinges::update(model, articulations, &work.systems, held, hinge_states);
    // A locked coordinate's bilateral row holds with an impulse of either sign.
    let limits = || held.iter().filter(|r| r.kind == RowKind::Limit && r.lambda != 0.0);
    report.active_limits = limits().count();
    limit_warm_start.clear();
    limit_warm_start.extend(limits().map(|r| (r.articulation, r.coordinate, r.sign, r.lambda)));
}

/// The end-of-step velocity of every articulation, `v_free + L⁻¹ D^{-1/2} ŷ`: one tree solve.
fn finish_velocities(systems: &mut [VelocitySystem]) {
    for s in systems.iter_mut() {
        s.constrained.copy_from(&s.velocity);
        if s.half_impulse.iter().all(|y| *y == 0.0) {
            continue;
        }
        let VelocitySystem { factor, constrained, half_impulse, inv_sqrt_pivot, scratch, .. } = s;
        for ((x, y), d) in scratch.iter_mut().zip(half_impulse.iter()).zip(inv_sqrt_pivot.iter()) {
            *x = y * d;
        }
        factor.lower_half_solve(scratch.as_mut_slice());
        *constrained += &*scratch;
    }
}

/// Solves one island, accumulating into `solver`.
#[allow(clippy::too_many_arguments)]
fn solve_island(
    island: &Island,
    blocks: &mut [ContactBlock],
    impulse: &mut [Vector3<f64>],
    status: &mut [ContactStatus],
    rows: &mut [Row],
    systems: &mut [VelocitySystem],
    options: &ContactOptions,
    sw: &mut SolveWork,
    solver: &mut SolverReport,
) {
    let tolerance = options.tolerance;
    let SolveWork {
        islands,
        contacts,
        rows: row_ids,
        working,
        articulations,
        problem,
        x,
        best,
        best_velocity,
        delassus: delassus_work,
        newton: newton_work,
        admm: admm_work,
    } = sw;
    contacts.clear();
    contacts.extend_from_slice(islands.contacts_of(island));
    row_ids.clear();
    row_ids.extend_from_slice(islands.rows_of(island));
    let (contacts, row_ids): (&[usize], &[usize]) = (contacts, row_ids);
    // Gauss–Seidel first: a well-conditioned island converges in a sweep or two. One sweep at
    // least, even from a warm start already within the tolerance: it keeps a resting contact
    // from sitting at the tolerance step after step.
    let mut residual_now = f64::INFINITY;
    let mut sweeps = 0;
    let gauss_seidel = |until: usize,
                        sweeps: &mut usize,
                        residual_now: &mut f64,
                        blocks: &mut [ContactBlock],
                        impulse: &mut [Vector3<f64>],
                        status: &mut [ContactStatus],
                        rows: &mut [Row],
                        systems: &mut [VelocitySystem]| {
        let mut history = [f64::INFINITY; 3];
        while *residual_now > tolerance && *sweeps < until {
            sweep(blocks, impulse, status, rows, systems, contacts, row_ids, options.proximal);
            *sweeps += 1;
            *residual_now = measure(blocks, impulse, rows, systems, contacts, row_ids);
            history = [history[1], history[2], *residual_now];
            // Escalate as soon as the rate of the last two sweeps says the cap will come first:
            // Gauss–Seidel's contraction is linear, its rate set by the island's conditioning.
            if history[0].is_finite() && *residual_now > tolerance {
                let rate = (history[2] / history[0]).sqrt();
                let needed = if rate < 1.0 { (tolerance / history[2]).ln() / rate.ln() } else { f64::INFINITY };
                if *sweeps as f64 + needed > until as f64 {
                    break;
                }
            }
        }
    };
    gauss_seidel(options.gs_sweeps, &mut sweeps, &mut residual_now, blocks, impulse, status, rows, systems);
    let mut failure = None;
    if residual_now > tolerance {
        for _ in 0..WORKING_SET_ROUNDS {
            // The working set: what presses, what would close.
            working.clear();
            for &c in contacts {
                if impulse[c] != Vector3::zeros() || blocks[c].velocity(&impulse[c], systems)[0] < 0.0 {
                    working.push(c);
                }
            }
            let n = delassus::size(working, row_ids);
            if n > options.direct_rows {
                // Too large to factorise within the step: Gauss–Seidel to its cap.
                gauss_seidel(options.max_sweeps, &mut sweeps, &mut residual_now, blocks, impulse, status, rows, systems);
                failure = Some(UnconvergedReason::TooLarge);
                break;
            }
            island_articulations(island, blocks, rows, contacts, row_ids, articulations);
            delassus::build(blocks, impulse, rows, systems, working, row_ids, articulations, problem, x, delassus_work);
            solver.direct_islands += 1;
            solver.largest_direct = solver.largest_direct.max(n);
            // Neither method's residual falls monotonically (Newton descends its merit function,
            // ADMM its augmented Lagrangian): the best iterate is kept, and a worse one is never
            // applied — at worst the island keeps its Gauss–Seidel impulses.
            best.clear();
            best.extend_from_slice(x);
            best_velocity.resize(problem.n(), 0.0);
            problem.velocity(best, best_velocity);
            let mut best_residual = problem.residual(best, best_velocity);
            let mut keep = |x: &[f64], residual: f64, best: &mut Vec<f64>| {
                if residual < best_residual {
                    best_residual = residual;
                    best.copy_from_slice(x);
                }
            };
            let mut reason = None;
            for _ in 0..DIRECT_ROUNDS {
                let outcome = newton::solve(problem, x, tolerance, options.newton_iterations, Steps::Searched, newton_work);
                solver.newton_iterations += outcome.iterations;
                keep(x, outcome.residual, best);
                reason = outcome.failure.map(unconverged_reason);
                if reason.is_none() {
                    break;
                }
                // The searched steps stall where many contacts must change between sticking and
                // sliding at once (a sheet's line contact on the die as a hand pushes it): each
                // step is cut at the first kink, one contact a step. Full steps cross them all.
                let outcome = newton::solve(problem, x, tolerance, options.newton_iterations, Steps::Full, newton_work);
                solver.newton_iterations += outcome.iterations;
                keep(x, outcome.residual, best);
                if outcome.failure.is_none() {
                    reason = None;
                    break;
                }
                let outcome = admm::solve(problem, x, tolerance, options.admm_iterations, admm_work);
                solver.admm_iterations += outcome.iterations;
                solver.factorisations += outcome.factorisations;
                keep(x, outcome.residual, best);
                if outcome.residual <= tolerance {
                    reason = None;
                    break;
                }
            }
            x.copy_from_slice(best);
            write_back(blocks, impulse, rows, systems, contacts, row_ids, working, x, &delassus_work.offset);
            residual_now = measure(blocks, impulse, rows, systems, contacts, row_ids);
            failure = reason;
            if residual_now <= tolerance || reason.is_some() {
                break;
            }
            // Converged on the working set, but a contact outside it is violated: it joins.
        }
        if residual_now <= tolerance {
            failure = None;
        } else if failure.is_none() {
            failure = Some(UnconvergedReason::IterationCap);
        }
    }
    solver.sweeps += sweeps;
    set_statuses(blocks, impulse, status, systems, contacts, tolerance);
    solver.residual = solver.residual.max(residual_now);
    if let Some(reason) = failure {
        solver.converged = false;
        let rows_of_island = 3 * contacts.len() + row_ids.len();
        let worse = solver.failure.is_none_or(|f| f.residual < residual_now);
        if worse {
            solver.failure = Some(SolverFailure { reason, articulation: island.articulation, residual: residual_now, rows: rows_of_island });
        }
    }
}

/// The report's name for how a Newton solve failed.
fn unconverged_reason(failure: NewtonFailure) -> UnconvergedReason {
    match failure {
        NewtonFailure::LineSearch => UnconvergedReason::NoDescent,
        NewtonFailure::Singular => UnconvergedReason::Singular,
        NewtonFailure::IterationCap => UnconvergedReason::IterationCap,
    }
}

/// The island's articulations (those its constraints move), ascending.
fn island_articulations(island: &Island, blocks: &[ContactBlock], rows: &[Row], contacts: &[usize], row_ids: &[usize], out: &mut Vec<usize>) {
    out.clear();
    out.push(island.articulation);
    out.extend(contacts.iter().flat_map(|&c| blocks[c].parts().iter().map(|p| p.articulation)));
    out.extend(row_ids.iter().map(|&r| rows[r].articulation));
    out.sort_unstable();
    out.dedup();
}

/// The direct solve's impulses back into the contacts and rows, and the island's half-solved
/// impulses and pad velocities rebuilt from them.
#[allow(clippy::too_many_arguments)]
fn write_back(
    blocks: &mut [ContactBlock],
    impulse: &mut [Vector3<f64>],
    rows: &mut [Row],
    systems: &mut [VelocitySystem],
    contacts: &[usize],
    row_ids: &[usize],
    working: &[usize],
    x: &[f64],
    offset: &[usize],
) {
    for &c in working {
        let o = offset[c];
        impulse[c] = Vector3::new(x[o], x[o + 1], x[o + 2]);
    }
    let row_start = 3 * working.len();
    for (k, &r) in row_ids.iter().enumerate() {
        rows[r].lambda = x[row_start + k];
    }
    // Rebuild from zero: the island's articulations' ŷ and its contacts' pad velocities.
    for &c in contacts {
        for p in blocks[c].parts() {
            systems[p.articulation].half_impulse.fill(0.0);
        }
        blocks[c].pad_velocity = Vector3::zeros();
    }
    for &r in row_ids {
        systems[rows[r].articulation].half_impulse.fill(0.0);
    }
    for &c in contacts {
        let p = impulse[c];
        if p == Vector3::zeros() {
            continue;
        }
        for part in blocks[c].parts() {
            part.apply(&p, systems[part.articulation].half_impulse.as_mut_slice());
        }
        for k in 0..blocks[c].couplings.len() {
            let (j, w_ji) = blocks[c].couplings[k];
            blocks[j].pad_velocity += w_ji * p;
        }
    }
    for &r in row_ids {
        let lambda = rows[r].lambda;
        if lambda != 0.0 {
            rows[r].apply(lambda, systems);
        }
    }
}

/// Each contact's status from its impulse and velocity.
fn set_statuses(
    blocks: &[ContactBlock],
    impulse: &[Vector3<f64>],
    status: &mut [ContactStatus],
    systems: &[VelocitySystem],
    contacts: &[usize],
    tolerance: f64,
) {
    for &c in contacts {
        let p = impulse[c];
        status[c] = if p[0] <= 0.0 {
            ContactStatus::Open
        } else {
            let u = blocks[c].velocity(&p, systems);
            if u[1].hypot(u[2]) > tolerance {
                ContactStatus::Slip
            } else {
                ContactStatus::Stick
            }
        };
    }
}

/// One Gauss–Seidel sweep over an island: every contact's local problem (the proximal one, a
/// contact carrying at most its force limit), then every row.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sweep(
    blocks: &mut [ContactBlock],
    impulse: &mut [Vector3<f64>],
    status: &mut [ContactStatus],
    rows: &mut [Row],
    systems: &mut [VelocitySystem],
    contacts: &[usize],
    row_ids: &[usize],
    proximal: f64,
) {
    for &i in contacts {
        let u = blocks[i].velocity(&impulse[i], systems);
        // Proximal local problem: the law between P and u(P) + ρ (P − P_previous), i.e. the block
        // W + ρ I with q shifted by −ρ P_previous (ρ relative to the block's mean diagonal).
        let rho = proximal * blocks[i].w.trace() / 3.0;
        let local = blocks[i].w + Matrix3::identity() * rho;
        let q = u - local * impulse[i];
        let (p, st, _) = solve_local_capped(&local, &q, blocks[i].friction, &impulse[i], blocks[i].max_impulse);
        let delta = p - impulse[i];
        if delta != Vector3::zeros() {
            for part in blocks[i].parts() {
                part.apply(&delta, systems[part.articulation].half_impulse.as_mut_slice());
            }
            for k in 0..blocks[i].couplings.len() {
                let (j, w_ji) = blocks[i].couplings[k];
                blocks[j].pad_velocity += w_ji * delta;
            }
            impulse[i] = p;
        }
        status[i] = st;
    }
    for &r in row_ids {
        rows[r].relax(systems);
    }
}

/// Largest residual over an island's contacts and rows.
pub(crate) fn measure(
    blocks: &[ContactBlock],
    impulse: &[Vector3<f64>],
    rows: &[Row],
    systems: &[VelocitySystem],
    contacts: &[usize],
    row_ids: &[usize],
) -> f64 {
    let mut worst: f64 = 0.0;
    for &i in contacts {
        let b = &blocks[i];
        let u = b.velocity(&impulse[i], systems);
        worst = worst.max(residual(&b.w, &impulse[i], &u, b.friction.static_mu, b.max_impulse));
    }
    for &r in row_ids {
        worst = worst.max(rows[r].residual(systems));
    }
    worst
}
