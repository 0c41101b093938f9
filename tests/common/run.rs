//! Running the `bravais` binary as a user does, and reading what it left: stdout, JSON, PNGs,
//! and the clean failure every bad input must end in (exit code 2, one line on stderr).

use std::path::Path;
use std::process::{Command, Output};

/// The `bravais` binary Cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_bravais");

/// A command for the binary, for tests that need more than [`bravais`] (spawning, stdio, a pty).
pub fn command() -> Command {
    Command::new(BIN)
}

/// Runs `bravais ARGS…` to completion, stdout and stderr captured.
pub fn bravais(args: &[&str]) -> Output {
    bravais_env(args, &[])
}

/// [`bravais`] with extra environment variables.
pub fn bravais_env(args: &[&str], envs: &[(&str, &str)]) -> Output {
    command()
        .args(args)
        .envs(envs.iter().copied())
        .output()
        .expect("run bravais")
}

/// A path inside the checkout, as an argument.
pub fn repo(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// A path as an argument (test paths are UTF-8).
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// What the run printed on stdout, which must be UTF-8.
pub fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).expect("stdout is UTF-8")
}

/// Stdout of a run that must have succeeded.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "bravais failed ({:?}): {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    stdout(out)
}

/// `text`, which must be one JSON value (surrounding whitespace aside).
pub fn parse_json(text: &str) -> serde_json::Value {
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: not one JSON value: {text}"))
}

/// The JSON object a successful `--json` run printed.
pub fn json(out: &Output) -> serde_json::Value {
    parse_json(&ok(out))
}

/// Width and height of the PNG at `path`.
pub fn png_size(path: &Path) -> (u32, u32) {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let r = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    (r.info().width, r.info().height)
}

/// Stderr of a run refused the way bravais refuses bad input: exit code 2, no panic, nothing on
/// stdout. `what` names the run in the assertion messages.
pub fn refused(out: &Output, what: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{what}: exit status; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{what}: panicked: {err}");
    assert!(out.stdout.is_empty(), "{what}: printed on stdout");
    err
}

/// The one stderr line of a [`refused`] run (exactly one line).
pub fn error_line(out: &Output, what: &str) -> String {
    let err = refused(out, what);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{what}: want one error line, got: {err}");
    lines[0].to_string()
}

/// An [`error_line`] about a file: `bravais: error: ` and the path `names`, then a message
/// containing `needle` (case-insensitive).
pub fn file_error(out: &Output, what: &str, names: &Path, needle: &str) {
    let line = error_line(out, what);
    assert!(
        line.starts_with(&format!("bravais: error: {}", names.display())),
        "{what}: the message must start with the file name {}: {line}",
        names.display()
    );
    assert!(
        line.to_lowercase().contains(&needle.to_lowercase()),
        "{what}: the message must say '{needle}': {line}"
    );
}

/// Writes an attached raw `uint8` NRRD of `sizes` (x fastest; a 4th size is frames) to `path`,
/// sample `(x, y, z, frame)` being `f(x, y, z, frame)`.
pub fn write_u8_nrrd(path: &Path, sizes: &[i32], f: impl Fn(i32, i32, i32, i32) -> u8) {
    let list: Vec<String> = sizes.iter().map(i32::to_string).collect();
    let mut bytes = format!(
        "NRRD0004\ntype: uint8\ndimension: {}\nsizes: {}\nencoding: raw\n\n",
        sizes.len(),
        list.join(" ")
    )
    .into_bytes();
    let frames = sizes.get(3).copied().unwrap_or(1);
    for t in 0..frames {
        for z in 0..sizes[2] {
            for y in 0..sizes[1] {
                for x in 0..sizes[0] {
                    bytes.push(f(x, y, z, t));
                }
            }
        }
    }
    std::fs::write(path, bytes).unwrap();
}
