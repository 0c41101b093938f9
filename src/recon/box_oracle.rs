//! Exact evaluation of trivariate box splines: the reference the fast box-spline tables are
//! checked against (`tools/boxspline/`, `src/recon/tables/`).
//!
//! # The box spline
//!
//! For a multiset `Ξ = (ξ₁, …, ξₙ)` of integer directions spanning ℝ³, the box spline `M_Ξ` is
//! the density of `Σ tᵢ ξᵢ` with `tᵢ` independent and uniform on `[0, 1)`; so `∫ M_Ξ = 1`, its
//! support is the zonotope `Ξ·[0,1]ⁿ`, and it is a piecewise polynomial of degree `n − 3`
//! (de Boor, Höllig, Riemenschneider, *Box Splines*, Springer 1993, ch. I). It obeys the
//! directional recursion (ibid., ch. I)
//!
//! ```text
//! M_Ξ(x) = ∫₀¹ M_{Ξ∖ξ}(x − sξ) ds          (Ξ∖ξ still spanning ℝ³)
//! M_B(x) = 1/|det B|  if B⁻¹x ∈ [0,1)³, else 0   (B a basis: the end of the recursion)
//! ```
//!
//! [`box_spline`] follows it to the end: it removes one direction at a time (the rule is
//! [`Plan`]'s) until a basis remains, and integrates every 1-D integral exactly.
//!
//! # Why the quadrature is exact
//!
//! `M_{Ξ∖ξ}` is one polynomial of degree `d = |Ξ∖ξ| − 3` on each region cut out by its knot
//! planes, the planes through sums of subsets of `Ξ∖ξ` spanned by two of its directions
//! (ibid., ch. I). Such a plane is `{y : n·y = n·Σ_{S} ξ'}` with `n` the primitive cross product
//! of two independent directions of `Ξ∖ξ`; its value `n·Σ_S ξ'` lies in `g_n ℤ`,
//! `g_n = gcd_{ξ'∈Ξ∖ξ} |n·ξ'|`. The planes `{n·y ∈ g_n ℤ}` over all such `n` are therefore a
//! superset of the knots. Between two consecutive values of `s` where `x − sξ` crosses one of
//! them, the integrand is a single polynomial of degree `d` in `s`, and Gauss–Legendre with
//! `⌊d/2⌋ + 1` nodes (exact to degree `2⌊d/2⌋ + 1 ≥ d`) integrates it exactly; its nodes are
//! interior, so a jump at a crossing is never read. (A segment lying inside a knot plane, `x` on
//! a plane parallel to `ξ`, reads the half-open convention of `M_B`, which the recursion keeps;
//! the tests check lattice points and knot planes against closed forms.) The interval is also
//! clipped to the zonotope of `Ξ∖ξ` (outside it the integrand is 0), whose facet normals are the
//! same `n`, with bounds `Σ min(0, n·ξ')` and `Σ max(0, n·ξ')`. The result is exact up to
//! floating-point rounding (about 1e-15 here).
//!
//! At the end the indicator of `B·[0,1)³` is read with a tolerance of 1e-12 in the barycentric
//! coordinates (closed at 0, open at 1), so that points on a face keep the half-open convention
//! in spite of rounding.
//!
//! # Reconstruction weights
//!
//! bravais writes lattice points in half-units (`U ∈ ℤ³`: BCC all coordinates of one parity,
//! determinant 4; FCC even coordinate sum, determinant 2). The weight of a filter is the centred
//! box spline scaled by the lattice determinant, [`centred_weight`]:
//! `W(U) = det·M_Ξ(U + Σξ/2)`, so that `Σ_k W(U − k) = 1` over the lattice points `k`.
//!
//! * [`BCC_LINEAR`]: `g_a, g_b, g_c, (1,1,1)`, the linear BCC box spline (Entezari, Dyer, Möller,
//!   IEEE Vis 2004), `box_spline.rs`.
//! * [`BCC_QUINTIC`]: the same twice, degree 5, C², approximation order 4 (Entezari,
//!   Van De Ville, Möller, IEEE TVCG 2008).
//! * [`FCC_SIX`]: `(1,±1,0), (1,0,±1), (0,1,±1)`, degree 3, C¹, order 3 (Kim, Entezari, Peters,
//!   IEEE Vis 2008). Its centre `(2,1,0)` is no lattice point; the centred spline is still
//!   symmetric under all 48 signed permutations (they map the directions to ± themselves).
//!
//! Cost: the quintic near its centre takes about 1.4·10³ evaluations of `M_B` and 0.1–0.4 ms in
//! a release build; FCC-6 a few µs. Reuse a [`Plan`] to save its construction (~10–90 µs).

/// The linear 4-direction BCC box spline: `g_a, g_b, g_c, (1,1,1)`.
pub const BCC_LINEAR: &[[i32; 3]] = &[[1, 1, -1], [1, -1, 1], [-1, 1, 1], [1, 1, 1]];

/// The quintic 8-direction BCC box spline: [`BCC_LINEAR`] twice.
pub const BCC_QUINTIC: &[[i32; 3]] = &[
    [1, 1, -1],
    [1, -1, 1],
    [-1, 1, 1],
    [1, 1, 1],
    [1, 1, -1],
    [1, -1, 1],
    [-1, 1, 1],
    [1, 1, 1],
];

/// The six-direction FCC box spline.
pub const FCC_SIX: &[[i32; 3]] = &[
    [1, 1, 0],
    [1, -1, 0],
    [1, 0, 1],
    [1, 0, -1],
    [0, 1, 1],
    [0, 1, -1],
];

/// Tolerance of the final indicator in barycentric coordinates.
const FACE_TOL: f64 = 1e-12;

/// `M_Ξ(x)`, the box spline of the directions `dirs` (which must span ℝ³), by the exact
/// recursion (see the module documentation).
///
/// # Panics
///
/// If `dirs` does not span ℝ³.
pub fn box_spline(dirs: &[[i32; 3]], x: [f64; 3]) -> f64 {
    Plan::new(dirs).eval(x)
}

/// The reconstruction weight `det·M_Ξ(x + Σξ/2)`: the box spline centred at 0, scaled so that
/// its translates by a lattice of determinant `det` sum to 1.
pub fn centred_weight(dirs: &[[i32; 3]], det: f64, x: [f64; 3]) -> f64 {
    det * Plan::new(dirs).eval_centred(x)
}

fn dot(a: [i64; 3], b: [i64; 3]) -> i64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [i64; 3], b: [i64; 3]) -> [i64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn gcd(a: i64, b: i64) -> i64 {
    let (mut a, mut b) = (a.abs(), b.abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

fn spans(dirs: &[[i64; 3]]) -> bool {
    let n = dirs.len();
    (0..n)
        .any(|i| (i + 1..n).any(|j| (j + 1..n).any(|k| dot(dirs[i], cross(dirs[j], dirs[k])) != 0)))
}

/// Primitive normals (first non-zero component positive, sorted, without repeats) of the
/// planes spanned by two independent directions.
fn normals(dirs: &[[i64; 3]]) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for (i, &a) in dirs.iter().enumerate() {
        for &b in &dirs[i + 1..] {
            let n = cross(a, b);
            if n == [0, 0, 0] {
                continue;
            }
            let g = gcd(gcd(n[0], n[1]), n[2]);
            let mut n = n.map(|v| v / g);
            if n.iter().find(|&&v| v != 0).is_some_and(|&v| v < 0) {
                n = n.map(|v| -v);
            }
            out.push(n);
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// A candidate knot-plane family `{n·y ∈ g ℤ}` of the integrand of one level, with the
/// integrand's support bounds `lo ≤ n·y ≤ hi`.
#[derive(Clone, Debug)]
struct Plane {
    n: [f64; 3],
    g: f64,
    /// `n·ξ` for the removed direction `ξ`.
    nxi: f64,
    lo: f64,
    hi: f64,
}

/// One step: integrate `M_rest(y − sξ)` over `s ∈ [0, 1)`.
#[derive(Clone, Debug)]
struct Level {
    xi: [f64; 3],
    planes: Vec<Plane>,
    /// Gauss–Legendre nodes and weights on `[0, 1]` for the degree of `M_rest`.
    nodes: Vec<(f64, f64)>,
    /// The most crossings one segment can have (the size of this level's scratch).
    max_cuts: usize,
    /// `(|n·ξ|/g)` summed, as a reduced fraction, for the removal rule.
    cost: (i64, i64),
}

impl Level {
    fn new(xi: [i64; 3], rest: &[[i64; 3]]) -> Level {
        let mut planes = Vec::new();
        let (mut num, mut den) = (0i64, 1i64);
        let mut max_cuts = 2;
        for n in normals(rest) {
            let dots: Vec<i64> = rest.iter().map(|&r| dot(n, r)).collect();
            let g = dots.iter().fold(0, |g, &d| gcd(g, d));
            let nxi = dot(n, xi);
            // num/den + |nxi|/g
            num = num * g + nxi.abs() * den;
            den *= g;
            let r = gcd(num, den).max(1);
            (num, den) = (num / r, den / r);
            if nxi != 0 {
                max_cuts += (nxi.abs() / g) as usize + 1;
            }
            planes.push(Plane {
                n: n.map(|v| v as f64),
                g: g as f64,
                nxi: nxi as f64,
                lo: dots.iter().map(|&d| d.min(0)).sum::<i64>() as f64,
                hi: dots.iter().map(|&d| d.max(0)).sum::<i64>() as f64,
            });
        }
        let degree = rest.len() - 3;
        Level {
            xi: xi.map(|v| v as f64),
            planes,
            nodes: gauss_legendre(degree / 2 + 1),
            max_cuts,
            cost: (num, den),
        }
    }
}

/// The chain of removals for a direction multiset and the basis that remains.
///
/// Removal rule (the same in `tools/boxspline/oracle.py`): among the directions whose removal
/// leaves a spanning set, the one whose segment crosses the fewest candidate planes of the rest
/// (`Σ_n |n·ξ|/g_n`), the last such index on ties.
#[derive(Clone, Debug)]
pub struct Plan {
    levels: Vec<Level>,
    /// Rows of `adj(B) = det(B)·B⁻¹`, `B` the remaining basis (as columns).
    adj: [[f64; 3]; 3],
    det: f64,
    centre: [f64; 3],
    scratch: usize,
}

impl Plan {
    /// The plan for `dirs`.
    ///
    /// # Panics
    ///
    /// If `dirs` does not span ℝ³.
    pub fn new(dirs: &[[i32; 3]]) -> Plan {
        let mut cur: Vec<[i64; 3]> = dirs.iter().map(|d| d.map(i64::from)).collect();
        assert!(
            cur.len() >= 3 && spans(&cur),
            "box spline directions must span R^3"
        );
        let mut centre = [0.0; 3];
        for d in dirs {
            for (c, &v) in centre.iter_mut().zip(d) {
                *c += f64::from(v) / 2.0;
            }
        }
        let mut levels = Vec::new();
        while cur.len() > 3 {
            let mut best: Option<(usize, Level)> = None;
            for i in 0..cur.len() {
                let mut rest = cur.clone();
                let xi = rest.remove(i);
                if !spans(&rest) {
                    continue;
                }
                let lev = Level::new(xi, &rest);
                let better = match &best {
                    None => true,
                    Some((_, b)) => {
                        i128::from(lev.cost.0) * i128::from(b.cost.1)
                            <= i128::from(b.cost.0) * i128::from(lev.cost.1)
                    }
                };
                if better {
                    best = Some((i, lev));
                }
            }
            let (i, lev) =
                best.expect("a spanning set of more than 3 directions has a removable one");
            cur.remove(i);
            levels.push(lev);
        }
        let [a, b, c] = [cur[0], cur[1], cur[2]];
        let det = dot(a, cross(b, c));
        let adj = [cross(b, c), cross(c, a), cross(a, b)].map(|r| r.map(|v| v as f64));
        let scratch = levels.iter().map(|l| l.max_cuts).sum();
        Plan {
            levels,
            adj,
            det: det as f64,
            centre,
            scratch,
        }
    }

    /// `M_Ξ(x)`.
    pub fn eval(&self, x: [f64; 3]) -> f64 {
        let mut buf = vec![0.0; self.scratch];
        self.level(0, x, &mut buf)
    }

    /// `M_Ξ(x + Σξ/2)`.
    pub fn eval_centred(&self, x: [f64; 3]) -> f64 {
        self.eval([0, 1, 2].map(|i| x[i] + self.centre[i]))
    }

    fn level(&self, i: usize, y: [f64; 3], buf: &mut [f64]) -> f64 {
        let Some(lev) = self.levels.get(i) else {
            let inside = self.adj.iter().all(|r| {
                let lam = (r[0] * y[0] + r[1] * y[1] + r[2] * y[2]) / self.det;
                (-FACE_TOL..1.0 - FACE_TOL).contains(&lam)
            });
            return if inside { 1.0 / self.det.abs() } else { 0.0 };
        };
        let (cuts, rest) = buf.split_at_mut(lev.max_cuts);
        let (mut slo, mut shi) = (0.0f64, 1.0f64);
        let mut m = 0;
        for p in &lev.planes {
            let ny = p.n[0] * y[0] + p.n[1] * y[1] + p.n[2] * y[2];
            if p.nxi == 0.0 {
                if ny < p.lo || ny > p.hi {
                    return 0.0;
                }
                continue;
            }
            let (a, b) = ((ny - p.hi) / p.nxi, (ny - p.lo) / p.nxi);
            slo = slo.max(a.min(b));
            shi = shi.min(a.max(b));
            // crossings n·(y − sξ) = g·k for s ∈ [0, 1]
            let kmin = (ny.min(ny - p.nxi) / p.g).ceil();
            let kmax = (ny.max(ny - p.nxi) / p.g).floor();
            let mut k = kmin;
            while k <= kmax {
                cuts[m] = (ny - p.g * k) / p.nxi;
                m += 1;
                k += 1.0;
            }
        }
        if shi <= slo {
            return 0.0;
        }
        let mut n = 0;
        for j in 0..m {
            let s = cuts[j];
            if s > slo && s < shi {
                cuts[n] = s;
                n += 1;
            }
        }
        let cuts = &mut cuts[..n];
        cuts.sort_unstable_by(f64::total_cmp);
        let mut total = 0.0;
        let mut a = slo;
        for b in cuts.iter().copied().chain(std::iter::once(shi)) {
            let h = b - a;
            if h > 0.0 {
                let mut acc = 0.0;
                for &(u, w) in &lev.nodes {
                    let s = a + h * u;
                    let z = [0, 1, 2].map(|c| y[c] - s * lev.xi[c]);
                    acc += w * self.level(i + 1, z, rest);
                }
                total += h * acc;
            }
            a = b;
        }
        total
    }
}

/// Gauss–Legendre nodes and weights of `q` points on `[0, 1]` (Newton's method on `P_q`).
fn gauss_legendre(q: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(q);
    for i in 0..q {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (q as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_q(x) and P_q'(x) by the three-term recurrence
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=q {
                let kf = k as f64;
                (p0, p1) = (p1, ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf);
            }
            dp = q as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push(((1.0 - x) / 2.0, w / 2.0));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (SplitMix64) of uniform numbers in `[lo, hi)`.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        }
        fn point(&mut self, r: f64) -> [f64; 3] {
            [(); 3].map(|_| self.next(-r, r))
        }
    }

    /// The cardinal B-spline of order `k` (degree `k − 1`) on `[0, k)`.
    fn bspline(k: i32, x: f64) -> f64 {
        if !(0.0..f64::from(k)).contains(&x) {
            return 0.0;
        }
        let mut s = 0.0;
        let mut binom = 1.0;
        for j in 0..=k {
            s += if j % 2 == 0 { binom } else { -binom } * (x - f64::from(j)).max(0.0).powi(k - 1);
            binom = binom * f64::from(k - j) / f64::from(j + 1);
        }
        s / (1..k).map(f64::from).product::<f64>()
    }

    /// Half-unit lattice points within `r` of 0 in each coordinate.
    fn lattice(bcc: bool, r: i32) -> Vec<[i32; 3]> {
        let mut out = Vec::new();
        for x in -r..=r {
            for y in -r..=r {
                for z in -r..=r {
                    let keep = if bcc {
                        (x - y) % 2 == 0 && (y - z) % 2 == 0
                    } else {
                        (x + y + z) % 2 == 0
                    };
                    if keep {
                        out.push([x, y, z]);
                    }
                }
            }
        }
        out
    }

    fn sub(u: [f64; 3], k: [i32; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| u[i] - f64::from(k[i]))
    }

    /// The 48 signed permutations, as `x ↦ (s₀x[p₀], s₁x[p₁], s₂x[p₂])`.
    fn signed_permutations() -> Vec<([usize; 3], [f64; 3])> {
        let perms = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut out = Vec::new();
        for p in perms {
            for bits in 0..8 {
                let s = [0, 1, 2].map(|i| if bits >> i & 1 == 1 { -1.0 } else { 1.0 });
                out.push((p, s));
            }
        }
        out
    }

    #[test]
    fn tensor_b_splines() {
        let mut rng = Rng(1);
        for k in [3, 4] {
            let dirs: Vec<[i32; 3]> = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
                .iter()
                .flat_map(|&e| std::iter::repeat_n(e, k as usize))
                .collect();
            let plan = Plan::new(&dirs);
            for _ in 0..50 {
                let x = [(); 3].map(|_| rng.next(-0.5, f64::from(k) + 0.5));
                let want = bspline(k, x[0]) * bspline(k, x[1]) * bspline(k, x[2]);
                let got = plan.eval(x);
                assert!(
                    (got - want).abs() < 1e-13,
                    "order {k} at {x:?}: {got} vs {want}"
                );
            }
        }
    }

    /// bravais' closed form of the linear box spline (`box_spline.rs`) for samples `f`.
    fn bcc_linear_closed_form(f: impl Fn([i32; 3]) -> f64, u: [f64; 3]) -> f64 {
        const GEN: [[i32; 3]; 3] = [[1, 1, -1], [1, -1, 1], [-1, 1, 1]];
        let abc = [
            0.5 * (u[0] + u[1]),
            0.5 * (u[0] + u[2]),
            0.5 * (u[1] + u[2]),
        ];
        let fl = abc.map(f64::floor);
        let t = [0, 1, 2].map(|i| abc[i] - fl[i]);
        let [fa, fb, fc] = fl.map(|v| v as i32);
        let p1 = [fa + fb - fc, fa - fb + fc, -fa + fb + fc];
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| t[j].total_cmp(&t[i]));
        let add = |a: [i32; 3], g: [i32; 3]| [a[0] + g[0], a[1] + g[1], a[2] + g[2]];
        let p3 = add(p1, GEN[order[0]]);
        let p4 = add(p3, GEN[order[1]]);
        let p2 = add(p1, [1, 1, 1]);
        let (tmax, tmid, tmin) = (t[order[0]], t[order[1]], t[order[2]]);
        (1.0 - tmax) * f(p1) + (tmax - tmid) * f(p3) + (tmid - tmin) * f(p4) + tmin * f(p2)
    }

    #[test]
    fn bcc_linear_matches_the_closed_form() {
        let mut rng = Rng(2);
        let plan = Plan::new(BCC_LINEAR);
        let mut points: Vec<[f64; 3]> = (0..100).map(|_| rng.point(3.0)).collect();
        // lattice points and knot planes
        points.extend([
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0],
            [2.0, 0.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.25, 0.25, 0.75],
            [1.0, 0.0, 0.3],
        ]);
        for u in points {
            for k in lattice(true, 4) {
                let cf = bcc_linear_closed_form(|p| f64::from(u8::from(p == k)), u);
                let w = 4.0 * plan.eval_centred(sub(u, k));
                assert!((cf - w).abs() < 1e-13, "at {u:?}, point {k:?}: {w} vs {cf}");
            }
        }
    }

    #[test]
    fn partition_of_unity_and_integral() {
        let mut rng = Rng(3);
        for (dirs, det, bcc) in [
            (BCC_LINEAR, 4.0, true),
            (BCC_QUINTIC, 4.0, true),
            (FCC_SIX, 2.0, false),
        ] {
            let plan = Plan::new(dirs);
            let lat = lattice(bcc, 5);
            for _ in 0..5 {
                let u = rng.point(1.0);
                let s: f64 = lat
                    .iter()
                    .map(|&k| det * plan.eval_centred(sub(u, k)))
                    .sum();
                assert!((s - 1.0).abs() < 1e-13, "{dirs:?} at {u:?}: {s}");
                // the integral: the ℤ³-periodisation of a box spline with integer directions
                // is constant, equal to ∫M
                let per: f64 = (-5..=5)
                    .flat_map(|x| (-5..=5).flat_map(move |y| (-5..=5).map(move |z| [x, y, z])))
                    .map(|k| plan.eval_centred(sub(u, k)))
                    .sum();
                assert!((per - 1.0).abs() < 1e-13, "{dirs:?}: ∫M = {per}");
            }
        }
    }

    #[test]
    fn symmetric_under_signed_permutations() {
        let mut rng = Rng(4);
        for dirs in [BCC_LINEAR, BCC_QUINTIC, FCC_SIX] {
            let plan = Plan::new(dirs);
            for _ in 0..3 {
                let x = rng.point(2.5);
                let w0 = plan.eval_centred(x);
                for (p, s) in signed_permutations() {
                    let y = [0, 1, 2].map(|i| s[i] * x[p[i]]);
                    let w = plan.eval_centred(y);
                    assert!(
                        (w - w0).abs() < 1e-14,
                        "{dirs:?} at {x:?} -> {y:?}: {w} vs {w0}"
                    );
                }
            }
        }
    }

    #[test]
    fn values_at_lattice_points() {
        // BCC quintic: 2/5 at 0, 1/20 at the 8 nearest, 1/30 at the 6 next; FCC: 1/2, 1/24
        for (dirs, det, bcc, want) in [
            (
                BCC_QUINTIC,
                4.0,
                true,
                [(0, 0.4), (3, 0.05), (4, 1.0 / 30.0)].as_slice(),
            ),
            (FCC_SIX, 2.0, false, [(0, 0.5), (2, 1.0 / 24.0)].as_slice()),
        ] {
            for k in lattice(bcc, 3) {
                let r2 = k[0] * k[0] + k[1] * k[1] + k[2] * k[2];
                let w = centred_weight(dirs, det, k.map(f64::from));
                let expect = want.iter().find(|e| e.0 == r2).map_or(0.0, |e| e.1);
                assert!((w - expect).abs() < 1e-14, "{k:?}: {w} vs {expect}");
            }
        }
    }

    #[test]
    fn gauss_legendre_is_exact() {
        for q in 1..8 {
            let nw = gauss_legendre(q);
            for deg in 0..2 * q {
                let s: f64 = nw.iter().map(|&(x, w)| w * x.powi(deg as i32)).sum();
                assert!(
                    (s - 1.0 / (deg as f64 + 1.0)).abs() < 1e-15,
                    "q {q}, degree {deg}"
                );
            }
        }
    }

    #[test]
    #[should_panic(expected = "span")]
    fn refuses_planar_directions() {
        box_spline(&[[1, 0, 0], [0, 1, 0], [1, 1, 0]], [0.5, 0.5, 0.0]);
    }
}
