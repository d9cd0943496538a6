//! Reading pictures (normal images, masks, importance maps, pictures to quantize): any
//! format the image crate is built with (PNG, WebP, EXR, HDR), chosen by content; errors
//! name the file and what it was for.

use crate::error::{Error, Result};
use std::path::Path;

/// Decodes the picture at `path`; `what` names its role in errors ("mask image").
pub fn read(path: &Path, what: &str) -> Result<image::DynamicImage> {
    // A regular file, and a declared size within the limits before anything is allocated.
    let file = std::io::BufReader::new(crate::files::open(path)?);
    let mut reader = image::ImageReader::new(file).with_guessed_format().map_err(|e| Error::io(path, e))?;
    reader.limits(crate::files::image_limits()?);
    reader.decode().map_err(|e| Error::input(path, format!("not a readable {what} (PNG, WebP or EXR): {e}")))
}
