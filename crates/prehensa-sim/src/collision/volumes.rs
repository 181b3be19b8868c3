//! Bounding volumes: axis-aligned boxes and balls (the smallest enclosing ball by Welzl's
//! move-to-front algorithm, as in Gärtner's *Fast and robust smallest enclosing balls*, 1999).

use nalgebra::{Matrix3, Vector3};

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner, m.
    pub min: Vector3<f64>,
    /// Upper corner, m.
    pub max: Vector3<f64>,
}

impl Aabb {
    /// The box around points (an empty, inverted box for none).
    pub fn around(points: &[Vector3<f64>]) -> Aabb {
        let mut b = Aabb { min: Vector3::repeat(f64::INFINITY), max: Vector3::repeat(f64::NEG_INFINITY) };
        for p in points {
            b.min = b.min.inf(p);
            b.max = b.max.sup(p);
        }
        b
    }

    /// Whether the boxes overlap (touching counts).
    pub fn overlaps(&self, other: &Aabb) -> bool {
        (0..3).all(|i| self.min[i] <= other.max[i] && other.min[i] <= self.max[i])
    }

    /// Grown by `margin` on every side.
    pub fn inflated(&self, margin: f64) -> Aabb {
        Aabb { min: self.min - Vector3::repeat(margin), max: self.max + Vector3::repeat(margin) }
    }

    /// Distance from a point to the box (0 inside).
    pub fn distance_to(&self, p: &Vector3<f64>) -> f64 {
        let d = (self.min - p).sup(&(p - self.max)).sup(&Vector3::zeros());
        d.norm()
    }

    /// The world box around this box moved by `pose` (its eight corners transformed).
    pub fn transformed(&self, pose: &crate::se3::Pose) -> Aabb {
        let corner = |c: usize| {
            Vector3::new(
                if c & 1 == 0 { self.min[0] } else { self.max[0] },
                if c & 2 == 0 { self.min[1] } else { self.max[1] },
                if c & 4 == 0 { self.min[2] } else { self.max[2] },
            )
        };
        let corners: [Vector3<f64>; 8] = std::array::from_fn(|c| pose.transform_point(&corner(c)));
        Aabb::around(&corners)
    }

    /// The box around both.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb { min: self.min.inf(&other.min), max: self.max.sup(&other.max) }
    }
}

/// A ball.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ball {
    /// Centre, m.
    pub centre: Vector3<f64>,
    /// Radius, m (negative: empty).
    pub radius: f64,
}

impl Ball {
    fn contains(&self, p: &Vector3<f64>, tol: f64) -> bool {
        (p - self.centre).norm() <= self.radius + tol
    }

    /// The smallest ball containing both balls.
    pub fn union(&self, other: &Ball) -> Ball {
        if self.radius < 0.0 {
            return *other;
        }
        if other.radius < 0.0 {
            return *self;
        }
        let d = other.centre - self.centre;
        let dist = d.norm();
        if dist + other.radius <= self.radius {
            return *self;
        }
        if dist + self.radius <= other.radius {
            return *other;
        }
        let radius = 0.5 * (dist + self.radius + other.radius);
        Ball { centre: self.centre + d * ((radius - self.radius) / dist), radius }
    }
}

/// The ball whose boundary passes through 1–4 affinely independent support points (the smallest
/// such ball); degenerate supports fall back to the ball around their bounding box.
fn ball_through(support: &[Vector3<f64>]) -> Ball {
    match support.len() {
        0 => Ball { centre: Vector3::zeros(), radius: -1.0 },
        1 => Ball { centre: support[0], radius: 0.0 },
        2 => {
            let c = (support[0] + support[1]) * 0.5;
            Ball { centre: c, radius: (support[0] - c).norm() }
        }
        3 => {
            // Circumcentre of a triangle in its plane.
            let (a, b) = (support[1] - support[0], support[2] - support[0]);
            let n = a.cross(&b);
            let nn = n.norm_squared();
            if nn < 1e-30 {
                return fallback(support);
            }
            let c = support[0] + (n.cross(&a) * b.norm_squared() + b.cross(&n) * a.norm_squared()) / (2.0 * nn);
            Ball { centre: c, radius: (support[0] - c).norm() }
        }
        _ => {
            // Circumcentre of a tetrahedron: solve 2 (p_i − p_0)·c = |p_i|² − |p_0|².
            let p0 = support[0];
            let m = Matrix3::from_rows(&[(support[1] - p0).transpose(), (support[2] - p0).transpose(), (support[3] - p0).transpose()]) * 2.0;
            let rhs = Vector3::new((support[1] - p0).norm_squared(), (support[2] - p0).norm_squared(), (support[3] - p0).norm_squared());
            match m.try_inverse() {
                Some(inv) if m.determinant().abs() > 1e-30 => {
                    let c = p0 + inv * rhs;
                    Ball { centre: c, radius: (p0 - c).norm() }
                }
                _ => fallback(support),
            }
        }
    }
}

fn fallback(points: &[Vector3<f64>]) -> Ball {
    let b = Aabb::around(points);
    let c = (b.min + b.max) * 0.5;
    Ball { centre: c, radius: points.iter().map(|p| (p - c).norm()).fold(0.0, f64::max) }
}

fn move_to_front(points: &mut Vec<Vector3<f64>>, end: usize, support: &mut Vec<Vector3<f64>>, tol: f64) -> Ball {
    let mut ball = ball_through(support);
    if support.len() == 4 {
        return ball;
    }
    let mut i = 0;
    while i < end {
        if !ball.contains(&points[i], tol) {
            support.push(points[i]);
            ball = move_to_front(points, i, support, tol);
            support.pop();
            let p = points.remove(i);
            points.insert(0, p);
        }
        i += 1;
    }
    ball
}

/// The smallest ball enclosing the points (Welzl's algorithm with move-to-front).
pub fn enclosing_ball(points: &[Vector3<f64>]) -> Ball {
    let mut pts = points.to_vec();
    let scale = pts.iter().fold(0.0_f64, |m, p| m.max(p.amax())).max(1e-300);
    let mut support = Vec::with_capacity(4);
    let n = pts.len();
    let ball = move_to_front(&mut pts, n, &mut support, 1e-12 * scale);
    // Guard against rounding in degenerate supports: grow to contain every point.
    let radius = points.iter().map(|p| (p - ball.centre).norm()).fold(ball.radius, f64::max);
    Ball { centre: ball.centre, radius }
}
