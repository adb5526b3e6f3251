"""Virtual magnetometer: a local Earth field seen in the sensor frame, with optional disturbances (µT).

The mocap world (Z up) has no geographic north, so :class:`EarthField` states one: ``north`` is the horizontal
direction of geographic north in world coordinates (default +Y, as in ENU). The field vector in the world is

    B = F · ( cos(I) · m̂ − sin(I) · ẑ ),   m̂ = Rz(−D) · nortĥ

with total intensity F (µT), inclination I (positive: the field points down, northern hemisphere) and
declination D (positive: magnetic north east of geographic north, i.e. clockwise seen from above).

Defaults: the field measured on BROAD's still phases (:data:`BROAD_LAB_FIELD`, Berlin lab, the optical
reference's ENU frame) — see ``docs/sensors.md`` for the command; ``EarthField.from_location`` is not provided
(no geomagnetic model is bundled): pass the values of your site (e.g. from NOAA's WMM calculator).

Disturbances:

- :class:`Dipole`: a point magnetic dipole of moment m (A·m²) at a world position; its field
  ``μ0/4π · (3 (m·r̂) r̂ − m) / |r|³`` (converted to µT) is added in the world frame;
- ``hard_iron`` (µT, sensor frame) and ``soft_iron`` (3×3, sensor frame) model the sensor's own magnetised
  surroundings: ``b = S · R(q)ᵀ B + h``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["BROAD_LAB_FIELD", "Dipole", "EarthField", "MagneticEnvironment", "magnetometer"]

MU0_OVER_4PI = 1e-7
"""μ0 / 4π in T·m/A."""


@dataclass(frozen=True)
class EarthField(ResultMixin):
    """A homogeneous Earth magnetic field.

    Parameters
    ----------
    strength_uT : total intensity F, µT (> 0).
    inclination_deg : dip angle I in degrees, [-90, 90]; positive points down (northern hemisphere).
    declination_deg : D in degrees, positive east of geographic north.
    north : horizontal world direction of geographic north (normalised; its z component must be 0).
    """

    strength_uT: float = 42.6
    inclination_deg: float = 70.3
    declination_deg: float = 0.0
    north: tuple[float, float, float] = (0.0, 1.0, 0.0)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.strength_uT) and self.strength_uT > 0):
            raise ValidationError(f"strength_uT must be > 0, got {self.strength_uT}")
        if not -90.0 <= self.inclination_deg <= 90.0:
            raise ValidationError(f"inclination_deg must be in [-90, 90], got {self.inclination_deg}")
        n = np.asarray(self.north, dtype=np.float64).reshape(-1)
        if n.shape != (3,) or abs(n[2]) > 1e-9 or np.linalg.norm(n) == 0:
            raise ValidationError(f"north must be a horizontal (z = 0), non-zero world direction, got {self.north}")
        n = n / np.linalg.norm(n)
        object.__setattr__(self, "north", (float(n[0]), float(n[1]), 0.0))

    def vector(self) -> NDArray[np.float64]:
        """The field in world coordinates, µT, shape ``(3,)``."""
        d = np.deg2rad(self.declination_deg)
        inc = np.deg2rad(self.inclination_deg)
        n = np.asarray(self.north)
        c, s = np.cos(-d), np.sin(-d)
        m = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1], 0.0])
        return self.strength_uT * (np.cos(inc) * m - np.sin(inc) * np.array([0.0, 0.0, 1.0]))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# Measured on the still phases (movement false) of BROAD's 10 undisturbed trials here: imu_mag (µT) rotated into
# the optical ENU frame by opt_quat, averaged per trial, then over trials: F = 42.6 ± 1.2 µT, I = 70.3 ± 1.8°,
# D = 0.1 ± 0.7° (BROAD's ENU frame is aligned with the lab's magnetic north). Command: docs/sensors.md,
# `python benchmarks/virtual_sensors.py --field`. (An indoor lab field: the geomagnetic model for Berlin gives
# about 50 µT and 68°; building steel lowers and tilts it.)
BROAD_LAB_FIELD = EarthField(strength_uT=42.6, inclination_deg=70.3, declination_deg=0.0)
"""Default Earth field (see the module docstring and ``docs/sensors.md`` for how it was measured)."""


@dataclass(frozen=True)
class Dipole(ResultMixin):
    """A magnetic point dipole: ``position`` (world, m) and ``moment`` (world, A·m²)."""

    position: tuple[float, float, float]
    moment: tuple[float, float, float]

    def field(self, points: ArrayLike) -> NDArray[np.float64]:
        """The dipole's field at world ``points`` (``(n, 3)`` m), µT, world frame."""
        r = np.asarray(points, dtype=np.float64) - np.asarray(self.position, dtype=np.float64)
        m = np.asarray(self.moment, dtype=np.float64)
        d = np.linalg.norm(r, axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            rh = r / d
            b = MU0_OVER_4PI * (3.0 * np.sum(m * rh, axis=-1, keepdims=True) * rh - m) / d**3
        return b * 1e6


@dataclass(frozen=True)
class MagneticEnvironment(ResultMixin):
    """Earth field + disturbances for a virtual magnetometer (see the module docstring)."""

    earth: EarthField = field(default_factory=lambda: BROAD_LAB_FIELD)
    dipoles: tuple[Dipole, ...] = ()
    hard_iron: tuple[float, float, float] = (0.0, 0.0, 0.0)
    soft_iron: tuple[tuple[float, float, float], ...] | None = None

    def world_field(self, positions: ArrayLike) -> NDArray[np.float64]:
        """Field (µT, world) at ``positions`` (``(n, 3)`` m)."""
        p = np.asarray(positions, dtype=np.float64)
        b = np.broadcast_to(self.earth.vector(), p.shape).copy()
        for dp in self.dipoles:
            b += dp.field(p)
        return b


def magnetometer(
    positions: ArrayLike,
    orientations: ArrayLike,
    environment: MagneticEnvironment | EarthField | None = None,
    *,
    dipoles: Sequence[Dipole] = (),
) -> NDArray[np.float64]:
    """Ideal magnetometer reading (µT, sensor frame, ``(n, 3)``) of sensors at world ``positions`` (``(n, 3)``)
    with ``orientations`` (``(n, 4)`` sensor-to-world): ``S · R(q)ᵀ B(p) + h``."""
    if environment is None:
        env = MagneticEnvironment(dipoles=tuple(dipoles))
    elif isinstance(environment, EarthField):
        env = MagneticEnvironment(earth=environment, dipoles=tuple(dipoles))
    else:
        env = environment
        if dipoles:
            env = MagneticEnvironment(env.earth, env.dipoles + tuple(dipoles), env.hard_iron, env.soft_iron)
    p = np.asarray(positions, dtype=np.float64)
    b = rotations.rotate_inverse(orientations, env.world_field(p))
    if env.soft_iron is not None:
        s = np.asarray(env.soft_iron, dtype=np.float64)
        if s.shape != (3, 3):
            raise ValidationError(f"soft_iron must be 3x3, got {s.shape}")
        b = b @ s.T
    return b + np.asarray(env.hard_iron, dtype=np.float64)
