//! What must be computed from a volume with a filter before rendering or writing it: the layer
//! between the samples (`volume`) and the filters (`recon`) on one side and the renderer on the
//! other.
//!
//! * [`gradients`]: gradients estimated on the lattice itself (`gradient = "precomputed"`);
//! * [`macrocell`]: per-cell value ranges that bound every filter, for empty-space skipping;
//! * [`resample`]: a volume reconstructed with a filter at the points of another lattice
//!   (`bravais convert`), with an optional Gaussian prefilter and the round-trip error.

pub mod gradients;
pub mod macrocell;
pub mod resample;
