#!/usr/bin/env python3
"""The fast paths of the BCC quintic and FCC six-direction box splines (reduction + table), in
numpy, read from the generated Rust tables, and their checks against the exact oracle.

    python3 tools/boxspline/fast.py [--tables DIR] [--points 1000]

The fast paths are written exactly as the Rust code should be (see the module docs of
src/recon/tables/{bcc_quintic,fcc_six}.rs); `fcc_fast_sorted` is the alternative reduction
with a sort (the brief's), which uses the same tables.

Checks: weights and reconstructions of random data against oracle.py at random points
(<= 1e-10), on cell boundaries (ties, lattice points, knot planes), partition of unity,
polynomial reproduction (what holds: degree <= 1 exactly; degree 2 up to the constant
(1/2) sum_ij mu_ij d_ij p with mu = (2/3) I (BCC quintic) or (1/3) I (FCC) half-units^2; BCC
degree 3 up to the same second-moment term), the 48 signed permutations and lattice
translations, and the error of f32 evaluation.
"""

from __future__ import annotations

import argparse
import itertools
import os
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the repository
sys.path.insert(0, HERE)
import oracle  # noqa: E402

TABLES = os.path.normpath(os.path.join(HERE, "..", "..", "src", "recon", "tables"))

G_ROWS = np.array([[1, 1, -1], [1, -1, 1], [-1, 1, 1]])  # g_a, g_b, g_c


def read_rust_const(text, name):
    """The numbers of `pub const NAME: <type> = <value>;` (comments stripped), shaped by the
    array type (`[[f64; M]; N]` -> (N, M)) or a scalar."""
    m = re.search(r"pub const " + name + r"\s*:\s*([^=]+)=(.*?);\s*$", text, re.S | re.M)
    if not m:
        raise KeyError(name)
    ty, val = m.group(1), m.group(2)
    val = re.sub(r"//[^\n]*", "", val)
    nums = [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?(?:[eE]-?\d+)?", val)]
    dims = [int(d) for d in re.findall(r";\s*(\d+)\s*\]", ty)]
    if not dims:
        return nums[0]
    shape = tuple(reversed(dims))
    return np.array(nums).reshape(shape)


def load_tables(folder=TABLES):
    with open(os.path.join(folder, "bcc_quintic.rs"), encoding="utf-8") as f:
        t = f.read()
    bcc = {k: read_rust_const(t, k) for k in ("DENOM", "EXPONENTS", "OFFSETS", "COEFFS")}
    with open(os.path.join(folder, "fcc_six.rs"), encoding="utf-8") as f:
        t = f.read()
    fcc = {k: read_rust_const(t, k) for k in ("DENOM", "A_END", "BOTH_END", "EXPONENTS", "OFFSETS", "COEFFS_A", "COEFFS_C")}
    for d in (bcc, fcc):
        d["EXPONENTS"] = d["EXPONENTS"].astype(int)
        d["OFFSETS"] = d["OFFSETS"].astype(int)
    return bcc, fcc


def monomials(t, E, dtype=np.float64):
    t = t.astype(dtype)
    return np.stack([t[:, 0] ** a * t[:, 1] ** b * t[:, 2] ** c for a, b, c in E], axis=1)


# ---------------------------------------------------------------------------------------------
# BCC quintic


def bcc_fast(tab, U, dtype=np.float64):
    """Lattice points (N, 32, 3) and weights (N, 32) at half-unit points U (N, 3)."""
    U = np.asarray(U, dtype=float)
    abc = np.stack([(U[:, 0] + U[:, 1]) / 2, (U[:, 0] + U[:, 2]) / 2, (U[:, 1] + U[:, 2]) / 2], axis=1)
    fl = np.floor(abc)
    t = abc - fl
    p1 = fl.astype(np.int64) @ G_ROWS  # F_a g_a + F_b g_b + F_c g_c
    order = np.argsort(-t, axis=1, kind="stable")  # descending, ties a, b, c
    tau = np.take_along_axis(t, order, axis=1)  # (t_max, t_mid, t_min)
    gens = G_ROWS[order]  # (N, 3, 3): gens[:, i] = g_{pi_i}
    n = tab["OFFSETS"]  # (32, 3)
    pts = p1[:, None, :] + np.einsum("ji,Nik->Njk", n, gens)
    C = tab["COEFFS"].astype(dtype)
    w = (monomials(tau, tab["EXPONENTS"], dtype) @ C.T) / dtype(tab["DENOM"])
    return pts, w.astype(float)


# ---------------------------------------------------------------------------------------------
# FCC six-direction


def _fcc_weights(tab, t, isA, dtype):
    mono = monomials(t, tab["EXPONENTS"], dtype)
    wA = mono @ tab["COEFFS_A"].astype(dtype).T
    wC = mono @ tab["COEFFS_C"].astype(dtype).T
    return (np.where(isA[:, None], wA, wC) / dtype(tab["DENOM"])).astype(float)


def fcc_fast(tab, U, dtype=np.float64):
    """The documented reduction (no sort): parity flip, at most one corner reflection, A or C."""
    U = np.asarray(U, dtype=float)
    f = np.floor(U)
    t = U - f
    base = f.astype(np.int64)
    s = np.ones_like(base)
    odd = (base.sum(axis=1) % 2) == 1
    base[odd, 0] += 1
    s[odd, 0] = -1
    t[odd, 0] = 1 - t[odd, 0]
    tx, ty, tz = t[:, 0].copy(), t[:, 1].copy(), t[:, 2].copy()
    c1 = tx + ty - tz > 1
    c2 = (tx - ty + tz > 1) & ~c1
    c3 = (-tx + ty + tz > 1) & ~c1 & ~c2  # the first that holds (exclusive even after rounding)
    for cond, axes in ((c1, (0, 1)), (c2, (0, 2)), (c3, (1, 2))):
        for a in axes:
            base[cond, a] += s[cond, a]
        for a in axes:
            s[cond, a] = -s[cond, a]
            t[cond, a] = 1 - t[cond, a]
    isA = t.sum(axis=1) <= 1
    pts = base[:, None, :] + s[:, None, :] * tab["OFFSETS"][None, :, :]
    return pts, _fcc_weights(tab, t, isA, dtype), isA


def fcc_fast_sorted(tab, U, dtype=np.float64):
    """The brief's reduction: parity flip, sort t descending (permutation p), reflect about the
    local (1,1,0) if tau1 + tau2 - tau3 > 1 (no re-sort needed), A or C. Lattice point
    base + sum_i sigma_i m_i e_{p_i}."""
    U = np.asarray(U, dtype=float)
    f = np.floor(U)
    t = U - f
    base = f.astype(np.int64)
    s = np.ones_like(base)
    odd = (base.sum(axis=1) % 2) == 1
    base[odd, 0] += 1
    s[odd, 0] = -1
    t[odd, 0] = 1 - t[odd, 0]
    p = np.argsort(-t, axis=1, kind="stable")
    tau = np.take_along_axis(t, p, axis=1)
    sigma = np.take_along_axis(s, p, axis=1)
    refl = tau[:, 0] + tau[:, 1] - tau[:, 2] > 1
    rows = np.nonzero(refl)[0]
    for i in (0, 1):
        base[rows, p[rows, i]] += sigma[rows, i]
        sigma[rows, i] = -sigma[rows, i]
        tau[rows, i] = 1 - tau[rows, i]
    isA = tau.sum(axis=1) <= 1
    frame = np.zeros((U.shape[0], 3, 3), dtype=np.int64)  # frame[N, p_i, i] = sigma_i
    for i in range(3):
        frame[np.arange(U.shape[0]), p[:, i], i] = sigma[:, i]
    pts = base[:, None, :] + np.einsum("Nai,ji->Nja", frame, tab["OFFSETS"])
    return pts, _fcc_weights(tab, tau, isA, dtype), isA


# ---------------------------------------------------------------------------------------------
# checks


def data(k):
    """Deterministic pseudo-random samples at integer points k (..., 3)."""
    k = np.asarray(k, dtype=float)
    v = np.sin(k @ np.array([12.9898, 78.233, 37.719]) + 0.5) * 43758.5453
    return v - np.floor(v)


def oracle_recon(dirs, det, lattice, U, radius, F=data):
    """sum_k F(k) W(U - k) over the lattice points near U, by the oracle."""
    out = np.empty(len(U))
    r = np.arange(-radius, radius + 1)
    box = np.array(list(itertools.product(r, r, r)))
    for i, u in enumerate(U):
        K = np.floor(u).astype(int) + box
        if lattice == "bcc":
            K = K[(K[:, 0] % 2 == K[:, 1] % 2) & (K[:, 1] % 2 == K[:, 2] % 2)]
        else:
            K = K[K.sum(axis=1) % 2 == 0]
        out[i] = np.sum(F(K) * oracle.centred_weight(dirs, det, u - K))
    return out


def recon(pts, w, F=data):
    return np.sum(F(pts) * w, axis=1)


def boundary_points(rng, lattice, n):
    """Points on cell boundaries: lattice points, ties of the fractions, knot planes."""
    pts = []
    for _ in range(n):
        u = rng.uniform(-4, 4, size=3)
        kind = rng.integers(0, 4)
        if kind == 0:
            u = np.round(u)
        elif kind == 1:  # a coordinate on an integer / the fractions tie
            u[rng.integers(0, 3)] = np.round(u[rng.integers(0, 3)])
        elif kind == 2:
            i, j = rng.choice(3, 2, replace=False)
            u[j] = u[i] + rng.integers(-2, 3)
        else:  # a sum plane
            u[2] = rng.integers(-5, 6) - u[0] - u[1] if lattice == "fcc" else u[0] + rng.integers(-2, 3)
        pts.append(u)
    return np.array(pts)


def run(folder, npts, seed=7):
    bcc, fcc = load_tables(folder)
    rng = np.random.default_rng(seed)
    ok = True

    def check(label, err, tol):
        nonlocal ok
        good = err <= tol
        ok &= good
        print(f"{'ok  ' if good else 'FAIL'} {label}: {err:.3e} (tol {tol:g})")

    cases = [
        ("BCC quintic", "bcc", oracle.BCC_QUINTIC, 4, 4, lambda U: bcc_fast(bcc, U)[:2], lambda U, dt: bcc_fast(bcc, U, dt)[1]),
        ("FCC six", "fcc", oracle.FCC_SIX, 2, 3, lambda U: fcc_fast(fcc, U)[:2], lambda U, dt: fcc_fast(fcc, U, dt)[1]),
        ("FCC six (sorted reduction)", "fcc", oracle.FCC_SIX, 2, 3, lambda U: fcc_fast_sorted(fcc, U)[:2], None),
    ]
    for label, lat, dirs, det, radius, fast, fast_dt in cases:
        U = rng.uniform(-6, 6, size=(npts, 3))
        pts, w = fast(U)
        # lattice points really are lattice points, distinct
        if lat == "bcc":
            good = np.all((pts[..., 0] % 2 == pts[..., 1] % 2) & (pts[..., 1] % 2 == pts[..., 2] % 2))
        else:
            good = np.all(pts.sum(axis=2) % 2 == 0)
        distinct = all(len({tuple(p) for p in P}) == P.shape[0] for P in pts[:50])
        check(f"{label}: table points are distinct lattice points", 0.0 if good and distinct else 1.0, 0)
        # weights against the oracle
        wo = oracle.centred_weight(dirs, det, (U[:, None, :] - pts).reshape(-1, 3)).reshape(w.shape)
        check(f"{label}: weights = oracle ({npts} random points)", np.max(np.abs(w - wo)), 1e-10)
        # reconstruction of random data against the oracle over all nearby lattice points
        m = min(npts, 300)
        fo = oracle_recon(dirs, det, lat, U[:m], radius)
        check(f"{label}: reconstruction = oracle sum over all points ({m} points)", np.max(np.abs(recon(pts[:m], w[:m]) - fo)), 1e-10)
        # boundaries
        B = boundary_points(rng, lat, 200)
        pb, wb = fast(B)
        fo = oracle_recon(dirs, det, lat, B, radius)
        check(f"{label}: on cell boundaries (200 points) = oracle", np.max(np.abs(recon(pb, wb) - fo)), 1e-10)
        check(f"{label}: partition of unity", np.max(np.abs(w.sum(axis=1) - 1)), 1e-13)
        # polynomial reproduction
        mu = {"bcc": 2 / 3, "fcc": 1 / 3}[lat]
        polys = [  # (name, degree, p, the predicted error)
            ("1", 0, lambda X: np.ones(X.shape[:-1]), lambda X: 0.0),
            ("x", 1, lambda X: X[..., 0], lambda X: 0.0),
            ("y - 2z", 1, lambda X: X[..., 1] - 2 * X[..., 2], lambda X: 0.0),
            ("x^2", 2, lambda X: X[..., 0] ** 2, lambda X: mu),
            ("xy", 2, lambda X: X[..., 0] * X[..., 1], lambda X: 0.0),
            ("x^2 - 3yz + z^2", 2, lambda X: X[..., 0] ** 2 - 3 * X[..., 1] * X[..., 2] + X[..., 2] ** 2, lambda X: 2 * mu),
            ("x^3", 3, lambda X: X[..., 0] ** 3, lambda X: 3 * mu * X[..., 0]),
            ("xyz", 3, lambda X: X[..., 0] * X[..., 1] * X[..., 2], lambda X: 0.0),
        ]
        for name, deg, p, corr in polys:
            got = recon(pts, w, F=p)
            err = got - p(U)
            errc = err - corr(U)
            if deg <= 1:
                check(f"{label}: reproduces {name} exactly", np.max(np.abs(err)), 1e-10)
            elif deg == 2 or lat == "bcc":
                check(f"{label}: {name} reproduced up to (1/2) mu : Hessian (mu = {mu:.4f} I)", np.max(np.abs(errc)), 1e-9)
            else:
                print(f"info {label}: {name}: error - (1/2) mu : Hessian ranges over [{errc.min():.3e}, {errc.max():.3e}]")
        # symmetry: 48 signed permutations and a lattice translation
        v = np.array([2, 0, 0]) if lat == "bcc" else np.array([1, 1, 0])
        f0 = recon(pts, w)
        err = 0.0
        for A in oracle.signed_permutations():
            Ai = A.T
            p2, w2 = fast(U @ A.T + v)
            f2 = np.sum(data((p2 - v) @ Ai.T) * w2, axis=1)
            err = max(err, np.max(np.abs(f2 - f0)))
        check(f"{label}: f[c(A^-1(k - v))](A U + v) = f[c](U), 48 A", err, 1e-12)
        if fast_dt is not None:
            w32 = fast_dt(U, np.float32)
            print(f"info {label}: f32 evaluation of the table: max weight error {np.max(np.abs(w32 - w)):.2e}, "
                  f"max reconstruction error (data in [0,1)) {np.max(np.abs(recon(pts, w32) - f0)):.2e}")
    # values at lattice points (the splines are not interpolating)
    for label, dirs, det, lat in (("BCC quintic", oracle.BCC_QUINTIC, 4, "bcc"), ("FCC six", oracle.FCC_SIX, 2, "fcc")):
        K = oracle.lattice_points(lat, 3)
        wk = oracle.centred_weight(dirs, det, K.astype(float))
        nz = sorted({(round(float(np.sqrt((k ** 2).sum())) ** 2), round(float(x), 12)) for k, x in zip(K, wk) if x > 1e-15})
        print(f"info {label}: W at lattice points (|k|^2 in half-units, W): {nz}")
    # the two FCC reductions give the same values
    U = rng.uniform(-6, 6, size=(npts, 3))
    f1 = recon(*fcc_fast(fcc, U)[:2])
    f2 = recon(*fcc_fast_sorted(fcc, U)[:2])
    check("FCC: sorted reduction = unsorted reduction", np.max(np.abs(f1 - f2)), 1e-13)
    isA = fcc_fast(fcc, U)[2]
    for label, (pts, w) in (("BCC quintic", bcc_fast(bcc, U)), ("FCC six", fcc_fast(fcc, U)[:2])):
        d = pts - np.floor(U)[:, None, :]
        live = np.abs(w) > 0
        r = np.abs(U[:, None, :] - pts)[live]
        print(f"info {label}: table points - floor(U) per axis in [{d.min()}, {d.max()}] half-units; "
              f"max |U - k|_inf over non-zero weights {r.max():.3f}")
    print(f"info FCC: share of points in cell A {isA.mean():.3f} (volume share 2/3)")
    print("all ok" if ok else "FAILURES")
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tables", default=TABLES, help="folder of bcc_quintic.rs and fcc_six.rs")
    ap.add_argument("--points", type=int, default=1000)
    args = ap.parse_args()
    return 0 if run(args.tables, args.points) else 1


if __name__ == "__main__":
    sys.exit(main())
