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

__all__ = [
    "PHYSICAL_MAX_NORM",
    "SI_UNITS",
    "STANDARD_GRAVITY",
    "STILL_GYRO_MAX",
    "GyroStillCheck",
    "beyond_physical_range",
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


def check_plausible(values: ArrayLike, unit: str, *, name: str = "signal") -> None:
    """Raise :class:`UnitError` if the median norm of ``values`` (shape ``(n, 3)``) contradicts ``unit``.

    Used at the boundary of algorithms that need SI input (e.g. an accelerometer in g declared as m/s^2 has a
    median norm near 1, not 9.81). Units without a known plausible range are not checked.
    """
    u = normalize_unit(unit)
    si = si_unit_of(u)
    if si not in _PLAUSIBLE_MEDIAN_NORM:
        return
    arr = convert(values, u, si)
    if arr.ndim != 2 or arr.shape[0] == 0:
        return
    norms = row_norms(arr)
    norms = norms[np.isfinite(norms)]
    if norms.size == 0:
        return
    med = float(np.median(norms))
    lo, hi = _PLAUSIBLE_MEDIAN_NORM[si]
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


PHYSICAL_MAX_NORM: dict[str, float] = {
    "rad/s": 1000.0,  # 57,000 deg/s; the widest MEMS gyroscopes saturate near 70 rad/s (4000 deg/s)
    "m/s^2": 1.0e4,  # about 1000 g; body-worn high-g accelerometers stop at 200-400 g
    "uT": 1.0e4,  # 100 gauss; magnetometers saturate at 0.8-5 mT, the Earth field is 25-65 uT
}
"""Largest vector norm per SI unit that a body-worn sensor can report: a finite sample beyond it is corrupt (a
flipped byte, a wrong scale), not a measurement. Far above every sensor's range, so a real sample never reaches it."""


def beyond_physical_range(values: ArrayLike, unit: str) -> NDArray[np.bool_]:
    """Rows of ``values`` (``(n, 3)`` in ``unit``) whose norm exceeds :data:`PHYSICAL_MAX_NORM` (``(n,)`` bool).

    Non-finite rows are not flagged (they are missing samples, handled as NaN); units without a known range
    flag nothing.
    """
    u = normalize_unit(unit)
    si = si_unit_of(u)
    arr = np.asarray(values, dtype=np.float64)
    if si not in PHYSICAL_MAX_NORM or arr.ndim != 2:
        return np.zeros(arr.shape[:1], dtype=bool)
    norms = row_norms(convert(arr, u, si))
    return np.isfinite(norms) & (norms > PHYSICAL_MAX_NORM[si]) & np.all(np.isfinite(arr), axis=1)


STILL_GYRO_MAX = 0.1
"""Largest plausible median ``|ω|`` (rad/s) of a gyroscope at rest. A still MEMS gyroscope reads its bias plus
noise: 0.003-0.011 rad/s on BROAD's 17 trials, up to ~0.05 rad/s (3 deg/s) for an uncalibrated consumer part. The
same data in deg/s declared as rad/s reads 57.3 times more: 0.18-0.61 on BROAD. See ``docs/reliability.md``."""

_DEG_PER_RAD = 180.0 / np.pi


@dataclass(frozen=True)
class GyroStillCheck:
    """What :func:`check_gyro_still` measured: ``level`` is the median ``|ω|`` (rad/s, after converting the
    declared unit) over ``still_s`` seconds (``samples`` samples) of rest; ``looks_like_deg_s`` when it exceeds
    :data:`STILL_GYRO_MAX`, and then ``message`` says so (the text of the warning, for a reader's quirk notes)."""

    name: str
    level: float
    still_s: float
    samples: int
    looks_like_deg_s: bool
    message: str | None = None


def _acc_still(acc: NDArray[np.float64], rate: float, window_s: float, acc_std: float) -> NDArray[np.bool_]:
    """Samples in blocks of ``window_s`` where every accelerometer axis varies by less than ``acc_std`` m/s^2 and
    the mean is within 2 m/s^2 of g: rest, judged without the gyroscope (whose unit is the question)."""
    n = acc.shape[0]
    w = max(5, round(window_s * rate))
    nb = n // w
    still = np.zeros(n, dtype=bool)
    if nb == 0:
        return still
    blocks = acc[: nb * w].reshape(nb, w, acc.shape[1])
    with np.errstate(invalid="ignore"):
        ok = np.all(np.isfinite(blocks), axis=(1, 2))
        quiet = np.all(np.std(blocks, axis=1) < acc_std, axis=1)
        near_g = np.abs(row_norms(np.mean(blocks, axis=1)) - STANDARD_GRAVITY) < 2.0
    still[: nb * w] = np.repeat(ok & quiet & near_g, w)
    return still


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
) -> GyroStillCheck | None:
    """Check a gyroscope's reading at rest against its declared unit: catch deg/s data declared as rad/s.

    ``gyr``: ``(n, 3)`` in ``unit``; ``rate``: Hz. The rest phase is ``still`` (``(n,)`` bool, e.g. a dataset's
    annotation such as BROAD's ``~movement``) or, without it, found from ``acc`` (``(n, 3)`` in ``acc_unit``):
    blocks of ``window_s`` seconds where each accelerometer axis has a std below ``acc_std`` m/s^2 and the mean
    norm is near g. With at least ``min_still_s`` seconds of rest, the median ``|ω|`` there is compared with
    :data:`STILL_GYRO_MAX`; above it an :class:`InertiaWarning` names the channel and the level (unless
    ``warn=False``). Returns the measurement, or ``None`` when there is not enough rest (or no rad/s-convertible
    unit) to judge.

    This catches the slow-motion case the median check of :func:`check_plausible` misses (deg/s data of a
    recording whose median ``|ω|`` stays below 15 "rad/s"). It cannot catch a recording without rest, nor a
    deg/s gyroscope whose bias was removed and whose noise is below ~0.06 deg/s per axis; a rad/s gyroscope with
    a bias above ~5.7 deg/s is reported as well (the message says both readings).
    """
    u = normalize_unit(unit)
    if si_unit_of(u) != "rad/s":
        return None
    g = convert(gyr, u, "rad/s")
    if g.ndim != 2 or g.shape[0] == 0:
        return None
    if not (np.isfinite(rate) and rate > 0):
        raise ValidationError(f"rate must be a finite positive number of Hz, got {rate}")
    if still is not None:
        mask = np.asarray(still, dtype=bool).reshape(-1)
        if mask.shape[0] != g.shape[0]:
            raise ValidationError(f"still has {mask.shape[0]} samples, {name} has {g.shape[0]}")
    elif acc is not None:
        a = convert(acc, normalize_unit(acc_unit), "m/s^2")
        if a.shape != g.shape:
            raise ValidationError(f"acc has shape {a.shape}, {name} has {g.shape}")
        mask = _acc_still(a, float(rate), window_s, acc_std)
    else:
        raise ValidationError("check_gyro_still needs still= (a rest mask) or acc= (to find rest)")
    norms = row_norms(g)
    use = mask & np.isfinite(norms)
    if use.sum() < min_still_s * rate:
        return None
    level = float(np.median(norms[use]))
    bad = level > STILL_GYRO_MAX
    msg = None
    if bad:
        msg = (f"{name}: at rest ({use.sum() / rate:.1f} s) it reads a median |w| of {level:.3g} rad/s as declared "
               f"({unit!r}); a still gyroscope in rad/s reads under {STILL_GYRO_MAX} (bias and noise). It looks like "
               f"deg/s (then {level / _DEG_PER_RAD:.3g} rad/s at rest): declare it 'deg/s', or it has a bias of "
               f"{level * _DEG_PER_RAD:.3g} deg/s")
        if warn:
            warnings.warn(msg, InertiaWarning, stacklevel=2)
    return GyroStillCheck(name, level, float(use.sum() / rate), int(use.sum()), bool(bad), msg)
