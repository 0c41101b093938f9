//! The `bravais` binary: checks the CPU, parses the command line, installs the interrupt handler
//! and runs the command ([`bravais::cmd`]). Nothing else lives here.

use std::process::ExitCode;

use clap::Parser as _;

use bravais::cmd::{self, Cli};

/// bravais is built for x86-64-v3 (AVX2 + FMA, `.cargo/config.toml`); say so instead of dying on
/// an illegal instruction on an older CPU.
fn check_cpu() -> Result<(), String> {
    #[cfg(target_arch = "x86_64")]
    if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
        return Err(
            "this CPU lacks AVX2/FMA, which this build of bravais requires (x86-64-v3); \
             rebuild with RUSTFLAGS=\"-C target-cpu=native\" cargo build --release"
                .into(),
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    if let Err(e) = check_cpu() {
        eprintln!("bravais: error: {e}");
        return ExitCode::from(2);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            eprintln!(
                "bravais: error: {}",
                bravais::message::line(&cmd::one_line(&e))
            );
            return ExitCode::from(2);
        }
        Err(e) => e.exit(),
    };
    // Ctrl-C removes half-written outputs (the viewer restores the terminal itself).
    if cli.command.cleans_up_on_interrupt()
        && let Err(e) = bravais::atomic::clean_up_on_interrupt()
    {
        eprintln!("bravais: error: cannot install the interrupt handler: {e}");
        return ExitCode::from(2);
    }
    cmd::dispatch(cli)
}
