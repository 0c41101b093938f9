//! Fuzz target: `bravais::harness::run(Target::Dicom, data)` (see src/harness.rs for the file
//! layout and what is checked). Run: `cargo +nightly fuzz run dicom` in this folder's parent.
#![no_main]

use bravais::harness::{Target, run};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| run(Target::Dicom, data));
