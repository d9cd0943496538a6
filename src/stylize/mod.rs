//! **stylize**: passes on the shaded image. [`contrast`] is Eq. 3 (Section 6.2);
//! [`quantize`] the cartoon look of Winnemöller et al. 2006 (Figure 10, bottom).

pub mod contrast;
pub mod quantize;
