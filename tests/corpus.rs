//! The generated malformed-input corpus: `tests/data/corpus/` holds about 2000 inputs for every
//! reader (NRRD, NIfTI, VTK, MetaImage, .dat, npy/npz, raw, DICOM files and folders, Zarr stores)
//! and for scenes, mutants of valid files (`make.py` there wrote them: truncations, hostile field
//! values, flipped bytes, wrong magic, decompression bombs). `expected.tsv` says how each run
//! must end; `make.py --record BIN` wrote it from a run of the binary, recording every run that
//! was wrong then (panic, signal, time-out, memory, a message of several lines or not naming
//! the file, a non-finite value range) as `exit2` with a comment saying how it failed (`failed before the issue-30 fixes: ...`).
//!
//! Every row runs `info --json FILE` or `render FILE --size 8x8` (then the row's own arguments)
//! under `--max-memory 64M`, a 30 s time-out and a peak-RSS bound, and must
//!
//! - `exit0`: exit 0; `info`'s value range finite; `render` writes its PNG;
//! - `exit2`: exit 2 with exactly one stderr line that starts with `bravais: error: ` and names
//!   the file (or the folder of a multi-file input: the `names` column; a header's message may
//!   name its data file first, as long as it names the header too);
//! - never panic, be killed, time out or pass 64 MiB + [`SLACK_MIB`] of resident memory.
//!
//! All rows run (a few at a time) and every failure is reported in one table at the end.
//! `BRAVAIS_CORPUS=SUBSTRING` runs only the rows whose file contains it.

#![cfg(target_os = "linux")]

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Duration;

mod common;
use common::run::BIN;
mod measured;
use measured::run_measured;

const TIMEOUT: Duration = Duration::from_secs(30);
const LIMIT: &str = "64M";
const LIMIT_MIB: u64 = 64;
/// Resident memory allowed past the limit: the process itself, not its samples (the same bound
/// and reasons as tests/hostile.rs).
const SLACK_MIB: u64 = 150;

/// Inputs that are empty folders: git keeps no empty folder, so a clone lacks them and
/// [`corpus`] makes them.
const EMPTY_FOLDERS: [&str; 1] = ["dicom/folder--empty"];

fn corpus() -> PathBuf {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/corpus"));
    for f in EMPTY_FOLDERS {
        std::fs::create_dir_all(root.join(f)).expect("an empty corpus folder");
    }
    root
}

struct Row {
    file: String,
    command: String,
    extra: Vec<String>,
    expected: String,
    names: String,
    comment: String,
}

fn manifest() -> Vec<Row> {
    let text = std::fs::read_to_string(corpus().join("expected.tsv")).expect("expected.tsv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert!(f.len() >= 4, "expected.tsv: short row {l:?}");
            let mut words = f[1].split_whitespace().map(String::from);
            Row {
                file: f[0].into(),
                command: words.next().expect("a command"),
                extra: words.collect(),
                expected: f[2].into(),
                names: f[3].into(),
                comment: f.get(4).copied().unwrap_or("").into(),
            }
        })
        .collect()
}

#[test]
fn every_corpus_input_has_a_row_and_every_row_an_input() {
    let rows = manifest();
    assert!(
        rows.len() >= 500,
        "expected.tsv has {} rows; the corpus must hold at least 500 inputs",
        rows.len()
    );
    for r in &rows {
        assert!(
            corpus().join(&r.file).exists(),
            "expected.tsv names {} which is absent (rerun make.py)",
            r.file
        );
        assert!(
            ["info", "render"].contains(&r.command.as_str())
                && ["exit0", "exit2"].contains(&r.expected.as_str()),
            "expected.tsv: bad row for {}: {} {}",
            r.file,
            r.command,
            r.expected
        );
    }
    let mut missing = Vec::new();
    let mut inputs = 0;
    for fmt in std::fs::read_dir(corpus()).unwrap().flatten() {
        if !fmt.path().is_dir() {
            continue;
        }
        for e in std::fs::read_dir(fmt.path()).unwrap().flatten() {
            let rel = format!(
                "{}/{}",
                fmt.file_name().to_string_lossy(),
                e.file_name().to_string_lossy()
            );
            inputs += 1;
            if !rows
                .iter()
                .any(|r| r.file == rel || r.file.starts_with(&format!("{rel}/")))
            {
                missing.push(rel);
            }
        }
    }
    assert!(missing.is_empty(), "inputs without a row: {missing:?}");
    assert!(inputs >= 500, "{inputs} inputs; want at least 500");
}

/// What is wrong with one row's run (empty: nothing).
fn check(row: &Row) -> (Vec<String>, String) {
    let path = corpus().join(&row.file);
    let out = tempfile::tempdir().unwrap();
    let png = out.path().join("out.png");
    let p = path.to_str().unwrap().to_string();
    let mut args: Vec<String> = match row.command.as_str() {
        "info" => vec!["info".into(), "--json".into(), p],
        _ => vec![
            "render".into(),
            p,
            "--size".into(),
            "8x8".into(),
            "-o".into(),
            png.to_str().unwrap().into(),
        ],
    };
    args.extend(row.extra.iter().cloned());
    args.extend(["--max-memory".to_string(), LIMIT.to_string()]);
    let env = [("BRAVAIS_MAX_MEMORY".to_string(), LIMIT.to_string())];
    let ran = run_measured(BIN, &args, &env, out.path(), TIMEOUT);
    let err = String::from_utf8_lossy(&ran.stderr).into_owned();
    let mut bad = Vec::new();
    if let Some(k) = ran.killed {
        bad.push(format!("killed: {k}"));
    } else if let Some(s) = ran.signal {
        bad.push(format!("killed by signal {s}"));
    }
    if err.contains("panicked") {
        bad.push("panicked".into());
    }
    if ran.rss_kib > (LIMIT_MIB + SLACK_MIB) << 10 {
        bad.push(format!("peak RSS {} MiB", ran.rss_kib >> 10));
    }
    match (ran.code, row.expected.as_str()) {
        (None, _) => {}
        (Some(0), "exit0") => {
            if row.command == "info" {
                let j: serde_json::Value = serde_json::from_slice(&ran.stdout).unwrap_or_default();
                let finite = |k: &str| j[k].as_f64().is_some_and(f64::is_finite);
                // A folder of several DICOM series lists them and loads no volume.
                let listing =
                    j.get("min").is_none() && j["series"].as_array().is_some_and(|s| !s.is_empty());
                if !(listing || (finite("min") && finite("max"))) {
                    bad.push(format!("value range {} .. {}", j["min"], j["max"]));
                }
            } else if !png.is_file() {
                bad.push("exit 0 without the PNG".into());
            }
        }
        (Some(2), "exit2") => {
            let lines: Vec<&str> = err.trim_end_matches('\n').split('\n').collect();
            if lines.len() != 1 {
                bad.push(format!("{} stderr lines", lines.len()));
            }
            let names = corpus().join(&row.names);
            if !lines[0].starts_with("bravais: error: ") {
                bad.push("the line does not start with 'bravais: error: '".into());
            }
            if !lines[0].contains(names.to_str().unwrap()) {
                bad.push(format!("the line does not name {}", names.display()));
            }
        }
        (Some(c), want) => bad.push(format!("exit {c}, want {want}")),
    }
    let first = err.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    (bad, first.chars().take(200).collect())
}

#[test]
fn corpus_inputs_end_as_recorded() {
    let only = std::env::var("BRAVAIS_CORPUS").unwrap_or_default();
    let rows: Vec<Row> = manifest()
        .into_iter()
        .filter(|r| r.file.contains(&only))
        .collect();
    assert!(!rows.is_empty(), "no row matches BRAVAIS_CORPUS={only}");
    let next = Mutex::new(0usize);
    let failures = Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let i = {
                        let mut n = next.lock().unwrap();
                        *n += 1;
                        *n - 1
                    };
                    let Some(row) = rows.get(i) else { break };
                    let (bad, first) = check(row);
                    if !bad.is_empty() {
                        failures.lock().unwrap().push(format!(
                            "{} | {} | want {} | {} | {}{}",
                            row.file,
                            row.command,
                            row.expected,
                            bad.join("; "),
                            first,
                            if row.comment.is_empty() {
                                String::new()
                            } else {
                                format!(" | {}", row.comment)
                            }
                        ));
                    }
                }
            });
        }
    });
    let mut failures = failures.into_inner().unwrap();
    failures.sort();
    assert!(
        failures.is_empty(),
        "{} of {} corpus runs fail (file | command | expected | what is wrong | stderr | recorded comment):\n{}",
        failures.len(),
        rows.len(),
        failures.join("\n")
    );
}
