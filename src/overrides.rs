//! Settings given on the command line that replace a scene's: the merge of `bravais render`'s
//! (and `view`'s, `profile`'s) options over a scene file or the embedded default scene.
//!
//! The rules, in the order they are checked:
//!
//! 1. A positional file that is a volume (a known volume extension, or any file when `--dims`
//!    describes headerless raw data) is `--volume` on the default scene; giving both is an error.
//! 2. `--volume` and `--signal` each replace the scene's volume source; giving both is an error.
//! 3. `--lattice` and `--samples` apply only to synthetic signals (a file brings its own lattice).
//! 4. Every other option given replaces the scene's value; absent options keep it.
//! 5. The reader options come from the command line; `--non-finite` wins over the scene's
//!    `volume.non_finite`.
//!
//! Values are kept as the strings the scene file holds; the scene's planning parses them.

use std::path::PathBuf;

use crate::scene::{Scene, SceneError};
use crate::volume::io::{self, Elem, NonFinite, RawSpec, ReadOptions};

/// Why the overrides do not apply: contradictory options, or a scene file that does not read.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// Options that contradict each other or the scene.
    #[error("{0}")]
    Conflict(String),
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// How volume files are read, as given on the command line (`--max-memory`, the headerless raw
/// layout, `--non-finite`); `None` is "not given".
#[derive(Clone, Debug, Default)]
pub struct ReadOverrides {
    pub max_memory: Option<u64>,
    pub dims: Option<[usize; 3]>,
    pub elem: Option<Elem>,
    /// `little` or `big`.
    pub endian: Option<String>,
    pub offset: Option<u64>,
    pub spacing: Option<[f64; 3]>,
    pub non_finite: Option<NonFinite>,
}

impl ReadOverrides {
    /// The reader options these flags ask for; raw-layout flags without `--dims --type` are an
    /// error rather than silently ignored.
    pub fn options(&self) -> Result<ReadOptions, String> {
        let mut o = ReadOptions::default();
        if let Some(m) = self.max_memory {
            o.max_bytes = m;
        }
        if let Some(n) = self.non_finite {
            o.non_finite = n;
        }
        o.raw = match (self.dims, self.elem) {
            (Some(dims), Some(elem)) => Some(RawSpec {
                dims,
                elem,
                big_endian: self.endian.as_deref() == Some("big"),
                offset: self.offset.unwrap_or(0),
                spacing: self.spacing.unwrap_or([1.0; 3]),
            }),
            (None, None) => {
                if self.endian.is_some() || self.offset.is_some() || self.spacing.is_some() {
                    return Err("--endian, --offset and --spacing describe headerless raw data; give --dims X,Y,Z and --type T with them".into());
                }
                None
            }
            _ => {
                return Err("headerless raw data needs both --dims X,Y,Z and --type T".into());
            }
        };
        Ok(o)
    }
}

/// The render options given on the command line; `None` (or `false`) is "keep the scene's".
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// Scene file (TOML), or a volume file to show with the default scene's settings.
    pub scene: Option<PathBuf>,
    pub volume: Option<PathBuf>,
    pub signal: Option<String>,
    pub lattice: Option<String>,
    pub samples: Option<usize>,
    pub layout: Option<String>,
    pub bricks: Option<usize>,
    pub filter: Option<String>,
    pub gradient: Option<String>,
    pub mode: Option<String>,
    pub iso: Option<f64>,
    pub size: Option<[u32; 2]>,
    pub step: Option<f32>,
    pub azimuth: Option<f32>,
    pub elevation: Option<f32>,
    pub distance: Option<f32>,
    pub fov: Option<f32>,
    pub projection: Option<String>,
    pub roll: Option<f32>,
    pub shading: Option<String>,
    /// Turn jitter on.
    pub jitter: bool,
    pub termination: Option<f32>,
    /// Turn empty-space skipping off.
    pub no_skip: bool,
    /// Turn the scalar reference integrators on.
    pub reference: bool,
    pub read: ReadOverrides,
}

impl Overrides {
    /// The scene file named by [`Overrides::scene`] (or the embedded default scene) with these
    /// overrides applied.
    pub fn build_scene(mut self) -> Result<Scene, OverrideError> {
        // A positional volume file is `--volume` on the default scene.
        let raw = self.read.dims.is_some();
        if let Some(p) = self
            .scene
            .take_if(|p| raw || io::Format::from_path(p).is_some())
        {
            if self.volume.is_some() {
                return Err(OverrideError::Conflict(format!(
                    "{} is a volume file; give it or --volume, not both",
                    p.display()
                )));
            }
            self.volume = Some(p);
        }
        let mut scene = match &self.scene {
            Some(p) => Scene::read(p)?,
            None => Scene::default_scene(),
        };
        self.apply(&mut scene)?;
        Ok(scene)
    }

    /// Applies these overrides to `scene` (the positional file is [`Overrides::build_scene`]'s).
    pub fn apply(self, scene: &mut Scene) -> Result<(), OverrideError> {
        let conflict = |m: &str| Err(OverrideError::Conflict(m.into()));
        if self.volume.is_some() && self.signal.is_some() {
            return conflict("give either --volume or --signal, not both");
        }
        if let Some(v) = self.volume {
            scene.volume.path = Some(v);
            scene.volume.signal = None;
            scene.volume.lattice = None;
            scene.volume.samples = None;
        }
        if let Some(s) = self.signal {
            scene.volume.signal = Some(s);
            scene.volume.path = None;
        }
        if self.lattice.is_some() || self.samples.is_some() {
            if scene.volume.path.is_some() {
                return conflict(
                    "--lattice and --samples apply to synthetic signals; a file brings its own lattice",
                );
            }
            scene.volume.lattice = self.lattice.or(scene.volume.lattice.take());
            scene.volume.samples = self.samples.or(scene.volume.samples);
        }
        macro_rules! set {
            ($dst:expr, $src:expr) => {
                if let Some(v) = $src {
                    $dst = Some(v);
                }
            };
        }
        let r = &mut scene.render;
        set!(scene.volume.layout, self.layout);
        set!(scene.volume.bricks, self.bricks);
        set!(r.filter, self.filter);
        set!(r.gradient, self.gradient);
        set!(r.mode, self.mode);
        set!(r.iso, self.iso);
        set!(r.size, self.size);
        set!(r.step, self.step);
        if self.jitter {
            r.jitter = Some(true);
        }
        set!(r.termination, self.termination);
        if self.no_skip {
            r.skip = Some(false);
        }
        if self.reference {
            r.reference = Some(true);
        }
        let c = &mut scene.camera;
        set!(c.azimuth, self.azimuth);
        set!(c.elevation, self.elevation);
        set!(c.distance, self.distance);
        set!(c.fov, self.fov);
        set!(c.projection, self.projection);
        set!(c.roll, self.roll);
        set!(scene.lighting.shading, self.shading);
        scene.read = self.read.options().map_err(OverrideError::Conflict)?;
        if self.read.non_finite.is_some() {
            // The command line wins over the scene's `volume.non_finite`.
            scene.volume.non_finite = None;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_replace_the_default_scene() {
        let o = Overrides {
            signal: Some("sphere".into()),
            lattice: Some("fcc".into()),
            mode: Some("mip".into()),
            size: Some([32, 24]),
            no_skip: true,
            ..Overrides::default()
        };
        let s = o.build_scene().unwrap();
        assert_eq!(s.volume.signal.as_deref(), Some("sphere"));
        assert_eq!(s.volume.lattice.as_deref(), Some("fcc"));
        assert_eq!(s.render.mode.as_deref(), Some("mip"));
        assert_eq!(s.render.size, Some([32, 24]));
        assert_eq!(s.render.skip, Some(false));
    }

    #[test]
    fn absent_options_keep_the_scene() {
        let mut s = Scene::default_scene();
        let before = format!("{:?}", s.render);
        Overrides::default().apply(&mut s).unwrap();
        assert_eq!(format!("{:?}", s.render), before);
    }

    #[test]
    fn a_positional_volume_file_is_volume() {
        let o = Overrides {
            scene: Some("head.nrrd".into()),
            ..Overrides::default()
        };
        let s = o.build_scene().unwrap();
        assert_eq!(s.volume.path, Some(PathBuf::from("head.nrrd")));
        assert_eq!(s.volume.signal, None);
    }

    #[test]
    fn contradictions_are_refused_with_their_messages() {
        let both = Overrides {
            scene: Some("a.nrrd".into()),
            volume: Some("b.nrrd".into()),
            ..Overrides::default()
        };
        assert_eq!(
            both.build_scene().unwrap_err().to_string(),
            "a.nrrd is a volume file; give it or --volume, not both"
        );
        let source = Overrides {
            volume: Some("b.nrrd".into()),
            signal: Some("ml".into()),
            ..Overrides::default()
        };
        assert_eq!(
            source.build_scene().unwrap_err().to_string(),
            "give either --volume or --signal, not both"
        );
        let lattice = Overrides {
            volume: Some("b.nrrd".into()),
            lattice: Some("cc".into()),
            ..Overrides::default()
        };
        assert!(
            lattice
                .build_scene()
                .unwrap_err()
                .to_string()
                .starts_with("--lattice and --samples apply to synthetic signals")
        );
        let raw = ReadOverrides {
            offset: Some(4),
            ..ReadOverrides::default()
        };
        assert!(
            raw.options()
                .unwrap_err()
                .contains("describe headerless raw data")
        );
    }
}
