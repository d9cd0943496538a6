//! Object File Format (ASCII): `OFF`, with the `C` (vertex colour) and `N` (vertex normal)
//! prefixes; `#` comments; polygons fanned into triangles. Colours as 0–1 floats or 0–255
//! integers (sRGB).

use super::fan;
use crate::color::srgb_to_linear;
use crate::error::{Error, Result};
use crate::scene::mesh::IndexedMesh;
use crate::scene::Mesh;
use glam::Vec3;
use std::path::Path;

/// The file's numbers with their line numbers, comments dropped.
struct Tokens<'a> {
    words: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let words = text
            .lines()
            .enumerate()
            .flat_map(|(n, l)| l.split('#').next().unwrap_or("").split_whitespace().map(move |w| (n + 1, w)))
            .collect();
        Tokens { words, at: 0 }
    }

    /// The line the next value lies on (or the last line at the end).
    fn line(&self) -> usize {
        self.words.get(self.at).or(self.words.last()).map_or(1, |w| w.0)
    }

    fn word(&mut self) -> Option<&'a str> {
        let w = self.words.get(self.at)?.1;
        self.at += 1;
        Some(w)
    }

    fn number<T: std::str::FromStr>(&mut self, what: &str) -> std::result::Result<T, String> {
        let line = self.line();
        let w = self.word().ok_or_else(|| format!("the file ends where {what} should be"))?;
        w.parse().map_err(|_| format!("line {line}: {what} '{w}' is not a number"))
    }

    /// Whether the next value sits on `line` (colours trail a face on its own line).
    fn on_line(&self, line: usize) -> bool {
        self.words.get(self.at).is_some_and(|w| w.0 == line)
    }
}

/// Parses an OFF file; `path` names the source in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let text = std::str::from_utf8(bytes).map_err(|_| Error::input(path, "not a text OFF file"))?;
    let mut t = Tokens::new(text);
    let bad = |msg: String| Error::input(path, format!("malformed OFF: {msg}"));
    let magic = t.word().unwrap_or("");
    if magic.contains("BINARY") || t.words.get(t.at).is_some_and(|w| w.1 == "BINARY") {
        return Err(bad("binary OFF is not supported; save it as ASCII OFF or PLY".into()));
    }
    let (with_colour, with_normal) = (magic.contains('C'), magic.contains('N'));
    if magic.contains("ST") || magic.starts_with('4') {
        return Err(bad(format!("'{magic}' (texture or 4D vertices) is not supported")));
    }
    let nv: usize = t.number("the vertex count").map_err(bad)?;
    let nf: usize = t.number("the face count").map_err(bad)?;
    let _edges: usize = t.number("the edge count").map_err(bad)?;
    let mut mesh = IndexedMesh::default();
    let (mut normals, mut colors) = (Vec::new(), Vec::new());
    let vec3 = |t: &mut Tokens, what: &str| -> std::result::Result<Vec3, String> {
        Ok(Vec3::new(t.number(what)?, t.number(what)?, t.number(what)?))
    };
    for k in 0..nv {
        let at = |e: String| bad(format!("vertex {} of {nv}: {e}", k + 1));
        let line = t.line();
        mesh.positions.push(vec3(&mut t, "a coordinate").map_err(at)?);
        if with_normal {
            normals.push(vec3(&mut t, "a normal").map_err(at)?);
        }
        if with_colour {
            let c = vec3(&mut t, "a colour").map_err(at)?;
            if t.on_line(line) {
                let _alpha: f32 = t.number("alpha").map_err(at)?;
            }
            // Integers 0–255 (any channel above 1) or floats 0–1.
            let c = if c.max_element() > 1.0 { c / 255.0 } else { c };
            colors.push(c.map(srgb_to_linear));
        }
    }
    for k in 0..nf {
        let at = |e: String| bad(format!("face {} of {nf}: {e}", k + 1));
        let line = t.line();
        let n: usize = t.number("a corner count").map_err(at)?;
        if n > 100_000 {
            return Err(at(format!("{n} corners")));
        }
        let poly =
            (0..n).map(|_| t.number::<u32>("a vertex index")).collect::<std::result::Result<Vec<_>, _>>();
        fan(&poly.map_err(at)?, |f| mesh.faces.push(f));
        // Per-face colours (rest of the line) are not used.
        while t.on_line(line) {
            t.word();
        }
    }
    if with_normal {
        mesh.normals = Some(normals);
    }
    if with_colour {
        mesh.colors = Some(colors);
    }
    mesh.into_mesh(path)
}
