//! bravais: a volume raycaster for the Cartesian (CC), body-centred (BCC) and face-centred (FCC)
//! cubic lattices.
//!
//! The pipeline, one module per stage:
//!
//! ```text
//! volume file / synthetic signal      volume::{io, synth}
//!    -> Volume     lattice geometry, separate or interleaved storage, value range   (volume)
//!    -> prepare    lattice gradients, macrocell ranges, resampling                  (prepare)
//!    -> Sampler    reconstruction filter (the table) + gradient method              (recon)
//!    -> render     camera rays, box clip, march, integrate, effects, tiles, film    (render)
//!    -> PNG, terminal frame, comparison
//! ```
//!
//! Every named concept (lattice, filter, mode, effect, …) is declared once as a table
//! ([`named`], [`recon::FILTERS`]) that the command line, the scene parser, the GPU codes, the
//! study and the test matrices read; docs/ARCHITECTURE.md has the module map and the recipes.
//!
//! A [`scene::Scene`] (TOML) compiles to a [`scene::Plan`] that names only the effects the scene
//! needs; [`pipeline::render_plan`] runs it. [`accuracy::measure`] compares a filter with the
//! exact signal; [`gpu::Gpu`] renders the same plan with the WGSL twin, and [`compare`] measures
//! how far one PNG is from another. [`scene::overrides::Overrides`] merges command-line options over a
//! scene, [`render_job::RenderJob`] renders it on the CPU, the GPU or both and writes the images,
//! and [`cmd`] is the `bravais` command line (one module per command).

pub mod accuracy;
pub mod atomic;
pub mod cmd;
pub mod compare;
pub mod convert;
pub mod gpu;
#[doc(hidden)]
pub mod harness;
pub mod lattice;
pub mod message;
pub mod named;
pub mod pipeline;
pub mod prepare;
pub mod profile;
pub mod recon;
pub mod render;
pub mod render_job;
pub mod scene;
pub mod study;
#[cfg(test)]
mod test_rng;
pub mod tui;
pub mod volume;
