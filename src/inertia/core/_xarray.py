"""A stream's parts to and from an :class:`xarray.Dataset` (below the stream).

The code behind :mod:`inertia.core.xarray` (the public module: import from there) and ``SensorStream.to_xarray``;
like ``inertia.core._pandas`` it reads anything stream-shaped and returns :class:`~inertia.core.parts.StreamParts`,
never importing :mod:`inertia.core.stream`.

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
  header, as a JSON string so that the Dataset also writes to netCDF), which :func:`parts_from_xarray` reads back.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import numpy as np

from inertia.core import npz
from inertia.core._pandas import ATTRS_KEY, TIME_INDEX
from inertia.core.channels import Channel
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.parts import StreamLike, StreamParts

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["component_dim", "parts_from_xarray", "stream_to_xarray"]


def _require_xarray() -> Any:
    try:
        import xarray
    except ImportError:  # pragma: no cover - depends on the environment
        raise ValidationError("this needs xarray: pip install 'inertia[pandas]'") from None
    return xarray


def component_dim(components: tuple[str, ...]) -> str:
    """The dim name of a channel with these component names (``component`` for ``x, y, z``)."""
    if components == ("x", "y", "z"):
        return "component"
    sep = "" if all(len(c) == 1 for c in components) else "_"
    return "component_" + sep.join(components)


def stream_to_xarray(stream: StreamLike) -> xr.Dataset:
    """``stream`` as an xarray Dataset (layout in the module docstring); values are not converted.

    Returns
    -------
    xarray.Dataset
        ``time_s`` coordinate (s), one variable per channel, the stream header in ``attrs["inertia"]``.
    """
    xr = _require_xarray()
    dims_used: dict[str, tuple[str, ...]] = {}
    variables = {}
    coords: dict[str, Any] = {TIME_INDEX: (TIME_INDEX, np.array(stream.time), {"units": "s"})}
    for nm, ch in stream.channels.items():
        attrs = {"units": ch.unit, "frame": ch.frame, "kind": ch.kind}
        if ch.data.ndim == 1:
            variables[nm] = xr.Variable((TIME_INDEX,), np.array(ch.data), attrs)
            continue
        dim = component_dim(ch.components)
        if dims_used.setdefault(dim, ch.components) != ch.components:
            dim = f"{nm}.component"  # two component sets with one name: this channel gets a dim of its own
        dims_used[dim] = ch.components
        coords[dim] = (dim, list(ch.components))
        variables[nm] = xr.Variable((TIME_INDEX, dim), np.array(ch.data), attrs)
    attrs: dict[str, Any] = {ATTRS_KEY: json.dumps(npz.stream_header(stream))}
    if stream.rate is not None:
        attrs["rate_hz"] = stream.rate
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def parts_from_xarray(ds: xr.Dataset) -> StreamParts:
    """The parts of the stream of a Dataset written by :func:`stream_to_xarray` (exactly the stream that was
    written, once :func:`inertia.core.xarray.stream_from_xarray` assembles them).

    Raises
    ------
    ValidationError
        When ``attrs["inertia"]`` is missing or damaged, or a variable does not match what it declares.
    """
    raw = ds.attrs.get(ATTRS_KEY)
    if not isinstance(raw, str):
        raise ValidationError(f"the Dataset has no attrs[{ATTRS_KEY!r}] JSON header (it was not made by to_xarray)")
    try:
        header = npz.validate_header(None, json.loads(raw))
    except (FileFormatError, json.JSONDecodeError) as exc:
        reason = getattr(exc, "reason", str(exc))
        raise ValidationError(f"Dataset.attrs[{ATTRS_KEY!r}]: {reason}") from None
    if TIME_INDEX not in ds.coords:
        raise ValidationError(f"the Dataset has no {TIME_INDEX!r} coordinate")
    time = np.asarray(ds[TIME_INDEX].values, dtype=np.float64)
    chans = {}
    for nm, spec in header.channels.items():
        if nm not in ds.data_vars:
            raise ValidationError(f"variable {nm!r} is missing (attrs[{ATTRS_KEY!r}] declares it)")
        data = np.asarray(ds[nm].values)
        if data.ndim != len(spec.shape) or data.dtype.kind != spec.dtype.kind:
            raise ValidationError(f"variable {nm!r} is {data.dtype} of shape {data.shape}; the header declares "
                                  f"{spec.dtype} of shape {tuple(spec.shape)}")
        try:
            chans[nm] = Channel(data, spec.unit, spec.frame, spec.components, spec.kind)
        except ValidationError as exc:
            raise ValidationError(f"variable {nm!r}: {exc}") from None
    return StreamParts(time, chans, header.rate, header.intervals, header.metadata)
