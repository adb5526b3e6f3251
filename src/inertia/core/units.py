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

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import UnitError

__all__ = [
    "SI_UNITS",
    "STANDARD_GRAVITY",
    "check_plausible",
    "convert",
    "normalize_unit",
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
    norms = np.linalg.norm(arr, axis=1)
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


# Largest magnitude a sample of each SI unit can physically have in a human-motion recording, generous by orders of
# magnitude: only damaged data (a flipped exponent byte gives 1e34) goes past them. Readers refuse such samples.
_PHYSICAL_MAX_ABS: dict[str, float] = {
    "m/s^2": 1e5,  # 10,000 g; body-worn accelerometers saturate at 16-400 g
    "rad/s": 1e4,  # MEMS gyroscopes saturate at 35-70 rad/s (2000-4000 deg/s)
    "uT": 1e8,  # 100 T; the strongest continuous laboratory fields are 45 T, the Earth's about 50 uT
    "Pa": 1e9,  # 10 kbar
    "m": 1e8,  # more than the Earth's circumference (covers map coordinates in metres)
    "m/s": 3e8,  # the speed of light
    "rad": 1e6,  # about 160,000 turns of an unwrapped angle
    "dBm": 300.0,  # received power; 100 dBm is already 10 MW
    "degC": 1e4,
}


def physical_limit(unit: str) -> float | None:
    """The largest ``|value|`` (in ``unit``) a sample can physically have, or None when ``unit`` has no bound.

    >>> physical_limit("mm")
    100000000000.0
    """
    u = normalize_unit(unit)
    si, factor = _FACTORS[u]
    top = _PHYSICAL_MAX_ABS.get(si)
    return None if top is None else top / factor
