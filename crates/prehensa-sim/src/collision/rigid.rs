//! Contacts between two rigid primitives, through parry3d's contact manifolds (several points
//! per pair: a box flat on a plane gets its four corners, not one deepest point).

use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Mat3 as PMat3, Pose3 as PPose, Rot3 as PRot, Vector as PVec};
use parry3d_f64::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, HalfSpace, SharedShape};

use crate::multibody::Shape;
use crate::se3::Pose;

/// One contact point between two rigid shapes `a` and `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidContact {
    /// Witness point on `a`'s surface, world frame, m.
    pub point_a: Vector3<f64>,
    /// Witness point on `b`'s surface, world frame, m.
    pub point_b: Vector3<f64>,
    /// Unit normal from `b` towards `a`, world frame.
    pub normal: Vector3<f64>,
    /// Signed distance (negative: penetration), m.
    pub gap: f64,
    /// Feature ids on `a` and `b` (stable while the same features touch): parry's feature id in
    /// the low 32 bits, the triangle of a mesh in the high 32.
    pub features: (u64, u64),
}

fn to_parry_pose(pose: &Pose) -> PPose {
    let r = &pose.rotation;
    let m = PMat3::from_cols_array(&[r[(0, 0)], r[(1, 0)], r[(2, 0)], r[(0, 1)], r[(1, 1)], r[(2, 1)], r[(0, 2)], r[(1, 2)], r[(2, 2)]]);
    let t = pose.translation;
    PPose::from_parts(PVec::new(t[0], t[1], t[2]), PRot::from_mat3(&m).normalize())
}

fn from_parry(v: PVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// parry's cylinder runs along its y axis, ours along x: this turns y into x.
fn cylinder_frame() -> Pose {
    Pose::new(Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0), Vector3::zeros())
}

fn to_parry_shape(shape: &Shape) -> SharedShape {
    match *shape {
        Shape::Sphere { radius } => SharedShape::new(Ball::new(radius)),
        Shape::Box { half_extents } => SharedShape::new(Cuboid::new(PVec::new(half_extents[0], half_extents[1], half_extents[2]))),
        Shape::Capsule { radius, half_length } => SharedShape::new(Capsule::new_x(half_length, radius)),
        Shape::Cylinder { radius, half_length } => SharedShape::new(Cylinder::new(half_length, radius)),
        Shape::HalfSpace => SharedShape::new(HalfSpace::new(PVec::Z)),
        // Built once with the mesh; shared, not copied.
        Shape::Mesh(ref m) => m.parry().clone(),
    }
}

fn parry_pose(shape: &Shape, pose: &Pose) -> PPose {
    match shape {
        Shape::Cylinder { .. } => to_parry_pose(&pose.compose(&cylinder_frame())),
        _ => to_parry_pose(pose),
    }
}

/// A shape placed in the world, converted once for parry (a shape in several pairs of a step is
/// converted once, not per pair).
pub struct PlacedParry {
    shape: SharedShape,
    pose: PPose,
}

impl PlacedParry {
    /// Converts a placed shape.
    pub fn new(shape: &Shape, pose: &Pose) -> PlacedParry {
        PlacedParry { shape: to_parry_shape(shape), pose: parry_pose(shape, pose) }
    }
}

/// Appends the contacts of two placed shapes closer than `margin` to `out`; returns whether
/// parry supports the pair (two half-spaces, for one, it does not).
pub fn rigid_contacts(a: (&Shape, &Pose), b: (&Shape, &Pose), margin: f64, out: &mut Vec<RigidContact>) -> bool {
    rigid_contacts_placed(&PlacedParry::new(a.0, a.1), &PlacedParry::new(b.0, b.1), margin, out)
}

/// [`rigid_contacts`] on shapes already converted.
pub fn rigid_contacts_placed(a: &PlacedParry, b: &PlacedParry, margin: f64, out: &mut Vec<RigidContact>) -> bool {
    let (pa, pb) = (a.pose, b.pose);
    let (ga, gb) = (&*a.shape, &*b.shape);
    let pos12 = pa.inv_mul(&pb);
    let mut manifolds: Vec<ContactManifold<(), ()>> = Vec::new();
    let mut workspace = None;
    if DefaultQueryDispatcher.contact_manifolds(&pos12, ga, gb, margin, &mut manifolds, &mut workspace).is_err() {
        return false;
    }
    for m in &manifolds {
        // local_n1 points out of `a`, towards `b`.
        let normal = -from_parry(pa.transform_vector(m.local_n1));
        for c in &m.points {
            if c.dist > margin {
                continue;
            }
            out.push(RigidContact {
                point_a: from_parry(pa.transform_point(c.local_p1)),
                point_b: from_parry(pb.transform_point(c.local_p2)),
                normal,
                gap: c.dist,
                features: ((m.subshape1 as u64) << 32 | c.fid1.0 as u64, (m.subshape2 as u64) << 32 | c.fid2.0 as u64),
            });
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_resting_on_a_plane_has_its_four_corners() {
        let plane = Pose::identity();
        let lift = 0.0005;
        let cube = Pose::from_translation(Vector3::new(0.3, -0.2, 0.05 + lift));
        let mut out = Vec::new();
        assert!(rigid_contacts((&Shape::Box { half_extents: Vector3::repeat(0.05) }, &cube), (&Shape::HalfSpace, &plane), 1e-3, &mut out));
        assert_eq!(out.len(), 4);
        for c in &out {
            assert!((c.gap - lift).abs() < 1e-12, "{c:?}");
            assert!((c.normal - Vector3::z()).norm() < 1e-12);
            assert!((c.point_a[2] - lift).abs() < 1e-12 && c.point_b[2].abs() < 1e-12);
        }
        let mut far = Vec::new();
        rigid_contacts((&Shape::Box { half_extents: Vector3::repeat(0.05) }, &Pose::from_translation(Vector3::new(0.0, 0.0, 0.06))), (&Shape::HalfSpace, &plane), 1e-3, &mut far);
        assert!(far.is_empty());
    }

    #[test]
    fn spheres_and_cylinders_in_closed_form() {
        let mut out = Vec::new();
        let s = Shape::Sphere { radius: 0.02 };
        rigid_contacts((&s, &Pose::from_translation(Vector3::new(0.0, 0.0, 0.039))), (&s, &Pose::identity()), 1e-3, &mut out);
        assert_eq!(out.len(), 1);
        assert!((out[0].gap + 0.001).abs() < 1e-12 && (out[0].normal - Vector3::z()).norm() < 1e-12);
        // A cylinder along x lying on a plane touches along a line: parry keeps its two ends.
        out.clear();
        let cyl = Shape::Cylinder { radius: 0.03, half_length: 0.1 };
        rigid_contacts((&cyl, &Pose::from_translation(Vector3::new(0.0, 0.0, 0.0302))), (&Shape::HalfSpace, &Pose::identity()), 1e-3, &mut out);
        assert!(!out.is_empty());
        for c in &out {
            assert!((c.gap - 0.0002).abs() < 1e-9 && c.point_a[0].abs() <= 0.1 + 1e-12, "{c:?}");
        }
        assert!(out.iter().any(|c| c.point_a[0] > 0.09) && out.iter().any(|c| c.point_a[0] < -0.09), "{out:?}");
    }
}
