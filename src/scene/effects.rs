//! The scene tables of the effects a scene can call for: `[clip]`, `[[lights]]`, `[shadows]`,
//! `[occlusion]`, and the 2D transfer function of `[transfer]` (`gradient`, `boxes`, `image`).
//! Each table that is absent is an effect that does not run. `docs/scene-format.md` lists the
//! keys; this module turns them into the renderer's types ([`render::clip`], [`render::light`],
//! [`render::EffectSpec`], [`render::tf2d`]) with every number checked.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;

use crate::render::clip::{Clip, HalfSpace, MAX_PLANES};
use crate::render::light::{Light, LightKind, MAX_LIGHTS};
use crate::render::tf2d::{Box2d, Tf2d};
use crate::render::{EffectSpec, LightMethod, OcclusionSpec};

/// `[clip]`: `planes = [{ normal = [x, y, z], point = [x, y, z] }, …]` (the normal points into
/// the part kept) and `box = { min = […], max = […] }` (the crop box), world units.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipSpec {
    pub planes: Option<Vec<PlaneSpec>>,
    #[serde(rename = "box")]
    pub crop: Option<BoxSpec>,
}

/// A clip plane.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    pub normal: [f32; 3],
    pub point: [f32; 3],
}

/// A crop box.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

/// `[[lights]]`: `type = "directional"` with `direction` (the way the light travels) or
/// `type = "point"` with `position`, world units; `color` (linear RGB, default white) and
/// `intensity` (default 1).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSpec {
    #[serde(rename = "type")]
    pub kind: String,
    pub direction: Option<[f32; 3]>,
    pub position: Option<[f32; 3]>,
    pub color: Option<[f32; 3]>,
    pub intensity: Option<f32>,
}

/// `[shadows]`: `method` (`volume`, the default, or `rays`) and `resolution` (light-volume nodes
/// along the longest side, default [`DEFAULT_RESOLUTION`]).
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowSpec {
    pub method: Option<LightMethod>,
    pub resolution: Option<usize>,
}

/// `[occlusion]`: `radius` (world units, default [`DEFAULT_RADIUS_SPACINGS`] CC-equivalent
/// spacings), `directions` (even, default [`DEFAULT_DIRECTIONS`]), `method`, `resolution`.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OcclusionTable {
    pub radius: Option<f32>,
    pub directions: Option<usize>,
    pub method: Option<LightMethod>,
    pub resolution: Option<usize>,
}

/// Light-volume nodes along the longest side, by default (BENCHMARKS.md §10 measures it).
pub const DEFAULT_RESOLUTION: usize = 64;
/// Default occlusion radius in CC-equivalent spacings.
pub const DEFAULT_RADIUS_SPACINGS: f32 = 8.0;
/// Default occlusion directions.
pub const DEFAULT_DIRECTIONS: usize = 16;

fn finite(v: [f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The clip region of `[clip]`.
pub fn clip(spec: &ClipSpec) -> Result<Clip, String> {
    let planes = spec.planes.as_deref().unwrap_or(&[]);
    if planes.len() > MAX_PLANES {
        return Err(format!(
            "clip.planes: {} planes given; at most {MAX_PLANES} (use clip.box for a crop box)",
            planes.len()
        ));
    }
    let mut hs = Vec::new();
    for (i, p) in planes.iter().enumerate() {
        let n = Vec3::from(p.normal);
        if !(finite(p.normal) && finite(p.point) && n.length() > 1e-6) {
            return Err(format!(
                "clip.planes[{i}]: normal {:?} must be a finite non-zero direction and point {:?} finite",
                p.normal, p.point
            ));
        }
        hs.push(HalfSpace::through(Vec3::from(p.point), n));
    }
    let crop = match spec.crop {
        None => None,
        Some(b) => {
            if !(finite(b.min) && finite(b.max) && (0..3).all(|k| b.min[k] < b.max[k])) {
                return Err(format!(
                    "clip.box: min {:?} must be below max {:?} on every axis",
                    b.min, b.max
                ));
            }
            Some((Vec3::from(b.min), Vec3::from(b.max)))
        }
    };
    Ok(Clip::new(&hs, crop))
}

/// The lights of `[[lights]]`.
pub fn lights(specs: &[LightSpec]) -> Result<Vec<Light>, String> {
    if specs.len() > MAX_LIGHTS {
        return Err(format!(
            "lights: {} lights given; at most {MAX_LIGHTS}",
            specs.len()
        ));
    }
    specs
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let at = |m: String| format!("lights[{i}]: {m}");
            let kind = match (l.kind.as_str(), l.direction, l.position) {
                ("directional", Some(d), None) => {
                    let v = Vec3::from(d);
                    if !(finite(d) && v.length() > 1e-6) {
                        return Err(at(format!("direction {d:?} must be a finite non-zero vector")));
                    }
                    LightKind::Directional {
                        direction: v.normalize(),
                    }
                }
                ("point", None, Some(p)) => {
                    if !finite(p) {
                        return Err(at(format!("position {p:?} must be finite")));
                    }
                    LightKind::Point {
                        position: Vec3::from(p),
                    }
                }
                ("directional", _, _) => {
                    return Err(at("a directional light takes direction (the way its light travels), not position".into()));
                }
                ("point", _, _) => {
                    return Err(at("a point light takes position, not direction".into()));
                }
                (t, _, _) => {
                    return Err(at(format!(
                        "unknown light type '{t}' (expected directional or point)"
                    )));
                }
            };
            let color = l.color.unwrap_or([1.0; 3]);
            let intensity = l.intensity.unwrap_or(1.0);
            if !(color.iter().all(|c| c.is_finite() && *c >= 0.0)
                && intensity.is_finite()
                && intensity >= 0.0)
            {
                return Err(at(format!(
                    "color {color:?} and intensity {intensity} must be finite and not negative"
                )));
            }
            Ok(Light {
                kind,
                color,
                intensity,
            })
        })
        .collect()
}

fn resolution(key: &str, r: Option<usize>) -> Result<usize, String> {
    let r = r.unwrap_or(DEFAULT_RESOLUTION);
    if !(2..=512).contains(&r) {
        return Err(format!(
            "{key}.resolution: {r} is out of range (2 to 512 nodes along the longest side)"
        ));
    }
    Ok(r)
}

/// Checks the light volumes a scene asks for (`(key, (resolution, volumes))`, one volume per
/// light for shadows): a resolution above `max(DEFAULT_RESOLUTION, 2 × samples_along)` (the
/// volume's samples along its longest side) resolves nothing the data holds, and at 512 on a
/// 27³ volume took 90 s to build, so it is refused; and the volumes' `4 · r³` bytes each must
/// fit in `max_bytes` (eight shadowed lights at 512 asked for 4 GB).
pub fn light_volume_bounds(
    volumes: &[(&str, Option<(usize, usize)>)],
    samples_along: usize,
    max_bytes: u64,
) -> Result<(), String> {
    let useful = DEFAULT_RESOLUTION.max(2 * samples_along);
    let mut bytes = 0u64;
    for (key, v) in volumes {
        let Some((r, n)) = *v else { continue };
        if r > useful {
            return Err(format!(
                "{key}.resolution: {r} is finer than this volume can use ({samples_along} samples along its longest side, so at most {useful} nodes); lower it"
            ));
        }
        bytes += 4 * (r as u64).pow(3) * n as u64;
    }
    if bytes > max_bytes {
        return Err(format!(
            "the light volumes (shadows, occlusion) need {} MB, more than the memory limit of {} MB; lower their resolution, use fewer shadowed lights, or raise --max-memory",
            bytes.div_ceil(1 << 20),
            max_bytes >> 20
        ));
    }
    Ok(())
}

/// The most shadow and occlusion ray samples a frame may plan for (2⁴⁰, about 20 minutes at
/// 10⁹ samples a second), [`ray_work_bound`].
pub const MAX_RAY_SAMPLES: f64 = 1_099_511_627_776.0;

/// Refuses a frame whose exact shadow or occlusion rays (`method = "rays"`) would take more
/// than [`MAX_RAY_SAMPLES`] samples, counted as every pixel's every camera sample casting
/// its rays over the whole box (a bound: early termination and skipping only lower it). At
/// `--step 0.001` a 32×32 frame of a 27³ volume asked for 2·10¹² and ran for hours; light
/// volumes (`method = "volume"`) march once per node and are bounded by their resolution.
pub fn ray_work_bound(
    s: &crate::render::RenderSettings,
    d: &crate::render::Domain,
) -> Result<(), String> {
    let ws = s.world_step(d) as f64;
    let along = (2.0 * d.radius() as f64 / ws).ceil().max(1.0);
    let mut per_sample = 0.0;
    if let Some(sh) = &s.shadows
        && sh.method == crate::render::LightMethod::Rays
    {
        per_sample += s.lights.len() as f64 * along;
    }
    if let Some(o) = &s.occlusion
        && o.run.method == crate::render::LightMethod::Rays
    {
        per_sample += o.directions as f64 * (o.radius as f64 / ws).ceil();
    }
    let total = s.width as f64 * s.height as f64 * along * per_sample;
    if total > MAX_RAY_SAMPLES {
        return Err(format!(
            "shadows/occlusion: exact rays at this step could take up to {total:.1e} samples a frame, more than the {MAX_RAY_SAMPLES:.1e} bravais plans for; use method = \"volume\", a larger render.step, or a smaller image"
        ));
    }
    Ok(())
}

/// `[shadows]`, given the lights (a scene light must exist: the headlight's shadows fall
/// behind what casts them, out of sight).
pub fn shadows(spec: &ShadowSpec, lights: &[Light]) -> Result<EffectSpec, String> {
    if lights.is_empty() {
        return Err("shadows: no light casts them; add a [[lights]] table (the headlight's shadows fall straight behind what casts them, out of sight)".into());
    }
    Ok(EffectSpec {
        method: spec.method.unwrap_or_default(),
        resolution: resolution("shadows", spec.resolution)?,
    })
}

/// `[occlusion]`, with `h_cc` the CC-equivalent spacing (the default radius's unit).
pub fn occlusion(spec: &OcclusionTable, h_cc: f32) -> Result<OcclusionSpec, String> {
    let radius = spec.radius.unwrap_or(DEFAULT_RADIUS_SPACINGS * h_cc);
    if !(radius.is_finite() && radius > 0.0) {
        return Err(format!(
            "occlusion.radius: {radius} must be a positive length (world units)"
        ));
    }
    let directions = spec.directions.unwrap_or(DEFAULT_DIRECTIONS);
    if !(2..=256).contains(&directions) || !directions.is_multiple_of(2) {
        return Err(format!(
            "occlusion.directions: {directions} must be even, from 2 to 256 (they come in opposite pairs)"
        ));
    }
    Ok(OcclusionSpec {
        radius,
        directions,
        run: EffectSpec {
            method: spec.method.unwrap_or_default(),
            resolution: resolution("occlusion", spec.resolution)?,
        },
    })
}

/// The 2D transfer function of `[transfer]`: at most one of `gradient = [low, high]` (a ramp),
/// `boxes = [{ value, gradient, rgba }, …]` and `image = "file.png"` with
/// `image_gradient_max`; `None` when none is given. `base` resolves a relative image path.
pub fn tf2d(
    gradient: Option<[f32; 2]>,
    boxes: Option<&[Box2d]>,
    image: Option<&Path>,
    image_gradient_max: Option<f32>,
    base: &Path,
) -> Result<Option<Tf2d>, String> {
    let given = [gradient.is_some(), boxes.is_some(), image.is_some()];
    if given.iter().filter(|g| **g).count() > 1 {
        return Err(
            "transfer: give one of gradient, boxes and image (each is a whole 2D transfer function)"
                .into(),
        );
    }
    if image_gradient_max.is_some() && image.is_none() {
        return Err("transfer.image_gradient_max applies to transfer.image".into());
    }
    if let Some([lo, hi]) = gradient {
        return Tf2d::ramp(lo, hi)
            .map(Some)
            .map_err(|e| format!("transfer.gradient: {e}"));
    }
    if let Some(b) = boxes {
        return Tf2d::boxes(b).map(Some);
    }
    let Some(path) = image else {
        return Ok(None);
    };
    let path: PathBuf = if path.is_absolute() {
        path.to_path_buf()
    } else {
        base.join(path)
    };
    let g_max = image_gradient_max.ok_or_else(|| {
        "transfer.image: give image_gradient_max, the gradient magnitude of the image's top row"
            .to_string()
    })?;
    let (w, h, px) = read_rgba8(&path)?;
    Tf2d::image(w, h, &px, g_max)
        .map(Some)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// A PNG as 8-bit RGBA pixels, top row first.
fn read_rgba8(path: &Path) -> Result<(usize, usize, Vec<[u8; 4]>), String> {
    let err = |m: String| {
        format!(
            "{}: cannot read the 2D transfer function image: {m}",
            path.display()
        )
    };
    if let Some(kind) = crate::volume::io::decode::special_kind(path) {
        return Err(err(format!("it is {kind}, not a regular file")));
    }
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut d = png::Decoder::new(std::io::BufReader::new(file));
    d.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut r = d.read_info().map_err(|e| err(e.to_string()))?;
    let size = r
        .output_buffer_size()
        .filter(|s| *s <= 64 << 20)
        .ok_or_else(|| err("the image is too large (64 MiB at most)".into()))?;
    let mut buf = vec![0u8; size];
    let info = r.next_frame(&mut buf).map_err(|e| err(e.to_string()))?;
    let spp = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks_exact(spp)
        .map(|p| match spp {
            1 => [p[0], p[0], p[0], 255],
            2 => [p[0], p[0], p[0], p[1]],
            3 => [p[0], p[1], p[2], 255],
            _ => [p[0], p[1], p[2], p[3]],
        })
        .collect();
    Ok((info.width as usize, info.height as usize, px))
}
