//! Running the binary under a time limit and measuring its peak resident memory, for the
//! hostile-input tests (tests/hostile.rs, tests/corpus.rs): the child is reaped with `wait4`,
//! whose `ru_maxrss` is the peak RSS in KiB on Linux. Its stdin is closed and both outputs are
//! drained while it runs.

#![allow(dead_code)] // each test crate uses its own subset

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A run whose resident memory passes this (2 GiB) is killed at once (and fails), so that a
/// memory bomb cannot take the test machine down with it.
pub const GUARD_KIB: u64 = 2 << 20;

/// What one run did.
pub struct Ran {
    /// Exit code, or `None` when a signal ended it.
    pub code: Option<i32>,
    pub signal: Option<i32>,
    /// Peak resident set size, KiB (`ru_maxrss` on Linux).
    pub rss_kib: u64,
    pub secs: f64,
    pub stdout: Vec<u8>,
    pub stderr: Vec<u8>,
    /// Why the test killed it (`timeout`, `memory guard`), if it did.
    pub killed: Option<&'static str>,
}

/// VmRSS of a live process, KiB (0 when it cannot be read).
fn rss_now(pid: i32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// Runs `bin args` in `cwd` with `envs`, stdin closed, both outputs drained, under `timeout`
/// and [`GUARD_KIB`]; reaps the child with `wait4` for its peak RSS.
#[allow(clippy::zombie_processes)] // reaped by libc::wait4, not Child::wait
pub fn run_measured(
    bin: &str,
    args: &[String],
    envs: &[(String, String)],
    cwd: &Path,
    timeout: Duration,
) -> Ran {
    let start = Instant::now();
    let mut child = Command::new(bin)
        .args(args)
        .envs(envs.iter().map(|(k, v)| (k, v)))
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn bravais");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = r.read_to_end(&mut b);
            b
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 fills it.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let mut killed = None;
    let mut nap = Duration::from_micros(100);
    loop {
        // SAFETY: pid is our unreaped child; status and ru are valid for writes.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut ru) };
        assert!(r >= 0, "wait4: {}", std::io::Error::last_os_error());
        if r == pid {
            break;
        }
        if start.elapsed() > timeout {
            killed = Some("timeout");
        } else if rss_now(pid) > GUARD_KIB {
            killed = Some("memory guard");
        }
        if killed.is_some() {
            // Not reaped yet, so the pid is still ours.
            let _ = child.kill();
            // SAFETY: as above, blocking.
            let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
            assert_eq!(r, pid, "wait4: {}", std::io::Error::last_os_error());
            break;
        }
        std::thread::sleep(nap);
        nap = (nap * 2).min(Duration::from_millis(5));
    }
    let stdout = out.join().unwrap_or_default();
    let stderr = err.join().unwrap_or_default();
    let (code, signal) = if libc::WIFEXITED(status) {
        (Some(libc::WEXITSTATUS(status)), None)
    } else {
        (None, Some(libc::WTERMSIG(status)))
    };
    Ran {
        code,
        signal,
        rss_kib: ru.ru_maxrss.max(0) as u64,
        secs: start.elapsed().as_secs_f64(),
        stdout,
        stderr,
        killed,
    }
}
