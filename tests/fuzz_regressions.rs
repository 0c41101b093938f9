//! Every input the fuzz targets in `fuzz/` ever crashed on, kept under
//! `tests/data/fuzz/TARGET/` and run through the same harness (`bravais::harness::run`, which
//! panics where bravais breaks a promise about bad input). docs/STABILITY.md has the record of
//! what each one found and how it was fixed.

use bravais::harness::{MAX_BYTES, Target, run};

/// Resident memory allowed past the harness's limit ([`MAX_BYTES`]): the test process itself
/// and the small renders (the same slack as tests/hostile.rs). libFuzzer flags an input whose
/// allocations pass its RSS limit (an out-of-memory artifact); here the process's peak resident
/// memory is read after each input instead, so such an input fails this test if the reader
/// ever allocates what a file claims again (they reached 1.2 to 4.2 GB).
const SLACK: u64 = 150 << 20;

/// This process's peak resident memory so far (`VmHWM`), in bytes; `None` where /proc has none.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib << 10)
}

#[test]
fn every_crash_input_now_passes() {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzz"));
    let mut count = 0;
    for t in Target::ALL {
        let dir = root.join(t.name());
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
        files.sort();
        for f in files {
            let data = std::fs::read(&f).unwrap();
            if let Err(e) = std::panic::catch_unwind(|| run(t, &data)) {
                let msg = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                panic!("{}: {msg}", f.display());
            }
            if let Some(peak) = peak_rss() {
                assert!(
                    peak <= MAX_BYTES + SLACK,
                    "{}: peak resident memory {} MiB, past the limit {} MiB + {} MiB",
                    f.display(),
                    peak >> 20,
                    MAX_BYTES >> 20,
                    SLACK >> 20
                );
            }
            count += 1;
        }
    }
    assert!(count > 0, "no regression inputs under {}", root.display());
}

/// The seed corpus of every target (`fuzz/seeds/`, valid files of each format): each must pass
/// the harness too, and every reader's seeds must load (so the fuzzers start from files that
/// reach the decoders, not just the header checks).
#[test]
fn every_seed_passes() {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz/seeds"));
    for t in Target::ALL {
        let dir = root.join(t.name());
        let files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        assert!(!files.is_empty(), "{}: no seeds", dir.display());
        for f in files {
            let data = std::fs::read(&f).unwrap();
            run(t, &data);
        }
    }
}
