"""The fast exact search of thesis ch. 5.5.3 (eqs. 5.22-5.30): the same neighbours as
:class:`~inertia.reconstruct._search.ExhaustiveSearch` over :class:`~inertia.reconstruct._kernels.ThesisKernel`
(up to near-ties, see below), compiled with numba when it is installed (the ``fast`` extra).

What makes it fast, each choice measured on the Bandai database (N = 80,837 rows, 2 cores; the numbers are in
``docs/reconstruct.md``, "Real time at scale"):

- **Exact reformulations.** In eq. 5.29, ``d_n = Σ_X γ^X (log S^X - log t_n^X)`` with ``t_n^X = max d^X - d_n^X``
  (eq. 5.28): the sums ``S^X`` shift every row's distance by the same constant, so the ranking needs only the
  maxima, and when all positive ``γ`` are equal (the thesis's combinations) ranking by ``-log Π_X t_n^X`` is ranking
  by the product ``Π_X t_n^X``: no logarithm in the pass over the database; ``log`` runs on the ``k`` winners
  only (with the ``S^X``, accumulated in the same pass, so the returned distances are eq. 5.29's). Eq. 5.30's
  weights are differences of those distances, unchanged by the constant.
- **Eq. 5.23 by the chord.** ``2 arccos |q · q̄| = 4 arcsin(c / 2)`` with ``c = min(|q - q̄|, |q + q̄|)``: unlike the
  dot product, the chord loses nothing to float32 rounding near ``c = 0`` (``arccos`` of a float32 dot near 1 is off
  by ~5e-4 rad; the chord by ~4e-7 rad), which is what allows **float32 storage** (half the memory traffic, twice
  the SIMD lanes). ``arcsin(√u)/√u`` is a degree-8 polynomial on ``u ∈ [0, 1/2]`` (Chebyshev fit, float32 error
  4e-7 rad over the range, tested), so the inner loop is plain multiply-adds and one ``sqrt``: it vectorises (AVX2),
  where ``np.arccos`` was half of part 1's time.
- **Layout and blocking.** The database is stored feature-major (``(component, N)`` float32), so a block of rows is
  contiguous per component; a block of 2,048 rows (~300 KB) stays in the core's L2 cache while a group of queries
  reads it (batch path: threads over query groups); one query (online path) is split over row chunks, one thread
  each, and the chunks' top-k are merged.
- **Top-k in the pass.** The ``k`` best products are kept in a sorted buffer during the scan (ties to the lower row
  index, as part 1's stable sort), so no ``argpartition`` over ``N``.

Float32 distances differ from the float64 reference by rounding (~1e-7 rad, ~1e-7 m): two rows whose combined
distances differ by less than 1e-6 relative may swap (the issue's tie rule; ``tests/reconstruct/test_fast.py`` counts
them). Without numba, :class:`FastSearch` runs the float64 reference path (same results, part 1's speed).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.polynomial import Chebyshev, Polynomial
from numpy.typing import NDArray

from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.reconstruct._search import ExhaustiveSearch, combine, top_k, weights_over_k
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import Features

try:  # the `fast` extra
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised by forcing use_numba=False
    HAVE_NUMBA = False

    def njit(*args: Any, **kwargs: Any) -> Any:
        def wrap(f: Any) -> Any:
            return f
        return wrap(args[0]) if args and callable(args[0]) else wrap

__all__ = ["HAVE_NUMBA", "FastPrepared", "FastSearch", "chord_angle_coefficients"]

_BLOCK = 2048  # rows per cache block (~300 KB of float32 features: the L2 of one core here holds 512 KB)
_GROUP = 8  # queries sharing one pass over a block (batch path)
_TWO_PASS = 250_000  # rows above which a batch runs frame by frame (see FastSearch._batch)


def chord_angle_coefficients(degree: int = 8) -> NDArray[np.float32]:
    """Monomial coefficients (lowest first) of ``R(u) = arcsin(√u)/√u`` on ``u ∈ [0, 1/2]``, a Chebyshev fit, so
    that ``2 arccos |q · q̄| = 2 c R(c² / 4)`` for the chord ``c = min(|q - q̄|, |q + q̄|) ∈ [0, √2]`` (rad)."""
    u = np.linspace(0.0, 0.5, 4001)
    f = np.ones_like(u)
    f[1:] = np.arcsin(np.sqrt(u[1:])) / np.sqrt(u[1:])
    p = Chebyshev.fit(u, f, degree, domain=[0.0, 0.5]).convert(kind=Polynomial, domain=[-1, 1], window=[-1, 1])
    return p.coef.astype(np.float32)


_COEF = chord_angle_coefficients()


@dataclass(frozen=True, eq=False)
class FastPrepared:
    """The database features for one sensor set, float32, feature-major.

    ``ro``: ``(B - 1, 4, N)`` relative orientations; ``rr``: ``(C(B, 2), N)`` ranges (m); ``c``: ``(B - 1, 3, N)``
    sensor positions relative to the reference sensor, pelvis frame (m, eq. 5.26's ``c_n^j - c_n^~``);
    ``exact``: the float64 reference state (the path without numba)."""

    sensors: tuple[str, ...]
    ro: NDArray[np.float32]
    rr: NDArray[np.float32]
    c: NDArray[np.float32]
    exact: Any

    @property
    def n_rows(self) -> int:
        return int(self.rr.shape[1])

    @property
    def nbytes(self) -> int:
        """Bytes of the float32 feature arrays."""
        return int(self.ro.nbytes + self.rr.nbytes + self.c.nbytes)


@njit(fastmath=True, cache=True, nogil=True, boundscheck=False)
def _block(ro, rr, cc, q_ro, q_rr, q_z, q_h, coef, a, b, use, o_ro, o_rr, o_rh, off=0):  # pragma: no cover
    """Distances d^RO (eqs. 5.22-5.23, by the chord), d^RR (eq. 5.24), d^RH (eqs. 5.25-5.26) of rows ``a:b`` for one
    query into ``o_*[a - off:b - off]`` (float32); returns the block's maxima and minima.

    Every inner loop runs over 1-D slices from 0 (not ``range(a, b)`` over 3-D arrays): measured, only then does
    LLVM vectorise it (AVX2, 8 float32 lanes; 3.1x faster on this machine)."""
    big = np.float32(np.inf)
    mx = np.full(3, -big, dtype=np.float32)
    mn = np.full(3, big, dtype=np.float32)
    m = b - a
    if use[0]:
        c0, c1, c2, c3, c4, c5, c6, c7, c8 = (coef[0], coef[1], coef[2], coef[3], coef[4], coef[5], coef[6],
                                              coef[7], coef[8])
        nj = ro.shape[0]
        out = o_ro[a - off:b - off]
        for j in range(nj):
            w, x, y, z = q_ro[j, 0], q_ro[j, 1], q_ro[j, 2], q_ro[j, 3]
            qw, qx, qy, qz = ro[j, 0, a:b], ro[j, 1, a:b], ro[j, 2, a:b], ro[j, 3, a:b]
            first = j == 0
            for n in range(m):
                dw, dx, dy, dz = qw[n] - w, qx[n] - x, qy[n] - y, qz[n] - z
                sw, sx, sy, sz = qw[n] + w, qx[n] + x, qy[n] + y, qz[n] + z
                cm = dw * dw + dx * dx + dy * dy + dz * dz
                cp = sw * sw + sx * sx + sy * sy + sz * sz
                ch = min(cm, cp)
                u = ch * np.float32(0.25)
                r = c8 * u + c7
                r = r * u + c6
                r = r * u + c5
                r = r * u + c4
                r = r * u + c3
                r = r * u + c2
                r = r * u + c1
                r = r * u + c0
                v = np.sqrt(ch) * r
                out[n] = v if first else out[n] + v
        s = np.float32(2.0 / nj)
        m1, m0 = -big, big
        for n in range(m):
            v = out[n] * s
            out[n] = v
            m1 = max(m1, v)
            m0 = min(m0, v)
        mx[0], mn[0] = m1, m0
    if use[1]:
        out = o_rr[a - off:b - off]
        for p in range(rr.shape[0]):
            qv = q_rr[p]
            col = rr[p, a:b]
            first = p == 0
            for n in range(m):
                d = col[n] - qv
                out[n] = d * d if first else out[n] + d * d
        m1, m0 = -big, big
        for n in range(m):
            v = np.sqrt(out[n])
            out[n] = v
            m1 = max(m1, v)
            m0 = min(m0, v)
        mx[1], mn[1] = m1, m0
    if use[2]:
        out = o_rh[a - off:b - off]
        zx, zy, zz = q_z[0], q_z[1], q_z[2]
        for j in range(cc.shape[0]):
            hv = q_h[j]
            cx, cy, cz = cc[j, 0, a:b], cc[j, 1, a:b], cc[j, 2, a:b]
            first = j == 0
            for n in range(m):
                d = zx * cx[n] + zy * cy[n] + zz * cz[n] - hv
                out[n] = d * d if first else out[n] + d * d
        m1, m0 = -big, big
        for n in range(m):
            v = np.sqrt(out[n])
            out[n] = v
            m1 = max(m1, v)
            m0 = min(m0, v)
        mx[2], mn[2] = m1, m0
    return mx, mn


@njit(fastmath=True, cache=True, nogil=True, boundscheck=False)
def _scores(o_ro, o_rr, o_rh, mx, flat, use, gamma, equal, a, b, score, sums):  # pragma: no cover - compiled
    """Eqs. 5.28-5.29 over rows ``a:b`` into ``score[a:b]`` (``Π t^X``, or ``Σ γ log t^X`` when the ``γ`` differ;
    larger is nearer) and ``Σ t^X`` (float64) into ``sums``; one vectorised loop per feature."""
    bufs = (o_ro, o_rr, o_rh)
    m = b - a
    out = score[a:b]
    init = np.float32(1.0) if equal else np.float32(0.0)
    for n in range(m):
        out[n] = init
    for x in range(3):
        sums[x] = 0.0
        if not use[x]:
            continue
        if flat[x]:
            sums[x] = m
            continue
        top = mx[x]
        col = bufs[x][a:b]
        acc = 0.0
        if equal:
            for n in range(m):
                t = top - col[n]
                acc += np.float64(t)
                out[n] *= t
        else:
            g = np.float32(gamma[x])
            for n in range(m):
                t = top - col[n]
                acc += np.float64(t)
                out[n] += g * np.log(t) if t > 0 else -np.inf
        sums[x] = acc


@njit(cache=True, nogil=True, boundscheck=False)
def _select(score, a, b, k, top_v, top_i):  # pragma: no cover - compiled
    """The ``k`` largest ``score[a:b]`` into ``top_v``/``top_i`` (best first, ties to the lower row, as part 1's stable
    sort); returns how many (``min(k, b - a)``)."""
    cnt = 0
    thr = -np.inf
    for n in range(a, b):
        v = score[n]
        if cnt < k or v > thr:
            pos = cnt if cnt < k else k - 1
            while pos > 0 and top_v[pos - 1] < v:
                top_v[pos] = top_v[pos - 1]
                top_i[pos] = top_i[pos - 1]
                pos -= 1
            top_v[pos] = v
            top_i[pos] = n
            if cnt < k:
                cnt += 1
            if cnt == k:
                thr = top_v[k - 1]
    return cnt


@njit(cache=True, nogil=True)
def _merge(chunk_v, chunk_i, chunk_n, k, out_i):  # pragma: no cover - compiled
    """Merge per-chunk top-k lists (chunks in row order) into ``out_i``; ties keep the lower row."""
    top_v = np.full(k, -np.inf)
    cnt = 0
    for c in range(chunk_v.shape[0]):
        for m in range(chunk_n[c]):
            v = chunk_v[c, m]
            if cnt == k and not v > top_v[k - 1]:
                break
            pos = cnt if cnt < k else k - 1
            while pos > 0 and top_v[pos - 1] < v:
                if pos < k:
                    top_v[pos] = top_v[pos - 1]
                    out_i[pos] = out_i[pos - 1]
                pos -= 1
            top_v[pos] = v
            out_i[pos] = chunk_i[c, m]
            if cnt < k:
                cnt += 1


@njit(cache=True, nogil=True)
def _combined(o_ro, o_rr, o_rh, mx, flat, use, gamma, sums, idx, out_d):  # pragma: no cover - compiled
    """Eq. 5.29's ``d = Σ_X γ^X (log S^X - log t^X)`` of the rows ``idx`` (float64; ``+inf`` where a ``t`` is 0)."""
    bufs = (o_ro, o_rr, o_rh)
    for m in range(idx.shape[0]):
        n = idx[m]
        d = 0.0
        for x in range(3):
            if use[x]:
                if flat[x]:
                    d += gamma[x] * np.log(sums[x])
                else:
                    t = np.float64(mx[x]) - np.float64(bufs[x][n])
                    d += gamma[x] * (np.log(sums[x]) - np.log(t)) if t > 0.0 else np.inf
        out_d[m] = d


@njit(cache=True, nogil=True)
def _pass(ro, rr, cc, q_ro, q_rr, q_z, q_h, coef, use, a, b, o_ro, o_rr, o_rh, mx, mn):  # pragma: no cover
    """:func:`_block` over rows ``a:b`` block by block; the maxima and minima into ``mx``/``mn`` ``(3,)``."""
    mx[:] = -np.inf
    mn[:] = np.inf
    for s in range(a, b, _BLOCK):
        bx, bn = _block(ro, rr, cc, q_ro, q_rr, q_z, q_h, coef, s, min(s + _BLOCK, b), use, o_ro, o_rr, o_rh)
        for x in range(3):
            mx[x] = max(mx[x], bx[x])
            mn[x] = min(mn[x], bn[x])


@njit(cache=True, nogil=True)
def _group(ro, rr, cc, q_ro, q_rr, q_z, q_h, coef, use, gamma, equal, k, out_i, out_d):  # pragma: no cover
    """The batch path for a group of queries ``(m, ...)`` that share each cache block of rows: rows into ``out_i``
    ``(m, k)``, eq.-5.29 distances into ``out_d``."""
    n = rr.shape[1]
    m = q_ro.shape[0]
    o_ro = np.empty((m, n), dtype=np.float32)
    o_rr = np.empty((m, n), dtype=np.float32)
    o_rh = np.empty((m, n), dtype=np.float32)
    mxs = np.full((m, 3), -np.inf, dtype=np.float32)
    mns = np.full((m, 3), np.inf, dtype=np.float32)
    for a in range(0, n, _BLOCK):
        b = min(a + _BLOCK, n)
        for i in range(m):
            bx, bn = _block(ro, rr, cc, q_ro[i], q_rr[i], q_z[i], q_h[i], coef, a, b, use, o_ro[i], o_rr[i],
                            o_rh[i])
            for x in range(3):
                mxs[i, x] = max(mxs[i, x], bx[x])
                mns[i, x] = min(mns[i, x], bn[x])
    top_v = np.empty(k, dtype=np.float32)
    sums = np.zeros(3)
    score = np.empty(n, dtype=np.float32)
    flat = np.zeros(3, dtype=np.bool_)
    for i in range(m):
        for x in range(3):
            flat[x] = not mxs[i, x] > mns[i, x]
        _scores(o_ro[i], o_rr[i], o_rh[i], mxs[i], flat, use, gamma, equal, 0, n, score, sums)
        _select(score, 0, n, k, top_v, out_i[i])
        _combined(o_ro[i], o_rr[i], o_rh[i], mxs[i], flat, use, gamma, sums, out_i[i], out_d[i])


def _query_arrays(features: Features, which: Sequence[str], n_b: int, n_p: int) -> tuple[NDArray[np.float32], ...]:
    n_q = features.n_frames
    q_ro = np.ascontiguousarray(features.relative_orientations(), dtype=np.float32)
    q_rr = (np.ascontiguousarray(features.ranges, dtype=np.float32) if "rr" in which
            else np.zeros((n_q, n_p), np.float32))
    if "rh" in which:
        q_z = np.ascontiguousarray(rot.to_matrix(features.reference)[:, 2, :], dtype=np.float32)
        q_h = np.ascontiguousarray(features.heights, dtype=np.float32)
    else:
        q_z, q_h = np.zeros((n_q, 3), np.float32), np.zeros((n_q, n_b - 1), np.float32)
    return q_ro, q_rr, q_z, q_h


class FastSearch:
    """Eqs. 5.22-5.30 over all ``N`` rows, compiled (see the module docstring); a
    :class:`~inertia.reconstruct._search.NeighbourSearch`.

    Parameters
    ----------
    threads : worker threads (default: the CPUs this process may use, here 2); the compiled kernels release the GIL.
    use_numba : ``None`` (default) uses numba when installed; ``False`` runs the float64 reference path
        (:class:`~inertia.reconstruct._search.ExhaustiveSearch`), which is also what runs without numba.

    A query of one frame runs the **online** path (its rows split into one chunk per thread, the chunks' top-k
    merged); more frames run the **batch** path (threads over groups of 8 frames that share each cache block), or,
    above 250,000 rows, the online path frame by frame (measured faster there).
    Threads are plain Python threads over serial kernels rather than numba's ``parallel=True``: the same speed here,
    and a parallel kernel took over a minute to compile on this machine.
    """

    def __init__(self, threads: int | None = None, use_numba: bool | None = None) -> None:
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
            raise ValidationError(f"threads must be a positive integer, got {threads!r}")
        if use_numba and not HAVE_NUMBA:
            raise ValidationError("use_numba=True but numba is not installed: pip install 'inertia[fast]'")
        self.threads = threads
        self.use_numba = HAVE_NUMBA if use_numba is None else bool(use_numba)
        self._exact = ExhaustiveSearch()
        self._pool: ThreadPoolExecutor | None = None
        self._scratch: dict[int, tuple[NDArray[np.float32], ...]] = {}

    @property
    def n_threads(self) -> int:
        """Threads the search uses."""
        if self.threads is not None:
            return self.threads
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # pragma: no cover - not on Linux
            return max(1, os.cpu_count() or 1)

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> FastPrepared:
        if not self.use_numba:
            empty = np.zeros((0, 0, 0), np.float32)
            return FastPrepared(tuple(sensors), empty, np.zeros((0, db.n_rows), np.float32), empty,
                                self._exact.prepare(db, sensors))
        ro = np.ascontiguousarray(db.feature_ro(sensors).transpose(1, 2, 0), dtype=np.float32)
        rr = np.ascontiguousarray(db.feature_rr(sensors).T, dtype=np.float32)
        c = np.ascontiguousarray(db.relative_sensor_positions(sensors).transpose(1, 2, 0), dtype=np.float32)
        prepared = FastPrepared(tuple(sensors), ro, rr, c, None)
        self._warm(prepared)
        return prepared

    def _warm(self, p: FastPrepared) -> None:
        """Compile (or load from numba's cache: seconds in a fresh process) every kernel once, here rather than in
        the first timed frame (measured: `inertia reconstruct evaluate` reported 37 frames/s without this)."""
        n_b, n_p = p.ro.shape[0] + 1, p.rr.shape[0]
        q = (np.tile(np.array([1, 0, 0, 0], np.float32), (2, n_b - 1, 1)), np.zeros((2, n_p), np.float32),
             np.tile(np.array([0, 0, 1], np.float32), (2, 1)), np.zeros((2, n_b - 1), np.float32))
        use, g = np.ones(3, bool), np.ones(3)
        for equal in (True, False):
            self._online(p, [a[0] for a in q], use, g, equal, 1)
            _group(p.ro, p.rr, p.c, *q, _COEF, use, g, equal, 1, np.zeros((2, 1), np.int64), np.zeros((2, 1)))

    def query(self, prepared: FastPrepared, features: Features, k: int,
              gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        idx, d = self.neighbours(prepared, features, k, gamma)
        return idx, weights_over_k(d)

    def neighbours(self, prepared: FastPrepared, features: Features, k: int,
                   gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Rows ``(n_q, k)`` nearest first and their eq.-5.29 distances ``(n_q, k)`` (what eq. 5.30 weights)."""
        which = [f for f in ("ro", "rr", "rh") if float(gamma.get(f, 0.0)) > 0.0]
        if not which:
            raise ValidationError("no feature with a positive gamma")
        if prepared.exact is not None:
            dist = self._exact.kernel.distances(prepared.exact.kernel_state, features, which)
            d = combine(dist, gamma)
            idx = top_k(d, min(k, prepared.exact.n_rows))
            return idx, np.take_along_axis(d, idx, axis=1)
        g = np.array([float(gamma.get(f, 0.0)) for f in ("ro", "rr", "rh")])
        use = g > 0.0
        equal = bool(len(set(g[use].tolist())) == 1)
        qs = _query_arrays(features, which, len(prepared.sensors), prepared.rr.shape[0])
        kk = min(int(k), prepared.n_rows)
        if features.n_frames == 1:
            i, d = self._online(prepared, [q[0] for q in qs], use, g, equal, kk)
            return i[None], d[None]
        return self._batch(prepared, qs, use, g, equal, kk)

    def _executor(self) -> ThreadPoolExecutor:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(self.n_threads, thread_name_prefix="inertia-reconstruct")
        return self._pool

    def _map(self, fn: Any, jobs: list[tuple[Any, ...]]) -> list[Any]:
        if len(jobs) == 1 or self.n_threads == 1:
            return [fn(*j) for j in jobs]
        return [f.result() for f in [self._executor().submit(fn, *j) for j in jobs]]

    def _online(self, p: FastPrepared, q: list[NDArray[np.float32]], use: NDArray[np.bool_],
                g: NDArray[np.float64], equal: bool, k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        n = p.n_rows
        if n not in self._scratch:  # reused between frames: fresh pages cost more than the search at 1 M rows
            self._scratch[n] = tuple(np.empty(n, np.float32) for _ in range(4))
        o_ro, o_rr, o_rh, score = self._scratch[n]
        t = self.n_threads
        step = -(-n // t)
        step = -(-step // _BLOCK) * _BLOCK
        cuts = [(a, min(n, a + step)) for a in range(0, n, step)]
        mx = np.empty((len(cuts), 3), np.float32)
        mn = np.empty((len(cuts), 3), np.float32)
        self._map(_pass, [(p.ro, p.rr, p.c, *q, _COEF, use, a, b, o_ro, o_rr, o_rh, mx[c], mn[c])
                          for c, (a, b) in enumerate(cuts)])
        top = mx.max(axis=0)
        flat = ~(top > mn.min(axis=0))
        top_v = np.full((len(cuts), k), -np.inf, np.float32)
        top_i = np.zeros((len(cuts), k), np.int64)
        sums = np.zeros((len(cuts), 3))

        def part(c: int, a: int, b: int) -> int:
            _scores(o_ro, o_rr, o_rh, top, flat, use, g, equal, a, b, score, sums[c])
            return int(_select(score, a, b, min(k, b - a), top_v[c], top_i[c]))

        cnt = np.array(self._map(part, [(c, a, b) for c, (a, b) in enumerate(cuts)]), np.int64)
        idx = np.empty(k, np.int64)
        _merge(top_v, top_i, cnt, k, idx)
        d = np.empty(k)
        _combined(o_ro, o_rr, o_rh, top, flat, use, g, sums.sum(axis=0), idx, d)
        return idx, d

    def _batch(self, p: FastPrepared, qs: tuple[NDArray[np.float32], ...], use: NDArray[np.bool_],
               g: NDArray[np.float64], equal: bool, k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        n_q = qs[0].shape[0]
        out_i = np.zeros((n_q, k), np.int64)
        out_d = np.zeros((n_q, k))
        if p.n_rows > _TWO_PASS:
            # measured at N = 1 M (benchmarks/reconstruct.py): batches of 8 with (8, N) distance buffers 11.2
            # frames/s (memory-bound; that run shared the machine with another of ours), a two-pass kernel without
            # buffers (maxima, then each block recomputed in cache, groups of 32) 17.4 frames/s, one frame at a time
            # over both cores 27.5 frames/s in the same run: large batches run frame by frame
            for t in range(n_q):
                out_i[t], out_d[t] = self._online(p, [q[t] for q in qs], use, g, equal, k)
            return out_i, out_d
        self._map(_group, [(p.ro, p.rr, p.c, *(q[a:a + _GROUP] for q in qs), _COEF, use, g, equal, k,
                            out_i[a:a + _GROUP], out_d[a:a + _GROUP]) for a in range(0, n_q, _GROUP)])
        return out_i, out_d

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_pool"], state["_scratch"] = None, {}
        return state
