//! Settings given on the command line that replace a scene's: the merge of `bravais render`'s
//! (and `view`'s, `profile`'s) options over a scene file or the embedded default scene.
//!
//! The rules, in the order they are checked:
//!
//! 1. A positional file that is a volume (a known volume extension, or any file when `--dims`
//!    describes headerless raw data) is `--volume` on the default scene; giving both is an error.
//! 2. `--volume` and `--signal` each replace the scene's volume source; giving both is an error.
//! 3. `--lattice` and `--samples` apply only to synthetic signals (a file brings its own lattice).
//! 4. Every other option given replaces the scene's value; absent options keep it.
//! 5. The reader options come from the command line; `--non-finite` wins over the scene's
//!    `volume.non_finite`.
//!
//! Values are the core types (a [`FilterKind`], a [`Mode`], …), parsed once by their tables.

use std::path::PathBuf;

use crate::lattice::Lattice;
use crate::recon::{FilterKind, GradientMethod};
use crate::render::shade::Shading;
use crate::render::{Mode, Projection};
use crate::scene::{Scene, SceneError};
use crate::volume::Layout;
use crate::volume::io::{self, Elem, NonFinite, RawSpec, ReadOptions};
use crate::volume::synth::Signal;

/// Why the overrides do not apply: contradictory options, or a scene file that does not read.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// Options that contradict each other or the scene.
    #[error("{0}")]
    Conflict(String),
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// How volume files are read, as given on the command line (`--max-memory`, the headerless raw
/// layout, `--non-finite`); `None` is "not given". Also the clap arguments of every command that
/// reads a volume.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ReadOverrides {
    /// Most memory one volume's samples may take (e.g. 4G, 512M); checked against the file's
    /// declared sizes before reading. Default: BRAVAIS_MAX_MEMORY, else half the physical memory.
    #[arg(long, value_name = "BYTES", value_parser = io::parse_bytes)]
    pub max_memory: Option<u64>,
    /// Headerless raw data: samples per axis, x fastest (e.g. 256,256,128).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple::<usize>)]
    pub dims: Option<[usize; 3]>,
    /// Headerless raw data: voxel type (u8, i8, u16, i16, u32, i32, f32, f64).
    #[arg(long = "type", value_name = "T", value_parser = parse_elem)]
    pub elem: Option<Elem>,
    /// Headerless raw data: byte order of multi-byte voxels (little or big).
    #[arg(long, value_name = "little|big", value_parser = ["little", "big"])]
    pub endian: Option<String>,
    /// Headerless raw data: bytes to skip at the start of the file.
    #[arg(long, value_name = "BYTES")]
    pub offset: Option<u64>,
    /// Headerless raw data: sample spacing per axis (default 1,1,1).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple::<f64>)]
    pub spacing: Option<[f64; 3]>,
    /// NaN and infinite samples: no-data (the default: transparent, never a surface), error
    /// (refuse the file, naming the first), or replace them with zero, min or max (of the
    /// finite samples) or a number.
    #[arg(long, value_name = "POLICY", value_parser = str::parse::<NonFinite>, allow_hyphen_values = true)]
    pub non_finite: Option<NonFinite>,
    /// Which 3D frame of a 4D file (time point, channel) to read, from 0 (default 0, noted on
    /// stderr; `bravais info` lists the frames and what they are).
    #[arg(long, value_name = "N")]
    pub frame: Option<usize>,
    /// DICOM folder with several series: the one to open, by SeriesInstanceUID or by its
    /// 0-based index in the list `bravais info FOLDER` prints.
    #[arg(long, value_name = "UID|INDEX")]
    pub series: Option<String>,
    /// DICOM series whose slices repeat positions in several acquisitions: the one to open,
    /// by its AcquisitionNumber (`bravais info` and the error list them).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub acquisition: Option<i64>,
    /// Multiscale pyramid level to read (OME-Zarr; 0 is the finest). Default: the finest level
    /// that fits the memory limit.
    #[arg(long, value_name = "N")]
    pub level: Option<usize>,
}

impl ReadOverrides {
    /// Loading options with these reader options.
    pub fn load_options(&self) -> Result<io::LoadOptions, String> {
        Ok(io::LoadOptions {
            read: self.options()?,
            ..io::LoadOptions::default()
        })
    }

    /// The reader options these flags ask for; raw-layout flags without `--dims --type` are an
    /// error rather than silently ignored.
    pub fn options(&self) -> Result<ReadOptions, String> {
        let mut o = ReadOptions::default();
        if let Some(m) = self.max_memory {
            o.max_bytes = m;
        }
        if let Some(n) = self.non_finite {
            o.non_finite = n;
        }
        o.frame = self.frame;
        o.series.clone_from(&self.series);
        o.acquisition = self.acquisition;
        o.level = self.level;
        o.raw = match (self.dims, self.elem) {
            (Some(dims), Some(elem)) => Some(RawSpec {
                dims,
                elem,
                big_endian: self.endian.as_deref() == Some("big"),
                offset: self.offset.unwrap_or(0),
                spacing: self.spacing.unwrap_or([1.0; 3]),
            }),
            (None, None) => {
                if self.endian.is_some() || self.offset.is_some() || self.spacing.is_some() {
                    return Err("--endian, --offset and --spacing describe headerless raw data; give --dims X,Y,Z and --type T with them".into());
                }
                None
            }
            _ => {
                return Err("headerless raw data needs both --dims X,Y,Z and --type T".into());
            }
        };
        Ok(o)
    }
}

/// The render options given on the command line; `None` (or `false`) is "keep the scene's".
/// Also the clap arguments of `render`, `view` and `profile`, so each option is defined once;
/// its values are the core types, parsed by their tables ([`crate::named`]).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct Overrides {
    /// Scene file (TOML), or a volume file (any format `bravais info` reads) to show with the
    /// default scene's settings; without it the embedded default scene renders.
    pub scene: Option<PathBuf>,
    /// Volume file (NRRD, NIfTI, VTK, MetaImage, .dat, .npy/.npz, DICOM, Zarr/OME-Zarr, or raw
    /// with --dims/--type); replaces the scene's volume.
    #[arg(long)]
    pub volume: Option<PathBuf>,
    /// Synthetic signal; replaces the scene's volume.
    #[arg(long)]
    pub signal: Option<Signal>,
    /// Lattice of a synthetic signal.
    #[arg(long)]
    pub lattice: Option<Lattice>,
    /// Approximate sample count of a synthetic signal.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Storage scheme of the cosets.
    #[arg(long)]
    pub layout: Option<Layout>,
    /// Brick edge in samples (power of two up to 64; 1 = linear storage).
    #[arg(long)]
    pub bricks: Option<usize>,
    /// Reconstruction filter (which exist on which lattice: `bravais render --help`).
    #[arg(long)]
    pub filter: Option<FilterKind>,
    /// Gradient method, when the scene shades.
    #[arg(long)]
    pub gradient: Option<GradientMethod>,
    /// Integration mode.
    #[arg(long)]
    pub mode: Option<Mode>,
    /// Isovalue (in the scene's value units).
    #[arg(long, allow_hyphen_values = true)]
    pub iso: Option<f64>,
    /// Show a slice: the plane normal to axis x, y or z of the volume, to NX,NY,NZ (in the
    /// volume's axes), or a patient plane (axial, coronal, sagittal: drawn radiologically);
    /// sets --mode slice.
    #[arg(long, value_name = "x|y|z|axial|coronal|sagittal|NX,NY,NZ", value_parser = parse_slice, allow_hyphen_values = true)]
    pub slice: Option<SliceNormal>,
    /// Draw patient slices in the neurological convention (patient right on the right),
    /// mirroring the radiological default.
    #[arg(long)]
    pub neurological: bool,
    /// A standard view of a volume with a patient frame: anterior, posterior, left, right,
    /// superior or inferior (sets azimuth, elevation and roll).
    #[arg(long)]
    pub view: Option<crate::render::anatomy::View>,
    /// Orientation letters on the image's edges (a volume with a patient frame).
    #[arg(long)]
    pub labels: bool,
    /// Where the slice lies across the volume along its normal, 0 to 1 (default 0.5, the
    /// middle); sets --mode slice.
    #[arg(long, value_name = "F")]
    pub slice_at: Option<f32>,
    /// Image size, WxH.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<[u32; 2]>,
    /// Step length as a fraction of the CC-equivalent spacing.
    #[arg(long)]
    pub step: Option<f32>,
    /// Camera azimuth, degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub azimuth: Option<f32>,
    /// Camera elevation, degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub elevation: Option<f32>,
    /// Camera distance in bounding-sphere radii.
    #[arg(long)]
    pub distance: Option<f32>,
    /// Field of view, degrees.
    #[arg(long)]
    pub fov: Option<f32>,
    /// Projection.
    #[arg(long)]
    pub projection: Option<Projection>,
    /// Image rotation about the view direction, degrees (180: -z up).
    #[arg(long, allow_hyphen_values = true)]
    pub roll: Option<f32>,
    /// Shading.
    #[arg(long)]
    pub shading: Option<Shading>,
    /// Jitter ray starts by a hash of the pixel.
    #[arg(long)]
    pub jitter: bool,
    /// DVR early ray termination opacity (default 0.99; 1 turns it off).
    #[arg(long)]
    pub termination: Option<f32>,
    /// Turn empty-space skipping off.
    #[arg(long)]
    pub no_skip: bool,
    /// DVR: sample every 4th step in macrocells whose opacity stays at most 1/64 per step
    /// (off by default; `render --json` reports the image error against the fixed step).
    #[arg(long)]
    pub adaptive_step: bool,
    /// Evaluate the transfer function exactly at every DVR sample (no per-frame table).
    #[arg(long)]
    pub no_table: bool,
    /// Read precomputed gradients from their own arrays (no voxel records).
    #[arg(long)]
    pub no_records: bool,
    /// Render with the scalar reference integrators (one sample at a time).
    #[arg(long)]
    pub reference: bool,
    /// A clip plane, world units: keep the side its normal points to (repeat for up to 6;
    /// replaces the scene's planes).
    #[arg(long, value_name = "NX,NY,NZ,PX,PY,PZ", value_parser = parse_six, allow_hyphen_values = true)]
    pub clip: Vec<[f32; 6]>,
    /// A crop box, world units (replaces the scene's).
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", value_parser = parse_six, allow_hyphen_values = true)]
    pub crop: Option<[f32; 6]>,
    /// Shadows from the scene's lights: volume, rays (the exact reference) or off. A scene
    /// without [[lights]] (the default one, a volume file) gets a key light from the camera's
    /// upper left, 45° up and 45° left of the view, fixed in the world.
    #[arg(long, value_name = "volume|rays|off", value_parser = parse_switch)]
    pub shadows: Option<Switch>,
    /// Ambient occlusion: volume, rays (the exact reference) or off.
    #[arg(long, value_name = "volume|rays|off", value_parser = parse_switch)]
    pub occlusion: Option<Switch>,
    #[command(flatten)]
    pub read: ReadOverrides,
}

/// The plane normal `--slice` names.
#[derive(Clone, Debug, PartialEq)]
pub enum SliceNormal {
    /// `x`, `y` or `z`.
    Axis(String),
    /// `NX,NY,NZ`.
    Normal([f32; 3]),
}

/// `x`, `y`, `z` or `NX,NY,NZ`.
pub fn parse_slice(s: &str) -> Result<SliceNormal, String> {
    match s {
        "x" | "y" | "z" | "axial" | "coronal" | "sagittal" | "transverse" | "frontal" => {
            Ok(SliceNormal::Axis(s.to_string()))
        }
        _ => parse_triple::<f32>(s)
            .map(SliceNormal::Normal)
            .map_err(|_| {
                format!("slice '{s}' must be an axis (x, y or z), a patient plane (axial, coronal, sagittal) or a normal NX,NY,NZ, e.g. 1,1,0")
            }),
    }
}

/// Six comma-separated numbers (a clip plane's normal and point, a crop box's corners).
pub fn parse_six(s: &str) -> Result<[f32; 6], String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' must be six comma-separated numbers, e.g. 1,0,0,0,0,0"))?;
    <[f32; 6]>::try_from(v).map_err(|_| format!("'{s}' must be exactly six numbers"))
}

/// An effect switched off (`None`) or on with a method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch(pub Option<crate::render::LightMethod>);

/// An effect's method, or `off`.
pub fn parse_switch(s: &str) -> Result<Switch, String> {
    if s == "off" {
        return Ok(Switch(None));
    }
    s.parse()
        .map(|m| Switch(Some(m)))
        .map_err(|_| format!("'{s}' must be volume, rays or off"))
}

/// `X,Y,Z`: three comma-separated numbers.
pub fn parse_triple<T: std::str::FromStr>(s: &str) -> Result<[T; 3], String> {
    let v: Vec<T> = s
        .split(',')
        .map(|p| p.trim().parse::<T>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' must be three comma-separated numbers, e.g. 256,256,128"))?;
    <[T; 3]>::try_from(v).map_err(|_| format!("'{s}' must be exactly three numbers X,Y,Z"))
}

/// A voxel type name: u8, i8, u16, i16, u32, i32, f32 or f64.
pub fn parse_elem(s: &str) -> Result<Elem, String> {
    Elem::parse(s).ok_or_else(|| {
        format!("unknown voxel type '{s}' (expected u8, i8, u16, i16, u32, i32, f32 or f64)")
    })
}

/// An image size `WxH` (or `WXH`).
pub fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}' must be WxH, e.g. 512x512"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("size '{s}' must be WxH with positive integers"))
    };
    Ok([p(w)?, p(h)?])
}

/// A positional file that is neither a volume format nor a scene bravais can read: named by an
/// extension other than `.toml` (`scan.tif`), it gets the unknown-format message that lists the
/// formats, not a TOML parse error; a `.toml` (or extensionless) file keeps the scene's error.
fn not_a_scene(p: &std::path::Path, e: SceneError) -> OverrideError {
    match p.extension() {
        Some(ext) if !ext.eq_ignore_ascii_case("toml") => OverrideError::Conflict(format!(
            "{}; a scene file is TOML (.toml)",
            io::IoError::UnknownFormat {
                file: p.display().to_string(),
                ext: format!("'.{}'", ext.to_string_lossy()),
            }
        )),
        _ => e.into(),
    }
}

impl Overrides {
    /// The scene file named by [`Overrides::scene`] (or the embedded default scene) with these
    /// overrides applied.
    pub fn build_scene(mut self) -> Result<Scene, OverrideError> {
        // A positional volume file is `--volume` on the default scene.
        let raw = self.read.dims.is_some();
        if let Some(p) = self
            .scene
            .take_if(|p| raw || io::Format::from_path(p).is_some())
        {
            if self.volume.is_some() {
                return Err(OverrideError::Conflict(format!(
                    "{} is a volume file; give it or --volume, not both",
                    p.display()
                )));
            }
            self.volume = Some(p);
        }
        let mut scene = match &self.scene {
            Some(p) => Scene::read(p).map_err(|e| not_a_scene(p, e))?,
            None => Scene::default_scene(),
        };
        if self.scene.is_none() && self.volume.is_some() {
            // A file without a scene: its isovalue comes from its histogram (a first look),
            // not from the default scene's Marschner-Lobb value; --iso still sets one.
            scene.render.iso = None;
            // ... and its mode too: an isosurface, or a slice of a volume only a few samples
            // thick ([`Scene::plan_volume`]); --mode still sets one.
            scene.render.mode = None;
        }
        let placed = self.azimuth.is_some() || self.elevation.is_some();
        let default_scene = self.scene.is_none();
        self.apply(&mut scene)?;
        if default_scene && !placed && scene.render.mode == Some(Mode::Slice) {
            // The default scene's three-quarter camera is for its isosurface: a slice faces
            // the camera unless the command line places it.
            let c = &mut scene.camera;
            (c.azimuth, c.elevation, c.distance, c.fov) = (None, None, None, None);
        }
        Ok(scene)
    }

    /// Applies these overrides to `scene` (the positional file is [`Overrides::build_scene`]'s).
    pub fn apply(self, scene: &mut Scene) -> Result<(), OverrideError> {
        let conflict = |m: &str| Err(OverrideError::Conflict(m.into()));
        if self.volume.is_some() && self.signal.is_some() {
            return conflict("give either --volume or --signal, not both");
        }
        if let Some(v) = self.volume {
            scene.volume.path = Some(v);
            scene.volume.signal = None;
            scene.volume.lattice = None;
            scene.volume.samples = None;
        }
        if let Some(s) = self.signal {
            scene.volume.signal = Some(s);
            scene.volume.path = None;
        }
        if self.lattice.is_some() || self.samples.is_some() {
            if scene.volume.path.is_some() {
                return conflict(
                    "--lattice and --samples apply to synthetic signals; a file brings its own lattice",
                );
            }
            scene.volume.lattice = self.lattice.or(scene.volume.lattice.take());
            scene.volume.samples = self.samples.or(scene.volume.samples);
        }
        macro_rules! set {
            ($dst:expr, $src:expr) => {
                if let Some(v) = $src {
                    $dst = Some(v);
                }
            };
        }
        if self.slice.is_some() || self.slice_at.is_some() {
            if self.mode.is_some_and(|m| m != Mode::Slice) {
                return conflict(
                    "--slice and --slice-at show a slice; they go with --mode slice only",
                );
            }
            scene.render.mode = Some(Mode::Slice);
        }
        match self.slice {
            Some(SliceNormal::Axis(a)) => {
                scene.slice.axis = Some(a);
                scene.slice.normal = None;
            }
            Some(SliceNormal::Normal(n)) => {
                scene.slice.normal = Some(n);
                scene.slice.axis = None;
            }
            None => {}
        }
        set!(scene.slice.position, self.slice_at);
        if self.neurological {
            scene.slice.neurological = Some(true);
        }
        if let Some(v) = self.view {
            // A named view places the camera: the scene's angles give way to it.
            let c = &mut scene.camera;
            c.view = Some(v);
            (c.azimuth, c.elevation, c.roll) = (None, None, None);
        }
        if self.labels {
            scene.render.labels = Some(true);
        }
        let r = &mut scene.render;
        set!(scene.volume.layout, self.layout);
        set!(scene.volume.bricks, self.bricks);
        set!(r.filter, self.filter);
        set!(r.gradient, self.gradient);
        set!(r.mode, self.mode);
        set!(r.iso, self.iso);
        set!(r.size, self.size);
        set!(r.step, self.step);
        if self.jitter {
            r.jitter = Some(true);
        }
        set!(r.termination, self.termination);
        if self.no_skip {
            r.skip = Some(false);
        }
        if self.adaptive_step {
            r.adaptive_step = Some(true);
        }
        if self.no_table {
            r.table = Some(false);
        }
        if self.no_records {
            r.records = Some(false);
        }
        if self.reference {
            r.reference = Some(true);
        }
        let c = &mut scene.camera;
        set!(c.azimuth, self.azimuth);
        set!(c.elevation, self.elevation);
        set!(c.distance, self.distance);
        set!(c.fov, self.fov);
        set!(c.projection, self.projection);
        set!(c.roll, self.roll);
        set!(scene.lighting.shading, self.shading);
        if !self.clip.is_empty() {
            scene.clip.planes = Some(
                self.clip
                    .iter()
                    .map(|c| super::effects::PlaneSpec {
                        normal: [c[0], c[1], c[2]],
                        point: [c[3], c[4], c[5]],
                    })
                    .collect(),
            );
        }
        if let Some(c) = self.crop {
            scene.clip.crop = Some(super::effects::BoxSpec {
                min: [c[0], c[1], c[2]],
                max: [c[3], c[4], c[5]],
            });
        }
        match self.shadows {
            Some(Switch(None)) => scene.shadows = None,
            Some(Switch(Some(m))) => {
                scene.shadows.get_or_insert_default().method = Some(m);
                // Without [[lights]], a key light casts them (`scene::key_light`).
                scene.key_light = true;
            }
            None => {}
        }
        match self.occlusion {
            Some(Switch(None)) => scene.occlusion = None,
            Some(Switch(Some(m))) => scene.occlusion.get_or_insert_default().method = Some(m),
            None => {}
        }
        scene.read = self.read.options().map_err(OverrideError::Conflict)?;
        if self.read.non_finite.is_some() {
            // The command line wins over the scene's `volume.non_finite`.
            scene.volume.non_finite = None;
        }
        if self.read.frame.is_some() {
            // and over its `volume.frame`.
            scene.volume.frame = None;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_replace_the_default_scene() {
        let o = Overrides {
            signal: Some(Signal::Sphere),
            lattice: Some(Lattice::Fcc),
            mode: Some(Mode::Mip),
            size: Some([32, 24]),
            no_skip: true,
            ..Overrides::default()
        };
        let s = o.build_scene().unwrap();
        assert_eq!(s.volume.signal, Some(Signal::Sphere));
        assert_eq!(s.volume.lattice, Some(Lattice::Fcc));
        assert_eq!(s.render.mode, Some(Mode::Mip));
        assert_eq!(s.render.size, Some([32, 24]));
        assert_eq!(s.render.skip, Some(false));
    }

    #[test]
    fn absent_options_keep_the_scene() {
        let mut s = Scene::default_scene();
        let before = format!("{:?}", s.render);
        Overrides::default().apply(&mut s).unwrap();
        assert_eq!(format!("{:?}", s.render), before);
    }

    #[test]
    fn a_positional_volume_file_is_volume() {
        let o = Overrides {
            scene: Some("head.nrrd".into()),
            ..Overrides::default()
        };
        let s = o.build_scene().unwrap();
        assert_eq!(s.volume.path, Some(PathBuf::from("head.nrrd")));
        assert_eq!(s.volume.signal, None);
    }

    #[test]
    fn contradictions_are_refused_with_their_messages() {
        let volume = Overrides {
            volume: Some("b.nrrd".into()),
            ..Overrides::default()
        };
        let cases = [
            (
                Overrides {
                    scene: Some("a.nrrd".into()),
                    ..volume.clone()
                },
                "a.nrrd is a volume file; give it or --volume, not both",
            ),
            (
                Overrides {
                    signal: Some(Signal::ML),
                    ..volume.clone()
                },
                "give either --volume or --signal, not both",
            ),
            (
                Overrides {
                    lattice: Some(Lattice::Cc),
                    ..volume.clone()
                },
                "--lattice and --samples apply to synthetic signals",
            ),
        ];
        for (o, want) in cases {
            let e = o.build_scene().unwrap_err().to_string();
            assert!(e.starts_with(want), "{e}");
        }
        let raw = ReadOverrides {
            offset: Some(4),
            ..ReadOverrides::default()
        };
        assert!(
            raw.options()
                .unwrap_err()
                .contains("describe headerless raw data")
        );
    }

    #[derive(clap::Parser)]
    struct Line {
        #[command(flatten)]
        o: Overrides,
    }

    #[test]
    fn negative_numbers_parse_as_typed() {
        use clap::Parser as _;
        let l = Line::try_parse_from([
            "bravais",
            "--crop",
            "-100,-100,-198,0,101,-60",
            "--clip",
            "-1,0,0,0,0,0",
            "--clip",
            "0,-1,0,-0.5,0,0",
            "--slice",
            "-1,0,0",
            "--iso",
            "-500",
            "--non-finite",
            "-1",
        ])
        .unwrap_or_else(|e| panic!("{e}"));
        let o = l.o;
        assert_eq!(o.crop, Some([-100.0, -100.0, -198.0, 0.0, 101.0, -60.0]));
        assert_eq!(
            o.clip,
            vec![
                [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                [0.0, -1.0, 0.0, -0.5, 0.0, 0.0]
            ]
        );
        assert_eq!(o.slice, Some(SliceNormal::Normal([-1.0, 0.0, 0.0])));
        assert_eq!(o.iso, Some(-500.0));
        assert_eq!(o.read.non_finite, Some("-1".parse().unwrap()));
    }

    #[test]
    fn shadows_on_the_command_line_ask_for_the_key_light() {
        let on = Overrides {
            shadows: Some(Switch(Some(crate::render::LightMethod::default()))),
            ..Overrides::default()
        };
        assert!(on.build_scene().unwrap().key_light);
        let off = Overrides {
            shadows: Some(Switch(None)),
            ..Overrides::default()
        };
        assert!(!off.build_scene().unwrap().key_light);
        assert!(!Overrides::default().build_scene().unwrap().key_light);
    }
}
