//! Reading rigid surface meshes made elsewhere (a press tool from CAD): Wavefront `.obj`
//! (vertices and faces; polygons fanned into triangles) and STL, ASCII or binary (the repeated
//! corners of each facet welded where their coordinates are equal).

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::Vector3;

use super::mesh_shape::{MeshShape, MeshShapeError};

/// Vertices (m) and triangles read from a file.
pub type Surface = (Vec<Vector3<f64>>, Vec<[usize; 3]>);

fn fail(file: &str, what: impl Into<String>) -> MeshShapeError {
    MeshShapeError { name: file.to_string(), what: what.into() }
}

/// Reads a closed mesh from `.obj` or `.stl`, its coordinates multiplied by `scale` (1 for a
/// file in metres, 1e-3 for one in millimetres); named by the file.
pub fn load_mesh(path: &Path, scale: f64) -> Result<MeshShape, MeshShapeError> {
    let file = path.display().to_string();
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(fail(&file, format!("scale {scale}: expected a positive factor to metres")));
    }
    let bytes = std::fs::read(path).map_err(|e| fail(&file, format!("cannot read: {e}")))?;
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (vertices, triangles) = match ext.as_deref() {
        Some("obj") => parse_obj(&file, &String::from_utf8_lossy(&bytes))?,
        Some("stl") => parse_stl(&file, &bytes)?,
        _ => return Err(fail(&file, "expected a .obj or .stl file")),
    };
    MeshShape::new(&file, vertices.into_iter().map(|v| v * scale).collect(), triangles)
}

/// Wavefront OBJ: `v x y z` and `f a b c …` lines (1-based or negative indices, `a/t/n` forms).
pub fn parse_obj(file: &str, text: &str) -> Result<Surface, MeshShapeError> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut it = line.split('#').next().unwrap_or("").split_whitespace();
        match it.next() {
            Some("v") => {
                let xyz: Vec<f64> = it
                    .take(3)
                    .map(|t| t.parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| fail(file, format!("line {}: expected 'v x y z' with numbers", n + 1)))?;
                if xyz.len() != 3 {
                    return Err(fail(file, format!("line {}: expected 'v x y z'", n + 1)));
                }
                vertices.push(Vector3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some("f") => {
                let mut face = Vec::new();
                for t in it {
                    let index: i64 =
                        t.split('/').next().unwrap_or("").parse().map_err(|_| fail(file, format!("line {}: expected vertex indices, got '{t}'", n + 1)))?;
                    let resolved = if index > 0 { index - 1 } else { vertices.len() as i64 + index };
                    if index == 0 || resolved < 0 || resolved >= vertices.len() as i64 {
                        return Err(fail(file, format!("line {}: vertex index {index} out of range (1..={} so far)", n + 1, vertices.len())));
                    }
                    face.push(resolved as usize);
                }
                if face.len() < 3 {
                    return Err(fail(file, format!("line {}: a face needs at least 3 vertices", n + 1)));
                }
                triangles.extend((1..face.len() - 1).map(|k| [face[0], face[k], face[k + 1]]));
            }
            _ => {}
        }
    }
    Ok((vertices, triangles))
}

/// STL, ASCII (`solid … facet … vertex x y z`) or binary (80-byte header, count, 50-byte facets).
pub fn parse_stl(file: &str, bytes: &[u8]) -> Result<Surface, MeshShapeError> {
    let mut corners: Vec<Vector3<f64>> = Vec::new();
    let binary_len = bytes.get(80..84).map(|c| 84 + 50 * u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as usize);
    if binary_len == Some(bytes.len()) {
        for facet in bytes[84..].chunks_exact(50) {
            for k in 0..3 {
                let at = 12 + 12 * k;
                let f = |o: usize| f32::from_le_bytes([facet[at + o], facet[at + o + 1], facet[at + o + 2], facet[at + o + 3]]) as f64;
                corners.push(Vector3::new(f(0), f(4), f(8)));
            }
        }
    } else {
        let text = std::str::from_utf8(bytes).map_err(|_| fail(file, "neither a binary STL (size does not match its facet count) nor ASCII text"))?;
        for (n, line) in text.lines().enumerate() {
            let mut it = line.split_whitespace();
            if it.next() == Some("vertex") {
                let xyz: Vec<f64> = it
                    .map(|t| t.parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| fail(file, format!("line {}: expected 'vertex x y z' with numbers", n + 1)))?;
                if xyz.len() != 3 {
                    return Err(fail(file, format!("line {}: expected 'vertex x y z'", n + 1)));
                }
                corners.push(Vector3::new(xyz[0], xyz[1], xyz[2]));
            }
        }
        if !corners.len().is_multiple_of(3) {
            return Err(fail(file, format!("{} facet corners: expected three per facet", corners.len())));
        }
    }
    // Weld equal corners (STL repeats each vertex bit for bit in every facet that uses it).
    let mut index: BTreeMap<[u64; 3], usize> = BTreeMap::new();
    let mut vertices = Vec::new();
    let ids: Vec<usize> = corners
        .iter()
        .map(|c| {
            let key = [c[0], c[1], c[2]].map(|x| (x + 0.0).to_bits());
            *index.entry(key).or_insert_with(|| {
                vertices.push(*c);
                vertices.len() - 1
            })
        })
        .collect();
    Ok((vertices, ids.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TETRA_OBJ: &str = "# a tetrahedron\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2/1 3/1 4/1\n";

    #[test]
    fn obj_and_both_stl_forms_read_the_same_solid() {
        let (v, t) = parse_obj("t.obj", TETRA_OBJ).unwrap();
        let obj = MeshShape::new("t", v.clone(), t.clone()).unwrap();
        assert!((obj.volume() - 1.0 / 6.0).abs() < 1e-15);
        let mut ascii = String::from("solid t\n");
        let mut binary = vec![0u8; 80];
        binary.extend_from_slice(&(t.len() as u32).to_le_bytes());
        for f in &t {
            ascii.push_str(" facet normal 0 0 0\n  outer loop\n");
            binary.extend_from_slice(&[0u8; 12]);
            for &i in f {
                ascii.push_str(&format!("   vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]));
                for x in v[i].iter() {
                    binary.extend_from_slice(&(*x as f32).to_le_bytes());
                }
            }
            ascii.push_str("  endloop\n endfacet\n");
            binary.extend_from_slice(&[0u8; 2]);
        }
        for bytes in [ascii.as_bytes(), &binary[..]] {
            let (sv, st) = parse_stl("t.stl", bytes).unwrap();
            assert_eq!(sv.len(), 4);
            assert!((MeshShape::new("t", sv, st).unwrap().volume() - 1.0 / 6.0).abs() < 1e-7);
        }
    }

    #[test]
    fn bad_files_name_the_line() {
        assert!(parse_obj("t.obj", "v 0 0\n").unwrap_err().what.contains("line 1"));
        assert!(parse_obj("t.obj", "v 0 0 0\nf 1 2 3\n").unwrap_err().what.contains("out of range"));
        let e = load_mesh(Path::new("missing.stl"), 1.0).unwrap_err();
        assert!(e.name == "missing.stl" && e.what.contains("cannot read"));
        assert!(load_mesh(Path::new("x.ply"), 1.0).is_err());
    }
}
