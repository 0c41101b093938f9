//! The viewer's state: what the user changed, and how it is drawn (image, status bar, help).
//!
//! Keys follow terminal tools (less, htop, lazygit): arrows or `hjkl` move, `q`/Esc quit, `?`
//! toggles help. Every key maps to an [`Action`]; the event loop ([`super::run`]) turns
//! actions into render requests, so the state can be tested without a terminal.
//!
//! `C`, `L`, `S`, `O` and `G` turn the scene's own clipping, lights, shadows, ambient occlusion
//! and 2D transfer function off and on again ([`Toggle`]); a scene that gave any of them gets a
//! second status line, the effects line ([`App::effects_line`]), with what each costs as the
//! viewer measured it: the last frame's time with it on minus the same view's with it off,
//! its counter in the last frame, and the build time of the light volumes in use.

use std::sync::Arc;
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
use crate::render::anatomy;
use crate::render::clip::Clip;
use crate::render::effects::{Effect, Effects};
use crate::render::light::Light;
use crate::render::presets;
use crate::render::slice::SlicePlane;
use crate::render::tf2d::Tf2d;
use crate::render::{
    Camera, Domain, EffectSpec, Mode, OcclusionSpec, RenderSettings, Stats, TransferFunction,
};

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
pub const HELP: [(&str, &str); 22] = [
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
    ("w", "next display window the file recommends (DICOM)"),
    ("s", "shading on/off"),
    (
        "C L S O G",
        "clip, lights (+shadows), shadows, AO, 2D tf on/off",
    ),
    ("< >", "step smaller, larger"),
    ("r", "reset the camera"),
    ("p", "save the view as a full-resolution PNG"),
    ("?", "this help"),
    ("q Esc Ctrl-C", "quit"),
    ("", "moving: quick frames; still: full quality"),
    (
        "effects line",
        "+ms: frame on minus off, same view; count/frame",
    ),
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

/// A scene effect the viewer turns on and off (`C`, `L`, `S`, `O`, `G`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Toggle {
    Clipping,
    Lights,
    Shadows,
    Occlusion,
    Tf2d,
}

impl Toggle {
    /// In key order, as the effects line lists them.
    pub const ALL: [Toggle; 5] = [
        Toggle::Clipping,
        Toggle::Lights,
        Toggle::Shadows,
        Toggle::Occlusion,
        Toggle::Tf2d,
    ];

    /// The toggle's bit in a set of toggles (`App::toggles`).
    pub const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The key that toggles it.
    pub const fn key(self) -> char {
        match self {
            Toggle::Clipping => 'C',
            Toggle::Lights => 'L',
            Toggle::Shadows => 'S',
            Toggle::Occlusion => 'O',
            Toggle::Tf2d => 'G',
        }
    }

    /// Its name in messages.
    pub const fn name(self) -> &'static str {
        match self {
            Toggle::Clipping => "clipping",
            Toggle::Lights => "lights",
            Toggle::Shadows => "shadows",
            Toggle::Occlusion => "ambient occlusion",
            Toggle::Tf2d => "2D transfer function",
        }
    }

    /// Its name on the effects line.
    pub const fn short(self) -> &'static str {
        match self {
            Toggle::Clipping => "clip",
            Toggle::Lights => "lit",
            Toggle::Shadows => "shad",
            Toggle::Occlusion => "ao",
            Toggle::Tf2d => "tf2",
        }
    }

    /// The plan's effect it turns on.
    pub const fn effect(self) -> Effect {
        match self {
            Toggle::Clipping => Effect::Clipping,
            Toggle::Lights => Effect::Lights,
            Toggle::Shadows => Effect::Shadows,
            Toggle::Occlusion => Effect::AmbientOcclusion,
            Toggle::Tf2d => Effect::GradientOpacity,
        }
    }

    /// The frame's counter of its work: rays clipped, light evaluations, shadow lookups,
    /// ambient-visibility lookups, 2D transfer-function lookups.
    pub const fn count(self, s: &Stats) -> u64 {
        match self {
            Toggle::Clipping => s.clipped_rays,
            Toggle::Lights => s.light_evals,
            Toggle::Shadows => s.shadow_lookups,
            Toggle::Occlusion => s.ao_lookups,
            Toggle::Tf2d => s.tf2d_lookups,
        }
    }
}

/// The scene's effects among the toggles ([`Toggle`]), as the scene gave them; the viewer
/// renders a copy with the ones turned off emptied ([`SceneEffects::only`]), so turning one on
/// again restores the scene's own value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneEffects {
    pub clip: Clip,
    pub lights: Vec<Light>,
    pub shadows: Option<EffectSpec>,
    pub occlusion: Option<OcclusionSpec>,
    pub tf2d: Option<Arc<Tf2d>>,
}

impl SceneEffects {
    /// The effects of `s` (a plan's settings, as the scene planned them).
    pub fn of(s: &RenderSettings) -> SceneEffects {
        SceneEffects {
            clip: s.clip.clone(),
            lights: s.lights.clone(),
            shadows: s.shadows,
            occlusion: s.occlusion,
            tf2d: s.tf2d.clone(),
        }
    }

    /// Whether the scene gave `t`.
    pub fn has(&self, t: Toggle) -> bool {
        match t {
            Toggle::Clipping => !self.clip.is_empty(),
            Toggle::Lights => !self.lights.is_empty(),
            Toggle::Shadows => self.shadows.is_some(),
            Toggle::Occlusion => self.occlusion.is_some(),
            Toggle::Tf2d => self.tf2d.is_some(),
        }
    }

    /// The toggles the scene gave, as a set of [`Toggle::bit`]s.
    pub fn bits(&self) -> u8 {
        Toggle::ALL
            .into_iter()
            .filter(|t| self.has(*t))
            .fold(0, |b, t| b | t.bit())
    }

    /// These effects with only the toggles in `on` kept (the others off: empty, `None`).
    pub fn only(&self, on: u8) -> SceneEffects {
        let keep = |t: Toggle| on & t.bit() != 0;
        SceneEffects {
            clip: if keep(Toggle::Clipping) {
                self.clip.clone()
            } else {
                Clip::default()
            },
            lights: if keep(Toggle::Lights) {
                self.lights.clone()
            } else {
                Vec::new()
            },
            shadows: self.shadows.filter(|_| keep(Toggle::Shadows)),
            occlusion: self.occlusion.filter(|_| keep(Toggle::Occlusion)),
            tf2d: self.tf2d.clone().filter(|_| keep(Toggle::Tf2d)),
        }
    }

    /// Puts these effects into `s` (inside `Plan::change`, so that the plan re-derives what
    /// runs).
    pub fn apply(&self, s: &mut RenderSettings) {
        s.clip = self.clip.clone();
        s.lights = self.lights.clone();
        s.shadows = self.shadows;
        s.occlusion = self.occlusion;
        s.tf2d = self.tf2d.clone();
    }
}

/// What a frame was rendered from besides the effect toggles: two frames' times are compared
/// (an effect's cost on the effects line) only when these are equal.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub camera: Camera,
    pub filter: FilterKind,
    pub mode: Mode,
    pub iso: f32,
    pub transfer: TransferFunction,
    pub shading: bool,
    pub step: f32,
    pub slice: SlicePlane,
    /// The frame of a 4D volume.
    pub frame: usize,
    /// Pixels of the full-quality frame, and the reduction factor of this one.
    pub full: (u32, u32),
    pub factor: u32,
    pub jitter: bool,
}

/// What the worker measured of one frame, for the effects line.
#[derive(Clone, Debug)]
pub struct Measured {
    pub view: View,
    /// The toggles that were on ([`Toggle::bit`]s).
    pub toggles: u8,
    /// Render time of the frame, ms (light volumes are built before it and not counted).
    pub ms: f64,
    /// The effects that ran (`Plan::effects`).
    pub ran: Effects,
    pub stats: Stats,
    /// Build time of the light volumes the frame read (ms), when it read any.
    pub shadow_volume_ms: Option<f64>,
    pub occlusion_volume_ms: Option<f64>,
}

/// Frame times kept per toggle set and view, to measure each effect's cost.
const TIMINGS_KEPT: usize = 64;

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
    /// What the frames are (time points, channels), for the status line.
    pub frame_axis: crate::volume::FrameAxis,
    /// Whether the frames play.
    pub playing: bool,
    /// The volume's box (to move the slice by one spacing and face it); `None` in tests that
    /// have none, where the plane moves by 1 % of the box.
    pub domain: Option<Domain>,
    /// What the viewer knows of the volume for reading it in patient terms: its patient frame,
    /// sample spacing and value units ([`Anatomy`]).
    pub anatomy: Anatomy,
    /// The display windows the file recommends (name, normalised range; DICOM
    /// WindowCenter/WindowWidth), which `w` cycles through, then back to the window the viewer
    /// started with; and the one last picked (`windows.len()`: the starting one).
    pub windows: Vec<(String, (f32, f32))>,
    pub window_pick: usize,
    /// The window the viewer started with, the last stop of `w`.
    pub start_window: (f32, f32),
    /// The preset and window in use before `m` entered slice mode (given back when it leaves).
    pub before_slice: Option<(usize, (f32, f32))>,
    /// The scene's effects among the toggles, and the toggles on ([`Toggle::bit`]s).
    pub scene_effects: SceneEffects,
    pub toggles: u8,
    /// The last frame shown, as measured (`None` before the first).
    pub measured: Option<Measured>,
    /// Recent frame times: toggles, view, effects that ran, ms (newest last).
    timings: Vec<(u8, View, Effects, f64)>,
}

/// The volume as a person reads it: whether it has a patient frame (slices drawn as their
/// anatomical plane, [`crate::render::anatomy`], and letters on the image's edges), the
/// convention, the sample spacing (a slice moves by one along its normal), and the raw value
/// range with its unit when the file defines one (values shown in HU, not 0..1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Anatomy {
    pub patient: bool,
    pub neurological: bool,
    pub spacing: [f64; 3],
    /// The unit (possibly empty) and the raw values that 0 and 1 stand for.
    pub units: Option<(String, (f64, f64))>,
}

impl Anatomy {
    /// A normalised value as the user reads it: in the file's units when it has them
    /// (`-1000 HU`), else to two decimals.
    pub fn value(&self, v: f32) -> String {
        match &self.units {
            Some((unit, (a, b))) => {
                let raw = crate::volume::samples::from_unit(v as f64, *a, *b);
                let digits = if (b - a).abs() >= 100.0 { 0 } else { 2 };
                let u = if unit.is_empty() {
                    String::new()
                } else {
                    format!(" {unit}")
                };
                format!("{raw:.digits$}{u}")
            }
            None => format!("{v:.2}"),
        }
    }

    /// A range of normalised values as the user reads it, the unit once: `-160..240 HU`.
    pub fn range(&self, lo: f32, hi: f32) -> String {
        let hi = self.value(hi);
        let lo = self.value(lo);
        match &self.units {
            Some((unit, _)) if !unit.is_empty() => {
                let bare = lo.strip_suffix(&format!(" {unit}")).unwrap_or(&lo);
                format!("{bare}..{hi}")
            }
            _ => format!("{lo}..{hi}"),
        }
    }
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
            anatomy: Anatomy::default(),
            windows: Vec::new(),
            window_pick: 0,
            start_window: (0.0, 1.0),
            before_slice: None,
            frame: 0,
            frame_count: 1,
            frame_axis: crate::volume::FrameAxis::Frame,
            playing: false,
            scene_effects: SceneEffects::default(),
            toggles: 0,
            measured: None,
            timings: Vec::new(),
        }
    }

    /// Takes the scene's effects (clipping, lights, shadows, occlusion, 2D transfer function),
    /// all on.
    pub fn with_scene_effects(mut self, fx: SceneEffects) -> App {
        self.toggles = fx.bits();
        self.scene_effects = fx;
        self
    }

    /// The effects to render: the scene's, with the ones toggled off emptied.
    pub fn effects(&self) -> SceneEffects {
        self.scene_effects.only(self.toggles)
    }

    /// Whether toggle `t` is on.
    pub fn is_on(&self, t: Toggle) -> bool {
        self.toggles & t.bit() != 0
    }

    /// Turns the scene's effect `t` on or off. Lights off turns shadows off too (they need
    /// the lights); lights on restores both as the scene had them. An effect the scene did not
    /// give only says so.
    pub fn toggle(&mut self, t: Toggle) -> Action {
        if !self.scene_effects.has(t) {
            self.message = Some(format!("scene has no {}", t.name()));
            return Action::Redraw;
        }
        let on = !self.is_on(t);
        if t == Toggle::Shadows && on && !self.is_on(Toggle::Lights) {
            self.message = Some("shadows need the lights (L)".into());
            return Action::Redraw;
        }
        // Lights take the shadows with them, off and back on as the scene had them.
        let with_shadows = t == Toggle::Lights && self.scene_effects.has(Toggle::Shadows);
        let mut bits = t.bit();
        if with_shadows {
            bits |= Toggle::Shadows.bit();
        }
        if on {
            self.toggles |= bits;
        } else {
            self.toggles &= !bits;
        }
        self.message = Some(format!(
            "{}{} {}",
            t.name(),
            if with_shadows { " (with shadows)" } else { "" },
            if on { "on" } else { "off" }
        ));
        Action::Render
    }

    /// Records a frame the worker measured: it is the one shown, and its time is kept to
    /// compare with the same view under other toggles.
    pub fn record(&mut self, m: Measured) {
        self.timings
            .retain(|(bits, view, ..)| !(*bits == m.toggles && *view == m.view));
        self.timings.push((m.toggles, m.view.clone(), m.ran, m.ms));
        if self.timings.len() > TIMINGS_KEPT {
            self.timings.remove(0);
        }
        self.measured = Some(m);
    }

    /// What `t` costs per frame, in ms: the time of the last frame shown with `t` on minus the
    /// time of the same view with it off (the other toggles as they are), when both were
    /// rendered and `t` ran in the first. Lights are measured without shadows; shadows with the
    /// lights on.
    pub fn cost(&self, t: Toggle) -> Option<f64> {
        let last = self.measured.as_ref()?;
        let (mut with, mut without) = (last.toggles | t.bit(), last.toggles & !t.bit());
        match t {
            Toggle::Lights => {
                with &= !Toggle::Shadows.bit();
                without &= !Toggle::Shadows.bit();
            }
            Toggle::Shadows => {
                with |= Toggle::Lights.bit();
                without |= Toggle::Lights.bit();
            }
            _ => {}
        }
        let find = |bits: u8| {
            self.timings
                .iter()
                .rev()
                .find(|(b, v, ..)| *b == bits && *v == last.view)
        };
        let (_, _, ran, on_ms) = find(with)?;
        let (_, _, _, off_ms) = find(without)?;
        ran.contains(t.effect()).then(|| on_ms - off_ms)
    }

    /// The effects line under the status bar, for a scene that gave any toggled effect: per
    /// effect its short name, `off`, or (on) its measured cost and its counter of the last
    /// frame, `n/a` where it is on but does not run (a mode without lighting); then, where
    /// they fit in `width` columns, the build times of the light volumes in use. `None` for a
    /// scene without them. With all five effects and their costs known it needs 78 columns.
    pub fn effects_line(&self, width: usize) -> Option<String> {
        if self.scene_effects.bits() == 0 {
            return None;
        }
        let mut s = String::new();
        for t in Toggle::ALL {
            if !self.scene_effects.has(t) {
                continue;
            }
            s.push(' ');
            s.push_str(t.short());
            let cost = self.cost(t).map(signed_ms);
            if !self.is_on(t) {
                s.push_str(" off");
                if let Some(c) = cost {
                    s.push_str(&format!("({c})"));
                }
            } else {
                match &self.measured {
                    Some(m) if m.toggles & t.bit() != 0 && m.ran.contains(t.effect()) => {
                        if let Some(c) = cost {
                            s.push_str(&c);
                        }
                        s.push(' ');
                        s.push_str(&count(t.count(&m.stats)));
                    }
                    Some(m) if m.toggles & t.bit() != 0 => s.push_str(" n/a"),
                    // Toggled, the frame not shown yet.
                    _ => s.push_str(" …"),
                }
            }
            s.push(' ');
        }
        let mut s = s.trim_end().to_string();
        if let Some(m) = &self.measured {
            let vols: String = [("sh", m.shadow_volume_ms), ("ao", m.occlusion_volume_ms)]
                .into_iter()
                .filter_map(|(n, ms)| ms.map(|ms| format!(" {n} {ms:.0}ms")))
                .collect();
            let vols = format!(" | vol{vols}");
            if vols.len() > " | vol".len() && s.chars().count() + vols.chars().count() <= width {
                s.push_str(&vols);
            }
        }
        Some(s)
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
                if self.mode == Mode::Slice {
                    // as --mode slice: the plane head-on, on a grey ramp, in the file's
                    // first display window when it recommends one
                    self.face_slice();
                    if let Some(g) = self.presets.iter().position(|p| p.0 == "grey") {
                        self.before_slice = Some((self.preset, self.window));
                        self.preset = g;
                        if let Some((_, w)) = self.windows.first() {
                            self.window = *w;
                            self.window_pick = 0;
                        }
                    }
                } else if let Some((p, w)) = self.before_slice.take() {
                    // leaving slice mode gives the transfer function and its window back
                    self.preset = p;
                    self.window = w;
                }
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
            KeyCode::Char('w') => self.next_window(),
            KeyCode::Char('{') => self.scale_window(1.0 / 1.25),
            KeyCode::Char('}') => self.scale_window(1.25),
            KeyCode::Char('s') => {
                self.shading = !self.shading;
                Action::Render
            }
            KeyCode::Char('C') => self.toggle(Toggle::Clipping),
            KeyCode::Char('L') => self.toggle(Toggle::Lights),
            KeyCode::Char('S') => self.toggle(Toggle::Shadows),
            KeyCode::Char('O') => self.toggle(Toggle::Occlusion),
            KeyCode::Char('G') => self.toggle(Toggle::Tf2d),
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

    /// Moves the slice by `steps` sample spacings along its normal (one layer of samples for
    /// an axis plane: [`anatomy::spacing_along`]; 1 % of the box without a domain), within
    /// the box.
    fn move_slice(&mut self, steps: f32) -> Action {
        self.slice = match &self.domain {
            Some(d) => {
                let h = self.slice_spacing();
                self.slice.moved(d, steps * h)
            }
            None => SlicePlane {
                position: (self.slice.position + 0.01 * steps).clamp(0.0, 1.0),
                ..self.slice
            },
        };
        self.message = Some(format!("slice {}", self.slice_position()));
        Action::Render
    }

    /// One sample spacing along the slice normal (the CC-equivalent spacing when the spacing
    /// is unknown).
    fn slice_spacing(&self) -> f32 {
        match (&self.domain, self.anatomy.spacing) {
            (_, sp) if sp.iter().all(|&h| h > 0.0) => anatomy::spacing_along(self.slice.normal, sp),
            (Some(d), _) => d.h_cc,
            (None, _) => 1.0,
        }
    }

    /// `k/N` (which layer of samples the plane is at, counted along its normal) and its
    /// position in world units along the plane's world normal (millimetres for patient data:
    /// the axial position is the superior coordinate, as a scanner's slice location).
    pub fn slice_position(&self) -> String {
        let Some(d) = &self.domain else {
            return format!("at {:.3}", self.slice.position);
        };
        let h = self.slice_spacing().max(f32::MIN_POSITIVE);
        let (a, b) = self.slice.extent(d);
        let n = ((b - a) / h).round() as i64 + 1;
        let k = ((self.slice.offset(d) - a) / h).round() as i64 + 1;
        let world_n = d.frame * self.slice.normal;
        // a point of the plane (the box centre moved onto it), in world coordinates
        let c = d.center();
        let p = c + self.slice.normal * (self.slice.offset(d) - self.slice.normal.dot(c));
        let mm = world_n.dot(d.frame * (p + d.shift));
        let unit = if self.anatomy.patient { " mm" } else { "" };
        format!("{}/{} at {mm:.1}{unit}", k.clamp(1, n.max(1)), n.max(1))
    }

    /// Faces the slice plane head-on with an orthographic camera that fits it (as its
    /// anatomical plane for a patient volume), which becomes the home view.
    fn face_slice(&mut self) {
        if let Some(d) = &self.domain {
            self.camera = if self.anatomy.patient {
                anatomy::slice_camera(self.slice.normal, d, self.anatomy.neurological)
            } else {
                crate::render::camera::facing(self.slice.normal, d)
            };
            self.home = self.camera;
        }
    }

    /// The letters of the image's edges `[left, right, top, bottom]` for a patient volume.
    pub fn edges(&self) -> Option<[String; 4]> {
        let d = self.domain.as_ref().filter(|_| self.anatomy.patient)?;
        let v = self.camera.view(d, 1, 1);
        Some(anatomy::edge_letters(v.right, v.up, d))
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
            (Some(a), _) => {
                self.slice.normal = glam::Vec3::AXES[a];
                self.face_slice();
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
        self.message = Some(format!("iso {}", self.anatomy.value(self.iso)));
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
        self.message = Some(format!(
            "window {}",
            self.anatomy.range(self.window.0, self.window.1)
        ));
    }

    /// The next display window the file recommends, after the last the window the viewer
    /// started with (`w`).
    fn next_window(&mut self) -> Action {
        if self.windows.is_empty() {
            self.message = Some("the file recommends no display window".into());
            return Action::Redraw;
        }
        self.window_pick = (self.window_pick + 1) % (self.windows.len() + 1);
        let (name, w) = match self.windows.get(self.window_pick) {
            Some((n, w)) => (n.clone(), *w),
            None => ("as opened".to_string(), self.start_window),
        };
        self.window = w;
        self.message = Some(format!("window {name}: {}", self.anatomy.range(w.0, w.1)));
        self.render_unless_iso()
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
            Mode::Iso => format!(" {}", self.anatomy.value(self.iso)),
            Mode::Slice => {
                let n = self.slice.normal;
                let normal = match self.slice.aligned_axis() {
                    Some(a) => ["x", "y", "z"][a].to_string(),
                    None => format!("{:.2},{:.2},{:.2}", n.x, n.y, n.z),
                };
                format!(
                    " {normal} {} tf {}",
                    self.slice_position(),
                    self.presets[self.preset].0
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
            // a slice is not shaded, whatever the switch says for the other modes
            if self.shading && self.mode != Mode::Slice {
                " shaded"
            } else {
                ""
            },
            self.step,
        );
        if self.frame_count > 1 {
            s.push_str(&format!(
                " {} {}/{}{}",
                self.frame_axis.one(),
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

    /// The image area and the status bar of a terminal of size `area`: one line, two for a
    /// scene with effects to toggle (the effects line).
    pub fn layout(&self, area: Rect) -> (Rect, Rect) {
        let rows = if self.scene_effects.bits() == 0 { 1 } else { 2 };
        let [image, status] =
            Layout::vertical([Constraint::Min(0), Constraint::Length(rows)]).areas(area);
        (image, status)
    }

    /// Pixels a full-quality frame needs to fill the image area of a terminal of size `area`
    /// (half blocks: one per cell column, two per cell row; kitty and sixel: the cells' pixels,
    /// for sixel down to whole six-row bands), at least 1×1.
    pub fn frame_size(&self, area: Rect) -> (u32, u32) {
        let (image, _) = self.layout(area);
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
        let (image, status) = self.layout(f.area());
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
        if let Some(letters) = self.edges()
            && image.width >= 8
            && image.height >= 3
        {
            let b = f.buffer_mut();
            let style = Style::new().fg(Color::Yellow).bg(Color::Black);
            let mid_y = image.y + image.height / 2;
            let [l, r, t, bo] = &letters;
            b.set_string(image.x, mid_y, l, style);
            let rx = (image.x + image.width).saturating_sub(r.chars().count() as u16);
            b.set_string(rx, mid_y, r, style);
            let cx = |s: &str| image.x + (image.width.saturating_sub(s.chars().count() as u16)) / 2;
            b.set_string(cx(t), image.y, t, style);
            b.set_string(cx(bo), image.y + image.height - 1, bo, style);
        }
        let mut lines = vec![Line::from(self.status())];
        lines.extend(self.effects_line(status.width as usize).map(Line::from));
        f.render_widget(
            Paragraph::new(lines).style(Style::new().fg(Color::Black).bg(Color::Gray)),
            status,
        );
        if self.help {
            let lines: Vec<Line> = HELP
                .iter()
                .map(|(k, v)| Line::from(format!("{k:>18}  {v}")))
                .collect();
            // wide enough for the longest line and the border
            let longest = lines.iter().map(|l| l.width()).max().unwrap_or(0) as u16;
            let w = (longest + 2).min(image.width);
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

/// A cost in ms with its sign, to two significant digits or so: `+12ms`, `+0.4ms`, `-0.1ms`.
pub(crate) fn signed_ms(ms: f64) -> String {
    if ms.abs() >= 10.0 {
        format!("{ms:+.0}ms")
    } else {
        format!("{ms:+.1}ms")
    }
}

/// A count in at most four characters: `950`, `9.1k`, `998k`, `1.2M`, `34G`.
fn count(n: u64) -> String {
    let f = n as f64;
    let Some((unit, suffix)) = [(1e9, 'G'), (1e6, 'M'), (1e3, 'k')]
        .into_iter()
        .find(|(u, _)| f >= *u)
    else {
        return n.to_string();
    };
    let v = f / unit;
    if v < 9.95 {
        format!("{v:.1}{suffix}")
    } else {
        format!("{v:.0}{suffix}")
    }
}

/// A small synthetic scene with all five effects the viewer toggles.
#[cfg(test)]
pub(crate) const EFFECTS_SCENE: &str = r#"
[volume]
signal = "sphere"
lattice = "bcc"
samples = 20000

[render]
mode = "dvr"
size = [32, 32]

[lighting]
shading = "phong"

[[lights]]
type = "directional"
direction = [0.0, 0.0, -1.0]

[shadows]
method = "volume"
resolution = 16

[occlusion]
radius = 0.3
resolution = 16

[clip]
planes = [{ normal = [1.0, 0.0, 0.0], point = [0.0, 0.0, 0.0] }]

[transfer]
gradient = [0.0, 0.5]
"#;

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
            "C L S O G",
            "2D tf on/off",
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

    /// `w` cycles the file's display windows, then the window the viewer opened with; `m`
    /// into slice mode takes the file's first window, and leaving gives the old one back.
    #[test]
    fn w_cycles_the_files_windows_and_slices_open_in_the_first() {
        let mut a = app();
        a.mode = Mode::Dvr;
        assert_eq!(a.key(key('w')), Action::Redraw);
        assert!(a.message.as_deref().unwrap().contains("no display window"));
        a.anatomy.units = Some(("HU".into(), (-1000.0, 1000.0)));
        a.windows = vec![
            ("SOFT TISSUE".into(), (0.42, 0.62)),
            ("BONE".into(), (0.3, 1.2)),
        ];
        a.window = (0.1, 0.9);
        a.start_window = a.window;
        a.window_pick = 2;
        assert_eq!(a.key(key('w')), Action::Render);
        assert_eq!(a.window, (0.42, 0.62));
        assert_eq!(
            a.message.as_deref(),
            Some("window SOFT TISSUE: -160..240 HU")
        );
        a.key(key('w'));
        assert_eq!(a.window, (0.3, 1.2));
        a.key(key('w'));
        assert_eq!(a.window, (0.1, 0.9), "back to the window it opened with");
        assert!(a.message.as_deref().unwrap().contains("as opened"));
        // m through to slice mode: grey, in the file's first window; out again: as before
        while a.mode != Mode::Slice {
            a.key(key('m'));
        }
        assert_eq!(a.presets[a.preset].0, "grey");
        assert_eq!(a.window, (0.42, 0.62));
        a.key(key('m'));
        assert_eq!(a.window, (0.1, 0.9));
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
        // the first of 41 layers one spacing apart, at z = 0 (no patient frame: no unit)
        assert!(
            a.status().contains("slice z 1/41 at 0.0 tf"),
            "{}",
            a.status()
        );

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

    const FIVE: [Effect; 5] = [
        Effect::Clipping,
        Effect::Lights,
        Effect::Shadows,
        Effect::AmbientOcclusion,
        Effect::GradientOpacity,
    ];

    fn plan_of(text: &str) -> crate::scene::Plan {
        crate::scene::Scene::parse(text).unwrap().plan().unwrap()
    }

    /// The viewer on `plan`'s scene, as `tui::run` sets it up.
    fn app_on(plan: &crate::scene::Plan) -> App {
        let s = plan.settings();
        App::new(plan.volume().lattice(), s.camera, plan.filter(), s.mode)
            .with_scene_effects(SceneEffects::of(s))
    }

    /// What the worker does with the app's effects before a frame.
    fn apply(plan: &mut crate::scene::Plan, a: &App) {
        let fx = a.effects();
        plan.change(|s| fx.apply(s));
    }

    /// Which of the five toggled effects the plan runs.
    fn five(plan: &crate::scene::Plan) -> Vec<Effect> {
        FIVE.into_iter()
            .filter(|e| plan.effects().contains(*e))
            .collect()
    }

    #[test]
    fn effect_keys_turn_the_scenes_effects_off_and_back_on() {
        let mut plan = plan_of(super::EFFECTS_SCENE);
        let scene = SceneEffects::of(plan.settings());
        let all = plan.effects();
        assert_eq!(five(&plan), FIVE, "the scene runs all five");
        let mut a = app_on(&plan);
        assert_eq!(a.toggles, 0b11111);
        for (k, e) in [
            ('C', Effect::Clipping),
            ('S', Effect::Shadows),
            ('O', Effect::AmbientOcclusion),
            ('G', Effect::GradientOpacity),
        ] {
            assert_eq!(a.key(key(k)), Action::Render, "{k}");
            apply(&mut plan, &a);
            let want: Vec<_> = FIVE.into_iter().filter(|f| *f != e).collect();
            assert_eq!(five(&plan), want, "{k} turns {e:?} off, nothing else");
            assert!(
                a.message.as_deref().unwrap().ends_with(" off"),
                "{:?}",
                a.message
            );
            assert_eq!(a.key(key(k)), Action::Render);
            apply(&mut plan, &a);
            assert_eq!(
                plan.effects(),
                all,
                "{k} again restores the scene's effects"
            );
            assert_eq!(
                SceneEffects::of(plan.settings()),
                scene,
                "the scene's own values"
            );
        }
        // Lights off takes the shadows with them; shadows cannot come back without lights.
        assert_eq!(a.key(key('L')), Action::Render);
        apply(&mut plan, &a);
        assert_eq!(
            five(&plan),
            [
                Effect::Clipping,
                Effect::AmbientOcclusion,
                Effect::GradientOpacity
            ]
        );
        assert!(plan.settings().lights.is_empty() && plan.settings().shadows.is_none());
        assert_eq!(a.key(key('S')), Action::Redraw);
        assert!(a.message.as_deref().unwrap().contains("need the lights"));
        apply(&mut plan, &a);
        assert!(!plan.effects().contains(Effect::Shadows));
        assert_eq!(a.key(key('L')), Action::Render);
        apply(&mut plan, &a);
        assert_eq!(plan.effects(), all, "lights on restores the shadows too");
        // Shadows off, lights off and on: both come back as the scene had them.
        a.key(key('S'));
        a.key(key('L'));
        a.key(key('L'));
        apply(&mut plan, &a);
        assert_eq!(plan.effects(), all);
        assert_eq!(SceneEffects::of(plan.settings()), scene);
    }

    #[test]
    fn effect_keys_without_the_scenes_effect_change_nothing() {
        // Lights only (EFFECTS_SCENE up to its shadows): S, C, O and G say the scene has none;
        // L still toggles the lights.
        let (text, _) = super::EFFECTS_SCENE
            .split_once("[shadows]")
            .expect("EFFECTS_SCENE has shadows");
        let mut plan = plan_of(text);
        let before = plan.effects();
        assert_eq!(five(&plan), [Effect::Lights]);
        let mut a = app_on(&plan);
        for (k, name) in [
            ('C', "clipping"),
            ('S', "shadows"),
            ('O', "ambient occlusion"),
            ('G', "2D transfer function"),
        ] {
            assert_eq!(a.key(key(k)), Action::Redraw, "{k}");
            assert_eq!(a.message.as_deref(), Some(&*format!("scene has no {name}")));
            assert_eq!(a.toggles, Toggle::Lights.bit());
            apply(&mut plan, &a);
            assert_eq!(plan.effects(), before, "{k} changes nothing");
        }
        assert_eq!(a.key(key('L')), Action::Render);
        apply(&mut plan, &a);
        assert_eq!(five(&plan), []);
        // A scene without any: every key only says so, and there is no effects line.
        let mut plan = plan_of(crate::scene::DEFAULT_SCENE);
        let before = plan.effects();
        let mut a = app_on(&plan);
        for k in ['C', 'L', 'S', 'O', 'G'] {
            assert_eq!(a.key(key(k)), Action::Redraw);
            assert!(a.message.as_deref().unwrap().starts_with("scene has no"));
            apply(&mut plan, &a);
            assert_eq!(plan.effects(), before);
        }
        assert_eq!(a.effects_line(80), None);
        assert_eq!(a.layout(Rect::new(0, 0, 80, 24)).1.height, 1);
    }

    fn view() -> View {
        View {
            camera: Camera::default(),
            filter: FilterKind::DcSpline,
            mode: Mode::Dvr,
            iso: 0.5,
            transfer: TransferFunction::ramp(0.2, 0.8).unwrap(),
            shading: true,
            step: 0.5,
            slice: SlicePlane::default(),
            frame: 0,
            full: (80, 44),
            factor: 1,
            jitter: true,
        }
    }

    /// A frame of `view` under the app's toggles, running what they turn on, `ms` long.
    fn measured(a: &App, view: View, ms: f64) -> Measured {
        let ran = Toggle::ALL
            .into_iter()
            .filter(|t| a.is_on(*t))
            .map(Toggle::effect)
            .collect();
        Measured {
            view,
            toggles: a.toggles,
            ms,
            ran,
            stats: Stats {
                clipped_rays: 512,
                light_evals: 1_200_000,
                shadow_lookups: 1_150_000,
                ao_lookups: 998_000,
                tf2d_lookups: 9_100,
                ..Stats::default()
            },
            shadow_volume_ms: a.is_on(Toggle::Shadows).then_some(35.2),
            occlusion_volume_ms: a.is_on(Toggle::Occlusion).then_some(20.0),
        }
    }

    #[test]
    fn effects_line_shows_what_runs_and_the_measured_costs() {
        let plan = plan_of(super::EFFECTS_SCENE);
        let mut a = app_on(&plan);
        assert_eq!(a.layout(Rect::new(0, 0, 80, 24)).1.height, 2);
        // Nothing measured yet: no costs.
        let line = a.effects_line(80).unwrap();
        assert!(!line.contains("ms"), "{line}");
        a.record(measured(&a, view(), 20.0));
        let line = a.effects_line(80).unwrap();
        assert_eq!(
            line,
            " clip 512  lit 1.2M  shad 1.1M  ao 998k  tf2 9.1k | vol sh 35ms ao 20ms"
        );
        // Shadows off for the same view: the difference is the shadows' cost.
        a.key(key('S'));
        a.record(measured(&a, view(), 8.0));
        let line = a.effects_line(80).unwrap();
        assert!(line.contains(" shad off(+12ms) "), "{line}");
        assert!(!line.contains("vol sh"), "no shadow volume in use: {line}");
        a.key(key('S'));
        a.record(measured(&a, view(), 21.0));
        let line = a.effects_line(80).unwrap();
        assert!(line.contains(" shad+13ms 1.1M "), "{line}");
        // Lights are measured without shadows: not yet, so no cost.
        assert!(line.contains(" lit 1.2M "), "{line}");
        // Another view: nothing to compare with.
        let mut moved = view();
        moved.camera.azimuth_deg += 7.5;
        a.record(measured(&a, moved, 19.0));
        let line = a.effects_line(80).unwrap();
        assert!(!line.contains('+'), "{line}");
        // Clipping: a small cost, with a decimal.
        a.record(measured(&a, view(), 20.5));
        a.key(key('C'));
        a.record(measured(&a, view(), 20.1));
        a.key(key('C'));
        a.record(measured(&a, view(), 20.4));
        assert!(a.effects_line(80).unwrap().starts_with(" clip+0.3ms 512 "));
        // An effect toggled on that does not run (a mode without lighting) says n/a.
        let mut m = measured(&a, view(), 5.0);
        m.ran = Effects::NONE;
        a.record(m);
        let line = a.effects_line(80).unwrap();
        assert!(line.contains(" shad n/a "), "{line}");
        assert!(!line.contains('+'), "no cost where it did not run: {line}");
        // The whole status bar: two lines, the effects line within 80 columns here.
        a.record(measured(&a, view(), 20.4));
        let s = screen(&a, 80, 10);
        let lines: Vec<&str> = s.lines().collect();
        assert!(
            lines[8].contains("? help") || lines[8].contains("fps"),
            "{s}"
        );
        assert!(
            lines[9].starts_with(" clip+0.3ms 512  lit 1.2M  shad+12ms 1.1M"),
            "{s}"
        );
        assert!(a.effects_line(80).unwrap().chars().count() <= 80);

        // Every cost known (each effect measured off and on again at the same view): the line
        // still fits 80 columns, without the volumes' build times, which a wider one shows.
        let mut a = app_on(&plan);
        a.record(measured(&a, view(), 30.0));
        for (keys, ms) in [
            ("C", 29.7),
            ("S", 18.0),
            ("L", 16.9),
            ("O", 21.9),
            ("G", 28.0),
        ] {
            for k in keys.chars() {
                a.key(key(k));
            }
            a.record(measured(&a, view(), ms));
            // back on (L restores the shadows too)
            for k in keys.chars() {
                a.key(key(k));
            }
            a.record(measured(&a, view(), 30.0));
        }
        assert_eq!(a.toggles, 0b11111);
        let line = a.effects_line(80).unwrap();
        assert_eq!(
            line,
            " clip+0.3ms 512  lit+1.1ms 1.2M  shad+12ms 1.1M  ao+8.1ms 998k  tf2+2.0ms 9.1k"
        );
        assert!(line.chars().count() <= 80);
        assert!(
            a.effects_line(120)
                .unwrap()
                .ends_with("9.1k | vol sh 35ms ao 20ms")
        );
    }
}
