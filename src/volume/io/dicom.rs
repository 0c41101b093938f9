//! DICOM reader: a folder of slice files (one series), a list of files, or one file
//! (single-frame or multi-frame), parsed with `dicom-object` and decoded with `dicom-pixeldata`.
//!
//! Rules (sections of the DICOM standard, PS3.3 unless said otherwise):
//!
//! * Files: a folder means its regular files (not its subfolders) that carry the Part 10 marker
//!   `DICM` at byte 128 (PS3.10 7.1), whatever their names; other files there are skipped. A file
//!   given by name must carry the marker too. Several series in one folder (SeriesInstanceUID,
//!   C.7.3.1) are listed in an error unless [`ReadOptions::series`] picks one by UID or by its
//!   0-based index in that list (series ordered by SeriesNumber, then UID).
//! * Samples: SamplesPerPixel must be 1 (colour is refused); BitsAllocated 8, 16 or 32,
//!   PixelRepresentation 0 (unsigned) or 1 (two's complement), the value in the low BitsStored
//!   bits (masked, and sign-extended when signed: PS3.5 8.1.1, as pydicom does). Unscaled
//!   samples keep that integer type; when any frame's RescaleSlope/RescaleIntercept (C.11.1.1.2,
//!   Modality LUT) is not 1/0, every sample becomes `slope·v + intercept` as `f64`, per frame.
//!   RT Dose's DoseGridScaling is not applied (pydicom's `pixel_array` does not either).
//! * Transfer syntaxes: those `dicom-pixeldata` decodes without C libraries: implicit and
//!   explicit VR little endian, explicit VR big endian, deflated, RLE lossless, and JPEG
//!   baseline, extended and lossless (the pure-Rust `jpeg-decoder`). JPEG-LS, JPEG 2000 and
//!   JPEG XL are refused naming the syntax.
//! * Geometry, Image Plane module (C.7.6.2): x = columns (fastest), y = rows, z = the slices.
//!   ImageOrientationPatient gives the row direction (along a row, i.e. the x axis) and then the
//!   column direction (y); the slice normal is `n = row × col`. Slices are sorted by
//!   `ImagePositionPatient · n`; two at one position are an error. The z spacing is the median
//!   step between sorted positions (SliceThickness is not a spacing); a step that differs from
//!   it by more than 1 % is refused, naming both positions: about a whole multiple of it means
//!   missing slices, anything else uneven spacing (bravais does not resample). PixelSpacing is
//!   `[row spacing, column spacing]` = `[dy, dx]`. The z direction is the unit vector from the
//!   first to the last position: `n` for an ordinary stack, a sheared axis for a gantry-tilted
//!   one (the renderer then uses the nearest rotation, [`RawVolume::shear_deg`]); its spacing is
//!   the median step along `n` divided by the cosine between the two. The origin is the first
//!   sorted slice's ImagePositionPatient.
//! * World space: DICOM's patient coordinates are LPS+ (x to the patient's left, y posterior, z
//!   superior, in mm); the reader turns origin and axes into bravais' patient frame RAS+
//!   ([`frame::Space`]) by `(x, y, z) ↦ (−x, −y, z)`, so a series and the NIfTI, NRRD or
//!   MetaImage file of the same scan share their world coordinates. A file with neither
//!   ImageOrientationPatient nor ImagePositionPatient (secondary capture) stays in index space.
//! * Multi-frame objects: the enhanced ones (C.7.6.16, Multi-frame Functional Groups) take each
//!   frame's position from PerFrameFunctionalGroupsSequence → PlanePositionSequence, and
//!   orientation, pixel spacing and rescale from PlaneOrientationSequence, PixelMeasuresSequence
//!   and PixelValueTransformationSequence, per frame or else from
//!   SharedFunctionalGroupsSequence; the frames are then sorted and checked like slice files.
//!   RT Dose (C.8.8.3.2) places frame `k` at `ImagePositionPatient + (g_k − g_0)·n` with
//!   `g` = GridFrameOffsetVector. A multi-frame object with no frame positions at all keeps the
//!   file's frame order, spacing SpacingBetweenSlices, else SliceThickness, else 1; so does a
//!   single slice for its z spacing. Several multi-frame files in one series are refused.
//! * Missing attributes: ImageOrientationPatient absent means the identity orientation, absent
//!   PixelSpacing means 1 mm; several slice files without ImagePositionPatient are refused, since
//!   their order would be a guess.
//! * Sizes are checked against [`ReadOptions::max_bytes`] from the headers before any pixel data
//!   is read ([`check_size`]); each file's decoded frames must have exactly
//!   `Rows·Columns·frames·BitsAllocated/8` bytes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use dicom_core::Tag;
use dicom_core::header::HasLength;
use dicom_dictionary_std::tags;
use dicom_encoding::TransferSyntaxIndex;
use dicom_object::{InMemDicomObject, OpenFileOptions};
use dicom_pixeldata::PixelDecoder;
use dicom_transfer_syntax_registry::TransferSyntaxRegistry;

use super::decode::malformed;
use super::{Elem, IoError, RawVolume, ReadOptions, Space, check_size};
use crate::volume::{RawSamples, frame};

/// Relative tolerance on slice steps (1 % of the spacing).
const STEP_TOLERANCE: f64 = 0.01;

/// Whether `path` is a file with the DICOM Part 10 marker `DICM` at byte 128.
pub fn has_marker(path: &Path) -> bool {
    let mut head = [0u8; 132];
    File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head[128..] == b"DICM"
}

/// One series of a folder, as `bravais info` lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesInfo {
    /// SeriesInstanceUID (empty when the files have none).
    pub uid: String,
    /// Modality (CT, MR, …).
    pub modality: String,
    /// SeriesDescription.
    pub description: String,
    /// Files of the series.
    pub files: usize,
    /// Columns, rows and slices (frames of all files).
    pub dims: [usize; 3],
}

/// What one file's header says (everything but the pixel data).
#[derive(Clone, Debug)]
struct Header {
    path: PathBuf,
    series: String,
    series_number: Option<i64>,
    modality: String,
    description: String,
    rows: usize,
    cols: usize,
    frames: usize,
    bits: u16,
    /// BitsStored (the value bits of each sample).
    bits_stored: u16,
    signed: bool,
    /// Row and column direction cosines.
    orientation: Option<[f64; 6]>,
    /// `[dy, dx]`.
    pixel_spacing: Option<[f64; 2]>,
    /// SpacingBetweenSlices, else SliceThickness.
    thickness: Option<f64>,
    /// One entry per frame: position, slope, intercept.
    frame: Vec<FrameInfo>,
}

#[derive(Clone, Copy, Debug)]
struct FrameInfo {
    position: Option<[f64; 3]>,
    slope: f64,
    intercept: f64,
}

fn name(p: &Path) -> String {
    p.display().to_string()
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = dot(v, v).sqrt();
    (l.is_finite() && l > 1e-9).then(|| v.map(|c| c / l))
}

/// The numbers of `tag` in `obj` (`None` when absent or empty); wrong counts or text that is
/// not a number are errors naming the attribute.
fn numbers(
    file: &Path,
    obj: &InMemDicomObject,
    tag: Tag,
    what: &str,
    count: usize,
) -> Result<Option<Vec<f64>>, IoError> {
    let Some(e) = obj.element_opt(tag).ok().flatten() else {
        return Ok(None);
    };
    if e.is_empty() {
        return Ok(None);
    }
    let v = e
        .to_multi_float64()
        .map_err(|err| malformed(&name(file), what, format!("is not numeric ({err})")))?;
    if v.len() != count || v.iter().any(|x| !x.is_finite()) {
        return Err(malformed(
            &name(file),
            what,
            format!(
                "has {} values {v:?}; it needs {count} finite numbers",
                v.len()
            ),
        ));
    }
    Ok(Some(v))
}

fn number(
    file: &Path,
    obj: &InMemDicomObject,
    tag: Tag,
    what: &str,
) -> Result<Option<f64>, IoError> {
    Ok(numbers(file, obj, tag, what, 1)?.map(|v| v[0]))
}

fn text(obj: &InMemDicomObject, tag: Tag) -> String {
    obj.element_opt(tag)
        .ok()
        .flatten()
        .and_then(|e| e.to_str().ok().map(|s| s.trim().to_string()))
        .unwrap_or_default()
}

fn uint(file: &Path, obj: &InMemDicomObject, tag: Tag, what: &str) -> Result<Option<u32>, IoError> {
    match obj.element_opt(tag).ok().flatten() {
        None => Ok(None),
        Some(e) if e.is_empty() => Ok(None),
        Some(e) => e
            .to_int::<u32>()
            .map(Some)
            .map_err(|err| malformed(&name(file), what, format!("is not a count ({err})"))),
    }
}

/// The items of sequence `tag` (empty when absent).
fn items(obj: &InMemDicomObject, tag: Tag) -> &[InMemDicomObject] {
    obj.element_opt(tag)
        .ok()
        .flatten()
        .and_then(|e| e.items())
        .unwrap_or(&[])
}

/// Attribute `attr` inside functional group `group` of frame `k`: the per-frame item first,
/// then the shared one (C.7.6.16.1).
fn group_numbers(
    file: &Path,
    obj: &InMemDicomObject,
    k: usize,
    group: Tag,
    attr: Tag,
    what: &str,
    count: usize,
) -> Result<Option<Vec<f64>>, IoError> {
    let per_frame = items(obj, tags::PER_FRAME_FUNCTIONAL_GROUPS_SEQUENCE).get(k);
    let shared = items(obj, tags::SHARED_FUNCTIONAL_GROUPS_SEQUENCE).first();
    for fg in per_frame.into_iter().chain(shared) {
        if let Some(item) = items(fg, group).first()
            && let Some(v) = numbers(file, item, attr, what, count)?
        {
            return Ok(Some(v));
        }
    }
    Ok(None)
}

/// Reads the header of `path` (up to the pixel data).
fn header(path: &Path) -> Result<Header, IoError> {
    let file = name(path);
    if !has_marker(path) {
        return Err(match std::fs::metadata(path) {
            Err(source) => IoError::Open { file, source },
            Ok(_) => malformed(
                &file,
                "byte 128",
                "has no 'DICM' marker, so this is not a DICOM Part 10 file (a DICOM file without the 128-byte preamble and meta header is not read); check the file, or convert it with e.g. dcmconv",
            ),
        });
    }
    let obj = OpenFileOptions::new()
        .read_until(tags::PIXEL_DATA)
        .open_file(path)
        .map_err(|e| {
            malformed(
                &file,
                "DICOM data set",
                format!("cannot be parsed ({e}); the file is truncated or corrupt"),
            )
        })?;
    let rows = uint(path, &obj, tags::ROWS, "Rows (0028,0010)")?;
    let cols = uint(path, &obj, tags::COLUMNS, "Columns (0028,0011)")?;
    let (Some(rows), Some(cols)) = (rows, cols) else {
        return Err(IoError::Unsupported {
            file,
            feature: "a DICOM object without an image (no Rows/Columns)".into(),
            hint: "open the image files of the series, not reports, structures or plans".into(),
        });
    };
    let spp = uint(
        path,
        &obj,
        tags::SAMPLES_PER_PIXEL,
        "SamplesPerPixel (0028,0002)",
    )?
    .unwrap_or(1);
    if spp != 1 {
        return Err(IoError::Unsupported {
            file,
            feature: format!(
                "colour image ({spp} samples per pixel, {})",
                text(&obj, tags::PHOTOMETRIC_INTERPRETATION)
            ),
            hint: "bravais renders scalar volumes; convert the series to greyscale first".into(),
        });
    }
    let bits = uint(
        path,
        &obj,
        tags::BITS_ALLOCATED,
        "BitsAllocated (0028,0100)",
    )?
    .unwrap_or(0);
    if ![8, 16, 32].contains(&bits) {
        return Err(IoError::Unsupported {
            file,
            feature: format!("BitsAllocated {bits}"),
            hint: "bravais reads 8-, 16- and 32-bit DICOM samples".into(),
        });
    }
    let signed = uint(
        path,
        &obj,
        tags::PIXEL_REPRESENTATION,
        "PixelRepresentation (0028,0103)",
    )?
    .unwrap_or(0)
        == 1;
    let frames = uint(
        path,
        &obj,
        tags::NUMBER_OF_FRAMES,
        "NumberOfFrames (0028,0008)",
    )?
    .unwrap_or(1)
    .max(1) as usize;
    let orientation = match numbers(
        path,
        &obj,
        tags::IMAGE_ORIENTATION_PATIENT,
        "ImageOrientationPatient (0020,0037)",
        6,
    )? {
        Some(v) => Some(v),
        None => group_numbers(
            path,
            &obj,
            0,
            tags::PLANE_ORIENTATION_SEQUENCE,
            tags::IMAGE_ORIENTATION_PATIENT,
            "PlaneOrientationSequence ImageOrientationPatient",
            6,
        )?,
    }
    .map(|v| [v[0], v[1], v[2], v[3], v[4], v[5]]);
    let pixel_spacing = match numbers(
        path,
        &obj,
        tags::PIXEL_SPACING,
        "PixelSpacing (0028,0030)",
        2,
    )? {
        Some(v) => Some(v),
        None => group_numbers(
            path,
            &obj,
            0,
            tags::PIXEL_MEASURES_SEQUENCE,
            tags::PIXEL_SPACING,
            "PixelMeasuresSequence PixelSpacing",
            2,
        )?,
    }
    .map(|v| [v[0], v[1]]);
    if let Some(s) = pixel_spacing
        && !(s[0] > 0.0 && s[1] > 0.0)
    {
        return Err(malformed(
            &file,
            "PixelSpacing (0028,0030)",
            format!("is {s:?}; both spacings must be positive"),
        ));
    }
    let thickness = number(
        path,
        &obj,
        tags::SPACING_BETWEEN_SLICES,
        "SpacingBetweenSlices (0018,0088)",
    )?
    .or(number(
        path,
        &obj,
        tags::SLICE_THICKNESS,
        "SliceThickness (0018,0050)",
    )?)
    .or(group_numbers(
        path,
        &obj,
        0,
        tags::PIXEL_MEASURES_SEQUENCE,
        tags::SLICE_THICKNESS,
        "PixelMeasuresSequence SliceThickness",
        1,
    )?
    .map(|v| v[0]))
    .map(f64::abs)
    .filter(|t| *t > 0.0);
    let ipp = numbers(
        path,
        &obj,
        tags::IMAGE_POSITION_PATIENT,
        "ImagePositionPatient (0020,0032)",
        3,
    )?;
    let slope = number(path, &obj, tags::RESCALE_SLOPE, "RescaleSlope (0028,1053)")?;
    let intercept = number(
        path,
        &obj,
        tags::RESCALE_INTERCEPT,
        "RescaleIntercept (0028,1052)",
    )?;
    let normal = orientation.and_then(|o| unit(cross([o[0], o[1], o[2]], [o[3], o[4], o[5]])));
    let offsets = numbers(
        path,
        &obj,
        tags::GRID_FRAME_OFFSET_VECTOR,
        "GridFrameOffsetVector (3004,000C)",
        frames,
    )
    .ok()
    .flatten();
    let mut frame = Vec::with_capacity(frames);
    for k in 0..frames {
        let position = match group_numbers(
            path,
            &obj,
            k,
            tags::PLANE_POSITION_SEQUENCE,
            tags::IMAGE_POSITION_PATIENT,
            "PlanePositionSequence ImagePositionPatient",
            3,
        )? {
            Some(v) if frames > 1 => Some(v),
            _ => match (&ipp, &offsets, normal) {
                (Some(p), Some(g), Some(n)) if frames > 1 => {
                    let d = g[k] - g[0];
                    Some(vec![p[0] + d * n[0], p[1] + d * n[1], p[2] + d * n[2]])
                }
                (Some(p), _, _) if frames == 1 => Some(p.clone()),
                (None, _, _) if frames == 1 => group_numbers(
                    path,
                    &obj,
                    0,
                    tags::PLANE_POSITION_SEQUENCE,
                    tags::IMAGE_POSITION_PATIENT,
                    "PlanePositionSequence ImagePositionPatient",
                    3,
                )?,
                _ => None,
            },
        }
        .map(|v| [v[0], v[1], v[2]]);
        let fs = group_numbers(
            path,
            &obj,
            k,
            tags::PIXEL_VALUE_TRANSFORMATION_SEQUENCE,
            tags::RESCALE_SLOPE,
            "PixelValueTransformationSequence RescaleSlope",
            1,
        )?
        .map(|v| v[0]);
        let fi = group_numbers(
            path,
            &obj,
            k,
            tags::PIXEL_VALUE_TRANSFORMATION_SEQUENCE,
            tags::RESCALE_INTERCEPT,
            "PixelValueTransformationSequence RescaleIntercept",
            1,
        )?
        .map(|v| v[0]);
        frame.push(FrameInfo {
            position,
            slope: fs.or(slope).unwrap_or(1.0),
            intercept: fi.or(intercept).unwrap_or(0.0),
        });
    }
    // Frames without positions in a multi-frame object: the file's order (module doc).
    if frames > 1 && frame.iter().any(|f| f.position.is_none()) {
        frame.iter_mut().for_each(|f| f.position = None);
    }
    Ok(Header {
        path: path.to_path_buf(),
        series: text(&obj, tags::SERIES_INSTANCE_UID),
        series_number: obj
            .element_opt(tags::SERIES_NUMBER)
            .ok()
            .flatten()
            .and_then(|e| e.to_int::<i64>().ok()),
        modality: text(&obj, tags::MODALITY),
        description: text(&obj, tags::SERIES_DESCRIPTION),
        rows: rows as usize,
        cols: cols as usize,
        frames,
        bits: bits as u16,
        bits_stored: uint(path, &obj, tags::BITS_STORED, "BitsStored (0028,0101)")?
            .map_or(bits as u16, |b| b.clamp(1, bits) as u16),
        signed,
        orientation,
        pixel_spacing,
        thickness,
        frame,
    })
}

/// The DICOM files of `dir` (module doc), sorted by name.
fn folder_files(dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    let file = name(dir);
    let mut out = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|source| IoError::Open {
        file: file.clone(),
        source,
    })?;
    for e in entries {
        let p = e
            .map_err(|source| IoError::Read {
                file: file.clone(),
                source,
            })?
            .path();
        if p.is_file() && has_marker(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err(IoError::Unsupported {
            file,
            feature: "a folder without DICOM files (none has the 'DICM' marker at byte 128)".into(),
            hint: "give the folder that holds the series' slice files, or a volume file".into(),
        });
    }
    out.sort();
    Ok(out)
}

/// The headers of `files` grouped by series, in the order of [`SeriesInfo`] indices.
fn group(files: &[PathBuf]) -> Result<Vec<Vec<Header>>, IoError> {
    let mut by_uid: BTreeMap<(i64, String), Vec<Header>> = BTreeMap::new();
    for f in files {
        let h = header(f)?;
        by_uid
            .entry((h.series_number.unwrap_or(i64::MAX), h.series.clone()))
            .or_default()
            .push(h);
    }
    Ok(by_uid.into_values().collect())
}

fn info(series: &[Header]) -> SeriesInfo {
    let h = &series[0];
    SeriesInfo {
        uid: h.series.clone(),
        modality: h.modality.clone(),
        description: h.description.clone(),
        files: series.len(),
        dims: [h.cols, h.rows, series.iter().map(|s| s.frames).sum()],
    }
}

/// The series in `path` (a folder or one file), for `bravais info`.
pub fn list_series(path: &Path) -> Result<Vec<SeriesInfo>, IoError> {
    let files = if path.is_dir() {
        folder_files(path)?
    } else {
        vec![path.to_path_buf()]
    };
    Ok(group(&files)?.iter().map(|s| info(s)).collect())
}

/// One line per series for messages: `[i] UID 'description' (MODALITY, N files, X×Y×Z)`.
fn describe_series(all: &[Vec<Header>]) -> String {
    all.iter()
        .enumerate()
        .map(|(i, s)| {
            let s = info(s);
            format!(
                "[{i}] {} '{}' ({}, {} files, {}x{}x{})",
                s.uid, s.description, s.modality, s.files, s.dims[0], s.dims[1], s.dims[2]
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Picks the series `want` asks for (module doc).
fn select(
    label: &Path,
    mut all: Vec<Vec<Header>>,
    want: Option<&str>,
) -> Result<Vec<Header>, IoError> {
    let file = name(label);
    match want.map(str::trim) {
        None if all.len() == 1 => Ok(all.remove(0)),
        None => Err(IoError::Unsupported {
            file,
            feature: format!(
                "{} series in one folder: {}",
                all.len(),
                describe_series(&all)
            ),
            hint: "pick one with --series UID or --series INDEX".into(),
        }),
        Some(w) => {
            let pos = if !w.is_empty() && w.bytes().all(|b| b.is_ascii_digit()) {
                w.parse::<usize>().ok().filter(|&i| i < all.len())
            } else {
                all.iter().position(|s| s[0].series == w)
            };
            match pos {
                Some(i) => Ok(all.swap_remove(i)),
                None => Err(IoError::Unsupported {
                    file,
                    feature: format!(
                        "no series '{w}' here; the series are {}",
                        describe_series(&all)
                    ),
                    hint: "give --series one of these UIDs or indices".into(),
                }),
            }
        }
    }
}

/// One frame of the volume: file index, frame in that file, rescale.
struct Slot {
    file: usize,
    frame: usize,
    slope: f64,
    intercept: f64,
}

/// The frames in slice order with the series' spacing, origin and axis directions.
type Sorted = (Vec<Slot>, [f64; 3], [f64; 3], [[f64; 3]; 3]);

/// Sorts the frames of `series` and derives the geometry (module doc).
fn geometry(label: &Path, series: &[Header]) -> Result<Sorted, IoError> {
    let file = name(label);
    let h0 = &series[0];
    if series.len() > 1 && series.iter().any(|h| h.frames > 1) {
        return Err(IoError::Unsupported {
            file,
            feature: "a series of several multi-frame files".into(),
            hint: "open one multi-frame file at a time".into(),
        });
    }
    for h in series {
        if (h.rows, h.cols, h.bits, h.signed) != (h0.rows, h0.cols, h0.bits, h0.signed) {
            return Err(malformed(
                &name(&h.path),
                "Rows/Columns/BitsAllocated/PixelRepresentation",
                format!(
                    "are {}x{} {}-bit {}, but {} has {}x{} {}-bit {}; a series must have one image size and sample type",
                    h.cols,
                    h.rows,
                    h.bits,
                    if h.signed { "signed" } else { "unsigned" },
                    name(&h0.path),
                    h0.cols,
                    h0.rows,
                    h0.bits,
                    if h0.signed { "signed" } else { "unsigned" }
                ),
            ));
        }
        let same = match (h.orientation, h0.orientation) {
            (Some(a), Some(b)) => a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-4),
            (a, b) => a.is_none() && b.is_none(),
        };
        if !same {
            return Err(malformed(
                &name(&h.path),
                "ImageOrientationPatient (0020,0037)",
                format!(
                    "is {:?}, but {} has {:?}; the slices of a series must share one orientation",
                    h.orientation,
                    name(&h0.path),
                    h0.orientation
                ),
            ));
        }
    }
    let o = h0.orientation.unwrap_or([1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let bad_iop = || {
        malformed(
            &name(&h0.path),
            "ImageOrientationPatient (0020,0037)",
            format!("is {o:?}: the row and column directions must be non-zero and not parallel"),
        )
    };
    let row = unit([o[0], o[1], o[2]]).ok_or_else(bad_iop)?;
    let col = unit([o[3], o[4], o[5]]).ok_or_else(bad_iop)?;
    let normal = unit(cross(row, col)).ok_or_else(bad_iop)?;
    let [dy, dx] = h0.pixel_spacing.unwrap_or([1.0, 1.0]);
    let mut frames: Vec<(Option<[f64; 3]>, Slot)> = series
        .iter()
        .enumerate()
        .flat_map(|(i, h)| {
            h.frame.iter().enumerate().map(move |(k, f)| {
                (
                    f.position,
                    Slot {
                        file: i,
                        frame: k,
                        slope: f.slope,
                        intercept: f.intercept,
                    },
                )
            })
        })
        .collect();
    let fallback = h0.thickness.unwrap_or(1.0);
    if frames.len() == 1 || frames.iter().all(|f| f.0.is_none()) && series.len() == 1 {
        let origin = frames[0].0.unwrap_or([0.0; 3]);
        let slots = frames.into_iter().map(|f| f.1).collect();
        return Ok((slots, [dx, dy, fallback], origin, [row, col, normal]));
    }
    if let Some(f) = frames.iter().find(|f| f.0.is_none()) {
        return Err(malformed(
            &name(&series[f.1.file].path),
            "ImagePositionPatient (0020,0032)",
            "is missing; the slices of a series cannot be ordered without it",
        ));
    }
    let pos = |f: &(Option<[f64; 3]>, Slot)| f.0.unwrap_or_default();
    frames.sort_by(|a, b| dot(pos(a), normal).total_cmp(&dot(pos(b), normal)));
    let along: Vec<f64> = frames.iter().map(|f| dot(pos(f), normal)).collect();
    let mut steps: Vec<f64> = along.windows(2).map(|w| w[1] - w[0]).collect();
    let at = |i: usize| {
        let s = &frames[i].1;
        if series.len() > 1 {
            name(&series[s.file].path)
        } else {
            format!("frame {}", s.frame + 1)
        }
    };
    if let Some(i) = steps
        .iter()
        .position(|s| *s <= 1e-6 * (along[along.len() - 1] - along[0]).abs().max(1e-3))
    {
        return Err(malformed(
            &at(i + 1),
            "ImagePositionPatient (0020,0032)",
            format!(
                "is at the same position along the slice normal ({:.4} mm) as {}; remove the duplicate slice",
                along[i + 1],
                at(i)
            ),
        ));
    }
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let spacing = sorted[sorted.len() / 2];
    for (i, s) in steps.iter_mut().enumerate() {
        if (*s - spacing).abs() > STEP_TOLERANCE * spacing {
            let k = *s / spacing;
            let what = if k > 1.5 && (k - k.round()).abs() <= STEP_TOLERANCE * k.round() {
                format!("{} missing slice(s)", k.round() as i64 - 1)
            } else {
                "uneven slice spacing".to_string()
            };
            return Err(IoError::Unsupported {
                file,
                feature: format!(
                    "{what}: slice positions {:.4} and {:.4} mm along the normal ({} and {}) are {:.4} mm apart, but the series' spacing is {:.4} mm",
                    along[i], along[i + 1], at(i), at(i + 1), s, spacing
                ),
                hint: "bravais does not resample; supply the missing slices or open an evenly spaced part of the series".into(),
            });
        }
    }
    let first = pos(&frames[0]);
    let last = pos(&frames[frames.len() - 1]);
    let zdir = unit([last[0] - first[0], last[1] - first[1], last[2] - first[2]]).unwrap_or(normal);
    let dz = spacing / dot(zdir, normal);
    Ok((
        frames.into_iter().map(|f| f.1).collect(),
        [dx, dy, dz],
        first,
        [row, col, zdir],
    ))
}

/// The transfer syntax's name for messages.
fn syntax_name(uid: &str) -> String {
    let uid = uid.trim_end_matches(['\0', ' ']);
    TransferSyntaxRegistry.get(uid).map_or_else(
        || format!("transfer syntax {uid}"),
        |ts| format!("{} ({uid})", ts.name()),
    )
}

/// Decodes every frame of `path` into native-endian bytes.
fn pixels(path: &Path, expected: usize, frames: usize, bits: u16) -> Result<Vec<u8>, IoError> {
    let file = name(path);
    let obj = OpenFileOptions::new().open_file(path).map_err(|e| {
        malformed(
            &file,
            "DICOM data set",
            format!("cannot be parsed ({e}); the file is truncated or corrupt"),
        )
    })?;
    let ts = obj.meta().transfer_syntax().to_string();
    let supported = TransferSyntaxRegistry
        .get(ts.trim_end_matches(['\0', ' ']))
        .is_some_and(|t| t.can_decode_all());
    if !supported {
        return Err(IoError::Unsupported {
            file,
            feature: syntax_name(&ts),
            hint: "bravais decodes uncompressed, deflated, RLE and JPEG (baseline, extended, lossless) DICOM; decompress the series first, e.g. with gdcmconv --raw or dcmdjpeg".into(),
        });
    }
    let decoded = obj.decode_pixel_data().map_err(|e| {
        malformed(
            &file,
            "PixelData (7FE0,0010)",
            format!(
                "cannot be decoded as {} ({e}); the file is truncated or corrupt, or encoded in a way bravais cannot decode (decompress it first, e.g. with gdcmconv --raw)",
                syntax_name(&ts)
            ),
        )
    })?;
    let data = decoded.data();
    if data.len() < expected {
        return Err(IoError::TooShort {
            file,
            what: "the pixel data".into(),
            expected: expected as u64,
            got: data.len() as u64,
        });
    }
    // Odd-length data are padded to an even length (PS3.5 8.1.1), and some writers pad more;
    // like pydicom, trailing bytes short of one more frame are ignored.
    let frame_bytes = expected / frames.max(1);
    if data.len() >= expected + frame_bytes.max(2) {
        return Err(IoError::TooLong {
            file,
            what: "the pixel data".into(),
            expected: expected as u64,
            got: data.len() as u64,
        });
    }
    let mut out = data[..expected].to_vec();
    // Explicit VR big endian stores PixelData as OW, which dicom-object swaps as 16-bit words;
    // 32-bit samples then still need their two halves exchanged (PS3.5 A.3, 8.1.1).
    let ow = obj
        .element_opt(tags::PIXEL_DATA)
        .ok()
        .flatten()
        .is_some_and(|e| e.vr() == dicom_core::VR::OW);
    if ts.trim_end_matches(['\0', ' ']) == "1.2.840.10008.1.2.2" && bits == 32 && ow {
        for c in out.chunks_exact_mut(4) {
            c.swap(0, 2);
            c.swap(1, 3);
        }
    }
    Ok(out)
}

/// Reads a folder (one series, or the one [`ReadOptions::series`] names) or one file.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let files = if path.is_dir() {
        folder_files(path)?
    } else {
        vec![path.to_path_buf()]
    };
    read_series(path, &files, opts)
}

/// Reads `files` as one series (or the series [`ReadOptions::series`] names among them);
/// `label` names the whole in messages.
pub fn read_series(
    label: &Path,
    files: &[PathBuf],
    opts: &ReadOptions,
) -> Result<RawVolume, IoError> {
    let series = select(label, group(files)?, opts.series.as_deref())?;
    let (slots, spacing, origin, direction) = geometry(label, &series)?;
    let h0 = &series[0];
    let scaled = slots.iter().any(|s| s.slope != 1.0 || s.intercept != 0.0);
    let elem = match (scaled, h0.bits, h0.signed) {
        (true, _, _) => Elem::F64,
        (_, 8, false) => Elem::U8,
        (_, 8, true) => Elem::I8,
        (_, 16, false) => Elem::U16,
        (_, 16, true) => Elem::I16,
        (_, 32, false) => Elem::U32,
        _ => Elem::I32,
    };
    let dims = [h0.cols, h0.rows, slots.len()];
    check_size(
        label,
        &dims.map(|d| d as u64),
        elem,
        opts,
        "open a smaller part of the series",
    )?;
    let plane = h0.cols * h0.rows;
    let bytes = (h0.bits / 8) as usize;
    // Stored values, as i64, per file (frames in file order), then placed slot by slot.
    let mut out: Vec<f64> = Vec::new();
    let mut ints: Vec<i64> = Vec::new();
    let total = plane * slots.len();
    if scaled {
        out.reserve_exact(total)
    } else {
        ints.reserve_exact(total)
    }
    let mut cache: Option<(usize, Vec<u8>)> = None;
    for s in &slots {
        let h = &series[s.file];
        if cache.as_ref().is_none_or(|c| c.0 != s.file) {
            cache = Some((
                s.file,
                pixels(&h.path, plane * h.frames * bytes, h.frames, h.bits)?,
            ));
        }
        let data = &cache.as_ref().expect("just filled").1;
        let frame = &data[s.frame * plane * bytes..(s.frame + 1) * plane * bytes];
        for c in frame.chunks_exact(bytes) {
            let raw: u64 = match bytes {
                1 => c[0] as u64,
                2 => u16::from_ne_bytes([c[0], c[1]]) as u64,
                _ => u32::from_ne_bytes([c[0], c[1], c[2], c[3]]) as u64,
            };
            let v = stored_value(raw, h.bits_stored, h.signed);
            if scaled {
                out.push(s.slope * v as f64 + s.intercept);
            } else {
                ints.push(v);
            }
        }
    }
    let samples = if scaled {
        RawSamples::F64(out)
    } else {
        match elem {
            Elem::U8 => RawSamples::U8(ints.iter().map(|&v| v as u8).collect()),
            Elem::I8 => RawSamples::I8(ints.iter().map(|&v| v as i8).collect()),
            Elem::U16 => RawSamples::U16(ints.iter().map(|&v| v as u16).collect()),
            Elem::I16 => RawSamples::I16(ints.iter().map(|&v| v as i16).collect()),
            Elem::U32 => RawSamples::U32(ints.iter().map(|&v| v as u32).collect()),
            _ => RawSamples::I32(ints.iter().map(|&v| v as i32).collect()),
        }
    };
    // Patient LPS+ (C.7.6.2.1.1) into bravais' RAS+ (`frame::Space`): a half turn about the
    // superior axis. A file with neither orientation nor position has no patient frame.
    let placed = series[0].orientation.is_some() || origin != [0.0; 3];
    let (origin, direction, space) = if placed {
        let (o, d) = frame::to_ras(frame::signs_to_ras("LPS").expect("known"), origin, direction);
        (o, d, Space::Patient { from: "DICOM patient LPS" })
    } else {
        (origin, direction, Space::Index)
    };
    // The Modality LUT's output is in Hounsfield units for CT (C.11.1.1.2); another modality's
    // rescale names no unit.
    let units = if series[0].modality.trim() == "CT" {
        Some("HU".to_string())
    } else {
        scaled.then(String::new)
    };
    Ok(RawVolume {
        direction,
        space,
        units,
        ..RawVolume::cc(dims, spacing, origin, samples)
    })
}

/// The value of a stored sample: its low `bits` bits, sign-extended when `signed`.
fn stored_value(raw: u64, bits: u16, signed: bool) -> i64 {
    let bits = bits.clamp(1, 32) as u32;
    let v = raw & ((1u64 << bits) - 1);
    if signed && v >> (bits - 1) & 1 == 1 {
        v as i64 - (1i64 << bits)
    } else {
        v as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_values_are_masked_and_sign_extended() {
        assert_eq!(stored_value(0x0fff, 12, false), 4095);
        assert_eq!(stored_value(0xf800, 12, true), -2048);
        assert_eq!(stored_value(0x0800, 12, true), -2048);
        assert_eq!(stored_value(0x07ff, 12, true), 2047);
        assert_eq!(stored_value(0xffff, 16, true), -1);
        assert_eq!(stored_value(0xffff_ffff, 32, true), -1);
        assert_eq!(stored_value(0xffff_ffff, 32, false), u32::MAX as i64);
    }
}
