//! DICOM reader: a folder of slice files (one series), a list of files, or one file
//! (single-frame or multi-frame), parsed with `dicom-object` and decoded with `dicom-pixeldata`.
//!
//! Rules (sections of the DICOM standard, PS3.3 unless said otherwise):
//!
//! * Files: a folder means its regular files (not its subfolders) that carry the Part 10 marker
//!   `DICM` at byte 128 (PS3.10 7.1), whatever their names, except files named `DICOMDIR…`;
//!   other files there are skipped. A file given by name must carry the marker too. Several
//!   series in one folder (SeriesInstanceUID, C.7.3.1) are listed in an error unless
//!   [`ReadOptions::series`] picks one by UID or by its 0-based index in that list (series
//!   ordered by SeriesNumber, then UID).
//! * Study folders and DICOMDIR: a folder with no DICOM files of its own but some in its
//!   subfolders (up to 6 levels: patient/study/series trees), or a DICOMDIR (PS3.10 8.6, the
//!   Basic Directory IOD of PS3.3 F.3, recognised by its MediaStorageSOPClassUID
//!   1.2.840.10008.1.3.10; its IMAGE records' ReferencedFileID name the files), is an error
//!   ([`IoError::SeriesBelow`], exit 2) that lists every series below, one line each, with the
//!   command that opens it (`bravais render FOLDER [--series i]`).
//! * One file of a series: the volume's notes say how many more slices of its series its folder
//!   holds, and how to open them all.
//! * Attributes stored with VR UN (PS3.5 6.2.2) are read by the VR the dictionary gives their
//!   tag, as pydicom does ([`known_vrs`]).
//! * Samples: SamplesPerPixel must be 1 (colour is refused), and PhotometricInterpretation not
//!   PALETTE COLOR (C.7.6.3.1.2: the samples are indices into a colour table); BitsAllocated 8,
//!   16 or 32, PixelRepresentation 0 (unsigned) or 1 (two's complement), the value in the low
//!   BitsStored bits (masked, and sign-extended when signed: PS3.5 8.1.1, as pydicom does).
//!   Unscaled samples keep that integer type. RescaleSlope/RescaleIntercept (C.11.1.1.2,
//!   Modality LUT) make the value `slope·v + intercept`: when one slope and intercept hold for
//!   every frame (a CT series: 1 and −1024), the samples stay integers of their own type with
//!   that map ([`RawSamples::Rescaled`]: 2 bytes a sample for 16-bit CT, and the memory limit
//!   counts those); when frames differ (PET, some MR), each sample is stored as its `f64`
//!   value (f32 would not hold every `slope·v + intercept` of a 32-bit sample exactly).
//! * RT Dose (C.8.8.3): DoseGridScaling multiplies the value, as `pixel_array *
//!   ds.DoseGridScaling` in pydicom (`dose = DoseGridScaling · (slope·v + intercept)`), giving
//!   doses in DoseUnits: Gy for `GY`, or relative to an implicit reference for `RELATIVE`; the
//!   notes say which.
//! * Time and acquisitions ([`split_time`]): the frames of one 3D volume are those of
//!   [`ReadOptions::acquisition`] (an AcquisitionNumber, 0020,0012, or FrameAcquisitionNumber
//!   in an enhanced object's FrameContentSequence), then of frame [`ReadOptions::frame`] of the
//!   time axis, which is, in this order: the distinct TemporalPositionIdentifier values
//!   (0020,0100; TemporalPositionIndex, 0020,9128, per frame of an enhanced object, C.7.6.16.2.2),
//!   sorted; else, when slices share positions and differ by AcquisitionNumber, the sorted
//!   acquisitions (without `--frame` or `--acquisition` that is an error listing them); else,
//!   for one multi-frame object whose every position repeats the same number of times, the
//!   repeats in frame order. Without a time axis, `--frame` above 0 is
//!   [`IoError::NoSuchFrame`], as for NIfTI.
//! * Transfer syntaxes: those `dicom-pixeldata` decodes without C libraries: implicit and
//!   explicit VR little endian, explicit VR big endian, deflated, RLE lossless, and JPEG
//!   baseline, extended and lossless (the pure-Rust `jpeg-decoder`); 12-bit JPEG extended,
//!   which `jpeg-decoder` refuses, is decoded by [`super::jpeg12`]. JPEG-LS, JPEG 2000 and
//!   JPEG XL are refused naming the syntax.
//! * Geometry, Image Plane module (C.7.6.2): x = columns (fastest), y = rows, z = the slices.
//!   ImageOrientationPatient gives the row direction (along a row, i.e. the x axis) and then the
//!   column direction (y); the slice normal is `n = row × col`. Slices are sorted by
//!   `ImagePositionPatient · n`; two at one position (once the acquisition and the time point
//!   are picked) are an error. The z spacing is the median step between sorted positions (SliceThickness is not a spacing); a step that differs from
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
//! * Display windows (VOI LUT, C.11.2): WindowCenter, WindowWidth, WindowCenterWidthExplanation
//!   and VOILUTFunction, at the top level or else in the FrameVOILUTSequence of the first
//!   frame's or the shared functional groups, in the first sorted slice, in raw values (the
//!   Modality LUT's output), are the volume's windows ([`crate::volume::window`]), first of
//!   several first; a window of an unknown function or a width the standard forbids is left
//!   out with a note.
//! * Sizes are checked against [`ReadOptions::max_bytes`] from the headers before any pixel data
//!   is read ([`check_size`]); each file's decoded frames must have exactly
//!   `Rows·Columns·frames·BitsAllocated/8` bytes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use dicom_core::dictionary::{DataDictionary, DataDictionaryEntry};
use dicom_core::header::{HasLength, Header as _};
use dicom_core::value::{C, PrimitiveValue};
use dicom_core::{DataElement, Tag, VR};
use dicom_dictionary_std::{StandardDataDictionary, tags};
use dicom_encoding::TransferSyntaxIndex;
use dicom_object::{InMemDicomObject, OpenFileOptions};
use dicom_pixeldata::PixelDecoder;
use dicom_transfer_syntax_registry::TransferSyntaxRegistry;

use super::decode::malformed;
use super::dicom_bounds as bounds;
use super::{Elem, Frames, IoError, RawVolume, ReadOptions, Space, check_size, pick_frame};
use crate::volume::window::{ValueWindow, WindowFunction};
use crate::volume::{RawSamples, frame};

/// Relative tolerance on slice steps (1 % of the spacing).
const STEP_TOLERANCE: f64 = 0.01;

/// Whether `path` is a file with the DICOM Part 10 marker `DICM` at byte 128.
pub fn has_marker(path: &Path) -> bool {
    let mut head = [0u8; 132];
    // (a FIFO would block the open)
    super::decode::special_kind(path).is_none()
        && File::open(path)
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
    /// RT Dose: DoseUnits (GY or RELATIVE) when DoseGridScaling was applied.
    dose_units: Option<String>,
    /// The VOI LUT windows (module doc) and what was left out of them.
    windows: (Vec<ValueWindow>, Option<String>),
}

#[derive(Clone, Copy, Debug)]
struct FrameInfo {
    /// The frame's index in its file.
    index: usize,
    position: Option<[f64; 3]>,
    slope: f64,
    intercept: f64,
    /// AcquisitionNumber (0020,0012), or FrameAcquisitionNumber (0020,9156) of the frame.
    acquisition: Option<i64>,
    /// TemporalPositionIdentifier (0020,0100), or TemporalPositionIndex (0020,9128) of the
    /// frame (C.7.6.16.2.2).
    temporal: Option<i64>,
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

/// Re-reads the top-level attributes stored with VR UN ("unknown", PS3.5 6.2.2) by the VR the
/// standard's dictionary (PS3.6) gives their tag, as pydicom does: some writers (and
/// converters from implicit VR that did not know the tags) store everything as UN in an
/// explicit-VR file, and dicom-object then hands over raw bytes. A UN value is encoded as in
/// implicit VR little endian (PS3.5 6.2.2, A.1), so text VRs are split at `\` with their
/// padding trimmed, and binary VRs read little-endian. Sequences, private tags and values
/// that do not fit their VR stay as they are.
fn known_vrs(obj: &mut InMemDicomObject) {
    let found: Vec<(Tag, VR, Vec<u8>)> = obj
        .iter()
        .filter(|e| e.vr() == VR::UN)
        .filter_map(|e| {
            let vr = StandardDataDictionary.by_tag(e.tag())?.vr().exact()?;
            let bytes = e.value().to_bytes().ok()?.into_owned();
            Some((e.tag(), vr, bytes))
        })
        .collect();
    for (tag, vr, bytes) in found {
        if let Some(v) = by_vr(vr, &bytes) {
            obj.put(DataElement::new(tag, vr, v));
        }
    }
}

/// `bytes` (little endian, as implicit VR) read as a value of `vr`.
fn by_vr(vr: VR, bytes: &[u8]) -> Option<PrimitiveValue> {
    fn words<const N: usize, T>(b: &[u8], f: impl Fn([u8; N]) -> T) -> Option<C<T>> {
        b.len().is_multiple_of(N).then(|| {
            b.chunks_exact(N)
                .map(|c| f(c.try_into().expect("N bytes")))
                .collect()
        })
    }
    let text = || {
        String::from_utf8_lossy(bytes)
            .trim_end_matches(['\0', ' '])
            .to_string()
    };
    Some(match vr {
        VR::AE
        | VR::AS
        | VR::CS
        | VR::DA
        | VR::DS
        | VR::DT
        | VR::IS
        | VR::LO
        | VR::PN
        | VR::SH
        | VR::TM
        | VR::UI
        | VR::UC => PrimitiveValue::Strs(
            text()
                .split('\\')
                .map(|v| v.trim_matches(['\0', ' ']).to_string())
                .collect(),
        ),
        VR::LT | VR::ST | VR::UT | VR::UR => PrimitiveValue::Str(text()),
        VR::US => PrimitiveValue::U16(words(bytes, u16::from_le_bytes)?),
        VR::SS => PrimitiveValue::I16(words(bytes, i16::from_le_bytes)?),
        VR::UL => PrimitiveValue::U32(words(bytes, u32::from_le_bytes)?),
        VR::SL => PrimitiveValue::I32(words(bytes, i32::from_le_bytes)?),
        VR::FL => PrimitiveValue::F32(words(bytes, f32::from_le_bytes)?),
        VR::FD => PrimitiveValue::F64(words(bytes, f64::from_le_bytes)?),
        VR::AT => PrimitiveValue::Tags(words(bytes, |b: [u8; 4]| {
            Tag(
                u16::from_le_bytes([b[0], b[1]]),
                u16::from_le_bytes([b[2], b[3]]),
            )
        })?),
        _ => return None,
    })
}

/// The declared lengths and nesting of `path`'s data set, walked before dicom-object parses
/// it: the parser allocates what an element claims and recurses into every sequence
/// ([`bounds::declared_lengths`]). Every `OpenFileOptions::open_file` of this module comes
/// after it (a fuzzed meta group claiming 2.4 GB went through the DICOMDIR test first).
fn check_structure(path: &Path) -> Result<(), IoError> {
    let file = name(path);
    {
        use std::io::{Seek, SeekFrom};
        let mut f = std::io::BufReader::new(File::open(path).map_err(|source| IoError::Open {
            file: file.clone(),
            source,
        })?);
        let len = f.get_ref().metadata().map_or(u64::MAX, |m| m.len());
        if f.seek(SeekFrom::Start(132)).is_ok()
            && let Err(t) = bounds::declared_lengths(f, len)
        {
            if t.what == "a sequence" {
                return Err(malformed(
                    &file,
                    "the data set",
                    format!(
                        "has sequences nested more than {} levels deep, which bravais does not read; the file is corrupt",
                        bounds::MAX_DEPTH
                    ),
                ));
            }
            let why = {
                format!(
                    "claims {} bytes, but only {} are left in the file; the file is truncated or its header is corrupt",
                    t.claimed, t.left
                )
            };
            return Err(malformed(&file, t.what, why));
        }
    }
    Ok(())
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
    check_structure(path)?;
    let mut obj = OpenFileOptions::new()
        .read_until(tags::PIXEL_DATA)
        .open_file(path)
        .map_err(|e| {
            malformed(
                &file,
                "DICOM data set",
                format!(
                    "cannot be parsed ({}); the file is truncated or corrupt",
                    crate::message::line(&e.to_string())
                ),
            )
        })?;
    known_vrs(&mut obj);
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
    let photometric = text(&obj, tags::PHOTOMETRIC_INTERPRETATION);
    if photometric == "PALETTE COLOR" {
        return Err(IoError::Unsupported {
            file,
            feature: "a PALETTE COLOR image (PhotometricInterpretation, C.7.6.3.1.2): its samples are indices into a colour table, not values".into(),
            hint: "bravais renders scalar volumes; convert the image to greyscale first (e.g. pydicom's apply_color_lut, then a luminance)".into(),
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
    // Every per-frame table below is sized by NumberOfFrames: bound it by the file first.
    {
        let ts = obj
            .meta()
            .transfer_syntax()
            .trim_end_matches(['\0', ' '])
            .to_string();
        let enc = bounds::Encoding::of(&ts);
        let native = matches!(
            ts.as_str(),
            "1.2.840.10008.1.2" | "1.2.840.10008.1.2.1" | "1.2.840.10008.1.2.2"
        );
        let encapsulated = !native && enc != bounds::Encoding::Deflated;
        let frame_bytes = (rows as u64) * (cols as u64) * (bits as u64 / 8);
        let len = std::fs::metadata(path).map_or(u64::MAX, |m| m.len());
        bounds::frames_fit(frames as u64, frame_bytes, len, enc, encapsulated)
            .map_err(|why| malformed(&file, "NumberOfFrames (0028,0008)", why))?;
    }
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
    // RT Dose Module (C.8.8.3): DoseGridScaling turns the stored integers into doses in
    // DoseUnits (GY, or RELATIVE to an implicit reference).
    let dose = number(
        path,
        &obj,
        tags::DOSE_GRID_SCALING,
        "DoseGridScaling (3004,000E)",
    )?;
    if dose == Some(0.0) {
        return Err(malformed(
            &file,
            "DoseGridScaling (3004,000E)",
            "is 0, which would make every dose 0; fix the file or remove the attribute",
        ));
    }
    let int = |tag: Tag, what: &str| -> Result<Option<i64>, IoError> {
        Ok(number(path, &obj, tag, what)?.map(|v| v as i64))
    };
    let acquisition = int(tags::ACQUISITION_NUMBER, "AcquisitionNumber (0020,0012)")?;
    let temporal = int(
        tags::TEMPORAL_POSITION_IDENTIFIER,
        "TemporalPositionIdentifier (0020,0100)",
    )?;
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
        let content = |attr: Tag, what: &str| -> Result<Option<i64>, IoError> {
            Ok(
                group_numbers(path, &obj, k, tags::FRAME_CONTENT_SEQUENCE, attr, what, 1)?
                    .map(|v| v[0] as i64),
            )
        };
        let (slope, intercept) = (fs.or(slope).unwrap_or(1.0), fi.or(intercept).unwrap_or(0.0));
        frame.push(FrameInfo {
            index: k,
            position,
            // RT Dose (C.8.8.3): dose = DoseGridScaling · stored value, in DoseUnits.
            slope: dose.map_or(slope, |d| slope * d),
            intercept: dose.map_or(intercept, |d| intercept * d),
            acquisition: content(
                tags::FRAME_ACQUISITION_NUMBER,
                "FrameContentSequence FrameAcquisitionNumber",
            )?
            .or(acquisition),
            temporal: content(
                tags::TEMPORAL_POSITION_INDEX,
                "FrameContentSequence TemporalPositionIndex",
            )?
            .or(temporal),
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
        dose_units: dose.map(|_| match text(&obj, tags::DOSE_UNITS) {
            u if u.is_empty() => "units not given (no DoseUnits)".to_string(),
            u => u,
        }),
        windows: windows(&obj),
    })
}

/// The VOI LUT windows of `obj` (module doc): the top level's, else those of the first
/// frame's or the shared FrameVOILUTSequence; with a note naming any left out. Values that
/// are not numbers leave the window out (pydicom would fail only when applying it), so a
/// malformed window never refuses the image.
fn windows(obj: &InMemDicomObject) -> (Vec<ValueWindow>, Option<String>) {
    let floats = |o: &InMemDicomObject, tag: Tag| -> Option<Vec<f64>> {
        let e = o.element_opt(tag).ok().flatten()?;
        (!e.is_empty()).then(|| e.to_multi_float64().ok()).flatten()
    };
    let per_frame = items(obj, tags::PER_FRAME_FUNCTIONAL_GROUPS_SEQUENCE).first();
    let shared = items(obj, tags::SHARED_FUNCTIONAL_GROUPS_SEQUENCE).first();
    let source = std::iter::once(obj)
        .chain(
            per_frame
                .into_iter()
                .chain(shared)
                .filter_map(|fg| items(fg, tags::FRAME_VOILUT_SEQUENCE).first()),
        )
        .find(|o| o.element_opt(tags::WINDOW_CENTER).ok().flatten().is_some());
    let Some(o) = source else {
        return (Vec::new(), None);
    };
    let (Some(centers), Some(widths)) = (
        floats(o, tags::WINDOW_CENTER),
        floats(o, tags::WINDOW_WIDTH),
    ) else {
        return (
            Vec::new(),
            Some("WindowCenter/WindowWidth (0028,1050/1051) are not numbers; no window of the file is used".into()),
        );
    };
    let explanations: Vec<String> = o
        .element_opt(tags::WINDOW_CENTER_WIDTH_EXPLANATION)
        .ok()
        .flatten()
        .and_then(|e| e.to_multi_str().ok().map(|v| v.to_vec()))
        .unwrap_or_default();
    let function_name = text(o, tags::VOILUT_FUNCTION);
    let Some(function) = WindowFunction::parse(&function_name) else {
        return (
            Vec::new(),
            Some(format!(
                "VOILUTFunction (0028,1056) '{function_name}' is not LINEAR, LINEAR_EXACT or SIGMOID; no window of the file is used"
            )),
        );
    };
    let mut out = Vec::new();
    let mut left = Vec::new();
    for (i, (&c, &w)) in centers.iter().zip(&widths).enumerate() {
        let e = explanations.get(i).map_or("", |s| s.trim()).to_string();
        match ValueWindow::new(c, w, e, function) {
            Some(v) => out.push(v),
            None => left.push(format!("centre {c} width {w}")),
        }
    }
    if centers.len() != widths.len() {
        left.push(format!(
            "{} centres against {} widths, the unpaired ones",
            centers.len(),
            widths.len()
        ));
    }
    let note = (!left.is_empty()).then(|| {
        format!(
            "display windows left out (WindowWidth must be at least 1, or above 0 for LINEAR_EXACT and SIGMOID): {}",
            left.join("; ")
        )
    });
    (out, note)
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
        if p.is_file() && !named_dicomdir(&p) && has_marker(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        let mut below = Vec::new();
        folders_below(dir, 0, &mut below);
        let list = list_below(&below);
        if !list.is_empty() {
            return Err(IoError::SeriesBelow {
                file,
                what: format!(
                    "no DICOM files in this folder itself, but {} in its subfolders",
                    count(list.len(), "series")
                ),
                list,
            });
        }
        return Err(IoError::Unsupported {
            file,
            feature: "a folder without DICOM files (none has the 'DICM' marker at byte 128, nor do its subfolders)".into(),
            hint: "give the folder that holds the series' slice files, or a volume file".into(),
        });
    }
    out.sort();
    Ok(out)
}

/// Whether `p` is named as a DICOMDIR is (PS3.10 8.6: the file ID `DICOMDIR`; pydicom's
/// test sets add suffixes such as `DICOMDIR-implicit`). Folders skip such files.
fn named_dicomdir(p: &Path) -> bool {
    p.file_name().is_some_and(|n| {
        n.to_string_lossy()
            .to_ascii_uppercase()
            .starts_with("DICOMDIR")
    })
}

/// The DICOM image files directly in `dir` (no error when there are none).
fn dicom_files_in(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file() && !named_dicomdir(p) && has_marker(p))
        .collect();
    out.sort();
    out
}

/// How deep [`folders_below`] looks (patient/study/series trees are 3 or 4 levels).
const MAX_DEPTH: usize = 6;

/// The folders below `dir` (not `dir` itself) that hold DICOM files, depth first, sorted.
fn folders_below(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    if depth >= MAX_DEPTH {
        return;
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    for sub in subs {
        if !dicom_files_in(&sub).is_empty() {
            out.push(sub.clone());
        }
        folders_below(&sub, depth + 1, out);
    }
}

/// A path as a shell word (quoted when it has characters a shell would split or expand).
fn shell_word(p: &Path) -> String {
    let s = p.display().to_string();
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c))
    {
        s
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The headers of `files` grouped by series, skipping files that are not readable images.
fn group_readable(files: &[PathBuf]) -> Vec<Vec<Header>> {
    let mut by_uid: BTreeMap<(i64, String), Vec<Header>> = BTreeMap::new();
    for h in files.iter().filter_map(|f| header(f).ok()) {
        by_uid
            .entry((h.series_number.unwrap_or(i64::MAX), h.series.clone()))
            .or_default()
            .push(h);
    }
    by_uid.into_values().collect()
}

/// One line per series in `folders`: the command that opens it, then what it is.
fn list_below(folders: &[PathBuf]) -> Vec<String> {
    let mut list = Vec::new();
    for dir in folders {
        let all = group_readable(&dicom_files_in(dir));
        let several = all.len() > 1;
        for (i, s) in all.iter().enumerate() {
            let info = info(s);
            list.push(format!(
                "bravais render {}{}   # {} '{}', {}, {}x{}x{}",
                shell_word(dir),
                if several {
                    format!(" --series {i}")
                } else {
                    String::new()
                },
                info.modality,
                info.description,
                count(info.files, "file"),
                info.dims[0],
                info.dims[1],
                info.dims[2]
            ));
        }
    }
    list
}

/// Whether `path` is a DICOMDIR: its MediaStorageSOPClassUID is the Media Storage Directory
/// Storage class (PS3.4 Annex F, 1.2.840.10008.1.3.10).
fn is_dicomdir(path: &Path) -> bool {
    has_marker(path)
        && check_structure(path).is_ok()
        && OpenFileOptions::new()
            .read_until(Tag(0x0004, 0x1130))
            .open_file(path)
            .is_ok_and(|o| {
                o.meta()
                    .media_storage_sop_class_uid()
                    .trim_end_matches(['\0', ' '])
                    == "1.2.840.10008.1.3.10"
            })
}

/// The error for a DICOMDIR (PS3.3 F.5, Basic Directory IOD): its IMAGE records'
/// ReferencedFileID (path components below the DICOMDIR's folder) name the files; the
/// folders that hold them are listed series by series, as for a study folder.
fn dicomdir(path: &Path) -> IoError {
    let file = name(path);
    if let Err(e) = check_structure(path) {
        return e;
    }
    let obj = match OpenFileOptions::new().open_file(path) {
        Ok(o) => o,
        Err(e) => {
            return malformed(
                &file,
                "DICOMDIR",
                format!(
                    "cannot be parsed ({}); the file is truncated or corrupt",
                    crate::message::line(&e.to_string())
                ),
            );
        }
    };
    let root = path.parent().unwrap_or(Path::new("."));
    let mut folders: Vec<PathBuf> = Vec::new();
    for rec in items(&obj, tags::DIRECTORY_RECORD_SEQUENCE) {
        let Some(id) = rec
            .element_opt(tags::REFERENCED_FILE_ID)
            .ok()
            .flatten()
            .and_then(|e| e.to_multi_str().ok().map(|v| v.to_vec()))
        else {
            continue;
        };
        let rel: PathBuf = id.iter().map(|c| c.trim()).collect();
        let mut p = root.join(rel);
        if !p.is_file() {
            // File IDs are upper case (PS3.10 8.2); media copied to other systems may not be.
            p = root.join(
                id.iter()
                    .map(|c| c.trim().to_ascii_lowercase())
                    .collect::<PathBuf>(),
            );
        }
        if let Some(dir) = p.parent().filter(|_| p.is_file())
            && !folders.iter().any(|f| f == dir)
        {
            folders.push(dir.to_path_buf());
        }
    }
    folders.sort();
    let list = list_below(&folders);
    if list.is_empty() {
        return IoError::Unsupported {
            file,
            feature: "a DICOMDIR (a media directory, not an image) whose records name no image files that are here".into(),
            hint: "give the folder that holds a series' slice files".into(),
        };
    }
    IoError::SeriesBelow {
        file,
        what: format!(
            "a DICOMDIR (a media directory, not an image) naming {}",
            count(list.len(), "series")
        ),
        list,
    }
}

/// When `path` is one single-frame file whose folder holds more slices of its series: a note
/// saying how many, and how to open the whole series.
fn siblings(path: &Path, h: &Header) -> Option<String> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if h.frames > 1 || h.series.is_empty() {
        return None;
    }
    let all = group_readable(&dicom_files_in(dir));
    let (i, s) = all
        .iter()
        .enumerate()
        .find(|(_, s)| s[0].series == h.series)?;
    let more = s.len().saturating_sub(1);
    (more > 0).then(|| {
        format!(
            "{} holds {more} more {} of this series ({}); open the whole series with: bravais render {}{}",
            shell_word(dir),
            if more == 1 { "slice" } else { "slices" },
            h.series,
            shell_word(dir),
            if all.len() > 1 {
                format!(" --series {i}")
            } else {
                String::new()
            }
        )
    })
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
    super::decode::regular(path, &name(path))?;
    let files = if path.is_dir() {
        folder_files(path)?
    } else if is_dicomdir(path) {
        return Err(dicomdir(path));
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

/// The time point of a frame, by the attribute that makes a series' time axis.
type TimeOf = Box<dyn Fn(&FrameInfo) -> Option<i64>>;

/// `n` things, with `what` singular or plural.
fn count(n: usize, what: &str) -> String {
    let plural = n != 1 && !what.ends_with('s');
    format!("{n} {what}{}", if plural { "s" } else { "" })
}

/// The acquisitions of `frames` and their frame counts: `1 (40 slices), 2 (40 slices)`.
fn describe_acquisitions(acq: &BTreeMap<i64, usize>) -> String {
    acq.iter()
        .map(|(a, n)| format!("{a} ({})", count(*n, "slice")))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Keeps the frames of `series` that make one 3D volume (module doc, "Time and
/// acquisitions"): those of [`ReadOptions::acquisition`], then of frame
/// [`ReadOptions::frame`] of the time axis, if the series has one. Returns the frames kept,
/// the time axis' [`Frames`], and notes for `info` and the renderer.
fn split_time(
    label: &Path,
    mut series: Vec<Header>,
    opts: &ReadOptions,
) -> Result<(Vec<Header>, Frames, Vec<String>), IoError> {
    let file = name(label);
    let mut notes = Vec::new();
    let all = || series.iter().flat_map(|h| h.frame.iter());
    let mut acq: BTreeMap<i64, usize> = BTreeMap::new();
    for f in all() {
        if let Some(a) = f.acquisition {
            *acq.entry(a).or_default() += 1;
        }
    }
    // Whether two frames share a position (to 1 µm).
    let repeats = |series: &[Header]| {
        let mut seen = std::collections::HashSet::new();
        let key = |p: [f64; 3]| p.map(|c| (c * 1000.0).round() as i64);
        !series
            .iter()
            .flat_map(|h| h.frame.iter().filter_map(|f| f.position))
            .all(|p| seen.insert(key(p)))
    };
    let keep = |series: &mut Vec<Header>, pred: &dyn Fn(&FrameInfo) -> bool| {
        series.iter_mut().for_each(|h| h.frame.retain(pred));
        series.retain(|h| !h.frame.is_empty());
    };
    let described = describe_acquisitions(&acq);
    if let Some(a) = opts.acquisition {
        if !acq.contains_key(&a) {
            return Err(IoError::Unsupported {
                file,
                feature: format!(
                    "no acquisition {a} here; the AcquisitionNumbers are {}",
                    if acq.is_empty() {
                        "absent".to_string()
                    } else {
                        described
                    }
                ),
                hint: "give --acquisition one of these numbers".into(),
            });
        }
        keep(&mut series, &|f| f.acquisition == Some(a));
        notes.push(format!(
            "acquisition {a} (AcquisitionNumber) of {}: {described}; --acquisition N picks another",
            count(acq.len(), "acquisition")
        ));
    }
    let dups = repeats(&series);
    // The time axis: temporal positions, else acquisitions at the same positions, else the
    // repeats of a multi-frame object's positions in frame order.
    let mut temporal: Vec<i64> = all_temporal(&series);
    let mut by = "TemporalPositionIdentifier / TemporalPositionIndex";
    let mut time_of: TimeOf = Box::new(|f| f.temporal);
    if temporal.len() < 2 && dups && opts.acquisition.is_none() && acq.len() > 1 {
        if opts.frame.is_none() {
            return Err(IoError::Unsupported {
                file,
                feature: format!(
                    "slices at the same positions from {}: AcquisitionNumber {described}",
                    count(acq.len(), "acquisition")
                ),
                hint: "pick one with --acquisition N (or --frame K, the K-th of them from 0)"
                    .into(),
            });
        }
        temporal = acq.keys().copied().collect();
        by = "AcquisitionNumber";
        time_of = Box::new(|f| f.acquisition);
    }
    if temporal.len() < 2 && dups && series.len() == 1 && series[0].frames > 1 {
        // Positions repeated in frame order: frame k is at time (times it was seen before).
        let mut seen: BTreeMap<[i64; 3], i64> = BTreeMap::new();
        let occurrence: Vec<i64> = series[0]
            .frame
            .iter()
            .map(|f| {
                let key = f
                    .position
                    .unwrap_or_default()
                    .map(|c| (c * 1000.0).round() as i64);
                let n = seen.entry(key).or_default();
                *n += 1;
                *n - 1
            })
            .collect();
        let times = seen.values().copied().max().unwrap_or(1);
        if seen.values().all(|&n| n == times) {
            series[0]
                .frame
                .iter_mut()
                .zip(&occurrence)
                .for_each(|(f, &t)| f.temporal = Some(t));
            temporal = (0..times).collect();
            by = "the repeats of the frame positions";
            time_of = Box::new(|f| f.temporal);
        }
    }
    if temporal.len() < 2 {
        return Ok((
            series,
            pick_frame(label, (1, crate::volume::FrameAxis::Time), opts)?,
            notes,
        ));
    }
    let frames = pick_frame(
        label,
        (temporal.len() as u64, crate::volume::FrameAxis::Time),
        opts,
    )?;
    let t = temporal[frames.index];
    keep(&mut series, &|f| time_of(f) == Some(t));
    notes.push(format!(
        "time axis by {by}: {} (--frame 0 to {}); this is frame {} ({t})",
        count(temporal.len(), "frame"),
        temporal.len() - 1,
        frames.index
    ));
    Ok((series, frames, notes))
}

/// The distinct temporal positions of `series`' frames, sorted (empty unless every frame
/// has one).
fn all_temporal(series: &[Header]) -> Vec<i64> {
    let mut t: Vec<i64> = Vec::new();
    for f in series.iter().flat_map(|h| h.frame.iter()) {
        match f.temporal {
            Some(v) => t.push(v),
            None => return Vec::new(),
        }
    }
    t.sort_unstable();
    t.dedup();
    t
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
            h.frame.iter().map(move |f| {
                (
                    f.position,
                    Slot {
                        file: i,
                        frame: f.index,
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

/// JPEG Baseline (Process 1) and Extended (Process 2 & 4) transfer syntaxes (PS3.5 A.4.1).
const JPEG_BASELINE: &str = "1.2.840.10008.1.2.4.50";
const JPEG_EXTENDED: &str = "1.2.840.10008.1.2.4.51";

/// RLE Lossless (PS3.5 A.4.2, Annex G).
const RLE_LOSSLESS: &str = "1.2.840.10008.1.2.5";

/// The frames of an RLE Lossless PixelData (PS3.5 Annex G), one fragment per frame, as
/// native-endian samples of `bits` bits: each frame's 64-byte header holds the number of
/// segments and their offsets (G.5); segment `i` is the PackBits-coded (G.3.1) byte `i` of every
/// sample, most significant first (G.2), so a 32-bit sample is `s0·2²⁴ + s1·2¹⁶ + s2·2⁸ + s3`.
fn rle_frames(
    obj: &InMemDicomObject,
    frames: usize,
    frame_bytes: usize,
    bits: u16,
) -> Result<Vec<u8>, String> {
    let e = obj
        .element(tags::PIXEL_DATA)
        .map_err(|_| "no PixelData".to_string())?;
    let fragments = e
        .value()
        .fragments()
        .ok_or("PixelData is not encapsulated")?;
    if fragments.len() != frames {
        return Err(format!(
            "{} RLE fragments for {frames} frames",
            fragments.len()
        ));
    }
    let size = (bits / 8) as usize;
    let n = frame_bytes / size.max(1);
    let mut out = Vec::with_capacity(frames * frame_bytes);
    for f in fragments {
        let word = |i: usize| {
            f.get(4 * i..4 * i + 4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
                .ok_or("an RLE header that ends early")
        };
        if word(0)? != size {
            return Err(format!("{} RLE segments for {size}-byte samples", word(0)?));
        }
        let mut planes = Vec::with_capacity(size);
        for i in 0..size {
            let end = if i + 1 < size { word(i + 2)? } else { f.len() };
            let seg = f
                .get(word(i + 1)?..end)
                .ok_or("an RLE segment offset past the fragment")?;
            let mut plane = Vec::with_capacity(n);
            let mut j = 0;
            while j < seg.len() && plane.len() < n {
                let c = seg[j] as i8;
                j += 1;
                if c >= 0 {
                    let run = seg
                        .get(j..j + c as usize + 1)
                        .ok_or("an RLE literal run past its segment")?;
                    plane.extend_from_slice(run);
                    j += c as usize + 1;
                } else if c != -128 {
                    let b = *seg.get(j).ok_or("an RLE replicate run past its segment")?;
                    plane.extend(std::iter::repeat_n(b, (1 - c as isize) as usize));
                    j += 1;
                }
            }
            if plane.len() < n {
                return Err(format!(
                    "an RLE segment of {} bytes for {n} samples",
                    plane.len()
                ));
            }
            planes.push(plane);
        }
        for k in 0..n {
            let v = planes.iter().fold(0u32, |v, p| (v << 8) | p[k] as u32);
            match size {
                1 => out.push(v as u8),
                2 => out.extend_from_slice(&(v as u16).to_ne_bytes()),
                _ => out.extend_from_slice(&v.to_ne_bytes()),
            }
        }
    }
    Ok(out)
}

/// The frames of an encapsulated JPEG PixelData decoded with [`jpeg12`], as native-endian
/// samples of `bits` bits. Frames are the fragments one by one when there are as many as
/// frames, else all fragments joined for a single frame (PS3.5 A.4: a frame may span
/// fragments), else the Basic Offset Table's frame starts.
fn jpeg_frames(
    obj: &InMemDicomObject,
    frames: usize,
    frame_bytes: usize,
    bits: u16,
) -> Result<Vec<u8>, String> {
    let e = obj
        .element(tags::PIXEL_DATA)
        .map_err(|_| "no PixelData".to_string())?;
    let fragments = e
        .value()
        .fragments()
        .ok_or("PixelData is not encapsulated")?;
    let streams: Vec<Vec<u8>> = if fragments.len() == frames {
        fragments.to_vec()
    } else if frames == 1 {
        vec![fragments.concat()]
    } else {
        // Offsets in the Basic Offset Table count item headers (8 bytes) and values.
        let offsets = e.value().offset_table().unwrap_or(&[]);
        if offsets.len() != frames {
            return Err(format!(
                "{} fragments for {frames} frames and no offset table to split them",
                fragments.len()
            ));
        }
        let mut at = 0u64;
        let mut start = Vec::with_capacity(fragments.len());
        for f in fragments {
            start.push(at);
            at += 8 + f.len() as u64;
        }
        (0..frames)
            .map(|k| {
                let (a, b) = (
                    offsets[k] as u64,
                    offsets.get(k + 1).map_or(at, |&o| o as u64),
                );
                fragments
                    .iter()
                    .zip(&start)
                    .filter(|(_, s)| **s >= a && **s < b)
                    .flat_map(|(f, _)| f.iter().copied())
                    .collect()
            })
            .collect()
    };
    let mut out = Vec::new();
    for s in &streams {
        let img = super::jpeg12::decode(s, frame_bytes / (bits as usize / 8).max(1))?;
        if img.width * img.height * (bits as usize / 8) != frame_bytes
            || img.precision as u16 > bits
        {
            return Err(format!(
                "a JPEG frame of {}x{} {}-bit samples where the header says {frame_bytes} bytes of {bits}-bit samples",
                img.width, img.height, img.precision
            ));
        }
        match bits {
            8 => out.extend(img.samples.iter().map(|&v| v as u8)),
            _ => img
                .samples
                .iter()
                .for_each(|&v| out.extend_from_slice(&v.to_ne_bytes())),
        }
    }
    Ok(out)
}

/// Decodes every frame of `path` into native-endian bytes.
fn pixels(
    path: &Path,
    expected: usize,
    frames: usize,
    bits: u16,
    (cols, rows): (usize, usize),
) -> Result<Vec<u8>, IoError> {
    let file = name(path);
    // checked again here: the file may have changed since its header was read
    check_structure(path)?;
    let mut obj = OpenFileOptions::new().open_file(path).map_err(|e| {
        malformed(
            &file,
            "DICOM data set",
            format!(
                "cannot be parsed ({}); the file is truncated or corrupt",
                crate::message::line(&e.to_string())
            ),
        )
    })?;
    known_vrs(&mut obj);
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
    let syntax = ts.trim_end_matches(['\0', ' ']);
    // Encapsulated frames are checked against the header before a decoder sees them.
    check_fragments(&obj, syntax, (cols, rows), bits).map_err(|why| {
        malformed(
            &file,
            "PixelData (7FE0,0010)",
            format!(
                "holds {why}; the file is corrupt or its header does not describe its pixel data"
            ),
        )
    })?;
    // What a decoder still panics on is caught here, as one error (dicom_bounds).
    let decode = || {
        obj.decode_pixel_data().map(|d| d.data().to_vec()).or_else(|e| {
            let jpeg = syntax == JPEG_BASELINE || syntax == JPEG_EXTENDED;
            // a decoder's message may quote the file's bytes: one line, controls escaped
            let cannot = |why: String| {
                let why = crate::message::line(&why);
                malformed(
                    &file,
                    "PixelData (7FE0,0010)",
                    format!(
                        "cannot be decoded as {} ({why}); the file is truncated or corrupt, or encoded in a way bravais cannot decode (decompress it first, e.g. with gdcmconv --raw)",
                        syntax_name(&ts)
                    ),
                )
            };
            let frame_bytes = expected / frames.max(1);
            if syntax == RLE_LOSSLESS {
                // dicom-pixeldata's RLE reads 8- and 16-bit samples; RT Dose has 32-bit ones.
                return rle_frames(&obj, frames, frame_bytes, bits)
                    .map_err(|why| cannot(format!("{e}; {why}")));
            }
            if !jpeg {
                return Err(cannot(e.to_string()));
            }
            // jpeg-decoder reads no 12-bit DCT: the extended process is decoded here (jpeg12).
            jpeg_frames(&obj, frames, frame_bytes, bits)
                .map_err(|why| cannot(format!("{e}; {why}")))
        })
    };
    let decoded = quietly(decode).map_err(|panic| {
        malformed(
            &file,
            "PixelData (7FE0,0010)",
            format!(
                "cannot be decoded as {} (the decoder failed: {}); the file is corrupt",
                syntax_name(&ts),
                crate::message::line(&panic.to_string())
            ),
        )
    })??;
    let data = &decoded[..];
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

/// The JPEG and RLE frames of `obj`'s encapsulated PixelData, checked against Columns × Rows
/// and BitsAllocated ([`bounds::jpeg_frame`], [`bounds::rle_frame`]); other syntaxes pass.
fn check_fragments(
    obj: &InMemDicomObject,
    syntax: &str,
    (cols, rows): (usize, usize),
    bits: u16,
) -> Result<(), String> {
    let jpeg = [
        JPEG_BASELINE,
        JPEG_EXTENDED,
        "1.2.840.10008.1.2.4.57",
        "1.2.840.10008.1.2.4.70",
    ]
    .contains(&syntax);
    if !jpeg && syntax != RLE_LOSSLESS {
        return Ok(());
    }
    let Some(fragments) = obj
        .element_opt(tags::PIXEL_DATA)
        .ok()
        .flatten()
        .and_then(|e| e.value().fragments())
    else {
        return Ok(());
    };
    for (k, f) in fragments.iter().enumerate() {
        if syntax == RLE_LOSSLESS {
            bounds::rle_frame(f, (bits / 8) as usize).map_err(|e| format!("{e} (fragment {k})"))?;
        } else if f.starts_with(&[0xFF, 0xD8]) || k == 0 {
            // each frame starts with SOI; fragments that do not continue one
            bounds::jpeg_frame(f, cols, rows, bits).map_err(|e| format!("{e} (fragment {k})"))?;
        }
    }
    Ok(())
}

/// Runs `f`, turning a panic into its message without printing it (the default panic hook
/// would print a second line): for decoders that panic on data they cannot read.
fn quietly<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    r.map_err(|p| {
        p.downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into())
    })
}

/// Reads a folder (one series, or the one [`ReadOptions::series`] names) or one file.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    super::decode::regular(path, &name(path))?;
    let files = if path.is_dir() {
        folder_files(path)?
    } else if is_dicomdir(path) {
        return Err(dicomdir(path));
    } else {
        vec![path.to_path_buf()]
    };
    let mut v = read_series(path, &files, opts)?;
    if !path.is_dir()
        && let Some(note) = header(path).ok().and_then(|h| siblings(path, &h))
    {
        v.notes.push(note);
    }
    Ok(v)
}

/// Reads `files` as one series (or the series [`ReadOptions::series`] names among them);
/// `label` names the whole in messages.
pub fn read_series(
    label: &Path,
    files: &[PathBuf],
    opts: &ReadOptions,
) -> Result<RawVolume, IoError> {
    let series = select(label, group(files)?, opts.series.as_deref())?;
    let dose = series[0].dose_units.clone();
    let (series, frames, mut notes) = split_time(label, series, opts)?;
    if let Some(units) = dose {
        notes.insert(
            0,
            format!(
                "RT Dose: values are DoseGridScaling × the stored integers, in {}",
                dose_unit_name(&units)
            ),
        );
    }
    let (slots, spacing, origin, direction) = geometry(label, &series)?;
    let h0 = &series[0];
    // One rescale for every frame keeps the integers (RawSamples::Rescaled); frames with
    // different rescales are stored as their f64 values (module doc).
    let first = slots.first().map_or((1.0, 0.0), |s| (s.slope, s.intercept));
    let uniform = slots.iter().all(|s| (s.slope, s.intercept) == first);
    let per_frame = !uniform;
    let elem = match (per_frame, h0.bits, h0.signed) {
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
    let total = plane * slots.len();
    // The samples in slot order, as f64 values (per-frame rescales) or stored integers.
    let mut out: Vec<f64> = Vec::new();
    let mut ints = Ints::new(elem, total);
    if per_frame {
        out.reserve_exact(total)
    }
    let mut cache: Option<(usize, Vec<u8>)> = None;
    for s in &slots {
        let h = &series[s.file];
        if cache.as_ref().is_none_or(|c| c.0 != s.file) {
            cache = Some((
                s.file,
                pixels(
                    &h.path,
                    plane * h.frames * bytes,
                    h.frames,
                    h.bits,
                    (h.cols, h.rows),
                )?,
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
            if per_frame {
                out.push(s.slope * v as f64 + s.intercept);
            } else {
                ints.push(v);
            }
        }
    }
    drop(cache);
    let samples = if per_frame {
        RawSamples::F64(out)
    } else {
        ints.finish().with_rescale(first.0, first.1)
    };
    // Patient LPS+ (C.7.6.2.1.1) into bravais' RAS+ (`frame::Space`): a half turn about the
    // superior axis. A file with neither orientation nor position has no patient frame.
    let placed = series[0].orientation.is_some() || origin != [0.0; 3];
    let (origin, direction, space) = if placed {
        let (o, d) = frame::to_ras(
            frame::signs_to_ras("LPS").expect("known"),
            origin,
            direction,
        );
        (
            o,
            d,
            Space::Patient {
                from: "DICOM patient LPS",
            },
        )
    } else {
        (origin, direction, Space::Index)
    };
    // The Modality LUT's output is in Hounsfield units for CT (C.11.1.1.2); another modality's
    // rescale names no unit.
    let rescaled = matches!(samples, RawSamples::Rescaled(_) | RawSamples::F64(_));
    let units = if let Some(u) = &h0.dose_units {
        Some(match u.as_str() {
            "GY" => "Gy".to_string(),
            _ => String::new(),
        })
    } else if h0.modality.trim() == "CT" {
        Some("HU".to_string())
    } else {
        rescaled.then(String::new)
    };
    if let RawSamples::Rescaled(r) = &samples
        && h0.dose_units.is_none()
    {
        notes.push(format!(
            "values are RescaleSlope·v + RescaleIntercept = {}·v + {} of the stored {} v, which are kept ({} bytes a sample)",
            short_number(r.slope),
            short_number(r.intercept),
            r.stored.voxel_type(),
            r.stored.voxel_type().size()
        ));
    }
    // the first sorted slice's windows (per-slice windows differ in some MR series)
    let (windows, left_out) = slots
        .first()
        .map_or(&h0.windows, |s| &series[s.file].windows)
        .clone();
    notes.extend(left_out);
    Ok(RawVolume {
        direction,
        space,
        units,
        windows,
        frames,
        notes,
        ..RawVolume::cc(dims, spacing, origin, samples)
    })
}

/// `x` as a person reads it: plainly between 10⁻⁴ and 10¹⁵ (`-1024`, `0.5`), else in
/// exponent form (`1e-320`, which plain decimals spell with 320 zeros).
fn short_number(x: f64) -> String {
    if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// DoseUnits (C.8.8.3) in words.
fn dose_unit_name(units: &str) -> String {
    match units {
        "GY" => "Gy (DoseUnits GY)".into(),
        "RELATIVE" => "units relative to an implicit reference (DoseUnits RELATIVE)".into(),
        u => u.to_string(),
    }
}

/// Stored integers collected in their own type (no `i64` copy of the whole series).
enum Ints {
    U8(Vec<u8>),
    I8(Vec<i8>),
    U16(Vec<u16>),
    I16(Vec<i16>),
    U32(Vec<u32>),
    I32(Vec<i32>),
    None,
}

impl Ints {
    fn new(elem: Elem, n: usize) -> Ints {
        match elem {
            Elem::U8 => Ints::U8(Vec::with_capacity(n)),
            Elem::I8 => Ints::I8(Vec::with_capacity(n)),
            Elem::U16 => Ints::U16(Vec::with_capacity(n)),
            Elem::I16 => Ints::I16(Vec::with_capacity(n)),
            Elem::U32 => Ints::U32(Vec::with_capacity(n)),
            Elem::I32 => Ints::I32(Vec::with_capacity(n)),
            _ => Ints::None,
        }
    }

    /// Appends `v`, a value of the type's range ([`stored_value`] of that many bits).
    fn push(&mut self, v: i64) {
        match self {
            Ints::U8(x) => x.push(v as u8),
            Ints::I8(x) => x.push(v as i8),
            Ints::U16(x) => x.push(v as u16),
            Ints::I16(x) => x.push(v as i16),
            Ints::U32(x) => x.push(v as u32),
            Ints::I32(x) => x.push(v as i32),
            Ints::None => {}
        }
    }

    fn finish(self) -> RawSamples {
        match self {
            Ints::U8(x) => RawSamples::U8(x),
            Ints::I8(x) => RawSamples::I8(x),
            Ints::U16(x) => RawSamples::U16(x),
            Ints::I16(x) => RawSamples::I16(x),
            Ints::U32(x) => RawSamples::U32(x),
            Ints::I32(x) => RawSamples::I32(x),
            Ints::None => RawSamples::F64(Vec::new()),
        }
    }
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
