//! NRRD writer, for CC volumes and for the bravais BCC/FCC format.
//!
//! bravais writes NRRD because other tools open it (Teem's `unu`, 3D Slicer, ITK, pynrrd) and
//! its key/value pairs carry what a BCC or FCC volume needs beyond an array. The format, as
//! [`write_nrrd`] writes it and [`super::nrrd`] reads it:
//!
//! ```text
//! NRRD0005
//! # bravais 0.1.0: bcc volume, separate storage
//! type: uint16
//! dimension: 4
//! sizes: 64 64 64 2                       (separate: x y z coset;  interleaved: coset x y z)
//! space dimension: 3
//! space directions: (h,0,0) (0,h,0) (0,0,h) none
//! space origin: (x0,y0,z0)
//! kinds: space space space list          (interleaved: list space space space)
//! endian: little
//! encoding: raw                           (or gzip)
//! data file: name.raw                     (detached `.nhdr` only; attached data follow the blank line)
//! bravais.version:=1
//! bravais.lattice:=bcc                    (cc, bcc or fcc)
//! bravais.storage:=separate               (separate or interleaved)
//! bravais.coset_spacing:=h
//! bravais.coset_offsets:=(0,0,0) (0.5,0.5,0.5)
//! bravais.origin:=(x0,y0,z0)
//! bravais.coefficients:=quintic-box-spline (only in a file of spline coefficients)
//! bravais.sample_range:=lo hi             (with it: the raw range of the samples they replace)
//! ```
//!
//! Sample `(i, j, k)` of coset `c` lies at `origin + h·((i, j, k) + o_c)` along the axis
//! directions, with the coset offsets `o_c` of [`crate::lattice::Lattice::offsets`] (in units of
//! the coset spacing `h`, listed in `bravais.coset_offsets` for readers without bravais). The
//! coset axis is the slowest axis for separate storage (one block per coset) and the fastest for
//! interleaved storage. The standard fields (`sizes`, `space directions`, `space origin`) are the
//! source of truth; the bravais keys must agree with them, and the reader checks that they do.
//! A CC volume is a plain 3D NRRD (with `bravais.lattice:=cc`). A file that
//! `bravais convert --prefilter SPLINE` wrote holds the spline's coefficients, not samples of
//! the field: `bravais.coefficients` names the spline (only that filter reconstructs the file)
//! and `bravais.sample_range` the range that normalises it, the one of the samples it was
//! solved from.
//!
//! Samples are written in their own type (64-bit integers were read as `f64` and are written as
//! `double`), little-endian, so reading a written file gives back the same samples bit for bit.
//! Every file is written to a temporary name and renamed into place ([`crate::atomic`]); a
//! detached header and its data file are both written to temporaries first and then renamed
//! together, data first, with interrupts held off ([`crate::atomic::commit`]), so an
//! interrupted `convert` leaves the old pair or the new one; a failure removes both.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use flate2::Compression;
use flate2::write::GzEncoder;

use super::{IoError, RawVolume};
use crate::atomic;
use crate::lattice::Lattice;
use crate::volume::{Layout, RawSamples};

/// How [`write_nrrd`] encodes the data.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// gzip-compress the data (level 6).
    pub gzip: bool,
}

/// The Teem type name of the samples.
fn type_name(s: &RawSamples) -> &'static str {
    match s {
        RawSamples::U8(_) => "uint8",
        RawSamples::I8(_) => "int8",
        RawSamples::U16(_) => "uint16",
        RawSamples::I16(_) => "int16",
        RawSamples::U32(_) => "uint32",
        RawSamples::I32(_) => "int32",
        RawSamples::F32(_) => "float",
        RawSamples::F64(_) | RawSamples::Rescaled(_) => "double",
    }
}

fn vector(v: [f64; 3]) -> String {
    format!("({},{},{})", v[0], v[1], v[2])
}

/// The header text, up to and including the blank line that ends it.
fn header(vol: &RawVolume, gzip: bool, data_file: Option<&str>) -> String {
    let n = vol.lattice.cosets();
    let bcc_fcc = vol.lattice != Lattice::Cc;
    let d = vol.dims;
    let mut h = String::from("NRRD0005\n");
    h += &format!(
        "# bravais {}: {} volume{}\n",
        env!("CARGO_PKG_VERSION"),
        vol.lattice,
        if bcc_fcc {
            format!(", {} storage", vol.layout)
        } else {
            String::new()
        }
    );
    h += &format!("type: {}\n", type_name(&vol.samples));
    let dirs: Vec<String> = (0..3)
        .map(|a| vector(vol.direction[a].map(|c| c * vol.spacing[a])))
        .collect();
    let space = format!("{} {} {}", dirs[0], dirs[1], dirs[2]);
    let (sizes, directions, kinds) = match (bcc_fcc, vol.layout) {
        (false, _) => (
            format!("{} {} {}", d[0], d[1], d[2]),
            space,
            "space space space",
        ),
        (true, Layout::Separate) => (
            format!("{} {} {} {n}", d[0], d[1], d[2]),
            format!("{space} none"),
            "space space space list",
        ),
        (true, Layout::Interleaved) => (
            format!("{n} {} {} {}", d[0], d[1], d[2]),
            format!("none {space}"),
            "list space space space",
        ),
    };
    h += &format!("dimension: {}\n", if bcc_fcc { 4 } else { 3 });
    h += &format!("sizes: {sizes}\n");
    // The patient frame is RAS+ in bravais (`frame::Space`), which NRRD names; other frames
    // are physical space without anatomical axes.
    h += if vol.space.is_patient() {
        "space: right-anterior-superior\n"
    } else {
        "space dimension: 3\n"
    };
    h += &format!("space directions: {directions}\n");
    h += &format!("space origin: {}\n", vector(vol.origin));
    h += &format!("kinds: {kinds}\n");
    h += "endian: little\n";
    h += &format!("encoding: {}\n", if gzip { "gzip" } else { "raw" });
    if let Some(f) = data_file {
        h += &format!("data file: {f}\n");
    }
    h += "bravais.version:=1\n";
    h += &format!("bravais.lattice:={}\n", vol.lattice);
    if bcc_fcc {
        h += &format!("bravais.storage:={}\n", vol.layout);
        h += &format!("bravais.coset_spacing:={}\n", vol.spacing[0]);
        let offs: Vec<String> = vol
            .lattice
            .offsets()
            .iter()
            .map(|o| vector(o.map(f64::from)))
            .collect();
        h += &format!("bravais.coset_offsets:={}\n", offs.join(" "));
        h += &format!("bravais.origin:={}\n", vector(vol.origin));
    }
    if let Some(c) = &vol.coefficients {
        h += &format!("bravais.coefficients:={}\n", c.spline);
        h += &format!(
            "bravais.sample_range:={} {}\n",
            c.sample_range.0, c.sample_range.1
        );
    }
    h += "\n";
    h
}

/// Writes the samples little-endian, in chunks.
fn write_samples(w: &mut dyn Write, s: &RawSamples) -> io::Result<()> {
    macro_rules! put {
        ($v:expr) => {{
            for chunk in $v.chunks(1 << 16) {
                let mut buf = Vec::with_capacity(chunk.len() * std::mem::size_of_val(&chunk[0]));
                for x in chunk {
                    buf.extend_from_slice(&x.to_le_bytes());
                }
                w.write_all(&buf)?;
            }
            Ok(())
        }};
    }
    match s {
        RawSamples::U8(v) => w.write_all(v),
        RawSamples::I8(v) => put!(v),
        RawSamples::U16(v) => put!(v),
        RawSamples::I16(v) => put!(v),
        RawSamples::U32(v) => put!(v),
        RawSamples::I32(v) => put!(v),
        RawSamples::F32(v) => put!(v),
        RawSamples::F64(v) => put!(v),
        // NRRD has no rescale: the values, as f64.
        RawSamples::Rescaled(_) => put!((0..s.len()).map(|i| s.get(i)).collect::<Vec<f64>>()),
    }
}

/// Writes the data, gzip-compressed when asked.
fn write_data(w: &mut dyn Write, s: &RawSamples, gzip: bool) -> io::Result<()> {
    if gzip {
        let mut z = GzEncoder::new(w, Compression::new(6));
        write_samples(&mut z, s)?;
        z.finish()?;
        Ok(())
    } else {
        write_samples(w, s)
    }
}

/// The data file a detached header at `path` (`NAME.nhdr`) points to: `NAME.raw` or
/// `NAME.raw.gz`, beside it.
pub fn data_file_for(path: &Path, gzip: bool) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}.raw{}", if gzip { ".gz" } else { "" }))
}

/// Writes `vol` as NRRD: attached data for `.nrrd`, a detached header for `.nhdr` (its data in
/// [`data_file_for`]). Samples in `vol` are in file order: coset-major for separate storage,
/// coset-fastest for interleaved ([`RawVolume::layout`]).
pub fn write_nrrd(path: &Path, vol: &RawVolume, opts: &WriteOptions) -> Result<(), IoError> {
    let file = path.display().to_string();
    let werr = |f: &Path| {
        let f = f.display().to_string();
        move |source| IoError::Write { file: f, source }
    };
    let expected = vol.dims.iter().product::<usize>() * vol.lattice.cosets();
    if vol.samples.len() != expected {
        return Err(IoError::Write {
            file,
            source: io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{} samples for dims {:?} × {} cosets (a bravais bug)",
                    vol.samples.len(),
                    vol.dims,
                    vol.lattice.cosets()
                ),
            ),
        });
    }
    let detached = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("nhdr"));
    if detached {
        let data = data_file_for(path, opts.gzip);
        let name = data
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        // Both files are written to temporaries, then renamed together, data first
        // (`atomic::commit`): an interruption leaves the old pair or the new one.
        let staged_data = atomic::stage(&data, |w| write_data(w, &vol.samples, opts.gzip))
            .map_err(werr(&data))?;
        let h = header(vol, opts.gzip, Some(&name));
        let staged_header =
            atomic::stage(path, |w| w.write_all(h.as_bytes())).map_err(werr(path))?;
        atomic::commit(vec![staged_data, staged_header]).map_err(werr(path))
    } else {
        let h = header(vol, opts.gzip, None);
        atomic::write_with(path, |w| {
            w.write_all(h.as_bytes())?;
            write_data(w, &vol.samples, opts.gzip)
        })
        .map_err(werr(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::io::{ReadOptions, nrrd};

    fn same(a: &RawVolume, b: &RawVolume) {
        assert_eq!(a.lattice, b.lattice);
        assert_eq!(a.layout, b.layout);
        assert_eq!(a.dims, b.dims);
        assert_eq!(a.spacing, b.spacing);
        assert_eq!(a.origin, b.origin);
        assert_eq!(a.direction, b.direction);
        assert_eq!(a.space.is_patient(), b.space.is_patient());
        assert_eq!(a.coefficients, b.coefficients);
        assert_eq!(a.samples.voxel_type(), b.samples.voxel_type());
        assert_eq!(a.samples.len(), b.samples.len());
        for i in 0..a.samples.len() {
            assert_eq!(
                a.samples.get(i).to_bits(),
                b.samples.get(i).to_bits(),
                "sample {i}"
            );
        }
    }

    fn all_types(n: usize) -> Vec<RawSamples> {
        let f = |i: usize| (i * 7919 % 1000) as f64 - 300.0;
        vec![
            RawSamples::U8((0..n).map(|i| (i * 37 % 256) as u8).collect()),
            RawSamples::I8((0..n).map(|i| (i * 37 % 256) as u8 as i8).collect()),
            RawSamples::U16((0..n).map(|i| (i * 7919 % 65536) as u16).collect()),
            RawSamples::I16((0..n).map(|i| f(i) as i16).collect()),
            RawSamples::U32(
                (0..n)
                    .map(|i| (i as u32).wrapping_mul(2_654_435_761))
                    .collect(),
            ),
            RawSamples::I32(
                (0..n)
                    .map(|i| (i as i32).wrapping_mul(-1_640_531_527))
                    .collect(),
            ),
            RawSamples::F32((0..n).map(|i| f(i) as f32 / 3.0).collect()),
            RawSamples::F64((0..n).map(|i| f(i) / 7.0 + 1e-300).collect()),
        ]
    }

    #[test]
    fn every_type_lattice_layout_and_encoding_round_trips_bit_for_bit() {
        let d = tempfile::tempdir().unwrap();
        let dims = [5, 4, 3];
        let (s, c) = 0.4f64.sin_cos();
        for lattice in Lattice::ALL {
            for layout in [Layout::Separate, Layout::Interleaved] {
                let n = dims.iter().product::<usize>() * lattice.cosets();
                for samples in all_types(n) {
                    for gzip in [false, true] {
                        for ext in ["nrrd", "nhdr"] {
                            let spacing = if lattice == Lattice::Cc {
                                [0.5, 1.25, 3.0]
                            } else {
                                [0.7; 3]
                            };
                            let v = RawVolume {
                                lattice,
                                layout: if lattice == Lattice::Cc {
                                    Layout::Separate
                                } else {
                                    layout
                                },
                                dims,
                                spacing,
                                origin: [-1.5, 0.1, 1e-7],
                                direction: [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, -1.0]],
                                space: crate::volume::frame::Space::Patient { from: "test" },
                                units: None,
                                windows: Vec::new(),
                                samples: samples.clone(),
                                frames: crate::volume::Frames::ONE,
                                coefficients: (gzip && ext == "nhdr").then(|| {
                                    super::super::CoefficientsOf {
                                        spline: "a-spline".into(),
                                        sample_range: (-1.5, 1e-7),
                                    }
                                }),
                                notes: Vec::new(),
                            };
                            let p = d.path().join(format!("v.{ext}"));
                            write_nrrd(&p, &v, &WriteOptions { gzip }).unwrap();
                            let back = nrrd::read(&p, &ReadOptions::default())
                                .unwrap_or_else(|e| panic!("{e}"));
                            let mut want = v.clone();
                            // the reader normalises direction vectors; c, s are already unit
                            want.direction = back.direction;
                            same(&want, &back);
                            for a in 0..3 {
                                for k in 0..3 {
                                    assert!(
                                        (back.direction[a][k] - v.direction[a][k]).abs() < 1e-15
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
        // nothing but the outputs is left behind
        let mut names: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["v.nhdr", "v.nrrd", "v.raw", "v.raw.gz"]);
    }

    #[test]
    fn bravais_keys_must_agree_with_the_standard_fields() {
        let d = tempfile::tempdir().unwrap();
        let v = RawVolume {
            lattice: Lattice::Bcc,
            layout: Layout::Separate,
            dims: [3, 2, 2],
            spacing: [1.0; 3],
            origin: [0.0; 3],
            direction: crate::volume::frame::IDENTITY,
            space: crate::volume::frame::Space::Index,
            units: None,
            windows: Vec::new(),
            samples: RawSamples::U8(vec![0; 24]),
            frames: crate::volume::Frames::ONE,
            coefficients: Some(super::super::CoefficientsOf {
                spline: "quintic-box-spline".into(),
                sample_range: (0.0, 1.0),
            }),
            notes: Vec::new(),
        };
        let p = d.path().join("b.nhdr");
        write_nrrd(&p, &v, &WriteOptions::default()).unwrap();
        let h = std::fs::read_to_string(&p).unwrap();
        for (from, to, needle) in [
            (
                "bravais.coset_spacing:=1",
                "bravais.coset_spacing:=2",
                "coset_spacing",
            ),
            ("bravais.lattice:=bcc", "bravais.lattice:=fcc", "cosets"),
            (
                "bravais.lattice:=bcc",
                "bravais.lattice:=hcp",
                "unknown lattice",
            ),
            (
                "bravais.storage:=separate",
                "bravais.storage:=interleaved",
                "cosets",
            ),
            (
                "bravais.origin:=(0,0,0)",
                "bravais.origin:=(0,0,1)",
                "space origin",
            ),
            ("dimension: 4", "dimension: 3", "dimension"),
            (
                "bravais.sample_range:=0 1",
                "bravais.sample_range:=1 zero",
                "sample_range",
            ),
            (
                "bravais.sample_range:=0 1",
                "bravais.sample_range:=2 1",
                "sample_range",
            ),
            ("bravais.sample_range:=0 1\n", "", "sample_range"),
            (
                "bravais.coefficients:=quintic-box-spline\n",
                "",
                "coefficients",
            ),
        ] {
            assert!(h.contains(from), "{h}");
            let bad = d.path().join("bad.nhdr");
            std::fs::write(&bad, h.replace(from, to)).unwrap();
            let e = nrrd::read(&bad, &ReadOptions::default())
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(needle) && e.starts_with(&bad.display().to_string()),
                "{to}: {e}"
            );
        }
    }
}
