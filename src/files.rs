//! Reading inputs: only regular files (a FIFO would block forever, `/dev/zero` never ends, a
//! directory is no model), never larger than the memory budget, with errors that name the
//! file. Every reader of the crate opens its files here.

use crate::error::{Error, Result};
use std::path::Path;

/// Bytes one run may hold for a frame or a file: `LIGHTWARP_MEMORY_MIB`, else 8 GiB. A value
/// that is not a whole positive number of MiB is an error, not silently the default.
pub fn memory_budget() -> Result<u64> {
    match std::env::var("LIGHTWARP_MEMORY_MIB") {
        Err(_) => Ok(8192 << 20),
        Ok(v) => match v.trim().parse::<u64>() {
            Ok(mib) if (1..=1 << 30).contains(&mib) => Ok(mib << 20),
            _ => Err(Error::Invalid(format!(
                "LIGHTWARP_MEMORY_MIB '{v}': expected a whole number of MiB (1 to {})",
                1u64 << 30
            ))),
        },
    }
}

/// Checks that `bytes` for `what` of a `w` x `h` picture fit the memory budget.
pub fn check_budget((w, h): (u32, u32), bytes: u64, what: &str) -> Result<()> {
    let budget = memory_budget()?;
    if bytes > budget {
        return Err(Error::Invalid(format!(
            "--size {w}x{h} needs about {} MiB for {what}, more than the {} MiB budget \
             (set LIGHTWARP_MEMORY_MIB to change it)",
            bytes >> 20,
            budget >> 20
        )));
    }
    Ok(())
}

/// Checks that `path` is a regular file (following links) and returns its length.
pub fn check_regular(path: &Path) -> Result<u64> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::input(path, "is a directory, not a file"));
    }
    if !meta.is_file() {
        return Err(Error::input(path, "is not a regular file (a device, FIFO or socket)"));
    }
    Ok(meta.len())
}

/// The whole of a regular file, refused when it is larger than the memory budget.
pub fn read(path: &Path) -> Result<Vec<u8>> {
    let len = check_regular(path)?;
    let budget = memory_budget()?;
    if len > budget {
        return Err(Error::input(
            path,
            format!("{} MiB is more than the {} MiB budget (LIGHTWARP_MEMORY_MIB)", len >> 20, budget >> 20),
        ));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// A regular file as text.
pub fn read_text(path: &Path) -> Result<String> {
    String::from_utf8(read(path)?).map_err(|_| Error::input(path, "is not UTF-8 text"))
}

/// A regular file opened for a streaming reader.
pub fn open(path: &Path) -> Result<std::fs::File> {
    check_regular(path)?;
    std::fs::File::open(path).map_err(|e| Error::io(path, e))
}

/// The largest picture side lightwarp reads (twice the largest texture side of common GPUs;
/// a header declaring more is a broken or hostile file).
pub const MAX_PICTURE_SIDE: u64 = 32768;

/// Checks a size a file's header declares, before anything is allocated for it: each side
/// at most [`MAX_PICTURE_SIDE`], and `bytes_per_pixel` times its area within the budget.
pub fn check_declared_size(path: &Path, (w, h): (u64, u64), bytes_per_pixel: u64) -> Result<()> {
    if w == 0 || h == 0 || w > MAX_PICTURE_SIDE || h > MAX_PICTURE_SIDE {
        return Err(Error::input(
            path,
            format!("its header declares {w}x{h} pixels (each side must be 1 to {MAX_PICTURE_SIDE})"),
        ));
    }
    let budget = memory_budget()?;
    let bytes = w * h * bytes_per_pixel;
    if bytes > budget {
        return Err(Error::input(
            path,
            format!(
                "its {w}x{h} pixels need {} MiB, more than the {} MiB budget (LIGHTWARP_MEMORY_MIB)",
                bytes >> 20,
                budget >> 20
            ),
        ));
    }
    Ok(())
}

/// The size an OpenEXR file's first layer declares, checked like any header (16 bytes a
/// pixel: four f32 channels) before the file is decoded.
pub fn check_exr(path: &Path) -> Result<()> {
    open(path)?;
    let meta = exr::meta::MetaData::read_from_file(path, false)
        .map_err(|e| Error::input(path, format!("not a readable OpenEXR file: {e}")))?;
    let header = meta.headers.first().ok_or_else(|| Error::input(path, "an OpenEXR file without layers"))?;
    let size = header.layer_size;
    let channels = header.channels.list.len().max(1) as u64;
    check_declared_size(path, (size.0 as u64, size.1 as u64), 16 * channels)?;
    if matches!(
        header.compression,
        exr::compression::Compression::DWAA(_) | exr::compression::Compression::DWAB(_)
    ) {
        // A block holds at most 256 lines (DWAB) of four-byte samples.
        check_dwa_chunks(path, size.0 as u64 * 256 * channels * 4)?;
    }
    Ok(())
}

/// The counts and sizes each DWA chunk declares (11 little-endian u64 before its sections)
/// must fit the block they encode: the exr crate's decoder reserves them unchecked, and a
/// crafted count of 2^60 aborted the process (found by tests/fuzz.rs).
fn check_dwa_chunks(path: &Path, block_bytes: u64) -> Result<()> {
    let bad = |e: exr::error::Error| Error::input(path, format!("not a readable OpenEXR file: {e}"));
    let reader = exr::block::read(std::io::BufReader::new(open(path)?), false).map_err(bad)?;
    for chunk in reader.all_chunks(false).map_err(bad)? {
        let bytes = match chunk.map_err(bad)?.compressed_block {
            exr::block::chunk::CompressedBlock::ScanLine(b) => b.compressed_pixels_le,
            exr::block::chunk::CompressedBlock::Tile(b) => b.compressed_pixels_le,
            _ => continue,
        };
        // version, then nine sizes and counts, then the AC compression.
        let counter = |k: usize| {
            bytes.get(8 * k..8 * k + 8).map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
        };
        for k in 1..=9 {
            if let Some(n) = counter(k).filter(|&n| n > block_bytes) {
                return Err(Error::input(
                    path,
                    format!("a DWA chunk declares a section of {n} bytes or values, more than its block holds ({block_bytes})"),
                ));
            }
        }
    }
    Ok(())
}

/// Decoder limits for the image crate from the same rules: it checks a header's size
/// against them before allocating.
pub fn image_limits() -> Result<image::Limits> {
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_PICTURE_SIDE as u32);
    limits.max_image_height = Some(MAX_PICTURE_SIDE as u32);
    limits.max_alloc = Some(memory_budget()?);
    Ok(limits)
}
