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

/// A massless moving body with no geometry and one moving child (a hand's MCP connector: two
/// coincident joints): MuJoCo would need a placeholder mass on it, which changes the mass matrix,
/// so the export folds it into its child — one MuJoCo body with both joints, applied in order.
fn connector_child(model: &MultiBody, index: usize) -> Option<usize> {
    let b = &model.bodies()[index];
    let moving = |k: usize| matches!(model.bodies()[k].joint.kind, JointKind::Revolute { .. });
    if b.inertia.mass > 0.0 || !moving(index) || !b.geometries.is_empty() {
        return None;
    }
    let mut children = model.bodies().iter().enumerate().filter(|(_, c)| c.parent == Some(index)).map(|(k, _)| k);
    match (children.next(), children.next()) {
        (Some(child), None) if moving(child) => Some(child),
        _ => None,
    }
}

fn joint(out: &mut String, indent: &str, j: &crate::multibody::Joint, pos: &nalgebra::Vector3<f64>, axis_in_body: &nalgebra::Vector3<f64>) {
    let JointKind::Revolute { lower, upper, .. } = j.kind else { return };
    let (lower, upper) = if upper > lower {
        (lower, upper)
    } else {
        let _ = writeln!(out, "{indent}<!-- zero-width range in the model; MuJoCo needs lower < upper -->");
        (lower - ZERO_RANGE_HALF_WIDTH, upper + ZERO_RANGE_HALF_WIDTH)
    };
    let _ = writeln!(
        out,
        "{indent}<joint name=\"{}\" type=\"hinge\" pos=\"{}\" axis=\"{}\" range=\"{lower} {upper}\" limited=\"true\"/>",
        xml_escape(&j.name),
        triple(pos),
        triple(axis_in_body)
    );
}

fn body(out: &mut String, model: &MultiBody, index: usize, depth: usize) {
    let indent = "  ".repeat(depth);
    let inner = format!("{indent}  ");
    let connector = connector_child(model, index).map(|child| (index, child));
    // The MuJoCo body is the child's when a connector is folded into it.
    let index = connector.map_or(index, |(_, child)| child);
    let b = &model.bodies()[index];
    let placement = match connector {
        Some((c, _)) => model.bodies()[c].joint.placement.compose(&b.joint.placement),
        None => b.joint.placement,
    };
    let _ = writeln!(out, "{indent}<body name=\"{}\" pos=\"{}\" quat=\"{}\">", xml_escape(&b.name), triple(&placement.translation), wxyz(&placement));
    if let Some((c, _)) = connector {
        // The connector's joint sits at its own origin: in this body's frame, at −Rᵀ t of the
        // child's placement, its axis turned by Rᵀ.
        let cj = &model.bodies()[c].joint;
        let _ = writeln!(out, "{inner}<!-- the massless connector '{}' folded into this body: its joint comes first -->", xml_escape(&model.bodies()[c].name));
        if let JointKind::Revolute { axis, .. } = &cj.kind {
            let rt = b.joint.placement.rotation.transpose();
            joint(out, &inner, cj, &(-(rt * b.joint.placement.translation)), &(rt * axis));
        }
    }
    if let JointKind::Revolute { axis, .. } = &b.joint.kind {
        joint(out, &inner, &b.joint, &nalgebra::Vector3::zeros(), axis);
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

/// `<contact><exclude>` for every pair of the tree's bodies that carry shapes: Prehensa never
/// tests an articulation's own shapes against each other unless its self-collision is on (off by
/// default), where MuJoCo would test every pair but a parent and its child.
fn self_exclusions(out: &mut String, model: &MultiBody) {
    let shaped: Vec<&str> = model.bodies().iter().filter(|b| !b.geometries.is_empty()).map(|b| b.name.as_str()).collect();
    if shaped.len() < 2 {
        return;
    }
    out.push_str("  <contact>\n    <!-- the articulation's own shapes never collide (Prehensa's default: no self-collision) -->\n");
    for (k, a) in shaped.iter().enumerate() {
        for b in &shaped[k + 1..] {
            let _ = writeln!(out, "    <exclude body1=\"{}\" body2=\"{}\"/>", xml_escape(a), xml_escape(b));
        }
    }
    out.push_str("  </contact>\n");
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
    out.push_str("  </worldbody>\n");
    self_exclusions(&mut out, model);
    out.push_str("</mujoco>\n");
    out
}
