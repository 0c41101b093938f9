//! `bravais view`: an interactive terminal viewer on the fast CPU path.
//!
//! The input thread reads keys and the mouse (crossterm) and never waits for a frame: frames are
//! rendered by a worker thread that always takes the newest request and drops older ones, so a
//! camera that moved again supersedes the frame in flight. While the user is moving, the worker
//! renders at the terminal's cell resolution (two pixels per cell row) without jitter, so frames
//! are stable and the cell diff stays small; once input has been idle for [`app::IDLE`], the
//! same view is rendered again with jitter on. `p` renders the scene's full resolution and
//! writes it as a PNG.
//!
//! The terminal is restored on quit, on error, on panic (a panic hook restores it before the
//! message is printed) and on SIGTERM/SIGHUP (a signal thread restores it and exits with 0). Standard output must be a terminal; otherwise [`ViewError::NotATerminal`] points to
//! `bravais render`.

pub mod app;
pub mod halfblock;

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{
    self, DisableMouseCapture, EnableMouseCapture, Event, KeyEventKind, MouseButton, MouseEventKind,
};
use ratatui::crossterm::execute;

use crate::pipeline::render_plan;
use crate::recon::GradientMethod;
use crate::render::{Camera, Mode, Phong};
use crate::scene::Plan;
use crate::volume::gradients;
use app::{Action, App};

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

/// One frame to render.
struct Request {
    camera: Camera,
    filter: crate::recon::FilterKind,
    mode: Mode,
    iso: f32,
    shading: bool,
    step: f32,
    width: u32,
    height: u32,
    jitter: bool,
    /// Write the frame to this PNG instead of showing it.
    save: Option<PathBuf>,
}

/// A rendered frame (or a saved PNG).
struct Done {
    rgb: Vec<u8>,
    width: u32,
    height: u32,
    ms: f64,
    samples_per_ray: f64,
    saved: Option<Result<PathBuf, String>>,
}

/// Renders requests on `plan`, always the newest one waiting.
fn worker(mut plan: Plan, rx: mpsc::Receiver<Request>, tx: mpsc::Sender<Done>) {
    let phong = plan.settings.shading.unwrap_or_default();
    let full = (plan.settings.width, plan.settings.height);
    while let Ok(mut req) = rx.recv() {
        // Supersede: skip to the newest request, but never drop a save.
        while let Ok(next) = rx.try_recv() {
            if req.save.is_some() {
                let _ = tx.send(render(&mut plan, &req, phong, full));
            }
            req = next;
        }
        if tx.send(render(&mut plan, &req, phong, full)).is_err() {
            return;
        }
    }
}

fn render(plan: &mut Plan, req: &Request, phong: Phong, full: (u32, u32)) -> Done {
    let s = &mut plan.settings;
    s.camera = req.camera;
    s.mode = req.mode;
    s.iso = req.iso;
    s.step = req.step;
    s.jitter = req.jitter;
    s.shading = req.shading.then_some(phong);
    (s.width, s.height) = if req.save.is_some() {
        full
    } else {
        (req.width, req.height)
    };
    if req.shading && plan.gradient == GradientMethod::Precomputed && plan.gradients.is_none() {
        plan.gradients = Some(gradients::precompute(&plan.volume));
    }
    // The skip grid depends on the filter's support, the mode and the isovalue.
    plan.filter = req.filter;
    plan.refresh_skip();
    let frame = render_plan(plan);
    let saved = req.save.as_ref().map(|p| {
        frame
            .image
            .write_png(p)
            .map(|()| p.clone())
            .map_err(|e| format!("cannot write {}: {e}", p.display()))
    });
    Done {
        rgb: frame.image.to_srgb8(),
        width: frame.image.width,
        height: frame.image.height,
        ms: frame.ms,
        samples_per_ray: frame.stats.samples as f64 / frame.stats.rays.max(1) as f64,
        saved,
    }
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

/// Runs the viewer on `plan` until the user quits.
pub fn run(plan: Plan) -> Result<(), ViewError> {
    if !std::io::stdout().is_terminal() {
        return Err(ViewError::NotATerminal);
    }
    let mut app = App::new(
        plan.volume.lattice(),
        plan.settings.camera,
        plan.filter,
        plan.settings.mode,
    );
    app.iso = plan.settings.iso;
    app.step = plan.settings.step;
    app.shading = plan.settings.shading.is_some();
    app.palette = halfblock::Palette::from_env();

    let (req_tx, req_rx) = mpsc::channel::<Request>();
    let (done_tx, done_rx) = mpsc::channel::<Done>();
    let handle = std::thread::spawn(move || worker(plan, req_rx, done_tx));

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
    let result = (|| -> Result<(), ViewError> {
        let mut terminal = ratatui::Terminal::new(backend)?;
        event_loop(&mut terminal, &mut app, &bytes, &req_tx, &done_rx)
    })();
    restore();
    drop(req_tx);
    let _ = handle.join();
    result
}

fn restore() {
    let _ = ratatui::crossterm::terminal::disable_raw_mode();
    let _ = execute!(
        std::io::stdout(),
        DisableMouseCapture,
        ratatui::crossterm::terminal::LeaveAlternateScreen,
        ratatui::crossterm::cursor::Show
    );
}

fn event_loop<W: Write>(
    terminal: &mut ratatui::Terminal<ratatui::backend::CrosstermBackend<Counting<W>>>,
    app: &mut App,
    bytes: &AtomicUsize,
    req_tx: &mpsc::Sender<Request>,
    done_rx: &mpsc::Receiver<Done>,
) -> Result<(), ViewError> {
    let request = |app: &App, size: ratatui::layout::Size, jitter: bool, save: Option<PathBuf>| {
        let (w, h) = App::frame_size(ratatui::layout::Rect::new(0, 0, size.width, size.height));
        Request {
            camera: app.camera,
            filter: app.filter,
            mode: app.mode,
            iso: app.iso,
            shading: app.shading,
            step: app.step,
            width: w,
            height: h,
            jitter,
            save,
        }
    };
    let mut last_input = Instant::now();
    let mut still_sent = false;
    let mut drag: Option<(u16, u16)> = None;
    let mut last_frame = Instant::now();
    let mut saves = 0u32;
    // SIGTERM, and SIGHUP when the terminal goes away: restore the terminal and exit from a
    // thread of its own. (A flag checked by this loop is not enough: once the pty has hung up,
    // crossterm's `read` spins inside the call and the loop never sees the flag.)
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGTERM, SIGHUP])?;
        std::thread::spawn(move || {
            if signals.forever().next().is_some() {
                restore();
                std::process::exit(0);
            }
        });
    }
    let _ = req_tx.send(request(app, terminal.size()?, false, None));
    loop {
        let mut dirty = false;
        while let Ok(d) = done_rx.try_recv() {
            if let Some(saved) = d.saved {
                app.message = Some(match saved {
                    Ok(p) => format!("saved {}", p.display()),
                    Err(e) => e,
                });
            } else {
                let now = Instant::now();
                app.fps = 1.0 / now.duration_since(last_frame).as_secs_f64().max(1e-6);
                last_frame = now;
                app.frame_ms = d.ms;
                app.samples_per_ray = d.samples_per_ray;
                app.image = Some((d.rgb, d.width, d.height));
            }
            dirty = true;
        }
        if dirty {
            let before = bytes.load(Ordering::Relaxed);
            terminal.draw(|f| app.draw(f))?;
            app.bytes_per_frame = bytes.load(Ordering::Relaxed) - before;
        }
        if !still_sent && last_input.elapsed() >= app::IDLE {
            let _ = req_tx.send(request(app, terminal.size()?, true, None));
            still_sent = true;
        }
        if !event::poll(Duration::from_millis(10))? {
            continue;
        }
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
            Event::Resize(..) => Action::Render,
            _ => Action::None,
        };
        match action {
            Action::None => {}
            Action::Quit => return Ok(()),
            Action::Redraw => {
                terminal.draw(|f| app.draw(f))?;
            }
            Action::Render => {
                last_input = Instant::now();
                still_sent = false;
                let _ = req_tx.send(request(app, terminal.size()?, false, None));
            }
            Action::Save => {
                saves += 1;
                let path = PathBuf::from(format!("bravais-view-{saves}.png"));
                app.message = Some(format!("saving {} …", path.display()));
                let _ = req_tx.send(request(app, terminal.size()?, true, Some(path)));
                terminal.draw(|f| app.draw(f))?;
            }
        }
    }
}
