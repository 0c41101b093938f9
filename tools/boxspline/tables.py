#!/usr/bin/env python3
"""Piecewise-polynomial tables of the BCC quintic and FCC six-direction box splines.

Writes src/recon/tables/bcc_quintic.rs and src/recon/tables/fcc_six.rs (deterministic output).

    python3 tools/boxspline/tables.py            # fit, check, write
    python3 tools/boxspline/tables.py --check    # fit, check, compare with the files on disk
    python3 tools/boxspline/tables.py --exact 2  # also 2 exact (Fraction) spot checks per cell

Method. In each cell every weight W_j is one polynomial (the cell lies inside one piece of the
knot arrangement of every translate), of degree 5 (BCC) or 3 (FCC). It is fitted by least
squares to f64 oracle values at the degree-(deg + 7) domain points of the cell shrunk by 2 %
towards its centroid (well-conditioned, cond ~ 3e5), the coefficients are rounded to the
rationals with the least common denominator D (D = 60 for BCC, 24 for FCC; rounding residuals
below 1e-9 are required), and then checked:
  * exactly, as polynomial identities in integers: sum_j W_j = 1 and sum_j k_j W_j = x (linear
    reproduction; k_j the lattice offsets, x the local coordinate);
  * against the f64 oracle at 2000 random points of the cell: <= 1e-12 (observed ~5e-15);
  * optionally (--exact N) against the exact Fraction oracle at N random rational points: equal.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import sys
from fractions import Fraction

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the repository
sys.path.insert(0, HERE)
import oracle  # noqa: E402

REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
OUT_DIR = os.path.join(REPO, "src", "recon", "tables")

# columns g_a, g_b, g_c: U = G t
G_BCC = np.array([[1, 1, -1], [1, -1, 1], [-1, 1, 1]]).T


def exponents(deg):
    """Monomial order: by total degree, then lexicographic with t1 > t2 > t3 (graded lex):
    1, t1, t2, t3, t1^2, t1 t2, t1 t3, t2^2, t2 t3, t3^2, t1^3, ..."""
    return [(a, b, d - a - b) for d in range(deg + 1) for a in range(d, -1, -1) for b in range(d - a, -1, -1)]


def monomials(P, E):
    P = np.asarray(P, dtype=float)
    return np.stack([P[:, 0] ** a * P[:, 1] ** b * P[:, 2] ** c for a, b, c in E], axis=1)


def domain_points(V, deg, shrink):
    V = np.asarray(V, dtype=float)
    c = V.mean(axis=0)
    Vs = c + shrink * (V - c)
    pts = [np.array(al) @ Vs / deg for al in itertools.product(range(deg + 1), repeat=4) if sum(al) == deg]
    return np.array(pts)


def random_in_tetra(rng, V, n):
    V = np.asarray(V, dtype=float)
    b = rng.dirichlet(np.ones(4), size=n)
    return b @ V


class Cell:
    def __init__(self, name, vertices, weight):
        self.name = name
        self.V = np.array(vertices, dtype=float)
        self.weight = weight  # weight(P (N,3) local coords, offset (3,)) -> W values


def bcc_weight(P, n):
    return oracle.centred_weight(oracle.BCC_QUINTIC, 4, (P - np.asarray(n)) @ G_BCC.T)


def fcc_weight(P, m):
    return oracle.centred_weight(oracle.FCC_SIX, 2, P - np.asarray(m))


BCC_T = Cell("T", [(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1)], bcc_weight)
FCC_A = Cell("A", [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)], fcc_weight)
FCC_C = Cell("C", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)], fcc_weight)


def contributing(cell, candidates, rng):
    P = random_in_tetra(rng, cell.V, 64)
    out = []
    for k in candidates:
        if np.max(np.abs(cell.weight(P, k))) > 1e-13:
            out.append(tuple(int(v) for v in k))
    return out


def fit(cell, offsets, deg):
    """Integer numerators N (len(offsets) x nmono) and the common denominator D."""
    E = exponents(deg)
    P = domain_points(cell.V, deg + 7, 0.98)
    A = monomials(P, E)
    C = np.array([np.linalg.lstsq(A, cell.weight(P, k), rcond=None)[0] for k in offsets])
    D = 1
    for c in C.ravel():
        D = math.lcm(D, Fraction(float(c)).limit_denominator(10**5).denominator)
    N = np.round(C * D)
    resid = np.max(np.abs(C * D - N))
    assert resid < 1e-9 * D, f"cell {cell.name}: coefficients are not rationals of denominator {D} ({resid})"
    return [[int(v) for v in row] for row in N], D


def poly_eval(N, D, E, P):
    return monomials(P, E) @ np.array(N, dtype=float).T / D  # (npts, noffsets)


def check_identities(label, offsets, N, D, E):
    """sum_j N_j = D (constant), sum_j k_j N_j = D x (linear reproduction), exactly."""
    nm = len(E)
    total = [sum(row[i] for row in N) for i in range(nm)]
    assert total == [D] + [0] * (nm - 1), f"{label}: partition of unity fails"
    for axis in range(3):
        lin = [sum(k[axis] * row[i] for k, row in zip(offsets, N)) for i in range(nm)]
        want = [0] * nm
        want[E.index(tuple(int(a == axis) for a in range(3)))] = D
        assert lin == want, f"{label}: linear reproduction fails on axis {axis}"


def check_oracle(cell, offsets, N, D, E, rng, npts=2000):
    P = random_in_tetra(rng, cell.V, npts)
    got = poly_eval(N, D, E, P)
    err = 0.0
    for j, k in enumerate(offsets):
        err = max(err, float(np.max(np.abs(got[:, j] - cell.weight(P, k)))))
    return err


def exact_spot_checks(kind, cell, offsets, N, D, E, rng, count):
    """Random rational points of the cell (denominator 97): each offset's polynomial, in exact
    rationals, equals the Fraction oracle."""
    for _ in range(count):
        b = rng.integers(1, 30, size=4)
        lam = [Fraction(int(v), int(b.sum())) for v in b]
        x = [sum(lam[i] * Fraction(int(cell.V[i][a])) for i in range(4)) for a in range(3)]
        for k, row in zip(offsets, N):
            poly = sum(Fraction(c, D) * x[0] ** e[0] * x[1] ** e[1] * x[2] ** e[2] for c, e in zip(row, E))
            if kind == "bcc":
                u = [sum(int(G_BCC[a][i]) * (x[i] - k[i]) for i in range(3)) for a in range(3)]
                ex = oracle.centred_weight_exact(oracle.BCC_QUINTIC, 4, u)
            else:
                ex = oracle.centred_weight_exact(oracle.FCC_SIX, 2, [x[i] - k[i] for i in range(3)])
            assert ex == poly, f"exact check failed at {x}, offset {k}: {ex} != {poly}"
        print(f"  exact check at {tuple(str(v) for v in x)}: {len(offsets)} offsets equal")


# ---------------------------------------------------------------------------------------------
# Rust output


def rust_row(row, E):
    """One offset's numerators, one line per total degree."""
    lines, i = [], 0
    for d in range(max(e[0] + e[1] + e[2] for e in E) + 1):
        cnt = sum(1 for e in E if sum(e) == d)
        lines.append("        " + " ".join(f"{float(v):.1f}," for v in row[i : i + cnt]))
        i += cnt
    return "    [\n" + "\n".join(lines) + "\n    ],"


def rust_table(name, doc, N, E):
    body = "\n".join(rust_row(row, E) for row in N)
    return f"{doc}#[rustfmt::skip]\npub const {name}: [[f64; {len(E)}]; {len(N)}] = [\n{body}\n];\n"


def rust_offsets(name, doc, offsets, comments=None):
    lines = []
    for j, k in enumerate(offsets):
        c = f" // {comments[j]}" if comments else ""
        lines.append(f"    [{k[0]}, {k[1]}, {k[2]}],{c}")
    body = "\n".join(lines)
    return f"{doc}#[rustfmt::skip]\npub const {name}: [[i32; 3]; {len(offsets)}] = [\n{body}\n];\n"


def rust_exponents(E):
    body = "\n".join(
        "    " + " ".join(f"[{a}, {b}, {c}]," for a, b, c in E if a + b + c == d)
        for d in range(max(sum(e) for e in E) + 1)
    )
    return (
        "/// Exponents `[a, b, c]` of the monomial `t1^a t2^b t3^c` of each coefficient column: by\n"
        "/// total degree, then lexicographic with `t1 > t2 > t3` (one line per degree).\n"
        f"#[rustfmt::skip]\npub const EXPONENTS: [[u8; 3]; {len(E)}] = [\n{body}\n];\n"
    )


BCC_HEADER = """\
//! BCC quintic box spline: the piecewise-polynomial table of the fast path.
//!
//! Generated by `tools/boxspline/tables.py`; do not edit (rerun it). Checked there against the
//! exact recursion (`tools/boxspline/oracle.py`, `src/recon/box_oracle.rs`).
//!
//! The spline: the 8 directions `g_a, g_b, g_c, (1,1,1)` twice (degree 5, C², approximation order
//! 4; Entezari, Van De Ville, Möller, IEEE TVCG 2008), centred (`c = (2,2,2)`), weight
//! `W(U) = 4·M(U + c)` in half-units (`Σ_k W(U − k) = 1` over BCC points `k`).
//!
//! Cell: `U = P₁ + t₁·g_{π1} + t₂·g_{π2} + t₃·g_{π3}` with `P₁`, the fractions and the sort
//! permutation `π` exactly as the linear box spline finds them (`box_spline.rs`:
//! `a = (U_x+U_y)/2`, `b = (U_x+U_z)/2`, `c = (U_y+U_z)/2`, `P₁ = ⌊a⌋g_a + ⌊b⌋g_b + ⌊c⌋g_c`,
//! `(t₁, t₂, t₃) = (t_max, t_mid, t_min)`, `g_{π1} = g_max`, …), so `1 > t₁ ≥ t₂ ≥ t₃ ≥ 0`: the
//! Kuhn tetrahedron `T`, one polynomial piece of every weight (the knot planes are `t_i ∈ ℤ`,
//! `t_i − t_j ∈ ℤ`). Permuting the generators is an axis permutation (`g_a ↔ g_b` is `y ↔ z`,
//! …), a symmetry of `M(· + c)`, so one table serves all six orders.
//!
//! Reconstruction:
//!
//! ```text
//! f(U) = Σ_j F(P₁ + n₁·g_{π1} + n₂·g_{π2} + n₃·g_{π3}) · W_j(t),   (n₁, n₂, n₃) = OFFSETS[j]
//! W_j(t) = (Σ_k COEFFS[j][k] · t₁^a t₂^b t₃^c) / DENOM,             [a, b, c] = EXPONENTS[k]
//! ```
//!
//! `OFFSETS` are generator coordinates (the lattice offset is `G·n`, `G = [g_a g_b g_c]` for the
//! identity order); `COEFFS` are the exact integer numerators of rational coefficients with the
//! common denominator `DENOM` (every coefficient is `COEFFS/DENOM` exactly). The table is exact:
//! `Σ_j W_j ≡ 1` and `Σ_j n_j W_j ≡ t` hold as integer polynomial identities.
"""

FCC_HEADER = """\
//! FCC six-direction box spline: the piecewise-polynomial tables of the fast path.
//!
//! Generated by `tools/boxspline/tables.py`; do not edit (rerun it). Checked there against the
//! exact recursion (`tools/boxspline/oracle.py`, `src/recon/box_oracle.rs`).
//!
//! The spline: the 6 directions `(1,±1,0), (1,0,±1), (0,1,±1)` (degree 3, C¹, approximation
//! order 3; Kim, Entezari, Peters, IEEE Vis 2008), centred at `c = (2,1,0)` (not a lattice
//! point; `M(· + c)` is still symmetric under all 48 signed permutations), weight
//! `W(U) = 2·M(U + c)` in half-units (`Σ_k W(U − k) = 1` over `k ∈ ℤ³` with even sum). Knot
//! planes: `x, y, z ∈ ℤ` and `±x ± y ± z` odd — octants of the octahedra around lattice points
//! and regular tetrahedra.
//!
//! Reduction (all integer work exact; `s ∈ {±1}³` is a sign per axis):
//!
//! ```text
//! f = ⌊U⌋, t = U − f, base = f, s = (1, 1, 1)
//! if f_x + f_y + f_z is odd: base = f + (1,0,0), s_x = −1, t_x = 1 − t_x
//! (now U = base + s⊙t, t ∈ [0,1]³, base a lattice point)
//! at most one of these holds (exactly; take the first in this order so that rounding cannot
//! select two); if one does, reflect about that corner lattice point:
//!   t_x + t_y − t_z > 1:  base += s⊙(1,1,0), s_x, s_y negated, t_x, t_y = 1 − t_x, 1 − t_y
//!   t_x − t_y + t_z > 1:  base += s⊙(1,0,1), s_x, s_z negated, t_x, t_z = 1 − t_x, 1 − t_z
//!  −t_x + t_y + t_z > 1:  base += s⊙(0,1,1), s_y, s_z negated, t_y, t_z = 1 − t_y, 1 − t_z
//! (the conditions are tested on the same t, before the reflection; `base += s⊙corner` uses
//! `s` before its negation)
//! cell A if t_x + t_y + t_z ≤ 1, else cell C
//! f(U) = Σ_j F(base + s⊙OFFSETS[j]) · W_j(t),  W_j = (Σ_k COEFFS_{A|C}[j][k]·t^EXPONENTS[k]) / DENOM
//! ```
//!
//! with `(t1, t2, t3) = (t_x, t_y, t_z)`. Cell A is the whole octant `{t ≥ 0, t1+t2+t3 ≤ 1}`,
//! cell C the whole tetrahedron `conv{(1,0,0), (0,1,0), (0,0,1), (1,1,1)}`; each is one
//! polynomial piece of every weight, so any further symmetry reduction (e.g. sorting `t`
//! descending with a permutation `P`, lattice point `base + s⊙(P·m)`) uses the same tables.
//! Two cells are the minimum: octant and tetrahedron are not congruent (volumes 1/6 and 1/3).
//! On the shared faces both cells' polynomials agree (C¹), so ties may go either way.
//!
//! `OFFSETS` is the union of both cells' 16 contributing points: `[0, 13)` contribute in both,
//! `[13, 16)` only in A, `[16, 19)` only in C (their rows of the other cell are zero). So cell A
//! reads `OFFSETS[0..16]`, cell C `OFFSETS[0..13]` and `OFFSETS[16..19]`. `COEFFS_*` are the exact
//! integer numerators of rational coefficients with the common denominator `DENOM`; `Σ_j W_j ≡ 1`
//! and `Σ_j m_j W_j ≡ t` hold as integer polynomial identities in each cell.
"""


def generate(exact=0, seed=2024):
    rng = np.random.default_rng(seed)
    files = {}

    # ---------------- BCC quintic
    E5 = exponents(5)
    cand = [np.array(n) for n in itertools.product(range(-3, 5), repeat=3)]
    offs = contributing(BCC_T, cand, rng)
    N, D = fit(BCC_T, offs, 5)
    check_identities("bcc T", offs, N, D, E5)
    err = check_oracle(BCC_T, offs, N, D, E5, rng)
    print(f"BCC quintic: {len(offs)} contributing points, denominator {D}, max |fit - oracle| = {err:.2e}")
    assert err <= 1e-12
    if exact:
        exact_spot_checks("bcc", BCC_T, offs, N, D, E5, rng, exact)
    ucoords = [tuple(int(v) for v in G_BCC @ np.array(n)) for n in offs]
    src = BCC_HEADER + "\n"
    src += "/// Common denominator of the coefficients.\npub const DENOM: f64 = %d.0;\n\n" % D
    src += rust_exponents(E5) + "\n"
    src += rust_offsets(
        "OFFSETS",
        "/// Generator coordinates `(n₁, n₂, n₃)` of the contributing lattice points (comment: the\n"
        "/// half-unit offset `G·n` for the identity order, `π = (a, b, c)`).\n",
        offs,
        [f"G·n = ({u[0]}, {u[1]}, {u[2]})" for u in ucoords],
    )
    src += "\n" + rust_table(
        "COEFFS",
        "/// Numerators: `W_j(t) = Σ_k COEFFS[j][k]·t^EXPONENTS[k] / DENOM`.\n",
        N,
        E5,
    )
    files["bcc_quintic.rs"] = src
    bcc = dict(offsets=offs, N=N, D=D, E=E5)

    # ---------------- FCC six-direction
    E3 = exponents(3)
    lat = oracle.lattice_points("fcc", 4)
    offA = contributing(FCC_A, lat, rng)
    offC = contributing(FCC_C, lat, rng)
    both = sorted(set(offA) & set(offC))
    onlyA = sorted(set(offA) - set(offC))
    onlyC = sorted(set(offC) - set(offA))
    offs = both + onlyA + onlyC
    assert len(both) == 13 and len(onlyA) == 3 and len(onlyC) == 3, (len(both), len(onlyA), len(onlyC))
    NA, DA = fit(FCC_A, offA, 3)
    NC, DC = fit(FCC_C, offC, 3)
    D = math.lcm(DA, DC)
    NA = [[v * (D // DA) for v in r] for r in NA]
    NC = [[v * (D // DC) for v in r] for r in NC]
    for cell, o, n in ((FCC_A, offA, NA), (FCC_C, offC, NC)):
        check_identities(f"fcc {cell.name}", o, n, D, E3)
        err = check_oracle(cell, o, n, D, E3, rng)
        print(f"FCC six, cell {cell.name}: {len(o)} contributing points, denominator {D}, max |fit - oracle| = {err:.2e}")
        assert err <= 1e-12
        if exact:
            exact_spot_checks("fcc", cell, o, n, D, E3, rng, exact)
    zero = [0] * len(E3)
    fullA = [NA[offA.index(k)] if k in offA else zero for k in offs]
    fullC = [NC[offC.index(k)] if k in offC else zero for k in offs]
    groups = ["both"] * len(both) + ["A only"] * len(onlyA) + ["C only"] * len(onlyC)
    src = FCC_HEADER + "\n"
    src += "/// Common denominator of the coefficients (both cells).\npub const DENOM: f64 = %d.0;\n\n" % D
    src += "/// Cell A reads `OFFSETS[..A_END]`.\npub const A_END: usize = 16;\n"
    src += "/// Cell C reads `OFFSETS[..BOTH_END]` and `OFFSETS[A_END..]`.\npub const BOTH_END: usize = 13;\n\n"
    src += rust_exponents(E3) + "\n"
    src += rust_offsets(
        "OFFSETS",
        "/// Local offsets `m` (lattice point `base + s⊙m`) of both cells' contributing points.\n",
        offs,
        groups,
    )
    src += "\n" + rust_table(
        "COEFFS_A",
        "/// Cell A (octant) numerators: `W_j(t) = Σ_k COEFFS_A[j][k]·t^EXPONENTS[k] / DENOM`.\n",
        fullA,
        E3,
    )
    src += "\n" + rust_table(
        "COEFFS_C",
        "/// Cell C (tetrahedron) numerators: `W_j(t) = Σ_k COEFFS_C[j][k]·t^EXPONENTS[k] / DENOM`.\n",
        fullC,
        E3,
    )
    files["fcc_six.rs"] = src
    fcc = dict(offsets=offs, NA=fullA, NC=fullC, D=D, E=E3)
    return files, bcc, fcc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare with the files on disk, write nothing")
    ap.add_argument("--exact", type=int, default=0, metavar="N", help="N exact spot checks per cell (slow)")
    ap.add_argument("--out", default=OUT_DIR, help="output folder (default: src/recon/tables)")
    args = ap.parse_args()
    files, _, _ = generate(exact=args.exact)
    status = 0
    for name, text in files.items():
        path = os.path.join(args.out, name)
        if args.check:
            same = os.path.exists(path) and open(path, encoding="utf-8").read() == text
            print(f"{path}: {'up to date' if same else 'DIFFERS'}")
            status |= not same
        else:
            os.makedirs(args.out, exist_ok=True)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
            print(f"wrote {path}")
    return status


if __name__ == "__main__":
    sys.exit(main())
