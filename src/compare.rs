//! `bravais compare`: how far one PNG is from another — for checking a renderer (a GPU port, a
//! new filter, a different thread count) against a reference image.
//!
//! # Input
//!
//! Both files are decoded to 8-bit RGB ([`read_png`]):
//!
//! * RGB8 and RGBA8 are taken as stored;
//! * greyscale (with or without alpha, any bit depth) becomes `(g, g, g)`;
//! * palette images are expanded through their palette;
//! * 16-bit samples `v` are scaled to 8 bits with rounding, `⌊(255·v + 32767) / 65535⌋`.
//!
//! **Alpha is ignored**, whether one image, both or neither has it: the metrics compare the
//! stored colour samples, not colours composited over a background. (bravais writes RGB; a GPU
//! readback's alpha is usually 255 or an implementation detail.) Gamma, sRGB and ICC chunks are
//! ignored too: the stored 8-bit codes are compared as they are.
//!
//! # Metrics
//!
//! With `N = width·height` pixels, `C = 3` channels, and for each pixel `p` and channel `c` the
//! absolute difference `d(p,c) = |A(p,c) − B(p,c)|` in 0..=255 code values:
//!
//! ```text
//! MSE            = Σ d(p,c)² / (N·C)
//! RMSE           = √MSE                                    (0..255 units)
//! PSNR           = 10·log10(255² / MSE) dB                 (infinite when MSE = 0)
//! max_abs        = max d(p,c)                              (0..255)
//! mean_abs       = Σ d(p,c) / (N·C)
//! m(p)           = max_c d(p,c)                            (a pixel's worst channel)
//! over_tolerance = #{p : m(p) > T} / N                     (a fraction, 0..1)
//! within         = max_abs ≤ T
//! ```
//!
//! The same formulas with `C = 1` give the per-channel figures ([`Metrics::per_channel`]).
//! Sums are exact (integers); only the final divisions and roots are floating point.
//!
//! # Heatmap
//!
//! [`heatmap`] colours each pixel by `m(p)` against the tolerance `T` and the image's `max_abs`:
//!
//! ```text
//! m = 0              black   (0, 0, 0)
//! 0 < m ≤ T          blue    (0, 0, 64 + round(191·m/T))     dim blue .. full blue at m = T
//! T < m ≤ max_abs    yellow → red: f = (m − T)/(max_abs − T), (255, round(255·(1 − f)), 0)
//!                    so the first value beyond T is yellow and max_abs is pure red
//! ```
//!
//! The jump from blue to yellow at `T` makes every pixel beyond tolerance stand out; pixels
//! within tolerance stay visible but dark. [`legend`] describes the scale for given `T` and
//! `max_abs`. The PNG is written through a temporary file in the target's directory and renamed
//! into place, so a failure never leaves a half-written file.

use std::fs::File;
use std::io::{self, BufReader};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::render::film::ImageFormat;

/// The default tolerance `T` in 0..=255 code values.
pub const DEFAULT_TOLERANCE: u8 = 2;

/// Decoder allocation limit: generous enough for 16-bit RGBA images of about 130 megapixels.
const DECODE_LIMIT_BYTES: usize = 1 << 30;

/// Why a comparison could not be made. Every message is one line naming the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{}: cannot read: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error("{}: not a PNG, or a damaged one: {reason}", path.display())]
    NotPng { path: PathBuf, reason: String },
    #[error("{}: PNG is too large to compare (over {} MiB decoded)", path.display(), DECODE_LIMIT_BYTES >> 20)]
    TooLarge { path: PathBuf },
    #[error(
        "image sizes differ: {} is {}x{}, {} is {}x{}",
        a.display(), a_size[0], a_size[1], b.display(), b_size[0], b_size[1]
    )]
    SizeMismatch {
        a: PathBuf,
        a_size: [u32; 2],
        b: PathBuf,
        b_size: [u32; 2],
    },
    #[error("{}: is one of the compared images; refusing to overwrite it with the diff", path.display())]
    DiffIsInput { path: PathBuf },
    #[error("{}: cannot write diff {}: {source}", path.display(), format.name())]
    Write {
        path: PathBuf,
        format: ImageFormat,
        source: io::Error,
    },
    /// The diff's name asks for a format bravais does not write ([`ImageFormat::from_path`]).
    #[error("{0}")]
    Format(String),
}

/// An 8-bit RGB image, rows top to bottom, `3·width·height` bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgb8 {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Rgb8 {
    /// An image filled with one colour.
    pub fn filled(width: u32, height: u32, rgb: [u8; 3]) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            data: rgb.repeat(n),
        }
    }

    /// The pixel count `N`.
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The pixel at column `x`, row `y`.
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Sets the pixel at column `x`, row `y`.
    pub fn set(&mut self, x: u32, y: u32, rgb: [u8; 3]) {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        self.data[i..i + 3].copy_from_slice(&rgb);
    }
}

/// Per-channel figures: the module's formulas with `C = 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ChannelMetrics {
    pub rmse: f64,
    /// `None` (JSON `null`) when the channel is identical (infinite PSNR).
    pub psnr_db: Option<f64>,
    pub max_abs: u8,
    pub mean_abs: f64,
}

/// The three channels' figures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PerChannel {
    pub r: ChannelMetrics,
    pub g: ChannelMetrics,
    pub b: ChannelMetrics,
}

/// The result of comparing two images (formulas in the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Root mean squared difference over all pixels and the R, G, B channels (0..255 units).
    pub rmse: f64,
    /// `10·log10(255²/MSE)`; `None` (JSON `null`, text "inf") when the images are identical.
    pub psnr_db: Option<f64>,
    /// Largest absolute difference of any channel of any pixel (0..255).
    pub max_abs: u8,
    /// Mean absolute difference over all pixels and channels (0..255 units).
    pub mean_abs: f64,
    /// Fraction of pixels whose worst channel differs by more than `tolerance`.
    pub over_tolerance: f64,
    /// The tolerance `T` (0..255).
    pub tolerance: u8,
    pub pixels: usize,
    pub width: u32,
    pub height: u32,
    /// `max_abs ≤ tolerance`.
    pub within_tolerance: bool,
    pub per_channel: PerChannel,
}

/// Exact integer sums for one channel.
#[derive(Clone, Copy, Default)]
struct Sums {
    abs: u64,
    sq: u64,
    max: u8,
}

impl Sums {
    fn add(&mut self, d: u8) {
        self.abs += u64::from(d);
        self.sq += u64::from(d) * u64::from(d);
        self.max = self.max.max(d);
    }

    fn merge(mut self, o: Sums) -> Sums {
        self.abs += o.abs;
        self.sq += o.sq;
        self.max = self.max.max(o.max);
        self
    }
}

/// `(RMSE, PSNR)` from a squared-difference sum over `n` samples.
fn rmse_psnr(sq: u64, n: usize) -> (f64, Option<f64>) {
    if sq == 0 || n == 0 {
        return (0.0, None);
    }
    let mse = sq as f64 / n as f64;
    (mse.sqrt(), Some(10.0 * (255.0f64 * 255.0 / mse).log10()))
}

impl Metrics {
    /// One line: RMSE, PSNR, max and mean abs, the share over tolerance, and the verdict.
    pub fn summary(&self) -> String {
        let psnr = self.psnr_db.map_or("inf".into(), |p| format!("{p:.2}"));
        format!(
            "RMSE {:.4}, PSNR {psnr} dB, max abs {}, mean abs {:.4}, {:.4} % of pixels over tolerance {}: {}",
            self.rmse,
            self.max_abs,
            self.mean_abs,
            100.0 * self.over_tolerance,
            self.tolerance,
            if self.within_tolerance {
                "within tolerance"
            } else {
                "BEYOND tolerance"
            }
        )
    }
}

/// Compares two images of the same size with tolerance `tolerance` (0..255).
///
/// The paths only label the error when the sizes differ.
pub fn compare(
    a: &Rgb8,
    a_path: &Path,
    b: &Rgb8,
    b_path: &Path,
    tolerance: u8,
) -> Result<Metrics, CompareError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(CompareError::SizeMismatch {
            a: a_path.to_path_buf(),
            a_size: [a.width, a.height],
            b: b_path.to_path_buf(),
            b_size: [b.width, b.height],
        });
    }
    let mut ch = [Sums::default(); 3];
    let mut over = 0usize;
    for (pa, pb) in a.data.chunks_exact(3).zip(b.data.chunks_exact(3)) {
        let mut worst = 0u8;
        for c in 0..3 {
            let d = pa[c].abs_diff(pb[c]);
            ch[c].add(d);
            worst = worst.max(d);
        }
        over += usize::from(worst > tolerance);
    }
    let n = a.pixels();
    let all = ch[0].merge(ch[1]).merge(ch[2]);
    let samples = 3 * n;
    let (rmse, psnr_db) = rmse_psnr(all.sq, samples);
    let per = |s: Sums| {
        let (rmse, psnr_db) = rmse_psnr(s.sq, n);
        ChannelMetrics {
            rmse,
            psnr_db,
            max_abs: s.max,
            mean_abs: if n == 0 { 0.0 } else { s.abs as f64 / n as f64 },
        }
    };
    Ok(Metrics {
        rmse,
        psnr_db,
        max_abs: all.max,
        mean_abs: if n == 0 {
            0.0
        } else {
            all.abs as f64 / samples as f64
        },
        over_tolerance: if n == 0 { 0.0 } else { over as f64 / n as f64 },
        tolerance,
        pixels: n,
        width: a.width,
        height: a.height,
        within_tolerance: all.max <= tolerance,
        per_channel: PerChannel {
            r: per(ch[0]),
            g: per(ch[1]),
            b: per(ch[2]),
        },
    })
}

/// The heatmap colour of a pixel whose worst channel differs by `m` (scale in the module
/// documentation).
pub fn heat_colour(m: u8, tolerance: u8, max_abs: u8) -> [u8; 3] {
    if m == 0 {
        [0, 0, 0]
    } else if m <= tolerance {
        // tolerance ≥ m > 0 here.
        let t = f64::from(m) / f64::from(tolerance);
        [0, 0, (64.0 + 191.0 * t).round() as u8]
    } else {
        // tolerance < m ≤ max_abs, so the span is at least 1.
        let span = f64::from(max_abs.max(m) - tolerance);
        let f = f64::from(m - tolerance) / span;
        [255, (255.0 * (1.0 - f)).round() as u8, 0]
    }
}

/// The heatmap of `|A − B|` (both the same size): each pixel's worst channel through
/// [`heat_colour`], scaled by `tolerance` and the images' largest difference.
pub fn heatmap(a: &Rgb8, b: &Rgb8, tolerance: u8) -> Rgb8 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let worst: Vec<u8> = a
        .data
        .chunks_exact(3)
        .zip(b.data.chunks_exact(3))
        .map(|(pa, pb)| (0..3).map(|c| pa[c].abs_diff(pb[c])).max().unwrap_or(0))
        .collect();
    let max_abs = worst.iter().copied().max().unwrap_or(0);
    let mut data = Vec::with_capacity(3 * worst.len());
    for m in worst {
        data.extend_from_slice(&heat_colour(m, tolerance, max_abs));
    }
    Rgb8 {
        width: a.width,
        height: a.height,
        data,
    }
}

/// One line describing the heatmap's colours for tolerance `T` and largest difference `max_abs`.
pub fn legend(tolerance: u8, max_abs: u8) -> String {
    let mut parts = vec!["0 black".to_string()];
    match tolerance {
        0 => {}
        1 => parts.push("1 blue".into()),
        t => parts.push(format!("1..{t} dim to full blue")),
    }
    if max_abs > tolerance {
        let first = tolerance + 1;
        if first == max_abs {
            parts.push(format!("{max_abs} red"));
        } else {
            parts.push(format!("{first} yellow .. {max_abs} red"));
        }
    }
    format!(
        "heatmap of each pixel's largest channel difference: {} (tolerance {tolerance}, max {max_abs})",
        parts.join(", ")
    )
}

/// Reads a PNG as 8-bit RGB (conversions in the module documentation; alpha is dropped).
pub fn read_png(path: &Path) -> Result<Rgb8, CompareError> {
    if let Some(kind) = crate::volume::io::decode::special_kind(path) {
        return Err(CompareError::NotPng {
            path: path.to_path_buf(),
            reason: format!("it is {kind}, not a regular file"),
        });
    }
    let file = File::open(path).map_err(|source| CompareError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let decode_err = |e: png::DecodingError| match e {
        png::DecodingError::IoError(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
            CompareError::NotPng {
                path: path.to_path_buf(),
                reason: "the file ends early".into(),
            }
        }
        png::DecodingError::IoError(source) => CompareError::Read {
            path: path.to_path_buf(),
            source,
        },
        png::DecodingError::LimitsExceeded => CompareError::TooLarge {
            path: path.to_path_buf(),
        },
        e => CompareError::NotPng {
            path: path.to_path_buf(),
            reason: e.to_string().replace('\n', " "),
        },
    };
    let mut decoder = png::Decoder::new_with_limits(
        BufReader::new(file),
        png::Limits {
            bytes: DECODE_LIMIT_BYTES,
        },
    );
    // Palette → RGB(A), low-bit greyscale → 8 bits, tRNS → alpha (dropped below).
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(decode_err)?;
    let size = reader
        .output_buffer_size()
        .filter(|&s| s <= DECODE_LIMIT_BYTES)
        .ok_or_else(|| CompareError::TooLarge {
            path: path.to_path_buf(),
        })?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(decode_err)?;
    buf.truncate(info.buffer_size());
    let (width, height) = (info.width, info.height);
    let samples = match info.bit_depth {
        png::BitDepth::Eight => buf,
        png::BitDepth::Sixteen => buf
            .chunks_exact(2)
            .map(|v| {
                let v = u32::from(u16::from_be_bytes([v[0], v[1]]));
                ((255 * v + 32_767) / 65_535) as u8
            })
            .collect(),
        // EXPAND turns 1, 2 and 4-bit images into 8-bit ones.
        d => {
            return Err(CompareError::NotPng {
                path: path.to_path_buf(),
                reason: format!("unexpected {d:?} samples after expansion"),
            });
        }
    };
    let spp = info.color_type.samples();
    let grey = matches!(
        info.color_type,
        png::ColorType::Grayscale | png::ColorType::GrayscaleAlpha
    );
    let mut data = Vec::with_capacity(3 * width as usize * height as usize);
    for px in samples.chunks_exact(spp) {
        if grey {
            data.extend_from_slice(&[px[0], px[0], px[0]]);
        } else {
            data.extend_from_slice(&px[..3]);
        }
    }
    if data.len() != 3 * width as usize * height as usize {
        return Err(CompareError::NotPng {
            path: path.to_path_buf(),
            reason: "decoded pixel count does not match the header".into(),
        });
    }
    Ok(Rgb8 {
        width,
        height,
        data,
    })
}

/// Writes an 8-bit RGB PNG through a temporary file in the same directory, renamed over `path`
/// once complete ([`crate::render::film::write_rgb8_png`]); on failure the temporary file is
/// removed and `path` is untouched.
pub fn write_png(image: &Rgb8, path: &Path) -> Result<(), CompareError> {
    crate::render::film::write_rgb8_png(path, image.width, image.height, &image.data, false)
        .map_err(|source| CompareError::Write {
            path: path.to_path_buf(),
            format: ImageFormat::Png,
            source,
        })
}

/// A finished comparison of two files.
#[derive(Clone, Debug)]
pub struct Report {
    pub metrics: Metrics,
    /// The heatmap's [`legend`] when one was written.
    pub legend: Option<String>,
}

/// Reads `a` and `b`, compares them with tolerance `tolerance`, and writes the heatmap to `diff`
/// if given (PNG, or JPEG when its name ends in .jpg or .jpeg). Nothing is written unless both
/// images read and have the same size.
pub fn compare_files(
    a: &Path,
    b: &Path,
    tolerance: u8,
    diff: Option<&Path>,
) -> Result<Report, CompareError> {
    let diff = diff
        .map(|d| ImageFormat::from_path(d).map(|f| (d, f)))
        .transpose()
        .map_err(CompareError::Format)?;
    let ia = read_png(a)?;
    let ib = read_png(b)?;
    if let Some((d, _)) = diff
        && let Ok(cd) = d.canonicalize()
        && [a, b]
            .iter()
            .any(|p| p.canonicalize().is_ok_and(|c| c == cd))
    {
        return Err(CompareError::DiffIsInput {
            path: d.to_path_buf(),
        });
    }
    compare_images(&ia, a, &ib, b, tolerance, diff)
}

/// Compares the images `ia` (named `a` in messages) and `ib` (`b`) with tolerance `tolerance`,
/// and writes the heatmap to `diff` in its format if given.
pub fn compare_images(
    ia: &Rgb8,
    a: &Path,
    ib: &Rgb8,
    b: &Path,
    tolerance: u8,
    diff: Option<(&Path, ImageFormat)>,
) -> Result<Report, CompareError> {
    let metrics = compare(ia, a, ib, b, tolerance)?;
    let legend = match diff {
        None => None,
        Some((d, format)) => {
            let h = heatmap(ia, ib, tolerance);
            let written = match format {
                ImageFormat::Png => write_png(&h, d),
                f => crate::render::film::write_rgb8(d, f, h.width, h.height, &h.data).map_err(
                    |source| CompareError::Write {
                        path: d.to_path_buf(),
                        format: f,
                        source,
                    },
                ),
            };
            written?;
            Some(legend(tolerance, metrics.max_abs))
        }
    };
    Ok(Report { metrics, legend })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> &Path {
        Path::new(s)
    }

    fn gradient(w: u32, h: u32) -> Rgb8 {
        let mut img = Rgb8::filled(w, h, [0, 0, 0]);
        for y in 0..h {
            for x in 0..w {
                img.set(x, y, [(x * 7) as u8, (y * 11) as u8, ((x + y) * 3) as u8]);
            }
        }
        img
    }

    #[test]
    fn identical_images_have_zero_error_and_infinite_psnr() {
        let a = gradient(9, 5);
        let m = compare(&a, p("a"), &a.clone(), p("b"), 2).unwrap();
        assert_eq!(m.rmse, 0.0);
        assert_eq!(m.psnr_db, None);
        assert_eq!((m.max_abs, m.mean_abs, m.over_tolerance), (0, 0.0, 0.0));
        assert!(m.within_tolerance);
        assert_eq!((m.width, m.height, m.pixels), (9, 5, 45));
        assert_eq!(m.per_channel.g.psnr_db, None);
        // Zero tolerance still passes identical images.
        assert!(compare(&a, p("a"), &a, p("b"), 0).unwrap().within_tolerance);
    }

    #[test]
    fn one_changed_sample_gives_exact_metrics() {
        // 2x2 image, 12 samples; one red sample differs by 10.
        let a = Rgb8::filled(2, 2, [100, 150, 200]);
        let mut b = a.clone();
        b.set(1, 0, [110, 150, 200]);
        let m = compare(&a, p("a"), &b, p("b"), 2).unwrap();
        let mse = 100.0 / 12.0;
        assert_eq!(m.rmse, f64::sqrt(mse));
        assert_eq!(m.psnr_db, Some(10.0 * (65_025.0 / mse).log10()));
        assert!((m.psnr_db.unwrap() - 38.922_6).abs() < 1e-3);
        assert_eq!(m.max_abs, 10);
        assert_eq!(m.mean_abs, 10.0 / 12.0);
        assert_eq!(m.over_tolerance, 0.25);
        assert!(!m.within_tolerance);
        // Per channel: red has 4 samples, one of them off by 10; green and blue are identical.
        assert_eq!(m.per_channel.r.rmse, f64::sqrt(100.0 / 4.0));
        assert_eq!(m.per_channel.r.max_abs, 10);
        assert_eq!(m.per_channel.r.mean_abs, 2.5);
        assert_eq!(m.per_channel.b.psnr_db, None);
        // Symmetric, and within a tolerance of 10.
        assert_eq!(compare(&b, p("b"), &a, p("a"), 2).unwrap().rmse, m.rmse);
        let loose = compare(&a, p("a"), &b, p("b"), 10).unwrap();
        assert!(loose.within_tolerance);
        assert_eq!(loose.over_tolerance, 0.0);
    }

    #[test]
    fn over_tolerance_counts_pixels_by_their_worst_channel() {
        let a = Rgb8::filled(4, 1, [50, 50, 50]);
        let mut b = a.clone();
        b.set(0, 0, [52, 52, 52]); // at T: not over
        b.set(1, 0, [50, 47, 50]); // one channel beyond
        b.set(2, 0, [53, 46, 54]); // all beyond: still one pixel
        let m = compare(&a, p("a"), &b, p("b"), 2).unwrap();
        assert_eq!(m.over_tolerance, 0.5);
        assert_eq!(m.max_abs, 4);
    }

    #[test]
    fn size_mismatch_names_both_files() {
        let e = compare(
            &Rgb8::filled(4, 3, [0; 3]),
            p("ref.png"),
            &Rgb8::filled(3, 4, [0; 3]),
            p("gpu.png"),
            2,
        )
        .unwrap_err();
        assert!(matches!(e, CompareError::SizeMismatch { .. }));
        assert_eq!(
            e.to_string(),
            "image sizes differ: ref.png is 4x3, gpu.png is 3x4"
        );
    }

    #[test]
    fn heat_colours_follow_the_documented_scale() {
        assert_eq!(heat_colour(0, 2, 40), [0, 0, 0]);
        assert_eq!(heat_colour(1, 2, 40), [0, 0, 160]);
        assert_eq!(heat_colour(2, 2, 40), [0, 0, 255]);
        assert_eq!(heat_colour(3, 2, 40), [255, 248, 0]);
        assert_eq!(heat_colour(40, 2, 40), [255, 0, 0]);
        // Zero tolerance: any difference is beyond it.
        assert_eq!(heat_colour(1, 0, 1), [255, 0, 0]);
        assert!(legend(2, 40).contains("1..2 dim to full blue, 3 yellow .. 40 red"));
        assert!(!legend(2, 2).contains("red"));
    }

    #[test]
    fn png_round_trip_and_conversions() {
        let dir = tempfile::tempdir().unwrap();
        let img = gradient(6, 4);
        let path = dir.path().join("x.png");
        write_png(&img, &path).unwrap();
        assert_eq!(read_png(&path).unwrap(), img);
        // Only the PNG is left: the temporary file was renamed.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);

        // RGBA16 with a varying alpha: alpha dropped, 16-bit rounded to 8.
        let p16 = dir.path().join("x16.png");
        let mut enc = png::Encoder::new(File::create(&p16).unwrap(), 2, 1);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        let px: [u16; 8] = [65_535, 0, 32_896, 0, 257, 128, 65_535, 65_535];
        let bytes: Vec<u8> = px.iter().flat_map(|v| v.to_be_bytes()).collect();
        w.write_image_data(&bytes).unwrap();
        w.finish().unwrap();
        let got = read_png(&p16).unwrap();
        assert_eq!(got.data, vec![255, 0, 128, 1, 0, 255]);

        // Greyscale 8-bit becomes (g, g, g).
        let pg = dir.path().join("g.png");
        let mut enc = png::Encoder::new(File::create(&pg).unwrap(), 2, 1);
        enc.set_color(png::ColorType::Grayscale);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[7, 200]).unwrap();
        w.finish().unwrap();
        assert_eq!(read_png(&pg).unwrap().data, vec![7, 7, 7, 200, 200, 200]);
    }

    #[test]
    fn unreadable_inputs_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.png");
        let e = read_png(&missing).unwrap_err().to_string();
        assert!(
            e.contains("missing.png") && e.contains("cannot read"),
            "{e}"
        );
        let text = dir.path().join("notes.png");
        std::fs::write(&text, "not an image").unwrap();
        let e = read_png(&text).unwrap_err().to_string();
        assert!(e.contains("notes.png") && e.contains("not a PNG"), "{e}");
        assert_eq!(e.lines().count(), 1);
    }
}
