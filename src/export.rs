//! **export**: PNG (8-bit sRGB with alpha) and float32 OpenEXR with named channels.
//! Every file is written to a temporary file beside the target and renamed over it, so a
//! failure never leaves a half-written file behind. A picture's PNG is encoded while it is
//! written ([`FileData::Png`]), so no encoded copy of a print-size picture is held.

use crate::analysis::Descriptor;
use crate::error::{Error, Result};
use crate::gbuffer::GBuffer;
use image::RgbaImage;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a file holds before it is written.
#[derive(Debug)]
pub enum FileData {
    /// Bytes made in memory.
    Bytes(Vec<u8>),
    /// A picture, encoded as PNG into the file as it is written.
    Png(RgbaImage),
    /// Already written beside the target (a print-size raw EXR, band by band), moved into
    /// place with the others.
    Written(TempFile),
}

/// A file written beside its target ahead of [`write_files`], removed unless it is moved
/// into place.
#[derive(Debug)]
pub struct TempFile(PathBuf);

impl TempFile {
    /// Writes a temporary file beside `target` through `write`; on failure nothing is left.
    pub fn write(
        target: &Path,
        write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<()>,
    ) -> Result<TempFile> {
        check_replaceable(target)?;
        let temp = TempFile(temp_path(target));
        PENDING.lock().unwrap_or_else(|p| p.into_inner()).push(temp.0.clone());
        let cannot = |e: std::io::Error| Error::input(target, format!("cannot be written there ({e})"));
        let mut out = std::io::BufWriter::new(std::fs::File::create(&temp.0).map_err(cannot)?);
        write(&mut out)?;
        out.into_inner().map_err(|e| cannot(e.into_error()))?.sync_all().map_err(cannot)?;
        Ok(temp)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        // Gone already once moved into place.
        let _ = std::fs::remove_file(&self.0);
        PENDING.lock().unwrap_or_else(|p| p.into_inner()).retain(|p| p != &self.0);
    }
}

impl From<Vec<u8>> for FileData {
    fn from(bytes: Vec<u8>) -> Self {
        FileData::Bytes(bytes)
    }
}

impl FileData {
    /// Writes the content to `out`; a PNG's encoder errors come back as I/O errors.
    fn write_to(&self, out: &mut impl Write) -> std::io::Result<()> {
        match self {
            FileData::Bytes(b) => out.write_all(b),
            FileData::Png(img) => write_png(out, img).map_err(|e| match e {
                png::EncodingError::IoError(e) => e,
                other => std::io::Error::other(format!("PNG encoding failed: {other}")),
            }),
            FileData::Written(_) => Ok(()),
        }
    }
}

/// Encodes `img` as PNG into `out`, 1 MiB of rows at a time, in IDAT chunks of 1 MiB (the
/// same settings as [`encode_png`]).
fn write_png(out: &mut impl Write, img: &RgbaImage) -> std::result::Result<(), png::EncodingError> {
    let mut enc = png::Encoder::new(out, img.width(), img.height());
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Balanced);
    enc.set_filter(png::Filter::Adaptive);
    let mut writer = enc.write_header()?;
    let mut stream = writer.stream_writer_with_size(1 << 20)?;
    for rows in img.as_raw().chunks(1 << 20) {
        stream.write_all(rows)?;
    }
    stream.finish()?;
    writer.finish()
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_files(&[(path, bytes.to_vec().into())])
}

/// Refuses an output path that exists and is not a regular file (a directory, device or
/// FIFO): lightwarp replaces files, nothing else.
pub fn check_replaceable(path: &Path) -> Result<()> {
    if path.exists() && !path.is_file() {
        return Err(Error::input(
            path,
            "exists and is not a regular file (a directory, device or FIFO): refusing to replace it",
        ));
    }
    Ok(())
}

/// Writes several files as one outcome: every file goes to a temporary file beside its
/// target first; only when all are written are they moved into place, each old file kept
/// aside until every move has worked, so a failure at any point leaves the targets as they
/// were and nothing else behind.
pub fn write_files(files: &[(&Path, FileData)]) -> Result<()> {
    let _writing = WRITING.lock().unwrap_or_else(|p| p.into_inner());
    let temps: Vec<PathBuf> = files
        .iter()
        .map(|(p, data)| match data {
            FileData::Written(t) => t.0.clone(),
            _ => temp_path(p),
        })
        .collect();
    let backups: Vec<PathBuf> = files.iter().map(|(p, _)| temp_path(p)).collect();
    let _pending = Pending::register(&temps);
    let cleanup = || temps.iter().for_each(|t| drop(std::fs::remove_file(t)));
    let cannot =
        |path: &Path, e: std::io::Error| Error::input(path, format!("cannot be written there ({e})"));
    for (path, _) in files {
        check_replaceable(path)?;
    }
    for ((path, data), tmp) in
        files.iter().zip(&temps).filter(|((_, d), _)| !matches!(d, FileData::Written(_)))
    {
        let written = std::fs::File::create(tmp).and_then(|f| {
            let mut out = std::io::BufWriter::new(f);
            data.write_to(&mut out)?;
            out.into_inner().map_err(|e| e.into_error())?.sync_all()
        });
        if let Err(e) = written {
            cleanup();
            return Err(cannot(path, e));
        }
    }
    // Moved so far: (target, whether an old file was set aside).
    let mut moved: Vec<(&Path, &PathBuf, bool)> = Vec::new();
    let undo = |moved: &[(&Path, &PathBuf, bool)]| {
        for (path, backup, had_old) in moved.iter().rev() {
            let _ = std::fs::remove_file(path);
            if *had_old {
                let _ = std::fs::rename(backup, path);
            }
        }
    };
    for (((path, _), tmp), backup) in files.iter().zip(&temps).zip(&backups) {
        let had_old = path.exists();
        let step = (if had_old { std::fs::rename(path, backup) } else { Ok(()) }).and_then(|()| {
            std::fs::rename(tmp, path).inspect_err(|_| {
                if had_old {
                    let _ = std::fs::rename(backup, path);
                }
            })
        });
        if let Err(e) = step {
            undo(&moved);
            cleanup();
            return Err(cannot(path, e));
        }
        moved.push((path, backup, had_old));
    }
    for (_, backup, had_old) in &moved {
        if *had_old {
            let _ = std::fs::remove_file(backup);
        }
    }
    Ok(())
}

/// Held while files are written and moved into place: [`stop`] waits for it, so a signal
/// stops a run between two commits, never inside one.
static WRITING: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Ends the process for a signal with exit `code`: waits (up to 10 s, for a disk that
/// hangs) until a write in progress has finished or undone itself, so every output is as
/// it was or wholly new, then removes any temporary file still pending.
pub fn stop(code: i32) -> ! {
    let start = std::time::Instant::now();
    let _held = loop {
        match WRITING.try_lock() {
            Ok(g) => break Some(g),
            Err(std::sync::TryLockError::Poisoned(p)) => break Some(p.into_inner()),
            Err(_) if start.elapsed() > std::time::Duration::from_secs(10) => break None,
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(5)),
        }
    };
    remove_pending();
    std::process::exit(code)
}

/// Temporary files being written right now, so an interrupt can remove them.
static PENDING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Registers temporary files for the duration of a write.
struct Pending(Vec<PathBuf>);

impl Pending {
    fn register(paths: &[PathBuf]) -> Pending {
        PENDING.lock().unwrap_or_else(|p| p.into_inner()).extend(paths.iter().cloned());
        Pending(paths.to_vec())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        PENDING.lock().unwrap_or_else(|p| p.into_inner()).retain(|p| !self.0.contains(p));
    }
}

/// Removes every temporary file still being written.
fn remove_pending() {
    for p in PENDING.lock().unwrap_or_else(|p| p.into_inner()).drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

/// A short temporary name beside `path` (an output name near the 255-byte limit still has
/// room), unique per process and file.
fn temp_path(path: &Path) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    path.with_file_name(format!(".{}-{n}.lightwarp-tmp", std::process::id()))
}

/// Encodes an RGBA image as PNG; `path` only names the target in errors.
pub fn encode_png(path: &Path, img: &RgbaImage) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    write_png(&mut bytes, img).map_err(|e| Error::input(path, format!("PNG encoding failed: {e}")))?;
    Ok(bytes)
}

/// Encodes frames of one size as an animated PNG (APNG) that loops forever, `fps` frames a
/// second. Viewers without APNG support show the first frame.
pub fn encode_apng(path: &Path, frames: &[RgbaImage], fps: u16) -> Result<Vec<u8>> {
    let fail = |e: png::EncodingError| Error::input(path, format!("APNG encoding failed: {e}"));
    let first = frames.first().ok_or_else(|| Error::input(path, "an animation needs frames"))?;
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, first.width(), first.height());
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames.len() as u32, 0).map_err(fail)?;
        enc.set_frame_delay(1, fps.max(1)).map_err(fail)?;
        let mut writer = enc.write_header().map_err(fail)?;
        for f in frames {
            writer.write_image_data(f.as_raw()).map_err(fail)?;
        }
        writer.finish().map_err(fail)?;
    }
    Ok(bytes)
}

/// Encodes named float32 channels, each `width * height` values, row 0 at the top.
pub fn encode_exr(path: &Path, width: u32, height: u32, channels: Vec<(&str, Vec<f32>)>) -> Result<Vec<u8>> {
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
    Ok(bytes.into_inner())
}

/// The raw EXR's channels, in the order [`raw_channels`] gives them: depth, nx, ny, nz
/// (view space, y up), coverage, ws, wc, ku, kv (per image height, concave positive), ux,
/// uy (the direction of ku in image axes, x right and y *down* like the picture's rows), H.
pub const RAW_CHANNELS: [&str; 12] =
    ["depth", "nx", "ny", "nz", "coverage", "ws", "wc", "ku", "kv", "ux", "uy", "H"];

/// The raw descriptor as EXR (the channels of [`RAW_CHANNELS`]).
pub fn encode_raw(path: &Path, gb: &GBuffer, desc: &Descriptor) -> Result<Vec<u8>> {
    encode_exr(path, gb.width, gb.height, raw_channels(gb, desc))
}

/// The raw EXR's channels by name ([`RAW_CHANNELS`]), rows downwards, one value a pixel.
pub fn raw_channels(gb: &GBuffer, desc: &Descriptor) -> Vec<(&'static str, Vec<f32>)> {
    let n = gb.texels.len();
    let col = |f: &dyn Fn(usize) -> f32| (0..n).map(f).collect::<Vec<f32>>();
    let values = [
        col(&|i| gb.texels[i][3]),
        col(&|i| gb.texels[i][0]),
        col(&|i| gb.texels[i][1]),
        col(&|i| gb.texels[i][2]),
        col(&|i| gb.covered(i) as u8 as f32),
        col(&|i| desc.ws(i)),
        col(&|i| desc.wc(i)),
        col(&|i| desc.ku(i)),
        col(&|i| desc.kv(i)),
        col(&|i| desc.u(i).x),
        col(&|i| -desc.u(i).y),
        col(&|i| desc.mean(i)),
    ];
    RAW_CHANNELS.into_iter().zip(values).collect()
}

/// Writes a float32 scanline EXR of `size` with the channels `names` to `out`, in
/// ZIP-compressed blocks of 16 rows, increasing y, taking its rows from `next`: each call
/// gives the next rows of every channel (in the order of `names`, a whole number of rows
/// each), so only a band of rows is ever held. `path` names the file in errors.
pub fn write_exr_bands(
    out: &mut (impl Write + std::io::Seek),
    path: &Path,
    (w, h): (u32, u32),
    names: &[&str],
    mut next: impl FnMut() -> Result<Vec<Vec<f32>>>,
) -> Result<()> {
    use exr::block::{self, writer::ChunksWriter, UncompressedBlock};
    use exr::meta::{attribute::ChannelDescription, header::Header, BlockDescription};
    use exr::prelude::{Compression, LineOrder, SampleType};
    // EXR lists channels by name.
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by_key(|&i| names[i]);
    let channels = order.iter().map(|&i| ChannelDescription::named(names[i], SampleType::F32)).collect();
    let header = Header::new("lightwarp".into(), (w as usize, h as usize), channels).with_encoding(
        Compression::ZIP16,
        BlockDescription::ScanLines,
        LineOrder::Increasing,
    );
    // Rows held: `rows` from picture row `first`, of which those before `used` are written.
    let (w, mut first, mut used) = (w as usize, 0usize, 0usize);
    let mut rows: Vec<Vec<f32>> = vec![Vec::new(); names.len()];
    let mut failure = None;
    let written = block::write(out, smallvec::smallvec![header], true, |meta, writer| {
        for (index, at) in block::enumerate_ordered_header_block_indices(&meta.headers) {
            let end = at.pixel_position.y() + at.pixel_size.height();
            while first + rows[0].len() / w < end {
                match next() {
                    Ok(band) if band.len() == rows.len() && !band[0].is_empty() => {
                        // Drop what is written (a few rows at most), then take the band.
                        let done = (used - first) * w;
                        for (r, b) in rows.iter_mut().zip(band) {
                            if done == r.len() {
                                *r = b;
                            } else {
                                r.drain(..done);
                                r.extend(b);
                            }
                        }
                        first = used;
                    }
                    Ok(_) => {
                        failure =
                            Some(Error::input(path, "the raw channels ended before the picture's last row"));
                        return Err(exr::error::Error::Aborted);
                    }
                    Err(e) => {
                        failure = Some(e);
                        return Err(exr::error::Error::Aborted);
                    }
                }
            }
            let block = UncompressedBlock::from_lines(&meta.headers[0].channels, at, |line| {
                let start = (line.location.position.y() - first) * w;
                let values = &rows[order[line.location.channel]][start..start + w];
                line.write_samples_from_slice(values).expect("a line holds the picture's width");
            });
            writer.write_chunk(index, block.compress_to_chunk(&meta.headers)?)?;
            used = end;
        }
        Ok(())
    });
    match (written, failure) {
        (_, Some(e)) => Err(e),
        (Err(e), None) => Err(Error::input(path, format!("EXR encoding failed: {e}"))),
        (Ok(()), None) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_move_leaves_every_target_as_it_was() {
        let dir = tempfile::tempdir().unwrap();
        let first = dir.path().join("a.png");
        std::fs::write(&first, b"old").unwrap();
        // A second target in a folder that goes away once the temporary files are written is
        // hard to stage; a read-only file system is not available to tests. So the move is
        // made to fail by a target name the file system refuses (too long), after the
        // temporary files (short names) were written.
        let second = dir.path().join(format!("{}.png", "b".repeat(300)));
        let err =
            write_files(&[(&first, b"new".to_vec().into()), (&second, b"new".to_vec().into())]).unwrap_err();
        assert!(err.to_string().contains("bbb.png"), "{err}");
        assert_eq!(std::fs::read(&first).unwrap(), b"old", "the first output was put back");
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.png"], "nothing else is left");
        // And when every move works, the new files are in place.
        let third = dir.path().join("c.png");
        write_files(&[(&first, b"new".to_vec().into()), (&third, b"3".to_vec().into())]).unwrap();
        assert_eq!(
            (std::fs::read(&first).unwrap(), std::fs::read(&third).unwrap()),
            (b"new".to_vec(), b"3".to_vec())
        );
    }
}
