//! NIfTI-1 reader (single-file `n+1`, plain `.nii` or gzip-compressed `.nii.gz`).
//!
//! Rules:
//!
//! * Byte order comes from `sizeof_hdr`: 348 read little-endian means a little-endian file, 348
//!   read big-endian a big-endian one (header and data). `sizeof_hdr` 540 is NIfTI-2, which is
//!   refused with a clear message, as are header/image pairs (`ni1`) and files without the `n+1`
//!   magic (Analyze 7.5).
//! * `datatype`: 2 u8, 4 i16, 8 i32, 16 f32, 64 f64, 256 i8, 512 u16, 768 u32; 1024 i64 and
//!   1280 u64 are converted to `f64`. Complex, RGB and 128-bit types are refused.
//! * `dim[0]` must be 3, or 4..7 with every extra dimension 1 (a single time point, one value
//!   per voxel). `dim[1..=3]` are the sizes, x fastest.
//! * Spacing is `|pixdim[1..=3]|`; a zero or non-finite entry is an error naming the field.
//!   `xyzt_units` are ignored.
//! * Origin: `qoffset_x/y/z` when `qform_code > 0`, else the sform translation
//!   `srow_x[3], srow_y[3], srow_z[3]` when `sform_code > 0`, else 0. The rotation, shear and
//!   `qfac` of either transform are **ignored**: the volume is axis-aligned in file axis order
//!   (note that nibabel's "best affine" prefers the sform; only the translation differs).
//! * `vox_offset` must be an integer of at least 352; the extensions before it are skipped.
//! * Scaling: when `scl_slope` is finite and non-zero, samples become `slope·v + inter` as `f64`
//!   (unless slope is 1 and inter 0, which keeps the stored type); a NaN or zero slope means no
//!   scaling (NaN is what many writers store for "unset"). A non-finite `scl_inter` with a valid
//!   slope is an error, as in nibabel.
//! * Gzip files may hold several concatenated gzip members (read with `MultiGzDecoder`).

use std::fs::File;
use std::io::{self, BufReader, Read};
use std::path::Path;

use flate2::read::MultiGzDecoder;

use super::{
    Elem, IoError, MAX_DEFLATE_RATIO, RawVolume, ReadOptions, check_size, decode, describe,
    read_exact_stream,
};

/// Size of the NIfTI-1 header.
const HEADER_BYTES: usize = 348;
/// Smallest `vox_offset` of a single-file NIfTI-1 (header plus the 4-byte extension flag).
const MIN_VOX_OFFSET: u64 = 352;

/// Reads a NIfTI-1 file; `.gz` names are decompressed.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let file = path.display().to_string();
    let f = File::open(path).map_err(|source| IoError::Open {
        file: file.clone(),
        source,
    })?;
    let len = f
        .metadata()
        .map_err(|source| IoError::Read {
            file: file.clone(),
            source,
        })?
        .len();
    let gz = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase().ends_with(".gz"))
        .unwrap_or(false);
    let r = BufReader::with_capacity(1 << 16, f);
    if gz {
        read_from(
            MultiGzDecoder::new(r),
            &file,
            len.saturating_mul(MAX_DEFLATE_RATIO),
            true,
            opts,
        )
    } else {
        read_from(r, &file, len, false, opts)
    }
}

/// Little helpers over the header bytes in the file's byte order.
struct Hdr<'a> {
    b: &'a [u8; HEADER_BYTES],
    big: bool,
}

impl Hdr<'_> {
    fn bytes<const N: usize>(&self, off: usize) -> [u8; N] {
        let mut a = [0u8; N];
        a.copy_from_slice(&self.b[off..off + N]);
        a
    }
    fn i16(&self, off: usize) -> i16 {
        let a = self.bytes::<2>(off);
        if self.big {
            i16::from_be_bytes(a)
        } else {
            i16::from_le_bytes(a)
        }
    }
    fn f32(&self, off: usize) -> f32 {
        let a = self.bytes::<4>(off);
        if self.big {
            f32::from_be_bytes(a)
        } else {
            f32::from_le_bytes(a)
        }
    }
}

/// Reads header and data from a stream. `max_len` bounds what the stream can hold (the file
/// size, or the gzip expansion limit) and so the first allocation.
fn read_from<R: Read>(
    mut r: R,
    file: &str,
    max_len: u64,
    gz: bool,
    opts: &ReadOptions,
) -> Result<RawVolume, IoError> {
    let stream_err = |source| IoError::stream(file, gz, source);
    let bad = |field: &str, reason: String| IoError::Malformed {
        file: file.to_string(),
        place: format!("header field '{field}'"),
        reason,
    };
    let unsupported = |feature: String, hint: &str| IoError::Unsupported {
        file: file.to_string(),
        feature,
        hint: hint.to_string(),
    };

    let mut b = [0u8; HEADER_BYTES];
    let mut got = 0usize;
    while got < HEADER_BYTES {
        match r.read(&mut b[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(stream_err(e)),
        }
    }
    let sizeof = |big: bool| {
        let a = [b[0], b[1], b[2], b[3]];
        if big {
            i32::from_be_bytes(a)
        } else {
            i32::from_le_bytes(a)
        }
    };
    if got >= 4 && (sizeof(false) == 540 || sizeof(true) == 540) {
        return Err(unsupported(
            "NIfTI-2 (sizeof_hdr 540)".to_string(),
            "convert it to NIfTI-1, e.g. with nibabel: nib.save(nib.Nifti1Image(img.dataobj, img.affine), 'out.nii.gz')",
        ));
    }
    if got < HEADER_BYTES {
        return Err(IoError::TooShort {
            file: file.to_string(),
            what: "NIfTI-1 header fields".to_string(),
            expected: HEADER_BYTES as u64,
            got: got as u64,
        });
    }
    let big = match (sizeof(false), sizeof(true)) {
        (348, _) => false,
        (_, 348) => true,
        (le, _) => {
            return Err(bad(
                "sizeof_hdr",
                format!("is {le}, not 348 in either byte order: this is not a NIfTI-1 file"),
            ));
        }
    };
    let h = Hdr { b: &b, big };

    let magic = h.bytes::<4>(344);
    match &magic {
        b"n+1\0" => {}
        b"ni1\0" => {
            return Err(unsupported(
                "a NIfTI-1 header/image pair (magic 'ni1', data in a separate .img file)"
                    .to_string(),
                "convert it to a single .nii file, e.g. `nib.save(nib.load('x.hdr'), 'x.nii.gz')`",
            ));
        }
        _ => {
            return Err(bad(
                "magic",
                format!(
                    "is {:?}, not \"n+1\": this is not a single-file NIfTI-1 (an Analyze 7.5 file?)",
                    String::from_utf8_lossy(&magic).trim_end_matches('\0')
                ),
            ));
        }
    }

    // dim[0..8] at 40
    let dim: Vec<i16> = (0..8).map(|i| h.i16(40 + 2 * i)).collect();
    let nd = dim[0];
    if !(1..=7).contains(&nd) {
        return Err(bad("dim", format!("dim[0] is {nd}; it must be 1 to 7")));
    }
    let nd = nd as usize;
    if nd < 3 {
        return Err(unsupported(
            format!("a {nd}D image (dim[0] = {nd})"),
            "bravais renders 3D volumes; give a 3D NIfTI file",
        ));
    }
    if let Some((i, d)) = dim
        .iter()
        .enumerate()
        .take(nd + 1)
        .skip(1)
        .find(|(_, d)| **d < 1)
    {
        return Err(bad(
            "dim",
            format!("dim[{i}] is {d}; every dimension needs at least 1 sample"),
        ));
    }
    if nd >= 4 && dim[4] > 1 {
        return Err(unsupported(
            format!("a 4D series of {} volumes (dim[4] = {})", dim[4], dim[4]),
            "extract one volume, e.g. with `fslroi in out 0 1` or nibabel's `img.slicer[..., 0]`",
        ));
    }
    if let Some(i) = (5..=nd).find(|&i| dim[i] > 1) {
        return Err(unsupported(
            format!("{} values per voxel (dim[{i}] = {})", dim[i], dim[i]),
            "bravais reads scalar volumes; extract one component",
        ));
    }
    let sizes = [dim[1] as u64, dim[2] as u64, dim[3] as u64];

    // datatype at 70
    let code = h.i16(70);
    let elem = match code {
        2 => Elem::U8,
        4 => Elem::I16,
        8 => Elem::I32,
        16 => Elem::F32,
        64 => Elem::F64,
        256 => Elem::I8,
        512 => Elem::U16,
        768 => Elem::U32,
        1024 => Elem::I64,
        1280 => Elem::U64,
        _ => {
            let name = match code {
                1 => "binary (1 bit)",
                32 => "complex64",
                128 => "RGB24",
                1536 => "float128",
                1792 => "complex128",
                2048 => "complex256",
                2304 => "RGBA32",
                _ => {
                    return Err(bad(
                        "datatype",
                        format!("{code} is not a NIfTI-1 datatype code"),
                    ));
                }
            };
            return Err(unsupported(
                format!("datatype {code} ({name})"),
                "convert the image to a scalar integer or float type",
            ));
        }
    };

    // pixdim[1..=3] at 76 + 4 i
    let mut spacing = [1.0f64; 3];
    for (k, s) in spacing.iter_mut().enumerate() {
        let v = h.f32(76 + 4 * (k + 1)) as f64;
        if v == 0.0 || !v.is_finite() {
            return Err(bad(
                &format!("pixdim[{}]", k + 1),
                format!("is {v}; a voxel size must be finite and non-zero"),
            ));
        }
        *s = v.abs();
    }

    let vox = h.f32(108) as f64;
    if !(vox.is_finite() && vox.fract() == 0.0 && vox >= MIN_VOX_OFFSET as f64 && vox < 1e15) {
        return Err(bad(
            "vox_offset",
            format!(
                "is {vox}; a single-file NIfTI-1 needs an integer of at least {MIN_VOX_OFFSET}"
            ),
        ));
    }
    let vox = vox as u64;

    let slope = h.f32(112) as f64;
    let inter = h.f32(116) as f64;
    let scale = if slope.is_finite() && slope != 0.0 {
        if !inter.is_finite() {
            return Err(bad(
                "scl_inter",
                format!("is {inter} while scl_slope is {slope}; the intercept must be finite"),
            ));
        }
        (slope != 1.0 || inter != 0.0).then_some((slope, inter))
    } else {
        None
    };

    let qform = h.i16(252);
    let sform = h.i16(254);
    let origin = if qform > 0 {
        [268, 272, 276].map(|o| h.f32(o) as f64)
    } else if sform > 0 {
        [280 + 12, 296 + 12, 312 + 12].map(|o| h.f32(o) as f64)
    } else {
        [0.0; 3]
    };
    if origin.iter().any(|o| !o.is_finite()) {
        return Err(bad(
            if qform > 0 { "qoffset" } else { "srow" },
            format!("the origin {origin:?} is not finite"),
        ));
    }

    let count = check_size(
        Path::new(file),
        &sizes,
        elem,
        opts,
        "crop or downsample the volume before loading it",
    )?;
    let need = count * elem.size() as u64;
    let what = describe(&sizes, elem);

    // Skip the extensions up to vox_offset.
    let skip = vox - HEADER_BYTES as u64;
    let skipped = io::copy(&mut (&mut r).take(skip), &mut io::sink()).map_err(stream_err)?;
    if skipped < skip {
        return Err(IoError::TooShort {
            file: file.to_string(),
            what: format!("vox_offset {vox} and {what}"),
            expected: vox.saturating_add(need),
            got: HEADER_BYTES as u64 + skipped,
        });
    }
    let cap = max_len.saturating_sub(vox);
    let bytes = read_exact_stream(r, need, cap, file, &what, gz).map_err(|e| match e {
        // Report sizes for the whole file, not just the data part.
        IoError::TooShort {
            file,
            what,
            expected,
            got,
        } => IoError::TooShort {
            file,
            what: format!("vox_offset {vox} and {what}"),
            expected: expected + vox,
            got: got + vox,
        },
        IoError::TooLong {
            file,
            what,
            expected,
            got,
        } => IoError::TooLong {
            file,
            what: format!("vox_offset {vox} and {what}"),
            expected: expected + vox,
            got: got + vox,
        },
        e => e,
    })?;
    let mut samples = decode(&bytes, elem, big);
    drop(bytes);
    if let Some((s, i)) = scale {
        samples = samples.rescaled(s, i);
    }
    Ok(RawVolume::cc(
        sizes.map(|d| d as usize),
        spacing,
        origin,
        samples,
    ))
}

#[cfg(test)]
mod tests {
    use std::io::Write;
    use std::path::PathBuf;

    use flate2::Compression;
    use flate2::write::GzEncoder;
    use proptest::prelude::*;

    use super::*;
    use crate::volume::io::{LoadOptions, load};
    use crate::volume::{RawSamples, VoxelType};

    /// The header fields the tests vary.
    #[derive(Clone)]
    struct Spec {
        big: bool,
        dim: [i16; 8],
        datatype: i16,
        pixdim: [f32; 4],
        vox_offset: f32,
        slope: f32,
        inter: f32,
        qform: i16,
        qoffset: [f32; 3],
        sform: i16,
        srow_t: [f32; 3],
        magic: [u8; 4],
        sizeof_hdr: i32,
    }

    impl Default for Spec {
        fn default() -> Spec {
            Spec {
                big: false,
                dim: [3, 2, 3, 2, 1, 1, 1, 1],
                datatype: 2,
                pixdim: [1.0, 1.0, 1.0, 1.0],
                vox_offset: 352.0,
                slope: f32::NAN,
                inter: 0.0,
                qform: 0,
                qoffset: [0.0; 3],
                sform: 0,
                srow_t: [0.0; 3],
                magic: *b"n+1\0",
                sizeof_hdr: 348,
            }
        }
    }

    impl Spec {
        fn header(&self) -> Vec<u8> {
            let mut h = vec![0u8; 352];
            let big = self.big;
            let put =
                |h: &mut Vec<u8>, off: usize, b: &[u8]| h[off..off + b.len()].copy_from_slice(b);
            let i16b = |v: i16| {
                if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                }
            };
            let f32b = |v: f32| {
                if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                }
            };
            put(
                &mut h,
                0,
                &if big {
                    self.sizeof_hdr.to_be_bytes()
                } else {
                    self.sizeof_hdr.to_le_bytes()
                },
            );
            for (i, d) in self.dim.iter().enumerate() {
                put(&mut h, 40 + 2 * i, &i16b(*d));
            }
            put(&mut h, 70, &i16b(self.datatype));
            for (i, p) in self.pixdim.iter().enumerate() {
                put(&mut h, 76 + 4 * i, &f32b(*p));
            }
            put(&mut h, 108, &f32b(self.vox_offset));
            put(&mut h, 112, &f32b(self.slope));
            put(&mut h, 116, &f32b(self.inter));
            put(&mut h, 252, &i16b(self.qform));
            put(&mut h, 254, &i16b(self.sform));
            for k in 0..3 {
                put(&mut h, 268 + 4 * k, &f32b(self.qoffset[k]));
                put(&mut h, 280 + 16 * k, &f32b(1.0));
                put(&mut h, 280 + 16 * k + 12, &f32b(self.srow_t[k]));
            }
            put(&mut h, 344, &self.magic);
            h
        }

        fn write(&self, dir: &Path, name: &str, data: &[u8]) -> PathBuf {
            let mut b = self.header();
            b.extend_from_slice(data);
            if name.ends_with(".gz") {
                let mut e = GzEncoder::new(Vec::new(), Compression::fast());
                e.write_all(&b).unwrap();
                b = e.finish().unwrap();
            }
            let p = dir.join(name);
            std::fs::write(&p, b).unwrap();
            p
        }
    }

    fn values(s: &RawSamples) -> Vec<f64> {
        (0..s.len()).map(|i| s.get(i)).collect()
    }

    fn err(p: &Path) -> String {
        match read(p, &ReadOptions::default()) {
            Ok(_) => panic!("{} read without error", p.display()),
            Err(e) => {
                let m = e.to_string();
                assert!(!m.contains('\n'), "{m}");
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                assert!(m.contains(&name), "message does not name {name}: {m}");
                m
            }
        }
    }

    /// 12 values of each datatype and their bytes.
    fn typed(code: i16, big: bool) -> (Vec<f64>, Vec<u8>, VoxelType) {
        macro_rules! enc {
            ($t:ty, $vt:expr) => {{
                let v: Vec<$t> = (0..12).map(|i| (i * 11 % 7) as $t).collect();
                let b = v
                    .iter()
                    .flat_map(|x| {
                        if big {
                            x.to_be_bytes().to_vec()
                        } else {
                            x.to_le_bytes().to_vec()
                        }
                    })
                    .collect();
                (v.iter().map(|&x| x as f64).collect(), b, $vt)
            }};
        }
        match code {
            2 => enc!(u8, VoxelType::U8),
            4 => enc!(i16, VoxelType::I16),
            8 => enc!(i32, VoxelType::I32),
            16 => enc!(f32, VoxelType::F32),
            64 => enc!(f64, VoxelType::F64),
            256 => enc!(i8, VoxelType::I8),
            512 => enc!(u16, VoxelType::U16),
            768 => enc!(u32, VoxelType::U32),
            1024 => enc!(i64, VoxelType::F64),
            1280 => enc!(u64, VoxelType::F64),
            _ => unreachable!(),
        }
    }

    #[test]
    fn every_datatype_both_endiannesses_plain_and_gzip() {
        let d = tempfile::tempdir().unwrap();
        for code in [2, 4, 8, 16, 64, 256, 512, 768, 1024, 1280] {
            for big in [false, true] {
                for name in ["v.nii", "v.nii.gz"] {
                    let (want, bytes, vt) = typed(code, big);
                    let s = Spec {
                        big,
                        datatype: code,
                        ..Spec::default()
                    };
                    let p = s.write(d.path(), name, &bytes);
                    let v = read(&p, &ReadOptions::default())
                        .unwrap_or_else(|e| panic!("{code} {big} {name}: {e}"));
                    assert_eq!(v.dims, [2, 3, 2]);
                    assert_eq!(values(&v.samples), want, "{code} {big} {name}");
                    assert_eq!(v.samples.voxel_type(), vt);
                }
            }
        }
    }

    #[test]
    fn geometry_and_scaling() {
        let d = tempfile::tempdir().unwrap();
        let (_, bytes, _) = typed(4, true);
        // pixdim magnitudes, qform origin preferred over sform.
        let s = Spec {
            big: true,
            datatype: 4,
            dim: [5, 2, 3, 2, 1, 1, 1, 1],
            pixdim: [-1.0, 0.5, -2.0, 3.0],
            qform: 1,
            qoffset: [1.0, 2.0, 3.0],
            sform: 2,
            srow_t: [-90.0, -126.0, -72.0],
            slope: 2.0,
            inter: -1.0,
            ..Spec::default()
        };
        let p = s.write(d.path(), "g.nii.gz", &bytes);
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(v.spacing, [0.5, 2.0, 3.0]);
        assert_eq!(v.origin, [1.0, 2.0, 3.0]);
        let (raw, _, _) = typed(4, true);
        assert_eq!(v.samples.voxel_type(), VoxelType::F64);
        assert_eq!(
            values(&v.samples),
            raw.iter().map(|x| 2.0 * x - 1.0).collect::<Vec<_>>()
        );
        // sform only.
        let p = Spec {
            qform: 0,
            ..s.clone()
        }
        .write(d.path(), "s.nii", &bytes);
        assert_eq!(
            read(&p, &ReadOptions::default()).unwrap().origin,
            [-90.0, -126.0, -72.0]
        );
        // neither: origin 0; slope 0 and slope 1/inter 0 are identity (type kept).
        for (slope, inter) in [(0.0f32, 5.0f32), (1.0, 0.0), (f32::NAN, 3.0)] {
            let p = Spec {
                qform: 0,
                sform: 0,
                slope,
                inter,
                ..s.clone()
            }
            .write(d.path(), "n.nii", &bytes);
            let v = read(&p, &ReadOptions::default()).unwrap();
            assert_eq!(v.origin, [0.0; 3]);
            assert_eq!(v.samples.voxel_type(), VoxelType::I16);
            assert_eq!(values(&v.samples), raw);
        }
        // extensions between the header and vox_offset are skipped
        // (the header writes the 4 extension-flag bytes; 32 bytes of extension follow)
        let (raw8, b8, _) = typed(2, false);
        let mut data = vec![9u8; 32];
        data.extend(&b8);
        let p = Spec {
            vox_offset: 384.0,
            ..Spec::default()
        }
        .write(d.path(), "e.nii", &data);
        assert_eq!(
            values(&read(&p, &ReadOptions::default()).unwrap().samples),
            raw8
        );
        // load() builds a CC volume
        let v = load(&p, &LoadOptions::default()).unwrap();
        assert_eq!(v.dims(), [2, 3, 2]);
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let ok = [0u8; 12];
        let cases: Vec<(Spec, &[u8], &str)> = vec![
            (
                Spec {
                    sizeof_hdr: 540,
                    ..Spec::default()
                },
                &ok,
                "NIfTI-2",
            ),
            (
                Spec {
                    sizeof_hdr: 100,
                    ..Spec::default()
                },
                &ok,
                "not 348 in either byte order",
            ),
            (
                Spec {
                    magic: *b"ni1\0",
                    ..Spec::default()
                },
                &ok,
                "header/image pair",
            ),
            (
                Spec {
                    magic: *b"xyz\0",
                    ..Spec::default()
                },
                &ok,
                "'magic': is \"xyz\"",
            ),
            (
                Spec {
                    dim: [2, 4, 3, 1, 1, 1, 1, 1],
                    ..Spec::default()
                },
                &ok,
                "a 2D image",
            ),
            (
                Spec {
                    dim: [9, 4, 3, 1, 1, 1, 1, 1],
                    ..Spec::default()
                },
                &ok,
                "dim[0] is 9",
            ),
            (
                Spec {
                    dim: [3, 2, 0, 2, 1, 1, 1, 1],
                    ..Spec::default()
                },
                &ok,
                "dim[2] is 0",
            ),
            (
                Spec {
                    dim: [3, 2, -3, 2, 1, 1, 1, 1],
                    ..Spec::default()
                },
                &ok,
                "dim[2] is -3",
            ),
            (
                Spec {
                    dim: [4, 2, 3, 1, 2, 1, 1, 1],
                    ..Spec::default()
                },
                &ok,
                "4D series of 2 volumes",
            ),
            (
                Spec {
                    dim: [5, 2, 3, 1, 1, 3, 1, 1],
                    ..Spec::default()
                },
                &ok,
                "3 values per voxel",
            ),
            (
                Spec {
                    dim: [3, 32767, 32767, 32767, 1, 1, 1, 1],
                    ..Spec::default()
                },
                &ok,
                "more than the 2147483647",
            ),
            (
                Spec {
                    datatype: 32,
                    ..Spec::default()
                },
                &ok,
                "datatype 32 (complex64)",
            ),
            (
                Spec {
                    datatype: 3,
                    ..Spec::default()
                },
                &ok,
                "3 is not a NIfTI-1 datatype",
            ),
            (
                Spec {
                    pixdim: [1.0, 1.0, 0.0, 1.0],
                    ..Spec::default()
                },
                &ok,
                "'pixdim[2]': is 0",
            ),
            (
                Spec {
                    pixdim: [1.0, 1.0, 1.0, f32::INFINITY],
                    ..Spec::default()
                },
                &ok,
                "'pixdim[3]': is inf",
            ),
            (
                Spec {
                    vox_offset: 100.0,
                    ..Spec::default()
                },
                &ok,
                "'vox_offset': is 100",
            ),
            (
                Spec {
                    vox_offset: 352.5,
                    ..Spec::default()
                },
                &ok,
                "'vox_offset': is 352.5",
            ),
            (
                Spec {
                    slope: 2.0,
                    inter: f32::NAN,
                    ..Spec::default()
                },
                &ok,
                "'scl_inter': is NaN",
            ),
            (
                Spec {
                    qform: 1,
                    qoffset: [f32::INFINITY, 0.0, 0.0],
                    ..Spec::default()
                },
                &ok,
                "not finite",
            ),
            (Spec::default(), &ok[..11], "need 364 bytes, got 363"),
            (Spec::default(), &[0u8; 13], "data too long"),
            (
                Spec {
                    vox_offset: 1000.0,
                    ..Spec::default()
                },
                &ok,
                "need 1012 bytes, got 364",
            ),
        ];
        for (i, (s, data, want)) in cases.iter().enumerate() {
            for name in [format!("bad{i}.nii"), format!("bad{i}.nii.gz")] {
                let p = s.write(d.path(), &name, data);
                let m = err(&p);
                assert!(m.contains(want), "{name}: {m}");
            }
        }
        // Short files, a corrupt gzip stream.
        let p = d.path().join("short.nii");
        std::fs::write(&p, [0u8; 100]).unwrap();
        assert!(err(&p).contains("NIfTI-1 header fields need 348 bytes, got 100"));
        let p = d.path().join("corrupt.nii.gz");
        std::fs::write(&p, b"\x1f\x8b\x08\x00garbage garbage").unwrap();
        assert!(err(&p).contains("gzip data is corrupt"));
        let good = Spec::default().write(d.path(), "t.nii.gz", &ok);
        let b = std::fs::read(&good).unwrap();
        let p = d.path().join("trunc.nii.gz");
        std::fs::write(&p, &b[..b.len() - 10]).unwrap();
        err(&p);
        // NaN samples are a volume error naming the file.
        let nan: Vec<u8> = (0..12).flat_map(|_| f32::NAN.to_le_bytes()).collect();
        let p = Spec {
            datatype: 16,
            ..Spec::default()
        }
        .write(d.path(), "nan.nii", &nan);
        let m = load(&p, &LoadOptions::default()).unwrap_err().to_string();
        assert!(
            m.starts_with(&p.display().to_string()) && m.contains("non-finite"),
            "{m}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..800)) {
            let _ = read_from(&bytes[..], "random.nii", bytes.len() as u64, false, &ReadOptions::default());
        }

        #[test]
        fn mutated_headers_never_panic(
            edits in proptest::collection::vec((0usize..352, any::<u8>()), 1..8),
            big in any::<bool>(),
            extra in 0usize..40,
        ) {
            let mut b = Spec { big, datatype: 4, ..Spec::default() }.header();
            for (pos, byte) in edits {
                b[pos] = byte;
            }
            b.extend(std::iter::repeat_n(3u8, 24 + extra));
            let _ = read_from(&b[..], "mutated.nii", b.len() as u64, false, &ReadOptions::default());
        }
    }
}
