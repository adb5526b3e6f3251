"""To and from gaitmap's sensor-data layout, without depending on gaitmap.

gaitmap (mad-lab-fau/gaitmap, "Common Datatypes" guide) takes IMU data as

- *SingleSensorData*: a :class:`pandas.DataFrame` with at least the sensor-frame columns
  ``acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z`` (gaitmap's ``SF_COLS``);
- *MultiSensorData*: a ``dict`` ``{sensor name: SingleSensorData}``, or one DataFrame whose columns are a
  two-level ``MultiIndex`` (level 0 the sensor name, level 1 the ``SF_COLS``) for synchronised sensors;
- units: acceleration in **m/s^2**, rotation rate in **deg/s** (inertia's gyroscope is rad/s: converted here, once);
- the index counts samples from the start of the recording; the sampling rate in Hz travels separately
  (``sampling_rate_hz``, the name gaitmap's algorithms take).

The axes are the sensor's as they are (inertia ``frame="sensor"``): gaitmap's own sensor-frame alignment
(``rotate_dataset``, the body-frame columns ``acc_pa, ..., gyr_si``) is gaitmap's step, not done here. gaitmap's
algorithms expect NaN-free data: missing samples stay NaN here (fill them with ``SensorStream.fill_gaps`` first).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from inertia.core import units
from inertia.core.errors import ValidationError
from inertia.core.pandas import require_pandas
from inertia.core.stream import Channel, SensorStream

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["GAITMAP_ACC_UNIT", "GAITMAP_GYR_UNIT", "SF_COLS", "from_gaitmap", "to_gaitmap"]

SF_COLS = ("acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z")
"""gaitmap's sensor-frame columns."""
GAITMAP_ACC_UNIT = "m/s^2"
GAITMAP_GYR_UNIT = "deg/s"
_AXES = ("x", "y", "z")


def to_gaitmap(
    stream: SensorStream, sensors: Sequence[str] | None = None, *, multiindex: bool = False
) -> tuple[dict[str, pd.DataFrame] | pd.DataFrame, float]:
    """gaitmap's MultiSensorData of the ``<sensor>.acc`` and ``<sensor>.gyr`` channels of a regular ``stream``.

    Parameters
    ----------
    stream : a regular stream (gaitmap needs one sampling rate); each sensor's ``acc`` and ``gyr`` channels have
        components ``x, y, z`` in the sensor frame, in any acceleration / angular-velocity unit.
    sensors : the sensors to convert (default: every sensor that has both channels).
    multiindex : False (default): a dict ``{sensor: DataFrame}``; True: one DataFrame with ``(sensor, axis)``
        MultiIndex columns (the levels named ``sensor`` and ``axis``, as gaitmap's example data).

    Returns
    -------
    (data, sampling_rate_hz)
        ``data`` with columns ``acc_x..gyr_z`` (acc m/s^2, gyr deg/s, float64, NaN kept) on a ``RangeIndex`` of
        samples named ``sample``; ``sampling_rate_hz`` the stream's rate.

    Raises
    ------
    ValidationError
        For an irregular stream, a sensor without both channels, or channels not ``x, y, z`` in the sensor frame.
    """
    pd = require_pandas()
    if stream.rate is None:
        raise ValidationError("gaitmap needs a regular stream (one sampling rate); resample() it first")
    names = [s for s in stream.sensors if f"{s}.acc" in stream and f"{s}.gyr" in stream] if sensors is None \
        else list(sensors)
    if not names:
        raise ValidationError(f"no sensor has both '<sensor>.acc' and '<sensor>.gyr' channels; this stream has: "
                              f"{', '.join(stream.channel_names)}")
    index = pd.RangeIndex(stream.n, name="sample")
    out = {}
    for s in names:
        cols = {}
        for q, unit in (("acc", GAITMAP_ACC_UNIT), ("gyr", GAITMAP_GYR_UNIT)):
            ch = _vector(stream, f"{s}.{q}")
            data = units.convert(ch.data, ch.unit, unit)
            cols.update({f"{q}_{a}": np.array(data[:, k], dtype=np.float64) for k, a in enumerate(_AXES)})
        out[s] = pd.DataFrame(cols, index=index, columns=list(SF_COLS))
    if multiindex:
        df = pd.concat(out, axis=1, names=["sensor", "axis"])
        return df, stream.rate
    return out, stream.rate


def _vector(stream: SensorStream, name: str) -> Channel:
    ch = stream.channel(name)
    if ch.components != _AXES or ch.frame != "sensor":
        raise ValidationError(f"channel {name!r} has components {list(ch.components)} in frame {ch.frame!r}; "
                              "gaitmap's acc_x..gyr_z are x, y, z in the sensor frame")
    return ch


def from_gaitmap(
    data: Mapping[str, pd.DataFrame] | pd.DataFrame,
    sampling_rate_hz: float,
    *,
    t0: float = 0.0,
    sensor: str = "sensor",
) -> SensorStream:
    """A regular stream (acc m/s^2, gyr rad/s, sensor frame) from gaitmap's sensor data.

    Parameters
    ----------
    data : MultiSensorData (a dict of DataFrames, or one DataFrame with ``(sensor, axis)`` MultiIndex columns) or
        SingleSensorData (one DataFrame with ``acc_x..gyr_z``, named ``sensor``). Acc in m/s^2, gyr in deg/s;
        other columns are ignored. The index is not read (gaitmap's counts samples): rows are taken in order.
    sampling_rate_hz : the sampling rate (Hz).
    t0 : time of the first sample (s).
    sensor : the sensor name of SingleSensorData.

    Returns
    -------
    SensorStream
        Channels ``<sensor>.acc`` (m/s^2) and ``<sensor>.gyr`` (rad/s), components ``x, y, z``, frame ``sensor``;
        ``metadata["format"] = "gaitmap"``.

    Raises
    ------
    ValidationError
        Naming the sensor and column that is missing or not numeric, or sensors of different lengths.
    """
    pd = require_pandas()
    if isinstance(data, pd.DataFrame):
        if isinstance(data.columns, pd.MultiIndex):
            if data.columns.nlevels != 2:
                raise ValidationError(f"gaitmap MultiSensorData has 2 column levels (sensor, axis), got "
                                      f"{data.columns.nlevels}")
            data = {s: data[s] for s in dict.fromkeys(data.columns.get_level_values(0))}
        else:
            data = {sensor: data}
    if not isinstance(data, Mapping) or not data:
        raise ValidationError("gaitmap data must be a DataFrame or a non-empty dict {sensor: DataFrame}")
    chans: dict[str, Channel] = {}
    n = None
    for s, df in data.items():
        if not isinstance(df, pd.DataFrame):
            raise ValidationError(f"sensor {s!r}: expected a DataFrame with columns {list(SF_COLS)}, got "
                                  f"{type(df).__name__}")
        if n is not None and len(df) != n:
            raise ValidationError(f"sensor {s!r} has {len(df)} samples, the sensors before it {n}; gaitmap's dict "
                                  "may hold unsynchronised sensors, a stream cannot: convert them one at a time")
        n = len(df)
        for q, unit in (("acc", GAITMAP_ACC_UNIT), ("gyr", GAITMAP_GYR_UNIT)):
            values = np.stack([_column(df, s, f"{q}_{a}") for a in _AXES], axis=1)
            values = units.convert(values, unit, units.si_unit_of(unit))
            chans[f"{s}.{q}"] = Channel(values, units.si_unit_of(unit), "sensor", _AXES, q)
    return SensorStream.regular(sampling_rate_hz, chans, t0=t0, metadata={"format": "gaitmap"})


def _column(df: pd.DataFrame, sensor: str, col: str) -> np.ndarray:
    if col not in df.columns:
        raise ValidationError(f"sensor {sensor!r}: column {col!r} is missing; gaitmap's sensor-frame data has "
                              f"{list(SF_COLS)} (got {[str(c) for c in df.columns]})")
    s = df[col]
    if getattr(s.dtype, "kind", "O") not in "iuf":
        raise ValidationError(f"sensor {sensor!r}: column {col!r} holds {s.dtype} values, expected numbers")
    return s.to_numpy(dtype=np.float64, na_value=np.nan)
