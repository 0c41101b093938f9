//! The raycaster: for each pixel, a camera ray is clipped to the domain, marched, integrated and
//! resolved onto the film.
//!
//! ```text
//! Camera ─ray→ clip_box ─[t_near, t_far]→ Segment (step, jitter) ─samples→ Integrator ─(C, T)→ Film
//! ```
//!
//! | stage       | module                    | what it does                                      |
//! |-------------|---------------------------|---------------------------------------------------|
//! | camera      | [`camera`]                | orbit camera, pixel rays (perspective / ortho)    |
//! | ray         | [`ray`]                   | rays, slab clipping against the domain box        |
//! | march       | [`march`]                 | sample positions along a ray, per-pixel jitter    |
//! | transfer    | [`transfer`]              | piecewise-linear value → RGBA                     |
//! | presets     | [`presets`]               | transfer-function presets, value window           |
//! | integrators | [`integrate`], [`iso`]    | DVR, MIP/MinIP/average, first isosurface hit      |
//! | slice       | [`slice`]                 | the reconstruction on one plane                   |
//! | shading     | [`shade`]                 | Blinn–Phong headlight                             |
//! | tiles       | [`tiles`]                 | 16×16 tiles in parallel, deterministic assembly   |
//! | film        | [`film`]                  | compositing over the background, sRGB, PNG        |
//!
//! The renderer never sees the lattice: it samples a [`Sampler`] in world coordinates inside a
//! [`Domain`] box whose CC-equivalent spacing `h_cc` sets the step length, so CC, BCC and FCC
//! volumes of equal sample count are marched alike. [`render`] picks one monomorphised kernel per
//! (mode, shading) pair: effects the settings do not ask for cost nothing per sample, and the work
//! done is counted in [`Stats`].
//!
//! ```
//! use bravais::recon::Sampler;
//! use bravais::render::{Domain, Mode, RenderSettings, TransferFunction, render};
//! use glam::Vec3;
//!
//! /// The radial ramp `max(0, 1 − |p|)`.
//! struct Ball;
//! impl Sampler for Ball {
//!     fn value(&self, p: Vec3) -> f32 {
//!         (1.0 - p.length()).max(0.0)
//!     }
//!     fn gradient(&self, p: Vec3) -> Vec3 {
//!         -p.normalize_or_zero()
//!     }
//! }
//!
//! let domain = Domain::new(Vec3::splat(-1.0), Vec3::splat(1.0), 2.0 / 64.0);
//! let mut settings = RenderSettings::new(64, 48, TransferFunction::ramp(0.0, 1.0)?);
//! settings.mode = Mode::Mip;
//! let (image, stats) = render(&Ball, &domain, &settings);
//! assert_eq!(stats.rays, 64 * 48);
//! assert_eq!(stats.gradient_evals, 0);
//! assert_eq!(image.to_srgb8().len(), 3 * 64 * 48);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod anatomy;
pub mod camera;
pub mod clip;
pub mod composite;
pub mod effects;
pub mod film;
pub mod integrate;
pub mod iso;
pub mod labels;
pub mod light;
pub mod lighting;
pub mod march;
pub mod packet;
pub mod presets;
pub mod ray;
pub mod rays8;
pub mod segments;
pub mod shade;
pub mod shadow;
pub mod skip;
pub mod slice;
pub mod table;
pub mod tf2d;
pub mod tiles;
pub mod transfer;

#[cfg(test)]
mod tests;

use std::ops::{Add, AddAssign};

use glam::Vec3;
use thiserror::Error;

pub use camera::{Camera, Projection, View};
pub use film::Framebuffer;
pub use integrate::{Mode, Radiance};
pub use iso::Hit;
pub use march::Segment;
pub use ray::Ray;
pub use shade::Phong;
pub use transfer::{ControlPoint, TfError, TransferFunction};

use crate::recon::Sampler;
use crate::recon::simd::LANES;
use integrate::{Dvr, Integrator, Max, Mean, Min, OpacityCorrection, Project};
use iso::Iso;
use packet::{DvrPacket, IsoPacket, ProjectPacket};
pub use skip::SkipGrid;
pub use table::TransferTable;

/// The box rays are clipped to, and the CC-equivalent sample spacing `h_cc` (world units: the cube
/// root of the volume per sample) that sets the step length and the default opacity unit.
///
/// The box lives in the volume's own frame. `frame` maps that frame to the world: its columns
/// are the world-space unit vectors of the volume axes (orthogonal, [`crate::volume::frame`]).
/// The camera is defined in the world and turned into the volume frame by `frameᵀ`
/// ([`Camera::view`]); with headlight shading that renders the oriented volume exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    pub min: Vec3,
    pub max: Vec3,
    pub h_cc: f32,
    pub frame: glam::Mat3,
    /// The volume-frame origin the renderer's box was moved by (a file is rendered with its
    /// origin at 0, [`crate::scene`]): a world point `x` of the file is `Fᵀx − shift` here, so
    /// clip planes and lights given in the file's world coordinates land where they were meant.
    pub shift: Vec3,
}

impl Domain {
    /// The axis-aligned box `[min, max]` with spacing `h_cc`.
    pub fn new(min: Vec3, max: Vec3, h_cc: f32) -> Self {
        Domain {
            min,
            max,
            h_cc,
            frame: glam::Mat3::IDENTITY,
            shift: Vec3::ZERO,
        }
    }

    /// The same box, moved by `shift` from the file's coordinates (see [`Domain::shift`]).
    pub fn with_shift(mut self, shift: Vec3) -> Self {
        self.shift = shift;
        self
    }

    /// The same box oriented by `axes` (rows: world vectors of the volume axes).
    pub fn with_frame(mut self, axes: crate::volume::frame::Axes) -> Self {
        let col = |a: usize| glam::DVec3::from(axes[a]).as_vec3();
        self.frame = glam::Mat3::from_cols(col(0), col(1), col(2));
        self
    }

    /// The box centre `(min + max)/2`, the camera's orbit centre.
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// The bounding-sphere radius `R = |max − min|/2`, the camera's distance unit.
    pub fn radius(&self) -> f32 {
        0.5 * (self.max - self.min).length()
    }

    /// Checks that the box is finite and not inverted, has a positive diagonal, and `h_cc > 0`.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let ok = self.min.is_finite()
            && self.max.is_finite()
            && self.min.cmple(self.max).all()
            && self.radius() > 0.0
            && self.h_cc.is_finite()
            && self.h_cc > 0.0;
        if ok {
            Ok(())
        } else {
            Err(SettingsError::Domain(*self))
        }
    }
}

/// Most samples one ray takes: [`RenderSettings::world_step`] coarsens a finer step to
/// `2R / MAX_SAMPLES_PER_RAY`, so a frame's work stays bounded by `pixels × 65 536` however small
/// the requested step (`1e-4` of a voxel on a 64³ volume would be 1.1 million per ray).
pub const MAX_SAMPLES_PER_RAY: u32 = 1 << 16;

/// Everything a frame needs besides the field and the domain.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub mode: Mode,
    /// Isovalue ([`Mode::Iso`]).
    pub iso: f32,
    /// Ray step as a fraction of [`Domain::h_cc`]: `Δs = step · h_cc`.
    pub step: f32,
    pub transfer: TransferFunction,
    /// Headlight shading (DVR and iso); `None` evaluates no gradients at all.
    pub shading: Option<Phong>,
    /// Per-pixel jitter of the first sample (hash of pixel and frame); off = midpoints.
    pub jitter: bool,
    /// Frame number, an input of the jitter hash.
    pub frame: u32,
    /// Linear RGB the image is composited over.
    pub background: [f32; 3],
    /// World length whose slab has the transfer function's opacity; `None` = `h_cc`.
    pub opacity_unit: Option<f32>,
    /// Linear RGB of the isosurface.
    pub iso_color: [f32; 3],
    /// DVR stops a ray once its accumulated opacity reaches this (default 0.99; 1.0 = never
    /// early, except at full opacity).
    pub termination: f32,
    /// Use the scalar reference integrators (one sample at a time) instead of the packet kernels.
    pub reference: bool,
    /// Packet DVR classifies through a per-frame [`TransferTable`] (the reference path never
    /// does).
    pub table: bool,
    /// The plane [`Mode::Slice`] shows.
    pub slice: slice::SlicePlane,
    /// Clip planes and crop box, world units ([`clip`]); empty: nothing clipped.
    pub clip: clip::Clip,
    /// Lights, world units ([`light`]); empty: the headlight.
    pub lights: Vec<light::Light>,
    /// Shadows from [`RenderSettings::lights`] (DVR and iso).
    pub shadows: Option<EffectSpec>,
    /// Ambient occlusion (DVR and iso).
    pub occlusion: Option<OcclusionSpec>,
    /// Gradient-aware opacity: a 2D transfer function over (value, gradient magnitude) that
    /// multiplies [`RenderSettings::transfer`] (DVR; [`tf2d`]).
    pub tf2d: Option<std::sync::Arc<tf2d::Tf2d>>,
    /// DVR: the adaptive step (opt-in, off by default): in macrocells whose corrected opacity
    /// stays at most [`skip::SPARSE_OPACITY`], one sample in [`skip::STRIDE`] stands for its
    /// group ([`packet`]). Needs empty-space skipping's grid, which the plan marks.
    pub adaptive_step: bool,
}

crate::named_enum! {
    /// How shadows or ambient occlusion are evaluated ([`shadow`]).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
    pub enum LightMethod("method") {
        /// Once per node of a light volume, interpolated per sample.
        #[default]
        Volume = "volume" => "a light volume built before the frame, interpolated per sample",
        /// Rays marched at every shaded sample (the exact reference).
        Rays = "rays" => "rays marched at every shaded sample (exact reference)",
    }
}

/// How an effect with a light volume runs: the method and the volume's nodes along its longest
/// side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffectSpec {
    pub method: LightMethod,
    pub resolution: usize,
}

/// Ambient occlusion: radius (world units), directions (even), method and volume resolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OcclusionSpec {
    pub radius: f32,
    pub directions: usize,
    pub run: EffectSpec,
}

impl RenderSettings {
    /// The kernel bits the settings themselves select ([`effects::SHADE`] when shading is on;
    /// skipping is added by the caller that has a skip grid).
    pub fn kernel_bits(&self) -> u32 {
        let shade = if self.shading.is_some() {
            effects::SHADE
        } else {
            0
        };
        let lit = if self.lit() { effects::LIT } else { 0 };
        shade | lit
    }

    /// Whether the frame runs the lighting stages ([`lighting`]): a mode that shades with scene
    /// lights, shadows or occlusion, or DVR with a 2D transfer function.
    pub fn lit(&self) -> bool {
        self.mode.shades()
            && (!self.lights.is_empty()
                || self.shadows.is_some()
                || self.occlusion.is_some()
                || (self.tf2d.is_some() && self.mode == Mode::Dvr))
    }

    /// Defaults around `transfer`: default [`Camera`], DVR, step ½, no shading, no jitter, frame 0,
    /// black background, opacity unit `h_cc`, iso 0.5 in light grey.
    pub fn new(width: u32, height: u32, transfer: TransferFunction) -> Self {
        RenderSettings {
            width,
            height,
            camera: Camera::default(),
            mode: Mode::Dvr,
            iso: 0.5,
            step: 0.5,
            transfer,
            shading: None,
            jitter: false,
            frame: 0,
            background: [0.0; 3],
            opacity_unit: None,
            iso_color: [0.85; 3],
            termination: integrate::EARLY_TERMINATION_OPACITY,
            reference: false,
            table: true,
            slice: slice::SlicePlane::default(),
            clip: clip::Clip::default(),
            lights: Vec::new(),
            shadows: None,
            occlusion: None,
            tf2d: None,
            adaptive_step: false,
        }
    }

    /// The world step `Δs = max(step · h_cc, 2R / N)`, with `N` = [`MAX_SAMPLES_PER_RAY`] and
    /// `2R` the box diagonal: no ray, whatever its path through the box, takes more than `N`
    /// samples. A finer step than that is capped ([`RenderSettings::step_capped`] tells, and
    /// the plan warns).
    pub fn world_step(&self, domain: &Domain) -> f32 {
        (self.step * domain.h_cc).max(self.min_world_step(domain))
    }

    /// `2R / N`: the finest world step [`RenderSettings::world_step`] allows.
    fn min_world_step(&self, domain: &Domain) -> f32 {
        2.0 * domain.radius() / MAX_SAMPLES_PER_RAY as f32
    }

    /// The step actually taken, as a fraction of `h_cc`, when the requested one is finer than
    /// [`MAX_SAMPLES_PER_RAY`] samples across the box allows; `None` when the request stands.
    pub fn step_capped(&self, domain: &Domain) -> Option<f32> {
        let min = self.min_world_step(domain);
        (self.step * domain.h_cc < min).then(|| min / domain.h_cc)
    }

    /// The opacity unit: [`RenderSettings::opacity_unit`] or `h_cc`.
    pub fn opacity_unit(&self, domain: &Domain) -> f32 {
        self.opacity_unit.unwrap_or(domain.h_cc)
    }

    /// Checks every number the renderer relies on (a bad step would never end a ray).
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |what: &'static str, value: f32| Err(SettingsError::Value { what, value });
        let c = &self.camera;
        if self.width == 0 || self.height == 0 {
            return Err(SettingsError::Size(self.width, self.height));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return bad("step", self.step);
        }
        if !(c.azimuth_deg.is_finite() && c.elevation_deg.is_finite()) {
            return bad("camera angle", c.azimuth_deg + c.elevation_deg);
        }
        if !(c.distance.is_finite() && c.distance > 0.0) {
            return bad("camera distance", c.distance);
        }
        if self.mode == Mode::Slice && !self.slice.is_valid() {
            return Err(SettingsError::Slice(self.slice));
        }
        if !(c.fov_deg > 0.0 && c.fov_deg < 180.0) {
            return bad("field of view", c.fov_deg);
        }
        if !(self.termination > 0.0 && self.termination <= 1.0) {
            return bad("termination opacity", self.termination);
        }
        if !self.iso.is_finite() {
            return bad("isovalue", self.iso);
        }
        if let Some(u) = self.opacity_unit
            && !(u.is_finite() && u > 0.0)
        {
            return bad("opacity unit", u);
        }
        for v in self.background.iter().chain(&self.iso_color) {
            if !(v.is_finite() && *v >= 0.0) {
                return bad("background or iso colour", *v);
            }
        }
        if let Some(p) = self.shading {
            for v in [p.ambient, p.diffuse, p.specular, p.shininess] {
                if !(v.is_finite() && v >= 0.0) {
                    return bad("shading coefficient", v);
                }
            }
        }
        if self.clip.half_spaces.len() > self.clip.planes + 6 || self.clip.planes > clip::MAX_PLANES
        {
            return bad("clip plane count", self.clip.planes as f32);
        }
        for h in &self.clip.half_spaces {
            if !(h.normal.is_finite()
                && (h.normal.length() - 1.0).abs() < 1e-3
                && h.offset.is_finite())
            {
                return bad("clip plane", h.offset);
            }
        }
        if self.lights.len() > light::MAX_LIGHTS {
            return bad("light count", self.lights.len() as f32);
        }
        for l in &self.lights {
            let ok = l.intensity.is_finite()
                && l.intensity >= 0.0
                && l.color.iter().all(|c| c.is_finite() && *c >= 0.0)
                && match l.kind {
                    light::LightKind::Headlight => true,
                    light::LightKind::Directional { direction } => {
                        direction.is_finite() && (direction.length() - 1.0).abs() < 1e-3
                    }
                    light::LightKind::Point { position } => position.is_finite(),
                };
            if !ok {
                return bad("light", l.intensity);
            }
        }
        for r in [self.shadows, self.occlusion.map(|o| o.run)]
            .into_iter()
            .flatten()
        {
            if !(2..=512).contains(&r.resolution) {
                return bad("light volume resolution", r.resolution as f32);
            }
        }
        if let Some(o) = self.occlusion
            && !(o.radius.is_finite()
                && o.radius > 0.0
                && o.directions >= 2
                && o.directions.is_multiple_of(2)
                && o.directions <= 256)
        {
            return bad("ambient occlusion radius or directions", o.radius);
        }
        self.transfer.validate()?;
        Ok(())
    }
}

/// Why a frame cannot be rendered.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    #[error("image size {0}×{1} is empty (width and height must be at least 1)")]
    Size(u32, u32),
    #[error("{what} {value} is out of range (it must be finite and positive)")]
    Value { what: &'static str, value: f32 },
    #[error(
        "the volume's box {:?}..{:?} (spacing {}) is not a finite box with a positive spacing",
        .0.min.to_array(), .0.max.to_array(), .0.h_cc
    )]
    Domain(Domain),
    #[error(
        "slice plane with normal {:?} at {}: the normal must be a finite unit vector and the position within 0..1",
        .0.normal.to_array(), .0.position
    )]
    Slice(slice::SlicePlane),
    #[error(transparent)]
    Transfer(#[from] TfError),
}

/// Work counted during a frame (integer sums, identical for any thread count).
#[derive(Default, Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Pixel rays cast (including those that miss the domain).
    pub rays: u64,
    /// Field value evaluations (march samples and bisection steps).
    pub samples: u64,
    /// Gradient evaluations.
    pub gradient_evals: u64,
    /// DVR rays stopped early at the termination opacity.
    pub early_terminated: u64,
    /// March samples not reconstructed because empty-space skipping decided them.
    pub skipped_samples: u64,
    /// Rays that found the isosurface.
    pub iso_hits: u64,
    /// Rays whose interval the clip planes or crop box shortened or emptied.
    pub clipped_rays: u64,
    /// Isosurface rays that ended on a cap (a clip plane through the surface's inside).
    pub capped_rays: u64,
    /// Per-light shading evaluations of the lighting stage (samples × lights).
    pub light_evals: u64,
    /// Shadow transmittances evaluated (samples × shadowed lights).
    pub shadow_lookups: u64,
    /// Samples taken on shadow rays during the frame (none with a light volume).
    pub shadow_samples: u64,
    /// Ambient visibilities evaluated.
    pub ao_lookups: u64,
    /// Samples taken on occlusion rays during the frame (none with an occlusion volume).
    pub ao_samples: u64,
    /// 2D transfer-function lookups.
    pub tf2d_lookups: u64,
    /// DVR with the adaptive step: samples of sparse cells not reconstructed because a sample
    /// of their group stands for them ([`packet`]).
    pub strided_samples: u64,
}

impl AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.rays += o.rays;
        self.samples += o.samples;
        self.gradient_evals += o.gradient_evals;
        self.early_terminated += o.early_terminated;
        self.skipped_samples += o.skipped_samples;
        self.iso_hits += o.iso_hits;
        self.clipped_rays += o.clipped_rays;
        self.capped_rays += o.capped_rays;
        self.light_evals += o.light_evals;
        self.shadow_lookups += o.shadow_lookups;
        self.shadow_samples += o.shadow_samples;
        self.ao_lookups += o.ao_lookups;
        self.ao_samples += o.ao_samples;
        self.tf2d_lookups += o.tf2d_lookups;
        self.strided_samples += o.strided_samples;
    }
}

impl Add for Stats {
    type Output = Stats;
    fn add(mut self, o: Stats) -> Stats {
        self += o;
        self
    }
}

/// Renders one frame of `sampler` inside `domain`.
///
/// # Panics
///
/// If `settings` or `domain` fail validation; use [`try_render`] for a `Result`.
pub fn render<S: Sampler>(
    sampler: &S,
    domain: &Domain,
    settings: &RenderSettings,
) -> (Framebuffer, Stats) {
    try_render(sampler, domain, settings).unwrap_or_else(|e| panic!("render: {e}"))
}

/// [`render`], returning an error for invalid settings or domain instead of panicking.
pub fn try_render<S: Sampler>(
    sampler: &S,
    domain: &Domain,
    settings: &RenderSettings,
) -> Result<(Framebuffer, Stats), SettingsError> {
    try_render_with(sampler, domain, settings, &Prepared::default())
}

/// What a plan builds before its frames, for the renderer to read.
#[derive(Clone, Copy, Debug, Default)]
pub struct Prepared<'a> {
    /// Empty-space skipping (DVR and iso; ignored by the other modes and by the scalar
    /// reference path).
    pub skip: Option<&'a SkipGrid>,
    /// DVR classification (must be the table of the settings' transfer function and step;
    /// ignored by the other modes and the reference path).
    pub table: Option<&'a TransferTable>,
    /// One light-transmittance volume per light, with `shadows.method = volume`.
    pub shadows: &'a [shadow::LightGrid],
    /// The ambient-visibility volume, with `occlusion.method = volume`.
    pub occlusion: Option<&'a shadow::LightGrid>,
}

/// The lighting stages of a frame ([`lighting`]), or `None` when it runs none. Shadows and
/// occlusion read the volumes in `prepared` where their method is `volume` (a missing volume
/// falls back to rays, the reference).
pub fn lighting_of<'a>(
    domain: &Domain,
    settings: &'a RenderSettings,
    clip: &'a clip::Clip,
    prepared: &Prepared<'a>,
) -> Option<lighting::Lighting<'a>> {
    if !settings.lit() {
        return None;
    }
    let phong = settings.shading.unwrap_or_default();
    let rig = light::Rig::new(
        phong,
        &settings.lights,
        settings.shading.is_some(),
        domain.frame,
        domain.shift,
    );
    let iso = settings.mode == Mode::Iso;
    let absorber = shadow::Absorber {
        medium: if iso {
            shadow::Medium::Solid { iso: settings.iso }
        } else {
            shadow::Medium::Transfer(&settings.transfer)
        },
        min: domain.min,
        max: domain.max,
        clip,
    };
    let step = settings.world_step(domain);
    let unit = settings.opacity_unit(domain);
    let source = |method: LightMethod, grid: Option<&'a shadow::LightGrid>| match (method, grid) {
        (LightMethod::Volume, Some(g)) => lighting::Source::Grid(g),
        _ => lighting::Source::Rays,
    };
    let shadows = settings.shadows.map(|spec| {
        let rays = shadow::ShadowRays {
            step,
            corr: integrate::OpacityCorrection::new(step, unit),
            bias: if iso { 2.0 * step } else { step },
        };
        let sources = (0..rig.lights.len())
            .map(|i| source(spec.method, prepared.shadows.get(i)))
            .collect();
        (rays, sources)
    });
    let ao = settings.occlusion.map(|o| {
        (
            shadow::Occlusion::new(o.radius, o.directions, unit),
            source(o.run.method, prepared.occlusion),
        )
    });
    Some(lighting::Lighting {
        rig,
        absorber,
        shadows,
        ao,
        tf2d: settings
            .tf2d
            .as_deref()
            .filter(|_| settings.mode == Mode::Dvr),
        h_cc: domain.h_cc,
        shadow_offset: if iso { 1.5 } else { 1.0 },
        ao_offset: if iso { 1.5 } else { 0.0 },
    })
}

/// Renders with what a plan prepared ([`Prepared`]).
pub fn try_render_with<S: Sampler>(
    sampler: &S,
    domain: &Domain,
    settings: &RenderSettings,
    prepared: &Prepared,
) -> Result<(Framebuffer, Stats), SettingsError> {
    domain.validate()?;
    settings.validate()?;
    let clip = settings.clip.in_frame(domain.frame, domain.shift);
    let lit = lighting_of(domain, settings, &clip, prepared);
    let params = Params::of(domain, settings);
    if settings.reference {
        return Ok(reference_frame(
            sampler,
            domain,
            settings,
            params,
            &clip,
            lit.as_ref(),
        ));
    }
    let Params {
        transfer,
        phong,
        opacity,
        termination,
        color,
        iso,
    } = params;
    let (skip, table) = (prepared.skip, prepared.table);
    // A 2D transfer function classifies exactly (the table folds the 1D function alone).
    let table = table.filter(|_| settings.tf2d.is_none() || settings.mode != Mode::Dvr);
    let lighting = lit.as_ref();
    let run = |i: &dyn FrameFn<S>| i.frame(sampler, domain, settings, &clip);
    // One monomorphised kernel per mode and combination of kernel bits (shading, skipping,
    // lighting stages): no per-sample branch on any of them.
    let fx = settings.kernel_bits() | if skip.is_some() { effects::SKIP } else { 0 };
    Ok(match settings.mode {
        Mode::Dvr => {
            let segments = segments::Segments8::of(transfer);
            let adaptive = settings.adaptive_step;
            crate::with_kernel!(fx, FX => run(&DvrPacket::<FX> {
                transfer, opacity, table, segments, termination, phong, skip, lighting, adaptive,
            }))
        }
        Mode::Iso => {
            crate::with_kernel!(fx, FX => run(&IsoPacket::<FX> { iso, color, phong, skip, lighting }))
        }
        Mode::Mip => run(&ProjectPacket {
            project: Project::<Max>::new(transfer),
            skip: skip.filter(|g| g.is_projection()),
        }),
        Mode::Minip => run(&ProjectPacket {
            project: Project::<Min>::new(transfer),
            skip: skip.filter(|g| g.is_projection()),
        }),
        Mode::Average => run(&ProjectPacket {
            project: Project::<Mean>::new(transfer),
            skip: None,
        }),
        // One evaluation per pixel, 8 pixels' at once.
        Mode::Slice => run(&packet::SlicePacket(slice::Slice::new(
            transfer,
            settings.slice,
            domain,
        ))),
    })
}

/// One frame with one integrator, behind a trait object so that one closure renders any of
/// them (the sampler stays monomorphised inside each integrator's loop).
trait FrameFn<S: Sampler> {
    fn frame(
        &self,
        sampler: &S,
        domain: &Domain,
        settings: &RenderSettings,
        clip: &clip::Clip,
    ) -> (Framebuffer, Stats);
}

impl<S: Sampler, I: Integrator> FrameFn<S> for I {
    fn frame(
        &self,
        sampler: &S,
        domain: &Domain,
        settings: &RenderSettings,
        clip: &clip::Clip,
    ) -> (Framebuffer, Stats) {
        frame(sampler, domain, settings, clip, self)
    }
}

/// What every integrator is built from, derived once per frame from the settings.
pub(crate) struct Params<'a> {
    pub(crate) transfer: &'a TransferFunction,
    phong: Phong,
    pub(crate) opacity: OpacityCorrection,
    termination: f32,
    color: Vec3,
    iso: f32,
}

impl<'a> Params<'a> {
    pub(crate) fn of(domain: &Domain, settings: &'a RenderSettings) -> Params<'a> {
        Params {
            transfer: &settings.transfer,
            phong: settings.shading.unwrap_or_default(),
            opacity: OpacityCorrection::new(
                settings.world_step(domain),
                settings.opacity_unit(domain),
            ),
            termination: settings.termination,
            color: Vec3::from(settings.iso_color),
            iso: settings.iso,
        }
    }
}

/// The scalar reference integrators: one sample at a time, no skipping.
fn reference_frame<S: Sampler>(
    sampler: &S,
    domain: &Domain,
    settings: &RenderSettings,
    params: Params<'_>,
    clip: &clip::Clip,
    lighting: Option<&lighting::Lighting>,
) -> (Framebuffer, Stats) {
    let p = params;
    let run = |i: &dyn FrameFn<S>| i.frame(sampler, domain, settings, clip);
    // Without skipping: the shading and lighting bits.
    let fx = settings.kernel_bits();
    match settings.mode {
        Mode::Dvr => crate::with_kernel!(fx, FX => run(&Dvr::<FX> {
            transfer: p.transfer, opacity: p.opacity, termination: p.termination, phong: p.phong,
            lighting,
        })),
        Mode::Iso => {
            crate::with_kernel!(fx, FX => run(&Iso::<FX> { iso: p.iso, color: p.color, phong: p.phong, lighting }))
        }
        Mode::Mip => run(&Project::<Max>::new(p.transfer)),
        Mode::Minip => run(&Project::<Min>::new(p.transfer)),
        Mode::Average => run(&Project::<Mean>::new(p.transfer)),
        Mode::Slice => run(&slice::Slice::new(p.transfer, settings.slice, domain)),
    }
}

/// The marched segment of pixel `(x, y)`'s ray, or `None` if it misses the domain or the clip
/// region (the settings' clip, turned into the volume frame on each call).
pub fn pixel_segment(
    view: &View,
    domain: &Domain,
    settings: &RenderSettings,
    x: u32,
    y: u32,
) -> Option<Segment> {
    let clip = settings.clip.in_frame(domain.frame, domain.shift);
    pixel_segment_in(view, domain, settings, &clip, x, y, &mut Stats::default())
}

/// [`pixel_segment`] with the clip region already in the volume frame, counting clipped rays.
#[inline]
pub fn pixel_segment_in(
    view: &View,
    domain: &Domain,
    settings: &RenderSettings,
    clip: &clip::Clip,
    x: u32,
    y: u32,
    stats: &mut Stats,
) -> Option<Segment> {
    let ray = view.pixel_ray(x, y);
    let (t_near, t_far) = ray::clip_box(&ray, domain.min, domain.max)?;
    segment_of(ray, (t_near, t_far), domain, settings, clip, (x, y), stats)
}

/// The segment of pixel `(x, y)`'s `ray` from its box clip `[t_near, t_far]`: the clip region
/// applied, the jitter offset and the step ([`pixel_segment_in`] after the box clip).
#[inline]
fn segment_of(
    ray: ray::Ray,
    (t_near, t_far): (f32, f32),
    domain: &Domain,
    settings: &RenderSettings,
    clip: &clip::Clip,
    (x, y): (u32, u32),
    stats: &mut Stats,
) -> Option<Segment> {
    let (t_near, t_far, cap) = if clip.is_empty() {
        (t_near, t_far, None)
    } else {
        let kept = clip.apply(&ray, t_near, t_far);
        if kept.is_none_or(|(a, b, _)| a > t_near || b < t_far) {
            stats.clipped_rays += 1;
        }
        kept?
    };
    let offset = if settings.jitter {
        march::jitter(x, y, settings.frame)
    } else {
        march::UNJITTERED_OFFSET
    };
    Some(Segment {
        ray,
        t_near,
        t_far,
        step: settings.world_step(domain),
        offset,
        cap,
    })
}

/// The first isosurface hit (at `settings.iso`) of pixel `(x, y)`'s ray, exactly as
/// [`Mode::Iso`] finds it (same camera, step, jitter and clip), e.g. for depth or picking.
pub fn first_hit<S: Sampler>(
    sampler: &S,
    domain: &Domain,
    settings: &RenderSettings,
    x: u32,
    y: u32,
) -> Option<Hit> {
    let view = settings
        .camera
        .view(domain, settings.width, settings.height);
    let seg = pixel_segment(&view, domain, settings, x, y)?;
    iso::first_crossing(sampler, &seg, settings.iso, &mut Stats::default())
}

/// One frame with one integrator: every pixel's ray is clipped, integrated and resolved.
fn frame<S: Sampler, I: Integrator>(
    sampler: &S,
    domain: &Domain,
    settings: &RenderSettings,
    clip: &clip::Clip,
    integrator: &I,
) -> (Framebuffer, Stats) {
    let view = settings
        .camera
        .view(domain, settings.width, settings.height);
    let background = Vec3::from(settings.background);
    tiles::render_tile_rows(settings.width, settings.height, |x0, y, out, stats| {
        let x1 = x0 + out.len() as u32;
        // The row's rays are set up first, 8 at a time on 8 lanes ([`rays8`]: the camera rays
        // and their box clip, bit for bit the scalar ones), then integrated one by one.
        let mut segments = [None; tiles::TILE as usize];
        for (chunk, xs) in segments.chunks_mut(LANES).zip((x0..x1).step_by(LANES)) {
            let rays = view.pixel_rays8(xs, y);
            let (t_near, t_far, hit) = rays8::clip_box8(&rays, domain.min, domain.max);
            for (l, seg) in chunk.iter_mut().enumerate().take((x1 - xs) as usize) {
                stats.rays += 1;
                *seg = (hit >> l & 1 == 1)
                    .then(|| {
                        let t = (t_near.as_array()[l], t_far.as_array()[l]);
                        let pixel = (xs + l as u32, y);
                        segment_of(rays.ray(l), t, domain, settings, clip, pixel, stats)
                    })
                    .flatten();
            }
        }
        let n = out.len();
        integrator.integrate_row(sampler, &segments[..n], stats, |i, radiance| {
            out[i] = film::resolve(radiance, background);
        });
    })
}
