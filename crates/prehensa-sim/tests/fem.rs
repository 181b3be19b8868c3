//! Finite elements: patch test, condensed compliance against the full solve, cache, mesh files,
//! bad inputs refused.

use nalgebra::{Matrix3, Vector3};
use prehensa_sim::fem::compliance::compliance_key;
use prehensa_sim::fem::elasticity::{assemble_stiffness, element_strain_stress};
use prehensa_sim::fem::io::{read_gmsh4, read_medit, write_medit};
use prehensa_sim::fem::{solve_static, CacheOutcome, CacheProblem, Formulation, Material, ReducedSystem, SurfaceCompliance, TetMesh};
use rand::{Rng, SeedableRng};

#[test]
fn patch_test_reproduces_affine_fields_exactly() {
    let mesh = TetMesh::box_mesh(Vector3::new(0.02, 0.015, 0.01), 0.0025).unwrap();
    let grad = Matrix3::new(1e-3, 2e-4, -3e-4, 5e-4, -2e-3, 1e-4, -1e-4, 3e-4, 1.5e-3);
    let shift = Vector3::new(1e-5, -2e-5, 3e-5);
    let exact = |p: &Vector3<f64>| grad * p + shift;
    for formulation in [Formulation::P1, Formulation::AverageNodalPressure] {
        let material = Material::new(1e5, 0.49).unwrap();
        let n = mesh.nodes().len();
        let boundary = mesh.boundary_nodes();
        let mut prescribed = vec![false; 3 * n];
        let mut values = Vec::new();
        for &v in &boundary {
            let u = exact(&mesh.nodes()[v]);
            for i in 0..3 {
                prescribed[3 * v + i] = true;
                values.push((3 * v + i, u[i]));
            }
        }
        let k = assemble_stiffness(&mesh, &material, formulation);
        let system = ReducedSystem::new(&k, 3 * n, &prescribed).unwrap();
        let u = system.solve(&vec![0.0; 3 * n], &values).unwrap();
        let interior = n - boundary.len();
        assert!(interior > 10);
        let mut worst: f64 = 0.0;
        for (v, p) in mesh.nodes().iter().enumerate() {
            let e = exact(p);
            for i in 0..3 {
                worst = worst.max((u[3 * v + i] - e[i]).abs());
            }
        }
        assert!(worst < 1e-15, "{formulation:?}: {worst}");
        // Every element carries the same strain, the symmetric part of the gradient.
        let disp: Vec<Vector3<f64>> = (0..n).map(|v| Vector3::new(u[3 * v], u[3 * v + 1], u[3 * v + 2])).collect();
        let eps = (grad + grad.transpose()) * 0.5;
        for (strain, _) in element_strain_stress(&mesh, &material, &disp) {
            let want = [eps[(0, 0)], eps[(1, 1)], eps[(2, 2)], 2.0 * eps[(1, 2)], 2.0 * eps[(0, 2)], 2.0 * eps[(0, 1)]];
            for i in 0..6 {
                assert!((strain[i] - want[i]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn condensed_compliance_equals_the_full_solve() {
    let mesh = TetMesh::sphere(0.01, 6).unwrap();
    // Fix the nodes of the inner core (a "bone" of radius 4 mm).
    let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v].norm() < 0.004).collect();
    assert!(!fixed.is_empty());
    for formulation in [Formulation::P1, Formulation::AverageNodalPressure] {
        let material = Material::new(1e5, 0.45).unwrap();
        let c = SurfaceCompliance::compute(&mesh, &material, formulation, &fixed).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let n = mesh.nodes().len();
        for _ in 0..3 {
            let mut forces = vec![Vector3::zeros(); n];
            let mut fs = nalgebra::DVector::zeros(3 * c.nodes.len());
            for (k, &v) in c.nodes.iter().enumerate() {
                let f = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                forces[v] = f;
                fs.fixed_rows_mut::<3>(3 * k).copy_from(&f);
            }
            let full = solve_static(&mesh, &material, formulation, &fixed, &forces).unwrap();
            let us = &c.matrix * fs;
            let scale = full.iter().fold(0.0_f64, |m, u| m.max(u.amax()));
            for (k, &v) in c.nodes.iter().enumerate() {
                for i in 0..3 {
                    assert!((us[3 * k + i] - full[v][i]).abs() <= 1e-10 * scale, "{formulation:?}");
                }
            }
        }
    }
}

#[test]
fn compliance_cache_returns_the_same_matrix() {
    let mesh = TetMesh::box_mesh(Vector3::new(0.01, 0.01, 0.005), 0.0025).unwrap();
    let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v][2] < 1e-12).collect();
    let material = Material::new(2e5, 0.3).unwrap();
    let dir = std::env::temp_dir().join(format!("prehensa-cache-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cached = |material: &Material| SurfaceCompliance::cached(&mesh, material, Formulation::P1, &fixed, &dir).unwrap();
    let (a, first) = cached(&material);
    let (b, second) = cached(&material);
    assert_eq!((first, second), (CacheOutcome::Computed, CacheOutcome::Hit));
    assert_eq!(a, b);
    // Another material is another key.
    let other = Material::new(2e5, 0.31).unwrap();
    assert_eq!(cached(&other).1, CacheOutcome::Computed);
    let path = dir.join(format!("compliance-{:016x}.bin", compliance_key(&mesh, &material, Formulation::P1, &fixed)));
    let good = std::fs::read(&path).unwrap();
    // Each bad file is refused, named, rebuilt from scratch — never served — and the rebuilt
    // file is served again.
    let mut flipped = good.clone();
    flipped[good.len() / 2] ^= 0x10;
    let mut old_version = good.clone();
    old_version[8] = old_version[8].wrapping_sub(1);
    let other_key = std::fs::read(dir.join(format!("compliance-{:016x}.bin", compliance_key(&mesh, &other, Formulation::P1, &fixed)))).unwrap();
    for (bad, problem) in [
        (good[..good.len() - 100].to_vec(), CacheProblem::Truncated),
        (good[..10].to_vec(), CacheProblem::Truncated),
        (flipped, CacheProblem::Corrupt),
        (old_version, CacheProblem::Stale),
        (other_key, CacheProblem::Stale),
        (b"not a cache file at all, but long enough to have a header".to_vec(), CacheProblem::Stale),
    ] {
        std::fs::write(&path, &bad).unwrap();
        let (c, outcome) = cached(&material);
        assert_eq!(outcome, CacheOutcome::Rebuilt { path: path.clone(), problem }, "{problem}");
        assert_eq!(c, a, "{problem}: the rebuilt compliance is the computed one");
        assert_eq!(std::fs::read(&path).unwrap(), good, "{problem}: the file is rewritten whole");
        assert_eq!(cached(&material).1, CacheOutcome::Hit);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_materials_and_unconstrained_bodies_are_refused() {
    assert!(Material::new(1e6, 0.5).is_err());
    assert!(Material::new(1e6, 0.7).is_err());
    assert!(Material::new(0.0, 0.3).is_err());
    assert!(Material::new(-5.0, 0.3).is_err());
    let mesh = TetMesh::box_mesh(Vector3::new(0.01, 0.01, 0.01), 0.005).unwrap();
    let material = Material::new(1e6, 0.3).unwrap();
    let err = solve_static(&mesh, &material, Formulation::P1, &[], &vec![Vector3::zeros(); mesh.nodes().len()]).unwrap_err();
    assert!(err.to_string().contains("rigid"), "{err}");
}

#[test]
fn mesh_files_round_trip_and_errors_name_the_line() {
    let mesh = TetMesh::sphere(0.01, 3).unwrap();
    let again = read_medit(&write_medit(&mesh), "sphere.mesh").unwrap();
    assert_eq!(again.tets(), mesh.tets());
    for (a, b) in again.nodes().iter().zip(mesh.nodes()) {
        assert_eq!(a, b);
    }
    let gmsh = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4 1 4\n3 1 0 4\n10\n20\n30\n40\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n$Elements\n1 1 1 1\n3 1 4 1\n7 10 20 30 40\n$EndElements\n";
    let m = read_gmsh4(gmsh, "tet.msh").unwrap();
    assert_eq!(m.tets().len(), 1);
    assert!((m.volume() - 1.0 / 6.0).abs() < 1e-15);
    let bad = gmsh.replace("0 1 0\n", "0 one 0\n");
    let err = read_gmsh4(&bad, "tet.msh").unwrap_err().to_string();
    assert!(err.contains("tet.msh") && err.contains("line 13"), "{err}");
    let inverted = gmsh.replace("7 10 20 30 40", "7 10 30 20 40");
    assert!(read_gmsh4(&inverted, "tet.msh").unwrap_err().to_string().contains("inverted"));
}

#[test]
fn sphere_indentation_follows_hertz() {
    use prehensa_sim::fem::indentation::{indentation_curve, Indenter};
    // A 10 mm rigid ball pressed into a 40 × 40 × 20 mm block whose base is bonded to a rigid
    // support. Hertz (half-space): F = 4/3 E/(1 − ν²) √R d^{3/2}; the bonded layer of thickness h
    // stiffens it by 1 − (2α0/π)χ + (4α0²/π²)χ², χ = √(Rd)/h, α0 = −(1.2876 − 1.4678ν +
    // 1.3442ν²)/(1 − ν) (Dimitriadis et al. 2002, Biophys. J. 82:2798).
    let (e, nu, r, h) = (1e5, 0.3, 0.01, 0.02);
    let mesh = TetMesh::box_graded(Vector3::new(0.04, 0.04, h), [30, 30, 15], 8.0).unwrap();
    let fixed: Vec<usize> = (0..mesh.nodes().len()).filter(|&v| mesh.nodes()[v][2] < 1e-12).collect();
    let candidates: Vec<usize> = (0..mesh.nodes().len())
        .filter(|&v| {
            let p = mesh.nodes()[v];
            (p[2] - h).abs() < 1e-12 && (p[0] * p[0] + p[1] * p[1]).sqrt() < 0.005
        })
        .collect();
    let ball = Indenter::Sphere { centre: Vector3::new(0.0, 0.0, h + r), radius: r };
    let depths = [2e-4, 3e-4, 4e-4, 5e-4];
    let material = Material::new(e, nu).unwrap();
    let curve = indentation_curve(&mesh, &material, prehensa_sim::fem::Formulation::P1, &fixed, &ball, &-Vector3::z(), &candidates, &depths).unwrap();
    let alpha0 = -(1.2876 - 1.4678 * nu + 1.3442 * nu * nu) / (1.0 - nu);
    let pi = std::f64::consts::PI;
    let expected = |d: f64| {
        let chi = (r * d).sqrt() / h;
        4.0 / 3.0 * e / (1.0 - nu * nu) * r.sqrt() * d.powf(1.5) * (1.0 - 2.0 * alpha0 / pi * chi + 4.0 * alpha0 * alpha0 / (pi * pi) * chi * chi)
    };
    for p in &curve {
        let f = expected(p.depth);
        println!(
            "d {:.2} mm: F {:.4e} N, Hertz on a bonded layer {:.4e} N ({:+.1} %), area {:.2} vs πRd {:.2} mm², {} nodes",
            p.depth * 1e3,
            p.force,
            f,
            100.0 * (p.force / f - 1.0),
            p.contact_area * 1e6,
            pi * r * p.depth * 1e6,
            p.contact_nodes
        );
        assert!((p.force / f - 1.0).abs() < 0.08, "depth {}", p.depth);
        assert!(p.residual < 1e-9);
    }
    let ratio = |i: usize| curve[i].force / expected(curve[i].depth);
    assert!((ratio(3) / ratio(0) - 1.0).abs() < 0.03, "the d^3/2 law holds across depths");
}

#[test]
fn plate_indentation_of_a_block_is_linear_and_matches_uniaxial_compression() {
    use prehensa_sim::fem::experiments::{indent, IndenterShape};
    // A frictionless plate on a block with a frictionless... here the base is bonded, so the
    // block is stiffer than uniaxial E A / h; with ν = 0 there is no lateral coupling and the
    // bonded base changes nothing: F = E A d / h exactly.
    let mesh = TetMesh::box_mesh(Vector3::new(0.01, 0.01, 0.005), 0.0025).unwrap();
    let material = Material::new(1e5, 0.0).unwrap();
    let depths = [1e-5, 2e-5, 4e-5];
    let curve = indent(&mesh, &material, Formulation::P1, IndenterShape::Plate, &depths).unwrap();
    for p in &curve {
        let exact = 1e5 * 1e-4 * p.depth / 0.005;
        assert!((p.force - exact).abs() < 1e-9 * exact, "{} vs {exact}", p.force);
        assert!((p.contact_area - 1e-4).abs() < 1e-12);
    }
}

#[test]
fn the_thesis_sphere_on_plane_grows_monotonically_and_finds_its_weight() {
    use prehensa_sim::fem::experiments::{sphere_on_plane, BallMesh};
    let material = Material::new(1e7, 0.49).unwrap();
    let depths: Vec<f64> = (0..=10).map(|k| k as f64 * 2e-5).collect();
    // The structured ball, and an unstructured one with the thesis's 180 nodes and 200 skin
    // triangles.
    for ball in [BallMesh::Structured(6), BallMesh::Unstructured { nodes: 180, seed: 0 }] {
        for formulation in [Formulation::P1, Formulation::AverageNodalPressure] {
            let r = sphere_on_plane(0.01, ball, &material, formulation, 1100.0, &depths).unwrap();
            assert!(r.curve.windows(2).all(|w| w[1].force >= w[0].force && w[1].contact_area >= w[0].contact_area), "{ball:?}: {:?}", r.curve);
            assert_eq!(r.curve[0].force, 0.0);
            assert!(r.weight_depth.is_some(), "{:?}", r.curve.last());
        }
    }
    let thesis = BallMesh::Unstructured { nodes: 180, seed: 0 }.build(0.01).unwrap();
    assert_eq!((thesis.nodes().len(), thesis.boundary_faces().len()), (180, 200));
}
