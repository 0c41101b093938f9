//! Sixel frames, for the terminals that show sixels but not kitty images (xterm `-ti vt340`,
//! foot, mlterm, Windows Terminal, Konsole; ANCHORS.md §3.1).
//!
//! Sixel images are palette images of at most 256 colours, drawn in bands of six pixel rows. The
//! palette and the indices come from icy_sixel (Wu's quantiser); Floyd–Steinberg dithering is
//! used only for still frames, since dithering patterns change with every camera move and make
//! the moving frames shimmer. Inside tmux the sequence is sent as it is: tmux 3.4 and later,
//! built with sixel support, draws sixels itself.

use icy_sixel::{EncodeOptions, sixel_encode};

/// Encodes `rgb` (`w × h` sRGB8 pixels) as a sixel sequence (`ESC P … q … ESC \`). `dither`
/// turns on Floyd–Steinberg error diffusion (icy_sixel's default strength, 7/8).
pub fn encode(rgb: &[u8], w: u32, h: u32, dither: bool) -> Result<String, String> {
    debug_assert_eq!(rgb.len(), 3 * w as usize * h as usize);
    let mut rgba = Vec::with_capacity(4 * w as usize * h as usize);
    for p in rgb.chunks_exact(3) {
        rgba.extend_from_slice(&[p[0], p[1], p[2], 255]);
    }
    let opts = EncodeOptions {
        diffusion: if dither {
            EncodeOptions::default().diffusion
        } else {
            0.0
        },
        ..EncodeOptions::default()
    };
    sixel_encode(&rgba, w as usize, h as usize, &opts).map_err(|e| format!("sixel: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_back_to_the_image_within_the_palette_error() {
        // A smooth two-axis gradient of 10 × 17 colours (a channel swap or a shifted row would
        // show as errors of 100 and more).
        let (w, h) = (40u32, 17u32);
        let mut rgb = Vec::new();
        for y in 0..h {
            for x in 0..w {
                rgb.extend_from_slice(&[(x / 4 * 25) as u8, (y * 15) as u8, 128]);
            }
        }
        let s = encode(&rgb, w, h, false).unwrap();
        assert!(s.starts_with("\x1bP") && s.ends_with("\x1b\\"), "{s:.20?}");
        let img = icy_sixel::SixelImage::decode(s.as_bytes()).unwrap();
        // The decoder fills the last six-row band.
        assert_eq!(img.width, w as usize);
        assert_eq!(img.height, (h as usize).div_ceil(6) * 6);
        let (mut worst, mut sum) = (0i32, 0i64);
        for (i, p) in rgb.chunks_exact(3).enumerate() {
            for (c, &v) in p.iter().enumerate() {
                let e = (img.pixels[4 * i + c] as i32 - v as i32).abs();
                worst = worst.max(e);
                sum += e as i64;
            }
        }
        // Wu's quantiser splits colour space into boxes by variance, so even with fewer colours
        // than palette entries some pixels share a box with a neighbour (measured: mean 2.4,
        // max 46 of 255).
        let mean = sum as f64 / rgb.len() as f64;
        assert!(mean <= 4.0 && worst <= 64, "mean {mean:.2}, max {worst}");
    }

    #[test]
    fn still_frames_dither_and_moving_frames_do_not() {
        let (w, h) = (64u32, 12u32);
        // 64·12 distinct colours: more than the palette holds.
        let rgb: Vec<u8> = (0..w * h)
            .flat_map(|i| [(i % 256) as u8, (i / 3 % 256) as u8, (i * 5 % 256) as u8])
            .collect();
        let plain = encode(&rgb, w, h, false).unwrap();
        let dithered = encode(&rgb, w, h, true).unwrap();
        assert_ne!(plain, dithered);
    }
}
