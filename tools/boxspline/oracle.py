#!/usr/bin/env python3
"""Exact evaluation of trivariate box splines by the directional recursion.

The box spline M_Xi of a multiset Xi = (xi_1, ..., xi_n) of integer directions spanning R^3 is
the density of sum_i t_i xi_i with t_i ~ U[0, 1) independent, so that its integral is 1
(de Boor, Hoellig, Riemenschneider, "Box Splines", Springer 1993, ch. I). It obeys

    M_Xi(x) = int_0^1 M_{Xi \\ xi}(x - s xi) ds            (Xi \\ xi still spanning R^3)
    M_B(x)  = 1/|det B|  if B^-1 x in [0, 1)^3, else 0      (B a basis: the recursion's end).

M_{Xi \\ xi} is a piecewise polynomial of degree |Xi \\ xi| - 3 whose pieces are cut by knot
planes {y : n.y = n.(sum of a subset of Xi \\ xi)} with n normal to a plane spanned by two of
its directions. Every such value lies in g_n Z, g_n = gcd_{xi'} |n.xi'|, so the planes
{n.y in g_n Z}, n = primitive cross product of two independent directions, are a superset of the
knots (the brief's n.y in Z is a larger superset; g_n Z gives fewer, equally exact pieces). On
each s-interval between consecutive crossings of x - s xi with those planes the integrand is one
polynomial of degree d = |Xi \\ xi| - 3, which Gauss-Legendre with d//2 + 1 nodes integrates
exactly. The s-interval is also clipped to the zonotope (support) of Xi \\ xi, outside of which
the integrand is 0; its facets have the same normals n (bounds sum_xi' min(0, n.xi'),
sum_xi' max(0, n.xi')).

Two evaluators share one plan (the chain of removed directions):
  * box_spline(dirs, x): numpy f64, vectorised over many points; the base indicator uses a 1e-12
    tolerance so that points on a face follow the half-open convention in spite of rounding.
  * box_spline_exact(dirs, x): fractions.Fraction, exact; each piece integrated by the rational
    open Newton-Cotes rule with d + 1 nodes (exact for degree d). Slow (about 12 s for one
    BCC quintic value, 0.1 s for FCC); for spot checks of the tables.

Direction sets and the centred reconstruction weight (the conventions of bravais):
  W(U) = det(lattice) * M_Xi(U + sum(Xi)/2), so that sum over lattice points k of W(U - k) = 1.

Run `python3 oracle.py` for the self-test (tensor B-splines, the BCC linear closed form,
integral 1, 48-fold symmetry, partition of unity, exact vs f64).
"""

from __future__ import annotations

import itertools
import math
import sys
from fractions import Fraction
from functools import lru_cache

import numpy as np

BCC_LINEAR = ((1, 1, -1), (1, -1, 1), (-1, 1, 1), (1, 1, 1))
BCC_QUINTIC = BCC_LINEAR + BCC_LINEAR
FCC_SIX = ((1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1))

# (directions, lattice determinant in half-units)
SETS = {
    "bcc_linear": (BCC_LINEAR, 4),
    "bcc_quintic": (BCC_QUINTIC, 4),
    "fcc_six": (FCC_SIX, 2),
}

FACE_TOL = 1e-12


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def _det3(a, b, c):
    return _dot(a, _cross(b, c))


def _spans(dirs):
    return any(_det3(*t) != 0 for t in itertools.combinations(dirs, 3))


def _normals(dirs):
    """Primitive normals (first non-zero component positive) of the planes spanned by two
    independent directions, sorted, without repeats."""
    out = set()
    for a, b in itertools.combinations(dirs, 2):
        n = _cross(a, b)
        if n == (0, 0, 0):
            continue
        g = math.gcd(math.gcd(abs(n[0]), abs(n[1])), abs(n[2]))
        n = tuple(v // g for v in n)
        if next(v for v in n if v != 0) < 0:
            n = tuple(-v for v in n)
        out.add(n)
    return sorted(out)


class Level:
    """One step of the recursion: integrate M_rest(y - s xi) over s in [0, 1)."""

    def __init__(self, xi, rest):
        self.xi = xi
        self.rest = rest
        self.degree = len(rest) - 3  # degree of M_rest's pieces
        self.planes = []  # (n, g, n.xi, lo, hi)
        for n in _normals(rest):
            dots = [_dot(n, r) for r in rest]
            g = 0
            for d in dots:
                g = math.gcd(g, abs(d))
            lo = sum(min(0, d) for d in dots)
            hi = sum(max(0, d) for d in dots)
            self.planes.append((n, g, _dot(n, xi), lo, hi))


class Plan:
    """The chain of removals for a direction multiset, and the basis that remains."""

    def __init__(self, dirs):
        dirs = tuple(tuple(int(v) for v in d) for d in dirs)
        if len(dirs) < 3 or not _spans(dirs):
            raise ValueError("directions must span R^3")
        self.dirs = dirs
        self.levels = []
        cur = list(dirs)
        while len(cur) > 3:
            i = choose_removal(cur)
            rest = cur[:i] + cur[i + 1 :]
            self.levels.append(Level(cur[i], tuple(rest)))
            cur = rest
        self.basis = tuple(cur)
        a, b, c = self.basis  # columns of B
        det = _det3(a, b, c)
        # rows of adj(B) = rows of det * B^-1: cross products of pairs of columns
        self.adj = (_cross(b, c), _cross(c, a), _cross(a, b))
        self.det = det


def choose_removal(cur):
    """Index of the direction to remove: among those whose removal keeps the set spanning, the
    one whose segment crosses the fewest candidate knot planes of the rest (sum over normals of
    |n.xi| / g_n), the last such index on ties. Deterministic; bravais' Rust oracle uses the
    same rule."""
    best, best_cost = None, None
    for i in range(len(cur)):
        rest = cur[:i] + cur[i + 1 :]
        if not _spans(rest):
            continue
        cost = Fraction(0)
        for n, g, nxi, _lo, _hi in Level(cur[i], tuple(rest)).planes:
            cost += Fraction(abs(nxi), g)
        if best_cost is None or cost <= best_cost:
            best, best_cost = i, cost
    assert best is not None
    return best


@lru_cache(maxsize=None)
def plan_for(dirs) -> Plan:
    return Plan(dirs)


def gauss_legendre(q):
    x, w = np.polynomial.legendre.leggauss(q)
    return (x + 1) / 2, w / 2  # on [0, 1]


# ---------------------------------------------------------------------------------------------
# f64, vectorised


def _box_batch(plan: Plan, Y: np.ndarray) -> np.ndarray:
    npts = Y.shape[0]
    owner = np.arange(npts)
    weight = np.ones(npts)
    pts = Y.astype(float)
    for lev in plan.levels:
        if pts.shape[0] == 0:
            break
        m = pts.shape[0]
        slo = np.zeros(m)
        shi = np.ones(m)
        alive = np.ones(m, dtype=bool)
        cand = []
        for n, g, nxi, lo, hi in lev.planes:
            ny = pts @ np.array(n, dtype=float)
            if nxi == 0:
                alive &= (ny >= lo) & (ny <= hi)
                continue
            a = (ny - hi) / nxi
            b = (ny - lo) / nxi
            slo = np.maximum(slo, np.minimum(a, b))
            shi = np.minimum(shi, np.maximum(a, b))
            # crossings n.(y - s xi) = g k, s in [0, 1]
            kmin = np.ceil(np.minimum(ny, ny - nxi) / g)
            for r in range(abs(nxi) // g + 1):
                cand.append((ny - g * (kmin + r)) / nxi)
        alive &= shi > slo
        if cand:
            s = np.stack([slo, shi] + cand, axis=1)
            s = np.clip(s, slo[:, None], shi[:, None])
        else:
            s = np.stack([slo, shi], axis=1)
        s.sort(axis=1)
        a, b = s[:, :-1], s[:, 1:]
        length = b - a  # (m, K)
        keep = (length > 0) & alive[:, None]
        rows, cols = np.nonzero(keep)
        a = a[rows, cols]
        length = length[rows, cols]
        xg, wg = gauss_legendre(lev.degree // 2 + 1)
        snode = a[:, None] + length[:, None] * xg[None, :]  # (r, q)
        wnode = (weight[rows] * length)[:, None] * wg[None, :]
        xi = np.array(lev.xi, dtype=float)
        pts = (pts[rows][:, None, :] - snode[:, :, None] * xi).reshape(-1, 3)
        weight = wnode.reshape(-1)
        owner = np.repeat(owner[rows], xg.size)
    if pts.shape[0] == 0:
        return np.zeros(npts)
    lam = (pts @ np.array(plan.adj, dtype=float).T) / plan.det
    inside = np.all((lam >= -FACE_TOL) & (lam < 1 - FACE_TOL), axis=1)
    contrib = np.where(inside, weight, 0.0) / abs(plan.det)
    return np.bincount(owner, weights=contrib, minlength=npts)


def box_spline(dirs, x, chunk=256) -> np.ndarray | float:
    """M_Xi at x (shape (3,) or (N, 3)), f64."""
    plan = plan_for(tuple(tuple(d) for d in dirs))
    X = np.asarray(x, dtype=float)
    single = X.ndim == 1
    X = X.reshape(-1, 3)
    out = np.empty(X.shape[0])
    for i in range(0, X.shape[0], chunk):
        out[i : i + chunk] = _box_batch(plan, X[i : i + chunk])
    return float(out[0]) if single else out


def centre(dirs):
    s = np.sum(np.array(dirs, dtype=float), axis=0)
    return s / 2


def centred_weight(dirs, det, x):
    """det * M_Xi(x + sum(Xi)/2): the reconstruction weight, sum_k W(x - k) = 1."""
    X = np.asarray(x, dtype=float)
    return det * box_spline(dirs, X + centre(dirs))


# ---------------------------------------------------------------------------------------------
# exact (fractions)


@lru_cache(maxsize=None)
def open_newton_cotes(d):
    """Nodes (i + 1/2)/(d + 1), i = 0..d, on [0, 1] and the rational weights that integrate
    every polynomial of degree <= d exactly."""
    nodes = [Fraction(2 * i + 1, 2 * (d + 1)) for i in range(d + 1)]
    # solve sum_i w_i nodes_i^k = 1/(k + 1), k = 0..d (Vandermonde, exact)
    n = d + 1
    A = [[nodes[i] ** k for i in range(n)] + [Fraction(1, k + 1)] for k in range(n)]
    for col in range(n):
        piv = next(r for r in range(col, n) if A[r][col] != 0)
        A[col], A[piv] = A[piv], A[col]
        p = A[col][col]
        A[col] = [v / p for v in A[col]]
        for r in range(n):
            if r != col and A[r][col] != 0:
                f = A[r][col]
                A[r] = [vr - f * vc for vr, vc in zip(A[r], A[col])]
    return nodes, [A[k][n] for k in range(n)]


def _exact(plan: Plan, level: int, y) -> Fraction:
    if level == len(plan.levels):
        det = plan.det
        for row in plan.adj:
            lam = _dot(row, y) / det
            if not (0 <= lam < 1):
                return Fraction(0)
        return Fraction(1, abs(det))
    lev = plan.levels[level]
    slo, shi = Fraction(0), Fraction(1)
    cuts = []
    for n, g, nxi, lo, hi in lev.planes:
        ny = _dot(n, y)
        if nxi == 0:
            if ny < lo or ny > hi:
                return Fraction(0)
            continue
        a, b = (ny - hi) / nxi, (ny - lo) / nxi
        slo, shi = max(slo, min(a, b)), min(shi, max(a, b))
        kmin = math.ceil(min(ny, ny - nxi) / g)
        kmax = math.floor(max(ny, ny - nxi) / g)
        cuts.extend((ny - g * k) / nxi for k in range(kmin, kmax + 1))
    if shi <= slo:
        return Fraction(0)
    pts = sorted({slo, shi, *(c for c in cuts if slo < c < shi)})
    nodes, weights = open_newton_cotes(lev.degree)
    xi = lev.xi
    total = Fraction(0)
    for a, b in zip(pts[:-1], pts[1:]):
        h = b - a
        acc = Fraction(0)
        for u, w in zip(nodes, weights):
            s = a + h * u
            acc += w * _exact(plan, level + 1, tuple(yc - s * xc for yc, xc in zip(y, xi)))
        total += h * acc
    return total


def box_spline_exact(dirs, x) -> Fraction:
    """M_Xi(x) exactly, x a triple of Fractions (or ints)."""
    plan = plan_for(tuple(tuple(d) for d in dirs))
    return _exact(plan, 0, tuple(Fraction(v) for v in x))


def centred_weight_exact(dirs, det, x) -> Fraction:
    c = [Fraction(sum(d[i] for d in dirs), 2) for i in range(3)]
    return det * box_spline_exact(dirs, [Fraction(v) + ci for v, ci in zip(x, c)])


# ---------------------------------------------------------------------------------------------
# closed forms for the self-test


def bspline(k, x):
    """Cardinal B-spline of order k (degree k - 1) on [0, k), vectorised: the sum form."""
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    for j in range(k + 1):
        out += (-1) ** j * math.comb(k, j) * np.maximum(x - j, 0) ** (k - 1)
    return np.where((x >= 0) & (x < k), out / math.factorial(k - 1), 0.0)


G_BCC = np.array([[1, 1, -1], [1, -1, 1], [-1, 1, 1]])  # rows g_a, g_b, g_c


def bcc_linear_closed_form(F, U):
    """bravais' BCC linear box spline (src/recon/box_spline.rs) of samples F(P) at U."""
    U = np.asarray(U, dtype=float)
    abc = np.array([(U[0] + U[1]) / 2, (U[0] + U[2]) / 2, (U[1] + U[2]) / 2])
    fl = np.floor(abc)
    t = abc - fl
    order = sorted(range(3), key=lambda i: -t[i])  # stable: a, b, c on ties
    fa, fb, fc = (int(v) for v in fl)
    p1 = np.array([fa + fb - fc, fa - fb + fc, -fa + fb + fc])
    p3 = p1 + G_BCC[order[0]]
    p4 = p3 + G_BCC[order[1]]
    p2 = p1 + 1
    tmax, tmid, tmin = t[order[0]], t[order[1]], t[order[2]]
    return (
        (1 - tmax) * F(p1)
        + (tmax - tmid) * F(p3)
        + (tmid - tmin) * F(p4)
        + tmin * F(p2)
    )


def signed_permutations():
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            A = np.zeros((3, 3))
            for i in range(3):
                A[i, perm[i]] = signs[i]
            yield A


def lattice_points(name, radius):
    r = range(-radius, radius + 1)
    pts = np.array(list(itertools.product(r, r, r)))
    if name.startswith("bcc"):
        keep = (pts[:, 0] % 2 == pts[:, 1] % 2) & (pts[:, 1] % 2 == pts[:, 2] % 2)
    else:
        keep = pts.sum(axis=1) % 2 == 0
    return pts[keep]


def partition_of_unity(name, U):
    dirs, det = SETS[name]
    rad = {"bcc_linear": 3, "bcc_quintic": 5, "fcc_six": 3}[name]
    K = lattice_points(name, rad)
    out = []
    for u in U:
        out.append(np.sum(centred_weight(dirs, det, u - K)))
    return np.array(out)


def selftest(seed=1):
    rng = np.random.default_rng(seed)
    ok = True

    def check(label, err, tol):
        nonlocal ok
        good = err <= tol
        ok &= good
        print(f"{'ok  ' if good else 'FAIL'} {label}: {err:.3e} (tol {tol:g})")

    e = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
    for k in (3, 4):
        dirs = tuple(d for d in e for _ in range(k))
        X = rng.uniform(-0.5, k + 0.5, size=(200, 3))
        ref = bspline(k, X[:, 0]) * bspline(k, X[:, 1]) * bspline(k, X[:, 2])
        check(f"tensor B-spline of order {k} (degree {k - 1})", np.max(np.abs(box_spline(dirs, X) - ref)), 1e-13)

    # BCC linear: weights of the closed form against centred_weight
    U = rng.uniform(-3, 3, size=(300, 3))
    err = 0.0
    for u in U:
        for k in lattice_points("bcc", 3):
            cf = bcc_linear_closed_form(lambda p, k=k: float(np.array_equal(p, k)), u)
            err = max(err, abs(cf - centred_weight(BCC_LINEAR, 4, u - k)))
    check("BCC linear = closed form (all weights, 300 points)", err, 1e-13)
    # on knot planes and at lattice points (half-open convention)
    U = np.array([[0, 0, 0], [1, 1, 1], [2, 0, 0], [0.5, 0.5, 0], [0.25, 0.25, 0.75], [1, 0, 0.3]])
    err = 0.0
    for u in U:
        for k in lattice_points("bcc", 3):
            cf = bcc_linear_closed_form(lambda p, k=k: float(np.array_equal(p, k)), u)
            err = max(err, abs(cf - centred_weight(BCC_LINEAR, 4, u - k)))
    check("BCC linear = closed form on knot planes / lattice points", err, 1e-13)

    for name, (dirs, det) in SETS.items():
        D = np.array(dirs)
        lo, hi = np.sum(np.minimum(D, 0), axis=0), np.sum(np.maximum(D, 0), axis=0)
        # (i) sum over Z^3 of M(x - k): constant, equal to the integral (the periodisation of a
        # box spline with integer directions is constant), exact at any x
        x0 = rng.uniform(0, 1, size=(5, 3))
        K = np.array(list(itertools.product(*[range(-int(hi[i]) - 1, -int(lo[i]) + 2) for i in range(3)])))
        per = [np.sum(box_spline(dirs, x - K)) for x in x0]
        check(f"{name}: integral = sum over Z^3 of M(x - k)", np.max(np.abs(np.array(per) - 1)), 1e-13)
        # (ii) midpoint rule with a step incommensurate with the knots (approximate)
        n = 45 if name == "bcc_linear" else 21
        h = (hi - lo + 0.37) / n
        g = [lo[i] - 0.2 + h[i] * (np.arange(n) + 0.5) for i in range(3)]
        P = np.array(list(itertools.product(*g)))
        integral = np.sum(box_spline(dirs, P)) * np.prod(h)
        check(f"{name}: integral (midpoint rule, {n}^3, incommensurate step)", abs(integral - 1), 2e-3)
        X = rng.uniform(-2.5, 2.5, size=(40, 3))
        w0 = centred_weight(dirs, det, X)
        err = max(np.max(np.abs(centred_weight(dirs, det, X @ A.T) - w0)) for A in signed_permutations())
        check(f"{name}: M_c symmetric under the 48 signed permutations", err, 1e-13)
        pu = partition_of_unity(name, rng.uniform(-1, 1, size=(30, 3)))
        check(f"{name}: partition of unity", np.max(np.abs(pu - 1)), 1e-13)

    # exact vs f64 at random rational points
    for name, (dirs, det) in SETS.items():
        err = 0.0
        for _ in range(3 if name != "bcc_quintic" else 1):
            x = [Fraction(int(v), 64) for v in rng.integers(-150, 150, size=3)]
            ex = centred_weight_exact(dirs, det, x)
            fl = centred_weight(dirs, det, np.array([float(v) for v in x]))
            err = max(err, abs(float(ex) - fl))
        check(f"{name}: exact (Fraction) = f64", err, 1e-14)
    # integral exactly 1 by the exact evaluator: partition of unity at one rational point
    x = (Fraction(1, 7), Fraction(2, 9), Fraction(-1, 5))
    s = sum(centred_weight_exact(FCC_SIX, 2, [x[i] - int(k[i]) for i in range(3)]) for k in lattice_points("fcc", 3))
    check("fcc_six: exact partition of unity at (1/7, 2/9, -1/5)", abs(float(s - 1)), 0.0)
    print("all ok" if ok else "FAILURES")
    return ok


if __name__ == "__main__":
    sys.exit(0 if selftest() else 1)
