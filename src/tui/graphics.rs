//! How frames reach the terminal: half blocks in cells, or pixels by the kitty or sixel protocol.
//!
//! `--graphics auto` (the default) asks the terminal once, before the viewer starts, with
//! ratatui-image's query (kitty graphics query, DA1 for sixel, `CSI 16 t` for the cell size in
//! pixels, and a DSR so that some reply always comes; ANCHORS.md §3.1). Kitty wins over sixel,
//! and either over half blocks. Inside tmux, `auto` does not pick kitty: a placement at the cursor
//! through tmux's passthrough lands where the outer terminal's cursor is, which tmux does not keep
//! in step; `--graphics kitty` still forces it. A forced `kitty` or `sixel` takes the cell size
//! from the terminal's window size in pixels (`TIOCGWINSZ`), or 10×20 when the terminal reports
//! none.
//!
//! Pixel frames are written into ratatui's buffer as one escape sequence in the image's top-left
//! cell; every other cell of the image is marked to be skipped, so ratatui neither draws over the
//! picture nor sends those cells.

use std::fmt;
use std::str::FromStr;

use ratatui::buffer::{Buffer, CellDiffOption};
use ratatui::layout::Rect;

/// What `--graphics` asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Choice {
    /// Ask the terminal.
    #[default]
    Auto,
    Halfblock,
    Kitty,
    Sixel,
}

impl FromStr for Choice {
    type Err = String;
    fn from_str(s: &str) -> Result<Choice, String> {
        match s {
            "auto" => Ok(Choice::Auto),
            "halfblock" | "halfblocks" => Ok(Choice::Halfblock),
            "kitty" => Ok(Choice::Kitty),
            "sixel" => Ok(Choice::Sixel),
            _ => Err(format!(
                "unknown graphics mode '{s}'; use auto, halfblock, kitty or sixel"
            )),
        }
    }
}

/// The protocol frames are sent with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Graphics {
    /// Two pixels per cell (U+2580 with foreground and background colours).
    Halfblock,
    /// Kitty graphics protocol; `compress` sends zlib streams (`o=z`).
    Kitty { compress: bool },
    /// Sixel.
    Sixel,
}

impl Graphics {
    /// Whether frames are pixel images (kitty, sixel) rather than cells.
    pub fn is_pixels(self) -> bool {
        !matches!(self, Graphics::Halfblock)
    }
}

impl fmt::Display for Graphics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Graphics::Halfblock => "halfblock",
            Graphics::Kitty { .. } => "kitty",
            Graphics::Sixel => "sixel",
        })
    }
}

/// What the viewer knows about the terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terminal {
    pub graphics: Graphics,
    /// A cell's size in pixels.
    pub cell_px: (u16, u16),
    /// Running inside tmux (kitty commands go through its passthrough).
    pub tmux: bool,
}

/// Cell size assumed when the terminal reports none.
pub const DEFAULT_CELL_PX: (u16, u16) = (10, 20);

fn in_tmux() -> bool {
    std::env::var_os("TMUX").is_some_and(|v| !v.is_empty())
        || std::env::var("TERM").is_ok_and(|t| t.starts_with("tmux"))
}

/// The cell size from the window size in pixels, if the terminal reports one.
fn ioctl_cell_px() -> Option<(u16, u16)> {
    let ws = ratatui::crossterm::terminal::window_size().ok()?;
    (ws.width > 0 && ws.height > 0 && ws.columns > 0 && ws.rows > 0)
        .then(|| (ws.width / ws.columns, ws.height / ws.rows))
        .filter(|&(w, h)| w > 0 && h > 0)
}

/// Settles `choice` against the terminal. `Auto` queries it (this reads standard input, so it
/// runs before the viewer reads any event).
pub fn detect(choice: Choice) -> Terminal {
    let tmux = in_tmux();
    let cell_px = || ioctl_cell_px().unwrap_or(DEFAULT_CELL_PX);
    match choice {
        Choice::Halfblock => Terminal {
            graphics: Graphics::Halfblock,
            cell_px: cell_px(),
            tmux,
        },
        Choice::Kitty => Terminal {
            graphics: Graphics::Kitty { compress: true },
            cell_px: cell_px(),
            tmux,
        },
        Choice::Sixel => Terminal {
            graphics: Graphics::Sixel,
            cell_px: cell_px(),
            tmux,
        },
        Choice::Auto => query(tmux).unwrap_or(Terminal {
            graphics: Graphics::Halfblock,
            cell_px: cell_px(),
            tmux,
        }),
    }
}

fn query(tmux: bool) -> Option<Terminal> {
    use ratatui_image::picker::cap_parser::QueryStdioOptions;
    use ratatui_image::picker::{Capability, Picker, ProtocolType};
    let picker = Picker::from_query_stdio_with_options(QueryStdioOptions {
        timeout_ms: 1000,
        kitty_compression: true,
        ..QueryStdioOptions::default()
    })
    .ok()?;
    let fs = picker.font_size();
    let graphics = match picker.protocol_type() {
        ProtocolType::Kitty if !tmux => Graphics::Kitty {
            compress: picker
                .capabilities()
                .contains(&Capability::KittyCompression),
        },
        ProtocolType::Sixel => Graphics::Sixel,
        _ => Graphics::Halfblock,
    };
    Some(Terminal {
        graphics,
        cell_px: (fs.width.max(1), fs.height.max(1)),
        tmux,
    })
}

/// Puts the escape sequence `seq` of a pixel image covering `area` into `buf`: the sequence in
/// the top-left cell (counted one column wide), every other cell of `area` skipped.
pub fn place(seq: &str, area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    for y in area.top()..area.bottom() {
        for x in area.left()..area.right() {
            if let Some(c) = buf.cell_mut((x, y)) {
                c.set_diff_option(CellDiffOption::Skip);
            }
        }
    }
    if let Some(c) = buf.cell_mut((area.x, area.y)) {
        c.set_symbol(seq)
            .set_diff_option(CellDiffOption::ForcedWidth(std::num::NonZeroU16::MIN));
    }
}

/// Pixel size of an image covering `cols × rows` cells of `cell_px` pixels.
pub fn pixel_size(cols: u16, rows: u16, cell_px: (u16, u16)) -> (u32, u32) {
    (
        (cols as u32 * cell_px.0 as u32).max(1),
        (rows as u32 * cell_px.1 as u32).max(1),
    )
}

/// Nearest-neighbour enlargement of `rgb` (`w × h`) by the integer `f`, cropped to `out_w ×
/// out_h` (at most `f·w × f·h`); rows past `f·h` or columns past `f·w` repeat the last one.
pub fn upscale(rgb: &[u8], (w, h): (u32, u32), f: u32, (out_w, out_h): (u32, u32)) -> Vec<u8> {
    let mut out = Vec::with_capacity(3 * out_w as usize * out_h as usize);
    for y in 0..out_h {
        let sy = (y / f).min(h - 1) as usize;
        let row = &rgb[3 * sy * w as usize..3 * (sy + 1) * w as usize];
        for x in 0..out_w {
            let sx = (x / f).min(w - 1) as usize;
            out.extend_from_slice(&row[3 * sx..3 * sx + 3]);
        }
    }
    out
}

/// The interactive quality ladder for pixel frames: while the user moves, frames are rendered at
/// `1/factor` of the pixel size (and enlarged by the terminal or by [`upscale`]); the factor
/// grows when a frame (render and encode) took longer than [`Ladder::SLOW_MS`] and shrinks when
/// one took less than [`Ladder::FAST_MS`]. Still frames are always full size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ladder {
    pub factor: u32,
}

impl Ladder {
    /// Above this (ms per moving frame) the next moving frame is coarser: 1000/90 ≈ 11 fps
    /// leaves room for the write to the terminal within the 8 fps the viewer aims at.
    pub const SLOW_MS: f64 = 90.0;
    /// Below this the next moving frame is finer (a factor step changes the cost ≈ 2–4×).
    pub const FAST_MS: f64 = 25.0;
    /// The coarsest factor.
    pub const MAX: u32 = 4;

    /// The ladder for `graphics`: pixel protocols start at half size, half blocks at full size
    /// (a cell-sized frame is already small).
    pub fn new(graphics: Graphics) -> Ladder {
        Ladder {
            factor: if graphics.is_pixels() { 2 } else { 1 },
        }
    }

    /// Adjusts the factor after a moving frame that took `ms` to render and encode.
    pub fn update(&mut self, ms: f64) {
        if ms > Self::SLOW_MS && self.factor < Self::MAX {
            self.factor += 1;
        } else if ms < Self::FAST_MS && self.factor > 1 {
            self.factor -= 1;
        }
    }

    /// The size of a moving frame whose full size is `full`.
    pub fn size(self, (w, h): (u32, u32)) -> (u32, u32) {
        (
            w.div_ceil(self.factor).max(1),
            h.div_ceil(self.factor).max(1),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_parse_and_unknown_ones_are_named() {
        assert_eq!("auto".parse(), Ok(Choice::Auto));
        assert_eq!("kitty".parse(), Ok(Choice::Kitty));
        assert_eq!("sixel".parse(), Ok(Choice::Sixel));
        assert_eq!("halfblock".parse(), Ok(Choice::Halfblock));
        let e = "iterm".parse::<Choice>().unwrap_err();
        assert!(e.contains("iterm") && e.contains("halfblock"), "{e}");
    }

    #[test]
    fn placed_images_skip_every_cell_but_the_first() {
        let mut buf = Buffer::empty(Rect::new(0, 0, 6, 4));
        place("\x1b_Gabc\x1b\\", Rect::new(1, 1, 3, 2), &mut buf);
        assert_eq!(buf[(1, 1)].symbol(), "\x1b_Gabc\x1b\\");
        assert_ne!(buf[(1, 1)].diff_option, CellDiffOption::Skip);
        for (x, y) in [(2, 1), (3, 1), (1, 2), (3, 2)] {
            assert_eq!(buf[(x, y)].diff_option, CellDiffOption::Skip, "({x},{y})");
        }
        for (x, y) in [(0, 0), (4, 1), (1, 3)] {
            assert_eq!(buf[(x, y)].diff_option, CellDiffOption::None, "({x},{y})");
        }
        place("x", Rect::new(0, 0, 0, 0), &mut buf);
    }

    #[test]
    fn upscale_repeats_pixels_and_crops() {
        // 2×2: a b / c d, enlarged ×3 and cropped to 5×4.
        let rgb = [1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4];
        let up = upscale(&rgb, (2, 2), 3, (5, 4));
        let px: Vec<u8> = up.chunks(3).map(|p| p[0]).collect();
        assert_eq!(
            px,
            [1, 1, 1, 2, 2, 1, 1, 1, 2, 2, 1, 1, 1, 2, 2, 3, 3, 3, 4, 4]
        );
        // Past the enlarged image the last row and column repeat.
        let up = upscale(&rgb, (2, 2), 1, (3, 3));
        assert_eq!(
            up.chunks(3).map(|p| p[0]).collect::<Vec<_>>(),
            [1, 2, 2, 3, 4, 4, 3, 4, 4]
        );
    }

    #[test]
    fn ladder_coarsens_slow_frames_and_refines_fast_ones() {
        let mut l = Ladder::new(Graphics::Sixel);
        assert_eq!(l.factor, 2);
        assert_eq!(Ladder::new(Graphics::Halfblock).factor, 1);
        for _ in 0..10 {
            l.update(200.0);
        }
        assert_eq!(l.factor, Ladder::MAX);
        l.update(50.0);
        assert_eq!(
            l.factor,
            Ladder::MAX,
            "between the thresholds nothing changes"
        );
        for _ in 0..10 {
            l.update(5.0);
        }
        assert_eq!(l.factor, 1);
        assert_eq!(Ladder { factor: 3 }.size((640, 400)), (214, 134));
        assert_eq!(Ladder { factor: 4 }.size((1, 1)), (1, 1));
    }
}
