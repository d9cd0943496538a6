//! Rust structs that mirror WGSL structs byte for byte (uniform blocks). Each one has a
//! compile-time size assertion beside it, and tests/uniforms.rs checks that size against
//! the shader's own layout (naga's), so a field added on one side only fails the build or
//! the tests instead of shifting every field after it.

/// One mirrored struct.
#[derive(Clone, Copy, Debug)]
pub struct Mirror {
    /// The shader file's name.
    pub file: &'static str,
    /// Its WGSL source.
    pub source: &'static str,
    /// The WGSL struct's name.
    pub wgsl: &'static str,
    /// The Rust struct's size in bytes.
    pub size: usize,
}

/// Every mirrored struct of the crate.
pub fn all() -> Vec<Mirror> {
    vec![
        crate::analysis::MIRROR,
        crate::analysis::gpu::STEP_MIRROR,
        crate::analysis::gpu::PAIR_MIRROR,
        crate::gbuffer::MIRROR,
        crate::occlusion::gpu::MIRROR,
        crate::shading::gpu::MIRROR,
        crate::stylize::contrast::gpu::MIRROR,
        crate::stylize::quantize::MIRROR,
        crate::view::shaded::gpu::MIRROR,
    ]
}

/// `mirrors_wgsl!(NAME, RustType, SIZE, "WgslStruct", "file.wgsl", SOURCE)`: asserts at
/// compile time that `RustType` is `SIZE` bytes, and declares `pub const NAME: Mirror` so
/// that tests/uniforms.rs checks `SIZE` against the shader's own layout.
#[macro_export]
#[doc(hidden)]
macro_rules! mirrors_wgsl {
    ($name:ident, $t:ty, $size:expr, $wgsl:literal, $file:literal, $source:expr) => {
        const _: () =
            assert!(std::mem::size_of::<$t>() == $size, "a uniform struct no longer matches its WGSL twin");

        #[doc = concat!("`", stringify!($t), "` mirrors `", $wgsl, "` of ", $file, ".")]
        pub const $name: $crate::gpu::mirror::Mirror =
            $crate::gpu::mirror::Mirror { file: $file, source: $source, wgsl: $wgsl, size: $size };
    };
}
