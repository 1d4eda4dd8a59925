//! PNG images.

use crate::io::atomic;
use image::ImageEncoder;
use image::codecs::png::PngEncoder;
use std::io;
use std::path::Path;

/// Encodes RGBA8 pixels as PNG into a writer.
pub fn encode(w: &mut impl io::Write, width: u32, height: u32, rgba: &[u8]) -> io::Result<()> {
    PngEncoder::new(w)
        .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(io::Error::other)
}

/// Writes a PNG file atomically.
pub fn save(path: &Path, width: u32, height: u32, rgba: &[u8]) -> io::Result<()> {
    atomic::write_file(path, |w| encode(w, width, height, rgba))
}

/// Reads a PNG (or any image) as RGBA8: (width, height, pixels).
pub fn load(path: &Path) -> io::Result<(u32, u32, Vec<u8>)> {
    let img = image::open(path).map_err(io::Error::other)?.to_rgba8();
    Ok((img.width(), img.height(), img.into_raw()))
}
