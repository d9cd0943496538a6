//! The CPU twin of Eq. 3.

/// The CPU twin: scales each (r, g, b, λu λv) in place.
pub fn cpu(radiance: &mut [[f32; 4]], gamma: f32) {
    for r in radiance {
        let k = r[3].powf(gamma);
        r[0] *= k;
        r[1] *= k;
        r[2] *= k;
    }
}
