//! MJCF export: nested `<body>` elements with the URDF's link and joint names.

use std::fmt::Write;

use nalgebra::{Rotation3, UnitQuaternion};

use super::{triple, xml_escape};
use crate::multibody::{Geometry, JointKind, MultiBody, Shape};
use crate::se3::Pose;

fn wxyz(pose: &Pose) -> String {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(pose.rotation));
    format!("{} {} {} {}", q.w, q.i, q.j, q.k)
}

/// MuJoCo refuses exactly zero masses on moving bodies; a massless connector (two coincident
/// joints) gets this negligible mass and inertia instead, and the export says so in a comment.
const MIN_MASS: f64 = 1e-7;
const MIN_INERTIA: f64 = 1e-12;

/// MuJoCo refuses a joint range with lower = upper (Table III.2's middle-finger abduction); it is
/// widened by this much on each side, radians.
const ZERO_RANGE_HALF_WIDTH: f64 = 1e-9;

fn geom(out: &mut String, indent: &str, g: &Geometry) {
    let name = xml_escape(&g.name);
    let p = &g.pose;
    match g.shape {
        Shape::Box { half_extents } => {
            let _ = writeln!(
                out,
                "{indent}<geom name=\"{name}\" type=\"box\" size=\"{}\" pos=\"{}\" quat=\"{}\"/>",
                triple(&half_extents),
                triple(&p.translation),
                wxyz(p)
            );
        }
        Shape::HalfSpace => {
            let _ = writeln!(out, "{indent}<geom name=\"{name}\" type=\"plane\" size=\"0 0 1\" pos=\"{}\" quat=\"{}\"/>", triple(&p.translation), wxyz(p));
        }
        Shape::Sphere { radius } => {
            let _ = writeln!(out, "{indent}<geom name=\"{name}\" type=\"sphere\" size=\"{radius}\" pos=\"{}\"/>", triple(&p.translation));
        }
        Shape::Capsule { radius, half_length } | Shape::Cylinder { radius, half_length } => {
            let kind = if matches!(g.shape, Shape::Capsule { .. }) { "capsule" } else { "cylinder" };
            let axis = p.rotation.column(0) * half_length;
            let (a, b) = (p.translation - axis, p.translation + axis);
            let _ = writeln!(out, "{indent}<geom name=\"{name}\" type=\"{kind}\" size=\"{radius}\" fromto=\"{} {}\"/>", triple(&a), triple(&b));
        }
        Shape::Mesh(_) => {
            let _ = writeln!(out, "{indent}<geom name=\"{name}\" type=\"mesh\" mesh=\"{name}\" pos=\"{}\" quat=\"{}\"/>", triple(&p.translation), wxyz(p));
        }
    }
}

/// Triangle meshes inline in `<asset>` (vertex and face lists), one per mesh geometry.
fn mesh_assets(out: &mut String, model: &MultiBody) {
    let meshes: Vec<(&Geometry, &crate::collision::MeshShape)> =
        model.bodies().iter().flat_map(|b| &b.geometries).filter_map(|g| if let Shape::Mesh(m) = &g.shape { Some((g, m)) } else { None }).collect();
    if meshes.is_empty() {
        return;
    }
    out.push_str("  <asset>\n");
    for (g, m) in meshes {
        let vertex: Vec<String> = m.mesh().vertices().iter().map(triple).collect();
        let face: Vec<String> = m.mesh().triangles().iter().map(|t| format!("{} {} {}", t[0], t[1], t[2])).collect();
        let _ = writeln!(out, "    <mesh name=\"{}\" vertex=\"{}\" face=\"{}\"/>", xml_escape(&g.name), vertex.join(" "), face.join(" "));
    }
    out.push_str("  </asset>\n");
}

fn body(out: &mut String, model: &MultiBody, index: usize, depth: usize) {
    let b = &model.bodies()[index];
    let indent = "  ".repeat(depth);
    let placement = &b.joint.placement;
    let _ = writeln!(out, "{indent}<body name=\"{}\" pos=\"{}\" quat=\"{}\">", xml_escape(&b.name), triple(&placement.translation), wxyz(placement));
    let inner = format!("{indent}  ");
    if let JointKind::Revolute { axis, lower, upper } = &b.joint.kind {
        let (lower, upper) = if upper > lower {
            (*lower, *upper)
        } else {
            let _ = writeln!(out, "{inner}<!-- zero-width range in the model; MuJoCo needs lower < upper -->");
            (lower - ZERO_RANGE_HALF_WIDTH, upper + ZERO_RANGE_HALF_WIDTH)
        };
        let _ = writeln!(
            out,
            "{inner}<joint name=\"{}\" type=\"hinge\" axis=\"{}\" range=\"{lower} {upper}\" limited=\"true\"/>",
            xml_escape(&b.joint.name),
            triple(axis)
        );
    }
    let i = &b.inertia;
    let moving = matches!(b.joint.kind, JointKind::Revolute { .. });
    if i.mass > 0.0 || moving {
        let (mass, m) = if i.mass > 0.0 {
            (i.mass, i.inertia)
        } else {
            let _ = writeln!(out, "{inner}<!-- massless in the model; negligible mass for MuJoCo -->");
            (MIN_MASS, nalgebra::Matrix3::identity() * MIN_INERTIA)
        };
        let _ = writeln!(
            out,
            "{inner}<inertial pos=\"{}\" mass=\"{mass}\" fullinertia=\"{} {} {} {} {} {}\"/>",
            triple(&i.com),
            m[(0, 0)],
            m[(1, 1)],
            m[(2, 2)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 2)]
        );
    }
    for g in &b.geometries {
        geom(out, &inner, g);
    }
    for (child, c) in model.bodies().iter().enumerate() {
        if c.parent == Some(index) {
            body(out, model, child, depth + 1);
        }
    }
    let _ = writeln!(out, "{indent}</body>");
}

/// The model as an MJCF document, the root body welded to the world at the origin.
pub fn to_mjcf(model: &MultiBody) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "<mujoco model=\"{}\">\n  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>\n  <option gravity=\"0 0 -9.81\"/>",
        xml_escape(model.name())
    );
    mesh_assets(&mut out, model);
    out.push_str("  <worldbody>\n");
    body(&mut out, model, 0, 2);
    out.push_str("  </worldbody>\n</mujoco>\n");
    out
}
