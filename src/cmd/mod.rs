//! The `bravais` command line: one module per command, each with its clap arguments and a
//! `run` that reads them, calls the library and prints. [`dispatch`] runs the parsed [`Cli`] and
//! turns its outcome into the exit code: 0 success, 1 a comparison beyond its tolerance
//! (`compare`, `render --backend both`), 2 an error (printed as `bravais: error: ...`).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod accuracy;
pub mod args;
pub mod compare;
pub mod convert;
pub mod info;
pub mod profile;
pub mod render;
pub mod study;
pub mod view;

/// What a command's `run` returns: its value, or the error `dispatch` prints (exit 2).
pub type CmdResult<T> = Result<T, Box<dyn std::error::Error>>;

// The whole command line; `about` is explicit, so no doc comment here (it would become the
// long help).
#[derive(Parser)]
#[command(
    name = "bravais",
    version,
    about = "Volume raycaster for CC, BCC and FCC lattices"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The commands, each with its arguments.
#[derive(Subcommand)]
pub enum Command {
    /// Render a scene (or the embedded default: Marschner–Lobb on BCC, DC-spline, shaded iso).
    Render(Box<render::RenderCmd>),
    /// View a scene or volume interactively in the terminal (keys: `?`).
    View(Box<view::ViewArgs>),
    /// Measure a filter's error against the exact signal, and its cost per evaluation.
    Accuracy(accuracy::AccuracyArgs),
    /// Describe a volume file.
    Info(info::InfoArgs),
    /// Where a scene's frame time goes: per-sample costs, stage shares, skipping, threads.
    Profile(Box<profile::ProfileArgs>),
    /// Compare two PNGs (RMSE, PSNR, max/mean abs difference); exit 1 when beyond --max-abs.
    Compare(compare::CompareArgs),
    /// What accuracy costs in time: every lattice and filter at several sample counts (errors,
    /// costs, renders), written as study.md, study.csv, plots and an image grid.
    Study(study::StudyArgs),
    /// Resample a volume to another lattice (CC, BCC, FCC) or sample count; writes NRRD.
    Convert(Box<convert::ConvertArgs>),
}

impl Command {
    /// Whether Ctrl-C should remove half-written outputs; the viewer restores the terminal
    /// itself instead.
    pub fn cleans_up_on_interrupt(&self) -> bool {
        !matches!(self, Command::View(_))
    }
}

/// Runs the parsed command line and returns the process's exit code.
pub fn dispatch(cli: Cli) -> ExitCode {
    let r = match cli.command {
        Command::Render(a) => render::run(*a),
        Command::View(a) => view::run(*a).map(|()| ExitCode::SUCCESS),
        Command::Accuracy(a) => accuracy::run(a).map(|()| ExitCode::SUCCESS),
        Command::Info(a) => info::run(a).map(|()| ExitCode::SUCCESS),
        Command::Profile(a) => profile::run(*a).map(|()| ExitCode::SUCCESS),
        Command::Study(a) => study::run(a).map(|()| ExitCode::SUCCESS),
        Command::Convert(a) => convert::run(*a).map(|()| ExitCode::SUCCESS),
        Command::Compare(a) => compare::run(a),
    };
    r.unwrap_or_else(|e| {
        eprintln!("bravais: error: {}", crate::message::text(&e.to_string()));
        ExitCode::from(2)
    })
}

/// Prints the plan's warnings on stderr.
/// A command-line error in one line, like every other bravais error: clap's message with its
/// `[possible values: …]` and tip, without the usage block and the pointer to `--help`.
pub fn one_line(e: &clap::Error) -> String {
    e.render()
        .to_string()
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:")
        })
        .map(|l| l.strip_prefix("error: ").unwrap_or(l))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Prints the plan's warnings, and the first look's choice (a file opened without a scene) as
/// a scene that can be pasted into a file, on stderr.
pub fn warn(plan: &crate::scene::Plan) {
    for w in plan.warnings() {
        eprintln!("bravais: warning: {}", crate::message::line(w));
    }
    if let Some((look, text)) = plan.first_look() {
        let from_file =
            look.file_window.is_some() && plan.settings().mode == crate::render::Mode::Slice;
        eprintln!(
            "bravais: note: no scene given: {}; as a scene file:",
            if from_file {
                "the slice is drawn in the file's first display window (WindowCenter/WindowWidth; bravais info lists them)"
            } else {
                "isovalue and transfer function chosen from the volume's histogram (Otsu's threshold, 99.5th percentile)"
            }
        );
        eprint!("{text}");
    }
}

/// The progress bar of a long command (`study`, `convert`): elapsed time, bar, percent, ETA,
/// then `tail` (e.g. `" {msg}"`).
pub fn progress_bar(len: u64, tail: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{wide_bar}}] {{percent:>3}}% ETA {{eta_precise}}{tail}"
        ))
        .expect("a valid progress template")
        .progress_chars("=> "),
    );
    bar
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn the_help_names_every_command() {
        let help = Cli::command().render_long_help().to_string();
        for c in [
            "render", "view", "accuracy", "info", "profile", "compare", "study", "convert",
        ] {
            assert!(help.contains(c), "{c} missing from\n{help}");
        }
        let mut cli = Cli::command();
        let render = cli.find_subcommand_mut("render").expect("a render command");
        let help = render.render_help().to_string();
        assert!(help.contains("--backend <BACKEND>"), "{help}");
        assert!(help.contains("--non-finite <POLICY>"), "{help}");
    }

    #[test]
    fn options_parse_into_their_commands() {
        let cli = Cli::try_parse_from(["bravais", "render", "--size", "32x16", "--azimuth", "-30"])
            .unwrap();
        let Command::Render(r) = cli.command else {
            panic!("not render")
        };
        assert_eq!(r.render.scene.size, Some([32, 16]));
        assert_eq!(r.render.scene.azimuth, Some(-30.0));
        assert_eq!(r.backend, "cpu");
        let view = Cli::try_parse_from(["bravais", "view"]).unwrap();
        assert!(!view.command.cleans_up_on_interrupt());
    }
}
