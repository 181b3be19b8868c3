//! Finds node counts and seeds for which the unstructured generators give exactly the element
//! counts of the thesis's Table IV.5 (blocks of 240–6 096 tetrahedra, spheres of 406–6 131).
//! `cargo run --release -p prehensa-sim --example thesis_mesh_seeds` prints the rows that
//! `fem::delaunay::TABLE_IV_5` holds (a Delaunay mesh has fewer tetrahedra per node than the
//! thesis's mesher made, so the node counts differ; the search says by how much).

use prehensa_sim::fem::delaunay::{sphere_surface_nodes, TABLE_IV_5_BLOCK_SIZE, TABLE_IV_5_SPHERE_RADIUS};
use prehensa_sim::fem::TetMesh;

fn search(target: usize, estimate: usize, make: impl Fn(usize, u64) -> Option<usize>) -> Option<(usize, u64)> {
    for seed in 0..200u64 {
        for dn in 0..40usize {
            for n in [estimate + dn, estimate.saturating_sub(dn)].into_iter().filter(|&n| n >= 12) {
                if make(n, seed) == Some(target) {
                    return Some((n, seed));
                }
            }
        }
    }
    None
}

fn main() {
    let only_last = std::env::args().any(|a| a == "--last");
    for (thesis_nodes, tets) in [(44usize, 240usize), (154, 994), (453, 3006), (940, 6096)].into_iter().filter(|_| !only_last) {
        let found = search(tets, (tets as f64 / (4.9 + 0.45 * (tets as f64 / 240.0).ln())) as usize, |n, seed| {
            TetMesh::box_delaunay(TABLE_IV_5_BLOCK_SIZE, n - 8, seed).ok().map(|m| m.tets().len())
        });
        println!("block  {tets:>5} tets (thesis {thesis_nodes} nodes): {found:?} (nodes, seed)");
    }
    for (thesis_nodes, tets) in [(70usize, 406usize), (108, 779), (274, 1954), (861, 6131)].into_iter().filter(|(_, t)| !only_last || *t == 6131) {
        let found = search(tets, (tets as f64 / (3.8 + 0.6 * (tets as f64 / 406.0).ln())) as usize, |n, seed| {
            let s = sphere_surface_nodes(n);
            TetMesh::sphere_delaunay(TABLE_IV_5_SPHERE_RADIUS, s, n - s, seed).ok().map(|m| m.tets().len())
        });
        println!("sphere {tets:>5} tets (thesis {thesis_nodes} nodes): {found:?} (nodes, seed)");
    }
}
