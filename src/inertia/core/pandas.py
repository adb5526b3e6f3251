""":class:`~inertia.core.stream.SensorStream` to and from a :class:`pandas.DataFrame`; windows to a DataFrame.

The layout of :func:`stream_to_pandas` (what :func:`stream_from_pandas` reads back exactly):

- index: the sample times in s, float64, named ``time_s``;
- one column per component, ``"<sensor>.<quantity>[<component>]"`` (e.g. ``thigh.acc[x]``, ``opt.quat[w]``), the
  bare channel name for a scalar channel (e.g. ``trial.movement``): the column names of inertia's Parquet files;
- column dtypes: float64 (NaN = missing, kept), int64 for ``label`` channels, bool for ``mask`` channels;
- ``DataFrame.attrs["inertia"]``: the stream header that ``.npz`` and ``.parquet`` files hold (format, version,
  rate in Hz, per channel its unit, frame, components, kind, dtype and shape, the intervals and the metadata), so
  units, frames and kinds travel with the frame. :func:`column_units` reads the unit of each column from it.

A DataFrame without that header (a user's own table) is read by the same function given ``units=`` (see
:func:`stream_from_pandas`); pandas is imported only when these functions are called (``pip install
'inertia[pandas]'``).

This module stands above :mod:`inertia.core.stream` (:func:`stream_from_pandas` returns a stream); the conversion
itself is ``inertia.core._pandas``, below the stream, which ``SensorStream.to_pandas``/``from_pandas`` call, so
that the imports run one way.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from inertia.core._pandas import (
    ATTRS_KEY,
    TIME_INDEX,
    WindowsLike,
    column_units,
    component_columns,
    parts_from_pandas,
    require_pandas,
    stream_to_pandas,
    windows_to_pandas,
)
from inertia.core.stream import SensorStream

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["ATTRS_KEY", "TIME_INDEX", "WindowsLike", "column_units", "component_columns", "parts_from_pandas",
           "require_pandas", "stream_from_pandas", "stream_to_pandas", "windows_to_pandas"]


def stream_from_pandas(
    df: pd.DataFrame,
    *,
    rate: float | str | None = "auto",
    units: Mapping[str, str] | None = None,
    frames: Mapping[str, str] | None = None,
    kinds: Mapping[str, str] | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> SensorStream:
    """A stream from a DataFrame: one written by :func:`stream_to_pandas`, or a user's own with ``units=``.

    Columns are named ``"<sensor>.<quantity>[<component>]"`` (``"<sensor>.<quantity>"`` for a scalar channel);
    the columns of one channel are taken in their order. Where ``attrs["inertia"]`` describes a channel, its unit,
    frame, components, kind and dtype come from there (the rows and columns may have been cut: a channel whose
    columns are all gone is left out, one with some gone is refused). Other columns need ``units=``.

    Parameters
    ----------
    df : the table. Its time comes from the index: float/int seconds, a ``TimedeltaIndex``, or a
        ``DatetimeIndex`` (seconds since its first row, which goes to ``metadata["start_time"]``); a ``time_s``
        column is used instead when the index is pandas' default ``RangeIndex``, which otherwise means sample
        numbers and needs ``rate=``.
    rate : sampling rate in Hz of a regular table; ``None`` for irregular time stamps; ``"auto"`` (default): the
        header's rate where the time still fits it, else irregular.
    units : ``{channel: unit}`` for the channels the header does not describe (e.g. ``{"thigh.acc": "m/s^2"}``).
    frames : ``{channel: frame}`` for those channels (default ``"none"`` for a scalar, ``"world"`` for kinds quat,
        pos and vel, else ``"sensor"``).
    kinds : ``{channel: kind}`` for those channels (default: the quantity when it is a kind, e.g. ``acc``, else
        ``"other"``).
    metadata : metadata of the stream (default: the header's, else none).

    Returns
    -------
    SensorStream

    Raises
    ------
    ValidationError
        Naming the column that cannot be mapped (its name, its unit, its values) or the index that is no time.
    """
    return SensorStream.from_pandas(df, rate=rate, units=units, frames=frames, kinds=kinds, metadata=metadata)
