//! Shared by the integration tests: running the binary and reading its output ([`run`]), the one
//! seeded random generator ([`rng`]), and what to do when a prerequisite (the shared test data, a
//! peer tool, a GPU) is absent. A fresh clone has no `../shared`, so such tests skip with a
//! message; under `CI=true` they fail instead, since CI must have everything.

#![allow(dead_code)] // each test crate uses its own subset

pub mod rng;
pub mod run;

use std::path::PathBuf;

/// Returns `true` when `ok`; otherwise prints why `test` is skipped and returns `false`, or
/// panics under `CI=true`.
pub fn available(test: &str, ok: bool, why: &str) -> bool {
    if ok {
        return true;
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{test}: {why}, and CI=true requires it");
    }
    println!("{test}: skipped, {why}");
    false
}

/// `../shared/data` beside the checkout, when present (see [`available`]).
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    available(test, dir.is_dir(), &format!("{} is absent", dir.display())).then_some(dir)
}

/// The GPU twin's device, opened once per test binary, when there is one (see [`available`]:
/// without an adapter the test skips, or fails under `CI=true`).
pub fn gpu(test: &str) -> Option<&'static bravais::gpu::Gpu> {
    use std::sync::OnceLock;
    static GPU: OnceLock<Result<bravais::gpu::Gpu, String>> = OnceLock::new();
    let g = GPU.get_or_init(|| bravais::gpu::Gpu::new().map_err(|e| e.to_string()));
    let why = g.as_ref().err().cloned().unwrap_or_default();
    available(test, g.is_ok(), &why)
        .then(|| g.as_ref().ok())
        .flatten()
}
