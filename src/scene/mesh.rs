//! Triangle meshes: what every loader in [`super::formats`] produces.
//!
//! Files split a vertex wherever one of its attributes changes (a flat-shaded cube has 24
//! vertices, a glTF splits at every UV seam), which would make each face its own patch for
//! subdivision and normals. So a file is read as an [`IndexedMesh`] (attributes per file
//! vertex) and [`IndexedMesh::into_mesh`] welds it: one vertex per position for
//! connectivity, the attributes kept per face corner, and the edges across which the file's
//! normals jump recorded as creases.

use crate::error::{Error, Result};
use glam::{DVec3, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// Vertices closer than this fraction of the bounding box's diagonal are one vertex. Far
/// below a pixel at any export size (1e-5 of a 16384-pixel frame is 0.16 px) and far above
/// f32 rounding of the same point written twice or moved by the same node transform.
pub const WELD_TOLERANCE: f32 = 1e-5;

/// File normals of two faces at a shared vertex that differ by more than this angle
/// (degrees) mark the edge between them as a crease: the file drew it sharp.
pub const NORMAL_SPLIT_ANGLE: f32 = 1.0;

/// A welded triangle mesh: `positions` holds each point once, so faces that touch share
/// indices; per-corner attributes keep whatever the file split.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions, one per distinct point.
    pub positions: Vec<Vec3>,
    /// Triangles, counter-clockwise when seen from outside.
    pub faces: Vec<[u32; 3]>,
    /// Optional file normals, one per face corner (parallel to `faces`).
    pub normals: Option<Vec<[Vec3; 3]>>,
    /// Optional linear RGB base colours per face corner (parallel to `faces`); NaN where a
    /// part has no colour.
    pub colors: Option<Vec<[Vec3; 3]>>,
    /// Edges that are sharp whatever their angle (sorted `(low, high)` vertex pairs): where
    /// the file's normals jump, and the children of sharp edges after subdivision.
    pub creases: Vec<(u32, u32)>,
}

/// A mesh as files store it: attributes per vertex, vertices split wherever an attribute
/// changes. Loaders fill it; [`IndexedMesh::into_mesh`] checks and welds it.
#[derive(Clone, Debug, Default)]
pub struct IndexedMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles indexing `positions`.
    pub faces: Vec<[u32; 3]>,
    /// Optional per-vertex normals.
    pub normals: Option<Vec<Vec3>>,
    /// Optional per-vertex linear RGB colours (NaN: no colour).
    pub colors: Option<Vec<Vec3>>,
}

impl IndexedMesh {
    /// Checks what the renderer relies on (finite coordinates, in-range indices, at least one
    /// face with an area; degenerate faces are dropped, unusable normals recomputed), welds
    /// coincident vertices and numbers them in the order faces first use them, so the same
    /// surface saved in any format becomes the same mesh and renders to the same bits.
    pub fn into_mesh(self, path: &Path) -> Result<Mesh> {
        self.check(path)?;
        let corners = |attr: &Option<Vec<Vec3>>| {
            attr.as_ref().map(|a| self.faces.iter().map(|f| f.map(|i| a[i as usize])).collect())
        };
        let normals: Option<Vec<[Vec3; 3]>> =
            corners(&self.normals).filter(|n: &Vec<[Vec3; 3]>| n.iter().flatten().all(|v| usable_normal(*v)));
        let colors = corners(&self.colors).map(|c: Vec<[Vec3; 3]>| {
            // Parts without a colour (NaN) stay NaN; out-of-range values are clamped.
            c.into_iter()
                .map(|f| f.map(|c| if c.is_finite() { c.clamp(Vec3::ZERO, Vec3::ONE) } else { c }))
                .collect()
        });
        let weld = weld_map(&self.positions);
        let faces: Vec<[u32; 3]> = self.faces.iter().map(|f| f.map(|i| weld[i as usize])).collect();
        let mut mesh = Mesh { positions: self.positions, faces, normals, colors, creases: Vec::new() };
        mesh.drop_degenerate_faces();
        if mesh.faces.is_empty() {
            return Err(Error::input(path, "every face is degenerate (zero area)"));
        }
        mesh.renumber_by_first_use();
        mesh.creases = mesh.normal_creases();
        Ok(mesh)
    }

    fn check(&self, path: &Path) -> Result<()> {
        if self.faces.is_empty() {
            return Err(Error::input(path, "the mesh has no faces"));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::input(path, format!("vertex {} has a NaN or infinite coordinate", i + 1)));
        }
        let n = self.positions.len() as u32;
        if let Some(f) = self.faces.iter().find(|f| f.iter().any(|&i| i >= n)) {
            let i = *f.iter().max().unwrap_or(&0);
            // Readers map negative indices to u32::MAX.
            let what = if i == u32::MAX {
                "a face has a negative vertex index".to_string()
            } else {
                format!("a face references vertex {} of {n}", i as u64 + 1)
            };
            return Err(Error::input(path, what));
        }
        Ok(())
    }
}

fn usable_normal(n: Vec3) -> bool {
    n.is_finite() && n.length_squared() > 0.0
}

/// For every vertex, the first earlier vertex within the weld tolerance (or itself).
/// Representatives are hashed into cells twice the tolerance wide, chained through `next`;
/// a match lies in the point's own cell or, per axis, the neighbour on its nearer side, so
/// eight cells are searched.
fn weld_map(positions: &[Vec3]) -> Vec<u32> {
    let (lo, hi) =
        positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
    // In f64: the diagonal of a model 1e20 units wide overflows f32's squares.
    let tol = WELD_TOLERANCE * (hi.as_dvec3() - lo.as_dvec3()).length() as f32;
    if tol.is_nan() || tol <= 0.0 {
        return (0..positions.len() as u32).collect();
    }
    let mut head: HashMap<glam::IVec3, u32, CellHash> = HashMap::default();
    head.reserve(positions.len());
    let mut next = vec![u32::MAX; positions.len()];
    let mut map = Vec::with_capacity(positions.len());
    for (i, &p) in positions.iter().enumerate() {
        let q = (p - lo) / (2.0 * tol);
        let cell = q.floor().as_ivec3();
        // -1 or +1 per axis: the neighbour on the side of the cell that p is nearer to.
        let side = (q - q.floor()).cmpge(Vec3::splat(0.5));
        let side = glam::IVec3::select(side, glam::IVec3::ONE, glam::IVec3::NEG_ONE);
        let mut found = u32::MAX;
        for k in 0..8 {
            let pick = glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0);
            let mut j = head.get(&(cell + glam::IVec3::select(pick, side, glam::IVec3::ZERO))).copied();
            while let Some(r) = j.filter(|&r| r != u32::MAX) {
                if r < found && positions[r as usize].distance(p) <= tol {
                    found = r;
                }
                j = Some(next[r as usize]);
            }
        }
        if found == u32::MAX {
            found = i as u32;
            next[i] = head.insert(cell, found).unwrap_or(u32::MAX);
        }
        map.push(found);
    }
    map
}

/// A multiplicative hash for cell coordinates: the default SipHash costs more than the
/// whole PLY parse.
#[derive(Default, Clone, Copy)]
struct CellHasher(u64);

impl std::hash::Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        bytes.iter().for_each(|&b| self.write_u64(b as u64));
    }

    fn write_i32(&mut self, v: i32) {
        self.write_u64(v as u32 as u64);
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

type CellHash = std::hash::BuildHasherDefault<CellHasher>;

impl Mesh {
    /// Loads a mesh file, its format chosen by extension (.obj, .ply, .off, .gltf, .glb)
    /// and checked against its content.
    pub fn load(path: &Path) -> Result<Mesh> {
        super::formats::load(path)
    }

    /// A mesh from arrays (as numpy pipelines hold them): positions, triangles indexing them,
    /// and optional per-vertex normals and linear RGB colours; checked and welded like a
    /// file ([`IndexedMesh::into_mesh`]).
    pub fn from_arrays(
        positions: Vec<Vec3>,
        faces: Vec<[u32; 3]>,
        normals: Option<Vec<Vec3>>,
        colors: Option<Vec<Vec3>>,
    ) -> Result<Mesh> {
        let source = Path::new("<mesh from arrays>");
        for (name, len) in
            [("normals", normals.as_ref().map(Vec::len)), ("colors", colors.as_ref().map(Vec::len))]
        {
            if len.is_some_and(|n| n != positions.len()) {
                let n = len.unwrap_or(0);
                return Err(Error::input(source, format!("{n} {name} for {} positions", positions.len())));
            }
        }
        IndexedMesh { positions, faces, normals, colors }.into_mesh(source)
    }

    /// Parses OBJ text; `path` only names the source in errors.
    pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<Mesh> {
        super::formats::obj::parse(bytes, path)
    }

    /// Drops faces that welding collapsed or that have no area, with their attributes.
    fn drop_degenerate_faces(&mut self) {
        let keep: Vec<bool> =
            self.faces.iter().map(|f| face_normal(&self.positions, f).length_squared() > 0.0).collect();
        let mut k = keep.iter();
        self.faces.retain(|_| *k.next().expect("one flag a face"));
        for attr in [&mut self.normals, &mut self.colors].into_iter().flatten() {
            let mut k = keep.iter();
            attr.retain(|_| *k.next().expect("one flag a face"));
        }
    }

    /// Puts vertices in the order faces first use them and drops unused ones (OBJ readers
    /// already work this way, so every format ends in the same numbering).
    fn renumber_by_first_use(&mut self) {
        let mut new_index = vec![u32::MAX; self.positions.len()];
        let mut order = Vec::with_capacity(self.positions.len());
        for i in self.faces.iter_mut().flatten() {
            if new_index[*i as usize] == u32::MAX {
                new_index[*i as usize] = order.len() as u32;
                order.push(*i as usize);
            }
            *i = new_index[*i as usize];
        }
        self.positions = order.iter().map(|&i| self.positions[i]).collect();
    }

    /// Edges across which the file's normals differ at either end: creases the file drew.
    fn normal_creases(&self) -> Vec<(u32, u32)> {
        let Some(normals) = &self.normals else { return Vec::new() };
        let cos_limit = NORMAL_SPLIT_ANGLE.to_radians().cos();
        let same = |a: Vec3, b: Vec3| a.normalize().dot(b.normalize()) >= cos_limit;
        let creases: Vec<(u32, u32)> = self
            .edges()
            .iter()
            .filter(|(_, faces)| faces.len() == 2)
            .filter(|((a, b), faces)| {
                let at = |v: u32, s: &EdgeSide| normals[s.face as usize][s.corner_of(v, &self.faces)];
                ![*a, *b].iter().all(|&v| same(at(v, &faces[0]), at(v, &faces[1])))
            })
            .map(|(e, _)| e)
            .collect();
        creases
    }

    /// Every edge with the faces along it, in `(low, high)` vertex order.
    pub fn edges(&self) -> Edges {
        Edges::of(&self.faces, self.positions.len())
    }

    /// Whether `(a, b)` (either order) is among the recorded creases.
    pub fn is_crease(&self, a: u32, b: u32) -> bool {
        self.creases.binary_search(&(a.min(b), a.max(b))).is_ok()
    }

    /// The positions that some face uses (stray vertices do not count for framing).
    pub fn referenced_positions(&self) -> Vec<Vec3> {
        let mut used = vec![false; self.positions.len()];
        self.faces.iter().flatten().for_each(|&i| used[i as usize] = true);
        self.positions.iter().zip(used).filter_map(|(p, u)| u.then_some(*p)).collect()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.faces.len()
    }

    /// The mesh moved by [`Placement::of`] its used points, and the placement.
    pub fn placed(&self) -> (Mesh, Placement) {
        self.clone().into_placed()
    }

    /// [`Mesh::placed`], moving this mesh instead of copying it (a large mesh is hundreds
    /// of megabytes).
    pub fn into_placed(mut self) -> (Mesh, Placement) {
        let placement = Placement::of(&self.referenced_positions());
        self.positions.iter_mut().for_each(|p| *p = placement.point(*p));
        (self, placement)
    }
}

/// How a mesh is moved before it is framed: recentred on its bounding box and scaled by a
/// power of two to a size between 1/2 and 1, in f64. In f32 the squares and cross products
/// of a model 1e20 units wide overflow, one 1e-10 wide underflows the camera's tests, and one
/// far from the origin loses its depth range; moved, every model frames like one of unit size.
/// A power of two keeps lengths exact when they are scaled back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// The model point that goes to the origin.
    pub center: DVec3,
    /// Model lengths are divided by 2^exponent.
    pub exponent: i32,
}

impl Placement {
    /// No move at all.
    pub const IDENTITY: Placement = Placement { center: DVec3::ZERO, exponent: 0 };

    /// The placement that brings `points` to the origin at a size near 1.
    pub fn of(points: &[Vec3]) -> Placement {
        let (lo, hi) = points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
            (a.min(p.as_dvec3()), b.max(p.as_dvec3()))
        });
        let size = (hi - lo).max_element();
        if !(size.is_finite() && size > 0.0) {
            return Placement { center: if lo.is_finite() { lo } else { DVec3::ZERO }, exponent: 0 };
        }
        Placement { center: (lo + hi) * 0.5, exponent: size.log2().ceil() as i32 }
    }

    /// A model point, moved.
    pub fn point(&self, p: Vec3) -> Vec3 {
        ((p.as_dvec3() - self.center) * 2f64.powi(-self.exponent)).as_vec3()
    }

    /// A model length, moved.
    pub fn length(&self, l: f32) -> f32 {
        (l as f64 * 2f64.powi(-self.exponent)) as f32
    }

    /// A moved length in model units again.
    pub fn model_length(&self, l: f32) -> f32 {
        (l as f64 * 2f64.powi(self.exponent)) as f32
    }
}

/// The faces along one edge: two on a manifold edge, so they live inline.
pub type EdgeSides = smallvec::SmallVec<[EdgeSide; 2]>;

/// Every edge of a mesh, sorted by its `(low, high)` vertex pair, with the faces along it.
/// Built by bucketing each face edge under its lower vertex (no hashing: 3.3M triangles in
/// a fraction of a second, where a hash map of edges took seconds).
pub struct Edges {
    /// The sorted `(low, high)` vertex pairs.
    pub keys: Vec<(u32, u32)>,
    /// The faces' sides along each edge, in face order.
    pub sides: Vec<EdgeSides>,
    /// For face `f`'s edge `k` (corner `k` to corner `k + 1`), at `3 f + k`: its edge index.
    pub index: Vec<u32>,
}

impl Edges {
    /// The edges of `faces` over `vertices` vertices.
    pub fn of(faces: &[[u32; 3]], vertices: usize) -> Edges {
        let ends = |h: usize| {
            let f = faces[h / 3];
            let (a, b) = (f[h % 3], f[(h + 1) % 3]);
            (a.min(b), a.max(b))
        };
        let mut start = vec![0u32; vertices + 1];
        (0..faces.len() * 3).for_each(|h| start[ends(h).0 as usize + 1] += 1);
        (0..vertices).for_each(|v| start[v + 1] += start[v]);
        // (high end, face edge) in buckets by the low end.
        let mut bucket = vec![(0u32, 0u32); faces.len() * 3];
        let mut fill = start.clone();
        for h in 0..faces.len() * 3 {
            let (lo, hi) = ends(h);
            bucket[fill[lo as usize] as usize] = (hi, h as u32);
            fill[lo as usize] += 1;
        }
        let mut edges = Edges { keys: Vec::new(), sides: Vec::new(), index: vec![0; faces.len() * 3] };
        for lo in 0..vertices {
            let run = &mut bucket[start[lo] as usize..start[lo + 1] as usize];
            run.sort_unstable();
            for group in run.chunk_by(|x, y| x.0 == y.0) {
                let id = edges.keys.len() as u32;
                edges.keys.push((lo as u32, group[0].0));
                let side = |&(_, h): &(u32, u32)| EdgeSide { face: h / 3, edge: (h % 3) as u8 };
                edges.sides.push(group.iter().map(side).collect());
                group.iter().for_each(|&(_, h)| edges.index[h as usize] = id);
            }
        }
        edges
    }

    /// Each edge's key and sides, in key order.
    pub fn iter(&self) -> impl Iterator<Item = ((u32, u32), &EdgeSides)> {
        self.keys.iter().copied().zip(&self.sides)
    }
}

/// One face's side of an edge: the face, and which of its edges (corner `edge` to corner
/// `edge + 1`) it is.
#[derive(Clone, Copy, Debug)]
pub struct EdgeSide {
    /// The face index.
    pub face: u32,
    /// The edge within the face, from corner `edge` to corner `(edge + 1) % 3`.
    pub edge: u8,
}

impl EdgeSide {
    /// The corner (0..3) of this face at vertex `v`, one of the edge's two ends.
    pub fn corner_of(&self, v: u32, faces: &[[u32; 3]]) -> usize {
        let k = self.edge as usize;
        if faces[self.face as usize][k] == v {
            k
        } else {
            (k + 1) % 3
        }
    }

    /// The vertex of the face opposite the edge.
    pub fn opposite(&self, faces: &[[u32; 3]]) -> u32 {
        faces[self.face as usize][(self.edge as usize + 2) % 3]
    }
}

/// Area-weighted (unnormalised, twice the area) normal of a face.
pub fn face_normal(positions: &[Vec3], f: &[u32; 3]) -> Vec3 {
    let [a, b, c] = f.map(|i| positions[i as usize]);
    (b - a).cross(c - a)
}
