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

/// Version of the cache file format and of the algorithm behind its contents: part of every key
/// and every file, so a file written by another version is never read as this one's. Bump it
/// whenever the compliance computation or the layout changes.
pub const CACHE_VERSION: u32 = 2;

/// FNV-1a's offset basis.
const FNV_BASIS: u64 = 0xcbf29ce484222325;

/// Key of a compliance: the cache version, mesh, material, formulation and fixed nodes.
pub fn compliance_key(mesh: &TetMesh, material: &Material, formulation: Formulation, fixed: &[usize]) -> u64 {
    let mut h = fnv1a(CACHE_VERSION.to_le_bytes(), FNV_BASIS);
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

    /// [`SurfaceCompliance::compute`] through a cache folder: read if a whole, valid file for
    /// this key exists; computed and written otherwise. Returns the compliance and where it came
    /// from — a file that was stale, truncated or corrupt is never served: it is rebuilt, and the
    /// outcome says which and why. A cache that cannot be written is not an error (the result is
    /// returned).
    pub fn cached(
        mesh: &TetMesh,
        material: &Material,
        formulation: Formulation,
        fixed: &[usize],
        folder: &Path,
    ) -> Result<(SurfaceCompliance, CacheOutcome), SolveError> {
        let key = compliance_key(mesh, material, formulation, fixed);
        let path = cache_path(folder, key);
        let problem = match read_cache(&path, key) {
            Ok(c) => return Ok((c, CacheOutcome::Hit)),
            Err(CacheProblem::Missing) => None,
            Err(problem) => Some(problem),
        };
        let c = SurfaceCompliance::compute(mesh, material, formulation, fixed)?;
        let _ = std::fs::create_dir_all(folder).and_then(|_| write_cache(&path, key, &c));
        Ok((c, problem.map_or(CacheOutcome::Computed, |problem| CacheOutcome::Rebuilt { path, problem })))
    }
}

/// Where a cached compliance came from.
#[derive(Clone, Debug, PartialEq)]
pub enum CacheOutcome {
    /// Read from a valid cache file.
    Hit,
    /// No file yet: computed (and written).
    Computed,
    /// The file could not be served: computed afresh and written over it.
    Rebuilt {
        /// The file.
        path: PathBuf,
        /// Why it was refused.
        problem: CacheProblem,
    },
}

impl CacheOutcome {
    /// Whether the compliance came from the cache.
    pub fn is_hit(&self) -> bool {
        *self == CacheOutcome::Hit
    }
}

/// Why a cache file was not served.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CacheProblem {
    /// There is none.
    #[error("no cache file")]
    Missing,
    /// Written by another format or algorithm version, or for another key.
    #[error("stale (another cache version or another mesh and material)")]
    Stale,
    /// Shorter or longer than its header says.
    #[error("truncated (its length does not match its header)")]
    Truncated,
    /// Its checksum does not match its contents.
    #[error("corrupt (checksum mismatch)")]
    Corrupt,
    /// It could not be read.
    #[error("unreadable")]
    Unreadable,
}

/// File layout: magic (8 bytes) · version u32 · key u64 · m u64 · m node indices u64 · the
/// 3m × 3m matrix f64 column-major · FNV-1a checksum u64 of every byte before it; little-endian.
const MAGIC: &[u8; 8] = b"PHCOMPLI";
const HEADER: usize = 8 + 4 + 8 + 8;

fn cache_path(folder: &Path, key: u64) -> PathBuf {
    folder.join(format!("compliance-{key:016x}.bin"))
}

fn write_cache(path: &Path, key: u64, c: &SurfaceCompliance) -> std::io::Result<()> {
    let mut bytes = Vec::with_capacity(HEADER + 8 * c.nodes.len() + 8 * c.matrix.len() + 8);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&CACHE_VERSION.to_le_bytes());
    bytes.extend_from_slice(&key.to_le_bytes());
    bytes.extend_from_slice(&(c.nodes.len() as u64).to_le_bytes());
    for v in &c.nodes {
        bytes.extend_from_slice(&(*v as u64).to_le_bytes());
    }
    for x in c.matrix.iter() {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    let checksum = fnv1a(bytes.iter().copied(), FNV_BASIS);
    bytes.extend_from_slice(&checksum.to_le_bytes());
    // Write then rename, so a reader never sees half a file.
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(tmp, path)
}

fn read_cache(path: &Path, key: u64) -> Result<SurfaceCompliance, CacheProblem> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(CacheProblem::Missing),
        Err(_) => return Err(CacheProblem::Unreadable),
    };
    let word =
        |i: usize| -> Result<u64, CacheProblem> { Ok(u64::from_le_bytes(bytes.get(i..i + 8).ok_or(CacheProblem::Truncated)?.try_into().expect("8 bytes"))) };
    if bytes.len() < HEADER {
        return Err(if bytes.starts_with(&MAGIC[..bytes.len().min(8)]) { CacheProblem::Truncated } else { CacheProblem::Stale });
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if &bytes[..8] != MAGIC || version != CACHE_VERSION || word(12)? != key {
        return Err(CacheProblem::Stale);
    }
    let m = word(20)? as usize;
    let dofs = m.checked_mul(3).ok_or(CacheProblem::Corrupt)?;
    let expected = dofs.checked_mul(dofs).and_then(|d| d.checked_mul(8)).and_then(|d| d.checked_add(HEADER + 8 * m + 8)).ok_or(CacheProblem::Corrupt)?;
    if bytes.len() != expected {
        return Err(CacheProblem::Truncated);
    }
    let (payload, tail) = bytes.split_at(bytes.len() - 8);
    if fnv1a(payload.iter().copied(), FNV_BASIS) != u64::from_le_bytes(tail.try_into().expect("8 bytes")) {
        return Err(CacheProblem::Corrupt);
    }
    let nodes = (0..m).map(|i| word(HEADER + 8 * i).map(|v| v as usize)).collect::<Result<Vec<_>, _>>()?;
    let base = HEADER + 8 * m;
    let values: Vec<f64> = payload[base..].chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect();
    Ok(SurfaceCompliance { nodes, matrix: DMatrix::from_vec(dofs, dofs, values) })
}
