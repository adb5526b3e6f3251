"""Units: canonical names, conversion to SI, and plausibility checks at the library's boundaries.

Canonical SI units of inertia (see ``docs/conventions.md``):

========================  ==========
quantity                  unit
========================  ==========
time                      ``s``
specific force (acc)      ``m/s^2``
angular velocity (gyr)    ``rad/s``
magnetic flux density     ``uT``
pressure                  ``Pa``
angle                     ``rad``
length / position         ``m``
velocity                  ``m/s``
received signal strength  ``dBm``
dimensionless             ``1`` (quaternions, masks, labels)
no physical unit given    ``a.u.`` (kept as declared, never converted)
========================  ==========

Standard gravity is :data:`STANDARD_GRAVITY` = 9.80665 m/s^2 (the thesis rounds it to 9.81).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import InertiaWarning, UnitError, ValidationError
from inertia.core.masks import runs
from inertia.core.results import ResultMixin

__all__ = [
    "as_vectors",
    "PHYSICAL_MAX",
    "RATE_RANGE_HZ",
    "SI_UNITS",
    "STANDARD_GRAVITY",
    "STILL_GYRO_MAX",
    "GyroStillCheck",
    "beyond_physical_range",
    "first_impossible",
    "check_gyro_still",
    "check_plausible",
    "convert",
    "normalize_unit",
    "row_norms",
    "si_unit_of",
    "to_si",
]

STANDARD_GRAVITY = 9.80665
"""Standard gravity in m/s^2 (used for every g conversion)."""

# unit -> (SI unit, factor): value_SI = value * factor (all conversions here are linear without offset)
_FACTORS: dict[str, tuple[str, float]] = {
    "s": ("s", 1.0),
    "ms": ("s", 1e-3),
    "us": ("s", 1e-6),
    "min": ("s", 60.0),
    "m/s^2": ("m/s^2", 1.0),
    "g": ("m/s^2", STANDARD_GRAVITY),
    "mg": ("m/s^2", STANDARD_GRAVITY * 1e-3),
    "rad/s": ("rad/s", 1.0),
    "deg/s": ("rad/s", np.pi / 180.0),
    "uT": ("uT", 1.0),
    "nT": ("uT", 1e-3),
    "mT": ("uT", 1e3),
    "T": ("uT", 1e6),
    "G": ("uT", 100.0),  # gauss
    "mG": ("uT", 0.1),  # milligauss
    "Pa": ("Pa", 1.0),
    "hPa": ("Pa", 100.0),
    "kPa": ("Pa", 1000.0),
    "rad": ("rad", 1.0),
    "deg": ("rad", np.pi / 180.0),
    "m": ("m", 1.0),
    "cm": ("m", 1e-2),
    "mm": ("m", 1e-3),
    "m/s": ("m/s", 1.0),
    "dBm": ("dBm", 1.0),
    "1": ("1", 1.0),
    "a.u.": ("a.u.", 1.0),
    "degC": ("degC", 1.0),
}

_ALIASES: dict[str, str] = {
    "m/s2": "m/s^2",
    "m/s²": "m/s^2",
    "m s^-2": "m/s^2",
    "m s-2": "m/s^2",
    "mps2": "m/s^2",
    "gravity": "g",
    "milli g": "mg",
    "millig": "mg",
    "rad s^-1": "rad/s",
    "rad s-1": "rad/s",
    "rps": "rad/s",
    "°/s": "deg/s",
    "dps": "deg/s",
    "deg s^-1": "deg/s",
    "µT": "uT",
    "μT": "uT",
    "microtesla": "uT",
    "gauss": "G",
    "Gs": "G",
    "mGs": "mG",
    "milligauss": "mG",
    "mbar": "hPa",
    "millibar": "hPa",
    "°": "deg",
    "degree": "deg",
    "degrees": "deg",
    "sec": "s",
    "seconds": "s",
    "msec": "ms",
    "µs": "us",
    "μs": "us",
    "meter": "m",
    "metre": "m",
    "": "1",
    "-": "1",
    "dimensionless": "1",
    "au": "a.u.",
    "a.u": "a.u.",
    "arbitrary": "a.u.",
    "°C": "degC",
}

SI_UNITS = frozenset(si for si, _ in _FACTORS.values())
"""The units inertia uses at its boundaries (plus the declared ``a.u.``)."""


def as_vectors(values: ArrayLike, name: str = "values", unit: str = "m/s^2") -> NDArray[np.float64]:
    """``values`` as a float64 ``(n, 3)`` array (time first, x/y/z in ``unit``), or a :class:`ValidationError`
    naming ``name``, the expected layout and the shape given."""
    a = np.asarray(values, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValidationError(f"{name} must be (n, 3) (time first, x/y/z in {unit}), got shape {a.shape}")
    return a


def normalize_unit(unit: str) -> str:
    """Return the canonical spelling of ``unit`` (e.g. ``'m/s²'`` -> ``'m/s^2'``, ``'°/s'`` -> ``'deg/s'``).

    Raises :class:`UnitError` for a unit inertia does not know.
    """
    if not isinstance(unit, str):
        raise UnitError(f"a unit must be a string, got {type(unit).__name__}")
    u = unit.strip()
    u = _ALIASES.get(u, _ALIASES.get(u.lower(), u))
    if u not in _FACTORS:
        known = ", ".join(sorted(_FACTORS))
        raise UnitError(f"unknown unit {unit!r}; known units: {known}")
    return u


def si_unit_of(unit: str) -> str:
    """The SI unit that ``unit`` converts to (``'deg/s'`` -> ``'rad/s'``; ``'a.u.'`` stays ``'a.u.'``)."""
    return _FACTORS[normalize_unit(unit)][0]


def convert(values: ArrayLike, from_unit: str, to_unit: str) -> NDArray[np.float64]:
    """Convert ``values`` from ``from_unit`` to ``to_unit`` (same physical dimension), as float64.

    >>> float(convert(1.0, "g", "m/s^2"))
    9.80665
    """
    f, t = normalize_unit(from_unit), normalize_unit(to_unit)
    (si_f, k_f), (si_t, k_t) = _FACTORS[f], _FACTORS[t]
    if si_f != si_t:
        raise UnitError(f"cannot convert {from_unit!r} ({si_f}) to {to_unit!r} ({si_t}): different dimensions")
    arr = np.asarray(values, dtype=np.float64)
    return arr if k_f == k_t else arr * (k_f / k_t)


def to_si(values: ArrayLike, unit: str) -> tuple[NDArray[np.float64], str]:
    """Convert ``values`` to the SI unit of ``unit``; return ``(values_si, si_unit)``."""
    si = si_unit_of(unit)
    return convert(values, unit, si), si


# Plausible ranges of the median vector norm of a body-worn sensor channel, per SI unit, used to catch a
# gyroscope given in deg/s but declared rad/s and the like. Wide on purpose: they only catch factor errors.
_PLAUSIBLE_MEDIAN_NORM: dict[str, tuple[float, float]] = {
    "m/s^2": (2.0, 60.0),  # a worn accelerometer's median |a| is near g = 9.81 (0.0-1.5 means g units)
    "rad/s": (0.0, 15.0),  # human motion: median |w| is well under 15 rad/s (deg/s data gives tens to hundreds)
    "uT": (5.0, 500.0),  # Earth field is 25-65 uT; gauss data gives ~0.5, nT data ~50,000
}


def check_plausible(values: ArrayLike, unit: str, *, name: str = "signal",
                    norms: ArrayLike | None = None, sq_norms: ArrayLike | None = None) -> None:
    """Raise :class:`UnitError` if the median norm of ``values`` (shape ``(n, 3)``) contradicts ``unit``.

    Used at the boundary of algorithms that need SI input (e.g. an accelerometer in g declared as m/s^2 has a
    median norm near 1, not 9.81). Units without a known plausible range are not checked. ``norms`` (or
    ``sq_norms``, their squares): the row norms of ``values`` when the caller has them already (``values`` in an SI
    unit then), so they are not computed twice; the median of the squares is the square of the median.
    """
    u = normalize_unit(unit)
    si = si_unit_of(u)
    if si not in _PLAUSIBLE_MEDIAN_NORM:
        return
    power = 1
    if sq_norms is not None and u == si:
        norms, power = np.asarray(sq_norms, dtype=np.float64), 2
        if not np.isfinite(norms.max()):  # a NaN/inf entry or an overflowing square: those rows' norms exactly
            odd = ~np.isfinite(norms)
            norms = np.sqrt(norms)
            norms[odd] = row_norms(np.asarray(values, dtype=np.float64)[odd])
            power = 1
    elif norms is None or u != si:
        arr = convert(values, u, si)
        if arr.ndim != 2 or arr.shape[0] == 0:
            return
        norms = row_norms(arr)
    norms = np.asarray(norms, dtype=np.float64)
    finite = np.isfinite(norms)
    if not finite.all():
        norms = norms[finite]
    if norms.size == 0:
        return
    lo, hi = _PLAUSIBLE_MEDIAN_NORM[si]
    half = norms.size // 2
    # squares: compared with the squared bounds narrowed by 1e-12, so that rounding can only send a borderline case
    # to the exact median below, never accept one
    top, bottom = (hi, lo) if power == 1 else (hi * hi * (1 - 1e-12), lo * lo * (1 + 1e-12))
    if np.count_nonzero(norms <= top) > half and np.count_nonzero(norms >= bottom) > half:
        return  # more than half on each side of the range: the median is inside (no sort needed)
    med = float(np.median(norms if power == 1 else np.sqrt(norms)))  # of the norms: for even n, not of the squares
    if not lo <= med <= hi:
        hint = {
            "m/s^2": "an accelerometer in g must be declared 'g' (or converted with to_si)",
            "rad/s": "a gyroscope in deg/s must be declared 'deg/s' (or converted with to_si)",
            "uT": "a magnetometer in gauss/nT must be declared so; one without physical unit is 'a.u.'",
        }[si]
        raise UnitError(
            f"{name}: median norm {med:.4g} {si} is outside the plausible range [{lo}, {hi}] for a body-worn "
            f"sensor in {unit!r}; {hint}"
        )


def row_norms(values: ArrayLike) -> NDArray[np.float64]:
    """Euclidean norm of each row of ``values`` (``(n, k)``, or ``(n,)`` for its absolute values), without overflow.

    ``np.linalg.norm`` squares first, so a finite row of 1e200 gets norm inf; here each row is scaled by its
    largest entry first. A row with a NaN or an infinite entry gets NaN or inf as usual.
    """
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 1:
        return np.abs(arr)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        big = np.max(np.abs(arr), axis=1) if arr.shape[1] else np.zeros(arr.shape[0])
        safe = np.where((big > 0) & np.isfinite(big), big, 1.0)
        out = safe * np.sqrt(np.sum((arr / safe[:, None]) ** 2, axis=1))
    return np.where(np.isfinite(big), out, big)


PHYSICAL_MAX: dict[str, float] = {
    "m/s^2": 1.0e4,  # about 1000 g; body-worn high-g accelerometers stop at 200-400 g
    "rad/s": 1.0e3,  # 57,000 deg/s; the widest MEMS gyroscopes saturate near 70 rad/s (4000 deg/s)
    "uT": 1.0e4,  # 100 gauss; magnetometers saturate at 0.8-5 mT, the Earth field is 25-65 uT
    "Pa": 1e9,  # 10 kbar
    "m": 1e8,  # more than the Earth's circumference (covers map coordinates in metres)
    "m/s": 3e8,  # the speed of light
    "rad": 1e6,  # about 160,000 turns of an unwrapped angle
    "dBm": 300.0,  # received power; 100 dBm is already 10 MW
    "degC": 1e4,
    "a.u.": 1e15,  # no physical unit: no raw count of a sensor's converter (at most 32 bits) comes near it
    "1": 1e15,
}
"""Largest magnitude per SI unit that a sample of a human-motion recording can have (a component for readers,
a vector norm for the orientation methods): far above every sensor's range, so only damaged data (a flipped
exponent byte gives 1e34, a wrong scale) goes past it. Readers refuse such samples (``inertia.io._checks``);
``estimate_orientation`` treats them as gaps (:func:`beyond_physical_range`). The one table of both."""


RATE_RANGE_HZ: tuple[float, float] = (1e-6, 1e7)
"""Sampling rates a recording can declare (Hz): one sample in 11.6 days to 10 MHz (IMUs run at up to a few kHz,
optical mocap at up to 2 kHz, the audio or EEG streams of an XDF file at up to about 100 kHz). A rate outside is
damage (``1e300``), refused by every reader (``inertia.io._checks.check_rate``)."""


def beyond_physical_range(values: ArrayLike, unit: str) -> NDArray[np.bool_]:
    """Rows of ``values`` (``(n, 3)`` in ``unit``) whose norm exceeds :data:`PHYSICAL_MAX` (``(n,)`` bool).

    Non-finite rows are not flagged (they are missing samples, handled as NaN); units without a known range
    flag nothing.
    """
    u = normalize_unit(unit)
    si = si_unit_of(u)
    arr = np.asarray(values, dtype=np.float64)
    if si not in PHYSICAL_MAX or arr.ndim != 2:
        return np.zeros(arr.shape[:1], dtype=bool)
    norms = row_norms(convert(arr, u, si))
    return np.isfinite(norms) & (norms > PHYSICAL_MAX[si]) & np.all(np.isfinite(arr), axis=1)


STILL_GYRO_MAX = 0.05
"""Largest plausible bias (rad/s) a gyroscope reads at rest: the median over 1 s rest blocks of ``|mean ω|`` across
gravity. Measured with :func:`check_gyro_still` (rest found from the accelerometer): 0.001-0.009 on BROAD's 17
trials, up to 0.013 on HAPT (41), 0.030 on 80 DSADS recordings (215 sensors), 0.058 on RepoIMU's pendulum (no true
rest: a slow swing keeps the accelerometer nearly constant; 2 of 92 exceed 0.05). The same data in deg/s declared as
rad/s reads 57.3 times more: at least 0.059 (BROAD), 0.060, 0.27, 0.086. See ``docs/reliability.md``."""

_DEG_PER_RAD = 180.0 / np.pi


@dataclass(frozen=True)
class GyroStillCheck(ResultMixin):
    """What :func:`check_gyro_still` measured: ``level`` is the median ``|ω|`` (rad/s, after converting the
    declared unit) over ``still_s`` seconds (``samples`` samples) of rest; ``looks_like_deg_s`` when it exceeds
    :data:`STILL_GYRO_MAX`, and then ``message`` says so (the text of the warning, for a reader's quirk notes)."""

    name: str
    level: float
    still_s: float
    samples: int
    looks_like_deg_s: bool
    message: str | None = None


def _acc_still_blocks(acc: NDArray[np.float64], rate: float, window_s: float,
                      acc_std: float) -> tuple[NDArray[np.bool_], int]:
    """Rest per block of ``w`` samples (``w`` from ``window_s``), ``(n // w,)`` bool, and ``w``: every accelerometer
    axis varies by less than ``acc_std`` m/s^2 and the mean is within 2 m/s^2 of g; judged without the gyroscope
    (whose unit is the question)."""
    n = acc.shape[0]
    w = max(5, round(min(window_s * rate, n + 1)))
    nb = n // w
    if nb == 0:
        return np.zeros(0, dtype=bool), w
    used = acc[: nb * w]
    weights = np.full(w, 1.0 / w)
    with np.errstate(invalid="ignore", over="ignore"):
        # each block's mean and mean square as matrix-vector products, std = sqrt(E[a^2] - E[a]^2) (clipped at 0):
        # numpy's reductions over the middle axis of row-major blocks (channels are C-contiguous) and its
        # broadcasting over their 3 components are several times slower. Against the 0.15 m/s^2 threshold, the
        # one-pass formula's cancellation (~1e-12 m/s^2 at g) does not matter
        mean = np.matmul(used.reshape(nb, w, acc.shape[1]).transpose(0, 2, 1), weights)
        mean_sq = np.matmul((used * used).reshape(nb, w, acc.shape[1]).transpose(0, 2, 1), weights)
        std = np.sqrt(np.maximum(mean_sq - mean * mean, 0.0))
        # a block with a NaN or inf entry has a NaN or inf std or mean: neither quiet nor near g
        quiet = np.all(std < acc_std, axis=1)
        near_g = np.abs(row_norms(mean) - STANDARD_GRAVITY) < 2.0
    return quiet & near_g, w


def _block_mask(blocks: NDArray[np.bool_], w: int, n: int) -> NDArray[np.bool_]:
    """The ``(n,)`` sample mask of per-block flags (blocks of ``w`` samples; the last partial block: False)."""
    still = np.zeros(n, dtype=bool)
    still[: blocks.size * w] = np.repeat(blocks, w)
    return still


def _acc_still(acc: NDArray[np.float64], rate: float, window_s: float, acc_std: float) -> NDArray[np.bool_]:
    """Samples in the rest blocks of :func:`_acc_still_blocks`, ``(n,)`` bool."""
    blocks, w = _acc_still_blocks(acc, rate, window_s, acc_std)
    return _block_mask(blocks, w, acc.shape[0])


def _block_rate_bound(norms: NDArray[np.float64], blocks: NDArray[np.bool_], w: int) -> float:
    """A cheap upper bound of :func:`_rest_rate_bound` for a rest mask made of whole blocks of ``w`` samples
    (``blocks``, as :func:`_acc_still_blocks` gives): a window of ``w`` samples inside a run of rest blocks covers
    parts of at most two neighbouring blocks, so its mean ``|ω|`` is at most the sum of their two block means
    (NaN, so no bound, when a rest block has a non-finite norm). About 10x cheaper than the exact windowed maximum."""
    if not blocks.any():
        return 0.0
    mean = norms[: blocks.size * w].reshape(blocks.size, w).sum(axis=1) / w
    rest = np.where(blocks, mean, 0.0)
    pair = rest[:-1] + rest[1:]  # a neighbour outside the rest contributes 0: the window stays in one block then
    return float(max(rest.max(), pair.max() if pair.size else 0.0))


def _across_gravity(g: NDArray[np.float64], a: NDArray[np.float64], window_s: float,
                    rate: float, rows: NDArray[np.bool_] | None = None) -> NDArray[np.float64]:
    """``ω`` without its component along gravity (the local mean of ``a`` over ``window_s``), ``(n, 3)``.

    While the accelerometer holds still, a real rotation can only be about the vertical (a turn in place keeps
    gravity fixed in the sensor frame); what the gyroscope reads across gravity is its bias and noise.
    ``rows``: compute only these samples (the others are NaN); no row's value depends on another's.
    """
    n = a.shape[0]
    w = max(1, round(min(window_s * rate, n)))
    h = w // 2
    out = np.full(g.shape, np.nan)
    for s0, s1 in [(0, n)] if rows is None else runs(rows):
        # the window of row i is a[clip(i - h) : clip(i - h + w)]; its sum from one cumulative sum over the span,
        # padded so that both ends are plain slices (a clipped index repeats the first or last partial sum)
        e0, e1 = max(0, s0 - h), min(n, s1 - h + w)
        seg = a[e0:e1]
        c = np.zeros((e1 - e0 + 1 + (e0 - s0 + h) + (s1 - h + w - e1), 3))
        body = c[e0 - s0 + h + 1: e0 - s0 + h + 1 + e1 - e0]
        np.cumsum(np.where(np.isfinite(seg), seg, 0.0), axis=0, out=body)
        c[e0 - s0 + h + 1 + e1 - e0:] = c[e0 - s0 + h + e1 - e0]
        i = np.arange(s0, s1)
        count = np.clip(i - h + w, 0, n) - np.clip(i - h, 0, n)
        up = (c[w: w + s1 - s0] - c[: s1 - s0]) / np.maximum(count, 1)[:, None]
        sq = np.einsum("ij,ij->i", up, up)
        norm = np.sqrt(sq)
        odd = ~((sq > 1e-290) & (sq < 1e290))  # NaN, zero, huge or tiny: the overflow-safe norm
        if odd.any():
            norm[odd] = row_norms(up[odd])
        with np.errstate(invalid="ignore", divide="ignore"):
            up /= norm[:, None]
            gi = g[s0:s1]
            out[s0:s1] = gi - np.einsum("ij,ij->i", gi, up)[:, None] * up
    return out


def _rest_rate_bound(g: NDArray[np.float64], mask: NDArray[np.bool_], w: int,
                     norms: ArrayLike | None = None) -> float:
    """The largest mean ``|ω|`` over ``w`` consecutive samples inside a run of ``mask`` (inf if any is not finite):
    every block :func:`check_gyro_still` counts lies in such a run, and ``|mean v| <= mean |v| <= mean |ω|`` for
    ``v`` the rate across gravity, so its level cannot exceed this."""
    best = 0.0
    nrm = None if norms is None else np.asarray(norms, dtype=np.float64)
    for lo, hi in runs(mask, min_length=w):
        seg = g[lo:hi]
        c = np.zeros(hi - lo + 1)
        np.cumsum(np.sqrt(np.einsum("ij,ij->i", seg, seg)) if nrm is None else nrm[lo:hi], out=c[1:])
        top = float(np.max(c[w:] - c[:-w])) / w
        if not np.isfinite(top):
            return np.inf
        best = max(best, top)
    return best


def check_gyro_still(
    gyr: ArrayLike,
    unit: str = "rad/s",
    *,
    rate: float,
    still: ArrayLike | None = None,
    acc: ArrayLike | None = None,
    acc_unit: str = "m/s^2",
    name: str = "gyr",
    min_still_s: float = 2.0,
    window_s: float = 1.0,
    acc_std: float = 0.15,
    warn: bool = True,
    quick: bool = False,
    gyr_norms: ArrayLike | None = None,
) -> GyroStillCheck | None:
    """Check a gyroscope's reading at rest against its declared unit: catch deg/s data declared as rad/s.

    Parameters
    ----------
    gyr : array_like, shape (n, 3)
        Angular rate in ``unit`` (any unit convertible to rad/s; others are not checked).
    rate : float
        Sampling rate, Hz.
    still : array_like of bool, shape (n,), optional
        The rest phase, e.g. a dataset's annotation (BROAD's ``~movement``).
    acc : array_like, shape (n, 3), optional
        Specific force in ``acc_unit``. Without ``still``, rest is found from it: blocks of ``window_s`` s where
        each axis varies by less than ``acc_std`` m/s^2 (std) and the mean norm is within 2 m/s^2 of g. With it,
        only the rate across gravity counts (a turn in place about the vertical keeps the accelerometer still).
    min_still_s : float
        Rest needed to judge, s.
    warn : bool
        Emit an :class:`InertiaWarning` when the reading looks like deg/s.
    quick : bool
        Return ``None`` at once when even the largest mean ``|ω|`` over any ``window_s`` of rest is under
        :data:`STILL_GYRO_MAX` (then no rest block's ``|mean ω|`` across gravity can exceed it: nothing to report),
        for callers that only want the warning; otherwise measure as usual. ``gyr_norms``: the row norms of
        ``gyr`` in rad/s when the caller has them already (the quick bound uses them).

    Returns
    -------
    GyroStillCheck or None
        ``level`` is the median over the ``window_s`` rest blocks of ``|mean ω|`` (rad/s as declared): the bias
        the gyroscope reads at rest, oscillations and noise averaged out. Above :data:`STILL_GYRO_MAX` the data
        looks like deg/s. ``None`` when there is too little rest to judge (or the unit is not an angular rate), or,
        with ``quick``, when the reading is surely plausible.

    Notes
    -----
    This catches what the median check of :func:`check_plausible` misses: deg/s data of slow motion, whose median
    ``|ω|`` stays below 15 "rad/s". It cannot catch a recording without rest, nor a deg/s gyroscope whose bias is
    below ~0.05 deg/s (calibrated out); a rad/s gyroscope with a bias above ~2.9 deg/s is reported too (the
    message gives both readings), and so is slow rotation across gravity that barely moves the accelerometer.
    """
    u = normalize_unit(unit)
    if si_unit_of(u) != "rad/s":
        return None
    g = convert(gyr, u, "rad/s")
    if g.ndim != 2 or g.shape[0] == 0 or g.shape[1] != 3:
        return None
    if isinstance(rate, bool) or not (np.isfinite(rate) and rate > 0):
        raise ValidationError(f"rate must be a finite positive number of Hz, got {rate!r}")
    if still is None and acc is None:
        raise ValidationError("check_gyro_still needs still= (a rest mask) or acc= (to find rest)")
    if acc is not None:
        a = convert(acc, normalize_unit(acc_unit), "m/s^2")
        if a.shape != g.shape:
            raise ValidationError(f"acc has shape {a.shape}, {name} has {g.shape}")
    if still is not None:
        mask = np.asarray(still, dtype=bool).reshape(-1)
        if mask.shape[0] != g.shape[0]:
            raise ValidationError(f"still has {mask.shape[0]} samples, {name} has {g.shape[0]}")
    else:
        blocks, w_blocks = _acc_still_blocks(a, float(rate), window_s, acc_std)
        if quick:
            nrm = (np.sqrt(np.einsum("ij,ij->i", g, g)) if gyr_norms is None
                   else np.asarray(gyr_norms, dtype=np.float64))
            if _block_rate_bound(nrm, blocks, w_blocks) * (1.0 + 1e-6) <= STILL_GYRO_MAX:  # NaN fails: exact below
                return None
        mask = _block_mask(blocks, w_blocks, g.shape[0])
    w = max(5, round(min(window_s * rate, g.shape[0] + 1)))
    if quick and _rest_rate_bound(g, mask, w, gyr_norms) * (1.0 + 1e-6) <= STILL_GYRO_MAX:
        return None
    vec = g if acc is None else _across_gravity(g, a, window_s, float(rate), rows=mask)  # only rest rows count
    ok = np.zeros_like(mask)
    for lo, hi in runs(mask, min_length=w):  # only runs of a whole block can count
        ok[lo:hi] = np.all(np.isfinite(vec[lo:hi]), axis=1)
    means = [vec[lo: lo + (hi - lo) // w * w].reshape(-1, w, 3).mean(axis=1) for lo, hi in runs(ok, min_length=w)]
    n_blocks = sum(m.shape[0] for m in means)
    if n_blocks == 0 or n_blocks * w < min_still_s * rate:
        return None
    level = float(np.median(row_norms(np.concatenate(means))))
    still_s = n_blocks * w / rate
    bad = level > STILL_GYRO_MAX
    msg = None
    if bad:
        msg = (f"{name}: at rest ({still_s:.1f} s) it reads {level:.3g} rad/s as declared ({unit!r}; the median bias "
               f"over {n_blocks} rest blocks); a still gyroscope in rad/s reads under {STILL_GYRO_MAX}. It looks like "
               f"deg/s (then a bias of {level / _DEG_PER_RAD:.3g} rad/s): declare it 'deg/s', or it is a rad/s "
               f"gyroscope with a bias of {level * _DEG_PER_RAD:.3g} deg/s")
        if warn:
            warnings.warn(msg, InertiaWarning, stacklevel=2)
    return GyroStillCheck(name, level, float(still_s), int(n_blocks * w), bool(bad), msg)


def physical_limit(unit: str) -> float | None:
    """The largest ``|value|`` (in ``unit``) a sample can physically have, or None when ``unit`` has no bound.

    >>> physical_limit("mm")
    100000000000.0
    """
    u = normalize_unit(unit)
    si, factor = _FACTORS[u]
    top = PHYSICAL_MAX.get(si)
    return None if top is None else top / factor


def first_impossible(values: ArrayLike, unit: str, *, nan_allowed: bool = True
                     ) -> tuple[int, int, float] | None:
    """The first sample (in file order) that no measurement in ``unit`` can be, or None.

    ``values`` is ``(n,)`` or ``(n, ...)`` (axis 0 the sample). A sample is impossible when it is ``±inf``, beyond
    :func:`physical_limit`, or (``nan_allowed=False``) NaN. Returns ``(row, column, value)``, the column counted
    in the row flattened; integer, boolean and empty arrays are never impossible.
    """
    arr = np.asarray(values)
    if arr.dtype.kind not in "fc" or arr.size == 0:
        return None
    flat = arr.reshape(arr.shape[0], -1) if arr.ndim else arr.reshape(1, 1)
    limit = physical_limit(unit)
    nan = np.isnan(flat)
    with np.errstate(invalid="ignore"):
        bad = np.isinf(flat) if limit is None else ~(np.abs(flat) <= limit) & ~nan
    if not nan_allowed:
        bad |= nan
    if not bad.any():
        return None
    row, col = (int(v) for v in np.argwhere(bad)[0])
    return row, col, flat[row, col].item()
