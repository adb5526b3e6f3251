"""The worker of the fuzz campaign: reads case files and says how each read ended (one JSON line per case).

Run by the supervisor (:mod:`fuzz.runner`) as ``python -m fuzz.worker [PLUGIN ...]``; a plugin is a module whose
``FUZZ_FORMATS`` (a list of :class:`fuzz.seeds.FormatSpec`) is added to the formats (the self-test's fake
readers). The protocol runs on a copy of the original stdout; fd 1 is pointed at stderr so that anything a
compiled library prints cannot break it.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import sys
import time
import traceback
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from fuzz.seeds import SPECS, register

__all__ = ["classify", "digest", "load_plugins", "run_case"]

_SKIP_KEYS = {"metadata", "source", "path"}  # paths and file hashes differ from the seed's by construction


def load_plugins(names: list[str]) -> None:
    """Import each plugin module and register its ``FUZZ_FORMATS``."""
    for name in names:
        for spec in getattr(importlib.import_module(name), "FUZZ_FORMATS", []):
            register(spec)


def _feed(h: Any, obj: Any, depth: int = 0) -> None:
    from inertia.core.stream import SensorStream

    if depth > 20:
        h.update(b"<deep>")
    elif isinstance(obj, SensorStream):
        _feed(h, obj.time, depth + 1)
        for nm in obj.channel_names:
            ch = obj.channel(nm)
            _feed(h, [nm, ch.unit, ch.kind, ch.frame, list(ch.components)], depth + 1)
            _feed(h, ch.data, depth + 1)
    elif isinstance(obj, np.ndarray):
        h.update(f"{obj.dtype.str}{obj.shape}".encode())
        h.update(np.ascontiguousarray(obj).tobytes() if obj.dtype != object else repr(obj.tolist()).encode())
    elif isinstance(obj, dict):
        for k in sorted(obj, key=str):
            if str(k) not in _SKIP_KEYS:
                h.update(repr(k).encode())
                _feed(h, obj[k], depth + 1)
    elif isinstance(obj, (list, tuple)):
        h.update(f"[{len(obj)}".encode())
        for v in obj:
            _feed(h, v, depth + 1)
    elif isinstance(obj, (str, int, float, bool, bytes, type(None), np.generic)):
        h.update(repr(obj).encode())
    elif hasattr(obj, "__dict__"):
        _feed(h, vars(obj), depth + 1)
    elif hasattr(obj, "__slots__"):
        _feed(h, {s: getattr(obj, s, None) for s in obj.__slots__}, depth + 1)
    else:
        h.update(type(obj).__name__.encode())


def digest(obj: Any) -> str:
    """sha256 of what was read: times, channel names, units, kinds, frames and data; metadata left out."""
    h = hashlib.sha256()
    _feed(h, obj)
    return h.hexdigest()


def _quirks(obj: Any) -> list[str]:
    items = obj.values() if isinstance(obj, dict) else [obj]
    out: list[str] = []
    for s in items:
        md = getattr(s, "metadata", None)
        if isinstance(md, dict) and isinstance(md.get("quirks"), list):
            out += [str(q) for q in md["quirks"]]
    return out


def _where(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    ours = [f for f in frames if "inertia" in f.filename and "/fuzz/" not in f.filename] or frames
    if not ours:
        return ""
    f = ours[-1]
    return f"{f.filename.split('/src/')[-1]}:{f.lineno} in {f.name}"


def read(spec_name: str, path: Path) -> tuple[Any, list[warnings.WarningMessage]]:
    """``SPECS[spec_name].read(path)`` with every warning recorded (exceptions propagate)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = SPECS[spec_name].read(path)
    return result, list(caught)


def classify(spec_name: str, path: Path, seed: tuple[str, set[str]] | None) -> dict[str, Any]:
    """Read ``path`` and say how it ended: ``refused``, ``read-identical``/``read-different`` (against the seed's
    ``(digest, quirks)``), ``read-quirk`` or ``raw-error``, with the exception, message and where it was raised;
    a read also gives its ``digest`` and ``all_quirks`` (what a seed's read is compared with)."""
    from inertia.core.errors import InertiaError, InertiaWarning

    rec: dict[str, Any] = {}
    try:
        result, caught = read(spec_name, path)
    except KeyboardInterrupt:
        raise
    except InertiaError as exc:
        msg = str(exc)
        return {"outcome": "refused", "exception": type(exc).__name__, "message": msg[:400],
                "names_file": str(path) in msg or path.name in msg,
                "unrecognised": "no reader recognises" in msg}
    except BaseException as exc:
        return {"outcome": "raw-error", "exception": type(exc).__name__, "message": str(exc)[:400],
                "where": _where(exc)}
    ours = [w for w in caught if issubclass(w.category, InertiaWarning)]
    raw = [f"{w.category.__name__}: {w.message}"[:200] for w in caught if not issubclass(w.category, InertiaWarning)]
    quirks = _quirks(result)
    new_quirks = sorted(set(quirks) - (seed[1] if seed else set()))
    rec["digest"] = digest(result)
    rec["all_quirks"] = sorted(set(quirks))
    same = seed is not None and rec["digest"] == seed[0]
    rec["same_as_seed"] = same
    if ours or new_quirks:
        rec["outcome"] = "read-quirk"
        rec["quirks"] = ([str(w.message)[:200] for w in ours] + new_quirks)[:5]
    else:
        rec["outcome"] = "read-identical" if same else "read-different"
    if raw:
        rec["raw_warnings"] = raw[:3]
    return rec


def run_case(req: dict[str, Any]) -> dict[str, Any]:
    """Run one request of the supervisor: ``{"id", "format", "dir", "main", "seed": [digest, quirks] | None}``."""
    t0 = time.perf_counter()
    seed = req.get("seed")
    rec = classify(req["format"], Path(req["dir"]) / req["main"], (seed[0], set(seed[1])) if seed else None)
    rec["seconds"] = round(time.perf_counter() - t0, 3)
    return rec


def main(argv: list[str]) -> None:
    """The worker loop: a ready line, then one JSON reply per JSON request line on stdin."""
    as_limit = int(os.environ.get("INERTIA_FUZZ_AS_BYTES", "0"))
    if as_limit:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    load_plugins(argv)
    import inertia.body
    import inertia.io.open  # noqa: F401

    proto.write(json.dumps({"ready": os.getpid()}) + "\n")
    for line in sys.stdin:
        req = json.loads(line)
        print(f"fuzz worker: case {req['id']}", file=sys.stderr, flush=True)
        proto.write(json.dumps(run_case(req)) + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])
