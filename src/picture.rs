//! Reading pictures (normal images, masks, importance maps, pictures to quantize): any
//! format the image crate is built with (PNG, WebP, EXR, HDR), chosen by content; errors
//! name the file and what it was for.

use crate::error::{Error, Result};
use std::path::Path;

/// Decodes the picture at `path`; `what` names its role in errors ("mask image").
pub fn read(path: &Path, what: &str) -> Result<image::DynamicImage> {
    image::ImageReader::open(path)
        .map_err(|e| Error::io(path, e))?
        .with_guessed_format()
        .map_err(|e| Error::io(path, e))?
        .decode()
        .map_err(|e| Error::input(path, format!("not a readable {what} (PNG, WebP or EXR): {e}")))
}
