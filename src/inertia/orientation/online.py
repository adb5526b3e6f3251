"""Online (sample-by-sample) orientation filters behind one protocol.

Every filter has ``update(gyr, acc, mag=None) -> quat`` (one sample: gyr rad/s ``(3,)``, acc m/s^2 ``(3,)``,
mag ``(3,)`` or ``None``; returns the current sensor-to-earth quaternion ``[w, x, y, z]``), ``quat``, ``reset()``,
``rate`` (Hz), and ``params`` / ``state`` as dataclasses (the method's Params of
:data:`~inertia.orientation.registry.REGISTRY`, and its State): reading ``state`` and assigning it back (to this or a
fresh filter with the same params) continues the estimate exactly where it was. Earth frame: ENU with a
magnetometer, Z up otherwise. :func:`make_filter` builds one through the registry.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.orientation._params import MethodParams
from inertia.orientation.registry import get_method

__all__ = ["OrientationFilter", "make_filter"]


@runtime_checkable
class OrientationFilter(Protocol):
    """What an online orientation filter offers (see the module docstring)."""

    rate: float

    @property
    def params(self) -> Any: ...

    @property
    def state(self) -> Any: ...

    @state.setter
    def state(self, st: Any) -> None: ...

    @property
    def quat(self) -> NDArray[np.float64]: ...

    def reset(self) -> None: ...

    def update(self, gyr: ArrayLike, acc: ArrayLike, mag: ArrayLike | None = None) -> NDArray[np.float64]: ...


def make_filter(method: str, rate: float, params: MethodParams | Mapping[str, Any] | None = None, *,
                use_mag: bool = True, **kw: Any) -> OrientationFilter:
    """The online filter of ``method`` (``"vqf"`` or ``"madgwick"``) at ``rate`` Hz.

    ``params``: the method's Params dataclass or a mapping (our names or the wrapped library's, e.g. ``tauAcc``);
    parameters may also be given as keywords (``make_filter("madgwick", 100.0, beta=0.2)``), not both.
    ``use_mag``: use a magnetometer sample when ``update`` gets one (9D), else 6D.
    """
    if kw:
        if params is not None:
            raise ValidationError(f"{method}: give the parameters either as params= or as keywords, not both")
        params = kw
    return get_method(method).online(rate, params, use_mag=use_mag)
