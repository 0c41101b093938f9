//! Gradients precomputed on the lattice. Being written.
