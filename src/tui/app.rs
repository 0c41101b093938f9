//! The viewer's state: what the user changed, and how it is drawn (image, status bar, help).
//!
//! Keys follow terminal tools (less, htop, lazygit): arrows or `hjkl` move, `q`/Esc quit, `?`
//! toggles help. Every key maps to an [`Action`]; the event loop ([`super::run`]) turns
//! actions into render requests, so the state can be tested without a terminal.

use std::time::Duration;

use ratatui::Frame;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Clear, Paragraph};

use super::graphics::{self, Graphics};
use super::halfblock::{self, Palette};
use crate::lattice::Lattice;
use crate::recon::FilterKind;
use crate::render::presets;
use crate::render::slice::SlicePlane;
use crate::render::{Camera, Domain, Mode, TransferFunction};

/// Degrees per orbit key press.
pub const ORBIT_STEP: f32 = 7.5;
/// Distance factor per zoom step.
pub const ZOOM_STEP: f32 = 1.1;
/// The shortest time between two frames of a 4D volume while playing (at most 10 per second).
pub const PLAY_INTERVAL: Duration = Duration::from_millis(100);

/// What a key asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Nothing changed.
    None,
    /// Only the overlay or status changed: redraw, no new frame.
    Redraw,
    /// The view changed: render a new frame.
    Render,
    /// Save the current view as a full-resolution PNG.
    Save,
    /// Leave the viewer.
    Quit,
}

/// The key help, as shown on `?` (key, meaning).
pub const HELP: [(&str, &str); 19] = [
    ("← → ↑ ↓ / h l k j", "orbit (azimuth, elevation)"),
    ("mouse drag", "orbit"),
    ("+ - / wheel", "zoom in, out"),
    ("f", "next filter valid on this lattice"),
    ("m", "next mode (dvr, mip, minip, average, iso, slice)"),
    (
        ", .",
        "slice: move the plane back, forward by one sample spacing",
    ),
    (
        "n",
        "slice: next plane normal (x, y, z: faced head-on; then the view direction)",
    ),
    ("( )", "4D volume: previous, next frame"),
    ("space", "4D volume: play, pause the frames"),
    ("t", "next transfer-function preset"),
    ("[ ]", "iso value (iso mode) or value window down, up"),
    ("{ }", "value window narrower, wider"),
    ("s", "shading on/off"),
    ("< >", "step smaller, larger"),
    ("r", "reset the camera"),
    ("p", "save the view as a full-resolution PNG"),
    ("?", "this help"),
    ("q Esc Ctrl-C", "quit"),
    ("", "moving: quick frames; still: full quality"),
];

/// The frame on screen: sRGB8 pixels, and for kitty/sixel the escape sequence with the cells
/// it covers.
#[derive(Clone, Debug)]
pub struct Shown {
    pub rgb: Vec<u8>,
    pub width: u32,
    pub height: u32,
    pub pixels: Option<(String, u16, u16)>,
}

/// The viewer state.
#[derive(Clone, Debug)]
pub struct App {
    pub lattice: Lattice,
    pub camera: Camera,
    pub home: Camera,
    pub filters: Vec<FilterKind>,
    pub filter: FilterKind,
    pub mode: Mode,
    pub iso: f32,
    pub shading: bool,
    pub step: f32,
    pub help: bool,
    /// A message for the status bar (for example where a PNG was saved).
    pub message: Option<String>,
    /// Last frame: ms to render, samples per ray, bytes sent to the terminal.
    pub frame_ms: f64,
    pub samples_per_ray: f64,
    pub bytes_per_frame: usize,
    pub fps: f64,
    /// Milliseconds spent encoding the last kitty/sixel frame.
    pub encode_ms: f64,
    /// The reduced-resolution factor of the last frame (1: full resolution).
    pub factor: u32,
    /// The frame to show.
    pub image: Option<Shown>,
    pub palette: Palette,
    pub graphics: Graphics,
    /// A cell's size in pixels (for kitty and sixel frames).
    pub cell_px: (u16, u16),
    /// Transfer-function presets (the scene's own first) and the one in use.
    pub presets: Vec<(String, TransferFunction)>,
    pub preset: usize,
    /// The value window the preset is stretched onto (see [`presets::windowed`]).
    pub window: (f32, f32),
    /// The plane slice mode shows.
    pub slice: SlicePlane,
    /// The frame of a 4D volume shown, of how many (1 for a 3D volume).
    pub frame: usize,
    pub frame_count: usize,
    /// Whether the frames play.
    pub playing: bool,
    /// The volume's box (to move the slice by one spacing and face it); `None` in tests that
    /// have none, where the plane moves by 1 % of the box.
    pub domain: Option<Domain>,
}

impl App {
    /// A viewer on `lattice` starting at `camera` with `filter` and `mode`.
    pub fn new(lattice: Lattice, camera: Camera, filter: FilterKind, mode: Mode) -> App {
        let filters = FilterKind::on_lattice(lattice).collect();
        App {
            lattice,
            camera,
            home: camera,
            filters,
            filter,
            mode,
            iso: 0.5,
            shading: true,
            step: 0.5,
            help: false,
            message: None,
            frame_ms: 0.0,
            samples_per_ray: 0.0,
            bytes_per_frame: 0,
            fps: 0.0,
            encode_ms: 0.0,
            factor: 1,
            image: None,
            palette: Palette::TrueColor,
            graphics: Graphics::Halfblock,
            cell_px: graphics::DEFAULT_CELL_PX,
            presets: presets::builtin()
                .into_iter()
                .map(|(n, tf)| (n.to_string(), tf))
                .collect(),
            preset: 0,
            window: (0.0, 1.0),
            slice: SlicePlane::default(),
            domain: None,
            frame: 0,
            frame_count: 1,
            playing: false,
        }
    }

    /// Puts the scene's own transfer function first among the presets, and selects it.
    pub fn with_scene_transfer(mut self, tf: TransferFunction) -> App {
        self.presets.insert(0, ("scene".to_string(), tf));
        self.preset = 0;
        self
    }

    /// The transfer function in use: the preset stretched onto the window.
    pub fn transfer(&self) -> TransferFunction {
        let tf = &self.presets[self.preset].1;
        presets::windowed(tf, self.window.0, self.window.1).unwrap_or_else(|_| tf.clone())
    }

    /// Applies one key press.
    pub fn key(&mut self, k: KeyEvent) -> Action {
        let ctrl = k.modifiers.contains(KeyModifiers::CONTROL);
        match k.code {
            KeyCode::Char('c') if ctrl => Action::Quit,
            KeyCode::Char('q') | KeyCode::Esc => {
                if self.help && k.code == KeyCode::Esc {
                    self.help = false;
                    Action::Redraw
                } else {
                    Action::Quit
                }
            }
            KeyCode::Char('?') => {
                self.help = !self.help;
                Action::Redraw
            }
            KeyCode::Left | KeyCode::Char('h') => self.orbit(-ORBIT_STEP, 0.0),
            KeyCode::Right | KeyCode::Char('l') => self.orbit(ORBIT_STEP, 0.0),
            KeyCode::Up | KeyCode::Char('k') => self.orbit(0.0, ORBIT_STEP),
            KeyCode::Down | KeyCode::Char('j') => self.orbit(0.0, -ORBIT_STEP),
            KeyCode::Char('+') | KeyCode::Char('=') => self.zoom(1.0 / ZOOM_STEP),
            KeyCode::Char('-') => self.zoom(ZOOM_STEP),
            KeyCode::Char('f') => {
                let i = self.filters.iter().position(|&f| f == self.filter);
                let next = i.map_or(0, |i| (i + 1) % self.filters.len());
                self.filter = self.filters[next];
                Action::Render
            }
            KeyCode::Char('m') => {
                let i = Mode::ALL.iter().position(|&m| m == self.mode).unwrap_or(0);
                self.mode = Mode::ALL[(i + 1) % Mode::ALL.len()];
                Action::Render
            }
            KeyCode::Char('t') => {
                self.preset = (self.preset + 1) % self.presets.len();
                self.message = Some(format!("transfer function {}", self.presets[self.preset].0));
                self.render_unless_iso()
            }
            KeyCode::Char('[') if self.mode == Mode::Iso => self.nudge_iso(-0.02),
            KeyCode::Char(']') if self.mode == Mode::Iso => self.nudge_iso(0.02),
            KeyCode::Char('[') => self.move_window(-0.02),
            KeyCode::Char(']') => self.move_window(0.02),
            KeyCode::Char('{') => self.scale_window(1.0 / 1.25),
            KeyCode::Char('}') => self.scale_window(1.25),
            KeyCode::Char('s') => {
                self.shading = !self.shading;
                Action::Render
            }
            KeyCode::Char('<') => self.scale_step(1.0 / 1.25),
            KeyCode::Char('>') => self.scale_step(1.25),
            KeyCode::Char('r') => {
                self.camera = self.home;
                Action::Render
            }
            KeyCode::Char('p') => Action::Save,
            KeyCode::Char(',') if self.mode == Mode::Slice => self.move_slice(-1.0),
            KeyCode::Char('.') if self.mode == Mode::Slice => self.move_slice(1.0),
            KeyCode::Char('n') if self.mode == Mode::Slice => self.next_slice_normal(),
            KeyCode::Char('(') => self.step_frame(-1),
            KeyCode::Char(')') => self.step_frame(1),
            KeyCode::Char(' ') => {
                if self.frame_count > 1 {
                    self.playing = !self.playing;
                    self.message = Some(if self.playing { "playing" } else { "paused" }.into());
                } else {
                    self.message = Some("the volume has one frame".into());
                }
                Action::Redraw
            }
            _ => Action::None,
        }
    }

    /// Orbits by `da` degrees of azimuth and `de` of elevation (elevation kept within ±89°).
    pub fn orbit(&mut self, da: f32, de: f32) -> Action {
        self.camera.azimuth_deg = (self.camera.azimuth_deg + da).rem_euclid(360.0);
        self.camera.elevation_deg = (self.camera.elevation_deg + de).clamp(-89.0, 89.0);
        Action::Render
    }

    /// Multiplies the eye distance by `f` (kept within 0.2 to 50 bounding radii).
    pub fn zoom(&mut self, f: f32) -> Action {
        self.camera.distance = (self.camera.distance * f).clamp(0.2, 50.0);
        Action::Render
    }

    /// Shows the frame `d` after the current one (wrapping around) of a 4D volume.
    pub fn step_frame(&mut self, d: isize) -> Action {
        if self.frame_count <= 1 {
            self.message = Some("the volume has one frame".into());
            return Action::Redraw;
        }
        let n = self.frame_count as isize;
        self.frame = (self.frame as isize + d).rem_euclid(n) as usize;
        Action::Render
    }

    /// Moves the slice by `steps` CC-equivalent sample spacings along its normal (1 % of the
    /// box without a domain), within the box.
    fn move_slice(&mut self, steps: f32) -> Action {
        self.slice = match &self.domain {
            Some(d) => self.slice.moved(d, steps * d.h_cc),
            None => SlicePlane {
                position: (self.slice.position + 0.01 * steps).clamp(0.0, 1.0),
                ..self.slice
            },
        };
        self.message = Some(format!("slice at {:.3}", self.slice.position));
        Action::Render
    }

    /// The next slice normal: x, y, z (each faced head-on, which becomes the home view), then
    /// the current view direction (an oblique plane through the same position), then x again.
    fn next_slice_normal(&mut self) -> Action {
        let next = match self.slice.aligned_axis() {
            Some(a) if a < 2 => Some(a + 1),
            Some(_) => None,
            None => Some(0),
        };
        match (next, &self.domain) {
            (Some(a), d) => {
                self.slice.normal = glam::Vec3::AXES[a];
                if let Some(d) = d {
                    self.camera = crate::render::camera::facing(self.slice.normal, d);
                    self.home = self.camera;
                }
                self.message = Some(format!("slice normal {}", ["x", "y", "z"][a]));
            }
            (None, d) => {
                let forward = match d {
                    Some(d) => self.camera.view(d, 1, 1).forward,
                    None => -self.camera.orbit_direction(),
                };
                self.slice.normal = forward.normalize();
                let n = self.slice.normal;
                self.message = Some(format!(
                    "slice normal {:.2},{:.2},{:.2} (the view direction)",
                    n.x, n.y, n.z
                ));
            }
        }
        Action::Render
    }

    fn nudge_iso(&mut self, d: f32) -> Action {
        self.iso = (self.iso + d).clamp(0.0, 1.0);
        self.message = Some(format!("iso {:.2}", self.iso));
        Action::Render
    }

    /// Iso mode shows no transfer function: only the status changes.
    fn render_unless_iso(&self) -> Action {
        if self.mode == Mode::Iso {
            Action::Redraw
        } else {
            Action::Render
        }
    }

    fn window_message(&mut self) {
        self.message = Some(format!("window {:.2}..{:.2}", self.window.0, self.window.1));
    }

    /// Shifts the value window by `d` (its centre kept within `[0, 1]`).
    fn move_window(&mut self, d: f32) -> Action {
        let (lo, hi) = self.window;
        let c = ((lo + hi) / 2.0 + d).clamp(0.0, 1.0);
        let half = (hi - lo) / 2.0;
        self.window = (c - half, c + half);
        self.window_message();
        self.render_unless_iso()
    }

    /// Scales the value window's width by `f` about its centre (width kept within 0.02 to 4).
    fn scale_window(&mut self, f: f32) -> Action {
        let (lo, hi) = self.window;
        let c = (lo + hi) / 2.0;
        let half = ((hi - lo) * f).clamp(0.02, 4.0) / 2.0;
        self.window = (c - half, c + half);
        self.window_message();
        self.render_unless_iso()
    }

    fn scale_step(&mut self, f: f32) -> Action {
        self.step = (self.step * f).clamp(0.05, 4.0);
        Action::Render
    }

    /// The one-line status: lattice, filter, mode, transfer function (or isovalue), step, the
    /// last message, then fps, ms per frame (render, and encode for kitty/sixel, with the
    /// ladder's factor while moving), samples per ray and bytes sent per frame.
    pub fn status(&self) -> String {
        let tf = match self.mode {
            Mode::Iso => format!(" {:.2}", self.iso),
            Mode::Slice => {
                let n = self.slice.normal;
                let normal = match self.slice.aligned_axis() {
                    Some(a) => ["x", "y", "z"][a].to_string(),
                    None => format!("{:.2},{:.2},{:.2}", n.x, n.y, n.z),
                };
                format!(
                    " {normal} at {:.3} tf {}",
                    self.slice.position, self.presets[self.preset].0
                )
            }
            _ => format!(" tf {}", self.presets[self.preset].0),
        };
        let encode = if self.graphics.is_pixels() {
            format!(" +{:.1} ms {}", self.encode_ms, self.graphics)
        } else {
            String::new()
        };
        let factor = if self.factor > 1 {
            format!(" 1/{}", self.factor)
        } else {
            String::new()
        };
        let mut s = format!(
            " {} {} {}{tf}{} step {:.2}",
            self.lattice,
            self.filter,
            self.mode,
            if self.shading { " shaded" } else { "" },
            self.step,
        );
        if self.frame_count > 1 {
            s.push_str(&format!(
                " frame {}/{}{}",
                self.frame,
                self.frame_count,
                if self.playing { " ▶" } else { "" }
            ));
        }
        // The message comes before the costs, so a narrow terminal still shows it.
        if let Some(m) = &self.message {
            s.push_str(" | ");
            s.push_str(m);
        }
        s.push_str(&format!(
            " | {:.1} fps {:.1} ms{encode}{factor} | {:.1} samples/ray | {} B/frame | ? help",
            self.fps, self.frame_ms, self.samples_per_ray, self.bytes_per_frame,
        ));
        s
    }

    /// The image area and the status line of a terminal of size `area`.
    pub fn layout(area: Rect) -> (Rect, Rect) {
        let [image, status] =
            Layout::vertical([Constraint::Min(0), Constraint::Length(1)]).areas(area);
        (image, status)
    }

    /// Pixels a full-quality frame needs to fill the image area of a terminal of size `area`
    /// (half blocks: one per cell column, two per cell row; kitty and sixel: the cells' pixels,
    /// for sixel down to whole six-row bands), at least 1×1.
    pub fn frame_size(&self, area: Rect) -> (u32, u32) {
        let (image, _) = App::layout(area);
        if self.graphics.is_pixels() {
            let (w, h) = graphics::pixel_size(image.width, image.height, self.cell_px);
            if self.graphics == Graphics::Sixel {
                // Whole six-row bands: terminals draw a partial last band in full, which would
                // spill onto the status bar.
                (w, (h - h % 6).max(6))
            } else {
                (w, h)
            }
        } else {
            (
                (image.width as u32).max(1),
                (2 * image.height as u32).max(1),
            )
        }
    }

    /// Draws the image, the status bar and (when on) the help. A kitty or sixel frame is placed
    /// only when it was encoded for the current image area and the help is off (pixels would
    /// hide the help).
    pub fn draw(&self, f: &mut Frame) {
        let (image, status) = App::layout(f.area());
        match &self.image {
            Some(Shown {
                pixels: Some((seq, cols, rows)),
                ..
            }) if !self.help && (*cols, *rows) == (image.width, image.height) => {
                graphics::place(seq, image, f.buffer_mut());
            }
            Some(Shown {
                pixels: Some(_), ..
            }) => {}
            Some(Shown {
                rgb, width, height, ..
            }) => halfblock::draw(rgb, *width, *height, image, f.buffer_mut(), self.palette),
            None => {}
        }
        f.render_widget(
            Paragraph::new(self.status()).style(Style::new().fg(Color::Black).bg(Color::Gray)),
            status,
        );
        if self.help {
            let lines: Vec<Line> = HELP
                .iter()
                .map(|(k, v)| Line::from(format!("{k:>18}  {v}")))
                .collect();
            let w = 64.min(image.width);
            let h = (HELP.len() as u16 + 2).min(image.height);
            let r = Rect::new(
                image.x + (image.width - w) / 2,
                image.y + (image.height - h) / 2,
                w,
                h,
            );
            f.render_widget(Clear, r);
            f.render_widget(
                Paragraph::new(lines).block(Block::bordered().title(" bravais view: keys ")),
                r,
            );
        }
    }
}

/// How long after the last input the full-quality frame is rendered.
pub const IDLE: Duration = Duration::from_millis(250);

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use ratatui::crossterm::event::KeyEvent;

    fn app() -> App {
        App::new(
            Lattice::Bcc,
            Camera::default(),
            FilterKind::DcSpline,
            Mode::Iso,
        )
    }

    fn shown(rgb: Vec<u8>, width: u32, height: u32) -> Shown {
        Shown {
            rgb,
            width,
            height,
            pixels: None,
        }
    }

    fn key(c: char) -> KeyEvent {
        KeyEvent::from(KeyCode::Char(c))
    }

    fn screen(app: &App, w: u16, h: u16) -> String {
        let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
        t.draw(|f| app.draw(f)).unwrap();
        let buf = t.backend().buffer().clone();
        (0..h)
            .map(|y| (0..w).map(|x| buf[(x, y)].symbol()).collect::<String>())
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn status_bar_names_the_view_and_the_costs() {
        let mut a = app();
        a.frame_ms = 12.5;
        a.fps = 30.0;
        a.samples_per_ray = 41.0;
        a.bytes_per_frame = 1234;
        let s = screen(&a, 160, 10);
        let last = s.lines().last().unwrap();
        for want in [
            "bcc",
            "dc-spline",
            "iso",
            "step 0.50",
            "30.0 fps",
            "12.5 ms",
            "41.0 samples/ray",
            "1234 B/frame",
            "? help",
        ] {
            assert!(last.contains(want), "status bar {last:?} lacks {want:?}");
        }
    }

    #[test]
    fn image_fills_the_area_above_the_status_bar() {
        let mut a = app();
        let (w, h) = a.frame_size(Rect::new(0, 0, 20, 6));
        assert_eq!((w, h), (20, 10));
        a.image = Some(shown(vec![200; 3 * (w * h) as usize], w, h));
        let mut t = Terminal::new(TestBackend::new(20, 6)).unwrap();
        t.draw(|f| a.draw(f)).unwrap();
        let buf = t.backend().buffer();
        for y in 0..5 {
            assert_eq!(buf[(0, y)].symbol(), "▀");
            assert_eq!(buf[(19, y)].fg, Color::Rgb(200, 200, 200));
        }
        assert_ne!(buf[(0, 5)].symbol(), "▀", "status row is text");
    }

    #[test]
    fn help_overlay_toggles_and_lists_the_keys() {
        let mut a = app();
        assert_eq!(a.key(key('?')), Action::Redraw);
        let s = screen(&a, 100, 24);
        for want in [
            "keys",
            "orbit",
            "next filter",
            "full-resolution PNG",
            "quit",
        ] {
            assert!(s.contains(want), "help lacks {want:?}:\n{s}");
        }
        assert_eq!(a.key(KeyEvent::from(KeyCode::Esc)), Action::Redraw);
        assert!(!screen(&a, 100, 24).contains("next filter"));
        assert_eq!(a.key(KeyEvent::from(KeyCode::Esc)), Action::Quit);
    }

    #[test]
    fn keys_change_the_view() {
        let mut a = app();
        let az = a.camera.azimuth_deg;
        assert_eq!(a.key(KeyEvent::from(KeyCode::Right)), Action::Render);
        assert_eq!(a.camera.azimuth_deg, az + ORBIT_STEP);
        a.key(key('h'));
        assert_eq!(a.camera.azimuth_deg, az);
        for _ in 0..30 {
            a.key(key('k'));
        }
        assert_eq!(a.camera.elevation_deg, 89.0);
        let d = a.camera.distance;
        a.key(key('+'));
        assert!(a.camera.distance < d);
        a.key(key('r'));
        assert_eq!(a.camera.distance, d);
        assert_eq!(a.camera.elevation_deg, a.home.elevation_deg);
        // filters valid on BCC, cycling
        let offered: Vec<_> = FilterKind::on_lattice(Lattice::Bcc).collect();
        let mut seen: Vec<_> = (0..offered.len())
            .map(|_| {
                a.key(key('f'));
                a.filter
            })
            .collect();
        seen.sort_by_key(|f| *f as usize);
        assert_eq!(
            seen, offered,
            "every BCC filter of the table, once per cycle"
        );
        a.key(key('m'));
        assert_eq!(a.mode, Mode::Slice);
        a.key(key('m'));
        assert_eq!(a.mode, Mode::Dvr);
        a.key(key('s'));
        assert!(!a.shading);
        a.key(key('>'));
        assert!(a.step > 0.5);
        assert_eq!(a.key(key('p')), Action::Save);
        assert_eq!(a.key(key('q')), Action::Quit);
        let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
        assert_eq!(a.key(ctrl_c), Action::Quit);
    }

    #[test]
    fn tiny_terminals_draw_without_panicking() {
        let mut a = app();
        a.help = true;
        for (w, h) in [(1, 1), (2, 1), (1, 3), (5, 2), (0, 0)] {
            let (fw, fh) = a.frame_size(Rect::new(0, 0, w, h));
            a.image = Some(shown(vec![9; 3 * (fw * fh) as usize], fw, fh));
            let mut t = Terminal::new(TestBackend::new(w.max(1), h.max(1))).unwrap();
            t.draw(|f| a.draw(f)).unwrap();
        }
    }

    #[test]
    fn presets_and_the_value_window_follow_the_keys() {
        let scene_tf = TransferFunction::ramp(0.2, 0.8).unwrap();
        let mut a = app().with_scene_transfer(scene_tf.clone());
        a.mode = Mode::Dvr;
        assert_eq!(
            a.transfer(),
            scene_tf,
            "the scene's own function comes first"
        );
        assert!(a.status().contains("tf scene"), "{}", a.status());
        assert_eq!(a.key(key('t')), Action::Render);
        assert!(a.status().contains("tf grey"), "{}", a.status());
        assert_eq!(a.transfer(), presets::builtin()[0].1);
        // ] moves the window up in DVR ...
        assert_eq!(a.key(key(']')), Action::Render);
        assert!((a.window.0 - 0.02).abs() < 1e-6 && (a.window.1 - 1.02).abs() < 1e-6);
        assert!(a.transfer().points[0].value > 0.0);
        // ... { narrows it about its centre ...
        a.key(key('{'));
        let (lo, hi) = a.window;
        assert!(((lo + hi) / 2.0 - 0.52).abs() < 1e-6 && (hi - lo - 0.8).abs() < 1e-6);
        assert!(a.message.as_deref().unwrap().contains("window"));
        // ... and cycling comes back to the scene's function.
        for _ in 0..a.presets.len() - 1 {
            a.key(key('t'));
        }
        assert_eq!(a.presets[a.preset].0, "scene");
        // In iso mode [ ] move the isovalue and t only changes the status.
        a.mode = Mode::Iso;
        let iso = a.iso;
        assert_eq!(a.key(key('[')), Action::Render);
        assert!(a.iso < iso);
        assert_eq!(a.key(key('t')), Action::Redraw);
        assert!(
            a.status().contains(&format!(" {:.2} ", a.iso)),
            "{}",
            a.status()
        );
    }

    #[test]
    fn resizing_to_one_cell_and_back_redraws_everything() {
        let mut a = app();
        let mut t = Terminal::new(TestBackend::new(120, 40)).unwrap();
        for (w, h) in [(120u16, 40u16), (1, 1), (120, 40)] {
            t.backend_mut().resize(w, h);
            let (fw, fh) = a.frame_size(Rect::new(0, 0, w, h));
            a.image = Some(shown(vec![77; 3 * (fw * fh) as usize], fw, fh));
            t.draw(|f| a.draw(f)).unwrap();
            let buf = t.backend().buffer();
            assert_eq!(buf.area.width, w);
            if h > 1 {
                assert_eq!(buf[(0, 0)].symbol(), "▀");
                assert_eq!(buf[(w - 1, h - 2)].fg, Color::Rgb(77, 77, 77));
                let status: String = (0..w).map(|x| buf[(x, h - 1)].symbol()).collect();
                assert!(status.contains("? help"), "{status}");
            }
        }
    }

    #[test]
    fn pixel_frames_are_placed_only_where_they_fit_and_not_under_the_help() {
        let mut a = app();
        a.graphics = Graphics::Kitty { compress: true };
        a.cell_px = (8, 16);
        let area = Rect::new(0, 0, 30, 11);
        assert_eq!(a.frame_size(area), (240, 160));
        let seq = "\x1b_Ga=T;AAAA\x1b\\".to_string();
        let draw = |a: &App| {
            // The frame's own buffer: the backend's copy never sees skipped cells.
            let mut t = Terminal::new(TestBackend::new(30, 11)).unwrap();
            t.draw(|f| a.draw(f)).unwrap().buffer.clone()
        };
        a.image = Some(Shown {
            rgb: vec![],
            width: 240,
            height: 160,
            pixels: Some((seq.clone(), 30, 10)),
        });
        let buf = draw(&a);
        assert_eq!(buf[(0, 0)].symbol(), seq);
        assert_eq!(
            buf[(29, 9)].diff_option,
            ratatui::buffer::CellDiffOption::Skip
        );
        assert!(a.status().contains("kitty"), "{}", a.status());
        a.help = true;
        assert_ne!(draw(&a)[(0, 0)].symbol(), seq);
        a.help = false;
        a.image.as_mut().unwrap().pixels = Some((seq.clone(), 31, 10));
        assert_ne!(
            draw(&a)[(0, 0)].symbol(),
            seq,
            "a frame for another size waits"
        );
    }

    #[test]
    fn slice_keys_move_and_turn_the_plane_and_frame_keys_wrap() {
        let mut a = app();
        // Outside slice mode the slice keys do nothing.
        assert_eq!(a.key(key('.')), Action::None);
        a.mode = Mode::Slice;
        let d = Domain::new(glam::Vec3::ZERO, glam::Vec3::new(10.0, 20.0, 40.0), 1.0);
        a.domain = Some(d);
        assert_eq!(a.key(key('.')), Action::Render);
        // One spacing of 40 along z.
        assert!((a.slice.position - (0.5 + 1.0 / 40.0)).abs() < 1e-6);
        for _ in 0..100 {
            a.key(key(','));
        }
        assert_eq!(a.slice.position, 0.0, "kept within the box");
        // z -> view direction -> x (faced head-on) -> y -> z.
        a.key(key('n'));
        assert_eq!(a.slice.aligned_axis(), None);
        let forward = a.camera.view(&d, 1, 1).forward;
        assert!((a.slice.normal - forward).length() < 1e-6);
        a.key(key('n'));
        assert_eq!(a.slice.aligned_axis(), Some(0));
        let faced = a.camera.view(&d, 1, 1).forward;
        assert!((faced.abs() - glam::Vec3::X).length() < 1e-5, "{faced}");
        assert_eq!(a.home, a.camera);
        a.key(key('n'));
        a.key(key('n'));
        assert_eq!(a.slice.aligned_axis(), Some(2));
        assert!(a.status().contains("slice z at 0.000"), "{}", a.status());

        // Frames: a 3D volume says so; a 4D one wraps both ways.
        assert_eq!(a.key(key(')')), Action::Redraw);
        a.frame_count = 3;
        assert_eq!(a.key(key('(')), Action::Render);
        assert_eq!(a.frame, 2);
        a.key(key(')'));
        assert_eq!(a.frame, 0);
        a.key(key(' '));
        assert!(
            a.playing && a.status().contains("frame 0/3"),
            "{}",
            a.status()
        );
    }
}
