//! The GPU twin: the same pipeline as [`crate::render`], as a WGSL compute shader run through
//! wgpu, headless, with the framebuffer read back.
//!
//! The CPU path is the reference. The GPU path exists so that GPU output can be checked against
//! it: a coset offset, an opacity-correction exponent or a gradient sign that is wrong on the GPU
//! shows as a difference between the two images (`bravais compare`, `render --backend both`).
//!
//! What is uploaded: every stored field as `f32` (the value, and for precomputed gradients the
//! three components), decoded exactly as [`Volume::at`] reads it, one storage buffer per field —
//! `r8unorm` texture filtering on lavapipe is only about 1.5 LSB exact, so the shader fetches
//! samples and filters them itself (`shaders/filters.wgsl`). Each field must fit the adapter's
//! storage-buffer binding limit (128 MiB on lavapipe): 32 M samples; a larger volume is refused
//! with [`GpuError::TooLarge`].
//!
//! The camera view, the opacity-correction form and the other per-frame constants are derived on
//! the CPU by the same code the CPU renderer uses and passed in a read-only storage buffer. Not
//! a uniform block: lavapipe inlines uniform values into the shader and recompiles it for every
//! new set (about 90 s of LLVM each on this 2-core machine), where a storage buffer keeps one
//! compiled shader for every frame and scene.

use std::time::Instant;

use wgpu::util::DeviceExt;

use crate::recon::GradientMethod;
use crate::render::integrate::OpacityCorrection;
use crate::render::{Framebuffer, Projection};
use crate::scene::Plan;
use crate::volume::Volume;
use crate::volume::synth::Signal;

pub mod codes;
mod effects;

/// Mesa's Vulkan drivers (lavapipe included) print "XDG_RUNTIME_DIR is invalid or not set in
/// the environment" twice when the variable is unset (containers, CI, cron, sudo), among
/// bravais's own output. bravais opens no window, so where it is unset a private folder
/// (`bravais-runtime-UID` in the temporary directory, mode 0700, as the XDG spec asks) stands
/// in for it. Call it before any other thread starts: it sets an environment variable.
pub fn quiet_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt};
        // SAFETY: getuid has no preconditions.
        let uid = unsafe { libc::getuid() };
        let dir = std::env::temp_dir().join(format!("bravais-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        if std::fs::symlink_metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid) {
            // SAFETY: called by `render` before it starts any thread that reads the
            // environment (the interrupt thread only waits for signals).
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

/// The shader: the generated codes, the raycaster and the reconstruction filters, one module
/// ([`codes::shader`]).
pub fn shader() -> String {
    codes::shader()
}

/// Largest number of samples along one ray (a guard against a runaway loop on the GPU).
pub const MAX_SAMPLES_PER_RAY: u32 = 1 << 20;

/// Why the GPU path cannot run.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found (wgpu with Vulkan); install a Vulkan driver, e.g. Mesa's lavapipe \
         (apt install mesa-vulkan-drivers), or use --backend cpu"
    )]
    NoAdapter,
    #[error("GPU device: {0}")]
    Device(String),
    #[error(
        "the volume needs {need} bytes on the GPU but the adapter binds at most {limit} per \
         storage buffer; use a smaller volume or --backend cpu"
    )]
    TooLarge { need: u64, limit: u64 },
    #[error(
        "the volume has {0} samples without data (NaN), which the GPU twin does not render yet \
         (WGSL does not keep NaN); use --backend cpu, or replace them with --non-finite zero|min|max|VALUE"
    )]
    NoData(usize),
    #[error(
        "the GPU driver stopped {rays} of the frame's {of} rays at its loop limit, so the image would \
         be wrong: lavapipe (llvmpipe) ends an invocation's loops after 65 535 iterations in all. \
         Use a coarser --step, the volume method for shadows and occlusion (shadow and occlusion \
         rays loop per sample), a hardware GPU, or --backend cpu"
    )]
    LoopLimit { rays: usize, of: usize },
    #[error(
        "the transfer function has {0} points; the GPU twin takes at most {max}, so use fewer \
         points or --backend cpu",
        max = codes::MAX_TF_POINTS
    )]
    TooManyPoints(usize),
    #[error(
        "the GPU twin marches the fixed step only; drop render.adaptive_step (--adaptive-step) \
         or use --backend cpu"
    )]
    AdaptiveStep,
    #[error("GPU: {0}")]
    Other(String),
}

/// A deliberate mistake in the GPU path, for the test that shows the cross-check catches it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u32)]
pub enum Fault {
    #[default]
    None,
    /// The second coset read one sample off along x.
    CosetOffset,
    /// The opacity-correction exponent doubled.
    OpacityExponent,
}

impl Fault {
    /// The name of its WGSL constant (`FAULT_…`).
    fn wgsl_name(self) -> &'static str {
        match self {
            Fault::None => "NONE",
            Fault::CosetOffset => "COSET",
            Fault::OpacityExponent => "OPACITY",
        }
    }
}

/// A headless wgpu device.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The one bind-group layout of every pipeline.
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    /// One pipeline per filter code, compiled on first use ([`codes::shader_for`]).
    pipelines: std::sync::Mutex<Vec<(u32, std::sync::Arc<wgpu::ComputePipeline>)>>,
    /// The adapter's name and driver, as `--json` reports it (`adapter`).
    pub adapter: String,
    max_binding: u64,
}

/// A GPU frame: the linear image and the wall time of upload, dispatch and read-back.
pub struct GpuFrame {
    pub image: Framebuffer,
    pub ms: f64,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    eye: [f32; 4],
    forward: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    dmin: [f32; 4],
    dmax: [f32; 4],
    origin: [f32; 4],
    inv_h: [f32; 4],
    phong: [f32; 4],
    misc: [f32; 4],
    background: [f32; 4],
    iso_color: [f32; 4],
    size: [u32; 4],
    dims: [u32; 4],
    flags: [u32; 4],
    more: [u32; 4],
    fault: [u32; 4],
    slice: [f32; 4],
}

/// Every sample of `vol` as `f32`, coset-major and x-fastest, as [`Volume::at`] reads it.
fn samples(vol: &Volume, out: &mut Vec<f32>) {
    let [nx, ny, nz] = vol.dims();
    for c in 0..vol.lattice().cosets() {
        for k in 0..nz as i64 {
            for j in 0..ny as i64 {
                for i in 0..nx as i64 {
                    out.push(vol.at(c, i, j, k));
                }
            }
        }
    }
}

impl Gpu {
    /// Opens the first Vulkan adapter (a hardware GPU, or Mesa's lavapipe on the CPU).
    pub fn new() -> Result<Gpu, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|_| GpuError::NoAdapter)?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("bravais"),
            required_limits: limits.clone(),
            ..wgpu::DeviceDescriptor::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        // Binding 3 is the image; the others are read-only (render.wgsl).
        let entry = |binding: u32| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage {
                    read_only: binding != 3,
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bravais raycaster"),
            entries: &(0..9).map(entry).collect::<Vec<_>>(),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("bravais raycaster"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        Ok(Gpu {
            device,
            queue,
            layout,
            pipeline_layout,
            pipelines: std::sync::Mutex::new(Vec::new()),
            adapter: format!("{} ({}, {:?})", info.name, info.driver, info.backend),
            max_binding: limits.max_storage_buffer_binding_size as u64,
        })
    }

    /// The raycaster specialised for filter code `code`, compiled the first time it is asked for.
    fn pipeline(&self, code: u32) -> std::sync::Arc<wgpu::ComputePipeline> {
        let mut all = self.pipelines.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, p)) = all.iter().find(|(c, _)| *c == code) {
            return p.clone();
        }
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("bravais raycaster"),
                source: wgpu::ShaderSource::Wgsl(codes::shader_for(code).into()),
            });
        let p = std::sync::Arc::new(self.device.create_compute_pipeline(
            &wgpu::ComputePipelineDescriptor {
                label: Some("bravais raycaster"),
                layout: Some(&self.pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                cache: None,
            },
        ));
        all.push((code, p.clone()));
        p
    }

    /// Renders `plan` on the GPU.
    pub fn render(&self, plan: &Plan) -> Result<GpuFrame, GpuError> {
        self.render_with_fault(plan, Fault::None)
    }

    /// Renders `plan` with a deliberate `fault` (tests only: the cross-check must catch it).
    pub fn render_with_fault(&self, plan: &Plan, fault: Fault) -> Result<GpuFrame, GpuError> {
        let vol = plan.volume();
        if plan.settings().adaptive_step {
            return Err(GpuError::AdaptiveStep);
        }
        if vol.no_data() > 0 {
            return Err(GpuError::NoData(vol.no_data()));
        }
        let points = plan.settings().transfer.points.len();
        if points > codes::MAX_TF_POINTS {
            return Err(GpuError::TooManyPoints(points));
        }
        let filter = codes::filter_code(plan.filter(), vol.lattice())?;
        // Compiled once per filter, before the clock starts: the frame time is the frame's.
        let pipeline = self.pipeline(filter);
        let t0 = Instant::now();
        let s = plan.settings();
        let d = plan.domain();
        // The fields: the value, and the precomputed gradient components when they are used.
        // (a prefiltered filter reads its coefficients; `Plan::gradients` are then theirs too)
        let mut fields = vec![Vec::with_capacity(vol.sample_count())];
        samples(plan.sampled(), &mut fields[0]);
        if plan.gradient() == GradientMethod::Precomputed {
            let g = plan
                .gradients()
                .ok_or_else(|| GpuError::Other("precomputed gradients are missing".into()))?;
            for c in g {
                let mut f = Vec::with_capacity(c.sample_count());
                samples(c, &mut f);
                fields.push(f);
            }
        }
        let need = 4 * fields[0].len() as u64;
        if need > self.max_binding {
            return Err(GpuError::TooLarge {
                need,
                limit: self.max_binding,
            });
        }
        let view = s.camera.view(d, s.width, s.height);
        let phong = s.shading.unwrap_or_default();
        let opacity = OpacityCorrection::new(s.world_step(d), s.opacity_unit(d));
        let grid = crate::recon::grid::Grid::of(vol);
        let signal = codes::signal_code(plan.signal());
        let (f_m, alpha) = match plan.signal() {
            Some(Signal::MarschnerLobb { f_m, alpha }) => (f_m as f32, alpha as f32),
            _ => (0.0, 0.0),
        };
        let v4 = |v: glam::Vec3, w: f32| [v.x, v.y, v.z, w];
        let [nx, ny, nz] = vol.dims();
        let params = Params {
            eye: v4(view.eye, view.tan_half),
            forward: v4(view.forward, view.half_height),
            right: v4(view.right, s.width as f32),
            up: v4(view.up, s.height as f32),
            dmin: v4(d.min, d.h_cc),
            dmax: v4(d.max, s.world_step(d)),
            origin: v4(grid.origin, vol.cc_equivalent_spacing() as f32),
            inv_h: v4(grid.inv_h, s.iso),
            phong: [
                phong.ambient,
                phong.diffuse,
                phong.specular,
                phong.shininess,
            ],
            misc: [s.termination, opacity.exponent(), f_m, alpha],
            background: [s.background[0], s.background[1], s.background[2], 0.0],
            iso_color: [s.iso_color[0], s.iso_color[1], s.iso_color[2], 0.0],
            size: [s.width, s.height, s.mode as u32, filter],
            dims: [
                nx as u32,
                ny as u32,
                nz as u32,
                vol.lattice().cosets() as u32,
            ],
            flags: [
                plan.gradient() as u32,
                u32::from(s.shading.is_some()),
                u32::from(s.jitter),
                s.frame,
            ],
            more: [
                s.transfer.points.len() as u32,
                u32::from(view.projection == Projection::Orthographic),
                signal,
                view.rebase.to_bits(),
            ],
            fault: [
                fault as u32,
                codes::form_code(opacity.form()),
                MAX_SAMPLES_PER_RAY,
                0,
            ],
            slice: v4(s.slice.normal, s.slice.offset(d)),
        };
        let tf: Vec<[f32; 4]> = s
            .transfer
            .points
            .iter()
            .flat_map(|p| [[p.value, 0.0, 0.0, 0.0], p.rgba])
            .collect();
        let dev = &self.device;
        let init = |label, contents: &[u8], usage| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let params_buf = init(
            "params",
            bytemuck::bytes_of(&params),
            wgpu::BufferUsages::STORAGE,
        );
        // A binding may not be empty: a volume always has samples, and a transfer function points.
        let field_bufs: Vec<wgpu::Buffer> = fields
            .iter()
            .map(|f| {
                init(
                    "samples",
                    bytemuck::cast_slice(f),
                    wgpu::BufferUsages::STORAGE,
                )
            })
            .collect();
        // Without precomputed gradients the value stands in for the unused component bindings.
        let field = |k: usize| {
            field_bufs
                .get(k)
                .unwrap_or(&field_bufs[0])
                .as_entire_binding()
        };
        let tf_buf = init(
            "transfer",
            bytemuck::cast_slice(&tf),
            wgpu::BufferUsages::STORAGE,
        );
        // The effects' constants and data (clip, lights, light volumes, 2D table).
        let (fx, fx_data) = effects::buffers(plan);
        let fx_buf = init(
            "effects",
            bytemuck::cast_slice(&fx),
            wgpu::BufferUsages::STORAGE,
        );
        let fx_data_buf = init(
            "effect data",
            bytemuck::cast_slice(&fx_data),
            wgpu::BufferUsages::STORAGE,
        );
        let pixels = s.width as u64 * s.height as u64;
        let out_bytes = 16 * pixels;
        if out_bytes > self.max_binding {
            return Err(GpuError::TooLarge {
                need: out_bytes,
                limit: self.max_binding,
            });
        }
        let out_buf = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("pixels"),
            size: out_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let read_buf = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: out_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("raycaster"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: field(0),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: field(1),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: field(2),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: field(3),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: tf_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: out_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: fx_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: fx_data_buf.as_entire_binding(),
                },
            ],
        });
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(s.width.div_ceil(8), s.height.div_ceil(8), 1);
        }
        enc.copy_buffer_to_buffer(&out_buf, 0, &read_buf, 0, out_bytes);
        self.queue.submit([enc.finish()]);
        let slice = read_buf.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        dev.poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Other(format!("waiting for the frame: {e}")))?;
        rx.recv()
            .map_err(|e| GpuError::Other(e.to_string()))?
            .map_err(|e| GpuError::Other(format!("reading the frame back: {e}")))?;
        let mut image = Framebuffer::new(s.width, s.height);
        {
            let bytes = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Other(format!("reading the frame back: {e}")))?;
            let px: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
            image.pixels.copy_from_slice(px);
        }
        read_buf.unmap();
        let cut = image
            .pixels
            .iter()
            .filter(|p| p[3] == codes::LOOP_CUT)
            .count();
        if cut > 0 {
            return Err(GpuError::LoopLimit {
                rays: cut,
                of: image.pixels.len(),
            });
        }
        Ok(GpuFrame {
            image,
            ms: t0.elapsed().as_secs_f64() * 1e3,
        })
    }
}
