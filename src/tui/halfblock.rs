//! Half-block frames: two image pixels per terminal cell.
//!
//! Each cell shows `▀` (U+2580, UPPER HALF BLOCK) with the upper pixel as its foreground colour
//! and the lower pixel as its background, so an image of `w × 2h` pixels fills `w × h` cells with
//! roughly square pixels. The cells are written straight into ratatui's [`Buffer`], whose diff
//! against the previous frame sends only the cells that changed (ANCHORS.md §3.2: a full
//! repaint at 160×48 cells is about 250 KB, a diff of a still frame nothing).
//!
//! Without truecolour ([`super::colors`] decides) colours are mapped to the xterm 256-colour
//! palette: the 6×6×6 cube (levels 0, 95, 135, 175, 215, 255) or the 24-step grey ramp,
//! whichever is nearer in sRGB.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;

/// How colours are sent to the terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Palette {
    /// 24-bit colour (`ESC[38;2;r;g;bm`).
    TrueColor,
    /// The xterm 256-colour palette (`ESC[38;5;nm`).
    Indexed256,
}

impl Palette {
    /// The terminal colour for an sRGB8 pixel.
    pub fn color(self, [r, g, b]: [u8; 3]) -> Color {
        match self {
            Palette::TrueColor => Color::Rgb(r, g, b),
            Palette::Indexed256 => Color::Indexed(xterm256([r, g, b])),
        }
    }
}

/// Cube levels of the xterm 256-colour palette.
const LEVELS: [u8; 6] = [0, 95, 135, 175, 215, 255];

/// Index of the nearest cube level to `v`.
fn level(v: u8) -> usize {
    (0..6)
        .min_by_key(|&i| (LEVELS[i] as i32 - v as i32).abs())
        .unwrap_or(0)
}

/// The nearest xterm-256 colour (cube 16–231 or grey ramp 232–255) by squared sRGB distance.
pub fn xterm256(c: [u8; 3]) -> u8 {
    let d2 = |a: [u8; 3]| -> i32 { (0..3).map(|k| (a[k] as i32 - c[k] as i32).pow(2)).sum() };
    let q = c.map(level);
    let cube = [LEVELS[q[0]], LEVELS[q[1]], LEVELS[q[2]]];
    let cube_index = 16 + 36 * q[0] + 6 * q[1] + q[2];
    // grey ramp 232 + i has value 8 + 10 i
    let mean = (c[0] as i32 + c[1] as i32 + c[2] as i32) / 3;
    let gi = ((mean - 8 + 5) / 10).clamp(0, 23);
    let gv = (8 + 10 * gi) as u8;
    if d2([gv; 3]) < d2(cube) {
        (232 + gi) as u8
    } else {
        cube_index as u8
    }
}

/// Writes an sRGB8 RGB image (`3·w·h` bytes, row-major) into `area` of `buf`, two pixel rows per
/// cell row, starting at the image's top-left; cells beyond the image are left as they are.
pub fn draw(rgb: &[u8], w: u32, h: u32, area: Rect, buf: &mut Buffer, palette: Palette) {
    debug_assert_eq!(rgb.len(), 3 * w as usize * h as usize);
    let px = |x: u32, y: u32| -> [u8; 3] {
        let i = 3 * (y as usize * w as usize + x as usize);
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    let cols = (area.width as u32).min(w);
    let rows = (area.height as u32).min(h.div_ceil(2));
    for cy in 0..rows {
        for cx in 0..cols {
            let top = px(cx, 2 * cy);
            let bottom = if 2 * cy + 1 < h {
                px(cx, 2 * cy + 1)
            } else {
                [0, 0, 0]
            };
            if let Some(cell) = buf.cell_mut((area.x + cx as u16, area.y + cy as u16)) {
                cell.set_symbol("▀")
                    .set_fg(palette.color(top))
                    .set_bg(palette.color(bottom));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_pixels_per_cell_top_as_foreground() {
        // 2×4 image: column 0 red over green over blue over white; column 1 grey.
        let mut rgb = Vec::new();
        for y in 0..4 {
            for x in 0..2 {
                let c = if x == 1 {
                    [128, 128, 128]
                } else {
                    [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]][y]
                };
                rgb.extend(c);
            }
        }
        let area = Rect::new(0, 0, 5, 3);
        let mut buf = Buffer::empty(area);
        draw(&rgb, 2, 4, area, &mut buf, Palette::TrueColor);
        let c = &buf[(0, 0)];
        assert_eq!(c.symbol(), "▀");
        assert_eq!((c.fg, c.bg), (Color::Rgb(255, 0, 0), Color::Rgb(0, 255, 0)));
        let c = &buf[(0, 1)];
        assert_eq!(
            (c.fg, c.bg),
            (Color::Rgb(0, 0, 255), Color::Rgb(255, 255, 255))
        );
        assert_eq!(buf[(1, 1)].fg, Color::Rgb(128, 128, 128));
        // beyond the image: untouched
        assert_eq!(buf[(2, 0)].symbol(), " ");
        assert_eq!(buf[(0, 2)].symbol(), " ");
    }

    #[test]
    fn palette_256_picks_cube_and_grey_entries() {
        assert_eq!(xterm256([0, 0, 0]), 16);
        assert_eq!(xterm256([255, 255, 255]), 231);
        assert_eq!(xterm256([255, 0, 0]), 196);
        assert_eq!(xterm256([128, 128, 128]), 244); // grey ramp 8 + 10·12 = 128
        assert_eq!(xterm256([0, 95, 135]), 16 + 6 + 2);
        assert_eq!(Palette::Indexed256.color([255, 0, 0]), Color::Indexed(196));
    }

    #[test]
    fn tiny_areas_do_not_panic() {
        let rgb = vec![10u8; 3 * 4 * 6];
        for (w, h) in [(1, 1), (0, 0), (1, 0), (3, 1)] {
            let area = Rect::new(0, 0, w, h);
            let mut buf = Buffer::empty(area);
            draw(&rgb, 4, 6, area, &mut buf, Palette::TrueColor);
        }
    }
}
