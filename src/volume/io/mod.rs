//! Readers for volume files (NRRD, NIfTI-1). Being written.
