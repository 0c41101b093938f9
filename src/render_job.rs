//! One `bravais render`: a scene planned on a worker pool, rendered on the CPU, the GPU or both,
//! written as PNG or JPEG (by the output's extension, [`ImageFormat::from_path`]), and (with
//! both) the two images compared.
//!
//! With both backends the CPU image goes to `OUT`, the GPU image to `OUT-gpu.EXT` and the
//! heatmap of their per-pixel difference to `OUT-diff.EXT`, all three in `OUT`'s format; the
//! comparison is of the 8-bit images in memory, so a lossy JPEG does not count as a difference.
//! With one backend its image goes to `OUT`. The format is checked and the GPU opened before
//! anything is rendered or written, so that a bad name or a missing adapter leaves no output.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::compare::{self, CompareError, Rgb8};
use crate::gpu::{Gpu, GpuError, GpuFrame};
use crate::pipeline::{self, Frame};
use crate::render::Framebuffer;
use crate::render::effects::Effect;
use crate::render::film::ImageFormat;
use crate::scene::{Plan, Scene, SceneError};

/// Which renderer runs: the CPU reference, the WGSL twin through wgpu, or both (compared).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    Cpu,
    Gpu,
    Both,
}

impl Backend {
    /// The name `--backend` takes and `--json` reports.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
            Backend::Both => "both",
        }
    }

    /// Whether the CPU renders.
    pub fn cpu(self) -> bool {
        self != Backend::Gpu
    }

    /// Whether the GPU renders.
    pub fn gpu(self) -> bool {
        self != Backend::Cpu
    }
}

impl FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Backend, String> {
        match s {
            "cpu" => Ok(Backend::Cpu),
            "gpu" => Ok(Backend::Gpu),
            "both" => Ok(Backend::Both),
            b => Err(format!("unknown backend '{b}'; use cpu, gpu or both")),
        }
    }
}

/// Why a render job failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderJobError {
    #[error("cannot start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("{}: cannot write {format}: {source}", path.display(), format = format.name())]
    Write {
        path: PathBuf,
        format: ImageFormat,
        source: std::io::Error,
    },
    /// The output's name asks for a format bravais does not write.
    #[error("{0}")]
    Format(String),
    #[error(transparent)]
    Compare(#[from] CompareError),
}

/// A planned scene and the worker pool it renders on.
pub struct RenderJob {
    /// The compiled scene; its `warnings` are for the caller to show.
    pub plan: Plan,
    pool: rayon::ThreadPool,
}

/// A frame the GPU rendered, with the adapter that rendered it.
pub struct GpuRendered {
    /// The adapter's name and driver.
    pub adapter: String,
    pub frame: GpuFrame,
}

/// What a render job rendered and wrote.
pub struct Rendered {
    pub backend: Backend,
    /// Worker threads of the CPU render.
    pub threads: usize,
    /// The CPU frame, written to `output` (with several runs, the fastest run's).
    pub cpu: Option<Frame>,
    /// The wall time of every CPU run, in order, milliseconds (empty without the CPU backend).
    pub cpu_ms: Vec<f64>,
    /// The GPU frame, written to `gpu_output`.
    pub gpu: Option<GpuRendered>,
    /// `-o`: the CPU image (with the GPU alone, the GPU image).
    pub output: PathBuf,
    /// Where the GPU image went: `OUT-gpu.EXT` with both backends, else `output`.
    pub gpu_output: PathBuf,
    /// With both backends: the heatmap's path (`OUT-diff.EXT`) and the comparison.
    pub comparison: Option<(PathBuf, compare::Report)>,
    /// With the adaptive step on the CPU: the same frame at the fixed step, and the adaptive
    /// image compared with it.
    pub adaptive: Option<AdaptiveCheck>,
}

/// What the adaptive step costs in accuracy and saves in time: the fixed-step frame rendered
/// beside the adaptive one (same plan, same grid), and the comparison of the two images.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdaptiveCheck {
    /// The fixed-step frame's wall time, ms.
    pub fixed_ms: f64,
    /// Samples the fixed-step frame reconstructed.
    pub fixed_samples: u64,
    /// The adaptive image against the fixed-step one (8-bit sRGB).
    pub error: compare::Metrics,
}

impl Rendered {
    /// The image the render is reported by: the CPU's when it ran, else the GPU's.
    pub fn main_output(&self) -> &Path {
        if self.backend.cpu() {
            &self.output
        } else {
            &self.gpu_output
        }
    }

    /// False only when both backends ran and their images differ beyond the tolerance.
    pub fn within_tolerance(&self) -> bool {
        self.comparison
            .as_ref()
            .is_none_or(|(_, r)| r.metrics.within_tolerance)
    }
}

impl RenderJob {
    /// The orientation letters of the image's edges `[left, right, top, bottom]`, when the
    /// scene asks for labels (`--labels`) and the volume has a patient frame.
    pub fn labels(&self) -> Option<[String; 4]> {
        let plan = &self.plan;
        if !(plan.display().labels && plan.volume().space().is_patient()) {
            return None;
        }
        let s = plan.settings();
        let view = s.camera.view(plan.domain(), s.width, s.height);
        Some(crate::render::anatomy::edge_letters(
            view.right,
            view.up,
            plan.domain(),
        ))
    }

    /// Plans `scene` on a pool of `threads` workers (`None`: all cores).
    pub fn new(scene: &Scene, threads: Option<usize>) -> Result<RenderJob, RenderJobError> {
        let threads = threads.unwrap_or(0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| RenderJobError::Threads {
                threads,
                message: e.to_string(),
            })?;
        let plan = pool.install(|| scene.plan())?;
        Ok(RenderJob { plan, pool })
    }

    /// Renders on `backend`, writes the images next to `output` in its format, and with both
    /// backends compares them with tolerance `max_abs` (writing the heatmap). The CPU frame is
    /// rendered `runs` times (at least once) in this process; [`Rendered::cpu_ms`] has every
    /// run's wall time and the frame kept is the fastest run's (every run renders the same
    /// image: the renderer is deterministic).
    pub fn run(
        &self,
        backend: Backend,
        output: &Path,
        max_abs: u8,
        runs: usize,
    ) -> Result<Rendered, RenderJobError> {
        let format = ImageFormat::from_path(output).map_err(RenderJobError::Format)?;
        // Refused before anything renders (the GPU would refuse after the CPU frame).
        if backend.gpu() && self.plan.settings().adaptive_step {
            return Err(GpuError::AdaptiveStep.into());
        }
        let gpu = backend.gpu().then(Gpu::new).transpose()?;
        let mut cpu_ms = Vec::new();
        let cpu = backend.cpu().then(|| {
            let mut best: Option<pipeline::Frame> = None;
            for _ in 0..runs.max(1) {
                let f = self.pool.install(|| pipeline::render_plan(&self.plan));
                cpu_ms.push(f.ms);
                if best.as_ref().is_none_or(|b| f.ms < b.ms) {
                    best = Some(f);
                }
            }
            best.expect("at least one run")
        });
        let gpu_output = if backend.cpu() {
            with_suffix(output, "gpu")
        } else {
            output.to_path_buf()
        };
        let gpu = match gpu {
            Some(g) => Some(GpuRendered {
                frame: g.render(&self.plan)?,
                adapter: g.adapter,
            }),
            None => None,
        };
        let labels = self.labels();
        let cpu_rgb = cpu
            .as_ref()
            .map(|f| write(&f.image, output, format, labels.as_ref()))
            .transpose()?;
        let gpu_rgb = gpu
            .as_ref()
            .map(|g| write(&g.frame.image, &gpu_output, format, labels.as_ref()))
            .transpose()?;
        let adaptive = match &cpu {
            Some(f) if self.plan.effects().contains(Effect::AdaptiveStep) => {
                let fixed = self
                    .pool
                    .install(|| pipeline::render_plan_fixed_step(&self.plan));
                let rgb = |image: &Framebuffer| Rgb8 {
                    width: image.width,
                    height: image.height,
                    data: image.to_srgb8(),
                };
                let error = compare::compare(
                    &rgb(&f.image),
                    output,
                    &rgb(&fixed.image),
                    Path::new("the fixed step"),
                    compare::DEFAULT_TOLERANCE,
                )?;
                Some(AdaptiveCheck {
                    fixed_ms: fixed.ms,
                    fixed_samples: fixed.stats.samples,
                    error,
                })
            }
            _ => None,
        };
        let comparison = match (cpu_rgb, gpu_rgb) {
            (Some(a), Some(b)) => {
                let diff = with_suffix(output, "diff");
                let report = compare::compare_images(
                    &a,
                    output,
                    &b,
                    &gpu_output,
                    max_abs,
                    Some((&diff, format)),
                )?;
                Some((diff, report))
            }
            _ => None,
        };
        Ok(Rendered {
            backend,
            threads: self.pool.current_num_threads(),
            cpu,
            cpu_ms,
            gpu,
            output: output.to_path_buf(),
            gpu_output,
            comparison,
            adaptive,
        })
    }
}

/// Writes `image` to `path` in `format`, with the orientation `labels` drawn on its edges,
/// and returns the 8-bit image written (before any JPEG loss), for the comparison.
fn write(
    image: &Framebuffer,
    path: &Path,
    format: ImageFormat,
    labels: Option<&[String; 4]>,
) -> Result<Rgb8, RenderJobError> {
    let mut rgb = Rgb8 {
        width: image.width,
        height: image.height,
        data: image.to_srgb8(),
    };
    if let Some(letters) = labels {
        crate::render::labels::draw(&mut rgb, letters).map_err(|e| RenderJobError::Write {
            path: path.to_path_buf(),
            format,
            source: std::io::Error::other(e),
        })?;
    }
    crate::render::film::write_rgb8(path, format, rgb.width, rgb.height, &rgb.data).map_err(
        |source| RenderJobError::Write {
            path: path.to_path_buf(),
            format,
            source,
        },
    )?;
    Ok(rgb)
}

/// `path` with `-suffix` before its extension (`out.png` → `out-gpu.png`).
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let ext = path
        .extension()
        .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
    path.with_file_name(format!("{stem}-{suffix}{ext}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suffixes_go_before_the_extension() {
        assert_eq!(
            with_suffix(Path::new("a/out.png"), "gpu"),
            Path::new("a/out-gpu.png")
        );
        assert_eq!(with_suffix(Path::new("out"), "diff"), Path::new("out-diff"));
    }

    #[test]
    fn backends_parse_by_name() {
        for b in [Backend::Cpu, Backend::Gpu, Backend::Both] {
            assert_eq!(b.name().parse::<Backend>(), Ok(b));
        }
        assert_eq!(
            "vulkan".parse::<Backend>().unwrap_err(),
            "unknown backend 'vulkan'; use cpu, gpu or both"
        );
    }
}
