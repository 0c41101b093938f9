// The effects a scene can call for, twin of src/render/{clip, light, shadow, tf2d, lighting}.rs:
// clip planes and crop box (with iso caps), scene lights with Blinn-Phong per light, shadows and
// ambient occlusion (light volumes built on the host and read here, or exact rays marched here),
// and the 2D transfer function. The host (src/gpu/effects.rs) fills `fx` with the frame's
// constants at the fixed offsets FX_* below and `fxdata` with the light volumes and the 2D table.

@group(0) @binding(7) var<storage, read> fx: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> fxdata: array<f32>;

const FX_CLIP: u32 = 8u;     // 12 half-spaces: (normal, offset)
const FX_LIGHTS: u32 = 20u;  // 8 lights, 2 entries: (kind, xyz), (energy, 0)
const FX_SGRID: u32 = 36u;   // 8 shadow grids, 2 entries: (min, h), (dims, data offset)
const FX_AOGRID: u32 = 52u;  // the occlusion grid, 2 entries
const FX_DIRS: u32 = 54u;    // occlusion directions
const LIGHT_HEAD: u32 = 0u;
const LIGHT_DIR: u32 = 1u;
const LIGHT_POINT: u32 = 2u;
const SHADOW_CUTOFF: f32 = 0.0009765625;

fn fx_u(i: u32, c: u32) -> u32 {
    return bitcast<u32>(fx[i][c]);
}

// Clip::apply: the kept part of [t0, t1] and the normal of the plane that starts it.
struct Clipped {
    t0: f32,
    t1: f32,
    hit: bool,
    capped: bool,
    cap: vec3<f32>,
}

fn clip_interval(r: Ray, t_near: f32, t_far: f32) -> Clipped {
    var c = Clipped(t_near, t_far, true, false, vec3<f32>(0.0));
    let n = fx_u(0u, 0u);
    for (var k = 0u; k < n; k++) {
        c = clip_by(c, fx[FX_CLIP + k], r);
    }
    c.hit = c.hit && c.t0 <= c.t1;
    return c;
}

// One half-space n·p ≥ c of Clip::apply: the ray enters it at t = (c − n·o)/(n·d) when n·d > 0
// (a later start, whose plane caps an iso surface) and leaves it there when n·d < 0.
fn clip_by(c0: Clipped, h: vec4<f32>, r: Ray) -> Clipped {
    var c = c0;
    let along = dot(h.xyz, r.dir);
    let inside = dot(h.xyz, r.origin) - h.w;
    if along == 0.0 {
        // Parallel: all in or all out.
        if inside < 0.0 {
            c.hit = false;
        }
        return c;
    }
    let t = -inside / along;
    if along > 0.0 {
        if t > c.t0 {
            c.t0 = t;
            c.capped = true;
            c.cap = h.xyz;
        }
    } else {
        c.t1 = min(c.t1, t);
    }
    return c;
}

fn lit_on() -> bool {
    return fx_u(4u, 1u) == 1u;
}

// Light::toward: direction to light i from p, and the distance (huge for headlight/directional).
fn light_toward(i: u32, p: vec3<f32>, to_eye: vec3<f32>) -> vec4<f32> {
    let a = fx[FX_LIGHTS + 2u * i];
    let kind = bitcast<u32>(a.x);
    if kind == LIGHT_HEAD {
        return vec4<f32>(to_eye, 3.4e38);
    }
    if kind == LIGHT_DIR {
        return vec4<f32>(-a.yzw, 3.4e38);
    }
    let d = a.yzw - p;
    let len = length(d);
    return vec4<f32>(d / len, len);
}

// Absorber: corrected opacity of value v on a shadow (r = the frame's exponent) or occlusion ray.
fn absorb(v: f32, ao: bool) -> f32 {
    if fx_u(4u, 0u) == 1u {
        return select(0.0, 1.0, v >= P.inv_h.w);
    }
    let a = transfer(v).w;
    if !ao {
        return opacity(a);
    }
    if !(a > 0.0) {
        return 0.0;
    }
    if a >= 1.0 {
        return 1.0;
    }
    return -expm1(fx[3].z * ln1p(-a));
}

// Absorber::march over [bias, reach] of the ray from x along d (inside the domain and clip).
fn transmittance(x: vec3<f32>, d: vec3<f32>, bias: f32, reach: f32, step: f32, ao: bool) -> f32 {
    let r = Ray(x, d);
    let b = clip_box(r);
    if b.z == 0.0 {
        return 1.0;
    }
    let c = clip_interval(r, b.x, b.y);
    if !c.hit {
        return 1.0;
    }
    let t_near = max(c.t0, bias);
    let t_far = min(c.t1, reach);
    var t_acc = 1.0;
    for (var i = 0u; i < P.fault.z; i++) {
        let t = t_near + (f32(i) + 0.5) * step;
        if !(t <= t_far) {
            break;
        }
        t_acc *= 1.0 - absorb(value(x + d * t), ao);
        if !ao && t_acc < SHADOW_CUTOFF && (i % 8u) == 7u {
            break;
        }
    }
    return t_acc;
}

// LightGrid::at: trilinear, clamped, grid header at fx[hdr], fx[hdr + 1].
fn grid_at(hdr: u32, p: vec3<f32>) -> f32 {
    let g0 = fx[hdr];
    let n = vec3<u32>(fx_u(hdr + 1u, 0u), fx_u(hdr + 1u, 1u), fx_u(hdr + 1u, 2u));
    let base = fx_u(hdr + 1u, 3u);
    let u = (p - g0.xyz) / g0.w;
    var i = vec3<u32>(0u);
    var w = vec3<f32>(0.0);
    for (var k = 0; k < 3; k++) {
        let x = clamp(u[k], 0.0, f32(n[k] - 1u));
        let c = min(u32(floor(x)), n[k] - 2u);
        i[k] = c;
        w[k] = x - f32(c);
    }
    let nx = n.x;
    let ny = n.y;
    let i000 = base + (i.z * ny + i.y) * nx + i.x;
    let dy = nx;
    let dz = nx * ny;
    let c00 = mix(fxdata[i000], fxdata[i000 + 1u], w.x);
    let c10 = mix(fxdata[i000 + dy], fxdata[i000 + dy + 1u], w.x);
    let c01 = mix(fxdata[i000 + dz], fxdata[i000 + dz + 1u], w.x);
    let c11 = mix(fxdata[i000 + dy + dz], fxdata[i000 + dy + dz + 1u], w.x);
    return mix(mix(c00, c10, w.y), mix(c01, c11, w.y), w.z);
}

// Lighting::shadow1 (method 1: volume, 2: rays) of light i at p, whose direction and distance
// from p are `l` (light_toward, which the caller has for its shading already).
fn shadow_of(i: u32, p: vec3<f32>, l: vec4<f32>) -> f32 {
    let method = fx_u(0u, 2u);
    let kind = fx_u(FX_LIGHTS + 2u * i, 0u);
    if method == 0u || kind == LIGHT_HEAD {
        return 1.0;
    }
    if method == 1u {
        let hdr = FX_SGRID + 2u * i;
        return grid_at(hdr, p + l.xyz * (fx[4].w * fx[hdr].w));
    }
    return transmittance(p, l.xyz, fx[3].x, l.w, P.dmax.w, false);
}

// Lighting::ao1 / Occlusion::visibility.
fn occlusion_at(p: vec3<f32>, to_eye: vec3<f32>) -> f32 {
    let method = fx_u(0u, 3u);
    if method == 0u {
        return 1.0;
    }
    if method == 1u {
        return grid_at(FX_AOGRID, p + to_eye * (fx[2].w * fx[FX_AOGRID].w));
    }
    let k = u32(fx[3].w);
    let radius = fx[3].y;
    var sum = 0.0;
    for (var j = 0u; j < k; j++) {
        sum += transmittance(p, fx[FX_DIRS + j].xyz, 0.0, radius, radius / 8.0, true);
    }
    return sum / f32(k);
}

// Rig::shade. One loop over the lights with one shadow lookup each: on lavapipe every loop the
// march passes costs its loop limiter an iteration per sample even when no lane enters it
// (LOOP_PROBE in render.wgsl), so the flat and the Blinn–Phong sums share the loop.
fn rig_shade(base: vec3<f32>, g: vec3<f32>, p: vec3<f32>, to_eye: vec3<f32>) -> vec3<f32> {
    let ka = P.phong.x;
    let kd = P.phong.y;
    let ks = P.phong.z;
    let sh = P.phong.w;
    let nl = fx_u(0u, 1u);
    let shaded = fx_u(4u, 2u) == 1u;
    let ao = occlusion_at(p, to_eye);
    let len = length(g);
    // Unshaded, or a degenerate gradient: every light's energy E·S, unweighted.
    let flat = !shaded || !(len > 0.0 && len <= 3.4e38);
    var n = vec3<f32>(0.0);
    if !flat {
        n = -g / len;
        if dot(n, to_eye) < 0.0 {
            n = -n;
        }
    }
    var diffuse = vec3<f32>(0.0);
    var spec = vec3<f32>(0.0);
    for (var i = 0u; i < nl; i++) {
        // The diffuse weight n·l and the specular ks·(n·h)^shininess (1 and 0 when flat).
        var wd = 1.0;
        var ws = 0.0;
        let lw = light_toward(i, p, to_eye);
        let l = lw.xyz;
        if !flat {
            wd = min(dot(n, l), 1.0);
            let hv = l + to_eye;
            let hl = length(hv);
            var ndh = 0.0;
            if hl > 0.0 {
                ndh = clamp(dot(n, hv / hl), 0.0, 1.0);
            }
            var pw = 1.0;
            if sh > 0.0 {
                pw = select(pow(ndh, sh), 0.0, ndh <= 0.0);
            }
            ws = ks * pw;
        }
        // A light behind the surface adds nothing (and casts no shadow lookup).
        if wd > 0.0 {
            let e = fx[FX_LIGHTS + 2u * i + 1u].xyz * shadow_of(i, p, lw);
            diffuse += e * wd;
            spec += e * ws;
        }
    }
    if flat {
        let c = base * (ka * ao + kd * diffuse);
        if shaded {
            return c;
        }
        let s = ka + kd;
        return select(c, c / s, s > 0.0);
    }
    return base * (ka * ao + kd * diffuse) + spec;
}

// Tf2d::eval: bilinear, clamped.
fn tf2d(v: f32, gm: f32) -> vec4<f32> {
    let w = fx_u(1u, 1u);
    let h = fx_u(1u, 2u);
    let base = fx_u(1u, 3u);
    var x = clamp(v, 0.0, 1.0) * f32(w - 1u);
    var y = clamp((gm - fx[2].x) / (fx[2].y - fx[2].x), 0.0, 1.0) * f32(h - 1u);
    let c = min(u32(x), w - 2u);
    let r = min(u32(y), h - 2u);
    let u = x - f32(c);
    let s = y - f32(r);
    let i = base + 4u * (r * w + c);
    let j = base + 4u * ((r + 1u) * w + c);
    let a = vec4<f32>(fxdata[i], fxdata[i + 1u], fxdata[i + 2u], fxdata[i + 3u]);
    let b = vec4<f32>(fxdata[i + 4u], fxdata[i + 5u], fxdata[i + 6u], fxdata[i + 7u]);
    let cc = vec4<f32>(fxdata[j], fxdata[j + 1u], fxdata[j + 2u], fxdata[j + 3u]);
    let d = vec4<f32>(fxdata[j + 4u], fxdata[j + 5u], fxdata[j + 6u], fxdata[j + 7u]);
    return mix(mix(a, b, u), mix(cc, d, u), s);
}

fn tf2d_on() -> bool {
    return fx_u(1u, 0u) == 1u;
}
