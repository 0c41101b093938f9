//! Hostile files (issue 30): no panic, no hang, a memory limit that bounds every decoded byte.
//!
//! `tests/data/hostile/make.py OUTDIR` writes each hostile input from its description (DICOM RLE
//! and JPEG frames that lie, frame counts and pixel-data lengths far past the file, subnormal and
//! f64::MAX samples, Zarr decompression bombs, FIFOs, scenes asking for huge light volumes,
//! terminal control bytes in a value that reaches an error line, ...) and prints the cases as
//! JSON (the script's docstring has the fields). Every case runs the binary once, with a
//! [`TIMEOUT`], its peak resident memory taken from `wait4`'s `ru_maxrss`, and must
//!
//! - end in the expected way: exit 0 (writing the files it names; a converted NRRD reads back
//!   with finite min/max and no NaN sample), or exit 2 with exactly one stderr line starting
//!   `bravais: error: ` and containing the case's needle, or (`clean`) either of the two;
//! - not panic, not be killed by a signal, not time out;
//! - stay within the case's memory limit plus [`SLACK_MIB`];
//! - print no terminal control byte on stderr (below 0x20 other than the newline, 0x7f).
//!
//! All cases run and the failures are reported together in one table, so one run lists all that
//! is wrong. `BRAVAIS_HOSTILE=SUBSTRING` runs only the cases whose name contains it;
//! `--nocapture` prints every case's row (exit code, peak RSS, time, stderr).

#![cfg(target_os = "linux")]

use std::io::Read;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

mod common;
use common::run::BIN;
mod measured;
use measured::{Ran, run_measured};

/// Wall-clock limit of one run; a run past it is killed (SIGKILL) and fails.
const TIMEOUT: Duration = Duration::from_secs(30);

/// Peak RSS allowed above the case's memory limit, in MiB. The limit bounds the volume's
/// samples and whatever is decoded on the way to them; the rest of the process is not bounded
/// by it: the binary's own pages (about 40 MiB file, ~25 MiB resident for a run that loads
/// nothing), the allocator's per-thread arenas and thread stacks, the framebuffer of a small
/// render (a 32x32 or 512x512 frame is at most 4 MiB in f32 RGBA), the PNG encoder, the TOML
/// and JSON parse trees, and a DICOM dataset's element tree. 150 MiB covers these several times
/// over while staying far below what an unbounded decode of these inputs takes (256 MiB to
/// 8 GiB).
const SLACK_MIB: u64 = 150;

struct Case {
    name: String,
    args: Vec<String>,
    expect: String,
    needle: String,
    max_memory: u64,
    env: Vec<(String, String)>,
    creates: Vec<String>,
    nrrd: Option<String>,
}

fn cases(json: &serde_json::Value) -> Vec<Case> {
    let strs = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect()
    };
    json.as_array()
        .expect("make.py prints a JSON list")
        .iter()
        .map(|c| Case {
            name: c["name"].as_str().unwrap().into(),
            args: strs(&c["args"]),
            expect: c["expect"].as_str().unwrap().into(),
            needle: c["needle"].as_str().unwrap().into(),
            max_memory: c["max_memory"].as_u64().unwrap(),
            env: c["env"]
                .as_object()
                .unwrap()
                .iter()
                .map(|(k, v)| (k.clone(), v.as_str().unwrap().to_string()))
                .collect(),
            creates: strs(&c["creates"]),
            nrrd: c["nrrd"].as_str().map(String::from),
        })
        .collect()
}

/// NaN samples in an attached NRRD of floats (raw or gzip); 0 for other types.
fn nrrd_nans(path: &str) -> Result<usize, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .ok_or("no blank line after the header")?;
    let head = String::from_utf8_lossy(&bytes[..end]).into_owned();
    let field = |k: &str| {
        head.lines()
            .find_map(|l| l.strip_prefix(&format!("{k}: ")))
            .map(str::trim)
            .unwrap_or("")
            .to_string()
    };
    let size = match field("type").as_str() {
        "float" => 4,
        "double" => 8,
        _ => return Ok(0),
    };
    let mut data = bytes[end + 2..].to_vec();
    match field("encoding").as_str() {
        "raw" => {}
        "gzip" | "gz" => {
            let mut d = Vec::new();
            flate2::read::GzDecoder::new(&data[..])
                .read_to_end(&mut d)
                .map_err(|e| e.to_string())?;
            data = d;
        }
        e => return Err(format!("encoding {e}")),
    }
    let big = field("endian") == "big";
    let value = |c: &[u8]| -> f64 {
        match (size, big) {
            (4, false) => f32::from_le_bytes(c.try_into().unwrap()) as f64,
            (4, true) => f32::from_be_bytes(c.try_into().unwrap()) as f64,
            (_, false) => f64::from_le_bytes(c.try_into().unwrap()),
            (_, true) => f64::from_be_bytes(c.try_into().unwrap()),
        }
    };
    Ok(data
        .chunks_exact(size)
        .filter(|c| value(c).is_nan())
        .count())
}

/// Everything wrong with a run of `case` (empty: it passed).
fn judge(case: &Case, ran: &Ran, cwd: &Path) -> Vec<String> {
    let mut bad = Vec::new();
    let err = String::from_utf8_lossy(&ran.stderr);
    if let Some(k) = ran.killed {
        bad.push(format!("killed: {k} after {:.1} s", ran.secs));
    } else if let Some(s) = ran.signal {
        bad.push(format!("killed by signal {s}"));
    }
    if err.contains("panicked") {
        bad.push("panicked".into());
    }
    let bound = case.max_memory / 1024 + SLACK_MIB * 1024;
    if ran.rss_kib > bound {
        bad.push(format!(
            "peak RSS {} MiB > limit {} MiB + {SLACK_MIB} MiB",
            ran.rss_kib / 1024,
            case.max_memory >> 20
        ));
    }
    let mut ctl: Vec<u8> = ran
        .stderr
        .iter()
        .copied()
        .filter(|&b| (b < 0x20 && b != b'\n') || b == 0x7f)
        .collect();
    ctl.sort_unstable();
    ctl.dedup();
    if !ctl.is_empty() {
        let list: Vec<String> = ctl.iter().map(|b| format!("{b:#04x}")).collect();
        bad.push(format!("control bytes on stderr: {}", list.join(" ")));
    }
    if ran.killed.is_some() || ran.signal.is_some() {
        return bad;
    }
    let code = ran.code.unwrap();
    let want0 = case.expect == "exit0" || case.expect == "clean";
    let want2 = case.expect == "exit2" || case.expect == "clean";
    if code == 0 && want0 {
        for f in &case.creates {
            if !Path::new(f).is_file() {
                bad.push(format!("exit 0 but {f} was not written"));
            }
        }
        if let Some(nrrd) = case.nrrd.as_deref().filter(|f| Path::new(f).is_file()) {
            let info = Command::new(BIN)
                .args(["info", "--json", nrrd])
                .current_dir(cwd)
                .output()
                .unwrap();
            if !info.status.success() {
                bad.push(format!(
                    "info on the converted NRRD fails: {}",
                    String::from_utf8_lossy(&info.stderr).trim()
                ));
            } else {
                let j: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap_or_default();
                let finite = |k: &str| j[k].as_f64().is_some_and(f64::is_finite);
                if !(finite("min") && finite("max")) {
                    bad.push(format!(
                        "converted NRRD's min/max are {} / {}",
                        j["min"], j["max"]
                    ));
                }
            }
            match nrrd_nans(nrrd) {
                Ok(0) => {}
                Ok(n) => bad.push(format!("converted NRRD holds {n} NaN samples")),
                Err(e) => bad.push(format!("converted NRRD unreadable: {e}")),
            }
        }
    } else if code == 2 && want2 {
        let lines: Vec<&str> = err.trim_end_matches('\n').split('\n').collect();
        if lines.len() != 1 {
            bad.push(format!("{} stderr lines, want one", lines.len()));
        }
        if !lines[0].starts_with("bravais: error: ") {
            bad.push("the line does not start with 'bravais: error: '".into());
        }
        if !err.to_lowercase().contains(&case.needle.to_lowercase()) {
            bad.push(format!("the error does not say '{}'", case.needle));
        }
    } else {
        bad.push(format!("exit {code}, want {}", case.expect));
    }
    bad
}

/// Stderr for a table cell: the first `n` characters, newlines shown as `\n`, control bytes
/// escaped.
fn cell(stderr: &[u8], n: usize) -> String {
    String::from_utf8_lossy(stderr)
        .chars()
        .take(n)
        .flat_map(|c| match c {
            '\n' => "\\n".chars().collect::<Vec<_>>(),
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                format!("\\x{:02x}", c as u32).chars().collect()
            }
            c => vec![c],
        })
        .collect()
}

#[test]
fn hostile_files_end_cleanly_within_time_and_memory() {
    if !common::python_has(
        "hostile",
        "numpy,pydicom,nibabel",
        "pip install numpy pydicom nibabel",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let script = common::run::repo("tests/data/hostile/make.py");
    let listing = common::peer_script(&script, &[dir.path().to_str().unwrap()]);
    let json: serde_json::Value = serde_json::from_slice(&listing).expect("make.py's JSON");
    let only = std::env::var("BRAVAIS_HOSTILE").unwrap_or_default();
    let mut failures = Vec::new();
    let mut ran_count = 0;
    for case in cases(&json) {
        if !case.name.contains(&only) {
            continue;
        }
        ran_count += 1;
        for f in case.creates.iter().chain(&case.nrrd) {
            let _ = std::fs::remove_file(f);
        }
        let ran = run_measured(BIN, &case.args, &case.env, dir.path(), TIMEOUT);
        let bad = judge(&case, &ran, dir.path());
        let code = match (ran.killed, ran.code, ran.signal) {
            (Some(k), _, _) => k.to_string(),
            (None, Some(c), _) => c.to_string(),
            (None, None, s) => format!("signal {}", s.unwrap_or(0)),
        };
        let row = format!(
            "{:<40} {:<6} {:>13} {:>6} MiB {:>6.2} s  {}\n    stderr: {}",
            case.name,
            case.expect,
            code,
            ran.rss_kib / 1024,
            ran.secs,
            if bad.is_empty() {
                "ok".into()
            } else {
                bad.join("; ")
            },
            cell(&ran.stderr, 300)
        );
        println!("{row}");
        if !bad.is_empty() {
            failures.push(row);
        }
    }
    assert!(ran_count > 0, "no case matches BRAVAIS_HOSTILE={only}");
    assert!(
        failures.is_empty(),
        "{} of {ran_count} hostile cases fail (case, expected, exit, peak RSS, time, what is wrong):\n{}",
        failures.len(),
        failures.join("\n")
    );
}
