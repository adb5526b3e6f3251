""":class:`~inertia.core.stream.SensorStream` to and from an :class:`xarray.Dataset`.

Layout of :func:`stream_to_xarray`:

- coordinate ``time_s``: the sample times in s (float64; ``attrs["units"] = "s"``);
- one data variable per channel, named as the channel (``thigh.acc``), with dims ``("time_s",)`` for a scalar
  channel and ``("time_s", <component dim>)`` otherwise. The component dim is ``component`` for ``x, y, z``
  channels and ``component_<names>`` for other component sets (``component_wxyz`` for quaternions), so that
  channels with the same components share a dim whose coordinate holds their names
  (``ds["thigh.acc"].sel(component="x")``);
- each variable's attrs: ``units``, ``frame``, ``kind`` (and its values keep the channel's dtype: float64 with NaN,
  int64 labels, bool masks);
- the Dataset's attrs: ``rate_hz`` (when regular) and ``inertia``, the stream header (the ``.npz``/``.parquet``
  header, as a JSON string so that the Dataset also writes to netCDF), which :func:`stream_from_xarray` reads back.

This module stands above :mod:`inertia.core.stream` (:func:`stream_from_xarray` returns a stream); the conversion
itself is ``inertia.core._xarray``, below the stream, which ``SensorStream.to_xarray`` calls.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from inertia.core._xarray import component_dim, parts_from_xarray, stream_to_xarray
from inertia.core.stream import SensorStream

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["component_dim", "parts_from_xarray", "stream_from_xarray", "stream_to_xarray"]


def stream_from_xarray(ds: xr.Dataset) -> SensorStream:
    """The stream of a Dataset written by :func:`stream_to_xarray` (exactly the stream that was written).

    Parameters
    ----------
    ds : the Dataset, with the stream header in ``attrs["inertia"]`` and a ``time_s`` coordinate (s).

    Returns
    -------
    SensorStream

    Raises
    ------
    ValidationError
        When ``attrs["inertia"]`` is missing or damaged, or a variable does not match what it declares.
    """
    return SensorStream.from_parts(parts_from_xarray(ds))
