//! Wall times of mesh preparation: load (parse, weld, renumber), each level of Loop
//! subdivision and the smooth per-corner normals, on a mesh file (default: the committed
//! fandisk) subdivided to `levels` (default 4):
//! `cargo run --release --example scene_breakdown [MESH] [LEVELS]`.
use lightwarp::scene::{normals, subdivide, Mesh, NormalMode};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> lightwarp::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| "tests/data/fandisk.obj".into());
    let levels: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(4);
    let t = Instant::now();
    let mut mesh = Mesh::load(&path)?;
    println!("load {}: {} triangles, {:.1} ms", path.display(), mesh.faces.len(), ms(t));
    for level in 1..=levels {
        let t = Instant::now();
        mesh = subdivide::loop_once(&mesh, 60.0);
        println!("scene.subdivide level {level}: {} triangles, {:.1} ms", mesh.faces.len(), ms(t));
    }
    let t = Instant::now();
    let n = normals::corner_normals(&mesh, NormalMode::default());
    println!("scene.normals (smooth, split at creases): {} corners, {:.1} ms", n.len(), ms(t));
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
