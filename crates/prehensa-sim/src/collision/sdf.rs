//! Signed distances from points to shapes in closed form (meshes through their tree) — what a pad's surface nodes are tested
//! against — with the outward normal (the gradient of the distance) at the closest feature.

use nalgebra::Vector3;

use crate::multibody::Shape;
use crate::se3::Pose;

/// Signed distance (negative inside) from a point to a shape in the shape's own frame, and the
/// outward unit normal there.
pub fn signed_distance(shape: &Shape, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
    match *shape {
        Shape::Mesh(ref m) => {
            let (d, _, n, _) = m.mesh().signed_distance(p, f64::INFINITY).expect("a valid mesh has triangles");
            (d, n)
        }
        Shape::HalfSpace => (p[2], Vector3::z()),
        Shape::Sphere { radius } => {
            let len = p.norm();
            (len - radius, if len > 0.0 { p / len } else { Vector3::z() })
        }
        Shape::Capsule { radius, half_length } => {
            let c = Vector3::new(p[0].clamp(-half_length, half_length), 0.0, 0.0);
            let d = p - c;
            let len = d.norm();
            (len - radius, if len > 0.0 { d / len } else { Vector3::z() })
        }
        Shape::Box { half_extents } => {
            let q = p.abs() - half_extents;
            let outside = q.map(|x| x.max(0.0));
            let len = outside.norm();
            if len > 0.0 {
                (len, outside.zip_map(p, |o, x| o * x.signum()) / len)
            } else {
                // Inside: leave through the nearest face.
                let i = q.imax();
                let mut n = Vector3::zeros();
                n[i] = if p[i] >= 0.0 { 1.0 } else { -1.0 };
                (q[i], n)
            }
        }
        Shape::Cylinder { radius, half_length } => {
            let rho = (p[1] * p[1] + p[2] * p[2]).sqrt();
            let radial = if rho > 0.0 { Vector3::new(0.0, p[1] / rho, p[2] / rho) } else { Vector3::z() };
            let axial = Vector3::new(p[0].signum(), 0.0, 0.0);
            let (dx, dr) = (p[0].abs() - half_length, rho - radius);
            if dx > 0.0 && dr > 0.0 {
                // Beyond the rim: distance to the circular edge.
                let len = (dx * dx + dr * dr).sqrt();
                (len, (axial * dx + radial * dr) / len)
            } else if dx > dr {
                (dx, axial)
            } else {
                (dr, radial)
            }
        }
    }
}

/// [`signed_distance`] of a world point to a shape placed at `pose`; the normal in world axes.
pub fn signed_distance_placed(shape: &Shape, pose: &Pose, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let (d, n) = signed_distance(shape, &pose.inverse().transform_point(p));
    (d, pose.rotation * n)
}

/// Signed distance to the half-space below the plane through `point` with unit `normal`.
pub fn half_space(point: &Vector3<f64>, normal: &Vector3<f64>, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
    ((p - point).dot(normal), *normal)
}

/// Two unit tangents completing a unit normal into a right-handed frame `(n, t1, t2)`, chosen
/// continuously from the normal (Frisvad's construction, with the branch made robust).
pub fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let sign = if n[2] >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n[2]);
    let b = n[0] * n[1] * a;
    let t1 = Vector3::new(1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]);
    let t2 = Vector3::new(b, sign + n[1] * n[1] * a, -n[1]);
    (t1, t2)
}
