//! A scene compiled to the work it does: the volume, the filter and gradient method, the render
//! settings, and the effects that run.
//!
//! "Simulate only the effects a scene calls for": every rule that decides what runs lives in
//! [`Plan::derive`] — gradients only when shading is on in a mode that shades, lattice gradients
//! precomputed only when they are asked for *and* needed, macrocells and a skip grid only where
//! the mode can skip and the samples bound the filter — and every change (the scene's own, the
//! viewer's, the profiler's) goes through a method that re-derives them. So a plan's [`Effects`]
//! are always what the renderer does.

use crate::prepare::gradients;
use crate::prepare::macrocell::MacrocellGrid;
use crate::recon::Sampler;
use crate::recon::build::{self, ReconError};
use crate::recon::build::{Inputs, SamplerVisitor, dispatch};
use crate::recon::prefilter::{self, Coefficients, Prefilter};
use crate::recon::{Bound, FilterKind, GradientMethod};
use crate::render::effects::{Effect, Effects};
use crate::render::shadow::LightGrid;
use crate::render::skip::{self, SkipGrid};
use crate::render::table::{TABLE_MIN_POINTS, TransferTable};
use crate::render::{
    self, Camera, Domain, LightMethod, Mode, Phong, Prepared, RenderSettings, TransferFunction,
};
use crate::volume::Volume;
use crate::volume::records::Records;
use crate::volume::synth::Signal;

/// Setters of render settings that can change what runs: each sets its field and re-derives.
macro_rules! setters {
    ($($(#[$doc:meta])* $set:ident($field:ident: $t:ty);)+) => {
        $(
            $(#[$doc])*
            pub fn $set(&mut self, $field: $t) {
                self.settings.$field = $field;
                self.derive();
            }
        )+
    };
}

/// The speed-ups a scene allows (`render.skip`, `render.records`); the plan uses each where it
/// applies.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Allowed {
    pub skip: bool,
    pub records: bool,
}

/// A scene compiled to the work it does.
pub struct Plan {
    volume: Volume,
    signal: Option<Signal>,
    filter: FilterKind,
    /// The gradient method the scene asked for; [`Plan::gradient`] is it while the plan shades.
    asked_gradient: GradientMethod,
    gradient: GradientMethod,
    gradients: Option<[Volume; 3]>,
    /// The spline coefficients of the volume for each prefilter solved so far (kept while a
    /// change turns them off or to another prefilter: the viewer's filter key switches back
    /// and forth without solving again).
    solved: Vec<Coefficients>,
    /// Which of [`Plan::solved`] the filter reads.
    current: Option<usize>,
    /// The coefficients of the precomputed gradient components, for a prefiltered filter.
    coefficient_gradients: Option<(Prefilter, [Volume; 3])>,
    /// Whether the filter reads [`Plan::coefficients`] (derived).
    reads_coefficients: bool,
    /// Whether the scene allows voxel records (`render.records`).
    recording: bool,
    /// The records, once built (kept while a change turns them off).
    records: Option<Records>,
    /// Whether the renderer reads the records (derived).
    reads_records: bool,
    domain: Domain,
    settings: RenderSettings,
    /// Whether the scene allows empty-space skipping (`render.skip`).
    skipping: bool,
    /// The macrocell grids built so far, one per set of values (the samples, or a prefilter's
    /// coefficients) and filter footprint (`MacrocellGrid::footprint`); the last one is the
    /// current filter's.
    macrocells: Vec<(Option<Prefilter>, MacrocellGrid)>,
    skip: Option<SkipGrid>,
    /// The DVR classification table of the current transfer function and step.
    table: Option<TransferTable>,
    /// The light-transmittance volumes (one per light) and what they were built for.
    shadow_volumes: Option<LightVolumes>,
    /// The ambient-visibility volume and what it was built for.
    occlusion_volume: Option<LightVolumes>,
    effects: Effects,
    warnings: Vec<String>,
    /// What a first look chose from the histogram, and the scene text that reproduces it
    /// (a file opened without a scene; [`super::first_look`]).
    first_look: Option<(super::FirstLook, String)>,
    /// How slices and labels are drawn ([`Display`]).
    display: Display,
}

/// How a plan draws what a person reads off a patient image ([`crate::render::anatomy`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Display {
    /// Slices mirrored left-right (the neurological convention) instead of radiological.
    pub neurological: bool,
    /// Orientation letters on the edges of a saved render.
    pub labels: bool,
}

impl Plan {
    /// A plan of `settings` on `volume` (with `signal`, when it is synthetic) in `domain`, with
    /// the scene's `filter`, its gradient method and whether it allows skipping; the rest is
    /// derived.
    pub(crate) fn new(
        volume: Volume,
        signal: Option<Signal>,
        filter: FilterKind,
        gradient: GradientMethod,
        domain: Domain,
        settings: RenderSettings,
        allowed: Allowed,
    ) -> Plan {
        let mut plan = Plan {
            volume,
            signal,
            filter,
            asked_gradient: gradient,
            gradient: GradientMethod::Filter,
            gradients: None,
            solved: Vec::new(),
            current: None,
            coefficient_gradients: None,
            reads_coefficients: false,
            recording: allowed.records,
            records: None,
            reads_records: false,
            domain,
            settings,
            skipping: allowed.skip,
            macrocells: Vec::new(),
            skip: None,
            table: None,
            shadow_volumes: None,
            occlusion_volume: None,
            effects: Effects::NONE,
            warnings: Vec::new(),
            first_look: None,
            display: Display::default(),
        };
        plan.derive();
        plan
    }

    /// Re-derives what runs from the plan's state: the gradient method in use, precomputed
    /// gradients and macrocells on first need, the skip grid, the effects and the warnings.
    fn derive(&mut self) {
        let s = &self.settings;
        let shades = s.shading.is_some() && s.mode.shades();
        let gradient_opacity = s.tf2d.is_some() && s.mode == Mode::Dvr;
        let shades = shades || gradient_opacity;
        self.gradient = if shades {
            self.asked_gradient
        } else {
            GradientMethod::Filter
        };
        let precomputed =
            self.gradient == GradientMethod::Precomputed && self.filter.from_samples();
        if precomputed && self.gradients.is_none() {
            self.gradients = Some(gradients::precompute(&self.volume));
        }
        // A spline that does not interpolate reads coefficients, solved once
        // (`recon::prefilter`); with precomputed gradients, those of each component too.
        // (A volume of the spline's coefficients is read as it is: `recon::dispatch`.)
        let solve = self
            .filter
            .def()
            .prefilter
            .filter(|_| self.filter.from_samples() && self.volume.coefficients_of().is_none());
        self.current = solve.map(
            |p| match self.solved.iter().position(|c| c.prefilter == p) {
                Some(i) => i,
                None => {
                    self.solved.push(prefilter::coefficients(&self.volume, p));
                    self.solved.len() - 1
                }
            },
        );
        if let Some(p) = solve
            && precomputed
            && self.coefficient_gradients.as_ref().map(|g| g.0) != Some(p)
        {
            let g = self.gradients.as_ref().expect("precomputed above");
            self.coefficient_gradients = Some((
                p,
                g.each_ref().map(|c| prefilter::coefficients(c, p).volume),
            ));
        }
        self.reads_coefficients = solve.is_some();
        // Voxel records serve the trilinear kernel with precomputed gradients (on CC volumes of
        // compact samples, `Records::build`); the scalar reference path reads the gradients'
        // own arrays, unquantised.
        let records =
            self.recording && precomputed && !s.reference && self.filter == FilterKind::Trilinear;
        if records && self.records.is_none() {
            let g = self.gradients.as_ref().expect("precomputed above");
            self.records = Records::build(&self.volume, g);
        }
        self.reads_records = records && self.records.is_some();
        // Empty-space skipping needs the samples to bound the field (not for `analytic`), and a
        // mode that skips; the scalar reference path never skips.
        let skips = self.skipping
            && !s.reference
            && self.filter.def().bound != Bound::None
            && s.mode.skips();
        // The table folds the step's opacity correction in, so it is rebuilt with every change
        // (a few thousand exact evaluations); a transfer function it cannot follow closely
        // enough (a step), or with so few points that scanning them is no slower, is
        // classified exactly.
        self.table = (s.mode == Mode::Dvr
            && s.table
            && !gradient_opacity
            && !s.reference
            && s.transfer.points.len() >= TABLE_MIN_POINTS)
            .then(|| {
                let p = render::Params::of(&self.domain, s);
                TransferTable::build(p.transfer, &p.opacity)
            })
            .flatten();
        // The macrocells bound the values the filter reads (the samples, or its coefficients)
        // over exactly its footprint; one grid per footprint and set of values, built once.
        self.skip = None;
        if skips {
            let fp = self.filter.def().footprint_on(self.volume.lattice());
            let at = self
                .macrocells
                .iter()
                .position(|(of, m)| *of == solve && m.footprint == fp);
            let grid = match at {
                Some(i) => self.macrocells.remove(i),
                None => (solve, MacrocellGrid::build(self.sampled(), fp)),
            };
            self.macrocells.push(grid);
            if self.macrocells.len() > MACROCELL_GRIDS {
                self.macrocells.remove(0); // the least recently used
            }
            let m = &self.macrocells.last().expect("pushed").1;
            self.skip = skip_grid(m, self.filter, &self.domain, s, self.table.as_ref());
        }
        let lit = s.lit();
        self.build_light_volumes();
        let s = &self.settings;
        let mut e = Effects::NONE;
        e.set(Effect::Gradients, shades);
        e.set(Effect::Shading, s.shading.is_some() && s.mode.shades());
        e.set(Effect::Clipping, !s.clip.is_empty());
        e.set(Effect::Lights, lit && !s.lights.is_empty());
        e.set(Effect::Shadows, lit && s.shadows.is_some());
        e.set(Effect::AmbientOcclusion, lit && s.occlusion.is_some());
        e.set(Effect::GradientOpacity, gradient_opacity);
        e.set(Effect::PrecomputedGradients, precomputed);
        e.set(Effect::Jitter, s.jitter);
        e.set(Effect::OpacityCorrection, s.mode == Mode::Dvr);
        e.set(
            Effect::EarlyTermination,
            s.mode == Mode::Dvr && s.termination < 1.0,
        );
        e.set(Effect::Bisection, s.mode == Mode::Iso);
        e.set(Effect::EmptySpaceSkipping, self.skip.is_some());
        e.set(
            Effect::AdaptiveStep,
            s.adaptive_step && s.mode == Mode::Dvr && self.skip.is_some(),
        );
        e.set(Effect::TransferTable, self.table.is_some());
        e.set(Effect::VoxelRecords, self.reads_records);
        e.set(Effect::Prefilter, self.reads_coefficients);
        self.effects = e;
        self.warnings = step_warnings(s, &self.domain);
        self.warnings.extend(volume_notes(&self.volume));
        self.warnings.extend(effect_warnings(s));
        if s.adaptive_step && s.mode == Mode::Dvr && self.skip.is_none() {
            self.warnings.push(format!(
                "adaptive step: the {} filter does not bound its values, so there are no \
                 macrocells to adapt in; rendered with the fixed step",
                self.filter
            ));
        }
    }

    /// Builds the light volumes the settings' shadows and occlusion read (method `volume`),
    /// unless the ones held were built for the same inputs; drops them when not needed.
    fn build_light_volumes(&mut self) {
        let s = &self.settings;
        let lit = s.lit();
        let want_shadows = s.shadows.filter(|x| lit && x.method == LightMethod::Volume);
        let want_occlusion = s
            .occlusion
            .filter(|x| lit && x.run.method == LightMethod::Volume);
        let key = |lights: bool, spec: String| LightKey {
            filter: self.filter,
            mode: s.mode,
            iso: s.iso,
            step: s.world_step(&self.domain),
            unit: s.opacity_unit(&self.domain),
            transfer: s.transfer.clone(),
            clip: s.clip.clone(),
            lights: if lights { s.lights.clone() } else { Vec::new() },
            spec,
        };
        let shadow_key = want_shadows.map(|x| key(true, format!("{x:?}")));
        let occlusion_key = want_occlusion.map(|x| key(false, format!("{x:?}")));
        let stale = |held: &Option<LightVolumes>, k: &Option<LightKey>| {
            held.as_ref().map(|v| &v.key) != k.as_ref()
        };
        if stale(&self.shadow_volumes, &shadow_key) {
            self.shadow_volumes = shadow_key.map(|k| {
                let r = want_shadows.expect("keyed").resolution;
                self.light_volumes(k, Which::Shadows(r))
            });
        }
        if stale(&self.occlusion_volume, &occlusion_key) {
            self.occlusion_volume = occlusion_key.map(|k| {
                let r = want_occlusion.expect("keyed").run.resolution;
                self.light_volumes(k, Which::Occlusion(r))
            });
        }
    }

    /// Builds one kind of light volume with the plan's filter.
    fn light_volumes(&self, key: LightKey, which: Which) -> LightVolumes {
        let t = std::time::Instant::now();
        let inputs = Inputs {
            volume: &self.volume,
            signal: self.signal,
            gradients: None,
            records: None,
            coefficients: self.coefficients(),
        };
        let (grids, samples) = dispatch(
            &inputs,
            self.filter,
            GradientMethod::Filter,
            BuildLight {
                domain: &self.domain,
                settings: &self.settings,
                which,
            },
        )
        .expect("the plan checked the filter against the lattice");
        let bytes = grids.iter().map(LightGrid::bytes).sum();
        LightVolumes {
            key,
            grids,
            cost: BuildCost {
                ms: t.elapsed().as_secs_f64() * 1e3,
                samples,
                bytes,
            },
        }
    }

    /// What the renderer reads besides the sampler: skip grid, classification table, light
    /// volumes.
    pub fn prepared(&self) -> Prepared<'_> {
        Prepared {
            skip: self.skip(),
            table: self.table(),
            shadows: self
                .shadow_volumes
                .as_ref()
                .map_or(&[][..], |v| &v.grids[..]),
            occlusion: self.occlusion_volume.as_ref().and_then(|v| v.grids.first()),
        }
    }

    /// What building the light-transmittance volumes cost, when shadows read them.
    pub fn shadow_volume_cost(&self) -> Option<BuildCost> {
        self.shadow_volumes.as_ref().map(|v| v.cost)
    }

    /// What building the ambient-visibility volume cost, when occlusion reads it.
    pub fn occlusion_volume_cost(&self) -> Option<BuildCost> {
        self.occlusion_volume.as_ref().map(|v| v.cost)
    }

    /// This plan with the first look that chose its isovalue and transfer function.
    pub(crate) fn with_display(mut self, display: Display) -> Plan {
        self.display = display;
        self
    }

    /// How slices and labels are drawn.
    pub fn display(&self) -> Display {
        self.display
    }

    pub(crate) fn with_first_look(mut self, look: Option<(super::FirstLook, String)>) -> Plan {
        self.first_look = look;
        self
    }

    /// What a first look chose from the histogram and the scene text that reproduces it, when
    /// the volume was opened without a scene.
    pub fn first_look(&self) -> Option<&(super::FirstLook, String)> {
        self.first_look.as_ref()
    }

    /// The volume.
    pub fn volume(&self) -> &Volume {
        &self.volume
    }
    /// The volume, taken out of the plan.
    pub fn into_volume(self) -> Volume {
        self.volume
    }
    /// The volume and the coefficients solved for it, taken out of the plan (for
    /// [`Plan::add_solved`] of a plan on the same volume).
    pub fn into_parts(self) -> (Volume, Vec<Coefficients>) {
        (self.volume, self.solved)
    }
    /// Coefficients solved for this plan's volume by another plan ([`Plan::into_parts`]): a
    /// later filter that reads them uses them instead of solving again.
    pub fn add_solved(&mut self, solved: Vec<Coefficients>) {
        for c in solved {
            if !self.solved.iter().any(|s| s.prefilter == c.prefilter) {
                self.solved.push(c);
            }
        }
    }
    /// The exact signal, when the volume is synthetic.
    pub fn signal(&self) -> Option<Signal> {
        self.signal
    }
    /// The reconstruction filter.
    pub fn filter(&self) -> FilterKind {
        self.filter
    }
    /// The gradient method in use (the scene's while the plan shades, else `filter`, unused).
    pub fn gradient(&self) -> GradientMethod {
        self.gradient
    }
    /// The gradient method the scene asked for (what shading uses once it is on).
    pub fn asked_gradient(&self) -> GradientMethod {
        self.asked_gradient
    }
    /// The precomputed gradient components the filter reads, when
    /// [`Effect::PrecomputedGradients`] runs: their spline coefficients when the filter
    /// prefilters.
    pub fn gradients(&self) -> Option<&[Volume; 3]> {
        if self.reads_coefficients {
            self.coefficient_gradients.as_ref().map(|g| &g.1)
        } else {
            self.gradients.as_ref()
        }
    }
    /// The spline coefficients the filter reads, when [`Effect::Prefilter`] runs.
    pub fn coefficients(&self) -> Option<&Volume> {
        self.prefiltered().map(|c| &c.volume)
    }
    /// The coefficients with their prefilter and cost, when [`Effect::Prefilter`] runs.
    pub fn prefiltered(&self) -> Option<&Coefficients> {
        self.current
            .filter(|_| self.reads_coefficients)
            .map(|i| &self.solved[i])
    }
    /// The volume the filter reads: its coefficients, or the samples.
    pub fn sampled(&self) -> &Volume {
        match self.prefiltered() {
            Some(c) => &c.volume,
            None => &self.volume,
        }
    }
    /// The DVR classification table, when [`Effect::TransferTable`] runs.
    pub fn table(&self) -> Option<&TransferTable> {
        self.table.as_ref()
    }
    /// The voxel records, when [`Effect::VoxelRecords`] runs.
    pub fn records(&self) -> Option<&Records> {
        self.records.as_ref().filter(|_| self.reads_records)
    }
    /// The world box rendered.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }
    /// The render settings.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }
    /// The skip grid, when [`Effect::EmptySpaceSkipping`] runs.
    pub fn skip(&self) -> Option<&SkipGrid> {
        self.skip.as_ref()
    }
    /// The macrocell value ranges, once a mode that skips has needed them.
    pub fn macrocells(&self) -> Option<&MacrocellGrid> {
        self.macrocells.last().map(|(_, m)| m)
    }
    /// The effects that run.
    pub fn effects(&self) -> Effects {
        self.effects
    }
    /// Where the render will differ from what the scene asked (a capped step, say); the command
    /// line prints each as `bravais: warning: …`.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Switches to another filter and gradient method on the same volume, as the scene would have
    /// planned it (the gradient method applies while the plan shades).
    pub fn set_filter(
        &mut self,
        filter: FilterKind,
        gradient: GradientMethod,
    ) -> Result<(), ReconError> {
        build::check(filter, self.volume.lattice(), self.signal.is_some())?;
        build::check_volume(filter, gradient, &self.volume)?;
        self.filter = filter;
        self.asked_gradient = gradient;
        self.derive();
        Ok(())
    }

    /// Several render settings changed at once (the viewer's next frame), re-derived once.
    pub fn change(&mut self, f: impl FnOnce(&mut RenderSettings)) {
        f(&mut self.settings);
        self.derive();
    }
    /// The camera (no effect changes).
    pub fn set_camera(&mut self, camera: Camera) {
        self.settings.camera = camera;
    }
    /// The image size in pixels (no effect changes).
    pub fn set_size(&mut self, width: u32, height: u32) {
        (self.settings.width, self.settings.height) = (width, height);
    }
    setters! {
        /// The mode.
        set_mode(mode: Mode);
        /// The isovalue (normalised).
        set_iso(iso: f32);
        /// The transfer function.
        set_transfer(transfer: TransferFunction);
        /// The step, as a fraction of the CC-equivalent spacing.
        set_step(step: f32);
        /// Jitter on or off.
        set_jitter(jitter: bool);
        /// Shading on (with these coefficients) or off.
        set_shading(shading: Option<Phong>);
        /// The early-termination opacity.
        set_termination(termination: f32);
        /// The scalar reference integrators on or off.
        set_reference(reference: bool);
    }
}

/// The most macrocell grids a plan keeps (a viewer switching between filters of different
/// footprints builds each once; on a 512³ volume a grid of 4³ cells takes 16 MB).
const MACROCELL_GRIDS: usize = 4;

/// The skip grid for `settings`: iso classes for iso; empty cells for DVR when the
/// classification (the table where the plan classifies by one, else the transfer function) has
/// a transparent range over the data; the cells' bounds for MIP and MinIP; none for the mean
/// and slices.
fn skip_grid(
    m: &MacrocellGrid,
    filter: FilterKind,
    domain: &Domain,
    settings: &RenderSettings,
    table: Option<&TransferTable>,
) -> Option<SkipGrid> {
    let mut ranges = m.ranges_for(filter);
    match settings.mode {
        Mode::Iso => Some(SkipGrid::for_iso(
            m,
            &{
                // a cell that holds no data is never skipped: the march must see it, so that
                // no crossing is found across it (`render::iso`)
                for (r, _) in ranges.iter_mut().zip(&m.holes).filter(|(_, h)| **h) {
                    *r = [f32::NEG_INFINITY, f32::INFINITY];
                }
                ranges
            },
            settings.iso,
        )),
        Mode::Dvr => {
            let lo = ranges.iter().map(|r| r[0]).fold(f32::INFINITY, f32::min);
            let hi = ranges
                .iter()
                .map(|r| r[1])
                .fold(f32::NEG_INFINITY, f32::max);
            let transparent = |a: f32, b: f32| match table {
                Some(t) => t.transparent_on(a, b),
                None => skip::transparent_on(&settings.transfer, a, b),
            };
            let grid = (skip::has_transparent_range(&settings.transfer, lo, hi)
                || settings.adaptive_step)
                .then(|| SkipGrid::for_transfer(m, &ranges, transparent))?;
            if !settings.adaptive_step {
                return Some(grid);
            }
            // The adaptive step: cells whose corrected opacity stays at most SPARSE_OPACITY,
            // by the classification in use (the table's corrected entries, or the transfer
            // function's largest alpha on the range, corrected: the correction is monotone).
            let opacity = render::Params::of(domain, settings).opacity;
            let sparse = |a: f32, b: f32| {
                let max = match table {
                    Some(t) => t.max_alpha_on(a, b),
                    None => opacity.apply(skip::max_alpha_on(&settings.transfer, a, b)),
                };
                max <= skip::SPARSE_OPACITY
            };
            Some(grid.with_sparse(&ranges, sparse))
        }
        Mode::Mip => Some(SkipGrid::for_extremum(m, &ranges, 1.0)),
        Mode::Minip => Some(SkipGrid::for_extremum(m, &ranges, -1.0)),
        Mode::Average | Mode::Slice => None,
    }
}

/// What building a light volume cost: wall time, samples its rays took, bytes held.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct BuildCost {
    pub ms: f64,
    pub samples: u64,
    pub bytes: usize,
}

/// What a light volume depends on: it is rebuilt when any of these changes.
#[derive(Clone, Debug, PartialEq)]
struct LightKey {
    filter: FilterKind,
    mode: Mode,
    iso: f32,
    step: f32,
    unit: f32,
    transfer: TransferFunction,
    clip: crate::render::clip::Clip,
    lights: Vec<crate::render::light::Light>,
    /// The effect's own settings (method, resolution, radius, directions).
    spec: String,
}

/// Light volumes with what they were built for.
struct LightVolumes {
    key: LightKey,
    grids: Vec<LightGrid>,
    cost: BuildCost,
}

/// Which light volume to build, at how many nodes along the longest side.
#[derive(Clone, Copy)]
enum Which {
    Shadows(usize),
    Occlusion(usize),
}

/// Builds light volumes with the plan's sampler.
struct BuildLight<'a> {
    domain: &'a Domain,
    settings: &'a RenderSettings,
    which: Which,
}

impl SamplerVisitor for BuildLight<'_> {
    type Output = (Vec<LightGrid>, u64);
    fn visit<S: Sampler>(self, s: &S) -> Self::Output {
        let clip = self
            .settings
            .clip
            .in_frame(self.domain.frame, self.domain.shift);
        let Some(lit) =
            render::lighting_of(self.domain, self.settings, &clip, &Prepared::default())
        else {
            return (Vec::new(), 0);
        };
        match self.which {
            Which::Shadows(r) => lit.shadow_volumes(s, r),
            Which::Occlusion(r) => lit
                .occlusion_volume(s, r)
                .map_or((Vec::new(), 0), |(g, n)| (vec![g], n)),
        }
    }
}

/// Effects the scene asks for that the mode does not run.
fn effect_warnings(s: &RenderSettings) -> Vec<String> {
    let mut w = Vec::new();
    let asked = [
        (!s.lights.is_empty(), "lights"),
        (s.shadows.is_some(), "shadows"),
        (s.occlusion.is_some(), "occlusion"),
    ];
    if !s.mode.shades() {
        for (on, what) in asked {
            if on {
                w.push(format!(
                    "{what}: mode {} is not lit (lights, shadows and occlusion apply to dvr and iso); ignored",
                    s.mode
                ));
            }
        }
    }
    if s.tf2d.is_some() && s.mode != Mode::Dvr {
        w.push(format!(
            "transfer: the 2D transfer function applies to dvr, not {}; ignored",
            s.mode
        ));
    }
    w
}

/// What a user should know about the volume read: which frame of a 4D file it is (unless one
/// was asked for), and how many samples are no data.
fn volume_notes(volume: &Volume) -> Vec<String> {
    let f = volume.frames();
    let mut w = Vec::new();
    if volume.no_data() > 0 {
        w.push(format!(
            "{} of {} samples are NaN or infinite and are treated as no data (transparent, never a surface; --non-finite error refuses such a file, --non-finite zero|min|max|VALUE replaces them)",
            volume.no_data(),
            volume.sample_count()
        ));
    }
    w.extend(volume.notes().iter().cloned());
    // (A frame asked for by --frame or volume.frame is what the user chose: nothing to say.)
    if f.count > 1 && !f.asked {
        w.push(format!(
            "the file holds {} {} (0 to {}); rendering {} {} (--frame N, or volume.frame in a scene, picks another)",
            f.count,
            f.axis.many(),
            f.count - 1,
            f.axis.one(),
            f.index
        ));
    }
    w
}

/// What the renderer will do differently from what the scene asked about the step: a step so
/// fine that it is capped at [`render::MAX_SAMPLES_PER_RAY`] samples per ray, or one longer than
/// the whole box (each ray then takes at most one sample).
fn step_warnings(settings: &RenderSettings, domain: &Domain) -> Vec<String> {
    let mut w = Vec::new();
    if let Some(taken) = settings.step_capped(domain) {
        w.push(format!(
            "render.step: {} of the spacing would take more than {} samples per ray; using {taken:.3e} instead",
            settings.step,
            render::MAX_SAMPLES_PER_RAY
        ));
    }
    let diagonal = 2.0 * domain.radius();
    if settings.world_step(domain) > diagonal {
        w.push(format!(
            "render.step: {} of the spacing is longer than the volume's diagonal ({} spacings); each ray takes at most one sample",
            settings.step,
            diagonal / domain.h_cc
        ));
    }
    w
}
