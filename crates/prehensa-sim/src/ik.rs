//! Damped least-squares (Levenberg–Marquardt) inverse kinematics for point targets.
//!
//! Joint limits are respected by projection: each trial step is clamped to the box of limits, and a
//! variable resting on a limit whose descent direction points outside is frozen for that step
//! (a projected LM, as in bounded least-squares solvers). Optional affine couplings
//! `q_dep = gain · q_src + offset` reduce the free variables (the thesis's Eq. III-55 posture).

use nalgebra::{DMatrix, DVector, Vector3};

use crate::kinematics::{forward_kinematics_into, point_jacobian, KinematicsState};
use crate::multibody::MultiBody;

/// A point fixed on a body that should reach a position in the root frame.
#[derive(Clone, Copy, Debug)]
pub struct PointTarget {
    /// Body carrying the point.
    pub body: usize,
    /// The point in the body frame, metres.
    pub point: Vector3<f64>,
    /// Where it should be, root frame, metres.
    pub target: Vector3<f64>,
}

/// `q[dof] = gain · q[source] + offset`; the source must itself be free (not coupled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearCoupling {
    /// Dependent degree of freedom.
    pub dof: usize,
    /// Independent degree of freedom it follows.
    pub source: usize,
    /// Ratio, dimensionless.
    pub gain: f64,
    /// Offset, radians.
    pub offset: f64,
}

/// Solver settings.
#[derive(Clone, Debug)]
pub struct IkOptions {
    /// Stop when every target is within this distance, metres.
    pub tolerance: f64,
    /// Iteration cap per start.
    pub max_iterations: usize,
    /// Initial Levenberg–Marquardt damping (on `JᵀJ`), m².
    pub initial_damping: f64,
    /// Further starting configurations tried, in order, if the first start does not converge.
    pub restarts: Vec<Vec<f64>>,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self { tolerance: 1e-9, max_iterations: 200, initial_damping: 1e-4, restarts: Vec::new() }
    }
}

/// What the solver reached.
#[derive(Clone, Debug)]
pub struct IkResult {
    /// The joint vector (within limits; couplings applied).
    pub q: Vec<f64>,
    /// Largest remaining target distance, metres.
    pub max_error: f64,
    /// Iterations used over all starts.
    pub iterations: usize,
    /// Whether `max_error ≤ tolerance`.
    pub converged: bool,
}

/// Free-variable bounds: each source's own limits intersected with what its dependents allow.
fn variable_bounds(limits: &[(f64, f64)], couplings: &[LinearCoupling]) -> Vec<(f64, f64)> {
    let mut bounds = limits.to_vec();
    for c in couplings {
        let (lo, hi) = limits[c.dof];
        if c.gain == 0.0 {
            continue;
        }
        let (a, b) = ((lo - c.offset) / c.gain, (hi - c.offset) / c.gain);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        let s = &mut bounds[c.source];
        *s = (s.0.max(a), s.1.min(b));
        if s.0 > s.1 {
            // Incompatible coupling and limits: keep the source's own range, dependents get clamped.
            *s = limits[c.source];
        }
    }
    bounds
}

fn apply(q: &mut [f64], couplings: &[LinearCoupling], limits: &[(f64, f64)]) {
    for c in couplings {
        q[c.dof] = (c.gain * q[c.source] + c.offset).clamp(limits[c.dof].0, limits[c.dof].1);
    }
}

fn residual(model: &MultiBody, targets: &[PointTarget], q: &[f64], st: &mut KinematicsState) -> (DVector<f64>, f64) {
    forward_kinematics_into(model, q, st);
    let mut e = DVector::zeros(3 * targets.len());
    let mut worst: f64 = 0.0;
    for (k, t) in targets.iter().enumerate() {
        let d = t.target - st.poses[t.body].transform_point(&t.point);
        e.fixed_rows_mut::<3>(3 * k).copy_from(&d);
        worst = worst.max(d.norm());
    }
    (e, worst)
}

/// Solves for joint angles that bring every target point to its position, within joint limits.
pub fn solve_ik(model: &MultiBody, targets: &[PointTarget], q0: &[f64], couplings: &[LinearCoupling], options: &IkOptions) -> IkResult {
    let limits = model.joint_limits();
    let bounds = variable_bounds(&limits, couplings);
    let dependent: Vec<bool> = (0..model.dof()).map(|d| couplings.iter().any(|c| c.dof == d)).collect();
    // Only joints that move some target are variables.
    let mut moves_target = vec![false; model.dof()];
    for t in targets {
        for d in model.chain_dofs(t.body) {
            moves_target[d] = true;
        }
    }
    for c in couplings {
        if moves_target[c.dof] {
            moves_target[c.source] = true;
        }
    }
    let vars: Vec<usize> = (0..model.dof()).filter(|&d| moves_target[d] && !dependent[d]).collect();
    let mut st = KinematicsState::new(model);
    let mut best: Option<IkResult> = None;
    let mut total_iterations = 0;
    let starts = std::iter::once(q0.to_vec()).chain(options.restarts.iter().cloned());
    for start in starts {
        let mut q: Vec<f64> = start.iter().zip(&bounds).map(|(v, (lo, hi))| v.clamp(*lo, *hi)).collect();
        apply(&mut q, couplings, &limits);
        let (mut e, mut err) = residual(model, targets, &q, &mut st);
        let mut lambda = options.initial_damping;
        for _ in 0..options.max_iterations {
            if err <= options.tolerance {
                break;
            }
            total_iterations += 1;
            // Reduced Jacobian: a source column carries its dependents' columns times their gains.
            let mut jac = DMatrix::zeros(3 * targets.len(), vars.len());
            for (k, t) in targets.iter().enumerate() {
                let pj = point_jacobian(model, &st, t.body, &t.point);
                for (j, &v) in vars.iter().enumerate() {
                    let mut col = pj.fixed_view::<3, 1>(0, v).into_owned();
                    for c in couplings.iter().filter(|c| c.source == v) {
                        col += pj.fixed_view::<3, 1>(0, c.dof) * c.gain;
                    }
                    jac.fixed_view_mut::<3, 1>(3 * k, j).copy_from(&col);
                }
            }
            let grad = jac.transpose() * &e;
            let free: Vec<usize> = (0..vars.len())
                .filter(|&j| {
                    let (lo, hi) = bounds[vars[j]];
                    let x = q[vars[j]];
                    !((x <= lo && grad[j] < 0.0) || (x >= hi && grad[j] > 0.0))
                })
                .collect();
            if free.is_empty() {
                break;
            }
            let jf = DMatrix::from_fn(jac.nrows(), free.len(), |r, c| jac[(r, free[c])]);
            let gf = DVector::from_fn(free.len(), |r, _| grad[free[r]]);
            let jtj = jf.transpose() * &jf;
            let mut improved = false;
            while lambda < 1e6 {
                let mut a = jtj.clone();
                for i in 0..free.len() {
                    a[(i, i)] += lambda;
                }
                let Some(chol) = a.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let step = chol.solve(&gf);
                let mut trial = q.clone();
                for (i, &j) in free.iter().enumerate() {
                    let v = vars[j];
                    trial[v] = (q[v] + step[i]).clamp(bounds[v].0, bounds[v].1);
                }
                apply(&mut trial, couplings, &limits);
                let (e_trial, err_trial) = residual(model, targets, &trial, &mut st);
                if e_trial.norm_squared() < e.norm_squared() {
                    q = trial;
                    e = e_trial;
                    err = err_trial;
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = true;
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        let result = IkResult { q, max_error: err, iterations: total_iterations, converged: err <= options.tolerance };
        let done = result.converged;
        if best.as_ref().is_none_or(|b| result.max_error < b.max_error) {
            best = Some(result);
        }
        if done {
            break;
        }
    }
    let mut best = best.expect("at least one start is always tried");
    best.iterations = total_iterations;
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward_kinematics;
    use rand::{Rng, SeedableRng};

    #[test]
    fn reaches_reachable_targets_within_limits() {
        let model = crate::kinematics::tests::test_tree();
        let tip = model.body_index("b2_tip").unwrap();
        let a3 = model.body_index("a3").unwrap();
        let limits = model.joint_limits();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut worst: f64 = 0.0;
        for _ in 0..100 {
            let q_true: Vec<f64> = limits.iter().map(|(lo, hi)| rng.random_range(*lo..*hi)).collect();
            let poses = forward_kinematics(&model, &q_true);
            let targets = [
                PointTarget { body: tip, point: Vector3::zeros(), target: poses[tip].translation },
                PointTarget { body: a3, point: Vector3::x() * 0.03, target: poses[a3].transform_point(&(Vector3::x() * 0.03)) },
            ];
            let q0 = vec![0.0; model.dof()];
            // Square, exactly determined chains have several solutions; a few spread starts find one.
            let restarts: Vec<Vec<f64>> = (1..16).map(|k| (0..model.dof()).map(|d| -1.9 + 3.8 * (((k * (d + 2) * 7) % 17) as f64 / 16.0)).collect()).collect();
            let r = solve_ik(&model, &targets, &q0, &[], &IkOptions { restarts, ..Default::default() });
            for (v, (lo, hi)) in r.q.iter().zip(&limits) {
                assert!(v >= lo && v <= hi);
            }
            worst = worst.max(r.max_error);
        }
        assert!(worst < 1e-6, "worst residual {worst}");
    }

    #[test]
    fn couplings_hold_in_the_solution() {
        let model = crate::kinematics::tests::test_tree();
        let a3 = model.body_index("a3").unwrap();
        let coupling = [LinearCoupling { dof: 2, source: 1, gain: 0.5, offset: 0.1 }];
        let mut q_true = vec![0.3, 0.8, 0.0, 0.0, 0.0];
        q_true[2] = 0.5 * q_true[1] + 0.1;
        let target = forward_kinematics(&model, &q_true)[a3].translation;
        let r = solve_ik(&model, &[PointTarget { body: a3, point: Vector3::zeros(), target }], &[0.0; 5], &coupling, &IkOptions::default());
        assert!((r.q[2] - (0.5 * r.q[1] + 0.1)).abs() < 1e-15);
        assert!(r.max_error < 1e-6, "{}", r.max_error);
    }
}
