//! The direct solve of an island's contact problem (`ncp.rs`): a nonsmooth Newton method on
//! Alart and Curnier's augmented-Lagrangian form of the exact Coulomb law (P. Alart, A. Curnier,
//! "A mixed formulation for frictional contact problems prone to Newton like solution methods",
//! *Comput. Methods Appl. Mech. Eng.* 92, 1991; in the "Jean–Moreau" variant whose disk radius is
//! `μ P_n`, as in Siconos's `fc3d_nonsmooth_Newton_AlartCurnier`; V. Acary, M. Brémond,
//! O. Huber, "On solving contact problems with Coulomb friction: formulations and numerical
//! comparisons", 2018, compare it with the other methods). Per contact, with `r = 3 / tr W_ii`:
//!
//! ```text
//! F_n = P_n − proj_[0, cap](P_n − r u_n)
//! F_t = P_t − proj_disk(μ proj_[0, cap] P_n)(P_t − r u_t)
//! ```
//!
//! zero exactly where the contact obeys Signorini–Coulomb (a contact at its force limit `cap`
//! may close and slides on the cap's rim); a scalar row has `F = λ − clamp(λ − r u, lower, upper)`.
//! Each iteration solves the generalised Jacobian `(A + B (W + η I)) Δ = −F` — `A` and `B` block
//! diagonal, piecewise constant in the contact's region (open, sticking, sliding, at the cap) —
//! with an open constraint's rows eliminated (`Δ = −P`), then backtracks on `½ ‖F / r‖²` (each
//! constraint's residual in velocity, as the tolerance measures it; Armijo, non-monotone:
//! against the largest merit of the last four iterates, so that a full step across a kink — a
//! contact changing region under it — is not cut to nothing).
//! With `W = Zᵀ Z + C` the Jacobian is `E + (B Zᵀ) Z`, `E = A + B (C + η I)` block diagonal over
//! the pads' groups, and is solved by the Woodbury identity (`woodbury.rs`) at the cost of the
//! island's coordinates, not its contacts. `η = 1e-8 max W_ii` on a rigid constraint keeps the
//! Jacobian regular where `W` is singular (more contacts than the bodies have freedoms: a box on
//! its four corners) without changing the solution; a constraint with a compliance of its own (a
//! pad node, a sheet's surface, an elastic hinge: `C_kk ≥ 1e-6 W_kk`) is regular by it and gets
//! no `η`, so its rows stay exact — regularised, the directions only that compliance holds (a
//! sheet's line contact on the die) converged at the rate `η / (C + η)`, stalling just above the
//! tolerance — unless another contact loads the same pad node (a fingertip's node pinched
//! between the punch and the sheet): the pad sees only the sum of the two forces, and their
//! difference is a null direction of `W` that only `η` regularises, and both get `1e-10 max W_ii`:
//! along such a direction a step moves by `q / η`, and at 1e-8 a crushed fingertip's impulses
//! crept 2e-4 N s an iteration towards a solution 0.05 N s away, its steps ending unconverged.
//! (1e-10 on every rigid constraint too left the rigid power grasp's hyperstatic squeeze above
//! the tolerance in 5 of 1 000 steps.) Once the regions are right a step is exact: the iteration
//! count does not grow with the conditioning of `W` (a light sheet on stiff tools).
//!
//! Where the line search has to cut a step below 1/64, the next Jacobian is damped in the manner
//! of Levenberg and Marquardt: `δ · mean W_kk` is added to every constraint's `η` (`δ` from 1e-6,
//! ×10 while steps stay that short, ÷10 after a step of at least a half, back to 0 below 1e-9).
//! `F` is not changed, so neither is the solution. A hyperstatic squeeze (hard capsules on a
//! light cylinder) sits a little above the tolerance with some contacts on the verge of sliding;
//! there the undamped direction is dominated by `W`'s near-null directions and the search
//! accepted steps of 0.002–0.004 for a 1 % gain per iteration, ending at the iteration cap in
//! 483 of the rigid power grasp's 1 289 direct solves; damped, 65 of 1 238 end there.
//!
//! With [`Steps::Full`] (the second try of an island the searched solve left unconverged) a step
//! Armijo refuses is taken whole and the best iterate by residual is returned: where many
//! contacts must change region at once the search cuts each step at the first kink, one contact
//! a step.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::ncp::{IslandProblem, Law};
use super::woodbury::Woodbury;

/// Armijo's sufficient-decrease fraction.
const ARMIJO: f64 = 1e-4;
/// Iterates whose merit a non-monotone line search compares with.
const NONMONOTONE_MEMORY: usize = 4;
/// Step halvings before a line search gives up.
const HALVINGS: usize = 24;
/// Jacobian regularisation of a rigid constraint, relative to the largest diagonal of `W`.
const REGULARISATION: f64 = 1e-8;
/// The regularisation of a contact sharing its pad node with another (`IslandProblem::
/// shares_compliance`), relative to the largest diagonal of `W`: along their null direction a step
/// moves by `q / η`, so this one is small.
const SHARED_NODE_REGULARISATION: f64 = 1e-10;
/// The Levenberg–Marquardt damping after a short step, relative to each constraint's mean
/// diagonal of `W`: its first value, and the step below which it grows.
const FIRST_DAMPING: f64 = 1e-6;
const SHORT_STEP: f64 = 1.0 / 64.0;
/// After a line search that found no step: the damping the iteration is retried with, how much
/// it grows at each further failure, and the largest tried before the solve gives up.
const FIRST_RETRY_DAMPING: f64 = 1e-4;
const RETRY_DAMPING_GROWTH: f64 = 100.0;
const MOST_DAMPING: f64 = 1e4;
/// A constraint whose own compliance is at least this share of its diagonal of `W` is regular
/// by it (a pad's node, a sheet's surface, an elastic hinge) and is not regularised: its rows of
/// the Jacobian stay exact.
const REGULAR_BY_COMPLIANCE: f64 = 1e-6;

/// How a Newton solve chooses its step length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Steps {
    /// Backtracking (non-monotone Armijo) on the merit.
    Searched,
    /// The full step whenever Armijo refuses it, the best iterate by residual kept and returned:
    /// the second try of an island the searched solve left unconverged.
    Full,
}

/// How a Newton solve ended unconverged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewtonFailure {
    /// No step along the Newton direction lowered `‖F‖` (the regions the direction assumed
    /// changed under it: a contact about to switch between sticking and sliding, or a jam).
    LineSearch,
    /// The generalised Jacobian could not be factorised.
    Singular,
    /// The iteration budget ran out.
    IterationCap,
}

/// What a Newton solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct NewtonOutcome {
    pub iterations: usize,
    pub residual: f64,
    pub failure: Option<NewtonFailure>,
}

/// A constraint's share of `F` and of the generalised Jacobian.
#[derive(Clone, Copy, Debug, Default)]
struct Local {
    f: Vector3<f64>,
    a: Matrix3<f64>,
    b: Matrix3<f64>,
    /// Whole constraint open: `A = I`, `B = 0`.
    open: bool,
}

/// The Newton solve's buffers.
#[derive(Clone, Debug, Default)]
pub(crate) struct NewtonWork {
    u: Vec<f64>,
    trial: Vec<f64>,
    u_trial: Vec<f64>,
    dx: Vec<f64>,
    open_step: Vec<f64>,
    w_open: Vec<f64>,
    rhs: Vec<f64>,
    locals: Vec<Local>,
    trial_locals: Vec<Local>,
    scales: Vec<f64>,
    /// Per constraint, the regularisation its Jacobian rows get.
    regularisation: Vec<f64>,
    /// Per row, its index in the reduced system (`usize::MAX`: eliminated), and per reduced
    /// row its row.
    reduced: Vec<usize>,
    rows: Vec<usize>,
    /// Per row, its constraint and its place in it.
    owner: Vec<(usize, usize)>,
    /// Per group with reduced rows: those rows as reduced indices and as problem rows.
    groups: Vec<Vec<usize>>,
    group_rows: Vec<Vec<usize>>,
    /// A scratch of `n` entries, `usize::MAX` between uses.
    local: Vec<usize>,
    solver: Woodbury,
    /// The best iterate of a full-step solve.
    best: Vec<f64>,
}

/// The Alart–Curnier function of every constraint at `x` with velocity `u`; returns `½ ‖F‖²`.
fn evaluate(problem: &IslandProblem, scales: &[f64], x: &[f64], u: &[f64], locals: &mut Vec<Local>) -> f64 {
    locals.clear();
    let mut merit = 0.0;
    for (&(o, law), &r) in problem.laws.iter().zip(scales) {
        let mut l = Local::default();
        match law {
            Law::Contact { mu, cap } => {
                let (pn, un) = (x[o], u[o]);
                let xn = pn - r * un;
                let normal_open = xn <= 0.0;
                if normal_open || xn >= cap {
                    l.f[0] = if normal_open { pn } else { pn - cap };
                    l.a[(0, 0)] = 1.0;
                } else {
                    l.f[0] = r * un;
                    l.b[(0, 0)] = r;
                }
                let pn_c = pn.clamp(0.0, cap);
                let radius = mu * pn_c;
                let d_radius = if pn > 0.0 && pn < cap { mu } else { 0.0 };
                let pt = Vector2::new(x[o + 1], x[o + 2]);
                let ut = Vector2::new(u[o + 1], u[o + 2]);
                let y = pt - ut * r;
                let ny = y.norm();
                if ny <= radius {
                    l.f[1] = r * ut[0];
                    l.f[2] = r * ut[1];
                    l.b[(1, 1)] = r;
                    l.b[(2, 2)] = r;
                } else {
                    let yh = y / ny;
                    let ft = pt - yh * radius;
                    l.f[1] = ft[0];
                    l.f[2] = ft[1];
                    let k = radius / ny;
                    for i in 0..2 {
                        for j in 0..2 {
                            let d = (if i == j { 1.0 } else { 0.0 } - yh[i] * yh[j]) * k;
                            l.a[(1 + i, 1 + j)] = if i == j { 1.0 } else { 0.0 } - d;
                            l.b[(1 + i, 1 + j)] = r * d;
                        }
                        l.a[(1 + i, 0)] = -d_radius * yh[i];
                    }
                    l.open = normal_open && radius == 0.0;
                }
            }
            Law::Row { lower, upper, .. } => {
                let (lambda, v) = (x[o], u[o]);
                let shifted = lambda - r * v;
                if shifted > lower && shifted < upper {
                    l.f[0] = r * v;
                    l.b[(0, 0)] = r;
                } else {
                    l.f[0] = lambda - if shifted <= lower { lower } else { upper };
                    l.a[(0, 0)] = 1.0;
                    l.open = true;
                }
            }
        }
        // F / r is the constraint's residual in velocity (`IslandProblem::residual`): the merit
        // weighs every constraint as the tolerance does — a light fingertip's limit row (W_kk of
        // 1e4) as much as a sheet's contact (W_kk below 1), which in impulse units it outweighed
        // by 1e8, so that steps the tolerance called worse passed the line search and the reverse.
        merit += 0.5 * l.f.norm_squared() / (r * r);
        locals.push(l);
    }
    merit
}

/// Solves `problem` from `x` (overwritten with the iterate reached, projected onto the
/// admissible set) to `tolerance` within `max_iterations` Newton steps.
pub(crate) fn solve(problem: &mut IslandProblem, x: &mut [f64], tolerance: f64, max_iterations: usize, steps: Steps, work: &mut NewtonWork) -> NewtonOutcome {
    let n = problem.n();
    let m = problem.coordinates;
    let NewtonWork {
        u,
        trial,
        u_trial,
        dx,
        open_step,
        w_open,
        rhs,
        locals,
        trial_locals,
        scales,
        regularisation,
        reduced,
        rows,
        owner,
        groups,
        group_rows,
        local,
        solver,
        best,
    } = work;
    local.clear();
    local.resize(n, usize::MAX);
    for v in [&mut *u, &mut *trial, &mut *u_trial, &mut *dx, &mut *open_step, &mut *w_open, &mut *rhs] {
        v.clear();
        v.resize(n, 0.0);
    }
    let largest = problem.largest_diagonal();
    let (eta, shared_eta) = (REGULARISATION * largest, SHARED_NODE_REGULARISATION * largest);
    regularisation.clear();
    regularisation.extend((0..problem.laws.len()).map(|k| {
        if problem.shares_compliance(k) {
            shared_eta
        } else if problem.own_compliance(k) >= REGULAR_BY_COMPLIANCE * problem.mean_diagonal(k) {
            0.0
        } else {
            eta
        }
    }));
    scales.clear();
    scales.extend((0..problem.laws.len()).map(|k| {
        let diagonal = problem.mean_diagonal(k);
        if diagonal > 0.0 {
            1.0 / diagonal
        } else {
            1.0
        }
    }));
    owner.clear();
    owner.resize(n, (0, 0));
    for (k, &(o, law)) in problem.laws.iter().enumerate() {
        for a in 0..law.dim() {
            owner[o + a] = (k, a);
        }
    }
    problem.velocity(x, u);
    let mut merit = evaluate(problem, scales, x, u, locals);
    // Non-monotone Armijo (Grippo, Lampariello, Lucidi, SIAM J. Numer. Anal. 23, 1986): a step
    // is measured against the largest merit of the last few iterates, so a full Newton step that
    // crosses a kink (a contact's region changing under it) is not cut to nothing.
    let mut recent = [merit; NONMONOTONE_MEMORY];
    let mut outcome = NewtonOutcome { iterations: 0, residual: problem.residual(x, u), failure: None };
    let mut damping = 0.0_f64;
    // Full steps keep their best iterate (a searched solve's merit only falls).
    let full = steps == Steps::Full;
    best.clear();
    if full {
        best.extend_from_slice(&x[..n]);
    }
    let mut best_residual = outcome.residual;
    while outcome.residual > tolerance {
        if outcome.iterations == max_iterations {
            outcome.failure = Some(NewtonFailure::IterationCap);
            break;
        }
        outcome.iterations += 1;
        // The reduced system over the constraints that are not wholly open.
        reduced.clear();
        reduced.resize(n, usize::MAX);
        rows.clear();
        open_step.fill(0.0);
        for (&(o, law), l) in problem.laws.iter().zip(locals.iter()) {
            for a in 0..law.dim() {
                if l.open {
                    // A = I, B = 0: the step that zeroes F (an open contact drops its impulse,
                    // a row at a bound goes to it).
                    open_step[o + a] = -l.f[a];
                } else {
                    reduced[o + a] = rows.len();
                    rows.push(o + a);
                }
            }
        }
        let n_r = rows.len();
        let mut used = 0;
        for members in problem.groups() {
            if used == groups.len() {
                groups.push(Vec::new());
                group_rows.push(Vec::new());
            }
            groups[used].clear();
            group_rows[used].clear();
            for &k in members {
                let (o, law) = problem.laws[k];
                if !locals[k].open {
                    for a in 0..law.dim() {
                        groups[used].push(reduced[o + a]);
                        group_rows[used].push(o + a);
                    }
                }
            }
            if !groups[used].is_empty() {
                used += 1;
            }
        }
        problem.w_times(open_step, w_open);
        for (ri, &row) in rows.iter().enumerate() {
            let (k, a) = owner[row];
            let (o, law) = problem.laws[k];
            let l = &locals[k];
            rhs[ri] = -l.f[a] - (0..law.dim()).map(|lrow| l.b[(a, lrow)] * w_open[o + lrow]).sum::<f64>();
        }
        let problem_ref: &IslandProblem = problem;
        let (locals_ref, owner_ref, rows_ref): (&[Local], &[(usize, usize)], &[usize]) = (locals, owner, rows);
        let regularisation_ref: &[f64] = regularisation;
        let damping_now = damping;
        // E = A + B (C + η I), group by group.
        let group_rows_ref: &[Vec<usize>] = group_rows;
        let fill = |g: usize, _: &[usize], block: faer::MatMut<'_, f64>| {
            problem_ref.fill_group_block(
                &group_rows_ref[g],
                local,
                |k| regularisation_ref[k] + damping_now * problem_ref.mean_diagonal(k),
                owner_ref,
                |k| (locals_ref[k].a, locals_ref[k].b),
                block,
            );
        };
        // U = B Zᵀ (row i: Σ_l B[a][l] z_{o+l}), V = Z (column j: z_j).
        let u_row = |i: usize, out: &mut [f64]| {
            out.fill(0.0);
            let (k, a) = owner_ref[rows_ref[i]];
            let (o, law) = problem_ref.laws[k];
            for lrow in 0..law.dim() {
                let bl = locals_ref[k].b[(a, lrow)];
                if bl != 0.0 {
                    for (x, z) in out.iter_mut().zip(problem_ref.z_column(o + lrow)) {
                        *x += bl * z;
                    }
                }
            }
        };
        let v_column = |j: usize, out: &mut [f64]| out.copy_from_slice(problem_ref.z_column(rows_ref[j]));
        let factored = solver.factor(n_r, m, groups[..used].iter().map(|g| g.as_slice()), fill, u_row, v_column);
        if !factored {
            outcome.failure = Some(NewtonFailure::Singular);
            break;
        }
        solver.solve(rhs);
        for i in 0..n {
            dx[i] = if reduced[i] == usize::MAX { open_step[i] } else { rhs[reduced[i]] };
        }
        // Backtracking on ½‖F / r‖².
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..HALVINGS {
            for i in 0..n {
                trial[i] = x[i] + t * dx[i];
            }
            problem.velocity(trial, u_trial);
            let trial_merit = evaluate(problem, scales, trial, u_trial, trial_locals);
            let reference = recent.iter().copied().fold(merit, f64::max);
            if trial_merit <= reference - 2.0 * ARMIJO * t * merit || (full && trial_merit.is_finite()) {
                accepted = true;
                merit = trial_merit;
                recent.rotate_left(1);
                recent[NONMONOTONE_MEMORY - 1] = merit;
                break;
            }
            t *= 0.5;
        }
        if !accepted && damping < MOST_DAMPING {
            // No step along the direction lowered the merit: the Jacobian is near singular
            // where the island's constraints cannot all hold (a phalanx squeezed between the
            // punch and the die, whose contacts only their force limits reconcile), and its
            // direction runs off along W's null space. Damp it harder and try again: a strongly
            // damped direction tends to the scaled steepest descent, which the search accepts.
            damping = (damping * RETRY_DAMPING_GROWTH).max(FIRST_RETRY_DAMPING);
            continue;
        }
        if !accepted {
            outcome.failure = Some(NewtonFailure::LineSearch);
            break;
        }
        damping = if t >= 0.5 {
            if damping > 1e-9 {
                damping * 0.1
            } else {
                0.0
            }
        } else if t < SHORT_STEP {
            (damping * 10.0).max(FIRST_DAMPING)
        } else {
            damping
        };
        x[..n].copy_from_slice(&trial[..n]);
        std::mem::swap(u, u_trial);
        std::mem::swap(locals, trial_locals);
        outcome.residual = problem.residual(x, u);
        if full && outcome.residual < best_residual {
            best_residual = outcome.residual;
            best.copy_from_slice(&x[..n]);
        }
    }
    if full && best_residual < outcome.residual {
        // Full steps may leave the region of the best iterate and not come back.
        x[..n].copy_from_slice(best);
        problem.velocity(x, u);
        outcome.residual = best_residual;
    }
    // A converged iterate lies within the tolerance of its cones, not on them (a sliding
    // contact's friction can exceed μ P_n by a part in 1e9). It is projected onto them unless
    // that undoes the convergence — on a stiff constraint a shift of 1e-8 N s in P_n moves u by
    // more than the tolerance, which broke 576 converged solves of the careless single-bend
    // trial — and is otherwise kept as it is, its distance to the cones within the tolerance.
    trial[..n].copy_from_slice(&x[..n]);
    problem.project(trial);
    problem.velocity(trial, u_trial);
    let projected = problem.residual(trial, u_trial);
    if projected <= tolerance || projected <= outcome.residual {
        x[..n].copy_from_slice(&trial[..n]);
        outcome.residual = projected;
    }
    if outcome.residual <= tolerance {
        outcome.failure = None;
    } else if outcome.failure.is_none() {
        outcome.failure = Some(NewtonFailure::IterationCap);
    }
    outcome
}
