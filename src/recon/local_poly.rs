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
//! The packet kernels ([`coefficients8`], [`eval8`]) unroll both sums at compile time
//! ([`unroll`]), so each term is one fused multiply-add whose indices, exponents and coefficient
//! are constants: no table is read while a packet is evaluated (1.4× faster for the quintic,
//! 1.75× for the six-direction spline than the table loop they replace; BENCHMARKS.md §9).
//! The scalar reference ([`weights`]) evaluates the `W_j` themselves in `f64`, the textbook order,
//! so the two agree to rounding, not bit for bit.

use std::ops::Mul;

use super::simd::F8;

/// Expands `$body` once for every `const $i: usize` in `0..1000` (or `0..100`), three (two)
/// nested decimal digits: the table-driven sums below, unrolled at compile time. A body guards
/// `$i` against its table's length with a constant condition, so the expansions past it are
/// removed as dead code.
macro_rules! unroll {
    ($i:ident in 0..1000 => $body:block) => {
        $crate::recon::local_poly::unroll!(@h $i $body [0 1 2 3 4 5 6 7 8 9])
    };
    ($i:ident in 0..100 => $body:block) => {
        $crate::recon::local_poly::unroll!(@t $i $body 0 [0 1 2 3 4 5 6 7 8 9])
    };
    (@h $i:ident $body:block [$($h:literal)*]) => {
        $( $crate::recon::local_poly::unroll!(@t $i $body $h [0 1 2 3 4 5 6 7 8 9]); )*
    };
    (@t $i:ident $body:block $h:literal [$($t:literal)*]) => {
        $( $crate::recon::local_poly::unroll!(@u $i $body $h $t [0 1 2 3 4 5 6 7 8 9]); )*
    };
    (@u $i:ident $body:block $h:literal $t:literal [$($u:literal)*]) => {
        $( { const $i: usize = $h * 100 + $t * 10 + $u; $body } )*
    };
}
pub(crate) use unroll;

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

/// The polynomial coefficients `B_k = Σ_j (C[j][k]/D) F_j` of the piece on packets (sparse
/// sums), unrolled: `terms` must be a constant (a `static` or `const` table), so that after
/// inlining every term is one fused `B_k += c · F_j` with `j`, `k` and `c` known. At most 1000
/// terms.
#[inline(always)]
pub fn coefficients8<const J: usize, const K: usize, const NZ: usize, const K1: usize>(
    terms: &Terms<NZ, K1>,
    f: &[F8; J],
) -> [F8; K] {
    const { assert!(NZ <= 1000) };
    let mut b = [F8::ZERO; K];
    unroll!(I in 0..1000 => {
        if I < NZ {
            let t = terms.terms[I];
            let k = t.k as usize;
            b[k] = f[t.j as usize].mul_add(F8::splat(t.c), b[k]);
        }
    });
    b
}

/// `f = Σ_k B_k t^{e_k}` and, with `GRAD`, `∂f/∂t` (`D1` = degree + 1) on packets, unrolled
/// over the (constant) monomials: every exponent is known, so each monomial is two or three
/// products of the coordinates' powers and one fused multiply-add per output. At most 100
/// monomials.
#[inline(always)]
pub fn eval8<const K: usize, const D1: usize, const GRAD: bool>(
    b: &[F8; K],
    exps: &[[u8; 3]; K],
    t: [F8; 3],
) -> (F8, [F8; 3]) {
    const { assert!(K <= 100) };
    let p = powers::<F8, D1>(t, F8::ONE);
    let mut f = F8::ZERO;
    let mut g = [F8::ZERO; 3];
    unroll!(I in 0..100 => {
        if I < K {
            let [a, bb, c] = exps[I].map(usize::from);
            let m12 = p[0][a] * p[1][bb];
            f = (m12 * p[2][c]).mul_add(b[I], f);
            if GRAD {
                if a > 0 {
                    let m = F8::splat(a as f32) * (p[0][a - 1] * p[1][bb] * p[2][c]);
                    g[0] = m.mul_add(b[I], g[0]);
                }
                if bb > 0 {
                    let m = F8::splat(bb as f32) * (p[0][a] * p[1][bb - 1] * p[2][c]);
                    g[1] = m.mul_add(b[I], g[1]);
                }
                if c > 0 {
                    let m = F8::splat(c as f32) * (m12 * p[2][c - 1]);
                    g[2] = m.mul_add(b[I], g[2]);
                }
            }
        }
    });
    (f, g)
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
