//! `bravais view`: the interactive terminal viewer ([`crate::tui`]) on a scene or volume.

use clap::Args;

use super::CmdResult;
use super::args::RenderArgs;

/// `bravais view`: the render options, the graphics protocol and the benchmark.
#[derive(Args)]
pub struct ViewArgs {
    #[command(flatten)]
    pub render: RenderArgs,
    /// Graphics: auto (ask the terminal), halfblock, kitty or sixel.
    #[arg(long, default_value = "auto")]
    pub graphics: String,
    /// Half-block colours: auto (COLORTERM, tmux, TERM, else ask the terminal), truecolor or 256.
    #[arg(long, default_value = "auto")]
    pub colors: String,
    /// Orbit by itself for N frames, then quit and print what it measured (JSON, on stderr).
    #[arg(long, value_name = "N")]
    pub benchmark: Option<usize>,
}

/// Runs the viewer until the user quits (or the benchmark's frames are done).
pub fn run(a: ViewArgs) -> CmdResult<()> {
    use std::io::IsTerminal;
    let graphics: crate::tui::graphics::Choice = a.graphics.parse()?;
    let colors: crate::tui::colors::ColorChoice = a.colors.parse()?;
    if a.benchmark == Some(0) || a.benchmark.is_some_and(|n| n > 1_000_000) {
        return Err("--benchmark takes a frame count from 1 to 1000000".into());
    }
    // Refuse before loading anything when there is no terminal to draw on.
    if !std::io::stdout().is_terminal() {
        return Err(crate::tui::ViewError::NotATerminal.into());
    }
    let scene = a.render.scene()?;
    let plan = scene.plan()?;
    // Before the alternate screen: the lines stay on the terminal after the viewer exits.
    super::warn(&plan);
    let opts = crate::tui::Options {
        graphics,
        colors,
        benchmark: a.benchmark,
        scene: Some(scene),
    };
    if let Some(report) = crate::tui::run(plan, opts)? {
        eprintln!("{}", serde_json::to_string(&report)?);
    }
    Ok(())
}
