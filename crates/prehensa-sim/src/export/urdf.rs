//! URDF export: one `<link>` per body (root first), one `<joint>` per non-root body.

use std::fmt::Write;

use nalgebra::Vector3;

use super::{triple, xml_escape};
use crate::multibody::{Geometry, JointKind, MultiBody, Shape};
use crate::se3::{rotation_about_axis, Pose};

fn origin(pose: &Pose) -> String {
    format!("<origin xyz=\"{}\" rpy=\"{}\"/>", triple(&pose.translation), triple(&pose.rpy()))
}

/// URDF cylinders run along z; this turns z onto our shapes' x axis.
fn z_onto_x() -> Pose {
    Pose::new(rotation_about_axis(&Vector3::y(), std::f64::consts::FRAC_PI_2), Vector3::zeros())
}

/// URDF has no capsule: a cylinder along the capsule axis and a sphere on each end.
fn geometry_elements(out: &mut String, tag: &str, g: &Geometry) {
    let mut emit = |pose: Pose, shape: String| {
        let _ = writeln!(out, "    <{tag} name=\"{}\">\n      {}\n      <geometry>{shape}</geometry>\n    </{tag}>", xml_escape(&g.name), origin(&pose));
    };
    match &g.shape {
        Shape::Box { half_extents } => emit(g.pose, format!("<box size=\"{}\"/>", triple(&(half_extents * 2.0)))),
        Shape::Sphere { radius } => emit(g.pose, format!("<sphere radius=\"{radius}\"/>")),
        // URDF meshes live in files: the geometry names the OBJ that `MeshShape::to_obj` writes.
        Shape::Mesh(_) => emit(g.pose, format!("<mesh filename=\"{}.obj\"/>", xml_escape(&g.name))),
        Shape::HalfSpace => {
            let _ = writeln!(out, "    <!-- {}: a half-space, which URDF cannot express -->", xml_escape(&g.name));
        }
        Shape::Cylinder { radius, half_length } => {
            emit(g.pose.compose(&z_onto_x()), format!("<cylinder radius=\"{radius}\" length=\"{}\"/>", 2.0 * half_length))
        }
        Shape::Capsule { radius, half_length } => {
            emit(g.pose.compose(&z_onto_x()), format!("<cylinder radius=\"{radius}\" length=\"{}\"/>", 2.0 * half_length));
            for end in [-*half_length, *half_length] {
                emit(g.pose.compose(&Pose::from_translation(Vector3::new(end, 0.0, 0.0))), format!("<sphere radius=\"{radius}\"/>"));
            }
        }
    }
}

/// The model as a URDF document; the root body is the URDF root link.
pub fn to_urdf(model: &MultiBody) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "<?xml version=\"1.0\"?>\n<robot name=\"{}\">", xml_escape(model.name()));
    for body in model.bodies() {
        let _ = writeln!(out, "  <link name=\"{}\">", xml_escape(&body.name));
        let i = &body.inertia;
        let m = &i.inertia;
        let _ = writeln!(out,
            "    <inertial>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>",
            triple(&i.com), i.mass, m[(0, 0)], m[(0, 1)], m[(0, 2)], m[(1, 1)], m[(1, 2)], m[(2, 2)]);
        for g in &body.geometries {
            geometry_elements(&mut out, "visual", g);
            geometry_elements(&mut out, "collision", g);
        }
        let _ = writeln!(out, "  </link>");
    }
    for body in model.bodies().iter().skip(1) {
        let parent = &model.bodies()[body.parent.expect("non-root bodies have parents")].name;
        let joint = &body.joint;
        let kind = match joint.kind {
            JointKind::Revolute { .. } => "revolute",
            JointKind::Fixed => "fixed",
        };
        let _ = writeln!(
            out,
            "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}",
            xml_escape(&joint.name),
            xml_escape(parent),
            xml_escape(&body.name),
            origin(&joint.placement)
        );
        if let JointKind::Revolute { axis, lower, upper } = &joint.kind {
            let _ = writeln!(out, "    <axis xyz=\"{}\"/>\n    <limit lower=\"{lower}\" upper=\"{upper}\" effort=\"100\" velocity=\"100\"/>", triple(axis));
        }
        let _ = writeln!(out, "  </joint>");
    }
    out.push_str("</robot>\n");
    out
}
