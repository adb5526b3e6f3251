"""A stream's parts to and from a :class:`pandas.DataFrame`; windows to a DataFrame (below the stream).

The code behind :mod:`inertia.core.pandas` (the public module: import from there) and ``SensorStream.to_pandas`` /
``from_pandas`` / ``Windows.to_pandas``. It does not import :mod:`inertia.core.stream` or
:mod:`inertia.core.windows`: it reads anything stream-shaped (:class:`~inertia.core.parts.StreamLike`) or
windows-shaped (:class:`WindowsLike`) and returns :class:`~inertia.core.parts.StreamParts`, which the stream
assembles, so that the imports run one way (stream -> here).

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
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import npz, units
from inertia.core.channels import KINDS, Channel
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.parts import StreamLike, StreamParts, fits_rate

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["ATTRS_KEY", "TIME_INDEX", "WindowsLike", "column_units", "parts_from_pandas", "stream_to_pandas",
           "windows_to_pandas"]

ATTRS_KEY = "inertia"
"""The key of ``DataFrame.attrs`` holding the stream header."""
TIME_INDEX = "time_s"
"""The name of the time index (s)."""

_COLUMN_RE = re.compile(r"^(?P<channel>[A-Za-z0-9_\-]+\.[A-Za-z0-9_\-]+)(?:\[(?P<component>[^\[\]]+)\])?$")
_WORLD_KINDS = ("quat", "pos", "vel")


class WindowsLike(Protocol):
    """What :func:`windows_to_pandas` reads of :class:`~inertia.core.windows.Windows` (times in s, rate in Hz)."""

    start: NDArray[np.float64]
    stop: NDArray[np.float64]
    start_index: NDArray[np.int64]
    labels: NDArray[np.str_]
    label_fraction: NDArray[np.float64]
    valid: NDArray[np.bool_]
    rate: float
    window_samples: int
    step_samples: int

    def __len__(self) -> int: ...


def require_pandas() -> Any:
    """The ``pandas`` module, or :class:`ValidationError` saying how to install it."""
    try:
        import pandas
    except ImportError:  # pragma: no cover - depends on the environment
        raise ValidationError("this needs pandas: pip install 'inertia[pandas]'") from None
    return pandas


def component_columns(name: str, channel: Channel) -> list[str]:
    """The column names of ``channel`` called ``name``: ``name[component]`` each, or ``name`` for a scalar."""
    if channel.data.ndim == 1:
        return [name]
    return [f"{name}[{c}]" for c in channel.components]


# ---- stream -> DataFrame -------------------------------------------------------------------------------------
def stream_to_pandas(stream: StreamLike) -> pd.DataFrame:
    """``stream`` as a DataFrame (layout in the module docstring); :func:`stream_from_pandas` reads it back exactly.

    Parameters
    ----------
    stream : the stream (a ``SensorStream``, or its parts); its channels keep their units (no conversion).

    Returns
    -------
    pandas.DataFrame
        ``n`` rows indexed by ``time_s`` (s), one column per channel component, the header in ``attrs["inertia"]``.

    Raises
    ------
    ValidationError
        When a channel repeats a component name (two columns would have one name).
    """
    pd = require_pandas()
    cols: dict[str, NDArray[Any]] = {}
    for nm, ch in stream.channels.items():
        for k, col in enumerate(component_columns(nm, ch)):
            if col in cols:
                raise ValidationError(f"channel {nm!r} repeats component names {list(ch.components)}: a DataFrame "
                                      "needs one column per component; rename them (Channel.replace(components=...))")
            cols[col] = ch.data if ch.data.ndim == 1 else ch.data[:, k]
    index = pd.Index(np.array(stream.time), dtype=np.float64, name=TIME_INDEX)
    df = pd.DataFrame(cols, index=index, columns=list(cols), copy=True)
    df.attrs[ATTRS_KEY] = npz.stream_header(stream)
    return df


def column_units(df: pd.DataFrame) -> dict[str, str]:
    """``{column: unit}`` of a DataFrame written by :func:`stream_to_pandas` (from ``attrs["inertia"]``)."""
    header = _header(df)
    if header is None:
        raise ValidationError(f"the DataFrame has no attrs[{ATTRS_KEY!r}] (it was not made by to_pandas)")
    out = {}
    for nm, spec in header.channels.items():
        for col in _spec_columns(nm, spec):
            out[col] = spec.unit
    return out


# ---- DataFrame -> stream -------------------------------------------------------------------------------------
def parts_from_pandas(
    df: pd.DataFrame,
    *,
    rate: float | str | None = "auto",
    units: Mapping[str, str] | None = None,
    frames: Mapping[str, str] | None = None,
    kinds: Mapping[str, str] | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> StreamParts:
    """The parts of a stream from a DataFrame: one written by :func:`stream_to_pandas`, or a user's own with
    ``units=`` (``SensorStream.from_pandas`` and :func:`inertia.core.pandas.stream_from_pandas` assemble them).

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
    StreamParts
        Time (s), channels, rate (Hz or None), intervals and metadata; the stream's constructor checks the time.

    Raises
    ------
    ValidationError
        Naming the column that cannot be mapped (its name, its unit, its values) or the index that is no time.
    """
    pd = require_pandas()
    if not isinstance(df, pd.DataFrame):
        raise ValidationError(f"from_pandas() needs a pandas.DataFrame, got {type(df).__name__}")
    if df.columns.has_duplicates:
        dup = df.columns[df.columns.duplicated()][0]
        raise ValidationError(f"column {dup!r} appears twice")
    header = _header(df)
    time, time_meta, data_cols = _time_of(pd, df, rate)
    described = header.channels if header is not None else {}
    declared = {col: nm for nm, spec in described.items() for col in _spec_columns(nm, spec)}
    found: dict[str, list[Any]] = {}
    for col in data_cols:
        if isinstance(col, str) and col in declared:
            found.setdefault(declared[col], []).append(col)
    groups = _group_columns([c for c in data_cols if not (isinstance(c, str) and c in declared)])
    chans: dict[str, Channel] = {}
    for nm, spec in described.items():
        if nm in groups:
            raise ValidationError(f"column {groups[nm][0][1]!r} is not a component of channel {nm!r} "
                                  f"(attrs[{ATTRS_KEY!r}] declares {_spec_columns(nm, spec)})")
        if nm in found:
            chans[nm] = _described_channel(df, nm, spec, found[nm])
    for nm, comps in groups.items():
        chans[nm] = _new_channel(df, nm, comps, units, frames, kinds)
    _check_unit_agreement(described, chans, units)
    meta = dict(header.metadata) if header is not None and metadata is None else dict(metadata or {})
    meta.update(time_meta)
    if rate == "auto":
        stored = header.rate if header is not None else None
        rate = stored if stored is not None and fits_rate(time, stored) else None
    elif isinstance(rate, str):
        raise ValidationError(f"rate must be a number of Hz, None or 'auto', got {rate!r}")
    intervals = header.intervals if header is not None else ()
    return StreamParts(time, chans, rate, intervals, meta)


def _header(df: pd.DataFrame) -> npz.StreamHeader | None:
    raw = df.attrs.get(ATTRS_KEY)
    if raw is None:
        return None
    try:
        return npz.validate_header(None, raw)
    except FileFormatError as exc:
        where = f" (field {exc.field!r})" if exc.field else ""
        raise ValidationError(f"DataFrame.attrs[{ATTRS_KEY!r}]{where}: {exc.reason}; drop it to read the table "
                              "with units=") from None


def _time_of(pd: Any, df: pd.DataFrame, rate: Any) -> tuple[NDArray[np.float64], dict[str, Any], list[str]]:
    """Sample times (s), the metadata they imply, and the columns that hold channels."""
    cols = [c for c in df.columns]
    idx = df.index
    meta: dict[str, Any] = {}
    if isinstance(idx, pd.MultiIndex):
        raise ValidationError("the DataFrame has a MultiIndex; reset_index() to one time index in s")
    if isinstance(idx, pd.RangeIndex) and TIME_INDEX in cols:
        cols.remove(TIME_INDEX)
        return _seconds(df[TIME_INDEX].to_numpy(), f"column {TIME_INDEX!r}"), meta, cols
    if isinstance(idx, pd.RangeIndex):
        if rate is None or isinstance(rate, str):
            raise ValidationError("the DataFrame's index is a RangeIndex (sample numbers, pandas' default): pass "
                                  f"rate=HZ, or give it a time index in s (df.set_index({TIME_INDEX!r}))")
        t = np.asarray(idx, dtype=np.float64) / float(rate)
        return t, meta, cols
    if isinstance(idx, pd.DatetimeIndex):
        if len(idx) and idx.hasnans:
            raise ValidationError("the DataFrame's DatetimeIndex has NaT rows; drop them first")
        t = (idx - idx[0]).total_seconds().to_numpy(dtype=np.float64) if len(idx) else np.zeros(0)
        if len(idx):
            meta["start_time"] = idx[0].isoformat()
        return t, meta, cols
    if isinstance(idx, pd.TimedeltaIndex):
        return _seconds(idx.total_seconds().to_numpy(), "the TimedeltaIndex"), meta, cols
    return _seconds(idx.to_numpy(), f"the index {idx.name!r}"), meta, cols


def _seconds(values: NDArray[Any], what: str) -> NDArray[np.float64]:
    if values.dtype.kind not in "iuf":
        raise ValidationError(f"{what} must hold times in s (numbers), got dtype {values.dtype}")
    return values.astype(np.float64)


def _group_columns(cols: list[Any]) -> dict[str, list[tuple[str | None, Any]]]:
    """``{channel: [(component or None, column), ...]}`` in column order; unparseable names are refused."""
    groups: dict[str, list[tuple[str | None, Any]]] = {}
    for col in cols:
        m = _COLUMN_RE.match(col) if isinstance(col, str) else None
        if m is None:
            raise ValidationError(
                f"column {col!r} cannot be mapped to a channel: name columns '<sensor>.<quantity>[<component>]' "
                "(e.g. 'thigh.acc[x]'), or '<sensor>.<quantity>' for a scalar channel; for gaitmap's acc_x..gyr_z "
                "layout use inertia.interop.gaitmap.from_gaitmap"
            )
        groups.setdefault(m["channel"], []).append((m["component"], col))
    for nm, comps in groups.items():
        named = [c for c, _ in comps]
        if None in named and len(named) > 1:
            raise ValidationError(f"column {nm!r} is a scalar channel but the table also has columns "
                                  f"{[col for c, col in comps if c is not None]} of a channel of that name")
        if len(set(named)) != len(named):
            dup = next(col for c, col in comps if named.count(c) > 1)
            raise ValidationError(f"column {dup!r} appears twice")
    return groups


def _values(df: pd.DataFrame, col: Any, kind: str) -> NDArray[Any]:
    """Column ``col`` as the numpy dtype of ``kind`` (float64, int64 labels, bool masks), refusing lossy casts."""
    s = df[col]
    dt = s.dtype
    num = getattr(dt, "kind", "O")
    if num not in "biuf":
        raise ValidationError(f"column {col!r} holds {dt} values; channels are numbers (float, int labels, bool "
                              "masks)")
    if kind == "label" or kind == "mask":
        if s.isna().any():
            k = int(np.flatnonzero(s.isna().to_numpy())[0])
            raise ValidationError(f"column {col!r} (a {kind} channel) is missing a value at row {k}; {kind} "
                                  "channels have no NaN")
        want = np.int64 if kind == "label" else np.bool_
        arr = s.to_numpy()
        out = arr.astype(want)
        if not np.array_equal(out, arr):
            bad = int(np.flatnonzero(out != arr)[0])
            expect = "integer codes" if kind == "label" else "True/False (or 0/1)"
            raise ValidationError(f"column {col!r} (a {kind} channel) has {arr[bad].item()!r} at row {bad}; expected "
                                  f"{expect}")
        return out
    return s.to_numpy(dtype=np.float64, na_value=np.nan)


def _stack(df: pd.DataFrame, cols: list[Any], kind: str, scalar: bool) -> NDArray[Any]:
    arrays = [_values(df, c, kind) for c in cols]
    if scalar:
        return arrays[0]
    return np.stack(arrays, axis=1) if arrays else np.zeros((len(df), 0))


def _spec_columns(nm: str, spec: npz.ChannelSpec) -> list[str]:
    return [nm] if len(spec.shape) == 1 else [f"{nm}[{c}]" for c in spec.components]


def _described_channel(df: pd.DataFrame, nm: str, spec: npz.ChannelSpec, have: list[Any]) -> Channel:
    """The channel the header describes, from its columns (all of them must be there)."""
    want = _spec_columns(nm, spec)
    missing = [c for c in want if c not in have]
    if missing:
        raise ValidationError(f"column {missing[0]!r} of channel {nm!r} is missing (attrs[{ATTRS_KEY!r}] declares "
                              f"{want}); select whole channels, or drop attrs[{ATTRS_KEY!r}]")
    data = _stack(df, want, spec.kind, len(spec.shape) == 1)
    try:
        return Channel(data, spec.unit, spec.frame, spec.components, spec.kind)
    except ValidationError as exc:
        raise ValidationError(f"channel {nm!r}: {exc}") from None


def _new_channel(df: pd.DataFrame, nm: str, comps: list[tuple[str | None, Any]],
                 unit_of: Mapping[str, str] | None, frame_of: Mapping[str, str] | None,
                 kind_of: Mapping[str, str] | None) -> Channel:
    """A channel the header does not describe, from its columns and the caller's mappings."""
    first = comps[0][1]
    if unit_of is None or nm not in unit_of:
        raise ValidationError(f"column {first!r}: no unit for channel {nm!r}; pass units={{{nm!r}: 'm/s^2'}} (or "
                              "its unit) to from_pandas")
    try:
        unit = units.normalize_unit(unit_of[nm])
    except ValidationError as exc:
        raise ValidationError(f"column {first!r}: {exc}") from None
    quantity = nm.split(".", 1)[1]
    kind = (kind_of or {}).get(nm, quantity if quantity in KINDS else "other")
    scalar = comps[0][0] is None
    default_frame = "none" if scalar else ("world" if kind in _WORLD_KINDS else "sensor")
    frame = (frame_of or {}).get(nm, default_frame)
    if kind not in KINDS:
        raise ValidationError(f"column {first!r}: unknown kind {kind!r} for channel {nm!r}; expected one of "
                              f"{', '.join(KINDS)}")
    names = () if scalar else tuple(str(c) for c, _ in comps)
    data = _stack(df, [col for _, col in comps], kind, scalar)
    try:
        return Channel(data, unit, frame, names, kind)
    except ValidationError as exc:
        raise ValidationError(f"column {first!r}: {exc}") from None


def _check_unit_agreement(described: Mapping[str, npz.ChannelSpec], chans: Mapping[str, Channel],
                          unit_of: Mapping[str, str] | None) -> None:
    for nm, u in (unit_of or {}).items():
        if nm in described and nm in chans and units.normalize_unit(u) != chans[nm].unit:
            raise ValidationError(f"units={{{nm!r}: {u!r}}} contradicts attrs[{ATTRS_KEY!r}], which says "
                                  f"{chans[nm].unit!r}; convert with SensorStream.with_unit() instead")


# ---- windows -> DataFrame ------------------------------------------------------------------------------------
def windows_to_pandas(windows: WindowsLike, *, subject: Any = None,
                      features: Mapping[str, ArrayLike] | None = None) -> pd.DataFrame:
    """One row per window: ``start_s``, ``stop_s`` (time of its last sample, s), ``start_index``, ``label``,
    ``label_fraction``, ``valid``, then ``subject`` (when given) and the feature columns.

    Parameters
    ----------
    windows : the windows (:func:`inertia.core.windows.sliding_windows`).
    subject : a subject identifier repeated on every row (a column ``subject``), or None for no such column.
    features : ``{name: array}``, each of shape ``(n_windows,)`` (a column ``name``) or ``(n_windows, k)``
        (columns ``name[0]`` .. ``name[k-1]``), in the units their names say.

    Returns
    -------
    pandas.DataFrame
        Indexed by ``window`` (0 .. n_windows-1); ``attrs["inertia.windows"]`` holds ``rate_hz``,
        ``window_samples`` and ``step_samples``.
    """
    pd = require_pandas()
    n = len(windows)
    cols: dict[str, Any] = {"start_s": windows.start, "stop_s": windows.stop, "start_index": windows.start_index,
                            "label": windows.labels.astype(object), "label_fraction": windows.label_fraction,
                            "valid": windows.valid}
    if subject is not None:
        cols["subject"] = [subject] * n
    for name, values in (features or {}).items():
        arr = np.asarray(values)
        if arr.ndim not in (1, 2) or arr.shape[0] != n:
            raise ValidationError(f"feature {name!r} must have shape ({n},) or ({n}, k) (one row per window), got "
                                  f"{arr.shape}")
        new = {name: arr} if arr.ndim == 1 else {f"{name}[{k}]": arr[:, k] for k in range(arr.shape[1])}
        clash = [c for c in new if c in cols]
        if clash:
            raise ValidationError(f"feature column {clash[0]!r} is already a column of the table")
        cols.update(new)
    df = pd.DataFrame(cols, index=pd.RangeIndex(n, name="window"))
    df.attrs["inertia.windows"] = {"rate_hz": float(windows.rate), "window_samples": int(windows.window_samples),
                                   "step_samples": int(windows.step_samples)}
    return df
