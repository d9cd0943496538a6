//! glTF 2.0, JSON (.gltf: embedded data URIs or side files) and binary (.glb), through the
//! `gltf` crate. Every mesh of the default scene is placed by its node's transform;
//! positions, normals, `COLOR_0` (linear) times the material's base colour factor.
//! Triangle lists, strips and fans are read; points and lines are skipped. Textures are
//! not read (the descriptor needs only the shape).

use crate::error::{Error, Result};
use crate::scene::mesh::IndexedMesh;
use crate::scene::Mesh;
use base64::Engine as _;
use glam::{Mat3, Mat4, Vec3};
use gltf::mesh::Mode;
use serde_json::{Map, Value};
use std::path::Path;

/// Parses a .gltf or .glb file; `path` names it in errors and locates side buffers.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let bad = |msg: String| Error::input(path, format!("malformed glTF: {msg}"));
    if let Some(declared) = glb_length(bytes) {
        if declared > bytes.len() {
            return Err(bad(format!(
                "truncated GLB: its header says {declared} bytes, the file has {}",
                bytes.len()
            )));
        }
    }
    let file = read_document(bytes, path).map_err(bad)?;
    let buffers = load_buffers(&file, path)?;
    let doc = &file.document;
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            // No scene: every node that is nobody's child.
            let children: Vec<usize> = doc.nodes().flat_map(|n| n.children().map(|c| c.index())).collect();
            doc.nodes().filter(|n| !children.contains(&n.index())).collect()
        }
    };
    let mut out = Builder::default();
    let mut stack: Vec<(gltf::Node, Mat4, usize)> =
        roots.into_iter().map(|n| (n, Mat4::IDENTITY, 0)).collect();
    // glTF's nodes form trees: a node reached twice (two parents, a cycle, or listed twice)
    // is refused, so the walk is linear in the file however its nodes are wired.
    let mut seen = vec![false; doc.nodes().len()];
    while let Some((node, parent, depth)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(bad(format!(
                "node {} is reached twice (glTF nodes form trees: one parent each)",
                node.index()
            )));
        }
        if depth > 256 {
            return Err(bad("the node hierarchy is deeper than 256".into()));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                out.primitive(&prim, world, &buffers)
                    .map_err(|e| bad(format!("mesh {} primitive {}: {e}", mesh.index(), prim.index())))?;
            }
        }
        stack.extend(node.children().map(|c| (c, world, depth + 1)));
    }
    if out.skipped > 0 {
        log::warn!("{}: {} point or line primitives skipped", path.display(), out.skipped);
    }
    out.finish().into_mesh(path)
}

/// Extensions that change what the geometry is: a file that requires one cannot be read
/// without decoding it.
const GEOMETRY_EXTENSIONS: [&str; 4] = [
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
    "KHR_mesh_quantization",
    "EXT_mesh_gpu_instancing",
];

/// The GLB header's and chunks' lengths against the file (the gltf crate subtracts the
/// header's size from the declared length unchecked: found by `cargo fuzz`, FUZZING.md).
fn check_glb_lengths(bytes: &[u8]) -> std::result::Result<(), String> {
    let word =
        |at: usize| bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    let declared = word(8).ok_or("the GLB header is cut short")?;
    if declared < 20 || declared > bytes.len() {
        return Err(format!("the GLB header declares {declared} bytes; the file has {}", bytes.len()));
    }
    let mut at = 12;
    while at + 8 <= declared {
        let chunk = word(at).ok_or("a GLB chunk header is cut short")?;
        if chunk > declared - at - 8 {
            return Err(format!("a GLB chunk declares {chunk} bytes beyond the file's end"));
        }
        at += 8 + chunk;
    }
    Ok(())
}

/// The document with what lightwarp does not read taken out first (see [`strip_unused`]),
/// then checked strictly by the `gltf` crate; what was taken out is said once.
fn read_document(bytes: &[u8], path: &Path) -> std::result::Result<gltf::Gltf, String> {
    let (json, blob) = if bytes.starts_with(b"glTF") {
        check_glb_lengths(bytes)?;
        let glb = gltf::Glb::from_slice(bytes).map_err(|e| e.to_string())?;
        (glb.json.into_owned(), glb.bin.map(|b| b.into_owned()))
    } else {
        (bytes.to_vec(), None)
    };
    let mut value: Value = serde_json::from_slice(&json).map_err(|e| e.to_string())?;
    let ignored = strip_unused(&mut value)?;
    if !ignored.is_empty() {
        log::warn!("{}: ignored what lightwarp does not use: {}", path.display(), ignored.join(", "));
    }
    let root: gltf::json::Root = serde_json::from_value(value).map_err(|e| e.to_string())?;
    let document = gltf::Document::from_json(root).map_err(|e| e.to_string())?;
    Ok(gltf::Gltf { document, blob })
}

/// Takes out of the JSON every part lightwarp does not read (cameras, animations, skins,
/// morph targets, textures, images, samplers, vertex attributes other than POSITION, NORMAL
/// and COLOR_0, material properties other than the base colour factor, extensions and
/// extras), so that a deviation there (a camera without its `type`, an extension the `gltf`
/// crate does not know) cannot make the file unreadable. Returns what was taken out. A file
/// that requires an extension which changes the geometry is refused.
fn strip_unused(root: &mut Value) -> std::result::Result<Vec<String>, String> {
    let obj = root.as_object_mut().ok_or("the JSON document is not an object")?;
    let names = |v: Option<Value>| -> Vec<String> {
        v.and_then(|v| v.as_array().cloned())
            .unwrap_or_default()
            .iter()
            .filter_map(|s| s.as_str().map(str::to_owned))
            .collect()
    };
    let required = names(obj.remove("extensionsRequired"));
    if let Some(ext) = required.iter().find(|e| GEOMETRY_EXTENSIONS.contains(&e.as_str())) {
        return Err(format!("the file requires the extension {ext}, which lightwarp does not decode"));
    }
    let mut ignored = Vec::new();
    let mut used = names(obj.remove("extensionsUsed"));
    used.extend(required);
    used.sort();
    used.dedup();
    for key in ["cameras", "animations", "skins", "textures", "images", "samplers"] {
        match obj.remove(key) {
            Some(Value::Array(a)) if !a.is_empty() => ignored.push(format!("{key} ({})", a.len())),
            _ => {}
        }
    }
    // The crate's validation indexes accessors by POSITION before checking the index.
    let accessors = obj.get("accessors").and_then(Value::as_array).map_or(0, Vec::len);
    for (m, mesh) in obj.get("meshes").and_then(Value::as_array).into_iter().flatten().enumerate() {
        for (p, prim) in mesh.get("primitives").and_then(Value::as_array).into_iter().flatten().enumerate() {
            let position = prim.get("attributes").and_then(|a| a.get("POSITION")).and_then(Value::as_u64);
            if position.is_some_and(|i| i as usize >= accessors) {
                return Err(format!(
                    "mesh {m} primitive {p}: POSITION is accessor {}, but the file has {accessors} accessors",
                    position.unwrap_or(0)
                ));
            }
        }
    }
    let mut attributes = std::collections::BTreeSet::new();
    let mut targets = false;
    for node in array_items(obj.get_mut("nodes")) {
        node.retain(|k, _| !matches!(k.as_str(), "camera" | "skin" | "weights"));
    }
    for mesh in array_items(obj.get_mut("meshes")) {
        mesh.remove("weights");
        for prim in array_items(mesh.get_mut("primitives")) {
            targets |= prim.remove("targets").is_some();
            if let Some(Value::Object(attrs)) = prim.get_mut("attributes") {
                attrs.retain(|name, _| {
                    let keep = matches!(name.as_str(), "POSITION" | "NORMAL" | "COLOR_0");
                    if !keep {
                        attributes.insert(name.clone());
                    }
                    keep
                });
            }
        }
    }
    let mut material_extras = false;
    for material in array_items(obj.get_mut("materials")) {
        let factor = material.get("pbrMetallicRoughness").and_then(|p| p.get("baseColorFactor")).cloned();
        let kept = usize::from(material.contains_key("name")) + usize::from(factor.is_some());
        material_extras |= material.len() > kept
            || material.get("pbrMetallicRoughness").and_then(Value::as_object).is_some_and(|p| p.len() > 1);
        material.retain(|k, _| k == "name");
        if let Some(f) = factor {
            material.insert("pbrMetallicRoughness".into(), json_object([("baseColorFactor", f)]));
        }
    }
    remove_everywhere(root, &["extensions", "extras"]);
    if targets {
        ignored.push("morph targets".into());
    }
    if !attributes.is_empty() {
        ignored.push(format!("vertex attributes {}", attributes.into_iter().collect::<Vec<_>>().join(" ")));
    }
    if material_extras {
        ignored.push("material properties other than the base colour".into());
    }
    if !used.is_empty() {
        ignored.push(format!("extensions {}", used.join(" ")));
    }
    Ok(ignored)
}

/// The objects in a JSON array (none when `v` is not an array).
fn array_items(v: Option<&mut Value>) -> impl Iterator<Item = &mut Map<String, Value>> {
    v.and_then(|v| v.as_array_mut()).into_iter().flatten().filter_map(|v| v.as_object_mut())
}

/// A JSON object of the given pairs.
fn json_object<const N: usize>(pairs: [(&str, Value); N]) -> Value {
    Value::Object(pairs.into_iter().map(|(k, v)| (k.to_owned(), v)).collect())
}

/// Removes `keys` from every object in the tree.
fn remove_everywhere(v: &mut Value, keys: &[&str]) {
    match v {
        Value::Object(o) => {
            o.retain(|k, _| !keys.contains(&k.as_str()));
            o.values_mut().for_each(|v| remove_everywhere(v, keys));
        }
        Value::Array(a) => a.iter_mut().for_each(|v| remove_everywhere(v, keys)),
        _ => {}
    }
}

/// The total length a GLB header declares (bytes 8..12, little-endian).
fn glb_length(bytes: &[u8]) -> Option<usize> {
    let len = bytes.strip_prefix(b"glTF")?.get(4..8)?;
    Some(u32::from_le_bytes(len.try_into().ok()?) as usize)
}

/// The bytes of every buffer: the GLB's binary chunk, a base64 data URI, or a file beside
/// the .gltf.
fn load_buffers(file: &gltf::Gltf, path: &Path) -> Result<Vec<Vec<u8>>> {
    let bad = |msg: String| Error::input(path, format!("malformed glTF: {msg}"));
    file.buffers()
        .map(|b| {
            let data = match b.source() {
                gltf::buffer::Source::Bin => file
                    .blob
                    .clone()
                    .ok_or_else(|| bad(format!("buffer {} needs the GLB binary chunk", b.index())))?,
                gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    let (_, payload) = uri
                        .split_once(";base64,")
                        .ok_or_else(|| bad(format!("buffer {}: a data URI that is not base64", b.index())))?;
                    base64::engine::general_purpose::STANDARD
                        .decode(payload)
                        .map_err(|e| bad(format!("buffer {}: bad base64 ({e})", b.index())))?
                }
                gltf::buffer::Source::Uri(uri) if uri.contains("://") => {
                    return Err(bad(format!(
                        "buffer {} is at '{uri}': lightwarp reads only files beside the glTF, the GLB chunk and data: URIs",
                        b.index()
                    )));
                }
                gltf::buffer::Source::Uri(uri) => {
                    let side = path.parent().unwrap_or(Path::new("")).join(percent_decode(uri));
                    crate::files::read(&side)?
                }
            };
            if data.len() < b.length() {
                return Err(bad(format!(
                    "buffer {} holds {} bytes but declares {} (truncated?)",
                    b.index(),
                    data.len(),
                    b.length()
                )));
            }
            Ok(data)
        })
        .collect()
}

/// `%20` and friends in a relative URI.
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex =
            bytes.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(std::str::from_utf8(h).ok()?, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(v)) => {
                out.push(v);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The merged mesh as primitives are added.
#[derive(Default)]
struct Builder {
    mesh: IndexedMesh,
    normals: Vec<Vec3>,
    colors: Vec<Vec3>,
    /// Some primitive came without normals (then all are computed).
    missing_normals: bool,
    any_color: bool,
    skipped: usize,
}

impl Builder {
    fn primitive(
        &mut self,
        prim: &gltf::Primitive,
        world: Mat4,
        buffers: &[Vec<u8>],
    ) -> std::result::Result<(), String> {
        if !matches!(prim.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            self.skipped += 1;
            return Ok(());
        }
        if prim.attributes().any(|(_, a)| a.count() == 0) {
            return Err("an accessor with no elements".into());
        }
        // Every accessor read is checked against its view and buffer first: the crate's
        // reader panics on a stride shorter than an element, for one.
        for (semantic, acc) in
            prim.attributes().map(|(s, a)| (Some(s), a)).chain(prim.indices().map(|a| (None, a)))
        {
            let name = semantic.as_ref().map_or("indices".to_string(), |s| format!("{s:?}"));
            check_kind(semantic.as_ref(), &acc)
                .and_then(|()| check_accessor(&acc, buffers))
                .map_err(|e| format!("{name} accessor {}: {e}", acc.index()))?;
        }
        let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let out_of_range = || "accessor data lies outside its buffer".to_string();
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or("no POSITION data")?
            .map(|p| world.transform_point3(p.into()))
            .collect();
        let count = positions.len();
        if positions.is_empty() {
            return Err(out_of_range());
        }
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        let normals: Option<Vec<Vec3>> = reader
            .read_normals()
            .map(|it| it.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero()).collect());
        let factor = prim.material().pbr_metallic_roughness().base_color_factor();
        let factor = Vec3::new(factor[0], factor[1], factor[2]);
        let has_material = prim.material().index().is_some();
        let colors: Option<Vec<Vec3>> =
            reader.read_colors(0).map(|it| it.into_rgb_f32().map(|c| Vec3::from(c) * factor).collect());
        let indices: Vec<u32> = match reader.read_indices() {
            Some(it) => it.into_u32().collect(),
            None => (0..count as u32).collect(),
        };
        if normals.as_ref().is_some_and(|n| n.len() != count)
            || colors.as_ref().is_some_and(|c| c.len() != count)
        {
            return Err(out_of_range());
        }
        let base = self.mesh.positions.len() as u32;
        // A mirroring transform turns the winding; keep faces counter-clockwise.
        let flip = world.determinant() < 0.0;
        for f in triangles(prim.mode(), &indices) {
            if f.iter().any(|&i| i as usize >= count) {
                return Err(format!("an index {} beyond its {count} vertices", f.iter().max().unwrap_or(&0)));
            }
            let f = f.map(|i| base + i);
            self.mesh.faces.push(if flip { [f[0], f[2], f[1]] } else { f });
        }
        self.missing_normals |= normals.is_none();
        self.normals.extend(normals.unwrap_or_else(|| vec![Vec3::ZERO; count]));
        self.any_color |= colors.is_some() || has_material;
        let uniform = if has_material { factor } else { Vec3::NAN };
        self.colors.extend(colors.unwrap_or_else(|| vec![uniform; count]));
        self.mesh.positions.extend(positions);
        Ok(())
    }

    fn finish(mut self) -> IndexedMesh {
        if !self.missing_normals && !self.mesh.positions.is_empty() {
            self.mesh.normals = Some(self.normals);
        }
        if self.any_color {
            self.mesh.colors = Some(self.colors);
        }
        self.mesh
    }
}

/// The element types glTF allows for what lightwarp reads (the crate's reader assumes them).
fn check_kind(semantic: Option<&gltf::Semantic>, acc: &gltf::Accessor) -> std::result::Result<(), String> {
    use gltf::accessor::{DataType as D, Dimensions as N};
    use gltf::Semantic as S;
    let (dims, types): (&[N], &[D]) = match semantic {
        Some(S::Positions | S::Normals) => (&[N::Vec3], &[D::F32]),
        Some(S::Colors(_)) => (&[N::Vec3, N::Vec4], &[D::F32, D::U8, D::U16]),
        Some(_) => return Ok(()),
        None => (&[N::Scalar], &[D::U8, D::U16, D::U32]),
    };
    if !dims.contains(&acc.dimensions()) || !types.contains(&acc.data_type()) {
        return Err(format!("{:?} of {:?} is not an allowed type here", acc.dimensions(), acc.data_type()));
    }
    Ok(())
}

/// Checks that every element of `acc` lies inside its buffer view and the view inside its
/// buffer, with a stride no shorter than an element (all in u64, so no count overflows).
fn check_accessor(acc: &gltf::Accessor, buffers: &[Vec<u8>]) -> std::result::Result<(), String> {
    if acc.sparse().is_some() {
        return Err("sparse accessors are not read by lightwarp".into());
    }
    let view = acc.view().ok_or("no buffer view (all-zero data)")?;
    let elem = acc.size() as u64;
    let stride = view.stride().map_or(elem, |s| s as u64);
    if stride < elem {
        return Err(format!("a stride of {stride} bytes for {elem}-byte elements"));
    }
    let count = acc.count() as u64;
    if count == 0 {
        return Err("no elements".into());
    }
    let end = (acc.offset() as u64)
        .checked_add((count - 1).checked_mul(stride).ok_or("too many elements")?)
        .and_then(|e| e.checked_add(elem));
    if end.is_none_or(|e| e > view.length() as u64) {
        return Err(format!("{count} elements overrun its {}-byte buffer view", view.length()));
    }
    let buffer = buffers.get(view.buffer().index()).map_or(0, |b| b.len() as u64);
    if view.offset() as u64 + view.length() as u64 > buffer {
        return Err(format!("buffer view {} lies outside its {buffer}-byte buffer", view.index()));
    }
    Ok(())
}

/// Triangles of a list, strip or fan (strips alternate their winding back).
fn triangles(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => {
            (2..idx.len())
                .map(|i| {
                    if i % 2 == 0 {
                        [idx[i - 2], idx[i - 1], idx[i]]
                    } else {
                        [idx[i - 1], idx[i - 2], idx[i]]
                    }
                })
                .collect()
        }
        Mode::TriangleFan => (2..idx.len()).map(|i| [idx[0], idx[i - 1], idx[i]]).collect(),
        _ => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}
