"""Result conventions: the one JSON encoder/decoder of inertia and the mixin every result dataclass shares.

Every public result dataclass inherits :class:`ResultMixin` and so has ``to_dict``/``from_dict``/``to_json``/
``from_json`` that round-trip exactly (``tests/test_results.py`` checks every one, found by walking the package).
Stream metadata, ``Motion.save`` headers and results all go through :func:`to_jsonable` and :func:`dumps`.

Encoding (:func:`to_jsonable`)
    * numpy scalars -> Python ``bool``/``int``/``float`` (complex is refused); ``Path``/``PathLike`` -> ``str``;
      ``Enum`` -> its value; tuples and lists -> lists; mappings -> dicts with ``str`` keys;
    * a dataclass (nested ones too) -> a dict of its fields (a :class:`ResultMixin` through its ``to_dict``);
    * a numpy array -> a nested list, or with ``exact_arrays=True`` (what results use) the tagged form
      ``{"__ndarray__": nested list, "dtype": "<f8", "shape": [n, 3]}`` so that dtype and shape - an empty
      ``(0, 3)`` array, an ``int32`` index - come back exactly, even inside an untyped ``dict`` field.

Non-finite floats: Python's ``NaN``/``Infinity``/``-Infinity`` tokens (``allow_nan=True``), decided once here.
    Why: inertia keeps NaN as data (a gap, an undefined error angle), in typed fields *and* in untyped metadata.
    ``null`` would be read back as ``None``, which is a different value in an ``Optional`` field or a metadata
    dict, so the round trip could not be exact without type hints everywhere; string sentinels would collide with
    real strings. The tokens are what Python's :mod:`json`, pandas and numpy read; a strict RFC 8259 reader
    (``jq``, JavaScript's ``JSON.parse``) rejects them: convert with ``strict=True`` in :func:`dumps`, which maps
    non-finite floats to ``null`` (lossy, for export only).

Decoding (:meth:`ResultMixin.from_dict`) follows each field's type hint: a nested result or dataclass, a
``tuple[...]``, a ``Path``, an ``NDArray[...]`` (dtype from the hint when the value is a plain list), unions with
``None``, ``dict[str, X]`` and ``list[X]``; tagged arrays are restored wherever they appear.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import types
import typing
from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np

from inertia.core.errors import ValidationError

__all__ = ["ARRAY_TAG", "ResultMixin", "dumps", "from_jsonable", "loads", "to_jsonable"]

ARRAY_TAG = "__ndarray__"

R = TypeVar("R", bound="ResultMixin")


def to_jsonable(obj: Any, *, exact_arrays: bool = False) -> Any:
    """``obj`` as plain JSON data (dict, list, str, int, float, bool, None); see the module docstring.

    Parameters
    ----------
    obj
        Any nesting of dataclasses, mappings, sequences, numpy arrays and scalars, paths, enums and JSON scalars.
    exact_arrays
        Encode arrays in the tagged form that keeps dtype and shape (results); else as nested lists (metadata).

    Raises
    ------
    ValidationError
        For a value JSON has no form for (a callable, a complex number, an object array...), naming its type and
        where it is (``a.b[2]``).
    """
    return _encode(obj, exact_arrays, "value")


def _encode(o: Any, exact: bool, where: str) -> Any:
    if o is None or isinstance(o, (bool, str)):
        return o
    if isinstance(o, (int, float)) and not isinstance(o, enum.Enum):
        return o if type(o) in (int, float) else (int(o) if isinstance(o, int) else float(o))
    if isinstance(o, np.generic):
        if isinstance(o, (np.bool_, np.integer, np.floating)):
            return o.item()
        raise ValidationError(f"{where}: numpy {type(o).__name__} has no JSON form (expected bool, int, float or str)")
    if isinstance(o, np.ndarray):
        return _encode_array(o, exact, where)
    if isinstance(o, enum.Enum):
        return _encode(o.value, exact, where)
    if isinstance(o, (PathLike, Path)):
        return str(o)
    if isinstance(o, ResultMixin):
        return o.to_dict()
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return {f.name: _encode(getattr(o, f.name), exact, f"{where}.{f.name}") for f in dataclasses.fields(o)}
    if isinstance(o, Mapping):
        out = {}
        for k, v in o.items():
            key = k.item() if isinstance(k, np.generic) else k
            if not isinstance(key, (str, int, float, bool)) or key is None:
                raise ValidationError(f"{where}: a key of type {type(k).__name__} has no JSON form (use str keys)")
            out[str(key)] = _encode(v, exact, f"{where}[{key!r}]")
        return out
    if isinstance(o, (list, tuple, set, frozenset)):
        items = sorted(o, key=repr) if isinstance(o, (set, frozenset)) else o
        return [_encode(v, exact, f"{where}[{i}]") for i, v in enumerate(items)]
    raise ValidationError(f"{where}: a value of type {type(o).__name__} has no JSON form "
                          "(expected numbers, strings, arrays, paths, mappings, sequences or dataclasses)")


def _encode_array(a: np.ndarray, exact: bool, where: str) -> Any:
    if a.dtype.kind not in "biufU":
        raise ValidationError(f"{where}: an array of dtype {a.dtype} has no JSON form "
                              "(expected bool, int, float or str)")
    data = a.tolist()
    if not exact:
        return data
    return {ARRAY_TAG: data, "dtype": a.dtype.str, "shape": list(a.shape)}


def from_jsonable(data: Any) -> Any:
    """Undo :func:`to_jsonable` where no type is known: tagged arrays become arrays, the rest stays as read."""
    if isinstance(data, dict):
        if ARRAY_TAG in data:
            return _decode_array(data, "value")
        return {k: from_jsonable(v) for k, v in data.items()}
    if isinstance(data, list):
        return [from_jsonable(v) for v in data]
    return data


def _decode_array(d: Mapping[str, Any], where: str) -> np.ndarray:
    try:
        dtype = np.dtype(d["dtype"])
        shape = tuple(int(n) for n in d["shape"])
        arr = np.array(d[ARRAY_TAG], dtype=dtype)
        return arr.reshape(shape)
    except (KeyError, TypeError, ValueError) as exc:
        raise ValidationError(f"{where}: not a valid encoded array (expected {ARRAY_TAG!r}, 'dtype' and 'shape' "
                              f"that agree): {exc}") from exc


def dumps(obj: Any, *, indent: int | None = 2, exact_arrays: bool = False, strict: bool = False) -> str:
    """``obj`` as JSON text through :func:`to_jsonable` (NaN/inf as Python's tokens, or ``null`` with ``strict``)."""
    data = to_jsonable(obj, exact_arrays=exact_arrays)
    if strict:
        data = _nulls_for_nonfinite(data)
    return json.dumps(data, indent=indent, allow_nan=not strict)


def _nulls_for_nonfinite(d: Any) -> Any:
    if isinstance(d, float) and not math.isfinite(d):
        return None
    if isinstance(d, dict):
        return {k: _nulls_for_nonfinite(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_nulls_for_nonfinite(v) for v in d]
    return d


def loads(text: str | bytes, *, what: str = "JSON") -> Any:
    """Parse JSON text (NaN tokens accepted); malformed text raises :class:`ValidationError` naming the position."""
    try:
        return json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValidationError(f"{what}: not valid JSON ({exc})") from exc


class ResultMixin:
    """``to_dict``/``from_dict``/``to_json``/``from_json`` for a result dataclass, exact in both directions.

    Inherit it in a ``@dataclass``: ``@dataclass(frozen=True) class AxisFit(ResultMixin): ...``. The dict holds
    each field by name, encoded by :func:`to_jsonable` with ``exact_arrays=True``; :meth:`from_dict` decodes each
    field by its type hint and calls the constructor, so ``__post_init__`` validation runs on what is read.
    A class whose stored form differs from its fields (derived fields, renamed keys) overrides :meth:`to_dict`
    and :meth:`from_dict` and keeps the JSON methods.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass
    ... class Fit(ResultMixin):
    ...     rms_deg: float
    >>> Fit.from_json(Fit(float("nan")).to_json()).rms_deg
    nan
    """

    _json_exact_arrays: ClassVar[bool] = True

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON data (arrays tagged with dtype and shape)."""
        if not dataclasses.is_dataclass(self):
            raise TypeError(f"{type(self).__name__} is not a dataclass: override to_dict")
        return {f.name: _encode(getattr(self, f.name), self._json_exact_arrays, f"{type(self).__name__}.{f.name}")
                for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls: type[R], d: Mapping[str, Any]) -> R:
        """Rebuild from :meth:`to_dict`'s output; unknown or missing keys raise :class:`ValidationError`."""
        return _build(cls, d, cls.__name__)

    def to_json(self, path: str | PathLike[str] | None = None, *, indent: int | None = 2) -> str:
        """The JSON text of :meth:`to_dict`; written atomically to ``path`` too when one is given."""
        text = json.dumps(self.to_dict(), indent=indent, allow_nan=True)
        if path is not None:
            from inertia.core.atomic import write_text

            write_text(path, text + "\n")
        return text

    @classmethod
    def from_json(cls: type[R], text_or_path: str | bytes | PathLike[str]) -> R:
        """Read :meth:`to_json`'s output from a JSON string or a file path (``Path`` or a string not starting
        with ``{``); a missing file or bad JSON raises :class:`ValidationError`."""
        if isinstance(text_or_path, PathLike) or (isinstance(text_or_path, str)
                                                  and not text_or_path.lstrip().startswith(("{", "["))):
            p = Path(text_or_path)
            try:
                text: str | bytes = p.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise ValidationError(f"{cls.__name__}.from_json: cannot read {str(p)!r} ({exc})") from exc
            what = f"{cls.__name__} file {str(p)!r}"
        else:
            text, what = text_or_path, f"{cls.__name__} JSON"
        data = loads(text, what=what)
        if not isinstance(data, dict):
            raise ValidationError(f"{what}: expected a JSON object, got {type(data).__name__}")
        return cls.from_dict(data)


def _build(cls: type, d: Any, where: str) -> Any:
    if not isinstance(d, Mapping):
        raise ValidationError(f"{where}: expected an object of fields, got {type(d).__name__}")
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = set(d) - set(fields)
    if unknown:
        raise ValidationError(f"{where}: unknown field(s) {sorted(unknown)} (expected some of {sorted(fields)})")
    kwargs = {}
    for name, f in fields.items():
        if name not in d:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ValidationError(f"{where}: missing field {name!r}")
            continue
        kwargs[name] = _decode(d[name], hints.get(name, Any), f"{where}.{name}")
    return cls(**kwargs)


_HINT_CACHE: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINT_CACHE:
        _HINT_CACHE[cls] = typing.get_type_hints(cls)
    return _HINT_CACHE[cls]


def _decode(v: Any, hint: Any, where: str) -> Any:
    if isinstance(v, dict) and ARRAY_TAG in v:
        return _decode_array(v, where)
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if hint is Any or hint is object:
        return from_jsonable(v)
    if origin in (typing.Union, types.UnionType):
        if v is None and type(None) in args:
            return None
        if type(v) in (int, str, bool) and type(v) in args:  # the exact JSON type first: 17 stays an int
            return v
        last: ValidationError | None = None
        for a in (a for a in args if a is not type(None)):
            try:
                return _decode(v, a, where)
            except (ValidationError, TypeError, ValueError) as exc:
                last = exc if isinstance(exc, ValidationError) else ValidationError(f"{where}: {exc}")
        raise last or ValidationError(f"{where}: no type of {hint} fits {v!r}")
    if origin is typing.Literal:
        return v
    if origin is ClassVar:
        return v
    if isinstance(hint, type) and issubclass(hint, ResultMixin):
        return hint.from_dict(v)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return _build(hint, v, where)
    if hint is np.ndarray or origin is np.ndarray:
        return _decode_plain_array(v, args, where)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return hint(v)
    if hint is Path or (isinstance(hint, type) and issubclass(hint, PathLike)):
        return None if v is None else Path(v)
    if hint is float:
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
    if origin is tuple or hint is tuple:
        return _decode_tuple(v, args, where)
    if origin in (list, set, frozenset) or hint in (list, set, frozenset):
        item = args[0] if args else Any
        seq = [_decode(x, item, f"{where}[{i}]") for i, x in enumerate(_as_list(v, where))]
        return seq if (origin or hint) is list else (origin or hint)(seq)
    if origin in (dict, Mapping) or hint in (dict, Mapping) or origin is typing.get_origin(Mapping[str, Any]):
        if not isinstance(v, dict):
            raise ValidationError(f"{where}: expected an object, got {type(v).__name__}")
        vt = args[1] if len(args) == 2 else Any
        return {k: _decode(x, vt, f"{where}[{k!r}]") for k, x in v.items()}
    return from_jsonable(v)


def _as_list(v: Any, where: str) -> list[Any]:
    if not isinstance(v, list):
        raise ValidationError(f"{where}: expected a list, got {type(v).__name__}")
    return v


def _decode_tuple(v: Any, args: tuple[Any, ...], where: str) -> tuple[Any, ...]:
    items = _as_list(v, where)
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(_decode(x, args[0], f"{where}[{i}]") for i, x in enumerate(items))
    if args and args != ((),):
        if len(args) != len(items):
            raise ValidationError(f"{where}: expected {len(args)} items, got {len(items)}")
        return tuple(_decode(x, a, f"{where}[{i}]") for i, (a, x) in enumerate(zip(args, items, strict=True)))
    return tuple(from_jsonable(x) for x in items)


def _decode_plain_array(v: Any, args: tuple[Any, ...], where: str) -> np.ndarray:
    dtype = None
    if len(args) == 2:
        dargs = typing.get_args(args[1])
        if dargs and isinstance(dargs[0], type) and issubclass(dargs[0], np.generic):
            dtype = dargs[0]
    try:
        return np.asarray(v, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValidationError(f"{where}: expected a numeric array: {exc}") from exc
