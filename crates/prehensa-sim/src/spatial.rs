//! Spatial (6D) algebra for the dynamics, in Featherstone's convention: motion vectors
//! `(ω; v)` and force vectors `(n; f)`, angular part first, in body coordinates.
//!
//! Kept separate from `se3` (whose twists are linear-first, as the thesis and Pinocchio write
//! them) because the recursive algorithms read most clearly in this form.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::multibody::Inertia;
use crate::se3::{skew, Pose};

/// Angular and linear halves of a spatial vector.
#[inline]
pub fn split(v: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]))
}

/// A spatial vector from its angular and linear halves.
#[inline]
pub fn join(a: Vector3<f64>, l: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a[0], a[1], a[2], l[0], l[1], l[2])
}

/// Motion cross product `v ×m u`.
#[inline]
pub fn cross_motion(v: &Vector6<f64>, u: &Vector6<f64>) -> Vector6<f64> {
    let (w, v0) = split(v);
    let (uw, uv) = split(u);
    join(w.cross(&uw), w.cross(&uv) + v0.cross(&uw))
}

/// Force cross product `v ×f f`.
#[inline]
pub fn cross_force(v: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (w, v0) = split(v);
    let (n, f0) = split(f);
    join(w.cross(&n) + v0.cross(&f0), w.cross(&f0))
}

/// Plücker transform from a parent frame A to a child frame B, given B's pose in A.
#[derive(Clone, Copy, Debug)]
pub struct Transform {
    /// Rotation taking A coordinates to B coordinates (`Rᵀ` of B's pose).
    pub e: Matrix3<f64>,
    /// Origin of B in A coordinates.
    pub r: Vector3<f64>,
}

impl Transform {
    /// The transform of child pose `pose` (B in A).
    pub fn from_pose(pose: &Pose) -> Self {
        Self { e: pose.rotation.transpose(), r: pose.translation }
    }

    /// `X m`: a motion vector of A expressed in B.
    #[inline]
    pub fn motion(&self, m: &Vector6<f64>) -> Vector6<f64> {
        let (w, v) = split(m);
        join(self.e * w, self.e * (v - self.r.cross(&w)))
    }

    /// `Xᵀ f`: a force of B expressed in A.
    #[inline]
    pub fn force_to_parent(&self, f: &Vector6<f64>) -> Vector6<f64> {
        let (n, f0) = split(f);
        let n_a = self.e.transpose() * n;
        let f_a = self.e.transpose() * f0;
        join(n_a + self.r.cross(&f_a), f_a)
    }

    /// The 6×6 motion transform matrix.
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-self.e * skew(&self.r)));
        x
    }
}

/// Spatial inertia about the body origin, `[[Ic − m c×c×, m c×], [−m c×, m 1]]`.
pub fn spatial_inertia(inertia: &Inertia) -> Matrix6<f64> {
    let c = skew(&inertia.com);
    let m = inertia.mass;
    let mut i = Matrix6::zeros();
    i.fixed_view_mut::<3, 3>(0, 0).copy_from(&(inertia.inertia - c * c * m));
    i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(c * m));
    i.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-c * m));
    i.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * m));
    i
}

/// A rigid body's spatial inertia by its parameters about a frame's origin: mass `m`, first
/// moment `h = m c` and rotational inertia `Ī` about the origin — the matrix
/// `[[Ī, h×], [−h×, m 1]]` of [`spatial_inertia`] in ten numbers. Moving it to a parent frame
/// and applying it cost a few 3 × 3 products, where the 6 × 6 form costs two 6 × 6 products
/// (the composite-inertia update of the mass matrix; MuJoCo's `mj_crb` keeps inertias this way).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment `m c`, kg·m.
    pub moment: Vector3<f64>,
    /// Rotational inertia about the origin, kg·m².
    pub rotational: Matrix3<f64>,
}

impl BodyInertia {
    /// The inertia of `inertia` about its body's origin.
    pub fn of(inertia: &Inertia) -> BodyInertia {
        let c = skew(&inertia.com);
        BodyInertia { mass: inertia.mass, moment: inertia.com * inertia.mass, rotational: inertia.inertia - c * c * inertia.mass }
    }

    /// The same inertia about the parent frame of `x` (the child's transform), parent axes:
    /// `Xᵀ I X`.
    pub fn to_parent(&self, x: &Transform) -> BodyInertia {
        let rot = x.e.transpose();
        let h = rot * self.moment;
        let i = rot * self.rotational * x.e;
        let (r, hr) = (skew(&x.r), skew(&h));
        let moment = h + x.r * self.mass;
        // Moving the origin by r: Ī_O = Ī_P − r× h× − h× r× − m r× r×.
        let rotational = i - r * hr - hr * r - r * r * self.mass;
        BodyInertia { mass: self.mass, moment, rotational }
    }

    /// `I s` for a motion `s = (ω; v)`: the momentum `(Ī ω + h × v; m v − h × ω)`.
    pub fn apply(&self, s: &Vector6<f64>) -> Vector6<f64> {
        let (w, v) = split(s);
        join(self.rotational * w + self.moment.cross(&v), v * self.mass - self.moment.cross(&w))
    }

    /// The 6 × 6 matrix.
    pub fn matrix(&self) -> Matrix6<f64> {
        let h = skew(&self.moment);
        let mut i = Matrix6::zeros();
        i.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotational);
        i.fixed_view_mut::<3, 3>(0, 3).copy_from(&h);
        i.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-h));
        i.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * self.mass));
        i
    }
}

impl std::ops::AddAssign for BodyInertia {
    fn add_assign(&mut self, other: BodyInertia) {
        self.mass += other.mass;
        self.moment += other.moment;
        self.rotational += other.rotational;
    }
}

#[cfg(test)]
mod body_inertia_tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn parameters_transform_as_the_six_by_six_matrix() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for _ in 0..100 {
            let a = Matrix3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let inertia =
                Inertia { mass: rng.random_range(0.1..2.0), com: Vector3::from_fn(|_, _| rng.random_range(-0.1..0.1)), inertia: a * a.transpose() * 1e-3 };
            let pose = Pose::from_xyz_rpy(Vector3::from_fn(|_, _| rng.random_range(-0.2..0.2)), Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0)));
            let x = Transform::from_pose(&pose);
            let b = BodyInertia::of(&inertia);
            assert!((b.matrix() - spatial_inertia(&inertia)).norm() < 1e-15);
            let expected = x.matrix().transpose() * spatial_inertia(&inertia) * x.matrix();
            assert!((b.to_parent(&x).matrix() - expected).norm() < 1e-13 * expected.norm());
            let s = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            assert!((b.apply(&s) - spatial_inertia(&inertia) * s).norm() < 1e-14);
        }
    }
}
