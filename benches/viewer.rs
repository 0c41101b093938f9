//! What it costs to get a frame to the terminal, per encoder, on a real frame: the engine CT
//! scene (`assets/scenes/engine-dvr.toml`) rendered once at the half-block size 160×96 and at
//! the pixel size 640×416 (40×13 cells of 16×32 px, what tmux reports).
//!
//! * `halfblock`: writing 160×48 cells into a ratatui buffer (the diff and the write are
//!   measured by `bravais view --benchmark`, BENCHMARKS.md §7).
//! * `kitty_bravais` vs `kitty_ratatui_image`: bravais's encoder (RGB, zlib level 1, base64
//!   chunks) against ratatui-image 12's (`Picker::new_protocol`, which converts to RGBA and, with
//!   no probe, sends it uncompressed), both at full size.
//! * `sixel_bravais` (moving: no dithering) and `sixel_still` (dithered) vs
//!   `sixel_ratatui_image` (its protocol, dithered).
//!
//! The payload sizes are printed once before the timings. Run: `cargo bench --bench viewer`
//! (skipped without `../shared/data`).

use std::path::Path;
use std::sync::OnceLock;

use bravais::pipeline::render_plan;
use bravais::scene::Scene;
use bravais::tui::{graphics, halfblock, kitty, sixel};
use ratatui::buffer::Buffer;
use ratatui::layout::{Rect, Size};

fn main() {
    if let Some(f) = frames() {
        let k = kitty_bravais_once(f);
        let raw = kitty_ratatui_once(f);
        let s = sixel::encode(&f.px, f.px_size.0, f.px_size.1, false).unwrap();
        let sd = sixel::encode(&f.px, f.px_size.0, f.px_size.1, true).unwrap();
        eprintln!(
            "payload at {}x{}: kitty bravais {} B, kitty ratatui-image {} B, sixel {} B (dithered {} B)",
            f.px_size.0,
            f.px_size.1,
            k.len(),
            raw,
            s.len(),
            sd.len()
        );
    }
    divan::main();
}

struct Frames {
    cells: Vec<u8>,
    px: Vec<u8>,
    px_size: (u32, u32),
}

const CELLS: (u16, u16) = (40, 13);

fn frames() -> Option<&'static Frames> {
    static F: OnceLock<Option<Frames>> = OnceLock::new();
    F.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/engine-dvr.toml");
        let render = |size: [u32; 2]| -> Option<Vec<u8>> {
            let mut scene = Scene::read(&path).ok()?;
            scene.render.size = Some(size);
            match scene.plan() {
                Ok(p) => Some(render_plan(&p).image.to_srgb8()),
                Err(e) => {
                    eprintln!("engine-dvr: skipped ({e})");
                    None
                }
            }
        };
        let px_size = graphics::pixel_size(CELLS.0, CELLS.1, (16, 32));
        Some(Frames {
            cells: render([160, 96])?,
            px: render([px_size.0, px_size.1])?,
            px_size,
        })
    })
    .as_ref()
}

fn kitty_bravais_once(f: &Frames) -> String {
    let opts = kitty::Options {
        compress: true,
        tmux: false,
    };
    kitty::encode(
        &f.px,
        f.px_size,
        CELLS,
        kitty::IDS[1],
        Some(kitty::IDS[0]),
        opts,
    )
}

/// A ratatui-image picker with the cell size the frames were rendered for, so that it encodes
/// them without resizing.
fn picker() -> ratatui_image::picker::Picker {
    #[allow(deprecated)]
    ratatui_image::picker::Picker::from_fontsize(ratatui_image::FontSize::new(16, 32))
}

/// ratatui-image's `protocol` for the same frame, encoded and rendered into a buffer; returns
/// the bytes of every cell's symbol (what ratatui would send).
fn ratatui_image_once(f: &Frames, protocol: ratatui_image::picker::ProtocolType) -> usize {
    let mut picker = picker();
    picker.set_protocol_type(protocol);
    let img = image::RgbImage::from_raw(f.px_size.0, f.px_size.1, f.px.clone()).unwrap();
    let proto = picker
        .new_protocol(
            image::DynamicImage::ImageRgb8(img),
            Size::new(CELLS.0, CELLS.1),
            ratatui_image::Resize::Fit(None),
        )
        .unwrap();
    let area = Rect::new(0, 0, CELLS.0, CELLS.1);
    let mut buf = Buffer::empty(area);
    ratatui::widgets::Widget::render(ratatui_image::Image::new(&proto), area, &mut buf);
    buf.content.iter().map(|c| c.symbol().len()).sum()
}

fn kitty_ratatui_once(f: &Frames) -> usize {
    ratatui_image_once(f, ratatui_image::picker::ProtocolType::Kitty)
}

fn sixel_ratatui_once(f: &Frames) -> usize {
    ratatui_image_once(f, ratatui_image::picker::ProtocolType::Sixel)
}

#[divan::bench(sample_count = 50)]
fn halfblock(bencher: divan::Bencher) {
    let Some(f) = frames() else { return };
    let area = Rect::new(0, 0, 160, 48);
    let mut buf = Buffer::empty(area);
    bencher.bench_local(|| {
        halfblock::draw(
            &f.cells,
            160,
            96,
            area,
            &mut buf,
            halfblock::Palette::TrueColor,
        );
    });
}

#[divan::bench(sample_count = 30)]
fn kitty_bravais(bencher: divan::Bencher) {
    let Some(f) = frames() else { return };
    bencher.bench_local(|| kitty_bravais_once(f).len());
}

#[divan::bench(sample_count = 30)]
fn kitty_ratatui_image(bencher: divan::Bencher) {
    let Some(f) = frames() else { return };
    bencher.bench_local(|| kitty_ratatui_once(f));
}

#[divan::bench(sample_count = 20)]
fn sixel_bravais(bencher: divan::Bencher) {
    let Some(f) = frames() else { return };
    bencher.bench_local(|| {
        sixel::encode(&f.px, f.px_size.0, f.px_size.1, false)
            .unwrap()
            .len()
    });
}

#[divan::bench(sample_count = 20)]
fn sixel_still(bencher: divan::Bencher) {
    let Some(f) = frames() else { return };
    bencher.bench_local(|| {
        sixel::encode(&f.px, f.px_size.0, f.px_size.1, true)
            .unwrap()
            .len()
    });
}

#[divan::bench(sample_count = 20)]
fn sixel_ratatui_image(bencher: divan::Bencher) {
    let Some(f) = frames() else { return };
    bencher.bench_local(|| sixel_ratatui_once(f));
}
