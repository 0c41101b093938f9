//! `bravais view`: an interactive terminal viewer on the fast CPU path.
//!
//! The input thread reads keys and the mouse (crossterm) and never waits for a frame: frames are
//! rendered by a worker thread that always takes the newest request and drops older ones, so a
//! camera that moved again supersedes the frame in flight. While the user is moving, the worker
//! renders at the terminal's cell resolution (two pixels per cell row) without jitter, so frames
//! are stable and the cell diff stays small; once input has been idle for [`app::IDLE`], the
//! same view is rendered again with jitter on. `p` renders the scene's full resolution and
//! writes it as a PNG. The scene's effects (clipping, lights, shadows, ambient occlusion, 2D
//! transfer function) are switched per frame from the app's toggles ([`app::Toggle`]), and
//! each frame reports back what ran and what it counted ([`app::Measured`]).
//!
//! Frames reach the terminal as half blocks ([`halfblock`]), or as pixels by the kitty
//! ([`kitty`]) or sixel ([`sixel`]) protocol ([`graphics`] decides which). Pixel frames are
//! encoded on the worker thread too, and while the user moves they follow a quality ladder
//! ([`graphics::Ladder`]): rendered at a fraction of the pixel size that keeps the frame rate up,
//! and enlarged by the terminal (kitty) or by nearest-neighbour copies (sixel).
//!
//! The terminal is restored on quit, on error, on panic (a panic hook restores it before the
//! message is printed) and on SIGTERM/SIGHUP/SIGINT (a signal thread restores it and exits with
//! 0), to the line settings it had before the viewer started (`save_terminal`).
//! Standard output must be a terminal; otherwise [`ViewError::NotATerminal`] points to
//! `bravais render`.

pub mod app;
pub mod colors;
pub mod graphics;
pub mod halfblock;
pub mod kitty;
pub mod sixel;

use std::collections::VecDeque;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{
    self, DisableMouseCapture, EnableMouseCapture, Event, KeyEventKind, MouseButton, MouseEventKind,
};
use ratatui::crossterm::execute;
use ratatui::layout::Rect;

use crate::pipeline::render_plan;
use crate::render::Phong;
use crate::scene::Plan;
use app::{Action, App, Shown};
use graphics::{Graphics, Ladder};

/// Why the viewer could not run.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error(
        "bravais view needs a terminal on standard output; to write an image use `bravais render -o out.png`"
    )]
    NotATerminal,
    #[error("terminal: {0}")]
    Io(#[from] std::io::Error),
}

/// How the viewer runs.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Which graphics protocol (`--graphics`).
    pub graphics: graphics::Choice,
    /// 24-bit or 256 colours for half blocks (`--colors`).
    pub colors: colors::ColorChoice,
    /// Orbit by itself for this many frames, then quit and report (`--benchmark N`).
    pub benchmark: Option<usize>,
    /// The scene the plan came from, to read other frames of a 4D volume from (the viewer's
    /// frame keys); `None` shows only the plan's frame.
    pub scene: Option<crate::scene::Scene>,
}

/// What `--benchmark N` measured: frames orbiting as fast as the viewer can, through whatever
/// terminal it runs in.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub graphics: String,
    /// Image area in cells, and the full-quality frame in pixels.
    pub cells: [u16; 2],
    pub pixels: [u32; 2],
    pub frames: usize,
    pub seconds: f64,
    pub fps: f64,
    /// Means per frame: render, encode (kitty/sixel), draw (buffer diff and the write to the
    /// terminal), in ms.
    pub render_ms: f64,
    pub encode_ms: f64,
    pub draw_ms: f64,
    /// Bytes written to the terminal per frame: mean and largest.
    pub bytes_per_frame: f64,
    pub max_bytes_per_frame: usize,
    /// Mean reduced-resolution factor of the frames (1: full resolution).
    pub mean_factor: f64,
}

/// One frame to render.
struct Request {
    /// What to render (camera, filter, mode, …, the frame size and jitter).
    view: app::View,
    /// The scene's effects with the ones toggled off emptied, and the toggles on.
    effects: app::SceneEffects,
    toggles: u8,
    /// How to encode, and the cells the frame covers.
    graphics: Graphics,
    cells: (u16, u16),
    tmux: bool,
    /// Write the frame (at the scene's resolution) to this PNG instead of showing it.
    save: Option<PathBuf>,
}

impl Request {
    /// A frame of `app`'s view for a terminal of size `area` (reduced by `factor`), with the
    /// effects its toggles leave on.
    fn of(
        app: &App,
        area: Rect,
        factor: u32,
        jitter: bool,
        term: &graphics::Terminal,
        save: Option<PathBuf>,
    ) -> Request {
        let (image, _) = app.layout(area);
        Request {
            view: app::View {
                camera: app.camera,
                filter: app.filter,
                mode: app.mode,
                iso: app.iso,
                transfer: app.transfer(),
                shading: app.shading,
                step: app.step,
                slice: app.slice,
                frame: app.frame,
                full: app.frame_size(area),
                factor,
                jitter,
            },
            effects: app.effects(),
            toggles: app.toggles,
            graphics: term.graphics,
            cells: (image.width, image.height),
            tmux: term.tmux,
            save,
        }
    }
}

/// A rendered frame (or a saved PNG).
struct Done {
    shown: Shown,
    ms: f64,
    encode_ms: f64,
    factor: u32,
    moving: bool,
    samples_per_ray: f64,
    /// What the frame ran and counted, for the effects line.
    measured: app::Measured,
    saved: Option<Result<PathBuf, String>>,
    /// Why another frame of the volume could not be read (the old one is shown).
    note: Option<String>,
}

/// Plans frame `frame` of the scene's 4D volume: the scene read again with `--frame`.
fn plan_frame(scene: &crate::scene::Scene, frame: usize) -> Result<Plan, String> {
    let mut scene = scene.clone();
    scene.read.frame = Some(frame);
    scene.volume.frame = None;
    scene.plan().map_err(|e| e.to_string())
}

/// Renders requests on `plan`, always the newest one waiting; a request for another frame of
/// a 4D volume first reads it from `scene`.
fn worker(
    mut plan: Plan,
    scene: Option<crate::scene::Scene>,
    rx: mpsc::Receiver<Request>,
    tx: mpsc::Sender<Done>,
) {
    let phong = plan.settings().shading.unwrap_or_default();
    let scene_size = (plan.settings().width, plan.settings().height);
    let mut kitty_frames = 0usize;
    while let Ok(mut req) = rx.recv() {
        // Supersede frame changes too: only the newest frame asked for is read.
        let mut note = None;
        let mut load = |req: &Request, plan: &mut Plan| {
            if let Some(scene) = &scene
                && req.view.frame != plan.volume().frames().index
            {
                match plan_frame(scene, req.view.frame) {
                    Ok(p) => *plan = p,
                    Err(e) => note = Some(e),
                }
            }
        };
        // Supersede: skip to the newest request, but never drop a save.
        while let Ok(next) = rx.try_recv() {
            if req.save.is_some() {
                load(&req, &mut plan);
                let _ = tx.send(render(
                    &mut plan,
                    &req,
                    phong,
                    scene_size,
                    &mut kitty_frames,
                ));
            }
            req = next;
        }
        load(&req, &mut plan);
        let mut done = render(&mut plan, &req, phong, scene_size, &mut kitty_frames);
        done.note = note;
        if tx.send(done).is_err() {
            return;
        }
    }
}

fn render(
    plan: &mut Plan,
    req: &Request,
    phong: Phong,
    scene_size: (u32, u32),
    kitty_frames: &mut usize,
) -> Done {
    // The filter first, then every setting in one change: the skip grid, the gradient method
    // and the effects are re-derived once for the frame, not once per setting.
    let v = &req.view;
    if let Err(e) = plan.set_filter(v.filter, plan.asked_gradient()) {
        unreachable!("the viewer offers only the lattice's filters: {e}");
    }
    plan.change(|s| {
        s.camera = v.camera;
        (s.width, s.height) = if req.save.is_some() {
            scene_size
        } else {
            Ladder { factor: v.factor }.size(v.full)
        };
        s.mode = v.mode;
        s.iso = v.iso;
        s.transfer = v.transfer.clone();
        s.step = v.step;
        s.slice = v.slice;
        s.jitter = v.jitter;
        s.shading = v.shading.then_some(phong);
        req.effects.apply(s);
    });
    let factor = if req.save.is_some() { 1 } else { v.factor };
    let frame = render_plan(plan);
    let measured = app::Measured {
        view: v.clone(),
        toggles: req.toggles,
        ms: frame.ms,
        ran: plan.effects(),
        stats: frame.stats,
        shadow_volume_ms: plan.shadow_volume_cost().map(|c| c.ms),
        occlusion_volume_ms: plan.occlusion_volume_cost().map(|c| c.ms),
    };
    let done = |shown, encode_ms, saved| Done {
        shown,
        ms: frame.ms,
        encode_ms,
        factor,
        moving: !v.jitter,
        samples_per_ray: frame.stats.samples as f64 / frame.stats.rays.max(1) as f64,
        measured: measured.clone(),
        saved,
        note: None,
    };
    let (w, h) = (frame.image.width, frame.image.height);
    let rgb = frame.image.to_srgb8();
    if let Some(p) = &req.save {
        let saved = frame
            .image
            .write_png(p)
            .map(|()| p.clone())
            .map_err(|e| format!("cannot write {}: {e}", p.display()));
        let shown = Shown {
            rgb,
            width: w,
            height: h,
            pixels: None,
        };
        return done(shown, 0.0, Some(saved));
    }
    let t0 = Instant::now();
    // Half blocks and sixels need the full pixel count: enlarge a reduced frame here. Kitty
    // frames travel reduced and the terminal scales them to the cells.
    let (rgb, w, h) = if factor > 1 && !matches!(req.graphics, Graphics::Kitty { .. }) {
        (
            graphics::upscale(&rgb, (w, h), factor, v.full),
            v.full.0,
            v.full.1,
        )
    } else {
        (rgb, w, h)
    };
    let pixels = match req.graphics {
        Graphics::Halfblock => None,
        Graphics::Kitty { compress } => {
            let id = kitty::IDS[*kitty_frames % 2];
            let previous = (*kitty_frames > 0).then(|| kitty::IDS[(*kitty_frames + 1) % 2]);
            *kitty_frames += 1;
            let opts = kitty::Options {
                compress,
                tmux: req.tmux,
            };
            Some(kitty::encode(&rgb, (w, h), req.cells, id, previous, opts))
        }
        Graphics::Sixel => sixel::encode(&rgb, w, h, v.jitter).ok(),
    };
    let encode_ms = t0.elapsed().as_secs_f64() * 1e3;
    let shown = Shown {
        rgb,
        width: w,
        height: h,
        pixels: pixels.map(|p| (p, req.cells.0, req.cells.1)),
    };
    done(shown, encode_ms, None)
}

/// Counts the bytes written to the terminal, for the status bar.
struct Counting<W: Write> {
    inner: W,
    bytes: Arc<AtomicUsize>,
}

impl<W: Write> Write for Counting<W> {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(b)?;
        self.bytes.fetch_add(n, Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Runs the viewer on `plan` until the user quits (or, with `--benchmark`, until it has shown
/// the frames asked for, then returns what it measured).
pub fn run(plan: Plan, opts: Options) -> Result<Option<BenchReport>, ViewError> {
    if !std::io::stdout().is_terminal() {
        return Err(ViewError::NotATerminal);
    }
    save_terminal();
    // Ask the terminal before anything reads events from standard input.
    let term = graphics::detect(opts.graphics);
    // A first look's function is the mode's default stretched onto its window: the viewer
    // keeps the default as the scene's preset and the window, so that `t` stretches every
    // preset onto it and `[`/`]` move it.
    let mode = plan.settings().mode;
    let scene_transfer = match plan.first_look() {
        Some(_) => crate::scene::FirstLook::shape(mode),
        None => plan.settings().transfer.clone(),
    };
    let mut app = App::new(
        plan.volume().lattice(),
        plan.settings().camera,
        plan.filter(),
        mode,
    )
    .with_scene_transfer(scene_transfer)
    .with_scene_effects(app::SceneEffects::of(plan.settings()));
    // A file of spline coefficients has one filter: its spline (`recon::build::check_volume`).
    if plan.volume().coefficients_of().is_some() {
        app.filters = vec![plan.filter()];
    }
    if let Some((look, _)) = plan.first_look() {
        app.window = look.window(mode);
        app.message = Some(
            if look.file_window.is_some() && mode == crate::render::Mode::Slice {
                "first look in the file's display window (w: the next)"
            } else {
                "first look from the histogram"
            }
            .into(),
        );
    }
    app.windows = plan
        .volume()
        .windows()
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let n = crate::scene::first_look::normalized_window(plan.volume(), w);
            (w.name(i), n)
        })
        .collect();
    // `w` starts from the window opened with: the file's first when a slice opened in it
    app.start_window = app.window;
    app.window_pick = match app.windows.first() {
        Some((_, w)) if *w == app.window => 0,
        _ => app.windows.len(),
    };
    app.iso = plan.settings().iso;
    app.step = plan.settings().step;
    app.slice = plan.settings().slice;
    app.domain = Some(*plan.domain());
    let vol = plan.volume();
    app.anatomy = app::Anatomy {
        patient: vol.space().is_patient(),
        neurological: plan.display().neurological,
        // BCC and FCC put a layer of samples every half coset spacing along each axis
        spacing: match vol.lattice() {
            crate::lattice::Lattice::Cc => vol.spacing(),
            _ => vol.spacing().map(|h| h / 2.0),
        },
        units: vol.units().map(|u| (u.to_string(), vol.raw_range())),
    };
    let frames = plan.volume().frames();
    (app.frame, app.frame_count, app.frame_axis) = (frames.index, frames.count, frames.axis);
    // Only a 4D volume needs its scene to read other frames.
    let scene = opts.scene.filter(|_| frames.count > 1);
    app.shading = plan.settings().shading.is_some();
    app.palette = colors::detect(opts.colors);
    app.graphics = term.graphics;
    app.cell_px = term.cell_px;

    let (req_tx, req_rx) = mpsc::channel::<Request>();
    let (done_tx, done_rx) = mpsc::channel::<Done>();
    let handle = std::thread::spawn(move || worker(plan, scene, req_rx, done_tx));

    let bytes = Arc::new(AtomicUsize::new(0));
    let backend = ratatui::backend::CrosstermBackend::new(Counting {
        inner: std::io::stdout(),
        bytes: bytes.clone(),
    });
    ratatui::crossterm::terminal::enable_raw_mode()?;
    execute!(
        std::io::stdout(),
        ratatui::crossterm::terminal::EnterAlternateScreen,
        EnableMouseCapture
    )?;
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        restore();
        hook(info);
    }));
    let result = (|| {
        let mut terminal = ratatui::Terminal::new(backend)?;
        let mut ev = EventLoop {
            app: &mut app,
            term,
            bytes: &bytes,
            req_tx: &req_tx,
            ladder: Ladder::new(term.graphics),
            bench: opts.benchmark.map(Bench::new),
            kitty_visible: false,
        };
        ev.run(&mut terminal, &done_rx)
    })();
    if matches!(term.graphics, Graphics::Kitty { .. }) {
        let mut out = String::new();
        kitty::push(&mut out, kitty::DELETE_ALL, term.tmux);
        let _ = std::io::stdout().write_all(out.as_bytes());
    }
    restore();
    drop(req_tx);
    let _ = handle.join();
    result
}

/// The terminal's line settings as the viewer found them, before anything (the graphics
/// query of `--graphics auto` included) changed them.
#[cfg(unix)]
static FOUND_TERMIOS: std::sync::OnceLock<libc::termios> = std::sync::OnceLock::new();

/// Keeps the terminal's settings as found, to give back on every exit ([`restore`]).
fn save_terminal() {
    #[cfg(unix)]
    {
        // SAFETY: tcgetattr writes a termios for a valid descriptor; a zeroed termios is a
        // valid value to pass it, and it is only kept when the call succeeds.
        let mut t: libc::termios = unsafe { std::mem::zeroed() };
        if unsafe { libc::tcgetattr(libc::STDIN_FILENO, &mut t) } == 0 {
            let _ = FOUND_TERMIOS.set(t);
        }
    }
}

/// Leaves raw mode, mouse capture and the alternate screen, shows the cursor, and gives the
/// terminal back the settings it had when the viewer started: crossterm's own restore goes
/// back to what it saw when it entered raw mode, which inside tmux could already be the
/// graphics query's unfinished raw settings (`-icanon -echo` left after `q`).
fn restore() {
    let _ = ratatui::crossterm::terminal::disable_raw_mode();
    let _ = execute!(
        std::io::stdout(),
        DisableMouseCapture,
        ratatui::crossterm::terminal::LeaveAlternateScreen,
        ratatui::crossterm::cursor::Show
    );
    #[cfg(unix)]
    if let Some(t) = FOUND_TERMIOS.get() {
        // SAFETY: `t` came from tcgetattr on the same descriptor.
        unsafe {
            libc::tcsetattr(libc::STDIN_FILENO, libc::TCSANOW, t);
        }
    }
}

/// `--benchmark` counters.
struct Bench {
    target: usize,
    start: Instant,
    frames: usize,
    render_ms: f64,
    encode_ms: f64,
    draw_ms: f64,
    bytes: usize,
    max_bytes: usize,
    factors: u64,
}

impl Bench {
    fn new(target: usize) -> Bench {
        Bench {
            target: target.max(1),
            start: Instant::now(),
            frames: 0,
            render_ms: 0.0,
            encode_ms: 0.0,
            draw_ms: 0.0,
            bytes: 0,
            max_bytes: 0,
            factors: 0,
        }
    }
}

/// Seconds over which the status bar's frame rate is measured.
const FPS_WINDOW: Duration = Duration::from_secs(1);

struct EventLoop<'a> {
    app: &'a mut App,
    term: graphics::Terminal,
    bytes: &'a AtomicUsize,
    req_tx: &'a mpsc::Sender<Request>,
    ladder: Ladder,
    bench: Option<Bench>,
    /// A kitty image is on screen (and must be deleted before cells are drawn there).
    kitty_visible: bool,
}

type Term<W> = ratatui::Terminal<ratatui::backend::CrosstermBackend<Counting<W>>>;

impl EventLoop<'_> {
    /// Asks for a frame of the current view: a still frame (`jitter`, full resolution), a moving
    /// one (no jitter, on the ladder), or a save.
    fn request(&self, size: ratatui::layout::Size, jitter: bool, save: Option<PathBuf>) {
        let area = Rect::new(0, 0, size.width, size.height);
        let factor = if jitter { 1 } else { self.ladder.factor };
        let _ = self.req_tx.send(Request::of(
            self.app, area, factor, jitter, &self.term, save,
        ));
    }

    /// Draws, counting the bytes sent; first removes kitty images when none should show.
    fn draw<W: Write>(&mut self, terminal: &mut Term<W>) -> Result<(usize, f64), ViewError> {
        let t0 = Instant::now();
        let before = self.bytes.load(Ordering::Relaxed);
        let kitty = matches!(self.term.graphics, Graphics::Kitty { .. });
        let pixels = matches!(
            &self.app.image,
            Some(Shown {
                pixels: Some(_),
                ..
            })
        );
        let show = kitty && pixels && !self.app.help;
        if self.kitty_visible && !show {
            let mut out = String::new();
            kitty::push(&mut out, kitty::DELETE_ALL, self.term.tmux);
            terminal.backend_mut().write_all(out.as_bytes())?;
        }
        self.kitty_visible = show;
        terminal.draw(|f| self.app.draw(f))?;
        let n = self.bytes.load(Ordering::Relaxed) - before;
        Ok((n, t0.elapsed().as_secs_f64() * 1e3))
    }

    fn run<W: Write>(
        &mut self,
        terminal: &mut Term<W>,
        done_rx: &mpsc::Receiver<Done>,
    ) -> Result<Option<BenchReport>, ViewError> {
        let mut last_input = Instant::now();
        // A benchmark never renders still frames.
        let mut still_sent = self.bench.is_some();
        let mut drag: Option<(u16, u16)> = None;
        let mut shown_at: VecDeque<Instant> = VecDeque::new();
        let mut saves = 0u32;
        // SIGTERM, and SIGHUP when the terminal goes away: restore the terminal and exit from a
        // thread of its own. (A flag checked by this loop is not enough: once the pty has hung
        // up, crossterm's `read` spins inside the call and the loop never sees the flag.)
        #[cfg(unix)]
        {
            // SIGINT from outside too (Ctrl-C in raw mode is a key, handled as one).
            use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
            let mut signals = signal_hook::iterator::Signals::new([SIGTERM, SIGHUP, SIGINT])?;
            std::thread::spawn(move || {
                if signals.forever().next().is_some() {
                    restore();
                    std::process::exit(0);
                }
            });
        }
        self.request(terminal.size()?, false, None);
        let mut last_play = Instant::now();
        loop {
            let mut frame: Option<Done> = None;
            while let Ok(d) = done_rx.try_recv() {
                if let Some(saved) = d.saved {
                    self.app.message = Some(match saved {
                        Ok(p) => format!("saved {}", p.display()),
                        Err(e) => e,
                    });
                    self.draw(terminal)?;
                } else {
                    frame = Some(d);
                }
            }
            if let Some(d) = frame {
                let now = Instant::now();
                shown_at.push_back(now);
                while shown_at.len() > 2 && now - shown_at[0] > FPS_WINDOW {
                    shown_at.pop_front();
                }
                if shown_at.len() >= 2 {
                    let span = (now - shown_at[0]).as_secs_f64();
                    self.app.fps = (shown_at.len() - 1) as f64 / span.max(1e-6);
                }
                if d.moving {
                    self.ladder.update(d.ms + d.encode_ms);
                }
                let app = &mut *self.app;
                if let Some(n) = d.note {
                    app.message = Some(n);
                    app.playing = false;
                }
                app.frame_ms = d.ms;
                app.encode_ms = d.encode_ms;
                app.factor = d.factor;
                app.samples_per_ray = d.samples_per_ray;
                app.record(d.measured);
                app.image = Some(d.shown);
                let (n, draw_ms) = self.draw(terminal)?;
                self.app.bytes_per_frame = n;
                if let Some(b) = &mut self.bench {
                    b.frames += 1;
                    b.render_ms += d.ms;
                    b.encode_ms += d.encode_ms;
                    b.draw_ms += draw_ms;
                    b.bytes += n;
                    b.max_bytes = b.max_bytes.max(n);
                    b.factors += d.factor as u64;
                    if b.frames >= b.target {
                        return Ok(Some(self.report(terminal.size()?)));
                    }
                    self.app.orbit(3.0, 0.0);
                    self.request(terminal.size()?, false, None);
                }
            }
            if self.app.playing && last_play.elapsed() >= app::PLAY_INTERVAL {
                // Playing: the next frame at most every PLAY_INTERVAL; a slower read or render
                // shows fewer (the worker renders only the newest request).
                self.app.step_frame(1);
                last_play = Instant::now();
                last_input = last_play;
                still_sent = false;
                self.request(terminal.size()?, false, None);
            }
            if !still_sent && last_input.elapsed() >= app::IDLE {
                self.request(terminal.size()?, true, None);
                still_sent = true;
            }
            // Wait for input; briefly while a frame may be on its way, so that it is shown as
            // soon as it is done.
            let wait = if shown_at
                .back()
                .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
                || self.bench.is_some()
            {
                Duration::from_millis(1)
            } else {
                Duration::from_millis(10)
            };
            if !event::poll(wait)? {
                continue;
            }
            let app = &mut *self.app;
            let action = match event::read()? {
                Event::Key(k) if k.kind != KeyEventKind::Release => app.key(k),
                Event::Mouse(m) => match m.kind {
                    MouseEventKind::ScrollUp => app.zoom(1.0 / app::ZOOM_STEP),
                    MouseEventKind::ScrollDown => app.zoom(app::ZOOM_STEP),
                    MouseEventKind::Down(MouseButton::Left) => {
                        drag = Some((m.column, m.row));
                        Action::None
                    }
                    MouseEventKind::Drag(MouseButton::Left) => {
                        let (x0, y0) = drag.unwrap_or((m.column, m.row));
                        drag = Some((m.column, m.row));
                        app.orbit(
                            2.0 * (m.column as f32 - x0 as f32),
                            4.0 * (m.row as f32 - y0 as f32),
                        )
                    }
                    _ => Action::None,
                },
                Event::Resize(..) => {
                    // The old frame was encoded for the old size: show nothing until the new
                    // one arrives (a larger sixel could scroll the screen).
                    app.image = None;
                    Action::Render
                }
                _ => Action::None,
            };
            match action {
                Action::None => {}
                Action::Quit => return Ok(None),
                Action::Redraw => {
                    self.draw(terminal)?;
                }
                Action::Render => {
                    last_input = Instant::now();
                    still_sent = self.bench.is_some();
                    self.request(terminal.size()?, false, None);
                }
                Action::Save => {
                    saves += 1;
                    let path = PathBuf::from(format!("bravais-view-{saves}.png"));
                    self.app.message = Some(format!("saving {} …", path.display()));
                    self.request(terminal.size()?, true, Some(path));
                    self.draw(terminal)?;
                }
            }
        }
    }

    fn report(&self, size: ratatui::layout::Size) -> BenchReport {
        let b = self.bench.as_ref().expect("benchmarking");
        let area = Rect::new(0, 0, size.width, size.height);
        let (image, _) = self.app.layout(area);
        let (w, h) = self.app.frame_size(area);
        let n = b.frames as f64;
        let seconds = b.start.elapsed().as_secs_f64();
        BenchReport {
            graphics: self.term.graphics.to_string(),
            cells: [image.width, image.height],
            pixels: [w, h],
            frames: b.frames,
            seconds,
            fps: n / seconds,
            render_ms: b.render_ms / n,
            encode_ms: b.encode_ms / n,
            draw_ms: b.draw_ms / n,
            bytes_per_frame: b.bytes as f64 / n,
            max_bytes_per_frame: b.max_bytes,
            mean_factor: b.factors as f64 / n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::effects::Effect;
    use ratatui::crossterm::event::{KeyCode, KeyEvent};

    #[test]
    fn frames_count_the_effects_the_toggles_leave_on() {
        let mut plan = crate::scene::Scene::parse(app::EFFECTS_SCENE)
            .unwrap()
            .plan()
            .unwrap();
        let s = plan.settings();
        let (phong, size) = (s.shading.unwrap_or_default(), (s.width, s.height));
        let mut a = App::new(plan.volume().lattice(), s.camera, plan.filter(), s.mode)
            .with_scene_effects(app::SceneEffects::of(s));
        a.shading = true;
        let term = graphics::Terminal {
            graphics: Graphics::Halfblock,
            cell_px: graphics::DEFAULT_CELL_PX,
            tmux: false,
        };
        let area = Rect::new(0, 0, 40, 20);
        let frame = |a: &mut App, plan: &mut Plan| {
            let req = Request::of(a, area, 1, true, &term, None);
            let done = render(plan, &req, phong, size, &mut 0);
            a.record(done.measured.clone());
            done.measured
        };
        let m = frame(&mut a, &mut plan);
        for e in [
            Effect::Clipping,
            Effect::Lights,
            Effect::Shadows,
            Effect::AmbientOcclusion,
            Effect::GradientOpacity,
        ] {
            assert!(m.ran.contains(e), "{e:?} runs");
        }
        let st = m.stats;
        assert!(st.clipped_rays > 0 && st.light_evals > 0 && st.shadow_lookups > 0);
        assert!(st.ao_lookups > 0 && st.tf2d_lookups > 0, "{st:?}");
        assert!(m.shadow_volume_ms.is_some() && m.occlusion_volume_ms.is_some());
        let line = a.effects_line(200).unwrap();
        assert!(line.contains(" | vol sh "), "{line}");
        // Shadows off: no lookups, no volume; the line has both frames' times to compare.
        a.key(KeyEvent::from(KeyCode::Char('S')));
        let m = frame(&mut a, &mut plan);
        assert!(!m.ran.contains(Effect::Shadows));
        assert_eq!((m.stats.shadow_lookups, m.shadow_volume_ms), (0, None));
        assert!(m.stats.light_evals > 0);
        let line = a.effects_line(200).unwrap();
        assert!(
            line.contains(" shad off(") && line.contains("ms)"),
            "{line}"
        );
        assert!(a.cost(app::Toggle::Shadows).is_some());
        a.key(KeyEvent::from(KeyCode::Char('S')));
        let m = frame(&mut a, &mut plan);
        assert!(m.ran.contains(Effect::Shadows) && m.stats.shadow_lookups > 0);
        // The measured difference, whatever its sign (tiny frames: within the noise).
        let line = a.effects_line(200).unwrap();
        let cost = a.cost(app::Toggle::Shadows).expect("both frames measured");
        assert!(
            line.contains(&format!(" shad{} ", app::signed_ms(cost))),
            "{line}"
        );
    }
}
