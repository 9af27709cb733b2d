"""The exact upper envelope of convex quadratics (the peak demand over a mass range)."""

from __future__ import annotations

import numpy as np


def _roots(a, b, c):
    """Real roots of a t^2 + b t + c, elementwise (a == 0: the linear root): two arrays, nan where none."""
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    r1 = np.full(a.shape, np.nan)
    r2 = np.full(a.shape, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        quad = a != 0
        disc = b * b - 4 * a * c
        ok = quad & (disc >= 0)
        q = -0.5 * (b[ok] + np.copysign(np.sqrt(disc[ok]), b[ok]))
        r1[ok] = q / a[ok]
        r2[ok] = np.where(q != 0, c[ok] / q, np.nan)
        lin = ~quad & (b != 0)
        r1[lin] = -c[lin] / b[lin]
    return r1, r2


def upper_envelope(A, B, C, lo, hi, n_intervals: int = 64, max_pairwise: int = 16, max_depth: int = 12):
    """Exact upper envelope of the quadratics A_k t^2 + B_k t + C_k (A_k >= 0) on [lo, hi].

    Returns the breakpoints (ascending, inside (lo, hi)) and the (A, B, C) of the largest
    quadratic on each of the len(breakpoints) + 1 pieces. On each of ``n_intervals`` intervals
    the quadratics that cannot reach the envelope are pruned (a convex quadratic's largest value
    on an interval is at an end; the envelope is at least the largest of the minima; pruned once
    over [lo, hi] first, which holds on every interval inside it); intervals
    with more than ``max_pairwise`` survivors are bisected; on the rest the survivors' pairwise
    crossings cut the interval into pieces on which one quadratic is the largest throughout. A
    piece that still has too many survivors after ``max_depth`` bisections (near-identical
    steps) gets NaN coefficients, which sends its designs to the per-step path.
    """
    Q = np.unique(np.stack([A, B, C], axis=1), axis=0)  # identical steps (repeated cycles) once
    Q = np.vstack([Q, np.full((1, 3), np.nan)])
    invalid = len(Q) - 1

    def value(idx, t):
        return (Q[idx, 0] * t + Q[idx, 1]) * t + Q[idx, 2]

    pieces: list[tuple[float, int]] = []

    def prune(a, b, cand):
        """The candidates that may reach the envelope somewhere on [a, b] (then on any part of it)."""
        va, vb = value(cand, a), value(cand, b)
        upper = np.maximum(va, vb)  # convex: the largest value on [a, b] is at an end
        lower = np.minimum(va, vb)
        qa, qb = Q[cand, 0], Q[cand, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            vertex = np.where(qa > 0, -qb / (2 * qa), np.nan)
        inside = (vertex > a) & (vertex < b)
        lower[inside] = value(cand[inside], vertex[inside])
        floor = lower.max()  # the envelope is at least this everywhere on [a, b]
        tol = 1e-12 * max(float(np.max(np.abs(upper))), 1.0)  # far above rounding: prunes safely
        return cand[upper >= floor - tol]

    def solve(a, b, cand, depth):
        cand = prune(a, b, cand)
        if cand.size == 1:
            pieces.append((a, int(cand[0])))
            return
        if cand.size > max_pairwise:
            if depth < max_depth:
                mid = 0.5 * (a + b)
                solve(a, mid, cand, depth + 1)
                solve(mid, b, cand, depth + 1)
            else:
                pieces.append((a, invalid))
            return
        i, j = np.triu_indices(cand.size, 1)
        d = Q[cand[i]] - Q[cand[j]]
        r1, r2 = _roots(d[:, 0], d[:, 1], d[:, 2])
        cuts = np.concatenate([r1, r2])
        cuts = np.unique(np.concatenate([[a, b], cuts[(cuts > a) & (cuts < b)]]))
        mids = 0.5 * (cuts[:-1] + cuts[1:])
        best = cand[np.argmax(value(cand[None, :], mids[:, None]), axis=1)]
        pieces.extend(zip(cuts[:-1].tolist(), best.tolist()))

    edges = np.linspace(lo, hi, n_intervals + 1)
    survivors = prune(float(lo), float(hi), np.arange(len(Q) - 1))  # once over the whole range
    for a, b in zip(edges[:-1], edges[1:]):
        solve(float(a), float(b), survivors, 0)
    starts, which = [], []
    for s, k in pieces:
        if not which or which[-1] != k:
            starts.append(s)
            which.append(k)
    return np.array(starts[1:], dtype=float), Q[which]
