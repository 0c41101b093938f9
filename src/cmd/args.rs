//! Options several commands share: the render options (`render`, `view`, `profile`): the
//! scene overrides ([`Overrides`], defined once in the library) and where the frame goes; and
//! how volume files are read ([`ReadArgs`]: `render`, `view`, `profile`, `info`, `convert`).

use std::path::PathBuf;

use clap::Args;

pub use crate::scene::overrides::{
    Overrides, ReadOverrides as ReadArgs, parse_elem, parse_size, parse_triple,
};

/// The render options over a scene (`render`, `view`, `profile`).
#[derive(Args, Clone, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: Overrides,
    /// Worker threads (default: all cores; more than the cores are bounded by them, with a
    /// note).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output image: PNG, or JPEG when the name ends in .jpg or .jpeg (another extension is
    /// refused).
    #[arg(short, long, default_value = "bravais.png")]
    pub output: PathBuf,
    /// Print one JSON object with the render's settings and counters.
    #[arg(long)]
    pub json: bool,
}

impl RenderArgs {
    /// The scene these options ask for: [`Overrides::build_scene`].
    pub fn scene(&self) -> Result<crate::scene::Scene, crate::scene::overrides::OverrideError> {
        self.scene.clone().build_scene()
    }

    /// The worker threads to use: `--threads` bounded by the cores (a note on stderr when it
    /// asked for more: each thread has a stack, and `--threads 4294967296` would spawn until
    /// the process limit), `None` (all cores) without it or for 0.
    pub fn threads(&self) -> Option<usize> {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        match self.threads {
            None | Some(0) => None,
            Some(n) if n > cores => {
                eprintln!(
                    "bravais: note: --threads {n} is more than the {cores} cores here; using {cores}"
                );
                Some(cores)
            }
            n => n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_or_say_what_they_must_be() {
        assert_eq!(parse_size("640x480"), Ok([640, 480]));
        assert_eq!(parse_size("8X 4"), Ok([8, 4]));
        assert_eq!(
            parse_size("640"),
            Err("size '640' must be WxH, e.g. 512x512".into())
        );
        assert_eq!(parse_triple::<usize>("1, 2,3"), Ok([1, 2, 3]));
        assert_eq!(
            parse_triple::<usize>("1,2"),
            Err("'1,2' must be exactly three numbers X,Y,Z".into())
        );
        assert!(
            parse_elem("u128")
                .unwrap_err()
                .starts_with("unknown voxel type 'u128'")
        );
    }
}
