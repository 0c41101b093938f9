//! Ctrl-C during `render` or `convert` leaves no partial output: the command is interrupted
//! (SIGINT) while its output is being written, as soon as the temporary file appears, and must
//! exit with 130 and leave the output folder empty (`src/atomic.rs`).

#![cfg(unix)]

use std::path::Path;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

mod common;
use common::run::command;

/// Waits until `dir` holds a file, then sends SIGINT to `child`; returns whether a file was
/// seen before the child ended on its own.
fn interrupt_when_writing(child: &mut Child, dir: &Path) -> bool {
    let start = Instant::now();
    loop {
        if let Ok(Some(_)) = child.try_wait() {
            return false;
        }
        let any = std::fs::read_dir(dir).unwrap().next().is_some();
        if any {
            let ok = Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status()
                .unwrap();
            assert!(ok.success());
            return true;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no output appeared"
        );
        std::thread::sleep(Duration::from_micros(500));
    }
}

fn check(mut child: Child, out: &Path, what: &str) {
    let seen = interrupt_when_writing(&mut child, out);
    let status = child.wait().unwrap();
    assert!(
        seen,
        "{what}: finished before it could be interrupted; make the case larger"
    );
    assert_eq!(status.code(), Some(130), "{what}: exit status {status:?}");
    let left: Vec<_> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{what}: left behind {left:?}");
}

#[test]
fn ctrl_c_during_convert_leaves_nothing() {
    let input = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    // 256³ u8, detached gzip output: the data file takes a while to compress.
    let n = 256usize;
    let bytes: Vec<u8> = (0..n * n * n)
        .map(|i| ((i % n) ^ (i / n % n) ^ (i / (n * n))) as u8)
        .collect();
    let raw = input.path().join("in.raw");
    std::fs::write(&raw, bytes).unwrap();
    let child = command()
        .arg("convert")
        .arg(&raw)
        .arg(out.path().join("out.nhdr"))
        .args([
            "--dims",
            "256,256,256",
            "--type",
            "u8",
            "--lattice",
            "cc",
            "--ratio",
            "1",
        ])
        .args(["--filter", "nearest", "--gzip", "--output-type", "f64"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    check(child, out.path(), "convert");
}

#[test]
fn ctrl_c_during_render_leaves_nothing() {
    let out = tempfile::tempdir().unwrap();
    // A large, cheap frame: the PNG takes a while to encode after the render.
    let child = command()
        .args([
            "render",
            "--signal",
            "sphere",
            "--samples",
            "4096",
            "--mode",
            "mip",
        ])
        .args(["--size", "8192x8192", "--step", "4", "-o"])
        .arg(out.path().join("big.png"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    check(child, out.path(), "render");
}
