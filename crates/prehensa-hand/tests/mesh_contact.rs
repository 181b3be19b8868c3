//! Rigid triangle meshes in the step (press tools, a die's V groove, a mesh body): scene files
//! that name them, contacts against primitives and meshes in closed form, rest in a groove.

use prehensa_hand::scene::Scene;
use prehensa_hand::simulation::Simulation;
use prehensa_sim::step::ContactKey;
use std::path::Path;

/// A die block 80 mm wide with a 90° V groove 10 mm deep (apex at z = 0.04), 0.4 m long.
const DIE: &str = r#"
[[fixed]]
name = "die"
shape = "prism"
profile_m = [[-0.04, 0.0], [0.04, 0.0], [0.04, 0.05], [0.01, 0.05], [0.0, 0.04], [-0.01, 0.05], [-0.04, 0.05]]
length_m = 0.4
"#;

fn run(sim: &mut Simulation, steps: usize) -> prehensa_sim::step::StepReport {
    let mut last = sim.step();
    for _ in 1..steps {
        last = sim.step();
        assert!(last.fallbacks.is_empty(), "{:?}", last.fallbacks);
    }
    last
}

#[test]
fn a_ball_settles_in_the_v_groove_where_it_touches_both_flanks() {
    let r = 0.006;
    let text = format!("{DIE}\n[[body]]\nname = \"ball\"\nshape = \"sphere\"\nradius_m = {r}\nmass_kg = 0.05\nposition_m = [0.0, 0.002, 0.06]\n");
    let scene = Scene::parse(&text, "groove.toml", Path::new(".")).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let last = run(&mut sim, 1500);
    let (pose, twist) = sim.body_state("ball").unwrap();
    // Tangent to both 45° flanks: the centre sits r/sin 45° above the apex, on the groove's axis.
    let expected = 0.04 + r * 2f64.sqrt();
    assert!((pose.translation[2] - expected).abs() < 1e-6, "centre at {} vs {expected}", pose.translation[2]);
    assert!(pose.translation[1].abs() < 1e-6 && twist.norm() < 1e-4, "{pose:?} {twist:?}");
    let pressing: Vec<_> = last.contacts.iter().filter(|c| c.force > 0.0).collect();
    assert_eq!(pressing.len(), 2, "{:?}", last.contacts);
    // The flanks carry the weight along their 45° normals (frictionless, m g / √2 each; the
    // ball slid in off-centre, so friction shares it unevenly, within its cone).
    let weight = 0.05 * 9.81;
    let total: nalgebra::Vector3<f64> = pressing.iter().map(|c| c.force_vector()).sum();
    assert!((total - nalgebra::Vector3::new(0.0, 0.0, weight)).norm() < 1e-6 * weight, "{total:?}");
    for c in &pressing {
        assert!((c.normal[2].abs() - 0.5f64.sqrt()).abs() < 1e-9, "{:?}", c.normal);
        assert!(c.force > 0.2 * weight && c.friction.norm() <= 0.74 * c.force + 1e-12, "{c:?}");
        assert!(c.gap > -1e-6);
    }
}

#[test]
fn boxes_rest_on_mesh_shoulders_at_their_corners() {
    // A box primitive and a box-shaped prism body on the die's flat shoulders, and a mesh cube
    // read from an OBJ in millimetres on a plane.
    let folder = std::env::temp_dir().join(format!("prehensa-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let mut obj = String::new();
    for i in 0..8 {
        obj.push_str(&format!("v {} {} {}\n", if i & 1 == 0 { -10 } else { 10 }, if i & 2 == 0 { -10 } else { 10 }, if i & 4 == 0 { -10 } else { 10 }));
    }
    obj.push_str("f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n");
    std::fs::write(folder.join("cube.obj"), obj).unwrap();
    let text = format!(
        "{DIE}
[[fixed]]
name = \"floor\"
shape = \"plane\"
position_m = [0.0, 0.0, -0.5]

[[body]]
name = \"block\"
shape = \"box\"
size_m = [0.02, 0.02, 0.02]
mass_kg = 0.1
position_m = [-0.12, -0.025, 0.0605]

[[body]]
name = \"prism_block\"
shape = \"prism\"
profile_m = [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]
length_m = 0.02
mass_kg = 0.1
position_m = [0.12, 0.025, 0.0605]

[[body]]
name = \"cube\"
shape = \"mesh\"
file = \"cube.obj\"
scale = 0.001
mass_kg = 0.1
position_m = [0.5, 0.0, -0.4895]
"
    );
    let scene = Scene::parse(&text, "boxes.toml", &folder).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let first = sim.step();
    // Half a millimetre above the surfaces: four corner contacts each, at that gap, normal +z.
    for (body, geometry) in [(1usize, "block"), (2, "prism_block"), (3, "cube")] {
        let corners: Vec<_> = first.contacts.iter().filter(|c| c.a.0 == body || c.b.0 == body).collect();
        assert!(corners.len() >= 4, "{geometry}: {corners:?}");
        for c in &corners {
            assert!((c.gap - 5e-4).abs() < 1e-9 + 1e-3 * 9.81 * 1e-3, "{geometry}: {c:?}");
            assert!(c.normal[2].abs() > 1.0 - 1e-12, "{geometry}: {:?}", c.normal);
        }
        if geometry != "block" {
            assert!(corners.iter().all(|c| matches!(c.key, ContactKey::Rigid { .. })));
        }
    }
    run(&mut sim, 1000);
    for (name, floor) in [("block", 0.05), ("prism_block", 0.05), ("cube", -0.5)] {
        let (pose, twist) = sim.body_state(name).unwrap();
        assert!((pose.translation[2] - (floor + 0.01)).abs() < 1e-6, "{name} at {:?}", pose.translation);
        // At rest to the solve's tolerance (1e-6 m/s per contact): its corners (10√3 mm from
        // its centre) move slower than ten times that.
        let corner_speed = twist.fixed_rows::<3>(0).norm() + twist.fixed_rows::<3>(3).norm() * 0.01 * 3f64.sqrt();
        assert!(corner_speed < 1e-5, "{name}: {twist:?}");
    }
    std::fs::remove_dir_all(&folder).ok();
}

#[test]
fn bad_mesh_entries_name_the_field() {
    let crossing = "[[fixed]]\nname = \"x\"\nshape = \"prism\"\nprofile_m = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]\nlength_m = 1.0\n";
    let e = Scene::parse(crossing, "bad.toml", Path::new(".")).unwrap_err().to_string();
    assert!(e.contains("bad.toml") && e.contains("fixed[0].profile_m") && e.contains("simple polygon"), "{e}");
    let missing = "[[fixed]]\nname = \"x\"\nshape = \"mesh\"\nfile = \"nowhere.stl\"\n";
    let e = Scene::parse(missing, "bad.toml", Path::new(".")).unwrap_err().to_string();
    assert!(e.contains("fixed[0].file") && e.contains("nowhere.stl") && e.contains("cannot read"), "{e}");
    let plane_body = "[[body]]\nname = \"x\"\nshape = \"plane\"\nmass_kg = 1.0\n";
    let e = Scene::parse(plane_body, "bad.toml", Path::new(".")).unwrap_err().to_string();
    assert!(e.contains("body[0].shape") && e.contains("\"mesh\""), "{e}");
}
