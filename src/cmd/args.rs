//! Options several commands share: the render options (`render`, `view`, `profile`), how volume
//! files are read (`render`, `view`, `profile`, `info`, `convert`), and their value parsers.

use std::path::PathBuf;

use clap::Args;

use crate::overrides::{Overrides, ReadOverrides};
use crate::volume::io;

/// The render options over a scene (`render`, `view`, `profile`): the clap face of
/// [`Overrides`].
#[derive(Args, Clone, Debug)]
pub struct RenderArgs {
    /// Scene file (TOML), or a volume file (any format `bravais info` reads) to show with the
    /// default scene's settings; without it the embedded default scene renders.
    pub scene: Option<PathBuf>,
    /// Volume file (NRRD, NIfTI, VTK, MetaImage, .dat, .npy/.npz, or raw with --dims/--type);
    /// replaces the scene's volume.
    #[arg(long)]
    pub volume: Option<PathBuf>,
    /// Synthetic signal: ml, sphere or ramp; replaces the scene's volume.
    #[arg(long)]
    pub signal: Option<String>,
    /// Lattice of a synthetic signal: cc, bcc or fcc.
    #[arg(long)]
    pub lattice: Option<String>,
    /// Approximate sample count of a synthetic signal.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Storage scheme: separate or interleaved.
    #[arg(long)]
    pub layout: Option<String>,
    /// Brick edge in samples (power of two up to 64; 1 = linear storage).
    #[arg(long)]
    pub bricks: Option<usize>,
    /// Filter: nearest, trilinear, tricubic, dc-spline, box-spline, analytic.
    #[arg(long)]
    pub filter: Option<String>,
    /// Gradient method: filter, central or precomputed.
    #[arg(long)]
    pub gradient: Option<String>,
    /// Mode: dvr, mip, minip, average or iso.
    #[arg(long)]
    pub mode: Option<String>,
    /// Isovalue (in the scene's value units).
    #[arg(long)]
    pub iso: Option<f64>,
    /// Image size, WxH.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<[u32; 2]>,
    /// Step length as a fraction of the CC-equivalent spacing.
    #[arg(long)]
    pub step: Option<f32>,
    /// Camera azimuth, degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub azimuth: Option<f32>,
    /// Camera elevation, degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub elevation: Option<f32>,
    /// Camera distance in bounding-sphere radii.
    #[arg(long)]
    pub distance: Option<f32>,
    /// Field of view, degrees.
    #[arg(long)]
    pub fov: Option<f32>,
    /// Projection: perspective or orthographic.
    #[arg(long)]
    pub projection: Option<String>,
    /// Image rotation about the view direction, degrees (180: -z up).
    #[arg(long, allow_hyphen_values = true)]
    pub roll: Option<f32>,
    /// Shading: none or phong.
    #[arg(long)]
    pub shading: Option<String>,
    /// Jitter ray starts by a hash of the pixel.
    #[arg(long)]
    pub jitter: bool,
    /// DVR early ray termination opacity (default 0.99; 1 turns it off).
    #[arg(long)]
    pub termination: Option<f32>,
    /// Turn empty-space skipping off.
    #[arg(long)]
    pub no_skip: bool,
    /// Render with the scalar reference integrators (one sample at a time).
    #[arg(long)]
    pub reference: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output PNG.
    #[arg(short, long, default_value = "bravais.png")]
    pub output: PathBuf,
    /// Print one JSON object with the render's settings and counters.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub read: ReadArgs,
}

impl RenderArgs {
    /// The scene these options ask for: [`Overrides::build_scene`].
    pub fn scene(&self) -> Result<crate::scene::Scene, crate::overrides::OverrideError> {
        Overrides::from(self).build_scene()
    }
}

impl From<&RenderArgs> for Overrides {
    fn from(a: &RenderArgs) -> Overrides {
        Overrides {
            scene: a.scene.clone(),
            volume: a.volume.clone(),
            signal: a.signal.clone(),
            lattice: a.lattice.clone(),
            samples: a.samples,
            layout: a.layout.clone(),
            bricks: a.bricks,
            filter: a.filter.clone(),
            gradient: a.gradient.clone(),
            mode: a.mode.clone(),
            iso: a.iso,
            size: a.size,
            step: a.step,
            azimuth: a.azimuth,
            elevation: a.elevation,
            distance: a.distance,
            fov: a.fov,
            projection: a.projection.clone(),
            roll: a.roll,
            shading: a.shading.clone(),
            jitter: a.jitter,
            termination: a.termination,
            no_skip: a.no_skip,
            reference: a.reference,
            read: ReadOverrides::from(&a.read),
        }
    }
}

/// How volume files are read: the memory limit, and headerless raw data.
#[derive(Args, Clone, Debug, Default)]
pub struct ReadArgs {
    /// Most memory one volume's samples may take (e.g. 4G, 512M); checked against the file's
    /// declared sizes before reading. Default: BRAVAIS_MAX_MEMORY, else half the physical memory.
    #[arg(long, value_name = "BYTES", value_parser = io::parse_bytes)]
    pub max_memory: Option<u64>,
    /// Headerless raw data: samples per axis, x fastest (e.g. 256,256,128).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple::<usize>)]
    pub dims: Option<[usize; 3]>,
    /// Headerless raw data: voxel type (u8, i8, u16, i16, u32, i32, f32, f64).
    #[arg(long = "type", value_name = "T", value_parser = parse_elem)]
    pub elem: Option<io::Elem>,
    /// Headerless raw data: byte order of multi-byte voxels (little or big).
    #[arg(long, value_name = "little|big", value_parser = ["little", "big"])]
    pub endian: Option<String>,
    /// Headerless raw data: bytes to skip at the start of the file.
    #[arg(long, value_name = "BYTES")]
    pub offset: Option<u64>,
    /// Headerless raw data: sample spacing per axis (default 1,1,1).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple::<f64>)]
    pub spacing: Option<[f64; 3]>,
    /// NaN and infinite samples: error (the default: refuse the file, naming the first), or
    /// replace them with zero, min or max (of the finite samples) or a number.
    #[arg(long, value_name = "POLICY", value_parser = str::parse::<io::NonFinite>)]
    pub non_finite: Option<io::NonFinite>,
}

impl ReadArgs {
    /// The reader options these flags ask for: [`ReadOverrides::options`].
    pub fn options(&self) -> Result<io::ReadOptions, String> {
        ReadOverrides::from(self).options()
    }

    /// Loading options with these reader options.
    pub fn load_options(&self) -> Result<io::LoadOptions, String> {
        Ok(io::LoadOptions {
            read: self.options()?,
            ..io::LoadOptions::default()
        })
    }
}

impl From<&ReadArgs> for ReadOverrides {
    fn from(a: &ReadArgs) -> ReadOverrides {
        ReadOverrides {
            max_memory: a.max_memory,
            dims: a.dims,
            elem: a.elem,
            endian: a.endian.clone(),
            offset: a.offset,
            spacing: a.spacing,
            non_finite: a.non_finite,
        }
    }
}

/// `X,Y,Z`: three comma-separated numbers.
pub fn parse_triple<T: std::str::FromStr>(s: &str) -> Result<[T; 3], String> {
    let v: Vec<T> = s
        .split(',')
        .map(|p| p.trim().parse::<T>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' must be three comma-separated numbers, e.g. 256,256,128"))?;
    <[T; 3]>::try_from(v).map_err(|_| format!("'{s}' must be exactly three numbers X,Y,Z"))
}

/// A voxel type name: u8, i8, u16, i16, u32, i32, f32 or f64.
pub fn parse_elem(s: &str) -> Result<io::Elem, String> {
    io::Elem::parse(s).ok_or_else(|| {
        format!("unknown voxel type '{s}' (expected u8, i8, u16, i16, u32, i32, f32 or f64)")
    })
}

/// An image size `WxH` (or `WXH`).
pub fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}' must be WxH, e.g. 512x512"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("size '{s}' must be WxH with positive integers"))
    };
    Ok([p(w)?, p(h)?])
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
