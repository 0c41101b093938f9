//! NRRD writer (in progress, issue 7).
