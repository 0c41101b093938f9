//! Kitty graphics protocol frames (<https://sw.kovidgoyal.net/kitty/graphics-protocol/>).
//!
//! A frame is sent as APC commands `ESC _G <keys> ; <payload> ESC \`: the RGB pixels (`f=24`)
//! are zlib-compressed (`o=z`, flate2 at level 1) and base64-encoded, in chunks of at most 4096
//! payload bytes (`m=1` on every chunk but the last). The first chunk transmits and places the
//! image at the cursor (`a=T`), scaled by the terminal to `c × r` cells, without moving the cursor
//! (`C=1`) and without replies (`q=2`). Frames alternate between two image ids: the new frame is
//! placed first and the previous one deleted after it (`a=d,d=I`), so the terminal never shows an
//! empty area between frames (the double buffering of ANCHORS.md §3.2).
//!
//! bravais writes this encoder itself rather than use ratatui-image's: that one compresses only
//! after probing the terminal, so a forced `--graphics kitty` would send raw RGBA (7.4× the
//! bytes of this encoder's stream for a rendered 640×416 frame), and it takes a fresh random id
//! per image, which leaves the old frames in the terminal's memory. It spends less CPU per
//! frame (0.56 against 1.73 ms), but on any link below about 8 Gbit/s the bytes cost more;
//! BENCHMARKS.md §7 has the measurements.
//!
//! Inside tmux every command is wrapped in tmux's passthrough (`ESC P tmux; … ESC \`, with each
//! `ESC` of the body doubled), which needs `set -g allow-passthrough on`.

use std::fmt::Write as _;
use std::io::Write as _;

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;

/// Base64 bytes per chunk (the protocol's limit; a multiple of 4).
pub const CHUNK: usize = 4096;

/// The two image ids frames alternate between ("br" and a frame parity).
pub const IDS: [u32; 2] = [0x0062_7201, 0x0062_7202];

/// The zlib stream of `raw` at level 1 (fast: the viewer compresses every frame).
pub fn zlib(raw: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::ZlibEncoder::new(
        Vec::with_capacity(raw.len() / 4),
        flate2::Compression::fast(),
    );
    enc.write_all(raw).expect("writing into a Vec cannot fail");
    enc.finish().expect("writing into a Vec cannot fail")
}

/// How frames are sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// zlib-compress the pixels (`o=z`).
    pub compress: bool,
    /// Wrap every command in tmux's passthrough.
    pub tmux: bool,
}

/// One frame's escape sequence: transmit `rgb` (`w × h` sRGB8 pixels) as image `id`, place it
/// at the cursor over `cols × rows` cells, then delete image `previous` (if any).
pub fn encode(
    rgb: &[u8],
    (w, h): (u32, u32),
    (cols, rows): (u16, u16),
    id: u32,
    previous: Option<u32>,
    opts: Options,
) -> String {
    let Options { compress, tmux } = opts;
    debug_assert_eq!(rgb.len(), 3 * w as usize * h as usize);
    let zipped;
    let data = if compress {
        zipped = zlib(rgb);
        &zipped[..]
    } else {
        rgb
    };
    let b64 = STANDARD.encode(data);
    let mut out = String::with_capacity(b64.len() + 64 * (b64.len() / CHUNK + 2));
    let chunks: Vec<&str> = if b64.is_empty() {
        vec![""]
    } else {
        // base64 is ASCII, so byte chunks are char boundaries.
        b64.as_bytes()
            .chunks(CHUNK)
            .map(|c| std::str::from_utf8(c).expect("base64 is ASCII"))
            .collect()
    };
    let last = chunks.len() - 1;
    for (i, chunk) in chunks.iter().enumerate() {
        let more = u8::from(i < last);
        let mut cmd = String::with_capacity(chunk.len() + 96);
        if i == 0 {
            let o = if compress { ",o=z" } else { "" };
            let _ = write!(
                cmd,
                "\x1b_Ga=T,f=24{o},s={w},v={h},c={cols},r={rows},i={id},p=1,q=2,C=1,m={more};"
            );
        } else {
            let _ = write!(cmd, "\x1b_Gm={more};");
        }
        cmd.push_str(chunk);
        cmd.push_str("\x1b\\");
        push(&mut out, &cmd, tmux);
    }
    if let Some(p) = previous {
        push(&mut out, &delete(p), tmux);
    }
    out
}

/// The command that deletes image `id` and frees its data.
pub fn delete(id: u32) -> String {
    format!("\x1b_Ga=d,d=I,i={id},q=2\x1b\\")
}

/// The command that deletes every image placement of this client.
pub const DELETE_ALL: &str = "\x1b_Ga=d,d=A,q=2\x1b\\";

/// Appends `cmd` to `out`, inside tmux's passthrough when `tmux` is set.
pub fn push(out: &mut String, cmd: &str, tmux: bool) {
    if tmux {
        out.push_str("\x1bPtmux;");
        out.push_str(&cmd.replace('\x1b', "\x1b\x1b"));
        out.push_str("\x1b\\");
    } else {
        out.push_str(cmd);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read as _;

    /// Splits a sequence of APC commands into (keys, payload) pairs.
    fn commands(s: &str) -> Vec<(String, String)> {
        s.split("\x1b\\")
            .filter(|c| !c.is_empty())
            .map(|c| {
                let body = c.strip_prefix("\x1b_G").expect("APC G command");
                let (k, p) = body.split_once(';').unwrap_or((body, ""));
                (k.to_string(), p.to_string())
            })
            .collect()
    }

    const Z: Options = Options {
        compress: true,
        tmux: false,
    };
    const RAW: Options = Options {
        compress: false,
        tmux: false,
    };

    /// Noise (a 32-bit LCG), so that zlib cannot shrink it below several chunks.
    fn image(w: u32, h: u32) -> Vec<u8> {
        let mut x = 12345u32;
        (0..3 * w * h)
            .map(|_| {
                x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                (x >> 24) as u8
            })
            .collect()
    }

    #[test]
    fn chunks_decode_back_to_the_pixels() {
        let (w, h) = (97, 61);
        let rgb = image(w, h);
        let s = encode(&rgb, (w, h), (20, 10), IDS[1], Some(IDS[0]), Z);
        let cmds = commands(&s);
        let (first, _) = &cmds[0];
        for want in [
            "a=T", "f=24", "o=z", "s=97", "v=61", "c=20", "r=10", "C=1", "q=2",
        ] {
            assert!(first.split(',').any(|k| k == want), "{first} lacks {want}");
        }
        let (del, _) = cmds.last().unwrap();
        assert_eq!(del, &format!("a=d,d=I,i={},q=2", IDS[0]));
        let data = &cmds[..cmds.len() - 1];
        assert!(data.len() > 1, "the frame needs several chunks");
        let mut b64 = String::new();
        for (i, (k, p)) in data.iter().enumerate() {
            assert!(p.len() <= CHUNK && p.len() % 4 == 0 || i == data.len() - 1);
            let more = if i + 1 < data.len() { "m=1" } else { "m=0" };
            assert!(k.ends_with(more), "chunk {i}: {k}");
            b64.push_str(p);
        }
        let zipped = STANDARD.decode(b64).unwrap();
        let mut raw = Vec::new();
        flate2::read::ZlibDecoder::new(&zipped[..])
            .read_to_end(&mut raw)
            .unwrap();
        assert_eq!(raw, rgb);
    }

    #[test]
    fn uncompressed_frames_carry_the_raw_pixels() {
        let rgb = image(4, 3);
        let s = encode(&rgb, (4, 3), (2, 1), IDS[0], None, RAW);
        let cmds = commands(&s);
        assert_eq!(cmds.len(), 1);
        assert!(!cmds[0].0.contains("o=z"));
        assert_eq!(STANDARD.decode(&cmds[0].1).unwrap(), rgb);
    }

    #[test]
    fn tmux_passthrough_doubles_every_escape() {
        let rgb = image(8, 8);
        let plain = encode(&rgb, (8, 8), (4, 2), IDS[0], Some(IDS[1]), Z);
        let wrapped = encode(
            &rgb,
            (8, 8),
            (4, 2),
            IDS[0],
            Some(IDS[1]),
            Options { tmux: true, ..Z },
        );
        let mut unwrapped = String::new();
        for part in wrapped.split("\x1bPtmux;").filter(|p| !p.is_empty()) {
            let body = part.strip_suffix("\x1b\\").expect("passthrough end");
            assert!(!body.replace("\x1b\x1b", "").contains('\x1b'));
            unwrapped.push_str(&body.replace("\x1b\x1b", "\x1b"));
        }
        assert_eq!(unwrapped, plain);
    }
}
