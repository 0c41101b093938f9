// bravais reconstruction filters, WGSL twins of the scalar references in `src/recon/`
// (RECONSTRUCTION.md §2–§5). Every function here is a line-by-line translation of the Rust
// `eval(p) -> (f32, Vec3)` of the same filter: same formulas, same operation order where it
// matters for rounding, same octant/cell choice, same coset offsets and parity rules, same
// clamp-to-edge (through `at`). No new maths.
//
// ------------------------------------------------------------------------------------------------
// Interface
// ------------------------------------------------------------------------------------------------
//
// The including shader provides (this file must not define it):
//
//     fn at(base: u32, c: u32, i: i32, j: i32, k: i32) -> f32
//
//   the sample of stored field `base` (value or a precomputed gradient component), coset `c`,
//   integer coset index (i, j, k), each index clamped to `0..dims` exactly as `Volume::at`
//   (clamp-to-edge, RECONSTRUCTION.md §1.4 / OpenGL CLAMP_TO_EDGE). The filters below pass
//   *unclamped* indices and rely on `at` to clamp, as the Rust references rely on `Volume::at`.
//
// Coset order (lattice.rs, §1.1/§1.2), offsets in units of the coset spacing h:
//   CC : 0 (0,0,0)
//   BCC: 0 (0,0,0), 1 (½,½,½)
//   FCC: 0 (0,0,0), 1 (0,½,½), 2 (½,0,½), 3 (½,½,0)
// Sample (i,j,k) of coset c sits at world position origin + h ⊙ ((i,j,k) + o_c).
//
// Every filter takes `u = (p − origin) * inv_h` (componentwise; `Grid::to_index`, the coset-0
// index coordinates; `inv_h` is `Grid::inv_h = 1/h` as f32) and returns
//
//     vec4<f32>(value, ∂value/∂u.x, ∂value/∂u.y, ∂value/∂u.z)
//
// i.e. the gradient with respect to u (index space). For *every* filter here the Rust reference
// computes the world gradient as (its gradient w.r.t. u) ⊙ inv_h, with the same inv_h for all
// lattices (BCC/FCC volumes are isotropic and h is the coset spacing; the half-unit factors of 2
// are already inside the returned d/du), so the host does
//
//     g_world = ret.yzw * inv_h
//
// and gets the Rust `eval` gradient up to f32 rounding:
//   * trilinear, tricubic:   Rust `g * inv_h`;            here g
//   * DC-splines (BCC, FCC): Rust `dt * s * 2 * inv_h`;   here dt * s * 2      (t = 2|u − v₀|)
//   * BCC box spline:        Rust `dU * 2 * inv_h`;       here dU * 2          (U = 2u)
//   * nearest:               zero (piecewise constant; as the Rust does)
//
// Rounding conventions. WGSL's `round` rounds half to *even*; Rust's `f32::round` (used by the
// references through glam) rounds half *away from zero*, so `flt_round` reimplements the latter
// exactly. `floor`, `trunc`, `abs` are exact in both. Integer indices are formed from integral
// floats after limiting them to ±2^28 (as `Grid8::int` / `INDEX_LIMIT` does for the packet
// kernels): for any point within 2^28 spacings this is the Rust result exactly (the index is
// clamped to the edge by `at` anyway), and i32 arithmetic cannot overflow for any input.
//
// Helpers are prefixed `flt_`.

// ------------------------------------------------------------------------------------------------
// Helpers
// ------------------------------------------------------------------------------------------------

// Largest magnitude of a float lattice coordinate before it becomes an i32 (grid.rs INDEX_LIMIT).
const FLT_INDEX_LIMIT: f32 = 268435456.0; // 2^28

// Rust `f32::round`: round half away from zero. `x − trunc(x)` is exact in f32 (for |x| ≥ 2^23
// x is integral and the difference is 0), so the half-way test is exact too.
fn flt_round(x: f32) -> f32 {
    let t = trunc(x);
    return select(t, t + sign(x), abs(x - t) >= 0.5);
}

fn flt_round3(v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(flt_round(v.x), flt_round(v.y), flt_round(v.z));
}

// An integral float coordinate as i32, limited to ±2^28 first (grid.rs `Grid8::int`).
fn flt_int3(v: vec3<f32>) -> vec3<i32> {
    return vec3<i32>(clamp(v, vec3<f32>(-FLT_INDEX_LIMIT), vec3<f32>(FLT_INDEX_LIMIT)));
}

fn flt_at3(base: u32, c: u32, q: vec3<i32>) -> f32 {
    return at(base, c, q.x, q.y, q.z);
}

// grid.rs `trilinear_corners`: trilinear interpolation of corner values c[x + 2y + 4z] at local
// coordinates t ∈ [0,1]³, with the gradient w.r.t. t. ∂f/∂t_x is the bilinear (t_y, t_z)
// interpolation of the x-differences; ∂f/∂t_y the z-lerp of the y-differences of the x-lerps;
// ∂f/∂t_z the difference of the two bilinear faces. Returns (f, ∂f/∂t).
fn flt_lerp(a: f32, b: f32, s: f32) -> f32 {
    return a + (b - a) * s;
}

fn flt_trilinear_corners(c: array<f32, 8>, t: vec3<f32>) -> vec4<f32> {
    // along x
    let x00 = flt_lerp(c[0], c[1], t.x);
    let x10 = flt_lerp(c[2], c[3], t.x);
    let x01 = flt_lerp(c[4], c[5], t.x);
    let x11 = flt_lerp(c[6], c[7], t.x);
    // along y
    let y0 = flt_lerp(x00, x10, t.y);
    let y1 = flt_lerp(x01, x11, t.y);
    let f = flt_lerp(y0, y1, t.z);
    // derivatives
    let dx00 = c[1] - c[0];
    let dx10 = c[3] - c[2];
    let dx01 = c[5] - c[4];
    let dx11 = c[7] - c[6];
    let dx = flt_lerp(flt_lerp(dx00, dx10, t.y), flt_lerp(dx01, dx11, t.y), t.z);
    let dy = flt_lerp(x10 - x00, x11 - x01, t.z);
    let dz = y1 - y0;
    return vec4<f32>(f, dx, dy, dz);
}

// dc_spline.rs `octant`: the octant of the half-spacing lattice (h/2)Z³ containing u (coset-0
// index units), around the nearest coset-0 sample v₀ = round(u) (half away from zero): the
// orientation s = sign(u − v₀) with +1 at 0, and local coordinates t = 2|u − v₀| ∈ [0,1]³
// (0 at v₀, 1 at the opposite corner v₀ + s/2). RECONSTRUCTION.md §2.2.
struct FltOctant {
    v0: vec3<f32>,
    s: vec3<f32>,
    t: vec3<f32>,
}

fn flt_octant(u: vec3<f32>) -> FltOctant {
    let v0 = flt_round3(u);
    let d = u - v0;
    let s = select(vec3<f32>(1.0), vec3<f32>(-1.0), d < vec3<f32>(0.0));
    return FltOctant(v0, s, abs(d * 2.0));
}

// ------------------------------------------------------------------------------------------------
// CC nearest (nearest.rs; RECONSTRUCTION.md §4): the sample round(u) (cell: the cube).
// ------------------------------------------------------------------------------------------------
fn cc_nearest(base: u32, u: vec3<f32>) -> vec4<f32> {
    let r = flt_int3(flt_round3(u));
    return vec4<f32>(flt_at3(base, 0u, r), 0.0, 0.0, 0.0);
}

// ------------------------------------------------------------------------------------------------
// CC trilinear (trilinear.rs): i = ⌊u⌋, t = u − i, trilinear blend of the 8 samples of the cell
// i + {0,1}³; gradient w.r.t. u = ∂f/∂t (host scales by 1/h). Piecewise bilinear gradient,
// discontinuous across cell faces.
// ------------------------------------------------------------------------------------------------
fn cc_trilinear(base: u32, u: vec3<f32>) -> vec4<f32> {
    let i = floor(u);
    let t = u - i;
    let q = flt_int3(i);
    var c: array<f32, 8>;
    c[0] = at(base, 0u, q.x, q.y, q.z);
    c[1] = at(base, 0u, q.x + 1, q.y, q.z);
    c[2] = at(base, 0u, q.x, q.y + 1, q.z);
    c[3] = at(base, 0u, q.x + 1, q.y + 1, q.z);
    c[4] = at(base, 0u, q.x, q.y, q.z + 1);
    c[5] = at(base, 0u, q.x + 1, q.y, q.z + 1);
    c[6] = at(base, 0u, q.x, q.y + 1, q.z + 1);
    c[7] = at(base, 0u, q.x + 1, q.y + 1, q.z + 1);
    return flt_trilinear_corners(c, t);
}

// ------------------------------------------------------------------------------------------------
// CC tricubic Catmull-Rom (cubic.rs; RECONSTRUCTION.md §9): i = ⌊u⌋, t = u − i, each axis
// blends samples i−1 … i+2 with
//     w₀ = (−t³ + 2t² − t)/2     w₁ = (3t³ − 5t² + 2)/2
//     w₂ = (−3t³ + 4t² + t)/2    w₃ = (t³ − t²)/2
// and the gradient uses the weight derivatives w′ₖ (C¹, interpolating, order 3; 64 samples).
// Summation order as in the Rust: x inside each row, rows over y, then over z.
// ------------------------------------------------------------------------------------------------
fn flt_catmull_rom_w(t: f32) -> vec4<f32> {
    let t2 = t * t;
    let t3 = t2 * t;
    return vec4<f32>(
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    );
}

fn flt_catmull_rom_dw(t: f32) -> vec4<f32> {
    let t2 = t * t;
    return vec4<f32>(
        0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
        0.5 * (9.0 * t2 - 10.0 * t),
        0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
        0.5 * (3.0 * t2 - 2.0 * t),
    );
}

fn cc_tricubic(base: u32, u: vec3<f32>) -> vec4<f32> {
    let i = floor(u);
    let t = u - i;
    let q = flt_int3(i);
    let wx = flt_catmull_rom_w(t.x);
    let wy = flt_catmull_rom_w(t.y);
    let wz = flt_catmull_rom_w(t.z);
    let dwx = flt_catmull_rom_dw(t.x);
    let dwy = flt_catmull_rom_dw(t.y);
    let dwz = flt_catmull_rom_dw(t.z);
    var f = 0.0;
    var g = vec3<f32>(0.0);
    for (var c = 0; c < 4; c++) {
        var fz = 0.0;
        var gx = 0.0;
        var gy = 0.0;
        for (var b = 0; b < 4; b++) {
            var row = 0.0;
            var drow = 0.0;
            for (var a = 0; a < 4; a++) {
                let v = at(base, 0u, q.x - 1 + a, q.y - 1 + b, q.z - 1 + c);
                row += wx[a] * v;
                drow += dwx[a] * v;
            }
            fz += wy[b] * row;
            gx += wy[b] * drow;
            gy += dwy[b] * row;
        }
        f += wz[c] * fz;
        g += vec3<f32>(wz[c] * gx, wz[c] * gy, dwz[c] * fz);
    }
    return vec4<f32>(f, g);
}

// ------------------------------------------------------------------------------------------------
// CC tricubic and triquadratic B-splines (bspline.rs, tensor.rs; RECONSTRUCTION.md §9). The
// stored field holds the spline coefficients (recon/prefilter.rs), not the samples. Cubic:
// taps ⌊u⌋ − 1 … ⌊u⌋ + 2, t = u − ⌊u⌋, s = 1 − t; quadratic: taps ⌊u + ½⌋ − 1 … + 1,
// t = u − ⌊u + ½⌋. The sums run in the Rust order (x rows, then y, then z).
// ------------------------------------------------------------------------------------------------
fn flt_bspline3_w(t: f32) -> vec4<f32> {
    let s = 1.0 - t;
    let t2 = t * t;
    let s2 = s * s;
    let k = 1.0 / 6.0;
    return vec4<f32>(
        k * (s2 * s),
        k * (4.0 - 6.0 * t2 + 3.0 * t2 * t),
        k * (4.0 - 6.0 * s2 + 3.0 * s2 * s),
        k * (t2 * t),
    );
}

fn flt_bspline3_dw(t: f32) -> vec4<f32> {
    let s = 1.0 - t;
    return vec4<f32>(
        -0.5 * (s * s),
        0.5 * (t * (3.0 * t - 4.0)),
        -0.5 * (s * (3.0 * s - 4.0)),
        0.5 * (t * t),
    );
}

fn cc_tricubic_bspline(base: u32, u: vec3<f32>) -> vec4<f32> {
    let i = floor(u);
    let t = u - i;
    let q = flt_int3(i);
    let wx = flt_bspline3_w(t.x);
    let wy = flt_bspline3_w(t.y);
    let wz = flt_bspline3_w(t.z);
    let dwx = flt_bspline3_dw(t.x);
    let dwy = flt_bspline3_dw(t.y);
    let dwz = flt_bspline3_dw(t.z);
    var f = 0.0;
    var g = vec3<f32>(0.0);
    for (var c = 0; c < 4; c++) {
        var fz = 0.0;
        var gx = 0.0;
        var gy = 0.0;
        for (var b = 0; b < 4; b++) {
            var row = 0.0;
            var drow = 0.0;
            for (var a = 0; a < 4; a++) {
                let v = at(base, 0u, q.x - 1 + a, q.y - 1 + b, q.z - 1 + c);
                row += wx[a] * v;
                drow += dwx[a] * v;
            }
            fz += wy[b] * row;
            gx += wy[b] * drow;
            gy += dwy[b] * row;
        }
        f += wz[c] * fz;
        g += vec3<f32>(wz[c] * gx, wz[c] * gy, dwz[c] * fz);
    }
    return vec4<f32>(f, g);
}

fn flt_bspline2_w(t: f32) -> vec3<f32> {
    let a = 0.5 - t;
    let b = 0.5 + t;
    return vec3<f32>(0.5 * (a * a), 0.75 - t * t, 0.5 * (b * b));
}

fn flt_bspline2_dw(t: f32) -> vec3<f32> {
    return vec3<f32>(-(0.5 - t), -2.0 * t, 0.5 + t);
}

fn cc_triquadratic_bspline(base: u32, u: vec3<f32>) -> vec4<f32> {
    let i = floor(u + vec3<f32>(0.5));
    let t = u - i;
    let q = flt_int3(i);
    let wx = flt_bspline2_w(t.x);
    let wy = flt_bspline2_w(t.y);
    let wz = flt_bspline2_w(t.z);
    let dwx = flt_bspline2_dw(t.x);
    let dwy = flt_bspline2_dw(t.y);
    let dwz = flt_bspline2_dw(t.z);
    var f = 0.0;
    var g = vec3<f32>(0.0);
    for (var c = 0; c < 3; c++) {
        var fz = 0.0;
        var gx = 0.0;
        var gy = 0.0;
        for (var b = 0; b < 3; b++) {
            var row = 0.0;
            var drow = 0.0;
            for (var a = 0; a < 3; a++) {
                let v = at(base, 0u, q.x - 1 + a, q.y - 1 + b, q.z - 1 + c);
                row += wx[a] * v;
                drow += dwx[a] * v;
            }
            fz += wy[b] * row;
            gx += wy[b] * drow;
            gy += dwy[b] * row;
        }
        f += wz[c] * fz;
        g += vec3<f32>(wz[c] * gx, wz[c] * gy, dwz[c] * fz);
    }
    return vec4<f32>(f, g);
}

// ------------------------------------------------------------------------------------------------
// BCC nearest (nearest.rs; RECONSTRUCTION.md §4): round in both cosets, v₀ = round(u) and
// v₁ = round(u − ½) + ½, and keep the closer; coset 0 wins ties (strict `<`, as the Rust).
// Voronoi cell: the truncated octahedron. The squared distances are summed x, y, z in order,
// as glam's `length_squared`.
// ------------------------------------------------------------------------------------------------
fn bcc_nearest(base: u32, u: vec3<f32>) -> vec4<f32> {
    let v0 = flt_round3(u);
    let v1 = flt_round3(u - vec3<f32>(0.5)) + vec3<f32>(0.5);
    let d0 = u - v0;
    let d1 = u - v1;
    let l0 = d0.x * d0.x + d0.y * d0.y + d0.z * d0.z;
    let l1 = d1.x * d1.x + d1.y * d1.y + d1.z * d1.z;
    var v: f32;
    if (l1 < l0) {
        v = flt_at3(base, 1u, flt_int3(v1 - vec3<f32>(0.5)));
    } else {
        v = flt_at3(base, 0u, flt_int3(v0));
    }
    return vec4<f32>(v, 0.0, 0.0, 0.0);
}

// ------------------------------------------------------------------------------------------------
// BCC DC-spline (dc_spline.rs `BccDcSpline`; RECONSTRUCTION.md §2.1–§2.2), 8 samples.
// In the octant from v₀ (coset 0) to v₁ = v₀ + s/2 (coset 1, index i₁ = v₀ + (s − 1)/2):
//   A   = C₀[v₀]                            at t = 0
//   B   = C₁[i₁]                            at t = (1,1,1)
//   X_k = ½(A + C₀[v₀ + s_k e_k])           at t = e_k            (mixed point, coset-0 pair)
//   Y_k = ½(B + C₁[i₁ − s_k e_k])           at t = (1,1,1) − e_k  (mixed point, coset-1 pair)
// then trilinear in t. Gradient w.r.t. u: ∂f/∂u_k = s_k · 2 · ∂f/∂t_k (t = 2|u − v₀|).
// ------------------------------------------------------------------------------------------------
fn bcc_dc_spline(base: u32, u: vec3<f32>) -> vec4<f32> {
    let o = flt_octant(u);
    let v0 = flt_int3(o.v0);
    let s = vec3<i32>(o.s);
    // (s − 1)/2: 0 where s = +1, −1 where s = −1
    let i1 = v0 + (s - vec3<i32>(1)) / 2;
    let ex = vec3<i32>(1, 0, 0);
    let ey = vec3<i32>(0, 1, 0);
    let ez = vec3<i32>(0, 0, 1);
    let a = flt_at3(base, 0u, v0);
    let b = flt_at3(base, 1u, i1);
    let xx = 0.5 * (a + flt_at3(base, 0u, v0 + ex * s.x));
    let xy = 0.5 * (a + flt_at3(base, 0u, v0 + ey * s.y));
    let xz = 0.5 * (a + flt_at3(base, 0u, v0 + ez * s.z));
    let yx = 0.5 * (b + flt_at3(base, 1u, i1 - ex * s.x));
    let yy = 0.5 * (b + flt_at3(base, 1u, i1 - ey * s.y));
    let yz = 0.5 * (b + flt_at3(base, 1u, i1 - ez * s.z));
    // corners c[x + 2y + 4z] in local t coordinates
    let c = array<f32, 8>(a, xx, xy, yz, xz, yy, yx, b);
    let r = flt_trilinear_corners(c, o.t);
    return vec4<f32>(r.x, r.yzw * o.s * 2.0);
}

// ------------------------------------------------------------------------------------------------
// BCC linear box spline (box_spline.rs; RECONSTRUCTION.md §3), 4 samples.
// In half-units U = 2u, BCC points are the integer vectors of one parity, spanned by
// g_a = (1,1,−1), g_b = (1,−1,1), g_c = (−1,1,1). With a = (U_x+U_y)/2, b = (U_x+U_z)/2,
// c = (U_y+U_z)/2, floors F and fractions t, the Kuhn simplex of the unit (a,b,c) cell follows
// from the descending order t_max ≥ t_mid ≥ t_min (a *stable* sort: ties keep the order a, b, c,
// as the Rust `sort_by` on `total_cmp`):
//   P₁ = (Fa+Fb−Fc, Fa−Fb+Fc, −Fa+Fb+Fc), P₃ = P₁ + g_max, P₄ = P₃ + g_mid, P₂ = P₁ + (1,1,1)
//   f  = (1 − t_max) F(P₁) + (t_max − t_mid) F(P₃) + (t_mid − t_min) F(P₄) + t_min F(P₂)
// A half-unit BCC point P is coset P_x mod 2 (all coordinates share the parity), index ⌊P/2⌋
// (grid.rs `at_half_units`). The gradient is constant per tetrahedron: ∂f/∂t_max = F₃ − F₁,
// ∂f/∂t_mid = F₄ − F₃, ∂f/∂t_min = F₂ − F₄, mapped back to (f_a, f_b, f_c), then
// ∂f/∂U = ((f_a+f_b)/2, (f_a+f_c)/2, (f_b+f_c)/2) and ∂f/∂u = 2 ∂f/∂U.
// ------------------------------------------------------------------------------------------------
fn flt_bcc_half(base: u32, p: vec3<i32>) -> f32 {
    // arithmetic shift = floor division by 2; `& 1` = rem_euclid(2) in two's complement
    return at(base, u32(p.x & 1), p.x >> 1u, p.y >> 1u, p.z >> 1u);
}

fn flt_bcc_gen(i: u32) -> vec3<i32> {
    if (i == 0u) {
        return vec3<i32>(1, 1, -1);
    }
    if (i == 1u) {
        return vec3<i32>(1, -1, 1);
    }
    return vec3<i32>(-1, 1, 1);
}

fn bcc_box_spline(base: u32, u: vec3<f32>) -> vec4<f32> {
    let uu = u * 2.0;
    let abc = vec3<f32>(0.5 * (uu.x + uu.y), 0.5 * (uu.x + uu.z), 0.5 * (uu.y + uu.z));
    let fl = floor(abc);
    let tv = abc - fl;
    let fi = flt_int3(fl);
    let p1 = vec3<i32>(fi.x + fi.y - fi.z, fi.x - fi.y + fi.z, -fi.x + fi.y + fi.z);
    // stable descending order of (a, b, c); t ≥ +0 here (x − ⌊x⌋ is never −0), so `>=` is the
    // `total_cmp` order
    let ab = tv.x >= tv.y;
    let ac = tv.x >= tv.z;
    let bc = tv.y >= tv.z;
    var imax: u32;
    var imid: u32;
    var imin: u32;
    if (ab && ac) {
        imax = 0u;
        if (bc) { imid = 1u; imin = 2u; } else { imid = 2u; imin = 1u; }
    } else if (!ab && bc) {
        imax = 1u;
        if (ac) { imid = 0u; imin = 2u; } else { imid = 2u; imin = 0u; }
    } else {
        imax = 2u;
        if (ab) { imid = 0u; imin = 1u; } else { imid = 1u; imin = 0u; }
    }
    let p3 = p1 + flt_bcc_gen(imax);
    let p4 = p3 + flt_bcc_gen(imid);
    let p2 = p1 + vec3<i32>(1);
    let f1 = flt_bcc_half(base, p1);
    let f3 = flt_bcc_half(base, p3);
    let f4 = flt_bcc_half(base, p4);
    let f2 = flt_bcc_half(base, p2);
    let tmax = tv[imax];
    let tmid = tv[imid];
    let tmin = tv[imin];
    let f = (1.0 - tmax) * f1 + (tmax - tmid) * f3 + (tmid - tmin) * f4 + tmin * f2;
    var dabc = vec3<f32>(0.0);
    dabc[imax] = f3 - f1;
    dabc[imid] = f4 - f3;
    dabc[imin] = f2 - f4;
    let du = vec3<f32>(
        0.5 * (dabc.x + dabc.y),
        0.5 * (dabc.x + dabc.z),
        0.5 * (dabc.y + dabc.z),
    );
    return vec4<f32>(f, du * 2.0);
}

// ------------------------------------------------------------------------------------------------
// BCC quintic box spline (box_quintic.rs; RECONSTRUCTION.md §3, §9): located as the linear box
// spline (P₁ and the sorted fractions), then one table piece over 32 coefficients
// (`flt_bcc_quintic_piece`, generated from recon::tables by gpu::codes). The stored field holds
// the spline coefficients (recon/prefilter.rs).
// ------------------------------------------------------------------------------------------------
fn bcc_quintic_box_spline(base: u32, u: vec3<f32>) -> vec4<f32> {
    let uu = u * 2.0;
    let abc = vec3<f32>(0.5 * (uu.x + uu.y), 0.5 * (uu.x + uu.z), 0.5 * (uu.y + uu.z));
    let fl = floor(abc);
    let tv = abc - fl;
    let fi = flt_int3(fl);
    let p1 = vec3<i32>(fi.x + fi.y - fi.z, fi.x - fi.y + fi.z, -fi.x + fi.y + fi.z);
    let ab = tv.x >= tv.y;
    let ac = tv.x >= tv.z;
    let bc = tv.y >= tv.z;
    var imax: u32;
    var imid: u32;
    var imin: u32;
    if (ab && ac) {
        imax = 0u;
        if (bc) { imid = 1u; imin = 2u; } else { imid = 2u; imin = 1u; }
    } else if (!ab && bc) {
        imax = 1u;
        if (ac) { imid = 0u; imin = 2u; } else { imid = 2u; imin = 0u; }
    } else {
        imax = 2u;
        if (ab) { imid = 0u; imin = 1u; } else { imid = 1u; imin = 0u; }
    }
    let r = flt_bcc_quintic_piece(base, p1, flt_bcc_gen(imax), flt_bcc_gen(imid),
        flt_bcc_gen(imin), vec3<f32>(tv[imax], tv[imid], tv[imin]));
    var dabc = vec3<f32>(0.0);
    dabc[imax] = r.y;
    dabc[imid] = r.z;
    dabc[imin] = r.w;
    let du = vec3<f32>(
        0.5 * (dabc.x + dabc.y),
        0.5 * (dabc.x + dabc.z),
        0.5 * (dabc.y + dabc.z),
    );
    return vec4<f32>(r.x, du * 2.0);
}

// ------------------------------------------------------------------------------------------------
// FCC six-direction box spline (box_six.rs): U = 2u, f = ⌊U⌋, t = U − f; an odd corner moves to
// f + (1,0,0) with x flipped; at most one reflection about the corner (1,1,0), (1,0,1) or
// (0,1,1); then cell A (t_x + t_y + t_z ≤ 1) or C, one table piece over 19 coefficients
// (`flt_fcc_six_piece`, generated). ∂f/∂u_i = 2 s_i ∂f/∂t_i.
// ------------------------------------------------------------------------------------------------
fn fcc_six_direction_box_spline(base: u32, u: vec3<f32>) -> vec4<f32> {
    let uu = u * 2.0;
    let fl = floor(uu);
    var t = uu - fl;
    var b = flt_int3(fl);
    var s = vec3<i32>(1);
    if (((b.x + b.y + b.z) & 1) != 0) {
        b.x += 1;
        s.x = -1;
        t.x = 1.0 - t.x;
    }
    let c1 = t.x + t.y - t.z > 1.0;
    let c2 = !c1 && (t.x - t.y + t.z > 1.0);
    let c3 = !c1 && !c2 && (t.y + t.z - t.x > 1.0);
    if (c1 || c2) { b.x += s.x; s.x = -s.x; t.x = 1.0 - t.x; }
    if (c1 || c3) { b.y += s.y; s.y = -s.y; t.y = 1.0 - t.y; }
    if (c2 || c3) { b.z += s.z; s.z = -s.z; t.z = 1.0 - t.z; }
    let in_a = t.x + t.y + t.z <= 1.0;
    let r = flt_fcc_six_piece(base, b, s, t, in_a);
    return vec4<f32>(r.x, r.yzw * vec3<f32>(s) * 2.0);
}

// ------------------------------------------------------------------------------------------------
// FCC nearest (nearest.rs; RECONSTRUCTION.md §4): Conway–Sloane rule for D₃ in half-units
// U = 2u: r = round(U); if r_x + r_y + r_z is odd, move the coordinate with the largest
// |U_k − r_k| (first axis on ties: x, then y, then z) one step towards U_k (−1 when the error is
// exactly 0, as the Rust's `e > 0 ? +1 : −1`). Voronoi cell: the rhombic dodecahedron.
// The coset follows from the parity pattern (§1.1): (e,e,e)→0, (e,o,o)→1, (o,e,o)→2,
// (o,o,e)→3, i.e. 2·(r_x mod 2) + (r_y mod 2); the coset index is ⌊r/2⌋ per axis.
// Parities and halves are taken in float (exact for integral floats, any magnitude), so the
// coset is the Rust one even for points far outside the volume.
// ------------------------------------------------------------------------------------------------
fn fcc_nearest(base: u32, u: vec3<f32>) -> vec4<f32> {
    let uu = u * 2.0;
    var r = flt_round3(uu);
    let sum = r.x + r.y + r.z;
    // sum.rem_euclid(2.0) == 1.0
    if (sum - 2.0 * floor(sum * 0.5) == 1.0) {
        let e = uu - r;
        let a = abs(e);
        var k = 2u;
        if (a.x >= a.y && a.x >= a.z) {
            k = 0u;
        } else if (a.y >= a.z) {
            k = 1u;
        }
        r[k] += select(-1.0, 1.0, e[k] > 0.0);
    }
    let idx = floor(r * 0.5);
    let par = r - 2.0 * idx; // 0 or 1 per axis
    let c = u32(par.x) * 2u + u32(par.y);
    return vec4<f32>(flt_at3(base, c, flt_int3(idx)), 0.0, 0.0, 0.0);
}

// ------------------------------------------------------------------------------------------------
// FCC DC-spline (dc_spline.rs `FccDcSpline`; RECONSTRUCTION.md §2.3), 16 distinct samples.
// In half-units, the octant from the nearest coset-0 point v₀ = 2·round(u) has corners
// P = v₀ + s ⊙ q, q ∈ {0,1}³ (corner index x + 2y + 4z). Even-sum q are FCC samples
// ((0,0,0)→coset 0, (0,1,1)→1, (1,0,1)→2, (1,1,0)→3); odd-sum q are the octahedral holes, each
// the mean of its 6 axis neighbours at distance h/2, summed pairwise as in the Rust:
//   H(P) = ((F(P+e_x) + F(P−e_x)) + (F(P+e_y) + F(P−e_y)) + (F(P+e_z) + F(P−e_z))) · (1/6)
// then trilinear in t = 2|u − round(u)|; ∂f/∂u_k = s_k · 2 · ∂f/∂t_k.
// A half-unit FCC point P (even coordinate sum) is coset 2·(P_x mod 2) + (P_y mod 2), index
// ⌊P/2⌋ (grid.rs `at_half_units` / lattice.rs `fcc_coset_of`).
// ------------------------------------------------------------------------------------------------
fn flt_fcc_half(base: u32, p: vec3<i32>) -> f32 {
    let c = u32(p.x & 1) * 2u + u32(p.y & 1);
    return at(base, c, p.x >> 1u, p.y >> 1u, p.z >> 1u);
}

fn flt_fcc_hole(base: u32, p: vec3<i32>) -> f32 {
    let ex = vec3<i32>(1, 0, 0);
    let ey = vec3<i32>(0, 1, 0);
    let ez = vec3<i32>(0, 0, 1);
    return ((flt_fcc_half(base, p + ex) + flt_fcc_half(base, p - ex))
        + (flt_fcc_half(base, p + ey) + flt_fcc_half(base, p - ey))
        + (flt_fcc_half(base, p + ez) + flt_fcc_half(base, p - ez))) * (1.0 / 6.0);
}

fn fcc_dc_spline(base: u32, u: vec3<f32>) -> vec4<f32> {
    let o = flt_octant(u);
    let v0 = flt_int3(o.v0) * 2;
    let s = vec3<i32>(o.s);
    let sx = vec3<i32>(s.x, 0, 0);
    let sy = vec3<i32>(0, s.y, 0);
    let sz = vec3<i32>(0, 0, s.z);
    // corners c[x + 2y + 4z]: q = 000, 100, 010, 110, 001, 101, 011, 111
    let c = array<f32, 8>(
        flt_fcc_half(base, v0),                 // 000: coset 0
        flt_fcc_hole(base, v0 + sx),            // 100: hole
        flt_fcc_hole(base, v0 + sy),            // 010: hole
        flt_fcc_half(base, v0 + sx + sy),       // 110: coset 3
        flt_fcc_hole(base, v0 + sz),            // 001: hole
        flt_fcc_half(base, v0 + sx + sz),       // 101: coset 2
        flt_fcc_half(base, v0 + sy + sz),       // 011: coset 1
        flt_fcc_hole(base, v0 + sx + sy + sz),  // 111: hole
    );
    let r = flt_trilinear_corners(c, o.t);
    return vec4<f32>(r.x, r.yzw * o.s * 2.0);
}
