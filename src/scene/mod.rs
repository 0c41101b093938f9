//! Scene files (TOML) and the plan they compile to.
//!
//! A scene names a volume (a file, or a synthetic signal on a lattice), a filter and gradient
//! method, an integration mode, a camera, a transfer function and lighting. Every table and key
//! is optional except that a volume must be named somewhere (scene or command line); unknown keys
//! are errors, so a typo never silently falls back to a default. See `docs/scene-format.md`.
//!
//! [`Scene::plan`] turns a scene into a [`Plan`]: the loaded volume, the render settings, and the
//! list of effects that will actually run. "Simulate only the effects a scene calls for":
//! gradients are computed only when shading is on in a mode that shades (DVR, iso); lattice
//! gradients are precomputed only when the scene asks for `precomputed` *and* gradients are
//! needed.

use std::path::{Path, PathBuf};

use serde::Deserialize;

pub mod effects;
pub mod first_look;
pub mod overrides;
mod plan;

pub use first_look::FirstLook;
pub use plan::Plan;

use crate::lattice::Lattice;
use crate::recon::build::{self, ReconError};
use crate::recon::{FilterKind, GradientMethod};
use crate::render::shade::Shading;
use crate::render::{
    self, Camera, ControlPoint, Domain, Mode, Phong, Projection, RenderSettings, TransferFunction,
};
use crate::volume::io::{self, IoError, LoadOptions};
use crate::volume::synth::{self, Signal};
use crate::volume::{Layout, Normalize, Volume, VolumeError};

/// The embedded default scene: Marschner–Lobb on BCC, DC-spline, shaded isosurface.
pub const DEFAULT_SCENE: &str = include_str!("../../assets/scenes/ml-bcc-iso.toml");

/// Errors reading or planning a scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read scene: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: invalid scene: {message}")]
    Parse { path: String, message: String },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
    #[error(transparent)]
    Io(#[from] IoError),
    #[error(transparent)]
    Recon(#[from] ReconError),
    #[error("synthetic volume: {0}")]
    Volume(#[from] VolumeError),
}

/// `[volume]`: what to render.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VolumeSpec {
    /// A volume file (relative paths are relative to the scene file).
    pub path: Option<PathBuf>,
    /// A synthetic signal: `ml`, `sphere` or `ramp`.
    pub signal: Option<Signal>,
    /// Lattice for a synthetic signal (default `bcc`).
    pub lattice: Option<Lattice>,
    /// Approximate sample count for a synthetic signal (default 2 000 000).
    pub samples: Option<usize>,
    /// Storage scheme: `separate` or `interleaved` (default: [`Layout::default_for`]).
    pub layout: Option<Layout>,
    /// Brick edge in samples (a power of two up to 64; 1 = linear storage, the default).
    pub bricks: Option<usize>,
    /// Normalisation of file values: `data` (default: data min..max → 0..1) or `type`.
    pub normalize: Option<String>,
    /// NaN and infinite samples of a file: `no-data` (default), `error`, `zero`, `min`, `max`
    /// or a number as a string ([`io::NonFinite`]).
    pub non_finite: Option<String>,
    /// Which 3D frame of a 4D file to read, from 0 (default 0).
    pub frame: Option<usize>,
}

/// `[render]`: how to reconstruct and integrate.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSpec {
    /// Default: [`FilterKind::default_for`] the lattice.
    pub filter: Option<FilterKind>,
    pub gradient: Option<GradientMethod>,
    /// Default: `iso`.
    pub mode: Option<Mode>,
    pub iso: Option<f64>,
    /// Step length as a fraction of the CC-equivalent spacing.
    pub step: Option<f32>,
    /// `[width, height]`.
    pub size: Option<[u32; 2]>,
    pub jitter: Option<bool>,
    pub background: Option<[f32; 3]>,
    /// World length over which a transfer-function alpha applies (default: CC-equivalent spacing).
    pub opacity_unit: Option<f32>,
    pub iso_color: Option<[f32; 3]>,
    /// Units of `iso` and of transfer-function values: `raw` (the file's own; default for files
    /// that define units: DICOM HU, NIfTI `scl_slope`) or `normalized` (0..1 over the data range,
    /// the default otherwise).
    pub values: Option<Values>,
    /// DVR early ray termination opacity (default 0.99; 1.0 turns it off).
    pub termination: Option<f32>,
    /// Empty-space skipping over macrocells (default true).
    pub skip: Option<bool>,
    /// DVR: the adaptive step (default false): one sample in 4 where the corrected opacity of
    /// a macrocell stays at most 1/64 per step (`render::skip::SPARSE`); `render --json` then
    /// reports its image error against the fixed step.
    pub adaptive_step: Option<bool>,
    /// Render with the scalar reference integrators (default false).
    pub reference: Option<bool>,
    /// DVR classification through a per-frame table (default true; false evaluates the transfer
    /// function exactly at every sample).
    pub table: Option<bool>,
    /// Voxel records for precomputed gradients where they apply (default true).
    pub records: Option<bool>,
    /// Orientation letters on the edges of the saved image, for a volume with a patient frame
    /// (default false; [`crate::render::anatomy`]).
    pub labels: Option<bool>,
}

crate::named_enum! {
    /// Units of `render.iso` and of transfer-function values.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Values("value units") {
        /// `[0, 1]` over the volume's normalisation range (the default).
        Normalized = "normalized" | "normalised" => "0..1 over the volume's normalisation range",
        /// The file's own values.
        Raw = "raw" => "the file's own values",
    }
}

/// `[camera]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub azimuth: Option<f32>,
    pub elevation: Option<f32>,
    /// Distance from the volume centre in bounding-sphere radii.
    pub distance: Option<f32>,
    pub fov: Option<f32>,
    /// `perspective` (default) or `orthographic`.
    pub projection: Option<Projection>,
    /// Image rotation about the view direction, degrees (180: `−z` up).
    pub roll: Option<f32>,
    /// A standard view in patient terms (`anterior`, `posterior`, `left`, `right`, `superior`,
    /// `inferior`; [`crate::render::anatomy::View`]): sets azimuth, elevation and roll, which
    /// the table may still give. Needs a volume with a patient frame.
    pub view: Option<crate::render::anatomy::View>,
}

/// `[transfer]`: piecewise-linear RGBA control points `[value, r, g, b, a]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferSpec {
    pub points: Option<Vec<[f32; 5]>>,
    /// Gradient-aware opacity, a ramp `[low, high]` in gradient magnitude per CC-equivalent
    /// spacing ([`crate::render::tf2d`]).
    pub gradient: Option<[f32; 2]>,
    /// A 2D transfer function as boxes over (value, gradient magnitude).
    pub boxes: Option<Vec<crate::render::tf2d::Box2d>>,
    /// A 2D transfer function as a PNG (columns: values 0..1; rows from the bottom: gradient
    /// magnitudes 0..`image_gradient_max`).
    pub image: Option<PathBuf>,
    pub image_gradient_max: Option<f32>,
}

/// `[slice]`: the plane `mode = "slice"` shows ([`render::slice`]): `axis` (`"x"`, `"y"`,
/// `"z"`, the volume's own axes, or `"axial"`, `"coronal"`, `"sagittal"`, the patient's planes
/// for a volume with a patient frame) or `normal` (any direction in the volume's axes,
/// normalised), and `position` across the volume along it, 0 to 1 (default ½, the middle).
/// `neurological = true` draws patient slices mirrored ([`crate::render::anatomy`]).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SliceSpec {
    pub axis: Option<String>,
    pub normal: Option<[f32; 3]>,
    pub position: Option<f32>,
    pub neurological: Option<bool>,
}

impl SliceSpec {
    /// The plane this table names in a volume whose axes point along the rows of `axes` in the
    /// world, with a patient frame when `patient`; or what is wrong with it. An anatomical plane
    /// has the world normal `n` of [`crate::render::anatomy::Plane::normal`]; in the volume's
    /// axes it is `Fn` with `F` the matrix of axis rows (`F` orthogonal, so `Fᵀ = F⁻¹`).
    pub fn plane_in(
        &self,
        axes: &crate::volume::frame::Axes,
        patient: bool,
    ) -> Result<render::slice::SlicePlane, String> {
        use crate::render::anatomy::Plane;
        if let Some(a) = &self.axis
            && let Ok(plane) = a.parse::<Plane>()
        {
            if self.normal.is_some() {
                return Err("slice: give axis or normal, not both".into());
            }
            if !patient {
                return Err(format!(
                    "slice.axis: '{a}' is a patient plane, but the volume has no patient frame (bravais info shows its frame); use x, y or z"
                ));
            }
            let n = plane.normal();
            let v = glam::DVec3::new(n.x as f64, n.y as f64, n.z as f64);
            let normal = glam::Vec3::new(
                glam::DVec3::from(axes[0]).dot(v) as f32,
                glam::DVec3::from(axes[1]).dot(v) as f32,
                glam::DVec3::from(axes[2]).dot(v) as f32,
            );
            // an axis within rounding of a volume axis is that axis exactly
            let normal = (0..3)
                .find(|&k| (normal[k].abs() - 1.0).abs() < 1e-6)
                .map(|k| glam::Vec3::AXES[k] * normal[k].signum())
                .unwrap_or(normal.normalize());
            let plain = SliceSpec {
                axis: None,
                normal: Some(normal.into()),
                ..self.clone()
            };
            return plain.plane();
        }
        self.plane()
    }

    /// The plane this table names in the volume's own axes, or what is wrong with it.
    pub fn plane(&self) -> Result<render::slice::SlicePlane, String> {
        let position = self.position.unwrap_or(0.5);
        if !(0.0..=1.0).contains(&position) {
            return Err(format!(
                "slice.position: {position} must be within 0..1 (0 the first face, 1 the last)"
            ));
        }
        let normal = match (&self.axis, self.normal) {
            (Some(_), Some(_)) => return Err("slice: give axis or normal, not both".into()),
            (Some(a), None) => match a.as_str() {
                "x" => glam::Vec3::X,
                "y" => glam::Vec3::Y,
                "z" => glam::Vec3::Z,
                _ => {
                    return Err(format!(
                        "slice.axis: unknown axis '{a}' (expected x, y, z, axial, coronal or sagittal)"
                    ));
                }
            },
            (None, Some(n)) => {
                let v = glam::Vec3::from(n);
                if !(v.is_finite() && v.length() > 1e-6) {
                    return Err(format!(
                        "slice.normal: {n:?} must be a finite non-zero direction"
                    ));
                }
                v.normalize()
            }
            (None, None) => glam::Vec3::Z,
        };
        Ok(render::slice::SlicePlane { normal, position })
    }
}

/// `[lighting]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightingSpec {
    /// `phong` or `none` (default: phong for isosurfaces, none otherwise).
    pub shading: Option<Shading>,
    pub ambient: Option<f32>,
    pub diffuse: Option<f32>,
    pub specular: Option<f32>,
    pub shininess: Option<f32>,
}

/// A whole scene file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    #[serde(default)]
    pub volume: VolumeSpec,
    #[serde(default)]
    pub render: RenderSpec,
    #[serde(default)]
    pub camera: CameraSpec,
    #[serde(default)]
    pub transfer: TransferSpec,
    #[serde(default)]
    pub lighting: LightingSpec,
    #[serde(default)]
    pub slice: SliceSpec,
    /// Clip planes and crop box.
    #[serde(default)]
    pub clip: effects::ClipSpec,
    /// Lights (none: the headlight).
    #[serde(default)]
    pub lights: Vec<effects::LightSpec>,
    /// Shadows from the lights.
    pub shadows: Option<effects::ShadowSpec>,
    /// Ambient occlusion.
    pub occlusion: Option<effects::OcclusionTable>,
    /// Where the scene came from (for messages and relative paths); not a TOML key.
    #[serde(skip)]
    pub origin: SceneOrigin,
    /// How a volume file is read (memory limit, headerless raw layout); set from the command
    /// line, not a TOML key.
    #[serde(skip)]
    pub read: io::ReadOptions,
    /// Shadows were asked for on the command line (`--shadows`): without `[[lights]]` they
    /// fall from [`key_light`]. Not a TOML key (a scene file with `[shadows]` names its lights).
    #[serde(skip)]
    pub key_light: bool,
}

/// Where a scene was read from.
#[derive(Clone, Debug, Default)]
pub enum SceneOrigin {
    /// The embedded default.
    #[default]
    Default,
    /// A file.
    File(PathBuf),
}

impl Scene {
    /// What the scene's errors begin with: the scene file; for the embedded default scene the
    /// volume file it shows (`bravais render head.nii` names `head.nii`, not a scene the user
    /// never wrote), else `default scene`.
    fn label(&self) -> String {
        match (&self.origin, &self.volume.path) {
            (SceneOrigin::File(p), _) => p.display().to_string(),
            (SceneOrigin::Default, Some(v)) => v.display().to_string(),
            (SceneOrigin::Default, None) => "default scene".into(),
        }
    }
}

/// The light `--shadows` adds to a scene without `[[lights]]`: a white directional light from
/// the camera's upper left, 45° above and 45° to the left of the view direction, so that
/// shadows fall down and to the right of what casts them, in sight (the headlight's would fall
/// straight behind it). It is placed once, from the scene's camera, and stays in the world as
/// the viewer's camera orbits.
pub fn key_light(camera: &Camera, domain: &Domain) -> effects::LightSpec {
    let v = camera.view(domain, 1, 1);
    // The view basis in world axes (`view` gives it in the volume's frame).
    let [back, right, up] = [-v.forward, v.right, v.up].map(|a| domain.frame * a);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let from = (back * h - right * h) * h + up * h;
    effects::LightSpec {
        kind: "directional".into(),
        direction: Some((-from).normalize().to_array()),
        position: None,
        color: None,
        intensity: None,
    }
}

/// Storage bytes from which a volume is bricked when the scene names no brick size.
pub const BRICK_FROM_BYTES: usize = 64 << 20;

/// The brick edge a volume gets when the scene names none, by measurement (BENCHMARKS.md §6):
/// linear storage keeps the x-pair loads and wins while the volume is small enough that rays
/// along y or z still find their rows in cache; above [`BRICK_FROM_BYTES`], 8³ bricks bound
/// the cost of those views.
pub fn default_bricks(vol: &Volume) -> usize {
    if vol.storage_bytes() >= BRICK_FROM_BYTES {
        8
    } else {
        1
    }
}

fn parse_with<T>(
    label: &str,
    key: &str,
    v: Option<&str>,
    default: T,
    f: impl Fn(&str) -> Result<T, String>,
) -> Result<T, SceneError> {
    match v {
        None => Ok(default),
        Some(s) => f(s).map_err(|m| SceneError::Invalid {
            path: label.to_string(),
            message: format!("{key}: {m}"),
        }),
    }
}

impl Scene {
    /// The embedded default scene.
    pub fn default_scene() -> Scene {
        let mut s: Scene = toml::from_str(DEFAULT_SCENE).expect("embedded default scene parses");
        s.origin = SceneOrigin::Default;
        s
    }

    /// Reads a scene file.
    pub fn read(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            path: path.display().to_string(),
            source,
        })?;
        let mut s = Scene::parse(&text).map_err(|message| SceneError::Parse {
            path: path.display().to_string(),
            message,
        })?;
        s.origin = SceneOrigin::File(path.to_path_buf());
        Ok(s)
    }

    /// Parses scene text.
    pub fn parse(text: &str) -> Result<Scene, String> {
        toml::from_str(text).map_err(|e| e.to_string().trim().replace('\n', " "))
    }

    fn base_dir(&self) -> PathBuf {
        match &self.origin {
            SceneOrigin::File(p) => p.parent().map(Path::to_path_buf).unwrap_or_default(),
            SceneOrigin::Default => PathBuf::new(),
        }
    }

    /// Resolves the volume path against the scene file's directory.
    pub fn volume_path(&self) -> Option<PathBuf> {
        self.volume.path.as_ref().map(|p| {
            if p.is_absolute() || matches!(self.origin, SceneOrigin::Default) {
                p.clone()
            } else {
                self.base_dir().join(p)
            }
        })
    }

    /// Loads the volume and compiles the scene into a [`Plan`].
    pub fn plan(&self) -> Result<Plan, SceneError> {
        let (volume, signal) = self.load_volume()?;
        self.plan_volume(volume, signal)
    }

    /// Loads (or samples) the scene's volume, bricked as the scene says (or by
    /// [`default_bricks`]), with the exact signal when it is synthetic.
    pub fn load_volume(&self) -> Result<(Volume, Option<Signal>), SceneError> {
        let label = self.label();
        let l = label.as_str();
        let v = &self.volume;
        let layout = v.layout;
        let normalize = parse_with(
            l,
            "volume.normalize",
            v.normalize.as_deref(),
            Normalize::DataRange,
            |s| match s {
                "data" => Ok(Normalize::DataRange),
                "type" => Ok(Normalize::TypeRange),
                _ => Err(format!(
                    "unknown normalisation '{s}' (expected data or type)"
                )),
            },
        )?;
        let invalid = |message: String| SceneError::Invalid {
            path: label.clone(),
            message,
        };

        let (volume, signal) = match (self.volume_path(), &v.signal) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "volume: give either path or signal, not both".into(),
                ));
            }
            (None, None) => {
                return Err(invalid("volume: no volume given (set volume.path or volume.signal, or --volume / --signal)".into()));
            }
            (Some(path), None) => {
                if v.lattice.is_some() || v.samples.is_some() {
                    return Err(invalid("volume: lattice and samples apply to synthetic signals; a file brings its own lattice".into()));
                }
                let mut read = self.read.clone();
                if v.non_finite.is_some() {
                    read.non_finite = parse_with(
                        l,
                        "volume.non_finite",
                        v.non_finite.as_deref(),
                        read.non_finite,
                        str::parse,
                    )?;
                }
                if v.frame.is_some() {
                    read.frame = v.frame;
                }
                let opts = LoadOptions {
                    normalize,
                    layout,
                    read,
                };
                let vol = io::load(&path, &opts)?;
                (vol, None)
            }
            (None, &Some(signal)) => {
                if v.frame.is_some() {
                    return Err(invalid(
                        "volume.frame: a synthetic signal has one frame; frame applies to 4D files"
                            .into(),
                    ));
                }
                let lattice = v.lattice.unwrap_or(Lattice::Bcc);
                let samples = v.samples.unwrap_or(2_000_000);
                if !(64..=200_000_000).contains(&samples) {
                    return Err(invalid(format!(
                        "volume.samples: {samples} is out of range (64 to 200000000)"
                    )));
                }
                (
                    synth::sample_cube(
                        signal,
                        lattice,
                        samples,
                        layout.unwrap_or(Layout::default_for(lattice)),
                    )?,
                    Some(signal),
                )
            }
        };
        let volume = match v.bricks {
            None => match default_bricks(&volume) {
                1 => volume,
                b => volume.with_bricks(b),
            },
            Some(1) => volume,
            Some(b) if b.is_power_of_two() && b <= 64 => volume.with_bricks(b),
            Some(b) => {
                return Err(invalid(format!(
                    "volume.bricks: {b} is not a power of two from 1 to 64 (the brick edge in samples)"
                )));
            }
        };
        Ok((volume, signal))
    }

    /// Compiles the scene into a [`Plan`] around an already loaded `volume` (with `signal`, the
    /// exact signal, when it is synthetic): the scene's `[volume]` table is not read again.
    pub fn plan_volume(&self, volume: Volume, signal: Option<Signal>) -> Result<Plan, SceneError> {
        let label = self.label();
        let r = &self.render;
        let gradient = r.gradient.unwrap_or_default();
        // A file opened without a scene that is fewer than 8 samples thick along an axis (one
        // slice, a 3-slice fMRI run) first shows a slice across that axis, not an isosurface
        // of floating ribbons.
        let thin = (r.mode.is_none()
            && matches!(self.origin, SceneOrigin::Default)
            && self.volume.path.is_some()
            && signal.is_none())
        .then(|| {
            let d = volume.dims();
            (0..3).filter(|&k| d[k] < 8).min_by_key(|&k| d[k])
        })
        .flatten();
        let mode = r.mode.unwrap_or(if thin.is_some() {
            Mode::Slice
        } else {
            Mode::Iso
        });
        // Values are the file's own where the file gives them units (HU, a NIfTI scaling),
        // unless the scene says otherwise; normalised 0..1 elsewhere.
        let raw_values = match r.values {
            Some(v) => v == Values::Raw,
            None => volume.units().is_some(),
        };
        let invalid = |message: String| SceneError::Invalid {
            path: label.clone(),
            message,
        };
        // A file's volume is rendered with its origin at 0: only its position relative to the
        // camera, which orbits its centre, shows, and f32 positions near a far origin (UTM
        // coordinates, say: 5e6 with steps of 0.5) would lose the voxel grid. A synthetic
        // signal stays where it is defined, since the analytic filter evaluates it there.
        // The file places local point `q` (the box with its origin at 0, in the volume's axes)
        // at `x = origin + F q` (F: the axis rows as columns, orthogonal), so a world point `x`
        // is `q = Fᵀx − Fᵀ origin` here: the shift is `Fᵀ origin`, which clip planes, the crop
        // box and lights given in world coordinates are moved by (`Domain::shift`).
        let f = volume.frame();
        let o = volume.origin();
        let shift =
            glam::DVec3::from([0, 1, 2].map(|a| f[a][0] * o[0] + f[a][1] * o[1] + f[a][2] * o[2]))
                .as_vec3();
        let (volume, shift) = if signal.is_none() {
            (volume.with_origin([0.0; 3]), shift)
        } else {
            (volume, glam::Vec3::ZERO)
        };
        // A file of spline coefficients is rendered with its spline unless the scene says
        // otherwise (and then refused, by `check_volume`).
        let spline =
            build::coefficients_spline(&volume).map_err(|e| invalid(format!("volume: {e}")))?;
        let filter = r
            .filter
            .or(spline)
            .unwrap_or(FilterKind::default_for(volume.lattice()));
        build::check(filter, volume.lattice(), signal.is_some())
            .and_then(|()| build::check_volume(filter, gradient, &volume))
            .map_err(|e| invalid(format!("render.filter: {e}")))?;

        let to_norm = |x: f64| if raw_values { volume.to_normalized(x) } else { x } as f32;
        // A file opened without a scene: what the scene does not say comes from the histogram.
        // (In iso mode with an isovalue given, nothing is left to choose.)
        let chooses = !(mode == Mode::Iso && r.iso.is_some());
        let first_look =
            (matches!(self.origin, SceneOrigin::Default) && signal.is_none() && chooses)
                .then(|| FirstLook::of(&volume))
                .flatten();
        let iso = match (r.iso, &first_look) {
            // a raw isovalue far outside a tiny range (10⁻³²¹ wide) has no normalised value
            (Some(v), _) if !to_norm(v).is_finite() => {
                let (a, b) = volume.raw_range();
                return Err(invalid(format!(
                    "render.iso: {v} is too far outside the volume's values ({a:e} .. {b:e}) to be drawn; give an isovalue within them"
                )));
            }
            (Some(v), _) => to_norm(v),
            (None, Some(f)) => f.iso,
            (None, None) => 0.5,
        };
        let step = r.step.unwrap_or(0.5);
        if !(step.is_finite() && step > 0.0) {
            return Err(invalid(format!(
                "render.step: {step} must be a positive number (a fraction of the CC-equivalent spacing)"
            )));
        }
        let [width, height] = r.size.unwrap_or([512, 512]);
        if !(1..=16384).contains(&width) || !(1..=16384).contains(&height) {
            return Err(invalid(format!(
                "render.size: {width}x{height} is out of range (1 to 16384 per side)"
            )));
        }
        // The frame's buffers are bounded by the memory limit like every decoded byte.
        let frame_bytes = width as u64 * height as u64 * render::film::FRAME_BYTES_PER_PIXEL;
        if frame_bytes > self.read.max_bytes {
            return Err(invalid(format!(
                "render.size: {width}x{height} needs {} MB of frame buffers, more than the memory limit of {} MB; render a smaller image or raise --max-memory",
                frame_bytes.div_ceil(1 << 20),
                self.read.max_bytes >> 20
            )));
        }
        if let Some(u) = r.opacity_unit
            && !(u.is_finite() && u > 0.0)
        {
            return Err(invalid(format!(
                "render.opacity_unit: {u} must be a positive length"
            )));
        }

        let patient = volume.space().is_patient();
        let mut slice = self
            .slice
            .plane_in(&volume.frame(), patient)
            .map_err(invalid)?;
        if let Some(k) = thin
            && self.slice.axis.is_none()
            && self.slice.normal.is_none()
        {
            slice.normal = glam::Vec3::AXES[k];
        }
        let neurological = self.slice.neurological.unwrap_or(false);
        let (lo, hi) = volume.render_bounds();
        let domain = Domain::new(
            glam::DVec3::from(lo).as_vec3(),
            glam::DVec3::from(hi).as_vec3(),
            volume.cc_equivalent_spacing() as f32,
        )
        .with_frame(volume.frame())
        .with_shift(shift);
        // A thin volume's first look faces its slice (the default scene's camera is for 3D).
        let unplaced = CameraSpec::default();
        let c = if thin.is_some() {
            &unplaced
        } else {
            &self.camera
        };
        if r.labels == Some(true) && !patient {
            return Err(invalid(
                "render.labels: orientation letters need a volume with a patient frame, and this one has none (bravais info shows its frame)".into(),
            ));
        }
        let mut d = Camera::default();
        if let Some(view) = c.view {
            if !patient {
                return Err(invalid(format!(
                    "camera.view: '{}' is a patient view, but the volume has no patient frame (bravais info shows its frame); place the camera with azimuth and elevation",
                    view.name()
                )));
            }
            [d.azimuth_deg, d.elevation_deg, d.roll_deg] = view.angles();
        } else if mode == Mode::Slice && c.azimuth.is_none() && c.elevation.is_none() {
            // A slice faces the camera unless the scene places it: head-on, and for a patient
            // volume as its anatomical plane is drawn (radiological, or neurological).
            d = if patient {
                render::anatomy::slice_camera(slice.normal, &domain, neurological)
            } else {
                render::camera::facing(slice.normal, &domain)
            };
        }
        let camera = Camera {
            azimuth_deg: c.azimuth.unwrap_or(d.azimuth_deg),
            elevation_deg: c.elevation.unwrap_or(d.elevation_deg),
            distance: c.distance.unwrap_or(d.distance),
            fov_deg: c.fov.unwrap_or(d.fov_deg),
            projection: c.projection.unwrap_or(d.projection),
            roll_deg: c.roll.unwrap_or(d.roll_deg),
        };
        if !(camera.distance.is_finite() && camera.distance > 0.0) {
            return Err(invalid(format!(
                "camera.distance: {} must be positive",
                camera.distance
            )));
        }
        if !(camera.fov_deg > 0.0 && camera.fov_deg < 180.0) {
            return Err(invalid(format!(
                "camera.fov: {} must be between 0 and 180 degrees (both excluded)",
                camera.fov_deg
            )));
        }
        if !(camera.azimuth_deg.is_finite()
            && camera.elevation_deg.is_finite()
            && camera.roll_deg.is_finite())
        {
            return Err(invalid(
                "camera: azimuth, elevation and roll must be finite".into(),
            ));
        }

        let points = match &self.transfer.points {
            Some(p) => p
                .iter()
                .map(|q| ControlPoint {
                    value: to_norm(q[0] as f64),
                    rgba: [q[1], q[2], q[3], q[4]],
                })
                .collect(),
            // A 2D function given as boxes or an image is the whole classification: the 1D
            // function it multiplies is then white and opaque.
            None if self.transfer.boxes.is_some() || self.transfer.image.is_some() => vec![
                ControlPoint {
                    value: 0.0,
                    rgba: [1.0; 4],
                },
                ControlPoint {
                    value: 1.0,
                    rgba: [1.0; 4],
                },
            ],
            None => default_transfer(mode),
        };
        let whole_2d = self.transfer.boxes.is_some() || self.transfer.image.is_some();
        let mut transfer =
            TransferFunction::new(points).map_err(|e| invalid(format!("transfer.points: {e}")))?;
        if self.transfer.points.is_none()
            && !whole_2d
            && let Some(f) = &first_look
        {
            transfer = f.transfer(mode, &FirstLook::shape(mode));
        }

        let lt = &self.lighting;
        let shading_on = match lt.shading {
            Some(s) => s == Shading::Phong,
            None => mode.shaded_by_default(),
        };
        let lit = Phong::default();
        let shading = shading_on.then(|| Phong {
            ambient: lt.ambient.unwrap_or(lit.ambient),
            diffuse: lt.diffuse.unwrap_or(lit.diffuse),
            specular: lt.specular.unwrap_or(lit.specular),
            shininess: lt.shininess.unwrap_or(lit.shininess),
        });
        let jitter = r.jitter.unwrap_or(false);
        let termination = r
            .termination
            .unwrap_or(render::integrate::EARLY_TERMINATION_OPACITY);
        if !(termination > 0.0 && termination <= 1.0) {
            return Err(invalid(format!(
                "render.termination: {termination} must be in (0, 1] (1 turns early ray termination off)"
            )));
        }

        let adaptive_step = r.adaptive_step.unwrap_or(false);
        if adaptive_step {
            let why = if mode != Mode::Dvr {
                Some(format!(
                    "mode {mode} takes every sample; it applies to mode dvr"
                ))
            } else if r.reference.unwrap_or(false) {
                Some("the scalar reference integrators march the fixed step; drop render.reference (--reference)".into())
            } else if !r.skip.unwrap_or(true) {
                Some(
                    "it reads empty-space skipping's grid; drop render.skip = false (--no-skip)"
                        .into(),
                )
            } else {
                None
            };
            if let Some(why) = why {
                return Err(invalid(format!(
                    "render.adaptive_step (--adaptive-step): {why}"
                )));
            }
        }

        let clip = effects::clip(&self.clip).map_err(&invalid)?;
        let key = (self.key_light && self.lights.is_empty() && self.shadows.is_some())
            .then(|| key_light(&camera, &domain));
        let specs = key.as_ref().map_or(&self.lights[..], std::slice::from_ref);
        let lights = effects::lights(specs).map_err(&invalid)?;
        let shadows = self
            .shadows
            .map(|s| effects::shadows(&s, &lights))
            .transpose()
            .map_err(&invalid)?;
        let occlusion = self
            .occlusion
            .map(|o| effects::occlusion(&o, domain.h_cc))
            .transpose()
            .map_err(&invalid)?;
        // Light volumes: no finer than the volume can use, and within the memory limit.
        let samples_along = volume.dims().into_iter().max().unwrap_or(1)
            * if volume.lattice() == crate::lattice::Lattice::Cc {
                1
            } else {
                2
            };
        let volumes = [
            (
                "shadows",
                shadows
                    .as_ref()
                    .filter(|x| x.method == render::LightMethod::Volume)
                    .map(|x| (x.resolution, lights.len())),
            ),
            (
                "occlusion",
                occlusion
                    .as_ref()
                    .filter(|o| o.run.method == render::LightMethod::Volume)
                    .map(|o| (o.run.resolution, 1)),
            ),
        ];
        effects::light_volume_bounds(&volumes, samples_along, self.read.max_bytes)
            .map_err(&invalid)?;
        let t = &self.transfer;
        let tf2d = effects::tf2d(
            t.gradient,
            t.boxes.as_deref(),
            t.image.as_deref(),
            t.image_gradient_max,
            &self.base_dir(),
        )
        .map_err(&invalid)?
        .map(std::sync::Arc::new);
        let settings = RenderSettings {
            width,
            height,
            camera,
            mode,
            iso,
            step,
            transfer,
            shading,
            jitter,
            frame: 0,
            background: r.background.unwrap_or([0.0; 3]),
            opacity_unit: r.opacity_unit,
            iso_color: r.iso_color.unwrap_or([0.92, 0.85, 0.72]),
            termination,
            reference: r.reference.unwrap_or(false),
            table: r.table.unwrap_or(true),
            slice,
            clip,
            lights,
            shadows,
            occlusion,
            tf2d,
            adaptive_step,
        };
        // The renderer's own checks, so that a plan always renders (never a panic later).
        domain
            .validate()
            .and_then(|()| settings.validate())
            .map_err(|e| invalid(format!("cannot render: {e}")))?;
        effects::ray_work_bound(&settings, &domain).map_err(&invalid)?;
        let look = first_look.map(|f| {
            let path = self.volume_path().unwrap_or_default();
            let text = f.scene_text(&volume, &path, mode, &settings.transfer);
            (f, text)
        });
        Ok(Plan::new(
            volume,
            signal,
            filter,
            gradient,
            domain,
            settings,
            plan::Allowed {
                skip: r.skip.unwrap_or(true),
                records: r.records.unwrap_or(true),
            },
        )
        .with_first_look(look)
        .with_display(plan::Display {
            neurological,
            labels: r.labels.unwrap_or(false),
        }))
    }
}

/// A default transfer function per mode: a grey ramp for MIP/MinIP/average, a warm
/// semi-transparent ramp for DVR (transparent below 0.2), unused by iso.
pub fn default_transfer(mode: Mode) -> Vec<ControlPoint> {
    let cp = |value: f32, rgba: [f32; 4]| ControlPoint { value, rgba };
    match mode {
        Mode::Dvr => vec![
            cp(0.0, [0.0, 0.0, 0.0, 0.0]),
            cp(0.2, [0.0, 0.0, 0.0, 0.0]),
            cp(0.4, [0.9, 0.5, 0.3, 0.05]),
            cp(0.7, [1.0, 0.9, 0.7, 0.3]),
            cp(1.0, [1.0, 1.0, 1.0, 0.8]),
        ],
        _ => vec![cp(0.0, [0.0, 0.0, 0.0, 1.0]), cp(1.0, [1.0, 1.0, 1.0, 1.0])],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_key_light_comes_from_the_cameras_upper_left() {
        let domain = Domain::new(Vec3::splat(-1.0), Vec3::splat(1.0), 0.01);
        for (az, el, roll) in [(30.0, 20.0, 0.0), (-120.0, -40.0, 0.0), (0.0, 0.0, 90.0)] {
            let camera = Camera {
                azimuth_deg: az,
                elevation_deg: el,
                roll_deg: roll,
                ..Camera::default()
            };
            let l = key_light(&camera, &domain);
            assert_eq!(l.kind, "directional");
            let d = Vec3::from(l.direction.unwrap());
            let v = camera.view(&domain, 1, 1);
            // It travels away from the camera, down the image and to the right, 45° up and
            // 45° left of the view direction.
            let h = std::f32::consts::FRAC_1_SQRT_2;
            assert!((d.length() - 1.0).abs() < 1e-6);
            assert!((d.dot(v.up) + h).abs() < 1e-5, "{az} {el} {roll}: {d}");
            assert!((d.dot(v.right) - 0.5).abs() < 1e-5, "{az} {el} {roll}: {d}");
            assert!(
                (d.dot(v.forward) - 0.5).abs() < 1e-5,
                "{az} {el} {roll}: {d}"
            );
        }
    }

    #[test]
    fn errors_name_the_scene_file_or_the_volume_file() {
        let mut s = Scene::default_scene();
        s.volume.samples = Some(1000);
        s.render.step = Some(0.0);
        let e = s.plan().err().expect("refused").to_string();
        assert!(e.starts_with("default scene: render.step"), "{e}");
        s.volume.signal = None;
        s.volume.path = Some("head.nrrd".into());
        assert_eq!(s.label(), "head.nrrd");
        s.origin = SceneOrigin::File("a/scene.toml".into());
        assert_eq!(s.label(), "a/scene.toml");
    }
}
