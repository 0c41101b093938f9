//! `bravais view` end to end in a real pty: a detached tmux session of 120×40 cells runs the
//! viewer on the default scene; keys are sent with `tmux send-keys` and the screen is read with
//! `tmux capture-pane -e` (escape sequences kept). Skips with a message where tmux is missing
//! (fails under `CI=true`, where `.ci/run` installs it).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;
use common::available;
use common::run::{BIN, bravais, error_line, write_u8_nrrd};

fn tmux(args: &[&str]) -> String {
    let out = Command::new("tmux").args(args).output().expect("tmux runs");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Polls `f` every 100 ms until it returns `Some`, for at most `secs`.
fn wait<T>(secs: u64, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            start.elapsed() < Duration::from_secs(secs),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

struct Session(String);
impl Drop for Session {
    fn drop(&mut self) {
        tmux(&["kill-session", "-t", &self.0]);
    }
}

/// Starts `cmd` in a detached tmux session of `w × h` cells named after `what` and this process,
/// and waits for the viewer's first frame (its status bar); `None` (test skipped) without tmux.
fn start(what: &str, cmd: &str, w: u32, h: u32) -> Option<Session> {
    let has_tmux = Command::new("tmux").arg("-V").output().is_ok();
    if !available(what, has_tmux, "tmux is not installed") {
        return None;
    }
    let name = format!("bravais-{what}-{}", std::process::id());
    let (w, h) = (w.to_string(), h.to_string());
    // Tests run in parallel, and two `new-session`s that both start the tmux server can race:
    // the session is created again when tmux says it failed (its exit status).
    let created = (0..3).any(|_| {
        let ran = |args: &[&str]| {
            Command::new("tmux")
                .args(args)
                .status()
                .is_ok_and(|s| s.success())
        };
        let ok = ran(&["new-session", "-d", "-s", &name, "-x", &w, "-y", &h, cmd])
            || ran(&["has-session", "-t", &name]);
        if !ok {
            std::thread::sleep(Duration::from_millis(300));
        }
        ok
    });
    assert!(created, "{what}: tmux could not create session {name}");
    let session = Session(name);
    let mut last = String::new();
    let start = Instant::now();
    while !last.contains("samples/ray") {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{what}: timed out waiting for the first frame; the pane shows:\n{last}"
        );
        std::thread::sleep(Duration::from_millis(100));
        last = tmux(&["capture-pane", "-t", &session.0, "-p"]);
    }
    Some(session)
}

/// Waits for the viewer in session `name` to exit: its shell wrote `VIEW_EXIT=0` to
/// `exit_file` and printed `restored` on the normal screen, with no half blocks left.
fn exits_cleanly(name: &str, exit_file: &Path) {
    wait(30, "the viewer to exit", || {
        exit_file.is_file().then_some(())
    });
    assert_eq!(
        std::fs::read_to_string(exit_file).unwrap().trim(),
        "VIEW_EXIT=0"
    );
    wait(10, "the restored screen", || {
        let s = tmux(&["capture-pane", "-t", name, "-p"]);
        (s.contains("restored") && !s.contains('▀')).then_some(())
    });
}

/// The screen without its last line (the status bar, whose timings change every frame).
fn strip_status(s: &str) -> String {
    let lines: Vec<&str> = s.trim_end().lines().collect();
    lines[..lines.len().saturating_sub(1)].join("\n")
}

#[test]
fn view_draws_half_blocks_orbits_saves_and_quits_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let exit_file = dir.path().join("exit");
    let cmd = format!(
        // No COLORTERM (tmux 3.3 sets none, SSH forwards none): the viewer must still find
        // 24-bit colour (`tui::colors`).
        "cd {} && unset COLORTERM && {BIN} view; echo VIEW_EXIT=$? > {}; echo restored; sleep 30",
        dir.path().display(),
        exit_file.display()
    );
    let Some(session) = start("view", &cmd, 120, 40) else {
        return;
    };
    let name = session.0.clone();
    let screen = |escapes: bool| {
        let mut a = vec!["capture-pane", "-t", &name, "-p"];
        if escapes {
            a.push("-e");
        }
        tmux(&a)
    };
    // First frame: half blocks in truecolour and the status bar.
    let first = wait(10, "half blocks", || {
        let s = screen(true);
        (s.contains("samples/ray") && s.contains('▀')).then_some(s)
    });
    assert!(
        first.contains("\x1b[38;2;"),
        "no truecolour cells:\n{first}"
    );
    assert!(screen(false).contains("bcc dc-spline iso"), "status bar");
    // Orbit: the image changes.
    let before = screen(true);
    tmux(&["send-keys", "-t", &name, "Right", "Right", "Right", "Up"]);
    wait(30, "the image to change after orbiting", || {
        let s = screen(true);
        (s != before && s.contains('▀')).then_some(())
    });
    // Next filter on BCC.
    tmux(&["send-keys", "-t", &name, "f"]);
    wait(30, "the filter change", || {
        screen(false).contains("box-spline").then_some(())
    });
    // DVR (iso → slice → dvr), then the next transfer-function preset: the status names it and the image changes;
    // `]` moves the value window.
    tmux(&["send-keys", "-t", &name, "m", "m"]);
    wait(30, "dvr mode", || {
        screen(false).contains("dvr").then_some(())
    });
    let before = wait(30, "the scene's transfer function", || {
        let s = screen(true);
        (s.contains("tf scene") && s.contains('▀')).then_some(s)
    });
    tmux(&["send-keys", "-t", &name, "t"]);
    wait(30, "the grey preset", || {
        let s = screen(true);
        (s.contains("tf grey") && s.contains('▀') && strip_status(&s) != strip_status(&before))
            .then_some(())
    });
    tmux(&["send-keys", "-t", &name, "]"]);
    wait(30, "the window message", || {
        screen(false).contains("window 0.02..1.02").then_some(())
    });
    // Resize to 1×1 and back: the viewer keeps drawing.
    for (w, h) in [("1", "1"), ("120", "40")] {
        tmux(&["resize-window", "-t", &name, "-x", w, "-y", h]);
        std::thread::sleep(Duration::from_millis(300));
    }
    wait(30, "the frame after resizing back", || {
        let s = screen(false);
        (s.contains("samples/ray") && s.lines().count() >= 39 && s.contains('▀')).then_some(())
    });
    // Save: the status bar names the file, which exists.
    tmux(&["send-keys", "-t", &name, "p"]);
    let saved = dir.path().join("bravais-view-1.png");
    wait(60, "the saved PNG", || {
        (screen(false).contains("saved bravais-view-1.png") && saved.is_file()).then_some(())
    });
    assert!(std::fs::metadata(&saved).unwrap().len() > 1000);
    // Quit: exit 0, and the shell's own output is on the normal screen again.
    tmux(&["send-keys", "-t", &name, "q"]);
    exits_cleanly(&name, &exit_file);
    drop(session);
}

#[test]
fn sigterm_quits_and_restores_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let exit_file = dir.path().join("exit");
    let cmd = format!(
        "cd {}; {BIN} view --size 64x64 & echo $! > {}/pid; wait $!; echo VIEW_EXIT=$? > {}; echo restored; sleep 30",
        dir.path().display(),
        dir.path().display(),
        exit_file.display()
    );
    let Some(session) = start("sigterm", &cmd, 80, 24) else {
        return;
    };
    let name = session.0.clone();
    let pid = std::fs::read_to_string(dir.path().join("pid")).unwrap();
    assert!(
        Command::new("kill")
            .arg(pid.trim())
            .status()
            .unwrap()
            .success()
    );
    exits_cleanly(&name, &exit_file);
}

#[test]
fn colors_256_forces_the_palette() {
    let dir = tempfile::tempdir().unwrap();
    let exit_file = dir.path().join("exit");
    let cmd = format!(
        "cd {} && COLORTERM=truecolor {BIN} view --size 64x64 --colors 256; echo VIEW_EXIT=$? > {}; echo restored; sleep 30",
        dir.path().display(),
        exit_file.display()
    );
    let Some(session) = start("colors256", &cmd, 80, 24) else {
        return;
    };
    let name = session.0.clone();
    let first = wait(10, "half blocks", || {
        let s = tmux(&["capture-pane", "-t", &name, "-p", "-e"]);
        (s.contains("samples/ray") && s.contains('▀')).then_some(s)
    });
    assert!(
        first.contains("\x1b[38;5;") && !first.contains("\x1b[38;2;"),
        "not the 256-colour palette:\n{first}"
    );
    tmux(&["send-keys", "-t", &name, "q"]);
    exits_cleanly(&name, &exit_file);
}

#[test]
fn view_refuses_without_a_terminal() {
    let err = error_line(&bravais(&["view"]), "view");
    assert!(
        err.contains("terminal") && err.contains("bravais render"),
        "{err}"
    );
    assert!(Path::new(BIN).is_file());
}

/// Closing the terminal (tmux kills the session, the pty hangs up) ends the viewer instead of
/// leaving it spinning on a dead terminal.
#[test]
fn hangup_ends_the_viewer() {
    let dir = tempfile::tempdir().unwrap();
    let pid_file = dir.path().join("pid");
    let cmd = format!(
        "echo $$ > {}; exec {BIN} view --size 48x48",
        pid_file.display()
    );
    let Some(session) = start("hangup", &cmd, 80, 24) else {
        return;
    };
    let pid = std::fs::read_to_string(&pid_file)
        .unwrap()
        .trim()
        .to_string();
    drop(session); // kill-session: the pty hangs up
    wait(20, "the viewer to exit after the hangup", || {
        (!Path::new(&format!("/proc/{pid}")).exists()).then_some(())
    });
}

#[test]
fn a_4d_file_steps_and_plays_its_frames_and_slices_move() {
    let dir = tempfile::tempdir().unwrap();
    // A 4D NRRD of three frames (the last axis): a ball whose radius grows with the frame.
    let nrrd = dir.path().join("grow.nrrd");
    write_u8_nrrd(&nrrd, &[16, 16, 16, 3], |x, y, z, f| {
        let r2 = (x - 8).pow(2) + (y - 8).pow(2) + (z - 8).pow(2);
        if r2 < (3 + 2 * f).pow(2) { 200 } else { 10 }
    });
    let exit_file = dir.path().join("exit");
    let cmd = format!(
        "cd {} && {BIN} view {} --graphics halfblock; echo VIEW_EXIT=$? > {}; echo restored; sleep 30",
        dir.path().display(),
        nrrd.display(),
        exit_file.display()
    );
    let Some(session) = start("frames", &cmd, 140, 36) else {
        return;
    };
    let name = session.0.clone();
    let screen = || tmux(&["capture-pane", "-t", &name, "-p"]);
    // With the colours: half blocks of different colours are the same characters.
    let colours = || tmux(&["capture-pane", "-t", &name, "-p", "-e"]);
    wait(10, "frame 0 of 3", || {
        screen().contains("frame 0/3").then_some(())
    });
    let before = wait(10, "half blocks", || {
        let s = colours();
        s.contains('▀').then_some(s)
    });
    // Next frame: the status says so and the (larger) ball is drawn; back twice wraps to 2.
    tmux(&["send-keys", "-t", &name, ")"]);
    wait(30, "frame 1 drawn", || {
        let s = colours();
        (s.contains("frame 1/3") && strip_status(&s) != strip_status(&before)).then_some(())
    });
    tmux(&["send-keys", "-t", &name, "(", "("]);
    wait(30, "frame 2 after wrapping", || {
        screen().contains("frame 2/3").then_some(())
    });
    // Play: the frame number moves by itself; pause again.
    tmux(&["send-keys", "-t", &name, "Space"]);
    wait(30, "playing", || {
        let s = screen();
        (s.contains("▶") && !s.contains("frame 2/3")).then_some(())
    });
    tmux(&["send-keys", "-t", &name, "Space"]);
    wait(30, "paused", || (!screen().contains("▶")).then_some(()));
    // Slice mode (iso → slice): the plane moves with `.` and turns with `n`.
    tmux(&["send-keys", "-t", &name, "m"]);
    wait(30, "slice mode", || {
        screen().contains("slice z ").then_some(())
    });
    tmux(&["send-keys", "-t", &name, ".", "n", "n"]);
    wait(30, "the moved x slice", || {
        let s = screen();
        s.contains("slice x ").then_some(())
    });
    tmux(&["send-keys", "-t", &name, "q"]);
    exits_cleanly(&name, &exit_file);
    // The first look's scene was printed before the viewer started: it is on the screen.
    let s = screen();
    assert!(s.contains("iso = ") && s.contains("[render]"), "{s}");
    drop(session);
}

/// A CT series written by pydicom (tests/peers/orientation.py `windowed`: axial, 36 slices of
/// 2.5 mm, two display windows) in slice mode: the status reads the slice as `k/N at X mm` and
/// one sample spacing per `.`, the image's edges carry the patient's letters (radiological:
/// patient right on the screen's left, anterior at the top), the slice opens in the file's
/// first display window and `w` goes to the next, named by its explanation, in HU.
#[test]
fn a_dicom_slice_reads_in_patient_terms() {
    let what = "a_dicom_slice_reads_in_patient_terms";
    if !common::python_has(what, "pydicom, numpy", "pip install pydicom numpy") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/orientation.py");
    let made: serde_json::Value = serde_json::from_slice(&common::peer_script(
        script,
        &["windowed", dir.path().to_str().unwrap()],
    ))
    .unwrap();
    let series = made["path"].as_str().unwrap();
    let exit_file = dir.path().join("exit");
    let cmd = format!(
        "{BIN} view {series} --mode slice --graphics halfblock; echo VIEW_EXIT=$? > {}; echo restored; sleep 30",
        exit_file.display()
    );
    let Some(session) = start("dicom-slice", &cmd, 160, 40) else {
        return;
    };
    let name = session.0.clone();
    let screen = || tmux(&["capture-pane", "-t", &name, "-p"]);
    let first = wait(20, "the slice status", || {
        let s = screen();
        (s.contains(" slice z ") && s.contains(" mm ")).then_some(s)
    });
    assert!(first.contains("file's display window"), "{first}");
    assert!(!first.contains("shaded"), "a slice is not shaded: {first}");
    // `k/N at X mm` of the status line
    let position = |s: &str| -> (i64, i64, f64) {
        let status = s.trim_end().lines().last().unwrap().to_string();
        let at = status.find(" at ").expect("slice position");
        let before = &status[..at];
        let kn = before.rsplit(' ').next().unwrap();
        let (k, n) = kn.split_once('/').unwrap();
        let mm: f64 = status[at + 4..].split(' ').next().unwrap().parse().unwrap();
        (k.parse().unwrap(), n.parse().unwrap(), mm)
    };
    let (k, n, mm) = position(&first);
    assert_eq!(n, 36, "{first}");
    // The edge letters of an axial slice drawn radiologically.
    let lines: Vec<String> = first.lines().map(str::to_string).collect();
    let image_rows = lines.len() - 1;
    let mid = &lines[image_rows / 2];
    let letters =
        |row: &str| -> String { row.chars().filter(|c| c.is_ascii_alphabetic()).collect() };
    assert!(mid.starts_with('R'), "patient right on the left: {mid:?}");
    assert!(
        mid.trim_end().ends_with('L'),
        "patient left on the right: {mid:?}"
    );
    assert_eq!(
        letters(&lines[0]),
        "A",
        "anterior at the top: {:?}",
        lines[0]
    );
    assert_eq!(
        letters(&lines[image_rows - 1]),
        "P",
        "posterior at the bottom: {:?}",
        lines[image_rows - 1]
    );
    // `.`: one slice on, 2.5 mm superior
    tmux(&["send-keys", "-t", &name, "."]);
    let moved = wait(20, "the next slice", || {
        let s = screen();
        (position(&s).0 == k + 1).then_some(s)
    });
    let (_, _, mm2) = position(&moved);
    assert!((mm2 - mm - 2.5).abs() < 0.051, "{mm} → {mm2}: {moved}");
    // `w`: the file's second window, by name and in HU
    tmux(&["send-keys", "-t", &name, "w"]);
    wait(20, "the second window", || {
        screen()
            .contains("window SOFT TISSUE: -160..239 HU")
            .then_some(())
    });
    tmux(&["send-keys", "-t", &name, "q"]);
    exits_cleanly(&name, &exit_file);
    drop(session);
}

/// `--graphics auto` queries the terminal (inside tmux too) before the viewer starts; every way
/// out — `q`, SIGTERM, SIGHUP and an external SIGINT — must give the terminal back its line
/// settings (canonical mode and echo on: `stty -a` shows `icanon` and `echo`, not `-icanon
/// -echo`), and SIGINT must end the viewer.
#[test]
fn every_exit_gives_the_terminal_back_after_the_graphics_query() {
    for how in ["q", "TERM", "HUP", "INT"] {
        let dir = tempfile::tempdir().unwrap();
        let exit_file = dir.path().join("exit");
        let stty = dir.path().join("stty");
        let cmd = format!(
            "cd {d}; {BIN} view --size 64x64 --graphics auto & echo $! > {d}/pid; wait $!; echo VIEW_EXIT=$? > {e}; stty -a > {s}; echo restored; sleep 30",
            d = dir.path().display(),
            e = exit_file.display(),
            s = stty.display()
        );
        let Some(session) = start(&format!("restore-{how}"), &cmd, 100, 30) else {
            return;
        };
        let name = session.0.clone();
        if how == "q" {
            tmux(&["send-keys", "-t", &name, "q"]);
        } else {
            let pid = std::fs::read_to_string(dir.path().join("pid")).unwrap();
            assert!(
                Command::new("kill")
                    .args([&format!("-{how}"), pid.trim()])
                    .status()
                    .unwrap()
                    .success()
            );
        }
        wait(30, &format!("the viewer to end on {how}"), || {
            stty.is_file()
                .then(|| std::fs::read_to_string(&stty).unwrap())
                .filter(|s| !s.is_empty())
        });
        let s = std::fs::read_to_string(&stty).unwrap();
        let words: Vec<&str> = s.split_whitespace().collect();
        assert!(
            words.contains(&"icanon") && words.contains(&"echo"),
            "{how}: the terminal is left without canonical mode or echo: {s}"
        );
        drop(session);
    }
}
