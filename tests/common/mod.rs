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

/// Whether `python3` imports `modules` (a comma-separated list); otherwise skips `test` with
/// `hint` (the pip command), or fails under `CI=true` ([`available`]).
pub fn python_has(test: &str, modules: &str, hint: &str) -> bool {
    let ok = std::process::Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    available(
        test,
        ok,
        &format!("python3 with {modules} is not available ({hint})"),
    )
}

/// Runs the peer script `script` (a path) with `args` and returns its stdout; a failure panics
/// with the script's stderr.
pub fn peer_script(script: &str, args: &[&str]) -> Vec<u8> {
    let out = std::process::Command::new("python3")
        .arg(script)
        .args(args)
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "{script} {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}
