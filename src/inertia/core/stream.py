"""The sensor-stream container: one immutable object for time series from body-worn sensors.

A :class:`SensorStream` holds

- ``time``: sample times in seconds, shape ``(n,)``, strictly increasing (time is the first axis everywhere);
- ``rate``: the sampling rate in Hz when the samples are regular (``time[i] = time[0] + i / rate``), else ``None``
  (irregular timestamps, e.g. radio packets);
- ``channels``: named :class:`Channel` objects ``"<sensor>.<quantity>"`` (e.g. ``"thigh_left.acc"``), each with
  data of shape ``(n,)`` or ``(n, k)``, a unit, a frame and component names;
- ``intervals``: labelled time intervals (:class:`Interval`: activities, repetitions, events), grouped by track;
- ``metadata``: JSON-serialisable facts (source file, dataset, subject, trial, quirks handled by the reader).

Missing samples are NaN and stay NaN (:meth:`SensorStream.valid` gives the mask); :meth:`SensorStream.fill_gaps`
fills them only when asked. Every method returns a new stream; arrays are read-only.
"""

from __future__ import annotations

import fnmatch
import itertools
import numbers
from collections.abc import Iterable, Iterator, Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations, units
from inertia.core.channels import KINDS, NAME_RE, Channel
from inertia.core.channels import readonly as _readonly
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.intervals import Interval
from inertia.core.masks import runs
from inertia.core.parts import StreamParts, check_regular
from inertia.core.results import to_jsonable

# Channel, Interval and KINDS live below this module (core.channels, core.intervals) so that the stream files and
# converters build them without importing the stream; they are re-exported here, where they have always been
__all__ = ["KINDS", "Channel", "Interval", "SensorStream"]

def _check_rate(rate: Any) -> float:
    """``rate`` as a float when it is a finite positive number of Hz, else :class:`ValidationError`."""
    if isinstance(rate, bool) or not isinstance(rate, numbers.Real) or not (np.isfinite(rate) and rate > 0):
        raise ValidationError(f"rate must be a finite positive number of Hz, got {rate!r}")
    return float(rate)


class SensorStream:
    """Immutable multi-channel time series (see the module docstring).

    Build one with the constructor, or :meth:`regular` for a constant rate::

        s = SensorStream.regular(100.0, {"thigh_left.acc": Channel(acc, "m/s^2", kind="acc")})
    """

    __slots__ = ("_channels", "_intervals", "_metadata", "_rate", "_time")

    def __init__(
        self,
        time: ArrayLike,
        channels: Mapping[str, Channel],
        *,
        rate: float | None = None,
        intervals: Iterable[Interval] = (),
        metadata: Mapping[str, Any] | None = None,
    ) -> None:
        if rate is not None:
            rate = _check_rate(rate)
        t = _readonly(time)
        if t.ndim != 1:
            raise ValidationError(f"time must have shape (n,), got {t.shape}")
        if not np.all(np.isfinite(t)):
            bad = int(np.flatnonzero(~np.isfinite(t))[0])
            raise ValidationError(f"time must be finite; sample {bad} is {float(t[bad])}")
        if t.size > 1:
            dt = np.diff(t)
            if np.any(dt <= 0):
                bad = int(np.flatnonzero(dt <= 0)[0])
                what = "repeats" if dt[bad] == 0 else "goes back"
                raise ValidationError(
                    f"time must be strictly increasing; at sample {bad + 1} it {what} "
                    f"({float(t[bad])!r} -> {float(t[bad + 1])!r}). Sort, drop or merge the samples first."
                )
        if rate is not None:
            check_regular(t, rate)
        self._set(t, rate, channels, intervals, metadata)

    def _set(self, t: NDArray[np.float64], rate: float | None, channels: Mapping[str, Channel],
             intervals: Iterable[Interval], metadata: Mapping[str, Any] | None) -> None:
        """Everything but the time axis checked and stored (``t`` and ``rate`` as validated by ``__init__``)."""
        chans: dict[str, Channel] = {}
        for name, ch in channels.items():
            if not isinstance(ch, Channel):
                raise ValidationError(f"channel {name!r} must be a Channel, got {type(ch).__name__}")
            if not NAME_RE.match(name):
                raise ValidationError(
                    f"channel name {name!r} must be '<sensor>.<quantity>' (letters, digits, '_' or '-')"
                )
            if ch.data.shape[0] != t.size:
                raise ValidationError(f"channel {name!r} has {ch.data.shape[0]} samples but time has {t.size}")
            chans[name] = ch
        self._time = t
        self._rate = rate
        self._channels = chans
        self._intervals = tuple(sorted(intervals, key=lambda i: (i.track, i.start, i.stop, i.label)))
        self._metadata = dict(metadata or {})

    # ---- construction -------------------------------------------------------------------------------------
    @classmethod
    def regular(
        cls,
        rate: float,
        channels: Mapping[str, Channel],
        *,
        t0: float = 0.0,
        intervals: Iterable[Interval] = (),
        metadata: Mapping[str, Any] | None = None,
    ) -> SensorStream:
        """A stream sampled at ``rate`` Hz starting at ``t0`` s (the length comes from the channels).

        Raises :class:`ValidationError` for a rate that is not a finite positive number of Hz, a non-finite ``t0``,
        and a rate whose sample times float64 cannot hold (overflowing, or too close together to differ at ``t0``).
        """
        rate = _check_rate(rate)
        if isinstance(t0, bool) or not isinstance(t0, numbers.Real) or not np.isfinite(t0):
            raise ValidationError(f"t0 must be a finite number of seconds, got {t0!r}")
        if not channels:
            raise ValidationError("regular() needs at least one channel to know the number of samples")
        first = next(iter(channels.values()))
        n = first.data.shape[0] if isinstance(first, Channel) else 0
        with np.errstate(over="ignore"):
            t = float(t0) + np.arange(n) / rate
        if n and not np.isfinite(t[-1]):
            raise ValidationError(f"rate {rate:g} Hz is too low for {n} samples: the sample times from t0 = {t0} s "
                                  "overflow float64")
        if n > 1 and not np.all(np.diff(t) > 0):
            raise ValidationError(f"rate {rate:g} Hz is too high to time {n} samples from t0 = {t0} s: samples "
                                  f"{1.0 / rate:.3g} s apart are not distinct in float64 there")
        return cls(t, channels, rate=rate, intervals=intervals, metadata=metadata)

    @classmethod
    def from_parts(cls, parts: StreamParts) -> SensorStream:
        """The stream of ``parts`` (what the stream files and converters below this module return), validated by
        the constructor."""
        return cls(parts.time, parts.channels, rate=parts.rate, intervals=parts.intervals, metadata=parts.metadata)

    def replace(self, **changes: Any) -> SensorStream:
        """A copy with some of ``time``, ``channels``, ``rate``, ``intervals``, ``metadata`` replaced."""
        if "time" not in changes and "rate" not in changes:
            # the time axis stays: this stream's constructor validated it (read-only), so only the rest is checked
            unknown = set(changes) - {"channels", "intervals", "metadata"}
            if not unknown:
                new = SensorStream.__new__(SensorStream)
                new._set(self._time, self._rate, changes.get("channels", self._channels),
                         changes.get("intervals", self._intervals), changes.get("metadata", self._metadata))
                return new
        kw: dict[str, Any] = {"time": self._time, "channels": self._channels, "rate": self._rate,
                              "intervals": self._intervals, "metadata": self._metadata}
        kw.update(changes)
        return SensorStream(kw.pop("time"), kw.pop("channels"), **kw)

    # ---- access ---------------------------------------------------------------------------------------------
    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times (s), shape ``(n,)``."""
        return self._time

    @property
    def rate(self) -> float | None:
        """Sampling rate (Hz) if regular, else ``None``."""
        return self._rate

    @property
    def nominal_rate(self) -> float:
        """``rate`` if regular, else ``1 / median(dt)`` (Hz); NaN for fewer than two samples."""
        if self._rate is not None:
            return self._rate
        return float(1.0 / np.median(np.diff(self._time))) if self._time.size > 1 else float("nan")

    @property
    def channels(self) -> Mapping[str, Channel]:
        return dict(self._channels)

    @property
    def intervals(self) -> tuple[Interval, ...]:
        return self._intervals

    @property
    def metadata(self) -> dict[str, Any]:
        return dict(self._metadata)

    @property
    def n(self) -> int:
        return int(self._time.size)

    def __len__(self) -> int:
        return self.n

    @property
    def duration(self) -> float:
        """``time[-1] - time[0]`` plus one sample period for regular streams (s)."""
        if self.n == 0:
            return 0.0
        extra = 1.0 / self._rate if self._rate else 0.0
        return float(self._time[-1] - self._time[0] + extra)

    @property
    def sensors(self) -> list[str]:
        """Sensor names in channel order (the part before the dot)."""
        return list(dict.fromkeys(name.split(".", 1)[0] for name in self._channels))

    @property
    def channel_names(self) -> list[str]:
        return list(self._channels)

    def __contains__(self, name: object) -> bool:
        return name in self._channels

    def __iter__(self) -> Iterator[str]:
        return iter(self._channels)

    def channel(self, name: str) -> Channel:
        """The :class:`Channel` ``name`` (raises :class:`ValidationError` listing the available ones)."""
        try:
            return self._channels[name]
        except KeyError:
            raise ValidationError(
                f"no channel {name!r}; this stream has: {', '.join(self._channels) or '(none)'}"
            ) from None

    def __getitem__(self, name: str) -> NDArray[Any]:
        """The data array of channel ``name``."""
        return self.channel(name).data

    def tracks(self) -> list[str]:
        """Names of the interval tracks present."""
        return list(dict.fromkeys(i.track for i in self._intervals))

    def intervals_of(self, track: str) -> tuple[Interval, ...]:
        return tuple(i for i in self._intervals if i.track == track)

    def labels_at(self, times: ArrayLike | None = None, track: str = "activity") -> NDArray[np.str_]:
        """Label of ``track`` at each time (default: the stream's samples); ``""`` where no interval covers it.

        Where intervals of one track overlap, the one starting last wins.
        """
        t = self._time if times is None else np.asarray(times, dtype=np.float64)
        out = np.full(t.shape, "", dtype=object)
        for iv in self.intervals_of(track):
            out[(t >= iv.start) & (t <= iv.stop)] = iv.label
        return out.astype(str)

    # ---- masks and gaps -------------------------------------------------------------------------------------
    def valid(self, name: str | None = None) -> NDArray[np.bool_]:
        """Mask ``(n,)``: True where channel ``name`` (or every float channel) has no NaN."""
        names = [name] if name is not None else list(self._channels)
        ok = np.ones(self.n, dtype=bool)
        for nm in names:
            d = self.channel(nm).data
            if d.dtype.kind == "f":
                ok &= np.isfinite(d).all(axis=1) if d.ndim == 2 else np.isfinite(d)
        return ok

    def gaps(self, name: str) -> list[tuple[int, int]]:
        """Runs of invalid samples of channel ``name`` as ``(start, stop)`` index pairs (stop exclusive)."""
        return runs(~self.valid(name))

    def fill_gaps(
        self, method: str = "linear", *, max_gap: float | None = None, channels: Sequence[str] | None = None
    ) -> SensorStream:
        """Fill NaN gaps explicitly.

        ``method``: ``"linear"`` (quaternion channels: slerp), ``"previous"`` (hold the last valid sample) or
        ``"nearest"``. Gaps whose valid neighbours are more than ``max_gap`` seconds apart, and gaps at the
        ends that ``"linear"`` cannot bridge, stay NaN. The metadata key ``"filled_gaps"`` records what was filled.
        """
        if method not in ("linear", "previous", "nearest"):
            raise ValidationError(f"method must be 'linear', 'previous' or 'nearest', got {method!r}")
        names = list(channels) if channels is not None else list(self._channels)
        new = dict(self._channels)
        record: dict[str, int] = {}
        t = self._time
        for nm in names:
            ch = self.channel(nm)
            if ch.data.dtype.kind != "f":
                continue
            runs = self.gaps(nm)
            if max_gap is not None:
                runs = [(a, b) for a, b in runs if t[min(b, self.n - 1)] - t[max(a - 1, 0)] <= max_gap]
            if not runs:
                continue
            fill_idx = np.concatenate([np.arange(a, b) for a, b in runs])
            ok = self.valid(nm)
            data = ch.data.reshape(self.n, -1).copy()
            if method == "linear" and ch.kind == "quat":
                data[fill_idx] = rotations.slerp(t[ok], data[ok], t[fill_idx])
            else:
                data[fill_idx] = _interp(t[ok], data[ok], t[fill_idx], method, extrapolate=method != "linear")
            filled = int(np.isfinite(data[fill_idx]).all(axis=1).sum())
            record[nm] = filled
            new[nm] = ch.replace(data=data.reshape(ch.data.shape))
        meta = self.metadata
        if record:
            meta["filled_gaps"] = [*meta.get("filled_gaps", []), {"method": method, "samples": record}]
        return self.replace(channels=new, metadata=meta)

    # ---- selection and slicing ------------------------------------------------------------------------------
    def select(
        self, sensors: str | Sequence[str] | None = None, channels: str | Sequence[str] | None = None
    ) -> SensorStream:
        """A stream with only some sensors and/or channels (shell-style patterns allowed, e.g. ``"*.acc"``)."""
        names = list(self._channels)
        if sensors is not None:
            pats = [sensors] if isinstance(sensors, str) else list(sensors)
            names = [n for n in names if any(fnmatch.fnmatchcase(n.split(".", 1)[0], p) for p in pats)]
        if channels is not None:
            pats = [channels] if isinstance(channels, str) else list(channels)
            names = [n for n in names if any(fnmatch.fnmatchcase(n, p) for p in pats)]
        if not names:
            raise ValidationError(
                f"selection sensors={sensors!r} channels={channels!r} matches none of: {', '.join(self._channels)}"
            )
        return self.replace(channels={n: self._channels[n] for n in names})

    def slice_time(self, start: float | None = None, stop: float | None = None) -> SensorStream:
        """Samples with ``start <= t < stop`` (s); intervals are clipped to the new span."""
        t = self._time
        lo = 0 if start is None else int(np.searchsorted(t, start, side="left"))
        hi = self.n if stop is None else int(np.searchsorted(t, stop, side="left"))
        return self.isel(slice(lo, hi))

    def isel(self, index: slice | ArrayLike) -> SensorStream:
        """Samples by index (a slice, or sorted integer/boolean indices); intervals clipped to the new span."""
        t = self._time[index]
        chans = {n: c.replace(data=c.data[index]) for n, c in self._channels.items()}
        rate = self._rate
        if rate is not None:
            if isinstance(index, slice):
                step = 1 if index.step is None else index.step
                rate = rate / abs(step)
            elif t.size > 1 and not np.allclose(np.diff(t), 1.0 / rate):
                rate = None
        ivs = self._intervals
        if t.size:
            t0, t1 = float(t[0]), float(t[-1])
            ivs = tuple(
                Interval(max(i.start, t0), min(i.stop, t1), i.label, i.track, i.attrs)
                for i in ivs if i.stop >= t0 and i.start <= t1
            )
        else:
            ivs = ()
        return SensorStream(t, chans, rate=rate, intervals=ivs, metadata=self._metadata)

    # ---- units ----------------------------------------------------------------------------------------------
    def to_si(self) -> SensorStream:
        """Every channel in SI units (g -> m/s^2, deg/s -> rad/s, ...); ``a.u.`` channels stay as declared."""
        return self.replace(channels={n: c.to_si() for n, c in self._channels.items()})

    def with_unit(self, name: str, unit: str) -> SensorStream:
        """Channel ``name`` converted to ``unit``."""
        ch = self.channel(name)
        new = dict(self._channels)
        new[name] = ch.replace(data=units.convert(ch.data, ch.unit, unit), unit=unit)
        return self.replace(channels=new)

    def with_channels(self, channels: Mapping[str, Channel]) -> SensorStream:
        """Channels added (or replaced by name)."""
        return self.replace(channels={**self._channels, **channels})

    def without(self, *names: str) -> SensorStream:
        """A stream without the named channels."""
        for nm in names:
            self.channel(nm)
        return self.replace(channels={n: c for n, c in self._channels.items() if n not in names})

    def with_intervals(self, intervals: Iterable[Interval], *, replace_tracks: bool = False) -> SensorStream:
        """Intervals added (or, with ``replace_tracks``, replacing every interval of the tracks given)."""
        new = tuple(intervals)
        keep = self._intervals
        if replace_tracks:
            tracks = {i.track for i in new}
            keep = tuple(i for i in keep if i.track not in tracks)
        return self.replace(intervals=keep + new)

    # ---- resampling -----------------------------------------------------------------------------------------
    def resample(self, rate: float, *, method: str = "linear", start: float | None = None,
                 stop: float | None = None) -> SensorStream:
        """Resample onto a regular grid at ``rate`` Hz from ``start`` (default ``time[0]``) up to ``stop``.

        ``method="linear"``: linear interpolation (``quat`` channels: slerp; ``label``/``mask``: previous
        sample); an output sample next to a NaN input sample is NaN. ``method="nearest"``: nearest sample.
        ``method="polyphase"`` (regular, NaN-free streams only): anti-aliased ``scipy.signal.resample_poly``
        for downsampling, followed by the same grid. Times outside the input span are not produced.
        """
        if not (np.isfinite(rate) and rate > 0):
            raise ValidationError(f"rate must be positive, got {rate}")
        if self.n < 2:
            raise ValidationError("resample() needs at least two samples")
        t = self._time
        t0 = t[0] if start is None else float(start)
        t1 = t[-1] if stop is None else float(stop)
        n_new = int(np.floor((t1 - t0) * rate + 1e-9)) + 1
        new_t = t0 + np.arange(max(n_new, 0)) / rate
        new_t = new_t[(new_t >= t[0] - 1e-12) & (new_t <= t[-1] + 1e-12)]
        if method == "polyphase":
            return self._resample_polyphase(rate, new_t)
        if method not in ("linear", "nearest"):
            raise ValidationError(f"method must be 'linear', 'nearest' or 'polyphase', got {method!r}")
        chans = {}
        for nm, ch in self._channels.items():
            if ch.kind == "quat" and method == "linear":
                data = rotations.slerp(t, ch.data, new_t)
            elif ch.kind in ("label", "mask"):
                data = _interp(t, ch.data, new_t, "previous", extrapolate=True).astype(ch.data.dtype)
            else:
                data = _interp(t, ch.data, new_t, method, extrapolate=False)
            chans[nm] = ch.replace(data=data)
        meta = self.metadata
        meta["resampled_from"] = self._rate if self._rate is not None else "irregular"
        return SensorStream(new_t, chans, rate=rate, intervals=self._intervals, metadata=meta)

    def _resample_polyphase(self, rate: float, new_t: NDArray[np.float64]) -> SensorStream:
        from fractions import Fraction

        from scipy.signal import resample_poly

        if self._rate is None:
            raise ValidationError("polyphase resampling needs a regular stream; use method='linear'")
        if not self.valid().all():
            raise ValidationError("polyphase resampling needs NaN-free data; fill_gaps() first or use 'linear'")
        frac = Fraction(rate / self._rate).limit_denominator(1000)
        chans = {}
        for nm, ch in self._channels.items():
            if ch.kind in ("quat", "label", "mask"):
                src = self.replace(channels={nm: ch}).resample(rate, method="linear")
                data = src[nm][: new_t.size]
            else:
                y = resample_poly(ch.data, frac.numerator, frac.denominator, axis=0)
                data = y[: new_t.size]
            if data.shape[0] < new_t.size:
                new_t = new_t[: data.shape[0]]
                chans = {k: v.replace(data=v.data[: new_t.size]) for k, v in chans.items()}
            chans[nm] = ch.replace(data=data)
        meta = self.metadata
        meta["resampled_from"] = self._rate
        return SensorStream(new_t, chans, rate=rate, intervals=self._intervals, metadata=meta)

    # ---- combination ----------------------------------------------------------------------------------------
    @classmethod
    def concat(cls, streams: Sequence[SensorStream]) -> SensorStream:
        """Streams one after the other in time (same channels, units and frames; times strictly increasing).

        The result is regular when every part has the same rate and each starts one period after the last.
        """
        if not streams:
            raise ValidationError("concat() needs at least one stream")
        first = streams[0]
        for k, s in enumerate(streams[1:], 1):
            if s.channel_names != first.channel_names:
                raise ValidationError(f"stream {k} has channels {s.channel_names}, expected {first.channel_names}")
            for nm in first.channel_names:
                a, b = first.channel(nm), s.channel(nm)
                if (a.unit, a.frame, a.components, a.kind) != (b.unit, b.frame, b.components, b.kind):
                    raise ValidationError(f"channel {nm!r} of stream {k} differs in unit/frame/components/kind")
        time = np.concatenate([s.time for s in streams])
        chans = {nm: first.channel(nm).replace(data=np.concatenate([s[nm] for s in streams]))
                 for nm in first.channel_names}
        rate = first.rate
        if rate is not None:
            for prev, s in itertools.pairwise(streams):
                if s.rate != rate or prev.n == 0 or s.n == 0 or not np.isclose(s.time[0] - prev.time[-1], 1 / rate):
                    rate = None
                    break
        ivs = [i for s in streams for i in s.intervals]
        meta = first.metadata
        meta["concatenated"] = len(streams)
        return cls(time, chans, rate=rate, intervals=ivs, metadata=meta)

    def merge(self, other: SensorStream) -> SensorStream:
        """Channels of two streams on the same time axis (channel names must not clash)."""
        if other.n != self.n or not np.allclose(other.time, self._time, rtol=0, atol=1e-9):
            raise ValidationError("merge() needs streams on the same time axis; resample() one onto the other")
        clash = set(self._channels) & set(other._channels)
        if clash:
            raise ValidationError(f"merge(): both streams have channels {sorted(clash)}")
        return self.replace(channels={**self._channels, **other._channels},
                            intervals=self._intervals + other._intervals,
                            metadata={**other._metadata, **self._metadata})

    # ---- description ----------------------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """A JSON-serialisable summary: samples, rate, duration, sensors, channels, labels."""
        chans = {}
        for nm, ch in self._channels.items():
            nan = int((~self.valid(nm)).sum()) if ch.data.dtype.kind == "f" else 0
            chans[nm] = {"unit": ch.unit, "frame": ch.frame, "kind": ch.kind, "components": list(ch.components),
                         "shape": list(ch.data.shape), "nan_samples": nan}
        tracks = {tr: {"intervals": len(self.intervals_of(tr)),
                       "labels": sorted({i.label for i in self.intervals_of(tr)})} for tr in self.tracks()}
        return {
            "samples": self.n,
            "rate_hz": self._rate,
            "nominal_rate_hz": self.nominal_rate if self.n > 1 else None,
            "start_s": float(self._time[0]) if self.n else None,
            "duration_s": self.duration,
            "sensors": self.sensors,
            "channels": chans,
            "tracks": tracks,
            "metadata": _jsonable(self._metadata),
        }

    def __repr__(self) -> str:
        rate = f"{self._rate:g} Hz" if self._rate else "irregular"
        return (f"SensorStream({self.n} samples, {rate}, {self.duration:.3f} s, "
                f"channels=[{', '.join(self._channels)}], intervals={len(self._intervals)})")

    def equals(self, other: SensorStream) -> bool:
        """True when both streams hold the same data (NaN equal to NaN), units, frames, intervals and metadata."""
        if not isinstance(other, SensorStream) or self.channel_names != other.channel_names:
            return False
        if self._rate != other._rate or not np.array_equal(self._time, other._time):
            return False
        for nm in self._channels:
            a, b = self._channels[nm], other._channels[nm]
            if (a.unit, a.frame, a.components, a.kind) != (b.unit, b.frame, b.components, b.kind):
                return False
            if a.data.dtype != b.data.dtype or not np.array_equal(a.data, b.data, equal_nan=a.data.dtype.kind == "f"):
                return False
        return (self._intervals == other._intervals
                and [i.attrs for i in self._intervals] == [i.attrs for i in other._intervals]
                and _jsonable(self._metadata) == _jsonable(other._metadata))

    # ---- the ecosystem (core._pandas, core._xarray, core.plot: below this module, imported when called) ------------
    def to_pandas(self) -> Any:
        """This stream as a :class:`pandas.DataFrame`: index ``time_s`` (s), one column per component named
        ``"<sensor>.<quantity>[<component>]"`` (a scalar channel: its bare name), units, frames, kinds, rate,
        intervals and metadata in ``attrs["inertia"]``; :meth:`from_pandas` reads it back exactly. Needs pandas
        (``inertia[pandas]``); see :func:`inertia.core.pandas.stream_to_pandas`."""
        from inertia.core._pandas import stream_to_pandas

        return stream_to_pandas(self)

    @classmethod
    def from_pandas(cls, df: Any, *, rate: float | str | None = "auto", units: Mapping[str, str] | None = None,
                    frames: Mapping[str, str] | None = None, kinds: Mapping[str, str] | None = None,
                    metadata: Mapping[str, Any] | None = None) -> SensorStream:
        """A stream from a DataFrame made by :meth:`to_pandas` (exactly), or a user's own with ``units=``
        (``{channel: unit}``); ``rate`` in Hz, ``None`` for irregular, ``"auto"`` for the stored one. Raises
        :class:`ValidationError` naming the column that cannot be mapped; see
        :func:`inertia.core.pandas.stream_from_pandas`."""
        from inertia.core._pandas import parts_from_pandas

        return cls.from_parts(parts_from_pandas(df, rate=rate, units=units, frames=frames, kinds=kinds,
                                                metadata=metadata))

    def to_xarray(self) -> Any:
        """This stream as an :class:`xarray.Dataset`: coordinate ``time_s`` (s), one variable per channel with a
        component dim (``component`` for x, y, z), ``units``/``frame``/``kind`` in each variable's attrs. Needs
        xarray (``inertia[pandas]``); see :mod:`inertia.core.xarray`."""
        from inertia.core._xarray import stream_to_xarray

        return stream_to_xarray(self)

    def plot(self, channels: str | Sequence[str] | None = None, *, ax: Any = None, **kwargs: Any) -> Any:
        """A quick look: one axis per quantity (kind and unit), units on the axes, NaN gaps shaded; returns the
        matplotlib ``Figure`` (no pyplot state). ``channels``: names or patterns (default all); ``ax``: an Axes
        (or one per quantity) to draw into. See :func:`inertia.core.plot.plot_stream`."""
        from inertia.core.plot import plot_stream

        return plot_stream(self, channels, ax=ax, **kwargs)

    # ---- persistence ----------------------------------------------------------------------------------------
    def save(self, path: str | PathLike[str]) -> Path:
        """Save losslessly to ``.npz`` (numpy, always available) or ``.parquet`` (needs ``pyarrow``).

        The write is atomic (:mod:`inertia.core.atomic`): a unique temporary file beside ``path`` replaces it in
        one step, so ``path`` is always a complete file, even with concurrent savers; nothing is left on an error.
        Raises :class:`ValidationError` for another suffix or a folder that does not exist or is not writable.
        """
        from inertia.core.atomic import check_writable

        path = Path(path)
        if path.suffix not in (".npz", ".parquet"):
            raise ValidationError(f"cannot save to {path.name!r}: use a .npz or .parquet file name")
        check_writable(path, what="stream file")
        if path.suffix == ".npz":
            from inertia.core import npz

            return npz.write(self, path)
        from inertia.core import parquet

        return parquet.write(self, path)

    @classmethod
    def load(cls, path: str | PathLike[str]) -> SensorStream:
        """Load a stream written by :meth:`save` (``.npz`` or ``.parquet``).

        Everything the file declares (header, member shapes and dtypes, sizes) is validated before any data is
        read; a damaged or foreign file raises :class:`~inertia.core.errors.FileFormatError` naming the file and
        the field (see :mod:`inertia.core.npz`).
        """
        path = Path(path)
        if path.suffix == ".parquet":
            from inertia.core import parquet

            parts = parquet.read(path)
        else:
            from inertia.core import npz

            parts = npz.read(path)
        try:
            return cls.from_parts(parts)
        except ValidationError as exc:  # the readers check what the constructor does: a safety net, never hit
            raise FileFormatError(path, str(exc), field="header") from None


def _interp(t: NDArray[np.float64], y: NDArray[Any], new_t: NDArray[np.float64], method: str, *,
            extrapolate: bool) -> NDArray[np.float64]:
    """Interpolate ``y`` (``(n,)`` or ``(n, k)``) at ``new_t``; NaN inputs propagate to their neighbours (linear)."""
    y = np.asarray(y)
    if t.size == 0:  # nothing valid to interpolate from (e.g. an all-NaN channel)
        return np.full((new_t.size, *y.shape[1:]), np.nan)
    y2 = y.reshape(y.shape[0], -1).astype(np.float64)
    if method == "previous":
        idx = np.clip(np.searchsorted(t, new_t, side="right") - 1, 0, t.size - 1)
        out = y2[idx]
        if not extrapolate:
            out[new_t < t[0]] = np.nan
    elif method == "nearest":
        right = np.clip(np.searchsorted(t, new_t), 0, t.size - 1)
        left = np.clip(right - 1, 0, t.size - 1)
        idx = np.where(np.abs(new_t - t[left]) <= np.abs(t[right] - new_t), left, right)
        out = y2[idx]
        if not extrapolate:
            out[(new_t < t[0]) | (new_t > t[-1])] = np.nan
    else:
        if t.size == 1:
            out = np.where(np.isclose(new_t, t[0])[:, None], y2[0], np.nan)
        else:
            i = np.clip(np.searchsorted(t, new_t, side="right") - 1, 0, t.size - 2)
            w = ((new_t - t[i]) / (t[i + 1] - t[i]))[:, None]
            exact = w[:, 0] == 0.0
            out = y2[i] * (1.0 - w) + y2[i + 1] * w
            out[exact] = y2[i[exact]]
            at_end = new_t == t[-1]
            out[at_end] = y2[-1]
            outside = (new_t < t[0]) | (new_t > t[-1])
            out[outside] = np.nan
    return out.reshape(new_t.size, *y.shape[1:])


def _jsonable(obj: Any) -> Any:
    """``obj`` as JSON data (:func:`inertia.core.results.to_jsonable`), so that metadata compares and saves
    identically; a value JSON has no form for raises :class:`ValidationError`."""
    return to_jsonable(obj)
