//! One polynomial piece of a box-spline reconstruction, evaluated from a table
//! (`recon::tables`): the shared step of the BCC quintic and FCC six-direction fast paths.
//!
//! In a reference cell, the reconstruction is `f(t) = Σ_j F_j W_j(t)` with weights
//! `W_j(t) = Σ_k C[j][k] t^{e_k} / D` (integer numerators `C`, common denominator `D`,
//! monomials `t^{e_k} = t₁^a t₂^b t₃^c`). bravais sums it the other way round:
//!
//! ```text
//! B_k = Σ_j (C[j][k]/D) F_j          (the piece's own polynomial coefficients)
//! f   = Σ_k B_k t^{e_k},   ∂f/∂t_i = Σ_k B_k ∂t^{e_k}/∂t_i
//! ```
//!
//! so the gradient reuses the `B_k`, and only the non-zero `C[j][k]` are summed ([`Terms`]:
//! 626 of the quintic's 1792, 166 of the six-direction spline's 380, compacted at compile time).
//! The scalar reference ([`weights`]) evaluates the `W_j` themselves in `f64`, the textbook order,
//! so the two agree to rounding, not bit for bit.

use std::ops::{Add, Mul};

/// One non-zero table entry: lattice point `j`, monomial `k`, coefficient `c = C[j][k]/D`.
#[derive(Clone, Copy, Debug)]
pub struct Term {
    pub j: u8,
    pub k: u8,
    pub c: f32,
}

/// The non-zero entries of a `J × K` table, grouped by monomial: the terms of `B_k` are
/// `terms[start[k]..start[k + 1]]`.
pub struct Terms<const NZ: usize, const K1: usize> {
    pub terms: [Term; NZ],
    pub start: [usize; K1],
}

/// How many entries of `table` are non-zero.
pub const fn nonzero<const J: usize, const K: usize>(table: &[[f64; K]; J]) -> usize {
    let mut n = 0;
    let mut j = 0;
    while j < J {
        let mut k = 0;
        while k < K {
            if table[j][k] != 0.0 {
                n += 1;
            }
            k += 1;
        }
        j += 1;
    }
    n
}

/// The non-zero entries of `table / denom`, grouped by monomial (`K1 = K + 1`).
pub const fn compact<const J: usize, const K: usize, const NZ: usize, const K1: usize>(
    table: &[[f64; K]; J],
    denom: f64,
) -> Terms<NZ, K1> {
    let mut terms = [Term { j: 0, k: 0, c: 0.0 }; NZ];
    let mut start = [0usize; K1];
    let mut n = 0;
    let mut k = 0;
    while k < K {
        start[k] = n;
        let mut j = 0;
        while j < J {
            if table[j][k] != 0.0 {
                terms[n] = Term {
                    j: j as u8,
                    k: k as u8,
                    c: (table[j][k] / denom) as f32,
                };
                n += 1;
            }
            j += 1;
        }
        k += 1;
    }
    start[K] = n;
    assert!(n == NZ, "NZ must be the number of non-zero entries");
    Terms { terms, start }
}

/// Powers `t⁰ … t^D` of each coordinate.
#[inline(always)]
fn powers<T: Copy + Mul<Output = T>, const D1: usize>(t: [T; 3], one: T) -> [[T; D1]; 3] {
    t.map(|x| {
        let mut p = [one; D1];
        for d in 1..D1 {
            p[d] = p[d - 1] * x;
        }
        p
    })
}

/// `f = Σ_k B_k t^{e_k}` and, with `GRAD`, `∂f/∂t` (`D1` = degree + 1), for scalars or packets.
#[inline(always)]
pub fn eval<T, const K: usize, const D1: usize, const GRAD: bool>(
    b: &[T; K],
    exps: &[[u8; 3]; K],
    t: [T; 3],
    zero: T,
    one: T,
    int: impl Fn(u8) -> T,
) -> (T, [T; 3])
where
    T: Copy + Add<Output = T> + Mul<Output = T>,
{
    let p = powers::<T, D1>(t, one);
    let mut f = zero;
    let mut g = [zero; 3];
    for k in 0..K {
        let [a, bb, c] = exps[k].map(usize::from);
        let m12 = p[0][a] * p[1][bb];
        f = f + b[k] * (m12 * p[2][c]);
        if GRAD {
            if a > 0 {
                g[0] = g[0] + b[k] * (int(a as u8) * (p[0][a - 1] * p[1][bb] * p[2][c]));
            }
            if bb > 0 {
                g[1] = g[1] + b[k] * (int(bb as u8) * (p[0][a] * p[1][bb - 1] * p[2][c]));
            }
            if c > 0 {
                g[2] = g[2] + b[k] * (int(c as u8) * (m12 * p[2][c - 1]));
            }
        }
    }
    (f, g)
}

/// The polynomial coefficients `B_k = Σ_j (C[j][k]/D) F_j` of the piece (sparse sums).
#[inline(always)]
pub fn coefficients<T, const J: usize, const K: usize, const NZ: usize, const K1: usize>(
    terms: &Terms<NZ, K1>,
    f: &[T; J],
    zero: T,
    splat: impl Fn(f32) -> T,
) -> [T; K]
where
    T: Copy + Add<Output = T> + Mul<Output = T>,
{
    std::array::from_fn(|k| {
        let mut s = zero;
        for t in &terms.terms[terms.start[k]..terms.start[k + 1]] {
            s = s + splat(t.c) * f[t.j as usize];
        }
        s
    })
}

/// The scalar reference: every weight `W_j(t)` and its `t`-gradient from the table, in `f64`.
pub fn weights<const J: usize, const K: usize>(
    table: &[[f64; K]; J],
    denom: f64,
    exps: &[[u8; 3]; K],
    t: [f64; 3],
) -> [(f64, [f64; 3]); J] {
    let pw = |x: f64, e: u8| if e == 0 { 1.0 } else { x.powi(e as i32) };
    std::array::from_fn(|j| {
        let mut w = 0.0;
        let mut g = [0.0; 3];
        for (k, e) in exps.iter().enumerate() {
            let c = table[j][k];
            if c == 0.0 {
                continue;
            }
            let m = [pw(t[0], e[0]), pw(t[1], e[1]), pw(t[2], e[2])];
            w += c * m[0] * m[1] * m[2];
            for i in 0..3 {
                if e[i] > 0 {
                    let mut d = e[i] as f64;
                    for (l, ml) in m.iter().enumerate() {
                        d *= if l == i { pw(t[i], e[i] - 1) } else { *ml };
                    }
                    g[i] += c * d;
                }
            }
        }
        (w / denom, g.map(|x| x / denom))
    })
}
