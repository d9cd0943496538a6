//! **export**: PNG (8-bit sRGB with alpha) and float32 OpenEXR with named channels.
//! Every file is encoded in memory, written to a temporary file beside the target and
//! renamed over it, so a failure never leaves a half-written file behind.

use crate::analysis::Descriptor;
use crate::error::{Error, Result};
use crate::gbuffer::GBuffer;
use image::RgbaImage;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.lightwarp-tmp", std::process::id()))
}

/// Encodes an RGBA image as PNG and writes it.
pub fn write_png(path: &Path, img: &RgbaImage) -> Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .map_err(|e| Error::input(path, format!("PNG encoding failed: {e}")))?;
    write_atomic(path, &bytes)
}

/// Named float32 channels, each `width * height` values, row 0 at the top.
pub fn write_exr(path: &Path, width: u32, height: u32, channels: Vec<(&str, Vec<f32>)>) -> Result<()> {
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, SmallVec,
        WritableImage,
    };
    let list: Vec<AnyChannel<FlatSamples>> =
        channels.into_iter().map(|(name, v)| AnyChannel::new(name, FlatSamples::F32(v))).collect();
    let layer = Layer::new(
        (width as usize, height as usize),
        LayerAttributes::named("lightwarp"),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(list)),
    );
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| crate::Error::input(path, format!("EXR encoding failed: {e}")))?;
    write_atomic(path, bytes.get_ref())
}

/// The raw descriptor as EXR: depth, nx, ny, nz (view space, y up), coverage, ws, wc, ku,
/// kv, H (per image height, concave positive), and ux, uy: the direction of ku in image
/// axes, x right and y *down* like the rows of the picture.
pub fn write_raw(path: &Path, gb: &GBuffer, desc: &Descriptor) -> Result<()> {
    let n = gb.texels.len();
    let col = |f: &dyn Fn(usize) -> f32| (0..n).map(f).collect::<Vec<f32>>();
    let channels = vec![
        ("depth", col(&|i| gb.texels[i][3])),
        ("nx", col(&|i| gb.texels[i][0])),
        ("ny", col(&|i| gb.texels[i][1])),
        ("nz", col(&|i| gb.texels[i][2])),
        ("coverage", col(&|i| gb.covered(i) as u8 as f32)),
        ("ws", col(&|i| desc.ws(i))),
        ("wc", col(&|i| desc.wc(i))),
        ("ku", col(&|i| desc.ku(i))),
        ("kv", col(&|i| desc.kv(i))),
        ("ux", col(&|i| desc.u(i).x)),
        ("uy", col(&|i| -desc.u(i).y)),
        ("H", col(&|i| desc.mean(i))),
    ];
    write_exr(path, gb.width, gb.height, channels)
}
