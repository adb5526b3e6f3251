"""A stream taken apart: the plain parts that the stream files and converters read and write.

The persistence modules (:mod:`inertia.core.npz`, :mod:`inertia.core.parquet`) and the converters
(``inertia.core._pandas``, ``inertia.core._xarray``, :mod:`inertia.core.plot`) sit below
:mod:`inertia.core.stream`: they never import it. They read anything shaped like a stream (:class:`StreamLike`:
a :class:`~inertia.core.stream.SensorStream` is one, so is :class:`StreamParts`) and return :class:`StreamParts`,
which :meth:`SensorStream.from_parts <inertia.core.stream.SensorStream.from_parts>` assembles (and validates, once).
The time-axis rule of a regular stream (:func:`check_regular`) lives here so that both sides apply the same one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from inertia.core.channels import Channel
from inertia.core.errors import ValidationError
from inertia.core.intervals import Interval

__all__ = ["StreamLike", "StreamParts", "check_regular", "fits_rate", "regular_error"]


class StreamLike(Protocol):
    """What the modules below the stream read of one (``SensorStream`` and :class:`StreamParts` both are one)."""

    @property
    def time(self) -> NDArray[np.float64]: ...

    @property
    def rate(self) -> float | None: ...

    @property
    def channels(self) -> Mapping[str, Channel]: ...

    @property
    def intervals(self) -> Sequence[Interval]: ...

    @property
    def metadata(self) -> Mapping[str, Any]: ...


@dataclass(frozen=True, eq=False)
class StreamParts:
    """The parts of a stream, not yet validated together (``SensorStream.from_parts`` does that).

    Attributes
    ----------
    time : sample times (s), shape ``(n,)``.
    channels : ``{"<sensor>.<quantity>": Channel}``, each with ``n`` samples.
    rate : the sampling rate (Hz) of a regular stream, else None.
    intervals : labelled intervals (s).
    metadata : JSON-serialisable facts.
    """

    time: NDArray[np.float64]
    channels: dict[str, Channel]
    rate: float | None = None
    intervals: Sequence[Interval] = ()
    metadata: dict[str, Any] = field(default_factory=dict)


def regular_error(time: NDArray[np.float64], rate: float) -> float:
    """The largest distance (s) of ``time`` from the grid ``time[0] + i / rate``; 0 for fewer than two samples."""
    if time.size < 2:
        return 0.0
    return float(np.max(np.abs(time - (time[0] + np.arange(time.size) / rate))))


def _tolerance(time: NDArray[np.float64], rate: float) -> float:
    return 1e-3 / rate + 1e-9 * abs(float(time[-1]))


def fits_rate(time: NDArray[np.float64], rate: float) -> bool:
    """Whether ``time`` is regular at ``rate`` Hz: within a thousandth of a period of the grid (plus float64's
    resolution at the last time)."""
    return time.size < 2 or regular_error(time, rate) <= _tolerance(time, rate)


def check_regular(time: NDArray[np.float64], rate: float) -> None:
    """Raise :class:`ValidationError` when ``time`` (finite, increasing) is not regular at ``rate`` Hz."""
    if time.size > 1:
        err = regular_error(time, rate)
        if err > _tolerance(time, rate):
            raise ValidationError(
                f"time is not regular at rate {rate} Hz (off by up to {err:.3g} s); pass rate=None for "
                "irregular timestamps, or resample()"
            )
