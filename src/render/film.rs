//! The film: resolved pixels in linear RGBA, their sRGB encoding, and PNG or JPEG output.
//!
//! A ray's [`Radiance`] `(C, T)` is resolved over the background `bg` as premultiplied
//! compositing, `rgb = C + T·bg`, with alpha `1 − T` (the accumulated opacity). The framebuffer
//! stores these resolved linear values; [`Framebuffer::to_srgb8`] only encodes them.
//!
//! Encoding uses the exact piecewise sRGB OETF (IEC 61966-2-1):
//!
//! ```text
//! s = 12.92·l                    for l ≤ 0.0031308
//! s = 1.055·l^(1/2.4) − 0.055    otherwise
//! ```
//!
//! on `l` clamped to `[0, 1]` (NaN → 0), then `round(255·s)`.

use std::io;
use std::path::Path;

use glam::Vec3;

use super::integrate::Radiance;

/// A rendered image: linear RGBA, row-major from the top-left, rgb already composited over the
/// background (`C + T·bg`) and alpha the accumulated opacity `1 − T`.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 4]>,
}

/// Composites `radiance` over `background`: `(C + T·bg, 1 − T)`.
#[inline]
pub fn resolve(radiance: Radiance, background: Vec3) -> [f32; 4] {
    let rgb = radiance.color + background * radiance.transmittance;
    [rgb.x, rgb.y, rgb.z, 1.0 - radiance.transmittance]
}

/// Memory a frame takes per pixel, for the memory limit: the linear RGBA `f32` film (16
/// bytes), its sRGB bytes (3) and the encoder's copy (3).
pub const FRAME_BYTES_PER_PIXEL: u64 = 22;

/// The sRGB OETF of a linear value (see the module documentation), clamped to `[0, 1]`.
#[inline]
pub fn srgb_encode(linear: f32) -> f32 {
    let l = if linear > 0.0 { linear.min(1.0) } else { 0.0 };
    if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear value as an 8-bit sRGB code, `round(255·srgb_encode(l))`.
#[inline]
pub fn srgb8(linear: f32) -> u8 {
    (255.0 * srgb_encode(linear)).round() as u8
}

impl Framebuffer {
    /// A `width × height` image of transparent black.
    pub fn new(width: u32, height: u32) -> Self {
        Framebuffer {
            width,
            height,
            pixels: vec![[0.0; 4]; width as usize * height as usize],
        }
    }

    /// The pixel at `(x, y)` (y down).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// RGB8 sRGB bytes, row-major (`3·width·height` bytes). The pixels are already composited
    /// over the scene background, so alpha is not used.
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| [srgb8(p[0]), srgb8(p[1]), srgb8(p[2])])
            .collect()
    }

    /// Writes the image as an 8-bit sRGB PNG (with an sRGB chunk), through [`write_rgb8_png`]:
    /// `path` never holds a half-written image.
    pub fn write_png(&self, path: &Path) -> io::Result<()> {
        self.write(path, ImageFormat::Png)
    }

    /// Writes the image as 8-bit sRGB in `format`, through [`write_rgb8`]: `path` never holds
    /// a half-written image.
    pub fn write(&self, path: &Path, format: ImageFormat) -> io::Result<()> {
        write_rgb8(path, format, self.width, self.height, &self.to_srgb8())
    }
}

/// The file formats an image is written in, chosen by the output's extension
/// ([`ImageFormat::from_path`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit RGB PNG (lossless; what `bravais compare` reads).
    Png,
    /// Baseline JPEG at [`JPEG_QUALITY`], no chroma subsampling.
    Jpeg,
}

/// The quality renders are written as JPEG with (1 to 100; from 90 the encoder keeps full
/// chroma resolution).
pub const JPEG_QUALITY: u8 = 92;

impl ImageFormat {
    /// The format `path` names by its extension (case-insensitive): `.png`, or `.jpg`/`.jpeg`.
    /// A name without an extension (`-o /dev/stdout`, a pipe) is PNG. Any other extension is
    /// refused, with the message to show, before anything is rendered: bravais never writes
    /// one format under another's name.
    pub fn from_path(path: &Path) -> Result<ImageFormat, String> {
        let Some(ext) = path.extension() else {
            return Ok(ImageFormat::Png);
        };
        match ext.to_string_lossy().to_ascii_lowercase().as_str() {
            "png" => Ok(ImageFormat::Png),
            "jpg" | "jpeg" => Ok(ImageFormat::Jpeg),
            e => Err(format!(
                "{}: bravais writes images as PNG or JPEG, not '.{e}'; name the output .png, .jpg or .jpeg",
                path.display()
            )),
        }
    }

    /// `PNG` or `JPEG`, for messages.
    pub fn name(self) -> &'static str {
        match self {
            ImageFormat::Png => "PNG",
            ImageFormat::Jpeg => "JPEG",
        }
    }
}

/// Writes `rgb` (`3·width·height` bytes, row-major, sRGB) in `format`: [`write_rgb8_png`] (with
/// an sRGB chunk) or a JPEG. Through [`crate::atomic::write_with`]: `path` never holds a
/// half-written image.
pub fn write_rgb8(
    path: &Path,
    format: ImageFormat,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> io::Result<()> {
    match format {
        ImageFormat::Png => write_rgb8_png(path, width, height, rgb, true),
        ImageFormat::Jpeg => {
            let (Ok(w), Ok(h)) = (u16::try_from(width), u16::try_from(height)) else {
                return Err(io::Error::other(format!(
                    "{width}x{height} is larger than JPEG allows (65535 per side)"
                )));
            };
            crate::atomic::write_with(path, |out| {
                jpeg_encoder::Encoder::new(out, JPEG_QUALITY)
                    .encode(rgb, w, h, jpeg_encoder::ColorType::Rgb)
                    .map_err(io::Error::other)
            })
        }
    }
}

/// Writes `rgb` (`3·width·height` bytes, row-major) as an 8-bit RGB PNG, with an sRGB chunk when
/// `srgb` is set.
///
/// Through [`crate::atomic::write_with`]: `path` never holds a half-written image.
pub fn write_rgb8_png(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[u8],
    srgb: bool,
) -> io::Result<()> {
    crate::atomic::write_with(path, |out| {
        let mut encoder = png::Encoder::new(out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        if srgb {
            encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        }
        let mut writer = encoder.write_header().map_err(io::Error::other)?;
        writer.write_image_data(rgb).map_err(io::Error::other)?;
        writer.finish().map_err(io::Error::other)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extension_names_the_format_or_is_refused() {
        for (name, want) in [
            ("a.png", ImageFormat::Png),
            ("a.PNG", ImageFormat::Png),
            ("dir/a.jpg", ImageFormat::Jpeg),
            ("a.JPEG", ImageFormat::Jpeg),
            ("/dev/stdout", ImageFormat::Png),
        ] {
            assert_eq!(ImageFormat::from_path(Path::new(name)), Ok(want), "{name}");
        }
        assert_eq!(
            ImageFormat::from_path(Path::new("out/x.tif")).unwrap_err(),
            "out/x.tif: bravais writes images as PNG or JPEG, not '.tif'; name the output .png, .jpg or .jpeg"
        );
    }

    #[test]
    fn jpegs_are_written_whole() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.jpg");
        let mut f = Framebuffer::new(5, 3);
        f.pixels
            .iter_mut()
            .for_each(|px| *px = [1.0, 0.5, 0.0, 1.0]);
        f.write(&p, ImageFormat::Jpeg).unwrap();
        let b = std::fs::read(&p).unwrap();
        assert_eq!(
            (&b[..3], &b[b.len() - 2..]),
            (&[0xff, 0xd8, 0xff][..], &[0xff, 0xd9][..])
        );
        let too_wide = Framebuffer::new(70_000, 1);
        assert!(
            too_wide
                .write(&d.path().join("w.jpg"), ImageFormat::Jpeg)
                .is_err()
        );
        assert!(!d.path().join("w.jpg").exists());
    }
}
