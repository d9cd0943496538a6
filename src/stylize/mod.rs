//! **stylize**: passes on the shaded image. [`contrast`] is Eq. 3 (Section 6.2).

pub mod contrast;
