//! Linear, isotropic, small-strain elasticity on linear tetrahedra (thesis §IV.4, Eq. IV-141 –
//! IV-154): `ε = B u`, `σ = C ε`, `Ke = V Bᵀ C B`, assembled node-major (x, y, z per node).
//!
//! Two formulations: the plain constant-strain element (the thesis's), which locks as ν → ½,
//! and the average-nodal-pressure element (Bonet & Burton 1998, *A simple average nodal pressure
//! tetrahedral element for incompressible and nearly incompressible dynamic explicit
//! applications*, Commun. Numer. Meth. Engng 14:437–449): the deviatoric part stays
//! per element, the volumetric strain is averaged over each node's patch,
//! `θ_a = Σ_{e∋a} (V_e/4) θ_e / Σ_{e∋a} V_e/4`, and the volumetric energy is `½ κ Σ_a V_a θ_a²`.

use std::collections::BTreeMap;

use nalgebra::{Matrix6, SMatrix, Vector3, Vector6};
use thiserror::Error;

use super::mesh::TetMesh;

/// A material the linear model cannot use.
#[derive(Debug, Error, PartialEq)]
pub enum MaterialError {
    /// Young's modulus must be positive.
    #[error("Young's modulus E = {0} Pa: expected a positive value")]
    Young(f64),
    /// Poisson's ratio must lie in (−1, 0.5).
    #[error("Poisson's ratio ν = {0}: expected −1 < ν < 0.5 (0.5 is incompressible, which a displacement formulation cannot represent)")]
    Poisson(f64),
}

/// An isotropic linear-elastic material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus, Pa.
    pub young: f64,
    /// Poisson's ratio.
    pub poisson: f64,
}

impl Material {
    /// A checked material.
    pub fn new(young: f64, poisson: f64) -> Result<Material, MaterialError> {
        if !(young > 0.0 && young.is_finite()) {
            return Err(MaterialError::Young(young));
        }
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(MaterialError::Poisson(poisson));
        }
        Ok(Material { young, poisson })
    }

    /// Lamé parameters `(λ, μ)`, Pa.
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.young, self.poisson);
        (e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu)))
    }

    /// Bulk modulus `κ = λ + 2μ/3`, Pa.
    pub fn bulk(&self) -> f64 {
        let (l, m) = self.lame();
        l + 2.0 * m / 3.0
    }

    /// Hooke's matrix in Voigt form `[xx, yy, zz, yz, xz, xy]` with engineering shear strains.
    pub fn elasticity_matrix(&self) -> Matrix6<f64> {
        let (l, m) = self.lame();
        let mut c = Matrix6::zeros();
        for i in 0..3 {
            for j in 0..3 {
                c[(i, j)] = l;
            }
            c[(i, i)] += 2.0 * m;
            c[(i + 3, i + 3)] = m;
        }
        c
    }
}

/// Which element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Formulation {
    /// Plain P1 constant-strain tetrahedra (the thesis's element; locks as ν → ½).
    P1,
    /// Average nodal pressure: P1 deviatoric, node-averaged volumetric strain (locking-free).
    AverageNodalPressure,
}

/// Shape-function gradients `∇N_a` of a tetrahedron, and its volume.
pub fn shape_gradients(p: &[Vector3<f64>; 4]) -> ([Vector3<f64>; 4], f64) {
    let j = nalgebra::Matrix3::from_columns(&[p[1] - p[0], p[2] - p[0], p[3] - p[0]]);
    let volume = j.determinant() / 6.0;
    // Rows of J⁻¹ are the gradients of N_1, N_2, N_3 (barycentric coordinates).
    let inv = j.try_inverse().unwrap_or_else(nalgebra::Matrix3::zeros);
    let g1 = inv.row(0).transpose();
    let g2 = inv.row(1).transpose();
    let g3 = inv.row(2).transpose();
    ([-(g1 + g2 + g3), g1, g2, g3], volume)
}

/// Strain–displacement matrix `B` (6 × 12) of one tetrahedron.
pub fn strain_matrix(grads: &[Vector3<f64>; 4]) -> SMatrix<f64, 6, 12> {
    let mut b = SMatrix::<f64, 6, 12>::zeros();
    for (a, g) in grads.iter().enumerate() {
        let c = 3 * a;
        b[(0, c)] = g[0];
        b[(1, c + 1)] = g[1];
        b[(2, c + 2)] = g[2];
        b[(3, c + 1)] = g[2];
        b[(3, c + 2)] = g[1];
        b[(4, c)] = g[2];
        b[(4, c + 2)] = g[0];
        b[(5, c)] = g[1];
        b[(5, c + 1)] = g[0];
    }
    b
}

/// Element stiffness `Ke = V Bᵀ C B` (Eq. IV-153) for a Hooke matrix `c`.
pub fn element_stiffness(p: &[Vector3<f64>; 4], c: &Matrix6<f64>) -> SMatrix<f64, 12, 12> {
    let (g, v) = shape_gradients(p);
    let b = strain_matrix(&g);
    b.transpose() * c * b * v
}

/// A symmetric sparse matrix being assembled, entries summed per (row, column).
#[derive(Clone, Debug, Default)]
pub struct SparseBuilder {
    entries: BTreeMap<(usize, usize), f64>,
}

impl SparseBuilder {
    /// Adds `value` at `(row, col)`.
    pub fn add(&mut self, row: usize, col: usize, value: f64) {
        *self.entries.entry((row, col)).or_insert(0.0) += value;
    }

    /// Compressed sparse columns `(col_ptr, row_idx, values)` of an `n × n` matrix.
    pub fn to_csc(&self, n: usize) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        // Entries are ordered by (row, col); regroup by column.
        let mut by_col: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for (&(r, c), &v) in &self.entries {
            by_col[c].push((r, v));
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(self.entries.len());
        let mut values = Vec::with_capacity(self.entries.len());
        col_ptr.push(0);
        for col in by_col {
            for (r, v) in col {
                row_idx.push(r);
                values.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        (col_ptr, row_idx, values)
    }

    /// The `(row, col, value)` entries, ordered by row then column.
    pub fn triplets(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        self.entries.iter().map(|(&(r, c), &v)| (r, c, v))
    }
}

/// The global stiffness matrix (3n × 3n, node-major) of a mesh.
pub fn assemble_stiffness(mesh: &TetMesh, material: &Material, formulation: Formulation) -> SparseBuilder {
    let mut k = SparseBuilder::default();
    let c_full = material.elasticity_matrix();
    let kappa = material.bulk();
    let m = Vector6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0);
    let c = match formulation {
        Formulation::P1 => c_full,
        // Deviatoric part only; the volumetric part is assembled from nodal averages below.
        Formulation::AverageNodalPressure => c_full - m * m.transpose() * kappa,
    };
    for t in 0..mesh.tets().len() {
        let ke = element_stiffness(&mesh.corners(t), &c);
        let nodes = mesh.tets()[t];
        for (a, &na) in nodes.iter().enumerate() {
            for (b, &nb) in nodes.iter().enumerate() {
                for i in 0..3 {
                    for j in 0..3 {
                        k.add(3 * na + i, 3 * nb + j, ke[(3 * a + i, 3 * b + j)]);
                    }
                }
            }
        }
    }
    if formulation == Formulation::AverageNodalPressure {
        add_nodal_volumetric(mesh, kappa, &mut k);
    }
    k
}

/// `κ Σ_a V_a g_aᵀ g_a` with `g_a` the nodal-averaged divergence row of node a.
fn add_nodal_volumetric(mesh: &TetMesh, kappa: f64, k: &mut SparseBuilder) {
    let n = mesh.nodes().len();
    let mut nodal_volume = vec![0.0; n];
    let mut rows: Vec<BTreeMap<usize, f64>> = vec![BTreeMap::new(); n];
    for t in 0..mesh.tets().len() {
        let (g, v) = shape_gradients(&mesh.corners(t));
        let nodes = mesh.tets()[t];
        for &a in &nodes {
            nodal_volume[a] += v / 4.0;
            // θ_e = Σ_b ∇N_b · u_b, weighted by V_e / 4 into node a.
            for (&nb, gradient) in nodes.iter().zip(&g) {
                for (i, gi) in gradient.iter().enumerate() {
                    *rows[a].entry(3 * nb + i).or_insert(0.0) += v / 4.0 * gi;
                }
            }
        }
    }
    for a in 0..n {
        if nodal_volume[a] <= 0.0 {
            continue;
        }
        // V_a g_aᵀ g_a with g_a = row / V_a.
        let scale = kappa / nodal_volume[a];
        let entries: Vec<(usize, f64)> = rows[a].iter().map(|(&d, &w)| (d, w)).collect();
        for &(r, wr) in &entries {
            for &(c, wc) in &entries {
                k.add(r, c, scale * wr * wc);
            }
        }
    }
}

/// Strain and stress of every element for nodal displacements `u` (Voigt, engineering shear).
pub fn element_strain_stress(mesh: &TetMesh, material: &Material, u: &[Vector3<f64>]) -> Vec<(Vector6<f64>, Vector6<f64>)> {
    let c = material.elasticity_matrix();
    (0..mesh.tets().len())
        .map(|t| {
            let (g, _) = shape_gradients(&mesh.corners(t));
            let b = strain_matrix(&g);
            let ue = SMatrix::<f64, 12, 1>::from_fn(|r, _| u[mesh.tets()[t][r / 3]][r % 3]);
            let strain = b * ue;
            (strain, c * strain)
        })
        .collect()
}
