//! Orientation letters on a saved render (`--labels`): each edge of the image carries the
//! anatomical direction it points to ([`super::anatomy::edge_letters`]), drawn in the embedded
//! DejaVu Sans (the study's font, [`crate::study::draw`]) in yellow with a dark outline, so that
//! it reads on any background, at the middle of each edge.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::compare::Rgb8;
use crate::study::draw::{FONT, label};

/// Draws `letters` (`[left, right, top, bottom]`) onto `img`; the font scales with the image
/// (a 20th of its smaller side, at least 9 pixels). Empty letters are skipped.
pub fn draw(img: &mut Rgb8, letters: &[String; 4]) -> Result<(), String> {
    let (w, h) = (img.width as i32, img.height as i32);
    let size = (w.min(h) / 20).max(9);
    let pad = size / 3 + 1;
    label(img, |root| {
        let spots = [
            (pad, h / 2, HPos::Left, VPos::Center),
            (w - 1 - pad, h / 2, HPos::Right, VPos::Center),
            (w / 2, pad, HPos::Center, VPos::Top),
            (w / 2, h - 1 - pad, HPos::Center, VPos::Bottom),
        ];
        for (text, &(x, y, hp, vp)) in letters.iter().zip(&spots) {
            if text.is_empty() {
                continue;
            }
            let style = |c: RGBColor| (FONT, size).into_font().color(&c).pos(Pos::new(hp, vp));
            // a one-pixel dark outline, then the letter
            for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                root.draw_text(text, &style(RGBColor(0, 0, 0)), (x + dx, y + dy))
                    .map_err(|e| e.to_string())?;
            }
            root.draw_text(text, &style(RGBColor(255, 220, 0)), (x, y))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letters_land_on_their_edges() {
        let mut img = Rgb8::filled(200, 100, [0, 0, 0]);
        let none = String::new();
        draw(&mut img, &["R".into(), none.clone(), none.clone(), none]).unwrap();
        // yellow pixels only in the left part of the image, around its middle row
        let yellow: Vec<(u32, u32)> = (0..100)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let i = 3 * (y * 200 + x) as usize;
                img.data[i] > 200 && img.data[i + 1] > 150 && img.data[i + 2] < 80
            })
            .collect();
        assert!(!yellow.is_empty());
        assert!(yellow.iter().all(|&(x, y)| x < 30 && (30..70).contains(&y)));
    }
}
