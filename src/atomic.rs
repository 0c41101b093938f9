//! Output files that are never half-written.
//!
//! Every file bravais writes (PNG renders, comparison heatmaps, study reports) goes to a
//! temporary file in the target's own directory, is flushed and synced, and is then renamed over
//! the target: a reader sees the old file or the whole new one, never a part. On failure the
//! temporary file is removed. A target that is a device or a pipe (`/dev/stdout`, a FIFO) is
//! written in place instead, since renaming over it would replace it.
//!
//! **Interrupts.** A temporary file is registered as *pending* before it is created and
//! unregistered once it is renamed or removed; an output that is only whole together with a
//! later one (the data file of a detached NRRD header) is registered with [`Pending`] until that
//! one is in place. [`clean_up_on_interrupt`] starts a thread that, on SIGINT, SIGTERM or SIGHUP,
//! removes every pending file and exits with `128 + signal` (130 for Ctrl-C), so an interrupted
//! `render` or `convert` leaves no partial output behind (tests/interrupt.rs).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Files to remove if the process is interrupted.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// A file that is removed if the process is interrupted while this guard lives (drop it once
/// the file is complete and consistent with its companions).
#[must_use = "the file is only protected while the guard lives"]
pub struct Pending(PathBuf);

impl Pending {
    /// Registers `path`.
    pub fn new(path: &Path) -> Pending {
        pending().push(path.to_path_buf());
        Pending(path.to_path_buf())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        let mut p = pending();
        if let Some(i) = p.iter().rposition(|q| *q == self.0) {
            p.swap_remove(i);
        }
    }
}

/// Removes every pending file and exits with `code`. The registry stays locked, so no new
/// temporary file can be started meanwhile.
fn remove_pending_and_exit(code: i32) -> ! {
    let p = pending();
    for f in p.iter() {
        let _ = std::fs::remove_file(f);
    }
    std::process::exit(code)
}

/// Installs the interrupt handler (see the module documentation). Call it once, early, in a
/// command that writes files; the terminal viewer has its own.
#[cfg(unix)]
pub fn clean_up_on_interrupt() -> io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("bravais-interrupt".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                remove_pending_and_exit(128 + sig);
            }
        })?;
    Ok(())
}

/// Installs the interrupt handler (nothing to do where there are no Unix signals).
#[cfg(not(unix))]
pub fn clean_up_on_interrupt() -> io::Result<()> {
    Ok(())
}

/// Writes `path` through `fill`, which writes the whole content into the writer it is given:
/// [`stage`] then [`commit`].
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    commit(vec![stage(path, fill)?])
}

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_with(path, |w| w.write_all(bytes))
}

/// A file written whole to its temporary, waiting to be renamed over its target by [`commit`]
/// (removed on interrupt or when dropped uncommitted).
pub struct Staged {
    tmp: PathBuf,
    target: PathBuf,
    /// A device or pipe target is written in place, and has nothing to rename.
    in_place: bool,
    guard: Option<Pending>,
}

impl Drop for Staged {
    fn drop(&mut self) {
        if self.guard.is_some() && !self.in_place {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `path`'s content through `fill` to a temporary beside it, flushed and synced, and
/// returns it staged for [`commit`]; nothing at `path` changes yet.
pub fn stage(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<Staged> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(io::ErrorKind::InvalidInput, "output path has no file name")
    })?;
    // A device or a pipe (`-o /dev/stdout`, `/dev/null`, a FIFO) is written in place: a rename
    // would replace the device node with a regular file.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        let mut out = BufWriter::new(std::fs::OpenOptions::new().write(true).open(path)?);
        fill(&mut out)?;
        out.flush()?;
        return Ok(Staged {
            tmp: path.to_path_buf(),
            target: path.to_path_buf(),
            in_place: true,
            guard: None,
        });
    }
    // Unique per process and call, so concurrent writers never share a temporary file.
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let tmp = dir.join(format!(
        ".{}.{}-{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let staged = Staged {
        guard: Some(Pending::new(&tmp)),
        tmp,
        target: path.to_path_buf(),
        in_place: false,
    };
    let mut out = BufWriter::new(File::create(&staged.tmp)?);
    fill(&mut out)?;
    out.flush()?;
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    Ok(staged)
}

/// Renames every staged file over its target, in the order given, with the interrupt
/// handler held off meanwhile (it takes the registry's lock before it removes anything and
/// exits): so files that are only consistent together (a detached NRRD header and its data
/// file) are all old or all new after SIGINT, SIGTERM or SIGHUP, never a mix. (SIGKILL or a
/// power cut between two renames can still leave a mix; the data file goes first, so the old
/// header never points at a missing file.)
pub fn commit(files: Vec<Staged>) -> io::Result<()> {
    let mut registry = pending();
    let mut result = Ok(());
    for mut f in files {
        if f.in_place {
            continue;
        }
        if result.is_ok() {
            result = std::fs::rename(&f.tmp, &f.target);
        }
        if result.is_err() {
            let _ = std::fs::remove_file(&f.tmp);
        }
        if let Some(i) = registry.iter().rposition(|q| *q == f.tmp) {
            registry.swap_remove(i);
        }
        // renamed or removed: neither the registry nor the drop has anything left to do
        std::mem::forget(f.guard.take());
    }
    result
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    /// A FIFO target is written through, not replaced by a regular file (as `/dev/null` or
    /// `/dev/stdout` would be by a rename).
    #[test]
    fn a_pipe_is_written_in_place() {
        use std::os::unix::fs::FileTypeExt;
        let d = tempfile::tempdir().unwrap();
        let fifo = d.path().join("out.png");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("skipped: mkfifo is not available");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write(&fifo, b"through the pipe").unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "{kind:?}");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }
}
