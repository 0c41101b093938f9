//! Malformed files for this reader (filled in with the reader).
