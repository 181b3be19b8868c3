//! Quasi-static frictionless contact of an elastic body with a rigid indenter, solved on the
//! condensed compliance of the candidate surface nodes — the same compliance the contact solver
//! uses — as a linear complementarity problem: gaps `g = g0 + W λ ≥ 0`, forces `λ ≥ 0`,
//! `gᵢ λᵢ = 0`, with `W = Nᵀ C N` (normals N, compliance C).
//!
//! `W` is symmetric positive definite, so the LCP has one solution; block principal pivoting
//! (Júdice & Pires 1994) finds it exactly, falling back to single pivots (Murty 1974, finite for
//! P-matrices) if the blocks cycle.

use nalgebra::{DMatrix, DVector, Vector3};

use super::compliance::SurfaceCompliance;
use super::elasticity::{Formulation, Material};
use super::mesh::TetMesh;
use super::solve::SolveError;
use crate::collision::sdf::{half_space, signed_distance};
use crate::multibody::Shape;

/// A rigid indenter, with its outward normal pointing towards the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Indenter {
    /// Half-space below the plane through `point` with normal `normal` (pointing out of the
    /// indenter, towards the body).
    Plane {
        /// A point of the plane, m.
        point: Vector3<f64>,
        /// Unit normal out of the indenter.
        normal: Vector3<f64>,
    },
    /// A ball.
    Sphere {
        /// Centre, m.
        centre: Vector3<f64>,
        /// Radius, m.
        radius: f64,
    },
}

impl Indenter {
    /// Signed distance of a point to the indenter surface (positive outside) and the normal there.
    pub fn distance(&self, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match self {
            Indenter::Plane { point, normal } => half_space(point, normal, x),
            Indenter::Sphere { centre, radius } => signed_distance(&Shape::Sphere { radius: *radius }, &(x - centre)),
        }
    }

    /// The indenter moved by `offset`.
    pub fn translated(&self, offset: &Vector3<f64>) -> Indenter {
        match *self {
            Indenter::Plane { point, normal } => Indenter::Plane { point: point + offset, normal },
            Indenter::Sphere { centre, radius } => Indenter::Sphere { centre: centre + offset, radius },
        }
    }
}

/// Solution of one indentation.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSolution {
    /// Normal force on each candidate node (N), in candidate order.
    pub forces: Vec<f64>,
    /// Displacement of each candidate node (m).
    pub displacements: Vec<Vector3<f64>>,
    /// Total contact force on the body (N), the sum of `λ n`.
    pub total_force: Vector3<f64>,
    /// Candidates in contact.
    pub active: Vec<usize>,
    /// Pivoting iterations.
    pub iterations: usize,
    /// Largest complementarity violation left, `max(−g, −λ, |g λ|)` in metres·newtons scale.
    pub residual: f64,
}

/// Solves the LCP `w = q + M z ≥ 0, z ≥ 0, wᵀz = 0` for a symmetric positive definite `M`.
pub fn solve_lcp(m: &DMatrix<f64>, q: &DVector<f64>) -> (DVector<f64>, usize) {
    let n = q.len();
    let tol = 1e-14 * (1.0 + q.amax());
    let mut active: Vec<bool> = q.iter().map(|v| *v < 0.0).collect();
    let mut z = DVector::zeros(n);
    let mut iterations = 0;
    let mut single_pivots = false;
    for _ in 0..10 * n + 100 {
        iterations += 1;
        let idx: Vec<usize> = (0..n).filter(|&i| active[i]).collect();
        z.fill(0.0);
        if !idx.is_empty() {
            let maa = DMatrix::from_fn(idx.len(), idx.len(), |r, c| m[(idx[r], idx[c])]);
            let qa = DVector::from_fn(idx.len(), |r, _| -q[idx[r]]);
            let za = match maa.cholesky() {
                Some(ch) => ch.solve(&qa),
                None => break,
            };
            for (k, &i) in idx.iter().enumerate() {
                z[i] = za[k];
            }
        }
        let w = q + m * &z;
        let infeasible: Vec<usize> = (0..n).filter(|&i| (active[i] && z[i] < -tol) || (!active[i] && w[i] < -tol)).collect();
        if infeasible.is_empty() {
            break;
        }
        if iterations > 3 * n.max(10) {
            single_pivots = true;
        }
        if single_pivots {
            let i = infeasible[0];
            active[i] = !active[i];
        } else {
            for i in infeasible {
                active[i] = !active[i];
            }
        }
    }
    for v in z.iter_mut() {
        *v = v.max(0.0);
    }
    (z, iterations)
}

/// Presses `indenter` onto a body whose candidate surface nodes have the compliance `c`
/// (their rest positions in `positions`).
pub fn indent_with_compliance(c: &SurfaceCompliance, positions: &[Vector3<f64>], indenter: &Indenter, candidates: &[usize]) -> ContactSolution {
    // Rows of C for the candidates (each a 3-block in C's node order).
    let index_in_c: Vec<usize> = candidates.iter().map(|v| c.nodes.binary_search(v).expect("candidates are free surface nodes")).collect();
    let m = candidates.len();
    let (gaps, normals): (Vec<f64>, Vec<Vector3<f64>>) = candidates.iter().map(|&v| indenter.distance(&positions[v])).unzip();
    let block = |a: usize, b: usize| c.matrix.fixed_view::<3, 3>(3 * index_in_c[a], 3 * index_in_c[b]).into_owned();
    let w = DMatrix::from_fn(m, m, |a, b| normals[a].dot(&(block(a, b) * normals[b])));
    let q = DVector::from_vec(gaps.clone());
    let (lambda, iterations) = solve_lcp(&w, &q);
    let displacements: Vec<Vector3<f64>> = (0..m).map(|a| (0..m).map(|b| block(a, b) * normals[b] * lambda[b]).sum()).collect();
    let total_force = (0..m).map(|a| normals[a] * lambda[a]).sum();
    let g = &q + &w * &lambda;
    let residual = (0..m).map(|a| (-g[a]).max(-lambda[a]).max((g[a] * lambda[a]).abs())).fold(0.0, f64::max);
    ContactSolution {
        forces: lambda.iter().copied().collect(),
        displacements,
        total_force,
        active: (0..m).filter(|&a| lambda[a] > 0.0).collect(),
        iterations,
        residual,
    }
}

/// One point of a force–depth curve.
#[derive(Clone, Debug, PartialEq)]
pub struct IndentationPoint {
    /// Depth of the indenter past first touch, m.
    pub depth: f64,
    /// Normal force, N.
    pub force: f64,
    /// Contact area, m²: the boundary triangles facing the indenter, each counted by the share of
    /// its corners in contact.
    pub contact_area: f64,
    /// Nodes in contact.
    pub contact_nodes: usize,
    /// LCP residual.
    pub residual: f64,
}

/// Boundary triangles facing the indenter (normal within 60° of opposing it): corners and area.
fn facing_faces(mesh: &TetMesh, indenter: &Indenter) -> Vec<([usize; 3], f64)> {
    mesh.boundary_faces()
        .into_iter()
        .filter_map(|f| {
            let p = f.map(|v| mesh.nodes()[v]);
            let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
            let area = 0.5 * n.norm();
            let (_, towards_body) = indenter.distance(&((p[0] + p[1] + p[2]) / 3.0));
            (n.dot(&towards_body) < -0.5 * n.norm()).then_some((f, area))
        })
        .collect()
}

/// Pushes `indenter_at_touch` (placed so that it just touches the body) along the unit
/// `push_direction` into the body by each of `depths`, the `fixed` nodes held; `candidates` are
/// the surface nodes that may touch. Returns the force–depth–area curve.
#[allow(clippy::too_many_arguments)]
pub fn indentation_curve(
    mesh: &TetMesh,
    material: &Material,
    formulation: Formulation,
    fixed: &[usize],
    indenter_at_touch: &Indenter,
    push_direction: &Vector3<f64>,
    candidates: &[usize],
    depths: &[f64],
) -> Result<Vec<IndentationPoint>, SolveError> {
    let c = SurfaceCompliance::compute_for(mesh, material, formulation, fixed, candidates)?;
    let free: Vec<usize> = candidates.iter().copied().filter(|v| c.nodes.binary_search(v).is_ok()).collect();
    if free.is_empty() {
        return Err(SolveError::Input("no free surface node can touch the indenter".into()));
    }
    let faces = facing_faces(mesh, indenter_at_touch);
    let mut in_contact = vec![false; mesh.nodes().len()];
    Ok(depths
        .iter()
        .map(|&d| {
            let ind = indenter_at_touch.translated(&(push_direction * d));
            let s = indent_with_compliance(&c, mesh.nodes(), &ind, &free);
            in_contact.iter_mut().for_each(|x| *x = false);
            for &a in &s.active {
                in_contact[free[a]] = true;
            }
            let contact_area = faces.iter().map(|(f, area)| area * f.iter().filter(|&&v| in_contact[v]).count() as f64 / 3.0).sum();
            IndentationPoint { depth: d, force: s.total_force.dot(push_direction), contact_area, contact_nodes: s.active.len(), residual: s.residual }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lcp_solution_is_complementary() {
        // A random SPD matrix and right-hand side: check w ≥ 0, z ≥ 0, w·z = 0.
        let a = DMatrix::from_fn(12, 12, |r, c| ((r * 7 + c * 3) % 11) as f64 / 11.0 - 0.4);
        let m = &a * a.transpose() + DMatrix::identity(12, 12) * 0.1;
        let q = DVector::from_fn(12, |r, _| ((r * 5) % 7) as f64 - 3.0);
        let (z, _) = solve_lcp(&m, &q);
        let w = &q + &m * &z;
        for i in 0..12 {
            assert!(z[i] >= 0.0 && w[i] >= -1e-12 && (w[i] * z[i]).abs() < 1e-12);
        }
    }
}
