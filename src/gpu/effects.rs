//! The effects' constants for the WGSL twin (`shaders/effects.wgsl`): clip half-spaces, lights,
//! light-volume headers and occlusion directions in `fx`, at the fixed offsets the shader names;
//! the light volumes (built on the host by the plan, as for the CPU) and the 2D table in
//! `fxdata`. Everything is derived by the CPU renderer's own code ([`render::lighting_of`]), so
//! the two backends light a frame from the same numbers.

use crate::render::light::LightKind;
use crate::render::lighting::Source;
use crate::render::{self, Mode};
use crate::scene::Plan;

const FX_CLIP: usize = 8;
const FX_LIGHTS: usize = 20;
const FX_SGRID: usize = 36;
const FX_AOGRID: usize = 52;
const FX_DIRS: usize = 54;

/// `fx` and `fxdata` of `plan` (neither is ever empty: a binding may not be).
pub fn buffers(plan: &Plan) -> (Vec<[f32; 4]>, Vec<f32>) {
    let s = plan.settings();
    let d = plan.domain();
    let u = f32::from_bits;
    let mut fx = vec![[0.0f32; 4]; FX_DIRS + 256];
    let mut data = vec![0.0f32];
    let clip = s.clip.in_frame(d.frame, d.shift);
    for (k, h) in clip.half_spaces.iter().enumerate() {
        fx[FX_CLIP + k] = [h.normal.x, h.normal.y, h.normal.z, h.offset];
    }
    fx[0][0] = u(clip.half_spaces.len() as u32);
    let prepared = plan.prepared();
    let Some(lit) = render::lighting_of(d, s, &clip, &prepared) else {
        fx.truncate(FX_DIRS);
        return (fx, data);
    };
    fx[4] = [
        u(u32::from(s.mode == Mode::Iso)),
        u(1),
        u(u32::from(lit.rig.shaded)),
        0.0,
    ];
    fx[0][1] = u(lit.rig.lights.len() as u32);
    for (i, l) in lit.rig.lights.iter().enumerate() {
        let (kind, v) = match l.kind {
            LightKind::Headlight => (0, glam::Vec3::ZERO),
            LightKind::Directional { direction } => (1, direction),
            LightKind::Point { position } => (2, position),
        };
        fx[FX_LIGHTS + 2 * i] = [u(kind), v.x, v.y, v.z];
        let e = l.energy();
        fx[FX_LIGHTS + 2 * i + 1] = [e.x, e.y, e.z, 0.0];
    }
    let mut grid = |hdr: usize, g: &render::shadow::LightGrid, fx: &mut Vec<[f32; 4]>| {
        fx[hdr] = [g.min.x, g.min.y, g.min.z, g.h];
        fx[hdr + 1] = [
            u(g.dims[0] as u32),
            u(g.dims[1] as u32),
            u(g.dims[2] as u32),
            u(data.len() as u32),
        ];
        data.extend_from_slice(&g.data);
    };
    let method = |src: Source| match src {
        Source::Grid(_) => 1,
        Source::Rays => 2,
    };
    if let Some((rays, sources)) = &lit.shadows {
        fx[0][2] = u(sources.first().map_or(2, |s| method(*s)));
        fx[3][0] = rays.bias;
        for (i, src) in sources.iter().enumerate() {
            if let Source::Grid(g) = src {
                grid(FX_SGRID + 2 * i, g, &mut fx);
            }
        }
    }
    if let Some((occ, src)) = &lit.ao {
        fx[0][3] = u(method(*src));
        fx[3][1] = occ.radius;
        fx[3][2] = occ.corr.exponent();
        fx[3][3] = occ.directions.len() as f32;
        for (j, dir) in occ.directions.iter().enumerate() {
            fx[FX_DIRS + j] = [dir.x, dir.y, dir.z, 0.0];
        }
        if let Source::Grid(g) = src {
            grid(FX_AOGRID, g, &mut fx);
        }
    }
    fx[2] = [0.0, 1.0, lit.h_cc, lit.ao_offset];
    fx[4][3] = lit.shadow_offset;
    if let Some(t) = lit.tf2d {
        fx[1] = [
            u(1),
            u(t.width as u32),
            u(t.height as u32),
            u(data.len() as u32),
        ];
        fx[2][0] = t.g_lo;
        fx[2][1] = t.g_hi;
        data.extend(t.rgba.iter().flatten());
    }
    (fx, data)
}
