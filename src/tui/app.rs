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

use super::halfblock::{self, Palette};
use crate::lattice::Lattice;
use crate::recon::FilterKind;
use crate::render::{Camera, Mode};

/// Degrees per orbit key press.
pub const ORBIT_STEP: f32 = 7.5;
/// Distance factor per zoom step.
pub const ZOOM_STEP: f32 = 1.1;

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
pub const HELP: [(&str, &str); 13] = [
    ("← → ↑ ↓ / h l k j", "orbit (azimuth, elevation)"),
    ("mouse drag", "orbit"),
    ("+ - / wheel", "zoom in, out"),
    ("f", "next filter valid on this lattice"),
    ("m", "next mode (dvr, mip, minip, average, iso)"),
    ("[ ]", "iso value down, up (iso mode)"),
    ("s", "shading on/off"),
    ("< >", "step smaller, larger"),
    ("r", "reset the camera"),
    ("p", "save the view as a full-resolution PNG"),
    ("?", "this help"),
    ("q Esc Ctrl-C", "quit"),
    ("", "moving: quick frames; still: full quality"),
];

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
    /// The image to show (sRGB8 RGB) and its size.
    pub image: Option<(Vec<u8>, u32, u32)>,
    pub palette: Palette,
}

impl App {
    /// A viewer on `lattice` starting at `camera` with `filter` and `mode`.
    pub fn new(lattice: Lattice, camera: Camera, filter: FilterKind, mode: Mode) -> App {
        let filters = FilterKind::ALL
            .into_iter()
            .filter(|f| f.supports(lattice) && *f != FilterKind::Analytic)
            .collect();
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
            image: None,
            palette: Palette::TrueColor,
        }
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
            KeyCode::Char('[') => self.nudge_iso(-0.02),
            KeyCode::Char(']') => self.nudge_iso(0.02),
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

    fn nudge_iso(&mut self, d: f32) -> Action {
        self.iso = (self.iso + d).clamp(0.0, 1.0);
        self.message = Some(format!("iso {:.2}", self.iso));
        Action::Render
    }

    fn scale_step(&mut self, f: f32) -> Action {
        self.step = (self.step * f).clamp(0.05, 4.0);
        Action::Render
    }

    /// The one-line status: lattice, filter, mode, step, fps, ms per frame, samples per ray,
    /// bytes per frame, and the last message.
    pub fn status(&self) -> String {
        let mut s = format!(
            " {} {} {}{} step {:.2} | {:.1} fps {:.1} ms | {:.1} samples/ray | {} B/frame",
            self.lattice,
            self.filter,
            self.mode,
            if self.shading { " shaded" } else { "" },
            self.step,
            self.fps,
            self.frame_ms,
            self.samples_per_ray,
            self.bytes_per_frame,
        );
        if let Some(m) = &self.message {
            s.push_str(" | ");
            s.push_str(m);
        }
        s.push_str(" | ? help");
        s
    }

    /// The image area and the status line of a terminal of size `area`.
    pub fn layout(area: Rect) -> (Rect, Rect) {
        let [image, status] =
            Layout::vertical([Constraint::Min(0), Constraint::Length(1)]).areas(area);
        (image, status)
    }

    /// Pixels a frame needs to fill the image area (two per cell row), at least 1×1.
    pub fn frame_size(area: Rect) -> (u32, u32) {
        let (image, _) = App::layout(area);
        (
            (image.width as u32).max(1),
            (2 * image.height as u32).max(1),
        )
    }

    /// Draws the image, the status bar and (when on) the help.
    pub fn draw(&self, f: &mut Frame) {
        let (image, status) = App::layout(f.area());
        if let Some((rgb, w, h)) = &self.image {
            halfblock::draw(rgb, *w, *h, image, f.buffer_mut(), self.palette);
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
        let (w, h) = App::frame_size(Rect::new(0, 0, 20, 6));
        assert_eq!((w, h), (20, 10));
        a.image = Some((vec![200; 3 * (w * h) as usize], w, h));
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
        let seen: Vec<_> = (0..3)
            .map(|_| {
                a.key(key('f'));
                a.filter
            })
            .collect();
        assert!(seen.contains(&FilterKind::BoxSpline) && seen.contains(&FilterKind::Nearest));
        assert!(seen.iter().all(|f| f.supports(Lattice::Bcc)));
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
            let (fw, fh) = App::frame_size(Rect::new(0, 0, w, h));
            a.image = Some((vec![9; 3 * (fw * fh) as usize], fw, fh));
            let mut t = Terminal::new(TestBackend::new(w.max(1), h.max(1))).unwrap();
            t.draw(|f| a.draw(f)).unwrap();
        }
    }
}
