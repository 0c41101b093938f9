//! Reconstruction filters: from lattice samples to a continuous field (RECONSTRUCTION.md §2–§5),
//! and **the filter table**, the one place where a filter is declared.
//!
//! A filter is one entry of [`FILTERS`] (a [`FilterDef`]: name, label, lattices, order,
//! footprint, prefilter, derivative, GPU function) and one arm of [`dispatch`] naming the
//! type that evaluates it (scalar reference and 8-lane kernel, through [`Field`]). Everything else
//! reads the table: the command line and scene parser ([`crate::named`]), the study's rows and
//! labels, the macrocell footprints, the GPU codes and the WGSL dispatch (`gpu::codes`), and the test
//! matrices. docs/ARCHITECTURE.md has the recipe for adding one.
//!
//! Every filter is a plain scalar reference, tested against the mathematics (interpolation at
//! lattice points, exact reproduction of linear functions, continuity, convergence order on
//! Marschner–Lobb); its packet kernel is tested equal to it.
//!
//! The renderer sees a [`Sampler`]: a field plus a gradient method, chosen by the scene
//! ([`GradientMethod`], §5.3).

/// Implements [`Field`] for a filter type with `eval(p) -> (f32, Vec3)` (scalar value and
/// gradient) and `eval8::<GRAD, K>(p) -> (F8, P8)` (the 8-lane kernel for storage kind `K`, read
/// from the filter's `g8` grid).
macro_rules! field_from_eval {
    ($t:ident) => {
        impl $crate::recon::Field for $t<'_> {
            #[inline]
            fn value(&self, p: glam::Vec3) -> f32 {
                self.eval(p).0
            }
            #[inline]
            fn value_gradient(&self, p: glam::Vec3) -> (f32, glam::Vec3) {
                self.eval(p)
            }
            #[inline]
            fn value8(&self, p: &$crate::recon::simd::P8) -> $crate::recon::simd::F8 {
                $crate::recon::grid::by_kind!(self.g8.kind(), K => self.eval8::<false, K>(p).0)
            }
            #[inline]
            fn value_gradient8(
                &self,
                p: &$crate::recon::simd::P8,
            ) -> ($crate::recon::simd::F8, $crate::recon::simd::P8) {
                $crate::recon::grid::by_kind!(self.g8.kind(), K => self.eval8::<true, K>(p))
            }
        }
    };
}
pub(crate) use field_from_eval;

pub mod analytic;
pub mod box_oracle;
pub mod box_quintic;
pub mod box_six;
pub mod box_spline;
pub mod bspline;
pub mod build;
#[doc(hidden)]
pub mod conformance;
pub mod cubic;
pub mod dc_spline;
pub mod footprint;
pub mod grid;
pub mod kuhn;
pub mod local_poly;
pub mod nearest;
pub mod prefilter;
pub mod records;
pub mod sampler;
pub mod simd;
pub mod tables;
pub mod tensor;
#[cfg(test)]
mod test_filter;
pub mod trilinear;

pub use sampler::{CentralDifferences, Field, FilterGradient, Precomputed, Sampler};

use crate::lattice::Lattice;
use crate::named::Named;
use build::{Inputs, ReconError, SamplerVisitor, with_gradient};
pub use prefilter::Prefilter;

/// A reconstruction filter: a handle on its [`FilterDef`] in [`FILTERS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FilterKind {
    /// Voronoi-nearest sample (any lattice).
    Nearest,
    /// CC trilinear.
    Trilinear,
    /// CC tricubic Catmull-Rom (interpolating, C¹, order 3).
    Tricubic,
    /// CC prefiltered tricubic B-spline (C², order 4).
    TricubicBSpline,
    /// CC prefiltered triquadratic B-spline (C¹, order 3).
    TriquadraticBSpline,
    /// BCC or FCC DC-spline (Domonkos & Csébfalvi 2010).
    DcSpline,
    /// BCC linear 4-direction box spline.
    BoxSpline,
    /// BCC quintic 8-direction box spline (prefiltered; C², order 4).
    QuinticBoxSpline,
    /// FCC six-direction box spline (prefiltered; C¹, order 3).
    SixDirectionBoxSpline,
    /// The exact synthetic signal (ground truth).
    Analytic,
    /// A filter that exists only in the library's own tests: it proves that a table entry and a
    /// [`dispatch`] arm are all a new filter needs (`recon::test_filter`).
    #[cfg(test)]
    TestNearest,
}

/// What a filter's own derivative is, when the scene asks for `gradient = "filter"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Derivative {
    /// The analytic derivative of the reconstruction.
    Analytic,
    /// Zero almost everywhere (piecewise-constant reconstructions): shading needs `central` or
    /// `precomputed` gradients, and the study measures central differences instead.
    Zero,
}

/// How the samples under a macrocell bound the reconstructed field there (empty-space skipping,
/// `prepare::macrocell`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Non-negative weights: the field stays within the samples' range.
    Convex,
    /// Negative weights: the field stays within the range widened by `k` times its spread.
    Overshoot(f32),
    /// The samples do not bound the field (the exact signal): no skipping.
    None,
}

/// One filter on one lattice: the WGSL function that evaluates it, if the GPU twin has one.
#[derive(Clone, Copy, Debug)]
pub struct OnLattice {
    pub lattice: Lattice,
    /// Name of the WGSL function in `gpu/shaders/filters.wgsl` (`fn(base, u) -> vec4`: value and
    /// gradient in index units), or `None` when the GPU twin lacks it.
    pub wgsl: Option<&'static str>,
    /// Its footprint on this lattice where it differs from [`FilterDef::footprint`].
    pub footprint: Option<footprint::Footprint>,
}

impl OnLattice {
    /// The entry reading `⌊u⌋ + lo … ⌊u⌋ + hi` on this lattice.
    pub const fn reads(mut self, lo: i64, hi: i64) -> OnLattice {
        self.footprint = Some(footprint::Footprint::new(lo, hi));
        self
    }
}

/// Everything bravais knows about a filter, declared once.
#[derive(Debug)]
pub struct FilterDef {
    pub kind: FilterKind,
    /// Name on the command line, in scenes and in JSON.
    pub name: &'static str,
    /// Name in reports and charts (`bravais study`).
    pub label: &'static str,
    /// One line of CLI help.
    pub help: &'static str,
    /// The lattices it exists on, each with its GPU function.
    pub on: &'static [OnLattice],
    /// The lattices on which a scene that names no filter gets this one.
    pub default_on: &'static [Lattice],
    /// Approximation order: the error falls as `h^order` (RECONSTRUCTION.md §6).
    pub order: u32,
    /// The indices it reads relative to `⌊u⌋` on every axis and coset ([`footprint`]), on
    /// every lattice but those whose [`OnLattice::footprint`] says otherwise: what a macrocell
    /// must cover for skipping, held to each filter's own evaluations by `footprint::tests`.
    pub footprint: footprint::Footprint,
    /// How the samples bound the field (empty-space skipping).
    pub bound: Bound,
    /// The system solved once for its coefficients (`recon::prefilter`), when it reads
    /// coefficients instead of samples.
    pub prefilter: Option<Prefilter>,
    /// Its own derivative.
    pub derivative: Derivative,
    /// Whether it needs the exact synthetic signal rather than samples (`analytic`).
    pub needs_signal: bool,
}

const fn on(lattice: Lattice, wgsl: &'static str) -> OnLattice {
    OnLattice {
        lattice,
        wgsl: Some(wgsl),
        footprint: None,
    }
}

/// `const fn with_field(self, field) -> Self` for each listed field of [`FilterDef`].
macro_rules! withs {
    ($($with:ident($field:ident: $t:ty);)+) => {
        $(
            #[doc = concat!("The entry with `", stringify!($field), "` set.")]
            pub const fn $with(mut self, $field: $t) -> Self {
                self.$field = $field;
                self
            }
        )+
    };
}

impl FilterDef {
    /// An entry with the most common properties — order 2, reading `⌊u⌋ − 1 … ⌊u⌋ + 2`, convex,
    /// no prefilter,
    /// its own analytic derivative, from samples, no lattice's default — which the `with_`
    /// methods change.
    pub const fn new(
        kind: FilterKind,
        name: &'static str,
        label: &'static str,
        help: &'static str,
        on: &'static [OnLattice],
    ) -> FilterDef {
        FilterDef {
            kind,
            name,
            label,
            help,
            on,
            default_on: &[],
            order: 2,
            footprint: footprint::Footprint::new(-1, 2),
            bound: Bound::Convex,
            prefilter: None,
            derivative: Derivative::Analytic,
            needs_signal: false,
        }
    }
    withs! {
        with_default_on(default_on: &'static [Lattice]);
        with_order(order: u32);
        with_footprint(footprint: footprint::Footprint);
        with_bound(bound: Bound);
        with_derivative(derivative: Derivative);
    }

    /// Its footprint on `lattice`.
    pub fn footprint_on(&self, lattice: Lattice) -> footprint::Footprint {
        self.on
            .iter()
            .find(|o| o.lattice == lattice)
            .and_then(|o| o.footprint)
            .unwrap_or(self.footprint)
    }

    /// The entry of a filter that reads the coefficients of `prefilter`.
    pub const fn with_prefilter(mut self, prefilter: Prefilter) -> Self {
        self.prefilter = Some(prefilter);
        self
    }

    /// The exact signal instead of samples: no samples bound it, nothing to skip.
    pub const fn from_signal(mut self) -> Self {
        self.needs_signal = true;
        self.bound = Bound::None;
        self.footprint = footprint::Footprint::new(0, 0);
        self.order = u32::MAX;
        self
    }
}

/// Every lattice, with no GPU function (the exact signal is evaluated by the shader itself).
const ANY_LATTICE: &[OnLattice] = &[
    OnLattice {
        lattice: Lattice::Cc,
        wgsl: None,
        footprint: None,
    },
    OnLattice {
        lattice: Lattice::Bcc,
        wgsl: None,
        footprint: None,
    },
    OnLattice {
        lattice: Lattice::Fcc,
        wgsl: None,
        footprint: None,
    },
];

/// The filter table. Order is the order of help, error messages, the study and the viewer.
pub const FILTERS: &[FilterDef] = &[
    FilterDef::new(
        FilterKind::Nearest,
        "nearest",
        "nearest",
        "the sample whose Voronoi cell holds the point (any lattice; order 1)",
        &[
            on(Lattice::Cc, "cc_nearest"),
            on(Lattice::Bcc, "bcc_nearest"),
            // the FCC kernel compares the nearest candidates of ⌊u⌋ − 1 … ⌊u⌋ + 1
            on(Lattice::Fcc, "fcc_nearest").reads(-1, 1),
        ],
    )
    .with_order(1)
    .with_footprint(footprint::Footprint::new(0, 1))
    .with_derivative(Derivative::Zero),
    FilterDef::new(
        FilterKind::Trilinear,
        "trilinear",
        "trilinear",
        "CC trilinear (8 samples, order 2)",
        &[on(Lattice::Cc, "cc_trilinear")],
    )
    .with_default_on(&[Lattice::Cc])
    .with_footprint(footprint::Footprint::new(0, 1)),
    // Catmull-Rom's negative weights sum to −1/16 on each side: ⅛ of the spread per axis, and
    // (1 + 1/4)³ − 1 < 1 times the spread in 3D.
    FilterDef::new(
        FilterKind::Tricubic,
        "tricubic",
        "tricubic",
        "CC tricubic Catmull-Rom (64 samples, C1, order 3)",
        &[on(Lattice::Cc, "cc_tricubic")],
    )
    .with_order(3)
    .with_bound(Bound::Overshoot(1.0)),
    // The B-splines' weights are non-negative: their macrocells bound the coefficients.
    FilterDef::new(
        FilterKind::TricubicBSpline,
        "tricubic-bspline",
        "tricubic B-spline",
        "CC prefiltered tricubic B-spline (64 coefficients, C2, order 4)",
        &[on(Lattice::Cc, "cc_tricubic_bspline")],
    )
    .with_order(4)
    .with_prefilter(Prefilter::CubicBSpline),
    FilterDef::new(
        FilterKind::TriquadraticBSpline,
        "triquadratic-bspline",
        "triquadratic B-spline",
        "CC prefiltered triquadratic B-spline (27 coefficients, C1, order 3)",
        &[on(Lattice::Cc, "cc_triquadratic_bspline")],
    )
    .with_order(3)
    // three weights per axis, read as four coefficients from ⌊u⌋ − 1 (a zero weight at one end)
    .with_footprint(footprint::Footprint::new(-1, 3))
    .with_prefilter(Prefilter::QuadraticBSpline),
    FilterDef::new(
        FilterKind::DcSpline,
        "dc-spline",
        "DC-spline",
        "BCC and FCC DC-spline of Domonkos and Csébfalvi (order 2)",
        &[
            on(Lattice::Bcc, "bcc_dc_spline"),
            on(Lattice::Fcc, "fcc_dc_spline"),
        ],
    )
    .with_default_on(&[Lattice::Bcc, Lattice::Fcc])
    .with_footprint(footprint::Footprint::new(-1, 1)),
    FilterDef::new(
        FilterKind::BoxSpline,
        "box-spline",
        "box spline",
        "BCC linear four-direction box spline (4 samples, order 2)",
        &[on(Lattice::Bcc, "bcc_box_spline")],
    )
    .with_footprint(footprint::Footprint::new(-1, 2)),
    // The box splines' weights are non-negative: their macrocells bound the coefficients. The
    // quintic reads half-units ⌊U⌋ − 3 … ⌊U⌋ + 4, coset indices ⌊u⌋ − 2 … ⌊u⌋ + 3 (as its
    // loads fall); the six-direction spline ⌊U⌋ − 1 … ⌊U⌋ + 2, ⌊u⌋ ± 1.
    FilterDef::new(
        FilterKind::QuinticBoxSpline,
        "quintic-box-spline",
        "quintic box spline",
        "BCC prefiltered eight-direction quintic box spline (32 coefficients, C2, order 4)",
        &[on(Lattice::Bcc, "bcc_quintic_box_spline")],
    )
    .with_order(4)
    .with_footprint(footprint::Footprint::new(-2, 3))
    .with_prefilter(Prefilter::BccQuintic),
    FilterDef::new(
        FilterKind::SixDirectionBoxSpline,
        "six-direction-box-spline",
        "six-direction box spline",
        "FCC prefiltered six-direction box spline (16 coefficients, C1, order 3)",
        &[on(Lattice::Fcc, "fcc_six_direction_box_spline")],
    )
    .with_order(3)
    .with_footprint(footprint::Footprint::new(-1, 1))
    .with_prefilter(Prefilter::FccSix),
    FilterDef::new(
        FilterKind::Analytic,
        "analytic",
        "analytic",
        "the exact synthetic signal, the ground truth (synthetic signals only)",
        ANY_LATTICE,
    )
    .from_signal(),
    #[cfg(test)]
    test_filter::DEF,
];

/// Every filter, in table order ([`FILTERS`] lists them in the order of [`FilterKind`]).
const ALL_FILTERS: [FilterKind; FILTERS.len()] = {
    let mut all = [FilterKind::Nearest; FILTERS.len()];
    let mut i = 0;
    while i < FILTERS.len() {
        all[i] = FILTERS[i].kind;
        i += 1;
    }
    all
};

/// Builds the sampler for `filter` and `gradient` on `inputs` and runs `v` with it: the one
/// `match` from a filter to the type that evaluates it.
///
/// The central-difference step is the volume's CC-equivalent spacing. For `analytic`, the
/// `filter` and `precomputed` gradient methods both give the exact gradient of the signal.
///
/// # Panics
/// If `gradient` is `Precomputed` and `inputs.gradients` is `None` (a caller bug).
pub fn dispatch<V: SamplerVisitor>(
    inputs: &Inputs<'_>,
    filter: FilterKind,
    gradient: GradientMethod,
    v: V,
) -> Result<V::Output, ReconError> {
    let vol = inputs.volume;
    build::check(filter, vol.lattice(), inputs.signal.is_some())?;
    let delta = vol.cc_equivalent_spacing() as f32;
    Ok(match (filter, vol.lattice()) {
        (FilterKind::Nearest, _) => {
            with_gradient!(inputs, gradient, delta, v, nearest::Nearest::new)
        }
        (FilterKind::Trilinear, _)
            if gradient == GradientMethod::Precomputed && inputs.records.is_some() =>
        {
            let rec = inputs.records.expect("matched");
            v.visit(&records::RecordTrilinear::new(vol, rec))
        }
        (FilterKind::Trilinear, _) => {
            with_gradient!(inputs, gradient, delta, v, trilinear::Trilinear::new)
        }
        (FilterKind::Tricubic, _) => {
            with_gradient!(inputs, gradient, delta, v, cubic::Tricubic::new)
        }
        (FilterKind::TricubicBSpline, _) => {
            let c = coefficients(inputs, filter);
            with_gradient!(
                erased inputs,
                gradient,
                delta,
                v,
                bspline::TricubicBSpline::new,
                &c
            )
        }
        (FilterKind::TriquadraticBSpline, _) => {
            let c = coefficients(inputs, filter);
            with_gradient!(
                erased inputs,
                gradient,
                delta,
                v,
                bspline::TriquadraticBSpline::new,
                &c
            )
        }
        (FilterKind::DcSpline, Lattice::Bcc) => {
            with_gradient!(inputs, gradient, delta, v, dc_spline::BccDcSpline::new)
        }
        (FilterKind::DcSpline, _) => {
            with_gradient!(inputs, gradient, delta, v, dc_spline::FccDcSpline::new)
        }
        (FilterKind::BoxSpline, _) => {
            with_gradient!(inputs, gradient, delta, v, box_spline::BccBoxSpline::new)
        }
        (FilterKind::QuinticBoxSpline, _) => {
            let c = coefficients(inputs, filter);
            with_gradient!(
                erased inputs,
                gradient,
                delta,
                v,
                box_quintic::BccQuinticBoxSpline::new,
                &c
            )
        }
        (FilterKind::SixDirectionBoxSpline, _) => {
            let c = coefficients(inputs, filter);
            with_gradient!(
                erased inputs,
                gradient,
                delta,
                v,
                box_six::FccSixBoxSpline::new,
                &c
            )
        }
        #[cfg(test)]
        (FilterKind::TestNearest, _) => {
            with_gradient!(inputs, gradient, delta, v, test_filter::TestNearest::new)
        }
        (FilterKind::Analytic, _) => {
            let field = analytic::Analytic(inputs.signal.expect("checked by build::check"));
            match gradient {
                GradientMethod::Central => v.visit(&CentralDifferences { field, delta }),
                _ => v.visit(&FilterGradient(field)),
            }
        }
    })
}

/// The coefficients a prefiltered filter reads: the caller's ([`Inputs::coefficients`]) when
/// it prepared them, else solved here (correct, but once per call: a renderer prepares them
/// once, in its plan).
fn coefficients<'a>(
    inputs: &Inputs<'a>,
    filter: FilterKind,
) -> std::borrow::Cow<'a, crate::volume::Volume> {
    let p = filter.def().prefilter.expect("a prefiltered filter");
    match inputs.coefficients {
        Some(c) => std::borrow::Cow::Borrowed(c),
        // A file of this spline's coefficients (`bravais convert --prefilter`).
        None if build::coefficients_spline(inputs.volume) == Ok(Some(filter)) => {
            std::borrow::Cow::Borrowed(inputs.volume)
        }
        None => {
            std::borrow::Cow::Owned(crate::recon::prefilter::coefficients(inputs.volume, p).volume)
        }
    }
}

impl FilterKind {
    /// Every filter, in table order.
    pub fn all() -> impl Iterator<Item = FilterKind> {
        ALL_FILTERS.into_iter()
    }

    /// The filter's table entry ([`FILTERS`] is in the order of the enum, which a test checks).
    pub fn def(self) -> &'static FilterDef {
        &FILTERS[self as usize]
    }

    /// Command-line name.
    pub fn name(self) -> &'static str {
        self.def().name
    }

    /// Name in reports.
    pub fn label(self) -> &'static str {
        self.def().label
    }

    /// Whether the filter exists on `lattice` (`analytic` needs a synthetic signal as well).
    pub fn supports(self, lattice: Lattice) -> bool {
        self.def().on.iter().any(|o| o.lattice == lattice)
    }

    /// Whether it reconstructs from samples (every filter but the exact signal).
    pub fn from_samples(self) -> bool {
        !self.def().needs_signal
    }

    /// The filters on `lattice` that reconstruct from samples, in table order.
    pub fn on_lattice(lattice: Lattice) -> impl Iterator<Item = FilterKind> {
        FilterKind::all().filter(move |f| f.supports(lattice) && f.from_samples())
    }

    /// The filters available on `lattice`, by name.
    pub fn names_for(lattice: Lattice) -> Vec<&'static str> {
        FilterKind::all()
            .filter(|f| f.supports(lattice))
            .map(|f| f.name())
            .collect()
    }

    /// The filter a scene gets when it names none (trilinear on CC, the DC-spline on BCC and
    /// FCC: [`FilterDef::default_on`]).
    pub fn default_for(lattice: Lattice) -> FilterKind {
        FilterKind::all()
            .find(|f| f.def().default_on.contains(&lattice))
            .expect("every lattice has a default filter")
    }

    /// The most accurate filter that reads the samples themselves (no prefilter) on `lattice`:
    /// the highest order, the first in table order among equals (tricubic on CC, the DC-spline
    /// on BCC and FCC). `bravais convert` resamples with it unless told otherwise; the
    /// prefiltered splines are more accurate on smooth data, but need their coefficients solved
    /// over the whole volume first.
    pub fn most_accurate(lattice: Lattice) -> FilterKind {
        FilterKind::on_lattice(lattice)
            .filter(|f| f.def().prefilter.is_none())
            .fold(None::<FilterKind>, |best, f| match best {
                Some(b) if b.order() >= f.order() => Some(b),
                _ => Some(f),
            })
            .expect("every lattice has a filter")
    }

    /// Approximation order (how fast the error falls with the spacing), for tests and reports.
    pub fn order(self) -> u32 {
        self.def().order
    }
}

impl Named for FilterKind {
    const WHAT: &'static str = "filter";
    fn all() -> &'static [Self] {
        &ALL_FILTERS
    }
    fn name(self) -> &'static str {
        self.def().name
    }
    fn help(self) -> &'static str {
        self.def().help
    }
}
crate::named!(FilterKind);

crate::named_enum! {
    /// How gradients are computed (§5.3); the GPU codes are its discriminants.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
    #[repr(u32)]
    pub enum GradientMethod("gradient method") {
        /// The filter's analytic derivative.
        #[default]
        Filter = "filter" | "analytic" => "the filter's own derivative",
        /// Central differences of the reconstructed field.
        Central = "central" => "central differences of the reconstruction",
        /// Precomputed on the lattice, reconstructed with the filter.
        Precomputed = "precomputed" => "estimated on the lattice once, reconstructed with the filter",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_enum_order_with_unique_names() {
        for (i, d) in FILTERS.iter().enumerate() {
            assert_eq!(d.kind as usize, i, "{} out of order", d.name);
            assert_eq!(d.kind.def().name, d.name);
        }
        let mut names = crate::named::names::<FilterKind>();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), FILTERS.len());
    }

    #[test]
    fn every_lattice_has_one_default_and_a_most_accurate_filter() {
        for l in Lattice::ALL {
            let defaults: Vec<_> = FilterKind::all()
                .filter(|f| f.def().default_on.contains(&l))
                .collect();
            assert_eq!(defaults.len(), 1, "{l}: {defaults:?}");
            assert!(defaults[0].supports(l));
        }
        assert_eq!(FilterKind::default_for(Lattice::Cc), FilterKind::Trilinear);
        assert_eq!(FilterKind::default_for(Lattice::Bcc), FilterKind::DcSpline);
        assert_eq!(FilterKind::most_accurate(Lattice::Cc), FilterKind::Tricubic);
        assert_eq!(
            FilterKind::most_accurate(Lattice::Bcc),
            FilterKind::DcSpline
        );
        assert_eq!(
            FilterKind::most_accurate(Lattice::Fcc),
            FilterKind::DcSpline
        );
    }
}
