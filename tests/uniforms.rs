//! Every Rust struct that mirrors a WGSL struct has the size the shader's layout gives it
//! (naga computes WGSL's alignment and padding rules), so the compile-time assertions
//! beside the structs state the truth.

#[test]
fn every_mirrored_struct_has_its_wgsl_size() {
    let mirrors = lightwarp::gpu::mirror::all();
    assert!(mirrors.len() >= 6, "the uniform blocks of every pass are listed");
    for m in mirrors {
        // Each shader is checked as its pass compiles it: analysis shaders after their
        // shared header.
        let module = naga::front::wgsl::parse_str(m.source).unwrap_or_else(|e| panic!("{}: {e}", m.file));
        let span = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(m.wgsl))
            .map(|(_, t)| t.inner.size(module.to_ctx()))
            .unwrap_or_else(|| panic!("{}: no struct {}", m.file, m.wgsl));
        assert_eq!(
            span as usize, m.size,
            "{}: struct {} is {span} bytes in WGSL, {} in Rust",
            m.file, m.wgsl, m.size
        );
    }
}

#[test]
fn every_image_pass_uses_the_declared_workgroup() {
    use lightwarp::gpu::compute::{WORKGROUP, WORKGROUP_1D};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        for line in text.lines().filter(|l| l.contains("@workgroup_size")) {
            let ok = line.contains(&format!("@workgroup_size({WORKGROUP}, {WORKGROUP})"))
                || line.contains(&format!("@workgroup_size({WORKGROUP_1D})"));
            assert!(ok, "{}: {line}", path.display());
            seen += 1;
        }
    }
    assert!(seen >= 9, "{seen} entry points");
}
