//! Frame costs that two runs agree on: instructions and simulated cache misses per
//! reconstructed sample, counted by valgrind's callgrind on a reduced frame.
//!
//! Timings on a shared VM move with its phases; instruction counts and the misses of a fixed,
//! simulated cache do not. For each lattice, the study runs itself under callgrind
//! (`bravais study --counted-frames SIGNAL:LATTICE:COUNT:SIZE`, hidden), which renders every
//! method of the lattice, iso and then DVR, at `SIZE`×`SIZE` on one thread, each frame twice.
//! Callgrind collects only inside the tile loop (`render_tile_rows`, so loading, prefilter
//! solves and frame set-up are left out; the pattern `*::render_tile_rows` names the function
//! alone: a pattern that also matched its closure would toggle collection off again inside
//! it) and writes a dump at each entry of [`counted_frame`],
//! so dump `i + 2` holds frame `i` (the last frame's is the final dump). The second, warm frame
//! of each method is read, divided by the frame's reconstructed samples (`Stats::samples`).
//!
//! The cache is fixed, not the host's, so the counts do not depend on the machine: first
//! level 32 KiB, 8-way, 64-byte lines, for instructions and for data; last level 8 MiB,
//! 16-way. (cachegrind, valgrind's cache profiler, counts a whole process in valgrind 3.19;
//! callgrind runs the same cache simulator and can restrict counting to one function.)

use std::path::{Path, PathBuf};
use std::process::Command;

use serde::Serialize;

use super::method::Method;
use super::renders;
use crate::lattice::Lattice;
use crate::pipeline::{self, Frame};
use crate::scene::Plan;
use crate::volume::synth::Signal;

/// The simulated caches (see the module documentation).
const CACHES: [&str; 3] = ["--I1=32768,8,64", "--D1=32768,8,64", "--LL=8388608,16,64"];

/// One frame's counts per reconstructed sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PerSample {
    /// Instructions executed.
    pub instructions: f64,
    /// First-level data-cache misses (reads and writes).
    pub d1_misses: f64,
    /// Last-level misses (data reads and writes).
    pub ll_misses: f64,
}

/// The counts of one method, iso and DVR.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Counted {
    pub method: Method,
    pub iso: PerSample,
    pub dvr: PerSample,
}

/// What the child renders: a signal on a lattice, its sample count and the frame's side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec {
    pub signal: Signal,
    pub lattice: Lattice,
    pub count: usize,
    pub size: u32,
}

impl Spec {
    /// `SIGNAL:LATTICE:COUNT:SIZE`, the argument of `--counted-frames`.
    pub fn arg(&self) -> String {
        format!(
            "{}:{}:{}:{}",
            self.signal.name(),
            self.lattice,
            self.count,
            self.size
        )
    }

    /// Parses [`Spec::arg`]'s form.
    pub fn parse(s: &str) -> Result<Spec, String> {
        let bad = || format!("--counted-frames {s}: expected SIGNAL:LATTICE:COUNT:SIZE");
        let parts: Vec<&str> = s.split(':').collect();
        let [signal, lattice, count, size] = parts[..] else {
            return Err(bad());
        };
        Ok(Spec {
            signal: Signal::parse(signal).map_err(|_| bad())?,
            lattice: lattice.parse().map_err(|_| bad())?,
            count: count
                .parse()
                .ok()
                .filter(|n| (64..=200_000_000).contains(n))
                .ok_or_else(bad)?,
            size: size
                .parse()
                .ok()
                .filter(|n| (1..=4096).contains(n))
                .ok_or_else(bad)?,
        })
    }
}

/// The methods a lattice's child renders, in order.
fn methods(lattice: Lattice) -> Vec<Method> {
    Method::all()
        .into_iter()
        .filter(|m| m.lattice == lattice)
        .collect()
}

/// The frame callgrind dumps before: one call per counted frame, never inlined, so the dump
/// trigger (`--dump-before=*counted_frame*`) sees every entry.
#[inline(never)]
pub fn counted_frame(plan: &Plan) -> Frame {
    std::hint::black_box(pipeline::render_plan(std::hint::black_box(plan)))
}

/// The child's work: every method of the lattice, iso then DVR, each frame twice, on one
/// thread; writes one line per frame to `out`: `MODE FILTER SAMPLES`.
pub fn frames(spec: &Spec, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(std::io::Error::other)?;
    let lines = pool.install(|| {
        let mut lines = Vec::new();
        let mut parts = (
            renders::volume(spec.signal, spec.lattice, spec.count),
            Vec::new(),
        );
        for mode in ["iso", "dvr"] {
            let mut plan = renders::plan(&renders::scene(mode, spec.size), parts, spec.signal);
            for m in methods(spec.lattice) {
                plan.set_filter(m.filter, m.gradient)
                    .expect("the method exists on its lattice");
                for _ in 0..2 {
                    let f = counted_frame(&plan);
                    lines.push(format!("{mode} {} {}", m.filter.name(), f.stats.samples));
                }
            }
            parts = plan.into_parts();
        }
        lines
    });
    for l in lines {
        writeln!(out, "{l}")?;
    }
    out.flush()
}

/// The events of one callgrind dump, by name.
fn events(path: &Path) -> Result<Vec<(String, u64)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let line = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .map(str::trim)
            .ok_or_else(|| format!("{}: no `{key}` line", path.display()))
    };
    let names = line("events:")?.split_whitespace();
    let totals = line("summary:").or_else(|_| line("totals:"))?;
    let values = totals.split_whitespace().map(|v| v.parse::<u64>());
    names
        .zip(values)
        .map(|(n, v)| {
            v.map(|v| (n.to_string(), v))
                .map_err(|e| format!("{}: {e}", path.display()))
        })
        .collect()
}

/// Per-sample counts of a dump of a frame with `samples` reconstructed samples.
fn per_sample(path: &Path, samples: u64) -> Result<PerSample, String> {
    let ev = events(path)?;
    let get = |k: &str| ev.iter().find(|(n, _)| n == k).map_or(0, |(_, v)| *v) as f64;
    let n = samples.max(1) as f64;
    Ok(PerSample {
        instructions: get("Ir") / n,
        d1_misses: (get("D1mr") + get("D1mw")) / n,
        ll_misses: (get("DLmr") + get("DLmw")) / n,
    })
}

/// Whether `valgrind` runs here.
pub fn valgrind_found() -> bool {
    Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Runs the child of `spec` under callgrind in `dir` and reads its dumps.
fn count_lattice(exe: &Path, spec: &Spec, dir: &Path) -> Result<Vec<Counted>, String> {
    let out = dir.join(format!("callgrind.{}", spec.lattice));
    let run = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg("--cache-sim=yes")
        .args(CACHES)
        .arg("--toggle-collect=*::render_tile_rows")
        .arg("--dump-before=*counted_frame*")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(exe)
        .args(["study", "--counted-frames", &spec.arg()])
        .output()
        .map_err(|e| format!("valgrind: {e}"))?;
    if !run.status.success() {
        let err = String::from_utf8_lossy(&run.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        return Err(format!(
            "callgrind of {} failed ({}): {}",
            spec.arg(),
            run.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
        ));
    }
    let lines: Vec<(String, String, u64)> = String::from_utf8_lossy(&run.stdout)
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            Some((
                w.next()?.to_string(),
                w.next()?.to_string(),
                w.next()?.parse().ok()?,
            ))
        })
        .collect();
    let ms = methods(spec.lattice);
    if lines.len() != 4 * ms.len() {
        return Err(format!(
            "callgrind of {}: {} frames reported, {} expected",
            spec.arg(),
            lines.len(),
            4 * ms.len()
        ));
    }
    // Frame i is in dump i + 2, the last frame in the final dump.
    let dump = |i: usize| -> PathBuf {
        if i + 1 == lines.len() {
            out.clone()
        } else {
            PathBuf::from(format!("{}.{}", out.display(), i + 2))
        }
    };
    let warm = |mode: usize, k: usize| {
        let i = 2 * (mode * ms.len() + k) + 1;
        per_sample(&dump(i), lines[i].2)
    };
    ms.iter()
        .enumerate()
        .map(|(k, m)| {
            Ok(Counted {
                method: *m,
                iso: warm(0, k)?,
                dvr: warm(1, k)?,
            })
        })
        .collect()
}

/// A directory for the dumps, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Scratch, String> {
        let p = std::env::temp_dir().join(format!("bravais-counted-{}", std::process::id()));
        std::fs::create_dir_all(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        Ok(Scratch(p))
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Counts every method of every lattice on `signal` at `count` samples and `size`×`size`
/// pixels, the lattices' children running at once; `Err` says why nothing was counted.
pub fn measure(signal: Signal, count: usize, size: u32) -> Result<Vec<Counted>, String> {
    if !valgrind_found() {
        return Err("valgrind was not found".into());
    }
    let exe = std::env::current_exe().map_err(|e| format!("the bravais executable: {e}"))?;
    if !exe
        .file_stem()
        .is_some_and(|s| s.to_string_lossy().starts_with("bravais"))
    {
        return Err(format!(
            "{} is not the bravais executable (counting runs `bravais study --counted-frames`)",
            exe.display()
        ));
    }
    let dir = Scratch::new()?;
    let results: Vec<Result<Vec<Counted>, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = Lattice::ALL
            .into_iter()
            .map(|lattice| {
                let spec = Spec {
                    signal,
                    lattice,
                    count,
                    size,
                };
                let (exe, dir) = (&exe, dir.path());
                s.spawn(move || count_lattice(exe, &spec, dir))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a counting thread panicked".into()))
            })
            .collect()
    });
    let mut all = Vec::new();
    for r in results {
        all.extend(r?);
    }
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_round_trip_and_bad_ones_are_refused() {
        let s = Spec {
            signal: Signal::ML,
            lattice: Lattice::Fcc,
            count: 500_000,
            size: 32,
        };
        assert_eq!(s.arg(), "ml:fcc:500000:32");
        assert_eq!(Spec::parse(&s.arg()), Ok(s));
        for bad in [
            "",
            "ml:fcc:500000",
            "ml:hex:500000:32",
            "ml:cc:10:32",
            "ml:cc:1000:0",
        ] {
            assert!(Spec::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn dumps_are_read_by_event_name() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("cg");
        std::fs::write(
            &p,
            "version: 1\nevents: Ir Dr Dw I1mr D1mr D1mw ILmr DLmr DLmw\nsummary: 1000 400 100 3 40 10 2 8 2\n",
        )
        .unwrap();
        let s = per_sample(&p, 10).unwrap();
        assert_eq!(
            s,
            PerSample {
                instructions: 100.0,
                d1_misses: 5.0,
                ll_misses: 1.0
            }
        );
        std::fs::write(&p, "events: Ir\n").unwrap();
        assert!(per_sample(&p, 10).is_err());
    }
}
