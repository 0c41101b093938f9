//! `bravais view`'s pixel protocols end to end, in a pty of our own: the test is the terminal.
//! It opens a pty of 40×11 cells of 8×16 pixels, runs `bravais view --benchmark 3` on the
//! default scene, answers the graphics query the way a kitty, a sixel or a plain terminal would,
//! records every byte the viewer writes, and decodes the frames it sent (kitty: base64 chunks of
//! a zlib stream of RGB; sixel: icy_sixel's decoder).

#![cfg(target_os = "linux")]

use std::io::{Read, Write};
use std::os::fd::{FromRawFd, OwnedFd};
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use base64::Engine as _;

mod common;
use common::run::{bravais, command};

const COLS: u16 = 40;
const ROWS: u16 = 11;
const CELL: (u16, u16) = (8, 16);

/// How the fake terminal answers the query.
#[derive(Clone, Copy)]
enum Answers {
    /// kitty: the graphics query (plain and zlib) is OK, DA1 without sixel.
    Kitty,
    /// A sixel terminal: DA1 lists 4, the kitty query goes unanswered.
    Sixel,
    /// Only the status report.
    Plain,
    /// Nothing at all.
    Silent,
}

struct Run {
    output: Vec<u8>,
    report: serde_json::Value,
    status: std::process::ExitStatus,
}

fn openpty() -> (OwnedFd, OwnedFd) {
    let ws = libc::winsize {
        ws_row: ROWS,
        ws_col: COLS,
        ws_xpixel: COLS * CELL.0,
        ws_ypixel: ROWS * CELL.1,
    };
    let (mut m, mut s) = (0, 0);
    // SAFETY: openpty writes two descriptors into m and s and reads the window size.
    let r = unsafe { libc::openpty(&mut m, &mut s, std::ptr::null_mut(), std::ptr::null(), &ws) };
    assert_eq!(r, 0, "openpty: {}", std::io::Error::last_os_error());
    // SAFETY: both descriptors were just opened and are owned here alone.
    unsafe { (OwnedFd::from_raw_fd(m), OwnedFd::from_raw_fd(s)) }
}

fn run(answers: Answers, args: &[&str]) -> Run {
    let (master, slave) = openpty();
    let mut cmd = command();
    // Like a terminal emulator: the child leads a session whose controlling terminal is the pty.
    // SAFETY: setsid and ioctl are async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        use std::os::unix::process::CommandExt;
        cmd.pre_exec(|| {
            if libc::setsid() < 0 || libc::ioctl(0, libc::TIOCSCTTY, 0) < 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = cmd
        .arg("view")
        .args(args)
        .args(["--benchmark", "3"])
        .env("TERM", "xterm-256color")
        .env("COLORTERM", "truecolor")
        .env_remove("TMUX")
        .env_remove("TERM_PROGRAM")
        .env_remove("WEZTERM_EXECUTABLE")
        .env_remove("KONSOLE_VERSION")
        .stdin(Stdio::from(slave.try_clone().unwrap()))
        .stdout(Stdio::from(slave))
        .stderr(Stdio::piped())
        .spawn()
        .expect("bravais starts");
    // The command holds the parent's copies of the pty's slave side: close them, or reading the
    // master never ends.
    drop(cmd);
    let output = Arc::new(Mutex::new(Vec::new()));
    let reader = {
        let output = output.clone();
        let mut m = std::fs::File::from(master.try_clone().unwrap());
        std::thread::spawn(move || {
            let mut buf = [0u8; 1 << 16];
            // Reading ends with EIO once the child has closed the pty.
            while let Ok(n) = m.read(&mut buf) {
                if n == 0 {
                    break;
                }
                output.lock().unwrap().extend_from_slice(&buf[..n]);
            }
        })
    };
    let mut m = std::fs::File::from(master);
    // Answer the query once it has arrived.
    let start = Instant::now();
    let asked = |o: &[u8]| contains(o, b"\x1b[16t");
    while !asked(&output.lock().unwrap()) && start.elapsed() < Duration::from_secs(20) {
        if matches!(answers, Answers::Silent) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let cell = format!("\x1b[6;{};{}t", CELL.1, CELL.0);
    let reply = match answers {
        Answers::Kitty => {
            format!("\x1b_Gi=31;OK\x1b\\\x1b_Gi=32;OK\x1b\\\x1b[?62;22c{cell}\x1b[0n")
        }
        Answers::Sixel => format!("\x1b[?62;4;22c{cell}\x1b[0n"),
        Answers::Plain => "\x1b[0n".to_string(),
        Answers::Silent => String::new(),
    };
    m.write_all(reply.as_bytes()).unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("bravais view did not finish its 3 benchmark frames");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    drop(m);
    let _ = reader.join();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let report = serde_json::from_str(err.trim()).unwrap_or_else(|e| panic!("{e}: {err}"));
    let output = output.lock().unwrap().clone();
    Run {
        output,
        report,
        status,
    }
}

fn contains(hay: &[u8], needle: &[u8]) -> bool {
    hay.windows(needle.len()).any(|w| w == needle)
}

/// The kitty frames in `out`: (keys of the first command, decoded pixels).
fn kitty_frames(out: &[u8]) -> Vec<(String, Vec<u8>)> {
    let s = String::from_utf8_lossy(out);
    let mut frames = Vec::new();
    let mut current: Option<(String, String)> = None;
    for cmd in s.split("\x1b_G").skip(1) {
        let Some((body, _)) = cmd.split_once("\x1b\\") else {
            continue;
        };
        let (keys, payload) = body.split_once(';').unwrap_or((body, ""));
        if keys.contains("a=T") {
            current = Some((keys.to_string(), String::new()));
        }
        if let Some((k, p)) = &mut current {
            if !keys.contains("a=T") && !keys.starts_with('m') {
                continue;
            }
            p.push_str(payload);
            if keys.ends_with("m=0") {
                let zipped = base64::engine::general_purpose::STANDARD
                    .decode(p.as_bytes())
                    .expect("base64 payload");
                let mut rgb = Vec::new();
                flate2::read::ZlibDecoder::new(&zipped[..])
                    .read_to_end(&mut rgb)
                    .expect("zlib payload");
                frames.push((k.clone(), rgb));
                current = None;
            }
        }
    }
    frames
}

fn key(keys: &str, k: &str) -> u32 {
    keys.split(',')
        .find_map(|kv| kv.strip_prefix(&format!("{k}=")))
        .unwrap_or_else(|| panic!("{keys} lacks {k}"))
        .parse()
        .unwrap()
}

#[test]
fn a_kitty_terminal_gets_zlib_kitty_frames_that_decode_to_the_image() {
    let r = run(Answers::Kitty, &[]);
    assert!(r.status.success(), "{:?}", r.status);
    assert_eq!(r.report["graphics"], "kitty");
    assert_eq!(r.report["pixels"], serde_json::json!([320, 160]));
    let frames = kitty_frames(&r.output);
    assert_eq!(frames.len(), 3, "one kitty image per frame");
    for (i, (keys, rgb)) in frames.iter().enumerate() {
        assert!(keys.contains("o=z") && keys.contains("f=24"), "{keys}");
        assert_eq!(
            (key(keys, "c"), key(keys, "r")),
            (COLS as u32, ROWS as u32 - 1)
        );
        let (w, h) = (key(keys, "s"), key(keys, "v"));
        // Moving frames are on the ladder: half the pixels per axis to start with, then full
        // size once a frame has been fast enough (the terminal scales them to the cells).
        if i == 0 {
            assert_eq!((w, h), (160, 80), "{keys}");
        } else {
            assert!([(160, 80), (320, 160)].contains(&(w, h)), "{keys}");
        }
        assert_eq!(rgb.len(), (3 * w * h) as usize);
        let distinct: std::collections::HashSet<_> = rgb.chunks(3).collect();
        assert!(distinct.len() > 50, "the frame shows a picture");
    }
    // Frames alternate between two ids, each deleting the one before.
    let ids: Vec<u32> = frames.iter().map(|(k, _)| key(k, "i")).collect();
    assert!(ids[0] != ids[1] && ids[0] == ids[2], "{ids:?}");
    assert!(contains(
        &r.output,
        format!("a=d,d=I,i={}", ids[0]).as_bytes()
    ));
    // On exit the images are deleted and the normal screen is back.
    let tail = &r.output[r.output.len().saturating_sub(200)..];
    assert!(contains(tail, b"\x1b_Ga=d,d=A,q=2\x1b\\"), "{tail:?}");
    assert!(contains(tail, b"\x1b[?1049l"), "alternate screen left");
}

#[test]
fn a_sixel_terminal_gets_sixel_frames_of_the_image_area() {
    let r = run(Answers::Sixel, &[]);
    assert!(r.status.success(), "{:?}", r.status);
    assert_eq!(r.report["graphics"], "sixel");
    let s = String::from_utf8_lossy(&r.output).into_owned();
    let sixels: Vec<&str> = s
        .match_indices("\x1bP")
        .map(|(i, _)| {
            let rest = &s[i..];
            &rest[..rest.find("\x1b\\").expect("sixel end") + 2]
        })
        .filter(|d| d.contains('q'))
        .collect();
    assert_eq!(sixels.len(), 3, "one sixel image per frame");
    for d in sixels {
        let img = icy_sixel::SixelImage::decode(d.as_bytes()).expect("valid sixel");
        // Enlarged back to the full image area, 40×10 cells of 8×16 px, down to whole six-row
        // bands (160 → 156), so that no band spills onto the status bar.
        assert_eq!(img.width, 320);
        assert_eq!(img.height, 156);
    }
}

#[test]
fn a_plain_terminal_gets_half_blocks() {
    let r = run(Answers::Plain, &[]);
    assert!(r.status.success(), "{:?}", r.status);
    assert_eq!(r.report["graphics"], "halfblock");
    assert_eq!(r.report["pixels"], serde_json::json!([40, 20]));
    assert!(contains(&r.output, "▀".as_bytes()));
    assert!(!contains(&r.output, b"\x1b_Ga=T"));
}

#[test]
fn forced_kitty_asks_nothing_and_takes_the_cell_size_from_the_window() {
    let r = run(Answers::Silent, &["--graphics", "kitty"]);
    assert!(r.status.success(), "{:?}", r.status);
    assert_eq!(r.report["graphics"], "kitty");
    assert_eq!(r.report["pixels"], serde_json::json!([320, 160]));
    assert!(!contains(&r.output, b"\x1b[16t"), "no query");
    assert_eq!(kitty_frames(&r.output).len(), 3);
}

#[test]
fn unknown_graphics_modes_are_refused() {
    let out = bravais(&["view", "--graphics", "iterm"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("iterm") && err.contains("kitty"), "{err}");
}
