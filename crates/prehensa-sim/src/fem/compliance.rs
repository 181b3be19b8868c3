//! The condensed compliance of a body's surface: the displacement of its free boundary nodes
//! under forces on them, `u_s = C_s f_s` (Bro-Nielsen & Cotin 1996, condensation), computed once
//! per mesh and material and cached on disk.

use std::path::{Path, PathBuf};

use faer::Mat;
use nalgebra::DMatrix;

use super::elasticity::{assemble_stiffness, Formulation, Material};
use super::mesh::TetMesh;
use super::solve::{ReducedSystem, SolveError};

/// Compliance restricted to surface nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceCompliance {
    /// The boundary nodes that are not fixed, in ascending order.
    pub nodes: Vec<usize>,
    /// `3m × 3m` compliance, node-major (x, y, z per node), m/N.
    pub matrix: DMatrix<f64>,
}

/// 64-bit FNV-1a over bytes, stable across platforms and compiler versions (a cache key).
fn fnv1a(bytes: impl IntoIterator<Item = u8>, mut hash: u64) -> u64 {
    for b in bytes {
        hash ^= b as u64;
        hash = hash.wrapping_mul(0x100000001b3);
    }
    hash
}

/// Key of a compliance: mesh, material, formulation and fixed nodes.
pub fn compliance_key(mesh: &TetMesh, material: &Material, formulation: Formulation, fixed: &[usize]) -> u64 {
    let mut h = 0xcbf29ce484222325;
    for p in mesh.nodes() {
        h = fnv1a(p.iter().flat_map(|x| x.to_le_bytes()), h);
    }
    for t in mesh.tets() {
        h = fnv1a(t.iter().flat_map(|v| (*v as u64).to_le_bytes()), h);
    }
    h = fnv1a(material.young.to_le_bytes().into_iter().chain(material.poisson.to_le_bytes()), h);
    h = fnv1a([formulation as u8], h);
    fnv1a(fixed.iter().flat_map(|v| (*v as u64).to_le_bytes()), h)
}

impl SurfaceCompliance {
    /// Computes the compliance of the free boundary nodes with the `fixed` nodes held at zero.
    pub fn compute(mesh: &TetMesh, material: &Material, formulation: Formulation, fixed: &[usize]) -> Result<SurfaceCompliance, SolveError> {
        SurfaceCompliance::compute_for(mesh, material, formulation, fixed, &mesh.boundary_nodes())
    }

    /// The compliance restricted to the given nodes (fixed ones are left out), for when only
    /// part of the surface can be touched.
    pub fn compute_for(
        mesh: &TetMesh,
        material: &Material,
        formulation: Formulation,
        fixed: &[usize],
        nodes: &[usize],
    ) -> Result<SurfaceCompliance, SolveError> {
        let n = 3 * mesh.nodes().len();
        let mut prescribed = vec![false; n];
        for &v in fixed {
            if v >= mesh.nodes().len() {
                return Err(SolveError::Input(format!("fixed node {v}: the mesh has {} nodes", mesh.nodes().len())));
            }
            for i in 0..3 {
                prescribed[3 * v + i] = true;
            }
        }
        let k = assemble_stiffness(mesh, material, formulation);
        let system = ReducedSystem::new(&k, n, &prescribed)?;
        if let Some(v) = nodes.iter().find(|&&v| v >= mesh.nodes().len()) {
            return Err(SolveError::Input(format!("node {v}: the mesh has {} nodes", mesh.nodes().len())));
        }
        let mut nodes: Vec<usize> = nodes.iter().copied().filter(|v| !prescribed[3 * v]).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let dofs: Vec<usize> = nodes.iter().flat_map(|v| (0..3).map(move |i| 3 * v + i)).collect();
        let reduced: Vec<usize> = dofs.iter().map(|d| system.reduced_index(*d).expect("free by construction")).collect();
        // One unit force per surface dof, all solved at once.
        let mut rhs = Mat::<f64>::zeros(system.free_dofs().len(), dofs.len());
        for (c, &r) in reduced.iter().enumerate() {
            rhs[(r, c)] = 1.0;
        }
        system.solve_block(&mut rhs);
        let m = dofs.len();
        let mut matrix = DMatrix::from_fn(m, m, |r, c| rhs[(reduced[r], c)]);
        // Symmetrise away the rounding.
        matrix = (&matrix + matrix.transpose()) * 0.5;
        Ok(SurfaceCompliance { nodes, matrix })
    }

    /// [`SurfaceCompliance::compute`] through a cache folder: read if a file for this key exists
    /// and is whole, computed and written otherwise. Returns the compliance and whether it came
    /// from the cache. A cache that cannot be written is not an error (the result is returned).
    pub fn cached(
        mesh: &TetMesh,
        material: &Material,
        formulation: Formulation,
        fixed: &[usize],
        folder: &Path,
    ) -> Result<(SurfaceCompliance, bool), SolveError> {
        let path = cache_path(folder, compliance_key(mesh, material, formulation, fixed));
        if let Some(c) = read_cache(&path) {
            return Ok((c, true));
        }
        let c = SurfaceCompliance::compute(mesh, material, formulation, fixed)?;
        let _ = std::fs::create_dir_all(folder).and_then(|_| write_cache(&path, &c));
        Ok((c, false))
    }
}

const MAGIC: &[u8; 8] = b"PHCOMP01";

fn cache_path(folder: &Path, key: u64) -> PathBuf {
    folder.join(format!("compliance-{key:016x}.bin"))
}

fn write_cache(path: &Path, c: &SurfaceCompliance) -> std::io::Result<()> {
    let mut bytes = Vec::with_capacity(16 + 8 * c.nodes.len() + 8 * c.matrix.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(c.nodes.len() as u64).to_le_bytes());
    for v in &c.nodes {
        bytes.extend_from_slice(&(*v as u64).to_le_bytes());
    }
    for x in c.matrix.iter() {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    // Write then rename, so a reader never sees half a file.
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(tmp, path)
}

fn read_cache(path: &Path) -> Option<SurfaceCompliance> {
    let bytes = std::fs::read(path).ok()?;
    let word = |i: usize| -> Option<u64> { Some(u64::from_le_bytes(bytes.get(i..i + 8)?.try_into().ok()?)) };
    if bytes.get(..8)? != MAGIC {
        return None;
    }
    let m = word(8)? as usize;
    let dofs = 3 * m;
    if bytes.len() != 16 + 8 * m + 8 * dofs * dofs {
        return None;
    }
    let nodes = (0..m).map(|i| word(16 + 8 * i).map(|v| v as usize)).collect::<Option<Vec<_>>>()?;
    let base = 16 + 8 * m;
    let values: Vec<f64> = (0..dofs * dofs).map(|i| f64::from_le_bytes(bytes[base + 8 * i..base + 8 * i + 8].try_into().unwrap())).collect();
    Some(SurfaceCompliance { nodes, matrix: DMatrix::from_vec(dofs, dofs, values) })
}
