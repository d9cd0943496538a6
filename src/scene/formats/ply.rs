//! Stanford PLY: ASCII and binary (little- and big-endian). Reads vertex positions, normals
//! (`nx ny nz`) and colours (`red green blue`, integer or float, sRGB) and the faces' index
//! lists (polygons fanned into triangles); other elements and properties are skipped.

use super::fan;
use crate::color::srgb_to_linear;
use crate::error::{Error, Result};
use crate::scene::mesh::IndexedMesh;
use crate::scene::Mesh;
use glam::Vec3;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// The value that means full intensity for a colour of this type.
    fn colour_scale(self) -> f64 {
        match self {
            Scalar::U8 | Scalar::I8 => 255.0,
            Scalar::U16 | Scalar::I16 => 65535.0,
            Scalar::U32 | Scalar::I32 => u32::MAX as f64,
            Scalar::F32 | Scalar::F64 => 1.0,
        }
    }

    fn decode(self, b: &[u8], big: bool) -> f64 {
        macro_rules! num {
            ($t:ty) => {{
                let a = b.try_into().expect("sized by Scalar::size");
                (if big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => num!(i16),
            Scalar::U16 => num!(u16),
            Scalar::I32 => num!(i32),
            Scalar::U32 => num!(u32),
            Scalar::F32 => num!(f32),
            Scalar::F64 => num!(f64),
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    /// Count type, item type.
    List(Scalar, Scalar),
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

impl Element {
    fn find(&self, names: &[&str]) -> Option<usize> {
        self.props.iter().position(|p| names.contains(&p.name.as_str()))
    }
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the data.
    data: usize,
    /// Line number (1-based) of the first data line, for ASCII errors.
    first_line: usize,
}

fn header(bytes: &[u8], path: &Path) -> Result<Header> {
    let bad = |msg: String| Error::input(path, format!("malformed PLY header: {msg}"));
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(len) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(bad("no end_header line".into()));
        };
        let line = String::from_utf8_lossy(&bytes[pos..pos + len]).trim().to_string();
        pos += len + 1;
        line_no += 1;
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["ply"] if line_no == 1 => {}
            _ if line_no == 1 => return Err(bad("the first line is not 'ply'".into())),
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => return Err(bad(format!("line {line_no}: unknown format '{other}'"))),
                })
            }
            ["comment" | "obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count
                    .parse()
                    .map_err(|_| bad(format!("line {line_no}: element count '{count}' is not a number")))?;
                elements.push(Element { name: name.to_string(), count, props: vec![] });
            }
            ["property", rest @ ..] => {
                let Some(element) = elements.last_mut() else {
                    return Err(bad(format!("line {line_no}: a property before any element")));
                };
                let ty = |t: &str| {
                    Scalar::parse(t).ok_or_else(|| bad(format!("line {line_no}: unknown type '{t}'")))
                };
                let (kind, name) = match rest {
                    ["list", count, item, name] => (Kind::List(ty(count)?, ty(item)?), name),
                    [t, name] => (Kind::Scalar(ty(t)?), name),
                    _ => return Err(bad(format!("line {line_no}: '{line}'"))),
                };
                element.props.push(Property { name: name.to_string(), kind });
            }
            ["end_header"] => break,
            _ => return Err(bad(format!("line {line_no}: '{line}'"))),
        }
    }
    let encoding = encoding.ok_or_else(|| bad("no format line".into()))?;
    Ok(Header { encoding, elements, data: pos, first_line: line_no + 1 })
}

/// Reads values one at a time from the data section.
enum Reader<'a> {
    Binary { data: &'a [u8], pos: usize, big: bool },
    Ascii { lines: std::iter::Enumerate<std::str::Lines<'a>>, words: Vec<&'a str>, at: usize, line: usize },
}

impl<'a> Reader<'a> {
    /// Starts a new element instance (ASCII: the next non-empty line).
    fn start_row(&mut self) -> std::result::Result<(), String> {
        if let Reader::Ascii { lines, words, at, line } = self {
            loop {
                let Some((n, l)) = lines.next() else { return Err("the file ends".into()) };
                *words = l.split_whitespace().collect();
                *at = 0;
                *line = n;
                if !words.is_empty() {
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    fn value(&mut self, s: Scalar) -> std::result::Result<f64, String> {
        match self {
            Reader::Binary { data, pos, big } => {
                let end = *pos + s.size();
                let bytes = data.get(*pos..end).ok_or("the file ends")?;
                *pos = end;
                Ok(s.decode(bytes, *big))
            }
            Reader::Ascii { words, at, .. } => {
                let w = words.get(*at).ok_or("the line has too few values")?;
                *at += 1;
                w.parse::<f64>().map_err(|_| format!("'{w}' is not a number"))
            }
        }
    }
}

/// Parses a PLY file; `path` names the source in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let h = header(bytes, path)?;
    let data = &bytes[h.data..];
    let mut reader = match h.encoding {
        Encoding::Ascii => {
            let text = std::str::from_utf8(data)
                .map_err(|_| Error::input(path, "an ASCII PLY whose data is not text"))?;
            Reader::Ascii { lines: text.lines().enumerate(), words: vec![], at: 0, line: 0 }
        }
        Encoding::Little | Encoding::Big => Reader::Binary { data, pos: 0, big: h.encoding == Encoding::Big },
    };
    let mut mesh = IndexedMesh::default();
    let mut normals = Vec::new();
    let mut colors = Vec::new();
    let mut saw_vertices = false;
    for element in &h.elements {
        // Work bounded by what the file holds: an instance takes at least a byte, and an
        // element without properties has nothing to read (a count of 2^64 - 1 would spin).
        if element.count > 0 && element.props.is_empty() {
            return Err(Error::input(
                path,
                format!("PLY element '{}' has {} instances but no properties", element.name, element.count),
            ));
        }
        if element.count > data.len() {
            return Err(Error::input(
                path,
                format!(
                    "PLY element '{}' declares {} instances, more than the file's {} bytes can hold",
                    element.name,
                    element.count,
                    data.len()
                ),
            ));
        }
        let fields = Fields::of(element);
        let mut row = vec![0.0; element.props.len()];
        let mut list = Vec::new();
        for k in 0..element.count {
            let read = read_row(&mut reader, element, fields.list, &mut row, &mut list);
            if let Err(msg) = read {
                let at = match &reader {
                    Reader::Ascii { line, .. } => format!(" (line {})", h.first_line + line),
                    Reader::Binary { .. } => String::new(),
                };
                return Err(Error::input(
                    path,
                    format!(
                        "truncated or malformed PLY: {msg} in {} {} of {}{at}",
                        element.name,
                        k + 1,
                        element.count
                    ),
                ));
            }
            match element.name.as_str() {
                "vertex" => fields.vertex(&row, &mut mesh.positions, &mut normals, &mut colors),
                "face" if fields.list.is_some() => {
                    let poly: Vec<u32> =
                        list.iter().map(|&i| if i >= 0.0 { i as u32 } else { u32::MAX }).collect();
                    fan(&poly, |t| mesh.faces.push(t));
                }
                _ => {}
            }
        }
        if element.name == "vertex" {
            if fields.position.is_none() {
                return Err(Error::input(path, "the PLY vertex element has no x, y, z properties"));
            }
            saw_vertices = true;
        }
    }
    if !saw_vertices {
        return Err(Error::input(path, "the PLY file has no vertex element"));
    }
    if !normals.is_empty() {
        mesh.normals = Some(normals);
    }
    if !colors.is_empty() {
        mesh.colors = Some(colors);
    }
    mesh.into_mesh(path)
}

/// Reads one element instance: scalar properties into `row`, the chosen list into `list`.
fn read_row(
    reader: &mut Reader,
    element: &Element,
    keep_list: Option<usize>,
    row: &mut [f64],
    list: &mut Vec<f64>,
) -> std::result::Result<(), String> {
    reader.start_row()?;
    for (p, prop) in element.props.iter().enumerate() {
        match prop.kind {
            Kind::Scalar(s) => row[p] = reader.value(s)?,
            Kind::List(count, item) => {
                let n = reader.value(count)?;
                if !(0.0..=1e6).contains(&n) {
                    return Err(format!("a list of {n} items"));
                }
                if keep_list == Some(p) {
                    list.clear();
                }
                for _ in 0..n as usize {
                    let v = reader.value(item)?;
                    if keep_list == Some(p) {
                        list.push(v);
                    }
                }
            }
        }
    }
    Ok(())
}

/// Where the properties the renderer uses sit in an element's rows.
struct Fields {
    position: Option<[usize; 3]>,
    normal: Option<[usize; 3]>,
    /// Indices and the full-intensity value of their type.
    colour: Option<([usize; 3], f64)>,
    list: Option<usize>,
}

impl Fields {
    fn of(e: &Element) -> Fields {
        let three = |a: &[&str], b: &[&str], c: &[&str]| Some([e.find(a)?, e.find(b)?, e.find(c)?]);
        let colour = three(
            &["red", "r", "diffuse_red"],
            &["green", "g", "diffuse_green"],
            &["blue", "b", "diffuse_blue"],
        );
        let list = e
            .find(&["vertex_indices", "vertex_index"])
            .or_else(|| e.props.iter().position(|p| matches!(p.kind, Kind::List(..))));
        Fields {
            position: three(&["x"], &["y"], &["z"]),
            normal: three(&["nx"], &["ny"], &["nz"]),
            colour: colour.map(|c| {
                let Kind::Scalar(s) = e.props[c[0]].kind else { return (c, 1.0) };
                (c, s.colour_scale())
            }),
            list: list.filter(|&p| matches!(e.props[p].kind, Kind::List(..))),
        }
    }

    fn vertex(
        &self,
        row: &[f64],
        positions: &mut Vec<Vec3>,
        normals: &mut Vec<Vec3>,
        colors: &mut Vec<Vec3>,
    ) {
        let v = |i: [usize; 3]| Vec3::new(row[i[0]] as f32, row[i[1]] as f32, row[i[2]] as f32);
        if let Some(p) = self.position {
            positions.push(v(p));
        }
        if let Some(n) = self.normal {
            normals.push(v(n));
        }
        if let Some((c, scale)) = self.colour {
            colors.push((v(c) / scale as f32).map(srgb_to_linear));
        }
    }
}
