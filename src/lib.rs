//! bravais: a volume raycaster for the Cartesian (CC), body-centred (BCC) and face-centred (FCC)
//! cubic lattices.

pub mod lattice;
pub mod recon;
pub mod render;
pub mod volume;
