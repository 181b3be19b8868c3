//! Rigid multibody dynamics of a tree: inverse dynamics (RNEA), the joint-space mass matrix
//! (CRBA) and forward dynamics, for a fixed or a free-floating root (Featherstone, *Rigid Body
//! Dynamics Algorithms*, 2008, ch. 5–6).
//!
//! Generalised velocities: for a free root, first its twist in its own frame as
//! `(linear; angular)` (Pinocchio's free-flyer convention), then the joint rates in dof order.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Vector3, Vector6};

use crate::multibody::{JointKind, MultiBody};
use crate::se3::{rotation_about_axis, Pose};
use crate::spatial::{cross_force, cross_motion, join, spatial_inertia, split, BodyInertia, Transform};

/// How the root body is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Base {
    /// Welded at the world origin (the root frame is the world frame).
    Fixed,
    /// Free-floating, 6 degrees of freedom.
    Free,
}

impl Base {
    /// Degrees of freedom the base adds in front of the joints.
    pub fn dof(self) -> usize {
        match self {
            Base::Fixed => 0,
            Base::Free => 6,
        }
    }
}

/// Motion subspace of a body's joint in its own frame (angular first), if it moves.
fn motion_subspace(model: &MultiBody, body: usize) -> Option<(usize, Vector6<f64>)> {
    let d = model.dof_of_body(body)?;
    match model.bodies()[body].joint.kind {
        JointKind::Revolute { axis, .. } => Some((d, join(axis, Vector3::zeros()))),
        JointKind::Fixed => None,
    }
}

/// Pose of each body relative to its parent at joint angles `q`, into `out`.
fn local_transforms_into(model: &MultiBody, q: &[f64], out: &mut Vec<Transform>) {
    out.clear();
    out.extend(model.bodies().iter().enumerate().map(|(i, body)| {
        let pose = match (&body.joint.kind, model.dof_of_body(i)) {
            (JointKind::Revolute { axis, .. }, Some(d)) => body.joint.placement.compose(&Pose::new(rotation_about_axis(axis, q[d]), Vector3::zeros())),
            _ => body.joint.placement,
        };
        Transform::from_pose(&pose)
    }));
}

/// Buffers of the recursive algorithms (per-body transforms, velocities, accelerations,
/// forces, composite inertias), reused across calls so that a step allocates nothing. One
/// scratch serves one model: it keeps the transforms of the last configuration it saw.
#[derive(Clone, Debug, Default)]
pub struct DynamicsScratch {
    transforms: Vec<Transform>,
    /// The joint angles `transforms` were computed at: the mass matrix and the bias forces of one
    /// configuration share them (each costs a sine and a cosine per joint).
    transforms_q: Vec<f64>,
    velocity: Vec<Vector6<f64>>,
    acceleration: Vec<Vector6<f64>>,
    force: Vec<Vector6<f64>>,
    composite: Vec<BodyInertia>,
}

impl DynamicsScratch {
    /// The local transforms at `q`, recomputed only when `q` (or the model's size) changed.
    fn update_transforms(&mut self, model: &MultiBody, q: &[f64]) {
        if self.transforms.len() != model.bodies().len() || self.transforms_q != q {
            local_transforms_into(model, q, &mut self.transforms);
            self.transforms_q.clear();
            self.transforms_q.extend_from_slice(q);
        }
    }
}

/// Root twist `(ω; v)` from generalised velocities (zero for a fixed base).
fn root_motion(base: Base, v: &[f64]) -> Vector6<f64> {
    match base {
        Base::Fixed => Vector6::zeros(),
        Base::Free => Vector6::new(v[3], v[4], v[5], v[0], v[1], v[2]),
    }
}

/// A body-frame force `(n; f)` as the base's generalised force `(f; n)`.
fn base_force(f: &Vector6<f64>) -> [f64; 6] {
    [f[3], f[4], f[5], f[0], f[1], f[2]]
}

/// Inverse dynamics: generalised forces that produce accelerations `a` at `(q, v)` under
/// `gravity` (world frame, m/s²). `base_pose` is the root's pose in the world (free base only).
pub fn inverse_dynamics(model: &MultiBody, base: Base, base_pose: &Pose, q: &[f64], v: &[f64], a: &[f64], gravity: &Vector3<f64>) -> DVector<f64> {
    let mut tau = DVector::zeros(base.dof() + model.dof());
    inverse_dynamics_into(model, base, base_pose, q, v, Some(a), gravity, &mut DynamicsScratch::default(), &mut tau);
    tau
}

/// [`inverse_dynamics`] into `tau` (length `nv`) with reused buffers; `a = None` is zero
/// acceleration (the bias forces).
#[allow(clippy::too_many_arguments)]
pub fn inverse_dynamics_into(
    model: &MultiBody,
    base: Base,
    base_pose: &Pose,
    q: &[f64],
    v: &[f64],
    a: Option<&[f64]>,
    gravity: &Vector3<f64>,
    scratch: &mut DynamicsScratch,
    tau: &mut DVector<f64>,
) {
    let nb = base.dof();
    let n = model.bodies().len();
    let accel = |k: usize| a.map_or(0.0, |a| a[k]);
    scratch.update_transforms(model, q);
    let DynamicsScratch { transforms: x, velocity: vel, acceleration: acc, force, .. } = scratch;
    for buffer in [&mut *vel, &mut *acc, &mut *force] {
        buffer.clear();
        buffer.resize(n, Vector6::zeros());
    }
    // Gravity enters as an upward acceleration of the root (Featherstone's trick).
    let g_root = match base {
        Base::Fixed => *gravity,
        Base::Free => base_pose.rotation.transpose() * gravity,
    };
    vel[0] = root_motion(base, v);
    let root_accel: [f64; 6] = if base == Base::Free { std::array::from_fn(accel) } else { [0.0; 6] };
    acc[0] = root_motion(base, &root_accel) - join(Vector3::zeros(), g_root);
    for i in 0..n {
        if let Some(p) = model.bodies()[i].parent {
            let mut vi = x[i].motion(&vel[p]);
            let mut ai = x[i].motion(&acc[p]);
            if let Some((d, s)) = motion_subspace(model, i) {
                let vj = s * v[nb + d];
                vi += vj;
                ai += s * accel(nb + d) + cross_motion(&vi, &vj);
            }
            vel[i] = vi;
            acc[i] = ai;
        }
        let inertia = spatial_inertia(&model.bodies()[i].inertia);
        force[i] = inertia * acc[i] + cross_force(&vel[i], &(inertia * vel[i]));
    }
    tau.fill(0.0);
    for i in (1..n).rev() {
        if let Some((d, s)) = motion_subspace(model, i) {
            tau[nb + d] = s.dot(&force[i]);
        }
        let p = model.bodies()[i].parent.expect("non-root bodies have parents");
        let fp = x[i].force_to_parent(&force[i]);
        force[p] += fp;
    }
    if base == Base::Free {
        for (k, f) in base_force(&force[0]).into_iter().enumerate() {
            tau[k] = f;
        }
    }
}

/// Joint-space mass matrix by the composite-rigid-body algorithm.
pub fn mass_matrix(model: &MultiBody, base: Base, q: &[f64]) -> DMatrix<f64> {
    let nv = base.dof() + model.dof();
    let mut h = DMatrix::zeros(nv, nv);
    mass_matrix_into(model, base, q, &mut DynamicsScratch::default(), &mut h);
    h
}

/// [`mass_matrix`] into `h` (`nv × nv`) with reused buffers.
pub fn mass_matrix_into(model: &MultiBody, base: Base, q: &[f64], scratch: &mut DynamicsScratch, h: &mut DMatrix<f64>) {
    let nb = base.dof();
    let n = model.bodies().len();
    scratch.update_transforms(model, q);
    let DynamicsScratch { transforms: x, composite, .. } = scratch;
    composite.clear();
    composite.extend(model.bodies().iter().map(|b| BodyInertia::of(&b.inertia)));
    for i in (1..n).rev() {
        let p = model.bodies()[i].parent.expect("non-root bodies have parents");
        let add = composite[i].to_parent(&x[i]);
        composite[p] += add;
    }
    h.fill(0.0);
    for (i, body_composite) in composite.iter().enumerate().skip(1) {
        let Some((di, si)) = motion_subspace(model, i) else { continue };
        let row = nb + di;
        let mut f = body_composite.apply(&si);
        h[(row, row)] = si.dot(&f);
        let mut j = i;
        while let Some(p) = model.bodies()[j].parent {
            f = x[j].force_to_parent(&f);
            j = p;
            if let Some((dj, sj)) = motion_subspace(model, j) {
                let col = nb + dj;
                h[(row, col)] = sj.dot(&f);
                h[(col, row)] = h[(row, col)];
            }
        }
        if base == Base::Free {
            for (k, fk) in base_force(&f).into_iter().enumerate() {
                h[(row, k)] = fk;
                h[(k, row)] = fk;
            }
        }
    }
    if base == Base::Free {
        // Reorder the root's composite inertia to the (linear; angular) velocity layout.
        let c = composite[0].matrix();
        let perm = [3, 4, 5, 0, 1, 2];
        for r in 0..6 {
            for k in 0..6 {
                h[(r, k)] = c[(perm[r], perm[k])];
            }
        }
    }
}

/// Generalised bias forces `C(q, v) v + g(q)` (inverse dynamics at zero acceleration).
pub fn bias_forces(model: &MultiBody, base: Base, base_pose: &Pose, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> DVector<f64> {
    let mut tau = DVector::zeros(v.len());
    inverse_dynamics_into(model, base, base_pose, q, v, None, gravity, &mut DynamicsScratch::default(), &mut tau);
    tau
}

/// A mass matrix that could not be factorised (a massless subtree that moves).
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("the mass matrix is not positive definite: some moving body chain has no mass or inertia")]
pub struct SingularMassMatrix;

/// Forward dynamics: accelerations `M⁻¹ (τ − C(q, v) v − g(q))`.
pub fn forward_dynamics(
    model: &MultiBody,
    base: Base,
    base_pose: &Pose,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
) -> Result<DVector<f64>, SingularMassMatrix> {
    let m = mass_matrix(model, base, q);
    let rhs = DVector::from_column_slice(tau) - bias_forces(model, base, base_pose, q, v, gravity);
    let chol: Cholesky<f64, Dyn> = m.cholesky().ok_or(SingularMassMatrix)?;
    Ok(chol.solve(&rhs))
}

/// Kinetic energy `½ vᵀ M v`, joules (used to check the algorithms against each other).
pub fn kinetic_energy(model: &MultiBody, base: Base, q: &[f64], v: &[f64]) -> f64 {
    let vv = DVector::from_column_slice(v);
    0.5 * (vv.transpose() * mass_matrix(model, base, q) * &vv)[(0, 0)]
}

/// Angular and linear parts of a spatial motion, exposed for tests of the conventions.
pub fn split_motion(m: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    split(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tests::test_tree;
    use rand::{Rng, SeedableRng};

    #[test]
    fn mass_matrix_equals_inverse_dynamics_columns() {
        // M e_k = ID(q, 0, e_k) without gravity: two algorithms, one answer.
        let model = test_tree();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let pose = Pose::from_xyz_rpy(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.3, -0.2, 1.0));
        for base in [Base::Fixed, Base::Free] {
            let q: Vec<f64> = (0..model.dof()).map(|_| rng.random_range(-2.0..2.0)).collect();
            let nv = base.dof() + model.dof();
            let m = mass_matrix(&model, base, &q);
            for k in 0..nv {
                let mut a = vec![0.0; nv];
                a[k] = 1.0;
                let col = inverse_dynamics(&model, base, &pose, &q, &vec![0.0; nv], &a, &Vector3::zeros());
                assert!((col - m.column(k)).norm() < 1e-12, "{base:?} column {k}");
            }
        }
    }
}
