//! Box-filters an equirectangular .hdr down by an integer factor (used to make the small
//! test environment in tests/data): `cargo run --example shrink_env IN.hdr OUT.hdr 8`.

use image::{ImageBuffer, Rgb};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, output, factor] = args.as_slice() else {
        return Err("usage: shrink_env IN.hdr OUT.hdr FACTOR".into());
    };
    let k: u32 = factor.parse()?;
    let img = image::open(input)?.to_rgb32f();
    let (w, h) = (img.width() / k, img.height() / k);
    let out: ImageBuffer<Rgb<f32>, Vec<f32>> = ImageBuffer::from_fn(w, h, |x, y| {
        let mut sum = [0.0f32; 3];
        for dy in 0..k {
            for dx in 0..k {
                let p = img.get_pixel(x * k + dx, y * k + dy).0;
                (0..3).for_each(|c| sum[c] += p[c]);
            }
        }
        Rgb(sum.map(|v| v / (k * k) as f32))
    });
    image::DynamicImage::ImageRgb32F(out).save(output)?;
    Ok(())
}
