"""One channel of a sensor stream, and the channel vocabulary every stream module shares.

:class:`Channel` (data, unit, frame, components, kind), the known kinds (:data:`KINDS`) with the dtype each stores
(:data:`KIND_DTYPES`: int64 labels, bool masks, float64 otherwise) and the channel-name rule (:data:`NAME_RE`,
``"<sensor>.<quantity>"``). It sits below :mod:`inertia.core.stream` so that the persistence modules (``npz``,
``parquet``) and the converters (``_pandas``, ``_xarray``) can build channels without importing the stream; the
stream module re-exports :class:`Channel` and :data:`KINDS`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import units
from inertia.core.errors import ValidationError

__all__ = ["KINDS", "KIND_DTYPES", "NAME_RE", "Channel", "readonly"]

NAME_RE = re.compile(r"^[A-Za-z0-9_\-]+\.[A-Za-z0-9_\-]+$")
"""A channel name: ``"<sensor>.<quantity>"`` of letters, digits, ``_`` or ``-``."""

KINDS = ("acc", "gyr", "mag", "quat", "pos", "vel", "baro", "rss", "range", "angle", "label", "mask", "other")
"""Known channel kinds. ``quat`` channels are resampled by slerp, ``label``/``mask`` by previous value."""

KIND_DTYPES = {"label": np.dtype(np.int64), "mask": np.dtype(np.bool_)}
"""The dtype of the kinds that are not float64 (NaN = missing): int64 label codes, bool masks."""

_DEFAULT_COMPONENTS = {3: ("x", "y", "z"), 4: ("w", "x", "y", "z")}
_FLOAT64 = np.dtype(np.float64)
_UNIT_CACHE: dict[str, str] = {}


def readonly(a: ArrayLike, dtype: Any = np.float64) -> NDArray[Any]:
    """A read-only, C-contiguous copy of ``a`` as ``dtype``.

    C order (each sample's components side by side) whatever the source's layout (MATLAB files load
    column-major): what vqf and the per-sample filters need, so that nothing copies the data again per call.
    """
    arr = np.array(a, dtype=dtype, copy=True, order="C")
    arr.setflags(write=False)
    return arr


def _channel_unit(unit: Any) -> str:
    """``units.normalize_unit(unit)``, memoised for strings (the function is pure; errors are not cached)."""
    if type(unit) is str:
        u = _UNIT_CACHE.get(unit)
        if u is None:
            u = units.normalize_unit(unit)
            if len(_UNIT_CACHE) < 4096:
                _UNIT_CACHE[unit] = u
        return u
    return units.normalize_unit(unit)


def _default_components(width: int) -> tuple[str, ...]:
    comps = _DEFAULT_COMPONENTS.get(width)
    return comps if comps is not None else tuple(str(i) for i in range(width))


@dataclass(frozen=True, eq=False, init=False)
class Channel:
    """One channel of a stream.

    Parameters
    ----------
    data : array, shape ``(n,)`` or ``(n, k)``; float (NaN = missing) except for ``kind="label"`` (int codes).
    unit : unit string (see :mod:`inertia.core.units`), ``"1"`` for dimensionless, ``"a.u."`` when the source
        gives no physical unit.
    frame : the frame the components are expressed in: ``"sensor"`` (the sensor's own axes), ``"world"``
        (the project's Z-up world), ``"ENU"``, ``"segment"``, or ``"none"`` for scalars.
    components : component names, e.g. ``("x", "y", "z")`` or ``("w", "x", "y", "z")`` (defaults from the width).
    kind : what the channel measures (one of :data:`KINDS`).
    """

    data: NDArray[Any]
    unit: str = "1"
    frame: str = "sensor"
    components: tuple[str, ...] = ()
    kind: str = "other"

    def __init__(
        self,
        data: NDArray[Any],
        unit: str = "1",
        frame: str = "sensor",
        components: tuple[str, ...] = (),
        kind: str = "other",
    ) -> None:
        # the dataclass __init__ + __post_init__ in one pass: every field is written once, with one dict update
        # (a frozen dataclass: its own __setattr__ refuses)
        if kind not in KINDS:
            raise ValidationError(f"unknown channel kind {kind!r}; expected one of {', '.join(KINDS)}")
        dtype = KIND_DTYPES.get(kind, _FLOAT64)
        # an ndarray of the right dtype that is already read-only is kept as it is (no copy): readers hand over
        # read-only views of one parsed block; anything else is copied once into a read-only array
        if not (isinstance(data, np.ndarray) and data.dtype == dtype and not data.flags.writeable):
            try:
                data = readonly(data, dtype)
            except (TypeError, ValueError) as exc:
                raise ValidationError(f"channel data must be numeric ({dtype.type.__name__}): {exc}") from None
        ndim = data.ndim
        if ndim != 1 and ndim != 2:
            raise ValidationError(f"channel data must have shape (n,) or (n, k), got {data.shape}")
        unit = _channel_unit(unit)
        width = 1 if ndim == 1 else data.shape[1]
        given = tuple(components)
        if given:
            comps = given
        elif ndim == 1:
            comps = ()
        else:
            comps = _default_components(width)
        if comps and len(comps) != width:
            raise ValidationError(f"{len(comps)} component names given for a channel of width {width}")
        self.__dict__.update(data=data, unit=unit, frame=frame, components=comps, kind=kind)

    @property
    def width(self) -> int:
        """Number of components (1 for a scalar channel)."""
        return 1 if self.data.ndim == 1 else self.data.shape[1]

    def replace(self, **changes: Any) -> Channel:
        """A copy with some fields replaced."""
        kw = {"data": self.data, "unit": self.unit, "frame": self.frame, "components": self.components,
              "kind": self.kind}
        kw.update(changes)
        return Channel(**kw)

    def to_si(self) -> Channel:
        """This channel in the SI unit of its dimension (``a.u.`` and SI channels are returned as they are)."""
        si = units.si_unit_of(self.unit)
        if si == self.unit or self.kind in ("label", "mask"):
            return self
        return self.replace(data=units.convert(self.data, self.unit, si), unit=si)
