//! Ctrl-C during `render` or `convert` leaves no partial output: the command is interrupted
//! (SIGINT) while its output is being written, as soon as the temporary file appears, and must
//! exit with 130 and leave the output folder empty (`src/atomic.rs`). A detached NRRD written
//! over an older pair is interrupted at three moments of writing and must leave one whole pair,
//! old or new (Linux: the signal is sent with `libc::kill`, at once).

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

/// When `convert` is interrupted over an older `out.nhdr` / `out.raw` pair.
#[cfg(target_os = "linux")]
#[derive(Clone, Copy, Debug)]
enum Moment {
    /// as soon as a file other than the old pair appears in the folder (a temporary file)
    FirstNewFile,
    /// as soon as `out.raw` is no longer the old data file (replaced, resized or removed)
    DataReplaced,
    /// as soon as `out.nhdr` is no longer the old header
    HeaderReplaced,
}

/// `(inode, length)` of `path`, `None` when it is absent.
#[cfg(target_os = "linux")]
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.ino(), m.len()))
}

/// The header's `data file`, `sizes` and sample size, read back; then whether that data file
/// exists beside it with exactly the bytes they make. `Err` says what is inconsistent.
#[cfg(target_os = "linux")]
fn detached_pair_consistent(header: &Path) -> Result<String, String> {
    let text = std::fs::read_to_string(header).map_err(|e| format!("header unreadable: {e}"))?;
    let field = |k: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{k}: ")))
            .map(|v| v.trim().to_string())
            .ok_or(format!("header without '{k}': {text:?}"))
    };
    let data = field("data file").or_else(|_| field("datafile"))?;
    if field("encoding")? != "raw" {
        return Err(format!("encoding is not raw: {text:?}"));
    }
    let elem = match field("type")?.as_str() {
        "uchar" | "uint8" | "unsigned char" | "signed char" | "int8" => 1,
        "short" | "ushort" | "int16" | "uint16" => 2,
        "float" | "int" | "uint" | "int32" | "uint32" => 4,
        "double" | "int64" | "uint64" => 8,
        t => return Err(format!("type {t}")),
    };
    let samples: u64 = field("sizes")?
        .split_whitespace()
        .map(|s| s.parse::<u64>().map_err(|e| format!("sizes: {e}")))
        .product::<Result<u64, _>>()?;
    let path = header.parent().unwrap().join(&data);
    let len = std::fs::metadata(&path)
        .map_err(|e| format!("its data file {data} is missing ({e})"))?
        .len();
    if len != samples * elem {
        return Err(format!(
            "its data file {data} has {len} bytes, the header needs {}",
            samples * elem
        ));
    }
    Ok(format!("{samples} samples in {data}"))
}

/// A detached NRRD (`out.nhdr` + `out.raw`) that already exists is replaced whole or not at
/// all: `convert IN out.nhdr` interrupted with SIGINT at three moments of writing must leave
/// either the old pair or the new one, the header's data file present with the header's size,
/// and nothing else in the folder; never an old header over new data, a header without its
/// data, or a part of either. Which moments occur depends on how the output is written (a
/// moment that never comes is reported, not failed; at least one must come).
#[cfg(target_os = "linux")]
#[test]
fn ctrl_c_during_convert_over_an_older_detached_pair_leaves_one_whole_pair() {
    let input = tempfile::tempdir().unwrap();
    let n = 256usize;
    let bytes: Vec<u8> = (0..n * n * n)
        .map(|i| ((i % n) ^ (i / n % n) ^ (i / (n * n))) as u8)
        .collect();
    let raw = input.path().join("in.raw");
    std::fs::write(&raw, bytes).unwrap();
    let mut came = 0;
    let mut problems = Vec::new();
    for moment in [
        Moment::FirstNewFile,
        Moment::DataReplaced,
        Moment::HeaderReplaced,
    ] {
        let out = tempfile::tempdir().unwrap();
        let header = out.path().join("out.nhdr");
        let data = out.path().join("out.raw");
        std::fs::write(
            &header,
            "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\ndata file: out.raw\n",
        )
        .unwrap();
        std::fs::write(&data, [7u8; 24]).unwrap();
        detached_pair_consistent(&header).expect("the old pair is whole");
        let (old_header, old_data) = (identity(&header), identity(&data));
        // 256³ u8 resampled to 128 MiB of f64 samples, written uncompressed: long enough to
        // catch it in the middle.
        let mut child = command()
            .arg("convert")
            .arg(&raw)
            .arg(&header)
            .args(["--dims", "256,256,256", "--type", "u8", "--lattice", "cc"])
            .args([
                "--ratio",
                "1",
                "--filter",
                "nearest",
                "--output-type",
                "f64",
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let mut sent = false;
        while child.try_wait().unwrap().is_none() {
            let now = match moment {
                Moment::FirstNewFile => std::fs::read_dir(out.path())
                    .unwrap()
                    .flatten()
                    .any(|e| e.file_name() != "out.nhdr" && e.file_name() != "out.raw"),
                Moment::DataReplaced => identity(&data) != old_data,
                Moment::HeaderReplaced => identity(&header) != old_header,
            };
            if now {
                // SAFETY: kill(2) on our own live child.
                unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
                sent = true;
                break;
            }
            assert!(start.elapsed() < Duration::from_secs(300), "convert hangs");
            std::thread::sleep(Duration::from_micros(200));
        }
        let status = child.wait().unwrap();
        came += sent as usize;
        if !sent {
            println!("{moment:?}: convert ended before that moment came");
        }
        if !(status.code() == Some(130) || status.success()) {
            problems.push(format!("{moment:?}: exit status {status:?}"));
        }
        let left: Vec<String> = std::fs::read_dir(out.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|f| f != "out.nhdr" && f != "out.raw")
            .collect();
        if !left.is_empty() {
            problems.push(format!("{moment:?}: left behind {left:?}"));
        }
        match detached_pair_consistent(&header) {
            Ok(what) => println!("{moment:?} (signal sent: {sent}, {status}): whole, {what}"),
            Err(e) => problems.push(format!(
                "{moment:?} (signal sent: {sent}, {status}): out.nhdr is not whole: {e}"
            )),
        }
    }
    assert!(
        came > 0,
        "convert finished before every moment; make the case larger"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
