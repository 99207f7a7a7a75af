"""Cells of points: the first point of each cell, and which points lie near known ones.

Shared by the kink-minimum descent (:mod:`sandbox.core.analysis.stationary.kinks`), its
compiled steps (:mod:`sandbox.core.analysis.stationary.kinks_compiled`, whose
known-point test falls back to :func:`near_known` on large batches) and the seeds
(:mod:`sandbox.core.analysis.stationary.seeds`).  numpy only; imports nothing of the
package.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from sandbox.core.types import Array, BoolArray

__all__ = ["IntArray", "first_rows", "near_known"]

IntArray = npt.NDArray[np.intp]


def first_rows(keys: npt.NDArray[np.int64]) -> IntArray:
    """Ascending indices of the first occurrence of each distinct row of ``keys`` ``(N, k)``.

    The set ``np.unique(keys, axis=0, return_index=True)[1]`` gives, by one stable
    ``lexsort`` instead of ``unique``'s sort of a structured view (≈ 20× the cost
    on the few dozen rows of a descent step).
    """
    n = keys.shape[0]
    if n <= 1:
        return np.arange(n)
    order = np.lexsort(keys.T[::-1])
    sk = keys[order]
    start = np.empty(n, dtype=bool)
    start[0] = True
    np.any(sk[1:] != sk[:-1], axis=1, out=start[1:])
    return np.sort(order[start])


# Up to this many point-known pairs :func:`near_known` compares them all at once.
_DIRECT_PAIRS = 1 << 16
_MIX = np.array([0x9E3779B97F4A7C15 - (1 << 64), 0x632BE59BD9B4E019, 0x2545F4914F6CDD1D])


def _cell_hash(cells: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    """One int64 per row of cell indices (wrapping multiply-xor; collisions only add
    candidate pairs, which the exact distance test then drops)."""
    with np.errstate(over="ignore"):
        h = cells[:, 0] * _MIX[0]
        for k in range(1, cells.shape[1]):
            h = h ^ (cells[:, k] * _MIX[k])
    return h


def _cells(points: Array, size: float) -> npt.NDArray[np.int64]:
    with np.errstate(over="ignore", invalid="ignore"):
        c = np.floor(points / size)
    return np.clip(np.nan_to_num(c), -(2.0**52), 2.0**52).astype(np.int64)


def near_known(points: Array, known: Array, near: float) -> BoolArray:
    """Which ``points`` lie within ``near`` of a point of ``known``.

    ``known`` is hashed into cells of side ``near`` (widened by ``1e-9`` of itself);
    each point is compared only with the known points of its ``3^dim`` neighbouring
    cells, all pairs at once (up to ``_DIRECT_PAIRS`` pairs, the whole table is
    cheaper).  Time and memory grow with the number of close pairs,
    where the full ``points × known`` distance table grew with the product.
    """
    out = np.zeros(points.shape[0], dtype=bool)
    if points.shape[0] == 0 or known.shape[0] == 0 or not near > 0.0:
        return out
    if points.shape[0] * known.shape[0] <= _DIRECT_PAIRS:  # a small table is cheaper
        d = np.linalg.norm(known[None, :, :] - points[:, None, :], axis=2)
        return np.asarray(np.any(d < near, axis=1))
    size = near * (1.0 + 1e-9)
    kh = _cell_hash(_cells(known, size))
    order = np.argsort(kh, kind="stable")
    kh = kh[order]
    qc = _cells(points, size)
    dim = points.shape[1]
    offsets = np.stack(np.meshgrid(*[[-1, 0, 1]] * dim, indexing="ij"), -1).reshape(-1, dim)
    for o in offsets:
        qh = _cell_hash(qc + o)
        lo = np.searchsorted(kh, qh, side="left")
        n = np.searchsorted(kh, qh, side="right") - lo
        total = int(n.sum())
        if total == 0:
            continue
        who = np.repeat(np.arange(points.shape[0]), n)
        start = np.repeat(lo - (np.cumsum(n) - n), n)
        which = order[start + np.arange(total)]
        d = np.linalg.norm(known[which] - points[who], axis=1)
        out[who[d < near]] = True
    return out
