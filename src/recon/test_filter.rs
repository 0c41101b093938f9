//! A filter that exists only in the library's tests, declared by the recipe of
//! docs/ARCHITECTURE.md ("Adding a filter"): this file (the field), one [`FilterDef`] in the
//! table and one arm in [`dispatch`](super::dispatch). The tests below then find it in the CLI
//! help, the scene parser, and the SIMD-vs-scalar matrix, none of which were edited for it.
//!
//! It is CC nearest neighbour written the plain way, `f(p) = F(round((p − o)/h))`, with the
//! lane-by-lane 8-wide default of [`Field`], and no GPU function.

use glam::Vec3;

use super::grid::Grid;
use super::{Derivative, Field, FilterDef, FilterKind, OnLattice};
use crate::lattice::Lattice;
use crate::volume::Volume;

/// The table entry.
pub const DEF: FilterDef = FilterDef::new(
    FilterKind::TestNearest,
    "test-nearest",
    "test nearest",
    "CC nearest neighbour, for the library's own tests",
    &[OnLattice {
        lattice: Lattice::Cc,
        wgsl: None,
        footprint: None,
    }],
)
.with_order(1)
.with_footprint(super::footprint::Footprint::new(0, 1))
.with_derivative(Derivative::Zero);

/// CC nearest neighbour.
pub struct TestNearest<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> TestNearest<'a> {
    pub fn new(vol: &'a Volume) -> Self {
        TestNearest {
            vol,
            grid: Grid::of(vol),
        }
    }
}

impl Field for TestNearest<'_> {
    fn value(&self, p: Vec3) -> f32 {
        let u = self.grid.to_index(p).round();
        self.vol.at(0, u.x as i64, u.y as i64, u.z as i64)
    }
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        (self.value(p), Vec3::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::*;
    use crate::recon::build::Inputs;
    use crate::recon::conformance::PacketsMatchScalar;
    use crate::recon::{GradientMethod, dispatch};
    use crate::scene::Scene;
    use crate::volume::Layout;
    use crate::volume::synth::{Signal, sample_box};

    #[test]
    fn the_cli_help_lists_it() {
        let mut cli = crate::cmd::Cli::command();
        let render = cli.find_subcommand_mut("render").expect("a render command");
        let help = render.render_long_help().to_string();
        assert!(help.contains("test-nearest"), "{help}");
        assert!(help.contains(DEF.help), "{help}");
    }

    #[test]
    fn scenes_name_it_and_render_it() {
        let scene = Scene::parse(
            "[volume]\nsignal = \"ml\"\nlattice = \"cc\"\nsamples = 4000\n\
             [render]\nfilter = \"test-nearest\"\nsize = [8, 8]\n",
        )
        .unwrap();
        let plan = scene.plan().unwrap();
        assert_eq!(plan.filter(), FilterKind::TestNearest);
        let frame = crate::pipeline::render_plan(&plan);
        assert!(frame.stats.samples > 0);
        // Not on BCC: the table says CC only, and the error lists what BCC has.
        let bcc = Scene::parse(
            "[volume]\nsignal = \"ml\"\nlattice = \"bcc\"\nsamples = 4000\n\
             [render]\nfilter = \"test-nearest\"\n",
        )
        .unwrap();
        let e = bcc.plan().err().expect("not on BCC").to_string();
        assert!(e.contains("test-nearest"), "{e}");
        for f in FilterKind::names_for(Lattice::Bcc) {
            assert!(e.contains(f), "{e} should offer {f}");
        }
        // The GPU twin has no function for it, and says so.
        let g = crate::gpu::codes::filter_code(FilterKind::TestNearest, Lattice::Cc);
        assert!(g.unwrap_err().to_string().contains("no GPU twin"));
    }

    #[test]
    fn the_simd_matrix_checks_it() {
        let vol = sample_box(
            Signal::ML,
            Lattice::Cc,
            0.1,
            [-1.0; 3],
            [9, 8, 7],
            Layout::Separate,
        )
        .unwrap();
        let pts: Vec<Vec3> = (0..256)
            .map(|i| {
                let t = i as f32 * 0.618_034;
                Vec3::new(t.fract(), (t * 1.7).fract(), (t * 2.3).fract()) * 0.8 - 0.9
            })
            .collect();
        let inputs = Inputs {
            volume: &vol,
            signal: None,
            gradients: None,
            records: None,
            coefficients: None,
        };
        // The loop of tests/simd.rs: every filter of the table on the lattice.
        let checked: Vec<FilterKind> = FilterKind::on_lattice(Lattice::Cc)
            .inspect(|&f| {
                let check = PacketsMatchScalar {
                    points: &pts,
                    what: f.to_string(),
                    gradients: true,
                    gradient_factor: 1.0,
                };
                dispatch(&inputs, f, GradientMethod::Filter, check)
                    .unwrap()
                    .unwrap();
            })
            .collect();
        assert!(checked.contains(&FilterKind::TestNearest), "{checked:?}");
    }
}
