//! Zarr (v2 and v3) and OME-Zarr (OME-NGFF 0.4 and 0.5) reader, on the `zarrs` crate.
//!
//! What is read, and how:
//!
//! * A store is a directory (local filesystem only). The path given is a Zarr node: an array
//!   (`.zarray` in Zarr v2, `zarr.json` with `"node_type": "array"` in v3) or a group
//!   (`.zgroup`/`.zattrs`, or `zarr.json` with `"node_type": "group"`). A group must carry OME-NGFF
//!   `multiscales` metadata (or hold it in its child `0`, the bioformats2raw layout); an array
//!   inside an OME group (`image.zarr/0`) is read as that pyramid level, with the group's axes and
//!   scales. Sources: Zarr v2 spec (zarr-specs, "Zarr storage specification version 2", §Metadata),
//!   Zarr v3 core spec (§Array metadata, §Group metadata), OME-NGFF 0.4 and 0.5 (§"multiscales"
//!   metadata, §"axes" metadata, §"coordinateTransformations" metadata).
//! * Metadata is parsed here first (the shape, the data type, the memory order and the codecs), so
//!   what bravais does not read is refused by name before any chunk is touched; `zarrs` then
//!   decodes the chunks. Data types: `u1 i1 u2 i2 u4 i4 u8 i8 f4 f8` (v2 `dtype`, either byte
//!   order) and `uint8 … float64` (v3 `data_type`); 64-bit integers become `f64` as in every
//!   reader. Bool, float16, complex, datetime, string and structured types are refused.
//!   Zarr v2 `"order": "F"` is refused (rewrite in C order); C order maps the last array axis to
//!   bravais x, so `arr[z, y, x]` is sample `(x, y, z)`, and no axis is permuted.
//! * Codecs: Zarr v2 compressors `zstd`, `gzip`, `zlib`, `blosc` (with any of its internal
//!   compressors) or none, and no filters; Zarr v3 `bytes` (either endian), `zstd`, `gzip`,
//!   `blosc`, `crc32c` and `sharding_indexed` (chunks inside shards). zarr-python 3 and
//!   ome-zarr-py write zstd by default in both formats; zarr-python 2.x wrote Blosc(lz4). Anything
//!   else is refused with the codec's name and a zarr-python line that rewrites the array.
//! * Reading is lazy: only the chunks of the chosen pyramid level, and of the chosen frame, are
//!   read and decoded (one array subset), after [`check_size`] has accepted the subset's size.
//!   Zarr semantics: a chunk that is absent from the store holds the array's `fill_value`. A chunk
//!   that does not decode is an error naming the chunk's key.
//! * Pyramid levels (`multiscales[0].datasets`, finest first): [`ReadOptions::level`] picks one;
//!   by default the finest level whose single-frame volume fits [`ReadOptions::max_bytes`] and the
//!   sample index limit. When that is not level 0 a note on stderr says which level was opened and
//!   why. When no level fits, the error gives the coarsest level's size.
//! * Axes: the last three array axes must be the spatial ones (OME `"type": "space"`, which the
//!   specs order last as z, y, x); they become z, y, x. Other, leading axes (OME `time`, `channel`
//!   or custom; for a plain array, the first axis of a 4-D one) are frames: the frame axis is the
//!   time axis, else the channel axis, else the only leading axis; every other leading axis must
//!   have size 1. [`ReadOptions::frame`] picks the frame (index along that axis); `None` reads
//!   frame 0 (the render plan notes how many there are). So a channel axis is read one channel at
//!   a time like time points when the image has no time axis; an image with both several time
//!   points and several channels is refused (write the channel wanted on its own).
//! * Geometry: the OME `scale` of the level's `coordinateTransformations` (times the multiscale's
//!   own `coordinateTransformations`, which apply after the dataset's) gives the spacing of x, y, z
//!   and the `translation` (scaled likewise, then offset) the origin. Units: when the spatial axes
//!   declare different known length units (`nanometer`, `micrometer`, `millimeter`, …), the
//!   spacings are converted to the x axis's unit; otherwise units are not used (bravais has none).
//!   A plain array has spacing 1 and origin 0. Directions are the identity.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde_json::Value;
use zarrs::array::Array;
use zarrs::array_subset::ArraySubset;
use zarrs::filesystem::FilesystemStore;

use super::decode::{malformed, unsupported};
use super::{
    Elem, FrameAxis, Frames, IoError, MAX_SAMPLES, RawVolume, ReadOptions, check_size, describe,
};
use crate::volume::RawSamples;

/// The zarr-python line that rewrites an array bravais cannot decode.
const REWRITE_HINT: &str = "rewrite the array with zarr-python in C order with a zstd or gzip compressor, e.g. zarr.create_array(out, data=zarr.open_array(path)[...], compressors=zarr.codecs.ZstdCodec())";

/// One axis of the array, as OME-NGFF `axes` names it (a plain array's are unnamed).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// `x`, `y`, `z`, `t`, `c`, … (plain arrays: `dim_0`, …).
    pub name: String,
    /// `space`, `time`, `channel`, another string, or empty when not given.
    pub kind: String,
    /// The unit, when given.
    pub unit: Option<String>,
}

/// One pyramid level: one Zarr array.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The array's path inside the store root ("" for a store that is the array itself).
    pub path: String,
    /// Shape in array order (slowest axis first).
    pub shape: Vec<u64>,
    /// The chunk grid's chunk shape (for a sharded v3 array: the shard shape).
    pub chunks: Vec<u64>,
    /// Sample type.
    pub elem: Elem,
    /// `2` or `3`.
    pub zarr_format: u8,
    /// The codecs, as a short description (`zstd`, `blosc(lz4)`, `sharding(bytes, zstd)`, …).
    pub codecs: String,
    /// Scale per array axis (1 without OME metadata).
    pub scale: Vec<f64>,
    /// Translation per array axis (0 without OME metadata).
    pub translation: Vec<f64>,
}

impl Level {
    /// Dims `[x, y, z]` of one frame.
    pub fn dims(&self) -> [u64; 3] {
        let n = self.shape.len();
        [self.shape[n - 1], self.shape[n - 2], self.shape[n - 3]]
    }

    /// Bytes of one frame once decoded.
    pub fn frame_bytes(&self) -> u64 {
        self.dims()
            .iter()
            .fold(self.elem.decoded_size() as u64, |a, &d| a.saturating_mul(d))
    }

    /// Spacing `[x, y, z]`.
    pub fn spacing(&self) -> [f64; 3] {
        let n = self.scale.len();
        [self.scale[n - 1], self.scale[n - 2], self.scale[n - 3]]
    }

    /// Origin `[x, y, z]`.
    pub fn origin(&self) -> [f64; 3] {
        let n = self.translation.len();
        [
            self.translation[n - 1],
            self.translation[n - 2],
            self.translation[n - 3],
        ]
    }
}

/// A Zarr store as bravais reads it: the pyramid (one level for a plain array), its axes and how
/// frames are taken.
#[derive(Clone, Debug)]
pub struct Pyramid {
    /// The path as given (named in messages).
    pub file: PathBuf,
    /// The directory the level paths are relative to.
    pub root: PathBuf,
    /// The OME-NGFF version (`0.4`, `0.5`, …), `None` for a plain array.
    pub ome: Option<String>,
    /// The axes, in array order.
    pub axes: Vec<Axis>,
    /// The levels, finest first.
    pub levels: Vec<Level>,
    /// When the path named one array of an OME pyramid: that level, the only one read.
    pub fixed: Option<usize>,
    /// The axis frames are taken along, and how many there are.
    pub frame_axis: Option<(usize, u64)>,
    /// The spatial units, when they were converted to one (the x axis's).
    pub unit: Option<String>,
}

/// Whether `path` is a Zarr store or node: a name ending in `.zarr`, or a directory holding
/// Zarr metadata.
pub fn is_zarr(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase());
    if name.is_some_and(|n| n.ends_with(".zarr")) {
        return true;
    }
    path.is_dir()
        && [".zarray", ".zgroup", ".zattrs", "zarr.json"]
            .iter()
            .any(|m| path.join(m).is_file())
}

/// Reads one frame of one level of the Zarr store at `path` (module doc).
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let p = open(path)?;
    let (level, note) = p.choose(opts)?;
    let frame = p.frame(opts)?;
    let vol = p.read_level(level, frame, opts)?;
    if let Some(n) = note {
        eprintln!("bravais: note: {}", crate::message::line(&n));
    }
    Ok(vol)
}

/// Opens the store at `path` and reads its metadata (no chunk is read).
pub fn open(path: &Path) -> Result<Pyramid, IoError> {
    let file = path.display().to_string();
    if !path.is_dir() {
        let e = std::fs::metadata(path).err().unwrap_or_else(|| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "a Zarr store is a directory, this is a file",
            )
        });
        return Err(IoError::Open { file, source: e });
    }
    match node(path)? {
        Node::Array(meta) => {
            if let Some(p) = enclosing_pyramid(path)? {
                return Ok(p);
            }
            let level = parse_array(path, &meta, "")?;
            let n = level.shape.len();
            let mut p = Pyramid {
                file: path.to_path_buf(),
                root: path.to_path_buf(),
                ome: None,
                axes: (0..n)
                    .map(|i| Axis {
                        name: match n - i {
                            1 => "x".to_string(),
                            2 => "y".to_string(),
                            3 => "z".to_string(),
                            _ => format!("dim_{i}"),
                        },
                        kind: if i + 3 >= n { "space" } else { "" }.into(),
                        unit: None,
                    })
                    .collect(),
                levels: vec![Level {
                    scale: vec![1.0; n],
                    translation: vec![0.0; n],
                    ..level
                }],
                fixed: None,
                frame_axis: None,
                unit: None,
            };
            p.frame_axis = frame_axis(&file, &p.axes, &p.levels[0].shape)?;
            Ok(p)
        }
        Node::Group(attrs) => {
            if let Some(ms) = multiscales(&attrs) {
                return pyramid(path, path, &ms.0, ms.1, None);
            }
            let child = path.join("0");
            if child.is_dir()
                && let Ok(Node::Group(a)) = node(&child)
                && let Some(ms) = multiscales(&a)
            {
                return pyramid(path, &child, &ms.0, ms.1, None);
            }
            let arrays: Vec<String> = std::fs::read_dir(path)
                .into_iter()
                .flatten()
                .flatten()
                .filter(|e| matches!(node(&e.path()), Ok(Node::Array(_))))
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .take(5)
                .collect();
            Err(unsupported(
                &file,
                "a Zarr group without OME-NGFF multiscales metadata",
                if arrays.is_empty() {
                    "give the path of a 3-D or 4-D array inside it".to_string()
                } else {
                    format!(
                        "give the path of one of its arrays, e.g. {}",
                        path.join(&arrays[0]).display()
                    )
                },
            ))
        }
    }
}

/// A Zarr node's metadata: an array's (the whole JSON document) or a group's attributes.
enum Node {
    Array(Meta),
    Group(Value),
}

/// An array's metadata document and the file it came from.
struct Meta {
    json: Value,
    file: PathBuf,
    v3: bool,
}

/// Reads and parses a JSON metadata file; `None` when it does not exist.
fn read_json(path: &Path) -> Result<Option<Value>, IoError> {
    super::decode::regular(path, &path.display().to_string())?;
    let text = match std::fs::read(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(IoError::Read {
                file: path.display().to_string(),
                source,
            });
        }
    };
    serde_json::from_slice(&text).map(Some).map_err(|e| {
        malformed(
            &path.display().to_string(),
            format!("line {} column {}", e.line(), e.column()),
            format!("not valid JSON ({})", crate::message::line(&e.to_string())),
        )
    })
}

/// The node at `dir`: v3 `zarr.json` first, then v2 `.zarray`, `.zgroup`/`.zattrs`.
fn node(dir: &Path) -> Result<Node, IoError> {
    let j3 = dir.join("zarr.json");
    if let Some(v) = read_json(&j3)? {
        let kind = v.get("node_type").and_then(Value::as_str);
        return match kind {
            Some("array") => Ok(Node::Array(Meta {
                json: v,
                file: j3,
                v3: true,
            })),
            Some("group") => Ok(Node::Group(
                v.get("attributes").cloned().unwrap_or(Value::Null),
            )),
            _ => Err(malformed(
                &j3.display().to_string(),
                "node_type",
                format!(
                    "must be \"array\" or \"group\", found {}",
                    kind.map_or("nothing".to_string(), |k| format!("{k:?}"))
                ),
            )),
        };
    }
    let za = dir.join(".zarray");
    if let Some(v) = read_json(&za)? {
        return Ok(Node::Array(Meta {
            json: v,
            file: za,
            v3: false,
        }));
    }
    let zg = dir.join(".zgroup");
    let attrs = read_json(&dir.join(".zattrs"))?;
    if read_json(&zg)?.is_some() || attrs.is_some() {
        return Ok(Node::Group(attrs.unwrap_or(Value::Null)));
    }
    Err(IoError::Open {
        file: dir.display().to_string(),
        source: std::io::Error::new(
            std::io::ErrorKind::NotFound,
            "no Zarr metadata here (zarr.json, .zarray, .zgroup or .zattrs); give the store's directory",
        ),
    })
}

/// The OME `multiscales` list of a group's attributes (0.5: under `ome`, with its version there;
/// 0.4: at the top, the version in each multiscale) and the version.
fn multiscales(attrs: &Value) -> Option<(Value, Option<String>)> {
    let ome = attrs.get("ome");
    let (ms, version) = match ome.and_then(|o| o.get("multiscales")) {
        Some(m) => (m, ome.and_then(|o| o.get("version"))),
        None => {
            let m = attrs.get("multiscales")?;
            (m, m.get(0).and_then(|m| m.get("version")))
        }
    };
    Some((
        ms.clone(),
        version.and_then(Value::as_str).map(str::to_string),
    ))
}

/// The OME pyramid around the array at `path`, when its parent group's multiscales lists it.
fn enclosing_pyramid(path: &Path) -> Result<Option<Pyramid>, IoError> {
    let Some(parent) = path.parent().filter(|p| p.is_dir()) else {
        return Ok(None);
    };
    let Ok(Node::Group(attrs)) = node(parent) else {
        return Ok(None);
    };
    let Some((ms, version)) = multiscales(&attrs) else {
        return Ok(None);
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    let datasets = ms
        .get(0)
        .and_then(|m| m.get("datasets"))
        .and_then(Value::as_array);
    let Some(i) = datasets.and_then(|d| {
        d.iter().position(|ds| {
            ds.get("path")
                .and_then(Value::as_str)
                .map(|s| s.trim_matches('/'))
                == name.as_deref()
        })
    }) else {
        return Ok(None);
    };
    pyramid(path, parent, &ms, version, Some(i)).map(Some)
}

fn num_list(v: Option<&Value>) -> Option<Vec<f64>> {
    v?.as_array()?.iter().map(Value::as_f64).collect()
}

fn u64_list(v: Option<&Value>) -> Option<Vec<u64>> {
    v?.as_array()?.iter().map(Value::as_u64).collect()
}

/// Scale and translation of a `coordinateTransformations` list (OME-NGFF 0.4/0.5: exactly one
/// `scale`, then at most one `translation`), for `n` axes.
fn transforms(
    file: &str,
    place: &str,
    v: Option<&Value>,
    n: usize,
) -> Result<(Vec<f64>, Vec<f64>), IoError> {
    let mut scale = vec![1.0; n];
    let mut trans = vec![0.0; n];
    let Some(list) = v else {
        return Ok((scale, trans));
    };
    let list = list.as_array().ok_or_else(|| {
        malformed(
            file,
            place,
            "coordinateTransformations must be a list".to_string(),
        )
    })?;
    for t in list {
        let kind = t.get("type").and_then(Value::as_str).unwrap_or("");
        let target = match kind {
            "scale" => &mut scale,
            "translation" => &mut trans,
            "identity" => continue,
            other => {
                return Err(unsupported(
                    file,
                    format!("{place}: coordinate transformation {other:?}"),
                    "bravais reads scale and translation transformations (OME-NGFF 0.4/0.5); rewrite the metadata with those",
                ));
            }
        };
        if t.get("path").is_some() && t.get(kind).is_none() {
            return Err(unsupported(
                file,
                format!("{place}: a {kind} stored in a separate file (\"path\")"),
                "give the values inline in the metadata",
            ));
        }
        let vals = num_list(t.get(kind)).ok_or_else(|| {
            malformed(file, place, format!("the {kind} must be a list of numbers"))
        })?;
        if vals.len() != n {
            return Err(malformed(
                file,
                place,
                format!("the {kind} has {} values for {n} axes", vals.len()),
            ));
        }
        *target = vals;
    }
    Ok((scale, trans))
}

/// The power of ten of a metre per unit, for the length units of OME-NGFF's list (UDUNITS-2
/// names); conversions multiply by `10^(from - to)`, exact for the integer powers.
fn metres(unit: &str) -> Option<i32> {
    Some(match unit {
        "angstrom" => -10,
        "picometer" => -12,
        "nanometer" => -9,
        "micrometer" => -6,
        "millimeter" => -3,
        "centimeter" => -2,
        "decimeter" => -1,
        "meter" => 0,
        "kilometer" => 3,
        _ => return None,
    })
}

/// The pyramid of the multiscales `ms` in group `group`; `file` is the path given.
fn pyramid(
    file_path: &Path,
    group: &Path,
    ms: &Value,
    version: Option<String>,
    fixed: Option<usize>,
) -> Result<Pyramid, IoError> {
    let file = file_path.display().to_string();
    let meta_file = if group.join("zarr.json").is_file() {
        group.join("zarr.json")
    } else {
        group.join(".zattrs")
    };
    let mf = meta_file.display().to_string();
    let m = ms
        .get(0)
        .ok_or_else(|| malformed(&mf, "multiscales", "must be a non-empty list"))?;
    let axes_v = m.get("axes").and_then(Value::as_array);
    let datasets = m
        .get("datasets")
        .and_then(Value::as_array)
        .filter(|d| !d.is_empty())
        .ok_or_else(|| {
            malformed(
                &mf,
                "multiscales[0].datasets",
                "must be a non-empty list of {\"path\": …}",
            )
        })?;
    let mut levels = Vec::new();
    for (i, ds) in datasets.iter().enumerate() {
        let place = format!("multiscales[0].datasets[{i}]");
        let path = ds
            .get("path")
            .and_then(Value::as_str)
            .ok_or_else(|| malformed(&mf, &place, "has no \"path\""))?
            .trim_matches('/')
            .to_string();
        let dir = group.join(&path);
        let meta = match node(&dir)? {
            Node::Array(m) => m,
            Node::Group(_) => {
                return Err(malformed(
                    &mf,
                    &place,
                    format!("\"{path}\" is a group, not an array"),
                ));
            }
        };
        let mut level = parse_array(&dir, &meta, &path)?;
        let n = level.shape.len();
        let (s, t) = transforms(&mf, &place, ds.get("coordinateTransformations"), n)?;
        let (gs, gt) = transforms(&mf, "multiscales[0]", m.get("coordinateTransformations"), n)?;
        level.scale = s.iter().zip(&gs).map(|(a, b)| a * b).collect();
        level.translation = t
            .iter()
            .zip(&gs)
            .zip(&gt)
            .map(|((t, s), g)| t * s + g)
            .collect();
        if let Some(j) = level
            .scale
            .iter()
            .position(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err(malformed(
                &mf,
                &place,
                format!(
                    "scale of axis {j} is {}; scales must be positive",
                    level.scale[j]
                ),
            ));
        }
        if level.translation.iter().any(|v| !v.is_finite()) {
            return Err(malformed(&mf, &place, "translation must be finite"));
        }
        if let Some(first) = levels.first() {
            let first: &Level = first;
            if first.shape.len() != n {
                return Err(malformed(
                    &mf,
                    &place,
                    format!("level {i} has {n} axes, level 0 has {}", first.shape.len()),
                ));
            }
        }
        levels.push(level);
    }
    let n = levels[0].shape.len();
    let mut axes: Vec<Axis> = match axes_v {
        Some(list) => list
            .iter()
            .map(|a| match a {
                Value::String(s) => Axis {
                    name: s.clone(),
                    kind: match s.as_str() {
                        "x" | "y" | "z" => "space",
                        "t" => "time",
                        "c" => "channel",
                        _ => "",
                    }
                    .into(),
                    unit: None,
                },
                _ => Axis {
                    name: a
                        .get("name")
                        .and_then(Value::as_str)
                        .unwrap_or("")
                        .to_string(),
                    kind: a
                        .get("type")
                        .and_then(Value::as_str)
                        .unwrap_or("")
                        .to_string(),
                    unit: a.get("unit").and_then(Value::as_str).map(str::to_string),
                },
            })
            .collect(),
        // OME-NGFF before 0.3 had no axes: always t, c, z, y, x.
        None => ["t", "c", "z", "y", "x"][5 - n.min(5)..]
            .iter()
            .map(|s| Axis {
                name: s.to_string(),
                kind: if matches!(*s, "x" | "y" | "z") {
                    "space"
                } else {
                    ""
                }
                .into(),
                unit: None,
            })
            .collect(),
    };
    if axes.len() != n {
        return Err(malformed(
            &mf,
            "multiscales[0].axes",
            format!("{} axes for arrays of {n} dimensions", axes.len()),
        ));
    }
    for a in &mut axes {
        if a.kind.is_empty() && matches!(a.name.as_str(), "x" | "y" | "z") {
            a.kind = "space".into();
        }
    }
    let spatial = axes.iter().filter(|a| a.kind == "space").count();
    if n < 3 || spatial != 3 || axes[n - 3..].iter().any(|a| a.kind != "space") {
        return Err(unsupported(
            &file,
            format!(
                "OME axes {}: bravais needs three spatial axes, the last three",
                axes.iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            "a volume's axes are [t,] [c,] z, y, x",
        ));
    }
    // One length unit for the three spatial axes: convert to x's when they differ.
    let mut unit = None;
    let units: Vec<Option<&str>> = axes[n - 3..].iter().map(|a| a.unit.as_deref()).collect();
    if units.iter().any(|u| *u != units[2])
        && let Some(to) = units[2].and_then(metres)
        && units.iter().all(|u| u.and_then(metres).is_some())
    {
        for level in &mut levels {
            for (k, u) in units.iter().enumerate() {
                let f = 10f64.powi(u.and_then(metres).unwrap_or(to) - to);
                level.scale[n - 3 + k] *= f;
                level.translation[n - 3 + k] *= f;
            }
        }
        unit = units[2].map(str::to_string);
    }
    let frame_axis = frame_axis(&file, &axes, &levels[0].shape)?;
    Ok(Pyramid {
        file: file_path.to_path_buf(),
        root: group.to_path_buf(),
        ome: version,
        axes,
        levels,
        fixed,
        frame_axis,
        unit,
    })
}

/// The axis frames are taken along (module doc), and their count; an error when another leading
/// axis has more than one entry.
fn frame_axis(file: &str, axes: &[Axis], shape: &[u64]) -> Result<Option<(usize, u64)>, IoError> {
    let lead = shape.len().saturating_sub(3);
    if lead == 0 {
        return Ok(None);
    }
    let pick = (0..lead)
        .find(|&i| axes[i].kind == "time")
        .or_else(|| (0..lead).find(|&i| axes[i].kind == "channel"))
        .unwrap_or(0);
    if let Some(j) = (0..lead).find(|&j| j != pick && shape[j] > 1) {
        return Err(unsupported(
            file,
            format!(
                "axis '{}' has {} entries besides the {} frames along '{}'",
                axes[j].name, shape[j], shape[pick], axes[pick].name
            ),
            "bravais reads one 3-D frame; write the channel (or time point) wanted on its own",
        ));
    }
    Ok(Some((pick, shape[pick])))
}

/// The element type of a v2 `dtype` (`<u2`, `|u1`, `>f8`, …) or v3 `data_type`.
fn parse_dtype(file: &str, meta: &Meta) -> Result<Elem, IoError> {
    let (key, hint) = if meta.v3 {
        ("data_type", "uint8 … float64")
    } else {
        ("dtype", "|u1 … <f8")
    };
    let v = meta.json.get(key);
    let s = v.and_then(Value::as_str).ok_or_else(|| {
        if v.is_some() {
            unsupported(
                file,
                format!("{key} {}", v.map(Value::to_string).unwrap_or_default()),
                format!("bravais reads numeric types ({hint}); {REWRITE_HINT}"),
            )
        } else {
            malformed(file, key, "is missing")
        }
    })?;
    let name = if meta.v3 {
        s
    } else {
        s.trim_start_matches(['<', '>', '|', '='])
    };
    let elem = match name {
        "u1" | "uint8" => Elem::U8,
        "i1" | "int8" => Elem::I8,
        "u2" | "uint16" => Elem::U16,
        "i2" | "int16" => Elem::I16,
        "u4" | "uint32" => Elem::U32,
        "i4" | "int32" => Elem::I32,
        "u8" | "uint64" => Elem::U64,
        "i8" | "int64" => Elem::I64,
        "f4" | "float32" => Elem::F32,
        "f8" | "float64" => Elem::F64,
        _ => {
            return Err(unsupported(
                file,
                format!("{key} {s:?}"),
                "bravais reads u8, i8, u16, i16, u32, i32, u64, i64, f32 and f64 samples; convert the array, e.g. zarr.create_array(out, data=zarr.open_array(path)[...].astype('float32'))",
            ));
        }
    };
    Ok(elem)
}

/// A short description of the codecs, or an error naming one bravais does not decode.
fn parse_codecs(file: &str, meta: &Meta) -> Result<String, IoError> {
    let bad = |what: String| unsupported(file, what, REWRITE_HINT);
    if !meta.v3 {
        if let Some(f) = meta.json.get("filters").and_then(Value::as_array)
            && !f.is_empty()
        {
            let ids: Vec<&str> = f
                .iter()
                .map(|x| x.get("id").and_then(Value::as_str).unwrap_or("?"))
                .collect();
            return Err(bad(format!("Zarr v2 filters {}", ids.join(", "))));
        }
        return match meta.json.get("compressor") {
            None | Some(Value::Null) => Ok("none".into()),
            Some(c) => {
                let id = c.get("id").and_then(Value::as_str).unwrap_or("?");
                match id {
                    "zstd" | "gzip" | "zlib" => Ok(id.into()),
                    "blosc" => Ok(format!(
                        "blosc({})",
                        c.get("cname").and_then(Value::as_str).unwrap_or("?")
                    )),
                    _ => Err(bad(format!("compressor {id:?}"))),
                }
            }
        };
    }
    fn names(file: &str, list: Option<&Value>) -> Result<Vec<String>, IoError> {
        let list = list
            .and_then(Value::as_array)
            .ok_or_else(|| malformed(file, "codecs", "must be a list of codecs"))?;
        let mut out = Vec::new();
        for c in list {
            let name = c
                .get("name")
                .and_then(Value::as_str)
                .or_else(|| c.as_str())
                .unwrap_or("?");
            match name {
                "bytes" | "zstd" | "gzip" | "crc32c" => out.push(name.to_string()),
                "blosc" => out.push(format!(
                    "blosc({})",
                    c.pointer("/configuration/cname")
                        .and_then(Value::as_str)
                        .unwrap_or("?")
                )),
                "sharding_indexed" => {
                    let inner = names(file, c.pointer("/configuration/codecs"))?;
                    names(file, c.pointer("/configuration/index_codecs"))?;
                    out.push(format!("sharding({})", inner.join(", ")));
                }
                _ => {
                    return Err(unsupported(file, format!("codec {name:?}"), REWRITE_HINT));
                }
            }
        }
        Ok(out)
    }
    Ok(names(file, meta.json.get("codecs"))?.join(", "))
}

/// The level described by the array metadata `meta` of the array at `dir`.
fn parse_array(dir: &Path, meta: &Meta, path: &str) -> Result<Level, IoError> {
    let mf = meta.file.display().to_string();
    let shape = u64_list(meta.json.get("shape"))
        .ok_or_else(|| malformed(&mf, "shape", "must be a list of non-negative integers"))?;
    if !(3..=5).contains(&shape.len()) {
        return Err(unsupported(
            &dir.display().to_string(),
            format!("a {}-D array (shape {:?})", shape.len(), shape),
            "bravais reads 3-D arrays (z, y, x) and 4-D or 5-D ones of 3-D frames",
        ));
    }
    if let Some(i) = shape.iter().position(|&s| s == 0) {
        return Err(malformed(&mf, "shape", format!("axis {i} has length 0")));
    }
    let chunks = if meta.v3 {
        u64_list(meta.json.pointer("/chunk_grid/configuration/chunk_shape"))
    } else {
        u64_list(meta.json.get("chunks"))
    }
    .filter(|c| c.len() == shape.len() && c.iter().all(|&c| c > 0))
    .ok_or_else(|| {
        malformed(
            &mf,
            if meta.v3 { "chunk_grid" } else { "chunks" },
            format!(
                "must be {} positive integers (a regular chunk grid)",
                shape.len()
            ),
        )
    })?;
    if meta.v3
        && let Some(g) = meta
            .json
            .pointer("/chunk_grid/name")
            .and_then(Value::as_str)
        && g != "regular"
    {
        return Err(unsupported(&mf, format!("chunk grid {g:?}"), REWRITE_HINT));
    }
    if !meta.v3 && meta.json.get("order").and_then(Value::as_str) == Some("F") {
        return Err(unsupported(
            &mf,
            "Zarr v2 \"order\": \"F\" (Fortran order chunks)",
            REWRITE_HINT,
        ));
    }
    let elem = parse_dtype(&mf, meta)?;
    let codecs = parse_codecs(&mf, meta)?;
    let n = shape.len();
    Ok(Level {
        path: path.to_string(),
        shape,
        chunks,
        elem,
        zarr_format: if meta.v3 { 3 } else { 2 },
        codecs,
        scale: vec![1.0; n],
        translation: vec![0.0; n],
    })
}

impl Pyramid {
    /// The level [`read`] opens with `opts`, and the note to print when it is not the finest.
    pub fn choose(&self, opts: &ReadOptions) -> Result<(usize, Option<String>), IoError> {
        let file = self.file.display().to_string();
        let last = self.levels.len() - 1;
        if let Some(i) = self.fixed {
            if let Some(l) = opts.level.filter(|&l| l != i) {
                return Err(unsupported(
                    &file,
                    format!("--level {l} for an array that is level {i} of its pyramid"),
                    format!("open the pyramid {} to choose a level", self.root.display()),
                ));
            }
            return Ok((i, None));
        }
        if let Some(l) = opts.level {
            if l > last {
                return Err(unsupported(
                    &file,
                    format!(
                        "--level {l}: the store has {} level{} (0 to {last})",
                        last + 1,
                        if last == 0 { "" } else { "s" }
                    ),
                    "pick one that exists; bravais info lists them",
                ));
            }
            return Ok((l, None));
        }
        let fits = |l: &Level| {
            l.frame_bytes() <= opts.max_bytes
                && l.dims()
                    .iter()
                    .try_fold(1u64, |a, &d| a.checked_mul(d))
                    .is_some_and(|c| c <= MAX_SAMPLES)
        };
        match self.levels.iter().position(fits) {
            Some(0) => Ok((0, None)),
            Some(i) => {
                let l0 = &self.levels[0];
                let d = self.levels[i].dims();
                Ok((
                    i,
                    Some(format!(
                        "{file}: opened pyramid level {i} ({}×{}×{}): level 0 ({}) needs {} bytes, over the memory limit of {}; --level N picks a level, --max-memory raises the limit",
                        d[0],
                        d[1],
                        d[2],
                        describe(&l0.dims(), l0.elem),
                        l0.frame_bytes(),
                        opts.max_bytes
                    )),
                ))
            }
            None => {
                let l = &self.levels[last];
                Err(IoError::MemoryLimit {
                    file,
                    what: format!(
                        "the samples of even the coarsest pyramid level ({last}: {})",
                        describe(&l.dims(), l.elem)
                    ),
                    need: l.frame_bytes(),
                    limit: opts.max_bytes,
                })
            }
        }
    }

    /// The frame [`read`] reads with `opts` (0 without a frame axis), of how many
    /// ([`super::pick_frame`]: a frame past the end is [`IoError::NoSuchFrame`]).
    pub fn frame(&self, opts: &ReadOptions) -> Result<Frames, IoError> {
        let axis = match self.frame_axis {
            Some((a, _)) if self.axes[a].kind == "time" => FrameAxis::Time,
            Some((a, _)) if self.axes[a].kind == "channel" => FrameAxis::Channel,
            _ => FrameAxis::Frame,
        };
        super::pick_frame(&self.file, (self.frame_axis.map_or(1, |f| f.1), axis), opts)
    }

    /// Reads frame `frame` of level `level`: only the chunks that hold it.
    pub fn read_level(
        &self,
        level: usize,
        frame: Frames,
        opts: &ReadOptions,
    ) -> Result<RawVolume, IoError> {
        let file = self.file.display().to_string();
        let l = &self.levels[level];
        let dims = l.dims();
        let hint = "pick a coarser pyramid level with --level, or crop the volume";
        check_size(&self.file, &dims, l.elem, opts, hint)?;
        // One chunk is decoded whole even when the subset needs part of it, over all its axes
        // (a 4D chunk spanning many frames is decoded for one).
        check_size(
            &self.file,
            &l.chunks,
            l.elem,
            opts,
            "rewrite the array with smaller chunks",
        )?;
        let array_dir = if l.path.is_empty() {
            self.root.clone()
        } else {
            self.root.join(&l.path)
        };
        let shown = array_dir.display().to_string();
        // zarrs opens chunk files as it reads them (a FIFO among them would block it) and
        // decodes each whole before it checks its size: both are checked first
        let chunk_bytes = l.chunks.iter().product::<u64>() * l.elem.size() as u64;
        super::zarr_bombs::check_chunks(&array_dir, &l.codecs, chunk_bytes, opts.max_bytes)?;
        let store = FilesystemStore::new(&self.root).map_err(|e| IoError::Open {
            file: file.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        let key = format!("/{}", l.path);
        let array = Array::open(Arc::new(store), &key).map_err(|e| {
            unsupported(
                &shown,
                format!(
                    "zarrs cannot open the array ({})",
                    crate::message::line(&e.to_string())
                ),
                REWRITE_HINT,
            )
        })?;
        let n = l.shape.len();
        let ranges: Vec<std::ops::Range<u64>> = (0..n)
            .map(|i| {
                if i + 3 >= n {
                    0..l.shape[i]
                } else if self.frame_axis.is_some_and(|f| f.0 == i) {
                    frame.index as u64..frame.index as u64 + 1
                } else {
                    0..1
                }
            })
            .collect();
        let subset = ArraySubset::new_with_ranges(&ranges);
        macro_rules! get {
            ($t:ty) => {
                array.retrieve_array_subset_elements::<$t>(&subset)
            };
        }
        let samples = match l.elem {
            Elem::U8 => get!(u8).map(RawSamples::U8),
            Elem::I8 => get!(i8).map(RawSamples::I8),
            Elem::U16 => get!(u16).map(RawSamples::U16),
            Elem::I16 => get!(i16).map(RawSamples::I16),
            Elem::U32 => get!(u32).map(RawSamples::U32),
            Elem::I32 => get!(i32).map(RawSamples::I32),
            Elem::U64 => {
                get!(u64).map(|v| RawSamples::F64(v.into_iter().map(|x| x as f64).collect()))
            }
            Elem::I64 => {
                get!(i64).map(|v| RawSamples::F64(v.into_iter().map(|x| x as f64).collect()))
            }
            Elem::F32 => get!(f32).map(RawSamples::F32),
            Elem::F64 => get!(f64).map(RawSamples::F64),
        };
        let samples = samples.map_err(|e| chunk_error(&array, &subset, &shown, e))?;
        Ok(RawVolume {
            frames: frame,
            // OME-NGFF axes carry units but no anatomical direction: physical, not patient.
            space: super::Space::Physical {
                from: "OME-Zarr coordinateTransformations",
            },
            ..RawVolume::cc(dims.map(|d| d as usize), l.spacing(), l.origin(), samples)
        })
    }
}

/// The error for a failed subset read: names the first chunk that does not decode, when one
/// does not (found by decoding the chunks again one by one, only on this error path).
fn chunk_error<S>(
    array: &Array<S>,
    subset: &ArraySubset,
    shown: &str,
    e: zarrs::array::ArrayError,
) -> IoError
where
    S: ?Sized + zarrs::storage::ReadableStorageTraits + 'static,
{
    let found = array
        .chunks_in_array_subset(subset)
        .ok()
        .flatten()
        .and_then(|chunks| {
            chunks.indices().into_iter().find_map(|c| {
                array
                    .retrieve_chunk(&c)
                    .err()
                    .map(|err| (array.chunk_key(&c), err))
            })
        });
    let (what, err) = match found {
        Some((key, err)) => (format!("chunk {key}"), err),
        None => ("a chunk".to_string(), e),
    };
    IoError::Read {
        file: shown.to_string(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "{what} does not decode ({})",
                crate::message::line(&err.to_string())
            ),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::io::test_support::limited;

    /// Writes `files` (relative path, bytes) under a fresh temporary folder.
    fn store(files: &[(&str, &[u8])]) -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        for (name, bytes) in files {
            let p = d.path().join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        }
        d
    }

    const ZARRAY: &str = r#"{"zarr_format": 2, "shape": [2, 3, 4], "chunks": [1, 3, 4],
        "dtype": "<u2", "compressor": null, "fill_value": 9, "order": "C", "filters": null}"#;

    fn u16s(v: impl IntoIterator<Item = u16>) -> Vec<u8> {
        v.into_iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    #[test]
    fn v2_uncompressed_with_a_missing_chunk_reads_the_fill_value() {
        let c0 = u16s(0..12);
        let d = store(&[("a.zarr/.zarray", ZARRAY.as_bytes()), ("a.zarr/0.0.0", &c0)]);
        let p = d.path().join("a.zarr");
        assert!(is_zarr(&p));
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(v.dims, [4, 3, 2]);
        assert_eq!(v.spacing, [1.0; 3]);
        let want: Vec<f64> = (0..12).chain([9; 12]).map(f64::from).collect();
        let got: Vec<f64> = (0..v.samples.len()).map(|i| v.samples.get(i)).collect();
        assert_eq!(got, want);
    }

    #[test]
    fn ome_pyramid_levels_scales_and_the_default_choice() {
        let attrs = r#"{"multiscales": [{"version": "0.4",
            "axes": [{"name": "z", "type": "space", "unit": "micrometer"},
                     {"name": "y", "type": "space", "unit": "micrometer"},
                     {"name": "x", "type": "space", "unit": "nanometer"}],
            "datasets": [
              {"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [2, 1, 500]}]},
              {"path": "1", "coordinateTransformations": [{"type": "scale", "scale": [4, 2, 1000]},
                                                         {"type": "translation", "translation": [1, 0.5, 250]}]}],
            "coordinateTransformations": [{"type": "scale", "scale": [1, 1, 2]}]}]}"#;
        let a1 = ZARRAY
            .replace("[2, 3, 4]", "[1, 2, 2]")
            .replace("[1, 3, 4]", "[1, 2, 2]");
        let c1 = u16s([5, 6, 7, 8]);
        let d = store(&[
            ("p.zarr/.zgroup", br#"{"zarr_format": 2}"#),
            ("p.zarr/.zattrs", attrs.as_bytes()),
            ("p.zarr/0/.zarray", ZARRAY.as_bytes()),
            ("p.zarr/1/.zarray", a1.as_bytes()),
            ("p.zarr/1/0.0.0", &c1),
        ]);
        let p = d.path().join("p.zarr");
        let pyr = open(&p).unwrap();
        assert_eq!(pyr.levels.len(), 2);
        assert_eq!(pyr.ome.as_deref(), Some("0.4"));
        // x: 500 nm × 2 = 1 µm; all in the x unit (nanometer).
        assert_eq!(pyr.levels[0].spacing(), [1000.0, 1000.0, 2000.0]);
        assert_eq!(pyr.levels[1].spacing(), [2000.0, 2000.0, 4000.0]);
        assert_eq!(pyr.levels[1].origin(), [500.0, 500.0, 1000.0]);
        assert_eq!(pyr.choose(&limited(1 << 20)).unwrap(), (0, None));
        let (l, note) = pyr.choose(&limited(20)).unwrap();
        assert_eq!(l, 1);
        assert!(note.unwrap().contains("--level"));
        let e = pyr.choose(&limited(4)).unwrap_err().to_string();
        assert!(e.contains("coarsest pyramid level"), "{e}");
        let v = read(
            &p,
            &ReadOptions {
                level: Some(1),
                ..ReadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(v.dims, [2, 2, 1]);
        assert_eq!(v.samples.get(3), 8.0);
        // The array inside the pyramid reads as its level, with the group's scales.
        let v = read(&p.join("1"), &ReadOptions::default()).unwrap();
        assert_eq!(v.spacing, [2000.0, 2000.0, 4000.0]);
        let e = read(
            &p,
            &ReadOptions {
                level: Some(2),
                ..ReadOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--level 2: the store has 2 levels"), "{e}");
    }

    #[test]
    fn v3_frames_along_the_first_axis() {
        let meta = r#"{"zarr_format": 3, "node_type": "array", "shape": [3, 1, 2, 2],
            "data_type": "int16", "chunk_grid": {"name": "regular", "configuration": {"chunk_shape": [1, 1, 2, 2]}},
            "chunk_key_encoding": {"name": "default", "configuration": {"separator": "/"}},
            "fill_value": 0, "codecs": [{"name": "bytes", "configuration": {"endian": "little"}}]}"#;
        let c2: Vec<u8> = [-1i16, -2, -3, -4]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let d = store(&[
            ("f.zarr/zarr.json", meta.as_bytes()),
            ("f.zarr/c/2/0/0/0", &c2),
        ]);
        let p = d.path().join("f.zarr");
        let opts = ReadOptions {
            frame: Some(2),
            ..ReadOptions::default()
        };
        let v = read(&p, &opts).unwrap();
        assert_eq!(v.dims, [2, 2, 1]);
        assert_eq!(v.samples.get(3), -4.0);
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(v.samples.get(0), 0.0);
        let e = read(
            &p,
            &ReadOptions {
                frame: Some(3),
                ..ReadOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("has 3 frame(s)") && e.contains("no frame 3"),
            "{e}"
        );
    }

    #[test]
    fn refusals_name_what_is_wrong() {
        let cases: &[(&str, &str)] = &[
            (r#"{"zarr_format": 2, "shape": [3, 4"#, "not valid JSON"),
            (&ZARRAY.replace("<u2", "<c8"), "\"<c8\""),
            (
                &ZARRAY.replace(
                    "[2, 3, 4], \"chunks\": [1, 3, 4]",
                    "[3, 4], \"chunks\": [3, 4]",
                ),
                "2-D array",
            ),
            (&ZARRAY.replace("\"C\"", "\"F\""), "order"),
            (
                &ZARRAY.replace("null, \"fill", "{\"id\": \"lzma\"}, \"fill"),
                "\"lzma\"",
            ),
        ];
        for (meta, needle) in cases {
            let d = store(&[("b.zarr/.zarray", meta.as_bytes())]);
            let e = read(&d.path().join("b.zarr"), &ReadOptions::default())
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
            assert!(e.contains("b.zarr"), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
        // A chunk with the wrong size is named.
        let d = store(&[
            ("c.zarr/.zarray", ZARRAY.as_bytes()),
            ("c.zarr/1.0.0", b"short"),
        ]);
        let e = read(&d.path().join("c.zarr"), &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("chunk 1.0.0 does not decode"), "{e}");
    }
}
