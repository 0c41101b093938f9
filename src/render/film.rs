//! The film: resolved pixels in linear RGBA, their sRGB encoding, and PNG output.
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

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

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
        write_rgb8_png(path, self.width, self.height, &self.to_srgb8(), true)
    }
}

/// Writes `rgb` (`3·width·height` bytes, row-major) as an 8-bit RGB PNG, with an sRGB chunk when
/// `srgb` is set.
///
/// The bytes go to a temporary file in the same directory, which is flushed, synced and then
/// renamed over `path`, so `path` never holds a half-written image; on failure the temporary file
/// is removed.
pub fn write_rgb8_png(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[u8],
    srgb: bool,
) -> io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "PNG path has no file name"))?;
    // Unique per process and call, so concurrent writers never share a temporary file.
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let tmp = dir.join(format!(
        ".{}.{}-{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let result =
        encode_png(&tmp, width, height, rgb, srgb).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn encode_png(path: &Path, width: u32, height: u32, rgb: &[u8], srgb: bool) -> io::Result<()> {
    let file = File::create(path)?;
    let mut out = BufWriter::new(file);
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    if srgb {
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    }
    let mut writer = encoder.write_header().map_err(io::Error::other)?;
    writer.write_image_data(rgb).map_err(io::Error::other)?;
    writer.finish().map_err(io::Error::other)?;
    out.flush()?;
    out.into_inner().map_err(|e| e.into_error())?.sync_all()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_known_values() {
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        // 1.055·0.5^(1/2.4) − 0.055 = 0.735357 → 187.52 → 188.
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-5);
        assert_eq!(srgb8(0.5), 188);
        // Linear segment and its continuity at the knee.
        assert!((srgb_encode(0.001) - 0.012_92).abs() < 1e-7);
        let knee = 0.003_130_8f32;
        assert!((srgb_encode(knee) - srgb_encode(knee * (1.0 + 1e-6))).abs() < 1e-5);
        // Clamping and NaN.
        assert_eq!((srgb8(-1.0), srgb8(7.0), srgb8(f32::NAN)), (0, 255, 0));
    }

    #[test]
    fn resolve_composites_over_background() {
        let r = Radiance {
            color: Vec3::new(0.2, 0.1, 0.0),
            transmittance: 0.5,
        };
        assert_eq!(resolve(r, Vec3::new(1.0, 0.0, 0.4)), [0.7, 0.1, 0.2, 0.5]);
        assert_eq!(resolve(Radiance::EMPTY, Vec3::ONE), [1.0, 1.0, 1.0, 0.0]);
    }

    #[test]
    fn write_png_round_trips_through_the_decoder() {
        let mut fb = Framebuffer::new(5, 3);
        for (i, p) in fb.pixels.iter_mut().enumerate() {
            let v = i as f32 / 14.0;
            *p = [v, 1.0 - v, 0.5, 1.0];
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.png");
        fb.write_png(&path).unwrap();
        // Overwriting works and leaves no temporary file behind.
        fb.write_png(&path).unwrap();
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);

        let file = io::BufReader::new(File::open(&path).unwrap());
        let mut reader = png::Decoder::new(file).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (5, 3));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        assert_eq!(&buf[..info.buffer_size()], &fb.to_srgb8()[..]);
    }

    #[test]
    fn write_png_to_a_missing_directory_fails_cleanly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/dir/out.png");
        assert!(Framebuffer::new(2, 2).write_png(&path).is_err());
    }
}
