//! Reading tetrahedral meshes made elsewhere: MEDIT `.mesh` (ASCII) and Gmsh `.msh` version 4
//! (ASCII). Only the vertices and 4-node tetrahedra are used; other elements are skipped.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::Vector3;

use super::mesh::{MeshError, TetMesh};

fn file_error(file: &str, what: impl Into<String>) -> MeshError {
    MeshError::File { file: file.into(), what: what.into() }
}

/// Whitespace-separated tokens with their line numbers, `#` comments removed.
fn tokens(text: &str) -> Vec<(usize, &str)> {
    text.lines().enumerate().flat_map(|(i, line)| line.split('#').next().unwrap_or("").split_whitespace().map(move |t| (i + 1, t))).collect()
}

struct Cursor<'a> {
    file: &'a str,
    toks: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), MeshError> {
        let t = self.toks.get(self.pos).copied().ok_or_else(|| file_error(self.file, format!("unexpected end of file, expected {what}")))?;
        self.pos += 1;
        Ok(t)
    }
    fn number<T: std::str::FromStr>(&mut self, what: &str) -> Result<T, MeshError> {
        let (line, t) = self.next(what)?;
        t.parse().map_err(|_| file_error(self.file, format!("line {line}: expected {what}, got '{t}'")))
    }
}

/// Reads a MEDIT `.mesh` file (1-based indices).
pub fn read_medit(text: &str, file: &str) -> Result<TetMesh, MeshError> {
    let mut c = Cursor { file, toks: tokens(text), pos: 0 };
    let mut nodes = Vec::new();
    let mut tets = Vec::new();
    while c.pos < c.toks.len() {
        let (line, keyword) = c.next("a keyword")?;
        match keyword {
            "MeshVersionFormatted" => {
                c.number::<i64>("the format version")?;
            }
            "Dimension" => {
                let d: usize = c.number("the dimension")?;
                if d != 3 {
                    return Err(file_error(file, format!("line {line}: dimension {d}, expected 3")));
                }
            }
            "Vertices" => {
                let n: usize = c.number("the vertex count")?;
                for _ in 0..n {
                    let p = Vector3::new(c.number("x")?, c.number("y")?, c.number("z")?);
                    c.number::<i64>("a vertex reference")?;
                    nodes.push(p);
                }
            }
            "Tetrahedra" => {
                let n: usize = c.number("the tetrahedron count")?;
                for _ in 0..n {
                    let mut t = [0usize; 4];
                    for v in &mut t {
                        let i: usize = c.number("a vertex index")?;
                        if i == 0 {
                            return Err(file_error(file, "vertex index 0 in a 1-based MEDIT file"));
                        }
                        *v = i - 1;
                    }
                    c.number::<i64>("a tetrahedron reference")?;
                    tets.push(t);
                }
            }
            "End" => break,
            // Other element blocks: a count then that many records of known size.
            "Triangles" | "Edges" | "Corners" | "RequiredVertices" | "Ridges" | "Quadrilaterals" | "Hexahedra" => {
                let per = match keyword {
                    "Triangles" => 4,
                    "Edges" => 3,
                    "Quadrilaterals" => 5,
                    "Hexahedra" => 9,
                    _ => 1,
                };
                let n: usize = c.number("a count")?;
                for _ in 0..n * per {
                    c.next("a record value")?;
                }
            }
            other => return Err(file_error(file, format!("line {line}: unknown keyword '{other}'"))),
        }
    }
    if tets.is_empty() {
        return Err(file_error(file, "no Tetrahedra block"));
    }
    TetMesh::new_strict(nodes, tets).map_err(|e| file_error(file, e.to_string()))
}

/// Reads a Gmsh `.msh` 4.x ASCII file (node tags may be sparse; element type 4 is a tetrahedron).
pub fn read_gmsh4(text: &str, file: &str) -> Result<TetMesh, MeshError> {
    let mut c = Cursor { file, toks: tokens(text), pos: 0 };
    let mut tag_to_index: BTreeMap<usize, usize> = BTreeMap::new();
    let mut nodes = Vec::new();
    let mut tet_tags: Vec<[usize; 4]> = Vec::new();
    while c.pos < c.toks.len() {
        let (line, section) = c.next("a section")?;
        match section {
            "$MeshFormat" => {
                let (l, version) = c.next("the format version")?;
                if !version.starts_with('4') {
                    return Err(file_error(file, format!("line {l}: Gmsh format {version}, expected 4.x")));
                }
                let binary: i64 = c.number("the file type")?;
                if binary != 0 {
                    return Err(file_error(file, "binary Gmsh files are not supported; save as ASCII"));
                }
                c.number::<usize>("the data size")?;
                expect_end(&mut c, "$EndMeshFormat")?;
            }
            "$Nodes" => {
                let blocks: usize = c.number("the entity block count")?;
                let _total: usize = c.number("the node count")?;
                c.number::<usize>("the minimum node tag")?;
                c.number::<usize>("the maximum node tag")?;
                for _ in 0..blocks {
                    c.number::<i64>("the entity dimension")?;
                    c.number::<i64>("the entity tag")?;
                    let parametric: i64 = c.number("the parametric flag")?;
                    let n: usize = c.number("the block node count")?;
                    let tags: Vec<usize> = (0..n).map(|_| c.number("a node tag")).collect::<Result<_, _>>()?;
                    for tag in tags {
                        let p = Vector3::new(c.number("x")?, c.number("y")?, c.number("z")?);
                        if parametric != 0 {
                            return Err(file_error(file, "parametric node coordinates are not supported"));
                        }
                        tag_to_index.insert(tag, nodes.len());
                        nodes.push(p);
                    }
                }
                expect_end(&mut c, "$EndNodes")?;
            }
            "$Elements" => {
                let blocks: usize = c.number("the entity block count")?;
                c.number::<usize>("the element count")?;
                c.number::<usize>("the minimum element tag")?;
                c.number::<usize>("the maximum element tag")?;
                for _ in 0..blocks {
                    c.number::<i64>("the entity dimension")?;
                    c.number::<i64>("the entity tag")?;
                    let kind: usize = c.number("the element type")?;
                    let n: usize = c.number("the block element count")?;
                    let per = gmsh_nodes_per_element(kind).ok_or_else(|| file_error(file, format!("line {line}: element type {kind} is not supported")))?;
                    for _ in 0..n {
                        c.number::<usize>("an element tag")?;
                        let vs: Vec<usize> = (0..per).map(|_| c.number("a node tag")).collect::<Result<_, _>>()?;
                        if kind == 4 {
                            tet_tags.push([vs[0], vs[1], vs[2], vs[3]]);
                        }
                    }
                }
                expect_end(&mut c, "$EndElements")?;
            }
            other if other.starts_with('$') && !other.starts_with("$End") => {
                // Skip sections we do not read (physical names, entities, …).
                let end = format!("$End{}", &other[1..]);
                while c.next(&end)?.1 != end {}
            }
            other => return Err(file_error(file, format!("line {line}: unexpected '{other}'"))),
        }
    }
    let tets: Vec<[usize; 4]> = tet_tags
        .iter()
        .map(|t| {
            let mut out = [0; 4];
            for (o, tag) in out.iter_mut().zip(t) {
                *o = *tag_to_index.get(tag).ok_or_else(|| file_error(file, format!("a tetrahedron refers to node tag {tag}, which is not defined")))?;
            }
            Ok(out)
        })
        .collect::<Result<_, MeshError>>()?;
    if tets.is_empty() {
        return Err(file_error(file, "no tetrahedra (element type 4)"));
    }
    TetMesh::new_strict(nodes, tets).map_err(|e| file_error(file, e.to_string()))
}

fn expect_end(c: &mut Cursor<'_>, end: &str) -> Result<(), MeshError> {
    let (line, t) = c.next(end)?;
    if t != end {
        return Err(file_error(c.file, format!("line {line}: expected {end}, got '{t}'")));
    }
    Ok(())
}

/// Nodes of the Gmsh element types a volume mesh file commonly holds.
fn gmsh_nodes_per_element(kind: usize) -> Option<usize> {
    match kind {
        1 => Some(2),
        2 => Some(3),
        3 => Some(4),
        4 => Some(4),
        5 => Some(8),
        6 => Some(6),
        7 => Some(5),
        15 => Some(1),
        _ => None,
    }
}

/// Reads `.mesh` (MEDIT) or `.msh` (Gmsh 4) by extension.
pub fn load_mesh(path: &Path) -> Result<TetMesh, MeshError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| file_error(&file, format!("cannot read: {e}")))?;
    match path.extension().and_then(|e| e.to_str()) {
        Some("mesh") => read_medit(&text, &file),
        Some("msh") => read_gmsh4(&text, &file),
        _ => Err(file_error(&file, "expected a .mesh (MEDIT) or .msh (Gmsh 4) file")),
    }
}

/// Writes a mesh as MEDIT `.mesh` text (for other tools, and the round-trip test).
pub fn write_medit(mesh: &TetMesh) -> String {
    let mut out = format!("MeshVersionFormatted 2\nDimension 3\nVertices\n{}\n", mesh.nodes().len());
    for p in mesh.nodes() {
        out.push_str(&format!("{} {} {} 0\n", p[0], p[1], p[2]));
    }
    out.push_str(&format!("Tetrahedra\n{}\n", mesh.tets().len()));
    for t in mesh.tets() {
        out.push_str(&format!("{} {} {} {} 0\n", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1));
    }
    out.push_str("End\n");
    out
}
