//! Linear tetrahedral finite elements for the soft pads (thesis §IV.4): meshes, elasticity,
//! static solves and the condensed surface compliance the contact solver uses.

pub mod compliance;
pub mod delaunay;
pub mod elasticity;
pub mod experiments;
pub mod indentation;
pub mod io;
pub mod mesh;
pub mod shell;
pub mod solve;

use nalgebra::Vector3;
use thiserror::Error;

pub use compliance::{CacheOutcome, CacheProblem, SurfaceCompliance};
pub use elasticity::{Formulation, Material, MaterialError};
pub use mesh::{MeshError, MeshQuality, TetMesh};
pub use solve::{ReducedSystem, SolveError};

/// Anything that stops a finite-element computation.
#[derive(Debug, Error, PartialEq)]
pub enum FemError {
    /// The mesh.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The material.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The solve.
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// Static displacements (one per node) under nodal `forces`, the `fixed` nodes held at zero.
pub fn solve_static(
    mesh: &TetMesh,
    material: &Material,
    formulation: Formulation,
    fixed: &[usize],
    forces: &[Vector3<f64>],
) -> Result<Vec<Vector3<f64>>, FemError> {
    let n = mesh.nodes().len();
    if forces.len() != n {
        return Err(SolveError::Input(format!("forces: expected one per node ({n}), got {}", forces.len())).into());
    }
    let mut prescribed = vec![false; 3 * n];
    for &v in fixed {
        if v >= n {
            return Err(SolveError::Input(format!("fixed node {v}: the mesh has {n} nodes")).into());
        }
        prescribed[3 * v..3 * v + 3].iter_mut().for_each(|p| *p = true);
    }
    let k = elasticity::assemble_stiffness(mesh, material, formulation);
    let system = ReducedSystem::new(&k, 3 * n, &prescribed)?;
    let f: Vec<f64> = forces.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
    let u = system.solve(&f, &[])?;
    Ok((0..n).map(|i| Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2])).collect())
}
