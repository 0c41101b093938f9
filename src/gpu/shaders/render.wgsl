// bravais's raycaster in WGSL: the twin of src/render (camera, slab clip, march, jitter,
// transfer function, opacity correction, DVR / MIP / MinIP / average / iso, headlight shading,
// film). One invocation per pixel; the host (src/gpu/mod.rs) concatenates this file with
// filters.wgsl, which reconstructs the field from the samples that `at` reads.
//
// The CPU path is the reference: every formula below names the Rust function it mirrors, and
// tests/gpu.rs compares whole images of both within 2/255 per channel.

struct Params {
    eye: vec4<f32>,        // xyz: eye;          w: tan(fov/2)
    forward: vec4<f32>,    // xyz: view forward; w: orthographic half height
    right: vec4<f32>,      // xyz: view right;   w: image width (px)
    up: vec4<f32>,         // xyz: view up;      w: image height (px)
    dmin: vec4<f32>,       // xyz: domain min;   w: h_cc
    dmax: vec4<f32>,       // xyz: domain max;   w: world step Δs
    origin: vec4<f32>,     // xyz: grid origin;  w: central-difference δ
    inv_h: vec4<f32>,      // xyz: 1/h per axis; w: isovalue
    phong: vec4<f32>,      // ambient, diffuse, specular, shininess
    misc: vec4<f32>,       // termination opacity, opacity exponent r, ML f_M, ML α
    background: vec4<f32>, // linear RGB
    iso_color: vec4<f32>,  // linear RGB
    size: vec4<u32>,       // width, height, mode, filter
    dims: vec4<u32>,       // samples per axis of one coset, cosets
    flags: vec4<u32>,      // gradient method, shading, jitter, frame
    more: vec4<u32>,       // transfer points, projection, signal, bits of View::rebase
    fault: vec4<u32>,      // injected fault (tests only), opacity form, max samples per ray, 0
}

// A storage buffer, not a uniform: see the note on lavapipe in src/gpu/mod.rs.
@group(0) @binding(0) var<storage, read> P: Params;
// The fields, each coset-major and x-fastest (the order of Volume::for_each_index): the value,
// and the precomputed gradient's ∂x, ∂y, ∂z (without precomputed gradients the host binds the
// value there too). One binding each, so each may fill the adapter's binding limit.
@group(0) @binding(1) var<storage, read> field0: array<f32>;
@group(0) @binding(4) var<storage, read> field1: array<f32>;
@group(0) @binding(5) var<storage, read> field2: array<f32>;
@group(0) @binding(6) var<storage, read> field3: array<f32>;
// Transfer-function points, two entries each: (value, 0, 0, 0) and straight linear RGBA.
@group(0) @binding(2) var<storage, read> tf: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out_px: array<vec4<f32>>;

const MODE_DVR: u32 = 0u;
const MODE_MIP: u32 = 1u;
const MODE_MINIP: u32 = 2u;
const MODE_AVERAGE: u32 = 3u;
const MODE_ISO: u32 = 4u;
const FILTER_ANALYTIC: u32 = 8u;
const FAULT_COSET: u32 = 1u;
const FAULT_OPACITY: u32 = 2u;
const PI: f32 = 3.14159265358979;

// Volume::at: the sample of coset c at (i, j, k) of field `base` (0: value, 1–3: gradient
// components), each index clamped to [0, n − 1].
fn at(base: u32, c: u32, i: i32, j: i32, k: i32) -> f32 {
    let n = vec3<i32>(P.dims.xyz);
    var ii = i;
    // Test-only fault: shift the second coset by one sample along x (a wrong coset offset).
    if P.fault.x == FAULT_COSET && c == 1u {
        ii = i + 1;
    }
    let q = clamp(vec3<i32>(ii, j, k), vec3<i32>(0), n - vec3<i32>(1));
    let idx = ((c * P.dims.z + u32(q.z)) * P.dims.y + u32(q.y)) * P.dims.x + u32(q.x);
    switch base {
        case 1u: { return field1[idx]; }
        case 2u: { return field2[idx]; }
        case 3u: { return field3[idx]; }
        default: { return field0[idx]; }
    }
}

// The filter at world point p: value and gradient w.r.t. p. filters.wgsl works in coset-0 index
// space u = (p − o)/h (Grid::to_index) and returns ∂/∂u, so ∂/∂p = ∂/∂u · (1/h).
fn recon(base: u32, p: vec3<f32>) -> vec4<f32> {
    let u = (p - P.origin.xyz) * P.inv_h.xyz;
    var r = vec4<f32>(0.0);
    switch P.size.w {
        case 0u: { r = cc_nearest(base, u); }
        case 1u: { r = cc_trilinear(base, u); }
        case 2u: { r = cc_tricubic(base, u); }
        case 3u: { r = bcc_nearest(base, u); }
        case 4u: { r = bcc_dc_spline(base, u); }
        case 5u: { r = bcc_box_spline(base, u); }
        case 6u: { r = fcc_nearest(base, u); }
        case 7u: { r = fcc_dc_spline(base, u); }
        default: {}
    }
    return vec4<f32>(r.x, r.yzw * P.inv_h.xyz);
}

// Signal::value and Signal::gradient (src/volume/synth.rs), for the analytic filter.
fn signal(p: vec3<f32>) -> vec4<f32> {
    let x = p.x;
    let y = p.y;
    let z = p.z;
    switch P.more.z {
        case 0u: {
            // Marschner–Lobb: (1 − sin(πz/2) + α(1 + ρ(r))) / (2(1 + α)),
            // ρ(r) = cos(2π f_M cos(πr/2)), r = √(x² + y²).
            let f_m = P.misc.z;
            let alpha = P.misc.w;
            let r = sqrt(x * x + y * y);
            let inner = 2.0 * PI * f_m * cos(PI * r / 2.0);
            let v = (1.0 - sin(PI * z / 2.0) + alpha * (1.0 + cos(inner))) / (2.0 * (1.0 + alpha));
            let k = alpha / (2.0 * (1.0 + alpha));
            var d = 0.0;
            if r > 1e-12 {
                d = k * PI * PI * f_m * sin(PI * r / 2.0) * sin(inner) / r;
            }
            return vec4<f32>(v, d * x, d * y, -(PI / 2.0) * cos(PI * z / 2.0) / (2.0 * (1.0 + alpha)));
        }
        case 1u: {
            let r = sqrt(x * x + y * y + z * z);
            var g = vec3<f32>(0.0);
            if r >= 1e-12 && r < 1.0 {
                g = -p / r;
            }
            return vec4<f32>(max(1.0 - r, 0.0), g);
        }
        default: {
            return vec4<f32>(0.5 + (x + y + z) / 6.0, vec3<f32>(1.0 / 6.0));
        }
    }
}

fn value(p: vec3<f32>) -> f32 {
    if P.size.w == FILTER_ANALYTIC {
        return signal(p).x;
    }
    return recon(0u, p).x;
}

// The scene's gradient method (src/recon/mod.rs): the filter's own derivative, central
// differences of the reconstruction (g_k = (f(p + δe_k) − f(p − δe_k)) / 2δ), or three
// precomputed component fields reconstructed with the filter.
fn gradient(p: vec3<f32>) -> vec3<f32> {
    switch P.flags.x {
        case 1u: {
            let d = P.origin.w;
            let two_d = 2.0 * d;
            return vec3<f32>(
                (value(p + vec3<f32>(d, 0.0, 0.0)) - value(p - vec3<f32>(d, 0.0, 0.0))) / two_d,
                (value(p + vec3<f32>(0.0, d, 0.0)) - value(p - vec3<f32>(0.0, d, 0.0))) / two_d,
                (value(p + vec3<f32>(0.0, 0.0, d)) - value(p - vec3<f32>(0.0, 0.0, d))) / two_d,
            );
        }
        case 2u: {
            return vec3<f32>(recon(1u, p).x, recon(2u, p).x, recon(3u, p).x);
        }
        default: {
            if P.size.w == FILTER_ANALYTIC {
                return signal(p).yzw;
            }
            return recon(0u, p).yzw;
        }
    }
}

// TransferFunction::eval_vec: i = number of points with value ≤ v; clamp outside, lerp inside.
fn transfer(v: f32) -> vec4<f32> {
    let n = P.more.x;
    var i = 0u;
    for (var k = 0u; k < n; k++) {
        if tf[2u * k].x <= v {
            i = k + 1u;
        }
    }
    if i == 0u {
        return tf[1u];
    }
    if i == n {
        return tf[2u * n - 1u];
    }
    let a = tf[2u * (i - 1u)].x;
    let b = tf[2u * i].x;
    let s = (v - a) / (b - a);
    return mix(tf[2u * i - 1u], tf[2u * i + 1u], s);
}

// OpacityCorrection::apply: a' = 1 − (1 − a)^r, in the form the host chose from r
// (0: identity, 1: square, 1 + k: r = 2^−k by the telescoped roots, 9: general).
fn opacity(a: f32) -> f32 {
    if !(a > 0.0) {
        return 0.0;
    }
    if a >= 1.0 {
        return 1.0;
    }
    var r = P.misc.y;
    var form = P.fault.y;
    // Test-only fault: the exponent doubled (a wrong step/unit ratio).
    if P.fault.x == FAULT_OPACITY {
        r = 2.0 * r;
        form = 9u;
    }
    switch form {
        case 0u: { return a; }
        case 1u: { return a * (2.0 - a); }
        case 2u, 3u, 4u, 5u: {
            var s = 1.0 - a;
            var d = 1.0;
            for (var j = 1u; j < form; j++) {
                s = sqrt(s);
                d *= 1.0 + s;
            }
            return a / d;
        }
        default: { return -expm1(r * ln1p(-a)); }
    }
}

// ln(1 + x) and e^x − 1 to full relative precision near 0, as Rust's ln_1p / exp_m1: WGSL has
// neither, and 1 − exp(r·log(1 − a)) cancels for the small opacities of fine steps (lavapipe's
// exp and log are also only ~1e-6 exact, so at r = 1e-3 the corrected opacity was off by
// several percent per sample and whole images came out dark; tests/hard_cases.rs,
// step_of_1e_4_voxel_is_capped_with_a_warning). Below |x| = 1/64 the Taylor series to x⁴ is
// within 2⁻²⁴ relative (the next terms are x⁵/5 and x⁵/120).
fn ln1p(x: f32) -> f32 {
    if abs(x) < 0.015625 {
        return x * (1.0 - x * (0.5 - x * (1.0 / 3.0 - x * 0.25)));
    }
    return log(1.0 + x);
}

fn expm1(x: f32) -> f32 {
    if abs(x) < 0.015625 {
        return x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0))));
    }
    return exp(x) - 1.0;
}

// Phong::headlight: n·L = |∇f·V|/|∇f| (the headlight's L = V), a degenerate gradient lit as
// ambient + diffuse; colour·(ambient + diffuse·n·L) + specular·(n·L)^shininess.
fn headlight(base: vec3<f32>, g: vec3<f32>, to_eye: vec3<f32>) -> vec3<f32> {
    let ka = P.phong.x;
    let kd = P.phong.y;
    let ks = P.phong.z;
    let sh = P.phong.w;
    let len = length(g);
    // Finite and positive: comparisons with NaN are false, and ∞ fails the second test.
    if !(len > 0.0 && len <= 3.4e38) {
        return base * (ka + kd);
    }
    let ndl = min(abs(dot(g, to_eye) / len), 1.0);
    var spec = 1.0;
    if sh > 0.0 {
        spec = select(pow(ndl, sh), 0.0, ndl <= 0.0);
    }
    return base * (ka + kd * ndl) + vec3<f32>(ks * spec);
}

// march::pcg3d (Jarzynski & Olano 2020) and march::jitter: the top 24 bits of the first
// component over 2^24.
fn pcg3d(v0: vec3<u32>) -> vec3<u32> {
    var v = v0 * 1664525u + 1013904223u;
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v ^= v >> vec3<u32>(16u);
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    return v;
}

fn jitter(x: u32, y: u32, frame: u32) -> f32 {
    return f32(pcg3d(vec3<u32>(x, y, frame)).x >> 8u) * (1.0 / 16777216.0);
}

struct Ray {
    origin: vec3<f32>,
    dir: vec3<f32>,
}

// View::pixel_ray.
fn pixel_ray(x: u32, y: u32) -> Ray {
    let w = P.right.w;
    let h = P.up.w;
    let sx = f32(x) + 0.5;
    let sy = f32(y) + 0.5;
    let u = (2.0 * sx / w - 1.0) * (w / h);
    let v = 1.0 - 2.0 * sy / h;
    let offset = P.right.xyz * u + P.up.xyz * v;
    var dir = normalize(P.forward.xyz + offset * P.eye.w);
    if P.more.y == 1u {
        dir = P.forward.xyz;
    }
    // Far eye (more.w = bits of 2R): start on the plane at depth 2R in front of the centre.
    let rebase = bitcast<f32>(P.more.w);
    if rebase > 0.0 {
        let c = 0.5 * (P.dmin.xyz + P.dmax.xyz);
        let p = c + offset * P.forward.w;
        return Ray(p - dir * (rebase / dot(dir, P.forward.xyz)), dir);
    }
    if P.more.y == 1u {
        return Ray(P.eye.xyz + offset * P.forward.w, dir);
    }
    return Ray(P.eye.xyz, dir);
}

// ray::clip_box: the slab method with parallel axes decided directly; x: t_near, y: t_far,
// z: 1 when the ray hits.
fn clip_box(r: Ray) -> vec3<f32> {
    var t_near = 0.0;
    var t_far = 3.4e38;
    for (var k = 0; k < 3; k++) {
        let o = r.origin[k];
        let d = r.dir[k];
        let lo = P.dmin[k];
        let hi = P.dmax[k];
        if d == 0.0 {
            if o < lo || o > hi {
                return vec3<f32>(0.0);
            }
            continue;
        }
        let a = (lo - o) / d;
        let b = (hi - o) / d;
        t_near = max(t_near, min(a, b));
        t_far = min(t_far, max(a, b));
        if t_near > t_far {
            return vec3<f32>(0.0);
        }
    }
    return vec3<f32>(t_near, t_far, 1.0);
}

struct Radiance {
    color: vec3<f32>,
    transmittance: f32,
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let width = P.size.x;
    let height = P.size.y;
    if gid.x >= width || gid.y >= height {
        return;
    }
    let ray = pixel_ray(gid.x, gid.y);
    var rad = Radiance(vec3<f32>(0.0), 1.0);
    let clip = clip_box(ray);
    if clip.z > 0.0 {
        var offset = 0.5;
        if P.flags.z == 1u {
            offset = jitter(gid.x, gid.y, P.flags.w);
        }
        rad = integrate(ray, clip.x, clip.y, P.dmax.w, offset);
    }
    // film::resolve: C + T·background, alpha 1 − T.
    let rgb = rad.color + P.background.xyz * rad.transmittance;
    out_px[gid.y * width + gid.x] = vec4<f32>(rgb, 1.0 - rad.transmittance);
}

// Segment::t: t_i = t_near + (i + j)·Δs, computed from i (no accumulation).
fn seg_t(t_near: f32, i: u32, offset: f32, step: f32) -> f32 {
    return t_near + (f32(i) + offset) * step;
}

fn integrate(ray: Ray, t_near: f32, t_far: f32, step: f32, offset: f32) -> Radiance {
    let to_eye = -ray.dir;
    let mode = P.size.z;
    let cap = P.fault.z;
    if mode == MODE_DVR {
        // Dvr::integrate: front-to-back emission–absorption with early termination.
        var color = vec3<f32>(0.0);
        var trans = 1.0;
        for (var i = 0u; i < cap; i++) {
            let t = seg_t(t_near, i, offset, step);
            if !(t <= t_far) {
                break;
            }
            let p = ray.origin + ray.dir * t;
            let rgba = transfer(value(p));
            let a = opacity(rgba.w);
            if a > 0.0 {
                var rgb = rgba.xyz;
                if P.flags.y == 1u {
                    rgb = headlight(rgb, gradient(p), to_eye);
                }
                color += rgb * (trans * a);
                trans *= 1.0 - a;
                if 1.0 - trans >= P.misc.x {
                    break;
                }
            }
        }
        return Radiance(color, trans);
    }
    if mode == MODE_ISO {
        // iso::first_crossing and iso::bisect (12 halvings), then iso::shade_hit. The march
        // only finds the bracketing samples; the bisection runs after the loop, so that on a
        // SIMD device lanes still marching do not wait on a lane that is bisecting.
        let iso = P.inv_h.w;
        var has_prev = false;
        var t_prev = 0.0;
        var below_prev = false;
        var found = false;
        var a = 0.0;
        var b = 0.0;
        for (var i = 0u; i < cap; i++) {
            let t = seg_t(t_near, i, offset, step);
            if !(t <= t_far) {
                break;
            }
            let below = value(ray.origin + ray.dir * t) - iso < 0.0;
            if has_prev && below != below_prev {
                a = t_prev;
                b = t;
                found = true;
                break;
            }
            has_prev = true;
            t_prev = t;
            below_prev = below;
        }
        if !found {
            return Radiance(vec3<f32>(0.0), 1.0);
        }
        for (var s = 0u; s < 12u; s++) {
            let m = 0.5 * (a + b);
            if (value(ray.origin + ray.dir * m) - iso < 0.0) == below_prev {
                a = m;
            } else {
                b = m;
            }
        }
        let th = 0.5 * (a + b);
        var rgb = P.iso_color.xyz;
        if P.flags.y == 1u {
            rgb = headlight(rgb, gradient(ray.origin + ray.dir * th), to_eye);
        }
        return Radiance(rgb, 0.0);
    }
    // Project<Max | Min | Mean>: reduce the samples, then one transfer-function lookup.
    var n = 0u;
    var acc = 0.0;
    if mode == MODE_MIP {
        acc = -3.4e38;
    } else if mode == MODE_MINIP {
        acc = 3.4e38;
    }
    for (var i = 0u; i < cap; i++) {
        let t = seg_t(t_near, i, offset, step);
        if !(t <= t_far) {
            break;
        }
        let v = value(ray.origin + ray.dir * t);
        n += 1u;
        if mode == MODE_MIP {
            acc = max(acc, v);
        } else if mode == MODE_MINIP {
            acc = min(acc, v);
        } else {
            acc += v;
        }
    }
    if n == 0u {
        return Radiance(vec3<f32>(0.0), 1.0);
    }
    if mode == MODE_AVERAGE {
        acc = acc / f32(n);
    }
    let rgba = transfer(acc);
    return Radiance(rgba.xyz * rgba.w, 1.0 - rgba.w);
}
