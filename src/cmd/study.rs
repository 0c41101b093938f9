//! `bravais study`: what accuracy costs in time ([`crate::study`]), measured with a progress bar
//! and written to a directory.

use std::path::PathBuf;

use clap::Args;

use super::CmdResult;
use crate::study;

/// `bravais study`: which study, and where it is written.
#[derive(Args)]
pub struct StudyArgs {
    /// The quick study (under a minute: fewer counts, 128x128 renders, fewer points), for CI.
    #[arg(long)]
    pub quick: bool,
    /// Output directory (created when missing; files in it are replaced).
    #[arg(short, long, default_value = "study")]
    pub output: PathBuf,
    /// Measure nothing: redraw the charts of the study in DIR from its study.csv.
    #[arg(long, value_name = "DIR", conflicts_with = "quick")]
    pub replot: Option<PathBuf>,
    /// The study's child under callgrind (`study::counted`): renders the reduced frames of
    /// SIGNAL:LATTICE:COUNT:SIZE and lists them on stdout.
    #[arg(long, hide = true, value_name = "SPEC", conflicts_with_all = ["quick", "replot"])]
    pub counted_frames: Option<String>,
}

/// Runs the study and lists the files it wrote.
pub fn run(a: StudyArgs) -> CmdResult<()> {
    if let Some(spec) = &a.counted_frames {
        let spec = study::counted::Spec::parse(spec)?;
        study::counted::frames(&spec, &mut std::io::stdout().lock())?;
        return Ok(());
    }
    if let Some(dir) = &a.replot {
        println!("charts of {} redrawn from its study.csv:", dir.display());
        for p in study::replot::replot(dir)? {
            println!("  {}", p.display());
        }
        return Ok(());
    }
    let config = if a.quick {
        study::Config::quick()
    } else {
        study::Config::full()
    };
    // Refuse an unwritable directory before minutes of measuring, not after.
    study::check_output(&a.output)?;
    let bar = super::progress_bar(study::work_total(&config), " {msg}");
    let s = study::run(&config, &mut |msg, done| {
        bar.set_message(msg.to_string());
        bar.inc(done);
    });
    bar.finish_and_clear();
    let command = format!(
        "bravais study{} -o {}",
        if a.quick { " --quick" } else { "" },
        a.output.display()
    );
    let written = study::write(&s, &a.output, &command)?;
    println!(
        "study ({}): {} measurements in {:.1} s, written to {}:",
        config.name,
        s.rows.len(),
        s.seconds,
        a.output.display()
    );
    for p in written {
        println!("  {}", p.display());
    }
    Ok(())
}
